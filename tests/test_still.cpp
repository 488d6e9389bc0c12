// Tests of still-interval detection (include/imucal/still.hpp): suite Still.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "imucal/sim.hpp"
#include "imucal/still.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

/// Units of a simulated sensor.
enum class Units { g, mps2, counts };

/// An MPU-6050-like sensor: 400 ug/sqrt(Hz) accelerometer noise, 0.005
/// (deg/s)/sqrt(Hz) gyroscope noise, small misalignment and biases, in the
/// given units (counts: 16384 LSB/g, 131 LSB/(deg/s), 1-LSB quantisation).
SimSensor mpu_sensor(Units units) {
  SimSensor s;
  double scale = 1.0;  // raw units per g
  if (units == Units::mps2) {
    s.gravity = kStandardGravity_mps2;
  } else if (units == Units::counts) {
    scale = 16384.0;
  }
  Mat3 S;
  S << 1.02, 0.01, -0.015,  //
      0.0, 0.98, 0.02,      //
      0.0, 0.0, 1.01;
  s.accel.S = S / scale;
  s.accel.b = Vec3(0.03, -0.02, 0.05) * scale * (units == Units::mps2 ? s.gravity : 1.0);
  s.accel_noise_density = 400e-6 * scale * (units == Units::mps2 ? s.gravity : 1.0);
  const double gscale = units == Units::counts ? 131.0 : 1.0;
  s.gyro.S = Mat3::Identity() / gscale;
  s.gyro.b = Vec3(0.8, -0.5, 0.3) * gscale;
  s.gyro_noise_density = 0.005 * gscale;
  if (units == Units::counts) {
    s.accel_lsb = 1.0;
    s.gyro_lsb = 1.0;
  }
  return s;
}

