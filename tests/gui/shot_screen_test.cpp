#include "gui/shot_screen.h"

#include <gtest/gtest.h>

#include <iostream>

#include <QElapsedTimer>
#include <QRegularExpression>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTextDocumentFragment>

#include "db/database.h"
#include "db/run_store.h"
#include "gui/plot.h"
#include "gui/result_view.h"
#include "model/units.h"
#include "tests/gui/shot_rig.h"
#include "tests/support/log_guard.h"

namespace ats::gui {
namespace {

using rig::ShotState;
using test::ShotRig;
using test::waitUntil;

/// The text of a rich-text label as the user reads it.
QString plain(const QLabel* label) {
  return QTextDocumentFragment::fromHtml(label->text()).toPlainText();
}

/// The row of `table` whose first cell is `first` (-1 if none).
int rowOf(const QTableWidget& table, const QString& first) {
  for (int r = 0; r < table.rowCount(); ++r) {
    if (table.item(r, 0) != nullptr && table.item(r, 0)->text() == first)
      return r;
  }
  return -1;
}

/// The number before `unit` in `text` (NaN if there is none).
double numberBefore(const QString& text, const QString& unit) {
  const QRegularExpression re("(-?[0-9]+(?:\\.[0-9]+)?) " + QRegularExpression::escape(unit));
  const QRegularExpressionMatch m = re.match(text);
  return m.hasMatch() ? m.captured(1).toDouble() : std::nan("");
}

class ShotScreenTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { test::guiApplication(); }
};

// The acceptance test of issue 7 §1: a complete simulated shot through the widgets.
TEST_F(ShotScreenTest, CompleteShotThroughTheWidgets) {
  ShotRig rig;
  QSignalSpy stored(&rig.screen(), &ShotScreen::runStored);
  EXPECT_EQ(rig.bannerState(), "Idle");
  // The model's prediction is shown before anything is fired.
  EXPECT_NE(rig.label("predictedVelocity")->text().indexOf("ft/s"), -1)
      << rig.label("predictedVelocity")->text().toStdString();
  EXPECT_NE(rig.label("predictedP2")->text().indexOf("psig"), -1);
  const double predicted = numberBefore(rig.label("predictedVelocity")->text(), "ft/s");
  EXPECT_GT(predicted, 15.0);
  EXPECT_LT(predicted, 30.0);

  ASSERT_TRUE(rig.button("check")->isEnabled());
  EXPECT_FALSE(rig.button("arm")->isEnabled());
  ASSERT_TRUE(rig.checkToReady()) << plain(rig.label("banner")).toStdString();

  auto* checklist = rig.child<QTableWidget>("checklist");
  ASSERT_EQ(checklist->rowCount(), 9);
  for (int r = 0; r < checklist->rowCount(); ++r) {
    EXPECT_EQ(checklist->item(r, 1)->text(), "pass")
        << checklist->item(r, 0)->text().toStdString() << ": "
        << checklist->item(r, 3)->text().toStdString();
    EXPECT_FALSE(checklist->item(r, 2)->text().isEmpty()) << "every item shows its value";
  }
  EXPECT_TRUE(rig.button("arm")->isEnabled());
  EXPECT_FALSE(rig.button("fire")->isEnabled());

  rig.click("arm");
  ASSERT_TRUE(rig.waitForBanner(ShotState::Armed));
  EXPECT_TRUE(rig.button("fire")->isEnabled());
  EXPECT_FALSE(rig.button("check")->isEnabled());
  EXPECT_TRUE(rig.field("pressure")->isReadOnly()) << "the armed setup cannot be edited";
  rig.click("fire");
  ASSERT_TRUE(rig.waitForBanner(ShotState::Done)) << plain(rig.label("banner")).toStdString();
  ASSERT_TRUE(waitUntil([&] { return stored.count() == 1; }));

  // The result: velocity measured and model, in ft/s from T0.
  auto* velocity = rig.child<Plot>("velocityPlot");
  EXPECT_TRUE(velocity->curveNames().contains("velocity"));
  EXPECT_TRUE(velocity->curveNames().contains("velocity model"));
  EXPECT_GT(velocity->curvePoints("velocity").size(), 100u);
  EXPECT_GT(velocity->curvePoints("velocity model").size(), 100u);
  auto* pressure = rig.child<Plot>("pressurePlot");
  for (const char* curve : {"P1", "P2", "P1 model", "P2 model"})
    EXPECT_FALSE(pressure->curvePoints(curve).empty()) << curve;
  EXPECT_FALSE(rig.child<Plot>("accelerationPlot")->curvePoints("acceleration").empty());
  // P1 starts at the setpoint (45 psig), in psig.
  const auto p1 = pressure->curvePoints("P1");
  EXPECT_NEAR(p1.front().y(), 45.0, 3.0);
  EXPECT_LT(p1.front().x(), 0.0) << "time from T0: the pre-trigger is negative";

  auto* metrics = rig.child<QTableWidget>("metrics");
  const int peak = rowOf(*metrics, "peak target velocity");
  ASSERT_GE(peak, 0);
  const double measuredFtPerS = numberBefore(metrics->item(peak, 1)->text(), "ft/s");
  const double measuredMPerS = numberBefore(metrics->item(peak, 1)->text(), "m/s");
  EXPECT_GT(measuredFtPerS, 18.0) << metrics->item(peak, 1)->text().toStdString();
  EXPECT_LT(measuredFtPerS, 27.0) << metrics->item(peak, 1)->text().toStdString();
  EXPECT_NEAR(units::ftPerSToMPerS(measuredFtPerS), measuredMPerS, 0.01);
  const double modelFtPerS = numberBefore(metrics->item(peak, 2)->text(), "ft/s");
  EXPECT_GT(modelFtPerS, 15.0);
  EXPECT_LT(modelFtPerS, 30.0);
  EXPECT_GE(rowOf(*metrics, "peak bag pressure P2"), 0);
  EXPECT_GE(rowOf(*metrics, "T0 (diaphragm rupture)"), 0);

  const QString score = plain(rig.label("score"));
  const QRegularExpressionMatch v =
      QRegularExpression("velocity ([0-9.]+) \\((excellent|good|fair|poor)\\)").match(score);
  const QRegularExpressionMatch p2 =
      QRegularExpression("P2 ([0-9.]+) \\((excellent|good|fair|poor)\\)").match(score);
  ASSERT_TRUE(v.hasMatch()) << score.toStdString();
  ASSERT_TRUE(p2.hasMatch()) << score.toStdString();
  EXPECT_GE(v.captured(1).toDouble(), 0.0);
  EXPECT_LE(v.captured(1).toDouble(), 1.0);
  EXPECT_GE(p2.captured(1).toDouble(), 0.0);
  EXPECT_LE(p2.captured(1).toDouble(), 1.0);

  // Events and counters of the run; a clean shot has no anomaly to highlight.
  EXPECT_GT(rig.child<QTableWidget>("events")->rowCount(), 5);
  auto* counters = rig.child<QTableWidget>("counters");
  const int overruns = rowOf(*counters, "overruns");
  ASSERT_GE(overruns, 0);
  EXPECT_EQ(counters->item(overruns, 1)->text(), "0");
  EXPECT_NE(counters->item(overruns, 0)->background().color(), QColor(0xc6, 0x28, 0x28));
  EXPECT_FALSE(rig.label("anomalies")->isVisible());

  // runStored named the run that is in the database, complete.
  const qint64 id = stored.front().front().toLongLong();
  EXPECT_GT(id, 0);
  db::Database database = db::Database::open(rig.databasePath(), db::OpenMode::ReadOnly);
  EXPECT_EQ(db::RunStore(database).load(id).status, db::RunStatus::Complete);
  EXPECT_NE(plain(rig.label("banner")).indexOf(QString("Run %1").arg(id)), -1);
  EXPECT_FALSE(rig.button("fire")->isEnabled());
  EXPECT_EQ(rig.backend().violations.load(), 0);
  EXPECT_EQ(rig.backend().raises.load(), 1);

  // The next shot starts from Check again (the screen resets the finished one first).
  ASSERT_TRUE(rig.checkToReady());
  EXPECT_EQ(rig.child<QTableWidget>("metrics")->rowCount(), 0) << "the old result is cleared";
}

// Fire is enabled only in ARMED: in every other state a click does nothing, and the fire line
// is never raised.
TEST_F(ShotScreenTest, FireCannotBeClickedUnlessArmed) {
  ShotRig rig;
  QSignalSpy stored(&rig.screen(), &ShotScreen::runStored);
  const auto clickFireInVain = [&](ShotState expected) {
    SCOPED_TRACE(rig::toString(expected));
    EXPECT_FALSE(rig.button("fire")->isEnabled());
    rig.click("fire");
    rig.sync();
    EXPECT_EQ(rig.worker().state(), expected);
    EXPECT_EQ(rig.bannerState(), rig::toString(expected));
    EXPECT_EQ(rig.backend().raises.load(), 0);
    const hw_sim::RigSimulator* shot = rig.sim().currentShot();
    EXPECT_TRUE(shot == nullptr || !shot->fireScan()) << "the simulated rig saw a fire";
  };
  clickFireInVain(ShotState::Idle);

  // Checking, held at a scan of the baseline acquisition.
  rig.backend().holdAt(50);
  rig.click("check");
  ASSERT_TRUE(rig.waitForBanner(ShotState::Checking));
  clickFireInVain(ShotState::Checking);
  rig.backend().release();
  auto* checklist = rig.child<QTableWidget>("checklist");
  ASSERT_TRUE(waitUntil([&] {
    return rig.bannerState() == rig::toString(ShotState::Ready) && checklist->rowCount() > 0;
  }));
  clickFireInVain(ShotState::Ready);

  // A fire slipped past the screen (as a stale queued click would be) is refused by the worker.
  QMetaObject::invokeMethod(
      &rig.worker(), [w = &rig.worker()] { w->fire(); }, Qt::QueuedConnection);
  rig.sync();
  EXPECT_EQ(rig.worker().state(), ShotState::Ready);
  ASSERT_TRUE(waitUntil([&] { return rig.label("commandMessage")->isVisible(); }));
  EXPECT_NE(rig.label("commandMessage")->text().indexOf("armed"), -1)
      << rig.label("commandMessage")->text().toStdString();

  rig.click("arm");
  ASSERT_TRUE(rig.waitForBanner(ShotState::Armed));
  EXPECT_TRUE(rig.button("fire")->isEnabled());
  // Until now the worker never left the states that cannot fire.
  for (const ShotState s : rig.states) {
    EXPECT_TRUE(s == ShotState::Idle || s == ShotState::Checking || s == ShotState::Ready ||
                s == ShotState::Armed)
        << rig::toString(s);
  }
  rig.click("fire");
  ASSERT_TRUE(rig.waitForBanner(ShotState::Done));
  ASSERT_TRUE(waitUntil([&] { return stored.count() == 1; }));
  EXPECT_EQ(rig.backend().raises.load(), 1);

  // After the shot: disabled again, and a click fires nothing more.
  EXPECT_FALSE(rig.button("fire")->isEnabled());
  rig.click("fire");
  rig.sync();
  EXPECT_EQ(rig.worker().state(), ShotState::Done);
  EXPECT_EQ(rig.backend().raises.load(), 1);
  EXPECT_EQ(stored.count(), 1);
  EXPECT_EQ(rig.backend().violations.load(), 0);
}

/// Brings the screen to `target`, then aborts (with the button, or Esc): Safe, the line low.
void abortFrom(ShotState target, bool escape) {
  SCOPED_TRACE(rig::toString(target));
  ShotRig rig;
  QSignalSpy stored(&rig.screen(), &ShotScreen::runStored);
  switch (target) {
    case ShotState::Idle:
      break;
    case ShotState::Checking:
      rig.backend().holdAt(50);
      rig.click("check");
      ASSERT_TRUE(rig.waitForBanner(ShotState::Checking));
      break;
    case ShotState::Ready:
      ASSERT_TRUE(rig.checkToReady());
      break;
    case ShotState::Armed:
      ASSERT_TRUE(rig.armShot());
      break;
    case ShotState::Firing:
    case ShotState::Acquiring: {
      ASSERT_TRUE(rig.armShot());
      // Firing: held inside the pulse (scans 500-750, the line active); Acquiring: after it.
      const std::uint64_t held = target == ShotState::Firing ? 600 : 1500;
      rig.backend().holdAt(held);
      rig.click("fire");
      ASSERT_TRUE(waitUntil([&] {
        return rig.bannerState() == rig::toString(target) &&
               rig.backend().scansDelivered() >= held &&
               rig.backend().lineActive.load() == (target == ShotState::Firing);
      }));
      // The live view shows the shot so far.
      ASSERT_TRUE(
          waitUntil([&] { return !rig.child<Plot>("pressurePlot")->curvePoints("P1").empty(); }));
      break;
    }
    default:
      FAIL() << "no way to reach " << rig::toString(target);
  }
  EXPECT_TRUE(rig.button("abort")->isEnabled());
  if (escape) {
    rig.screen().activateWindow();
    ASSERT_TRUE(QTest::qWaitForWindowActive(&rig.screen()));
    QTest::keyClick(rig.field("notes"), Qt::Key_Escape);  // wherever the focus is
  } else {
    rig.click("abort");
  }
  ASSERT_TRUE(rig.waitForBanner(ShotState::Safe)) << plain(rig.label("banner")).toStdString();
  const QString banner = plain(rig.label("banner"));
  EXPECT_TRUE(banner.startsWith("Safe")) << banner.toStdString();
  EXPECT_NE(banner.indexOf("Aborted", 0, Qt::CaseInsensitive), -1) << banner.toStdString();
  EXPECT_EQ(rig.worker().state(), ShotState::Safe);
  EXPECT_FALSE(rig.backend().lineActive.load());
  EXPECT_FALSE(rig.sim().fireLineActive());
  EXPECT_FALSE(rig.button("fire")->isEnabled());
  EXPECT_TRUE(rig.button("reset")->isEnabled());
  EXPECT_EQ(rig.backend().violations.load(), 0);
  if (target == ShotState::Firing || target == ShotState::Acquiring) {
    // What was acquired is stored as an aborted run, and shown.
    ASSERT_TRUE(waitUntil([&] { return stored.count() == 1; }));
    db::Database database = db::Database::open(rig.databasePath(), db::OpenMode::ReadOnly);
    const db::RunRecord run = db::RunStore(database).load(stored.front().front().toLongLong());
    EXPECT_EQ(run.status, db::RunStatus::Aborted);
    EXPECT_NE(rig.label("resultStatus")->text().indexOf("aborted"), -1)
        << rig.label("resultStatus")->text().toStdString();
  } else {
    EXPECT_EQ(rig.backend().raises.load(), 0);
    EXPECT_EQ(stored.count(), 0);
  }
  // Aborting again changes nothing: it stays safe.
  rig.click("abort");
  rig.sync();
  EXPECT_EQ(rig.worker().state(), ShotState::Safe);
  EXPECT_EQ(rig.bannerState(), "Safe");
  // And the next check starts afresh from Safe.
  rig.backend().release();
  ASSERT_TRUE(rig.checkToReady());
}

TEST_F(ShotScreenTest, AbortFromIdle) {
  abortFrom(ShotState::Idle, false);
}
TEST_F(ShotScreenTest, AbortFromChecking) {
  abortFrom(ShotState::Checking, false);
}
TEST_F(ShotScreenTest, AbortFromReady) {
  abortFrom(ShotState::Ready, false);
}
TEST_F(ShotScreenTest, AbortFromArmedWithEsc) {
  abortFrom(ShotState::Armed, true);
}
TEST_F(ShotScreenTest, AbortFromArmed) {
  abortFrom(ShotState::Armed, false);
}
TEST_F(ShotScreenTest, AbortWhileFiring) {
  abortFrom(ShotState::Firing, false);
}
TEST_F(ShotScreenTest, AbortWhileAcquiringWithEsc) {
  abortFrom(ShotState::Acquiring, true);
}

TEST_F(ShotScreenTest, BadSetupValuesShowTheirMessageOnTheField) {
  ShotRig rig;
  EXPECT_TRUE(rig.label("pressureError")->text().isEmpty());
  EXPECT_TRUE(rig.button("check")->isEnabled());
  EXPECT_EQ(rig.label("pressureSi")->text(), "= 310.3 kPag");

  // Above the rig's limit (100 psig): refused on the field, never clamped.
  rig.type("pressure", "150");
  EXPECT_EQ(rig.field("pressure")->text(), "150");
  const QString refusal = rig.label("pressureError")->text();
  EXPECT_NE(refusal.indexOf("rig limit"), -1) << refusal.toStdString();
  EXPECT_NE(refusal.indexOf("100.0 psig"), -1) << refusal.toStdString();
  EXPECT_TRUE(rig.label("pressureError")->isVisible());
  EXPECT_FALSE(rig.button("check")->isEnabled());
  EXPECT_EQ(rig.label("pressureSi")->text(), "= 1034 kPag");
  EXPECT_EQ(rig.label("predictedVelocity")->text().indexOf("ft/s"), -1)
      << "no prediction for a setup that cannot be fired";
  EXPECT_NEAR(rig.screen().setupFromForm().reservoirPressureGaugePa, units::psiToPa(150), 1e-6);
  EXPECT_EQ(rig.bannerState(), "Idle");

  rig.type("pressure", "40");
  EXPECT_TRUE(rig.label("pressureError")->text().isEmpty());
  EXPECT_FALSE(rig.label("pressureError")->isVisible());
  EXPECT_TRUE(rig.button("check")->isEnabled());
  EXPECT_NEAR(rig.screen().setupFromForm().reservoirPressureGaugePa, units::psiToPa(40), 1e-6);
  EXPECT_NE(rig.label("predictedVelocity")->text().indexOf("ft/s"), -1);

  // A negative mass, then one that is not a number.
  rig.type("targetMass", "-5");
  EXPECT_NE(rig.label("targetMassError")->text().indexOf("at least"), -1)
      << rig.label("targetMassError")->text().toStdString();
  EXPECT_FALSE(rig.button("check")->isEnabled());
  rig.type("targetMass", "heavy");
  EXPECT_NE(rig.label("targetMassError")->text().indexOf("not a number"), -1)
      << rig.label("targetMassError")->text().toStdString();
  EXPECT_EQ(rig.label("targetMassSi")->text(), "= —");
  EXPECT_FALSE(rig.button("check")->isEnabled());
  EXPECT_TRUE(rig.label("pressureError")->text().isEmpty()) << "each message on its own field";
  rig.type("targetMass", "28.6");
  EXPECT_TRUE(rig.label("targetMassError")->text().isEmpty());
  EXPECT_TRUE(rig.button("check")->isEnabled());

  // A required text left empty, and the orifice and standoff in inches, shown in mm.
  rig.type("operator", "");
  EXPECT_NE(rig.label("operatorError")->text().indexOf("missing"), -1);
  EXPECT_FALSE(rig.button("check")->isEnabled());
  rig.type("operator", "ci");
  rig.type("standoff", "2");
  EXPECT_EQ(rig.label("standoffSi")->text(), "= 50.80 mm");
  EXPECT_NEAR(rig.screen().setupFromForm().standoffM, 0.0508, 1e-9);
  rig.type("orifice", "0");
  EXPECT_NE(rig.label("orificeError")->text().indexOf("at least"), -1)
      << rig.label("orificeError")->text().toStdString();
  rig.type("orifice", "3.5");
  EXPECT_TRUE(rig.label("orificeError")->text().isEmpty());
  EXPECT_TRUE(rig.button("check")->isEnabled());

  // The setup checked is the form's, converted to SI.
  ASSERT_TRUE(rig.checkToReady());
  EXPECT_NEAR(rig.screen().setupFromForm().orificeDiameterM, 0.0889, 1e-9);
}

// Arming needs the check of the setup the form shows: an edit in Ready sends the technician
// back to Check.
TEST_F(ShotScreenTest, EditingTheSetupAfterTheCheckNeedsANewCheck) {
  ShotRig rig;
  ASSERT_TRUE(rig.checkToReady());
  EXPECT_TRUE(rig.button("arm")->isEnabled());
  rig.type("standoff", "1");
  EXPECT_FALSE(rig.button("arm")->isEnabled());
  EXPECT_NE(plain(rig.label("banner")).indexOf("Check again"), -1)
      << plain(rig.label("banner")).toStdString();
  EXPECT_TRUE(rig.button("check")->isEnabled());
  ASSERT_TRUE(rig.checkToReady());
  EXPECT_TRUE(rig.button("arm")->isEnabled());
}

// A checklist warning must be acknowledged (with the operator's name) before Arm is enabled.
TEST_F(ShotScreenTest, WarningsAreAcknowledgedBeforeArming) {
  test::ShotRigOptions options;
  options.today = "2036-04-20";  // the accelerometer is due on 2036-05-02: a warning
  ShotRig rig(options);
  ASSERT_TRUE(rig.checkToReady());
  auto* checklist = rig.child<QTableWidget>("checklist");
  ASSERT_EQ(checklist->rowCount(), 9);
  int warnings = 0;
  for (int r = 0; r < checklist->rowCount(); ++r)
    warnings += checklist->item(r, 1)->text() == "warn" ? 1 : 0;
  ASSERT_GE(warnings, 1);
  EXPECT_FALSE(rig.button("arm")->isEnabled());
  EXPECT_TRUE(rig.button("acknowledge")->isEnabled());
  rig.click("acknowledge");
  ASSERT_TRUE(waitUntil([&] { return rig.button("arm")->isEnabled(); }));
  EXPECT_FALSE(rig.button("acknowledge")->isEnabled());
  bool acknowledged = false;
  for (int r = 0; r < checklist->rowCount(); ++r)
    acknowledged |= checklist->item(r, 3)->text().contains("acknowledged by ci");
  EXPECT_TRUE(acknowledged);
  rig.click("arm");
  EXPECT_TRUE(rig.waitForBanner(ShotState::Armed));
}

// The live view: P1, P2 and acceleration grow while the shot acquires (held here at a scan).
TEST_F(ShotScreenTest, LivePlotsWhileAcquiring) {
  ShotRig rig;
  ASSERT_TRUE(rig.armShot());
  rig.backend().holdAt(1500);
  rig.click("fire");
  auto* pressure = rig.child<Plot>("pressurePlot");
  auto* acceleration = rig.child<Plot>("accelerationPlot");
  // 1500 scans at 5 kHz: the live curves reach 300 ms from the first scan.
  ASSERT_TRUE(waitUntil([&] {
    const auto p1 = pressure->curvePoints("P1");
    return !p1.empty() && p1.back().x() >= 299.0;
  }));
  EXPECT_EQ(rig.bannerState(), "Acquiring");
  EXPECT_FALSE(pressure->curvePoints("P2").empty());
  EXPECT_FALSE(acceleration->curvePoints("acceleration").empty());
  EXPECT_GE(pressure->curvePoints("P1").front().x(), 0.0) << "from the first scan";
  EXPECT_NEAR(pressure->curvePoints("P1").front().y(), 45.0, 3.0) << "psig";
  EXPECT_TRUE(rig.child<Plot>("velocityPlot")->curveNames().isEmpty());
  rig.backend().release();
  ASSERT_TRUE(rig.waitForBanner(ShotState::Done));
  EXPECT_LT(pressure->curvePoints("P1").front().x(), 0.0) << "the result is from T0";
  EXPECT_GT(rig.liveFrames, 1);
}

// Non-zero anomaly counters are highlighted and named: an overrun of the simulated board.
TEST_F(ShotScreenTest, OverrunIsHighlightedInTheCounters) {
  const test::ExpectedWarnings warnings;  // the overrun is logged
  ShotRig rig;
  QSignalSpy stored(&rig.screen(), &ShotScreen::runStored);
  ASSERT_TRUE(rig.armShot());
  rig.onWorker([&] { rig.sim().settings().transport.overrunAtScan = 1200; });
  rig.click("fire");
  ASSERT_TRUE(rig.waitForBanner(ShotState::Safe));
  ASSERT_TRUE(waitUntil([&] { return stored.count() == 1; }));
  auto* counters = rig.child<QTableWidget>("counters");
  ASSERT_TRUE(waitUntil([&] { return rowOf(*counters, "overruns") >= 0; }));
  const int row = rowOf(*counters, "overruns");
  EXPECT_EQ(counters->item(row, 1)->text(), "1");
  EXPECT_EQ(counters->item(row, 0)->background().color(), QColor(0xc6, 0x28, 0x28));
  EXPECT_EQ(counters->item(row, 1)->background().color(), QColor(0xc6, 0x28, 0x28));
  const int scans = rowOf(*counters, "scans");
  ASSERT_GE(scans, 0);
  EXPECT_NE(counters->item(scans, 0)->background().color(), QColor(0xc6, 0x28, 0x28));
  EXPECT_TRUE(rig.label("anomalies")->isVisible());
  EXPECT_NE(rig.label("anomalies")->text().indexOf("overruns = 1"), -1);
  // The banner says what happened and what to do, in the fault colour.
  const QString banner = plain(rig.label("banner"));
  EXPECT_NE(banner.indexOf("fault"), -1) << banner.toStdString();
  EXPECT_NE(rig.label("banner")->styleSheet().indexOf("#ef6c00"), -1);
}

// On a 1366 × 768 laptop the screen fits: everything scrolls or splits instead of growing.
TEST_F(ShotScreenTest, FitsASmallLaptopScreen) {
  ShotRig rig;
  const QSize minimum = rig.screen().minimumSizeHint();
  EXPECT_LE(minimum.width(), 1366);
  EXPECT_LE(minimum.height(), 600) << "room for the window frame, tabs and the log dock";
  rig.screen().resize(1280, 600);
  QCoreApplication::processEvents();
  for (const char* name : {"check", "arm", "fire", "abort", "banner"}) {
    auto* w = rig.child<QWidget>(name);
    const QRect r(w->mapTo(&rig.screen(), QPoint(0, 0)), w->size());
    EXPECT_TRUE(rig.screen().rect().contains(r)) << name;
  }
}

// A realtime-paced shot, as the GUI runs it: counts the live frames (printed, not asserted:
// no wall-clock assertion in a test).
TEST_F(ShotScreenTest, RealtimeShotLiveFrameRate) {
  test::ShotRigOptions options;
  options.pace = "realtime";
  ShotRig rig(options);
  ASSERT_TRUE(rig.armShot());
  QElapsedTimer timer;
  qint64 first = -1, last = -1;
  int frames = 0;
  QObject::connect(
      &rig.worker(), &ShotWorker::liveFrame, &rig.screen(),
      [&](const LiveFrame&) {
        if (first < 0)
          first = timer.elapsed();
        last = timer.elapsed();
        ++frames;
      },
      Qt::QueuedConnection);
  timer.start();
  rig.click("fire");
  ASSERT_TRUE(rig.waitForBanner(ShotState::Done));
  EXPECT_GT(frames, 1);
  const double fps = last > first ? 1000.0 * (frames - 1) / static_cast<double>(last - first) : 0;
  std::cout << "live frames: " << frames << " over " << (last - first) << " ms = " << fps
            << " per second\n";
  ::testing::Test::RecordProperty("live_frames_per_second", std::to_string(fps));
}

TEST(ShotScreenCounters, OnlyNonZeroAnomaliesAreHighlighted) {
  test::guiApplication();
  QTableWidget table(0, 2);
  const QStringList anomalies = fillCountersTable(table, {{"scans", 3000},
                                                          {"partial_reads", 12},
                                                          {"overruns", 0},
                                                          {"saturated.P2", 7},
                                                          {"chunks_not_journaled", 2},
                                                          {"read_errors", 0}});
  EXPECT_EQ(anomalies, QStringList({"chunks_not_journaled = 2", "saturated.P2 = 7"}));
  ASSERT_EQ(table.rowCount(), 6);
  for (int r = 0; r < table.rowCount(); ++r) {
    const QString name = table.item(r, 0)->text();
    const bool red = table.item(r, 0)->background().color() == QColor(0xc6, 0x28, 0x28);
    EXPECT_EQ(red, name == "saturated.P2" || name == "chunks_not_journaled") << name.toStdString();
  }
}

}  // namespace
}  // namespace ats::gui
