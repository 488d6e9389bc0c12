// The C API: every function catches everything and maps it to an imucal_status.
#include "capi_internal.hpp"

namespace imucal_capi {

namespace {
thread_local std::string g_last_error;
}  // namespace

const char* last_error() noexcept { return g_last_error.c_str(); }

imucal_status fail(imucal_status s, std::string message) {
  g_last_error = std::move(message);
  return s;
}

// imucal::ErrorCode and imucal_status share their numbers 0..7: the conversion below is a
// cast, pinned here enumerator by enumerator (a renumbering on either side fails to compile).
static_assert(static_cast<int>(imucal::ErrorCode::ok) == IMUCAL_OK, "ErrorCode::ok");
static_assert(static_cast<int>(imucal::ErrorCode::invalid_argument) == IMUCAL_ERR_INVALID_ARGUMENT,
              "ErrorCode::invalid_argument");
static_assert(static_cast<int>(imucal::ErrorCode::io) == IMUCAL_ERR_IO, "ErrorCode::io");
static_assert(static_cast<int>(imucal::ErrorCode::parse) == IMUCAL_ERR_PARSE, "ErrorCode::parse");
static_assert(static_cast<int>(imucal::ErrorCode::degenerate) == IMUCAL_ERR_DEGENERATE,
              "ErrorCode::degenerate");
static_assert(static_cast<int>(imucal::ErrorCode::not_converged) == IMUCAL_ERR_NOT_CONVERGED,
              "ErrorCode::not_converged");
static_assert(static_cast<int>(imucal::ErrorCode::out_of_range) == IMUCAL_ERR_OUT_OF_RANGE,
              "ErrorCode::out_of_range");
static_assert(static_cast<int>(imucal::ErrorCode::unsupported) == IMUCAL_ERR_UNSUPPORTED,
              "ErrorCode::unsupported");

namespace {
imucal_status to_status(imucal::ErrorCode code) {
  return static_cast<imucal_status>(static_cast<int>(code));
}
}  // namespace

imucal_status fail(const imucal::Error& e) { return fail(to_status(e.code), e.message); }

imucal_status fail(const char* fn, const imucal::Error& e) {
  return fail(to_status(e.code), std::string(fn) + ": " + e.message);
}

imucal_status check_struct_size(std::size_t struct_size, std::size_t min_size, const char* fn,
                                const char* what) {
  if (struct_size < min_size)
    return fail(IMUCAL_ERR_STRUCT_SIZE,
                std::string(fn) + ": " + what + "->struct_size is " + std::to_string(struct_size) +
                    ", smaller than the " + std::to_string(min_size) +
                    " bytes of its first version (set it to sizeof the struct, or call the "
                    "_init function)");
  return IMUCAL_OK;
}

imucal_status check_index(std::size_t index, std::size_t size, const char* fn, const char* what) {
  if (index >= size)
    return fail(IMUCAL_ERR_OUT_OF_RANGE,
                std::string(fn) + ": " + what + " " + std::to_string(index) +
                    " is out of range (there are " + std::to_string(size) + ")");
  return IMUCAL_OK;
}

}  // namespace imucal_capi

namespace {

using namespace imucal_capi;

template <typename T>
imucal_status apply_aos(const imucal_calibration* cal, const T* in, T* out, size_t n,
                        const char* fn) {
  IMUCAL_REQUIRE(cal, fn);
  IMUCAL_REQUIRE(in, fn);
  IMUCAL_REQUIRE(out, fn);
  if (n == 0) return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": n is 0");
  const Mat3& S = cal->cal.S;
  const Vec3& b = cal->cal.b;
  for (size_t i = 0; i < n; ++i) {
    const Vec3 x(static_cast<double>(in[3 * i]) - b.x(), static_cast<double>(in[3 * i + 1]) - b.y(),
                 static_cast<double>(in[3 * i + 2]) - b.z());
    const Vec3 y = S * x;
    out[3 * i] = static_cast<T>(y.x());
    out[3 * i + 1] = static_cast<T>(y.y());
    out[3 * i + 2] = static_cast<T>(y.z());
  }
  return IMUCAL_OK;
}

