// StreamApplier kernels with AVX-512F intrinsics for the AoS, SoA and frames
// batches (8 doubles or 16 floats per vector); one sample and strided records
// use the AVX2 kernels, whose per-sample form gains nothing from wider vectors. Per component,
// every operation rounded, in the order of the other kernels:
//   y_r = ((S_r0 * x + S_r1 * y) + S_r2 * z) - c_r
// This file is compiled with -ffp-contract=off (src/CMakeLists.txt): AVX-512F
// has FMA instructions, and a contracted product and sum would round
// differently from the portable kernels.
//
// AoS is transposed with two-source permutes: a group of W samples (W = 8
// doubles or 16 floats) is three vectors v0 v1 v2 holding the 3W values in
// order; component c of sample i sits at position g = 3i + c, i.e. lane
// g mod W of vector g / W. Each of the x, y, z vectors takes two permutes
// (from v0:v1, then from v2), and back again.
#include "stream/stream_applier_kernels.hpp"

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
#define IMUCAL_HAVE_AVX512_KERNELS 1
#include <immintrin.h>

#include <array>
#include <cstdint>
#include <numeric>
#include <type_traits>
#endif

namespace imucal::detail {

#if defined(IMUCAL_HAVE_AVX512_KERNELS)
namespace {

#define IMUCAL_AVX512 __attribute__((target("avx512f")))
#define IMUCAL_AVX512_INLINE __attribute__((target("avx512f"), always_inline)) inline

template <typename T>
struct Z;
template <>
struct Z<double> {
  using V = __m512d;
  using I = __m512i;
  static constexpr int W = 8;
  IMUCAL_AVX512_INLINE static V load(const double* p) { return _mm512_loadu_pd(p); }
  IMUCAL_AVX512_INLINE static void store(double* p, V v) { _mm512_storeu_pd(p, v); }
  // Non-temporal store; p aligned to 64 bytes.
  IMUCAL_AVX512_INLINE static void stream(double* p, V v) { _mm512_stream_pd(p, v); }
  IMUCAL_AVX512_INLINE static V mul(V a, V b) { return _mm512_mul_pd(a, b); }
  IMUCAL_AVX512_INLINE static V add(V a, V b) { return _mm512_add_pd(a, b); }
  IMUCAL_AVX512_INLINE static V sub(V a, V b) { return _mm512_sub_pd(a, b); }
  IMUCAL_AVX512_INLINE static V zero() { return _mm512_setzero_pd(); }
  IMUCAL_AVX512_INLINE static V perm2(V a, I idx, V b) { return _mm512_permutex2var_pd(a, idx, b); }
  IMUCAL_AVX512_INLINE static I index(const std::int64_t* p) { return _mm512_loadu_si512(p); }
  IMUCAL_AVX512_INLINE static V set1(double v) { return _mm512_set1_pd(v); }
  // Lanes whose perm2 index has bit 4 set (16..31) from hi, the others from lo.
  IMUCAL_AVX512_INLINE static V select_hi(I idx, V lo, V hi) {
    return _mm512_mask_blend_pd(_mm512_test_epi64_mask(idx, _mm512_set1_epi64(16)), lo, hi);
  }
  // True when every lane of acc is finite: acc - acc is 0 in a finite lane and
  // NaN in a NaN or infinite one, and the ordered compare with 0 is false for NaN.
  IMUCAL_AVX512_INLINE static bool all_finite(V acc) {
    return _mm512_cmp_pd_mask(_mm512_sub_pd(acc, acc), _mm512_setzero_pd(), _CMP_EQ_OQ) == 0xFF;
  }
  IMUCAL_AVX512_INLINE static double lane0(V v) { return _mm512_cvtsd_f64(v); }
  // The first m (0..W) lanes; the loads fill the others with zeros and never
  // touch their memory (masked-out lanes do not fault).
  using M = __mmask8;
  IMUCAL_AVX512_INLINE static M first(std::size_t m) {
    return static_cast<M>(m >= 8 ? 0xFFu : (1u << m) - 1u);
  }
  IMUCAL_AVX512_INLINE static V load(const double* p, M k) { return _mm512_maskz_loadu_pd(k, p); }
  IMUCAL_AVX512_INLINE static void store(double* p, V v, M k) { _mm512_mask_storeu_pd(p, k, v); }
  // perm2 indices: lane l < k -> l (first operand), l >= k -> l - k of the second.
  IMUCAL_AVX512_INLINE static I fill_index(std::size_t k) {
    const I l = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
    const M from_b = _mm512_cmpge_epu64_mask(l, _mm512_set1_epi64(static_cast<long long>(k)));
    return _mm512_mask_add_epi64(l, from_b, l, _mm512_set1_epi64(static_cast<long long>(W - k)));
  }
  // perm2 indices l + s (s <= W).
  IMUCAL_AVX512_INLINE static I shift_index(std::size_t s) {
    return _mm512_add_epi64(_mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0),
                            _mm512_set1_epi64(static_cast<long long>(s)));
  }
};
template <>
struct Z<float> {
  using V = __m512;
  using I = __m512i;
  static constexpr int W = 16;
  IMUCAL_AVX512_INLINE static V load(const float* p) { return _mm512_loadu_ps(p); }
  IMUCAL_AVX512_INLINE static void store(float* p, V v) { _mm512_storeu_ps(p, v); }
  // Non-temporal store; p aligned to 64 bytes.
  IMUCAL_AVX512_INLINE static void stream(float* p, V v) { _mm512_stream_ps(p, v); }
  IMUCAL_AVX512_INLINE static V mul(V a, V b) { return _mm512_mul_ps(a, b); }
  IMUCAL_AVX512_INLINE static V add(V a, V b) { return _mm512_add_ps(a, b); }
  IMUCAL_AVX512_INLINE static V sub(V a, V b) { return _mm512_sub_ps(a, b); }
  IMUCAL_AVX512_INLINE static V zero() { return _mm512_setzero_ps(); }
  IMUCAL_AVX512_INLINE static V perm2(V a, I idx, V b) { return _mm512_permutex2var_ps(a, idx, b); }
  IMUCAL_AVX512_INLINE static I index(const std::int32_t* p) { return _mm512_loadu_si512(p); }
  IMUCAL_AVX512_INLINE static V set1(float v) { return _mm512_set1_ps(v); }
  // True when every lane of acc is finite (as the double version).
  IMUCAL_AVX512_INLINE static bool all_finite(V acc) {
    return _mm512_cmp_ps_mask(_mm512_sub_ps(acc, acc), _mm512_setzero_ps(), _CMP_EQ_OQ) == 0xFFFF;
  }
  IMUCAL_AVX512_INLINE static float lane0(V v) { return _mm512_cvtss_f32(v); }
  using M = __mmask16;
  IMUCAL_AVX512_INLINE static M first(std::size_t m) {
    return static_cast<M>(m >= 16 ? 0xFFFFu : (1u << m) - 1u);
  }
  IMUCAL_AVX512_INLINE static V load(const float* p, M k) { return _mm512_maskz_loadu_ps(k, p); }
  IMUCAL_AVX512_INLINE static void store(float* p, V v, M k) { _mm512_mask_storeu_ps(p, k, v); }
  // As Z<double>'s.
  IMUCAL_AVX512_INLINE static I fill_index(std::size_t k) {
    const I l = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
    const M from_b = _mm512_cmpge_epu32_mask(l, _mm512_set1_epi32(static_cast<int>(k)));
    return _mm512_mask_add_epi32(l, from_b, l, _mm512_set1_epi32(static_cast<int>(W - k)));
  }
  IMUCAL_AVX512_INLINE static I shift_index(std::size_t s) {
    return _mm512_add_epi32(_mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0),
                            _mm512_set1_epi32(static_cast<int>(s)));
  }
};

