// Tests of the pose monitor, the up-direction correction and the table level
// check (include/imucal/pose_monitor.hpp): suites PoseCorrection, PoseMonitor,
// PoseMonitorAlloc, TableLevel.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "imucal/pose_monitor.hpp"
#include "imucal/sim.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

constexpr double kDeg = kRadPerDeg;
/// 0.01 deg, the accuracy asked of the tilt and correction tests.
constexpr double kHundredthDeg = 0.01 * kRadPerDeg;

/// Angle between two vectors, radians (atan2 form, accurate near 0).
double detail_angle(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// A g / deg/s sensor with the given noise densities and mounting.
SimSensor sensor(const Mat3& mounting = Mat3::Identity(), double accel_nd = 0.0,
                 double gyro_nd = 0.0) {
  SimSensor s;
  s.mounting = mounting;
  s.accel_noise_density = accel_nd;
  s.gyro_noise_density = gyro_nd;
  return s;
}

SimResult sim(const SimSensor& s, const std::vector<SimPose>& poses, double rate_hz = 100.0,
              std::uint64_t seed = 7) {
  SimOptions o;
  o.rate_hz = rate_hz;
  o.seed = seed;
  auto r = simulate(s, poses, o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

PoseMonitor monitor(const PoseMonitorOptions& o) {
  auto m = PoseMonitor::create(o);
  EXPECT_TRUE(m.ok()) << m.error().message;
  return std::move(m).value();
}

/// Pushes samples [begin, end) and returns the last feedback.
PoseFeedback feed(PoseMonitor& m, const Recording& r, std::size_t begin, std::size_t end) {
  PoseFeedback fb = m.feedback();
  for (std::size_t i = begin; i < end; ++i) fb = m.push(r.sample(i));
  return fb;
}
PoseFeedback feed(PoseMonitor& m, const Recording& r) { return feed(m, r, 0, r.size()); }

PoseMonitorOptions fixed_rate(double window_s, double rate_hz = 100.0) {
  PoseMonitorOptions o;
  o.window_s = window_s;
  o.sample_rate_hz = rate_hz;
  return o;
}

// ------------------------------------------------------------------ correction

TEST(PoseCorrection, SenseOfRotationAndWords) {
  // The documented example: +x end raised by 5 deg on a sensor that must lie flat.
  const double a = 5 * kDeg;
  const Vec3 up(std::sin(a), 0, std::cos(a));
  auto c = pose_correction(up, Vec3::UnitZ());
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_NEAR(c->angle_rad, a, 1e-15);
  EXPECT_EIGEN_NEAR(c->axis, Vec3(0, -1, 0), 1e-15);
  EXPECT_EQ(c->dominant_axis, 1);
  EXPECT_EQ(c->dominant_sign, -1);
  EXPECT_STREQ(c->axis_words, "tilt about -y");
  EXPECT_STREQ(c->body_words, "turn the sensor about its +y axis (right-hand rule)");
  EXPECT_EIGEN_NEAR(c->body_axis(), Vec3(0, 1, 0), 1e-15);
  // The vector rotation moves the measured up onto the required one ...
  EXPECT_EIGEN_NEAR(c->rotation() * up, Vec3::UnitZ(), 1e-15);
  // ... and physically turning the sensor right-handed about body_axis() does
  // the same: the world up seen in the turned sensor frame is Q^T up.
  const Mat3 Q = test::rotation_about(c->angle_rad, c->body_axis());
  EXPECT_EIGEN_NEAR(Q.transpose() * up, Vec3::UnitZ(), 1e-15);
  EXPECT_EQ(describe(*c),
            "5.00 deg off: tilt about -y (turn the sensor about its +y axis "
            "(right-hand rule))");
  EXPECT_EIGEN_NEAR(c->rotation_vector(), Vec3(0, -a, 0), 1e-15);
}

TEST(PoseCorrection, MatchesMinimalRotationForRandomDirections) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    const Vec3 m(n(rng), n(rng), n(rng));
    const Vec3 r(n(rng), n(rng), n(rng));
    auto c = pose_correction(m * 9.81, r);
    ASSERT_TRUE(c.ok());
    const Eigen::AngleAxisd ref(Eigen::Quaterniond::FromTwoVectors(m, r));
    EXPECT_NEAR(c->angle_rad, ref.angle(), 1e-12);
    EXPECT_EIGEN_NEAR(c->axis, ref.axis(), 1e-9);
    EXPECT_NEAR(c->axis.norm(), 1.0, 1e-15);
    EXPECT_EIGEN_NEAR(c->rotation() * m.normalized(), r.normalized(), 1e-12);
    // The words name the dominant component of the axis.
    const int d = c->dominant_axis;
    EXPECT_GE(std::abs(c->axis(d)), c->axis.cwiseAbs().maxCoeff());
    EXPECT_EQ(c->dominant_sign, c->axis(d) > 0 ? 1 : -1);
  }
}

TEST(PoseCorrection, AlignedOppositeAndErrors) {
  auto same = pose_correction(Vec3(0, 0, 2), Vec3(0, 0, 1));
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->angle_rad, 0.0);
  EXPECT_EQ(same->axis, Vec3::Zero());
  EXPECT_EQ(same->dominant_axis, -1);
  EXPECT_STREQ(same->axis_words, "no tilt");
  EXPECT_EQ(same->rotation(), Mat3::Identity());
  EXPECT_EQ(describe(*same), "aligned (0.00 deg)");

  auto opp = pose_correction(Vec3(0, 0, -1), Vec3(0, 0, 1));
  ASSERT_TRUE(opp.ok());
  EXPECT_NEAR(opp->angle_rad, kPi, 0);
  EXPECT_NEAR(opp->axis.norm(), 1.0, 1e-15);
  EXPECT_NEAR(opp->axis.z(), 0.0, 1e-15);
  EXPECT_EIGEN_NEAR(opp->rotation() * Vec3(0, 0, -1), Vec3::UnitZ(), 1e-15);

  auto zero = pose_correction(Vec3::Zero(), Vec3::UnitZ());
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(zero.error().message, "measured up");
  auto nan = pose_correction(Vec3::UnitZ(), Vec3(std::nan(""), 0, 1));
  ASSERT_FALSE(nan.ok());
  EXPECT_HAS(nan.error().message, "required up");
  EXPECT_EQ(nan.error().code, ErrorCode::invalid_argument);
}

