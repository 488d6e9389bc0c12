# Warning and sanitizer flags shared by every target of the project.
add_library(imucal_warnings INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(imucal_warnings INTERFACE
    -Wall -Wextra -Wpedantic -Werror=return-type)
endif()

add_library(imucal_sanitize INTERFACE)
if(IMUCAL_SANITIZE)
  target_compile_options(imucal_sanitize INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(imucal_sanitize INTERFACE -fsanitize=address,undefined)
endif()

# imucal_target_defaults(<target>): warnings + sanitizers for a project target.
function(imucal_target_defaults tgt)
  target_link_libraries(${tgt} PRIVATE imucal_warnings imucal_sanitize)
endfunction()
