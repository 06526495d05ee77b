#pragma once

#include "parameters.h"

namespace ats::model {

/// Ideal-gas constants derived once from Table 1 (MODEL.md §1).
struct Gas {
  explicit Gas(const GasParams& params);

  double R;      ///< J/(kg K)
  double cv;     ///< J/(kg K)
  double cp;     ///< J/(kg K)
  double gamma;  ///< c_p / c_v
  double ambientPressurePa;
  double ambientTemperatureK;
  double ambientDensity;  ///< kg/m³, P_A / (R T_A)
  double criticalRatio;   ///< r* = (2/(γ+1))^(γ/(γ−1)), ≈ 0.528
  double chokedFactor;    ///< (2/(γ+1))^((γ+1)/(2(γ−1))), ≈ 0.579
  double secantFactor;    ///< the unchoked factor ψ at r = 1 − kSecantWidth
};

/// Width in pressure ratio below r = 1 where the unchoked law (infinite slope at r = 1) is replaced
/// by its secant (MODEL.md §2).
inline constexpr double kSecantWidth = 1e-4;

struct DischargeCoefficients {
  double choked;    ///< C_D
  double unchoked;  ///< C_D0
};

/// Mass flux through an orifice from the upstream stagnation state (P_u, ρ_u) into the back
/// pressure P_d ≤ P_u (Eqs 25/28 as corrected in MODEL.md §2), in kg/s:
///   choked   (r ≤ r*): f = C_D  A √(γ ρ_u P_u) (2/(γ+1))^((γ+1)/(2(γ−1)))
///   unchoked (r > r*): f = C_D0 A √(γ ρ_u P_u) √(2/(γ−1) [r^(−(γ−1)/γ) − 1] r^((γ+1)/γ))
/// with r = P_d/P_u, and the secant for 1 − r < kSecantWidth. `ratioPowInvGamma` returns r^(1/γ)
/// for reuse by the impingement model; pass nullptr when not needed.
double orificeMassFlow(const Gas& gas, DischargeCoefficients cd, double areaM2,
                       double upstreamPressurePa, double upstreamDensity,
                       double downstreamPressurePa, double* ratioPowInvGamma = nullptr);

/// Jet velocity at the orifice exit, expanded isentropically from the reservoir stagnation
/// state (P_R, T_R) to the bag pressure P_B (Eqs 31–33 corrected), in m/s:
///   M_e² = 2/(γ−1)[(P_R/P_B)^((γ−1)/γ) − 1],  V_e = M_e √(γ P_e/ρ_e) = √(2 c_p T_R (1 −
///   (P_B/P_R)^((γ−1)/γ)))
/// `ratioPowInvGamma` is (P_B/P_R)^(1/γ). Always below the energy limit √(2 c_p T_R).
double jetVelocity(const Gas& gas, double reservoirTemperatureK, double pressureRatio,
                   double ratioPowInvGamma);

}  // namespace ats::model