// ------------------------------------------------------ permute indices
// For W lanes: gather[c] picks component c of the W samples (step 1 from
// v0:v1, step 2 keeps those lanes and takes the rest from v2); scatter[v]
// builds output vector v from the x, y, z vectors (step 1 from x:y, step 2
// keeps those lanes and takes z's).
template <int W>
struct AosIndex {
  // Lane indices as wide as the lanes (64-bit for doubles, 32-bit for floats).
  using Idx = std::conditional_t<W == 8, std::int64_t, std::int32_t>;
  std::array<Idx, W> gather1[3], gather2[3], scatter1[3], scatter2[3];
  constexpr AosIndex() : gather1{}, gather2{}, scatter1{}, scatter2{} {
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < W; ++i) {
        const int g = 3 * i + c;  // position of component c of sample i
        gather1[c][i] = g < 2 * W ? g : 0;
        gather2[c][i] = g < 2 * W ? i : W + (g - 2 * W);
      }
    for (int v = 0; v < 3; ++v)
      for (int l = 0; l < W; ++l) {
        const int g = v * W + l, i = g / 3, c = g % 3;  // output lane <- component c of sample i
        scatter1[v][l] = c == 0 ? i : c == 1 ? W + i : 0;
        scatter2[v][l] = c == 2 ? W + i : l;
      }
  }
};
constexpr AosIndex<8> kIndex8{};
constexpr AosIndex<16> kIndex16{};
template <typename T>
constexpr const AosIndex<Z<T>::W>& aos_index() {
  if constexpr (Z<T>::W == 8)
    return kIndex8;
  else
    return kIndex16;
}

// ------------------------------------------------------ coefficients
template <typename T>
struct Bc {
  typename Z<T>::V s00, s01, s02, s10, s11, s12, s20, s21, s22, c0, c1, c2;
};
// The sequence-lock read of read_slot(), straight into broadcasts.
template <typename T>
IMUCAL_AVX512_INLINE bool read_bc(const StreamSlot& sl, Bc<T>& b) {
  using V = Z<T>;
  constexpr auto acq = std::memory_order_acquire;
  const auto* s = SlotArrays<T>::s(sl);
  const auto* c = SlotArrays<T>::c(sl);
  for (;;) {
    const std::uint32_t s1 = seq_begin(sl);
    const bool present = sl.present.load(acq) != 0;
    // Plain or atomic loads (IMUCAL_SLOT_PLAIN_READS), as in the inline apply().
#if IMUCAL_SLOT_PLAIN_READS
    const T* ps = plain_values<T>(s);
    const T* pc = plain_values<T>(c);
    const auto value = [](const T& v) { return v; };
#else
    const auto* ps = s;
    const auto* pc = c;
    const auto value = [](const std::atomic<typename SlotArrays<T>::Bits>& v) {
      return SlotArrays<T>::load(v);
    };
#endif
    b.s00 = V::set1(value(ps[0]));
    b.s10 = V::set1(value(ps[1]));
    b.s20 = V::set1(value(ps[2]));
    b.s01 = V::set1(value(ps[4]));
    b.s11 = V::set1(value(ps[5]));
    b.s21 = V::set1(value(ps[6]));
    b.s02 = V::set1(value(ps[8]));
    b.s12 = V::set1(value(ps[9]));
    b.s22 = V::set1(value(ps[10]));
    b.c0 = V::set1(value(pc[0]));
    b.c1 = V::set1(value(pc[1]));
    b.c2 = V::set1(value(pc[2]));
#if IMUCAL_SLOT_PLAIN_READS
    std::atomic_thread_fence(acq);  // the plain loads above come before the next one
#endif
    if (seq_unchanged(sl, s1)) return present;
  }
}

template <typename T>
IMUCAL_AVX512_INLINE void calib_z(const Bc<T>& b, typename Z<T>::V X, typename Z<T>::V Y,
                                  typename Z<T>::V W, typename Z<T>::V& o0, typename Z<T>::V& o1,
                                  typename Z<T>::V& o2) {
  using V = Z<T>;
  o0 = V::sub(V::add(V::add(V::mul(b.s00, X), V::mul(b.s01, Y)), V::mul(b.s02, W)), b.c0);
  o1 = V::sub(V::add(V::add(V::mul(b.s10, X), V::mul(b.s11, Y)), V::mul(b.s12, W)), b.c1);
  o2 = V::sub(V::add(V::add(V::mul(b.s20, X), V::mul(b.s21, Y)), V::mul(b.s22, W)), b.c2);
}

// One sample with scalar operations in the same order.
template <typename T>
IMUCAL_AVX512_INLINE void calib_one(const Bc<T>& b, const T* p, T* q) {
  using V = Z<T>;
  const T x = p[0], y = p[1], z = p[2];
  const T o0 = ((V::lane0(b.s00) * x + V::lane0(b.s01) * y) + V::lane0(b.s02) * z) - V::lane0(b.c0);
  const T o1 = ((V::lane0(b.s10) * x + V::lane0(b.s11) * y) + V::lane0(b.s12) * z) - V::lane0(b.c1);
  const T o2 = ((V::lane0(b.s20) * x + V::lane0(b.s21) * y) + V::lane0(b.s22) * z) - V::lane0(b.c2);
  q[0] = o0;
  q[1] = o1;
  q[2] = o2;
}

// The masks of a last group of m (0..3W) values over its three vectors.
template <typename T>
IMUCAL_AVX512_INLINE void first3(std::size_t m, typename Z<T>::M& k0, typename Z<T>::M& k1,
                                 typename Z<T>::M& k2) {
  constexpr std::size_t W = Z<T>::W;
  k0 = Z<T>::first(m);
  k1 = Z<T>::first(m > W ? m - W : 0);
  k2 = Z<T>::first(m > 2 * W ? m - 2 * W : 0);
}

