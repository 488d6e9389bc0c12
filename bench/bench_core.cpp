// Benchmarks of the foundation pieces, each next to a baseline in the same run:
//  - TriadCalibration::apply over a block vs a hand-written scalar loop of S (x - b)
//  - RunningStats (Welford) vs a plain sum of the same samples (the memory-bound floor)
//  - still detection + Gram-Schmidt procedure on a simulated table session vs reading it once
#include <benchmark/benchmark.h>

#include <Eigen/LU>
#include <random>
#include <vector>

#include "imucal/imucal.hpp"

using namespace imucal;

namespace {

std::vector<Vec3> random_samples(std::size_t n) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> d(0.0, 1.0);
  std::vector<Vec3> v(n);
  for (auto& x : v) x = Vec3(d(rng), d(rng), 1.0 + d(rng));
  return v;
}

TriadCalibration some_cal() {
  TriadCalibration c;
  c.S << 1.01, 0.002, -0.003, 0.001, 0.99, 0.004, -0.002, 0.003, 1.02;
  c.b = Vec3(0.03, -0.02, 0.05);
  return c;
}

void BM_Baseline_ScalarLoop(benchmark::State& st) {
  const auto in = random_samples(static_cast<std::size_t>(st.range(0)));
  std::vector<Vec3> out(in.size());
  const TriadCalibration c = some_cal();
  double S[9], b[3];
  for (int i = 0; i < 3; ++i) {
    b[i] = c.b(i);
    for (int j = 0; j < 3; ++j) S[3 * i + j] = c.S(i, j);
  }
  for (auto _ : st) {
    for (std::size_t k = 0; k < in.size(); ++k) {
      const double x = in[k].x() - b[0], y = in[k].y() - b[1], z = in[k].z() - b[2];
      out[k] = Vec3(S[0] * x + S[1] * y + S[2] * z, S[3] * x + S[4] * y + S[5] * z,
                    S[6] * x + S[7] * y + S[8] * z);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
  st.SetBytesProcessed(st.iterations() * st.range(0) * static_cast<std::int64_t>(sizeof(Vec3)));
}

void BM_TriadApply(benchmark::State& st) {
  const auto in = random_samples(static_cast<std::size_t>(st.range(0)));
  std::vector<Vec3> out(in.size());
  const TriadCalibration c = some_cal();
  for (auto _ : st) {
    for (std::size_t k = 0; k < in.size(); ++k) out[k] = c.apply(in[k]);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
  st.SetBytesProcessed(st.iterations() * st.range(0) * static_cast<std::int64_t>(sizeof(Vec3)));
}

void BM_Baseline_PlainSum(benchmark::State& st) {
  const auto in = random_samples(static_cast<std::size_t>(st.range(0)));
  for (auto _ : st) {
    Vec3 s = Vec3::Zero();
    for (const auto& x : in) s += x;
    benchmark::DoNotOptimize(s);
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

void BM_RunningStats(benchmark::State& st) {
  const auto in = random_samples(static_cast<std::size_t>(st.range(0)));
  for (auto _ : st) {
    RunningStats rs;
    for (const auto& x : in) rs.push(x);
    benchmark::DoNotOptimize(rs);
  }
  st.SetItemsProcessed(st.iterations() * st.range(0));
}

SimResult table_session(double still_s) {
  SimSensor s;
  s.accel_noise_density = 400e-6;
  s.gyro_noise_density = 0.005;
  SimOptions o;
  o.rate_hz = 100;
  auto r = simulate(s, gram_schmidt_poses(still_s, 3.0), o);
  if (!r) std::abort();
  return *r;
}

void BM_Baseline_ReadOnce(benchmark::State& st) {
  const SimResult sim = table_session(static_cast<double>(st.range(0)));
  for (auto _ : st) {
    Vec3 s = Vec3::Zero();
    for (std::size_t i = 0; i < sim.recording.size(); ++i)
      s += sim.recording.accel[i] + sim.recording.gyro[i];
    benchmark::DoNotOptimize(s);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(sim.recording.size()));
}

void BM_StillDetection(benchmark::State& st) {
  const SimResult sim = table_session(static_cast<double>(st.range(0)));
  for (auto _ : st) {
    auto d = detect_still(sim.recording);
    benchmark::DoNotOptimize(d);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(sim.recording.size()));
}

void BM_TableProcedure(benchmark::State& st) {
  const SimResult sim = table_session(static_cast<double>(st.range(0)));
  for (auto _ : st) {
    auto r = run_table_procedure(sim.recording);
    if (!r) st.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(sim.recording.size()));
}

}  // namespace

BENCHMARK(BM_Baseline_ScalarLoop)->Arg(256)->Arg(4096)->Arg(1 << 20);
BENCHMARK(BM_TriadApply)->Arg(256)->Arg(4096)->Arg(1 << 20);
BENCHMARK(BM_Baseline_PlainSum)->Arg(4096)->Arg(1 << 20);
BENCHMARK(BM_RunningStats)->Arg(4096)->Arg(1 << 20);
BENCHMARK(BM_Baseline_ReadOnce)->Arg(10)->Arg(100);
BENCHMARK(BM_StillDetection)->Arg(10)->Arg(100);
BENCHMARK(BM_TableProcedure)->Arg(10)->Arg(100);

BENCHMARK_MAIN();
