// Accuracy of the joint accelerometer + gyroscope multi-position calibration
// (calibrate_imu_multi_position), measured: Monte Carlo over simulated
// MPU-6050 class IMUs (accelerometer as in bench_accuracy: 400 ug/sqrt(Hz),
// bias <= 50 mg, scale <= 3 %, non-orthogonality <= 2 deg; gyroscope:
// scale <= 3 %, each axis tilted by <= 2 deg, bias <= 2 deg/s,
// 0.005 deg/s/sqrt(Hz), 1-count quantisation), 100 Hz, for several designs:
//  - 12, 20 and 40 random well-spread poses held 3 s, 3 s rotations between;
//  - a hand-held session on raw unsigned counts (zero 32768, 414 counts per
//    m/s^2, 4770 counts per rad/s): 41 poses, 50 s still start, 6 s poses,
//    5.3 s rotations (hand_held_poses()).
// Each RMS error (gyro scale per axis, ppm; axis direction, degrees; bias in
// deg/s) is printed next to the square root of the mean Cramér–Rao bound of
// the trial's design (crb_gyro_multi_position: accelerometer and pose
// directions estimated from the same data), their ratio, the bound with the
// accelerometer known, and the stated 1-sigma RMS over the actual RMS, as
// Markdown. A second benchmark times one joint calibration of the 41-pose
// hand-held session.
//
// IMUCAL_MC_TRIALS (environment) sets the number of trials per design (default 200).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "imucal/gyro_multi_position.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/sim.hpp"
#include "imucal/sim_gyro.hpp"

using namespace imucal;

