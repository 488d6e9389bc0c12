/// @file allan.hpp
/// @brief Allan deviation of rate data (gyroscope, accelerometer) and the
///        noise model read from it: white noise density, bias instability and
///        rate random walk per axis (IEEE Std 952-1997, Annex C), and the
///        Kalibr `imu.yaml` text.
///
/// Overlapping and non-overlapping Allan deviation, O(N) per tau from one
/// cumulative sum of each channel (offset removed, double-double accumulation).
/// @see @ref derivation_allan (the definitions and how they are computed).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "imucal/noise_model.hpp"
#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/stream_applier.hpp"  // SimdLevel

namespace imucal {

/// Which cluster sizes m an Allan deviation is evaluated at.
enum class AllanTaus {
  octave,  ///< m = 1, 2, 4, 8, ... (the default; about 20 points for 1e6 samples)
  all,     ///< every m from 1 to the largest (O(N^2) in total: short records only)
  decade,  ///< m = 1, 10, 100, ...
};

/// How to compute an Allan deviation.
struct AllanOptions {
  AllanTaus taus = AllanTaus::octave;  ///< the cluster sizes
  /// Largest cluster size; 0: the largest the data allow (floor((N-1)/2)
  /// overlapping, floor(N/2) non-overlapping, i.e. at least one term).
  std::size_t max_m = 0;
  /// Kernel of the overlapping sums: automatic (AVX2 + FMA when the processor
  /// has them), portable, or avx2 (avx512 runs the AVX2 kernel). A level the
  /// processor lacks is an ErrorCode::unsupported error. The kernels sum the
  /// same terms in another order: results agree to about 1e-15 relative.
  SimdLevel simd = SimdLevel::automatic;
};

/// One point of an Allan deviation curve.
///
/// The error bar is the usual approximation for K = N/m independent clusters
/// (IEEE Std 952-1997 Annex C.1; El-Sheimy et al. 2008):
/// `rel_error = 1 / sqrt(2 (N/m - 1))`, the relative 1-sigma uncertainty of
/// the deviation. For the overlapping estimate it is conservative (the
/// overlapping estimator has more degrees of freedom than that); at the
/// longest tau (N/m close to 2) it is 50 % and more: those points say little.
struct AllanPoint {
  std::size_t m = 0;       ///< cluster size, samples
  double tau_s = 0.0;      ///< cluster time m * tau0_s, seconds
  double adev = 0.0;       ///< Allan deviation, in the unit of the data
  std::size_t terms = 0;   ///< number of squared differences averaged
  double rel_error = 0.0;  ///< relative 1-sigma error of adev: 1 / sqrt(2 (N/m - 1))
};

/// Allan deviation curves of several channels sampled together.
struct AllanDeviation {
  double tau0_s = 0.0;                          ///< sample spacing, seconds
  std::size_t samples = 0;                      ///< N, samples per channel
  bool overlapping = true;                      ///< overlapping (true) or non-overlapping estimate
  std::vector<std::string> channels;            ///< channel names, one per curve
  std::vector<std::vector<AllanPoint>> curves;  ///< curves[c][i]: channel c at the i-th tau
};

/// One channel of equally spaced rate samples: `data[i * stride]` for
/// i = 0 .. n-1 (stride 3 reads one axis of an array of Vec3).
struct AllanChannel {
  std::string name;              ///< channel name (carried into the result)
  const double* data = nullptr;  ///< first sample
  std::size_t stride = 1;        ///< distance between samples, in doubles (>= 1)
};

/// Overlapping Allan deviation of several channels of `n` equally spaced
/// samples each, in one call (one cumulative-sum buffer reused for every
/// channel). The definition: @ref derivation_allan.
/// @param channels the channels (at least one; all of n samples).
/// @param n samples per channel (at least 3: one term at m = 1).
/// @param tau0_s sample spacing, seconds (finite, > 0).
/// @param options cluster sizes.
/// @return the curves, or ErrorCode::invalid_argument naming the channel and
///         sample index of a non-finite value, a null pointer, too few samples
///         or a bad tau0_s.
Result<AllanDeviation> overlapping_allan_deviation(const std::vector<AllanChannel>& channels,
                                                   std::size_t n, double tau0_s,
                                                   const AllanOptions& options = {});

/// Non-overlapping Allan deviation (clusters of m adjacent samples), as in
/// NBS Monograph 140; same arguments and errors as
/// overlapping_allan_deviation() (at least 2 samples).
Result<AllanDeviation> allan_deviation(const std::vector<AllanChannel>& channels, std::size_t n,
                                       double tau0_s, const AllanOptions& options = {});

/// Overlapping Allan deviation of channels of a recording.
///
/// `channel_names` are gx, gy, gz, ax, ay, az, mx, my, mz (the recording's
/// own units; convert them with NoiseUnits for SI figures). The sample
/// spacing is the recording's nominal time step (Recording::timing()); the
/// timestamps must strictly increase and have no gap (a step longer than 1.5
/// nominal steps), since the Allan deviation assumes equally spaced samples.
/// @return the curves, or an error: ErrorCode::invalid_argument for an
///         unknown channel name ("unknown channel 'gq' (known: ...)"), a
///         channel the recording lacks, or fewer than 3 samples;
///         ErrorCode::invalid_argument naming the sample index of a time
///         stamp that does not increase or of a gap.
Result<AllanDeviation> overlapping_allan_deviation(const Recording& recording,
                                                   const std::vector<std::string>& channel_names,
                                                   const AllanOptions& options = {});

/// How estimate_noise() reads the figures.
struct NoiseOptions {
  std::size_t min_terms = 4;  ///< points with fewer terms are not used (>= 1)
  /// Points with a larger AllanPoint::rel_error are not used (> 0). The
  /// default 0.3 keeps tau up to about T / 6.6 for a record of T seconds:
  /// beyond, the estimate has so few degrees of freedom that one hump of a
  /// random walk makes the curve dip by half and fake a minimum.
  double max_rel_error = 0.3;
  double slope_tolerance = 0.1;  ///< |local slope - region slope| accepted (0 .. 0.5)
};

/// Reads the noise model from overlapping Allan deviation curves (octave or
/// denser cluster sizes; see NoiseModel for the method).
/// @param adev curves from overlapping_allan_deviation().
/// @param unit the unit of the data, carried into the model ("rad/s", ...).
/// @param options region detection.
/// @return the model, or an error: ErrorCode::degenerate when the record is
///         too short for any figure ("... a noise figure needs at least X s
///         (M samples at R Hz)"), ErrorCode::invalid_argument for a
///         non-overlapping curve or bad options; ErrorCode::degenerate for a
///         curve with fewer than 3 usable points (a constant channel).
Result<NoiseModel> estimate_noise(const AllanDeviation& adev, const std::string& unit,
                                  const NoiseOptions& options = {});

/// Fewest samples estimate_noise() accepts: an octave curve then has 6 usable
/// points with the default options (m = 1 .. 32).
inline constexpr std::size_t kNoiseMinSamples = 256;

/// The units of the data a gyroscope and an accelerometer NoiseModel were
/// computed from (an offset of raw counts does not matter for noise, only the scale).
struct NoiseUnits {
  GyroUnit gyro = GyroUnit::rad_per_s;  ///< unit of the gyroscope data
  double gyro_counts_per_rad_s = 0.0;   ///< scale when gyro is counts (> 0)
  AccelUnit accel = AccelUnit::mps2;    ///< unit of the accelerometer data
  double accel_counts_per_mps2 = 0.0;   ///< scale when accel is counts (> 0)
};

/// What kalibr_imu_yaml() does with a rate random walk that was not reached.
enum class MissingRandomWalk {
  error,        ///< refuse (the default): a random walk is never written as 0 or guessed
  upper_bound,  ///< write AxisNoise::rate_random_walk_bound, with a comment saying so
};

/// Options of kalibr_imu_yaml().
struct KalibrYamlOptions {
  NoiseUnits units;                ///< units of the two models
  std::string rostopic = "/imu0";  ///< the `rostopic:` line (empty: none)
  MissingRandomWalk missing_random_walk = MissingRandomWalk::error;  ///< see MissingRandomWalk
};

/// The text of a Kalibr `imu.yaml` (accelerometer_noise_density,
/// accelerometer_random_walk, gyroscope_noise_density, gyroscope_random_walk,
/// rostopic, update_rate) from the noise models of a gyroscope and an
/// accelerometer, in SI units: rad/s/sqrt(Hz), rad/s^2/sqrt(Hz),
/// m/s^2/sqrt(Hz), m/s^3/sqrt(Hz), Hz.
///
/// Kalibr takes one isotropic value per quantity; this writes the largest of
/// the axes (the conservative choice: a filter that assumes less noise than an
/// axis has is overconfident on that axis). Kalibr's figures are the
/// continuous-time densities that the white noise N and the rate random walk
/// K of NoiseModel are (no inflation is applied: multiply them yourself if
/// your estimator needs margin). update_rate is the gyroscope model's sample rate.
/// @return the YAML text, or ErrorCode::degenerate naming the axis whose
///         white noise or random walk was not reached (its note), or
///         ErrorCode::invalid_argument for a model without axes or a counts
///         unit without a positive scale.
Result<std::string> kalibr_imu_yaml(const NoiseModel& gyro, const NoiseModel& accel,
                                    const KalibrYamlOptions& options = {});

}  // namespace imucal
