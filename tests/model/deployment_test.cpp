#include "model/deployment.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "model/simulation.h"
#include "model/units.h"
#include "tests/support/cases.h"
#include "tests/support/tolerance.h"

namespace ats::model {
namespace {

const char* const kShippedCases[] = {"bag_a_ats.case.json", "bag_a_inflator.case.json",
                                     "proximity_00in.case.json", "proximity_04in.case.json",
                                     "proximity_10in.case.json"};

void expectPhysical(const SimulationResult& r, const std::string& label) {
  for (const Sample& s : r.series) {
    ASSERT_TRUE(std::isfinite(s.bagPressurePa) && s.bagPressurePa > 0) << label << " t=" << s.tS;
    ASSERT_GT(s.bagTemperatureK, 0) << label << " t=" << s.tS;
    ASSERT_GT(s.bagVolumeM3, 0) << label << " t=" << s.tS;
    ASSERT_TRUE(std::isfinite(s.targetVelocityMS)) << label << " t=" << s.tS;
  }
}

TEST(Deployment, InitialStateIsAtRest) {
  const Case c = test::shippedCase("bag_a_ats.case.json");
  const DeploymentModel model(c);
  const Evaluation e = model.evaluate(0.0, model.initialState());
  EXPECT_REL_NEAR(e.bagPressurePa, c.gas.ambientPressurePa, 1e-12);
  EXPECT_REL_NEAR(e.bagTemperatureK, c.gas.ambientTemperatureK, 1e-12);
  EXPECT_REL_NEAR(e.reservoirPressurePa, c.gas.ambientPressurePa + c.reservoir.pressureGaugePa,
                  1e-12);
  EXPECT_REL_NEAR(e.reservoirTemperatureK, c.reservoir.temperatureK, 1e-12);
  EXPECT_GT(e.massFlowInKgS, 0.0);
  EXPECT_EQ(model.energyBudget(model.initialState()).released, 0.0);
}

TEST(Deployment, EnergyClosesAtEveryOutputTimeForTheShippedCases) {
  for (const char* name : kShippedCases) {
    const SimulationResult r = simulate(test::shippedCase(name));
    expectPhysical(r, name);
    for (const Sample& s : r.series) {
      ASSERT_LT(s.energy.closureRelativeError, 1e-4) << name << " at t = " << s.tS;
    }
    EXPECT_GT(r.summary.finalEnergy.released, 1e3) << name;
  }
}

// Property test: random valid reservoir and inflator cases across the rig's range (fixed seed).
TEST(Deployment, EnergyClosesForRandomValidCases) {
  std::mt19937 rng(20261212);
  auto uniform = [&rng](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  for (int i = 0; i < 40; ++i) {
    const bool inflator = i % 4 == 3;
    std::vector<std::string> set = {
        "bag.leak_area_m2=" + std::to_string(uniform(0.0, 3e-3)),
        "bag.x0_m=" + std::to_string(uniform(0.02, 0.3)),
        "bag.area_volume_fraction_xi=" + std::to_string(uniform(0.15, 0.6)),
        "target.mass_kg=" + std::to_string(uniform(10, 60)),
        "target.standoff_m=" + std::to_string(uniform(0.0, 0.3)),
        "target.present=" + std::string(i % 10 == 9 ? "false" : "true"),
        "sim.t_end_s=0.12"};
    if (inflator) {
      set.push_back("inflator.temperature_K=" + std::to_string(uniform(500, 1500)));
    } else {
      set.push_back("reservoir.pressure_gauge_Pa=" + std::to_string(uniform(5e4, 6e5)));
      set.push_back("reservoir.orifice_diameter_m=" + std::to_string(uniform(0.02, 0.1)));
      set.push_back("reservoir.volume_m3=" + std::to_string(uniform(0.01, 0.08)));
    }
    const Case c =
        test::shippedCase(inflator ? "bag_a_inflator.case.json" : "bag_a_ats.case.json", set);
    const SimulationResult r = simulate(c);
    std::string label = "case " + std::to_string(i) + ":";
    for (const auto& s : set) {
      label += " " + s;
    }
    expectPhysical(r, label);
    EXPECT_LT(r.summary.maxClosureRelativeError, 1e-4) << label;
  }
}

TEST(Deployment, PeakVelocityConvergesWhenTheToleranceTightens) {
  const Case shipped = test::shippedCase("bag_a_ats.case.json");
  Case tight = shipped;
  tight.sim.relativeTolerance /= 100;
  const Summary a = simulateSummary(shipped);
  const Summary b = simulateSummary(tight);
  EXPECT_REL_NEAR(a.peakTargetVelocityMS, b.peakTargetVelocityMS, 1e-3);
  EXPECT_GT(b.stats.steps, a.stats.steps);
}

TEST(Deployment, CalibratedCaseReachesTheModelVelocityOfThePaper) {
  const Summary s = simulateSummary(test::shippedCase("bag_a_ats.case.json"));
  EXPECT_REL_NEAR(units::mPerSToFtPerS(s.peakTargetVelocityMS), 23.1, 0.03);
}

// Paper Fig. 23 / MODEL.md §8: about 60 % in the bag, 25 % expanding it, 15 % vented and 3 % to
// the target at 60 ms; each within 10 percentage points.
TEST(Deployment, EnergyPartitionAtSixtyMillisecondsMatchesThePaper) {
  const Case c = test::shippedCase("bag_a_ats.case.json", {"sim.t_end_s=0.06"});
  const EnergyBudget e = simulateSummary(c).finalEnergy;
  auto percent = [&e](double part) { return 100.0 * part / e.released; };
  EXPECT_NEAR(percent(e.bagInternal), 60.0, 10.0);
  EXPECT_NEAR(percent(e.bagExpansion), 25.0, 10.0);
  EXPECT_NEAR(percent(e.vent), 15.0, 10.0);
  EXPECT_NEAR(percent(e.targetKinetic), 3.0, 10.0);
}

// Without a target the bag unfolds to V_1, stretched by at most (1 + β Δp), and stays physical.
TEST(Deployment, FreeDeploymentReachesV1) {
  const Case c =
      test::shippedCase("bag_a_ats.case.json", {"target.present=false", "sim.t_end_s=0.3"});
  const SimulationResult r = simulate(c);
  expectPhysical(r, "free deployment");
  const double v1 = c.bag.deployedVolumeM3;
  const double beta = BagGeometry(c.bag).stretchCoefficient();
  for (const Sample& s : r.series) {
    const double stretched = v1 * (1 + beta * (s.bagPressurePa - c.gas.ambientPressurePa));
    EXPECT_LT(s.bagVolumeM3, 1.02 * std::max(stretched, v1)) << "t = " << s.tS;
    EXPECT_EQ(s.targetVelocityMS, 0.0);
    EXPECT_EQ(s.contactAreaM2, 0.0);
  }
  const Sample& last = r.series.back();
  EXPECT_REL_NEAR(last.bagVolumeM3, v1, 0.05);
  EXPECT_REL_NEAR(last.bagAreaM2, c.bag.deployedAreaM2, 1e-9);
  EXPECT_LT(r.summary.maxClosureRelativeError, 1e-4);
}

TEST(Deployment, TargetIsNeverPulledAndContactEndsAtTheBagsReach) {
  for (const char* name : kShippedCases) {
    const Case c = test::shippedCase(name, {"sim.t_end_s=0.3"});
    const SimulationResult r = simulate(c);
    for (const Sample& s : r.series) {
      EXPECT_GE(s.targetAccelerationMS2, 0.0) << name << " t=" << s.tS;
      if (s.bagPressurePa <= c.gas.ambientPressurePa) {  // no contact, so no push at all
        EXPECT_EQ(s.contactAreaM2, 0.0) << name << " t=" << s.tS;
        EXPECT_EQ(s.impingementForceN, 0.0) << name << " t=" << s.tS;
        EXPECT_EQ(s.targetAccelerationMS2, 0.0) << name << " t=" << s.tS;
      }
      if (s.targetPositionM >= c.bag.travelM) {
        EXPECT_EQ(s.contactAreaM2, 0.0) << name << " t=" << s.tS;
        EXPECT_EQ(s.impingementForceN, 0.0) << name << " t=" << s.tS;
      }
    }
  }
}

TEST(Deployment, AreaNeverDecreases) {
  const SimulationResult r = simulate(test::shippedCase("bag_a_ats.case.json"));
  for (std::size_t i = 1; i < r.series.size(); ++i) {
    EXPECT_GE(r.series[i].bagAreaM2, r.series[i - 1].bagAreaM2) << "t = " << r.series[i].tS;
  }
}

TEST(Deployment, ProximitySeriesVelocityFallsWithStandoff) {
  const double v0 =
      simulateSummary(test::shippedCase("proximity_00in.case.json")).peakTargetVelocityMS;
  const double v4 =
      simulateSummary(test::shippedCase("proximity_04in.case.json")).peakTargetVelocityMS;
  const double v10 =
      simulateSummary(test::shippedCase("proximity_10in.case.json")).peakTargetVelocityMS;
  EXPECT_GT(v0, v4);
  EXPECT_GT(v4, v10);
}

// The inflator releases exactly the tank-curve energy V_T ΔP_T(t)/(γ−1) (Eq 35), whatever T_i;
// a hotter inflator delivers less mass for it (Eq 36).
TEST(Deployment, InflatorReleasesTheTankCurveEnergyAtAnyTemperature) {
  const Case cool = test::shippedCase("bag_a_inflator.case.json", {"inflator.temperature_K=500"});
  const Case hot = test::shippedCase("bag_a_inflator.case.json", {"inflator.temperature_K=1500"});
  const Gas gas(cool.gas);
  const double expected = cool.inflator.tankVolumeM3 *
                          cool.inflator.tankCurve.rise(cool.sim.endTimeS) / (gas.gamma - 1.0);
  const Summary coolRun = simulateSummary(cool);
  const Summary hotRun = simulateSummary(hot);
  // The quadrature of Eq 35 runs at sim.rtol over a curve with 1000 knots.
  EXPECT_REL_NEAR(coolRun.finalEnergy.released, expected, 2e-5);
  EXPECT_REL_NEAR(hotRun.finalEnergy.released, expected, 2e-5);
  const DeploymentModel coolModel(cool);
  const DeploymentModel hotModel(hot);
  const double t = 0.01;
  EXPECT_REL_NEAR(coolModel.evaluate(t, coolModel.initialState()).massFlowInKgS,
                  3.0 * hotModel.evaluate(t, hotModel.initialState()).massFlowInKgS, 1e-12);
}

// With the thorax model on, the damper's loss is booked and the budget still closes.
TEST(Deployment, ThoraxModelKeepsTheBudgetClosed) {
  const Case c = test::shippedCase("bag_a_ats.case.json",
                                   {"target.spine_mass_kg=20", "target.thorax_damping_kg_s=500"});
  const SimulationResult r = simulate(c);
  EXPECT_GT(r.summary.finalEnergy.thoraxDamping, 0.0);
  EXPECT_GT(r.summary.finalEnergy.spineKinetic, 0.0);
  EXPECT_LT(r.summary.maxClosureRelativeError, 1e-4);
}

}  // namespace
}  // namespace ats::model
