// The run's printable report (run_report.h): the content as format-neutral blocks (headings,
// paragraphs, tables, plots) built from the record and its products, then laid out on pages with
// QPainter. Lengths are in points (1/72 in) and converted to the device's units once, in pt(),
// so the same layout prints on a 1200 dpi PDF and a 600 dpi printer.
#include "gui/run_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <utility>
#include <variant>
#include <vector>

#include <QBuffer>
#include <QByteArray>
#include <QFont>
#include <QFontMetricsF>
#include <QPagedPaintDevice>
#include <QPainter>
#include <QPainterPath>
#include <QPdfWriter>
#include <QTextLayout>
#include <QTextOption>

#include "db/atomic_output.h"
#include "model/error.h"
#include "model/units.h"
#include "rig/shot_setup.h"

namespace ats::gui {
namespace {

using nlohmann::json;

// --- the content, independent of the page --------------------------------------------------

/// How a cell stands out: checklist states, ISO 18571 grades, anomaly counters.
enum class Tone { Plain, Pass, Warn, Fail, Anomaly };

struct Cell {
  std::string text;
  Tone tone = Tone::Plain;
  bool numeric = false;  ///< right-aligned
};

struct Heading {
  std::string text;
  bool newPage = false;  ///< the plots start a page, as the HTML report does when printed
};
struct Paragraph {
  std::string text;
  bool small = false;
};
/// Why a product is missing, boxed in red at the top.
struct Problems {
  std::vector<std::string> items;
};
struct Table {
  std::vector<std::string> headings;  ///< none: a two-column key/value table
  std::vector<std::vector<Cell>> rows;
};

struct Series {
  std::string label;
  QColor colour;
  bool dashed = false;    ///< the model; measured curves are solid
  std::vector<double> x;  ///< ascending
  std::vector<double> y;
};
struct Plot {
  std::string title;
  std::string xLabel;
  std::string yLabel;
  double xMin = 0, xMax = 1;
  std::vector<Series> series;
};

using Block = std::variant<Heading, Paragraph, Problems, Table, Plot>;
using Blocks = std::vector<Block>;

/// Points per plotted series at most, as the HTML report: enough for the eye at A4 width.
constexpr std::size_t kMaxPlotPoints = 1500;

const QColor kBlue(0x1f, 0x5f, 0xbf);
const QColor kRed(0xc0, 0x39, 0x2b);
const QColor kGreen(0x2e, 0x7d, 0x32);
const QColor kPurple(0x6a, 0x1b, 0x9a);
const QColor kGrey(0x44, 0x44, 0x44);

// --- text ----------------------------------------------------------------------------------

std::string significant(double value, int digits) {
  if (!std::isfinite(value))
    return "—";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
  return buffer;
}

// Lab units first, SI beside them, as the HTML report and the result tables show them.
std::string velocityText(double mps) {
  return rig::fixedText(units::mPerSToFtPerS(mps), 2) + " ft/s (" + rig::fixedText(mps, 3) +
         " m/s)";
}
std::string msText(double s) {
  return rig::fixedText(s * 1e3, 2) + " ms";
}
std::string ratingText(double total, const char* grade) {
  return rig::fixedText(total, 3) + " (" + grade + ")";
}

std::string jsonText(const json& value) {
  if (value.is_null())
    return "—";
  if (value.is_string())
    return value.get<std::string>();
  if (value.is_number())
    return significant(value.get<double>(), 6);
  if (value.is_boolean())
    return value.get<bool>() ? "yes" : "no";
  if (value.is_array()) {
    std::string text;
    for (const auto& item : value)
      text += (text.empty() ? "" : ", ") + jsonText(item);
    return text.empty() ? "—" : text;
  }
  return value.dump();
}

const json* at(const json& document, const std::string& pointer) {
  const json::json_pointer p(pointer);
  return document.is_object() && document.contains(p) ? &document.at(p) : nullptr;
}

std::string orDash(const std::string& text) {
  return text.empty() ? "—" : text;
}

/// The counters that count something gone wrong (ARCHITECTURE.md §5.5), as the HTML report
/// highlights them.
bool isAnomalyCounter(const std::string& name) {
  return name == "overruns" || name.rfind("saturated.", 0) == 0 || name == "chunks_not_journaled" ||
         name == "read_errors" || name == "live_view_dropped";
}

Tone gradeTone(const std::string& grade) {
  return grade == "poor" ? Tone::Fail : grade == "fair" ? Tone::Warn : Tone::Plain;
}

std::vector<Cell> row(std::initializer_list<std::string> texts) {
  std::vector<Cell> cells;
  for (const auto& t : texts)
    cells.push_back({t});
  return cells;
}

// --- plots ---------------------------------------------------------------------------------

std::vector<double> scaled(const std::vector<double>& values, double (*to)(double)) {
  std::vector<double> out(values.size());
  std::transform(values.begin(), values.end(), out.begin(), to);
  return out;
}
double toMs(double s) {
  return s * 1e3;
}
double identity(double v) {
  return v;
}

/// The plots of an analysed shot: P1/P2 with the model, acceleration, velocity with the model,
/// from 20 ms before T0 to the end of the model's time (at least 200 ms).
std::vector<Plot> analysedPlots(const analysis::ShotAnalysis& a,
                                const analysis::Prediction* prediction) {
  const std::vector<double> t = scaled(a.timeS, toMs);
  double endS = 0.2;
  if (prediction && !prediction->timeS.empty())
    endS = std::max(endS, prediction->timeS.back());
  const double xMin = std::max(t.empty() ? 0.0 : t.front(), -20.0);
  const double xMax = std::min(t.empty() ? 1.0 : t.back(), endS * 1e3);
  const std::string xLabel = "time from T0 (ms)";
  const std::string cfc = "CFC " + std::to_string(a.options.pressureCfc);
  const std::vector<double> tModel =
      prediction ? scaled(prediction->timeS, toMs) : std::vector<double>();

  Plot pressure{"Reservoir pressure P1 and bag pressure P2 (" + cfc + "), measured and model",
                xLabel,
                "pressure (psig)",
                xMin,
                xMax,
                {}};
  if (!a.p1Pa.empty())
    pressure.series.push_back({"P1 measured", kBlue, false, t, scaled(a.p1Pa, units::paToPsi)});
  if (prediction)
    pressure.series.push_back(
        {"P1 model", kBlue, true, tModel, scaled(prediction->reservoirPressurePa, units::paToPsi)});
  pressure.series.push_back({"P2 measured", kRed, false, t, scaled(a.p2Pa, units::paToPsi)});
  if (prediction)
    pressure.series.push_back(
        {"P2 model", kRed, true, tModel, scaled(prediction->bagPressurePa, units::paToPsi)});

  Plot acceleration{"Target acceleration (CFC " + std::to_string(a.options.cfc) + ")",
                    xLabel,
                    "acceleration (g)",
                    xMin,
                    xMax,
                    {{"measured", kGreen, false, t, scaled(a.accelerationMS2, units::mPerS2ToG)}}};

  Plot velocity{"Target velocity (integrated acceleration), measured and model",
                xLabel,
                "velocity (ft/s)",
                xMin,
                xMax,
                {{"measured", kPurple, false, t, scaled(a.velocityMS, units::mPerSToFtPerS)}}};
  if (prediction)
    velocity.series.push_back(
        {"model", kPurple, true, tModel, scaled(prediction->velocityMS, units::mPerSToFtPerS)});
  return {std::move(pressure), std::move(acceleration), std::move(velocity)};
}

/// The channel of `role` in engineering units converted by `to` (empty when absent).
std::vector<double> channelValues(const db::RunRecord& run, const char* role,
                                  double (*to)(double)) {
  const std::size_t n = run.scanCount();
  std::vector<double> v;
  for (const auto& c : run.channels) {
    if (c.role != role || c.size() != n)
      continue;
    v.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      v[i] = to(c.engineering(i));
  }
  return v;
}

/// The plots of a run without an analysis (no T0): the channels as recorded, unfiltered.
std::vector<Plot> recordedPlots(const db::RunRecord& run) {
  const std::size_t n = run.scanCount();
  if (n == 0 || !(run.header.sampleRateHz > 0))
    return {};
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i)
    t[i] = run.timeOfScanS(i) * 1e3;
  const std::string xLabel = std::string("time from ") +
                             (run.t0Scan     ? "T0"
                              : run.fireScan ? "the fire command"
                                             : "start") +
                             " (ms)";
  std::vector<Plot> plots;
  Plot pressure{"Reservoir pressure P1 and bag pressure P2, as recorded (unfiltered)",
                xLabel,
                "pressure (psig)",
                t.front(),
                t.back(),
                {}};
  if (auto p1 = channelValues(run, "reservoir_pressure", units::paToPsi); !p1.empty())
    pressure.series.push_back({"P1 recorded", kBlue, false, t, std::move(p1)});
  if (auto p2 = channelValues(run, "bag_pressure", units::paToPsi); !p2.empty())
    pressure.series.push_back({"P2 recorded", kRed, false, t, std::move(p2)});
  plots.push_back(std::move(pressure));
  if (auto acc = channelValues(run, "target_acceleration", units::mPerS2ToG); !acc.empty())
    plots.push_back({"Target acceleration, as recorded (unfiltered)",
                     xLabel,
                     "acceleration (g)",
                     t.front(),
                     t.back(),
                     {{"recorded", kGreen, false, t, std::move(acc)}}});
  if (auto fire = channelValues(run, "fire_loopback", identity); !fire.empty())
    plots.push_back({"Fire command loop-back",
                     xLabel,
                     "loop-back (V)",
                     t.front(),
                     t.back(),
                     {{"recorded", kGrey, false, t, std::move(fire)}}});
  return plots;
}

// --- sections ------------------------------------------------------------------------------

void summarySection(Blocks& out, const db::RunRecord& run, const rig::ShotProducts& products) {
  const analysis::ShotAnalysis* a = products.analysis ? &*products.analysis : nullptr;
  const analysis::Prediction* p = products.prediction ? &*products.prediction : nullptr;
  out.push_back(Heading{"Result"});
  if (!products.problems.empty())
    out.push_back(Problems{products.problems});
  Table t;
  t.rows.push_back(row({"status", db::toString(run.status)}));
  t.rows.push_back(row({"peak target velocity, measured",
                        a ? velocityText(a->metrics.peakTargetVelocityMS) : "— (no analysis)"}));
  t.rows.push_back(row({"peak target velocity, model",
                        p ? velocityText(p->peakTargetVelocityMS) : "— (no model prediction)"}));
  t.rows.push_back(row({"ISO 18571 rating, velocity",
                        p ? ratingText(p->velocityRating.total, p->velocityRating.grade()) : "—"}));
  t.rows.push_back(
      row({"ISO 18571 rating, bag pressure P2",
           p ? ratingText(p->bagPressureRating.total, p->bagPressureRating.grade()) : "—"}));
  out.push_back(std::move(t));
}

std::string operatorText(const db::RunRecord& run) {
  std::string op = run.header.operatorName;
  const json* o = at(run.header.setup, "/operator");
  if (o && o->is_string() && !o->get<std::string>().empty()) {
    if (op.empty())
      op = o->get<std::string>();
    else if (op != o->get<std::string>())
      op += " (setup: " + o->get<std::string>() + ")";
  }
  return orDash(op);
}

/// The setup's known keys in the lab's units, then every other value as stored.
void setupValues(Table& t, const json& setup) {
  struct Known {
    const char* pointer;
    const char* label;
    std::string (*format)(double);
  };
  static const Known known[] = {
      {"/bag/id", "bag", nullptr},
      {"/bag/case", "bag case file", nullptr},
      {"/bag/leak_area_m2", "leak area (vents + leakage)",
       [](double v) { return rig::fixedText(v * 1e6, 1) + " mm² (" + significant(v, 4) + " m²)"; }},
      {"/target/name", "target", nullptr},
      {"/target/mass_kg", "target mass", [](double v) { return rig::fixedText(v, 2) + " kg"; }},
      {"/target/standoff_m", "standoff", [](double v) { return rig::lengthText(v); }},
      {"/reservoir/pressure_gauge_Pa", "reservoir setpoint",
       [](double v) { return rig::pressureText(v); }},
      {"/reservoir/orifice_diameter_m", "orifice diameter",
       [](double v) { return rig::lengthText(v); }},
      {"/reservoir/volume_m3", "reservoir volume",
       [](double v) { return rig::fixedText(v * 1e3, 2) + " L (" + significant(v, 4) + " m³)"; }},
      {"/reservoir/temperature_K", "reservoir temperature",
       [](double v) { return rig::fixedText(v, 1) + " K"; }},
      {"/diaphragm", "diaphragm", nullptr},
      {"/vents", "vents", nullptr},
      {"/rig", "rig file", nullptr},
  };
  std::vector<std::string> shown = {"/operator", "/notes", "/tags"};
  for (const Known& k : known) {
    shown.emplace_back(k.pointer);
    if (const json* v = at(setup, k.pointer))
      t.rows.push_back(
          row({k.label, k.format && v->is_number() ? k.format(v->get<double>()) : jsonText(*v)}));
  }
  if (!setup.is_object())
    return;
  const json flat = setup.flatten();
  for (auto it = flat.begin(); it != flat.end(); ++it) {
    const bool isShown = std::any_of(shown.begin(), shown.end(), [&](const std::string& s) {
      return it.key() == s || it.key().rfind(s + "/", 0) == 0;
    });
    if (!isShown)
      t.rows.push_back(row({it.key().substr(1), jsonText(it.value())}));
  }
}

/// The acquisition: rate, pre-trigger, length, fire scan, and the run's tags and notes.
void acquisitionValues(Table& t, const db::RunRecord& run) {
  if (const json* name = at(run.header.rig, "/name"))
    t.rows.push_back(row({"rig", jsonText(*name)}));
  const double rate = run.header.sampleRateHz;
  const auto duration = [&](std::int64_t scans) {
    return std::to_string(scans) + " scans" +
           (rate > 0 ? " (" + msText(static_cast<double>(scans) / rate) + ")" : "");
  };
  t.rows.push_back(row({"sample rate", rig::fixedText(rate, 1) + " Hz per channel"}));
  t.rows.push_back(row({"pre-trigger", duration(run.header.pretriggerScans)}));
  t.rows.push_back(row({"recorded", duration(static_cast<std::int64_t>(run.scanCount()))}));
  t.rows.push_back(row(
      {"fire scan", run.fireScan ? std::to_string(*run.fireScan) + " (" + run.fireScanSource + ")"
                                 : "none (" + run.fireScanSource + ")"}));
  std::string tags;
  for (const auto& tag : run.header.tags)
    tags += (tags.empty() ? "" : ", ") + tag;
  t.rows.push_back(row({"tags", orDash(tags)}));
  t.rows.push_back(row({"notes", orDash(run.header.notes)}));
}

void setupSection(Blocks& out, const db::RunRecord& run) {
  out.push_back(Heading{"Setup"});
  Table t{{"item", "value"}, {}};
  t.rows.push_back(row({"operator", operatorText(run)}));
  setupValues(t, run.header.setup);
  acquisitionValues(t, run);
  out.push_back(std::move(t));
}

Tone stateTone(const std::string& state) {
  return state == "pass"   ? Tone::Pass
         : state == "warn" ? Tone::Warn
         : state == "fail" ? Tone::Fail
                           : Tone::Plain;
}

void checklistSection(Blocks& out, const json& checklist) {
  out.push_back(Heading{"Pre-arm checklist"});
  if (!checklist.is_array() || checklist.empty()) {
    out.push_back(Paragraph{"No checklist was recorded with this run."});
    return;
  }
  Table t{{"item", "check", "state", "value", "message", "acknowledged by"}, {}};
  for (const json& item : checklist) {
    const auto field = [&](const char* key) {
      return item.is_object() && item.contains(key) && !item.at(key).is_null()
                 ? jsonText(item.at(key))
                 : std::string();
    };
    const std::string state = field("state");
    std::string ack = field("acknowledged_by");
    if (const std::string utc = field("acknowledged_utc"); !ack.empty() && !utc.empty())
      ack += ", " + utc;
    t.rows.push_back({{field("id")},
                      {field("title")},
                      {state, stateTone(state)},
                      {field("value")},
                      {field("message")},
                      {ack}});
  }
  out.push_back(std::move(t));
}

void plotsSection(Blocks& out, const db::RunRecord& run, const rig::ShotProducts& products) {
  out.push_back(Heading{"Plots", true});
  const std::vector<Plot> plots =
      products.analysis
          ? analysedPlots(*products.analysis, products.prediction ? &*products.prediction : nullptr)
          : recordedPlots(run);
  if (plots.empty())
    out.push_back(Paragraph{"The run holds no samples to plot."});
  for (const Plot& plot : plots)
    out.push_back(plot);
}

std::string optionalPressure(const std::optional<double>& pa, const std::optional<double>& s) {
  return pa ? rig::pressureText(*pa) + (s ? " at " + msText(*s) : std::string()) : std::string("—");
}

/// The shot's metrics, times from T0: the kinematics of the target (a → v, ½ M v²) and the
/// pressure events of the bag (punch-out, overexpansion, membrane, merge with P1).
void metricsSection(Blocks& out, const analysis::ShotAnalysis& a, const analysis::Prediction* p) {
  const analysis::ShotMetrics& m = a.metrics;
  out.push_back(Heading{"Metrics"});
  out.push_back(Paragraph{"Times from T0. Acceleration and velocity filtered at CFC " +
                          std::to_string(a.options.cfc) + ", pressures at CFC " +
                          std::to_string(a.options.pressureCfc) + " (" +
                          analysis::toString(a.options.variant) + ")."});
  Table t{{"metric", "value", "note"}, {}};
  const double rate = a.sampleRateHz;
  t.rows.push_back(row({"T0",
                        msText(rate > 0 ? static_cast<double>(a.t0.scan) / rate : 0) +
                            " from the first scan (scan " + std::to_string(a.t0.scan) + ")",
                        a.t0.note}));
  if (a.fireScan && rate > 0)
    t.rows.push_back(
        row({"fire command",
             msText((static_cast<double>(*a.fireScan) - static_cast<double>(a.t0.scan)) / rate),
             "scan " + std::to_string(*a.fireScan)}));
  t.rows.push_back(row({"peak target velocity", velocityText(m.peakTargetVelocityMS),
                        "at " + msText(m.timeOfPeakTargetVelocityS)}));
  if (p)
    t.rows.push_back(row({"model peak target velocity", velocityText(p->peakTargetVelocityMS),
                          "from the P1 measured at T0"}));
  t.rows.push_back(row({"peak acceleration", rig::accelerationText(m.peakAccelerationMS2),
                        "at " + msText(m.timeOfPeakAccelerationS)}));
  t.rows.push_back(
      row({"peak target kinetic energy",
           a.targetMassKg > 0 ? rig::fixedText(m.peakTargetKineticEnergyJ, 1) + " J" : "—",
           a.targetMassKg > 0 ? "½ M v², M = " + rig::fixedText(a.targetMassKg, 2) + " kg"
                              : "target mass unknown"}));
  if (!a.p1Pa.empty()) {
    t.rows.push_back(row(
        {"P1 at T0", rig::pressureText(m.reservoirPressureAtT0Pa), "mean of the 10 ms before T0"}));
    t.rows.push_back(row(
        {"P1 decay to 1/e", m.reservoirDecayTimeS > 0 ? msText(m.reservoirDecayTimeS) : "—", ""}));
  }
  t.rows.push_back(
      row({"P2 punch-out peak", optionalPressure(m.punchOutPeakPa, m.punchOutTimeS), ""}));
  t.rows.push_back(row({"P2 overexpansion minimum",
                        optionalPressure(m.overexpansionMinimumPa, m.overexpansionTimeS), ""}));
  t.rows.push_back(
      row({"P2 membrane peak", optionalPressure(m.membranePeakPa, m.membraneTimeS), ""}));
  t.rows.push_back(
      row({"P1 and P2 merge", m.mergeTimeS ? msText(*m.mergeTimeS) : "—", "within 2 % of P1(T0)"}));
  t.rows.push_back(row({"zero offset P2", rig::pressureText(a.p2Offset.mean),
                        "noise σ " + rig::pressureText(a.p2Offset.noiseStd)}));
  t.rows.push_back(
      row({"zero offset acceleration", rig::accelerationText(a.accelerationOffset.mean),
           "noise σ " + rig::accelerationText(a.accelerationOffset.noiseStd)}));
  out.push_back(std::move(t));
}

std::vector<Cell> ratingRow(const char* curve, const analysis::Iso18571Rating& r) {
  const auto number = [](double v) { return Cell{rig::fixedText(v, 3), Tone::Plain, true}; };
  return {
      {curve},
      number(r.total),
      {r.grade(), gradeTone(r.grade())},
      number(r.corridor),
      number(r.phase),
      number(r.magnitude),
      number(r.slope),
      {rig::fixedText(r.startS * 1e3, 0) + "–" + rig::fixedText(r.endS * 1e3, 0) + " ms from T0"}};
}

/// ISO 18571: R = 0.4 Z + 0.2 E_P + 0.2 E_M + 0.2 E_S of the model against the measurement.
void ratingsSection(Blocks& out, const analysis::Prediction* p,
                    const std::vector<std::string>& problems) {
  out.push_back(Heading{"Model and ISO 18571 rating"});
  if (!p) {
    std::string why;
    for (const auto& problem : problems)
      if (problem.rfind("no model prediction", 0) == 0)
        why = ": " + problem;
    out.push_back(Paragraph{"No model prediction" + why + "."});
    return;
  }
  const model::Case& c = p->deployment;
  out.push_back(Paragraph{"The model ran from the measured P1 at T0, " +
                          rig::pressureText(c.reservoir.pressureGaugePa) + ", with orifice " +
                          rig::lengthText(c.reservoir.orificeDiameterM) + ", target " +
                          rig::fixedText(c.target.massKg, 2) + " kg at standoff " +
                          rig::lengthText(c.target.standoffM) + " (" + rig::kModelVersion + ")."});
  Table t{{"curve", "rating R", "grade", "corridor Z", "phase E_P", "magnitude E_M", "slope E_S",
           "rated over"},
          {}};
  t.rows.push_back(ratingRow("target velocity", p->velocityRating));
  t.rows.push_back(ratingRow("bag pressure P2", p->bagPressureRating));
  out.push_back(std::move(t));
}

void eventsSection(Blocks& out, const db::RunRecord& run, std::optional<std::size_t> t0Scan) {
  out.push_back(Heading{"Events"});
  if (run.events.empty()) {
    out.push_back(Paragraph{"No events were recorded."});
    return;
  }
  const double rate = run.header.sampleRateHz;
  const std::optional<std::int64_t> zero =
      t0Scan ? std::optional<std::int64_t>(static_cast<std::int64_t>(*t0Scan))
             : (run.t0Scan ? run.t0Scan : run.fireScan);
  const std::string zeroName = t0Scan || run.t0Scan ? "T0" : "fire";
  Table t{{"UTC", "scan", "ms from " + zeroName, "kind", "message"}, {}};
  for (const auto& e : run.events) {
    const bool hasScan = e.scan >= 0;
    t.rows.push_back({{e.utc},
                      {hasScan ? std::to_string(e.scan) : "—", Tone::Plain, true},
                      {hasScan && zero && rate > 0
                           ? rig::fixedText(static_cast<double>(e.scan - *zero) / rate * 1e3, 1)
                           : "—",
                       Tone::Plain, true},
                      {e.kind},
                      {e.message}});
  }
  out.push_back(std::move(t));
}

void countersSection(Blocks& out, const db::RunRecord& run) {
  out.push_back(Heading{"Counters"});
  if (run.counters.empty()) {
    out.push_back(Paragraph{"No counters were recorded."});
    return;
  }
  Table t{{"counter", "value"}, {}};
  for (const auto& [name, value] : run.counters) {
    const Tone tone = isAnomalyCounter(name) && value != 0 ? Tone::Anomaly : Tone::Plain;
    t.rows.push_back({{name, tone}, {std::to_string(value), tone, true}});
  }
  out.push_back(std::move(t));
}

/// A transducer's sensitivity as its data sheet gives it: mV/psi, mV/g, else V per SI unit.
std::string sensitivityText(const db::ChannelRecord& c) {
  const double vPerSi = c.scaling.sensitivityVPerSi;
  if (c.quantity == "pressure")
    return significant(vPerSi * units::psiToPa(1) * 1e3, 4) + " mV/psi";
  if (c.quantity == "acceleration")
    return significant(vPerSi * units::gToMPerS2(1) * 1e3, 4) + " mV/g";
  return significant(vPerSi, 6) + " V/" + (c.unit.empty() ? "?" : c.unit);
}

void channelsSection(Blocks& out, const db::RunRecord& run) {
  out.push_back(Heading{"Channels"});
  Table t{{"channel", "role", "unit", "sensor", "sensitivity", "polarity", "samples", "on a rail"},
          {}};
  for (const auto& c : run.channels) {
    const auto saturated = std::count_if(
        c.raw.begin(), c.raw.end(), [&](std::uint32_t raw) { return c.scaling.isSaturated(raw); });
    const Tone tone = saturated > 0 ? Tone::Anomaly : Tone::Plain;
    t.rows.push_back({{c.name, tone},
                      {c.role, tone},
                      {c.unit, tone},
                      {orDash(c.sensorSerial), tone},
                      {sensitivityText(c), tone, true},
                      {c.scaling.invert ? "inverted" : "normal", tone},
                      {std::to_string(c.size()), tone, true},
                      {c.raw.empty() ? "—" : std::to_string(saturated), tone, true}});
  }
  out.push_back(std::move(t));
}

std::string bagOf(const db::RunRecord& run) {
  const json* id = at(run.header.setup, "/bag/id");
  return id && id->is_string() ? id->get<std::string>() : std::string();
}

/// The whole report, in the order of the HTML report.
Blocks reportBlocks(const db::RunRecord& run, const rig::ShotProducts& products) {
  const analysis::ShotAnalysis* a = products.analysis ? &*products.analysis : nullptr;
  const analysis::Prediction* p = products.prediction ? &*products.prediction : nullptr;
  Blocks out;
  summarySection(out, run, products);
  setupSection(out, run);
  checklistSection(out, run.checklist);
  plotsSection(out, run, products);
  if (a)
    metricsSection(out, *a, p);
  ratingsSection(out, p, products.problems);
  eventsSection(out, run, a ? std::optional<std::size_t>(a->t0.scan) : std::nullopt);
  countersSection(out, run);
  channelsSection(out, run);
  out.push_back(Paragraph{"Written " + db::utcNow() + " by ATS Control (" + rig::kAnalysisProducer +
                              ", " + rig::kModelVersion +
                              "). The raw counts are the record; everything shown here is "
                              "recomputed from them, their scaling and the setup.",
                          true});
  return out;
}

// --- page layout ---------------------------------------------------------------------------

/// Text laid out in a given width, wrapping at word boundaries (inside a word only when the word
/// is longer than a line), in the paint device's font metrics.
class WrappedText {
 public:
  WrappedText(const std::string& text, const QFont& font, double width, QPaintDevice* device,
              Qt::Alignment alignment = Qt::AlignLeft)
      : layout_(std::make_unique<QTextLayout>(QString::fromStdString(text), font, device)) {
    QTextOption option(alignment);
    option.setWrapMode(QTextOption::WrapAtWordBoundaryOrAnywhere);
    layout_->setTextOption(option);
    layout_->beginLayout();
    for (QTextLine line = layout_->createLine(); line.isValid(); line = layout_->createLine()) {
      line.setLineWidth(std::max(1.0, width));
      line.setPosition(QPointF(0, height_));
      height_ += line.height();
    }
    layout_->endLayout();
  }
  double height() const { return height_; }
  void draw(QPainter& painter, QPointF at) const { layout_->draw(&painter, at); }

