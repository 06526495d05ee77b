#include "prediction.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <sstream>

#include "model/error.h"
#include "model/simulation.h"
#include "model_curves.h"

namespace ats::analysis {
namespace {

using nlohmann::json;

std::string formatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string rangeText(double min, double max, bool minExclusive, const char* unit) {
  const std::string u = *unit != '\0' ? std::string(" ") + unit : "";
  return formatNumber(min) + (minExclusive ? " < " : " <= ") + "value <= " + formatNumber(max) + u;
}

/// The value of `setup.section.name` when the setup gives it: a number in its case-file range,
/// else ats::InputError naming `setup.section.name` and the range.
std::optional<double> setupNumber(const json& setup, const char* section, const char* name,
                                  const char* unit, double min, double max, bool minExclusive) {
  if (!setup.contains(section)) {
    return std::nullopt;
  }
  const json& group = setup.at(section);
  const std::string field = std::string("setup.") + section + "." + name;
  if (!group.is_object()) {
    throw InputError(std::string("setup.") + section, "expected an object, got " + group.dump());
  }
  if (!group.contains(name)) {
    return std::nullopt;
  }
  const json& value = group.at(name);
  if (!value.is_number()) {
    throw InputError(field, "expected a number (" + rangeText(min, max, minExclusive, unit) +
                                "), got " + value.dump());
  }
  const double x = value.get<double>();
  const bool low = minExclusive ? !(x > min) : !(x >= min);
  if (low || !(x <= max)) {
    throw InputError(field, formatNumber(x) + " is out of range: allowed " +
                                rangeText(min, max, minExclusive, unit));
  }
  return x;
}

}  // namespace

model::Case caseForShot(const model::Case& base, const nlohmann::json& setup,
                        double measuredReservoirPressureGaugePa) {
  if (base.source != model::Source::Reservoir) {
    throw InputError("source",
                     "a shot's case needs a reservoir (ATS) source: the measured P1 sets the "
                     "reservoir pressure",
                     "use an ATS case such as config/bag_a_ats.case.json");
  }
  if (!setup.is_null() && !setup.is_object()) {
    throw InputError("setup", "expected a JSON object, got " + setup.dump());
  }
  model::Case deployment = base;
  if (setup.is_object()) {
    // Ranges as in model/case_file.cpp; there is no public validation of a Case, and building a
    // case document from a Case cannot reproduce an inflator's tank-curve path, so the fields
    // this function changes are checked here, with the case file's ranges and relations.
    if (const auto v = setupNumber(setup, "target", "mass_kg", "kg", 0, 1000, true)) {
      deployment.target.massKg = *v;
    }
    if (const auto v = setupNumber(setup, "target", "standoff_m", "m", 0, 3, false)) {
      deployment.target.standoffM = *v;
    }
    if (const auto v = setupNumber(setup, "reservoir", "orifice_diameter_m", "m", 0, 1, true)) {
      deployment.reservoir.orificeDiameterM = *v;
    }
    if (const auto v = setupNumber(setup, "reservoir", "volume_m3", "m³", 0, 10, true)) {
      deployment.reservoir.volumeM3 = *v;
    }
    if (const auto v = setupNumber(setup, "reservoir", "temperature_K", "K", 150, 1000, false)) {
      deployment.reservoir.temperatureK = *v;
    }
  }
  const double p1 = measuredReservoirPressureGaugePa;
  if (!(p1 > 0 && p1 <= 2e7)) {
    throw InputError("reservoir.pressure_gauge_Pa",
                     "the measured P1 at T0, " + formatNumber(p1) +
                         " Pa, is out of range: allowed 0 < value <= 2e+07 Pa",
                     "check the P1 channel's scaling and its offset window (a pressurized "
                     "reservoir reads its fill before T0)");
  }
  deployment.reservoir.pressureGaugePa = p1;
  if (deployment.target.present && !(deployment.target.standoffM < deployment.bag.travelM)) {
    throw InputError("setup.target.standoff_m",
                     formatNumber(deployment.target.standoffM) +
                         " m is beyond the bag's reach: allowed 0 <= value < bag.travel_m (" +
                         formatNumber(deployment.bag.travelM) + " m)");
  }
  return deployment;
}

namespace detail {

double shotRateHz(const ShotAnalysis& shot) {
  if (shot.sampleRateHz > 0) {
    return shot.sampleRateHz;
  }
  const std::size_t n = shot.timeS.size();
  return n > 1 ? static_cast<double>(n - 1) / (shot.timeS.back() - shot.timeS.front()) : 0.0;
}

double filterMarginS(double rateHz) {
  return std::max(100.0 / rateHz, 0.010) + 2.0 / rateHz;
}

ModelCurves curvesOnShot(const model::SimulationResult& run, double ambientPressurePa,
                         const ShotAnalysis& shot, double endS, double ruptureS) {
  const double rate = shotRateHz(shot);
  const auto margin = static_cast<std::size_t>(std::ceil(filterMarginS(rate) * rate));
  const auto last = static_cast<std::size_t>(std::floor(endS * rate + 1e-9));
  const std::size_t count = margin + last + 1 + margin;
  const auto& series = run.series;
  const std::size_t size = series.size();
  const double step = size > 1 ? series[1].tS - series[0].tS : 1.0;

  // Catmull–Rom (C¹, exact at the samples) through the run's uniform samples at the model's
  // τ = t − ruptureS, for the shot's t_k = (k − margin) / rate; the state at τ = 0 before it.
  std::vector<double> p1(count), p2(count), v(count);
  const auto at = [&](std::ptrdiff_t i) -> const model::Sample& {
    return series[static_cast<std::size_t>(
        std::clamp<std::ptrdiff_t>(i, 0, static_cast<std::ptrdiff_t>(size) - 1))];
  };
  for (std::size_t k = 0; k < count; ++k) {
    const double t = (static_cast<double>(k) - static_cast<double>(margin)) / rate;
    const double x = std::max(0.0, t - ruptureS) / step;
    const auto i = static_cast<std::ptrdiff_t>(std::floor(x));
    const double w = x - static_cast<double>(i);
    const model::Sample &a = at(i - 1), &b = at(i), &c = at(i + 1), &d = at(i + 2);
    const auto cubic = [w](double y0, double y1, double y2, double y3) {
      return y1 +
             0.5 * w *
                 (y2 - y0 + w * (2 * y0 - 5 * y1 + 4 * y2 - y3 + w * (3 * (y1 - y2) + y3 - y0)));
    };
    p1[k] = cubic(a.reservoirPressurePa, b.reservoirPressurePa, c.reservoirPressurePa,
                  d.reservoirPressurePa);
    p2[k] = cubic(a.bagPressurePa, b.bagPressurePa, c.bagPressurePa, d.bagPressurePa);
    v[k] = cubic(a.targetVelocityMS, b.targetVelocityMS, c.targetVelocityMS, d.targetVelocityMS);
  }
  const AnalysisOptions& o = shot.options;
  p1 = cfcFilter(p1, o.pressureCfc, rate, o.variant);
  p2 = cfcFilter(p2, o.pressureCfc, rate, o.variant);
  v = cfcFilter(v, o.cfc, rate, o.variant);

  ModelCurves curves;
  curves.timeS.reserve(last + 1);
  for (std::size_t j = 0; j <= last; ++j) {
    curves.timeS.push_back(static_cast<double>(j) / rate);
    curves.reservoirPressurePa.push_back(p1[margin + j] - ambientPressurePa);
    curves.bagPressurePa.push_back(p2[margin + j] - ambientPressurePa);
    curves.velocityMS.push_back(v[margin + j]);
  }
  return curves;
}

}  // namespace detail

Prediction predictShot(const model::Case& deployment, const ShotAnalysis& shot, double ratingEndS) {
  const std::size_t n = shot.timeS.size();
  if (n < 2 || shot.velocityMS.size() != n || shot.p2Pa.size() != n) {
    throw InputError("shot", "the analysed shot needs its time base, velocity and P2 (" +
                                 std::to_string(n) + " times, " +
                                 std::to_string(shot.velocityMS.size()) + " velocities, " +
                                 std::to_string(shot.p2Pa.size()) + " P2 values)");
  }
  const double lastS = shot.timeS.back();
  if (!(ratingEndS > 0 && ratingEndS <= lastS)) {
    throw InputError("rating end", formatNumber(ratingEndS) +
                                       " s is outside the shot: allowed 0 < value <= " +
                                       formatNumber(lastS) + " s (the last sample from T0)");
  }
  const double rateHz = detail::shotRateHz(shot);

  Prediction prediction;
  prediction.deployment = deployment;
  prediction.deployment.sim.endTimeS = std::max(deployment.sim.endTimeS, ratingEndS);
  prediction.deployment.sim.outputRateHz = rateHz;
  // Run past the end by the filter's margin, so the filtered curves are exact up to it.
  model::Case run = prediction.deployment;
  run.sim.endTimeS += detail::filterMarginS(rateHz);
  const model::SimulationResult result = model::simulate(run);

  detail::ModelCurves curves =
      detail::curvesOnShot(result, deployment.gas.ambientPressurePa, shot,
                           std::min(prediction.deployment.sim.endTimeS, lastS));
  prediction.timeS = std::move(curves.timeS);
  prediction.reservoirPressurePa = std::move(curves.reservoirPressurePa);
  prediction.bagPressurePa = std::move(curves.bagPressurePa);
  prediction.velocityMS = std::move(curves.velocityMS);
  // The model's own peak (over its samples and accepted steps) up to the case's t_end.
  const double endS = prediction.deployment.sim.endTimeS;
  double peak = 0;
  for (const model::Sample& s : result.series) {
    if (s.tS <= endS) {
      peak = std::max(peak, s.targetVelocityMS);
    }
  }
  if (result.summary.timeOfPeakTargetVelocityS <= endS) {
    peak = std::max(peak, result.summary.peakTargetVelocityMS);
  }
  prediction.peakTargetVelocityMS = peak;

  prediction.velocityRating = rateIso18571(shot.timeS, shot.velocityMS, prediction.timeS,
                                           prediction.velocityMS, 0.0, ratingEndS);
  prediction.bagPressureRating = rateIso18571(shot.timeS, shot.p2Pa, prediction.timeS,
                                              prediction.bagPressurePa, 0.0, ratingEndS);
  return prediction;
}

}  // namespace ats::analysis
