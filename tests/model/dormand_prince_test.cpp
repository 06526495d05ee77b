#include "model/dormand_prince.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "model/error.h"
#include "tests/support/tolerance.h"

namespace ats::model {
namespace {

using Vector1 = Eigen::Matrix<double, 1, 1>;
using Vector2 = Eigen::Matrix<double, 2, 1>;

template <class V, class F>
struct System {
  F f;
  V derivative(double t, const V& y) const { return f(t, y); }
  V afterStep(V y) const { return y; }
};
template <class V, class F>
System<V, F> makeSystem(F f) {
  return {f};
}

template <class V>
struct Collector {
  std::vector<double> t;
  std::vector<V> y;
  int steps = 0;
  void sample(double time, const V& state) {
    t.push_back(time);
    y.push_back(state);
  }
  void step(double, const V&) { ++steps; }
};

IntegrationOptions withTolerance(double rtol) {
  IntegrationOptions options;
  options.relativeTolerance = rtol;
  options.maxStepS = 1.0;  // let the controller alone choose the steps
  return options;
}

// y' = 5 t⁴ has the solution t⁵, which a 5th-order method integrates exactly; the dense output is
// 4th order, exact for t⁴ (y' = 4 t³).
TEST(DormandPrince, ExactForPolynomialsOfItsOrder) {
  Collector<Vector1> quintic;
  auto fifth =
      makeSystem<Vector1>([](double t, const Vector1&) { return Vector1(5 * std::pow(t, 4)); });
  DormandPrince45<1>::integrate(fifth, 0.0, Vector1(0.0), 2.0, 0.5, Vector1(1.0),
                                withTolerance(1e-6), quintic);
  EXPECT_NEAR(quintic.y.back()[0], 32.0, 1e-11);

  Collector<Vector1> quartic;
  auto fourth =
      makeSystem<Vector1>([](double t, const Vector1&) { return Vector1(4 * t * t * t); });
  DormandPrince45<1>::integrate(fourth, 0.0, Vector1(0.0), 2.0, 0.1, Vector1(1.0),
                                withTolerance(1e-3), quartic);
  ASSERT_EQ(quartic.t.size(), 21u);
  for (std::size_t i = 0; i < quartic.t.size(); ++i) {
    EXPECT_NEAR(quartic.y[i][0], std::pow(quartic.t[i], 4), 1e-11) << "t = " << quartic.t[i];
  }
}

TEST(DormandPrince, SamplesAtFixedIntervalIncludingBothEnds) {
  Collector<Vector1> c;
  auto decay = makeSystem<Vector1>([](double, const Vector1& y) { return Vector1(-y[0]); });
  DormandPrince45<1>::integrate(decay, 0.0, Vector1(1.0), 0.15, 1.0 / 5000, Vector1(1.0),
                                withTolerance(1e-8), c);
  ASSERT_EQ(c.t.size(), 751u);
  for (std::size_t i = 0; i < c.t.size(); ++i) {
    EXPECT_NEAR(c.t[i], i / 5000.0, 1e-15);
    EXPECT_REL_NEAR(c.y[i][0], std::exp(-c.t[i]), 1e-7);
  }
}

// The global error of y' = y at t = 1 stays within a small multiple of the tolerance, and falls
// by orders of magnitude as the tolerance does.
TEST(DormandPrince, ErrorFollowsTheTolerance) {
  auto growth = makeSystem<Vector1>([](double, const Vector1& y) { return y; });
  std::vector<double> errors;
  for (double rtol : {1e-3, 1e-6, 1e-9}) {
    Collector<Vector1> c;
    DormandPrince45<1>::integrate(growth, 0.0, Vector1(1.0), 1.0, 1.0, Vector1(1.0),
                                  withTolerance(rtol), c);
    const double error = std::fabs(c.y.back()[0] - std::exp(1.0)) / std::exp(1.0);
    EXPECT_LT(error, 20 * rtol);
    errors.push_back(error);
  }
  EXPECT_LT(errors[1], errors[0]);
  EXPECT_LT(errors[2], errors[0] / 1000);
}

// The harmonic oscillator's energy is conserved to the tolerance over ten periods.
TEST(DormandPrince, OscillatorKeepsItsEnergy) {
  auto oscillator =
      makeSystem<Vector2>([](double, const Vector2& y) { return Vector2(y[1], -y[0]); });
  Collector<Vector2> c;
  DormandPrince45<2>::integrate(oscillator, 0.0, Vector2(1.0, 0.0), 20 * M_PI, 0.1, Vector2(1, 1),
                                withTolerance(1e-9), c);
  for (std::size_t i = 0; i < c.t.size(); ++i) {
    EXPECT_NEAR(c.y[i].squaredNorm(), 1.0, 1e-7);
    EXPECT_NEAR(c.y[i][0], std::cos(c.t[i]), 1e-6);
  }
}

// afterStep's discrete state is applied and kept: a ratchet holding the largest y seen.
TEST(DormandPrince, AfterStepUpdatesDiscreteStates) {
  struct Ratchet {
    Vector2 derivative(double t, const Vector2&) const { return Vector2(std::cos(t), 0.0); }
    Vector2 afterStep(Vector2 y) const {
      y[1] = std::max(y[1], y[0]);
      return y;
    }
  };
  Collector<Vector2> c;
  DormandPrince45<2>::integrate(Ratchet{}, 0.0, Vector2(0.0, 0.0), 2 * M_PI, 0.1, Vector2(1, 1),
                                withTolerance(1e-8), c);
  EXPECT_NEAR(c.y.back()[0], std::sin(c.t.back()), 1e-7);
  EXPECT_GT(c.y.back()[1], 0.99);  // the largest sin reached at a step end near π/2
  EXPECT_LE(c.y.back()[1], 1.0 + 1e-7);
}

TEST(DormandPrince, StepLimitIsAnError) {
  auto fast =
      makeSystem<Vector1>([](double t, const Vector1&) { return Vector1(std::cos(1e4 * t)); });
  Collector<Vector1> c;
  IntegrationOptions options = withTolerance(1e-10);
  options.maxSteps = 10;
  EXPECT_THROW(
      DormandPrince45<1>::integrate(fast, 0.0, Vector1(0.0), 1.0, 0.1, Vector1(1.0), options, c),
      Error);
}

TEST(DormandPrince, NonFiniteRightHandSideEndsInAnError) {
  auto blowUp = makeSystem<Vector1>(
      [](double t, const Vector1&) { return Vector1(t > 0.5 ? std::nan("") : 1.0); });
  Collector<Vector1> c;
  EXPECT_THROW(DormandPrince45<1>::integrate(blowUp, 0.0, Vector1(0.0), 1.0, 0.1, Vector1(1.0),
                                             withTolerance(1e-6), c),
               Error);
  ASSERT_FALSE(c.y.empty());
  EXPECT_NEAR(c.y.back()[0], c.t.back(), 1e-9);  // everything before the failure was exact
}

}  // namespace
}  // namespace ats::model