 private:
  std::unique_ptr<QTextLayout> layout_;
  double height_ = 0;
};

/// An axis from lo to hi with 1-2-5 ticks (rig::niceTickStep), rounded out to ticks if `round`.
struct Axis {
  double lo = 0, hi = 1, step = 1;
  int decimals = 0;
  std::vector<double> ticks;
};

Axis niceAxis(double lo, double hi, int maxIntervals, bool round) {
  if (!(hi > lo)) {
    const double half = std::isfinite(lo) && lo != 0 ? std::fabs(lo) * 0.5 : 1.0;
    lo = (std::isfinite(lo) ? lo : 0) - half;
    hi = lo + 2 * half;
  }
  Axis a;
  a.step = rig::niceTickStep(hi - lo, maxIntervals);
  a.lo = round ? std::floor(lo / a.step + 1e-9) * a.step : lo;
  a.hi = round ? std::ceil(hi / a.step - 1e-9) * a.step : hi;
  a.decimals = std::max(0, -static_cast<int>(std::floor(std::log10(a.step) + 1e-9)));
  const auto k0 = static_cast<long>(std::ceil(a.lo / a.step - 1e-9));
  const auto k1 = static_cast<long>(std::floor(a.hi / a.step + 1e-9));
  for (long k = k0; k <= k1; ++k)
    a.ticks.push_back(static_cast<double>(k) * a.step);
  return a;
}

/// The scans of each series that are drawn: inside [xMin, xMax], decimated keeping the peaks.
std::vector<std::vector<std::size_t>> drawnScans(const Plot& plot) {
  std::vector<std::vector<std::size_t>> drawn;
  for (const Series& s : plot.series) {
    const auto first = std::lower_bound(s.x.begin(), s.x.end(), plot.xMin) - s.x.begin();
    const auto last = std::upper_bound(s.x.begin(), s.x.end(), plot.xMax) - s.x.begin();
    drawn.push_back(rig::plotDecimation(s.y, static_cast<std::size_t>(first),
                                        static_cast<std::size_t>(std::max(first, last)),
                                        kMaxPlotPoints));
  }
  return drawn;
}

/// The map from data to the plot's frame, with the axes it was made from.
struct PlotFrame {
  QRectF area;  ///< the plotting area, device units
  Axis xa, ya;
  double sx(double x) const { return area.left() + (x - xa.lo) / (xa.hi - xa.lo) * area.width(); }
  double sy(double y) const { return area.top() + (ya.hi - y) / (ya.hi - ya.lo) * area.height(); }
};

/// The y axis of what is drawn, with 0 in it (every quantity here rests at 0) and headroom
/// above the curves for the legend.
Axis yAxisOf(const Plot& plot, const std::vector<std::vector<std::size_t>>& drawn) {
  double yMin = 0, yMax = 0;
  for (std::size_t k = 0; k < plot.series.size(); ++k) {
    for (const std::size_t i : drawn[k]) {
      yMin = std::min(yMin, plot.series[k].y[i]);
      yMax = std::max(yMax, plot.series[k].y[i]);
    }
  }
  return niceAxis(yMin, yMax + 0.04 * (yMax - yMin), 6, true);
}

/// Lays the report's blocks out on the pages of a device, top to bottom, starting a new page
/// when the next piece does not fit below the last one.
class PageLayout {
 public:
  PageLayout(QPagedPaintDevice& device, QPainter& painter, std::string footer)
      : device_(device),
        painter_(painter),
        dpi_(device.logicalDpiY()),
        width_(device.width()),
        footer_(std::move(footer)) {
    bottom_ = device.height() - pt(kFooterPt);
    drawFooter();
  }

