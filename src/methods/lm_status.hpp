// Private to the library: one Eigen Levenberg–Marquardt run with the settings
// the fits share, and how it stopped, in words (multi-position accelerometer
// and gyroscope).
#pragma once

#include <string>
#include <unsupported/Eigen/NonLinearOptimization>

namespace imucal::detail {

/// Describes the stop of an Eigen Levenberg–Marquardt run.
/// @param st the status minimize() returned
/// @param max_function_evaluations the evaluation limit the run had (for the message)
/// @param[out] text the words, e.g. "converged: relative parameter step below tolerance"
/// @return true when the run converged (the solution can be used)
inline bool describe_lm_status(Eigen::LevenbergMarquardtSpace::Status st,
                               int max_function_evaluations, std::string& text) {
  namespace LS = Eigen::LevenbergMarquardtSpace;
  switch (st) {
    case LS::RelativeReductionTooSmall:
      text = "converged: relative reduction of the cost below tolerance";
      return true;
    case LS::RelativeErrorTooSmall:
      text = "converged: relative parameter step below tolerance";
      return true;
    case LS::RelativeErrorAndReductionTooSmall:
      text = "converged: relative cost reduction and parameter step below tolerance";
      return true;
    case LS::CosinusTooSmall:
      text = "converged: residuals orthogonal to the Jacobian (exact optimum)";
      return true;
    case LS::FtolTooSmall:
      text = "converged: no further cost reduction possible at machine precision";
      return true;
    case LS::XtolTooSmall:
      text = "converged: no further parameter change possible at machine precision";
      return true;
    case LS::GtolTooSmall:
      text = "converged: gradient orthogonal to the residuals at machine precision";
      return true;
    case LS::TooManyFunctionEvaluation:
      text =
          "too many residual evaluations (limit " + std::to_string(max_function_evaluations) + ")";
      return false;
    case LS::UserAsked: text = "a residual or Jacobian became non-finite"; return false;
    default: text = "improper solver parameters"; return false;
  }
}

/// What one Levenberg–Marquardt run did.
struct LmRun {
  bool converged = false;  ///< the solution can be used (describe_lm_status())
  std::string status;      ///< how it stopped, in words
  int iterations = 0;      ///< Jacobian evaluations
  int evaluations = 0;     ///< residual evaluations
  double cost = 0.0;       ///< squared norm of the residuals at the end
};

/// Minimises `functor` from `x` with relative tolerance `tolerance` (ftol and
/// xtol; gtol off) and at most `max_function_evaluations` residual
/// evaluations; `x` becomes the solution only when the run converged.
/// @param functor an Eigen DenseFunctor (residuals and Jacobian)
/// @param max_function_evaluations the evaluation limit
/// @param tolerance the relative tolerance
/// @param[in,out] x the start, then the solution when converged
/// @return what the run did
template <typename Functor, typename Vector>
LmRun run_levenberg_marquardt(Functor& functor, int max_function_evaluations, double tolerance,
                              Vector& x) {
  Eigen::LevenbergMarquardt<Functor> lm(functor);
  lm.parameters.maxfev = max_function_evaluations;
  lm.parameters.ftol = tolerance;
  lm.parameters.xtol = tolerance;
  lm.parameters.gtol = 0.0;
  Vector y = x;
  const auto st = lm.minimize(y);
  LmRun out;
  out.iterations = static_cast<int>(lm.njev);
  out.evaluations = static_cast<int>(lm.nfev);
  out.cost = lm.fnorm * lm.fnorm;
  out.converged = describe_lm_status(st, max_function_evaluations, out.status);
  if (out.converged) x = y;
  return out;
}

}  // namespace imucal::detail
