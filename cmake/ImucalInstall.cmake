# Installation: headers, libraries, CMake package (imucalConfig.cmake) and pkg-config file.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS imucal imucal_c
  EXPORT imucalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The shared libimucal_c beside the static libraries (IMUCAL_BUILD_SHARED_C, static builds).
if(IMUCAL_BUILD_SHARED_C AND TARGET imucal_c_shared)
  install(TARGETS imucal_c_shared
    EXPORT imucalTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# The tools: the imucal command-line tool and imucal-ble (when they are built).
foreach(_tool imucal_cli imucal_ble)
  if(TARGET ${_tool})
    install(TARGETS ${_tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# The licence, the README and the API reference (when `docs` was built before installing).
install(FILES "${PROJECT_SOURCE_DIR}/LICENSE" "${PROJECT_SOURCE_DIR}/README.md"
  DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY "${PROJECT_BINARY_DIR}/docs/html" DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)
# The JSON Schemas of the calibration file, the placement model and every --json output.
install(DIRECTORY "${PROJECT_SOURCE_DIR}/cmake/schema/" DESTINATION "${CMAKE_INSTALL_DATADIR}/imucal/schema")

# Public headers (the private ones live in src/ and are never installed).
install(DIRECTORY "${PROJECT_SOURCE_DIR}/include/imucal"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
install(FILES "${PROJECT_SOURCE_DIR}/capi/include/imucal.h"
              "${PROJECT_BINARY_DIR}/capi/include/imucal_c_export.h"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(IMUCAL_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/imucal")
install(EXPORT imucalTargets NAMESPACE imucal:: DESTINATION "${IMUCAL_CMAKE_DIR}")
configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/imucalConfig.cmake.in"
  "${PROJECT_BINARY_DIR}/imucalConfig.cmake" INSTALL_DESTINATION "${IMUCAL_CMAKE_DIR}")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/imucalConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES "${PROJECT_BINARY_DIR}/imucalConfig.cmake"
              "${PROJECT_BINARY_DIR}/imucalConfigVersion.cmake"
  DESTINATION "${IMUCAL_CMAKE_DIR}")

# Relocatable: the prefix is found from the .pc file's own folder.
file(RELATIVE_PATH IMUCAL_PC_TO_PREFIX "/prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/prefix")
string(REGEX REPLACE "/$" "" IMUCAL_PC_TO_PREFIX "${IMUCAL_PC_TO_PREFIX}")
# The C++ runtime the C library needs (capi/CMakeLists.txt): a static-only install lists it in
# Libs, as a plain `cc main.c $(pkg-config --cflags --libs imucal)` needs it; a shared library
# brings it itself (its DT_NEEDED), so there it is only in Libs.private.
get_target_property(_imucal_runtime imucal_c IMUCAL_CXX_RUNTIME_LIBS)
set(_imucal_runtime_flags "")
foreach(_lib IN LISTS _imucal_runtime)
  if(IS_ABSOLUTE "${_lib}" OR _lib MATCHES "^-")
    string(APPEND _imucal_runtime_flags " ${_lib}")
  else()
    string(APPEND _imucal_runtime_flags " -l${_lib}")
  endif()
endforeach()
string(STRIP "${_imucal_runtime_flags}" _imucal_runtime_flags)
if(BUILD_SHARED_LIBS)
  set(IMUCAL_PC_LIBS "-L\${libdir} -limucal_c -limucal")
  set(IMUCAL_PC_LIBS_PRIVATE "${_imucal_runtime_flags}")
else()
  set(IMUCAL_PC_LIBS "-L\${libdir} -limucal_c -limucal ${_imucal_runtime_flags}")
  set(IMUCAL_PC_LIBS_PRIVATE "")
endif()
string(STRIP "${IMUCAL_PC_LIBS}" IMUCAL_PC_LIBS)
configure_file("${PROJECT_SOURCE_DIR}/cmake/imucal.pc.in" "${PROJECT_BINARY_DIR}/imucal.pc" @ONLY)
install(FILES "${PROJECT_BINARY_DIR}/imucal.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
