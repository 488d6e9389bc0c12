// StreamApplier kernels with AVX2 intrinsics, selected at run time
// (stream_applier.cpp checks the CPU). Per component, every operation
// rounded, in the order of the portable kernels and of the inline one-sample
// path of stream_applier.hpp:
//   y_r = ((S_r0 * x + S_r1 * y) + S_r2 * z) - c_r
// so a sample's result never depends on the layout, on where a batch is
// split or on the kernel. No FMA: the functions are compiled for "avx2" only,
// so the compiler cannot contract a product and a sum either. (On CPUs with
// separate multiply and add pipes, such as Zen, the unfused form costs no
// throughput; elsewhere the kernels are bound by shuffles and memory.)
//
// Only the functions of this file carry the target attribute (no file-wide
// pragma), and all of them have internal linkage: no inline function shared
// with other translation units is compiled for AVX2.
#include "stream/stream_applier_kernels.hpp"

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
#define IMUCAL_HAVE_AVX2_KERNELS 1
#include <immintrin.h>

#include <cstdint>
#include <cstring>
#endif

namespace imucal::detail {

#if defined(IMUCAL_HAVE_AVX2_KERNELS)
namespace {

#define IMUCAL_AVX2 __attribute__((target("avx2")))
// For the helpers of the kernels: one call per kernel, coefficients in registers.
#define IMUCAL_AVX2_INLINE __attribute__((target("avx2"), always_inline)) inline

// ------------------------------------------------------------------ helpers
// Columns of S padded to four lanes (x, y, z, 0) and c, for the kernels that
// calibrate one sample per vector.
struct Cols4d {
  __m256d c0, c1, c2, c;
};
struct Cols4f {
  __m128 c0, c1, c2, c;
};
template <typename T>
struct ColsOf {
  using type = Cols4d;
};
template <>
struct ColsOf<float> {
  using type = Cols4f;
};
// A column (a, b, e, 0) from bit patterns, assembled in registers.
IMUCAL_AVX2_INLINE __m256d col(std::uint64_t a, std::uint64_t b, std::uint64_t e) {
  return _mm256_castsi256_pd(_mm256_set_epi64x(
      0, static_cast<long long>(e), static_cast<long long>(b), static_cast<long long>(a)));
}
IMUCAL_AVX2_INLINE __m128 col(std::uint32_t a, std::uint32_t b, std::uint32_t e) {
  return _mm_castsi128_ps(
      _mm_set_epi32(0, static_cast<int>(e), static_cast<int>(b), static_cast<int>(a)));
}
// Reads the columns of a slot (sequence lock as read_slot()) with integer
// loads assembled in registers; false when the slot holds no calibration.
template <typename T>
IMUCAL_AVX2_INLINE bool read_cols(const StreamSlot& sl, typename ColsOf<T>::type& k) {
  constexpr auto acq = std::memory_order_acquire;
  const auto* s = SlotArrays<T>::s(sl);
  const auto* c = SlotArrays<T>::c(sl);
  for (;;) {
    const std::uint32_t s1 = seq_begin(sl);
    const bool present = sl.present.load(acq) != 0;
    k.c0 = col(s[0].load(acq), s[1].load(acq), s[2].load(acq));
    k.c1 = col(s[4].load(acq), s[5].load(acq), s[6].load(acq));
    k.c2 = col(s[8].load(acq), s[9].load(acq), s[10].load(acq));
    k.c = col(c[0].load(acq), c[1].load(acq), c[2].load(acq));
    if (seq_unchanged(sl, s1)) return present;
  }
}
IMUCAL_AVX2 inline __m256d calib_lanes(const Cols4d& k, __m256d x, __m256d y, __m256d z) {
  const __m256d t = _mm256_add_pd(_mm256_mul_pd(k.c0, x), _mm256_mul_pd(k.c1, y));
  return _mm256_sub_pd(_mm256_add_pd(t, _mm256_mul_pd(k.c2, z)), k.c);
}
IMUCAL_AVX2 inline __m128 calib_lanes(const Cols4f& k, __m128 x, __m128 y, __m128 z) {
  const __m128 t = _mm_add_ps(_mm_mul_ps(k.c0, x), _mm_mul_ps(k.c1, y));
  return _mm_sub_ps(_mm_add_ps(t, _mm_mul_ps(k.c2, z)), k.c);
}
IMUCAL_AVX2 inline void store3(double* out, __m256d t) {
  _mm_storeu_pd(out, _mm256_castpd256_pd128(t));
  _mm_store_sd(out + 2, _mm256_extractf128_pd(t, 1));
}
IMUCAL_AVX2 inline void store3(float* out, __m128 t) {
  _mm_storel_pi(reinterpret_cast<__m64*>(out), t);
  _mm_store_ss(out + 2, _mm_movehl_ps(t, t));
}
IMUCAL_AVX2 inline bool all_finite(__m256d acc) {
  const __m256d d = _mm256_sub_pd(acc, acc);  // 0 when finite, NaN otherwise
  return _mm256_movemask_pd(_mm256_cmp_pd(d, _mm256_setzero_pd(), _CMP_EQ_OQ)) == 0xF;
}
IMUCAL_AVX2 inline bool all_finite(__m128 acc) {
  const __m128 d = _mm_sub_ps(acc, acc);
  return _mm_movemask_ps(_mm_cmpeq_ps(d, _mm_setzero_ps())) == 0xF;
}
IMUCAL_AVX2 inline bool all_finite(__m256 acc) {
  const __m256 d = _mm256_sub_ps(acc, acc);
  return _mm256_movemask_ps(_mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_EQ_OQ)) == 0xFF;
}
IMUCAL_AVX2 inline __m256d zero_like(__m256d) { return _mm256_setzero_pd(); }
IMUCAL_AVX2 inline __m128 zero_like(__m128) { return _mm_setzero_ps(); }
IMUCAL_AVX2 inline __m256d add_lanes(__m256d a, __m256d b) { return _mm256_add_pd(a, b); }
IMUCAL_AVX2 inline __m128 add_lanes(__m128 a, __m128 b) { return _mm_add_ps(a, b); }
// Four lanes (x, y, z and a spill onto the next sample's x).
IMUCAL_AVX2 inline void storeu4(double* p, __m256d v) { _mm256_storeu_pd(p, v); }
IMUCAL_AVX2 inline void storeu4(float* p, __m128 v) { _mm_storeu_ps(p, v); }
inline KernelStatus status_of(bool finite) {
  return finite ? KernelStatus::ok : KernelStatus::non_finite;
}
IMUCAL_AVX2 inline __m256d bcast(const double* p) { return _mm256_broadcast_sd(p); }
IMUCAL_AVX2 inline __m128 bcast(const float* p) { return _mm_broadcast_ss(p); }

// One component with scalar operations in the order of calib_lanes().
template <typename T>
IMUCAL_AVX2 inline T comp1(const Coeffs<T>& k, int r, T x, T y, T z) {
  return ((k.s[r][0] * x + k.s[r][1] * y) + k.s[r][2] * z) - k.c[r];
}

// Full-width vectors for the transposed (SoA-style) kernels.
template <typename T>
struct Wide;
template <>
struct Wide<double> {
  using V = __m256d;
  static constexpr std::size_t W = 4;
  IMUCAL_AVX2 static V set1(double v) { return _mm256_set1_pd(v); }
  IMUCAL_AVX2 static V load(const double* p) { return _mm256_loadu_pd(p); }
  IMUCAL_AVX2 static void store(double* p, V v) { _mm256_storeu_pd(p, v); }
  IMUCAL_AVX2 static V mul(V a, V b) { return _mm256_mul_pd(a, b); }
  IMUCAL_AVX2 static V sub(V a, V b) { return _mm256_sub_pd(a, b); }
  IMUCAL_AVX2 static V add(V a, V b) { return _mm256_add_pd(a, b); }
  IMUCAL_AVX2 static V zero() { return _mm256_setzero_pd(); }
};
template <>
struct Wide<float> {
  using V = __m256;
  static constexpr std::size_t W = 8;
  IMUCAL_AVX2 static V set1(float v) { return _mm256_set1_ps(v); }
  IMUCAL_AVX2 static V load(const float* p) { return _mm256_loadu_ps(p); }
  IMUCAL_AVX2 static void store(float* p, V v) { _mm256_storeu_ps(p, v); }
  IMUCAL_AVX2 static V mul(V a, V b) { return _mm256_mul_ps(a, b); }
  IMUCAL_AVX2 static V sub(V a, V b) { return _mm256_sub_ps(a, b); }
  IMUCAL_AVX2 static V add(V a, V b) { return _mm256_add_ps(a, b); }
  IMUCAL_AVX2 static V zero() { return _mm256_setzero_ps(); }
};

// The twelve coefficients broadcast to full vectors.
template <typename T>
struct Bcast {
  typename Wide<T>::V s00, s01, s02, s10, s11, s12, s20, s21, s22, c0, c1, c2;
};
IMUCAL_AVX2_INLINE __m256d vbits(std::uint64_t u) {
  return _mm256_broadcastsd_pd(_mm_castsi128_pd(_mm_cvtsi64_si128(static_cast<long long>(u))));
}
IMUCAL_AVX2_INLINE __m256 vbits(std::uint32_t u) {
  return _mm256_broadcastss_ps(_mm_castsi128_ps(_mm_cvtsi32_si128(static_cast<int>(u))));
}
// Reads the coefficients of a slot as broadcasts (sequence lock as
// read_slot()); false when the slot holds no calibration.
template <typename T>
IMUCAL_AVX2_INLINE bool read_bcast(const StreamSlot& sl, Bcast<T>& b) {
  constexpr auto acq = std::memory_order_acquire;
  const auto* s = SlotArrays<T>::s(sl);
  const auto* c = SlotArrays<T>::c(sl);
  for (;;) {
    const std::uint32_t s1 = seq_begin(sl);
    const bool present = sl.present.load(acq) != 0;
    b.s00 = vbits(s[0].load(acq));
    b.s10 = vbits(s[1].load(acq));
    b.s20 = vbits(s[2].load(acq));
    b.s01 = vbits(s[4].load(acq));
    b.s11 = vbits(s[5].load(acq));
    b.s21 = vbits(s[6].load(acq));
    b.s02 = vbits(s[8].load(acq));
    b.s12 = vbits(s[9].load(acq));
    b.s22 = vbits(s[10].load(acq));
    b.c0 = vbits(c[0].load(acq));
    b.c1 = vbits(c[1].load(acq));
    b.c2 = vbits(c[2].load(acq));
    if (seq_unchanged(sl, s1)) return present;
  }
}
IMUCAL_AVX2_INLINE double lane0(__m256d v) { return _mm256_cvtsd_f64(v); }
IMUCAL_AVX2_INLINE float lane0(__m256 v) { return _mm256_cvtss_f32(v); }
// One sample with scalar operations in the order of calib_wide().
template <typename T>
IMUCAL_AVX2_INLINE void calib_one(const Bcast<T>& b, const T* p, T* q) {
  const T x = p[0], y = p[1], z = p[2];
  const T o0 = ((lane0(b.s00) * x + lane0(b.s01) * y) + lane0(b.s02) * z) - lane0(b.c0);
  const T o1 = ((lane0(b.s10) * x + lane0(b.s11) * y) + lane0(b.s12) * z) - lane0(b.c1);
  const T o2 = ((lane0(b.s20) * x + lane0(b.s21) * y) + lane0(b.s22) * z) - lane0(b.c2);
  q[0] = o0;
  q[1] = o1;
  q[2] = o2;
}

// Three output vectors from the x, y, z vectors, in the order of calib_lanes().
template <typename T>
IMUCAL_AVX2_INLINE void calib_wide(const Bcast<T>& b, typename Wide<T>::V X, typename Wide<T>::V Y,
                                   typename Wide<T>::V Z, typename Wide<T>::V& o0,
                                   typename Wide<T>::V& o1, typename Wide<T>::V& o2) {
  using V = Wide<T>;
  o0 = V::sub(V::add(V::add(V::mul(b.s00, X), V::mul(b.s01, Y)), V::mul(b.s02, Z)), b.c0);
  o1 = V::sub(V::add(V::add(V::mul(b.s10, X), V::mul(b.s11, Y)), V::mul(b.s12, Z)), b.c1);
  o2 = V::sub(V::add(V::add(V::mul(b.s20, X), V::mul(b.s21, Y)), V::mul(b.s22, Z)), b.c2);
}

// Copies bytes with 32-byte non-temporal stores where the destination is aligned.
IMUCAL_AVX2 void nt_copy(void* dst, const void* src, std::size_t bytes) {
  auto* d = static_cast<char*>(dst);
  const auto* s = static_cast<const char*>(src);
  std::size_t head = (32 - (reinterpret_cast<std::uintptr_t>(d) & 31)) & 31;
  if (head > bytes) head = bytes;
  std::memcpy(d, s, head);
  d += head;
  s += head;
  bytes -= head;
  for (; bytes >= 64; bytes -= 64, d += 64, s += 64) {
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s));
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + 32));
    _mm256_stream_si256(reinterpret_cast<__m256i*>(d), a);
    _mm256_stream_si256(reinterpret_cast<__m256i*>(d + 32), b);
  }
  for (; bytes >= 32; bytes -= 32, d += 32, s += 32)
    _mm256_stream_si256(reinterpret_cast<__m256i*>(d),
                        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s)));
  std::memcpy(d, s, bytes);
}

