#pragma once

/// Unit conversions between SI (used everywhere inside) and the lab's units (psi, in, ft/s),
/// used only at the edges: CLI tables, GUI, reports. This is the one place they live.
namespace ats::units {

inline constexpr double kPascalPerPsi = 6894.757293168361;  // 1 lbf/in² exactly in SI
inline constexpr double kMetrePerInch = 0.0254;
inline constexpr double kMetrePerFoot = 0.3048;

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

}  // namespace ats::units
