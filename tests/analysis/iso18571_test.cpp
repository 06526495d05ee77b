#include "analysis/iso18571.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/input_error.h"
#include "tests/support/tolerance.h"

// Expected values below come from the definitions in STANDARDS.md §3.3, worked by hand in the
// comments; none was taken from a run of the code. The ISO Annex A cases could not be used: their
// input curves (the ISO CSV archive) are not available here, only their expected scores.

namespace ats::analysis {
namespace {

using Path = std::vector<Iso18571WarpStep>;

/// A Gaussian pulse at integer sample m. A curve built from pulse(i − k) is the same pulse
/// delayed by exactly k samples: sample i + k of it is bit-for-bit sample i of pulse(i).
double pulse(int m, double centre, double width, double height = 100.0) {
  const double x = (static_cast<double>(m) - centre) / width;
  return height * std::exp(-0.5 * x * x);
}

std::vector<double> pulseCurve(int n, int delay, double centre, double width) {
  std::vector<double> y(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    y[static_cast<std::size_t>(i)] = pulse(i - delay, centre, width);
  }
  return y;
}

std::vector<double> scaled(const std::vector<double>& y, double s) {
  std::vector<double> out(y);
  for (double& v : out) {
    v *= s;
  }
  return out;
}

std::vector<double> sampleTimes(std::size_t n, double dt) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i) * dt;
  }
  return t;
}

void expectSameRating(const Iso18571Rating& a, const Iso18571Rating& b, double relative) {
  EXPECT_TRUE(test::isNear(a.corridor, b.corridor, relative, relative));
  EXPECT_TRUE(test::isNear(a.phase, b.phase, relative, relative));
  EXPECT_TRUE(test::isNear(a.magnitude, b.magnitude, relative, relative));
  EXPECT_TRUE(test::isNear(a.slope, b.slope, relative, relative));
  EXPECT_TRUE(test::isNear(a.total, b.total, relative, relative));
  EXPECT_EQ(a.phaseShiftSamples, b.phaseShiftSamples);
}

// ------------------------------------------------------------------------------------------------
// Identical curves

TEST(Iso18571Rating, IdenticalCurvesScoreExactlyOne) {
  // |C−T| = 0 < δi everywhere (Z = 1); ρ(0) = 1 is not beaten (nε = 0, EP = 1); the zero-cost
  // DTW path pairs equal values only (εmag = 0, EM = 1); C' = T' (εslope = 0, ES = 1);
  // R = 0.4 + 0.2 + 0.2 + 0.2 = 1.
  const std::vector<double> t = pulseCurve(1000, 0, 400.0, 40.0);
  const Iso18571Rating r = rateIso18571(t, t);
  EXPECT_EQ(r.corridor, 1.0);
  EXPECT_EQ(r.phase, 1.0);
  EXPECT_EQ(r.magnitude, 1.0);
  EXPECT_EQ(r.slope, 1.0);
  EXPECT_EQ(r.total, 1.0);
  EXPECT_EQ(r.phaseShiftSamples, 0);
  EXPECT_STREQ(r.grade(), "excellent");
}

// ------------------------------------------------------------------------------------------------
// Phase: a pure time shift

TEST(Iso18571Rating, TimeShiftLowersPhaseAndCorridorButNotMagnitudeOrSlope) {
  // C is T delayed by k = 50 samples, N = 1000, εP·N = 200. At lag +50 the overlapping parts are
  // identical (ρ = 1), so nε = +50 and EP = (200 − 50)/200 = 0.75 exactly. The shifted,
  // truncated curves are identical, so EM = ES = 1. The corridor is rated on the *unshifted*
  // curves (§3.3): at sample 400 (T's peak) |C − T| = 100·(1 − exp(−0.5·1.25²)) = 54.2 > δo = 50,
  // so at least that sample scores 0 and Z ≤ 999/1000. A shift changes exactly EP and Z.
  const int k = 50;
  const std::vector<double> t = pulseCurve(1000, 0, 400.0, 40.0);
  const std::vector<double> c = pulseCurve(1000, k, 400.0, 40.0);
  const Iso18571Rating r = rateIso18571(t, c);
  EXPECT_EQ(r.phaseShiftSamples, k);
  EXPECT_EQ(r.phase, 0.75);
  EXPECT_TRUE(test::isNear(r.magnitude, 1.0, 1e-9));
  EXPECT_TRUE(test::isNear(r.slope, 1.0, 1e-9));
  EXPECT_LE(r.corridor, 0.999);
  EXPECT_GT(r.corridor, 0.0);
  EXPECT_REL_NEAR(r.total, 0.4 * r.corridor + 0.2 * 0.75 + 0.2 + 0.2, 1e-12);
}

