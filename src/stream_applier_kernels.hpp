// Internal: the kernel table of StreamApplier (include/imucal/stream_applier.hpp).
// One table per SIMD level; stream_applier.cpp picks one at create().
#pragma once

#include <cstddef>

#include "imucal/stream_applier.hpp"

namespace imucal::detail {

// Every batch kernel computes y = S x - c per sample with the level's
// per-component formula (the same for all kernels of a level) and returns
// true when every output value is finite (false: some may not be; the caller
// scans the output). Input and output are identical or do not overlap.
// `stream`: the caller allows non-temporal stores (out-of-place, large).
struct StreamKernels {
  bool (*one_d)(const StreamCoeffs<double>& k, const double* in, double* out);
  bool (*one_f)(const StreamCoeffs<float>& k, const float* in, float* out);
  bool (*aos_d)(const StreamCoeffs<double>& k, const double* in, double* out, std::size_t n,
                bool stream);
  bool (*aos_f)(const StreamCoeffs<float>& k, const float* in, float* out, std::size_t n,
                bool stream);
  bool (*soa_d)(const StreamCoeffs<double>& k, const double* const in[3], double* const out[3],
                std::size_t n, bool stream);
  bool (*soa_f)(const StreamCoeffs<float>& k, const float* const in[3], float* const out[3],
                std::size_t n, bool stream);
  // Steps in elements between consecutive records.
  bool (*strided_d)(const StreamCoeffs<double>& k, const double* in, std::size_t in_step,
                    double* out, std::size_t out_step, std::size_t n);
  bool (*strided_f)(const StreamCoeffs<float>& k, const float* in, std::size_t in_step, float* out,
                    std::size_t out_step, std::size_t n);
  // Frames: `frames` rows of `nk` AoS samples, row r starting at in + r * row_step,
  // sample j of a row calibrated with k[j].
  bool (*frames_d)(const StreamCoeffs<double>* k, std::size_t nk, const double* in, double* out,
                   std::size_t frames, std::size_t row_step);
  bool (*frames_f)(const StreamCoeffs<float>* k, std::size_t nk, const float* in, float* out,
                   std::size_t frames, std::size_t row_step);
};

// Plain C++ kernels (always available).
const StreamKernels& stream_kernels_portable() noexcept;
// AVX2 + FMA kernels; nullptr when this build has none (not x86-64 GCC/Clang).
const StreamKernels* stream_kernels_avx2() noexcept;
// Whether the CPU runs the AVX2 kernels (AVX2 and FMA).
bool cpu_has_avx2_fma() noexcept;

}  // namespace imucal::detail
