// Helpers shared by the commands of the imucal tool: input options, number
// and axis parsing, error exit, saving a calibration.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "imucal/imucal.hpp"
#include "imucal/output_file.hpp"
#include "imucal_examples/common.hpp"

namespace imucal::cli {

// The exit codes, the tilt gauge, the axis parser and the calibration loading
// shared with imucal-ble (examples/common).
using examples::kExitError;
using examples::kExitOutOfTolerance;
using examples::kExitUsage;
using examples::load_accelerometer_calibration;
using examples::tilt_gauge;

/// Options shared by the commands that read a recording.
struct InputOptions {
  std::string input;                ///< the (first) --input
  std::vector<std::string> inputs;  ///< every --input, in order (several only where allowed)
  std::string columns;
  std::size_t skip_lines = 0;
  double rate_hz = 0.0;             ///< 0: not given
  std::string time_scale = "auto";  ///< s, ms, us, ns or auto
  std::string label_column;  ///< a label column to collect (calibrate --parts-column); empty = none
};

/// What a command needs from the recording it reads.
struct InputNeeds {
  bool accel = true;  ///< the accelerometer columns
  bool mag = false;   ///< the magnetometer columns
  bool time = true;   ///< timestamps (a time column or --rate); false: points, no time needed
};

/// Adds --input (required; - reads standard input), --columns, --skip-lines,
/// --rate and --time-scale to a command. With `several`, --input may be
/// given more than once (InputOptions::inputs); without, a second --input is
/// a usage error saying which commands read several.
void add_input_options(CLI::App* cmd, InputOptions& o, bool several = false);
/// The reader options the input options give (for CsvStreamReader).
CsvReadOptions read_options(const InputOptions& o, const InputNeeds& needs = {});
/// Prints the reader's warnings (implausible rate, cut last line, skipped
/// banner, ...) to stderr, and a note of the time unit when it is not plain
/// seconds (from the column name, the first timestamp or --time-scale) and of
/// the sensor units the column names state (ROS sensor_msgs: m/s^2, rad/s).
void print_read_warnings(const CsvReadInfo& info);
/// As above, naming the file in the notes.
void print_read_warnings(const CsvReadInfo& info, const std::string& source);
/// "the time column 'millis' is read as milliseconds (from the column name)",
/// or "" when the time is plain seconds by default or there is no time column.
std::string time_unit_note(const CsvReadInfo& info);
/// An error when the recording lacks a channel the command needs:
/// "--input x.csv has no accelerometer columns (ax, ay, az); this command needs them".
Status check_input_channels(const InputOptions& o, const InputNeeds& needs, bool has_accel,
                            bool has_mag);
/// Splits at `sep` (empty fields kept).
std::vector<std::string> split(const std::string& s, char sep);
/// A finite number, or an error naming `what`.
Result<double> parse_number(const std::string& s, const std::string& what);
/// "x,y,z" -> vector, or an error naming `what`.
Result<Vec3> parse_vec3(const std::string& s, const std::string& what);
/// "b:e[,b:e...]" -> sample ranges.
Result<std::vector<SampleRange>> parse_segments(const std::string& s);
/// "+x" / "-Z" / "z" -> unit vector; an error naming --target otherwise
/// ("--target: 'w' is not one of +x, -x, +y, -y, +z, -z").
inline Result<Vec3> parse_axis_target(const std::string& s) {
  return examples::parse_axis(s, "--target");
}
/// Reads the recording the input options name (whole, into memory), prints
/// the reader's warnings and checks that it has what the command needs (by
/// default the accelerometer and timestamps).
Result<Recording> load_input(const InputOptions& o, const InputNeeds& needs = {},
                             CsvReadInfo* info = nullptr);
/// Prints "imucal: error: <message>" to stderr and returns kExitError; after
/// set_json_errors(), also the --json error object on stdout.
int fail(const Error& e);
/// Prints "imucal: error: <message>" to stderr and returns kExitUsage; after
/// set_json_errors(), also the --json error object (code "usage") on stdout.
int fail_usage(const std::string& message);
/// From now on fail() and fail_usage() also print {"command": command, "version",
/// "error": {"code", "message"}} on stdout (main() calls it when --json was given),
/// or on stderr with `to_stderr` (apply --output -: stdout is the CSV).
void set_json_errors(const std::string& command, bool to_stderr = false);
/// Prints the --json error object (json_error(), report.hpp) on stdout (or
/// stderr, see set_json_errors()).
void print_json_error(const std::string& command, const std::string& code,
                      const std::string& message);
/// Whether `s` ends with `suffix`.
bool ends_with(const std::string& s, const std::string& suffix);
/// Prints "imucal: removed stale temporary file ..." for each file.
void report_removed_stale(const std::vector<std::string>& removed);

/// While alive (and `active`), the process's standard output goes to standard
/// error, so a command whose --output is `-` can print its report and still
/// give standard output to the file alone; restore() (or the destructor)
/// gives standard output back.
class StdoutToStderr {
 public:
  explicit StdoutToStderr(bool active);
  ~StdoutToStderr();
  StdoutToStderr(const StdoutToStderr&) = delete;
  StdoutToStderr& operator=(const StdoutToStderr&) = delete;
  void restore();

 private:
  int saved_ = -1;
};

/// Where a command saves a calibration (examples/common: shared with imucal-ble).
using examples::CalibrationOutput;

/// Saves one block ("accelerometer", "gyroscope" or "magnetometer") to a
/// calibration file. An existing calibration file keeps its other blocks
/// (unless `replace`); an existing file that is not a calibration is refused
/// without `replace`; an output that is one of the inputs is refused. The
/// format follows save_calibration() (by extension).
/// @return the line to print, e.g. "updated magnetometer block of cal.json;
///         kept accelerometer", or the error.
Result<std::string> save_calibration_block(const CalibrationOutput& out, const std::string& block,
                                           const CalibrationBlock& value);

/// As save_calibration_block() (examples::write_calibration_blocks(), reporting removed stale
/// temporaries) for several blocks at once (e.g. the accelerometer and gyroscope of a Ferraris
/// calibration), in one write.
/// @return "saved accelerometer, gyroscope calibration to cal.json" or
///         "updated accelerometer, gyroscope blocks of cal.json; kept magnetometer"
Result<std::string> save_calibration_blocks(
    const CalibrationOutput& out,
    const std::vector<std::pair<std::string, CalibrationBlock>>& blocks);

}  // namespace imucal::cli
