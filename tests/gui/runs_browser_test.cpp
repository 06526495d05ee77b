#include "gui/runs_browser.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include <QComboBox>
#include <QElapsedTimer>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QTableView>
#include <QTextBrowser>

#include "analysis/shot_analysis.h"
#include "db/database.h"
#include "db/exchange.h"
#include "db/run_store.h"
#include "db/sqlite.h"
#include "gui/display_units.h"
#include "gui/plot.h"
#include "gui/runs_model.h"
#include "model/case_file.h"
#include "model/units.h"
#include "rig/shot_products.h"
#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"
#include "tests/support/log_guard.h"
#include "tests/support/pdf_text.h"
#include "tests/support/simulated_run.h"
#include "tests/support/tolerance.h"

namespace ats::gui {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// The simulated shot of `seed` (made once per test program: each is a whole acquisition).
const db::RunRecord& simulated(std::uint64_t seed) {
  static std::map<std::uint64_t, db::RunRecord> runs;
  auto found = runs.find(seed);
  if (found == runs.end())
    found = runs.emplace(seed, test::simulatedRun(seed)).first;
  return found->second;
}

/// That shot as set up at `standoffIn` inches, started on day `day` of December 2026.
db::RunRecord shotAt(std::uint64_t seed, double standoffIn, int day) {
  db::RunRecord run = simulated(seed);
  run.header.setup["target"]["standoff_m"] = standoffIn * units::kMetrePerInch;
  run.header.startedUtc =
      QString("2026-12-%1T10:00:00.000Z").arg(day, 2, 10, QChar('0')).toStdString();
  return run;
}

/// The cells of `column` from top to bottom, as numbers (ValueRole) rounded to 1e-6 (a
/// standoff stored in m and shown in inches is 4 only to the last bit).
std::vector<double> columnValues(const RunsModel& model, int column) {
  std::vector<double> values;
  for (int row = 0; row < model.rowCount(); ++row) {
    const double value = model.data(model.index(row, column), RunsModel::ValueRole).toDouble();
    values.push_back(std::round(value * 1e6) / 1e6);
  }
  return values;
}

std::vector<std::int64_t> rowIds(const RunsModel& model) {
  std::vector<std::int64_t> ids;
  for (int row = 0; row < model.rowCount(); ++row)
    ids.push_back(model.runIdAt(row));
  return ids;
}

int rowOf(const RunsModel& model, std::int64_t run) {
  for (int row = 0; row < model.rowCount(); ++row) {
    if (model.runIdAt(row) == run)
      return row;
  }
  return -1;
}

/// The points of a curve equal, value by value, to `values` (SI) in the lab unit `perUnit`, at
/// the times `timeS` in ms.
::testing::AssertionResult curveIs(const std::vector<QPointF>& points,
                                   const std::vector<double>& timeS,
                                   const std::vector<double>& values, double perUnit) {
  if (points.size() != values.size() || points.size() != timeS.size()) {
    return ::testing::AssertionFailure() << points.size() << " points instead of " << values.size();
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double x = timeS[i] * 1000;
    const double y = values[i] / perUnit;
    if (!test::isNear(points[i].x(), x, 1e-12, 1e-12) ||
        !test::isNear(points[i].y(), y, 1e-12, 1e-12)) {
      return ::testing::AssertionFailure()
             << "point " << i << " is (" << points[i].x() << ", " << points[i].y()
             << "), expected (" << x << ", " << y << ")";
    }
  }
  return ::testing::AssertionSuccess();
}

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> all;
  for (std::string line; std::getline(in, line);)
    all.push_back(line);
  return all;
}

class RunsBrowserTest : public ::testing::Test {
 protected:
  RunsBrowserTest() { test::guiApplication(); }

  std::string path() const { return dir_.path(); }

  /// Stores `run`; with `products`, its analysis and model prediction too (as a shot does).
  std::int64_t store(db::RunRecord run, bool products = false) {
    db::Database database = db::Database::open(path());
    db::RunStore runs(database);
    run.id = runs.insertRun(run);
    if (products) {
      rig::storeProducts(runs, run.id, rig::computeProducts(run, bagCase()));
    }
    return run.id;
  }

  static const model::Case& bagCase() {
    static const model::Case c = model::loadCase(test::configPath("bag_a_ats.case.json"));
    return c;
  }

  /// A browser of the test's database, shown (offscreen) so that clicks land.
  std::unique_ptr<RunsBrowser> browser() {
    auto b = std::make_unique<RunsBrowser>(path());
    b->resize(1400, 900);
    b->show();
    EXPECT_TRUE(QTest::qWaitForWindowExposed(b.get()));
    return b;
  }

  template <typename T>
  static T* child(const RunsBrowser& b, const char* name) {
    T* widget = b.findChild<T*>(name);
    EXPECT_NE(widget, nullptr) << "no " << name;
    return widget;
  }

  static QTableView* table(const RunsBrowser& b) { return child<QTableView>(b, "runsTable"); }

