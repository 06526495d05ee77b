#pragma once

// The QApplication of the GUI tests (offscreen: QT_QPA_PLATFORM=offscreen is set by CTest and
// here when absent), and a wait for a condition that processes events meanwhile.

#include <chrono>
#include <functional>

#include <QApplication>
#include <QElapsedTimer>
#include <QTest>

#include "gui/shot_worker.h"

namespace ats::test {

/// The one QApplication, made on first use (tests run on the main thread). Never destroyed:
/// tearing it down among the exit-time statics crashes in Qwt's QDesktopWidget.
inline QApplication& guiApplication() {
  static int argc = 1;
  static char name[] = "gui_tests";
  static char* argv[] = {name, nullptr};
  if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM"))
    qputenv("QT_QPA_PLATFORM", "offscreen");
  static QApplication& app = *new QApplication(argc, argv);
  static const bool registered = [] {
    gui::registerShotTypes();
    return true;
  }();
  (void)registered;
  return app;
}

/// Processes events until `condition` holds or `limit` passes (then false). The limit is a
/// safety net against a hung test, not a timing assertion.
inline bool waitUntil(const std::function<bool()>& condition,
                      std::chrono::milliseconds limit = std::chrono::seconds(60)) {
  QElapsedTimer timer;
  timer.start();
  while (!condition()) {
    if (timer.elapsed() > limit.count())
      return false;
    QTest::qWait(5);
  }
  return true;
}

}  // namespace ats::test
