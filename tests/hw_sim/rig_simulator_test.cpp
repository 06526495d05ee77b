// The simulated rig (hw_sim/rig_simulator.h): the samples are the model's deployment as real
// transducers and a real ADC would deliver it. Expected values come from the model run
// independently, from the paper, or from hand calculation; never from the simulator itself.
#include "hw_sim/rig_simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "daq/scaling.h"
#include "model/geometry.h"
#include "model/simulation.h"
#include "tests/support/cases.h"
#include "tests/support/tolerance.h"

namespace ats::hw_sim {
namespace {

// Unit definitions, independent of model/units.h: 1 psi = 1 lbf/in², 1 g = 9.80665 m/s².
constexpr double kPsi = 0.45359237 * 9.80665 / (0.0254 * 0.0254);
constexpr double kGravity = 9.80665;
constexpr double kPi = 3.14159265358979323846;

constexpr double kScanRateHz = 5000;
constexpr double kScanS = 1 / kScanRateHz;
constexpr std::uint32_t kMaxdata = 65535;
// Input order of the rig below.
constexpr std::size_t kP1 = 0;
constexpr std::size_t kP2 = 1;
constexpr std::size_t kAcc = 2;
constexpr std::size_t kFire = 3;
constexpr std::uint64_t kFireScan = 500;  // 0.1 s of pre-trigger at 5 kHz

// The rig's transducers: Endevco pressure bridges at 0.1 V/psi, an accelerometer at 10 mV/g.
const Transducer kPressureSensor{0.1 / kPsi, 0.01, 0.5e-3, false};
const Transducer kAccelerometer{0.01 / kGravity, -0.002, 1e-3, false};

std::vector<AdcInput> atsInputs() {
  std::vector<AdcInput> inputs(4);
  inputs[kP1] = {Signal::ReservoirPressure, kPressureSensor, {-10, 10}, kMaxdata};
  inputs[kP2] = {Signal::BagPressure, kPressureSensor, {-10, 10}, kMaxdata};
  inputs[kAcc] = {Signal::TargetAcceleration, kAccelerometer, {-2.5, 2.5}, kMaxdata};
  inputs[kFire] = {Signal::FireLoopback, {1, 0, 0.2e-3, false}, {-5, 5}, kMaxdata};
  return inputs;
}

RigConfig calibratedShot(std::uint64_t seed, double spread) {
  RigConfig config;
  config.nominal = test::shippedCase("bag_a_ats.case.json");
  config.seed = seed;
  config.spread = spread;
  return config;
}

/// Raw samples of a run, scan by scan.
struct Record {
  std::vector<std::uint32_t> raw;
  std::size_t channels = 0;

