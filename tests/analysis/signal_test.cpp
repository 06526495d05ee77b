// Offsets, T0 and the trapezoidal integral on signals whose answers are known by construction.
#include "analysis/signal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "model/error.h"
#include "tests/support/tolerance.h"

namespace ats::analysis {
namespace {

constexpr double kRate = 5000;
constexpr double kDt = 1 / kRate;

// --- Offsets ------------------------------------------------------------------------------------

TEST(Offset, IsTheWindowsMeanWithItsSampleStandardDeviation) {
  const std::vector<double> x = {100, 100, 1, 2, 3, 4, 100};
  const Offset o = offsetOver(x, 2, 4);
  EXPECT_REL_NEAR(o.mean, 2.5, 1e-15);
  // Σ(x − 2.5)² = 2.25 + 0.25 + 0.25 + 2.25 = 5, over n − 1 = 3.
  EXPECT_REL_NEAR(o.noiseStd, std::sqrt(5.0 / 3.0), 1e-15);
  EXPECT_EQ(o.firstScan, 2u);
  EXPECT_EQ(o.scans, 4u);
  const std::vector<double> zeroed = removeOffset(x, o);
  EXPECT_EQ(zeroed[0], 97.5);
  EXPECT_EQ(zeroed[2], -1.5);
  EXPECT_EQ(x[0], 100);  // a new vector
}

TEST(Offset, KeepsTheNoiseOfALargeOffset) {
  // 3e5 Pa ± 1 Pa: a one-pass Σx² − n·mean² would lose the 1 Pa to cancellation.
  std::vector<double> x;
  for (int k = 0; k < 1000; ++k)
    x.push_back(3e5 + (k % 2 == 0 ? 1.0 : -1.0));
  EXPECT_REL_NEAR(offsetOver(x, 0, 1000).noiseStd, std::sqrt(1000.0 / 999.0), 1e-9);
}

TEST(Offset, RefusesAWindowOutsideTheData) {
  const std::vector<double> x(10, 0.0);
  EXPECT_THROW(offsetOver(x, 0, 0), InputError);
  EXPECT_THROW(offsetOver(x, 5, 6), InputError);
  EXPECT_THROW(offsetOver(x, 11, 1), InputError);
  EXPECT_NO_THROW(offsetOver(x, 5, 5));
}

// --- Integration --------------------------------------------------------------------------------

TEST(IntegrateTrapezoid, IsExactForALinearAcceleration) {
  // a(t) = a0 + k t  ⇒  v(t) = a0 (t − t_s) + ½ k (t² − t_s²) from t_s = fromScan·dt.
  const double a0 = 12.5, k = -3400;
  std::vector<double> a(2001);
  for (std::size_t i = 0; i < a.size(); ++i)
    a[i] = a0 + k * static_cast<double>(i) * kDt;
  for (const std::size_t from : {0u, 7u, 1998u}) {
    const std::vector<double> v = integrateTrapezoid(a, kDt, from);
    ASSERT_EQ(v.size(), a.size());
    const double ts = static_cast<double>(from) * kDt;
    for (std::size_t i = 0; i <= from; ++i)
      EXPECT_EQ(v[i], 0.0) << "scan " << i;
    for (std::size_t i = from + 1; i < a.size(); ++i) {
      const double t = static_cast<double>(i) * kDt;
      const double expected = a0 * (t - ts) + 0.5 * k * (t * t - ts * ts);
      ASSERT_TRUE(test::isNear(v[i], expected, 1e-12, 1e-15)) << "from " << from << " scan " << i;
    }
  }
}

TEST(IntegrateTrapezoid, ConvergesAtSecondOrder) {
  // ∫₀¹ cos(3t) dt = sin(3)/3; the trapezoid's error is +dt²/12 (f'(1) − f'(0)) + O(dt⁴), so
  // halving dt divides it by 4.
  auto errorWith = [](std::size_t steps) {
    const double dt = 1.0 / static_cast<double>(steps);
    std::vector<double> y(steps + 1);
    for (std::size_t i = 0; i <= steps; ++i)
      y[i] = std::cos(3 * static_cast<double>(i) * dt);
    return integrateTrapezoid(y, dt, 0).back() - std::sin(3.0) / 3;
  };
  const double coarse = errorWith(100), fine = errorWith(200), finer = errorWith(400);
  // The leading term, by hand: dt²/12 · (−3 sin 3 − 0) = −dt²·sin(3)/4 = −3.528e-6 at dt = 0.01.
  EXPECT_REL_NEAR(coarse, -1e-4 * std::sin(3.0) / 4, 1e-3);
  EXPECT_REL_NEAR(coarse / fine, 4.0, 1e-3);
  EXPECT_REL_NEAR(fine / finer, 4.0, 1e-3);
}

TEST(IntegrateTrapezoid, IsZeroUpToItsStart) {
  const std::vector<double> y(50, 3.0);
  const std::vector<double> v = integrateTrapezoid(y, 0.5, 20);
  for (std::size_t i = 0; i <= 20; ++i)
    EXPECT_EQ(v[i], 0.0);
  EXPECT_REL_NEAR(v[21], 1.5, 1e-15);
  EXPECT_REL_NEAR(v[49], 29 * 1.5, 1e-15);
  EXPECT_EQ(integrateTrapezoid(y, 0.5, 49), std::vector<double>(50, 0.0));
  EXPECT_EQ(integrateTrapezoid(y, 0.5, 80), std::vector<double>(50, 0.0));
  EXPECT_TRUE(integrateTrapezoid({}, 0.5, 0).empty());
}

// --- T0 -----------------------------------------------------------------------------------------

/// A synthetic shot: noise of σ `sigma` Pa (seeded), P2 rising from scan `rupture` (its first
/// non-zero sample), P1 at 400 kPa falling from `rupture + p1DelayScans`.
struct SyntheticShot {
  std::vector<double> p1, p2;
};
SyntheticShot syntheticShot(std::size_t n, std::size_t rupture, double sigma,
                            std::size_t p1DelayScans, std::uint64_t seed,
                            double p2RisePerScan = 0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  SyntheticShot s;
  s.p1.resize(n);
  s.p2.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    double p2 = 0, p1 = 4e5;
    if (k >= rupture) {
      const double m = static_cast<double>(k - rupture + 1);  // 1 on the rupture scan
      // A punch-out rise, 1 − e^(−m/2) of 250 kPa (99 kPa on its first scan), or a ramp.
      p2 = p2RisePerScan > 0 ? p2RisePerScan * m : 2.5e5 * (1 - std::exp(-m / 2));
    }
    if (k >= rupture + p1DelayScans)
      p1 = 4e5 * std::exp(-static_cast<double>(k - rupture - p1DelayScans + 1) / 100.0);
    s.p2[k] = p2 + noise(rng);
    s.p1[k] = p1 + noise(rng);
  }
  return s;
}

TEST(DetectT0, FindsTheRuptureScanOfASteepRise) {
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    // 2 ms of P1 delay (the rarefaction's acoustic path): inside the 5 ms window.
    const SyntheticShot s = syntheticShot(3000, 700, 60, 10, seed);
    const T0Result t0 = detectT0(s.p2, 60, s.p1, kRate, 500, 500u);
    EXPECT_EQ(t0.scan, 700u) << "seed " << seed;
    EXPECT_EQ(t0.source, T0Source::BagPressureRise);
    EXPECT_TRUE(t0.confirmedByP1Drop) << t0.note;
    EXPECT_NE(t0.note.find("P1 fell"), std::string::npos) << t0.note;
  }
}

