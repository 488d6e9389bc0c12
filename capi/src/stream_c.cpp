// The C API of the stream applier (imucal::StreamApplier).
//
// The apply functions are hot paths: on success they run the checks below (no string is
// built), the C++ call (which does not allocate) and the exception guard, whose try block
// costs nothing unless something throws (table-based unwinding). Messages are only built on
// failure.
#include "capi_internal.hpp"

using namespace imucal_capi;

struct imucal_stream_applier {
  imucal::StreamApplier a;
};

namespace {

imucal_status triad_from(const imucal_triad& triad, const char* fn, imucal::Triad& out) {
  const int t = enum_value(triad);
  if (t < 0 || t > 2)
    return fail(IMUCAL_ERR_OUT_OF_RANGE,
                std::string(fn) + ": triad " + std::to_string(t) +
                    " is not accelerometer (0), gyroscope (1) or magnetometer (2)");
  out = static_cast<imucal::Triad>(t);
  return IMUCAL_OK;
}

imucal_status sensor_in_range(const imucal_stream_applier* applier, std::size_t sensor,
                              const char* fn) {
  const std::size_t n = applier->a.sensor_count();
  if (sensor >= n)
    return fail(IMUCAL_ERR_OUT_OF_RANGE, std::string(fn) + ": sensor index " +
                                             std::to_string(sensor) +
                                             " is unknown (the applier holds " + std::to_string(n) +
                                             " sensors, indices 0.." + std::to_string(n - 1) + ")");
  return IMUCAL_OK;
}

inline imucal_status status_of(const imucal::Status& st, const char* fn) {
  return st.ok() ? IMUCAL_OK : fail(fn, st.error());
}

template <typename T>
imucal_status apply_one(const imucal_stream_applier* applier, std::size_t sensor,
                        const imucal_triad& triad, const T* in, T* out, const char* fn) {
  IMUCAL_REQUIRE(applier, fn);
  IMUCAL_REQUIRE(in, fn);
  IMUCAL_REQUIRE(out, fn);
  imucal::Triad t;
  IMUCAL_TRY(triad_from(triad, fn, t));
  return status_of(applier->a.apply(sensor, t, in, out), fn);
}

template <typename T>
imucal_status apply_aos(const imucal_stream_applier* applier, std::size_t sensor,
                        const imucal_triad& triad, const T* in, T* out, std::size_t n,
                        const char* fn) {
  IMUCAL_REQUIRE(applier, fn);
  IMUCAL_REQUIRE(in, fn);
  IMUCAL_REQUIRE(out, fn);
  IMUCAL_REQUIRE_N(n, fn);
  imucal::Triad t;
  IMUCAL_TRY(triad_from(triad, fn, t));
  return status_of(applier->a.apply_aos(sensor, t, in, out, n), fn);
}

template <typename T>
imucal_status apply_soa(const imucal_stream_applier* applier, std::size_t sensor,
                        const imucal_triad& triad, const T* x, const T* y, const T* z, T* out_x,
                        T* out_y, T* out_z, std::size_t n, const char* fn) {
  IMUCAL_REQUIRE(applier, fn);
  IMUCAL_REQUIRE(x, fn);
  IMUCAL_REQUIRE(y, fn);
  IMUCAL_REQUIRE(z, fn);
  IMUCAL_REQUIRE(out_x, fn);
  IMUCAL_REQUIRE(out_y, fn);
  IMUCAL_REQUIRE(out_z, fn);
  IMUCAL_REQUIRE_N(n, fn);
  imucal::Triad t;
  IMUCAL_TRY(triad_from(triad, fn, t));
  return status_of(applier->a.apply_soa(sensor, t, imucal::Soa3<const T>{x, y, z},
                                        imucal::Soa3<T>{out_x, out_y, out_z}, n),
                   fn);
}

template <typename T>
imucal_status apply_strided(const imucal_stream_applier* applier, std::size_t sensor,
                            const imucal_triad& triad, const T* in, std::size_t in_stride, T* out,
                            std::size_t out_stride, std::size_t n, const char* fn) {
  IMUCAL_REQUIRE(applier, fn);
  IMUCAL_REQUIRE(in, fn);
  IMUCAL_REQUIRE(out, fn);
  IMUCAL_REQUIRE_N(n, fn);
  imucal::Triad t;
  IMUCAL_TRY(triad_from(triad, fn, t));
  return status_of(applier->a.apply_strided(sensor, t, in, in_stride, out, out_stride, n), fn);
}

template <typename T>
imucal_status apply_frames(const imucal_stream_applier* applier, const imucal_triad& triad,
                           const T* in, T* out, std::size_t frames, const char* fn) {
  IMUCAL_REQUIRE(applier, fn);
  IMUCAL_REQUIRE(in, fn);
  IMUCAL_REQUIRE(out, fn);
  IMUCAL_REQUIRE_N(frames, fn);
  imucal::Triad t;
  IMUCAL_TRY(triad_from(triad, fn, t));
  return status_of(applier->a.apply_frames(t, in, out, frames), fn);
}

}  // namespace

