// Ellipsoid-specific fit (Li & Griffiths 2004) and sphere coverage: known
// answers on simulated points, Magneto's outlier rule, invariances, and every
// rejection with its message.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "imucal/ellipsoid.hpp"
#include "imucal/quality.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using test::contains;

bool any_warning(const EllipsoidFit& f, const std::string& part) {
  for (const auto& w : f.warnings)
    if (contains(w, part)) return true;
  return false;
}

std::string all_warnings(const EllipsoidFit& f) {
  std::string s;
  for (const auto& w : f.warnings) s += "\n  " + w;
  return s;
}

/// A direction uniformly distributed on the unit sphere.
Vec3 random_direction(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 u;
  do u = Vec3(n(rng), n(rng), n(rng));
  while (u.norm() < 1e-3);
  return u.normalized();
}

/// A random symmetric positive definite matrix with eigenvalues in [lo, hi].
Mat3 random_spd(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  const Mat3 r = test::random_rotation(rng);
  return r * Vec3(u(rng), u(rng), u(rng)).asDiagonal() * r.transpose();
}

/// Raw readings of a sensor with calibration (s, b) in a field of magnitude
/// `target` turned in random directions: raw = s^-1 * target * u + b + noise.
std::vector<Vec3> simulate(std::mt19937& rng, const Mat3& s, const Vec3& b, double target,
                           std::size_t n, double noise = 0.0) {
  std::normal_distribution<double> e(0.0, noise > 0.0 ? noise : 1.0);
  const Mat3 s_inv = s.inverse();
  std::vector<Vec3> pts;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 h = s_inv * (target * random_direction(rng)) + b;
    if (noise > 0.0) h += Vec3(e(rng), e(rng), e(rng));
    pts.push_back(h);
  }
  return pts;
}

/// Value of the quadric (a, b, c, f, g, h, p, q, r, d) at x.
double quadric(const Eigen::Matrix<double, 10, 1>& v, const Vec3& x) {
  return v(0) * x.x() * x.x() + v(1) * x.y() * x.y() + v(2) * x.z() * x.z() +
         2 * v(3) * x.y() * x.z() + 2 * v(4) * x.x() * x.z() + 2 * v(5) * x.x() * x.y() +
         2 * v(6) * x.x() + 2 * v(7) * x.y() + 2 * v(8) * x.z() + v(9);
}

/// The 24 points with coordinates a permutation of (+-6, +-8, 0): all exactly
/// of norm 10 (so the spread of |h| is exactly zero).
std::vector<Vec3> norm10_points() {
  std::vector<Vec3> pts;
  const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perm)
    for (int sa : {-1, 1})
      for (int sb : {-1, 1}) {
        Vec3 v = Vec3::Zero();
        v(p[0]) = 6.0 * sa;
        v(p[1]) = 8.0 * sb;
        pts.push_back(v);
      }
  return pts;
}

}  // namespace

// ---- sphere_coverage -------------------------------------------------------------

TEST(SphereCoverage, DirectionsOverTheWholeSphereVisitEveryCell) {
  std::mt19937 rng(11);
  std::vector<Vec3> v;
  for (int i = 0; i < 5000; ++i) v.push_back(3.0 * random_direction(rng));
  const SphereCoverage c = sphere_coverage(v);
  EXPECT_EQ(c.directions, 5000u);
  EXPECT_EQ(c.cells_total, 105u);
  EXPECT_EQ(c.cells_hit, 105u);
  EXPECT_DOUBLE_EQ(c.cell_fraction, 1.0);
  EXPECT_NEAR(c.scatter_eigenvalues.sum(), 1.0, 1e-12);
  EXPECT_GT(c.scatter_ratio, 0.9);
  EXPECT_LE(c.scatter_eigenvalues(0), c.scatter_eigenvalues(2));
}

TEST(SphereCoverage, EquatorRingVisitsOneBandAndIsFlat) {
  std::vector<Vec3> v;
  for (int i = 0; i < 360; ++i) {
    const double a = i * kRadPerDeg;
    v.push_back(5.0 * Vec3(std::cos(a), std::sin(a), 0.0));
  }
  const SphereCoverage c = sphere_coverage(v);
  EXPECT_EQ(c.cells_hit, static_cast<std::size_t>(kCoverageSectors));  // the middle band only
  EXPECT_NEAR(c.scatter_eigenvalues(0), 0.0, 1e-15);
  EXPECT_NEAR(c.scatter_eigenvalues(1), 0.5, 1e-12);
  EXPECT_NEAR(c.scatter_eigenvalues(2), 0.5, 1e-12);
  EXPECT_NEAR(c.scatter_ratio, 0.0, 1e-14);
}

