#pragma once

#include <cmath>

#include <gtest/gtest.h>

namespace ats::test {

/// The one tolerance helper: |actual − expected| ≤ relative · |expected| (+ an absolute floor for
/// expected values at or near zero). Prints both values and the relative error on failure.
inline ::testing::AssertionResult isNear(double actual, double expected, double relative,
                                         double absolute = 0.0) {
  const double error = std::fabs(actual - expected);
  if (error <= relative * std::fabs(expected) + absolute) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "actual " << actual << " vs expected " << expected << ": relative error "
         << (expected != 0.0 ? error / std::fabs(expected) : error) << " exceeds " << relative;
}

}  // namespace ats::test

#define EXPECT_REL_NEAR(actual, expected, relative) \
  EXPECT_TRUE(::ats::test::isNear((actual), (expected), (relative)))
