#pragma once

// The simulated rig wired to a ShotController as the composition roots wire it, with a clock
// the test moves, the rig behind an InstrumentedBackend, and a scratch database.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "daq/rig_file.h"
#include "hw_sim/sim_backend.h"
#include "hw_sim/sim_settings.h"
#include "rig/shot_controller.h"
#include "rig/shot_setup.h"
#include "tests/db/sample_run.h"
#include "tests/rig/instrumented_backend.h"
#include "tests/support/cases.h"

namespace ats::test {

/// A clock that moves only when told.
struct ManualClock {
  std::chrono::steady_clock::time_point now{};
  void advance(std::chrono::duration<double> by) {
    now += std::chrono::duration_cast<std::chrono::steady_clock::duration>(by);
  }
};

inline daq::RigFile fastSimRig(std::uint64_t seed) {
  daq::RigFile rig = daq::loadRigFile(configPath("sim.rig.json"));
  rig.sim["pace"] = "fast";
  rig.sim["seed"] = seed;
  return rig;
}

inline rig::ShotSetup shippedSetup() {
  rig::ShotSetup setup = rig::loadSetupFile(configPath("bag_a_ats.setup.json"));
  setup.operatorName = "ci";
  return setup;
}

/// One simulated rig and its controller. `shortShot` trims the timing (20 ms pre-trigger,
/// 150 ms after the fire, 10 ms pulse, 50 ms misfire window, 20 ms baseline) for tests that
/// fire many shots.
class SimulatedShot {
 public:
  explicit SimulatedShot(const std::string& databasePath, std::uint64_t seed = 1,
                         bool shortShot = false, db::JournalOptions journal = {})
      : SimulatedShot(databasePath, rigFor(seed, shortShot), std::move(journal), true) {}

  /// A rig already read (`rigFor`), for many shots; `report`: write the HTML report.
  SimulatedShot(const std::string& databasePath, daq::RigFile rig, db::JournalOptions journal,
                bool report)
      : rig_(std::move(rig)),
        sim_(rig_, hw_sim::parseSimSettings(rig_)),
        backend_(sim_),
        databasePath_(databasePath) {
    rig::ControllerOptions options;
    options.databasePath = databasePath;
    if (report)
      options.reportDirectory =
          (std::filesystem::path(databasePath).parent_path() / "reports").string();
    options.prepareRig = [this](const rig::ShotSetup&, const model::Case& shot) {
      sim_.setNominalCase(prepare ? prepare(shot) : shot);
    };
    options.clock = [this] { return clock.now; };
    options.today = [this] { return today; };
    options.journal = std::move(journal);
    options.onStateChanged = [this](rig::ShotState s) { states.push_back(s); };
    controller_ = std::make_unique<rig::ShotController>(backend_, rig_, options);
    backend_.mayRaise = [this] { return controller_->state() == rig::ShotState::Firing; };
  }

  rig::ShotController& controller() { return *controller_; }
  hw_sim::SimBackend& sim() { return sim_; }
  InstrumentedBackend& backend() { return backend_; }
  const daq::RigFile& rig() const { return rig_; }
  /// Ends the controller (its destructor's way out) while the rig lives on.
  void destroyController() { controller_.reset(); }

  /// Polls (waiting on the acquisition in between) until the shot leaves `state`'s phase.
  void pollWhile(rig::ShotState state) {
    while (controller_->state() == state && !controller_->terminal()) {
      controller_->poll();
      controller_->waitForProgress(std::chrono::milliseconds(20));
    }
  }
  void runToEnd() {
    while (!controller_->terminal()) {
      const rig::ShotState before = controller_->state();
      controller_->poll();
      if (controller_->state() == before &&
          (before == rig::ShotState::Idle || before == rig::ShotState::Ready ||
           before == rig::ShotState::Armed))
        return;  // waits for a command
      controller_->waitForProgress(std::chrono::milliseconds(20));
    }
  }
  /// Setup → check → arm → fire → end, with the shipped setup.
  void fireShippedShot() {
    controller_->setSetup(shippedSetup());
    controller_->check();
    pollWhile(rig::ShotState::Checking);
    controller_->arm();
    controller_->fire();
    runToEnd();
  }

  ManualClock clock;
  std::string today = "2026-12-12";
  std::vector<rig::ShotState> states;
  /// Changes what the rig is set up to (e.g. a reservoir not filled to the setpoint).
  std::function<model::Case(model::Case)> prepare;

  static daq::RigFile rigFor(std::uint64_t seed, bool shortShot) {
    daq::RigFile rig = fastSimRig(seed);
    if (shortShot) {
      rig.ai.pretriggerS = 0.02;
      rig.ai.posttriggerS = 0.15;
      rig.fire.pulseS = 0.01;
      rig.limits.misfireWindowS = 0.05;
      rig.limits.baselineS = 0.02;
    }
    return rig;
  }

 private:
  daq::RigFile rig_;
  hw_sim::SimBackend sim_;
  InstrumentedBackend backend_;
  std::string databasePath_;
  std::unique_ptr<rig::ShotController> controller_;
};

}  // namespace ats::test
