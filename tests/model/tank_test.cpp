// The tank-test pressure rise (TankCurve, readTankCsv) and the tank-test analysis of paper
// Eqs 1–7 (analyzeTankTest), checked against closed forms (MODEL.md §3).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "model/error.h"
#include "model/gas.h"
#include "model/parameters.h"
#include "model/tank_curve.h"
#include "model/tank_test.h"
#include "tests/support/cases.h"
#include "tests/support/tolerance.h"

namespace ats::model {
namespace {

using ats::test::isNear;

// Unit definitions, independent of model/units.h: 1 lbf = 0.45359237 kg × 9.80665 m/s², 1 in =
// 0.0254 m.
constexpr double kPsi = 0.45359237 * 9.80665 / (0.0254 * 0.0254);

/// The synthetic Bag A curve of MODEL.md §3: ΔP_T(t) = 30 psi [1 − (1+u) e^(−u)], u = t / 9 ms.
double syntheticRisePa(double tS) {
  const double u = tS / 9e-3;
  return 30.0 * kPsi * (1.0 - (1.0 + u) * std::exp(-u));
}

/// Its derivative: 30 psi · u e^(−u) / 9 ms.
double syntheticRiseRatePaS(double tS) {
  const double u = tS / 9e-3;
  return 30.0 * kPsi * u * std::exp(-u) / 9e-3;
}

/// A temporary directory per test, removed afterwards.
class TankCsv : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("ats_tank_test_" + std::string(info->name()) + "_" +
            std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  std::string write(const std::string& name, const std::string& content) const {
    const std::string path = (dir_ / name).string();
    std::ofstream out(path);
    out << content;
    return path;
  }

  std::filesystem::path dir_;
};

// --- TankCurve -----------------------------------------------------------------------------------

TEST(TankCurve, PassesThroughTheSamples) {
  const std::vector<double> t = {0.0, 0.001, 0.0025, 0.004, 0.007, 0.01};
  const std::vector<double> p = {0.0, 1500.0, 9000.0, 9100.0, 30000.0, 31000.0};
  const TankCurve curve(t, p, "hand-made");
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_TRUE(isNear(curve.rise(t[i]), p[i], 1e-12, 1e-9)) << "sample " << i;
  }
  EXPECT_EQ(curve.source(), "hand-made");
  EXPECT_EQ(curve.timeS(), t);
  EXPECT_EQ(curve.risePa(), p);
}

TEST(TankCurve, HoldsTheEndValuesOutsideTheSamples) {
  const TankCurve curve({0.002, 0.004, 0.006}, {100.0, 300.0, 700.0}, "hand-made");
  EXPECT_EQ(curve.rise(0.0), 100.0);
  EXPECT_EQ(curve.rise(1.0), 700.0);
  EXPECT_EQ(curve.riseRate(0.0), 0.0);
  EXPECT_EQ(curve.riseRate(1.0), 0.0);
}

TEST(TankCurve, LinearCurveIsReproducedWithItsExactRate) {
  // ΔP = a + b t on non-uniform samples: the Hermite slopes must all equal b.
  const double a = 250.0;
  const double b = 2.0e6;  // Pa/s
  const std::vector<double> t = {0.0, 0.001, 0.0013, 0.003, 0.0031, 0.008, 0.02};
  std::vector<double> p;
  for (double ti : t) {
    p.push_back(a + b * ti);
  }
  const TankCurve curve(t, p, "linear");
  for (int k = 1; k < 200; ++k) {
    const double tk = 0.02 * k / 200.0;
    EXPECT_TRUE(isNear(curve.riseRate(tk), b, 1e-9)) << "t = " << tk;
    EXPECT_TRUE(isNear(curve.rise(tk), a + b * tk, 1e-12, 1e-9)) << "t = " << tk;
  }
}

TEST(TankCurve, TwoSampleCurveIsLinear) {
  const TankCurve curve({0.0, 0.01}, {0.0, 1000.0}, "two");
  EXPECT_TRUE(isNear(curve.rise(0.0025), 250.0, 1e-12));
  EXPECT_TRUE(isNear(curve.riseRate(0.007), 1e5, 1e-12));
}

TEST(TankCurve, MonotoneDataStaysMonotoneBetweenSamples) {
  // Plateaus next to steep steps: an unconstrained cubic spline overshoots here.
  const std::vector<double> t = {0.0, 0.001, 0.002, 0.0025, 0.003, 0.006, 0.0062, 0.01, 0.02};
  const std::vector<double> p = {0.0,     0.0,     100.0,   20000.0, 20010.0,
                                 20010.0, 40000.0, 41000.0, 41000.0};
  const TankCurve curve(t, p, "steps");
  double previous = curve.rise(t.front());
  const int n = 20000;
  for (int k = 1; k <= n; ++k) {
    const double tk = t.front() + (t.back() - t.front()) * k / n;
    const double value = curve.rise(tk);
    EXPECT_GE(value, previous - 1e-9) << "decreases at t = " << tk;
    EXPECT_GE(curve.riseRate(tk), -1e-6) << "negative rate at t = " << tk;
    // Each segment stays between its end samples.
    const auto upper = std::upper_bound(t.begin(), t.end(), tk);
    if (upper != t.begin() && upper != t.end()) {
      const auto i = static_cast<std::size_t>(upper - t.begin()) - 1;
      EXPECT_GE(value, p[i] - 1e-9) << "undershoot at t = " << tk;
      EXPECT_LE(value, p[i + 1] + 1e-9) << "overshoot at t = " << tk;
    }
    previous = value;
  }
}

TEST(TankCurve, RejectsTimesThatDoNotStrictlyIncrease) {
  try {
    TankCurve({0.0, 0.001, 0.001, 0.002}, {0.0, 1.0, 2.0, 3.0}, "repeated.csv");
    FAIL() << "a repeated time was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "repeated.csv");
  }
  EXPECT_THROW(TankCurve({0.0, 0.002, 0.001}, {0.0, 1.0, 2.0}, "decreasing"), InputError);
}

TEST(TankCurve, RejectsTooFewOrMismatchedSamples) {
  EXPECT_THROW(TankCurve({0.0}, {0.0}, "one"), InputError);
  EXPECT_THROW(TankCurve({}, {}, "none"), InputError);
  EXPECT_THROW(TankCurve({0.0, 0.001, 0.002}, {0.0, 1.0}, "mismatched"), InputError);
}

// --- readTankCsv ---------------------------------------------------------------------------------

TEST_F(TankCsv, MillisecondsAndSecondsGiveTheSameTimes) {
  const TankCurve ms = readTankCsv(write("ms.csv", "t_ms,rise_Pa\n0,0\n2.5,100\n10,400\n"));
  const TankCurve s = readTankCsv(write("s.csv", "t_s,rise_Pa\n0,0\n0.0025,100\n0.01,400\n"));
  const std::vector<double> expected = {0.0, 0.0025, 0.01};
  ASSERT_EQ(ms.timeS().size(), expected.size());
  ASSERT_EQ(s.timeS().size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(isNear(ms.timeS()[i], expected[i], 1e-12, 1e-15));
    EXPECT_TRUE(isNear(s.timeS()[i], expected[i], 1e-12, 1e-15));
  }
}

TEST_F(TankCsv, PressureUnitsConvertToPascal) {
  const std::pair<const char*, double> units[] = {{"rise_Pa", 1.0},
                                                  {"rise_kPa", 1e3},
                                                  {"rise_psi", kPsi},
                                                  {"rise_psig", kPsi},
                                                  {"rise_bar", 1e5}};
  for (const auto& [column, factor] : units) {
    SCOPED_TRACE(column);
    const TankCurve curve = readTankCsv(write(
        std::string(column) + ".csv", std::string("t_ms,") + column + "\n0,0\n1,2.5\n2,30\n"));
    ASSERT_EQ(curve.risePa().size(), 3u);
    EXPECT_EQ(curve.risePa()[0], 0.0);
    EXPECT_TRUE(isNear(curve.risePa()[1], 2.5 * factor, 1e-12));
    EXPECT_TRUE(isNear(curve.risePa()[2], 30.0 * factor, 1e-12));
  }
}

TEST_F(TankCsv, CommentsAndBlankLinesAreSkippedAndExtraColumnsIgnored) {
  const TankCurve curve = readTankCsv(write("commented.csv",
                                            "# a comment before the header\n"
                                            "\n"
                                            "# another one\n"
                                            "t_ms,tank_pressure_psi,note_count\n"
                                            "0,0,7\n"
                                            "# a comment between samples\n"
                                            "1,10,8\n"
                                            "\n"
                                            "2,20,9\n"));
  ASSERT_EQ(curve.timeS().size(), 3u);
  EXPECT_TRUE(isNear(curve.timeS()[2], 2e-3, 1e-12));
  EXPECT_TRUE(isNear(curve.risePa()[1], 10.0 * kPsi, 1e-12));
  EXPECT_TRUE(isNear(curve.risePa()[2], 20.0 * kPsi, 1e-12));
}

TEST_F(TankCsv, PressureColumnMayComeFirst) {
  const TankCurve curve = readTankCsv(write("swapped.csv", "p_kPa,t_ms\n0,0\n5,1\n9,3\n"));
  ASSERT_EQ(curve.timeS().size(), 3u);
  EXPECT_TRUE(isNear(curve.timeS()[2], 3e-3, 1e-12));
  EXPECT_TRUE(isNear(curve.risePa()[2], 9e3, 1e-12));
}

TEST_F(TankCsv, RiseIsRelativeToTheFirstSample) {
  // Absolute tank pressure starting at one atmosphere.
  const TankCurve curve =
      readTankCsv(write("absolute.csv", "t_ms,tank_kPa\n0,101.3\n1,150.0\n2,300.0\n"));
  ASSERT_EQ(curve.risePa().size(), 3u);
  EXPECT_EQ(curve.risePa()[0], 0.0);
  EXPECT_TRUE(isNear(curve.risePa()[1], (150.0 - 101.3) * 1e3, 1e-9));
  EXPECT_TRUE(isNear(curve.risePa()[2], (300.0 - 101.3) * 1e3, 1e-9));
}

TEST_F(TankCsv, NonNumericCellNamesFileAndLine) {
  // Line 1 comment, 2 header, 3-4 data, 5 the bad cell.
  const std::string path =
      write("bad_cell.csv", "# comment\nt_ms,rise_psi\n0,0\n1,2\n2,abc\n3,4\n");
  try {
    readTankCsv(path);
    FAIL() << "a non-numeric cell was accepted";
  } catch (const InputError& e) {
    const std::string where = path + ":5";
    ASSERT_EQ(e.field().rfind(where, 0), 0u) << e.field();
    // Not line 50, 51, …
    EXPECT_TRUE(e.field().size() == where.size() || !std::isdigit(e.field()[where.size()]))
        << e.field();
    EXPECT_NE(std::string(e.what()).find("abc"), std::string::npos) << e.what();
  }
}

TEST_F(TankCsv, PartlyNumericCellIsRejected) {
  EXPECT_THROW(readTankCsv(write("partly.csv", "t_ms,rise_psi\n0,0\n1,2.5psi\n")), InputError);
  EXPECT_THROW(readTankCsv(write("empty_cell.csv", "t_ms,rise_psi\n0,0\n1,\n")), InputError);
}

TEST_F(TankCsv, HeaderWithoutAPressureColumnIsRejected) {
  const std::string path = write("no_pressure.csv", "t_ms,force_N\n0,0\n1,2\n");
  try {
    readTankCsv(path);
    FAIL() << "a header without a pressure column was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field().rfind(path, 0), 0u) << e.field();
  }
}

TEST_F(TankCsv, HeaderWithoutATimeColumnIsRejected) {
  EXPECT_THROW(readTankCsv(write("no_time.csv", "sample,rise_psi\n0,0\n1,2\n")), InputError);
}

TEST_F(TankCsv, MissingFileIsAnInputError) {
  EXPECT_THROW(readTankCsv((dir_ / "absent.csv").string()), InputError);
}

TEST(TankCsvShipped, SyntheticCurveMatchesItsFormula) {
  const TankCurve curve = readTankCsv(ats::test::configPath("tank/bag_a_synthetic.tank.csv"));
  ASSERT_FALSE(curve.empty());
  EXPECT_EQ(curve.timeS().front(), 0.0);
  EXPECT_TRUE(isNear(curve.timeS().back(), 0.1, 1e-12));
  // At samples and between them; the file holds 9 decimals of psi.
  for (const double tMs : {0.5, 3.05, 9.0, 15.0, 22.37, 35.0, 50.0, 77.77, 99.95}) {
    SCOPED_TRACE(tMs);
    const double tS = tMs * 1e-3;
    EXPECT_TRUE(isNear(curve.rise(tS), syntheticRisePa(tS), 1e-6, 1e-4));
    // The harmonic-mean slopes of Fritsch–Carlson are first-order accurate where the rate is
    // itself nearly proportional to t (the first milliseconds): about 1 % there, far less later.
    EXPECT_TRUE(isNear(curve.riseRate(tS), syntheticRiseRatePaS(tS), tMs < 1.0 ? 0.02 : 1e-3, 1.0));
  }
  // MODEL.md §3: 50 % at 15 ms, 90 % at 35 ms (as rounded there).
  EXPECT_TRUE(isNear(curve.rise(15e-3) / (30.0 * kPsi), 0.5, 0.02));
  EXPECT_TRUE(isNear(curve.rise(35e-3) / (30.0 * kPsi), 0.9, 0.02));
}

// --- analyzeTankTest -----------------------------------------------------------------------------

// Table 1 air, from the printed constants rather than model::Gas.
constexpr double kR = 287.5;
constexpr double kCvOverR = 2.51;
constexpr double kGamma = (kCvOverR + 1.0) / kCvOverR;  // 3.51 / 2.51
constexpr double kCp = (kCvOverR + 1.0) * kR;
constexpr double kAmbientPa = 101300.0;
constexpr double kAmbientK = 300.0;

/// A hand-made curve that rises to 30 psi and stays there.
TankCurve constantRise() {
  const double rise = 30.0 * kPsi;
  return TankCurve({0.0, 0.005, 0.01, 0.02, 0.05, 0.1}, {0.0, 0.3 * rise, rise, rise, rise, rise},
                   "constant 30 psi");
}

TankTestInput sae60LitreTank() {
  TankTestInput input;
  input.tankVolumeM3 = 0.06;
  input.reservoirVolumeM3 = 0.0362;
  input.inflatorTemperatureK = 750.0;
  return input;
}

TEST(TankTest, ThirtyPsiRiseGivesTheEnergyAndTheEquivalentReservoirPressure) {
  const TankTestInput input = sae60LitreTank();
  const TankTestResult r = analyzeTankTest(constantRise(), Gas(kPaperAir), input);
  const double rise = 30.0 * kPsi;
  EXPECT_TRUE(isNear(r.peakRiseGaugePa, rise, 1e-12));
  // Eq 2: E_i = ΔP_T V_T / (γ − 1).
  const double energy = rise * input.tankVolumeM3 / (kGamma - 1.0);
  EXPECT_TRUE(isNear(r.inflatorEnergyJ, energy, 1e-9));
  EXPECT_TRUE(isNear(r.inflatorEnergyJ, 31.2e3, 0.005));  // MODEL.md §3: ≈ 31.2 kJ
  // Eq 7: P_R = E_i (γ − 1) / V_R.
  const double reservoir = energy * (kGamma - 1.0) / input.reservoirVolumeM3;
  EXPECT_TRUE(isNear(r.equivalentReservoirPressureGaugePa, reservoir, 1e-9));
  EXPECT_TRUE(isNear(r.equivalentReservoirPressureGaugePa / kPsi, 49.7, 0.002));  // ≈ 49.7 psi
}

TEST(TankTest, GivenTemperatureGivesTheMassAndTheTankTemperature) {
  const TankTestInput input = sae60LitreTank();
  const TankTestResult r = analyzeTankTest(constantRise(), Gas(kPaperAir), input);
  const double energy = 30.0 * kPsi * input.tankVolumeM3 / (kGamma - 1.0);
  // Eq 4: M_i = E_i / (c_p T_i).
  const double mass = energy / (kCp * input.inflatorTemperatureK);
  EXPECT_FALSE(r.temperatureFromMassLoss);
  EXPECT_EQ(r.inflatorTemperatureK, input.inflatorTemperatureK);
  EXPECT_TRUE(isNear(r.inflatorMassKg, mass, 1e-9));
  // The mixed tank gas obeys the ideal-gas law: P_A + ΔP_T = (m_0 + M_i) R T_T / V_T, with the
  // initial air m_0 = P_A V_T / (R T_A).
  const double initialMass = kAmbientPa * input.tankVolumeM3 / (kR * kAmbientK);
  const double tankK =
      (kAmbientPa + 30.0 * kPsi) * input.tankVolumeM3 / ((initialMass + mass) * kR);
  EXPECT_TRUE(isNear(r.peakTankTemperatureK, tankK, 1e-9));
  EXPECT_TRUE(isNear(r.peakTankTemperatureK - 273.15, 303.0, 0.01));  // MODEL.md §3: ≈ 303 °C
}

TEST(TankTest, MeasuredMassLossGivesTheTemperature) {
  TankTestInput input = sae60LitreTank();
  input.massLossKg = 0.035;
  const TankTestResult r = analyzeTankTest(constantRise(), Gas(kPaperAir), input);
  const double energy = 30.0 * kPsi * input.tankVolumeM3 / (kGamma - 1.0);
  EXPECT_TRUE(r.temperatureFromMassLoss);
  EXPECT_EQ(r.inflatorMassKg, 0.035);
  // Eq 5: T_i = E_i / (c_p M_i), regardless of the (unused) given temperature.
  EXPECT_TRUE(isNear(r.inflatorTemperatureK, energy / (kCp * 0.035), 1e-9));
  EXPECT_TRUE(isNear(r.inflatorEnergyJ, energy, 1e-9));
  const double initialMass = kAmbientPa * input.tankVolumeM3 / (kR * kAmbientK);
  const double tankK =
      (kAmbientPa + 30.0 * kPsi) * input.tankVolumeM3 / ((initialMass + 0.035) * kR);
  EXPECT_TRUE(isNear(r.peakTankTemperatureK, tankK, 1e-9));
}

TEST(TankTest, CurvePointsFollowEqs2And6) {
  // A linear rise: dΔP/dt is exact, so Ė_i = V_T/(γ−1) dΔP/dt and Ṁ_i = Ė_i/(c_p T_i) (Eq 6).
  const double rate = 3.0e6;  // Pa/s
  const std::vector<double> t = {0.0, 0.002, 0.004, 0.006, 0.008, 0.01};
  std::vector<double> p;
  for (double ti : t) {
    p.push_back(rate * ti);
  }
  const TankTestInput input = sae60LitreTank();
  const TankTestResult r = analyzeTankTest(TankCurve(t, p, "linear"), Gas(kPaperAir), input);
  ASSERT_EQ(r.curve.size(), t.size());
  const double energyPerPa = input.tankVolumeM3 / (kGamma - 1.0);
  for (std::size_t i = 0; i < t.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(r.curve[i].tS, t[i]);
    EXPECT_TRUE(isNear(r.curve[i].riseGaugePa, p[i], 1e-12));
    EXPECT_TRUE(isNear(r.curve[i].energyJ, p[i] * energyPerPa, 1e-9, 1e-9));
    if (i > 0 && i + 1 < t.size()) {
      EXPECT_TRUE(isNear(r.curve[i].massFlowKgS,
                         rate * energyPerPa / (kCp * input.inflatorTemperatureK), 1e-9));
    }
  }
  // At t = 0 the tank holds only ambient air.
  EXPECT_TRUE(isNear(r.curve.front().tankTemperatureK, kAmbientK, 1e-9));
  EXPECT_TRUE(isNear(r.curve.back().tankTemperatureK, r.peakTankTemperatureK, 1e-12));
}

TEST(TankTest, CurveThatNeverRisesIsRejected) {
  const TankTestInput input = sae60LitreTank();
  EXPECT_THROW(
      analyzeTankTest(TankCurve({0.0, 0.01, 0.02}, {0.0, 0.0, 0.0}, "flat"), Gas(kPaperAir), input),
      InputError);
  EXPECT_THROW(analyzeTankTest(TankCurve({0.0, 0.01, 0.02}, {0.0, -500.0, -900.0}, "falling"),
                               Gas(kPaperAir), input),
               InputError);
}

TEST(TankTest, NonPositiveInputsAreRejected) {
  TankTestInput noTank = sae60LitreTank();
  noTank.tankVolumeM3 = 0.0;
  EXPECT_THROW(analyzeTankTest(constantRise(), Gas(kPaperAir), noTank), InputError);
  TankTestInput noReservoir = sae60LitreTank();
  noReservoir.reservoirVolumeM3 = -0.01;
  EXPECT_THROW(analyzeTankTest(constantRise(), Gas(kPaperAir), noReservoir), InputError);
  TankTestInput noMass = sae60LitreTank();
  noMass.massLossKg = 0.0;
  EXPECT_THROW(analyzeTankTest(constantRise(), Gas(kPaperAir), noMass), InputError);
  TankTestInput noTemperature = sae60LitreTank();
  noTemperature.inflatorTemperatureK = 0.0;
  EXPECT_THROW(analyzeTankTest(constantRise(), Gas(kPaperAir), noTemperature), InputError);
}

}  // namespace
}  // namespace ats::model