extern "C" {

const char* imucal_simd_level_name(imucal_simd_level level) {
  const int l = enum_value(level);
  return l >= 0 && l <= IMUCAL_SIMD_AVX512 ? imucal::to_string(static_cast<imucal::SimdLevel>(l))
                                           : "?";
}

int imucal_simd_level_supported(imucal_simd_level level) {
  const int l = enum_value(level);
  return l >= 0 && l <= IMUCAL_SIMD_AVX512 &&
                 imucal::simd_level_supported(static_cast<imucal::SimdLevel>(l))
             ? 1
             : 0;
}

imucal_simd_level imucal_simd_level_best(void) {
  return static_cast<imucal_simd_level>(static_cast<int>(imucal::best_simd_level()));
}

void imucal_stream_applier_options_init(imucal_stream_applier_options* o) {
  if (!o) return;
  const imucal::StreamApplierOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->non_finite = static_cast<int>(d.non_finite);
  o->replacement = d.replacement;
  o->simd = static_cast<int>(d.simd);
  o->streaming_store_bytes = d.streaming_store_bytes;
}

imucal_status imucal_stream_applier_create(size_t sensor_count,
                                           const imucal_stream_applier_options* options,
                                           imucal_stream_applier** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(out, fn);
    imucal_stream_applier_options c;
    imucal_stream_applier_options_init(&c);
    IMUCAL_TRY(read_struct(options, c, fn, "options"));
    if (sensor_count == 0)
      return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": sensor_count is 0");
    if (c.non_finite != IMUCAL_NON_FINITE_PROPAGATE && c.non_finite != IMUCAL_NON_FINITE_REPLACE)
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": options->non_finite " + std::to_string(c.non_finite) +
                      " is not IMUCAL_NON_FINITE_PROPAGATE (0) or IMUCAL_NON_FINITE_REPLACE (1)");
    if (!std::isfinite(c.replacement))
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": options->replacement is not finite");
    if (c.simd < IMUCAL_SIMD_AUTOMATIC || c.simd > IMUCAL_SIMD_AVX512)
      return fail(IMUCAL_ERR_INVALID_ARGUMENT,
                  std::string(fn) + ": options->simd " + std::to_string(c.simd) +
                      " is not automatic (0), portable (1) or avx2 (2)");
    imucal::StreamApplierOptions o;
    o.non_finite = static_cast<imucal::NonFinitePolicy>(c.non_finite);
    o.replacement = c.replacement;
    o.simd = static_cast<imucal::SimdLevel>(c.simd);
    o.streaming_store_bytes = c.streaming_store_bytes;
    auto a = imucal::StreamApplier::create(sensor_count, o);
    if (!a) return fail(fn, a.error());
    *out = new imucal_stream_applier{std::move(*a)};
    return IMUCAL_OK;
  });
}

void imucal_stream_applier_destroy(imucal_stream_applier* applier) { delete applier; }

imucal_status imucal_stream_applier_sensor_count(const imucal_stream_applier* applier,
                                                 size_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    IMUCAL_REQUIRE(count, fn);
    *count = applier->a.sensor_count();
    return IMUCAL_OK;
  });
}

imucal_status imucal_stream_applier_simd_level(const imucal_stream_applier* applier,
                                               imucal_simd_level* level) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    IMUCAL_REQUIRE(level, fn);
    *level = static_cast<imucal_simd_level>(static_cast<int>(applier->a.simd_level()));
    return IMUCAL_OK;
  });
}

imucal_status imucal_stream_applier_get_options(const imucal_stream_applier* applier,
                                                imucal_stream_applier_options* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    const imucal::StreamApplierOptions& o = applier->a.options();
    imucal_stream_applier_options r;
    imucal_stream_applier_options_init(&r);
    r.non_finite = static_cast<int>(o.non_finite);
    r.replacement = o.replacement;
    r.simd = static_cast<int>(applier->a.simd_level());
    r.streaming_store_bytes = o.streaming_store_bytes;
    write_out(out, r);
    return IMUCAL_OK;
  });
}

imucal_status imucal_stream_applier_set_calibration(imucal_stream_applier* applier, size_t sensor,
                                                    imucal_triad triad,
                                                    const imucal_calibration* cal) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    IMUCAL_REQUIRE(cal, fn);
    imucal::Triad t;
    IMUCAL_TRY(triad_from(triad, fn, t));
    return status_of(applier->a.set_calibration(sensor, t, cal->cal), fn);
  });
}

imucal_status imucal_stream_applier_clear_calibration(imucal_stream_applier* applier, size_t sensor,
                                                      imucal_triad triad) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    imucal::Triad t;
    IMUCAL_TRY(triad_from(triad, fn, t));
    return status_of(applier->a.clear_calibration(sensor, t), fn);
  });
}

imucal_status imucal_stream_applier_get_calibration(const imucal_stream_applier* applier,
                                                    size_t sensor, imucal_triad triad,
                                                    imucal_calibration** out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    IMUCAL_REQUIRE(out, fn);
    imucal::Triad t;
    IMUCAL_TRY(triad_from(triad, fn, t));
    auto c = applier->a.calibration(sensor, t);
    if (!c) return fail(fn, c.error());
    return new_calibration(*c, out);
  });
}

