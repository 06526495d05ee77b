// The shot setup (rig/shot_setup.h, CLI.md "Setup file"): the shipped setup loads; every kind of
// bad setup file is an InputError naming its key; validateSetup reports every problem on its
// field in lab units and SI, refuses (never clamps) a setpoint above the rig limit and reports a
// bag case that cannot be used; caseForSetup writes every setup value into the bag's case; and
// setupJson reads back as the same setup.
#include "rig/shot_setup.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daq/rig_file.h"
#include "model/error.h"
#include "tests/support/cases.h"
#include "tests/support/input_error.h"
#include "tests/support/tolerance.h"

namespace ats::rig {
namespace {

namespace fs = std::filesystem;
using ats::test::configPath;
using nlohmann::json;

// Unit definitions, independent of model/units.h: 1 psi = 0.45359237 kg × 9.80665 m/s² /
// (0.0254 m)².
constexpr double kPsi = 0.45359237 * 9.80665 / (0.0254 * 0.0254);

bool contains(const std::string& text, const std::string& fragment) {
  return text.find(fragment) != std::string::npos;
}

#define EXPECT_CONTAINS(text, fragment) \
  EXPECT_TRUE(contains((text), (fragment))) << "\"" << (text) << "\" lacks \"" << (fragment) << "\""

std::string absolute(const std::string& path) {
  return fs::absolute(path).lexically_normal().string();
}

json readJson(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  return json::parse(in);
}

/// The shipped setup as a document, to mutate.
json shippedDocument() {
  return readJson(configPath("bag_a_ats.setup.json"));
}

ShotSetup parse(const json& doc) {
  return parseSetup(doc, "test.setup.json", configPath(""));
}

InputError parseError(const json& doc) {
  return test::inputErrorFrom([&] { parse(doc); });
}

/// The shipped setup with an operator: complete and allowed on the simulated rig.
ShotSetup goodSetup() {
  ShotSetup s = loadSetupFile(configPath("bag_a_ats.setup.json"));
  s.operatorName = "J. Doe";
  return s;
}

daq::RigLimits simLimits() {
  return daq::loadRigFile(configPath("sim.rig.json")).limits;
}

/// The problems of `setup` on `field`, joined (empty: none).
std::string problemsOn(const std::vector<FieldProblem>& problems, const std::string& field) {
  std::string out;
  for (const FieldProblem& p : problems) {
    if (p.field == field)
      out += (out.empty() ? "" : " | ") + p.message;
  }
  return out;
}

std::string allProblems(const std::vector<FieldProblem>& problems) {
  std::string out;
  for (const FieldProblem& p : problems)
    out += p.field + ": " + p.message + "\n";
  return out;
}

// --- the file ---------------------------------------------------------------------------------

TEST(ShotSetup, ShippedSetupLoadsWithPathsResolvedAgainstItsFolder) {
  const ShotSetup s = loadSetupFile(configPath("bag_a_ats.setup.json"));
  EXPECT_EQ(s.operatorName, "");  // deliberately empty: the CLI fills it in
  EXPECT_EQ(s.bagId, "Bag A");
  EXPECT_EQ(s.bagCasePath, absolute(configPath("bag_a_ats.case.json")));
  EXPECT_EQ(s.rigFilePath, absolute(configPath("sim.rig.json")));
  EXPECT_EQ(fs::path(s.baseDirectory), fs::path(absolute(configPath(""))).parent_path());
  EXPECT_FALSE(s.leakAreaM2.has_value());
  EXPECT_EQ(s.targetName, "small target");
  EXPECT_EQ(s.targetMassKg, 28.6);
  EXPECT_EQ(s.standoffM, 0.0);
  EXPECT_REL_NEAR(s.reservoirPressureGaugePa, 45 * kPsi, 1e-6);
  EXPECT_REL_NEAR(s.orificeDiameterM, 3.5 * 0.0254, 1e-12);
  EXPECT_EQ(s.diaphragm, "0.5 mm aluminium, scored");
  EXPECT_EQ(s.vents, "sealed (fabric leakage only)");
  EXPECT_TRUE(s.tags.empty());
}

TEST(ShotSetup, ShippedSetupIsCompleteOnceTheOperatorIsKnown) {
  const std::vector<FieldProblem> problems = validateSetup(goodSetup(), simLimits());
  EXPECT_TRUE(problems.empty()) << allProblems(problems);
}

TEST(ShotSetup, MissingFileIsAnInputErrorNamingIt) {
  const InputError e = test::inputErrorFrom([] { loadSetupFile("/nonexistent/x.setup.json"); });
  EXPECT_EQ(e.field(), "/nonexistent/x.setup.json");
  EXPECT_CONTAINS(e.detail(), "cannot open");
}

TEST(ShotSetup, UnknownKeyIsRefusedWithItsPathAndTheKeyMeant) {
  json doc = shippedDocument();
  doc["bag"]["cas"] = "bag_a_ats.case.json";
  InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "bag.cas");
  EXPECT_CONTAINS(e.detail(), "unknown key");
  EXPECT_CONTAINS(e.hint(), "bag.case");

