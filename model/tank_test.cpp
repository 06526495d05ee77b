#include "tank_test.h"

#include <algorithm>

#include "error.h"

namespace ats::model {
namespace {

void requirePositive(double value, const char* field, const char* unit) {
  if (!(value > 0.0)) {
    throw InputError(field, std::to_string(value) + " is not allowed: it must be > 0 " + unit);
  }
}

}  // namespace

TankTestResult analyzeTankTest(const TankCurve& curve, const Gas& gas, const TankTestInput& input) {
  requirePositive(input.tankVolumeM3, "--tank-volume-m3", "m³");
  requirePositive(input.reservoirVolumeM3, "--reservoir-volume-m3", "m³");
  if (input.massLossKg) {
    requirePositive(*input.massLossKg, "--mass-loss-kg", "kg");
  } else {
    requirePositive(input.inflatorTemperatureK, "--inflator-temperature-K", "K");
  }
  const auto& rise = curve.risePa();
  TankTestResult r;
  r.peakRiseGaugePa = *std::max_element(rise.begin(), rise.end());
  if (!(r.peakRiseGaugePa > 0.0)) {
    throw InputError(curve.source(), "the tank pressure never rises above its first sample",
                     "check the pressure column and its unit");
  }
  const double energyPerPa = input.tankVolumeM3 / (gas.gamma - 1.0);  // Eq 2, J/Pa
  r.inflatorEnergyJ = r.peakRiseGaugePa * energyPerPa;
  if (input.massLossKg) {
    r.inflatorMassKg = *input.massLossKg;
    r.inflatorTemperatureK = r.inflatorEnergyJ / (gas.cp * r.inflatorMassKg);  // Eq 5
    r.temperatureFromMassLoss = true;
  } else {
    r.inflatorTemperatureK = input.inflatorTemperatureK;
    r.inflatorMassKg = r.inflatorEnergyJ / (gas.cp * r.inflatorTemperatureK);  // Eq 4
  }
  r.equivalentReservoirPressureGaugePa =
      r.inflatorEnergyJ * (gas.gamma - 1.0) / input.reservoirVolumeM3;  // Eq 7

  // Eq 1a with adiabatic mixing: the tank's initial air (m_0, U_0 = m_0 c_v T_A) plus the
  // inflator's mass and energy so far gives T_T = (U_0 + E_i) / ((m_0 + M_i) c_v).
  const double initialMassKg =
      gas.ambientPressurePa * input.tankVolumeM3 / (gas.R * gas.ambientTemperatureK);
  const double initialEnergyJ = initialMassKg * gas.cv * gas.ambientTemperatureK;
  const double enthalpy = gas.cp * r.inflatorTemperatureK;
  auto tankTemperature = [&](double energyJ) {
    return (initialEnergyJ + energyJ) / ((initialMassKg + energyJ / enthalpy) * gas.cv);
  };
  r.peakTankTemperatureK = tankTemperature(r.inflatorEnergyJ);
  const auto& times = curve.timeS();
  r.curve.reserve(times.size());
  for (std::size_t i = 0; i < times.size(); ++i) {
    TankTestPoint p;
    p.tS = times[i];
    p.riseGaugePa = rise[i];
    p.energyJ = std::max(rise[i], 0.0) * energyPerPa;
    p.massFlowKgS = std::max(curve.riseRate(times[i]), 0.0) * energyPerPa / enthalpy;  // Eq 6
    p.tankTemperatureK = tankTemperature(p.energyJ);
    r.curve.push_back(p);
  }
  return r;
}

}  // namespace ats::model
