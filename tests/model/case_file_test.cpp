// Case files (CLI.md "Files", "Case keys that scripts rely on"): the shipped cases load with the
// values their descriptions state, `--set` overrides work, and every kind of bad document is an
// InputError that names the offending dotted key.
#include "model/case_file.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "model/error.h"
#include "model/parameters.h"
#include "tests/support/cases.h"
#include "tests/support/input_error.h"
#include "tests/support/log_guard.h"
#include "tests/support/tolerance.h"

namespace ats::model {
namespace {

using ats::test::configPath;
using ats::test::shippedCase;
using nlohmann::json;

// Unit definitions, independent of model/units.h: 1 in = 25.4 mm, 1 lbf = 0.45359237 kg × g_n.
constexpr double kInch = 0.0254;
constexpr double kPsi = 0.45359237 * 9.80665 / (kInch * kInch);

json readJson(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  return json::parse(in);
}

/// A shipped case document as parsed JSON (the bag still a file reference).
json shippedDocument(const std::string& name) {
  return readJson(configPath(name));
}

/// The calibrated ATS case with its bag parameter set spliced in, so bag keys can be mutated.
json inlinedAtsDocument() {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["bag"] = readJson(configPath("bags/bag_a.bag.json"));
  return doc;
}

Case parse(const json& doc, const std::vector<std::string>& overrides = {}) {
  return parseCase(doc, configPath(""), overrides);
}

/// Parses `doc` expecting an InputError; returns it (a default one after a recorded failure).
InputError parseError(const json& doc, const std::vector<std::string>& overrides = {}) {
  return test::inputErrorFrom([&] { parse(doc, overrides); });
}

// --- the shipped cases ---------------------------------------------------------------------------

TEST(CaseFile, CalibratedAtsCaseLoadsWithItsStatedValues) {
  const Case c = shippedCase("bag_a_ats.case.json");
  EXPECT_EQ(c.source, Source::Reservoir);
  // "45 psig reservoir of 36.2 L, 3.5 in orifice, small target (28.6 kg) at 0 in standoff"
  EXPECT_REL_NEAR(c.reservoir.pressureGaugePa, 45.0 * kPsi, 1e-8);
  EXPECT_REL_NEAR(c.reservoir.pressureGaugePa, 310264.08, 1e-9);
  EXPECT_REL_NEAR(c.reservoir.orificeDiameterM, 3.5 * kInch, 1e-12);
  EXPECT_REL_NEAR(c.reservoir.volumeM3, 36.2e-3, 1e-12);
  EXPECT_REL_NEAR(c.reservoir.temperatureK, 300.0, 1e-12);
  EXPECT_TRUE(c.reservoir.jetImpingement);
  EXPECT_REL_NEAR(c.target.massKg, 28.6, 1e-12);
  EXPECT_EQ(c.target.standoffM, 0.0);
  EXPECT_TRUE(c.target.present);
  EXPECT_EQ(c.target.spineMassKg, 0.0);
  EXPECT_REL_NEAR(c.sim.endTimeS, 0.15, 1e-12);
  EXPECT_REL_NEAR(c.sim.outputRateHz, 5000.0, 1e-12);
  EXPECT_REL_NEAR(c.sim.relativeTolerance, 1e-7, 1e-12);
  // Table 1 air, as printed.
  EXPECT_EQ(c.gas.ambientPressurePa, 101300.0);
  EXPECT_EQ(c.gas.ambientTemperatureK, 300.0);
  EXPECT_EQ(c.gas.gasConstantJPerKgK, 287.5);
  EXPECT_EQ(c.gas.cvOverR, 2.51);
}

TEST(CaseFile, BagFileReferenceResolvesToTheParameterSet) {
  const json bag = readJson(configPath("bags/bag_a.bag.json"));
  const Case c = shippedCase("bag_a_ats.case.json");
  EXPECT_EQ(c.bag.name, bag["name"].get<std::string>());
  EXPECT_EQ(c.bag.name, "Bag A");
  EXPECT_EQ(c.bag.massKg, bag["mass_kg"].get<double>());
  EXPECT_EQ(c.bag.leakAreaM2, bag["leak_area_m2"].get<double>());
  EXPECT_EQ(c.bag.dischargeChoked, bag["discharge_coefficient_choked"].get<double>());
  EXPECT_EQ(c.bag.dischargeUnchoked, bag["discharge_coefficient_unchoked"].get<double>());
  EXPECT_EQ(c.bag.initialVolumeM3, bag["initial_volume_m3"].get<double>());
  EXPECT_EQ(c.bag.initialAreaM2, bag["initial_area_m2"].get<double>());
  EXPECT_EQ(c.bag.deployedVolumeM3, bag["deployed_volume_m3"].get<double>());
  EXPECT_EQ(c.bag.deployedAreaM2, bag["deployed_area_m2"].get<double>());
  EXPECT_EQ(c.bag.travelM, bag["travel_m"].get<double>());
  EXPECT_EQ(c.bag.maxContactAreaM2, bag["max_contact_area_m2"].get<double>());
  EXPECT_EQ(c.bag.a0OverA, bag["a0_over_a"].get<double>());
  EXPECT_EQ(c.bag.areaVolumeFraction, bag["area_volume_fraction_xi"].get<double>());
  EXPECT_EQ(c.bag.contactVolumeFraction, bag["contact_volume_fraction_theta"].get<double>());
  EXPECT_EQ(c.bag.x0M, bag["x0_m"].get<double>());
  EXPECT_EQ(c.bag.contactAreaFraction, bag["contact_area_fraction_kappa"].get<double>());
  EXPECT_EQ(c.bag.fabric.youngsModulusPa, bag["fabric"]["youngs_modulus_Pa"].get<double>());
  EXPECT_EQ(c.bag.fabric.thicknessM, bag["fabric"]["thickness_m"].get<double>());
  EXPECT_EQ(c.bag.fabric.poissonRatio, bag["fabric"]["poisson_ratio"].get<double>());
  EXPECT_EQ(c.bag.fabric.stretchFormula, StretchFormula::Membrane);
}

TEST(CaseFile, InlinedBagGivesTheSameCaseAsTheFileReference) {
  const Case fromFile = shippedCase("bag_a_ats.case.json");
  const Case inlined = parse(inlinedAtsDocument());
  EXPECT_EQ(inlined.bag.name, fromFile.bag.name);
  EXPECT_EQ(inlined.bag.x0M, fromFile.bag.x0M);
  EXPECT_EQ(inlined.bag.travelM, fromFile.bag.travelM);
  EXPECT_EQ(inlined.bag.fabric.thicknessM, fromFile.bag.fabric.thicknessM);
}

TEST(CaseFile, InflatorCaseLoadsItsTankCurve) {
  const Case c = shippedCase("bag_a_inflator.case.json");
  EXPECT_EQ(c.source, Source::Inflator);
  EXPECT_REL_NEAR(c.inflator.temperatureK, 750.0, 1e-12);
  EXPECT_REL_NEAR(c.inflator.tankVolumeM3, 0.06, 1e-12);
  ASSERT_FALSE(c.inflator.tankCurve.empty());
  // The synthetic curve of MODEL.md §3 at its last sample, 100 ms: 30 psi [1 − (1+u) e^(−u)].
  const double u = 100.0 / 9.0;
  EXPECT_REL_NEAR(c.inflator.tankCurve.timeS().back(), 0.1, 1e-9);
  EXPECT_REL_NEAR(c.inflator.tankCurve.risePa().back(), 30.0 * kPsi * (1 - (1 + u) * std::exp(-u)),
                  1e-7);
  EXPECT_EQ(c.inflator.tankCurve.risePa().front(), 0.0);
  EXPECT_REL_NEAR(c.target.massKg, 28.6, 1e-12);
}

TEST(CaseFile, ProximityCasesLoadWithTheirStandoffs) {
  const std::pair<const char*, double> cases[] = {{"proximity_00in.case.json", 0.0},
                                                  {"proximity_04in.case.json", 4.0},
                                                  {"proximity_10in.case.json", 10.0}};
  for (const auto& [name, standoffInch] : cases) {
    SCOPED_TRACE(name);
    const Case c = shippedCase(name);
    EXPECT_EQ(c.source, Source::Reservoir);
    EXPECT_REL_NEAR(c.reservoir.pressureGaugePa, 65.0 * kPsi, 1e-8);
    EXPECT_REL_NEAR(c.reservoir.orificeDiameterM, 2.5 * kInch, 1e-12);
    EXPECT_REL_NEAR(c.reservoir.volumeM3, 36e-3, 1e-12);
    EXPECT_REL_NEAR(c.target.massKg, 34.9, 1e-12);
    EXPECT_TRUE(ats::test::isNear(c.target.standoffM, standoffInch * kInch, 1e-12, 1e-15));
  }
}

TEST(CaseFile, EveryCaseKeyOfTheCliContractIsInTheSchema) {
  const std::vector<std::string> help = caseKeyHelp();
  for (const char* key :
       {"source", "reservoir.volume_m3", "reservoir.pressure_gauge_Pa", "reservoir.temperature_K",
        "reservoir.orifice_diameter_m", "bag.leak_area_m2", "target.mass_kg", "target.standoff_m",
        "inflator.temperature_K", "sim.t_end_s"}) {
    const std::string entry = std::string(key) + "  ";
    EXPECT_TRUE(std::any_of(help.begin(), help.end(), [&](const std::string& line) {
      return line.rfind(entry, 0) == 0;
    })) << key;
  }
}

TEST(CaseFile, ReservoirCaseNeedsNoInflatorSection) {
  json doc = shippedDocument("bag_a_ats.case.json");
  ASSERT_FALSE(doc.contains("inflator"));
  const Case c = parse(doc);
  EXPECT_EQ(c.source, Source::Reservoir);
  EXPECT_TRUE(c.inflator.tankCurve.empty());
}

TEST(CaseFile, InflatorCaseNeedsNoReservoirSectionButItsInflatorKeys) {
  json doc = shippedDocument("bag_a_inflator.case.json");
  ASSERT_FALSE(doc.contains("reservoir"));
  EXPECT_NO_THROW(parse(doc));
  doc["inflator"].erase("temperature_K");
  EXPECT_EQ(parseError(doc).field(), "inflator.temperature_K");
}

// --- `--set` overrides ---------------------------------------------------------------------------

TEST(CaseFile, SetOverridesANumber) {
  const Case c = shippedCase("bag_a_ats.case.json", {"reservoir.pressure_gauge_Pa=2.5e5"});
  EXPECT_EQ(c.reservoir.pressureGaugePa, 2.5e5);
}

TEST(CaseFile, SetOverridesABoolean) {
  const Case c = shippedCase("bag_a_ats.case.json", {"reservoir.jet_impingement=false"});
  EXPECT_FALSE(c.reservoir.jetImpingement);
}

TEST(CaseFile, SetOverridesAStringBareOrQuoted) {
  EXPECT_EQ(shippedCase("bag_a_ats.case.json", {"bag.fabric.stretch_formula=paper"})
                .bag.fabric.stretchFormula,
            StretchFormula::Paper);
  EXPECT_EQ(shippedCase("bag_a_ats.case.json", {"bag.name=\"Bag B\""}).bag.name, "Bag B");
}

TEST(CaseFile, SetOverridesAKeyInsideAReferencedBagFileAndMayRepeat) {
  const Case c = shippedCase("bag_a_ats.case.json",
                             {"bag.x0_m=0.05", "target.standoff_m=0.1", "target.standoff_m=0.2"});
  EXPECT_EQ(c.bag.x0M, 0.05);
  EXPECT_EQ(c.target.standoffM, 0.2);  // the last assignment wins
  // The rest of the bag still comes from the file.
  EXPECT_EQ(c.bag.name, "Bag A");
}

TEST(CaseFile, SetAddsAnOptionalKeyAbsentFromTheFile) {
  const Case c = shippedCase("bag_a_ats.case.json", {"target.spine_mass_kg=4.5"});
  EXPECT_EQ(c.target.spineMassKg, 4.5);
}

TEST(CaseFile, SetRejectsAnUnknownKey) {
  try {
    shippedCase("bag_a_ats.case.json", {"reservoir.presure_gauge_Pa=3e5"});
    FAIL() << "an unknown --set key was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "reservoir.presure_gauge_Pa");
    EXPECT_NE(e.hint().find("reservoir.pressure_gauge_Pa"), std::string::npos) << e.hint();
  }
}

TEST(CaseFile, SetRejectsMalformedAssignments) {
  for (const char* bad : {"reservoir.pressure_gauge_Pa", "=3e5", ""}) {
    SCOPED_TRACE(bad);
    try {
      shippedCase("bag_a_ats.case.json", {bad});
      FAIL() << "a malformed --set was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "--set");
    }
  }
}

TEST(CaseFile, SetValueIsValidatedLikeTheFile) {
  try {
    shippedCase("bag_a_ats.case.json", {"bag.leak_area_m2=-0.01"});
    FAIL() << "a negative leak area from --set was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "bag.leak_area_m2");
  }
  try {
    shippedCase("bag_a_ats.case.json", {"reservoir.jet_impingement=yes"});
    FAIL() << "a string for a boolean key was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "reservoir.jet_impingement");
  }
}

// --- bad documents -------------------------------------------------------------------------------

TEST(CaseFile, MissingKeyIsNamed) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["reservoir"].erase("orifice_diameter_m");
  const InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "reservoir.orifice_diameter_m");
  EXPECT_NE(std::string(e.what()).find("reservoir.orifice_diameter_m"), std::string::npos);
}

