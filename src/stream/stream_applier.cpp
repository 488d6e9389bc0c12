// StreamApplier: calibration slots (sequence locks), kernel dispatch,
// argument checks and the non-finite scan.
#include "imucal/stream_applier.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <thread>

#include "stream/stream_applier_kernels.hpp"

#if defined(__has_include)
#if __has_include(<unistd.h>)
#include <unistd.h>  // sysconf: the cache size
#endif
#endif

namespace imucal {

namespace {

using detail::KernelStatus;
using detail::SlotArrays;
using detail::StreamSlot;

std::uint64_t bits(double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}
std::uint32_t bits(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

// A slot without a calibration holds c = NaN, so that the inline apply()
// needs no test of `present`: its result is not finite, and it falls back to
// the library, which reports the missing calibration.
void mark_absent(StreamSlot& sl) {
  constexpr auto rel = std::memory_order_release;
  for (int r = 0; r < 3; ++r) {
    sl.dc[r].store(bits(std::numeric_limits<double>::quiet_NaN()), rel);
    sl.fc[r].store(bits(std::numeric_limits<float>::quiet_NaN()), rel);
  }
}

// Writer side: take a slot or frame table (sequence even -> odd), serialising
// writers. A writer takes a slot first, then its triad's table.
std::uint32_t lock_seq(std::atomic<std::uint32_t>& seq) {
  for (;;) {
    std::uint32_t s = seq.load(std::memory_order_relaxed);
    if ((s & 1u) == 0 &&
        seq.compare_exchange_weak(s, s + 1, std::memory_order_acq_rel, std::memory_order_relaxed))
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

// The error paths of the apply calls, out of line (and out of the way of
// the fast path's registers).
#if defined(__GNUC__) || defined(__clang__)
#define IMUCAL_COLD __attribute__((noinline, cold))
#else
#define IMUCAL_COLD
#endif
IMUCAL_COLD Status absent_status(std::size_t sensor, Triad triad) {
  return no_calibration(sensor, triad);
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

using detail::kFrameBlock;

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
    case SimdLevel::avx512: return "avx512";
  }
  return "unknown";
}

bool simd_level_supported(SimdLevel s) noexcept {
  switch (s) {
    case SimdLevel::automatic:
    case SimdLevel::portable: return true;
    case SimdLevel::avx2: return detail::stream_kernels_avx2() != nullptr && detail::cpu_has_avx2();
    case SimdLevel::avx512:
      return detail::stream_kernels_avx512() != nullptr && detail::cpu_has_avx512();
  }
  return false;
}

SimdLevel best_simd_level() noexcept {
  if (simd_level_supported(SimdLevel::avx512)) return SimdLevel::avx512;
  return simd_level_supported(SimdLevel::avx2) ? SimdLevel::avx2 : SimdLevel::portable;
}

namespace {
// StreamApplierOptions::streaming_store_bytes = kStreamingStoresAutomatic:
// a quarter of the level-3 cache (glibc's memcpy streams from there), kept
// within 8-32 MiB (a VM may report the socket's whole L3: 508 MiB here, where
// one core cluster has 32 MB).
std::size_t automatic_streaming_bytes(SimdLevel level) {
  if (level != SimdLevel::avx512) return 0;
  static const std::size_t bytes = [] {
    long l3 = -1;
#if defined(_SC_LEVEL3_CACHE_SIZE)
    l3 = sysconf(_SC_LEVEL3_CACHE_SIZE);
#endif
    constexpr std::size_t kMin = std::size_t(8) << 20, kMax = std::size_t(32) << 20;
    if (l3 <= 0) return kMax;
    return std::min(std::max(static_cast<std::size_t>(l3) / 4, kMin), kMax);
  }();
  return bytes;
}
}  // namespace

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
  if (level != SimdLevel::portable && level != SimdLevel::avx2 && level != SimdLevel::avx512)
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
  if (options.streaming_store_bytes == kStreamingStoresAutomatic)
    a.opt_.streaming_store_bytes = automatic_streaming_bytes(level);
  a.kernels_ = level == SimdLevel::avx512 ? detail::stream_kernels_avx512()
               : level == SimdLevel::avx2 ? detail::stream_kernels_avx2()
                                          : &detail::stream_kernels_portable();
  a.aos_d_ = a.kernels_->aos_d;
  a.aos_f_ = a.kernels_->aos_f;
  a.slots_ = std::make_unique<StreamSlot[]>(sensor_count * kTriadCount);
  for (std::size_t i = 0; i < sensor_count * kTriadCount; ++i) mark_absent(a.slots_[i]);
  a.frame_tables_ = std::make_unique<detail::FrameTable[]>(kTriadCount);
  for (std::size_t t = 0; t < kTriadCount; ++t) {
    detail::FrameTable& ft = a.frame_tables_[t];
    ft.sensors = sensor_count;
    ft.size = (sensor_count + detail::kFrameBlock - 1) / detail::kFrameBlock *
              (detail::kFrameCoeffs * detail::kFrameBlock);
    ft.d = std::make_unique<std::atomic<std::uint64_t>[]>(ft.size);
    ft.f = std::make_unique<std::atomic<std::uint32_t>[]>(ft.size);
    for (std::size_t i = 0; i < ft.size; ++i) {
      ft.d[i].store(0, std::memory_order_relaxed);
      ft.f[i].store(0, std::memory_order_relaxed);
    }
  }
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
  const std::uint32_t s = lock_seq(sl.seq);
  const bool was_present = sl.present.load(std::memory_order_relaxed) != 0;
  constexpr auto rel = std::memory_order_release;
  for (int k = 0; k < 3; ++k)
    for (int r = 0; r < 3; ++r) {
      sl.d[4 * k + r].store(bits(cal.S(r, k)), rel);
      sl.f[4 * k + r].store(bits(static_cast<float>(cal.S(r, k))), rel);
    }
  for (int r = 0; r < 3; ++r) {
    sl.dc[r].store(bits(c[r]), rel);
    sl.fc[r].store(bits(static_cast<float>(c[r])), rel);
    sl.b[r].store(bits(cal.b[r]), rel);
  }
  sl.present.store(1, rel);
  // The frame table's column of this sensor, while the slot is held.
  detail::FrameTable& ft = frame_tables_[static_cast<std::size_t>(triad)];
  const std::uint32_t ts = lock_seq(ft.seq);
  for (int k = 0; k < 3; ++k)
    for (int r = 0; r < 3; ++r) {
      const std::size_t i = detail::frame_index(static_cast<std::size_t>(3 * k + r), sensor);
      ft.d[i].store(bits(cal.S(r, k)), rel);
      ft.f[i].store(bits(static_cast<float>(cal.S(r, k))), rel);
    }
  for (int r = 0; r < 3; ++r) {
    const std::size_t i = detail::frame_index(static_cast<std::size_t>(9 + r), sensor);
    ft.d[i].store(bits(c[r]), rel);
    ft.f[i].store(bits(static_cast<float>(c[r])), rel);
  }
  if (!was_present) ft.present.fetch_add(1, std::memory_order_relaxed);
  ft.seq.store(ts + 1, std::memory_order_release);
  sl.seq.store(s + 1, std::memory_order_release);
  return {};
}

Status StreamApplier::clear_calibration(std::size_t sensor, Triad triad) {
  if (sensor >= sensors_) return bad_sensor(sensor, sensors_);
  if (static_cast<std::size_t>(triad) >= kTriadCount) return bad_triad();
  StreamSlot& sl = slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)];
  const std::uint32_t s = lock_seq(sl.seq);
  if (sl.present.load(std::memory_order_relaxed) != 0) {
    detail::FrameTable& ft = frame_tables_[static_cast<std::size_t>(triad)];
    const std::uint32_t ts = lock_seq(ft.seq);
    ft.present.fetch_sub(1, std::memory_order_relaxed);
    ft.seq.store(ts + 1, std::memory_order_release);
  }
  sl.present.store(0, std::memory_order_release);
  mark_absent(sl);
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
    const std::uint32_t s1 = detail::seq_begin(sl);
    present = sl.present.load(std::memory_order_acquire);
    for (int k = 0; k < 3; ++k)
      for (int r = 0; r < 3; ++r) cal.S(r, k) = SlotArrays<double>::load(sl.d[4 * k + r]);
    for (int r = 0; r < 3; ++r) cal.b[r] = SlotArrays<double>::load(sl.b[r]);
    if (detail::seq_unchanged(sl, s1)) break;
  }
  if (!present) return no_calibration(sensor, triad);
  return cal;
}

