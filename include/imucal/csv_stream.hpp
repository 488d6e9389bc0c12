/// @file csv_stream.hpp
/// @brief Reading a CSV recording in chunks of rows, in constant memory, from
///        a file or from standard input (for files larger than memory and for
///        pipes).
///
/// The header, the column names and the first data row are read by the same
/// code as read_recording_csv() (same options, aliases and error messages);
/// later rows follow the same rules: as many fields as the header, used fields
/// numbers, timestamps strictly increasing. Unlike read_recording_csv(),
/// NaN and infinite values are accepted in the sensor channels when
/// CsvStreamOptions::allow_non_finite is set (the time column must always be
/// finite), so that a calibrating pass can count and handle them.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "imucal/recording_io.hpp"
#include "imucal/result.hpp"

namespace imucal {

/// Options of CsvStreamReader on top of CsvReadOptions.
struct CsvStreamOptions {
  CsvReadOptions csv;             ///< columns, skip_lines, sample rate, time scale, delimiter
  bool allow_non_finite = false;  ///< accept nan / inf fields in the sensor channels
  /// Also deliver every field of every row as text (CsvChunk::text), for a
  /// program that copies columns it does not change to its output as they
  /// were written (`imucal apply` passes the time, the temperature and
  /// unknown columns through this way).
  bool keep_text = false;
};

/// A block of rows as CsvStreamReader delivers them: channels interleaved
/// x, y, z per row (AoS), ready for StreamApplier::apply_aos().
struct CsvChunk {
  std::vector<double> t_s;     ///< timestamps, seconds
  std::vector<double> accel;   ///< 3 values per row, empty when the file has no accelerometer
  std::vector<double> gyro;    ///< 3 values per row, empty when the file has no gyroscope
  std::vector<double> mag;     ///< 3 values per row, empty when the file has no magnetometer
  std::vector<double> temp_C;  ///< 1 value per row, empty when the file has no temperature
  /// With CsvStreamOptions::keep_text: the fields of the rows, trimmed and
  /// without their quotes, back to back (row by row, field by field); else empty.
  std::string text;
  /// With CsvStreamOptions::keep_text: the end offset in `text` of each
  /// field, fields_per_row per row; else empty.
  std::vector<std::size_t> field_end;
  std::size_t fields_per_row = 0;  ///< fields of a row (the file's columns)
  /// @return the number of rows.
  std::size_t size() const noexcept { return t_s.size(); }
  /// The text of one field (needs CsvStreamOptions::keep_text).
  /// @param row the row, 0 .. size() - 1.
  /// @param column the field, 0 .. fields_per_row - 1 (CsvReadInfo::columns order).
  /// @return the field as written in the file, trimmed and without its quotes.
  std::string_view field(std::size_t row, std::size_t column) const noexcept {
    const std::size_t k = row * fields_per_row + column;
    const std::size_t begin = k == 0 ? 0 : field_end[k - 1];
    return std::string_view(text).substr(begin, field_end[k] - begin);
  }
};

/// One column of the CSV text append_csv_rows() writes: a value of a
/// CsvChunk, or a field copied from the input as text.
struct CsvOutputColumn {
  /// Where the column's values come from.
  enum class Source {
    time_s,  ///< CsvChunk::t_s
    accel,   ///< CsvChunk::accel, axis `index` (0..2)
    gyro,    ///< CsvChunk::gyro, axis `index` (0..2)
    mag,     ///< CsvChunk::mag, axis `index` (0..2)
    temp,    ///< CsvChunk::temp_C
    text,    ///< field `index` of the row as text (needs CsvStreamOptions::keep_text)
  };
  Source source = Source::time_s;  ///< where the values come from
  std::size_t index = 0;           ///< the axis, or the field for Source::text
};

/// Appends the rows of a chunk to `out` as CSV text: comma delimited, '\n'
/// line ends, numbers as the shortest text that reads back to the same double
/// (std::to_chars; "nan", "inf", "-inf" for non-finite values), text fields
/// as they were read, in double quotes (a quote doubled) when they hold a
/// comma, a double quote or a line break.
/// @param chunk the rows; the vectors the columns name must hold them.
/// @param columns the output columns, in order.
/// @param out receives the text (appended).
void append_csv_rows(const CsvChunk& chunk, const std::vector<CsvOutputColumn>& columns,
                     std::string& out);

/// Reads a CSV recording chunk by chunk. Memory use is bounded by the chunk
/// size and CsvReadOptions::max_line_bytes, whatever the file size.
/// read_recording_csv() and parse_recording_csv() are this reader run to the
/// end, so the two accept the same files with the same values and messages.
class CsvStreamReader {
 public:
  /// Opens a file ("-" reads standard input) and reads its header.
  /// @param path the file, or "-".
  /// @param opt how to read it.
  /// @return the reader, an ErrorCode::io error when the file cannot be
  ///         read, or the errors of parse_recording_csv() for a bad header,
  ///         bad options or a bad first data row.
  static Result<CsvStreamReader> open(const std::string& path, const CsvStreamOptions& opt = {});

