/// @file report_html.hpp
/// @brief The calibration report page of the example tools (`imucal report`,
///        `imucal calibrate --report`, `imucal session --report`, `imucal-ble
///        calibrate --report`): one self-contained HTML file (inline SVG and
///        CSS; no script, no font or anything else from the network; printable)
///        with the recording over time (raw and calibrated, poses shaded), the
///        per-pose residuals |a| - g before and after with the reference tool's
///        parameter table, the pose directions on two hemispheres, the
///        parameters with their 1-sigma, the warnings, and the Allan deviation
///        with the noise model.
///
/// A caller fills a ReportInput with what it has: the raw Recording (or
/// none), the calibration blocks, the still intervals or captured poses with
/// their labels, the method's parameters and uncertainties, coverage,
/// warnings, noise model. Statistics the page shows are computed with the
/// library (block_stats(), TriadCalibration::apply(), legacy_axis_angle(),
/// axis_angle_to_vertical()); nothing is re-derived here.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "imucal/allan.hpp"
#include "imucal/calibration_io.hpp"
#include "imucal/ellipsoid.hpp"
#include "imucal/ferraris.hpp"
#include "imucal/gram_schmidt.hpp"
#include "imucal/gyro_multi_position.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/noise_model.hpp"
#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/session.hpp"
#include "imucal/six_position.hpp"
#include "imucal/statistics.hpp"
#include "imucal/still.hpp"

