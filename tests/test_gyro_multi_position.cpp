// Gyroscope multi-position calibration: recovery of a known gyro (scale,
// misalignment, bias, angle random walk) within the stated 1-sigma, a raw
// unsigned-count session with no guesses, the bias options, the bad-input
// errors and the warnings of a design that rotates about one axis only.
#include "imucal/gyro_multi_position.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "imucal/multi_position.hpp"
#include "imucal/sim.hpp"
#include "imucal/sim_gyro.hpp"
#include "imucal/still.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

/// The gyro truth in the frame of the accelerometer's triangular (multi-
/// position) calibration: that frame is Q^T of the sensor frame, S_a = Q T K.
Mat3 gyro_truth_in_accel_frame(const SimSensor& s) {
  Mat3 Q;
  EXPECT_TRUE(to_imu_tk(s.accel, &Q).ok());
  return Q.transpose() * s.gyro.S;
}

/// An MPU-6050 class IMU with a gyro of +-3 % scale, +-2 deg misalignment,
/// +-2 deg/s bias, 0.005 deg/s/sqrt(Hz) (defaults of the populations).
SimSensor test_imu(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  SimSensor s = random_mpu6050(rng, {});
  apply_gyro_errors(rng, s, {});
  return s;
}

Result<SimResult> still_and_rotate(const SimSensor& s, std::size_t poses, std::uint64_t seed,
                                   double still_s = 3.0, double move_s = 3.0) {
  SimOptions o;
  o.seed = seed;
  return simulate(s, random_poses(poses, seed + 100, still_s, move_s), o);
}

TEST(GyroMultiPosition, RecoversAKnownGyroWithinItsStatedSigma) {
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SimSensor s = test_imu(seed);
    auto sim = still_and_rotate(s, 20, seed);
    ASSERT_TRUE(sim.ok()) << sim.error().message;
    GyroMultiPositionOptions go;
    go.output_per_rad_s = kDegPerRad;  // the simulator's gyro unit
    auto r = calibrate_imu_multi_position(sim->recording, {}, go);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const GyroMultiPositionResult& g = r->gyro;
    EXPECT_EQ(g.transitions_used, 19u);
    EXPECT_TRUE(g.bias_refined);
    EXPECT_TRUE(g.noise_known);
    EXPECT_TRUE(g.warnings.empty()) << g.warnings.front();
    // The starting point is several degrees off; the fit leaves the noise.
    EXPECT_GT(g.initial_rms_residual_deg, 0.5);
    EXPECT_LT(g.rms_residual_deg, 0.06);
    // The residuals are the modelled noise plus the accelerometer's error.
    EXPECT_GT(g.expected_reduced_chi2, 1.0);
    EXPECT_NEAR(g.reduced_chi2 / g.expected_reduced_chi2, 1.0, 0.8);

    const Mat3 truth = gyro_truth_in_accel_frame(s);
    const GyroAxisErrors e = gyro_axis_errors(g.calibration.S, truth);
    for (int j = 0; j < 3; ++j) {
      const double ss = g.uncertainty.scale_sigma_ppm(j) * 1e-6;
      const double as = g.uncertainty.axis_sigma_deg(j) * kRadPerDeg;
      EXPECT_GT(ss, 1e-5);
      EXPECT_LT(ss, 1e-3);
      EXPECT_LT(std::abs(e.scale(j)), 4.0 * ss) << "axis " << j;
      EXPECT_LT(e.axis_rad(j), 3.5 * as) << "axis " << j;  // RMS of a 2-component error
      const double be = g.calibration.b(j) - s.gyro.b(j);
      EXPECT_LT(std::abs(be), 4.0 * g.uncertainty.bias_sigma(j)) << "axis " << j;
      // Every element of S, in its own sigma.
      for (int i = 0; i < 3; ++i)
        EXPECT_LT(std::abs(g.calibration.S(j, i) - truth(j, i)), 4.5 * g.uncertainty.S_sigma(j, i));
    }
    // The true errors are far larger than the sigmas: the fit moved.
    const GyroAxisErrors e0 = gyro_axis_errors(Mat3::Identity() / 131.0, truth);
    EXPECT_GT(e0.scale.cwiseAbs().maxCoeff(), 0.005);
    // Per-transition figures.
    for (const auto& t : g.transitions) {
      EXPECT_TRUE(t.used);
      EXPECT_GT(t.rotation_deg, 10.0);
      EXPECT_LT(t.residual_deg, 0.2);
      EXPECT_GT(t.duration_s, 2.9);
    }
  }
}

