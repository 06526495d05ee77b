#include "rig/shot_setup.h"

#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

#include "model/case_file.h"
#include "model/error.h"
#include "model/json_reader.h"
#include "model/units.h"

namespace ats::rig {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kHint = "see config/README.md for the setup-file keys";

// The shortest text that reads back as `value` (28.6, 0.05, 1e-05).
std::string shortest(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

// SI pressure with about four significant figures: 827 Pa, 8.27 kPa, 310.3 kPa, 3.103 MPa.
std::string siPressure(double pa) {
  const double magnitude = std::fabs(pa);
  if (magnitude >= 1e6)
    return fixedText(pa / 1e6, 3) + " MPa";
  if (magnitude >= 1e3)
    return fixedText(pa / 1e3, magnitude >= 1e5 ? 1 : 2) + " kPa";
  return fixedText(pa, magnitude >= 100 ? 0 : (magnitude >= 10 ? 1 : 2)) + " Pa";
}

std::string siLength(double m) {
  return std::fabs(m) < 1.0 ? fixedText(m * 1e3, 1) + " mm" : fixedText(m, 3) + " m";
}

std::string areaText(double m2) {
  const double m2PerIn2 = units::kMetrePerInch * units::kMetrePerInch;
  return fixedText(m2 / m2PerIn2, 3) + " in² (" + fixedText(m2 * 1e4, 1) + " cm²)";
}

enum class Kind { Text, Number, OptionalNumber, TextList };
enum class Display { Pressure, Length, Mass, Area };

/// One key of the setup file: how it is read, what it may hold, and where it goes. The parser,
/// validateSetup and setupJson all work from this one table, so each range is written once.
struct SetupKey {
  const char* key;    ///< dotted: `reservoir.pressure_gauge_Pa`
  const char* label;  ///< in words, for messages: "reservoir pressure"
  Kind kind = Kind::Text;
  // Text
  std::string ShotSetup::*text = nullptr;
  bool required = false;     ///< validateSetup reports it when empty
  bool path = false;         ///< resolved against the setup file's directory
  const char* toEnter = "";  ///< what to do when it is missing
  // Numbers
  double ShotSetup::*number = nullptr;
  std::optional<double> ShotSetup::*optionalNumber = nullptr;
  double min = 0;
  double max = 0;
  const char* unit = "";
  Display display = Display::Length;
  // TextList
  std::vector<std::string> ShotSetup::*list = nullptr;
};

SetupKey textKey(const char* key, const char* label, std::string ShotSetup::*member, bool required,
                 const char* toEnter, bool path = false) {
  SetupKey k{key, label};
  k.kind = Kind::Text;
  k.text = member;
  k.required = required;
  k.toEnter = toEnter;
  k.path = path;
  return k;
}

SetupKey numberKey(const char* key, const char* label, double ShotSetup::*member, double min,
                   double max, const char* unit, Display display) {
  SetupKey k{key, label};
  k.kind = Kind::Number;
  k.number = member;
  k.min = min;
  k.max = max;
  k.unit = unit;
  k.display = display;
  return k;
}

const std::vector<SetupKey>& setupKeys() {
  static const std::vector<SetupKey> keys = [] {
    std::vector<SetupKey> k;
    k.push_back(textKey("operator", "operator", &ShotSetup::operatorName, true,
                        "enter who fires the shot (ats shot takes --operator, else the login "
                        "name)"));
    k.push_back(textKey("rig", "rig file", &ShotSetup::rigFilePath, false, "", true));
    k.push_back(textKey("bag.id", "bag id", &ShotSetup::bagId, true,
                        "enter which bag is fired (type, lot, number)"));
    k.push_back(textKey("bag.case", "bag case", &ShotSetup::bagCasePath, true,
                        "name the bag's parameter set, a *.case.json file", true));
    SetupKey leak{"bag.leak_area_m2", "leak area"};
    leak.kind = Kind::OptionalNumber;
    leak.optionalNumber = &ShotSetup::leakAreaM2;
    leak.min = 0;
    leak.max = 0.05;
    leak.unit = "m²";
    leak.display = Display::Area;
    k.push_back(leak);
    k.push_back(textKey("target.name", "target name", &ShotSetup::targetName, true,
                        "name the target (e.g. \"small target\")"));
    k.push_back(numberKey("target.mass_kg", "target mass", &ShotSetup::targetMassKg, 0.1, 1000,
                          "kg", Display::Mass));
    k.push_back(numberKey("target.standoff_m", "standoff", &ShotSetup::standoffM, 0, 0.5, "m",
                          Display::Length));
    k.push_back(numberKey("reservoir.pressure_gauge_Pa", "reservoir pressure",
                          &ShotSetup::reservoirPressureGaugePa, 1e3, 2e7, "Pa (gauge)",
                          Display::Pressure));
    k.push_back(numberKey("reservoir.orifice_diameter_m", "orifice diameter",
                          &ShotSetup::orificeDiameterM, 0.001, 0.3, "m", Display::Length));
    k.push_back(textKey("diaphragm", "diaphragm", &ShotSetup::diaphragm, false, ""));
    k.push_back(textKey("vents", "vents", &ShotSetup::vents, false, ""));
    k.push_back(textKey("notes", "notes", &ShotSetup::notes, false, ""));
    SetupKey tags{"tags", "tags"};
    tags.kind = Kind::TextList;
    tags.list = &ShotSetup::tags;
    k.push_back(tags);
    return k;
  }();
  return keys;
}

std::string display(const SetupKey& k, double value) {
  switch (k.display) {
    case Display::Pressure:
      return pressureText(value, std::fabs(units::paToPsi(value)) < 10 ? 2 : 1);
    case Display::Length:
      return lengthText(value);
    case Display::Mass:
      return shortest(value) + " kg";
    case Display::Area:
      return areaText(value);
  }
  return shortest(value);
}

/// What is wrong with `value` for key `k` (its physical range), in lab units and SI; nullopt if
/// nothing.
std::optional<std::string> rangeProblem(const SetupKey& k, double value) {
  const std::string label = k.label;
  if (std::isnan(value)) {
    return label + " is not a number: allowed " + display(k, k.min) + " to " + display(k, k.max);
  }
  if (value < k.min)
    return label + " " + display(k, value) + " must be at least " + display(k, k.min);
  if (value > k.max)
    return label + " " + display(k, value) + " must be at most " + display(k, k.max);
  return std::nullopt;
}

bool blank(const std::string& text) {
  return std::all_of(text.begin(), text.end(),
                     [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; });
}

std::pair<std::string, std::string> splitKey(const std::string& key) {
  const auto dot = key.find('.');
  if (dot == std::string::npos)
    return {"", key};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

std::string absoluteDirectory(const fs::path& directory) {
  fs::path a = fs::absolute(directory.empty() ? fs::path(".") : directory).lexically_normal();
  if (!a.has_filename() && a != a.root_path())
    a = a.parent_path();  // "/a/b/" → "/a/b"
  return a.string();
}

std::string resolvePath(const std::string& text, const std::string& baseDirectory) {
  if (blank(text))
    return text;
  fs::path p(text);
  if (p.is_relative())
    p = fs::path(baseDirectory.empty() ? "." : baseDirectory) / p;
  return fs::absolute(p).lexically_normal().string();
}

double readNumber(const JsonObjectReader& reader, const std::string& leaf, const SetupKey& k) {
  const std::string field = reader.pathOf(leaf);
  if (!reader.has(leaf)) {
    throw InputError(field, std::string("missing: enter the ") + k.label + " in " + k.unit);
  }
  const json& value = reader.raw(leaf);
  if (!value.is_number()) {
    throw InputError(field, std::string("expected a number in ") + k.unit + " (" +
                                display(k, k.min) + " to " + display(k, k.max) + "), got " +
                                value.dump());
  }
  const double x = value.get<double>();
  if (const auto problem = rangeProblem(k, x))
    throw InputError(field, *problem);
  return x;
}

/// The setup fields whose values caseForSetup writes into the case: a refusal of one of them
/// by the case is a problem of that setup field, anything else one of `bag.case`.
const std::vector<std::string>& overriddenKeys() {
  static const std::vector<std::string> keys = {"target.mass_kg", "target.standoff_m",
                                                "reservoir.pressure_gauge_Pa",
                                                "reservoir.orifice_diameter_m", "bag.leak_area_m2"};
  return keys;
}

}  // namespace

std::string fixedText(double value, int decimals) {
  if (!std::isfinite(value))
    return "—";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", std::max(0, decimals), value);
  std::string text = buffer;
  if (text.find_first_not_of("-0.") == std::string::npos && text.front() == '-')
    text.erase(0, 1);
  return text;
}

std::string pressureText(double pa, int psiDecimals, bool gauge) {
  return fixedText(units::paToPsi(pa), psiDecimals) + (gauge ? " psig (" : " psi (") +
         siPressure(pa) + ")";
}

std::string accelerationText(double mPerS2, int gDecimals) {
  return fixedText(units::mPerS2ToG(mPerS2), gDecimals) + " g (" + fixedText(mPerS2, 2) + " m/s²)";
}

std::string lengthText(double m, int inchDecimals) {
  return fixedText(m / units::kMetrePerInch, inchDecimals) + " in (" + siLength(m) + ")";
}

ShotSetup parseSetup(const json& document, const std::string& sourceName,
                     const std::string& baseDirectory) {
  static const json kEmpty = json::object();
  (void)sourceName;  // messages name the key; loadSetupFile adds the file
  const JsonObjectReader root(document, "", kHint);
  std::map<std::string, JsonObjectReader> sections;
  ShotSetup s;
  s.baseDirectory = baseDirectory;
  for (const SetupKey& k : setupKeys()) {
    const auto [section, leaf] = splitKey(k.key);
    const JsonObjectReader* reader = &root;
    if (!section.empty()) {
      auto it = sections.find(section);
      if (it == sections.end()) {
        // An absent section reads as empty, so a missing number is named by its full key.
        const json& object = root.has(section) ? root.raw(section) : kEmpty;
        it = sections.emplace(section, JsonObjectReader(object, root.pathOf(section), kHint)).first;
      }
      reader = &it->second;
    }
    switch (k.kind) {
      case Kind::Text:
        s.*k.text = reader->text(leaf, "");
        if (k.path)
          s.*k.text = resolvePath(s.*k.text, baseDirectory);
        break;
      case Kind::Number:
        s.*k.number = readNumber(*reader, leaf, k);
        break;
      case Kind::OptionalNumber:
        if (reader->has(leaf))
          s.*k.optionalNumber = readNumber(*reader, leaf, k);
        break;
      case Kind::TextList:
        if (reader->has(leaf)) {
          const json& items = reader->array(leaf, true);
          for (std::size_t i = 0; i < items.size(); ++i) {
            if (!items[i].is_string()) {
              throw InputError(reader->elementPath(leaf, i),
                               "expected a string, got " + items[i].dump());
            }
            (s.*k.list).push_back(items[i].get<std::string>());
          }
        }
        break;
    }
  }
  for (const auto& [name, reader] : sections)
    reader.finish();
  root.finish();
  return s;
}

ShotSetup loadSetupFile(const std::string& path) {
  const json document = readJsonFile(path, "setup file", "check the path given with --setup");
  try {
    return parseSetup(document, path, absoluteDirectory(fs::path(path).parent_path()));
  } catch (const InputError& e) {
    throw InputError(e.field(), e.detail() + " (in " + path + ")", e.hint());
  }
}

std::vector<FieldProblem> validateSetup(const ShotSetup& setup, const daq::RigLimits& limits) {
  std::vector<FieldProblem> problems;
  bool numbersValid = true;
  for (const SetupKey& k : setupKeys()) {
    switch (k.kind) {
      case Kind::Text:
        if (k.required && blank(setup.*k.text))
          problems.push_back({k.key, std::string(k.label) + " is missing: " + k.toEnter});
        break;
      case Kind::Number:
        if (const auto problem = rangeProblem(k, setup.*k.number)) {
          problems.push_back({k.key, *problem});
          numbersValid = false;
        }
        break;
      case Kind::OptionalNumber:
        if (const auto& value = setup.*k.optionalNumber) {
          if (const auto problem = rangeProblem(k, *value)) {
            problems.push_back({k.key, *problem});
            numbersValid = false;
          }
        }
        break;
      case Kind::TextList:
        break;
    }
  }
  // Refused, never clamped: the technician must choose a pressure the rig may be filled to.
  const double setpoint = setup.reservoirPressureGaugePa;
  if (!std::isnan(setpoint) && setpoint > limits.maxReservoirPressureGaugePa) {
    problems.push_back({"reservoir.pressure_gauge_Pa",
                        "reservoir pressure " + pressureText(setpoint) +
                            " is above the rig limit of " +
                            pressureText(limits.maxReservoirPressureGaugePa) +
                            ", the rig file's limits.max_reservoir_pressure_gauge_Pa: lower the "
                            "setpoint"});
  }
  if (numbersValid && !blank(setup.bagCasePath)) {
    try {
      caseForSetup(setup);
    } catch (const InputError& e) {
      problems.push_back(
          {e.field(), e.detail() + (e.hint().empty() ? std::string() : "; " + e.hint())});
    } catch (const std::exception& e) {
      problems.push_back({"bag.case", e.what()});
    }
  }
  return problems;
}

model::Case caseForSetup(const ShotSetup& setup) {
  if (blank(setup.bagCasePath)) {
    throw InputError("bag.case", "missing: name the bag's parameter set, a *.case.json file");
  }
  std::vector<std::string> overrides = {
      "target.mass_kg=" + json(setup.targetMassKg).dump(),
      "target.standoff_m=" + json(setup.standoffM).dump(),
      "reservoir.pressure_gauge_Pa=" + json(setup.reservoirPressureGaugePa).dump(),
      "reservoir.orifice_diameter_m=" + json(setup.orificeDiameterM).dump(),
  };
  if (setup.leakAreaM2)
    overrides.push_back("bag.leak_area_m2=" + json(*setup.leakAreaM2).dump());
  model::Case result;
  try {
    result = model::loadCase(setup.bagCasePath, overrides);
  } catch (const InputError& e) {
    const auto& keys = overriddenKeys();
    if (std::find(keys.begin(), keys.end(), e.field()) != keys.end()) {
      throw InputError(e.field(), e.detail(), e.hint());
    }
    throw InputError("bag.case", "the bag's case cannot be used: " + std::string(e.what()),
                     e.hint());
  }
  if (result.source != model::Source::Reservoir) {
    throw InputError("bag.case",
                     setup.bagCasePath +
                         " is an inflator case, but the ATS fires from its reservoir: name a "
                         "case with \"source\": \"reservoir\"");
  }
  return result;
}

json setupJson(const ShotSetup& setup) {
  json document = json::object();
  for (const SetupKey& k : setupKeys()) {
    const auto [section, leaf] = splitKey(k.key);
    const json::json_pointer pointer(section.empty() ? "/" + leaf : "/" + section + "/" + leaf);
    switch (k.kind) {
      case Kind::Text:
        document[pointer] = setup.*k.text;
        break;
      case Kind::Number:
        document[pointer] = setup.*k.number;
        break;
      case Kind::OptionalNumber:
        if (const auto& value = setup.*k.optionalNumber)
          document[pointer] = *value;
        break;
      case Kind::TextList:
        document[pointer] = setup.*k.list;
        break;
    }
  }
  return document;
}

std::string loginName() {
  if (const char* user = std::getenv("USER"); user != nullptr && *user != '\0')
    return user;
  if (const passwd* entry = getpwuid(getuid()); entry != nullptr)
    return entry->pw_name;
  return "unknown";
}

}  // namespace ats::rig