TEST(CaseFile, MissingKeyInsideTheBagIsNamed) {
  json doc = inlinedAtsDocument();
  doc["bag"].erase("travel_m");
  EXPECT_EQ(parseError(doc).field(), "bag.travel_m");
}

TEST(CaseFile, MissingSourceIsNamed) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc.erase("source");
  EXPECT_EQ(parseError(doc).field(), "source");
}

TEST(CaseFile, UnknownKeyIsNamedWithADidYouMeanHint) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["reservoir"]["volume_m"] = 0.0362;
  const InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "reservoir.volume_m");
  EXPECT_NE(e.hint().find("did you mean"), std::string::npos) << e.hint();
  EXPECT_NE(e.hint().find("reservoir.volume_m3"), std::string::npos) << e.hint();
}

TEST(CaseFile, UnknownKeyFarFromEveryKeyGetsNoGuess) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["completely_unrelated_setting"] = 1;
  const InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "completely_unrelated_setting");
  EXPECT_EQ(e.hint().find("did you mean"), std::string::npos) << e.hint();
}

TEST(CaseFile, UnknownSectionIsNamed) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["solver"] = {{"t_end_s", 0.1}};
  // The path of the first unknown node: the section itself.
  EXPECT_EQ(parseError(doc).field(), "solver");
}

