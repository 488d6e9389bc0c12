// The C API of the live tools: canonical poses, pose correction, pose monitor, placement check.
#include <map>

#include "capi_internal.hpp"

using namespace imucal_capi;
using imucal::Vec3;

struct imucal_pose_monitor {
  imucal::PoseMonitor m;
};

struct imucal_placement {
  imucal::PlacementCheck check;
  std::map<std::string, imucal::SensorReading> readings;
  bool has_report = false;
  imucal::PlacementReport report;
  std::string summary_text;
};

namespace imucal_capi {

void correction_to(const imucal::PoseCorrection& c, imucal_pose_correction& r) {
  r.struct_size = sizeof r;
  r.angle_rad = c.angle_rad;
  vec_to(c.axis, r.axis);
  vec_to(c.body_axis(), r.body_axis);
  r.dominant_axis = c.dominant_axis;
  r.dominant_sign = c.dominant_sign;
  r.axis_words = c.axis_words;
  r.body_words = c.body_words;
}

}  // namespace imucal_capi

namespace imucal_capi {

imucal_status monitor_options_from(const imucal_pose_monitor_options* user,
                                   imucal::PoseMonitorOptions& o, const char* fn) {
  imucal_pose_monitor_options c;
  imucal_pose_monitor_options_init(&c);
  IMUCAL_TRY(read_struct(user, c, fn, "options"));
  o.window_s = c.window_s;
  o.sample_rate_hz = c.sample_rate_hz;
  o.max_sample_rate_hz = c.max_sample_rate_hz;
  o.still.accel_variance = c.still_accel_variance;
  o.still.gyro_variance = c.still_gyro_variance;
  o.still.max_gyro_rate = c.still_max_gyro_rate;
  o.use_gyro = c.use_gyro != 0;
  o.required_up = vec_from(c.required_up);
  o.tolerance_rad = c.tolerance_rad;
  if (c.accel_calibration) o.accel_calibration = c.accel_calibration->cal;
  if (c.gyro_calibration) o.gyro_calibration = c.gyro_calibration->cal;
  o.expected_magnitude = c.expected_magnitude;
  o.spike_sigma = c.spike_sigma;
  o.accel_full_scale = c.accel_full_scale;
  o.gyro_full_scale = c.gyro_full_scale;
  return IMUCAL_OK;
}

void feedback_to(const imucal::PoseFeedback& f, imucal_pose_feedback* user) {
  imucal_pose_feedback r{};
  r.t_s = f.t_s;
  r.window_samples = f.window_samples;
  r.window_full = f.window_full ? 1 : 0;
  r.sample_rate_hz = f.sample_rate_hz;
  r.still = f.still ? 1 : 0;
  r.still_duration_s = f.still_duration_s;
  vec_to(f.accel_mean, r.accel_mean);
  r.accel_variance = f.accel_variance;
  r.has_gyro = f.has_gyro ? 1 : 0;
  vec_to(f.gyro_mean, r.gyro_mean);
  r.gyro_variance = f.gyro_variance;
  r.spikes = f.spikes;
  r.saturated = f.saturated;
  r.rejected_samples = f.rejected_samples;
  r.last_rejected = f.last_rejected ? 1 : 0;
  vec_to(f.required_up, r.required_up);
  r.tolerance_rad = f.tolerance_rad;
  r.valid = f.valid() ? 1 : 0;
  vec_to(f.up(), r.up);
  r.magnitude = f.magnitude();
  r.magnitude_error = f.magnitude_error();
  r.nearest_pose = static_cast<int>(f.nearest_pose());
  r.nearest_pose_angle_rad = f.nearest_pose_angle_rad();
  r.angle_rad = f.angle_rad();
  r.within_tolerance = f.within_tolerance() ? 1 : 0;
  r.abnormal = f.abnormal() ? 1 : 0;
  r.placed_ok = f.placed_ok() ? 1 : 0;
  vec_to(f.axis_to_vertical_rad(), r.axis_to_vertical_rad);
  correction_to(f.correction(), r.correction);
  write_out(user, r);
}

}  // namespace imucal_capi

