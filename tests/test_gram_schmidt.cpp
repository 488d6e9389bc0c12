#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "imucal/gram_schmidt.hpp"
#include "imucal/quality.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

Mat3 rot(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

/// A lower-triangular S (the frame the method returns) with scale and skew.
Mat3 lower_S(double sx, double sy, double sz, double skew_yx, double skew_zx, double skew_zy) {
  Mat3 A;  // raw = A * true: sensitivities with non-orthogonal axes
  A << sx, 0, 0, sy * std::sin(skew_yx), sy * std::cos(skew_yx), 0, sz * std::sin(skew_zx),
      sz * std::sin(skew_zy),
      sz * std::sqrt(1 - std::pow(std::sin(skew_zx), 2) - std::pow(std::sin(skew_zy), 2));
  return A.inverse();
}

/// Noise-free pose means of a sensor with calibration S, b mounted with rotation U
/// (column j = up direction in the sensor frame when housing axis j is up).
std::array<Vec3, 3> pose_means(const Mat3& S, const Vec3& b, const Mat3& U, double g) {
  const Mat3 A = S.inverse();
  return {A * (g * U.col(0)) + b, A * (g * U.col(1)) + b, A * (g * U.col(2)) + b};
}

}  // namespace

TEST(GramSchmidt, IdealSensorGivesIdentity) {
  const std::array<Vec3, 3> m = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  auto r = calibrate_gram_schmidt(m, Vec3::Zero());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->calibration.S, Mat3::Identity(), 1e-15);
  EXPECT_EIGEN_NEAR(r->Q, Mat3::Identity(), 1e-15);
  EXPECT_NEAR(r->mounting_angle_rad, 0.0, 1e-12);
  EXPECT_EIGEN_NEAR(r->axis_angles_before_rad, Vec3::Constant(kPi / 2), 1e-15);
}

TEST(GramSchmidt, RecoversScaleSkewAndMountingExactly) {
  const Mat3 S = lower_S(1.02, 0.97, 1.05, 0.01, -0.004, 0.007);
  const Vec3 b(0.03, -0.05, 0.08);
  const Mat3 U = rot(0.02, -0.03, 0.05);
  auto r = calibrate_gram_schmidt(pose_means(S, b, U, 1.0), b);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->calibration.S, S, 1e-13);
  EXPECT_EIGEN_NEAR(r->Q, U, 1e-13);
  EXPECT_EIGEN_NEAR(r->mounting_rpy_rad, Vec3(0.02, -0.03, 0.05), 1e-13);
  EXPECT_NEAR(r->mounting_angle_rad, Eigen::AngleAxisd(U).angle(), 1e-12);
  // Angles between the raw sensor axes are those of the rows of S^-1.
  const Mat3 A = S.inverse();
  EXPECT_NEAR(r->axis_angles_before_rad(0),
              std::acos(A.row(0).normalized().dot(A.row(1).normalized())), 1e-12);
  EXPECT_NEAR(r->axis_angles_before_rad(0), kPi / 2 - 0.01, 1e-12);
  EXPECT_EIGEN_NEAR(r->axis_angles_after_rad, Vec3::Constant(kPi / 2), 1e-12);
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(r->calibrated_pose_means[j].norm(), 1.0, 1e-13);
    for (int k = j + 1; k < 3; ++k)
      EXPECT_NEAR(r->calibrated_pose_means[j].dot(r->calibrated_pose_means[k]), 0.0, 1e-13);
  }
}

TEST(GramSchmidt, RawCountsAndGravityInMps2) {
  const Mat3 S = lower_S(16384 * 1.01, 16384 * 0.99, 16384 * 1.03, 0.005, 0.002, -0.003);
  const Vec3 b(120, -340, 500);
  GramSchmidtOptions o;
  o.gravity = kStandardGravity_mps2;
  o.input_gravity = 16384;
  // S here maps raw counts to g; the output must be in m/s^2.
  auto r = calibrate_gram_schmidt(pose_means(S, b, Mat3::Identity(), 1.0), b, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->calibration.S, Mat3(S * kStandardGravity_mps2), 1e-15);
  EXPECT_NEAR(r->calibrated_pose_means[2].z(), kStandardGravity_mps2, 1e-12);
}

TEST(GramSchmidt, NoiseGivesAxisAnglesWithinTolerance) {
  // Realistic MPU-6050 noise: 400 ug/sqrt(Hz) at 100 Hz, 5 s per pose -> u_A ~ 0.9 mg/sqrt(500).
  std::mt19937_64 rng(42);
  const double sigma_mean = 400e-6 * std::sqrt(100.0) / std::sqrt(500.0);
  std::normal_distribution<double> n(0.0, sigma_mean);
  const Mat3 S = lower_S(1.02, 0.97, 1.05, 0.01, -0.004, 0.007);
  const Vec3 b(0.03, -0.05, 0.08);
  const Mat3 U = rot(0.02, -0.03, 0.05);
  for (int trial = 0; trial < 20; ++trial) {
    auto m = pose_means(S, b, U, 1.0);
    for (auto& v : m) v += Vec3(n(rng), n(rng), n(rng));
    auto r = calibrate_gram_schmidt(m, b);
    ASSERT_TRUE(r.ok());
    const Mat3 A = S.inverse();
    const double true_xy = std::acos(A.row(0).normalized().dot(A.row(1).normalized()));
    EXPECT_NEAR(r->axis_angles_before_rad(0), true_xy, 0.05 * kRadPerDeg);
    EXPECT_EIGEN_NEAR(r->calibration.S, S, 2e-3);
  }
}

