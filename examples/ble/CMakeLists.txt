# Example: reading an MPU-6050 sensor board over Bluetooth LE (BlueZ, D-Bus) or a
# serial line into libimucal. See PROTOCOL.md for the wire format.

# The packet format: encoder, decoder, COBS. No D-Bus; a small static library the
# reader and its tests link.
add_library(imucal_ble_protocol STATIC protocol/src/protocol.cpp protocol/src/cobs.cpp)
target_include_directories(imucal_ble_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/protocol/include)
target_link_libraries(imucal_ble_protocol PUBLIC imucal::imucal)
imucal_target_defaults(imucal_ble_protocol)

# The reader, imucal-ble: the serial transport always, the BLE transport (scan,
# stream) when sdbus-c++ is found.
find_package(sdbus-c++ QUIET)
# What imucal-ble does with the packets (stream / serial sessions and the live
# calibration), without a transport: a static library its tests drive directly.
add_library(imucal_ble_app STATIC session.cpp calibrate.cpp)
target_include_directories(imucal_ble_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(imucal_ble_app PUBLIC imucal_ble_protocol imucal_examples_common
                      imucal::imucal PRIVATE nlohmann_json::nlohmann_json)
imucal_target_defaults(imucal_ble_app)
set(IMUCAL_BLE_SOURCES main.cpp serial.cpp)
if(TARGET SDBusCpp::sdbus-c++)
  list(APPEND IMUCAL_BLE_SOURCES bluez.cpp)
endif()
add_executable(imucal_ble ${IMUCAL_BLE_SOURCES})
set_target_properties(imucal_ble PROPERTIES OUTPUT_NAME imucal-ble)
target_link_libraries(imucal_ble PRIVATE imucal_ble_app imucal_ble_protocol imucal_examples_common imucal::imucal CLI11::CLI11
                      nlohmann_json::nlohmann_json)
if(TARGET SDBusCpp::sdbus-c++)
  target_link_libraries(imucal_ble PRIVATE SDBusCpp::sdbus-c++)
  target_compile_definitions(imucal_ble PRIVATE IMUCAL_BLE_HAVE_SDBUS=1)
  set_property(GLOBAL PROPERTY IMUCAL_BLE_HAVE_SDBUS ON)
else()
  message(STATUS "imucal-ble: sdbus-c++ not found, building the serial transport only")
endif()
imucal_target_defaults(imucal_ble)

# Tests (tests/ble): the wire format's unit tests and the reader end to end.
if(IMUCAL_BUILD_TESTS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/ble ${CMAKE_CURRENT_BINARY_DIR}/tests)
endif()
