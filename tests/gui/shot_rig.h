#pragma once

// The simulated rig behind a ShotWorker on its own thread and the technician's ShotScreen on
// top, wired as gui/main.cpp wires them, for the shot screen's GUI tests: the rig behind an
// InstrumentedBackend (the acquisition can be held at a scan, every raise of the fire line is
// checked against the worker's state), a scratch database, the shipped setup.

#include <algorithm>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <QCoreApplication>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QTableWidget>
#include <QThread>
#include <QVariant>

#include "daq/rig_file.h"
#include "gui/shot_screen.h"
#include "gui/shot_worker.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"
#include "rig/shot_controller.h"
#include "rig/shot_setup.h"
#include "tests/db/sample_run.h"
#include "tests/gui/gui_fixture.h"
#include "tests/rig/instrumented_backend.h"
#include "tests/rig/shot_fixture.h"
#include "tests/support/cases.h"

namespace ats::test {

struct ShotRigOptions {
  std::string pace = "fast";  ///< "realtime" paces the simulated board to the wall clock
  std::string today;          ///< the controller's date (calibration due dates); empty: today
  /// Changes the rig file before anything uses it.
  std::function<void(daq::RigFile&)> tweakRig;
};

class ShotRig {
 public:
  explicit ShotRig(const ShotRigOptions& options = {})
      : rig_(loadRig(options)), sim_(rig_, hw_sim::parseSimSettings(rig_)), backend_(sim_) {
    rig::ControllerOptions controller;
    controller.databasePath = dir_.path();
    controller.reportDirectory = dir_.path("reports");
    controller.prepareRig = [this](const rig::ShotSetup&, const model::Case& c) {
      sim_.setNominalCase(c);
    };
    if (!options.today.empty())
      controller.today = [today = options.today] { return today; };
    worker_ = new gui::ShotWorker(backend_, rig_, controller);
    backend_.mayRaise = [this] { return worker_->state() == rig::ShotState::Firing; };
    worker_->moveToThread(&thread_);
    QObject::connect(&thread_, &QThread::started, worker_, &gui::ShotWorker::start);
    QObject::connect(
        worker_, &gui::ShotWorker::stateChanged, &probe_,
        [this](rig::ShotState s) { states.push_back(s); }, Qt::QueuedConnection);
    QObject::connect(
        worker_, &gui::ShotWorker::liveFrame, &probe_,
        [this](const gui::LiveFrame&) { ++liveFrames; }, Qt::QueuedConnection);
    thread_.start();
    screen_ = std::make_unique<gui::ShotScreen>(*worker_, rig_, shippedSetup());
    screen_->resize(1366, 768);
    screen_->show();
    (void)QTest::qWaitForWindowExposed(screen_.get());
  }

  ~ShotRig() {
    screen_.reset();
    backend_.release();
    QMetaObject::invokeMethod(worker_, &gui::ShotWorker::stop, Qt::BlockingQueuedConnection);
    thread_.quit();
    thread_.wait();
    delete worker_;
  }

  ShotRig(const ShotRig&) = delete;
  ShotRig& operator=(const ShotRig&) = delete;

  gui::ShotScreen& screen() { return *screen_; }
  gui::ShotWorker& worker() { return *worker_; }
  hw_sim::SimBackend& sim() { return sim_; }
  InstrumentedBackend& backend() { return backend_; }
  const daq::RigFile& rig() const { return rig_; }
  std::string databasePath() const { return dir_.path(); }

  /// The screen's widget `name` of type T (a test failure, and nullptr, if there is none).
  template <typename T>
  T* child(const char* name) {
    T* widget = screen_->findChild<T*>(name);
    if (widget == nullptr)
      ADD_FAILURE() << "the shot screen has no " << name;
    return widget;
  }
  QPushButton* button(const char* name) { return child<QPushButton>(name); }
  QLineEdit* field(const char* name) { return child<QLineEdit>(name); }
  QLabel* label(const char* name) { return child<QLabel>(name); }

  /// The state word the banner shows ("Idle", "ARMED", …).
  QString bannerState() { return label("banner")->property("state").toString(); }
  /// Processes events until the banner shows `state` (false if it never does).
  bool waitForBanner(rig::ShotState state) {
    return waitUntil([&] { return bannerState() == rig::toString(state); });
  }

  /// Runs `f` on the worker's thread and waits for it (the simulator is not thread-safe).
  void onWorker(const std::function<void()>& f) {
    QMetaObject::invokeMethod(worker_, f, Qt::BlockingQueuedConnection);
  }
  /// Returns once the worker has carried out every command sent before, and the signals it
  /// sent meanwhile have reached the screen.
  void sync() {
    onWorker([] {});
    QCoreApplication::processEvents();
    QCoreApplication::processEvents();
  }

  /// Clicks `name` with the mouse (a disabled button ignores it, as it would a user's click).
  void click(const char* name) {
    if (QPushButton* b = button(name))
      QTest::mouseClick(b, Qt::LeftButton);
  }
  /// Types `text` into the field `name`, replacing what it held.
  void type(const char* name, const QString& text) {
    if (QLineEdit* edit = field(name)) {
      edit->setFocus();
      edit->selectAll();
      QTest::keyClick(edit, Qt::Key_Backspace);
      QTest::keyClicks(edit, text);
    }
  }

  /// Check → Ready with the form as it is: a new checklist run and shown. The baseline is held
  /// until the screen has seen Checking, so each check is seen to start before it ends (the
  /// fast-paced baseline can otherwise end inside the check command itself).
  bool checkToReady() {
    const std::size_t before = states.size();
    backend_.holdAt(10);
    click("check");
    const bool checking = waitUntil([&] {
      return std::find(states.begin() + static_cast<std::ptrdiff_t>(before), states.end(),
                       rig::ShotState::Checking) != states.end();
    });
    backend_.release();
    auto* checklist = child<QTableWidget>("checklist");
    return checking && waitUntil([&] {
             return bannerState() == rig::toString(rig::ShotState::Ready) &&
                    checklist->rowCount() > 0;
           });
  }
  /// Check → Ready → Arm → ARMED.
  bool armShot() {
    if (!checkToReady())
      return false;
    click("arm");
    return waitForBanner(rig::ShotState::Armed);
  }

  /// The states the worker published, in order (delivered to this thread).
  std::vector<rig::ShotState> states;
  int liveFrames = 0;

 private:
  static daq::RigFile loadRig(const ShotRigOptions& options) {
    guiApplication();  // before any QObject of the rig
    daq::RigFile rig = daq::loadRigFile(configPath("sim.rig.json"));
    rig.sim["pace"] = options.pace;
    if (options.tweakRig)
      options.tweakRig(rig);
    return rig;
  }

  db::test::ScratchDir dir_;
  daq::RigFile rig_;
  hw_sim::SimBackend sim_;
  InstrumentedBackend backend_;
  QThread thread_;
  gui::ShotWorker* worker_ = nullptr;
  QObject probe_;  ///< receives the worker's signals for the test, on this thread
  std::unique_ptr<gui::ShotScreen> screen_;
};

}  // namespace ats::test
