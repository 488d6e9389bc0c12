/// @file csv_fields.hpp
/// @brief Field splitting shared by the CSV readers (recording_io.cpp, csv_stream.cpp).
/// Internal: not part of the public API.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace imucal::detail {

/// Blank characters between fields (not the line break).
inline bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

/// `s` without leading and trailing blanks.
inline std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

/// `s` without one pair of matching surrounding quotes (" or '), trimmed inside.
inline std::string_view unquote(std::string_view s) {
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front())
    return trim(s.substr(1, s.size() - 2));
  return s;
}

/// Whether a line is blank or a '#' comment.
inline bool is_skippable(std::string_view line) {
  const std::string_view t = trim(line);
  return t.empty() || t.front() == '#';
}

/// Splits a line into trimmed, unquoted fields; `delim == ' '` means runs of blanks.
inline void split_fields(std::string_view line, char delim, std::vector<std::string_view>& out) {
  out.clear();
  if (delim == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_blank(line[i])) ++i;
      if (i >= line.size()) break;
      const std::size_t start = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      out.push_back(unquote(line.substr(start, i - start)));
    }
    return;
  }
  // One pass over the bytes (fields are short: a byte loop beats a memchr
  // call per field); each field trimmed, then one pair of quotes removed.
  const char* p = line.data();
  const char* const end = p + line.size();
  for (;;) {
    const char* b = p;
    while (p != end && *p != delim) ++p;
    const char* e = p;
    while (b != e && is_blank(*b)) ++b;
    while (e != b && is_blank(e[-1])) --e;
    std::string_view f(b, static_cast<std::size_t>(e - b));
    if (f.size() >= 2 && (*b == '"' || *b == '\'') && e[-1] == *b)
      f = trim(f.substr(1, f.size() - 2));
    out.push_back(f);
    if (p == end) return;
    ++p;
  }
}

/// Length of the valid UTF-8 sequence at s[i] (2..4), or 0 when s[i] does not
/// start one.
inline std::size_t utf8_sequence_length(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  const std::size_t n = b >= 0xC2 && b <= 0xDF   ? 2
                        : b >= 0xE0 && b <= 0xEF ? 3
                        : b >= 0xF0 && b <= 0xF4 ? 4
                                                 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return 0;
  return n;
}

/// Text from a file made safe to print in a message: at most `max_chars`
/// characters (then "…"), control bytes and bytes that are not valid UTF-8
/// written as a backslash, x and two hex digits, in double quotes.
inline std::string quote_for_message(std::string_view s, std::size_t max_chars = 40) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "\"";
  std::size_t chars = 0, i = 0;
  while (i < s.size()) {
    if (chars == max_chars) {
      out += "\xE2\x80\xA6";  // …
      break;
    }
    const auto b = static_cast<unsigned char>(s[i]);
    if (b >= 0x20 && b < 0x7F) {
      out += static_cast<char>(b);
      ++i;
    } else if (const std::size_t n = b >= 0x80 ? utf8_sequence_length(s, i) : 0; n != 0) {
      out.append(s.data() + i, n);
      i += n;
    } else {
      out += "\\x";
      out += kHex[b >> 4];
      out += kHex[b & 15];
      ++i;
    }
    ++chars;
  }
  out += '"';
  return out;
}

/// The delimiter of a line: ',', then ';', then tab, else blanks (' ').
inline char detect_delimiter(std::string_view line) {
  if (line.find(',') != std::string_view::npos) return ',';
  if (line.find(';') != std::string_view::npos) return ';';
  if (line.find('\t') != std::string_view::npos) return '\t';
  return ' ';
}

}  // namespace imucal::detail
