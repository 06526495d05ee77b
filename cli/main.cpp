// `ats`: the headless command line of ATS Control (../shared/docs/CLI.md), and its composition
// root: it parses, runs one subcommand, and converts errors to messages and exit codes once, here.
#include <iostream>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "cli/command.h"
#include "cli/version.h"
#include "model/error.h"
#include "model/log.h"

namespace {

constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

void printError(const ats::Error& e) {
  std::cerr << "ats: error: " << e.what() << "\n";
  if (!e.hint().empty()) {
    std::cerr << "ats: what to do: " << e.hint() << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ATS Control: air bag test rig control, data and the lumped deployment model",
               "ats"};
  app.set_version_flag("--version", std::string("ats ") + ats::cli::kVersion);
  app.require_subcommand(1);
  bool verbose = false;
  bool quiet = false;
  app.add_flag("-v,--verbose", verbose, "Log debug messages to stderr");
  app.add_flag("-q,--quiet", quiet, "Log only errors");

  std::vector<ats::cli::Command> commands = {
      ats::cli::addSimulateCommand(app),  ats::cli::addTankCommand(app),
      ats::cli::addCalibrateCommand(app), ats::cli::addDaqCommand(app),
      ats::cli::addShotCommand(app),      ats::cli::addReportCommand(app),
  };
  for (auto& command : ats::cli::addRunsCommands(app))
    commands.push_back(std::move(command));
  for (auto& command : ats::cli::addAnalysisCommands(app))
    commands.push_back(std::move(command));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  ats::log::setLevel(verbose ? spdlog::level::debug
                             : (quiet ? spdlog::level::err : spdlog::level::info));

  try {
    for (const auto& command : commands) {
      if (command.parser->parsed()) {
        command.run();
      }
    }
  } catch (const ats::InputError& e) {
    printError(e);
    return kExitBadInput;
  } catch (const ats::Error& e) {
    printError(e);
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "ats: internal error: " << e.what()
              << "\nats: what to do: report this with the command line and input files\n";
    return kExitFailure;
  }
  return 0;
}
