// Raw counts → volts → engineering units (daq/polynomial.h, daq/scaling.h): the converter
// polynomial against values computed by hand, and the sensor equation
// value = polarity × (V − offset) / sensitivity in SI units.
#include "daq/scaling.h"

#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "daq/polynomial.h"
#include "model/units.h"
#include "tests/support/tolerance.h"

namespace ats::daq {
namespace {

// Unit definitions independent of model/units.h: 1 psi = 0.45359237 kg × 9.80665 m/s² / (0.0254
// m)².
constexpr double kPsi = 0.45359237 * 9.80665 / (0.0254 * 0.0254);
constexpr double kG = 9.80665;

// --- Polynomial
// ------------------------------------------------------------------------------------

TEST(ScalingPolynomial, LinearMapsTheRailsToTheRangeEnds) {
  // A 16-bit ±10 V range: c0 = −10 V, c1 = 20 V / 65535.
  const Polynomial p = Polynomial::linear(-10.0, 10.0, 65535);
  EXPECT_EQ(p.order, 1);
  EXPECT_EQ(p.expansionOrigin, 0.0);
  EXPECT_EQ(p(0), -10.0);
  EXPECT_REL_NEAR(p(65535), 10.0, 1e-15);
  // Raw 13107 = 65535 / 5: −10 + 20/5 = −6 V.
  EXPECT_REL_NEAR(p(13107), -6.0, 1e-15);
}

TEST(ScalingPolynomial, LinearMidpointIsExact) {
  // [−5, 5] V over maxdata 4096: c1 = 10/4096 = 5/2048 (a binary fraction), so every step is
  // exact: raw 2048 → −5 + 2048 × 5/2048 = 0 V; raw 4096 → 5 V; raw 1024 → −2.5 V.
  const Polynomial p = Polynomial::linear(-5.0, 5.0, 4096);
  EXPECT_EQ(p(0), -5.0);
  EXPECT_EQ(p(2048), 0.0);
  EXPECT_EQ(p(4096), 5.0);
  EXPECT_EQ(p(1024), -2.5);
  // A unipolar 0–10 V range over 65535: the midpoint 32767.5 is between two codes;
  // raw 32767 → 10 × 32767/65535 = 4.99992370489...
  const Polynomial u = Polynomial::linear(0.0, 10.0, 65535);
  EXPECT_REL_NEAR(u(32767), 10.0 * 32767.0 / 65535.0, 1e-15);
}

TEST(ScalingPolynomial, CubicAboutAnExpansionOriginExactCoefficients) {
  // v = 1 + 0.5 x + 0.25 x² + 0.125 x³, x = raw − 1000 (all binary fractions: exact).
  Polynomial p;
  p.coefficients = {1.0, 0.5, 0.25, 0.125};
  p.expansionOrigin = 1000;
  p.order = 3;
  EXPECT_EQ(p(1000), 1.0);    // x = 0: c0
  EXPECT_EQ(p(1002), 4.0);    // x = 2: 1 + 1 + 1 + 1
  EXPECT_EQ(p(998), 0.0);     // x = −2: 1 − 1 + 1 − 1
  EXPECT_EQ(p(1003), 8.125);  // x = 3: 1 + 1.5 + 2.25 + 3.375
  EXPECT_EQ(p(999), 0.625);   // x = −1: 1 − 0.5 + 0.25 − 0.125
}

TEST(ScalingPolynomial, CubicLikeASoftCalibrationFile) {
  // Coefficients of the size comedi_calibrate writes for a 16-bit card, origin at mid-scale.
  Polynomial p;
  p.coefficients = {-0.01, 3.05e-4, 1e-10, -2e-15};
  p.expansionOrigin = 32768;
  p.order = 3;
  // raw 40000: x = 7232, x² = 52 301 824, x³ = 378 246 791 168;
  // v = −0.01 + 3.05e-4 × 7232 + 1e-10 × 52301824 − 2e-15 × 378246791168
  //   = −0.01 + 2.20576 + 0.0052301824 − 0.000756493582336 = 2.200233688817664 V.
  EXPECT_REL_NEAR(p(40000), 2.200233688817664, 1e-14);
  // raw 32768: x = 0 → c0.
  EXPECT_EQ(p(32768), -0.01);
  // raw 30000: x = −2768, x² = 7 661 824, x³ = −21 207 928 832;
  // v = −0.01 − 0.84424 + 0.0007661824 + 0.000042415857664 = −0.853431401742336 V.
  EXPECT_REL_NEAR(p(30000), -0.853431401742336, 1e-14);
}

TEST(ScalingPolynomial, OrderLimitsTheTermsUsed) {
  // The same coefficients as above but order 2: the cubic term is ignored.
  Polynomial p;
  p.coefficients = {1.0, 0.5, 0.25, 0.125};
  p.expansionOrigin = 1000;
  p.order = 2;
  EXPECT_EQ(p(1003), 4.75);  // 1 + 1.5 + 2.25
  p.order = 0;
  EXPECT_EQ(p(1003), 1.0);
}

// --- ChannelScaling
// --------------------------------------------------------------------------------

/// A pressure channel: 50 mV/psi, 0.01 V at zero pressure, on a 0–5 V range of maxdata 4096.
ChannelScaling pressureChannel() {
  ChannelScaling s;
  s.name = "P1";
  s.role = ChannelRole::ReservoirPressure;
  s.maxdata = 4096;
  s.range = {0.0, 5.0};
  s.toVolts = Polynomial::linear(0.0, 5.0, 4096);  // 5/4096 V per count, exact
  s.sensor.serial = "P1-21794";
  s.sensor.quantity = Quantity::Pressure;
  s.sensor.sensitivityVPerSi = 0.050 / kPsi;  // 50 mV/psi in V/Pa
  s.sensor.offsetV = 0.01;
  return s;
}

TEST(ScalingChannel, PressureSensorInPascal) {
  const ChannelScaling s = pressureChannel();
  // 2.26 V: (2.26 − 0.01) / 0.05 = 45 psi = 45 × 6894.757… Pa = 310 264.08 Pa.
  EXPECT_REL_NEAR(s.voltsToEngineering(2.26), units::psiToPa(45.0), 1e-12);
  EXPECT_REL_NEAR(s.voltsToEngineering(2.26), 45.0 * kPsi, 1e-12);
  // At the offset voltage the pressure is zero.
  EXPECT_NEAR(s.voltsToEngineering(0.01), 0.0, 1e-9);
  // Raw 2048 → 2048 × 5/4096 = 2.5 V → (2.5 − 0.01)/0.05 = 49.8 psi.
  EXPECT_EQ(s.volts(2048), 2.5);
  EXPECT_REL_NEAR(s.engineering(2048), 49.8 * kPsi, 1e-12);
}

TEST(ScalingChannel, InvertFlipsTheSign) {
  ChannelScaling s = pressureChannel();
  s.sensor.invert = true;
  // −(2.26 − 0.01)/0.05 psi = −45 psi; the offset is removed before the sign flips.
  EXPECT_REL_NEAR(s.voltsToEngineering(2.26), -45.0 * kPsi, 1e-12);
  EXPECT_REL_NEAR(s.engineering(2048), -49.8 * kPsi, 1e-12);
  EXPECT_NEAR(s.voltsToEngineering(0.01), 0.0, 1e-9);
}

TEST(ScalingChannel, AccelerometerInMetresPerSecondSquared) {
  ChannelScaling s;
  s.role = ChannelRole::TargetAcceleration;
  s.sensor.quantity = Quantity::Acceleration;
  s.sensor.sensitivityVPerSi = 0.010 / kG;  // 10 mV/g in V/(m/s²)
  // 0.5 V / 0.01 V/g = 50 g = 50 × 9.80665 = 490.3325 m/s²; −0.2 V → −20 g = −196.133 m/s².
  EXPECT_REL_NEAR(s.voltsToEngineering(0.5), 490.3325, 1e-12);
  EXPECT_REL_NEAR(s.voltsToEngineering(-0.2), -196.133, 1e-12);
}

TEST(ScalingChannel, PlainVoltageByDefault) {
  // A default sensor record is a plain voltage: sensitivity 1 V/V, no offset.
  ChannelScaling s;
  s.maxdata = 4096;
  s.toVolts = Polynomial::linear(-5.0, 5.0, 4096);
  EXPECT_EQ(s.sensor.quantity, Quantity::Voltage);
  EXPECT_EQ(s.engineering(3072), 2.5);  // −5 + 3072 × 10/4096
  EXPECT_EQ(s.engineering(0), -5.0);
}

TEST(ScalingChannel, SaturatedOnlyOnTheRails) {
  const ChannelScaling s = pressureChannel();  // maxdata 4096
  EXPECT_TRUE(s.isSaturated(0));
  EXPECT_TRUE(s.isSaturated(4096));
  EXPECT_TRUE(s.isSaturated(4097));  // beyond maxdata cannot be a valid reading either
  EXPECT_FALSE(s.isSaturated(1));
  EXPECT_FALSE(s.isSaturated(2048));
  EXPECT_FALSE(s.isSaturated(4095));
}

// --- roles and quantities
// --------------------------------------------------------------------------

TEST(ScalingRoles, QuantityOfEachRole) {
  EXPECT_EQ(quantityOf(ChannelRole::ReservoirPressure), Quantity::Pressure);
  EXPECT_EQ(quantityOf(ChannelRole::BagPressure), Quantity::Pressure);
  EXPECT_EQ(quantityOf(ChannelRole::TargetAcceleration), Quantity::Acceleration);
  EXPECT_EQ(quantityOf(ChannelRole::FireLoopback), Quantity::Voltage);
  EXPECT_EQ(quantityOf(ChannelRole::Spare), Quantity::Voltage);
}

TEST(ScalingRoles, NamesAndUnits) {
  // The role names are the rig file's words (CLI.md rig file, config/*.rig.json).
  EXPECT_STREQ(toString(ChannelRole::ReservoirPressure), "reservoir_pressure");
  EXPECT_STREQ(toString(ChannelRole::BagPressure), "bag_pressure");
  EXPECT_STREQ(toString(ChannelRole::TargetAcceleration), "target_acceleration");
  EXPECT_STREQ(toString(ChannelRole::FireLoopback), "fire_loopback");
  EXPECT_STREQ(toString(ChannelRole::Spare), "spare");
  EXPECT_STREQ(toString(Quantity::Pressure), "pressure");
  EXPECT_STREQ(toString(Quantity::Acceleration), "acceleration");
  EXPECT_STREQ(toString(Quantity::Voltage), "voltage");
  EXPECT_STREQ(siUnit(Quantity::Pressure), "Pa");
  EXPECT_STREQ(siUnit(Quantity::Acceleration), "m/s^2");
  EXPECT_STREQ(siUnit(Quantity::Voltage), "V");
}

}  // namespace
}  // namespace ats::daq
