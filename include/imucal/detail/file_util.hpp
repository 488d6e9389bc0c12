/// @file detail/file_util.hpp
/// @brief Internal helpers shared by the file readers and writers: reading a
///        whole file, replacing a file atomically, and locale-independent
///        number conversion. Not part of the stable API.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "imucal/result.hpp"

namespace imucal::detail {

/// Reads a whole file as bytes (no newline translation).
/// @param path the file to read.
/// @return its contents, or an ErrorCode::io error such as
///         "cannot open 'x.csv': No such file or directory".
Result<std::string> read_file_text(const std::string& path);

/// Replaces `path` with `contents` atomically: the data are written to
/// `path + ".tmp.<pid>"`, flushed and synced, and the temporary file is then
/// renamed over `path`. On any failure the temporary file is removed and an
/// existing `path` is left untouched.
/// @param path the file to create or replace.
/// @param contents the bytes to write.
/// @return success, or an ErrorCode::io error naming the file and the reason.
Status write_file_atomic(const std::string& path, std::string_view contents);

/// The name of the temporary file write_file_atomic() uses for `path`
/// (`path + ".tmp.<pid>"`).
/// @param path the target file.
/// @return the temporary file name.
std::string atomic_temp_path(const std::string& path);

/// Formats a double as the shortest text that reads back to the same bits
/// (std::to_chars); independent of the locale. NaN and infinities come out
/// as "nan", "inf" and "-inf".
/// @param x the value.
/// @return its text.
std::string format_double(double x);

/// Result of parse_double().
enum class NumberParse {
  ok,          ///< the whole text is a number (possibly NaN or infinite)
  not_number,  ///< the text is empty or not entirely a number
  overflow,    ///< a number too large for a double
  underflow,   ///< a non-zero number too small for a double
};

/// Parses the whole of `text` as a double with std::from_chars (general
/// format, locale independent). A leading '+' is accepted. "nan", "inf" and
/// "infinity" (any case) are numbers here; callers reject them as needed.
/// @param text the field, without surrounding blanks.
/// @param[out] out the value when the result is NumberParse::ok.
/// @return how the text parsed.
NumberParse parse_double(std::string_view text, double& out);

/// 1-based line and column of a byte offset in a text.
struct TextPosition {
  std::size_t line = 1;    ///< 1-based line
  std::size_t column = 1;  ///< 1-based column (bytes)
};

/// The line and column of byte `offset` of `text` (offsets past the end map to
/// the position just after the last character).
/// @param text the whole text.
/// @param offset 0-based byte offset.
/// @return its 1-based line and column.
TextPosition position_of_offset(std::string_view text, std::size_t offset);

/// The number of bytes of a UTF-8 byte order mark at the start of `text`
/// (3 or 0).
/// @param text the text.
/// @return 3 when the text starts with EF BB BF, else 0.
std::size_t utf8_bom_size(std::string_view text) noexcept;

}  // namespace imucal::detail
