#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "run_record.h"

/// What ISO-MME channel codes and units mean for an ATS run (STANDARDS.md §3.2, RED B).
namespace ats::db::mme {

/// The 16-character channel code of channel `number` (1-based) by its role:
///   reservoir_pressure   T0GENR000000PR00   (test rig, gas generator, pressure)
///   bag_pressure         T0AIRB000000PR00   (airbag, pressure)
///   target_acceleration  T0IMPA000000ACX0   (impactor, acceleration, X = away from the bag)
///   velocity             T0IMPA000000VAX0   (impactor, velocity integrated from acceleration)
///   fire_loopback        T0TIRS000000VO00   (time reference signal, voltage)
/// and for any other role (`spare`, …) T0OTHR0000<nn><dim>00: location OTHR (not in RED B:
/// "other"), the channel's number modulo 100 as fine location 3 so codes stay unique, the
/// dimension from the quantity (PR, AC, VE, VO; 00 for another quantity). All unfiltered (0).
std::string channelCode(const ChannelRecord& channel, std::size_t number);

/// The role a code stands for, from its main location (positions 3–6) and physical dimension
/// (13–14), whatever its test object, fine locations, direction and filter class: GENR+PR
/// reservoir_pressure, AIRB+PR bag_pressure, IMPA+AC target_acceleration, IMPA+VE/VA velocity,
/// TIRS+VO fire_loopback; "spare" for any other code.
std::string roleFromCode(std::string_view code);

/// The Unit descriptor of one of our SI units: "m/s^2" is written "m/(s*s)", others as they are.
std::string mmeUnit(const std::string& unit);

/// How values in an ISO-MME unit become ours.
struct UnitReading {
  std::string quantity;  ///< "pressure", "acceleration", "velocity", "voltage"
  std::string unit;      ///< our SI unit: "Pa" (taken as gauge), "m/s^2", "m/s", "V"
  double toSi = 1;       ///< value in `unit` = factor × value in the file's unit
};
/// Pa, kPa, MPa, hPa, mbar, bar, psi; m/(s*s), m/s^2, m/s², m/s2, m/s**2, g (standard gravity);
/// m/s, km/h, mm/s; V, mV. None for another unit (the channel keeps it, unconverted).
std::optional<UnitReading> readUnit(std::string_view unit);

}  // namespace ats::db::mme
