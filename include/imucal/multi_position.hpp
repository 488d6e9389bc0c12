/// @file multi_position.hpp
/// @brief Multi-position accelerometer calibration (imu_tk style; Tedaldi,
///        Pretto, Menegatti, ICRA 2014) with a parameter covariance, a pose
///        coverage figure and the Cramér–Rao bound of the same model.
///
/// ## Model
/// In pose i (i = 1..N) the sensor is held still in an unknown orientation.
/// The specific force in the calibrated (orthonormal) frame is `g u_i` with
/// `|u_i| = 1`, and the mean raw reading over the n_i samples of the pose is
///
///     m_i = S^-1 g u_i + b + e_i,    e_i ~ N(0, Sigma_i),    Sigma_i = sigma_i^2 I,
///     sigma_i = sigma / sqrt(n_i)    (sigma: per-sample noise, raw units).
///
/// Only `|S (m_i - b)|` is observable, which is unchanged by `S -> Q S` for
/// any rotation Q, so the output-frame rotation of a general `S = Q T K` is
/// fixed by taking S upper triangular with a positive diagonal: `S = T K`
/// (imu_tk form, calibration.hpp) with the 9 parameters
///
///     theta = (b_x, b_y, b_z,  k_x, k_y, k_z,  t_xy, t_xz, t_yz),
///     K = diag(k),   T = [[1, t_xy, t_xz], [0, 1, t_yz], [0, 0, 1]].
///
/// The calibrated frame has its z axis along the sensor's z axis and its y
/// axis in the sensor's y–z plane (the rows of S^-1 are the sensor axes).
///
/// ## Estimator
/// Levenberg–Marquardt (MINPACK lmder, Eigen's NonLinearOptimization module,
/// analytic Jacobian) on the magnitude residuals
///
///     r_i(theta) = |T K (m_i - b)| - g,      minimise  sum_i w_i^2 r_i^2,
///
/// started from an algebraic ellipsoid fit (no user guess; see
/// `calibrate_multi_position`). With w_i = 1 this is the imu_tk cost. The
/// default weights are the efficient ones of the bound below,
/// `w_i^2 = 1 / v_i` with `v_i = n_i^T Sigma_i n_i`, `n_i = S^T u_i`, i.e. the
/// first-order variance of r_i; they are computed at the starting point,
/// the fit is run, and they are recomputed and the fit repeated once.
///
/// ## Covariance
/// First-order propagation through the weighted least-squares solution
/// (`J` = N x 9 Jacobian of r at the solution, `W = diag(w_i^2)`,
/// `V = diag(v_i)`):
///
///     Cov(theta) = (J^T W J)^-1 (J^T W V W J) (J^T W J)^-1,
///
/// which is `(J^T V^-1 J)^-1` for the efficient weights and
/// `sigma^2 (J^T J)^-1` for uniform weights and equal pose noise. With
/// BlockStats the v_i are known (`Sigma_i = diag(u_A^2)`, per axis); with
/// means only (or counts) the pose noise is known only up to a common
/// factor, `Sigma_i = s^2 I` (or `s^2 I / n_i`), and
/// `s^2 = sum_i r_i^2 / rho_i / (N - 9)` with `v_i = s^2 rho_i` (needs N > 9).
///
/// ## Cramér–Rao bound (derivation)
/// The unknowns are theta (9) and the pose directions u_1..u_N (2 each: the
/// yaw about gravity does not enter the data). Each pose gives 3 Gaussian
/// measurements with Jacobian `[J_theta,i  J_u,i]`, `J_theta,i = dm_i/dtheta`
/// (3 x 9) and `J_u,i = g S^-1 E_i` (3 x 2, E_i an orthonormal basis of the
/// tangent plane at u_i). The Fisher information of theta with the nuisance
/// directions eliminated is the Schur complement
///
///     F = sum_i J_theta,i^T P_i J_theta,i,
///     P_i = Sigma_i^-1 - Sigma_i^-1 J_u,i (J_u,i^T Sigma_i^-1 J_u,i)^-1 J_u,i^T Sigma_i^-1.
///
/// P_i has rank 1 and annihilates the columns of J_u,i; with `n_i` spanning
/// the null space of `J_u,i^T` it is `P_i = n_i n_i^T / (n_i^T Sigma_i n_i)`
/// (valid for any Sigma_i). Since `(S^-1 t)^T (S^T u_i) = t^T u_i = 0` for
/// every tangent t, `n_i = S^T u_i`: the normal of the ellipsoid
/// `{b + g S^-1 u}` at the pose. The magnitude residual r_i vanishes on the
/// noise-free means and `dr_i/dm = S^T u_i = n_i`, so implicit
/// differentiation gives `dr_i/dtheta = -n_i^T J_theta,i`, hence
///
///     F = sum_i (dr_i/dtheta)^T (dr_i/dtheta) / v_i,
///     v_i = n_i^T Sigma_i n_i = sigma_i^2 |S^T u_i|^2,      CRB(theta) = F^-1.
///
/// The component of m_i along the ellipsoid normal (the magnitude
/// residual) carries all the information on theta; the two tangential
/// components only fix the nuisance u_i. Weighted least squares on r_i with
/// `w_i^2 = 1 / v_i` is therefore efficient in the small-noise limit (the
/// Schur complement is exactly its normal matrix); uniform weights lose an
/// amount second order in the spread of v_i over the poses (for a 3 %-scale
/// sensor with equal pose durations, well under 1 %).
///
/// Derived figures, from the 9 x 9 covariance C (of the estimate or the bound):
///  - bias: `sqrt(C_bb,jj)` in raw units, and `sqrt(diag(S C_bb S^T))` in
///    calibrated units;
///  - scale: `sqrt(C_kk,jj) / k_j * 1e6`, ppm;
///  - non-orthogonality: the angles `90 deg - angle(axis_i, axis_j)` of the
///    sensor axes (rows of S^-1) for (x,y), (x,z), (y,z), which depend on T
///    only and are invariant to the output frame; their covariance is
///    `G C_tt G^T` with G their Jacobian in (t_xy, t_xz, t_yz) (central
///    differences), in degrees. For small terms the angles are about
///    `-(t_xy, t_xz, t_yz)` radians.
#pragma once