  doc = shippedDocument();
  doc["operater"] = "J. Doe";
  e = parseError(doc);
  EXPECT_EQ(e.field(), "operater");
  EXPECT_CONTAINS(e.hint(), "'operator'");
}

TEST(ShotSetup, UnknownKeyInAFileNamesTheFileToo) {
  json doc = shippedDocument();
  doc["reservoir"]["pressure_Pa"] = 1;
  const std::string path = ::testing::TempDir() + "/shot_setup_test_unknown.setup.json";
  std::ofstream(path) << doc.dump();
  const InputError e = test::inputErrorFrom([&] { loadSetupFile(path); });
  fs::remove(path);
  EXPECT_EQ(e.field(), "reservoir.pressure_Pa");
  EXPECT_CONTAINS(e.detail(), path);
}

TEST(ShotSetup, MissingNumberIsNamedByItsFullKey) {
  json doc = shippedDocument();
  doc["target"].erase("mass_kg");
  InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "target.mass_kg");
  EXPECT_CONTAINS(e.detail(), "missing");

  doc = shippedDocument();
  doc.erase("reservoir");
  e = parseError(doc);
  EXPECT_EQ(e.field().rfind("reservoir.", 0), 0U) << e.field();
}

TEST(ShotSetup, WrongTypesAreNamed) {
  json doc = shippedDocument();
  doc["reservoir"]["pressure_gauge_Pa"] = "45 psi";
  InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "reservoir.pressure_gauge_Pa");
  EXPECT_CONTAINS(e.detail(), "expected a number");

  doc = shippedDocument();
  doc["tags"] = json::array({"series", 4});
  e = parseError(doc);
  EXPECT_EQ(e.field(), "tags[1]");

  doc = shippedDocument();
  doc["bag"] = "Bag A";
  e = parseError(doc);
  EXPECT_EQ(e.field(), "bag");
}

TEST(ShotSetup, NegativePressureIsRefusedOnItsFieldInLabUnitsAndSi) {
  json doc = shippedDocument();
  doc["reservoir"]["pressure_gauge_Pa"] = -5 * kPsi;
  const InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "reservoir.pressure_gauge_Pa");
  EXPECT_CONTAINS(e.detail(), "-5.00 psig");
  EXPECT_CONTAINS(e.detail(), "kPa");
  EXPECT_CONTAINS(e.detail(), "must be at least");

  ShotSetup s = goodSetup();
  s.reservoirPressureGaugePa = -5 * kPsi;
  const std::string problem =
      problemsOn(validateSetup(s, simLimits()), "reservoir.pressure_gauge_Pa");
  EXPECT_CONTAINS(problem, "-5.00 psig (-34.47 kPa) must be at least");
}

TEST(ShotSetup, OutOfRangeLengthsSayTheLimitInInchesAndMillimetres) {
  ShotSetup s = goodSetup();
  s.orificeDiameterM = 0.5;
  const std::string problem =
      problemsOn(validateSetup(s, simLimits()), "reservoir.orifice_diameter_m");
  EXPECT_CONTAINS(problem, "19.69 in (500.0 mm)");
  EXPECT_CONTAINS(problem, "must be at most 11.81 in (300.0 mm)");
}

TEST(ShotSetup, NotANumberIsRefused) {
  ShotSetup s = goodSetup();
  s.targetMassKg = std::numeric_limits<double>::quiet_NaN();
  const std::string problem = problemsOn(validateSetup(s, simLimits()), "target.mass_kg");
  EXPECT_CONTAINS(problem, "not a number");
}

TEST(ShotSetup, SetpointAboveTheRigLimitIsRefusedNotClamped) {
  ShotSetup s = goodSetup();
  s.reservoirPressureGaugePa = 450 * kPsi;
  const std::string problem =
      problemsOn(validateSetup(s, simLimits()), "reservoir.pressure_gauge_Pa");
  EXPECT_CONTAINS(problem,
                  "450.0 psig (3.103 MPa) is above the rig limit of 100.0 psig (689.5 kPa)");
  EXPECT_EQ(s.reservoirPressureGaugePa, 450 * kPsi);
  // The model case takes the setpoint as entered: nothing lowers it to the limit.
  EXPECT_EQ(caseForSetup(s).reservoir.pressureGaugePa, 450 * kPsi);

  // The parser does not know the rig: the file reads back what it says.
  json doc = shippedDocument();
  doc["reservoir"]["pressure_gauge_Pa"] = 450 * kPsi;
  EXPECT_EQ(parse(doc).reservoirPressureGaugePa, 450 * kPsi);
}

