/// @file sim.hpp
/// @brief Deterministic simulator of a wearable IMU (accelerometer +
///        gyroscope) that is held still in a sequence of orientations and
///        rotated smoothly between them: the source of the test fixtures and
///        benchmarks.
///
/// Frames: the *sensor* frame is the chip's (right-handed); the *housing*
/// frame is the box the chip sits in (`SimSensor::mounting` maps sensor to
/// housing); the *world* frame has z pointing up. A still accelerometer reads
/// specific force, `+gravity` along the axis pointing up.
///
/// Signal model of one sample at nominal time t:
///  - `f_sensor(t) = (R_hw(t) * M)^T * ((0, 0, gravity) + a_lin(t))` (calibrated units),
///  - `w_sensor(t) = M^T * w_housing(t)` (deg/s),
///  - `accel_raw = accel.S^-1 * f_sensor + accel.b + noise`, then quantised to
///    `accel_lsb` and clipped to `±accel_full_scale`,
///  - `gyro_raw = gyro.S^-1 * w_sensor + gyro.b + K_ga * f_sensor + noise`
///    (`K_ga` = `SimSensor::gyro_g_sensitivity`), then quantised to
///    `gyro_lsb` and clipped to `±gyro_full_scale`,
/// with `R_hw` the housing-to-world rotation and `M` the mounting rotation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// The simulated sensor: its true calibration, noise, mounting and output
/// format. Everything the calibration methods should recover lives here.
struct SimSensor {
  /// The TRUE accelerometer calibration: `raw = accel.S^-1 * f + accel.b`,
  /// so that `accel.apply(raw)` gives back the specific force `f`.
  TriadCalibration accel;
  /// White noise added to each raw accelerometer axis, in raw (output) units
  /// per sqrt(Hz); the per-sample standard deviation is
  /// `accel_noise_density * sqrt(rate_hz)`.
  double accel_noise_density = 0.0;
  /// The TRUE gyroscope calibration: `raw = gyro.S^-1 * w_dps + gyro.b`.
  TriadCalibration gyro;
  /// White noise of each raw gyroscope axis, raw units per sqrt(Hz)
  /// (per-sample sigma = `gyro_noise_density * sqrt(rate_hz)`).
  double gyro_noise_density = 0.0;
  /// The TRUE g-sensitivity of the gyroscope: raw gyroscope units added per
  /// calibrated unit of specific force (`K_ga` of Ferraris et al.; the raw
  /// gyroscope reads `... + K_ga * f_sensor`). Zero = none.
  Mat3 gyro_g_sensitivity = Mat3::Zero();
  /// Rotation from the sensor frame to the housing frame
  /// (`v_housing = mounting * v_sensor`): the chip sits tilted in its box.
  Mat3 mounting = Mat3::Identity();
  /// Magnitude of the true specific force at rest, in calibrated units
  /// (1 for g, kStandardGravity_mps2 for m/s^2).
  double gravity = 1.0;
  /// Accelerometer saturation: raw values are clipped to ±accel_full_scale
  /// (raw units); 0 = no saturation.
  double accel_full_scale = 0.0;
  /// Gyroscope saturation, raw units; 0 = no saturation.
  double gyro_full_scale = 0.0;
  /// Quantisation step of the raw accelerometer output (raw = lsb *
  /// round(raw / lsb)); 0 = none.
  double accel_lsb = 0.0;
  /// Quantisation step of the raw gyroscope output; 0 = none.
  double gyro_lsb = 0.0;
  /// Value of the (constant) temperature channel, degrees Celsius.
  double temp_C = 25.0;
  /// When true the recording has a temperature channel holding `temp_C`.
  bool with_temp = false;
};

/// One orientation of the housing in a simulated recording: still for
/// `still_s` seconds, then a rotation to the next pose's orientation that
/// lasts `move_s` seconds. The move of the last pose is ignored.
///
/// With `spin_angle_rad != 0` the pose has a *spin* between its still period
/// and its move, as the rotations of a Ferraris calibration: the housing
/// turns by `spin_angle_rad` (signed, right-handed; any size, 2 pi for a
/// full turn) about the housing-fixed axis `spin_axis_housing` in `spin_s`
/// seconds (minimum-jerk profile as for moves), then holds still for
/// `still_after_spin_s` seconds in the turned orientation, from which the
/// move to the next pose starts.
struct SimPose {
  /// Housing orientation while still: `v_world = housing_to_world * v_housing`.
  Mat3 housing_to_world = Mat3::Identity();
  /// Time held still, seconds (rounded to whole samples).
  double still_s = 0.0;
  /// Duration of the move to the next pose, seconds (rounded to whole samples).
  double move_s = 0.0;
  /// Axis of the spin in the housing frame (need not be unit; ignored
  /// without a spin).
  Vec3 spin_axis_housing = Vec3::UnitX();
  /// Signed spin angle, radians; 0 = no spin.
  double spin_angle_rad = 0.0;
  /// Duration of the spin, seconds (rounded to whole samples; > 0 with a spin).
  double spin_s = 0.0;
  /// Time held still after the spin, seconds (rounded to whole samples).
  double still_after_spin_s = 0.0;
};

