/// @file recording.hpp
/// @brief A recording: the samples of one sensor stored as columns, with the
///        sample rate estimated from the timestamps and gaps detected.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// A half-open range [begin, end) of sample indices.
using SampleRange = std::pair<std::size_t, std::size_t>;

/// A place in a recording where the time step is much longer than usual.
struct TimeGap {
  std::size_t index = 0;    ///< the first sample after the gap
  double t_before_s = 0.0;  ///< timestamp of sample index-1
  double t_after_s = 0.0;   ///< timestamp of sample index
  double duration_s = 0.0;  ///< t_after_s - t_before_s
  std::size_t missing = 0;  ///< estimated samples lost: round(duration * rate) - 1
};

/// Timing of a recording as estimated from its timestamps.
///
/// The nominal step is the median time step, unless the timestamps come in
/// bursts (host-side timestamps of buffered USB/BLE reads: the median step is
/// less than half the mean step); then the nominal step is the mean step,
/// (last - first) / (n - 1), and `bursty` is set. Single steps of bursty
/// timestamps say nothing about lost samples (a long pause is followed by a
/// burst that catches up), so `gaps` is left empty for them and
/// `max_clock_deviation_s` tells how far the timestamps stray from a uniform
/// clock at the mean rate.
struct TimingReport {
  double sample_rate_hz = 0.0;  ///< 1 / nominal_dt_s
  double nominal_dt_s = 0.0;    ///< the nominal time step (see above)
  double median_dt_s = 0.0;     ///< median time step
  double mean_dt_s = 0.0;       ///< (last - first) / (n - 1)
  bool bursty = false;          ///< timestamps come in bursts (median < mean / 2)
  double min_dt_s = 0.0;        ///< shortest time step
  double max_dt_s = 0.0;        ///< longest time step
  double duration_s = 0.0;      ///< last minus first timestamp
  /// Largest |t_i - (t_0 + i * mean_dt_s)|, seconds: the timestamp jitter
  /// against a uniform clock (small for regular data without gaps).
  double max_clock_deviation_s = 0.0;
  std::vector<TimeGap> gaps;  ///< steps longer than gap_factor * nominal_dt_s (none when bursty)
};

/// Samples of one sensor as columns. `t_s` is always present; `accel`, `gyro`,
/// `mag` and `temp_C` are either empty (the channel is absent) or of the same
/// length, and a non-empty recording has at least one of accel, gyro and mag
/// (a magnetometer-only log has no accel). Functions that need the
/// accelerometer (still detection, the accelerometer methods) reject a
/// recording without one.
class Recording {
 public:
  Recording() = default;

  std::size_t size() const noexcept { return t_s.size(); }  ///< number of samples
  bool empty() const noexcept { return t_s.empty(); }       ///< no samples
  bool has_accel() const noexcept {
    return !accel.empty();
  }  ///< the accelerometer channel is present
  bool has_gyro() const noexcept { return !gyro.empty(); }  ///< the gyroscope channel is present
  bool has_mag() const noexcept { return !mag.empty(); }    ///< the magnetometer channel is present
  bool has_temp() const noexcept {
    return !temp_C.empty();
  }  ///< the temperature channel is present

  /// Sample i as a struct (optional channels filled when present; accel is
  /// zero when the recording has none).
  Sample sample(std::size_t i) const;

  /// Appends a sample. Its accel is dropped when the recording is not empty
  /// and has no accelerometer (build one column by column). The first sample decides which optional
  /// channels the recording has; later samples must carry the same channels.
  Status push_back(const Sample& s);

  /// Checks column lengths, finiteness and that timestamps strictly increase.
  /// The error names the sample index and channel.
  Status validate() const;

  /// A new recording with samples [begin, end).
  Recording slice(std::size_t begin, std::size_t end) const;

  /// Sample rate and gaps from the timestamps (needs >= 2 samples).
  /// @param gap_factor a step longer than gap_factor * nominal step is a gap.
  Result<TimingReport> timing(double gap_factor = 1.5) const;

  std::vector<double> t_s;     ///< timestamps, seconds, strictly increasing
  std::vector<Vec3> accel;     ///< accelerometer (empty when absent)
  std::vector<Vec3> gyro;      ///< gyroscope (empty when absent)
  std::vector<Vec3> mag;       ///< magnetometer (empty when absent)
  std::vector<double> temp_C;  ///< temperature (empty when absent)
};

}  // namespace imucal