TEST(DetectT0, FollowsASlowRiseBackToWhereItLeavesTheNoise) {
  // 100 Pa per scan, σ 40 Pa: the threshold max(6σ, 500 Pa) = 500 Pa is crossed for good on the
  // rupture scan + 5 (600 Pa) at the earliest; the rise leaves the 3σ = 120 Pa band on the
  // rupture scan + 1 (200 Pa). Refinement must come back to within a scan of the rupture.
  for (const std::uint64_t seed : {5u, 6u, 7u, 8u}) {
    const SyntheticShot s = syntheticShot(3000, 700, 40, 10, seed, 100);
    const T0Result t0 = detectT0(s.p2, 40, s.p1, kRate, 500, 500u);
    EXPECT_GE(t0.scan, 699u) << "seed " << seed;
    EXPECT_LE(t0.scan, 701u) << "seed " << seed;
  }
}

TEST(DetectT0, IgnoresWhatComesBeforeTheSearchAndShortSpikes) {
  SyntheticShot s = syntheticShot(3000, 700, 50, 10, 9);
  for (std::size_t k = 100; k < 200; ++k)
    s.p2[k] += 1e5;  // before the fire: not the rupture
  for (std::size_t k = 600; k < 604; ++k)
    s.p2[k] += 2e4;  // four scans: shorter than the five the rise must be sustained for
  const T0Result t0 = detectT0(s.p2, 50, s.p1, kRate, 500, 500u);
  EXPECT_EQ(t0.scan, 700u) << t0.note;
}

