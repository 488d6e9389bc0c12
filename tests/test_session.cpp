// Tests of the guided calibration session (include/imucal/session.hpp):
// suites Session, SessionManual, SessionAlloc. Every recording comes from the
// simulator with noise; the scripts hold poses, wrong poses, repeated poses and
// jolts, and the tests check the exact sequence of captures and rejections and
// the final calibration against the simulator's truth.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "imucal/session.hpp"
#include "imucal/sim.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

constexpr double kRate = 100.0;

/// Forward model S_f (raw per g): scale errors of a few percent and
/// misalignment of about a degree, for raw units `lsb` per g.
Mat3 forward(double lsb) {
  Mat3 A;
  A << 1.021, 0.012, -0.015,  //
      -0.009, 0.985, 0.018,   //
      0.016, -0.011, 1.012;
  return lsb * A;
}

/// An MPU-6050-like sensor (400 ug/sqrt(Hz): 4 mg per sample at 100 Hz) in
/// raw units of `lsb` per g, with a bias of tens of mg.
SimSensor sensor(double lsb = 1.0) {
  SimSensor s;
  s.accel.S = forward(lsb).inverse();
  s.accel.b = lsb * Vec3(0.031, -0.024, 0.017);
  s.accel_noise_density = 400e-6 * lsb;
  s.gyro_noise_density = 0.005;
  s.gyro.b = Vec3(0.4, -0.3, 0.2);
  return s;
}

/// The housing orientation with its `axis` (sign `sign`) turned `tilt_deg`
/// away from up (towards the next axis).
Mat3 tilted(int axis, int sign, double tilt_deg) {
  Vec3 up = Vec3::Zero();
  up[axis] = sign;
  Vec3 side = Vec3::Zero();
  side[(axis + 1) % 3] = 1.0;
  const double a = tilt_deg * kRadPerDeg;
  return pose_from_up(std::cos(a) * up + std::sin(a) * side);
}

/// A jolt: `n` samples starting `after_s` into the still part of pose `pose`
/// get a knock of `g_knock` (raw units, all three axes) and a gyro burst.
struct Jolt {
  std::size_t pose = 0;
  double after_s = 0.0;
  double knock = 0.3;
  std::size_t n = 3;
};

