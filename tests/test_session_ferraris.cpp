// The guided Ferraris session: six still poses, then a turn about each axis,
// each judged live (wrong axis, the other way, short, in parts with pauses),
// and the calibration equal to calibrate_ferraris() of the same data.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "imucal/ferraris.hpp"
#include "imucal/session.hpp"
#include "imucal/sim.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

constexpr double kCountsPerDps = 131.0;

SimSensor counts_imu() {
  SimSensor s = test::mpu6050_counts_sensor();
  Mat3 A;  // raw = A omega_dps + b
  A << 1.02, 0.01, -0.015, 0.004, 0.985, 0.02, -0.012, 0.008, 1.01;
  s.gyro.S = (kCountsPerDps * A).inverse();
  s.gyro.b = Vec3(40.0, -25.0, 15.0);
  s.gyro_noise_density = 0.005 * kCountsPerDps;
  s.gyro_g_sensitivity << 3.0, -2.0, 1.0, 0.5, 4.0, -1.5, -2.0, 1.0, 2.5;  // counts per g
  return s;
}

SessionOptions ferraris_options() {
  SessionOptions o;
  o.method = SessionMethod::ferraris;
  o.set_units(test::kMpu6050LsbPerG, kCountsPerDps);
  o.ferraris.gyro_output_unit = GyroUnit::deg_per_s;
  return o;
}

struct Fed {
  std::vector<SessionEvent> events;
  std::string text;
};

Fed feed(CalibrationSession& s, const Recording& r) {
  Fed out;
  SessionEvent e;
  while (s.poll(e)) out.events.push_back(e);
  for (std::size_t i = 0; i < r.size(); ++i) {
    s.push(r.sample(i));
    while (s.poll(e)) out.events.push_back(e);
  }
  for (const SessionEvent& ev : out.events)
    if (ev.kind != SessionEventKind::progress ||
        std::string(ev.message).find("paused") != std::string::npos)
      out.text += std::string(to_string(ev.kind)) + ": " + ev.message + "\n";
  return out;
}

std::vector<const SessionEvent*> of_kind(const Fed& r, SessionEventKind k) {
  std::vector<const SessionEvent*> out;
  for (const SessionEvent& e : r.events)
    if (e.kind == k) out.push_back(&e);
  return out;
}

SimPose turn_pose(int axis, double angle_rad, double spin_s = 4.0) {
  SimPose p{pose_axis_up(axis, +1), 4.0, 2.0};
  p.spin_axis_housing = Vec3::Unit(axis);
  p.spin_angle_rad = angle_rad;
  p.spin_s = spin_s;
  p.still_after_spin_s = 4.0;
  return p;
}