TEST(CaseFile, UnknownKeyNestedInsideBagFabricIsNamed) {
  json doc = inlinedAtsDocument();
  doc["bag"]["fabric"]["youngs_modulus"] = 0.5e9;
  const InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "bag.fabric.youngs_modulus");
  EXPECT_NE(e.hint().find("bag.fabric.youngs_modulus_Pa"), std::string::npos) << e.hint();
}

TEST(CaseFile, NegativeAreaIsRejected) {
  for (const char* key :
       {"leak_area_m2", "initial_area_m2", "deployed_area_m2", "max_contact_area_m2"}) {
    SCOPED_TRACE(key);
    json doc = inlinedAtsDocument();
    doc["bag"][key] = -0.001;
    EXPECT_EQ(parseError(doc).field(), std::string("bag.") + key);
  }
}

TEST(CaseFile, ZeroLeakAreaIsASealedBag) {
  json doc = inlinedAtsDocument();
  doc["bag"]["leak_area_m2"] = 0.0;
  EXPECT_EQ(parse(doc).bag.leakAreaM2, 0.0);
}

TEST(CaseFile, X0OutsideZeroToTravelIsRejected) {
  const double travel = inlinedAtsDocument()["bag"]["travel_m"].get<double>();
  for (const double x0 : {-0.01, 0.0, travel, travel + 0.05}) {
    SCOPED_TRACE(x0);
    json doc = inlinedAtsDocument();
    doc["bag"]["x0_m"] = x0;
    const InputError e = parseError(doc);
    EXPECT_EQ(e.field(), "bag.x0_m");
  }
  // Just inside the open interval at both ends is accepted.
  for (const double x0 : {1e-4, travel - 1e-4}) {
    SCOPED_TRACE(x0);
    json doc = inlinedAtsDocument();
    doc["bag"]["x0_m"] = x0;
    EXPECT_EQ(parse(doc).bag.x0M, x0);
  }
}

