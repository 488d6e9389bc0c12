#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "imucal/procedure.hpp"
#include "imucal/sim.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

/// An MPU-6050-like accelerometer in g: scale errors of a few percent and axes
/// skewed by tenths of a degree, written in the method's frame (raw = A f + b
/// with A lower triangular, so the true S = A^-1 is what the method returns).
SimSensor realistic_sensor(const Mat3& mounting) {
  Mat3 A;
  const double d = kRadPerDeg;
  A << 1.021, 0, 0,                                             //
      0.987 * std::sin(0.5 * d), 0.987 * std::cos(0.5 * d), 0,  //
      1.013 * std::sin(-0.3 * d), 1.013 * std::sin(0.6 * d), 1.013;
  SimSensor s;
  s.accel.S = A.inverse();
  s.accel.b = Vec3(0.035, -0.021, 0.047);
  s.accel_noise_density = 400e-6;  // MPU-6050 datasheet, g/sqrt(Hz)
  s.gyro_noise_density = 0.005;    // dps/sqrt(Hz)
  s.mounting = mounting;
  return s;
}

Mat3 some_mounting() {
  return Eigen::AngleAxisd(0.8 * kRadPerDeg, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
}

Vec3 row_angles(const Mat3& A) {
  const auto ang = [&](int i, int k) {
    return std::acos(A.row(i).normalized().dot(A.row(k).normalized()));
  };
  return Vec3(ang(0, 1), ang(0, 2), ang(1, 2));
}

}  // namespace

TEST(TableProcedure, RecoversScaleSkewAndMountingFromSimulatedRecording) {
  const SimSensor sensor = realistic_sensor(some_mounting());
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SimOptions so;
    so.rate_hz = 100;
    so.seed = seed;
    auto sim = simulate(sensor, gram_schmidt_poses(6.0, 2.0), so);
    ASSERT_TRUE(sim.ok()) << sim.error().message;
    TableProcedureOptions o;
    o.bias = sensor.accel.b;  // the method needs the bias from elsewhere
    auto r = run_table_procedure(sim->recording, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_TRUE(r->detection.has_value());
    EXPECT_EQ(r->detection->intervals.size(), 3u);
    EXPECT_TRUE(r->warnings.empty());
    const auto& g = r->result;
    // S: noise of the pose means is ~0.2 mg, so S agrees to ~1e-3.
    EXPECT_EIGEN_NEAR(g.calibration.S, sensor.accel.S, 1.5e-3);
    // Inter-axis angles of the raw sensor to 0.05 deg.
    const Vec3 true_angles = row_angles(sensor.accel.S.inverse());
    EXPECT_EIGEN_NEAR(Vec3(g.axis_angles_before_rad * kDegPerRad), Vec3(true_angles * kDegPerRad),
                      0.05);
    // Mounting: Q is the up directions in the sensor frame = mounting^T.
    const double mount_err =
        Eigen::AngleAxisd(g.Q * sensor.mounting).angle() * kDegPerRad;  // Q * mounting ~ I
    EXPECT_LT(mount_err, 0.05);
    EXPECT_NEAR(g.mounting_angle_rad * kDegPerRad, 0.8, 0.05);
    // Calibrated pose means: orthogonal, 1 g.
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(r->calibrated_stats[j].mean.norm(), 1.0, 1e-3);
      for (int k = j + 1; k < 3; ++k)
        EXPECT_NEAR(std::abs(r->calibrated_stats[j].mean.normalized().dot(
                        r->calibrated_stats[k].mean.normalized())),
                    0.0, 1e-3);
    }
    EXPECT_EIGEN_NEAR(g.axis_angles_after_rad, Vec3::Constant(kPi / 2), 1e-9);
  }
}

