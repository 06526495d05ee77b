#include "case_file.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "error.h"
#include "geometry.h"
#include "json_reader.h"
#include "log.h"

namespace ats::model {
namespace {

using nlohmann::json;

enum class Kind { Number, Boolean, Text };
enum class Needed { Always, ForReservoir, ForInflator, Optional };

/// One key of the case format: its type, unit, allowed range, when it is required, its default
/// when optional, and where it goes in `Case`.
struct Field {
  const char* key;
  Kind kind;
  const char* unit;
  double min;
  double max;
  bool minExclusive;
  Needed needed;
  const char* defaultValue;  // JSON text, for optional keys
  void (*assign)(Case&, const json&, const std::string& baseDirectory);
};

constexpr double kInf = std::numeric_limits<double>::infinity();

#define ATS_NUMBER(member) \
  [](Case& c, const json& v, const std::string&) { c.member = v.get<double>(); }
#define ATS_BOOLEAN(member) \
  [](Case& c, const json& v, const std::string&) { c.member = v.get<bool>(); }
#define ATS_NOTE [](Case&, const json&, const std::string&) {}

void assignSource(Case& c, const json& v, const std::string&) {
  c.source = v.get<std::string>() == "inflator" ? Source::Inflator : Source::Reservoir;
}
void assignStretch(Case& c, const json& v, const std::string&) {
  c.bag.fabric.stretchFormula =
      v.get<std::string>() == "paper" ? StretchFormula::Paper : StretchFormula::Membrane;
}
void assignTankCurve(Case& c, const json& v, const std::string& baseDirectory) {
  std::filesystem::path path(v.get<std::string>());
  if (path.is_relative()) {
    path = std::filesystem::path(baseDirectory) / path;
  }
  c.inflator.tankCurve = readTankCsv(path.lexically_normal().string());
}

// The case format. Ranges are physical sanity bounds: they catch unit slips (psi typed as Pa,
// mm as m) and impossible values, not unusual but real rigs.
const std::vector<Field>& schema() {
  static const std::vector<Field> fields = {
      {"description", Kind::Text, "", 0, 0, false, Needed::Optional, "\"\"", ATS_NOTE},
      {"source", Kind::Text, "", 0, 0, false, Needed::Always, nullptr, assignSource},
      {"gas.ambient_pressure_Pa", Kind::Number, "Pa", 1e3, 1e6, true, Needed::Always, nullptr,
       ATS_NUMBER(gas.ambientPressurePa)},
      {"gas.ambient_temperature_K", Kind::Number, "K", 150, 1000, false, Needed::Always, nullptr,
       ATS_NUMBER(gas.ambientTemperatureK)},
      {"gas.gas_constant_J_kgK", Kind::Number, "J/(kg K)", 50, 5000, false, Needed::Always, nullptr,
       ATS_NUMBER(gas.gasConstantJPerKgK)},
      {"gas.cv_over_R", Kind::Number, "", 1.0, 20, true, Needed::Always, nullptr,
       ATS_NUMBER(gas.cvOverR)},
      {"bag.name", Kind::Text, "", 0, 0, false, Needed::Optional, "\"\"",
       [](Case& c, const json& v, const std::string&) { c.bag.name = v.get<std::string>(); }},
      {"bag.x0_calibration", Kind::Text, "", 0, 0, false, Needed::Optional, "\"\"", ATS_NOTE},
      {"bag.mass_kg", Kind::Number, "kg", 0, 20, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.massKg)},
      {"bag.leak_area_m2", Kind::Number, "m²", 0, 1, false, Needed::Always, nullptr,
       ATS_NUMBER(bag.leakAreaM2)},
      {"bag.discharge_coefficient_choked", Kind::Number, "", 0, 1, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.dischargeChoked)},
      {"bag.discharge_coefficient_unchoked", Kind::Number, "", 0, 1, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.dischargeUnchoked)},
      {"bag.initial_volume_m3", Kind::Number, "m³", 0, 1, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.initialVolumeM3)},
      {"bag.initial_area_m2", Kind::Number, "m²", 0, 20, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.initialAreaM2)},
      {"bag.deployed_volume_m3", Kind::Number, "m³", 0, 2, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.deployedVolumeM3)},
      {"bag.deployed_area_m2", Kind::Number, "m²", 0, 20, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.deployedAreaM2)},
      {"bag.travel_m", Kind::Number, "m", 0, 3, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.travelM)},
      {"bag.max_contact_area_m2", Kind::Number, "m²", 0, 20, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.maxContactAreaM2)},
      {"bag.a0_over_a", Kind::Number, "", -1, 1, false, Needed::Always, nullptr,
       ATS_NUMBER(bag.a0OverA)},
      {"bag.area_volume_fraction_xi", Kind::Number, "", 0, 1, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.areaVolumeFraction)},
      {"bag.contact_volume_fraction_theta", Kind::Number, "", 0, 1, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.contactVolumeFraction)},
      {"bag.x0_m", Kind::Number, "m", 0, 3, true, Needed::Always, nullptr, ATS_NUMBER(bag.x0M)},
      {"bag.contact_area_fraction_kappa", Kind::Number, "", 0, 1, true, Needed::Always, nullptr,
       ATS_NUMBER(bag.contactAreaFraction)},
      {"bag.fabric.youngs_modulus_Pa", Kind::Number, "Pa", 1e6, 1e12, false, Needed::Always,
       nullptr, ATS_NUMBER(bag.fabric.youngsModulusPa)},
      {"bag.fabric.thickness_m", Kind::Number, "m", 1e-6, 0.01, false, Needed::Always, nullptr,
       ATS_NUMBER(bag.fabric.thicknessM)},
      {"bag.fabric.poisson_ratio", Kind::Number, "", 0, 0.5, false, Needed::Always, nullptr,
       ATS_NUMBER(bag.fabric.poissonRatio)},
      {"bag.fabric.stretch_formula", Kind::Text, "", 0, 0, false, Needed::Optional, "\"membrane\"",
       assignStretch},
      {"reservoir.volume_m3", Kind::Number, "m³", 0, 10, true, Needed::ForReservoir, nullptr,
       ATS_NUMBER(reservoir.volumeM3)},
      {"reservoir.pressure_gauge_Pa", Kind::Number, "Pa", 0, 2e7, true, Needed::ForReservoir,
       nullptr, ATS_NUMBER(reservoir.pressureGaugePa)},
      {"reservoir.temperature_K", Kind::Number, "K", 150, 1000, false, Needed::ForReservoir,
       nullptr, ATS_NUMBER(reservoir.temperatureK)},
      {"reservoir.orifice_diameter_m", Kind::Number, "m", 0, 1, true, Needed::ForReservoir, nullptr,
       ATS_NUMBER(reservoir.orificeDiameterM)},
      {"reservoir.jet_impingement", Kind::Boolean, "", 0, 0, false, Needed::Optional, "true",
       ATS_BOOLEAN(reservoir.jetImpingement)},
      {"inflator.temperature_K", Kind::Number, "K", 150, 5000, false, Needed::ForInflator, nullptr,
       ATS_NUMBER(inflator.temperatureK)},
      {"inflator.tank_volume_m3", Kind::Number, "m³", 0, 10, true, Needed::ForInflator, nullptr,
       ATS_NUMBER(inflator.tankVolumeM3)},
      {"inflator.tank_curve_csv", Kind::Text, "", 0, 0, false, Needed::ForInflator, nullptr,
       assignTankCurve},
      {"target.present", Kind::Boolean, "", 0, 0, false, Needed::Optional, "true",
       ATS_BOOLEAN(target.present)},
      {"target.mass_kg", Kind::Number, "kg", 0, 1000, true, Needed::Always, nullptr,
       ATS_NUMBER(target.massKg)},
      {"target.standoff_m", Kind::Number, "m", 0, 3, false, Needed::Always, nullptr,
       ATS_NUMBER(target.standoffM)},
      {"target.spine_mass_kg", Kind::Number, "kg", 0, 1000, false, Needed::Optional, "0",
       ATS_NUMBER(target.spineMassKg)},
      {"target.thorax_damping_kg_s", Kind::Number, "kg/s", 0, 1e6, false, Needed::Optional, "0",
       ATS_NUMBER(target.thoraxDampingKgPerS)},
      {"sim.t_end_s", Kind::Number, "s", 0, 10, true, Needed::Always, nullptr,
       ATS_NUMBER(sim.endTimeS)},
      {"sim.output_rate_Hz", Kind::Number, "Hz", 10, 1e7, false, Needed::Optional, "5000",
       ATS_NUMBER(sim.outputRateHz)},
      {"sim.rtol", Kind::Number, "", 1e-12, 1e-2, false, Needed::Optional, "1e-7",
       ATS_NUMBER(sim.relativeTolerance)},
      {"sim.max_steps", Kind::Number, "", 100, 1e9, false, Needed::Optional, "1000000",
       [](Case& c, const json& v, const std::string&) {
         c.sim.maxSteps = static_cast<long>(v.get<double>());
       }},
  };
  return fields;
}

