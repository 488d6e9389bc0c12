/// @file calibration_io.hpp
/// @brief Reading and writing calibrations: the imucal JSON file (all triads
///        of a sensor) and the reference tool's CSV (one triad).
///
/// JSON schema, version 1 (keys may be added in later versions, never renamed;
/// unknown keys are ignored when reading):
/// @code{.json}
/// {
///   "format": "imucal-calibration",
///   "version": 1,
///   "accelerometer": {
///     "matrix": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
///     "bias": [0.0, 0.0, 0.0],
///     "gravity": 1.0,
///     "method": "gram-schmidt",
///     "units": {"input": "counts", "output": "g"}
///   },
///   "gyroscope": {
///     "matrix": [...], "bias": [...], "gravity": 1.0, "method": "ferraris",
///     "g_sensitivity": [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
///     "units": {"input": "counts", "output": "rad/s"},
///     "noise": {"unit": "counts", "sample_rate_hz": 100.0, "duration_s": 7200.0,
///               "axes": [{"channel": "gx",
///                         "white_noise": {"status": "ok", "value": 0.65, "tau_s": 1.0,
///                                         "rel_error": 0.004, "region_s": [0.01, 20.0]},
///                         "bias_instability": {...},
///                         "rate_random_walk": {"status": "not_reached", "value": null,
///                                              "tau_s": 3.0, "note": "not reached: ...",
///                                              "needed_duration_s": 14400.0},
///                         "rate_random_walk_bound": 0.002}, ...]}
///   },
///   "magnetometer": { ... }
/// }
/// @endcode
/// Each block means `calibrated = matrix * (raw - bias)`; "matrix" and "bias"
/// are required, "gravity" (default 1), "method" (default "") and "units"
/// (the units of the raw input and of the calibrated output, free text such
/// as "counts", "g", "m/s^2", "rad/s", "deg/s", "uT"; each may be left out)
/// optional. The gyroscope block may hold "g_sensitivity" (3x3, Ferraris'
/// K_ga): then `calibrated = matrix * (raw - bias - g_sensitivity * a)` with
/// `a` the reading calibrated by the accelerometer block, so g_sensitivity is
/// in input units per accelerometer output unit. At least one block must be
/// present. Any block may hold "noise", the NoiseModel of the triad (white
/// noise density N in unit/sqrt(Hz), bias instability B in unit, rate random
/// walk K in unit/s/sqrt(Hz); a figure the record did not reach has "value":
/// null and a note saying how long to record). Files written before "units",
/// "g_sensitivity" and "noise" existed read as before.
///
/// CSV (the reference tool's format): four rows of three comma-separated
/// numbers, the rows of S and then the bias b. Blank lines and lines starting
/// with `#` are ignored.
///
/// Every rejection of a file's content is an ErrorCode::parse error (or
/// ErrorCode::unsupported for a newer version) whose message starts with
/// `file:line:column:`.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "imucal/calibration.hpp"
#include "imucal/noise_model.hpp"
#include "imucal/result.hpp"

namespace imucal {

/// One triad's calibration as stored in a calibration file.
struct CalibrationBlock {
  /// An identity block (gravity 1, no method, no units).
  CalibrationBlock() = default;
  /// A block from its calibration, reference magnitude and method.
  /// @param c the calibration
  /// @param g the reference magnitude (see `gravity`)
  /// @param m the method name
  CalibrationBlock(const TriadCalibration& c, double g = 1.0, std::string m = {})
      : cal(c), gravity(g), method(std::move(m)) {}

