// Six-position accelerometer calibration: known answers (closed form and
// least squares), uncertainty propagation checked against finite differences,
// rejections, warnings, and the procedure on simulated recordings.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <random>

#include "imucal/pose_monitor.hpp"
#include "imucal/procedure.hpp"
#include "imucal/sim.hpp"
#include "imucal/six_position.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

/// A forward matrix (raw = A f + b) with scale errors and a few degrees of
/// non-symmetric misalignment, in counts per g.
Mat3 some_forward() {
  Mat3 A;
  A << 2051.3, 12.5, -30.1,  //
      -17.9, 1996.4, 41.2,   //
      44.0, -22.6, 2110.8;
  return A;
}

const Vec3 kBias(31.5, -48.25, 17.0);

/// Noise-free pose means m_j = A (g d_j) + b.
std::array<Vec3, 6> means_of(const Mat3& A, const Vec3& b, double g) {
  std::array<Vec3, 6> m;
  for (std::size_t j = 0; j < 6; ++j) m[j] = A * (g * six_position_pose_direction(j)) + b;
  return m;
}

using test::any_contains;
using test::contains;

std::array<BlockStats, 6> blocks_of(const std::array<Vec3, 6>& m, const std::array<Vec3, 6>& u) {
  std::array<BlockStats, 6> p;
  for (std::size_t j = 0; j < 6; ++j) {
    p[j].count = 100;
    p[j].mean = m[j];
    p[j].u_a = u[j];
    p[j].std = 10.0 * u[j];
  }
  return p;
}

}  // namespace

TEST(SixPosition, PoseHelpers) {
  EXPECT_STREQ(six_position_pose_name(0), "+X up");
  EXPECT_STREQ(six_position_pose_name(3), "-Y up");
  EXPECT_STREQ(six_position_pose_name(5), "-Z up");
  EXPECT_STREQ(six_position_pose_name(6), "?");
  EXPECT_EIGEN_NEAR(six_position_pose_direction(1), Vec3(-1, 0, 0), 0.0);
  EXPECT_EIGEN_NEAR(six_position_pose_direction(4), Vec3(0, 0, 1), 0.0);
  EXPECT_EIGEN_NEAR(six_position_pose_direction(9), Vec3::Zero(), 0.0);
  for (std::size_t j = 0; j < 6; ++j) {
    EXPECT_EQ(
        nearest_six_position_pose(2048.0 * six_position_pose_direction(j) + Vec3(300, -200, 100)),
        j);
  }
}

TEST(SixPosition, NearestPoseIsTheSharedCanonicalPoseFunction) {
  // One rule for the whole library (pose_monitor.hpp): largest |component|,
  // ties to the lower axis, -0 counts as +.
  const std::vector<Vec3> cases = {Vec3(1, 1, 1),    Vec3(-1, 1, 0),          Vec3(0, -2, 2),
                                   Vec3(-0.0, 0, 0), Vec3(0.3, -0.31, 0.1),   Vec3(0, 0, -5),
                                   Vec3::Zero(),     Vec3(std::nan(""), 1, 0)};
  for (const Vec3& v : cases)
    EXPECT_EQ(nearest_six_position_pose(v), static_cast<std::size_t>(nearest_canonical_pose(v)))
        << v.transpose();
  EXPECT_EQ(nearest_six_position_pose(Vec3(-1, 1, 0)), 1u);  // tie x/y -> x, sign of x
  EXPECT_EQ(nearest_six_position_pose(Vec3(0, -2, 2)), 3u);  // tie y/z -> y
  EXPECT_EQ(nearest_six_position_pose(Vec3::Zero()), 4u);    // documented: +Z up
}

