// Simulated gyroscope errors (see include/imucal/sim_gyro.hpp).
#include "imucal/sim_gyro.hpp"

#include <Eigen/LU>
#include <cmath>

namespace imucal {

void apply_gyro_errors(std::mt19937_64& rng, SimSensor& sensor, const GyroPopulation& p) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vec3 k;
  for (int j = 0; j < 3; ++j) k(j) = p.counts_per_dps * (1.0 + p.max_scale_error * u(rng));
  Mat3 R;
  for (int j = 0; j < 3; ++j) {
    const int a = (j + 1) % 3, b = (j + 2) % 3;
    const double ta = std::tan(p.max_misalignment_deg * kRadPerDeg * u(rng));
    const double tb = std::tan(p.max_misalignment_deg * kRadPerDeg * u(rng));
    Vec3 row = Vec3::Unit(j);
    row(a) = ta;
    row(b) = tb;
    R.row(j) = row.normalized().transpose();
  }
  const Mat3 S_inv = k.asDiagonal() * R;
  sensor.gyro.S = S_inv.inverse();
  for (int j = 0; j < 3; ++j)
    sensor.gyro.b(j) = p.max_bias_dps * p.counts_per_dps * u(rng) + p.zero_counts;
  sensor.gyro_noise_density = p.noise_density_dps * p.counts_per_dps;
  sensor.gyro_lsb = p.lsb;
  sensor.gyro_full_scale = 0.0;
}

}  // namespace imucal
