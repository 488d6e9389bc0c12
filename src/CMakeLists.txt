# The C++ library. Every src/*.cpp is part of it.
file(GLOB IMUCAL_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
file(GLOB IMUCAL_HEADERS CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/include/imucal/*.hpp")

add_library(imucal ${IMUCAL_SOURCES} ${IMUCAL_HEADERS})
add_library(imucal::imucal ALIAS imucal)
target_include_directories(imucal PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(imucal PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
imucal_target_defaults(imucal)
# The stream applier's kernels promise equal results on every kernel (no FMA
# contraction of a product and a sum; AVX-512F has FMA instructions).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(
    ${CMAKE_CURRENT_SOURCE_DIR}/stream_applier_portable.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/stream_applier_avx2.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/stream_applier_avx512.cpp
    PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
endif()
# The gyroscope multi-position fit differentiates through the whole integration with
# Eigen::AutoDiff: unoptimised (Debug sanitizer builds) one fit takes about 10 s instead of
# 0.1 s, so that file is optimised there too (it is still instrumented by the sanitizers).
if(IMUCAL_SANITIZE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/gyro_multi_position.cpp
    PROPERTIES COMPILE_OPTIONS "-O2")
endif()
set_target_properties(imucal PROPERTIES
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME imucal)
