#include "rig/rupture_detector.h"

#include <gtest/gtest.h>

#include <vector>

namespace ats::rig {
namespace {

/// Two pressure channels read 1 Pa per count (offset 0 V, 1 V per Pa, 1 V per count).
std::vector<daq::ChannelScaling> pressureScaling() {
  std::vector<daq::ChannelScaling> scaling(2);
  const daq::ChannelRole roles[] = {daq::ChannelRole::ReservoirPressure,
                                    daq::ChannelRole::BagPressure};
  for (std::size_t i = 0; i < 2; ++i) {
    scaling[i].role = roles[i];
    scaling[i].maxdata = 1u << 20;
    scaling[i].toVolts.order = 1;
    scaling[i].toVolts.coefficients = {0, 1, 0, 0};
    scaling[i].sensor.sensitivityVPerSi = 1;
  }
  return scaling;
}

std::vector<ChannelBaseline> baselineAt(double p1, double p2, double rms) {
  std::vector<ChannelBaseline> b(2);
  b[0].role = daq::ChannelRole::ReservoirPressure;
  b[0].mean = p1;
  b[0].rms = rms;
  b[1].role = daq::ChannelRole::BagPressure;
  b[1].mean = p2;
  b[1].rms = rms;
  return b;
}

/// Feeds scans of (p1, p2) in counts; returns the rupture scan.
std::optional<std::uint64_t> feed(RuptureDetector& detector,
                                  const std::vector<std::pair<std::uint32_t, std::uint32_t>>& scans,
                                  std::uint64_t firstScan = 0) {
  std::vector<std::uint32_t> samples;
  for (const auto& [p1, p2] : scans) {
    samples.push_back(p1);
    samples.push_back(p2);
  }
  daq::Chunk chunk{firstScan, scans.size(), 2, samples.data()};
  detector.feed(chunk);
  return detector.ruptureScan();
}

TEST(RuptureDetector, SeesTheFirstScanWithP2AboveItsThreshold) {
  // Baseline P2 = 100 Pa, noise 50 Pa: the threshold is 100 + max(500, 2000) = 2100 Pa.
  RuptureDetector detector(pressureScaling(), baselineAt(300000, 100, 50));
  EXPECT_FALSE(feed(detector, {{300000, 100}, {300000, 2100}}).has_value());
  EXPECT_EQ(feed(detector, {{300000, 150}, {300000, 2101}, {300000, 9000}}, 2), 3u);
}

TEST(RuptureDetector, SeesAReservoirDropWhenP2IsDead) {
  // P1 threshold: 300 kPa − max(30 kPa, 500 Pa, 2 kPa) = 270 kPa.
  RuptureDetector detector(pressureScaling(), baselineAt(300000, 0, 50));
  EXPECT_FALSE(feed(detector, {{270000, 0}}).has_value());
  EXPECT_EQ(feed(detector, {{269999, 0}}, 1), 1u);
}

TEST(RuptureDetector, NoiseTenTimesTheMinimumRaisesTheThreshold) {
  // Noise 1 kPa rms: the P2 threshold is 10 kPa above the baseline, not 2 kPa.
  RuptureDetector detector(pressureScaling(), baselineAt(300000, 0, 1000));
  EXPECT_FALSE(feed(detector, {{300000, 9999}}).has_value());
  EXPECT_EQ(feed(detector, {{300000, 10001}}, 1), 1u);
}

TEST(RuptureDetector, WithoutABaselineItWatchesNothing) {
  RuptureDetector detector(pressureScaling(), {});
  EXPECT_FALSE(feed(detector, {{0, 100000}}).has_value());
}

TEST(RuptureDetector, AGlitchShorterThanTheSustainIsNotARupture) {
  RuptureDetector detector(pressureScaling(), baselineAt(300000, 0, 10), 0, 3);
  EXPECT_FALSE(feed(detector, {{300000, 50000}, {300000, 50000}, {300000, 0}}).has_value());
  // Three in a row, split over two chunks: the rupture is the first of them.
  EXPECT_FALSE(feed(detector, {{300000, 50000}, {300000, 50000}}, 3).has_value());
  EXPECT_EQ(feed(detector, {{300000, 50000}}, 5), 3u);
}

TEST(RuptureDetector, ScansBeforeTheFireAreNotWatched) {
  RuptureDetector detector(pressureScaling(), baselineAt(300000, 0, 10), 10, 1);
  EXPECT_FALSE(feed(detector, {{300000, 50000}, {300000, 50000}}, 8).has_value());
  EXPECT_EQ(feed(detector, {{300000, 50000}}, 10), 10u);
}

TEST(RuptureDetector, TheFirstRuptureStands) {
  RuptureDetector detector(pressureScaling(), baselineAt(300000, 0, 10));
  EXPECT_EQ(feed(detector, {{300000, 50000}}, 7), 7u);
  EXPECT_EQ(feed(detector, {{300000, 50000}}, 8), 7u);
}

}  // namespace
}  // namespace ats::rig
