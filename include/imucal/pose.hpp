/// @file pose.hpp
/// @brief Canonical poses (a sensor axis pointing straight up): their one name
///        ("+X up"), a parser ("+x", "-Y", "z"), the nearest pose to a reading,
///        angles to a direction, and the rotation that corrects a pose.
///
/// The foundation every procedure, method, live check and tool names poses with.
/// Directions are in the *sensor* frame (right-handed); a still accelerometer
/// reads +1 g on the axis pointing up, so its mean is the up direction. Angles
/// are radians; degrees appear only in text.
#pragma once

#include <string>
#include <string_view>

#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

// ------------------------------------------------------------------ canonical poses

/// The six poses with a sensor axis pointing straight up.
enum class CanonicalPose : int {
  pos_x = 0,  ///< +X up
  neg_x = 1,  ///< -X up
  pos_y = 2,  ///< +Y up
  neg_y = 3,  ///< -Y up
  pos_z = 4,  ///< +Z up (lying flat, face up)
  neg_z = 5,  ///< -Z up (lying flat, face down)
};

/// The pose's one name, used in every message, report and file of the library and
/// its tools: "+X up", "-X up", "+Y up", "-Y up", "+Z up", "-Z up".
/// @param pose the pose
/// @return a static string ("?" for a value outside the enumeration)
const char* to_string(CanonicalPose pose) noexcept;

/// The sensor axis that points up in a pose, as axes are written in text ("turn
/// about +x", "its +y axis"): "+x", "-x", "+y", "-y", "+z", "-z".
/// @param pose the pose
/// @return a static string ("?" for a value outside the enumeration)
const char* axis_name(CanonicalPose pose) noexcept;

/// Reads a pose as users write it: an axis letter with an optional sign and an
/// optional " up", in either case: "+x", "-Y", "z" (= "+z"), "+X up", "-Z up".
/// Surrounding blanks are ignored.
/// @param text the text
/// @return the pose, or ErrorCode::invalid_argument quoting the text and saying what
///         is expected
Result<CanonicalPose> parse_pose(std::string_view text);

/// The unit up direction of a canonical pose in the sensor frame, e.g.
/// `canonical_up(CanonicalPose::neg_y) == (0, -1, 0)`. Use it to set
/// `PoseMonitorOptions::required_up` to ±x/±y/±z.
/// @param pose the pose
/// @return the unit vector (zero for a value outside the enumeration)
Vec3 canonical_up(CanonicalPose pose) noexcept;

/// The canonical pose nearest to an up direction: the axis with the largest
/// |component|, with its sign (ties go to the lower axis, x before y before z).
/// @param up an up direction in the sensor frame, any length
/// @return the nearest pose (pos_z for a zero or non-finite vector)
CanonicalPose nearest_canonical_pose(const Vec3& up) noexcept;

/// The name of the canonical pose nearest to an up direction (e.g. a still
/// accelerometer mean after removing its zero): `to_string(nearest_canonical_pose(up))`.
/// @param up an up direction in the sensor frame, any length
/// @return a static string, "+X up" ... "-Z up"
const char* nearest_pose_name(const Vec3& up) noexcept;

/// Angle between an up direction and a direction (both any length), accurate near 0
/// and pi.
/// @param up an up direction in the sensor frame
/// @param direction the other direction, e.g. canonical_up(pose)
/// @return radians in [0, pi]; NaN when a vector is zero or not finite
double angle_to_direction_rad(const Vec3& up, const Vec3& direction) noexcept;

/// Angles between an up direction and the sensor's +x, +y and +z axes.
/// @param up an up direction in the sensor frame, any length
/// @return radians in [0, pi] per axis; NaN when `up` is zero or not finite
Vec3 axis_angles_rad(const Vec3& up) noexcept;

// ------------------------------------------------------------------ correction

/// The rotation that brings a measured up direction onto a required one.
///
/// **Which way it turns.** `axis` and `angle_rad` describe the rotation of
/// the up *vector* in sensor coordinates: turning `measured_up` by
/// `angle_rad` about `axis` by the right-hand rule (thumb along `axis`,
/// fingers curl the positive way) moves it onto `required_up`, i.e.
/// `rotation() * measured_up == required_up` (for unit inputs). It is the
/// smallest such rotation: `axis` is perpendicular to both directions
/// (`axis = measured × required / |measured × required|`).
///
/// **What to do with the sensor.** Turning the sensor (its body) turns the
/// gravity direction seen in its own frame the opposite way. To get the
/// sensor there physically, turn it by `angle_rad` right-handed about its
/// own axis `body_axis() == -axis` (equivalently: left-handed about `axis`).
/// Example: a sensor that must lie flat (+Z up) but reads up = (sin 5 deg, 0,
/// cos 5 deg) has its +x end raised by 5 deg; `axis` is -y ("tilt about -y") and
/// `body_axis()` is +y: turning the sensor 5 deg right-handed about its +y
/// axis lowers the +x end.
struct PoseCorrection {
  /// Angle between the measured and the required up direction, radians in [0, pi].
  double angle_rad = 0.0;
  /// Unit rotation axis in the sensor frame (see above); zero when
  /// `angle_rad == 0`. For opposite directions (angle pi) any perpendicular
  /// axis would do; the one perpendicular to the sensor axis nearest to
  /// `measured_up` is chosen.
  Vec3 axis = Vec3::Zero();
  /// The sensor axis (0 = x, 1 = y, 2 = z) of the largest |component| of
  /// `axis` (ties to the lower axis); -1 when `axis` is zero.
  int dominant_axis = -1;
  /// Sign (+1 or -1) of that component; 0 when `axis` is zero.
  int dominant_sign = 0;
  /// `axis` in words, naming the dominant axis and sign: "tilt about +x",
  /// "tilt about -x", ..., "tilt about -z"; "no tilt" when `angle_rad == 0`.
  /// A static string (no allocation).
  const char* axis_words = "no tilt";
  /// The physical action, naming `body_axis()`: "turn the sensor about its
  /// +y axis (right-hand rule)", ...; "no turn" when `angle_rad == 0`.
  /// A static string.
  const char* body_words = "no turn";

  /// The axis to turn the sensor about, right-handed, by `angle_rad`: `-axis`.
  Vec3 body_axis() const { return -axis; }
  /// `angle_rad * axis`: the rotation as a rotation vector (small angles:
  /// its components are the tilts about x, y, z).
  Vec3 rotation_vector() const { return angle_rad * axis; }
  /// The rotation matrix R with `R * measured_up = required_up` (unit inputs);
  /// identity when `angle_rad == 0`.
  Mat3 rotation() const;
};

/// The correction from a measured to a required up direction (see
/// PoseCorrection for the sense of rotation). This is the one function the
/// pose monitor and the placement check both use.
/// @param measured_up the measured up direction (e.g. a still accelerometer
///        mean), sensor frame, any length and units
/// @param required_up the required up direction, sensor frame, any length
/// @return the correction, or an ErrorCode::invalid_argument error when a
///         vector is zero or not finite
Result<PoseCorrection> pose_correction(const Vec3& measured_up, const Vec3& required_up);

/// A sentence describing a correction, for display, e.g. "12.30 deg off: tilt
/// about -y (turn the sensor about its +y axis (right-hand rule))" or
/// "aligned (0.00 deg)".
/// @param c the correction
/// @return the text (degrees, two decimals)
std::string describe(const PoseCorrection& c);

}  // namespace imucal
