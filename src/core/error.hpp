/// @file core/error.hpp
/// @brief Private: the one error builder of the library's sources.
///
/// Every message names its origin first and then what is wrong, with the values
/// formatted printf-style: `fail(ErrorCode::invalid_argument, "six-position procedure",
/// "pose %s: %zu samples, at least %zu needed", name, n, min)` gives
/// "six-position procedure: pose +X up: 12 samples, at least 50 needed". The origin is
/// what the user called (the function, the file and line being read, the option);
/// user-facing text never names a C++ identifier other than the function called.
#pragma once

#include <cstdarg>
#include <string>

#include "imucal/result.hpp"

#if defined(__GNUC__) || defined(__clang__)
#define IMUCAL_PRINTF_LIKE(fmt_index, first_arg) \
  __attribute__((format(printf, fmt_index, first_arg)))
#else
#define IMUCAL_PRINTF_LIKE(fmt_index, first_arg)
#endif

namespace imucal::detail {

/// printf-style formatting into a std::string (any length).
/// @param fmt a printf format
/// @return the formatted text
std::string format(const char* fmt, ...) IMUCAL_PRINTF_LIKE(1, 2);

/// The same with a va_list.
/// @param fmt a printf format
/// @param args the arguments
/// @return the formatted text
std::string vformat(const char* fmt, std::va_list args);

/// An error "<origin>: <formatted message>" (just the message when `origin` is null
/// or empty).
/// @param code the error code
/// @param origin what reports it, e.g. "fit_ellipsoid" or "cal.json:3:7"
/// @param fmt a printf format for the rest of the message
/// @return the error
Error fail(ErrorCode code, const char* origin, const char* fmt, ...) IMUCAL_PRINTF_LIKE(3, 4);

/// The same with the origin as a std::string (a file position built at run time).
/// @param code the error code
/// @param origin what reports it
/// @param fmt a printf format for the rest of the message
/// @return the error
Error fail(ErrorCode code, const std::string& origin, const char* fmt, ...)
    IMUCAL_PRINTF_LIKE(3, 4);

}  // namespace imucal::detail