// Samples per chunk of the streaming-store path (computed in L1, then streamed).
constexpr std::size_t kChunk = 512;

// ------------------------------------------------------------- one sample
// Scalar operations: the coefficients go from the slot to registers and
// straight into the arithmetic.
template <typename T>
IMUCAL_AVX2 KernelStatus one(const StreamSlot& sl, const T* in, T* out) {
  Coeffs<T> k;
  if (!read_slot(sl, k)) return KernelStatus::absent;
  const T x = in[0], y = in[1], z = in[2];
  const T o0 = comp1(k, 0, x, y, z), o1 = comp1(k, 1, x, y, z), o2 = comp1(k, 2, x, y, z);
  out[0] = o0;
  out[1] = o1;
  out[2] = o2;
  const T s = (o0 + o1) + o2;
  return status_of(s - s == T(0));
}

// ------------------------------------------------------------------- AoS
// Groups of samples whose three vectors v0 v1 v2 hold, per 128-bit lane
// (double: the whole vector holds one group of four; float: each lane holds
// one group of four, two groups per iteration):
//   v0 = x0 y0 z0 x1 | v1 = y1 z1 x2 y2 | v2 = z2 x3 y3 z3
// transposed to x, y, z vectors, calibrated as in the SoA kernel and
// transposed back. Samples outside whole groups go one per vector with the
// same per-component operations.
IMUCAL_AVX2_INLINE void aos_group(const Bcast<double>& b, const double* p, double* q,
                                  __m256d& acc) {
  const __m256d v0 = _mm256_loadu_pd(p), v1 = _mm256_loadu_pd(p + 4), v2 = _mm256_loadu_pd(p + 8);
  const __m256d a = _mm256_permute2f128_pd(v0, v1, 0x30);  // x0 y0 x2 y2
  const __m256d c = _mm256_permute2f128_pd(v0, v2, 0x21);  // z0 x1 z2 x3
  const __m256d r = _mm256_permute2f128_pd(v1, v2, 0x30);  // y1 z1 y3 z3
  const __m256d X = _mm256_blend_pd(a, c, 0xA);
  const __m256d Y = _mm256_shuffle_pd(a, r, 0x5);
  const __m256d Z = _mm256_blend_pd(c, r, 0xA);
  __m256d o0, o1, o2;
  calib_wide(b, X, Y, Z, o0, o1, o2);
  const __m256d pa = _mm256_shuffle_pd(o0, o1, 0x0);  // x0 y0 x2 y2
  const __m256d pb = _mm256_blend_pd(o2, o0, 0xA);    // z0 x1 z2 x3
  const __m256d pr = _mm256_shuffle_pd(o1, o2, 0xF);  // y1 z1 y3 z3
  _mm256_storeu_pd(q, _mm256_permute2f128_pd(pa, pb, 0x20));
  _mm256_storeu_pd(q + 4, _mm256_permute2f128_pd(pr, pa, 0x30));
  _mm256_storeu_pd(q + 8, _mm256_permute2f128_pd(pb, pr, 0x31));
  acc = _mm256_add_pd(acc, _mm256_add_pd(_mm256_add_pd(o0, o1), o2));
}

