// Tests of the simulator (include/imucal/sim.hpp): suite Sim.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "imucal/sim.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

/// A sensor in g and deg/s with a clearly non-trivial true calibration.
SimSensor skewed_sensor() {
  SimSensor s;
  s.accel.S << 1.02, 0.01, -0.015,  //
      0.0, 0.98, 0.02,              //
      0.0, 0.0, 1.01;
  s.accel.b = Vec3(0.03, -0.02, 0.05);
  s.gyro.S << 0.97, -0.02, 0.01,  //
      0.015, 1.03, -0.01,         //
      0.02, 0.01, 0.99;
  s.gyro.b = Vec3(0.8, -0.5, 0.3);
  return s;
}

Mat3 tilted_mounting() {
  return (Eigen::AngleAxisd(0.2, Vec3::UnitX()) * Eigen::AngleAxisd(-0.1, Vec3::UnitY()) *
          Eigen::AngleAxisd(0.3, Vec3::UnitZ()))
      .toRotationMatrix();
}

bool is_rotation(const Mat3& R) {
  return (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-12 &&
         std::abs(R.determinant() - 1.0) < 1e-12;
}

Vec3 mean_of(const std::vector<Vec3>& x, std::size_t b, std::size_t e) {
  Vec3 m = Vec3::Zero();
  for (std::size_t i = b; i < e; ++i) m += x[i];
  return m / static_cast<double>(e - b);
}

Vec3 std_of(const std::vector<Vec3>& x, std::size_t b, std::size_t e) {
  const Vec3 m = mean_of(x, b, e);
  Vec3 ss = Vec3::Zero();
  for (std::size_t i = b; i < e; ++i) ss += (x[i] - m).cwiseAbs2();
  return (ss / static_cast<double>(e - b - 1)).cwiseSqrt();
}

/// Expects the simulation to succeed and returns it.
SimResult run(const SimSensor& s, const std::vector<SimPose>& p, const SimOptions& o = {}) {
  auto r = simulate(s, p, o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? *r : SimResult{};
}

/// The error message of a simulation that must fail.
std::string failure(const SimSensor& s, const std::vector<SimPose>& p, const SimOptions& o = {}) {
  auto r = simulate(s, p, o);
  EXPECT_FALSE(r.ok());
  if (r.ok()) return {};
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  return r.error().message;
}

TEST(Sim, SameSeedGivesBitIdenticalRecording) {
  SimSensor s = skewed_sensor();
  s.accel_noise_density = 300e-6;
  s.gyro_noise_density = 0.005;
  SimOptions o;
  o.seed = 42;
  o.timestamp_jitter_s = 1e-4;
  o.move_accel_rms = 0.05;
  const auto poses = random_poses(8, 7, 2.0, 1.0);
  const SimResult a = run(s, poses, o);
  const SimResult b = run(s, poses, o);
  ASSERT_EQ(a.recording.size(), b.recording.size());
  ASSERT_GT(a.recording.size(), 0u);
  for (std::size_t i = 0; i < a.recording.size(); ++i) {
    ASSERT_EQ(a.recording.t_s[i], b.recording.t_s[i]) << i;
    ASSERT_TRUE((a.recording.accel[i].array() == b.recording.accel[i].array()).all()) << i;
    ASSERT_TRUE((a.recording.gyro[i].array() == b.recording.gyro[i].array()).all()) << i;
  }
  o.seed = 43;
  const SimResult c = run(s, poses, o);
  ASSERT_EQ(c.recording.size(), a.recording.size());
  EXPECT_NE(c.recording.accel[10], a.recording.accel[10]);
  EXPECT_NE(c.recording.gyro[10], a.recording.gyro[10]);
  EXPECT_NE(c.recording.t_s[10], a.recording.t_s[10]);
}

TEST(Sim, StillMeansEqualInverseCalibrationOfTrueForce) {
  SimSensor s = skewed_sensor();
  s.mounting = tilted_mounting();
  s.accel_noise_density = 400e-6;  // sigma = 0.004 g at 100 Hz
  s.gyro_noise_density = 0.005;    // sigma = 0.05 deg/s
  const SimResult r = run(s, six_position_poses(10.0, 2.0));
  ASSERT_EQ(r.still.size(), 6u);
  const Mat3 S_inv = s.accel.S.inverse();
  const double tol = 5.0 * 0.004 / std::sqrt(1000.0);
  for (std::size_t k = 0; k < r.still.size(); ++k) {
    const SimInterval& iv = r.still[k];
    SCOPED_TRACE("pose " + std::to_string(k));
    EXPECT_EQ(iv.pose, k);
    EXPECT_EQ(iv.end - iv.begin, 1000u);
    EXPECT_NEAR(iv.specific_force.norm(), 1.0, 1e-12);
    // Housing axis k/2 with sign +-1 is up; the sensor sees it through the mounting.
    Vec3 up_h = Vec3::Zero();
    up_h[static_cast<int>(k / 2)] = k % 2 == 0 ? 1.0 : -1.0;
    EXPECT_EIGEN_NEAR(iv.specific_force, s.mounting.transpose() * up_h, 1e-12);
    const Vec3 expected_raw = S_inv * iv.specific_force + s.accel.b;
    EXPECT_EIGEN_NEAR(iv.accel_raw_expected, expected_raw, 1e-12);
    EXPECT_EIGEN_NEAR(mean_of(r.recording.accel, iv.begin, iv.end), expected_raw, tol);
    EXPECT_EIGEN_NEAR(s.accel.apply(mean_of(r.recording.accel, iv.begin, iv.end)),
                      iv.specific_force, 2.0 * tol);
    EXPECT_EIGEN_NEAR(mean_of(r.recording.gyro, iv.begin, iv.end), s.gyro.b,
                      5.0 * 0.05 / std::sqrt(1000.0));
  }
}

TEST(Sim, NoiseSigmaIsDensityTimesSqrtRate) {
  SimSensor s;
  s.accel_noise_density = 400e-6;
  s.gyro_noise_density = 0.01;
  SimOptions o;
  o.rate_hz = 200.0;
  const SimResult r = run(s, {{pose_axis_up(2, +1), 100.0, 0.0}}, o);
  ASSERT_EQ(r.recording.size(), 20000u);
  const double sa = 400e-6 * std::sqrt(200.0);
  const double sg = 0.01 * std::sqrt(200.0);
  // Relative standard error of a std estimate from n samples: 1/sqrt(2n) = 0.5 %.
  EXPECT_EIGEN_NEAR(std_of(r.recording.accel, 0, 20000), Vec3::Constant(sa), 0.03 * sa);
  EXPECT_EIGEN_NEAR(std_of(r.recording.gyro, 0, 20000), Vec3::Constant(sg), 0.03 * sg);
  // Zero-mean around the true values.
  EXPECT_EIGEN_NEAR(mean_of(r.recording.accel, 0, 20000), Vec3(0, 0, 1), 5.0 * sa / std::sqrt(2e4));
  EXPECT_EIGEN_NEAR(mean_of(r.recording.gyro, 0, 20000), Vec3::Zero(), 5.0 * sg / std::sqrt(2e4));
}

TEST(Sim, GyroIntegralOverAMoveEqualsTheRotationAngle) {
  SimSensor s = skewed_sensor();
  s.mounting = tilted_mounting();
  const double rate = 100.0;
  // +Z up -> +X up is a 90-degree tilt about housing -y; with the minimal
  // rotations of pose_axis_up, +X up -> +Y up is 120 degrees.
  const std::vector<SimPose> poses = {{pose_axis_up(2, +1), 2.0, 1.5},
                                      {pose_axis_up(0, +1), 2.0, 1.5},
                                      {pose_axis_up(1, +1), 2.0, 1.5}};
  const SimResult r = run(s, poses);
  ASSERT_EQ(r.moves.size(), 2u);
  const double expected_deg[] = {90.0, 120.0};
  for (const SimMove& mv : r.moves) {
    SCOPED_TRACE("move from pose " + std::to_string(mv.from_pose));
    EXPECT_NEAR(mv.angle_rad * kDegPerRad, expected_deg[mv.from_pose], 1e-9);
    EXPECT_EQ(mv.end - mv.begin, 150u);
    EXPECT_NEAR(mv.duration_s, 151.0 / rate, 1e-12);
    Vec3 integral_deg = Vec3::Zero();
    for (std::size_t i = mv.begin; i < mv.end; ++i)
      integral_deg += s.gyro.apply(r.recording.gyro[i]) / rate;
    EXPECT_NEAR(integral_deg.norm(), expected_deg[mv.from_pose], 0.5);
    EXPECT_EIGEN_NEAR(integral_deg, mv.angle_rad * kDegPerRad * mv.axis_sensor, 0.5);
  }
  // The first move turns about housing -y, seen through the mounting.
  EXPECT_EIGEN_NEAR(r.moves[0].axis_sensor, s.mounting.transpose() * -Vec3::UnitY(), 1e-12);
  // Angular velocity starts and ends near zero (minimum-jerk profile).
  EXPECT_LT(s.gyro.apply(r.recording.gyro[r.moves[0].begin]).norm(), 0.1);
  EXPECT_LT(s.gyro.apply(r.recording.gyro[r.moves[0].end - 1]).norm(), 0.1);
  // The gyro reads exactly its bias while still.
  for (const SimInterval& iv : r.still)
    for (std::size_t i = iv.begin; i < iv.end; ++i)
      ASSERT_EIGEN_NEAR(r.recording.gyro[i], s.gyro.b, 1e-12);
}

TEST(Sim, GyroIntegralMatchesRandomMovesAndAccelKeepsGravityNorm) {
  SimSensor s = skewed_sensor();
  s.mounting = tilted_mounting();
  s.gravity = kStandardGravity_mps2;
  SimOptions o;
  o.rate_hz = 250.0;
  const SimResult r = run(s, random_poses(12, 3, 1.0, 2.0), o);
  ASSERT_EQ(r.moves.size(), 11u);
  for (const SimMove& mv : r.moves) {
    Vec3 integral_rad = Vec3::Zero();
    for (std::size_t i = mv.begin; i < mv.end; ++i)
      integral_rad += s.gyro.apply(r.recording.gyro[i]) * kRadPerDeg / o.rate_hz;
    EXPECT_EIGEN_NEAR(integral_rad, mv.angle_rad * mv.axis_sensor, 0.5 * kRadPerDeg);
  }
  // Without a disturbance, the calibrated accelerometer measures gravity only.
  for (std::size_t i = 0; i < r.recording.size(); ++i)
    ASSERT_NEAR(s.accel.apply(r.recording.accel[i]).norm(), kStandardGravity_mps2, 1e-9) << i;
}

TEST(Sim, MoveDisturbanceOnlyDuringMoves) {
  SimSensor s;
  SimOptions o;
  o.move_accel_rms = 0.1;
  const SimResult r = run(s, six_position_poses(1.0, 2.0), o);
  for (const SimInterval& iv : r.still)
    for (std::size_t i = iv.begin; i < iv.end; ++i)
      ASSERT_NEAR(r.recording.accel[i].norm(), 1.0, 1e-12);
  double max_dev = 0.0;
  for (const SimMove& mv : r.moves)
    for (std::size_t i = mv.begin; i < mv.end; ++i)
      max_dev = std::max(max_dev, std::abs(r.recording.accel[i].norm() - 1.0));
  EXPECT_GT(max_dev, 0.02);
  EXPECT_LT(max_dev, 1.0);
}

TEST(Sim, PoseHelpersPointTheRequestedAxisUp) {
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {+1, -1}) {
      SCOPED_TRACE("axis " + std::to_string(axis) + " sign " + std::to_string(sign));
      const Mat3 R = pose_axis_up(axis, sign);
      ASSERT_TRUE(is_rotation(R));
      Vec3 up = Vec3::Zero();
      up[axis] = sign;
      EXPECT_EIGEN_NEAR(R * up, Vec3::UnitZ(), 1e-15);
      // Minimal rotation: 90 degrees for horizontal axes.
      const double angle = Eigen::AngleAxisd(R).angle();
      EXPECT_NEAR(angle, axis == 2 ? (sign > 0 ? 0.0 : kPi) : kPi / 2.0, 1e-12);
    }
  EXPECT_EIGEN_NEAR(pose_axis_up(2, +1), Mat3::Identity(), 0.0);
  EXPECT_EIGEN_NEAR(pose_axis_up(2, -1), Vec3(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-15);
  EXPECT_FALSE(pose_axis_up(3, 1).allFinite());
  EXPECT_FALSE(pose_axis_up(0, 0).allFinite());

  const Vec3 u(0.3, -0.5, 0.2);
  const Mat3 R = pose_from_up(u);
  ASSERT_TRUE(is_rotation(R));
  EXPECT_EIGEN_NEAR(R * u.normalized(), Vec3::UnitZ(), 1e-15);
  EXPECT_NEAR(Eigen::AngleAxisd(R).angle(), std::acos(u.normalized().z()), 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(R).axis().z(), 0.0, 1e-12);  // about a horizontal axis
  EXPECT_FALSE(pose_from_up(Vec3::Zero()).allFinite());
  EXPECT_FALSE(pose_from_up(Vec3(NAN, 0, 1)).allFinite());

  // The simulated accelerometer sees +1 g on the axis pointing up.
  const auto gs = gram_schmidt_poses(1.0, 0.5);
  ASSERT_EQ(gs.size(), 3u);
  const SimResult r3 = run(SimSensor{}, gs);
  ASSERT_EQ(r3.still.size(), 3u);
  for (int k = 0; k < 3; ++k)
    EXPECT_EIGEN_NEAR(r3.recording.accel[r3.still[k].begin], Vec3::Unit(k), 1e-15);

  const auto six = six_position_poses(1.0, 0.5);
  ASSERT_EQ(six.size(), 6u);
  const SimResult r6 = run(SimSensor{}, six);
  ASSERT_EQ(r6.still.size(), 6u);
  for (int k = 0; k < 6; ++k)
    EXPECT_EIGEN_NEAR(r6.recording.accel[r6.still[k].begin],
                      (k % 2 == 0 ? 1.0 : -1.0) * Vec3::Unit(k / 2), 1e-15);
}

TEST(Sim, RandomPosesAreWellSpreadAndDeterministic) {
  const std::size_t n = 24;
  const auto a = random_poses(n, 11, 3.0, 1.5);
  const auto b = random_poses(n, 11, 3.0, 1.5);
  const auto c = random_poses(n, 12, 3.0, 1.5);
  ASSERT_EQ(a.size(), n);
  EXPECT_TRUE(random_poses(0, 11, 1.0, 1.0).empty());
  std::vector<Vec3> ups;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(is_rotation(a[i].housing_to_world)) << i;
    EXPECT_EQ(a[i].still_s, 3.0);
    EXPECT_EQ(a[i].move_s, 1.5);
    EXPECT_EIGEN_NEAR(a[i].housing_to_world, b[i].housing_to_world, 0.0);
    // The housing direction that points up.
    ups.push_back(a[i].housing_to_world.transpose() * Vec3::UnitZ());
  }
  EXPECT_GT((a[0].housing_to_world - c[0].housing_to_world).cwiseAbs().maxCoeff(), 1e-3);
  // Fibonacci sphere: nearest neighbours are about sqrt(4 pi / n) rad apart.
  double min_angle = kPi;
  Vec3 sum = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    sum += ups[i];
    for (std::size_t j = i + 1; j < n; ++j)
      min_angle = std::min(min_angle, std::acos(std::clamp(ups[i].dot(ups[j]), -1.0, 1.0)));
  }
  EXPECT_GT(min_angle, 0.5 * std::sqrt(4.0 * kPi / static_cast<double>(n)));
  EXPECT_LT(sum.norm() / static_cast<double>(n), 0.1);  // no preferred direction
}

