# Unit tests: every tests/test_*.cpp goes into one GoogleTest binary.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB IMUCAL_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
add_executable(imucal_tests ${IMUCAL_TEST_SOURCES})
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
