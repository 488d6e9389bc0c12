// Multi-position accelerometer calibration: recovery in three unit systems,
// errors, coverage, the recording path, the Cramér–Rao bound against a
// brute-force Fisher information with orientation nuisance parameters, and a
// short Monte Carlo against the bound.
#include "imucal/multi_position.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "imucal/sim.hpp"
#include "imucal/statistics.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

constexpr double kLsbPerG = 16384.0;  // MPU-6050 at +-2 g

/// A sensor with an MPU-6050-like error budget: scale +-3 %, non-orthogonality
/// +-2 deg, bias +-50 mg; raw = S^-1 f + b with raw in `raw_per_unit` per
/// calibrated unit. S = R T K with a random output rotation R (so S is not
/// triangular and the fit must find its triangular form).
TriadCalibration random_truth(std::mt19937_64& rng, double raw_per_unit, double gravity) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat3 T = Mat3::Identity();
  T(0, 1) = std::tan(2.0 * kRadPerDeg * u(rng));
  T(0, 2) = std::tan(2.0 * kRadPerDeg * u(rng));
  T(1, 2) = std::tan(2.0 * kRadPerDeg * u(rng));
  Vec3 k;
  for (int j = 0; j < 3; ++j) k(j) = 1.0 / (raw_per_unit * (1.0 + 0.03 * u(rng)));
  TriadCalibration c;
  c.S = test::random_rotation(rng) * T * k.asDiagonal();
  for (int j = 0; j < 3; ++j) c.b(j) = 0.05 * gravity * raw_per_unit * u(rng);
  return c;
}

/// Noise-free raw means of `poses` (specific force of magnitude g).
std::vector<Vec3> raw_means(const TriadCalibration& truth, const std::vector<SimPose>& poses,
                            double gravity) {
  const Mat3 Sinv = truth.S.inverse();
  std::vector<Vec3> m;
  for (const auto& p : poses) {
    const Vec3 f = p.housing_to_world.transpose() * Vec3(0, 0, gravity);
    m.push_back(Sinv * f + truth.b);
  }
  return m;
}

void expect_params_near(const MultiPositionVector& est, const MultiPositionVector& truth,
                        double rel) {
  for (int j = 0; j < 3; ++j)
    EXPECT_NEAR(est(j), truth(j), rel * truth.segment<3>(3).cwiseInverse().maxCoeff()) << j;
  for (int j = 3; j < 6; ++j) EXPECT_NEAR(est(j) / truth(j), 1.0, rel) << j;
  for (int j = 6; j < 9; ++j) EXPECT_NEAR(est(j), truth(j), rel) << j;
}

struct Units {
  const char* name;
  double gravity;       // calibrated magnitude
  double raw_per_unit;  // raw units per calibrated unit
};

