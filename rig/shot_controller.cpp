#include "rig/shot_controller.h"

#include <ctime>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "daq/error.h"
#include "db/database.h"
#include "db/run_store.h"
#include "model/error.h"
#include "model/log.h"
#include "rig/run_channels.h"
#include "rig/rupture_detector.h"

namespace ats::rig {
namespace {

using Clock = std::chrono::steady_clock;

/// How long an abort or a fault waits for the acquisition thread to drive the line safe and end
/// (it checks every read timeout, 20 ms by default).
constexpr auto kStopTimeout = std::chrono::seconds(5);
/// No scan for this long while the shot runs: the device has stalled.
constexpr auto kStallTimeout = std::chrono::seconds(2);
/// Bytes a shot writes per sample: the journal's copy and the finalized BLOB.
constexpr std::uint64_t kStoredBytesPerSample = 2 * sizeof(std::uint32_t);

std::shared_ptr<spdlog::logger> logger() {
  return log::get("rig");
}

std::string localDate() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char text[16];
  std::strftime(text, sizeof text, "%Y-%m-%d", &local);
  return text;
}

std::string seconds(double s) {
  return fmt::format("{:g} s", s);
}

std::string failedItems(const Checklist& checklist) {
  std::string list;
  for (const auto& item : checklist.items) {
    if (item.state != CheckState::Fail)
      continue;
    list += (list.empty() ? "" : "; ") + item.title + ": " + item.message;
  }
  return list;
}

}  // namespace

const char* toString(ShotState state) {
  switch (state) {
    case ShotState::Idle:
      return "Idle";
    case ShotState::Checking:
      return "Checking";
    case ShotState::Ready:
      return "Ready";
    case ShotState::Armed:
      return "ARMED";
    case ShotState::Firing:
      return "FIRING";
    case ShotState::Acquiring:
      return "Acquiring";
    case ShotState::Finalizing:
      return "Finalizing";
    case ShotState::Done:
      return "Done";
    case ShotState::Misfire:
      return "MISFIRE";
    case ShotState::Fault:
      return "FAULT";
    case ShotState::Safe:
      return "Safe";
  }
  return "?";
}

const char* toString(ShotOutcome outcome) {
  switch (outcome) {
    case ShotOutcome::None:
      return "none";
    case ShotOutcome::Complete:
      return "complete";
    case ShotOutcome::Aborted:
      return "aborted";
    case ShotOutcome::Misfire:
      return "misfire";
    case ShotOutcome::Fault:
      return "fault";
  }
  return "?";
}

/// The run being acquired. Destroyed in this order: the acquisition (whose chunk callback feeds
/// the journal and the detector) is owned by the controller and ended before this goes.
struct ShotController::Shot {
  model::Case shotCase;
  db::RunHeader header;
  std::vector<db::ChannelRecord> channels;
  std::unique_ptr<db::Journal> journal;
  std::unique_ptr<RuptureDetector> detector;
  std::uint64_t pretriggerScans = 0;
  std::uint64_t pulseScans = 0;
  std::uint64_t misfireWindowScans = 0;
  bool misfire = false;
  bool aborted = false;
  bool finalized = false;
  std::uint64_t lastScans = 0;
  Clock::time_point lastProgress{};
};

ShotController::ShotController(daq::Backend& backend, daq::RigFile rig, ControllerOptions options)
    : backend_(backend), rig_(std::move(rig)), options_(std::move(options)) {
  if (!options_.today)
    options_.today = localDate;
  if (!options_.clock)
    options_.clock = Clock::now;
}

ShotController::~ShotController() {
  if (acquisition_ && !acquisition_->finished())
    abort("the controller was closed during the shot");
  makeLineSafe();
  acquisition_.reset();  // before the journal its chunk callback feeds
}

bool ShotController::recordStored() const {
  return record_ && shot_ && shot_->finalized;
}

bool ShotController::terminal() const {
  const ShotState s = state();
  return s == ShotState::Done || s == ShotState::Safe;
}

// ---------------------------------------------------------------------------------------------
// Commands

