/// @file pose_monitor.hpp
/// @brief Live feedback on the pose of one worn or table-mounted sensor:
///        still/moving, the gravity-up direction over a sliding window, the
///        angle to a required up direction and the rotation that corrects it,
///        abnormal values; and the check of a levelled table.
///
/// Directions are in the *sensor* frame (right-handed). A still
/// accelerometer reads specific force, so the window mean of the
/// accelerometer points UP. Angles are radians; degrees appear only in text.
///
/// Real-time use: `PoseMonitor::create()` allocates the ring buffer once;
/// `push()` is O(1) per sample (evictions are amortised O(1): each sample is
/// evicted once) and never allocates. The geometric quantities of a
/// `PoseFeedback` (angles, correction) are member functions computed on
/// demand, so that a push costs only the window update; none of them
/// allocates either.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/pose.hpp"
#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

// ------------------------------------------------------------------ options

/// Still-detection thresholds of the PoseMonitor.
///
/// A window is still when the sum of the three per-axis (n - 1) variances of
/// the accelerometer is at most `accel_variance` and, when the gyroscope is
/// used, that of the gyroscope at most `gyro_variance` and |mean gyro| at
/// most `max_gyro_rate` (when > 0). The values are in the units of the
/// input *after* the optional calibration. The defaults suit a sensor worn by
/// a person standing still (body sway passes as still) with the
/// accelerometer in g and the gyroscope in deg/s; use for_units() for other
/// units. For table work tighten them (e.g. 1e-5 g^2 and 0.05 dps^2).
struct StillThresholds {
  /// Default accelerometer threshold, g^2 (3e-4: about 10 mg RMS per axis).
  static constexpr double kDefaultAccelVariance_g2 = 3e-4;
  /// Default gyroscope threshold, (deg/s)^2 (3: about 1 deg/s RMS per axis).
  static constexpr double kDefaultGyroVariance_dps2 = 3.0;

  /// Accelerometer threshold on the summed per-axis variance, input units^2.
  double accel_variance = kDefaultAccelVariance_g2;
  /// Gyroscope threshold on the summed per-axis variance, input units^2.
  double gyro_variance = kDefaultGyroVariance_dps2;
  /// Largest |window mean| of the gyroscope that is still, input units; 0 =
  /// off (the default, since an uncalibrated gyroscope bias would trip it).
  /// Variance alone does not see a slow rotation at constant rate; set this
  /// when the gyroscope is calibrated (`gyro_calibration`).
  double max_gyro_rate = 0.0;

  /// The default thresholds converted to other units: the variances scale
  /// with the square of the unit factor, `max_gyro_rate` linearly.
  /// @param accel_units_per_g input accelerometer units per g
  ///        (1 for g, kStandardGravity_mps2 for m/s^2, 16384 for counts of a ±2 g part)
  /// @param gyro_units_per_dps input gyroscope units per deg/s
  ///        (1 for deg/s, kRadPerDeg for rad/s, 131 for counts of a ±250 dps part)
  /// @return the scaled thresholds; NaN thresholds (which PoseMonitor::create()
  ///         rejects) for a factor that is not finite and > 0
  static StillThresholds for_units(double accel_units_per_g, double gyro_units_per_dps);
};

