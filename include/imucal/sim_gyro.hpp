/// @file sim_gyro.hpp
/// @brief Simulated gyroscope errors for the gyro calibration tests and
///        benchmarks: a population of scale, axis misalignment, bias and angle
///        random walk, applied to a SimSensor (sim.hpp).
#pragma once

#include <random>

#include "imucal/sim.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// The error budget of a population of gyroscopes, for apply_gyro_errors().
/// The defaults are those of the gyro accuracy tests and benchmarks: scale
/// error up to 3 %, each axis tilted by up to 2 deg, bias up to 2 deg/s,
/// 0.005 deg/s/sqrt(Hz) of angle random walk (an MPU-6050 class figure).
struct GyroPopulation {
  /// Sensitivity, raw units per deg/s (131 = MPU-6050 at +-250 deg/s;
  /// 4770 counts per rad/s = 83.25 counts per deg/s).
  double counts_per_dps = 131.0;
  /// Each axis's sensitivity is uniform in (1 +- max_scale_error) counts_per_dps.
  double max_scale_error = 0.03;
  /// Each axis direction is tilted from the frame's axis by two angles, each
  /// uniform in +-this, degrees (about the two other axes).
  double max_misalignment_deg = 2.0;
  /// Each bias component is uniform in +-this, deg/s.
  double max_bias_dps = 2.0;
  /// Zero of the raw output added to the bias, raw units (32768 for unsigned
  /// 16-bit counts; 0 for signed).
  double zero_counts = 0.0;
  /// Angle random walk, deg/s per sqrt(Hz).
  double noise_density_dps = 0.005;
  /// Quantisation step of the raw output, raw units (0 = none).
  double lsb = 1.0;
};

/// Replaces the gyroscope of `sensor` by one drawn from `population`:
/// `gyro.S^-1 = K R` (Ferraris form) with `K = diag(counts_per_dps (1 + e_j))`
/// and R's row j the unit vector `e_j` tilted toward the two other axes by
/// the two angles of axis j (tangents added to those components),
/// `gyro.b = max_bias_dps counts_per_dps u + zero_counts`, the noise density
/// and quantisation of the population, no clipping. The draws, in this order
/// from `rng`: the 3 scale errors, the 6 tilt angles (axis x toward y and z,
/// axis y toward z and x, axis z toward x and y), the 3 biases, all uniform.
/// The gyro's output unit stays deg/s, in the sensor frame (the frame of the
/// true accelerometer calibration).
/// @param rng        the generator (advanced by the draws)
/// @param sensor     the sensor whose gyroscope is replaced
/// @param population the error budget
void apply_gyro_errors(std::mt19937_64& rng, SimSensor& sensor,
                       const GyroPopulation& population = {});

}  // namespace imucal
