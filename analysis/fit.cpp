// Fitting model parameters to shots (prediction.h): Levenberg–Marquardt (MINPACK's lmder, as
// Eigen's unsupported NonLinearOptimization module implements it) on bounded parameters.
//
// Residuals, for every shot s and every k-th scan i of it with t_i in [0, ratingEndS] from T0:
//   r = w_v · (v_model(t_i) − v_shot(t_i))            velocity, m/s
//   r = w_p · (P2_model(t_i) − P2_shot(t_i)) / 10 kPa  bag pressure, gauge
// with the model's curves filtered as the shot's were (model_curves.h), as predictShot rates them,
// with k chosen so that the residuals are 0.8 ms apart (every 4th scan at 5 kHz): the curves are
// CFC 180-filtered, so closer samples add cost and no information. The cost reported is their
// mean square, Σr²/m.
//
// Besides the chosen parameters, each shot's rupture time relative to T0 is fitted, within a
// scan or two (kRuptureBeforeT0Scans); it is not reported in FitResult (the progress lines show
// it). The ISO 18571 ratings before and after are predictShot's, aligned at T0.
//
// Bounds: each parameter p in [lower, upper] is the image of an unbounded internal variable u,
// p = lower + (upper − lower)(sin u + 1)/2 (the MINUIT mapping), so every trial case is inside the
// bounds and no step is ever refused. The Jacobian is by forward differences in u (one model run
// per model parameter, none for a rupture time), with steps of about 10⁻³ of the parameter, on
// model runs at rtol ≤ 1e-9 (see kFitRelativeTolerance): far above the integrator's output noise,
// well inside the curvature.
//
// Uncertainty: at the solution the Jacobian is recomputed in the parameters themselves (forward,
// or backward at an upper bound), and the covariance is (JᵀJ)⁻¹ · RSS/(m − n) corrected for the
// correlation of neighbouring residuals (standardErrors); a direction the residuals do not see
// makes the standard errors of the parameters in it infinite (null in the JSON).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <unsupported/Eigen/NonLinearOptimization>

#include "model/error.h"
#include "model/geometry.h"
#include "model/simulation.h"
#include "model_curves.h"
#include "prediction.h"

namespace ats::analysis {
namespace {

using nlohmann::json;

constexpr double kPressureUnitPa = 1e4;       // P2 residuals in units of 10 kPa
constexpr double kResidualSpacingS = 0.8e-3;  // every 4th scan at 5 kHz
constexpr double kRelativeStep = 1e-3;        // finite-difference step, relative
// The rupture time of each shot is fitted too, in [T0 − 2 scans, T0 + 1 scan]: T0 is the first
// scan that shows the P2 rise (analysis/signal.h), so the diaphragm opened up to a scan before
// it (exactly one on the simulated rig, whose rupture is on a scan boundary), and T0's
// refinement may err by a scan. Left at T0, that offset biases every parameter that sets the
// timing (ξ, C_D by several standard errors on the simulated rig). It needs no model run.
constexpr double kRuptureBeforeT0Scans = 2;
constexpr double kRuptureAfterT0Scans = 1;
constexpr double kOversampling = 4;  // model output rate / shot rate in the fit's runs
// The fit's model runs use at most this rtol: at the case files' 1e-7 the adaptive step
// selection makes the velocity jitter by ~3e-5 m/s from one parameter value to the next, which
// spoils 10⁻³ differences by 10–40 %; at 1e-9 they agree with 10⁻⁴ differences to ~1 %, for
// about twice the cost of a run (0.8 ms for 0.1 s of the calibrated case).
constexpr double kFitRelativeTolerance = 1e-9;

std::string formatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

/// A parameter the fit can vary: its case-file key, short name, the range case files allow
/// (model/case_file.cpp), and where it lives in the bag's parameters.
struct Spec {
  const char* shortName;
  const char* key;
  const char* unit;
  double min;
  double max;
  bool minExclusive;
  double model::BagParams::*member;
};

const std::vector<Spec>& specs() {
  static const std::vector<Spec> table = {
      {"xi", "bag.area_volume_fraction_xi", "", 0, 1, true, &model::BagParams::areaVolumeFraction},
      {"theta", "bag.contact_volume_fraction_theta", "", 0, 1, true,
       &model::BagParams::contactVolumeFraction},
      {"a0", "bag.a0_over_a", "", -1, 1, false, &model::BagParams::a0OverA},
      {"cd", "bag.discharge_coefficient_choked", "", 0, 1, true,
       &model::BagParams::dischargeChoked},
      {"leak", "bag.leak_area_m2", "m²", 0, 1, false, &model::BagParams::leakAreaM2},
      {"x0", "bag.x0_m", "m", 0, 3, true, &model::BagParams::x0M},
  };
  return table;
}

std::string allowedNames() {
  std::string text;
  for (const Spec& s : specs()) {
    text += (text.empty() ? "" : ", ") + std::string(s.shortName) + " (" + s.key + ")";
  }
  return text;
}

const Spec& specFor(const std::string& name) {
  for (const Spec& s : specs()) {
    if (name == s.shortName || name == s.key) {
      return s;
    }
  }
  throw InputError(name, "is not a parameter the fit can vary: allowed " + allowedNames(),
                   "give the short name or the case-file key");
}

std::string rangeText(const Spec& s) {
  const std::string unit = *s.unit != '\0' ? std::string(" ") + s.unit : "";
  return formatNumber(s.min) + (s.minExclusive ? " < " : " <= ") +
         "value <= " + formatNumber(s.max) + unit;
}

bool inRange(const Spec& s, double x) {
  return (s.minExclusive ? x > s.min : x >= s.min) && x <= s.max;
}

/// The fitted parameters applied to a case. C_D: the paper uses one coefficient for both flow
/// regimes (MODEL.md §2), so when the case has C_D0 = C_D, C_D0 moves with it (as the simulated
/// rig's shot-to-shot spread does); a case with distinct coefficients keeps its C_D0.
struct Applier {
  std::vector<const Spec*> specs;
  bool tieUnchoked = false;

