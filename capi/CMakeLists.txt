# The C API: libimucal_c, target imucal::capi. Only imucal_* symbols are exported.
include(GenerateExportHeader)

# The ABI version (SOVERSION) is IMUCAL_C_ABI_VERSION of include/imucal.h.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/imucal.h" _abi REGEX "^#define IMUCAL_C_ABI_VERSION ")
string(REGEX MATCH "[0-9]+" IMUCAL_C_ABI_VERSION "${_abi}")

add_library(imucal_c src/imucal_c.cpp include/imucal.h)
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
