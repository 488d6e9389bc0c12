// Multi-position accelerometer calibration, each figure next to its baseline:
//  (a) Monte Carlo of a simulated MPU-6050 (noise 400 ug/sqrt(Hz) at 100 Hz,
//      bias up to 50 mg, scale error up to 3 %, non-orthogonality up to 2 deg,
//      12-18 random well-spread poses of 3 s): RMS error of bias (mg), scale
//      (ppm) and non-orthogonality (deg) over the trials next to the RMS of
//      sqrt(CRB) — the baseline no unbiased estimator can beat. Goal: ratio
//      <= 1.2. Runs with the efficient and the uniform (imu_tk) weighting on
//      the true still segments, and through detect_still() on the recording.
//      The table goes to stdout and into the counters.
//  (b) Time of detect_still() alone (the baseline) vs detect_still() +
//      multi-position calibration on a 500 s, 100 Hz, 100-pose recording
//      (goal < 50 ms), with the ratio as a counter; and the fit alone.
//
// IMUCAL_MC_TRIALS (environment) sets the number of Monte Carlo trials (default 500).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "imucal/multi_position.hpp"
#include "imucal/sim.hpp"
#include "imucal/statistics.hpp"
#include "imucal/still.hpp"

using namespace imucal;

namespace {

constexpr double kLsbPerG = 16384.0;      // MPU-6050 accelerometer at +-2 g
constexpr double kGyroLsbPerDps = 131.0;  // MPU-6050 gyroscope at +-250 deg/s

int mc_trials() {
  if (const char* e = std::getenv("IMUCAL_MC_TRIALS"); e && *e) {
    const int n = std::atoi(e);
    if (n > 0) return n;
  }
  return 500;
}

/// An MPU-6050-like sensor with random errors (uniform within the budget)
/// and a random output rotation.
SimSensor mpu6050(std::mt19937_64& rng) {
  Mpu6050Population p;
  p.random_output_rotation = true;
  p.with_gyro = true;
  p.gyro_lsb_per_dps = kGyroLsbPerDps;
  return random_mpu6050(rng, p);
}

enum class Source { true_segments, detect_still };

struct McGroup {
  double err2 = 0.0;       // sum of squared errors
  double crb2 = 0.0;       // sum of CRB variances
  double reported2 = 0.0;  // sum of reported variances
  int n = 0;
  double rms() const { return std::sqrt(err2 / n); }
  double crb() const { return std::sqrt(crb2 / n); }
  double reported() const { return std::sqrt(reported2 / n); }
  double ratio() const { return std::sqrt(err2 / crb2); }
  void add(const Vec3& e, const Vec3& c, const Vec3& r) {
    err2 += e.squaredNorm();
    crb2 += c.squaredNorm();
    reported2 += r.squaredNorm();
    n += 3;
  }
};

struct McResult {
  McGroup bias, scale, nonortho;
  int trials = 0, failures = 0;
  double mean_poses = 0.0;
};

McResult monte_carlo(int trials, MultiPositionWeighting weighting, Source source) {
  McResult mc;
  for (int t = 0; t < trials; ++t) {
    const std::uint64_t seed = 5000 + static_cast<std::uint64_t>(t);
    std::mt19937_64 rng(seed);
    const SimSensor sensor = mpu6050(rng);
    const std::size_t n_poses = 12 + static_cast<std::size_t>(t % 7);
    SimOptions so;
    so.rate_hz = 100.0;
    so.seed = seed;
    so.with_gyro = source == Source::detect_still;
    auto sim = simulate(sensor, random_poses(n_poses, seed, 3.0, 2.0), so);
    if (!sim) std::abort();
    const double sample_sigma = sensor.accel_noise_density * std::sqrt(so.rate_hz);

    std::vector<BlockStats> stats;
    std::vector<Vec3> expected;
    std::vector<std::size_t> counts;
    if (source == Source::true_segments) {
      for (const auto& iv : sim->still) {
        stats.push_back(*block_stats(sim->recording.accel, iv.begin, iv.end));
        expected.push_back(iv.accel_raw_expected);
        counts.push_back(iv.end - iv.begin);
      }
    } else {
      auto det = detect_still(sim->recording);
      if (!det) {
        ++mc.failures;
        continue;
      }
      bool matched = true;
      for (const auto& d : det->intervals) {
        const std::size_t mid = (d.begin + d.end) / 2;
        const SimInterval* hit = nullptr;
        for (const auto& iv : sim->still)
          if (iv.begin <= d.begin && d.end <= iv.end && iv.begin <= mid) hit = &iv;
        if (!hit) {
          matched = false;
          break;
        }
        stats.push_back(*block_stats(sim->recording.accel, d.begin, d.end));
        expected.push_back(hit->accel_raw_expected);
        counts.push_back(d.end - d.begin);
      }
      if (!matched) {
        ++mc.failures;
        continue;
      }
    }
    MultiPositionOptions o;
    o.input_gravity = kLsbPerG;
    o.weighting = weighting;
    auto r = calibrate_multi_position(stats, o);
    auto crb = crb_multi_position(sensor.accel, expected, sample_sigma, counts, 1.0);
    if (!r || !crb) {
      ++mc.failures;
      continue;
    }
    const MultiPositionVector th = *multi_position_parameters(sensor.accel);
    const Mat3 S_true = from_imu_tk(*to_imu_tk(sensor.accel)).S;
    const Vec3 eb = 1e3 * S_true * (r->parameters.head<3>() - th.head<3>());  // mg
    const Vec3 ek =
        1e6 * (r->parameters.segment<3>(3) - th.segment<3>(3)).cwiseQuotient(th.segment<3>(3));
    const Vec3 ea = r->nonorthogonality_deg - sensor_axis_nonorthogonality_deg(sensor.accel.S);
    mc.bias.add(eb, 1e3 * crb->bias_sigma_calibrated, 1e3 * r->uncertainty.bias_sigma_calibrated);
    mc.scale.add(ek, crb->scale_sigma_ppm, r->uncertainty.scale_sigma_ppm);
    mc.nonortho.add(ea, crb->nonorthogonality_sigma_deg, r->uncertainty.nonorthogonality_sigma_deg);
    mc.mean_poses += static_cast<double>(stats.size());
    ++mc.trials;
  }
  if (mc.trials > 0) mc.mean_poses /= mc.trials;
  return mc;
}

void report(benchmark::State& st, const McResult& mc, const char* title) {
  std::printf("\n%s: %d trials (%d failed), %.1f poses of 3 s on average\n", title, mc.trials,
              mc.failures, mc.mean_poses);
  std::printf("  %-26s %12s %12s %8s %14s\n", "parameter group", "RMS error", "RMS sqrt(CRB)",
              "ratio", "RMS reported");
  auto row = [](const char* name, const McGroup& g) {
    std::printf("  %-26s %12.4g %12.4g %8.3f %14.4g\n", name, g.rms(), g.crb(), g.ratio(),
                g.reported());
  };
  row("bias (mg)", mc.bias);
  row("scale (ppm)", mc.scale);
  row("non-orthogonality (deg)", mc.nonortho);
  std::fflush(stdout);
  st.counters["trials"] = mc.trials;
  st.counters["bias_rms_mg"] = mc.bias.rms();
  st.counters["bias_crb_mg"] = mc.bias.crb();
  st.counters["bias_ratio"] = mc.bias.ratio();
  st.counters["scale_rms_ppm"] = mc.scale.rms();
  st.counters["scale_crb_ppm"] = mc.scale.crb();
  st.counters["scale_ratio"] = mc.scale.ratio();
  st.counters["nonortho_rms_deg"] = mc.nonortho.rms();
  st.counters["nonortho_crb_deg"] = mc.nonortho.crb();
  st.counters["nonortho_ratio"] = mc.nonortho.ratio();
  const double worst = std::max({mc.bias.ratio(), mc.scale.ratio(), mc.nonortho.ratio()});
  st.counters["worst_ratio"] = worst;
  if (!(worst <= 1.2)) std::printf("  GOAL MISSED: worst ratio %.3f > 1.2\n", worst);
}

void BM_MonteCarlo_Efficient(benchmark::State& st) {
  McResult mc;
  for (auto _ : st)
    mc = monte_carlo(mc_trials(), MultiPositionWeighting::efficient, Source::true_segments);
  report(st, mc, "Monte Carlo, efficient weights, true still segments");
}

void BM_MonteCarlo_Uniform(benchmark::State& st) {
  McResult mc;
  for (auto _ : st)
    mc = monte_carlo(mc_trials(), MultiPositionWeighting::uniform, Source::true_segments);
  report(st, mc, "Monte Carlo, uniform weights (imu_tk cost), true still segments");
}

void BM_MonteCarlo_DetectStill(benchmark::State& st) {
  McResult mc;
  for (auto _ : st)
    mc = monte_carlo(mc_trials(), MultiPositionWeighting::efficient, Source::detect_still);
  report(st, mc, "Monte Carlo, efficient weights, intervals from detect_still()");
}

/// 100 poses of 3 s still + 2 s moves at 100 Hz: 498 s, 49 800 samples.
const SimResult& long_session() {
  static const SimResult sim = [] {
    std::mt19937_64 rng(77);
    const SimSensor sensor = mpu6050(rng);
    SimOptions so;
    so.rate_hz = 100.0;
    so.seed = 77;
    auto r = simulate(sensor, random_poses(100, 77, 3.0, 2.0), so);
    if (!r) std::abort();
    return *r;
  }();
  return sim;
}

void BM_Baseline_DetectStill_500s(benchmark::State& st) {
  const SimResult& sim = long_session();
  for (auto _ : st) {
    auto d = detect_still(sim.recording);
    if (!d) st.SkipWithError(d.error().message.c_str());
    benchmark::DoNotOptimize(d);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(sim.recording.size()));
}

void BM_DetectStillPlusMultiPosition_500s(benchmark::State& st) {
  using clock = std::chrono::steady_clock;
  const SimResult& sim = long_session();
  MultiPositionOptions o;
  o.input_gravity = kLsbPerG;
  // The ratio uses the best of each, with detection alone (the baseline)
  // timed between the iterations (outside the benchmark's clock), so both
  // see the same machine load.
  double t_det = 1e30, t_all = 1e30;
  std::size_t poses = 0;
  int iterations = 0;
  for (auto _ : st) {
    const auto t0 = clock::now();
    auto r = calibrate_multi_position(sim.recording, o);
    t_all = std::min(t_all, std::chrono::duration<double>(clock::now() - t0).count());
    if (!r) {
      st.SkipWithError(r.error().message.c_str());
      break;
    }
    poses = r->fit.pose_count;
    iterations = r->fit.iterations;
    benchmark::DoNotOptimize(r);
    st.PauseTiming();
    const auto t1 = clock::now();
    auto d = detect_still(sim.recording);
    t_det = std::min(t_det, std::chrono::duration<double>(clock::now() - t1).count());
    benchmark::DoNotOptimize(d);
    st.ResumeTiming();
  }
  st.counters["poses"] = static_cast<double>(poses);
  st.counters["lm_iterations"] = iterations;
  st.counters["best_detect_ms"] = 1e3 * t_det;
  st.counters["best_total_ms"] = 1e3 * t_all;
  st.counters["ratio_to_detection"] = t_all / t_det;
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(sim.recording.size()));
}

void BM_MultiPositionFitOnly_100Poses(benchmark::State& st) {
  const SimResult& sim = long_session();
  auto det = detect_still(sim.recording);
  if (!det) std::abort();
  std::vector<BlockStats> stats;
  for (const auto& d : det->intervals)
    stats.push_back(*block_stats(sim.recording.accel, d.begin, d.end));
  MultiPositionOptions o;
  o.input_gravity = kLsbPerG;
  for (auto _ : st) {
    auto r = calibrate_multi_position(stats, o);
    if (!r) st.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
  st.counters["poses"] = static_cast<double>(stats.size());
}

}  // namespace

BENCHMARK(BM_MonteCarlo_Efficient)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MonteCarlo_Uniform)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MonteCarlo_DetectStill)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Baseline_DetectStill_500s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectStillPlusMultiPosition_500s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MultiPositionFitOnly_100Poses)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