  int pages() const { return pages_; }
  double pt(double points) const { return points * dpi_ / 72.0; }

  QFont font(double points, bool bold = false) const {
    QFont f("DejaVu Sans");
    f.setStyleHint(QFont::SansSerif);
    f.setPointSizeF(points);
    f.setBold(bold);
    // A letter spacing that is not 0 turns the font's ligatures off (QTextEngine), so that "fi"
    // stays two letters in the PDF's text: a reader searching "config" or "firing" finds it.
    f.setLetterSpacing(QFont::AbsoluteSpacing, 0.05);
    return f;
  }

  void title(const std::string& text, const std::vector<std::string>& meta) {
    placeText(text, font(16, true), Qt::black, pt(2));
    for (const auto& line : meta)
      placeText(line, font(9), QColor(0x33, 0x33, 0x33), 0);
  }

  void place(const Heading& h) {
    if (h.newPage && y_ > 0)
      newPage();
    const WrappedText text(h.text, font(12, true), width_, &device_);
    // Keep a heading with the start of what follows it.
    ensureRoom(pt(12) + text.height() + pt(60));
    y_ += pt(12);
    painter_.setPen(Qt::black);
    text.draw(painter_, {0, y_});
    y_ += text.height() + pt(1.5);
    painter_.setPen(QPen(QColor(0x99, 0x99, 0x99), pt(0.6)));
    painter_.drawLine(QPointF(0, y_), QPointF(width_, y_));
    y_ += pt(4);
  }