#undef ATS_NUMBER
#undef ATS_BOOLEAN
#undef ATS_NOTE

const Field* findField(const std::string& key) {
  const auto& fields = schema();
  const auto it =
      std::find_if(fields.begin(), fields.end(), [&](const Field& f) { return key == f.key; });
  return it == fields.end() ? nullptr : &*it;
}

bool isSection(const std::string& path) {
  const std::string prefix = path + ".";
  return std::any_of(schema().begin(), schema().end(),
                     [&](const Field& f) { return std::string(f.key).rfind(prefix, 0) == 0; });
}

[[noreturn]] void throwUnknownKey(const std::string& key) {
  std::vector<std::string> keys;
  for (const Field& f : schema())
    keys.emplace_back(f.key);
  const std::string best = closestMatch(key, keys);
  throw InputError(key, "unknown key",
                   best.empty() ? "remove it; `ats simulate --help` lists the case keys"
                                : "did you mean '" + best + "'?");
}

// Every leaf of the document must be a known key; every object a known section.
void rejectUnknownKeys(const json& node, const std::string& path) {
  for (const auto& [name, value] : node.items()) {
    const std::string key = path.empty() ? name : path + "." + name;
    if (findField(key) != nullptr) {
      continue;
    }
    if (value.is_object() && isSection(key)) {
      rejectUnknownKeys(value, key);
      continue;
    }
    throwUnknownKey(key);
  }
}

