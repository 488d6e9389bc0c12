# The C API from plain C99: monitor_and_apply (run as ctest capi.example_monitor_and_apply,
# registered in tests/CMakeLists.txt on a fixture examples/c/run_example.sh writes).
add_executable(imucal_monitor_and_apply monitor_and_apply.c)
set_target_properties(imucal_monitor_and_apply PROPERTIES
  OUTPUT_NAME monitor_and_apply C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(imucal_monitor_and_apply PRIVATE imucal::capi m)
imucal_target_defaults(imucal_monitor_and_apply)
if(IMUCAL_SANITIZE OR NOT BUILD_SHARED_LIBS)
  # a static libimucal_c needs the C++ runtime: link with the C++ driver
  set_target_properties(imucal_monitor_and_apply PROPERTIES LINKER_LANGUAGE CXX)
endif()
