/// @file version.hpp
/// @brief Library version (the macros live in version.h, shared with the C API).
#pragma once

#include "imucal/version.h"

namespace imucal {
/// Version of the library the program runs against, as "major.minor.patch".
const char* version_string() noexcept;
/// Version of the library the program runs against, as IMUCAL_VERSION_NUMBER.
int version_number() noexcept;
}  // namespace imucal