SimResult simulate_ok(const SimSensor& s, const std::vector<SimPose>& p, const SimOptions& o = {}) {
  auto r = simulate(s, p, o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? *r : SimResult{};
}

StillDetection detect_ok(const Recording& rec, const StillOptions& o = {}) {
  auto d = detect_still(rec, o);
  EXPECT_TRUE(d.ok()) << d.error().message;
  return d.ok() ? *d : StillDetection{};
}

std::string detect_error(const Recording& rec, const StillOptions& o = {}) {
  auto d = detect_still(rec, o);
  EXPECT_FALSE(d.ok());
  if (d.ok()) return {};
  EXPECT_EQ(d.error().code, ErrorCode::invalid_argument);
  return d.error().message;
}

using test::contains;

/// Expects exactly the true still segments, each boundary within one window
/// (and the detected interval inside the true one widened by a window).
void expect_matches_truth(const StillDetection& det, const SimResult& sim) {
  ASSERT_EQ(det.intervals.size(), sim.still.size()) << det.threshold_source;
  const auto w = static_cast<long long>(det.window_samples);
  for (std::size_t k = 0; k < sim.still.size(); ++k) {
    const StillInterval& got = det.intervals[k];
    const SimInterval& truth = sim.still[k];
    EXPECT_LE(std::llabs(static_cast<long long>(got.begin) - static_cast<long long>(truth.begin)),
              w)
        << "interval " << k << ": begin " << got.begin << " vs true " << truth.begin;
    EXPECT_LE(std::llabs(static_cast<long long>(got.end) - static_cast<long long>(truth.end)), w)
        << "interval " << k << ": end " << got.end << " vs true " << truth.end;
    EXPECT_LT(got.begin, got.end);
  }
}

/// Detection on a sensor in the given units with the automatic threshold.
void check_units(Units units) {
  const SimSensor s = mpu_sensor(units);
  const SimResult sim = simulate_ok(s, six_position_poses(5.0, 2.0));
  const StillDetection det = detect_ok(sim.recording);
  EXPECT_NEAR(det.sample_rate_hz, 100.0, 1e-6);
  EXPECT_EQ(det.window_samples, 50u);
  EXPECT_EQ(det.threshold_source.rfind("noise floor", 0), 0u) << det.threshold_source;
  // The threshold is about k = 3 times the still noise variance (3 axes).
  const double sigma_a = s.accel_noise_density * 10.0;
  EXPECT_GT(det.accel_threshold, 2.0 * 3.0 * sigma_a * sigma_a);
  EXPECT_LT(det.accel_threshold, 4.0 * 3.0 * sigma_a * sigma_a);
  expect_matches_truth(det, sim);
  for (std::size_t k = 0; k < det.intervals.size(); ++k) {
    const StillInterval& iv = det.intervals[k];
    const double n = static_cast<double>(iv.end - iv.begin);
    EXPECT_EIGEN_NEAR(iv.accel_mean, sim.still[k].accel_raw_expected, 6.0 * sigma_a / std::sqrt(n));
  }
}

TEST(Still, FindsTheThreeGramSchmidtPoses) {
  const SimResult sim = simulate_ok(mpu_sensor(Units::g), gram_schmidt_poses(5.0, 2.0));
  const StillDetection det = detect_ok(sim.recording);
  expect_matches_truth(det, sim);
  EXPECT_TRUE(det.rejected.empty());
  EXPECT_GT(det.gyro_threshold, 0.0);
}

TEST(Still, FindsTheSixPositions) {
  const SimResult sim = simulate_ok(mpu_sensor(Units::g), six_position_poses(4.0, 1.5));
  expect_matches_truth(detect_ok(sim.recording), sim);
}

TEST(Still, AutomaticThresholdInG) { check_units(Units::g); }
TEST(Still, AutomaticThresholdInMetresPerSecondSquared) { check_units(Units::mps2); }
TEST(Still, AutomaticThresholdInRawCounts) { check_units(Units::counts); }

TEST(Still, AccelerometerOnlyAndGyroIgnored) {
  SimOptions o;
  o.with_gyro = false;
  o.move_accel_rms = 0.05;
  const SimResult sim = simulate_ok(mpu_sensor(Units::g), six_position_poses(4.0, 2.0), o);
  const StillDetection det = detect_ok(sim.recording);
  expect_matches_truth(det, sim);
  EXPECT_EQ(det.gyro_threshold, 0.0);
  EXPECT_FALSE(det.intervals[0].gyro_mean.has_value());

  const SimResult with_gyro = simulate_ok(mpu_sensor(Units::g), six_position_poses(4.0, 2.0));
  StillOptions so;
  so.use_gyro = false;
  const StillDetection d2 = detect_ok(with_gyro.recording, so);
  expect_matches_truth(d2, with_gyro);
  EXPECT_EQ(d2.gyro_threshold, 0.0);
  ASSERT_TRUE(d2.intervals[0].gyro_mean.has_value());  // statistics still reported
  EXPECT_EIGEN_NEAR(*d2.intervals[0].gyro_mean, Vec3(0.8, -0.5, 0.3), 0.05);
}

TEST(Still, IntervalStatistics) {
  const SimSensor s = mpu_sensor(Units::g);
  const SimResult sim = simulate_ok(s, six_position_poses(10.0, 2.0));
  const StillDetection det = detect_ok(sim.recording);
  expect_matches_truth(det, sim);
  for (std::size_t k = 0; k < det.intervals.size(); ++k) {
    const StillInterval& iv = det.intervals[k];
    EXPECT_EQ(iv.t_begin_s, sim.recording.t_s[iv.begin]);
    EXPECT_EQ(iv.t_end_s, sim.recording.t_s[iv.end - 1]);
    EXPECT_EIGEN_NEAR(iv.accel_std, Vec3::Constant(0.004), 0.0006);
    ASSERT_TRUE(iv.gyro_mean && iv.gyro_std);
    EXPECT_EIGEN_NEAR(*iv.gyro_mean, s.gyro.b, 6.0 * 0.05 / std::sqrt(900.0));
    EXPECT_EIGEN_NEAR(*iv.gyro_std, Vec3::Constant(0.05), 0.0075);
    // The detected samples are inside the true still segment.
    EXPECT_GE(iv.begin, sim.still[k].begin);
    EXPECT_LE(iv.end, sim.still[k].end);
  }
}

TEST(Still, ThresholdFromInitialStillPeriod) {
  const SimSensor s = mpu_sensor(Units::g);
  auto poses = six_position_poses(5.0, 2.0);
  poses[0].still_s = 10.0;
  const SimResult sim = simulate_ok(s, poses);
  StillOptions o;
  o.init_still_s = 10.0;
  const StillDetection det = detect_ok(sim.recording, o);
  EXPECT_EQ(det.threshold_source.rfind("initial still period 0\u201310 s", 0), 0u)
      << det.threshold_source;
  const double va = 3.0 * 0.004 * 0.004, vg = 3.0 * 0.05 * 0.05;
  EXPECT_NEAR(det.accel_threshold, 3.0 * va, 0.3 * va);  // k = 3
  EXPECT_NEAR(det.gyro_threshold, 3.0 * vg, 0.3 * vg);
  expect_matches_truth(det, sim);

  o.threshold_factor = 5.0;
  const StillDetection d5 = detect_ok(sim.recording, o);
  EXPECT_NEAR(d5.accel_threshold / det.accel_threshold, 5.0 / 3.0, 1e-12);
  expect_matches_truth(d5, sim);
}

TEST(Still, UserThresholds) {
  const SimResult sim = simulate_ok(mpu_sensor(Units::g), gram_schmidt_poses(5.0, 2.0));
  StillOptions o;
  o.accel_threshold = 2e-4;
  o.gyro_threshold = 0.03;
  const StillDetection det = detect_ok(sim.recording, o);
  EXPECT_EQ(det.threshold_source, "user");
  EXPECT_EQ(det.accel_threshold, 2e-4);
  EXPECT_EQ(det.gyro_threshold, 0.03);
  expect_matches_truth(det, sim);

  o.gyro_threshold = 0.0;  // mixed sources are named per channel
  const StillDetection mixed = detect_ok(sim.recording, o);
  EXPECT_EQ(mixed.threshold_source.rfind("accel: user; gyro: noise floor", 0), 0u)
      << mixed.threshold_source;

  // A threshold below the noise finds nothing.
  o.accel_threshold = 1e-7;
  EXPECT_TRUE(detect_ok(sim.recording, o).intervals.empty());
}

TEST(Still, AutomaticThresholdWhenMostlyStillOrMostlyMoving) {
  const SimSensor s = mpu_sensor(Units::g);
  SimOptions o;
  o.move_accel_rms = 0.05;
  // 60 s still per pose, 1 s moves: 98 % still.
  const SimResult still = simulate_ok(s, random_poses(4, 5, 60.0, 1.0), o);
  const StillDetection ds = detect_ok(still.recording);
  expect_matches_truth(ds, still);
  // 2 s still per pose, 8 s moves: 80 % moving.
  const SimResult moving = simulate_ok(s, random_poses(12, 6, 2.0, 8.0), o);
  const StillDetection dm = detect_ok(moving.recording);
  expect_matches_truth(dm, moving);
  // Both find the same noise floor.
  EXPECT_NEAR(dm.accel_threshold / ds.accel_threshold, 1.0, 0.25);
  EXPECT_NEAR(dm.gyro_threshold / ds.gyro_threshold, 1.0, 0.25);
}

TEST(Still, ShortStillSegmentsAreDropped) {
  auto poses = six_position_poses(3.0, 1.0);
  poses[2].still_s = 1.2;  // 1.2 s - one window < 1 s after detection
  const SimResult sim = simulate_ok(mpu_sensor(Units::g), poses);
  const StillDetection det = detect_ok(sim.recording);
  ASSERT_EQ(det.intervals.size(), 5u);
  for (const StillInterval& iv : det.intervals)
    EXPECT_TRUE(iv.end <= sim.still[2].begin || iv.begin >= sim.still[2].end);
  StillOptions o;
  o.min_duration_s = 0.5;
  expect_matches_truth(detect_ok(sim.recording, o), sim);
}

TEST(Still, RejectsASaturatedPose) {
  SimSensor s = mpu_sensor(Units::counts);
  s.accel.S = Mat3::Identity() / 16384.0;
  s.accel.b = Vec3(100.0, -100.0, 1200.0);
  s.accel_noise_density = 2.0;   // sigma = 20 counts
  s.accel_full_scale = 16800.0;  // only +Z up (16384 + 1200) clips
  const SimResult sim = simulate_ok(s, six_position_poses(4.0, 1.5));
  StillOptions o;
  o.accel_full_scale = 16800.0;
  const StillDetection det = detect_ok(sim.recording, o);
  ASSERT_EQ(det.intervals.size(), 5u);
  ASSERT_EQ(det.rejected.size(), 1u);
  const RejectedInterval& rj = det.rejected[0];
  EXPECT_GE(rj.begin, sim.still[4].begin);
  EXPECT_LE(rj.end, sim.still[4].end);
  EXPECT_EQ(rj.reason, "saturated at sample " + std::to_string(rj.begin) + " (az = 16800)");
  // Without the option the clipped pose is accepted.
  EXPECT_EQ(detect_ok(sim.recording).intervals.size(), 6u);
}

TEST(Still, RejectsASingleSaturatedSampleAtItsIndex) {
  SimSensor s = mpu_sensor(Units::counts);
  s.accel.S = Mat3::Identity() / 16384.0;
  s.accel.b = Vec3(100.0, -100.0, 50.0);
  s.accel_noise_density = 4.0;  // sigma = 40 counts
  SimResult sim = simulate_ok(s, gram_schmidt_poses(5.0, 2.0));
  // +X up reads x = 16484; a sample 8 sigma higher is at full scale (no
  // other sample comes within 9 sigma of it).
  const std::size_t j = sim.still[0].begin + 200;
  const double fs = sim.still[0].accel_raw_expected.x() + 8.0 * 40.0;
  sim.recording.accel[j].x() = std::round(fs);
  StillOptions o;
  o.accel_full_scale = std::round(fs);
  const StillDetection det = detect_ok(sim.recording, o);
  ASSERT_EQ(det.intervals.size(), 2u);
  ASSERT_EQ(det.rejected.size(), 1u);
  EXPECT_LE(det.rejected[0].begin, j);
  EXPECT_GT(det.rejected[0].end, j);
  EXPECT_TRUE(
      contains(det.rejected[0].reason, "saturated at sample " + std::to_string(j) + " (ax = "))
      << det.rejected[0].reason;
}

TEST(Still, RejectsASpikeAtItsIndex) {
  SimResult sim = simulate_ok(mpu_sensor(Units::g), six_position_poses(5.0, 2.0));
  const std::size_t j = sim.still[3].begin + 250;
  sim.recording.accel[j].x() += 10.0 * 0.004;  // 10 sigma
  StillOptions o;
  o.spike_sigma = 6.0;
  const StillDetection det = detect_ok(sim.recording, o);
  ASSERT_EQ(det.rejected.size(), 1u);
  EXPECT_EQ(det.intervals.size(), 5u);
  EXPECT_EQ(det.rejected[0].reason.rfind("spike at sample " + std::to_string(j) + " (ax = ", 0), 0u)
      << det.rejected[0].reason;
  EXPECT_TRUE(contains(det.rejected[0].reason, "sigma from the interval mean"));

  // A gyroscope spike too.
  SimResult simg = simulate_ok(mpu_sensor(Units::g), six_position_poses(5.0, 2.0));
  const std::size_t jg = simg.still[1].begin + 123;
  simg.recording.gyro[jg].z() -= 10.0 * 0.05;
  const StillDetection dg = detect_ok(simg.recording, o);
  ASSERT_EQ(dg.rejected.size(), 1u);
  EXPECT_EQ(dg.rejected[0].reason.rfind("spike at sample " + std::to_string(jg) + " (gz = ", 0), 0u)
      << dg.rejected[0].reason;
  // No spikes in clean data.
  const StillDetection clean =
      detect_ok(simulate_ok(mpu_sensor(Units::g), six_position_poses(5.0, 2.0)).recording, o);
  EXPECT_TRUE(clean.rejected.empty());
}

TEST(Still, LargeOffsetsDoNotCancel) {
  // A 1e6 offset with 1e-3 noise: naive sum-of-squares variance would lose
  // all digits (1e12 * 1e-16 >> 1e-6). Timestamps in Unix seconds.
  SimSensor s;
  s.accel.b = Vec3(1e6, -2e6, 3e6);
  s.accel_noise_density = 1e-4;  // sigma = 1e-3
  s.gyro.b = Vec3(5e5, 5e5, -5e5);
  s.gyro_noise_density = 1e-3;
  SimOptions o;
  o.t0_s = 1.7e9;
  const SimResult sim = simulate_ok(s, six_position_poses(5.0, 2.0), o);
  const StillDetection det = detect_ok(sim.recording);
  expect_matches_truth(det, sim);
  EXPECT_NEAR(det.accel_threshold, 3.0 * 3e-6, 0.6e-6 * 3.0);
  EXPECT_NEAR(det.gyro_threshold, 3.0 * 3e-4, 0.6e-4 * 3.0);
}

TEST(Still, OneMillionSamples) {
  // 1000 poses of 8 s still + 2 s move at 100 Hz = 1e6 samples. Correctness
  // at scale (the running-sum update is O(N); no timing is asserted).
  SimOptions o;
  o.move_accel_rms = 0.02;
  const SimResult sim = simulate_ok(mpu_sensor(Units::g), random_poses(1000, 77, 8.0, 2.0), o);
  ASSERT_EQ(sim.recording.size(), 1000u * 800u + 999u * 200u);
  const StillDetection det = detect_ok(sim.recording);
  expect_matches_truth(det, sim);
  EXPECT_TRUE(det.rejected.empty());
}

TEST(Still, NoiseFreeAndQuantisedData) {
  SimSensor s;  // no noise at all
  const SimResult sim = simulate_ok(s, six_position_poses(3.0, 1.0));
  const StillDetection det = detect_ok(sim.recording);
  expect_matches_truth(det, sim);

  // Coarse quantisation: most still windows have zero variance.
  SimSensor q = mpu_sensor(Units::counts);
  q.accel_noise_density = 0.03;  // sigma = 0.3 LSB
  q.gyro_noise_density = 0.03;
  const SimResult simq = simulate_ok(q, six_position_poses(3.0, 1.0));
  expect_matches_truth(detect_ok(simq.recording), simq);
}

TEST(Still, TimestampGapsCutIntervals) {
  auto poses = gram_schmidt_poses(5.0, 2.0);
  poses[1].still_s = 20.0;
  SimOptions o;
  o.timestamp_jitter_s = 0.002;
  // Pose 1 is still over samples [700, 2700): drop 100 in the middle and a
  // single sample (a one-sample loss does not cut).
  o.drop_ranges = {{1600, 1700}, {2000, 2001}};
  const SimResult sim = simulate_ok(mpu_sensor(Units::g), poses, o);
  const StillDetection det = detect_ok(sim.recording);
  ASSERT_EQ(det.intervals.size(), 4u);
  // Samples 1600.. are dropped: kept sample 1600 is the first after the gap.
  EXPECT_EQ(det.intervals[1].end, 1600u);
  EXPECT_EQ(det.intervals[2].begin, 1600u);
  EXPECT_GT(det.intervals[2].end, 1900u);
}

TEST(Still, RejectsBadInput) {
  const SimResult sim = simulate_ok(mpu_sensor(Units::g), gram_schmidt_poses(3.0, 1.0));
  Recording rec = sim.recording;

  rec.accel[123].y() = NAN;
  EXPECT_TRUE(contains(detect_error(rec), "accel[123].y is not finite"));
  rec = sim.recording;
  rec.gyro[77].x() = INFINITY;
  EXPECT_TRUE(contains(detect_error(rec), "gyro[77].x is not finite"));
  rec = sim.recording;
  rec.t_s[5] = NAN;
  EXPECT_TRUE(contains(detect_error(rec), "t_s[5] is not finite"));
  rec = sim.recording;
  rec.t_s[10] = rec.t_s[9];
  EXPECT_TRUE(contains(detect_error(rec), "sample 10"));
  rec = sim.recording;
  rec.gyro.pop_back();
  EXPECT_TRUE(contains(detect_error(rec), "gyro has"));

  EXPECT_TRUE(contains(detect_error(Recording{}), "need at least 2"));
  EXPECT_TRUE(contains(detect_error(sim.recording.slice(0, 1)), "need at least 2"));
  EXPECT_TRUE(contains(detect_error(sim.recording.slice(0, 30)), "too short"));

  StillOptions o;
  o.window_s = 0.01;  // 1 sample at 100 Hz
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "need at least 2 samples per window"));
  o = {};
  o.window_s = -1.0;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "window_s"));
  o = {};
  o.min_duration_s = NAN;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "min_duration_s"));
  o = {};
  o.accel_threshold = -1.0;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "accel_threshold"));
  o = {};
  o.gyro_threshold = INFINITY;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "gyro_threshold"));
  o = {};
  o.threshold_factor = -2.0;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "threshold_factor"));
  o = {};
  o.accel_full_scale = -1.0;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "full_scale"));
  o = {};
  o.spike_sigma = NAN;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "spike_sigma"));
  o = {};
  o.init_still_s = 100.0;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "longer than the recording"));
  o.init_still_s = 0.2;
  EXPECT_TRUE(contains(detect_error(sim.recording, o), "fewer than one window"));
  EXPECT_EQ(detect_error(sim.recording, o).rfind("detect_still: ", 0), 0u);
}

