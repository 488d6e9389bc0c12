// The C API of the calibration methods over caller-owned arrays: recording views, still
// detection, six-position, multi-position and ellipsoid.
#include "capi_internal.hpp"

using namespace imucal_capi;
using imucal::Vec3;

struct imucal_still_detection {
  imucal::StillDetection d;
};

struct imucal_six_position {
  imucal::SixPositionResult closed;
  imucal::SixPositionLsResult ls;
  bool from_recording = false;
  std::array<imucal::SampleRange, imucal::kSixPositionPoses> segments{};
  std::array<std::size_t, imucal::kSixPositionPoses> intervals_per_pose{};
  std::vector<std::string> warnings;
};

struct imucal_multi_position {
  imucal::MultiPositionResult r;
  std::size_t still_intervals = 0;
};

struct imucal_ellipsoid {
  imucal::EllipsoidFit f;
};

namespace imucal_capi {

imucal_status recording_from(const imucal_recording_view* view, imucal::Recording& rec,
                             const char* fn) {
  IMUCAL_REQUIRE(view, fn);
  imucal_recording_view v;
  imucal_recording_view_init(&v);
  IMUCAL_TRY(read_struct(view, v, fn, "recording"));
  if (v.count == 0)
    return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": recording->count is 0");
  if (!v.t_s) return fail(IMUCAL_ERR_NULL_POINTER, std::string(fn) + ": recording->t_s is NULL");
  if (!v.accel)
    return fail(IMUCAL_ERR_NULL_POINTER, std::string(fn) + ": recording->accel is NULL");
  const std::size_t n = v.count;
  rec = imucal::Recording();
  rec.t_s.assign(v.t_s, v.t_s + n);
  rec.accel = vecs_from(v.accel, n);
  if (v.gyro) rec.gyro = vecs_from(v.gyro, n);
  if (v.mag) rec.mag = vecs_from(v.mag, n);
  if (auto st = rec.validate(); !st) return fail(fn, st.error());
  return IMUCAL_OK;
}

imucal_status still_options_from(const imucal_still_options* user, imucal::StillOptions& o,
                                 const char* fn) {
  imucal_still_options c;
  imucal_still_options_init(&c);
  IMUCAL_TRY(read_struct(user, c, fn, "still options"));
  o.window_s = c.window_s;
  o.min_duration_s = c.min_duration_s;
  o.accel_threshold = c.accel_threshold;
  o.gyro_threshold = c.gyro_threshold;
  o.use_gyro = c.use_gyro != 0;
  o.init_still_s = c.init_still_s;
  o.threshold_factor = c.threshold_factor;
  o.accel_full_scale = c.full_scale;
  o.spike_sigma = c.spike_sigma;
  return IMUCAL_OK;
}

imucal_status multi_options_from(const imucal_multi_position_options* user,
                                 imucal::MultiPositionOptions& o, const char* fn,
                                 const char* what) {
  imucal_multi_position_options c;
  imucal_multi_position_options_init(&c);
  IMUCAL_TRY(read_struct(user, c, fn, what));
  const int weighting = enum_value(c.weighting);
  if (weighting != IMUCAL_MULTI_POSITION_UNIFORM && weighting != IMUCAL_MULTI_POSITION_EFFICIENT)
    return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": " + what + "->weighting " +
                                                 std::to_string(weighting) + " is not 0 or 1");
  o.gravity = c.gravity;
  o.input_gravity = unset_if_zero(c.input_gravity);
  o.weighting = weighting == IMUCAL_MULTI_POSITION_UNIFORM
                    ? imucal::MultiPositionWeighting::uniform
                    : imucal::MultiPositionWeighting::efficient;
  o.min_distinct_deg = c.min_distinct_deg;
  o.min_coverage = c.min_coverage;
  o.max_function_evaluations = c.max_function_evaluations;
  o.tolerance = c.tolerance;
  return IMUCAL_OK;
}

}  // namespace imucal_capi

