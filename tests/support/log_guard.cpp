#include "tests/support/log_guard.h"

#include <atomic>
#include <mutex>
#include <string>

#include <gtest/gtest.h>
#include <spdlog/sinks/base_sink.h>

#include "model/log.h"

namespace ats::test {
namespace {

std::atomic<int> expectedScopes{0};
std::atomic<int> warningCount{0};

class GuardSink : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    if (msg.level < spdlog::level::warn) {
      return;
    }
    ++warningCount;
    if (expectedScopes.load() == 0) {
      ADD_FAILURE() << "unexpected " << spdlog::level::to_string_view(msg.level).data()
                    << " from logger '"
                    << std::string(msg.logger_name.begin(), msg.logger_name.end())
                    << "': " << std::string(msg.payload.begin(), msg.payload.end());
    }
  }
  void flush_() override {}
};

}  // namespace

ExpectedWarnings::ExpectedWarnings() : start_(warningCount.load()) {
  ++expectedScopes;
}
ExpectedWarnings::~ExpectedWarnings() {
  --expectedScopes;
}
int ExpectedWarnings::count() const {
  return warningCount.load() - start_;
}

void installLogGuard() {
  ats::log::sinks()->add_sink(std::make_shared<GuardSink>());
}

}  // namespace ats::test
