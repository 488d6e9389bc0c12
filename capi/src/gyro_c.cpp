// The C API of the joint accelerometer + gyroscope multi-position calibration
// (include/imucal/gyro_multi_position.hpp).
#include "capi_internal.hpp"

using namespace imucal_capi;

struct imucal_imu_multi_position {
  imucal::ImuMultiPositionResult r;
  std::vector<std::string> warnings;  ///< "accelerometer: ...", then "gyroscope: ..."
};

namespace {

imucal_status gyro_options_from(const imucal_gyro_multi_position_options* user,
                                imucal::GyroMultiPositionOptions& o, const char* fn) {
  imucal_gyro_multi_position_options c;
  imucal_gyro_multi_position_options_init(&c);
  IMUCAL_TRY(read_struct(user, c, fn, "gyro"));
  const int source = enum_value(c.bias_source);
  const int refinement = enum_value(c.bias_refinement);
  if (source < IMUCAL_GYRO_BIAS_ALL_STILLS || source > IMUCAL_GYRO_BIAS_LONGEST_STILL)
    return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": gyro->bias_source " +
                                                 std::to_string(source) + " is not 0, 1 or 2");
  if (refinement < IMUCAL_GYRO_BIAS_AUTOMATIC || refinement > IMUCAL_GYRO_BIAS_JOINT)
    return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": gyro->bias_refinement " +
                                                 std::to_string(refinement) + " is not 0, 1 or 2");
  o.output_per_rad_s = c.output_per_rad_s;
  o.bias_source = source == IMUCAL_GYRO_BIAS_FIRST_STILL     ? imucal::GyroBiasSource::first_still
                  : source == IMUCAL_GYRO_BIAS_LONGEST_STILL ? imucal::GyroBiasSource::longest_still
                                                             : imucal::GyroBiasSource::all_stills;
  o.bias_refinement = refinement == IMUCAL_GYRO_BIAS_FIXED ? imucal::GyroBiasRefinement::fixed
                      : refinement == IMUCAL_GYRO_BIAS_JOINT
                          ? imucal::GyroBiasRefinement::joint
                          : imucal::GyroBiasRefinement::automatic;
  o.max_gap_factor = c.max_gap_factor;
  o.min_rotation_deg = c.min_rotation_deg;
  o.max_function_evaluations = c.max_function_evaluations;
  o.tolerance = c.tolerance;
  o.estimate_g_sensitivity = c.estimate_g_sensitivity != 0;
  return IMUCAL_OK;
}

}  // namespace

extern "C" {

void imucal_gyro_multi_position_options_init(imucal_gyro_multi_position_options* o) {
  if (!o) return;
  const imucal::GyroMultiPositionOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->output_per_rad_s = d.output_per_rad_s;
  o->bias_source = IMUCAL_GYRO_BIAS_ALL_STILLS;
  o->bias_refinement = IMUCAL_GYRO_BIAS_AUTOMATIC;
  o->max_gap_factor = d.max_gap_factor;
  o->min_rotation_deg = d.min_rotation_deg;
  o->max_function_evaluations = d.max_function_evaluations;
  o->tolerance = d.tolerance;
  o->estimate_g_sensitivity = d.estimate_g_sensitivity ? 1 : 0;
}

imucal_status imucal_imu_multi_position_run(const imucal_recording_view* recording,
                                            const imucal_multi_position_options* accel,
                                            const imucal_gyro_multi_position_options* gyro,
                                            const imucal_still_options* still,
                                            imucal_imu_multi_position** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(recording, fn);
    IMUCAL_REQUIRE(out, fn);
    imucal::MultiPositionOptions ao;
    IMUCAL_TRY(multi_options_from(accel, ao, fn, "accel"));
    imucal::GyroMultiPositionOptions go;
    IMUCAL_TRY(gyro_options_from(gyro, go, fn));
    imucal::StillOptions so;
    IMUCAL_TRY(still_options_from(still, so, fn));
    imucal::Recording rec;
    IMUCAL_TRY(recording_from(recording, rec, fn));
    if (!rec.has_gyro())
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": recording->gyro is NULL (the gyroscope fit needs it)");
    auto r = imucal::calibrate_imu_multi_position(rec, ao, go, so);
    if (!r) return fail(fn, r.error());
    auto h = std::make_unique<imucal_imu_multi_position>();
    h->r = std::move(*r);
    for (const auto& w : h->r.accel.warnings) h->warnings.push_back("accelerometer: " + w);
    for (const auto& w : h->r.gyro.warnings) h->warnings.push_back("gyroscope: " + w);
    *out = h.release();
    return IMUCAL_OK;
  });
}