  void apply(model::Case& c, const Eigen::VectorXd& p) const {
    for (std::size_t j = 0; j < specs.size(); ++j) {
      c.bag.*(specs[j]->member) = p[static_cast<Eigen::Index>(j)];
      if (tieUnchoked && specs[j]->member == &model::BagParams::dischargeChoked) {
        c.bag.dischargeUnchoked = p[static_cast<Eigen::Index>(j)];
      }
    }
  }
};

/// The relations of model/case_file.cpp's consistency check that involve fitted parameters.
/// Each involves one parameter and is monotonic in it, so a case valid at the lower and at the
/// upper bounds is valid everywhere in the box. `which` says what is checked ("lower bound").
void checkRelations(const model::Case& c, const std::string& which) {
  const model::BagParams& bag = c.bag;
  if (!(bag.contactVolumeFraction * bag.deployedVolumeM3 > bag.initialVolumeM3)) {
    throw InputError("bag.contact_volume_fraction_theta",
                     "the " + which + " " + formatNumber(bag.contactVolumeFraction) +
                         " is too small: theta * bag.deployed_volume_m3 must exceed "
                         "bag.initial_volume_m3, allowed " +
                         formatNumber(bag.initialVolumeM3 / bag.deployedVolumeM3) +
                         " < value <= 1");
  }
  if (!(model::BagGeometry(bag).maxVolume(bag.x0M) > bag.initialVolumeM3)) {
    throw InputError("bag.a0_over_a", "the " + which + " " + formatNumber(bag.a0OverA) +
                                          " makes V_max(x0) smaller than the folded bag "
                                          "(bag.initial_volume_m3): raise it");
  }
  if (!(bag.x0M < bag.travelM)) {
    throw InputError("bag.x0_m", "the " + which + " " + formatNumber(bag.x0M) +
                                     " m is not below bag.travel_m (" + formatNumber(bag.travelM) +
                                     " m)");
  }
}

/// One shot's share of the residuals: the scans it compares and the measured values there.
struct ShotResiduals {
  std::vector<std::size_t> scans;  ///< from T0: t = scan / rate
  std::vector<double> velocityMS, bagPressurePa;
  double endS = 0;  ///< the time of the last one
};

ShotResiduals residualSamples(const ShotAnalysis& shot, double ratingEndS, std::size_t index) {
  const std::size_t n = shot.timeS.size();
  const std::string field = "shot " + std::to_string(index + 1);
  if (n < 2 || shot.velocityMS.size() != n || shot.p2Pa.size() != n) {
    throw InputError(field, "the analysed shot needs its time base, velocity and P2");
  }
  if (!(ratingEndS > 0 && ratingEndS <= shot.timeS.back())) {
    throw InputError(field, "the fit interval [0, " + formatNumber(ratingEndS) +
                                " s] runs past the shot's last sample at " +
                                formatNumber(shot.timeS.back()) + " s from T0");
  }
  const double rate = detail::shotRateHz(shot);
  const auto stride = static_cast<std::size_t>(std::max(1.0, std::round(kResidualSpacingS * rate)));
  std::size_t t0 = 0;  // the first scan at or after T0
  while (t0 < n && shot.timeS[t0] < 0) {
    ++t0;
  }
  ShotResiduals r;
  for (std::size_t i = t0; i < n && shot.timeS[i] <= ratingEndS + 1e-9 / rate; i += stride) {
    r.scans.push_back(i - t0);
    r.velocityMS.push_back(shot.velocityMS[i]);
    r.bagPressurePa.push_back(shot.p2Pa[i]);
    r.endS = shot.timeS[i];
  }
  return r;
}

/// The least-squares problem in the parameters p (not the internal u): the n model parameters,
/// then one rupture time per shot (s from T0, see kRuptureBeforeT0Scans); residuals and the
/// forward-difference Jacobian, counting model runs.
class Problem {
 public:
  Problem(const std::vector<model::Case>& deployments, const std::vector<ShotAnalysis>& shots,
          const FitOptions& options, Applier applier)
      : options_(options), applier_(std::move(applier)), shots_(shots) {
    for (std::size_t s = 0; s < shots.size(); ++s) {
      samples_.push_back(residualSamples(shots[s], options.ratingEndS, s));
      model::Case c = deployments[s];
      // Oversampled so that a rupture between scans interpolates well, and past the last
      // residual by the filter's margin and the largest rupture offset (model_curves.h).
      const double rate = detail::shotRateHz(shots[s]);
      c.sim.endTimeS =
          samples_.back().endS + detail::filterMarginS(rate) + (kRuptureBeforeT0Scans + 1) / rate;
      c.sim.outputRateHz = kOversampling * rate;
      c.sim.relativeTolerance = std::min(c.sim.relativeTolerance, kFitRelativeTolerance);
      cases_.push_back(c);
      const std::size_t channels =
          (options.velocityWeight > 0 ? 1 : 0) + (options.pressureWeight > 0 ? 1 : 0);
      const std::size_t count = samples_.back().scans.size();
      for (std::size_t channel = 0; channel < channels; ++channel) {
        std::vector<Eigen::Index> block;
        for (std::size_t i = 0; i < count; ++i) {
          block.push_back(static_cast<Eigen::Index>(values_ + i * channels + channel));
        }
        blocks_.push_back(std::move(block));
      }
      values_ += static_cast<int>(channels * count);
    }
    runsAt_.resize(cases_.size());
  }