SimResult make(const SimSensor& s, const std::vector<SimPose>& poses,
               const std::vector<Jolt>& jolts, std::uint64_t seed, double lsb = 1.0) {
  SimOptions o;
  o.rate_hz = kRate;
  o.seed = seed;
  auto r = simulate(s, poses, o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  SimResult sim = std::move(r).value();
  for (const Jolt& j : jolts) {
    const SimInterval* iv = nullptr;
    for (const SimInterval& v : sim.still)
      if (v.pose == j.pose) iv = &v;
    EXPECT_NE(iv, nullptr);
    if (!iv) continue;
    const std::size_t i0 = iv->begin + static_cast<std::size_t>(j.after_s * kRate);
    for (std::size_t i = i0; i < i0 + j.n && i < iv->end; ++i) {
      sim.recording.accel[i] += lsb * j.knock * Vec3(1.0, -0.7, 0.5);
      sim.recording.gyro[i] += Vec3(40.0, -25.0, 30.0);
    }
  }
  return sim;
}

CalibrationSession session(const SessionOptions& o) {
  auto s = CalibrationSession::create(o);
  EXPECT_TRUE(s.ok()) << s.error().message;
  return std::move(s).value();
}

/// Feeds samples [begin, end) and returns every event, oldest first.
std::vector<SessionEvent> feed(CalibrationSession& s, const Recording& r, std::size_t begin,
                               std::size_t end) {
  std::vector<SessionEvent> out;
  SessionEvent e;
  while (s.poll(e)) out.push_back(e);
  for (std::size_t i = begin; i < end; ++i) {
    s.push(r.sample(i));
    while (s.poll(e)) out.push_back(e);
  }
  return out;
}
std::vector<SessionEvent> feed(CalibrationSession& s, const Recording& r) {
  return feed(s, r, 0, r.size());
}

std::vector<const SessionEvent*> of_kind(const std::vector<SessionEvent>& ev, SessionEventKind k) {
  std::vector<const SessionEvent*> out;
  for (const SessionEvent& e : ev)
    if (e.kind == k) out.push_back(&e);
  return out;
}
// The pointers point into `ev`: a temporary would leave them dangling.
std::vector<const SessionEvent*> of_kind(std::vector<SessionEvent>&& ev,
                                         SessionEventKind k) = delete;

std::string dump(const std::vector<SessionEvent>& ev) {
  std::string s;
  for (const SessionEvent& e : ev) {
    if (e.kind == SessionEventKind::progress) continue;
    s += "  " + std::to_string(e.t_s) + " " + to_string(e.kind) + ": " + e.message + "\n";
  }
  return s;
}

/// The still interval of the simulated pose `pose`.
const SimInterval& still_of(const SimResult& sim, std::size_t pose) {
  for (const SimInterval& v : sim.still)
    if (v.pose == pose) return v;
  ADD_FAILURE() << "no still interval for pose " << pose;
  return sim.still.front();
}

/// The capture lies inside the simulated still interval of `pose` and spans still_s.
void expect_capture_in(const SessionCapture& c, const SimResult& sim, std::size_t pose,
                       double still_s) {
  const SimInterval& v = still_of(sim, pose);
  EXPECT_TRUE(c.captured);
  EXPECT_GE(c.t_begin_s, sim.recording.t_s[v.begin]) << "pose " << pose;
  EXPECT_LE(c.t_end_s, sim.recording.t_s[v.end - 1]) << "pose " << pose;
  EXPECT_NEAR(c.t_end_s - c.t_begin_s, still_s, 0.5 / kRate);
  EXPECT_EQ(c.raw.count, static_cast<std::size_t>(std::lround(still_s * kRate)) + 1);
}

// ------------------------------------------------------------------ gram-schmidt

TEST(Session, GramSchmidtScriptedRecording) {
  const SimSensor s = sensor();
  // 0 +x | 1 -y (wrong) | 2 +x again | 3 +y 15 deg off | 4 +y, jolted 3 s in | 5 +z
  std::vector<SimPose> poses = {{pose_axis_up(0, 1), 7.0, 2.0},  {pose_axis_up(1, -1), 5.0, 2.0},
                                {pose_axis_up(0, 1), 5.0, 2.0},  {tilted(1, 1, 15.0), 5.0, 2.0},
                                {pose_axis_up(1, 1), 11.0, 2.0}, {pose_axis_up(2, 1), 7.0, 2.0}};
  const SimResult sim = make(s, poses, {Jolt{4, 3.0}}, 21);

  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  CalibrationSession ses = session(o);
  const auto ev = feed(ses, sim.recording);
  SCOPED_TRACE(dump(ev));

  // Captures: +x, +y, +z, in this order.
  const auto cap = of_kind(ev, SessionEventKind::captured);
  ASSERT_EQ(cap.size(), 3u);
  EXPECT_EQ(cap[0]->pose, 0);
  EXPECT_EQ(cap[1]->pose, 1);
  EXPECT_EQ(cap[2]->pose, 2);
  EXPECT_EQ(cap[2]->captured_count, 3);

  // Rejections, each once, with its reason.
  const auto rej = of_kind(ev, SessionEventKind::rejected);
  ASSERT_EQ(rej.size(), 4u);
  EXPECT_EQ(rej[0]->reason, SessionRejectReason::wrong_pose);
  EXPECT_TRUE(rej[0]->has_actual);
  EXPECT_EQ(rej[0]->actual, CanonicalPose::neg_y);
  EXPECT_EQ(rej[0]->wanted, CanonicalPose::pos_y);
  EXPECT_STREQ(rej[0]->message, "wrong pose: sensor is in -Y up, wanted +Y up");
  EXPECT_EQ(rej[1]->reason, SessionRejectReason::already_captured);
  EXPECT_EQ(rej[1]->pose, 0);
  EXPECT_EQ(rej[1]->actual, CanonicalPose::pos_x);
  EXPECT_EQ(rej[2]->reason, SessionRejectReason::too_far);
  EXPECT_EQ(rej[2]->pose, 1);
  EXPECT_NEAR(rej[2]->angle_rad * kDegPerRad, 15.0, 2.0);  // raw direction, 1-2 deg of skew
  EXPECT_NE(std::strstr(rej[2]->message, "too far from the required direction ("), nullptr);
  EXPECT_EQ(rej[3]->reason, SessionRejectReason::moved_during_capture);
  EXPECT_EQ(rej[3]->pose, 1);
  // Each rejection happens while its pose is held.
  const double t_jolt = sim.recording.t_s[still_of(sim, 4).begin] + 3.0;
  EXPECT_GE(rej[3]->t_s, t_jolt);
  EXPECT_LT(rej[3]->t_s, t_jolt + 0.1);
  for (int k = 0; k < 3; ++k) {
    const SimInterval& v = still_of(sim, static_cast<std::size_t>(k + 1));
    EXPECT_GE(rej[k]->t_s, sim.recording.t_s[v.begin]);
    EXPECT_LE(rej[k]->t_s, sim.recording.t_s[v.end - 1]);
  }

  // The last events: state done, then done with the residuals.
  ASSERT_EQ(ses.state(), SessionState::done);
  ASSERT_GE(ev.size(), 2u);
  EXPECT_EQ(ev.back().kind, SessionEventKind::done);
  EXPECT_EQ(ev[ev.size() - 2].kind, SessionEventKind::state_changed);
  EXPECT_EQ(ev[ev.size() - 2].state, SessionState::done);
  ASSERT_NE(ses.result(), nullptr);
  const SessionResult& r = *ses.result();
  EXPECT_DOUBLE_EQ(ev.back().residual_rms, r.quality.rms_after);

  // Captures lie inside the right still intervals (the +y one after the jolt).
  expect_capture_in(r.captures[0], sim, 0, 5.0);
  expect_capture_in(r.captures[1], sim, 4, 5.0);
  EXPECT_GT(r.captures[1].t_begin_s, t_jolt + 1.0);  // restarted once the window is clean
  expect_capture_in(r.captures[2], sim, 5, 5.0);

  // The calibration equals the method on the simulator's noise-free means
  // within the noise (0.18 mg per pose mean).
  const std::array<Vec3, 3> truth{still_of(sim, 0).accel_raw_expected,
                                  still_of(sim, 4).accel_raw_expected,
                                  still_of(sim, 5).accel_raw_expected};
  auto want = calibrate_gram_schmidt(truth);
  ASSERT_TRUE(want.ok()) << want.error().message;
  ASSERT_TRUE(r.gram_schmidt.has_value());
  EXPECT_EIGEN_NEAR(r.calibration.S, want->calibration.S, 1e-3);
  EXPECT_EIGEN_NEAR(r.calibration.b, want->calibration.b, 1e-3);
  EXPECT_LT(r.quality.rms_after, 1e-3);
  EXPECT_EQ(r.quality.count, 3u);
  // With the uncertainty propagated from the captures' u_A: the calibration is
  // within 4 of its 1-sigma of the noise-free one, element by element.
  ASSERT_TRUE(r.gram_schmidt->has_uncertainty);
  const GramSchmidtUncertainty& u = r.gram_schmidt->uncertainty;
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(u.bias(i), 0.0);
    EXPECT_LE(std::abs(r.calibration.b(i) - want->calibration.b(i)), 4.0 * u.bias(i)) << i;
    for (int j = 0; j <= i; ++j) {
      EXPECT_GT(u.S(i, j), 0.0);
      EXPECT_LE(std::abs(r.calibration.S(i, j) - want->calibration.S(i, j)), 4.0 * u.S(i, j))
          << i << "," << j;
    }
  }
}

