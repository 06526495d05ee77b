#include "deployment.h"

#include <algorithm>
#include <cmath>

namespace ats::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Δp over which the contact area ramps in (a hard switch at Δp = 0 chatters), Pa (MODEL.md §5).
constexpr double kContactRampPa = 500.0;
/// Volume band, as a fraction of V_1, over which contact engages past V ≥ min(V_C,min, V_max).
/// At standoff 0 the jet pushes the target exactly as fast as the bag fills, so V rides on
/// V_C,min(x): a hard switch there chatters at every step (the same cure as the Δp ramp).
constexpr double kContactRampVolumeFraction = 1e-4;
/// Relative overfill s/V_max over which the volume limit's stiffness ramps in (MODEL.md §6).
constexpr double kLimitRamp = 1e-3;

/// The volume limit's elastic law in the dimensionless overfill z = s/V_max:
/// λ_el = φ(z)/β with φ quadratic for z < ε and linear (slope 1) beyond, C¹ at ε; its integral Φ
/// gives the stored energy U_s = V_max Φ(z)/β, so λ_el = ∂U_s/∂s exactly.
double limitLaw(double z) {
  return z < kLimitRamp ? z * z / (2.0 * kLimitRamp) : z - kLimitRamp / 2.0;
}
double limitLawIntegral(double z) {
  return z < kLimitRamp ? z * z * z / (6.0 * kLimitRamp)
                        : z * z / 2.0 - kLimitRamp * z / 2.0 + kLimitRamp * kLimitRamp / 6.0;
}

}  // namespace

DeploymentModel::DeploymentModel(const Case& deployment)
    : case_(deployment),
      gas_(deployment.gas),
      geometry_(deployment.bag),
      orificeAreaM2_(kPi * deployment.reservoir.orificeDiameterM *
                     deployment.reservoir.orificeDiameterM / 4.0),
      initialBagEnergyJ_(gas_.ambientPressurePa * deployment.bag.initialVolumeM3 /
                         (gas_.gamma - 1.0)) {}

State DeploymentModel::initialState() const {
  State y = State::Zero();
  if (case_.source == Source::Reservoir) {
    const auto& r = case_.reservoir;
    const double pressurePa = gas_.ambientPressurePa + r.pressureGaugePa;
    y[kReservoirMass] = pressurePa * r.volumeM3 / (gas_.R * r.temperatureK);
    y[kReservoirEnergy] = pressurePa * r.volumeM3 / (gas_.gamma - 1.0);
  }
  const double v0 = case_.bag.initialVolumeM3;
  y[kBagMass] = gas_.ambientPressurePa * v0 / (gas_.R * gas_.ambientTemperatureK);
  y[kBagEnergy] = initialBagEnergyJ_;
  y[kBagVolume] = v0;
  y[kLargestVolume] = v0;
  y[kTargetPosition] = case_.target.standoffM;
  return y;
}

double DeploymentModel::effectiveMaxVolume(double xM) const {
  return case_.target.present ? geometry_.maxVolume(xM) : case_.bag.deployedVolumeM3;
}

double DeploymentModel::effectiveMaxVolumeSlope(double xM) const {
  return case_.target.present ? geometry_.maxVolumeSlope(xM) : 0.0;
}

double DeploymentModel::bagPressureGaugePa(const State& y) const {
  return (gas_.gamma - 1.0) * y[kBagEnergy] / y[kBagVolume] - gas_.ambientPressurePa;
}

