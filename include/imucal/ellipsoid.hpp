/// @file ellipsoid.hpp
/// @brief Ellipsoid fit for readings that should all have the same magnitude
///        (a magnetometer turned in every direction, an accelerometer turned
///        slowly by hand): the ellipsoid-specific least-squares fit of Li and
///        Griffiths (2004) and the calibration `calibrated = A^-1 (h - b)` that
///        maps the ellipsoid onto a sphere.
///
/// The quadric `h^T M h + 2 n^T h + d = 0` under `4J - I^2 = 1` gives the centre
/// `b = -M^-1 n` and the symmetric `A^-1 = target * (M / r^2)^(1/2)`.
/// @see @ref derivation_ellipsoid (the constraint, the fit steps and the
///      first-order uncertainty over theta = (b, the 6 elements of A^-1)).

#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/quality.hpp"
#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Fewest points the ellipsoid fit accepts (the quadric has 10 coefficients,
/// 9 of them free).
inline constexpr std::size_t kEllipsoidMinPoints = 10;

/// Number of latitude bands of the equal-area grid of the sphere used by
/// sphere_coverage(): band j holds the directions with
/// `-1 + 2j/B <= u_z < -1 + 2(j+1)/B` (bands of equal height have equal
/// areas, Archimedes). Odd, so that the equator (a turn on a table) runs
/// through the middle of a band rather than along a cell border.
inline constexpr int kCoverageBands = 7;
/// Number of longitude sectors of each band (of width 2 pi / sectors). Odd, so
/// that the meridians through the x and y axes do not run along cell borders.
inline constexpr int kCoverageSectors = 15;

/// How evenly a set of directions covers the sphere.
struct SphereCoverage {
  std::size_t directions = 0;  ///< non-zero, finite vectors counted
  std::size_t cells_hit = 0;   ///< grid cells holding at least one direction
  std::size_t cells_total = kCoverageBands * kCoverageSectors;  ///< cells of the grid (105)
  /// cells_hit / cells_total: the fraction of the sphere's area, in cells of
  /// 4 pi / 105 sr (about 20 degrees across), that the directions visit. About
  /// 0.94 for 300 directions spread at random over the sphere, 0.5 to 0.6 for
  /// a hemisphere, 0.4 for three orthogonal great circles, 0.14 for one.
  double cell_fraction = 0.0;
  /// Eigenvalues of the direction scatter `T = (1/n) sum_i u_i u_i^T`
  /// (u_i = v_i / |v_i|), ascending; they sum to 1 and are all 1/3 for
  /// directions spread over the whole sphere.
  Vec3 scatter_eigenvalues = Vec3::Zero();
  /// Smallest over largest eigenvalue of T: 1 for isotropic directions, 0 when
  /// they all lie in one plane through the centre (a single-axis rotation).
  double scatter_ratio = 0.0;
};

/// Coverage of the directions of `vectors` (zero and non-finite vectors are
/// skipped): the fraction of the cells of a kCoverageBands x kCoverageSectors
/// equal-area grid of the unit sphere they visit, and the eigenvalues of their
/// scatter matrix `T = (1/n) sum u_i u_i^T`.
/// @param vectors the vectors, e.g. calibrated readings (centred on the origin).
/// @return the coverage figures; all zero when no vector has a direction.
SphereCoverage sphere_coverage(const std::vector<Vec3>& vectors);

/// Number of parameters of the ellipsoid's uncertainty model
/// (@ref derivation_ellipsoid_uncertainty):
/// the centre b and the 6 distinct elements of the symmetric A^-1.
inline constexpr int kEllipsoidParameters = 9;

/// A 9 x 9 matrix over theta = (b_x, b_y, b_z, W_xx, W_yy, W_zz, W_yz, W_xz, W_xy), W = A^-1.
using EllipsoidParameterMatrix = Eigen::Matrix<double, kEllipsoidParameters, kEllipsoidParameters>;

/// First-order 1-sigma uncertainties of the ellipsoid fit (@ref derivation_ellipsoid_uncertainty).
struct EllipsoidUncertainty {
  /// `s^2 (J^T J)^-1` over theta = (b_x, b_y, b_z, W_xx, W_yy, W_zz, W_yz, W_xz, W_xy).
  EllipsoidParameterMatrix covariance = EllipsoidParameterMatrix::Zero();
  /// Standard uncertainty of the centre b, raw units.
  Vec3 center_sigma = Vec3::Zero();
  /// The same in calibrated units, `sqrt(diag(W C_bb W^T))` (e.g. g; x 1000 = mg).
  Vec3 center_sigma_calibrated = Vec3::Zero();
  /// Standard uncertainty of each element of A^-1 (symmetric; calibrated
  /// units per raw unit).
  Mat3 a_inv_sigma = Mat3::Zero();
  /// Scale: `1e6 u(W_ii) / W_ii`, parts per million of each diagonal element of A^-1.
  Vec3 scale_sigma_ppm = Vec3::Zero();
  /// Residual standard deviation s = sqrt(sum r_i^2 / (N - 9)), calibrated units.
  double residual_sigma = 0.0;
  /// Degrees of freedom N - 9 of s.
  std::size_t dof = 0;
};