  static void click(const RunsBrowser& b, const char* button) {
    auto* widget = child<QPushButton>(b, button);
    ASSERT_NE(widget, nullptr);
    ASSERT_TRUE(widget->isEnabled()) << button << " is disabled";
    QTest::mouseClick(widget, Qt::LeftButton);
  }

  /// Clicks the row (with `modifiers`, e.g. Ctrl to add it to the selection).
  static void clickRow(const RunsBrowser& b, int row, Qt::KeyboardModifiers modifiers = {}) {
    QTableView* view = table(b);
    const QRect cell = view->visualRect(view->model()->index(row, RunsModel::Started));
    ASSERT_TRUE(cell.isValid()) << "row " << row << " is not visible";
    QTest::mouseClick(view->viewport(), Qt::LeftButton, modifiers, cell.center());
  }

  static void clickHeader(const RunsBrowser& b, int column) {
    QHeaderView* header = table(b)->horizontalHeader();
    const QPoint at(header->sectionViewportPosition(column) + header->sectionSize(column) / 2,
                    header->height() / 2);
    QTest::mouseClick(header->viewport(), Qt::LeftButton, {}, at);
  }

  static QString runCount(const RunsBrowser& b) { return child<QLabel>(b, "runCount")->text(); }

  db::test::ScratchDir dir_;
};

TEST_F(RunsBrowserTest, ListsTheRunsWithTheirCellsInLabUnits) {
  db::RunRecord a = shotAt(1, 4.0, 1);
  a.header.operatorName = "kim";
  a.header.tags = {"standoff-series"};
  db::RunRecord b = shotAt(2, 2.0, 2);
  b.header.operatorName = "lee";
  b.header.notes = "new diaphragm batch";
  b.status = db::RunStatus::Misfire;
  db::RunRecord c = shotAt(3, 6.0, 3);
  c.header.operatorName = "kim";
  const std::int64_t idA = store(a, true);
  const std::int64_t idB = store(b);
  const std::int64_t idC = store(c);

  const auto browser = this->browser();
  const RunsModel& model = *browser->model();
  EXPECT_EQ(runCount(*browser), "3 runs");
  ASSERT_EQ(model.rowCount(), 3);
  // Newest first by default.
  EXPECT_EQ(rowIds(model), (std::vector<std::int64_t>{idC, idB, idA}));

  const auto cell = [&](std::int64_t run, int column) {
    return model.data(model.index(rowOf(model, run), column)).toString();
  };
  const std::vector<std::pair<std::int64_t, const db::RunRecord*>> stored = {
      {idA, &a}, {idB, &b}, {idC, &c}};
  for (const auto& [id, record] : stored) {
    SCOPED_TRACE("run " + std::to_string(id));
    const json& setup = record->header.setup;
    EXPECT_EQ(cell(id, RunsModel::Id), QString::number(id));
    EXPECT_EQ(cell(id, RunsModel::Standoff),
              QString::number(setup["target"]["standoff_m"].get<double>() / units::kMetrePerInch,
                              'f', 2));
    EXPECT_EQ(cell(id, RunsModel::Pressure),
              QString::number(units::paToPsi(setup["reservoir"]["pressure_gauge_Pa"].get<double>()),
                              'f', 1));
    EXPECT_EQ(
        cell(id, RunsModel::Orifice),
        QString::number(
            setup["reservoir"]["orifice_diameter_m"].get<double>() / units::kMetrePerInch, 'f', 3));
    EXPECT_EQ(cell(id, RunsModel::Operator), QString::fromStdString(record->header.operatorName));
    EXPECT_EQ(cell(id, RunsModel::Bag), "Bag A");
    EXPECT_EQ(cell(id, RunsModel::Status), db::toString(record->status));
  }
  EXPECT_EQ(cell(idA, RunsModel::Standoff), "4.00");
  EXPECT_EQ(cell(idB, RunsModel::Status), "misfire");
  EXPECT_EQ(cell(idA, RunsModel::Started), "2026-12-01 10:00");
  EXPECT_EQ(cell(idA, RunsModel::Tags), "standoff-series");
  // The analysed run shows its peak velocity and model score; the others have none.
  const analysis::ShotAnalysis shotA = analysis::analyzeShot(rig::shotDataOf(a));
  EXPECT_EQ(cell(idA, RunsModel::PeakVelocity),
            QString::number(units::mPerSToFtPerS(shotA.metrics.peakTargetVelocityMS), 'f', 1));
  const double score =
      model.data(model.index(rowOf(model, idA), RunsModel::Score), RunsModel::ValueRole).toDouble();
  EXPECT_GT(score, 0);
  EXPECT_LE(score, 1);
  EXPECT_EQ(cell(idB, RunsModel::PeakVelocity), "");

  // Sorting by standoff, by a click on its header (ascending first, then descending).
  clickHeader(*browser, RunsModel::Standoff);
  EXPECT_EQ(columnValues(model, RunsModel::Standoff), (std::vector<double>{2.0, 4.0, 6.0}));
  EXPECT_EQ(rowIds(model), (std::vector<std::int64_t>{idB, idA, idC}));
  clickHeader(*browser, RunsModel::Standoff);
  EXPECT_EQ(columnValues(model, RunsModel::Standoff), (std::vector<double>{6.0, 4.0, 2.0}));
  // A column without a sort key does not sort, and the indicator stays.
  clickHeader(*browser, RunsModel::Score);
  EXPECT_EQ(columnValues(model, RunsModel::Standoff), (std::vector<double>{6.0, 4.0, 2.0}));
  EXPECT_EQ(table(*browser)->horizontalHeader()->sortIndicatorSection(),
            static_cast<int>(RunsModel::Standoff));

  // The free-text filter narrows the list (typed; applied after the debounce).
  auto* text = child<QLineEdit>(*browser, "filterText");
  QTest::keyClicks(text, "diaphragm");
  ASSERT_TRUE(test::waitUntil([&] { return runCount(*browser) == "1 run"; }))
      << runCount(*browser).toStdString();
  EXPECT_EQ(rowIds(model), (std::vector<std::int64_t>{idB}));
  text->clear();
  ASSERT_TRUE(test::waitUntil([&] { return runCount(*browser) == "3 runs"; }));
  QTest::keyClicks(text, "series");  // in the tags
  ASSERT_TRUE(test::waitUntil([&] { return runCount(*browser) == "1 run"; }));
  EXPECT_EQ(rowIds(model), (std::vector<std::int64_t>{idA}));
  text->clear();

  // Status, operator and standoff range.
  auto* status = child<QComboBox>(*browser, "filterStatus");
  status->setCurrentIndex(status->findData(QString("misfire")));
  ASSERT_TRUE(test::waitUntil([&] { return rowIds(model) == std::vector<std::int64_t>{idB}; }));
  status->setCurrentIndex(0);
  QTest::keyClicks(child<QLineEdit>(*browser, "filterOperator"), "kim");
  ASSERT_TRUE(test::waitUntil([&] { return runCount(*browser) == "2 runs"; }));
  QTest::keyClicks(child<QLineEdit>(*browser, "filterStandoffMin"), "5");
  ASSERT_TRUE(test::waitUntil([&] { return runCount(*browser) == "1 run"; }));
  EXPECT_EQ(rowIds(model), (std::vector<std::int64_t>{idC}));
}

