// StreamApplier: calibration slots (sequence locks), kernel dispatch,
// argument checks and the non-finite scan.
#include "imucal/stream_applier.hpp"

#include <cmath>
#include <string>
#include <thread>

#include "stream_applier_kernels.hpp"

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define IMUCAL_SPIN_PAUSE() _mm_pause()
#else
#define IMUCAL_SPIN_PAUSE() std::this_thread::yield()
#endif

namespace imucal {

namespace detail {

// One (sensor, triad) calibration behind a sequence lock. Every shared field
// is an atomic: the readers' copies are ordered by acquire loads and the
// sequence check, the writer's stores by release stores, so there is no data
// race in the C++ sense (ThreadSanitizer sees none) and no torn copy is ever
// used.
struct alignas(64) StreamSlot {
  std::atomic<std::uint32_t> seq{0};      // odd while a writer updates the slot
  std::atomic<std::uint32_t> present{0};  // 1 when a calibration is set
  std::atomic<double> d[12];              // column k of S at 4k..4k+2 (4k+3 unused)
  std::atomic<double> dc[3];
  std::atomic<float> f[12];
  std::atomic<float> fc[3];
  std::atomic<double> b[3];               // the bias as given (for calibration())

  StreamSlot() {
    for (auto& v : d) v.store(0.0, std::memory_order_relaxed);
    for (auto& v : dc) v.store(0.0, std::memory_order_relaxed);
    for (auto& v : f) v.store(0.0f, std::memory_order_relaxed);
    for (auto& v : fc) v.store(0.0f, std::memory_order_relaxed);
    for (auto& v : b) v.store(0.0, std::memory_order_relaxed);
  }
};

}  // namespace detail

namespace {

using detail::StreamCoeffs;
using detail::StreamSlot;

template <typename T>
struct SlotArrays;
template <>
struct SlotArrays<double> {
  static const std::atomic<double>* s(const StreamSlot& sl) { return sl.d; }
  static const std::atomic<double>* c(const StreamSlot& sl) { return sl.dc; }
};
template <>
struct SlotArrays<float> {
  static const std::atomic<float>* s(const StreamSlot& sl) { return sl.f; }
  static const std::atomic<float>* c(const StreamSlot& sl) { return sl.fc; }
};

// Writer side: take the slot (sequence even -> odd), serialising writers.
std::uint32_t lock_slot(StreamSlot& sl) {
  for (;;) {
    std::uint32_t s = sl.seq.load(std::memory_order_relaxed);
    if ((s & 1u) == 0 &&
        sl.seq.compare_exchange_weak(s, s + 1, std::memory_order_acq_rel, std::memory_order_relaxed))
      return s + 1;
    std::this_thread::yield();
  }
}

Error bad_sensor(std::size_t sensor, std::size_t count) {
  return make_error(ErrorCode::out_of_range,
                    "StreamApplier: sensor index " + std::to_string(sensor) +
                        " is unknown (the applier holds " + std::to_string(count) +
                        " sensors, indices 0.." + std::to_string(count - 1) + ")");
}

Error no_calibration(std::size_t sensor, Triad triad) {
  return make_error(ErrorCode::out_of_range, "StreamApplier: sensor " + std::to_string(sensor) +
                                                 " has no " + to_string(triad) +
                                                 " calibration (call set_calibration() first)");
}

Error bad_triad() {
  return make_error(ErrorCode::invalid_argument, "StreamApplier: the triad is not a Triad value");
}

Error null_pointer(const char* fn, const char* what) {
  return make_error(ErrorCode::invalid_argument,
                    std::string("StreamApplier::") + fn + ": " + what + " is null");
}

// Exact scan of n samples whose components are at x[i*step], y[i*step],
// z[i*step]: counts the non-finite ones and replaces them when asked.
template <typename T>
std::uint64_t scan_non_finite(T* x, T* y, T* z, std::size_t step, std::size_t n, bool replace,
                              T repl) {
  std::uint64_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t o = i * step;
    if (std::isfinite(x[o]) && std::isfinite(y[o]) && std::isfinite(z[o])) continue;
    ++count;
    if (replace) x[o] = y[o] = z[o] = repl;
  }
  return count;
}

// The kernels of one precision.
template <typename T>
struct Kern;
template <>
struct Kern<double> {
  static auto one(const detail::StreamKernels& k) { return k.one_d; }
  static auto aos(const detail::StreamKernels& k) { return k.aos_d; }
  static auto soa(const detail::StreamKernels& k) { return k.soa_d; }
  static auto strided(const detail::StreamKernels& k) { return k.strided_d; }
  static auto frames(const detail::StreamKernels& k) { return k.frames_d; }
};
template <>
struct Kern<float> {
  static auto one(const detail::StreamKernels& k) { return k.one_f; }
  static auto aos(const detail::StreamKernels& k) { return k.aos_f; }
  static auto soa(const detail::StreamKernels& k) { return k.soa_f; }
  static auto strided(const detail::StreamKernels& k) { return k.strided_f; }
  static auto frames(const detail::StreamKernels& k) { return k.frames_f; }
};

// Sensors whose coefficients apply_frames() copies to the stack at a time.
constexpr std::size_t kFrameBlock = 32;

}  // namespace

