# A C-only consumer of the installed package: project(LANGUAGES C) and find_package(imucal),
# linking imucal::capi the usual way (no LINKER_LANGUAGE CXX, no C++ compiler enabled). A static
# imucal::capi carries its C++ runtime as an interface link dependency.
cmake_minimum_required(VERSION 3.25)
project(imucal_consumer_find_package_c LANGUAGES C)
find_package(imucal 0.1 REQUIRED)
add_executable(consumer_c_only main.c)
target_link_libraries(consumer_c_only PRIVATE imucal::capi)
