#pragma once

/// Unit conversions between SI (used everywhere inside) and the lab's units (psi, in, ft/s, g),
/// used only at the edges: CLI tables, GUI, reports. This is the one place they live.
namespace ats::units {

inline constexpr double kPascalPerPsi = 6894.757293168361;  // 1 lbf/in² exactly in SI
inline constexpr double kMetrePerInch = 0.0254;
inline constexpr double kMetrePerFoot = 0.3048;
inline constexpr double kStandardGravity = 9.80665;  // m/s² per g
inline constexpr double kCubicMetrePerLitre = 1e-3;

constexpr double psiToPa(double psi) {
  return psi * kPascalPerPsi;
}
constexpr double paToPsi(double pa) {
  return pa / kPascalPerPsi;
}
constexpr double inchToM(double inch) {
  return inch * kMetrePerInch;
}
constexpr double mToInch(double m) {
  return m / kMetrePerInch;
}
constexpr double ftPerSToMPerS(double ftPerS) {
  return ftPerS * kMetrePerFoot;
}
constexpr double mPerSToFtPerS(double mPerS) {
  return mPerS / kMetrePerFoot;
}
constexpr double mPerS2ToG(double a) {
  return a / kStandardGravity;
}
constexpr double gToMPerS2(double g) {
  return g * kStandardGravity;
}
constexpr double litreToM3(double litre) {
  return litre * kCubicMetrePerLitre;
}

}  // namespace ats::units