template <typename T>
imucal_status apply_soa(const imucal_calibration* cal, const T* x, const T* y, const T* z, T* ox,
                        T* oy, T* oz, size_t n, const char* fn) {
  IMUCAL_REQUIRE(cal, fn);
  IMUCAL_REQUIRE(x, fn);
  IMUCAL_REQUIRE(y, fn);
  IMUCAL_REQUIRE(z, fn);
  IMUCAL_REQUIRE(ox, fn);
  IMUCAL_REQUIRE(oy, fn);
  IMUCAL_REQUIRE(oz, fn);
  if (n == 0) return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": n is 0");
  const Mat3& S = cal->cal.S;
  const Vec3& b = cal->cal.b;
  for (size_t i = 0; i < n; ++i) {
    const Vec3 v =
        S *
        (Vec3(static_cast<double>(x[i]), static_cast<double>(y[i]), static_cast<double>(z[i])) - b);
    ox[i] = static_cast<T>(v.x());
    oy[i] = static_cast<T>(v.y());
    oz[i] = static_cast<T>(v.z());
  }
  return IMUCAL_OK;
}

}  // namespace

extern "C" {

unsigned imucal_version_number(void) { return static_cast<unsigned>(imucal::version_number()); }
const char* imucal_version_string(void) { return imucal::version_string(); }

const char* imucal_status_string(imucal_status s) {
  switch (enum_value(s)) {
    case IMUCAL_OK: return "ok";
    case IMUCAL_ERR_INVALID_ARGUMENT: return "invalid argument";
    case IMUCAL_ERR_IO: return "input/output error";
    case IMUCAL_ERR_PARSE: return "malformed input";
    case IMUCAL_ERR_DEGENERATE: return "degenerate data";
    case IMUCAL_ERR_NOT_CONVERGED: return "solver did not converge";
    case IMUCAL_ERR_OUT_OF_RANGE: return "out of range";
    case IMUCAL_ERR_UNSUPPORTED: return "unsupported";
    case IMUCAL_ERR_NULL_POINTER: return "null pointer";
    case IMUCAL_ERR_STRUCT_SIZE: return "wrong struct_size";
    case IMUCAL_ERR_OUT_OF_MEMORY: return "out of memory";
    case IMUCAL_ERR_INTERNAL: return "internal error";
  }
  return "unknown status";
}

const char* imucal_last_error_message(void) { return imucal_capi::last_error(); }

imucal_status imucal_calibration_create_identity(imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(out, fn);
    return new_calibration(imucal::TriadCalibration::identity(), out);
  });
}

imucal_status imucal_calibration_create(const double S[9], const double b[3],
                                        imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(S, fn);
    IMUCAL_REQUIRE(b, fn);
    IMUCAL_REQUIRE(out, fn);
    if (!all_finite(S, 9) || !all_finite(b, 3))
      return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": S or b is not finite");
    return new_calibration(imucal::TriadCalibration{mat_from(S), vec_from(b)}, out);
  });
}

void imucal_calibration_destroy(imucal_calibration* cal) { delete cal; }

imucal_status imucal_calibration_get(const imucal_calibration* cal, double S[9], double b[3]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(cal, fn);
    if (S) mat_to(cal->cal.S, S);
    if (b) vec_to(cal->cal.b, b);
    return IMUCAL_OK;
  });
}

imucal_status imucal_calibration_load(const char* path, imucal_triad triad,
                                      imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(path, fn);
    IMUCAL_REQUIRE(out, fn);
    auto f = imucal::load_calibration(path);
    if (!f) return fail(fn, f.error());
    const std::optional<imucal::CalibrationBlock>* blk = nullptr;
    const char* name = "";
    switch (enum_value(triad)) {
      case IMUCAL_TRIAD_ACCELEROMETER:
        blk = &f->accelerometer;
        name = "accelerometer";
        break;
      case IMUCAL_TRIAD_GYROSCOPE:
        blk = &f->gyroscope;
        name = "gyroscope";
        break;
      case IMUCAL_TRIAD_MAGNETOMETER:
        blk = &f->magnetometer;
        name = "magnetometer";
        break;
      default:
        return fail(IMUCAL_ERR_OUT_OF_RANGE,
                    std::string(fn) + ": triad " + std::to_string(enum_value(triad)) +
                        " is not accelerometer (0), gyroscope (1) or magnetometer (2)");
    }
    if (!blk->has_value())
      return fail(IMUCAL_ERR_OUT_OF_RANGE,
                  std::string(path) + ": the file has no " + name + " calibration");
    return new_calibration((*blk)->cal, out);
  });
}