  std::uint32_t at(std::uint64_t scan, std::size_t channel) const {
    return raw[static_cast<std::size_t>(scan) * channels + channel];
  }
  std::uint64_t scans() const { return raw.size() / channels; }
};

/// `scans` scans with the fire line raised when `fireScan` scans have been generated.
Record fireAndRecord(RigSimulator& rig, std::uint64_t fireScan, std::uint64_t scans) {
  Record record;
  record.channels = rig.inputCount();
  record.raw.resize(static_cast<std::size_t>(scans) * record.channels);
  rig.generate(static_cast<std::size_t>(fireScan), record.raw.data());
  rig.setFireLine(true);
  rig.generate(static_cast<std::size_t>(scans - fireScan),
               record.raw.data() + static_cast<std::size_t>(fireScan) * record.channels);
  return record;
}

/// How the acquisition reads an input back: Comedi's linear converter and the sensor record.
daq::ChannelScaling scalingOf(const AdcInput& input) {
  daq::ChannelScaling s;
  s.maxdata = input.maxdata;
  s.range = input.range;
  s.toVolts = daq::Polynomial::linear(input.range.minV, input.range.maxV, input.maxdata);
  s.sensor.sensitivityVPerSi = input.sensor.sensitivityVPerSi;
  s.sensor.offsetV = input.sensor.offsetV;
  s.sensor.invert = input.sensor.invert;
  return s;
}

std::vector<double> engineering(const Record& record, const AdcInput& input, std::size_t channel) {
  const daq::ChannelScaling scaling = scalingOf(input);
  std::vector<double> values;
  for (std::uint64_t n = 0; n < record.scans(); ++n) {
    values.push_back(scaling.engineering(record.at(n, channel)));
  }
  return values;
}

/// The bound on |measured − true| for one sample: 5 σ of noise plus one count, in SI units.
double sampleTolerance(const AdcInput& input) {
  const double lsbV = (input.range.maxV - input.range.minV) / input.maxdata;
  return (5 * input.sensor.noiseRmsV + lsbV) / input.sensor.sensitivityVPerSi;
}

/// The nominal deployment as the model alone computes it, sampled at the scan rate.
model::SimulationResult modelRun(const model::Case& deployment, double rateHz = kScanRateHz) {
  model::Case c = deployment;
  c.sim.endTimeS = 0.6;
  c.sim.outputRateHz = rateHz;
  return model::simulate(c);
}

// ---------------------------------------------------------------------------------------------

TEST(RigSimulator, SameSeedGivesIdenticalSamples) {
  RigSimulator a(calibratedShot(11, 0.1), atsInputs(), kScanRateHz);
  RigSimulator b(calibratedShot(11, 0.1), atsInputs(), kScanRateHz);
  EXPECT_EQ(fireAndRecord(a, kFireScan, 2000).raw, fireAndRecord(b, kFireScan, 2000).raw);
  EXPECT_EQ(a.ruptureScan(), b.ruptureScan());
}

TEST(RigSimulator, DifferentSeedsGiveDifferentShots) {
  RigSimulator a(calibratedShot(11, 0.1), atsInputs(), kScanRateHz);
  RigSimulator b(calibratedShot(12, 0.1), atsInputs(), kScanRateHz);
  EXPECT_NE(fireAndRecord(a, kFireScan, 2000).raw, fireAndRecord(b, kFireScan, 2000).raw);
  EXPECT_NE(a.truth().deployment.bag.leakAreaM2, b.truth().deployment.bag.leakAreaM2);
}

TEST(RigSimulator, WithoutSpreadTheBagPressureIsTheModels) {
  const RigConfig config = calibratedShot(3, 0.0);
  RigSimulator rig(config, atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 3000);
  const std::vector<double> p2 = engineering(record, atsInputs()[kP2], kP2);
  const model::SimulationResult run = modelRun(config.nominal);
  const double ambientPa = config.nominal.gas.ambientPressurePa;
  const double tolerancePa = sampleTolerance(atsInputs()[kP2]);

  ASSERT_TRUE(rig.ruptureScan());
  const std::uint64_t rupture = *rig.ruptureScan();
  double largestError = 0;
  for (std::uint64_t n = 0; rupture + n < record.scans(); ++n) {
    const double expected = run.series[static_cast<std::size_t>(n)].bagPressurePa - ambientPa;
    largestError =
        std::max(largestError, std::fabs(p2[static_cast<std::size_t>(rupture + n)] - expected));
  }
  EXPECT_LE(largestError, tolerancePa);
  // The reservoir's fill pressure, read before the fire.
  EXPECT_NEAR(engineering(record, atsInputs()[kP1], kP1)[100],
              config.nominal.reservoir.pressureGaugePa, sampleTolerance(atsInputs()[kP1]));
}

TEST(RigSimulator, NoBagPressureBeforeRupture) {
  RigSimulator rig(calibratedShot(5, 0.1), atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 1000);
  const std::vector<double> p2 = engineering(record, atsInputs()[kP2], kP2);
  ASSERT_TRUE(rig.ruptureScan());
  const auto rupture = static_cast<std::size_t>(*rig.ruptureScan());
  const double tolerancePa = sampleTolerance(atsInputs()[kP2]);
  for (std::size_t n = 0; n <= rupture; ++n) {
    ASSERT_LT(std::fabs(p2[n]), tolerancePa) << "scan " << n << ", rupture at " << rupture;
  }
  // 0.4 ms after rupture the folded bag is near reservoir pressure (the punch-out, Fig 21).
  EXPECT_GT(p2[rupture + 2], 20 * kPsi);
}

TEST(RigSimulator, RuptureFollowsTheFireByThePlungerDelay) {
  const RigConfig config = calibratedShot(1, 0.1);
  // The delay is nominal ± 4 σ of its jitter, but never below the plunger's 0.5 ms travel.
  const auto earliest = static_cast<std::uint64_t>(std::llround(
      std::max(0.5e-3, config.plungerDelayS - 4 * config.plungerJitterS) * kScanRateHz));
  const auto latest = static_cast<std::uint64_t>(
      std::llround((config.plungerDelayS + 4 * config.plungerJitterS) * kScanRateHz));
  std::vector<std::uint64_t> delays;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    RigSimulator rig(calibratedShot(seed, 0.1), atsInputs(), kScanRateHz);
    const Record record = fireAndRecord(rig, kFireScan, 700);
    ASSERT_EQ(rig.fireScan(), kFireScan);
    ASSERT_TRUE(rig.ruptureScan());
    const std::uint64_t delay = *rig.ruptureScan() - kFireScan;
    EXPECT_GE(delay, earliest);
    EXPECT_LE(delay, latest);
    delays.push_back(delay);
    // T0 as the analysis finds it, the first P2 rise, is the scan after the diaphragm opened.
    const std::vector<double> p2 = engineering(record, atsInputs()[kP2], kP2);
    const auto rise = std::find_if(p2.begin(), p2.end(), [](double p) { return p > 1 * kPsi; });
    EXPECT_EQ(static_cast<std::uint64_t>(rise - p2.begin()), *rig.ruptureScan() + 1);
  }
  const auto [shortest, longest] = std::minmax_element(delays.begin(), delays.end());
  EXPECT_LT(*shortest, *longest) << "the delay must jitter";
  const double mean = std::accumulate(delays.begin(), delays.end(), 0.0) / 20.0;
  // Mean of 20 draws: nominal 20 scans, σ 5 scans / √20.
  EXPECT_NEAR(mean, config.plungerDelayS * kScanRateHz, 4.0);
}

TEST(RigSimulator, MisfireLeavesTheBagAtAmbient) {
  RigConfig config = calibratedShot(5, 0.1);
  config.faults.misfire = true;
  RigSimulator rig(config, atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 3000);
  EXPECT_EQ(rig.fireScan(), kFireScan);
  EXPECT_FALSE(rig.ruptureScan());
  const std::vector<double> p1 = engineering(record, atsInputs()[kP1], kP1);
  const std::vector<double> p2 = engineering(record, atsInputs()[kP2], kP2);
  const double fillPa = rig.truth().deployment.reservoir.pressureGaugePa;
  for (std::size_t n = 0; n < p2.size(); ++n) {
    ASSERT_LT(std::fabs(p2[n]), sampleTolerance(atsInputs()[kP2])) << "scan " << n;
    ASSERT_NEAR(p1[n], fillPa, sampleTolerance(atsInputs()[kP1])) << "scan " << n;
  }
}

TEST(RigSimulator, LoopbackIsHighFromTheScanAfterTheCommand) {
  RigSimulator rig(calibratedShot(5, 0.1), atsInputs(), kScanRateHz);
  Record record = fireAndRecord(rig, kFireScan, 600);
  rig.setFireLine(false);  // the pulse ends after 100 scans
  record.raw.resize(record.raw.size() + 100 * record.channels);
  rig.generate(100, record.raw.data() + 600 * record.channels);
  const std::vector<double> fire = engineering(record, atsInputs()[kFire], kFire);
  for (std::size_t n = 0; n < fire.size(); ++n) {
    const bool active = n >= kFireScan && n < 600;
    ASSERT_NEAR(fire[n], active ? 2.5 : 0.0, 0.01) << "scan " << n;
  }
  rig.setFireLine(true);  // a second pulse does not fire the plunger again
  EXPECT_EQ(rig.fireScan(), kFireScan);
}

/// Centres (in scans) of the steps of a falling pressure: clusters of the per-scan drop above
/// `thresholdPa`, each located at its drop-weighted mean.
std::vector<double> stepCentres(const std::vector<double>& p, double thresholdPa) {
  std::vector<double> centres;
  double weight = 0;
  double moment = 0;
  for (std::size_t n = 0; n + 1 < p.size(); ++n) {
    const double drop = p[n] - p[n + 1];
    if (drop > thresholdPa) {
      weight += drop;
      moment += drop * (static_cast<double>(n) + 0.5);
    } else if (weight > 0) {
      centres.push_back(moment / weight);
      weight = moment = 0;
    }
  }
  return centres;
}

TEST(RigSimulator, ReservoirPressureFallsInAcousticSteps) {
  const RigConfig config = calibratedShot(7, 0.0);
  RigSimulator rig(config, atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 1000);
  ASSERT_TRUE(rig.ruptureScan());
  const auto rupture = static_cast<std::size_t>(*rig.ruptureScan());
  const std::vector<double> all = engineering(record, atsInputs()[kP1], kP1);
  const std::vector<double> p1(all.begin() + static_cast<std::ptrdiff_t>(rupture), all.end());

  // The paper: steps about 8 ms apart (the reservoir's acoustic round trip), 40 scans at 5 kHz.
  const double periodScans = config.acousticPeriodS * kScanRateHz;
  const std::vector<double> centres = stepCentres(p1, 1000.0);
  ASSERT_GE(centres.size(), 6u);
  for (std::size_t k = 1; k < 6; ++k) {
    EXPECT_NEAR(centres[k] - centres[k - 1], periodScans, 1.0) << "step " << k;
  }
  // On average it is the model's reservoir pressure: compare the means over whole periods.
  const model::SimulationResult run = modelRun(config.nominal);
  const double ambientPa = config.nominal.gas.ambientPressurePa;
  for (std::size_t k = 0; k + 1 < 6; ++k) {
    const auto begin = static_cast<std::size_t>(std::llround(centres[k]));
    const auto end = static_cast<std::size_t>(std::llround(centres[k + 1]));
    double measured = 0;
    double modelled = 0;
    for (std::size_t n = begin; n < end; ++n) {
      measured += p1[n];
      modelled += run.series[n].reservoirPressurePa - ambientPa;
    }
    EXPECT_REL_NEAR(measured, modelled, 0.02) << "period " << k;
  }
}

/// Trapezoidal integral of an acceleration from `from`: the target velocity, m/s.
std::vector<double> integrate(const std::vector<double>& a, std::size_t from) {
  std::vector<double> v(a.size(), 0.0);
  for (std::size_t n = from + 1; n < a.size(); ++n) {
    v[n] = v[n - 1] + 0.5 * (a[n - 1] + a[n]) * kScanS;
  }
  return v;
}

TEST(RigSimulator, IntegratedAccelerationGivesTheModelsPeakVelocity) {
  const RigConfig config = calibratedShot(9, 0.0);
  RigSimulator rig(config, atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 3000);
  const std::vector<double> v = integrate(engineering(record, atsInputs()[kAcc], kAcc), kFireScan);
  const model::SimulationResult run = modelRun(config.nominal);
  EXPECT_REL_NEAR(*std::max_element(v.begin(), v.end()), run.summary.peakTargetVelocityMS, 0.03);
  EXPECT_REL_NEAR(v.back(), run.series.back().targetVelocityMS, 0.03);
}

/// The accelerometer on a mount of resonance f and damping ζ, solved independently of the
/// simulator: RK4 on ÿ + 2ζω ẏ + ω² y = ω² u, u linear between the samples of `u` (step h).
std::vector<double> mountedByRk4(const std::vector<double>& u, double h, double f, double zeta) {
  const double w = 2 * kPi * f;
  const auto accel = [&](double y, double dy, double input) {
    return w * w * (input - y) - 2 * zeta * w * dy;
  };
  std::vector<double> out(u.size(), 0.0);
  double y = 0;
  double dy = 0;
  for (std::size_t k = 0; k + 1 < u.size(); ++k) {
    const double u0 = u[k];
    const double um = 0.5 * (u[k] + u[k + 1]);
    const double u1 = u[k + 1];
    const double k1y = dy, k1v = accel(y, dy, u0);
    const double k2y = dy + 0.5 * h * k1v, k2v = accel(y + 0.5 * h * k1y, k2y, um);
    const double k3y = dy + 0.5 * h * k2v, k3v = accel(y + 0.5 * h * k2y, k3y, um);
    const double k4y = dy + h * k3v, k4v = accel(y + h * k3y, k4y, u1);
    y += h / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
    dy += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    out[k + 1] = y;
  }
  return out;
}

TEST(RigSimulator, AccelerometerRingsAtTheMountResonance) {
  const RigConfig config = calibratedShot(9, 0.0);
  RigSimulator rig(config, atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 1000);
  const std::vector<double> measured = engineering(record, atsInputs()[kAcc], kAcc);
  ASSERT_TRUE(rig.ruptureScan());
  const auto rupture = static_cast<std::size_t>(*rig.ruptureScan());

  constexpr int kFine = 16;  // reference samples per scan
  const model::SimulationResult run = modelRun(config.nominal, kScanRateHz * kFine);
  std::vector<double> u;
  for (const model::Sample& s : run.series) {
    u.push_back(s.targetAccelerationMS2);
  }
  const std::vector<double> mounted =
      mountedByRk4(u, kScanS / kFine, config.mountResonanceHz, config.mountDampingRatio);
  double peak = 0;
  double largestError = 0;
  double largestRinging = 0;
  for (std::size_t n = 0; rupture + n < measured.size(); ++n) {
    const double reference = mounted[n * kFine];
    peak = std::max(peak, std::fabs(reference));
    largestError = std::max(largestError, std::fabs(measured[rupture + n] - reference));
    largestRinging = std::max(largestRinging, std::fabs(reference - u[n * kFine]));
  }
  const double tolerance = 0.005 * peak + sampleTolerance(atsInputs()[kAcc]);
  EXPECT_LE(largestError, tolerance);
  // The resonance matters: at the transients the mount rings well beyond that tolerance.
  EXPECT_GT(largestRinging, 3 * tolerance);
}

TEST(RigSimulator, InvertedAccelerometerFlipsTheVoltageNotTheReading) {
  std::vector<AdcInput> inverted = atsInputs();
  inverted[kAcc].sensor.invert = true;
  RigSimulator upright(calibratedShot(4, 0.1), atsInputs(), kScanRateHz);
  RigSimulator flipped(calibratedShot(4, 0.1), inverted, kScanRateHz);
  const Record a = fireAndRecord(upright, kFireScan, 1000);
  const Record b = fireAndRecord(flipped, kFireScan, 1000);
  const std::vector<double> accA = engineering(a, atsInputs()[kAcc], kAcc);
  const std::vector<double> accB = engineering(b, inverted[kAcc], kAcc);
  const auto peak =
      static_cast<std::size_t>(std::max_element(accA.begin(), accA.end()) - accA.begin());
  ASSERT_GT(accA[peak], 10 * kGravity);
  const daq::ChannelScaling scaling = scalingOf(atsInputs()[kAcc]);
  EXPECT_GT(scaling.volts(a.at(peak, kAcc)) - kAccelerometer.offsetV, 0.1);
  EXPECT_LT(scaling.volts(b.at(peak, kAcc)) - kAccelerometer.offsetV, -0.1);
  // Read with its own record (invert = true), the flipped sensor gives the same acceleration;
  // the two differ by twice the (shared) noise at most.
  for (std::size_t n = 0; n < accA.size(); ++n) {
    ASSERT_NEAR(accA[n], accB[n], 2 * sampleTolerance(atsInputs()[kAcc])) << "scan " << n;
  }
}

TEST(RigSimulator, SaturatedSensorDrivesTheRails) {
  RigConfig config = calibratedShot(4, 0.1);
  config.faults.saturatedSensor = Signal::BagPressure;
  RigSimulator rig(config, atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 1000);
  std::size_t atTop = 0;
  for (std::uint64_t n = 0; n < record.scans(); ++n) {
    atTop += record.at(n, kP2) == kMaxdata;
  }
  // 300 kPa × 0.1 V/psi × 50 = 218 V: the whole punch-out sits on the top rail.
  EXPECT_GT(atTop, 10u);
  for (std::uint64_t n = 0; n < record.scans(); ++n) {
    ASSERT_LE(record.at(n, kP1), kMaxdata);
  }
}

TEST(RigSimulator, StuckSensorHoldsItsValueFromItsScan) {
  RigConfig config = calibratedShot(4, 0.1);
  config.faults.stuckSensor = Signal::TargetAcceleration;
  config.faults.stuckFromScan = 560;  // in the middle of the first acceleration pulse
  RigSimulator rig(config, atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 1000);
  for (std::uint64_t n = 560; n < record.scans(); ++n) {
    ASSERT_EQ(record.at(n, kAcc), record.at(560, kAcc)) << "scan " << n;
  }
  std::vector<std::uint32_t> before;
  for (std::uint64_t n = 500; n < 560; ++n) {
    before.push_back(record.at(n, kAcc));
  }
  EXPECT_NE(*std::min_element(before.begin(), before.end()),
            *std::max_element(before.begin(), before.end()));
}

TEST(RigSimulator, DeadSensorReadsZeroVolts) {
  RigConfig config = calibratedShot(4, 0.1);
  config.faults.deadSensor = Signal::BagPressure;
  RigSimulator rig(config, atsInputs(), kScanRateHz);
  const Record record = fireAndRecord(rig, kFireScan, 1000);
  // 0 V on ±10 V: (0 + 10) / 20 · 65535 = 32767.5, rounded to 32768.
  for (std::uint64_t n = 0; n < record.scans(); ++n) {
    ASSERT_EQ(record.at(n, kP2), 32768u);
  }
}

TEST(RigSimulator, AdcQuantizesAndClampsToItsRange) {
  RigConfig config = calibratedShot(4, 0.1);
  config.loopbackHighV = 1.2345;
  const Transducer plain{1, 0, 0, false};
  std::vector<AdcInput> inputs = {
      {Signal::FireLoopback, plain, {-10, 10}, kMaxdata},
      {Signal::FireLoopback, plain, {-5, 5}, kMaxdata},
      {Signal::FireLoopback, plain, {-1, 1}, kMaxdata},
      {Signal::FireLoopback, {1, -12, 0, false}, {-10, 10}, kMaxdata},
      {Signal::FireLoopback, plain, {-10, 10}, 4095},
  };
  RigSimulator rig(config, inputs, kScanRateHz);
  const Record record = fireAndRecord(rig, 1, 2);
  // Scan 0, 0 V: (0 + 10)/20 · 65535 = 32767.5 → 32768; on 12 bits 2047.5 → 2048.
  EXPECT_EQ(record.at(0, 0), 32768u);
  EXPECT_EQ(record.at(0, 1), 32768u);
  EXPECT_EQ(record.at(0, 2), 32768u);
  EXPECT_EQ(record.at(0, 3), 0u);  // −12 V is below −10 V
  EXPECT_EQ(record.at(0, 4), 2048u);
  // Scan 1, 1.2345 V: 11.2345/20 · 65535 = 36812.65 → 36813; 6.2345/10 · 65535 = 40857.80 →
  // 40858; above +1 V → 65535; −10.7655 V → 0; 11.2345/20 · 4095 = 2300.26 → 2300.
  EXPECT_EQ(record.at(1, 0), 36813u);
  EXPECT_EQ(record.at(1, 1), 40858u);
  EXPECT_EQ(record.at(1, 2), kMaxdata);
  EXPECT_EQ(record.at(1, 3), 0u);
  EXPECT_EQ(record.at(1, 4), 2300u);
}

TEST(RigSimulator, ShotsStayPhysicalAtTheLargestSpread) {
  const model::Case nominal = test::shippedCase("bag_a_ats.case.json");
  const model::BagParams& bag0 = nominal.bag;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    const RigSimulator rig(calibratedShot(seed, 0.25), {}, kScanRateHz);
    const model::BagParams& bag = rig.truth().deployment.bag;
    EXPECT_GT(bag.dischargeChoked, 0);
    EXPECT_LE(bag.dischargeChoked, 1);
    EXPECT_GT(bag.x0M, 0);
    EXPECT_LT(bag.x0M, bag.travelM);
    EXPECT_GT(bag.contactVolumeFraction * bag.deployedVolumeM3, bag.initialVolumeM3);
    EXPECT_GT(model::BagGeometry(bag).maxVolume(bag.x0M), bag.initialVolumeM3);
    EXPECT_EQ(bag.deployedVolumeM3, bag0.deployedVolumeM3);  // the bag itself is the same
    EXPECT_GE(rig.truth().plungerDelayS, 0.5e-3);
    const model::Summary summary = model::simulateSummary(rig.truth().deployment);
    EXPECT_TRUE(std::isfinite(summary.peakTargetVelocityMS)) << "seed " << seed;
  }
}

TEST(RigSimulator, SpreadOfTenPercentGivesTheRealisticVelocitySpread) {
  std::vector<double> peaks;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const RigSimulator rig(calibratedShot(seed, 0.1), {}, kScanRateHz);
    peaks.push_back(model::simulateSummary(rig.truth().deployment).peakTargetVelocityMS);
  }
  const auto [low, high] = std::minmax_element(peaks.begin(), peaks.end());
  const double mean = std::accumulate(peaks.begin(), peaks.end(), 0.0) / 10.0;
  // The paper (Figs 11-12): 10-20 % under the same conditions.
  EXPECT_GT((*high - *low) / mean, 0.03);
  EXPECT_LT((*high - *low) / mean, 0.25);
}

}  // namespace
}  // namespace ats::hw_sim