TEST(CaseFile, NonNumericValueIsRejected) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["reservoir"]["volume_m3"] = "36.2 L";
  EXPECT_EQ(parseError(doc).field(), "reservoir.volume_m3");

  doc = shippedDocument("bag_a_ats.case.json");
  doc["target"]["mass_kg"] = json::array({28.6});
  EXPECT_EQ(parseError(doc).field(), "target.mass_kg");

  doc = shippedDocument("bag_a_ats.case.json");
  doc["sim"]["t_end_s"] = true;
  EXPECT_EQ(parseError(doc).field(), "sim.t_end_s");
}

TEST(CaseFile, WrongSourceStringIsRejected) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["source"] = "pyrotechnic";
  const InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "source");
  EXPECT_NE(e.detail().find("reservoir"), std::string::npos) << e.detail();
  EXPECT_NE(e.detail().find("inflator"), std::string::npos) << e.detail();

  doc["source"] = 1;
  EXPECT_EQ(parseError(doc).field(), "source");
}

TEST(CaseFile, ThoraxDampingWithoutSpineIsRejected) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["target"]["thorax_damping_kg_s"] = 500.0;
  EXPECT_EQ(parseError(doc).field(), "target.thorax_damping_kg_s");

  doc["target"]["spine_mass_kg"] = 5.0;
  const Case c = parse(doc);
  EXPECT_EQ(c.target.thoraxDampingKgPerS, 500.0);
  EXPECT_EQ(c.target.spineMassKg, 5.0);
}

