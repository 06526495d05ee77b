#pragma once

// Private to analysis/ (prediction.cpp, fit.cpp): the model's curves put on a shot's time base
// and filtered as the shot's channels were, so that prediction and fit compare like with like.

#include <vector>

#include "model/simulation.h"
#include "shot_analysis.h"

namespace ats::analysis::detail {

/// The model's curves at the shot's scan times from T0, t_j = j / rate for j = 0 … ⌊endS·rate⌋.
struct ModelCurves {
  std::vector<double> timeS;
  std::vector<double> reservoirPressurePa, bagPressurePa;  ///< gauge
  std::vector<double> velocityMS;
};

/// The shot's sample rate (its own, or from its time base when not recorded).
double shotRateHz(const ShotAnalysis& shot);

/// How far past `endS` a run must go for curvesOnShot to be exact up to `endS`: the CFC filter's
/// end handling (max(100 samples, 10 ms)).
double filterMarginS(double rateHz);

/// The run (the model's τ = 0 is the rupture) on the shot's time base, the rupture at
/// t = ruptureS from T0 (0: aligned at T0), held at its initial state before it (the diaphragm
/// is closed), then filtered the way analyzeShot filtered the shot: P1 and P2 at
/// options.pressureCfc, the velocity at options.cfc (integrating the filtered acceleration, as
/// the analysis does, filters the velocity with the same linear filter). The measured curves are
/// CFC-filtered, the model's are not: comparing them unfiltered charges the model with the
/// filter's smoothing of the punch-out (≈ 50 kPa at T0 on the calibrated shot).
/// `run` must be sampled uniformly and reach endS − ruptureS + filterMarginS(rate).
ModelCurves curvesOnShot(const model::SimulationResult& run, double ambientPressurePa,
                         const ShotAnalysis& shot, double endS, double ruptureS = 0);

}  // namespace ats::analysis::detail
