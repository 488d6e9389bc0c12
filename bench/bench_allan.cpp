// The full octave overlapping Allan deviation of 6 channels x 3.6e6 samples
// (1 h of a 6-axis IMU at 1 kHz, stored as a Recording stores it: gyro and
// accel as arrays of 3-vectors) next to its baseline:
//   sum   - one pass that sums the same data per channel, the loop a user
//           writes (the least any O(N) method that reads the data can take)
//   adev  - overlapping_allan_deviation() over the 6 channels, octave taus
//           (m = 1 .. 2^20, 21 cluster sizes)
// adev reports the counter ratio_to_sum = its time per iteration / the sum's
// (timed in the same process just before, best of 5), both as thread CPU time
// so that a loaded machine's preemption does not enter; the goal is <= 10.
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <vector>

#include "imucal/allan.hpp"
#include "imucal/sim_noise.hpp"
#include "imucal/types.hpp"

using namespace imucal;

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

constexpr std::size_t kSamples = 3600000;

struct Data {
  std::vector<Vec3> gyro, accel;
};

const Data& data() {
  static const Data d = [] {
    Data x;
    x.gyro.resize(kSamples);
    x.accel.resize(kSamples);
    for (int k = 0; k < 6; ++k) {
      RateNoiseParams p;
      p.bias = k < 3 ? 0.01 * k : (k == 5 ? 9.81 : 0.05);
      p.white_density = k < 3 ? 1e-4 : 2e-3;
      p.rate_random_walk = k < 3 ? 1e-5 : 1e-4;
      const std::vector<double> y = *simulate_rate_noise(p, kSamples, 1e-3, 100 + k);
      std::vector<Vec3>& v = k < 3 ? x.gyro : x.accel;
      for (std::size_t i = 0; i < kSamples; ++i) v[i](k % 3) = y[i];
    }
    return x;
  }();
  return d;
}

// The baseline: sums of the 6 channels in one pass.
double sum_pass(const Data& d, double out[6]) {
  double s[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < kSamples; ++i) {
    s[0] += d.gyro[i].x();
    s[1] += d.gyro[i].y();
    s[2] += d.gyro[i].z();
    s[3] += d.accel[i].x();
    s[4] += d.accel[i].y();
    s[5] += d.accel[i].z();
  }
  for (int k = 0; k < 6; ++k) out[k] = s[k];
  return s[0];
}

std::vector<AllanChannel> channels(const Data& d) {
  return {{"gx", d.gyro[0].data() + 0, 3},  {"gy", d.gyro[0].data() + 1, 3},
          {"gz", d.gyro[0].data() + 2, 3},  {"ax", d.accel[0].data() + 0, 3},
          {"ay", d.accel[0].data() + 1, 3}, {"az", d.accel[0].data() + 2, 3}};
}

void BM_sum(benchmark::State& state) {
  const Data& d = data();
  double out[6];
  for (auto _ : state) {
    benchmark::DoNotOptimize(sum_pass(d, out));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kSamples * 6));
}

void BM_adev(benchmark::State& state) {
  const Data& d = data();
  const std::vector<AllanChannel> ch = channels(d);
  // the baseline's time per pass (best of 5), measured here so the ratio is in one process
  double out[6];
  double base_s = 1e300;
  for (int r = 0; r < 5; ++r) {
    const double t0 = thread_cpu_s();
    benchmark::DoNotOptimize(sum_pass(d, out));
    base_s = std::min(base_s, thread_cpu_s() - t0);
  }
  double total_s = 0.0;
  std::size_t points = 0;
  for (auto _ : state) {
    const double t0 = thread_cpu_s();
    auto a = overlapping_allan_deviation(ch, kSamples, 1e-3);
    total_s += thread_cpu_s() - t0;
    if (!a.ok()) {
      state.SkipWithError(a.error().message.c_str());
      return;
    }
    points = a->curves[0].size();
    benchmark::DoNotOptimize(a->curves[0].back().adev);
  }
  state.counters["taus"] = static_cast<double>(points);
  state.counters["sum_ms"] = base_s * 1e3;
  state.counters["ratio_to_sum"] = total_s / static_cast<double>(state.iterations()) / base_s;
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kSamples * 6));
}

}  // namespace

BENCHMARK(BM_sum)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_adev)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
