/// @file stream_applier.hpp
/// @brief Applying the calibrations of many sensors to live or recorded
///        streams: one sample, interleaved (AoS), separate-array (SoA),
///        strided and multi-sensor frame batches, float and double, in place
///        or out of place; lock-free calibration replacement; no allocation
///        on the apply path.
///
/// Each component is `((S_r0 x0 + S_r1 x1) + S_r2 x2) - c_r` with `c = S b`, no
/// FMA, the same value in every kernel, layout and batch split.
/// @see @ref performance (the formula, the accuracy bound, replacing a
///      calibration while applying, non-finite values, allocation, measurements).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#if defined(__SSE2__)
#include <emmintrin.h>  // the inline apply()
#endif

#include "imucal/calibration.hpp"
#include "imucal/result.hpp"

namespace imucal {

/// The triads a sensor carries.
enum class Triad : std::uint8_t {
  accelerometer = 0,  ///< accelerometer
  gyroscope = 1,      ///< gyroscope
  magnetometer = 2,   ///< magnetometer
};
/// Number of Triad values.
inline constexpr std::size_t kTriadCount = 3;
/// Lower-case name of a triad ("accelerometer", ...).
/// @param t the triad.
/// @return its static name.
const char* to_string(Triad t) noexcept;

/// What an apply call does with a sample whose calibrated value is not finite.
enum class NonFinitePolicy : std::uint8_t {
  propagate = 0,  ///< keep the computed (NaN / Inf) value; count it
  replace = 1,    ///< write StreamApplierOptions::replacement to all three components; count it
};

/// The kernels an applier can use.
enum class SimdLevel : std::uint8_t {
  automatic = 0,  ///< the best this CPU supports (runtime dispatch at create())
  portable = 1,   ///< plain C++ loops (the compiler's baseline vectorisation)
  avx2 = 2,       ///< x86-64 AVX2 intrinsics (same results as portable)
  avx512 =
      3,  ///< x86-64 AVX-512F for AoS, SoA and frames batches, AVX2 for the rest (same results)
};
/// Name of a SIMD level ("automatic", "portable", "avx2", "avx512").
/// @param s the level.
/// @return its static name.
const char* to_string(SimdLevel s) noexcept;
/// Whether this build and CPU can run a level (automatic and portable always).
/// @param s the level.
/// @return true when create() accepts it.
bool simd_level_supported(SimdLevel s) noexcept;
/// The level SimdLevel::automatic resolves to on this CPU.
/// @return avx512 when the CPU has AVX-512F (and AVX2), else avx2 when it has AVX2, else
///         portable (each only when the build has the kernels).
SimdLevel best_simd_level() noexcept;

/// The accuracy factor kappa of the documented bound
/// `|y - (S x - c)| <= kappa * u * M` (@ref performance_accuracy).
inline constexpr double kStreamKappa = 4.0;

/// StreamApplierOptions::streaming_store_bytes: StreamApplier::create()
/// chooses the threshold (see there).
inline constexpr std::size_t kStreamingStoresAutomatic = ~static_cast<std::size_t>(0);

/// How a StreamApplier treats its input.
struct StreamApplierOptions {
  NonFinitePolicy non_finite = NonFinitePolicy::propagate;  ///< see NonFinitePolicy
  /// Value written to each component of a non-finite sample under
  /// NonFinitePolicy::replace (rounded to float for the float functions).
  /// Must be finite.
  double replacement = 0.0;
  SimdLevel simd = SimdLevel::automatic;  ///< kernel selection
  /// Out-of-place AoS, SoA and frames batches whose output is at least this
  /// many bytes are written with non-temporal (streaming) stores, as memcpy does
  /// for copies larger than the caches: an ordinary store first reads the
  /// line it writes (read-for-ownership), a third memory stream beside the
  /// input and the output, and the output would only evict the cache. The
  /// output is not in the cache afterwards. 0 disables them.
  ///
  /// kStreamingStoresAutomatic (the default): with the AVX-512 kernels, a
  /// quarter of the level-3 cache size the system reports (sysconf; where
  /// glibc's memcpy starts streaming), kept within 8-32 MiB (32 MiB when
  /// none is reported): a VM may report a whole socket's L3, 508 MiB on the
  /// machine of bench/README.md, where one core cluster has 32 MB (the
  /// figures of both kinds of stores are there); 0 (off) with the AVX2 and
  /// portable kernels, where it is not faster.
  /// options() reports the value chosen.
  ///
  /// The AVX-512 kernels store whole cache lines straight from the
  /// computation (SoA arrays that do not start on a line are realigned in
  /// registers; frames go as one AoS stream across the rows, up to 32
  /// sensors); the AVX2 kernel computes 512 samples into an L1 buffer and
  /// streams that (AoS and SoA only), which is slower than ordinary stores on
  /// the machine measured (@ref performance_streaming_stores).
  std::size_t streaming_store_bytes = kStreamingStoresAutomatic;
};

/// Three separate arrays x[], y[], z[] of a structure-of-arrays batch.
/// @tparam T `double`, `float`, or their const versions for input.
template <typename T>
struct Soa3 {
  T* x = nullptr;  ///< x components
  T* y = nullptr;  ///< y components
  T* z = nullptr;  ///< z components
};

namespace detail {
/// One (sensor, triad) calibration behind a sequence lock (internal; see
/// @ref performance_replacing). Every shared field is an atomic, so readers and the writer
/// never race in the C++ sense (ThreadSanitizer sees nothing). The values are
/// kept as bit patterns in integer atomics: a load of `std::atomic<double>`
/// goes through memory in libstdc++, an integer load goes to a register.
/// The places are chosen for the inline apply(): its vector loads of the
/// columns (4 floats or 2 doubles each) never cross a cache line, and the
/// unused fourth values are 0, so that their lane stays finite.
struct alignas(64) StreamSlot {
  std::atomic<std::uint32_t> seq{0};               ///< odd while a writer updates the slot
  std::atomic<std::uint32_t> present{0};           ///< 1 when a calibration is set
  alignas(16) std::atomic<std::uint32_t> f[12]{};  ///< float bits of d (bytes 16-63)
  alignas(16) std::atomic<std::uint32_t> fc[4]{};  ///< float bits of dc; fc[3] = 0
  alignas(16) std::atomic<std::uint64_t> dc[4]{};  ///< c = S b, double bits; NaN while no
                                                   ///< calibration is set; dc[3] = 0
  /// Column k of S at 4k..4k+2 (4k+3 = 0), double bits (bytes 128-223).
  alignas(64) std::atomic<std::uint64_t> d[12]{};
  std::atomic<std::uint64_t> b[3]{};  ///< the bias as given (for calibration()), double bits
};
static_assert(sizeof(StreamSlot) == 256, "four cache lines");
/// The coefficient arrays of one precision in a slot.
/// @tparam T double or float.
template <typename T>
struct SlotArrays;
/// Double coefficients.
template <>
struct SlotArrays<double> {
  using Bits = std::uint64_t;  ///< the bit pattern type
  /// @param sl the slot. @return its S columns.
  static const std::atomic<Bits>* s(const StreamSlot& sl) noexcept { return sl.d; }
  /// @param sl the slot. @return its c.
  static const std::atomic<Bits>* c(const StreamSlot& sl) noexcept { return sl.dc; }
  /// @param a one value. @return it, by an acquire load.
  static double load(const std::atomic<Bits>& a) noexcept {
    const Bits v = a.load(std::memory_order_acquire);
    double x;
    std::memcpy(&x, &v, sizeof x);
    return x;
  }
};
/// Float coefficients.
template <>
struct SlotArrays<float> {
  using Bits = std::uint32_t;  ///< the bit pattern type
  /// @param sl the slot. @return its S columns.
  static const std::atomic<Bits>* s(const StreamSlot& sl) noexcept { return sl.f; }
  /// @param sl the slot. @return its c.
  static const std::atomic<Bits>* c(const StreamSlot& sl) noexcept { return sl.fc; }
  /// @param a one value. @return it, by an acquire load.
  static float load(const std::atomic<Bits>& a) noexcept {
    const Bits v = a.load(std::memory_order_acquire);
    float x;
    std::memcpy(&x, &v, sizeof x);
    return x;
  }
};
/// @def IMUCAL_SLOT_PLAIN_READS
/// 1 when the readers of a slot (the inline apply() and the vector kernels)
/// load its values with plain loads between the two sequence loads, instead
/// of one atomic load per value into a general register (a load of an
/// `std::atomic<std::uint64_t>` and a move to a vector register: two
/// instructions, and no memory operand for the multiply). The plain loads race
/// with a writer by design, as in every sequence lock: a torn value is never
/// used, since the second sequence load then differs and the reader retries.
/// An acquire fence keeps the loads before that second load (on x86, where
/// loads are not reordered with loads, it costs no instruction). Builds with
/// ThreadSanitizer use the atomic loads, so that it checks the protocol
/// without reporting the designed race; so do compilers without `may_alias`.
#if !defined(IMUCAL_SLOT_PLAIN_READS)
#if defined(__SANITIZE_THREAD__) || !(defined(__GNUC__) || defined(__clang__))
#define IMUCAL_SLOT_PLAIN_READS 0
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define IMUCAL_SLOT_PLAIN_READS 0
#endif
#endif
#endif
#if !defined(IMUCAL_SLOT_PLAIN_READS)
#define IMUCAL_SLOT_PLAIN_READS 1
#endif
#if IMUCAL_SLOT_PLAIN_READS
/// The values of a slot's coefficient array of precision T, for plain loads.
/// @param a the array. @return the same memory as T values.
template <typename T>
inline const T* plain_values(const std::atomic<typename SlotArrays<T>::Bits>* a) noexcept {
  static_assert(sizeof(*a) == sizeof(T), "an atomic value has the size of its value");
  typedef T __attribute__((may_alias)) aliasing_t;
  return reinterpret_cast<const aliasing_t*>(a);
}
#endif
/// Returns v unchanged through an empty asm statement, so that the compiler
/// cannot fuse the product v into a following sum (FMA contraction).
/// @param v a value. @return v.
template <typename T>
inline T no_contract(T v) noexcept {
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
  __asm__("" : "+x"(v));
#elif (defined(__GNUC__) || defined(__clang__)) && defined(__aarch64__)
  __asm__("" : "+w"(v));
#endif
  return v;
}
struct StreamKernels;
struct FrameTable;
/// What a kernel reports (internal).
enum class KernelStatus : int {
  ok = 0,          ///< every output value is finite
  non_finite = 1,  ///< some output value may not be finite: the caller scans the output
  absent = 2,      ///< a slot holds no calibration; nothing was written
};
/// An AoS kernel of precision T (internal): the slot, in, out, n, whether
/// non-temporal stores are allowed.
template <typename T>
using AosKernel = KernelStatus (*)(const StreamSlot&, const T*, T*, std::size_t, bool);
}  // namespace detail

/// Applies the calibrations of many sensors to streams of raw samples.
///
/// Holds, for sensors 0..sensor_count()-1, up to one TriadCalibration per
/// Triad. Every apply function is const, thread-safe (any number of threads
/// may apply at once, also while another thread calls set_calibration()),
/// lock-free and allocation-free on success. In-place operation: pass the
/// same pointer(s) for input and output; otherwise input and output must not
/// overlap. Applying a triad of a sensor that has no calibration for it, or
/// a sensor index >= sensor_count(), is an ErrorCode::out_of_range error and
/// leaves the output untouched.
class StreamApplier {
 public:
  /// Makes an applier for `sensor_count` sensors with no calibrations.
  /// @param sensor_count number of sensors (> 0).
  /// @param options policy, replacement value, kernel choice.
  /// @return the applier; ErrorCode::invalid_argument for no sensors or a
  ///         non-finite replacement; ErrorCode::unsupported when the kernel
  ///         asked for cannot run on this CPU or build.
  static Result<StreamApplier> create(std::size_t sensor_count,
                                      const StreamApplierOptions& options = {});