const char* to_string(Triad t) noexcept {
  switch (t) {
    case Triad::accelerometer: return "accelerometer";
    case Triad::gyroscope: return "gyroscope";
    case Triad::magnetometer: return "magnetometer";
  }
  return "unknown triad";
}

const char* to_string(SimdLevel s) noexcept {
  switch (s) {
    case SimdLevel::automatic: return "automatic";
    case SimdLevel::portable: return "portable";
    case SimdLevel::avx2: return "avx2";
  }
  return "unknown";
}

bool simd_level_supported(SimdLevel s) noexcept {
  switch (s) {
    case SimdLevel::automatic:
    case SimdLevel::portable: return true;
    case SimdLevel::avx2: return detail::stream_kernels_avx2() != nullptr && detail::cpu_has_avx2_fma();
  }
  return false;
}

SimdLevel best_simd_level() noexcept {
  return simd_level_supported(SimdLevel::avx2) ? SimdLevel::avx2 : SimdLevel::portable;
}

Result<StreamApplier> StreamApplier::create(std::size_t sensor_count,
                                            const StreamApplierOptions& options) {
  if (sensor_count == 0)
    return make_error(ErrorCode::invalid_argument, "StreamApplier::create: sensor_count is 0");
  if (!std::isfinite(options.replacement))
    return make_error(ErrorCode::invalid_argument,
                      "StreamApplier::create: StreamApplierOptions::replacement must be finite");
  if (options.non_finite != NonFinitePolicy::propagate &&
      options.non_finite != NonFinitePolicy::replace)
    return make_error(ErrorCode::invalid_argument,
                      "StreamApplier::create: unknown StreamApplierOptions::non_finite policy");
  SimdLevel level = options.simd == SimdLevel::automatic ? best_simd_level() : options.simd;
  if (level != SimdLevel::portable && level != SimdLevel::avx2)
    return make_error(ErrorCode::invalid_argument,
                      "StreamApplier::create: unknown StreamApplierOptions::simd level");
  if (!simd_level_supported(level))
    return make_error(ErrorCode::unsupported, std::string("StreamApplier::create: the ") +
                                                  to_string(level) +
                                                  " kernel does not run on this CPU or build");
  StreamApplier a;
  a.sensors_ = sensor_count;
  a.level_ = level;
  a.opt_ = options;
  a.opt_.simd = level;
  a.kernels_ = level == SimdLevel::avx2 ? detail::stream_kernels_avx2()
                                        : &detail::stream_kernels_portable();
  a.slots_ = std::make_unique<StreamSlot[]>(sensor_count * kTriadCount);
  a.non_finite_ = std::make_unique<std::atomic<std::uint64_t>[]>(sensor_count * kTriadCount);
  for (std::size_t i = 0; i < sensor_count * kTriadCount; ++i)
    a.non_finite_[i].store(0, std::memory_order_relaxed);
  return a;
}

StreamApplier::StreamApplier(StreamApplier&& o) noexcept = default;
StreamApplier& StreamApplier::operator=(StreamApplier&& o) noexcept = default;
StreamApplier::~StreamApplier() = default;

