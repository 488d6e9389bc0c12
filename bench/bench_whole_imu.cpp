// Whole-IMU calibration time: still detection + multi-position accelerometer
// + gyroscope, the library sequence `imucal calibrate --method multi-position`
// runs on a recording with a gyroscope (calibrate_imu_multi_position():
// calibrate_multi_position(recording) = detect_still() + the fit on the still
// means, then calibrate_gyro_multi_position() with the accelerometer's
// covariance), with the CLI's defaults (accelerometer out in g, gyroscope in
// rad/s).
//
// The recording has the shape of the best-known open-source tool's sample
// data (imu_tk): raw unsigned counts (zero 32768, 414 counts per m/s^2,
// 4770 counts per rad/s), 100 Hz, a 50 s still start, then 40 poses, each
// reached by a 5.3 s hand rotation and held 6.25 s: 512 s, 51 200 samples,
// 41 still intervals, 40 rotations. It is simulated once (fixed seeds),
// outside the timed loops.
//
// Benchmarks (all in this binary, so they see the same build and machine):
//  - BM_WholeImu_Total: the whole sequence (goal <= 40 ms on the lead's
//    machine; the reference tool takes 0.76 s on its data). Its counters hold
//    the best total and the best detection alone, timed between iterations
//    (outside the benchmark's clock), and their ratio.
//  - BM_WholeImu_StillDetection: detect_still() alone (the baseline).
//  - BM_WholeImu_AccelFit: calibrate_multi_position() on the still means alone.
//  - BM_WholeImu_GyroFit: calibrate_gyro_multi_position() alone.
// Every benchmark checks its result against the simulated truth (detected
// intervals inside the true still segments; every accelerometer and gyroscope
// parameter within kSigmas of its stated 1-sigma uncertainty) and stops with
// SkipWithError otherwise, so a broken fit is never timed as a fast one.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "imucal/gyro_multi_position.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/sim.hpp"
#include "imucal/sim_gyro.hpp"
#include "imucal/still.hpp"

using namespace imucal;

namespace {

/// A parameter further than this many stated sigmas from the truth fails the run.
constexpr double kSigmas = 4.0;

constexpr double kCountsPerMps2 = 414.0;
constexpr double kCountsPerRadS = 4770.0;
constexpr std::size_t kPoses = 41;  // the still start + 40 poses

struct Session {
  SimSensor sensor;
  SimResult sim;
  MultiPositionOptions accel_options;     // the CLI's: output in g
  GyroMultiPositionOptions gyro_options;  // the CLI's: output in rad/s
};

const Session& session() {
  static const Session s = [] {
    Session out;
    std::mt19937_64 rng(512);
    out.sensor = unsigned_counts_sensor(rng, kCountsPerMps2 * kStandardGravity_mps2,
                                        kUnsignedZeroCounts, kCountsPerRadS * kRadPerDeg);
    GyroPopulation gp;
    gp.counts_per_dps = kCountsPerRadS * kRadPerDeg;
    gp.zero_counts = kUnsignedZeroCounts;
    apply_gyro_errors(rng, out.sensor, gp);
    SimOptions so;
    so.rate_hz = 100.0;
    so.seed = 512;
    auto sim = simulate(out.sensor, hand_held_poses(kPoses, 512, 50.0, 6.25, 5.3), so);
    if (!sim) {
      std::fprintf(stderr, "bench_whole_imu: simulate: %s\n", sim.error().message.c_str());
      std::abort();
    }
    out.sim = std::move(*sim);
    out.gyro_options.output_per_rad_s = 1.0;
    return out;
  }();
  return s;
}

/// Empty when every detected interval lies inside a true still segment and
/// every segment is found; else what is wrong.
std::string check_detection(const StillDetection& d, const SimResult& sim) {
  if (d.intervals.size() != sim.still.size())
    return "still detection found " + std::to_string(d.intervals.size()) +
           " intervals, the simulation has " + std::to_string(sim.still.size());
  for (std::size_t i = 0; i < d.intervals.size(); ++i) {
    const SimInterval& t = sim.still[i];
    if (d.intervals[i].begin < t.begin || d.intervals[i].end > t.end)
      return "still interval " + std::to_string(i) + " [" + std::to_string(d.intervals[i].begin) +
             ", " + std::to_string(d.intervals[i].end) + ") leaves the true segment [" +
             std::to_string(t.begin) + ", " + std::to_string(t.end) + ")";
  }
  return {};
}

std::string off(const char* what, int j, double err, double sigma) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s %d is off by %.3g, %.1f times its stated 1-sigma %.3g", what,
                j, err, err / sigma, sigma);
  return buf;
}