// Source mass flow f_m and its enthalpy h_in: the reservoir through the orifice with backflow
// (Eqs 26–29), or the inflator from its tank curve (Eqs 35–36); plus the jet force F_e
// (Eqs 31–34), only from the reservoir, while the bag touches the target (engagement > 0) and
// gas flows in.
DeploymentModel::SourceFlow DeploymentModel::sourceFlow(double tS, const State& y,
                                                        double bagPressurePa, double bagDensity,
                                                        double bagTemperatureK,
                                                        double engagement) const {
  const DischargeCoefficients cd{case_.bag.dischargeChoked, case_.bag.dischargeUnchoked};
  if (case_.source == Source::Inflator) {
    const auto& inflator = case_.inflator;
    const double energyRateW =
        inflator.tankVolumeM3 / (gas_.gamma - 1.0) * std::max(inflator.tankCurve.riseRate(tS), 0.0);
    const double enthalpy = gas_.cp * inflator.temperatureK;
    return {energyRateW / enthalpy, enthalpy, 0.0};
  }
  const double volume = case_.reservoir.volumeM3;
  const double pressure = (gas_.gamma - 1.0) * y[kReservoirEnergy] / volume;
  const double density = y[kReservoirMass] / volume;
  const double temperature = pressure / (density * gas_.R);
  if (pressure < bagPressurePa) {
    const double back =
        orificeMassFlow(gas_, cd, orificeAreaM2_, bagPressurePa, bagDensity, pressure);
    return {-back, gas_.cp * bagTemperatureK, 0.0};
  }
  double ratioPow = 1.0;
  const double flow =
      orificeMassFlow(gas_, cd, orificeAreaM2_, pressure, density, bagPressurePa, &ratioPow);
  double force = 0.0;
  if (case_.reservoir.jetImpingement && engagement > 0.0 && flow > 0.0) {
    // ρ_e = ρ_R (P_B/P_R)^(1/γ) (Eq 32), F_e = ρ_e V_e² A_e (Eq 34), engaged with the contact.
    const double jet = jetVelocity(gas_, temperature, bagPressurePa / pressure, ratioPow);
    force = engagement * density * ratioPow * jet * jet * orificeAreaM2_;
  }
  return {flow, gas_.cp * temperature, force};
}

// The volume limit of Eq 16 as a one-sided, critically damped spring on s = V − V_max(x)
// (MODEL.md §6): λ = λ_el(s) + c ṡ ≥ 0. Returns λ and the two losses that go back into the gas:
// D_damp = (λ − λ_el) ṡ and D_lim = [λ (dV_max/dx − A_c) − ∂U_s/∂x] v, the work on the part of
// the limit the target does not carry (including the change of the spring's stiffness with x).
DeploymentModel::VolumeLimit DeploymentModel::volumeLimit(const State& y, double volumeRateM3S,
                                                          double maxVolumeM3,
                                                          double maxVolumeSlopeM2,
                                                          double contactAreaM2,
                                                          double freeAreaM2) const {
  const double z = (y[kBagVolume] - maxVolumeM3) / maxVolumeM3;
  if (z <= 0.0) {
    return {0.0, 0.0, 0.0};
  }
  const double beta = geometry_.stretchCoefficient();
  const double elastic = limitLaw(z) / beta;
  const double stiffness = 1.0 / (beta * maxVolumeM3);  // Pa/m³
  const double damping = 2.0 * std::sqrt(case_.bag.massKg * stiffness) / freeAreaM2;
  const double overfillRate = volumeRateM3S - maxVolumeSlopeM2 * y[kTargetVelocity];
  const double ramp = std::min(1.0, z / kLimitRamp);
  const double lambda = std::max(0.0, elastic + ramp * damping * overfillRate);
  const double springEnergySlope =
      (limitLawIntegral(z) - z * limitLaw(z)) / beta * maxVolumeSlopeM2;  // ∂U_s/∂x
  return {lambda, (lambda - elastic) * overfillRate,
          (lambda * (maxVolumeSlopeM2 - contactAreaM2) - springEnergySlope) * y[kTargetVelocity]};
}

double DeploymentModel::springEnergy(const State& y) const {
  const double maxVolume = effectiveMaxVolume(y[kTargetPosition]);
  const double z = (y[kBagVolume] - maxVolume) / maxVolume;
  return z > 0.0 ? maxVolume * limitLawIntegral(z) / geometry_.stretchCoefficient() : 0.0;
}

