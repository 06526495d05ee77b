// The run's report: one self-contained HTML file (inline SVG plots, no scripts, no external
// files) that prints on A4, in the lab's units with SI beside them (ARCHITECTURE.md §4).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <sstream>
#include <string_view>

#include "db/atomic_output.h"
#include "model/error.h"
#include "model/units.h"
#include "rig/shot_products.h"
#include "rig/shot_setup.h"

namespace ats::rig {
namespace {

using nlohmann::json;

/// Points per plotted series at most: enough for the eye at A4 width, small enough for a file
/// that opens at once.
constexpr std::size_t kMaxPlotPoints = 1500;

// --- text ----------------------------------------------------------------------------------

std::string esc(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string significant(double value, int digits) {
  if (!std::isfinite(value))
    return "—";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
  return buffer;
}

// Lab units first, SI beside them: pressure, acceleration and length as everywhere
// (rig/shot_setup.h); velocity as the result tables show it.
std::string velocityText(double mps) {
  return fixedText(units::mPerSToFtPerS(mps), 2) + " ft/s (" + fixedText(mps, 3) + " m/s)";
}
std::string msText(double s) {
  return fixedText(s * 1e3, 2) + " ms";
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

std::string ratingText(double total, const char* grade) {
  return fixedText(total, 3) + " (" + grade + ")";
}

// --- tables --------------------------------------------------------------------------------

/// A two-or-more-column table; every cell is escaped here, none by the caller.
class HtmlTable {
 public:
  HtmlTable(std::ostringstream& out, const std::vector<std::string>& headings) : out_(out) {
    out_ << "<table>";
    if (!headings.empty()) {
      out_ << "<thead><tr>";
      for (const auto& h : headings)
        out_ << "<th>" << esc(h) << "</th>";
      out_ << "</tr></thead>";
    }
    out_ << "<tbody>\n";
  }
  ~HtmlTable() { out_ << "</tbody></table>\n"; }
  HtmlTable(const HtmlTable&) = delete;
  HtmlTable& operator=(const HtmlTable&) = delete;

  /// `rowClass` and `cellClasses` are the report's own class names, never user text.
  void row(const std::vector<std::string>& cells, const std::string& rowClass = {},
           const std::vector<std::string>& cellClasses = {}) {
    out_ << (rowClass.empty() ? "<tr>" : "<tr class=\"" + rowClass + "\">");
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string cls = i < cellClasses.size() ? cellClasses[i] : std::string();
      out_ << (cls.empty() ? "<td>" : "<td class=\"" + cls + "\">") << esc(cells[i]) << "</td>";
    }
    out_ << "</tr>\n";
  }

 private:
  std::ostringstream& out_;
};

// --- plots ---------------------------------------------------------------------------------

struct Series {
  std::string label;
  std::string colour;
  bool dashed = false;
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

/// The range of `series` within [xMin, xMax]: indices [first, last).
std::pair<std::size_t, std::size_t> window(const Series& s, double xMin, double xMax) {
  const auto first = std::lower_bound(s.x.begin(), s.x.end(), xMin) - s.x.begin();
  const auto last = std::upper_bound(s.x.begin(), s.x.end(), xMax) - s.x.begin();
  return {static_cast<std::size_t>(first), static_cast<std::size_t>(std::max(first, last))};
}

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
  a.step = niceTickStep(hi - lo, maxIntervals);
  a.lo = round ? std::floor(lo / a.step + 1e-9) * a.step : lo;
  a.hi = round ? std::ceil(hi / a.step - 1e-9) * a.step : hi;
  a.decimals = std::max(0, -static_cast<int>(std::floor(std::log10(a.step) + 1e-9)));
  const auto k0 = static_cast<long>(std::ceil(a.lo / a.step - 1e-9));
  const auto k1 = static_cast<long>(std::floor(a.hi / a.step + 1e-9));
  for (long k = k0; k <= k1; ++k)
    a.ticks.push_back(static_cast<double>(k) * a.step);
  return a;
}

std::string px(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f", v);
  return buffer;
}

void writePlot(std::ostringstream& out, const Plot& plot) {
  constexpr double kWidth = 720, kHeight = 270;
  constexpr double kLeft = 62, kRight = 14, kTop = 12, kBottom = 44;
  constexpr double kPlotW = kWidth - kLeft - kRight, kPlotH = kHeight - kTop - kBottom;

  // The y range of what is drawn, with 0 in it (every quantity here rests at 0).
  double yMin = 0, yMax = 0;
  std::vector<std::vector<std::size_t>> drawn;
  for (const Series& s : plot.series) {
    const auto [first, last] = window(s, plot.xMin, plot.xMax);
    drawn.push_back(plotDecimation(s.y, first, last, kMaxPlotPoints));
    for (const std::size_t i : drawn.back()) {
      yMin = std::min(yMin, s.y[i]);
      yMax = std::max(yMax, s.y[i]);
    }
  }
  // Headroom above the curves (for the legend); below, the rounding to a tick is room enough.
  const Axis ya = niceAxis(yMin, yMax + 0.04 * (yMax - yMin), 6, true);
  const Axis xa = niceAxis(plot.xMin, plot.xMax, 10, false);
  const auto sx = [&](double x) { return kLeft + (x - xa.lo) / (xa.hi - xa.lo) * kPlotW; };
  const auto sy = [&](double y) { return kTop + (ya.hi - y) / (ya.hi - ya.lo) * kPlotH; };

  out << "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << kWidth << ' '
      << kHeight << "\" role=\"img\" font-family=\"sans-serif\" font-size=\"11\">\n";
  out << "<title>" << esc(plot.title) << "</title>\n";
  // Grid and ticks.
  out << "<g stroke=\"#e3e3e3\" stroke-width=\"1\">";
  for (const double t : xa.ticks)
    out << "<line x1=\"" << px(sx(t)) << "\" y1=\"" << px(kTop) << "\" x2=\"" << px(sx(t))
        << "\" y2=\"" << px(kTop + kPlotH) << "\"/>";
  for (const double t : ya.ticks)
    out << "<line x1=\"" << px(kLeft) << "\" y1=\"" << px(sy(t)) << "\" x2=\"" << px(kLeft + kPlotW)
        << "\" y2=\"" << px(sy(t)) << "\"/>";
  out << "</g>\n";
  if (ya.lo < 0 && ya.hi > 0)
    out << "<line x1=\"" << px(kLeft) << "\" y1=\"" << px(sy(0)) << "\" x2=\"" << px(kLeft + kPlotW)
        << "\" y2=\"" << px(sy(0)) << "\" stroke=\"#888\"/>\n";
  if (xa.lo < 0 && xa.hi > 0)
    out << "<line x1=\"" << px(sx(0)) << "\" y1=\"" << px(kTop) << "\" x2=\"" << px(sx(0))
        << "\" y2=\"" << px(kTop + kPlotH) << "\" stroke=\"#888\" stroke-dasharray=\"2 3\"/>\n";
  out << "<rect x=\"" << px(kLeft) << "\" y=\"" << px(kTop) << "\" width=\"" << px(kPlotW)
      << "\" height=\"" << px(kPlotH) << "\" fill=\"none\" stroke=\"#333\"/>\n";
  out << "<g fill=\"#222\" text-anchor=\"middle\">";
  for (const double t : xa.ticks)
    out << "<text x=\"" << px(sx(t)) << "\" y=\"" << px(kTop + kPlotH + 14) << "\">"
        << fixedText(t, xa.decimals) << "</text>";
  out << "</g>\n<g fill=\"#222\" text-anchor=\"end\">";
  for (const double t : ya.ticks)
    out << "<text x=\"" << px(kLeft - 5) << "\" y=\"" << px(sy(t) + 4) << "\">"
        << fixedText(t, ya.decimals) << "</text>";
  out << "</g>\n";
  out << "<text x=\"" << px(kLeft + kPlotW / 2) << "\" y=\"" << px(kHeight - 8)
      << "\" text-anchor=\"middle\">" << esc(plot.xLabel) << "</text>\n";
  out << "<text transform=\"translate(14 " << px(kTop + kPlotH / 2)
      << ") rotate(-90)\" text-anchor=\"middle\">" << esc(plot.yLabel) << "</text>\n";

  // The curves: one polyline per finite run of points.
  for (std::size_t k = 0; k < plot.series.size(); ++k) {
    const Series& s = plot.series[k];
    const std::string style = "fill=\"none\" stroke=\"" + s.colour + "\" stroke-width=\"1.3\"" +
                              (s.dashed ? " stroke-dasharray=\"6 3\"" : "");
    std::string points;
    const auto flush = [&] {
      if (!points.empty())
        out << "<polyline " << style << " points=\"" << points << "\"/>\n";
      points.clear();
    };
    for (const std::size_t i : drawn[k]) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        flush();
        continue;
      }
      points += (points.empty() ? "" : " ") + px(sx(s.x[i])) + "," + px(sy(s.y[i]));
    }
    flush();
  }

