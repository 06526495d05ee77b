#include "scaling.h"

namespace ats::daq {

const char* toString(Quantity quantity) {
  switch (quantity) {
    case Quantity::Pressure:
      return "pressure";
    case Quantity::Acceleration:
      return "acceleration";
    case Quantity::Voltage:
      return "voltage";
  }
  return "?";
}

const char* siUnit(Quantity quantity) {
  switch (quantity) {
    case Quantity::Pressure:
      return "Pa";
    case Quantity::Acceleration:
      return "m/s^2";
    case Quantity::Voltage:
      return "V";
  }
  return "?";
}

const char* toString(ChannelRole role) {
  switch (role) {
    case ChannelRole::ReservoirPressure:
      return "reservoir_pressure";
    case ChannelRole::BagPressure:
      return "bag_pressure";
    case ChannelRole::TargetAcceleration:
      return "target_acceleration";
    case ChannelRole::FireLoopback:
      return "fire_loopback";
    case ChannelRole::Spare:
      return "spare";
  }
  return "?";
}

Quantity quantityOf(ChannelRole role) {
  switch (role) {
    case ChannelRole::ReservoirPressure:
    case ChannelRole::BagPressure:
      return Quantity::Pressure;
    case ChannelRole::TargetAcceleration:
      return Quantity::Acceleration;
    case ChannelRole::FireLoopback:
    case ChannelRole::Spare:
      return Quantity::Voltage;
  }
  return Quantity::Voltage;
}

}  // namespace ats::daq
