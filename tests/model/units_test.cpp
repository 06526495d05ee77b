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

}  // namespace
}  // namespace ats::units