/// Empty when the accelerometer fit agrees with the truth within kSigmas.
std::string check_accel(const MultiPositionResult& r, const SimSensor& s) {
  auto th = multi_position_parameters(s.accel);
  if (!th) return "truth: " + th.error().message;
  const char* names[3] = {"bias (raw)", "scale k", "non-orthogonality t"};
  for (int j = 0; j < 9; ++j) {
    const double err = std::abs(r.parameters(j) - (*th)(j));
    const double sigma = r.uncertainty.std_dev(j);
    if (!(sigma > 0.0) || !(err <= kSigmas * sigma))
      return std::string("accelerometer ") + off(names[j / 3], j % 3, err, sigma);
  }
  return {};
}

/// Empty when the gyroscope fit agrees with the truth within kSigmas.
std::string check_gyro(const GyroMultiPositionResult& g, const SimSensor& s,
                       double output_per_rad_s) {
  Mat3 Q;
  if (!to_imu_tk(s.accel, &Q)) return "truth: singular accelerometer";
  // The true gyro in the accelerometer calibration's (triangular) frame, in
  // output units per raw unit (the simulated S is deg/s per raw unit).
  const Mat3 truth = Q.transpose() * s.gyro.S * (kRadPerDeg * output_per_rad_s);
  const GyroAxisErrors e = gyro_axis_errors(g.calibration.S, truth);
  const auto& u = g.uncertainty;
  for (int j = 0; j < 3; ++j) {
    const double es = std::abs(e.scale(j)), ss = u.scale_sigma_ppm(j) * 1e-6;
    if (!(ss > 0.0) || !(es <= kSigmas * ss)) return "gyroscope " + off("scale", j, es, ss);
    const double ea = e.axis_rad(j) / kRadPerDeg, sa = u.axis_sigma_deg(j);
    if (!(sa > 0.0) || !(ea <= kSigmas * sa))
      return "gyroscope " + off("axis direction (deg)", j, ea, sa);
    const double eb = std::abs(g.calibration.b(j) - s.gyro.b(j)), sb = u.bias_sigma(j);
    if (!(sb > 0.0) || !(eb <= kSigmas * sb)) return "gyroscope " + off("bias (raw)", j, eb, sb);
  }
  return {};
}

/// The still means as calibrate_multi_position(recording) builds them.
std::vector<BlockStats> still_means(const StillDetection& d) {
  std::vector<BlockStats> poses(d.intervals.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const StillInterval& iv = d.intervals[i];
    BlockStats& p = poses[i];
    p.count = iv.end - iv.begin;
    p.mean = iv.accel_mean;
    p.std = iv.accel_std;
    p.u_a = p.std / std::sqrt(static_cast<double>(p.count));
    p.min = p.max = p.mean;
  }
  return poses;
}

bool skip_if(benchmark::State& st, const std::string& why) {
  if (why.empty()) return false;
  st.SkipWithError(why.c_str());
  return true;
}

