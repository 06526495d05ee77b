#include "iso18571.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

#include "model/error.h"

// ISO/TS 18571 objective rating, per STANDARDS.md §3.3 (the OpenVT/TU Graz reference
// implementation and its defaults). Notation: T the reference (test), C the comparison (model),
// N samples on one time base of step dt.
//
// Choices where the standard's outline leaves room (each matches the reference implementation
// unless it says otherwise):
// - Phase: lags 1 … floor(εP·N), each tried "C lags T" first, then "C leads T"; a lag replaces the
//   best only if its ρ is larger by more than kCorrelationTie, so equal correlations keep the
//   smaller shift (the reference's strict ">" in exact arithmetic; the tolerance keeps rounding
//   from deciding between correlations that are equal, e.g. a straight ramp against itself).
//   A segment of zero variance has no ρ and never wins.
// - Magnitude DTW: band |i − j| < radius with radius = min(n, max(1, ceil(0.1·n))), n the length
//   of the shifted curves; ties vertical > horizontal > diagonal.
// - A norm ratio with a zero reference norm (a flat reference after the shift) is 0 when the
//   numerator is 0 too, else +∞ (the reference divides 0/0 to NaN).

namespace ats::analysis {
namespace {

constexpr std::size_t kMinimumSamples = 10;
constexpr double kCorrelationTie = 1e-12;
/// A segment is flat (has no ρ) when its centred sum of squares is below this fraction of the
/// whole curve's, or below rounding (kRounding) of the curve's uncentred sum of squares.
constexpr double kFlatSegment = 1e-13;
constexpr double kRounding = 64 * std::numeric_limits<double>::epsilon();
constexpr int kSmoothingHalfWidth = 4;  // the 9-point moving average of the slope
/// The resampling overload's limit: 10⁷ samples is 1000 s at 10 kHz (and the DTW's band alone
/// needs n·(2·ceil(n/10) − 1) bytes, 5 MB at 5 000 samples, 200 MB at 32 768).
constexpr double kMaxResampled = 1e7;

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

// ---------------------------------------------------------------------------------------------
// Validation

void requireFinite(const std::vector<double>& values, const std::string& field) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw InputError(field, "sample " + std::to_string(i) + " is not a finite number",
                       "remove or repair the sample before rating the curve");
    }
  }
}

void validateCurves(const std::vector<double>& reference, const std::vector<double>& comparison) {
  if (reference.size() != comparison.size()) {
    throw InputError("iso18571.comparison",
                     "has " + std::to_string(comparison.size()) +
                         " samples but the reference has " + std::to_string(reference.size()),
                     "resample both curves to one time base (the resampling overload does this)");
  }
  if (reference.size() < kMinimumSamples) {
    throw InputError("iso18571.reference", std::to_string(reference.size()) +
                                               " samples: at least " +
                                               std::to_string(kMinimumSamples) + " are needed");
  }
  requireFinite(reference, "iso18571.reference");
  requireFinite(comparison, "iso18571.comparison");
  const bool allZero =
      std::all_of(reference.begin(), reference.end(), [](double v) { return v == 0.0; });
  if (allZero) {
    throw InputError("iso18571.reference", "is zero everywhere: the corridor has no width",
                     "rate a reference that has a signal");
  }
}

void requireRange(double value, double low, double high, const std::string& field,
                  const std::string& allowed) {
  if (!(value >= low && value <= high) || !std::isfinite(value)) {
    throw InputError("iso18571." + field, number(value) + " is out of range: allowed " + allowed);
  }
}

void requirePositive(double value, const std::string& field) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw InputError("iso18571." + field, number(value) + " is out of range: allowed value > 0");
  }
}