  // Legend inside the plot, in the corner that hides the fewest points of the curves.
  const double legendW = 150, rowH = 15;
  const double legendH = rowH * static_cast<double>(plot.series.size()) + 6;
  const std::pair<double, double> corners[] = {
      {kLeft + kPlotW - legendW - 6, kTop + 6},
      {kLeft + kPlotW - legendW - 6, kTop + kPlotH - legendH - 6},
      {kLeft + 6, kTop + 6},
      {kLeft + 6, kTop + kPlotH - legendH - 6},
  };
  double lx = corners[0].first, ly = corners[0].second;
  std::size_t fewest = std::numeric_limits<std::size_t>::max();
  for (const auto& [cx, cy] : corners) {
    std::size_t hidden = 0;
    for (std::size_t k = 0; k < plot.series.size(); ++k) {
      for (const std::size_t i : drawn[k]) {
        const double x = sx(plot.series[k].x[i]), y = sy(plot.series[k].y[i]);
        hidden += x >= cx && x <= cx + legendW && y >= cy && y <= cy + legendH ? 1 : 0;
      }
    }
    if (hidden < fewest) {
      fewest = hidden;
      lx = cx;
      ly = cy;
    }
  }
  out << "<g><rect x=\"" << px(lx) << "\" y=\"" << px(ly) << "\" width=\"" << px(legendW)
      << "\" height=\"" << px(legendH)
      << "\" fill=\"#fff\" fill-opacity=\"0.85\" stroke=\"#bbb\"/>";
  for (std::size_t k = 0; k < plot.series.size(); ++k) {
    const Series& s = plot.series[k];
    const double y = ly + 3 + rowH * (static_cast<double>(k) + 0.5);
    out << "<line x1=\"" << px(lx + 6) << "\" y1=\"" << px(y) << "\" x2=\"" << px(lx + 30)
        << "\" y2=\"" << px(y) << "\" stroke=\"" << s.colour << "\" stroke-width=\"1.6\""
        << (s.dashed ? " stroke-dasharray=\"6 3\"" : "") << "/><text x=\"" << px(lx + 36)
        << "\" y=\"" << px(y + 4) << "\">" << esc(s.label) << "</text>";
  }
  out << "</g>\n</svg><figcaption>" << esc(plot.title) << "</figcaption></figure>\n";
}

constexpr const char* kBlue = "#1f5fbf";
constexpr const char* kRed = "#c0392b";
constexpr const char* kGreen = "#2e7d32";
constexpr const char* kPurple = "#6a1b9a";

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

/// The plots of an analysed shot: P1/P2 with the model, acceleration, velocity with the model.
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