TEST(GramSchmidt, ThreePoseBiasOverload) {
  const Vec3 b(0.03, -0.05, 0.08);
  const std::array<Vec3, 3> m = {Vec3(1, 0, 0) + b, Vec3(0, 1, 0) + b, Vec3(0, 0, 1) + b};
  auto r = calibrate_gram_schmidt(m);
  ASSERT_TRUE(r.ok());
  EXPECT_EIGEN_NEAR(r->calibration.b, b, 1e-15);
  EXPECT_EIGEN_NEAR(r->calibration.S, Mat3::Identity(), 1e-14);
}

TEST(GramSchmidt, RejectsReadingFarFromGravity) {
  const std::array<Vec3, 3> m = {Vec3(1, 0, 0), Vec3(0, 0.4, 0), Vec3(0, 0, 1)};
  auto r = calibrate_gram_schmidt(m, Vec3::Zero());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "pose +Y up");
  EXPECT_HAS(r.error().message, "far from the gravity in the input's units");
}

// Issue 14 item 20: raw counts given as g. The message says the units in
// words (not a field name) and suggests the count value per g it is near.
TEST(GramSchmidt, FarFromGravityInCountsSuggestsTheCountsPerG) {
  const Vec3 b = Vec3::Constant(32768.0);
  const std::array<Vec3, 3> m = {Vec3(4065, 0, 0) + b, Vec3(0, 4065, 0) + b, Vec3(0, 0, 4065) + b};
  auto r = calibrate_gram_schmidt(m);  // input_gravity unset: g
  ASSERT_FALSE(r.ok());
  const std::string& msg = r.error().message;
  EXPECT_EQ(msg.find("input_gravity"), std::string::npos) << msg;
  EXPECT_HAS(msg,
             "4065 is near 4096 counts per g (a +-8 g part): give 4096 as the gravity "
             "in the input's units");
  // 16384 counts per g, 3 % off: the +-2 g part; m/s^2; nothing near 700.
  EXPECT_HAS(counts_per_g_hint(16900.0), "near 16384 counts per g (a +-2 g part)");
  EXPECT_HAS(counts_per_g_hint(9.7), "near 9.80665 m/s^2");
  EXPECT_EQ(counts_per_g_hint(700.0), "");
  EXPECT_EQ(counts_per_g_hint(std::nan("")), "");
  // The same sensor with its units: calibrated, offset and all.
  GramSchmidtOptions o;
  o.input_gravity = 4065.0;
  auto ok = calibrate_gram_schmidt(m, o);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EIGEN_NEAR(ok->calibration.b, b, 1e-9);
}

TEST(GramSchmidt, RejectsPosesNotDistinct) {
  const std::array<Vec3, 3> m = {Vec3(1, 0, 0), Vec3(0.99, 0.05, 0), Vec3(0, 0, 1)};
  auto r = calibrate_gram_schmidt(m, Vec3::Zero());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "poses +X up and +Y up are only");
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
}

TEST(GramSchmidt, RejectsPoseNotNearItsAxisAndSaysWhereItIs) {
  const std::array<Vec3, 3> m = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, -0.7, -0.7)};
  auto r = calibrate_gram_schmidt(m, Vec3::Zero());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "pose +Z up");
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  const std::array<Vec3, 3> m2 = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, -0.2, -0.98)};
  auto r2 = calibrate_gram_schmidt(m2, Vec3::Zero());
  ASSERT_FALSE(r2.ok());
  EXPECT_HAS(r2.error().message, "looks like -Z up");
  EXPECT_EQ(r2.error().code, ErrorCode::degenerate);
}

TEST(GramSchmidt, RejectsBadOptionsAndNonFinite) {
  const std::array<Vec3, 3> m = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  GramSchmidtOptions o;
  o.gravity = 0;
  EXPECT_ERROR(calibrate_gram_schmidt(m, Vec3::Zero(), o), ErrorCode::invalid_argument,
               "gravity must be");
  // Issue 16: "not set" is an empty optional, not 0; a set input_gravity must be > 0.
  GramSchmidtOptions zero_input;
  zero_input.input_gravity = 0.0;
  EXPECT_ERROR(calibrate_gram_schmidt(m, Vec3::Zero(), zero_input), ErrorCode::invalid_argument,
               "input_gravity must be > 0 when set, got 0");
  EXPECT_TRUE(calibrate_gram_schmidt(m, Vec3::Zero(), GramSchmidtOptions{}).ok());
  auto bad = m;
  bad[1].z() = std::nan("");
  auto r = calibrate_gram_schmidt(bad, Vec3::Zero());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "pose +Y up: mean reading is not finite");
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_FALSE(calibrate_gram_schmidt(m, Vec3(0, std::nan(""), 0)).ok());
}