void validateOptions(const Iso18571Options& o) {
  requireRange(o.corridorInner, 0.0, 1.0, "corridorInner", "0 <= value <= 1");
  if (!(o.corridorOuter > o.corridorInner) || !std::isfinite(o.corridorOuter)) {
    throw InputError("iso18571.corridorOuter",
                     number(o.corridorOuter) + " is out of range: allowed value > corridorInner (" +
                         number(o.corridorInner) + ")");
  }
  requirePositive(o.corridorExponent, "corridorExponent");
  if (!(o.phaseWindow > 0.0 && o.phaseWindow < 1.0)) {
    throw InputError("iso18571.phaseWindow",
                     number(o.phaseWindow) + " is out of range: allowed 0 < value < 1");
  }
  requirePositive(o.phaseExponent, "phaseExponent");
  requirePositive(o.magnitudeLimit, "magnitudeLimit");
  requirePositive(o.magnitudeExponent, "magnitudeExponent");
  requirePositive(o.slopeLimit, "slopeLimit");
  requirePositive(o.timeStepS, "timeStepS");
  const double weights[] = {o.weightCorridor, o.weightPhase, o.weightMagnitude, o.weightSlope};
  const char* names[] = {"weightCorridor", "weightPhase", "weightMagnitude", "weightSlope"};
  double sum = 0.0;
  for (int k = 0; k < 4; ++k) {
    requireRange(weights[k], 0.0, 1.0, names[k], "0 <= value <= 1");
    sum += weights[k];
  }
  if (std::fabs(sum - 1.0) > 1e-9) {
    throw InputError("iso18571.weights",
                     "the four weights sum to " + number(sum) + ": they must sum to 1");
  }
}

// ---------------------------------------------------------------------------------------------
// Corridor

/// Z = mean of the per-sample corridor scores (ISO/TS 18571 corridor rating): with
/// δi = a0·max|T| and δo = b0·max|T|, a sample scores 1 if |C−T| < δi, 0 if |C−T| > δo,
/// else ((δo − |C−T|)/(δo − δi))^kz. Computed on the unshifted curves.
double corridorScore(const std::vector<double>& t, const std::vector<double>& c,
                     const Iso18571Options& o) {
  double tNorm = 0.0;
  for (double v : t) {
    tNorm = std::max(tNorm, std::fabs(v));
  }
  const double inner = o.corridorInner * tNorm;
  const double outer = o.corridorOuter * tNorm;
  double sum = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double d = std::fabs(c[i] - t[i]);
    if (d < inner) {
      sum += 1.0;
    } else if (d <= outer) {
      sum += std::pow((outer - d) / (outer - inner), o.corridorExponent);
    }
  }
  return sum / static_cast<double>(t.size());
}

// ---------------------------------------------------------------------------------------------
// Phase

/// Running sums of a curve, so that any segment's sum and sum of squares is O(1).
struct PrefixSums {
  std::vector<double> sum, squares;
  explicit PrefixSums(const std::vector<double>& x) : sum(x.size() + 1, 0.0), squares(sum) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      sum[i + 1] = sum[i] + x[i];
      squares[i + 1] = squares[i] + x[i] * x[i];
    }
  }
  double sumOf(std::size_t start, std::size_t length) const {
    return sum[start + length] - sum[start];
  }
  double squaresOf(std::size_t start, std::size_t length) const {
    return squares[start + length] - squares[start];
  }
};

/// The curve minus its mean: Pearson's ρ does not change, and the running sums lose less to
/// cancellation.
std::vector<double> centred(const std::vector<double>& x) {
  double mean = 0.0;
  for (double v : x) {
    mean += v;
  }
  mean /= static_cast<double>(x.size());
  std::vector<double> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    out[i] = x[i] - mean;
  }
  return out;
}

/// Σ a[aStart + i]·b[bStart + i], i < length (four partial sums for instruction-level parallelism).
double productSum(const std::vector<double>& a, std::size_t aStart, const std::vector<double>& b,
                  std::size_t bStart, std::size_t length) {
  const double* x = a.data() + aStart;
  const double* y = b.data() + bStart;
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  std::size_t i = 0;
  for (; i + 4 <= length; i += 4) {
    s0 += x[i] * y[i];
    s1 += x[i + 1] * y[i + 1];
    s2 += x[i + 2] * y[i + 2];
    s3 += x[i + 3] * y[i + 3];
  }
  for (; i < length; ++i) {
    s0 += x[i] * y[i];
  }
  return (s0 + s1) + (s2 + s3);
}

