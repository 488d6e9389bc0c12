#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>

#include "imucal/calibration.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

/// A random, well-conditioned calibration: scale near `scale`, misalignment a few percent.
TriadCalibration random_cal(std::mt19937_64& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TriadCalibration c;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c.S(i, j) = (i == j ? scale * (1.0 + 0.1 * u(rng)) : 0.05 * scale * u(rng));
  c.b = test::random_vec3(rng) * 100.0;
  return c;
}

}  // namespace

TEST(Calibration, IdentityChangesNothing) {
  const Vec3 x(0.1, -2.5, 9.81);
  EXPECT_EQ(TriadCalibration::identity().apply(x), x);
}

TEST(Calibration, ApplyKnownAnswer) {
  TriadCalibration c;
  c.S << 2, 0, 0, 0, 3, 0, 1, 0, 4;
  c.b = Vec3(1, 2, 3);
  // S * ((5,5,5) - (1,2,3)) = S * (4,3,2) = (8, 9, 4 + 8)
  EXPECT_EIGEN_NEAR(c.apply(Vec3(5, 5, 5)), Vec3(8, 9, 12), 0.0);
}

TEST(Calibration, InverseRoundTrips) {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 50; ++k) {
    const TriadCalibration c = random_cal(rng, k % 2 ? 1.0 / 16384.0 : 1.0);
    auto inv = c.inverse();
    ASSERT_TRUE(inv.ok()) << inv.error().message;
    const Vec3 raw = test::random_vec3(rng) * 20000.0;
    const Vec3 back = inv->apply(c.apply(raw));
    EXPECT_EIGEN_NEAR(back, raw, 1e-9 * raw.norm());
    const Vec3 y = test::random_vec3(rng);
    EXPECT_EIGEN_NEAR(c.apply(inv->apply(y)), y, 1e-12);
  }
}

TEST(Calibration, InverseOfSingularFails) {
  TriadCalibration c;
  c.S << 1, 2, 3, 2, 4, 6, 0, 0, 1;
  auto inv = c.inverse();
  ASSERT_FALSE(inv.ok());
  EXPECT_EQ(inv.error().code, ErrorCode::degenerate);
  EXPECT_HAS(inv.error().message, "singular");
}

TEST(Calibration, InverseOfNonFiniteFails) {
  TriadCalibration c;
  c.b.x() = std::nan("");
  auto inv = c.inverse();
  ASSERT_FALSE(inv.ok());
  EXPECT_HAS(inv.error().message, "not finite");
  EXPECT_EQ(inv.error().code, ErrorCode::invalid_argument);
}

TEST(Calibration, ComposeMatchesSequentialApplication) {
  std::mt19937_64 rng(3);
  for (int k = 0; k < 50; ++k) {
    const TriadCalibration a = random_cal(rng), b = random_cal(rng);
    const TriadCalibration ab = b.compose(a);
    const Vec3 x = test::random_vec3(rng) * 50.0;
    EXPECT_EIGEN_NEAR(ab.apply(x), b.apply(a.apply(x)), 1e-10);
  }
}

TEST(Calibration, ComposeWithInverseIsIdentity) {
  std::mt19937_64 rng(5);
  const TriadCalibration c = random_cal(rng);
  const TriadCalibration id = c.inverse()->compose(c);
  EXPECT_EIGEN_NEAR(id.S, Mat3::Identity(), 1e-12);
  EXPECT_EIGEN_NEAR(id.b, Vec3::Zero(), 1e-10);
}

TEST(Calibration, ImuTkFormOfUpperTriangularIsExact) {
  ImuTkForm f;
  f.T << 1, 0.01, -0.02, 0, 1, 0.03, 0, 0, 1;
  f.k = Vec3(1.01, 0.98, 1.02);
  f.b = Vec3(0.1, 0.2, 0.3);
  const TriadCalibration c = from_imu_tk(f);
  Mat3 rot;
  auto back = to_imu_tk(c, &rot);
  ASSERT_TRUE(back.ok());
  EXPECT_EIGEN_NEAR(back->T, f.T, 1e-15);
  EXPECT_EIGEN_NEAR(back->k, f.k, 1e-15);
  EXPECT_EQ(back->b, f.b);
  EXPECT_EIGEN_NEAR(rot, Mat3::Identity(), 1e-15);
}

