// The C API of the guided calibration session: events through a poll call as plain structs.
#include <type_traits>

#include "capi_internal.hpp"
#include "imucal/session.hpp"

using namespace imucal_capi;

struct imucal_session {
  imucal::CalibrationSession s;
  std::string missing;  // imucal_session_status::missing
  std::string error;    // imucal_session_status::error
};

static_assert(sizeof(imucal_session_event::message) == imucal::kSessionMessageSize,
              "imucal_session_event::message must hold SessionEvent::message");

namespace imucal_capi {
// monitor_c.cpp
imucal_status monitor_options_from(const imucal_pose_monitor_options* user,
                                   imucal::PoseMonitorOptions& o, const char* fn);
void feedback_to(const imucal::PoseFeedback& f, imucal_pose_feedback* user);
}  // namespace imucal_capi

extern "C" {

void imucal_session_options_init(imucal_session_options* o) {
  if (!o) return;
  const imucal::SessionOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->method = static_cast<int>(d.method);
  o->still_time_s = d.still_time_s;
  o->tolerance_rad = d.tolerance_rad;
  o->min_separation_rad = d.min_separation_rad;
  o->poses = d.poses;
  o->any_order = d.any_order ? 1 : 0;
  o->settle_s = d.settle_s;
  o->repeat_rejection_s = d.repeat_rejection_s;
  o->max_drift_rad = d.max_drift_rad;
  o->event_capacity = d.event_capacity;
  o->monitor = nullptr;
  o->gravity = d.six_position.gravity;
  o->input_gravity = d.six_position.input_gravity.value_or(0.0);
  o->has_gram_schmidt_bias = 0;
}

void imucal_session_turn_options_init(imucal_session_turn_options* o) {
  if (!o) return;
  const imucal::FerrarisOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->rotation_angle_rad = d.rotation_angle_rad;
  o->gyro_units_per_dps = 0.0;
  o->gyro_output_unit = IMUCAL_GYRO_RAD_PER_S;
  o->allow_reversed_rotation = 0;
}

}  // extern "C"

namespace {

imucal_status create_session(const imucal_session_options* options,
                             const imucal_session_turn_options* turns, imucal_session** out,
                             const char* fn) {
  return guarded(fn, [&] {
    IMUCAL_REQUIRE(out, fn);
    imucal_session_options c;
    imucal_session_options_init(&c);
    IMUCAL_TRY(read_struct(options, c, fn, "options"));
    imucal_session_turn_options t;
    imucal_session_turn_options_init(&t);
    IMUCAL_TRY(read_struct(turns, t, fn, "turns"));
    if (c.method < 0 || c.method > 3)
      return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": options->method " +
                                                   std::to_string(c.method) +
                                                   " is not 0, 1, 2 or 3");
    const int gunit = enum_value(t.gyro_output_unit);
    if (gunit != IMUCAL_GYRO_RAD_PER_S && gunit != IMUCAL_GYRO_DEG_PER_S)
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": turns->gyro_output_unit " + std::to_string(gunit) +
                      " is not IMUCAL_GYRO_RAD_PER_S or IMUCAL_GYRO_DEG_PER_S");
    if (!(std::isfinite(t.gyro_units_per_dps) && t.gyro_units_per_dps >= 0.0))
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": turns->gyro_units_per_dps must be finite and >= 0");
    if (!(std::isfinite(c.gravity) && c.gravity > 0.0))
      return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": options->gravity " +
                                                   std::to_string(c.gravity) +
                                                   " is not finite and > 0");
    imucal::SessionOptions o;
    o.method = static_cast<imucal::SessionMethod>(c.method);
    o.still_time_s = c.still_time_s;
    o.tolerance_rad = c.tolerance_rad;
    o.min_separation_rad = c.min_separation_rad;
    o.poses = c.poses;
    o.any_order = c.any_order != 0;
    o.settle_s = c.settle_s;
    o.repeat_rejection_s = c.repeat_rejection_s;
    o.max_drift_rad = c.max_drift_rad;
    o.event_capacity = c.event_capacity;
    if (c.monitor) IMUCAL_TRY(monitor_options_from(c.monitor, o.monitor, fn));
    o.set_gravity(c.gravity);
    o.gram_schmidt.input_gravity = unset_if_zero(c.input_gravity);
    o.six_position.input_gravity = unset_if_zero(c.input_gravity);
    o.multi_position.input_gravity = unset_if_zero(c.input_gravity);
    if (c.has_gram_schmidt_bias) o.gram_schmidt_bias = vec_from(c.gram_schmidt_bias);
    o.ferraris.accel.input_gravity = unset_if_zero(c.input_gravity);
    o.ferraris.rotation_angle_rad = t.rotation_angle_rad;
    o.ferraris.nominal_gyro_sensitivity = t.gyro_units_per_dps * imucal::kDegPerRad;
    o.ferraris.gyro_output_unit = gunit == IMUCAL_GYRO_DEG_PER_S ? imucal::GyroUnit::deg_per_s
                                                                 : imucal::GyroUnit::rad_per_s;
    o.ferraris.allow_reversed_rotation = t.allow_reversed_rotation != 0;
    auto s = imucal::CalibrationSession::create(o);
    if (!s) return fail(fn, s.error());
    *out = new imucal_session{std::move(*s), {}, {}};
    return IMUCAL_OK;
  });
}

}  // namespace