TEST_F(RunsBrowserTest, OverlaysThreeRunsWithTheirModelsAndALegend) {
  const double standoffs[] = {2.0, 4.0, 6.0};
  std::vector<db::RunRecord> runs;
  std::map<std::int64_t, std::size_t> byId;
  for (int i = 0; i < 3; ++i) {
    runs.push_back(shotAt(static_cast<std::uint64_t>(i + 1), standoffs[i], i + 1));
    runs.back().id = store(runs.back(), true);
    byId[runs.back().id] = runs.size() - 1;
  }
  store(shotAt(4, 8.0, 4));  // not selected

  const auto browser = this->browser();
  ASSERT_EQ(browser->model()->rowCount(), 4);
  // Rows 1-3 are the three runs (newest first): click, Ctrl+click, Ctrl+click.
  clickRow(*browser, 1);
  clickRow(*browser, 2, Qt::ControlModifier);
  clickRow(*browser, 3, Qt::ControlModifier);
  ASSERT_EQ(browser->selectedRuns().size(), 3u);
  click(*browser, "overlay");

  auto* velocity = child<Plot>(*browser, "overlayVelocityPlot");
  auto* pressure = child<Plot>(*browser, "overlayPressurePlot");
  ASSERT_EQ(velocity->curveNames().size(), 6) << velocity->curveNames().join("|").toStdString();
  EXPECT_EQ(pressure->curveNames().size(), 6);
  EXPECT_EQ(browser->overlaidRuns().size(), 3u);
  for (const auto& run : runs) {
    SCOPED_TRACE("run " + std::to_string(run.id));
    const QString name =
        QString("run %1 · %2 in")
            .arg(run.id)
            .arg(run.header.setup["target"]["standoff_m"].get<double>() / units::kMetrePerInch, 0,
                 'f', 1);
    EXPECT_TRUE(velocity->curveNames().contains(name)) << name.toStdString();
    EXPECT_TRUE(velocity->curveNames().contains(name + " model"));
    // The measured curves are the run's analysis, computed here independently.
    const analysis::ShotAnalysis shot = analysis::analyzeShot(rig::shotDataOf(run));
    ASSERT_GT(shot.velocityMS.size(), 1000u);
    EXPECT_TRUE(
        curveIs(velocity->curvePoints(name), shot.timeS, shot.velocityMS, units::kMetrePerFoot));
    EXPECT_TRUE(curveIs(pressure->curvePoints(name), shot.timeS, shot.p2Pa, units::kPascalPerPsi));
    // Spot checks in ft/s a reader can follow: a quarter, half and three quarters after T0.
    const auto points = velocity->curvePoints(name);
    const std::size_t t0 = shot.t0.scan;
    for (const std::size_t k : {t0 + (points.size() - t0) / 4, t0 + (points.size() - t0) / 2,
                                t0 + 3 * (points.size() - t0) / 4}) {
      EXPECT_REL_NEAR(points[k].y(), shot.velocityMS[k] / 0.3048, 1e-12);
    }
    EXPECT_GT(std::abs(points[t0 + (points.size() - t0) / 4].y()), 1.0);  // the target moves
    // The model curves are the stored prediction's.
    const rig::ShotProducts products = rig::computeProducts(run, bagCase());
    ASSERT_TRUE(products.prediction);
    EXPECT_TRUE(curveIs(velocity->curvePoints(name + " model"), products.prediction->timeS,
                        products.prediction->velocityMS, units::kMetrePerFoot));
  }
  // Measured solid, model dashed.
  EXPECT_EQ(measuredPen(0).style(), Qt::SolidLine);
  EXPECT_EQ(modelPen(0).style(), Qt::DashLine);

  // The overlay exports as pictures.
  const std::string png = dir_.path("series.png");
  browser->askExportPath = [&](const QString&) { return QString::fromStdString(png); };
  click(*browser, "exportPlot");
  EXPECT_TRUE(fs::exists(png)) << browser->message().toStdString();
  EXPECT_TRUE(fs::exists(dir_.path("series-p2.png")));
}

