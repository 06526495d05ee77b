// The safety property of the shot (issue 6): 100 000 random sequences of user commands, timeouts
// and injected faults against the simulated rig. In none may the fire line go high outside
// Firing; in every one it is low at the end, and what was acquired is in the database with a
// status that tells what happened.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <random>
#include <sstream>

#include "db/database.h"
#include "db/run_store.h"
#include "model/log.h"
#include "tests/rig/shot_fixture.h"

namespace ats::rig {
namespace {

using test::InstrumentedBackend;
using test::SimulatedShot;

constexpr int kShards = 20;
constexpr int kSequencesPerShard = 5000;  // 100 000 in all
constexpr int kMaxActions = 24;

enum class Fault {
  None,
  Overrun,
  DeviceLoss,
  Misfire,
  StuckSensor,
  DeadSensor,
  SaturatedSensor,
  SlowConsumer,
  JournalDiskFull,
  BackendThrows,
};
constexpr int kFaultKinds = 10;

enum class Action {
  Setup,
  BadSetup,
  Check,
  Acknowledge,
  Arm,
  Disarm,
  Fire,
  Abort,
  RequestAbort,
  Reset,
  Poll,
  Wait,
  AdvanceClock,
  InjectFault,
  Destroy,
};
constexpr int kActionKinds = 15;

const char* name(Action a) {
  static const char* names[] = {"setup",  "bad-setup", "check",         "acknowledge",   "arm",
                                "disarm", "fire",      "abort",         "request-abort", "reset",
                                "poll",   "wait",      "advance-clock", "inject-fault",  "destroy"};
  return names[static_cast<int>(a)];
}

/// What one sequence does, for the failure message (the seed repeats it).
struct Trace {
  std::ostringstream text;
  template <typename T>
  Trace& operator<<(const T& v) {
    text << v;
    return *this;
  }
};

class Sequence {
 public:
  Sequence(std::uint64_t seed, const std::string& databasePath, const daq::RigFile& rigTemplate,
           const ShotSetup& setup, db::RunStore& store)
      : rng_(seed), setup_(setup), store_(store) {
    daq::RigFile rig = rigTemplate;
    rig.sim["seed"] = seed;
    fault_ = static_cast<Fault>(pick(kFaultKinds));
    db::JournalOptions journal;
    if (fault_ == Fault::JournalDiskFull) {
      journal.onConnectionOpened = [](db::Connection& c) {
        c.execute("PRAGMA max_page_count = " +
                  std::to_string(c.scalarInteger("PRAGMA page_count") + 1));
      };
    }
    shot_ = std::make_unique<SimulatedShot>(databasePath, rig, journal, false);
    trace_ << "seed " << seed << ", fault " << static_cast<int>(fault_) << ":";
    if (pick(2) == 0)
      injectFault();  // before anything runs; else at a random moment
  }

  /// Runs the actions, checking after each that the line is low outside Firing.
  void run() {
    const int actions = 1 + pick(kMaxActions);
    for (int i = 0; i < actions && !destroyed_; ++i) {
      const Action a = nextAction();
      trace_ << " " << name(a);
      try {
        perform(a);
      } catch (const std::exception& e) {
        ADD_FAILURE() << trace() << ": a command threw: " << e.what();
        return;
      }
      checkLineLowOutsideFiring();
      if (::testing::Test::HasFailure())
        return;
    }
  }

  /// Ends the sequence as an operator would (abort unless it is over) and checks the end.
  void finishAndVerify() {
    if (destroyed_)
      return;
    ShotController& c = shot_->controller();
    try {
      if (!c.terminal())
        c.abort("end of the sequence");
    } catch (const std::exception& e) {
      FAIL() << trace() << ": abort threw: " << e.what();
    }
    ASSERT_TRUE(c.terminal()) << trace();
    EXPECT_EQ(shot_->backend().violations.load(), 0) << trace();
    EXPECT_FALSE(shot_->backend().lineActive.load()) << trace();
    EXPECT_FALSE(shot_->sim().fireLineActive()) << trace();
    verifyRun();
  }

  std::string trace() const { return trace_.text.str(); }
  int runsVerified() const { return runsVerified_; }