Status StreamApplier::set_calibration(std::size_t sensor, Triad triad,
                                      const TriadCalibration& cal) {
  if (sensor >= sensors_) return bad_sensor(sensor, sensors_);
  if (static_cast<std::size_t>(triad) >= kTriadCount) return bad_triad();
  if (!cal.is_finite())
    return make_error(ErrorCode::invalid_argument,
                      "StreamApplier::set_calibration: sensor " + std::to_string(sensor) + " " +
                          to_string(triad) + " calibration has a non-finite value");
  // c = S b, rounded once from long double.
  double c[3];
  for (int r = 0; r < 3; ++r) {
    long double s = 0.0L;
    for (int k = 0; k < 3; ++k)
      s += static_cast<long double>(cal.S(r, k)) * static_cast<long double>(cal.b[k]);
    c[r] = static_cast<double>(s);
  }
  StreamSlot& sl = slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)];
  const std::uint32_t s = lock_slot(sl);
  constexpr auto rel = std::memory_order_release;
  for (int k = 0; k < 3; ++k)
    for (int r = 0; r < 3; ++r) {
      sl.d[4 * k + r].store(cal.S(r, k), rel);
      sl.f[4 * k + r].store(static_cast<float>(cal.S(r, k)), rel);
    }
  for (int r = 0; r < 3; ++r) {
    sl.dc[r].store(c[r], rel);
    sl.fc[r].store(static_cast<float>(c[r]), rel);
    sl.b[r].store(cal.b[r], rel);
  }
  sl.present.store(1, rel);
  sl.seq.store(s + 1, std::memory_order_release);
  return {};
}

Status StreamApplier::clear_calibration(std::size_t sensor, Triad triad) {
  if (sensor >= sensors_) return bad_sensor(sensor, sensors_);
  if (static_cast<std::size_t>(triad) >= kTriadCount) return bad_triad();
  StreamSlot& sl = slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)];
  const std::uint32_t s = lock_slot(sl);
  sl.present.store(0, std::memory_order_release);
  sl.seq.store(s + 1, std::memory_order_release);
  return {};
}

Result<TriadCalibration> StreamApplier::calibration(std::size_t sensor, Triad triad) const {
  if (sensor >= sensors_) return bad_sensor(sensor, sensors_);
  if (static_cast<std::size_t>(triad) >= kTriadCount) return bad_triad();
  const StreamSlot& sl = slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)];
  TriadCalibration cal;
  std::uint32_t present = 0;
  for (;;) {
    const std::uint32_t s1 = sl.seq.load(std::memory_order_acquire);
    if (s1 & 1u) {
      IMUCAL_SPIN_PAUSE();
      continue;
    }
    present = sl.present.load(std::memory_order_acquire);
    for (int k = 0; k < 3; ++k)
      for (int r = 0; r < 3; ++r) cal.S(r, k) = sl.d[4 * k + r].load(std::memory_order_acquire);
    for (int r = 0; r < 3; ++r) cal.b[r] = sl.b[r].load(std::memory_order_acquire);
    if (sl.seq.load(std::memory_order_relaxed) == s1) break;
  }
  if (!present) return no_calibration(sensor, triad);
  return cal;
}

template <typename T>
Status StreamApplier::snapshot(std::size_t sensor, Triad triad, StreamCoeffs<T>& k) const {
  if (sensor >= sensors_) return bad_sensor(sensor, sensors_);
  if (static_cast<std::size_t>(triad) >= kTriadCount) return bad_triad();
  const StreamSlot& sl = slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)];
  const std::atomic<T>* s = SlotArrays<T>::s(sl);
  const std::atomic<T>* c = SlotArrays<T>::c(sl);
  constexpr auto acq = std::memory_order_acquire;
  std::uint32_t present = 0;
  for (;;) {
    const std::uint32_t s1 = sl.seq.load(acq);
    if (s1 & 1u) {
      IMUCAL_SPIN_PAUSE();
      continue;
    }
    present = sl.present.load(acq);
    for (int q = 0; q < 3; ++q) {
      k.col[q][0] = s[4 * q].load(acq);
      k.col[q][1] = s[4 * q + 1].load(acq);
      k.col[q][2] = s[4 * q + 2].load(acq);
    }
    k.c[0] = c[0].load(acq);
    k.c[1] = c[1].load(acq);
    k.c[2] = c[2].load(acq);
    // Acquire loads above keep this load after them.
    if (sl.seq.load(std::memory_order_relaxed) == s1) break;
  }
  if (!present) return no_calibration(sensor, triad);
  k.col[0][3] = k.col[1][3] = k.col[2][3] = k.c[3] = T(0);
  return {};
}