TEST(Session, GramSchmidtInOrderRejectsALaterPoseAsWrong) {
  const SimSensor s = sensor();
  const std::vector<SimPose> poses = {{pose_axis_up(1, 1), 5.0, 2.0},
                                      {pose_axis_up(0, 1), 7.0, 2.0}};
  const SimResult sim = make(s, poses, {}, 3);
  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  o.any_order = false;
  CalibrationSession ses = session(o);
  const auto ev = feed(ses, sim.recording);
  SCOPED_TRACE(dump(ev));
  const auto rej = of_kind(ev, SessionEventKind::rejected);
  ASSERT_EQ(rej.size(), 1u);
  EXPECT_EQ(rej[0]->reason, SessionRejectReason::wrong_pose);
  EXPECT_STREQ(rej[0]->message, "wrong pose: sensor is in +Y up, wanted +X up");
  const auto cap = of_kind(ev, SessionEventKind::captured);
  ASSERT_EQ(cap.size(), 1u);
  EXPECT_EQ(cap[0]->pose, 0);
  EXPECT_EQ(ses.state(), SessionState::waiting);
  EXPECT_EQ(ses.wanted_pose(), CanonicalPose::pos_y);
  EXPECT_EQ(ses.missing_description(), "+Y up, +Z up");
}

// ------------------------------------------------------------------ six-position

void six_position_scripted(double lsb) {
  const SimSensor s = sensor(lsb);
  // Any order: +z, -x, +z again, +y 20 deg off, +y jolted, -y, +x, -z.
  std::vector<SimPose> poses = {{pose_axis_up(2, 1), 7.0, 2.0},  {pose_axis_up(0, -1), 7.0, 2.0},
                                {pose_axis_up(2, 1), 5.0, 2.0},  {tilted(1, 1, 20.0), 5.0, 2.0},
                                {pose_axis_up(1, 1), 11.0, 2.0}, {pose_axis_up(1, -1), 7.0, 2.0},
                                {pose_axis_up(0, 1), 7.0, 2.0},  {pose_axis_up(2, -1), 7.0, 2.0}};
  const SimResult sim = make(s, poses, {Jolt{4, 2.5}}, 5, lsb);

  SessionOptions o;
  o.method = SessionMethod::six_position;
  o.set_units(lsb, 1.0);
  CalibrationSession ses = session(o);
  const auto ev = feed(ses, sim.recording);
  SCOPED_TRACE(dump(ev));

  const auto cap = of_kind(ev, SessionEventKind::captured);
  const std::vector<int> want_order = {4, 1, 2, 3, 0, 5};  // +z, -x, +y, -y, +x, -z
  ASSERT_EQ(cap.size(), want_order.size());
  for (std::size_t k = 0; k < cap.size(); ++k) EXPECT_EQ(cap[k]->pose, want_order[k]) << k;

  const auto rej = of_kind(ev, SessionEventKind::rejected);
  ASSERT_EQ(rej.size(), 3u);
  EXPECT_EQ(rej[0]->reason, SessionRejectReason::already_captured);
  EXPECT_EQ(rej[0]->pose, 4);
  EXPECT_STREQ(rej[0]->message, "pose already captured: +Z up; wanted +X up");
  EXPECT_EQ(rej[1]->reason, SessionRejectReason::too_far);
  EXPECT_EQ(rej[1]->pose, 2);
  EXPECT_NEAR(rej[1]->angle_rad * kDegPerRad, 20.0, 2.0);
  EXPECT_EQ(rej[2]->reason, SessionRejectReason::moved_during_capture);
  EXPECT_EQ(rej[2]->pose, 2);

  // The announcements name the first missing pose after each capture.
  const auto wanted = of_kind(ev, SessionEventKind::pose_wanted);
  ASSERT_EQ(wanted.size(), 6u);  // the first, then after each of the first five captures
  const CanonicalPose want_next[] = {CanonicalPose::pos_x, CanonicalPose::pos_x,
                                     CanonicalPose::pos_x, CanonicalPose::pos_x,
                                     CanonicalPose::pos_x, CanonicalPose::neg_z};
  for (std::size_t k = 0; k < wanted.size(); ++k) {
    EXPECT_TRUE(wanted[k]->has_wanted);
    EXPECT_EQ(wanted[k]->wanted, want_next[k]) << k;
  }

  ASSERT_EQ(ses.state(), SessionState::done);
  const SessionResult& r = *ses.result();
  ASSERT_TRUE(r.six_position.has_value());
  const std::size_t sim_pose_of[6] = {6, 1, 4, 5, 0, 7};
  for (std::size_t j = 0; j < 6; ++j) {
    SCOPED_TRACE(j);
    expect_capture_in(r.captures[j], sim, sim_pose_of[j], 5.0);
    EXPECT_FALSE(r.captures[j].manual);
  }
  // Truth: S (mounting identity) and b, within the noise (0.18 mg per pose mean).
  EXPECT_EIGEN_NEAR(Mat3(r.calibration.S * s.accel.S.inverse()), Mat3::Identity(), 1e-3);
  EXPECT_EIGEN_NEAR(Vec3(r.calibration.b / lsb), Vec3(s.accel.b / lsb), 1e-3);
  EXPECT_LT(r.quality.rms_after, 1e-3);
  EXPECT_NEAR(ev.back().overall_pct, 100.0, 1e-12);
}

TEST(Session, SixPositionScriptedRecordingInG) { six_position_scripted(1.0); }
TEST(Session, SixPositionScriptedRecordingInCounts) { six_position_scripted(16384.0); }

