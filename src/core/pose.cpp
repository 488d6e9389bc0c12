// Canonical poses, their names, the parser, angles and the pose correction (pose.hpp).
#include "imucal/pose.hpp"

#include <Eigen/Geometry>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.hpp"
#include "core/numeric.hpp"
#include "core/pose_math.hpp"

namespace imucal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

constexpr const char* kAxisWords[3][2] = {{"tilt about -x", "tilt about +x"},
                                          {"tilt about -y", "tilt about +y"},
                                          {"tilt about -z", "tilt about +z"}};
// Indexed by the sign of `axis`; the body axis is -axis, hence the swap.
constexpr const char* kBodyWords[3][2] = {{"turn the sensor about its +x axis (right-hand rule)",
                                           "turn the sensor about its -x axis (right-hand rule)"},
                                          {"turn the sensor about its +y axis (right-hand rule)",
                                           "turn the sensor about its -y axis (right-hand rule)"},
                                          {"turn the sensor about its +z axis (right-hand rule)",
                                           "turn the sensor about its -z axis (right-hand rule)"}};

}  // namespace

namespace detail {

PoseCorrection correction_of(const Vec3& measured, const Vec3& required) noexcept {
  PoseCorrection c;
  const Vec3 m = unit_vector(measured);
  const Vec3 r = unit_vector(required);
  const Vec3 cr = m.cross(r);
  const double s = cr.norm();
  const double d = m.dot(r);
  c.angle_rad = std::atan2(s, d);
  if (s > 0.0) {
    c.axis = cr / s;
  } else if (d > 0.0) {
    c.angle_rad = 0.0;
    return c;  // aligned: no axis
  } else {
    // Opposite: any axis perpendicular to m; take the one perpendicular to
    // the sensor axis nearest to m (well conditioned).
    int k = 0;
    m.cwiseAbs().minCoeff(&k);
    c.axis = unit_vector(m.cross(Vec3::Unit(k)));
    c.angle_rad = kPi;
  }
  int dom = 0;
  const Vec3 abs = c.axis.cwiseAbs();
  for (int i = 1; i < 3; ++i)
    if (abs(i) > abs(dom)) dom = i;
  c.dominant_axis = dom;
  c.dominant_sign = c.axis(dom) >= 0.0 ? 1 : -1;
  c.axis_words = kAxisWords[dom][c.dominant_sign > 0 ? 1 : 0];
  c.body_words = kBodyWords[dom][c.dominant_sign > 0 ? 1 : 0];
  return c;
}

PoseCorrection nan_correction() noexcept {
  PoseCorrection c;
  c.angle_rad = kNaN;
  c.axis = Vec3::Constant(kNaN);
  c.axis_words = "undefined (no reading)";
  c.body_words = "undefined (no reading)";
  return c;
}

}  // namespace detail

// ------------------------------------------------------------------ canonical poses

const char* to_string(CanonicalPose pose) noexcept {
  switch (pose) {
    case CanonicalPose::pos_x: return "+X up";
    case CanonicalPose::neg_x: return "-X up";
    case CanonicalPose::pos_y: return "+Y up";
    case CanonicalPose::neg_y: return "-Y up";
    case CanonicalPose::pos_z: return "+Z up";
    case CanonicalPose::neg_z: return "-Z up";
  }
  return "?";
}

const char* axis_name(CanonicalPose pose) noexcept {
  static constexpr const char* kNames[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  const int p = static_cast<int>(pose);
  return p >= 0 && p < 6 ? kNames[p] : "?";
}

Vec3 canonical_up(CanonicalPose pose) noexcept {
  const int p = static_cast<int>(pose);
  if (p < 0 || p > 5) return Vec3::Zero();
  return Vec3::Unit(p / 2) * (p % 2 == 0 ? 1.0 : -1.0);
}

CanonicalPose nearest_canonical_pose(const Vec3& up) noexcept {
  if (!detail::nonzero_finite(up)) return CanonicalPose::pos_z;
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(up(i)) > std::abs(up(k))) k = i;
  return static_cast<CanonicalPose>(2 * k + (up(k) >= 0.0 ? 0 : 1));
}