  /// Moves an applier (not while another thread uses it).
  /// @param other the applier moved from; unusable afterwards.
  StreamApplier(StreamApplier&& other) noexcept;
  /// Move-assigns an applier (not while another thread uses either).
  /// @param other the applier moved from; unusable afterwards.
  /// @return *this.
  StreamApplier& operator=(StreamApplier&& other) noexcept;
  StreamApplier(const StreamApplier&) = delete;
  StreamApplier& operator=(const StreamApplier&) = delete;
  ~StreamApplier();

  /// @return the number of sensors.
  std::size_t sensor_count() const noexcept { return sensors_; }
  /// @return the kernel in use (never SimdLevel::automatic).
  SimdLevel simd_level() const noexcept { return level_; }
  /// @return the options the applier was made with, `simd` resolved to the
  /// kernel in use and `streaming_store_bytes` to the threshold chosen.
  const StreamApplierOptions& options() const noexcept { return opt_; }

  /// Sets or replaces the calibration of one triad of one sensor. Safe while
  /// other threads apply (see @ref performance_replacing for which sample first sees
  /// it); concurrent writers to one slot are serialised.
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param cal the calibration; S and b must be finite.
  /// @return success; ErrorCode::out_of_range for a bad sensor index;
  ///         ErrorCode::invalid_argument for a non-finite calibration.
  Status set_calibration(std::size_t sensor, Triad triad, const TriadCalibration& cal);
  /// Removes the calibration of one triad (later apply calls of it fail).
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @return success or ErrorCode::out_of_range for a bad sensor index.
  Status clear_calibration(std::size_t sensor, Triad triad);
  /// The calibration of one triad as last set.
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @return the calibration, or ErrorCode::out_of_range when the index is
  ///         bad or the triad has no calibration.
  Result<TriadCalibration> calibration(std::size_t sensor, Triad triad) const;