  /// Reads CSV text held in memory, as open() reads a file.
  /// @param text the text; it must outlive the reader (it is not copied).
  /// @param source_name the name used in messages (usually the path).
  /// @param opt how to read it.
  /// @return the reader, or the errors of open().
  static Result<CsvStreamReader> open_text(std::string_view text, const std::string& source_name,
                                           const CsvStreamOptions& opt = {});

  /// Moves a reader.
  /// @param other the reader moved from.
  CsvStreamReader(CsvStreamReader&& other) noexcept;
  /// Move-assigns a reader.
  /// @param other the reader moved from.
  /// @return *this.
  CsvStreamReader& operator=(CsvStreamReader&& other) noexcept;
  ~CsvStreamReader();

  /// @return the column mapping and layout (data_rows counts the rows delivered so far).
  const CsvReadInfo& info() const noexcept { return info_; }
  /// @return whether the rows have accelerometer columns.
  bool has_accel() const noexcept { return accel_; }
  /// @return whether the rows have gyroscope columns.
  bool has_gyro() const noexcept { return gyro_; }
  /// @return whether the rows have magnetometer columns.
  bool has_mag() const noexcept { return mag_; }
  /// @return whether the rows have a temperature column.
  bool has_temp() const noexcept { return temp_; }
  /// @return the name used in messages: the path, or "<stdin>" for "-".
  const std::string& source() const noexcept { return path_; }
  /// @return bytes consumed from the input so far.
  std::uint64_t bytes_read() const noexcept { return bytes_read_; }
  /// @return the size of the input file in bytes, 0 when unknown (a pipe).
  std::uint64_t total_bytes() const noexcept { return total_bytes_; }

  /// Reads up to `max_rows` rows into `chunk` (its vectors are cleared first
  /// and keep their capacity).
  /// @param chunk receives the rows.
  /// @param max_rows largest number of rows to read; 0 reads nothing and returns 0
  ///        (which then does not mean the end of the input).
  /// @return the number of rows read (0 at the end of the input), or an
  ///         ErrorCode::parse error "path:line:column: reason" or an
  ///         ErrorCode::io read error.
  Result<std::size_t> read(CsvChunk& chunk, std::size_t max_rows);

 private:
  CsvStreamReader() = default;
  static Result<CsvStreamReader> start(CsvStreamReader r);
  int next_line(std::string_view& line);
  Status layout(std::string_view first, std::size_t first_line_no, bool header);
  Status parse_row(std::string_view line, CsvChunk& chunk);
  Status parse_fields(std::string_view line, double* values);
  Status add_row(CsvChunk& chunk, const double* values);
  void check_rate();
  Error eof_error(const std::string& what) const;

  struct FileCloser {
    void operator()(std::FILE* f) const noexcept;
  };
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::string path_;
  CsvStreamOptions opt_;
  CsvReadInfo info_;
  std::vector<char> buf_;
  const char* data_ = nullptr;  // buf_.data(), or the text of open_text()
  std::size_t buf_pos_ = 0, buf_end_ = 0;
  bool eof_ = false;
  bool return_before_wait_ = false;  // set by read(): hand over rows instead of waiting on a pipe
  bool skip_lf_ = false;             // a CR ended the last block: drop a LF that starts the next
  bool last_terminated_ = true;      // the last line read had a line end
  std::size_t last_len_ = 0;         // length of the last line read
  std::string carry_;                // a line split across buffer refills
  Error line_error_;                 // why next_line() returned -1
  std::size_t line_no_ = 0;          // lines consumed
  std::uint64_t bytes_read_ = 0, total_bytes_ = 0;
  std::vector<int> slot_of_field_;  // per field: 0..10 (t, ax.. temp) or -1 unused
  std::size_t ncols_ = 0, t_field_ = 0;
  std::ptrdiff_t label_field_ = -1;  // CsvReadOptions::label_column's field, -1 none
  bool accel_ = false, gyro_ = false, mag_ = false, temp_ = false, has_time_ = false;
  bool time_scale_open_ = false;  // the time unit is decided by the first timestamp
  double prev_t_raw_ = 0.0, prev_t_ = 0.0;
  std::size_t prev_t_line_ = 0;
  std::uint64_t rows_ = 0;
  std::vector<double> first_steps_;  // the first time steps, for check_rate()
  bool rate_checked_ = false;
  CsvChunk pending_;  // rows parsed while reading the header
  std::vector<std::string_view> fields_;
};

}  // namespace imucal