TEST(TableProcedure, ThreePoseBiasIsBiasedBySkewAsDocumented) {
  SimSensor sensor = realistic_sensor(Mat3::Identity());
  sensor.accel_noise_density = 0;
  sensor.gyro_noise_density = 0;
  SimOptions so;
  auto sim = simulate(sensor, gram_schmidt_poses(6.0, 2.0), so);
  ASSERT_TRUE(sim.ok());
  TableProcedureOptions o;
  o.still.accel_threshold = 1e-9;
  o.still.gyro_threshold = 1e-9;
  auto r = run_table_procedure(sim->recording, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->bias_source, "3-pose rule");
  // Noise-free: b_y error = A(1,0) * g / 2 (y reads its skew toward x in pose +X up).
  const Mat3 A = sensor.accel.S.inverse();
  EXPECT_NEAR(r->bias.bias.y() - sensor.accel.b.y(), A(1, 0) / 2.0, 1e-9);
  EXPECT_NEAR(r->bias.bias.x() - sensor.accel.b.x(), 0.0, 1e-9);
}

TEST(TableProcedure, RawCountsWithInputGravity) {
  SimSensor sensor = realistic_sensor(some_mounting());
  sensor.accel.S /= 16384.0;  // raw counts at +-2 g
  sensor.accel.b *= 16384.0;
  sensor.accel_noise_density *= 16384.0;
  sensor.accel_lsb = 1.0;
  sensor.accel_full_scale = 32767;
  auto sim = simulate(sensor, gram_schmidt_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok());
  TableProcedureOptions o;
  o.method.input_gravity = 16384.0;
  o.method.gravity = kStandardGravity_mps2;
  o.bias = sensor.accel.b;
  auto r = run_table_procedure(sim->recording, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EIGEN_NEAR(Mat3(r->result.calibration.S / kStandardGravity_mps2), sensor.accel.S,
                    1.5e-3 / 16384.0);
  EXPECT_NEAR(r->calibrated_stats[2].mean.norm(), kStandardGravity_mps2, 1e-2);
}

TEST(TableProcedure, ExplicitSegmentsAndShortPoseWarning) {
  const SimSensor sensor = realistic_sensor(Mat3::Identity());
  auto sim = simulate(sensor, gram_schmidt_poses(3.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok());
  TableProcedureOptions o;
  for (const auto& iv : sim->still) o.segments.emplace_back(iv.begin, iv.end);
  auto r = run_table_procedure(sim->recording, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->detection.has_value());
  ASSERT_EQ(r->warnings.size(), 3u);
  EXPECT_HAS(r->warnings[0], "pose +X up was held still for only");
}

TEST(TableProcedure, WrongPoseOrderNamesWhatWasFound) {
  const SimSensor sensor = realistic_sensor(Mat3::Identity());
  std::vector<SimPose> poses = gram_schmidt_poses(6.0, 2.0);
  std::swap(poses[0].housing_to_world, poses[1].housing_to_world);
  auto sim = simulate(sensor, poses, SimOptions{});
  ASSERT_TRUE(sim.ok());
  auto r = run_table_procedure(sim->recording);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  const std::string& m = r.error().message;
  EXPECT_HAS(m, "found 3 still interval(s) in 3 pose(s): +Y up");
}

TEST(TableProcedure, TooFewPosesSaysHowManyWereFound) {
  const SimSensor sensor = realistic_sensor(Mat3::Identity());
  std::vector<SimPose> poses = gram_schmidt_poses(6.0, 2.0);
  poses.pop_back();
  auto sim = simulate(sensor, poses, SimOptions{});
  ASSERT_TRUE(sim.ok());
  auto r = run_table_procedure(sim->recording);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "found 2 still interval(s)");
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
}

TEST(TableProcedure, BadSegmentsAreRejected) {
  const SimSensor sensor = realistic_sensor(Mat3::Identity());
  auto sim = simulate(sensor, gram_schmidt_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok());
  TableProcedureOptions o;
  o.segments = {{0, 10}, {20, 30}};
  EXPECT_ERROR(run_table_procedure(sim->recording, o), ErrorCode::invalid_argument,
               "need 3 segments");
  o.segments = {{0, 10}, {20, 30}, {40, 1000000}};
  auto r = run_table_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "segment 3 [40, 1000000)");
  EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
}

