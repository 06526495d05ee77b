#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "daq/rig_file.h"
#include "daq/scaling.h"
#include "db/run_record.h"

/// The join between what the DAQ layer acquired and what the database keeps.
namespace ats::rig {

/// The run's channel records (name, role, quantity, SI unit, sensor, scaling; no samples) of a
/// scan's channel list, one per entry of `scaling` (daq::scalingOf).
std::vector<db::ChannelRecord> channelRecordsOf(const daq::RigFile& rig,
                                                const std::vector<daq::ChannelScaling>& scaling);

/// De-interleaves `interleaved` (whole scans, channel-list order) into each channel's raw counts.
void fillRaw(std::vector<db::ChannelRecord>& channels,
             const std::vector<std::uint32_t>& interleaved);

/// The rig file as used, as stored with the run (RunHeader::rig): name, path, backend, analog
/// input, channels, sensors, fire line, limits, and the `sim` section.
nlohmann::json rigJson(const daq::RigFile& rig);

}  // namespace ats::rig
