# Warning and sanitizer flags of every project target, applied directly (not through
# interface libraries, which would leak into the installed export set).
set(IMUCAL_WARNING_FLAGS "")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(IMUCAL_WARNING_FLAGS -Wall -Wextra -Wpedantic -Werror=return-type)
endif()
# IMUCAL_SANITIZE: AddressSanitizer + UndefinedBehaviorSanitizer (preset asan).
set(IMUCAL_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
set(IMUCAL_SANITIZE_LINK_FLAGS -fsanitize=address,undefined)
# IMUCAL_TSAN: ThreadSanitizer (preset tsan); it cannot be combined with ASan.
set(IMUCAL_TSAN_FLAGS -fsanitize=thread -fno-omit-frame-pointer)
set(IMUCAL_TSAN_LINK_FLAGS -fsanitize=thread)
if(IMUCAL_SANITIZE OR IMUCAL_TSAN)
  set(IMUCAL_SANITIZED ON)
else()
  set(IMUCAL_SANITIZED OFF)
endif()

# imucal_target_defaults(<target>): warnings + sanitizers for a project target.
function(imucal_target_defaults tgt)
  target_compile_options(${tgt} PRIVATE ${IMUCAL_WARNING_FLAGS})
  if(IMUCAL_SANITIZE)
    target_compile_options(${tgt} PRIVATE ${IMUCAL_SANITIZE_FLAGS})
    target_link_options(${tgt} PRIVATE ${IMUCAL_SANITIZE_LINK_FLAGS})
  elseif(IMUCAL_TSAN)
    target_compile_options(${tgt} PRIVATE ${IMUCAL_TSAN_FLAGS})
    target_link_options(${tgt} PRIVATE ${IMUCAL_TSAN_LINK_FLAGS})
  endif()
endfunction()