IMUCAL_AVX2_INLINE void aos_group(const Bcast<float>& b, const float* p, float* q, __m256& acc) {
  // Eight samples: lane 0 holds samples 0-3, lane 1 samples 4-7.
  const __m256 l0 = _mm256_loadu_ps(p), l1 = _mm256_loadu_ps(p + 8), l2 = _mm256_loadu_ps(p + 16);
  const __m256 v0 = _mm256_permute2f128_ps(l0, l1, 0x30);
  const __m256 v1 = _mm256_permute2f128_ps(l0, l2, 0x21);
  const __m256 v2 = _mm256_permute2f128_ps(l1, l2, 0x30);
  const __m256 t1 = _mm256_shuffle_ps(v1, v2, _MM_SHUFFLE(0, 1, 0, 2));  // x2 . x3 .
  const __m256 X = _mm256_shuffle_ps(v0, t1, _MM_SHUFFLE(2, 0, 3, 0));
  const __m256 ya = _mm256_shuffle_ps(v0, v1, _MM_SHUFFLE(0, 0, 0, 1));  // y0 . y1 .
  const __m256 yb = _mm256_shuffle_ps(v1, v2, _MM_SHUFFLE(0, 2, 0, 3));  // y2 . y3 .
  const __m256 Y = _mm256_shuffle_ps(ya, yb, _MM_SHUFFLE(2, 0, 2, 0));
  const __m256 za = _mm256_shuffle_ps(v0, v1, _MM_SHUFFLE(0, 1, 0, 2));  // z0 . z1 .
  const __m256 zb = _mm256_shuffle_ps(v2, v2, _MM_SHUFFLE(0, 3, 0, 0));  // z2 . z3 .
  const __m256 Z = _mm256_shuffle_ps(za, zb, _MM_SHUFFLE(2, 0, 2, 0));
  __m256 a, bb, c;
  calib_wide(b, X, Y, Z, a, bb, c);
  // w0 = a0 b0 c0 a1 | w1 = b1 c1 a2 b2 | w2 = c2 a3 b3 c3 per lane.
  const __m256 w0 = _mm256_shuffle_ps(_mm256_shuffle_ps(a, bb, _MM_SHUFFLE(0, 0, 1, 0)),
                                      _mm256_shuffle_ps(c, a, _MM_SHUFFLE(1, 1, 0, 0)),
                                      _MM_SHUFFLE(2, 0, 2, 0));
  const __m256 w1 = _mm256_shuffle_ps(_mm256_shuffle_ps(bb, c, _MM_SHUFFLE(1, 1, 1, 1)),
                                      _mm256_shuffle_ps(a, bb, _MM_SHUFFLE(2, 2, 2, 2)),
                                      _MM_SHUFFLE(2, 0, 2, 0));
  const __m256 w2 = _mm256_shuffle_ps(_mm256_shuffle_ps(c, a, _MM_SHUFFLE(3, 3, 2, 2)),
                                      _mm256_shuffle_ps(bb, c, _MM_SHUFFLE(3, 3, 3, 3)),
                                      _MM_SHUFFLE(2, 0, 2, 0));
  _mm256_storeu_ps(q, _mm256_permute2f128_ps(w0, w1, 0x20));
  _mm256_storeu_ps(q + 8, _mm256_permute2f128_ps(w2, w0, 0x30));
  _mm256_storeu_ps(q + 16, _mm256_permute2f128_ps(w1, w2, 0x31));
  acc = _mm256_add_ps(acc, _mm256_add_ps(_mm256_add_ps(a, bb), c));
}

