#pragma once

#include <cmath>
#include <string>
#include <utility>

#include "error.h"

namespace ats::model {

struct RootResult {
  double x = 0;
  double fx = 0;
  int evaluations = 0;
};

/// Brent's method (Brent 1973, *Algorithms for Minimization without Derivatives*, ch. 4): a root of
/// f in [lo, hi], where f(lo) and f(hi) differ in sign, to within `tolerance` in x. Inverse
/// quadratic interpolation or the secant where they make progress, bisection otherwise, so it
/// never does worse than bisection. Throws ats::Error when the interval does not bracket a root.
template <class F>
RootResult brentRoot(F&& f, double lo, double hi, double tolerance, int maxEvaluations = 100) {
  double a = lo, b = hi;
  double fa = f(a), fb = f(b);
  int evaluations = 2;
  if (fa * fb > 0.0) {
    throw Error("no root between " + std::to_string(lo) + " and " + std::to_string(hi) +
                    ": f = " + std::to_string(fa) + " and " + std::to_string(fb) + " (same sign)",
                "widen the search interval or check that the target value is reachable");
  }
  double c = a, fc = fa;
  double step = b - a, previousStep = step;
  while (evaluations < maxEvaluations) {
    if (fb * fc > 0.0) {  // keep the root between b and c
      c = a;
      fc = fa;
      step = previousStep = b - a;
    }
    if (std::fabs(fc) < std::fabs(fb)) {  // b is the best estimate
      a = b;
      b = c;
      c = a;
      fa = fb;
      fb = fc;
      fc = fa;
    }
    const double tol = 2.0 * 1e-16 * std::fabs(b) + 0.5 * tolerance;
    const double half = 0.5 * (c - b);
    if (std::fabs(half) <= tol || fb == 0.0) {
      return {b, fb, evaluations};
    }
    if (std::fabs(previousStep) >= tol && std::fabs(fa) > std::fabs(fb)) {
      double p, q;
      const double s = fb / fa;
      if (a == c) {  // secant
        p = 2.0 * half * s;
        q = 1.0 - s;
      } else {  // inverse quadratic interpolation
        const double qa = fa / fc, r = fb / fc;
        p = s * (2.0 * half * qa * (qa - r) - (b - a) * (r - 1.0));
        q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0.0) {
        q = -q;
      } else {
        p = -p;
      }
      if (2.0 * p < std::min(3.0 * half * q - std::fabs(tol * q), std::fabs(previousStep * q))) {
        previousStep = step;
        step = p / q;
      } else {
        step = half;
        previousStep = step;
      }
    } else {
      step = half;
      previousStep = step;
    }
    a = b;
    fa = fb;
    b += std::fabs(step) > tol ? step : (half > 0 ? tol : -tol);
    fb = f(b);
    ++evaluations;
  }
  throw Error(
      "the root search did not converge in " + std::to_string(maxEvaluations) + " evaluations",
      "loosen the tolerance");
}

}  // namespace ats::model
