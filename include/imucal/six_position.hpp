/// @file six_position.hpp
/// @brief Six-position accelerometer calibration: the accelerometer half of
///        Ferraris, Grimaldi and Parvis (Sensors and Materials, 1995),
///        in closed form exactly as imucal's FerrarisCalibration computes it,
///        and as a least-squares fit of the 12-parameter forward model.
///
/// The recording pipeline (run_six_position_procedure(), its options and result)
/// is in procedure.hpp (the procedures layer, above the methods): include
/// <imucal/procedure.hpp> or <imucal/imucal.hpp> for it; this header alone has
/// only the method.
///
/// Pose means in the order 0: +X up, 1: -X up, 2: +Y up, 3: -Y up, 4: +Z up,
/// 5: -Z up; closed form `S = 2 g (U_p - U_n)^-1` with a per-axis bias.
/// @see @ref derivation_six_position (the closed form, the bias rules and the frame).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/quality.hpp"
#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/statistics.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// The gravity constant imucal's FerrarisCalibration uses by default
/// (`grav = 9.81`, m/s^2); pass it as SixPositionOptions::gravity to
/// reproduce imucal's K_a, R_a and b_a.
inline constexpr double kImucalFerrarisGravity_mps2 = 9.81;

/// Number of poses of the six-position method.
inline constexpr std::size_t kSixPositionPoses = 6;

/// Which bias the closed-form six-position calibration returns.
enum class SixPositionBiasRule {
  /// b_i = (m_i+(i) + m_i-(i)) / 2 from each axis's own up/down pair; the
  /// rule of Ferraris et al. and imucal (diag of (U_p + U_n) / 2).
  per_axis,
  /// b = (1/6) sum_j m_j, the mean of all six pose means; what the unweighted
  /// least-squares fit of the forward model gives.
  mean_of_six,
};

/// Options and acceptance limits of the six-position calibration.
struct SixPositionOptions {
  /// Magnitude g the calibrated output has at rest: 1 = output in g,
  /// kStandardGravity_mps2 = m/s^2, kImucalFerrarisGravity_mps2 = imucal's 9.81.
  double gravity = 1.0;
  /// Magnitude of gravity in raw units (e.g. 16384 counts at +-2 g), used for
  /// the magnitude check and the "already calibrated" test of
  /// compute_quality(), > 0; unset = unknown: no magnitude check, and `gravity` is
  /// used as the raw target of compute_quality().
  std::optional<double> input_gravity;
  /// With input_gravity set: a pose whose bias-free reading |m_j - b| differs
  /// from input_gravity by more than this fraction is rejected.
  double magnitude_tolerance = 0.25;
  /// A pose whose bias-free reading m_j - b (b = the per-axis bias) is
  /// farther than this from its nominal direction +-e_axis is rejected, degrees.
  double max_pose_error_deg = 30.0;
  /// An up/down pair whose bias-free readings m_+ - b and -(m_- - b) (b = the
  /// per-axis bias) are more than this apart (not opposite) is rejected, degrees.
  double max_pair_error_deg = 30.0;
  /// A pose farther than this from its axis (but within max_pose_error_deg)
  /// gets a warning, degrees.
  double warn_pose_error_deg = 10.0;
  /// A warning is given when the pair midpoints (m_+ + m_-) / 2 spread by
  /// more than this fraction of the raw gravity |U_d| / 2 (mean over the axes).
  /// A pose tilted by e about a horizontal axis moves its pair midpoint by
  /// about g sin(e) / 2 across, so the default 3 % flags pose errors of about
  /// 3.5 deg and more (the imucal and MPU-9250 reference sessions of the
  /// tests show 1.3 % and 0.8 %).
  double warn_midpoint_spread = 0.03;
  /// A warning is given when a calibrated pose mean misses g by more than
  /// this fraction (| |S (m_j - b)| - g | > warn_residual * g).
  double warn_residual = 0.01;
  /// Bias returned by calibrate_six_position().
  SixPositionBiasRule bias_rule = SixPositionBiasRule::per_axis;
};

/// Standard uncertainties of the six-position parameters, propagated to first
/// order from the type-A uncertainties u_A of the pose means (each pose mean
/// component independent). Cross-correlations are not reported.
struct SixPositionUncertainty {
  /// u(b): per axis 0.5 sqrt(u_+(i)^2 + u_-(i)^2) (per_axis rule) or
  /// sqrt(sum_j u_j(i)^2) / 6 (mean_of_six rule), raw units.
  Vec3 bias = Vec3::Zero();
  /// u(S_f): u(S_f(i, j)) = sqrt(u_j+(i)^2 + u_j-(i)^2) / (2 g), raw units per calibrated unit.
  Mat3 forward = Mat3::Zero();
  /// u(S) from dS = -S dS_f S: u(S(k, l))^2 = sum_ij (S(k, i) S(j, l))^2 u(S_f(i, j))^2.
  Mat3 S = Mat3::Zero();
  /// u(k): u(k_i)^2 = sum_j R(i, j)^2 u(S_f(i, j))^2.
  Vec3 k = Vec3::Zero();
  /// u(R): u(R(i, j))^2 = sum_l (delta_jl - R(i, j) R(i, l))^2 u(S_f(i, l))^2 / k_i^2.
  Mat3 R = Mat3::Zero();
};