TEST(Iso18571Rating, ComparisonLeadingTheReferenceGivesANegativeShift) {
  // C is T advanced by 30 samples: nε = −30, EP = (200 − 30)/200 = 0.85.
  const std::vector<double> t = pulseCurve(1000, 0, 500.0, 40.0);
  const std::vector<double> c = pulseCurve(1000, -30, 500.0, 40.0);
  const Iso18571Rating r = rateIso18571(t, c);
  EXPECT_EQ(r.phaseShiftSamples, -30);
  EXPECT_EQ(r.phase, 0.85);
  EXPECT_TRUE(test::isNear(r.magnitude, 1.0, 1e-9));
  EXPECT_TRUE(test::isNear(r.slope, 1.0, 1e-9));
}

TEST(Iso18571Rating, StraightRampsCorrelateEquallyAtEveryLagAndAreNotShifted) {
  // Any two segments of straight lines have ρ = 1, at every lag: equal correlations keep the
  // smallest shift, nε = 0 (rounding of the computed ρ must not decide).
  for (const int n : {100, 1000, 4999}) {
    std::vector<double> t(static_cast<std::size_t>(n)), c(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      t[i] = 0.37 * static_cast<double>(i) + 3.1;
      c[i] = 1.3 * t[i] - 0.2;
    }
    const Iso18571Rating r = rateIso18571(t, c);
    EXPECT_EQ(r.phaseShiftSamples, 0) << "n = " << n;
    EXPECT_EQ(r.phase, 1.0) << "n = " << n;
  }
}

TEST(Iso18571Rating, ShiftAtTheEdgeOfThePhaseWindowScoresZero) {
  // N = 100, εP·N = 20; a delay of exactly 20 samples is the largest lag tried and |nε| ≥ εP·N.
  const std::vector<double> t = pulseCurve(100, 0, 40.0, 6.0);
  const std::vector<double> c = pulseCurve(100, 20, 40.0, 6.0);
  const Iso18571Rating r = rateIso18571(t, c);
  EXPECT_EQ(r.phaseShiftSamples, 20);
  EXPECT_EQ(r.phase, 0.0);
  EXPECT_TRUE(test::isNear(r.magnitude, 1.0, 1e-9));
}

TEST(Iso18571Rating, EqualCorrelationsEitherWayPreferTheComparisonLagging) {
  // T a pulse at 500, C two pulses at 450 and 550, N = 1001: both are mirror-symmetric about
  // sample 500, so ρ(+50) = ρ(−50) exactly (each pairs one of C's pulses with T's). Equal
  // correlations are tried "C lags T" first and a later lag must be larger to win: nε = +50,
  // EP = (200.2 − 50)/200.2.
  std::vector<double> c(1001);
  for (int i = 0; i < 1001; ++i) {
    c[static_cast<std::size_t>(i)] = pulse(i, 450.0, 15.0) + pulse(i, 550.0, 15.0);
  }
  const Iso18571Rating r = rateIso18571(pulseCurve(1001, 0, 500.0, 15.0), c);
  EXPECT_EQ(r.phaseShiftSamples, 50);
  EXPECT_REL_NEAR(r.phase, 150.2 / 200.2, 1e-12);
}

