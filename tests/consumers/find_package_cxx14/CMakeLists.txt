# A consumer that asks for C++14 (CMAKE_CXX_STANDARD 14) and links imucal::imucal: the
# target's compile feature cxx_std_17 raises this target to C++17, so it builds.
cmake_minimum_required(VERSION 3.25)
project(imucal_consumer_find_package_cxx14 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 14)
find_package(imucal 0.1 REQUIRED)
# The C++ program of the find_package consumer, unchanged.
add_executable(consumer_cxx14 ../find_package/main.cpp)
target_link_libraries(consumer_cxx14 PRIVATE imucal::imucal)
