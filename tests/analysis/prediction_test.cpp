#include "analysis/prediction.h"

#include <cmath>

#include <gtest/gtest.h>

#include "model/simulation.h"
#include "tests/analysis/simulated_shot.h"
#include "tests/support/cases.h"
#include "tests/support/input_error.h"
#include "tests/support/tolerance.h"

namespace ats::analysis {
namespace {

using nlohmann::json;

model::Case shippedAts() {
  return test::shippedCase("bag_a_ats.case.json");
}

// --- caseForShot

TEST(CaseForShot, AppliesEachSetupFieldAndTheMeasuredP1) {
  const model::Case base = shippedAts();
  // Every value differs from the shipped case's, so a field not applied fails its check.
  const json setup = {{"operator", "A. Tech"},
                      {"target", {{"mass_kg", 34.9}, {"standoff_m", 0.1016}}},
                      {"reservoir",
                       {{"orifice_diameter_m", 0.0635},
                        {"volume_m3", 0.036},
                        {"temperature_K", 295.0},
                        {"pressure_gauge_Pa", 448159.0}}}};  // the setpoint: P1 replaces it
  const model::Case c = caseForShot(base, setup, 300000.0);
  EXPECT_EQ(c.target.massKg, 34.9);
  EXPECT_EQ(c.target.standoffM, 0.1016);
  EXPECT_EQ(c.reservoir.orificeDiameterM, 0.0635);
  EXPECT_EQ(c.reservoir.volumeM3, 0.036);
  EXPECT_EQ(c.reservoir.temperatureK, 295.0);
  EXPECT_EQ(c.reservoir.pressureGaugePa, 300000.0);
  // What the setup does not touch stays the base's.
  EXPECT_EQ(c.bag.x0M, base.bag.x0M);
  EXPECT_EQ(c.bag.leakAreaM2, base.bag.leakAreaM2);
  EXPECT_EQ(c.gas.ambientPressurePa, base.gas.ambientPressurePa);
  EXPECT_EQ(c.sim.endTimeS, base.sim.endTimeS);
}

TEST(CaseForShot, MissingFieldsKeepTheBase) {
  const model::Case base = shippedAts();
  ASSERT_NE(base.reservoir.pressureGaugePa, 250000.0);
  for (const json& setup : {json(nullptr), json::object(), json{{"target", json::object()}},
                            json{{"notes", "no fields of the case"}}}) {
    SCOPED_TRACE(setup.dump());
    const model::Case c = caseForShot(base, setup, 250000.0);
    EXPECT_EQ(c.target.massKg, base.target.massKg);
    EXPECT_EQ(c.target.standoffM, base.target.standoffM);
    EXPECT_EQ(c.reservoir.orificeDiameterM, base.reservoir.orificeDiameterM);
    EXPECT_EQ(c.reservoir.volumeM3, base.reservoir.volumeM3);
    EXPECT_EQ(c.reservoir.temperatureK, base.reservoir.temperatureK);
    EXPECT_EQ(c.reservoir.pressureGaugePa, 250000.0);
  }
  // One field given: only that one changes.
  const model::Case c = caseForShot(base, {{"target", {{"mass_kg", 40.0}}}}, 250000.0);
  EXPECT_EQ(c.target.massKg, 40.0);
  EXPECT_EQ(c.target.standoffM, base.target.standoffM);
}

TEST(CaseForShot, RefusesWhatACaseFileWouldRefuse) {
  const model::Case base = shippedAts();
  const auto refused = [&](const json& setup, double p1) {
    return test::inputErrorFrom([&] { caseForShot(base, setup, p1); });
  };
  EXPECT_EQ(refused({{"target", {{"mass_kg", 0.0}}}}, 3e5).field(), "setup.target.mass_kg");
  EXPECT_EQ(refused({{"target", {{"mass_kg", "heavy"}}}}, 3e5).field(), "setup.target.mass_kg");
  // 3.5 typed in inches instead of metres.
  const InputError orifice = refused({{"reservoir", {{"orifice_diameter_m", 3.5}}}}, 3e5);
  EXPECT_EQ(orifice.field(), "setup.reservoir.orifice_diameter_m");
  EXPECT_NE(orifice.detail().find("0 < value <= 1 m"), std::string::npos) << orifice.detail();
  EXPECT_EQ(refused({{"reservoir", {{"temperature_K", 20.0}}}}, 3e5).field(),
            "setup.reservoir.temperature_K");
  // A standoff the bag cannot reach (bag.travel_m = 0.396 m).
  EXPECT_EQ(refused({{"target", {{"standoff_m", 0.5}}}}, 3e5).field(), "setup.target.standoff_m");
  // P1 not measured (an offset removed from a pressurized reservoir reads ~0).
  EXPECT_EQ(refused(json::object(), 0.0).field(), "reservoir.pressure_gauge_Pa");
  EXPECT_EQ(refused(json::object(), std::nan("")).field(), "reservoir.pressure_gauge_Pa");
  EXPECT_EQ(refused(json::array(), 3e5).field(), "setup");
  const model::Case inflator = test::shippedCase("bag_a_inflator.case.json");
  EXPECT_EQ(test::inputErrorFrom([&] { caseForShot(inflator, json::object(), 3e5); }).field(),
            "source");
}

// --- predictShot on a simulated shot whose truth is the nominal case (spread 0).

struct NominalShot {
  test::SimulatedShotTruth truth;
  ShotAnalysis analysis;
};

const NominalShot& nominalShot() {
  static const NominalShot shot = [] {
    NominalShot s;
    s.analysis = analyzeShot(test::simulatedShot(7, 0.0, {}, &s.truth));
    return s;
  }();
  return shot;
}

model::Case nominalShotCase(const NominalShot& shot) {
  return caseForShot(shippedAts(), {{"target", {{"mass_kg", shot.truth.nominal.target.massKg}}}},
                     shot.analysis.metrics.reservoirPressureAtT0Pa);
}

TEST(PredictShot, TheRigsOwnModelRatesHighAndPeaksWithin3Percent) {
  const NominalShot& shot = nominalShot();
  // Spread 0: the shot's truth is the shipped case.
  ASSERT_EQ(shot.truth.truth.deployment.bag.areaVolumeFraction,
            shippedAts().bag.areaVolumeFraction);
  ASSERT_EQ(shot.truth.truth.deployment.bag.dischargeChoked, shippedAts().bag.dischargeChoked);
  const Prediction p = predictShot(nominalShotCase(shot), shot.analysis, 0.1);
  // The simulated rig is the model plus sensors: a correct case must rate at least "good".
  EXPECT_GT(p.velocityRating.total, 0.8);
  EXPECT_GT(p.bagPressureRating.total, 0.8);
  EXPECT_REL_NEAR(p.peakTargetVelocityMS, shot.analysis.metrics.peakTargetVelocityMS, 0.03);
  // … and the truth's own peak (what the simulator ran).
  EXPECT_REL_NEAR(p.peakTargetVelocityMS,
                  model::simulateSummary(shot.truth.truth.deployment).peakTargetVelocityMS, 0.03);
  EXPECT_EQ(p.velocityRating.startS, 0.0);
  EXPECT_EQ(p.velocityRating.endS, 0.1);
  EXPECT_EQ(p.bagPressureRating.endS, 0.1);
  std::printf("nominal shot: velocity rating %.3f, P2 rating %.3f, peak %.4f m/s (measured %.4f)\n",
              p.velocityRating.total, p.bagPressureRating.total, p.peakTargetVelocityMS,
              shot.analysis.metrics.peakTargetVelocityMS);
}

TEST(PredictShot, CurvesAreGaugeOnTheShotsTimeBaseFromT0) {
  const NominalShot& shot = nominalShot();
  const model::Case c = nominalShotCase(shot);
  const Prediction p = predictShot(c, shot.analysis, 0.1);
  // The run covers the case's t_end (0.15 s > 0.1 s) at the shot's rate.
  EXPECT_EQ(p.deployment.sim.endTimeS, 0.15);
  EXPECT_REL_NEAR(p.deployment.sim.outputRateHz, 5000.0, 1e-9);
  ASSERT_EQ(p.timeS.size(), 751u);  // 0 … 0.15 s at 5 kHz
  ASSERT_EQ(p.velocityMS.size(), p.timeS.size());
  ASSERT_EQ(p.bagPressurePa.size(), p.timeS.size());
  ASSERT_EQ(p.reservoirPressurePa.size(), p.timeS.size());
  EXPECT_NEAR(p.timeS.front(), 0.0, 1e-12);
  EXPECT_NEAR(p.timeS[1] - p.timeS[0], 2e-4, 1e-12);
  // Gauge, and filtered as the shot is (CFC 180 smooths the punch-out and the P1 drop): the
  // reservoir starts at the measured P1, the target at rest, the vented bag ends near ambient.
  EXPECT_REL_NEAR(p.reservoirPressurePa.front(), c.reservoir.pressureGaugePa, 0.01);
  EXPECT_NEAR(p.velocityMS.front(), 0.0, 1e-3);
  EXPECT_NEAR(p.bagPressurePa.back(), 0.0, 5e3);
  // Filtered like the measurement, the model's P2 at T0 is partly up its punch-out (unfiltered
  // it is 0 there). The simulated rig's diaphragm opens one scan before T0 (the first scan that
  // shows the rise), so the model one scan after T0 is what was measured at T0, within 10 %.
  const std::size_t t0 = shot.analysis.t0.scan;
  EXPECT_GT(p.bagPressurePa.front(), 0.2 * shot.analysis.p2Pa[t0]);
  EXPECT_REL_NEAR(p.bagPressurePa[1], shot.analysis.p2Pa[t0], 0.1);
  // A longer rating interval extends the run.
  EXPECT_EQ(predictShot(c, shot.analysis, 0.2).deployment.sim.endTimeS, 0.2);
}

TEST(PredictShot, AWrongCaseRatesLower) {
  const NominalShot& shot = nominalShot();
  const Prediction right = predictShot(nominalShotCase(shot), shot.analysis, 0.1);
  model::Case heavy = nominalShotCase(shot);
  heavy.target.massKg *= 1.5;  // the setup's target mass entered wrong
  const Prediction wrong = predictShot(heavy, shot.analysis, 0.1);
  EXPECT_LT(wrong.velocityRating.total, right.velocityRating.total - 0.05);
  EXPECT_LT(wrong.peakTargetVelocityMS, 0.9 * shot.analysis.metrics.peakTargetVelocityMS);
}

TEST(PredictShot, RefusesARatingIntervalPastTheShot) {
  const NominalShot& shot = nominalShot();
  const model::Case c = nominalShotCase(shot);
  EXPECT_EQ(test::inputErrorFrom([&] { predictShot(c, shot.analysis, 5.0); }).field(),
            "rating end");
  EXPECT_EQ(test::inputErrorFrom([&] { predictShot(c, shot.analysis, 0.0); }).field(),
            "rating end");
}

}  // namespace
}  // namespace ats::analysis