// The values p[0..r) (0 < r < W) of a last, partly filled vector, read by a
// full load that ends at p + r and moved down to lanes 0..r-1 (zeros above):
// the W values before p + r belong to the batch (the caller's condition), so
// no byte past its end is read. A masked load at p would cover bytes past the
// end that are often those of the output (packet buffers side by side), and a
// load overlapping stores still in flight waits for them: 13 samples cost
// twice 16 that way (measured: 13.4 vs 7.2 ns float, 21 vs 10 ns double).
template <typename T>
IMUCAL_AVX512_INLINE typename Z<T>::V load_end(const T* p, std::size_t r, typename Z<T>::M k) {
  constexpr std::size_t W = Z<T>::W;
  const typename Z<T>::V v = Z<T>::load(p + r - W);
  if constexpr (sizeof(T) == 8) {
    const __m512i idx = _mm512_add_epi64(_mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0),
                                         _mm512_set1_epi64(static_cast<long long>(W - r)));
    return _mm512_maskz_permutexvar_pd(k, idx, v);
  } else {
    const __m512i idx =
        _mm512_add_epi32(_mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0),
                         _mm512_set1_epi32(static_cast<int>(W - r)));
    return _mm512_maskz_permutexvar_ps(k, idx, v);
  }
}
// Stores lanes 0..r-1 (0 < r < W) of `last` at p by a full store that ends at
// p + r: its first W - r lanes are lanes r..W-1 of `prev`, the vector stored
// just before p (the same values again). A masked store at p would cover bytes
// past the end of the output, often the input of the next call, whose loads
// would wait for it.
template <typename T>
IMUCAL_AVX512_INLINE void store_end(T* p, std::size_t r, typename Z<T>::V prev,
                                    typename Z<T>::V last) {
  constexpr std::size_t W = Z<T>::W;
  if constexpr (sizeof(T) == 8) {
    const __m512i idx = _mm512_add_epi64(_mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0),
                                         _mm512_set1_epi64(static_cast<long long>(r)));
    Z<T>::store(p + r - W, _mm512_permutex2var_pd(prev, idx, last));
  } else {
    const __m512i idx =
        _mm512_add_epi32(_mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0),
                         _mm512_set1_epi32(static_cast<int>(r)));
    Z<T>::store(p + r - W, _mm512_permutex2var_ps(prev, idx, last));
  }
}
// The three output vectors of a last group of m (0 < m < 3W) values at q: the
// full ones by plain stores, the partly filled one by store_end() when a
// vector of the group comes before it, else masked.
template <typename T>
IMUCAL_AVX512_INLINE void store_last3(T* q, std::size_t m, typename Z<T>::M k0, typename Z<T>::V v0,
                                      typename Z<T>::V v1, typename Z<T>::V v2) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  if (m <= W) {
    V::store(q, v0, k0);
    return;
  }
  V::store(q, v0);
  if (m < 2 * W) return store_end(q + W, m - W, v0, v1);
  V::store(q + W, v1);
  if (m == 2 * W) return;
  if (m == 3 * W) return V::store(q + 2 * W, v2);
  store_end(q + 2 * W, m - 2 * W, v1, v2);
}
// The three input vectors of a last group of m (0 < m < 3W) values at p: the
// partly filled one by load_end(), the full ones by plain loads. A group of
// at most W values end-aligns on the input before it only when `look_back`
// (a group came before and the call is out of place: in place, those values
// are outputs just stored); otherwise it takes the masked load.
template <typename T>
IMUCAL_AVX512_INLINE void load_last3(const T* p, std::size_t m, bool look_back, typename Z<T>::M k0,
                                     typename Z<T>::M k1, typename Z<T>::M k2, typename Z<T>::V& a,
                                     typename Z<T>::V& b, typename Z<T>::V& c) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  if (m <= W) {
    a = m == W ? V::load(p) : look_back ? load_end(p, m, k0) : V::load(p, k0);
    b = V::zero();
    c = V::zero();
  } else if (m <= 2 * W) {
    a = V::load(p);
    b = m == 2 * W ? V::load(p + W) : load_end(p + W, m - W, k1);
    c = V::zero();
  } else {
    a = V::load(p);
    b = V::load(p + W);
    c = m == 3 * W ? V::load(p + 2 * W) : load_end(p + 2 * W, m - 2 * W, k2);
  }
}

inline KernelStatus status_of(bool finite) {
  return finite ? KernelStatus::ok : KernelStatus::non_finite;
}

// ------------------------------------------------------ streaming stores
// Batches larger than the caches (StreamApplierOptions::streaming_store_bytes)
// write their output with non-temporal stores of whole, aligned 64-byte
// lines, as memcpy does at that size: an ordinary store first reads the line
// it writes into the cache (read-for-ownership), a third memory stream next
// to the input and the output. A non-temporal store needs an aligned address;
// AoS aligns its output first, SoA goes through a LineWriter.
//
// LineWriter: one contiguous output stream [out, end) in whole lines (one
// vector is one line). push(v, c) appends lanes [0, c) of v. The values wait
// in a register (acc, lanes [0, k)) until a line is full, and the full line
// leaves at once: k starts at out's place within its line, and pieces
// shorter than a line add up. Lines are
// put together by two lane permutes, in registers: putting the values into a
// ring in L1 and reading whole lines back ran slower than ordinary stores
// (each line load waited for the stores it spans). The first and the last
// line, which reach outside the stream, are written with masked ordinary
// stores of the stream's lanes only.
template <typename T>
struct LineWriter {
  using V = Z<T>;
  static constexpr std::size_t W = V::W;
  std::uintptr_t line;  // the next line to write (the first one may begin before out)
  const std::uintptr_t out, end;
  typename V::V acc = V::zero();
  std::size_t k;  // values waiting in acc
  typename V::I fill, shift;
  IMUCAL_AVX512_INLINE LineWriter(T* o, std::size_t total)
      : line(reinterpret_cast<std::uintptr_t>(o) & ~std::uintptr_t(63)),
        out(reinterpret_cast<std::uintptr_t>(o)),
        end(reinterpret_cast<std::uintptr_t>(o + total)),
        k((out - line) / sizeof(T)) {
    indices();
  }
  // fill: lanes [0, k) from acc, the rest from the pushed vector's first
  // lanes; shift: the pushed vector's lanes from W - k down to 0.
  IMUCAL_AVX512_INLINE void indices() {
    fill = V::fill_index(k);
    shift = V::shift_index(W - k);
  }
  // The lanes of the line at `line` that lie in [out, end).
  IMUCAL_AVX512_INLINE typename V::M inside() const {
    const std::size_t from = out > line ? (out - line) / sizeof(T) : 0;
    const std::size_t to = end - line >= 64 ? W : (end - line) / sizeof(T);
    return static_cast<typename V::M>(V::first(to) & ~V::first(from));
  }
  IMUCAL_AVX512_INLINE void emit(typename V::V t) {
    if (line >= out && line + 64 <= end)
      V::stream(reinterpret_cast<T*>(line), t);
    else
      V::store(reinterpret_cast<T*>(line), t, inside());
    line += 64;
  }
  IMUCAL_AVX512_INLINE void push(typename V::V v, std::size_t c) {
    if (k + c >= W) {
      emit(V::perm2(acc, fill, v));
      acc = V::perm2(v, shift, v);
      const std::size_t nk = k + c - W;
      if (nk != k) {
        k = nk;
        indices();
      }
    } else {
      acc = V::perm2(acc, fill, v);
      k += c;
      indices();
    }
  }
  // push(v, W) for every whole group after the first (samples i..i+W-1, i >=
  // W, i + W <= n): the first push wrote the line holding out, so this line
  // starts after out; it holds the k values waiting (samples i-k..i-1) and
  // the first W - k pushed, so it ends at sample i + W - k - 1 < n. Whole and
  // inside, no masks or tests; k stays as it is.
  IMUCAL_AVX512_INLINE void push_inside(typename V::V v) {
    V::stream(reinterpret_cast<T*>(line), V::perm2(acc, fill, v));
    acc = V::perm2(v, shift, v);
    line += 64;
  }
  IMUCAL_AVX512_INLINE void finish() {
    if (k > 0)
      V::store(reinterpret_cast<T*>(line), acc, static_cast<typename V::M>(inside() & V::first(k)));
  }
};
// A LineWriter needs an output aligned to its values (any malloc'd array is).
template <typename T>
inline bool value_aligned(const T* p) {
  return reinterpret_cast<std::uintptr_t>(p) % sizeof(T) == 0;
}

