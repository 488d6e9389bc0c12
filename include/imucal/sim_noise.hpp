/// @file sim_noise.hpp
/// @brief Simulated rate noise of an inertial sensor axis with known Allan
///        deviation parameters: white noise, rate random walk, first-order
///        Gauss-Markov components (one, or a sum of several approximating
///        flicker noise, i.e. a bias instability), for testing the noise model
///        of allan.hpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "imucal/result.hpp"

namespace imucal {

/// One first-order Gauss-Markov process b_{k+1} = phi b_k + sigma sqrt(1 - phi^2) w_k,
/// phi = exp(-tau0 / correlation_time_s), started in its stationary distribution.
struct GaussMarkovNoise {
  double sigma = 0.0;               ///< stationary standard deviation, unit of the data
  double correlation_time_s = 1.0;  ///< correlation time, seconds (> 0)
};

/// The noise of one simulated axis (units: those of the data, e.g. rad/s).
struct RateNoiseParams {
  double bias = 0.0;  ///< constant offset, unit
  /// White noise density N, unit * sqrt(s): each sample gets N / sqrt(tau0)
  /// of white noise, so that the Allan deviation is N / sqrt(tau).
  double white_density = 0.0;
  /// Rate random walk K, unit / sqrt(s): the bias steps by K sqrt(tau0) of
  /// white noise per sample, so that the Allan deviation is K sqrt(tau / 3).
  double rate_random_walk = 0.0;
  std::vector<GaussMarkovNoise> gauss_markov;  ///< Gauss-Markov components, summed
};

/// Gauss-Markov components that together approximate flicker noise of bias
/// instability `bias_instability` (IEEE Std 952: a flat Allan deviation of
/// 0.664 B) between correlation times tau_lo_s and tau_hi_s: equal variances
/// sigma^2 at correlation times spaced by the ratio rho, so that the
/// one-sided PSD is close to sigma^2 / (ln(rho) f) = B^2 / (pi f) in that band.
/// @param bias_instability B, unit (> 0).
/// @param tau_lo_s shortest correlation time, seconds (> 0).
/// @param tau_hi_s longest correlation time, seconds (> tau_lo_s).
/// @param per_decade components per decade of correlation time (>= 1).
/// @return the components, or ErrorCode::invalid_argument for bad arguments.
Result<std::vector<GaussMarkovNoise>> flicker_components(double bias_instability, double tau_lo_s,
                                                         double tau_hi_s, int per_decade = 3);

/// Simulates n equally spaced samples of one axis with a fast generator
/// (xoshiro256** and the polar Box-Muller method); the same seed gives the
/// same samples on every platform with IEEE doubles and a correctly rounded libm.
/// @param params the noise.
/// @param n samples (>= 1).
/// @param tau0_s sample spacing, seconds (finite, > 0).
/// @param seed generator seed.
/// @return the samples, or ErrorCode::invalid_argument for a negative or
///         non-finite parameter, n = 0 or a bad tau0_s.
Result<std::vector<double>> simulate_rate_noise(const RateNoiseParams& params, std::size_t n,
                                                double tau0_s, std::uint64_t seed);

}  // namespace imucal
