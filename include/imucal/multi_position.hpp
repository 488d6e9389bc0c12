/// @file multi_position.hpp
/// @brief Multi-position accelerometer calibration (imu_tk style; Tedaldi,
///        Pretto, Menegatti, ICRA 2014) with a parameter covariance, a pose
///        coverage figure and the Cramér–Rao bound of the same model.
///
/// Fits `S = T K` (upper triangular) and b to still pose means in unknown
/// orientations by weighted least squares on the magnitude residuals
/// `|T K (m_i - b)| - g`, over theta = (b_x, b_y, b_z, k_x, k_y, k_z, t_xy, t_xz, t_yz).
/// @see @ref derivation_multi_position (model, estimator, covariance, the
///      Cramér–Rao derivation and the derived figures).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imucal/calibration.hpp"
#include "imucal/quality.hpp"
#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/statistics.hpp"
#include "imucal/still.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// A vector of the 9 multi-position parameters theta (@ref derivation_multi_position_model):
/// (b_x, b_y, b_z, k_x, k_y, k_z, t_xy, t_xz, t_yz).
using MultiPositionVector = Eigen::Matrix<double, 9, 1>;
/// A 9 x 9 matrix over the multi-position parameters (covariance, Fisher information).
using MultiPositionMatrix = Eigen::Matrix<double, 9, 9>;

/// Fewest poses (and distinct pose directions) the multi-position fit needs:
/// one per parameter.
inline constexpr std::size_t kMultiPositionMinPoses = 9;

/// RMS residual of the calibrated pose means, as a fraction of gravity, above
/// which the fit adds a warning (1 %: a working accelerometer leaves well
/// under 0.5 %).
inline constexpr double kMultiPositionMaxRelRms = 0.01;

/// Weighting of the magnitude residuals (@ref derivation_multi_position_estimator).
enum class MultiPositionWeighting {
  /// `w_i = 1`: the plain imu_tk cost `sum_i (|S (m_i - b)| - g)^2`.
  uniform,
  /// `w_i^2 = 1 / v_i`, `v_i = n_i^T Sigma_i n_i`: the weighting that
  /// attains the Cramér–Rao bound; with equal pose noise and an S close to a
  /// multiple of a rotation it is nearly uniform.
  efficient,
};

/// Options of the multi-position calibration.
struct MultiPositionOptions {
  /// Magnitude of the calibrated output at rest: 1 = output in g,
  /// 9.80665 = output in m/s^2.
  double gravity = 1.0;
  /// Magnitude of gravity in the raw units (16384 for counts at +-2 g);
  /// > 0; unset = the same as `gravity`. Only used by the "already calibrated" check
  /// of compute_quality(); the fit needs no guess of the raw units.
  std::optional<double> input_gravity;
  /// Residual weighting.
  MultiPositionWeighting weighting = MultiPositionWeighting::efficient;
  /// Two poses whose directions are closer than this count as one
  /// direction, degrees (at least kMultiPositionMinPoses distinct directions
  /// are needed). The directions are seen from the sensor's zero (the
  /// algebraic start's `S0 (m_i - b0)`), not from the origin of the raw
  /// units, so any zero offset (unsigned counts with the zero at 32768) works.
  double min_distinct_deg = 5.0;
  /// A coverage figure (MultiPositionResult::coverage) below this adds a warning.
  double min_coverage = 0.3;
  /// Limit of residual evaluations of each Levenberg–Marquardt run.
  int max_function_evaluations = 1000;
  /// Relative tolerance of the solver (MINPACK ftol and xtol): it stops when
  /// the cost or the scaled parameter step shrink by less than this.
  double tolerance = 1e-12;
};

/// 1-sigma uncertainty of the multi-position parameters (of an estimate, or
/// the Cramér–Rao bound), with the derived figures of @ref derivation_multi_position_figures.
struct MultiPositionUncertainty {
  /// Covariance of theta; NaN when not available (N = 9 without known noise).
  MultiPositionMatrix covariance = MultiPositionMatrix::Zero();
  /// sqrt of its diagonal, in the order of theta.
  MultiPositionVector std_dev = MultiPositionVector::Zero();
  /// Bias, raw units.
  Vec3 bias_sigma = Vec3::Zero();
  /// Bias in calibrated units, `sqrt(diag(S C_bb S^T))` (e.g. g; x 1000 = mg).
  Vec3 bias_sigma_calibrated = Vec3::Zero();
  /// Scale (k_x, k_y, k_z), parts per million of k.
  Vec3 scale_sigma_ppm = Vec3::Zero();
  /// Non-orthogonality angles (x,y), (x,z), (y,z), degrees.
  Vec3 nonorthogonality_sigma_deg = Vec3::Zero();
};

