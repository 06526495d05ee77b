#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Core>

#include "error.h"

namespace ats::model {

/// Counters of one integration, kept with the result.
struct IntegrationStats {
  long steps = 0;           ///< accepted steps
  long rejectedSteps = 0;   ///< steps retried with a smaller h (error too large, or not finite)
  long rhsEvaluations = 0;  ///< right-hand-side calls
};

struct IntegrationOptions {
  double relativeTolerance = 1e-6;
  double initialStepS = 1e-7;
  double maxStepS = 1e-3;
  long maxSteps = 1000000;
};

/// Adaptive Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4–5) with step
/// rejection, a PI step-size controller, FSAL, and the method's 4th-order continuous extension for
/// dense output at a fixed sample interval. The error of each component is measured against
/// rtol · (scale_i + max(|y_i|)), so `scale` sets the absolute tolerance per component.
/// A step whose stages are not finite is rejected like one with a large error.
template <int N>
class DormandPrince45 {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  /// Integrates y' = system.derivative(t, y) from t0 to tEnd. After each accepted step,
  /// `system.afterStep(y)` returns y with its discrete states updated (a ratchet, for example:
  /// kept out of the ODE because a switch at rounding level in every stage would make each step
  /// fail); the update must leave the derivative at that point unchanged, so FSAL still holds.
  /// Calls `observer.sample(t, y)` at t0 + k·interval for every k with t ≤ tEnd (within rounding)
  /// and `observer.step(t, y)` after each accepted step. Throws ats::Error when the step size
  /// collapses or maxSteps is exceeded.
  template <class System, class Observer>
  static IntegrationStats integrate(const System& system, double t0, Vector y, double tEnd,
                                    double interval, const Vector& scale,
                                    const IntegrationOptions& options, Observer& observer) {
    IntegrationStats stats;
    double t = t0;
    auto rhs = [&system](double time, const Vector& state) {
      return system.derivative(time, state);
    };
    Vector k1 = rhs(t, y);
    ++stats.rhsEvaluations;
    long sampleIndex = 0;
    const long lastSample = static_cast<long>(std::floor((tEnd - t0) / interval + 1e-9));
    observer.sample(t, y);
    ++sampleIndex;

    double h = std::min(options.initialStepS, tEnd - t0);
    double previousError = 1e-4;
    bool justRejected = false;
    Vector k2, k3, k4, k5, k6, k7, yNew, yStage, errorEstimate;
    while (t < tEnd) {
      if (stats.steps >= options.maxSteps) {
        throw Error("the deployment integrator reached its step limit (" +
                        std::to_string(options.maxSteps) + ") at t = " + std::to_string(t) + " s",
                    "raise sim.max_steps, loosen sim.rtol, or check the case for extreme values");
      }
      const bool last = t + h >= tEnd;
      if (last) {
        h = tEnd - t;
      }
      yStage = y + h * (a21 * k1);
      k2 = rhs(t + c2 * h, yStage);
      yStage = y + h * (a31 * k1 + a32 * k2);
      k3 = rhs(t + c3 * h, yStage);
      yStage = y + h * (a41 * k1 + a42 * k2 + a43 * k3);
      k4 = rhs(t + c4 * h, yStage);
      yStage = y + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4);
      k5 = rhs(t + c5 * h, yStage);
      yStage = y + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5);
      k6 = rhs(t + h, yStage);
      yNew = y + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6);
      k7 = rhs(t + h, yNew);
      stats.rhsEvaluations += 6;
      errorEstimate = h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7);

      const Vector tolerance = options.relativeTolerance *
                               (scale.array() + y.cwiseAbs().cwiseMax(yNew.cwiseAbs()).array());
      const double error = std::sqrt((errorEstimate.array() / tolerance.array()).square().mean());
      if (!std::isfinite(error) || !yNew.allFinite() || !k7.allFinite()) {
        ++stats.rejectedSteps;
        justRejected = true;
        h *= 0.25;
        checkStep(h, t);
        continue;
      }
      if (error > 1.0) {
        ++stats.rejectedSteps;
        justRejected = true;
        h *= std::max(0.2, 0.9 * std::pow(error, -0.2));
        checkStep(h, t);
        continue;
      }

      // Accepted: emit the samples that fall inside [t, t + h] from the continuous extension.
      const double tNew = last ? tEnd : t + h;
      while (sampleIndex <= lastSample && t0 + sampleIndex * interval <= tNew + 1e-12 * interval) {
        const double tSample = std::min(t0 + sampleIndex * interval, tNew);
        observer.sample(tSample,
                        denseOutput(y, yNew, k1, k3, k4, k5, k6, k7, h, (tSample - t) / h));
        ++sampleIndex;
      }
      ++stats.steps;
      t = tNew;
      y = system.afterStep(yNew);
      k1 = k7;  // FSAL
      observer.step(t, y);

      // PI controller (Hairer's DOPRI5, β = 0.04): h ← h · 0.9 err^(−0.2+0.75β) err_prev^β,
      // limited to [0.2, 5], and no growth right after a rejected step.
      const double factor =
          0.9 * std::pow(error, -0.2 + 0.75 * kBeta) * std::pow(previousError, kBeta);
      previousError = std::max(error, 1e-4);
      h = std::min(options.maxStepS, h * std::clamp(factor, 0.2, justRejected ? 1.0 : 5.0));
      justRejected = false;
    }
    return stats;
  }

 private:
  static void checkStep(double h, double t) {
    if (h < 1e-14 * std::max(1.0, std::fabs(t))) {
      throw Error("the deployment integrator's step size collapsed at t = " + std::to_string(t) +
                      " s (the right-hand side is not finite or changes too abruptly)",
                  "check the case for extreme or inconsistent values; the model log says more");
    }
  }

  // y(t + θh) from the 7 stages (Hairer's CONTD5): exact at θ = 0 and θ = 1, 4th order between.
  static Vector denseOutput(const Vector& y0, const Vector& y1, const Vector& k1, const Vector& k3,
                            const Vector& k4, const Vector& k5, const Vector& k6, const Vector& k7,
                            double h, double theta) {
    const Vector r2 = y1 - y0;
    const Vector r3 = h * k1 - r2;
    const Vector r4 = r2 - h * k7 - r3;
    const Vector r5 = h * (d1 * k1 + d3 * k3 + d4 * k4 + d5 * k5 + d6 * k6 + d7 * k7);
    const double theta1 = 1.0 - theta;
    return y0 + theta * (r2 + theta1 * (r3 + theta * (r4 + theta1 * r5)));
  }

  static constexpr double kBeta = 0.04;
  static constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
  static constexpr double a21 = 1.0 / 5;
  static constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
  static constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
  static constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                          a54 = -212.0 / 729;
  static constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                          a64 = 49.0 / 176, a65 = -5103.0 / 18656;
  static constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                          b6 = 11.0 / 84;
  static constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                          e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
  static constexpr double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                          d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                          d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;
};

}  // namespace ats::model
