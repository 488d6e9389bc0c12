/// @file gyro_multi_position.hpp
/// @brief Joint accelerometer + gyroscope multi-position calibration without
///        a turntable (the imu_tk scheme of Tedaldi, Pretto, Menegatti, ICRA
///        2014, with a generalised-least-squares cost, a jointly refined gyro
///        bias, 1-sigma uncertainties and the Cramér–Rao bound of the design).
///
/// The gyroscope rate, integrated between still poses, must carry each pose's
/// gravity direction (from the calibrated accelerometer) onto the next one.
/// @see @ref derivation_gyro_multi_position (model, noise and weights,
///      initialisation, solver).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imucal/calibration.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/still.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// The 12 gyro parameters: the elements of S_g row by row (output units per
/// raw unit), then b_g (raw units).
using GyroParameterVector = Eigen::Matrix<double, 12, 1>;
/// A 12 x 12 matrix over the gyro parameters (covariance, Fisher information).
using GyroParameterMatrix = Eigen::Matrix<double, 12, 12>;

/// Fewest transitions (rotations between consecutive still intervals) the
/// gyro fit accepts: 12 parameters need more than 12 residual components.
inline constexpr std::size_t kGyroMultiPositionMinTransitions = 7;

/// Where the starting (and, without refinement, the final) gyro bias comes from.
enum class GyroBiasSource {
  /// The mean over every still interval, weighted by their sample counts.
  all_stills,
  /// The first still interval (imu_tk: a long still start).
  first_still,
  /// The longest still interval.
  longest_still,
};

/// Whether the gyro bias is refined with the scale (12 parameters) or held (9).
enum class GyroBiasRefinement {
  /// Refined when the data determine it: always when the still intervals
  /// give a bias prior (non-zero gyro spread), else only when the rotations
  /// alone determine it (the 12-parameter Jacobian has full rank).
  automatic,
  /// Held at the still estimate (9 parameters).
  fixed,
  /// Always refined (12 parameters).
  joint,
};

/// Options of the gyroscope multi-position calibration.
struct GyroMultiPositionOptions {
  /// Output units per rad/s of the calibrated gyro: 1 = rad/s,
  /// kDegPerRad = deg/s.
  double output_per_rad_s = 1.0;
  /// Source of the starting bias (ignored when `bias` is given).
  GyroBiasSource bias_source = GyroBiasSource::all_stills;
  /// A known starting bias, raw units (instead of the still estimate).
  std::optional<Vec3> bias;
  /// Joint bias refinement.
  GyroBiasRefinement bias_refinement = GyroBiasRefinement::automatic;
  /// A starting S_g (output units per raw unit) instead of the scale search
  /// (@ref derivation_gyro_multi_position_initialisation); only needed when the
  /// gyro axes are far from the accelerometer's (another chip mounted turned).
  std::optional<Mat3> initial_S;
  /// Covariance of the accelerometer calibration's parameters
  /// (MultiPositionResult::uncertainty.covariance), propagated into the gyro
  /// uncertainty; needs an upper-triangular accelerometer S (as the
  /// multi-position fit gives). Empty = the accelerometer is taken as exact.
  std::optional<MultiPositionMatrix> accel_covariance;
  /// A time step longer than this multiple of the median step inside a
  /// rotation is a gap (lost samples): that rotation is left out with a
  /// warning naming the sample (so is a rotation in which a gyro axis saturates).
  double max_gap_factor = 3.0;
  /// Rotations that turn the gravity direction by less than this, degrees,
  /// count as small (a warning when most are).
  double min_rotation_deg = 20.0;
  /// A scale 1-sigma above this fraction, or an axis direction 1-sigma above
  /// `max_axis_sigma_deg`, adds a warning naming the axis.
  double max_scale_sigma = 0.005;
  /// See max_scale_sigma, degrees.
  double max_axis_sigma_deg = 0.3;
  /// Limit of residual evaluations of each Levenberg–Marquardt run.
  int max_function_evaluations = 400;
  /// Relative tolerance of the solver (MINPACK ftol and xtol).
  double tolerance = 1e-10;
  /// Estimate the gyro's g-sensitivity K_ga (its reading per unit of
  /// calibrated acceleration, typically 0.1 deg/s per g for MEMS parts) from
  /// the still intervals first: per gyro axis, the still means are fitted as
  /// `b + K_ga a_k` (a_k the calibrated accelerometer mean) by linear least
  /// squares, and the rotations are then integrated with `raw - K_ga a`
  /// removed. Needs still means that span three directions (at least 6
  /// intervals); otherwise K_ga is not estimated, with a warning.
  bool estimate_g_sensitivity = true;
};

