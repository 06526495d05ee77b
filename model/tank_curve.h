#pragma once

#include <string>
#include <vector>

namespace ats::model {

/// A tank-test pressure rise ΔP_T(t) (gauge, Pa, relative to the tank's initial pressure) sampled
/// at increasing times, interpolated by monotone piecewise-cubic Hermite (Fritsch–Carlson) so that
/// the rise rate dΔP_T/dt of Eq 35 is continuous and a monotone measurement stays monotone.
/// Before the first sample the rise is the first value; after the last it stays at the last.
class TankCurve {
 public:
  TankCurve() = default;
  /// Throws InputError (field `source`) unless times strictly increase and there are ≥ 2 samples.
  TankCurve(std::vector<double> timeS, std::vector<double> risePa, std::string source);

  double rise(double tS) const;      ///< ΔP_T(t), Pa
  double riseRate(double tS) const;  ///< dΔP_T/dt, Pa/s

  const std::vector<double>& timeS() const { return timeS_; }
  const std::vector<double>& risePa() const { return risePa_; }
  const std::string& source() const { return source_; }  ///< where the curve came from
  bool empty() const { return timeS_.empty(); }

 private:
  std::size_t segment(double tS) const;

  std::vector<double> timeS_;
  std::vector<double> risePa_;
  std::vector<double> slope_;  // Hermite slopes at the samples, Pa/s
  std::string source_;
};

/// Reads a tank-test CSV: `#` lines are comments; the first other line is a header naming a time
/// column (`t_s`, `t_ms`, `time_s`, …) and a pressure column with its unit as the suffix (`_Pa`,
/// `_kPa`, `_psi`, `_psig`, `_bar`); further columns are ignored. The rise is taken relative to the
/// first sample, so gauge and absolute readings both work. Errors name the file, line and column.
TankCurve readTankCsv(const std::string& path);

}  // namespace ats::model