// ------------------------------------------------------------------- AoS
// Three vectors from three, output j = perm2(perm2(a, i1[j], b), i2[j], c):
// the AoS split of W interleaved samples into x, y, z (gather) and the join
// back (scatter) are both this, with aos_index()'s indices in registers.
template <typename T>
struct Permute3 {
  typename Z<T>::I i1[3], i2[3];
};
template <typename T, typename Idx>
IMUCAL_AVX512_INLINE Permute3<T> permute3_of(const Idx (&first)[3], const Idx (&second)[3]) {
  using V = Z<T>;
  return {{V::index(first[0].data()), V::index(first[1].data()), V::index(first[2].data())},
          {V::index(second[0].data()), V::index(second[1].data()), V::index(second[2].data())}};
}
template <typename T>
IMUCAL_AVX512_INLINE void permute3(const Permute3<T>& p, typename Z<T>::V a, typename Z<T>::V b,
                                   typename Z<T>::V c, typename Z<T>::V& o0, typename Z<T>::V& o1,
                                   typename Z<T>::V& o2) {
  using V = Z<T>;
  o0 = V::perm2(V::perm2(a, p.i1[0], b), p.i2[0], c);
  o1 = V::perm2(V::perm2(a, p.i1[1], b), p.i2[1], c);
  o2 = V::perm2(V::perm2(a, p.i1[2], b), p.i2[2], c);
}
template <typename T>
struct AosPerm {
  Permute3<T> split, join;  // v0 v1 v2 -> x, y, z and back
};
template <typename T>
IMUCAL_AVX512_INLINE AosPerm<T> aos_perm() {
  const auto& ix = aos_index<T>();
  return {permute3_of<T>(ix.gather1, ix.gather2), permute3_of<T>(ix.scatter1, ix.scatter2)};
}
// Three output vectors at q, q + W, q + 2W: non-temporal stores (kStream; q
// aligned to a line) or ordinary ones.
template <typename T, bool kStream>
IMUCAL_AVX512_INLINE void store3(T* q, typename Z<T>::V v0, typename Z<T>::V v1,
                                 typename Z<T>::V v2) {
  using V = Z<T>;
  if constexpr (kStream) {
    V::stream(q, v0);
    V::stream(q + V::W, v1);
    V::stream(q + 2 * V::W, v2);
  } else {
    V::store(q, v0);
    V::store(q + V::W, v1);
    V::store(q + 2 * V::W, v2);
  }
}
// Streamed (out-of-cache) AoS and frames groups prefetch their input this
// far ahead: without it the hardware prefetchers left the kernels (about 35
// instructions per 192 bytes, against a copy's 6) at 0.77-0.85 times a plain
// streaming copy of the same bytes, with it at 0.85-0.92 (double and float,
// 10^7 samples, three processes, on huge pages); 1, 2 and 4 KiB ahead were
// within 0.04 of each other. A prefetch never faults, past the end of the
// input too.
inline constexpr std::size_t kPrefetchBytes = 4096;
// The three lines a group of W samples (3W values, 192 bytes) spans, a
// kPrefetchBytes ahead.
template <typename T>
IMUCAL_AVX512_INLINE void prefetch_group(const T* p) {
  const char* q = reinterpret_cast<const char*>(p) + kPrefetchBytes;
  _mm_prefetch(q, _MM_HINT_T0);
  _mm_prefetch(q + 64, _MM_HINT_T0);
  _mm_prefetch(q + 128, _MM_HINT_T0);
}
// aos()'s whole groups from sample i while i + W <= n; returns the next i.
template <typename T, bool kStream>
IMUCAL_AVX512_INLINE std::size_t aos_groups(const Bc<T>& b, const AosPerm<T>& ix, const T* in,
                                            T* out, std::size_t i, std::size_t n,
                                            typename Z<T>::V& acc) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  typename V::V X, Y, Zc, o0, o1, o2, v0, v1, v2;
  for (; i + W <= n; i += W) {
    const T* p = in + 3 * i;
    if constexpr (kStream) prefetch_group(p);
    permute3(ix.split, V::load(p), V::load(p + W), V::load(p + 2 * W), X, Y, Zc);
    calib_z(b, X, Y, Zc, o0, o1, o2);
    permute3(ix.join, o0, o1, o2, v0, v1, v2);
    store3<T, kStream>(out + 3 * i, v0, v1, v2);
    acc = V::add(acc, V::add(V::add(o0, o1), o2));
  }
  return i;
}

// Batches of at least this many bytes align their output to cache lines
// first; smaller ones (in cache) start at once.
inline constexpr std::size_t kAlignBatchBytes = 32 * 1024;

