# A C consumer of the shared libimucal_c installed beside the static libraries
# (IMUCAL_BUILD_SHARED_C): find_package(imucal) and imucal::capi_shared.
cmake_minimum_required(VERSION 3.25)
project(imucal_consumer_shared_c LANGUAGES C)
find_package(imucal 0.1 REQUIRED)
if(NOT TARGET imucal::capi_shared)
  message(FATAL_ERROR "the installed package has no imucal::capi_shared")
endif()
add_executable(consumer_shared_c ../find_package/main.c)
target_link_libraries(consumer_shared_c PRIVATE imucal::capi_shared)
