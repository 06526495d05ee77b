#include "simulation.h"

#include <chrono>

#include "log.h"

namespace ats::model {
namespace {

/// Collects the samples (optional) and tracks peaks over samples and accepted steps.
class Recorder {
 public:
  Recorder(const DeploymentModel& model, std::vector<Sample>* series)
      : model_(model), series_(series) {}

  void sample(double tS, const State& y) {
    const EnergyBudget energy = model_.energyBudget(y);
    summary_.maxClosureRelativeError =
        std::max(summary_.maxClosureRelativeError, energy.closureRelativeError);
    summary_.finalEnergy = energy;
    track(tS, y);
    if (series_ != nullptr) {
      series_->push_back(makeSample(tS, y, energy));
    }
  }

  void step(double tS, const State& y) { track(tS, y); }

  Summary& summary() { return summary_; }

 private:
  void track(double tS, const State& y) {
    if (y[kTargetVelocity] > summary_.peakTargetVelocityMS) {
      summary_.peakTargetVelocityMS = y[kTargetVelocity];
      summary_.timeOfPeakTargetVelocityS = tS;
    }
    const double gauge = model_.bagPressureGaugePa(y);
    if (gauge > summary_.peakBagPressureGaugePa) {
      summary_.peakBagPressureGaugePa = gauge;
      summary_.timeOfPeakBagPressureS = tS;
    }
  }

  Sample makeSample(double tS, const State& y, const EnergyBudget& energy) const {
    const Evaluation e = model_.evaluate(tS, y);
    Sample s;
    s.tS = tS;
    s.reservoirPressurePa = e.reservoirPressurePa;
    s.bagPressurePa = e.bagPressurePa;
    s.bagTemperatureK = e.bagTemperatureK;
    s.bagVolumeM3 = y[kBagVolume];
    s.bagAreaM2 = e.areaM2;
    s.contactAreaM2 = e.contactAreaM2;
    s.targetPositionM = y[kTargetPosition];
    s.targetVelocityMS = y[kTargetVelocity];
    s.targetAccelerationMS2 = e.derivative[kTargetVelocity];
    s.massFlowInKgS = e.massFlowInKgS;
    s.massFlowLeakKgS = e.massFlowLeakKgS;
    s.impingementForceN = e.impingementForceN;
    s.energy = energy;
    return s;
  }

  const DeploymentModel& model_;
  std::vector<Sample>* series_;
  Summary summary_;
};

Summary run(const Case& deployment, std::vector<Sample>* series) {
  const auto start = std::chrono::steady_clock::now();
  const DeploymentModel model(deployment);
  Recorder recorder(model, series);
  IntegrationOptions options;
  options.relativeTolerance = deployment.sim.relativeTolerance;
  options.maxSteps = deployment.sim.maxSteps;
  const double interval = 1.0 / deployment.sim.outputRateHz;
  if (series != nullptr) {
    series->reserve(static_cast<std::size_t>(deployment.sim.endTimeS / interval) + 2);
  }
  Summary& summary = recorder.summary();
  summary.stats = DormandPrince45<kStateSize>::integrate(model, 0.0, model.initialState(),
                                                         deployment.sim.endTimeS, interval,
                                                         model.stateScale(), options, recorder);
  summary.wallTimeS =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  log::get("model")->debug("deployment: {} steps, {} rejected, {} rhs evaluations, {:.3f} ms",
                           summary.stats.steps, summary.stats.rejectedSteps,
                           summary.stats.rhsEvaluations, summary.wallTimeS * 1e3);
  return summary;
}

}  // namespace

SimulationResult simulate(const Case& deployment) {
  SimulationResult result;
  result.summary = run(deployment, &result.series);
  return result;
}

Summary simulateSummary(const Case& deployment) {
  return run(deployment, nullptr);
}

}  // namespace ats::model
