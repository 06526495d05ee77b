#pragma once

namespace ats::test {

/// While one of these lives, warnings logged by the subsystem loggers do not fail the test
/// (ARCHITECTURE.md §5.6: tests fail on an unexpected warning unless they declare it expected).
class ExpectedWarnings {
 public:
  ExpectedWarnings();
  ~ExpectedWarnings();
  ExpectedWarnings(const ExpectedWarnings&) = delete;
  ExpectedWarnings& operator=(const ExpectedWarnings&) = delete;

  /// Warnings logged since construction.
  int count() const;

 private:
  int start_;
};

/// Installs the guard: a sink on the shared log sink that fails the running test on any warning or
/// error not declared expected. Called once from the test main.
void installLogGuard();

}  // namespace ats::test
