// StreamApplier kernels with AVX2 + FMA intrinsics, selected at run time
// (stream_applier.cpp checks the CPU). Per component:
//   t = S_r0 * x;  t = fma(S_r1, y, t);  t = fma(S_r2, z, t);  y_r = t - c_r
// in every kernel and for the scalar tails, so a sample's result never
// depends on the layout or on where a batch is split.
//
// Only the functions of this file carry the target attribute (no file-wide
// pragma), and all of them have internal linkage: no inline function shared
// with other translation units is compiled for AVX2.
#include "stream_applier_kernels.hpp"

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
#define IMUCAL_HAVE_AVX2_KERNELS 1
#include <immintrin.h>

#include <cstdint>
#include <cstring>
#endif

namespace imucal::detail {

#if defined(IMUCAL_HAVE_AVX2_KERNELS)
namespace {

#define IMUCAL_AVX2 __attribute__((target("avx2,fma")))

// ------------------------------------------------------------------ helpers
struct Cols4d {
  __m256d c0, c1, c2, c;
};
// Built from scalar loads: the coefficients were just stored one by one
// (the snapshot), and a vector load of them would stall on store forwarding.
IMUCAL_AVX2 inline __m256d set4(const double* p) { return _mm256_set_pd(p[3], p[2], p[1], p[0]); }
IMUCAL_AVX2 inline __m128 set4(const float* p) { return _mm_set_ps(p[3], p[2], p[1], p[0]); }
IMUCAL_AVX2 inline Cols4d load_cols(const StreamCoeffs<double>& k) {
  return {set4(k.col[0]), set4(k.col[1]), set4(k.col[2]), set4(k.c)};
}
IMUCAL_AVX2 inline __m256d calib_lanes(const Cols4d& k, __m256d x, __m256d y, __m256d z) {
  __m256d t = _mm256_mul_pd(k.c0, x);
  t = _mm256_fmadd_pd(k.c1, y, t);
  t = _mm256_fmadd_pd(k.c2, z, t);
  return _mm256_sub_pd(t, k.c);
}
IMUCAL_AVX2 inline void store3(double* out, __m256d t) {
  _mm_storeu_pd(out, _mm256_castpd256_pd128(t));
  _mm_store_sd(out + 2, _mm256_extractf128_pd(t, 1));
}
IMUCAL_AVX2 inline bool all_finite(__m256d acc) {
  const __m256d d = _mm256_sub_pd(acc, acc);  // 0 when finite, NaN otherwise
  return _mm256_movemask_pd(_mm256_cmp_pd(d, _mm256_setzero_pd(), _CMP_EQ_OQ)) == 0xF;
}

struct Cols4f {
  __m128 c0, c1, c2, c;
};
IMUCAL_AVX2 inline Cols4f load_cols(const StreamCoeffs<float>& k) {
  return {set4(k.col[0]), set4(k.col[1]), set4(k.col[2]), set4(k.c)};
}
IMUCAL_AVX2 inline __m128 calib_lanes(const Cols4f& k, __m128 x, __m128 y, __m128 z) {
  __m128 t = _mm_mul_ps(k.c0, x);
  t = _mm_fmadd_ps(k.c1, y, t);
  t = _mm_fmadd_ps(k.c2, z, t);
  return _mm_sub_ps(t, k.c);
}
IMUCAL_AVX2 inline void store3(float* out, __m128 t) {
  _mm_storel_pi(reinterpret_cast<__m64*>(out), t);
  _mm_store_ss(out + 2, _mm_movehl_ps(t, t));
}
IMUCAL_AVX2 inline bool all_finite(__m128 acc) {
  const __m128 d = _mm_sub_ps(acc, acc);
  return _mm_movemask_ps(_mm_cmpeq_ps(d, _mm_setzero_ps())) == 0xF;
}

IMUCAL_AVX2 inline __m256d bcast(const double* p) { return _mm256_broadcast_sd(p); }
IMUCAL_AVX2 inline __m128 bcast(const float* p) { return _mm_broadcast_ss(p); }

template <typename T>
struct Lanes;
template <>
struct Lanes<double> {
  using V = __m256d;
  using C = Cols4d;
  IMUCAL_AVX2 static V zero() { return _mm256_setzero_pd(); }
  IMUCAL_AVX2 static V add(V a, V b) { return _mm256_add_pd(a, b); }
  IMUCAL_AVX2 static void storeu4(double* p, V v) { _mm256_storeu_pd(p, v); }
};
template <>
struct Lanes<float> {
  using V = __m128;
  using C = Cols4f;
  IMUCAL_AVX2 static V zero() { return _mm_setzero_ps(); }
  IMUCAL_AVX2 static V add(V a, V b) { return _mm_add_ps(a, b); }
  IMUCAL_AVX2 static void storeu4(float* p, V v) { _mm_storeu_ps(p, v); }
};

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
template <typename T>
IMUCAL_AVX2 bool one(const StreamCoeffs<T>& k, const T* in, T* out) {
  const auto c = load_cols(k);
  const auto t = calib_lanes(c, bcast(in), bcast(in + 1), bcast(in + 2));
  store3(out, t);
  return all_finite(t);
}

// ------------------------------------------------------------------- AoS
// One sample per vector (lanes x, y, z, 0). The 4-lane store of sample i
// spills one value onto sample i+1's x, which that sample then overwrites;
// sample i+1 is loaded before sample i is stored, so in place is safe. The
// last sample is stored with exactly three values.
template <typename T>
IMUCAL_AVX2 typename Lanes<T>::V aos_direct(const typename Lanes<T>::C& c, const T* in, T* out,
                                            std::size_t n, typename Lanes<T>::V acc) {
  using L = Lanes<T>;
  if (n == 0) return acc;
  auto x = bcast(in), y = bcast(in + 1), z = bcast(in + 2);
  std::size_t i = 0;
  for (; i + 1 < n; ++i) {
    const auto t = calib_lanes(c, x, y, z);
    const T* q = in + 3 * (i + 1);
    x = bcast(q);
    y = bcast(q + 1);
    z = bcast(q + 2);
    L::storeu4(out + 3 * i, t);
    acc = L::add(acc, t);
  }
  const auto t = calib_lanes(c, x, y, z);
  store3(out + 3 * i, t);
  return L::add(acc, t);
}

// Double: four samples (three vectors) at a time, transposed to x, y, z
// vectors, calibrated as in the SoA kernel and transposed back; the tail
// goes sample by sample with the same per-component operations.
//   v0 = x0 y0 z0 x1 | v1 = y1 z1 x2 y2 | v2 = z2 x3 y3 z3
IMUCAL_AVX2 __m256d aos_direct4(const Cols4d& c, const StreamCoeffs<double>& k, const double* in,
                               double* out, std::size_t n, __m256d acc) {
  const __m256d s00 = _mm256_set1_pd(k.col[0][0]), s01 = _mm256_set1_pd(k.col[1][0]),
                s02 = _mm256_set1_pd(k.col[2][0]), s10 = _mm256_set1_pd(k.col[0][1]),
                s11 = _mm256_set1_pd(k.col[1][1]), s12 = _mm256_set1_pd(k.col[2][1]),
                s20 = _mm256_set1_pd(k.col[0][2]), s21 = _mm256_set1_pd(k.col[1][2]),
                s22 = _mm256_set1_pd(k.col[2][2]), c0 = _mm256_set1_pd(k.c[0]),
                c1 = _mm256_set1_pd(k.c[1]), c2 = _mm256_set1_pd(k.c[2]);
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const double* p = in + 3 * i;
    const __m256d v0 = _mm256_loadu_pd(p), v1 = _mm256_loadu_pd(p + 4), v2 = _mm256_loadu_pd(p + 8);
    const __m256d a = _mm256_permute2f128_pd(v0, v1, 0x30);  // x0 y0 x2 y2
    const __m256d b = _mm256_permute2f128_pd(v0, v2, 0x21);  // z0 x1 z2 x3
    const __m256d r = _mm256_permute2f128_pd(v1, v2, 0x30);  // y1 z1 y3 z3
    const __m256d X = _mm256_blend_pd(a, b, 0xA);
    const __m256d Y = _mm256_shuffle_pd(a, r, 0x5);
    const __m256d Z = _mm256_blend_pd(b, r, 0xA);
    const __m256d o0 = _mm256_sub_pd(_mm256_fmadd_pd(s02, Z, _mm256_fmadd_pd(s01, Y, _mm256_mul_pd(s00, X))), c0);
    const __m256d o1 = _mm256_sub_pd(_mm256_fmadd_pd(s12, Z, _mm256_fmadd_pd(s11, Y, _mm256_mul_pd(s10, X))), c1);
    const __m256d o2 = _mm256_sub_pd(_mm256_fmadd_pd(s22, Z, _mm256_fmadd_pd(s21, Y, _mm256_mul_pd(s20, X))), c2);
    const __m256d pa = _mm256_shuffle_pd(o0, o1, 0x0);  // x0 y0 x2 y2
    const __m256d pb = _mm256_blend_pd(o2, o0, 0xA);    // z0 x1 z2 x3
    const __m256d pr = _mm256_shuffle_pd(o1, o2, 0xF);  // y1 z1 y3 z3
    double* q = out + 3 * i;
    _mm256_storeu_pd(q, _mm256_permute2f128_pd(pa, pb, 0x20));
    _mm256_storeu_pd(q + 4, _mm256_permute2f128_pd(pr, pa, 0x30));
    _mm256_storeu_pd(q + 8, _mm256_permute2f128_pd(pb, pr, 0x31));
    acc = _mm256_add_pd(acc, _mm256_add_pd(_mm256_add_pd(o0, o1), o2));
  }
  for (; i < n; ++i) {
    const double* p = in + 3 * i;
    const __m256d t = calib_lanes(c, bcast(p), bcast(p + 1), bcast(p + 2));
    store3(out + 3 * i, t);
    acc = _mm256_add_pd(acc, t);
  }
  return acc;
}

template <typename T>
IMUCAL_AVX2 typename Lanes<T>::V aos_run(const typename Lanes<T>::C& c, const StreamCoeffs<T>& k,
                                         const T* in, T* out, std::size_t n,
                                         typename Lanes<T>::V acc) {
  if constexpr (sizeof(T) == 8)
    return aos_direct4(c, k, in, out, n, acc);
  else
    return aos_direct<T>(c, in, out, n, acc);
}

template <typename T>
IMUCAL_AVX2 bool aos(const StreamCoeffs<T>& k, const T* in, T* out, std::size_t n, bool stream) {
  using L = Lanes<T>;
  const auto c = load_cols(k);
  auto acc = L::zero();
  if (!stream || n < 2 * kChunk) {
    return all_finite(aos_run<T>(c, k, in, out, n, acc));
  }
  // Head samples until the output is 32-byte aligned, then chunks computed
  // into an L1 buffer and streamed out.
  std::size_t i = 0;
  while (i < n && (reinterpret_cast<std::uintptr_t>(out + 3 * i) & 31) != 0 && i < 8) ++i;
  acc = aos_run<T>(c, k, in, out, i, acc);
  alignas(32) T buf[3 * kChunk + 4];
  for (; i + kChunk <= n; i += kChunk) {
    acc = aos_run<T>(c, k, in + 3 * i, buf, kChunk, acc);
    nt_copy(out + 3 * i, buf, sizeof(T) * 3 * kChunk);
  }
  _mm_sfence();
  return all_finite(aos_run<T>(c, k, in + 3 * i, out + 3 * i, n - i, acc));
}

// ------------------------------------------------------------------- SoA
IMUCAL_AVX2 inline double tail1(double s0, double s1, double s2, double cc, double x, double y,
                                double z) {
  __m128d t = _mm_mul_sd(_mm_set_sd(s0), _mm_set_sd(x));
  t = _mm_fmadd_sd(_mm_set_sd(s1), _mm_set_sd(y), t);
  t = _mm_fmadd_sd(_mm_set_sd(s2), _mm_set_sd(z), t);
  return _mm_cvtsd_f64(_mm_sub_sd(t, _mm_set_sd(cc)));
}
IMUCAL_AVX2 inline float tail1(float s0, float s1, float s2, float cc, float x, float y, float z) {
  __m128 t = _mm_mul_ss(_mm_set_ss(s0), _mm_set_ss(x));
  t = _mm_fmadd_ss(_mm_set_ss(s1), _mm_set_ss(y), t);
  t = _mm_fmadd_ss(_mm_set_ss(s2), _mm_set_ss(z), t);
  return _mm_cvtss_f32(_mm_sub_ss(t, _mm_set_ss(cc)));
}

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
  IMUCAL_AVX2 static V fma(V a, V b, V c) { return _mm256_fmadd_pd(a, b, c); }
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
  IMUCAL_AVX2 static V fma(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
  IMUCAL_AVX2 static V sub(V a, V b) { return _mm256_sub_ps(a, b); }
  IMUCAL_AVX2 static V add(V a, V b) { return _mm256_add_ps(a, b); }
  IMUCAL_AVX2 static V zero() { return _mm256_setzero_ps(); }
};
IMUCAL_AVX2 inline bool all_finite_wide(__m256d a) { return all_finite(a); }
IMUCAL_AVX2 inline bool all_finite_wide(__m256 a) {
  const __m256 d = _mm256_sub_ps(a, a);
  return _mm256_movemask_ps(_mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_EQ_OQ)) == 0xFF;
}

