#pragma once

#include <stdexcept>
#include <string>

namespace ats {

/// A failure while running (a solver that cannot continue, a file that cannot be written).
/// `what()` says what went wrong; `hint()` says what the user can do about it.
/// The CLI maps it to exit code 1 (CLI.md).
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, std::string hint = {});
  const std::string& hint() const noexcept { return hint_; }

 private:
  std::string hint_;
};

/// Bad user input: a case file, a command-line value, a CSV. Carries the offending field
/// (a dotted key such as `reservoir.pressure_gauge_Pa`, or a file and line) so the message can
/// name it. The CLI maps it to exit code 2 (CLI.md).
class InputError : public Error {
 public:
  InputError(std::string field, const std::string& message, std::string hint = {});
  const std::string& field() const noexcept { return field_; }
  /// The message without the field, e.g. "-5 is out of range: allowed 0 < value <= 2e+07 Pa".
  const std::string& detail() const noexcept { return detail_; }

 private:
  std::string field_;
  std::string detail_;
};

}  // namespace ats
