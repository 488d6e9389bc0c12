// Helpers shared by the commands of the imucal tool: input options, number
// and axis parsing, error exit, saving a calibration.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "imucal/imucal.hpp"

namespace imucal::cli {

constexpr int kExitError = 1;           ///< any error (message on stderr)
constexpr int kExitOutOfTolerance = 3;  ///< a check ran and failed (check-pose, placement)

/// Options shared by the commands that read a recording.
struct InputOptions {
  std::string input;
  std::string columns;
  std::size_t skip_lines = 0;
  double rate_hz = 0.0;
};

/// Adds --input (required), --columns, --skip-lines and --rate to a command.
void add_input_options(CLI::App* cmd, InputOptions& o);
/// Splits at `sep` (empty fields kept).
std::vector<std::string> split(const std::string& s, char sep);
/// A finite number, or an error naming `what`.
Result<double> parse_number(const std::string& s, const std::string& what);
/// "x,y,z" -> vector, or an error naming `what`.
Result<Vec3> parse_vec3(const std::string& s, const std::string& what);
/// "b:e[,b:e...]" -> sample ranges.
Result<std::vector<SampleRange>> parse_segments(const std::string& s);
/// "+x" / "-Z" / "z" -> unit vector; an error naming --target otherwise.
Result<Vec3> parse_axis_target(const std::string& s);
/// Reads the recording the input options name.
Result<Recording> load_input(const InputOptions& o);
/// Prints "imucal: error: <message>" to stderr and returns kExitError.
int fail(const Error& e);
/// Whether `s` ends with `suffix`.
bool ends_with(const std::string& s, const std::string& suffix);
/// Saves one triad's calibration as .csv (reference format) or JSON (block
/// "accelerometer" or "magnetometer", with its magnitude and method).
Status save_triad_calibration(const std::string& path, const TriadCalibration& cal, double gravity,
                              const std::string& method, const std::string& block = "accelerometer");

}  // namespace imucal::cli
