# The C API: libimucal_c, target imucal::capi. Only imucal_* symbols are exported.
include(GenerateExportHeader)

# The ABI version (SOVERSION) is IMUCAL_C_ABI_VERSION of include/imucal.h.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/imucal.h" _abi REGEX "^#define IMUCAL_C_ABI_VERSION ")
string(REGEX MATCH "[0-9]+" IMUCAL_C_ABI_VERSION "${_abi}")

# The sources of libimucal_c (and of its shared copy imucal_c_shared below).
set(IMUCAL_C_SOURCES
  src/imucal_c.cpp src/methods_c.cpp src/ferraris_c.cpp src/monitor_c.cpp src/session_c.cpp
  src/stream_c.cpp src/allan_c.cpp src/gyro_c.cpp)
add_library(imucal_c ${IMUCAL_C_SOURCES}
  src/capi_internal.hpp
  include/imucal.h)
add_library(imucal::capi ALIAS imucal_c)
generate_export_header(imucal_c
  BASE_NAME IMUCAL_C
  EXPORT_MACRO_NAME IMUCAL_C_API
  EXPORT_FILE_NAME "${CMAKE_CURRENT_BINARY_DIR}/include/imucal_c_export.h")
target_include_directories(imucal_c PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(imucal_c PRIVATE imucal::imucal)
imucal_target_defaults(imucal_c)
if(NOT BUILD_SHARED_LIBS)
  target_compile_definitions(imucal_c PUBLIC IMUCAL_C_STATIC_DEFINE)
endif()

# The C++ runtime of a static libimucal_c: the libraries the C++ compiler links implicitly and
# the C compiler does not (stdc++ and m with GCC). A C program links the static archives with
# the C compiler, which leaves them out; imucal::capi carries them as an interface link
# dependency for a link in C ($<LINK_LANGUAGE:C>; a C++ link adds them itself), and the .pc
# file of a static install lists them in Libs (cmake/ImucalInstall.cmake reads the property
# IMUCAL_CXX_RUNTIME_LIBS).
set(_imucal_cxx_runtime "")
foreach(_lib IN LISTS CMAKE_CXX_IMPLICIT_LINK_LIBRARIES)
  if(NOT _lib IN_LIST CMAKE_C_IMPLICIT_LINK_LIBRARIES AND NOT _lib IN_LIST _imucal_cxx_runtime)
    list(APPEND _imucal_cxx_runtime "${_lib}")
  endif()
endforeach()
set_property(TARGET imucal_c PROPERTY IMUCAL_CXX_RUNTIME_LIBS "${_imucal_cxx_runtime}")
if(NOT BUILD_SHARED_LIBS)
  foreach(_lib IN LISTS _imucal_cxx_runtime)
    target_link_libraries(imucal_c INTERFACE "$<$<LINK_LANGUAGE:C>:${_lib}>")
  endforeach()
endif()
set_target_properties(imucal_c PROPERTIES
  C_VISIBILITY_PRESET hidden
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION}
  SOVERSION ${IMUCAL_C_ABI_VERSION}
  EXPORT_NAME capi)
# Export exactly the imucal_* symbols (a version script also hides the C++ library linked
# into it and the vague-linkage symbols of the standard library).
if(BUILD_SHARED_LIBS AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_link_options(imucal_c PRIVATE
    "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/imucal_c.map"
    "LINKER:--exclude-libs,ALL")
  set_property(TARGET imucal_c APPEND PROPERTY LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/imucal_c.map")
endif()

# ABI guard (capi/abi/README.md): the shared library carries debug information so that
# abidw/abidiff see the types of imucal.h; tests/CMakeLists.txt compares it with the
# committed dump capi/abi/imucal_c.abi (ctest capi.abi_compatible).
if(BUILD_SHARED_LIBS AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(imucal_c PRIVATE -g)
endif()

# A shared libimucal_c beside the static libraries (static builds only; in shared builds imucal_c
# is that library): installed with IMUCAL_BUILD_SHARED_C (target imucal::capi_shared), and built
# for the Python ctypes binding's test in any static test build (ctypes needs a shared object).
# Same sources, exports (version script) and file name as a shared imucal_c; its objects keep
# the default visibility, as the export header of a static build defines IMUCAL_C_API empty,
# and the version script alone picks the exported imucal_* symbols.
if(NOT BUILD_SHARED_LIBS AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang"
   AND (IMUCAL_BUILD_SHARED_C OR (IMUCAL_BUILD_TESTS AND NOT IMUCAL_SANITIZED)))
  add_library(imucal_c_shared SHARED ${IMUCAL_C_SOURCES})
  target_include_directories(imucal_c_shared PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(imucal_c_shared PRIVATE imucal::imucal)
  imucal_target_defaults(imucal_c_shared)
  set_target_properties(imucal_c_shared PROPERTIES
    OUTPUT_NAME imucal_c
    VERSION ${PROJECT_VERSION}
    SOVERSION ${IMUCAL_C_ABI_VERSION}
    EXPORT_NAME capi_shared)
  target_link_options(imucal_c_shared PRIVATE
    "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/imucal_c.map" "LINKER:--exclude-libs,ALL")
  set_property(TARGET imucal_c_shared APPEND PROPERTY LINK_DEPENDS
    "${CMAKE_CURRENT_SOURCE_DIR}/imucal_c.map")
  add_library(imucal::capi_shared ALIAS imucal_c_shared)
endif()
