#include "gui/model_bench.h"

#include <cmath>

#include <gtest/gtest.h>
#include <qwt_plot_barchart.h>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QTableWidget>

#include "gui/plot.h"
#include "model/case_file.h"
#include "model/simulation.h"
#include "model/units.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"

namespace ats::gui {
namespace {

const QString kSweepCurve = "peak target velocity (ft/s)";

template <typename T>
T* child(ModelBench& bench, const char* name) {
  T* widget = bench.findChild<T*>(name);
  EXPECT_NE(widget, nullptr) << name;
  return widget;
}

/// The value in the summary row whose label starts with `label`.
QString summaryValue(ModelBench& bench, const QString& label) {
  auto* table = child<QTableWidget>(bench, "summary");
  for (int row = 0; row < table->rowCount(); ++row)
    if (table->item(row, 0) && table->item(row, 0)->text().startsWith(label))
      return table->item(row, 1)->text();
  return {};
}

bool idle(ModelBench& bench) {
  return child<QPushButton>(bench, "sweep")->isEnabled() &&
         !child<QPushButton>(bench, "cancel")->isEnabled();
}

void startSweep(ModelBench& bench, const QString& key, const QString& from, const QString& to,
                int points) {
  child<QComboBox>(bench, "sweepKey")->setCurrentText(key);
  child<QLineEdit>(bench, "sweepFrom")->setText(from);
  child<QLineEdit>(bench, "sweepTo")->setText(to);
  child<QSpinBox>(bench, "sweepPoints")->setValue(points);
  child<QPushButton>(bench, "sweep")->click();
}

TEST(ModelBench, RunShowsThePaperPeakVelocityAndAClosedEnergyBudget) {
  test::guiApplication();
  const std::string path = test::configPath("bag_a_ats.case.json");
  ModelBench bench(path);
  EXPECT_FALSE(child<QPlainTextEdit>(bench, "caseText")->toPlainText().isEmpty());
  EXPECT_TRUE(child<QPushButton>(bench, "sweep")->isEnabled());
  child<QPushButton>(bench, "run")->click();

  const model::Summary expected = model::simulateSummary(model::loadCase(path));
  const double expectedFtS = units::mPerSToFtPerS(expected.peakTargetVelocityMS);
  EXPECT_NEAR(expectedFtS, 23.1, 0.5);
  bool ok = false;
  const double shownFtS = summaryValue(bench, "peak target velocity (ft/s)").toDouble(&ok);
  ASSERT_TRUE(ok);
  EXPECT_NEAR(shownFtS, expectedFtS, 0.005 + 1e-9);
  const double shownMS = summaryValue(bench, "peak target velocity (m/s)").toDouble(&ok);
  ASSERT_TRUE(ok);
  EXPECT_NEAR(shownMS, expected.peakTargetVelocityMS, 0.0005 + 1e-9);
  const double shownPsig = summaryValue(bench, "peak bag pressure (psig)").toDouble(&ok);
  ASSERT_TRUE(ok);
  EXPECT_NEAR(shownPsig, units::paToPsi(expected.peakBagPressureGaugePa), 0.005 + 1e-9);

  auto* curves = child<Plot>(bench, "curvesPlot");
  EXPECT_GE(curves->curveNames().size(), 2);
  EXPECT_FALSE(curves->curvePoints("P_bag (psig)").empty());
  EXPECT_FALSE(curves->curvePoints("target velocity (ft/s)").empty());

  auto* energy = child<QwtPlot>(bench, "energyPlot");
  const QwtPlotItemList bars = energy->itemList(QwtPlotItem::Rtti_PlotBarChart);
  ASSERT_EQ(bars.size(), 1);
  const auto* chart = dynamic_cast<const QwtPlotBarChart*>(bars.front());
  ASSERT_NE(chart, nullptr);
  ASSERT_EQ(chart->dataSize(), 5u);
  const double released = chart->sample(0).y();
  EXPECT_NEAR(released, expected.finalEnergy.released, 1e-6 * released);
  double parts = 0;
  for (size_t i = 1; i < 5; ++i)
    parts += chart->sample(i).y();
  EXPECT_LE(std::fabs(parts - released),
            (expected.finalEnergy.closureRelativeError + 1e-9) * released + 1e-9);
}

TEST(ModelBench, ATypoKeyIsNamedInTheMessageAndDisablesTheSweep) {
  test::guiApplication();
  ModelBench bench(test::configPath("bag_a_ats.case.json"));
  auto* text = child<QPlainTextEdit>(bench, "caseText");
  QString json = text->toPlainText();
  ASSERT_TRUE(json.contains("\"pressure_gauge_Pa\""));
  json.replace("\"pressure_gauge_Pa\"", "\"pressur_gauge_Pa\"");
  text->setPlainText(json);
  child<QPushButton>(bench, "run")->click();
  auto* message = child<QLabel>(bench, "message");
  EXPECT_TRUE(message->text().contains("reservoir.pressur_gauge_Pa"))
      << message->text().toStdString();
  EXPECT_TRUE(message->styleSheet().contains("red"));
  EXPECT_FALSE(child<QPushButton>(bench, "sweep")->isEnabled());
  EXPECT_EQ(child<QTableWidget>(bench, "summary")->rowCount(), 0);
}

TEST(ModelBench, SweepOfTheStandoffPlotsEachPoint) {
  test::guiApplication();
  const std::string path = test::configPath("bag_a_ats.case.json");
  ModelBench bench(path);
  startSweep(bench, "target.standoff_m", "0", "0.1", 5);
  ASSERT_TRUE(test::waitUntil([&] { return idle(bench); }));

  const std::vector<QPointF> points = child<Plot>(bench, "sweepPlot")->curvePoints(kSweepCurve);
  ASSERT_EQ(points.size(), 5u);
  EXPECT_EQ(child<QProgressBar>(bench, "progress")->value(), 100);
  const double unswept =
      units::mPerSToFtPerS(model::simulateSummary(model::loadCase(path)).peakTargetVelocityMS);
  EXPECT_DOUBLE_EQ(points[0].x(), 0.0);
  EXPECT_NEAR(points[0].y(), unswept, 1e-9 * unswept);
  bool allEqual = true;
  for (size_t i = 0; i < points.size(); ++i) {
    const double standoff = 0.1 * static_cast<double>(i) / 4;
    EXPECT_NEAR(points[i].x(), standoff, 1e-12);
    const double expected = units::mPerSToFtPerS(
        model::simulateSummary(
            model::loadCase(path, {"target.standoff_m=" + std::to_string(standoff)}))
            .peakTargetVelocityMS);
    EXPECT_NEAR(points[i].y(), expected, 1e-6 * expected) << "point " << i;
    if (i > 0 && points[i].y() != points[0].y())
      allEqual = false;
  }
  EXPECT_FALSE(allEqual);
}

TEST(ModelBench, AnOutOfRangeValueStopsTheSweepWithTheMessage) {
  test::guiApplication();
  ModelBench bench(test::configPath("bag_a_ats.case.json"));
  startSweep(bench, "target.standoff_m", "-1", "-0.5", 3);
  ASSERT_TRUE(test::waitUntil([&] { return idle(bench); }));
  const QString message = child<QLabel>(bench, "message")->text();
  EXPECT_TRUE(message.contains("target.standoff_m")) << message.toStdString();
  EXPECT_TRUE(child<Plot>(bench, "sweepPlot")->curvePoints(kSweepCurve).empty());

  startSweep(bench, "target.no_such_key_m", "0", "1", 3);
  ASSERT_TRUE(test::waitUntil([&] { return idle(bench); }));
  EXPECT_TRUE(child<QLabel>(bench, "message")->text().contains("target.no_such_key_m"));
}

TEST(ModelBench, CancelStopsBetweenPointsKeepingThoseDone) {
  test::guiApplication();
  ModelBench bench(test::configPath("bag_a_ats.case.json"));
  startSweep(bench, "target.standoff_m", "0", "0.1", 100);
  EXPECT_TRUE(child<QPushButton>(bench, "cancel")->isEnabled());
  EXPECT_FALSE(child<QPushButton>(bench, "sweep")->isEnabled());
  auto* plot = child<Plot>(bench, "sweepPlot");
  ASSERT_TRUE(test::waitUntil([&] { return !plot->curvePoints(kSweepCurve).empty(); }));
  child<QPushButton>(bench, "cancel")->click();
  ASSERT_TRUE(test::waitUntil([&] { return idle(bench); }));
  const size_t done = plot->curvePoints(kSweepCurve).size();
  EXPECT_GE(done, 1u);
  EXPECT_LT(done, 100u);
  EXPECT_LT(child<QProgressBar>(bench, "progress")->value(), 100);
}

}  // namespace
}  // namespace ats::gui