Evaluation DeploymentModel::evaluate(double tS, const State& y) const {
  Evaluation e;
  const auto& bag = case_.bag;
  const auto& target = case_.target;
  const double volume = y[kBagVolume];
  const double x = y[kTargetPosition];
  const double v = y[kTargetVelocity];

  // Bag gas (Eq 24): P = (γ−1) U / V.
  const double bagDensity = y[kBagMass] / volume;
  e.bagPressurePa = (gas_.gamma - 1.0) * y[kBagEnergy] / volume;
  e.bagTemperatureK = e.bagPressurePa / (bagDensity * gas_.R);
  const double dp = e.bagPressurePa - gas_.ambientPressurePa;

  // Geometry (Eqs 11–15, 21).
  e.areaM2 = geometry_.area(std::max(volume, y[kLargestVolume]));
  e.maxVolumeM3 = effectiveMaxVolume(x);
  const double maxVolumeSlope = effectiveMaxVolumeSlope(x);
  double engagement = 0.0;  // 0: free, 1: full contact
  if (target.present && geometry_.canTouch(x)) {
    const double touchVolume = std::min(geometry_.minContactVolume(x), e.maxVolumeM3);
    engagement = std::clamp(
        (volume - touchVolume) / (kContactRampVolumeFraction * bag.deployedVolumeM3), 0.0, 1.0);
  }
  // Contact needs the bag above ambient (MODEL.md §5), ramped in over 0 < Δp < 500 Pa; the
  // jet force shares the same contact (§7), so a bag below ambient neither pushes nor blows.
  engagement *= std::clamp(dp / kContactRampPa, 0.0, 1.0);
  e.contactAreaM2 = engagement * geometry_.contactAreaLimit(x, e.areaM2);
  const double freeArea = e.areaM2 - e.contactAreaM2;

  // Flows: source (Eqs 26–36) and leak (Eq 25), each reversing with the pressure difference.
  const SourceFlow source =
      sourceFlow(tS, y, e.bagPressurePa, bagDensity, e.bagTemperatureK, engagement);
  e.massFlowInKgS = source.massFlowKgS;
  e.impingementForceN = source.impingementForceN;
  e.reservoirPressurePa = case_.source == Source::Reservoir
                              ? (gas_.gamma - 1.0) * y[kReservoirEnergy] / case_.reservoir.volumeM3
                              : gas_.ambientPressurePa;
  e.reservoirTemperatureK =
      case_.source == Source::Reservoir
          ? e.reservoirPressurePa * case_.reservoir.volumeM3 / (y[kReservoirMass] * gas_.R)
          : case_.inflator.temperatureK;
  double leakEnthalpy = gas_.cp * e.bagTemperatureK;
  if (bag.leakAreaM2 > 0.0) {
    const DischargeCoefficients cd{bag.dischargeChoked, bag.dischargeUnchoked};
    if (dp >= 0.0) {
      e.massFlowLeakKgS = orificeMassFlow(gas_, cd, bag.leakAreaM2, e.bagPressurePa, bagDensity,
                                          gas_.ambientPressurePa);
    } else {
      e.massFlowLeakKgS = -orificeMassFlow(gas_, cd, bag.leakAreaM2, gas_.ambientPressurePa,
                                           gas_.ambientDensity, e.bagPressurePa);
      leakEnthalpy = gas_.cp * gas_.ambientTemperatureK;
    }
  }

  // Membrane and target (Eqs 8, 10, 37, 38 in the energy-consistent form of MODEL.md §6).
  const double volumeRate = freeArea * y[kFabricMomentum] / bag.massKg + e.contactAreaM2 * v;
  const VolumeLimit limit =
      volumeLimit(y, volumeRate, e.maxVolumeM3, maxVolumeSlope, e.contactAreaM2, freeArea);
  e.limitPressurePa = limit.lambdaPa;
  e.dissipationW = limit.dampingW + limit.limitLossW;
  const double damperForce =
      target.spineMassKg > 0.0 ? target.thoraxDampingKgPerS * (v - y[kSpineVelocity]) : 0.0;

  State& d = e.derivative;
  d.setZero();
  if (case_.source == Source::Reservoir) {
    d[kReservoirMass] = -source.massFlowKgS;
    d[kReservoirEnergy] = -source.massFlowKgS * source.enthalpyJPerKg;
  }
  d[kBagMass] = source.massFlowKgS - e.massFlowLeakKgS;
  d[kBagEnergy] = source.massFlowKgS * source.enthalpyJPerKg - e.massFlowLeakKgS * leakEnthalpy -
                  e.bagPressurePa * volumeRate - e.impingementForceN * v + e.dissipationW;
  d[kBagVolume] = volumeRate;
  d[kFabricMomentum] = freeArea * (dp - limit.lambdaPa);
  if (target.present) {
    d[kTargetPosition] = v;
    d[kTargetVelocity] = (e.contactAreaM2 * dp + e.impingementForceN - damperForce) / target.massKg;
  }
  if (target.spineMassKg > 0.0) {
    d[kSpinePosition] = y[kSpineVelocity];
    d[kSpineVelocity] = damperForce / target.spineMassKg;
  }
  d[kSourceEnergy] = source.massFlowKgS * source.enthalpyJPerKg;
  d[kVentEnergy] = e.massFlowLeakKgS * leakEnthalpy;
  d[kThoraxEnergy] = damperForce * (v - y[kSpineVelocity]);
  return e;
}