// Samples [0, n) of arrays x, y, z -> ox, oy, oz; the three accumulators
// collect every output.
template <typename T>
IMUCAL_AVX2 void soa_block(const StreamCoeffs<T>& k, const T* x, const T* y, const T* z, T* ox,
                           T* oy, T* oz, std::size_t n, typename Wide<T>::V& a0_io,
                           typename Wide<T>::V& a1_io, typename Wide<T>::V& a2_io, T& as) {
  using V = Wide<T>;
  auto a0 = a0_io, a1 = a1_io, a2 = a2_io;  // in registers through the loop
  const auto s00 = V::set1(k.col[0][0]), s01 = V::set1(k.col[1][0]), s02 = V::set1(k.col[2][0]);
  const auto s10 = V::set1(k.col[0][1]), s11 = V::set1(k.col[1][1]), s12 = V::set1(k.col[2][1]);
  const auto s20 = V::set1(k.col[0][2]), s21 = V::set1(k.col[1][2]), s22 = V::set1(k.col[2][2]);
  const auto c0 = V::set1(k.c[0]), c1 = V::set1(k.c[1]), c2 = V::set1(k.c[2]);
  std::size_t i = 0;
  for (; i + V::W <= n; i += V::W) {
    const auto X = V::load(x + i), Y = V::load(y + i), Z = V::load(z + i);
    const auto o0 = V::sub(V::fma(s02, Z, V::fma(s01, Y, V::mul(s00, X))), c0);
    const auto o1 = V::sub(V::fma(s12, Z, V::fma(s11, Y, V::mul(s10, X))), c1);
    const auto o2 = V::sub(V::fma(s22, Z, V::fma(s21, Y, V::mul(s20, X))), c2);
    V::store(ox + i, o0);
    V::store(oy + i, o1);
    V::store(oz + i, o2);
    a0 = V::add(a0, o0);
    a1 = V::add(a1, o1);
    a2 = V::add(a2, o2);
  }
  for (; i < n; ++i) {
    const T xi = x[i], yi = y[i], zi = z[i];
    const T o0 = tail1(k.col[0][0], k.col[1][0], k.col[2][0], k.c[0], xi, yi, zi);
    const T o1 = tail1(k.col[0][1], k.col[1][1], k.col[2][1], k.c[1], xi, yi, zi);
    const T o2 = tail1(k.col[0][2], k.col[1][2], k.col[2][2], k.c[2], xi, yi, zi);
    ox[i] = o0;
    oy[i] = o1;
    oz[i] = o2;
    as += (o0 + o1) + o2;
  }
  a0_io = a0;
  a1_io = a1;
  a2_io = a2;
}