CommandResult ShotController::refuse(const std::string& command, const std::string& why) {
  logger()->info("{} refused in {}: {}", command, toString(state()), why);
  return {false, why};
}

CommandResult ShotController::setSetup(ShotSetup setup) {
  const ShotState s = state();
  if (s != ShotState::Idle && s != ShotState::Ready)
    return refuse("setup",
                  std::string("the setup can be changed in Idle or Ready, not in ") + toString(s));
  setup_ = std::move(setup);
  setupGiven_ = true;
  checklist_ = {};
  if (s == ShotState::Ready)
    enter(ShotState::Idle, "setup changed: check again before arming");
  return {true, {}};
}

CommandResult ShotController::check() {
  const ShotState s = state();
  if (s != ShotState::Idle && s != ShotState::Ready)
    return refuse("check", std::string("checking starts from Idle or Ready, not ") + toString(s));
  if (!setupGiven_)
    return refuse("check", "there is no setup: enter one first");
  checklist_ = {};
  enter(ShotState::Checking, "pre-arm checklist: baseline acquisition");
  guarded([&] { startBaseline(); });
  return {true, {}};
}

CommandResult ShotController::acknowledgeWarnings(const std::string& by) {
  if (state() != ShotState::Ready)
    return refuse("acknowledge", "warnings are acknowledged in Ready");
  if (by.empty())
    return refuse("acknowledge", "say who acknowledges the warnings");
  if (!checklist_.needsAcknowledgement())
    return {true, {}};
  checklist_.acknowledgeWarnings(by, db::utcNow());
  event("acknowledge", "checklist warnings acknowledged by " + by);
  return {true, {}};
}

CommandResult ShotController::arm() {
  if (state() != ShotState::Ready)
    return refuse("arm", std::string("arming needs Ready, not ") + toString(state()));
  if (checklist_.blocksArming())
    return refuse("arm", "the checklist has a failing item: " + failedItems(checklist_));
  if (checklist_.needsAcknowledgement())
    return refuse("arm", "acknowledge the checklist's warnings first");
  if (!fireLineReadsSafe())
    return {false, message_};
  armedAt_ = options_.clock();
  enter(ShotState::Armed, "armed: fire within " + seconds(rig_.limits.armTimeoutS));
  return {true, {}};
}

CommandResult ShotController::disarm() {
  if (state() != ShotState::Armed)
    return refuse("disarm", "the rig is not armed");
  enter(ShotState::Ready, "disarmed");
  return {true, {}};
}

CommandResult ShotController::fire() {
  if (state() != ShotState::Armed)
    return refuse("fire", std::string("firing needs the rig armed, not ") + toString(state()));
  if (armTimedOut()) {
    enter(ShotState::Ready, "arming timed out: arm again");
    return refuse("fire", "arming timed out: arm again");
  }
  if (!fireLineReadsSafe())
    return {false, message_};
  guarded([&] { startShot(); });
  return {state() == ShotState::Firing, state() == ShotState::Firing ? std::string() : message_};
}

CommandResult ShotController::reset() {
  if (!terminal())
    return refuse("reset", "reset follows Done or Safe");
  acquisition_.reset();
  shot_.reset();
  checklist_ = {};
  events_.clear();
  runId_.reset();
  record_.reset();
  products_ = {};
  reportPath_.clear();
  message_.clear();
  hint_.clear();
  outcome_ = ShotOutcome::None;
  abortRequested_.store(false);
  enter(ShotState::Idle, "reset for the next shot");
  return {true, {}};
}

void ShotController::abort(const std::string& reason) {
  abortRequested_.store(false);
  guarded([&] { abortNow(reason); });
}

void ShotController::abortNow(const std::string& reason) {
  const ShotState s = state();
  event("abort", reason);
  if (s == ShotState::Done || s == ShotState::Safe) {
    makeLineSafe();
    return;
  }
  outcome_ = ShotOutcome::Aborted;
  if (shot_) {
    shot_->aborted = true;
    stopAcquisition();
    endShot();
    return;
  }
  stopAcquisition();
  acquisition_.reset();
  makeLineSafe();
  enter(ShotState::Safe, "aborted: " + reason);
}

// ---------------------------------------------------------------------------------------------
// Progress