  std::vector<Plot> plots;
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
  plots.push_back(std::move(pressure));

  plots.push_back({"Target acceleration (CFC " + std::to_string(a.options.cfc) + ")",
                   xLabel,
                   "acceleration (g)",
                   xMin,
                   xMax,
                   {{"measured", kGreen, false, t, scaled(a.accelerationMS2, units::mPerS2ToG)}}});

  Plot velocity{"Target velocity (integrated acceleration), measured and model",
                xLabel,
                "velocity (ft/s)",
                xMin,
                xMax,
                {{"measured", kPurple, false, t, scaled(a.velocityMS, units::mPerSToFtPerS)}}};
  if (prediction)
    velocity.series.push_back(
        {"model", kPurple, true, tModel, scaled(prediction->velocityMS, units::mPerSToFtPerS)});
  plots.push_back(std::move(velocity));
  return plots;
}

/// The plots of a run without an analysis (no T0): the channels as recorded, in engineering
/// units, from the fire scan (else the first scan).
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
  const auto values = [&](const char* role, double (*to)(double)) {
    std::vector<double> v;
    for (const auto& c : run.channels) {
      if (c.role != role || c.size() != n)
        continue;
      v.resize(n);
      for (std::size_t i = 0; i < n; ++i)
        v[i] = to(c.engineering(i));
    }
    return v;
  };
  std::vector<Plot> plots;
  Plot pressure{"Reservoir pressure P1 and bag pressure P2, as recorded (unfiltered)",
                xLabel,
                "pressure (psig)",
                t.front(),
                t.back(),
                {}};
  if (auto p1 = values("reservoir_pressure", units::paToPsi); !p1.empty())
    pressure.series.push_back({"P1 recorded", kBlue, false, t, std::move(p1)});
  if (auto p2 = values("bag_pressure", units::paToPsi); !p2.empty())
    pressure.series.push_back({"P2 recorded", kRed, false, t, std::move(p2)});
  plots.push_back(std::move(pressure));
  if (auto acc = values("target_acceleration", units::mPerS2ToG); !acc.empty())
    plots.push_back({"Target acceleration, as recorded (unfiltered)",
                     xLabel,
                     "acceleration (g)",
                     t.front(),
                     t.back(),
                     {{"recorded", kGreen, false, t, std::move(acc)}}});
  if (auto fire = values("fire_loopback", identity); !fire.empty())
    plots.push_back({"Fire command loop-back",
                     xLabel,
                     "loop-back (V)",
                     t.front(),
                     t.back(),
                     {{"recorded", "#444", false, t, std::move(fire)}}});
  return plots;
}

