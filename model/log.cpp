#include "log.h"

#include <mutex>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace ats::log {
namespace {

std::mutex& registryMutex() {
  static std::mutex mutex;
  return mutex;
}

spdlog::level::level_enum& currentLevel() {
  static spdlog::level::level_enum level = spdlog::level::info;
  return level;
}

}  // namespace

std::shared_ptr<spdlog::sinks::dist_sink_mt> sinks() {
  static const auto shared = [] {
    auto dist = std::make_shared<spdlog::sinks::dist_sink_mt>();
    dist->add_sink(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    return dist;
  }();
  return shared;
}

std::shared_ptr<spdlog::logger> get(const std::string& subsystem) {
  std::lock_guard<std::mutex> lock(registryMutex());
  if (auto existing = spdlog::get(subsystem)) {
    return existing;
  }
  auto logger = std::make_shared<spdlog::logger>(subsystem, sinks());
  logger->set_level(currentLevel());
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%l] %v");
  spdlog::register_logger(logger);
  return logger;
}

void setLevel(spdlog::level::level_enum level) {
  std::lock_guard<std::mutex> lock(registryMutex());
  currentLevel() = level;
  spdlog::set_level(level);
}

}  // namespace ats::log
