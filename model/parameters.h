#pragma once

#include <string>

#include "tank_curve.h"

/// The lumped deployment model's parameters, grouped as the paper's tables are (MODEL.md).
/// SI units throughout; pressures absolute unless the name says `Gauge`.
/// Values come from case files (`case_file.h`); nothing here has a hidden default.
namespace ats::model {

/// Table 1: the gas (air) and the ambient state.
struct GasParams {
  double ambientPressurePa = 0;    ///< P_A
  double ambientTemperatureK = 0;  ///< T_A, also the initial temperature of the folded bag's air
  double gasConstantJPerKgK = 0;   ///< R
  double cvOverR = 0;              ///< c_v / R (2.51 in Table 1, so γ = 3.51/2.51)
};

/// Table 1 as printed: the air of every deployment in the paper (P_A = 101.3 kPa, T = 300 K).
inline constexpr GasParams kPaperAir{101300.0, 300.0, 287.5, 2.51};

/// How the fabric stretch coefficient β of Eq 16 is formed.
enum class StretchFormula {
  Membrane,  ///< β = 3(1−ν)(a+b)/(4Et): the thin-membrane result (default, MODEL.md §5)
  Paper,     ///< β = 3(1−2ν)(a+b)/(4Et): as printed in the paper
};

struct FabricParams {
  double youngsModulusPa = 0;  ///< E
  double thicknessM = 0;       ///< t
  double poissonRatio = 0;     ///< ν
  StretchFormula stretchFormula = StretchFormula::Membrane;
};

/// Table 2: the air bag (Bag A in the shipped set), plus the geometry parameters of MODEL.md §5.
struct BagParams {
  std::string name;                  ///< e.g. "Bag A"
  double massKg = 0;                 ///< M_B
  double leakAreaM2 = 0;             ///< A_leak, vents and fabric leakage lumped
  double dischargeChoked = 0;        ///< C_D, for the orifice and the leak
  double dischargeUnchoked = 0;      ///< C_D0
  double initialVolumeM3 = 0;        ///< V_0, the folded bag's air
  double initialAreaM2 = 0;          ///< A_0
  double deployedVolumeM3 = 0;       ///< V_1
  double deployedAreaM2 = 0;         ///< A_1
  double travelM = 0;                ///< x_B, the bag front's travel when fully deployed
  double maxContactAreaM2 = 0;       ///< A_c,max
  double a0OverA = 0;                ///< a₀ / a (Eq 14)
  double areaVolumeFraction = 0;     ///< ξ (Eq 11)
  double contactVolumeFraction = 0;  ///< θ (Eq 13)
  double x0M = 0;                    ///< x_0, the calibrated knee of V_max(x) (Eqs 13–15)
  double contactAreaFraction = 0;    ///< κ: the flat contact patch is at most κA (MODEL.md §5)
  FabricParams fabric;
};

/// Table 3: the ATS reservoir and its rupture orifice.
struct ReservoirParams {
  double volumeM3 = 0;          ///< V_R
  double pressureGaugePa = 0;   ///< P_R(0) − P_A (the paper's psi values are gauge)
  double temperatureK = 0;      ///< T_R(0)
  double orificeDiameterM = 0;  ///< d, A_e = π d²/4
  bool jetImpingement = true;   ///< add the jet force F_e of Eqs 31–34 on the target
};

/// The pyrotechnic inflator, driven by its SAE tank-test pressure rise (Eqs 35–36).
struct InflatorParams {
  double temperatureK = 0;  ///< T_i
  double tankVolumeM3 = 0;  ///< V_T of the tank test the curve comes from
  TankCurve tankCurve;      ///< ΔP_T(t)
};

/// Table 4: the target, optionally a chest on a spine (Eqs 37–38).
struct TargetParams {
  bool present = true;             ///< false: free deployment, no target
  double massKg = 0;               ///< M_C
  double standoffM = 0;            ///< gap from the folded bag to the target at rest
  double spineMassKg = 0;          ///< M_S (0: no spine)
  double thoraxDampingKgPerS = 0;  ///< C
};

/// How the deployment is integrated and sampled.
struct SolverParams {
  double endTimeS = 0;           ///< sim.t_end_s
  double outputRateHz = 0;       ///< dense output rate (5 kHz matches the DAQ)
  double relativeTolerance = 0;  ///< local error tolerance of the adaptive integrator
  long maxSteps = 0;             ///< give up (with an error) beyond this many steps
};

enum class Source { Reservoir, Inflator };

/// Everything one deployment needs: the content of a `*.case.json` file.
struct Case {
  Source source = Source::Reservoir;
  GasParams gas;
  BagParams bag;
  ReservoirParams reservoir;
  InflatorParams inflator;
  TargetParams target;
  SolverParams sim;
};

}  // namespace ats::model
