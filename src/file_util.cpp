// Shared file and number helpers of the readers and writers.
#include "imucal/detail/file_util.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <system_error>

#ifdef _WIN32
#include <io.h>
#include <process.h>
#define NOMINMAX
#include <windows.h>
#else
#include <unistd.h>
#endif

namespace imucal::detail {
namespace {

std::string errno_text(int err) { return std::generic_category().message(err); }

long process_id() {
#ifdef _WIN32
  return static_cast<long>(_getpid());
#else
  return static_cast<long>(getpid());
#endif
}

// Flushes the C stream and the OS buffers of an open file to the device.
bool sync_file(std::FILE* f) {
  if (std::fflush(f) != 0) return false;
#ifdef _WIN32
  return _commit(_fileno(f)) == 0;
#else
  return fsync(fileno(f)) == 0;
#endif
}

// Renames `from` over `to`, replacing an existing `to`. Returns 0 or an errno.
int replace_file(const std::string& from, const std::string& to) {
#ifdef _WIN32
  if (MoveFileExA(from.c_str(), to.c_str(), MOVEFILE_REPLACE_EXISTING | MOVEFILE_WRITE_THROUGH))
    return 0;
  return EACCES;
#else
  if (std::rename(from.c_str(), to.c_str()) == 0) return 0;
  return errno != 0 ? errno : EIO;
#endif
}

// Decimal exponent of the leading significant digit of a decimal number in
// from_chars general syntax; used to tell overflow from underflow.
long leading_decimal_exponent(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  long int_digits = 0;       // mantissa digits before the decimal point
  long first_nonzero = -1;   // index of the first non-zero mantissa digit
  long pos = 0;              // index of the current mantissa digit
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

Result<std::string> read_file_text(const std::string& path) {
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

std::string atomic_temp_path(const std::string& path) {
  return path + ".tmp." + std::to_string(process_id());
}

Status write_file_atomic(const std::string& path, std::string_view contents) {
  if (path.empty())
    return make_error(ErrorCode::invalid_argument, "cannot write a file with an empty name");
  const std::string tmp = atomic_temp_path(path);
  errno = 0;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) {
    const int err = errno != 0 ? errno : EIO;
    return make_error(ErrorCode::io, "cannot write '" + path + "': cannot create temporary file '" +
                                         tmp + "': " + errno_text(err));
  }
  bool good = true;
  int err = 0;
  if (!contents.empty() && std::fwrite(contents.data(), 1, contents.size(), f) != contents.size()) {
    good = false;
    err = errno;
  }
  if (good && !sync_file(f)) {
    good = false;
    err = errno;
  }
  if (std::fclose(f) != 0 && good) {
    good = false;
    err = errno;
  }
  if (!good) {
    std::remove(tmp.c_str());
    return make_error(ErrorCode::io, "cannot write '" + path + "': writing '" + tmp +
                                         "' failed: " + errno_text(err != 0 ? err : EIO));
  }
  if (const int rerr = replace_file(tmp, path); rerr != 0) {
    std::remove(tmp.c_str());
    return make_error(ErrorCode::io, "cannot write '" + path + "': cannot rename '" + tmp +
                                         "' over it: " + errno_text(rerr));
  }
  return Status::success();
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