Status StreamApplier::check_slot(std::size_t sensor, Triad triad) const {
  if (sensor >= sensors_) return bad_sensor(sensor, sensors_);
  if (static_cast<std::size_t>(triad) >= kTriadCount) return bad_triad();
  return {};
}

template <typename T>
IMUCAL_COLD void StreamApplier::fix_non_finite(std::size_t sensor, Triad triad, T* x, T* y, T* z,
                                               std::size_t step, std::size_t n) const {
  const std::uint64_t bad = scan_non_finite(x, y, z, step, n,
                                            opt_.non_finite == NonFinitePolicy::replace,
                                            static_cast<T>(opt_.replacement));
  if (bad)
    non_finite_[sensor * kTriadCount + static_cast<std::size_t>(triad)].fetch_add(
        bad, std::memory_order_relaxed);
}

template <typename T>
Status StreamApplier::apply_one_t(std::size_t sensor, Triad triad, const T* in, T* out) const {
  if (sensor >= sensors_ || static_cast<std::size_t>(triad) >= kTriadCount || !in || !out)
    return one_error(sensor, triad, in, out);
  const StreamSlot& sl = slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)];
  const KernelStatus ks = Kern<T>::one(*kernels_)(sl, in, out);
  if (ks == KernelStatus::ok) return {};
  if (ks == KernelStatus::absent) return no_calibration(sensor, triad);
  fix_non_finite(sensor, triad, out, out + 1, out + 2, 3, 1);
  return {};
}

