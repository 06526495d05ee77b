// The CFC filters of STANDARDS.md §3.1 against what they must be by definition: coefficients
// worked out by hand from the formulas, the −3 dB point measured on filtered sines, zero phase,
// unity DC gain, the end handling of ISO 6487 Annex A, and the guard on classes the rate cannot
// carry.
#include "analysis/cfc_filter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "model/error.h"
#include "tests/support/tolerance.h"

namespace ats::analysis {
namespace {

constexpr double kPi = 3.14159265358979323846;

// --- Coefficients, by hand from the formulas (T = 1/5000 s = 0.0002 s) -------------------------
//   ω_d = 2π·CFC·k,  wa = tan(ω_d·T/2),  D = 1 + √2·wa + wa²,
//   a0 = wa²/D, a1 = 2a0, a2 = a0, b1 = −2(wa² − 1)/D, b2 = (−1 + √2·wa − wa²)/D.
struct HandCoefficients {
  int cfc;
  CfcVariant variant;
  double a0, b1, b2;
};

// CFC 60, J211 (k = 2.0775): ω_d = 2π·124.65 = 783.199049 rad/s; ω_d·T/2 = 0.0783199049;
//   wa = tan(0.0783199049) = 0.078480437 (x + x³/3 + 2x⁵/15); wa² = 0.006159179;
//   √2·wa = 0.110988098; D = 1 + 0.110988098 + 0.006159179 = 1.117147277;
//   a0 = 0.006159179/D = 0.0055133098; b1 = −2(0.006159179 − 1)/D = 1.987681642/D = 1.779247627;
//   b2 = (−1 + 0.110988098 − 0.006159179)/D = −0.895171081/D = −0.801300866.
// CFC 60, ISO 6487 (k = 25/12): ω_d = 2π·125 = 250π; ω_d·T/2 = π/40 = 0.0785398163;
//   wa = tan(π/40) = 0.078701707; wa² = 0.006193959; √2·wa = 0.111301021; D = 1.117494980;
//   a0 = 0.006193959/D = 0.0055427172; b1 = 1.987612083/D = 1.778631778;
//   b2 = (−1 + 0.111301021 − 0.006193959)/D = −0.894892937/D = −0.800802647.
// CFC 180, J211: ω_d = 2π·373.95 = 2349.597146 rad/s; ω_d·T/2 = 0.2349597146;
//   wa = tan(0.2349597146) = 0.239381109; wa² = 0.057303316; √2·wa = 0.338536011;
//   D = 1.395839327; a0 = 0.057303316/D = 0.041052945; b1 = 1.885393369/D = 1.350723778;
//   b2 = (−1 + 0.338536011 − 0.057303316)/D = −0.718767304/D = −0.514935559.
// CFC 180, ISO 6487: ω_d = 2π·375 = 750π; ω_d·T/2 = 3π/40 = 0.2356194490;
//   wa = tan(3π/40) = 0.240078759; wa² = 0.057637811; √2·wa = 0.339522637; D = 1.397160448;
//   a0 = 0.057637811/D = 0.041253537; b1 = 1.884724379/D = 1.348967745;
//   b2 = (−1 + 0.339522637 − 0.057637811)/D = −0.718115173/D = −0.513981894.
const HandCoefficients kHand[] = {
    {60, CfcVariant::SaeJ211, 5.513309769e-3, 1.779247627, -0.801300866},
    {60, CfcVariant::Iso6487, 5.542717210e-3, 1.778631778, -0.800802647},
    {180, CfcVariant::SaeJ211, 4.105294529e-2, 1.350723778, -0.514935559},
    {180, CfcVariant::Iso6487, 4.125353724e-2, 1.348967745, -0.513981894},
};

TEST(CfcCoefficients, MatchTheHandComputationAt5kHz) {
  for (const HandCoefficients& h : kHand) {
    SCOPED_TRACE("CFC " + std::to_string(h.cfc) + " " + toString(h.variant));
    const CfcCoefficients c = cfcCoefficients(h.cfc, 5000, h.variant);
    EXPECT_REL_NEAR(c.a0, h.a0, 1e-8);
    EXPECT_REL_NEAR(c.a1, 2 * h.a0, 1e-8);
    EXPECT_REL_NEAR(c.a2, h.a0, 1e-8);
    EXPECT_REL_NEAR(c.b1, h.b1, 1e-8);
    EXPECT_REL_NEAR(c.b2, h.b2, 1e-8);
    // One pass has unity gain at DC: (a0 + a1 + a2) / (1 − b1 − b2) = 1.
    EXPECT_REL_NEAR((c.a0 + c.a1 + c.a2) / (1 - c.b1 - c.b2), 1.0, 1e-12);
  }
}

TEST(CfcCoefficients, TheTwoVariantsDiffer) {
  // 2.0775 vs 25/12 = 2.08333: the ISO design frequency is 0.28 % higher, so its a0 is larger.
  const CfcCoefficients j = cfcCoefficients(180, 5000, CfcVariant::SaeJ211);
  const CfcCoefficients i = cfcCoefficients(180, 5000, CfcVariant::Iso6487);
  EXPECT_GT(i.a0, j.a0 * 1.004);
}

// --- Frequency response, measured -------------------------------------------------------------

/// Least-squares amplitude and phase of y ≈ A sin(ωt + φ) over scans [first, last).
struct SineFit {
  double amplitude = 0;
  double phase = 0;
};
SineFit fitSine(const std::vector<double>& y, double frequencyHz, double rateHz, std::size_t first,
                std::size_t last) {
  double ss = 0, sc = 0, cc = 0, ys = 0, yc = 0;
  for (std::size_t k = first; k < last; ++k) {
    const double w = 2 * kPi * frequencyHz * static_cast<double>(k) / rateHz;
    const double s = std::sin(w), c = std::cos(w);
    ss += s * s;
    sc += s * c;
    cc += c * c;
    ys += y[k] * s;
    yc += y[k] * c;
  }
  const double det = ss * cc - sc * sc;
  const double p = (ys * cc - yc * sc) / det;  // y = p sin + q cos
  const double q = (yc * ss - ys * sc) / det;
  return {std::hypot(p, q), std::atan2(q, p)};
}

std::vector<double> sine(double frequencyHz, double rateHz, std::size_t n) {
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k)
    x[k] = std::sin(2 * kPi * frequencyHz * static_cast<double>(k) / rateHz);
  return x;
}

/// The steady-state gain of the filter at a frequency: a 2 s sine, filtered, fitted over its
/// middle second (well away from the end handling).
double gainAt(double frequencyHz, int cfc, double rateHz, CfcVariant variant) {
  const auto n = static_cast<std::size_t>(2 * rateHz);
  const std::vector<double> y = cfcFilter(sine(frequencyHz, rateHz, n), cfc, rateHz, variant);
  return fitSine(y, frequencyHz, rateHz, n / 4, 3 * n / 4).amplitude;
}

/// The frequency where the gain is 1/√2 (−3 dB), by bisection (the gain falls monotonically).
double measuredMinus3dBHz(int cfc, double rateHz, CfcVariant variant) {
  double low = 0.5 * cfcCornerHz(cfc), high = 1.5 * cfcCornerHz(cfc);
  const double target = 1 / std::sqrt(2.0);
  for (int i = 0; i < 30; ++i) {
    const double mid = 0.5 * (low + high);
    (gainAt(mid, cfc, rateHz, variant) > target ? low : high) = mid;
  }
  return 0.5 * (low + high);
}

/// The −3 dB point the formulas imply. One pass of the bilinear-transformed Butterworth has
/// |H(f)|² = 1/(1 + (tan(πf/fs)/wa)⁴); two passes |H|⁴ = 1/2 at tan(πf/fs) = (√2 − 1)^¼·wa, i.e.
/// f = fs/π · atan(0.802243·tan(π·CFC·k/fs)). For fs → ∞ this is 0.802243·k·CFC = 5/3·CFC (J211).
double formulaMinus3dBHz(int cfc, double rateHz, CfcVariant variant) {
  const double k = variant == CfcVariant::SaeJ211 ? 2.0775 : 25.0 / 12.0;
  const double r = std::pow(std::sqrt(2.0) - 1, 0.25);
  return rateHz / kPi * std::atan(r * std::tan(kPi * cfc * k / rateHz));
}

struct Corner {
  int cfc;
  double rateHz;
};

TEST(CfcFilter, Minus3dBWithinOnePercentOfTheClassFrequency) {
  for (const Corner c : {Corner{60, 5000}, Corner{180, 5000}, Corner{600, 20000}}) {
    for (const CfcVariant v : {CfcVariant::SaeJ211, CfcVariant::Iso6487}) {
      SCOPED_TRACE("CFC " + std::to_string(c.cfc) + " at " + std::to_string(c.rateHz) + " Hz, " +
                   toString(v));
      const double f = measuredMinus3dBHz(c.cfc, c.rateHz, v);
      EXPECT_REL_NEAR(f, cfcCornerHz(c.cfc), 0.01);
      // And where the formulas put it, to the bisection's and the fit's precision.
      EXPECT_REL_NEAR(f, formulaMinus3dBHz(c.cfc, c.rateHz, v), 2e-4);
    }
  }
}

TEST(CfcFilter, Cfc1000Minus3dBIsWhereTheFormulasPutIt) {
  // The table's 1650 Hz is J211's rounded F_N: the formulas aim the two-pass −3 dB point at
  // 5/3·CFC = 1666.7 Hz (+1.0 %) and the bilinear warping at 20 kHz (fs = 12·f−3dB) moves it to
  // 1687.8 Hz (J211, +2.3 %) and 1692.6 Hz (ISO 6487, +2.6 %). No rate brings it within 1 % of
  // 1650 Hz, so the check here is against the formula's point, and loosely against the table.
  for (const CfcVariant v : {CfcVariant::SaeJ211, CfcVariant::Iso6487}) {
    SCOPED_TRACE(toString(v));
    const double f = measuredMinus3dBHz(1000, 20000, v);
    const double expected = v == CfcVariant::SaeJ211 ? 1687.77 : 1692.63;  // from the formula
    EXPECT_REL_NEAR(formulaMinus3dBHz(1000, 20000, v), expected, 1e-5);
    EXPECT_REL_NEAR(f, expected, 2e-4);
    EXPECT_REL_NEAR(f, 1650, 0.03);
  }
}

TEST(CfcFilter, TwoPassesPutMinus6dBNotMinus3dBAtTheDesignFrequency) {
  // The pitfall of STANDARDS.md: the −3 dB point is 0.80 of the design frequency, so at
  // 2.0775·CFC the two-pass gain is 1/2 (one pass 1/√2 there).
  const double design = 5000 / kPi * std::atan(std::tan(kPi * 180 * 2.0775 / 5000));
  EXPECT_REL_NEAR(gainAt(design, 180, 5000, CfcVariant::SaeJ211), 0.5, 1e-4);
}

TEST(CfcFilter, IsZeroPhase) {
  // 50 Hz at 5 kHz: 100 scans per period, the peaks of sin on scans 25 + 100 m. A single pass of
  // CFC 180 would delay them by ≈ 3 scans; the two-pass filter must leave them where they are.
  const std::size_t n = 5000;
  const std::vector<double> x = sine(50, 5000, n);
  for (const CfcVariant v : {CfcVariant::SaeJ211, CfcVariant::Iso6487}) {
    const std::vector<double> y = cfcFilter(x, 180, 5000, v);
    EXPECT_NEAR(fitSine(y, 50, 5000, 500, 4500).phase, 0.0, 1e-6);
    for (std::size_t peak = 525; peak < 4500; peak += 100) {
      EXPECT_GT(y[peak], y[peak - 1]) << "scan " << peak;
      EXPECT_GT(y[peak], y[peak + 1]) << "scan " << peak;
    }
    // And at a frequency near the corner, where a phase error would be largest.
    const std::vector<double> y2 = cfcFilter(sine(250, 5000, n), 180, 5000, v);
    EXPECT_NEAR(fitSine(y2, 250, 5000, 500, 4500).phase, 0.0, 1e-6);
  }
}

TEST(CfcFilter, HasUnityDcGainAndPassesARampToTheEnds) {
  const std::vector<double> constant(3000, 7.5);
  for (const int cfc : {60, 180}) {
    for (const double y : cfcFilter(constant, cfc, 5000, CfcVariant::SaeJ211))
      EXPECT_REL_NEAR(y, 7.5, 1e-12);
  }
  // Point-reflected padding continues a straight line, so a ramp comes out unchanged up to its
  // ends (an even mirror or zero padding would bend both ends). CFC 180 at 5 kHz: the start-up
  // transient decays as |pole|^100 = 0.7176^100 ≈ 4e-15 within the 100 padding samples.
  std::vector<double> ramp(2000);
  for (std::size_t k = 0; k < ramp.size(); ++k)
    ramp[k] = -3 + 0.01 * static_cast<double>(k);
  const std::vector<double> y = cfcFilter(ramp, 180, 5000, CfcVariant::Iso6487);
  for (std::size_t k = 0; k < ramp.size(); ++k)
    ASSERT_NEAR(y[k], ramp[k], 1e-9) << "scan " << k;
}

/// STANDARDS.md §3.1 transcribed literally: pad max(100, 10 ms) point-reflected (at most N − 1),
/// forward pass with Y[0] = Y[1] = mean of its first 10 inputs, reverse, the same pass, reverse,
/// crop.
std::vector<double> referenceFilter(const std::vector<double>& x, int cfc, double rate,
                                    CfcVariant variant) {
  const CfcCoefficients c = cfcCoefficients(cfc, rate, variant);
  const std::size_t n = x.size();
  const std::size_t pad = std::min<std::size_t>(
      std::max<std::size_t>(100, static_cast<std::size_t>(std::ceil(0.01 * rate))), n - 1);
  std::vector<double> p;
  for (std::size_t i = pad; i-- > 0;)
    p.push_back(2 * x[0] - x[i + 1]);
  p.insert(p.end(), x.begin(), x.end());
  for (std::size_t i = 0; i < pad; ++i)
    p.push_back(2 * x[n - 1] - x[n - 2 - i]);
  auto pass = [&](const std::vector<double>& in) {
    std::vector<double> out(in.size());
    const std::size_t m = std::min<std::size_t>(10, in.size());
    double mean = 0;
    for (std::size_t k = 0; k < m; ++k)
      mean += in[k] / static_cast<double>(m);
    for (std::size_t k = 0; k < in.size(); ++k) {
      out[k] = k < 2 ? mean
                     : c.a0 * in[k] + c.a1 * in[k - 1] + c.a2 * in[k - 2] + c.b1 * out[k - 1] +
                           c.b2 * out[k - 2];
    }
    return out;
  };
  std::vector<double> y = pass(p);
  std::reverse(y.begin(), y.end());
  y = pass(y);
  std::reverse(y.begin(), y.end());
  return std::vector<double>(y.begin() + static_cast<std::ptrdiff_t>(pad),
                             y.begin() + static_cast<std::ptrdiff_t>(pad + n));
}

TEST(CfcFilter, DoesExactlyWhatTheStandardsNoteDescribes) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal(0, 1);
  for (const std::size_t n : {2u, 3u, 5u, 11u, 50u, 101u, 1000u, 1001u}) {
    for (const double rate : {5000.0, 20000.0}) {  // 100-sample and 200-sample (10 ms) padding
      std::vector<double> x(n);
      for (double& v : x)
        v = 100 + 10 * normal(rng);
      const std::vector<double> expected = referenceFilter(x, 180, rate, CfcVariant::SaeJ211);
      const std::vector<double> y = cfcFilter(x, 180, rate, CfcVariant::SaeJ211);
      ASSERT_EQ(y.size(), n);
      for (std::size_t k = 0; k < n; ++k)
        ASSERT_NEAR(y[k], expected[k], 1e-11) << "n " << n << " rate " << rate << " scan " << k;
    }
  }
  EXPECT_EQ(cfcFilter({4.25}, 60, 5000, CfcVariant::SaeJ211), std::vector<double>{4.25});
  EXPECT_TRUE(cfcFilter({}, 60, 5000, CfcVariant::SaeJ211).empty());
}