TEST(PoseCorrection, CanonicalPoses) {
  const CanonicalPose all[6] = {CanonicalPose::pos_x, CanonicalPose::neg_x, CanonicalPose::pos_y,
                                CanonicalPose::neg_y, CanonicalPose::pos_z, CanonicalPose::neg_z};
  const char* names[6] = {"+X up", "-X up", "+Y up", "-Y up", "+Z up", "-Z up"};
  for (int i = 0; i < 6; ++i) {
    EXPECT_STREQ(to_string(all[i]), names[i]);
    const Vec3 u = canonical_up(all[i]);
    EXPECT_EQ(u.norm(), 1.0);
    EXPECT_EQ(nearest_canonical_pose(u * 3), all[i]);
    // 40 deg off is still nearest to the same pose.
    const Vec3 other = Vec3::Unit((i / 2 + 1) % 3);
    EXPECT_EQ(nearest_canonical_pose(test::rotation_about(40 * kDeg, u.cross(other)) * u), all[i]);
  }
  EXPECT_EQ(nearest_canonical_pose(Vec3(1, 1, 0)), CanonicalPose::pos_x);  // ties: lower axis
  EXPECT_EQ(nearest_canonical_pose(Vec3(0.1, -0.9, 0.3)), CanonicalPose::neg_y);
  PoseMonitorOptions o;
  o.require(CanonicalPose::neg_y);
  EXPECT_EQ(o.required_up, Vec3(0, -1, 0));
}

// ------------------------------------------------------------------ monitor

TEST(PoseMonitor, KnownTiltGivesAngleAndCorrectionAxis) {
  // Required +Z up; the sensor sits in its (flat) housing tilted by 25 deg
  // about a horizontal axis k. It reads up = M^T z = R(-25 deg, k) z, so the
  // correction is 25 deg about k.
  const Vec3 k = Vec3(1, 2, 0).normalized();
  const double angle = 25 * kDeg;
  const SimResult s =
      sim(sensor(test::rotation_about(angle, k), 2e-5, 0.005), {{Mat3::Identity(), 5.0, 0.0}});
  PoseMonitor m = monitor(fixed_rate(2.0));
  const PoseFeedback fb = feed(m, s.recording);
  ASSERT_TRUE(fb.still);
  ASSERT_TRUE(fb.valid());
  EXPECT_NEAR(fb.angle_rad(), angle, kHundredthDeg);
  const PoseCorrection c = fb.correction();
  EXPECT_NEAR(c.angle_rad, angle, kHundredthDeg);
  EXPECT_LT(detail_angle(c.axis, k), kHundredthDeg);
  EXPECT_STREQ(c.axis_words, "tilt about +y");  // k = (1, 2, 0)/sqrt(5): y dominates
  EXPECT_EIGEN_NEAR(c.rotation() * fb.up(), Vec3::UnitZ(), 1e-3 * kDeg);
  EXPECT_FALSE(fb.within_tolerance());  // default tolerance 5 deg
  // Each axis's angle to the vertical: the columns of M^T in the world.
  const Vec3 up_true = test::rotation_about(angle, k).transpose() * Vec3::UnitZ();
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(fb.axis_to_vertical_rad()(i), std::acos(up_true(i)), kHundredthDeg);
  EXPECT_NEAR(fb.magnitude_error(), 0.0, 1e-4);
  EXPECT_EQ(fb.nearest_pose(), CanonicalPose::pos_z);
  EXPECT_NEAR(fb.nearest_pose_angle_rad(), angle, kHundredthDeg);
}

TEST(PoseMonitor, TiltAgainstAnyRequiredDirection) {
  // A thigh-like sensor: +x must point up; it is tilted 12 deg about its z axis.
  const double angle = 12 * kDeg;
  const Mat3 M = test::rotation_about(angle, Vec3::UnitZ());
  const SimResult s = sim(sensor(M, 2e-5), {{pose_axis_up(0, +1), 4.0, 0.0}});
  PoseMonitorOptions o = fixed_rate(2.0);
  o.require(CanonicalPose::pos_x);
  o.tolerance_rad = 10 * kDeg;
  PoseMonitor m = monitor(o);
  const PoseFeedback fb = feed(m, s.recording);
  ASSERT_TRUE(fb.still);
  const PoseCorrection c = fb.correction();
  EXPECT_NEAR(c.angle_rad, angle, kHundredthDeg);
  EXPECT_LT(detail_angle(c.axis, Vec3::UnitZ()), kHundredthDeg);
  EXPECT_STREQ(c.axis_words, "tilt about +z");
  EXPECT_STREQ(c.body_words, "turn the sensor about its -z axis (right-hand rule)");
  EXPECT_FALSE(fb.within_tolerance());
  EXPECT_FALSE(fb.placed_ok());
}

