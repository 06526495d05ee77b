#include "cfc_filter.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>

#include "model/error.h"

namespace ats::analysis {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSqrt2 = 1.41421356237309504880;
/// SAE J211-1 (MAR95) App. C: ω_d = 2π·CFC·2.0775 (5/3 × the two-pass correction, STANDARDS.md).
constexpr double kJ211Factor = 2.0775;
/// ISO 6487 Annex A: ω_d = 2π·CFC·1.25·5/3 = 2π·CFC·25/12.
constexpr double kIso6487Factor = 25.0 / 12.0;
constexpr int kClasses[] = {1000, 600, 180, 60};

/// A number as the user reads it: 6000, 5512.4, 1.8.
std::string number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

void requireClass(int cfc) {
  if (cfc != 60 && cfc != 180 && cfc != 600 && cfc != 1000) {
    throw InputError("cfc", "CFC " + std::to_string(cfc) +
                                " is not a channel frequency class: allowed 60, 180, 600, 1000");
  }
}

void requireRate(double sampleRateHz) {
  if (!(sampleRateHz > 0) || !std::isfinite(sampleRateHz)) {
    throw InputError("sample rate",
                     number(sampleRateHz) + " Hz is not a sampling rate: it must be > 0");
  }
}

/// The state of one pass of the 2-pole recursion between runs of samples: the last two inputs
/// and outputs.
struct PassState {
  double x1 = 0, x2 = 0;  ///< X[t−1], X[t−2]
  double y1 = 0, y2 = 0;  ///< Y[t−1], Y[t−2]
};

/// Continues a pass over in[0], in[Step], …, in[(n−1)·Step] into out (which may be `in`).
///
/// Y[t] = a0 X[t] + a1 X[t−1] + a2 X[t−2] + b1 Y[t−1] + b2 Y[t−2] is evaluated as
/// b1 Y[t−1] + (u[t] + b2 Y[t−2]) with u the feed-forward part, and two outputs per iteration
/// from the same pair (Y[t−1], Y[t−2]):
///   Y[t+1] = (b1² + b2) Y[t−1] + b1 b2 Y[t−2] + (b1 u[t] + u[t+1]),
/// so the loop-carried dependency is one multiply and one add per two samples (the recursion
/// is latency-bound; this halves its critical path). Same filter, rounding differences only.
template <std::ptrdiff_t Step>
void advance(PassState& s, const CfcCoefficients& c, const double* in, double* out, std::size_t n) {
  const double c1 = c.b1 * c.b1 + c.b2;
  const double c2 = c.b1 * c.b2;
  double x1 = s.x1, x2 = s.x2, y1 = s.y1, y2 = s.y2;
  std::size_t k = 0;
  for (; k + 1 < n; k += 2) {
    const auto i = static_cast<std::ptrdiff_t>(k) * Step;
    const double x0 = in[i];
    const double xn = in[i + Step];
    const double u0 = c.a0 * x0 + c.a1 * x1 + c.a2 * x2;
    const double un = c.a0 * xn + c.a1 * x0 + c.a2 * x1;
    const double y0 = c.b1 * y1 + (u0 + c.b2 * y2);
    const double yn = c1 * y1 + ((c.b1 * u0 + un) + c2 * y2);
    out[i] = y0;
    out[i + Step] = yn;
    x2 = x0;
    x1 = xn;
    y2 = y0;
    y1 = yn;
  }
  if (k < n) {
    const auto i = static_cast<std::ptrdiff_t>(k) * Step;
    const double x0 = in[i];
    const double y0 = c.b1 * y1 + ((c.a0 * x0 + c.a1 * x1 + c.a2 * x2) + c.b2 * y2);
    out[i] = y0;
    x2 = x1;
    x1 = x0;
    y2 = y1;
    y1 = y0;
  }
  s = {x1, x2, y1, y2};
}

/// Starts a pass on its first inputs data[0], data[Step], … (n ≥ 2 of them, in place): the
/// first two outputs are the mean of the pass's first 10 inputs (ISO 6487 Annex A start-up: no
/// feedback spike from a zero initial state); returns the state after them.
template <std::ptrdiff_t Step>
PassState start(double* data, std::size_t n) {
  const std::size_t m = std::min<std::size_t>(10, n);
  double sum = 0;
  for (std::size_t k = 0; k < m; ++k)
    sum += data[static_cast<std::ptrdiff_t>(k) * Step];
  const double mean = sum / static_cast<double>(m);
  PassState s;
  s.x2 = data[0];
  s.x1 = data[Step];
  data[0] = mean;
  data[Step] = mean;
  s.y1 = s.y2 = mean;
  return s;
}

/// One whole pass in place over data[0], data[Step], …, data[(n−1)·Step].
template <std::ptrdiff_t Step>
void passInPlace(double* data, std::size_t n, const CfcCoefficients& c) {
  if (n == 0)
    return;
  if (n == 1) {
    return;  // the mean of its one input: itself
  }
  PassState s = start<Step>(data, n);
  advance<Step>(s, c, data + 2 * Step, data + 2 * Step, n - 2);
}

}  // namespace

const char* toString(CfcVariant variant) {
  switch (variant) {
    case CfcVariant::SaeJ211:
      return "j211";
    case CfcVariant::Iso6487:
      return "iso6487";
  }
  return "?";
}

