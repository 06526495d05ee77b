// What a stored shot yields: the channels by role for the analysis, the analysis, the model's
// prediction and its ISO 18571 rating on simulated shots, the derived and prediction records and
// their round trip through the runs list, a misfire that yields nothing without throwing, and
// the `ats shot --json` object (CLI.md).
#include "rig/shot_products.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "db/database.h"
#include "model/case_file.h"
#include "model/error.h"
#include "model/units.h"
#include "tests/db/sample_run.h"
#include "tests/support/cases.h"
#include "tests/support/simulated_run.h"

namespace ats::rig {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

model::Case atsCase() {
  return test::shippedCase("bag_a_ats.case.json");
}

/// One simulated shot per seed, made once: the shots are the expensive part of these tests.
const db::RunRecord& shot(std::uint64_t seed) {
  static std::map<std::uint64_t, db::RunRecord> runs;
  auto found = runs.find(seed);
  if (found == runs.end())
    found = runs.emplace(seed, test::simulatedRun(seed)).first;
  return found->second;
}

const ShotProducts& productsOf(std::uint64_t seed) {
  static std::map<std::uint64_t, ShotProducts> products;
  auto found = products.find(seed);
  if (found == products.end())
    found = products.emplace(seed, computeProducts(shot(seed), atsCase())).first;
  return found->second;
}

db::ChannelRecord& channelOfRole(db::RunRecord& run, const std::string& role) {
  const auto found = std::find_if(run.channels.begin(), run.channels.end(),
                                  [&](const db::ChannelRecord& c) { return c.role == role; });
  if (found == run.channels.end())
    throw std::runtime_error("the simulated run has no " + role + " channel");
  return *found;
}

/// Sets every raw count of the channel to its count at the fire scan: a flat line at its
/// pre-fire level (a reservoir still full, a bag that never filled, a target at rest).
void flatten(db::RunRecord& run, const std::string& role) {
  db::ChannelRecord& c = channelOfRole(run, role);
  const auto at = static_cast<std::size_t>(run.fireScan.value_or(run.header.pretriggerScans));
  std::fill(c.raw.begin(), c.raw.end(), c.raw.at(at));
}

/// A shot whose diaphragm never ruptured: fired, but P1, P2 and the target stay as they were.
db::RunRecord misfire() {
  db::RunRecord run = shot(1);
  flatten(run, "reservoir_pressure");
  flatten(run, "bag_pressure");
  flatten(run, "target_acceleration");
  return run;
}

// --- shotDataOf

TEST(ShotProductsShotData, TakesEachRoleFromItsChannelWhateverTheOrder) {
  db::RunRecord run;
  run.header.sampleRateHz = 2500;
  run.header.pretriggerScans = 3;
  run.fireScan = 4;
  run.header.setup = {{"target", {{"mass_kg", 34.9}}}};
  const auto channel = [](const char* name, const char* role, double sensitivity, bool invert,
                          std::vector<std::uint32_t> raw) {
    db::ChannelRecord c;
    c.name = name;
    c.role = role;
    c.scaling.polynomial = {-10, 20.0 / 65535, 0, 0};
    c.scaling.sensitivityVPerSi = sensitivity;
    c.scaling.offsetV = 0.01;
    c.scaling.invert = invert;
    c.raw = std::move(raw);
    return c;
  };
  // Not in the rig's order, with a spare and the loop-back between them.
  run.channels = {channel("ACC", "target_acceleration", 0.00102, true, {1, 9, 300, 4000, 65534}),
                  channel("FIRE", "fire_loopback", 1, false, {0, 0, 0, 60000, 60000}),
                  channel("P2", "bag_pressure", 7.25e-6, false, {32768, 33000, 34000, 35000, 1}),
                  channel("AUX", "spare", 1, false, {5, 5, 5, 5, 5}),
                  channel("P1", "reservoir_pressure", 7.3e-6, false, {40000, 41000, 2, 3, 4})};
  db::ChannelRecord imported;  // a channel that arrived as values: they are its record
  imported.role = "reservoir_pressure";
  imported.values = {1e5, 2e5, 3e5, 4e5, 5e5};

  const analysis::ShotData data = shotDataOf(run);
  EXPECT_EQ(data.sampleRateHz, 2500);
  EXPECT_EQ(data.pretriggerScans, 3u);
  ASSERT_TRUE(data.fireScan.has_value());
  EXPECT_EQ(*data.fireScan, 4u);
  EXPECT_EQ(data.targetMassKg, 34.9);
  ASSERT_EQ(data.reservoirPressurePa.size(), 5u);
  ASSERT_EQ(data.bagPressurePa.size(), 5u);
  ASSERT_EQ(data.accelerationMS2.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(data.accelerationMS2[i], run.channels[0].engineering(i)) << i;
    EXPECT_EQ(data.bagPressurePa[i], run.channels[2].engineering(i)) << i;
    EXPECT_EQ(data.reservoirPressurePa[i], run.channels[4].engineering(i)) << i;
  }
  // The polarity is the sensor record's: the inverted accelerometer reads negative for counts
  // above mid-scale.
  EXPECT_LT(data.accelerationMS2[4], 0);

  run.channels[4] = imported;
  const analysis::ShotData fromValues = shotDataOf(run);
  EXPECT_EQ(fromValues.reservoirPressurePa, imported.values);
}

TEST(ShotProductsShotData, MissingChannelsAndFieldsAreEmptyOrZero) {
  db::RunRecord run;
  run.header.sampleRateHz = 5000;
  run.header.pretriggerScans = -5;  // as a corrupt import could carry it
  const analysis::ShotData data = shotDataOf(run);
  EXPECT_TRUE(data.reservoirPressurePa.empty());
  EXPECT_TRUE(data.bagPressurePa.empty());
  EXPECT_TRUE(data.accelerationMS2.empty());
  EXPECT_FALSE(data.fireScan.has_value());
  EXPECT_EQ(data.pretriggerScans, 0u);
  EXPECT_EQ(data.targetMassKg, 0);
}

TEST(ShotProductsShotData, CarriesTheSimulatedShotsRateFireAndMass) {
  const db::RunRecord& run = shot(1);
  const analysis::ShotData data = shotDataOf(run);
  ASSERT_TRUE(run.fireScan.has_value());
  EXPECT_EQ(data.fireScan, static_cast<std::size_t>(*run.fireScan));
  EXPECT_EQ(data.sampleRateHz, run.header.sampleRateHz);
  EXPECT_EQ(data.pretriggerScans, static_cast<std::size_t>(run.header.pretriggerScans));
  EXPECT_EQ(data.targetMassKg, run.header.setup["target"]["mass_kg"].get<double>());
  EXPECT_EQ(data.bagPressurePa.size(), run.scanCount());
  EXPECT_EQ(data.bagPressurePa[100], run.channel("P2")->engineering(100));
  EXPECT_EQ(data.reservoirPressurePa[100], run.channel("P1")->engineering(100));
  EXPECT_EQ(data.accelerationMS2[2000], run.channel("ACC")->engineering(2000));
}

// --- computeProducts on simulated shots

class ShotProductsSimulated : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(ShotProductsSimulated, AnalysedPredictedAndRatedInThePhysicalBands) {
  const ShotProducts& p = productsOf(GetParam());
  EXPECT_TRUE(p.problems.empty()) << p.problems.front();
  ASSERT_TRUE(p.analysis.has_value());
  ASSERT_TRUE(p.prediction.has_value());
  // The paper's calibrated shot (Figs 18-20): about 22 ft/s measured and 23.1 ft/s from the
  // model. The simulated rig spreads its shots by their fill and plunger (≈ ±10 %), so the
  // measurement is held to 22 ft/s ± 15 % and the model, which starts from the P1 measured at
  // T0, to 23.1 ft/s ± 10 % and to within 15 % of the measurement.
  const double measured = units::mPerSToFtPerS(p.analysis->metrics.peakTargetVelocityMS);
  EXPECT_GT(measured, 22.0 * 0.85);
  EXPECT_LT(measured, 22.0 * 1.15);
  const double model = units::mPerSToFtPerS(p.prediction->peakTargetVelocityMS);
  EXPECT_GT(model, 23.1 * 0.9);
  EXPECT_LT(model, 23.1 * 1.1);
  EXPECT_LT(std::fabs(model - measured), 0.15 * measured);
  // T0 is the rupture seen in P2, after the fire.
  EXPECT_EQ(p.analysis->t0.source, analysis::T0Source::BagPressureRise);
  EXPECT_GT(p.analysis->t0.scan, static_cast<std::size_t>(*shot(GetParam()).fireScan));
  // The model started from the P1 measured at T0, not the setpoint.
  EXPECT_EQ(p.prediction->deployment.reservoir.pressureGaugePa,
            p.analysis->metrics.reservoirPressureAtT0Pa);
  for (const auto* r : {&p.prediction->velocityRating, &p.prediction->bagPressureRating}) {
    EXPECT_GE(r->total, 0.0);
    EXPECT_LE(r->total, 1.0);
  }
  // The simulator is the model's physics: its velocity is rated better than fair.
  EXPECT_GE(p.prediction->velocityRating.total, 0.58);
}

INSTANTIATE_TEST_SUITE_P(ShotProductsSeeds, ShotProductsSimulated, ::testing::Values(1u, 2u));

TEST(ShotProducts, OptionsReachTheAnalysisAndTheDerivedRecordNamesThem) {
  analysis::AnalysisOptions options;
  options.cfc = 60;
  options.variant = analysis::CfcVariant::Iso6487;
  const ShotProducts p = computeProducts(shot(1), atsCase(), options);
  ASSERT_TRUE(p.analysis.has_value());
  EXPECT_EQ(p.analysis->options.cfc, 60);
  const db::DerivedRecord d = derivedRecordOf(p);
  EXPECT_EQ(d.filterClass, "CFC60");
  EXPECT_EQ(d.filterVariant, "iso6487");
  EXPECT_EQ(d.metrics["cfc"], 60);
}

// --- the records

TEST(ShotProducts, DerivedRecordHoldsWhatTheRunsListReads) {
  const ShotProducts& p = productsOf(1);
  ASSERT_TRUE(p.analysis && p.prediction);
  const db::DerivedRecord d = derivedRecordOf(p);
  EXPECT_EQ(d.producer, kAnalysisProducer);
  EXPECT_EQ(d.producer.rfind("ats_analysis ", 0), 0u) << d.producer;
  EXPECT_EQ(d.filterClass, "CFC180");
  EXPECT_EQ(d.filterVariant, "j211");
  const json& m = d.metrics;
  ASSERT_TRUE(m.contains(json::json_pointer("/peak_target_velocity_m_s")));
  ASSERT_TRUE(m.contains(json::json_pointer("/iso18571/velocity")));
  EXPECT_EQ(m["peak_target_velocity_m_s"].get<double>(), p.analysis->metrics.peakTargetVelocityMS);
  EXPECT_EQ(m["/iso18571/velocity"_json_pointer].get<double>(), p.prediction->velocityRating.total);
  EXPECT_EQ(m["/iso18571/bag_pressure"_json_pointer].get<double>(),
            p.prediction->bagPressureRating.total);
  EXPECT_EQ(m["model_peak_target_velocity_m_s"].get<double>(), p.prediction->peakTargetVelocityMS);
  // The analysis' own keys are all there (CLI.md `ats analyze`).
  for (const char* key : {"time_of_peak_target_velocity_s", "t0_s", "cfc", "variant"})
    EXPECT_TRUE(m.contains(key)) << key;
}

TEST(ShotProducts, PredictionRecordHasItsSeriesRowsAndTheCaseItRan) {
  const ShotProducts& p = productsOf(1);
  ASSERT_TRUE(p.prediction.has_value());
  const db::PredictionRecord r = predictionRecordOf(p);
  EXPECT_EQ(r.modelVersion, kModelVersion);
  const std::vector<std::string> columns = {"t_s", "p_reservoir_gauge_Pa", "p_bag_gauge_Pa",
                                            "v_target_m_s"};
  ASSERT_EQ(r.columns, columns);
  const std::size_t rows = p.prediction->timeS.size();
  ASSERT_GT(rows, 100u);
  ASSERT_EQ(r.series.size(), rows * columns.size());
  EXPECT_EQ(r.series[0], 0.0);  // from T0
  for (std::size_t i = 1; i < rows; ++i)
    ASSERT_GT(r.series[i * 4], r.series[(i - 1) * 4]) << "t_s not increasing at row " << i;
  for (std::size_t i = 0; i < rows; i += 97) {
    EXPECT_EQ(r.series[i * 4 + 1], p.prediction->reservoirPressurePa[i]);
    EXPECT_EQ(r.series[i * 4 + 2], p.prediction->bagPressurePa[i]);
    EXPECT_EQ(r.series[i * 4 + 3], p.prediction->velocityMS[i]);
  }
  EXPECT_EQ(r.summary["peak_target_velocity_m_s"].get<double>(),
            p.prediction->peakTargetVelocityMS);
  EXPECT_EQ(r.summary["/iso18571/velocity"_json_pointer].get<double>(),
            p.prediction->velocityRating.total);

  // The parameters are a case file that reproduces the deployment that was run.
  const model::Case c = model::parseCase(r.parameters, ".");
  const model::Case& d = p.prediction->deployment;
  EXPECT_EQ(c.reservoir.pressureGaugePa, d.reservoir.pressureGaugePa);
  EXPECT_EQ(c.reservoir.orificeDiameterM, d.reservoir.orificeDiameterM);
  EXPECT_EQ(c.reservoir.volumeM3, d.reservoir.volumeM3);
  EXPECT_EQ(c.target.massKg, d.target.massKg);
  EXPECT_EQ(c.target.standoffM, d.target.standoffM);
  EXPECT_EQ(c.bag.x0M, d.bag.x0M);
  EXPECT_EQ(c.bag.leakAreaM2, d.bag.leakAreaM2);
  EXPECT_EQ(c.bag.fabric.youngsModulusPa, d.bag.fabric.youngsModulusPa);
  EXPECT_EQ(c.gas.cvOverR, d.gas.cvOverR);
  EXPECT_EQ(c.sim.endTimeS, d.sim.endTimeS);
  EXPECT_EQ(c.sim.maxSteps, d.sim.maxSteps);
}

TEST(ShotProducts, StoredProductsShowInTheRunsList) {
  db::test::ScratchDir dir;
  db::Database database = db::Database::open(dir.path("runs.sqlite"));
  db::RunStore store(database);
  const std::int64_t id = store.insertRun(shot(1));
  const ShotProducts& p = productsOf(1);
  storeProducts(store, id, p);

  const auto list = store.list({});
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].id, id);
  ASSERT_TRUE(list[0].peakVelocityMS.has_value());
  ASSERT_TRUE(list[0].score.has_value());
  EXPECT_EQ(*list[0].peakVelocityMS, p.analysis->metrics.peakTargetVelocityMS);
  EXPECT_EQ(*list[0].score, p.prediction->velocityRating.total);

  const auto predictions = store.predictions(id);
  ASSERT_EQ(predictions.size(), 1u);
  EXPECT_EQ(predictions[0].series, predictionRecordOf(p).series);
  EXPECT_EQ(predictions[0].modelVersion, kModelVersion);
  const auto derived = store.derived(id);
  ASSERT_EQ(derived.size(), 1u);
  EXPECT_EQ(derived[0].filterClass, "CFC180");
}