// --- sections ------------------------------------------------------------------------------

bool isAnomalyCounter(const std::string& name) {
  return name == "overruns" || name.rfind("saturated.", 0) == 0 || name == "chunks_not_journaled" ||
         name == "read_errors" || name == "live_view_dropped";
}

void setupSection(std::ostringstream& out, const db::RunRecord& run) {
  const json& setup = run.header.setup;
  out << "<h2>Setup</h2>\n";
  HtmlTable t(out, {"item", "value"});
  std::string op = run.header.operatorName;
  if (const json* o = at(setup, "/operator");
      o && o->is_string() && !o->get<std::string>().empty()) {
    if (op.empty())
      op = o->get<std::string>();
    else if (op != o->get<std::string>())
      op += " (setup: " + o->get<std::string>() + ")";
  }
  t.row({"operator", op.empty() ? "—" : op});

  // Known keys in the lab's units; every other value of the setup as stored.
  struct Known {
    const char* pointer;
    const char* label;
    std::string (*format)(double);
  };
  static const Known known[] = {
      {"/bag/id", "bag", nullptr},
      {"/bag/case", "bag case file", nullptr},
      {"/bag/leak_area_m2", "leak area (vents + leakage)",
       [](double v) { return fixedText(v * 1e6, 1) + " mm² (" + significant(v, 4) + " m²)"; }},
      {"/target/name", "target", nullptr},
      {"/target/mass_kg", "target mass", [](double v) { return fixedText(v, 2) + " kg"; }},
      {"/target/standoff_m", "standoff", [](double v) { return lengthText(v); }},
      {"/reservoir/pressure_gauge_Pa", "reservoir setpoint",
       [](double v) { return pressureText(v); }},
      {"/reservoir/orifice_diameter_m", "orifice diameter", [](double v) { return lengthText(v); }},
      {"/reservoir/volume_m3", "reservoir volume",
       [](double v) { return fixedText(v * 1e3, 2) + " L (" + significant(v, 4) + " m³)"; }},
      {"/reservoir/temperature_K", "reservoir temperature",
       [](double v) { return fixedText(v, 1) + " K"; }},
      {"/diaphragm", "diaphragm", nullptr},
      {"/vents", "vents", nullptr},
      {"/rig", "rig file", nullptr},
  };
  std::vector<std::string> shown = {"/operator", "/notes", "/tags"};
  for (const Known& k : known) {
    shown.emplace_back(k.pointer);
    const json* v = at(setup, k.pointer);
    if (!v)
      continue;
    t.row({k.label, k.format && v->is_number() ? k.format(v->get<double>()) : jsonText(*v)});
  }
  if (setup.is_object()) {
    const json flat = setup.flatten();
    for (auto it = flat.begin(); it != flat.end(); ++it) {
      const bool isShown = std::any_of(shown.begin(), shown.end(), [&](const std::string& s) {
        return it.key() == s || it.key().rfind(s + "/", 0) == 0;
      });
      if (!isShown)
        t.row({it.key().substr(1), jsonText(it.value())});
    }
  }
  if (const json* name = at(run.header.rig, "/name"))
    t.row({"rig", jsonText(*name)});
  const double rate = run.header.sampleRateHz;
  t.row({"sample rate", fixedText(rate, 1) + " Hz per channel"});
  t.row({"pre-trigger",
         std::to_string(run.header.pretriggerScans) + " scans" +
             (rate > 0 ? " (" + msText(static_cast<double>(run.header.pretriggerScans) / rate) + ")"
                       : "")});
  t.row({"recorded",
         std::to_string(run.scanCount()) + " scans" +
             (rate > 0 ? " (" + msText(static_cast<double>(run.scanCount()) / rate) + ")" : "")});
  t.row({"fire scan", run.fireScan ? std::to_string(*run.fireScan) + " (" + run.fireScanSource + ")"
                                   : "none (" + run.fireScanSource + ")"});
  std::string tags;
  for (const auto& tag : run.header.tags)
    tags += (tags.empty() ? "" : ", ") + tag;
  t.row({"tags", tags.empty() ? "—" : tags});
  t.row({"notes", run.header.notes.empty() ? "—" : run.header.notes});
}