TEST(Session, SlowTiltDuringCaptureIsMovedByDrift) {
  // No gyroscope and a slow 8 deg tilt over 6 s (at most 2.5 deg/s) starting
  // 1 s into the capture of +x: the window variance stays below the still
  // threshold, the drift does not.
  const std::vector<SimPose> poses = {{pose_axis_up(0, 1), 2.0, 6.0},
                                      {tilted(0, 1, 8.0), 8.0, 1.0}};
  SimOptions so;
  so.rate_hz = kRate;
  so.seed = 2;
  so.with_gyro = false;
  auto sim = simulate(sensor(), poses, so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  SessionOptions o;
  CalibrationSession ses = session(o);
  const auto ev = feed(ses, sim->recording);
  SCOPED_TRACE(dump(ev));
  const auto rej = of_kind(ev, SessionEventKind::rejected);
  ASSERT_GE(rej.size(), 1u);
  for (const SessionEvent* r : rej) {
    EXPECT_EQ(r->reason, SessionRejectReason::moved_during_capture);
    EXPECT_NE(std::strstr(r->message, "(drift)"), nullptr) << r->message;
    EXPECT_GT(r->angle_rad, o.max_drift_rad);
    EXPECT_LT(r->angle_rad, o.max_drift_rad + 0.1 * kRadPerDeg);
  }
  // The tilt starts at 2 s; the capture (from about 1 s) would have ended at 6 s.
  EXPECT_GT(rej[0]->t_s, 2.0);
  EXPECT_LT(rej[0]->t_s, 6.0);
  const auto cap = of_kind(ev, SessionEventKind::captured);
  ASSERT_EQ(cap.size(), 1u);
  EXPECT_EQ(cap[0]->pose, 0);
  EXPECT_GE(ses.captures()[0].t_begin_s, rej.back()->t_s);
  // The capture ends in the tilted pose, less than max_drift from its final direction.
  const Vec3 final_up = sim->still.back().accel_raw_expected.normalized();
  EXPECT_LT(std::acos(std::min(1.0, ses.captures()[0].raw.mean.normalized().dot(final_up))),
            o.max_drift_rad);
}

TEST(Session, ProgressEventsEveryTenPercent) {
  const SimResult sim = make(sensor(), {{pose_axis_up(0, 1), 8.0, 1.0}}, {}, 9);
  SessionOptions o;
  CalibrationSession ses = session(o);
  const auto ev = feed(ses, sim.recording);
  const auto pr = of_kind(ev, SessionEventKind::progress);
  ASSERT_EQ(pr.size(), 10u);
  for (std::size_t k = 0; k < pr.size(); ++k) {
    EXPECT_DOUBLE_EQ(pr[k]->progress_pct, 10.0 * static_cast<double>(k + 1));
    EXPECT_NEAR(pr[k]->overall_pct, 10.0 * static_cast<double>(k + 1) / 6.0, 1e-9);
    EXPECT_EQ(pr[k]->pose, 0);
    EXPECT_EQ(pr[k]->state, SessionState::capturing);
  }
  // state capturing comes before the progress, captured after it.
  std::size_t i_cap = 0, i_state = 0;
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (ev[i].kind == SessionEventKind::captured) i_cap = i;
    if (ev[i].kind == SessionEventKind::state_changed && ev[i].state == SessionState::capturing)
      i_state = i;
  }
  EXPECT_LT(i_state, static_cast<std::size_t>(pr.front() - ev.data()));
  EXPECT_GT(i_cap, static_cast<std::size_t>(pr.back() - ev.data()));
  // The progress is monotone in time and spans still_time_s.
  EXPECT_NEAR(pr.back()->t_s - ev[i_state].t_s, 5.0, 1e-9);
}

TEST(Session, RejectionsAreRepeatedOnlyAfterTheRepeatTime) {
  // -Y up held 16 s in a gram-schmidt session: first after settle_s, then
  // every repeat_rejection_s.
  const SimResult sim = make(sensor(), {{pose_axis_up(1, -1), 16.0, 1.0}}, {}, 4);
  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  CalibrationSession ses = session(o);
  const std::vector<SessionEvent> events = feed(ses, sim.recording);
  const auto rej = of_kind(events, SessionEventKind::rejected);
  ASSERT_EQ(rej.size(), 3u);  // at ~2 s, ~7 s, ~12 s
  EXPECT_NEAR(rej[0]->t_s, 2.0, 0.1);
  EXPECT_NEAR(rej[1]->t_s - rej[0]->t_s, 5.0, 0.02);
  EXPECT_NEAR(rej[2]->t_s - rej[1]->t_s, 5.0, 0.02);

  o.repeat_rejection_s = 0.0;  // once until the sensor moves
  CalibrationSession once = session(o);
  const std::vector<SessionEvent> once_events = feed(once, sim.recording);
  EXPECT_EQ(of_kind(once_events, SessionEventKind::rejected).size(), 1u);
}