TEST(SessionFerraris, GuidesThroughSixPosesAndThreeTurns) {
  const SimSensor s = counts_imu();
  SimOptions so;
  so.seed = 3;
  auto sim = simulate(s, ferraris_poses(6.0, 2.0, 4.0, 2.0 * kPi), so);
  ASSERT_TRUE(sim.ok());
  auto ses = CalibrationSession::create(ferraris_options());
  ASSERT_TRUE(ses.ok()) << ses.error().message;
  const Fed run = feed(*ses, sim->recording);
  SCOPED_TRACE(run.text);
  ASSERT_EQ(ses->state(), SessionState::done) << ses->error().message;
  const auto cap = of_kind(run, SessionEventKind::captured);
  ASSERT_EQ(cap.size(), 9u);
  EXPECT_EQ(cap[6]->pose, 6);
  EXPECT_HAS(std::string(cap[6]->message), "captured the turn about +x: 3");
  EXPECT_HAS(run.text,
             "wanted: hold +X up still, then turn 360 deg about +x (counter-clockwise "
             "seen from above)");
  EXPECT_TRUE(of_kind(run, SessionEventKind::rejected).empty());
  // Progress of a turn in degrees turned.
  int turn_progress = 0;
  for (const SessionEvent& e : run.events)
    if (e.kind == SessionEventKind::progress && e.pose == 7) ++turn_progress;
  EXPECT_GE(turn_progress, 9);

  const SessionResult& r = *ses->result();
  ASSERT_TRUE(r.ferraris.has_value());
  const Mat3& S = r.ferraris->gyro.triad.S;
  EXPECT_LT((S - s.gyro.S).cwiseAbs().maxCoeff(), 2e-3 * s.gyro.S.cwiseAbs().maxCoeff());
  EXPECT_LT((r.ferraris->gyro.triad.b - s.gyro.b).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LT((r.ferraris->gyro.g_sensitivity - s.gyro_g_sensitivity).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_EIGEN_NEAR(Mat3(r.calibration.S * s.accel.S.inverse()), Mat3::Identity(), 1e-3);
  // The same statistics through calibrate_ferraris() give the same result.
  std::array<BlockStats, 6> acc, gyr;
  std::array<FerrarisTurn, 3> turns;
  for (std::size_t j = 0; j < 6; ++j) {
    acc[j] = r.captures[j].raw;
    gyr[j] = r.captures[j].gyro;
  }
  for (std::size_t j = 0; j < 3; ++j) turns[j] = *r.captures[6 + j].turn;
  auto direct = calibrate_ferraris(acc, gyr, turns, ferraris_options().ferraris);
  ASSERT_TRUE(direct.ok()) << direct.error().message;
  EXPECT_EIGEN_NEAR(direct->gyro.triad.S, S, 0.0);
}

TEST(SessionFerraris, RejectsBadTurnsAndSaysWhy) {
  const SimSensor s = counts_imu();
  std::vector<SimPose> poses = six_position_poses(6.0, 2.0);
  poses.push_back(turn_pose(0, -2.0 * kPi));  // x: the other way
  poses.push_back(turn_pose(0, 1.5 * kPi));   // x: 270 deg, then still beyond the pause wait
  poses.back().still_after_spin_s = 8.0;
  SimPose wrong = turn_pose(0, 2.0 * kPi);  // x up, turned about y
  wrong.spin_axis_housing = Vec3::UnitY();
  poses.push_back(wrong);
  poses.push_back(turn_pose(0, 2.0 * kPi));  // x: fine
  SimOptions so;
  so.seed = 5;
  auto sim = simulate(s, poses, so);
  ASSERT_TRUE(sim.ok());
  auto ses = CalibrationSession::create(ferraris_options());
  ASSERT_TRUE(ses.ok());
  const Fed run = feed(*ses, sim->recording);
  SCOPED_TRACE(run.text);
  std::vector<const SessionEvent*> rej;
  for (const SessionEvent* e : of_kind(run, SessionEventKind::rejected))
    if (e->reason == SessionRejectReason::bad_turn) rej.push_back(e);
  ASSERT_EQ(rej.size(), 3u);
  for (const SessionEvent* e : rej) EXPECT_EQ(e->pose, 6);
  EXPECT_HAS(std::string(rej[0]->message), "the turn about +x went the other way (-3");
  EXPECT_HAS(std::string(rej[0]->message), "turn counter-clockwise seen from above");
  EXPECT_HAS(std::string(rej[1]->message), "the turn about +x measured 2");
  EXPECT_HAS(std::string(rej[1]->message), "deg short of 360 deg: turn again");
  EXPECT_HAS(std::string(rej[2]->message), "the turn about +x turned about y");
  EXPECT_TRUE(ses->is_captured(6));
  EXPECT_FALSE(ses->is_captured(7));
  EXPECT_EQ(ses->missing_description(), "turn about +y, turn about +z");
  EXPECT_STREQ(to_string(SessionRejectReason::bad_turn), "turn rejected");
}

TEST(SessionFerraris, ATurnInPartsWithPausesCounts) {
  const SimSensor s = counts_imu();
  std::vector<SimPose> poses = six_position_poses(6.0, 2.0);
  Mat3 R = pose_axis_up(0, +1);
  for (int q = 0; q < 4; ++q) {  // x: four quarter turns, 1.5 s pauses
    SimPose p{R, q == 0 ? 4.0 : 0.0, 0.0};
    p.spin_axis_housing = Vec3::UnitX();
    p.spin_angle_rad = kPi / 2.0;
    p.spin_s = 1.5;
    p.still_after_spin_s = q == 3 ? 4.0 : 1.5;
    poses.push_back(p);
    R = R * Eigen::AngleAxisd(kPi / 2.0, Vec3::UnitX()).toRotationMatrix();
  }
  poses.back().move_s = 2.0;
  poses.push_back(turn_pose(1, 2.0 * kPi));
  poses.push_back(turn_pose(2, 2.0 * kPi));
  SimOptions so;
  so.seed = 7;
  auto sim = simulate(s, poses, so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  auto ses = CalibrationSession::create(ferraris_options());
  ASSERT_TRUE(ses.ok());
  const Fed run = feed(*ses, sim->recording);
  SCOPED_TRACE(run.text);
  ASSERT_EQ(ses->state(), SessionState::done) << ses->error().message;
  EXPECT_HAS(run.text, "turn about +x: paused at 9");
  EXPECT_TRUE(of_kind(run, SessionEventKind::rejected).empty());
  EXPECT_LT((ses->result()->ferraris->gyro.triad.S - s.gyro.S).cwiseAbs().maxCoeff(),
            2e-3 * s.gyro.S.cwiseAbs().maxCoeff());
}

TEST(SessionFerraris, NeedsGyroscopeSamplesAndNamesTheMethod) {
  auto m = parse_session_method("ferraris");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(*m, SessionMethod::ferraris);
  EXPECT_STREQ(to_string(SessionMethod::ferraris), "ferraris");
  auto ses = CalibrationSession::create(ferraris_options());
  ASSERT_TRUE(ses.ok());
  EXPECT_EQ(ses->required_count(), 9);
  Sample smp;
  smp.t_s = 0.0;
  smp.accel = Vec3(0, 0, test::kMpu6050LsbPerG);
  EXPECT_EQ(ses->push(smp), SessionState::failed);
  EXPECT_HAS(ses->error().message, "needs gyroscope samples");
  EXPECT_EQ(ses->error().code, ErrorCode::invalid_argument);
}

}  // namespace
}  // namespace imucal
