// Private to the library (and its tests): the integration of the gyroscope
// multi-position fit checked against its references.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "imucal/recording.hpp"
#include "imucal/types.hpp"

namespace imucal::detail {

/// The rotations and transition Jacobians of gyro_multi_position.cpp computed
/// both ways.
struct GyroIntegrationCheck {
  /// Rotations by the batched (side-by-side, vectorised) RK4 the fit uses.
  std::vector<Mat3> batch;
  /// The same by the one-window scalar RK4 (the reference).
  std::vector<Mat3> scalar;
  /// Residual Jacobian (2 rows per window; 9 or 12 columns) by the adjoint of
  /// the RK4 steps, as the fit uses.
  Eigen::MatrixXd adjoint;
  /// The same by automatic differentiation through the scalar RK4 (the reference).
  Eigen::MatrixXd automatic;
  /// The residuals from the adjoint and from the automatic-differentiation evaluation.
  Eigen::VectorXd r_adjoint, r_automatic;
};

/// Integrates the windows [first, second] of `rec` with the rate `S (raw - b)`
/// (rad/s) both ways; the residuals carry `a0` (unit) and are projected on the
/// tangent plane of `a1` (unit), as the fit's.
GyroIntegrationCheck gyro_integration_check(
    const Recording& rec, const std::vector<std::pair<std::size_t, std::size_t>>& windows,
    const Mat3& S, const Vec3& b, const Vec3& a0, const Vec3& a1, bool refine_bias);

}  // namespace imucal::detail