// Issue 14 item 11: a sensor held 31 or 45 deg from every axis pose, next to
// a captured one, is at no axis pose; it was reported as "pose already
// captured: +X up".
TEST(Session, TiltedBeyondTheToleranceOfEveryAxisPoseIsNotARepeat) {
  // 45 deg from +x and 60 deg from +y and +z: +x is the nearest pose.
  const double c45 = std::cos(45.0 * kRadPerDeg), s45 = std::sin(45.0 * kRadPerDeg);
  const Mat3 diag45 = pose_from_up(Vec3(c45, s45 / std::sqrt(2.0), s45 / std::sqrt(2.0)));
  const SimResult sim = make(
      sensor(),
      {{pose_axis_up(0, 1), 7.0, 2.0}, {tilted(0, 1, 31.0), 6.0, 2.0}, {diag45, 6.0, 2.0}}, {}, 21);
  for (SessionMethod m : {SessionMethod::six_position, SessionMethod::gram_schmidt}) {
    SessionOptions o;
    o.method = m;
    o.repeat_rejection_s = 0.0;
    CalibrationSession ses = session(o);
    const auto ev = feed(ses, sim.recording);
    SCOPED_TRACE(dump(ev));
    const auto cap = of_kind(ev, SessionEventKind::captured);
    ASSERT_EQ(cap.size(), 1u);
    EXPECT_EQ(cap[0]->pose, 0);
    const auto rej = of_kind(ev, SessionEventKind::rejected);
    ASSERT_EQ(rej.size(), 2u);
    for (const SessionEvent* e : rej) {
      EXPECT_EQ(e->reason, SessionRejectReason::too_far);
      EXPECT_EQ(std::strstr(e->message, "already captured"), nullptr) << e->message;
      EXPECT_TRUE(e->has_actual);
      EXPECT_EQ(e->actual, CanonicalPose::pos_x);
    }
    // The raw up direction: the housing tilt seen through the sensor's
    // misalignment and bias (a few degrees).
    EXPECT_NEAR(rej[0]->angle_rad * kDegPerRad, 31.0, 4.0);
    EXPECT_NEAR(rej[1]->angle_rad * kDegPerRad, 45.0, 4.0);
    char want[96];
    for (const SessionEvent* e : rej) {
      std::snprintf(want, sizeof want,
                    "not at an axis pose: %.1f deg from +X up (tolerance 10.0 deg)",
                    e->angle_rad * kDegPerRad);
      EXPECT_NE(std::strstr(e->message, want), nullptr) << e->message;
    }
  }
}

// Issue 14 item 20: a gyroscope in raw counts (131 per deg/s, zero offset
// 32768) never looks still with the thresholds in deg/s; the session says so
// and names the units to give, instead of only "0 of 3 poses captured".
TEST(Session, RawGyroCountsNeverStillSaysWhyAndNamesTheUnits) {
  SimSensor s = sensor();
  s.gyro.S = Mat3::Identity() / 131.0;
  s.gyro.b = Vec3::Constant(kUnsignedZeroCounts) + Vec3(52.0, -39.0, 26.0);
  s.gyro_noise_density = 0.005 * 131.0;
  s.gyro_lsb = 1.0;
  const SimResult sim = make(s, gram_schmidt_poses(7.0, 2.0), {}, 22);
  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  CalibrationSession ses = session(o);
  feed(ses, sim.recording);
  EXPECT_EQ(ses.captured_count(), 0);
  const SessionStillness k = ses.stillness();
  EXPECT_GT(k.full_windows, 1000u);
  EXPECT_EQ(k.still_windows, 0u);
  EXPECT_GT(k.gyro_only_moving, 1000u);
  EXPECT_GT(k.min_gyro_variance_accel_quiet, k.gyro_threshold);
  const std::string hint = ses.stillness_hint();
  EXPECT_HAS(hint, "gyroscope never looked still");
  EXPECT_HAS(hint, "gyroscope units per deg/s (131");

  // With the gyroscope's units the same recording completes, and no hint.
  o.set_units(1.0, 131.0);
  CalibrationSession ok = session(o);
  feed(ok, sim.recording);
  EXPECT_EQ(ok.state(), SessionState::done);
  EXPECT_EQ(ok.stillness_hint(), "");

  // An accelerometer in raw counts given as g: the accelerometer is named.
  SimSensor counts = sensor(4096.0);
  const SimResult raw = make(counts, gram_schmidt_poses(7.0, 2.0), {}, 23, 4096.0);
  CalibrationSession acc = session(SessionOptions{});
  feed(acc, raw.recording);
  EXPECT_EQ(acc.captured_count(), 0);
  EXPECT_HAS(acc.stillness_hint(), "accelerometer never looked still") << acc.stillness_hint();
  EXPECT_HAS(acc.stillness_hint(), "gravity in the input's units");
}