TEST(SixPosition, ClosedFormRecoversKnownCalibrationExactly) {
  const Mat3 A = some_forward();
  for (double g : {1.0, kStandardGravity_mps2, kImucalFerrarisGravity_mps2}) {
    SCOPED_TRACE(g);
    const Mat3 Ag = A / g;  // counts per calibrated unit
    SixPositionOptions o;
    o.gravity = g;
    o.input_gravity = 2048.0;
    auto r = calibrate_six_position(means_of(Ag, kBias, g), o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const Mat3 S_true = Ag.inverse();
    EXPECT_EIGEN_NEAR(r->calibration.S, S_true, 1e-15 * g);
    EXPECT_EIGEN_NEAR(r->calibration.b, kBias, 1e-10);
    EXPECT_EIGEN_NEAR(r->forward, Ag, 1e-10);
    EXPECT_EIGEN_NEAR(r->bias_per_axis, kBias, 1e-10);
    EXPECT_EIGEN_NEAR(r->bias_mean_of_six, kBias, 1e-10);
    EXPECT_LT(r->midpoint_spread, 1e-10);
    // Ferraris form: K R = S_f, rows of R unit, S = R^-1 K^-1.
    EXPECT_EIGEN_NEAR(Mat3(r->ferraris.k.asDiagonal() * r->ferraris.R), Ag, 1e-10);
    EXPECT_EIGEN_NEAR(r->ferraris.R.rowwise().norm(), Vec3::Ones(), 1e-15);
    EXPECT_EIGEN_NEAR(r->ferraris.k, Ag.rowwise().norm(), 1e-10);
    EXPECT_EIGEN_NEAR(r->ferraris.b, kBias, 1e-10);
    // Calibrated poses are exactly +-g e_axis.
    ASSERT_EQ(r->quality.residuals_after.size(), 6u);
    for (std::size_t j = 0; j < 6; ++j) {
      EXPECT_EIGEN_NEAR(r->calibrated_pose_means[j], Vec3(g * six_position_pose_direction(j)),
                        1e-12 * g);
      EXPECT_NEAR(r->quality.residuals_after[j], 0.0, 1e-12 * g);
      EXPECT_LT(r->pose_error_after_rad[j], 1e-12);
      EXPECT_GT(r->pose_error_before_rad[j], 0.0);  // the sensor is misaligned
      EXPECT_LT(r->pose_error_before_rad[j] * kDegPerRad, 3.0);
    }
    EXPECT_LT(r->pair_error_rad.maxCoeff(), 1e-12);
    EXPECT_TRUE(r->warnings.empty()) << r->warnings.front();
    EXPECT_FALSE(r->has_uncertainty);
    // to_ferraris() of the calibration gives the same form.
    auto f = to_ferraris(r->calibration);
    ASSERT_TRUE(f.ok());
    EXPECT_EIGEN_NEAR(f->R, r->ferraris.R, 1e-14);
    EXPECT_EIGEN_NEAR(f->k, r->ferraris.k, 1e-10);
  }
}

TEST(SixPosition, ClosedFormMatchesImucalSimulationFixtures) {
  // imucal's own tests: readings +-9.81 e_axis scaled per pose pair by (1, 3, 5)
  // give K = diag(1, 3, 5), R = I; a bias (1, 3, 5) added to all poses gives b.
  const double g = kImucalFerrarisGravity_mps2;
  std::array<Vec3, 6> m;
  const Vec3 scale(1, 3, 5);
  for (std::size_t j = 0; j < 6; ++j) m[j] = scale(j / 2) * g * six_position_pose_direction(j);
  SixPositionOptions o;
  o.gravity = g;
  auto r = calibrate_six_position(m, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->ferraris.k, scale, 1e-15);
  EXPECT_EIGEN_NEAR(r->ferraris.R, Mat3::Identity(), 1e-15);
  EXPECT_EIGEN_NEAR(r->ferraris.b, Vec3::Zero(), 0.0);

  for (std::size_t j = 0; j < 6; ++j) m[j] = g * six_position_pose_direction(j) + Vec3(1, 3, 5);
  r = calibrate_six_position(m, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->ferraris.b, Vec3(1, 3, 5), 1e-15);
  EXPECT_EIGEN_NEAR(r->ferraris.k, Vec3::Ones(), 1e-15);
  EXPECT_EIGEN_NEAR(r->ferraris.R, Mat3::Identity(), 1e-15);
  EXPECT_FALSE(any_contains(r->warnings, "already calibrated"));

  // Readings that are already exactly +-9.81 e_axis: compute_quality() says so.
  for (std::size_t j = 0; j < 6; ++j) m[j] = g * six_position_pose_direction(j);
  r = calibrate_six_position(m, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->calibration.S, Mat3::Identity(), 1e-15);
  EXPECT_TRUE(any_contains(r->warnings, "already calibrated"))
      << ::testing::PrintToString(r->warnings);
}

TEST(SixPosition, LeastSquaresRecoversKnownForwardModelExactly) {
  const Mat3 A = some_forward();
  const auto m = means_of(A, kBias, 1.0);
  auto r = calibrate_six_position_least_squares(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->fit.S_f, A, 1e-9);
  EXPECT_EIGEN_NEAR(r->fit.b, kBias, 1e-9);
  EXPECT_EIGEN_NEAR(r->fit.calibration.S, A.inverse(), 1e-15);
  EXPECT_EIGEN_NEAR(r->fit.calibration.b, kBias, 1e-9);
  EXPECT_EQ(r->fit.dof, 2u);
  EXPECT_LT(r->fit.rms_residual.maxCoeff(), 1e-9);
  EXPECT_LT(r->fit.residual_std.maxCoeff(), 1e-9);
  EXPECT_EIGEN_NEAR(Mat3(r->ferraris.k.asDiagonal() * r->ferraris.R), A, 1e-9);
  EXPECT_LT(r->quality.max_abs_after, 1e-12);
  EXPECT_TRUE(r->warnings.empty());
  EXPECT_FALSE(r->fit.has_uncertainty);
}

TEST(SixPosition, GenericForwardFitRecoversModelFromArbitraryOrientations) {
  const Mat3 A = some_forward() / kStandardGravity_mps2;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd;
  std::vector<Vec3> truth, meas;
  for (int n = 0; n < 12; ++n) {
    const Vec3 t = kStandardGravity_mps2 * Vec3(nd(rng), nd(rng), nd(rng)).normalized();
    truth.push_back(t);
    meas.push_back(A * t + kBias);
  }
  auto f = fit_forward_model(truth, meas);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EIGEN_NEAR(f->S_f, A, 1e-10);
  EXPECT_EIGEN_NEAR(f->b, kBias, 1e-10);
  EXPECT_EQ(f->dof, 8u);
  ASSERT_EQ(f->residuals.size(), 12u);
  EXPECT_LT(f->rms_residual.maxCoeff(), 1e-10);
}

TEST(SixPosition, PerAxisAndMeanOfSixBiasDifferWhenPairMidpointsDisagree) {
  const Mat3 A = some_forward();
  auto m = means_of(A, kBias, 1.0);
  // The Y pair reads 4 counts higher on x and 2 on z (e.g. a cross-axis
  // nonlinearity): the per-axis rule ignores it, the mean of six does not.
  m[2] += Vec3(4, 0, 2);
  m[3] += Vec3(4, 0, 2);
  auto r = calibrate_six_position(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->bias_per_axis, kBias, 1e-10);
  EXPECT_EIGEN_NEAR(r->bias_mean_of_six, Vec3(kBias + Vec3(8, 0, 4) / 6.0), 1e-10);
  EXPECT_EIGEN_NEAR(r->calibration.b, r->bias_per_axis, 0.0);
  EXPECT_NEAR(r->midpoint_spread, std::hypot(4.0, 2.0), 1e-10);
  EXPECT_EIGEN_NEAR(r->pair_midpoints[1], Vec3(kBias + Vec3(4, 0, 2)), 1e-10);
  // The scale matrix does not depend on the bias.
  EXPECT_EIGEN_NEAR(r->forward, A, 1e-10);

  SixPositionOptions o;
  o.bias_rule = SixPositionBiasRule::mean_of_six;
  auto r6 = calibrate_six_position(m, o);
  ASSERT_TRUE(r6.ok());
  EXPECT_EIGEN_NEAR(r6->calibration.b, r->bias_mean_of_six, 0.0);
  EXPECT_EIGEN_NEAR(r6->ferraris.b, r->bias_mean_of_six, 0.0);
  EXPECT_EIGEN_NEAR(r6->calibration.S, r->calibration.S, 0.0);

  // Least squares: the same S_f, the mean-of-six bias, non-zero residuals.
  auto ls = calibrate_six_position_least_squares(m);
  ASSERT_TRUE(ls.ok());
  EXPECT_EIGEN_NEAR(ls->fit.S_f, r->forward, 1e-10);
  EXPECT_EIGEN_NEAR(ls->fit.b, r->bias_mean_of_six, 1e-10);
  EXPECT_GT(ls->fit.rms_residual.x(), 1.0);
  EXPECT_NEAR(ls->fit.rms_residual.y(), 0.0, 1e-10);

  // A spread above 3 % of the raw gravity is reported.
  m[2] += Vec3(80, 0, 0);
  m[3] += Vec3(80, 0, 0);
  r = calibrate_six_position(m);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(any_contains(r->warnings, "pair midpoints")) << ::testing::PrintToString(r->warnings);
}

TEST(SixPosition, UncertaintiesMatchFiniteDifferencePropagation) {
  const double g = kStandardGravity_mps2;
  const Mat3 A = some_forward() / g;
  const auto m = means_of(A, kBias, g);
  std::array<Vec3, 6> u;
  for (std::size_t j = 0; j < 6; ++j) u[j] = Vec3(0.3 + 0.1 * j, 0.5 - 0.05 * j, 0.2 + 0.02 * j);
  const auto p = blocks_of(m, u);

  for (auto rule : {SixPositionBiasRule::per_axis, SixPositionBiasRule::mean_of_six}) {
    SixPositionOptions o;
    o.gravity = g;
    o.bias_rule = rule;
    auto r = calibrate_six_position(p, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_TRUE(r->has_uncertainty);
    auto ls = calibrate_six_position_least_squares(p, o);
    ASSERT_TRUE(ls.ok()) << ls.error().message;
    ASSERT_TRUE(ls->fit.has_uncertainty);

    // Linear propagation by central differences over every mean component.
    Vec3 var_b = Vec3::Zero(), var_k = Vec3::Zero(), var_lsb = Vec3::Zero();
    Mat3 var_S = Mat3::Zero(), var_R = Mat3::Zero(), var_f = Mat3::Zero(), var_lsf = Mat3::Zero();
    for (std::size_t j = 0; j < 6; ++j) {
      for (int i = 0; i < 3; ++i) {
        const double h = 1e-3 * u[j](i);
        auto mp = m, mm = m;
        mp[j](i) += h;
        mm[j](i) -= h;
        auto rp = calibrate_six_position(mp, o), rm = calibrate_six_position(mm, o);
        auto lp = calibrate_six_position_least_squares(mp, o),
             lm = calibrate_six_position_least_squares(mm, o);
        ASSERT_TRUE(rp.ok() && rm.ok() && lp.ok() && lm.ok());
        const double s = u[j](i) / (2.0 * h);
        var_b += ((rp->calibration.b - rm->calibration.b) * s).cwiseAbs2();
        var_k += ((rp->ferraris.k - rm->ferraris.k) * s).cwiseAbs2();
        var_S += ((rp->calibration.S - rm->calibration.S) * s).cwiseAbs2();
        var_R += ((rp->ferraris.R - rm->ferraris.R) * s).cwiseAbs2();
        var_f += ((rp->forward - rm->forward) * s).cwiseAbs2();
        var_lsb += ((lp->fit.b - lm->fit.b) * s).cwiseAbs2();
        var_lsf += ((lp->fit.S_f - lm->fit.S_f) * s).cwiseAbs2();
      }
    }
    const auto& U = r->uncertainty;
    EXPECT_EIGEN_NEAR(U.bias, Vec3(var_b.cwiseSqrt()), 1e-6 * U.bias.maxCoeff());
    EXPECT_EIGEN_NEAR(U.forward, Mat3(var_f.cwiseSqrt()), 1e-6 * U.forward.maxCoeff());
    EXPECT_EIGEN_NEAR(U.S, Mat3(var_S.cwiseSqrt()), 1e-6 * U.S.maxCoeff());
    EXPECT_EIGEN_NEAR(U.k, Vec3(var_k.cwiseSqrt()), 1e-6 * U.k.maxCoeff());
    EXPECT_EIGEN_NEAR(U.R, Mat3(var_R.cwiseSqrt()), 1e-6 * U.R.maxCoeff());
    EXPECT_EIGEN_NEAR(ls->fit.u_b, Vec3(var_lsb.cwiseSqrt()), 1e-6 * ls->fit.u_b.maxCoeff());
    EXPECT_EIGEN_NEAR(ls->fit.u_S_f, Mat3(var_lsf.cwiseSqrt()), 1e-6 * ls->fit.u_S_f.maxCoeff());
    // The LS scale part is the closed form's; only the bias rule differs.
    EXPECT_EIGEN_NEAR(ls->fit.u_S_f, U.forward, 1e-12);
  }
  // Explicit values of the per-axis rule.
  auto r = calibrate_six_position(p, SixPositionOptions{});
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->uncertainty.bias.y(), 0.5 * std::hypot(u[2].y(), u[3].y()), 1e-15);
  EXPECT_NEAR(r->uncertainty.forward(0, 2), std::hypot(u[4].x(), u[5].x()) / 2.0, 1e-15);

  auto empty = p;
  empty[3].count = 0;
  auto e = calibrate_six_position(empty);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::invalid_argument);
  EXPECT_TRUE(contains(e.error().message, "-Y up")) << e.error().message;
}