// `reservoir.volume_m3` as the JSON pointer `/reservoir/volume_m3`.
json::json_pointer pointerTo(const std::string& key) {
  std::string path = "/" + key;
  std::replace(path.begin(), path.end(), '.', '/');
  return json::json_pointer(path);
}

const json* lookup(const json& document, const std::string& key) {
  const json::json_pointer pointer = pointerTo(key);
  return document.contains(pointer) ? &document.at(pointer) : nullptr;
}

std::string formatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string rangeText(const Field& f) {
  const std::string unit = *f.unit != '\0' ? std::string(" ") + f.unit : "";
  return formatNumber(f.min) + (f.minExclusive ? " < " : " <= ") +
         "value <= " + formatNumber(f.max) + unit;
}

void checkValue(const Field& f, const json& value) {
  const std::string key = f.key;
  switch (f.kind) {
    case Kind::Number: {
      if (!value.is_number()) {
        throw InputError(key, "expected a number (" + rangeText(f) + "), got " + value.dump());
      }
      const double x = value.get<double>();
      const bool low = f.minExclusive ? !(x > f.min) : !(x >= f.min);
      if (low || !(x <= f.max)) {
        throw InputError(key, formatNumber(x) + " is out of range: allowed " + rangeText(f));
      }
      return;
    }
    case Kind::Boolean:
      if (!value.is_boolean()) {
        throw InputError(key, "expected true or false, got " + value.dump());
      }
      return;
    case Kind::Text:
      if (!value.is_string()) {
        throw InputError(key, "expected a string, got " + value.dump());
      }
      if (key == "source" && value != "reservoir" && value != "inflator") {
        throw InputError(key, value.dump() + " is not a source: use \"reservoir\" or \"inflator\"");
      }
      if (key == "bag.fabric.stretch_formula" && value != "membrane" && value != "paper") {
        throw InputError(key, value.dump() +
                                  " is not a stretch formula: use \"membrane\" "
                                  "(3(1-nu)) or \"paper\" (3(1-2 nu))");
      }
      return;
  }
}