TEST(SphereCoverage, SkipsZeroAndNonFiniteVectors) {
  const SphereCoverage c =
      sphere_coverage({Vec3::Zero(), Vec3(kNaN, 0, 0), Vec3(kInf, 1, 1), Vec3(0, 0, 2)});
  EXPECT_EQ(c.directions, 1u);
  EXPECT_EQ(c.cells_hit, 1u);
  EXPECT_NEAR(c.scatter_eigenvalues(2), 1.0, 1e-15);
  const SphereCoverage none = sphere_coverage({});
  EXPECT_EQ(none.directions, 0u);
  EXPECT_EQ(none.cells_hit, 0u);
  EXPECT_EQ(none.cell_fraction, 0.0);
}

// ---- known answers ---------------------------------------------------------------

TEST(EllipsoidFit, ExactRecoveryOfRandomEllipsoidsWithoutNoise) {
  for (unsigned seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    const double target = 40.0 + 10.0 * seed;
    const Mat3 s = random_spd(rng, 0.75, 1.4);  // axis ratio below 2
    std::uniform_real_distribution<double> ub(-0.6, 0.6);
    const Vec3 b = target * Vec3(ub(rng), ub(rng), ub(rng));
    const std::vector<Vec3> pts = simulate(rng, s, b, target, 200);

    EllipsoidFitOptions o;
    o.target = target;
    auto fit = fit_ellipsoid(pts, o);
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    EXPECT_EIGEN_NEAR(fit->a_inv, s, 1e-10);
    EXPECT_EIGEN_NEAR(fit->center, b, 1e-9 * target);
    EXPECT_EIGEN_NEAR(fit->calibration.S, fit->a_inv, 0.0);
    EXPECT_EIGEN_NEAR(fit->calibration.b, fit->center, 0.0);
    EXPECT_EIGEN_NEAR(fit->a_inv, fit->a_inv.transpose(), 0.0);
    EXPECT_DOUBLE_EQ(fit->target, target);
    EXPECT_EQ(fit->used, 200u);
    EXPECT_TRUE(fit->rejected.empty());
    EXPECT_LT(fit->quality.rms_after, 1e-10 * target);
    EXPECT_EQ(fit->quality.count, 200u);
    EXPECT_FALSE(fit->poor_coverage);
    EXPECT_TRUE(fit->warnings.empty()) << all_warnings(*fit);

    // Radii: target / eigenvalues of s, ascending; axes are its eigenvectors.
    Eigen::SelfAdjointEigenSolver<Mat3> es(s);
    const Vec3 radii = (target * es.eigenvalues().cwiseInverse()).reverse();
    EXPECT_EIGEN_NEAR(fit->radii, radii, 1e-9 * target);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(std::abs(fit->axes.col(k).dot(es.eigenvectors().col(2 - k))), 1.0, 1e-9);
    // shape = s^T s / target^2, A^-1 = target * shape^(1/2).
    EXPECT_EIGEN_NEAR(fit->shape, s.transpose() * s / (target * target), 1e-10 / (target * target));
    // The quadric: unit quadratic part with positive trace, zero at every point.
    EXPECT_NEAR(fit->coefficients.head<6>().norm(), 1.0, 1e-14);
    EXPECT_GT(fit->coefficients(0) + fit->coefficients(1) + fit->coefficients(2), 0.0);
    for (const Vec3& p : pts) {
      // Relative to the size of the terms that cancel (x^2 and d).
      const double scale = p.squaredNorm() + std::abs(fit->coefficients(9));
      EXPECT_NEAR(quadric(fit->coefficients, p), 0.0, 1e-10 * scale);
      EXPECT_NEAR((p - fit->center).dot(fit->shape * (p - fit->center)), 1.0, 1e-11);
    }
    // Constraint margin in (0, 1/3]; the points determine the quadric well.
    EXPECT_GT(fit->constraint_margin, 0.0);
    EXPECT_LE(fit->constraint_margin, 1.0 / 3.0 + 1e-12);
    EXPECT_GT(fit->determinacy, 0.05);
  }
}

