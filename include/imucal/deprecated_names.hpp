/// @file deprecated_names.hpp
/// @brief The entry-point names before the one API style (CONTRIBUTING.md, "API style"):
///        forwarding, deprecated, removed in 1.0.
///
/// `gram_schmidt_calibrate()` is now calibrate_gram_schmidt(), `six_position_calibrate()`
/// calibrate_six_position(), `six_position_least_squares()`
/// calibrate_six_position_least_squares() and `ferraris_calibrate()` calibrate_ferraris().
/// Each old name forwards every overload of the new one, so code written against 0.x keeps
/// compiling, with a deprecation warning naming the new function.
#pragma once

#include <utility>

#include "imucal/ferraris.hpp"
#include "imucal/gram_schmidt.hpp"
#include "imucal/six_position.hpp"

namespace imucal {

/// @cond IMUCAL_DEPRECATED
#define IMUCAL_FORWARD_DEPRECATED(old_name, new_name)                                      \
  template <class... Args>                                                                 \
  [[deprecated("renamed " #new_name "() (removed in 1.0)")]] auto old_name(Args&&... args) \
      ->decltype(new_name(std::forward<Args>(args)...)) {                                  \
    return new_name(std::forward<Args>(args)...);                                          \
  }

IMUCAL_FORWARD_DEPRECATED(gram_schmidt_calibrate, calibrate_gram_schmidt)
IMUCAL_FORWARD_DEPRECATED(six_position_calibrate, calibrate_six_position)
IMUCAL_FORWARD_DEPRECATED(six_position_least_squares, calibrate_six_position_least_squares)
IMUCAL_FORWARD_DEPRECATED(ferraris_calibrate, calibrate_ferraris)

#undef IMUCAL_FORWARD_DEPRECATED
/// @endcond

}  // namespace imucal