// The whole groups of samples [0, n); returns the number of samples done.
template <typename T>
IMUCAL_AVX2_INLINE std::size_t aos_groups(const Bcast<T>& b, const T* in, T* out, std::size_t n,
                                          typename Wide<T>::V& acc) {
  constexpr std::size_t G = Wide<T>::W == 4 ? 4 : 8;  // samples per group
  std::size_t i = 0;
  for (; i + G <= n; i += G) aos_group(b, in + 3 * i, out + 3 * i, acc);
  return i;
}

// Samples [0, n): whole groups, then one per vector. acc collects every
// output (the single-sample vectors fold into lane 0..3).
template <typename T>
IMUCAL_AVX2_INLINE void aos_run(const Bcast<T>& b, const T* in, T* out, std::size_t n,
                                typename Wide<T>::V& acc, T& acc1) {
  std::size_t i = aos_groups<T>(b, in, out, n, acc);
  for (; i < n; ++i) {
    T* q = out + 3 * i;
    calib_one(b, in + 3 * i, q);
    acc1 += (q[0] + q[1]) + q[2];
  }
}

// Out-of-place batches larger than the caches: head samples until the output
// is 32-byte aligned, then chunks computed into an L1 buffer and streamed out
// with non-temporal stores (no read-for-ownership of the output).
template <typename T>
__attribute__((target("avx2"), noinline)) void aos_stream(const Bcast<T>& b, const T* in, T* out,
                                                          std::size_t n, typename Wide<T>::V& acc,
                                                          T& acc1) {
  std::size_t i = 0;
  while (i < n && (reinterpret_cast<std::uintptr_t>(out + 3 * i) & 31) != 0 && i < 8) ++i;
  aos_run<T>(b, in, out, i, acc, acc1);
  alignas(32) T buf[3 * kChunk];
  for (; i + kChunk <= n; i += kChunk) {
    aos_groups<T>(b, in + 3 * i, buf, kChunk, acc);  // kChunk: whole groups
    nt_copy(out + 3 * i, buf, sizeof(T) * 3 * kChunk);
  }
  _mm_sfence();
  aos_run<T>(b, in + 3 * i, out + 3 * i, n - i, acc, acc1);
}