bool isRequired(const Field& f, Source source) {
  switch (f.needed) {
    case Needed::Always:
      return true;
    case Needed::ForReservoir:
      return source == Source::Reservoir;
    case Needed::ForInflator:
      return source == Source::Inflator;
    case Needed::Optional:
      return false;
  }
  return false;
}

bool appliesTo(const Field& f, Source source) {
  return !(f.needed == Needed::ForReservoir && source != Source::Reservoir) &&
         !(f.needed == Needed::ForInflator && source != Source::Inflator);
}

// Relations between keys that a per-key range cannot express.
void checkConsistency(const Case& c) {
  const auto& bag = c.bag;
  if (!(bag.deployedVolumeM3 > bag.initialVolumeM3)) {
    throw InputError("bag.deployed_volume_m3", "must exceed bag.initial_volume_m3 (" +
                                                   formatNumber(bag.initialVolumeM3) + " m³)");
  }
  if (!(bag.deployedAreaM2 > bag.initialAreaM2)) {
    throw InputError("bag.deployed_area_m2", "must exceed bag.initial_area_m2 (" +
                                                 formatNumber(bag.initialAreaM2) + " m²)");
  }
  if (!(bag.contactVolumeFraction * bag.deployedVolumeM3 > bag.initialVolumeM3)) {
    throw InputError("bag.contact_volume_fraction_theta",
                     "theta * bag.deployed_volume_m3 must exceed bag.initial_volume_m3, allowed " +
                         formatNumber(bag.initialVolumeM3 / bag.deployedVolumeM3) + " < value < 1");
  }
  if (!(BagGeometry(bag).maxVolume(bag.x0M) > bag.initialVolumeM3)) {
    throw InputError(
        "bag.a0_over_a",
        formatNumber(bag.a0OverA) +
            " makes V_max(x0) smaller than the folded bag "
            "(bag.initial_volume_m3): the bag could not grow against the target; raise it");
  }
  if (!(bag.x0M < bag.travelM)) {
    throw InputError("bag.x0_m", formatNumber(bag.x0M) +
                                     " m is outside its range: allowed 0 < "
                                     "value < bag.travel_m (" +
                                     formatNumber(bag.travelM) + " m)");
  }
  if (c.target.present && !(c.target.standoffM < bag.travelM)) {
    throw InputError("target.standoff_m", formatNumber(c.target.standoffM) +
                                              " m is beyond the bag's reach: allowed 0 "
                                              "<= value < bag.travel_m (" +
                                              formatNumber(bag.travelM) + " m)");
  }
  if (bag.dischargeChoked != bag.dischargeUnchoked) {
    log::get("model")->warn(
        "bag.discharge_coefficient_choked ({}) differs from ..._unchoked ({}): the flux jumps at "
        "the choke point (MODEL.md §9); the integrator copes, but check this is intended",
        bag.dischargeChoked, bag.dischargeUnchoked);
  }
  if (c.target.thoraxDampingKgPerS > 0.0 && c.target.spineMassKg <= 0.0) {
    throw InputError("target.thorax_damping_kg_s",
                     "a thorax damper needs a spine: set target.spine_mass_kg > 0 or the damping "
                     "to 0");
  }
}