TEST(PoseMonitor, StillAndMovingDetectionAndStillDuration) {
  // +Z up 3 s, turn 90 deg in 1 s, +X up 4 s; MPU-6050-like noise.
  const SimResult s = sim(sensor(Mat3::Identity(), 400e-6, 0.005),
                          {{pose_axis_up(2, +1), 3.0, 1.0}, {pose_axis_up(0, +1), 4.0, 0.0}});
  ASSERT_EQ(s.still.size(), 2u);
  ASSERT_EQ(s.moves.size(), 1u);
  const std::size_t w = 50;
  PoseMonitor m = monitor(fixed_rate(0.5));
  std::vector<PoseFeedback> fbs;
  for (std::size_t i = 0; i < s.recording.size(); ++i) fbs.push_back(m.push(s.recording.sample(i)));

  // The first still run: still once the window is full, duration from its oldest sample.
  EXPECT_FALSE(fbs[w - 2].window_full);
  EXPECT_FALSE(fbs[w - 2].still);
  EXPECT_TRUE(fbs[w - 1].window_full);
  EXPECT_TRUE(fbs[w - 1].still);
  EXPECT_NEAR(fbs[w - 1].still_duration_s, 0.49, 1e-12);
  for (const auto& iv : s.still) {
    for (std::size_t i = iv.begin + w; i < iv.end; ++i) {
      ASSERT_TRUE(fbs[i].still) << "sample " << i;
      EXPECT_NEAR(fbs[i].still_duration_s - fbs[i - 1].still_duration_s, 0.01, 1e-9);
    }
  }
  // The middle of the move is moving, with no still duration.
  const SimMove& mv = s.moves[0];
  const std::size_t q = (mv.end - mv.begin) / 4;
  for (std::size_t i = mv.begin + q; i < mv.end - q; ++i) {
    ASSERT_FALSE(fbs[i].still) << "sample " << i;
    EXPECT_EQ(fbs[i].still_duration_s, 0.0);
  }
  // At the end the sensor has been still for about the 4 s of the pose
  // (a window less at most, a little more as the end of the move is slow).
  EXPECT_GT(fbs.back().still_duration_s, 3.4);
  EXPECT_LT(fbs.back().still_duration_s, 4.3);
  EXPECT_EQ(fbs.back().nearest_pose(), CanonicalPose::pos_x);
  EXPECT_TRUE(fbs.back().has_gyro);
  EXPECT_EQ(fbs.back().window_samples, w);
  EXPECT_EQ(fbs.back().sample_rate_hz, 100.0);
}

TEST(PoseMonitor, TimestampModeEstimatesRateAndRestartsOnGaps) {
  // 10 s still at 100 Hz with jitter; 1.2 s of samples dropped at 5 s.
  SimOptions so;
  so.rate_hz = 100.0;
  so.timestamp_jitter_s = 0.002;
  so.drop_ranges = {{500, 620}};
  auto r = simulate(sensor(Mat3::Identity(), 400e-6, 0.005), {{Mat3::Identity(), 10.0, 0.0}}, so);
  ASSERT_TRUE(r.ok());
  const Recording& rec = r->recording;
  PoseMonitorOptions o;
  o.window_s = 0.5;
  PoseMonitor m = monitor(o);  // sample_rate_hz = 0: from the timestamps
  EXPECT_EQ(m.capacity(), 501u);
  std::vector<PoseFeedback> fbs;
  for (std::size_t i = 0; i < rec.size(); ++i) fbs.push_back(m.push(rec.sample(i)));
  EXPECT_TRUE(fbs[499].still);
  EXPECT_NEAR(fbs[499].sample_rate_hz, 100.0, 1.0);
  EXPECT_GE(fbs[499].window_samples, 49u);
  EXPECT_LE(fbs[499].window_samples, 51u);
  // Still since the oldest sample of the first full window (t = 0 or 0.01 s).
  EXPECT_NEAR(fbs[499].still_duration_s, 4.98, 0.03);
  // After the gap (index 500 is the first sample after it) the window restarts.
  EXPECT_EQ(fbs[500].window_samples, 1u);
  EXPECT_FALSE(fbs[500].still);
  EXPECT_FALSE(fbs[500].window_full);
  EXPECT_EQ(fbs[500].still_duration_s, 0.0);
  EXPECT_TRUE(fbs.back().still);
  EXPECT_NEAR(fbs.back().still_duration_s, rec.t_s.back() - rec.t_s[500], 0.03);
  // A timestamp going back also restarts it.
  Sample s = rec.sample(10);
  const PoseFeedback back = m.push(s);
  EXPECT_EQ(back.window_samples, 1u);
  EXPECT_FALSE(back.still);
}

TEST(PoseMonitor, BufferBoundWindowWhenDataComeFasterThanExpected) {
  // 100 Hz data, but sized for 50 Hz: the window holds at most 51 samples
  // (0.5 s instead of 1 s) and never reallocates.
  const SimResult s = sim(sensor(Mat3::Identity(), 400e-6, 0.005), {{Mat3::Identity(), 3.0, 0.0}});
  PoseMonitorOptions o;
  o.window_s = 1.0;
  o.max_sample_rate_hz = 50.0;
  PoseMonitor m = monitor(o);
  ASSERT_EQ(m.capacity(), 51u);
  const PoseFeedback fb = feed(m, s.recording);
  EXPECT_EQ(fb.window_samples, 51u);
  EXPECT_TRUE(fb.window_full);
  EXPECT_TRUE(fb.still);
  EXPECT_NEAR(fb.sample_rate_hz, 100.0, 1e-6);
  EXPECT_EQ(m.capacity(), 51u);
}

TEST(PoseMonitor, MaxGyroRateSeesASteadyRotation) {
  // A steady 5 deg/s (calibrated) rate has no gyroscope variance.
  PoseMonitorOptions o = fixed_rate(0.5);
  PoseMonitor plain = monitor(o);
  o.still.max_gyro_rate = 1.0;
  PoseMonitor strict = monitor(o);
  PoseFeedback a, b;
  for (int i = 0; i < 100; ++i) {
    a = plain.push(0, Vec3(0, 0, 1), Vec3(5, 0, 0));
    b = strict.push(0, Vec3(0, 0, 1), Vec3(5, 0, 0));
  }
  EXPECT_TRUE(a.still);
  EXPECT_FALSE(b.still);
  EXPECT_EIGEN_NEAR(b.gyro_mean, Vec3(5, 0, 0), 1e-12);
  EXPECT_NEAR(b.gyro_variance, 0.0, 1e-20);
  EXPECT_TRUE(b.has_gyro);
  for (int i = 0; i < 100; ++i) b = strict.push(0, Vec3(0, 0, 1), Vec3(0.5, 0, 0));
  EXPECT_TRUE(b.still);
}

