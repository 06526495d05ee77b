// The run's report as one self-contained HTML file (inline SVG plots, no scripts, no external
// files) that prints on A4: the content of rig::reportContent (report_content.h), rendered.
#include <cstdio>
#include <sstream>
#include <string_view>

#include "db/atomic_output.h"
#include "rig/report_content.h"
#include "rig/shot_products.h"
#include "rig/shot_setup.h"

namespace ats::rig {
namespace {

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

/// A coordinate of the SVG, to 0.1 px.
std::string px(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f", v);
  return buffer;
}

/// The report's own class names of a cell (never user text): right-aligned numbers, the tone.
std::string cellClass(const ReportCell& cell) {
  std::string cls = cell.numeric ? "num" : "";
  const char* tone = cell.tone == ReportTone::Pass   ? "state-pass"
                     : cell.tone == ReportTone::Warn ? "state-warn"
                     : cell.tone == ReportTone::Fail ? "state-fail"
                                                     : "";
  if (*tone)
    cls += (cls.empty() ? "" : " ") + std::string(tone);
  return cls;
}

// --- blocks --------------------------------------------------------------------------------

void render(std::ostringstream& out, const ReportHeading& h) {
  out << (h.startsPage ? "<h2 class=\"new-page\">" : "<h2>") << esc(h.text) << "</h2>\n";
}

void render(std::ostringstream& out, const ReportParagraph& p) {
  out << (p.footnote ? "<footer>" : "<p>") << esc(p.text)
      << (p.footnote ? "</footer>\n" : "</p>\n");
}

void render(std::ostringstream& out, const ReportProblems& p) {
  out << "<div class=\"problems\"><strong>" << esc(p.title) << "</strong><ul>";
  for (const auto& item : p.items)
    out << "<li>" << esc(item) << "</li>";
  out << "</ul></div>\n";
}

void render(std::ostringstream& out, const ReportTable& t) {
  out << "<table>";
  if (!t.header.empty()) {
    out << "<thead><tr>";
    for (const auto& h : t.header)
      out << "<th>" << esc(h) << "</th>";
    out << "</tr></thead>";
  }
  out << "<tbody>\n";
  for (const ReportRow& r : t.rows) {
    out << (r.anomaly ? "<tr class=\"anomaly\">" : "<tr>");
    for (const ReportCell& cell : r.cells) {
      const std::string cls = cellClass(cell);
      out << (cls.empty() ? "<td>" : "<td class=\"" + cls + "\">") << esc(cell.text) << "</td>";
    }
    out << "</tr>\n";
  }
  out << "</tbody></table>\n";
}

/// The grid, the 0 lines (the x one is T0), the frame, the tick labels and the axis labels.
void svgAxes(std::ostringstream& out, const ReportFigure& figure, const FigureFrame& f) {
  const double right = f.left + f.width, bottom = f.top + f.height;
  const auto vertical = [&](double x) {
    return "<line x1=\"" + px(x) + "\" y1=\"" + px(f.top) + "\" x2=\"" + px(x) + "\" y2=\"" +
           px(bottom) + "\"";
  };
  const auto horizontal = [&](double y) {
    return "<line x1=\"" + px(f.left) + "\" y1=\"" + px(y) + "\" x2=\"" + px(right) + "\" y2=\"" +
           px(y) + "\"";
  };
  out << "<g stroke=\"#e3e3e3\" stroke-width=\"1\">";
  for (const double t : f.x.ticks)
    out << vertical(f.sx(t)) << "/>";
  for (const double t : f.y.ticks)
    out << horizontal(f.sy(t)) << "/>";
  out << "</g>\n";
  if (f.y.lo < 0 && f.y.hi > 0)
    out << horizontal(f.sy(0)) << " stroke=\"#888\"/>\n";
  if (f.x.lo < 0 && f.x.hi > 0)
    out << vertical(f.sx(0)) << " stroke=\"#888\" stroke-dasharray=\"2 3\"/>\n";
  out << "<rect x=\"" << px(f.left) << "\" y=\"" << px(f.top) << "\" width=\"" << px(f.width)
      << "\" height=\"" << px(f.height) << "\" fill=\"none\" stroke=\"#333\"/>\n";
  out << "<g fill=\"#222\" text-anchor=\"middle\">";
  for (const double t : f.x.ticks)
    out << "<text x=\"" << px(f.sx(t)) << "\" y=\"" << px(bottom + 14) << "\">"
        << fixedText(t, f.x.decimals) << "</text>";
  out << "</g>\n<g fill=\"#222\" text-anchor=\"end\">";
  for (const double t : f.y.ticks)
    out << "<text x=\"" << px(f.left - 5) << "\" y=\"" << px(f.sy(t) + 4) << "\">"
        << fixedText(t, f.y.decimals) << "</text>";
  out << "</g>\n";
  out << "<text x=\"" << px(f.left + f.width / 2) << "\" y=\"" << px(bottom + 36)
      << "\" text-anchor=\"middle\">" << esc(figure.xLabel) << "</text>\n";
  out << "<text transform=\"translate(14 " << px(f.top + f.height / 2)
      << ") rotate(-90)\" text-anchor=\"middle\">" << esc(figure.yLabel) << "</text>\n";
}

std::string strokeOf(const ReportSeries& s, double width) {
  return "stroke=\"" + s.colour + "\" stroke-width=\"" + px(width) + "\"" +
         (s.dashed ? " stroke-dasharray=\"6 3\"" : "");
}

/// One polyline a series (plotDecimation draws finite points only).
void svgCurves(std::ostringstream& out, const ReportFigure& figure, const FigureFrame& f,
               const std::vector<std::vector<std::size_t>>& drawn) {
  for (std::size_t k = 0; k < figure.series.size(); ++k) {
    const ReportSeries& s = figure.series[k];
    std::string points;
    for (const std::size_t i : drawn[k])
      points += (points.empty() ? "" : " ") + px(f.sx(s.x[i])) + "," + px(f.sy(s.y[i]));
    if (!points.empty())
      out << "<polyline fill=\"none\" " << strokeOf(s, 1.3) << " points=\"" << points << "\"/>\n";
  }
}

void svgLegend(std::ostringstream& out, const ReportFigure& figure, const FigureFrame& f,
               const std::vector<std::vector<std::size_t>>& drawn) {
  const double w = 150, rowH = 15;
  const double h = rowH * static_cast<double>(figure.series.size()) + 6;
  const auto [lx, ly] = legendCorner(figure, drawn, f, w, h, 6);
  out << "<g><rect x=\"" << px(lx) << "\" y=\"" << px(ly) << "\" width=\"" << px(w)
      << "\" height=\"" << px(h) << "\" fill=\"#fff\" fill-opacity=\"0.85\" stroke=\"#bbb\"/>";
  for (std::size_t k = 0; k < figure.series.size(); ++k) {
    const ReportSeries& s = figure.series[k];
    const double y = ly + 3 + rowH * (static_cast<double>(k) + 0.5);
    out << "<line x1=\"" << px(lx + 6) << "\" y1=\"" << px(y) << "\" x2=\"" << px(lx + 30)
        << "\" y2=\"" << px(y) << "\" " << strokeOf(s, 1.6) << "/><text x=\"" << px(lx + 36)
        << "\" y=\"" << px(y + 4) << "\">" << esc(s.name) << "</text>";
  }
  out << "</g>\n";
}

/// A 720 × 270 SVG: 62 px of y labels on the left, 44 px of x labels below.
void render(std::ostringstream& out, const ReportFigure& figure) {
  constexpr double kWidth = 720, kHeight = 270;
  const auto drawn = drawnPoints(figure);
  const FigureFrame f = figureFrame(figure, drawn, 62, 12, kWidth - 62 - 14, kHeight - 12 - 44);
  out << "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << kWidth << ' '
      << kHeight << "\" role=\"img\" font-family=\"sans-serif\" font-size=\"11\">\n";
  out << "<title>" << esc(figure.title) << "</title>\n";
  svgAxes(out, figure, f);
  svgCurves(out, figure, f, drawn);
  svgLegend(out, figure, f, drawn);
  out << "</svg><figcaption>" << esc(figure.title) << "</figcaption></figure>\n";
}

constexpr const char* kStyle = R"css(
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;font-size:10pt;color:#111;
 max-width:190mm;margin:8mm auto;padding:0 4mm;line-height:1.3}
h1{font-size:16pt;margin:0 0 1mm}
h2{font-size:12pt;margin:6mm 0 2mm;border-bottom:1px solid #999;page-break-after:avoid}
p.meta{margin:0;color:#333}
table{border-collapse:collapse;width:100%;margin:1mm 0 3mm}
td,th,p,li{overflow-wrap:anywhere}
th,td{border:1px solid #bbb;padding:1px 4px;text-align:left;vertical-align:top}
th{background:#eee}
td.num{text-align:right;font-variant-numeric:tabular-nums}
tr{page-break-inside:avoid}
td.state-pass{color:#1b5e20}
td.state-warn{background:#fff3cd;font-weight:bold}
td.state-fail{background:#f8d7da;font-weight:bold}
tr.anomaly td{background:#f8d7da;color:#c0392b;font-weight:bold}
.problems{border:2px solid #c0392b;background:#fdecea;padding:1mm 3mm;margin:2mm 0}
.problems ul{margin:1mm 0}
figure{margin:2mm 0 4mm;page-break-inside:avoid}
figcaption{font-size:9pt;color:#333;text-align:center}
svg{width:100%;height:auto;display:block}
footer{margin-top:6mm;font-size:8pt;color:#555;border-top:1px solid #bbb}
@page{size:A4;margin:12mm}
@media print{body{max-width:none;margin:0;padding:0}h2.new-page{page-break-before:always}}
)css";

}  // namespace

void writeReport(const db::RunRecord& run, const ShotProducts& products, const std::string& path) {
  const ReportDocument doc = reportContent(run, products);
  std::ostringstream out;
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
      << esc(doc.name) << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n";
  out << "<header><h1>" << esc(doc.title) << "</h1>\n";
  for (const auto& line : doc.subtitle)
    out << "<p class=\"meta\">" << esc(line) << "</p>\n";
  out << "</header>\n";
  for (const ReportBlock& block : doc.blocks)
    std::visit([&](const auto& b) { render(out, b); }, block);
  out << "</body>\n</html>\n";

  db::AtomicFile file(path);
  file.stream() << out.str();
  file.commit();
}

}  // namespace ats::rig
