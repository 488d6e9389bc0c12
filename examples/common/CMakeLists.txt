# What the example tools share (imucal and imucal-ble): exit codes, the tilt
# gauge, the axis parser over imucal::parse_pose(), loading a calibration file
# and checking its blocks, the per-pose table (pose_table), the SVG writer and the
# calibration report page (report_html), the --help form (help). A small static library; public headers
# only of libimucal.
add_library(imucal_examples_common STATIC src/common.cpp src/pose_table.cpp src/svg.cpp
                                          src/report_html.cpp src/help.cpp)
target_include_directories(imucal_examples_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(imucal_examples_common PUBLIC imucal::imucal CLI11::CLI11)
imucal_target_defaults(imucal_examples_common)
