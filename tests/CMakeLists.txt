# Unit tests: every tests/test_*.cpp goes into one GoogleTest binary.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB IMUCAL_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
add_executable(imucal_tests ${IMUCAL_TEST_SOURCES} alloc_counter.cpp)
target_link_libraries(imucal_tests PRIVATE imucal::imucal GTest::gtest GTest::gtest_main)
# The tests also reach the private headers (src/<layer>/*.hpp: fault injection, file helpers).
target_include_directories(imucal_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
imucal_target_defaults(imucal_tests)
target_compile_definitions(imucal_tests PRIVATE
  IMUCAL_DATA_DIR_DEFAULT="${IMUCAL_DATA_DIR}"
  IMUCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/tmp")
if(IMUCAL_SANITIZE)
  # The gyro Monte Carlo (48 fits through automatic differentiation) takes about half an hour
  # unoptimised under ASan; its statistics are checked in the optimised build, its code paths by
  # the other gyro tests in both.
  set_source_files_properties(test_gyro_accuracy.cpp PROPERTIES COMPILE_DEFINITIONS IMUCAL_TEST_SANITIZED=1)
endif()
gtest_discover_tests(imucal_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "IMUCAL_TEST_TMP_DIR=${CMAKE_CURRENT_BINARY_DIR}/tmp")

# CLI tests (shell scripts driving the imucal tool) live in tests/cli/.
if(IMUCAL_BUILD_EXAMPLES AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt")
  add_subdirectory(cli)
endif()
# The report pages in headless Chromium (tests/report/, when chromium is installed).
add_subdirectory(report)

# The JSON Schemas (cmake/schema) against what the tool and the library write: tests/schema/.
if(IMUCAL_BUILD_EXAMPLES)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_subdirectory(schema)
endif()

# The layers of src/ include only their own or lower layers (CONTRIBUTING.md, "Layering");
# the self-test plants one violation of each kind and checks that the checker finds it.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME layering.includes
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.py
          ${PROJECT_SOURCE_DIR})
add_test(NAME layering.checker_selftest
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.py --self-test)

# The README's C++ example is the compiled examples/usage/readme_example.cpp.
add_test(NAME readme.example_in_sync
  COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
          -DEXAMPLE=${PROJECT_SOURCE_DIR}/examples/usage/readme_example.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_sync.cmake)

# The C API from C99, each test compiled as C (cmake/ImucalCProgram.cmake): the basic calls
# (test_capi_c.c); the methods, pose monitor and placement check on data simulated in C
# (capi_test_util.h); the bad-argument sweep over every function; the stream applier.
imucal_add_c_program(imucal_capi_c_test capi/test_capi_c.c)
imucal_add_c_program(imucal_capi_methods_test capi/test_capi_methods.c capi/capi_test_util.h)
imucal_add_c_program(imucal_capi_bad_args_test capi/test_capi_bad_args.c capi/capi_test_util.h)
imucal_add_c_program(imucal_capi_stream_test capi/test_capi_stream.c capi/capi_test_util.h)
add_test(NAME capi.c99 COMMAND imucal_capi_c_test ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME capi.methods COMMAND imucal_capi_methods_test ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME capi.bad_arguments COMMAND imucal_capi_bad_args_test ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# The sweep calls every function imucal.h declares.
add_test(NAME capi.bad_arguments_cover_every_function
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/capi/sweep_covers_api.sh
          ${PROJECT_SOURCE_DIR}/capi/include/imucal.h ${CMAKE_CURRENT_SOURCE_DIR}/capi/test_capi_bad_args.c)
add_test(NAME capi.stream COMMAND imucal_capi_stream_test ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# tests/test_capi_no_alloc.cpp (zero allocations of the C API's hot paths) calls the C API.
target_link_libraries(imucal_tests PRIVATE imucal::capi)

# The ABI guard (capi/abi/README.md): the built shared libimucal_c against the committed dump
# capi/abi/imucal_c.abi, and the guard's rules on a toy library. Shared builds with abidiff.
find_program(IMUCAL_ABIDW abidw)
find_program(IMUCAL_ABIDIFF abidiff)
if(BUILD_SHARED_LIBS AND IMUCAL_ABIDW AND IMUCAL_ABIDIFF)
  add_test(NAME capi.abi_compatible
    COMMAND bash ${PROJECT_SOURCE_DIR}/capi/abi/abi.sh check $<TARGET_FILE:imucal_c>)
  add_test(NAME capi.abi_guard_selftest
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/capi/abi_guard_selftest.sh
            ${PROJECT_SOURCE_DIR}/capi/abi/abi.sh ${CMAKE_CURRENT_BINARY_DIR}/abi_selftest)
endif()

# The Python package imucal (examples/python: src/imucal, its tests in examples/python/tests) on
# the shared C library: imucal_c in shared builds, its shared copy imucal_c_shared
# (capi/CMakeLists.txt) in static ones. python.binding runs the tests from the source tree
# (PYTHONPATH=src); python.package_install (tests/python/package_install.sh) pip-installs the
# package into a fresh venv with the library bundled and runs them against the installed copy.
# Needs a python3 with numpy (Debian's python3-numpy); skipped without one. Not run under the
# sanitizers (the interpreter is not instrumented).
if(NOT IMUCAL_SANITIZE AND (BUILD_SHARED_LIBS OR TARGET imucal_c_shared))
  find_package(Python3 COMPONENTS Interpreter QUIET)
  set(IMUCAL_PYTHON_NUMPY "")
  foreach(_py ${Python3_EXECUTABLE} /usr/bin/python3)
    if(NOT IMUCAL_PYTHON_NUMPY AND EXISTS "${_py}")
      execute_process(COMMAND ${_py} -c "import numpy" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
      if(_rc EQUAL 0)
        set(IMUCAL_PYTHON_NUMPY "${_py}")
      endif()
    endif()
  endforeach()
  if(BUILD_SHARED_LIBS)
    set(_imucal_py_lib $<TARGET_FILE:imucal_c>)
  else()
    set(_imucal_py_lib $<TARGET_FILE:imucal_c_shared>)
  endif()
  set(_imucal_py_cli "")
  if(TARGET imucal_cli)
    set(_imucal_py_cli $<TARGET_FILE:imucal_cli>)
  endif()
  if(IMUCAL_PYTHON_NUMPY)
    add_test(NAME python.binding
      COMMAND ${IMUCAL_PYTHON_NUMPY} -m unittest -v test_imucal test_package
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/examples/python/tests)
    set_tests_properties(python.binding PROPERTIES ENVIRONMENT
      "IMUCAL_C_LIBRARY=${_imucal_py_lib};PYTHONPATH=${PROJECT_SOURCE_DIR}/examples/python/src;PYTHONDONTWRITEBYTECODE=1;IMUCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};IMUCAL_CLI=${_imucal_py_cli}")
    add_test(NAME python.package_install
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/package_install.sh ${IMUCAL_PYTHON_NUMPY}
              ${PROJECT_SOURCE_DIR} ${_imucal_py_lib} ${CMAKE_CURRENT_BINARY_DIR}/python_package
              "${_imucal_py_cli}")
    set_tests_properties(python.package_install PROPERTIES TIMEOUT 900)
  else()
    foreach(_t python.binding python.package_install)
      add_test(NAME ${_t} COMMAND ${CMAKE_COMMAND} -E echo
        "skipped: no python3 with numpy found (install python3-numpy)")
      set_tests_properties(${_t} PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
    endforeach()
  endif()
endif()

# The C example (examples/c/monitor_and_apply.c) on a fixture its script writes.
if(TARGET imucal_monitor_and_apply)
  add_test(NAME capi.example_monitor_and_apply
    COMMAND bash ${PROJECT_SOURCE_DIR}/examples/c/run_example.sh
            $<TARGET_FILE:imucal_monitor_and_apply> ${CMAKE_CURRENT_BINARY_DIR}/example_c)
endif()

# The shared C library exports imucal_* and nothing else.
if(BUILD_SHARED_LIBS)
  add_test(NAME capi.exports_only_imucal_symbols
    COMMAND bash -c "out=$(nm -D --defined-only '$<TARGET_FILE:imucal_c>' | awk '{print $3}' | grep -v -e '^imucal_' -e '^IMUCAL_C_1$'); if [ -n \"$out\" ]; then echo \"unexpected exports: $out\"; exit 1; fi; nm -D --defined-only '$<TARGET_FILE:imucal_c>' | grep -c ' imucal_'")
endif()

# Packaging: install into a staging prefix, build and run consumer projects against it.
if(NOT IMUCAL_SANITIZED)
  add_test(NAME packaging.consumers
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumers/run_consumers.sh ${PROJECT_BINARY_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/consumers)
  set_tests_properties(packaging.consumers PROPERTIES TIMEOUT 600 RUN_SERIAL ON)
  # A consumer asking for C++14: a CMake one is raised to C++17 by imucal::imucal, a
  # pkg-config one gets the "needs C++17" error of include/imucal/result.hpp first.
  foreach(_mode cxx14_cmake cxx14_guard)
    add_test(NAME packaging.${_mode}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumers/run_consumers.sh ${PROJECT_BINARY_DIR}
              ${CMAKE_CURRENT_BINARY_DIR}/consumers_${_mode} ${_mode})
    set_tests_properties(packaging.${_mode} PROPERTIES TIMEOUT 300
      ENVIRONMENT "CXX=${CMAKE_CXX_COMPILER}")
  endforeach()
  # libimucal built inside a consumer with FetchContent, i.e. add_subdirectory (static builds
  # only: the consumer builds libimucal its own way, whatever this build's options).
  if(NOT BUILD_SHARED_LIBS)
    add_test(NAME packaging.fetchcontent
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumers/run_consumers.sh ${PROJECT_BINARY_DIR}
              ${CMAKE_CURRENT_BINARY_DIR}/consumers_fetchcontent fetchcontent)
    set_tests_properties(packaging.fetchcontent PROPERTIES TIMEOUT 1500)
  endif()
endif()

# The API reference renders its formulas offline (local MathJax, cmake/ImucalDocs.cmake): builds
# the docs target and loads its pages in headless Chromium (Debian's chromium; skipped without).
if(IMUCAL_BUILD_DOCS)
  find_program(IMUCAL_CHROMIUM NAMES chromium chromium-browser)
  if(IMUCAL_CHROMIUM)
    add_test(NAME docs.mathjax_offline
      COMMAND bash -c "'${CMAKE_COMMAND}' --build '${PROJECT_BINARY_DIR}' --target docs > '${CMAKE_CURRENT_BINARY_DIR}/docs_build.log' 2>&1 || { cat '${CMAKE_CURRENT_BINARY_DIR}/docs_build.log'; exit 1; }; bash '${CMAKE_CURRENT_SOURCE_DIR}/docs/check_mathjax.sh' '${PROJECT_BINARY_DIR}/docs/html' '${CMAKE_CURRENT_BINARY_DIR}/mathjax_offline' '${IMUCAL_CHROMIUM}'")
    set_tests_properties(docs.mathjax_offline PROPERTIES TIMEOUT 600)
  else()
    add_test(NAME docs.mathjax_offline COMMAND ${CMAKE_COMMAND} -E echo
      "skipped: no chromium found (Debian package chromium)")
    set_tests_properties(docs.mathjax_offline PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  endif()
endif()

# bench/bench_table.py (the README's benchmark table) on synthetic JSON with known ratios.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME bench.table COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench/test_bench_table.py)
  set_tests_properties(bench.table PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
else()
  add_test(NAME bench.table COMMAND ${CMAKE_COMMAND} -E echo "skipped: no python3 found")
  set_tests_properties(bench.table PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
endif()
