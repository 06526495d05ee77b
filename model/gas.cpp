#include "gas.h"

#include <cmath>

namespace ats::model {
namespace {

// ψ(r)² / (2/(γ−1)) = [r^(−(γ−1)/γ) − 1] r^((γ+1)/γ) = p (p − r) with p = r^(1/γ):
// one pow instead of two.
double unchokedFactor(double gamma, double r, double p) {
  return std::sqrt(2.0 / (gamma - 1.0) * p * (p - r));
}

}  // namespace

Gas::Gas(const GasParams& params)
    : R(params.gasConstantJPerKgK),
      cv(params.cvOverR * params.gasConstantJPerKgK),
      cp(cv + R),
      gamma(cp / cv),
      ambientPressurePa(params.ambientPressurePa),
      ambientTemperatureK(params.ambientTemperatureK),
      ambientDensity(params.ambientPressurePa / (R * params.ambientTemperatureK)),
      criticalRatio(std::pow(2.0 / (gamma + 1.0), gamma / (gamma - 1.0))),
      chokedFactor(std::pow(2.0 / (gamma + 1.0), (gamma + 1.0) / (2.0 * (gamma - 1.0)))) {
  const double r = 1.0 - kSecantWidth;
  secantFactor = unchokedFactor(gamma, r, std::pow(r, 1.0 / gamma));
}

double orificeMassFlow(const Gas& gas, DischargeCoefficients cd, double areaM2,
                       double upstreamPressurePa, double upstreamDensity,
                       double downstreamPressurePa, double* ratioPowInvGamma) {
  const double r = downstreamPressurePa / upstreamPressurePa;
  const double p = std::pow(r, 1.0 / gas.gamma);
  if (ratioPowInvGamma != nullptr) {
    *ratioPowInvGamma = p;
  }
  const double scale = areaM2 * std::sqrt(gas.gamma * upstreamDensity * upstreamPressurePa);
  if (r <= gas.criticalRatio) {
    return cd.choked * scale * gas.chokedFactor;
  }
  const double gap = 1.0 - r;
  if (gap < kSecantWidth) {
    return cd.unchoked * scale * gas.secantFactor * (gap / kSecantWidth);
  }
  return cd.unchoked * scale * unchokedFactor(gas.gamma, r, p);
}

double jetVelocity(const Gas& gas, double reservoirTemperatureK, double pressureRatio,
                   double ratioPowInvGamma) {
  // (P_B/P_R)^((γ−1)/γ) = r / r^(1/γ)
  const double expansion = 1.0 - pressureRatio / ratioPowInvGamma;
  return std::sqrt(2.0 * gas.cp * reservoirTemperatureK * std::fmax(expansion, 0.0));
}

}  // namespace ats::model