TEST(TableProcedure, RejectsNonFiniteRecording) {
  const SimSensor sensor = realistic_sensor(Mat3::Identity());
  auto sim = simulate(sensor, gram_schmidt_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok());
  sim->recording.accel[123].z() = std::nan("");
  auto r = run_table_procedure(sim->recording);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "sample 123");
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
}

TEST(TableProcedure, ReportsResidualsAndSaysWhenInputIsAlreadyCalibrated) {
  // A realistic sensor: residuals before are percent-level, after ~noise; no note.
  auto sim =
      simulate(realistic_sensor(some_mounting()), gram_schmidt_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok());
  auto r = run_table_procedure(sim->recording);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->quality.count, 3u);
  EXPECT_GT(r->quality.rms_before, 5e-3);
  EXPECT_LT(r->quality.rms_after, 1e-9);  // three poses, S = g L^-1: exact on its own means
  for (const auto& w : r->warnings) EXPECT_EQ(w.find("already calibrated"), std::string::npos) << w;

  // An already calibrated input (|a| = 1 g): the procedure succeeds and says so.
  SimSensor ideal;
  ideal.accel_noise_density = 400e-6;
  ideal.gyro_noise_density = 0.005;
  auto cal = simulate(ideal, gram_schmidt_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(cal.ok());
  auto c = run_table_procedure(cal->recording);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_LT(c->quality.rms_before, 1e-3);
  bool noted = false;
  for (const auto& w : c->warnings)
    noted = noted || w.find("input already calibrated") != std::string::npos;
  EXPECT_TRUE(noted) << "no 'already calibrated' warning";
  EXPECT_EIGEN_NEAR(c->result.calibration.S, Mat3::Identity(), 2e-3);
}

// Issue 14 item 9: raw unsigned counts with the zero at 32768 (8 g at 4065
// counts per g). The poses were named from the raw origin, where every
// reading points along about (1, 1, 1).
TEST(TableProcedure, RawUnsignedCountsWithAZeroOffsetOfSeveralG) {
  std::mt19937_64 rng(23);
  const SimSensor sensor = unsigned_counts_sensor(rng);
  SimOptions so;
  so.seed = 23;
  so.move_accel_rms = 0.3;
  auto sim = simulate(sensor, gram_schmidt_poses(8.0, 3.0), so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  TableProcedureOptions o;
  o.method.input_gravity = kUnsignedCountsPerG;
  auto r = run_table_procedure(sim->recording, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(sim->still.size(), 3u);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_GE(r->segments[j].first, sim->still[j].begin) << j;
    EXPECT_LE(r->segments[j].second, sim->still[j].end) << j;
    EXPECT_NEAR(r->calibrated_stats[j].mean.norm(), 1.0, 1e-3) << j;
  }
  // The 3-pose bias rule is biased by the axis skew (a few tens of counts here).
  EXPECT_EIGEN_NEAR(r->bias.bias, sensor.accel.b, 150.0);

  // A pose taken the wrong way up (-Y for +Y) is named as seen from the
  // sensor's zero; from the raw origin it looked like +X or +Z up.
  auto poses = gram_schmidt_poses(8.0, 3.0);
  poses[1].housing_to_world = pose_axis_up(1, -1);
  auto wrong = simulate(sensor, poses, so);
  ASSERT_TRUE(wrong.ok());
  auto w = run_table_procedure(wrong->recording, o);
  ASSERT_FALSE(w.ok());
  const std::string& m = w.error().message;
  EXPECT_HAS(m, "in 3 pose(s): +X up (");
  EXPECT_HAS(m, ", -Y up (");
  EXPECT_HAS(m, ", +Z up (");
  EXPECT_HAS(m, "zero offset of several g");
  // Two wrong poses (-X, -Y, +Z up): still named right.
  poses[0].housing_to_world = pose_axis_up(0, -1);
  auto two = simulate(sensor, poses, so);
  ASSERT_TRUE(two.ok());
  auto w2 = run_table_procedure(two->recording, o);
  ASSERT_FALSE(w2.ok());
  EXPECT_HAS(w2.error().message, "in 3 pose(s): -X up (");
  EXPECT_EQ(w2.error().code, ErrorCode::degenerate);
  EXPECT_HAS(w2.error().message, ", -Y up (");
}

// Issue 14 item 20: segments that share samples were reported as a magnitude
// problem; they are named, with the shared samples.
TEST(TableProcedure, OverlappingOrIdenticalSegmentsAreNamed) {
  auto sim =
      simulate(realistic_sensor(Mat3::Identity()), gram_schmidt_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok());
  TableProcedureOptions o;
  o.segments = {{100, 500}, {100, 500}, {sim->still[2].begin, sim->still[2].end}};
  auto r = run_table_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  const std::string& m = r.error().message;
  EXPECT_HAS(m, "segment 1 (+X up) [100, 500) and segment 2 (+Y up) [100, 500) are identical");
  EXPECT_EQ(m.find("magnitude"), std::string::npos) << m;

  o.segments = {{100, 500}, {sim->still[1].begin, sim->still[1].end}, {300, 700}};
  r = run_table_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message,
             "segment 1 (+X up) [100, 500) and segment 3 (+Z up) [300, "
             "700) overlap in samples [300, 500)");

  // Adjacent segments share no sample: accepted (they fail later, on the poses).
  o.segments = {{100, 300}, {300, 500}, {sim->still[2].begin, sim->still[2].end}};
  r = run_table_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.find("overlap"), std::string::npos) << r.error().message;
}

