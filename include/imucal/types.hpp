/// @file types.hpp
/// @brief Basic value types: 3-vectors and one timestamped sample.
#pragma once

#include "imucal/result.hpp"  // first: its C++17 check gives a C++14 build one clear message

#include <Eigen/Core>
#include <optional>

namespace imucal {

/// A 3-vector in the sensor frame (right-handed). Units are those of the
/// quantity it holds and are named by the field or function that carries it.
using Vec3 = Eigen::Vector3d;
/// A 3x3 matrix (calibration matrices, rotations).
using Mat3 = Eigen::Matrix3d;

/// Standard gravity, m/s^2 (CGPM 1901), for converting g to m/s^2.
inline constexpr double kStandardGravity_mps2 = 9.80665;
/// Pi, to double precision.
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegPerRad = 180.0 / kPi;  ///< degrees per radian
inline constexpr double kRadPerDeg = kPi / 180.0;  ///< radians per degree

/// The unit of gyroscope data.
enum class GyroUnit {
  rad_per_s,  ///< radians per second (the library's convention for calibrated output)
  deg_per_s,  ///< degrees per second
  counts,     ///< raw counts (a scale must be given where it matters)
};

/// Short name of a GyroUnit as written in calibration files and reports:
/// "rad/s", "deg/s" or "counts".
/// @param u the unit
/// @return the static name ("?" outside the enumeration)
const char* to_string(GyroUnit u) noexcept;

/// The unit of accelerometer data.
enum class AccelUnit {
  mps2,    ///< m/s^2
  g,       ///< standard gravity (9.80665 m/s^2)
  counts,  ///< raw counts (a scale must be given where it matters)
};

/// One sample of an inertial sensor. The accelerometer reads specific force:
/// a still sensor reads +1 g on the axis pointing up.
struct Sample {
  double t_s = 0.0;              ///< timestamp, seconds
  Vec3 accel = Vec3::Zero();     ///< accelerometer, in the recording's units (g, m/s^2 or counts)
  std::optional<Vec3> gyro;      ///< gyroscope, in the recording's units (deg/s, rad/s or counts)
  std::optional<Vec3> mag;       ///< magnetometer, in the recording's units
  std::optional<double> temp_C;  ///< die temperature, degrees Celsius
};

}  // namespace imucal
