#include "gui/main_window.h"
#include "gui/model_bench.h"
#include "gui/tank_page.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include <QAbstractItemView>
#include <QApplication>
#include <QElapsedTimer>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QSettings>
#include <QTabWidget>
#include <QThread>

#include "db/database.h"
#include "db/run_store.h"
#include "gui/display_units.h"
#include "gui/runs_browser.h"
#include "gui/settings_page.h"
#include "gui/shot_screen.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"
#include "model/case_file.h"
#include "model/log.h"
#include "rig/shot_products.h"
#include "rig/shot_setup.h"
#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"
#include "tests/support/log_guard.h"
#include "tests/support/simulated_run.h"

namespace ats::gui {
namespace {

/// The application as gui/main.cpp wires it, on the simulated rig at its fast pace.
class MainWindowTest : public ::testing::Test {
 protected:
  MainWindowTest() : rig_(fastRig()), sim_(rig_, hw_sim::parseSimSettings(rig_)) {
    // QSettings of this test alone: CTest runs the tests as parallel processes.
    const QString settings = QString::fromStdString(
        (std::filesystem::path(dir_.path()).parent_path() / "settings").string());
    QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, settings);
    QSettings::setPath(QSettings::IniFormat, QSettings::UserScope, settings);
    rig::ControllerOptions options;
    options.databasePath = dir_.path();
    options.prepareRig = [this](const rig::ShotSetup&, const model::Case& c) {
      sim_.setNominalCase(c);
    };
    worker_ = new ShotWorker(sim_, rig_, options);
    worker_->moveToThread(&thread_);
    QObject::connect(&thread_, &QThread::started, worker_, &ShotWorker::start);
    thread_.start();
  }
  ~MainWindowTest() override {
    QMetaObject::invokeMethod(worker_, &ShotWorker::stop, Qt::BlockingQueuedConnection);
    thread_.quit();
    thread_.wait();
    delete worker_;
  }

  static daq::RigFile fastRig() {
    test::guiApplication();
    daq::RigFile rig = daq::loadRigFile(test::configPath("sim.rig.json"));
    rig.sim["pace"] = "fast";
    return rig;
  }
  std::unique_ptr<MainWindow> window() {
    rig::ShotSetup setup = rig::loadSetupFile(test::configPath("bag_a_ats.setup.json"));
    setup.operatorName = "ci";
    auto w = std::make_unique<MainWindow>(*worker_, rig_, setup, dir_.path());
    w->show();
    return w;
  }
  static QString banner(MainWindow& w) {
    return w.shotScreen()->findChild<QLabel*>("banner")->property("state").toString();
  }
  static void click(MainWindow& w, const char* button) {
    w.shotScreen()->findChild<QPushButton*>(button)->click();
  }

  db::test::ScratchDir dir_;
  daq::RigFile rig_;
  hw_sim::SimBackend sim_;
  QThread thread_;
  ShotWorker* worker_ = nullptr;
};

TEST_F(MainWindowTest, TheScreensAreTabsWithShortcuts) {
  auto w = window();
  ASSERT_EQ(w->tabs()->count(), 5);
  EXPECT_EQ(w->tabs()->widget(0), w->shotScreen());
  EXPECT_EQ(w->tabs()->widget(1), w->runsBrowser());
  EXPECT_EQ(w->tabs()->widget(2), w->modelBench());
  EXPECT_EQ(w->tabs()->widget(3), w->tankPage());
  EXPECT_EQ(w->tabs()->widget(4), w->settingsPage());
  w->tabs()->setCurrentIndex(0);
  w->activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(w.get()));
  QTest::keyClick(w.get(), Qt::Key_2, Qt::ControlModifier);
  EXPECT_EQ(w->tabs()->currentIndex(), 1);
  QTest::keyClick(w->runsBrowser(), Qt::Key_F, Qt::ControlModifier);  // to the runs' search
  EXPECT_EQ(QApplication::focusWidget(), w->runsBrowser()->findChild<QLineEdit*>("filterText"));
  QTest::keyClick(w.get(), Qt::Key_4, Qt::ControlModifier);
  EXPECT_EQ(w->tabs()->currentIndex(), 3);
  QTest::keyClick(w.get(), Qt::Key_5, Qt::ControlModifier);
  EXPECT_EQ(w->tabs()->currentIndex(), 4);
  QTest::keyClick(w.get(), Qt::Key_1, Qt::ControlModifier);
  EXPECT_EQ(w->tabs()->currentIndex(), 0);
}

