// Uncertainty of the Gram–Schmidt 3-pose method (first-order propagation of the
// pose means' u_A and the bias's u, gram_schmidt.hpp), checked against the
// analytic first-order result for an ideal sensor and by Monte Carlo on
// simulated recordings (sim.hpp) of one MPU-6050-like sensor.
//
// Monte Carlo tolerance. For T = 300 independent trials of a Gaussian output
// the sample standard deviation s has a relative spread of 1 / sqrt(2 (T - 1))
// = 4.1 %. The propagated u is the RMS over the trials of each trial's u (each
// computed from that trial's u_A, whose own spread averages out). The band
// 0.8 <= s / u <= 1.25 lies 4.9 and 5.6 spreads away; over the 18 compared
// outputs of a test the chance of a false failure is below 1e-4. A wrong
// Jacobian (a missing input, a factor 2 in the bias rule, a missing bias
// correlation) moves the ratio by far more than this band.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "imucal/gram_schmidt.hpp"
#include "imucal/procedure.hpp"
#include "imucal/sim.hpp"
#include "imucal/statistics.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

constexpr double kLsbPerG = test::kMpu6050LsbPerG;

/// The MPU-6050-like sensor of test_util.hpp with the chip turned 0.7 deg in its housing.
SimSensor sensor() {
  SimSensor s = test::mpu6050_counts_sensor();
  s.mounting = Eigen::AngleAxisd(0.7 * kRadPerDeg, Vec3(1, -2, 3).normalized()).toRotationMatrix();
  return s;
}

/// Runs the table procedure on one simulated recording with the true still
/// segments; `bias` given (with its u) or the 3-pose rule.
TableProcedureResult run_once(const SimSensor& s, double still_s, std::uint64_t seed,
                              const std::optional<Vec3>& bias = std::nullopt,
                              const Vec3& bias_u = Vec3::Zero()) {
  SimOptions so;
  so.rate_hz = 100.0;
  so.seed = seed;
  so.with_gyro = false;
  auto sim = simulate(s, gram_schmidt_poses(still_s, 1.0), so);
  EXPECT_TRUE(sim.ok()) << sim.error().message;
  TableProcedureOptions o;
  o.method.input_gravity = kLsbPerG;
  o.bias = bias;
  o.bias_u = bias_u;
  for (const auto& iv : sim->still) o.segments.push_back({iv.begin, iv.end});
  auto r = run_table_procedure(sim->recording, o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->result.has_uncertainty);
  return *r;
}

/// The compared outputs of one result, and their propagated uncertainties:
/// S (9, column-major), b, sensitivity (relative, ppm), axis angles, mounting rpy.
using Out = Eigen::Matrix<double, 21, 1>;
Out values(const GramSchmidtResult& g) {
  Out y;
  y.head<9>() = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(g.calibration.S.data());
  y.segment<3>(9) = g.calibration.b;
  y.segment<3>(12) = g.sensitivity;
  y.segment<3>(15) = g.axis_angles_before_rad;
  y.segment<3>(18) = g.mounting_rpy_rad;
  return y;
}
Out sigmas(const GramSchmidtResult& g) {
  const auto& u = g.uncertainty;
  Out y;
  y.head<9>() = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(u.S.data());
  y.segment<3>(9) = u.bias;
  y.segment<3>(12) = 1e-6 * u.sensitivity_ppm.cwiseProduct(g.sensitivity);
  y.segment<3>(15) = u.axis_angles_rad;
  y.segment<3>(18) = u.mounting_rpy_rad;
  return y;
}

std::string name_of(int k) {
  static const char* groups[] = {"b", "sensitivity", "axis angle", "mounting rpy"};
  if (k < 9) return "S(" + std::to_string(k % 3) + "," + std::to_string(k / 3) + ")";
  return std::string(groups[(k - 9) / 3]) + "[" + std::to_string((k - 9) % 3) + "]";
}

