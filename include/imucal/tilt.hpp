/// @file tilt.hpp
/// @brief Tilt of a still sensor from its accelerometer reading: angle of each
///        axis to the vertical, roll and pitch, and angles between sensors.
///
/// A still accelerometer reads specific force: the reading points UP, with
/// magnitude 1 g. All functions accept any units (g, m/s^2, counts) because
/// they only use the direction of the reading, over the whole range of a
/// double (a reading of 1e-300 or 1e300 has the same angles as one of 1).
/// Angles are radians.
#pragma once

#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Tilt of one sensor.
struct Tilt {
  Vec3 up = Vec3::UnitZ();  ///< unit vector pointing up, in the sensor frame
  double magnitude = 0.0;   ///< |reading|, input units
  /// Angle between each sensor axis (+x, +y, +z) and the upward vertical, radians
  /// (0 = the axis points straight up, pi/2 = horizontal, pi = straight down).
  Vec3 axis_to_vertical_rad = Vec3::Zero();
  double roll_rad = 0.0;   ///< rotation about x: atan2(a_y, a_z)
  double pitch_rad = 0.0;  ///< rotation about y: atan2(-a_x, sqrt(a_y^2 + a_z^2))
};

/// Tilt from one (still) accelerometer reading. Fails (ErrorCode::invalid_argument)
/// on a non-finite or zero reading, and on one whose magnitude is too large
/// for a double (such as (1e308, 1e308, 1e308)).
Result<Tilt> tilt_from_accel(const Vec3& accel);

/// Angle between sensor axis `axis` (0 = x, 1 = y, 2 = z) and the upward vertical, radians.
Result<double> axis_angle_to_vertical(const Vec3& accel, int axis);

/// Angle between the gravity directions seen by two sensors (their relative
/// inclination), radians in [0, pi]. Units of the two readings may differ.
Result<double> inclination_between(const Vec3& accel_a, const Vec3& accel_b);

/// Angle between two vectors, radians in [0, pi]; fails when either is zero or not finite.
Result<double> angle_between(const Vec3& a, const Vec3& b);

/// The figure the original table tool printed as "angle between axes": with
/// the sensor lying with axis `up_axis` up, the angle between that axis and
/// another axis `other_axis` is reported as arccos(a_v / |a|), a_v being the
/// reading of the other axis. It is really the angle between the other axis and
/// the vertical (ideal 90 deg); it equals the angle between the two axes only
/// when the up axis is exactly vertical. Provided so results can be compared
/// with the old tool's numbers. Radians.
Result<double> legacy_axis_angle(const Vec3& accel, int up_axis, int other_axis);

}  // namespace imucal