// ------------------------------------------------------------------------------------------------
// Magnitude and slope: a scaled curve

TEST(Iso18571Rating, ScaledCurveOnTenSamplesHasMagnitudeAndSlopeErrorOfTheScale) {
  // C = 1.2·T, N = 10. ρ is scale-free, so ρ(0) = 1 and nε = 0, EP = 1.
  // Magnitude: the band radius for n = 10 is ceil(0.1·10) = 1, so only the diagonal is allowed and
  // no warping can happen: εmag = Σ|0.2·T_i| / Σ|T_i| = 0.2, EM = (0.5 − 0.2)/0.5 = 0.6.
  // (With a wider band, warping does change it: DTW pairs 1.2·T_i with a larger T_j where it can.)
  // Slope: differentiation and smoothing are linear, so C' = 1.2·T': εslope = 0.2,
  // ES = (2 − 0.2)/2 = 0.9.
  // Corridor: max|T| = 10, δi = 0.5, δo = 5, |C−T| = 0.2·T_i = 0, .2, .4, .8, 1.6, 2, 1.6, .8,
  // .4, .2: five samples below δi score 1; 0.8 → (4.2/4.5)² = 196/225 (twice);
  // 1.6 → (3.4/4.5)² = 1156/2025 (twice); 2 → (3/4.5)² = 4/9. Z = 16865/20250 = 3373/4050.
  const std::vector<double> t = {0, 1, 2, 4, 8, 10, 8, 4, 2, 1};
  const Iso18571Rating r = rateIso18571(t, scaled(t, 1.2));
  const double z = 3373.0 / 4050.0;
  EXPECT_EQ(r.phaseShiftSamples, 0);
  EXPECT_EQ(r.phase, 1.0);
  EXPECT_REL_NEAR(r.magnitude, 0.6, 1e-12);
  EXPECT_REL_NEAR(r.slope, 0.9, 1e-12);
  EXPECT_REL_NEAR(r.corridor, z, 1e-12);
  EXPECT_REL_NEAR(r.total, 0.4 * z + 0.2 + 0.2 * 0.6 + 0.2 * 0.9, 1e-12);
}

TEST(Iso18571Rating, ShrunkCurveOnTenSamples) {
  // C = 0.7·T: εmag = εslope = 0.3, EM = (0.5 − 0.3)/0.5 = 0.4, ES = (2 − 0.3)/2 = 0.85.
  const std::vector<double> t = {1, 2, 3, 5, 9, 12, 7, 4, 2, 1};
  const Iso18571Rating r = rateIso18571(t, scaled(t, 0.7));
  EXPECT_EQ(r.phaseShiftSamples, 0);
  EXPECT_REL_NEAR(r.magnitude, 0.4, 1e-12);
  EXPECT_REL_NEAR(r.slope, 0.85, 1e-12);
}

TEST(Iso18571Rating, MagnitudeErrorBeyondTheLimitScoresZero) {
  // C = 1.6·T: εmag = 0.6 > εM* = 0.5, EM = 0; εslope = 0.6, ES = (2 − 0.6)/2 = 0.7.
  const std::vector<double> t = {0, 1, 2, 4, 8, 10, 8, 4, 2, 1};
  const Iso18571Rating r = rateIso18571(t, scaled(t, 1.6));
  EXPECT_EQ(r.magnitude, 0.0);
  EXPECT_REL_NEAR(r.slope, 0.7, 1e-12);
}

// Slope of a ramp with one raised sample. T_i = i (dt = 1): T' = 1 everywhere, ||T'||₁ = N = 20.
// C = T with C_m raised by 1. Smoothing is linear, so C' − T' is the smoothed difference e of the
// raw derivatives; no phase lag is tried (εP·N = 0.8 < 1), so the curves are rated unshifted.
Iso18571Rating rateRaisedRamp(std::size_t raised) {
  std::vector<double> t(20), c(20);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = static_cast<double>(i);
    c[i] = t[i] + (i == raised ? 1.0 : 0.0);
  }
  Iso18571Options o;
  o.phaseWindow = 0.04;
  o.timeStepS = 1.0;
  return rateIso18571(t, c, o);
}

