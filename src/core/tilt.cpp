#include "imucal/tilt.hpp"

#include <algorithm>
#include <cmath>

#include "core/numeric.hpp"

namespace imucal {

namespace {

// A reading scaled by a power of two so that its largest component is in
// [1, 2): exact, so every angle computed from it is bit-identical to the one
// computed from the reading itself, but no square or product of components
// can overflow (1e300) or underflow (1e-300) on the way. `exponent` receives
// the power of two taken out. The reading must be finite and non-zero.
Vec3 scaled(const Vec3& a, int* exponent = nullptr) {
  const int e = std::ilogb(a.cwiseAbs().maxCoeff());
  if (exponent) *exponent = e;
  return Vec3(std::scalbn(a.x(), -e), std::scalbn(a.y(), -e), std::scalbn(a.z(), -e));
}

Status check_reading(const Vec3& a, const char* fn) {
  if (!a.allFinite())
    return make_error(ErrorCode::invalid_argument,
                      std::string(fn) + ": reading is not finite " + detail::fmt_vec(a));
  // Not a.norm(): its square underflows to 0 for a reading of 1e-200.
  if (!(a.cwiseAbs().maxCoeff() > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      std::string(fn) + ": reading is zero, it has no direction");
  return {};
}

Status check_axis(int axis, const char* fn, const char* what) {
  if (axis < 0 || axis > 2)
    return make_error(ErrorCode::out_of_range, std::string(fn) + ": " + what + " " +
                                                   std::to_string(axis) +
                                                   " is not 0 (x), 1 (y) or 2 (z)");
  return {};
}

}  // namespace

Result<Tilt> tilt_from_accel(const Vec3& accel) {
  if (auto st = check_reading(accel, "tilt_from_accel"); !st) return st.error();
  int e = 0;
  const Vec3 a = scaled(accel, &e);
  const double norm = a.norm();
  Tilt t;
  t.magnitude = std::scalbn(norm, e);
  if (!std::isfinite(t.magnitude))
    return make_error(ErrorCode::invalid_argument,
                      "tilt_from_accel: the magnitude of the reading " + detail::fmt_vec(accel) +
                          " is too large for a double (overflow)");
  t.up = a / norm;
  for (int i = 0; i < 3; ++i) t.axis_to_vertical_rad(i) = detail::angle_between(Vec3::Unit(i), a);
  t.roll_rad = std::atan2(a.y(), a.z());
  t.pitch_rad = std::atan2(-a.x(), std::hypot(a.y(), a.z()));
  return t;
}

Result<double> axis_angle_to_vertical(const Vec3& a, int axis) {
  if (auto st = check_reading(a, "axis_angle_to_vertical"); !st) return st.error();
  if (auto st = check_axis(axis, "axis_angle_to_vertical", "axis"); !st) return st.error();
  return detail::angle_between(Vec3::Unit(axis), scaled(a));
}

Result<double> angle_between(const Vec3& a, const Vec3& b) {
  if (auto st = check_reading(a, "angle_between"); !st) return st.error();
  if (auto st = check_reading(b, "angle_between"); !st) return st.error();
  return detail::angle_between(scaled(a), scaled(b));
}

Result<double> inclination_between(const Vec3& a, const Vec3& b) {
  if (auto st = check_reading(a, "inclination_between (sensor a)"); !st) return st.error();
  if (auto st = check_reading(b, "inclination_between (sensor b)"); !st) return st.error();
  return detail::angle_between(scaled(a), scaled(b));
}

Result<double> legacy_axis_angle(const Vec3& accel, int up_axis, int other_axis) {
  if (auto st = check_reading(accel, "legacy_axis_angle"); !st) return st.error();
  if (auto st = check_axis(up_axis, "legacy_axis_angle", "up_axis"); !st) return st.error();
  if (auto st = check_axis(other_axis, "legacy_axis_angle", "other_axis"); !st) return st.error();
  if (up_axis == other_axis)
    return make_error(ErrorCode::invalid_argument,
                      "legacy_axis_angle: up_axis and other_axis are the same axis");
  const Vec3 a = scaled(accel);
  return std::acos(std::clamp(a(other_axis) / a.norm(), -1.0, 1.0));
}

}  // namespace imucal
