// StreamApplier throughput next to its baselines, all in this binary and run:
//   memcpy   - copying the same bytes (the out-of-cache goal's baseline; copy_nt
//              and the applier pass it here)
//   scalar   - a plain loop of S (x - b) per sample (what an application writes)
//   inline   - the same formula as the applier, S x - c, as a static inline
//              per-sample function in this translation unit (the way users call
//              Fusion's FusionModelInertial, or write their own): the baseline
//              most users really have. The compiler sees the loop and the
//              coefficients and may vectorise and contract it as it likes.
//   peer     - a per-sample calibration function called once per sample, the
//              form peer C libraries expose (imu_calibrate(&cal, in, out))
//   applier  - StreamApplier (apply_aos, apply_soa, apply_frames)
//   applier_nt_off - StreamApplier with ordinary stores only (StreamApplierOptions::
//              streaming_store_bytes = 0; out-of-cache sizes only; the default
//              streams batches above a quarter of the L3, as memcpy does)
//   applier_nt_on - the AVX2 kernel with non-temporal stores (streaming_store_bytes
//              = 8 MiB; out-of-cache sizes only)
//   copy_nt  - (out-of-cache sizes) the layout's bytes copied with AVX-512
//              streaming stores, no arithmetic and no software prefetch, SoA
//              as its three arrays at once as the applier reads and writes
//              them: the reference for the layout's memory traffic (memcpy
//              copies one array)
//   inline_mem - (one-sample rows) the inline function reading the calibration
//              from the caller's object in memory, as a handler called once per
//              sample does; `inline` keeps it in registers across the 256 calls
// The same source is built twice: bench_stream with the project's flags (what a
// distribution package has) and bench_stream_native with -march=native (what a
// user tuning for one machine has; the baselines then use AVX-512 and FMA).
// Names: <layout>/<precision>/s<sensors>/n<samples>/<variant>; layouts aos, soa
// (1 sensor) and frames (17 sensors interleaved, AoS). Throughput is input
// bytes per second (SetBytesProcessed), the same definition for every variant,
// so ratios are direct; bench/bench_table.py turns the JSON output into a table.
// one/<precision>/s1/n1/{inline,peer,applier}: time of one single-sample call (see run_one).
#include <benchmark/benchmark.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define IMUCAL_BENCH_COPY_NT 1
#endif

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "imucal/stream_applier.hpp"

using namespace imucal;