TEST_F(MainWindowTest, AShotFiredThroughTheWidgetsAppearsInTheRunsBrowser) {
  auto w = window();
  auto* table = w->runsBrowser()->findChild<QAbstractItemView*>("runsTable");
  ASSERT_NE(table, nullptr);
  ASSERT_EQ(table->model()->rowCount(), 0);
  click(*w, "check");
  ASSERT_TRUE(test::waitUntil([&] { return banner(*w) == "Ready"; })) << banner(*w).toStdString();
  click(*w, "arm");
  ASSERT_TRUE(test::waitUntil([&] { return banner(*w) == "ARMED"; })) << banner(*w).toStdString();
  click(*w, "fire");
  ASSERT_TRUE(test::waitUntil([&] { return banner(*w) == "Done"; })) << banner(*w).toStdString();
  EXPECT_TRUE(test::waitUntil([&] { return table->model()->rowCount() == 1; }));
}

TEST_F(MainWindowTest, TheLayoutAndTabAreRememberedAcrossSessions) {
  QSettings().clear();
  {
    auto w = window();
    w->tabs()->setCurrentIndex(1);
    w->close();
  }
  auto again = window();
  EXPECT_EQ(again->tabs()->currentIndex(), 1);
}

TEST_F(MainWindowTest, TheSetupAsLastEnteredIsTheNextSessionsStart) {
  QSettings().clear();
  const std::string shipped = test::configPath("bag_a_ats.setup.json");
  EXPECT_EQ(MainWindow::initialSetup(false, shipped).standoffM, 0.0);  // nothing remembered
  {
    auto w = window();
    auto* standoff = w->shotScreen()->findChild<QLineEdit*>("standoff");
    ASSERT_NE(standoff, nullptr);
    standoff->setText("4");  // inches
    w->close();
  }
  EXPECT_NEAR(MainWindow::initialSetup(false, shipped).standoffM, 4 * 0.0254, 1e-12);
  EXPECT_EQ(MainWindow::initialSetup(true, shipped).standoffM, 0.0);  // --setup wins
  QSettings().setValue("shot/lastSetup", "{\"bag\": 3}");  // unreadable: dropped, with a word
  const test::ExpectedWarnings warning;
  EXPECT_EQ(MainWindow::initialSetup(false, shipped).standoffM, 0.0);
  EXPECT_EQ(warning.count(), 1);
}

TEST_F(MainWindowTest, FitModelInTheRunsBrowserHandsTheSelectionToTheBench) {
  std::vector<std::int64_t> ids;
  {
    db::Database database = db::Database::open(dir_.path());
    db::RunStore runs(database);
    for (const std::uint64_t seed : {1, 2})
      ids.push_back(runs.insertRun(test::simulatedRun(seed)));
  }
  auto w = window();
  auto* table = w->runsBrowser()->findChild<QAbstractItemView*>("runsTable");
  ASSERT_TRUE(test::waitUntil([&] { return table->model()->rowCount() == 2; }));
  table->selectAll();
  w->runsBrowser()->findChild<QPushButton*>("fit")->click();
  EXPECT_EQ(w->tabs()->currentWidget(), w->modelBench());
  EXPECT_EQ(w->modelBench()->findChild<QTabWidget*>("benchPages")->currentIndex(), 1)
      << "the bench shows its fit page";
  const QString chosen = w->modelBench()->findChild<QLineEdit*>("fitRuns")->text();
  for (const std::int64_t id : ids)
    EXPECT_TRUE(chosen.contains(QString::number(id))) << chosen.toStdString();
  EXPECT_EQ(w->modelBench()->findChild<QLineEdit*>("fitDatabase")->text().toStdString(),
            dir_.path());
}

TEST_F(MainWindowTest, UnsavedRigEditsAreAskedAboutBeforeClosing) {
  auto w = window();
  auto* name = w->settingsPage()->findChild<QLineEdit*>("rigName");
  ASSERT_NE(name, nullptr);
  name->setText(name->text() + " (edited)");
  ASSERT_TRUE(w->settingsPage()->hasUnsavedChanges());
  int asked = 0;
  w->askUnsavedSettings = [&](const QString& question) {
    ++asked;
    EXPECT_TRUE(question.contains(w->settingsPage()->rigPath()));
    return QMessageBox::Cancel;
  };
  EXPECT_FALSE(w->close());  // cancelled: the window stays, on the settings
  EXPECT_EQ(asked, 1);
  EXPECT_TRUE(w->isVisible());
  EXPECT_EQ(w->tabs()->currentWidget(), w->settingsPage());
  w->askUnsavedSettings = [&](const QString&) {
    ++asked;
    return QMessageBox::Discard;  // never Save here: the rig file is the shipped one
  };
  EXPECT_TRUE(w->close());
  EXPECT_EQ(asked, 2);
}

