/// @file ferraris.hpp
/// @brief The whole-IMU Ferraris calibration (Ferraris, Grimaldi, Parvis,
///        Sensors and Materials 1995; as imucal's FerrarisCalibration):
///        accelerometer from six still poses, gyroscope bias and g-sensitivity
///        from the same poses, gyroscope scale and misalignment from one
///        rotation of known angle about each axis.
///
/// Sections x_p, x_a, y_p, y_a, z_p, z_a (still, axis up / down) and x_rot,
/// y_rot, z_rot (a turn of known angle about each axis), imucal's names.
/// @see @ref derivation_ferraris (the procedure and the equations).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/recording.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/result.hpp"
#include "imucal/six_position.hpp"
#include "imucal/statistics.hpp"
#include "imucal/still.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Number of sections of a Ferraris session: six still poses, three rotations.
inline constexpr std::size_t kFerrarisSections = 9;

/// Name of section i in imucal's order: "x_p", "x_a", "y_p", "y_a", "z_p",
/// "z_a", "x_rot", "y_rot", "z_rot"; "?" out of range.
/// @param i section index 0..8
/// @return the static name
const char* ferraris_section_name(std::size_t i) noexcept;

/// The nine sections of a Ferraris session as sample ranges [begin, end) of
/// a recording, in the order of ferraris_section_name(): the still poses
/// +X, -X, +Y, -Y, +Z, -Z up (the order of six_position.hpp), then the
/// rotations about x, y and z.
struct FerrarisSections {
  std::array<SampleRange, kFerrarisSections> range{};  ///< [begin, end) per section
};

/// Options of the Ferraris calibration.
struct FerrarisOptions {
  /// The accelerometer half: gravity (the magnitude of the calibrated
  /// accelerometer at rest: 1 = g, 9.81 = imucal's m/s^2) and the pose
  /// checks. Its gravity is also the g of K_ga (Eq. 9).
  SixPositionOptions accel;
  /// The expected signed angle of each rotation about its axis, radians,
  /// right-handed (positive = counter-clockwise seen from the tip of the axis
  /// pointing up). 2 pi by default; 4 pi for a turntable's two turns; imucal's
  /// default is -2 pi (clockwise).
  double rotation_angle_rad = 2.0 * kPi;
  /// Unit of the calibrated gyroscope output: rad/s or deg/s (not counts).
  GyroUnit gyro_output_unit = GyroUnit::rad_per_s;
  /// > 0: the sample rate, Hz; rotations are integrated as imucal does, as
  /// the sum of the samples divided by the rate. 0: from the timestamps
  /// (each sample weighted by half the time between its neighbours), and a
  /// timestamp gap inside a rotation is an error.
  double rate_hz = 0.0;
  /// A rotation whose measured sense is opposite to rotation_angle_rad turns
  /// the calibrated axis around (R_g(j, j) < 0), which is almost always a
  /// rotation made the wrong way: an error unless this is set (imucal accepts
  /// it: its example session has all three reversed).
  bool allow_reversed_rotation = false;
  /// Nominal gyroscope sensitivity, raw units per rad/s (e.g. 131 * 180 / pi
  /// for an MPU-6050 at +-250 deg/s; 1 when the input is already rad/s);
  /// 0 = unknown. When known, each rotation's angle is checked against
  /// rotation_angle_rad (angle_tolerance) and reported in degrees.
  double nominal_gyro_sensitivity = 0.0;
  /// With nominal_gyro_sensitivity: a rotation whose nominal angle is off the
  /// expected one by more than this fraction is an error (with the default,
  /// a full turn short or long by 36 deg). Without it, a rotation whose turn
  /// about its axis (in raw units) is less than (1 - 2 angle_tolerance) times
  /// the largest of the three is an error (the sensitivities of one chip's
  /// axes differ by a few percent, not by 20 %).
  double angle_tolerance = 0.1;
  /// A rotation whose integrated raw angular motion points farther than this
  /// from its sensor axis is an error (a turn about the wrong axis, or a
  /// pose that was not level), degrees.
  double max_off_axis_deg = 20.0;
  /// Raw gyroscope |value| at or above which a sample is saturated; a
  /// saturated sample in a rotation is an error (turn slower). 0 = off.
  double gyro_full_scale = 0.0;
  /// Still detection used to find the sections when none are given.
  StillOptions still;
  /// A still section shorter than this is reported in the warnings, seconds
  /// (needs timestamps or rate_hz).
  double min_pose_s = 2.0;
};