namespace {

// The calibration file of imucal_calibration_save_json() and imucal_calibration_save():
// one block, `triad`; IMUCAL_OK or the status of a bad argument.
// `triad` by reference and read as int: no load of an out-of-range enum (UBSan).
imucal_status one_block_file(const char* fn, const imucal_calibration* cal,
                             const imucal_triad& triad, double gravity, const char* method,
                             imucal::CalibrationFile& f) {
  if (!(std::isfinite(gravity) && gravity > 0.0))
    return fail(
        IMUCAL_ERR_INVALID_ARGUMENT,
        std::string(fn) + ": gravity " + std::to_string(gravity) + " is not finite and > 0");
  imucal::CalibrationBlock blk{cal->cal, gravity, method ? method : ""};
  switch (enum_value(triad)) {
    case IMUCAL_TRIAD_ACCELEROMETER: f.accelerometer = blk; break;
    case IMUCAL_TRIAD_GYROSCOPE: f.gyroscope = blk; break;
    case IMUCAL_TRIAD_MAGNETOMETER: f.magnetometer = blk; break;
    default:
      return fail(
          IMUCAL_ERR_OUT_OF_RANGE,
          std::string(fn) + ": triad " + std::to_string(enum_value(triad)) + " is not 0, 1 or 2");
  }
  return IMUCAL_OK;
}

// imucal_calibration_save_json() and imucal_calibration_save(): the file of
// one block, `triad`, written by `save`.
imucal_status save_one_block(const char* fn, const imucal_calibration* cal, const char* path,
                             const imucal_triad& triad, double gravity, const char* method,
                             imucal::Status (*save)(const std::string&,
                                                    const imucal::CalibrationFile&)) {
  return guarded(fn, [&] {
    IMUCAL_REQUIRE(cal, fn);
    IMUCAL_REQUIRE(path, fn);
    imucal::CalibrationFile f;
    if (const imucal_status s = one_block_file(fn, cal, triad, gravity, method, f); s != IMUCAL_OK)
      return s;
    if (auto st = save(path, f); !st) return fail(fn, st.error());
    return IMUCAL_OK;
  });
}

}  // namespace

imucal_status imucal_calibration_save_json(const imucal_calibration* cal, const char* path,
                                           imucal_triad triad, double gravity, const char* method) {
  return save_one_block(__func__, cal, path, triad, gravity, method, imucal::save_calibration_json);
}

imucal_status imucal_calibration_save(const imucal_calibration* cal, const char* path,
                                      imucal_triad triad, double gravity, const char* method) {
  return save_one_block(__func__, cal, path, triad, gravity, method, imucal::save_calibration);
}

imucal_status imucal_calibration_save_csv(const imucal_calibration* cal, const char* path) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(cal, fn);
    IMUCAL_REQUIRE(path, fn);
    if (auto st = imucal::save_calibration_csv(path, cal->cal); !st) return fail(fn, st.error());
    return IMUCAL_OK;
  });
}

imucal_status imucal_calibration_apply(const imucal_calibration* cal, const double in[3],
                                       double out[3]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(cal, fn);
    IMUCAL_REQUIRE(in, fn);
    IMUCAL_REQUIRE(out, fn);
    vec_to(cal->cal.apply(vec_from(in)), out);
    return IMUCAL_OK;
  });
}

