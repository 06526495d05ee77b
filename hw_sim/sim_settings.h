#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "daq/rig_file.h"
#include "rig_simulator.h"

/// The rig file's `sim` section: how the simulated rig behaves, for `SimBackend` and for the
/// comedilib stand-in alike. Every key is optional except `case`; unknown keys are an
/// `ats::InputError` naming `sim.<key>`.
///
/// ```json
/// "sim": {
///   "case": "bag_a_ats.case.json",   // nominal deployment, relative to the rig file
///   "seed": 1, "pace": "realtime",   // or "fast"; "time_scale": 1 speeds realtime up
///   "spread": 0.1, "plunger_delay_s": 0.004, "plunger_jitter_s": 0.001,
///   "acoustic_period_s": 0.008, "loopback_high_V": 2.5,
///   "mount_resonance_Hz": 1500, "mount_damping_ratio": 0.05,
///   "noise_rms_V": {"P1": 0.0005, "P2": 0.0005, "ACC": 0.001},  // by channel name
///   "dma_chunk_scans": 64, "buffer_bytes": 1048576,
///   "board_profile": "ni_m",         // the stand-in's board: "ni_m", "a2150s", "a2150c"
///   "faults": {"misfire": false, "overrun_at_scan": 1200, "device_loss_at_scan": 900,
///              "dead_sensor": "P2", "stuck_sensor": "ACC", "stuck_from_scan": 700,
///              "saturated_sensor": "ACC", "saturation_gain": 50,
///              "slow_consumer": false, "partial_reads": true}
/// }
/// ```
namespace ats::hw_sim {

enum class Pace {
  Realtime,  ///< scans become available as the wall clock (× time_scale) advances
  Fast,      ///< as fast as the consumer reads, one DMA chunk per read
};

/// Faults of the transport between the ADC and the host (the backends inject them).
struct TransportFaults {
  std::optional<std::uint64_t> overrunAtScan;     ///< buffer overflows after this many scans
  std::optional<std::uint64_t> deviceLossAtScan;  ///< the device vanishes after this many scans
  bool slowConsumer = false;  ///< the host reads slower than the ADC writes: ends in an overrun
  bool partialReads = true;   ///< deliver odd byte counts that split samples and scans
};

enum class BoardProfile { NiMSeries, A2150S, A2150C };
const char* toString(BoardProfile profile);

struct SimSettings {
  RigConfig rig;  ///< physics, sensor faults, seed (sensors come from the rig file)
  Pace pace = Pace::Realtime;
  double timeScale = 1;
  std::size_t dmaChunkScans = 64;
  std::size_t bufferBytes = 1 << 20;
  BoardProfile boardProfile = BoardProfile::NiMSeries;
  TransportFaults transport;
  std::vector<std::pair<std::string, double>> noiseRmsVByChannel;
};

/// Validates `rig.sim` (loading `sim.case` relative to the rig file).
SimSettings parseSimSettings(const daq::RigFile& rig);

/// The ADC inputs of the simulated rig for a channel list: each entry's signal from the rig
/// file's channel with that channel number (Spare if none), its transducer from the channel's
/// sensor record plus `noise_rms_V`, and `range`/`maxdata` as the device reads it.
std::vector<AdcInput> adcInputsFor(const daq::RigFile& rig, const SimSettings& settings,
                                   const std::vector<daq::ChannelSpec>& channelList,
                                   const std::vector<daq::VoltageRange>& ranges,
                                   std::uint32_t maxdata);

}  // namespace ats::hw_sim