TEST(Iso18571Rating, SlopeSmoothingNarrowsAtTheStart) {
  // C_1 raised: raw e_0 = (C_1 − C_0)/1 − 1 = 1 (one-sided end difference), e_1 = 0,
  // e_2 = (C_3 − C_1)/2 − 1 = −1/2. Smoothed over 1, 3, 5, 7, 9, 9, 9 points at i = 0 … 6:
  // 1, 1/6, 1/10, 1/14, 1/18, −1/18, −1/18 (0 beyond). Sum of magnitudes = 316/210,
  // εslope = 316/4200, ES = 1 − εslope/2 = 1 − 316/8400.
  const Iso18571Rating r = rateRaisedRamp(1);
  EXPECT_EQ(r.phaseShiftSamples, 0);
  EXPECT_REL_NEAR(r.slope, 1.0 - 316.0 / 8400.0, 1e-12);
}

TEST(Iso18571Rating, SlopeSmoothingIsNinePointsInside) {
  // C_5 raised: e_4 = +1/2, e_6 = −1/2. Windows holding exactly one of them: i = 2 (5 points,
  // 0 … 4: +1/10), i = 9 and 10 (9 points, 5 … 13 and 6 … 14: −1/18 each). Sum of magnitudes
  // = 1/10 + 1/9 = 19/90, εslope = 19/1800, ES = 1 − 19/3600.
  const Iso18571Rating r = rateRaisedRamp(5);
  EXPECT_REL_NEAR(r.slope, 1.0 - 19.0 / 3600.0, 1e-12);
}

// ------------------------------------------------------------------------------------------------
// Corridor

TEST(Iso18571Rating, ConstantOffsetBetweenTheCorridors) {
  // T = 1, C = 1.2, N = 10: δi = 0.05, δo = 0.5, d = 0.2 → ((0.5 − 0.2)/0.45)² = 4/9 per sample.
  // Flat curves have no correlation, so no shift (EP = 1). εmag = 0.2 (every DTW cell costs the
  // same, the diagonal is the shortest path; n = 10 allows only it anyway): EM = 0.6. Both
  // derivatives are zero: εslope = 0/0, taken as 0 (ES = 1).
  const std::vector<double> t(10, 1.0), c(10, 1.2);
  const Iso18571Rating r = rateIso18571(t, c);
  EXPECT_REL_NEAR(r.corridor, 4.0 / 9.0, 1e-12);
  EXPECT_EQ(r.phaseShiftSamples, 0);
  EXPECT_EQ(r.phase, 1.0);
  EXPECT_REL_NEAR(r.magnitude, 0.6, 1e-12);
  EXPECT_EQ(r.slope, 1.0);
  EXPECT_REL_NEAR(r.total, 0.4 * 4.0 / 9.0 + 0.2 + 0.2 * 0.6 + 0.2, 1e-12);
}

TEST(Iso18571Rating, CorridorScoresEachZone) {
  // T = 1 (δi = 0.05, δo = 0.5); offsets 0, .04 (inner: 1 each), .2, .2, −.2 (4/9 each),
  // .6, −.6 (outer: 0), .05 (on the inner edge: formula gives 1), .5 (on the outer edge: formula
  // gives 0), .1 ((.4/.45)² = 64/81). Z = (3 + 3·4/9 + 64/81)/10 = 415/810.
  const std::vector<double> offsets = {0, 0.04, 0.2, 0.2, 0.6, -0.6, -0.2, 0.05, 0.5, 0.1};
  const std::vector<double> t(10, 1.0);
  std::vector<double> c(10);
  for (std::size_t i = 0; i < c.size(); ++i) {
    c[i] = 1.0 + offsets[i];
  }
  EXPECT_REL_NEAR(rateIso18571(t, c).corridor, 415.0 / 810.0, 1e-12);
}