/// Options of a PoseMonitor.
struct PoseMonitorOptions {
  /// Length of the sliding window, seconds (it must hold at least 2 samples).
  double window_s = 1.0;
  /// Sample rate, Hz. When > 0 the window holds `round(window_s *
  /// sample_rate_hz)` samples (create() fails below 2) and the timestamps of the samples are
  /// ignored (times are `i / sample_rate_hz`, i counting pushes since the last reset). When 0 the
  /// timestamps are used: the window holds the samples of the last `window_s` seconds and the rate
  /// is estimated over the window.
  double sample_rate_hz = 0.0;
  /// Only when `sample_rate_hz == 0`: the highest rate to expect, Hz; it sizes
  /// the ring buffer (`ceil(window_s * max_sample_rate_hz) + 1` samples).
  /// Faster data make the window shorter than `window_s` (bounded by the
  /// buffer), never reallocate.
  double max_sample_rate_hz = 1000.0;
  /// Still-detection thresholds (calibrated units when a calibration is given).
  StillThresholds still;
  /// Whether the gyroscope, when the samples carry one, must be still too.
  /// The gyroscope test applies to a window only when every sample in it has
  /// a gyroscope reading.
  bool use_gyro = true;
  /// The required up direction in the sensor frame; any non-zero vector
  /// (normalised by create()). `canonical_up()` gives ±x/±y/±z.
  Vec3 required_up = Vec3::UnitZ();
  /// Largest angle between the measured and the required up direction that
  /// is within tolerance, radians (in [0, pi]).
  double tolerance_rad = 5.0 * kRadPerDeg;
  /// Calibration applied to each raw accelerometer reading before anything
  /// else (`S * (raw - b)`); none = use the raw values.
  std::optional<TriadCalibration> accel_calibration;
  /// Calibration applied to each raw gyroscope reading; none = raw.
  std::optional<TriadCalibration> gyro_calibration;
  /// The magnitude a still accelerometer should read, in the units after
  /// calibration (1 for g, kStandardGravity_mps2 for m/s^2, counts per g for
  /// raw counts). Used by PoseFeedback::magnitude_error() (the spike floor
  /// scales with the still thresholds instead, see `spike_sigma`).
  double expected_magnitude = 1.0;
  /// A sample is a spike when an axis of the accelerometer (or of the used
  /// gyroscope) lies farther than `spike_sigma` standard deviations of the
  /// window from the window mean (both taken before the sample joins the
  /// window, once the window holds at least kMinSpikeSamples samples). To
  /// ignore rounding-level deviations of noise-free data, the per-axis
  /// variance used is at least 1e-6 of the channel's still threshold / 3.
  /// 0 = off. At the onset of a motion its first samples may count as
  /// spikes; the count is meaningful while still.
  double spike_sigma = 6.0;
  /// Raw accelerometer |value| (any axis, before calibration) at or above
  /// which a sample counts as saturated; 0 = off.
  double accel_full_scale = 0.0;
  /// Raw gyroscope |value| at or above which a sample counts as saturated; 0 = off.
  double gyro_full_scale = 0.0;

  /// Sets `required_up` to a canonical pose's direction.
  /// @param pose the pose
  /// @return *this
  PoseMonitorOptions& require(CanonicalPose pose) {
    required_up = canonical_up(pose);
    return *this;
  }
  /// Adapts the unit-dependent defaults to other input units:
  /// `still = StillThresholds::for_units(...)` and
  /// `expected_magnitude = accel_units_per_g`.
  /// @param accel_units_per_g accelerometer units per g (after calibration)
  /// @param gyro_units_per_dps gyroscope units per deg/s (after calibration)
  /// @return *this
  PoseMonitorOptions& set_units(double accel_units_per_g, double gyro_units_per_dps);
};

// ------------------------------------------------------------------ feedback

/// The state of a PoseMonitor after a push.
///
/// Data members are what the window measured; member functions derive the
/// geometry from them on demand (each costs a few square roots and
/// arctangents; none allocates). The geometric functions return NaN values
/// when `!valid()`.
struct PoseFeedback {
  /// Timestamp of the newest sample, seconds (`i / sample_rate_hz` in
  /// fixed-rate mode).
  double t_s = 0.0;
  /// Number of samples in the window.
  std::size_t window_samples = 0;
  /// The window spans `window_s` (fixed rate: it holds its full count; from
  /// timestamps: a sample older than `window_s` has left it, or the buffer is
  /// full). Stillness is only reported for a full window.
  bool window_full = false;
  /// The sample rate, Hz: the fixed rate, or (n - 1) / span of the window's
  /// timestamps (0 while it cannot be estimated).
  double sample_rate_hz = 0.0;
  /// The window is full and below the still thresholds.
  bool still = false;
  /// How long the sensor has been still, seconds: from the oldest sample of
  /// the first still window of the current still run to the newest sample;
  /// 0 when not still.
  double still_duration_s = 0.0;
  /// Window mean of the accelerometer (calibrated units): points up when still.
  Vec3 accel_mean = Vec3::Zero();
  /// Sum of the three per-axis (n - 1) variances of the accelerometer in the window.
  double accel_variance = 0.0;
  /// Every sample in the window has a gyroscope reading and the gyroscope is used.
  bool has_gyro = false;
  /// Window mean of the gyroscope (calibrated units); zero unless `has_gyro`.
  Vec3 gyro_mean = Vec3::Zero();
  /// Sum of the per-axis variances of the gyroscope; 0 unless `has_gyro`.
  double gyro_variance = 0.0;
  /// Samples in the window that were spikes (see PoseMonitorOptions::spike_sigma).
  std::size_t spikes = 0;
  /// Samples in the window with a saturated raw value.
  std::size_t saturated = 0;
  /// Samples rejected since creation or reset (non-finite time, accelerometer
  /// or gyroscope): they never enter the window.
  std::uint64_t rejected_samples = 0;
  /// The sample of this push was rejected (the rest describes the window as before).
  bool last_rejected = false;
  /// The required up direction (unit), copied from the options.
  Vec3 required_up = Vec3::UnitZ();
  /// The tolerance, radians, copied from the options.
  double tolerance_rad = 0.0;
  /// The expected still magnitude, copied from the options.
  double expected_magnitude = 1.0;