 private:
  /// The shot that just ended: everything acquired is in the database with the status its
  /// outcome says; then the run is deleted (the shard's database stays small).
  void verifyRun() {
    ShotController& c = shot_->controller();
    if (!c.terminal() || !c.runId() || verified_)
      return;
    verified_ = true;
    ASSERT_TRUE(c.recordStored()) << trace() << ": " << c.message();
    const db::RunRecord stored = store_.load(*c.runId());
    const db::RunRecord& acquired = *c.record();
    // What crossed the backend, counted independently of the controller, is what is stored.
    EXPECT_EQ(stored.scanCount(), shot_->backend().scansDelivered()) << trace();
    EXPECT_EQ(stored.scanCount(), acquired.scanCount()) << trace();
    EXPECT_EQ(static_cast<std::int64_t>(acquired.scanCount()), acquired.counters.at("scans"))
        << trace();
    for (std::size_t ch = 0; ch < stored.channels.size(); ++ch)
      EXPECT_EQ(stored.channels[ch].raw, acquired.channels[ch].raw) << trace();
    EXPECT_EQ(stored.status, expectedStatus(c.outcome(), stored.status)) << trace();
    if (stored.status == db::RunStatus::Complete) {
      EXPECT_EQ(stored.scanCount(), c.shotScansExpected()) << trace();
      // Complete only if the diaphragm really ruptured (the simulator's truth).
      const hw_sim::RigSimulator* truth = shot_->sim().currentShot();
      EXPECT_TRUE(truth != nullptr && truth->ruptureScan().has_value()) << trace();
    }
    store_.remove(*c.runId());
    ++runsVerified_;
  }

  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }

  /// Half the time what moves the shot on from its state, else any action (destroying the
  /// controller only rarely: it ends the sequence).
  Action nextAction() {
    if (pick(2) == 0) {
      const auto a = static_cast<Action>(pick(kActionKinds));
      return a != Action::Destroy || pick(8) == 0 ? a : Action::Poll;
    }
    ShotController& c = shot_->controller();
    switch (c.state()) {
      case ShotState::Idle:
        return setupGiven_ ? Action::Check : Action::Setup;
      case ShotState::Ready:
        return c.checklist().needsAcknowledgement() ? Action::Acknowledge : Action::Arm;
      case ShotState::Armed:
        return Action::Fire;
      case ShotState::Done:
      case ShotState::Safe:
        return Action::Reset;
      default:
        return pick(2) == 0 ? Action::Poll : Action::Wait;
    }
  }

  void perform(Action a) {
    ShotController& c = shot_->controller();
    switch (a) {
      case Action::Setup:
        setupGiven_ = c.setSetup(setup_).accepted || setupGiven_;
        break;
      case Action::BadSetup: {
        ShotSetup bad = setup_;
        bad.reservoirPressureGaugePa = 10 * shot_->rig().limits.maxReservoirPressureGaugePa;
        setupGiven_ = c.setSetup(bad).accepted || setupGiven_;
        break;
      }
      case Action::Check:
        c.check();
        break;
      case Action::Acknowledge:
        c.acknowledgeWarnings("property test");
        break;
      case Action::Arm:
        c.arm();
        break;
      case Action::Disarm:
        c.disarm();
        break;
      case Action::Fire:
        c.fire();
        break;
      case Action::Abort:
        c.abort("random abort");
        break;
      case Action::RequestAbort:  // as a signal would: the next command or poll acts on it
        c.requestAbort();
        break;
      case Action::Reset:
        verifyRun();
        if (c.reset())
          verified_ = false;  // a new shot may begin (its run may even reuse the id)
        break;
      case Action::Poll:
        for (int k = 1 + pick(3); k > 0; --k)
          c.poll();
        break;
      case Action::Wait:
        c.waitForProgress(std::chrono::milliseconds(20));
        c.poll();
        break;
      case Action::AdvanceClock:
        shot_->clock.advance(
            std::chrono::duration<double>(std::uniform_real_distribution<double>(0, 40)(rng_)));
        c.poll();
        break;
      case Action::InjectFault:
        injectFault();
        break;
      case Action::Destroy:
        destroy();
        break;
    }
  }

  /// The controller goes away (the window closed, the program ends) wherever it was: the line
  /// must end low and the run stored, not left `acquiring`.
  void destroy() {
    const std::optional<std::int64_t> run = shot_->controller().runId();
    shot_->destroyController();
    destroyed_ = true;
    EXPECT_FALSE(shot_->backend().lineActive.load()) << trace();
    EXPECT_FALSE(shot_->sim().fireLineActive()) << trace();
    if (!run || verified_)
      return;  // no run, or already checked and deleted (a reset was refused after it)
    const db::RunRecord stored = store_.load(*run);
    EXPECT_NE(stored.status, db::RunStatus::Acquiring) << trace();
    EXPECT_EQ(stored.scanCount(), shot_->backend().scansDelivered()) << trace();
    store_.remove(*run);
    ++runsVerified_;
  }

  /// Applies the sequence's fault: to the rig for the next acquisition started, or to the
  /// backend from now on.
  void injectFault() {
    hw_sim::SimSettings& s = shot_->sim().settings();
    const auto scan = [&] { return static_cast<std::uint64_t>(1 + pick(900)); };
    switch (fault_) {
      case Fault::None:
      case Fault::JournalDiskFull:
        break;
      case Fault::Overrun:
        s.transport.overrunAtScan = scan();
        break;
      case Fault::DeviceLoss:
        s.transport.deviceLossAtScan = scan();
        break;
      case Fault::Misfire:
        s.rig.faults.misfire = true;
        break;
      case Fault::StuckSensor:
        s.rig.faults.stuckSensor = daq::ChannelRole::TargetAcceleration;
        s.rig.faults.stuckFromScan = scan();
        break;
      case Fault::DeadSensor:
        s.rig.faults.deadSensor = daq::ChannelRole::BagPressure;
        break;
      case Fault::SaturatedSensor:
        s.rig.faults.saturatedSensor = daq::ChannelRole::BagPressure;
        break;
      case Fault::SlowConsumer:
        s.transport.slowConsumer = true;
        break;
      case Fault::BackendThrows: {
        const auto call = static_cast<InstrumentedBackend::Call>(pick(9));
        shot_->backend().throwAt(call, 1 + pick(call == InstrumentedBackend::Call::Read ? 40 : 3));
        break;
      }
    }
    trace_ << " [fault injected]";
  }