/// Options of `simulate()` that are not properties of the sensor.
struct SimOptions {
  /// Sample rate, Hz.
  double rate_hz = 100.0;
  /// Seed of every random quantity (noise, jitter, disturbances).
  std::uint64_t seed = 1;
  /// Timestamp of the first sample, seconds.
  double t0_s = 0.0;
  /// Timestamp error: each timestamp is moved by a uniform random amount in
  /// [-timestamp_jitter_s, +timestamp_jitter_s] (the signal is still sampled
  /// at the nominal instant). Must be below half the sample period.
  double timestamp_jitter_s = 0.0;
  /// Whether the recording has a gyroscope channel.
  bool with_gyro = true;
  /// RMS (per world axis, over a move) of a linear-acceleration disturbance
  /// added to the specific force during moves, in calibrated units. Each move
  /// draws a random world vector `a` (per-axis sigma `move_accel_rms`) and
  /// adds `a * sqrt(2) * sin(2 pi tau)` (tau in [0, 1] along the move; zero at
  /// both ends, zero net velocity change). 0 = none.
  double move_accel_rms = 0.0;
  /// Samples to leave out, as half-open ranges [first, second) of indices
  /// into the full (undropped) sequence; they make timestamp gaps.
  std::vector<std::pair<std::size_t, std::size_t>> drop_ranges;
};

/// Ground truth of one still segment of a simulated recording.
struct SimInterval {
  /// First sample of the segment (index into `SimResult::recording`).
  std::size_t begin = 0;
  /// One past the last sample of the segment.
  std::size_t end = 0;
  /// Index of the pose (into the `poses` given to simulate()).
  std::size_t pose = 0;
  /// True specific force in the sensor frame, calibrated units
  /// (length `SimSensor::gravity`).
  Vec3 specific_force = Vec3::Zero();
  /// Noise-free raw accelerometer reading expected while still, before
  /// quantisation and clipping: `accel.S^-1 * specific_force + accel.b`.
  Vec3 accel_raw_expected = Vec3::Zero();
  /// Noise-free raw gyroscope reading while still (`gyro.b`).
  Vec3 gyro_raw_expected = Vec3::Zero();
};

/// Ground truth of one move between two still poses.
struct SimMove {
  /// First sample of the move (index into `SimResult::recording`).
  std::size_t begin = 0;
  /// One past the last sample of the move.
  std::size_t end = 0;
  /// The pose the move starts from (it ends at pose `from_pose + 1`).
  std::size_t from_pose = 0;
  /// Rotation angle of the move, radians, in [0, pi].
  double angle_rad = 0.0;
  /// Unit rotation axis in the sensor frame (constant during the move;
  /// zero when angle_rad == 0).
  Vec3 axis_sensor = Vec3::Zero();
  /// Duration of the motion, seconds: from the last still sample before it to
  /// the first still sample after it, i.e. `(end - begin + 1) / rate_hz` for a
  /// move without dropped samples.
  double duration_s = 0.0;
};

/// A simulated recording and its ground truth.
struct SimResult {
  /// The samples (accel, gyro when `with_gyro`, temperature when `with_temp`).
  Recording recording;
  /// The still segments, one per pose with at least one (kept) still sample,
  /// in time order. Indices refer to `recording` (after dropping samples).
  std::vector<SimInterval> still;
  /// The moves, one per pose transition with at least one (kept) sample.
  std::vector<SimMove> moves;
  /// The spins (SimPose::spin_angle_rad), in time order, each with at least
  /// one kept sample. For a spin `from_pose` is the pose it belongs to,
  /// `angle_rad` the SIGNED angle about `axis_sensor` (any size) and
  /// `axis_sensor` the unit spin axis in the sensor frame.
  std::vector<SimMove> spins;
};

/// A housing-to-world rotation that points housing axis `axis` (0 = x,
/// 1 = y, 2 = z), with sign `sign` (+1 or -1), up (world +z). It is the
/// minimal rotation `pose_from_up(sign * e_axis)`; for -Z up that is the
/// 180-degree rotation about the x axis.
/// @param axis housing axis, 0, 1 or 2
/// @param sign +1 or -1
/// @return the rotation; a matrix of NaN when axis or sign is invalid (which
///         simulate() rejects, naming the pose)
Mat3 pose_axis_up(int axis, int sign);