TEST(SixPosition, RejectsNonFiniteMeansNamingThePose) {
  auto m = means_of(some_forward(), kBias, 1.0);
  m[3].y() = std::numeric_limits<double>::quiet_NaN();
  for (int method = 0; method < 2; ++method) {
    const Error e = method == 0 ? calibrate_six_position(m).error()
                                : calibrate_six_position_least_squares(m).error();
    EXPECT_EQ(e.code, ErrorCode::degenerate);
    EXPECT_TRUE(contains(e.message, "pose -Y up")) << e.message;
    EXPECT_TRUE(contains(e.message, "not finite")) << e.message;
  }
}

TEST(SixPosition, RejectsPoseFarFromItsAxisNamingIt) {
  auto m = means_of(some_forward(), kBias, 1.0);
  m[0] = m[2];  // "+X up" was really taken with +Y up
  auto r = calibrate_six_position(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(r.error().message, "six_position: pose +X up: the reading"))
      << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "looks like +Y up")) << r.error().message;
  auto ls = calibrate_six_position_least_squares(m);
  ASSERT_FALSE(ls.ok());
  EXPECT_TRUE(contains(ls.error().message, "calibrate_six_position_least_squares: pose +X up"))
      << ls.error().message;
  EXPECT_EQ(ls.error().code, ErrorCode::degenerate);

  // -Z up taken as +Z up again: blamed on -Z up, not on the poses whose
  // bias-free readings the spoilt z bias would tilt.
  m = means_of(some_forward(), kBias, 1.0);
  m[5] = m[4] + Vec3(3, -2, 1);
  r = calibrate_six_position(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(r.error().message, "pose -Z up: the reading")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "looks like +Z up")) << r.error().message;

  // A huge raw offset (unsigned ADC output) does not confuse the pose check.
  m = means_of(some_forward(), Vec3(32768, 32768, 32768), 1.0);
  EXPECT_TRUE(calibrate_six_position(m).ok());

  // +X up tilted 40 deg toward +Y: still nearest +X, but 36 deg off its axis
  // once the (shifted) per-axis bias is removed.
  m = means_of(Mat3::Identity(), Vec3::Zero(), 1.0);
  const double a = 40.0 * kRadPerDeg;
  m[0] = Vec3(std::cos(a), std::sin(a), 0.0);
  r = calibrate_six_position(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(r.error().message, "pose +X up: the bias-free reading"))
      << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "from the +X axis (limit 30 deg)")) << r.error().message;
}