/// Monte Carlo: empirical std of every output over `trials` noise seeds vs
/// the RMS of the propagated u. `draw_bias` gives the bias of a trial (or
/// none for the 3-pose rule) and its u.
template <typename DrawBias>
void monte_carlo(const char* title, int trials, DrawBias draw_bias, const Vec3& bias_u) {
  const SimSensor s = sensor();
  Out sum = Out::Zero(), sum2 = Out::Zero(), u2 = Out::Zero();
  for (int t = 0; t < trials; ++t) {
    const auto r = run_once(s, 5.0, 1000 + static_cast<std::uint64_t>(t), draw_bias(), bias_u);
    const Out y = values(r.result);
    sum += y;
    sum2 += y.cwiseAbs2();
    u2 += sigmas(r.result).cwiseAbs2();
  }
  const double n = trials;
  const Out mean = sum / n;
  const Out emp = ((sum2 - n * mean.cwiseAbs2()) / (n - 1)).cwiseMax(0.0).cwiseSqrt();
  const Out pred = (u2 / n).cwiseSqrt();
  std::printf("[%s] %d trials: output, empirical std, propagated u, ratio\n", title, trials);
  for (int k = 0; k < 21; ++k) {
    // S above the diagonal is exactly zero in every trial, and so is its u.
    if (k == 3 || k == 6 || k == 7) {
      EXPECT_EQ(pred(k), 0.0) << name_of(k);
      EXPECT_EQ(emp(k), 0.0) << name_of(k);
      continue;
    }
    const double ratio = emp(k) / pred(k);
    std::printf("[%s]   %-16s %12.5g %12.5g %7.3f\n", title, name_of(k).c_str(), emp(k), pred(k),
                ratio);
    EXPECT_GT(ratio, 0.8) << name_of(k) << ": empirical " << emp(k) << ", propagated " << pred(k);
    EXPECT_LT(ratio, 1.25) << name_of(k) << ": empirical " << emp(k) << ", propagated " << pred(k);
  }
}

}  // namespace

TEST(GramSchmidtUncertainty, IdealSensorMatchesTheAnalyticFirstOrderResult) {
  // M = I + dM factors as (I + dL)(I + dW), dW antisymmetric: dL_ii = dM_ii,
  // dL_ij = dM_ij + dM_ji below the diagonal, and dS = -dL. With the bias
  // given exactly, u(S_ii) = u(M_ii), u(S_ij) = sqrt(u(M_ij)^2 + u(M_ji)^2)
  // (i > j), M_ij = component i of pose j.
  std::array<BlockStats, 3> poses;
  const Mat3 u_m = (Mat3() << 1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4, 7e-4, 8e-4, 9e-4).finished();
  for (int j = 0; j < 3; ++j) {
    poses[j].count = 500;
    poses[j].mean = Vec3::Unit(j);
    poses[j].u_a = u_m.col(j);
  }
  auto r = calibrate_gram_schmidt(poses, BiasEstimate{Vec3::Zero(), Vec3::Zero()});
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->has_uncertainty);
  Mat3 want = Mat3::Zero();
  for (int i = 0; i < 3; ++i) {
    want(i, i) = u_m(i, i);
    for (int j = 0; j < i; ++j) want(i, j) = std::hypot(u_m(i, j), u_m(j, i));
  }
  EXPECT_EIGEN_NEAR(r->uncertainty.S, want, 1e-12);
  EXPECT_EIGEN_NEAR(r->uncertainty.bias, Vec3::Zero(), 0.0);
  // Sensitivity |row i of M|: its derivative is the unit row, e_i, so u = u(M_ii) (1e6 ppm per g).
  EXPECT_EIGEN_NEAR(r->uncertainty.sensitivity_ppm, Vec3(1e2, 5e2, 9e2), 1e-6);

  // A given bias with u: dM_ij = dm_j(i) - db_i, so u(S_ii)^2 gains u(b_i)^2 and,
  // from dL_ij = dM_ij + dM_ji, u(S_ij)^2 gains u(b_i)^2 + u(b_j)^2.
  const Vec3 ub(3e-4, 1e-4, 2e-4);
  auto rb = calibrate_gram_schmidt(poses, BiasEstimate{Vec3::Zero(), ub});
  ASSERT_TRUE(rb.ok());
  Mat3 want_b = Mat3::Zero();
  for (int i = 0; i < 3; ++i) {
    want_b(i, i) = std::hypot(u_m(i, i), ub(i));
    for (int j = 0; j < i; ++j)
      want_b(i, j) = std::sqrt(want(i, j) * want(i, j) + ub(i) * ub(i) + ub(j) * ub(j));
  }
  EXPECT_EIGEN_NEAR(rb->uncertainty.S, want_b, 1e-12);
  EXPECT_EIGEN_NEAR(rb->uncertainty.bias, ub, 1e-15);
}