/// The minimal rotation (about an axis perpendicular to both) that turns the
/// housing direction `up_in_housing` to world up (+z). When the direction is
/// (anti)parallel to -z the rotation is 180 degrees about the x axis.
/// @param up_in_housing the housing direction to point up; need not be unit
/// @return the housing-to-world rotation; NaN when the vector is zero or not finite
Mat3 pose_from_up(const Vec3& up_in_housing);

/// The three poses of a Gram-Schmidt style calibration: +X, +Y, +Z up, in
/// that order (each `pose_axis_up(axis, +1)`). With these minimal rotations
/// the move +X -> +Y turns 120 degrees and +Y -> +Z 90 degrees.
/// @param still_s time still in each pose, seconds
/// @param move_s duration of each move, seconds
/// @return the three poses
std::vector<SimPose> gram_schmidt_poses(double still_s, double move_s);

/// The Ferraris procedure (Ferraris et al. 1995, as imucal records it): the
/// six poses of six_position_poses() in the order +x, -x, +y, -y, +z, -Z up,
/// then a spin of `spin_angle_rad` about housing x with +X up, about y with +y
/// up and about z with +Z up, each held still `still_s` before and after.
/// @param still_s time still in each pose and around each spin, seconds
/// @param move_s duration of each move, seconds
/// @param spin_s duration of each spin, seconds
/// @param spin_angle_rad signed spin angle, radians (2 pi: one turn)
/// @return the nine poses (six still poses, then three with a spin)
std::vector<SimPose> ferraris_poses(double still_s, double move_s, double spin_s,
                                    double spin_angle_rad);

/// The six poses of the classic six-position test: +x, -x, +y, -y, +z, -Z up,
/// in that order (each `pose_axis_up(axis, sign)`).
/// @param still_s time still in each pose, seconds
/// @param move_s duration of each move, seconds
/// @return the six poses
std::vector<SimPose> six_position_poses(double still_s, double move_s);

/// `n` well-spread orientations: the up directions are a Fibonacci sphere
/// (evenly spread over the sphere, consecutive points far apart in
/// azimuth), turned by one random rotation, and each pose gets a random yaw
/// about world z. Deterministic for a seed.
/// @param n number of poses
/// @param seed random seed (mt19937_64)
/// @param still_s time still in each pose, seconds
/// @param move_s duration of each move, seconds
/// @return the poses
std::vector<SimPose> random_poses(std::size_t n, std::uint64_t seed, double still_s, double move_s);

/// The error budget of a population of MPU-6050 class sensors, for
/// random_mpu6050(). The defaults are the population of the accuracy tests and
/// benchmarks: +-2 g range (16384 LSB/g), bias up to 50 mg, scale error up to
/// 3 %, non-orthogonality up to 2 deg, the chip turned in its housing by up to
/// 1 deg, 400 ug/sqrt(Hz) of noise (the datasheet figure), 1-count
/// quantisation, clipping at +-32767 counts.
struct Mpu6050Population {
  /// Accelerometer sensitivity, counts per g.
  double lsb_per_g = 16384.0;
  /// Each bias component is uniform in +-max_bias_g, g.
  double max_bias_g = 0.050;
  /// Each axis's scale is uniform in 1 +- max_scale_error (fraction).
  double max_scale_error = 0.03;
  /// Each of the three non-orthogonality angles is uniform in +-this, degrees.
  double max_nonorthogonality_deg = 2.0;
  /// The output rotation (chip in its housing) turns by an angle uniform in
  /// [0, max_misalignment_deg] about a uniformly random axis, degrees.
  double max_misalignment_deg = 1.0;
  /// When true the output rotation is uniformly random over all rotations
  /// instead (the frame of the calibrated output is then arbitrary, as for
  /// multi-position calibration); max_misalignment_deg is ignored.
  bool random_output_rotation = false;
  /// Accelerometer noise density, g per sqrt(Hz).
  double noise_density_g = 400e-6;
  /// Quantisation step of the raw output, counts (0 = none).
  double lsb = 1.0;
  /// Clipping of the raw output, counts (0 = none).
  double accel_full_scale = 32767.0;
  /// When true the gyroscope is drawn as well (after the accelerometer, from
  /// the same generator): gyro_lsb_per_dps, a bias uniform in
  /// +-max_gyro_bias_dps, gyro_noise_density_dps of noise, the same
  /// quantisation and clipping. When false the gyroscope is ideal (S = I, b = 0, no noise).
  bool with_gyro = false;
  /// Gyroscope sensitivity, counts per deg/s (131 at +-250 deg/s).
  double gyro_lsb_per_dps = 131.0;
  /// Each gyroscope bias component is uniform in +-this, deg/s.
  double max_gyro_bias_dps = 2.0;
  /// Gyroscope noise density, deg/s per sqrt(Hz).
  double gyro_noise_density_dps = 0.005;
};