TEST_F(RunsBrowserTest, InSiUnitsTheTableTheFilterAndTheOverlayFollow) {
  struct BackToLab {
    ~BackToLab() { DisplayUnits::instance().setSystem(UnitSystem::Lab); }
  } backToLab;
  db::RunRecord near = shotAt(1, 4.0, 1);
  near.id = store(near, true);
  const std::int64_t far = store(shotAt(2, 8.0, 2));
  const auto browser = this->browser();
  const RunsModel& model = *browser->model();
  auto* standoffMin = child<QLineEdit>(*browser, "filterStandoffMin");
  QTest::keyClicks(standoffMin, "5");  // inches: only the 8 in run
  ASSERT_TRUE(test::waitUntil([&] { return model.rowCount() == 1; }));
  browser->overlayRuns({near.id});
  ASSERT_TRUE(browser->findChild<Plot*>("overlayVelocityPlot")
                  ->curveNames()
                  .contains(QString("run %1 · 4.0 in").arg(near.id)));

  DisplayUnits::instance().setSystem(UnitSystem::SI);
  EXPECT_EQ(model.headerData(RunsModel::Standoff, Qt::Horizontal).toString(), "Standoff (mm)");
  EXPECT_EQ(model.headerData(RunsModel::PeakVelocity, Qt::Horizontal).toString(), "v (m/s)");
  EXPECT_EQ(model.data(model.index(rowOf(model, far), RunsModel::Standoff)).toString(), "203");
  // The typed filter is the same length in the new unit (5 in = 127 mm), read as millimetres:
  // still only the 8 in run (read as 5 mm both would pass, as 127 in neither).
  EXPECT_EQ(standoffMin->text(), "127");
  browser->applyFilter();
  EXPECT_EQ(rowIds(model), (std::vector<std::int64_t>{far}));

  auto* velocity = child<Plot>(*browser, "overlayVelocityPlot");
  auto* pressure = child<Plot>(*browser, "overlayPressurePlot");
  const QString siName = QString("run %1 · 102 mm").arg(near.id);
  ASSERT_TRUE(velocity->curveNames().contains(siName))
      << velocity->curveNames().join("|").toStdString();
  const analysis::ShotAnalysis shot = analysis::analyzeShot(rig::shotDataOf(near));
  EXPECT_TRUE(curveIs(velocity->curvePoints(siName), shot.timeS, shot.velocityMS, 1.0));
  EXPECT_TRUE(curveIs(pressure->curvePoints(siName), shot.timeS, shot.p2Pa, 1000.0));
  EXPECT_EQ(velocity->axisTitle(QwtPlot::yLeft).text(), "velocity (m/s)");
}

TEST_F(RunsBrowserTest, ATypedStandoffFilterKeepsItsExactValueAcrossAUnitSwitch) {
  struct BackToLab {
    ~BackToLab() { DisplayUnits::instance().setSystem(UnitSystem::Lab); }
  } backToLab;
  const std::int64_t at = store(shotAt(1, 1.125, 1));
  store(shotAt(2, 1.0, 2));
  const auto browser = this->browser();
  const RunsModel& model = *browser->model();
  QTest::keyClicks(child<QLineEdit>(*browser, "filterStandoffMin"), "1.125");
  ASSERT_TRUE(test::waitUntil([&] { return model.rowCount() == 1; }));
  // 1.125 in is 28.575 mm, shown as 28.57: the filter still means 1.125 in, both ways.
  for (const UnitSystem system : {UnitSystem::SI, UnitSystem::Lab}) {
    DisplayUnits::instance().setSystem(system);
    browser->applyFilter();
    EXPECT_EQ(rowIds(model), (std::vector<std::int64_t>{at}));
  }
}