template <typename T>
IMUCAL_AVX512 KernelStatus aos(const StreamSlot& sl, const T* in, T* out, std::size_t n,
                               bool stream) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  Bc<T> b;
  if (!read_bc(sl, b)) return KernelStatus::absent;
  T acc1 = 0;
  if (3 * n <= W) {  // a sample or two (five floats): one by one, cheaper than the permutes
    for (std::size_t i = 0; i < n; ++i) {
      T* q = out + 3 * i;
      calib_one(b, in + 3 * i, q);
      acc1 += (q[0] + q[1]) + q[2];
    }
    return status_of(acc1 - acc1 == T(0));
  }
  const AosPerm<T> ix = aos_perm<T>();
  auto acc = V::zero();
  std::size_t i = 0;
  // Large batches: single samples until the output is 64-byte aligned (at
  // most W - 1 for an output aligned to its element size), so that no vector
  // store of the groups splits a cache line (out of cache a split costs two
  // line fills).
  if (stream || n * 3 * sizeof(T) >= kAlignBatchBytes)
    for (; i < W && i < n && (reinterpret_cast<std::uintptr_t>(out + 3 * i) & 63) != 0; ++i) {
      T* q = out + 3 * i;
      calib_one(b, in + 3 * i, q);
      acc1 += (q[0] + q[1]) + q[2];
    }
  typename V::V X, Y, Zc, o0, o1, o2, v0, v1, v2;
  // Streaming: the groups' stores are whole lines now (an output not aligned
  // to its values, which no allocator returns, keeps ordinary stores).
  if (stream && (reinterpret_cast<std::uintptr_t>(out + 3 * i) & 63) == 0) {
    i = aos_groups<T, true>(b, ix, in, out, i, n, acc);
    _mm_sfence();
  }
  i = aos_groups<T, false>(b, ix, in, out, i, n, acc);
  if (i < n) {  // the last n - i < W samples: one masked group (3 (n - i) values)
    const std::size_t m = 3 * (n - i);
    typename V::M k0, k1, k2;
    first3<T>(m, k0, k1, k2);
    const T* p = in + 3 * i;
    typename V::V a, c, d;
    load_last3(p, m, i > 0 && in != out, k0, k1, k2, a, c, d);  // reads nothing past the input
    permute3(ix.split, a, c, d, X, Y, Zc);
    calib_z(b, X, Y, Zc, o0, o1, o2);  // lanes past the end hold -c (finite)
    permute3(ix.join, o0, o1, o2, v0, v1, v2);
    store_last3(out + 3 * i, m, k0, v0, v1, v2);  // writes nothing past the output
    acc = V::add(acc, V::add(V::add(o0, o1), o2));
  }
  return status_of(V::all_finite(acc) && acc1 - acc1 == T(0));
}

// ------------------------------------------------------------------- SoA
// Sample k of a SoA batch, one at a time.
template <typename T>
IMUCAL_AVX512_INLINE void soa_one(const Bc<T>& b, const Soa3<const T>& in, const Soa3<T>& out,
                                  std::size_t k, T& acc1) {
  const T p[3] = {in.x[k], in.y[k], in.z[k]};
  T q[3];
  calib_one(b, p, q);
  out.x[k] = q[0];
  out.y[k] = q[1];
  out.z[k] = q[2];
  acc1 += (q[0] + q[1]) + q[2];
}

// SoA with streaming stores: three LineWriters, one per output array.
template <typename T>
__attribute__((target("avx512f"), noinline)) void soa_stream(const Bc<T>& coeffs,
                                                             const Soa3<const T>& in,
                                                             const Soa3<T>& out, std::size_t n,
                                                             typename Z<T>::V& acc) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  // Local copies of what the loop reads: the vector stores may alias any
  // object in memory, so the caller's coefficients and pointers would be
  // reloaded from its stack after every store (and such a load can wait on a
  // store in flight to the same place within a 4 KiB page).
  const Bc<T> b = coeffs;
  const T* const x = in.x;
  const T* const y = in.y;
  const T* const z = in.z;
  LineWriter<T> wx(out.x, n), wy(out.y, n), wz(out.z, n);
  typename V::V o0, o1, o2, sum = V::zero();
  std::size_t i = 0;
  if (W <= n) {  // the first group: lines that may begin before the output
    calib_z(b, V::load(x), V::load(y), V::load(z), o0, o1, o2);
    wx.push(o0, W);
    wy.push(o1, W);
    wz.push(o2, W);
    sum = V::add(V::add(o0, o1), o2);
    i = W;
  }
  for (; i + W <= n; i += W) {
    calib_z(b, V::load(x + i), V::load(y + i), V::load(z + i), o0, o1, o2);
    wx.push_inside(o0);
    wy.push_inside(o1);
    wz.push_inside(o2);
    sum = V::add(sum, V::add(V::add(o0, o1), o2));
  }
  acc = V::add(acc, sum);
  if (i < n) {  // the last n - i < W samples: one masked group (lanes past n: -c, finite)
    const typename V::M k = V::first(n - i);
    calib_z(b, V::load(x + i, k), V::load(y + i, k), V::load(z + i, k), o0, o1, o2);
    wx.push(o0, n - i);
    wy.push(o1, n - i);
    wz.push(o2, n - i);
    acc = V::add(acc, V::add(V::add(o0, o1), o2));
  }
  wx.finish();
  wy.finish();
  wz.finish();
  _mm_sfence();
}

template <typename T>
IMUCAL_AVX512 KernelStatus soa(const StreamSlot& sl, const Soa3<const T>& in, const Soa3<T>& out,
                               std::size_t n, bool stream) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  Bc<T> b;
  if (!read_bc(sl, b)) return KernelStatus::absent;
  const T *x = in.x, *y = in.y, *z = in.z;
  T *ox = out.x, *oy = out.y, *oz = out.z;
  T acc1 = 0;
  if (n <= 2) {  // one or two samples: one by one (no broadcasts)
    for (std::size_t i = 0; i < n; ++i) soa_one(b, in, out, i, acc1);
    return status_of(acc1 - acc1 == T(0));
  }
  auto acc = V::zero();
  if (stream && value_aligned(ox) && value_aligned(oy) && value_aligned(oz)) {
    soa_stream(b, in, out, n, acc);
    return status_of(V::all_finite(acc));
  }
  std::size_t i = 0;
  // Large batches: single samples until the x output is 64-byte aligned (see aos()).
  if (n * 3 * sizeof(T) >= kAlignBatchBytes)
    for (; i < W && (reinterpret_cast<std::uintptr_t>(ox + i) & 63) != 0; ++i)
      soa_one(b, in, out, i, acc1);
  typename V::V o0, o1, o2;
  for (; i + W <= n; i += W) {
    calib_z(b, V::load(x + i), V::load(y + i), V::load(z + i), o0, o1, o2);
    V::store(ox + i, o0);
    V::store(oy + i, o1);
    V::store(oz + i, o2);
    acc = V::add(acc, V::add(V::add(o0, o1), o2));
  }
  if (i < n) {  // the last n - i < W samples: one masked group
    const typename V::M k = V::first(n - i);
    calib_z(b, V::load(x + i, k), V::load(y + i, k), V::load(z + i, k), o0, o1, o2);
    V::store(ox + i, o0, k);
    V::store(oy + i, o1, k);
    V::store(oz + i, o2, k);
    acc = V::add(acc, V::add(V::add(o0, o1), o2));
  }
  return status_of(V::all_finite(acc) && acc1 - acc1 == T(0));
}

