#pragma once

// Runs the real `ats` binary for the CLI tests: arguments in, exit code, stdout and stderr out,
// each test in its own directory.

#include <sys/wait.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/cases.h"

namespace ats::test {

using nlohmann::json;
namespace fs = std::filesystem;

inline constexpr int kExitBadInput = 2;
inline constexpr int kExitFailure = 1;

// Unit definitions: 1 lbf = 0.45359237 kg × 9.80665 m/s², 1 in = 0.0254 m, 1 ft = 0.3048 m.
inline constexpr double kPsi = 0.45359237 * 9.80665 / (0.0254 * 0.0254);

struct Outcome {
  int exitCode = -1;
  std::string out;
  std::string err;
};

inline std::string readFile(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

inline json readJson(const fs::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  return json::parse(in);
}

/// Single-quotes a word for /bin/sh.
inline std::string quote(const std::string& word) {
  std::string quoted = "'";
  for (char c : word) {
    quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  }
  return quoted + "'";
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("ats_cli_test_" + std::string(info->name()) + "_" +
                                        std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  /// Runs `ats` with these arguments (and `environment`, e.g. "A=1 B=2", added to its
  /// environment); stdout and stderr go to files in the test's directory.
  Outcome ats(const std::vector<std::string>& args, const std::string& environment = "") const {
    const fs::path out = dir_ / "stdout.txt";
    const fs::path err = dir_ / "stderr.txt";
    std::string command = (environment.empty() ? "" : "env " + environment + " ") + quote(ATS_CLI);
    for (const auto& arg : args) {
      command += " " + quote(arg);
    }
    command += " </dev/null >" + quote(out.string()) + " 2>" + quote(err.string());
    const int status = std::system(command.c_str());
    Outcome run;
    run.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = readFile(out);
    run.err = readFile(err);
    return run;
  }

  /// Parses stdout as one JSON object (a failure, and an empty object, if it is not one).
  static json parseStdout(const Outcome& run) {
    try {
      json doc = json::parse(run.out);
      EXPECT_TRUE(doc.is_object()) << run.out;
      return doc;
    } catch (const json::exception& e) {
      ADD_FAILURE() << "stdout is not JSON (" << e.what() << "):\n" << run.out << "\n" << run.err;
      return json::object();
    }
  }

  /// The calibrated ATS case with its bag file spliced in, so it can be written anywhere.
  static json calibratedCase() {
    json doc = readJson(configPath("bag_a_ats.case.json"));
    doc["bag"] = readJson(configPath("bags/bag_a.bag.json"));
    return doc;
  }

  std::string writeCase(const std::string& name, const json& doc) const {
    const fs::path path = dir_ / name;
    std::ofstream(path) << doc.dump(2);
    return path.string();
  }

  fs::path dir_;
};

}  // namespace ats::test