/// What the calibration needs of one turn: the integrals of the raw readings
/// over it (a live session accumulates them sample by sample; the recording
/// version sums the samples of a section).
struct FerrarisTurn {
  Vec3 gyro_integral = Vec3::Zero();   ///< integral of the raw gyroscope, raw units * s
  Vec3 accel_integral = Vec3::Zero();  ///< integral of the raw accelerometer, raw units * s
  double duration_s = 0.0;             ///< integral of dt, seconds (> 0)
  double sum_dt2 = 0.0;                ///< sum of dt^2 (the white noise of the integral), s^2
  /// How messages name the turn, e.g. "the x_rot section (samples 6770-7092)";
  /// empty: "the turn about x".
  std::string label;
};

/// One rotation of a Ferraris session as measured.
struct FerrarisRotation {
  /// The samples of the rotation, [begin, end).
  SampleRange range{};
  /// The sensor axis it turned about (0 = x, 1 = y, 2 = z).
  int axis = 0;
  /// `W(:, axis)`: the integral of (raw_g - b_g - K_ga a) over the rotation,
  /// raw gyroscope units times seconds.
  Vec3 integral_raw = Vec3::Zero();
  /// Angle between integral_raw and the sensor axis, degrees (0 for a turn
  /// exactly about the axis; includes the chip's own misalignment).
  double off_axis_deg = 0.0;
  /// With FerrarisOptions::nominal_gyro_sensitivity: the signed angle the
  /// turn measures with the nominal sensitivity, degrees; empty otherwise.
  std::optional<double> nominal_angle_deg;
  /// Duration of the rotation, seconds.
  double duration_s = 0.0;
  /// 1-sigma of the integral from the gyroscope's white noise (the still
  /// sections' standard deviation) and from the bias uncertainty, per axis,
  /// raw units times seconds.
  Vec3 integral_sigma = Vec3::Zero();
};

/// Result of the Ferraris calibration.
struct FerrarisResult {
  /// The accelerometer half: the closed-form six-position calibration of the
  /// six still sections' accelerometer statistics (with uncertainties).
  SixPositionResult accel;
  /// The gyroscope: `omega = gyro.triad.S (raw - gyro.triad.b -
  /// gyro.g_sensitivity a)` with a = accel.calibration applied to the
  /// accelerometer, in gyro_output_unit.
  GyroCalibration gyro;
  /// The gyroscope in imucal's form: K_g (diagonal), R_g (rows of unit
  /// length) and b_g.
  FerrarisForm gyro_ferraris;
  /// Unit of the calibrated gyroscope.
  GyroUnit gyro_output_unit = GyroUnit::rad_per_s;
  /// 1-sigma of the gyroscope bias from the still sections' noise, raw units.
  Vec3 gyro_bias_sigma = Vec3::Zero();
  /// 1-sigma of each element of gyro.triad.S, from integral_sigma of the
  /// rotations propagated to first order (each W element independent; the
  /// bias's correlation between the rotations is ignored). It covers the
  /// noise only: an angle turned short by hand is a systematic error no
  /// statistic shows.
  Mat3 gyro_S_sigma = Mat3::Zero();
  /// 1-sigma of each element of K_ga, raw gyroscope units per calibrated
  /// accelerometer unit.
  Mat3 g_sensitivity_sigma = Mat3::Zero();
  /// The sections used.
  FerrarisSections sections;
  /// True when the sections were found by detect_ferraris_sections().
  bool sections_detected = false;
  /// The three rotations, x, y, z.
  std::array<FerrarisRotation, 3> rotations{};
  /// Gyroscope means of the six still sections, raw units, pose order.
  std::array<Vec3, kSixPositionPoses> gyro_pose_means{};
  /// Reversed rotations (with allow_reversed_rotation), short sections and
  /// the like; the accelerometer's own warnings are in accel.warnings.
  std::vector<std::string> warnings;
};

/// The Ferraris calibration of a recording with known sections.
/// @param recording accelerometer and gyroscope samples (raw units); must
///        pass Recording::validate()
/// @param sections the nine sections
/// @param options angle, units, integration and checks
/// @return the calibration, or: ErrorCode::invalid_argument for bad options,
///         a recording without accelerometer or gyroscope, or a section out
///         of the recording, empty or reversed (naming it);
///         ErrorCode::degenerate for the six-position errors, a rotation with
///         fewer than 3 samples, a timestamp gap inside a rotation, a
///         saturated sample, a rotation about the wrong axis, a reversed
///         rotation, an angle far from the expected one (each naming the
///         section, its samples and the integrated angle), or singular W
Result<FerrarisResult> calibrate_ferraris(const Recording& recording,
                                          const FerrarisSections& sections,
                                          const FerrarisOptions& options = {});

