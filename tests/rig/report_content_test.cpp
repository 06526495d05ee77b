// The report's content (rig/report_content.h), independent of its format: the metrics in the
// lab's units with SI beside them as the analysis computes them, anomaly rows only for non-zero
// anomaly counters, the three figures of an analysed shot (the model dashed), and the figure
// geometry the renderers share: 1-2-5 axes rounded out to ticks and the legend's corner.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <variant>

#include <gtest/gtest.h>

#include "model/units.h"
#include "rig/report_content.h"
#include "rig/shot_products.h"
#include "tests/support/cases.h"
#include "tests/support/simulated_run.h"

namespace ats::rig {
namespace {

const db::RunRecord& contentRun() {
  static const db::RunRecord run = [] {
    db::RunRecord r = test::simulatedRun(4);
    r.id = 21;
    r.counters = {{"overruns", 2}, {"read_errors", 0}, {"saturated.P1", 0}, {"scans", 3000}};
    return r;
  }();
  return run;
}

const ShotProducts& contentProducts() {
  static const ShotProducts products =
      computeProducts(contentRun(), test::shippedCase("bag_a_ats.case.json"));
  return products;
}

/// The first block of type T after the heading `heading`; a test failure if there is none.
template <typename T>
const T* blockAfter(const ReportDocument& doc, const std::string& heading) {
  bool seen = false;
  for (const ReportBlock& block : doc.blocks) {
    if (const auto* h = std::get_if<ReportHeading>(&block))
      seen = h->text == heading;
    else if (const auto* b = std::get_if<T>(&block); seen && b)
      return b;
  }
  ADD_FAILURE() << "no such block under the heading " << heading;
  return nullptr;
}

/// The row of `table` whose first cell is `key`; a test failure if there is none.
const ReportRow* rowOf(const ReportTable& table, const std::string& key) {
  for (const ReportRow& r : table.rows)
    if (!r.cells.empty() && r.cells.front().text == key)
      return &r;
  ADD_FAILURE() << "no row " << key;
  return nullptr;
}

TEST(ReportContent, ThePeakVelocityIsTheAnalysisInFeetPerSecondWithMetresPerSecond) {
  // The analysis again, apart from computeProducts: the report shows what it computes.
  const analysis::ShotAnalysis a = analysis::analyzeShot(shotDataOf(contentRun()));
  const double v = a.metrics.peakTargetVelocityMS;
  ASSERT_GT(v, 1.0) << "the simulated shot moves the target";
  char expected[96];
  std::snprintf(expected, sizeof expected, "%.2f ft/s (%.3f m/s)", v / units::kMetrePerFoot, v);

  const ReportDocument doc = reportContent(contentRun(), contentProducts());
  const ReportTable* metrics = blockAfter<ReportTable>(doc, "Metrics");
  ASSERT_NE(metrics, nullptr);
  EXPECT_EQ(metrics->header, (std::vector<std::string>{"metric", "value", "note"}));
  const ReportRow* peak = rowOf(*metrics, "peak target velocity");
  ASSERT_NE(peak, nullptr);
  ASSERT_GE(peak->cells.size(), 2u);
  EXPECT_EQ(peak->cells[1].text, expected);

  const ReportTable* result = blockAfter<ReportTable>(doc, "Result");
  ASSERT_NE(result, nullptr);
  const ReportRow* measured = rowOf(*result, "peak target velocity, measured");
  ASSERT_NE(measured, nullptr);
  EXPECT_EQ(measured->cells.at(1).text, expected);
}

TEST(ReportContent, OnlyANonZeroAnomalyCounterIsAnAnomalyRow) {
  const ReportDocument doc = reportContent(contentRun(), contentProducts());
  const ReportTable* counters = blockAfter<ReportTable>(doc, "Counters");
  ASSERT_NE(counters, nullptr);
  ASSERT_EQ(counters->rows.size(), 4u);
  const auto anomaly = [&](const std::string& name) {
    const ReportRow* r = rowOf(*counters, name);
    return r && r->anomaly;
  };
  EXPECT_TRUE(anomaly("overruns")) << "2 overruns";
  EXPECT_FALSE(anomaly("read_errors")) << "an anomaly counter at 0";
  EXPECT_FALSE(anomaly("saturated.P1")) << "an anomaly counter at 0";
  EXPECT_FALSE(anomaly("scans")) << "not an anomaly counter";
  EXPECT_EQ(rowOf(*counters, "overruns")->cells.at(1).text, "2");
  EXPECT_TRUE(rowOf(*counters, "overruns")->cells.at(1).numeric);

  EXPECT_TRUE(isAnomalyCounter("saturated.ACC"));
  EXPECT_TRUE(isAnomalyCounter("chunks_not_journaled"));
  EXPECT_TRUE(isAnomalyCounter("live_view_dropped"));
  EXPECT_FALSE(isAnomalyCounter("chunks_journaled"));
  EXPECT_FALSE(isAnomalyCounter("reads"));
}

TEST(ReportContent, AnAnalysedShotHasThreeFiguresWithTheModelDashed) {
  ASSERT_TRUE(contentProducts().prediction.has_value());
  const ReportDocument doc = reportContent(contentRun(), contentProducts());
  EXPECT_EQ(doc.title, "ATS shot report: run 21");
  EXPECT_EQ(doc.name, reportTitle(contentRun()));
  std::vector<const ReportFigure*> figures;
  for (const ReportBlock& block : doc.blocks)
    if (const auto* f = std::get_if<ReportFigure>(&block))
      figures.push_back(f);
  ASSERT_EQ(figures.size(), 3u);
  EXPECT_EQ(figures[0]->yLabel, "pressure (psig)");
  EXPECT_EQ(figures[1]->yLabel, "acceleration (g)");
  EXPECT_EQ(figures[2]->yLabel, "velocity (ft/s)");
  std::size_t models = 0;
  for (const ReportFigure* f : figures) {
    EXPECT_EQ(f->xLabel, "time from T0 (ms)");
    for (const ReportSeries& s : f->series) {
      EXPECT_EQ(s.dashed, s.name.find("model") != std::string::npos) << s.name;
      EXPECT_EQ(s.x.size(), s.y.size()) << s.name;
      EXPECT_TRUE(std::is_sorted(s.x.begin(), s.x.end())) << s.name;
      models += s.dashed ? 1 : 0;
    }
  }
  EXPECT_EQ(models, 3u) << "P1, P2 and the velocity of the model";
  // The measured peak velocity in ft/s is the velocity curve's maximum.
  const ReportSeries& v = figures[2]->series.front();
  EXPECT_NEAR(*std::max_element(v.y.begin(), v.y.end()),
              units::mPerSToFtPerS(contentProducts().analysis->metrics.peakTargetVelocityMS), 1e-9);
}

TEST(ReportFigureGeometry, AxesTakeOneTwoFiveStepsRoundedOutToTicks) {
  const ReportAxis a = reportAxis(0, 10, 5, true);
  EXPECT_DOUBLE_EQ(a.step, 2);
  EXPECT_EQ(a.ticks, (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(a.decimals, 0);

  const ReportAxis b = reportAxis(0.03, 0.97, 10, true);
  EXPECT_DOUBLE_EQ(b.step, 0.1);
  EXPECT_DOUBLE_EQ(b.lo, 0);
  EXPECT_DOUBLE_EQ(b.hi, 1);
  EXPECT_EQ(b.ticks.size(), 11u);
  EXPECT_EQ(b.decimals, 1);

  const ReportAxis c = reportAxis(-20, 200, 10, false);  // a time axis: not rounded out
  EXPECT_DOUBLE_EQ(c.lo, -20);
  EXPECT_DOUBLE_EQ(c.hi, 200);
  EXPECT_DOUBLE_EQ(c.step, 50);
  EXPECT_EQ(c.ticks, (std::vector<double>{0, 50, 100, 150, 200}));

  const ReportAxis flat = reportAxis(3, 3, 6, true);  // a constant: widened about its value
  EXPECT_LT(flat.lo, 3);
  EXPECT_GT(flat.hi, 3);

  // No usable range (values near the largest double overflow the padding; NaN): a unit axis,
  // a few ticks, never a loop over 1e308 / step.
  for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{
           {-1.7e308, 1.7e308}, {std::nan(""), 1.0}, {0.0, INFINITY}}) {
    const ReportAxis odd = reportAxis(lo, hi, 6, true);
    EXPECT_TRUE(std::isfinite(odd.lo) && std::isfinite(odd.hi)) << lo << " " << hi;
    EXPECT_LE(odd.ticks.size(), 12u) << lo << " " << hi;
  }
}

TEST(ReportFigureGeometry, TheLegendTakesTheCornerThatHidesNoPoint) {
  // y = x from 0 to 10: the curve runs from the bottom left corner to the top right one, so the
  // first corner tried that it leaves free is the bottom right.
  ReportFigure figure{"line", "x", "y", 0, 10, {{"y = x", "#000000", false, {}, {}}}};
  for (int i = 0; i <= 100; ++i) {
    figure.series[0].x.push_back(0.1 * i);
    figure.series[0].y.push_back(0.1 * i);
  }
  const auto drawn = drawnPoints(figure);
  ASSERT_EQ(drawn.at(0).size(), 101u);
  const FigureFrame f = figureFrame(figure, drawn, 0, 0, 100, 100);
  EXPECT_DOUBLE_EQ(f.y.lo, 0);
  EXPECT_DOUBLE_EQ(f.y.hi, 12) << "10 with 4 % headroom, rounded out to a tick of 2";
  EXPECT_DOUBLE_EQ(f.sx(10), 100);
  EXPECT_DOUBLE_EQ(f.sy(0), 100);
  const auto [x, y] = legendCorner(figure, drawn, f, 20, 20, 2);
  EXPECT_DOUBLE_EQ(x, 78);
  EXPECT_DOUBLE_EQ(y, 78);

  // Falling instead: the top right corner is free and is tried first.
  std::reverse(figure.series[0].y.begin(), figure.series[0].y.end());
  const auto [x2, y2] = legendCorner(figure, drawn, f, 20, 20, 2);
  EXPECT_DOUBLE_EQ(x2, 78);
  EXPECT_DOUBLE_EQ(y2, 2);
}

}  // namespace
}  // namespace ats::rig
