// Internal numeric helpers shared by the implementation files (not installed API).
#pragma once

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <string>

#include "imucal/types.hpp"

namespace imucal::detail {

/// Reciprocal condition number below which a 3x3 matrix is treated as singular.
inline constexpr double kSingularRcond = 1e-12;

/// Reciprocal 2-norm condition number (0 for a zero or non-finite matrix).
inline double rcond(const Mat3& m) {
  if (!m.allFinite()) return 0.0;
  Eigen::JacobiSVD<Mat3> svd(m);
  const auto& s = svd.singularValues();
  return s(0) > 0.0 ? s(2) / s(0) : 0.0;
}

inline bool is_singular(const Mat3& m) { return rcond(m) < kSingularRcond; }

/// "(x, y, z)" with the given precision.
inline std::string fmt_vec(const Vec3& v, int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

/// A number with the given precision.
inline std::string fmt_num(double v, int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

/// Angle between two vectors, radians, accurate also near 0 and pi.
inline double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace imucal::detail
