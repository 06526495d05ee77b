#pragma once

#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

namespace ats::cli {

/// A subcommand of `ats`: its CLI11 parser and what to run when the user chose it.
/// `run` throws ats::InputError for bad input (exit 2) and ats::Error for failures (exit 1).
struct Command {
  CLI::App* parser = nullptr;
  std::function<void()> run;
};

Command addSimulateCommand(CLI::App& app);
Command addTankCommand(CLI::App& app);
Command addCalibrateCommand(CLI::App& app);
Command addDaqCommand(CLI::App& app);
/// `ats runs list|show|export|import|delete` and `ats db check|backup`.
std::vector<Command> addRunsCommands(CLI::App& app);

/// `ats analyze` and `ats fit`.
std::vector<Command> addAnalysisCommands(CLI::App& app);

/// `ats shot`: one complete shot (CLI.md).
Command addShotCommand(CLI::App& app);
/// `ats report RUN`: the HTML report of a stored run.
Command addReportCommand(CLI::App& app);

/// The rig file used when none is given: the simulated rig shipped in config/.
inline constexpr const char* kDefaultRigFile = ATS_DEFAULT_RIG_FILE;
/// The case model predictions start from when none is given: the calibrated Bag A ATS case.
inline constexpr const char* kDefaultCaseFile = ATS_DEFAULT_CASE_FILE;
/// The setup `ats shot` fires when none is given: the calibrated Bag A shot on the default rig.
inline constexpr const char* kDefaultSetupFile = ATS_DEFAULT_SETUP_FILE;

}  // namespace ats::cli