  /// Calibrates one sample (`in` and `out` may be the same array).
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param in three raw values.
  /// @param out receives three calibrated values.
  /// @return success or ErrorCode::out_of_range (unknown sensor, no calibration).
  Status apply(std::size_t sensor, Triad triad, const double* in, double* out) const {
    if (try_apply_one(sensor, triad, in, out)) return Status();
    return apply_one_t(sensor, triad, in, out);
  }
  /// Calibrates one float sample; see the double overload.
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param in three raw values.
  /// @param out receives three calibrated values.
  /// @return success or ErrorCode::out_of_range.
  Status apply(std::size_t sensor, Triad triad, const float* in, float* out) const {
    if (try_apply_one(sensor, triad, in, out)) return Status();
    return apply_one_t(sensor, triad, in, out);
  }

  /// Calibrates n interleaved samples x0 y0 z0 x1 y1 z1 ... (AoS).
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param in 3 n raw values.
  /// @param out receives 3 n calibrated values (may equal `in`).
  /// @param n number of samples (0 is a no-op).
  /// @return success; ErrorCode::out_of_range; ErrorCode::invalid_argument
  ///         for a null pointer with n > 0.
  Status apply_aos(std::size_t sensor, Triad triad, const double* in, double* out,
                   std::size_t n) const {
    return small_aos<double>(n) ? apply_aos_inline(sensor, triad, in, out, n)
                                : apply_aos_t(sensor, triad, in, out, n);
  }
  /// Float version of apply_aos().
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param in 3 n raw values.
  /// @param out receives 3 n calibrated values (may equal `in`).
  /// @param n number of samples.
  /// @return as for the double version.
  Status apply_aos(std::size_t sensor, Triad triad, const float* in, float* out,
                   std::size_t n) const {
    return small_aos<float>(n) ? apply_aos_inline(sensor, triad, in, out, n)
                               : apply_aos_t(sensor, triad, in, out, n);
  }

