#include "shot_analysis.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "model/error.h"
#include "model/units.h"

namespace ats::analysis {

namespace {

std::string number(double value) {
  std::ostringstream out;
  out.precision(4);
  out << value;
  return out.str();
}

/// The first maximum at or after `from` that exceeds `floor` and that the curve then falls below
/// by more than `hysteresis`: a peak that noise (smaller than the hysteresis) cannot fake.
std::optional<std::size_t> confirmedMaximum(const std::vector<double>& x, std::size_t from,
                                            double floor, double hysteresis) {
  if (from >= x.size())
    return std::nullopt;
  std::size_t best = from;
  for (std::size_t k = from; k < x.size(); ++k) {
    if (x[k] > x[best])
      best = k;
    else if (x[best] > floor && x[k] < x[best] - hysteresis)
      return best;
  }
  return std::nullopt;
}

/// The first minimum at or after `from` that the curve then rises above by more than
/// `hysteresis`.
std::optional<std::size_t> confirmedMinimum(const std::vector<double>& x, std::size_t from,
                                            double hysteresis) {
  if (from >= x.size())
    return std::nullopt;
  std::size_t best = from;
  for (std::size_t k = from; k < x.size(); ++k) {
    if (x[k] < x[best])
      best = k;
    else if (x[k] > x[best] + hysteresis)
      return best;
  }
  return std::nullopt;
}

std::size_t argMaxFrom(const std::vector<double>& x, std::size_t from) {
  return static_cast<std::size_t>(
      std::max_element(x.begin() + static_cast<std::ptrdiff_t>(from), x.end()) - x.begin());
}

void requireLength(const std::vector<double>& channel, const char* name, std::size_t scans) {
  if (channel.size() != scans) {
    throw InputError("shot." + std::string(name),
                     std::to_string(channel.size()) + " scans where P2 has " +
                         std::to_string(scans) + ": every channel needs one value per scan");
  }
}

void computeMetrics(ShotAnalysis& a, const std::vector<double>& p1Raw) {
  ShotMetrics& m = a.metrics;
  const std::size_t t0 = a.t0.scan;
  const std::size_t n = a.timeS.size();
  const double rate = a.sampleRateHz;
  auto sinceT0 = [&](double scan) { return (scan - static_cast<double>(t0)) / rate; };

  // Target: peaks of the integrated velocity and of the filtered acceleration from T0 on.
  // Once the bag lets go the target coasts: the velocity is a plateau plus the random walk of the
  // integrated accelerometer noise, σ_v(t) = σ_a·dt·√(scans since T0), and the sample maximum
  // sits wherever that walk peaks. So the peak velocity is the sample maximum, and its time is
  // the first scan within the contiguous band v ≥ v_max − 3 σ_v(record end) around the maximum
  // at which the filtered acceleration is no longer positive (dv/dt = a: where the velocity stops
  // rising); the maximum's own scan if the acceleration stays positive up to it.
  const std::size_t vMax = argMaxFrom(a.velocityMS, t0);
  m.peakTargetVelocityMS = a.velocityMS[vMax];
  const double band =
      3 * a.accelerationOffset.noiseStd / rate * std::sqrt(static_cast<double>(n - t0));
  std::size_t plateau = vMax;
  while (plateau > t0 && a.velocityMS[plateau - 1] >= m.peakTargetVelocityMS - band)
    --plateau;
  std::size_t vPeak = vMax;
  for (std::size_t k = plateau; k < vMax; ++k) {
    if (a.accelerationMS2[k] <= 0) {
      vPeak = k;
      break;
    }
  }
  m.timeOfPeakTargetVelocityS = sinceT0(static_cast<double>(vPeak));
  const std::size_t aPeak = argMaxFrom(a.accelerationMS2, t0);
  m.peakAccelerationMS2 = a.accelerationMS2[aPeak];
  m.timeOfPeakAccelerationS = sinceT0(static_cast<double>(aPeak));
  m.peakTargetKineticEnergyJ =
      0.5 * a.targetMassKg * m.peakTargetVelocityMS * m.peakTargetVelocityMS;

  // P2's three phases (paper: punch-out, overexpansion, final pressurization), on filtered P2
  // with a hysteresis of the T0 threshold, so filtered noise cannot make or split a phase.
  const T0Options& o = a.options.t0;
  const double h = std::max(o.thresholdSigmas * a.p2Offset.noiseStd, o.minimumRisePa);
  const auto punch = confirmedMaximum(a.p2Pa, t0, h, h);
  if (punch) {
    m.punchOutPeakPa = a.p2Pa[*punch];
    m.punchOutTimeS = sinceT0(static_cast<double>(*punch));
    const auto dip = confirmedMinimum(a.p2Pa, *punch, h);
    if (dip) {
      m.overexpansionMinimumPa = a.p2Pa[*dip];
      m.overexpansionTimeS = sinceT0(static_cast<double>(*dip));
      const std::size_t membrane = argMaxFrom(a.p2Pa, *dip);
      m.membranePeakPa = a.p2Pa[membrane];
      m.membraneTimeS = sinceT0(static_cast<double>(membrane));
    }
  }

  if (a.p1Pa.empty())
    return;
  // P1 at T0: the mean of the unfiltered P1 over the 10 ms before T0. The reservoir has not
  // started to fall there (the rarefaction needs the acoustic path to reach the transducer), and
  // the mean avoids the zero-phase filter's pre-response to the first acoustic step.
  const auto before = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(0.010 * rate)));
  const std::size_t first = t0 > before ? t0 - before : 0;
  m.reservoirPressureAtT0Pa = t0 > first ? offsetOver(p1Raw, first, t0 - first).mean : a.p1Pa[t0];
  // Decay: the first crossing of P1(T0)/e on filtered P1, interpolated linearly between scans.
  const double target = m.reservoirPressureAtT0Pa / std::exp(1.0);
  if (m.reservoirPressureAtT0Pa > 0) {
    for (std::size_t k = t0 + 1; k < n; ++k) {
      if (a.p1Pa[k] <= target) {
        const double before1 = a.p1Pa[k - 1];
        const double fraction =
            before1 > a.p1Pa[k] ? (before1 - target) / (before1 - a.p1Pa[k]) : 1.0;
        m.reservoirDecayTimeS = sinceT0(static_cast<double>(k - 1) + std::min(fraction, 1.0));
        break;
      }
    }
  }
  // Merge: from here on P1 and P2 stay within 2 % of P1(T0) of each other.
  const double tolerance = 0.02 * std::fabs(m.reservoirPressureAtT0Pa);
  std::size_t lastApart = t0;
  bool apart = false;
  for (std::size_t k = n; k-- > t0;) {
    if (std::fabs(a.p1Pa[k] - a.p2Pa[k]) > tolerance) {
      lastApart = k;
      apart = true;
      break;
    }
  }
  if (apart && lastApart + 1 < n)
    m.mergeTimeS = sinceT0(static_cast<double>(lastApart + 1));
}