  /// There is a direction to report: the window is not empty and its mean is
  /// finite and non-zero.
  bool valid() const noexcept;
  /// Unit gravity-up direction in the sensor frame (the normalised window mean).
  Vec3 up() const noexcept;
  /// |accel_mean|, calibrated units.
  double magnitude() const noexcept;
  /// |accel_mean| - expected_magnitude, calibrated units (meaningful when still).
  double magnitude_error() const noexcept;
  /// The canonical pose nearest to up() (pos_z when not valid).
  CanonicalPose nearest_pose() const noexcept;
  /// Angle between up() and the nearest canonical pose's direction, radians.
  double nearest_pose_angle_rad() const noexcept;
  /// Angle between up() and `required_up`, radians in [0, pi].
  double angle_rad() const noexcept;
  /// `angle_rad() <= tolerance_rad` (false when not valid).
  bool within_tolerance() const noexcept;
  /// The rotation bringing up() onto `required_up` (see PoseCorrection).
  PoseCorrection correction() const noexcept;
  /// Angle between each sensor axis (+x, +y, +z) and the upward vertical,
  /// radians (0 = points up, pi/2 = horizontal, pi = points down).
  Vec3 axis_to_vertical_rad() const noexcept;
  /// The window holds a spike or a saturated sample.
  bool abnormal() const noexcept { return spikes > 0 || saturated > 0; }
  /// Still, within tolerance and without abnormal values: the pose is good.
  bool placed_ok() const noexcept { return still && !abnormal() && within_tolerance(); }
};

// ------------------------------------------------------------------ monitor

/// Sliding-window pose monitor of one sensor.
///
/// Each push adds the (calibrated) sample to a fixed-capacity ring buffer
/// and updates running sums of the accelerometer and gyroscope around a
/// reference sample (a sample of the window, so that large offsets such as
/// raw counts do not cancel digits). Rounding drift of the add/subtract
/// updates is bounded: a second set of sums accumulates from a fresh
/// reference, and replaces the first as soon as it covers exactly the
/// window (about once per window length), all in O(1) per sample.
///
/// In timestamp mode (`sample_rate_hz == 0`) a step longer than `window_s`,
/// or a timestamp going backwards, restarts the window. Samples with a
/// non-finite time, accelerometer or (used) gyroscope value are rejected
/// and counted.
///
/// One monitor serves one sensor from one thread at a time. Moving a
/// monitor does not allocate; copying it copies (allocates) its buffer.
/// Cost (bench/bench_pose_monitor.cpp): a push is about 2.3 times a bare
/// ring-buffer running sum of the same samples (accelerometer only: about
/// 2 times); evaluating all the derived geometry of a PoseFeedback costs
/// several times a push.
class PoseMonitor {
 public:
  /// Samples the window must hold before spikes are tested.
  static constexpr std::size_t kMinSpikeSamples = 10;

  /// Checks the options and allocates the ring buffer (the only allocation).
  /// @param options the options
  /// @return the monitor, or an ErrorCode::invalid_argument error naming the
  ///         option out of its domain (window shorter than 2 samples, zero
  ///         required direction, negative threshold, singular calibration...)
  static Result<PoseMonitor> create(const PoseMonitorOptions& options);

