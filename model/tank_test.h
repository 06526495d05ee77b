#pragma once

#include <optional>
#include <vector>

#include "gas.h"
#include "tank_curve.h"

namespace ats::model {

struct TankTestInput {
  double tankVolumeM3 = 0;           ///< V_T (60 L for SAE J2238)
  double inflatorTemperatureK = 0;   ///< T_i, used when no mass loss is given
  std::optional<double> massLossKg;  ///< M_i1 − M_i2, measured: gives T_i by Eq 5
  double reservoirVolumeM3 = 0;      ///< V_R of the ATS to match (Eq 7)
};

/// One row of the tank-test curves.
struct TankTestPoint {
  double tS = 0;
  double riseGaugePa = 0;       ///< ΔP_T
  double energyJ = 0;           ///< E_i(t), Eq 2
  double massFlowKgS = 0;       ///< Ṁ_i, Eq 6
  double tankTemperatureK = 0;  ///< mixed adiabatic tank temperature, Eq 1a
};

/// The inflator tank-test analysis (paper Eqs 1–7, MODEL.md §3).
struct TankTestResult {
  double peakRiseGaugePa = 0;       ///< the largest ΔP_T
  double inflatorEnergyJ = 0;       ///< E_i = ΔP_T V_T/(γ−1) at the peak (Eq 2)
  double inflatorMassKg = 0;        ///< M_i: measured, or E_i/(c_p T_i) (Eq 4)
  double inflatorTemperatureK = 0;  ///< T_i: given, or E_i/(c_p M_i) (Eq 5)
  bool temperatureFromMassLoss = false;
  double peakTankTemperatureK = 0;  ///< Eq 1a at the peak: initial tank air plus E_i and M_i
  double equivalentReservoirPressureGaugePa = 0;  ///< P_R = E_i (γ−1)/V_R (Eq 7)
  std::vector<TankTestPoint> curve;
};

/// Analyses a tank-pressure rise. The tank starts with air at P_A, T_A (from `gas`).
/// Throws InputError for a non-positive volume, temperature or mass loss, or a curve that never
/// rises.
TankTestResult analyzeTankTest(const TankCurve& curve, const Gas& gas, const TankTestInput& input);

}  // namespace ats::model
