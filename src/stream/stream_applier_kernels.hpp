// Internal: the calibration slots of StreamApplier (include/imucal/stream_applier.hpp)
// and the kernel table. One table per SIMD level; stream_applier.cpp picks one
// at create(). Every kernel reads the coefficients it needs from the slot
// itself, straight into registers (a copy to the stack first and a vector load
// of that copy would stall on store forwarding, which cost a one-sample call
// about 20 ns), and writes no output before it has a consistent copy.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "imucal/stream_applier.hpp"

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define IMUCAL_SPIN_PAUSE() _mm_pause()
#else
#include <thread>
#define IMUCAL_SPIN_PAUSE() std::this_thread::yield()
#endif

namespace imucal::detail {

// The coefficients of one precision as scalars: y_r = ((s[r][0] x + s[r][1] y) + s[r][2] z) - c[r].
template <typename T>
struct Coeffs {
  T s[3][3];
  T c[3];
};

using imucal::detail::SlotArrays;
using imucal::detail::StreamSlot;

// The two halves of every reader of a slot or frame table (read_slot() and
// the kernels' own readers into vector registers): wait for an even sequence
// and return it ...
inline std::uint32_t seq_begin(const std::atomic<std::uint32_t>& seq) noexcept {
  for (;;) {
    const std::uint32_t s1 = seq.load(std::memory_order_acquire);
    if ((s1 & 1u) == 0) return s1;
    IMUCAL_SPIN_PAUSE();
  }
}
inline std::uint32_t seq_begin(const StreamSlot& sl) noexcept { return seq_begin(sl.seq); }
// ... and, after the acquire loads of the values or the acquire fence after
// plain loads (either keeps this load after them), tell whether no writer
// came in between.
inline bool seq_unchanged(const std::atomic<std::uint32_t>& seq, std::uint32_t s1) noexcept {
  return seq.load(std::memory_order_relaxed) == s1;
}
inline bool seq_unchanged(const StreamSlot& sl, std::uint32_t s1) noexcept {
  return seq_unchanged(sl.seq, s1);
}

// Sensors a frames kernel handles per call (their coefficients live on its stack).
inline constexpr std::size_t kFrameBlock = 32;
inline constexpr std::size_t kFrameCoeffs = 12;

// The calibrations of one triad of every sensor, laid out for the frames
// kernels in blocks of kFrameBlock sensors (the block of a frames kernel
// call): coefficient m of sensor j is at frame_index(m, j), so that W
// consecutive sensors' values of one coefficient are one vector load at a
// fixed offset from the block's start. m = 3k + r is S(r, k) (column-major),
// m = 9 + r is c_r. The last block is padded with zeros. One sequence lock
// for the whole table: a frames call reads every sensor's coefficients from
// one moment. set_calibration() and clear_calibration() update it after the
// sensor's slot, while they hold the slot.
struct FrameTable {
  std::atomic<std::uint32_t> seq{0};      // odd while a writer updates the table
  std::atomic<std::uint32_t> present{0};  // sensors that have a calibration of this triad
  std::size_t sensors = 0;
  std::size_t size = 0;  // values per array: kFrameCoeffs * kFrameBlock per block
  std::unique_ptr<std::atomic<std::uint64_t>[]> d;  // double bit patterns
  std::unique_ptr<std::atomic<std::uint32_t>[]> f;  // float bits of d
};
// Where coefficient m of sensor j sits in a FrameTable array.
inline constexpr std::size_t frame_index(std::size_t m, std::size_t j) noexcept {
  return (j / kFrameBlock) * (kFrameCoeffs * kFrameBlock) + m * kFrameBlock + j % kFrameBlock;
}
// The table's array of precision T.
template <typename T>
inline const std::atomic<typename SlotArrays<T>::Bits>* frame_values(const FrameTable& t) noexcept {
  if constexpr (sizeof(T) == 8)
    return t.d.get();
  else
    return t.f.get();
}

// Reader side of the sequence lock: a consistent copy of the coefficients of
// precision T. Returns false (and leaves k unspecified) when the slot holds no
// calibration. Scalar atomic loads only, so that the compiler cannot merge
// them into a vector load of memory just written.
template <typename T>
inline bool read_slot(const StreamSlot& sl, Coeffs<T>& k) noexcept {
  using A = SlotArrays<T>;
  const auto* s = A::s(sl);
  const auto* c = A::c(sl);
  for (;;) {
    const std::uint32_t s1 = seq_begin(sl);
    const bool present = sl.present.load(std::memory_order_acquire) != 0;
    // Written out: compilers keep a loop over atomics rolled, through the stack.
    k.s[0][0] = A::load(s[0]);
    k.s[1][0] = A::load(s[1]);
    k.s[2][0] = A::load(s[2]);
    k.s[0][1] = A::load(s[4]);
    k.s[1][1] = A::load(s[5]);
    k.s[2][1] = A::load(s[6]);
    k.s[0][2] = A::load(s[8]);
    k.s[1][2] = A::load(s[9]);
    k.s[2][2] = A::load(s[10]);
    k.c[0] = A::load(c[0]);
    k.c[1] = A::load(c[1]);
    k.c[2] = A::load(c[2]);
    if (seq_unchanged(sl, s1)) return present;
  }
}

// What a kernel reports: detail::KernelStatus (include/imucal/stream_applier.hpp,
// where the inline AoS path of StreamApplier::apply_aos() reads it).

// Every kernel computes y = S x - c per sample with the level's per-component
// formula (the same for all kernels of a level). Input and output are
// identical or do not overlap. `stream`: the caller allows non-temporal
// stores (out-of-place, large).
struct StreamKernels {
  KernelStatus (*one_d)(const StreamSlot& sl, const double* in, double* out);
  KernelStatus (*one_f)(const StreamSlot& sl, const float* in, float* out);
  KernelStatus (*aos_d)(const StreamSlot& sl, const double* in, double* out, std::size_t n,
                        bool stream);
  KernelStatus (*aos_f)(const StreamSlot& sl, const float* in, float* out, std::size_t n,
                        bool stream);
  // SoA arrays by reference: kernel and caller read the same pointers (a copy
  // of a by-value Soa3 can stall on store forwarding).
  KernelStatus (*soa_d)(const StreamSlot& sl, const Soa3<const double>& in, const Soa3<double>& out,
                        std::size_t n, bool stream);
  KernelStatus (*soa_f)(const StreamSlot& sl, const Soa3<const float>& in, const Soa3<float>& out,
                        std::size_t n, bool stream);
  // Steps in elements between consecutive records.
  KernelStatus (*strided_d)(const StreamSlot& sl, const double* in, std::size_t in_step,
                            double* out, std::size_t out_step, std::size_t n);
  KernelStatus (*strided_f)(const StreamSlot& sl, const float* in, std::size_t in_step, float* out,
                            std::size_t out_step, std::size_t n);
  // Frames: `frames` rows of `nk` (<= kFrameBlock) AoS samples, row r starting
  // at in + r * row_step; sample j of a row is sensor j0 + j, calibrated with
  // slot `slots[j * slot_step]` (the portable and AVX2 kernels) or sensor
  // j0 + j (j0 a multiple of kFrameBlock) of `table` (AVX-512). Reads every
  // coefficient before writing anything. `stream` as above, and only when
  // the rows are contiguous (row_step == 3 nk).
  KernelStatus (*frames_d)(const StreamSlot* slots, std::size_t slot_step, const FrameTable& table,
                           std::size_t j0, std::size_t nk, const double* in, double* out,
                           std::size_t frames, std::size_t row_step, bool stream);
  KernelStatus (*frames_f)(const StreamSlot* slots, std::size_t slot_step, const FrameTable& table,
                           std::size_t j0, std::size_t nk, const float* in, float* out,
                           std::size_t frames, std::size_t row_step, bool stream);
};

// Plain C++ kernels (always available).
const StreamKernels& stream_kernels_portable() noexcept;
// AVX2 kernels; nullptr when this build has none (not x86-64 GCC/Clang).
const StreamKernels* stream_kernels_avx2() noexcept;
// Whether the CPU runs the AVX2 kernels.
bool cpu_has_avx2() noexcept;
// AVX-512F kernels for AoS and SoA, the AVX2 ones for the rest; nullptr when
// this build has none.
const StreamKernels* stream_kernels_avx512() noexcept;
// Whether the CPU runs them (AVX-512F and AVX2).
bool cpu_has_avx512() noexcept;

}  // namespace imucal::detail
