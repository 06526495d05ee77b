#pragma once

#include <Eigen/Core>

#include "gas.h"
#include "geometry.h"
#include "parameters.h"

namespace ats::model {

/// Indices of the deployment state vector (MODEL.md §6). Masses kg, energies J, volumes m³,
/// positions m, velocities m/s, volume-momentum Π kg·m/s.
enum StateIndex : int {
  kReservoirMass,    ///< m_R (unused with an inflator source)
  kReservoirEnergy,  ///< U_R
  kBagMass,          ///< m_B
  kBagEnergy,        ///< U_B
  kBagVolume,        ///< V
  kFabricMomentum,   ///< Π (= σ dV/dt in free flight)
  kTargetPosition,   ///< x
  kTargetVelocity,   ///< v
  kSpinePosition,    ///< x_s
  kSpineVelocity,    ///< v_s
  kLargestVolume,    ///< V_h, the ratchet of Eq 12 (a discrete state: see afterStep)
  kSourceEnergy,     ///< ∫ f_m h_in dt, the energy released by the source
  kVentEnergy,       ///< H_leak = ∫ f_leak h_leak dt
  kThoraxEnergy,     ///< ∫ C (v − v_s)² dt, dissipated in the thorax damper
  kStateSize
};

using State = Eigen::Matrix<double, kStateSize, 1>;

/// Everything the right-hand side computes at one (t, y), for output and diagnostics.
struct Evaluation {
  State derivative;
  double reservoirPressurePa = 0;  ///< absolute; ambient with an inflator source
  double reservoirTemperatureK = 0;
  double bagPressurePa = 0;  ///< absolute
  double bagTemperatureK = 0;
  double areaM2 = 0;             ///< A
  double contactAreaM2 = 0;      ///< A_c
  double maxVolumeM3 = 0;        ///< V_max(x)
  double massFlowInKgS = 0;      ///< f_m (negative: backflow into the reservoir)
  double massFlowLeakKgS = 0;    ///< f_leak (negative: ambient air drawn in)
  double impingementForceN = 0;  ///< F_e
  double limitPressurePa = 0;    ///< λ, the volume limit's reaction
  double dissipationW = 0;       ///< D = D_damp + D_lim, returned to the bag gas
};

/// The energy budget of MODEL.md §8 at one state (J).
struct EnergyBudget {
  double released = 0;              ///< E_rel
  double bagInternal = 0;           ///< ΔU_bag
  double bagExpansion = 0;          ///< P_A ΔV + KE_fabric + U_s
  double vent = 0;                  ///< H_leak
  double targetKinetic = 0;         ///< M_C v²/2
  double spineKinetic = 0;          ///< M_S v_s²/2
  double thoraxDamping = 0;         ///< ∫ C (v − v_s)² dt
  double closureRelativeError = 0;  ///< |E_rel − Σ terms| / E_rel
};

/// The lumped ATS deployment model (paper Eqs 8–38 in the corrected, energy-consistent form of
/// MODEL.md). Immutable after construction; `evaluate` is pure.
class DeploymentModel {
 public:
  /// The case must have been validated (`case_file.h`).
  explicit DeploymentModel(const Case& deployment);

  /// t = 0: bag folded at P_A, T_A; reservoir at P_A + gauge; target at rest at the standoff.
  State initialState() const;

  /// The right-hand side dy/dt and the quantities it is made of (MODEL.md §2–7).
  Evaluation evaluate(double tS, const State& y) const;
  State derivative(double tS, const State& y) const { return evaluate(tS, y).derivative; }

  /// The ratchet of Eq 12 after an accepted step: V_h = max(V_h, V). Within a step the area uses
  /// max(V, V_h), so A never decreases; V_h is not integrated because a switch on V ≥ V_h flips at
  /// rounding level between the stages and would spoil every step's error estimate.
  State afterStep(State y) const;

  EnergyBudget energyBudget(const State& y) const;

  /// Bag gauge pressure of a state, Pa (cheap: no right-hand side).
  double bagPressureGaugePa(const State& y) const;

  /// Characteristic magnitude of each state component, for the integrator's absolute tolerance.
  State stateScale() const;

  const Case& deploymentCase() const { return case_; }
  const Gas& gas() const { return gas_; }
  const BagGeometry& geometry() const { return geometry_; }

 private:
  struct SourceFlow {
    double massFlowKgS;
    double enthalpyJPerKg;
    double impingementForceN;
  };
  struct VolumeLimit {
    double lambdaPa;    // λ
    double dampingW;    // D_damp
    double limitLossW;  // D_lim
  };

  SourceFlow sourceFlow(double tS, const State& y, double bagPressurePa, double bagDensity,
                        double bagTemperatureK, double engagement) const;
  VolumeLimit volumeLimit(const State& y, double volumeRateM3S, double maxVolumeM3,
                          double maxVolumeSlopeM2, double contactAreaM2, double freeAreaM2) const;
  double springEnergy(const State& y) const;
  double effectiveMaxVolume(double xM) const;
  double effectiveMaxVolumeSlope(double xM) const;

  Case case_;
  Gas gas_;
  BagGeometry geometry_;
  double orificeAreaM2_;
  double initialBagEnergyJ_;
};

}  // namespace ats::model