template <typename T>
IMUCAL_AVX2 bool soa(const StreamCoeffs<T>& k, const T* const in[3], T* const out[3],
                     std::size_t n, bool stream) {
  using V = Wide<T>;
  auto a0 = V::zero(), a1 = V::zero(), a2 = V::zero();
  T as = 0;
  if (!stream || n < 2 * kChunk) {
    soa_block<T>(k, in[0], in[1], in[2], out[0], out[1], out[2], n, a0, a1, a2, as);
  } else {
    alignas(32) T buf[3][kChunk];
    std::size_t i = 0;
    for (; i + kChunk <= n; i += kChunk) {
      soa_block<T>(k, in[0] + i, in[1] + i, in[2] + i, buf[0], buf[1], buf[2], kChunk, a0, a1,
                   a2, as);
      for (int r = 0; r < 3; ++r) nt_copy(out[r] + i, buf[r], sizeof(T) * kChunk);
    }
    _mm_sfence();
    soa_block<T>(k, in[0] + i, in[1] + i, in[2] + i, out[0] + i, out[1] + i, out[2] + i, n - i,
                 a0, a1, a2, as);
  }
  return all_finite_wide(V::add(V::add(a0, a1), a2)) && as - as == T(0);
}

// --------------------------------------------------------------- strided
template <typename T>
IMUCAL_AVX2 bool strided(const StreamCoeffs<T>& k, const T* in, std::size_t in_step, T* out,
                         std::size_t out_step, std::size_t n) {
  using L = Lanes<T>;
  const auto c = load_cols(k);
  auto acc = L::zero();
  for (std::size_t i = 0; i < n; ++i) {
    const T* p = in + i * in_step;
    const auto t = calib_lanes(c, bcast(p), bcast(p + 1), bcast(p + 2));
    store3(out + i * out_step, t);
    acc = L::add(acc, t);
  }
  return all_finite(acc);
}

