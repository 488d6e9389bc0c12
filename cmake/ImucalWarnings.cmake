# Warning and sanitizer flags of every project target, applied directly (not through
# interface libraries, which would leak into the installed export set).
set(IMUCAL_WARNING_FLAGS "")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(IMUCAL_WARNING_FLAGS -Wall -Wextra -Wpedantic -Werror=return-type)
endif()
set(IMUCAL_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)

# imucal_target_defaults(<target>): warnings + sanitizers for a project target.
function(imucal_target_defaults tgt)
  target_compile_options(${tgt} PRIVATE ${IMUCAL_WARNING_FLAGS})
  if(IMUCAL_SANITIZE)
    target_compile_options(${tgt} PRIVATE ${IMUCAL_SANITIZE_FLAGS})
    target_link_options(${tgt} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()