// --- what cannot be analysed

TEST(ShotProducts, AMisfireYieldsProblemsNotProductsAndStoresNothing) {
  const db::RunRecord run = misfire();
  const ShotProducts p = computeProducts(run, atsCase());
  EXPECT_FALSE(p.analysis.has_value());
  EXPECT_FALSE(p.prediction.has_value());
  ASSERT_EQ(p.problems.size(), 1u);
  EXPECT_EQ(p.problems[0].rfind("no T0: ", 0), 0u) << p.problems[0];
  EXPECT_NE(p.problems[0].find("P2 shows no sustained rise"), std::string::npos) << p.problems[0];
  EXPECT_NE(p.problems[0].find("P1 did not fall"), std::string::npos) << p.problems[0];
  EXPECT_NE(p.problems[0].find("the reservoir did not empty"), std::string::npos) << p.problems[0];

  db::test::ScratchDir dir;
  db::Database database = db::Database::open(dir.path("runs.sqlite"));
  db::RunStore store(database);
  const std::int64_t id = store.insertRun(run);
  EXPECT_NO_THROW(storeProducts(store, id, p));
  EXPECT_TRUE(store.derived(id).empty());
  EXPECT_TRUE(store.predictions(id).empty());
  const auto list = store.list({});
  ASSERT_EQ(list.size(), 1u);
  EXPECT_FALSE(list[0].peakVelocityMS.has_value());
  EXPECT_FALSE(list[0].score.has_value());

  const json j = shotJson(run, p);
  EXPECT_TRUE(j["peak_target_velocity_m_s"].is_null());
  EXPECT_TRUE(j["model_peak_target_velocity_m_s"].is_null());
  EXPECT_TRUE(j["iso18571"]["velocity"].is_null());
  EXPECT_TRUE(j["iso18571"]["bag_pressure"].is_null());
  EXPECT_TRUE(j["t0_s"].is_null());
  EXPECT_EQ(j["problems"], json(p.problems));
  EXPECT_THROW(derivedRecordOf(p), Error);
  EXPECT_THROW(predictionRecordOf(p), Error);
}

