// Monte Carlo of the joint accelerometer + gyroscope multi-position
// calibration: the RMS error of the gyro scale and axis directions against
// the Cramér–Rao bound of each trial's design (crb_gyro_multi_position, the
// accelerometer estimated from the same poses), and the stated 1-sigma
// against the actual spread. 48 simulated MPU-6050 class IMUs (gyro scale
// +-3 %, misalignment +-2 deg, bias +-2 deg/s, 0.005 deg/s/sqrt(Hz)), 12 to
// 40 random poses of 3 s with 3 s rotations between them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "imucal/gyro_multi_position.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/sim.hpp"
#include "imucal/sim_gyro.hpp"

namespace imucal {
namespace {

TEST(GyroAccuracy, MonteCarloAgainstTheCramerRaoBound) {
#ifdef IMUCAL_TEST_SANITIZED
  GTEST_SKIP() << "sanitizer build: the Monte Carlo statistics are checked in the optimised build "
                  "(48 fits take about half an hour unoptimised under ASan); the fit's code paths "
                  "run here in the GyroMultiPosition tests";
#endif
  constexpr int kTrials = 48;
  double mse_scale = 0, crb_scale = 0, mse_axis = 0, crb_axis = 0, crb_known_scale = 0;
  double z2_scale = 0, z2_axis = 0;
  int n = 0;
  for (int t = 0; t < kTrials; ++t) {
    const std::size_t poses = 12 + static_cast<std::size_t>(t * 28 / (kTrials - 1));
    std::mt19937_64 rng(7000 + static_cast<std::uint64_t>(t));
    SimSensor s = random_mpu6050(rng, {});
    apply_gyro_errors(rng, s, {});
    SimOptions so;
    so.seed = 300 + static_cast<std::uint64_t>(t);
    const auto design = random_poses(poses, 900 + static_cast<std::uint64_t>(t), 3.0, 3.0);
    auto sim = simulate(s, design, so);
    ASSERT_TRUE(sim.ok()) << sim.error().message;
    GyroMultiPositionOptions go;
    go.output_per_rad_s = kDegPerRad;
    auto r = calibrate_imu_multi_position(sim->recording, {}, go);
    ASSERT_TRUE(r.ok()) << "trial " << t << ": " << r.error().message;
    ASSERT_EQ(r->gyro.transitions_used, poses - 1) << "trial " << t;

    // The bound at the truth: the same design without noise.
    SimSensor s0 = s;
    s0.accel_noise_density = s0.gyro_noise_density = 0.0;
    s0.accel_lsb = s0.gyro_lsb = 0.0;
    auto sim0 = simulate(s0, design, so);
    ASSERT_TRUE(sim0.ok());
    const double sigma_a = s.accel_noise_density * std::sqrt(so.rate_hz);
    const double sigma_g = s.gyro_noise_density * std::sqrt(so.rate_hz);
    GyroCrbOptions co;
    co.output_per_rad_s = kDegPerRad;
    auto crb = crb_gyro_multi_position(sim0->recording, r->detection.intervals, s.accel, s.gyro,
                                       sigma_a, sigma_g, co);
    ASSERT_TRUE(crb.ok()) << crb.error().message;
    co.accel_estimated = false;
    auto crb_known = crb_gyro_multi_position(sim0->recording, r->detection.intervals, s.accel,
                                             s.gyro, sigma_a, sigma_g, co);
    ASSERT_TRUE(crb_known.ok());

    Mat3 Q;
    ASSERT_TRUE(to_imu_tk(s.accel, &Q).ok());
    const GyroAxisErrors e = gyro_axis_errors(r->gyro.calibration.S, Q.transpose() * s.gyro.S);
    for (int j = 0; j < 3; ++j) {
      const double cs = crb->scale_sigma_ppm(j) * 1e-6;
      const double ca = crb->axis_sigma_deg(j) * kRadPerDeg;
      const double ss = r->gyro.uncertainty.scale_sigma_ppm(j) * 1e-6;
      const double sa = r->gyro.uncertainty.axis_sigma_deg(j) * kRadPerDeg;
      mse_scale += e.scale(j) * e.scale(j);
      mse_axis += e.axis_rad(j) * e.axis_rad(j);
      crb_scale += cs * cs;
      crb_axis += ca * ca;
      crb_known_scale += std::pow(crb_known->scale_sigma_ppm(j) * 1e-6, 2);
      z2_scale += e.scale(j) * e.scale(j) / (ss * ss);
      z2_axis += e.axis_rad(j) * e.axis_rad(j) / (sa * sa);
      ++n;
    }
  }
  const double ratio_scale = std::sqrt(mse_scale / crb_scale);
  const double ratio_axis = std::sqrt(mse_axis / crb_axis);
  std::printf(
      "gyro scale RMS %.1f ppm, sqrt(CRB) %.1f ppm (ratio %.3f); axis RMS %.4f deg, "
      "sqrt(CRB) %.4f deg (ratio %.3f); stated-sigma z^2 scale %.2f, axis %.2f\n",
      std::sqrt(mse_scale / n) * 1e6, std::sqrt(crb_scale / n) * 1e6, ratio_scale,
      std::sqrt(mse_axis / n) * kDegPerRad, std::sqrt(crb_axis / n) * kDegPerRad, ratio_axis,
      z2_scale / n, z2_axis / n);
  // Within 1.3 of the bound (and not below it by more than the Monte Carlo
  // spread of 144 squared errors allows).
  EXPECT_LE(ratio_scale, 1.3);
  EXPECT_LE(ratio_axis, 1.3);
  EXPECT_GE(ratio_scale, 0.8);
  EXPECT_GE(ratio_axis, 0.8);
  // Knowing the accelerometer can only help.
  EXPECT_LT(crb_known_scale, crb_scale);
  // The stated 1-sigma matches the actual spread (mean z^2 near 1; the axis
  // angle has two components, its z^2 is normalised by their sum).
  EXPECT_GT(z2_scale / n, 0.5);
  EXPECT_LT(z2_scale / n, 1.6);
  EXPECT_GT(z2_axis / n, 0.5);
  EXPECT_LT(z2_axis / n, 1.6);
}

}  // namespace
}  // namespace imucal
