# Google Benchmark programs: bench/bench_<concept>.cpp, each with its baseline in the same binary.
function(imucal_add_benchmark name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE imucal::imucal benchmark::benchmark)
  imucal_target_defaults(${name})
endfunction()

imucal_add_benchmark(bench_core)
imucal_add_benchmark(bench_multi_position)
imucal_add_benchmark(bench_pose_monitor)
imucal_add_benchmark(bench_accuracy)
imucal_add_benchmark(bench_stream)
imucal_add_benchmark(bench_allan)
imucal_add_benchmark(bench_gyro_accuracy)
imucal_add_benchmark(bench_whole_imu)
imucal_add_benchmark(bench_csv)
if(TARGET imucal_cli)  # bench_csv also times `imucal apply` (the binary of this build)
  target_compile_definitions(bench_csv PRIVATE IMUCAL_CLI_PATH="$<TARGET_FILE:imucal_cli>")
  add_dependencies(bench_csv imucal_cli)
endif()

# The live BLE path per packet (decode, calibrate, monitor): needs the example reader's
# libraries (IMUCAL_BUILD_EXAMPLES).
if(TARGET imucal_ble_app)
  imucal_add_benchmark(bench_ble)
  target_link_libraries(bench_ble PRIVATE imucal_ble_app imucal_ble_protocol)
endif()

# The stream benchmark once more with -march=native: the baselines (inline loops in the
# user's code) then use this CPU's widest vectors and FMA, as a user tuning for one machine
# would build them. The library itself is the same (runtime-dispatched kernels).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native IMUCAL_HAVE_MARCH_NATIVE)
if(IMUCAL_HAVE_MARCH_NATIVE)
  add_executable(bench_stream_native bench_stream.cpp)
  target_link_libraries(bench_stream_native PRIVATE imucal::imucal benchmark::benchmark)
  imucal_target_defaults(bench_stream_native)
  target_compile_options(bench_stream_native PRIVATE -march=native)
endif()