/// Result of the multi-position calibration.
struct MultiPositionResult {
  /// `calibrated = S (raw - b)`, S upper triangular with a positive diagonal.
  TriadCalibration calibration;
  /// The same as T, K, b (S = T K; exact, S is triangular).
  ImuTkForm imu_tk;
  /// The same in the Ferraris form (S^-1 = K R).
  FerrarisForm ferraris;
  /// theta = (b_x, b_y, b_z, k_x, k_y, k_z, t_xy, t_xz, t_yz).
  MultiPositionVector parameters = MultiPositionVector::Zero();
  /// Non-orthogonality angles 90 deg - angle(axis_i, axis_j) of the sensor
  /// axes, (x,y), (x,z), (y,z), degrees.
  Vec3 nonorthogonality_deg = Vec3::Zero();
  /// Parameter covariance and derived 1-sigma figures.
  MultiPositionUncertainty uncertainty;
  /// "per-pose noise (BlockStats)", "residuals (s = ..., N - 9 = ... dof)" or
  /// "unavailable (...)".
  std::string covariance_source;
  /// Whether the pose noise was known (BlockStats with non-zero spread).
  bool noise_known = false;
  /// `sum_i r_i^2 / v_i / (N - 9)` when the noise is known and N > 9 (about 1
  /// when the residuals are pure noise); NaN otherwise.
  double reduced_chi2 = 0.0;
  /// Levenberg–Marquardt iterations, summed over the runs.
  int iterations = 0;
  /// Residual evaluations, summed over the runs.
  int function_evaluations = 0;
  /// Levenberg–Marquardt runs (1 for uniform, 2 for efficient weights).
  int solver_runs = 0;
  /// Final value of the minimised cost `sum_i w_i^2 r_i^2` (a chi-square when
  /// the noise is known; calibrated units^2 otherwise).
  double final_cost = 0.0;
  /// The same cost at the algebraic starting point.
  double initial_cost = 0.0;
  /// How the last run stopped (MINPACK status), e.g. "converged: relative
  /// reduction of the cost below tolerance".
  std::string solver_status;
  /// Starting point from the algebraic fit: "ellipsoid" or "sphere" (fallback).
  std::string initialisation;
  /// Poses used.
  std::size_t pose_count = 0;
  /// Distinct pose directions among them, seen from the sensor's zero (see
  /// MultiPositionOptions::min_distinct_deg).
  std::size_t distinct_directions = 0;
  /// Pose coverage: `3 * lambda_min` of the covariance matrix of the unit
  /// calibrated pose directions u_i. 1 for directions spread evenly over the
  /// sphere, 0.25 for an evenly covered hemisphere, 0 when they lie on one
  /// plane or cone.
  double coverage = 0.0;
  /// Octants of the calibrated frame holding at least one pose direction (0–8).
  int octants_covered = 0;
  /// Residuals of the calibration on the pose means (compute_quality()).
  CalibrationQuality quality;
  /// Low coverage, no degrees of freedom (N = 9 without known noise), large
  /// chi-square, outlying poses (> 6 sigma, known noise only), a large RMS
  /// residual (kMultiPositionMaxRelRms), input already calibrated, zero-spread
  /// BlockStats.
  std::vector<std::string> warnings;
};

/// Multi-position calibration from still pose means (raw units), pose noise
/// unknown and equal for all poses (the covariance is scaled from the
/// residuals).
///
/// Starts from an algebraic ellipsoid (or sphere) fit in the data's own units,
/// so raw counts, g and m/s^2 need no guess (@ref derivation_multi_position_start).
///
/// @param means   at least 9 pose means, raw units, in at least 9 distinct directions
/// @param options gravity, weighting and solver settings
/// @return the calibration, or an error: invalid_argument (a non-finite or
///         zero mean, naming its index; bad options), degenerate (fewer than 9
///         poses or distinct directions, saying how many; poses that do not
///         determine the 9 parameters, e.g. all on one plane or cone),
///         not_converged (naming the iterations and the last cost)
Result<MultiPositionResult> calibrate_multi_position(const std::vector<Vec3>& means,
                                                     const MultiPositionOptions& options = {});

/// As above with the sample counts of the poses: the noise of pose i is
/// taken as `s^2 / n_i` (s common, scaled from the residuals).
/// @param means   at least 9 pose means, raw units
/// @param counts  one per mean, each > 0
/// @param options gravity, weighting and solver settings
/// @return the calibration, or an error as above (and invalid_argument for a
///         count of 0 or a count per mean missing)
Result<MultiPositionResult> calibrate_multi_position(const std::vector<Vec3>& means,
                                                     const std::vector<std::size_t>& counts,
                                                     const MultiPositionOptions& options = {});