template <typename T>
IMUCAL_AVX2 KernelStatus aos(const StreamSlot& sl, const T* in, T* out, std::size_t n,
                             bool stream) {
  using V = Wide<T>;
  Bcast<T> b;
  if (!read_bcast(sl, b)) return KernelStatus::absent;
  auto acc = V::zero();
  T acc1 = 0;
  if (!stream || n < 2 * kChunk)
    aos_run<T>(b, in, out, n, acc, acc1);
  else
    aos_stream<T>(b, in, out, n, acc, acc1);
  return status_of(all_finite(acc) && acc1 - acc1 == T(0));
}

// ------------------------------------------------------------------- SoA
// Samples [0, n) of arrays x, y, z -> ox, oy, oz; the accumulators collect
// every output.
template <typename T>
IMUCAL_AVX2_INLINE void soa_block(const Bcast<T>& b, const T* x, const T* y, const T* z, T* ox,
                                  T* oy, T* oz, std::size_t n, typename Wide<T>::V& acc_io,
                                  T& acc1) {
  using V = Wide<T>;
  auto acc = acc_io;  // in a register through the loop
  std::size_t i = 0;
  for (; i + V::W <= n; i += V::W) {
    typename V::V o0, o1, o2;
    calib_wide(b, V::load(x + i), V::load(y + i), V::load(z + i), o0, o1, o2);
    V::store(ox + i, o0);
    V::store(oy + i, o1);
    V::store(oz + i, o2);
    acc = V::add(acc, V::add(V::add(o0, o1), o2));
  }
  for (; i < n; ++i) {
    const T p[3] = {x[i], y[i], z[i]};
    T q[3];
    calib_one(b, p, q);
    ox[i] = q[0];
    oy[i] = q[1];
    oz[i] = q[2];
    acc1 += (q[0] + q[1]) + q[2];
  }
  acc_io = acc;
}

