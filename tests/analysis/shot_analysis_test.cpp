// analyzeShot on a synthetic shot whose metrics are known by construction, and on shots of the
// simulated rig compared with the truth the simulator drew and the model run of that truth.
#include "analysis/shot_analysis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "model/error.h"
#include "model/simulation.h"
#include "model/units.h"
#include "tests/analysis/simulated_shot.h"
#include "tests/support/tolerance.h"

namespace ats::analysis {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRate = 5000;
constexpr std::size_t kFire = 500;
constexpr std::size_t kRupture = 525;  // fire + 5 ms; P2 first rises on the scan after
constexpr std::size_t kScans = 3500;

double sin2(double x) {
  return std::sin(x) * std::sin(x);
}

/// P2 after rupture, s seconds after it: a punch-out 200 kPa·(s/τ)·e^(1 − s/τ) peaking at
/// τ = 2 ms, and a final pressurization 50 kPa·exp(−½((s − 40 ms)/8 ms)²).
double bagPressure(double s) {
  return 2e5 * (s / 0.002) * std::exp(1 - s / 0.002) +
         5e4 * std::exp(-0.5 * std::pow((s - 0.040) / 0.008, 2));
}
/// P1: 400 kPa until 3 ms after rupture (the rarefaction's path), then e^(−(s − 3 ms)/20 ms).
double reservoirPressure(double s) {
  return s < 0.003 ? 4e5 : 4e5 * std::exp(-(s - 0.003) / 0.020);
}
/// The target: pushed by 100 m/s²·sin²(π(s − 5 ms)/20 ms) over 5–25 ms (Δv = 100·0.010 = 1 m/s),
/// then held back by 25 m/s²·sin²(π(s − 25 ms)/40 ms) over 25–65 ms (Δv = −25·0.020 = −0.5 m/s).
double targetAcceleration(double s) {
  if (s >= 0.005 && s < 0.025)
    return 100 * sin2(kPi * (s - 0.005) / 0.020);
  if (s >= 0.025 && s < 0.065)
    return -25 * sin2(kPi * (s - 0.025) / 0.040);
  return 0;
}

/// The synthetic shot, with zero offsets of +1.5 kPa on P2 and +3 m/s² on the accelerometer and
/// seeded noise (σ 50 Pa on the pressures, 0.5 m/s² on the accelerometer).
ShotData syntheticShot(std::uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> pressureNoise(0, 50), accelerationNoise(0, 0.5);
  ShotData shot;
  shot.sampleRateHz = kRate;
  shot.pretriggerScans = kFire;
  shot.fireScan = kFire;
  shot.targetMassKg = 10;
  for (std::size_t k = 0; k < kScans; ++k) {
    const double s = (static_cast<double>(k) - static_cast<double>(kRupture)) / kRate;
    const bool open = k >= kRupture;
    shot.bagPressurePa.push_back(1500 + (open ? bagPressure(s) : 0) + pressureNoise(rng));
    shot.reservoirPressurePa.push_back((open ? reservoirPressure(s) : 4e5) + pressureNoise(rng));
    shot.accelerationMS2.push_back(3 + (open ? targetAcceleration(s) : 0) + accelerationNoise(rng));
  }
  return shot;
}

constexpr double kDt = 1 / kRate;

TEST(AnalyzeShot, FindsTheKnownMetricsOfASyntheticShot) {
  const ShotData shot = syntheticShot();
  const ShotAnalysis a = analyzeShot(shot);
  // T0: the first scan with P2 above zero, one after the rupture scan (s = 0 there).
  EXPECT_EQ(a.t0.scan, kRupture + 1) << a.t0.note;
  EXPECT_EQ(a.t0.source, T0Source::BagPressureRise);
  EXPECT_TRUE(a.t0.confirmedByP1Drop) << a.t0.note;
  // Times from T0 are s − dt.
  const ShotMetrics& m = a.metrics;
  // Δv over 5–25 ms = 1 m/s; the offset of 3 m/s² would add 3·0.6 = 1.8 m/s if not removed.
  EXPECT_REL_NEAR(m.peakTargetVelocityMS, 1.0, 0.005);
  EXPECT_NEAR(m.timeOfPeakTargetVelocityS, 0.025 - kDt, 0.0005);
  EXPECT_REL_NEAR(m.peakAccelerationMS2, 100, 0.015);
  EXPECT_NEAR(m.timeOfPeakAccelerationS, 0.015 - kDt, 0.0005);
  EXPECT_REL_NEAR(m.peakTargetKineticEnergyJ,
                  0.5 * 10 * m.peakTargetVelocityMS * m.peakTargetVelocityMS, 1e-12);
  EXPECT_REL_NEAR(m.peakTargetKineticEnergyJ, 5.0, 0.01);
  // After the 0.5 m/s of braking the target coasts at 0.5 m/s.
  EXPECT_NEAR(a.velocityMS.back(), 0.5, 0.03);
  // Displacement = ∫v: at T0 + 100 ms the target has moved ∫₀^0.1 v ds; v rises to 1 m/s over
  // 5–25 ms (mean 0.5 over that span: 10 mm), holds the descent 1 → 0.5 over 25–65 ms (mean 0.75:
  // 30 mm), then 0.5 m/s for 35 ms (17.5 mm): 57.5 mm.
  EXPECT_NEAR(a.displacementM[kRupture + 500], 0.0575, 0.001);

  // P1 at T0 = 400 kPa; it falls to 1/e of that at s = 3 ms + 20 ms.
  EXPECT_REL_NEAR(m.reservoirPressureAtT0Pa, 4e5, 1e-3);
  EXPECT_NEAR(m.reservoirDecayTimeS, 0.023 - kDt, 0.0003);
  // P2's phases: the punch-out at s = τ = 2 ms, 200 kPa (+ the membrane's tail: 50 kPa·e^(−11.3)
  // ≈ 0.6 Pa); the membrane at s = 40 ms, 50 kPa (+ the punch-out's 200 kPa·20·e^(−19) ≈ 0.02 Pa).
  ASSERT_TRUE(m.punchOutTimeS && m.overexpansionTimeS && m.membraneTimeS);
  EXPECT_NEAR(*m.punchOutTimeS, 0.002 - kDt, 0.0004);
  EXPECT_REL_NEAR(*m.punchOutPeakPa, 2e5, 0.02);
  EXPECT_NEAR(*m.membraneTimeS, 0.040 - kDt, 0.0004);
  EXPECT_REL_NEAR(*m.membranePeakPa, 5e4, 0.01);
  // The dip between them, by hand on a 0.5 ms grid: 15 ms 2640 Pa, 17 ms 1741 Pa,
  // 17.5 ms 1711 Pa, 18 ms 1745 Pa, 20 ms 2443 Pa: its minimum ≈ 1710 Pa near 17.5 ms, flat
  // (±30 Pa over ±0.5 ms), so the filtered noise may move its time by a millisecond. The low-pass
  // lifts a convex minimum by about its curvature (≈ 1.2e8 Pa/s²) × half the filter's second
  // moment: tens of pascals.
  EXPECT_NEAR(*m.overexpansionTimeS, 0.0175 - kDt, 0.0012);
  EXPECT_REL_NEAR(*m.overexpansionMinimumPa, 1710, 0.03);
  // Merge: P1 − P2 ≤ 2 % of 400 kPa = 8 kPa from 4e5·e^(−(s − 3 ms)/20 ms) = 8e3 on (P2 is
  // 50 kPa·e^(−13) ≈ 0.1 Pa there): s = 3 ms + 20 ms·ln 50 = 81.24 ms.
  ASSERT_TRUE(m.mergeTimeS.has_value());
  EXPECT_NEAR(*m.mergeTimeS, 0.08124 - kDt, 0.0004);

  // The zeros: P2 and ACC offsets found and removed, P1 kept (the reservoir is charged).
  EXPECT_NEAR(a.p2Offset.mean, 1500, 15);
  EXPECT_REL_NEAR(a.p2Offset.noiseStd, 50, 0.15);
  EXPECT_NEAR(a.accelerationOffset.mean, 3, 0.15);
  EXPECT_REL_NEAR(a.accelerationOffset.noiseStd, 0.5, 0.15);
  EXPECT_EQ(a.p2Offset.firstScan, kFire - 250);  // the last 50 ms before the fire
  EXPECT_EQ(a.p2Offset.scans, 250u);
  EXPECT_NEAR(a.p1Offset.mean, 4e5, 15);
  EXPECT_NEAR(a.p1Pa[100], 4e5, 100);
  EXPECT_NEAR(a.p2Pa[100], 0, 100);
  // The time base is from T0.
  EXPECT_EQ(a.timeS[kRupture + 1], 0.0);
  EXPECT_REL_NEAR(a.timeS.front(), -static_cast<double>(kRupture + 1) / kRate, 1e-12);
}

TEST(AnalyzeShot, NeverAltersTheRawData) {
  const ShotData shot = syntheticShot(2);
  const ShotData copy = shot;
  analyzeShot(shot);
  EXPECT_EQ(shot.bagPressurePa, copy.bagPressurePa);
  EXPECT_EQ(shot.reservoirPressurePa, copy.reservoirPressurePa);
  EXPECT_EQ(shot.accelerationMS2, copy.accelerationMS2);
}

TEST(AnalyzeShot, JsonCarriesTheMetricsWithTheirUnits) {
  const ShotAnalysis a = analyzeShot(syntheticShot(3));
  const nlohmann::json j = analysisJson(a);
  const ShotMetrics& m = a.metrics;
  EXPECT_EQ(j.at("peak_target_velocity_m_s").get<double>(), m.peakTargetVelocityMS);
  EXPECT_REL_NEAR(j.at("peak_target_velocity_ft_s").get<double>(), m.peakTargetVelocityMS / 0.3048,
                  1e-12);
  EXPECT_EQ(j.at("time_of_peak_target_velocity_s").get<double>(), m.timeOfPeakTargetVelocityS);
  EXPECT_REL_NEAR(j.at("t0_s").get<double>(), static_cast<double>(kRupture + 1) / kRate, 1e-12);
  EXPECT_EQ(j.at("t0_source"), "bag_pressure_rise");
  EXPECT_EQ(j.at("t0_note"), a.t0.note);
  EXPECT_EQ(j.at("cfc"), 180);
  EXPECT_EQ(j.at("variant"), "j211");
  EXPECT_REL_NEAR(j.at("peak_acceleration_g").get<double>(), m.peakAccelerationMS2 / 9.80665,
                  1e-12);
  EXPECT_EQ(j.at("peak_target_kinetic_energy_J").get<double>(), m.peakTargetKineticEnergyJ);
  EXPECT_REL_NEAR(j.at("p2_punch_out_peak_psi").get<double>(), *m.punchOutPeakPa / 6894.757293168,
                  1e-9);
  EXPECT_EQ(j.at("p2_membrane_time_s").get<double>(), *m.membraneTimeS);
  EXPECT_EQ(j.at("p1_at_t0_Pa").get<double>(), m.reservoirPressureAtT0Pa);
  EXPECT_EQ(j.at("offsets").at("P2").at("noise_std_Pa").get<double>(), a.p2Offset.noiseStd);
  EXPECT_EQ(j.at("offsets").at("ACC").at("mean_m_s2").get<double>(), a.accelerationOffset.mean);
  EXPECT_FALSE(j.at("offsets").at("P1").at("removed").get<bool>());
  for (const char* key :
       {"peak_acceleration_m_s2", "time_of_peak_acceleration_s", "p1_decay_time_s",
        "p2_punch_out_peak_Pa", "p2_punch_out_time_s", "p2_overexpansion_minimum_Pa",
        "p2_overexpansion_minimum_psi", "p2_overexpansion_time_s", "p2_membrane_peak_Pa",
        "p2_membrane_peak_psi", "p1_p2_merge_time_s", "p1_at_t0_psi", "fire_s", "pressure_cfc"})
    EXPECT_TRUE(j.contains(key) && !j.at(key).is_null()) << key;
}

TEST(AnalyzeShot, UsesTheClassAndVariantAskedFor) {
  AnalysisOptions options;
  options.cfc = 60;
  options.variant = CfcVariant::Iso6487;
  const ShotAnalysis a = analyzeShot(syntheticShot(4), options);
  const nlohmann::json j = analysisJson(a);
  EXPECT_EQ(j.at("cfc"), 60);
  EXPECT_EQ(j.at("variant"), "iso6487");
  // The 20 ms sin² pulse is well inside CFC 60's band (100 Hz): still Δv = 1 m/s.
  EXPECT_REL_NEAR(a.metrics.peakTargetVelocityMS, 1.0, 0.01);
}

TEST(AnalyzeShot, RefusesWhatItCannotAnalyze) {
  AnalysisOptions cfc600;
  cfc600.cfc = 600;
  try {
    analyzeShot(syntheticShot(), cfc600);
    FAIL() << "CFC 600 at 5 kHz must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("6000 Hz"), std::string::npos) << e.what();
  }
  AnalysisOptions pressure600;
  pressure600.pressureCfc = 600;
  EXPECT_THROW(analyzeShot(syntheticShot(), pressure600), InputError);

  ShotData noAcc = syntheticShot();
  noAcc.accelerationMS2.clear();
  try {
    analyzeShot(noAcc);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "shot.ACC");
  }
  ShotData shortPre = syntheticShot();
  shortPre.fireScan = 100;  // 20 ms of pre-trigger for a 50 ms zero window
  try {
    analyzeShot(shortPre);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "offset_window_s");
  }
  ShotData ragged = syntheticShot();
  ragged.reservoirPressurePa.pop_back();
  EXPECT_THROW(analyzeShot(ragged), InputError);
}