/// Options of fit_ellipsoid().
struct EllipsoidFitOptions {
  /// Magnitude the calibrated readings should have (field strength, gravity,
  /// or an arbitrary normalisation such as calibrate3.py's F = 1000). Empty:
  /// the mean magnitude `Hm = (1/N) sum_i |h_i|` of ALL input points (before
  /// outlier rejection), Magneto's default. Must be finite and positive.
  std::optional<double> target;
  /// Outlier rejection level k, Magneto 1.4's "reject if > k*sigma from
  /// mean"; 0 turns rejection off. With `m = (1/N) sum |h_i|` and the
  /// population deviation `sigma = sqrt((1/N) sum (|h_i| - m)^2)` over all N
  /// input points, point i is used only when `| |h_i| - m | / sigma < k`
  /// (single pass, no iteration; nothing is rejected when sigma = 0). The test
  /// uses the raw magnitude |h|, so it is only meaningful when the readings are
  /// roughly centred on the origin (bias small against the radius); a warning
  /// says when the fitted centre is far from the origin. Finite and >= 0.
  double reject_sigma = 0.0;
  /// The points are "nearly coplanar" (ErrorCode::degenerate) when the RMS
  /// distance from their best plane, divided by their RMS distance from their
  /// centroid, is below this: `sqrt(l_min / (l_1 + l_2 + l_3)) < coplanar_tolerance`,
  /// l the eigenvalues of the points' covariance. Finite and >= 0.
  double coplanar_tolerance = 1e-3;
  /// A coverage warning is given when the calibrated directions visit fewer
  /// than this fraction of the cells of the sphere grid (SphereCoverage::cell_fraction).
  double min_cell_fraction = 0.3;
  /// A coverage warning is given when SphereCoverage::scatter_ratio of the
  /// calibrated directions is below this.
  double min_scatter_ratio = 0.25;
  /// A warning is given when EllipsoidFit::determinacy is below this.
  double min_determinacy = 0.01;
  /// The points are declared not to lie on an ellipsoid (ErrorCode::degenerate)
  /// when the unconstrained least-squares quadric through them is not an
  /// ellipsoid (a hyperboloid, paraboloid or cylinder) AND the ellipsoid fit
  /// leaves an RMS residual `|A^-1 (h - b)| - target` above this fraction of
  /// the target. Below it, an unconstrained non-ellipsoid only gives a
  /// warning (noisy or poorly spread data; the case the ellipsoid-specific
  /// constraint is made for). Positive; infinity turns the error off.
  double not_ellipsoid_rms = 0.1;

  /// Magneto 1.4's settings: target = mean |h| of all points (Hm),
  /// rejection at `reject_sigma` standard deviations (Magneto suggests 2).
  static EllipsoidFitOptions magneto(double reject_sigma = 2.0) {
    EllipsoidFitOptions o;
    o.reject_sigma = reject_sigma;
    return o;
  }
  /// calibrate3.py's settings: calibrated magnitudes normalised to `field`
  /// ("Data normalized to 1000", F = 1000), no outlier rejection.
  static EllipsoidFitOptions calibrate3(double field = 1000.0) {
    EllipsoidFitOptions o;
    o.target = field;
    return o;
  }
};