State DeploymentModel::afterStep(State y) const {
  y[kLargestVolume] = std::max(y[kLargestVolume], y[kBagVolume]);
  return y;
}

EnergyBudget DeploymentModel::energyBudget(const State& y) const {
  EnergyBudget b;
  const double fabricKinetic = y[kFabricMomentum] * y[kFabricMomentum] / (2.0 * case_.bag.massKg);
  b.released = y[kSourceEnergy];
  b.bagInternal = y[kBagEnergy] - initialBagEnergyJ_;
  b.bagExpansion = gas_.ambientPressurePa * (y[kBagVolume] - case_.bag.initialVolumeM3) +
                   fabricKinetic + springEnergy(y);
  b.vent = y[kVentEnergy];
  b.targetKinetic = 0.5 * case_.target.massKg * y[kTargetVelocity] * y[kTargetVelocity];
  b.spineKinetic = 0.5 * case_.target.spineMassKg * y[kSpineVelocity] * y[kSpineVelocity];
  b.thoraxDamping = y[kThoraxEnergy];
  const double accounted =
      b.bagInternal + b.bagExpansion + b.vent + b.targetKinetic + b.spineKinetic + b.thoraxDamping;
  b.closureRelativeError = b.released > 0.0 ? std::fabs(b.released - accounted) / b.released : 0.0;
  return b;
}

State DeploymentModel::stateScale() const {
  const double gm1 = gas_.gamma - 1.0;
  double energy = 0.0;
  double mass = 0.0;
  if (case_.source == Source::Reservoir) {
    const auto& r = case_.reservoir;
    energy = (gas_.ambientPressurePa + r.pressureGaugePa) * r.volumeM3 / gm1;
    mass = energy * gm1 / (gas_.R * r.temperatureK);
  } else {
    const auto& curve = case_.inflator.tankCurve.risePa();
    const double peakRise = *std::max_element(curve.begin(), curve.end());
    energy = case_.inflator.tankVolumeM3 * peakRise / gm1;
    mass = energy / (gas_.cp * case_.inflator.temperatureK);
  }
  constexpr double kFabricSpeedMS = 50.0;  // typical unfolding speed of the bag skin
  constexpr double kTargetSpeedMS = 10.0;
  const double travel = case_.bag.travelM;
  State s;
  s << mass, energy, mass, energy, case_.bag.deployedVolumeM3, case_.bag.massKg * kFabricSpeedMS,
      travel, kTargetSpeedMS, travel, kTargetSpeedMS, case_.bag.deployedVolumeM3, energy, energy,
      energy;
  return s;
}

}  // namespace ats::model
