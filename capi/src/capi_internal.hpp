// Internal helpers of the C API (not installed): error reporting, the exception guard,
// struct_size handling and conversions between C arrays and Eigen types.
#pragma once

#include <cmath>
#include <cstring>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "imucal.h"
#include "imucal/imucal.hpp"

struct imucal_calibration {
  imucal::TriadCalibration cal;
};

namespace imucal_capi {

/// A C option whose 0 means "not set" as the C++ std::optional (the C structs keep 0).
/// @param v the C field
/// @return unset for 0, otherwise v
inline std::optional<double> unset_if_zero(double v) noexcept {
  return v == 0.0 ? std::nullopt : std::optional<double>(v);
}

/// The integer value of an enum that came from C. A C caller may pass any int where the
/// header declares an enum; in C++ a value outside the enumerators' range must not be read
/// as the enum type (UBSan's -fsanitize=enum rightly reports it), so the bytes are copied
/// into an int and every check works on that.
/// @param e the enum argument or field, as received
/// @return its int value
template <class E>
inline int enum_value(const E& e) noexcept {
  static_assert(sizeof(E) == sizeof(int), "C enums are int-sized");
  int v = 0;
  std::memcpy(&v, &e, sizeof v);
  return v;
}

using imucal::Mat3;
using imucal::Vec3;

/// Records the message of a failure on this thread and returns its status.
imucal_status fail(imucal_status s, std::string message);
/// The same for a C++ error (imucal::ErrorCode and imucal_status share 0..7).
imucal_status fail(const imucal::Error& e);
/// As fail(e) with "fn: " before the message.
imucal_status fail(const char* fn, const imucal::Error& e);

/// Runs f, turning any exception into a status (no exception crosses the boundary).
template <typename F>
imucal_status guarded(const char* fn, F&& f) noexcept {
  try {
    return f();
  } catch (const std::bad_alloc&) {
    return fail(IMUCAL_ERR_OUT_OF_MEMORY, std::string(fn) + ": out of memory");
  } catch (const std::exception& e) {
    return fail(IMUCAL_ERR_INTERNAL, std::string(fn) + ": internal error: " + e.what());
  } catch (...) {
    return fail(IMUCAL_ERR_INTERNAL, std::string(fn) + ": internal error");
  }
}

#define IMUCAL_REQUIRE(ptr, fn)                                                                    \
  do {                                                                                             \
    if ((ptr) == nullptr)                                                                          \
      return ::imucal_capi::fail(IMUCAL_ERR_NULL_POINTER, std::string(fn) + ": " #ptr " is NULL"); \
  } while (0)

#define IMUCAL_REQUIRE_N(n, fn)                                                                   \
  do {                                                                                            \
    if ((n) == 0)                                                                                 \
      return ::imucal_capi::fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": " #n " is 0"); \
  } while (0)

#define IMUCAL_TRY(expr)                          \
  do {                                            \
    const imucal_status imucal_s_ = (expr);       \
    if (imucal_s_ != IMUCAL_OK) return imucal_s_; \
  } while (0)

inline Mat3 mat_from(const double m[9]) {
  Mat3 M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = m[3 * i + j];
  return M;
}
inline void mat_to(const Mat3& M, double m[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[3 * i + j] = M(i, j);
}
inline Vec3 vec_from(const double v[3]) { return Vec3(v[0], v[1], v[2]); }
inline void vec_to(const Vec3& v, double out[3]) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}
inline std::vector<Vec3> vecs_from(const double* xyz, std::size_t n) {
  std::vector<Vec3> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = vec_from(xyz + 3 * i);
  return v;
}
inline bool all_finite(const double* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

/// Checks a caller's struct_size against the first published size `min_size` (the rule of
/// imucal.h); `what` names the argument.
imucal_status check_struct_size(std::size_t struct_size, std::size_t min_size, const char* fn,
                                const char* what);

/// Reads a caller's input struct: `out` holds the defaults and is overwritten by the bytes
/// the caller's struct_size covers; bytes beyond sizeof(T) must be zero.
template <typename T>
imucal_status read_struct(const T* user, T& out, const char* fn, const char* what,
                          std::size_t min_size = sizeof(T)) {
  if (!user) return IMUCAL_OK;
  IMUCAL_TRY(check_struct_size(user->struct_size, min_size, fn, what));
  if (user->struct_size > sizeof(T)) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(user);
    for (std::size_t i = sizeof(T); i < user->struct_size; ++i)
      if (bytes[i] != 0)
        return fail(IMUCAL_ERR_STRUCT_SIZE,
                    std::string(fn) + ": " + what + "->struct_size " +
                        std::to_string(user->struct_size) + " is larger than this library's " +
                        std::to_string(sizeof(T)) + " and byte " + std::to_string(i) +
                        " of the unknown tail is not zero");
  }
  const std::size_t n = user->struct_size < sizeof(T) ? user->struct_size : sizeof(T);
  std::memcpy(static_cast<void*>(&out), user, n);
  out.struct_size = sizeof(T);
  return IMUCAL_OK;
}

/// Checks a caller's output struct before anything is computed.
template <typename T>
imucal_status check_out(const T* user, const char* fn, const char* what,
                        std::size_t min_size = sizeof(T)) {
  if (!user) return fail(IMUCAL_ERR_NULL_POINTER, std::string(fn) + ": " + what + " is NULL");
  return check_struct_size(user->struct_size, min_size, fn, what);
}

/// Writes an output struct: the fields the caller's struct_size covers; a tail beyond
/// sizeof(T) is zeroed.
template <typename T>
void write_out(T* user, T value) {
  const std::size_t size = user->struct_size;
  const std::size_t n = size < sizeof(T) ? size : sizeof(T);
  value.struct_size = size;
  std::memcpy(static_cast<void*>(user), &value, n);
  if (size > sizeof(T))
    std::memset(reinterpret_cast<unsigned char*>(user) + sizeof(T), 0, size - sizeof(T));
}

/// A recording built from a caller's view (copies; validated).
imucal_status recording_from(const imucal_recording_view* view, imucal::Recording& out,
                             const char* fn);

/// The multi-position options of a caller's struct (NULL = defaults); `what` names the
/// argument in messages ("options", "accel").
imucal_status multi_options_from(const imucal_multi_position_options* user,
                                 imucal::MultiPositionOptions& out, const char* fn,
                                 const char* what);

/// The still options of a caller's struct (NULL = defaults).
imucal_status still_options_from(const imucal_still_options* user, imucal::StillOptions& out,
                                 const char* fn);

/// Fills a C correction struct (its struct_size = sizeof).
void correction_to(const imucal::PoseCorrection& c, imucal_pose_correction& out);

const char* last_error() noexcept;

/// Status of an index into a list of `size` entries.
imucal_status check_index(std::size_t index, std::size_t size, const char* fn, const char* what);

/// Copies a calibration into a new handle.
inline imucal_status new_calibration(const imucal::TriadCalibration& c, imucal_calibration** out) {
  *out = new imucal_calibration{c};
  return IMUCAL_OK;
}

}  // namespace imucal_capi