TEST(GyroMultiPosition, RawUnsignedCountsWithoutGuesses) {
  // 414 counts per m/s^2 and 4770 counts per rad/s, zero at 32768 on every
  // axis, 41 hand-held poses after a long still start.
  const double counts_per_g = 414.0 * kStandardGravity_mps2;
  const double counts_per_dps = 4770.0 * kRadPerDeg;
  std::mt19937_64 rng(21);
  SimSensor s = unsigned_counts_sensor(rng, counts_per_g, kUnsignedZeroCounts, counts_per_dps);
  GyroPopulation gp;
  gp.counts_per_dps = counts_per_dps;
  gp.zero_counts = kUnsignedZeroCounts;
  apply_gyro_errors(rng, s, gp);
  SimOptions so;
  so.seed = 22;
  auto sim = simulate(s, hand_held_poses(), so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  // Every raw reading is near 32768: no sign, no zero.
  EXPECT_GT(sim->recording.gyro.front().minCoeff(), 32000.0);
  EXPECT_GT(sim->recording.accel.front().minCoeff(), 20000.0);

  MultiPositionOptions ao;
  ao.gravity = kStandardGravity_mps2;                         // accelerometer out in m/s^2
  auto r = calibrate_imu_multi_position(sim->recording, ao);  // gyro out in rad/s
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->detection.intervals.size(), 41u);
  EXPECT_EQ(r->gyro.transitions_used, 40u);
  // Accelerometer: gravity magnitude on every pose.
  EXPECT_LT(r->accel.quality.rms_after, 0.005);
  // Gyro in rad/s per count: the truth (deg/s per count) times pi / 180.
  const Mat3 truth = gyro_truth_in_accel_frame(s) * kRadPerDeg;
  EXPECT_NEAR(r->gyro.calibration.S(0, 0), 1.0 / 4770.0, 0.04 / 4770.0);
  const GyroAxisErrors e = gyro_axis_errors(r->gyro.calibration.S, truth);
  for (int j = 0; j < 3; ++j) {
    EXPECT_LT(std::abs(e.scale(j)), 4.0 * r->gyro.uncertainty.scale_sigma_ppm(j) * 1e-6);
    EXPECT_LT(e.axis_rad(j), 3.5 * r->gyro.uncertainty.axis_sigma_deg(j) * kRadPerDeg);
    EXPECT_LT(std::abs(r->gyro.calibration.b(j) - s.gyro.b(j)),
              4.0 * r->gyro.uncertainty.bias_sigma(j));
    EXPECT_LT(std::abs(e.scale(j)), 3e-4);
  }
  EXPECT_HAS(r->gyro.initialisation, "scale search");
  // A calibrated still reads zero rate.
  const Vec3 w = r->gyro.calibration.apply(sim->recording.gyro[100]);
  EXPECT_LT(w.norm(), 0.01);
}

