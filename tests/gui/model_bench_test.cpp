#include "gui/model_bench.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include <gtest/gtest.h>
#include <qwt_plot_barchart.h>
#include <QCheckBox>
#include <QComboBox>
#include <QElapsedTimer>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QTableWidget>

#include "analysis/prediction.h"
#include "db/database.h"
#include "db/run_store.h"
#include "gui/display_units.h"
#include "gui/plot.h"
#include "model/case_file.h"
#include "model/simulation.h"
#include "model/units.h"
#include "rig/shot_products.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"
#include "tests/support/simulated_run.h"

namespace ats::gui {
namespace {

using nlohmann::json;

/// The sweep's curves, named with the display unit.
QString velocityCurve() {
  return "peak target velocity (" + DisplayUnits::instance().unit(Quantity::Velocity) + ")";
}
QString pressureCurve() {
  return "peak bag pressure P2 (" + DisplayUnits::instance().unit(Quantity::GaugePressure) + ")";
}

/// Switches the display units for a test and back to the lab's at its end, failed or not.
struct UnitsFor {
  explicit UnitsFor(UnitSystem system) { DisplayUnits::instance().setSystem(system); }
  ~UnitsFor() { DisplayUnits::instance().setSystem(UnitSystem::Lab); }
  UnitsFor(const UnitsFor&) = delete;
  UnitsFor& operator=(const UnitsFor&) = delete;
};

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
  const double shownPsig = summaryValue(bench, "peak bag pressure (psig)").toDouble(&ok);
  ASSERT_TRUE(ok);
  EXPECT_NEAR(shownPsig, units::paToPsi(expected.peakBagPressureGaugePa), 0.005 + 1e-9);
  {
    // The same run in SI: the summary is redrawn on DisplayUnits::changed.
    const UnitsFor si(UnitSystem::SI);
    const double shownMS =
        summaryValue(bench, "peak target velocity (" +
                                DisplayUnits::instance().unit(Quantity::Velocity) + ")")
            .toDouble(&ok);
    ASSERT_TRUE(ok);
    EXPECT_NEAR(shownMS, expected.peakTargetVelocityMS, 0.0005 + 1e-9);
    const double shownKPa =
        summaryValue(bench, "peak bag pressure (" +
                                DisplayUnits::instance().unit(Quantity::GaugePressure) + ")")
            .toDouble(&ok);
    ASSERT_TRUE(ok);
    EXPECT_NEAR(shownKPa, expected.peakBagPressureGaugePa / 1e3, 0.005 + 1e-9);
    EXPECT_TRUE(child<Plot>(bench, "curvesPlot")
                    ->curvePoints("target velocity (" +
                                  DisplayUnits::instance().unit(Quantity::Velocity) + ")")
                    .size() > 0);
  }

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
  QString caseJson = text->toPlainText();
  ASSERT_TRUE(caseJson.contains("\"pressure_gauge_Pa\""));
  caseJson.replace("\"pressure_gauge_Pa\"", "\"pressur_gauge_Pa\"");
  text->setPlainText(caseJson);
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