TEST_F(RunsBrowserTest, TheOpenedRunsReportIsSavedAsPdf) {
  const std::int64_t id = store(shotAt(1, 4.0, 1), true);
  const auto browser = this->browser();
  browser->openRun(id);
  const std::string pdf = dir_.path("report.pdf");
  QString suggested;
  browser->askExportPath = [&](const QString& s) {
    suggested = s;
    return QString::fromStdString(pdf);
  };
  click(*browser, "reportPdf");
  EXPECT_TRUE(suggested.endsWith(QString("run-%1-report.pdf").arg(id))) << suggested.toStdString();
  ASSERT_TRUE(fs::exists(pdf)) << browser->message().toStdString();
  std::ifstream in(pdf, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(test::isWholePdf(bytes));
  EXPECT_NE(test::pdfText(pdf).find("ATS shot report: run " + std::to_string(id)),
            std::string::npos);
  EXPECT_TRUE(browser->message().contains("report.pdf")) << browser->message().toStdString();
}

TEST_F(RunsBrowserTest, OpeningARunShowsItsDetailsAndDrawsIt) {
  db::RunRecord run = shotAt(1, 4.0, 1);
  run.header.notes = "first of the series";
  run.header.tags = {"series-a", "4in"};
  run.counters = {{"overruns", 2}};
  const std::int64_t id = store(run, true);
  const auto browser = this->browser();
  QTableView* view = table(*browser);
  const QPoint cell = view->visualRect(view->model()->index(0, RunsModel::Bag)).center();
  // An item view takes a double click only after the press of the first click.
  QTest::mouseClick(view->viewport(), Qt::LeftButton, {}, cell);
  QTest::mouseDClick(view->viewport(), Qt::LeftButton, {}, cell);
  ASSERT_EQ(browser->openedRun(), id) << browser->message().toStdString();
  EXPECT_EQ(child<QPlainTextEdit>(*browser, "notes")->toPlainText(), "first of the series");
  EXPECT_EQ(child<QLineEdit>(*browser, "tags")->text(), "series-a, 4in");
  const QString details = child<QTextBrowser>(*browser, "details")->toPlainText();
  EXPECT_TRUE(details.contains(QString("Run %1").arg(id))) << details.toStdString();
  EXPECT_TRUE(details.contains("complete"));
  EXPECT_TRUE(details.contains("4.000 in")) << details.toStdString();  // the setup's standoff
  EXPECT_TRUE(details.contains("overruns"));
  EXPECT_TRUE(details.contains("ISO 18571 velocity"));
  auto* velocity = child<Plot>(*browser, "overlayVelocityPlot");
  EXPECT_EQ(velocity->curveNames(), QStringList({QString("run %1 · 4.0 in").arg(id),
                                                 QString("run %1 · 4.0 in model").arg(id)}));
}

TEST_F(RunsBrowserTest, ExportsCsvAndIsoMme) {
  const db::RunRecord run = shotAt(1, 4.0, 1);
  const std::int64_t id = store(run);
  const std::int64_t other = store(shotAt(2, 6.0, 2));
  const auto browser = this->browser();
  ASSERT_EQ(browser->model()->runIdAt(1), id);
  clickRow(*browser, 1);

  QString suggested;
  const std::string csv = dir_.path("run.csv");
  browser->askExportPath = [&](const QString& s) {
    suggested = s;
    return QString::fromStdString(csv);
  };
  click(*browser, "exportCsv");
  EXPECT_TRUE(suggested.endsWith(QString("run-%1.csv").arg(id))) << suggested.toStdString();
  ASSERT_TRUE(fs::exists(csv)) << browser->message().toStdString();
  std::vector<std::string> rows;
  for (const auto& line : lines(csv)) {
    if (!line.empty() && line[0] != '#')
      rows.push_back(line);
  }
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows.front().rfind("t_s", 0), 0u) << rows.front();
  EXPECT_EQ(rows.size() - 1, run.scanCount());

  const std::string zip = dir_.path("run-mme.zip");
  browser->askExportPath = [&](const QString& s) {
    suggested = s;
    return QString::fromStdString(zip);
  };
  click(*browser, "exportMme");
  EXPECT_TRUE(suggested.endsWith(".zip")) << suggested.toStdString();
  ASSERT_TRUE(fs::exists(zip)) << browser->message().toStdString();
  const db::RunRecord back = db::importMme(zip);
  EXPECT_EQ(back.scanCount(), run.scanCount());

  // A cancelled dialog writes nothing.
  browser->askExportPath = [](const QString&) { return QString(); };
  fs::remove(csv);
  click(*browser, "exportCsv");
  EXPECT_FALSE(fs::exists(csv));

  // Several runs go to a folder, one file each.
  clickRow(*browser, 0, Qt::ControlModifier);
  ASSERT_EQ(browser->selectedRuns().size(), 2u);
  const std::string folder = dir_.path("exports");
  fs::create_directories(folder);
  browser->askExportFolder = [&](const QString&) { return QString::fromStdString(folder); };
  click(*browser, "exportCsv");
  EXPECT_TRUE(fs::exists(fs::path(folder) / ("run-" + std::to_string(id) + ".csv")));
  EXPECT_TRUE(fs::exists(fs::path(folder) / ("run-" + std::to_string(other) + ".csv")));

  // A path that cannot be written (under a file) is an error message, not a crash.
  clickRow(*browser, 1);
  std::ofstream(dir_.path("blocker")) << "a file, not a folder\n";
  browser->askExportPath = [&](const QString&) {
    return QString::fromStdString(dir_.path("blocker/run.csv"));
  };
  {
    test::ExpectedWarnings theFailureIsLogged;
    click(*browser, "exportCsv");
    EXPECT_GT(theFailureIsLogged.count(), 0);
  }
  EXPECT_TRUE(browser->message().startsWith(QString("Cannot export run %1").arg(id)))
      << browser->message().toStdString();
}

