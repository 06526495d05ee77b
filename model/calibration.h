#pragma once

#include "parameters.h"

namespace ats::model {

/// The peak target velocity the calibrated ATS case must give: the paper's model value,
/// 22 ft/s × 1.05 (MODEL.md §5, §8), in m/s.
inline constexpr double kCalibratedPeakVelocityMS = 23.1 * 0.3048;

struct X0Calibration {
  double x0M = 0;             ///< the calibrated x_0
  double peakVelocityMS = 0;  ///< the case's peak target velocity with it
  int simulations = 0;        ///< deployments run by the root search
};

/// Finds x_0 (MODEL.md §5) so that `deployment` reaches `peakVelocityMS`: Brent's method on
/// v_peak(x_0) − target over x_0 in [loM, hiM] (inside (0, x_B)), to `toleranceM`.
/// Throws ats::Error if the interval does not bracket the target.
X0Calibration calibrateX0(Case deployment, double peakVelocityMS, double loM, double hiM,
                          double toleranceM = 1e-5);

}  // namespace ats::model