TEST(CfcFilter, LeavesItsInputUnchanged) {
  std::vector<double> x = sine(120, 5000, 1234);
  x[17] = 5;  // a spike, so the filter has something to change
  const std::vector<double> copy = x;
  const std::vector<double> y = cfcFilter(x, 60, 5000, CfcVariant::Iso6487);
  EXPECT_EQ(x, copy);
  EXPECT_NE(y, copy);
}

// --- The guard ----------------------------------------------------------------------------------

TEST(CfcGuard, RefusesCfc600At5kHzNamingTheRateNeeded) {
  try {
    requireCfcSupported(600, 5000);
    FAIL() << "CFC 600 at 5 kHz must be refused";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "cfc");
    EXPECT_EQ(e.detail(), "CFC 600 needs at least 6000 Hz sampling; this run has 5000 Hz");
    EXPECT_EQ(e.hint(), "use CFC 180 or 60 at this rate, or record at ≥ 6 kHz");
  }
  try {
    requireCfcSupported(1000, 5000);
    FAIL() << "CFC 1000 at 5 kHz must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("10000 Hz"), std::string::npos) << e.what();
  }
  EXPECT_THROW(cfcFilter(std::vector<double>(100, 1.0), 600, 5000, CfcVariant::SaeJ211),
               InputError);
}

