// Benchmarks of PoseMonitor::push per sample, next to a baseline in the same run:
//  - Baseline_RunningSum: a plain ring buffer of accelerometer + gyroscope
//    with running sums (add new, subtract old) and the variance threshold
//    test: the least work a sliding-window still detector can do per sample
//  - PoseMonitor_Push (fixed rate and from timestamps, with and without a
//    calibration, without the gyroscope, from Sample structs): the full
//    window update (calibration, spike and saturation tests, drift-free sums,
//    still run) per sample
//  - PoseMonitor_PushAndCorrection: push plus the derived geometry a live
//    display would ask for on every sample (angle, correction, axis angles)
// Data: a simulated sensor (MPU-6050-like noise) in 40 random poses, 5 s
// still and 1 s moving each, 100 Hz: 23,900 samples per iteration.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <vector>

#include "imucal/pose_monitor.hpp"
#include "imucal/sim.hpp"

using namespace imucal;

namespace {

struct Data {
  std::vector<double> t;
  std::vector<Vec3> accel;
  std::vector<Vec3> gyro;
  std::vector<Sample> samples;
};

const Data& data() {
  static const Data d = [] {
    SimSensor s;
    s.accel_noise_density = 400e-6;
    s.gyro_noise_density = 0.005;
    s.accel.b = Vec3(0.03, -0.02, 0.05);
    s.gyro.b = Vec3(0.8, -0.5, 0.3);
    auto r = simulate(s, random_poses(40, 5, 5.0, 1.0));
    if (!r.ok()) std::abort();
    Data out;
    const Recording& rec = r->recording;
    out.t = rec.t_s;
    out.accel = rec.accel;
    out.gyro = rec.gyro;
    for (std::size_t i = 0; i < rec.size(); ++i) out.samples.push_back(rec.sample(i));
    return out;
  }();
  return d;
}

constexpr double kWindow_s = 1.0;
constexpr double kRate_hz = 100.0;

void BM_Baseline_RunningSum(benchmark::State& st) {
  const Data& d = data();
  const std::size_t w = static_cast<std::size_t>(kWindow_s * kRate_hz);
  const double thr_a = StillThresholds::kDefaultAccelVariance_g2;
  const double thr_g = StillThresholds::kDefaultGyroVariance_dps2;
  std::vector<double> ring(6 * w);
  std::size_t still = 0;
  for (auto _ : st) {
    double s1[6] = {}, s2[6] = {};
    std::size_t n = 0, head = 0;
    for (std::size_t i = 0; i < d.accel.size(); ++i) {
      const double x[6] = {d.accel[i].x(), d.accel[i].y(), d.accel[i].z(),
                           d.gyro[i].x(),  d.gyro[i].y(),  d.gyro[i].z()};
      double* slot = &ring[6 * head];
      if (n == w) {
        for (int c = 0; c < 6; ++c) {
          s1[c] -= slot[c];
          s2[c] -= slot[c] * slot[c];
        }
      } else {
        ++n;
      }
      for (int c = 0; c < 6; ++c) {
        slot[c] = x[c];
        s1[c] += x[c];
        s2[c] += x[c] * x[c];
      }
      head = head + 1 == w ? 0 : head + 1;
      const double inv_n = 1.0 / static_cast<double>(n);
      const double inv_nm1 = n > 1 ? 1.0 / static_cast<double>(n - 1) : 0.0;
      double va = 0.0, vg = 0.0;
      for (int c = 0; c < 3; ++c) va += (s2[c] - s1[c] * s1[c] * inv_n) * inv_nm1;
      for (int c = 3; c < 6; ++c) vg += (s2[c] - s1[c] * s1[c] * inv_n) * inv_nm1;
      still += (n == w && va <= thr_a && vg <= thr_g) ? 1 : 0;
    }
    benchmark::DoNotOptimize(still);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(d.accel.size()));
}

PoseMonitor make_monitor(bool fixed_rate, bool calibrated) {
  PoseMonitorOptions o;
  o.window_s = kWindow_s;
  o.sample_rate_hz = fixed_rate ? kRate_hz : 0.0;
  o.accel_full_scale = 2.0;
  o.gyro_full_scale = 250.0;
  if (calibrated) {
    TriadCalibration c;
    c.S << 1.01, 0.002, -0.003, 0.001, 0.99, 0.004, -0.002, 0.003, 1.02;
    c.b = Vec3(0.03, -0.02, 0.05);
    o.accel_calibration = c;
    o.gyro_calibration = TriadCalibration{Mat3::Identity(), Vec3(0.8, -0.5, 0.3)};
  }
  auto m = PoseMonitor::create(o);
  if (!m.ok()) std::abort();
  return std::move(m).value();
}

void run_push(benchmark::State& st, bool fixed_rate, bool calibrated) {
  const Data& d = data();
  PoseMonitor m = make_monitor(fixed_rate, calibrated);
  std::size_t still = 0;
  for (auto _ : st) {
    m.reset();
    for (std::size_t i = 0; i < d.accel.size(); ++i) {
      const PoseFeedback fb = m.push(d.t[i], d.accel[i], d.gyro[i]);
      still += fb.still ? 1 : 0;
    }
    benchmark::DoNotOptimize(still);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(d.accel.size()));
}

void BM_PoseMonitor_Push_FixedRate(benchmark::State& st) { run_push(st, true, false); }
void BM_PoseMonitor_Push_Timestamps(benchmark::State& st) { run_push(st, false, false); }
void BM_PoseMonitor_Push_Calibrated(benchmark::State& st) { run_push(st, true, true); }

// The same samples without their gyroscope: the accelerometer-only path.
void BM_PoseMonitor_Push_AccelOnly(benchmark::State& st) {
  const Data& d = data();
  PoseMonitor m = make_monitor(true, false);
  std::size_t still = 0;
  for (auto _ : st) {
    m.reset();
    for (std::size_t i = 0; i < d.accel.size(); ++i)
      still += m.push(d.t[i], d.accel[i]).still ? 1 : 0;
    benchmark::DoNotOptimize(still);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(d.accel.size()));
}

void BM_PoseMonitor_Push_Sample(benchmark::State& st) {
  const Data& d = data();
  PoseMonitor m = make_monitor(true, false);
  std::size_t still = 0;
  for (auto _ : st) {
    m.reset();
    for (const Sample& s : d.samples) still += m.push(s).still ? 1 : 0;
    benchmark::DoNotOptimize(still);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(d.samples.size()));
}

void BM_PoseMonitor_PushAndCorrection(benchmark::State& st) {
  const Data& d = data();
  PoseMonitor m = make_monitor(true, false);
  double acc = 0.0;
  for (auto _ : st) {
    m.reset();
    for (std::size_t i = 0; i < d.accel.size(); ++i) {
      const PoseFeedback fb = m.push(d.t[i], d.accel[i], d.gyro[i]);
      const PoseCorrection c = fb.correction();
      acc += c.angle_rad + fb.axis_to_vertical_rad().sum() + (fb.within_tolerance() ? 1.0 : 0.0);
    }
    benchmark::DoNotOptimize(acc);
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(d.accel.size()));
}

}  // namespace

BENCHMARK(BM_Baseline_RunningSum);
BENCHMARK(BM_PoseMonitor_Push_FixedRate);
BENCHMARK(BM_PoseMonitor_Push_Timestamps);
BENCHMARK(BM_PoseMonitor_Push_Calibrated);
BENCHMARK(BM_PoseMonitor_Push_AccelOnly);
BENCHMARK(BM_PoseMonitor_Push_Sample);
BENCHMARK(BM_PoseMonitor_PushAndCorrection);

BENCHMARK_MAIN();