TEST(GyroMultiPosition, BiasOptions) {
  const SimSensor s = test_imu(31);
  auto sim = still_and_rotate(s, 14, 31);
  ASSERT_TRUE(sim.ok());
  auto det = detect_still(sim->recording);
  ASSERT_TRUE(det.ok());
  Mat3 Q;
  auto tk = to_imu_tk(s.accel, &Q);
  ASSERT_TRUE(tk.ok());
  const TriadCalibration accel = from_imu_tk(*tk);  // the true accelerometer, triangular
  GyroMultiPositionOptions go;
  go.output_per_rad_s = kDegPerRad;
  go.bias_refinement = GyroBiasRefinement::fixed;
  auto held = calibrate_gyro_multi_position(sim->recording, accel, det->intervals, go);
  ASSERT_TRUE(held.ok()) << held.error().message;
  EXPECT_FALSE(held->bias_refined);
  EXPECT_EIGEN_NEAR(held->calibration.b, held->still_bias, 0.0);
  EXPECT_EQ(held->uncertainty.bias_sigma, Vec3::Zero());
  EXPECT_HAS(held->bias_source, "held");

  go.bias_refinement = GyroBiasRefinement::joint;
  go.bias_source = GyroBiasSource::first_still;
  auto joint = calibrate_gyro_multi_position(sim->recording, accel, det->intervals, go);
  ASSERT_TRUE(joint.ok()) << joint.error().message;
  EXPECT_TRUE(joint->bias_refined);
  EXPECT_HAS(joint->bias_source, "first still interval");
  EXPECT_GT(joint->uncertainty.bias_sigma.minCoeff(), 0.0);
  for (int j = 0; j < 3; ++j)
    EXPECT_LT(std::abs(joint->calibration.b(j) - s.gyro.b(j)),
              4.0 * joint->uncertainty.bias_sigma(j));

  // A given bias far off (5 deg/s) is held: the scale fit absorbs what it can
  // and the residuals show it.
  go.bias_refinement = GyroBiasRefinement::fixed;
  go.bias = s.gyro.b + Vec3::Constant(5.0 * 131.0);
  auto off = calibrate_gyro_multi_position(sim->recording, accel, det->intervals, go);
  ASSERT_TRUE(off.ok()) << off.error().message;
  EXPECT_EQ(off->bias_source, "given, held");
  EXPECT_GT(off->rms_residual_deg, 5.0 * held->rms_residual_deg);
  EXPECT_TRUE(test::any_contains(off->warnings, "times the noise"));

  // A given starting S in deg/s per count converges to the same answer.
  go.bias.reset();
  go.bias_source = GyroBiasSource::all_stills;
  go.initial_S = Mat3::Identity() / 131.0;
  auto given = calibrate_gyro_multi_position(sim->recording, accel, det->intervals, go);
  ASSERT_TRUE(given.ok());
  EXPECT_EQ(given->initialisation, "given initial_S");
  EXPECT_EIGEN_NEAR(given->calibration.S, held->calibration.S, 1e-9);
}

TEST(GyroMultiPosition, RotationsAboutOneAxisWarn) {
  // Twelve poses turned about the housing x axis only: the accelerometer sees
  // gravity in one plane (so use the true accelerometer), the gyro turns
  // about x only.
  const SimSensor s = test_imu(41);
  std::vector<SimPose> poses;
  for (int k = 0; k < 12; ++k) {
    SimPose p;
    p.housing_to_world = Eigen::AngleAxisd(1.1 * k, Vec3::UnitX()).toRotationMatrix();
    p.still_s = 3.0;
    p.move_s = 3.0;
    poses.push_back(p);
  }
  auto sim = simulate(s, poses, {});
  ASSERT_TRUE(sim.ok());
  auto det = detect_still(sim->recording);
  ASSERT_TRUE(det.ok());
  ASSERT_EQ(det->intervals.size(), 12u);
  Mat3 Q;
  auto tk = to_imu_tk(s.accel, &Q);
  ASSERT_TRUE(tk.ok());
  GyroMultiPositionOptions go;
  go.output_per_rad_s = kDegPerRad;
  auto r = calibrate_gyro_multi_position(sim->recording, from_imu_tk(*tk), det->intervals, go);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->rotation_axis_spread(1), 0.02);
  EXPECT_TRUE(test::any_contains(r->warnings, "about nearly one axis")) << r->warnings.size();
  EXPECT_TRUE(test::any_contains(r->warnings, "the scale of gyro axis y is poorly determined"));
  EXPECT_TRUE(test::any_contains(r->warnings, "only 11 rotations"));
  // The well-spread design of the same size gives no such warnings.
  auto good = still_and_rotate(s, 13, 41);
  ASSERT_TRUE(good.ok());
  auto det2 = detect_still(good->recording);
  ASSERT_TRUE(det2.ok());
  auto r2 = calibrate_gyro_multi_position(good->recording, from_imu_tk(*tk), det2->intervals, go);
  ASSERT_TRUE(r2.ok()) << r2.error().message;
  EXPECT_FALSE(test::any_contains(r2->warnings, "poorly determined"));
  EXPECT_FALSE(test::any_contains(r2->warnings, "one axis"));
  EXPECT_GT(r2->rotation_axis_spread(0), 0.1);
}

class GyroMultiPositionErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    s_ = test_imu(51);
    auto sim = still_and_rotate(s_, 12, 51);
    ASSERT_TRUE(sim.ok());
    sim_ = *sim;
    auto det = detect_still(sim_.recording);
    ASSERT_TRUE(det.ok());
    still_ = det->intervals;
    ASSERT_EQ(still_.size(), 12u);
    auto tk = to_imu_tk(s_.accel, nullptr);
    ASSERT_TRUE(tk.ok());
    accel_ = from_imu_tk(*tk);
    opt_.output_per_rad_s = kDegPerRad;
  }
  Result<GyroMultiPositionResult> run(const Recording& rec) const {
    return calibrate_gyro_multi_position(rec, accel_, still_, opt_);
  }
  /// A sample in the middle of the rotation after still interval k.
  std::size_t mid_rotation(std::size_t k) const {
    return (still_[k].end + still_[k + 1].begin) / 2;
  }
  SimSensor s_;
  SimResult sim_;
  std::vector<StillInterval> still_;
  TriadCalibration accel_;
  GyroMultiPositionOptions opt_;
};

TEST_F(GyroMultiPositionErrors, Baseline) { EXPECT_TRUE(run(sim_.recording).ok()); }

TEST_F(GyroMultiPositionErrors, NoGyroChannel) {
  Recording rec = sim_.recording;
  rec.gyro.clear();
  auto r = run(rec);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(r.error().message, "no gyroscope channel");
  auto both = calibrate_imu_multi_position(rec);
  ASSERT_FALSE(both.ok());
  EXPECT_HAS(both.error().message, "no gyroscope channel");
  EXPECT_EQ(both.error().code, ErrorCode::invalid_argument);
}

TEST_F(GyroMultiPositionErrors, TooFewTransitions) {
  const std::vector<StillInterval> few(still_.begin(), still_.begin() + 7);
  auto r = calibrate_gyro_multi_position(sim_.recording, accel_, few, opt_);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "only 6 usable rotations");
  EXPECT_HAS(r.error().message, "need at least 7");
  auto one = calibrate_gyro_multi_position(sim_.recording, accel_, {still_[0]}, opt_);
  ASSERT_FALSE(one.ok());
  EXPECT_HAS(one.error().message, "found 1 still intervals");
  EXPECT_EQ(one.error().code, ErrorCode::degenerate);
}

TEST_F(GyroMultiPositionErrors, TimestampsNotIncreasingInARotation) {
  Recording rec = sim_.recording;
  const std::size_t i = mid_rotation(4);
  rec.t_s[i] = rec.t_s[i - 1];
  auto r = run(rec);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(r.error().message, "timestamps do not increase at sample " + std::to_string(i));
  EXPECT_HAS(r.error().message, "inside rotation 4");
}

TEST_F(GyroMultiPositionErrors, TimestampMissingInARotation) {
  Recording rec = sim_.recording;
  const std::size_t i = mid_rotation(2);
  rec.t_s[i] = std::numeric_limits<double>::quiet_NaN();
  auto r = run(rec);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message,
             "timestamp missing (not a finite number) at sample " + std::to_string(i));
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
}

TEST_F(GyroMultiPositionErrors, NonFiniteGyroInARotation) {
  Recording rec = sim_.recording;
  const std::size_t i = mid_rotation(3);
  rec.gyro[i].y() = std::numeric_limits<double>::infinity();
  auto r = run(rec);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "gy is not a finite number at sample " + std::to_string(i));
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
}