// Issue 14 item 9: raw unsigned counts (zero at 32768, 4065 counts per g).
// From the raw origin every pose points along about (1, 1, 1); with the zero
// given the session captures the six poses and calibrates, offset and all.
TEST(Session, RawUnsignedCountsWithTheZeroGiven) {
  std::mt19937_64 rng(31);
  const SimSensor s = unsigned_counts_sensor(rng);
  SimOptions so;
  so.seed = 31;
  auto sim = simulate(s, six_position_poses(7.0, 2.0), so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  SessionOptions o;
  o.method = SessionMethod::six_position;
  o.set_units(kUnsignedCountsPerG, 131.0);
  CalibrationSession raw = session(o);
  feed(raw, sim->recording);
  EXPECT_LT(raw.captured_count(), 6);

  o.accel_zero = Vec3::Constant(kUnsignedZeroCounts);
  CalibrationSession ses = session(o);
  const auto ev = feed(ses, sim->recording);
  SCOPED_TRACE(dump(ev));
  ASSERT_EQ(ses.state(), SessionState::done);
  const SessionResult& r = *ses.result();
  EXPECT_EIGEN_NEAR(r.calibration.b, s.accel.b, 3.0);
  EXPECT_EIGEN_NEAR(Mat3(r.calibration.S * s.accel.S.inverse()), Mat3::Identity(), 2e-3);
  for (const SessionCapture& c : r.captures)
    EXPECT_NEAR((c.raw.mean - s.accel.b).norm(), kUnsignedCountsPerG, 0.05 * kUnsignedCountsPerG);

  o.accel_zero = Vec3(std::nan(""), 0.0, 0.0);
  EXPECT_FALSE(CalibrationSession::create(o).ok());
}

// ------------------------------------------------------------------ multi-position

TEST(Session, MultiPositionScriptedRecording) {
  const SimSensor s = sensor();
  std::vector<SimPose> base = random_poses(12, 77, 7.0, 2.0);
  // The true up directions of the 12 poses are well apart (>= 40 deg).
  for (std::size_t i = 0; i < base.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      const Vec3 ui = base[i].housing_to_world.transpose() * Vec3::UnitZ();
      const Vec3 uj = base[j].housing_to_world.transpose() * Vec3::UnitZ();
      ASSERT_GT(std::acos(std::clamp(ui.dot(uj), -1.0, 1.0)) * kDegPerRad, 40.0) << i << "," << j;
    }
  // Script: poses 0..4, pose 2 again turned 10 deg about world z and x (a repeat),
  // pose 5 jolted 3 s in (held longer), then poses 6..11.
  std::vector<SimPose> poses(base.begin(), base.begin() + 5);
  SimPose again = base[2];
  again.housing_to_world =
      Eigen::AngleAxisd(10 * kRadPerDeg, Vec3::UnitX()).toRotationMatrix() * again.housing_to_world;
  again.still_s = 5.0;
  poses.push_back(again);
  SimPose jolted = base[5];
  jolted.still_s = 11.0;
  poses.push_back(jolted);
  poses.insert(poses.end(), base.begin() + 6, base.end());
  const SimResult sim = make(s, poses, {Jolt{6, 3.0}}, 13);

  SessionOptions o;
  o.method = SessionMethod::multi_position;
  CalibrationSession ses = session(o);
  EXPECT_EQ(ses.required_count(), 12);
  const auto ev = feed(ses, sim.recording);
  SCOPED_TRACE(dump(ev));

  const auto cap = of_kind(ev, SessionEventKind::captured);
  ASSERT_EQ(cap.size(), 12u);
  for (std::size_t k = 0; k < cap.size(); ++k) {
    EXPECT_EQ(cap[k]->pose, static_cast<int>(k));
    EXPECT_FALSE(cap[k]->has_wanted);
  }
  const auto rej = of_kind(ev, SessionEventKind::rejected);
  ASSERT_EQ(rej.size(), 2u);
  EXPECT_EQ(rej[0]->reason, SessionRejectReason::already_captured);
  EXPECT_EQ(rej[0]->pose, 2);
  EXPECT_NEAR(rej[0]->angle_rad * kDegPerRad, 10.0, 1.5);
  EXPECT_EQ(rej[1]->reason, SessionRejectReason::moved_during_capture);
  EXPECT_EQ(rej[1]->pose, 5);

  ASSERT_EQ(ses.state(), SessionState::done);
  const SessionResult& r = *ses.result();
  ASSERT_TRUE(r.multi_position.has_value());
  ASSERT_EQ(r.captures.size(), 12u);
  const std::size_t sim_pose_of[12] = {0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 12};
  for (std::size_t k = 0; k < 12; ++k) expect_capture_in(r.captures[k], sim, sim_pose_of[k], 5.0);
  // Truth in the method's triangular frame, within the noise.
  const Mat3 S_true = from_imu_tk(*to_imu_tk(s.accel)).S;
  EXPECT_EIGEN_NEAR(Mat3(r.calibration.S * S_true.inverse()), Mat3::Identity(), 1.5e-3);
  EXPECT_EIGEN_NEAR(r.calibration.b, s.accel.b, 1e-3);
  EXPECT_EQ(r.multi_position->pose_count, 12u);
}

// ------------------------------------------------------------------ options, events

TEST(Session, OptionsOutOfDomainAreNamed) {
  auto expect_bad = [](SessionOptions o, const char* name) {
    auto s = CalibrationSession::create(o);
    ASSERT_FALSE(s.ok()) << name;
    EXPECT_EQ(s.error().code, ErrorCode::invalid_argument);
    EXPECT_HAS(s.error().message, name);
  };
  SessionOptions o;
  o.still_time_s = 0.0;
  expect_bad(o, "still_time_s");
  o = SessionOptions{};
  o.tolerance_rad = 0.0;
  expect_bad(o, "tolerance_rad");
  o = SessionOptions{};
  o.method = SessionMethod::multi_position;
  o.poses = 8;
  expect_bad(o, "poses");
  o = SessionOptions{};
  o.event_capacity = 4;
  expect_bad(o, "event_capacity");
  o = SessionOptions{};
  o.monitor.window_s = -1.0;
  expect_bad(o, "monitor");
  o = SessionOptions{};
  o.method = static_cast<SessionMethod>(7);
  expect_bad(o, "method");

  EXPECT_EQ(*parse_session_method("six-position"), SessionMethod::six_position);
  EXPECT_FALSE(parse_session_method("kalman").ok());
}

TEST(Session, FullQueueDropsTheOldestEvents) {
  const SimResult sim = make(sensor(), gram_schmidt_poses(7.0, 2.0), {}, 8);
  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  CalibrationSession all = session(o);
  const auto ev = feed(all, sim.recording);
  ASSERT_GT(ev.size(), 30u);
  EXPECT_EQ(all.dropped_events(), 0u);

  o.event_capacity = 16;
  CalibrationSession small = session(o);
  for (std::size_t i = 0; i < sim.recording.size(); ++i) small.push(sim.recording.sample(i));
  EXPECT_EQ(small.pending(), 16u);
  EXPECT_EQ(small.dropped_events(), ev.size() - 16);
  const auto last = small.drain();
  ASSERT_EQ(last.size(), 16u);
  for (std::size_t k = 0; k < 16; ++k) {
    const SessionEvent& want = ev[ev.size() - 16 + k];
    EXPECT_EQ(last[k].kind, want.kind);
    EXPECT_EQ(last[k].t_s, want.t_s);
    EXPECT_STREQ(last[k].message, want.message);
  }
  EXPECT_EQ(small.pending(), 0u);
}

// ------------------------------------------------------------------ manual control

TEST(SessionManual, CaptureNowRedoAndCancel) {
  const SimSensor s = sensor();
  // +x 3 s (captured by hand after 2 s still), +x again, +y 7 s, +z 7 s.
  const std::vector<SimPose> poses = {{pose_axis_up(0, 1), 3.0, 2.0},
                                      {pose_axis_up(1, 1), 7.0, 2.0},
                                      {pose_axis_up(2, 1), 7.0, 2.0},
                                      {pose_axis_up(0, 1), 7.0, 2.0}};
  const SimResult sim = make(s, poses, {}, 17);
  const Recording& rec = sim.recording;
  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  CalibrationSession ses = session(o);

  // Before the sensor is still: not_still.
  feed(ses, rec, 0, 20);
  Status st = ses.capture_now();
  EXPECT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::degenerate);
  auto ev = ses.drain();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].reason, SessionRejectReason::not_still);

  // 2.5 s into +x (1.5 s of window-still samples): capture by hand.
  const std::size_t x_begin = still_of(sim, 0).begin;
  feed(ses, rec, 20, x_begin + 250);
  EXPECT_EQ(ses.state(), SessionState::capturing);
  ASSERT_TRUE(ses.capture_now().ok());
  ev = ses.drain();
  auto cap = of_kind(ev, SessionEventKind::captured);
  ASSERT_EQ(cap.size(), 1u);
  EXPECT_EQ(cap[0]->pose, 0);
  EXPECT_NE(std::strstr(cap[0]->message, "(manual)"), nullptr) << cap[0]->message;
  EXPECT_TRUE(ses.captures()[0].manual);
  EXPECT_LT(ses.captures()[0].t_end_s - ses.captures()[0].t_begin_s, 2.0);
  EXPECT_GT(ses.captures()[0].raw.count, 100u);
  // Again in the same pose: already captured.
  st = ses.capture_now();
  EXPECT_FALSE(st.ok());
  EXPECT_HAS(st.error().message, "pose already captured: +X up") << st.error().message;
  // redo of a pose not captured.
  EXPECT_EQ(ses.redo(2).error().code, ErrorCode::out_of_range);
  EXPECT_EQ(ses.redo(3).error().code, ErrorCode::out_of_range);

  // The rest: +y and +z captured automatically; done; the trailing +x is ignored.
  const std::size_t z_end = still_of(sim, 2).end;
  ev = feed(ses, rec, x_begin + 250, z_end);
  ASSERT_EQ(ses.state(), SessionState::done) << dump(ev);
  const Mat3 S_done = ses.result()->calibration.S;

  // redo(0) reopens; the last +x pose is captured again, automatically.
  ASSERT_TRUE(ses.redo(0).ok());
  EXPECT_EQ(ses.state(), SessionState::waiting);
  EXPECT_EQ(ses.result(), nullptr);
  EXPECT_FALSE(ses.is_captured(0));
  EXPECT_EQ(ses.wanted_pose(), CanonicalPose::pos_x);
  ev = feed(ses, rec, z_end, rec.size());
  ASSERT_EQ(ses.state(), SessionState::done) << dump(ev);
  EXPECT_FALSE(ses.captures()[0].manual);
  expect_capture_in(ses.captures()[0], sim, 3, 5.0);
  // The longer +x pose mean changes the result within the noise only.
  EXPECT_EIGEN_NEAR(ses.result()->calibration.S, S_done, 2e-3);

  // cancel: state cancelled, everything else refused.
  ses.cancel();
  EXPECT_EQ(ses.state(), SessionState::cancelled);
  ev = ses.drain();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].state, SessionState::cancelled);
  EXPECT_EQ(ses.push(rec.sample(0)), SessionState::cancelled);
  EXPECT_EQ(ses.capture_now().error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(ses.redo(0).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(ses.pending(), 0u);
}

TEST(SessionManual, MethodErrorFailsTheSessionAndRedoReopensIt) {
  const SimSensor s = sensor();
  // +x, +y, then +z tilted 35 deg (captured by hand: no tolerance check, but
  // calibrate_gram_schmidt refuses a pose 30 deg or more off its axis), then +z.
  const std::vector<SimPose> poses = {{pose_axis_up(0, 1), 7.0, 2.0},
                                      {pose_axis_up(1, 1), 7.0, 2.0},
                                      {tilted(2, 1, 35.0), 4.0, 2.0},
                                      {pose_axis_up(2, 1), 7.0, 2.0}};
  const SimResult sim = make(s, poses, {}, 23);
  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  CalibrationSession ses = session(o);
  const std::size_t tilt_end = still_of(sim, 2).end;
  auto ev = feed(ses, sim.recording, 0, tilt_end);
  EXPECT_EQ(of_kind(ev, SessionEventKind::captured).size(), 2u);
  const auto rej = of_kind(ev, SessionEventKind::rejected);
  ASSERT_EQ(rej.size(), 1u);
  EXPECT_EQ(rej[0]->reason, SessionRejectReason::too_far);
  ASSERT_TRUE(ses.capture_now().ok());
  EXPECT_EQ(ses.state(), SessionState::failed);
  EXPECT_EQ(ses.error().code, ErrorCode::degenerate);
  ev = ses.drain();
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.back().kind, SessionEventKind::failed);
  EXPECT_NE(std::strstr(ev.back().message, "calibration failed: "), nullptr);
  EXPECT_EQ(ses.result(), nullptr);
  // Samples are ignored while failed; redo(2) reopens and the true +z completes it.
  ASSERT_TRUE(ses.redo(2).ok());
  EXPECT_EQ(ses.error().code, ErrorCode::ok);
  ev = feed(ses, sim.recording, tilt_end, sim.recording.size());
  ASSERT_EQ(ses.state(), SessionState::done) << dump(ev);
  expect_capture_in(ses.captures()[2], sim, 3, 5.0);
}

