// The C API of the Ferraris calibration (accelerometer and gyroscope; ferraris.hpp).
#include <cmath>
#include <string>
#include <vector>

#include "capi_internal.hpp"

using namespace imucal_capi;

struct imucal_ferraris {
  imucal::FerrarisResult r;
  std::vector<std::string> warnings;
};

namespace {

imucal_status ferraris_options_from(const imucal_ferraris_options* user, imucal::FerrarisOptions& o,
                                    const char* fn) {
  imucal_ferraris_options c;
  imucal_ferraris_options_init(&c);
  IMUCAL_TRY(read_struct(user, c, fn, "options"));
  const int unit = enum_value(c.gyro_output_unit);
  if (unit == IMUCAL_GYRO_COUNTS)
    return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                std::string(fn) +
                    ": options->gyro_output_unit: a calibrated gyroscope is in "
                    "rad/s or deg/s, not counts");
  if (unit != IMUCAL_GYRO_RAD_PER_S && unit != IMUCAL_GYRO_DEG_PER_S)
    return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": options->gyro_output_unit " +
                                                 std::to_string(unit) +
                                                 " is not an imucal_gyro_unit");
  if (!(std::isfinite(c.gravity) && c.gravity > 0.0))
    return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                std::string(fn) + ": options->gravity must be finite and > 0");
  o.accel.gravity = c.gravity;
  o.rotation_angle_rad = c.rotation_angle_rad;
  o.gyro_output_unit = unit == IMUCAL_GYRO_DEG_PER_S ? imucal::GyroUnit::deg_per_s
                                                     : imucal::GyroUnit::rad_per_s;
  o.rate_hz = c.rate_hz;
  o.allow_reversed_rotation = c.allow_reversed_rotation != 0;
  o.nominal_gyro_sensitivity = c.nominal_gyro_sensitivity;
  o.angle_tolerance = c.angle_tolerance;
  o.max_off_axis_deg = c.max_off_axis_deg;
  o.gyro_full_scale = c.gyro_full_scale;
  o.min_pose_s = c.min_pose_s;
  return IMUCAL_OK;
}

}  // namespace

extern "C" {

void imucal_ferraris_options_init(imucal_ferraris_options* o) {
  if (!o) return;
  const imucal::FerrarisOptions d;
  *o = imucal_ferraris_options{};
  o->struct_size = sizeof *o;
  o->gravity = d.accel.gravity;
  o->rotation_angle_rad = d.rotation_angle_rad;
  o->gyro_output_unit = IMUCAL_GYRO_RAD_PER_S;
  o->rate_hz = d.rate_hz;
  o->allow_reversed_rotation = d.allow_reversed_rotation ? 1 : 0;
  o->nominal_gyro_sensitivity = d.nominal_gyro_sensitivity;
  o->angle_tolerance = d.angle_tolerance;
  o->max_off_axis_deg = d.max_off_axis_deg;
  o->gyro_full_scale = d.gyro_full_scale;
  o->min_pose_s = d.min_pose_s;
}

imucal_status imucal_ferraris_calibrate(const imucal_recording_view* recording,
                                        const size_t* sections,
                                        const imucal_ferraris_options* options,
                                        const imucal_still_options* still, imucal_ferraris** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(recording, fn);
    IMUCAL_REQUIRE(out, fn);
    imucal::FerrarisOptions o;
    IMUCAL_TRY(ferraris_options_from(options, o, fn));
    IMUCAL_TRY(still_options_from(still, o.still, fn));
    imucal::Recording rec;
    IMUCAL_TRY(recording_from(recording, rec, fn));
    auto r = [&]() -> imucal::Result<imucal::FerrarisResult> {
      if (!sections) return imucal::calibrate_ferraris(rec, o);
      imucal::FerrarisSections s;
      for (std::size_t i = 0; i < imucal::kFerrarisSections; ++i)
        s.range[i] = {sections[2 * i], sections[2 * i + 1]};
      return imucal::calibrate_ferraris(rec, s, o);
    }();
    if (!r) return fail(fn, r.error());
    auto h = std::make_unique<imucal_ferraris>();
    h->r = std::move(*r);
    h->warnings = h->r.warnings;
    h->warnings.insert(h->warnings.end(), h->r.accel.warnings.begin(), h->r.accel.warnings.end());
    *out = h.release();
    return IMUCAL_OK;
  });
}