TEST(ShotProducts, WithoutAFireScanAFlatP2IsNoT0InTheAnalysisOwnWords) {
  db::RunRecord run = misfire();
  run.fireScan.reset();
  run.fireScanSource = "none";
  const ShotProducts p = computeProducts(run, atsCase());
  EXPECT_FALSE(p.analysis.has_value());
  ASSERT_EQ(p.problems.size(), 1u);
  EXPECT_EQ(p.problems[0].rfind("no T0: P2 shows no sustained rise", 0), 0u) << p.problems[0];
  EXPECT_NE(p.problems[0].find("no fire scan"), std::string::npos) << p.problems[0];
}

TEST(ShotProducts, ADeadP2WithARuptureIsAnalysedFromTheFireAndSaysSo) {
  db::RunRecord run = shot(1);
  flatten(run, "bag_pressure");  // P1 still falls: the diaphragm did rupture
  const ShotProducts p = computeProducts(run, atsCase());
  ASSERT_TRUE(p.analysis.has_value());
  EXPECT_EQ(p.analysis->t0.source, analysis::T0Source::FirePlusDelay);
  ASSERT_FALSE(p.problems.empty());
  EXPECT_EQ(p.problems[0].rfind("T0 estimated: ", 0), 0u) << p.problems[0];
  EXPECT_NE(p.problems[0].find("P2 channel may be dead"), std::string::npos) << p.problems[0];
  EXPECT_TRUE(p.prediction.has_value());
}

