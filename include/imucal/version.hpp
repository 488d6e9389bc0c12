/// @file version.hpp
/// @brief Library version, in one place (CMake reads it from here).
#pragma once

#define IMUCAL_VERSION_MAJOR 0
#define IMUCAL_VERSION_MINOR 1
#define IMUCAL_VERSION_PATCH 0

/// Version as one number: major * 10000 + minor * 100 + patch.
#define IMUCAL_VERSION_NUMBER \
  (IMUCAL_VERSION_MAJOR * 10000 + IMUCAL_VERSION_MINOR * 100 + IMUCAL_VERSION_PATCH)

namespace imucal {
/// Version of the library the program runs against, as "major.minor.patch".
const char* version_string() noexcept;
/// Version of the library the program runs against, as IMUCAL_VERSION_NUMBER.
int version_number() noexcept;
}  // namespace imucal
