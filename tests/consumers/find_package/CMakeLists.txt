# A consumer of the installed package: find_package(imucal), C++ and C API.
cmake_minimum_required(VERSION 3.25)
project(imucal_consumer_find_package LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(imucal 0.1 REQUIRED)
add_executable(consumer_cpp main.cpp)
target_link_libraries(consumer_cpp PRIVATE imucal::imucal)
add_executable(consumer_c main.c)
# The usual way: no LINKER_LANGUAGE override (the package says what a static capi needs).
target_link_libraries(consumer_c PRIVATE imucal::capi)