TEST(AnalyzeShot, WorksWithoutP1) {
  ShotData shot = syntheticShot(5);
  shot.reservoirPressurePa.clear();
  const ShotAnalysis a = analyzeShot(shot);
  EXPECT_EQ(a.t0.scan, kRupture + 1);
  EXPECT_FALSE(a.t0.confirmedByP1Drop);
  EXPECT_FALSE(a.metrics.mergeTimeS.has_value());
  const nlohmann::json j = analysisJson(a);
  EXPECT_TRUE(j.at("p1_at_t0_Pa").is_null());
  EXPECT_TRUE(j.at("p1_p2_merge_time_s").is_null());
}

// --- Shots of the simulated rig ------------------------------------------------------------------

TEST(AnalyzeSimulatedShot, FindsTheTrueRuptureAndTheModelsPeakVelocity) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    test::SimulatedShotTruth truth;
    const ShotData shot = test::simulatedShot(seed, 0.0, {}, &truth);
    ASSERT_TRUE(truth.ruptureScan.has_value());
    const ShotAnalysis a = analyzeShot(shot);

    // hw_sim: the diaphragm opens on ruptureScan, P2 first rises on the scan after it.
    const auto expectedT0 = static_cast<long>(*truth.ruptureScan + 1);
    EXPECT_LE(std::labs(static_cast<long>(a.t0.scan) - expectedT0), 2) << a.t0.note;
    EXPECT_EQ(a.t0.source, T0Source::BagPressureRise);
    EXPECT_TRUE(a.t0.confirmedByP1Drop) << a.t0.note;

    const model::Summary model = model::simulateSummary(truth.truth.deployment);
    EXPECT_REL_NEAR(a.metrics.peakTargetVelocityMS, model.peakTargetVelocityMS, 0.03);
    // The target coasts after the bag lets go: the time is where the velocity stops rising
    // (README), within 15 ms of the model's first maximal sample.
    EXPECT_NEAR(a.metrics.timeOfPeakTargetVelocityS, model.timeOfPeakTargetVelocityS, 0.015);
    EXPECT_REL_NEAR(
        a.metrics.peakTargetKineticEnergyJ,
        0.5 * truth.nominal.target.massKg * model.peakTargetVelocityMS * model.peakTargetVelocityMS,
        0.06);
    EXPECT_REL_NEAR(a.metrics.reservoirPressureAtT0Pa,
                    truth.truth.deployment.reservoir.pressureGaugePa, 0.01);

    const ShotMetrics& m = a.metrics;
    ASSERT_TRUE(m.punchOutTimeS && m.overexpansionTimeS && m.membraneTimeS && m.mergeTimeS);
    EXPECT_LT(*m.punchOutTimeS, *m.overexpansionTimeS);
    EXPECT_LT(*m.overexpansionTimeS, *m.membraneTimeS);
    EXPECT_GT(*m.punchOutPeakPa, *m.membranePeakPa);
    EXPECT_LT(*m.overexpansionMinimumPa, *m.membranePeakPa);
    // The punch-out is the model's peak bag pressure (at 0.7 ms); CFC 180 smooths its one-scan
    // rise and rings on it by a few per cent.
    EXPECT_REL_NEAR(*m.punchOutPeakPa, model.peakBagPressureGaugePa, 0.05);
    EXPECT_LT(*m.punchOutTimeS, 0.003);
    EXPECT_GT(*m.mergeTimeS, *m.membraneTimeS);
    EXPECT_GT(m.reservoirDecayTimeS, 0.0);
  }
}

