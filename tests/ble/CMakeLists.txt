# Tests of the BLE / serial example (examples/ble), added from examples/ble/CMakeLists.txt.
find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests of the wire format (encoder, decoder, COBS, fuzzing) and of the live
# calibration's per-packet path (calibrate.hpp, driven without a transport).
add_executable(imucal_ble_tests
  test_ble_protocol.cpp test_ble_cobs.cpp test_ble_fuzz.cpp test_ble_calibrate.cpp
  ${PROJECT_SOURCE_DIR}/tests/alloc_counter.cpp)
target_link_libraries(imucal_ble_tests PRIVATE imucal_ble_app imucal_ble_protocol imucal::imucal
                      GTest::gtest GTest::gtest_main)
target_include_directories(imucal_ble_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(imucal_ble_tests PRIVATE
  IMUCAL_DATA_DIR_DEFAULT="${IMUCAL_DATA_DIR}"
  IMUCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
imucal_target_defaults(imucal_ble_tests)
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/tmp")

# The tests (testing is enabled by the top-level include(CTest) before examples/ is added).
gtest_discover_tests(imucal_ble_tests TEST_PREFIX "ble." DISCOVERY_TIMEOUT 60
                     DISCOVERY_MODE PRE_TEST)
set(_dir "${PROJECT_SOURCE_DIR}/tests/ble")
set(_work "${PROJECT_BINARY_DIR}/tests/ble-work")
# --help of every subcommand (defaults, units, exit codes) and the usage errors (exit 2).
add_test(NAME ble.help COMMAND python3 ${_dir}/help_test.py $<TARGET_FILE:imucal_ble> ${_work}/help)
set_tests_properties(ble.help PROPERTIES TIMEOUT 120)
# The serial reader through a pseudo-terminal pair.
add_test(NAME ble.serial_pty
  COMMAND python3 ${_dir}/serial_test.py $<TARGET_FILE:imucal_ble> ${_work}/serial)
set_tests_properties(ble.serial_pty PROPERTIES TIMEOUT 120)
# imucal-ble calibrate end to end, keys typed into a pseudo-terminal: a simulated
# session (imucal simulate) over a serial pty pair, and over the fake BlueZ below.
if(TARGET imucal_cli)
  add_test(NAME ble.calibrate_serial_pty
    COMMAND python3 ${_dir}/calibrate_test.py $<TARGET_FILE:imucal_ble> $<TARGET_FILE:imucal_cli>
            ${_work}/calibrate-serial serial)
  set_tests_properties(ble.calibrate_serial_pty PROPERTIES TIMEOUT 240)
endif()
# scan and stream against a fake BlueZ on a private dbus-daemon.
get_property(_have_sdbus GLOBAL PROPERTY IMUCAL_BLE_HAVE_SDBUS)
if(_have_sdbus)
  add_test(NAME ble.dbus_fake_bluez
    COMMAND python3 ${_dir}/dbus_test.py $<TARGET_FILE:imucal_ble> ${_work}/dbus)
  set_tests_properties(ble.dbus_fake_bluez PROPERTIES TIMEOUT 180)
  if(TARGET imucal_cli)
    add_test(NAME ble.calibrate_fake_bluez_pty
      COMMAND python3 ${_dir}/calibrate_test.py $<TARGET_FILE:imucal_ble>
              $<TARGET_FILE:imucal_cli> ${_work}/calibrate-dbus ble)
    set_tests_properties(ble.calibrate_fake_bluez_pty PROPERTIES TIMEOUT 300)
  endif()
endif()
