#include "mme_codes.h"

#include <array>

#include "model/units.h"

namespace ats::db::mme {
namespace {

struct RoleCode {
  const char* role;
  const char* code;
};

constexpr std::array<RoleCode, 5> kRoleCodes = {{
    {"reservoir_pressure", "T0GENR000000PR00"},
    {"bag_pressure", "T0AIRB000000PR00"},
    {"target_acceleration", "T0IMPA000000ACX0"},
    {"velocity", "T0IMPA000000VAX0"},
    {"fire_loopback", "T0TIRS000000VO00"},
}};

struct CodeRole {
  const char* location;
  const char* dimension;
  const char* role;
};

constexpr std::array<CodeRole, 6> kCodeRoles = {{
    {"GENR", "PR", "reservoir_pressure"},
    {"AIRB", "PR", "bag_pressure"},
    {"IMPA", "AC", "target_acceleration"},
    {"IMPA", "VE", "velocity"},
    {"IMPA", "VA", "velocity"},
    {"TIRS", "VO", "fire_loopback"},
}};

struct UnitEntry {
  const char* name;
  UnitReading reading;
};

const std::array<UnitEntry, 18> kUnits = {{
    {"Pa", {"pressure", "Pa", 1}},
    {"kPa", {"pressure", "Pa", 1e3}},
    {"MPa", {"pressure", "Pa", 1e6}},
    {"hPa", {"pressure", "Pa", 1e2}},
    {"mbar", {"pressure", "Pa", 1e2}},
    {"bar", {"pressure", "Pa", 1e5}},
    {"psi", {"pressure", "Pa", units::psiToPa(1)}},
    {"m/(s*s)", {"acceleration", "m/s^2", 1}},
    {"m/s^2", {"acceleration", "m/s^2", 1}},
    {"m/s2", {"acceleration", "m/s^2", 1}},
    {"m/s**2", {"acceleration", "m/s^2", 1}},
    {"g", {"acceleration", "m/s^2", units::gToMPerS2(1)}},
    {"m/s", {"velocity", "m/s", 1}},
    {"km/h", {"velocity", "m/s", 1 / 3.6}},
    {"mm/s", {"velocity", "m/s", 1e-3}},
    {"V", {"voltage", "V", 1}},
    {"mV", {"voltage", "V", 1e-3}},
    {"m/s\xC2\xB2", {"acceleration", "m/s^2", 1}},  // "m/s²"
}};

std::string dimensionOf(const std::string& quantity) {
  if (quantity == "pressure") {
    return "PR";
  }
  if (quantity == "acceleration") {
    return "AC";
  }
  if (quantity == "velocity") {
    return "VE";
  }
  return quantity == "voltage" ? "VO" : "00";
}

}  // namespace

std::string channelCode(const ChannelRecord& channel, std::size_t number) {
  for (const RoleCode& r : kRoleCodes) {
    if (channel.role == r.role) {
      return r.code;
    }
  }
  const std::size_t fine = number % 100;
  return "T0OTHR0000" + std::string(1, static_cast<char>('0' + fine / 10)) +
         static_cast<char>('0' + fine % 10) + dimensionOf(channel.quantity) + "00";
}

std::string roleFromCode(std::string_view code) {
  if (code.size() >= 14) {
    for (const CodeRole& c : kCodeRoles) {
      if (code.substr(2, 4) == c.location && code.substr(12, 2) == c.dimension) {
        return c.role;
      }
    }
  }
  return "spare";
}

std::string mmeUnit(const std::string& unit) {
  return unit == "m/s^2" ? "m/(s*s)" : unit;
}

std::optional<UnitReading> readUnit(std::string_view unit) {
  for (const UnitEntry& u : kUnits) {
    if (unit == u.name) {
      return u.reading;
    }
  }
  return std::nullopt;
}

}  // namespace ats::db::mme