/// 1-sigma uncertainty of the gyro parameters (of an estimate or a bound).
struct GyroMultiPositionUncertainty {
  /// Covariance of the 12 parameters (GyroParameterVector order); the bias
  /// rows and columns are zero when the bias was held.
  GyroParameterMatrix covariance = GyroParameterMatrix::Zero();
  /// 1-sigma of each element of S_g, output units per raw unit.
  Mat3 S_sigma = Mat3::Zero();
  /// 1-sigma of the bias, raw units (zero when held).
  Vec3 bias_sigma = Vec3::Zero();
  /// 1-sigma of the bias in output units, `sqrt(diag(S C_bb S^T))`.
  Vec3 bias_sigma_calibrated = Vec3::Zero();
  /// 1-sigma of the scale of each gyro axis (the length of row j of S^-1,
  /// Ferraris k_j), parts per million.
  Vec3 scale_sigma_ppm = Vec3::Zero();
  /// 1-sigma of the direction of each gyro axis (row j of S^-1, Ferraris R
  /// row j) in the output frame: the RMS angle, both tangent components, degrees.
  Vec3 axis_sigma_deg = Vec3::Zero();
};

/// One transition (rotation) between two consecutive still intervals.
struct GyroTransition {
  /// Still interval it starts from (index into the intervals given); it ends
  /// at `from_interval + 1`.
  std::size_t from_interval = 0;
  /// First sample integrated (the last still sample of the interval before).
  std::size_t begin = 0;
  /// Last sample integrated (the first still sample of the next interval).
  std::size_t end = 0;
  /// Duration of the integration window, seconds.
  double duration_s = 0.0;
  /// Angle between the two measured gravity directions, degrees.
  double gravity_angle_deg = 0.0;
  /// Angle of the integrated rotation with the final calibration, degrees.
  double rotation_deg = 0.0;
  /// Axis of the integrated rotation, output frame of the starting pose.
  Vec3 axis = Vec3::Zero();
  /// Residual: angle between the carried and the measured gravity
  /// direction, degrees, with the final calibration.
  double residual_deg = 0.0;
  /// The same with the starting calibration (S = c I, the still bias).
  double initial_residual_deg = 0.0;
  /// False when it was left out (a time gap inside it, or a gyro axis
  /// saturated: 3 or more consecutive samples at the recording's extreme
  /// value of that axis); `note` says why.
  bool used = true;
  /// Why it was left out; empty when used.
  std::string note;
};