// ---------------------------------------------------------------- frames
// Frames of nk sensors: the sensors go in lane groups of W, each group one
// AoS group per frame (as in aos()) with per-lane coefficients (lane i of
// coefficient vector s_rk holds sensor i's S_rk), read from the frame table
// as whole vectors; a last group of fewer than W sensors is a masked group,
// or, when all its values fit in one vector, goes sample by sample (cheaper
// than the twelve permutes of a group). A call of one frame computes
// straight from the table (one_frame()); more frames work from a copy of the
// block's coefficients (frames_many()).
template <typename T>
struct LaneCoeffs {
  // Coefficient m (FrameTable order) of the group's sensor i at m[m * W + i].
  alignas(64) T m[kFrameCoeffs * Z<T>::W];
};

// Copies the coefficients of lane groups 0..groups-1 (sensors j0 + g W ...)
// to L under the table's sequence lock. False when some sensor of the table
// has no calibration.
template <typename T>
IMUCAL_AVX512_INLINE bool read_lanes(const FrameTable& t, std::size_t j0, std::size_t groups,
                                     LaneCoeffs<T>* L) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  const auto* a = frame_values<T>(t);
  for (;;) {
    const std::uint32_t s1 = seq_begin(t.seq);
    if (t.present.load(std::memory_order_acquire) != t.sensors) return false;
#if IMUCAL_SLOT_PLAIN_READS
    const T* v = plain_values<T>(a);
    for (std::size_t g = 0; g < groups; ++g)
      for (std::size_t m = 0; m < kFrameCoeffs; ++m)
        _mm512_store_si512(L[g].m + m * W, _mm512_loadu_si512(v + frame_index(m, j0 + g * W)));
    std::atomic_thread_fence(std::memory_order_acquire);
#else
    for (std::size_t g = 0; g < groups; ++g)
      for (std::size_t m = 0; m < kFrameCoeffs; ++m)
        for (std::size_t i = 0; i < W; ++i)
          L[g].m[m * W + i] = SlotArrays<T>::load(a[frame_index(m, j0 + g * W + i)]);
#endif
    if (seq_unchanged(t.seq, s1)) return true;
  }
}

// One AoS group of W sensors of a frame, to the three output vectors v0..v2;
// coefficient m of the group's sensors is the vector at c + m * cs (lane i:
// sensor i), from a LaneCoeffs copy or straight from the frame table. k0..k2
// select the first values of each of the three input vectors (a last group
// of fewer than W sensors).
template <typename T>
IMUCAL_AVX512_INLINE void frame_compute(const AosPerm<T>& ix, const T* c, std::size_t cs,
                                        const T* p, typename Z<T>::M k0, typename Z<T>::M k1,
                                        typename Z<T>::M k2, typename Z<T>::V& v0,
                                        typename Z<T>::V& v1, typename Z<T>::V& v2,
                                        typename Z<T>::V& acc) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  typename V::V X, Y, Zc;
  permute3(ix.split, V::load(p, k0), V::load(p + W, k1), V::load(p + 2 * W, k2), X, Y, Zc);
  // (A lambda cannot carry the target attribute, so the loads are written out.)
  const auto o0 = V::sub(V::add(V::add(V::mul(V::load(c), X), V::mul(V::load(c + 3 * cs), Y)),
                                V::mul(V::load(c + 6 * cs), Zc)),
                         V::load(c + 9 * cs));
  const auto o1 = V::sub(V::add(V::add(V::mul(V::load(c + cs), X), V::mul(V::load(c + 4 * cs), Y)),
                                V::mul(V::load(c + 7 * cs), Zc)),
                         V::load(c + 10 * cs));
  const auto o2 =
      V::sub(V::add(V::add(V::mul(V::load(c + 2 * cs), X), V::mul(V::load(c + 5 * cs), Y)),
                    V::mul(V::load(c + 8 * cs), Zc)),
             V::load(c + 11 * cs));
  permute3(ix.join, o0, o1, o2, v0, v1, v2);
  acc = V::add(acc, V::add(V::add(o0, o1), o2));  // masked-out lanes hold 0 (zero padding)
}
// One sensor alone, with scalar operations in the kernels' order: its
// coefficient m is c[m * cs] (a LaneCoeffs copy: cs = W; the frame table: cs
// = kFrameBlock). Returns the sum of the three outputs (the finiteness test).
template <typename T>
IMUCAL_AVX512_INLINE T lane_one(const T* c, std::size_t cs, const T* p, T* q) {
  const T x = p[0], y = p[1], z = p[2];
  const T o0 = ((c[0] * x + c[3 * cs] * y) + c[6 * cs] * z) - c[9 * cs];
  const T o1 = ((c[cs] * x + c[4 * cs] * y) + c[7 * cs] * z) - c[10 * cs];
  const T o2 = ((c[2 * cs] * x + c[5 * cs] * y) + c[8 * cs] * z) - c[11 * cs];
  q[0] = o0;
  q[1] = o1;
  q[2] = o2;
  return (o0 + o1) + o2;
}
// The same, stored to q.
template <typename T>
IMUCAL_AVX512_INLINE void frame_group(const AosPerm<T>& ix, const T* c, std::size_t cs, const T* p,
                                      T* q, typename Z<T>::M k0, typename Z<T>::M k1,
                                      typename Z<T>::M k2, typename Z<T>::V& acc) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  typename V::V v0, v1, v2;
  frame_compute(ix, c, cs, p, k0, k1, k2, v0, v1, v2, acc);
  V::store(q, v0, k0);
  V::store(q + W, v1, k1);
  V::store(q + 2 * W, v2, k2);
}

