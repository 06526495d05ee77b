// ScanRing (daq/spsc_ring.h): whole scans in, the same scans out in order, across the wrap-around;
// a full ring takes only what fits; and one producer and one consumer thread lose nothing.
#include "daq/spsc_ring.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace ats::daq {
namespace {

constexpr std::size_t kChannels = 3;

/// The sample of channel `c` of scan `s`: unique per (scan, channel), so any reordering, loss or
/// duplication shows.
std::uint32_t sampleOf(std::size_t scan, std::size_t channel) {
  return static_cast<std::uint32_t>(scan * 10 + channel);
}

/// Scans `first` … `first + count − 1`, interleaved.
std::vector<std::uint32_t> scans(std::size_t first, std::size_t count) {
  std::vector<std::uint32_t> data;
  for (std::size_t s = first; s < first + count; ++s) {
    for (std::size_t c = 0; c < kChannels; ++c)
      data.push_back(sampleOf(s, c));
  }
  return data;
}

TEST(ScanRing, ReportsItsShape) {
  const ScanRing ring(7, kChannels);
  EXPECT_EQ(ring.capacityScans(), 7u);
  EXPECT_EQ(ring.channels(), kChannels);
  EXPECT_EQ(ring.size(), 0u);
}

TEST(ScanRing, PopOnEmptyReturnsZero) {
  ScanRing ring(7, kChannels);
  std::vector<std::uint32_t> out(7 * kChannels, 0xdeadbeef);
  EXPECT_EQ(ring.pop(out.data(), 7), 0u);
  EXPECT_EQ(out[0], 0xdeadbeefu);  // nothing written
  EXPECT_EQ(ring.size(), 0u);
}

TEST(ScanRing, RoundTripPreservesOrder) {
  ScanRing ring(7, kChannels);
  const auto in = scans(0, 5);
  EXPECT_EQ(ring.push(in.data(), 5), 5u);
  EXPECT_EQ(ring.size(), 5u);
  std::vector<std::uint32_t> out(5 * kChannels);
  EXPECT_EQ(ring.pop(out.data(), 5), 5u);
  EXPECT_EQ(out, in);
  EXPECT_EQ(ring.size(), 0u);
}

TEST(ScanRing, PopTakesAtMostWhatIsThere) {
  ScanRing ring(7, kChannels);
  const auto in = scans(0, 3);
  ring.push(in.data(), 3);
  std::vector<std::uint32_t> out(7 * kChannels, 0);
  EXPECT_EQ(ring.pop(out.data(), 7), 3u);
  EXPECT_EQ(std::vector<std::uint32_t>(out.begin(), out.begin() + 3 * kChannels), in);
  EXPECT_EQ(out[3 * kChannels], 0u);  // nothing beyond the 3 scans
}

TEST(ScanRing, OrderIsKeptAcrossTheWrapAround) {
  // Capacity 7 scans (8 slots): push 5, pop 3 (slots 0–2 free), push 5 more: the second push
  // fills slots 5, 6, 7 and wraps to 0, 1. Then all 7 come out as scans 0…9 minus the 3 popped.
  ScanRing ring(7, kChannels);
  const auto first = scans(0, 5);
  ASSERT_EQ(ring.push(first.data(), 5), 5u);
  std::vector<std::uint32_t> out(7 * kChannels);
  ASSERT_EQ(ring.pop(out.data(), 3), 3u);
  EXPECT_EQ(std::vector<std::uint32_t>(out.begin(), out.begin() + 3 * kChannels), scans(0, 3));
  const auto second = scans(5, 5);
  ASSERT_EQ(ring.push(second.data(), 5), 5u);
  EXPECT_EQ(ring.size(), 7u);
  ASSERT_EQ(ring.pop(out.data(), 7), 7u);
  EXPECT_EQ(out, scans(3, 7));
}

TEST(ScanRing, PushIntoAFullRingTakesOnlyWhatFits) {
  ScanRing ring(7, kChannels);
  const auto in = scans(0, 10);
  EXPECT_EQ(ring.push(in.data(), 10), 7u);  // partial: 7 of 10
  EXPECT_EQ(ring.size(), 7u);
  const auto more = scans(10, 1);
  EXPECT_EQ(ring.push(more.data(), 1), 0u);  // full
  EXPECT_EQ(ring.size(), 7u);

  std::vector<std::uint32_t> out(7 * kChannels);
  ASSERT_EQ(ring.pop(out.data(), 2), 2u);
  // Two slots free: of scans 7, 8, 9 (the ones not taken before) only 7 and 8 go in.
  const auto rest = scans(7, 3);
  EXPECT_EQ(ring.push(rest.data(), 3), 2u);
  ASSERT_EQ(ring.pop(out.data(), 7), 7u);
  EXPECT_EQ(out, scans(2, 7));  // scans 2…8: nothing of what was refused
}

TEST(ScanRing, EveryStartingSlotAndLengthRoundTrips) {
  // Pushes and pops of varying lengths (1…6 and 1…5 scans, coprime to the 8 slots of a capacity
  // of 7) move the write and read positions through every slot, so each split of a copy into
  // "up to the end of storage, then from its start" is exercised.
  ScanRing ring(7, kChannels);
  std::size_t nextIn = 0;
  std::size_t nextOut = 0;
  std::vector<std::uint32_t> out(7 * kChannels);
  for (std::size_t round = 0; round < 500; ++round) {
    const std::size_t want = round % 6 + 1;
    const auto in = scans(nextIn, want);
    const std::size_t free = 7 - ring.size();
    const std::size_t taken = ring.push(in.data(), want);
    ASSERT_EQ(taken, std::min(want, free)) << "round " << round;
    nextIn += taken;
    const std::size_t popped = ring.pop(out.data(), round % 5 + 1);
    ASSERT_EQ(popped, std::min<std::size_t>(round % 5 + 1, nextIn - nextOut));
    for (std::size_t s = 0; s < popped; ++s) {
      for (std::size_t c = 0; c < kChannels; ++c) {
        ASSERT_EQ(out[s * kChannels + c], sampleOf(nextOut + s, c)) << "round " << round;
      }
    }
    nextOut += popped;
    ASSERT_EQ(ring.size(), nextIn - nextOut);
  }
  EXPECT_GT(nextOut, 500u);  // the ring really moved (about 3 scans per round)
}

TEST(ScanRing, OneProducerAndOneConsumerThreadLoseNothing) {
  // The producer pushes 1 000 000 scans of 3 channels in chunks of 1…61 scans, retrying the
  // remainder while the ring is full; the consumer pops up to 53 at a time and checks each value.
  // Scan s, channel c holds 3 s + c + 1 (≤ 3 000 003, fits 32 bits; never 0).
  constexpr std::size_t kScans = 1'000'000;
  constexpr std::size_t kCapacity = 997;  // prime: wraps at a different slot every time
  ScanRing ring(kCapacity, kChannels);
  const auto value = [](std::size_t scan, std::size_t channel) {
    return static_cast<std::uint32_t>(3 * scan + channel + 1);
  };

  std::thread producer([&] {
    std::vector<std::uint32_t> chunk;
    std::size_t next = 0;
    std::size_t chunkIndex = 0;
    while (next < kScans) {
      const std::size_t n = std::min<std::size_t>(chunkIndex++ % 61 + 1, kScans - next);
      chunk.clear();
      for (std::size_t s = next; s < next + n; ++s) {
        for (std::size_t c = 0; c < kChannels; ++c)
          chunk.push_back(value(s, c));
      }
      std::size_t sent = 0;
      while (sent < n) {
        const std::size_t taken = ring.push(chunk.data() + sent * kChannels, n - sent);
        if (taken == 0)
          std::this_thread::yield();
        sent += taken;
      }
      next += n;
    }
  });

  std::size_t received = 0;
  std::size_t mismatches = 0;
  std::size_t firstMismatch = kScans;
  std::vector<std::uint32_t> out(53 * kChannels);
  while (received < kScans) {
    const std::size_t n = ring.pop(out.data(), 53);
    if (n == 0) {
      std::this_thread::yield();
      continue;
    }
    for (std::size_t s = 0; s < n; ++s) {
      for (std::size_t c = 0; c < kChannels; ++c) {
        if (out[s * kChannels + c] != value(received + s, c)) {
          if (mismatches++ == 0)
            firstMismatch = received + s;
        }
      }
    }
    received += n;
  }
  producer.join();

  EXPECT_EQ(received, kScans);
  EXPECT_EQ(mismatches, 0u) << "first wrong scan: " << firstMismatch;
  EXPECT_EQ(ring.size(), 0u);
  EXPECT_EQ(ring.pop(out.data(), 1), 0u);  // nothing extra
}

}  // namespace
}  // namespace ats::daq
