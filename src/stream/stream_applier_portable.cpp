// StreamApplier kernels in plain C++ (the portable fallback): per component
// ((S_r0 x + S_r1 y) + S_r2 z) - c_r, every operation rounded (no FMA).
#include <cstddef>

#include "stream/stream_applier_kernels.hpp"

#if defined(__clang__)
#pragma clang fp contract(off)
#endif

namespace imucal::detail {
namespace {

template <typename T>
inline void calib3(const Coeffs<T>& k, T x, T y, T z, T* out) {
  // All three inputs are read before any output is written (in place is safe).
  const T o0 = ((k.s[0][0] * x + k.s[0][1] * y) + k.s[0][2] * z) - k.c[0];
  const T o1 = ((k.s[1][0] * x + k.s[1][1] * y) + k.s[1][2] * z) - k.c[1];
  const T o2 = ((k.s[2][0] * x + k.s[2][1] * y) + k.s[2][2] * z) - k.c[2];
  out[0] = o0;
  out[1] = o1;
  out[2] = o2;
}

// A sum of all outputs is finite only if every output is (an overflow of the
// sum only sends the caller to its exact scan).
template <typename T>
inline KernelStatus finite_sum(T s) {
  return s - s == T(0) ? KernelStatus::ok : KernelStatus::non_finite;
}

template <typename T>
KernelStatus one(const StreamSlot& sl, const T* in, T* out) {
  Coeffs<T> k;
  if (!read_slot(sl, k)) return KernelStatus::absent;
  calib3(k, in[0], in[1], in[2], out);
  return finite_sum((out[0] + out[1]) + out[2]);
}

template <typename T>
KernelStatus aos(const StreamSlot& sl, const T* in, T* out, std::size_t n, bool /*stream*/) {
  Coeffs<T> k;
  if (!read_slot(sl, k)) return KernelStatus::absent;
  T acc = 0;
  for (std::size_t i = 0; i < n; ++i) {
    calib3(k, in[3 * i], in[3 * i + 1], in[3 * i + 2], out + 3 * i);
    acc += (out[3 * i] + out[3 * i + 1]) + out[3 * i + 2];
  }
  return finite_sum(acc);
}

template <typename T>
KernelStatus soa(const StreamSlot& sl, const Soa3<const T>& in, const Soa3<T>& out, std::size_t n,
                 bool /*stream*/) {
  Coeffs<T> k;
  if (!read_slot(sl, k)) return KernelStatus::absent;
  const T* x = in.x;
  const T* y = in.y;
  const T* z = in.z;
  T* ox = out.x;
  T* oy = out.y;
  T* oz = out.z;
  const T s00 = k.s[0][0], s01 = k.s[0][1], s02 = k.s[0][2];
  const T s10 = k.s[1][0], s11 = k.s[1][1], s12 = k.s[1][2];
  const T s20 = k.s[2][0], s21 = k.s[2][1], s22 = k.s[2][2];
  const T c0 = k.c[0], c1 = k.c[1], c2 = k.c[2];
  T a0 = 0, a1 = 0, a2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const T xi = x[i], yi = y[i], zi = z[i];
    const T o0 = ((s00 * xi + s01 * yi) + s02 * zi) - c0;
    const T o1 = ((s10 * xi + s11 * yi) + s12 * zi) - c1;
    const T o2 = ((s20 * xi + s21 * yi) + s22 * zi) - c2;
    ox[i] = o0;
    oy[i] = o1;
    oz[i] = o2;
    a0 += o0;
    a1 += o1;
    a2 += o2;
  }
  return finite_sum((a0 + a1) + a2);
}

template <typename T>
KernelStatus strided(const StreamSlot& sl, const T* in, std::size_t in_step, T* out,
                     std::size_t out_step, std::size_t n) {
  Coeffs<T> k;
  if (!read_slot(sl, k)) return KernelStatus::absent;
  T acc = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const T* p = in + i * in_step;
    T* q = out + i * out_step;
    calib3(k, p[0], p[1], p[2], q);
    acc += (q[0] + q[1]) + q[2];
  }
  return finite_sum(acc);
}

template <typename T>
KernelStatus frames(const StreamSlot* slots, std::size_t slot_step, const FrameTable& /*table*/,
                    std::size_t /*j0*/, std::size_t nk, const T* in, T* out, std::size_t nf,
                    std::size_t row_step, bool /*stream*/) {
  Coeffs<T> k[kFrameBlock];
  for (std::size_t j = 0; j < nk; ++j)
    if (!read_slot(slots[j * slot_step], k[j])) return KernelStatus::absent;
  T acc = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const T* p = in + f * row_step;
    T* q = out + f * row_step;
    for (std::size_t j = 0; j < nk; ++j) {
      calib3(k[j], p[3 * j], p[3 * j + 1], p[3 * j + 2], q + 3 * j);
      acc += (q[3 * j] + q[3 * j + 1]) + q[3 * j + 2];
    }
  }
  return finite_sum(acc);
}

const StreamKernels kPortable = {
    one<double>, one<float>,      aos<double>,    aos<float>,     soa<double>,
    soa<float>,  strided<double>, strided<float>, frames<double>, frames<float>,
};

}  // namespace

const StreamKernels& stream_kernels_portable() noexcept { return kPortable; }

}  // namespace imucal::detail