  void place(const Paragraph& p) {
    placeText(p.text, font(p.small ? 7.5 : 9), p.small ? QColor(0x55, 0x55, 0x55) : Qt::black,
              pt(4));
  }

  void place(const Problems& p) {
    const double pad = pt(4);
    std::vector<WrappedText> lines;
    lines.emplace_back("Problems", font(9, true), width_ - 2 * pad, &device_);
    for (const auto& item : p.items)
      lines.emplace_back("• " + item, font(9), width_ - 2 * pad, &device_);
    double h = 2 * pad;
    for (const auto& l : lines)
      h += l.height();
    ensureRoom(h);
    painter_.setPen(QPen(kRed, pt(1.5)));
    painter_.setBrush(QColor(0xfd, 0xec, 0xea));
    painter_.drawRect(QRectF(0, y_, width_, h));
    painter_.setBrush(Qt::NoBrush);
    painter_.setPen(Qt::black);
    double y = y_ + pad;
    for (const auto& l : lines) {
      l.draw(painter_, {pad, y});
      y += l.height();
    }
    y_ += h + pt(4);
  }

  void place(const Table& t);
  void place(const Plot& plot);

 private:
  static constexpr double kFooterPt = 14;  ///< reserved at the foot of every page
  static constexpr double kCellPadPt = 2.5;