/// Result of fit_ellipsoid().
struct EllipsoidFit {
  /// The calibration `calibrated = S (h - b)` with `S = A^-1` (symmetric) and
  /// `b = center`.
  TriadCalibration calibration;
  /// The quadric (a, b, c, f, g, h, p, q, r, d) of
  /// `a x^2 + b y^2 + c z^2 + 2f yz + 2g xz + 2h xy + 2p x + 2q y + 2r z + d = 0`
  /// in raw units, scaled so that `a^2 + b^2 + c^2 + f^2 + g^2 + h^2 = 1` and
  /// `a + b + c > 0` (Magneto's normalisation of its eigenvector).
  Eigen::Matrix<double, 10, 1> coefficients = Eigen::Matrix<double, 10, 1>::Zero();
  /// Centre `b = -M^-1 n` of the ellipsoid, raw units (the hard-iron or
  /// accelerometer bias; Magneto's B).
  Vec3 center = Vec3::Zero();
  /// Shape matrix `M / (n^T M^-1 n - d)`, symmetric positive definite:
  /// `(h - b)^T shape (h - b) = 1` on the fitted ellipsoid (raw units^-2).
  Mat3 shape = Mat3::Identity();
  /// `A^-1 = target * shape^(1/2)` (symmetric square root through the
  /// eigen-decomposition): `|A^-1 (h - b)| = target` on the ellipsoid
  /// (Magneto's Ainv, calibrate3.py's A_1, the soft-iron correction).
  Mat3 a_inv = Mat3::Identity();
  /// Semi-axes of the ellipsoid, raw units, ascending: `1 / sqrt(eig(shape))`.
  Vec3 radii = Vec3::Ones();
  /// Unit axis directions (columns), matching `radii`.
  Mat3 axes = Mat3::Identity();
  /// `(4J - I^2) / I^2` of the fitted quadric: 1/3 for a sphere, tending to
  /// 0 at the border of the ellipsoid-specific constraint (an oblate
  /// spheroid with axis ratio 2, or an ever more elongated prolate one).
  double constraint_margin = 0.0;
  /// How well the points determine the quadric, independent of their noise:
  /// `l_2 / l_6`, the second-smallest over the largest eigenvalue of the
  /// reduced scatter matrix `S11 - S12 S22^-1 S12^T` of the normalised points
  /// (the smallest, l_1, belongs to the fitted quadric). Small when the points
  /// also lie close to a second, different quadric: about 0.25 to 0.75 for
  /// points spread over the whole ellipsoid (or three orthogonal rings), 0.03
  /// for a hemisphere, below 0.01 for a cap of 60 degrees, a band around the
  /// equator or two rings.
  double determinacy = 0.0;
  /// Magnitude of the calibrated readings on the ellipsoid.
  double target = 0.0;
  /// Mean |h| over all input points (Magneto's "Average magnitude", Hm).
  double mean_magnitude = 0.0;
  /// Population standard deviation of |h| over all input points (Magneto's sigma).
  double sigma_magnitude = 0.0;
  /// Indices (into the input) of the points rejected as outliers, ascending.
  std::vector<std::size_t> rejected;
  /// Number of points used in the fit (input size minus rejected).
  std::size_t used = 0;
  /// Residuals |A^-1 (h - b)| - target of the points used, via
  /// compute_quality() with raw_target = mean_magnitude.
  CalibrationQuality quality;
  /// Coverage of the calibrated directions of the points used.
  SphereCoverage coverage;
  /// True when SphereCoverage::cell_fraction or SphereCoverage::scatter_ratio
  /// is below its threshold in the options (a warning says which).
  bool poor_coverage = false;
  /// True when the parameter uncertainties were computed (J^T J invertible);
  /// false only for a degenerate geometry, with a warning.
  bool has_uncertainty = false;
  /// First-order uncertainties of b and A^-1 from the residuals (@ref
  /// derivation_ellipsoid_uncertainty); zero unless has_uncertainty.
  EllipsoidUncertainty uncertainty;
  /// Everything that makes the result doubtful (poor coverage or
  /// determinacy, an unconstrained quadric that is not an ellipsoid or lies
  /// outside the constraint, a poor fit, rejection by |h| far from the
  /// origin), including quality.warnings.
  std::vector<std::string> warnings;
};

/// Fits an ellipsoid to `points` (Li & Griffiths 2004) and returns the
/// calibration `calibrated = A^-1 (h - b)` that maps it onto a sphere of
/// radius `target`.
///
/// Rejects outliers by |h|, then solves the Li–Griffiths generalised
/// eigenproblem on the normalised points (@ref derivation_ellipsoid_steps).
///
/// @param points the readings h_i, raw units, in any order.
/// @param opt the options.
/// @return the fit, or
///   - ErrorCode::invalid_argument for a non-finite point (its index is
///     named) or an option out of its domain;
///   - ErrorCode::degenerate when fewer than kEllipsoidMinPoints points are
///     given or remain after rejection, when the points coincide, are
///     collinear or nearly coplanar, when they lie exactly on more than one
///     quadric (e.g. on two rings: rotations about only two axes) so that the
///     ellipsoid is not determined, or when the points do not lie on an
///     ellipsoid (see EllipsoidFitOptions::not_ellipsoid_rms; the message
///     names the quadric they do fit). The constrained optimum itself is
///     always a real ellipsoid (4J - I^2 > 0 makes M definite, and the free
///     constant d makes the residuals sum to zero, so the quadric has real
///     points); a result that is not, through rounding, is reported the same way.
Result<EllipsoidFit> fit_ellipsoid(const std::vector<Vec3>& points,
                                   const EllipsoidFitOptions& opt = {});

}  // namespace imucal