TEST(MultiPosition, RecoversNoiseFreeTruthInCountsGAndMps2WithoutGuess) {
  const Units units[] = {
      {"g", 1.0, 1.0}, {"m/s^2", kStandardGravity_mps2, 1.0}, {"counts -> g", 1.0, kLsbPerG}};
  std::mt19937_64 rng(7);
  for (const auto& un : units) {
    SCOPED_TRACE(un.name);
    const TriadCalibration truth = random_truth(rng, un.raw_per_unit, un.gravity);
    const auto m = raw_means(truth, random_poses(12, 3, 1.0, 1.0), un.gravity);
    for (auto w : {MultiPositionWeighting::efficient, MultiPositionWeighting::uniform}) {
      MultiPositionOptions o;
      o.gravity = un.gravity;
      o.weighting = w;
      auto r = calibrate_multi_position(m, o);
      ASSERT_TRUE(r.ok()) << r.error().message;
      const auto expect = multi_position_parameters(truth);
      ASSERT_TRUE(expect.ok());
      expect_params_near(r->parameters, *expect, 1e-9);
      EXPECT_TRUE(r->solver_status.rfind("converged", 0) == 0) << r->solver_status;
      EXPECT_EQ(r->initialisation, "ellipsoid");
      EXPECT_LT(r->quality.rms_after, 1e-9 * un.gravity);
      EXPECT_EQ(r->pose_count, 12u);
      EXPECT_EQ(r->distinct_directions, 12u);
      EXPECT_GT(r->coverage, 0.5);
      EXPECT_GE(r->iterations, 1);
      // The triangular S is the truth up to the output rotation.
      EXPECT_TRUE(r->calibration.S.isUpperTriangular(0.0));
      const Mat3 Q = truth.S * r->calibration.S.inverse();
      EXPECT_EIGEN_NEAR(Q.transpose() * Q, Mat3::Identity(), 1e-9);
      EXPECT_NEAR(Q.determinant(), 1.0, 1e-9);
      // Forms agree with each other.
      EXPECT_EIGEN_NEAR(from_imu_tk(r->imu_tk).S, r->calibration.S, 1e-15);
      auto fe = from_ferraris(r->ferraris);
      ASSERT_TRUE(fe.ok());
      EXPECT_EIGEN_NEAR(fe->S * un.raw_per_unit, r->calibration.S * un.raw_per_unit, 1e-12);
      // The inter-axis angles are frame invariant.
      EXPECT_EIGEN_NEAR(r->nonorthogonality_deg, sensor_axis_nonorthogonality_deg(truth.S), 1e-7);
      EXPECT_EIGEN_NEAR(r->nonorthogonality_deg, sensor_axis_nonorthogonality_deg(r->calibration.S),
                        1e-9);
    }
  }
}

