// Shared file and number helpers of the readers and writers.
#include "io/file_util.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <system_error>

namespace imucal::detail {
namespace {

std::string errno_text(int err) { return std::generic_category().message(err); }

// Decimal exponent of the leading significant digit of a decimal number in
// from_chars general syntax; used to tell overflow from underflow.
long leading_decimal_exponent(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  long int_digits = 0;      // mantissa digits before the decimal point
  long first_nonzero = -1;  // index of the first non-zero mantissa digit
  long pos = 0;             // index of the current mantissa digit
  bool in_fraction = false;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '.') {
      in_fraction = true;
      continue;
    }
    if (c < '0' || c > '9') break;
    if (!in_fraction) ++int_digits;
    if (c != '0' && first_nonzero < 0) first_nonzero = pos;
    ++pos;
  }
  long exp10 = 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    bool neg = false;
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) neg = s[i++] == '-';
    long e = 0;
    for (; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i) {
      if (e < 100000000L) e = e * 10 + (s[i] - '0');
    }
    exp10 = neg ? -e : e;
  }
  if (first_nonzero < 0) return 0;
  return exp10 + (int_digits - 1 - first_nonzero);
}

}  // namespace

Result<std::string> read_file_text(const std::string& path, std::size_t max_bytes) {
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    const int err = errno != 0 ? errno : ENOENT;
    return make_error(ErrorCode::io, "cannot open '" + path + "': " + errno_text(err));
  }
  std::string text;
  char buf[65536];
  for (;;) {
    const std::size_t n = std::fread(buf, 1, sizeof buf, f);
    if (n > max_bytes - text.size()) {
      std::fclose(f);
      return make_error(ErrorCode::invalid_argument,
                        "'" + path + "' is larger than " + std::to_string(max_bytes >> 20) +
                            " MiB, more than a file of this kind can be");
    }
    text.append(buf, n);
    if (n < sizeof buf) break;
  }
  if (std::ferror(f) != 0) {
    const int err = errno != 0 ? errno : EIO;
    std::fclose(f);
    return make_error(ErrorCode::io, "cannot read '" + path + "': " + errno_text(err));
  }
  std::fclose(f);
  return text;
}

std::string format_double(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

NumberParse parse_double(std::string_view text, double& out) {
  if (text.empty()) return NumberParse::not_number;
  std::string_view s = text;
  if (s.front() == '+') {
    s.remove_prefix(1);
    if (s.empty() || s.front() == '+' || s.front() == '-') return NumberParse::not_number;
  }
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
  if (r.ptr != s.data() + s.size()) return NumberParse::not_number;
  if (r.ec == std::errc::result_out_of_range)
    return leading_decimal_exponent(s) > 0 ? NumberParse::overflow : NumberParse::underflow;
  if (r.ec != std::errc()) return NumberParse::not_number;
  out = v;
  return NumberParse::ok;
}

TextPosition position_of_offset(std::string_view text, std::size_t offset) {
  if (offset > text.size()) offset = text.size();
  TextPosition p;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++p.line;
      line_start = i + 1;
    }
  }
  p.column = offset - line_start + 1;
  return p;
}

std::size_t utf8_bom_size(std::string_view text) noexcept {
  return text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
                 static_cast<unsigned char>(text[1]) == 0xBB &&
                 static_cast<unsigned char>(text[2]) == 0xBF
             ? 3
             : 0;
}

}  // namespace imucal::detail
