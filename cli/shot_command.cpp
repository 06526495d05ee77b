// `ats shot [--rig RIG] [--setup SETUP] [--db FILE] [--pace realtime|fast] [--seed N] [--json]`
// (CLI.md): one complete shot through rig::ShotController — checklist, arm, fire, acquire, store,
// analyse, model overlay, report. Progress goes to stderr, the result to stdout.

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/backend_factory.h"
#include "cli/command.h"
#include "cli/table.h"
#include "db/database.h"
#include "db/exchange.h"
#include "model/error.h"
#include "model/log.h"
#include "model/units.h"
#include "rig/shot_controller.h"
#include "rig/shot_setup.h"

namespace ats::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ShotOptions {
  std::string rigPath;
  std::string setupPath = kDefaultSetupFile;
  std::string dbPath;
  std::string reportDirectory;
  std::string pace;
  std::optional<std::uint64_t> seed;
  std::string operatorName;
  bool acceptWarnings = false;
  bool json = false;
};

/// The controller a signal asks to abort: SIGINT and SIGTERM become an abort at the next poll
/// (requestAbort is one lock-free atomic store).
std::atomic<rig::ShotController*> signalTarget{nullptr};

extern "C" void abortOnSignal(int) {
  if (rig::ShotController* controller = signalTarget.load())
    controller->requestAbort();
}

/// Routes SIGINT and SIGTERM to the controller's abort while it lives.
class AbortOnSignals {
 public:
  explicit AbortOnSignals(rig::ShotController& controller) {
    signalTarget.store(&controller);
    struct sigaction action {};
    action.sa_handler = abortOnSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &previousInt_);
    sigaction(SIGTERM, &action, &previousTerm_);
  }
  ~AbortOnSignals() {
    sigaction(SIGINT, &previousInt_, nullptr);
    sigaction(SIGTERM, &previousTerm_, nullptr);
    signalTarget.store(nullptr);
  }
  AbortOnSignals(const AbortOnSignals&) = delete;
  AbortOnSignals& operator=(const AbortOnSignals&) = delete;

 private:
  struct sigaction previousInt_ {};
  struct sigaction previousTerm_ {};
};

std::string resolved(const std::string& path, const std::string& baseDirectory) {
  if (path.empty() || fs::path(path).is_absolute())
    return path;
  return (fs::path(baseDirectory) / path).lexically_normal().string();
}

daq::RigFile rigFor(const ShotOptions& o, const rig::ShotSetup& setup) {
  std::string path = o.rigPath;
  if (path.empty())
    path = setup.rigFilePath.empty() ? kDefaultRigFile
                                     : resolved(setup.rigFilePath, setup.baseDirectory);
  daq::RigFile rig = daq::loadRigFile(path);
  if ((!o.pace.empty() || o.seed) && rig.backend != daq::BackendKind::Sim) {
    throw InputError(o.pace.empty() ? "--seed" : "--pace",
                     "only the simulated rig has a pace and a seed; " + path + " is a Comedi rig",
                     "leave the option out for real hardware");
  }
  if (!o.pace.empty())
    rig.sim["pace"] = o.pace;
  if (o.seed)
    rig.sim["seed"] = *o.seed;
  return rig;
}

void requireValid(const rig::ShotSetup& setup, const daq::RigFile& rig,
                  const std::string& setupPath) {
  const auto problems = rig::validateSetup(setup, rig.limits);
  if (problems.empty())
    return;
  std::string all;
  for (const auto& p : problems)
    all += (all.empty() ? "" : "; ") + p.field + ": " + p.message;
  throw InputError("setup." + problems.front().field, all,
                   "correct the setup file (" + setupPath + ") or the options and run again");
}

/// The checklist on stderr: one line per item, state first, then what was measured.
void printChecklist(const rig::Checklist& checklist) {
  std::size_t width = 0;
  for (const auto& item : checklist.items)
    width = std::max(width, item.title.size());
  std::cerr << "ats shot: pre-arm checklist\n";
  for (const auto& item : checklist.items) {
    std::cerr << "  " << rig::toString(item.state) << "  " << item.title
              << std::string(width - item.title.size() + 2, ' ') << item.value << "\n";
    if (item.state != rig::CheckState::Pass)
      std::cerr << "        " << item.message << "\n";
  }
}

/// Runs polls until `done` holds or the shot ends, waiting on the acquisition between them.
template <typename Until>
void pollUntil(rig::ShotController& controller, Until done) {
  while (!done() && !controller.terminal()) {
    controller.poll();
    if (!done() && !controller.terminal())
      controller.waitForProgress(std::chrono::milliseconds(20));
  }
}