const char* nearest_pose_name(const Vec3& up) noexcept {
  return to_string(nearest_canonical_pose(up));
}

double angle_to_direction_rad(const Vec3& up, const Vec3& direction) noexcept {
  if (!detail::nonzero_finite(up) || !detail::nonzero_finite(direction)) return kNaN;
  const Vec3 u = detail::unit_vector(up);
  const Vec3 d = detail::unit_vector(direction);
  return std::atan2(u.cross(d).norm(), u.dot(d));
}

Vec3 axis_angles_rad(const Vec3& up) noexcept {
  if (!detail::nonzero_finite(up)) return Vec3::Constant(kNaN);
  const Vec3 u = detail::unit_vector(up);
  return Vec3(detail::axis_angle(u, 0), detail::axis_angle(u, 1), detail::axis_angle(u, 2));
}

Result<CanonicalPose> parse_pose(std::string_view text) {
  std::string_view t = text;
  const auto blank = [](char c) { return c == ' ' || c == '\t'; };
  while (!t.empty() && blank(t.front())) t.remove_prefix(1);
  while (!t.empty() && blank(t.back())) t.remove_suffix(1);
  const auto bad = [&] {
    return make_error(ErrorCode::invalid_argument,
                      "pose '" + std::string(text) +
                          "' is not a pose: expected an axis with an optional sign and "
                          "\"up\", e.g. +x, -Y, z or \"+X up\"");
  };
  double sign = 1.0;
  if (!t.empty() && (t.front() == '+' || t.front() == '-')) {
    sign = t.front() == '-' ? -1.0 : 1.0;
    t.remove_prefix(1);
  }
  if (t.empty()) return bad();
  const char axis = static_cast<char>(std::tolower(static_cast<unsigned char>(t.front())));
  if (axis != 'x' && axis != 'y' && axis != 'z') return bad();
  t.remove_prefix(1);
  while (!t.empty() && blank(t.front())) t.remove_prefix(1);
  if (!t.empty()) {
    if (t.size() != 2 || std::tolower(static_cast<unsigned char>(t[0])) != 'u' ||
        std::tolower(static_cast<unsigned char>(t[1])) != 'p')
      return bad();
  }
  const int k = axis - 'x';
  return static_cast<CanonicalPose>(2 * k + (sign > 0.0 ? 0 : 1));
}

// ------------------------------------------------------------------ correction

Mat3 PoseCorrection::rotation() const {
  if (!(angle_rad != 0.0) || axis.isZero(0.0)) return Mat3::Identity();
  return Eigen::AngleAxisd(angle_rad, axis).toRotationMatrix();
}

Result<PoseCorrection> pose_correction(const Vec3& measured_up, const Vec3& required_up) {
  if (!detail::nonzero_finite(measured_up))
    return make_error(ErrorCode::invalid_argument, "pose_correction: the measured up direction " +
                                                       detail::fmt_vec(measured_up) +
                                                       " is zero or not finite");
  if (!detail::nonzero_finite(required_up))
    return make_error(ErrorCode::invalid_argument, "pose_correction: the required up direction " +
                                                       detail::fmt_vec(required_up) +
                                                       " is zero or not finite");
  return detail::correction_of(measured_up, required_up);
}

std::string describe(const PoseCorrection& c) {
  if (std::isnan(c.angle_rad)) return "no reading";
  const double deg = c.angle_rad * kDegPerRad;
  if (c.dominant_axis < 0) return detail::format("aligned (%.2f deg)", deg);
  return detail::format("%.2f deg off: ", deg) + c.axis_words + " (" + c.body_words + ")";
}

}  // namespace imucal