TEST(SixPosition, RejectsPairThatIsNotOpposite) {
  // Each X pose is 25 deg from its axis (within the 30 deg limit), but the
  // two are tilted the same way, 50 deg from antiparallel.
  const double a = 25.0 * kRadPerDeg;
  std::array<Vec3, 6> m;
  for (std::size_t j = 0; j < 6; ++j) m[j] = six_position_pose_direction(j);
  m[0] = Vec3(std::cos(a), std::sin(a), 0);
  m[1] = Vec3(-std::cos(a), std::sin(a), 0);
  // The per-axis biases stay 0 (the Y and Z pairs are exact), so the X poses
  // stay 25 deg off.
  auto r = calibrate_six_position(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(r.error().message, "poses +X up and -X up are not opposite"))
      << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "50 deg from antiparallel")) << r.error().message;

  // Identical readings of a pair.
  m = means_of(some_forward(), kBias, 1.0);
  m[3] = m[2];
  r = calibrate_six_position(m);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "pose -Y up: the reading")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "looks like +Y up")) << r.error().message;
}

TEST(SixPosition, RejectsWrongMagnitudeAndBadOptions) {
  const auto m = means_of(some_forward(), kBias, 1.0);
  SixPositionOptions o;
  o.input_gravity = 4096.0;  // the data are at 2048 counts per g
  auto r = calibrate_six_position(m, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(r.error().message, "pose +X up: bias-free reading magnitude"))
      << r.error().message;
  o.input_gravity = 2048.0;
  EXPECT_TRUE(calibrate_six_position(m, o).ok());

  for (double g : {0.0, -1.0, std::numeric_limits<double>::infinity()}) {
    SixPositionOptions bad;
    bad.gravity = g;
    auto e = calibrate_six_position(m, bad);
    ASSERT_FALSE(e.ok());
    EXPECT_EQ(e.error().code, ErrorCode::invalid_argument);
    EXPECT_TRUE(contains(e.error().message, "gravity")) << e.error().message;
  }
  SixPositionOptions bad;
  bad.max_pose_error_deg = 120.0;
  EXPECT_EQ(calibrate_six_position(m, bad).error().code, ErrorCode::invalid_argument);
  // Issue 16: "not set" is an empty optional, not 0; a set input_gravity must be > 0.
  for (double g : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    SixPositionOptions unset_is_not_zero;
    unset_is_not_zero.input_gravity = g;
    EXPECT_ERROR(calibrate_six_position(m, unset_is_not_zero), ErrorCode::invalid_argument,
                 "input_gravity must be > 0 when set");
  }
}