TEST(Sim, MountingRotatesTheReadings) {
  SimSensor s;
  s.mounting = tilted_mounting();
  const SimResult r = run(s, {{pose_axis_up(2, +1), 1.0, 0.0}});
  EXPECT_EIGEN_NEAR(r.recording.accel[0], s.mounting.transpose() * Vec3::UnitZ(), 1e-15);
  EXPECT_EIGEN_NEAR(r.still[0].specific_force, s.mounting.transpose() * Vec3::UnitZ(), 1e-15);
}

TEST(Sim, RawCountsQuantisationAndSaturation) {
  SimSensor s;
  s.accel.S = Mat3::Identity() / 16384.0;  // 16384 LSB/g
  s.accel.b = Vec3(120.0, -80.0, 1200.0);
  s.accel_noise_density = 2.0;  // sigma = 20 counts at 100 Hz
  s.accel_lsb = 1.0;
  s.accel_full_scale = 16800.0;
  s.gyro.S = Mat3::Identity() / 131.0;  // 131 LSB/(deg/s)
  s.gyro.b = Vec3(-40.0, 25.0, 10.0);
  s.gyro_noise_density = 0.005 * 131.0;
  s.gyro_lsb = 1.0;
  s.gyro_full_scale = 32767.0;
  const SimResult r = run(s, six_position_poses(2.0, 1.0));
  for (std::size_t i = 0; i < r.recording.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(r.recording.accel[i][a], std::round(r.recording.accel[i][a])) << i;
      ASSERT_EQ(r.recording.gyro[i][a], std::round(r.recording.gyro[i][a])) << i;
      ASSERT_LE(std::abs(r.recording.accel[i][a]), 16800.0) << i;
    }
  // +Z up: 16384 + 1200 counts clip at 16800.
  const SimInterval& zup = r.still[4];
  for (std::size_t i = zup.begin; i < zup.end; ++i) ASSERT_EQ(r.recording.accel[i].z(), 16800.0);
  EXPECT_NEAR(zup.accel_raw_expected.z(), 17584.0, 1e-9);  // before clipping
  // -Z up is not clipped.
  const SimInterval& zdown = r.still[5];
  EXPECT_NEAR(mean_of(r.recording.accel, zdown.begin, zdown.end).z(), 1200.0 - 16384.0, 5.0);
}