namespace {

constexpr std::size_t kFrameSensors = 17;

TriadCalibration cal_of(std::size_t sensor) {
  TriadCalibration c;
  const double e = 0.001 * static_cast<double>(sensor);
  c.S << 1.01 + e, 0.002, -0.003, 0.001, 0.99 - e, 0.004, -0.002, 0.003, 1.02;
  c.b = Vec3(0.03 + e, -0.02, 0.05 - e);
  return c;
}

// Plain per-sensor parameters for the baselines.
template <typename T>
struct PlainCal {
  T S[9];
  T b[3];
};
template <typename T>
PlainCal<T> plain(const TriadCalibration& c) {
  PlainCal<T> p;
  for (int i = 0; i < 3; ++i) {
    p.b[i] = static_cast<T>(c.b(i));
    for (int j = 0; j < 3; ++j) p.S[3 * i + j] = static_cast<T>(c.S(i, j));
  }
  return p;
}

template <typename T>
inline void plain_apply(const PlainCal<T>& c, const T* in, T* out) {
  const T x = in[0] - c.b[0], y = in[1] - c.b[1], z = in[2] - c.b[2];
  out[0] = c.S[0] * x + c.S[1] * y + c.S[2] * z;
  out[1] = c.S[3] * x + c.S[4] * y + c.S[5] * z;
  out[2] = c.S[6] * x + c.S[7] * y + c.S[8] * z;
}

// The inline baseline: the applier's formula S x - c, with c = S b computed
// once, as a static inline function the compiler sees at the call.
template <typename T>
struct InlineCal {
  T S[9];
  T c[3];
};
template <typename T>
InlineCal<T> inline_cal(const TriadCalibration& cal) {
  InlineCal<T> p;
  const Vec3 c = cal.S * cal.b;
  for (int i = 0; i < 3; ++i) {
    p.c[i] = static_cast<T>(c(i));
    for (int j = 0; j < 3; ++j) p.S[3 * i + j] = static_cast<T>(cal.S(i, j));
  }
  return p;
}
template <typename T>
static inline void inline_apply(const InlineCal<T>& c, const T* in, T* out) {
  const T x = in[0], y = in[1], z = in[2];
  out[0] = c.S[0] * x + c.S[1] * y + c.S[2] * z - c.c[0];
  out[1] = c.S[3] * x + c.S[4] * y + c.S[5] * z - c.c[1];
  out[2] = c.S[6] * x + c.S[7] * y + c.S[8] * z - c.c[2];
}

// The peer-library form: one out-of-line call per sample.
template <typename T>
__attribute__((noinline)) void peer_calibrate(const PlainCal<T>* c, const T* in, T* out) {
  plain_apply(*c, in, out);
}

#if defined(IMUCAL_BENCH_COPY_NT)
// copy_nt: k arrays of `bytes` each, copied together line by line with
// non-temporal stores (outputs share their alignment within a line, as the
// benchmark's do; the unaligned head and the tail go through memcpy).
__attribute__((target("avx512f"))) void copy_nt(const char* const* in, char* const* out,
                                                std::size_t k, std::size_t bytes) {
  const std::size_t head =
      std::min(bytes, (64 - (reinterpret_cast<std::uintptr_t>(out[0]) & 63)) & 63);
  const std::size_t lines = (bytes - head) / 64;
  for (std::size_t a = 0; a < k; ++a) std::memcpy(out[a], in[a], head);
  for (std::size_t l = 0; l < lines; ++l)
    for (std::size_t a = 0; a < k; ++a)
      _mm512_stream_si512(reinterpret_cast<__m512i*>(out[a] + head + 64 * l),
                          _mm512_loadu_si512(in[a] + head + 64 * l));
  _mm_sfence();
  const std::size_t done = head + 64 * lines;
  for (std::size_t a = 0; a < k; ++a) std::memcpy(out[a] + done, in[a] + done, bytes - done);
}
#endif

enum class Layout { aos, soa, frames };
enum class Variant {
  memcpy_,
  scalar,
  inline_,
  inline_mem,
  copy_nt,
  peer,
  applier,
  applier_nt_off,
  applier_nt
};

const char* name(Layout l) {
  return l == Layout::aos ? "aos" : l == Layout::soa ? "soa" : "frames";
}
const char* name(Variant v) {
  switch (v) {
    case Variant::memcpy_: return "memcpy";
    case Variant::scalar: return "scalar";
    case Variant::inline_: return "inline";
    case Variant::inline_mem: return "inline_mem";
    case Variant::copy_nt: return "copy_nt";
    case Variant::peer: return "peer";
    case Variant::applier: return "applier";
    case Variant::applier_nt_off: return "applier_nt_off";
    case Variant::applier_nt: return "applier_nt_on";
  }
  return "?";
}

// The input and output arrays of one size, shared by every variant of that
// size and kept for the whole run, so that all variants stream the very same
// pages however the run orders them (--benchmark_enable_random_interleaving).
// All sizes together take about 1.5 GB.
// Blocks of 4 MiB and more are anonymous mappings on transparent huge pages
// (madvise(MADV_HUGEPAGE); what THP=always gives every large allocation). On
// 4 KiB pages the out-of-cache figures depend on the physical pages a process
// happens to get: on this VM a 240 MB streaming copy gave 17.6-29.1 GB/s over
// five processes on 4 KiB pages, 27.4-28.7 on huge pages.
// Input and output are one allocation, the output starting 1 KiB past the
// first 4 KiB boundary after the input's end: where they start at the same
// place within a 4 KiB page (two separate allocations may, depending on the
// order the run makes them in), a load waits for the previous call's stores
// to the other buffer (the CPU compares the low 12 address bits first) and
// every vector variant, memcpy too, runs at half speed at 13-16 samples.
template <typename T>
class Block {
 public:
  Block() = default;
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;
  ~Block() {
#if defined(__linux__)
    if (map_ != nullptr) munmap(map_, map_bytes_);
#endif
  }
  // values zeroed
  T* allocate(std::size_t values) {
    const std::size_t bytes = values * sizeof(T);
#if defined(__linux__)
    constexpr std::size_t kHuge = std::size_t(2) << 20;
    if (bytes >= 2 * kHuge) {
      map_bytes_ = bytes + kHuge;
      void* m =
          mmap(nullptr, map_bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (m != MAP_FAILED) {
        map_ = m;
        const auto at = (reinterpret_cast<std::uintptr_t>(m) + kHuge - 1) & ~(kHuge - 1);
        (void)madvise(reinterpret_cast<void*>(at), bytes, MADV_HUGEPAGE);  // a hint: may fail
        std::memset(reinterpret_cast<void*>(at), 0, bytes);  // every page mapped before timing
        return reinterpret_cast<T*>(at);
      }
    }
#endif
    small_.assign(values, T(0));
    return small_.data();
  }

 private:
  std::vector<T> small_;
  void* map_ = nullptr;
  std::size_t map_bytes_ = 0;
};
template <typename T>
struct Buffers {
  Block<T> block;
  T* in = nullptr;
  T* out = nullptr;
};
template <typename T>
Buffers<T>& buffers(std::size_t n) {
  static std::map<std::size_t, Buffers<T>> all;
  auto [it, fresh] = all.try_emplace(n);
  Buffers<T>& b = it->second;
  if (fresh) {
    const std::size_t page = 4096 / sizeof(T);
    const std::size_t gap = (3 * n + page - 1) / page * page + 1024 / sizeof(T);
    b.in = b.block.allocate(gap + 3 * n);
    b.out = b.in + gap;
    std::mt19937_64 rng(1);
    std::normal_distribution<double> d(0.0, 1.0);
    for (std::size_t k = 0; k < 3 * n; ++k) b.in[k] = static_cast<T>(d(rng));
  }
  return b;
}

template <typename T>
void run(benchmark::State& st, Layout layout, Variant variant, std::size_t n_req) {
  const std::size_t sensors = layout == Layout::frames ? kFrameSensors : 1;
  const std::size_t frames = (n_req + sensors - 1) / sensors;
  const std::size_t n = frames * sensors;  // samples
  Buffers<T>& buf = buffers<T>(n);

  StreamApplierOptions opt;
  if (variant == Variant::applier_nt) {  // the AVX2 kernel has the streaming-store path
    opt.streaming_store_bytes = std::size_t(8) << 20;
    if (simd_level_supported(SimdLevel::avx2)) opt.simd = SimdLevel::avx2;
  }
  if (variant == Variant::applier_nt_off) opt.streaming_store_bytes = 0;
  auto applier = StreamApplier::create(sensors, opt);
  if (!applier) {
    st.SkipWithError(applier.error().message.c_str());
    return;
  }
  std::vector<PlainCal<T>> pc;
  std::vector<InlineCal<T>> ic;
  for (std::size_t s = 0; s < sensors; ++s) {
    (void)applier->set_calibration(s, Triad::accelerometer, cal_of(s));
    pc.push_back(plain<T>(cal_of(s)));
    ic.push_back(inline_cal<T>(cal_of(s)));
  }
  const StreamApplier& a = *applier;
  const std::size_t arrays = layout == Layout::soa ? 3 : 1;  // copy_nt
  const std::size_t array_bytes = sizeof(T) * 3 * n / arrays;
  const char* copy_in[3];
  char* copy_out[3];
  for (std::size_t k = 0; k < arrays; ++k) {
    copy_in[k] = reinterpret_cast<const char*>(buf.in) + k * array_bytes;
    copy_out[k] = reinterpret_cast<char*>(buf.out) + k * array_bytes;
  }
  if (variant == Variant::copy_nt) {
#if defined(IMUCAL_BENCH_COPY_NT)
    if (!__builtin_cpu_supports("avx512f")) {
      st.SkipWithError("copy_nt needs AVX-512F");
      return;
    }
#else
    st.SkipWithError("copy_nt needs x86-64 and GCC or Clang");
    return;
#endif
  }
  const PlainCal<T>* cals = pc.data();
  const InlineCal<T>* icals = ic.data();
  T* o = buf.out;
  const T* i = buf.in;
  for (auto _ : st) {
    switch (variant) {
      case Variant::memcpy_: std::memcpy(o, i, sizeof(T) * 3 * n); break;
      case Variant::copy_nt:
#if defined(IMUCAL_BENCH_COPY_NT)
        copy_nt(copy_in, copy_out, arrays, array_bytes);
#endif
        break;
      case Variant::scalar:
        if (layout == Layout::soa) {
          const PlainCal<T> c = cals[0];
          for (std::size_t k = 0; k < n; ++k) {
            const T x = i[k] - c.b[0], y = i[n + k] - c.b[1], z = i[2 * n + k] - c.b[2];
            o[k] = c.S[0] * x + c.S[1] * y + c.S[2] * z;
            o[n + k] = c.S[3] * x + c.S[4] * y + c.S[5] * z;
            o[2 * n + k] = c.S[6] * x + c.S[7] * y + c.S[8] * z;
          }
        } else if (sensors == 1) {
          const PlainCal<T> c = cals[0];
          for (std::size_t k = 0; k < n; ++k) plain_apply(c, i + 3 * k, o + 3 * k);
        } else {
          for (std::size_t f = 0, k = 0; f < frames; ++f)
            for (std::size_t s = 0; s < sensors; ++s, ++k)
              plain_apply(cals[s], i + 3 * k, o + 3 * k);
        }
        break;
      case Variant::inline_:
        if (layout == Layout::soa) {
          const InlineCal<T> c = icals[0];
          for (std::size_t k = 0; k < n; ++k) {
            const T x[3] = {i[k], i[n + k], i[2 * n + k]};
            T y[3];
            inline_apply(c, x, y);
            o[k] = y[0];
            o[n + k] = y[1];
            o[2 * n + k] = y[2];
          }
        } else if (sensors == 1) {
          const InlineCal<T> c = icals[0];
          for (std::size_t k = 0; k < n; ++k) inline_apply(c, i + 3 * k, o + 3 * k);
        } else {
          for (std::size_t f = 0, k = 0; f < frames; ++f)
            for (std::size_t s = 0; s < sensors; ++s, ++k)
              inline_apply(icals[s], i + 3 * k, o + 3 * k);
        }
        break;
      case Variant::peer:
        if (layout == Layout::soa) {
          for (std::size_t k = 0; k < n; ++k) {
            T x[3] = {i[k], i[n + k], i[2 * n + k]}, y[3];
            peer_calibrate(cals, x, y);
            o[k] = y[0];
            o[n + k] = y[1];
            o[2 * n + k] = y[2];
          }
        } else {
          for (std::size_t f = 0, k = 0; f < frames; ++f)
            for (std::size_t s = 0; s < sensors; ++s, ++k)
              peer_calibrate(cals + s, i + 3 * k, o + 3 * k);
        }
        break;
      case Variant::inline_mem:  // one-sample rows only
        break;
      case Variant::applier:
      case Variant::applier_nt_off:
      case Variant::applier_nt: {
        Status r;
        if (layout == Layout::aos)
          r = a.apply_aos(0, Triad::accelerometer, i, o, n);
        else if (layout == Layout::soa)
          r = a.apply_soa(0, Triad::accelerometer, Soa3<const T>{i, i + n, i + 2 * n},
                          Soa3<T>{o, o + n, o + 2 * n}, n);
        else
          r = a.apply_frames(Triad::accelerometer, i, o, frames);
        if (!r) st.SkipWithError(r.error().message.c_str());
        break;
      }
    }
    benchmark::DoNotOptimize(o);
    benchmark::ClobberMemory();
  }
  if ((variant == Variant::copy_nt || variant == Variant::memcpy_) &&
      std::memcmp(buf.in, buf.out, sizeof(T) * 3 * n) != 0)
    st.SkipWithError("the copy differs from its input");
  st.SetBytesProcessed(static_cast<std::int64_t>(st.iterations()) *
                       static_cast<std::int64_t>(sizeof(T) * 3 * n));
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations()) * static_cast<std::int64_t>(n));
  st.counters["samples"] = static_cast<double>(n);
  st.SetLabel(to_string(a.simd_level()));
}