  void newPage() {
    device_.newPage();
    ++pages_;
    y_ = 0;
    drawFooter();
  }
  /// Starts a new page unless `height` fits below the cursor (or the page is still empty: what
  /// is taller than a page is drawn from the top and cut, never pushed on forever).
  void ensureRoom(double height) {
    if (y_ > 0 && y_ + height > bottom_)
      newPage();
  }
  void drawFooter() {
    const WrappedText text(footer_ + " · page " + std::to_string(pages_), font(7), width_, &device_,
                           Qt::AlignRight);
    painter_.setPen(QColor(0x55, 0x55, 0x55));
    text.draw(painter_, {0, device_.height() - text.height()});
  }
  void placeText(const std::string& s, const QFont& f, const QColor& colour, double spaceAfter) {
    const WrappedText text(s, f, width_, &device_);
    ensureRoom(text.height());
    painter_.setPen(colour);
    text.draw(painter_, {0, y_});
    y_ += text.height() + spaceAfter;
  }

  std::vector<double> columnWidths(const Table& t, const QFont& body, const QFont& bold) const;
  struct LaidOutRow {
    std::vector<WrappedText> texts;
    double height = 0;
    bool heading = false;
  };
  LaidOutRow layoutRow(const std::vector<Cell>& cells, const std::vector<double>& widths,
                       bool heading) const;
  void drawRow(const LaidOutRow& laid, const std::vector<Cell>& cells,
               const std::vector<double>& widths);
  void plotAxes(const Plot& plot, const PlotFrame& f);
  void plotCurves(const Plot& plot, const PlotFrame& f,
                  const std::vector<std::vector<std::size_t>>& drawn);
  void plotLegend(const Plot& plot, const PlotFrame& f,
                  const std::vector<std::vector<std::size_t>>& drawn);