// The format of issue 14 item 9: raw unsigned 16-bit counts with the zero at
// 32768 and about 4065 counts per g, 41 hand-held poses over about 512 s.
TEST(Sim, UnsignedCountsSensorAndHandHeldPoses) {
  std::mt19937_64 rng(5);
  const SimSensor s = unsigned_counts_sensor(rng);
  const auto poses = hand_held_poses();
  ASSERT_EQ(poses.size(), 41u);
  EXPECT_EQ(poses.front().still_s, 50.0);
  SimOptions o;
  o.move_accel_rms = 0.3;
  o.seed = 5;
  auto sim = simulate(s, poses, o);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  const Recording& rec = sim->recording;
  const double duration = rec.t_s.back() - rec.t_s.front();
  EXPECT_GT(duration, 480.0);
  EXPECT_LT(duration, 540.0);
  ASSERT_EQ(sim->still.size(), 41u);
  for (std::size_t i = 0; i < rec.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(rec.accel[i][a], std::round(rec.accel[i][a])) << i;
      ASSERT_GE(rec.accel[i][a], 0.0) << i;
      ASSERT_LE(rec.accel[i][a], 65535.0) << i;
      ASSERT_GE(rec.gyro[i][a], 0.0) << i;
      ASSERT_LE(rec.gyro[i][a], 65535.0) << i;
    }
  for (const SimInterval& iv : sim->still) {
    const Vec3 m = mean_of(rec.accel, iv.begin, iv.end);
    // Within 1.1 g (and 50 mg of bias) of 32768 on every axis, |m - zero| near 4065.
    EXPECT_LT((m - Vec3::Constant(kUnsignedZeroCounts)).cwiseAbs().maxCoeff(),
              1.1 * 4065.0 + 300.0);
    EXPECT_NEAR((m - s.accel.b).norm() / kUnsignedCountsPerG, 1.0, 0.05);
    EXPECT_EIGEN_NEAR(m, iv.accel_raw_expected, 5.0);
  }
  // The still gyroscope reads its zero: 32768 counts plus a bias of at most 2 deg/s.
  const SimInterval& first = sim->still.front();
  EXPECT_LT(
      (mean_of(rec.gyro, first.begin, first.end) - Vec3::Constant(32768.0)).cwiseAbs().maxCoeff(),
      2.0 * 131.0 + 1.0);
}