TEST(CfcGuard, AcceptsWhatTheRateCarries) {
  EXPECT_NO_THROW(requireCfcSupported(60, 5000));
  EXPECT_NO_THROW(requireCfcSupported(180, 5000));
  EXPECT_NO_THROW(requireCfcSupported(600, 6000));  // exactly 6 × 1000 Hz
  EXPECT_NO_THROW(requireCfcSupported(1000, 10000));
  // The table's 10 kHz for CFC 1000 (6 × 5/3·1000 Hz), not 6 × the rounded 1650 Hz.
  EXPECT_THROW(requireCfcSupported(1000, 9900), InputError);
  EXPECT_THROW(requireCfcSupported(180, 1799), InputError);
  EXPECT_EQ(cfcMinimumSampleRateHz(180), 1800);
}

TEST(CfcGuard, RefusesWhatIsNotAClass) {
  EXPECT_THROW(requireCfcSupported(100, 5000), InputError);
  EXPECT_THROW(cfcCornerHz(0), InputError);
  EXPECT_THROW(cfcCoefficients(180, 0, CfcVariant::SaeJ211), InputError);
}

TEST(CfcVariant, ReadsAndWritesItsName) {
  EXPECT_EQ(cfcVariantFrom("j211"), CfcVariant::SaeJ211);
  EXPECT_EQ(cfcVariantFrom("iso6487"), CfcVariant::Iso6487);
  EXPECT_STREQ(toString(CfcVariant::Iso6487), "iso6487");
  try {
    cfcVariantFrom("butterworth", "variant");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "variant");
  }
}

}  // namespace
}  // namespace ats::analysis
