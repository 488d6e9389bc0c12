# The JSON Schemas of cmake/schema (calibration file, placement model, every --json output)
# and their validator tests/schema/validate.py (python3-jsonschema). The CLI tests validate
# every --json output and calibration file they produce (tests/cli/lib.sh); here: the
# schemas themselves, planted violations, the --json errors, and the calibration files the
# gtest suites write.
add_test(NAME schema.check
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/validate.py check)
add_test(NAME schema.selftest
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/selftest.py $<TARGET_FILE:imucal_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/work-selftest
          ${PROJECT_SOURCE_DIR}/examples/placement/lower_body.json)
add_test(NAME schema.errors
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/errors_test.sh $<TARGET_FILE:imucal_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/work-errors)
# The gtest suites that write calibration files, run into a scratch folder of their own,
# then every calibration file there that the reader accepts must validate (at least one).
add_test(NAME schema.gtest_files
  COMMAND ${CMAKE_COMMAND} -DTESTS=$<TARGET_FILE:imucal_tests> -DIMUCAL=$<TARGET_FILE:imucal_cli>
          -DPYTHON=${Python3_EXECUTABLE} -DVALIDATE=${CMAKE_CURRENT_SOURCE_DIR}/validate.py
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work-gtest
          -P ${CMAKE_CURRENT_SOURCE_DIR}/gtest_files.cmake)
set_tests_properties(schema.selftest schema.errors schema.gtest_files PROPERTIES TIMEOUT 300)
# imucal-ble calibrate --json (cmake/schema/ble-calibrate.schema.json): a real result over a
# serial pty validates, planted violations are caught.
if(TARGET imucal_ble)
  add_test(NAME schema.ble_calibrate
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/ble_calibrate_test.py
            $<TARGET_FILE:imucal_ble> $<TARGET_FILE:imucal_cli> ${CMAKE_CURRENT_BINARY_DIR}/work-ble)
  set_tests_properties(schema.ble_calibrate PROPERTIES TIMEOUT 120)
endif()