TEST(SixPosition, GenericFitRejectsBadInput) {
  std::vector<Vec3> t = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0)};
  std::vector<Vec3> y = t;
  auto f = fit_forward_model(t, y);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(f.error().message, "at least 4")) << f.error().message;

  y.pop_back();
  f = fit_forward_model(t, y);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().code, ErrorCode::invalid_argument);

  // Truths all in the x-y plane: the z column is not determined.
  t = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0.7, 0.7, 0)};
  f = fit_forward_model(t, t);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().code, ErrorCode::degenerate);
  EXPECT_TRUE(contains(f.error().message, "rank")) << f.error().message;

  t.back() = Vec3(0, 0, 1);
  y = t;
  y[2].x() = std::numeric_limits<double>::infinity();
  f = fit_forward_model(t, y);
  ASSERT_FALSE(f.ok());
  EXPECT_TRUE(contains(f.error().message, "measurement 2 is not finite")) << f.error().message;
}

TEST(SixPosition, WarnsAboutTiltedPoses) {
  // A 15 deg mounting tilt about y: the poses are 15 deg off their axes.
  const Mat3 M = Eigen::AngleAxisd(15.0 * kRadPerDeg, Vec3::UnitY()).toRotationMatrix();
  const Mat3 A = some_forward() * M.transpose();
  auto r = calibrate_six_position(means_of(A, kBias, 1.0));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(any_contains(r->warnings, "pose +X up is 1"))
      << ::testing::PrintToString(r->warnings);
  EXPECT_FALSE(any_contains(r->warnings, "pose +Y up is"));
  EXPECT_EIGEN_NEAR(r->calibration.S, A.inverse(), 1e-15);
}