TEST_F(RunsBrowserTest, NotesAndTagsEditedInTheWidgetsAreStoredAndAudited) {
  db::RunRecord run = shotAt(1, 4.0, 1);
  run.header.notes = "before";
  const std::int64_t id = store(run);
  const auto browser = this->browser();
  if (!qEnvironmentVariableIsEmpty("USER")) {
    EXPECT_EQ(browser->editor, qEnvironmentVariable("USER"));
  }
  browser->editor = "reviewer-7";
  clickRow(*browser, 0);
  click(*browser, "open");
  ASSERT_EQ(browser->openedRun(), id);
  auto* notes = child<QPlainTextEdit>(*browser, "notes");
  auto* tags = child<QLineEdit>(*browser, "tags");
  notes->selectAll();
  QTest::keyClicks(notes, "leak at the seam");
  tags->clear();
  QTest::keyClicks(tags, " series-b, 4in ,, series-b");
  click(*browser, "saveAnnotations");

  db::Database database = db::Database::open(path(), db::OpenMode::ReadOnly);
  db::RunStore runs(database);
  const db::RunRecord stored = runs.load(id);
  EXPECT_EQ(stored.header.notes, "leak at the seam");
  EXPECT_EQ(stored.header.tags, (std::vector<std::string>{"series-b", "4in"}));
  const auto audit = runs.audit(id);
  ASSERT_EQ(audit.size(), 2u);
  EXPECT_EQ(audit[0].field, "notes");
  EXPECT_EQ(audit[0].before, "before");
  EXPECT_EQ(audit[0].after, "leak at the seam");
  EXPECT_EQ(audit[0].editor, "reviewer-7");
  EXPECT_EQ(audit[1].field, "tags");
  EXPECT_EQ(audit[1].editor, "reviewer-7");
  // The table and the details show the edit.
  const RunsModel& model = *browser->model();
  EXPECT_EQ(model.data(model.index(0, RunsModel::Tags)).toString(), "series-b, 4in");
  EXPECT_TRUE(child<QTextBrowser>(*browser, "details")->toPlainText().contains("reviewer-7"));
}

TEST_F(RunsBrowserTest, DeleteAsksFirst) {
  const std::int64_t keep = store(shotAt(1, 2.0, 1));
  const std::int64_t doomed = store(shotAt(2, 4.0, 2));
  store(shotAt(3, 6.0, 3));
  const auto browser = this->browser();
  ASSERT_EQ(browser->model()->runIdAt(1), doomed);
  clickRow(*browser, 1);
  QString asked;
  browser->confirm = [&](const QString& question) {
    asked = question;
    return false;
  };
  click(*browser, "delete");
  EXPECT_TRUE(asked.contains(QString("run %1").arg(doomed))) << asked.toStdString();
  EXPECT_EQ(browser->model()->rowCount(), 3);
  {
    db::Database database = db::Database::open(path(), db::OpenMode::ReadOnly);
    EXPECT_NO_THROW(db::RunStore(database).load(doomed));
  }

  browser->confirm = [](const QString&) { return true; };
  click(*browser, "delete");
  EXPECT_EQ(browser->model()->rowCount(), 2);
  EXPECT_EQ(runCount(*browser), "2 runs");
  EXPECT_EQ(rowOf(*browser->model(), doomed), -1);
  EXPECT_NE(rowOf(*browser->model(), keep), -1);
  db::Database database = db::Database::open(path(), db::OpenMode::ReadOnly);
  try {
    db::RunStore(database).load(doomed);
    FAIL() << "run " << doomed << " was not deleted";
  } catch (const db::Error& e) {
    EXPECT_EQ(e.kind(), db::Error::Kind::NotFound);
  }
}

