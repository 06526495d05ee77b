#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include "daq/acquisition.h"
#include "daq/scaling.h"
#include "rig/checklist.h"

namespace ats::rig {

/// Sees the diaphragm rupture in the data as they arrive, for the misfire window: the first
/// scan, from the fire command on, of `sustainScans` consecutive scans in which P2 is above its
/// baseline by more than max(10 σ, 2 kPa), or P1 below its baseline by more than max(10 %, 10 σ,
/// 2 kPa) — the air leaving the reservoir shows in both, so one failed transducer does not turn
/// a good shot into a misfire, and a glitch (the solenoid switching) is not a rupture.
/// Thresholds come from the checklist's baseline of the same rig moments before. `feed` runs on
/// the acquisition thread; `ruptureScan` may be read from any thread.
class RuptureDetector {
 public:
  /// Scans before `fromScan` (the scheduled fire) are not watched.
  RuptureDetector(const std::vector<daq::ChannelScaling>& scaling,
                  const std::vector<ChannelBaseline>& baseline, std::uint64_t fromScan = 0,
                  std::uint64_t sustainScans = 1);

  void feed(const daq::Chunk& chunk) noexcept;
  std::optional<std::uint64_t> ruptureScan() const;

 private:
  /// One channel and the engineering level beyond which it shows a rupture.
  struct Watched {
    std::size_t index = 0;
    daq::ChannelScaling scaling;
    double threshold = 0;
    bool rising = true;     ///< P2 rises above the threshold; P1 falls below it
    std::uint64_t run = 0;  ///< consecutive scans beyond the threshold so far
  };
  std::vector<Watched> watched_;
  std::uint64_t fromScan_ = 0;
  std::uint64_t sustainScans_ = 1;
  static constexpr std::uint64_t kNone = ~std::uint64_t{0};
  std::atomic<std::uint64_t> ruptureScan_{kNone};
};

}  // namespace ats::rig