TEST(AnalyzeSimulatedShot, FallsBackOnAMisfireAndSaysSo) {
  // The diaphragm never opens: no P2 rise, no P1 drop. T0 is the fire + 4 ms and the note says
  // the rupture was not seen.
  const ShotData shot =
      test::simulatedShot(7, 0.0, [](hw_sim::SimSettings& s) { s.rig.faults.misfire = true; });
  const ShotAnalysis a = analyzeShot(shot);
  ASSERT_TRUE(shot.fireScan.has_value());
  EXPECT_EQ(a.t0.source, T0Source::FirePlusDelay);
  EXPECT_EQ(a.t0.scan, *shot.fireScan + 20);
  EXPECT_FALSE(a.t0.confirmedByP1Drop);
  EXPECT_NE(a.t0.note.find("nominal plunger delay"), std::string::npos) << a.t0.note;
  EXPECT_EQ(analysisJson(a).at("t0_source"), "fire_plus_delay");
}

TEST(AnalyzeSimulatedShot, ADeadP2FallsBackButP1ShowsTheRupture) {
  // The plunger without jitter: rupture at fire + 4 ms, the fallback's T0, so P1's first
  // acoustic step (≈ 3.4 ms after rupture) falls inside the 5 ms confirmation window.
  const ShotData shot = test::simulatedShot(8, 0.0, [](hw_sim::SimSettings& s) {
    s.rig.faults.deadSensor = hw_sim::Signal::BagPressure;
    s.rig.plungerJitterS = 0;
  });
  const ShotAnalysis a = analyzeShot(shot);
  EXPECT_EQ(a.t0.source, T0Source::FirePlusDelay);
  EXPECT_NE(a.t0.note.find("P2 channel may be dead"), std::string::npos) << a.t0.note;
}

}  // namespace
}  // namespace ats::analysis
