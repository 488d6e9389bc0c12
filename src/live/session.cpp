// The guided calibration session (include/imucal/session.hpp).
#include "imucal/session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

#include "core/numeric.hpp"
#include "core/raw_gravity.hpp"
#include "imucal/bias.hpp"

namespace imucal {
namespace {

constexpr CanonicalPose kGramSchmidtPoses[3] = {CanonicalPose::pos_x, CanonicalPose::pos_y,
                                                CanonicalPose::pos_z};

bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

Error bad(const std::string& what) {
  return make_error(ErrorCode::invalid_argument, "calibration session: " + what);
}

std::string num(double v) { return detail::fmt_num(v, 6); }

}  // namespace

// ------------------------------------------------------------------ names

const char* to_string(SessionMethod method) noexcept {
  switch (method) {
    case SessionMethod::gram_schmidt: return "gram-schmidt";
    case SessionMethod::six_position: return "six-position";
    case SessionMethod::multi_position: return "multi-position";
    case SessionMethod::ferraris: return "ferraris";
  }
  return "?";
}

Result<SessionMethod> parse_session_method(const std::string& name) {
  for (SessionMethod m : {SessionMethod::gram_schmidt, SessionMethod::six_position,
                          SessionMethod::multi_position, SessionMethod::ferraris})
    if (name == to_string(m)) return m;
  return make_error(ErrorCode::invalid_argument,
                    "unknown session method '" + name +
                        "' (known: gram-schmidt, six-position, multi-position, ferraris)");
}

const char* to_string(SessionState state) noexcept {
  switch (state) {
    case SessionState::waiting: return "waiting";
    case SessionState::capturing: return "capturing";
    case SessionState::done: return "done";
    case SessionState::failed: return "failed";
    case SessionState::cancelled: return "cancelled";
  }
  return "?";
}

const char* to_string(SessionEventKind kind) noexcept {
  switch (kind) {
    case SessionEventKind::state_changed: return "state";
    case SessionEventKind::pose_wanted: return "wanted";
    case SessionEventKind::progress: return "progress";
    case SessionEventKind::captured: return "captured";
    case SessionEventKind::rejected: return "rejected";
    case SessionEventKind::done: return "done";
    case SessionEventKind::failed: return "failed";
  }
  return "?";
}

const char* to_string(SessionRejectReason reason) noexcept {
  switch (reason) {
    case SessionRejectReason::none: return "none";
    case SessionRejectReason::moved_during_capture: return "moved during capture";
    case SessionRejectReason::wrong_pose: return "wrong pose";
    case SessionRejectReason::already_captured: return "pose already captured";
    case SessionRejectReason::too_far: return "too far from the required direction";
    case SessionRejectReason::not_still: return "not still";
    case SessionRejectReason::bad_turn: return "turn rejected";
    case SessionRejectReason::interrupted: return "capture interrupted";
  }
  return "?";
}

// ------------------------------------------------------------------ options

SessionOptions& SessionOptions::set_units(double accel_units_per_g, double gyro_units_per_dps) {
  monitor.set_units(accel_units_per_g, gyro_units_per_dps);
  gram_schmidt.input_gravity = accel_units_per_g;
  six_position.input_gravity = accel_units_per_g;
  multi_position.input_gravity = accel_units_per_g;
  ferraris.accel.input_gravity = accel_units_per_g;
  ferraris.nominal_gyro_sensitivity = gyro_units_per_dps * kDegPerRad;  // raw units per rad/s
  return *this;
}

SessionOptions& SessionOptions::set_gravity(double g) {
  gram_schmidt.gravity = g;
  six_position.gravity = g;
  multi_position.gravity = g;
  ferraris.accel.gravity = g;
  return *this;
}

// ------------------------------------------------------------------ creation

Result<CalibrationSession> CalibrationSession::create(const SessionOptions& o) {
  const int m = static_cast<int>(o.method);
  if (m < 0 || m > 3) return bad("method = " + std::to_string(m) + " is not a SessionMethod");
  if (!(std::isfinite(o.still_time_s) && o.still_time_s > 0.0))
    return bad("still_time_s = " + num(o.still_time_s) + " must be finite and > 0");
  if (!(o.tolerance_rad > 0.0 && o.tolerance_rad <= 45.0 * kRadPerDeg))
    return bad("tolerance_rad = " + num(o.tolerance_rad) + " must be in (0, 45 deg]");
  if (!(o.min_separation_rad > 0.0 && o.min_separation_rad <= 90.0 * kRadPerDeg))
    return bad("min_separation_rad = " + num(o.min_separation_rad) + " must be in (0, 90 deg]");
  if (o.method == SessionMethod::multi_position &&
      (o.poses < kMultiPositionMinPoses || o.poses > 1000))
    return bad("poses = " + std::to_string(o.poses) + " must be in [" +
               std::to_string(kMultiPositionMinPoses) + ", 1000]");
  if (!finite_nonneg(o.settle_s))
    return bad("settle_s = " + num(o.settle_s) + " must be finite and >= 0");
  if (!finite_nonneg(o.repeat_rejection_s))
    return bad("repeat_rejection_s = " + num(o.repeat_rejection_s) +
               " must be finite and >= 0 (0: once)");
  if (!(std::isfinite(o.max_drift_rad) && o.max_drift_rad > 0.0))
    return bad("max_drift_rad = " + num(o.max_drift_rad) + " must be finite and > 0");
  if (o.event_capacity < 16 || o.event_capacity > 1000000)
    return bad("event_capacity = " + std::to_string(o.event_capacity) +
               " must be in [16, 1000000]");
  PoseMonitorOptions mo = o.monitor;
  if (o.accel_zero) {
    if (!o.accel_zero->allFinite()) return bad("accel_zero is not finite");
    if (!mo.accel_calibration)
      mo.accel_calibration = TriadCalibration{Mat3::Identity(), *o.accel_zero};
  }
  auto mon = PoseMonitor::create(mo);
  if (!mon) return bad("monitor: " + mon.error().message);
  CalibrationSession s(o, std::move(mon).value());
  return s;
}

CalibrationSession::CalibrationSession(const SessionOptions& o, PoseMonitor m)
    : opt_(o), monitor_(std::move(m)) {
  switch (opt_.method) {
    case SessionMethod::gram_schmidt: required_ = 3; break;
    case SessionMethod::six_position: required_ = 6; break;
    case SessionMethod::multi_position: required_ = static_cast<int>(opt_.poses); break;
    case SessionMethod::ferraris: required_ = 9; break;
  }
  if (opt_.method == SessionMethod::multi_position) {
    captures_.reserve(opt_.poses);
  } else {
    captures_.resize(static_cast<std::size_t>(required_));
    for (int k = 0; k < required_; ++k) captures_[static_cast<std::size_t>(k)].pose = k;
  }
  queue_.resize(opt_.event_capacity);
  stillness_.min_accel_variance = std::numeric_limits<double>::infinity();
  stillness_.min_gyro_variance_accel_quiet = std::numeric_limits<double>::infinity();
  stillness_.accel_threshold = opt_.monitor.still.accel_variance;
  stillness_.gyro_threshold = opt_.monitor.still.gyro_variance;
  state_ = SessionState::waiting;
  SessionEvent e = make_event(SessionEventKind::state_changed);
  std::snprintf(e.message, sizeof e.message, "state: waiting (%s, %d poses)",
                to_string(opt_.method), required_);
  emit(e);
  announce();
}

// ------------------------------------------------------------------ helpers

bool CalibrationSession::is_captured(int k) const noexcept {
  if (k < 0) return false;
  if (opt_.method == SessionMethod::multi_position) return k < captured_n_;
  return k < required_ && captures_[static_cast<std::size_t>(k)].captured;
}

int CalibrationSession::wanted_index() const noexcept {
  if (opt_.method == SessionMethod::multi_position) return -1;
  for (int k = 0; k < required_; ++k)
    if (!captures_[static_cast<std::size_t>(k)].captured) return k;
  return -1;
}

std::optional<CanonicalPose> CalibrationSession::wanted_pose() const noexcept {
  const int k = wanted_index();
  if (k < 0) return std::nullopt;
  return pose_canonical(k);
}

CanonicalPose CalibrationSession::pose_canonical(int k) const noexcept {
  if (opt_.method == SessionMethod::gram_schmidt && k >= 0 && k < 3) return kGramSchmidtPoses[k];
  if (opt_.method == SessionMethod::ferraris && k >= 6 && k < 9)
    return static_cast<CanonicalPose>(2 * (k - 6));  // the axis up for its turn
  return static_cast<CanonicalPose>(k);
}

void CalibrationSession::pose_name(int k, char* buf, std::size_t n) const noexcept {
  if (opt_.method == SessionMethod::multi_position)
    std::snprintf(buf, n, "pose %d", k + 1);
  else if (opt_.method == SessionMethod::ferraris && k >= 6)
    std::snprintf(buf, n, "turn about %s", axis_name(pose_canonical(k)));
  else
    std::snprintf(buf, n, "%s", to_string(pose_canonical(k)));
}

std::string CalibrationSession::missing_description() const {
  if (captured_n_ >= required_) return "";
  if (opt_.method == SessionMethod::multi_position) {
    const int left = required_ - captured_n_;
    return std::to_string(left) + (left == 1 ? " more direction" : " more directions") +
           " (at least " + detail::fmt_num(opt_.min_separation_rad * kDegPerRad, 4) +
           " deg from the captured ones)";
  }
  std::string out;
  for (int k = 0; k < required_; ++k) {
    if (captures_[static_cast<std::size_t>(k)].captured) continue;
    if (!out.empty()) out += ", ";
    char name[40];
    pose_name(k, name, sizeof name);
    out += name;
  }
  return out;
}

CalibrationSession::Verdict CalibrationSession::classify(const Vec3& up,
                                                         bool check_tolerance) const noexcept {
  Verdict v;
  v.actual = nearest_canonical_pose(up);
  v.has_actual = true;
  if (opt_.method == SessionMethod::multi_position) {
    double best = kPi;
    int best_k = -1;
    for (int k = 0; k < captured_n_; ++k) {
      const double a = detail::angle_between(up, captures_[static_cast<std::size_t>(k)].up);
      if (a < best) {
        best = a;
        best_k = k;
      }
    }
    v.angle_rad = best_k < 0 ? 0.0 : best;
    if (best_k >= 0 && best < opt_.min_separation_rad) {
      v.reason = SessionRejectReason::already_captured;
      v.pose = best_k;
    }
    return v;
  }
  v.angle_rad = detail::angle_between(up, canonical_up(v.actual));
  int idx = -1;
  if (opt_.method == SessionMethod::six_position || opt_.method == SessionMethod::ferraris) {
    idx = static_cast<int>(v.actual);
  } else {
    for (int k = 0; k < 3; ++k)
      if (kGramSchmidtPoses[k] == v.actual) idx = k;
  }
  v.pose = idx;
  // Beyond the tolerance of the nearest canonical pose the sensor is at no
  // axis pose at all: say so before anything else (a sensor held 31 deg from
  // a captured pose is not a repeat of it, nor in a wrong pose).
  if (check_tolerance && v.angle_rad > opt_.tolerance_rad)
    v.reason = SessionRejectReason::too_far;
  else if (idx < 0)
    v.reason = SessionRejectReason::wrong_pose;
  else if (captures_[static_cast<std::size_t>(idx)].captured)
    v.reason = SessionRejectReason::already_captured;
  else if (!opt_.any_order && idx != wanted_index())
    v.reason = SessionRejectReason::wrong_pose;
  return v;
}

SessionEvent CalibrationSession::make_event(SessionEventKind kind) const noexcept {
  SessionEvent e;
  e.kind = kind;
  e.t_s = t_now_;
  e.state = state_;
  e.captured_count = captured_n_;
  e.required_count = required_;
  e.up = {last_up_.x(), last_up_.y(), last_up_.z()};
  const double frac = capturing_ ? capture_frac_ : 0.0;
  e.progress_pct = 100.0 * frac;
  e.overall_pct = required_ > 0 ? 100.0 * (captured_n_ + frac) / required_ : 0.0;
  if (capturing_) {
    e.pose = capture_pose_;
    if (opt_.method != SessionMethod::multi_position) {
      e.has_wanted = true;
      e.wanted = pose_canonical(capture_pose_);
    }
  } else if (const int w = wanted_index(); w >= 0) {
    e.pose = w;
    e.has_wanted = true;
    e.wanted = pose_canonical(w);
  }
  return e;
}

void CalibrationSession::emit(const SessionEvent& e) noexcept {
  const std::size_t cap = queue_.size();
  if (queue_n_ == cap) {  // full: drop the oldest
    queue_head_ = queue_head_ + 1 == cap ? 0 : queue_head_ + 1;
    --queue_n_;
    ++dropped_;
  }
  std::size_t idx = queue_head_ + queue_n_;
  if (idx >= cap) idx -= cap;
  queue_[idx] = e;
  ++queue_n_;
}

bool CalibrationSession::poll(SessionEvent& out) noexcept {
  if (queue_n_ == 0) return false;
  out = queue_[queue_head_];
  queue_head_ = queue_head_ + 1 == queue_.size() ? 0 : queue_head_ + 1;
  --queue_n_;
  return true;
}

std::vector<SessionEvent> CalibrationSession::drain() {
  std::vector<SessionEvent> out;
  out.reserve(queue_n_);
  SessionEvent e;
  while (poll(e)) out.push_back(e);
  return out;
}

void CalibrationSession::set_state(SessionState s, const char* detail_text) noexcept {
  if (s == state_) return;
  state_ = s;
  SessionEvent e = make_event(SessionEventKind::state_changed);
  char name[32];
  if (s == SessionState::capturing && opt_.method == SessionMethod::ferraris &&
      capture_pose_ >= 6) {
    char turn[40];
    pose_name(capture_pose_, turn, sizeof turn);
    std::snprintf(e.message, sizeof e.message, "state: capturing the %s (turn, then hold still)",
                  turn);
  } else if (s == SessionState::capturing) {
    pose_name(capture_pose_, name, sizeof name);
    std::snprintf(e.message, sizeof e.message, "state: capturing %s (hold still %.1f s)", name,
                  opt_.still_time_s);
  } else if (s == SessionState::waiting && e.has_wanted) {
    std::snprintf(e.message, sizeof e.message, "state: waiting for %s%s%s", to_string(e.wanted),
                  detail_text ? "; " : "", detail_text ? detail_text : "");
  } else {
    std::snprintf(e.message, sizeof e.message, "state: %s%s%s", to_string(s),
                  detail_text ? "; " : "", detail_text ? detail_text : "");
  }
  emit(e);
}

void CalibrationSession::announce() noexcept {
  SessionEvent e = make_event(SessionEventKind::pose_wanted);
  if (opt_.method == SessionMethod::multi_position) {
    e.pose = captured_n_;
    std::snprintf(e.message, sizeof e.message,
                  "wanted: hold still in a new direction at least %.0f deg from the %d captured "
                  "(pose %d of %d)",
                  opt_.min_separation_rad * kDegPerRad, captured_n_, captured_n_ + 1, required_);
  } else if (e.has_wanted && opt_.method == SessionMethod::ferraris && e.pose >= 6) {
    const char* up = to_string(e.wanted);
    std::snprintf(e.message, sizeof e.message,
                  "wanted: hold %s still, then turn %.0f deg about %s (%s seen from above) and "
                  "hold still again (turn %d of 3; %d of %d captured)",
                  up, std::abs(opt_.ferraris.rotation_angle_rad) * kDegPerRad, axis_name(e.wanted),
                  opt_.ferraris.rotation_angle_rad > 0.0 ? "counter-clockwise" : "clockwise",
                  e.pose - 5, captured_n_, required_);
  } else if (e.has_wanted) {
    std::snprintf(e.message, sizeof e.message, "wanted: %s (pose %d of %d; %d captured)",
                  to_string(e.wanted), e.pose + 1, required_, captured_n_);
  } else {
    return;
  }
  emit(e);
}

void CalibrationSession::reject(const Verdict& v, const Vec3& /*up*/, bool force) noexcept {
  const int key = v.pose >= 0 ? v.pose : 100 + static_cast<int>(v.actual);
  if (!force && have_last_reject_ && last_reason_ == v.reason && last_reject_pose_ == key &&
      (opt_.repeat_rejection_s == 0.0 || t_now_ - last_reject_t_ < opt_.repeat_rejection_s))
    return;
  have_last_reject_ = true;
  last_reason_ = v.reason;
  last_reject_pose_ = key;
  last_reject_t_ = t_now_;

  SessionEvent e = make_event(SessionEventKind::rejected);
  e.reason = v.reason;
  e.has_actual = v.has_actual;
  e.actual = v.actual;
  e.angle_rad = v.angle_rad;
  const double deg = v.angle_rad * kDegPerRad;
  const char* wanted = e.has_wanted ? to_string(e.wanted) : "a missing pose";
  switch (v.reason) {
    case SessionRejectReason::wrong_pose:
      std::snprintf(e.message, sizeof e.message, "wrong pose: sensor is in %s, wanted %s",
                    to_string(v.actual), wanted);
      break;
    case SessionRejectReason::already_captured:
      e.pose = v.pose;
      if (opt_.method == SessionMethod::multi_position)
        std::snprintf(e.message, sizeof e.message,
                      "pose already captured: %.1f deg from captured pose %d (need >= %.0f deg)",
                      deg, v.pose + 1, opt_.min_separation_rad * kDegPerRad);
      else
        std::snprintf(e.message, sizeof e.message, "pose already captured: %s; wanted %s",
                      to_string(v.actual), wanted);
      break;
    case SessionRejectReason::too_far: {
      // Near a pose the session would capture: how far from it. Otherwise
      // (nearest pose captured, not one of the method's, or not the one
      // wanted): at no axis pose, naming the nearest.
      const bool capturable = v.pose >= 0 &&
                              !captures_[static_cast<std::size_t>(v.pose)].captured &&
                              (opt_.any_order || v.pose == wanted_index());
      if (capturable) {
        e.pose = v.pose;
        e.has_wanted = true;
        e.wanted = pose_canonical(v.pose);
        std::snprintf(e.message, sizeof e.message,
                      "too far from the required direction (%.1f deg): %s must be within %.1f deg",
                      deg, to_string(e.wanted), opt_.tolerance_rad * kDegPerRad);
      } else {
        std::snprintf(e.message, sizeof e.message,
                      "not at an axis pose: %.1f deg from %s (tolerance %.1f deg); wanted %s", deg,
                      to_string(v.actual), opt_.tolerance_rad * kDegPerRad, wanted);
      }
      break;
    }
    case SessionRejectReason::not_still:
      std::snprintf(e.message, sizeof e.message,
                    "not still: cannot capture now (hold the sensor still)");
      break;
    default: std::snprintf(e.message, sizeof e.message, "%s", to_string(v.reason)); break;
  }
  emit(e);
}

void CalibrationSession::reject_moved(const char* what, double angle_rad) noexcept {
  SessionEvent e = make_event(SessionEventKind::rejected);
  e.reason = SessionRejectReason::moved_during_capture;
  e.angle_rad = angle_rad;
  char name[32];
  pose_name(capture_pose_, name, sizeof name);
  std::snprintf(e.message, sizeof e.message,
                "moved during capture of %s after %.2f of %.2f s (%s): restart the pose", name,
                run_t1_ - run_t0_, opt_.still_time_s, what);
  emit(e);
  capturing_ = false;
  capture_frac_ = 0.0;
  have_last_reject_ = false;
  char why[48];
  std::snprintf(why, sizeof why, "restart %s", name);
  set_state(SessionState::waiting, why);
}

void CalibrationSession::emit_progress(double fraction) noexcept {
  const int step = std::min(10, static_cast<int>(std::floor(fraction * 10.0 + 1e-9)));
  if (step <= progress_step_) return;
  progress_step_ = step;
  SessionEvent e = make_event(SessionEventKind::progress);
  e.progress_pct = 10.0 * step;
  e.overall_pct = 100.0 * (captured_n_ + 0.1 * step) / required_;
  char name[32];
  pose_name(capture_pose_, name, sizeof name);
  std::snprintf(e.message, sizeof e.message, "capturing %s: %d %%", name, 10 * step);
  emit(e);
}

void CalibrationSession::start_run(const Vec3& up, const Vec3& raw, const Vec3* gyro) noexcept {
  run_active_ = true;
  run_.reset();
  run_.push(raw);
  run_gyro_.reset();
  if (gyro != nullptr) run_gyro_.push(*gyro);
  run_t0_ = run_t1_ = t_now_;
  run_up0_ = up;
}

// ------------------------------------------------------------------ the stream

SessionState CalibrationSession::push(const Sample& s) {
  const PoseFeedback& fb = monitor_.push(s);
  if (fb.last_rejected) return state_;
  t_now_ = fb.t_s;
  if (fb.window_full) {
    SessionStillness& k = stillness_;
    ++k.full_windows;
    if (fb.still && !fb.abnormal()) ++k.still_windows;
    k.min_accel_variance = std::min(k.min_accel_variance, fb.accel_variance);
    if (fb.has_gyro && fb.accel_variance <= k.accel_threshold) {
      k.min_gyro_variance_accel_quiet = std::min(k.min_gyro_variance_accel_quiet, fb.gyro_variance);
      if (fb.gyro_variance > k.gyro_threshold) ++k.gyro_only_moving;
    }
  }
  if (state_ == SessionState::done || state_ == SessionState::failed ||
      state_ == SessionState::cancelled)
    return state_;

  if (opt_.method == SessionMethod::ferraris) {
    if (!s.gyro) {
      error_ = make_error(ErrorCode::invalid_argument,
                          "the Ferraris session needs gyroscope samples; the sample at t = " +
                              num(s.t_s) + " s has none");
      capturing_ = false;
      set_state(SessionState::failed, nullptr);
      SessionEvent e = make_event(SessionEventKind::failed);
      std::snprintf(e.message, sizeof e.message, "failed: %s", error_.message.c_str());
      emit(e);
      return state_;
    }
    if (turns_phase()) return push_turn(s, fb);
  }

  const bool still = fb.still && !fb.abnormal() && fb.valid();
  if (!still) {
    if (capturing_) reject_moved(fb.abnormal() ? "jolt" : "motion", 0.0);
    run_active_ = false;
    awaiting_move_ = false;
    have_last_reject_ = false;
    return state_;
  }

  const Vec3 up = fb.up();
  last_up_ = up;
  if (run_active_) {
    const double drift = detail::angle_between(up, run_up0_);
    if (drift > opt_.max_drift_rad) {
      if (capturing_) reject_moved("drift", drift);
      run_active_ = false;
    }
  }
  if (run_active_) {
    run_.push(s.accel);
    if (s.gyro) run_gyro_.push(*s.gyro);
    run_t1_ = t_now_;
  } else {
    start_run(up, s.accel, s.gyro ? &*s.gyro : nullptr);
  }
  if (awaiting_move_) return state_;

  const Verdict v = classify(up, true);
  if (capturing_) {
    const bool same = v.reason == SessionRejectReason::none &&
                      (opt_.method == SessionMethod::multi_position || v.pose == capture_pose_);
    if (!same) {
      reject_moved("left the pose", detail::angle_between(up, run_up0_));
      start_run(up, s.accel, s.gyro ? &*s.gyro : nullptr);
      return state_;
    }
    capture_frac_ = std::min(1.0, (run_t1_ - run_t0_) / opt_.still_time_s);
    emit_progress(capture_frac_);
    if (run_t1_ - run_t0_ >= opt_.still_time_s * (1.0 - 1e-9)) {
      store_capture(capture_pose_, false);
    }
    return state_;
  }

  if (v.reason == SessionRejectReason::none) {
    capturing_ = true;
    capture_pose_ = opt_.method == SessionMethod::multi_position ? captured_n_ : v.pose;
    capture_frac_ = 0.0;
    progress_step_ = 0;
    have_last_reject_ = false;
    start_run(up, s.accel, s.gyro ? &*s.gyro : nullptr);
    set_state(SessionState::capturing, nullptr);
  } else if (fb.still_duration_s >= opt_.settle_s) {
    reject(v, up, false);
  }
  return state_;
}

SessionStillness CalibrationSession::stillness() const noexcept { return stillness_; }

std::string CalibrationSession::stillness_hint() const {
  const SessionStillness& k = stillness_;
  if (k.full_windows == 0 || k.still_windows > 0) return "";
  if (k.gyro_only_moving > 0)
    return "the gyroscope never looked still: while the accelerometer was quiet its window "
           "variance was at least " +
           detail::fmt_num(k.min_gyro_variance_accel_quiet, 4) + " input units^2 (threshold " +
           detail::fmt_num(k.gyro_threshold, 4) +
           "); are the gyroscope readings raw counts? give the gyroscope units per deg/s (131 "
           "for counts of a +-250 dps part)";
  return "the accelerometer never looked still: its smallest window variance was " +
         detail::fmt_num(k.min_accel_variance, 4) + " input units^2 (threshold " +
         detail::fmt_num(k.accel_threshold, 4) +
         "); are the readings raw counts? give the gravity in the input's units (e.g. 16384 "
         "for counts of a +-2 g part)";
}

// ------------------------------------------------------------------ ferraris turns

bool CalibrationSession::turns_phase() const noexcept {
  if (opt_.method != SessionMethod::ferraris) return false;
  for (std::size_t k = 0; k < kSixPositionPoses; ++k)
    if (!captures_[k].captured) return false;
  return captured_n_ < required_;
}

int CalibrationSession::wanted_turn_axis() const noexcept {
  for (int j = 0; j < 3; ++j)
    if (!captures_[static_cast<std::size_t>(6 + j)].captured) return j;
  return -1;
}

void CalibrationSession::reset_turn() noexcept {
  turn_state_ = TurnState::idle;
  turn_axis_ = -1;
  turn_cur_ = FerrarisTurn{};
  turn_prev_ = FerrarisTurn{};
  turn_pause_t0_ = -1.0;
  turn_saturated_ = false;
  have_last_sample_ = false;
}

void CalibrationSession::reject_turn(const char* message) noexcept {
  SessionEvent e = make_event(SessionEventKind::rejected);
  e.reason = SessionRejectReason::bad_turn;
  e.pose = 6 + turn_axis_;
  e.has_wanted = true;
  e.wanted = pose_canonical(6 + turn_axis_);
  std::snprintf(e.message, sizeof e.message, "%s", message);
  emit(e);
  capturing_ = false;
  capture_frac_ = 0.0;
  reset_turn();
  awaiting_move_ = true;  // no other rejection until the sensor moves
  set_state(SessionState::waiting, "turn again");
}

SessionState CalibrationSession::push_turn(const Sample& s, const PoseFeedback& fb) {
  const double dt = have_last_sample_ ? s.t_s - last_sample_t_ : 0.0;
  have_last_sample_ = true;
  last_sample_t_ = s.t_s;
  const bool still = fb.still && !fb.abnormal() && fb.valid();
  const FerrarisOptions& fo = opt_.ferraris;
  const double tol = opt_.tolerance_rad;
  auto add = [&](FerrarisTurn& t) {
    t.gyro_integral += *s.gyro * dt;
    t.accel_integral += s.accel * dt;
    t.duration_s += dt;
    t.sum_dt2 += dt * dt;
  };

  if (turn_state_ == TurnState::idle) {
    if (!still) {
      have_last_reject_ = false;
      awaiting_move_ = false;
      return state_;
    }
    const Vec3 up = fb.up();
    last_up_ = up;
    const CanonicalPose p = nearest_canonical_pose(up);
    const double ang = detail::angle_between(up, canonical_up(p));
    const int pi = static_cast<int>(p);
    const int axis = pi / 2;
    const bool axis_up = pi % 2 == 0;
    const bool open = axis_up && !captures_[static_cast<std::size_t>(6 + axis)].captured &&
                      (opt_.any_order || axis == wanted_turn_axis());
    if (ang <= tol && open) {
      turn_state_ = TurnState::armed;
      turn_axis_ = axis;
      turn_cur_ = FerrarisTurn{};
      turn_prev_ = FerrarisTurn{};
      turn_chunk_t0_ = s.t_s;
      turn_saturated_ = false;
      turn_pause_t0_ = -1.0;
      // The bias: every gyroscope sample of the six still poses alike.
      Vec3 sum = Vec3::Zero();
      double n = 0.0;
      for (std::size_t k = 0; k < kSixPositionPoses; ++k) {
        sum += static_cast<double>(captures_[k].gyro.count) * captures_[k].gyro.mean;
        n += static_cast<double>(captures_[k].gyro.count);
      }
      turn_bias_ = n > 0.0 ? Vec3(sum / n) : Vec3::Zero();
      SessionEvent e = make_event(SessionEventKind::pose_wanted);
      e.pose = 6 + axis;
      e.has_wanted = true;
      e.wanted = p;
      std::snprintf(e.message, sizeof e.message, "ready: turn %.0f deg about %s now",
                    fo.rotation_angle_rad * kDegPerRad, axis_name(p));
      emit(e);
      return state_;
    }
    if (!awaiting_move_ && fb.still_duration_s >= opt_.settle_s) {
      Verdict v;
      v.has_actual = true;
      v.actual = p;
      v.angle_rad = ang;
      if (ang > tol) {
        v.reason = SessionRejectReason::too_far;
      } else if (axis_up && captures_[static_cast<std::size_t>(6 + axis)].captured) {
        v.reason = SessionRejectReason::already_captured;
        v.pose = 6 + axis;
      } else {
        v.reason = SessionRejectReason::wrong_pose;
      }
      reject(v, up, false);
    }
    return state_;
  }

  if (turn_state_ == TurnState::armed) {
    add(turn_cur_);
    if (still) {
      last_up_ = fb.up();
      if (s.t_s - turn_chunk_t0_ >= 2.0) {  // keep the last 2 to 4 s before the motion
        turn_prev_ = turn_cur_;
        turn_cur_ = FerrarisTurn{};
        turn_chunk_t0_ = s.t_s;
      }
      return state_;
    }
    turn_state_ = TurnState::turning;
    turn_t0_ = s.t_s;
    capturing_ = true;
    capture_pose_ = 6 + turn_axis_;
    capture_frac_ = 0.0;
    progress_step_ = 0;
    have_last_reject_ = false;
    set_state(SessionState::capturing, nullptr);
    return state_;
  }

  // turning
  add(turn_cur_);
  if (fb.saturated > 0) turn_saturated_ = true;
  const int j = turn_axis_;
  FerrarisTurn total = turn_prev_;
  total.gyro_integral += turn_cur_.gyro_integral;
  total.accel_integral += turn_cur_.accel_integral;
  total.duration_s += turn_cur_.duration_s;
  total.sum_dt2 += turn_cur_.sum_dt2;
  const Vec3 w = total.gyro_integral - turn_bias_ * total.duration_s;
  const double expected_deg = fo.rotation_angle_rad * kDegPerRad;
  const bool nominal = fo.nominal_gyro_sensitivity > 0.0;
  const double angle_deg = nominal ? w(j) / fo.nominal_gyro_sensitivity * kDegPerRad : 0.0;
  if (nominal) {
    capture_frac_ = std::min(1.0, std::max(0.0, angle_deg / expected_deg));
    emit_progress(capture_frac_);
  }
  if (!still) {
    turn_pause_t0_ = -1.0;
    return state_;
  }
  const Vec3 up = fb.up();
  last_up_ = up;
  char name[40];
  pose_name(6 + j, name, sizeof name);
  char msg[kSessionMessageSize];
  const CanonicalPose up_pose = pose_canonical(6 + j);
  if (detail::angle_between(up, canonical_up(up_pose)) > tol) {
    std::snprintf(msg, sizeof msg,
                  "the %s ended in %s, not %s: keep %s up and turn flat on the table, about the "
                  "vertical",
                  name, to_string(nearest_canonical_pose(up)), to_string(up_pose),
                  to_string(up_pose));
    reject_turn(msg);
    return state_;
  }
  const double off_deg =
      std::atan2(w.cwiseAbs().cross(Vec3::Unit(j)).norm(), std::abs(w(j))) * kDegPerRad;
  const bool reversed = (w(j) > 0.0) != (fo.rotation_angle_rad > 0.0);
  const bool short_turn = nominal && !reversed &&
                          std::abs(angle_deg) < std::abs(expected_deg) * (1.0 - fo.angle_tolerance);
  if (short_turn && !turn_saturated_ && off_deg <= fo.max_off_axis_deg) {
    // A pause in a turn made in parts: wait for it to go on.
    if (turn_pause_t0_ < 0.0) {
      turn_pause_t0_ = s.t_s;
      SessionEvent e = make_event(SessionEventKind::progress);
      std::snprintf(e.message, sizeof e.message, "%s: paused at %.0f of %.0f deg; keep turning",
                    name, angle_deg, expected_deg);
      emit(e);
    }
    if (s.t_s - turn_pause_t0_ < std::max(opt_.repeat_rejection_s, opt_.settle_s)) return state_;
  }
  if (turn_saturated_) {
    std::snprintf(msg, sizeof msg,
                  "the %s saturated the gyroscope: the angle is lost; turn more slowly", name);
    reject_turn(msg);
    return state_;
  }
  if (off_deg > fo.max_off_axis_deg) {
    int dom = 0;
    w.cwiseAbs().maxCoeff(&dom);
    std::snprintf(msg, sizeof msg,
                  "the %s turned about %c, %.1f deg off the %c axis: keep %s up and turn flat on "
                  "the table",
                  name, "xyz"[dom], off_deg, "xyz"[j], to_string(up_pose));
    reject_turn(msg);
    return state_;
  }
  if (reversed && !fo.allow_reversed_rotation) {
    if (nominal)
      std::snprintf(msg, sizeof msg,
                    "the %s went the other way (%.1f deg): turn %s seen from above", name,
                    angle_deg, expected_deg > 0.0 ? "counter-clockwise" : "clockwise");
    else
      std::snprintf(msg, sizeof msg, "the %s went the other way: turn %s seen from above", name,
                    expected_deg > 0.0 ? "counter-clockwise" : "clockwise");
    reject_turn(msg);
    return state_;
  }
  if (nominal &&
      std::abs(std::abs(angle_deg) / std::abs(expected_deg) - 1.0) > fo.angle_tolerance) {
    const double diff = std::abs(angle_deg) - std::abs(expected_deg);
    std::snprintf(msg, sizeof msg, "the %s measured %.1f deg, %.1f deg %s %.0f deg: turn again",
                  name, angle_deg, std::abs(diff), diff < 0.0 ? "short of" : "more than",
                  std::abs(expected_deg));
    reject_turn(msg);
    return state_;
  }
  // Captured.
  SessionCapture c;
  c.captured = true;
  c.pose = 6 + j;
  c.up = up;
  c.t_begin_s = turn_t0_;
  c.t_end_s = s.t_s;
  c.turn = total;
  captures_[static_cast<std::size_t>(6 + j)] = c;
  ++captured_n_;
  capturing_ = false;
  capture_frac_ = 0.0;
  have_last_reject_ = false;
  awaiting_move_ = true;
  SessionEvent e = make_event(SessionEventKind::captured);
  e.pose = 6 + j;
  e.has_wanted = true;
  e.wanted = up_pose;
  e.progress_pct = 100.0;
  e.angle_rad = off_deg * kRadPerDeg;
  if (nominal)
    std::snprintf(e.message, sizeof e.message,
                  "captured the %s: %.1f deg in %.2f s, %.1f deg off the axis", name, angle_deg,
                  s.t_s - turn_t0_, off_deg);
  else
    std::snprintf(e.message, sizeof e.message, "captured the %s: %.2f s, %.1f deg off the axis",
                  name, s.t_s - turn_t0_, off_deg);
  emit(e);
  reset_turn();
  if (captured_n_ >= required_) {
    finish();
  } else {
    set_state(SessionState::waiting, nullptr);
    announce();
  }
  return state_;
}

// ------------------------------------------------------------------ captures

void CalibrationSession::store_capture(int pose, bool manual) {
  SessionCapture c;
  c.captured = true;
  c.pose = pose;
  c.raw = run_.stats();
  c.has_gyro = run_gyro_.count() > 0;
  if (c.has_gyro) c.gyro = run_gyro_.stats();
  c.up = last_up_;
  c.t_begin_s = run_t0_;
  c.t_end_s = run_t1_;
  c.manual = manual;
  double angle = 0.0;
  if (opt_.method == SessionMethod::multi_position) {
    const Verdict v = classify(c.up, false);
    angle = v.angle_rad;
    c.pose = captured_n_;
    captures_.push_back(c);  // capacity reserved by create()
  } else {
    angle = detail::angle_between(c.up, canonical_up(pose_canonical(pose)));
    captures_[static_cast<std::size_t>(pose)] = c;
  }
  ++captured_n_;
  capturing_ = false;
  capture_frac_ = 0.0;
  awaiting_move_ = true;
  have_last_reject_ = false;

  SessionEvent e = make_event(SessionEventKind::captured);
  e.pose = c.pose;
  e.angle_rad = angle;
  e.has_actual = true;
  e.actual = nearest_canonical_pose(c.up);
  e.progress_pct = 100.0;
  char name[32];
  pose_name(c.pose, name, sizeof name);
  if (opt_.method == SessionMethod::multi_position) {
    e.has_wanted = false;
    std::snprintf(e.message, sizeof e.message,
                  "captured %s of %d%s: %.2f s, %zu samples, up (%.3f, %.3f, %.3f), %.1f deg from "
                  "the nearest captured",
                  name, required_, manual ? " (manual)" : "", c.t_end_s - c.t_begin_s, c.raw.count,
                  c.up.x(), c.up.y(), c.up.z(), angle * kDegPerRad);
  } else {
    e.has_wanted = true;
    e.wanted = pose_canonical(c.pose);
    std::snprintf(e.message, sizeof e.message,
                  "captured %s (pose %d of %d)%s: %.2f s, %zu samples, %.2f deg from the axis",
                  name, c.pose + 1, required_, manual ? " (manual)" : "", c.t_end_s - c.t_begin_s,
                  c.raw.count, angle * kDegPerRad);
  }
  emit(e);

  if (captured_n_ >= required_) {
    finish();
  } else {
    set_state(SessionState::waiting, nullptr);
    announce();
  }
}

// ------------------------------------------------------------------ finish

namespace {

/// The fields every method's result gives the session's result.
template <class MethodResult>
void take_result(SessionResult& r, const MethodResult& m, double gravity) {
  r.calibration = m.calibration;
  r.gravity = gravity;
  r.quality = m.quality;
  r.warnings = m.warnings;
}

}  // namespace

Status CalibrationSession::finish_gram_schmidt(SessionResult& r) const {
  const GramSchmidtOptions& go = opt_.gram_schmidt;
  const std::array<BlockStats, 3> st{captures_[0].raw, captures_[1].raw, captures_[2].raw};
  BiasEstimate bias;
  if (opt_.gram_schmidt_bias) {
    bias.bias = *opt_.gram_schmidt_bias;
  } else {
    auto b = bias_three_pose(st);
    if (!b) return b.error();
    bias = *b;
  }
  // From the poses' statistics: the calibration the means give, with the
  // uncertainty propagated from their u_A (the 3-pose rule's bias recomputed
  // inside the propagation; a given bias counts as exact).
  auto g = opt_.gram_schmidt_bias ? calibrate_gram_schmidt(st, bias, go)
                                  : calibrate_gram_schmidt(st, go);
  if (!g) return g.error();
  r.calibration = g->calibration;
  r.gravity = go.gravity;
  std::vector<Vec3> means;
  for (const SessionCapture& c : captures_) means.push_back(c.raw.mean);
  const double raw_target = detail::raw_gravity(go);
  r.quality = compute_quality(means, r.calibration, go.gravity, raw_target);
  r.warnings = r.quality.warnings;
  r.gram_schmidt = std::move(g).value();
  r.gram_schmidt_bias = bias;
  return {};
}

Status CalibrationSession::finish_six_position(SessionResult& r) const {
  std::array<BlockStats, kSixPositionPoses> st;
  for (std::size_t j = 0; j < kSixPositionPoses; ++j) st[j] = captures_[j].raw;
  auto sp = calibrate_six_position(st, opt_.six_position);
  if (!sp) return sp.error();
  take_result(r, *sp, opt_.six_position.gravity);
  r.six_position = std::move(sp).value();
  return {};
}

Status CalibrationSession::finish_ferraris(SessionResult& r) const {
  std::array<BlockStats, kSixPositionPoses> acc, gyr;
  std::array<FerrarisTurn, 3> turns;
  for (std::size_t j = 0; j < kSixPositionPoses; ++j) {
    acc[j] = captures_[j].raw;
    gyr[j] = captures_[j].gyro;
  }
  for (std::size_t j = 0; j < 3; ++j) {
    turns[j] = *captures_[6 + j].turn;
    turns[j].label =
        std::string("the turn about ") + to_string(pose_canonical(6 + static_cast<int>(j)));
  }
  auto fr = calibrate_ferraris(acc, gyr, turns, opt_.ferraris);
  if (!fr) return fr.error();
  take_result(r, fr->accel, opt_.ferraris.accel.gravity);
  r.warnings = fr->warnings;
  r.warnings.insert(r.warnings.end(), fr->accel.warnings.begin(), fr->accel.warnings.end());
  r.ferraris = std::move(fr).value();
  return {};
}

Status CalibrationSession::finish_multi_position(SessionResult& r) const {
  std::vector<BlockStats> st;
  st.reserve(captures_.size());
  for (const SessionCapture& c : captures_) st.push_back(c.raw);
  auto mp = calibrate_multi_position(st, opt_.multi_position);
  if (!mp) return mp.error();
  take_result(r, *mp, opt_.multi_position.gravity);
  r.multi_position = std::move(mp).value();
  return {};
}

void CalibrationSession::report_failed(const Error& err) {
  error_ = err;
  result_.reset();
  set_state(SessionState::failed, nullptr);
  SessionEvent e = make_event(SessionEventKind::failed);
  std::snprintf(e.message, sizeof e.message, "calibration failed: %s", err.message.c_str());
  emit(e);
}

void CalibrationSession::report_done(SessionResult r) {
  error_ = Error{ErrorCode::ok, ""};
  result_ = std::move(r);
  set_state(SessionState::done, nullptr);
  SessionEvent e = make_event(SessionEventKind::done);
  e.progress_pct = 100.0;
  e.overall_pct = 100.0;
  e.residual_rms = result_->quality.rms_after;
  e.residual_max = result_->quality.max_abs_after;
  std::snprintf(e.message, sizeof e.message,
                "done: %s calibration from %d poses, residual RMS %.3g (max %.3g)%s",
                to_string(opt_.method), required_, e.residual_rms, e.residual_max,
                result_->warnings.empty() ? "" : "; see the warnings");
  emit(e);
}

void CalibrationSession::finish() {
  SessionResult r;
  r.method = opt_.method;
  r.captures = captures_;
  Status st;
  switch (opt_.method) {
    case SessionMethod::gram_schmidt: st = finish_gram_schmidt(r); break;
    case SessionMethod::six_position: st = finish_six_position(r); break;
    case SessionMethod::ferraris: st = finish_ferraris(r); break;
    case SessionMethod::multi_position: st = finish_multi_position(r); break;
  }
  if (!st)
    report_failed(st.error());
  else
    report_done(std::move(r));
}

// ------------------------------------------------------------------ manual control

Status CalibrationSession::capture_now() {
  if (state_ == SessionState::done || state_ == SessionState::failed ||
      state_ == SessionState::cancelled)
    return make_error(ErrorCode::invalid_argument,
                      std::string("capture now: the session is ") + to_string(state_));
  if (turns_phase())
    return make_error(ErrorCode::invalid_argument,
                      "capture now: a turn is captured when the sensor is still again after it");
  const PoseFeedback& fb = monitor_.feedback();
  const bool still = fb.still && !fb.abnormal() && fb.valid() && run_active_ && run_.count() >= 2;
  if (!still) {
    Verdict v;
    v.reason = SessionRejectReason::not_still;
    v.has_actual = fb.valid();
    if (fb.valid()) v.actual = fb.nearest_pose();
    reject(v, last_up_, true);
    return make_error(ErrorCode::degenerate,
                      "capture now: the sensor is not still (at t = " + num(t_now_) + " s)");
  }
  const Verdict v = classify(last_up_, false);
  if (v.reason != SessionRejectReason::none) {
    reject(v, last_up_, true);
    return make_error(ErrorCode::degenerate,
                      std::string("capture now: ") +
                          queue_[(queue_head_ + queue_n_ - 1) % queue_.size()].message);
  }
  store_capture(opt_.method == SessionMethod::multi_position ? captured_n_ : v.pose, true);
  return Status::success();
}

Status CalibrationSession::redo(int k) {
  if (state_ == SessionState::cancelled)
    return make_error(ErrorCode::invalid_argument, "redo: the session is cancelled");
  if (!is_captured(k))
    return make_error(ErrorCode::out_of_range, "redo: pose " + std::to_string(k) +
                                                   " is not captured (" +
                                                   std::to_string(captured_n_) + " of " +
                                                   std::to_string(required_) + " captured)");
  if (opt_.method == SessionMethod::multi_position) {
    captures_.erase(captures_.begin() + k);
    for (std::size_t j = 0; j < captures_.size(); ++j) captures_[j].pose = static_cast<int>(j);
  } else {
    SessionCapture blank;
    blank.pose = k;
    captures_[static_cast<std::size_t>(k)] = blank;
  }
  --captured_n_;
  reset_turn();
  result_.reset();
  error_ = Error{ErrorCode::ok, ""};
  capturing_ = false;
  capture_frac_ = 0.0;
  run_active_ = false;
  awaiting_move_ = false;
  have_last_reject_ = false;
  char name[32];
  pose_name(k, name, sizeof name);
  char why[64];
  std::snprintf(why, sizeof why, "redo %s", name);
  if (state_ != SessionState::waiting) {
    set_state(SessionState::waiting, why);
  } else {
    SessionEvent e = make_event(SessionEventKind::state_changed);
    std::snprintf(e.message, sizeof e.message, "state: waiting; %s", why);
    emit(e);
  }
  announce();
  return Status::success();
}

bool CalibrationSession::restart_capture(const char* why) noexcept {
  monitor_.reset();
  if (state_ == SessionState::done || state_ == SessionState::failed ||
      state_ == SessionState::cancelled)
    return false;
  const bool was_capturing = capturing_;
  if (was_capturing) {
    SessionEvent e = make_event(SessionEventKind::rejected);
    e.reason = SessionRejectReason::interrupted;
    char name[40];
    pose_name(capture_pose_, name, sizeof name);
    const char* because = why != nullptr && why[0] != '\0' ? why : "restarted";
    if (turns_phase())
      std::snprintf(e.message, sizeof e.message,
                    "capture interrupted: the %s (%s): hold %s still and turn again", name, because,
                    to_string(pose_canonical(capture_pose_)));
    else
      std::snprintf(e.message, sizeof e.message,
                    "capture interrupted: %s after %.2f of %.2f s (%s): capturing it again once "
                    "still",
                    name, run_active_ ? run_t1_ - run_t0_ : 0.0, opt_.still_time_s, because);
    emit(e);
  }
  capturing_ = false;
  capture_frac_ = 0.0;
  progress_step_ = 0;
  run_active_ = false;
  awaiting_move_ = false;
  have_last_reject_ = false;
  if (turn_state_ != TurnState::idle) reset_turn();
  if (was_capturing) set_state(SessionState::waiting, "capture interrupted");
  return was_capturing;
}

void CalibrationSession::cancel() {
  if (state_ == SessionState::cancelled) return;
  capturing_ = false;
  capture_frac_ = 0.0;
  set_state(SessionState::cancelled, nullptr);
}

}  // namespace imucal
