#include "model/geometry.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/support/cases.h"
#include "tests/support/tolerance.h"

namespace ats::model {
namespace {

class GeometryTest : public ::testing::Test {
 protected:
  BagParams bag = test::shippedCase("bag_a_ats.case.json").bag;
  BagGeometry geometry{bag};
};

TEST_F(GeometryTest, EllipsoidOfBagA) {
  EXPECT_REL_NEAR(geometry.semiAxisA(), 0.198, 1e-12);
  EXPECT_TRUE(test::isNear(geometry.semiAxisB(), 0.269, 0.005));
  const double a = geometry.semiAxisA();
  const double b = geometry.semiAxisB();
  EXPECT_REL_NEAR(4.0 / 3.0 * M_PI * b * b * a, bag.deployedVolumeM3, 1e-12);
  // β = 3(1−ν)(a+b)/(4Et) ≈ 1.5e-6 /Pa (MODEL.md §5).
  EXPECT_TRUE(test::isNear(geometry.stretchCoefficient(), 1.5e-6, 0.02));
}

TEST_F(GeometryTest, MaxVolumeIsContinuousAtX0AndReachesV1AtXB) {
  const double x0 = bag.x0M;
  EXPECT_REL_NEAR(geometry.maxVolume(x0 * (1 - 1e-12)), geometry.maxVolume(x0 * (1 + 1e-12)), 1e-9);
  const double a = geometry.semiAxisA();
  const double b = geometry.semiAxisB();
  const double a0 = bag.a0OverA * a;
  EXPECT_REL_NEAR(geometry.maxVolume(x0),
                  M_PI * b * b * (2 * a / 3 + a0 - a0 * a0 * a0 / (3 * a * a)),
                  1e-12);  // Eq 14b
  EXPECT_REL_NEAR(geometry.maxVolume(0.0), bag.initialVolumeM3, 1e-12);
  EXPECT_REL_NEAR(geometry.maxVolume(bag.travelM), bag.deployedVolumeM3, 1e-12);
  EXPECT_REL_NEAR(geometry.maxVolume(2 * bag.travelM), bag.deployedVolumeM3, 1e-12);
}

TEST_F(GeometryTest, MaxVolumeSlopeIsTheDerivative) {
  for (double x : {0.01, 0.03, 0.06, 0.1, 0.2, 0.3, 0.39}) {
    const double h = 1e-7;
    const double numeric = (geometry.maxVolume(x + h) - geometry.maxVolume(x - h)) / (2 * h);
    EXPECT_REL_NEAR(geometry.maxVolumeSlope(x), numeric, 1e-6) << "x = " << x;
  }
  EXPECT_NEAR(geometry.maxVolumeSlope(bag.travelM * (1 - 1e-9)), 0.0, 1e-6);
}

TEST_F(GeometryTest, AreaRatchetsFromA0ToA1) {
  const double fullAt =
      bag.initialVolumeM3 + bag.areaVolumeFraction * (bag.deployedVolumeM3 - bag.initialVolumeM3);
  EXPECT_REL_NEAR(geometry.area(bag.initialVolumeM3), bag.initialAreaM2, 1e-12);
  EXPECT_REL_NEAR(geometry.area(fullAt), bag.deployedAreaM2, 1e-12);
  EXPECT_REL_NEAR(geometry.area(bag.deployedVolumeM3), bag.deployedAreaM2, 1e-12);
  EXPECT_REL_NEAR(geometry.area((bag.initialVolumeM3 + fullAt) / 2),
                  (bag.initialAreaM2 + bag.deployedAreaM2) / 2, 1e-12);
  double previous = 0;
  for (double v = bag.initialVolumeM3; v <= bag.deployedVolumeM3; v += 1e-4) {
    EXPECT_GE(geometry.area(v), previous);
    previous = geometry.area(v);
  }
}

TEST_F(GeometryTest, ContactVolumeOfEq13) {
  EXPECT_REL_NEAR(geometry.minContactVolume(0.0), bag.initialVolumeM3, 1e-12);
  EXPECT_REL_NEAR(geometry.minContactVolume(bag.x0M),
                  bag.contactVolumeFraction * bag.deployedVolumeM3, 1e-12);
  EXPECT_REL_NEAR(geometry.minContactVolume(bag.travelM * (1 - 1e-12)), bag.deployedVolumeM3, 1e-9);
  EXPECT_TRUE(std::isinf(geometry.minContactVolume(bag.travelM)));
  EXPECT_FALSE(geometry.canTouch(bag.travelM));
  EXPECT_TRUE(geometry.canTouch(bag.travelM * 0.99));
}

TEST_F(GeometryTest, ContactAreaIsTheSmallestOfItsThreeLimits) {
  // Early: κA (the patch is at most half the skin).
  EXPECT_REL_NEAR(geometry.contactAreaLimit(0.0, bag.initialAreaM2),
                  bag.contactAreaFraction * bag.initialAreaM2, 1e-12);
  // Fully unfolded on the steep linear part below x0: A_c,max.
  ASSERT_GT(geometry.maxVolumeSlope(bag.x0M / 2), bag.maxContactAreaM2);
  EXPECT_REL_NEAR(geometry.contactAreaLimit(bag.x0M / 2, bag.deployedAreaM2), bag.maxContactAreaM2,
                  1e-12);
  // Near x_B: the compatibility limit dV_max/dx (Eq 21).
  const double x = 0.39;
  EXPECT_REL_NEAR(geometry.contactAreaLimit(x, bag.deployedAreaM2), geometry.maxVolumeSlope(x),
                  1e-12);
}

}  // namespace
}  // namespace ats::model