void checklistSection(std::ostringstream& out, const json& checklist) {
  out << "<h2>Pre-arm checklist</h2>\n";
  if (!checklist.is_array() || checklist.empty()) {
    out << "<p>No checklist was recorded with this run.</p>\n";
    return;
  }
  HtmlTable t(out, {"item", "check", "state", "value", "message", "acknowledged by"});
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
    const std::string cls =
        state == "pass" || state == "warn" || state == "fail" ? "state-" + state : std::string();
    t.row({field("id"), field("title"), state, field("value"), field("message"), ack}, {},
          {"", "", cls});
  }
}

void summarySection(std::ostringstream& out, const db::RunRecord& run,
                    const ShotProducts& products) {
  const analysis::ShotAnalysis* a = products.analysis ? &*products.analysis : nullptr;
  const analysis::Prediction* p = products.prediction ? &*products.prediction : nullptr;
  out << "<h2>Result</h2>\n";
  if (!products.problems.empty()) {
    out << "<div class=\"problems\"><strong>Problems</strong><ul>";
    for (const auto& problem : products.problems)
      out << "<li>" << esc(problem) << "</li>";
    out << "</ul></div>\n";
  }
  HtmlTable t(out, {});
  t.row({"status", db::toString(run.status)});
  t.row({"peak target velocity, measured",
         a ? velocityText(a->metrics.peakTargetVelocityMS) : "— (no analysis)"});
  t.row({"peak target velocity, model",
         p ? velocityText(p->peakTargetVelocityMS) : "— (no model prediction)"});
  t.row({"ISO 18571 rating, velocity",
         p ? ratingText(p->velocityRating.total, p->velocityRating.grade()) : "—"});
  t.row({"ISO 18571 rating, bag pressure P2",
         p ? ratingText(p->bagPressureRating.total, p->bagPressureRating.grade()) : "—"});
}

