#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ats::daq {

/// A lock-free single-producer / single-consumer ring of whole scans (each `channels` raw
/// samples). The acquisition thread pushes, one consumer (the live view) pops. When the ring is
/// full the producer keeps what fits and reports how many scans did not: the acquisition counts
/// those as dropped for the live view (the run's record itself is never dropped).
class ScanRing {
 public:
  ScanRing(std::size_t capacityScans, std::size_t channels)
      : channels_(channels), capacity_(capacityScans + 1), samples_(capacity_ * channels) {}

  std::size_t channels() const { return channels_; }
  std::size_t capacityScans() const { return capacity_ - 1; }

  /// Producer: copies up to `scans` scans in; returns how many were taken.
  std::size_t push(const std::uint32_t* data, std::size_t scans) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    const std::size_t free = (tail + capacity_ - head - 1) % capacity_;
    const std::size_t n = std::min(scans, free);
    copyIn(head, data, n);
    head_.store((head + n) % capacity_, std::memory_order_release);
    return n;
  }

  /// Consumer: copies up to `maxScans` scans out; returns how many.
  std::size_t pop(std::uint32_t* out, std::size_t maxScans) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t used = (head + capacity_ - tail) % capacity_;
    const std::size_t n = std::min(maxScans, used);
    copyOut(tail, out, n);
    tail_.store((tail + n) % capacity_, std::memory_order_release);
    return n;
  }

  /// Scans waiting for the consumer (exact for the consumer, a lower bound for anyone else).
  std::size_t size() const {
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    return (head + capacity_ - tail) % capacity_;
  }

 private:
  // Copies in at most two runs: up to the end of storage, then from its start.
  void copyIn(std::size_t slot, const std::uint32_t* data, std::size_t scans) {
    const std::size_t first = std::min(scans, capacity_ - slot);
    std::copy_n(data, first * channels_, &samples_[slot * channels_]);
    std::copy_n(data + first * channels_, (scans - first) * channels_, samples_.data());
  }
  void copyOut(std::size_t slot, std::uint32_t* out, std::size_t scans) const {
    const std::size_t first = std::min(scans, capacity_ - slot);
    std::copy_n(&samples_[slot * channels_], first * channels_, out);
    std::copy_n(samples_.data(), (scans - first) * channels_, out + first * channels_);
  }

  std::size_t channels_;
  std::size_t capacity_;  // one slot stays empty to tell full from empty
  std::vector<std::uint32_t> samples_;
  alignas(64) std::atomic<std::size_t> head_{0};  // next slot the producer writes
  alignas(64) std::atomic<std::size_t> tail_{0};  // next slot the consumer reads
};

}  // namespace ats::daq
