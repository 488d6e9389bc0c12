/// @file core/pose_math.hpp
/// @brief Private: the allocation-free pose geometry shared by pose.cpp, the pose
///        monitor (whose feedback members are noexcept) and the table level check.
#pragma once

#include <cmath>

#include "imucal/pose.hpp"
#include "imucal/types.hpp"

namespace imucal::detail {

/// True when `v` is finite and not zero.
inline bool nonzero_finite(const Vec3& v) { return v.allFinite() && v.cwiseAbs().maxCoeff() > 0.0; }

/// v / |v|, scaled first so that tiny or huge vectors normalise safely; v non-zero, finite.
inline Vec3 unit_vector(const Vec3& v) {
  const Vec3 w = v / v.cwiseAbs().maxCoeff();
  return w / w.norm();
}

/// Angle between sensor axis i and the direction u (unit, so the plain square root
/// cannot overflow), accurate near 0 and pi.
inline double axis_angle(const Vec3& u, int i) {
  const int j = (i + 1) % 3, k = (i + 2) % 3;
  return std::atan2(std::sqrt(u(j) * u(j) + u(k) * u(k)), u(i));
}

/// The correction from `measured` to `required` (both non-zero and finite).
PoseCorrection correction_of(const Vec3& measured, const Vec3& required) noexcept;

/// The correction of a missing reading: NaN angle and axis, "undefined" words.
PoseCorrection nan_correction() noexcept;

}  // namespace imucal::detail
