#include "rig/rupture_detector.h"

#include <algorithm>
#include <cmath>

namespace ats::rig {
namespace {

constexpr double kNoiseMultiple = 10;
constexpr double kMinimumChangePa = 2000;
constexpr double kReservoirDropFraction = 0.10;

const ChannelBaseline* baselineOf(const std::vector<ChannelBaseline>& baseline,
                                  daq::ChannelRole role) {
  const auto found = std::find_if(baseline.begin(), baseline.end(),
                                  [role](const ChannelBaseline& b) { return b.role == role; });
  return found == baseline.end() ? nullptr : &*found;
}

}  // namespace

RuptureDetector::RuptureDetector(const std::vector<daq::ChannelScaling>& scaling,
                                 const std::vector<ChannelBaseline>& baseline,
                                 std::uint64_t fromScan, std::uint64_t sustainScans)
    : fromScan_(fromScan), sustainScans_(std::max<std::uint64_t>(1, sustainScans)) {
  for (std::size_t i = 0; i < scaling.size(); ++i) {
    const daq::ChannelRole role = scaling[i].role;
    if (role != daq::ChannelRole::ReservoirPressure && role != daq::ChannelRole::BagPressure)
      continue;
    const ChannelBaseline* b = baselineOf(baseline, role);
    if (b == nullptr || !std::isfinite(b->mean) || !std::isfinite(b->rms))
      continue;
    const double noise = kNoiseMultiple * b->rms;
    Watched w;
    w.index = i;
    w.scaling = scaling[i];
    if (role == daq::ChannelRole::BagPressure) {
      w.threshold = b->mean + std::max(noise, kMinimumChangePa);
      w.rising = true;
    } else {
      w.threshold =
          b->mean - std::max({kReservoirDropFraction * std::abs(b->mean), noise, kMinimumChangePa});
      w.rising = false;
    }
    watched_.push_back(w);
  }
}

void RuptureDetector::feed(const daq::Chunk& chunk) noexcept {
  if (ruptureScan_.load(std::memory_order_relaxed) != kNone)
    return;
  for (std::size_t s = 0; s < chunk.scans; ++s) {
    const std::uint64_t scan = chunk.firstScan + s;
    if (scan < fromScan_)
      continue;
    const std::uint32_t* samples = chunk.samples + s * chunk.channels;
    for (Watched& w : watched_) {
      const double value = w.scaling.engineering(samples[w.index]);
      const bool beyond = w.rising ? value > w.threshold : value < w.threshold;
      w.run = beyond ? w.run + 1 : 0;
      if (w.run == sustainScans_) {
        ruptureScan_.store(scan + 1 - sustainScans_, std::memory_order_release);
        return;
      }
    }
  }
}

std::optional<std::uint64_t> RuptureDetector::ruptureScan() const {
  const std::uint64_t scan = ruptureScan_.load(std::memory_order_acquire);
  if (scan == kNone)
    return std::nullopt;
  return scan;
}

}  // namespace ats::rig