void BM_WholeImu_Total(benchmark::State& st) {
  using clock = std::chrono::steady_clock;
  const Session& s = session();
  double t_all = 1e30, t_det = 1e30;
  std::optional<ImuMultiPositionResult> last;
  for (auto _ : st) {
    const auto t0 = clock::now();
    auto r = calibrate_imu_multi_position(s.sim.recording, s.accel_options, s.gyro_options);
    t_all = std::min(t_all, std::chrono::duration<double>(clock::now() - t0).count());
    if (!r) {
      st.SkipWithError(r.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(r->gyro.calibration.S);
    st.PauseTiming();
    last = std::move(*r);
    const auto t1 = clock::now();
    auto d = detect_still(s.sim.recording);
    t_det = std::min(t_det, std::chrono::duration<double>(clock::now() - t1).count());
    benchmark::DoNotOptimize(d);
    st.ResumeTiming();
  }
  if (!last) return;
  if (skip_if(st, check_detection(last->detection, s.sim)) ||
      skip_if(st, check_accel(last->accel, s.sensor)) ||
      skip_if(st, check_gyro(last->gyro, s.sensor, s.gyro_options.output_per_rad_s)))
    return;
  st.counters["samples"] = static_cast<double>(s.sim.recording.size());
  st.counters["poses"] = static_cast<double>(last->accel.pose_count);
  st.counters["rotations"] = static_cast<double>(last->gyro.transitions_used);
  st.counters["accel_lm_iter"] = last->accel.iterations;
  st.counters["gyro_lm_iter"] = last->gyro.iterations;
  st.counters["gyro_evals"] = last->gyro.function_evaluations;
  st.counters["best_total_ms"] = 1e3 * t_all;
  st.counters["best_detect_ms"] = 1e3 * t_det;
  st.counters["ratio_to_detection"] = t_all / t_det;
}

void BM_WholeImu_StillDetection(benchmark::State& st) {
  const Session& s = session();
  std::optional<StillDetection> last;
  for (auto _ : st) {
    auto d = detect_still(s.sim.recording);
    if (!d) {
      st.SkipWithError(d.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(d->intervals.data());
    st.PauseTiming();
    last = std::move(*d);
    st.ResumeTiming();
  }
  if (last && skip_if(st, check_detection(*last, s.sim))) return;
  st.counters["intervals"] = last ? static_cast<double>(last->intervals.size()) : 0.0;
}

void BM_WholeImu_AccelFit(benchmark::State& st) {
  const Session& s = session();
  auto d = detect_still(s.sim.recording);
  if (!d) {
    st.SkipWithError(d.error().message.c_str());
    return;
  }
  const std::vector<BlockStats> poses = still_means(*d);
  std::optional<MultiPositionResult> last;
  for (auto _ : st) {
    auto r = calibrate_multi_position(poses, s.accel_options);
    if (!r) {
      st.SkipWithError(r.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(r->parameters);
    st.PauseTiming();
    last = std::move(*r);
    st.ResumeTiming();
  }
  if (!last || skip_if(st, check_accel(*last, s.sensor))) return;
  st.counters["poses"] = static_cast<double>(poses.size());
  st.counters["lm_iter"] = last->iterations;
}

void BM_WholeImu_GyroFit(benchmark::State& st) {
  const Session& s = session();
  auto a = calibrate_multi_position(s.sim.recording, s.accel_options);
  if (!a) {
    st.SkipWithError(a.error().message.c_str());
    return;
  }
  GyroMultiPositionOptions go = s.gyro_options;
  go.accel_covariance = a->fit.uncertainty.covariance;  // as calibrate_imu_multi_position()
  std::optional<GyroMultiPositionResult> last;
  for (auto _ : st) {
    auto g = calibrate_gyro_multi_position(s.sim.recording, a->fit.calibration,
                                           a->detection.intervals, go);
    if (!g) {
      st.SkipWithError(g.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(g->parameters);
    st.PauseTiming();
    last = std::move(*g);
    st.ResumeTiming();
  }
  if (!last || skip_if(st, check_gyro(*last, s.sensor, go.output_per_rad_s))) return;
  st.counters["rotations"] = static_cast<double>(last->transitions_used);
  st.counters["lm_iter"] = last->iterations;
  st.counters["evals"] = last->function_evaluations;
}

}  // namespace

BENCHMARK(BM_WholeImu_Total)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WholeImu_StillDetection)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WholeImu_AccelFit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WholeImu_GyroFit)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