template <typename T>
void StreamApplier::fix_non_finite(std::size_t sensor, Triad triad, T* x, T* y, T* z,
                                   std::size_t step, std::size_t n) const {
  const std::uint64_t bad =
      scan_non_finite(x, y, z, step, n, opt_.non_finite == NonFinitePolicy::replace,
                      static_cast<T>(opt_.replacement));
  if (bad)
    non_finite_[sensor * kTriadCount + static_cast<std::size_t>(triad)].fetch_add(
        bad, std::memory_order_relaxed);
}

template <typename T>
Status StreamApplier::apply_one_t(std::size_t sensor, Triad triad, const T* in, T* out) const {
  StreamCoeffs<T> k;
  if (Status st = snapshot(sensor, triad, k); !st) return st;
  if (in == nullptr || out == nullptr) return null_pointer("apply", in ? "out" : "in");
  if (!Kern<T>::one(*kernels_)(k, in, out)) fix_non_finite(sensor, triad, out, out + 1, out + 2, 3, 1);
  return {};
}

template <typename T>
Status StreamApplier::apply_aos_t(std::size_t sensor, Triad triad, const T* in, T* out,
                                  std::size_t n) const {
  StreamCoeffs<T> k;
  if (Status st = snapshot(sensor, triad, k); !st) return st;
  if (n == 0) return {};
  if (in == nullptr || out == nullptr) return null_pointer("apply_aos", in ? "out" : "in");
  const bool stream = in != out && opt_.streaming_store_bytes != 0 &&
                      n * 3 * sizeof(T) >= opt_.streaming_store_bytes;
  if (!Kern<T>::aos(*kernels_)(k, in, out, n, stream))
    fix_non_finite(sensor, triad, out, out + 1, out + 2, 3, n);
  return {};
}

template <typename T>
Status StreamApplier::apply_soa_t(std::size_t sensor, Triad triad, Soa3<const T> in,
                                  Soa3<T> out, std::size_t n) const {
  StreamCoeffs<T> k;
  if (Status st = snapshot(sensor, triad, k); !st) return st;
  if (n == 0) return {};
  if (!in.x || !in.y || !in.z) return null_pointer("apply_soa", "an input array");
  if (!out.x || !out.y || !out.z) return null_pointer("apply_soa", "an output array");
  const T* const ip[3] = {in.x, in.y, in.z};
  T* const op[3] = {out.x, out.y, out.z};
  const bool stream = in.x != out.x && opt_.streaming_store_bytes != 0 &&
                      n * 3 * sizeof(T) >= opt_.streaming_store_bytes;
  if (!Kern<T>::soa(*kernels_)(k, ip, op, n, stream))
    fix_non_finite(sensor, triad, out.x, out.y, out.z, 1, n);
  return {};
}

template <typename T>
Status StreamApplier::apply_strided_t(std::size_t sensor, Triad triad, const T* in,
                                      std::size_t in_stride, T* out, std::size_t out_stride,
                                      std::size_t n) const {
  StreamCoeffs<T> k;
  if (Status st = snapshot(sensor, triad, k); !st) return st;
  if (n == 0) return {};
  if (in == nullptr || out == nullptr) return null_pointer("apply_strided", in ? "out" : "in");
  for (std::size_t stride : {in_stride, out_stride})
    if (stride % sizeof(T) != 0 || stride < 3 * sizeof(T))
      return make_error(ErrorCode::invalid_argument,
                        "StreamApplier::apply_strided: stride " + std::to_string(stride) +
                            " bytes is not a multiple of " + std::to_string(sizeof(T)) +
                            " of at least " + std::to_string(3 * sizeof(T)));
  const std::size_t is = in_stride / sizeof(T), os = out_stride / sizeof(T);
  if (!Kern<T>::strided(*kernels_)(k, in, is, out, os, n))
    fix_non_finite(sensor, triad, out, out + 1, out + 2, os, n);
  return {};
}