  TriadCalibration cal;  ///< `calibrated = cal.S * (raw - cal.b)`
  /// Reference magnitude of the calibrated output: for the accelerometer the
  /// gravity the calibration was fitted to (1 when the output is in g,
  /// 9.80665 for m/s^2); for the magnetometer the field strength; usually 1
  /// for the gyroscope. Finite and positive.
  double gravity = 1.0;
  std::string method;  ///< how the calibration was obtained ("gram-schmidt", "ferraris", ...)
  /// Gyroscope only: the g-sensitivity K_ga (input units per unit of the
  /// accelerometer block's output); empty = none.
  std::optional<Mat3> g_sensitivity;
  std::string input_unit;   ///< unit of the raw input ("counts", "m/s^2", ...); "" = not stated
  std::string output_unit;  ///< unit of the calibrated output ("g", "rad/s", ...); "" = not stated
  /// The triad's noise model (Allan deviation figures, allan.hpp), in the
  /// units NoiseModel::unit states; empty = not measured.
  std::optional<NoiseModel> noise;
};

/// The contents of an imucal calibration file: up to one block per triad.
struct CalibrationFile {
  std::optional<CalibrationBlock> accelerometer;  ///< accelerometer block, if any
  std::optional<CalibrationBlock> gyroscope;      ///< gyroscope block, if any
  std::optional<CalibrationBlock> magnetometer;   ///< magnetometer block, if any
};

/// The value of the "format" key of an imucal calibration file.
inline constexpr const char* kCalibrationFormatName = "imucal-calibration";
/// The newest calibration file version this library reads and the one it writes.
inline constexpr int kCalibrationFormatVersion = 1;

/// Formats a calibration file as JSON: 2-space indentation, keys in schema
/// order, numbers as the shortest text that reads back to the same double.
/// Non-finite numbers, which JSON cannot hold, come out as `null` (and are
/// rejected by parse_calibration_json()); save_calibration_json() refuses them.
/// @param file the calibration.
/// @return the JSON text, ending with a newline.
std::string to_json(const CalibrationFile& file);

/// Parses an imucal calibration file.
/// @param text the JSON text.
/// @param source_name the name used in error messages (usually the path).
/// @return the calibration, or an ErrorCode::parse error
///         "source:line:column: reason" (with the JSON path of a bad value,
///         e.g. `accelerometer.matrix[1][2]`) for a syntax error, a wrong or
///         missing "format" or "version", no block, a matrix that is not 3x3
///         numbers, a bias that is not 3 numbers, a non-finite value, a bad
///         "gravity" or "method" or a singular matrix; or an
///         ErrorCode::unsupported error for a version newer than
///         kCalibrationFormatVersion.
Result<CalibrationFile> parse_calibration_json(std::string_view text,
                                               const std::string& source_name);

/// Writes a calibration file as JSON (see to_json()), atomically: an existing
/// file is either replaced whole or left untouched. To choose the format by
/// the file's name, use save_calibration().
/// @param path the file to create or replace; not named `.csv` (any case),
///        which load_calibration() would read as the reference CSV.
/// @param file the calibration; needs at least one block, all values finite,
///        every gravity positive.
/// @return success, ErrorCode::invalid_argument for an invalid calibration or a
///         `.csv` path, or ErrorCode::io when the file cannot be written.
Status save_calibration_json(const std::string& path, const CalibrationFile& file);

/// Reads an imucal calibration file (see parse_calibration_json()).
/// @param path the file.
/// @return the calibration, an ErrorCode::io error when the file cannot be
///         read, or the errors of parse_calibration_json().
Result<CalibrationFile> load_calibration_json(const std::string& path);

/// Formats one triad in the reference tool's CSV: the three rows of S, then
/// the bias, comma separated, numbers as the shortest round-trip text.
/// @param cal the calibration.
/// @return four lines of text.
std::string to_csv(const TriadCalibration& cal);

/// Parses the reference tool's CSV (four rows of three numbers: S, then b).
/// Blank lines and lines starting with `#` are skipped, a UTF-8 byte order
/// mark and CRLF line ends are accepted; fields are separated by commas (or
/// by blanks on a line without a comma).
/// @param text the file's contents.
/// @param source_name the name used in error messages (usually the path).
/// @return the calibration, or an ErrorCode::parse error
///         "source:line:column: reason" for a wrong number of rows or fields,
///         a non-numeric or non-finite value, or a singular matrix.
Result<TriadCalibration> parse_calibration_csv(std::string_view text,
                                               const std::string& source_name);

/// Writes one triad in the reference tool's CSV (see to_csv()), atomically.
/// The file does not say which triad it holds (load_calibration() returns it
/// as the accelerometer); save_calibration() checks that for you.
/// @param path the file to create or replace; not named `.json` (any case),
///        which load_calibration() would read as JSON.
/// @param cal the calibration; all values must be finite.
/// @return success, ErrorCode::invalid_argument for non-finite values or a
///         `.json` path, or ErrorCode::io when the file cannot be written.
Status save_calibration_csv(const std::string& path, const TriadCalibration& cal);

/// Reads the reference tool's CSV (see parse_calibration_csv()).
/// @param path the file.
/// @return the calibration, an ErrorCode::io error, or the errors of
///         parse_calibration_csv().
Result<TriadCalibration> load_calibration_csv(const std::string& path);

/// Reads a calibration in either format: by extension (`.json` or `.csv`, any
/// case), otherwise by content (JSON when the first non-blank character is
/// `{`, else the reference CSV). A CSV file holds one triad without saying
/// which; it is returned as the accelerometer block (gravity 1, method "").
/// The same rule as save_calibration(), so every file it writes reads back.
/// @param path the file.
/// @return the calibration or the errors of the format's reader (a `.csv`
///         file holding JSON text says so and suggests `.json`).
Result<CalibrationFile> load_calibration(const std::string& path);

/// Writes a calibration file in the format its name asks for, atomically (as
/// save_calibration_json() and save_calibration_csv()); load_calibration()
/// reads every file it writes back to the same blocks.
///  - `.json` (any case): the imucal JSON, any blocks.
///  - `.csv` (any case): the reference CSV, which holds an accelerometer
///    calibration only: refused when the file has a gyroscope or magnetometer
///    block, or an accelerometer gravity other than 1 (the CSV holds no
///    gravity; the method is not kept either).
///  - no extension: JSON when the path is `-`, /dev/stdout, /dev/stderr,
///    /dev/fd/N or /proc/self/fd/N, or names (through symbolic links) a
///    character device or a FIFO (/dev/null, a named pipe); refused otherwise.
///  - any other extension: refused.
/// @param path the file to create or replace.
/// @param file the calibration (see save_calibration_json()).
/// @return success; ErrorCode::invalid_argument for a refused name or
///         content, with a message naming the path and the accepted
///         extensions, or for an invalid calibration; ErrorCode::io when the
///         file cannot be written.
Status save_calibration(const std::string& path, const CalibrationFile& file);

}  // namespace imucal