ShotState ShotController::poll() {
  if (abortRequested_.load(std::memory_order_relaxed)) {
    abort("abort requested");
    return state();
  }
  guarded([&] {
    switch (state()) {
      case ShotState::Checking:
        if (acquisition_ == nullptr || acquisition_->finished())
          finishChecking();
        break;
      case ShotState::Armed:
        if (armTimedOut())
          enter(ShotState::Ready, "arming timed out after " + seconds(rig_.limits.armTimeoutS) +
                                      " without a fire: arm again");
        break;
      case ShotState::Firing:
      case ShotState::Acquiring:
      case ShotState::Misfire:
        if (shot_ && !shot_->finalized)
          pollShot();
        break;
      default:
        break;
    }
  });
  return state();
}

void ShotController::waitForProgress(std::chrono::milliseconds timeout) {
  if (acquisition_ && !acquisition_->finished())
    acquisition_->wait(timeout);
}

bool ShotController::armTimedOut() const {
  const auto limit = std::chrono::duration<double>(rig_.limits.armTimeoutS);
  return options_.clock() - armedAt_ >= limit;
}

// ---------------------------------------------------------------------------------------------
// Checking

void ShotController::startBaseline() {
  setupProblems_ = validateSetup(setup_, rig_.limits);
  if (setupProblems_.empty()) {
    shotCase_ = caseForSetup(setup_);
    if (options_.prepareRig)
      options_.prepareRig(setup_, *shotCase_);
  }
  baselineError_.reset();
  try {
    backend_.configureFireLine(rig_.fire.line);
    fireLineConfigured_ = true;
    const daq::ScanSetup scan = daq::negotiateScan(backend_, rig_, rig_.limits.baselineS);
    baselineScansExpected_ = scan.scanCount;
    daq::AcquisitionOptions options = options_.acquisition;
    options.onChunk = nullptr;
    acquisition_ =
        std::make_unique<daq::Acquisition>(backend_, scan, daq::scalingOf(rig_, scan),
                                           rig_.loopbackIndex(), loopbackThresholdV(), options);
    acquisition_->start();
  } catch (const daq::Error& e) {
    baselineError_ = std::string(e.what()) + (e.hint().empty() ? "" : ": " + e.hint());
    acquisition_.reset();
  }
}

void ShotController::finishChecking() {
  CheckInputs inputs;
  inputs.rig = &rig_;
  inputs.setup = &setup_;
  inputs.setupProblems = setupProblems_;
  inputs.daqError = baselineError_;
  inputs.baselineScansExpected = baselineScansExpected_;
  if (acquisition_) {
    const daq::AcquisitionOutcome end = acquisition_->outcome();
    if (end.end != daq::AcquisitionEnd::Completed)
      inputs.daqError = end.message + (end.hint.empty() ? "" : ": " + end.hint);
    inputs.scan = acquisition_->setup();
    inputs.baselineScansRead = acquisition_->scansRead();
    inputs.baseline = baselineOf(acquisition_->record(), acquisition_->scaling());
    shotScansExpected_ = daq::scansFor(rig_.ai.pretriggerS + rig_.ai.posttriggerS,
                                       acquisition_->setup().grantedRateHz());
    inputs.shotBytes =
        shotScansExpected_ * acquisition_->setup().channelCount() * kStoredBytesPerSample;
    acquisition_.reset();
  }
  if (inputs.daqError) {
    inputs.fireLineError = "not read: the DAQ failed";
  } else {
    try {
      inputs.fireLineActive = backend_.fireLineActive();
    } catch (const std::exception& e) {
      inputs.fireLineError = e.what();
    }
  }
  inputs.storage = checkStorage();
  inputs.today = options_.today();
  inputs.analysisCfc = options_.analysis.cfc;
  checklist_ = evaluateChecklist(inputs);
  baseline_ = inputs.baseline;
  for (const auto& item : checklist_.items) {
    event("check", item.title + ": " + toString(item.state) + " (" + item.value + ")" +
                       (item.message.empty() ? "" : ": " + item.message));
  }
  if (checklist_.blocksArming()) {
    enter(ShotState::Idle, "the checklist failed: fix what it says and check again");
    return;
  }
  enter(ShotState::Ready, checklist_.needsAcknowledgement()
                              ? "ready: acknowledge the warnings, then arm"
                              : "ready to arm");
}