// One-sample calls: each iteration calls StreamApplier::apply() (variant
// applier), the inline per-sample function (variant inline) or the peer
// per-sample function (variant peer) once for each of 256 samples in L1, so
// that the benchmark loop's own cost (about 1-2 ns per iteration, more than a
// call) is spread over 256 calls. Each call is followed by a compiler barrier
// (benchmark::ClobberMemory), as a sample that arrives on its own is followed
// by other code: without it the compiler would vectorise 256 inline calls into
// one batch, which is not a one-sample call any more. Time per call = iteration
// time / 256 (the items_per_second rate is calls per second).
constexpr std::size_t kOneCalls = 256;
template <typename T>
void run_one(benchmark::State& st, Variant variant) {
  auto applier = StreamApplier::create(1);
  (void)applier->set_calibration(0, Triad::accelerometer, cal_of(0));
  const StreamApplier& a = *applier;
  const PlainCal<T> pc = plain<T>(cal_of(0));
  const InlineCal<T> ic = inline_cal<T>(cal_of(0));
  // inline_mem: the same coefficients in an object the compiler must read
  // again after each barrier (its address has escaped), as a user's sensor
  // object holding its calibration is.
  const auto held = std::make_unique<InlineCal<T>>(ic);
  const InlineCal<T>* mem = held.get();
  benchmark::DoNotOptimize(mem);
  std::vector<T> in(3 * kOneCalls), out(3 * kOneCalls);
  for (std::size_t k = 0; k < in.size(); ++k) in[k] = static_cast<T>(0.001 * k);
  const T* i = in.data();
  T* o = out.data();
  std::size_t failed = 0;
  for (auto _ : st) {
    if (variant == Variant::applier) {
      for (std::size_t k = 0; k < kOneCalls; ++k) {
        failed += !a.apply(0, Triad::accelerometer, i + 3 * k, o + 3 * k).ok();
        benchmark::ClobberMemory();
      }
    } else if (variant == Variant::inline_) {
      for (std::size_t k = 0; k < kOneCalls; ++k) {
        inline_apply(ic, i + 3 * k, o + 3 * k);
        benchmark::ClobberMemory();
      }
    } else if (variant == Variant::inline_mem) {
      for (std::size_t k = 0; k < kOneCalls; ++k) {
        inline_apply(*mem, i + 3 * k, o + 3 * k);
        benchmark::ClobberMemory();
      }
    } else {
      for (std::size_t k = 0; k < kOneCalls; ++k) {
        peer_calibrate(&pc, i + 3 * k, o + 3 * k);
        benchmark::ClobberMemory();
      }
    }
    benchmark::DoNotOptimize(o);
    benchmark::ClobberMemory();
  }
  if (failed) st.SkipWithError("StreamApplier::apply failed");
  const auto calls =
      static_cast<std::int64_t>(st.iterations()) * static_cast<std::int64_t>(kOneCalls);
  st.SetItemsProcessed(calls);
  st.SetBytesProcessed(calls * static_cast<std::int64_t>(3 * sizeof(T)));
  st.counters["calls_per_iteration"] = static_cast<double>(kOneCalls);
  st.SetLabel(to_string(a.simd_level()));
}

