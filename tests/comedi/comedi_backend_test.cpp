// The real ComediBackend against the comedilib stand-in: what COMEDI.md says a Comedi layer must
// get right, each with the board profile that exhibits it.

#include "daq/comedi/comedi_backend.h"

#include <gtest/gtest.h>

#include "daq/acquisition.h"
#include "daq/error.h"
#include "model/units.h"
#include "tests/comedi/standin_rig.h"
#include "tests/support/log_guard.h"

namespace ats::daq {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

TEST(ComediBackend, RunsAgainstTheStandin) {
  ASSERT_TRUE(test::standinLoaded())
      << "run comedi_tests with the stand-in on LD_LIBRARY_PATH (CTest does)";
}

/// A whole shot through the Acquisition: fire after the pre-trigger, hold for the pulse.
struct Shot {
  Shot(const RigFile& rig_) : rig(rig_), backend(test::comediBackendFor(rig)) {}
  void run() {
    setup = negotiateScan(*backend, rig);
    backend->configureFireLine(rig.fire.line);
    acquisition = std::make_unique<Acquisition>(*backend, setup, scalingOf(rig, setup),
                                                rig.loopbackIndex(), 1.0);
    acquisition->scheduleFire(scansFor(rig.ai.pretriggerS, setup.grantedRateHz()),
                              scansFor(rig.fire.pulseS, setup.grantedRateHz()));
    acquisition->start();
    ASSERT_TRUE(acquisition->wait(60s));
  }
  /// Mean of a channel's engineering value over the first `scans` scans.
  double baseline(std::size_t channel, std::size_t scans) const {
    const auto& record = acquisition->record();
    const std::size_t n = setup.channelCount();
    double sum = 0;
    for (std::size_t s = 0; s < scans; ++s) {
      sum += acquisition->scaling()[channel].engineering(record[s * n + channel]);
    }
    return sum / static_cast<double>(scans);
  }

  RigFile rig;
  std::unique_ptr<ComediBackend> backend;
  ScanSetup setup;
  std::unique_ptr<Acquisition> acquisition;
};

TEST(ComediBackend, RefusesAThreeChannelListOnTheA2150AndSaysToUseFour) {
  const RigFile rig = test::standinRig("a2150s_dio.rig.json");
  auto backend = test::comediBackendFor(rig);
  ScanRequest request = scanRequestOf(rig, 0);
  request.channels.pop_back();  // P1, P2, ACC without the 4th input
  try {
    backend->setupScan(request);
    FAIL() << "a 3-channel list must be refused on an AT-A2150";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::Configuration);
    EXPECT_EQ(e.call(), "comedi_command_test");
    EXPECT_NE(e.hint().find("use 4 channels"), std::string::npos) << e.hint();
  }
}

TEST(ComediBackend, ReportsThe5512HzThatAnA2150CGrantsFor5kHz) {
  const RigFile rig =
      test::standinRig("a2150s_dio.rig.json", {{"sim", {{"board_profile", "a2150c"}}}});
  auto backend = test::comediBackendFor(rig);
  test::ExpectedWarnings theGrantIsReported;
  const ScanSetup setup = negotiateScan(*backend, rig);
  // 22676 ns × 8 = 181 408 ns is the C model's nearest period to 200 000 ns (COMEDI.md §3).
  EXPECT_EQ(setup.grantedPeriodNs, 181408u);
  EXPECT_EQ(setup.requestedPeriodNs, 200000u);
  EXPECT_NEAR(setup.grantedRateHz(), 5512.4, 0.05);
  // The shot keeps its length in seconds: ceil(0.6 s × 1e9/181408 Hz) = ceil(3307.5) = 3308.
  EXPECT_EQ(setup.scanCount, 3308u);
  EXPECT_GT(theGrantIsReported.count(), 0);
}

TEST(ComediBackend, TheA2150SGrantsExactly5kHz) {
  const RigFile rig = test::standinRig("a2150s_dio.rig.json");
  auto backend = test::comediBackendFor(rig);
  const ScanSetup setup = negotiateScan(*backend, rig);
  EXPECT_EQ(setup.grantedPeriodNs, 200000u);  // 50 000 ns × 4
  EXPECT_EQ(setup.scanCount, 3000u);
}

TEST(ComediBackend, ReadsThirtyTwoBitSamplesOfAnMSeriesCard) {
  Shot shot(test::standinRig("ni_m_series.rig.json"));
  shot.run();
  EXPECT_EQ(shot.setup.sampleBytes, 4);
  EXPECT_EQ(shot.acquisition->outcome().end, AcquisitionEnd::Completed);
  // Before the fire P1 is the filled reservoir, 45 psig (bag_a_ats.case.json), within the
  // shot-to-shot fill spread: only a correct decoding of 4-byte samples gives it.
  const double p1 = shot.baseline(0, 400);
  EXPECT_NEAR(p1, units::psiToPa(45), 0.05 * units::psiToPa(45));
  EXPECT_NEAR(shot.baseline(1, 400), 0, 0.01 * units::psiToPa(45));  // P2: the empty bag
}