TEST(Calibration, ImuTkFormOfGeneralMatrixSplitsOffFrameRotation) {
  std::mt19937_64 rng(11);
  for (int k = 0; k < 30; ++k) {
    const TriadCalibration c = random_cal(rng);
    Mat3 Q;
    auto f = to_imu_tk(c, &Q);
    ASSERT_TRUE(f.ok());
    // T upper triangular with unit diagonal, K positive, Q orthonormal, S = Q T K.
    EXPECT_EIGEN_NEAR(Mat3(f->T.triangularView<Eigen::StrictlyLower>()), Mat3::Zero(), 0.0);
    EXPECT_EIGEN_NEAR(f->T.diagonal(), Vec3::Ones(), 0.0);
    EXPECT_GT(f->k.minCoeff(), 0.0);
    EXPECT_EIGEN_NEAR(Mat3(Q.transpose() * Q), Mat3::Identity(), 1e-14);
    EXPECT_EIGEN_NEAR(Mat3(Q * from_imu_tk(*f).S), c.S, 1e-14);
  }
}

TEST(Calibration, FerrarisFormRoundTrips) {
  std::mt19937_64 rng(13);
  for (int k = 0; k < 30; ++k) {
    const TriadCalibration c = random_cal(rng, 1.0 / 208.0);
    auto f = to_ferraris(c);
    ASSERT_TRUE(f.ok());
    EXPECT_EIGEN_NEAR(f->R.rowwise().norm(), Vec3::Ones(), 1e-14);
    EXPECT_EIGEN_NEAR(Mat3(f->k.asDiagonal() * f->R), c.S.inverse(), 1e-12);
    auto back = from_ferraris(*f);
    ASSERT_TRUE(back.ok());
    EXPECT_EIGEN_NEAR(back->S, c.S, 1e-15);
    EXPECT_EQ(back->b, c.b);
  }
}

TEST(Calibration, FerrarisKnownAnswerMatchesImucalDefinition) {
  // imucal: calibrated = R^-1 K^-1 (raw - b)
  FerrarisForm f;
  f.R << 0.9999125214309234, 0.007122056140390757, -0.011145662922687352, -0.007947378455060604,
      0.9996887358297629, 0.023648903373787954, 0.021342900724016442, -0.010781879507682177,
      0.9997140749549175;
  f.k = Vec3(208.54567263762615, 208.0011341167055, 214.78455364603022);
  f.b = Vec3(-6.018868019671572, -48.287874016760156, -28.96636637224333);
  auto c = from_ferraris(f);
  ASSERT_TRUE(c.ok());
  const Vec3 raw(-2052.0, -28.0, -73.0);
  const Vec3 expected = f.R.inverse() * (f.k.cwiseInverse().asDiagonal() * (raw - f.b));
  EXPECT_EIGEN_NEAR(c->apply(raw), expected, 1e-12);
}

TEST(Calibration, FerrarisRejectsZeroScale) {
  FerrarisForm f;
  f.k = Vec3(1, 0, 1);
  auto c = from_ferraris(f);
  ASSERT_FALSE(c.ok());
  EXPECT_HAS(c.error().message, "K has a zero");
  EXPECT_EQ(c.error().code, ErrorCode::degenerate);
}

TEST(Calibration, ConversionsRejectSingular) {
  TriadCalibration c;
  c.S.setZero();
  EXPECT_EQ(to_imu_tk(c).error().code, ErrorCode::degenerate);
  EXPECT_EQ(to_ferraris(c).error().code, ErrorCode::degenerate);
}

// Issue 14 item 15: overflow and underflow in the conversions came back as
// success with infinite or NaN elements. Now they are computed on S scaled by
// a power of two (exact), and a result that does not fit a double is an error.