/// Everything the closed-form six-position calibration computes.
struct SixPositionResult {
  /// S = S_f^-1 = R^-1 K^-1 and the bias of the chosen rule: calibrated = S (raw - b).
  TriadCalibration calibration;
  /// The Ferraris form as imucal computes it: k_i = |row i of U_d| / (2 g),
  /// R = K^-1 U_d / (2 g), b = calibration.b (imucal's b_a with the per_axis rule).
  FerrarisForm ferraris;
  /// Forward scale/misalignment S_f = K R = U_d / (2 g): m = S_f t + b.
  /// Column j is the sensor's response to +1 calibrated unit along pose axis j.
  Mat3 forward = Mat3::Identity();
  /// The per-axis bias b_i = (m_i+(i) + m_i-(i)) / 2, raw units (imucal's b_a).
  Vec3 bias_per_axis = Vec3::Zero();
  /// The mean of the six pose means (the least-squares bias), raw units.
  Vec3 bias_mean_of_six = Vec3::Zero();
  /// Midpoints (m_+ + m_-) / 2 of the X, Y and Z pairs, raw units; equal for
  /// an affine sensor in exact poses.
  std::array<Vec3, 3> pair_midpoints{};
  /// Largest distance between two pair midpoints, raw units.
  double midpoint_spread = 0.0;
  /// True when the result was computed from BlockStats (uncertainty filled).
  bool has_uncertainty = false;
  /// Propagated standard uncertainties; zero unless has_uncertainty.
  SixPositionUncertainty uncertainty;
  /// Residuals |S (m_j - b)| - g of the six poses, in pose order (compute_quality()).
  CalibrationQuality quality;
  /// Angle between each bias-free mean m_j - b_per_axis and its nominal
  /// direction +-e_axis, radians (the figure max_pose_error_deg limits).
  std::array<double, kSixPositionPoses> pose_error_before_rad{};
  /// Angle between each calibrated mean S (m_j - b) and +-e_axis, radians.
  std::array<double, kSixPositionPoses> pose_error_after_rad{};
  /// Per axis, the angle between m_+ - b_per_axis and -(m_- - b_per_axis)
  /// (0 for an exactly opposite pair; limited by max_pair_error_deg), radians.
  Vec3 pair_error_rad = Vec3::Zero();
  /// Calibrated pose means S (m_j - b), calibrated units (each about g +-e_axis).
  std::array<Vec3, kSixPositionPoses> calibrated_pose_means{};
  /// Tilted poses, inconsistent pair midpoints, large residuals, input
  /// already calibrated, and the like.
  std::vector<std::string> warnings;
};

/// Closed-form six-position calibration (Ferraris et al. 1995 Eq. 19-23, as
/// imucal's FerrarisCalibration) from the six pose means in the order
/// +X, -X, +Y, -Y, +Z, -Z up (raw units); equations in @ref derivation_six_position.
///
/// Rejected with ErrorCode::degenerate and a message naming the pose when a
/// mean is not finite; when a reading, seen from the centre (mean) of the six,
/// is nearest to another canonical pose (a pose taken the wrong way up or the
/// poses out of order; the message names the pose it looks like); when a
/// bias-free reading m_j - b is more than max_pose_error_deg from its axis;
/// when a pair is not opposite within max_pair_error_deg; when a magnitude is
/// off (with input_gravity); or when U_d is singular. Options out of their
/// domain are an ErrorCode::invalid_argument error.
/// @param pose_means the six still means, raw units
/// @param options gravity, limits and the bias rule
/// @return the calibration and its figures, or the error
Result<SixPositionResult> calibrate_six_position(
    const std::array<Vec3, kSixPositionPoses>& pose_means, const SixPositionOptions& options = {});

/// As above from block statistics, also propagating their type-A
/// uncertainties u_A into SixPositionResult::uncertainty. A block without
/// samples is an ErrorCode::invalid_argument error.
/// @param poses statistics of the six poses, order +X, -X, +Y, -Y, +Z, -Z up
/// @param options gravity, limits and the bias rule
/// @return the calibration with uncertainties, or the error
Result<SixPositionResult> calibrate_six_position(
    const std::array<BlockStats, kSixPositionPoses>& poses, const SixPositionOptions& options = {});

