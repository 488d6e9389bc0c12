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
#include <vector>

#include "imucal/recording_io.hpp"
#include "imucal/result.hpp"

namespace imucal {

/// Options of CsvStreamReader on top of CsvReadOptions.
struct CsvStreamOptions {
  CsvReadOptions csv;             ///< columns, skip_lines, sample rate, time scale, delimiter
  bool allow_non_finite = false;  ///< accept nan / inf fields in the sensor channels
};

/// A block of rows as CsvStreamReader delivers them: channels interleaved
/// x, y, z per row (AoS), ready for StreamApplier::apply_aos().
struct CsvChunk {
  std::vector<double> t_s;     ///< timestamps, seconds
  std::vector<double> accel;   ///< 3 values per row
  std::vector<double> gyro;    ///< 3 values per row, empty when the file has no gyroscope
  std::vector<double> mag;     ///< 3 values per row, empty when the file has no magnetometer
  std::vector<double> temp_C;  ///< 1 value per row, empty when the file has no temperature
  /// @return the number of rows.
  std::size_t size() const noexcept { return t_s.size(); }
};

/// Reads a CSV recording chunk by chunk. Memory use is bounded by the chunk
/// size and the longest line, whatever the file size.
class CsvStreamReader {
 public:
  /// Opens a file ("-" reads standard input) and reads its header.
  /// @param path the file, or "-".
  /// @param opt how to read it.
  /// @return the reader, an ErrorCode::io error when the file cannot be
  ///         read, or the errors of parse_recording_csv() for a bad header,
  ///         bad options or a bad first data row.
  static Result<CsvStreamReader> open(const std::string& path, const CsvStreamOptions& opt = {});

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
  /// @return whether the rows have gyroscope columns.
  bool has_gyro() const noexcept { return gyro_; }
  /// @return whether the rows have magnetometer columns.
  bool has_mag() const noexcept { return mag_; }
  /// @return whether the rows have a temperature column.
  bool has_temp() const noexcept { return temp_; }
  /// @return bytes consumed from the input so far.
  std::uint64_t bytes_read() const noexcept { return bytes_read_; }
  /// @return the size of the input file in bytes, 0 when unknown (a pipe).
  std::uint64_t total_bytes() const noexcept { return total_bytes_; }

  /// Reads up to `max_rows` rows into `chunk` (its vectors are cleared first
  /// and keep their capacity).
  /// @param chunk receives the rows.
  /// @param max_rows largest number of rows to read (> 0).
  /// @return the number of rows read (0 at the end of the input), or an
  ///         ErrorCode::parse error "path:line:column: reason" or an
  ///         ErrorCode::io read error.
  Result<std::size_t> read(CsvChunk& chunk, std::size_t max_rows);

 private:
  CsvStreamReader() = default;
  bool next_line(std::string_view& line);
  Status parse_row(std::string_view line, CsvChunk& chunk);

  struct FileCloser {
    void operator()(std::FILE* f) const noexcept;
  };
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::string path_;
  CsvStreamOptions opt_;
  CsvReadInfo info_;
  std::vector<char> buf_;
  std::size_t buf_pos_ = 0, buf_end_ = 0;
  bool eof_ = false;
  std::string carry_;            // a line split across buffer refills
  std::size_t line_no_ = 0;      // lines consumed
  std::uint64_t bytes_read_ = 0, total_bytes_ = 0;
  std::vector<int> slot_of_field_;  // per field: 0..10 (t, ax.. temp) or -1 unused
  std::size_t ncols_ = 0;
  bool gyro_ = false, mag_ = false, temp_ = false, has_time_ = false;
  double prev_t_raw_ = 0.0, prev_t_ = 0.0;
  std::size_t prev_t_line_ = 0;
  std::uint64_t rows_ = 0;
  CsvChunk pending_;             // rows parsed while reading the header
  std::vector<std::string_view> fields_;
};

}  // namespace imucal
