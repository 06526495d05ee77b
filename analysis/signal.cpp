#include "signal.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "model/error.h"

namespace ats::analysis {

namespace {

std::string number(double value, int precision = 4) {
  std::ostringstream out;
  out.precision(precision);
  out << value;
  return out.str();
}

/// A pressure as the user reads it: "500 Pa", "45.13 kPa", "0 Pa" for a dead channel's σ.
std::string pressure(double pa) {
  if (std::fabs(pa) < 0.05)
    return "0 Pa";
  if (std::fabs(pa) >= 1e4)
    return number(pa / 1e3) + " kPa";
  return number(pa) + " Pa";
}

/// The first scan k ≥ from with x[k..k+count−1] all beyond `level` (above it when `above`,
/// below it otherwise) and the run inside [from, end).
std::optional<std::size_t> firstSustained(const std::vector<double>& x, std::size_t from,
                                          std::size_t end, double level, std::size_t count,
                                          bool above) {
  end = std::min(end, x.size());
  count = std::max<std::size_t>(count, 1);
  std::size_t run = 0;
  for (std::size_t k = from; k < end; ++k) {
    const bool beyond = above ? x[k] > level : x[k] < level;
    run = beyond ? run + 1 : 0;
    if (run == count)
      return k + 1 - count;
  }
  return std::nullopt;
}

struct P1Drop {
  bool dropped = false;
  double levelPa = 0;  ///< P1 before T0
  double dropPa = 0;   ///< how far it had fallen by the end of the sustained run
  std::size_t scan = 0;
};

/// Whether P1 falls after `t0` within `windowScans`: its level is the mean over the 10 ms before
/// T0 (the reservoir is still full there: the rarefaction reaches the transducer only after
/// rupture), the drop must exceed max(thresholdSigmas·σ, minimumRisePa) of that window for
/// sustainScans scans.
P1Drop p1DropAfter(const std::vector<double>& p1, std::size_t t0, std::size_t windowScans,
                   double sampleRateHz, const T0Options& options) {
  P1Drop drop;
  if (p1.empty() || t0 == 0 || t0 >= p1.size())
    return drop;
  const auto before = std::max<std::size_t>(
      options.sustainScans, static_cast<std::size_t>(std::lround(0.010 * sampleRateHz)));
  const std::size_t first = t0 > before ? t0 - before : 0;
  const Offset level = offsetOver(p1, first, t0 - first);
  const double threshold =
      std::max(options.thresholdSigmas * level.noiseStd, options.minimumRisePa);
  const auto k = firstSustained(p1, t0, t0 + windowScans + 1, level.mean - threshold,
                                options.sustainScans, false);
  drop.levelPa = level.mean;
  if (k) {
    drop.dropped = true;
    drop.scan = *k;
    drop.dropPa = level.mean - p1[*k + std::max<std::size_t>(options.sustainScans, 1) - 1];
  }
  return drop;
}

}  // namespace

Offset offsetOver(const std::vector<double>& x, std::size_t firstScan, std::size_t scans) {
  if (scans == 0 || firstScan > x.size() || scans > x.size() - firstScan) {
    throw InputError("offset window", "scans " + std::to_string(firstScan) + " to " +
                                          std::to_string(firstScan + scans) +
                                          " are not inside the data (" + std::to_string(x.size()) +
                                          " scans)");
  }
  Offset offset;
  offset.firstScan = firstScan;
  offset.scans = scans;
  const auto begin = x.begin() + static_cast<std::ptrdiff_t>(firstScan);
  const auto end = begin + static_cast<std::ptrdiff_t>(scans);
  double sum = 0;
  for (auto it = begin; it != end; ++it)
    sum += *it;
  offset.mean = sum / static_cast<double>(scans);
  // Two-pass variance (the mean first): no cancellation for a large offset with small noise.
  double squares = 0;
  for (auto it = begin; it != end; ++it)
    squares += (*it - offset.mean) * (*it - offset.mean);
  offset.noiseStd = scans > 1 ? std::sqrt(squares / static_cast<double>(scans - 1)) : 0.0;
  return offset;
}

std::vector<double> removeOffset(const std::vector<double>& x, const Offset& offset) {
  std::vector<double> y(x.size());
  std::transform(x.begin(), x.end(), y.begin(), [&](double v) { return v - offset.mean; });
  return y;
}

const char* toString(T0Source source) {
  switch (source) {
    case T0Source::BagPressureRise:
      return "bag_pressure_rise";
    case T0Source::FirePlusDelay:
      return "fire_plus_delay";
  }
  return "?";
}

T0Result detectT0(const std::vector<double>& p2, double p2NoiseStd, const std::vector<double>& p1,
                  double sampleRateHz, std::size_t searchFromScan,
                  std::optional<std::size_t> fireScan, const T0Options& options) {
  if (!(sampleRateHz > 0))
    throw InputError("sample rate", number(sampleRateHz) + " Hz: it must be > 0");
  const double threshold = std::max(options.thresholdSigmas * p2NoiseStd, options.minimumRisePa);
  const auto windowScans =
      static_cast<std::size_t>(std::lround(options.p1DropWindowS * sampleRateHz));
  const std::string thresholdText = pressure(threshold) + " (max of " +
                                    number(options.thresholdSigmas) +
                                    " σ = " + pressure(options.thresholdSigmas * p2NoiseStd) +
                                    " and " + pressure(options.minimumRisePa) + ")";

  T0Result result;
  const auto rise =
      firstSustained(p2, searchFromScan, p2.size(), threshold, options.sustainScans, true);
  if (rise) {
    // Back to where the rise leaves the noise: while the scan before is still above 3 σ (never
    // past the search start). A single noise sample above 3 σ next to the rise moves T0 one scan
    // early at most (p ≈ 0.1 %); a rise slower than one scan is followed down to its foot.
    const double foot = std::min(threshold, 3 * p2NoiseStd);
    std::size_t t0 = *rise;
    while (t0 > searchFromScan && p2[t0 - 1] > foot)
      --t0;
    result.scan = t0;
    result.source = T0Source::BagPressureRise;
    result.note = "P2 rose above " + thresholdText + " for " +
                  std::to_string(options.sustainScans) + " scans from scan " +
                  std::to_string(*rise) + "; T0 at scan " + std::to_string(t0) +
                  " where the rise leaves the noise";
  } else {
    if (!fireScan) {
      throw Error("T0 not found: P2 shows no sustained rise above " + thresholdText +
                      " after scan " + std::to_string(searchFromScan) +
                      " and the run has no fire scan to fall back on",
                  "check the P2 channel and the fire loop-back; a misfire shows neither");
    }
    const auto delay =
        static_cast<std::size_t>(std::lround(options.nominalPlungerDelayS * sampleRateHz));
    result.scan = *fireScan + delay;
    if (result.scan >= p2.size()) {
      throw Error("T0 not found: P2 shows no sustained rise above " + thresholdText +
                      ", and fire scan " + std::to_string(*fireScan) + " + the nominal delay is " +
                      "past the end of the data (" + std::to_string(p2.size()) + " scans)",
                  "check the P2 channel and the record length");
    }
    result.source = T0Source::FirePlusDelay;
    result.note = "P2 shows no sustained rise above " + thresholdText + "; T0 = fire scan " +
                  std::to_string(*fireScan) + " + nominal plunger delay " +
                  number(options.nominalPlungerDelayS * 1e3) + " ms = scan " +
                  std::to_string(result.scan);
  }

  const P1Drop drop = p1DropAfter(p1, result.scan, windowScans, sampleRateHz, options);
  result.confirmedByP1Drop = drop.dropped;
  const std::string window = number(options.p1DropWindowS * 1e3) + " ms";
  if (p1.empty()) {
    result.note += "; no P1 channel to confirm it";
  } else if (drop.dropped) {
    result.note += "; P1 fell " + pressure(drop.dropPa) + " by scan " +
                   std::to_string(drop.scan + options.sustainScans - 1) + ", within " + window;
    if (result.source == T0Source::FirePlusDelay)
      result.note += ": the diaphragm did rupture, so the P2 channel may be dead";
  } else {
    result.note += "; not confirmed: P1 did not fall within " + window + " after it";
    if (result.source == T0Source::FirePlusDelay)
      result.note += " (a misfire?)";
  }
  return result;
}

std::vector<double> integrateTrapezoid(const std::vector<double>& y, double dtS,
                                       std::size_t fromScan) {
  const std::size_t n = y.size();
  std::vector<double> out(n, 0.0);
  if (n == 0 || fromScan >= n - 1)
    return out;
  const double h = 0.5 * dtS;
  // out[i] = out[i−1] + h (y[i−1] + y[i]); two steps per iteration from the same out[i−1]
  // (out[i+1] = out[i−1] + h (y[i−1] + 2 y[i] + y[i+1])) so the running sum's dependency chain
  // is one add per two samples.
  double acc = 0;
  std::size_t i = fromScan + 1;
  for (; i + 1 < n; i += 2) {
    const double first = h * (y[i - 1] + y[i]);
    const double second = h * (y[i] + y[i + 1]);
    out[i] = acc + first;
    acc += first + second;
    out[i + 1] = acc;
  }
  if (i < n)
    out[i] = acc + h * (y[i - 1] + y[i]);
  return out;
}

}  // namespace ats::analysis