/// As above from per-pose statistics: the means, and the known noise of each
/// mean, `Sigma_i = diag(u_A^2)`, which sets the weights and the covariance
/// (and `reduced_chi2`). When a pose has zero spread (quantised or synthetic
/// data) the noise is treated as unknown, `s^2 / n_i`, with a warning.
Result<MultiPositionResult> calibrate_multi_position(const std::vector<BlockStats>& poses,
                                                     const MultiPositionOptions& options = {});

/// Result of the multi-position calibration of a recording.
struct MultiPositionRecordingResult {
  StillDetection detection;  ///< the still detection it ran on
  MultiPositionResult fit;   ///< the calibration from every accepted still interval
};

/// Runs detect_still() on the recording and calibrates from the accelerometer
/// means of every accepted still interval, each with its known noise
/// `Sigma_i = diag(std^2) / n_i` (as the BlockStats overload).
/// @return the detection and the fit, or the error of detect_still(), or
///         degenerate when fewer than 9 still intervals were found (saying how
///         many were found and rejected), or an error of the fit
Result<MultiPositionRecordingResult> calibrate_multi_position(
    const Recording& recording, const MultiPositionOptions& options = {},
    const StillOptions& still = {});

/// Cramér–Rao bound of the multi-position parameters (@ref
/// derivation_multi_position_crb): `F = sum_i (dr_i/dtheta)^T (dr_i/dtheta) / v_i` with
/// `v_i = sigma_i^2 |S^T u_i|^2`, evaluated at the true parameters.
///
/// @param truth      the true calibration; a general S is reduced to its
///                   triangular form T K by to_imu_tk() (the output rotation
///                   is not observable)
/// @param raw_means  the pose means in raw units: noise-free ones (e.g.
///                   SimInterval::accel_raw_expected), or measured ones for a
///                   plug-in bound; only their directions from b matter (each
///                   is projected on the ellipsoid `|S (a - b)| = gravity`)
/// @param sigma_mean the isotropic standard deviation of each mean, raw units
///                   (sigma_sample / sqrt(n_i))
/// @param gravity    the calibrated magnitude at rest (as MultiPositionOptions::gravity)
/// @return the bound (covariance = F^-1) or an error: invalid_argument (sizes,
///         non-finite values, sigma <= 0, a singular truth), degenerate (the
///         poses do not determine the 9 parameters)
Result<MultiPositionUncertainty> crb_multi_position(const TriadCalibration& truth,
                                                    const std::vector<Vec3>& raw_means,
                                                    const std::vector<double>& sigma_mean,
                                                    double gravity);

/// As above with `sigma_i = sample_sigma / sqrt(counts[i])`.
/// @param truth        the true calibration (reduced to T K as above)
/// @param raw_means    the pose means in raw units, as above
/// @param sample_sigma per-sample white-noise standard deviation of each raw axis
/// @param counts       samples averaged in each pose, each > 0
/// @param gravity      the calibrated magnitude at rest
/// @return the bound or an error as above
Result<MultiPositionUncertainty> crb_multi_position(const TriadCalibration& truth,
                                                    const std::vector<Vec3>& raw_means,
                                                    double sample_sigma,
                                                    const std::vector<std::size_t>& counts,
                                                    double gravity);

/// Cramér–Rao bound of the multi-position parameters theta for a design with
/// KNOWN poses (six-position, Gram–Schmidt on a levelled table), the pose means
/// following the affine forward model `m_j = S^-1 t_j + b + e_j`; the unweighted
/// least-squares fit attains it (@ref derivation_known_poses_crb).
///
/// @param truth       the true calibration in the frame of the poses
///                    (`raw = S^-1 t + b`)
/// @param true_values the true specific force of each pose, calibrated units
///                    (e.g. +-g e_axis)
/// @param sigma_mean  the isotropic standard deviation of each pose mean, raw units
/// @param bias_known  true when the bias is given rather than estimated
/// @return the bound, or an error: invalid_argument (sizes, non-finite
///         values, sigma <= 0, a singular truth), degenerate (the poses do not
///         determine the parameters: fewer than 4 poses, or 3 with a known
///         bias, or poses in one plane)
Result<MultiPositionUncertainty> crb_known_poses(const TriadCalibration& truth,
                                                 const std::vector<Vec3>& true_values,
                                                 const std::vector<double>& sigma_mean,
                                                 bool bias_known = false);

/// Non-orthogonality of the sensor axes of a calibration: `90 deg -
/// angle(axis_i, axis_j)` for (x,y), (x,z), (y,z), degrees, with the axes the
/// rows of S^-1 (independent of the output frame). NaN when S is singular.
Vec3 sensor_axis_nonorthogonality_deg(const Mat3& S);

/// The multi-position parameters theta of a calibration (its triangular form
/// by to_imu_tk(); the output rotation is dropped). Fails when S is singular
/// or not finite.
Result<MultiPositionVector> multi_position_parameters(const TriadCalibration& cal);

}  // namespace imucal