TEST(SessionManual, MultiPositionRedoRenumbers) {
  const SimResult sim = make(sensor(), random_poses(3, 5, 7.0, 2.0), {}, 31);
  SessionOptions o;
  o.method = SessionMethod::multi_position;
  o.poses = 9;
  CalibrationSession ses = session(o);
  feed(ses, sim.recording);
  ASSERT_EQ(ses.captured_count(), 3);
  const Vec3 up2 = ses.captures()[2].up;
  ASSERT_TRUE(ses.redo(1).ok());
  EXPECT_EQ(ses.captured_count(), 2);
  ASSERT_EQ(ses.captures().size(), 2u);
  EXPECT_EQ(ses.captures()[1].pose, 1);
  EXPECT_EIGEN_NEAR(ses.captures()[1].up, up2, 0.0);
  EXPECT_EQ(ses.missing_description(),
            "7 more directions (at least 30 deg from the captured ones)");
  EXPECT_EQ(ses.redo(2).error().code, ErrorCode::out_of_range);
}

// ------------------------------------------------------------------ allocation

TEST(SessionManual, RestartCaptureAbandonsTheCaptureAndCapturesThePoseAgain) {
  const SimSensor s = sensor();
  // +x 11 s, +y 7 s, +z 7 s: the +x capture is interrupted 2 s in (samples lost),
  // then captured again from the rest of the still +x pose without moving.
  const std::vector<SimPose> poses = {{pose_axis_up(0, 1), 11.0, 2.0},
                                      {pose_axis_up(1, 1), 7.0, 2.0},
                                      {pose_axis_up(2, 1), 7.0, 2.0}};
  const SimResult sim = make(s, poses, {}, 23);
  const Recording& rec = sim.recording;
  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  CalibrationSession ses = session(o);

  // Not capturing yet (moving to +x): nothing to abandon, no event.
  feed(ses, rec, 0, 20);
  EXPECT_FALSE(ses.restart_capture("12 samples lost"));
  EXPECT_EQ(ses.pending(), 0u);

  const SimInterval& x = still_of(sim, 0);
  auto ev = feed(ses, rec, 20, x.begin + 300);  // 3 s into +x: capturing for about 2 s
  ASSERT_EQ(ses.state(), SessionState::capturing) << dump(ev);
  EXPECT_TRUE(ses.restart_capture("12 samples lost"));
  ev = ses.drain();
  auto rej = of_kind(ev, SessionEventKind::rejected);
  ASSERT_EQ(rej.size(), 1u) << dump(ev);
  EXPECT_EQ(rej[0]->reason, SessionRejectReason::interrupted);
  EXPECT_STREQ(to_string(rej[0]->reason), "capture interrupted");
  EXPECT_EQ(rej[0]->pose, 0);
  EXPECT_HAS(std::string(rej[0]->message), "capture interrupted: +X up after ");
  EXPECT_HAS(std::string(rej[0]->message), "(12 samples lost)");
  EXPECT_EQ(ses.state(), SessionState::waiting);
  EXPECT_FALSE(ses.is_captured(0));
  // The monitor's window starts again: the next feedback is not still yet.
  const std::size_t resume = x.begin + 310;  // 10 samples are lost
  ses.push(rec.sample(resume));
  EXPECT_FALSE(ses.feedback().window_full);

  // The rest of +x: captured again (5 s from the samples after the gap only), then +y, +z.
  ev = feed(ses, rec, resume + 1, rec.size());
  ASSERT_EQ(ses.state(), SessionState::done) << dump(ev);
  EXPECT_TRUE(of_kind(ev, SessionEventKind::rejected).empty()) << dump(ev);
  const SessionCapture& c = ses.captures()[0];
  EXPECT_GT(c.t_begin_s, rec.t_s[resume]);
  EXPECT_LE(c.t_end_s, rec.t_s[x.end - 1]);
  EXPECT_NEAR(c.t_end_s - c.t_begin_s, 5.0, 0.5 / kRate);
  // The calibration from the restarted capture matches the truth as the others do.
  EXPECT_EIGEN_NEAR(ses.result()->calibration.S, s.accel.S, 2e-2);

  // After done: no effect.
  EXPECT_FALSE(ses.restart_capture("link lost"));
  EXPECT_EQ(ses.state(), SessionState::done);
  EXPECT_EQ(ses.pending(), 0u);
}