/// An unweighted linear least-squares fit of the affine forward model
/// `measured_n = S_f t_n + b` (12 parameters) to N >= 4 readings with known
/// true values t_n. Each axis i is its own linear problem (as scipy
/// curve_fit per axis): rows [t_n^T 1], unknowns [S_f(i, 0..2) b_i],
/// right-hand side measured_n(i); solved by column-pivoting Householder QR.
struct ForwardModelFit {
  /// Forward scale/misalignment: S_f(i, j) is the response of axis i to a
  /// unit true value along j (willward20's Sxx, Sxy, ... row-major).
  Mat3 S_f = Mat3::Identity();
  /// Forward bias, raw units.
  Vec3 b = Vec3::Zero();
  /// The equivalent calibration `calibrated = S (raw - b)` with S = S_f^-1.
  TriadCalibration calibration;
  /// Per reading, measured_n - (S_f t_n + b), raw units.
  std::vector<Vec3> residuals;
  /// Per axis, RMS of the residuals over the N readings, raw units.
  Vec3 rms_residual = Vec3::Zero();
  /// Degrees of freedom N - 4 per axis.
  std::size_t dof = 0;
  /// Per axis, the residual standard error sqrt(SSR / dof); 0 when dof = 0.
  Vec3 residual_std = Vec3::Zero();
  /// True when the fit was computed from BlockStats (u_S_f, u_b filled).
  bool has_uncertainty = false;
  /// u(S_f) propagated from the u_A of the readings through the fit's
  /// pseudo-inverse P: u(theta_ik)^2 = sum_n P(k, n)^2 u_n(i)^2.
  Mat3 u_S_f = Mat3::Zero();
  /// u(b), likewise, raw units.
  Vec3 u_b = Vec3::Zero();
};

/// Fits the forward model to readings with known true values (see
/// ForwardModelFit).
/// @param truth true values t_n, calibrated units; they and a constant must
///        span R^4 (at least 4 readings, not all in one plane)
/// @param measured measured values, raw units, one per truth
/// @return the fit; ErrorCode::invalid_argument for different lengths,
///         ErrorCode::degenerate (naming the reading) for a non-finite value,
///         for fewer than 4 readings or a rank-deficient design, or when
///         S_f is singular
Result<ForwardModelFit> fit_forward_model(const std::vector<Vec3>& truth,
                                          const std::vector<Vec3>& measured);

/// As above from block statistics (their means are the measurements; u_A is
/// propagated into u_S_f and u_b).
/// @param truth true values, calibrated units
/// @param measured statistics of each reading, raw units
/// @return the fit with uncertainties, or the error as above
Result<ForwardModelFit> fit_forward_model(const std::vector<Vec3>& truth,
                                          const std::vector<BlockStats>& measured);

/// Result of the least-squares six-position calibration.
struct SixPositionLsResult {
  /// The forward-model fit with t_j = +-g e_axis (order +X, -X, ..., -Z up).
  ForwardModelFit fit;
  /// The fit in Ferraris form (to_ferraris() of fit.calibration).
  FerrarisForm ferraris;
  /// Residuals |S (m_j - b)| - g of the six poses (compute_quality()).
  CalibrationQuality quality;
  /// Warnings of the pose checks and of compute_quality().
  std::vector<std::string> warnings;
};

/// Least-squares six-position calibration: fit_forward_model() with the true
/// values t_j = +-g e_axis of the canonical poses, after the same pose checks
/// as calibrate_six_position() (so a wrong pose is named). Its S_f equals the
/// closed form's U_d / (2 g); its bias is the mean of the six means.
/// @param pose_means the six still means, order +X, -X, +Y, -Y, +Z, -Z up, raw units
/// @param options gravity and limits (bias_rule is ignored)
/// @return the fit, or an error as for calibrate_six_position()
Result<SixPositionLsResult> calibrate_six_position_least_squares(
    const std::array<Vec3, kSixPositionPoses>& pose_means, const SixPositionOptions& options = {});

/// As above from block statistics, propagating u_A into fit.u_S_f and fit.u_b.
/// @param poses statistics of the six poses, order +X, -X, +Y, -Y, +Z, -Z up
/// @param options gravity and limits (bias_rule is ignored)
/// @return the fit with uncertainties, or the error
Result<SixPositionLsResult> calibrate_six_position_least_squares(
    const std::array<BlockStats, kSixPositionPoses>& poses, const SixPositionOptions& options = {});

/// Name of pose j: "+X up", "-X up", "+Y up", "-Y up", "+Z up", "-Z up"; "?" out of range.
/// @param j pose index 0..5
/// @return the static name
const char* six_position_pose_name(std::size_t j) noexcept;

/// Nominal direction of pose j, +-e_axis (axis j / 2, sign + for even j); zero out of range.
/// @param j pose index 0..5
/// @return the unit vector of the axis pointing up
Vec3 six_position_pose_direction(std::size_t j) noexcept;

/// Index of the canonical pose nearest to a reading: its largest |component|
/// decides the axis (ties to the lower axis), that component's sign the
/// direction (2 axis + (sign < 0)). This is nearest_canonical_pose() of
/// pose_monitor.hpp as an index (CanonicalPose has the same order).
/// @param accel a reading (raw or calibrated)
/// @return the pose index 0..5 (4, +Z up, for a zero or non-finite reading)
std::size_t nearest_six_position_pose(const Vec3& accel) noexcept;

}  // namespace imucal
