# Unit tests: every tests/test_*.cpp goes into one GoogleTest binary.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB IMUCAL_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
add_executable(imucal_tests ${IMUCAL_TEST_SOURCES} alloc_counter.cpp)
target_link_libraries(imucal_tests PRIVATE imucal::imucal GTest::gtest GTest::gtest_main)
target_include_directories(imucal_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
imucal_target_defaults(imucal_tests)
target_compile_definitions(imucal_tests PRIVATE
  IMUCAL_DATA_DIR_DEFAULT="${IMUCAL_DATA_DIR}"
  IMUCAL_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/tmp")
gtest_discover_tests(imucal_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "IMUCAL_TEST_TMP_DIR=${CMAKE_CURRENT_BINARY_DIR}/tmp")

# CLI tests (shell scripts driving the imucal tool) live in tests/cli/.
if(IMUCAL_BUILD_EXAMPLES AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt")
  add_subdirectory(cli)
endif()

# The README's C++ example is the compiled examples/usage/readme_example.cpp.
add_test(NAME readme.example_in_sync
  COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
          -DEXAMPLE=${PROJECT_SOURCE_DIR}/examples/usage/readme_example.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_sync.cmake)

# The C API from C99 (tests/capi/test_capi_c.c), compiled as C.
add_executable(imucal_capi_c_test capi/test_capi_c.c)
set_target_properties(imucal_capi_c_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(imucal_capi_c_test PRIVATE imucal::capi m)
imucal_target_defaults(imucal_capi_c_test)
if(IMUCAL_SANITIZE)
  # The C test links the C++ library: the sanitizer runtimes need the C++ linker.
  set_target_properties(imucal_capi_c_test PROPERTIES LINKER_LANGUAGE CXX)
endif()
add_test(NAME capi.c99 COMMAND imucal_capi_c_test ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# The shared C library exports imucal_* and nothing else.
if(BUILD_SHARED_LIBS)
  add_test(NAME capi.exports_only_imucal_symbols
    COMMAND bash -c "out=$(nm -D --defined-only '$<TARGET_FILE:imucal_c>' | awk '{print $3}' | grep -v -e '^imucal_' -e '^IMUCAL_C_1$'); if [ -n \"$out\" ]; then echo \"unexpected exports: $out\"; exit 1; fi; nm -D --defined-only '$<TARGET_FILE:imucal_c>' | grep -c ' imucal_'")
endif()

# Packaging: install into a staging prefix, build and run consumer projects against it.
if(NOT IMUCAL_SANITIZE)
  add_test(NAME packaging.consumers
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumers/run_consumers.sh ${PROJECT_BINARY_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/consumers)
  set_tests_properties(packaging.consumers PROPERTIES TIMEOUT 600 RUN_SERIAL ON)
endif()