/// Result of the gyroscope multi-position calibration.
struct GyroMultiPositionResult {
  /// `calibrated = S (raw - b)`, output units (options.output_per_rad_s),
  /// in the accelerometer calibration's output frame.
  TriadCalibration calibration;
  /// The same in the Ferraris form (S^-1 = K R: K the sensitivity of each
  /// axis in raw units per output unit, rows of R the axis directions).
  FerrarisForm ferraris;
  /// (S row by row, b).
  GyroParameterVector parameters = GyroParameterVector::Zero();
  /// Uncertainty of the estimate (noise scaled from the residuals, plus the
  /// accelerometer calibration's when its covariance was given).
  GyroMultiPositionUncertainty uncertainty;
  /// The g-sensitivity K_ga, raw units per calibrated accelerometer unit,
  /// when estimated (options.estimate_g_sensitivity): then `calibrated = S
  /// (raw - b - K_ga a)` with `a` the calibrated accelerometer, and `b` is the
  /// bias at zero acceleration.
  std::optional<Mat3> g_sensitivity;
  /// 1-sigma of each element of g_sensitivity (from the scatter of the still
  /// means about the fit); zero when not estimated.
  Mat3 g_sensitivity_sigma = Mat3::Zero();
  /// Whether the bias was refined (12 parameters) or held (9).
  bool bias_refined = false;
  /// The still estimate of the bias the fit started from (raw units).
  Vec3 still_bias = Vec3::Zero();
  /// Where the bias came from, e.g. "mean of 41 still intervals (12000
  /// samples)", and whether it was refined.
  std::string bias_source;
  /// Per-sample gyro noise measured in the still intervals, raw units per
  /// axis (pooled standard deviation); zero when the stills have no spread.
  Vec3 still_noise_raw = Vec3::Zero();
  /// Whether the noise was known (still spread of both channels non-zero):
  /// the residuals are then whitened with the noise model of
  /// @ref derivation_gyro_multi_position_noise_and_weights.
  bool noise_known = false;
  /// `r^T C^-1 r / (n - p)` at the solution (about expected_reduced_chi2
  /// when the residuals are the modelled noise).
  double reduced_chi2 = 0.0;
  /// Its expected value: 1, plus the share of the accelerometer
  /// calibration's error when its covariance was given
  /// (`trace(P J_a C_a J_a^T) / (n - p)`, P the projector off the
  /// Jacobian's range). The noise part of the covariance is scaled by
  /// `reduced_chi2 / expected_reduced_chi2` (known noise: only when above 1).
  double expected_reduced_chi2 = 1.0;
  /// RMS of the transition residuals, degrees.
  double rms_residual_deg = 0.0;
  /// The same with the starting calibration.
  double initial_rms_residual_deg = 0.0;
  /// How the start was found, e.g. "scale search: c = 2.1e-4 rad/s per raw unit".
  std::string initialisation;
  /// Every transition, used or not, in time order.
  std::vector<GyroTransition> transitions;
  /// Transitions used by the fit.
  std::size_t transitions_used = 0;
  /// Eigenvalues of the rotation spread `sum_k phi_k phi_k^T / sum_k |phi_k|^2`
  /// (phi_k the rotation vector of transition k), ascending: all near 1/3
  /// when the rotations turn about every axis, the first near 0 when they
  /// turn about a plane's axes, the first two near 0 for a single axis.
  Vec3 rotation_axis_spread = Vec3::Zero();
  /// Singular values of the column-normalised whitened Jacobian, descending;
  /// a tiny last one means a parameter combination the rotations do not determine.
  Eigen::VectorXd singular_values;
  /// Levenberg–Marquardt iterations, summed over the runs.
  int iterations = 0;
  /// Residual evaluations, summed over the runs.
  int function_evaluations = 0;
  /// How the last run stopped.
  std::string solver_status;
  /// Few rotations, small rotations, rotations about too few axes, poorly
  /// determined parameters, left-out transitions, a large chi-square.
  std::vector<std::string> warnings;
};

/// Calibrates the gyroscope of a recording held still in several poses and
/// rotated between them, given the accelerometer calibration (model in
/// @ref derivation_gyro_multi_position).
/// @param recording accelerometer and gyroscope samples with timestamps
/// @param accel     the accelerometer calibration (e.g. from
///                  calibrate_multi_position); its output frame is the gyro's
/// @param still     the still intervals, in time order (detect_still())
/// @param options   output unit, bias handling and solver settings
/// @return the calibration, or an error: invalid_argument (no gyroscope or
///         accelerometer channel, timestamps or samples non-finite or not
///         increasing inside a rotation, naming the sample; intervals out of
///         order or out of range; a rotation too short to integrate, naming
///         its samples; bad options), degenerate (fewer than
///         kGyroMultiPositionMinTransitions usable rotations, saying how many;
///         a gravity direction of zero length), not_converged
Result<GyroMultiPositionResult> calibrate_gyro_multi_position(
    const Recording& recording, const TriadCalibration& accel,
    const std::vector<StillInterval>& still, const GyroMultiPositionOptions& options = {});

/// Result of the joint accelerometer + gyroscope multi-position calibration.
struct ImuMultiPositionResult {
  StillDetection detection;      ///< the still detection both fits ran on
  MultiPositionResult accel;     ///< the accelerometer fit (multi_position.hpp)
  GyroMultiPositionResult gyro;  ///< the gyroscope fit in the accelerometer's frame
};

