#include "calibration.h"

#include "root_find.h"
#include "simulation.h"

namespace ats::model {

X0Calibration calibrateX0(Case deployment, double peakVelocityMS, double loM, double hiM,
                          double toleranceM) {
  auto mismatch = [&](double x0M) {
    deployment.bag.x0M = x0M;
    return simulateSummary(deployment).peakTargetVelocityMS - peakVelocityMS;
  };
  const RootResult root = brentRoot(mismatch, loM, hiM, toleranceM);
  return {root.x, root.fx + peakVelocityMS, root.evaluations};
}

}  // namespace ats::model