// ---------------------------------------------------------------- frames
template <typename T>
IMUCAL_AVX2 bool frames(const StreamCoeffs<T>* k, std::size_t nk, const T* in, T* out,
                        std::size_t nf, std::size_t row_step) {
  using L = Lanes<T>;
  auto acc = L::zero();
  if (nk == 0) return true;
  for (std::size_t f = 0; f < nf; ++f) {
    const T* p = in + f * row_step;
    T* q = out + f * row_step;
    auto x = bcast(p), y = bcast(p + 1), z = bcast(p + 2);
    std::size_t j = 0;
    for (; j + 1 < nk; ++j) {
      const auto t = calib_lanes(load_cols(k[j]), x, y, z);
      const T* pn = p + 3 * (j + 1);
      x = bcast(pn);
      y = bcast(pn + 1);
      z = bcast(pn + 2);
      L::storeu4(q + 3 * j, t);
      acc = L::add(acc, t);
    }
    const auto t = calib_lanes(load_cols(k[j]), x, y, z);
    store3(q + 3 * j, t);
    acc = L::add(acc, t);
  }
  return all_finite(acc);
}

const StreamKernels kAvx2 = {
    one<double>,     one<float>,     aos<double>,    aos<float>,    soa<double>,
    soa<float>,      strided<double>, strided<float>, frames<double>, frames<float>,
};

}  // namespace

const StreamKernels* stream_kernels_avx2() noexcept { return &kAvx2; }
bool cpu_has_avx2_fma() noexcept {
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

#else

const StreamKernels* stream_kernels_avx2() noexcept { return nullptr; }
bool cpu_has_avx2_fma() noexcept { return false; }

#endif

}  // namespace imucal::detail