  /// The residuals of each shot's each curve, in time order (they are interleaved in r).
  const std::vector<std::vector<Eigen::Index>>& blocks() const { return blocks_; }

  int values() const { return values_; }
  int modelRuns() const { return runs_; }
  Eigen::Index modelParameters() const { return static_cast<Eigen::Index>(applier_.specs.size()); }

  /// r(p), m values. Kept: the last r (LM asks for the Jacobian where it has just evaluated) and
  /// the runs of the last model parameters (a rupture time alone needs no new run).
  Eigen::VectorXd residuals(const Eigen::VectorXd& p) {
    if (lastP_.size() == p.size() && lastP_ == p) {
      return lastR_;
    }
    const Eigen::Index n = modelParameters();
    const Eigen::VectorXd parameters = p.head(n);
    if (!(runsFor_.size() == n && runsFor_ == parameters)) {
      for (std::size_t s = 0; s < cases_.size(); ++s) {
        model::Case c = cases_[s];
        applier_.apply(c, parameters);
        runsAt_[s] = model::simulate(c);
        ++runs_;
      }
      runsFor_ = parameters;
    }
    Eigen::VectorXd r(values_);
    Eigen::Index at = 0;
    for (std::size_t s = 0; s < cases_.size(); ++s) {
      const ShotResiduals& shot = samples_[s];
      const detail::ModelCurves curves =
          detail::curvesOnShot(runsAt_[s], cases_[s].gas.ambientPressurePa, shots_[s], shot.endS,
                               p[n + static_cast<Eigen::Index>(s)]);
      for (std::size_t i = 0; i < shot.scans.size(); ++i) {
        const std::size_t j = std::min(shot.scans[i], curves.timeS.size() - 1);
        if (options_.velocityWeight > 0) {
          r[at++] = options_.velocityWeight * (curves.velocityMS[j] - shot.velocityMS[i]);
        }
        if (options_.pressureWeight > 0) {
          r[at++] = options_.pressureWeight * (curves.bagPressurePa[j] - shot.bagPressurePa[i]) /
                    kPressureUnitPa;
        }
      }
    }
    lastP_ = p;
    lastR_ = r;
    return r;
  }