  /// Adds one sample (its accelerometer, and its gyroscope when present and
  /// used; magnetometer and temperature are ignored). O(1), no allocation.
  /// @param s the sample, raw units (the calibration is applied here)
  /// @return the feedback after this sample: a reference to the monitor's
  ///         feedback(), valid until the next push() or reset() (copy it to
  ///         keep it; returning a reference saves a copy per sample)
  const PoseFeedback& push(const Sample& s) noexcept;
  /// Adds a sample without a gyroscope reading.
  /// @param t_s timestamp, seconds
  /// @param accel raw accelerometer reading
  /// @return the feedback after this sample (see push(const Sample&))
  const PoseFeedback& push(double t_s, const Vec3& accel) noexcept;
  /// Adds a sample with a gyroscope reading.
  /// @param t_s timestamp, seconds
  /// @param accel raw accelerometer reading
  /// @param gyro raw gyroscope reading
  /// @return the feedback after this sample (see push(const Sample&))
  const PoseFeedback& push(double t_s, const Vec3& accel, const Vec3& gyro) noexcept;

  /// The feedback after the last push (a default PoseFeedback, with the
  /// required direction and tolerance set, before the first one).
  const PoseFeedback& feedback() const noexcept { return fb_; }
  /// Empties the window and forgets the still run and counters (no allocation).
  void reset() noexcept;
  /// The options, with `required_up` normalised.
  const PoseMonitorOptions& options() const noexcept { return opt_; }
  /// Capacity of the ring buffer, samples.
  std::size_t capacity() const noexcept { return cap_; }

 private:
  static constexpr int kCh = 6;  // accel x, y, z, gyro x, y, z
  // One ring entry (64 bytes): calibrated values (gyroscope 0 when absent),
  // time and flags (bit 0 spike, bit 1 saturated, bit 2 has gyro).
  struct Slot {
    alignas(16) double v[kCh] = {};
    double t = 0.0;
    std::uint32_t flags = 0;
  };
  // Sums of (x - ref) and (x - ref)^2 per channel over a run of samples.
  // Plain aligned arrays: each channel pair is one SSE2 register.
  struct Sums {
    alignas(16) double ref[kCh] = {};  // reference sample
    alignas(16) double s1[kCh] = {};
    alignas(16) double s2[kCh] = {};
  };

  PoseMonitor() = default;
  const PoseFeedback& push_impl(double t_s, const Vec3& accel, const Vec3* gyro) noexcept;
  void clear_window() noexcept;
  void evict_oldest() noexcept;

  // Hot state first (one or two cache lines per array group).
  Sums a_;                              // sums over the window
  Sums b_;                              // fresh sums over the newest b_n_ samples
  alignas(16) double mean_[kCh] = {};   // window mean after the last push
  alignas(16) double lim_[kCh] = {};    // spike limits k^2 max(var, floor) after the last push
  alignas(16) double floor_[kCh] = {};  // per-channel variance floors of the spike test
  std::size_t b_n_ = 0;                 // samples in b_ (the newest ones; <= n_)
  std::size_t cap_ = 0;                 // ring capacity
  std::size_t fixed_n_ = 0;             // window length in fixed-rate mode, else 0
  std::size_t head_ = 0;                // index of the oldest slot
  std::size_t n_ = 0;                   // samples in the window
  std::uint64_t pushes_ = 0;            // accepted pushes since reset (fixed-rate time base)
  std::size_t spikes_ = 0, saturated_ = 0, gyro_count_ = 0;
  std::size_t inv_for_n_ = 0;  // window length of the cached reciprocals
  double inv_n_ = 0.0, inv_nm1_ = 0.0;
  double dt_ = 0.0;        // 1 / sample_rate_hz in fixed-rate mode
  double spike_k2_ = 0.0;  // spike_sigma^2
  double still_since_s_ = 0.0;
  double t_last_ = 0.0;
  bool full_ = false;
  bool still_ = false;
  bool spike_ready_ = false;  // the window is long enough for the spike test
  bool spike_gyro_ = false;   // ... and its gyroscope channels count
  std::uint64_t rejected_ = 0;
  std::vector<Slot> ring_;
  PoseMonitorOptions opt_;
  PoseFeedback fb_;
};