TEST(Sim, TimestampsJitterAndDroppedSamples) {
  SimSensor s;
  SimOptions o;
  o.rate_hz = 50.0;
  o.t0_s = 1.7e9;
  o.timestamp_jitter_s = 0.004;  // 20 % of the period
  o.drop_ranges = {{120, 170}, {300, 301}};
  const SimResult r = run(s, gram_schmidt_poses(4.0, 2.0), o);
  // 3 x 200 still + 2 x 100 move = 800 samples, 51 dropped.
  ASSERT_EQ(r.recording.size(), 749u);
  for (std::size_t i = 0; i < r.recording.size(); ++i) {
    const std::size_t orig = i < 120 ? i : (i < 250 ? i + 50 : i + 51);
    ASSERT_NEAR(r.recording.t_s[i], o.t0_s + static_cast<double>(orig) / 50.0, 0.004 + 1e-6) << i;
    if (i > 0) {
      ASSERT_GT(r.recording.t_s[i], r.recording.t_s[i - 1]) << i;
    }
  }
  auto timing = r.recording.timing();
  ASSERT_TRUE(timing.ok()) << timing.error().message;
  ASSERT_GE(timing->gaps.size(), 1u);
  EXPECT_EQ(timing->gaps[0].index, 120u);
  EXPECT_EQ(timing->gaps[0].missing, 50u);
  // Ground truth refers to the recording after dropping.
  ASSERT_EQ(r.still.size(), 3u);
  EXPECT_EQ(r.still[0].begin, 0u);
  EXPECT_EQ(r.still[0].end, 150u);    // orig [0, 200) minus the 50 of [120, 170)
  EXPECT_EQ(r.still[1].begin, 250u);  // orig 301: 51 dropped before it
  EXPECT_EQ(r.still[1].end, 449u);
  EXPECT_EQ(r.still[2].begin, 549u);
  EXPECT_EQ(r.still[2].end, 749u);
  ASSERT_EQ(r.moves.size(), 2u);
  EXPECT_EQ(r.moves[0].begin, 150u);  // orig [200, 300): 50 dropped before it
  EXPECT_EQ(r.moves[0].end, 250u);
}

