/// @file core/raw_gravity.hpp
/// @brief Private: the gravity in the raw input's units of a method's options.
#pragma once

namespace imucal::detail {

/// The magnitude of gravity in the raw input's units that a method's options
/// stand for: `input_gravity` when it is set, otherwise `gravity` (the input is
/// already in the output's units). One rule for every method whose options
/// carry both fields (Gram–Schmidt, six-position, multi-position).
/// @param o the options (any struct with `gravity` and `input_gravity`)
/// @return the gravity in raw units
template <typename Options>
double raw_gravity(const Options& o) {
  return o.input_gravity.value_or(o.gravity);
}

}  // namespace imucal::detail
