#include "gui/main_window.h"
#include "gui/model_bench.h"
#include "gui/tank_page.h"

#include <gtest/gtest.h>

#include <filesystem>

#include <QAbstractItemView>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QSettings>
#include <QTabWidget>
#include <QThread>

#include "gui/runs_browser.h"
#include "gui/shot_screen.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"
#include "model/log.h"
#include "rig/shot_setup.h"
#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"
#include "tests/support/cases.h"
#include "tests/support/log_guard.h"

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
  ASSERT_EQ(w->tabs()->count(), 4);
  EXPECT_EQ(w->tabs()->widget(0), w->shotScreen());
  EXPECT_EQ(w->tabs()->widget(1), w->runsBrowser());
  EXPECT_EQ(w->tabs()->widget(2), w->modelBench());
  EXPECT_EQ(w->tabs()->widget(3), w->tankPage());
  w->tabs()->setCurrentIndex(0);
  w->activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(w.get()));
  QTest::keyClick(w.get(), Qt::Key_2, Qt::ControlModifier);
  EXPECT_EQ(w->tabs()->currentIndex(), 1);
  QTest::keyClick(w.get(), Qt::Key_4, Qt::ControlModifier);
  EXPECT_EQ(w->tabs()->currentIndex(), 3);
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
