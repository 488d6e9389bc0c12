# schema.gtest_files: runs the gtest suites that save calibration files with their scratch
# folder in WORK, then validates every calibration file they left there (validate.py scan).
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(ENV{IMUCAL_TEST_TMP_DIR} "${WORK}")
execute_process(COMMAND "${TESTS}" "--gtest_filter=CalibrationIo*:Formats*:Session*"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the gtest suites failed (${rc}):\n${out}")
endif()
execute_process(COMMAND "${PYTHON}" "${VALIDATE}" scan "${WORK}" --imucal "${IMUCAL}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "calibration files the gtests wrote do not validate")
endif()
string(REGEX MATCH "([0-9]+) calibration files validated" _ "${out}")
if(NOT CMAKE_MATCH_1 OR CMAKE_MATCH_1 LESS 1)
  message(FATAL_ERROR "the gtest suites left no calibration file to validate in ${WORK}")
endif()