  /// J = ∂r/∂p by forward differences of ~10⁻³ of each parameter (backward where the step would
  /// leave [lower, upper]). The columns go from the last (the rupture times) to the first, so
  /// the rupture times reuse the runs at p.
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& p, const Eigen::VectorXd& r0,
                           const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
    Eigen::MatrixXd j(values_, p.size());
    for (Eigen::Index c = p.size(); c-- > 0;) {
      double h = kRelativeStep * std::max(std::fabs(p[c]), 1e-2 * (upper[c] - lower[c]));
      if (p[c] + h > upper[c]) {
        h = -h;
      }
      Eigen::VectorXd q = p;
      q[c] += h;
      j.col(c) = (residuals(q) - r0) / (q[c] - p[c]);
    }
    return j;
  }

 private:
  FitOptions options_;
  Applier applier_;
  const std::vector<ShotAnalysis>& shots_;
  std::vector<ShotResiduals> samples_;
  std::vector<model::Case> cases_;
  int values_ = 0;
  int runs_ = 0;
  Eigen::VectorXd lastP_, lastR_;
  Eigen::VectorXd runsFor_;
  std::vector<model::SimulationResult> runsAt_;
  std::vector<std::vector<Eigen::Index>> blocks_;
};

/// Standard errors of the first `reported` parameters at the solution: J the Jacobian in the
/// parameters, r the residuals, `blocks` the residuals of each curve in time order.
///
/// (JᵀJ)⁻¹ · RSS/(m − n) assumes independent residuals. Those of CFC-filtered curves, and of a
/// velocity integrated from the acceleration, are not: neighbouring residuals share most of their
/// noise (and model error), and the plain formula understates the uncertainty several times
/// (on the simulated rig the recovered ξ and C_D sat 4–10 of its standard errors from the truth,
/// at the rig's noise and at 10×). So each curve's residuals are taken as an AR(1) process
/// — variance σ_b² = their mean square × m/(m − n), lag-one correlation ρ_b from their own
/// sequence (clamped to [0, 0.99]) — and the covariance is the sandwich
/// (JᵀJ)⁻¹ (Σ_b J_bᵀ Σ_b J_b) (JᵀJ)⁻¹ with (Σ_b)_ik = σ_b² ρ_b^|i−k|. With ρ = 0 it is the
/// plain formula. A direction of the parameters the residuals do not see (a zero singular value
/// of J) makes the standard errors of the parameters in it infinite.
std::vector<double> standardErrors(const Eigen::MatrixXd& j, const Eigen::VectorXd& r,
                                   const std::vector<std::vector<Eigen::Index>>& blocks,
                                   Eigen::Index reported) {
  const Eigen::Index unknowns = j.cols();
  const auto m = static_cast<double>(j.rows());
  const double dof = m / (m - static_cast<double>(unknowns));
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeThinV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  const Eigen::MatrixXd& v = svd.matrixV();
  const double cutoff = sigma.size() > 0 ? sigma[0] * 1e-10 : 0.0;

  // (JᵀJ)⁻¹ on the seen directions; which parameters touch an unseen one.
  Eigen::MatrixXd inverse = Eigen::MatrixXd::Zero(unknowns, unknowns);
  std::vector<bool> unseen(static_cast<std::size_t>(unknowns), false);
  for (Eigen::Index k = 0; k < sigma.size(); ++k) {
    if (sigma[k] > cutoff) {
      inverse += v.col(k) * v.col(k).transpose() / (sigma[k] * sigma[k]);
      continue;
    }
    for (Eigen::Index a = 0; a < unknowns; ++a) {
      unseen[static_cast<std::size_t>(a)] =
          unseen[static_cast<std::size_t>(a)] || std::fabs(v(a, k)) > 1e-8;
    }
  }

  // Σ_b J_bᵀ Σ_b J_b
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(unknowns, unknowns);
  for (const std::vector<Eigen::Index>& block : blocks) {
    const auto length = static_cast<Eigen::Index>(block.size());
    if (length == 0) {
      continue;
    }
    Eigen::VectorXd rb(length);
    Eigen::MatrixXd jb(length, unknowns);
    for (Eigen::Index i = 0; i < length; ++i) {
      rb[i] = r[block[static_cast<std::size_t>(i)]];
      jb.row(i) = j.row(block[static_cast<std::size_t>(i)]);
    }
    const double power = rb.squaredNorm();
    const double variance = dof * power / static_cast<double>(length);
    double rho = 0;
    if (power > 0 && length > 1) {
      rho = rb.head(length - 1).dot(rb.tail(length - 1)) / power;
    }
    rho = std::clamp(rho, 0.0, 0.99);
    Eigen::MatrixXd covariance(length, length);
    for (Eigen::Index i = 0; i < length; ++i) {
      for (Eigen::Index k = 0; k < length; ++k) {
        covariance(i, k) = variance * std::pow(rho, static_cast<double>(std::abs(i - k)));
      }
    }
    meat += jb.transpose() * covariance * jb;
  }
  const Eigen::MatrixXd covariance = inverse * meat * inverse;
  std::vector<double> errors;
  for (Eigen::Index a = 0; a < reported; ++a) {
    errors.push_back(unseen[static_cast<std::size_t>(a)]
                         ? std::numeric_limits<double>::infinity()
                         : std::sqrt(std::max(0.0, covariance(a, a))));
  }
  return errors;
}

/// p = lower + (upper − lower)(sin u + 1)/2 and its inverse.
struct BoundMap {
  Eigen::VectorXd lower, upper;

