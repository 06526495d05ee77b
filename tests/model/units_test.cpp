#include "model/units.h"

#include <gtest/gtest.h>

#include "tests/support/tolerance.h"

namespace ats::units {
namespace {

// 1 psi = 1 lbf/in² = 0.45359237 kg · 9.80665 m/s² / (0.0254 m)², from the definitions of the
// pound, standard gravity and the inch.
TEST(Units, PsiFromItsDefinition) {
  EXPECT_REL_NEAR(psiToPa(1.0), 0.45359237 * 9.80665 / (0.0254 * 0.0254), 1e-15);
  EXPECT_REL_NEAR(paToPsi(psiToPa(45.0)), 45.0, 1e-15);
}

TEST(Units, FeetPerSecondFromTheFoot) {
  EXPECT_REL_NEAR(ftPerSToMPerS(1.0), 12 * 0.0254, 1e-15);
  EXPECT_REL_NEAR(mPerSToFtPerS(ftPerSToMPerS(23.1)), 23.1, 1e-15);
}

TEST(Units, StandardGravityFromItsDefinition) {
  // 1 g_n = 9.80665 m/s² exactly (3rd CGPM, 1901); 10 g = 98.0665 m/s².
  EXPECT_REL_NEAR(gToMPerS2(1.0), 9.80665, 1e-15);
  EXPECT_REL_NEAR(gToMPerS2(10.0), 98.0665, 1e-15);
  EXPECT_REL_NEAR(gToMPerS2(-2.5), -24.516625, 1e-15);
  EXPECT_REL_NEAR(mPerS2ToG(9.80665), 1.0, 1e-15);
  // 490.3325 m/s² = 50 × 9.80665: a 50 g shock.
  EXPECT_REL_NEAR(mPerS2ToG(490.3325), 50.0, 1e-15);
  EXPECT_REL_NEAR(mPerS2ToG(gToMPerS2(123.4)), 123.4, 1e-15);
  EXPECT_EQ(gToMPerS2(0.0), 0.0);
}

}  // namespace
}  // namespace ats::units