  /// Batches of at most this many samples take apply_aos()'s inline path: the
  /// argument checks and the call of the kernel are compiled into the
  /// caller's code (a packet of 13 samples from a board pays no library
  /// wrapper), with the same kernel and the same results as longer batches.
  static constexpr std::size_t kInlineAosSamples = 64;

  /// Calibrates n samples held in three separate arrays (SoA).
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param in the raw x[], y[], z[] (n values each).
  /// @param out the calibrated x[], y[], z[] (may be the same arrays as `in`).
  /// @param n number of samples.
  /// @return as for apply_aos().
  Status apply_soa(std::size_t sensor, Triad triad, const Soa3<const double>& in,
                   const Soa3<double>& out, std::size_t n) const;
  /// Float version of apply_soa().
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param in the raw x[], y[], z[].
  /// @param out the calibrated x[], y[], z[] (may be the same arrays as `in`).
  /// @param n number of samples.
  /// @return as for apply_aos().
  Status apply_soa(std::size_t sensor, Triad triad, const Soa3<const float>& in,
                   const Soa3<float>& out, std::size_t n) const;

  /// Calibrates n records that carry other fields (timestamp, temperature):
  /// record i's x, y, z are the three consecutive values at
  /// `in + i * in_stride_bytes` (bytes); only those three values of each
  /// output record are written.
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param in x of the first input record.
  /// @param in_stride_bytes distance between records, a multiple of
  ///        sizeof(double) and at least 3 * sizeof(double).
  /// @param out x of the first output record (may equal `in` with the same stride).
  /// @param out_stride_bytes as in_stride_bytes, for the output.
  /// @param n number of records.
  /// @return as for apply_aos(), and ErrorCode::invalid_argument for a bad stride.
  Status apply_strided(std::size_t sensor, Triad triad, const double* in,
                       std::size_t in_stride_bytes, double* out, std::size_t out_stride_bytes,
                       std::size_t n) const;
  /// Float version of apply_strided().
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @param in x of the first input record.
  /// @param in_stride_bytes distance between records, bytes.
  /// @param out x of the first output record.
  /// @param out_stride_bytes distance between output records, bytes.
  /// @param n number of records.
  /// @return as for the double version.
  Status apply_strided(std::size_t sensor, Triad triad, const float* in,
                       std::size_t in_stride_bytes, float* out, std::size_t out_stride_bytes,
                       std::size_t n) const;