  Eigen::VectorXd toP(const Eigen::VectorXd& u) const {
    return lower.array() + (upper - lower).array() * (u.array().sin() + 1.0) / 2.0;
  }
  Eigen::VectorXd toU(const Eigen::VectorXd& p) const {
    const Eigen::ArrayXd s = (2.0 * (p - lower).array() / (upper - lower).array() - 1.0);
    return s.max(-1.0).min(1.0).asin().matrix();
  }
  /// dp/du
  Eigen::VectorXd slope(const Eigen::VectorXd& u) const {
    return ((upper - lower).array() * u.array().cos() / 2.0).matrix();
  }
};

/// The functor Eigen's LevenbergMarquardt drives, in the internal variables u.
struct LmFunctor {
  Problem& problem;
  const BoundMap& map;

  int values() const { return problem.values(); }

  int operator()(const Eigen::VectorXd& u, Eigen::VectorXd& fvec) {
    fvec = problem.residuals(map.toP(u));
    return 0;
  }

  /// Forward differences in u with a step that moves p by ~10⁻³ of itself.
  int df(const Eigen::VectorXd& u, Eigen::MatrixXd& fjac) {
    const Eigen::VectorXd p = map.toP(u);
    const Eigen::VectorXd r0 = problem.residuals(p);
    const Eigen::VectorXd slope = map.slope(u);
    fjac.resize(problem.values(), u.size());
    for (Eigen::Index c = u.size(); c-- > 0;) {  // rupture times first: no new runs
      const double dp =
          kRelativeStep * std::max(std::fabs(p[c]), 1e-2 * (map.upper[c] - map.lower[c]));
      // At a bound sin u is flat: cap the step in u (0.05 rad) rather than divide by ~0.
      const double h = std::min(0.05, dp / std::max(std::fabs(slope[c]), 1e-300));
      Eigen::VectorXd v = u;
      v[c] += h;
      fjac.col(c) = (problem.residuals(map.toP(v)) - r0) / h;
    }
    return static_cast<int>(u.size());  // function evaluations made (r0 is cached)
  }
};

double meanSquare(const Eigen::VectorXd& r) {
  return r.size() > 0 ? r.squaredNorm() / static_cast<double>(r.size()) : 0.0;
}

std::string stopReasonText(Eigen::LevenbergMarquardtSpace::Status status) {
  using namespace Eigen::LevenbergMarquardtSpace;
  switch (status) {
    case RelativeReductionTooSmall:
      return "converged: the relative reduction of the cost is below ftol";
    case RelativeErrorTooSmall:
      return "converged: the relative change of the parameters is below xtol";
    case RelativeErrorAndReductionTooSmall:
      return "converged: the relative reduction of the cost and the relative change of the "
             "parameters are below ftol and xtol";
    case CosinusTooSmall:
      return "converged: the residuals are orthogonal to the Jacobian (gtol)";
    case TooManyFunctionEvaluation:
      return "stopped: too many model runs";
    case FtolTooSmall:
    case XtolTooSmall:
    case GtolTooSmall:
      return "converged: no further reduction is possible at machine precision";
    default:
      return "stopped: status " + std::to_string(static_cast<int>(status));
  }
}

/// "iteration 3: cost 1.234e-02, xi=0.3312, cd=0.6791, rupture 1 at T0-0.198 ms (17 model runs)"
std::string progressLine(int iteration, double cost, const std::vector<std::string>& names,
                         const Eigen::VectorXd& p, int runs) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.3e", cost);
  std::string line = "iteration " + std::to_string(iteration) + ": cost " + buffer;
  const auto n = static_cast<Eigen::Index>(names.size());
  for (Eigen::Index j = 0; j < p.size(); ++j) {
    if (j < n) {
      std::snprintf(buffer, sizeof buffer, "%.6g", p[j]);
      line += ", " + names[static_cast<std::size_t>(j)] + "=" + buffer;
    } else {
      std::snprintf(buffer, sizeof buffer, "%+.3f", p[j] * 1e3);
      line += ", rupture " + std::to_string(j - n + 1) + " at T0" + buffer + " ms";
    }
  }
  return line + " (" + std::to_string(runs) + " model runs)";
}