/// The two (centred) curves and their running sums, for ρ over any pair of equal segments.
class Correlator {
 public:
  Correlator(const std::vector<double>& t, const std::vector<double>& c)
      : t_(centred(t)),
        c_(centred(c)),
        tSums_(t_),
        cSums_(c_),
        tFlat_(flatBelow(t, tSums_)),
        cFlat_(flatBelow(c, cSums_)) {}

  /// Pearson ρ of T[tStart, tStart+m) against C[cStart, cStart+m); NaN when a segment is flat.
  double rho(std::size_t tStart, std::size_t cStart, std::size_t m) const {
    const double n = static_cast<double>(m);
    const double st = tSums_.sumOf(tStart, m), sc = cSums_.sumOf(cStart, m);
    const double varT = tSums_.squaresOf(tStart, m) - st * st / n;
    const double varC = cSums_.squaresOf(cStart, m) - sc * sc / n;
    if (varT <= tFlat_ || varC <= cFlat_) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    const double cov = productSum(t_, tStart, c_, cStart, m) - st * sc / n;
    return std::clamp(cov / std::sqrt(varT * varC), -1.0, 1.0);
  }

 private:
  static double flatBelow(const std::vector<double>& x, const PrefixSums& centredSums) {
    double squares = 0.0;
    for (double v : x) {
      squares += v * v;
    }
    return kFlatSegment * centredSums.squares.back() + kRounding * squares;
  }

  std::vector<double> t_, c_;
  PrefixSums tSums_, cSums_;
  double tFlat_, cFlat_;
};

/// The shift nε and the overlapping parts of T and C that it leaves.
struct Alignment {
  int shift = 0;  // + : C lags T (C[i + nε] is paired with T[i])
  std::size_t referenceStart = 0, comparisonStart = 0, length = 0;
};

/// nε = the lag of the largest Pearson ρ over |lag| ≤ floor(εP·N) (ISO/TS 18571 phase rating),
/// C lagging tried before C leading at each lag, equal ρ keeping the smaller shift.
Alignment alignPhase(const std::vector<double>& t, const std::vector<double>& c, double window) {
  const std::size_t n = t.size();
  const auto windowLag = static_cast<std::size_t>(std::floor(static_cast<double>(n) * window));
  const std::size_t maxLag = std::min(windowLag, n - 2);
  const Correlator correlator(t, c);
  Alignment best{0, 0, 0, n};
  double bestRho = correlator.rho(0, 0, n);
  if (std::isnan(bestRho)) {
    return best;  // a flat curve: no lag has a correlation to compare
  }
  for (std::size_t lag = 1; lag <= maxLag; ++lag) {
    const std::size_t m = n - lag;
    const Alignment lagging{static_cast<int>(lag), 0, lag, m};
    const Alignment leading{-static_cast<int>(lag), lag, 0, m};
    for (const Alignment& a : {lagging, leading}) {
      const double rho = correlator.rho(a.referenceStart, a.comparisonStart, m);
      if (rho > bestRho + kCorrelationTie) {  // false for NaN
        bestRho = rho;
        best = a;
      }
    }
  }
  return best;
}

/// EP = 1 if nε = 0; 0 if |nε| ≥ εP·N; else ((εP·N − |nε|)/(εP·N))^kp.
double phaseScore(int shift, std::size_t n, const Iso18571Options& o) {
  const double limit = o.phaseWindow * static_cast<double>(n);
  const double magnitude = std::abs(static_cast<double>(shift));
  if (shift == 0) {
    return 1.0;
  }
  if (magnitude >= limit) {
    return 0.0;
  }
  return std::pow((limit - magnitude) / limit, o.phaseExponent);
}

std::vector<double> segment(const std::vector<double>& x, std::size_t start, std::size_t length) {
  const auto first = x.begin() + static_cast<std::ptrdiff_t>(start);
  return std::vector<double>(first, first + static_cast<std::ptrdiff_t>(length));
}

// ---------------------------------------------------------------------------------------------
// Magnitude (DTW)

enum class Step : std::uint8_t { kNone, kVertical, kHorizontal, kDiagonal };

