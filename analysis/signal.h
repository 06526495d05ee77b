#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

/// Offsets, T0 and integration of a shot's channels (engineering units, SI).
namespace ats::analysis {

/// The zero of a channel over a pre-trigger window: its mean, and its standard deviation kept as
/// the channel's noise figure.
struct Offset {
  double mean = 0;
  double noiseStd = 0;
  std::size_t firstScan = 0;
  std::size_t scans = 0;
};
/// Throws ats::InputError if the window is empty or runs past the data.
Offset offsetOver(const std::vector<double>& x, std::size_t firstScan, std::size_t scans);
/// x − offset.mean (a new vector).
std::vector<double> removeOffset(const std::vector<double>& x, const Offset& offset);

enum class T0Source {
  BagPressureRise,  ///< the first sustained P2 rise above a noise-scaled threshold
  FirePlusDelay,    ///< the data do not show it: fire scan + nominal plunger delay
};
const char* toString(T0Source source);

struct T0Options {
  double thresholdSigmas = 6;    ///< the rise must exceed this many noise σ …
  double minimumRisePa = 500;    ///< … and at least this much
  std::size_t sustainScans = 5;  ///< … for this many consecutive scans
  double p1DropWindowS = 0.005;  ///< P1 must fall within this long after T0 to confirm it
  double nominalPlungerDelayS = 0.004;
};

struct T0Result {
  std::size_t scan = 0;
  T0Source source = T0Source::BagPressureRise;
  bool confirmedByP1Drop = false;  ///< P1 fell after T0, as a rupture does
  std::string note;                ///< what was found, for the user and the stored result
};

/// T0 = diaphragm rupture from zeroed P2 and P1 (Pa gauge, offsets removed) with their noise
/// figures. Searches from `searchFromScan` (the fire scan when known). Falls back to
/// fireScan + nominal plunger delay (and says so) when P2 shows no rise; throws ats::Error when
/// neither is possible.
T0Result detectT0(const std::vector<double>& p2, double p2NoiseStd, const std::vector<double>& p1,
                  double sampleRateHz, std::size_t searchFromScan,
                  std::optional<std::size_t> fireScan, const T0Options& options = {});

/// The running trapezoidal integral of y (sampled every dtS) from scan `fromScan`, 0 at and
/// before it: ∫ y dt in y's unit × s. Exact for piecewise-linear y.
std::vector<double> integrateTrapezoid(const std::vector<double>& y, double dtS,
                                       std::size_t fromScan);

}  // namespace ats::analysis