json ratingJson(const Iso18571Rating& r) {
  return {{"total", r.total},
          {"corridor", r.corridor},
          {"phase", r.phase},
          {"magnitude", r.magnitude},
          {"slope", r.slope},
          {"phase_shift_samples", r.phaseShiftSamples},
          {"time_step_s", r.timeStepS},
          {"start_s", r.startS},
          {"end_s", r.endS},
          {"grade", r.grade()}};
}

}  // namespace

FitResult fitShots(const std::vector<model::Case>& deployments,
                   const std::vector<ShotAnalysis>& shots, const FitOptions& options,
                   const std::function<void(const std::string&)>& progress) {
  // --- The inputs, refused with what is allowed.
  if (shots.empty() || deployments.size() != shots.size()) {
    throw InputError("shots", "a fit needs one case per shot and at least one shot (" +
                                  std::to_string(deployments.size()) + " cases, " +
                                  std::to_string(shots.size()) + " shots)");
  }
  if (options.parameters.empty()) {
    throw InputError("parameters", "no parameter to fit", "choose from: " + allowedNames());
  }
  if (!(options.velocityWeight >= 0 && options.pressureWeight >= 0) ||
      !(options.velocityWeight > 0 || options.pressureWeight > 0)) {
    throw InputError("weights", "the velocity and pressure weights must be >= 0, not both 0");
  }
  if (options.maxIterations < 1) {
    throw InputError("iterations",
                     std::to_string(options.maxIterations) + " is out of range: allowed >= 1");
  }
  Applier applier;
  std::vector<std::string> names, shortNames;
  const auto n = static_cast<Eigen::Index>(options.parameters.size());
  Eigen::VectorXd lower(n), upper(n), initial(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const FitParameter& given = options.parameters[static_cast<std::size_t>(j)];
    const Spec& spec = specFor(given.key);
    for (const Spec* earlier : applier.specs) {
      if (earlier == &spec) {
        throw InputError(spec.key, "is listed twice", "list each parameter once");
      }
    }
    if (!(given.lower < given.upper)) {
      throw InputError(spec.key, "the bounds [" + formatNumber(given.lower) + ", " +
                                     formatNumber(given.upper) + "] are empty: lower < upper");
    }
    if (!inRange(spec, given.lower) || !inRange(spec, given.upper)) {
      throw InputError(spec.key, "the bounds [" + formatNumber(given.lower) + ", " +
                                     formatNumber(given.upper) +
                                     "] leave the case file's range: allowed " + rangeText(spec));
    }
    if (!(given.initial >= given.lower && given.initial <= given.upper)) {
      throw InputError(spec.key, "the initial value " + formatNumber(given.initial) +
                                     " is outside its bounds [" + formatNumber(given.lower) + ", " +
                                     formatNumber(given.upper) + "]");
    }
    applier.specs.push_back(&spec);
    names.emplace_back(spec.key);
    shortNames.emplace_back(spec.shortName);
    lower[j] = given.lower;
    upper[j] = given.upper;
    initial[j] = given.initial;
  }
  // C_D0 is tied to C_D only when every case uses the paper's single coefficient.
  applier.tieUnchoked = true;
  for (const model::Case& c : deployments) {
    applier.tieUnchoked = applier.tieUnchoked && c.bag.dischargeChoked == c.bag.dischargeUnchoked;
  }
  for (const model::Case& c : deployments) {
    const auto check = [&](const Eigen::VectorXd& p, const std::string& which) {
      model::Case corner = c;
      applier.apply(corner, p);
      checkRelations(corner, which);
    };
    check(lower, "lower bound");
    check(upper, "upper bound");
    check(initial, "initial value");
  }

  // The full vector: the model parameters, then each shot's rupture time from T0
  // (kRuptureBeforeT0Scans), started half a scan before T0.
  const auto shotCount = static_cast<Eigen::Index>(shots.size());
  const Eigen::Index total = n + shotCount;
  BoundMap map{Eigen::VectorXd(total), Eigen::VectorXd(total)};
  map.lower.head(n) = lower;
  map.upper.head(n) = upper;
  Eigen::VectorXd start(total);
  start.head(n) = initial;
  for (Eigen::Index s = 0; s < shotCount; ++s) {
    const double scan = 1.0 / detail::shotRateHz(shots[static_cast<std::size_t>(s)]);
    map.lower[n + s] = -kRuptureBeforeT0Scans * scan;
    map.upper[n + s] = kRuptureAfterT0Scans * scan;
    start[n + s] = -0.5 * scan;
  }

  Problem problem(deployments, shots, options, applier);
  if (problem.values() <= total) {
    throw InputError("fit interval", "the shots give " + std::to_string(problem.values()) +
                                         " residuals for " + std::to_string(total) +
                                         " unknowns: lengthen the interval");
  }

  FitResult result;
  result.parameters = options.parameters;
  result.keys = names;

  // --- Ratings before (predictShot: aligned at T0).
  auto rateAll = [&](const Eigen::VectorXd& p, std::vector<Iso18571Rating>& velocity,
                     std::vector<Iso18571Rating>& pressure) {
    for (std::size_t s = 0; s < shots.size(); ++s) {
      model::Case c = deployments[s];
      applier.apply(c, p);
      const Prediction prediction = predictShot(c, shots[s], options.ratingEndS);
      velocity.push_back(prediction.velocityRating);
      pressure.push_back(prediction.bagPressureRating);
    }
  };
  rateAll(initial, result.velocityBefore, result.pressureBefore);

  // --- Levenberg–Marquardt in u.
  LmFunctor functor{problem, map};
  Eigen::LevenbergMarquardt<LmFunctor> lm(functor);
  // Near the minimum a relative cost change δ corresponds to a parameter error of about
  // √(δ (m − n)) standard errors: 10⁻⁶ is ≈ 0.02 SE for m ~ 500, and well above the
  // integrator's noise in the cost at kFitRelativeTolerance.
  lm.parameters.ftol = 1e-6;
  lm.parameters.xtol = 1e-6;
  lm.parameters.maxfev = static_cast<Eigen::Index>(options.maxIterations) * (total + 1) * 4;
  Eigen::VectorXd u = map.toU(start);
  auto status = lm.minimizeInit(u);
  if (status == Eigen::LevenbergMarquardtSpace::ImproperInputParameters) {
    throw Error("fit: Levenberg–Marquardt refused its inputs (" + std::to_string(problem.values()) +
                " residuals, " + std::to_string(total) + " unknowns)");
  }
  const double costBefore = lm.fnorm * lm.fnorm / problem.values();
  if (progress) {
    progress(progressLine(0, costBefore, shortNames, map.toP(u), problem.modelRuns()));
  }
  status = Eigen::LevenbergMarquardtSpace::Running;
  int iterations = 0;
  while (status == Eigen::LevenbergMarquardtSpace::Running && iterations < options.maxIterations) {
    status = lm.minimizeOneStep(u);
    ++iterations;
    if (progress) {
      progress(progressLine(iterations, lm.fnorm * lm.fnorm / problem.values(), shortNames,
                            map.toP(u), problem.modelRuns()));
    }
  }
  result.iterations = iterations;
  result.stopReason = status == Eigen::LevenbergMarquardtSpace::Running
                          ? "stopped: the iteration limit (" +
                                std::to_string(options.maxIterations) + ") was reached"
                          : stopReasonText(status);

  // --- The solution, its residuals and the Jacobian in p; the model parameters' standard
  // errors from the whole covariance (their correlation with the rupture times included).
  const Eigen::VectorXd p = map.toP(u);
  const Eigen::VectorXd r = problem.residuals(p);
  const Eigen::MatrixXd j = problem.jacobian(p, r, map.lower, map.upper);
  result.values.assign(p.data(), p.data() + n);
  result.standardErrors = standardErrors(j, r, problem.blocks(), n);
  result.costBefore = costBefore;
  result.costAfter = meanSquare(r);

  // --- Ratings after.
  rateAll(p.head(n), result.velocityAfter, result.pressureAfter);
  result.modelRuns = problem.modelRuns() + 2 * static_cast<int>(shots.size());
  return result;
}