namespace {

bool all_finite(const ImuTkForm& f) { return f.T.allFinite() && f.k.allFinite(); }

Mat3 a_general_matrix() {
  Mat3 S;
  S << 1.02, 0.03, -0.01, -0.02, 0.98, 0.04, 0.015, -0.025, 1.01;
  return S;
}

}  // namespace

TEST(Calibration, ConversionsOfExtremeScalesAreExactScalings) {
  const TriadCalibration unit{a_general_matrix(), Vec3(0.1, -0.2, 0.3)};
  const auto inv1 = unit.inverse();
  Mat3 Q1;
  const auto tk1 = to_imu_tk(unit, &Q1);
  const auto fe1 = to_ferraris(unit);
  ASSERT_TRUE(inv1.ok() && tk1.ok() && fe1.ok());
  // 2^-700 ~ 1e-211 and 2^600 ~ 4e180: squares and determinants under- or
  // overflow, the results themselves fit.
  for (const int e : {-700, 600, -1000}) {
    const double s = std::ldexp(1.0, e);
    TriadCalibration c = unit;
    c.S *= s;
    c.b = Vec3(0.1, -0.2, 0.3);
    auto inv = c.inverse();
    ASSERT_TRUE(inv.ok()) << e << ": " << inv.error().message;
    EXPECT_TRUE(inv->S.allFinite()) << e;
    EXPECT_EQ(inv->S, inv1->S / s) << e;  // scaling by a power of two is exact
    Mat3 Q;
    auto tk = to_imu_tk(c, &Q);
    ASSERT_TRUE(tk.ok()) << e << ": " << tk.error().message;
    ASSERT_TRUE(all_finite(*tk)) << e;
    EXPECT_EQ(tk->T, tk1->T) << e;
    EXPECT_EQ(tk->k, tk1->k * s) << e;
    EXPECT_EQ(Q, Q1) << e;
    auto fe = to_ferraris(c);
    ASSERT_TRUE(fe.ok()) << e << ": " << fe.error().message;
    EXPECT_EQ(fe->R, fe1->R) << e;
    EXPECT_EQ(fe->k, fe1->k / s) << e;
    auto back = from_ferraris(*fe);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EIGEN_NEAR(Mat3(back->S / s), unit.S, 1e-15);
  }
}

TEST(Calibration, ResultsTooLargeForADoubleAreErrors) {
  // S of 1e-310 (subnormal, well conditioned): S^-1 is 1e310.
  TriadCalibration tiny{Mat3::Identity() * 1e-310, Vec3::Zero()};
  auto inv = tiny.inverse();
  ASSERT_FALSE(inv.ok());
  EXPECT_EQ(inv.error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(inv.error().message,
            "calibration: an element of the inverse S^-1 is too large for a double (overflow)");
  auto fe = to_ferraris(tiny);
  ASSERT_FALSE(fe.ok());
  EXPECT_EQ(fe.error().message,
            "to_ferraris: an element of K is too large for a double (overflow)");
  EXPECT_EQ(fe.error().code, ErrorCode::invalid_argument);
  // -S*b overflows.
  TriadCalibration big{Mat3::Identity() * 1e200, Vec3(1e200, 0, 0)};
  auto ib = big.inverse();
  ASSERT_FALSE(ib.ok());
  EXPECT_EQ(ib.error().message,
            "calibration: an element of the inverse's bias -S*b is too large "
            "for a double (overflow)");
  EXPECT_EQ(ib.error().code, ErrorCode::invalid_argument);
  // K of 1e-310: S = R^-1 K^-1 is 1e310.
  FerrarisForm f;
  f.k = Vec3(1, 1e-310, 1);
  auto c = from_ferraris(f);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(c.error().message,
            "from_ferraris: an element of S = R^-1 K^-1 is too large for a double (overflow)");
  // (to_imu_tk needs no such case: its K and T are bounded by the largest
  // singular value and the condition number of S, which the singularity
  // check bounds; its intermediate squares are covered by the test above.)
}
