#pragma once

#include <memory>
#include <string>

#include <spdlog/logger.h>
#include <spdlog/sinks/dist_sink.h>

namespace ats::log {

/// The named logger of one subsystem (`model`, `daq`, `sim`, `rig`, `db`, `gui`, `cli`),
/// created on first use. All loggers write to one shared sink (see `sinks()`), which by default
/// holds a stderr sink; the GUI adds its log panel and the tests add a warning counter.
std::shared_ptr<spdlog::logger> get(const std::string& subsystem);

/// The sink every subsystem logger writes to. Add or remove sinks here.
std::shared_ptr<spdlog::sinks::dist_sink_mt> sinks();

/// Sets the level of every subsystem logger, existing and future.
void setLevel(spdlog::level::level_enum level);

}  // namespace ats::log