TEST(ShotProducts, AMissingChannelIsAProblemNotAnException) {
  db::RunRecord run = shot(1);
  run.channels.erase(std::remove_if(run.channels.begin(), run.channels.end(),
                                    [](const db::ChannelRecord& c) { return c.name == "ACC"; }),
                     run.channels.end());
  ShotProducts p;
  ASSERT_NO_THROW(p = computeProducts(run, atsCase()));
  EXPECT_FALSE(p.analysis.has_value());
  ASSERT_EQ(p.problems.size(), 1u);
  EXPECT_EQ(p.problems[0].rfind("no analysis: ", 0), 0u) << p.problems[0];
  EXPECT_NE(p.problems[0].find("acceleration"), std::string::npos) << p.problems[0];
}

TEST(ShotProducts, WithoutP1TheAnalysisStandsAndThePredictionIsAProblem) {
  db::RunRecord run = shot(1);
  run.channels.erase(run.channels.begin());  // P1
  ASSERT_EQ(run.channel("P1"), nullptr);
  const ShotProducts p = computeProducts(run, atsCase());
  ASSERT_TRUE(p.analysis.has_value());
  EXPECT_FALSE(p.prediction.has_value());
  ASSERT_EQ(p.problems.size(), 1u);
  EXPECT_EQ(p.problems[0].rfind("no model prediction: ", 0), 0u) << p.problems[0];
  EXPECT_NE(p.problems[0].find("P1"), std::string::npos) << p.problems[0];
}

