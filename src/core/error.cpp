// The one error builder (core/error.hpp).
#include "core/error.hpp"

#include <cstdio>

namespace imucal::detail {

std::string vformat(const char* fmt, std::va_list args) {
  std::va_list again;
  va_copy(again, args);
  char small[256];
  const int n = std::vsnprintf(small, sizeof small, fmt, args);
  if (n < 0) {
    va_end(again);
    return fmt;  // an encoding error: the format itself still says what went wrong
  }
  if (static_cast<std::size_t>(n) < sizeof small) {
    va_end(again);
    return std::string(small, static_cast<std::size_t>(n));
  }
  std::string out(static_cast<std::size_t>(n), '\0');
  std::vsnprintf(out.data(), out.size() + 1, fmt, again);
  va_end(again);
  return out;
}

std::string format(const char* fmt, ...) {
  std::va_list args;
  va_start(args, fmt);
  std::string s = vformat(fmt, args);
  va_end(args);
  return s;
}

namespace {

Error build(ErrorCode code, const char* origin, std::size_t origin_len, const char* fmt,
            std::va_list args) {
  std::string msg = vformat(fmt, args);
  if (origin == nullptr || origin_len == 0) return Error{code, std::move(msg)};
  std::string out;
  out.reserve(origin_len + 2 + msg.size());
  out.append(origin, origin_len).append(": ").append(msg);
  return Error{code, std::move(out)};
}

}  // namespace

Error fail(ErrorCode code, const char* origin, const char* fmt, ...) {
  std::va_list args;
  va_start(args, fmt);
  Error e = build(code, origin, origin ? std::char_traits<char>::length(origin) : 0, fmt, args);
  va_end(args);
  return e;
}

Error fail(ErrorCode code, const std::string& origin, const char* fmt, ...) {
  std::va_list args;
  va_start(args, fmt);
  Error e = build(code, origin.data(), origin.size(), fmt, args);
  va_end(args);
  return e;
}

}  // namespace imucal::detail