// Issue 14 item 9: the zero the poses are named from.
TEST(Still, PoseReferenceZeroIsTheOriginUnlessAZeroOffsetDominates) {
  const auto interval = [](const Vec3& m) {
    StillInterval iv;
    iv.accel_mean = m;
    iv.accel_std = Vec3::Constant(16.0);
    return iv;
  };
  const Vec3 zero(32890.0, 32680.0, 32930.0);
  const double g = 4065.0;
  // +x, +y, +Z up, +x twice: the zero of the level axes.
  std::vector<StillInterval> table = {
      interval(zero + g * Vec3::UnitX()), interval(zero + g * Vec3::UnitX() + Vec3(3, -2, 1)),
      interval(zero + g * Vec3::UnitY()), interval(zero + g * Vec3::UnitZ())};
  EXPECT_EIGEN_NEAR(pose_reference_zero(table), zero, 2.0);
  // The six axis poses, and four of them.
  std::vector<StillInterval> six;
  for (int a = 0; a < 3; ++a)
    for (double sgn : {1.0, -1.0}) six.push_back(interval(zero + sgn * g * Vec3::Unit(a)));
  EXPECT_EIGEN_NEAR(pose_reference_zero(six), zero, 1e-9);
  six.resize(4);
  EXPECT_EIGEN_NEAR(pose_reference_zero(six), zero, 1e-9);
  // Signed data (a bias of tens of mg): the origin, as before.
  for (auto& iv : table) iv.accel_mean -= zero - Vec3(120.0, -80.0, 60.0);
  EXPECT_EQ(pose_reference_zero(table), Vec3::Zero());
  // One pose, or two: nothing to estimate.
  EXPECT_EQ(pose_reference_zero({interval(zero), interval(zero + Vec3(5, 5, 5))}), Vec3::Zero());
  EXPECT_EQ(
      pose_reference_zero({interval(zero + g * Vec3::UnitX()), interval(zero + g * Vec3::UnitY())}),
      Vec3::Zero());
  EXPECT_EQ(pose_reference_zero({}), Vec3::Zero());
}

}  // namespace
}  // namespace imucal