namespace {

int mc_trials() {
  if (const char* e = std::getenv("IMUCAL_MC_TRIALS"); e && *e) {
    const int n = std::atoi(e);
    if (n > 0) return n;
  }
  return 200;
}

struct Design {
  std::string name;
  std::size_t poses = 0;
  bool hand_held_unsigned = false;
};

struct Sums {
  double scale = 0, scale_crb = 0, scale_known = 0, scale_stated = 0;
  double axis = 0, axis_crb = 0, axis_known = 0, axis_stated = 0;
  double bias = 0, bias_crb = 0;
  int n = 0;
  int failures = 0;
  std::string first_failure;
};

/// One trial: a sensor, a recording, the fit and the bounds.
void trial(const Design& d, int t, Sums& s) {
  std::mt19937_64 rng(50000 + static_cast<std::uint64_t>(t));
  SimSensor sensor;
  std::vector<SimPose> poses;
  if (d.hand_held_unsigned) {
    const double counts_per_dps = 4770.0 * kRadPerDeg;
    sensor = unsigned_counts_sensor(rng, 414.0 * kStandardGravity_mps2, kUnsignedZeroCounts,
                                    counts_per_dps);
    GyroPopulation gp;
    gp.counts_per_dps = counts_per_dps;
    gp.zero_counts = kUnsignedZeroCounts;
    apply_gyro_errors(rng, sensor, gp);
    poses = hand_held_poses(41, 700 + static_cast<std::uint64_t>(t));
  } else {
    sensor = random_mpu6050(rng, {});
    apply_gyro_errors(rng, sensor, {});
    poses = random_poses(d.poses, 700 + static_cast<std::uint64_t>(t), 3.0, 3.0);
  }
  SimOptions so;
  so.seed = 90000 + static_cast<std::uint64_t>(t);
  auto sim = simulate(sensor, poses, so);
  GyroMultiPositionOptions go;
  go.output_per_rad_s = kDegPerRad;
  auto r = sim ? calibrate_imu_multi_position(sim->recording, {}, go)
               : Result<ImuMultiPositionResult>(sim.error());
  if (!r) {
    if (s.failures++ == 0) s.first_failure = r.error().message;
    return;
  }
  SimSensor s0 = sensor;
  s0.accel_noise_density = s0.gyro_noise_density = 0.0;
  s0.accel_lsb = s0.gyro_lsb = 0.0;
  auto sim0 = simulate(s0, poses, so);
  const double sa = sensor.accel_noise_density * std::sqrt(so.rate_hz);
  const double sg = sensor.gyro_noise_density * std::sqrt(so.rate_hz);
  GyroCrbOptions co;
  co.output_per_rad_s = kDegPerRad;
  auto crb = crb_gyro_multi_position(sim0->recording, r->detection.intervals, sensor.accel,
                                     sensor.gyro, sa, sg, co);
  co.accel_estimated = false;
  auto known = crb_gyro_multi_position(sim0->recording, r->detection.intervals, sensor.accel,
                                       sensor.gyro, sa, sg, co);
  if (!crb || !known) {
    if (s.failures++ == 0) s.first_failure = (!crb ? crb : known).error().message;
    return;
  }
  Mat3 Q;
  (void)to_imu_tk(sensor.accel, &Q);
  const Mat3 truth = Q.transpose() * sensor.gyro.S;
  const GyroAxisErrors e = gyro_axis_errors(r->gyro.calibration.S, truth);
  const Vec3 eb = truth * (r->gyro.calibration.b - sensor.gyro.b);
  const auto& u = r->gyro.uncertainty;
  for (int j = 0; j < 3; ++j) {
    s.scale += e.scale(j) * e.scale(j);
    s.scale_crb += std::pow(crb->scale_sigma_ppm(j) * 1e-6, 2);
    s.scale_known += std::pow(known->scale_sigma_ppm(j) * 1e-6, 2);
    s.scale_stated += std::pow(u.scale_sigma_ppm(j) * 1e-6, 2);
    s.axis += e.axis_rad(j) * e.axis_rad(j);
    s.axis_crb += std::pow(crb->axis_sigma_deg(j) * kRadPerDeg, 2);
    s.axis_known += std::pow(known->axis_sigma_deg(j) * kRadPerDeg, 2);
    s.axis_stated += std::pow(u.axis_sigma_deg(j) * kRadPerDeg, 2);
    s.bias += eb(j) * eb(j);
    s.bias_crb += std::pow(crb->bias_sigma_calibrated(j), 2);
    ++s.n;
  }
}

void BM_GyroAccuracy_MonteCarlo(benchmark::State& state) {
  const std::vector<Design> designs = {
      {"12 random poses × 3 s, 3 s rotations", 12, false},
      {"20 random poses × 3 s, 3 s rotations", 20, false},
      {"40 random poses × 3 s, 3 s rotations", 40, false},
      {"hand-held, raw unsigned counts (41 poses × 6 s, 5.3 s rotations)", 41, true},
  };
  const int trials = mc_trials();
  std::vector<Sums> sums(designs.size());
  for (auto _ : state) {
    for (std::size_t d = 0; d < designs.size(); ++d)
      for (int t = 0; t < trials; ++t) trial(designs[d], t, sums[d]);
  }
  std::printf(
      "\nGyroscope multi-position, %d trials per design (RMS error (sqrt CRB, ratio); "
      "sqrt CRB with the accelerometer known; stated 1-sigma RMS / actual RMS)\n\n",
      trials);
  std::printf(
      "| design | scale RMS ppm (√CRB, ratio) | axis RMS ° (√CRB, ratio) | bias RMS °/s "
      "(√CRB, ratio) | √CRB, accel. known: scale ppm / axis ° | stated / actual: scale / "
      "axis |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (std::size_t d = 0; d < designs.size(); ++d) {
    const Sums& s = sums[d];
    if (s.n == 0) {
      std::printf("| %s | all trials failed: %s |||||\n", designs[d].name.c_str(),
                  s.first_failure.c_str());
      continue;
    }
    const double n = s.n;
    std::printf(
        "| %s | %.0f (%.0f, %.2f) | %.4f (%.4f, %.2f) | %.5f (%.5f, %.2f) | %.0f / %.4f | "
        "%.2f / %.2f |\n",
        designs[d].name.c_str(), std::sqrt(s.scale / n) * 1e6, std::sqrt(s.scale_crb / n) * 1e6,
        std::sqrt(s.scale / s.scale_crb), std::sqrt(s.axis / n) * kDegPerRad,
        std::sqrt(s.axis_crb / n) * kDegPerRad, std::sqrt(s.axis / s.axis_crb),
        std::sqrt(s.bias / n), std::sqrt(s.bias_crb / n), std::sqrt(s.bias / s.bias_crb),
        std::sqrt(s.scale_known / n) * 1e6, std::sqrt(s.axis_known / n) * kDegPerRad,
        std::sqrt(s.scale_stated / s.scale), std::sqrt(s.axis_stated / s.axis));
    if (s.failures > 0)
      std::printf("|   %d trial(s) failed, the first: %s |||||\n", s.failures,
                  s.first_failure.c_str());
  }
  std::printf("\n");
}

void BM_GyroMultiPosition_HandHeldSession(benchmark::State& state) {
  std::mt19937_64 rng(5);
  SimSensor sensor = unsigned_counts_sensor(rng, 414.0 * kStandardGravity_mps2, kUnsignedZeroCounts,
                                            4770.0 * kRadPerDeg);
  GyroPopulation gp;
  gp.counts_per_dps = 4770.0 * kRadPerDeg;
  gp.zero_counts = kUnsignedZeroCounts;
  apply_gyro_errors(rng, sensor, gp);
  auto sim = simulate(sensor, hand_held_poses(), {});
  if (!sim) {
    state.SkipWithError(sim.error().message.c_str());
    return;
  }
  for (auto _ : state) {
    auto r = calibrate_imu_multi_position(sim->recording);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(r->gyro.calibration.S);
  }
  state.counters["samples"] = static_cast<double>(sim->recording.size());
}

}  // namespace

BENCHMARK(BM_GyroAccuracy_MonteCarlo)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GyroMultiPosition_HandHeldSession)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
