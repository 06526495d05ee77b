#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "db/run_record.h"
#include "rig/shot_products.h"

/// The run report's content, independent of the format: what the HTML report (rig::writeReport)
/// and the printable PDF (gui::paintRunReport) both render, built once from the record and its
/// products, in the lab's units with SI beside them (ARCHITECTURE.md §4). A renderer decides
/// only how a block looks, never what it says.
namespace ats::rig {

/// A section's title. `startsPage`: the plots start a new page when printed.
struct ReportHeading {
  std::string text;
  bool startsPage = false;
};

/// A paragraph of running text; a footnote is set small and grey (the report's provenance).
struct ReportParagraph {
  std::string text;
  bool footnote = false;
};

/// Why a product is missing, in a red box under its `title` ("Problems").
struct ReportProblems {
  std::string title;
  std::vector<std::string> items;
};

/// How a cell stands out: a checklist state, or an ISO 18571 grade (fair: Warn, poor: Fail).
enum class ReportTone { Plain, Pass, Warn, Fail };

struct ReportCell {
  std::string text;
  ReportTone tone = ReportTone::Plain;
  bool numeric = false;  ///< right-aligned
};

/// A row; `anomaly`: it counts something gone wrong (ARCHITECTURE.md §5.5), shown in red.
struct ReportRow {
  std::vector<ReportCell> cells;
  bool anomaly = false;
};

/// A table; without `header` it is a key/value table.
struct ReportTable {
  std::vector<std::string> header;
  std::vector<ReportRow> rows;
};

/// One curve: the measurement solid, the model (`dashed`) dashed, in the same colour.
struct ReportSeries {
  std::string name;
  std::string colour;  ///< "#rrggbb"
  bool dashed = false;
  std::vector<double> x;  ///< ascending
  std::vector<double> y;
};

/// A plot of curves against a common x, shown over [xMin, xMax], `title` its caption.
struct ReportFigure {
  std::string title;
  std::string xLabel;
  std::string yLabel;
  double xMin = 0, xMax = 1;
  std::vector<ReportSeries> series;
};

using ReportBlock =
    std::variant<ReportHeading, ReportParagraph, ReportProblems, ReportTable, ReportFigure>;

struct ReportDocument {
  std::string title;                  ///< "ATS shot report: run 7"
  std::string name;                   ///< reportTitle(): the file's title, a print job's name
  std::vector<std::string> subtitle;  ///< bag, status, start and end; the run's UUID
  std::vector<ReportBlock> blocks;
};

/// The whole report of `run` with its `products` (computeProducts): result and problems, setup,
/// checklist, plots (P1/P2 with the model, acceleration, velocity with the model; the channels
/// as recorded when there is no analysis), metrics, ISO 18571 ratings, events, counters,
/// channels, and a footnote naming when and by what it was written.
ReportDocument reportContent(const db::RunRecord& run, const ShotProducts& products);

/// "ATS shot report: run 7, Bag A #1042, 2026-12-12T09:41:07.123Z".
std::string reportTitle(const db::RunRecord& run);

/// The counters that count something gone wrong (ARCHITECTURE.md §5.5): overruns, saturated
/// samples, chunks not journaled, read errors, live-view frames dropped.
bool isAnomalyCounter(const std::string& name);

// --- figure geometry, shared by the renderers (pure; tested headless) ----------------------

/// An axis from lo to hi with ticks every `step` (niceTickStep), labelled with `decimals`.
struct ReportAxis {
  double lo = 0, hi = 1, step = 1;
  int decimals = 0;
  std::vector<double> ticks;
};

/// The axis over [lo, hi] in at most `maxIntervals` 1-2-5 steps, widened out to whole ticks
/// when `roundOut`. An empty range is widened about its value (±1 about 0).
ReportAxis reportAxis(double lo, double hi, int maxIntervals, bool roundOut);

/// The points of each series a figure draws: inside [xMin, xMax], at most 1500 a series
/// (plotDecimation, keeping every peak), all finite.
std::vector<std::vector<std::size_t>> drawnPoints(const ReportFigure& figure);

/// A figure's plotting area in the renderer's units (y down) with its axes: x over
/// [xMin, xMax] in at most 10 intervals; y over what is drawn, 0 included (every quantity here
/// rests at 0) and 4 % headroom above for the legend, in at most 6 intervals rounded out.
struct FigureFrame {
  double left = 0, top = 0, width = 1, height = 1;
  ReportAxis x, y;
  double sx(double value) const { return left + (value - x.lo) / (x.hi - x.lo) * width; }
  double sy(double value) const { return top + (y.hi - value) / (y.hi - y.lo) * height; }
};
FigureFrame figureFrame(const ReportFigure& figure,
                        const std::vector<std::vector<std::size_t>>& drawn, double left, double top,
                        double width, double height);

/// The top left of a `width` × `height` legend `inset` inside the frame, in the corner that
/// hides the fewest drawn points (top right, bottom right, top left, bottom left on a tie).
std::pair<double, double> legendCorner(const ReportFigure& figure,
                                       const std::vector<std::vector<std::size_t>>& drawn,
                                       const FigureFrame& frame, double width, double height,
                                       double inset);

}  // namespace ats::rig