// ---------------------------------------------------------------------------
// The procedure on simulated recordings.

namespace {

/// An accelerometer in counts (~2048 LSB/g) with skew and bias.
SimSensor counts_sensor(const Mat3& mounting = Mat3::Identity()) {
  SimSensor s;
  s.accel.S = some_forward().inverse();
  s.accel.b = kBias;
  s.accel_noise_density = 400e-6 * 2048.0;  // counts/sqrt(Hz)
  s.accel_lsb = 1.0;
  s.gyro_noise_density = 0.005;
  s.mounting = mounting;
  return s;
}

}  // namespace

TEST(SixPositionProcedure, RecoversCalibrationFromSimulatedRecording) {
  const Mat3 mount =
      Eigen::AngleAxisd(1.5 * kRadPerDeg, Vec3(1, 2, -1).normalized()).toRotationMatrix();
  for (const Mat3& M : {Mat3(Mat3::Identity()), mount}) {
    const SimSensor sensor = counts_sensor(M);
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(seed);
      SimOptions so;
      so.rate_hz = 100;
      so.seed = seed;
      auto sim = simulate(sensor, six_position_poses(8.0, 2.0), so);
      ASSERT_TRUE(sim.ok()) << sim.error().message;
      SixPositionProcedureOptions o;
      o.method.input_gravity = 2048.0;
      auto r = run_six_position_procedure(sim->recording, o);
      ASSERT_TRUE(r.ok()) << r.error().message;
      ASSERT_TRUE(r->detection.has_value());
      EXPECT_EQ(r->detection->intervals.size(), 6u);
      EXPECT_TRUE(r->warnings.empty()) << r->warnings.front();
      EXPECT_TRUE(r->result.warnings.empty()) << r->result.warnings.front();
      ASSERT_EQ(sim->still.size(), 6u);
      for (std::size_t j = 0; j < 6; ++j) {
        EXPECT_EQ(r->intervals_per_pose[j], 1u);
        // Pose j was simulated j-th; its detected samples lie inside the truth.
        EXPECT_GE(r->segments[j].first, sim->still[j].begin);
        EXPECT_LE(r->segments[j].second, sim->still[j].end);
        EXPECT_NEAR(r->calibrated_stats[j].mean.norm(), 1.0, 1e-3);
      }
      // Output in the housing frame: S = M S_true. Mean noise ~0.4 counts.
      const Mat3 S_want = M * sensor.accel.S;
      EXPECT_EIGEN_NEAR(Mat3(r->result.calibration.S * S_want.inverse()), Mat3::Identity(), 1e-3);
      EXPECT_EIGEN_NEAR(r->result.calibration.b, sensor.accel.b, 1.0);
      EXPECT_EIGEN_NEAR(Mat3(r->least_squares.fit.calibration.S * S_want.inverse()),
                        Mat3::Identity(), 1e-3);
      EXPECT_EIGEN_NEAR(r->least_squares.fit.b, sensor.accel.b, 1.0);
      // The propagated uncertainties are of the size of the errors.
      ASSERT_TRUE(r->result.has_uncertainty);
      const Vec3 ub = r->result.uncertainty.bias;
      EXPECT_GT(ub.minCoeff(), 0.05);
      EXPECT_LT(ub.maxCoeff(), 1.0);
      EXPECT_LT((r->result.calibration.b - sensor.accel.b).cwiseQuotient(ub).cwiseAbs().maxCoeff(),
                5.0);
    }
  }
}