TEST_F(GyroMultiPositionErrors, RotationTooShortToIntegrate) {
  std::vector<StillInterval> iv = still_;
  iv[5].end = iv[6].begin;  // interval 5 runs up to the sample before interval 6
  auto r = calibrate_gyro_multi_position(sim_.recording, accel_, iv, opt_);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(r.error().message, "rotation 5");
  EXPECT_HAS(r.error().message, "too short to integrate");
}

TEST_F(GyroMultiPositionErrors, TimeGapLeavesTheRotationOut) {
  // Drop 20 samples in the middle of the rotation after interval 3.
  SimOptions o;
  o.seed = 51;
  const std::size_t first = (sim_.still[3].end + sim_.still[4].begin) / 2;
  o.drop_ranges = {{first, first + 20}};
  auto sim = simulate(s_, random_poses(12, 151, 3.0, 3.0), o);
  ASSERT_TRUE(sim.ok());
  auto det = detect_still(sim->recording);
  ASSERT_TRUE(det.ok());
  ASSERT_EQ(det->intervals.size(), 12u);
  auto r = calibrate_gyro_multi_position(sim->recording, accel_, det->intervals, opt_);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->transitions_used, 10u);
  EXPECT_FALSE(r->transitions[3].used);
  EXPECT_HAS(r->transitions[3].note, "time gap");
  EXPECT_HAS(r->transitions[3].note, "before sample " + std::to_string(first));
  EXPECT_TRUE(test::any_contains(r->warnings, "rotation 3: time gap"));
}

TEST_F(GyroMultiPositionErrors, SaturatedRotationsAreLeftOut) {
  // Clip the gyro just below the largest rate of the session: the fastest
  // rotations saturate and are left out, naming the axis and sample.
  double peak = 0.0;
  for (const Vec3& g : sim_.recording.gyro) peak = std::max(peak, g.cwiseAbs().maxCoeff());
  SimSensor clipped = s_;
  clipped.gyro_full_scale = 0.85 * peak;
  SimOptions o;
  o.seed = 51;
  auto sim = simulate(clipped, random_poses(12, 151, 3.0, 3.0), o);
  ASSERT_TRUE(sim.ok());
  auto r = calibrate_gyro_multi_position(sim->recording, accel_, still_, opt_);
  ASSERT_TRUE(r.ok()) << r.error().message;
  std::size_t left = 0;
  for (const auto& t : r->transitions) {
    if (t.used) continue;
    ++left;
    EXPECT_HAS(t.note, "saturated from sample");
  }
  EXPECT_GE(left, 1u);
  EXPECT_EQ(r->transitions_used, 11u - left);
  EXPECT_TRUE(test::any_contains(r->warnings, "turn more slowly or use a larger gyro range"));
  // The unclipped session uses every rotation.
  auto all = run(sim_.recording);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->transitions_used, 11u);
  // Clipped hard, too few rotations remain: the error says why.
  clipped.gyro_full_scale = 0.2 * peak;
  auto hard = simulate(clipped, random_poses(12, 151, 3.0, 3.0), o);
  ASSERT_TRUE(hard.ok());
  auto e = calibrate_gyro_multi_position(hard->recording, accel_, still_, opt_);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::degenerate);
  EXPECT_HAS(e.error().message, "for a saturated gyro");
}

TEST_F(GyroMultiPositionErrors, BadOptionsAndIntervals) {
  GyroMultiPositionOptions o = opt_;
  o.output_per_rad_s = 0.0;
  auto r = calibrate_gyro_multi_position(sim_.recording, accel_, still_, o);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "output_per_rad_s");
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  std::vector<StillInterval> rev = still_;
  std::swap(rev[2], rev[3]);
  r = calibrate_gyro_multi_position(sim_.recording, accel_, rev, opt_);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "time order");
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  TriadCalibration bad = accel_;
  bad.S.setZero();
  r = calibrate_gyro_multi_position(sim_.recording, bad, still_, opt_);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "accelerometer calibration is singular");
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
}

