#include "model/calibration.h"

#include <cmath>

#include <gtest/gtest.h>

#include "model/error.h"
#include "model/root_find.h"
#include "model/simulation.h"
#include "tests/support/cases.h"
#include "tests/support/tolerance.h"

namespace ats::model {
namespace {

// The Dottie number, the fixed point of cos: cos(x) = x.
constexpr double kDottie = 0.7390851332151607;

TEST(BrentRoot, FindsARootToTheTolerance) {
  const RootResult r = brentRoot([](double x) { return std::cos(x) - x; }, 0.0, 1.0, 1e-12);
  EXPECT_NEAR(r.x, kDottie, 1e-11);
  EXPECT_LT(r.evaluations, 15);  // superlinear: bisection alone would need 40
}

TEST(BrentRoot, WorksOnAFlatOneSidedFunction) {
  const RootResult r = brentRoot([](double x) { return x * x * x - 1e-3; }, -1.0, 2.0, 1e-12);
  EXPECT_NEAR(r.x, 0.1, 1e-11);
}

TEST(BrentRoot, RejectsAnIntervalWithoutASignChange) {
  EXPECT_THROW(brentRoot([](double x) { return x * x + 1; }, -1.0, 1.0, 1e-9), Error);
}

// The shipped x_0 must be what the calibration finds today: if the model changes, this fails
// until the Bag A parameter set is recalibrated (`ats calibrate-x0`).
TEST(Calibration, ShippedX0ReproducesTheCalibration) {
  const Case c = test::shippedCase("bag_a_ats.case.json");
  const X0Calibration r = calibrateX0(c, kCalibratedPeakVelocityMS, 0.005, 0.3);
  EXPECT_NEAR(r.x0M, c.bag.x0M, 1e-4);
  EXPECT_REL_NEAR(r.peakVelocityMS, kCalibratedPeakVelocityMS, 1e-4);
  EXPECT_REL_NEAR(simulateSummary(c).peakTargetVelocityMS, kCalibratedPeakVelocityMS, 0.03);
}

TEST(Calibration, UnreachableVelocityIsAnError) {
  const Case c = test::shippedCase("bag_a_ats.case.json");
  EXPECT_THROW(calibrateX0(c, 100.0, 0.005, 0.3), Error);
}

}  // namespace
}  // namespace ats::model