Status StreamApplier::one_error(std::size_t sensor, Triad triad, const void* in,
                                const void* /*out*/) const {
  if (Status st = check_slot(sensor, triad); !st) return st;
  if (std::uint32_t present =
          slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)].present.load(
              std::memory_order_acquire);
      !present)
    return no_calibration(sensor, triad);
  return null_pointer("apply", in ? "out" : "in");
}

// Applies kernel call `run` (returning a KernelStatus) to slot (sensor,
// triad) after the argument checks; `fix` scans the output after a
// non-finite report.
template <typename Run, typename Fix>
Status StreamApplier::run_kernel(std::size_t sensor, Triad triad, bool args_ok, const char* fn,
                                 const char* what, Run&& run, Fix&& fix) const {
  const auto t = static_cast<std::size_t>(triad);
  if (sensor >= sensors_ || t >= kTriadCount || !args_ok)
    return argument_error(sensor, triad, fn, what);
  const KernelStatus ks = run(slots_[sensor * kTriadCount + t]);
  if (ks == KernelStatus::absent) return absent_status(sensor, triad);
  if (ks == KernelStatus::non_finite) fix();
  return {};
}

IMUCAL_COLD Status StreamApplier::argument_error(std::size_t sensor, Triad triad, const char* fn,
                                                 const char* what) const {
  if (Status st = check_slot(sensor, triad); !st) return st;
  if (!slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)].present.load(
          std::memory_order_acquire))
    return no_calibration(sensor, triad);
  return null_pointer(fn, what);
}