TEST(MultiPosition, ExactlyNinePosesWithoutNoiseHasNoCovariance) {
  std::mt19937_64 rng(11);
  const TriadCalibration truth = random_truth(rng, kLsbPerG, 1.0);
  const auto m = raw_means(truth, random_poses(9, 5, 1.0, 1.0), 1.0);
  auto r = calibrate_multi_position(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_params_near(r->parameters, *multi_position_parameters(truth), 1e-8);
  EXPECT_TRUE(std::isnan(r->uncertainty.std_dev(0)));
  EXPECT_HAS(r->covariance_source, "unavailable");
  bool warned = false;
  for (const auto& w : r->warnings) warned |= w.find("exactly 9 poses") != std::string::npos;
  EXPECT_TRUE(warned);
}

/// Noisy pose statistics of a simulated MPU-6050 (counts).
struct NoisySession {
  TriadCalibration truth;
  std::vector<BlockStats> stats;
  std::vector<Vec3> expected;
  std::vector<std::size_t> counts;
  double sample_sigma = 0.0;
};

NoisySession noisy_session(std::uint64_t seed, std::size_t n_poses, double still_s = 3.0) {
  std::mt19937_64 rng(seed);
  NoisySession s;
  s.truth = random_truth(rng, kLsbPerG, 1.0);
  SimSensor sensor;
  sensor.accel = s.truth;
  sensor.accel_noise_density = 400e-6 * kLsbPerG;
  sensor.accel_lsb = 1.0;
  sensor.accel_full_scale = 32767.0;
  SimOptions o;
  o.rate_hz = 100.0;
  o.seed = seed;
  o.with_gyro = false;
  s.sample_sigma = sensor.accel_noise_density * std::sqrt(o.rate_hz);
  auto sim = simulate(sensor, random_poses(n_poses, seed + 1000, still_s, 2.0), o);
  EXPECT_TRUE(sim.ok());
  for (const auto& iv : sim->still) {
    auto bs = block_stats(sim->recording.accel, iv.begin, iv.end);
    EXPECT_TRUE(bs.ok());
    s.stats.push_back(*bs);
    s.expected.push_back(iv.accel_raw_expected);
    s.counts.push_back(iv.end - iv.begin);
  }
  return s;
}

TEST(MultiPosition, NoisyBlockStatsGiveCalibratedUncertainty) {
  const NoisySession s = noisy_session(21, 15);
  MultiPositionOptions o;
  o.input_gravity = kLsbPerG;
  auto r = calibrate_multi_position(s.stats, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->noise_known);
  EXPECT_EQ(r->covariance_source, "per-pose noise (BlockStats)");
  EXPECT_GT(r->reduced_chi2, 0.02);
  EXPECT_LT(r->reduced_chi2, 5.0);
  EXPECT_EQ(r->solver_runs, 2);
  const MultiPositionVector truth = *multi_position_parameters(s.truth);
  const MultiPositionVector z = (r->parameters - truth).cwiseQuotient(r->uncertainty.std_dev);
  EXPECT_LT(z.cwiseAbs().maxCoeff(), 5.0) << z.transpose();
  // Typical MPU-6050 figures: bias ~0.1-0.3 mg, scale ~100-300 ppm, angles ~0.01-0.03 deg.
  EXPECT_LT(r->uncertainty.bias_sigma_calibrated.maxCoeff(), 1e-3);
  EXPECT_LT(r->uncertainty.scale_sigma_ppm.maxCoeff(), 1000.0);
  EXPECT_LT(r->uncertainty.nonorthogonality_sigma_deg.maxCoeff(), 0.1);
  // The reported covariance is the Cramér–Rao bound evaluated at the estimate.
  auto crb = crb_multi_position(s.truth, s.expected, s.sample_sigma, s.counts, 1.0);
  ASSERT_TRUE(crb.ok()) << crb.error().message;
  for (int j = 0; j < 9; ++j)
    EXPECT_NEAR(r->uncertainty.std_dev(j) / crb->std_dev(j), 1.0, 0.2) << j;
  EXPECT_TRUE(r->quality.warnings.empty());
  EXPECT_LT(r->quality.rms_after, 1e-3);
  EXPECT_GT(r->quality.rms_before, 100.0);  // raw counts vs 16384

  // Means only (covariance from residuals) and counts: same estimate scale.
  std::vector<Vec3> means;
  for (const auto& b : s.stats) means.push_back(b.mean);
  auto rm = calibrate_multi_position(means, o);
  ASSERT_TRUE(rm.ok()) << rm.error().message;
  EXPECT_FALSE(rm->noise_known);
  EXPECT_HAS(rm->covariance_source, "residuals");
  EXPECT_TRUE(std::isnan(rm->reduced_chi2));
  auto rc = calibrate_multi_position(means, s.counts, o);
  ASSERT_TRUE(rc.ok()) << rc.error().message;
  EXPECT_EIGEN_NEAR(rc->parameters.tail<6>(), rm->parameters.tail<6>(), 1e-3);
  // With 6 residual dof the scaled covariance is within a factor ~3 of the known one.
  for (int j = 0; j < 9; ++j) {
    const double ratio = rm->uncertainty.std_dev(j) / r->uncertainty.std_dev(j);
    EXPECT_GT(ratio, 0.2) << j;
    EXPECT_LT(ratio, 3.0) << j;
  }
}

TEST(MultiPosition, RejectsTooFewPosesAndNamesCounts) {
  std::mt19937_64 rng(3);
  const TriadCalibration truth = random_truth(rng, 1.0, 1.0);
  const auto m = raw_means(truth, random_poses(8, 1, 1.0, 1.0), 1.0);
  auto r = calibrate_multi_position(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "got 8 pose means");
  EXPECT_HAS(r.error().message, "at least 9");
}

TEST(MultiPosition, RejectsRepeatedPosesAndCountsDistinctDirections) {
  std::mt19937_64 rng(4);
  const TriadCalibration truth = random_truth(rng, 1.0, 1.0);
  auto m = raw_means(truth, random_poses(6, 2, 1.0, 1.0), 1.0);
  const auto copy = m;
  for (const auto& a : copy) m.push_back(a + Vec3(1e-4, -1e-4, 2e-4));  // same poses again
  auto r = calibrate_multi_position(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "only 6 distinct directions") << r.error().message;
}

// Issue 14 item 9: raw unsigned counts with the zero at 32768 (8 g at 4065
// counts per g): every raw mean points within a few degrees of (1, 1, 1) from
// the origin, which made "the 41 poses point in only 2 distinct directions".
TEST(MultiPosition, CalibratesRawUnsignedCountsWithAZeroOffsetOfSeveralG) {
  std::mt19937_64 rng(91);
  const SimSensor sensor = unsigned_counts_sensor(rng);
  SimOptions so;
  so.seed = 91;
  so.move_accel_rms = 0.3;  // hand rotations
  const auto poses = hand_held_poses();
  ASSERT_EQ(poses.size(), 41u);
  auto sim = simulate(sensor, poses, so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  // The premise: seen from the origin the poses are not distinct.
  double widest = 0.0;
  for (const auto& a : sim->still)
    for (const auto& b : sim->still)
      widest = std::max(widest, std::acos(std::min(1.0, a.accel_raw_expected.normalized().dot(
                                                            b.accel_raw_expected.normalized()))));
  EXPECT_LT(widest * kDegPerRad, 12.0);

  MultiPositionOptions o;
  o.input_gravity = kUnsignedCountsPerG;
  auto r = calibrate_multi_position(sim->recording, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->detection.intervals.size(), 41u);
  EXPECT_EQ(r->fit.distinct_directions, 41u);
  EXPECT_EQ(r->fit.initialisation, "ellipsoid");
  EXPECT_GT(r->fit.coverage, 0.8);
  const MultiPositionVector truth = *multi_position_parameters(sensor.accel);
  EXPECT_NEAR(truth(0), kUnsignedZeroCounts, 300.0);  // the offset is in the truth
  const MultiPositionVector z =
      (r->fit.parameters - truth).cwiseQuotient(r->fit.uncertainty.std_dev);
  EXPECT_LT(z.cwiseAbs().maxCoeff(), 5.0) << z.transpose();
  EXPECT_LT(r->fit.quality.rms_after, 2e-3);

  // The means alone (no noise) with the same offset: exact.
  std::vector<Vec3> m;
  for (const auto& iv : sim->still) m.push_back(iv.accel_raw_expected);
  auto rm = calibrate_multi_position(m);
  ASSERT_TRUE(rm.ok()) << rm.error().message;
  expect_params_near(rm->parameters, truth, 1e-6);

  // Repeated poses are still counted as repeated with the offset.
  std::vector<Vec3> rep(m.begin(), m.begin() + 6);
  for (std::size_t i = 0; i < 6; ++i) rep.push_back(m[i] + Vec3(0.5, -0.5, 1.0));
  auto rr = calibrate_multi_position(rep);
  ASSERT_FALSE(rr.ok());
  EXPECT_HAS(rr.error().message, "only 6 distinct directions");
  EXPECT_EQ(rr.error().code, ErrorCode::degenerate);
}

TEST(MultiPosition, RejectsNonFiniteAndZeroInputNamingTheIndex) {
  std::mt19937_64 rng(5);
  const TriadCalibration truth = random_truth(rng, 1.0, 1.0);
  auto m = raw_means(truth, random_poses(12, 2, 1.0, 1.0), 1.0);
  auto bad = m;
  bad[4].y() = std::nan("");
  auto r = calibrate_multi_position(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(r.error().message, "pose 4");
  bad = m;
  bad[7].setZero();
  r = calibrate_multi_position(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "pose 7");

  MultiPositionOptions o;
  o.gravity = -1.0;
  r = calibrate_multi_position(m, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  // Issue 16: "not set" is an empty optional, not 0; a set input_gravity must be > 0.
  MultiPositionOptions zero_input;
  zero_input.input_gravity = 0.0;
  EXPECT_ERROR(calibrate_multi_position(m, zero_input), ErrorCode::invalid_argument,
               "input_gravity must be > 0 when set, got 0");
  r = calibrate_multi_position(m, std::vector<std::size_t>(3, 100));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
}

TEST(MultiPosition, ReportsNonConvergenceWithIterationsAndCost) {
  const NoisySession s = noisy_session(31, 14);
  MultiPositionOptions o;
  o.max_function_evaluations = 1;
  auto r = calibrate_multi_position(s.stats, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::not_converged);
  EXPECT_HAS(r.error().message, "iterations");
  EXPECT_HAS(r.error().message, "last cost");
  EXPECT_HAS(r.error().message, "limit 1");
}

TEST(MultiPosition, WarnsWhenInputIsAlreadyCalibrated) {
  std::vector<Vec3> m;
  for (const auto& p : random_poses(12, 9, 1.0, 1.0))
    m.push_back(p.housing_to_world.transpose() * Vec3(0, 0, 1.0));
  auto r = calibrate_multi_position(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(r->calibration.S, Mat3::Identity(), 1e-9);
  EXPECT_EIGEN_NEAR(r->calibration.b, Vec3::Zero(), 1e-9);
  bool warned = false;
  for (const auto& w : r->warnings) warned |= w.find("already calibrated") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(MultiPosition, CoverageWarnsOnAHemisphereAndRejectsAPlane) {
  std::mt19937_64 rng(6);
  const TriadCalibration truth = random_truth(rng, 1.0, 1.0);
  // Upper hemisphere: Fibonacci points with z > 0.
  std::vector<Vec3> up;
  const double ga = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < 16; ++i) {
    const double z = 1.0 - (i + 0.5) / 16.0;
    const double rr = std::sqrt(1.0 - z * z);
    up.emplace_back(rr * std::cos(ga * i), rr * std::sin(ga * i), z);
  }
  std::vector<Vec3> m;
  const Mat3 Sinv = truth.S.inverse();
  for (const auto& u : up) m.push_back(Sinv * u + truth.b);
  auto r = calibrate_multi_position(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->coverage, 0.25, 0.08);  // an evenly covered hemisphere
  bool warned = false;
  for (const auto& w : r->warnings) warned |= w.find("low pose coverage") != std::string::npos;
  EXPECT_TRUE(warned);

  // A full Fibonacci sphere covers well.
  auto rs = calibrate_multi_position(raw_means(truth, random_poses(16, 1, 1, 1), 1.0));
  ASSERT_TRUE(rs.ok());
  EXPECT_GT(rs->coverage, 0.8);
  EXPECT_EQ(rs->octants_covered, 8);

  // A great circle: the poses cannot determine the ellipsoid.
  m.clear();
  for (int i = 0; i < 12; ++i) {
    const double a = 2.0 * kPi * i / 12.0;
    m.push_back(Sinv * Vec3(std::cos(a), 0.0, std::sin(a)) + truth.b);
  }
  r = calibrate_multi_position(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "plane or cone");
}

TEST(MultiPosition, WarnsOnAnOutlyingPoseWithKnownNoise) {
  NoisySession s = noisy_session(61, 16);
  // Pose 5 off by ~50 sigma of its mean along its reading (a bump while "still").
  s.stats[5].mean += 50.0 * s.stats[5].u_a.norm() * s.stats[5].mean.normalized();
  auto r = calibrate_multi_position(s.stats);
  ASSERT_TRUE(r.ok()) << r.error().message;
  bool outlier = false, chi2 = false;
  for (const auto& w : r->warnings) {
    outlier |= w.find("pose 5: residual") != std::string::npos;
    chi2 |= w.find("reduced chi-square") != std::string::npos;
  }
  EXPECT_TRUE(outlier);
  EXPECT_TRUE(chi2);
  EXPECT_GT(r->reduced_chi2, 10.0);
}

TEST(MultiPosition, FallsBackToASphereStartWhenTheQuadricIsNotAnEllipsoid) {
  // Points on the hyperboloid x^2 + y^2 - z^2 = 1: the algebraic fit finds it
  // exactly (indefinite), so the start is a sphere fit; the result fits badly
  // and says so.
  std::vector<Vec3> h;
  for (int i = 0; i < 12; ++i) {
    const double a = 2.0 * kPi * i / 12.0, z = 0.8 * (i % 3 - 1);
    const double rr = std::sqrt(1.0 + z * z);
    h.emplace_back(rr * std::cos(a), rr * std::sin(a), z);
  }
  auto r = calibrate_multi_position(h);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->initialisation, "sphere");
  bool warned = false;
  for (const auto& w : r->warnings)
    warned |= w.find("do not lie on an ellipsoid") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(MultiPosition, CalibratesASimulatedRecording) {
  std::mt19937_64 rng(41);
  SimSensor sensor;
  sensor.accel = random_truth(rng, kLsbPerG, 1.0);
  sensor.accel_noise_density = 400e-6 * kLsbPerG;
  sensor.accel_lsb = 1.0;
  sensor.gyro_noise_density = 0.005 * 131.0;
  sensor.gyro.S = Mat3::Identity() / 131.0;
  sensor.gyro_lsb = 1.0;
  SimOptions so;
  so.seed = 41;
  auto sim = simulate(sensor, random_poses(14, 41, 3.0, 2.0), so);
  ASSERT_TRUE(sim.ok());
  MultiPositionOptions o;
  o.input_gravity = kLsbPerG;
  auto r = calibrate_multi_position(sim->recording, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->detection.intervals.size(), 14u);
  EXPECT_EQ(r->fit.pose_count, 14u);
  EXPECT_TRUE(r->fit.noise_known);
  const MultiPositionVector truth = *multi_position_parameters(sensor.accel);
  const MultiPositionVector z =
      (r->fit.parameters - truth).cwiseQuotient(r->fit.uncertainty.std_dev);
  EXPECT_LT(z.cwiseAbs().maxCoeff(), 5.0) << z.transpose();

  // A six-position recording has too few poses.
  auto six = simulate(sensor, six_position_poses(3.0, 2.0), so);
  ASSERT_TRUE(six.ok());
  auto r6 = calibrate_multi_position(six->recording, o);
  ASSERT_FALSE(r6.ok());
  EXPECT_EQ(r6.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r6.error().message, "found 6 still intervals") << r6.error().message;
  EXPECT_HAS(r6.error().message, "at least 9");
}

// The bound against the Fisher information of the full measurement model,
// m_i = S(theta)^-1 g u_i + b, with 2 orientation nuisance parameters per pose,
// eliminated by inverting the whole (9 + 2N) x (9 + 2N) matrix.
TEST(MultiPosition, CrbMatchesBruteForceFisherWithOrientationNuisance) {
  std::mt19937_64 rng(51);
  const double g = 1.0;
  const TriadCalibration truth = random_truth(rng, kLsbPerG, g);
  const MultiPositionVector th = *multi_position_parameters(truth);
  const auto poses = random_poses(11, 8, 1.0, 1.0);
  const auto m = raw_means(truth, poses, g);
  const std::size_t N = m.size();
  std::vector<double> sigma(N);
  for (std::size_t i = 0; i < N; ++i) sigma[i] = 0.5 + 0.1 * static_cast<double>(i);  // counts

  auto S_of = [](const MultiPositionVector& t) {
    Mat3 T = Mat3::Identity();
    T(0, 1) = t(6);
    T(0, 2) = t(7);
    T(1, 2) = t(8);
    return Mat3(T * t.segment<3>(3).asDiagonal());
  };
  const Mat3 S = S_of(th);
  // True directions in the triangular frame and tangent bases.
  std::vector<Vec3> u(N), e1(N), e2(N);
  for (std::size_t i = 0; i < N; ++i) {
    u[i] = (S * (m[i] - th.head<3>())).normalized();
    e1[i] = u[i].unitOrthogonal();
    e2[i] = u[i].cross(e1[i]);
  }
  const int P = 9 + 2 * static_cast<int>(N);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(P, P);
  for (std::size_t i = 0; i < N; ++i) {
    auto model = [&](const MultiPositionVector& t, double a, double b) {
      const Vec3 ui = (u[i] + a * e1[i] + b * e2[i]).normalized();
      return Vec3(S_of(t).inverse() * (g * ui) + t.head<3>());
    };
    Eigen::Matrix<double, 3, Eigen::Dynamic> J = Eigen::MatrixXd::Zero(3, P);
    for (int j = 0; j < 9; ++j) {
      // Steps relative to each parameter's natural scale: 1/k for the bias
      // (raw units per g), k for the scales, 1 for the triangle terms.
      const double scale = j < 3 ? 1.0 / th(3 + j) : (j < 6 ? th(j) : 1.0);
      const double h = 1e-6 * std::abs(scale);
      MultiPositionVector tp = th, tm = th;
      tp(j) += h;
      tm(j) -= h;
      J.col(j) = (model(tp, 0, 0) - model(tm, 0, 0)) / (2 * h);
    }
    const double h = 1e-6;
    J.col(9 + 2 * static_cast<int>(i)) = (model(th, h, 0) - model(th, -h, 0)) / (2 * h);
    J.col(10 + 2 * static_cast<int>(i)) = (model(th, 0, h) - model(th, 0, -h)) / (2 * h);
    F += J.transpose() * J / (sigma[i] * sigma[i]);
  }
  const Eigen::VectorXd d = F.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd C = (d.asDiagonal() * F * d.asDiagonal()).inverse();
  const Eigen::MatrixXd Cov = d.asDiagonal() * C * d.asDiagonal();

  auto crb = crb_multi_position(truth, m, sigma, g);
  ASSERT_TRUE(crb.ok()) << crb.error().message;
  for (int a = 0; a < 9; ++a)
    for (int b = 0; b < 9; ++b)
      EXPECT_NEAR(crb->covariance(a, b), Cov(a, b), 1e-5 * std::sqrt(Cov(a, a) * Cov(b, b)))
          << a << "," << b;

  // Errors.
  EXPECT_FALSE(crb_multi_position(truth, m, std::vector<double>(N - 1, 1.0), g).ok());
  auto bad = sigma;
  bad[2] = 0.0;
  auto e = crb_multi_position(truth, m, bad, g);
  ASSERT_FALSE(e.ok());
  EXPECT_HAS(e.error().message, "pose 2");
  const std::vector<Vec3> few(m.begin(), m.begin() + 8);
  e = crb_multi_position(truth, few, std::vector<double>(8, 1.0), g);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::degenerate);
}

// Short Monte Carlo: the RMS error of each parameter group over trials is
// within 1.5x the RMS of sqrt(CRB) (the bench runs 200+ trials against 1.2x).
TEST(MultiPosition, MonteCarloErrorsAreAtTheCramerRaoBound) {
  const int trials = 30;
  double e2[3] = {0, 0, 0}, c2[3] = {0, 0, 0};
  double z2 = 0.0;
  int nz = 0;
  for (int t = 0; t < trials; ++t) {
    const NoisySession s =
        noisy_session(1000 + static_cast<std::uint64_t>(t), 12 + static_cast<std::size_t>(t % 7));
    MultiPositionOptions o;
    o.input_gravity = kLsbPerG;
    auto r = calibrate_multi_position(s.stats, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    auto crb = crb_multi_position(s.truth, s.expected, s.sample_sigma, s.counts, 1.0);
    ASSERT_TRUE(crb.ok()) << crb.error().message;
    const MultiPositionVector th = *multi_position_parameters(s.truth);
    const Mat3 S_true = from_imu_tk(*to_imu_tk(s.truth)).S;
    const Vec3 eb = S_true * (r->parameters.head<3>() - th.head<3>());
    const Vec3 ek =
        (r->parameters.segment<3>(3) - th.segment<3>(3)).cwiseQuotient(th.segment<3>(3)) * 1e6;
    const Vec3 ea = r->nonorthogonality_deg - sensor_axis_nonorthogonality_deg(s.truth.S);
    e2[0] += eb.squaredNorm();
    c2[0] += crb->bias_sigma_calibrated.squaredNorm();
    e2[1] += ek.squaredNorm();
    c2[1] += crb->scale_sigma_ppm.squaredNorm();
    e2[2] += ea.squaredNorm();
    c2[2] += crb->nonorthogonality_sigma_deg.squaredNorm();
    const MultiPositionVector z = (r->parameters - th).cwiseQuotient(r->uncertainty.std_dev);
    z2 += z.squaredNorm();
    nz += 9;
  }
  const char* names[3] = {"bias", "scale", "non-orthogonality"};
  for (int gidx = 0; gidx < 3; ++gidx) {
    const double ratio = std::sqrt(e2[gidx] / c2[gidx]);
    EXPECT_LT(ratio, 1.5) << names[gidx];
    EXPECT_GT(ratio, 0.6) << names[gidx];
  }
  // The reported 1-sigma uncertainties describe the errors.
  const double zrms = std::sqrt(z2 / nz);
  EXPECT_GT(zrms, 0.7);
  EXPECT_LT(zrms, 1.4);
}

}  // namespace
}  // namespace imucal