/// Draws one sensor of a population (Mpu6050Population): the TRUE
/// accelerometer calibration `S = R T K` with K = diag(1 / (lsb_per_g (1 + e_j))),
/// T upper unit-triangular with `T(0,1), T(0,2), T(1,2) = tan(angle_j)` (imu_tk
/// form) and R the output rotation, and `b_j = max_bias_g lsb_per_g u_j`;
/// every e_j, angle_j, u_j uniform within its budget. The draws, in this order
/// from `rng`: the 3 angles, the 3 scales, the rotation (a normal 3-vector for
/// the axis and a uniform for the angle, or a normal 4-vector quaternion for a
/// random rotation), the 3 biases, then (with_gyro) the 3 gyroscope biases.
/// The mounting is the identity (the misalignment is part of S).
/// @param rng the generator (advanced by the draws)
/// @param population the error budget
/// @return the simulated sensor with its true calibration
SimSensor random_mpu6050(std::mt19937_64& rng, const Mpu6050Population& population = {});

/// Zero of a raw unsigned 16-bit output: the count an axis reads at 0 g.
inline constexpr double kUnsignedZeroCounts = 32768.0;

/// Counts per g of the raw unsigned accelerometer output of the best-known
/// open-source calibration tool's sample data (about 4065).
inline constexpr double kUnsignedCountsPerG = 4065.0;

/// A sensor whose accelerometer and gyroscope output raw unsigned 16-bit
/// counts with the zero at `zero_counts` (a 16-bit ADC read without sign, as
/// many logging boards write it): an MPU-6050 class error budget
/// (random_mpu6050() with `lsb_per_g = counts_per_g`, a 50 mg bias, 3 % scale,
/// 2 deg non-orthogonality, 1-count quantisation, no clipping) whose
/// accelerometer and gyroscope biases are then moved by `zero_counts` on
/// every axis. The zero offset is several g (32768 counts = 8 g at 4065
/// counts per g), so the raw readings of every pose point nearly the same
/// way from the origin: only their differences carry the orientation.
/// @param rng the generator (advanced as by random_mpu6050())
/// @param counts_per_g accelerometer counts per g (> 0)
/// @param zero_counts the count of a zero reading, every axis
/// @param gyro_counts_per_dps gyroscope counts per deg/s (> 0)
/// @return the sensor; its `accel.b` and `gyro.b` hold the offset
SimSensor unsigned_counts_sensor(std::mt19937_64& rng, double counts_per_g = kUnsignedCountsPerG,
                                 double zero_counts = kUnsignedZeroCounts,
                                 double gyro_counts_per_dps = 131.0);

/// Poses of a hand-held multi-position session in the style of that tool's
/// sample data: a long still start (the tool takes its gyroscope bias there),
/// then `n - 1` further poses, each held still for `still_s` and reached by a
/// hand rotation of `move_s`. The orientations are random_poses(n, seed)
/// (well spread, consecutive ones far apart). With the defaults, 41 poses over
/// 502 s (50 + 40 x 6 s still, 40 x 5.3 s moving; 50 200 samples at 100 Hz).
/// @param n number of poses (the first included)
/// @param seed random seed of the orientations
/// @param first_still_s time still in the first pose, seconds
/// @param still_s time still in each further pose, seconds
/// @param move_s duration of each hand rotation, seconds
/// @return the poses
std::vector<SimPose> hand_held_poses(std::size_t n = 41, std::uint64_t seed = 1,
                                     double first_still_s = 50.0, double still_s = 6.0,
                                     double move_s = 5.3);

/// Simulates a recording of `sensor` held in the `poses` in turn.
///
/// Timeline: pose k contributes `round(still_s * rate_hz)` still samples and
/// then (except the last pose) `round(move_s * rate_hz)` move samples. The
/// motion runs from the last still sample of pose k to the first still sample
/// of pose k+1 along the geodesic (slerp) between the two orientations, with
/// the minimum-jerk angle profile `10 tau^3 - 15 tau^4 + 6 tau^5`, so angular
/// velocity and acceleration are zero at both ends; move sample j of n sits at
/// `tau = (j + 1) / (n + 1)`. Sample i has the nominal timestamp
/// `t0_s + i / rate_hz` (plus jitter), and dropped samples are removed last,
/// so dropping never changes the other samples. The same seed gives a
/// bit-identical result; each random stream (accel noise, gyro noise, jitter,
/// disturbance) has its own generator, so e.g. `with_gyro` does not change the
/// accelerometer noise.
///
/// @param sensor the simulated sensor
/// @param poses the orientations, at least one
/// @param options sample rate, seed, timing and channel options
/// @return the recording with its ground truth, or an invalid_argument error
///         naming the field (and pose index) that is out of its domain
Result<SimResult> simulate(const SimSensor& sensor, const std::vector<SimPose>& poses,
                           const SimOptions& options = {});

}  // namespace imucal