namespace {

imucal_status six_options_from(const imucal_six_position_options* user,
                               imucal::SixPositionOptions& o, double* min_pose_s, const char* fn) {
  imucal_six_position_options c;
  imucal_six_position_options_init(&c);
  IMUCAL_TRY(read_struct(user, c, fn, "options"));
  const int bias_rule = enum_value(c.bias_rule);
  if (bias_rule != IMUCAL_SIX_POSITION_BIAS_PER_AXIS &&
      bias_rule != IMUCAL_SIX_POSITION_BIAS_MEAN_OF_SIX)
    return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": options->bias_rule " +
                                                 std::to_string(bias_rule) + " is not 0 or 1");
  o.gravity = c.gravity;
  o.input_gravity = unset_if_zero(c.input_gravity);
  o.magnitude_tolerance = c.magnitude_tolerance;
  o.max_pose_error_deg = c.max_pose_error_deg;
  o.max_pair_error_deg = c.max_pair_error_deg;
  o.warn_pose_error_deg = c.warn_pose_error_deg;
  o.warn_midpoint_spread = c.warn_midpoint_spread;
  o.warn_residual = c.warn_residual;
  o.bias_rule = bias_rule == IMUCAL_SIX_POSITION_BIAS_MEAN_OF_SIX
                    ? imucal::SixPositionBiasRule::mean_of_six
                    : imucal::SixPositionBiasRule::per_axis;
  if (min_pose_s) *min_pose_s = c.min_pose_s;
  return IMUCAL_OK;
}

void coverage_to(const imucal::SphereCoverage& c, imucal_sphere_coverage& r) {
  r.struct_size = sizeof r;
  r.directions = c.directions;
  r.cells_hit = c.cells_hit;
  r.cells_total = c.cells_total;
  r.cell_fraction = c.cell_fraction;
  vec_to(c.scatter_eigenvalues, r.scatter_eigenvalues);
  r.scatter_ratio = c.scatter_ratio;
}

imucal_status warning_at(const std::vector<std::string>& w, size_t index, const char** text,
                         const char* fn) {
  IMUCAL_REQUIRE(text, fn);
  IMUCAL_TRY(check_index(index, w.size(), fn, "warning"));
  *text = w[index].c_str();
  return IMUCAL_OK;
}

}  // namespace

extern "C" {

void imucal_recording_view_init(imucal_recording_view* v) {
  if (!v) return;
  std::memset(static_cast<void*>(v), 0, sizeof *v);
  v->struct_size = sizeof *v;
}

/* ---------------------------------------------------------------- still */

void imucal_still_options_init(imucal_still_options* o) {
  if (!o) return;
  const imucal::StillOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->window_s = d.window_s;
  o->min_duration_s = d.min_duration_s;
  o->accel_threshold = d.accel_threshold;
  o->gyro_threshold = d.gyro_threshold;
  o->use_gyro = d.use_gyro ? 1 : 0;
  o->init_still_s = d.init_still_s;
  o->threshold_factor = d.threshold_factor;
  o->full_scale = d.accel_full_scale;
  o->spike_sigma = d.spike_sigma;
}

imucal_status imucal_still_detect(const imucal_recording_view* recording,
                                  const imucal_still_options* options,
                                  imucal_still_detection** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(recording, fn);
    IMUCAL_REQUIRE(out, fn);
    imucal::StillOptions o;
    IMUCAL_TRY(still_options_from(options, o, fn));
    imucal::Recording rec;
    IMUCAL_TRY(recording_from(recording, rec, fn));
    auto d = imucal::detect_still(rec, o);
    if (!d) return fail(fn, d.error());
    *out = new imucal_still_detection{std::move(*d)};
    return IMUCAL_OK;
  });
}

void imucal_still_detection_destroy(imucal_still_detection* d) { delete d; }