/// The database is opened (checked, migrated, recovered) once per controller; each checklist
/// then only probes its free space and write lock.
StorageStatus ShotController::checkStorage() {
  try {
    openDatabase();
  } catch (const std::exception& e) {
    StorageStatus status;
    const auto* error = dynamic_cast<const ats::Error*>(&e);
    status.problem = std::string("the database cannot be opened: ") + e.what() +
                     (error && !error->hint().empty() ? ": " + error->hint() : "");
    return status;
  }
  return probeStorage(*database_);
}

void ShotController::openDatabase() {
  if (database_)
    return;
  const std::filesystem::path folder = std::filesystem::path(options_.databasePath).parent_path();
  if (!folder.empty())
    std::filesystem::create_directories(folder);
  database_ = std::make_unique<db::Database>(
      db::Database::open(options_.databasePath, db::OpenMode::ReadWrite));
}

double ShotController::loopbackThresholdV() const {
  const auto index = rig_.loopbackIndex();
  return index ? rig_.channels[*index].loopbackThresholdV : 1.0;
}

bool ShotController::fireLineReadsSafe() {
  try {
    if (!backend_.fireLineActive())
      return true;
    fault("the fire line reads back active while it should be low",
          "do not approach the rig: disconnect the plunger supply and check the DO wiring");
  } catch (const ats::Error& e) {
    fault(std::string("the fire line cannot be read back: ") + e.what(), e.hint());
  } catch (const std::exception& e) {
    fault(std::string("the fire line cannot be read back: ") + e.what(),
          "check the DAQ card; report this with the log of the shot");
  }
  return false;
}

// ---------------------------------------------------------------------------------------------
// The shot

void ShotController::startShot() {
  openDatabase();
  if (database_->readOnly())
    throw db::Error(db::Error::Kind::ReadOnly, "open", database_->report().quickCheckMessage,
                    database_->path(),
                    "the database failed its check and opened read-only: "
                    "back it up, then point --db or ATS_DB at a new file");
  auto shot = std::make_unique<Shot>();
  shot->shotCase = shotCase_ ? *shotCase_ : caseForSetup(setup_);
  const daq::ScanSetup scan = daq::negotiateScan(backend_, rig_);
  const std::vector<daq::ChannelScaling> scaling = daq::scalingOf(rig_, scan);
  const double rate = scan.grantedRateHz();
  shot->pretriggerScans = daq::scansFor(rig_.ai.pretriggerS, rate);
  shot->pulseScans = daq::scansFor(rig_.fire.pulseS, rate);
  shot->misfireWindowScans = daq::scansFor(rig_.limits.misfireWindowS, rate);
  shotScansExpected_ = scan.scanCount;

  db::RunHeader& header = shot->header;
  header.startedUtc = db::utcNow();
  header.operatorName = setup_.operatorName;
  header.rig = rigJson(rig_);
  header.setup = setupJson(setup_);
  header.sampleRateHz = rate;
  header.pretriggerScans = static_cast<std::int64_t>(shot->pretriggerScans);
  header.notes = setup_.notes;
  header.tags = setup_.tags;
  shot->channels = channelRecordsOf(rig_, scaling);
  header.uuid = db::newUuid();
  runId_ = db::RunStore(*database_).beginRun(header, shot->channels);
  shot_ = std::move(shot);
  shot_->journal =
      std::make_unique<db::Journal>(database_->path(), *runId_, scaling.size(), options_.journal);
  shot_->detector = std::make_unique<RuptureDetector>(scaling, baseline_);

  daq::AcquisitionOptions options = options_.acquisition;
  db::Journal* journal = shot_->journal.get();
  RuptureDetector* detector = shot_->detector.get();
  options.onChunk = [journal, detector](const daq::Chunk& chunk) {
    journal->submit(static_cast<std::int64_t>(chunk.firstScan), chunk.scans, chunk.samples);
    detector->feed(chunk);
  };
  acquisition_ = std::make_unique<daq::Acquisition>(backend_, scan, scaling, rig_.loopbackIndex(),
                                                    loopbackThresholdV(), options);
  shot_->lastProgress = options_.clock();
  enter(ShotState::Firing, "run " + std::to_string(*runId_) + ": fire after the " +
                               std::to_string(shot_->pretriggerScans) + "-scan pre-trigger");
  if (!acquisition_->scheduleFire(shot_->pretriggerScans, shot_->pulseScans))
    throw Error("scheduling the fire was refused", "report this: the acquisition had ended");
  acquisition_->start();
}

