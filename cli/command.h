#pragma once

#include <functional>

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

}  // namespace ats::cli