TEST(PoseMonitor, CanonicalPoseNamingOfSixPositions) {
  const SimResult s = sim(sensor(Mat3::Identity(), 400e-6, 0.005), six_position_poses(2.0, 1.0));
  ASSERT_EQ(s.still.size(), 6u);
  const CanonicalPose expect[6] = {CanonicalPose::pos_x, CanonicalPose::neg_x,
                                   CanonicalPose::pos_y, CanonicalPose::neg_y,
                                   CanonicalPose::pos_z, CanonicalPose::neg_z};
  PoseMonitor m = monitor(fixed_rate(0.5));
  std::size_t next = 0;
  for (std::size_t k = 0; k < 6; ++k) {
    const PoseFeedback fb = feed(m, s.recording, next, s.still[k].end);
    next = s.still[k].end;
    ASSERT_TRUE(fb.still) << "pose " << k;
    EXPECT_EQ(fb.nearest_pose(), expect[k]) << "pose " << k;
    EXPECT_LT(fb.nearest_pose_angle_rad(), 0.5 * kDeg);
    const Vec3 up = canonical_up(expect[k]);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(fb.axis_to_vertical_rad()(i), up(i) == 0 ? kPi / 2 : (up(i) > 0 ? 0 : kPi),
                  0.5 * kDeg);
  }
}

TEST(PoseMonitor, ToleranceBoundary) {
  // Noise-free: the angle is exact, so 1e-7 rad on either side of 5 deg decides.
  for (const double d : {-1e-7, 1e-7}) {
    const double angle = 5 * kDeg + d;
    const SimResult s =
        sim(sensor(test::rotation_about(angle, Vec3::UnitX())), {{Mat3::Identity(), 1.0, 0.0}});
    PoseMonitorOptions o = fixed_rate(0.5);
    o.tolerance_rad = 5 * kDeg;
    PoseMonitor m = monitor(o);
    const PoseFeedback fb = feed(m, s.recording);
    ASSERT_TRUE(fb.still);
    EXPECT_NEAR(fb.angle_rad(), angle, 1e-12);
    EXPECT_EQ(fb.within_tolerance(), d < 0) << d;
    EXPECT_EQ(fb.placed_ok(), d < 0) << d;
    EXPECT_EQ(fb.tolerance_rad, 5 * kDeg);
  }
}

TEST(PoseMonitor, CalibrationIsAppliedToRawInput) {
  SimSensor sen = sensor(test::rotation_about(20 * kDeg, Vec3::UnitX()));
  sen.accel.S << 1.02, 0.01, -0.005,  //
      0.0, 0.98, 0.003,               //
      0.0, 0.0, 1.01;
  sen.accel.b = Vec3(0.05, -0.03, 0.02);
  const SimResult s = sim(sen, {{Mat3::Identity(), 2.0, 0.0}});
  const Vec3 truth = s.still[0].specific_force;

  PoseMonitor raw = monitor(fixed_rate(1.0));
  const PoseFeedback fr = feed(raw, s.recording);
  PoseMonitorOptions o = fixed_rate(1.0);
  o.accel_calibration = sen.accel;
  PoseMonitor cal = monitor(o);
  const PoseFeedback fc = feed(cal, s.recording);
  ASSERT_TRUE(fr.still);
  ASSERT_TRUE(fc.still);
  EXPECT_EIGEN_NEAR(fc.accel_mean, truth, 1e-12);
  EXPECT_NEAR(fc.angle_rad(), 20 * kDeg, 1e-12);
  EXPECT_NEAR(fc.magnitude_error(), 0.0, 1e-12);
  // Without it the bias and scale errors show.
  const Vec3 raw_expected = s.still[0].accel_raw_expected;
  EXPECT_GT(std::abs(fr.angle_rad() - 20 * kDeg), 0.5 * kDeg);
  EXPECT_NEAR(fr.magnitude(), raw_expected.norm(), 1e-12);
  EXPECT_NEAR(fr.magnitude_error(), raw_expected.norm() - 1.0, 1e-12);
  EXPECT_GT(std::abs(fr.magnitude_error()), 1e-3);
}

TEST(PoseMonitor, OtherUnitsViaSetUnits) {
  // m/s^2 accelerometer: set_units scales the thresholds and the expected magnitude.
  SimSensor sen = sensor(Mat3::Identity(), 400e-6 * kStandardGravity_mps2, 0.005);
  sen.gravity = kStandardGravity_mps2;
  const SimResult s = sim(sen, {{pose_axis_up(1, -1), 3.0, 0.0}});
  PoseMonitorOptions o = fixed_rate(1.0);
  o.set_units(kStandardGravity_mps2, 1.0);
  EXPECT_NEAR(
      o.still.accel_variance,
      StillThresholds::kDefaultAccelVariance_g2 * kStandardGravity_mps2 * kStandardGravity_mps2,
      1e-15);
  EXPECT_EQ(o.expected_magnitude, kStandardGravity_mps2);
  o.require(CanonicalPose::neg_y);
  PoseMonitor m = monitor(o);
  const PoseFeedback fb = feed(m, s.recording);
  EXPECT_TRUE(fb.still);
  EXPECT_TRUE(fb.placed_ok());
  EXPECT_NEAR(fb.magnitude_error(), 0.0, 0.01);
  EXPECT_LT(fb.angle_rad(), 0.2 * kDeg);
  // Counts of a +/-2 g, +/-250 dps part.
  const StillThresholds c = StillThresholds::for_units(16384.0, 131.0);
  EXPECT_NEAR(c.accel_variance, 3e-4 * 16384.0 * 16384.0, 1e-6);
  EXPECT_NEAR(c.gyro_variance, 3.0 * 131.0 * 131.0, 1e-9);
  EXPECT_TRUE(std::isnan(StillThresholds::for_units(0.0, 1.0).accel_variance));
}