imucal_status imucal_stream_applier_apply_f64(const imucal_stream_applier* applier, size_t sensor,
                                              imucal_triad triad, const double in[3],
                                              double out[3]) {
  return guarded(__func__,
                 [&, fn = __func__] { return apply_one(applier, sensor, triad, in, out, fn); });
}

imucal_status imucal_stream_applier_apply_f32(const imucal_stream_applier* applier, size_t sensor,
                                              imucal_triad triad, const float in[3], float out[3]) {
  return guarded(__func__,
                 [&, fn = __func__] { return apply_one(applier, sensor, triad, in, out, fn); });
}

imucal_status imucal_stream_applier_apply_aos_f64(const imucal_stream_applier* applier,
                                                  size_t sensor, imucal_triad triad,
                                                  const double* in, double* out, size_t n) {
  return guarded(__func__,
                 [&, fn = __func__] { return apply_aos(applier, sensor, triad, in, out, n, fn); });
}

imucal_status imucal_stream_applier_apply_aos_f32(const imucal_stream_applier* applier,
                                                  size_t sensor, imucal_triad triad,
                                                  const float* in, float* out, size_t n) {
  return guarded(__func__,
                 [&, fn = __func__] { return apply_aos(applier, sensor, triad, in, out, n, fn); });
}

imucal_status imucal_stream_applier_apply_soa_f64(const imucal_stream_applier* applier,
                                                  size_t sensor, imucal_triad triad,
                                                  const double* x, const double* y, const double* z,
                                                  double* out_x, double* out_y, double* out_z,
                                                  size_t n) {
  return guarded(__func__, [&, fn = __func__] {
    return apply_soa(applier, sensor, triad, x, y, z, out_x, out_y, out_z, n, fn);
  });
}

imucal_status imucal_stream_applier_apply_soa_f32(const imucal_stream_applier* applier,
                                                  size_t sensor, imucal_triad triad, const float* x,
                                                  const float* y, const float* z, float* out_x,
                                                  float* out_y, float* out_z, size_t n) {
  return guarded(__func__, [&, fn = __func__] {
    return apply_soa(applier, sensor, triad, x, y, z, out_x, out_y, out_z, n, fn);
  });
}

imucal_status imucal_stream_applier_apply_strided_f64(const imucal_stream_applier* applier,
                                                      size_t sensor, imucal_triad triad,
                                                      const double* in, size_t in_stride_bytes,
                                                      double* out, size_t out_stride_bytes,
                                                      size_t n) {
  return guarded(__func__, [&, fn = __func__] {
    return apply_strided(applier, sensor, triad, in, in_stride_bytes, out, out_stride_bytes, n, fn);
  });
}

imucal_status imucal_stream_applier_apply_strided_f32(const imucal_stream_applier* applier,
                                                      size_t sensor, imucal_triad triad,
                                                      const float* in, size_t in_stride_bytes,
                                                      float* out, size_t out_stride_bytes,
                                                      size_t n) {
  return guarded(__func__, [&, fn = __func__] {
    return apply_strided(applier, sensor, triad, in, in_stride_bytes, out, out_stride_bytes, n, fn);
  });
}

imucal_status imucal_stream_applier_apply_frames_f64(const imucal_stream_applier* applier,
                                                     imucal_triad triad, const double* in,
                                                     double* out, size_t frames) {
  return guarded(__func__,
                 [&, fn = __func__] { return apply_frames(applier, triad, in, out, frames, fn); });
}

imucal_status imucal_stream_applier_apply_frames_f32(const imucal_stream_applier* applier,
                                                     imucal_triad triad, const float* in,
                                                     float* out, size_t frames) {
  return guarded(__func__,
                 [&, fn = __func__] { return apply_frames(applier, triad, in, out, frames, fn); });
}

imucal_status imucal_stream_applier_non_finite_count(const imucal_stream_applier* applier,
                                                     size_t sensor, imucal_triad triad,
                                                     uint64_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    IMUCAL_REQUIRE(count, fn);
    imucal::Triad t;
    IMUCAL_TRY(triad_from(triad, fn, t));
    IMUCAL_TRY(sensor_in_range(applier, sensor, fn));
    *count = applier->a.non_finite_count(sensor, t);
    return IMUCAL_OK;
  });
}

imucal_status imucal_stream_applier_non_finite_count_sensor(const imucal_stream_applier* applier,
                                                            size_t sensor, uint64_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    IMUCAL_REQUIRE(count, fn);
    IMUCAL_TRY(sensor_in_range(applier, sensor, fn));
    *count = applier->a.non_finite_count(sensor);
    return IMUCAL_OK;
  });
}

imucal_status imucal_stream_applier_reset_non_finite_counts(imucal_stream_applier* applier) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(applier, fn);
    applier->a.reset_non_finite_counts();
    return IMUCAL_OK;
  });
}

}  // extern "C"