  const std::vector<QPointF> points = child<Plot>(bench, "sweepPlot")->curvePoints(velocityCurve());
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
  EXPECT_TRUE(child<Plot>(bench, "sweepPlot")->curvePoints(velocityCurve()).empty());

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
  ASSERT_TRUE(test::waitUntil([&] { return !plot->curvePoints(velocityCurve()).empty(); }));
  child<QPushButton>(bench, "cancel")->click();
  ASSERT_TRUE(test::waitUntil([&] { return idle(bench); }));
  const size_t done = plot->curvePoints(velocityCurve()).size();
  EXPECT_GE(done, 1u);
  EXPECT_LT(done, 100u);
  EXPECT_LT(child<QProgressBar>(bench, "progress")->value(), 100);
}

TEST(ModelBench, TheSweepPlotsThePeakBagPressureAndRedrawsInSi) {
  test::guiApplication();
  const std::string path = test::configPath("bag_a_ats.case.json");
  ModelBench bench(path);
  startSweep(bench, "target.standoff_m", "0", "0.1", 3);
  ASSERT_TRUE(test::waitUntil([&] { return idle(bench); }));

  auto* velocityPlot = child<Plot>(bench, "sweepPlot");
  auto* pressurePlot = child<Plot>(bench, "sweepPressurePlot");
  const std::vector<QPointF> labVelocity = velocityPlot->curvePoints(velocityCurve());
  const std::vector<QPointF> labPressure = pressurePlot->curvePoints(pressureCurve());
  ASSERT_EQ(labVelocity.size(), 3u);
  ASSERT_EQ(labPressure.size(), 3u);
  for (size_t i = 0; i < labPressure.size(); ++i) {
    const double standoff = 0.1 * static_cast<double>(i) / 2;
    EXPECT_NEAR(labPressure[i].x(), standoff, 1e-12);
    // A separate `model` run at that override: the same peak P2, in psig.
    const model::Summary alone = model::simulateSummary(
        model::loadCase(path, {"target.standoff_m=" + json(standoff).dump()}));
    const double expected = units::paToPsi(alone.peakBagPressureGaugePa);
    EXPECT_NEAR(labPressure[i].y(), expected, 1e-9 * expected) << "point " << i;
  }

  const UnitsFor si(UnitSystem::SI);
  const std::vector<QPointF> siVelocity = velocityPlot->curvePoints(velocityCurve());
  const std::vector<QPointF> siPressure = pressurePlot->curvePoints(pressureCurve());
  ASSERT_EQ(siVelocity.size(), 3u);
  ASSERT_EQ(siPressure.size(), 3u);
  EXPECT_TRUE(velocityPlot->curvePoints("peak target velocity (ft/s)").empty());
  const double perFtS = units::kMetrePerFoot;       // m/s per ft/s
  const double perPsi = units::psiToPa(1.0) / 1e3;  // kPa per psi
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(siVelocity[i].x(), labVelocity[i].x());  // the swept key stays in SI
    EXPECT_DOUBLE_EQ(siPressure[i].x(), labPressure[i].x());
    EXPECT_NEAR(siVelocity[i].y(), labVelocity[i].y() * perFtS, 1e-9 * siVelocity[i].y());
    EXPECT_NEAR(siPressure[i].y(), labPressure[i].y() * perPsi, 1e-9 * siPressure[i].y());
  }
}

// --- The fit to stored runs.

/// A database of three simulated shots (seeds 1–3), made once per test program (each is a
/// whole acquisition), and one whose P2 channel is flat (no T0 in the data; the analysis assumes
/// one from the fire scan). Removed at exit.
class FitRuns {
 public:
  static const FitRuns& instance() {
    static const FitRuns runs;
    return runs;
  }
  std::string path() const { return (dir_ / "runs.sqlite").string(); }
  std::vector<std::int64_t> ids;
  std::int64_t flat = 0;

  ~FitRuns() { std::filesystem::remove_all(dir_); }