TEST(PoseMonitor, SpikesAndSaturationAreCounted) {
  const SimResult s = sim(sensor(Mat3::Identity(), 100e-6, 0.005), {{Mat3::Identity(), 8.0, 0.0}});
  std::vector<Sample> x;
  for (std::size_t i = 0; i < s.recording.size(); ++i) x.push_back(s.recording.sample(i));
  x[200].accel.x() += 0.2;  // 200 sigma
  x[230].accel.y() -= 0.2;
  x[400].accel.z() = 1.5;    // at full scale: saturated (and a spike)
  x[450].gyro->x() = 250.0;  // gyroscope at full scale
  x[500].gyro->y() += 50.0;  // a gyroscope spike
  PoseMonitorOptions o = fixed_rate(1.0);
  o.accel_full_scale = 1.5;
  o.gyro_full_scale = 250.0;
  PoseMonitor m = monitor(o);
  std::vector<PoseFeedback> fbs;
  for (const Sample& smp : x) fbs.push_back(m.push(smp));
  EXPECT_EQ(fbs[199].spikes, 0u);
  EXPECT_TRUE(fbs[199].placed_ok());
  EXPECT_EQ(fbs[200].spikes, 1u);
  EXPECT_TRUE(fbs[200].abnormal());
  EXPECT_FALSE(fbs[200].placed_ok());
  EXPECT_EQ(fbs[240].spikes, 2u);
  EXPECT_EQ(fbs[299].spikes, 2u);  // window [200, 299]
  EXPECT_EQ(fbs[300].spikes, 1u);  // sample 200 has left
  EXPECT_EQ(fbs[329].spikes, 1u);
  EXPECT_EQ(fbs[330].spikes, 0u);
  EXPECT_EQ(fbs[399].saturated, 0u);
  EXPECT_EQ(fbs[400].saturated, 1u);
  EXPECT_EQ(fbs[400].spikes, 1u);
  EXPECT_EQ(fbs[460].saturated, 2u);
  EXPECT_EQ(fbs[460].spikes, 2u);  // samples 400 and 450
  EXPECT_EQ(fbs[499].spikes, 2u);  // window [400, 499]
  EXPECT_EQ(fbs[499].saturated, 2u);
  EXPECT_EQ(fbs[500].spikes, 2u);  // 400 has left, the gyroscope spike at 500 joined
  EXPECT_EQ(fbs[510].spikes, 2u);  // 450 and 500
  EXPECT_EQ(fbs[510].saturated, 1u);
  EXPECT_EQ(fbs[610].spikes, 0u);
  EXPECT_EQ(fbs[610].saturated, 0u);
  EXPECT_TRUE(fbs.back().placed_ok());

  // spike_sigma = 0 turns the spike test off.
  o.spike_sigma = 0.0;
  PoseMonitor off = monitor(o);
  PoseFeedback last;
  for (std::size_t i = 0; i <= 240; ++i) last = off.push(x[i]);
  EXPECT_EQ(last.spikes, 0u);
}

TEST(PoseMonitor, RejectsNonFiniteSamples) {
  PoseMonitor m = monitor(fixed_rate(0.1));
  for (int i = 0; i < 20; ++i) (void)m.push(i * 0.01, Vec3(0, 0, 1), Vec3::Zero());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PoseFeedback fb = m.push(0.2, Vec3(0, nan, 1));
  EXPECT_TRUE(fb.last_rejected);
  EXPECT_EQ(fb.rejected_samples, 1u);
  EXPECT_EQ(fb.window_samples, 10u);
  EXPECT_TRUE(fb.still);
  fb = m.push(0.2, Vec3(0, 0, 1), Vec3(nan, 0, 0));
  EXPECT_EQ(fb.rejected_samples, 2u);
  fb = m.push(0.2, Vec3(0, 0, 1));
  EXPECT_FALSE(fb.last_rejected);
  EXPECT_FALSE(fb.has_gyro);  // this sample has none: the gyroscope test is off for the window
  // Timestamp mode rejects a non-finite time.
  PoseMonitorOptions o;
  o.window_s = 0.1;
  PoseMonitor t = monitor(o);
  fb = t.push(nan, Vec3(0, 0, 1));
  EXPECT_TRUE(fb.last_rejected);
  EXPECT_FALSE(fb.valid());
  EXPECT_TRUE(std::isnan(fb.angle_rad()));
  EXPECT_TRUE(std::isnan(fb.correction().angle_rad));
  m.reset();
  EXPECT_EQ(m.feedback().window_samples, 0u);
  EXPECT_EQ(m.feedback().rejected_samples, 0u);
}

/// A two-pass recomputation of what the monitor reports after each push, from
/// the window's samples (the window rule of PoseMonitorOptions; every sample
/// has a gyroscope reading, no calibration, nothing rejected).
struct TwoPassReference {
  PoseMonitorOptions o;
  std::size_t fixed_n = 0;
  std::vector<Sample> all;
  std::vector<bool> spike;  // per pushed sample
  std::size_t begin = 0;    // first sample of the window
  bool full = false;        // the window spans window_s