std::string unsavedExport(const db::RunRecord& record) {
  const char* tmp = std::getenv("TMPDIR");
  const fs::path path = fs::path(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") /
                        ("ats-unsaved-" + record.header.uuid + ".zip");
  db::exportMme(record, path.string());
  return path.string();
}

void printResult(const rig::ShotController& controller, const std::string& dbPath) {
  const db::RunRecord& run = *controller.record();
  const rig::ShotProducts& p = controller.products();
  Table t;
  t.row({"run", std::to_string(run.id), dbPath});
  t.row({"status", db::toString(run.status), ""});
  t.row({"samples", std::to_string(run.scanCount()) + " per channel",
         significant(run.header.sampleRateHz, 5) + " Hz"});
  if (p.analysis) {
    const double v = p.analysis->metrics.peakTargetVelocityMS;
    t.row({"peak target velocity", significant(units::mPerSToFtPerS(v), 4) + " ft/s",
           significant(v, 4) + " m/s"});
  }
  if (p.prediction) {
    const double v = p.prediction->peakTargetVelocityMS;
    t.row({"model peak velocity", significant(units::mPerSToFtPerS(v), 4) + " ft/s",
           significant(v, 4) + " m/s"});
    t.row({"ISO 18571 velocity", significant(p.prediction->velocityRating.total, 3),
           p.prediction->velocityRating.grade()});
    t.row({"ISO 18571 P2", significant(p.prediction->bagPressureRating.total, 3),
           p.prediction->bagPressureRating.grade()});
  }
  if (!controller.reportPath().empty())
    t.row({"report", controller.reportPath(), ""});
  t.print(std::cout);
  for (const auto& problem : p.problems)
    std::cerr << "ats shot: warning: " << problem << "\n";
}

void runShot(const ShotOptions& o) {
  rig::ShotSetup setup = rig::loadSetupFile(o.setupPath);
  if (!o.operatorName.empty())
    setup.operatorName = o.operatorName;
  if (setup.operatorName.empty())
    setup.operatorName = rig::loginName();
  const daq::RigFile rig = rigFor(o, setup);
  requireValid(setup, rig, o.setupPath);

  const std::string dbPath = o.dbPath.empty() ? db::Database::defaultPath() : o.dbPath;
  if (const fs::path parent = fs::path(dbPath).parent_path(); !parent.empty())
    fs::create_directories(parent);
  Hardware hardware = makeHardware(rig);
  rig::ControllerOptions options;
  options.databasePath = dbPath;
  options.reportDirectory = o.reportDirectory.empty()
                                ? (fs::path(dbPath).parent_path() / "reports").string()
                                : o.reportDirectory;
  options.prepareRig = hardware.prepareRig;
  // The states are logged by the `rig` logger; the journal's progress here (the scans a kill
  // would keep).
  options.journal.onCommitted = [](const db::JournalStats& stats) {
    log::get("cli")->info("journaled {} scans", stats.scansCommitted);
  };
  rig::ShotController controller(*hardware.backend, rig, options);
  const AbortOnSignals signals(controller);

  controller.setSetup(setup);
  controller.check();
  pollUntil(controller, [&] { return controller.state() != rig::ShotState::Checking; });
  printChecklist(controller.checklist());
  if (controller.state() == rig::ShotState::Idle) {
    throw Error("the pre-arm checklist failed: the rig was not armed",
                "fix what the failing items say and run again");
  }
  if (controller.state() == rig::ShotState::Ready &&
      controller.checklist().needsAcknowledgement()) {
    if (!o.acceptWarnings) {
      controller.abort("checklist warnings not acknowledged");
      throw Error("the pre-arm checklist has warnings: the rig was not armed",
                  "read them, then run again with --accept-warnings to acknowledge them (the "
                  "acknowledgement is stored with the run)");
    }
    controller.acknowledgeWarnings(setup.operatorName);
  }
  if (const auto armed = controller.arm(); !armed && !controller.terminal())
    throw Error("arming was refused: " + armed.reason, "see the checklist above");
  if (const auto fired = controller.fire(); !fired && !controller.terminal())
    throw Error("firing was refused: " + fired.reason, "see the messages above");
  pollUntil(controller, [] { return false; });

  if (controller.record() && !controller.recordStored()) {
    const std::string saved = unsavedExport(*controller.record());
    throw Error(controller.message() + "; the run was exported to " + saved,
                "free disk space, then `ats runs import " + saved + "` (run " +
                    std::to_string(controller.record()->id) +
                    " in the database keeps only what was journaled, marked interrupted)");
  }
  if (controller.record()) {
    if (o.json) {
      json out = rig::shotJson(*controller.record(), controller.products());
      out["database"] = dbPath;
      out["report"] = controller.reportPath().empty() ? json() : json(controller.reportPath());
      std::cout << out.dump(2) << "\n";
    } else {
      printResult(controller, dbPath);
    }
  }
  if (controller.outcome() != rig::ShotOutcome::Complete) {
    throw Error(std::string("the shot ended ") + rig::toString(controller.outcome()) +
                    (controller.message().empty() ? "" : ": " + controller.message()),
                controller.hint().empty() ? "the rig is safe; see the events of the run"
                                          : controller.hint());
  }
}

}  // namespace

Command addShotCommand(CLI::App& app) {
  auto o = std::make_shared<ShotOptions>();
  CLI::App* shot = app.add_subcommand(
      "shot",
      "One complete shot: pre-arm checklist, arm, fire, acquire, store, analyse, model overlay "
      "and report. The default rig is the simulated one, paced like the real rig.");
  shot->add_option("--rig", o->rigPath,
                   "Rig file (default: the setup's `rig`, else the simulated rig)")
      ->check(CLI::ExistingFile);
  shot->add_option("--setup", o->setupPath, "Setup file (*.setup.json)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  shot->add_option("--db", o->dbPath,
                   "Database file (default: $ATS_DB, else $XDG_DATA_HOME/ats/runs.sqlite)");
  shot->add_option("--report-dir", o->reportDirectory,
                   "Where the report goes (default: reports/ beside the database)");
  shot->add_option("--pace", o->pace, "Simulated rig only: realtime (default) or fast")
      ->check(CLI::IsMember({"realtime", "fast"}));
  shot->add_option("--seed", o->seed, "Simulated rig only: the shot's random seed");
  shot->add_option("--operator", o->operatorName,
                   "Who fires (default: the setup's operator, else the login name)");
  shot->add_flag("--accept-warnings", o->acceptWarnings,
                 "Acknowledge the checklist's warnings (recorded with the run)");
  shot->add_flag("--json", o->json, "Print the result as one JSON object (CLI.md)");
  return {shot, [o] { runShot(*o); }};
}

}  // namespace ats::cli