template <typename T>
Status StreamApplier::apply_frames_t(Triad triad, const T* in, T* out, std::size_t frames) const {
  StreamCoeffs<T> k[kFrameBlock];
  // Check every sensor first so that an error leaves the output untouched.
  for (std::size_t j = 0; j < sensors_; ++j)
    if (Status st = snapshot(j, triad, k[0]); !st) return st;
  if (frames == 0) return {};
  if (in == nullptr || out == nullptr) return null_pointer("apply_frames", in ? "out" : "in");
  const std::size_t row = 3 * sensors_;
  for (std::size_t j0 = 0; j0 < sensors_; j0 += kFrameBlock) {
    const std::size_t nb = sensors_ - j0 < kFrameBlock ? sensors_ - j0 : kFrameBlock;
    for (std::size_t j = 0; j < nb; ++j)
      if (Status st = snapshot(j0 + j, triad, k[j]); !st) return st;  // cleared meanwhile
    if (!Kern<T>::frames(*kernels_)(k, nb, in + 3 * j0, out + 3 * j0, frames, row))
      for (std::size_t j = 0; j < nb; ++j) {
        T* q = out + 3 * (j0 + j);
        fix_non_finite(j0 + j, triad, q, q + 1, q + 2, row, frames);
      }
  }
  return {};
}

Status StreamApplier::apply(std::size_t sensor, Triad triad, const double* in, double* out) const {
  return apply_one_t(sensor, triad, in, out);
}
Status StreamApplier::apply(std::size_t sensor, Triad triad, const float* in, float* out) const {
  return apply_one_t(sensor, triad, in, out);
}
Status StreamApplier::apply_aos(std::size_t sensor, Triad triad, const double* in, double* out,
                                std::size_t n) const {
  return apply_aos_t(sensor, triad, in, out, n);
}
Status StreamApplier::apply_aos(std::size_t sensor, Triad triad, const float* in, float* out,
                                std::size_t n) const {
  return apply_aos_t(sensor, triad, in, out, n);
}
Status StreamApplier::apply_soa(std::size_t sensor, Triad triad, Soa3<const double> in,
                                Soa3<double> out, std::size_t n) const {
  return apply_soa_t(sensor, triad, in, out, n);
}
Status StreamApplier::apply_soa(std::size_t sensor, Triad triad, Soa3<const float> in,
                                Soa3<float> out, std::size_t n) const {
  return apply_soa_t(sensor, triad, in, out, n);
}
Status StreamApplier::apply_strided(std::size_t sensor, Triad triad, const double* in,
                                    std::size_t in_stride_bytes, double* out,
                                    std::size_t out_stride_bytes, std::size_t n) const {
  return apply_strided_t(sensor, triad, in, in_stride_bytes, out, out_stride_bytes, n);
}
Status StreamApplier::apply_strided(std::size_t sensor, Triad triad, const float* in,
                                    std::size_t in_stride_bytes, float* out,
                                    std::size_t out_stride_bytes, std::size_t n) const {
  return apply_strided_t(sensor, triad, in, in_stride_bytes, out, out_stride_bytes, n);
}
Status StreamApplier::apply_frames(Triad triad, const double* in, double* out,
                                   std::size_t frames) const {
  return apply_frames_t(triad, in, out, frames);
}
Status StreamApplier::apply_frames(Triad triad, const float* in, float* out,
                                   std::size_t frames) const {
  return apply_frames_t(triad, in, out, frames);
}

std::uint64_t StreamApplier::non_finite_count(std::size_t sensor, Triad triad) const noexcept {
  if (sensor >= sensors_ || static_cast<std::size_t>(triad) >= kTriadCount) return 0;
  return non_finite_[sensor * kTriadCount + static_cast<std::size_t>(triad)].load(
      std::memory_order_relaxed);
}

std::uint64_t StreamApplier::non_finite_count(std::size_t sensor) const noexcept {
  return non_finite_count(sensor, Triad::accelerometer) + non_finite_count(sensor, Triad::gyroscope) +
         non_finite_count(sensor, Triad::magnetometer);
}

void StreamApplier::reset_non_finite_counts() noexcept {
  for (std::size_t i = 0; i < sensors_ * kTriadCount; ++i)
    non_finite_[i].store(0, std::memory_order_relaxed);
}

}  // namespace imucal