  struct Stats {
    Eigen::Array<double, 6, 1> mean, var;
    std::size_t n = 0;
  };
  Stats stats(std::size_t b, std::size_t e) const {
    Stats s;
    s.n = e - b;
    s.mean.setZero();
    s.var.setZero();
    for (std::size_t i = b; i < e; ++i) s.mean += value(i);
    s.mean /= static_cast<double>(s.n);
    for (std::size_t i = b; i < e; ++i) s.var += (value(i) - s.mean).square();
    s.var /= s.n > 1 ? static_cast<double>(s.n - 1) : 1.0;
    return s;
  }
  Eigen::Array<double, 6, 1> value(std::size_t i) const {
    Eigen::Array<double, 6, 1> v;
    v << all[i].accel.x(), all[i].accel.y(), all[i].accel.z(), all[i].gyro->x(), all[i].gyro->y(),
        all[i].gyro->z();
    return v;
  }
  double time(std::size_t i) const {
    return fixed_n > 0 ? static_cast<double>(i) / o.sample_rate_hz : all[i].t_s;
  }
  // Pushes sample s; returns (window stats, window full).
  std::pair<Stats, bool> push(const Sample& s, std::size_t capacity) {
    all.push_back(s);
    const std::size_t i = all.size() - 1;
    // Spike test against the window before this sample (the monitor's rule).
    bool sp = false;
    const std::size_t n_before = i - begin;
    if (o.spike_sigma > 0 && n_before >= PoseMonitor::kMinSpikeSamples) {
      const Stats w = stats(begin, i);
      for (int c = 0; c < 6; ++c) {
        const double floor = 1e-6 * (c < 3 ? o.still.accel_variance : o.still.gyro_variance) / 3;
        const double lim = o.spike_sigma * o.spike_sigma * std::max(w.var(c), floor);
        sp = sp || (value(i)(c) - w.mean(c)) * (value(i)(c) - w.mean(c)) > lim;
      }
    }
    spike.push_back(sp);
    if (fixed_n > 0) {
      if (i + 1 - begin > fixed_n) ++begin;
      full = i + 1 - begin == fixed_n;
    } else {  // full from the first eviction on
      const double limit = o.window_s * (1.0 - 1e-9);
      while (begin < i && time(i) - time(begin) >= limit) {
        ++begin;
        full = true;
      }
      if (i + 1 - begin > capacity) {
        ++begin;
        full = true;
      }
    }
    return {stats(begin, i + 1), full};
  }
};

TEST(PoseMonitor, MatchesATwoPassComputationAtEveryPush) {
  // 40 random poses with motion between them, spikes, both window modes:
  // the running sums, spike flags, still flags and durations agree with a
  // two-pass recomputation from the window's samples after every push.
  SimSensor sen = sensor(Mat3::Identity(), 400e-6, 0.005);
  sen.accel.b = Vec3(0.03, -0.02, 0.05);
  sen.gyro.b = Vec3(0.8, -0.5, 0.3);
  auto r = simulate(sen, random_poses(12, 11, 3.0, 1.0));
  ASSERT_TRUE(r.ok());
  std::vector<Sample> x;
  for (std::size_t i = 0; i < r->recording.size(); ++i) x.push_back(r->recording.sample(i));
  for (std::size_t i = 150; i < x.size(); i += 397) x[i].accel(static_cast<int>(i % 3)) += 0.3;
  for (std::size_t i = 250; i < x.size(); i += 701) x[i].gyro->y() -= 40.0;
  for (const bool fixed : {true, false}) {
    SCOPED_TRACE(fixed ? "fixed rate" : "timestamps");
    PoseMonitorOptions o;
    o.window_s = 0.5;
    o.sample_rate_hz = fixed ? 100.0 : 0.0;
    PoseMonitor m = monitor(o);
    TwoPassReference ref;
    ref.o = o;
    ref.fixed_n = fixed ? 50 : 0;
    std::size_t stills = 0, spikes = 0, still_changes = 0;
    bool was_still = false;
    double still_since = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const PoseFeedback& fb = m.push(x[i]);
      const auto [w, full] = ref.push(x[i], m.capacity());
      ASSERT_EQ(fb.window_samples, w.n) << i;
      ASSERT_EQ(fb.window_full, full) << i;
      EXPECT_EIGEN_NEAR(fb.accel_mean, Vec3(w.mean.head<3>().matrix()), 1e-12);
      EXPECT_EIGEN_NEAR(fb.gyro_mean, Vec3(w.mean.tail<3>().matrix()), 1e-11);
      const double av = w.var.head<3>().sum(), gv = w.var.tail<3>().sum();
      // Running sums carry the rounding of the larger values (motion) that
      // left the window since the last refresh: absolute bounds far below
      // the thresholds (3e-4 g^2, 3 dps^2).
      ASSERT_NEAR(fb.accel_variance, av, 1e-9 * av + 1e-12) << i;
      ASSERT_NEAR(fb.gyro_variance, gv, 1e-9 * gv + 1e-9) << i;
      std::size_t ref_spikes = 0;
      for (std::size_t j = ref.begin; j <= i; ++j) ref_spikes += ref.spike[j] ? 1 : 0;
      ASSERT_EQ(fb.spikes, ref_spikes) << i;
      const bool still = full && w.n >= 2 && av <= o.still.accel_variance &&
                         gv <= o.still.gyro_variance;
      // Rounding may flip a verdict only at the threshold itself.
      const bool near_threshold = std::abs(av - o.still.accel_variance) < 1e-9 ||
                                  std::abs(gv - o.still.gyro_variance) < 1e-9;
      if (!near_threshold) {
        ASSERT_EQ(fb.still, still) << i;
      }
      if (fb.still && !was_still) {
        still_since = ref.time(ref.begin);
        ++still_changes;
      }
      was_still = fb.still;
      if (fb.still) {
        EXPECT_NEAR(fb.still_duration_s, ref.time(i) - still_since, 1e-12);
      }
      EXPECT_TRUE(fb.has_gyro);
      stills += fb.still ? 1 : 0;
      spikes += fb.spikes;
    }
    EXPECT_GT(stills, 1500u);  // the test exercises both states ...
    EXPECT_GE(still_changes, 10u);
    EXPECT_GT(spikes, 100u);  // ... and the spike counts
  }
}

