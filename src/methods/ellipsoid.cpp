#include "imucal/ellipsoid.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/numeric.hpp"

namespace imucal {

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec10 = Eigen::Matrix<double, 10, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat4 = Eigen::Matrix4d;
using Mat10 = Eigen::Matrix<double, 10, 10>;

/// Eigenvalues of the reduced scatter matrix below this fraction of its
/// largest one are rounding noise (the points lie exactly on the quadric of
/// that eigenvector): they are raised to this floor so that the pencil stays
/// definite, and two or more of them mean the quadric is not determined.
constexpr double kNullRel = 1e-12;

/// Eigenvalues of the quadratic part of the unconstrained quadric within this
/// fraction of the largest are taken as zero (a paraboloid, cylinder or pair
/// of planes).
constexpr double kZeroEigRel = 1e-9;

/// RMS residual, relative to the target, above which the points are said to
/// fit an ellipsoid poorly.
constexpr double kPoorFitRel = 0.1;

/// Fitted centre farther from the origin than this fraction of the smallest
/// radius makes the |h| outlier test questionable.
constexpr double kRejectCentreRel = 0.5;

const char* kFn = "fit_ellipsoid: ";

std::string pct(double fraction, int precision = 3) {
  return detail::fmt_num(100.0 * fraction, precision) + " %";
}

/// The constraint matrix of Li & Griffiths eq. 8 (k = 4) for the quadratic
/// part (a, b, c, f, g, h): v^T C v = 4J - I^2.
Mat6 constraint_matrix() {
  Mat6 c = Mat6::Zero();
  c.topLeftCorner<3, 3>() << -1, 1, 1, 1, -1, 1, 1, 1, -1;
  c(3, 3) = c(4, 4) = c(5, 5) = -4;
  return c;
}

/// Symmetric matrix of the quadratic part (a, b, c, f, g, h).
Mat3 quadratic_matrix(const Vec6& v) {
  Mat3 m;
  m << v(0), v(5), v(4),  //
      v(5), v(1), v(3),   //
      v(4), v(3), v(2);
  return m;
}

using Vec9 = Eigen::Matrix<double, kEllipsoidParameters, 1>;

/// The first-order uncertainty of cmake/docs/derivations.md (ellipsoid): J^T J and the residuals
/// over the points used, solved with the columns of J scaled to unit length
/// (b is in raw units, W in calibrated per raw units: their columns differ by
/// the square of the raw magnitude). False when J^T J is singular.
bool ellipsoid_uncertainty(const std::vector<Vec3>& used, const Mat3& w, const Vec3& b,
                           double target, EllipsoidUncertainty& out) {
  EllipsoidParameterMatrix jtj = EllipsoidParameterMatrix::Zero();
  double ssr = 0.0;
  for (const Vec3& h : used) {
    const Vec3 d = h - b;
    const Vec3 v = w * d;
    const double len = v.norm();
    if (!(len > 0.0)) continue;  // a point at the centre carries no information
    const Vec3 u = v / len;
    Vec9 row;
    row.head<3>() = -(w * u);
    row(3) = u.x() * d.x();
    row(4) = u.y() * d.y();
    row(5) = u.z() * d.z();
    row(6) = u.y() * d.z() + u.z() * d.y();
    row(7) = u.x() * d.z() + u.z() * d.x();
    row(8) = u.x() * d.y() + u.y() * d.x();
    jtj.selfadjointView<Eigen::Lower>().rankUpdate(row);
    ssr += (len - target) * (len - target);
  }
  jtj = jtj.selfadjointView<Eigen::Lower>();
  const Vec9 diag = jtj.diagonal();
  if (!(diag.minCoeff() > 0.0) || !diag.allFinite()) return false;
  const Vec9 scale = diag.cwiseSqrt().cwiseInverse();
  const EllipsoidParameterMatrix scaled = scale.asDiagonal() * jtj * scale.asDiagonal();
  Eigen::SelfAdjointEigenSolver<EllipsoidParameterMatrix> es(scaled);
  if (es.info() != Eigen::Success || !(es.eigenvalues()(0) > kNullRel * es.eigenvalues()(8)))
    return false;
  const EllipsoidParameterMatrix inv = es.eigenvectors() *
                                       es.eigenvalues().cwiseInverse().asDiagonal() *
                                       es.eigenvectors().transpose();
  out.dof = used.size() - kEllipsoidParameters;
  const double s2 = ssr / static_cast<double>(out.dof);
  out.residual_sigma = std::sqrt(s2);
  out.covariance = s2 * scale.asDiagonal() * inv * scale.asDiagonal();
  const Vec9 sd = out.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  out.center_sigma = sd.head<3>();
  const Mat3 cov_b_calibrated = w * out.covariance.topLeftCorner<3, 3>() * w.transpose();
  out.center_sigma_calibrated = cov_b_calibrated.diagonal().cwiseMax(0.0).cwiseSqrt();
  out.a_inv_sigma << sd(3), sd(8), sd(7),  //
      sd(8), sd(4), sd(6),                 //
      sd(7), sd(6), sd(5);
  out.scale_sigma_ppm = 1e6 * Vec3(sd(3), sd(4), sd(5)).cwiseQuotient(w.diagonal().cwiseAbs());
  return out.covariance.allFinite();
}

/// Checks the options and the points (enough of them, all finite).
Status check_input(const std::vector<Vec3>& points, const EllipsoidFitOptions& opt) {
  if (opt.target && !(std::isfinite(*opt.target) && *opt.target > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      std::string(kFn) + "target magnitude must be finite and positive, got " +
                          detail::fmt_num(*opt.target));
  if (!(std::isfinite(opt.reject_sigma) && opt.reject_sigma >= 0.0))
    return make_error(ErrorCode::invalid_argument,
                      std::string(kFn) +
                          "reject_sigma must be finite and >= 0 (0 = no rejection), got " +
                          detail::fmt_num(opt.reject_sigma));
  if (!(std::isfinite(opt.coplanar_tolerance) && opt.coplanar_tolerance >= 0.0))
    return make_error(ErrorCode::invalid_argument,
                      std::string(kFn) + "coplanar_tolerance must be finite and >= 0, got " +
                          detail::fmt_num(opt.coplanar_tolerance));
  if (!std::isfinite(opt.min_cell_fraction) || !std::isfinite(opt.min_scatter_ratio) ||
      !std::isfinite(opt.min_determinacy))
    return make_error(ErrorCode::invalid_argument,
                      std::string(kFn) + "coverage and determinacy thresholds must be finite");
  if (!(opt.not_ellipsoid_rms > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      std::string(kFn) +
                          "not_ellipsoid_rms must be positive (infinity: no error), got " +
                          detail::fmt_num(opt.not_ellipsoid_rms));

  const std::size_t n_all = points.size();
  if (n_all < kEllipsoidMinPoints)
    return make_error(ErrorCode::degenerate,
                      std::string(kFn) + "needs at least " + std::to_string(kEllipsoidMinPoints) +
                          " points to determine the 10 quadric coefficients, got " +
                          std::to_string(n_all));
  for (std::size_t i = 0; i < n_all; ++i)
    if (!points[i].allFinite())
      return make_error(ErrorCode::invalid_argument, std::string(kFn) + "point " +
                                                         std::to_string(i) + " is not finite " +
                                                         detail::fmt_vec(points[i]));

  return {};
}

/// Magnitude statistics over all points (fit.mean_magnitude, sigma_magnitude,
/// target) and the rejection of outliers by |h| (fit.rejected, fit.used).
/// @return the points kept
Result<std::vector<Vec3>> reject_outliers(const std::vector<Vec3>& points,
                                          const EllipsoidFitOptions& opt, EllipsoidFit& fit) {
  const std::size_t n_all = points.size();
  std::vector<double> mag(n_all);
  double sum = 0.0;
  for (std::size_t i = 0; i < n_all; ++i) sum += (mag[i] = points[i].norm());
  const double n_all_d = static_cast<double>(n_all);
  fit.mean_magnitude = sum / n_all_d;
  double ss = 0.0;
  for (double m : mag) ss += (m - fit.mean_magnitude) * (m - fit.mean_magnitude);
  fit.sigma_magnitude = std::sqrt(ss / n_all_d);
  fit.target = opt.target ? *opt.target : fit.mean_magnitude;
  if (!(fit.target > 0.0))
    return make_error(ErrorCode::degenerate,
                      std::string(kFn) +
                          "the default target, the mean magnitude of the points, is 0; "
                          "give a target");

  std::vector<Vec3> used;
  used.reserve(n_all);
  const bool reject = opt.reject_sigma > 0.0 && fit.sigma_magnitude > 0.0;
  for (std::size_t i = 0; i < n_all; ++i) {
    if (reject &&
        !(std::abs(mag[i] - fit.mean_magnitude) / fit.sigma_magnitude < opt.reject_sigma)) {
      fit.rejected.push_back(i);
      continue;
    }
    used.push_back(points[i]);
  }
  fit.used = used.size();
  if (fit.used < kEllipsoidMinPoints)
    return make_error(ErrorCode::degenerate,
                      std::string(kFn) + "only " + std::to_string(fit.used) + " of " +
                          std::to_string(n_all) + " points remain after rejecting " +
                          std::to_string(fit.rejected.size()) + " with | |h| - " +
                          detail::fmt_num(fit.mean_magnitude) +
                          " | >= " + detail::fmt_num(opt.reject_sigma) +
                          " sigma (sigma = " + detail::fmt_num(fit.sigma_magnitude) +
                          "); at least " + std::to_string(kEllipsoidMinPoints) + " are needed");
  return used;
}

/// The centroid and RMS spread the design is normalised by: x_n = (h - c0) / s0.
struct Normalisation {
  Vec3 c0 = Vec3::Zero();  ///< centroid of the points used
  double s0 = 1.0;         ///< RMS distance from the centroid
};

/// The normalisation of the points used; fails when they coincide or are
/// (nearly) coplanar or collinear.
Result<Normalisation> normalise(const std::vector<Vec3>& used, const EllipsoidFitOptions& opt,
                                const EllipsoidFit& fit) {
  const double n = static_cast<double>(fit.used);
  Vec3 c0 = Vec3::Zero();
  for (const Vec3& p : used) c0 += p;
  c0 /= n;
  Mat3 cov = Mat3::Zero();
  for (const Vec3& p : used) cov += (p - c0) * (p - c0).transpose();
  cov /= n;
  const double spread2 = cov.trace();  // mean squared distance from the centroid
  if (!(spread2 > 0.0))
    return make_error(ErrorCode::degenerate, std::string(kFn) + "all " + std::to_string(fit.used) +
                                                 " points coincide at " + detail::fmt_vec(c0));
  {
    Eigen::SelfAdjointEigenSolver<Mat3> es(cov, Eigen::EigenvaluesOnly);
    const Vec3 l = es.eigenvalues().cwiseMax(0.0);
    const double thickness = std::sqrt(l(0) / spread2);
    if (thickness < opt.coplanar_tolerance) {
      const bool collinear = std::sqrt(l(1) / spread2) < opt.coplanar_tolerance;
      return make_error(ErrorCode::degenerate,
                        std::string(kFn) + "the " + std::to_string(fit.used) +
                            " points are nearly " + (collinear ? "collinear" : "coplanar") +
                            " (RMS distance from their best plane is " +
                            detail::fmt_num(thickness, 3) +
                            " of their RMS distance from the centroid, tolerance " +
                            detail::fmt_num(opt.coplanar_tolerance, 3) +
                            "): an ellipsoid is not determined; turn the sensor about more axes");
    }
  }
  return Normalisation{c0, std::sqrt(spread2)};
}

/// The scatter matrix of the design rows reduced to the quadratic part:
/// S11 - S12 S22^-1 S21, and T = S22^-1 S12^T (the linear part is v2 = -T v1).
struct ReducedScatter {
  Mat6 reduced = Mat6::Zero();                                          ///< S11 - S12 S22^-1 S21
  Eigen::Matrix<double, 4, 6> t = Eigen::Matrix<double, 4, 6>::Zero();  ///< S22^-1 S12^T
};

/// The reduced scatter matrix of the normalised points.
Result<ReducedScatter> reduced_scatter(const std::vector<Vec3>& used, const Normalisation& nz) {
  const Vec3& c0 = nz.c0;
  const double s0 = nz.s0;
  // ---- scatter matrix of the design rows (x^2, y^2, z^2, 2yz, 2xz, 2xy, 2x, 2y, 2z, 1)
  Mat10 lower = Mat10::Zero();
  for (const Vec3& p : used) {
    const Vec3 q = (p - c0) / s0;
    const double x = q.x(), y = q.y(), z = q.z();
    Vec10 row;
    row << x * x, y * y, z * z, 2 * y * z, 2 * x * z, 2 * x * y, 2 * x, 2 * y, 2 * z, 1.0;
    lower.selfadjointView<Eigen::Lower>().rankUpdate(row);
  }
  const Mat10 s = lower.selfadjointView<Eigen::Lower>();
  const Mat6 s11 = s.topLeftCorner<6, 6>();
  const Eigen::Matrix<double, 6, 4> s12 = s.topRightCorner<6, 4>();
  const Mat4 s22 = s.bottomRightCorner<4, 4>();
  const Eigen::LLT<Mat4> s22_llt(s22);
  if (s22_llt.info() != Eigen::Success)
    return make_error(ErrorCode::degenerate, std::string(kFn) +
                                                 "the linear part of the quadric is not determined "
                                                 "(points nearly coplanar)");
  const Eigen::Matrix<double, 4, 6> t = s22_llt.solve(s12.transpose());  // S22^-1 S12^T
  Mat6 reduced = s11 - s12 * t;
  reduced = (0.5 * (reduced + reduced.transpose())).eval();
  return ReducedScatter{reduced, t};
}

/// The constrained quadric (v1 the quadratic part, v2 = -T v1 the linear
/// part, normalised coordinates) and the unconstrained least-squares quadric's
/// quadratic part (the smallest eigenvector of the reduced matrix).
struct Quadric {
  Vec6 v1 = Vec6::Zero();                        ///< quadratic part (a, b, c, f, g, h)
  Eigen::Vector4d v2 = Eigen::Vector4d::Zero();  ///< linear part (p, q, r, d)
  Vec6 unconstrained = Vec6::Zero();             ///< quadratic part without the constraint
};

/// Solves the generalised eigenproblem of Li & Griffiths; sets fit.determinacy.
Result<Quadric> solve_quadric(const ReducedScatter& rs, EllipsoidFit& fit) {
  const Mat6& reduced = rs.reduced;
  // ---- the generalised eigenproblem C v1 = mu (S11 - S12 S22^-1 S21) v1 --------
  // The reduced matrix is positive semi-definite; it is singular when the
  // points lie exactly on a quadric. Its eigenvalues at rounding level are
  // raised to a floor so that it can serve as the definite matrix of the
  // pencil; the exact quadric then gets the (huge) largest mu.
  Eigen::SelfAdjointEigenSolver<Mat6> red_es(reduced);
  if (red_es.info() != Eigen::Success || !(red_es.eigenvalues()(5) > 0.0))
    return make_error(ErrorCode::degenerate,
                      std::string(kFn) + "the scatter matrix of the points is not usable");
  const double eig_floor = kNullRel * red_es.eigenvalues()(5);
  int null_count = 0;
  for (int i = 0; i < 6; ++i) null_count += red_es.eigenvalues()(i) <= eig_floor ? 1 : 0;
  if (null_count >= 2)
    return make_error(ErrorCode::degenerate,
                      std::string(kFn) + "the points lie exactly on " + std::to_string(null_count) +
                          " independent quadrics (e.g. on two rings: turns about only two axes), "
                          "so the ellipsoid is not determined; turn the sensor in all directions");
  fit.determinacy = std::max(red_es.eigenvalues()(1), 0.0) / red_es.eigenvalues()(5);
  const Mat6 definite = red_es.eigenvectors() *
                        red_es.eigenvalues().cwiseMax(eig_floor).asDiagonal() *
                        red_es.eigenvectors().transpose();
  const Mat6 c = constraint_matrix();
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat6> gen(c, definite,
                                                     Eigen::ComputeEigenvectors | Eigen::Ax_lBx);
  if (gen.info() != Eigen::Success)
    return make_error(ErrorCode::not_converged,
                      std::string(kFn) + "the generalised eigen-solver did not converge");
  if (!(gen.eigenvalues()(5) > 0.0))
    return make_error(ErrorCode::degenerate,
                      std::string(kFn) +
                          "the fit is not an ellipsoid: no quadric with 4J - I^2 > 0 "
                          "(largest generalised eigenvalue " +
                          detail::fmt_num(gen.eigenvalues()(5), 3) + ")");
  Vec6 v1 = gen.eigenvectors().col(5);
  v1.normalize();
  if (v1(0) + v1(1) + v1(2) < 0.0) v1 = -v1;
  return Quadric{v1, -rs.t * v1, red_es.eigenvectors().col(0)};
}

/// The ellipsoid of the quadric, back in raw units: coefficients, centre,
/// shape, radii and axes, constraint margin and the calibration.
Status ellipsoid_from_quadric(const Quadric& q, const Normalisation& nz, EllipsoidFit& fit) {
  const Vec6& v1 = q.v1;
  const Eigen::Vector4d& v2 = q.v2;
  const Vec3& c0 = nz.c0;
  const double s0 = nz.s0;
  // ---- the ellipsoid in normalised coordinates -----------------------------------
  const Mat3 m_n = quadratic_matrix(v1);
  const Vec3 n_n = v2.head<3>();
  const double d_n = v2(3);
  Eigen::SelfAdjointEigenSolver<Mat3> m_es(m_n);
  const Vec3 m_eig = m_es.eigenvalues();
  if (!(m_eig(0) > 0.0)) {
    const bool mixed = m_eig(0) < 0.0 && m_eig(2) > 0.0;
    return make_error(
        ErrorCode::degenerate,
        std::string(kFn) + "the fit is not an ellipsoid: its quadratic part has eigenvalues " +
            detail::fmt_vec(m_eig / m_eig.cwiseAbs().maxCoeff(), 3) +
            (mixed ? " of both signs (a hyperboloid)" : " (a paraboloid or cylinder)"));
  }
  const double i_inv = m_eig.sum();
  const double j_inv = m_eig(0) * m_eig(1) + m_eig(1) * m_eig(2) + m_eig(0) * m_eig(2);
  fit.constraint_margin = (4.0 * j_inv - i_inv * i_inv) / (i_inv * i_inv);
  const Vec3 b_n =
      -m_es.eigenvectors() * (m_es.eigenvectors().transpose() * n_n).cwiseQuotient(m_eig);
  const double r2_n = b_n.dot(m_n * b_n) - d_n;
  if (!(r2_n > 0.0))
    return make_error(ErrorCode::degenerate,
                      std::string(kFn) + "the fit is not a real ellipsoid: n^T M^-1 n - d = " +
                          detail::fmt_num(r2_n, 3) +
                          " <= 0 (an imaginary ellipsoid, no real points)");

  // ---- back to raw units ----------------------------------------------------------
  // x_n = (h - c0) / s0: M = M_n / s0^2, n = n_n / s0 - M c0,
  // d = c0^T M c0 - 2 n_n^T c0 / s0 + d_n; centre b = c0 + s0 b_n;
  // shape = M_n / (s0^2 r2_n).
  const Mat3 m_raw = m_n / (s0 * s0);
  const Vec3 n_raw = n_n / s0 - m_raw * c0;
  const double d_raw = c0.dot(m_raw * c0) - 2.0 * n_n.dot(c0) / s0 + d_n;
  Vec10 coef;
  coef << m_raw(0, 0), m_raw(1, 1), m_raw(2, 2), m_raw(1, 2), m_raw(0, 2), m_raw(0, 1), n_raw,
      d_raw;
  fit.coefficients = coef / coef.head<6>().norm();

  fit.center = c0 + s0 * b_n;
  const double to_shape = 1.0 / (s0 * s0 * r2_n);
  fit.shape = m_n * to_shape;
  fit.shape = (0.5 * (fit.shape + fit.shape.transpose())).eval();
  const Vec3 shape_eig = m_eig * to_shape;  // same eigenvectors as m_n
  const Mat3& vecs = m_es.eigenvectors();
  fit.a_inv = fit.target * vecs * shape_eig.cwiseSqrt().asDiagonal() * vecs.transpose();
  fit.a_inv = (0.5 * (fit.a_inv + fit.a_inv.transpose())).eval();
  // Radii ascending = shape eigenvalues descending.
  for (int k = 0; k < 3; ++k) {
    fit.radii(k) = 1.0 / std::sqrt(shape_eig(2 - k));
    fit.axes.col(k) = vecs.col(2 - k);
  }
  if (!fit.a_inv.allFinite() || !fit.center.allFinite())
    return make_error(ErrorCode::degenerate,
                      std::string(kFn) + "the fitted ellipsoid is not finite");
  fit.calibration.S = fit.a_inv;
  fit.calibration.b = fit.center;
  return {};
}

/// Quality, coverage, uncertainty and the warnings of a fitted ellipsoid;
/// fails when the points do not lie on an ellipsoid at all.
Status assess(const std::vector<Vec3>& used, const EllipsoidFitOptions& opt, const Quadric& q,
              EllipsoidFit& fit) {
  // ---- quality, coverage, warnings ------------------------------------------------
  fit.quality = compute_quality(used, fit.calibration, fit.target, fit.mean_magnitude);
  std::vector<Vec3> calibrated;
  calibrated.reserve(used.size());
  for (const Vec3& p : used) calibrated.push_back(fit.calibration.apply(p));
  fit.coverage = sphere_coverage(calibrated);
  fit.poor_coverage = fit.coverage.cell_fraction < opt.min_cell_fraction ||
                      fit.coverage.scatter_ratio < opt.min_scatter_ratio;
  if (fit.poor_coverage)
    fit.warnings.push_back(
        "poor coverage of the sphere: the calibrated directions visit " +
        std::to_string(fit.coverage.cells_hit) + " of " + std::to_string(fit.coverage.cells_total) +
        " equal-area cells (" + pct(fit.coverage.cell_fraction) + ", minimum " +
        pct(opt.min_cell_fraction) + ") and their scatter eigenvalue ratio is " +
        detail::fmt_num(fit.coverage.scatter_ratio, 3) + " (minimum " +
        detail::fmt_num(opt.min_scatter_ratio, 3) +
        "); the ellipsoid is poorly determined, turn the sensor in all directions");
  if (fit.determinacy < opt.min_determinacy)
    fit.warnings.push_back(
        "the points poorly determine the ellipsoid: they lie nearly on a second, different quadric "
        "as well (determinacy " +
        detail::fmt_num(fit.determinacy, 3) + ", minimum " +
        detail::fmt_num(opt.min_determinacy, 3) +
        "; a cap, a band or a few rings of directions); turn the sensor in all directions");

  // The unconstrained least-squares quadric (smallest eigenvalue of the reduced
  // matrix): what the points say without the ellipsoid-specific constraint.
  const double rms_rel = fit.quality.rms_after / fit.target;
  {
    const Mat3 m_u = quadratic_matrix(q.unconstrained);
    Vec3 e_u = Eigen::SelfAdjointEigenSolver<Mat3>(m_u, Eigen::EigenvaluesOnly).eigenvalues();
    if (e_u.sum() < 0.0) e_u = (-e_u).reverse().eval();
    const double scale = e_u.cwiseAbs().maxCoeff();
    const double zero = kZeroEigRel * scale;
    if (!(e_u(0) > zero)) {
      const std::string kind =
          e_u(0) < -zero ? "a hyperboloid"
                         : "a degenerate quadric (paraboloid, cylinder or pair of planes)";
      const std::string eig = detail::fmt_vec(e_u / scale, 3);
      if (rms_rel > opt.not_ellipsoid_rms)
        return make_error(
            ErrorCode::degenerate,
            std::string(kFn) +
                "the points do not lie on an ellipsoid: the best-fitting quadric is " + kind +
                " (eigenvalues of its quadratic part " + eig +
                "), and the best ellipsoid leaves an RMS residual of " + pct(rms_rel) +
                " of the target magnitude (limit " + pct(opt.not_ellipsoid_rms) + ")");
      fit.warnings.push_back(
          "the unconstrained least-squares quadric of the points is not an ellipsoid but " + kind +
          " (eigenvalues of its quadratic part " + eig +
          "): the points alone do not determine an ellipsoid, the result rests on the "
          "ellipsoid-specific constraint; check the coverage and the noise");
    } else {
      const double i_u = e_u.sum();
      const double j_u = e_u(0) * e_u(1) + e_u(1) * e_u(2) + e_u(0) * e_u(2);
      if (4.0 * j_u - i_u * i_u <= 0.0)
        fit.warnings.push_back(
            "the points lie closer to an ellipsoid outside the ellipsoid-specific constraint "
            "4J - I^2 > 0 (semi-axis ratios " +
            detail::fmt_vec((e_u.cwiseInverse() * e_u(2)).cwiseSqrt().reverse().eval(), 3) +
            ", e.g. an oblate shape flatter than 2:1): the fit cannot represent it and is biased "
            "towards a rounder shape");
    }
  }
  if (rms_rel > kPoorFitRel)
    fit.warnings.push_back("the points fit an ellipsoid poorly: RMS residual " + pct(rms_rel) +
                           " of the target magnitude " + detail::fmt_num(fit.target));
  if (!fit.rejected.empty() && fit.center.norm() > kRejectCentreRel * fit.radii(0))
    fit.warnings.push_back(
        "outliers were rejected by their raw magnitude |h|, but the fitted centre " +
        detail::fmt_vec(fit.center, 4) + " is " +
        detail::fmt_num(fit.center.norm() / fit.radii(0), 3) +
        " smallest radii from the origin: |h| does not measure the distance from the ellipsoid; "
        "consider fitting without rejection");
  fit.has_uncertainty =
      ellipsoid_uncertainty(used, fit.a_inv, fit.center, fit.target, fit.uncertainty);
  if (!fit.has_uncertainty) {
    fit.uncertainty = EllipsoidUncertainty{};
    fit.warnings.push_back(
        "the parameter uncertainties are not available: the linearised fit is singular "
        "(the points do not determine all 9 parameters)");
  }
  for (const std::string& w : fit.quality.warnings) fit.warnings.push_back(w);
  return {};
}

}  // namespace

SphereCoverage sphere_coverage(const std::vector<Vec3>& vectors) {
  SphereCoverage cov;
  std::vector<bool> hit(static_cast<std::size_t>(kCoverageBands * kCoverageSectors), false);
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& v : vectors) {
    if (!v.allFinite()) continue;
    const double len = v.norm();
    if (!(len > 0.0)) continue;
    const Vec3 u = v / len;
    ++cov.directions;
    scatter += u * u.transpose();
    const int band = std::clamp(static_cast<int>(std::floor((u.z() + 1.0) * 0.5 * kCoverageBands)),
                                0, kCoverageBands - 1);
    const int sector = std::clamp(static_cast<int>(std::floor((std::atan2(u.y(), u.x()) + kPi) /
                                                              (2.0 * kPi) * kCoverageSectors)),
                                  0, kCoverageSectors - 1);
    hit[static_cast<std::size_t>(band * kCoverageSectors + sector)] = true;
  }
  if (cov.directions == 0) return cov;
  cov.cells_hit = static_cast<std::size_t>(std::count(hit.begin(), hit.end(), true));
  cov.cell_fraction = static_cast<double>(cov.cells_hit) / static_cast<double>(cov.cells_total);
  scatter /= static_cast<double>(cov.directions);
  Eigen::SelfAdjointEigenSolver<Mat3> es(scatter, Eigen::EigenvaluesOnly);
  cov.scatter_eigenvalues = es.eigenvalues().cwiseMax(0.0);
  const double top = cov.scatter_eigenvalues(2);
  cov.scatter_ratio = top > 0.0 ? cov.scatter_eigenvalues(0) / top : 0.0;
  return cov;
}

Result<EllipsoidFit> fit_ellipsoid(const std::vector<Vec3>& points,
                                   const EllipsoidFitOptions& opt) {
  if (auto st = check_input(points, opt); !st) return st.error();
  EllipsoidFit fit;
  auto used = reject_outliers(points, opt, fit);
  if (!used) return used.error();
  auto nz = normalise(*used, opt, fit);
  if (!nz) return nz.error();
  auto rs = reduced_scatter(*used, *nz);
  if (!rs) return rs.error();
  auto q = solve_quadric(*rs, fit);
  if (!q) return q.error();
  if (auto st = ellipsoid_from_quadric(*q, *nz, fit); !st) return st.error();
  if (auto st = assess(*used, opt, *q, fit); !st) return st.error();
  return fit;
}

}  // namespace imucal