 private:
  FitRuns()
      : dir_(std::filesystem::temp_directory_path() /
             ("ats_model_bench_fit_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    db::Database database = db::Database::open(path());
    db::RunStore store(database);
    for (std::uint64_t seed = 1; seed <= 3; ++seed)
      ids.push_back(store.insertRun(test::simulatedRun(seed)));
    db::RunRecord run = store.load(ids.front());
    run.header.uuid.clear();  // a new run
    for (db::ChannelRecord& channel : run.channels)
      if (channel.role == "bag_pressure")
        std::fill(channel.raw.begin(), channel.raw.end(), channel.raw.front());
    flat = store.insertRun(run);
  }
  std::filesystem::path dir_;
};

/// What `ats fit RUNS --params names` computes (cli/analyze_command.cpp runFit).
analysis::FitResult fitDirectly(const std::vector<std::int64_t>& ids, const std::string& names) {
  const model::Case base = model::loadCase(test::configPath("bag_a_ats.case.json"));
  db::Database database = db::Database::open(FitRuns::instance().path(), db::OpenMode::ReadOnly);
  db::RunStore store(database);
  std::vector<model::Case> deployments;
  std::vector<analysis::ShotAnalysis> shots;
  for (const std::int64_t id : ids) {
    const db::RunRecord run = store.load(id);
    shots.push_back(analysis::analyzeShot(rig::shotDataOf(run)));
    deployments.push_back(analysis::caseForShot(base, run.header.setup,
                                                shots.back().metrics.reservoirPressureAtT0Pa));
  }
  analysis::FitOptions options;
  options.parameters = analysis::fitParametersFrom(names, base);
  return analysis::fitShots(deployments, shots, options);
}

bool fitIdle(ModelBench& bench) {
  return child<QPushButton>(bench, "fit")->isEnabled() &&
         !child<QPushButton>(bench, "fitCancel")->isEnabled();
}

/// The row of the fit table whose first cell starts with `label` (-1 if none).
int fitRow(ModelBench& bench, const QString& label) {
  auto* table = child<QTableWidget>(bench, "fitTable");
  for (int row = 0; row < table->rowCount(); ++row)
    if (table->item(row, 0) && table->item(row, 0)->text().startsWith(label))
      return row;
  return -1;
}

QTableWidgetItem* fitCell(ModelBench& bench, const QString& label, int column) {
  const int row = fitRow(bench, label);
  EXPECT_GE(row, 0) << label.toStdString();
  return row < 0 ? nullptr : child<QTableWidget>(bench, "fitTable")->item(row, column);
}

/// Every cell of the fit table, row by row.
QStringList tableText(ModelBench& bench) {
  auto* table = child<QTableWidget>(bench, "fitTable");
  QStringList cells;
  for (int row = 0; row < table->rowCount(); ++row)
    for (int column = 0; column < table->columnCount(); ++column)
      cells << (table->item(row, column) ? table->item(row, column)->text() : QString());
  return cells;
}

/// Every cell's number (Qt::UserRole, invalid if none) of the fit table, row by row.
QVariantList tableValues(ModelBench& bench) {
  auto* table = child<QTableWidget>(bench, "fitTable");
  QVariantList values;
  for (int row = 0; row < table->rowCount(); ++row)
    for (int column = 0; column < table->columnCount(); ++column)
      values << (table->item(row, column) ? table->item(row, column)->data(Qt::UserRole)
                                          : QVariant());
  return values;
}

bool near(double a, double b) {
  return std::fabs(a - b) <= 1e-9 * std::max(std::fabs(a), std::fabs(b)) + 1e-12;
}

/// Fits with the default parameters to `ids`; returns the wall time in seconds.
double fitAndWait(ModelBench& bench, const std::vector<std::int64_t>& ids) {
  bench.setFitRuns(FitRuns::instance().path(), ids);
  QElapsedTimer timer;
  timer.start();
  child<QPushButton>(bench, "fit")->click();
  EXPECT_TRUE(child<QPushButton>(bench, "fitCancel")->isEnabled());
  EXPECT_TRUE(test::waitUntil([&] { return fitIdle(bench); }, std::chrono::minutes(5)));
  return static_cast<double>(timer.elapsed()) / 1e3;
}

TEST(ModelBench, TheFitComputesWhatTheLibraryComputesAndShowsBeforeAndAfter) {
  test::guiApplication();
  const FitRuns& runs = FitRuns::instance();
  ModelBench bench(test::configPath("bag_a_ats.case.json"));
  EXPECT_TRUE(child<QCheckBox>(bench, "fitParam_xi")->isChecked());
  EXPECT_TRUE(child<QCheckBox>(bench, "fitParam_cd")->isChecked());
  for (const char* name : {"fitParam_theta", "fitParam_a0", "fitParam_leak", "fitParam_x0"})
    EXPECT_FALSE(child<QCheckBox>(bench, name)->isChecked()) << name;
  EXPECT_FALSE(child<QPushButton>(bench, "fitApply")->isEnabled());

  const double seconds = fitAndWait(bench, runs.ids);
  std::cout << "GUI fit of xi, cd to 3 runs: " << seconds << " s (click to results)\n";
  EXPECT_EQ(child<QLineEdit>(bench, "fitDatabase")->text().toStdString(), runs.path());
  EXPECT_EQ(child<QLineEdit>(bench, "fitRuns")->text(),
            QString("%1, %2, %3").arg(runs.ids[0]).arg(runs.ids[1]).arg(runs.ids[2]));
  const QString message = child<QLabel>(bench, "fitMessage")->text();
  EXPECT_TRUE(message.startsWith("fit done")) << message.toStdString();
  EXPECT_TRUE(
      child<QPlainTextEdit>(bench, "fitProgress")->toPlainText().startsWith("iteration 0: cost"));

  const analysis::FitResult direct = fitDirectly(runs.ids, "xi,cd");
  ASSERT_EQ(direct.keys.size(), 2u);
  EXPECT_LE(direct.costAfter, direct.costBefore);
  for (std::size_t j = 0; j < direct.keys.size(); ++j) {
    const QString label = QString::fromStdString(j == 0 ? "xi (" : "cd (");
    QTableWidgetItem* before = fitCell(bench, label, 1);
    QTableWidgetItem* after = fitCell(bench, label, 2);
    ASSERT_TRUE(before && after);
    EXPECT_TRUE(near(after->data(Qt::UserRole).toDouble(), direct.values[j]))
        << direct.keys[j] << ": " << after->data(Qt::UserRole).toDouble() << " vs "
        << direct.values[j];
    EXPECT_DOUBLE_EQ(before->data(Qt::UserRole).toDouble(), direct.parameters[j].initial);
    EXPECT_TRUE(after->text().startsWith(QString::number(direct.values[j], 'g', 6) + " ± "))
        << after->text().toStdString();
  }
  for (std::size_t s = 0; s < runs.ids.size(); ++s) {
    const QString run = QString("run %1 ISO 18571 ").arg(runs.ids[s]);
    QTableWidgetItem* velocity = fitCell(bench, run + "velocity", 2);
    QTableWidgetItem* pressure = fitCell(bench, run + "P2", 2);
    ASSERT_TRUE(velocity && pressure);
    EXPECT_TRUE(near(velocity->data(Qt::UserRole).toDouble(), direct.velocityAfter[s].total));
    EXPECT_TRUE(near(pressure->data(Qt::UserRole).toDouble(), direct.pressureAfter[s].total));
    EXPECT_TRUE(velocity->text().contains(direct.velocityAfter[s].grade()));
    EXPECT_EQ(fitCell(bench, run + "velocity", 1)->data(Qt::UserRole).toDouble(),
              direct.velocityBefore[s].total);
  }
  QTableWidgetItem* costBefore = fitCell(bench, "cost", 1);
  QTableWidgetItem* costAfter = fitCell(bench, "cost", 2);
  ASSERT_TRUE(costBefore && costAfter);
  EXPECT_TRUE(near(costBefore->data(Qt::UserRole).toDouble(), direct.costBefore));
  EXPECT_TRUE(near(costAfter->data(Qt::UserRole).toDouble(), direct.costAfter));
  EXPECT_LE(costAfter->data(Qt::UserRole).toDouble(), costBefore->data(Qt::UserRole).toDouble());
  EXPECT_EQ(costAfter->text(), QString::number(direct.costAfter, 'g', 4));
  EXPECT_TRUE(fitCell(bench, "stop reason", 2)
                  ->text()
                  .startsWith(QString::fromStdString(direct.stopReason)));

  // The plot: per run the measured velocity and the model before and after, in ft/s.
  auto* plot = child<Plot>(bench, "fitPlot");
  EXPECT_EQ(plot->curveNames().size(), 3 * static_cast<int>(runs.ids.size()));
  const QString first = QString("run %1 ").arg(runs.ids[0]);
  const std::vector<QPointF> after = plot->curvePoints(first + "model after");
  const std::vector<QPointF> before = plot->curvePoints(first + "model before");
  const std::vector<QPointF> measured = plot->curvePoints(first + "measured");
  ASSERT_FALSE(after.empty());
  ASSERT_FALSE(before.empty());
  ASSERT_FALSE(measured.empty());
  {
    // The after curve is predictShot's with the fitted values, in ft/s against ms from T0.
    db::Database database = db::Database::open(runs.path(), db::OpenMode::ReadOnly);
    const db::RunRecord run = db::RunStore(database).load(runs.ids[0]);
    const analysis::ShotAnalysis shot = analysis::analyzeShot(rig::shotDataOf(run));
    const model::Case fitted =
        model::loadCase(test::configPath("bag_a_ats.case.json"),
                        {"bag.area_volume_fraction_xi=" + json(direct.values[0]).dump(),
                         "bag.discharge_coefficient_choked=" + json(direct.values[1]).dump(),
                         "bag.discharge_coefficient_unchoked=" + json(direct.values[1]).dump()});
    const analysis::Prediction prediction = analysis::predictShot(
        analysis::caseForShot(fitted, run.header.setup, shot.metrics.reservoirPressureAtT0Pa),
        shot);
    EXPECT_TRUE(near(prediction.velocityRating.total, direct.velocityAfter[0].total));
    ASSERT_EQ(after.size(), prediction.velocityMS.size());
    for (std::size_t i = 0; i < after.size(); i += 50) {
      EXPECT_NEAR(after[i].x(), prediction.timeS[i] * 1e3, 1e-9);
      EXPECT_NEAR(after[i].y(), units::mPerSToFtPerS(prediction.velocityMS[i]), 1e-6);
    }
  }
  const UnitsFor si(UnitSystem::SI);
  const std::vector<QPointF> afterSi = plot->curvePoints(first + "model after");
  ASSERT_EQ(afterSi.size(), after.size());
  EXPECT_NEAR(afterSi.back().y(), after.back().y() * units::kMetrePerFoot,
              1e-9 * std::fabs(afterSi.back().y()) + 1e-12);
}

TEST(ModelBench, ApplyWritesTheFitIntoTheCaseAndCancelKeepsThePreviousFit) {
  test::guiApplication();
  const FitRuns& runs = FitRuns::instance();
  ModelBench bench(test::configPath("bag_a_ats.case.json"));
  fitAndWait(bench, {runs.ids[0], runs.ids[1]});
  const QStringList results = tableText(bench);
  const QVariantList numbers = tableValues(bench);
  ASSERT_GE(fitRow(bench, "xi ("), 0);
  const double xi = fitCell(bench, "xi (", 2)->data(Qt::UserRole).toDouble();
  const double cd = fitCell(bench, "cd (", 2)->data(Qt::UserRole).toDouble();

  // Apply: the case text holds the fitted values (C_D0 follows C_D: the case has one C_D).
  ASSERT_TRUE(child<QPushButton>(bench, "fitApply")->isEnabled());
  child<QPushButton>(bench, "fitApply")->click();
  const json document =
      json::parse(child<QPlainTextEdit>(bench, "caseText")->toPlainText().toStdString());
  ASSERT_TRUE(document["bag"].is_object());
  const model::Case applied = model::parseCase(document, ATS_CONFIG_DIR);
  EXPECT_EQ(applied.bag.areaVolumeFraction, xi);
  EXPECT_EQ(applied.bag.dischargeChoked, cd);
  EXPECT_EQ(applied.bag.dischargeUnchoked, cd);
  const model::Case shipped = model::loadCase(test::configPath("bag_a_ats.case.json"));
  EXPECT_EQ(applied.bag.x0M, shipped.bag.x0M);
  EXPECT_EQ(applied.reservoir.pressureGaugePa, shipped.reservoir.pressureGaugePa);
  EXPECT_TRUE(child<QLabel>(bench, "fitMessage")->text().contains("bags/bag_a.bag.json"));
  EXPECT_TRUE(child<QPushButton>(bench, "sweep")->isEnabled());  // the text is a valid case

  // Apply again: the values are in the case already; the text stays as Apply wrote it.
  const QString written = child<QPlainTextEdit>(bench, "caseText")->toPlainText();
  child<QPushButton>(bench, "fitApply")->click();
  EXPECT_EQ(child<QPlainTextEdit>(bench, "caseText")->toPlainText().toStdString(),
            written.toStdString());
  EXPECT_TRUE(child<QLabel>(bench, "fitMessage")->text().contains("already"));

  // Cancel: a fit of three parameters ends early and the table still shows the first fit, to
  // the last digit, with no theta row (an uncancelled fit would have added one).
  child<QCheckBox>(bench, "fitParam_theta")->setChecked(true);
  child<QPushButton>(bench, "fit")->click();
  child<QPushButton>(bench, "fitCancel")->click();
  ASSERT_TRUE(test::waitUntil([&] { return fitIdle(bench); }));
  EXPECT_TRUE(child<QLabel>(bench, "fitMessage")->text().contains("cancelled"));
  EXPECT_EQ(tableText(bench), results);
  EXPECT_EQ(tableValues(bench), numbers);
  EXPECT_EQ(fitRow(bench, "theta ("), -1);
  EXPECT_EQ(fitCell(bench, "xi (", 2)->data(Qt::UserRole).toDouble(), xi);
  EXPECT_EQ(fitCell(bench, "cd (", 2)->data(Qt::UserRole).toDouble(), cd);
  EXPECT_TRUE(child<QPushButton>(bench, "fitApply")->isEnabled());
}

TEST(ModelBench, AFitIsAppliedOnlyToTheCaseItStartedFrom) {
  test::guiApplication();
  const FitRuns& runs = FitRuns::instance();
  ModelBench bench(test::configPath("bag_a_ats.case.json"));
  auto* text = child<QPlainTextEdit>(bench, "caseText");
  auto* message = child<QLabel>(bench, "fitMessage");
  fitAndWait(bench, {runs.ids[0]});
  ASSERT_TRUE(child<QPushButton>(bench, "fitApply")->isEnabled());

  // The case edited since the fit: Apply refuses and leaves the text as it is.
  const QString fitted = text->toPlainText();
  QString edited = fitted;
  ASSERT_TRUE(edited.contains("\"pressure_gauge_Pa\""));
  edited.replace("\"pressure_gauge_Pa\"", "\"pressure_gauge_Pa\" ");  // still the same case
  text->setPlainText(edited);
  child<QPushButton>(bench, "fitApply")->click();
  EXPECT_EQ(text->toPlainText().toStdString(), edited.toStdString());
  EXPECT_TRUE(message->text().contains("the case changed since the fit: fit again"))
      << message->text().toStdString();
  EXPECT_TRUE(message->styleSheet().contains("red"));

  // Another case loaded: the fit is dropped, Apply is disabled and does nothing.
  child<QLineEdit>(bench, "casePath")
      ->setText(QString::fromStdString(test::configPath("proximity_04in.case.json")));
  child<QPushButton>(bench, "load")->click();
  const QString loaded = text->toPlainText();
  ASSERT_NE(loaded.toStdString(), fitted.toStdString());
  EXPECT_FALSE(child<QPushButton>(bench, "fitApply")->isEnabled());
  EXPECT_EQ(child<QTableWidget>(bench, "fitTable")->rowCount(), 0);
  EXPECT_TRUE(child<Plot>(bench, "fitPlot")->curveNames().isEmpty());
  ASSERT_TRUE(QMetaObject::invokeMethod(&bench, "applyFit"));  // as if the button were pressed
  EXPECT_EQ(text->toPlainText().toStdString(), loaded.toStdString());
}

TEST(ModelBench, ACancelWhileTheRunsAreLoadedEndsTheFitThere) {
  test::guiApplication();
  const FitRuns& runs = FitRuns::instance();
  ModelBench bench(test::configPath("bag_a_ats.case.json"));
  // 300 runs to load and analyse (hundreds of milliseconds: the cancel, a click later, lands
  // well inside them however the threads are scheduled), then one that does not exist: a cancel
  // seen only once they are all loaded would end in "run 999 does not exist".
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 100; ++i)
    ids.insert(ids.end(), runs.ids.begin(), runs.ids.end());
  ids.push_back(999);
  bench.setFitRuns(runs.path(), ids);
  child<QPushButton>(bench, "fit")->click();
  child<QPushButton>(bench, "fitCancel")->click();
  ASSERT_TRUE(test::waitUntil([&] { return fitIdle(bench); }));
  const QString message = child<QLabel>(bench, "fitMessage")->text();
  EXPECT_TRUE(message.contains("cancelled")) << message.toStdString();
  EXPECT_FALSE(message.contains("run 999")) << message.toStdString();
  EXPECT_TRUE(child<QPlainTextEdit>(bench, "fitProgress")->toPlainText().isEmpty());
  EXPECT_FALSE(child<QPushButton>(bench, "fitApply")->isEnabled());
}

