cmake_minimum_required(VERSION 3.25)

# The version lives in include/imucal/version.h only.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/imucal/version.h" _imucal_ver
     REGEX "^#define IMUCAL_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(_part MAJOR MINOR PATCH)
  string(REGEX MATCH "IMUCAL_VERSION_${_part} ([0-9]+)" _m "${_imucal_ver}")
  set(IMUCAL_VERSION_${_part} "${CMAKE_MATCH_1}")
endforeach()

project(imucal
  VERSION ${IMUCAL_VERSION_MAJOR}.${IMUCAL_VERSION_MINOR}.${IMUCAL_VERSION_PATCH}
  DESCRIPTION "Calibration and placement checking of wearable inertial sensor systems"
  LANGUAGES C CXX)

# Tests, benchmarks, examples and docs default on only when libimucal is the
# top-level project (not when it is added with add_subdirectory).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(IMUCAL_MASTER_PROJECT ON)
else()
  set(IMUCAL_MASTER_PROJECT OFF)
endif()

option(BUILD_SHARED_LIBS "Build libimucal as a shared library" OFF)
option(IMUCAL_BUILD_TESTS "Build the unit tests" ${IMUCAL_MASTER_PROJECT})
option(IMUCAL_BUILD_BENCH "Build the Google Benchmark programs" ${IMUCAL_MASTER_PROJECT})
option(IMUCAL_BUILD_EXAMPLES "Build the imucal command-line tool and examples" ${IMUCAL_MASTER_PROJECT})
option(IMUCAL_BUILD_DOCS "Add the 'docs' target (Doxygen)" ${IMUCAL_MASTER_PROJECT})
option(IMUCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(IMUCAL_TSAN "Build with ThreadSanitizer (not with IMUCAL_SANITIZE)" OFF)
option(IMUCAL_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only, own build dir)" OFF)
option(IMUCAL_INSTALL "Add the install rules (cmake --install)" ${IMUCAL_MASTER_PROJECT})
option(IMUCAL_BUILD_SHARED_C
       "Static builds: also build and install a shared libimucal_c (imucal::capi_shared)"
       ${IMUCAL_MASTER_PROJECT})
set(IMUCAL_DATA_DIR "$ENV{IMUCAL_DATA_DIR}" CACHE PATH
    "Folder of the real reference recordings (shared/data); tests needing it skip when empty")

if(IMUCAL_SANITIZE AND IMUCAL_TSAN)
  message(FATAL_ERROR "IMUCAL_SANITIZE=ON (AddressSanitizer + UBSan) and IMUCAL_TSAN=ON "
                      "(ThreadSanitizer) cannot be combined in one build: configure a build "
                      "directory for each (cmake --preset asan, cmake --preset tsan)")
endif()

# Testing is on before any subdirectory adds a test (tests/, tests/fuzz, examples/ble).
# CTEST_TARGETS_ADDED keeps CTest's dashboard targets (Experimental, Nightly, ...) out.
if(IMUCAL_BUILD_TESTS OR IMUCAL_FUZZ)
  set_property(GLOBAL PROPERTY CTEST_TARGETS_ADDED 1)
  include(CTest)
endif()

# Release by default, but only as the top-level project: a parent project's build type is its own.
if(IMUCAL_MASTER_PROJECT AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ImucalWarnings)
include(ImucalCProgram)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)

add_subdirectory(src)
add_subdirectory(capi)

if(IMUCAL_BUILD_EXAMPLES)
  find_package(CLI11 2.0 REQUIRED)
  add_subdirectory(examples)
endif()

if(IMUCAL_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# The fuzz targets and their corpus replay tests (tests/fuzz/README.md).
if(IMUCAL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(IMUCAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(IMUCAL_BUILD_DOCS)
  include(ImucalDocs)
endif()

if(IMUCAL_INSTALL)
  include(ImucalInstall)
endif()
