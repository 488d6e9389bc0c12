/// @file recording_io.hpp
/// @brief Reading and writing recordings as CSV (delimited text) files.
///
/// The reader accepts the layouts real loggers produce: a header row or none,
/// comma, semicolon, tab or whitespace delimiters, CRLF line endings, a UTF-8
/// byte order mark, `#` comment lines and blank lines. Columns are recognised
/// by name (see read_recording_csv()); unknown columns are ignored. Every
/// rejection is an ErrorCode::parse error whose message starts with
/// `file:line:column:` and says what is wrong.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "imucal/recording.hpp"
#include "imucal/result.hpp"

namespace imucal {

/// The unit of a CSV time column (CsvReadOptions::time_unit).
enum class CsvTimeUnit {
  automatic,  ///< CsvReadOptions::time_scale when not 1, else the column name's unit, else seconds
              ///< (nanoseconds for epoch stamps of 1e17 and more)
  s,          ///< seconds
  ms,         ///< milliseconds
  us,         ///< microseconds
  ns,         ///< nanoseconds
};

/// How to read a CSV recording. The defaults read a file with a header row.
struct CsvReadOptions {
  /// Column names, one per field, for headerless files or to override a bad
  /// header. A first line with a non-numeric field in a used (not "-")
  /// column is then taken as a header and skipped. Names are normalised like
  /// header names and must be known; "-" skips a column (its fields are not
  /// parsed). Empty: use the file's header.
  std::vector<std::string> columns;
  /// Lines dropped unread before the header or data (junk title lines).
  std::size_t skip_lines = 0;
  /// Sample rate used when the file has no time column: t = i / rate.
  /// Ignored when there is a time column.
  std::optional<double> sample_rate_hz;
  /// Factor applied to the time column (1e-6 for microseconds). When left at
  /// 1.0 a unit of the time column's name is applied instead (a suffix
  /// `_ms`, `_us`, `_ns` or the unit in parentheses or brackets, `(ms)`,
  /// `[us]`, `(ns)`: 1e-3, 1e-6, 1e-9; the names `millis`, `micros`,
  /// `nanos`), and a first timestamp of 1e17 or more (nanoseconds
  /// since 1970) is read as nanoseconds. Ignored unless time_unit is automatic.
  double time_scale = 1.0;
  /// The unit of the time column; anything but automatic overrides
  /// time_scale and the column name's unit.
  CsvTimeUnit time_unit = CsvTimeUnit::automatic;
  /// Accept a file with neither a time column nor sample_rate_hz: the
  /// timestamps are then the sample indices 0, 1, 2, ... (for point clouds
  /// such as a magnetometer ellipsoid fit, which need no time).
  bool allow_no_time = false;
  /// Longest line accepted, in bytes (without its line end); a longer line
  /// is an error naming its number, so that binary data or a file without
  /// line ends cannot take unbounded memory. Must be positive.
  std::size_t max_line_bytes = std::size_t(1) << 20;
  /// Name of a text column whose labels are collected (CsvReadInfo::label_runs),
  /// e.g. imucal's "part" column; matched after trimming, quotes removed and
  /// case ignored. Empty: none. A name the header lacks is an error.
  std::string label_column;
  /// Field delimiter; 0 picks it from the first line read: comma if it holds
  /// one, else semicolon, else tab, else runs of blanks (spaces and tabs).
  char delimiter = 0;
};

/// One column of a CSV file as the reader understood it.
struct CsvColumn {
  std::string name;       ///< the name in the header (or in CsvReadOptions::columns)
  std::string canonical;  ///< t, ax, ay, az, gx, gy, gz, mx, my, mz, temp; empty when ignored
};

/// A run of consecutive data rows with the same label (CsvReadInfo::label_runs).
struct LabelRun {
  std::string label;      ///< the label text (trimmed, quotes removed)
  std::size_t begin = 0;  ///< first row (0-based data row = sample index)
  std::size_t end = 0;    ///< one past the last row
  std::size_t line = 0;   ///< 1-based line of the first row in its file
};

/// What the reader found in a CSV file: the column mapping and the layout.
struct CsvReadInfo {
  std::vector<CsvColumn> columns;      ///< one entry per field of a data row
  bool has_header = false;             ///< a header row was found (and used or overridden)
  std::size_t header_line = 0;         ///< 1-based line of the header row; 0 when none
  std::size_t first_data_line = 0;     ///< 1-based line of the first data row
  std::size_t data_rows = 0;           ///< number of data rows read
  char delimiter = ',';                ///< the delimiter used; ' ' means runs of blanks
  double time_scale = 1.0;             ///< factor applied to the time column
  bool time_from_sample_rate = false;  ///< timestamps were made from sample_rate_hz
  bool time_from_index = false;        ///< no time and no rate: timestamps are the sample indices
  bool has_accel = false;              ///< the file has accelerometer columns
  /// Where time_scale came from, for the timing report: "the column name"
  /// (t_ms, millis, micros, %time, field.header.stamp, ...), "the first
  /// timestamp" (1e17 or more: nanoseconds since 1970), "the options"
  /// (CsvReadOptions::time_unit or time_scale), or "" (seconds by default, or
  /// no time column).
  std::string time_unit_source;
  /// The units the column names state for each sensor group ("m/s^2", "g",
  /// "rad/s", "deg/s", "T", "uT", "gauss"; see csv_column_unit()), "" when the
  /// names state none or their three axes disagree. ROS sensor_msgs fields
  /// (field.linear_acceleration.x, /imu/angular_velocity/x,
  /// field.magnetic_field.x) are SI: m/s^2, rad/s and T.
  std::string accel_unit;
  std::string gyro_unit;  ///< the gyroscope's unit stated by the names (see accel_unit)
  std::string mag_unit;   ///< the magnetometer's unit stated by the names (see accel_unit)
  /// With CsvReadOptions::label_column: the labels of the data rows as runs
  /// of equal labels, in row order (memory: one entry per change of label).
  std::vector<LabelRun> label_runs;
  /// Things the reader accepted but a person should know, each a full
  /// sentence starting with the file name: a time column whose rate is
  /// implausible for an IMU (below 1 Hz or above 100 kHz over the first
  /// steps: a unit other than seconds?); a last line without line end that
  /// was cut off mid-write (too few fields, or a field that does not parse),
  /// which is dropped. At most one of each kind.
  std::vector<std::string> warnings;
};

/// Reads a recording from a CSV file.
///
/// A header row is recognised when the first line that is not blank and not a
/// `#` comment (after `skip_lines`) has a field that is not a number. When
/// that line names no sensor column (a boot banner such as "MPU6050 ready")
/// and no column names are given, the header is looked for in the next 32
/// lines; the lines before it are then skipped with a warning. Header
/// names are lowercased, trimmed, stripped of quotes, of a parenthesised or
/// bracketed unit (`x (g)`, `acc [m/s^2]`) and of a unit suffix (`_g`,
/// `_mps2`, `_m/s^2`, `_dps`, `_rads`, `_ut`, `_c`, `_s`, `_ms`, `_us`, ...), and
/// then mapped to the canonical names t, ax, ay, az, gx, gy, gz, mx, my, mz,
/// temp through aliases (time, timestamp, acc_x, accel_x, a_x, gyr_x, gyro_x,
/// g_x, mag_x, m_x, temperature, t_c, ...; the classic MPU-6050 sketch's AcX,
/// AcY, AcZ, Tmp, GyX, GyY, GyZ; Arduino's millis and micros, in ms and us;
/// ROS `rostopic echo -p` names field.linear_acceleration.x,
/// field.angular_velocity.x, field.magnetic_field.x with %time and
/// field.header.stamp in nanoseconds (field.header.stamp, the sensor's stamp,
/// is used when both are present); PlotJuggler's /topic/linear_acceleration/x
/// with __time in seconds). Other columns are ignored and
/// their fields not parsed. Names and values may be enclosed in double
/// quotes, but a quoted field cannot contain the delimiter.
///
/// Requirements: at least one of the accelerometer (ax, ay, az), gyroscope
/// (gx, gy, gz) and magnetometer (mx, my, mz) groups is present, and each
/// group is complete or absent (a magnetometer-only log is a recording; the
/// caller checks it has the channels it needs); a time column or
/// CsvReadOptions::sample_rate_hz gives the timestamps, which must strictly
/// increase (or CsvReadOptions::allow_no_time); every row has as many fields
/// as the header; every used field is a finite number; no line is longer
/// than CsvReadOptions::max_line_bytes; there is at least one data row. The
/// one exception: a last line without line end that is short of fields or
/// does not parse (a logger killed mid-write) is dropped with a warning
/// (CsvReadInfo::warnings).
/// Lines end with LF, CRLF or CR alone (old Mac files).
///
/// Memory: the recording, plus one line; the file is read in blocks ("-"
/// reads standard input). Values quoted in messages are cut to 40
/// characters and non-printable bytes shown as a backslash, x and two hex digits.
///
/// @param path the file to read.
/// @param opt how to read it.
/// @param[out] info when not null, receives the column mapping and layout.
/// @return the recording (timestamps in seconds, other channels in the file's
///         units), an ErrorCode::io error when the file cannot be read, an
///         ErrorCode::invalid_argument error for bad options, or an
///         ErrorCode::parse error "path:line:column: reason".
Result<Recording> read_recording_csv(const std::string& path, const CsvReadOptions& opt = {},
                                     CsvReadInfo* info = nullptr);

/// Parses a recording from CSV text; see read_recording_csv().
/// @param text the file's contents.
/// @param source_name the name used in error messages (usually the path).
/// @param opt how to read it.
/// @param[out] info when not null, receives the column mapping and layout.
/// @return the recording or an error as for read_recording_csv().
Result<Recording> parse_recording_csv(std::string_view text, const std::string& source_name,
                                      const CsvReadOptions& opt = {}, CsvReadInfo* info = nullptr);

/// Formats a recording as CSV text: header `t[,ax,ay,az][,gx,gy,gz][,mx,my,mz][,temp]`,
/// comma delimited, '\n' line ends, numbers as the shortest text that reads
/// back to the same double, so that parse_recording_csv() restores it exactly.
/// @param rec the recording; must be non-empty, its columns of consistent
///        length, and pass Recording::validate().
/// @return the text, or an ErrorCode::invalid_argument error saying what is
///         wrong with the recording.
Result<std::string> format_recording_csv(const Recording& rec);

/// Writes a recording as CSV (see format_recording_csv()), atomically: the
/// file is written under a temporary name and renamed over `path`, so an
/// existing file is either replaced whole or left untouched.
/// @param path the file to create or replace.
/// @param rec the recording; must be non-empty and pass Recording::validate().
/// @return success, ErrorCode::invalid_argument for an empty or invalid
///         recording, or ErrorCode::io when the file cannot be written.
Status write_recording_csv(const std::string& path, const Recording& rec);

/// The canonical column name a CSV header name maps to, after the
/// normalisation described at read_recording_csv().
/// @param header_name a column name as found in a header.
/// @param[out] time_unit_scale when not null and the name is a time column,
///         receives the factor its unit suffix implies (1, 1e-3, 1e-6 or 1e-9;
///         `millis`, `micros` and `nanos` are time columns in ms, us, ns).
/// @return t, ax, ay, az, gx, gy, gz, mx, my, mz or temp; empty when unknown.
std::string canonical_csv_column(std::string_view header_name, double* time_unit_scale = nullptr);

/// The unit a sensor column's name states: a unit suffix or bracketed unit
/// (`ax_mps2`, `acc_x (m/s^2)`: "m/s^2"; `_g`: "g"; `_dps`, `_degs`: "deg/s";
/// `_rads`, `_rps`: "rad/s"; `_ut`: "uT"; `_gauss`: "gauss"), or the SI unit
/// of a ROS sensor_msgs field (linear_acceleration: "m/s^2",
/// angular_velocity: "rad/s", magnetic_field: "T").
/// @param header_name a column name as found in a header.
/// @return the unit, or "" when the name states none or is not a sensor column.
std::string csv_column_unit(std::string_view header_name);

}  // namespace imucal
