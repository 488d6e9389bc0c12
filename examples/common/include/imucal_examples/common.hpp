/// @file common.hpp
/// @brief What the example tools (`imucal`, `imucal-ble`) share: exit codes,
///        the tilt gauge, the axis parser, loading a calibration file and
///        checking its blocks. Built on the public libimucal headers only.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "imucal/calibration_io.hpp"
#include "imucal/output_file.hpp"
#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal::examples {

constexpr int kExitSuccess = 0;         ///< the command did what it was asked
constexpr int kExitError = 1;           ///< any error (message on stderr)
constexpr int kExitUsage = 2;           ///< the command line is wrong (unknown option, bad value)
constexpr int kExitOutOfTolerance = 3;  ///< a check ran and failed (check-pose, monitor, placement)

/// The exit codes in words, for the end of every `--help` (one line per code,
/// "Exit codes:" first, no trailing newline).
/// @return a static string
const char* exit_codes_help();

/// What the tools expect of an axis option, as said in `imucal`'s messages.
constexpr const char* kAxisExpected = "one of +x, -x, +y, -y, +z, -z";

/// "[########|----]": an angle against its tolerance, 40 cells spanning 0 to
/// twice the tolerance (at least 1 deg), '|' marking the tolerance, '>' closing
/// the bar when the angle is past its end. A non-finite angle draws an empty bar.
/// @param angle_deg the angle, degrees
/// @param tolerance_deg the tolerance, degrees
/// @return the bar (42 characters)
std::string tilt_gauge(double angle_deg, double tolerance_deg);

/// An up axis as users write it ("+x", "-Y", "z", "+X up"; see imucal::parse_pose())
/// as a unit vector: canonical_up(parse_pose(text)).
/// @param text the option's value
/// @param option the option's name, e.g. "--target"
/// @param expected what the message says is expected after "is not ", e.g. kAxisExpected
/// @return the unit up direction, or ErrorCode::invalid_argument
///         "--target: 'w' is not one of +x, -x, +y, -y, +z, -z"
Result<Vec3> parse_axis(const std::string& text, const std::string& option,
                        const std::string& expected = kAxisExpected);

/// The blocks a tool needs from a calibration file.
enum class NeededBlocks {
  accelerometer,              ///< the accelerometer block
  accelerometer_or_gyroscope  ///< at least one of the accelerometer and gyroscope blocks
};

/// Loads a calibration file (load_calibration(): JSON or reference CSV by
/// extension) and checks that it has the blocks a tool needs.
/// @param path the file
/// @param needed what must be in it
/// @return the file, load_calibration()'s error, or ErrorCode::invalid_argument
///         "'cal.json' has no accelerometer calibration" (or "... no accelerometer
///         or gyroscope calibration")
Result<CalibrationFile> load_calibration_checked(const std::string& path, NeededBlocks needed);

/// The accelerometer block of a calibration file (see load_calibration_checked()).
/// @param path the file
/// @return the block or the error naming the file
Result<CalibrationBlock> load_accelerometer_calibration(const std::string& path);

/// The name of an error code in the tools' JSON error objects ("invalid_argument",
/// "io", "parse", ...; cmake/schema/error.schema.json), "internal" outside the enumeration.
/// @param code the code
/// @return a static string
const char* error_code_name(ErrorCode code);

/// Where a tool saves a calibration.
struct CalibrationOutput {
  std::string path;               ///< --output (`-` for standard output)
  bool replace = false;           ///< --replace: rewrite the file instead of updating a block
  std::vector<NamedPath> inputs;  ///< the command's inputs, never overwritten
};

/// Saves blocks ("accelerometer", "gyroscope", "magnetometer") to a
/// calibration file in one atomic write. An existing calibration file keeps its
/// other blocks (unless `replace`); an existing file that is not a calibration
/// is refused without `replace`; an output that is one of the inputs is
/// refused. The format follows save_calibration() (by extension).
/// @param out where
/// @param blocks the blocks, by name
/// @param removed_stale receives the stale temporary files of an interrupted
///        earlier write that were removed (may be null)
/// @param written receives the whole file written, kept blocks included (may be null)
/// @return "saved accelerometer, gyroscope calibration to cal.json" or
///         "updated accelerometer block of cal.json; kept magnetometer", or the error
Result<std::string> write_calibration_blocks(
    const CalibrationOutput& out,
    const std::vector<std::pair<std::string, CalibrationBlock>>& blocks,
    std::vector<std::string>* removed_stale = nullptr, CalibrationFile* written = nullptr);

}  // namespace imucal::examples
