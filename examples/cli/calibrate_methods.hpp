// `imucal calibrate` for the methods that need no table: six-position,
// multi-position and ellipsoid. Each prints (or emits as JSON) what it found,
// the parameters with their uncertainties and the residuals before and after.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "imucal/imucal.hpp"
#include "imucal_examples/report_html.hpp"

namespace imucal::cli {

/// Settings of `imucal calibrate` shared by every method.
struct MethodArgs {
  double gravity = 1.0;           ///< magnitude of calibrated output at rest
  double input_gravity = 0.0;     ///< gravity in raw units (0 = same as gravity)
  StillOptions still;             ///< still detection
  std::string channel = "accel";  ///< ellipsoid: accel or mag
  std::string target;             ///< ellipsoid: magnitude, or "mean" (Magneto's Hm)
  double reject_sigma = 0.0;      ///< ellipsoid: outlier rejection k (0 = off)
  bool json = false;
  // ferraris
  std::string sections;               ///< --sections: imucal section list (JSON); empty = not given
  std::string parts_column;           ///< --parts-column: the label column; empty = not given
  std::vector<LabelRun> label_runs;   ///< the labels read from --parts-column
  std::string input;                  ///< --input, for messages
  double rotation_angle_deg = 360.0;  ///< --rotation-angle-deg, signed
  std::string gyro_unit = "rad/s";    ///< --gyro-unit: rad/s or deg/s
  double gyro_counts_per_dps = 0.0;   ///< --gyro-sensitivity, 0 = unknown
  double gyro_full_scale = 0.0;       ///< --gyro-full-scale, 0 = off
  bool allow_reversed = false;        ///< --allow-reversed-rotation
};

/// The calibration a method produced, for saving.
struct MethodOutcome {
  TriadCalibration calibration;
  double magnitude = 1.0;                ///< the gravity / field magnitude it is scaled to
  std::string block = "accelerometer";   ///< accelerometer or magnetometer
  std::string output_unit;               ///< unit of the calibrated block ("" = not known)
  std::optional<CalibrationBlock> gyro;  ///< a gyroscope block too (ferraris)
  nlohmann::json report;                 ///< the machine-readable report (printed with --json)
  /// What the method gives the report page (--report): poses, spans,
  /// parameters with their 1-sigma, spheres, warnings, notes; the caller adds
  /// the recording, paths and calibration blocks.
  examples::ReportInput page;
};

/// The time of sample i of a recording (its last sample's past the end).
double sample_time(const Recording& rec, std::size_t i);

/// The error with the CLI option named where the library says "the gravity
/// in the input's units": "... (--input-gravity)".
Error with_input_gravity_option(const Error& e);

Result<MethodOutcome> run_six_position(const Recording& rec, const MethodArgs& a);
Result<MethodOutcome> run_multi_position(const Recording& rec, const MethodArgs& a);
/// Multi-position on the union of the still intervals of several recordings
/// (each detected in its own file); errors name the file. The gyroscope is
/// not calibrated (the rotations between files are unknown).
Result<MethodOutcome> run_multi_position_files(const std::vector<Recording>& recs,
                                               const std::vector<std::string>& names,
                                               const MethodArgs& a);
Result<MethodOutcome> run_ellipsoid(const Recording& rec, const MethodArgs& a);
Result<MethodOutcome> run_ferraris(const Recording& rec, const MethodArgs& a);

/// The unit of a calibrated accelerometer scaled to `gravity`: "g" for 1,
/// "m/s^2" for 9.7-9.9 (standard gravity, imucal's 9.81); "" otherwise.
std::string accel_unit_of_gravity(double gravity);

}  // namespace imucal::cli