imucal_status imucal_calibration_apply_aos_f64(const imucal_calibration* cal, const double* in,
                                               double* out, size_t n) {
  return guarded(__func__, [&, fn = __func__] { return apply_aos(cal, in, out, n, fn); });
}
imucal_status imucal_calibration_apply_aos_f32(const imucal_calibration* cal, const float* in,
                                               float* out, size_t n) {
  return guarded(__func__, [&, fn = __func__] { return apply_aos(cal, in, out, n, fn); });
}
imucal_status imucal_calibration_apply_soa_f64(const imucal_calibration* cal, const double* x,
                                               const double* y, const double* z, double* ox,
                                               double* oy, double* oz, size_t n) {
  return guarded(__func__,
                 [&, fn = __func__] { return apply_soa(cal, x, y, z, ox, oy, oz, n, fn); });
}
imucal_status imucal_calibration_apply_soa_f32(const imucal_calibration* cal, const float* x,
                                               const float* y, const float* z, float* ox, float* oy,
                                               float* oz, size_t n) {
  return guarded(__func__,
                 [&, fn = __func__] { return apply_soa(cal, x, y, z, ox, oy, oz, n, fn); });
}

imucal_status imucal_calibration_inverse(const imucal_calibration* cal, imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(cal, fn);
    IMUCAL_REQUIRE(out, fn);
    auto inv = cal->cal.inverse();
    if (!inv) return fail(fn, inv.error());
    return new_calibration(*inv, out);
  });
}

imucal_status imucal_calibration_to_imu_tk(const imucal_calibration* cal, double T[9], double k[3],
                                           double b[3], double frame_rotation[9]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(cal, fn);
    IMUCAL_REQUIRE(T, fn);
    IMUCAL_REQUIRE(k, fn);
    IMUCAL_REQUIRE(b, fn);
    Mat3 Q;
    auto f = imucal::to_imu_tk(cal->cal, &Q);
    if (!f) return fail(fn, f.error());
    mat_to(f->T, T);
    vec_to(f->k, k);
    vec_to(f->b, b);
    if (frame_rotation) mat_to(Q, frame_rotation);
    return IMUCAL_OK;
  });
}

imucal_status imucal_calibration_to_ferraris(const imucal_calibration* cal, double R[9],
                                             double k[3], double b[3]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(cal, fn);
    IMUCAL_REQUIRE(R, fn);
    IMUCAL_REQUIRE(k, fn);
    IMUCAL_REQUIRE(b, fn);
    auto f = imucal::to_ferraris(cal->cal);
    if (!f) return fail(fn, f.error());
    mat_to(f->R, R);
    vec_to(f->k, k);
    vec_to(f->b, b);
    return IMUCAL_OK;
  });
}

imucal_status imucal_calibration_from_ferraris(const double R[9], const double k[3],
                                               const double b[3], imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(R, fn);
    IMUCAL_REQUIRE(k, fn);
    IMUCAL_REQUIRE(b, fn);
    IMUCAL_REQUIRE(out, fn);
    auto c = imucal::from_ferraris(imucal::FerrarisForm{mat_from(R), vec_from(k), vec_from(b)});
    if (!c) return fail(fn, c.error());
    return new_calibration(*c, out);
  });
}

imucal_status imucal_block_stats_compute(const double* xyz, size_t n, imucal_block_stats* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(xyz, fn);
    IMUCAL_REQUIRE(out, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    if (n == 0) return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": n is 0");
    imucal::RunningStats acc;
    for (size_t i = 0; i < n; ++i) {
      const Vec3 v(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
      if (!v.allFinite())
        return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                    std::string(fn) + ": sample " + std::to_string(i) + " is not finite");
      acc.push(v);
    }
    const imucal::BlockStats s = acc.stats();
    imucal_block_stats r{};
    r.count = s.count;
    vec_to(s.mean, r.mean);
    vec_to(s.min, r.min);
    vec_to(s.max, r.max);
    vec_to(s.std, r.std);
    vec_to(s.u_a, r.u_a);
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_bias_three_pose(const double m[9], double bias[3]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(m, fn);
    IMUCAL_REQUIRE(bias, fn);
    auto b =
        imucal::bias_three_pose(std::array<Vec3, 3>{vec_from(m), vec_from(m + 3), vec_from(m + 6)});
    if (!b) return fail(fn, b.error());
    vec_to(b->bias, bias);
    return IMUCAL_OK;
  });
}

