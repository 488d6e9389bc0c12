# libFuzzer targets (tests/fuzz/README.md), added by the top-level CMakeLists.txt when
# IMUCAL_FUZZ=ON. Needs clang with its libFuzzer and sanitizer runtimes (Debian 12:
# clang and libclang-rt-14-dev, `cmake/install-deps.sh fuzz`). Configure a build
# directory of its own:
#   cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
#     -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIMUCAL_FUZZ=ON -DIMUCAL_BUILD_TESTS=OFF \
#     -DIMUCAL_BUILD_EXAMPLES=OFF -DIMUCAL_BUILD_BENCH=OFF -DIMUCAL_BUILD_DOCS=OFF
#   cmake --build build-fuzz -j2 --target imucal_fuzzers
#   ctest --test-dir build-fuzz -R '^fuzz\.'
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "IMUCAL_FUZZ=ON needs clang (libFuzzer): configure a separate build "
                      "directory with -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
endif()

# Coverage instrumentation and the sanitizers for the code under test; asserts kept
# (-UNDEBUG) so that Eigen's and the library's checks fire too.
set(IMUCAL_FUZZ_COMPILE_FLAGS -fsanitize=fuzzer-no-link,address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -UNDEBUG)
set(IMUCAL_FUZZ_LINK_FLAGS -fsanitize=fuzzer,address,undefined)

# The code under test, compiled again here with the instrumentation: every src/*/*.cpp
# but the numerical methods the parsers do not use (they take most of the build time
# under the sanitizers; a parser that starts to need one fails to link, then take it
# off this list). The library target imucal itself is left as it is.
file(GLOB _lib_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/*/*.cpp")
list(FILTER _lib_sources EXCLUDE REGEX
  "/(stream_applier[a-z0-9_]*|ellipsoid|multi_position|gram_schmidt|six_position|session|procedure|quality|sim|still|statistics|bias)\\.cpp$")
add_library(imucal_fuzz_lib STATIC ${_lib_sources})
target_include_directories(imucal_fuzz_lib PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(imucal_fuzz_lib PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(imucal_fuzz_lib PRIVATE ${IMUCAL_FUZZ_COMPILE_FLAGS})
imucal_target_defaults(imucal_fuzz_lib)

# The BLE wire format (examples/ble/protocol), compiled here so the fuzz build needs
# neither the examples nor their dependencies (CLI11, sdbus-c++).
set(_ble_dir ${PROJECT_SOURCE_DIR}/examples/ble/protocol)
add_library(imucal_fuzz_ble_protocol STATIC ${_ble_dir}/src/protocol.cpp ${_ble_dir}/src/cobs.cpp)
target_include_directories(imucal_fuzz_ble_protocol PUBLIC ${_ble_dir}/include)
target_link_libraries(imucal_fuzz_ble_protocol PUBLIC imucal_fuzz_lib)
target_compile_options(imucal_fuzz_ble_protocol PRIVATE ${IMUCAL_FUZZ_COMPILE_FLAGS})
imucal_target_defaults(imucal_fuzz_ble_protocol)

# Every fuzz target (fuzz_<name>.cpp), with its seed corpus corpus/<name>/ and the
# reproducers of bugs it found, regressions/<name>/.
set(IMUCAL_FUZZ_TARGETS recording_csv csv_stream csv_differential calibration_json
    calibration_csv placement ble_packet cobs imu_tk imucal_json magneto)
add_custom_target(imucal_fuzzers)
foreach(_name ${IMUCAL_FUZZ_TARGETS})
  set(_tgt imucal_fuzz_${_name})
  add_executable(${_tgt} fuzz_${_name}.cpp fuzz_util.hpp)
  set_target_properties(${_tgt} PROPERTIES OUTPUT_NAME fuzz_${_name})
  target_link_libraries(${_tgt} PRIVATE imucal_fuzz_lib)
  if(_name MATCHES "^(ble_packet|cobs)$")
    target_link_libraries(${_tgt} PRIVATE imucal_fuzz_ble_protocol)
  endif()
  target_compile_options(${_tgt} PRIVATE ${IMUCAL_FUZZ_COMPILE_FLAGS})
  target_link_options(${_tgt} PRIVATE ${IMUCAL_FUZZ_LINK_FLAGS})
  imucal_target_defaults(${_tgt})
  add_dependencies(imucal_fuzzers ${_tgt})

  # Replay: every seed and regression input once, as files (libFuzzer runs each and
  # exits non-zero on a crash, leak, sanitizer report, timeout or broken property).
  foreach(_kind corpus regressions)
    file(GLOB _inputs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${_kind}/${_name}/*")
    list(FILTER _inputs EXCLUDE REGEX "/(README[^/]*|\\.gitkeep)$")
    # A regression input gets tighter memory: a parser that is fixed needs little, and
    # a memory blow-up (e.g. quadratic in nesting depth) then fails deterministically.
    if(_kind STREQUAL "regressions")
      set(_limits -timeout=60 -rss_limit_mb=512)
    else()
      set(_limits -timeout=20 -rss_limit_mb=2048)
    endif()
    if(_inputs)
      add_test(NAME fuzz.${_name}.${_kind} COMMAND ${_tgt} ${_limits} ${_inputs})
      set_tests_properties(fuzz.${_name}.${_kind} PROPERTIES TIMEOUT 300
        ENVIRONMENT "IMUCAL_FUZZ_ALL_SETS=1;ASAN_OPTIONS=detect_leaks=1:abort_on_error=0;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
    endif()
  endforeach()
endforeach()

# The seed corpus generator (make_seed_corpus.cpp; not a fuzzer, not built by default):
# writes the simulator-made CSV and calibration seeds into a folder. Built on the
# instrumented code (the coverage hooks are the sanitizer runtime's no-ops here).
add_executable(imucal_fuzz_make_seed_corpus EXCLUDE_FROM_ALL make_seed_corpus.cpp
  ${PROJECT_SOURCE_DIR}/src/sim/sim.cpp)
target_include_directories(imucal_fuzz_make_seed_corpus PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(imucal_fuzz_make_seed_corpus PRIVATE imucal_fuzz_lib)
target_compile_options(imucal_fuzz_make_seed_corpus PRIVATE ${IMUCAL_FUZZ_COMPILE_FLAGS})
target_link_options(imucal_fuzz_make_seed_corpus PRIVATE -fsanitize=address,undefined)
imucal_target_defaults(imucal_fuzz_make_seed_corpus)