namespace {

imucal_status report_ready(const imucal_placement* p, const char* fn) {
  if (!p->has_report)
    return fail(IMUCAL_ERR_OUT_OF_RANGE,
                std::string(fn) + ": there is no report yet (call imucal_placement_check first)");
  return IMUCAL_OK;
}

imucal_status placement_new(imucal::Result<imucal::PlacementModel> model,
                            const imucal_placement_options* options, imucal_placement** out,
                            const char* fn) {
  imucal_placement_options c;
  imucal_placement_options_init(&c);
  IMUCAL_TRY(read_struct(options, c, fn, "options"));
  if (!model) return fail(fn, model.error());
  imucal::PlacementCheckOptions po;
  po.allow_unknown_sensors = c.allow_unknown_sensors != 0;
  auto check = imucal::PlacementCheck::create(std::move(*model), po);
  if (!check) return fail(fn, check.error());
  *out = new imucal_placement{std::move(*check), {}, false, {}, {}};
  return IMUCAL_OK;
}

}  // namespace

extern "C" {

const char* imucal_canonical_pose_name(imucal_canonical_pose pose) {
  const int p = enum_value(pose);
  return p >= 0 && p <= 5 ? imucal::to_string(static_cast<imucal::CanonicalPose>(p)) : "?";
}

imucal_status imucal_canonical_up(imucal_canonical_pose pose, double up[3]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(up, fn);
    const int p = enum_value(pose);
    if (p < 0 || p > 5)
      return fail(IMUCAL_ERR_OUT_OF_RANGE,
                  std::string(fn) + ": pose " + std::to_string(p) + " is not 0 .. 5");
    vec_to(imucal::canonical_up(static_cast<imucal::CanonicalPose>(p)), up);
    return IMUCAL_OK;
  });
}

imucal_status imucal_pose_correction_compute(const double measured_up[3],
                                             const double required_up[3],
                                             imucal_pose_correction* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(measured_up, fn);
    IMUCAL_REQUIRE(required_up, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    auto c = imucal::pose_correction(vec_from(measured_up), vec_from(required_up));
    if (!c) return fail(fn, c.error());
    imucal_pose_correction r{};
    correction_to(*c, r);
    write_out(out, r);
    return IMUCAL_OK;
  });
}

/* ---------------------------------------------------------- pose monitor */

void imucal_pose_monitor_options_init(imucal_pose_monitor_options* o) {
  if (!o) return;
  const imucal::PoseMonitorOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->window_s = d.window_s;
  o->sample_rate_hz = d.sample_rate_hz;
  o->max_sample_rate_hz = d.max_sample_rate_hz;
  o->still_accel_variance = d.still.accel_variance;
  o->still_gyro_variance = d.still.gyro_variance;
  o->still_max_gyro_rate = d.still.max_gyro_rate;
  o->use_gyro = d.use_gyro ? 1 : 0;
  vec_to(d.required_up, o->required_up);
  o->tolerance_rad = d.tolerance_rad;
  o->accel_calibration = nullptr;
  o->gyro_calibration = nullptr;
  o->expected_magnitude = d.expected_magnitude;
  o->spike_sigma = d.spike_sigma;
  o->accel_full_scale = d.accel_full_scale;
  o->gyro_full_scale = d.gyro_full_scale;
}

imucal_status imucal_pose_monitor_options_set_units(imucal_pose_monitor_options* options,
                                                    double accel_units_per_g,
                                                    double gyro_units_per_dps) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(options, fn);
    IMUCAL_TRY(check_struct_size(options->struct_size, sizeof *options, fn, "options"));
    if (!(std::isfinite(accel_units_per_g) && accel_units_per_g > 0.0 &&
          std::isfinite(gyro_units_per_dps) && gyro_units_per_dps > 0.0))
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": accel_units_per_g " + std::to_string(accel_units_per_g) +
                      " and gyro_units_per_dps " + std::to_string(gyro_units_per_dps) +
                      " must be finite and > 0");
    const auto t = imucal::StillThresholds::for_units(accel_units_per_g, gyro_units_per_dps);
    options->still_accel_variance = t.accel_variance;
    options->still_gyro_variance = t.gyro_variance;
    options->still_max_gyro_rate = t.max_gyro_rate;
    options->expected_magnitude = accel_units_per_g;
    return IMUCAL_OK;
  });
}

imucal_status imucal_pose_monitor_create(const imucal_pose_monitor_options* options,
                                         imucal_pose_monitor** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(out, fn);
    imucal::PoseMonitorOptions o;
    IMUCAL_TRY(monitor_options_from(options, o, fn));
    auto m = imucal::PoseMonitor::create(o);
    if (!m) return fail(fn, m.error());
    *out = new imucal_pose_monitor{std::move(*m)};
    return IMUCAL_OK;
  });
}

void imucal_pose_monitor_destroy(imucal_pose_monitor* m) { delete m; }

