/// @file still.hpp
/// @brief Still-interval detection: segments a recording into the intervals
///        during which the sensor was held still, as the static calibration
///        methods need.
///
/// A sliding-window variance of each channel against a threshold (given, from an
/// initial still period, or from the recording's own noise floor) marks the still samples.
/// @see @ref still_detection (the method and the threshold rules).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Options of `detect_still()`.
struct StillOptions {
  /// Length of the sliding variance window, seconds (>= 2 samples).
  double window_s = 0.5;
  /// Shortest still interval kept, seconds.
  double min_duration_s = 1.0;
  /// Threshold on the accelerometer window variance (sum of the per-axis
  /// variances, raw units^2); 0 = from `init_still_s` or automatic.
  double accel_threshold = 0.0;
  /// The same for the gyroscope; 0 = from `init_still_s` or automatic.
  /// Ignored when the recording has no gyroscope or `use_gyro` is false.
  double gyro_threshold = 0.0;
  /// Whether the gyroscope (when present) must be still too.
  bool use_gyro = true;
  /// When > 0: the first `init_still_s` seconds are a still period whose
  /// variance, times `threshold_factor`, sets the thresholds not given
  /// explicitly (imu_tk's "initial static interval").
  double init_still_s = 0.0;
  /// The factor `k` of the threshold rules; 0 = the default
  /// `max(3, 1 + 6 * sqrt(2 / (3 (w - 1))))` for a window of w samples.
  double threshold_factor = 0.0;
  /// Raw accelerometer |value| at or above which a sample is saturated; an
  /// interval holding a saturated sample is rejected. 0 = off.
  double accel_full_scale = 0.0;
  /// Rejects an interval in which a sample lies farther than `spike_sigma`
  /// standard deviations (of the interval, per axis, accelerometer and the
  /// gyroscope when used) from the interval mean. 0 = off; use >= 5, since
  /// 4-sigma deviations occur by chance in long intervals.
  double spike_sigma = 0.0;
};

/// One detected still interval.
struct StillInterval {
  /// First sample of the interval.
  std::size_t begin = 0;
  /// One past the last sample: the interval is [begin, end).
  std::size_t end = 0;
  /// Timestamp of the first sample, seconds.
  double t_begin_s = 0.0;
  /// Timestamp of the last sample (index end - 1), seconds.
  double t_end_s = 0.0;
  /// Mean of the accelerometer over the interval, raw units.
  Vec3 accel_mean = Vec3::Zero();
  /// Per-axis standard deviation (n - 1 normalisation) of the accelerometer.
  Vec3 accel_std = Vec3::Zero();
  /// Mean of the gyroscope, when the recording has one (even if `use_gyro`
  /// is false).
  std::optional<Vec3> gyro_mean;
  /// Per-axis standard deviation of the gyroscope, when present.
  std::optional<Vec3> gyro_std;
};

/// A still interval that was found but rejected.
struct RejectedInterval {
  /// First sample of the interval.
  std::size_t begin = 0;
  /// One past the last sample.
  std::size_t end = 0;
  /// Why, naming the first offending sample, e.g.
  /// "saturated at sample 123 (az = 32767)" or
  /// "spike at sample 456 (gx = 3.2, 7.5 sigma from the interval mean 0.01)".
  std::string reason;
};

/// Result of `detect_still()`.
struct StillDetection {
  /// Sample rate estimated from the timestamps, Hz.
  double sample_rate_hz = 0.0;
  /// Window length used, samples.
  std::size_t window_samples = 0;
  /// Accelerometer variance threshold used (raw units^2).
  double accel_threshold = 0.0;
  /// Gyroscope variance threshold used; 0 when the gyroscope was not used.
  double gyro_threshold = 0.0;
  /// Where the thresholds came from: "user", "initial still period 0–10 s
  /// (...)" or "noise floor (...)"; when the two channels differ,
  /// "accel: ...; gyro: ...".
  std::string threshold_source;
  /// Accepted still intervals, in time order.
  std::vector<StillInterval> intervals;
  /// Rejected intervals (saturation, spikes), in time order.
  std::vector<RejectedInterval> rejected;
};

/// Finds the still intervals of a recording (method: @ref still_detection).
/// @param recording the samples; needs strictly increasing timestamps and at
///        least one window of finite samples
/// @param options window, duration, thresholds and rejection rules
/// @return the detection, or an invalid_argument error: bad option, too short
///         a recording, fewer than 2 samples per window, a non-finite value
///         (naming channel and sample index), an initial still period longer
///         than the recording or shorter than a window
Result<StillDetection> detect_still(const Recording& recording, const StillOptions& options = {});

/// The point from which the poses of still intervals are named (e.g. "+X
/// up" for the axis a mean points along): the origin of the raw units, unless
/// the readings are dominated by a zero offset. The zero is estimated from
/// the means: intervals whose means lie within a quarter of the largest
/// per-axis spread of the means of each other are one pose, and per axis the
/// zero is the median of the poses' means (the reading of an axis held level,
/// which most poses of a calibration are for each axis: +x, +y, +Z up, the six
/// axis poses, or these with one pose wrong or missing). When that zero lies
/// farther from the origin than the largest spread, every raw mean points
/// nearly the same way from the origin (raw unsigned counts with the zero at
/// 32768, several g), and the estimated zero is returned. The origin also
/// when the means spread by no more than 10 times their noise (a single pose)
/// or form fewer than 3 poses (two poses do not fix a zero).
/// @param intervals the still intervals (their accel_mean and accel_std)
/// @return the point to subtract from a mean before naming its pose
Vec3 pose_reference_zero(const std::vector<StillInterval>& intervals);

}  // namespace imucal
