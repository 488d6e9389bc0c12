/// @file gram_schmidt.hpp
/// @brief The reference table method: Gram–Schmidt 3-pose calibration of an
///        accelerometer on a levelled table.
///
/// The bias-free means of the +X, +Y, +Z up poses, M = [m_X m_Y m_Z], factor as
/// M = L Q (Gram–Schmidt on the rows) and S = g L^-1; the bias comes from elsewhere.
/// @see @ref derivation_gram_schmidt (the factorisation, the calibrated frame and
///      the propagation of the uncertainties).
#pragma once

#include <array>
#include <optional>

#include "imucal/bias.hpp"
#include "imucal/calibration.hpp"
#include "imucal/result.hpp"
#include "imucal/statistics.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Options and acceptance limits of the Gram–Schmidt method.
struct GramSchmidtOptions {
  /// Magnitude the calibrated output has at rest: 1 = output in g,
  /// 9.80665 = output in m/s^2.
  double gravity = 1.0;
  /// Magnitude of gravity in the raw input's units (16384 for counts at
  /// +-2 g), > 0; unset = the same as `gravity` (the input is already in g or m/s^2).
  std::optional<double> input_gravity;
  /// A pose whose bias-free reading differs from input_gravity by more than
  /// this fraction is rejected.
  double magnitude_tolerance = 0.25;
  /// A pose whose reading is farther than this from its axis is rejected, degrees.
  double max_pose_error_deg = 30.0;
  /// Two poses closer than this to each other are rejected, degrees.
  double min_pose_separation_deg = 45.0;
};

/// Relative step of the central-difference Jacobian of the uncertainty
/// propagation (@ref derivation_gram_schmidt_uncertainty):
/// h = kGramSchmidtJacobianStep * input gravity.
inline constexpr double kGramSchmidtJacobianStep = 1e-5;

/// Standard (1-sigma) uncertainties of the Gram–Schmidt outputs, propagated to
/// first order from the pose means' u_A and the bias's u
/// (@ref derivation_gram_schmidt_uncertainty).
/// Cross-correlations are not reported.
struct GramSchmidtUncertainty {
  /// u(S(i, j)), calibrated units per raw unit. The elements above the
  /// diagonal are exactly zero in every result (S is lower triangular), and so
  /// are their uncertainties.
  Mat3 S = Mat3::Zero();
  /// u(b), raw units: BiasEstimate::u for a given bias; for the 3-pose rule
  /// 0.5 sqrt(u1^2 + u2^2) per axis, as bias_three_pose() propagates it.
  Vec3 bias = Vec3::Zero();
  /// u(sensitivity_i) / sensitivity_i, parts per million.
  Vec3 sensitivity_ppm = Vec3::Zero();
  /// u(axis_angles_before_rad), radians, (x,y), (x,z), (y,z).
  Vec3 axis_angles_rad = Vec3::Zero();
  /// u(mounting_rpy_rad), radians (roll, pitch, yaw).
  Vec3 mounting_rpy_rad = Vec3::Zero();
};

/// Everything the method computes.
struct GramSchmidtResult {
  TriadCalibration calibration;  ///< S = g L^-1 and the bias used
  Mat3 M = Mat3::Zero();         ///< bias-free pose means, column j = pose j
  Mat3 L = Mat3::Zero();         ///< lower-triangular factor, M = L Q
  Mat3 Q = Mat3::Identity();     ///< mounting rotation, orthonormal, det +1
  /// Q as Z-Y-X Euler angles (roll about x, pitch about y, yaw about z), radians:
  /// Q = Rz(yaw) Ry(pitch) Rx(roll).
  Vec3 mounting_rpy_rad = Vec3::Zero();
  /// Rotation angle of Q (how far the sensor sits from its housing axes), radians.
  double mounting_angle_rad = 0.0;
  /// Angles between the sensor axes (x,y), (x,z), (y,z) from the rows of M (ideal 90 deg), radians.
  Vec3 axis_angles_before_rad = Vec3::Zero();
  /// The same angles of the calibrated axes (rows of S M), radians.
  Vec3 axis_angles_after_rad = Vec3::Zero();
  /// Angle between each pose's bias-free reading and its nominal axis before calibration, radians.
  Vec3 pose_error_before_rad = Vec3::Zero();
  /// Calibrated pose means S (m_j), j = +X, +Y, +Z up (magnitude = gravity).
  std::array<Vec3, 3> calibrated_pose_means{};
  /// Sensitivity of each sensor axis, |row i of M| / gravity: raw units per
  /// calibrated unit along the axis (Ferraris' K, imu_tk's k up to the
  /// non-orthogonality terms).
  Vec3 sensitivity = Vec3::Zero();
  /// True when the result was computed from BlockStats (uncertainty filled).
  bool has_uncertainty = false;
  /// Propagated standard uncertainties; zero unless has_uncertainty.
  GramSchmidtUncertainty uncertainty;
};

/// Gram–Schmidt calibration from the three pose means (order +X, +Y, +Z up;
/// raw units) and a bias (raw units).
///
/// Rejected with ErrorCode::degenerate and a message naming the pose when a
/// reading is far from gravity, two poses point nearly the same way, a pose is
/// not near its axis, or the poses form a left-handed set.
Result<GramSchmidtResult> calibrate_gram_schmidt(const std::array<Vec3, 3>& pose_means,
                                                 const Vec3& bias,
                                                 const GramSchmidtOptions& options = {});

/// As above with the bias from the 3-pose rule (bias_three_pose()).
Result<GramSchmidtResult> calibrate_gram_schmidt(const std::array<Vec3, 3>& pose_means,
                                                 const GramSchmidtOptions& options = {});

/// Gram–Schmidt calibration from block statistics of the three poses and a
/// given bias, propagating the poses' u_A and the bias's u (independent) into
/// GramSchmidtResult::uncertainty (@ref derivation_gram_schmidt_uncertainty). The
/// calibration is the one the means give (the same as the overload on means).
/// @param poses statistics of the poses +X, +Y, +Z up, raw units
/// @param bias the bias and its standard uncertainty, raw units
/// @param options gravity, units and acceptance limits
/// @return the calibration with uncertainties; ErrorCode::invalid_argument for
///         a block without samples, a non-finite or negative uncertainty, or
///         the errors of the overload on means
Result<GramSchmidtResult> calibrate_gram_schmidt(const std::array<BlockStats, 3>& poses,
                                                 const BiasEstimate& bias,
                                                 const GramSchmidtOptions& options = {});

/// As above with the bias from the 3-pose rule (bias_three_pose()), which is
/// recomputed from the perturbed means inside the propagation (so its
/// correlation with the means is accounted for).
/// @param poses statistics of the poses +X, +Y, +Z up, raw units
/// @param options gravity, units and acceptance limits
/// @return the calibration with uncertainties, or the errors as above
Result<GramSchmidtResult> calibrate_gram_schmidt(const std::array<BlockStats, 3>& poses,
                                                 const GramSchmidtOptions& options = {});

/// Name of pose j of the method: "+X up", "+Y up", "+Z up".
const char* gram_schmidt_pose_name(int j) noexcept;

}  // namespace imucal
