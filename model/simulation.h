#pragma once

#include <vector>

#include "deployment.h"
#include "dormand_prince.h"
#include "parameters.h"

namespace ats::model {

/// One output sample of a deployment (SI; pressures absolute).
struct Sample {
  double tS = 0;
  double reservoirPressurePa = 0;
  double bagPressurePa = 0;
  double bagTemperatureK = 0;
  double bagVolumeM3 = 0;
  double bagAreaM2 = 0;
  double contactAreaM2 = 0;
  double targetPositionM = 0;
  double targetVelocityMS = 0;
  double targetAccelerationMS2 = 0;
  double massFlowInKgS = 0;
  double massFlowLeakKgS = 0;
  double impingementForceN = 0;
  EnergyBudget energy;
};

/// What a deployment produced, beyond the time series.
struct Summary {
  double peakTargetVelocityMS = 0;
  double timeOfPeakTargetVelocityS = 0;
  double peakBagPressureGaugePa = 0;
  double timeOfPeakBagPressureS = 0;
  double maxClosureRelativeError = 0;  ///< the largest over all output samples
  EnergyBudget finalEnergy;            ///< at sim.t_end_s
  IntegrationStats stats;
  double wallTimeS = 0;
};

struct SimulationResult {
  std::vector<Sample> series;  ///< at sim.output_rate_Hz from t = 0 to sim.t_end_s
  Summary summary;
};

/// Runs one deployment of a validated case: Dormand–Prince 5(4) at sim.rtol, sampled densely at
/// sim.output_rate_Hz. Peaks are taken over the samples and the accepted steps.
/// Throws ats::Error if the integrator cannot proceed.
SimulationResult simulate(const Case& deployment);

/// The same deployment with only the summary (no series kept), for fitting and calibration loops.
Summary simulateSummary(const Case& deployment);

}  // namespace ats::model