void ShotController::pollShot() {
  const daq::FireRecord fire = acquisition_->fire();
  if (state() == ShotState::Firing && fire.releaseScanEstimate && !acquisition_->fireLineDriven()) {
    const auto scan = static_cast<std::int64_t>(*fire.releaseScanEstimate);
    enter(ShotState::Acquiring, "fire pulse over: the line is low", scan);
  }
  if (state() == ShotState::Acquiring)
    detectMisfire(fire);
  if (acquisition_->finished()) {
    endShot();
    return;
  }
  watchForStall();
}

void ShotController::detectMisfire(const daq::FireRecord& fire) {
  const auto fireScan = fire.fireScan();
  if (!fireScan || shot_->detector->ruptureScan())
    return;
  if (acquisition_->scansRead() < *fireScan + shot_->misfireWindowScans)
    return;
  shot_->misfire = true;
  message_ = "misfire: no rupture within " + seconds(rig_.limits.misfireWindowS) +
             " of the fire. The reservoir is still pressurized (about " +
             pressureText(setup_.reservoirPressureGaugePa) + ")";
  hint_ =
      "do not approach the rig or open the reservoir: vent it through the bleed valve, "
      "then check the plunger and its gas supply";
  logger()->warn("{}: {}", message_, hint_);
  enter(ShotState::Misfire, message_ + ": " + hint_);
}

void ShotController::watchForStall() {
  const std::uint64_t scans = acquisition_->scansRead();
  const Clock::time_point now = options_.clock();
  if (scans != shot_->lastScans) {
    shot_->lastScans = scans;
    shot_->lastProgress = now;
    return;
  }
  if (now - shot_->lastProgress >= kStallTimeout) {
    fault("no data from the device for " +
              seconds(std::chrono::duration<double>(kStallTimeout).count()) + " during the shot",
          "check the DAQ card and its cable; the data acquired so far are kept");
  }
}

void ShotController::stopAcquisition() {
  if (!acquisition_ || acquisition_->finished())
    return;
  acquisition_->cancelFire();
  acquisition_->requestStop();
  if (!acquisition_->wait(kStopTimeout)) {
    logger()->critical(
        "the acquisition thread did not stop within {} s: the fire line may be active; "
        "disconnect the plunger supply",
        std::chrono::duration_cast<std::chrono::seconds>(kStopTimeout).count());
  }
}

db::RunStatus ShotController::endStatus() const {
  if (shot_->misfire)
    return db::RunStatus::Misfire;
  if (shot_->aborted)
    return db::RunStatus::Aborted;
  if (acquisition_->outcome().end != daq::AcquisitionEnd::Completed)
    return db::RunStatus::Fault;
  if (!shot_->detector->ruptureScan())
    return db::RunStatus::Misfire;
  return db::RunStatus::Complete;
}