nlohmann::json orNull(const std::optional<double>& value, double scale = 1) {
  return value ? nlohmann::json(*value * scale) : nlohmann::json(nullptr);
}

nlohmann::json offsetJson(const Offset& o, const char* unit, bool removed) {
  return {{std::string("mean_") + unit, o.mean},
          {std::string("noise_std_") + unit, o.noiseStd},
          {"first_scan", o.firstScan},
          {"scans", o.scans},
          {"removed", removed}};
}

}  // namespace

ShotAnalysis analyzeShot(const ShotData& shot, const AnalysisOptions& options) {
  const double rate = shot.sampleRateHz;
  if (!(rate > 0) || !std::isfinite(rate))
    throw InputError("shot.sample_rate_Hz", number(rate) + " Hz: it must be > 0");
  if (shot.bagPressurePa.empty())
    throw InputError("shot.P2", "the shot has no bag pressure (P2) channel: T0 needs it");
  if (shot.accelerationMS2.empty())
    throw InputError("shot.ACC", "the shot has no target acceleration channel: velocity needs it");
  const std::size_t n = shot.bagPressurePa.size();
  requireLength(shot.accelerationMS2, "ACC", n);
  if (!shot.reservoirPressurePa.empty())
    requireLength(shot.reservoirPressurePa, "P1", n);
  requireCfcSupported(options.cfc, rate);
  requireCfcSupported(options.pressureCfc, rate);

  // The zero window: the last offsetWindowS before the fire (the pre-trigger's end without one).
  const std::size_t zeroEnd = shot.fireScan.value_or(shot.pretriggerScans);
  if (zeroEnd >= n) {
    throw InputError("shot.fire_scan", "the fire (scan " + std::to_string(zeroEnd) +
                                           ") is not before the end of the data (" +
                                           std::to_string(n) + " scans)");
  }
  const auto windowScans = static_cast<std::size_t>(std::lround(options.offsetWindowS * rate));
  if (windowScans == 0 || windowScans > zeroEnd) {
    throw InputError(
        "offset_window_s",
        "a " + number(options.offsetWindowS) + " s zero window needs " +
            std::to_string(windowScans) + " scans before the fire; the pre-trigger has " +
            std::to_string(zeroEnd) + " (" + number(zeroEnd / rate) + " s)",
        "use a zero window of at least one scan and at most the pre-trigger, or record "
        "a longer pre-trigger (ai.pretrigger_s in the rig file)");
  }
  const std::size_t windowFirst = zeroEnd - windowScans;

  ShotAnalysis a;
  a.options = options;
  a.sampleRateHz = rate;
  a.fireScan = shot.fireScan;
  a.targetMassKg = shot.targetMassKg;
  a.p2Offset = offsetOver(shot.bagPressurePa, windowFirst, windowScans);
  a.accelerationOffset = offsetOver(shot.accelerationMS2, windowFirst, windowScans);
  if (!shot.reservoirPressurePa.empty())
    a.p1Offset = offsetOver(shot.reservoirPressurePa, windowFirst, windowScans);

  const std::vector<double> p2 = removeOffset(shot.bagPressurePa, a.p2Offset);
  a.t0 = detectT0(p2, a.p2Offset.noiseStd, shot.reservoirPressurePa, rate, zeroEnd, shot.fireScan,
                  options.t0);

  a.timeS.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    a.timeS[i] = (static_cast<double>(i) - static_cast<double>(a.t0.scan)) / rate;

  a.p2Pa = cfcFilter(p2, options.pressureCfc, rate, options.variant);
  if (!shot.reservoirPressurePa.empty())
    a.p1Pa = cfcFilter(shot.reservoirPressurePa, options.pressureCfc, rate, options.variant);
  a.accelerationMS2 = cfcFilter(removeOffset(shot.accelerationMS2, a.accelerationOffset),
                                options.cfc, rate, options.variant);
  // v(t) = ∫_T0^t a dt, x(t) = ∫_T0^t v dt: the target is at rest at T0.
  a.velocityMS = integrateTrapezoid(a.accelerationMS2, 1 / rate, a.t0.scan);
  a.displacementM = integrateTrapezoid(a.velocityMS, 1 / rate, a.t0.scan);

  computeMetrics(a, shot.reservoirPressurePa);
  return a;
}