imucal_status imucal_still_detection_summary(const imucal_still_detection* detection,
                                             imucal_still_summary* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(detection, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    const auto& d = detection->d;
    imucal_still_summary r{};
    r.sample_rate_hz = d.sample_rate_hz;
    r.window_samples = d.window_samples;
    r.accel_threshold = d.accel_threshold;
    r.gyro_threshold = d.gyro_threshold;
    r.interval_count = d.intervals.size();
    r.rejected_count = d.rejected.size();
    r.threshold_source = d.threshold_source.c_str();
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_still_detection_interval(const imucal_still_detection* detection, size_t index,
                                              imucal_still_interval* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(detection, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    IMUCAL_TRY(check_index(index, detection->d.intervals.size(), fn, "interval"));
    const auto& iv = detection->d.intervals[index];
    imucal_still_interval r{};
    r.begin = iv.begin;
    r.end = iv.end;
    r.t_begin_s = iv.t_begin_s;
    r.t_end_s = iv.t_end_s;
    vec_to(iv.accel_mean, r.accel_mean);
    vec_to(iv.accel_std, r.accel_std);
    r.has_gyro = iv.gyro_mean ? 1 : 0;
    if (iv.gyro_mean) vec_to(*iv.gyro_mean, r.gyro_mean);
    if (iv.gyro_std) vec_to(*iv.gyro_std, r.gyro_std);
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_still_detection_rejected(const imucal_still_detection* detection, size_t index,
                                              size_t* begin, size_t* end, const char** reason) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(detection, fn);
    IMUCAL_TRY(check_index(index, detection->d.rejected.size(), fn, "rejected interval"));
    const auto& r = detection->d.rejected[index];
    if (begin) *begin = r.begin;
    if (end) *end = r.end;
    if (reason) *reason = r.reason.c_str();
    return IMUCAL_OK;
  });
}

/* --------------------------------------------------------- six-position */

void imucal_six_position_options_init(imucal_six_position_options* o) {
  if (!o) return;
  const imucal::SixPositionOptions d;
  const imucal::SixPositionProcedureOptions p;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->gravity = d.gravity;
  o->input_gravity = d.input_gravity.value_or(0.0);
  o->magnitude_tolerance = d.magnitude_tolerance;
  o->max_pose_error_deg = d.max_pose_error_deg;
  o->max_pair_error_deg = d.max_pair_error_deg;
  o->warn_pose_error_deg = d.warn_pose_error_deg;
  o->warn_midpoint_spread = d.warn_midpoint_spread;
  o->warn_residual = d.warn_residual;
  o->bias_rule = d.bias_rule == imucal::SixPositionBiasRule::mean_of_six
                     ? IMUCAL_SIX_POSITION_BIAS_MEAN_OF_SIX
                     : IMUCAL_SIX_POSITION_BIAS_PER_AXIS;
  o->min_pose_s = p.min_pose_s;
}

imucal_status imucal_six_position_calibrate(const double pose_means[18],
                                            const imucal_six_position_options* options,
                                            imucal_six_position** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(pose_means, fn);
    IMUCAL_REQUIRE(out, fn);
    imucal::SixPositionOptions o;
    IMUCAL_TRY(six_options_from(options, o, nullptr, fn));
    std::array<Vec3, imucal::kSixPositionPoses> m;
    for (std::size_t j = 0; j < m.size(); ++j) m[j] = vec_from(pose_means + 3 * j);
    auto r = imucal::calibrate_six_position(m, o);
    if (!r) return fail(fn, r.error());
    auto ls = imucal::calibrate_six_position_least_squares(m, o);
    if (!ls) return fail(fn, ls.error());
    auto h = std::make_unique<imucal_six_position>();
    h->closed = std::move(*r);
    h->ls = std::move(*ls);
    h->warnings = h->closed.warnings;
    *out = h.release();
    return IMUCAL_OK;
  });
}

imucal_status imucal_six_position_run(const imucal_recording_view* recording,
                                      const imucal_six_position_options* options,
                                      const imucal_still_options* still,
                                      imucal_six_position** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(recording, fn);
    IMUCAL_REQUIRE(out, fn);
    imucal::SixPositionProcedureOptions po;
    IMUCAL_TRY(six_options_from(options, po.method, &po.min_pose_s, fn));
    IMUCAL_TRY(still_options_from(still, po.still, fn));
    imucal::Recording rec;
    IMUCAL_TRY(recording_from(recording, rec, fn));
    auto r = imucal::run_six_position_procedure(rec, po);
    if (!r) return fail(fn, r.error());
    auto h = std::make_unique<imucal_six_position>();
    h->closed = std::move(r->result);
    h->ls = std::move(r->least_squares);
    h->from_recording = true;
    h->segments = r->segments;
    h->intervals_per_pose = r->intervals_per_pose;
    h->warnings = r->warnings;
    h->warnings.insert(h->warnings.end(), h->closed.warnings.begin(), h->closed.warnings.end());
    *out = h.release();
    return IMUCAL_OK;
  });
}

void imucal_six_position_destroy(imucal_six_position* r) { delete r; }

