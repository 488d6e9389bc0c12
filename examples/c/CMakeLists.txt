# The C API from plain C99: monitor_and_apply (run as ctest capi.example_monitor_and_apply,
# registered in tests/CMakeLists.txt on a fixture examples/c/run_example.sh writes).
imucal_add_c_program(imucal_monitor_and_apply monitor_and_apply.c)
set_target_properties(imucal_monitor_and_apply PROPERTIES OUTPUT_NAME monitor_and_apply)