  QPagedPaintDevice& device_;
  QPainter& painter_;
  double dpi_;
  double width_;
  double bottom_ = 0;
  double y_ = 0;
  int pages_ = 1;
  std::string footer_;
};

/// Each column as wide as its widest line, the spare width shared equally. When they do not fit,
/// the width is shared max-min fairly: every column narrower than its share keeps its width, and
/// the widest columns (messages, values) share what is left equally and wrap.
std::vector<double> PageLayout::columnWidths(const Table& t, const QFont& body,
                                             const QFont& bold) const {
  const QFontMetricsF bodyMetrics(body, &device_), boldMetrics(bold, &device_);
  const std::size_t n =
      t.headings.empty() ? (t.rows.empty() ? 1 : t.rows.front().size()) : t.headings.size();
  std::vector<double> natural(n, 0);
  const auto widen = [&](std::size_t i, const QFontMetricsF& metrics, const std::string& text) {
    natural[i] = std::max(natural[i], metrics.horizontalAdvance(QString::fromStdString(text)) +
                                          2 * pt(kCellPadPt) + pt(1));
  };
  for (std::size_t i = 0; i < t.headings.size(); ++i)
    widen(i, boldMetrics, t.headings[i]);
  for (const auto& r : t.rows)
    for (std::size_t i = 0; i < std::min(n, r.size()); ++i)
      widen(i, r[i].tone == Tone::Plain || r[i].tone == Tone::Pass ? bodyMetrics : boldMetrics,
            r[i].text);
  double total = 0;
  for (const double w : natural)
    total += w;
  std::vector<double> widths = natural;
  if (total <= width_) {
    for (double& w : widths)
      w += (width_ - total) / static_cast<double>(n);
    return widths;
  }
  std::vector<bool> fixed(n, false);
  double remaining = width_;
  std::size_t open = n;
  for (bool changed = true; changed && open > 0;) {
    changed = false;
    const double share = remaining / static_cast<double>(open);
    for (std::size_t i = 0; i < n; ++i) {
      if (!fixed[i] && natural[i] <= share) {
        fixed[i] = changed = true;
        remaining -= natural[i];
        --open;
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!fixed[i])
      widths[i] = remaining / static_cast<double>(open);
  return widths;
}

/// A row's cells laid out in their columns, and the row's height: the tallest cell.
PageLayout::LaidOutRow PageLayout::layoutRow(const std::vector<Cell>& cells,
                                             const std::vector<double>& widths,
                                             bool heading) const {
  const double pad = pt(kCellPadPt);
  LaidOutRow laid{{}, 0, heading};
  for (std::size_t i = 0; i < widths.size(); ++i) {
    const Cell cell = i < cells.size() ? cells[i] : Cell{};
    const bool bold =
        heading || cell.tone == Tone::Warn || cell.tone == Tone::Fail || cell.tone == Tone::Anomaly;
    laid.texts.emplace_back(cell.text, font(8, bold), widths[i] - 2 * pad, &device_,
                            cell.numeric ? Qt::AlignRight : Qt::AlignLeft);
    laid.height = std::max(laid.height, laid.texts.back().height());
  }
  laid.height += 2 * pad;
  return laid;
}

void PageLayout::drawRow(const LaidOutRow& laid, const std::vector<Cell>& cells,
                         const std::vector<double>& widths) {
  const double pad = pt(kCellPadPt);
  double x = 0;
  for (std::size_t i = 0; i < widths.size(); ++i) {
    const Tone tone = i < cells.size() ? cells[i].tone : Tone::Plain;
    const QRectF box(x, y_, widths[i], laid.height);
    const QColor fill = laid.heading            ? QColor(0xee, 0xee, 0xee)
                        : tone == Tone::Warn    ? QColor(0xff, 0xf3, 0xcd)
                        : tone == Tone::Fail    ? QColor(0xf8, 0xd7, 0xda)
                        : tone == Tone::Anomaly ? QColor(0xf8, 0xd7, 0xda)
                                                : QColor(Qt::white);
    painter_.fillRect(box, fill);
    painter_.setPen(QPen(QColor(0xbb, 0xbb, 0xbb), pt(0.5)));
    painter_.drawRect(box);
    painter_.setPen(tone == Tone::Anomaly ? kRed
                    : tone == Tone::Pass  ? QColor(0x1b, 0x5e, 0x20)
                                          : QColor(0x11, 0x11, 0x11));
    laid.texts[i].draw(painter_, {x + pad, y_ + pad});
    x += widths[i];
  }
  y_ += laid.height;
}

/// Row by row; a row that does not fit moves to a new page as a whole, under the headings
/// again.
void PageLayout::place(const Table& t) {
  const std::vector<double> widths = columnWidths(t, font(8), font(8, true));
  std::vector<Cell> headings;
  for (const auto& h : t.headings)
    headings.push_back({h});
  const LaidOutRow headingRow = layoutRow(headings, widths, true);
  if (!headings.empty()) {
    ensureRoom(headingRow.height + pt(24));
    drawRow(headingRow, headings, widths);
  }
  for (const auto& r : t.rows) {
    const LaidOutRow laid = layoutRow(r, widths, false);
    const int before = pages_;
    ensureRoom(laid.height);
    if (pages_ != before && !headings.empty())
      drawRow(headingRow, headings, widths);
    drawRow(laid, r, widths);
  }
  y_ += pt(6);
}

void PageLayout::plotAxes(const Plot& plot, const PlotFrame& f) {
  const QRectF& a = f.area;
  painter_.setPen(QPen(QColor(0xe3, 0xe3, 0xe3), pt(0.5)));
  for (const double t : f.xa.ticks)
    painter_.drawLine(QPointF(f.sx(t), a.top()), QPointF(f.sx(t), a.bottom()));
  for (const double t : f.ya.ticks)
    painter_.drawLine(QPointF(a.left(), f.sy(t)), QPointF(a.right(), f.sy(t)));
  if (f.ya.lo < 0 && f.ya.hi > 0) {
    painter_.setPen(QPen(QColor(0x88, 0x88, 0x88), pt(0.6)));
    painter_.drawLine(QPointF(a.left(), f.sy(0)), QPointF(a.right(), f.sy(0)));
  }
  if (f.xa.lo < 0 && f.xa.hi > 0) {  // T0
    painter_.setPen(QPen(QColor(0x88, 0x88, 0x88), pt(0.6), Qt::DotLine));
    painter_.drawLine(QPointF(f.sx(0), a.top()), QPointF(f.sx(0), a.bottom()));
  }
  painter_.setPen(QPen(QColor(0x33, 0x33, 0x33), pt(0.7)));
  painter_.setBrush(Qt::NoBrush);
  painter_.drawRect(a);

  painter_.setFont(font(7));
  painter_.setPen(QColor(0x22, 0x22, 0x22));
  const double tick = pt(3);
  for (const double t : f.xa.ticks) {
    painter_.drawLine(QPointF(f.sx(t), a.bottom()), QPointF(f.sx(t), a.bottom() + tick));
    painter_.drawText(QRectF(f.sx(t) - pt(25), a.bottom() + tick, pt(50), pt(10)),
                      Qt::AlignHCenter | Qt::AlignTop,
                      QString::fromStdString(rig::fixedText(t, f.xa.decimals)));
  }
  for (const double t : f.ya.ticks) {
    painter_.drawLine(QPointF(a.left() - tick, f.sy(t)), QPointF(a.left(), f.sy(t)));
    painter_.drawText(QRectF(a.left() - pt(45), f.sy(t) - pt(5), pt(45) - tick - pt(1), pt(10)),
                      Qt::AlignRight | Qt::AlignVCenter,
                      QString::fromStdString(rig::fixedText(t, f.ya.decimals)));
  }
  painter_.setFont(font(8));
  painter_.drawText(QRectF(a.left(), a.bottom() + pt(13), a.width(), pt(11)), Qt::AlignHCenter,
                    QString::fromStdString(plot.xLabel));
  painter_.save();
  painter_.translate(a.left() - pt(40), a.center().y());
  painter_.rotate(-90);
  painter_.drawText(QRectF(-a.height() / 2, -pt(11), a.height(), pt(11)), Qt::AlignHCenter,
                    QString::fromStdString(plot.yLabel));
  painter_.restore();
}

/// The curves, one path per finite run of points, clipped to the plotting area.
void PageLayout::plotCurves(const Plot& plot, const PlotFrame& f,
                            const std::vector<std::vector<std::size_t>>& drawn) {
  painter_.save();
  painter_.setClipRect(f.area);
  painter_.setBrush(Qt::NoBrush);
  for (std::size_t k = 0; k < plot.series.size(); ++k) {
    const Series& s = plot.series[k];
    QPen pen(s.colour, pt(1.0));
    if (s.dashed)
      pen.setDashPattern({6, 3});
    painter_.setPen(pen);
    QPainterPath path;
    bool open = false;
    for (const std::size_t i : drawn[k]) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        open = false;
        continue;
      }
      const QPointF p(f.sx(s.x[i]), f.sy(s.y[i]));
      open ? path.lineTo(p) : path.moveTo(p);
      open = true;
    }
    painter_.drawPath(path);
  }
  painter_.restore();
}

/// The legend inside the plot, in the corner that hides the fewest drawn points.
void PageLayout::plotLegend(const Plot& plot, const PlotFrame& f,
                            const std::vector<std::vector<std::size_t>>& drawn) {
  const QRectF& a = f.area;
  const double w = pt(110), rowH = pt(10), inset = pt(4);
  const double h = rowH * static_cast<double>(plot.series.size()) + pt(4);
  const QPointF corners[] = {{a.right() - w - inset, a.top() + inset},
                             {a.right() - w - inset, a.bottom() - h - inset},
                             {a.left() + inset, a.top() + inset},
                             {a.left() + inset, a.bottom() - h - inset}};
  QRectF best(corners[0], QSizeF(w, h));
  std::size_t fewest = std::numeric_limits<std::size_t>::max();
  for (const QPointF& c : corners) {
    const QRectF box(c, QSizeF(w, h));
    std::size_t hidden = 0;
    for (std::size_t k = 0; k < plot.series.size(); ++k)
      for (const std::size_t i : drawn[k])
        hidden += box.contains(f.sx(plot.series[k].x[i]), f.sy(plot.series[k].y[i])) ? 1 : 0;
    if (hidden < fewest) {
      fewest = hidden;
      best = box;
    }
  }
  painter_.setPen(QPen(QColor(0xbb, 0xbb, 0xbb), pt(0.5)));
  painter_.setBrush(QColor(255, 255, 255, 217));
  painter_.drawRect(best);
  painter_.setFont(font(7));
  for (std::size_t k = 0; k < plot.series.size(); ++k) {
    const Series& s = plot.series[k];
    const double y = best.top() + pt(2) + rowH * (static_cast<double>(k) + 0.5);
    QPen pen(s.colour, pt(1.3));
    if (s.dashed)
      pen.setDashPattern({6, 3});
    painter_.setPen(pen);
    painter_.drawLine(QPointF(best.left() + pt(4), y), QPointF(best.left() + pt(22), y));
    painter_.setPen(QColor(0x22, 0x22, 0x22));
    painter_.drawText(QRectF(best.left() + pt(26), y - rowH / 2, w - pt(28), rowH),
                      Qt::AlignLeft | Qt::AlignVCenter, QString::fromStdString(s.label));
  }
  painter_.setBrush(Qt::NoBrush);
}

void PageLayout::place(const Plot& plot) {
  // The plot: 48 pt of y labels on the left, 30 pt of x labels below, its title as a caption.
  const double height = pt(215), captionH = pt(14);
  ensureRoom(height + captionH);
  const auto drawn = drawnScans(plot);
  PlotFrame f;
  f.area = QRectF(pt(50), y_ + pt(6), width_ - pt(50) - pt(8), height - pt(6) - pt(30));
  f.ya = yAxisOf(plot, drawn);
  f.xa = niceAxis(plot.xMin, plot.xMax, 10, false);
  plotAxes(plot, f);
  plotCurves(plot, f, drawn);
  plotLegend(plot, f, drawn);
  y_ += height;
  const WrappedText caption(plot.title, font(8), width_, &device_, Qt::AlignHCenter);
  painter_.setPen(QColor(0x33, 0x33, 0x33));
  caption.draw(painter_, {0, y_});
  y_ += caption.height() + pt(10);
}

std::vector<std::string> metaLines(const db::RunRecord& run) {
  const std::string bag = bagOf(run);
  return {(bag.empty() ? "bag not named" : bag) + " · status " + db::toString(run.status) +
              " · started " + orDash(run.header.startedUtc) + " · ended " + orDash(run.endedUtc),
          "run " + (run.header.uuid.empty() ? std::string("(no UUID)") : run.header.uuid)};
}

}  // namespace