/// The predecessor directions of the banded DTW, one row of 2·radius − 1 cells per i.
class DirectionBand {
 public:
  DirectionBand(std::size_t n, std::size_t radius)
      : radius_(radius), width_(2 * radius - 1), steps_(n * width_, Step::kNone) {}
  Step& at(std::size_t i, std::size_t j) { return steps_[index(i, j)]; }
  Step at(std::size_t i, std::size_t j) const { return steps_[index(i, j)]; }

 private:
  std::size_t index(std::size_t i, std::size_t j) const {
    return i * width_ + (j + radius_ - 1 - i);
  }

  std::size_t radius_, width_;
  std::vector<Step> steps_;
};

/// One row i of the accumulated cost D(i, j) = (C_i − T_j)² + min(D(i−1, j), D(i, j−1),
/// D(i−1, j−1)) over the band, recording the step taken; `previous` is row i−1 (+∞ outside it).
void fillRow(std::size_t i, double ci, const std::vector<double>& t, std::size_t jStart,
             std::size_t jStop, const std::vector<double>& previous, std::vector<double>& current,
             DirectionBand& steps) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double left = kInf;  // D(i, j−1); outside the band at jStart
  for (std::size_t j = jStart; j < jStop; ++j) {
    const double d = ci - t[j];
    const double up = previous[j];
    const double diagonal = j > 0 ? previous[j - 1] : kInf;
    // vertical beats horizontal beats diagonal on ties
    double best = up;
    Step step = Step::kVertical;
    if (diagonal < up) {
      best = diagonal;
      step = Step::kDiagonal;
    }
    if (left < best || (left == best && step == Step::kDiagonal)) {
      best = left;
      step = Step::kHorizontal;
    }
    if (i == 0 && j == 0) {  // the path's start: no predecessor
      best = 0.0;
      step = Step::kNone;
    }
    left = d * d + best;
    current[j] = left;
    steps.at(i, j) = step;
  }
}

/// The path from (n−1, n−1) back to (0, 0) along the recorded steps, returned start first.
std::vector<Iso18571WarpStep> backtrack(const DirectionBand& steps, std::size_t n) {
  std::vector<Iso18571WarpStep> path;
  path.reserve(2 * n);
  std::size_t i = n - 1, j = n - 1;
  path.push_back({i, j});
  while (i > 0 || j > 0) {
    const Step step = steps.at(i, j);
    if (step != Step::kHorizontal) {
      --i;
    }
    if (step != Step::kVertical) {
      --j;
    }
    path.push_back({i, j});
  }
  std::reverse(path.begin(), path.end());
  return path;
}

/// a/b for a norm ratio; a zero reference norm gives 0 if a is 0 too, else +∞.
double normRatio(double numerator, double denominator) {
  if (denominator > 0.0) {
    return numerator / denominator;
  }
  return numerator == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
}

/// εmag = ||Cw − Tw||₁ / ||Tw||₁ over the DTW-warped shifted curves.
double magnitudeError(const std::vector<double>& c, const std::vector<double>& t) {
  double difference = 0.0, reference = 0.0;
  for (const Iso18571WarpStep& s : iso18571WarpPath(c, t, iso18571BandRadius(c.size()))) {
    difference += std::fabs(c[s.comparison] - t[s.reference]);
    reference += std::fabs(t[s.reference]);
  }
  return normRatio(difference, reference);
}

/// EM = 1 if εmag = 0; 0 if εmag > εM*; else ((εM* − εmag)/εM*)^km.
double magnitudeScore(double error, const Iso18571Options& o) {
  if (error == 0.0) {
    return 1.0;
  }
  if (error > o.magnitudeLimit) {
    return 0.0;
  }
  return std::pow((o.magnitudeLimit - error) / o.magnitudeLimit, o.magnitudeExponent);
}

// ---------------------------------------------------------------------------------------------
// Slope

/// dy/dt by central differences inside, one-sided first differences at the two ends.
std::vector<double> derivative(const std::vector<double>& y, double dt) {
  const std::size_t m = y.size();
  std::vector<double> d(m);
  d[0] = (y[1] - y[0]) / dt;
  d[m - 1] = (y[m - 1] - y[m - 2]) / dt;
  for (std::size_t i = 1; i + 1 < m; ++i) {
    d[i] = (y[i + 1] - y[i - 1]) / (2.0 * dt);
  }
  return d;
}