// As aos_stream(), for three arrays.
template <typename T>
__attribute__((target("avx2"), noinline)) void soa_stream(const Bcast<T>& b,
                                                          const Soa3<const T>& in,
                                                          const Soa3<T>& out, std::size_t n,
                                                          typename Wide<T>::V& acc, T& acc1) {
  alignas(32) T buf[3][kChunk];
  std::size_t i = 0;
  for (; i + kChunk <= n; i += kChunk) {
    soa_block<T>(b, in.x + i, in.y + i, in.z + i, buf[0], buf[1], buf[2], kChunk, acc, acc1);
    nt_copy(out.x + i, buf[0], sizeof(T) * kChunk);
    nt_copy(out.y + i, buf[1], sizeof(T) * kChunk);
    nt_copy(out.z + i, buf[2], sizeof(T) * kChunk);
  }
  _mm_sfence();
  soa_block<T>(b, in.x + i, in.y + i, in.z + i, out.x + i, out.y + i, out.z + i, n - i, acc, acc1);
}

template <typename T>
IMUCAL_AVX2 KernelStatus soa(const StreamSlot& sl, const Soa3<const T>& in, const Soa3<T>& out,
                             std::size_t n, bool stream) {
  using V = Wide<T>;
  Bcast<T> b;
  if (!read_bcast(sl, b)) return KernelStatus::absent;
  auto acc = V::zero();
  T acc1 = 0;
  if (!stream || n < 2 * kChunk)
    soa_block<T>(b, in.x, in.y, in.z, out.x, out.y, out.z, n, acc, acc1);
  else
    soa_stream<T>(b, in, out, n, acc, acc1);
  return status_of(all_finite(acc) && acc1 - acc1 == T(0));
}