TEST(SixPositionProcedure, ExplicitSegmentsAndPosesInAnyOrder) {
  const SimSensor sensor = counts_sensor();
  // Poses in the order -Z, +Y, +X, -X, +Z, -Y with +X held twice.
  const int order[][2] = {{2, -1}, {1, 1}, {0, 1}, {0, -1}, {0, 1}, {2, 1}, {1, -1}};
  std::vector<SimPose> poses;
  for (const auto& ax : order) poses.push_back({pose_axis_up(ax[0], ax[1]), 6.0, 2.0});
  poses[4].still_s = 9.0;  // the second +X up is longer
  SimOptions so;
  so.seed = 11;
  auto sim = simulate(sensor, poses, so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  auto r = run_six_position_procedure(sim->recording);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->intervals_per_pose[0], 2u);
  EXPECT_GE(r->segments[0].first, sim->still[4].begin);  // the longer one
  EXPECT_LE(r->segments[0].second, sim->still[4].end);
  EXPECT_TRUE(any_contains(r->warnings, "pose +X up: 2 still intervals"))
      << ::testing::PrintToString(r->warnings);
  EXPECT_EIGEN_NEAR(Mat3(r->result.calibration.S * some_forward()), Mat3::Identity(), 1e-3);

  // Explicit segments: the true still segments in pose order.
  const std::size_t sim_index[6] = {2, 3, 1, 6, 5, 0};
  SixPositionProcedureOptions o;
  for (std::size_t j = 0; j < 6; ++j)
    o.segments.push_back({sim->still[sim_index[j]].begin, sim->still[sim_index[j]].end});
  auto e = run_six_position_procedure(sim->recording, o);
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_FALSE(e->detection.has_value());
  for (std::size_t j = 0; j < 6; ++j) EXPECT_EQ(e->segments[j], o.segments[j]);
  EXPECT_EIGEN_NEAR(Mat3(e->result.calibration.S * some_forward()), Mat3::Identity(), 1e-3);

  // Segments in the wrong order are caught by the pose checks.
  std::swap(o.segments[0], o.segments[2]);
  e = run_six_position_procedure(sim->recording, o);
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(contains(e.error().message, "pose +X up")) << e.error().message;
  EXPECT_TRUE(contains(e.error().message, "looks like +Y up")) << e.error().message;

  o.segments.resize(5);
  e = run_six_position_procedure(sim->recording, o);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::invalid_argument);
  o.segments.push_back({10, sim->recording.size() + 1});
  e = run_six_position_procedure(sim->recording, o);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::out_of_range);
  EXPECT_TRUE(contains(e.error().message, "pose -Z up")) << e.error().message;
}

