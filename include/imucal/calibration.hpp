/// @file calibration.hpp
/// @brief The sensor model of one triad: `calibrated = S * (raw - b)`, and its
///        conversions to the imu_tk and Ferraris parametrisations.
#pragma once

#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Calibration of one sensor triad (accelerometer, gyroscope or magnetometer).
///
/// `calibrated = S * (raw - b)`: `b` is the bias in raw units, `S` maps the
/// bias-free raw reading into an orthonormal frame and into calibrated units
/// (its diagonal holds the inverse sensitivities, its off-diagonal terms the
/// axis misalignment).
struct TriadCalibration {
  Mat3 S = Mat3::Identity();  ///< scale and misalignment
  Vec3 b = Vec3::Zero();      ///< bias, raw units

  /// The calibration that changes nothing.
  static TriadCalibration identity() { return TriadCalibration{}; }

  /// `S * (raw - b)`. No check: a result too large for a double comes out
  /// infinite (or NaN); use StreamApplier, or check allFinite(), where that
  /// must be reported.
  Vec3 apply(const Vec3& raw) const { return S * (raw - b); }

  /// The inverse model: from a calibrated value back to the raw reading,
  /// `raw = S^-1 * calibrated + b`, expressed as a TriadCalibration
  /// (`S' = S^-1`, `b' = -S * b`). Fails when S is singular or not finite
  /// (ErrorCode::degenerate, ErrorCode::invalid_argument), or when an element
  /// of S^-1 or S*b is too large for a double (ErrorCode::invalid_argument).
  Result<TriadCalibration> inverse() const;

  /// `this` applied after `first`: result.apply(x) == this->apply(first.apply(x)).
  /// The bias of the result solves `first.S * b' = first.S * first.b + b`; when
  /// first.S is singular the composition is not of the form S (x - b) and b' is
  /// a least-squares solution (check first.S before composing in that case).
  /// Elements too large for a double come out infinite: check is_finite().
  TriadCalibration compose(const TriadCalibration& first) const;

  /// True when every element of S and b is finite.
  bool is_finite() const;
};

/// Calibration of a gyroscope that also responds to specific force:
/// `omega = triad.S * (raw - triad.b - g_sensitivity * a)`, with `a` the
/// calibrated accelerometer reading of the same instant (Ferraris et al.'s
/// K_ga). `g_sensitivity` is in raw gyroscope units per unit of the
/// calibrated accelerometer (per m/s^2 when the accelerometer is calibrated
/// to m/s^2); zero = none, then this is `triad.apply(raw)`.
struct GyroCalibration {
  TriadCalibration triad;             ///< scale, misalignment and bias
  Mat3 g_sensitivity = Mat3::Zero();  ///< K_ga, raw units per calibrated accelerometer unit

  /// `triad.S * (raw - triad.b - g_sensitivity * accel_calibrated)`. No check
  /// (see TriadCalibration::apply()).
  Vec3 apply(const Vec3& raw, const Vec3& accel_calibrated) const {
    return triad.S * (raw - triad.b - g_sensitivity * accel_calibrated);
  }
};

/// The imu_tk parametrisation: `calibrated = T * K * (raw - b)` with T the
/// upper-triangular misalignment (unit diagonal), K the diagonal scale.
/// (Tedaldi, Pretto, Menegatti, ICRA 2014, Eq. 3-6.)
struct ImuTkForm {
  Mat3 T = Mat3::Identity();  ///< misalignment, upper triangular, unit diagonal
  Vec3 k = Vec3::Ones();      ///< diagonal of K
  Vec3 b = Vec3::Zero();      ///< bias, raw units
};

/// The Ferraris parametrisation: `calibrated = R^-1 * K^-1 * (raw - b)` with
/// K the diagonal sensitivity and R the misalignment whose rows are unit
/// vectors. (Ferraris, Grimaldi, Parvis, Sensors and Materials 1995; as in
/// imucal's FerrarisCalibrationInfo.)
struct FerrarisForm {
  Mat3 R = Mat3::Identity();  ///< misalignment, rows of unit length
  Vec3 k = Vec3::Ones();      ///< diagonal of K (sensitivity, raw units per calibrated unit)
  Vec3 b = Vec3::Zero();      ///< bias, raw units
};

/// Converts to the imu_tk form. Exact when S is upper triangular; otherwise S
/// is first factored as Q * U (U upper triangular with positive diagonal,
/// Q orthonormal) and the rotation Q, which only fixes the output frame, is
/// returned in `*frame_rotation` (S = Q * T * K) and dropped from T.
/// Fails when S is singular (ErrorCode::degenerate), not finite, or when an
/// element of K or T is too large for a double (ErrorCode::invalid_argument).
Result<ImuTkForm> to_imu_tk(const TriadCalibration& cal, Mat3* frame_rotation = nullptr);
/// From the imu_tk form: S = T * K (elements too large for a double come out
/// infinite: check is_finite()).
TriadCalibration from_imu_tk(const ImuTkForm& f);

/// Converts to the Ferraris form: S^-1 = K * R with the rows of R of unit
/// length. Fails when S is singular (ErrorCode::degenerate), not finite, or
/// when an element of K is too large for a double (ErrorCode::invalid_argument).
Result<FerrarisForm> to_ferraris(const TriadCalibration& cal);
/// From the Ferraris form: S = R^-1 * K^-1. Fails when R or K is singular
/// (ErrorCode::degenerate), not finite, or when an element of S is too large
/// for a double (a K of 1e-310; ErrorCode::invalid_argument).
Result<TriadCalibration> from_ferraris(const FerrarisForm& f);

}  // namespace imucal