void ShotController::endShot() {
  if (shot_->finalized)
    return;
  stopAcquisition();
  shot_->journal->close();
  makeLineSafe();
  const daq::AcquisitionOutcome end = acquisition_->outcome();
  const db::RunStatus status = endStatus();
  if (status == db::RunStatus::Fault) {
    message_ = end.message;
    hint_ = end.hint;
    event("fault", end.message + (end.hint.empty() ? "" : ": " + end.hint));
  } else if (status == db::RunStatus::Misfire && !shot_->misfire) {
    shot_->misfire = true;
    message_ = "misfire: no rupture seen after the fire; the reservoir is still pressurized";
    hint_ = "vent the reservoir through the bleed valve before approaching the rig";
    logger()->warn("{}: {}", message_, hint_);
    enter(ShotState::Misfire, message_ + ": " + hint_);
  }
  if (status == db::RunStatus::Complete)
    enter(ShotState::Finalizing, "storing and analysing the run");
  record_ = buildRecord(status);
  if (status == db::RunStatus::Complete) {
    products_ = computeProducts(*record_, shot_->shotCase, options_.analysis);
    if (products_.analysis)
      record_->t0Scan = static_cast<std::int64_t>(products_.analysis->t0.scan);
  }
  if (!storeRecord())
    return;
  switch (status) {
    case db::RunStatus::Complete:
      if (abortRequested_.exchange(false)) {
        outcome_ = ShotOutcome::Aborted;
        enter(ShotState::Safe,
              "aborted while finalizing: the run is stored, its analysis "
              "skipped (ats analyze " +
                  std::to_string(*runId_) + ")");
        break;
      }
      storeAndReport();
      outcome_ = ShotOutcome::Complete;
      enter(ShotState::Done, "run " + std::to_string(*runId_) + " stored and analysed");
      break;
    case db::RunStatus::Misfire:
      outcome_ = ShotOutcome::Misfire;
      enter(ShotState::Safe, "misfire stored: " + hint_);
      break;
    case db::RunStatus::Fault:
      outcome_ = ShotOutcome::Fault;
      enter(ShotState::Fault, message_);
      enter(ShotState::Safe, "the data acquired before the fault are stored");
      break;
    default:
      outcome_ = ShotOutcome::Aborted;
      enter(ShotState::Safe, "aborted: the data acquired so far are stored");
      break;
  }
  storeLateEvents();
}

/// The events after the run was finalized (its last transitions, the report) join it.
void ShotController::storeLateEvents() noexcept {
  try {
    db::RunStore store(*database_);
    for (std::size_t i = record_->events.size(); i < events_.size(); ++i) {
      store.addEvent(*runId_, events_[i]);
      record_->events.push_back(events_[i]);
    }
  } catch (const std::exception& e) {
    logger()->warn("run {}: its last events could not be stored: {}", *runId_, e.what());
  }
}

db::RunRecord ShotController::buildRecord(db::RunStatus status) {
  db::RunRecord record;
  record.id = *runId_;
  record.header = shot_->header;
  record.status = status;
  record.endedUtc = db::utcNow();
  record.channels = shot_->channels;
  record.checklist = checklist_.toJson();
  if (!acquisition_ || !acquisition_->finished()) {
    record.events = events_;
    return record;  // nothing acquired (or the thread would not stop: nothing safe to read)
  }
  const daq::FireRecord fire = acquisition_->fire();
  if (fire.fireScan())
    record.fireScan = static_cast<std::int64_t>(*fire.fireScan());
  record.fireScanSource = daq::toString(fire.source());
  fillRaw(record.channels, acquisition_->record());
  const daq::AcquisitionCounters c = acquisition_->counters();
  const db::JournalStats journal = shot_->journal->stats();
  const auto count = [](std::uint64_t v) { return static_cast<std::int64_t>(v); };
  record.counters = {{"scans", count(c.scans)},
                     {"reads", count(c.reads)},
                     {"partial_reads", count(c.partialReads)},
                     {"overruns", count(c.overruns)},
                     {"read_errors", count(c.readErrors)},
                     {"live_view_dropped", count(c.liveViewDropped)},
                     {"chunks_journaled", count(journal.chunksCommitted)},
                     {"chunks_not_journaled", count(journal.chunksNotJournaled)}};
  for (std::size_t i = 0; i < c.saturated.size() && i < record.channels.size(); ++i)
    record.counters["saturated." + record.channels[i].name] = count(c.saturated[i]);
  if (journal.failed)
    event("journal", "the journal failed (" + journal.failureMessage +
                         "): the scans were kept in memory and are stored now");
  if (const auto rupture = shot_->detector->ruptureScan())
    event("rupture", "rupture seen in P1/P2", static_cast<std::int64_t>(*rupture));
  record.events = events_;
  return record;
}