TEST(ShotProducts, ACaseThatCannotPredictAShotLeavesTheAnalysisStored) {
  // An inflator case has no reservoir for the measured P1 to fill.
  const ShotProducts p = computeProducts(shot(1), test::shippedCase("bag_a_inflator.case.json"));
  ASSERT_TRUE(p.analysis.has_value());
  EXPECT_FALSE(p.prediction.has_value());
  ASSERT_EQ(p.problems.size(), 1u);
  EXPECT_EQ(p.problems[0].rfind("no model prediction: ", 0), 0u) << p.problems[0];

  const db::DerivedRecord d = derivedRecordOf(p);
  EXPECT_TRUE(d.metrics["model_peak_target_velocity_m_s"].is_null());
  EXPECT_TRUE(d.metrics["/iso18571/velocity"_json_pointer].is_null());

  db::test::ScratchDir dir;
  db::Database database = db::Database::open(dir.path("runs.sqlite"));
  db::RunStore store(database);
  const std::int64_t id = store.insertRun(shot(1));
  storeProducts(store, id, p);
  EXPECT_TRUE(store.predictions(id).empty());
  const auto list = store.list({});
  ASSERT_EQ(list.size(), 1u);
  ASSERT_TRUE(list[0].peakVelocityMS.has_value());
  EXPECT_EQ(*list[0].peakVelocityMS, p.analysis->metrics.peakTargetVelocityMS);
  EXPECT_FALSE(list[0].score.has_value());
}