template <typename T>
Status StreamApplier::apply_aos_t(std::size_t sensor, Triad triad, const T* in, T* out,
                                  std::size_t n) const {
  const bool stream = in != out && opt_.streaming_store_bytes != 0 &&
                      n * 3 * sizeof(T) >= opt_.streaming_store_bytes;
  return run_kernel(
      sensor, triad, n == 0 || (in && out), "apply_aos", in ? "out" : "in",
      [&](const StreamSlot& sl) {
        return n == 0 ? (sl.present.load(std::memory_order_acquire) ? KernelStatus::ok
                                                                    : KernelStatus::absent)
                      : Kern<T>::aos(*kernels_)(sl, in, out, n, stream);
      },
      [&] { fix_non_finite(sensor, triad, out, out + 1, out + 2, 3, n); });
}

template <typename T>
Status StreamApplier::apply_soa_t(std::size_t sensor, Triad triad, const Soa3<const T>& in,
                                  const Soa3<T>& out, std::size_t n) const {
  const bool in_ok = in.x && in.y && in.z, out_ok = out.x && out.y && out.z;
  const bool stream = in.x != out.x && opt_.streaming_store_bytes != 0 &&
                      n * 3 * sizeof(T) >= opt_.streaming_store_bytes;
  return run_kernel(
      sensor, triad, n == 0 || (in_ok && out_ok), "apply_soa",
      in_ok ? "an output array" : "an input array",
      [&](const StreamSlot& sl) {
        return n == 0 ? (sl.present.load(std::memory_order_acquire) ? KernelStatus::ok
                                                                    : KernelStatus::absent)
                      : Kern<T>::soa(*kernels_)(sl, in, out, n, stream);
      },
      [&] { fix_non_finite(sensor, triad, out.x, out.y, out.z, 1, n); });
}

template <typename T>
Status StreamApplier::apply_strided_t(std::size_t sensor, Triad triad, const T* in,
                                      std::size_t in_stride, T* out, std::size_t out_stride,
                                      std::size_t n) const {
  if (Status st = check_slot(sensor, triad); !st) return st;
  const StreamSlot& sl = slots_[sensor * kTriadCount + static_cast<std::size_t>(triad)];
  if (!sl.present.load(std::memory_order_acquire)) return no_calibration(sensor, triad);
  if (n == 0) return {};
  if (in == nullptr || out == nullptr) return null_pointer("apply_strided", in ? "out" : "in");
  for (std::size_t stride : {in_stride, out_stride})
    if (stride % sizeof(T) != 0 || stride < 3 * sizeof(T))
      return make_error(ErrorCode::invalid_argument,
                        "StreamApplier::apply_strided: stride " + std::to_string(stride) +
                            " bytes is not a multiple of " + std::to_string(sizeof(T)) +
                            " of at least " + std::to_string(3 * sizeof(T)));
  const std::size_t is = in_stride / sizeof(T), os = out_stride / sizeof(T);
  const KernelStatus ks = Kern<T>::strided(*kernels_)(sl, in, is, out, os, n);
  if (ks == KernelStatus::absent) return no_calibration(sensor, triad);
  if (ks == KernelStatus::non_finite) fix_non_finite(sensor, triad, out, out + 1, out + 2, os, n);
  return {};
}

