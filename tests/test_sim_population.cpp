// random_mpu6050() (sim.hpp): the shared MPU-6050 population of the accuracy
// tests and benchmarks stays within its error budget, fills it, and is
// deterministic for a seed.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>

#include "imucal/multi_position.hpp"
#include "imucal/sim.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

struct Extremes {
  double bias_g = 0, scale = 0, nonorth_deg = 0, rotation_deg = 0;
};

/// Largest |error| of each kind over `n` draws; every draw is checked
/// against the budget of `p`.
Extremes draw(std::size_t n, const Mpu6050Population& p, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Extremes e;
  for (std::size_t i = 0; i < n; ++i) {
    const SimSensor s = random_mpu6050(rng, p);
    // S = R T K: the imu_tk parameters of S (R removed) are K and T exactly.
    auto th = multi_position_parameters(s.accel);
    EXPECT_TRUE(th.ok());
    const Vec3 k = th->segment<3>(3), t = th->segment<3>(6);
    for (int j = 0; j < 3; ++j) {
      const double bias_g = std::abs(s.accel.b(j)) / p.lsb_per_g;
      const double scale = std::abs(1.0 / (k(j) * p.lsb_per_g) - 1.0);
      const double nonorth = std::abs(std::atan(t(j))) * kDegPerRad;
      EXPECT_LE(bias_g, p.max_bias_g);
      EXPECT_LE(scale, p.max_scale_error * (1 + 1e-12));
      EXPECT_LE(nonorth, p.max_nonorthogonality_deg * (1 + 1e-12));
      e.bias_g = std::max(e.bias_g, bias_g);
      e.scale = std::max(e.scale, scale);
      e.nonorth_deg = std::max(e.nonorth_deg, nonorth);
    }
    Mat3 T = Mat3::Identity();
    T(0, 1) = t(0);
    T(0, 2) = t(1);
    T(1, 2) = t(2);
    const Mat3 R = s.accel.S * (T * k.asDiagonal()).inverse();
    EXPECT_EIGEN_NEAR(Mat3(R.transpose() * R), Mat3::Identity(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    const double angle = Eigen::AngleAxisd(R).angle() * kDegPerRad;
    if (!p.random_output_rotation) {
      EXPECT_LE(angle, p.max_misalignment_deg + 1e-9);
    }
    e.rotation_deg = std::max(e.rotation_deg, angle);
    EXPECT_DOUBLE_EQ(s.accel_noise_density, p.noise_density_g * p.lsb_per_g);
    EXPECT_EIGEN_NEAR(s.mounting, Mat3::Identity(), 0.0);
    if (p.with_gyro) {
      EXPECT_EIGEN_NEAR(s.gyro.S, Mat3(Mat3::Identity() / p.gyro_lsb_per_dps), 0.0);
      EXPECT_LE(s.gyro.b.cwiseAbs().maxCoeff(), p.max_gyro_bias_dps * p.gyro_lsb_per_dps);
      EXPECT_GT(s.gyro_noise_density, 0.0);
    } else {
      EXPECT_EIGEN_NEAR(s.gyro.b, Vec3::Zero(), 0.0);
      EXPECT_EQ(s.gyro_noise_density, 0.0);
    }
  }
  return e;
}

}  // namespace

TEST(SimPopulation, DefaultBudgetIsRespectedAndFilled) {
  const Mpu6050Population p;
  EXPECT_EQ(p.lsb_per_g, 16384.0);
  const Extremes e = draw(1000, p, 3);
  // 3000 uniform draws per kind: the largest lies within 1 % of the bound
  // unless with probability 0.99^3000 ~ 1e-13.
  EXPECT_GT(e.bias_g, 0.99 * p.max_bias_g);
  EXPECT_GT(e.scale, 0.99 * p.max_scale_error);
  EXPECT_GT(e.nonorth_deg, 0.99 * p.max_nonorthogonality_deg);
  EXPECT_GT(e.rotation_deg, 0.99 * p.max_misalignment_deg);  // 1000 draws: 0.99^1000 ~ 4e-5
}

TEST(SimPopulation, CustomBudgetRandomRotationAndGyro) {
  Mpu6050Population p;
  p.lsb_per_g = 2048.0;
  p.max_bias_g = 0.1;
  p.max_scale_error = 0.05;
  p.max_nonorthogonality_deg = 0.5;
  p.random_output_rotation = true;
  p.with_gyro = true;
  const Extremes e = draw(300, p, 4);
  EXPECT_GT(e.rotation_deg, 90.0);  // a random rotation, not a small misalignment
  EXPECT_GT(e.bias_g, 0.9 * p.max_bias_g);
}

TEST(SimPopulation, SameSeedSameSensors) {
  std::mt19937_64 a(42), b(42), c(43);
  for (int i = 0; i < 5; ++i) {
    const SimSensor sa = random_mpu6050(a), sb = random_mpu6050(b), sc = random_mpu6050(c);
    EXPECT_EIGEN_NEAR(sa.accel.S, sb.accel.S, 0.0);
    EXPECT_EIGEN_NEAR(sa.accel.b, sb.accel.b, 0.0);
    EXPECT_GT((sa.accel.b - sc.accel.b).norm(), 0.0);
  }
}

}  // namespace imucal
