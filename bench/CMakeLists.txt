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