/// Runs detect_still(), the accelerometer multi-position fit on the still
/// means, then calibrate_gyro_multi_position() with that calibration and its
/// covariance, on one recording. Works on raw counts with any zero offset
/// (e.g. unsigned 16-bit counts with the zero at 32768) without guesses.
/// @param recording accelerometer and gyroscope samples with timestamps
/// @param accel     options of the accelerometer fit
/// @param gyro      options of the gyroscope fit (accel_covariance is filled in)
/// @param still     options of the still detection
/// @return both calibrations, or the first error (prefixed by the stage)
Result<ImuMultiPositionResult> calibrate_imu_multi_position(
    const Recording& recording, const MultiPositionOptions& accel = {},
    const GyroMultiPositionOptions& gyro = {}, const StillOptions& still = {});

/// Options of crb_gyro_multi_position().
struct GyroCrbOptions {
  /// Output units per rad/s of the gyro truth (as GyroMultiPositionOptions).
  double output_per_rad_s = 1.0;
  /// Magnitude of the calibrated accelerometer output at rest (1 = g).
  double gravity = 1.0;
  /// Bias estimated with the scale (with the still intervals' prior) rather
  /// than known.
  bool bias_estimated = true;
  /// Accelerometer parameters estimated from the same still means (the joint
  /// problem) rather than known.
  bool accel_estimated = true;
};

/// Cramér–Rao bound of the gyro parameters for a design.
///
/// Unknowns: the 12 gyro parameters (or 9 with a known bias), the 9
/// accelerometer parameters (unless known) and the true gravity direction of
/// every still interval (2 each, tangent plane). Measurements, independent
/// Gaussian: every still interval's accelerometer mean
/// (`S_a^-1 g u_k + b_a`, covariance `sigma_a^2 / n_k I`), every transition's
/// gyro-carried direction (`E_{k+1}^T R_k^T u_k = 0` up to the angle random
/// walk `sigma_g^2 sum_i w_i^2` of the window, the rotation about the
/// gravity direction being free), and the still intervals' gyro mean
/// (`b_g`, covariance `sigma_g^2 / N_still I`). The Fisher information
/// `J^T W J` (J by automatic and central differences at the truth) is
/// inverted and the gyro block returned with the derived figures.
/// @param noise_free  the recording simulated without noise (its gyro samples
///                    define the rotations; its accelerometer means the poses)
/// @param still       the still intervals (begin, end are used)
/// @param accel_truth the true accelerometer calibration (reduced to its
///                    triangular form; the gyro truth is turned into the same frame)
/// @param gyro_truth  the true gyro calibration into the same frame as
///                    accel_truth, output units per raw unit
/// @param accel_sigma_raw per-sample accelerometer noise, raw units (> 0)
/// @param gyro_sigma_raw  per-sample gyro noise, raw units (> 0)
/// @param options     units and which parameters are estimated
/// @return the bound, or an error: invalid_argument (sizes, missing
///         channels, sigma <= 0, singular truth), degenerate (the design does
///         not determine the parameters)
Result<GyroMultiPositionUncertainty> crb_gyro_multi_position(
    const Recording& noise_free, const std::vector<StillInterval>& still,
    const TriadCalibration& accel_truth, const TriadCalibration& gyro_truth, double accel_sigma_raw,
    double gyro_sigma_raw, const GyroCrbOptions& options = {});

/// Errors of a gyro calibration against the truth, in the figures of
/// GyroMultiPositionUncertainty.
struct GyroAxisErrors {
  /// Relative error of the scale of each axis (Ferraris k_j), fraction.
  Vec3 scale = Vec3::Zero();
  /// Angle between the estimated and the true direction of each axis, radians.
  Vec3 axis_rad = Vec3::Zero();
};

/// Scale and axis-direction errors of `estimate` against `truth` (both
/// output units per raw unit, in one frame). NaN entries when either is singular.
/// @param estimate the estimated S
/// @param truth    the true S
/// @return the errors per axis
GyroAxisErrors gyro_axis_errors(const Mat3& estimate, const Mat3& truth);

}  // namespace imucal