#if IMUCAL_SLOT_PLAIN_READS
// How one_frame() handles the sensors after its full lane groups.
enum class Last { none, masked, scalar };
// One frame (the live case: one tick of a suit) of nk sensors: F full lane
// groups and the rest per L, straight from the frame table without the copy
// of read_lanes(). With F and L fixed at compile time the results stay in
// registers until the second sequence load shows that every coefficient
// came from one moment; only then do they go to out (which may be in).
template <typename T, std::size_t F, Last L>
__attribute__((target("avx512f"), noinline)) KernelStatus one_frame(const FrameTable& t,
                                                                    std::size_t j0, std::size_t nk,
                                                                    const T* in, T* out) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  constexpr std::size_t G = F + (L == Last::masked);              // vector groups
  constexpr std::size_t kScalar = L == Last::scalar ? W / 3 : 1;  // most sensors done one by one
  const AosPerm<T> ix = aos_perm<T>();
  const std::size_t rest = nk - F * W, m = 3 * rest;
  const typename V::M all = V::first(W);
  typename V::M r0, r1, r2;
  first3<T>(m, r0, r1, r2);
  const T* v = plain_values<T>(frame_values<T>(t)) + frame_index(0, j0);
  constexpr std::size_t cs = kFrameBlock;
  typename V::V o[G > 0 ? G : 1][3];
  T os[kScalar][3] = {};  // (zeros: GCC cannot see that only rows < rest are read)
  typename V::V acc;
  T acc1;
  for (;;) {
    const std::uint32_t s1 = seq_begin(t.seq);
    if (t.present.load(std::memory_order_acquire) != t.sensors) return KernelStatus::absent;
    acc = V::zero();
    acc1 = 0;
    for (std::size_t g = 0; g < G; ++g) {
      const bool part = g == F;  // the masked last group
      frame_compute(ix, v + g * W, cs, in + 3 * W * g, part ? r0 : all, part ? r1 : all,
                    part ? r2 : all, o[g][0], o[g][1], o[g][2], acc);
    }
    if constexpr (L == Last::scalar)
      for (std::size_t i = 0; i < kScalar; ++i) {
        if (i == rest) break;
        const std::size_t j = F * W + i;
        acc1 += lane_one(v + j, cs, in + 3 * j, os[i]);
      }
    std::atomic_thread_fence(std::memory_order_acquire);  // the plain loads come first
    if (seq_unchanged(t.seq, s1)) break;
  }
  for (std::size_t g = 0; g < G; ++g) {
    T* q = out + 3 * W * g;
    const bool part = g == F;
    V::store(q, o[g][0], part ? r0 : all);
    V::store(q + W, o[g][1], part ? r1 : all);
    V::store(q + 2 * W, o[g][2], part ? r2 : all);
  }
  if constexpr (L == Last::scalar)
    for (std::size_t i = 0; i < kScalar; ++i) {
      if (i == rest) break;
      T* q = out + 3 * (F * W + i);
      q[0] = os[i][0];
      q[1] = os[i][1];
      q[2] = os[i][2];
    }
  return status_of(V::all_finite(acc) && acc1 - acc1 == T(0));
}
// one_frame() for nk (1..kFrameBlock) sensors: a last group of a few sensors
// (all in its first vector) goes sample by sample, as in frames_many().
template <typename T, std::size_t F>
KernelStatus one_frame_rest(const FrameTable& t, std::size_t j0, std::size_t nk, const T* in,
                            T* out) {
  constexpr std::size_t W = Z<T>::W;
  const std::size_t rest = nk - F * W;
  if constexpr (F * W < kFrameBlock) {
    if (rest == 0) return one_frame<T, F, Last::none>(t, j0, nk, in, out);
    if (3 * rest <= W) return one_frame<T, F, Last::scalar>(t, j0, nk, in, out);
    return one_frame<T, F, Last::masked>(t, j0, nk, in, out);
  } else {
    return one_frame<T, F, Last::none>(t, j0, nk, in, out);
  }
}
template <typename T>
KernelStatus one_frame(const FrameTable& t, std::size_t j0, std::size_t nk, const T* in, T* out) {
  constexpr std::size_t W = Z<T>::W;
  static_assert(kFrameBlock == 4 * 8 && kFrameBlock == 2 * 16, "the cases below");
  switch (nk / W) {
    case 0: return one_frame_rest<T, 0>(t, j0, nk, in, out);
    case 1: return one_frame_rest<T, 1>(t, j0, nk, in, out);
    case 2: return one_frame_rest<T, 2>(t, j0, nk, in, out);
    default: break;
  }
  if constexpr (W == 8) {
    if (nk / W == 3) return one_frame_rest<T, 3>(t, j0, nk, in, out);
    return one_frame_rest<T, 4>(t, j0, nk, in, out);
  }
  return KernelStatus::absent;  // not reached: nk <= kFrameBlock
}
#endif

// Frames from a copy of the block's coefficients, read once (read_lanes()).
template <typename T>
__attribute__((target("avx512f"), noinline)) KernelStatus frames_many(const FrameTable& table,
                                                                      std::size_t j0,
                                                                      std::size_t nk, const T* in,
                                                                      T* out, std::size_t nf,
                                                                      std::size_t row_step) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  constexpr std::size_t kGroups = (kFrameBlock + W - 1) / W;
  LaneCoeffs<T> lanes[kGroups];
  const std::size_t full = nk / W, rest = nk % W, groups = full + (rest != 0);
  if (!read_lanes(table, j0, groups, lanes)) return KernelStatus::absent;
  const AosPerm<T> ix = aos_perm<T>();
  const typename V::M all = V::first(W);
  const std::size_t m = 3 * rest;  // values of the last, partial group
  typename V::M r0, r1, r2;
  first3<T>(m, r0, r1, r2);
  // A last group of a few sensors (all in its first vector) goes one sample
  // at a time: cheaper than the twelve permutes of a masked group.
  const bool scalar_rest = m <= W;
  const LaneCoeffs<T>& R = lanes[full];
  auto acc = V::zero();
  T acc1 = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const T* row = in + f * row_step;
    T* orow = out + f * row_step;
    for (std::size_t g = 0; g < full; ++g)
      frame_group(ix, lanes[g].m, W, row + 3 * W * g, orow + 3 * W * g, all, all, all, acc);
    if (rest == 0) continue;
    if (!scalar_rest) {
      frame_group(ix, R.m, W, row + 3 * W * full, orow + 3 * W * full, r0, r1, r2, acc);
      continue;
    }
    for (std::size_t i = 0; i < rest; ++i) {
      const std::size_t o = 3 * (W * full + i);
      acc1 += lane_one(R.m + i, W, row + o, orow + o);
    }
  }
  return status_of(V::all_finite(acc) && acc1 - acc1 == T(0));
}