// --- `ats shot --json`

TEST(ShotProductsJson, HasTheKeysOfCliMdWithTheRecordsOwnValues) {
  db::RunRecord run = shot(1);
  run.id = 42;
  run.counters = {{"overruns", 0}, {"saturated.P2", 3}};
  const ShotProducts& p = productsOf(1);
  const json j = shotJson(run, p);

  EXPECT_EQ(j["run_id"], 42);
  EXPECT_EQ(j["status"], "complete");
  EXPECT_EQ(j["sample_rate_Hz"].get<double>(), run.header.sampleRateHz);
  EXPECT_EQ(j["samples_per_channel"].get<std::size_t>(), run.channels[0].raw.size());
  EXPECT_EQ(j["pretrigger_samples"].get<std::int64_t>(), run.header.pretriggerScans);
  EXPECT_EQ(j["channels"], json({"P1", "P2", "ACC"}));
  EXPECT_EQ(j["peak_target_velocity_m_s"].get<double>(), p.analysis->metrics.peakTargetVelocityMS);
  EXPECT_EQ(j["model_peak_target_velocity_m_s"].get<double>(), p.prediction->peakTargetVelocityMS);
  EXPECT_EQ(j["iso18571"]["velocity"].get<double>(), p.prediction->velocityRating.total);
  EXPECT_EQ(j["iso18571"]["bag_pressure"].get<double>(), p.prediction->bagPressureRating.total);
  EXPECT_EQ(j["t0_s"].get<double>(),
            static_cast<double>(p.analysis->t0.scan) / run.header.sampleRateHz);
  EXPECT_EQ(j["fire_scan"].get<std::int64_t>(), *run.fireScan);
  EXPECT_EQ(j["counters"], json({{"overruns", 0}, {"saturated.P2", 3}}));
  EXPECT_EQ(j["problems"], json::array());
}

TEST(ShotProductsJson, StatusIsTheRunsWord) {
  db::RunRecord run = misfire();
  run.status = db::RunStatus::Misfire;
  const json j = shotJson(run, ShotProducts{});
  EXPECT_EQ(j["status"], "misfire");
  EXPECT_TRUE(j["peak_target_velocity_m_s"].is_null());
}

}  // namespace
}  // namespace ats::rig
