/* libimucal version, in one place: CMake reads it from here; version.hpp (C++) and
 * imucal.h (C) include it. Plain C preprocessor only. */
#ifndef IMUCAL_VERSION_H
#define IMUCAL_VERSION_H

#define IMUCAL_VERSION_MAJOR 0
#define IMUCAL_VERSION_MINOR 1
#define IMUCAL_VERSION_PATCH 0

/** Version as one number: major * 10000 + minor * 100 + patch. */
#define IMUCAL_VERSION_NUMBER \
  (IMUCAL_VERSION_MAJOR * 10000 + IMUCAL_VERSION_MINOR * 100 + IMUCAL_VERSION_PATCH)

#endif /* IMUCAL_VERSION_H */