imucal_status imucal_six_position_calibration(const imucal_six_position* result, int least_squares,
                                              imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(out, fn);
    return new_calibration(least_squares ? result->ls.fit.calibration : result->closed.calibration,
                           out);
  });
}

imucal_status imucal_six_position_get_info(const imucal_six_position* result,
                                           imucal_six_position_info* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    const auto& c = result->closed;
    imucal_six_position_info r{};
    mat_to(c.forward, r.forward);
    vec_to(c.bias_per_axis, r.bias_per_axis);
    vec_to(c.bias_mean_of_six, r.bias_mean_of_six);
    r.midpoint_spread = c.midpoint_spread;
    mat_to(c.ferraris.R, r.ferraris_R);
    vec_to(c.ferraris.k, r.ferraris_k);
    r.has_uncertainty = c.has_uncertainty ? 1 : 0;
    vec_to(c.uncertainty.bias, r.u_bias);
    mat_to(c.uncertainty.S, r.u_S);
    r.rms_before = c.quality.rms_before;
    r.rms_after = c.quality.rms_after;
    r.max_abs_after = c.quality.max_abs_after;
    for (std::size_t j = 0; j < imucal::kSixPositionPoses; ++j) {
      r.pose_error_before_rad[j] = c.pose_error_before_rad[j];
      r.pose_error_after_rad[j] = c.pose_error_after_rad[j];
      r.segments[2 * j] = result->segments[j].first;
      r.segments[2 * j + 1] = result->segments[j].second;
      r.intervals_per_pose[j] = result->intervals_per_pose[j];
    }
    vec_to(c.pair_error_rad, r.pair_error_rad);
    mat_to(result->ls.fit.S_f, r.ls_forward);
    vec_to(result->ls.fit.b, r.ls_bias);
    vec_to(result->ls.fit.rms_residual, r.ls_rms_residual);
    r.from_recording = result->from_recording ? 1 : 0;
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_six_position_warning_count(const imucal_six_position* result, size_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(count, fn);
    *count = result->warnings.size();
    return IMUCAL_OK;
  });
}

imucal_status imucal_six_position_warning(const imucal_six_position* result, size_t index,
                                          const char** text) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    return warning_at(result->warnings, index, text, fn);
  });
}

/* ------------------------------------------------------- multi-position */

void imucal_multi_position_options_init(imucal_multi_position_options* o) {
  if (!o) return;
  const imucal::MultiPositionOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->gravity = d.gravity;
  o->input_gravity = d.input_gravity.value_or(0.0);
  o->weighting = d.weighting == imucal::MultiPositionWeighting::uniform
                     ? IMUCAL_MULTI_POSITION_UNIFORM
                     : IMUCAL_MULTI_POSITION_EFFICIENT;
  o->min_distinct_deg = d.min_distinct_deg;
  o->min_coverage = d.min_coverage;
  o->max_function_evaluations = d.max_function_evaluations;
  o->tolerance = d.tolerance;
}

imucal_status imucal_multi_position_calibrate(const double* means, const double* u_a,
                                              const size_t* counts, size_t n,
                                              const imucal_multi_position_options* options,
                                              imucal_multi_position** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(means, fn);
    IMUCAL_REQUIRE(out, fn);
    IMUCAL_REQUIRE_N(n, fn);
    imucal::MultiPositionOptions o;
    IMUCAL_TRY(multi_options_from(options, o, fn, "options"));
    const std::vector<Vec3> m = vecs_from(means, n);
    imucal::Result<imucal::MultiPositionResult> r = imucal::make_error(imucal::ErrorCode::ok, "");
    if (u_a) {
      std::vector<imucal::BlockStats> poses(n);
      for (std::size_t i = 0; i < n; ++i) {
        poses[i].count = counts ? counts[i] : 1;  // equal counts: only their ratios matter
        poses[i].mean = m[i];
        poses[i].min = poses[i].max = m[i];
        poses[i].u_a = vec_from(u_a + 3 * i);
        poses[i].std = poses[i].u_a * std::sqrt(static_cast<double>(poses[i].count));
      }
      r = imucal::calibrate_multi_position(poses, o);
    } else if (counts) {
      r = imucal::calibrate_multi_position(m, std::vector<std::size_t>(counts, counts + n), o);
    } else {
      r = imucal::calibrate_multi_position(m, o);
    }
    if (!r) return fail(fn, r.error());
    *out = new imucal_multi_position{std::move(*r), 0};
    return IMUCAL_OK;
  });
}