CfcVariant cfcVariantFrom(const std::string& word, const std::string& field) {
  if (word == "j211")
    return CfcVariant::SaeJ211;
  if (word == "iso6487")
    return CfcVariant::Iso6487;
  throw InputError(field, "'" + word + "' is not a CFC filter variant: allowed j211, iso6487");
}

double cfcCornerHz(int cfc) {
  requireClass(cfc);
  switch (cfc) {
    case 60:
      return 100;
    case 180:
      return 300;
    case 600:
      return 1000;
    default:
      return 1650;
  }
}

double cfcMinimumSampleRateHz(int cfc) {
  // 6 × the −3 dB frequency the filter actually has, 5/3·CFC: 10·CFC, the table's 600 Hz,
  // 1.8 kHz, 6 kHz and 10 kHz (6 × the rounded 1650 Hz of CFC 1000 would give 9.9 kHz).
  requireClass(cfc);
  return 10.0 * cfc;
}

void requireCfcSupported(int cfc, double sampleRateHz) {
  requireClass(cfc);
  requireRate(sampleRateHz);
  const double needed = cfcMinimumSampleRateHz(cfc);
  if (sampleRateHz >= needed)
    return;
  std::vector<int> usable;
  for (int k : kClasses) {
    if (sampleRateHz >= cfcMinimumSampleRateHz(k))
      usable.push_back(k);
  }
  std::string hint;
  if (!usable.empty()) {
    hint = "use CFC ";
    for (std::size_t i = 0; i < usable.size(); ++i) {
      if (i > 0)
        hint += i + 1 == usable.size() ? " or " : ", ";
      hint += std::to_string(usable[i]);
    }
    hint += " at this rate, or ";
  }
  hint += "record at ≥ " + number(needed / 1000) + " kHz";
  throw InputError("cfc",
                   "CFC " + std::to_string(cfc) + " needs at least " + number(needed) +
                       " Hz sampling; this run has " + number(sampleRateHz) + " Hz",
                   hint);
}

CfcCoefficients cfcCoefficients(int cfc, double sampleRateHz, CfcVariant variant) {
  requireClass(cfc);
  requireRate(sampleRateHz);
  const double factor = variant == CfcVariant::SaeJ211 ? kJ211Factor : kIso6487Factor;
  const double wd = 2 * kPi * cfc * factor;  // design frequency, rad/s
  const double halfAngle = wd / sampleRateHz / 2;
  if (!(halfAngle < kPi / 2)) {
    throw InputError("cfc", "CFC " + std::to_string(cfc) + " cannot be designed at " +
                                number(sampleRateHz) + " Hz sampling");
  }
  const double wa = std::sin(halfAngle) / std::cos(halfAngle);  // prewarped: tan(ω_d T/2)
  const double d = 1 + kSqrt2 * wa + wa * wa;
  CfcCoefficients c;
  c.a0 = wa * wa / d;
  c.a1 = 2 * c.a0;
  c.a2 = c.a0;
  c.b1 = -2 * (wa * wa - 1) / d;
  c.b2 = (-1 + kSqrt2 * wa - wa * wa) / d;
  return c;
}

std::vector<double> cfcFilter(const std::vector<double>& x, int cfc, double sampleRateHz,
                              CfcVariant variant) {
  requireCfcSupported(cfc, sampleRateHz);
  const CfcCoefficients c = cfcCoefficients(cfc, sampleRateHz, variant);
  const std::size_t n = x.size();
  if (n == 0)
    return {};

  // Point-reflected padding of max(100 samples, 10 ms) at each end, x[−i−1] = 2x[0] − x[i+1]
  // (and likewise at the tail), as far as the data reach (at most n − 1 samples).
  const auto tenMs = static_cast<std::size_t>(std::ceil(0.010 * sampleRateHz - 1e-9));
  const std::size_t pad = std::min(std::max<std::size_t>(100, tenMs), n - 1);
  std::vector<double> head(pad), tail(pad);
  for (std::size_t i = 0; i < pad; ++i) {
    head[pad - 1 - i] = 2 * x[0] - x[i + 1];
    tail[i] = 2 * x[n - 1] - x[n - 2 - i];
  }
  std::vector<double> y(x);
  if (pad < 10) {
    // Short data: the start-up mean reaches past the padding; filter one joined buffer.
    std::vector<double> work(head);
    work.insert(work.end(), y.begin(), y.end());
    work.insert(work.end(), tail.begin(), tail.end());
    passInPlace<1>(work.data(), work.size(), c);
    passInPlace<-1>(work.data() + work.size() - 1, work.size(), c);
    std::copy(work.begin() + static_cast<std::ptrdiff_t>(pad),
              work.begin() + static_cast<std::ptrdiff_t>(pad + n), y.begin());
    return y;
  }
  // The padded sequence head | x | tail without joining it (no copy of a long record): forward
  // over head, x, tail; backward over tail, x (the head's backward outputs are cropped anyway).
  PassState forward = start<1>(head.data(), pad);
  advance<1>(forward, c, head.data() + 2, head.data() + 2, pad - 2);
  advance<1>(forward, c, y.data(), y.data(), n);
  advance<1>(forward, c, tail.data(), tail.data(), pad);
  PassState backward = start<-1>(tail.data() + pad - 1, pad);
  advance<-1>(backward, c, tail.data() + pad - 3, tail.data() + pad - 3, pad - 2);
  advance<-1>(backward, c, y.data() + n - 1, y.data() + n - 1, n);
  return y;
}

}  // namespace ats::analysis