// ------------------------------------------------------------------------------------------------
// DTW

TEST(Iso18571Dtw, WarpsToPairTheRepeatedSamples) {
  // C = 0 0 1 2, T = 0 1 2 2, full band (radius 4). Costs (C_i − T_j)²:
  //   i=0: 0 1 4 4 | i=1: 0 1 4 4 | i=2: 1 0 1 1 | i=3: 4 1 0 0
  // The only zero-cost path is (0,0) (1,0) (2,1) (3,2) (3,3): C's first sample is held against
  // T's first twice (vertical step), T's last against C's last (horizontal step).
  const Path path = iso18571WarpPath({0, 0, 1, 2}, {0, 1, 2, 2}, 4);
  EXPECT_EQ(path, (Path{{0, 0}, {1, 0}, {2, 1}, {3, 2}, {3, 3}}));
}

TEST(Iso18571Dtw, TiesPreferVerticalThenHorizontalThenDiagonal) {
  // C = T = 0 1 1 2, full band. Accumulated cost D (rows i of C, columns j of T):
  //   i=0: 0 1 2 6 | i=1: 1 0 0 1 | i=2: 2 0 0 1 | i=3: 6 1 1 0
  // At (2,2) all three predecessors (1,2), (2,1), (1,1) have D = 0: vertical wins, and the path
  // from (1,2) continues horizontally to (1,1) (D(1,1) = 0 beats the diagonal D(0,1) = 1).
  // Horizontal-first would give (0,0) (1,1) (2,1) (2,2) (3,3); diagonal-first the diagonal.
  const Path path = iso18571WarpPath({0, 1, 1, 2}, {0, 1, 1, 2}, 4);
  EXPECT_EQ(path, (Path{{0, 0}, {1, 1}, {1, 2}, {2, 2}, {3, 3}}));
}

TEST(Iso18571Dtw, TiesPreferVerticalAndHorizontalOverDiagonal) {
  // C = 0 1 2 3, T = 0 1 3 3, full band. Costs:
  //   i=0: 0 1 9 9 | i=1: 1 0 4 4 | i=2: 4 1 1 1 | i=3: 9 4 0 0
  // Accumulated D:
  //   i=0: 0 1 10 19 | i=1: 1 0 4 8 | i=2: 5 1 1 2 | i=3: 14 5 1 1
  // At (3,3) horizontal D(3,2) = 1 ties diagonal D(2,2) = 1 (vertical D(2,3) = 2): horizontal.
  // At (3,2) vertical D(2,2) = 1 ties diagonal D(2,1) = 1: vertical. Both paths cost 1; a
  // diagonal-first order would give the diagonal.
  const Path path = iso18571WarpPath({0, 1, 2, 3}, {0, 1, 3, 3}, 4);
  EXPECT_EQ(path, (Path{{0, 0}, {1, 1}, {2, 2}, {3, 2}, {3, 3}}));
}

TEST(Iso18571Dtw, RadiusOneAllowsOnlyTheDiagonal) {
  const Path path = iso18571WarpPath({0, 0, 1, 2}, {0, 1, 2, 2}, 1);
  EXPECT_EQ(path, (Path{{0, 0}, {1, 1}, {2, 2}, {3, 3}}));
}

TEST(Iso18571Dtw, BandRadiusIsTenPercentRoundedUp) {
  EXPECT_EQ(iso18571BandRadius(1), 1u);
  EXPECT_EQ(iso18571BandRadius(4), 1u);
  EXPECT_EQ(iso18571BandRadius(10), 1u);
  EXPECT_EQ(iso18571BandRadius(11), 2u);
  EXPECT_EQ(iso18571BandRadius(100), 10u);
  EXPECT_EQ(iso18571BandRadius(5000), 500u);
  EXPECT_EQ(iso18571BandRadius(5001), 501u);
}