imucal_status imucal_multi_position_run(const imucal_recording_view* recording,
                                        const imucal_multi_position_options* options,
                                        const imucal_still_options* still,
                                        imucal_multi_position** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(recording, fn);
    IMUCAL_REQUIRE(out, fn);
    imucal::MultiPositionOptions o;
    IMUCAL_TRY(multi_options_from(options, o, fn, "options"));
    imucal::StillOptions so;
    IMUCAL_TRY(still_options_from(still, so, fn));
    imucal::Recording rec;
    IMUCAL_TRY(recording_from(recording, rec, fn));
    auto r = imucal::calibrate_multi_position(rec, o, so);
    if (!r) return fail(fn, r.error());
    *out = new imucal_multi_position{std::move(r->fit), r->detection.intervals.size()};
    return IMUCAL_OK;
  });
}

void imucal_multi_position_destroy(imucal_multi_position* r) { delete r; }

imucal_status imucal_multi_position_calibration(const imucal_multi_position* result,
                                                imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(out, fn);
    return new_calibration(result->r.calibration, out);
  });
}

imucal_status imucal_multi_position_get_info(const imucal_multi_position* result,
                                             imucal_multi_position_info* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    const auto& m = result->r;
    imucal_multi_position_info r{};
    for (int i = 0; i < 9; ++i) {
      r.parameters[i] = m.parameters(i);
      r.std_dev[i] = m.uncertainty.std_dev(i);
      for (int j = 0; j < 9; ++j) r.covariance[9 * i + j] = m.uncertainty.covariance(i, j);
    }
    vec_to(m.uncertainty.bias_sigma, r.bias_sigma);
    vec_to(m.uncertainty.bias_sigma_calibrated, r.bias_sigma_calibrated);
    vec_to(m.uncertainty.scale_sigma_ppm, r.scale_sigma_ppm);
    vec_to(m.uncertainty.nonorthogonality_sigma_deg, r.nonorthogonality_sigma_deg);
    vec_to(m.nonorthogonality_deg, r.nonorthogonality_deg);
    mat_to(m.imu_tk.T, r.imu_tk_T);
    vec_to(m.imu_tk.k, r.imu_tk_k);
    r.noise_known = m.noise_known ? 1 : 0;
    r.reduced_chi2 = m.reduced_chi2;
    r.iterations = m.iterations;
    r.function_evaluations = m.function_evaluations;
    r.solver_runs = m.solver_runs;
    r.final_cost = m.final_cost;
    r.initial_cost = m.initial_cost;
    r.pose_count = m.pose_count;
    r.distinct_directions = m.distinct_directions;
    r.coverage = m.coverage;
    r.octants_covered = m.octants_covered;
    r.rms_before = m.quality.rms_before;
    r.rms_after = m.quality.rms_after;
    r.max_abs_after = m.quality.max_abs_after;
    r.covariance_source = m.covariance_source.c_str();
    r.solver_status = m.solver_status.c_str();
    r.initialisation = m.initialisation.c_str();
    r.still_intervals = result->still_intervals;
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_multi_position_warning_count(const imucal_multi_position* result,
                                                  size_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(count, fn);
    *count = result->r.warnings.size();
    return IMUCAL_OK;
  });
}

imucal_status imucal_multi_position_warning(const imucal_multi_position* result, size_t index,
                                            const char** text) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    return warning_at(result->r.warnings, index, text, fn);
  });
}

/* ------------------------------------------------------------ ellipsoid */

void imucal_ellipsoid_options_init(imucal_ellipsoid_options* o) {
  if (!o) return;
  const imucal::EllipsoidFitOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->target = d.target ? *d.target : 0.0;
  o->reject_sigma = d.reject_sigma;
  o->coplanar_tolerance = d.coplanar_tolerance;
  o->min_cell_fraction = d.min_cell_fraction;
  o->min_scatter_ratio = d.min_scatter_ratio;
  o->min_determinacy = d.min_determinacy;
  o->not_ellipsoid_rms = d.not_ellipsoid_rms;
}

void imucal_ellipsoid_options_magneto(imucal_ellipsoid_options* o, double reject_sigma) {
  if (!o) return;
  imucal_ellipsoid_options_init(o);
  const auto d = imucal::EllipsoidFitOptions::magneto(reject_sigma);
  o->target = d.target ? *d.target : 0.0;
  o->reject_sigma = d.reject_sigma;
}

