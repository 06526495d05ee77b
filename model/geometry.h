#pragma once

#include "parameters.h"

namespace ats::model {

/// The bag's volume–area–position functions (MODEL.md §5, paper Eqs 11–16 and 21).
/// x is the target position, measured from the folded bag's front (x = standoff at rest).
class BagGeometry {
 public:
  explicit BagGeometry(const BagParams& bag);

  /// Ellipsoid semi-axes: a = x_B/2 along the deployment, b from V_1 = 4/3 π b² a (m).
  double semiAxisA() const { return a_; }
  double semiAxisB() const { return b_; }

  /// Eq 11: bag surface area (m²) of the largest volume reached so far, V_h (m³); the ratchet
  /// dA/dt ≥ 0 of Eq 12 holds because V_h never decreases.
  double area(double largestVolumeM3) const;

  /// Eqs 14a/15: the largest volume (m³) the bag can hold with the target at x (m): linear from
  /// V_0 at x = 0 to V_max(x_0), the truncated ellipsoid up to V_1 at x_B, V_1 beyond.
  double maxVolume(double xM) const;
  /// dV_max/dx (m²), analytic.
  double maxVolumeSlope(double xM) const;

  /// Eq 13: the smallest volume (m³) at which the bag touches a target at x: linear from V_0 to
  /// θV_1 at x_0, continued linearly to V_1 at x_B. Contact is impossible for x ≥ x_B.
  double minContactVolume(double xM) const;
  bool canTouch(double xM) const { return xM < xB_; }

  /// Eq 21 with the κA cap: the contact patch (m²) before the Δp ramp,
  /// min(dV_max/dx, A_c,max, κ A).
  double contactAreaLimit(double xM, double areaM2) const;

  /// Eq 16: fabric stretch coefficient β (1/Pa): V'_max = (1 + β Δp) V_max.
  double stretchCoefficient() const { return beta_; }

 private:
  BagParams bag_;
  double a_;
  double b_;
  double a0_;
  double xB_;
  double volumeAtX0_;  // V_max(x_0), Eq 14b
  double beta_;
};

}  // namespace ats::model