template <typename T>
void register_all(const char* prec) {
  for (Layout l : {Layout::aos, Layout::soa, Layout::frames})
    for (std::size_t n : {std::size_t(1), std::size_t(13), std::size_t(16), std::size_t(32),
                          std::size_t(256), std::size_t(4096), std::size_t(10000000)})
      for (Variant v :
           {Variant::memcpy_, Variant::copy_nt, Variant::scalar, Variant::inline_, Variant::peer,
            Variant::applier, Variant::applier_nt_off, Variant::applier_nt}) {
        const bool out_of_cache_only = v == Variant::applier_nt || v == Variant::applier_nt_off ||
                                       v == Variant::copy_nt;
        if (out_of_cache_only && n < 1000000) continue;
        const std::string nm = std::string(name(l)) + "/" + prec + "/s" +
                               std::to_string(l == Layout::frames ? kFrameSensors : 1) + "/n" +
                               std::to_string(n) + "/" + name(v);
        auto* b = benchmark::RegisterBenchmark(
            nm.c_str(), [l, v, n](benchmark::State& st) { run<T>(st, l, v, n); });
        if (n >= 1000000) b->Unit(benchmark::kMillisecond)->MinTime(1.0);
      }
  for (Variant v : {Variant::inline_, Variant::inline_mem, Variant::peer, Variant::applier})
    benchmark::RegisterBenchmark((std::string("one/") + prec + "/s1/n1/" + name(v)).c_str(),
                                 [v](benchmark::State& st) { run_one<T>(st, v); });
}

}  // namespace

int main(int argc, char** argv) {
  register_all<double>("double");
  register_all<float>("float");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
