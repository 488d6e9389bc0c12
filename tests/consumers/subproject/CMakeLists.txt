# libimucal built inside a consumer's own build: FetchContent_Declare(URL <archive>) and
# FetchContent_MakeAvailable (which adds it with add_subdirectory, as a vendored copy would be).
# Checks that a subproject libimucal keeps to itself: it leaves the parent's build type alone
# (none here), adds no tests, benchmarks, examples, docs or install rules of its own, and
# gives the parent imucal::imucal and imucal::capi.
cmake_minimum_required(VERSION 3.25)
project(imucal_consumer_subproject LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(_build_type_before "${CMAKE_BUILD_TYPE}")
if(NOT IMUCAL_FETCH_URL)
  message(FATAL_ERROR "set IMUCAL_FETCH_URL to an archive of libimucal")
endif()
include(FetchContent)
FetchContent_Declare(imucal URL "${IMUCAL_FETCH_URL}")
FetchContent_MakeAvailable(imucal)
if(NOT "${CMAKE_BUILD_TYPE}" STREQUAL "${_build_type_before}")
  message(FATAL_ERROR "libimucal changed the parent's CMAKE_BUILD_TYPE from "
                      "'${_build_type_before}' to '${CMAKE_BUILD_TYPE}'")
endif()
foreach(_t imucal_tests imucal_cli bench_core docs)
  if(TARGET ${_t})
    message(FATAL_ERROR "libimucal as a subproject added its target '${_t}'")
  endif()
endforeach()
add_executable(consumer_cpp ../find_package/main.cpp)
target_link_libraries(consumer_cpp PRIVATE imucal::imucal)
add_executable(consumer_c ../find_package/main.c)
target_link_libraries(consumer_c PRIVATE imucal::capi)
install(TARGETS consumer_cpp consumer_c)