void imucal_ellipsoid_options_calibrate3(imucal_ellipsoid_options* o, double field) {
  if (!o) return;
  imucal_ellipsoid_options_init(o);
  const auto d = imucal::EllipsoidFitOptions::calibrate3(field);
  o->target = d.target ? *d.target : 0.0;
  o->reject_sigma = d.reject_sigma;
}

imucal_status imucal_sphere_coverage_compute(const double* xyz, size_t n,
                                             imucal_sphere_coverage* out) {
  return guarded(__func__, [&, fn = __func__] {
    if (n > 0) IMUCAL_REQUIRE(xyz, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    imucal_sphere_coverage r{};
    coverage_to(imucal::sphere_coverage(n > 0 ? vecs_from(xyz, n) : std::vector<Vec3>{}), r);
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_ellipsoid_fit(const double* points, size_t n,
                                   const imucal_ellipsoid_options* options,
                                   imucal_ellipsoid** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(points, fn);
    IMUCAL_REQUIRE(out, fn);
    IMUCAL_REQUIRE_N(n, fn);
    imucal_ellipsoid_options c;
    imucal_ellipsoid_options_init(&c);
    IMUCAL_TRY(read_struct(options, c, fn, "options"));
    if (!(c.target >= 0.0) || !std::isfinite(c.target))
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": options->target must be finite and >= 0 (0 = mean |h|)");
    imucal::EllipsoidFitOptions o;
    if (c.target > 0.0) o.target = c.target;
    o.reject_sigma = c.reject_sigma;
    o.coplanar_tolerance = c.coplanar_tolerance;
    o.min_cell_fraction = c.min_cell_fraction;
    o.min_scatter_ratio = c.min_scatter_ratio;
    o.min_determinacy = c.min_determinacy;
    o.not_ellipsoid_rms = c.not_ellipsoid_rms;
    auto f = imucal::fit_ellipsoid(vecs_from(points, n), o);
    if (!f) return fail(fn, f.error());
    *out = new imucal_ellipsoid{std::move(*f)};
    return IMUCAL_OK;
  });
}

void imucal_ellipsoid_destroy(imucal_ellipsoid* r) { delete r; }

imucal_status imucal_ellipsoid_calibration(const imucal_ellipsoid* result,
                                           imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(out, fn);
    return new_calibration(result->f.calibration, out);
  });
}

imucal_status imucal_ellipsoid_get_info(const imucal_ellipsoid* result,
                                        imucal_ellipsoid_info* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    const auto& f = result->f;
    imucal_ellipsoid_info r{};
    for (int i = 0; i < 10; ++i) r.coefficients[i] = f.coefficients(i);
    vec_to(f.center, r.center);
    mat_to(f.shape, r.shape);
    mat_to(f.a_inv, r.a_inv);
    vec_to(f.radii, r.radii);
    mat_to(f.axes, r.axes);
    r.constraint_margin = f.constraint_margin;
    r.determinacy = f.determinacy;
    r.target = f.target;
    r.mean_magnitude = f.mean_magnitude;
    r.sigma_magnitude = f.sigma_magnitude;
    r.used = f.used;
    r.rejected_count = f.rejected.size();
    r.rms_before = f.quality.rms_before;
    r.rms_after = f.quality.rms_after;
    r.max_abs_after = f.quality.max_abs_after;
    coverage_to(f.coverage, r.coverage);
    r.poor_coverage = f.poor_coverage ? 1 : 0;
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_ellipsoid_rejected(const imucal_ellipsoid* result, size_t index,
                                        size_t* point) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(point, fn);
    IMUCAL_TRY(check_index(index, result->f.rejected.size(), fn, "rejected point"));
    *point = result->f.rejected[index];
    return IMUCAL_OK;
  });
}

imucal_status imucal_ellipsoid_warning_count(const imucal_ellipsoid* result, size_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(count, fn);
    *count = result->f.warnings.size();
    return IMUCAL_OK;
  });
}

imucal_status imucal_ellipsoid_warning(const imucal_ellipsoid* result, size_t index,
                                       const char** text) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    return warning_at(result->f.warnings, index, text, fn);
  });
}

}  // extern "C"