TEST(ShotSetup, SetpointAtTheRigLimitIsAllowed) {
  ShotSetup s = goodSetup();
  s.reservoirPressureGaugePa = simLimits().maxReservoirPressureGaugePa;
  const std::vector<FieldProblem> problems = validateSetup(s, simLimits());
  EXPECT_TRUE(problems.empty()) << allProblems(problems);
}

TEST(ShotSetup, MissingTextIsReportedOnItsField) {
  ShotSetup s = goodSetup();
  s.operatorName = "  ";
  s.targetName.clear();
  const std::vector<FieldProblem> problems = validateSetup(s, simLimits());
  EXPECT_CONTAINS(problemsOn(problems, "operator"), "missing");
  EXPECT_CONTAINS(problemsOn(problems, "target.name"), "missing");
  EXPECT_EQ(problems.size(), 2U) << allProblems(problems);

  const ShotSetup shipped = loadSetupFile(configPath("bag_a_ats.setup.json"));
  EXPECT_CONTAINS(problemsOn(validateSetup(shipped, simLimits()), "operator"), "operator");
}

TEST(ShotSetup, EveryProblemIsReportedAtOnce) {
  ShotSetup s = goodSetup();
  s.bagId.clear();
  s.targetMassKg = 0;
  s.standoffM = -0.01;
  s.leakAreaM2 = 1.0;
  const std::vector<FieldProblem> problems = validateSetup(s, simLimits());
  EXPECT_CONTAINS(problemsOn(problems, "bag.id"), "missing");
  EXPECT_CONTAINS(problemsOn(problems, "target.mass_kg"), "must be at least 0.1 kg");
  EXPECT_CONTAINS(problemsOn(problems, "target.standoff_m"), "must be at least 0.00 in (0.0 mm)");
  EXPECT_CONTAINS(problemsOn(problems, "bag.leak_area_m2"), "must be at most");
}

TEST(ShotSetup, MissingCaseFileIsReportedOnBagCase) {
  ShotSetup s = goodSetup();
  s.bagCasePath = "/nonexistent/bag_z.case.json";
  const std::vector<FieldProblem> problems = validateSetup(s, simLimits());
  ASSERT_EQ(problems.size(), 1U) << allProblems(problems);
  EXPECT_EQ(problems[0].field, "bag.case");
  EXPECT_CONTAINS(problems[0].message, "/nonexistent/bag_z.case.json");

  const InputError e = test::inputErrorFrom([&] { caseForSetup(s); });
  EXPECT_EQ(e.field(), "bag.case");
}

TEST(ShotSetup, ACaseThatIsNotACaseIsReportedOnBagCase) {
  ShotSetup s = goodSetup();
  s.bagCasePath = configPath("sim.rig.json");
  const std::vector<FieldProblem> problems = validateSetup(s, simLimits());
  ASSERT_EQ(problems.size(), 1U) << allProblems(problems);
  EXPECT_EQ(problems[0].field, "bag.case");

  s.bagCasePath = configPath("bag_a_inflator.case.json");
  const InputError e = test::inputErrorFrom([&] { caseForSetup(s); });
  EXPECT_EQ(e.field(), "bag.case");
  EXPECT_CONTAINS(e.detail(), "inflator");
}

TEST(ShotSetup, AValueTheCaseRefusesIsReportedOnTheSetupField) {
  // Within the setup's range (≤ 0.5 m) but beyond Bag A's travel of 0.396 m.
  ShotSetup s = goodSetup();
  s.standoffM = 0.45;
  const std::vector<FieldProblem> problems = validateSetup(s, simLimits());
  ASSERT_EQ(problems.size(), 1U) << allProblems(problems);
  EXPECT_EQ(problems[0].field, "target.standoff_m");
  EXPECT_CONTAINS(problems[0].message, "beyond the bag's reach");
}