imucal_status imucal_bias_six_position(const double m[18], double bias[3]) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(m, fn);
    IMUCAL_REQUIRE(bias, fn);
    std::array<Vec3, 6> means;
    for (int j = 0; j < 6; ++j) means[static_cast<std::size_t>(j)] = vec_from(m + 3 * j);
    auto b = imucal::bias_six_position(means);
    if (!b) return fail(fn, b.error());
    vec_to(b->bias, bias);
    return IMUCAL_OK;
  });
}

void imucal_gram_schmidt_options_init(imucal_gram_schmidt_options* o) {
  if (!o) return;
  const imucal::GramSchmidtOptions d;
  o->struct_size = sizeof(*o);
  o->gravity = d.gravity;
  o->input_gravity = d.input_gravity.value_or(0.0);
  o->magnitude_tolerance = d.magnitude_tolerance;
  o->max_pose_error_deg = d.max_pose_error_deg;
  o->min_pose_separation_deg = d.min_pose_separation_deg;
}

imucal_status imucal_gram_schmidt_calibrate(const double m[9], const double bias[3],
                                            const imucal_gram_schmidt_options* options,
                                            imucal_calibration** out,
                                            imucal_gram_schmidt_info* info) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(m, fn);
    IMUCAL_REQUIRE(out, fn);
    imucal_gram_schmidt_options o;
    imucal_gram_schmidt_options_init(&o);
    IMUCAL_TRY(read_struct(options, o, fn, "options"));
    if (info) IMUCAL_TRY(check_out(info, fn, "info"));
    imucal::GramSchmidtOptions go;
    go.gravity = o.gravity;
    go.input_gravity = unset_if_zero(o.input_gravity);
    go.magnitude_tolerance = o.magnitude_tolerance;
    go.max_pose_error_deg = o.max_pose_error_deg;
    go.min_pose_separation_deg = o.min_pose_separation_deg;
    const std::array<Vec3, 3> means{vec_from(m), vec_from(m + 3), vec_from(m + 6)};
    auto r = bias ? imucal::calibrate_gram_schmidt(means, vec_from(bias), go)
                  : imucal::calibrate_gram_schmidt(means, go);
    if (!r) return fail(fn, r.error());
    if (info) {
      imucal_gram_schmidt_info gi{};
      vec_to(r->calibration.b, gi.bias);
      mat_to(r->Q, gi.mounting_rotation);
      vec_to(r->mounting_rpy_rad, gi.mounting_rpy_rad);
      gi.mounting_angle_rad = r->mounting_angle_rad;
      vec_to(r->axis_angles_before_rad, gi.axis_angles_before_rad);
      vec_to(r->axis_angles_after_rad, gi.axis_angles_after_rad);
      vec_to(r->pose_error_before_rad, gi.pose_error_before_rad);
      write_out(info, gi);
    }
    return new_calibration(r->calibration, out);
  });
}

imucal_status imucal_tilt_from_accel(const double accel[3], imucal_tilt* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(accel, fn);
    IMUCAL_REQUIRE(out, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    auto t = imucal::tilt_from_accel(vec_from(accel));
    if (!t) return fail(fn, t.error());
    imucal_tilt r{};
    vec_to(t->up, r.up);
    r.magnitude = t->magnitude;
    vec_to(t->axis_to_vertical_rad, r.axis_to_vertical_rad);
    r.roll_rad = t->roll_rad;
    r.pitch_rad = t->pitch_rad;
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_inclination_between(const double a[3], const double b[3], double* out_rad) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(a, fn);
    IMUCAL_REQUIRE(b, fn);
    IMUCAL_REQUIRE(out_rad, fn);
    auto r = imucal::inclination_between(vec_from(a), vec_from(b));
    if (!r) return fail(fn, r.error());
    *out_rad = *r;
    return IMUCAL_OK;
  });
}

}  // extern "C"