nlohmann::json analysisJson(const ShotAnalysis& a) {
  const ShotMetrics& m = a.metrics;
  const double rate = a.sampleRateHz;
  const bool hasP1 = !a.p1Pa.empty();
  const double psi = units::paToPsi(1.0);
  nlohmann::json j;
  j["peak_target_velocity_m_s"] = m.peakTargetVelocityMS;
  j["peak_target_velocity_ft_s"] = units::mPerSToFtPerS(m.peakTargetVelocityMS);
  j["time_of_peak_target_velocity_s"] = m.timeOfPeakTargetVelocityS;
  j["peak_acceleration_m_s2"] = m.peakAccelerationMS2;
  j["peak_acceleration_g"] = units::mPerS2ToG(m.peakAccelerationMS2);
  j["time_of_peak_acceleration_s"] = m.timeOfPeakAccelerationS;
  j["target_mass_kg"] = a.targetMassKg > 0 ? nlohmann::json(a.targetMassKg) : nullptr;
  j["peak_target_kinetic_energy_J"] =
      a.targetMassKg > 0 ? nlohmann::json(m.peakTargetKineticEnergyJ) : nullptr;

  j["t0_s"] = rate > 0 ? static_cast<double>(a.t0.scan) / rate : 0.0;
  j["t0_scan"] = a.t0.scan;
  j["t0_source"] = toString(a.t0.source);
  j["t0_confirmed_by_p1_drop"] = a.t0.confirmedByP1Drop;
  j["t0_note"] = a.t0.note;
  j["fire_s"] = a.fireScan && rate > 0 ? nlohmann::json(static_cast<double>(*a.fireScan) / rate)
                                       : nlohmann::json(nullptr);
  j["sample_rate_Hz"] = rate;
  j["cfc"] = a.options.cfc;
  j["pressure_cfc"] = a.options.pressureCfc;
  j["variant"] = toString(a.options.variant);

  j["p1_at_t0_Pa"] = hasP1 ? nlohmann::json(m.reservoirPressureAtT0Pa) : nullptr;
  j["p1_at_t0_psi"] = hasP1 ? nlohmann::json(m.reservoirPressureAtT0Pa * psi) : nullptr;
  j["p1_decay_time_s"] =
      hasP1 && m.reservoirDecayTimeS > 0 ? nlohmann::json(m.reservoirDecayTimeS) : nullptr;
  j["p2_punch_out_peak_Pa"] = orNull(m.punchOutPeakPa);
  j["p2_punch_out_peak_psi"] = orNull(m.punchOutPeakPa, psi);
  j["p2_punch_out_time_s"] = orNull(m.punchOutTimeS);
  j["p2_overexpansion_minimum_Pa"] = orNull(m.overexpansionMinimumPa);
  j["p2_overexpansion_minimum_psi"] = orNull(m.overexpansionMinimumPa, psi);
  j["p2_overexpansion_time_s"] = orNull(m.overexpansionTimeS);
  j["p2_membrane_peak_Pa"] = orNull(m.membranePeakPa);
  j["p2_membrane_peak_psi"] = orNull(m.membranePeakPa, psi);
  j["p2_membrane_time_s"] = orNull(m.membraneTimeS);
  j["p1_p2_merge_time_s"] = orNull(m.mergeTimeS);

  nlohmann::json offsets;
  offsets["window_s"] = rate > 0 ? static_cast<double>(a.p2Offset.scans) / rate : 0.0;
  offsets["P2"] = offsetJson(a.p2Offset, "Pa", true);
  offsets["ACC"] = offsetJson(a.accelerationOffset, "m_s2", true);
  offsets["P1"] = hasP1 ? offsetJson(a.p1Offset, "Pa", false) : nlohmann::json(nullptr);
  j["offsets"] = offsets;
  return j;
}

}  // namespace ats::analysis