  /// Calibrates frames of interleaved sensors: frame f holds one AoS sample
  /// of every sensor in index order, so sample j of frame f is at
  /// `in + 3 * (f * sensor_count() + j)` and is calibrated with sensor j's
  /// calibration of `triad` (a full-body suit delivering 17 sensors per tick).
  /// Every sensor needs a calibration of the triad.
  /// @param triad the triad.
  /// @param in 3 * sensor_count() * frames raw values.
  /// @param out receives as many calibrated values (may equal `in`).
  /// @param frames number of frames.
  /// @return as for apply_aos().
  Status apply_frames(Triad triad, const double* in, double* out, std::size_t frames) const;
  /// Float version of apply_frames().
  /// @param triad the triad.
  /// @param in 3 * sensor_count() * frames raw values.
  /// @param out receives as many calibrated values (may equal `in`).
  /// @param frames number of frames.
  /// @return as for apply_aos().
  Status apply_frames(Triad triad, const float* in, float* out, std::size_t frames) const;

  /// Non-finite samples seen for one triad of one sensor since create() or
  /// the last reset.
  /// @param sensor sensor index.
  /// @param triad the triad.
  /// @return the count (0 for a bad index).
  std::uint64_t non_finite_count(std::size_t sensor, Triad triad) const noexcept;
  /// Non-finite samples seen for all triads of one sensor.
  /// @param sensor sensor index.
  /// @return the sum over the triads (0 for a bad index).
  std::uint64_t non_finite_count(std::size_t sensor) const noexcept;
  /// Sets every non-finite count to zero.
  void reset_non_finite_counts() noexcept;