TEST(PoseMonitor, RunningSumsStayAccurateWithLargeOffsets) {
  // Raw counts around 5e6 (a 24-bit ADC with a large offset) and 1-count
  // noise: E[x^2] - E[x]^2 would lose every digit; the monitor's sums are
  // taken around a sample of the window and refreshed, so the variance of
  // the last window matches a two-pass computation after 300000 samples.
  SimSensor sen;
  sen.accel.S = Mat3::Identity() / 16384.0;
  sen.accel.b = Vec3(5e6, -4e6, 6e6);
  sen.accel_noise_density = 0.1;  // counts/sqrt(Hz): 1 count per sample at 100 Hz
  const SimResult s = sim(sen, {{Mat3::Identity(), 3000.0, 0.0}});
  const Recording& r = s.recording;
  PoseMonitorOptions o = fixed_rate(1.0);
  o.set_units(16384.0, 131.0);
  PoseMonitor m = monitor(o);
  const PoseFeedback fb = feed(m, r);
  const std::size_t w = 100, n = r.size();
  const Vec3 x0 = r.accel[n - w];
  Vec3 dev_sum = Vec3::Zero();
  for (std::size_t i = n - w; i < n; ++i) dev_sum += r.accel[i] - x0;
  const Vec3 mean = x0 + dev_sum / static_cast<double>(w);
  double var = 0.0;
  for (std::size_t i = n - w; i < n; ++i) var += (r.accel[i] - mean).squaredNorm();
  var /= static_cast<double>(w - 1);
  EXPECT_NEAR(fb.accel_variance, var, 1e-9 * var);
  EXPECT_EIGEN_NEAR(fb.accel_mean, mean, 1e-8);
  EXPECT_NEAR(var, 3.0, 1.5);
  EXPECT_TRUE(fb.still);
}

TEST(PoseMonitor, CreateRejectsBadOptions) {
  auto expect_error = [](const PoseMonitorOptions& o, const std::string& what) {
    auto m = PoseMonitor::create(o);
    ASSERT_FALSE(m.ok()) << what;
    EXPECT_EQ(m.error().code, ErrorCode::invalid_argument);
    EXPECT_HAS(m.error().message, what);
  };
  PoseMonitorOptions o;
  o.required_up = Vec3::Zero();
  expect_error(o, "required_up (0, 0, 0) is zero");
  o = fixed_rate(0.01, 100.0);
  expect_error(o, "fewer than 2 samples");
  o = PoseMonitorOptions{};
  o.tolerance_rad = -1;
  expect_error(o, "tolerance_rad");
  o = PoseMonitorOptions{};
  o.accel_calibration = TriadCalibration{Mat3::Zero(), Vec3::Zero()};
  expect_error(o, "accel_calibration.S is singular");
  o = PoseMonitorOptions{};
  o.still = StillThresholds::for_units(-1.0, 1.0);
  expect_error(o, "still.accel_variance");
  o = PoseMonitorOptions{};
  o.window_s = std::nan("");
  expect_error(o, "window_s");
  o = PoseMonitorOptions{};
  o.expected_magnitude = 0;
  expect_error(o, "expected_magnitude");
  o = PoseMonitorOptions{};
  o.window_s = 1e4;
  expect_error(o, "exceeds the limit");
  // The required direction is normalised.
  o = PoseMonitorOptions{};
  o.required_up = Vec3(0, 3, 4);
  auto m = PoseMonitor::create(o);
  ASSERT_TRUE(m.ok());
  EXPECT_EIGEN_NEAR(m->options().required_up, Vec3(0, 0.6, 0.8), 1e-15);
  EXPECT_EIGEN_NEAR(m->feedback().required_up, Vec3(0, 0.6, 0.8), 1e-15);
}

// ------------------------------------------------------------------ allocations

TEST(PoseMonitorAlloc, CounterSeesAllocations) {
  static int* volatile sink = nullptr;
  std::size_t n = 0;
  {
    imucal::test::CountAllocations count;
    sink = new int(1);
    n = count.count();
  }
  delete sink;
  EXPECT_EQ(n, 1u);
}

TEST(PoseMonitorAlloc, NoAllocationAfterConstruction) {
  SimOptions so;
  so.rate_hz = 100.0;
  so.timestamp_jitter_s = 0.001;
  so.drop_ranges = {{900, 1000}};
  auto r = simulate(sensor(test::rotation_about(7 * kDeg, Vec3::UnitY()), 400e-6, 0.005),
                    {{Mat3::Identity(), 6.0, 1.0}, {pose_axis_up(0, 1), 6.0, 0.0}}, so);
  ASSERT_TRUE(r.ok());
  std::vector<Sample> x;
  for (std::size_t i = 0; i < r->recording.size(); ++i) x.push_back(r->recording.sample(i));
  x[100].accel.x() += 0.5;          // spike
  x[200].accel.y() = std::nan("");  // rejected
  x[300].t_s -= 1.0;                // time going back: restart
  PoseMonitorOptions o;
  o.window_s = 0.5;
  o.accel_calibration = TriadCalibration::identity();
  o.gyro_calibration = TriadCalibration::identity();
  o.accel_full_scale = 2.0;
  o.gyro_full_scale = 500.0;
  PoseMonitor m = monitor(o);
  o.sample_rate_hz = 100.0;
  PoseMonitor fixed = monitor(o);
  PoseFeedback fb;
  double sink = 0.0;  // uses every result, so that no call is optimised away
  std::size_t stills = 0, allocations = 0;
  {
    imucal::test::CountAllocations count;
    for (const Sample& smp : x) {
      fb = m.push(smp);
      stills += fb.still ? 1 : 0;
      const PoseCorrection c = fb.correction();
      sink += c.angle_rad + fb.angle_rad() + fb.axis_to_vertical_rad().sum() +
              fb.magnitude_error() + fb.up().sum() + fb.nearest_pose_angle_rad() +
              (fb.within_tolerance() ? 1 : 0) + static_cast<int>(fb.nearest_pose()) +
              static_cast<double>(c.axis_words[0]);
    }
    for (std::size_t i = 0; i < 100; ++i) fb = m.push(i * 0.01, x[i].accel);
    for (std::size_t i = 0; i < 100; ++i) fb = m.push(i * 0.01, x[i].accel, *x[i].gyro);
    m.reset();
    for (const Sample& smp : x) {
      fb = fixed.push(smp);
      stills += fb.still ? 1 : 0;
      sink += fb.correction().angle_rad;
    }
    fixed.reset();
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(stills, 500u);
  EXPECT_TRUE(std::isfinite(sink));
}

// ------------------------------------------------------------------ table level

Vec3 up_from_slopes(double x_slope_rad, double y_slope_rad) {
  const double sx = std::sin(x_slope_rad), sy = std::sin(y_slope_rad);
  return Vec3(sx, sy, std::sqrt(1 - sx * sx - sy * sy));
}

TEST(TableLevel, SlopesAndWhichSideToRaise) {
  auto t = check_table_level(up_from_slopes(0.5 * kDeg, -0.1 * kDeg) * 9.81);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_NEAR(t->x_slope_rad, 0.5 * kDeg, 1e-15);
  EXPECT_NEAR(t->y_slope_rad, -0.1 * kDeg, 1e-15);
  EXPECT_FALSE(t->level);
  EXPECT_EQ(t->raise_x, -1);  // +x is high: raise the -x side
  EXPECT_EQ(t->raise_y, 0);
  EXPECT_NEAR(t->pitch_rad, -0.5 * kDeg, 1e-6);
  EXPECT_NEAR(t->roll_rad, -0.1 * kDeg, 1e-6);
  EXPECT_NEAR(t->tilt_rad, std::hypot(0.5, 0.1) * kDeg, 1e-6);
  EXPECT_EQ(t->advice, "raise the -x side by 0.50 deg (8.7 mm per m); y is level (-0.10 deg)");

  t = check_table_level(up_from_slopes(0.1 * kDeg, -0.3 * kDeg));
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->raise_x, 0);
  EXPECT_EQ(t->raise_y, 1);  // +y is low: raise it
  EXPECT_EQ(t->advice, "x is level (+0.10 deg); raise the +y side by 0.30 deg (5.2 mm per m)");

  t = check_table_level(up_from_slopes(0.15 * kDeg, -0.19 * kDeg));
  ASSERT_TRUE(t.ok());
  EXPECT_TRUE(t->level);
  EXPECT_EQ(t->advice, "level within +/-0.20 deg (x +0.15 deg, y -0.19 deg)");

  // The ±0.2 deg boundary.
  EXPECT_TRUE(check_table_level(up_from_slopes(0.2 * kDeg - 1e-9, 0))->level);
  EXPECT_FALSE(check_table_level(up_from_slopes(0.2 * kDeg + 1e-9, 0))->level);
}