TEST(SixPositionProcedure, NamesMissingPoses) {
  auto poses = six_position_poses(6.0, 2.0);
  poses.resize(4);  // +X, -X, +Y, -Y only
  SimOptions so;
  so.seed = 3;
  auto sim = simulate(counts_sensor(), poses, so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  auto r = run_six_position_procedure(sim->recording);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  const std::string& msg = r.error().message;
  EXPECT_TRUE(contains(msg, "found 4 still interval(s), need at least 6")) << msg;
  EXPECT_TRUE(contains(msg, "covering 4 pose(s): +X up (1), -X up (1), +Y up (1), -Y up (1)"))
      << msg;
  EXPECT_TRUE(contains(msg, "missing: +Z up, -Z up")) << msg;
}

TEST(SixPositionProcedure, WarnsAboutShortPoses) {
  SimOptions so;
  so.seed = 5;
  auto sim = simulate(counts_sensor(), six_position_poses(3.0, 1.5), so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  auto r = run_six_position_procedure(sim->recording);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(any_contains(r->warnings, "held still for only"))
      << ::testing::PrintToString(r->warnings);
}

// Issue 14 item 9: raw unsigned counts with the zero at 32768 (8 g at 4065
// counts per g). The intervals were named from the raw origin, where every
// reading points along about (1, 1, 1): "missing -X, -Y, -Z up".
TEST(SixPositionProcedure, RawUnsignedCountsWithAZeroOffsetOfSeveralG) {
  std::mt19937_64 rng(17);
  const SimSensor sensor = unsigned_counts_sensor(rng);
  SimOptions so;
  so.seed = 17;
  so.move_accel_rms = 0.3;
  auto sim = simulate(sensor, six_position_poses(8.0, 3.0), so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  SixPositionProcedureOptions o;
  o.method.input_gravity = kUnsignedCountsPerG;
  auto r = run_six_position_procedure(sim->recording, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(sim->still.size(), 6u);
  for (std::size_t j = 0; j < 6; ++j) {
    EXPECT_EQ(r->intervals_per_pose[j], 1u) << j;
    EXPECT_GE(r->segments[j].first, sim->still[j].begin) << j;
    EXPECT_LE(r->segments[j].second, sim->still[j].end) << j;
    EXPECT_NEAR(r->calibrated_stats[j].mean.norm(), 1.0, 2e-3) << j;
  }
  EXPECT_EIGEN_NEAR(r->result.calibration.b, sensor.accel.b, 3.0);
  EXPECT_EIGEN_NEAR(Mat3(r->result.calibration.S * sensor.accel.S.inverse()), Mat3::Identity(),
                    2e-3);

  // Two poses left out: named as missing, with the offset said.
  auto poses = six_position_poses(8.0, 3.0);
  poses.resize(4);
  auto part = simulate(sensor, poses, so);
  ASSERT_TRUE(part.ok()) << part.error().message;
  auto m = run_six_position_procedure(part->recording, o);
  ASSERT_FALSE(m.ok());
  const std::string& msg = m.error().message;
  EXPECT_TRUE(contains(msg, "covering 4 pose(s): +X up (1), -X up (1), +Y up (1), -Y up (1)"))
      << msg;
  EXPECT_TRUE(contains(msg, "missing: +Z up, -Z up")) << msg;
  EXPECT_TRUE(contains(msg, "zero offset of several g")) << msg;

  // The same poses in g (no offset) say nothing about an offset.
  SimSensor g = counts_sensor();
  auto gp = simulate(g, poses, so);
  ASSERT_TRUE(gp.ok());
  auto gm = run_six_position_procedure(gp->recording);
  ASSERT_FALSE(gm.ok());
  EXPECT_FALSE(contains(gm.error().message, "zero offset")) << gm.error().message;
}

// Issue 14 item 20: segments that share samples are named as such.
TEST(SixPositionProcedure, OverlappingOrIdenticalSegmentsAreNamed) {
  auto sim = simulate(counts_sensor(), six_position_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok());
  SixPositionProcedureOptions o;
  for (const auto& iv : sim->still) o.segments.push_back({iv.begin, iv.end});
  o.segments[3] = o.segments[1];
  auto r = run_six_position_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_TRUE(contains(r.error().message, "segment 2 (-X up)")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "and segment 4 (-Y up)")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "are identical")) << r.error().message;
}

// Issue 14 item 20: a magnitude far from the gravity in the input's units is
// said in words, with the count value per g it is near.
TEST(SixPosition, WrongMagnitudeNamesTheUnitsInWordsAndSuggestsCounts) {
  const auto m = means_of(Mat3::Identity() * 4065.0, Vec3::Constant(32768.0), 1.0);
  SixPositionOptions o;
  o.input_gravity = 1.0;
  auto r = calibrate_six_position(m, o);
  ASSERT_FALSE(r.ok());
  const std::string& msg = r.error().message;
  EXPECT_TRUE(contains(msg, "far from the gravity in the input's units 1")) << msg;
  EXPECT_FALSE(contains(msg, "input_gravity")) << msg;
  EXPECT_TRUE(contains(msg, "4065 is near 4096 counts per g (a +-8 g part)")) << msg;
}

// Issue 16: the six-position procedure's steps moved into the shared pipeline
// skeleton (procedures/pipeline.hpp); its messages stay byte for byte.
TEST(SixPositionProcedure, GivenSegmentMessagesAreExact) {
  auto sim = simulate(counts_sensor(), six_position_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  const std::size_t n = sim->recording.size();
  SixPositionProcedureOptions o;
  for (std::size_t j = 0; j < 5; ++j) o.segments.push_back({100 * j, 100 * j + 50});
  auto r = run_six_position_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            "six-position procedure: need 6 segments (+X, -X, +Y, -Y, +Z, -Z up), got 5");
  o.segments.push_back({10, n + 1});
  r = run_six_position_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "six-position procedure: segment of pose -Z up [10, " +
                                   std::to_string(n + 1) + ") is empty or past the " +
                                   std::to_string(n) + " samples");
  o.min_pose_s = -1.0;
  r = run_six_position_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "six-position procedure: min_pose_s must be >= 0, got -1");
}