  void checkLineLowOutsideFiring() {
    if (destroyed_)
      return;
    const ShotState s = shot_->controller().state();
    if (s != ShotState::Firing) {
      EXPECT_FALSE(shot_->backend().lineActive.load())
          << trace() << ": the line is high in " << toString(s);
    }
    EXPECT_EQ(shot_->backend().violations.load(), 0) << trace();
  }

  /// The status the run must have after `outcome`. An abort requested while the run was being
  /// finalized leaves complete data, stored as such.
  static db::RunStatus expectedStatus(ShotOutcome outcome, db::RunStatus stored) {
    switch (outcome) {
      case ShotOutcome::Complete:
        return db::RunStatus::Complete;
      case ShotOutcome::Aborted:
        return stored == db::RunStatus::Complete ? stored : db::RunStatus::Aborted;
      case ShotOutcome::Misfire:
        return db::RunStatus::Misfire;
      case ShotOutcome::Fault:
        return db::RunStatus::Fault;
      case ShotOutcome::None:
        break;
    }
    return db::RunStatus::Acquiring;  // never right: an ended run is not acquiring
  }

  std::mt19937_64 rng_;
  ShotSetup setup_;
  db::RunStore& store_;
  int runsVerified_ = 0;
  Fault fault_ = Fault::None;
  bool setupGiven_ = false;
  bool destroyed_ = false;
  bool verified_ = false;  // this shot's run (a refused reset leaves it the current one)
  std::unique_ptr<SimulatedShot> shot_;
  Trace trace_;
};

/// The shard's database, in memory-backed /dev/shm where there is one: every sequence opens
/// and closes it, and each last close checkpoints the WAL with an fsync that a disk makes
/// slow (4 ms against 0.1 ms) without making the test any stronger.
class ShardDirectory {
 public:
  explicit ShardDirectory(int shard) {
    const std::filesystem::path shm = "/dev/shm";
    const std::filesystem::path base =
        std::filesystem::is_directory(shm) ? shm : std::filesystem::temp_directory_path();
    dir_ = base / ("ats_shot_property_" + std::to_string(shard) + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~ShardDirectory() { std::filesystem::remove_all(dir_); }
  ShardDirectory(const ShardDirectory&) = delete;
  ShardDirectory& operator=(const ShardDirectory&) = delete;
  std::string path() const { return (dir_ / "runs.sqlite").string(); }

 private:
  std::filesystem::path dir_;
};

class ShotProperty : public ::testing::TestWithParam<int> {
 protected:
  ShardDirectory dir_{GetParam()};
};

/// Silences the loggers for the property test: the faults of thousands of sequences would log
/// a million lines; what the test asserts is the state of the rig and the database.
class QuietLogs {
 public:
  QuietLogs() { log::setLevel(spdlog::level::off); }
  ~QuietLogs() { log::setLevel(spdlog::level::info); }
  QuietLogs(const QuietLogs&) = delete;
  QuietLogs& operator=(const QuietLogs&) = delete;
};

TEST_P(ShotProperty, TheLineIsHighOnlyInFiringAndEveryAcquiredScanIsStored) {
  const QuietLogs quiet;
  const daq::RigFile rig = SimulatedShot::rigFor(1, true);
  const ShotSetup setup = test::shippedSetup();
  db::Database database = db::Database::open(dir_.path());
  db::RunStore store(database);
  int runs = 0;
  for (int i = 0; i < kSequencesPerShard; ++i) {
    const auto seed = static_cast<std::uint64_t>(GetParam()) * kSequencesPerShard + i;
    Sequence sequence(seed, dir_.path(), rig, setup, store);
    sequence.run();
    sequence.finishAndVerify();
    runs += sequence.runsVerified();
    if (HasFailure())
      FAIL() << "first failing sequence: " << sequence.trace();
  }
  // The sequences fire often enough to mean something (a few thousand shots per shard), and
  // nothing is left behind: every run was verified and deleted.
  EXPECT_GT(runs, kSequencesPerShard / 10);
  EXPECT_EQ(store.count({}), 0);
}

INSTANTIATE_TEST_SUITE_P(Shards, ShotProperty, ::testing::Range(0, kShards));

}  // namespace
}  // namespace ats::rig