/// `count` runs of `scans` scans (8: small, the list reads no samples), standoff i % 11 in,
/// operators kim and lee; fast (no fsync per run).
void storeSmallRuns(const std::string& path, int count, std::size_t scans = 8) {
  db::Database database = db::Database::open(path);
  database.connection().execute("PRAGMA synchronous = OFF");
  db::RunStore store(database);
  db::RunRecord run = db::test::sampleRun(scans);
  for (int i = 0; i < count; ++i) {
    run.header.uuid.clear();
    run.header.operatorName = i % 3 == 0 ? "kim" : "lee";
    run.header.setup["target"]["standoff_m"] = units::kMetrePerInch * (i % 11);
    run.header.startedUtc = "2026-11-" + std::to_string(10 + i % 20) + "T08:00:00.000Z";
    store.insertRun(run);
  }
}

TEST_F(RunsBrowserTest, TwoThousandRunsArePagedAsTheViewScrolls) {
  constexpr int kRuns = 2000;
  storeSmallRuns(path(), kRuns);
  const auto browser = this->browser();
  const RunsModel& model = *browser->model();
  db::Database database = db::Database::open(path(), db::OpenMode::ReadOnly);
  db::RunStore store(database);
  EXPECT_EQ(model.rowCount(), kRuns);
  EXPECT_EQ(model.rowCount(), store.count({}));
  EXPECT_EQ(runCount(*browser), "2000 runs");
  // Only what is shown was read: the first page.
  ASSERT_TRUE(test::waitUntil([&] { return !model.cachedPages().empty(); }));
  EXPECT_EQ(model.cachedPages(), std::vector<int>{0});

  // Scrolling to the end reads the last page (and not those in between).
  table(*browser)->scrollToBottom();
  const int lastPage = (kRuns - 1) / RunsModel::kPageSize;
  ASSERT_TRUE(test::waitUntil([&] {
    const auto pages = model.cachedPages();
    return std::find(pages.begin(), pages.end(), lastPage) != pages.end();
  }));
  EXPECT_LE(model.cachedPages().size(), 3u);
  // The last row is the list's last run in the same order.
  db::RunFilter last;
  last.limit = 1;
  last.offset = kRuns - 1;
  EXPECT_EQ(model.runIdAt(kRuns - 1), store.list(last).front().id);

  // The cache stays bounded when every page is read, and a page read again is the same.
  browser->model()->setCacheLimit(4);
  std::vector<std::int64_t> ids;
  for (int row = 0; row < kRuns; row += RunsModel::kPageSize / 2)
    ids.push_back(model.runIdAt(row));
  EXPECT_LE(model.cachedPages().size(), 4u);
  for (int row = 0, i = 0; row < kRuns; row += RunsModel::kPageSize / 2, ++i)
    ASSERT_EQ(model.runIdAt(row), ids[static_cast<std::size_t>(i)]) << "row " << row;
  EXPECT_LE(model.cachedPages().size(), 4u);

  // A filter re-counts: rowCount follows count().
  QElapsedTimer timer;
  timer.start();
  QTest::keyClicks(child<QLineEdit>(*browser, "filterOperator"), "kim");
  browser->applyFilter();  // now, not after the debounce
  const auto first = model.summaryAt(0);
  const qint64 filterMs = timer.elapsed();
  db::RunFilter kim;
  kim.operatorName = "kim";
  EXPECT_EQ(model.rowCount(), store.count(kim));
  EXPECT_EQ(model.rowCount(), (kRuns + 2) / 3);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->operatorName, "kim");
  // A figure for the notes, not an assertion (ARCHITECTURE.md §6).
  RecordProperty("filter_2000_runs_ms", static_cast<int>(filterMs));
}

TEST_F(RunsBrowserTest, ADamagedDatabaseIsBrowsedReadOnlyWithEditsDisabled) {
  db::test::damageNearTheEnd(path(), store(shotAt(1, 4.0, 1)));
  test::ExpectedWarnings theCheckFailureIsLogged;
  const auto browser = this->browser();
  EXPECT_TRUE(browser->readOnly());
  auto* notice = child<QLabel>(*browser, "readOnlyNotice");
  EXPECT_TRUE(notice->isVisible());
  EXPECT_TRUE(notice->text().contains("read-only")) << notice->text().toStdString();
  EXPECT_EQ(runCount(*browser), "1 run");
  clickRow(*browser, 0);
  EXPECT_FALSE(child<QPushButton>(*browser, "delete")->isEnabled());
  EXPECT_FALSE(child<QPushButton>(*browser, "saveAnnotations")->isEnabled());
  EXPECT_TRUE(child<QLineEdit>(*browser, "tags")->isReadOnly());
  EXPECT_TRUE(child<QPushButton>(*browser, "exportCsv")->isEnabled());
}