 private:
  StreamApplier() = default;
  // The inline one-sample path: true when it wrote a finite result; false
  // (output untouched) for everything apply_one_t() must handle.
  template <typename T>
  bool try_apply_one(std::size_t sensor, Triad triad, const T* in, T* out) const noexcept {
    const auto t = static_cast<std::size_t>(triad);
    if (sensor >= sensors_ || t >= kTriadCount) return false;
    // in and out not null, in one test: p - 1 has its top bit clear for
    // every p but 0 and the upper half of the address space, where no user
    // address lies (and a pointer there only takes the library's path).
    constexpr std::uintptr_t kUpperHalf = ~std::uintptr_t(0) >> 1;
    if (((reinterpret_cast<std::uintptr_t>(in) - 1) | (reinterpret_cast<std::uintptr_t>(out) - 1)) >
        kUpperHalf)
      return false;
    const detail::StreamSlot& sl = slots_[sensor * kTriadCount + t];
    constexpr auto acq = std::memory_order_acquire;
    const std::uint32_t s1 = sl.seq.load(acq);
    // No test of `present`: a slot without a calibration holds c = NaN, so
    // the result is not finite and the library reports the error.
    if ((s1 & 1u) != 0) return false;
    using A = detail::SlotArrays<T>;
    using detail::no_contract;
#if defined(__SSE2__) && IMUCAL_SLOT_PLAIN_READS
    // SSE2 (every x86-64): the columns as vectors, the same operations per
    // lane as below, in fewer loads and instructions (this path is bound by
    // instruction throughput) than with 12 scalars.
    if constexpr (sizeof(T) == sizeof(float)) {
      const float* s = detail::plain_values<float>(A::s(sl));
      const __m128 x = _mm_set1_ps(in[0]), y = _mm_set1_ps(in[1]), z = _mm_set1_ps(in[2]);
      const __m128 o =
          _mm_sub_ps(_mm_add_ps(_mm_add_ps(no_contract(_mm_mul_ps(_mm_load_ps(s), x)),
                                           no_contract(_mm_mul_ps(_mm_load_ps(s + 4), y))),
                                no_contract(_mm_mul_ps(_mm_load_ps(s + 8), z))),
                     _mm_load_ps(detail::plain_values<float>(A::c(sl))));
      std::atomic_thread_fence(acq);  // the plain loads above come before the next one
      if (sl.seq.load(std::memory_order_relaxed) != s1) return false;
      // v - v is 0 where v is finite and NaN elsewhere (ordered: not NaN).
      // Lane 3 is 0 x + 0 y + 0 z - 0: NaN only for a non-finite input, which
      // makes every row NaN too, so testing all four lanes is exact. A
      // non-finite value (or no calibration: c = NaN) goes to the library,
      // which counts it.
      const __m128 t = _mm_sub_ps(o, o);
      if (_mm_movemask_ps(_mm_cmpord_ps(t, t)) != 15) return false;
      _mm_storel_pi(reinterpret_cast<__m64*>(out), o);
      _mm_store_ss(out + 2, _mm_movehl_ps(o, o));
      return true;
    } else {
      const double* s = detail::plain_values<double>(A::s(sl));
      const double* c = detail::plain_values<double>(A::c(sl));
      const __m128d x = _mm_set1_pd(in[0]), y = _mm_set1_pd(in[1]), z = _mm_set1_pd(in[2]);
      // Rows r and r + 1 (r = 2: row 2 and the zero lane).
      const auto rows = [&](int r) {
        return _mm_sub_pd(_mm_add_pd(_mm_add_pd(no_contract(_mm_mul_pd(_mm_load_pd(s + r), x)),
                                                no_contract(_mm_mul_pd(_mm_load_pd(s + 4 + r), y))),
                                     no_contract(_mm_mul_pd(_mm_load_pd(s + 8 + r), z))),
                          _mm_load_pd(c + r));
      };
      const __m128d o01 = rows(0), o2 = rows(2);
      std::atomic_thread_fence(acq);
      if (sl.seq.load(std::memory_order_relaxed) != s1) return false;
      // As for float; the zero lane is o2's second.
      const __m128d t = _mm_add_pd(_mm_sub_pd(o01, o01), _mm_sub_pd(o2, o2));
      if (_mm_movemask_pd(_mm_cmpord_pd(t, t)) != 3) return false;
      _mm_storeu_pd(out, o01);
      _mm_store_sd(out + 2, o2);
      return true;
    }
#else
#if IMUCAL_SLOT_PLAIN_READS
    const T* s = detail::plain_values<T>(A::s(sl));
    const T* c = detail::plain_values<T>(A::c(sl));
    const auto value = [](const T& v) { return v; };
#else
    const auto* s = A::s(sl);
    const auto* c = A::c(sl);
    const auto value = [](const std::atomic<typename A::Bits>& v) { return A::load(v); };
#endif
    const T x = in[0], y = in[1], z = in[2];
    const T o0 = ((no_contract(value(s[0]) * x) + no_contract(value(s[4]) * y)) +
                  no_contract(value(s[8]) * z)) -
                 value(c[0]);
    const T o1 = ((no_contract(value(s[1]) * x) + no_contract(value(s[5]) * y)) +
                  no_contract(value(s[9]) * z)) -
                 value(c[1]);
    const T o2 = ((no_contract(value(s[2]) * x) + no_contract(value(s[6]) * y)) +
                  no_contract(value(s[10]) * z)) -
                 value(c[2]);
#if IMUCAL_SLOT_PLAIN_READS
    std::atomic_thread_fence(acq);  // the plain loads above come before the next one
#endif
    if (sl.seq.load(std::memory_order_relaxed) != s1) return false;
    const T sum = (o0 + o1) + o2;
    if (!(sum - sum == T(0))) return false;  // non-finite: counted by the library
    out[0] = o0;
    out[1] = o1;
    out[2] = o2;
    return true;
#endif
  }
  template <typename T>
  bool small_aos(std::size_t n) const noexcept {
    return n != 0 && n <= kInlineAosSamples &&
           (opt_.streaming_store_bytes == 0 || 3 * sizeof(T) * n < opt_.streaming_store_bytes);
  }
  template <typename T>
  detail::AosKernel<T> aos_kernel() const noexcept {
    if constexpr (sizeof(T) == sizeof(double))
      return aos_d_;
    else
      return aos_f_;
  }
  // apply_aos() for 1..kInlineAosSamples samples without streaming stores:
  // the checks of apply_aos_t() and the kernel call, inline; the rare
  // outcomes (a bad argument, no calibration, a non-finite value) go to the
  // library.
  template <typename T>
  Status apply_aos_inline(std::size_t sensor, Triad triad, const T* in, T* out,
                          std::size_t n) const {
    const auto t = static_cast<std::size_t>(triad);
    if (sensor >= sensors_ || t >= kTriadCount || in == nullptr || out == nullptr)
      return apply_aos_t(sensor, triad, in, out, n);
    const detail::KernelStatus ks =
        aos_kernel<T>()(slots_[sensor * kTriadCount + t], in, out, n, false);
    if (ks == detail::KernelStatus::ok) return Status();
    return aos_outcome(sensor, triad, out, n, ks);
  }
  Status aos_outcome(std::size_t sensor, Triad triad, double* out, std::size_t n,
                     detail::KernelStatus ks) const;
  Status aos_outcome(std::size_t sensor, Triad triad, float* out, std::size_t n,
                     detail::KernelStatus ks) const;
  Status check_slot(std::size_t sensor, Triad triad) const;
  Status one_error(std::size_t sensor, Triad triad, const void* in, const void* out) const;
  Status argument_error(std::size_t sensor, Triad triad, const char* fn, const char* what) const;
  Status frames_absent(Triad triad, std::size_t j0, std::size_t nb) const;
  template <typename Run, typename Fix>
  Status run_kernel(std::size_t sensor, Triad triad, bool args_ok, const char* fn, const char* what,
                    Run&& run, Fix&& fix) const;
  template <typename T>
  void fix_non_finite(std::size_t sensor, Triad triad, T* x, T* y, T* z, std::size_t step,
                      std::size_t n) const;
  template <typename T>
  Status apply_aos_t(std::size_t sensor, Triad triad, const T* in, T* out, std::size_t n) const;
  template <typename T>
  Status apply_soa_t(std::size_t sensor, Triad triad, const Soa3<const T>& in, const Soa3<T>& out,
                     std::size_t n) const;
  template <typename T>
  Status apply_strided_t(std::size_t sensor, Triad triad, const T* in, std::size_t in_stride,
                         T* out, std::size_t out_stride, std::size_t n) const;
  template <typename T>
  Status apply_frames_t(Triad triad, const T* in, T* out, std::size_t frames) const;
  template <typename T>
  Status apply_one_t(std::size_t sensor, Triad triad, const T* in, T* out) const;

  std::size_t sensors_ = 0;
  SimdLevel level_ = SimdLevel::portable;
  StreamApplierOptions opt_;
  const detail::StreamKernels* kernels_ = nullptr;
  detail::AosKernel<double> aos_d_ = nullptr;           // kernels_->aos_d, for the inline path
  detail::AosKernel<float> aos_f_ = nullptr;            // kernels_->aos_f
  std::unique_ptr<detail::StreamSlot[]> slots_;         // sensors_ * kTriadCount
  std::unique_ptr<detail::FrameTable[]> frame_tables_;  // kTriadCount
  std::unique_ptr<std::atomic<std::uint64_t>[]> non_finite_;  // sensors_ * kTriadCount
};

}  // namespace imucal