void metricsSection(std::ostringstream& out, const analysis::ShotAnalysis& a,
                    const analysis::Prediction* p) {
  const analysis::ShotMetrics& m = a.metrics;
  const auto optionalPressure = [](const std::optional<double>& pa,
                                   const std::optional<double>& s) {
    return pa ? pressureText(*pa) + (s ? " at " + msText(*s) : std::string()) : std::string("—");
  };
  out << "<h2>Metrics</h2>\n<p>Times from T0. Acceleration and velocity filtered at CFC "
      << a.options.cfc << ", pressures at CFC " << a.options.pressureCfc << " ("
      << analysis::toString(a.options.variant) << ").</p>\n";
  HtmlTable t(out, {"metric", "value", "note"});
  const double rate = a.sampleRateHz;
  t.row({"T0",
         msText(rate > 0 ? static_cast<double>(a.t0.scan) / rate : 0) +
             " from the first scan (scan " + std::to_string(a.t0.scan) + ")",
         a.t0.note});
  if (a.fireScan && rate > 0)
    t.row({"fire command",
           msText((static_cast<double>(*a.fireScan) - static_cast<double>(a.t0.scan)) / rate),
           "scan " + std::to_string(*a.fireScan)});
  t.row({"peak target velocity", velocityText(m.peakTargetVelocityMS),
         "at " + msText(m.timeOfPeakTargetVelocityS)});
  if (p)
    t.row({"model peak target velocity", velocityText(p->peakTargetVelocityMS),
           "from the P1 measured at T0"});
  t.row({"peak acceleration", accelerationText(m.peakAccelerationMS2),
         "at " + msText(m.timeOfPeakAccelerationS)});
  t.row({"peak target kinetic energy",
         a.targetMassKg > 0 ? fixedText(m.peakTargetKineticEnergyJ, 1) + " J" : "—",
         a.targetMassKg > 0 ? "½ M v², M = " + fixedText(a.targetMassKg, 2) + " kg"
                            : "target mass unknown"});
  if (!a.p1Pa.empty()) {
    t.row({"P1 at T0", pressureText(m.reservoirPressureAtT0Pa), "mean of the 10 ms before T0"});
    t.row({"P1 decay to 1/e", m.reservoirDecayTimeS > 0 ? msText(m.reservoirDecayTimeS) : "—", ""});
  }
  t.row({"P2 punch-out peak", optionalPressure(m.punchOutPeakPa, m.punchOutTimeS), ""});
  t.row({"P2 overexpansion minimum",
         optionalPressure(m.overexpansionMinimumPa, m.overexpansionTimeS), ""});
  t.row({"P2 membrane peak", optionalPressure(m.membranePeakPa, m.membraneTimeS), ""});
  t.row({"P1 and P2 merge", m.mergeTimeS ? msText(*m.mergeTimeS) : "—", "within 2 % of P1(T0)"});
  t.row({"zero offset P2", pressureText(a.p2Offset.mean),
         "noise σ " + pressureText(a.p2Offset.noiseStd)});
  t.row({"zero offset acceleration", accelerationText(a.accelerationOffset.mean),
         "noise σ " + accelerationText(a.accelerationOffset.noiseStd)});
}

void ratingsSection(std::ostringstream& out, const analysis::Prediction* p,
                    const std::vector<std::string>& problems) {
  out << "<h2>Model and ISO 18571 rating</h2>\n";
  if (!p) {
    std::string why;
    for (const auto& problem : problems)
      if (problem.rfind("no model prediction", 0) == 0)
        why = ": " + problem;
    out << "<p>No model prediction" << esc(why) << ".</p>\n";
    return;
  }
  const model::Case& c = p->deployment;
  out << "<p>The model ran from the measured P1 at T0, "
      << esc(pressureText(c.reservoir.pressureGaugePa)) << ", with orifice "
      << esc(lengthText(c.reservoir.orificeDiameterM)) << ", target "
      << esc(fixedText(c.target.massKg, 2)) << " kg at standoff "
      << esc(lengthText(c.target.standoffM)) << " (" << esc(kModelVersion) << ").</p>\n";
  HtmlTable t(out, {"curve", "rating R", "grade", "corridor Z", "phase E_P", "magnitude E_M",
                    "slope E_S", "rated over"});
  const std::pair<const char*, const analysis::Iso18571Rating*> curves[] = {
      {"target velocity", &p->velocityRating}, {"bag pressure P2", &p->bagPressureRating}};
  for (const auto& [name, rating] : curves) {
    const analysis::Iso18571Rating& r = *rating;
    t.row({name, fixedText(r.total, 3), r.grade(), fixedText(r.corridor, 3), fixedText(r.phase, 3),
           fixedText(r.magnitude, 3), fixedText(r.slope, 3),
           fixedText(r.startS * 1e3, 0) + "–" + fixedText(r.endS * 1e3, 0) + " ms from T0"},
          {}, {"", "num", "grade-" + std::string(r.grade()), "num", "num", "num", "num"});
  }
}

