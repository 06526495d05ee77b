#include "rig/shot_products.h"

#include <algorithm>
#include <cmath>
#include <string_view>

#include "model/error.h"
#include "model/units.h"

namespace ats::rig {
namespace {

using nlohmann::json;

/// The prefix analysis::detectT0 gives its "cannot find T0" errors.
constexpr std::string_view kT0NotFound = "T0 not found: ";

std::string withHint(const Error& e) {
  std::string text = e.what();
  if (!e.hint().empty())
    text += " (" + e.hint() + ")";
  return text;
}

json orNull(bool present, double value) {
  return present ? json(value) : json(nullptr);
}

json ratingJson(const analysis::Iso18571Rating& r) {
  return {{"total", r.total},          {"corridor", r.corridor},
          {"phase", r.phase},          {"magnitude", r.magnitude},
          {"slope", r.slope},          {"phase_shift_samples", r.phaseShiftSamples},
          {"grade", r.grade()},        {"interval_s", {r.startS, r.endS}},
          {"time_step_s", r.timeStepS}};
}

/// The case as a case-file document (CLI.md's keys, SI), so that model::parseCase reproduces
/// the deployment that was run. An inflator's tank curve is a file the case only names, so an
/// inflator case is recorded without it (a shot's case is always a reservoir one).
json caseJson(const model::Case& c) {
  json doc;
  doc["source"] = c.source == model::Source::Inflator ? "inflator" : "reservoir";
  doc["gas"] = {{"ambient_pressure_Pa", c.gas.ambientPressurePa},
                {"ambient_temperature_K", c.gas.ambientTemperatureK},
                {"gas_constant_J_kgK", c.gas.gasConstantJPerKgK},
                {"cv_over_R", c.gas.cvOverR}};
  const model::BagParams& b = c.bag;
  doc["bag"] = {
      {"name", b.name},
      {"mass_kg", b.massKg},
      {"leak_area_m2", b.leakAreaM2},
      {"discharge_coefficient_choked", b.dischargeChoked},
      {"discharge_coefficient_unchoked", b.dischargeUnchoked},
      {"initial_volume_m3", b.initialVolumeM3},
      {"initial_area_m2", b.initialAreaM2},
      {"deployed_volume_m3", b.deployedVolumeM3},
      {"deployed_area_m2", b.deployedAreaM2},
      {"travel_m", b.travelM},
      {"max_contact_area_m2", b.maxContactAreaM2},
      {"a0_over_a", b.a0OverA},
      {"area_volume_fraction_xi", b.areaVolumeFraction},
      {"contact_volume_fraction_theta", b.contactVolumeFraction},
      {"x0_m", b.x0M},
      {"contact_area_fraction_kappa", b.contactAreaFraction},
      {"fabric",
       {{"youngs_modulus_Pa", b.fabric.youngsModulusPa},
        {"thickness_m", b.fabric.thicknessM},
        {"poisson_ratio", b.fabric.poissonRatio},
        {"stretch_formula",
         b.fabric.stretchFormula == model::StretchFormula::Paper ? "paper" : "membrane"}}}};
  if (c.source == model::Source::Reservoir) {
    doc["reservoir"] = {{"volume_m3", c.reservoir.volumeM3},
                        {"pressure_gauge_Pa", c.reservoir.pressureGaugePa},
                        {"temperature_K", c.reservoir.temperatureK},
                        {"orifice_diameter_m", c.reservoir.orificeDiameterM},
                        {"jet_impingement", c.reservoir.jetImpingement}};
  } else {
    doc["inflator"] = {{"temperature_K", c.inflator.temperatureK},
                       {"tank_volume_m3", c.inflator.tankVolumeM3}};
  }
  doc["target"] = {{"present", c.target.present},
                   {"mass_kg", c.target.massKg},
                   {"standoff_m", c.target.standoffM},
                   {"spine_mass_kg", c.target.spineMassKg},
                   {"thorax_damping_kg_s", c.target.thoraxDampingKgPerS}};
  doc["sim"] = {{"t_end_s", c.sim.endTimeS},
                {"output_rate_Hz", c.sim.outputRateHz},
                {"rtol", c.sim.relativeTolerance},
                {"max_steps", c.sim.maxSteps}};
  return doc;
}

}  // namespace

analysis::ShotData shotDataOf(const db::RunRecord& run) {
  analysis::ShotData shot;
  shot.sampleRateHz = run.header.sampleRateHz;
  shot.pretriggerScans =
      static_cast<std::size_t>(std::max<std::int64_t>(0, run.header.pretriggerScans));
  if (run.fireScan)
    shot.fireScan = static_cast<std::size_t>(*run.fireScan);
  const auto valuesOf = [&](const char* role) {
    std::vector<double> values;
    for (const auto& c : run.channels) {
      if (c.role != role)
        continue;
      values.resize(c.size());
      for (std::size_t i = 0; i < c.size(); ++i)
        values[i] = c.engineering(i);
    }
    return values;
  };
  shot.reservoirPressurePa = valuesOf("reservoir_pressure");
  shot.bagPressurePa = valuesOf("bag_pressure");
  shot.accelerationMS2 = valuesOf("target_acceleration");
  shot.targetMassKg = run.header.setup.value("/target/mass_kg"_json_pointer, 0.0);
  return shot;
}

ShotProducts computeProducts(const db::RunRecord& run, const model::Case& shotCase,
                             const analysis::AnalysisOptions& options) {
  ShotProducts products;
  analysis::ShotAnalysis shot;
  try {
    shot = analysis::analyzeShot(shotDataOf(run), options);
  } catch (const InputError& e) {
    products.problems.push_back("no analysis: " + withHint(e));
    return products;
  } catch (const Error& e) {
    const std::string message = withHint(e);
    if (message.compare(0, kT0NotFound.size(), kT0NotFound) == 0)
      products.problems.push_back("no T0: " + message.substr(kT0NotFound.size()));
    else
      products.problems.push_back("no analysis: " + message);
    return products;
  }
  if (shot.t0.source == analysis::T0Source::FirePlusDelay) {
    // T0 is the rupture seen in the data (ARCHITECTURE.md §4). P2 did not rise, so only P1 can
    // say that the diaphragm ruptured all the same (a dead P2 channel): it fell right after the
    // assumed T0, or the reservoir emptied by the end of the record (the plunger's delay varies
    // by more than the analysis' 5 ms confirmation window). Otherwise the reservoir is still
    // full (a misfire), and an analysis from an assumed T0 would store noise as a result.
    const double before = shot.p1Offset.mean;
    const bool emptied = !shot.p1Pa.empty() && before > 0 && shot.p1Pa.back() < 0.5 * before;
    if (!shot.t0.confirmedByP1Drop && !emptied) {
      std::string problem = "no T0: " + shot.t0.note;
      if (!shot.p1Pa.empty()) {
        problem += "; the reservoir did not empty (P1 " + std::to_string(std::lround(before)) +
                   " Pa before the fire, " + std::to_string(std::lround(shot.p1Pa.back())) +
                   " Pa at the end of the record)";
      }
      products.problems.push_back(problem);
      return products;
    }
    std::string problem = "T0 estimated: " + shot.t0.note;
    if (!shot.t0.confirmedByP1Drop) {
      problem += "; but the reservoir emptied (P1 " + std::to_string(std::lround(before)) +
                 " Pa before the fire, " + std::to_string(std::lround(shot.p1Pa.back())) +
                 " Pa at the end of the record), so the diaphragm did rupture and the P2 "
                 "channel may be dead";
    }
    products.problems.push_back(problem);
  }
  products.analysis = std::move(shot);
  const analysis::ShotAnalysis& a = *products.analysis;

  if (a.p1Pa.empty()) {
    products.problems.push_back(
        "no model prediction: the run has no reservoir pressure (P1) channel, and the model "
        "starts from the P1 measured at T0");
    return products;
  }
  try {
    const model::Case deployment =
        analysis::caseForShot(shotCase, run.header.setup, a.metrics.reservoirPressureAtT0Pa);
    products.prediction = analysis::predictShot(deployment, a);
  } catch (const Error& e) {
    products.problems.push_back("no model prediction: " + withHint(e));
  }
  return products;
}

db::DerivedRecord derivedRecordOf(const ShotProducts& products) {
  if (!products.analysis)
    throw Error("no derived result: the run has no analysis", "see the shot's problems");
  const analysis::ShotAnalysis& a = *products.analysis;
  const analysis::Prediction* p = products.prediction ? &*products.prediction : nullptr;

  db::DerivedRecord record;
  record.createdUtc = db::utcNow();
  record.producer = kAnalysisProducer;
  record.filterClass = "CFC" + std::to_string(a.options.cfc);
  record.filterVariant = analysis::toString(a.options.variant);
  json metrics = analysis::analysisJson(a);
  metrics["producer"] = kAnalysisProducer;
  metrics["model_peak_target_velocity_m_s"] = orNull(p, p ? p->peakTargetVelocityMS : 0);
  metrics["model_peak_target_velocity_ft_s"] =
      orNull(p, p ? units::mPerSToFtPerS(p->peakTargetVelocityMS) : 0);
  metrics["iso18571"] = {{"velocity", orNull(p, p ? p->velocityRating.total : 0)},
                         {"bag_pressure", orNull(p, p ? p->bagPressureRating.total : 0)}};
  metrics["iso18571_detail"] = p ? json{{"velocity", ratingJson(p->velocityRating)},
                                        {"bag_pressure", ratingJson(p->bagPressureRating)}}
                                 : json(nullptr);
  metrics["problems"] = products.problems;
  record.metrics = std::move(metrics);
  return record;
}

db::PredictionRecord predictionRecordOf(const ShotProducts& products) {
  if (!products.prediction)
    throw Error("no prediction record: the run has no model prediction", "see the shot's problems");
  const analysis::Prediction& p = *products.prediction;

  db::PredictionRecord record;
  record.createdUtc = db::utcNow();
  record.modelVersion = kModelVersion;
  record.parameters = caseJson(p.deployment);
  record.columns = {"t_s", "p_reservoir_gauge_Pa", "p_bag_gauge_Pa", "v_target_m_s"};
  const std::size_t rows = p.timeS.size();
  record.series.reserve(rows * record.columns.size());
  for (std::size_t i = 0; i < rows; ++i) {
    record.series.push_back(p.timeS[i]);
    record.series.push_back(p.reservoirPressurePa.at(i));
    record.series.push_back(p.bagPressurePa.at(i));
    record.series.push_back(p.velocityMS.at(i));
  }
  record.summary = {
      {"peak_target_velocity_m_s", p.peakTargetVelocityMS},
      {"peak_target_velocity_ft_s", units::mPerSToFtPerS(p.peakTargetVelocityMS)},
      {"reservoir_pressure_gauge_Pa", p.deployment.reservoir.pressureGaugePa},
      {"t_end_s", p.deployment.sim.endTimeS},
      {"time_from", "T0"},
      {"iso18571",
       {{"velocity", p.velocityRating.total}, {"bag_pressure", p.bagPressureRating.total}}},
      {"iso18571_detail",
       {{"velocity", ratingJson(p.velocityRating)},
        {"bag_pressure", ratingJson(p.bagPressureRating)}}}};
  if (products.analysis)
    record.summary["measured_peak_target_velocity_m_s"] =
        products.analysis->metrics.peakTargetVelocityMS;
  return record;
}

void storeProducts(db::RunStore& store, std::int64_t run, const ShotProducts& products) {
  if (!products.analysis)
    return;
  if (products.prediction)
    store.storePrediction(run, predictionRecordOf(products));
  store.storeDerived(run, derivedRecordOf(products));
}

json shotJson(const db::RunRecord& run, const ShotProducts& products) {
  const analysis::ShotAnalysis* a = products.analysis ? &*products.analysis : nullptr;
  const analysis::Prediction* p = products.prediction ? &*products.prediction : nullptr;
  json channels = json::array();
  for (const auto& c : run.channels) {
    if (c.role != "fire_loopback")
      channels.push_back(c.name);
  }
  json out;
  out["run_id"] = run.id;
  out["status"] = db::toString(run.status);
  out["sample_rate_Hz"] = run.header.sampleRateHz;
  out["samples_per_channel"] = run.scanCount();
  out["pretrigger_samples"] = run.header.pretriggerScans;
  out["channels"] = std::move(channels);
  out["peak_target_velocity_m_s"] = orNull(a, a ? a->metrics.peakTargetVelocityMS : 0);
  out["time_of_peak_target_velocity_s"] = orNull(a, a ? a->metrics.timeOfPeakTargetVelocityS : 0);
  out["model_peak_target_velocity_m_s"] = orNull(p, p ? p->peakTargetVelocityMS : 0);
  out["iso18571"] = {{"velocity", orNull(p, p ? p->velocityRating.total : 0)},
                     {"bag_pressure", orNull(p, p ? p->bagPressureRating.total : 0)}};
  out["t0_s"] =
      orNull(a && a->sampleRateHz > 0,
             a && a->sampleRateHz > 0 ? static_cast<double>(a->t0.scan) / a->sampleRateHz : 0);
  out["fire_scan"] = run.fireScan ? json(*run.fireScan) : json(nullptr);
  out["fire_scan_source"] = run.fireScanSource;
  out["counters"] = json::object();
  for (const auto& [name, value] : run.counters)
    out["counters"][name] = value;
  out["problems"] = products.problems;
  return out;
}

}  // namespace ats::rig