imucal_status imucal_pose_monitor_push(imucal_pose_monitor* monitor, double t_s,
                                       const double accel[3], const double gyro[3],
                                       imucal_pose_feedback* feedback) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(monitor, fn);
    IMUCAL_REQUIRE(accel, fn);
    if (feedback) IMUCAL_TRY(check_out(feedback, fn, "feedback"));
    const imucal::PoseFeedback& f = gyro ? monitor->m.push(t_s, vec_from(accel), vec_from(gyro))
                                         : monitor->m.push(t_s, vec_from(accel));
    if (f.last_rejected)
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": the sample at t_s " + std::to_string(t_s) +
                      " has a non-finite time, accelerometer or gyroscope value; rejected (" +
                      std::to_string(f.rejected_samples) + " so far)");
    if (feedback) feedback_to(f, feedback);
    return IMUCAL_OK;
  });
}

imucal_status imucal_pose_monitor_push_batch(imucal_pose_monitor* monitor, const double* t_s,
                                             const double* accel, const double* gyro, size_t n,
                                             imucal_pose_feedback* feedback) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(monitor, fn);
    IMUCAL_REQUIRE(accel, fn);
    IMUCAL_REQUIRE_N(n, fn);
    if (!t_s && !(monitor->m.options().sample_rate_hz > 0.0))
      return fail(IMUCAL_ERR_NULL_POINTER, std::string(fn) +
                                               ": t_s is NULL and the monitor takes its times from "
                                               "the timestamps (sample_rate_hz is 0)");
    if (feedback) IMUCAL_TRY(check_out(feedback, fn, "feedback"));
    for (size_t i = 0; i < n; ++i) {
      const double t = t_s ? t_s[i] : 0.0;
      if (gyro)
        monitor->m.push(t, vec_from(accel + 3 * i), vec_from(gyro + 3 * i));
      else
        monitor->m.push(t, vec_from(accel + 3 * i));
    }
    if (feedback) feedback_to(monitor->m.feedback(), feedback);
    return IMUCAL_OK;
  });
}

imucal_status imucal_pose_monitor_feedback(const imucal_pose_monitor* monitor,
                                           imucal_pose_feedback* feedback) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(monitor, fn);
    IMUCAL_TRY(check_out(feedback, fn, "feedback"));
    feedback_to(monitor->m.feedback(), feedback);
    return IMUCAL_OK;
  });
}

imucal_status imucal_pose_monitor_reset(imucal_pose_monitor* monitor) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(monitor, fn);
    monitor->m.reset();
    return IMUCAL_OK;
  });
}

imucal_status imucal_pose_monitor_capacity(const imucal_pose_monitor* monitor, size_t* capacity) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(monitor, fn);
    IMUCAL_REQUIRE(capacity, fn);
    *capacity = monitor->m.capacity();
    return IMUCAL_OK;
  });
}

/* ------------------------------------------------------------ placement */

void imucal_placement_options_init(imucal_placement_options* o) {
  if (!o) return;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->allow_unknown_sensors = imucal::PlacementCheckOptions{}.allow_unknown_sensors ? 1 : 0;
}

imucal_status imucal_placement_load(const char* path, const imucal_placement_options* options,
                                    imucal_placement** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(path, fn);
    IMUCAL_REQUIRE(out, fn);
    return placement_new(imucal::load_placement_model(path), options, out, fn);
  });
}

imucal_status imucal_placement_parse(const char* json, const char* source_name,
                                     const imucal_placement_options* options,
                                     imucal_placement** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(json, fn);
    IMUCAL_REQUIRE(out, fn);
    return placement_new(
        imucal::parse_placement_model(json, source_name ? source_name : "<string>"), options, out,
        fn);
  });
}

void imucal_placement_destroy(imucal_placement* p) { delete p; }

