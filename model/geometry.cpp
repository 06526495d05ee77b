#include "geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ats::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

BagGeometry::BagGeometry(const BagParams& bag)
    : bag_(bag),
      a_(bag.travelM / 2.0),
      b_(std::sqrt(3.0 * bag.deployedVolumeM3 / (4.0 * kPi * a_))),
      a0_(bag.a0OverA * a_),
      xB_(bag.travelM) {
  volumeAtX0_ = kPi * b_ * b_ * (2.0 * a_ / 3.0 + a0_ - a0_ * a0_ * a0_ / (3.0 * a_ * a_));
  const double nu = bag.fabric.poissonRatio;
  const double poissonTerm =
      bag.fabric.stretchFormula == StretchFormula::Membrane ? 1.0 - nu : 1.0 - 2.0 * nu;
  beta_ =
      3.0 * poissonTerm * (a_ + b_) / (4.0 * bag.fabric.youngsModulusPa * bag.fabric.thicknessM);
}

double BagGeometry::area(double largestVolumeM3) const {
  const double unfolded =
      (largestVolumeM3 - bag_.initialVolumeM3) /
      (bag_.areaVolumeFraction * (bag_.deployedVolumeM3 - bag_.initialVolumeM3));
  return bag_.initialAreaM2 +
         (bag_.deployedAreaM2 - bag_.initialAreaM2) * std::clamp(unfolded, 0.0, 1.0);
}

double BagGeometry::maxVolume(double xM) const {
  const double x0 = bag_.x0M;
  if (xM <= x0) {
    return bag_.initialVolumeM3 + (volumeAtX0_ - bag_.initialVolumeM3) * std::max(xM, 0.0) / x0;
  }
  if (xM >= xB_) {
    return bag_.deployedVolumeM3;
  }
  const double tau = a0_ + (a_ - a0_) * (xM - x0) / (xB_ - x0);
  return kPi * b_ * b_ * (2.0 * a_ / 3.0 + tau - tau * tau * tau / (3.0 * a_ * a_));
}

double BagGeometry::maxVolumeSlope(double xM) const {
  const double x0 = bag_.x0M;
  if (xM < x0) {
    return (volumeAtX0_ - bag_.initialVolumeM3) / x0;
  }
  if (xM >= xB_) {
    return 0.0;
  }
  const double tau = a0_ + (a_ - a0_) * (xM - x0) / (xB_ - x0);
  return kPi * b_ * b_ * (1.0 - tau * tau / (a_ * a_)) * (a_ - a0_) / (xB_ - x0);
}

double BagGeometry::minContactVolume(double xM) const {
  const double x0 = bag_.x0M;
  const double v0 = bag_.initialVolumeM3;
  const double vTheta = bag_.contactVolumeFraction * bag_.deployedVolumeM3;
  if (xM <= x0) {
    return v0 + (vTheta - v0) * std::max(xM, 0.0) / x0;
  }
  if (xM < xB_) {
    return vTheta + (bag_.deployedVolumeM3 - vTheta) * (xM - x0) / (xB_ - x0);
  }
  return std::numeric_limits<double>::infinity();
}

double BagGeometry::contactAreaLimit(double xM, double areaM2) const {
  return std::min({maxVolumeSlope(xM), bag_.maxContactAreaM2, bag_.contactAreaFraction * areaM2});
}

}  // namespace ats::model