TEST(ModelBench, AFitToAMissingRunOrARunWithoutT0NamesIt) {
  test::guiApplication();
  const FitRuns& runs = FitRuns::instance();
  ModelBench bench(test::configPath("bag_a_ats.case.json"));
  auto* message = child<QLabel>(bench, "fitMessage");

  bench.setFitRuns(runs.path(), {});
  child<QPushButton>(bench, "fit")->click();
  EXPECT_TRUE(message->text().contains("no runs")) << message->text().toStdString();
  EXPECT_TRUE(message->styleSheet().contains("red"));

  child<QLineEdit>(bench, "fitRuns")->setText("1, x");
  child<QPushButton>(bench, "fit")->click();
  EXPECT_TRUE(message->text().contains("'x' is not a run id")) << message->text().toStdString();

  bench.setFitRuns(runs.path(), {runs.ids[0], 999});
  child<QPushButton>(bench, "fit")->click();
  ASSERT_TRUE(test::waitUntil([&] { return fitIdle(bench); }));
  EXPECT_TRUE(message->text().contains("run 999")) << message->text().toStdString();
  EXPECT_TRUE(message->styleSheet().contains("red"));
  EXPECT_EQ(child<QTableWidget>(bench, "fitTable")->rowCount(), 0);
  EXPECT_FALSE(child<QPushButton>(bench, "fitApply")->isEnabled());

  bench.setFitRuns(runs.path(), {runs.ids[0], runs.flat});
  child<QPushButton>(bench, "fit")->click();
  ASSERT_TRUE(test::waitUntil([&] { return fitIdle(bench); }));
  const QString text = message->text();
  EXPECT_TRUE(text.contains(QString("run %1: no T0").arg(runs.flat))) << text.toStdString();
  EXPECT_TRUE(text.contains(QString("leave run %1 out of the fit").arg(runs.flat)));
}

}  // namespace
}  // namespace ats::gui