TEST(GramSchmidtUncertainty, SameCalibrationAsTheMeansAndThreePoseBiasU) {
  const SimSensor s = sensor();
  const auto r = run_once(s, 5.0, 7);
  std::array<Vec3, 3> means;
  for (int j = 0; j < 3; ++j) means[j] = r.raw_stats[j].mean;
  GramSchmidtOptions o;
  o.input_gravity = kLsbPerG;
  auto plain = calibrate_gram_schmidt(means, o);
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->has_uncertainty);
  EXPECT_EIGEN_NEAR(plain->uncertainty.S, Mat3::Zero(), 0.0);
  EXPECT_EIGEN_NEAR(r.result.calibration.S, plain->calibration.S, 0.0);
  EXPECT_EIGEN_NEAR(r.result.calibration.b, plain->calibration.b, 0.0);
  // The propagated bias u is the 3-pose rule's own u (bias_three_pose()).
  EXPECT_EIGEN_NEAR(r.result.uncertainty.bias, r.bias.u, 1e-9 * r.bias.u.maxCoeff());
  // Zero u_A: zero uncertainty.
  std::array<BlockStats, 3> exact = r.raw_stats;
  for (auto& p : exact) p.u_a.setZero();
  auto z = calibrate_gram_schmidt(exact, o);
  ASSERT_TRUE(z.ok());
  EXPECT_TRUE(z->has_uncertainty);
  EXPECT_EIGEN_NEAR(z->uncertainty.S, Mat3::Zero(), 0.0);
}

TEST(GramSchmidtUncertainty, RejectsEmptyBlocksAndBadUncertainties) {
  std::array<BlockStats, 3> poses;
  for (int j = 0; j < 3; ++j) {
    poses[j].count = 10;
    poses[j].mean = Vec3::Unit(j);
  }
  poses[1].count = 0;
  auto r = calibrate_gram_schmidt(poses);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(r.error().message, "pose +Y up has no samples") << r.error().message;
  poses[1].count = 10;
  poses[2].u_a.y() = -1.0;
  r = calibrate_gram_schmidt(poses);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "pose +Z up: u_A");
  poses[2].u_a.y() = 0.0;
  r = calibrate_gram_schmidt(poses, BiasEstimate{Vec3::Zero(), Vec3(0, std::nan(""), 0)});
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "bias uncertainty");
}

TEST(GramSchmidtUncertainty, MonteCarloThreePoseBiasRule) {
  monte_carlo(
      "3-pose rule", 300, [] { return std::optional<Vec3>(); }, Vec3::Zero());
}

TEST(GramSchmidtUncertainty, MonteCarloGivenBiasWithItsUncertainty) {
  // Each trial's bias is the truth plus a draw of N(0, u_b): the bias's u
  // (here larger than the pose means' u_A of ~2.9 counts) must be propagated too.
  const Vec3 ub(6.0, 3.0, 9.0);  // counts
  const Vec3 truth = sensor().accel.b;
  std::mt19937_64 rng(99);
  std::normal_distribution<double> n(0.0, 1.0);
  monte_carlo(
      "given bias", 300,
      [&] { return std::optional<Vec3>(truth + Vec3(n(rng), n(rng), n(rng)).cwiseProduct(ub)); },
      ub);
}

TEST(GramSchmidtUncertainty, ScalesWithOneOverSqrtOfTheSamplesPerPose) {
  // 2 s and 8 s per pose at 100 Hz: 4 times the samples, half the u. Each
  // run's u rests on u_A estimated from 200 (800) samples (relative spread
  // 1 / sqrt(2 n) = 5 %); the mean over 20 seeds has about 1.2 % (0.6 %), so
  // the ratio has about 1.3 %: within 6 % of 2 is 4.5 spreads.
  const SimSensor s = sensor();
  Out short_u = Out::Zero(), long_u = Out::Zero();
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    short_u += sigmas(run_once(s, 2.0, seed).result);
    long_u += sigmas(run_once(s, 8.0, 500 + seed).result);
  }
  for (int k = 0; k < 21; ++k) {
    if (k == 3 || k == 6 || k == 7) continue;
    EXPECT_NEAR(short_u(k) / long_u(k), 2.0, 0.12) << name_of(k);
  }
}

}  // namespace imucal