TEST(Sim, ChannelsAreIndependentRandomStreams) {
  SimSensor s = skewed_sensor();
  s.accel_noise_density = 300e-6;
  s.gyro_noise_density = 0.005;
  s.with_temp = true;
  s.temp_C = 31.5;
  SimOptions o;
  o.seed = 9;
  const auto poses = six_position_poses(1.0, 1.0);
  const SimResult with = run(s, poses, o);
  o.with_gyro = false;
  const SimResult without = run(s, poses, o);
  EXPECT_TRUE(with.recording.has_gyro());
  EXPECT_FALSE(without.recording.has_gyro());
  ASSERT_EQ(with.recording.size(), without.recording.size());
  ASSERT_TRUE(with.recording.has_temp());
  for (std::size_t i = 0; i < with.recording.size(); ++i) {
    ASSERT_TRUE((with.recording.accel[i].array() == without.recording.accel[i].array()).all());
    ASSERT_EQ(with.recording.temp_C[i], 31.5);
  }
  EXPECT_TRUE(with.recording.validate().ok());
  EXPECT_FALSE(run(SimSensor{}, poses).recording.has_temp());
}

TEST(Sim, RejectsBadInputNamingTheField) {
  const SimSensor ok_sensor;
  const auto poses = six_position_poses(1.0, 1.0);
  auto has = [](const std::string& msg, const std::string& part) {
    return msg.find(part) != std::string::npos;
  };

  SimOptions o;
  o.rate_hz = 0.0;
  EXPECT_TRUE(has(failure(ok_sensor, poses, o), "rate_hz"));
  o.rate_hz = NAN;
  EXPECT_TRUE(has(failure(ok_sensor, poses, o), "rate_hz"));
  o = {};
  o.timestamp_jitter_s = 0.006;  // > half of 10 ms
  EXPECT_TRUE(has(failure(ok_sensor, poses, o), "timestamp_jitter_s"));
  o = {};
  o.drop_ranges = {{5, 3}};
  EXPECT_TRUE(has(failure(ok_sensor, poses, o), "drop_ranges[0] = [5, 3) is reversed"));
  o.drop_ranges = {{0, 10}, {5, 100000}};
  EXPECT_TRUE(has(failure(ok_sensor, poses, o), "drop_ranges[1]"));
  o.drop_ranges = {{0, 1100}};
  EXPECT_TRUE(has(failure(ok_sensor, poses, o), "remove every sample"));
  o = {};
  o.move_accel_rms = -1.0;
  EXPECT_TRUE(has(failure(ok_sensor, poses, o), "move_accel_rms"));

  EXPECT_TRUE(has(failure(ok_sensor, {}), "no poses"));
  EXPECT_TRUE(has(failure(ok_sensor, {{Mat3::Identity(), 0.0, 0.0}}), "no samples"));

  auto bad_poses = poses;
  bad_poses[2].still_s = -1.0;
  EXPECT_TRUE(has(failure(ok_sensor, bad_poses), "pose 2: still_s"));
  bad_poses = poses;
  bad_poses[0].move_s = INFINITY;
  EXPECT_TRUE(has(failure(ok_sensor, bad_poses), "pose 0: move_s"));
  bad_poses = poses;
  bad_poses[1].housing_to_world = Vec3(1, 1, -1).asDiagonal();
  EXPECT_TRUE(has(failure(ok_sensor, bad_poses), "pose 1: housing_to_world is not a rotation"));
  bad_poses[1].housing_to_world = 1.1 * Mat3::Identity();
  EXPECT_TRUE(has(failure(ok_sensor, bad_poses), "pose 1: housing_to_world is not orthonormal"));
  bad_poses[1].housing_to_world = pose_axis_up(7, 1);
  EXPECT_TRUE(has(failure(ok_sensor, bad_poses), "pose 1: housing_to_world is not finite"));

  SimSensor s;
  s.accel.S(2, 2) = 0.0;
  EXPECT_TRUE(has(failure(s, poses), "sensor.accel.S is singular"));
  s = {};
  s.gyro.S.row(1) = s.gyro.S.row(0);
  EXPECT_TRUE(has(failure(s, poses), "sensor.gyro.S is singular"));
  o = {};
  o.with_gyro = false;  // the gyro calibration is not used then
  EXPECT_TRUE(simulate(s, poses, o).ok());
  s = {};
  s.accel.b.x() = NAN;
  EXPECT_TRUE(has(failure(s, poses), "sensor.accel.b is not finite"));
  s = {};
  s.accel_noise_density = -1e-3;
  EXPECT_TRUE(has(failure(s, poses), "sensor.accel_noise_density"));
  s = {};
  s.gyro_noise_density = NAN;
  EXPECT_TRUE(has(failure(s, poses), "sensor.gyro_noise_density"));
  s = {};
  s.mounting = -Mat3::Identity();
  EXPECT_TRUE(has(failure(s, poses), "sensor.mounting is not a rotation"));
  s = {};
  s.gravity = 0.0;
  EXPECT_TRUE(has(failure(s, poses), "sensor.gravity"));
  s = {};
  s.accel_lsb = -1.0;
  EXPECT_TRUE(has(failure(s, poses), "sensor.accel_lsb"));
  s = {};
  s.accel_full_scale = NAN;
  EXPECT_TRUE(has(failure(s, poses), "sensor.accel_full_scale"));
  // Every message says where it comes from.
  EXPECT_EQ(failure(s, poses).rfind("simulate: ", 0), 0u);
}

}  // namespace
}  // namespace imucal