namespace imucal::examples {

/// What a shaded stretch of the time plots is.
enum class ReportSpanKind {
  pose,      ///< a still pose used by the calibration (green)
  turn,      ///< a turn (Ferraris) used by the calibration (blue)
  still,     ///< a still interval found but not used as a pose (grey)
  rejected,  ///< a still interval or capture that was rejected (red)
};

/// A labelled stretch of the recording, seconds on its time axis.
struct ReportSpan {
  double t_begin_s = 0.0;
  double t_end_s = 0.0;
  std::string label;  ///< e.g. "+X up", "pose 3", "turn z", "rejected: moved"
  ReportSpanKind kind = ReportSpanKind::pose;
};

/// One still pose of the calibration: a row of the reference tool's table and
/// a pair of bars. Its samples are `samples` of the recording when given,
/// else the samples with t_begin_s <= t <= t_end_s; without a recording (or
/// with no sample there) `raw` must be given, and the calibrated statistics
/// then show the mean only (the calibration of the mean).
struct ReportPose {
  std::string label;                      ///< "+X up", "pose 4", ...
  std::optional<SampleRange> samples;     ///< [begin, end) of the recording
  double t_begin_s = 0.0, t_end_s = 0.0;  ///< seconds (the span, and the samples when not given)
  std::optional<BlockStats> raw;  ///< raw accelerometer statistics (empty: from the samples)
};

/// A parameter of the calibration, one value per component, with its
/// 1-sigma when the method gives one.
struct ReportParameter {
  std::string name;            ///< "accelerometer bias b", "S row 1", "scale K", ...
  std::string unit;            ///< "raw", "ppm", "deg", "" ...
  std::vector<double> values;  ///< usually 3 (x, y, z)
  std::vector<double> sigmas;  ///< 1-sigma of each value; empty = not given by the method
  std::string sigma_unit;      ///< unit of the sigmas when it differs from `unit` ("ppm")
};

/// Directions drawn on the two hemispheres (upper z >= 0, lower z < 0;
/// Lambert equal-area, seen from +z and from -z).
struct ReportSphere {
  std::string title;             ///< "accelerometer pose directions (calibrated)"
  std::vector<Vec3> directions;  ///< any length (normalised for drawing); non-finite ones left out
  std::optional<double> coverage;  ///< the fit's coverage figure, 0..1 (empty = none reported)
  std::string coverage_text;       ///< how the fit states it, e.g. "coverage 0.64, 8 of 8 octants"
  /// More directions are thinned evenly to this many (each dot has a tooltip up to 300).
  std::size_t max_points = 800;
};

/// The noise of one sensor: its model (N, B, K per axis) and, when
/// available, the Allan deviation curves it was read from.
struct ReportNoise {
  std::string sensor;                    ///< "gyroscope", "accelerometer", ...
  NoiseModel model;                      ///< the figures (estimate_noise() or a calibration file)
  std::optional<AllanDeviation> curves;  ///< the curves (same channels as model.axes)
};

/// Everything the page shows. Fill what you have; empty parts are left out
/// (a section says what is missing when that is useful).
struct ReportInput {
  std::string title = "imucal calibration report";
  std::string method;       ///< the method, e.g. "six-position", "session multi-position"
  std::string input_path;   ///< the recording's file ("" = live / none)
  std::string output_path;  ///< the calibration file written ("" = none)
  /// The raw samples (not owned; may be null). Time plots of accel, gyro and
  /// mag when present; the pose statistics come from them.
  const Recording* recording = nullptr;
  /// The recording's t_s are sample indices (a file without a time column,
  /// CsvReadInfo::time_from_index): the time axes say "sample index".
  bool time_is_sample_index = false;
  /// The calibration: the accelerometer block calibrates the accelerometer
  /// plots and the poses; the gyroscope (with its g-sensitivity) and
  /// magnetometer blocks their plots. Blocks may be absent.
  CalibrationFile calibration;
  /// Gravity in the raw accelerometer units, for the "before" bars
  /// (|m - b| - input_gravity); 0 = not known: the bars are then relative to
  /// the mean |m - b| of the poses, and the chart says so.
  double input_gravity = 0.0;
  std::string raw_accel_unit = "raw";  ///< unit of the raw accelerometer, for axis titles
  std::string raw_gyro_unit = "raw";   ///< unit of the raw gyroscope
  std::string raw_mag_unit = "raw";    ///< unit of the raw magnetometer
  std::vector<ReportSpan> spans;       ///< shaded on the time plots
  std::vector<ReportPose> poses;       ///< bars and the parameter table
  std::vector<ReportParameter> parameters;
  std::vector<ReportSphere> spheres;
  std::vector<ReportNoise> noise;
  std::vector<std::string> notes;     ///< lines about the run (still detection, solver, ...)
  std::vector<std::string> warnings;  ///< shown in a box at the top
  std::size_t plot_columns = 500;     ///< decimation: points per line are at most twice this
};

/// The parameters of a calibration block without uncertainties: the rows of
/// S and the bias (and K_ga for a gyroscope), named after `block`.
std::vector<ReportParameter> block_parameters(const std::string& block,
                                              const CalibrationBlock& value);

/// The parameters of a method's result with the 1-sigma it gives (for
/// ReportInput::parameters). The names say the triad ("accelerometer S row 1").
std::vector<ReportParameter> gram_schmidt_parameters(const GramSchmidtResult& g);
std::vector<ReportParameter> six_position_parameters(const SixPositionResult& s);
std::vector<ReportParameter> multi_position_parameters(const MultiPositionResult& f);
/// @param block "accelerometer" or "magnetometer"
std::vector<ReportParameter> ellipsoid_parameters(const EllipsoidFit& f, const std::string& block);
/// The gyroscope of a Ferraris calibration (S, b, K_ga with their 1-sigma).
std::vector<ReportParameter> ferraris_gyro_parameters(const FerrarisResult& f);
/// The gyroscope of a multi-position calibration (S, b with their 1-sigma).
std::vector<ReportParameter> gyro_multi_position_parameters(const GyroMultiPositionResult& g);

/// The sphere of a multi-position fit: the pose means calibrated by the fit,
/// with the coverage, octants and distinct directions it reports.
ReportSphere multi_position_sphere(const MultiPositionResult& f,
                                   const std::vector<Vec3>& raw_means);

/// Adds a still detection to a report: the intervals that are not among
/// `used` (the poses, already in the report) as grey "still" spans, the
/// rejected ones as red spans with their reason, and a note on the window and
/// thresholds.
/// @param in the report
/// @param d the detection
/// @param rec the recording it ran on (for the times of rejected intervals)
/// @param used the sample ranges of the poses
void add_still_detection(ReportInput& in, const StillDetection& d, const Recording& rec,
                         const std::vector<SampleRange>& used);

/// Fills the poses, spans, parameters (with the 1-sigma the method gives),
/// sphere (multi-position) and warnings of a finished CalibrationSession's
/// result, and the calibration's accelerometer (and Ferraris gyroscope)
/// block. The recording, paths and noise are the caller's.
/// @param in the report to fill (appended to)
/// @param r the session's result
void add_session_result(ReportInput& in, const SessionResult& r);

/// The HTML page.
/// @return the page, or ErrorCode::invalid_argument when a pose has neither
///         samples in the recording nor `raw` statistics (naming the pose).
Result<std::string> build_report_html(const ReportInput& in);

/// Builds the page and writes it with write_file_atomic() (a regular file is
/// replaced whole; see output_file.hpp). The caller checks the path first
/// (check_output_is_not_input()).
/// @param path the HTML file
/// @param option how the user named it ("--report", "--output"), for messages
/// @return success or the error, prefixed with `option`
Status write_report_html(const std::string& path, const std::string& option, const ReportInput& in);

}  // namespace imucal::examples