TEST(EllipsoidFit, NonSymmetricTrueMatrixIsRecoveredAsItsSymmetricFactor) {
  // The ellipsoid only fixes S^T S: a rotation R in S = R P is not observable,
  // and the fit returns the symmetric factor P = (S^T S)^(1/2).
  std::mt19937 rng(21);
  const Mat3 p = random_spd(rng, 0.8, 1.25);
  const Mat3 r = test::random_rotation(rng);
  const Mat3 s = r * p;
  const Vec3 b(3.0, -1.0, 2.0);
  const std::vector<Vec3> pts = simulate(rng, s, b, 9.81, 150);
  EllipsoidFitOptions o;
  o.target = 9.81;
  auto fit = fit_ellipsoid(pts, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_EIGEN_NEAR(fit->a_inv, p, 1e-10);
  EXPECT_EIGEN_NEAR(fit->a_inv * fit->a_inv, s.transpose() * s, 1e-10);
  EXPECT_EIGEN_NEAR(fit->center, b, 1e-10);
}

TEST(EllipsoidFit, NoisyPointsAreRecoveredWithinTolerance) {
  for (unsigned seed = 31; seed <= 35; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    const double target = 1000.0, noise = 0.01 * target;  // 1 % noise per axis
    const Mat3 s = random_spd(rng, 0.8, 1.25);
    const Vec3 b(120.0, -340.0, 75.0);
    const std::vector<Vec3> pts = simulate(rng, s, b, target, 1000, noise);
    EllipsoidFitOptions o;
    o.target = target;
    auto fit = fit_ellipsoid(pts, o);
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    // Standard errors are about noise / sqrt(N) = 0.03 % of the target.
    EXPECT_EIGEN_NEAR(fit->center, b, 0.003 * target);
    EXPECT_EIGEN_NEAR(fit->a_inv, s, 0.005);
    // Residuals: |noise| projected on the radius, RMS about `noise` in
    // calibrated units (s is close to identity).
    EXPECT_NEAR(fit->quality.rms_after, noise, 0.25 * noise);
    EXPECT_LT(fit->quality.rms_after, fit->quality.rms_before);
    EXPECT_TRUE(fit->warnings.empty()) << all_warnings(*fit);
  }
}

TEST(EllipsoidFit, ProlateEllipsoidOfRatio3IsRecoveredExactly) {
  // 4J - I^2 = 4t - t^2 > 0 for eigenvalues (1, 1, t), 0 < t < 4: prolate
  // spheroids of any ratio satisfy the constraint.
  std::mt19937 rng(41);
  const Mat3 rot = test::random_rotation(rng);
  const Mat3 s = rot * Vec3(1.0, 1.0, 1.0 / 3.0).asDiagonal() * rot.transpose();
  const std::vector<Vec3> pts = simulate(rng, s, Vec3(1, 2, 3), 1.0, 300);
  EllipsoidFitOptions o;
  o.target = 1.0;
  auto fit = fit_ellipsoid(pts, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_EIGEN_NEAR(fit->a_inv, s, 1e-9);
  EXPECT_EIGEN_NEAR(fit->radii, Vec3(1, 1, 3), 1e-9);
  const double t = 1.0 / 9.0;  // shape eigenvalues (1, 1, t) up to scale
  EXPECT_NEAR(fit->constraint_margin, (4 * t - t * t) / ((2 + t) * (2 + t)), 1e-9);
  EXPECT_TRUE(fit->warnings.empty()) << all_warnings(*fit);
}

TEST(EllipsoidFit, OblateEllipsoidBeyondTheConstraintIsBiasedAndWarned) {
  // Eigenvalues (1, 1, 4.84) of the shape: 4t - t^2 < 0, outside the
  // constraint. The fit is an ellipsoid, but not the true one.
  std::mt19937 rng(42);
  const Mat3 s = Vec3(1.0, 1.0, 2.2).asDiagonal();
  const std::vector<Vec3> pts = simulate(rng, s, Vec3::Zero(), 1.0, 400);
  EllipsoidFitOptions o;
  o.target = 1.0;
  auto fit = fit_ellipsoid(pts, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_GT((fit->a_inv - s).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_TRUE(any_warning(*fit, "outside the ellipsoid-specific constraint")) << all_warnings(*fit);
  EXPECT_TRUE(any_warning(*fit, "(1, 2.2, 2.2)")) << all_warnings(*fit);
}

TEST(EllipsoidFit, InvariantUnderTranslationAndScaling) {
  std::mt19937 rng(51);
  const Mat3 s = random_spd(rng, 0.8, 1.25);
  const std::vector<Vec3> pts = simulate(rng, s, Vec3(0.1, 0.2, -0.1), 1.0, 300, 0.02);
  EllipsoidFitOptions o;
  o.target = 1.0;
  auto base = fit_ellipsoid(pts, o);
  ASSERT_TRUE(base.ok()) << base.error().message;

  const double k = 2500.0;
  const Vec3 t(-4e4, 1e4, 3e4);
  std::vector<Vec3> moved;
  for (const Vec3& p : pts) moved.push_back(k * p + t);
  auto fit = fit_ellipsoid(moved, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_EIGEN_NEAR(fit->center, k * base->center + t, 1e-9 * k);
  EXPECT_EIGEN_NEAR(fit->a_inv * k, base->a_inv, 1e-10);
  EXPECT_EIGEN_NEAR(fit->radii / k, base->radii, 1e-10);
  EXPECT_NEAR(fit->constraint_margin, base->constraint_margin, 1e-10);
  EXPECT_NEAR(fit->determinacy, base->determinacy, 1e-9);
  EXPECT_NEAR(fit->quality.rms_after, base->quality.rms_after, 1e-10);
}

TEST(EllipsoidFit, OrderOfThePointsDoesNotMatter) {
  std::mt19937 rng(52);
  std::vector<Vec3> pts = simulate(rng, random_spd(rng, 0.8, 1.2), Vec3(5, 6, 7), 30.0, 120, 0.3);
  auto a = fit_ellipsoid(pts);
  std::reverse(pts.begin(), pts.end());
  auto b = fit_ellipsoid(pts);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EIGEN_NEAR(a->a_inv, b->a_inv, 1e-12);
  EXPECT_EIGEN_NEAR(a->center, b->center, 1e-10);
}

// ---- target and options ----------------------------------------------------------

TEST(EllipsoidFit, DefaultTargetIsTheMeanMagnitudeOfAllPoints) {
  std::mt19937 rng(61);
  std::vector<Vec3> pts =
      simulate(rng, random_spd(rng, 0.9, 1.1), Vec3(0.5, -0.3, 0.2), 20.0, 200, 0.2);
  pts[17] = Vec3(60, 0, 0);  // an outlier that is rejected but counts in the mean
  double mean = 0.0;
  for (const Vec3& p : pts) mean += p.norm();
  mean /= static_cast<double>(pts.size());

  auto fit = fit_ellipsoid(pts, EllipsoidFitOptions::magneto());
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_NEAR(fit->mean_magnitude, mean, 1e-12 * mean);
  EXPECT_DOUBLE_EQ(fit->target, fit->mean_magnitude);
  ASSERT_FALSE(fit->rejected.empty());
  EXPECT_EQ(fit->rejected.front(), 17u);
  // Calibrated points have magnitude close to the target.
  EXPECT_LT(fit->quality.rms_after, 0.05 * fit->target);

  // An explicit target scales A^-1 and leaves the centre alone.
  EllipsoidFitOptions o = EllipsoidFitOptions::magneto();
  o.target = 3.0 * fit->target;
  auto scaled = fit_ellipsoid(pts, o);
  ASSERT_TRUE(scaled.ok());
  EXPECT_EIGEN_NEAR(scaled->a_inv, 3.0 * fit->a_inv, 1e-12);
  EXPECT_EIGEN_NEAR(scaled->center, fit->center, 1e-12);
  EXPECT_EQ(scaled->rejected, fit->rejected);
}

TEST(EllipsoidFit, PresetsOfMagnetoAndCalibrate3) {
  const EllipsoidFitOptions m = EllipsoidFitOptions::magneto();
  EXPECT_FALSE(m.target.has_value());
  EXPECT_EQ(m.reject_sigma, 2.0);
  EXPECT_EQ(EllipsoidFitOptions::magneto(3.0).reject_sigma, 3.0);
  const EllipsoidFitOptions c = EllipsoidFitOptions::calibrate3();
  ASSERT_TRUE(c.target.has_value());
  EXPECT_EQ(*c.target, 1000.0);
  EXPECT_EQ(c.reject_sigma, 0.0);
  const EllipsoidFitOptions d;
  EXPECT_FALSE(d.target.has_value());
  EXPECT_EQ(d.reject_sigma, 0.0);
}

// ---- Magneto's outlier rejection -------------------------------------------------

TEST(EllipsoidFit, OutlierRejectionFollowsMagnetosRule) {
  // |h| statistics over all points with the population sigma; point i is kept
  // when | |h_i| - mean | / sigma < k.
  std::mt19937 rng(71);
  std::vector<Vec3> pts = simulate(rng, Mat3::Identity(), Vec3::Zero(), 10.0, 100, 0.3);
  pts[5] *= 1.35;
  pts[50] *= 0.7;
  pts[99] *= 1.2;
  for (double k : {1.0, 1.5, 2.0, 3.0}) {
    SCOPED_TRACE("k = " + std::to_string(k));
    double m = 0.0, ss = 0.0;
    for (const Vec3& p : pts) m += p.norm();
    m /= 100.0;
    for (const Vec3& p : pts) ss += (p.norm() - m) * (p.norm() - m);
    const double sigma = std::sqrt(ss / 100.0);
    std::vector<std::size_t> expected;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (!(std::abs(pts[i].norm() - m) / sigma < k)) expected.push_back(i);

    auto fit = fit_ellipsoid(pts, EllipsoidFitOptions::magneto(k));
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    EXPECT_NEAR(fit->sigma_magnitude, sigma, 1e-12);
    EXPECT_EQ(fit->rejected, expected);
    EXPECT_EQ(fit->used, pts.size() - expected.size());
    EXPECT_EQ(fit->quality.count, fit->used);
  }
  auto k2 = fit_ellipsoid(pts, EllipsoidFitOptions::magneto(2.0));
  ASSERT_TRUE(k2.ok());
  EXPECT_EQ(k2->rejected, (std::vector<std::size_t>{5, 50, 99}));
  auto none = fit_ellipsoid(pts);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->rejected.empty());
  EXPECT_EQ(none->used, 100u);
}

TEST(EllipsoidFit, NothingIsRejectedWhenAllMagnitudesAreEqual) {
  const std::vector<Vec3> pts = norm10_points();
  auto fit = fit_ellipsoid(pts, EllipsoidFitOptions::magneto(2.0));
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_EQ(fit->sigma_magnitude, 0.0);
  EXPECT_TRUE(fit->rejected.empty());
  EXPECT_EQ(fit->used, 24u);
  EXPECT_DOUBLE_EQ(fit->target, 10.0);
  EXPECT_EIGEN_NEAR(fit->a_inv, Mat3::Identity(), 1e-12);
  EXPECT_EIGEN_NEAR(fit->center, Vec3::Zero(), 1e-12);
  EXPECT_TRUE(any_warning(*fit, "input already calibrated")) << all_warnings(*fit);
}

TEST(EllipsoidFit, RejectionFarFromTheOriginIsWarned) {
  std::mt19937 rng(72);
  std::vector<Vec3> pts = simulate(rng, Mat3::Identity(), Vec3(15, 0, 0), 10.0, 200, 0.1);
  auto fit = fit_ellipsoid(pts, EllipsoidFitOptions::magneto(2.0));
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  ASSERT_FALSE(fit->rejected.empty());  // |h| ranges from 5 to 25: the 2-sigma test bites
  EXPECT_TRUE(any_warning(*fit, "rejected by their raw magnitude")) << all_warnings(*fit);
  auto plain = fit_ellipsoid(pts);
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(any_warning(*plain, "rejected by their raw magnitude"));
  EXPECT_EIGEN_NEAR(plain->center, Vec3(15, 0, 0), 0.05);
}

TEST(EllipsoidFit, RejectionThatLeavesTooFewPointsFails) {
  std::vector<Vec3> pts = norm10_points();
  pts.resize(11);                                                   // 11 points of norm 10 ...
  for (int i = 0; i < 3; ++i) pts.push_back(Vec3(0, 0, 30.0 + i));  // ... and 3 far ones
  auto fit = fit_ellipsoid(pts, EllipsoidFitOptions::magneto(0.5));
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(fit.error().message, "remain after rejecting")) << fit.error().message;
  EXPECT_TRUE(contains(fit.error().message, "of 14 points")) << fit.error().message;
}

// ---- quality and coverage --------------------------------------------------------

TEST(EllipsoidFit, QualityIsComputeQualityOfThePointsUsed) {
  std::mt19937 rng(81);
  std::vector<Vec3> pts = simulate(rng, random_spd(rng, 0.9, 1.1), Vec3(1, 1, 1), 50.0, 150, 0.5);
  pts[3] = Vec3(200, 0, 0);
  auto fit = fit_ellipsoid(pts, EllipsoidFitOptions::magneto());
  ASSERT_TRUE(fit.ok());
  std::vector<Vec3> used;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (std::find(fit->rejected.begin(), fit->rejected.end(), i) == fit->rejected.end())
      used.push_back(pts[i]);
  const CalibrationQuality q =
      compute_quality(used, fit->calibration, fit->target, fit->mean_magnitude);
  EXPECT_EQ(fit->quality.count, q.count);
  EXPECT_DOUBLE_EQ(fit->quality.rms_after, q.rms_after);
  EXPECT_DOUBLE_EQ(fit->quality.rms_before, q.rms_before);
  EXPECT_DOUBLE_EQ(fit->quality.max_abs_after, q.max_abs_after);
  EXPECT_EQ(fit->quality.residuals_after, q.residuals_after);
}

TEST(EllipsoidFit, CapOfDirectionsWarnsAboutCoverage) {
  std::mt19937 rng(91);
  std::normal_distribution<double> e(0.0, 0.001);
  std::vector<Vec3> pts;
  while (pts.size() < 300) {
    const Vec3 u = random_direction(rng);
    if (u.z() > 0.7) pts.push_back(u + Vec3(e(rng), e(rng), e(rng)));
  }
  auto fit = fit_ellipsoid(pts);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_TRUE(fit->poor_coverage);
  EXPECT_LT(fit->coverage.cell_fraction, 0.3);
  EXPECT_LT(fit->determinacy, 0.01);
  EXPECT_TRUE(any_warning(*fit, "poor coverage of the sphere")) << all_warnings(*fit);
  EXPECT_TRUE(any_warning(*fit, "poorly determine the ellipsoid")) << all_warnings(*fit);
}

TEST(EllipsoidFit, BandAroundTheEquatorWarnsAboutCoverage) {
  std::mt19937 rng(92);
  std::normal_distribution<double> e(0.0, 0.01);
  std::vector<Vec3> pts;
  while (pts.size() < 300) {
    const Vec3 u = random_direction(rng);
    if (std::abs(u.z()) < 0.3) pts.push_back(u + Vec3(e(rng), e(rng), e(rng)));
  }
  auto fit = fit_ellipsoid(pts);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_TRUE(fit->poor_coverage);
  EXPECT_LT(fit->coverage.scatter_ratio, 0.25);
  EXPECT_TRUE(any_warning(*fit, "scatter eigenvalue ratio")) << all_warnings(*fit);
}

TEST(EllipsoidFit, ThreeOrthogonalRingsDetermineTheEllipsoid) {
  // Turning the sensor once about each axis: the directions cover only three
  // great circles, but no other quadric passes through all of them.
  std::mt19937 rng(93);
  const Mat3 s = random_spd(rng, 0.85, 1.2);
  const Vec3 b(0.2, -0.1, 0.3);
  const Mat3 s_inv = s.inverse();
  std::vector<Vec3> pts;
  for (int i = 0; i < 300; ++i) {
    const double a = 2.0 * kPi * i / 100.0;
    const Vec3 u = i < 100   ? Vec3(std::cos(a), std::sin(a), 0)
                   : i < 200 ? Vec3(std::cos(a), 0, std::sin(a))
                             : Vec3(0, std::cos(a), std::sin(a));
    pts.push_back(s_inv * u + b);
  }
  EllipsoidFitOptions o;
  o.target = 1.0;
  auto fit = fit_ellipsoid(pts, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_EIGEN_NEAR(fit->a_inv, s, 1e-10);
  EXPECT_EIGEN_NEAR(fit->center, b, 1e-10);
  EXPECT_GT(fit->determinacy, 0.1);
  EXPECT_FALSE(fit->poor_coverage) << all_warnings(*fit);
}

// ---- rejections ------------------------------------------------------------------

TEST(EllipsoidFit, TooFewPoints) {
  std::vector<Vec3> pts = norm10_points();
  pts.resize(9);
  auto fit = fit_ellipsoid(pts);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(fit.error().message, "at least 10 points")) << fit.error().message;
  EXPECT_TRUE(contains(fit.error().message, "got 9")) << fit.error().message;
  auto empty = fit_ellipsoid({});
  ASSERT_FALSE(empty.ok());
  EXPECT_TRUE(contains(empty.error().message, "got 0")) << empty.error().message;
  EXPECT_EQ(empty.error().code, ErrorCode::degenerate);
}

TEST(EllipsoidFit, NonFinitePointIsNamed) {
  std::vector<Vec3> pts = norm10_points();
  pts[7] = Vec3(1.0, kNaN, 0.0);
  auto fit = fit_ellipsoid(pts);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::invalid_argument);
  EXPECT_TRUE(contains(fit.error().message, "point 7 is not finite")) << fit.error().message;
  pts[7] = Vec3(1, 1, 1);
  pts[23] = Vec3(kInf, 0, 0);
  auto fit2 = fit_ellipsoid(pts);
  ASSERT_FALSE(fit2.ok());
  EXPECT_TRUE(contains(fit2.error().message, "point 23 is not finite")) << fit2.error().message;
  EXPECT_EQ(fit2.error().code, ErrorCode::invalid_argument);
}

TEST(EllipsoidFit, BadOptions) {
  const std::vector<Vec3> pts = norm10_points();
  auto expect_invalid = [&](const EllipsoidFitOptions& o, const std::string& part) {
    auto fit = fit_ellipsoid(pts, o);
    ASSERT_FALSE(fit.ok()) << part;
    EXPECT_EQ(fit.error().code, ErrorCode::invalid_argument);
    EXPECT_TRUE(contains(fit.error().message, part)) << fit.error().message;
  };
  EllipsoidFitOptions o;
  o.target = -1.0;
  expect_invalid(o, "target magnitude must be finite and positive");
  o.target = 0.0;
  expect_invalid(o, "target magnitude must be finite and positive");
  o.target = kNaN;
  expect_invalid(o, "target magnitude must be finite and positive");
  o = {};
  o.reject_sigma = -2.0;
  expect_invalid(o, "reject_sigma must be finite and >= 0");
  o.reject_sigma = kNaN;
  expect_invalid(o, "reject_sigma must be finite and >= 0");
  o = {};
  o.coplanar_tolerance = -1.0;
  expect_invalid(o, "coplanar_tolerance");
  o = {};
  o.min_cell_fraction = kNaN;
  expect_invalid(o, "thresholds must be finite");
  o = {};
  o.not_ellipsoid_rms = 0.0;
  expect_invalid(o, "not_ellipsoid_rms must be positive");
}

TEST(EllipsoidFit, CoincidentCollinearAndCoplanarPoints) {
  auto expect_degenerate = [](const std::vector<Vec3>& pts, const std::string& part) {
    auto fit = fit_ellipsoid(pts);
    ASSERT_FALSE(fit.ok()) << part;
    EXPECT_EQ(fit.error().code, ErrorCode::degenerate);
    EXPECT_TRUE(contains(fit.error().message, part)) << fit.error().message;
  };
  expect_degenerate(std::vector<Vec3>(20, Vec3(1, 2, 3)), "all 20 points coincide");

  std::vector<Vec3> line, ring, thin;
  std::mt19937 rng(101);
  std::normal_distribution<double> e(0.0, 1.0);
  const Mat3 r = test::random_rotation(rng);
  for (int i = 0; i < 50; ++i) {
    const double a = 2.0 * kPi * i / 50.0;
    line.push_back(Vec3(1, 2, 3) + i * Vec3(0.3, -0.1, 0.2));
    // A tilted ellipse: the sensor turned about one axis only.
    ring.push_back(r * Vec3(3 * std::cos(a), 2 * std::sin(a), 0.0) + Vec3(5, 5, 5));
    thin.push_back(r * Vec3(3 * std::cos(a), 2 * std::sin(a), 1e-5 * e(rng)) + Vec3(5, 5, 5));
  }
  expect_degenerate(line, "nearly collinear");
  expect_degenerate(ring, "nearly coplanar");
  expect_degenerate(thin, "nearly coplanar");
  // With the tolerance off, the exactly planar ring still fails (the linear
  // part of the quadric is not determined); the thin one is fitted.
  EllipsoidFitOptions o;
  o.coplanar_tolerance = 0.0;
  auto exact = fit_ellipsoid(ring, o);
  ASSERT_FALSE(exact.ok());
  EXPECT_EQ(exact.error().code, ErrorCode::degenerate);
}

TEST(EllipsoidFit, TwoExactRingsDoNotDetermineTheEllipsoid) {
  // Turns about two axes only: the points lie on the sphere and on the pair of
  // planes y z = 0, so a whole family of quadrics passes through them.
  std::vector<Vec3> pts;
  for (int i = 0; i < 100; ++i) {
    const double a = 2.0 * kPi * i / 50.0 + 0.01;
    pts.push_back(i % 2 ? Vec3(std::cos(a), std::sin(a), 0) : Vec3(std::cos(a), 0, std::sin(a)));
  }
  auto fit = fit_ellipsoid(pts);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(fit.error().message, "2 independent quadrics")) << fit.error().message;

  // With noise the family is broken, but the warning says the fit is weak.
  std::mt19937 rng(102);
  std::normal_distribution<double> e(0.0, 0.01);
  for (Vec3& p : pts) p += Vec3(e(rng), e(rng), e(rng));
  auto noisy = fit_ellipsoid(pts);
  ASSERT_TRUE(noisy.ok()) << noisy.error().message;
  EXPECT_LT(noisy->determinacy, 0.01);
  EXPECT_TRUE(any_warning(*noisy, "poorly determine the ellipsoid")) << all_warnings(*noisy);
}

TEST(EllipsoidFit, PointsOnAHyperboloidAreNotAnEllipsoid) {
  // x^2 + y^2 - z^2 = 1 (hyperboloid of one sheet).
  std::mt19937 rng(111);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 300; ++i) {
    const double a = kPi * u(rng), z = 2.0 * u(rng), r = std::sqrt(1 + z * z);
    pts.push_back(Vec3(r * std::cos(a), r * std::sin(a), z));
  }
  auto fit = fit_ellipsoid(pts);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(fit.error().message, "do not lie on an ellipsoid")) << fit.error().message;
  EXPECT_TRUE(contains(fit.error().message, "a hyperboloid")) << fit.error().message;

  // The error can be turned off: the best ellipsoid comes with warnings.
  EllipsoidFitOptions o;
  o.not_ellipsoid_rms = kInf;
  auto forced = fit_ellipsoid(pts, o);
  ASSERT_TRUE(forced.ok()) << forced.error().message;
  EXPECT_GT(forced->constraint_margin, 0.0);  // still an ellipsoid
  EXPECT_TRUE(any_warning(*forced, "not an ellipsoid but a hyperboloid")) << all_warnings(*forced);
  EXPECT_TRUE(any_warning(*forced, "fit an ellipsoid poorly")) << all_warnings(*forced);
}

TEST(EllipsoidFit, PointsOnACylinderGiveALongEllipsoidWithWarnings) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 200; ++i) {
    const double a = 2.0 * kPi * i / 40.0 + 0.1 * i;
    pts.push_back(Vec3(std::cos(a), std::sin(a), -2.0 + 4.0 * i / 199.0));
  }
  auto fit = fit_ellipsoid(pts);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_GT(fit->radii(2), 10.0 * fit->radii(1));
  EXPECT_TRUE(any_warning(*fit, "not an ellipsoid but a degenerate quadric")) << all_warnings(*fit);
  EXPECT_TRUE(any_warning(*fit, "poor coverage")) << all_warnings(*fit);
}