TEST_F(MainWindowTest, TheDisplayUnitsAreRememberedAcrossSessions) {
  QSettings().clear();
  struct BackToLab {
    ~BackToLab() { DisplayUnits::instance().setSystem(UnitSystem::Lab); }
  } backToLab;
  {
    auto w = window();
    EXPECT_EQ(DisplayUnits::instance().system(), UnitSystem::Lab);  // nothing remembered
    DisplayUnits::instance().setSystem(UnitSystem::SI);
    w->close();
  }
  DisplayUnits::instance().setSystem(UnitSystem::Lab);
  auto again = window();
  EXPECT_EQ(DisplayUnits::instance().system(), UnitSystem::SI);
}

TEST_F(MainWindowTest, TheDatabaseIsTheGivenOneElseAtsDbElseTheChosenOne) {
  QSettings().clear();
  const QByteArray atsDb = qgetenv("ATS_DB");
  qunsetenv("ATS_DB");
  EXPECT_EQ(MainWindow::databasePath(std::nullopt), db::Database::defaultPath());
  QSettings().setValue("database/path", "/data/lab/chosen.sqlite");
  EXPECT_EQ(MainWindow::databasePath(std::nullopt), "/data/lab/chosen.sqlite");
  EXPECT_EQ(MainWindow::databasePath(std::string("/given.sqlite")), "/given.sqlite");
  qputenv("ATS_DB", "/env/runs.sqlite");
  EXPECT_EQ(MainWindow::databasePath(std::nullopt), "/env/runs.sqlite");
  if (atsDb.isNull())
    qunsetenv("ATS_DB");
  else
    qputenv("ATS_DB", atsDb);
}

/// Issue 7: an engineer gets from opening the app to a standoff series overlaid with the model
/// and exported in under a minute. Measured here as the keys and clicks it takes and the time
/// the application needs for them (a person's reading and typing comes on top).
TEST_F(MainWindowTest, MeasureTheEngineersStandoffSeries) {
  if (qEnvironmentVariableIsEmpty("ATS_MEASURE_ENGINEER_FLOW"))
    GTEST_SKIP() << "a measurement run by hand: set ATS_MEASURE_ENGINEER_FLOW=1";
  {
    db::Database database = db::Database::open(dir_.path());
    db::RunStore runs(database);
    const model::Case bagCase = model::loadCase(test::configPath("bag_a_ats.case.json"));
    for (std::uint64_t seed = 1; seed <= 12; ++seed) {
      db::RunRecord run = test::simulatedRun(seed);
      run.header.setup["target"]["standoff_m"] = 0.0254 * static_cast<double>(seed % 6);
      if (seed <= 3)
        run.header.tags = {"series-a"};
      run.id = runs.insertRun(run);
      rig::storeProducts(runs, run.id, rig::computeProducts(run, bagCase));
    }
  }
  QElapsedTimer timer;
  timer.start();
  auto w = window();
  w->activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(w.get()));
  RunsBrowser* runs = w->runsBrowser();
  const std::string exported = dir_.path("series.png");
  runs->askExportPath = [&](const QString&) { return QString::fromStdString(exported); };
  int actions = 0;
  const auto key = [&](QWidget* to, Qt::Key k, Qt::KeyboardModifiers m = Qt::NoModifier) {
    QTest::keyClick(to, k, m);
    ++actions;
  };
  key(w.get(), Qt::Key_2, Qt::ControlModifier);  // the runs browser
  key(runs, Qt::Key_F, Qt::ControlModifier);     // to the search field
  ASSERT_EQ(QApplication::focusWidget(), runs->findChild<QLineEdit*>("filterText"))
      << "Ctrl+F goes to the search field";
  QTest::keyClicks(QApplication::focusWidget(), "series-a");
  ++actions;
  auto* table = runs->findChild<QAbstractItemView*>("runsTable");
  ASSERT_TRUE(test::waitUntil([&] { return table->model()->rowCount() == 3; }));
  table->setFocus();
  ++actions;  // a click into the table
  key(table, Qt::Key_A, Qt::ControlModifier);
  runs->findChild<QPushButton*>("overlay")->click();
  ++actions;
  runs->findChild<QPushButton*>("exportPlot")->click();
  actions += 2;  // the button, and OK in the file dialog
  ASSERT_TRUE(std::filesystem::exists(exported)) << runs->message().toStdString();
  std::cout << "standoff series overlaid with the model and exported: " << actions
            << " user actions, " << timer.elapsed() << " ms of the application's time "
            << "(from the window's creation)\n";
}

TEST_F(MainWindowTest, TheLogPanelShowsWhatTheCoreLoggersSay) {
  auto w = window();
  auto* panel = w->findChild<QPlainTextEdit*>("log");
  ASSERT_NE(panel, nullptr);
  log::get("rig")->info("a line for the log panel");
  EXPECT_TRUE(
      test::waitUntil([&] { return panel->toPlainText().contains("a line for the log panel"); }));
}

}  // namespace
}  // namespace ats::gui
