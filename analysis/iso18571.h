#pragma once

#include <cstddef>
#include <vector>

/// ISO/TS 18571 objective rating of a comparison curve C (the model) against a reference T (the
/// measurement), per STANDARDS.md §3.3 (the OpenVT/TU Graz reference implementation's defaults).
namespace ats::analysis {

struct Iso18571Options {
  double corridorInner = 0.05;   ///< a0
  double corridorOuter = 0.5;    ///< b0
  double corridorExponent = 2;   ///< kz
  double phaseWindow = 0.2;      ///< εP: largest shift, as a fraction of N
  double phaseExponent = 1;      ///< kp
  double magnitudeLimit = 0.5;   ///< εM*
  double magnitudeExponent = 1;  ///< km
  double slopeLimit = 2.0;       ///< εS*
  double weightCorridor = 0.4, weightPhase = 0.2, weightMagnitude = 0.2, weightSlope = 0.2;
  double timeStepS = 1e-4;  ///< the standard's time base (10 kHz): both curves resampled to it
};

struct Iso18571Rating {
  double total = 0;             ///< R
  double corridor = 0;          ///< Z
  double phase = 0;             ///< EP
  double magnitude = 0;         ///< EM
  double slope = 0;             ///< ES
  int phaseShiftSamples = 0;    ///< nε (+: C lags T)
  double timeStepS = 0;         ///< the interval the curves were rated on
  double startS = 0, endS = 0;  ///< the interval of time rated
  const char* grade() const;  ///< "excellent" (> 0.94), "good" (≥ 0.8), "fair" (≥ 0.58), "poor"
};

/// Rates curves already on one time base (dt = options.timeStepS), of the same length ≥ 10.
/// Throws ats::InputError otherwise.
Iso18571Rating rateIso18571(const std::vector<double>& reference,
                            const std::vector<double>& comparison,
                            const Iso18571Options& options = {});

/// Resamples both curves (linear interpolation) to options.timeStepS over [startS, endS] and
/// rates them; the interval is recorded in the result. Times in s, ascending.
Iso18571Rating rateIso18571(const std::vector<double>& referenceTimeS,
                            const std::vector<double>& reference,
                            const std::vector<double>& comparisonTimeS,
                            const std::vector<double>& comparison, double startS, double endS,
                            const Iso18571Options& options = {});

/// One cell of the magnitude DTW path: sample `comparison` of C aligned with sample `reference` of
/// T.
struct Iso18571WarpStep {
  std::size_t comparison = 0;
  std::size_t reference = 0;
  bool operator==(const Iso18571WarpStep& other) const {
    return comparison == other.comparison && reference == other.reference;
  }
};

/// The Sakoe–Chiba radius of the magnitude DTW for n samples, min(n, max(1, ceil(0.1·n)));
/// a cell (i, j) is inside the band when |i − j| < radius, so radius 1 allows only the diagonal.
std::size_t iso18571BandRadius(std::size_t n);

/// The magnitude DTW path of C against T (same length), from (0, 0) to (n−1, n−1): local cost
/// (C_i − T_j)², steps vertical (i−1, j), horizontal (i, j−1), diagonal (i−1, j−1) of weight 1,
/// ties resolved vertical > horizontal > diagonal (STANDARDS.md §3.3). Banded: O(n·radius) memory.
std::vector<Iso18571WarpStep> iso18571WarpPath(const std::vector<double>& comparison,
                                               const std::vector<double>& reference,
                                               std::size_t bandRadius);

}  // namespace ats::analysis