std::vector<FitParameter> fitParametersFrom(const std::string& names, const model::Case& base) {
  std::vector<FitParameter> parameters;
  std::stringstream list(names);
  for (std::string name; std::getline(list, name, ',');) {
    if (name.empty())
      continue;
    const Spec& spec = specFor(name);
    const double initial = base.bag.*(spec.member);
    // Strictly inside an exclusive bound, so the fit never reaches an invalid case.
    const double floor = spec.min + (spec.minExclusive ? 1e-9 * (spec.max - spec.min) : 0.0);
    const double halfWidth = initial != 0 ? 0.5 * std::fabs(initial) : 0.01 * (spec.max - spec.min);
    parameters.push_back({spec.key, initial, std::max(floor, initial - halfWidth),
                          std::min(spec.max, initial + halfWidth)});
  }
  if (parameters.empty()) {
    throw InputError("--params", "no parameter given", "choose from: " + allowedNames());
  }
  return parameters;
}

json fitJson(const FitResult& result) {
  json parameters = json::array();
  for (std::size_t j = 0; j < result.keys.size(); ++j) {
    const double se = j < result.standardErrors.size() ? result.standardErrors[j] : 0.0;
    json entry = {{"key", result.keys[j]},
                  {"value", j < result.values.size() ? result.values[j] : 0.0},
                  {"standard_error", std::isfinite(se) ? json(se) : json(nullptr)}};
    if (j < result.parameters.size()) {
      entry["initial"] = result.parameters[j].initial;
      entry["bounds"] = {result.parameters[j].lower, result.parameters[j].upper};
    }
    parameters.push_back(entry);
  }
  auto ratings = [](const std::vector<Iso18571Rating>& velocity,
                    const std::vector<Iso18571Rating>& pressure) {
    json shots = json::array();
    for (std::size_t s = 0; s < velocity.size() && s < pressure.size(); ++s) {
      shots.push_back(
          {{"velocity", ratingJson(velocity[s])}, {"bag_pressure", ratingJson(pressure[s])}});
    }
    return shots;
  };
  return {{"parameters", parameters},
          {"iterations", result.iterations},
          {"model_runs", result.modelRuns},
          {"cost",
           {{"before", result.costBefore},
            {"after", result.costAfter},
            {"definition",
             "mean square of the residuals: velocity in m/s and P2 in 10 kPa, weighted"}}},
          {"iso18571",
           {{"before", ratings(result.velocityBefore, result.pressureBefore)},
            {"after", ratings(result.velocityAfter, result.pressureAfter)}}},
          {"stop_reason", result.stopReason}};
}

}  // namespace ats::analysis