std::string runReportTitle(const db::RunRecord& run) {
  const std::string bag = bagOf(run);
  return "ATS shot report: run " + std::to_string(run.id) + (bag.empty() ? "" : ", " + bag) +
         (run.header.startedUtc.empty() ? "" : ", " + run.header.startedUtc);
}

int paintRunReport(QPagedPaintDevice& device, const db::RunRecord& run,
                   const rig::ShotProducts& products) {
  QPainter painter;
  if (!painter.begin(&device)) {
    throw Error("cannot paint the report of run " + std::to_string(run.id) +
                    ": the output device could not be opened",
                "check that the printer or file is available and try again");
  }
  painter.setRenderHint(QPainter::Antialiasing);
  PageLayout layout(device, painter, "ATS shot report: run " + std::to_string(run.id));
  layout.title("ATS shot report: run " + std::to_string(run.id), metaLines(run));
  for (const Block& block : reportBlocks(run, products))
    std::visit([&](const auto& b) { layout.place(b); }, block);
  painter.end();
  return layout.pages();
}

void writeRunReportPdf(const db::RunRecord& run, const rig::ShotProducts& products,
                       const std::string& path) {
  // Opened first, so that a destination that cannot be written fails before the rendering.
  db::AtomicFile file(path);
  QByteArray bytes;
  {
    QBuffer buffer(&bytes);
    buffer.open(QIODevice::WriteOnly);
    QPdfWriter writer(&buffer);
    writer.setPageSize(QPageSize(QPageSize::A4));
    writer.setPageMargins(QMarginsF(12, 12, 12, 12), QPageLayout::Millimeter);
    writer.setTitle(QString::fromStdString(runReportTitle(run)));
    writer.setCreator(QStringLiteral("ATS Control " ATS_PROJECT_VERSION));
    paintRunReport(writer, run, products);
  }
  file.stream().write(bytes.constData(), bytes.size());
  file.commit();
}

}  // namespace ats::gui
