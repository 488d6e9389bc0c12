// Private to the library: how Eigen's Levenberg–Marquardt stopped, in words,
// for the fits that report it (multi-position accelerometer and gyroscope).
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
      text = "too many residual evaluations (limit " + std::to_string(max_function_evaluations) + ")";
      return false;
    case LS::UserAsked:
      text = "a residual or Jacobian became non-finite";
      return false;
    default:
      text = "improper solver parameters";
      return false;
  }
}

}  // namespace imucal::detail