// `"bag": "bags/bag_a.bag.json"` names a parameter set: splice its content in.
void resolveBagFile(json& document, const std::string& baseDirectory) {
  if (!document.contains("bag") || !document["bag"].is_string()) {
    return;
  }
  std::filesystem::path path(document["bag"].get<std::string>());
  if (path.is_relative()) {
    path = std::filesystem::path(baseDirectory) / path;
  }
  document["bag"] = readJsonFile(path.lexically_normal().string());
  if (!document["bag"].is_object()) {
    throw InputError("bag", path.string() + " must hold a JSON object of bag.* keys");
  }
}

}  // namespace

void applyOverride(json& document, const std::string& assignment) {
  const auto equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw InputError("--set", "'" + assignment + "' is not KEY=VALUE",
                     "e.g. --set reservoir.pressure_gauge_Pa=3.1e5");
  }
  const std::string key = assignment.substr(0, equals);
  const std::string text = assignment.substr(equals + 1);
  if (findField(key) == nullptr) {
    throwUnknownKey(key);
  }
  json value;
  try {
    value = json::parse(text);
  } catch (const json::parse_error&) {
    value = text;  // a bare word is a string
  }
  try {
    document[pointerTo(key)] = value;  // creates the sections it needs
  } catch (const json::exception&) {
    throw InputError(key, "cannot be set: a section above it is not a JSON object",
                     "fix the case file's structure");
  }
}

std::vector<std::string> caseKeyHelp() {
  std::vector<std::string> lines;
  for (const Field& f : schema()) {
    std::string line = std::string(f.key) + "  ";
    switch (f.kind) {
      case Kind::Number:
        line += rangeText(f);
        break;
      case Kind::Boolean:
        line += "true|false";
        break;
      case Kind::Text:
        line += "text";
        break;
    }
    switch (f.needed) {
      case Needed::Always:
        line += ", required";
        break;
      case Needed::ForReservoir:
        line += ", required for a reservoir source";
        break;
      case Needed::ForInflator:
        line += ", required for an inflator source";
        break;
      case Needed::Optional:
        line += std::string(", default ") + f.defaultValue;
        break;
    }
    lines.push_back(line);
  }
  return lines;
}

Case parseCase(json document, const std::string& baseDirectory,
               const std::vector<std::string>& overrides) {
  if (!document.is_object()) {
    throw InputError("case", "a case file must hold one JSON object");
  }
  resolveBagFile(document, baseDirectory);
  for (const std::string& assignment : overrides) {
    applyOverride(document, assignment);
  }
  rejectUnknownKeys(document, "");

  const json* sourceValue = lookup(document, "source");
  if (sourceValue == nullptr) {
    throw InputError("source", "missing key", "add \"source\": \"reservoir\" or \"inflator\"");
  }
  checkValue(*findField("source"), *sourceValue);
  const Source source = *sourceValue == "inflator" ? Source::Inflator : Source::Reservoir;

  Case result;
  for (const Field& f : schema()) {
    const json* value = lookup(document, f.key);
    if (value == nullptr) {
      if (isRequired(f, source)) {
        throw InputError(f.key, "missing key",
                         *f.unit != '\0' ? std::string("add it, in ") + f.unit : "add it");
      }
      if (f.defaultValue == nullptr || !appliesTo(f, source)) {
        continue;
      }
      f.assign(result, json::parse(f.defaultValue), baseDirectory);
      continue;
    }
    checkValue(f, *value);
    if (appliesTo(f, source)) {
      f.assign(result, *value, baseDirectory);
    }
  }
  checkConsistency(result);
  return result;
}

Case loadCase(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string base = std::filesystem::path(path).parent_path().string();
  try {
    return parseCase(readJsonFile(path), base, overrides);
  } catch (const InputError& e) {
    if (e.field() == path) {
      throw;
    }
    throw InputError(e.field(), e.detail() + " (in " + path + ")", e.hint());
  }
}

}  // namespace ats::model
