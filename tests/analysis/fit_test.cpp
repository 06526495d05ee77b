#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "analysis/prediction.h"
#include "tests/analysis/simulated_shot.h"
#include "tests/support/cases.h"
#include "tests/support/input_error.h"

namespace ats::analysis {
namespace {

using nlohmann::json;

model::Case shippedAts() {
  return test::shippedCase("bag_a_ats.case.json");
}

/// A simulated shot whose bag differs from the shipped Bag A: spread 0, so the truth the rig
/// draws is exactly its (perturbed) nominal case. `perturb` changes the rig's nominal bag.
struct PerturbedShot {
  test::SimulatedShotTruth truth;
  ShotAnalysis analysis;
  model::Case startCase;  ///< the shot's case from the unperturbed shipped bag (the fit's start)
};

PerturbedShot perturbedShot(std::uint64_t seed,
                            const std::function<void(model::BagParams&)>& perturb) {
  PerturbedShot s;
  s.analysis = analyzeShot(test::simulatedShot(
      seed, 0.0, [&](hw_sim::SimSettings& settings) { perturb(settings.rig.nominal.bag); },
      &s.truth));
  s.startCase =
      caseForShot(shippedAts(), {{"target", {{"mass_kg", s.truth.nominal.target.massKg}}}},
                  s.analysis.metrics.reservoirPressureAtT0Pa);
  return s;
}

/// ξ +15 %, C_D −6 % (C_D0 with it, as the rig's spread does).
const PerturbedShot& xiCdShot() {
  static const PerturbedShot shot = perturbedShot(11, [](model::BagParams& bag) {
    bag.areaVolumeFraction *= 1.15;
    bag.dischargeChoked *= 0.94;
    bag.dischargeUnchoked *= 0.94;
  });
  return shot;
}

double truthOf(const model::Case& truth, const std::string& key) {
  const model::BagParams& bag = truth.bag;
  if (key == "bag.area_volume_fraction_xi")
    return bag.areaVolumeFraction;
  if (key == "bag.contact_volume_fraction_theta")
    return bag.contactVolumeFraction;
  if (key == "bag.a0_over_a")
    return bag.a0OverA;
  if (key == "bag.discharge_coefficient_choked")
    return bag.dischargeChoked;
  if (key == "bag.leak_area_m2")
    return bag.leakAreaM2;
  if (key == "bag.x0_m")
    return bag.x0M;
  ADD_FAILURE() << "no truth for " << key;
  return 0;
}

void printFit(const char* what, const FitResult& r, const model::Case& truth, double seconds) {
  std::printf("%s: %d iterations, %d model runs, %.3f s, cost %.4g -> %.4g, %s\n", what,
              r.iterations, r.modelRuns, seconds, r.costBefore, r.costAfter, r.stopReason.c_str());
  for (std::size_t j = 0; j < r.keys.size(); ++j) {
    const double t = truthOf(truth, r.keys[j]);
    std::printf("  %-34s %.6g ± %.3g (truth %.6g, %.2f SE)\n", r.keys[j].c_str(), r.values[j],
                r.standardErrors[j], t, (r.values[j] - t) / r.standardErrors[j]);
  }
  for (std::size_t s = 0; s < r.velocityBefore.size(); ++s) {
    std::printf("  shot %zu ISO 18571 velocity %.3f -> %.3f, P2 %.3f -> %.3f\n", s + 1,
                r.velocityBefore[s].total, r.velocityAfter[s].total, r.pressureBefore[s].total,
                r.pressureAfter[s].total);
  }
}

/// Each fitted value within 3 standard errors of the truth, and a real recovery: `closerBy` times
/// closer to the truth than the start was, for the parameters whose truth differs from the
/// start (so a fit that does not move, with huge SEs, fails).
void expectRecovered(const FitResult& r, const model::Case& truth,
                     const std::vector<FitParameter>& start, double closerBy) {
  ASSERT_EQ(r.values.size(), start.size());
  ASSERT_EQ(r.standardErrors.size(), start.size());
  for (std::size_t j = 0; j < start.size(); ++j) {
    SCOPED_TRACE(r.keys[j]);
    const double t = truthOf(truth, r.keys[j]);
    ASSERT_TRUE(std::isfinite(r.standardErrors[j]));
    EXPECT_GT(r.standardErrors[j], 0.0);
    EXPECT_LE(std::fabs(r.values[j] - t), 3 * r.standardErrors[j]);
    if (closerBy > 0 && start[j].initial != t) {
      EXPECT_LT(std::fabs(r.values[j] - t), std::fabs(start[j].initial - t) / closerBy);
    }
  }
}

void expectImproved(const FitResult& r) {
  EXPECT_LT(r.costAfter, r.costBefore);
  ASSERT_EQ(r.velocityAfter.size(), r.velocityBefore.size());
  ASSERT_EQ(r.pressureAfter.size(), r.pressureBefore.size());
  for (std::size_t s = 0; s < r.velocityBefore.size(); ++s) {
    EXPECT_GE(r.velocityAfter[s].total, r.velocityBefore[s].total);
    EXPECT_GE(r.pressureAfter[s].total, r.pressureBefore[s].total);
  }
}

template <typename F>
double secondsOf(F&& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST(FitShots, RecoversXiAndCdFromAPerturbedShot) {
  const PerturbedShot& shot = xiCdShot();
  const model::Case base = shippedAts();
  FitOptions options;
  options.parameters = {{"xi", base.bag.areaVolumeFraction, 0.1, 0.6},
                        {"cd", base.bag.dischargeChoked, 0.4, 1.0}};
  std::vector<std::string> lines;
  FitResult r;
  const double seconds = secondsOf([&] {
    r = fitShots({shot.startCase}, {shot.analysis}, options,
                 [&](const std::string& line) { lines.push_back(line); });
  });
  printFit("xi, cd", r, shot.truth.truth.deployment, seconds);
  ASSERT_EQ(r.keys, (std::vector<std::string>{"bag.area_volume_fraction_xi",
                                              "bag.discharge_coefficient_choked"}));
  expectRecovered(r, shot.truth.truth.deployment, options.parameters, 5);
  expectImproved(r);
  EXPECT_GE(r.iterations, 1);
  EXPECT_LE(r.iterations, options.maxIterations);
  EXPECT_EQ(r.stopReason.rfind("converged", 0), 0u) << r.stopReason;
  // One forward-difference Jacobian (2 runs) per iteration at least, plus the start.
  EXPECT_GE(r.modelRuns, 2 * r.iterations + 1);
  // A progress line before the first iteration and one per iteration.
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(r.iterations) + 1);
  EXPECT_EQ(lines[0].rfind("iteration 0: cost ", 0), 0u) << lines[0];
  EXPECT_NE(lines[1].find("xi="), std::string::npos) << lines[1];
  EXPECT_NE(lines[1].find("cd="), std::string::npos) << lines[1];
  // The fitted rupture time (shown in the progress) is the rig's: T0 is the first scan showing
  // the P2 rise, the diaphragm opened at the scan boundary before it.
  const std::string& last = lines.back();
  const std::size_t at = last.find("rupture 1 at T0");
  ASSERT_NE(at, std::string::npos) << last;
  const double ruptureMs = std::stod(last.substr(at + 15));
  const double truthMs =
      (static_cast<double>(*shot.truth.ruptureScan) - static_cast<double>(shot.analysis.t0.scan)) /
      shot.analysis.sampleRateHz * 1e3;
  EXPECT_NEAR(ruptureMs, truthMs, 0.01) << last;  // 1/20 of a scan
}

TEST(FitShots, FiveParametersOverTwoShots) {
  // Two shots of one perturbed bag at two fills (45 and 60 psig): different fills separate
  // the orifice (C_D) from the bag's unfolding (ξ, a₀) and venting (A_leak).
  const auto perturb = [](model::BagParams& bag) {
    bag.areaVolumeFraction *= 1.12;
    bag.a0OverA *= 0.9;
    bag.dischargeChoked *= 0.95;
    bag.dischargeUnchoked *= 0.95;
    bag.leakAreaM2 *= 1.2;
  };
  static const PerturbedShot a = perturbedShot(21, perturb);
  static const PerturbedShot b = [&] {
    PerturbedShot s;
    s.analysis = analyzeShot(test::simulatedShot(
        22, 0.0,
        [&](hw_sim::SimSettings& settings) {
          perturb(settings.rig.nominal.bag);
          settings.rig.nominal.reservoir.pressureGaugePa = 60 * 6894.757;
        },
        &s.truth));
    s.startCase =
        caseForShot(shippedAts(), {{"target", {{"mass_kg", s.truth.nominal.target.massKg}}}},
                    s.analysis.metrics.reservoirPressureAtT0Pa);
    return s;
  }();
  const model::Case base = shippedAts();
  FitOptions options;
  options.parameters = {{"xi", base.bag.areaVolumeFraction, 0.1, 0.6},
                        {"theta", base.bag.contactVolumeFraction, 0.1, 0.5},
                        {"a0", base.bag.a0OverA, 0.0, 0.5},
                        {"cd", base.bag.dischargeChoked, 0.4, 1.0},
                        {"leak", base.bag.leakAreaM2, 0.0002, 0.005}};
  FitResult r;
  const double seconds = secondsOf([&] {
    r = fitShots({a.startCase, b.startCase}, {a.analysis, b.analysis}, options);
  });
  printFit("five parameters, two shots", r, a.truth.truth.deployment, seconds);
  // θ is not perturbed and hardly shows in these shots (0 standoff): its SE is large.
  expectRecovered(r, a.truth.truth.deployment, options.parameters, 5);
  expectImproved(r);
  for (std::size_t j = 0; j < r.values.size(); ++j) {
    EXPECT_GE(r.values[j], options.parameters[j].lower);
    EXPECT_LE(r.values[j], options.parameters[j].upper);
  }
}

TEST(FitShots, UncertaintyCoversTheErrorOnNoisyShots) {
  // At ten times the rig's sensor noise the fitted values scatter by ~1 % (not ~0.1 %): the
  // reported uncertainty must grow with it. (With the independent-residual formula alone the
  // errors here were 4–9 standard errors.)
  const model::Case base = shippedAts();
  for (const std::uint64_t seed : {12u, 13u}) {
    SCOPED_TRACE(seed);
    PerturbedShot shot;
    shot.analysis = analyzeShot(test::simulatedShot(
        seed, 0.0,
        [](hw_sim::SimSettings& settings) {
          model::BagParams& bag = settings.rig.nominal.bag;
          bag.areaVolumeFraction *= 1.15;
          bag.dischargeChoked *= 0.94;
          bag.dischargeUnchoked *= 0.94;
          settings.noiseRmsVByChannel = {{"P1", 5e-3}, {"P2", 5e-3}, {"ACC", 10e-3}};
        },
        &shot.truth));
    shot.startCase =
        caseForShot(base, json::object(), shot.analysis.metrics.reservoirPressureAtT0Pa);
    FitOptions options;
    options.parameters = {{"xi", base.bag.areaVolumeFraction, 0.1, 0.6},
                          {"cd", base.bag.dischargeChoked, 0.4, 1.0}};
    const FitResult r = fitShots({shot.startCase}, {shot.analysis}, options);
    printFit("xi, cd at 10x noise", r, shot.truth.truth.deployment, 0);
    expectRecovered(r, shot.truth.truth.deployment, options.parameters, 3);
    expectImproved(r);
  }
}

TEST(FitShots, StopsAtTheIterationLimitAndFitsOneCurveAlone) {
  const PerturbedShot& shot = xiCdShot();
  const model::Case base = shippedAts();
  FitOptions options;
  options.parameters = {{"xi", base.bag.areaVolumeFraction, 0.1, 0.6},
                        {"cd", base.bag.dischargeChoked, 0.4, 1.0}};
  options.maxIterations = 1;
  const FitResult once = fitShots({shot.startCase}, {shot.analysis}, options);
  EXPECT_EQ(once.iterations, 1);
  EXPECT_EQ(once.stopReason, "stopped: the iteration limit (1) was reached");
  EXPECT_LT(once.costAfter, once.costBefore);

  // The velocity alone (P2 weight 0) still holds both parameters.
  options.maxIterations = 50;
  options.pressureWeight = 0;
  const FitResult velocity = fitShots({shot.startCase}, {shot.analysis}, options);
  printFit("xi, cd from the velocity alone", velocity, shot.truth.truth.deployment, 0);
  expectRecovered(velocity, shot.truth.truth.deployment, options.parameters, 3);
  options.velocityWeight = 0;  // and the pressure weight still 0: nothing to fit
  EXPECT_EQ(
      test::inputErrorFrom([&] { fitShots({shot.startCase}, {shot.analysis}, options); }).field(),
      "weights");
}

TEST(FitShots, StaysWithinBoundsThatExcludeTheTruth) {
  // C_D fixed at the truth, ξ's upper bound below the true ξ (0.345): the best ξ the bounds
  // allow is at that bound, and the fit must not step past it.
  const PerturbedShot& shot = xiCdShot();
  model::Case start = shot.startCase;
  start.bag.dischargeChoked = shot.truth.truth.deployment.bag.dischargeChoked;
  start.bag.dischargeUnchoked = shot.truth.truth.deployment.bag.dischargeUnchoked;
  ASSERT_GT(shot.truth.truth.deployment.bag.areaVolumeFraction, 0.34);
  FitOptions options;
  options.parameters = {{"bag.area_volume_fraction_xi", 0.25, 0.2, 0.32}};
  const FitResult r = fitShots({start}, {shot.analysis}, options);
  ASSERT_EQ(r.values.size(), 1u);
  EXPECT_LE(r.values[0], 0.32);
  EXPECT_GE(r.values[0], 0.2);
  EXPECT_GT(r.values[0], 0.319);  // pressed against the bound the truth lies beyond
  EXPECT_LT(r.costAfter, r.costBefore);
}

TEST(FitShots, RefusesAnUnknownParameterListingTheAllowedOnes) {
  const PerturbedShot& shot = xiCdShot();
  FitOptions options;
  options.parameters = {{"zeta", 0.5, 0.1, 0.9}};
  const InputError e =
      test::inputErrorFrom([&] { fitShots({shot.startCase}, {shot.analysis}, options); });
  EXPECT_EQ(e.field(), "zeta");
  const std::string message = e.what();
  for (const char* name : {"xi", "theta", "a0", "cd", "leak", "x0", "bag.area_volume_fraction_xi",
                           "bag.contact_volume_fraction_theta", "bag.a0_over_a",
                           "bag.discharge_coefficient_choked", "bag.leak_area_m2", "bag.x0_m"}) {
    EXPECT_NE(message.find(name), std::string::npos) << name << " missing from: " << message;
  }
}

TEST(FitShots, RefusesBadBoundsAndInputs) {
  const PerturbedShot& shot = xiCdShot();
  const auto refused = [&](std::vector<FitParameter> parameters) {
    FitOptions options;
    options.parameters = std::move(parameters);
    return test::inputErrorFrom([&] { fitShots({shot.startCase}, {shot.analysis}, options); });
  };
  EXPECT_EQ(refused({{"xi", 0.7, 0.1, 0.6}}).field(), "bag.area_volume_fraction_xi");  // outside
  EXPECT_EQ(refused({{"xi", 0.3, 0.6, 0.1}}).field(), "bag.area_volume_fraction_xi");  // empty
  EXPECT_EQ(refused({{"xi", 0.3, 0.1, 1.5}}).field(), "bag.area_volume_fraction_xi");  // > 1
  EXPECT_EQ(refused({{"leak", 0.001, -0.001, 0.01}}).field(), "bag.leak_area_m2");     // < 0
  // x0 must stay below the bag's travel (0.396 m), θ V_1 above V_0 (θ > 0.0094).
  EXPECT_EQ(refused({{"x0", 0.05, 0.01, 0.5}}).field(), "bag.x0_m");
  EXPECT_EQ(refused({{"theta", 0.25, 0.005, 0.5}}).field(), "bag.contact_volume_fraction_theta");
  EXPECT_EQ(
      refused({{"xi", 0.3, 0.1, 0.6}, {"bag.area_volume_fraction_xi", 0.3, 0.1, 0.6}}).field(),
      "bag.area_volume_fraction_xi");  // twice
  EXPECT_EQ(refused({}).field(), "parameters");

  FitOptions options;
  options.parameters = {{"xi", 0.3, 0.1, 0.6}};
  EXPECT_EQ(test::inputErrorFrom([&] {
              fitShots({shot.startCase, shot.startCase}, {shot.analysis}, options);
            }).field(),
            "shots");
  options.ratingEndS = 10;
  EXPECT_EQ(
      test::inputErrorFrom([&] { fitShots({shot.startCase}, {shot.analysis}, options); }).field(),
      "shot 1");
}

TEST(FitJson, CarriesTheResult) {
  FitResult r;
  r.keys = {"bag.area_volume_fraction_xi", "bag.discharge_coefficient_choked"};
  r.values = {0.34, 0.68};
  r.standardErrors = {0.002, std::numeric_limits<double>::infinity()};
  r.iterations = 4;
  r.modelRuns = 17;
  r.costBefore = 0.5;
  r.costAfter = 0.01;
  Iso18571Rating before;
  before.total = 0.7;
  Iso18571Rating after;
  after.total = 0.95;
  r.velocityBefore = {before};
  r.pressureBefore = {before};
  r.velocityAfter = {after};
  r.pressureAfter = {after};
  r.stopReason = "converged";
  r.parameters = {{"bag.area_volume_fraction_xi", 0.3, 0.15, 0.45},
                  {"bag.discharge_coefficient_choked", 0.7, 0.35, 1.0}};
  const json j = fitJson(r);
  ASSERT_EQ(j.at("parameters").size(), 2u);
  EXPECT_EQ(j["parameters"][0]["key"], "bag.area_volume_fraction_xi");
  EXPECT_EQ(j["parameters"][0]["value"], 0.34);
  EXPECT_EQ(j["parameters"][0]["standard_error"], 0.002);
  EXPECT_TRUE(j["parameters"][1]["standard_error"].is_null());  // unidentified: no finite SE
  EXPECT_EQ(j["parameters"][0]["initial"], 0.3);
  EXPECT_EQ(j["parameters"][1]["bounds"], json({0.35, 1.0}));
  EXPECT_EQ(j["iterations"], 4);
  EXPECT_EQ(j["model_runs"], 17);
  EXPECT_EQ(j["cost"]["before"], 0.5);
  EXPECT_EQ(j["cost"]["after"], 0.01);
  EXPECT_EQ(j["iso18571"]["before"][0]["velocity"]["total"], 0.7);
  EXPECT_EQ(j["iso18571"]["after"][0]["bag_pressure"]["total"], 0.95);
  EXPECT_EQ(j["stop_reason"], "converged");
}

TEST(FitParametersFrom, StartAtTheCaseWithHalfItsValueEitherSide) {
  const model::Case base = test::shippedCase("bag_a_ats.case.json");
  const auto p = fitParametersFrom("xi,bag.discharge_coefficient_choked", base);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].key, "bag.area_volume_fraction_xi");
  EXPECT_EQ(p[0].initial, base.bag.areaVolumeFraction);
  EXPECT_DOUBLE_EQ(p[0].lower, 0.5 * base.bag.areaVolumeFraction);
  EXPECT_DOUBLE_EQ(p[0].upper, 1.5 * base.bag.areaVolumeFraction);
  // C_D: 1.5 × 0.72 would pass 1, the largest a discharge coefficient may be.
  EXPECT_EQ(p[1].initial, base.bag.dischargeChoked);
  EXPECT_EQ(p[1].upper, std::min(1.0, 1.5 * base.bag.dischargeChoked));
  EXPECT_THROW(fitParametersFrom("xi,zeta", base), InputError);
  EXPECT_THROW(fitParametersFrom("", base), InputError);
}

}  // namespace
}  // namespace ats::analysis
