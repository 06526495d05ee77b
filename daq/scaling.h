#pragma once

#include <cstdint>
#include <string>

#include "backend.h"
#include "polynomial.h"

/// Raw counts → volts → engineering units (SI). Raw counts are the record; this is how they are
/// read, and everything here is stored with the run so the reading can be repeated.
namespace ats::daq {

/// What a channel measures, and so its SI unit.
enum class Quantity {
  Pressure,      ///< gauge pressure, Pa
  Acceleration,  ///< m/s², positive = target moving away from the bag
  Voltage,       ///< the fire loop-back or a spare input, V
};
const char* toString(Quantity quantity);
const char* siUnit(Quantity quantity);

/// What an input is wired to on the ATS (the rig file's `channels[].role`).
enum class ChannelRole {
  ReservoirPressure,   ///< P1
  BagPressure,         ///< P2
  TargetAcceleration,  ///< the accelerometer on the target
  FireLoopback,        ///< the fire line wired back through a divider: the exact fire scan
  Spare,               ///< anything else (e.g. the 4th input an AT-A2150 chanlist needs)
};
const char* toString(ChannelRole role);
Quantity quantityOf(ChannelRole role);

/// A transducer's calibration record (the rig file's `sensors[]`).
/// Engineering value = polarity × (V − offsetV) / sensitivityVPerSi, polarity = −1 when inverted.
struct SensorRecord {
  std::string serial;
  std::string model;
  Quantity quantity = Quantity::Voltage;
  double sensitivityVPerSi = 1;  ///< volts per Pa, or per m/s², or 1 for a plain voltage
  double offsetV = 0;            ///< output at zero pressure / acceleration
  bool invert = false;           ///< the sensor's positive direction is opposite to ours
  std::string calibrationDate;   ///< ISO 8601 date, e.g. "2026-03-01"
  std::string calibrationDueDate;
};

/// Everything needed to turn one channel's raw samples into its engineering value.
struct ChannelScaling {
  std::string name;  ///< e.g. "P1", "P2", "ACC", "FIRE"
  ChannelRole role = ChannelRole::Spare;
  std::uint32_t maxdata = 0;
  VoltageRange range;
  Polynomial toVolts;
  bool softCalibrated = false;
  SensorRecord sensor;

  /// Raw sits on a rail (0 or maxdata): the true value is beyond the range and unknown.
  /// Counted and flagged, never turned into NaN.
  bool isSaturated(std::uint32_t raw) const { return raw == 0 || raw >= maxdata; }
  double volts(std::uint32_t raw) const { return toVolts(raw); }
  double engineering(std::uint32_t raw) const { return voltsToEngineering(volts(raw)); }
  double voltsToEngineering(double v) const {
    const double polarity = sensor.invert ? -1.0 : 1.0;
    return polarity * (v - sensor.offsetV) / sensor.sensitivityVPerSi;
  }
};

}  // namespace ats::daq
