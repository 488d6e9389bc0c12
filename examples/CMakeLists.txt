# What the CLI and imucal-ble share (gauge, axis parser, calibration loading, exit codes).
add_subdirectory(common)
add_subdirectory(cli)
add_subdirectory(c)

# The C++ usage example of README.md, compiled so it stays true
# (tests/readme_sync.cmake checks that the README shows this very file).
add_executable(readme_example usage/readme_example.cpp)
target_link_libraries(readme_example PRIVATE imucal::imucal)
imucal_target_defaults(readme_example)

# The BLE / serial reader of an MPU-6050 board (imucal-ble) and its wire format.
add_subdirectory(ble)