imucal_status imucal_placement_model_size(const imucal_placement* placement, size_t* sensors,
                                          size_t* joints) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    if (sensors) *sensors = placement->check.model().sensors.size();
    if (joints) *joints = placement->check.model().joints.size();
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_sensor_name(const imucal_placement* placement, size_t index,
                                           const char** name) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    IMUCAL_REQUIRE(name, fn);
    const auto& s = placement->check.model().sensors;
    IMUCAL_TRY(check_index(index, s.size(), fn, "sensor"));
    *name = s[index].name.c_str();
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_joint_name(const imucal_placement* placement, size_t index,
                                          const char** name) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    IMUCAL_REQUIRE(name, fn);
    const auto& j = placement->check.model().joints;
    IMUCAL_TRY(check_index(index, j.size(), fn, "joint"));
    *name = j[index].name.c_str();
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_set_reading(imucal_placement* placement, const char* sensor,
                                           const double accel_mean[3], int still) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    IMUCAL_REQUIRE(sensor, fn);
    IMUCAL_REQUIRE(accel_mean, fn);
    imucal::SensorReading r;
    r.accel_mean = vec_from(accel_mean);
    r.still = still != 0;
    placement->readings[sensor] = r;
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_set_monitor(imucal_placement* placement, const char* sensor,
                                           const imucal_pose_monitor* monitor) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    IMUCAL_REQUIRE(sensor, fn);
    IMUCAL_REQUIRE(monitor, fn);
    placement->readings[sensor] = imucal::SensorReading::from(monitor->m.feedback());
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_clear_readings(imucal_placement* placement) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    placement->readings.clear();
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_check(imucal_placement* placement, int* pass) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    placement->report = placement->check.check(placement->readings);
    placement->summary_text = placement->report.summary();
    placement->has_report = true;
    if (pass) *pass = placement->report.pass ? 1 : 0;
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_report_summary(const imucal_placement* placement,
                                              imucal_placement_summary* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    IMUCAL_TRY(report_ready(placement, fn));
    const auto& rep = placement->report;
    imucal_placement_summary r{};
    r.pass = rep.pass ? 1 : 0;
    r.sensor_count = rep.sensors.size();
    r.joint_count = rep.joints.size();
    r.list_count[IMUCAL_PLACEMENT_UNKNOWN] = rep.unknown_sensors.size();
    r.list_count[IMUCAL_PLACEMENT_MISSING] = rep.missing_sensors.size();
    r.list_count[IMUCAL_PLACEMENT_MOVING] = rep.moving_sensors.size();
    r.list_count[IMUCAL_PLACEMENT_INVALID] = rep.invalid_sensors.size();
    r.text = placement->summary_text.c_str();
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_report_sensor(const imucal_placement* placement, size_t index,
                                             imucal_sensor_placement* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    IMUCAL_TRY(report_ready(placement, fn));
    const auto& v = placement->report.sensors;
    IMUCAL_TRY(check_index(index, v.size(), fn, "sensor"));
    const auto& s = v[index];
    imucal_sensor_placement r{};
    r.name = s.name.c_str();
    r.status = static_cast<int>(s.status);
    r.pass = s.pass ? 1 : 0;
    vec_to(s.measured_up, r.measured_up);
    vec_to(s.required_up, r.required_up);
    r.error_rad = s.error_rad;
    r.tolerance_rad = s.tolerance_rad;
    r.nearest_pose = static_cast<int>(s.nearest_pose);
    correction_to(s.correction, r.correction);
    r.message = s.message.c_str();
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_report_joint(const imucal_placement* placement, size_t index,
                                            imucal_joint_placement* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    IMUCAL_TRY(report_ready(placement, fn));
    const auto& v = placement->report.joints;
    IMUCAL_TRY(check_index(index, v.size(), fn, "joint"));
    const auto& j = v[index];
    imucal_joint_placement r{};
    r.name = j.name.c_str();
    r.sensor_a = j.sensor_a.c_str();
    r.sensor_b = j.sensor_b.c_str();
    r.status = static_cast<int>(j.status);
    r.pass = j.pass ? 1 : 0;
    r.inclination_rad = j.inclination_rad;
    r.expected_rad = j.expected_rad;
    r.error_rad = j.error_rad;
    r.tolerance_rad = j.tolerance_rad;
    r.message = j.message.c_str();
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_placement_report_list(const imucal_placement* placement,
                                           imucal_placement_list list, size_t index,
                                           const char** name) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(placement, fn);
    IMUCAL_REQUIRE(name, fn);
    IMUCAL_TRY(report_ready(placement, fn));
    const auto& rep = placement->report;
    const std::vector<std::string>* v = nullptr;
    switch (enum_value(list)) {
      case IMUCAL_PLACEMENT_UNKNOWN: v = &rep.unknown_sensors; break;
      case IMUCAL_PLACEMENT_MISSING: v = &rep.missing_sensors; break;
      case IMUCAL_PLACEMENT_MOVING: v = &rep.moving_sensors; break;
      case IMUCAL_PLACEMENT_INVALID: v = &rep.invalid_sensors; break;
      default:
        return fail(
            IMUCAL_ERR_OUT_OF_RANGE,
            std::string(fn) + ": list " + std::to_string(enum_value(list)) + " is not 0 .. 3");
    }
    IMUCAL_TRY(check_index(index, v->size(), fn, "entry"));
    *name = (*v)[index].c_str();
    return IMUCAL_OK;
  });
}

}  // extern "C"