TEST(Iso18571Dtw, PathStaysInsideTheBand) {
  // T a pulse, C the same pulse delayed by 30 samples: the unconstrained alignment would need
  // |i − j| = 30, the band of radius 10 keeps every cell within |i − j| < 10.
  const std::vector<double> t = pulseCurve(100, 0, 40.0, 5.0);
  const std::vector<double> c = pulseCurve(100, 30, 40.0, 5.0);
  const Path path = iso18571WarpPath(c, t, 10);
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(path.front(), (Iso18571WarpStep{0, 0}));
  EXPECT_EQ(path.back(), (Iso18571WarpStep{99, 99}));
  for (std::size_t k = 0; k < path.size(); ++k) {
    const auto i = static_cast<long>(path[k].comparison);
    const auto j = static_cast<long>(path[k].reference);
    EXPECT_LT(std::labs(i - j), 10) << "cell " << k;
    if (k > 0) {  // one step of (1,0), (0,1) or (1,1)
      const auto di = i - static_cast<long>(path[k - 1].comparison);
      const auto dj = j - static_cast<long>(path[k - 1].reference);
      EXPECT_TRUE((di == 1 || di == 0) && (dj == 1 || dj == 0) && di + dj > 0) << "step " << k;
    }
  }
}

// ------------------------------------------------------------------------------------------------
// Grades

TEST(Iso18571Grade, Thresholds) {
  const auto grade = [](double total) {
    Iso18571Rating r;
    r.total = total;
    return std::string(r.grade());
  };
  EXPECT_EQ(grade(1.0), "excellent");
  EXPECT_EQ(grade(0.9401), "excellent");
  EXPECT_EQ(grade(0.94), "good");
  EXPECT_EQ(grade(0.8), "good");
  EXPECT_EQ(grade(0.7999), "fair");
  EXPECT_EQ(grade(0.58), "fair");
  EXPECT_EQ(grade(0.5799), "poor");
  EXPECT_EQ(grade(0.0), "poor");
}

// ------------------------------------------------------------------------------------------------
// Input errors

TEST(Iso18571Input, RejectsCurvesOfDifferentLength) {
  const std::vector<double> t(20, 1.0), c(19, 1.0);
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(t, c); }).field(), "iso18571.comparison");
}

TEST(Iso18571Input, RejectsFewerThanTenSamples) {
  const std::vector<double> t(9, 1.0);
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(t, t); }).field(), "iso18571.reference");
  const std::vector<double> ten(10, 1.0);
  EXPECT_NO_THROW(rateIso18571(ten, ten));
}

TEST(Iso18571Input, RejectsNonFiniteSamples) {
  std::vector<double> t(20, 1.0), c(20, 1.0);
  c[7] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(t, c); }).field(), "iso18571.comparison");
  c[7] = 1.0;
  t[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(t, c); }).field(), "iso18571.reference");
}

TEST(Iso18571Input, RejectsAnAllZeroReference) {
  const std::vector<double> t(20, 0.0), c(20, 1.0);
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(t, c); }).field(), "iso18571.reference");
}

TEST(Iso18571Input, RejectsOptionsOutsideTheirRange) {
  const std::vector<double> t = pulseCurve(50, 0, 25.0, 5.0);
  Iso18571Options weights;
  weights.weightCorridor = 0.5;  // sum 1.1
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(t, t, weights); }).field(), "iso18571.weights");
  Iso18571Options window;
  window.phaseWindow = 0.0;
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(t, t, window); }).field(),
            "iso18571.phaseWindow");
  Iso18571Options corridor;
  corridor.corridorOuter = corridor.corridorInner;
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(t, t, corridor); }).field(),
            "iso18571.corridorOuter");
}