void eventsSection(std::ostringstream& out, const db::RunRecord& run,
                   std::optional<std::size_t> t0Scan) {
  out << "<h2>Events</h2>\n";
  if (run.events.empty()) {
    out << "<p>No events were recorded.</p>\n";
    return;
  }
  const double rate = run.header.sampleRateHz;
  const std::optional<std::int64_t> zero =
      t0Scan ? std::optional<std::int64_t>(static_cast<std::int64_t>(*t0Scan))
             : (run.t0Scan ? run.t0Scan : run.fireScan);
  const std::string zeroName = t0Scan || run.t0Scan ? "T0" : "fire";
  HtmlTable t(out, {"UTC", "scan", "ms from " + zeroName, "kind", "message"});
  for (const auto& e : run.events) {
    const bool hasScan = e.scan >= 0;
    t.row({e.utc, hasScan ? std::to_string(e.scan) : "—",
           hasScan && zero && rate > 0
               ? fixedText(static_cast<double>(e.scan - *zero) / rate * 1e3, 1)
               : "—",
           e.kind, e.message});
  }
}

void countersSection(std::ostringstream& out, const db::RunRecord& run) {
  out << "<h2>Counters</h2>\n";
  if (run.counters.empty()) {
    out << "<p>No counters were recorded.</p>\n";
    return;
  }
  HtmlTable t(out, {"counter", "value"});
  for (const auto& [name, value] : run.counters)
    t.row({name, std::to_string(value)}, isAnomalyCounter(name) && value != 0 ? "anomaly" : "",
          {"", "num"});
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

void channelsSection(std::ostringstream& out, const db::RunRecord& run) {
  out << "<h2>Channels</h2>\n";
  HtmlTable t(out, {"channel", "role", "unit", "sensor", "sensitivity", "polarity", "samples",
                    "on a rail"});
  for (const auto& c : run.channels) {
    const auto saturated = std::count_if(
        c.raw.begin(), c.raw.end(), [&](std::uint32_t raw) { return c.scaling.isSaturated(raw); });
    t.row({c.name, c.role, c.unit, c.sensorSerial.empty() ? "—" : c.sensorSerial,
           sensitivityText(c), c.scaling.invert ? "inverted" : "normal", std::to_string(c.size()),
           c.raw.empty() ? "—" : std::to_string(saturated)},
          saturated > 0 ? "anomaly" : "", {"", "", "", "", "num", "", "num", "num"});
  }
}

constexpr const char* kStyle = R"css(
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;font-size:10pt;color:#111;
 max-width:190mm;margin:8mm auto;padding:0 4mm;line-height:1.3}