#include <cstddef>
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

/// A vector of the 9 multi-position parameters, in the order of the file comment:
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

/// Weighting of the magnitude residuals (see the file comment).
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
  /// 0 = the same as `gravity`. Only used by the "already calibrated" check
  /// of compute_quality(); the fit needs no guess of the raw units.
  double input_gravity = 0.0;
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
/// the Cramér–Rao bound), with the derived figures of the file comment.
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
  /// theta, in the order of the file comment.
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
/// Start: the normalised means `z_i = (m_i - c) / s` (c their mean, s their
/// RMS spread) are fitted by the quadric `z^T M z + 2 v^T z = 1` (linear
/// least squares, SVD); its centre `z_c = -M^-1 v` and shape
/// `M / (1 + z_c^T M z_c) = U^T U` (Cholesky, U upper triangular) give
/// `b = c + s z_c`, `S = g U / s`. When M is not positive definite (noise
/// swamps the shape) a sphere fit `|z|^2 = 2 c'^T z + d` is used instead.
/// Either way the start is in the data's own units, so raw counts, g and
/// m/s^2 all converge without a guess.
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

/// Cramér–Rao bound of the multi-position parameters (derivation in the file
/// comment): `F = sum_i (dr_i/dtheta)^T (dr_i/dtheta) / v_i` with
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
/// KNOWN poses (six-position, Gram–Schmidt on a levelled table): the true
/// specific force t_j of every pose is known in the calibration's output
/// frame, and the pose means follow the affine forward model
///
///     m_j = S_f t_j + b + e_j,   S_f = S^-1,   e_j ~ N(0, sigma_j^2 I),
///
/// with the 12 unknowns (S_f, b), or the 9 of S_f when the bias is known.
/// The model is linear, so each raw axis i is its own problem with the
/// Fisher information `F_i = sum_j x_j x_j^T / sigma_j^2`, `x_j = (t_j, 1)`
/// (or `x_j = t_j` with a known bias), and the bound of (S_f row i, b_i) is
/// `F_i^-1`. It is carried to theta (b, k, T of the triangular form S = T K,
/// the output rotation dropped) by the Jacobian of theta(S_f, b) (central
/// differences), `CRB(theta) = H CRB(S_f, b) H^T`, and reported with the
/// derived figures of the file comment (the bias figures are zero when the
/// bias is known). The unweighted least-squares fit of the forward model is
/// efficient for equal sigma_j, so it attains this bound.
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