void imucal_ferraris_destroy(imucal_ferraris* r) { delete r; }

imucal_status imucal_ferraris_accel_calibration(const imucal_ferraris* result,
                                                imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(out, fn);
    return new_calibration(result->r.accel.calibration, out);
  });
}

imucal_status imucal_ferraris_gyro_calibration(const imucal_ferraris* result,
                                               imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(out, fn);
    return new_calibration(result->r.gyro.triad, out);
  });
}

imucal_status imucal_ferraris_get_info(const imucal_ferraris* result, imucal_ferraris_info* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    const imucal::FerrarisResult& f = result->r;
    imucal_ferraris_info i{};
    mat_to(f.gyro.triad.S, i.gyro_S);
    vec_to(f.gyro.triad.b, i.gyro_bias);
    mat_to(f.gyro.g_sensitivity, i.g_sensitivity);
    mat_to(f.gyro_ferraris.R, i.gyro_ferraris_R);
    vec_to(f.gyro_ferraris.k, i.gyro_ferraris_k);
    mat_to(f.gyro_S_sigma, i.u_gyro_S);
    vec_to(f.gyro_bias_sigma, i.u_gyro_bias);
    mat_to(f.g_sensitivity_sigma, i.u_g_sensitivity);
    i.gyro_output_unit = f.gyro_output_unit == imucal::GyroUnit::deg_per_s ? IMUCAL_GYRO_DEG_PER_S
                                                                           : IMUCAL_GYRO_RAD_PER_S;
    i.sections_detected = f.sections_detected ? 1 : 0;
    for (std::size_t s = 0; s < imucal::kFerrarisSections; ++s) {
      i.sections[2 * s] = f.sections.range[s].first;
      i.sections[2 * s + 1] = f.sections.range[s].second;
    }
    i.has_nominal_angle = f.rotations[0].nominal_angle_deg.has_value() ? 1 : 0;
    for (std::size_t k = 0; k < 3; ++k) {
      vec_to(f.rotations[k].integral_raw, i.rotation_integral_raw + 3 * k);
      i.rotation_off_axis_deg[k] = f.rotations[k].off_axis_deg;
      i.rotation_duration_s[k] = f.rotations[k].duration_s;
      i.rotation_nominal_angle_deg[k] = f.rotations[k].nominal_angle_deg.value_or(0.0);
    }
    write_out(out, i);
    return IMUCAL_OK;
  });
}

imucal_status imucal_ferraris_apply_gyro(const imucal_ferraris* result, const double raw_gyro[3],
                                         const double accel_calibrated[3], double out[3]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(raw_gyro, fn);
    IMUCAL_REQUIRE(accel_calibrated, fn);
    IMUCAL_REQUIRE(out, fn);
    if (!all_finite(raw_gyro, 3) || !all_finite(accel_calibrated, 3))
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": raw_gyro or accel_calibrated is not finite");
    vec_to(result->r.gyro.apply(vec_from(raw_gyro), vec_from(accel_calibrated)), out);
    return IMUCAL_OK;
  });
}

imucal_status imucal_ferraris_warning_count(const imucal_ferraris* result, size_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(count, fn);
    *count = result->warnings.size();
    return IMUCAL_OK;
  });
}

imucal_status imucal_ferraris_warning(const imucal_ferraris* result, size_t index,
                                      const char** text) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(result, fn);
    IMUCAL_REQUIRE(text, fn);
    IMUCAL_TRY(check_index(index, result->warnings.size(), fn, "warning"));
    *text = result->warnings[index].c_str();
    return IMUCAL_OK;
  });
}

imucal_status imucal_ferraris_load_sections(const char* path, size_t sections[18]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(path, fn);
    IMUCAL_REQUIRE(sections, fn);
    auto s = imucal::load_ferraris_sections(path);
    if (!s) return fail(fn, s.error());
    for (std::size_t i = 0; i < imucal::kFerrarisSections; ++i) {
      sections[2 * i] = s->range[i].first;
      sections[2 * i + 1] = s->range[i].second;
    }
    return IMUCAL_OK;
  });
}

}  // extern "C"