TEST(TableLevel, RejectsASensorThatIsNotFlat) {
  auto t = check_table_level(Vec3(1, 0, 0.1));
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().code, ErrorCode::degenerate);
  EXPECT_HAS(t.error().message, "not lying flat with +Z up");
  EXPECT_HAS(t.error().message, "+X up");
  EXPECT_EQ(check_table_level(Vec3::Zero()).error().code, ErrorCode::invalid_argument);
  TableLevelOptions o;
  o.tolerance_rad = -1;
  EXPECT_EQ(check_table_level(Vec3::UnitZ(), o).error().code, ErrorCode::invalid_argument);
}

TEST(TableLevel, FromASimulatedReferenceSensor) {
  // A flat reference sensor on a table whose +x side is 0.4 deg high.
  const Vec3 u = up_from_slopes(0.4 * kDeg, 0.05 * kDeg);
  const SimResult s = sim(sensor(Mat3::Identity(), 50e-6, 0.005), {{pose_from_up(u), 4.0, 0.0}});
  PoseMonitorOptions o = fixed_rate(2.0);
  o.still.accel_variance = 1e-5;  // table work: tighter thresholds
  o.still.gyro_variance = 0.05;
  PoseMonitor m = monitor(o);
  // Not still yet: the check refuses.
  PoseFeedback fb = feed(m, s.recording, 0, 50);
  auto early = check_table_level(fb);
  ASSERT_FALSE(early.ok());
  EXPECT_EQ(early.error().code, ErrorCode::degenerate);
  EXPECT_HAS(early.error().message, "not still");
  fb = feed(m, s.recording, 50, s.recording.size());
  auto t = check_table_level(fb);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_NEAR(t->x_slope_rad, 0.4 * kDeg, 0.01 * kDeg);
  EXPECT_NEAR(t->y_slope_rad, 0.05 * kDeg, 0.01 * kDeg);
  EXPECT_EQ(t->raise_x, -1);
  EXPECT_EQ(t->raise_y, 0);
}

TEST(TableLevel, ReversalSeparatesTableAndSensorTilt) {
  // Table slopes (0.1, 0.05) deg; the sensor sits 0.3 deg (x) and -0.2 deg
  // (y) crooked in its housing. One reading says "not level" (0.4 deg); the
  // reversal finds the level table and the sensor's offset.
  const Mat3 T = pose_from_up(up_from_slopes(0.1 * kDeg, 0.05 * kDeg));
  const Mat3 E = pose_from_up(up_from_slopes(0.3 * kDeg, -0.2 * kDeg));
  const Mat3 Rz = test::rotation_about(kPi, Vec3::UnitZ());
  const Vec3 first = (T * E).transpose() * Vec3::UnitZ();
  const Vec3 turned = (T * Rz * E).transpose() * Vec3::UnitZ();
  auto single = check_table_level(first);
  ASSERT_TRUE(single.ok());
  EXPECT_FALSE(single->level);
  auto t = check_table_level_reversal(first, turned);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_NEAR(t->x_slope_rad, 0.1 * kDeg, 0.001 * kDeg);
  EXPECT_NEAR(t->y_slope_rad, 0.05 * kDeg, 0.001 * kDeg);
  EXPECT_NEAR(t->sensor_x_offset_rad, 0.3 * kDeg, 0.001 * kDeg);
  EXPECT_NEAR(t->sensor_y_offset_rad, -0.2 * kDeg, 0.001 * kDeg);
  EXPECT_TRUE(t->level);
  EXPECT_HAS(t->advice, "the reference sensor itself reads x +0.30 deg, y -0.20 deg");
}

}  // namespace
}  // namespace imucal
