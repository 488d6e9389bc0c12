# The C++ library. Every src/<layer>/*.cpp is part of it; the layers and the rule of
# which may include which are in CONTRIBUTING.md (checked by the layering.includes test).
set(IMUCAL_LAYERS core io stream methods procedures live sim)
set(IMUCAL_SOURCES)
foreach(_layer IN LISTS IMUCAL_LAYERS)
  file(GLOB _files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${_layer}/*.cpp"
       "${CMAKE_CURRENT_SOURCE_DIR}/${_layer}/*.hpp")
  list(APPEND IMUCAL_SOURCES ${_files})
endforeach()
file(GLOB IMUCAL_HEADERS CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/include/imucal/*.hpp")

add_library(imucal ${IMUCAL_SOURCES} ${IMUCAL_HEADERS})
add_library(imucal::imucal ALIAS imucal)
target_include_directories(imucal PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# Private headers (src/<layer>/*.hpp, included as "layer/name.hpp"): never installed.
target_include_directories(imucal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# A consumer compiled as C++14 is raised to C++17 by CMake (the public headers need it).
target_compile_features(imucal PUBLIC cxx_std_17)
target_link_libraries(imucal PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
imucal_target_defaults(imucal)
# The stream applier's kernels promise equal results on every kernel (no FMA
# contraction of a product and a sum; AVX-512F has FMA instructions).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(
    ${CMAKE_CURRENT_SOURCE_DIR}/stream/stream_applier_portable.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/stream/stream_applier_avx2.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/stream/stream_applier_avx512.cpp
    PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
endif()
# The gyroscope multi-position fit differentiates through the whole integration with
# Eigen::AutoDiff: unoptimised (Debug sanitizer builds) one fit takes about 10 s instead of
# 0.1 s, so that file is optimised there too (it is still instrumented by the sanitizers).
if(IMUCAL_SANITIZE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/methods/gyro_multi_position.cpp
    PROPERTIES COMPILE_OPTIONS "-O2")
endif()
set_target_properties(imucal PROPERTIES
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME imucal)
