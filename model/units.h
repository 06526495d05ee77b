#pragma once

/// Unit conversions between SI (used everywhere inside) and the lab's units (psi, in, ft/s),
/// used only at the edges: CLI tables, GUI, reports. This is the one place they live.
namespace ats::units {

inline constexpr double kPascalPerPsi = 6894.757293168361;  // 1 lbf/in² exactly in SI
inline constexpr double kMetrePerInch = 0.0254;
inline constexpr double kMetrePerFoot = 0.3048;
inline constexpr double kStandardGravity = 9.80665;  // 1 g in m/s² (exact by definition)

constexpr double psiToPa(double psi) {
  return psi * kPascalPerPsi;
}
constexpr double paToPsi(double pa) {
  return pa / kPascalPerPsi;
}
constexpr double ftPerSToMPerS(double ftPerS) {
  return ftPerS * kMetrePerFoot;
}
constexpr double mPerSToFtPerS(double mPerS) {
  return mPerS / kMetrePerFoot;
}
constexpr double gToMPerS2(double g) {
  return g * kStandardGravity;
}
constexpr double mPerS2ToG(double mPerS2) {
  return mPerS2 / kStandardGravity;
}

}  // namespace ats::units
