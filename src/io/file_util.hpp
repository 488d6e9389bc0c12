/// @file detail/file_util.hpp
/// @brief Internal helpers shared by the file readers and writers: reading a
///        whole file and locale-independent
///        number conversion. Not part of the stable API.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "imucal/output_file.hpp"
#include "imucal/result.hpp"

namespace imucal::detail {

/// The default cap of read_file_text(): 1 GiB.
inline constexpr std::size_t kMaxReadBytes = std::size_t(1) << 30;
/// The cap for small structured files (calibrations, placement models): 64 MiB.
inline constexpr std::size_t kMaxSmallFileBytes = std::size_t(64) << 20;

/// Reads a whole file as bytes (no newline translation), at most `max_bytes`
/// (so /dev/zero or a wrong file cannot take all memory).
/// @param path the file to read.
/// @param max_bytes the largest size accepted.
/// @return its contents, an ErrorCode::io error such as "cannot open 'x.csv':
///         No such file or directory", or ErrorCode::invalid_argument for a
///         file larger than `max_bytes`.
Result<std::string> read_file_text(const std::string& path, std::size_t max_bytes = kMaxReadBytes);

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