bool ShotController::storeRecord() {
  try {
    db::RunStore(*database_).finalize(*record_);
    shot_->finalized = true;
    return true;
  } catch (const db::Error& e) {
    message_ = std::string("run ") + std::to_string(*runId_) + " could not be stored: " + e.what();
    hint_ =
        "the data are kept in memory: free disk space, then store them again (retry), or "
        "export them before closing";
    logger()->error("{}: {}", message_, hint_);
    outcome_ = ShotOutcome::Fault;
    enter(ShotState::Fault, message_);
    enter(ShotState::Safe, hint_);
    return false;
  }
}

/// The products and the report are derived: failing to store them is reported, and the shot
/// stays complete (`ats analyze` and `ats report` recompute them from the stored run).
void ShotController::storeAndReport() {
  db::RunStore store(*database_);
  try {
    storeProducts(store, *runId_, products_);
  } catch (const std::exception& e) {
    products_.problems.push_back(std::string("the analysis could not be stored: ") + e.what());
    logger()->warn("run {}: {}", *runId_, products_.problems.back());
  }
  if (options_.reportDirectory.empty())
    return;
  const std::string path = (std::filesystem::path(options_.reportDirectory) /
                            ("run-" + std::to_string(*runId_) + ".html"))
                               .string();
  try {
    std::filesystem::create_directories(options_.reportDirectory);
    writeReport(*record_, products_, path);
    reportPath_ = path;
    event("report", "report written to " + path, -1);
  } catch (const std::exception& e) {
    products_.problems.push_back(std::string("the report could not be written: ") + e.what());
    logger()->warn("run {}: {}", *runId_, products_.problems.back());
  }
}

// ---------------------------------------------------------------------------------------------
// Faults, events, the line

void ShotController::fault(const std::string& what, const std::string& hint) {
  logger()->error("{}{}", what, hint.empty() ? "" : ": " + hint);
  message_ = what;
  hint_ = hint;
  outcome_ = ShotOutcome::Fault;
  event("fault", what + (hint.empty() ? "" : ": " + hint));
  stopAcquisition();
  if (shot_ && !shot_->finalized) {
    try {
      if (shot_->journal)
        shot_->journal->close();
      makeLineSafe();
      record_ = buildRecord(db::RunStatus::Fault);
    } catch (const std::exception& e) {
      logger()->critical("run {}: the data could not be collected after the fault: {}",
                         runId_.value_or(0), e.what());
    }
    if (record_ && !storeRecord())
      return;
  } else if (!shot_) {
    acquisition_.reset();
  }
  makeLineSafe();
  enter(ShotState::Fault, what);
  enter(ShotState::Safe, "the fire line is low");
  if (recordStored())
    storeLateEvents();
}

template <typename F>
void ShotController::guarded(F&& step) {
  try {
    step();
  } catch (const ats::Error& e) {
    fault(e.what(), e.hint());
  } catch (const std::exception& e) {
    fault(std::string("internal error: ") + e.what(),
          "the rig is safe; report this with the log of the shot");
  }
}

void ShotController::makeLineSafe() noexcept {
  if (acquisition_ && !acquisition_->finished())
    return;  // the acquisition thread owns the backend; it drives the line safe as it ends
  if (fireLineConfigured_)
    daq::forceFireLineSafe(backend_);
}

void ShotController::enter(ShotState next, const std::string& why,
                           std::optional<std::int64_t> scan) {
  const ShotState previous = state();
  state_.store(next, std::memory_order_release);
  event("state", std::string(toString(previous)) + " → " + toString(next) + ": " + why, scan);
  logger()->info("{} → {}: {}", toString(previous), toString(next), why);
  if (options_.onStateChanged)
    options_.onStateChanged(next);
}

void ShotController::event(const std::string& kind, const std::string& message,
                           std::optional<std::int64_t> scan) {
  events_.push_back({db::utcNow(), scan ? *scan : currentScan(), kind, message});
}

std::int64_t ShotController::currentScan() const {
  return acquisition_ && shot_ ? static_cast<std::int64_t>(acquisition_->scansRead()) : -1;
}

}  // namespace ats::rig