/// Centred moving average of 9 points, narrowing to 7/5/3/1 points towards either end.
std::vector<double> smoothed(const std::vector<double>& d) {
  const auto m = static_cast<std::ptrdiff_t>(d.size());
  std::vector<double> out(d.size());
  for (std::ptrdiff_t i = 0; i < m; ++i) {
    const std::ptrdiff_t h = std::min<std::ptrdiff_t>({kSmoothingHalfWidth, i, m - 1 - i});
    double sum = 0.0;
    for (std::ptrdiff_t k = i - h; k <= i + h; ++k) {
      sum += d[static_cast<std::size_t>(k)];
    }
    out[static_cast<std::size_t>(i)] = sum / static_cast<double>(2 * h + 1);
  }
  return out;
}

/// εslope = ||C' − T'||₁ / ||T'||₁ of the smoothed derivatives of the shifted curves.
double slopeError(const std::vector<double>& c, const std::vector<double>& t, double dt) {
  const std::vector<double> dc = smoothed(derivative(c, dt));
  const std::vector<double> dtRef = smoothed(derivative(t, dt));
  double difference = 0.0, reference = 0.0;
  for (std::size_t i = 0; i < dc.size(); ++i) {
    difference += std::fabs(dc[i] - dtRef[i]);
    reference += std::fabs(dtRef[i]);
  }
  return normRatio(difference, reference);
}

/// ES = 1 if εslope ≤ 0; 0 if εslope ≥ εS*; else (εS* − εslope)/εS*.
double slopeScore(double error, const Iso18571Options& o) {
  if (error <= 0.0) {
    return 1.0;
  }
  if (error >= o.slopeLimit) {
    return 0.0;
  }
  return (o.slopeLimit - error) / o.slopeLimit;
}

// ---------------------------------------------------------------------------------------------
// Resampling

void validateTimes(const std::vector<double>& time, const std::vector<double>& values,
                   const std::string& field) {
  if (time.size() != values.size() || time.size() < 2) {
    throw InputError(field, std::to_string(time.size()) + " times for " +
                                std::to_string(values.size()) +
                                " values: give one time per value, at least two");
  }
  requireFinite(time, field + "TimeS");
  requireFinite(values, field);
  for (std::size_t i = 1; i < time.size(); ++i) {
    if (!(time[i] > time[i - 1])) {
      throw InputError(field + "TimeS", "time must increase strictly (sample " + std::to_string(i) +
                                            ": " + number(time[i]) + " s after " +
                                            number(time[i - 1]) + " s)");
    }
  }
}

/// Linear interpolation of (time, values) at t0 + k·dt, k < count; a grid point past either end
/// by rounding is clamped to it. A grid point on a sample time takes that sample exactly.
std::vector<double> resample(const std::vector<double>& time, const std::vector<double>& values,
                             double t0, double dt, std::size_t count) {
  std::vector<double> out(count);
  std::size_t s = 0;  // time[s] <= t < time[s + 1]
  for (std::size_t k = 0; k < count; ++k) {
    const double t = std::clamp(t0 + static_cast<double>(k) * dt, time.front(), time.back());
    while (s + 2 < time.size() && time[s + 1] <= t) {
      ++s;
    }
    const double w = (t - time[s]) / (time[s + 1] - time[s]);
    out[k] = w == 0.0   ? values[s]
             : w == 1.0 ? values[s + 1]
                        : values[s] + w * (values[s + 1] - values[s]);
  }
  return out;
}

void requireCovered(const std::vector<double>& time, double startS, double lastS, double slack,
                    const std::string& field) {
  if (startS < time.front() - slack || lastS > time.back() + slack) {
    throw InputError(field + "TimeS",
                     "covers " + number(time.front()) + " … " + number(time.back()) +
                         " s but the rating interval is " + number(startS) + " … " + number(lastS) +
                         " s",
                     "choose startS and endS inside both curves");
  }
}

}  // namespace

const char* Iso18571Rating::grade() const {
  if (total > 0.94) {
    return "excellent";
  }
  if (total >= 0.8) {
    return "good";
  }
  if (total >= 0.58) {
    return "fair";
  }
  return "poor";
}