// --------------------------------------------------------------- strided
template <typename T>
IMUCAL_AVX2 KernelStatus strided(const StreamSlot& sl, const T* in, std::size_t in_step, T* out,
                                 std::size_t out_step, std::size_t n) {
  typename ColsOf<T>::type c;
  if (!read_cols<T>(sl, c)) return KernelStatus::absent;
  auto acc = zero_like(c.c);
  for (std::size_t i = 0; i < n; ++i) {
    const T* p = in + i * in_step;
    const auto t = calib_lanes(c, bcast(p), bcast(p + 1), bcast(p + 2));
    store3(out + i * out_step, t);
    acc = add_lanes(acc, t);
  }
  return status_of(all_finite(acc));
}

// ---------------------------------------------------------------- frames
// One sample per vector, each with its sensor's columns (kept on the stack,
// written and read as whole vectors).
template <typename T>
IMUCAL_AVX2 KernelStatus frames(const StreamSlot* slots, std::size_t slot_step,
                                const FrameTable& /*table*/, std::size_t /*j0*/, std::size_t nk,
                                const T* in, T* out, std::size_t nf, std::size_t row_step,
                                bool /*stream*/) {
  typename ColsOf<T>::type cols[kFrameBlock];
  for (std::size_t j = 0; j < nk; ++j)
    if (!read_cols<T>(slots[j * slot_step], cols[j])) return KernelStatus::absent;
  if (nk == 0) return KernelStatus::ok;
  auto acc = zero_like(cols[0].c);
  for (std::size_t f = 0; f < nf; ++f) {
    const T* p = in + f * row_step;
    T* q = out + f * row_step;
    auto x = bcast(p), y = bcast(p + 1), z = bcast(p + 2);
    std::size_t j = 0;
    for (; j + 1 < nk; ++j) {
      const auto t = calib_lanes(cols[j], x, y, z);
      // Sample j+1 is loaded before sample j's 4-lane store spills onto its x.
      const T* pn = p + 3 * (j + 1);
      x = bcast(pn);
      y = bcast(pn + 1);
      z = bcast(pn + 2);
      storeu4(q + 3 * j, t);
      acc = add_lanes(acc, t);
    }
    const auto t = calib_lanes(cols[j], x, y, z);
    store3(q + 3 * j, t);
    acc = add_lanes(acc, t);
  }
  return status_of(all_finite(acc));
}

const StreamKernels kAvx2 = {
    one<double>, one<float>,      aos<double>,    aos<float>,     soa<double>,
    soa<float>,  strided<double>, strided<float>, frames<double>, frames<float>,
};

}  // namespace

const StreamKernels* stream_kernels_avx2() noexcept { return &kAvx2; }
bool cpu_has_avx2() noexcept { return __builtin_cpu_supports("avx2"); }

#else

const StreamKernels* stream_kernels_avx2() noexcept { return nullptr; }
bool cpu_has_avx2() noexcept { return false; }

#endif

}  // namespace imucal::detail