TEST(DetectT0, IsNotConfirmedWhenP1DoesNotFallInTime) {
  // P1 falls 8 ms after the rise: later than the 5 ms window.
  const SyntheticShot late = syntheticShot(3000, 700, 50, 40, 10);
  const T0Result t0 = detectT0(late.p2, 50, late.p1, kRate, 500, 500u);
  EXPECT_EQ(t0.scan, 700u);
  EXPECT_FALSE(t0.confirmedByP1Drop);
  EXPECT_NE(t0.note.find("not confirmed"), std::string::npos) << t0.note;
  // With a longer window it is.
  T0Options longer;
  longer.p1DropWindowS = 0.010;
  EXPECT_TRUE(detectT0(late.p2, 50, late.p1, kRate, 500, 500u, longer).confirmedByP1Drop);
  // Without P1 there is nothing to confirm it with.
  const T0Result alone = detectT0(late.p2, 50, {}, kRate, 500, 500u);
  EXPECT_EQ(alone.scan, 700u);
  EXPECT_FALSE(alone.confirmedByP1Drop);
}

TEST(DetectT0, FallsBackToTheFirePlusTheNominalDelayWhenP2IsFlat) {
  SyntheticShot s = syntheticShot(3000, 700, 50, 10, 11);
  std::mt19937_64 rng(12);
  std::normal_distribution<double> noise(0, 50);
  for (double& v : s.p2)
    v = noise(rng);  // a dead or disconnected P2, the diaphragm still ruptured (P1 falls)
  const T0Result t0 = detectT0(s.p2, 50, s.p1, kRate, 500, 480u);
  EXPECT_EQ(t0.source, T0Source::FirePlusDelay);
  EXPECT_EQ(t0.scan, 480u + 20u);  // 4 ms at 5 kHz
  EXPECT_NE(t0.note.find("nominal plunger delay"), std::string::npos) << t0.note;
  EXPECT_NE(t0.note.find("no sustained rise"), std::string::npos) << t0.note;
}

TEST(DetectT0, FailsWhenNeitherP2NorTheFireShowIt) {
  const std::vector<double> flat(3000, 0.0);
  EXPECT_THROW(detectT0(flat, 50, flat, kRate, 500, std::nullopt), Error);
  // A fire too close to the end for the nominal delay: no T0 either.
  EXPECT_THROW(detectT0(flat, 50, flat, kRate, 500, 2990u), Error);
}

TEST(DetectT0, NamesItsSources) {
  EXPECT_STREQ(toString(T0Source::BagPressureRise), "bag_pressure_rise");
  EXPECT_STREQ(toString(T0Source::FirePlusDelay), "fire_plus_delay");
}

}  // namespace
}  // namespace ats::analysis
