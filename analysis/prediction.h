#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "iso18571.h"
#include "model/parameters.h"
#include "shot_analysis.h"

/// The lumped model's prediction of a shot, and the fit of model parameters to shots.
namespace ats::analysis {

/// The case of a shot: `base` (the bag's case, e.g. config/bag_a_ats.case.json) with the shot's
/// setup applied (`target.mass_kg`, `target.standoff_m`, `reservoir.orifice_diameter_m`,
/// `reservoir.volume_m3` when the setup gives them) and the reservoir pressure measured at T0
/// (P1 gauge) instead of the setpoint.
model::Case caseForShot(const model::Case& base, const nlohmann::json& setup,
                        double measuredReservoirPressureGaugePa);

/// The model's curves on the shot's time base (from T0), for overlay and rating.
struct Prediction {
  model::Case deployment;
  std::vector<double> timeS;                                           ///< from T0
  std::vector<double> reservoirPressurePa, bagPressurePa, velocityMS;  ///< gauge; m/s
  double peakTargetVelocityMS = 0;
  Iso18571Rating velocityRating;     ///< vs the measured velocity
  Iso18571Rating bagPressureRating;  ///< vs the measured P2
};

/// Runs the case and rates it against the analysed shot over [0, ratingEndS] from T0.
Prediction predictShot(const model::Case& deployment, const ShotAnalysis& shot,
                       double ratingEndS = 0.1);

/// A model parameter a fit may vary, by its case-file key: "bag.area_volume_fraction_xi",
/// "bag.contact_volume_fraction_theta", "bag.a0_over_a", "bag.discharge_coefficient_choked",
/// "bag.leak_area_m2", "bag.x0_m", … (short names xi, theta, a0, cd, leak, x0 accepted).
struct FitParameter {
  std::string key;
  double initial = 0, lower = 0, upper = 0;
};

struct FitOptions {
  std::vector<FitParameter> parameters;
  double ratingEndS = 0.1;    ///< fit and rate over [0, this] from T0
  double velocityWeight = 1;  ///< residuals: velocity in m/s and P2 in units of 10 kPa, weighted
  double pressureWeight = 1;
  int maxIterations = 50;
};

struct FitResult {
  std::vector<FitParameter> parameters;  ///< as given: initial values and bounds
  std::vector<std::string> keys;
  std::vector<double> values;
  std::vector<double> standardErrors;  ///< from (JᵀJ)⁻¹ scaled by the residual variance
  int iterations = 0;
  int modelRuns = 0;
  double costBefore = 0, costAfter = 0;
  std::vector<Iso18571Rating> velocityBefore, velocityAfter;  ///< per shot
  std::vector<Iso18571Rating> pressureBefore, pressureAfter;
  std::string stopReason;
};

/// Levenberg–Marquardt (Eigen's) over `options.parameters` within their bounds against every
/// shot's P2 and velocity; `progress` gets one line per iteration (stderr in the CLI).
FitResult fitShots(const std::vector<model::Case>& deployments,
                   const std::vector<ShotAnalysis>& shots, const FitOptions& options,
                   const std::function<void(const std::string&)>& progress = {});

/// The parameters of a comma-separated list of names ("xi,cd,leak" or case-file keys), each
/// starting from its value in `base` with bounds ±50 % of it inside the case file's range.
/// Throws ats::InputError for an unknown name, listing the allowed ones.
std::vector<FitParameter> fitParametersFrom(const std::string& names, const model::Case& base);

nlohmann::json fitJson(const FitResult& result);

}  // namespace ats::analysis
