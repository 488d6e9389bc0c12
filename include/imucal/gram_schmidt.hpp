/// @file gram_schmidt.hpp
/// @brief The reference table method: Gram–Schmidt 3-pose calibration of an
///        accelerometer on a levelled table.
///
/// The sensor housing lies on a levelled table three times, with its +X, +Y
/// and +Z axis pointing up in turn. Let m_j be the bias-free mean reading of
/// pose j and M = [m_X m_Y m_Z] (column j = pose j, so row i holds sensor axis
/// i's readings across the poses: the sensor axes as seen from the table).
/// Orthonormalising the rows of M in the order x, y, z (Gram–Schmidt) factors
/// M = L Q with L lower triangular (positive diagonal) and Q orthonormal:
///  - L holds the sensor's intrinsic errors: the scale on its diagonal, the
///    axis non-orthogonality below it;
///  - Q is the rotation of the sensor in its housing (the mounting), seen
///    from the table.
/// The calibration is S = g L^-1. Calibrated output lives in a right-angled
/// frame whose x is the sensor's x axis and whose y lies in the sensor's x–y
/// plane; the calibrated pose means are the columns of g Q.
///
/// The method needs the bias from elsewhere (a given value, or the 3-pose rule
/// of bias.hpp, which is biased by axis skew) and cannot separate bias from
/// misalignment; six-position and multi-position calibration can.
#pragma once

#include <array>

#include "imucal/bias.hpp"
#include "imucal/calibration.hpp"
#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Options and acceptance limits of the Gram–Schmidt method.
struct GramSchmidtOptions {
  /// Magnitude the calibrated output has at rest: 1 = output in g,
  /// 9.80665 = output in m/s^2.
  double gravity = 1.0;
  /// Magnitude of gravity in the raw input's units (16384 for counts at
  /// +-2 g); 0 = the same as `gravity` (the input is already in g or m/s^2).
  double input_gravity = 0.0;
  /// A pose whose bias-free reading differs from input_gravity by more than
  /// this fraction is rejected.
  double magnitude_tolerance = 0.25;
  /// A pose whose reading is farther than this from its axis is rejected, degrees.
  double max_pose_error_deg = 30.0;
  /// Two poses closer than this to each other are rejected, degrees.
  double min_pose_separation_deg = 45.0;
};

/// Everything the method computes.
struct GramSchmidtResult {
  TriadCalibration calibration;   ///< S = g L^-1 and the bias used
  Mat3 M = Mat3::Zero();          ///< bias-free pose means, column j = pose j
  Mat3 L = Mat3::Zero();          ///< lower-triangular factor, M = L Q
  Mat3 Q = Mat3::Identity();      ///< mounting rotation, orthonormal, det +1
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
};

/// Gram–Schmidt calibration from the three pose means (order +X, +Y, +Z up;
/// raw units) and a bias (raw units).
///
/// Rejected with ErrorCode::degenerate and a message naming the pose when a
/// reading is far from gravity, two poses point nearly the same way, a pose is
/// not near its axis, or the poses form a left-handed set.
Result<GramSchmidtResult> gram_schmidt_calibrate(const std::array<Vec3, 3>& pose_means,
                                                 const Vec3& bias,
                                                 const GramSchmidtOptions& options = {});

/// As above with the bias from the 3-pose rule (bias_three_pose()).
Result<GramSchmidtResult> gram_schmidt_calibrate(const std::array<Vec3, 3>& pose_means,
                                                 const GramSchmidtOptions& options = {});

/// Name of pose j of the method: "+X up", "+Y up", "+Z up".
const char* gram_schmidt_pose_name(int j) noexcept;

}  // namespace imucal