TEST(SessionAlloc, PushAllocatesNothingUntilTheLastCapture) {
  const SimSensor s = sensor();
  // -y (wrong pose), +x jolted 2.5 s in, +x captured, then +Y up until 4 s.
  const std::vector<SimPose> poses = {{pose_axis_up(1, -1), 6.0, 2.0},
                                      {pose_axis_up(0, 1), 9.0, 2.0},
                                      {pose_axis_up(1, 1), 4.0, 2.0}};
  const SimResult sim = make(s, poses, {Jolt{1, 2.5}}, 41);
  std::vector<Sample> samples;
  samples.reserve(sim.recording.size());
  for (std::size_t i = 0; i < sim.recording.size(); ++i) samples.push_back(sim.recording.sample(i));
  SessionOptions o;
  o.method = SessionMethod::gram_schmidt;
  CalibrationSession ses = session(o);
  std::vector<SessionEvent> ev;
  ev.reserve(4096);
  std::size_t allocations = 0;
  {
    test::CountAllocations count;
    SessionEvent e;
    for (const Sample& smp : samples) {
      ses.push(smp);
      while (ses.poll(e)) ev.push_back(e);
    }
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0u);
  // The pushes did emit rejections, progress and a capture.
  const auto rej = of_kind(ev, SessionEventKind::rejected);
  ASSERT_EQ(rej.size(), 2u) << dump(ev);
  EXPECT_EQ(rej[0]->reason, SessionRejectReason::wrong_pose);
  EXPECT_EQ(rej[1]->reason, SessionRejectReason::moved_during_capture);
  EXPECT_EQ(of_kind(ev, SessionEventKind::captured).size(), 1u);
  EXPECT_GT(of_kind(ev, SessionEventKind::progress).size(), 10u);
  EXPECT_EQ(ses.state(), SessionState::capturing);
}

}  // namespace
}  // namespace imucal