// ------------------------------------------------------------------ table level

/// Options of check_table_level().
struct TableLevelOptions {
  /// Largest slope of each table axis (x and y) that counts as level,
  /// radians; default 0.2 deg, what a calibration table needs.
  double tolerance_rad = 0.2 * kRadPerDeg;
  /// Largest tilt of the reference sensor's +z axis from the vertical that is
  /// accepted as "lying flat"; beyond it the check fails (the sensor is not
  /// +Z up, so "which side to raise" would be meaningless). Radians.
  double max_tilt_rad = 30.0 * kRadPerDeg;
};

/// The tilt of a table measured with a reference sensor lying flat on it
/// with +Z up. The table's axes are the sensor's x and y axes.
struct TableLevel {
  /// Unit up direction in the table (sensor) frame.
  Vec3 up = Vec3::UnitZ();
  /// Angle between the table normal (+z) and the vertical, radians.
  double tilt_rad = 0.0;
  /// Roll as in tilt.hpp, atan2(u_y, u_z): positive when the +y side is high.
  double roll_rad = 0.0;
  /// Pitch as in tilt.hpp, atan2(-u_x, hypot(u_y, u_z)): positive when the +x side is LOW.
  double pitch_rad = 0.0;
  /// Slope of the table's x axis: elevation of +x above the horizontal,
  /// radians; positive when the +x side is high.
  double x_slope_rad = 0.0;
  /// Slope of the table's y axis; positive when the +y side is high.
  double y_slope_rad = 0.0;
  /// The tolerance used, radians.
  double tolerance_rad = 0.0;
  /// |x_slope_rad| and |y_slope_rad| are both within the tolerance.
  bool level = false;
  /// Side to raise along x: +1 = raise the +x side, -1 = the -x side, 0 =
  /// within tolerance along x.
  int raise_x = 0;
  /// Side to raise along y: +1, -1 or 0, as raise_x.
  int raise_y = 0;
  /// From check_table_level_reversal(): the reference sensor's own tilt
  /// relative to its housing (x and y slopes it reads on a level table),
  /// radians; zero otherwise.
  double sensor_x_offset_rad = 0.0;
  /// See sensor_x_offset_rad.
  double sensor_y_offset_rad = 0.0;
  /// What to do, e.g. "raise the -x side by 0.35 deg (6.1 mm per m); y is level
  /// (+0.05 deg)" or "level within +/-0.20 deg (x +0.05 deg, y -0.12 deg)".
  std::string advice;
};

/// Checks the level of a table from the still accelerometer reading of a
/// reference sensor lying flat on it (+Z up). Any units.
/// @param accel_mean the still (window mean) reading, sensor frame
/// @param options tolerance and the flatness limit
/// @return the table tilt and advice, or ErrorCode::invalid_argument for a
///         zero or non-finite reading or bad options, ErrorCode::degenerate
///         when the sensor is not lying +Z up (tilt beyond max_tilt_rad)
Result<TableLevel> check_table_level(const Vec3& accel_mean, const TableLevelOptions& options = {});

/// check_table_level() of a monitor's window; fails (ErrorCode::degenerate)
/// when the reference sensor is not still or the window holds abnormal
/// values.
/// @param reference the feedback of the reference sensor's monitor
/// @param options tolerance and the flatness limit
/// @return the table tilt, or an error saying why it cannot be judged
Result<TableLevel> check_table_level(const PoseFeedback& reference,
                                     const TableLevelOptions& options = {});

/// The reversal method: the table tilt free of the reference sensor's own
/// mounting error. Measure once, turn the sensor 180 deg about its z axis on
/// the same spot, measure again. To first order in the (small) angles the
/// table slopes are half the difference of the two readings' slopes and
/// the sensor's offset is half their sum. The table axes are those of the
/// first placement.
/// @param accel_first still reading in the first placement
/// @param accel_turned still reading after turning the sensor 180 deg about z
/// @param options tolerance and the flatness limit
/// @return the table tilt with `sensor_*_offset_rad` set, or an error as
///         check_table_level()
Result<TableLevel> check_table_level_reversal(const Vec3& accel_first, const Vec3& accel_turned,
                                              const TableLevelOptions& options = {});

}  // namespace imucal
