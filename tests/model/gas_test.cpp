#include "model/gas.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/support/tolerance.h"

namespace ats::model {
namespace {

constexpr double kArea = 1e-3;  // m²
constexpr DischargeCoefficients kIdeal{1.0, 1.0};

class GasTest : public ::testing::Test {
 protected:
  Gas gas{kPaperAir};
  double upstreamPressure = 4e5;  // Pa
  double upstreamTemperature = 300.0;
  double upstreamDensity() const { return upstreamPressure / (gas.R * upstreamTemperature); }
  double flow(double downstreamPressure) const {
    return orificeMassFlow(gas, kIdeal, kArea, upstreamPressure, upstreamDensity(),
                           downstreamPressure);
  }
};

TEST_F(GasTest, ConstantsOfTableOne) {
  EXPECT_REL_NEAR(gas.gamma, 3.51 / 2.51, 1e-12);
  EXPECT_REL_NEAR(gas.cp, 3.51 * 287.5, 1e-12);
  EXPECT_TRUE(test::isNear(gas.criticalRatio, 0.528, 0.002));
  EXPECT_TRUE(test::isNear(gas.chokedFactor, 0.579, 0.002));
}

// Textbook critical mass flux (e.g. Anderson, *Modern Compressible Flow*, Eq 5.21):
// ṁ* = A P0 √(γ/(R T0)) (2/(γ+1))^((γ+1)/(2(γ−1))).
TEST_F(GasTest, ChokedFlowIsTheTextbookCriticalFlux) {
  const double g = gas.gamma;
  const double expected = kArea * upstreamPressure * std::sqrt(g / (gas.R * upstreamTemperature)) *
                          std::pow(2.0 / (g + 1.0), (g + 1.0) / (2.0 * (g - 1.0)));
  EXPECT_REL_NEAR(flow(1e5), expected, 1e-12);
  EXPECT_REL_NEAR(flow(0.2 * upstreamPressure), expected, 1e-12);  // independent of back pressure
}

TEST_F(GasTest, FluxIsContinuousAtTheChokePoint) {
  const double critical = gas.criticalRatio * upstreamPressure;
  EXPECT_REL_NEAR(flow(critical * (1 + 1e-9)), flow(critical * (1 - 1e-9)), 1e-7);
}

// The unchoked law as printed in MODEL.md §2, evaluated with two pows, at r = 0.8.
TEST_F(GasTest, UnchokedFlowMatchesTheFormula) {
  const double g = gas.gamma;
  const double r = 0.8;
  const double psi = std::sqrt(2.0 / (g - 1.0) * (std::pow(1.0 / r, (g - 1.0) / g) - 1.0) *
                               std::pow(r, (g + 1.0) / g));
  const double expected = kArea * std::sqrt(g * upstreamDensity() * upstreamPressure) * psi;
  EXPECT_REL_NEAR(flow(r * upstreamPressure), expected, 1e-12);
}

TEST_F(GasTest, ZeroFluxAtEqualPressureAndContinuousSecant) {
  EXPECT_EQ(flow(upstreamPressure), 0.0);
  const double edge = (1.0 - kSecantWidth) * upstreamPressure;
  EXPECT_REL_NEAR(flow(edge * (1 + 1e-12)), flow(edge * (1 - 1e-12)), 1e-6);
  // Linear inside the secant: half way is half the edge flux.
  EXPECT_REL_NEAR(flow((1.0 - kSecantWidth / 2) * upstreamPressure), flow(edge) / 2, 1e-6);
}

TEST_F(GasTest, FluxFallsAsBackPressureRises) {
  double previous = flow(gas.criticalRatio * upstreamPressure);
  for (double r = gas.criticalRatio + 0.01; r < 1.0; r += 0.01) {
    const double current = flow(r * upstreamPressure);
    EXPECT_LT(current, previous) << "r = " << r;
    previous = current;
  }
}

TEST_F(GasTest, DischargeCoefficientsScaleTheirRegime) {
  const DischargeCoefficients cd{0.72, 0.5};
  const double rho = upstreamDensity();
  EXPECT_REL_NEAR(orificeMassFlow(gas, cd, kArea, upstreamPressure, rho, 1e5), 0.72 * flow(1e5),
                  1e-12);
  EXPECT_REL_NEAR(orificeMassFlow(gas, cd, kArea, upstreamPressure, rho, 3.5e5), 0.5 * flow(3.5e5),
                  1e-12);
}

// Eqs 31–33 corrected: M_e from the pressure ratio, T_e = T_R / (1 + (γ−1)/2 M_e²),
// V_e = M_e √(γ R T_e); always below the energy limit √(2 c_p T_R).
TEST_F(GasTest, JetVelocityIsIsentropicAndBelowTheEnergyLimit) {
  const double g = gas.gamma;
  for (double ratio : {0.05, 0.2, 0.528, 0.9, 0.999}) {
    const double machSquared = 2.0 / (g - 1.0) * (std::pow(1.0 / ratio, (g - 1.0) / g) - 1.0);
    const double exitTemperature = upstreamTemperature / (1.0 + (g - 1.0) / 2.0 * machSquared);
    const double expected = std::sqrt(machSquared * g * gas.R * exitTemperature);
    const double jet = jetVelocity(gas, upstreamTemperature, ratio, std::pow(ratio, 1.0 / g));
    EXPECT_REL_NEAR(jet, expected, 1e-9);
    EXPECT_LT(jet, std::sqrt(2.0 * gas.cp * upstreamTemperature));
  }
}

}  // namespace
}  // namespace ats::model