TEST(Iso18571Input, RejectsAResamplingIntervalOutsideTheData) {
  const std::vector<double> time = sampleTimes(100, 1e-4);
  const std::vector<double> y = pulseCurve(100, 0, 50.0, 8.0);
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(time, y, time, y, 0.0, 0.02); }).field(),
            "iso18571.referenceTimeS");
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(time, y, time, y, 0.005, 0.005); }).field(),
            "iso18571.endS");
  // 5000 s at 1e-4 s is 5·10⁷ samples: an interval in the wrong unit, refused before resampling
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(time, y, time, y, 0.0, 5000.0); }).field(),
            "iso18571.endS");
  std::vector<double> gap = y;
  gap[40] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(time, y, time, gap, 0.0, 0.009); }).field(),
            "iso18571.comparison");
  std::vector<double> backwards = time;
  std::swap(backwards[10], backwards[11]);
  EXPECT_EQ(test::inputErrorFrom([&] { rateIso18571(time, y, backwards, y, 0.0, 0.009); }).field(),
            "iso18571.comparisonTimeS");
}

// ------------------------------------------------------------------------------------------------
// Resampling

TEST(Iso18571Resample, AlignedDataEqualsTheDirectCallAndRecordsTheInterval) {
  // Both curves already on t = k·1e-4: the grid points are the sample times, so the resampled
  // curves are the inputs and every score is the direct call's.
  const std::vector<double> time = sampleTimes(1000, 1e-4);
  const std::vector<double> t = pulseCurve(1000, 0, 400.0, 40.0);
  const std::vector<double> c = scaled(pulseCurve(1000, 12, 400.0, 40.0), 1.1);
  const Iso18571Rating direct = rateIso18571(t, c);
  const Iso18571Rating resampled = rateIso18571(time, t, time, c, 0.0, time.back());
  expectSameRating(resampled, direct, 0.0);
  EXPECT_EQ(resampled.timeStepS, 1e-4);
  EXPECT_EQ(resampled.startS, 0.0);
  EXPECT_EQ(resampled.endS, time.back());
}

TEST(Iso18571Resample, SubIntervalMatchesTheDirectCallOnTheSlice) {
  // [0.01 s, 0.09 s] on a 1e-4 s grid is samples 100 … 900 of the inputs (to rounding of the
  // grid times, which moves no sample by more than rounding).
  const std::vector<double> time = sampleTimes(1000, 1e-4);
  const std::vector<double> t = pulseCurve(1000, 0, 450.0, 40.0);
  const std::vector<double> c = scaled(pulseCurve(1000, 12, 450.0, 40.0), 0.9);
  const std::vector<double> tSlice(t.begin() + 100, t.begin() + 901);
  const std::vector<double> cSlice(c.begin() + 100, c.begin() + 901);
  const Iso18571Rating resampled = rateIso18571(time, t, time, c, 0.01, 0.09);
  expectSameRating(resampled, rateIso18571(tSlice, cSlice), 1e-9);
  EXPECT_EQ(resampled.startS, 0.01);
  EXPECT_REL_NEAR(resampled.endS, 0.09, 1e-12);
}

TEST(Iso18571Resample, InterpolatesACoarserComparisonLinearly) {
  // C given every 2e-4 s: on the 1e-4 s grid, even points are its samples, odd points the
  // mean of the two neighbours (linear interpolation at the midpoint).
  const std::size_t n = 1001;
  const std::vector<double> time = sampleTimes(n, 1e-4);
  const std::vector<double> t = pulseCurve(static_cast<int>(n), 0, 500.0, 60.0);
  const std::vector<double> coarseTime = sampleTimes(501, 2e-4);
  const std::vector<double> coarse = scaled(pulseCurve(501, 3, 250.0, 30.0), 1.05);
  std::vector<double> expected(n);
  for (std::size_t k = 0; k < n; ++k) {
    expected[k] = k % 2 == 0 ? coarse[k / 2] : 0.5 * (coarse[k / 2] + coarse[k / 2 + 1]);
  }
  const Iso18571Rating r = rateIso18571(time, t, coarseTime, coarse, 0.0, 0.1);
  expectSameRating(r, rateIso18571(t, expected), 1e-9);
  EXPECT_EQ(r.startS, 0.0);
  EXPECT_REL_NEAR(r.endS, 0.1, 1e-12);
}

}  // namespace
}  // namespace ats::analysis