extern "C" {

imucal_status imucal_session_create(const imucal_session_options* options, imucal_session** out) {
  return create_session(options, nullptr, out, __func__);
}

imucal_status imucal_session_create_with_turns(const imucal_session_options* options,
                                               const imucal_session_turn_options* turns,
                                               imucal_session** out) {
  return create_session(options, turns, out, __func__);
}

void imucal_session_destroy(imucal_session* s) { delete s; }

imucal_status imucal_session_push(imucal_session* session, double t_s, const double accel[3],
                                  const double gyro[3], int* state) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    IMUCAL_REQUIRE(accel, fn);
    imucal::Sample smp;
    smp.t_s = t_s;
    smp.accel = vec_from(accel);
    if (gyro) smp.gyro = vec_from(gyro);
    const imucal::SessionState st = session->s.push(smp);
    if (state) *state = static_cast<int>(st);
    if (session->s.feedback().last_rejected)
      return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": the sample at t_s " +
                                                   std::to_string(t_s) +
                                                   " has a non-finite value; ignored");
    return IMUCAL_OK;
  });
}

imucal_status imucal_session_poll(imucal_session* session, imucal_session_event* event,
                                  int* has_event) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    IMUCAL_REQUIRE(has_event, fn);
    IMUCAL_TRY(check_out(event, fn, "event"));
    imucal::SessionEvent e;
    if (!session->s.poll(e)) {
      *has_event = 0;
      return IMUCAL_OK;
    }
    imucal_session_event r{};
    r.kind = static_cast<int>(e.kind);
    r.t_s = e.t_s;
    r.state = static_cast<int>(e.state);
    r.pose = e.pose;
    r.has_wanted = e.has_wanted ? 1 : 0;
    r.wanted = static_cast<int>(e.wanted);
    r.has_actual = e.has_actual ? 1 : 0;
    r.actual = static_cast<int>(e.actual);
    for (int i = 0; i < 3; ++i) r.up[i] = e.up[static_cast<std::size_t>(i)];
    r.angle_rad = e.angle_rad;
    r.progress_pct = e.progress_pct;
    r.overall_pct = e.overall_pct;
    r.captured_count = e.captured_count;
    r.required_count = e.required_count;
    r.reason = static_cast<int>(e.reason);
    r.residual_rms = e.residual_rms;
    r.residual_max = e.residual_max;
    std::memcpy(r.message, e.message, sizeof r.message);
    r.message[sizeof r.message - 1] = '\0';
    write_out(event, r);
    *has_event = 1;
    return IMUCAL_OK;
  });
}

imucal_status imucal_session_capture_now(imucal_session* session) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    if (auto st = session->s.capture_now(); !st) return fail(fn, st.error());
    return IMUCAL_OK;
  });
}

imucal_status imucal_session_redo(imucal_session* session, int pose) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    if (auto st = session->s.redo(pose); !st) return fail(fn, st.error());
    return IMUCAL_OK;
  });
}

imucal_status imucal_session_cancel(imucal_session* session) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    session->s.cancel();
    return IMUCAL_OK;
  });
}

imucal_status imucal_session_get_status(imucal_session* session, imucal_session_status* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    const auto& s = session->s;
    session->missing = s.missing_description();
    session->error = s.error().message;
    imucal_session_status r{};
    r.state = static_cast<int>(s.state());
    r.required_count = s.required_count();
    r.captured_count = s.captured_count();
    const auto w = s.wanted_pose();
    r.has_wanted = w ? 1 : 0;
    r.wanted = w ? static_cast<int>(*w) : 0;
    r.pending_events = s.pending();
    r.dropped_events = s.dropped_events();
    r.missing = session->missing.c_str();
    r.error = session->error.c_str();
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_session_feedback(const imucal_session* session,
                                      imucal_pose_feedback* feedback) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    IMUCAL_TRY(check_out(feedback, fn, "feedback"));
    feedback_to(session->s.feedback(), feedback);
    return IMUCAL_OK;
  });
}

imucal_status imucal_session_calibration(const imucal_session* session, imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    IMUCAL_REQUIRE(out, fn);
    const imucal::SessionResult* r = session->s.result();
    if (!r)
      return fail(IMUCAL_ERR_OUT_OF_RANGE, std::string(fn) + ": the session is not done (state " +
                                               imucal::to_string(session->s.state()) +
                                               "), there is no calibration");
    return new_calibration(r->calibration, out);
  });
}

imucal_status imucal_session_gyro_calibration(const imucal_session* session,
                                              imucal_calibration** out, double g_sensitivity[9]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(session, fn);
    IMUCAL_REQUIRE(out, fn);
    const imucal::SessionResult* r = session->s.result();
    if (!r || !r->ferraris)
      return fail(IMUCAL_ERR_OUT_OF_RANGE,
                  std::string(fn) + ": the session is not a done Ferraris session (method " +
                      imucal::to_string(session->s.options().method) + ", state " +
                      imucal::to_string(session->s.state()) +
                      "), there is no gyroscope calibration");
    if (g_sensitivity) mat_to(r->ferraris->gyro.g_sensitivity, g_sensitivity);
    return new_calibration(r->ferraris->gyro.triad, out);
  });
}

}  // extern "C"