h1{font-size:16pt;margin:0 0 1mm}
h2{font-size:12pt;margin:6mm 0 2mm;border-bottom:1px solid #999;page-break-after:avoid}
p.meta{margin:0;color:#333}
table{border-collapse:collapse;width:100%;margin:1mm 0 3mm}
th,td{border:1px solid #bbb;padding:1px 4px;text-align:left;vertical-align:top}
th{background:#eee}
td.num{text-align:right;font-variant-numeric:tabular-nums}
tr{page-break-inside:avoid}
td.state-pass{color:#1b5e20}
td.state-warn{background:#fff3cd;font-weight:bold}
td.state-fail{background:#f8d7da;font-weight:bold}
td.grade-poor{background:#f8d7da}
td.grade-fair{background:#fff3cd}
tr.anomaly td{background:#f8d7da;font-weight:bold}
.problems{border:2px solid #c0392b;background:#fdecea;padding:1mm 3mm;margin:2mm 0}
.problems ul{margin:1mm 0}
figure{margin:2mm 0 4mm;page-break-inside:avoid}
figcaption{font-size:9pt;color:#333;text-align:center}
svg{width:100%;height:auto;display:block}
footer{margin-top:6mm;font-size:8pt;color:#555;border-top:1px solid #bbb}
@page{size:A4;margin:12mm}
@media print{body{max-width:none;margin:0;padding:0}h2.plots{page-break-before:always}}
)css";

}  // namespace

double niceTickStep(double span, int maxIntervals) {
  if (!(span > 0) || !std::isfinite(span) || maxIntervals < 1)
    return 1;
  const double raw = span / maxIntervals;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    // A relative slack so that a span of exactly maxIntervals steps takes that step.
    if (m * magnitude >= raw * (1 - 1e-12))
      return m * magnitude;
  }
  return 10 * magnitude;
}

std::vector<std::size_t> plotDecimation(const std::vector<double>& values, std::size_t first,
                                        std::size_t last, std::size_t maxPoints) {
  last = std::min(last, values.size());
  std::vector<std::size_t> out;
  if (first >= last)
    return out;
  const std::size_t n = last - first;
  if (n <= maxPoints) {
    for (std::size_t i = first; i < last; ++i) {
      if (std::isfinite(values[i]))
        out.push_back(i);
    }
    return out;
  }
  const std::size_t buckets = std::max<std::size_t>(1, maxPoints / 2);
  out.reserve(2 * buckets);
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t from = first + b * n / buckets;
    const std::size_t to = first + (b + 1) * n / buckets;
    std::optional<std::size_t> lo, hi;
    for (std::size_t i = from; i < to; ++i) {
      if (!std::isfinite(values[i]))
        continue;
      if (!lo || values[i] < values[*lo])
        lo = i;
      if (!hi || values[i] > values[*hi])
        hi = i;
    }
    if (!lo)
      continue;
    out.push_back(std::min(*lo, *hi));
    if (*lo != *hi)
      out.push_back(std::max(*lo, *hi));
  }
  return out;
}

void writeReport(const db::RunRecord& run, const ShotProducts& products, const std::string& path) {
  const analysis::ShotAnalysis* a = products.analysis ? &*products.analysis : nullptr;
  const analysis::Prediction* p = products.prediction ? &*products.prediction : nullptr;
  std::ostringstream out;
  const std::string bag = [&] {
    const json* id = at(run.header.setup, "/bag/id");
    return id && id->is_string() ? id->get<std::string>() : std::string();
  }();
  const std::string title = "ATS shot report: run " + std::to_string(run.id) +
                            (bag.empty() ? "" : ", " + bag) +
                            (run.header.startedUtc.empty() ? "" : ", " + run.header.startedUtc);
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
      << esc(title) << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n";
  out << "<header><h1>ATS shot report: run " << run.id << "</h1>\n<p class=\"meta\">"
      << esc(bag.empty() ? "bag not named" : bag) << " · status " << esc(db::toString(run.status))
      << " · started " << esc(run.header.startedUtc.empty() ? "—" : run.header.startedUtc)
      << " · ended " << esc(run.endedUtc.empty() ? "—" : run.endedUtc) << "</p>\n<p class=\"meta\">"
      << "run " << esc(run.header.uuid.empty() ? "(no UUID)" : run.header.uuid)
      << "</p></header>\n";

  summarySection(out, run, products);
  setupSection(out, run);
  checklistSection(out, run.checklist);

  out << "<h2 class=\"plots\">Plots</h2>\n";
  const std::vector<Plot> plots = a ? analysedPlots(*a, p) : recordedPlots(run);
  if (plots.empty())
    out << "<p>The run holds no samples to plot.</p>\n";
  for (const Plot& plot : plots)
    writePlot(out, plot);

  if (a)
    metricsSection(out, *a, p);
  ratingsSection(out, p, products.problems);
  eventsSection(out, run, a ? std::optional<std::size_t>(a->t0.scan) : std::nullopt);
  countersSection(out, run);
  channelsSection(out, run);
  out << "<footer>Written " << esc(db::utcNow()) << " by ATS Control (" << esc(kAnalysisProducer)
      << ", " << esc(kModelVersion)
      << "). The raw counts are the record; everything shown here is recomputed from them, "
         "their scaling and the setup.</footer>\n</body>\n</html>\n";

  db::AtomicFile file(path);
  file.stream() << out.str();
  file.commit();
}

}  // namespace ats::rig