TEST(ComediBackend, ReassemblesPartialReads) {
  Shot shot(
      test::standinRig("a2150s_dio.rig.json", {{"sim", {{"faults", {{"partial_reads", true}}}}}}));
  shot.run();
  EXPECT_EQ(shot.acquisition->outcome().end, AcquisitionEnd::Completed);
  EXPECT_GT(shot.acquisition->counters().partialReads, 0u);
  EXPECT_EQ(shot.acquisition->scansRead(), shot.setup.scanCount);
  EXPECT_NEAR(shot.baseline(0, 400), units::psiToPa(45), 0.05 * units::psiToPa(45));
}

TEST(ComediBackend, AnOverrunIsReportedWithEveryEarlierScanKept) {
  test::ExpectedWarnings overrunIsLogged;
  Shot shot(test::standinRig("ni_m_series.rig.json",
                             {{"sim", {{"faults", {{"overrun_at_scan", 1234}}}}}}));
  shot.run();
  EXPECT_EQ(shot.acquisition->outcome().end, AcquisitionEnd::Overrun);
  EXPECT_EQ(shot.acquisition->counters().overruns, 1u);
  EXPECT_EQ(shot.acquisition->scansRead(), 1234u);
  EXPECT_EQ(shot.acquisition->record().size(), 1234u * shot.setup.channelCount());
  EXPECT_EQ(test::standinFireLineLevel(), 0);
}

TEST(ComediBackend, ADeviceLostMidShotLeavesTheFireLineLow) {
  for (const char* rigName : {"ni_m_series.rig.json", "a2150s_dio.rig.json"}) {
    SCOPED_TRACE(rigName);
    // Lost at 0.12 s, while the 50 ms pulse that started at 0.1 s is still on.
    test::ExpectedWarnings lossIsLogged;  // also when the backend, gone, is closed
    Shot shot(test::standinRig(rigName, {{"sim", {{"faults", {{"device_loss_at_scan", 600}}}}}}));
    shot.run();
    EXPECT_EQ(shot.acquisition->outcome().end, AcquisitionEnd::DeviceLost);
    EXPECT_EQ(shot.acquisition->scansRead(), 600u);
    EXPECT_TRUE(shot.acquisition->fire().commanded);
    EXPECT_EQ(test::standinFireLineLevel(), 0);
  }
}

TEST(ComediBackend, DioConfigIsOnlyForDioSubdevices) {
  const RigFile rig = test::standinRig("ni_m_series.rig.json", {{"fire_line", {{"type", "do"}}}});
  auto backend = test::comediBackendFor(rig);
  try {
    backend->configureFireLine(rig.fire.line);
    FAIL() << "subdevice 2 of an M-series card is DIO, not DO";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::Configuration);
    EXPECT_NE(e.hint().find("\"dio\""), std::string::npos) << e.hint();
  }
}

TEST(ComediBackend, ASoftCalibratedCardUsesItsCalibrationFile) {
  const RigFile rig = test::standinRig("ni_m_series.rig.json");  // with its calibration file
  auto backend = test::comediBackendFor(rig);
  const ScanSetup calibrated = negotiateScan(*backend, rig);
  for (bool soft : calibrated.softCalibrated)
    EXPECT_TRUE(soft);
  const Polynomial nominal =
      Polynomial::linear(calibrated.ranges[0].minV, calibrated.ranges[0].maxV, calibrated.maxdata);
  EXPECT_NE(calibrated.toVolts[0](40000), nominal(40000)) << "the file's polynomial is used";
}

TEST(ComediBackend, WithoutItsCalibrationFileItWarnsAndUsesTheRange) {
  const RigFile rig = test::standinRig("ni_m_series.rig.json");
  ::setenv("ATS_COMEDI_STANDIN_CALIBRATION", "/nonexistent/ats-calibration", 1);
  auto backend = test::comediBackendFor(rig);
  test::ExpectedWarnings missingFileIsReported;
  const ScanSetup setup = negotiateScan(*backend, rig);
  ::unsetenv("ATS_COMEDI_STANDIN_CALIBRATION");
  EXPECT_GT(missingFileIsReported.count(), 0);
  for (bool soft : setup.softCalibrated)
    EXPECT_FALSE(soft);
  const Polynomial nominal =
      Polynomial::linear(setup.ranges[0].minV, setup.ranges[0].maxV, setup.maxdata);
  EXPECT_DOUBLE_EQ(setup.toVolts[0](40000), nominal(40000));
}

TEST(ComediBackend, AMissingDeviceSaysWhatToCheck) {
  test::standinRig("ni_m_series.rig.json");
  ComediBackend::Options options;
  options.aiDevice = "/dev/comedi9";
  try {
    ComediBackend backend(options);
    FAIL() << "/dev/comedi9 does not exist";
  } catch (const Error& e) {
    EXPECT_EQ(e.call(), "comedi_open");
    EXPECT_NE(std::string(e.what()).find("/dev/comedi9"), std::string::npos);
    EXPECT_NE(e.hint().find("comedi_config"), std::string::npos);
  }
}

}  // namespace
}  // namespace ats::daq