// a₀ < about −0.88 a puts V_max(x₀) below the folded bag: the bag could not grow against the
// target, and dV_max/dx (hence A_c) would be negative.
TEST(CaseFile, A0ThatShrinksTheBagBelowItsFoldedVolumeIsRejected) {
  json doc = inlinedAtsDocument();
  doc["bag"]["a0_over_a"] = -0.95;
  EXPECT_EQ(parseError(doc).field(), "bag.a0_over_a");
  doc["bag"]["a0_over_a"] = -0.5;
  EXPECT_EQ(parse(doc).bag.a0OverA, -0.5);
}

// Different choked and unchoked coefficients are legal but make the flux jump (MODEL.md §9):
// the user is warned, once.
TEST(CaseFile, DifferentDischargeCoefficientsAreWarnedAbout) {
  const ats::test::ExpectedWarnings expected;
  const Case c = shippedCase("bag_a_ats.case.json", {"bag.discharge_coefficient_unchoked=0.6"});
  EXPECT_EQ(c.bag.dischargeUnchoked, 0.6);
  EXPECT_EQ(expected.count(), 1);
}

TEST(CaseFile, EqualDischargeCoefficientsRaiseNoWarning) {
  const ats::test::ExpectedWarnings expected;
  shippedCase("bag_a_ats.case.json");
  EXPECT_EQ(expected.count(), 0);
}

TEST(CaseFile, OutOfRangeValueNamesTheKeyAndTheAllowedRange) {
  json doc = shippedDocument("bag_a_ats.case.json");
  doc["reservoir"]["pressure_gauge_Pa"] = -5.0;
  const InputError e = parseError(doc);
  EXPECT_EQ(e.field(), "reservoir.pressure_gauge_Pa");
  EXPECT_NE(e.detail().find("allowed"), std::string::npos) << e.detail();
}

TEST(CaseFile, DocumentThatIsNotAnObjectIsRejected) {
  EXPECT_THROW(parse(json::array()), InputError);
}

TEST(CaseFile, LoadCaseKeepsTheFieldAndNamesTheFile) {
  try {
    shippedCase("bag_a_ats.case.json", {"bag.x0_m=0.5"});
    FAIL() << "x0 beyond the travel was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "bag.x0_m");
    EXPECT_NE(std::string(e.what()).find("bag_a_ats.case.json"), std::string::npos) << e.what();
  }
}

TEST(CaseFile, NonexistentFileIsAnInputError) {
  EXPECT_THROW(loadCase(configPath("no_such.case.json")), InputError);
}

}  // namespace
}  // namespace ats::model