void imucal_imu_multi_position_destroy(imucal_imu_multi_position* result) { delete result; }

imucal_status imucal_imu_multi_position_calibration(const imucal_imu_multi_position* result,
                                                    imucal_triad triad, imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(out, fn);
    const int t = enum_value(triad);
    if (t == IMUCAL_TRIAD_ACCELEROMETER) return new_calibration(result->r.accel.calibration, out);
    if (t == IMUCAL_TRIAD_GYROSCOPE) return new_calibration(result->r.gyro.calibration, out);
    return fail(IMUCAL_ERR_OUT_OF_RANGE,
                std::string(fn) + ": triad " + std::to_string(t) +
                    " is not IMUCAL_TRIAD_ACCELEROMETER (0) or IMUCAL_TRIAD_GYROSCOPE (1)");
  });
}

imucal_status imucal_imu_multi_position_gyro_info(const imucal_imu_multi_position* result,
                                                  imucal_gyro_multi_position_info* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    const imucal::GyroMultiPositionResult& g = result->r.gyro;
    imucal_gyro_multi_position_info r{};
    for (int i = 0; i < 12; ++i) {
      r.parameters[i] = g.parameters(i);
      for (int j = 0; j < 12; ++j) r.covariance[12 * i + j] = g.uncertainty.covariance(i, j);
    }
    mat_to(g.uncertainty.S_sigma, r.S_sigma);
    vec_to(g.uncertainty.bias_sigma, r.bias_sigma);
    vec_to(g.uncertainty.bias_sigma_calibrated, r.bias_sigma_calibrated);
    vec_to(g.uncertainty.scale_sigma_ppm, r.scale_sigma_ppm);
    vec_to(g.uncertainty.axis_sigma_deg, r.axis_sigma_deg);
    vec_to(g.still_bias, r.still_bias);
    vec_to(g.still_noise_raw, r.still_noise_raw);
    r.bias_refined = g.bias_refined ? 1 : 0;
    r.noise_known = g.noise_known ? 1 : 0;
    r.reduced_chi2 = g.reduced_chi2;
    r.expected_reduced_chi2 = g.expected_reduced_chi2;
    r.rms_residual_deg = g.rms_residual_deg;
    r.initial_rms_residual_deg = g.initial_rms_residual_deg;
    vec_to(g.rotation_axis_spread, r.rotation_axis_spread);
    r.transition_count = g.transitions.size();
    r.transitions_used = g.transitions_used;
    r.still_intervals = result->r.detection.intervals.size();
    r.iterations = g.iterations;
    r.function_evaluations = g.function_evaluations;
    r.bias_source = g.bias_source.c_str();
    r.initialisation = g.initialisation.c_str();
    r.solver_status = g.solver_status.c_str();
    r.has_g_sensitivity = g.g_sensitivity ? 1 : 0;
    if (g.g_sensitivity) {
      mat_to(*g.g_sensitivity, r.g_sensitivity);
      mat_to(g.g_sensitivity_sigma, r.g_sensitivity_sigma);
    }
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_imu_multi_position_transition(const imucal_imu_multi_position* result,
                                                   size_t index, imucal_gyro_transition* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    IMUCAL_TRY(check_index(index, result->r.gyro.transitions.size(), fn, "transition"));
    const imucal::GyroTransition& t = result->r.gyro.transitions[index];
    imucal_gyro_transition r{};
    r.from_interval = t.from_interval;
    r.begin = t.begin;
    r.end = t.end;
    r.duration_s = t.duration_s;
    r.gravity_angle_deg = t.gravity_angle_deg;
    r.rotation_deg = t.rotation_deg;
    vec_to(t.axis, r.axis);
    r.residual_deg = t.residual_deg;
    r.initial_residual_deg = t.initial_residual_deg;
    r.used = t.used ? 1 : 0;
    r.note = t.note.c_str();
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_imu_multi_position_warning_count(const imucal_imu_multi_position* result,
                                                      size_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(count, fn);
    *count = result->warnings.size();
    return IMUCAL_OK;
  });
}

imucal_status imucal_imu_multi_position_warning(const imucal_imu_multi_position* result,
                                                size_t index, const char** text) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(text, fn);
    IMUCAL_TRY(check_index(index, result->warnings.size(), fn, "warning"));
    *text = result->warnings[index].c_str();
    return IMUCAL_OK;
  });
}

}  // extern "C"