/// The Ferraris calibration from statistics: the six still poses'
/// accelerometer and gyroscope statistics (order +X, -X, +Y, -Y, +Z, -Z up)
/// and the integrals of the three turns (x, y, z). The equations are those of
/// @ref derivation_ferraris with `W(:, j) = gyro_integral - b_g T - K_ga S_a
/// (accel_integral - b_a T)`, which equals the integral of
/// `raw_g - b_g - K_ga a` over the turn. FerrarisRotation::range stays empty.
/// @param accel accelerometer statistics of the six still poses, raw units
/// @param gyro gyroscope statistics of the same samples, raw units
/// @param turns the three turns, about x, y and z
/// @param options angle, units and checks (rate_hz, gyro_full_scale, still
///        and min_pose_s are not used: they concern samples)
/// @return the calibration, or the errors of the recording version that do
///         not concern samples (six-position, wrong axis, reversed, angle,
///         singular), naming the turn by its label
Result<FerrarisResult> calibrate_ferraris(const std::array<BlockStats, kSixPositionPoses>& accel,
                                          const std::array<BlockStats, kSixPositionPoses>& gyro,
                                          const std::array<FerrarisTurn, 3>& turns,
                                          const FerrarisOptions& options = {});

/// Finds the nine sections of a Ferraris session without labels, then
/// calibrates (calibrate_ferraris()). See detect_ferraris_sections().
/// @param recording accelerometer and gyroscope samples, raw units
/// @param options as above; options.still drives the still detection
/// @return the calibration with FerrarisResult::sections_detected set, or the
///         error of detect_ferraris_sections() or of calibrate_ferraris()
Result<FerrarisResult> calibrate_ferraris(const Recording& recording,
                                          const FerrarisOptions& options = {});

/// What detect_ferraris_sections() found, for reports.
struct FerrarisDetection {
  FerrarisSections sections;  ///< the nine sections
  /// One line per section saying what it is and why, e.g. "x_rot: samples
  /// 6770-7093 (3.2 s), turn about +x between two +X up stills (2 moves
  /// merged)".
  std::vector<std::string> report;
  StillDetection still;  ///< the still detection it ran on
};

/// Finds the sections of a Ferraris session. Still intervals come from
/// detect_still() (which uses the gyroscope, so a turn about the vertical
/// axis is motion); each is named by the canonical pose its accelerometer
/// mean points to (from pose_reference_zero(), so raw unsigned counts work),
/// and the longest of each pose is the still section. The motion between
/// two consecutive still intervals is integrated (gyroscope minus the
/// stills' mean); runs of motions whose bordering stills all have the same
/// pose and whose integrals point along that pose's vertical axis are one
/// rotation (a turn made in several parts). For each axis the rotation with
/// the largest turn about it is that axis's rotation section.
/// @param recording accelerometer and gyroscope samples
/// @param options still detection and the rotation checks
/// @return the sections and a report, or ErrorCode::degenerate naming the
///         poses or rotations that are missing (and what was found instead)
Result<FerrarisDetection> detect_ferraris_sections(const Recording& recording,
                                                   const FerrarisOptions& options = {});

/// Parses imucal's section list (`example_ferraris_session_list.json`): an
/// object with the nine section names, each `{"start": i, "end": j}` (sample
/// positions, end exclusive, as pandas' iloc).
/// @param text the JSON text
/// @param source_name the name used in messages
/// @return the sections, or an ErrorCode::parse error "source:line:column:
///         reason" naming a missing, unknown, duplicate or bad section
Result<FerrarisSections> parse_ferraris_sections_json(std::string_view text,
                                                      const std::string& source_name);

/// Reads a section list file (parse_ferraris_sections_json()).
/// @param path the file
/// @return the sections, or an ErrorCode::io or parse error
Result<FerrarisSections> load_ferraris_sections(const std::string& path);

/// The sections from a label column (imucal's annotated sessions: a "part"
/// column holding x_p, ..., z_rot). Every section name must label exactly one
/// run of rows; other labels are ignored.
/// @param runs the label runs in row order
/// @param source_name the file named in messages
/// @param option_name the CLI option named in messages (e.g. "--parts-column")
/// @return the sections, or ErrorCode::invalid_argument naming a missing
///         section or one split into several runs (with their lines)
Result<FerrarisSections> ferraris_sections_from_labels(const std::vector<LabelRun>& runs,
                                                       const std::string& source_name,
                                                       const std::string& option_name);

}  // namespace imucal