// Frames of contiguous rows (one block of nk <= 32 sensors), large batches:
// the nf rows are one AoS stream of nf * nk samples, sample i of sensor
// i mod nk, and go as aos() does, in groups of W samples across the rows,
// after single samples that align the output to a line; each group's
// coefficient vectors (lane l: the sensor of sample l) come from a table, as
// the pattern repeats every nk / gcd(W, nk) groups (at most 32 groups, 24 KB
// on the stack). No group straddles a row's sensors the way frames_many()'s
// do, so there is no scalar or masked rest per row, and every store is a
// whole line, which streaming stores need (rows of 17 sensors, 408 or 204
// bytes, do not start on lines). kStream: non-temporal stores.
template <typename T>
struct FrameStreamTable {
  LaneCoeffs<T> group[kFrameBlock];
};
// Group q of the table: lane l holds sensor (s0 + q W + l) mod nk of the
// block (s0: the sensor of the first sample), picked from the lane groups
// with two-source permutes (sensors 0..2W-1 in one; doubles, 8 lanes, need
// a second for sensors 16..31 and a blend), one index vector per group for
// all twelve coefficients. Lane groups past `groups` are never indexed. Not
// inlined: inlined, it left frames_stream()'s loop one register short, the
// input pointer was reloaded from the stack in every group, and the loop's
// speed depended on where the output lay (241 frames of 17 sensors: 33-42
// GB/s over 16 output offsets, a steady 48 (double) and 42 (float) not
// inlined; most likely that reload waiting on output stores to the same
// place within a 4 KiB page).
template <typename T>
__attribute__((target("avx512f"), noinline)) void fill_stream_table(const LaneCoeffs<T>* lanes,
                                                                    std::size_t groups,
                                                                    std::size_t nk, std::size_t s0,
                                                                    std::size_t period,
                                                                    FrameStreamTable<T>& tab) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  using Idx = typename AosIndex<W>::Idx;
  const LaneCoeffs<T>& g1 = lanes[groups > 1 ? 1 : 0];
  const LaneCoeffs<T>* g2 = &lanes[0];
  const LaneCoeffs<T>* g3 = &lanes[0];
  if constexpr (W == 8) {
    g2 = &lanes[groups > 2 ? 2 : 0];
    g3 = &lanes[groups > 3 ? 3 : 0];
  }
  std::size_t s = s0;
  for (std::size_t q = 0; q < period; ++q) {
    alignas(64) Idx sensor[W];
    for (std::size_t l = 0; l < W; ++l) {
      sensor[l] = static_cast<Idx>(s);
      s = s + 1 == nk ? 0 : s + 1;
    }
    const typename V::I ix = V::index(sensor);
    for (std::size_t m = 0; m < kFrameCoeffs; ++m) {
      auto v = V::perm2(V::load(lanes[0].m + m * W), ix, V::load(g1.m + m * W));
      if constexpr (W == 8)
        if (groups > 2)
          v = V::select_hi(ix, v, V::perm2(V::load(g2->m + m * W), ix, V::load(g3->m + m * W)));
      V::store(tab.group[q].m + m * W, v);
    }
  }
}

template <typename T, bool kStream>
__attribute__((target("avx512f"), noinline)) KernelStatus frames_stream(const FrameTable& table,
                                                                        std::size_t j0,
                                                                        std::size_t nk, const T* in,
                                                                        T* out, std::size_t nf) {
  using V = Z<T>;
  constexpr std::size_t W = V::W;
  constexpr std::size_t kGroups = (kFrameBlock + W - 1) / W;
  LaneCoeffs<T> lanes[kGroups];
  const std::size_t groups = (nk + W - 1) / W;
  if (!read_lanes(table, j0, groups, lanes)) return KernelStatus::absent;
  const auto coeff = [&](std::size_t sensor) { return lanes[sensor / W].m + sensor % W; };
  const std::size_t n = nf * nk;
  T acc1 = 0;
  std::size_t i = 0;
  for (; i < n && i < W && (reinterpret_cast<std::uintptr_t>(out + 3 * i) & 63) != 0; ++i)
    acc1 += lane_one(coeff(i % nk), W, in + 3 * i, out + 3 * i);
  auto acc = V::zero();
  if ((reinterpret_cast<std::uintptr_t>(out + 3 * i) & 63) == 0 && i + W <= n) {
    const std::size_t period = nk / std::gcd(W, nk);
    FrameStreamTable<T> tab;
    fill_stream_table(lanes, groups, nk, i % nk, period, tab);
    const AosPerm<T> ix = aos_perm<T>();
    const typename V::M all = V::first(W);
    typename V::V v0, v1, v2;
    for (std::size_t q = 0; i + W <= n; i += W) {
      if constexpr (kStream) prefetch_group(in + 3 * i);
      frame_compute(ix, tab.group[q].m, W, in + 3 * i, all, all, all, v0, v1, v2, acc);
      store3<T, kStream>(out + 3 * i, v0, v1, v2);
      q = q + 1 == period ? 0 : q + 1;
    }
    if constexpr (kStream) _mm_sfence();
  }
  for (; i < n; ++i) acc1 += lane_one(coeff(i % nk), W, in + 3 * i, out + 3 * i);
  return status_of(V::all_finite(acc) && acc1 - acc1 == T(0));
}

// Three bodies: a one-frame call does not pay for the stack frame of the
// copy (one_frame()), and large batches of contiguous rows go as one AoS
// stream (frames_stream()).
template <typename T>
KernelStatus frames(const StreamSlot* /*slots*/, std::size_t /*slot_step*/, const FrameTable& table,
                    std::size_t j0, std::size_t nk, const T* in, T* out, std::size_t nf,
                    std::size_t row_step, bool stream) {
#if IMUCAL_SLOT_PLAIN_READS
  if (nf == 1) return one_frame(table, j0, nk, in, out);
#endif
  if (row_step == 3 * nk && nf * row_step * sizeof(T) >= kAlignBatchBytes && value_aligned(out))
    return stream ? frames_stream<T, true>(table, j0, nk, in, out, nf)
                  : frames_stream<T, false>(table, j0, nk, in, out, nf);
  return frames_many(table, j0, nk, in, out, nf, row_step);
}

StreamKernels make_table() {
  const StreamKernels* avx2 = stream_kernels_avx2();
  StreamKernels k = *avx2;  // one sample, strided, frames
  k.aos_d = aos<double>;
  k.aos_f = aos<float>;
  k.soa_d = soa<double>;
  k.soa_f = soa<float>;
  k.frames_d = frames<double>;
  k.frames_f = frames<float>;
  return k;
}

}  // namespace

const StreamKernels* stream_kernels_avx512() noexcept {
  if (stream_kernels_avx2() == nullptr) return nullptr;
  static const StreamKernels table = make_table();
  return &table;
}
bool cpu_has_avx512() noexcept {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx2");
}

#else

const StreamKernels* stream_kernels_avx512() noexcept { return nullptr; }
bool cpu_has_avx512() noexcept { return false; }

#endif

}  // namespace imucal::detail