template <typename T>
Status StreamApplier::apply_frames_t(Triad triad, const T* in, T* out, std::size_t frames) const {
  // Check every sensor first so that an error leaves the output untouched:
  // the table counts the sensors that have a calibration of the triad.
  const auto t = static_cast<std::size_t>(triad);
  if (t >= kTriadCount) return bad_triad();
  const detail::FrameTable& table = frame_tables_[t];
  if (table.present.load(std::memory_order_acquire) != sensors_)
    if (Status st = frames_absent(triad, 0, sensors_); !st) return st;
  if (frames == 0) return {};
  if (in == nullptr || out == nullptr) return null_pointer("apply_frames", in ? "out" : "in");
  const std::size_t row = 3 * sensors_;
  // Streaming stores when one kernel call writes whole rows (one block).
  const bool stream = in != out && sensors_ <= kFrameBlock && opt_.streaming_store_bytes != 0 &&
                      frames * row * sizeof(T) >= opt_.streaming_store_bytes;
  for (std::size_t j0 = 0; j0 < sensors_; j0 += kFrameBlock) {
    const std::size_t nb = sensors_ - j0 < kFrameBlock ? sensors_ - j0 : kFrameBlock;
    const KernelStatus ks = Kern<T>::frames(*kernels_)(&slots_[j0 * kTriadCount + t], kTriadCount,
                                                       table, j0, nb, in + 3 * j0, out + 3 * j0,
                                                       frames, row, stream);
    if (ks == KernelStatus::absent) {  // cleared meanwhile: name the sensor
      if (Status st = frames_absent(triad, j0, nb); !st) return st;
      return absent_status(j0, triad);  // and set again since
    }
    if (ks == KernelStatus::non_finite)
      for (std::size_t j = 0; j < nb; ++j) {
        T* q = out + 3 * (j0 + j);
        fix_non_finite(j0 + j, triad, q, q + 1, q + 2, row, frames);
      }
  }
  return {};
}

// The error for the first of sensors j0..j0+nb-1 without a calibration of
// the triad; success when every one has one (a writer set it meanwhile).
IMUCAL_COLD Status StreamApplier::frames_absent(Triad triad, std::size_t j0, std::size_t nb) const {
  for (std::size_t j = j0; j < j0 + nb; ++j)
    if (!slots_[j * kTriadCount + static_cast<std::size_t>(triad)].present.load(
            std::memory_order_acquire))
      return no_calibration(j, triad);
  return {};
}

// The out-of-line half of the inline apply() (stream_applier.hpp).
template Status StreamApplier::apply_one_t<double>(std::size_t, Triad, const double*,
                                                   double*) const;
template Status StreamApplier::apply_one_t<float>(std::size_t, Triad, const float*, float*) const;
// apply_aos() is inline (stream_applier.hpp): long batches call these.
template Status StreamApplier::apply_aos_t<double>(std::size_t, Triad, const double*, double*,
                                                   std::size_t) const;
template Status StreamApplier::apply_aos_t<float>(std::size_t, Triad, const float*, float*,
                                                  std::size_t) const;

// The rare outcomes of apply_aos()'s inline path, as apply_aos_t() treats them.
IMUCAL_COLD Status StreamApplier::aos_outcome(std::size_t sensor, Triad triad, double* out,
                                              std::size_t n, KernelStatus ks) const {
  if (ks == KernelStatus::absent) return absent_status(sensor, triad);
  if (ks == KernelStatus::non_finite) fix_non_finite(sensor, triad, out, out + 1, out + 2, 3, n);
  return {};
}
IMUCAL_COLD Status StreamApplier::aos_outcome(std::size_t sensor, Triad triad, float* out,
                                              std::size_t n, KernelStatus ks) const {
  if (ks == KernelStatus::absent) return absent_status(sensor, triad);
  if (ks == KernelStatus::non_finite) fix_non_finite(sensor, triad, out, out + 1, out + 2, 3, n);
  return {};
}
Status StreamApplier::apply_soa(std::size_t sensor, Triad triad, const Soa3<const double>& in,
                                const Soa3<double>& out, std::size_t n) const {
  return apply_soa_t(sensor, triad, in, out, n);
}
Status StreamApplier::apply_soa(std::size_t sensor, Triad triad, const Soa3<const float>& in,
                                const Soa3<float>& out, std::size_t n) const {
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
  return non_finite_count(sensor, Triad::accelerometer) +
         non_finite_count(sensor, Triad::gyroscope) + non_finite_count(sensor, Triad::magnetometer);
}

void StreamApplier::reset_non_finite_counts() noexcept {
  for (std::size_t i = 0; i < sensors_ * kTriadCount; ++i)
    non_finite_[i].store(0, std::memory_order_relaxed);
}

}  // namespace imucal
