# imucal_add_c_program(<target> <source>...): a C99 program on the C API (imucal::capi),
# as the C tests (tests/capi) and the C example (examples/c) are built: strict C99, the
# project's warnings and sanitizers. Under a sanitizer it links with the C++ driver (the
# sanitizer runtimes of the C++ library need it); otherwise CMake picks the driver from what
# it links (C++ for the static C++ libraries, C for a shared libimucal_c).
function(imucal_add_c_program tgt)
  add_executable(${tgt} ${ARGN})
  set_target_properties(${tgt} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_link_libraries(${tgt} PRIVATE imucal::capi m)
  imucal_target_defaults(${tgt})
  if(IMUCAL_SANITIZED)
    set_target_properties(${tgt} PROPERTIES LINKER_LANGUAGE CXX)
  endif()
endfunction()