TEST(GyroMultiPosition, AxisErrorsOfKnownPerturbations) {
  const Mat3 truth = Mat3::Identity() / 100.0;
  // 1 % more sensitive x axis (raw per unit up by 1 %): S's x column shrinks.
  Mat3 est = truth;
  est(0, 0) /= 1.01;
  auto e = gyro_axis_errors(est, truth);
  EXPECT_NEAR(e.scale(0), 0.01, 1e-12);
  EXPECT_NEAR(e.scale(1), 0.0, 1e-12);
  EXPECT_NEAR(e.axis_rad.norm(), 0.0, 1e-12);
  // The y axis turned by 0.5 deg toward z.
  Mat3 Sinv = truth.inverse();
  Sinv.row(1) = (Eigen::AngleAxisd(0.5 * kRadPerDeg, Vec3::UnitX()) * Vec3(Sinv.row(1).transpose()))
                    .transpose();
  e = gyro_axis_errors(Sinv.inverse(), truth);
  EXPECT_NEAR(e.axis_rad(1), 0.5 * kRadPerDeg, 1e-12);
  EXPECT_NEAR(e.scale(1), 0.0, 1e-12);
  EXPECT_TRUE(gyro_axis_errors(Mat3::Zero(), truth).scale.array().isNaN().all());
}

}  // namespace
}  // namespace imucal

namespace imucal {
namespace {

// A gyro that reads 0.1 deg/s per g of acceleration (the MPU-6050 datasheet's
// typical linear-acceleration sensitivity): the fit estimates K_ga from the
// still means; without it the rotations carry a bias that changes with the
// pose, which shows as residuals far above the noise and a biased S_g.
TEST(GyroMultiPosition, EstimatesTheGSensitivity) {
  SimSensor s = test_imu(31);
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s.gyro_g_sensitivity(i, j) = 0.1 * 131.0 * u(rng);  // counts per g
  auto sim = still_and_rotate(s, 30, 31);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  GyroMultiPositionOptions go;
  go.output_per_rad_s = kDegPerRad;
  auto r = calibrate_imu_multi_position(sim->recording, {}, go);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->gyro.g_sensitivity.has_value());
  // K_ga in the accelerometer's output frame: the simulator's K_ga (per unit
  // of the sensor-frame force) times Q, the sensor-to-output rotation's inverse.
  Mat3 Q;
  ASSERT_TRUE(to_imu_tk(s.accel, &Q).ok());
  const Mat3 K_truth = s.gyro_g_sensitivity * Q;
  const Mat3 dK = *r->gyro.g_sensitivity - K_truth;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_LT(std::abs(dK(i, j)), 5.0 * r->gyro.g_sensitivity_sigma(i, j) + 1e-9)
          << i << "," << j << ": " << dK(i, j) << " vs sigma " << r->gyro.g_sensitivity_sigma(i, j);
  EXPECT_FALSE(test::any_contains(r->gyro.warnings, "times the noise")) << r->gyro.warnings.front();
  const GyroAxisErrors with = gyro_axis_errors(r->gyro.calibration.S, gyro_truth_in_accel_frame(s));

  go.estimate_g_sensitivity = false;
  auto w = calibrate_imu_multi_position(sim->recording, {}, go);
  ASSERT_TRUE(w.ok()) << w.error().message;
  EXPECT_FALSE(w->gyro.g_sensitivity.has_value());
  EXPECT_GT(w->gyro.rms_residual_deg, 2.0 * r->gyro.rms_residual_deg);
  const GyroAxisErrors without =
      gyro_axis_errors(w->gyro.calibration.S, gyro_truth_in_accel_frame(s));
  EXPECT_GT(without.scale.cwiseAbs().maxCoeff() + without.axis_rad.maxCoeff(),
            with.scale.cwiseAbs().maxCoeff() + with.axis_rad.maxCoeff());
}

}  // namespace
}  // namespace imucal