std::size_t iso18571BandRadius(std::size_t n) {
  // ceil(0.1·n) in integers; the min(n, …) of the definition never binds for n ≥ 1
  return std::min(n, std::max<std::size_t>(1, (n + 9) / 10));
}

std::vector<Iso18571WarpStep> iso18571WarpPath(const std::vector<double>& comparison,
                                               const std::vector<double>& reference,
                                               std::size_t bandRadius) {
  const std::size_t n = comparison.size();
  if (reference.size() != n || n == 0) {
    throw InputError("iso18571.reference", "the DTW needs two non-empty curves of one length (" +
                                               std::to_string(n) + " and " +
                                               std::to_string(reference.size()) + " samples)");
  }
  const std::size_t radius = std::clamp<std::size_t>(bandRadius, 1, n);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> previous(n, kInf), current(n, kInf);
  DirectionBand steps(n, radius);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t jStart = i + 1 >= radius ? i + 1 - radius : 0;
    const std::size_t jStop = std::min(n, i + radius);
    fillRow(i, comparison[i], reference, jStart, jStop, previous, current, steps);
    std::swap(previous, current);
  }
  return backtrack(steps, n);
}

Iso18571Rating rateIso18571(const std::vector<double>& reference,
                            const std::vector<double>& comparison, const Iso18571Options& options) {
  validateOptions(options);
  validateCurves(reference, comparison);
  const std::size_t n = reference.size();
  Iso18571Rating r;
  r.corridor = corridorScore(reference, comparison, options);

  const Alignment a = alignPhase(reference, comparison, options.phaseWindow);
  r.phaseShiftSamples = a.shift;
  r.phase = phaseScore(a.shift, n, options);
  const std::vector<double> t = segment(reference, a.referenceStart, a.length);
  const std::vector<double> c = segment(comparison, a.comparisonStart, a.length);

  r.magnitude = magnitudeScore(magnitudeError(c, t), options);
  r.slope = slopeScore(slopeError(c, t, options.timeStepS), options);
  r.total = options.weightCorridor * r.corridor + options.weightPhase * r.phase +
            options.weightMagnitude * r.magnitude + options.weightSlope * r.slope;
  r.timeStepS = options.timeStepS;
  r.startS = 0.0;
  r.endS = static_cast<double>(n - 1) * options.timeStepS;
  return r;
}

Iso18571Rating rateIso18571(const std::vector<double>& referenceTimeS,
                            const std::vector<double>& reference,
                            const std::vector<double>& comparisonTimeS,
                            const std::vector<double>& comparison, double startS, double endS,
                            const Iso18571Options& options) {
  validateOptions(options);
  validateTimes(referenceTimeS, reference, "iso18571.reference");
  validateTimes(comparisonTimeS, comparison, "iso18571.comparison");
  if (!std::isfinite(startS) || !std::isfinite(endS) || !(endS > startS)) {
    throw InputError("iso18571.endS",
                     number(endS) + " s must be after startS (" + number(startS) + " s)");
  }
  const double dt = options.timeStepS;
  // grid points startS + k·dt up to endS; endS itself counts when it is on the grid to rounding
  const double steps = std::floor((endS - startS) / dt + 1e-9);
  if (!(steps + 1 <= kMaxResampled)) {
    throw InputError("iso18571.endS",
                     number(endS - startS) + " s at " + number(dt) + " s steps is " +
                         number(steps + 1) + " samples: allowed at most " + number(kMaxResampled),
                     "check the units of startS and endS (seconds)");
  }
  const auto count = static_cast<std::size_t>(steps) + 1;
  const double lastS = startS + static_cast<double>(count - 1) * dt;
  const double slack = 1e-9 * dt;
  requireCovered(referenceTimeS, startS, lastS, slack, "iso18571.reference");
  requireCovered(comparisonTimeS, startS, lastS, slack, "iso18571.comparison");

  Iso18571Rating r =
      rateIso18571(resample(referenceTimeS, reference, startS, dt, count),
                   resample(comparisonTimeS, comparison, startS, dt, count), options);
  r.startS = startS;
  r.endS = lastS;
  return r;
}

}  // namespace ats::analysis