TEST(ShotSetup, CaseForSetupAppliesEverySetupValue) {
  const model::Case base = test::shippedCase("bag_a_ats.case.json");
  ShotSetup s = goodSetup();
  s.targetMassKg = 40.5;
  s.standoffM = 0.1016;
  s.reservoirPressureGaugePa = 60 * kPsi;
  s.orificeDiameterM = 0.0635;
  s.leakAreaM2 = 0.002;
  const model::Case c = caseForSetup(s);
  EXPECT_EQ(c.target.massKg, 40.5);
  EXPECT_EQ(c.target.standoffM, 0.1016);
  EXPECT_EQ(c.reservoir.pressureGaugePa, 60 * kPsi);
  EXPECT_EQ(c.reservoir.orificeDiameterM, 0.0635);
  EXPECT_EQ(c.bag.leakAreaM2, 0.002);
  // The rest is the bag's case as it stands.
  EXPECT_EQ(c.reservoir.volumeM3, base.reservoir.volumeM3);
  EXPECT_EQ(c.reservoir.temperatureK, base.reservoir.temperatureK);
  EXPECT_EQ(c.bag.massKg, base.bag.massKg);
  EXPECT_EQ(c.bag.x0M, base.bag.x0M);
  EXPECT_EQ(c.gas.ambientPressurePa, base.gas.ambientPressurePa);
  EXPECT_EQ(c.sim.endTimeS, base.sim.endTimeS);

  // Without a leak area the case's own (Bag A: 0.00135 m²) stays.
  s.leakAreaM2.reset();
  EXPECT_EQ(caseForSetup(s).bag.leakAreaM2, 0.00135);
}

TEST(ShotSetup, CaseForSetupNeedsACase) {
  ShotSetup s = goodSetup();
  s.bagCasePath.clear();
  EXPECT_EQ(test::inputErrorFrom([&] { caseForSetup(s); }).field(), "bag.case");
  EXPECT_CONTAINS(problemsOn(validateSetup(s, simLimits()), "bag.case"), "missing");
}

void expectSameSetup(const ShotSetup& a, const ShotSetup& b) {
  EXPECT_EQ(a.operatorName, b.operatorName);
  EXPECT_EQ(a.bagId, b.bagId);
  EXPECT_EQ(a.bagCasePath, b.bagCasePath);
  EXPECT_EQ(a.leakAreaM2, b.leakAreaM2);
  EXPECT_EQ(a.targetName, b.targetName);
  EXPECT_EQ(a.targetMassKg, b.targetMassKg);
  EXPECT_EQ(a.standoffM, b.standoffM);
  EXPECT_EQ(a.reservoirPressureGaugePa, b.reservoirPressureGaugePa);
  EXPECT_EQ(a.orificeDiameterM, b.orificeDiameterM);
  EXPECT_EQ(a.diaphragm, b.diaphragm);
  EXPECT_EQ(a.vents, b.vents);
  EXPECT_EQ(a.notes, b.notes);
  EXPECT_EQ(a.tags, b.tags);
  EXPECT_EQ(a.rigFilePath, b.rigFilePath);
}

TEST(ShotSetup, SetupJsonReadsBackAsTheSameSetup) {
  ShotSetup s = goodSetup();
  s.leakAreaM2 = 0.0012345678901234;
  s.targetMassKg = 1.0 / 3.0;
  s.notes = "first shot \"after\" repair";
  s.tags = {"standoff series", "repeat"};
  const json stored = setupJson(s);
  // The keys the runs browser filters on.
  EXPECT_EQ(stored.at("bag").at("id"), "Bag A");
  EXPECT_EQ(stored.at("target").at("name"), "small target");
  EXPECT_EQ(stored.at("target").at("standoff_m"), s.standoffM);
  EXPECT_EQ(stored.at("reservoir").at("pressure_gauge_Pa"), s.reservoirPressureGaugePa);
  EXPECT_EQ(stored.at("reservoir").at("orifice_diameter_m"), s.orificeDiameterM);
  // Paths are stored resolved, so the record reads the same from anywhere.
  expectSameSetup(parseSetup(stored, "run 7", "/somewhere/else"), s);
  expectSameSetup(parseSetup(json::parse(stored.dump()), "run 7", ""), s);

  s.leakAreaM2.reset();
  EXPECT_FALSE(setupJson(s).at("bag").contains("leak_area_m2"));
  expectSameSetup(parseSetup(setupJson(s), "run 8", "/"), s);
}

TEST(ShotSetup, DisplayTextsCarryLabUnitsAndSi) {
  EXPECT_EQ(pressureText(45 * kPsi), "45.0 psig (310.3 kPa)");
  EXPECT_EQ(pressureText(1.2 * kPsi, 2, false), "1.20 psi (8.27 kPa)");
  EXPECT_EQ(accelerationText(2 * 9.80665), "2.00 g (19.61 m/s²)");
  EXPECT_EQ(lengthText(3.5 * 0.0254), "3.50 in (88.9 mm)");
}

}  // namespace
}  // namespace ats::rig