TEST_F(RunsBrowserTest, AFileThatIsNoDatabaseIsAMessageNotACrash) {
  {
    std::ofstream f(path());
    f << "t_s,P1_gauge_Pa\n0,1\n";
  }
  test::ExpectedWarnings theErrorIsLogged;
  const auto browser = this->browser();
  EXPECT_EQ(runCount(*browser), "0 runs");
  const QString text = browser->message();
  EXPECT_TRUE(text.contains("Cannot open the database")) << text.toStdString();
  EXPECT_TRUE(text.contains("not an SQLite database")) << text.toStdString();
  EXPECT_TRUE(text.contains("--db")) << text.toStdString();  // the hint
  EXPECT_FALSE(child<QPushButton>(*browser, "overlay")->isEnabled());
  browser->refresh();
  browser->openRun(1);
}

/// The figures of the issue notes: 10 000 runs filtered, a run opened, three overlaid. Run by
/// hand (ATS_MEASURE_RUNS_BROWSER=1, or =<scans> for runs of that many scans × 4 channels as
/// the rig records them, e.g. 3000); it prints and asserts only behaviour, never a time.
TEST_F(RunsBrowserTest, MeasureTenThousandRuns) {
  if (qEnvironmentVariableIsEmpty("ATS_MEASURE_RUNS_BROWSER"))
    GTEST_SKIP() << "a measurement run by hand: set ATS_MEASURE_RUNS_BROWSER=1";
  const int scans = std::max(8, qEnvironmentVariableIntValue("ATS_MEASURE_RUNS_BROWSER"));
  QElapsedTimer timer;
  timer.start();
  storeSmallRuns(path(), 10000, static_cast<std::size_t>(scans));
  std::vector<std::int64_t> full;
  for (int i = 0; i < 3; ++i)
    full.push_back(store(shotAt(static_cast<std::uint64_t>(i + 1), 2.0 + 2 * i, 28), true));
  std::cout << "stored 10 003 runs (10 000 of " << scans << " scans) in " << timer.elapsed()
            << " ms, " << fs::file_size(path()) / 1000000 << " MB\n";

  timer.restart();
  { db::Database::open(path()); }
  std::cout << "Database::open read-write alone (quick_check, migration check): " << timer.elapsed()
            << " ms\n";
  timer.restart();
  const auto browser = this->browser();
  const RunsModel& model = *browser->model();
  ASSERT_TRUE(test::waitUntil([&] { return !model.cachedPages().empty(); }));
  std::cout << "browser shown with its first page: " << timer.elapsed() << " ms\n";
  ASSERT_EQ(model.rowCount(), 10003);

  const auto measure = [&](const char* what, const std::function<void()>& action) {
    QElapsedTimer t;
    t.start();
    action();
    const auto first = model.summaryAt(0);  // the page the view shows first
    QApplication::processEvents();          // and its paint
    std::cout << what << ": " << t.nsecsElapsed() / 1e6 << " ms, " << model.rowCount() << " rows"
              << (first ? "" : " (none)") << "\n";
  };
  auto* text = child<QLineEdit>(*browser, "filterText");
  auto* op = child<QLineEdit>(*browser, "filterOperator");
  auto* minimum = child<QLineEdit>(*browser, "filterStandoffMin");
  auto* maximum = child<QLineEdit>(*browser, "filterStandoffMax");
  auto* status = child<QComboBox>(*browser, "filterStatus");
  measure("filter free text 'diaphragm' (10 003 runs)", [&] {
    text->setText("diaphragm");
    browser->applyFilter();
  });
  measure("filter free text 'no such words'", [&] {
    text->setText("no such words");
    browser->applyFilter();
  });
  measure("clear the filter", [&] {
    text->clear();
    browser->applyFilter();
  });
  measure("filter operator kim, standoff 2-8 in", [&] {
    op->setText("kim");
    minimum->setText("2");
    maximum->setText("8");
    browser->applyFilter();
  });
  measure("filter status aborted", [&] {
    op->clear();
    minimum->clear();
    maximum->clear();
    status->setCurrentIndex(status->findData(QString("aborted")));
    browser->applyFilter();
  });
  status->setCurrentIndex(0);
  browser->applyFilter();
  for (const int column :
       {RunsModel::Standoff, RunsModel::Operator, RunsModel::PeakVelocity, RunsModel::Started}) {
    const std::string what =
        "sort by " + browser->model()->headerData(column, Qt::Horizontal).toString().toStdString();
    measure(what.c_str(), [&] { clickHeader(*browser, column); });
  }
  table(*browser)->scrollToBottom();
  measure("scroll to the end", [] {});

  QElapsedTimer t;
  t.start();
  browser->openRun(full[1]);
  QApplication::processEvents();  // and the plots' paint
  std::cout << "open a run (3000 scans, load + details + analysis + model curves): "
            << t.nsecsElapsed() / 1e6 << " ms\n";
  EXPECT_EQ(browser->openedRun(), full[1]);
  t.restart();
  browser->overlayRuns(full);
  QApplication::processEvents();
  std::cout << "overlay three runs: " << t.nsecsElapsed() / 1e6 << " ms\n";
  EXPECT_EQ(child<Plot>(*browser, "overlayVelocityPlot")->curveNames().size(), 6);
}

}  // namespace
}  // namespace ats::gui