// Issue 16: the table procedure's steps moved into the shared pipeline skeleton
// (procedures/pipeline.hpp); its messages stay byte for byte.
TEST(TableProcedure, GivenSegmentMessagesAreExact) {
  const SimSensor sensor = realistic_sensor(Mat3::Identity());
  auto sim = simulate(sensor, gram_schmidt_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok());
  const std::string n = std::to_string(sim->recording.size());
  TableProcedureOptions o;
  o.segments = {{0, 10}, {20, 30}};
  auto r = run_table_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "table procedure: need 3 segments (+X, +Y, +Z up), got 2");
  o.segments = {{0, 10}, {20, 30}, {40, 1000000}};
  r = run_table_procedure(sim->recording, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            "table procedure: segment 3 [40, 1000000) is empty or past the " + n + " samples");
}

TEST(TableProcedure, WrongPosesMessageNamesIntervalsAndThreshold) {
  // Six poses where three are needed: every interval named, then the threshold.
  const SimSensor sensor = realistic_sensor(Mat3::Identity());
  auto sim = simulate(sensor, six_position_poses(6.0, 2.0), SimOptions{});
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  auto det = detect_still(sim->recording);
  ASSERT_TRUE(det.ok());
  ASSERT_EQ(det->intervals.size(), 6u);
  auto r = run_table_procedure(sim->recording);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  const std::string& m = r.error().message;
  EXPECT_EQ(m.rfind("table procedure: need the 3 poses +X up, +Y up, +Z up in that order; found "
                    "6 still interval(s) in 6 pose(s): +X up (",
                    0),
            0u)
      << m;
  EXPECT_HAS(m, " s), -X up (");
  std::ostringstream thr;
  thr.precision(3);
  thr << det->accel_threshold;
  const std::string tail = " s) (threshold " + thr.str() + ", " + det->threshold_source + ")";
  ASSERT_GE(m.size(), tail.size());
  EXPECT_EQ(m.substr(m.size() - tail.size()), tail) << m;
}
