# 'docs' target: Doxygen HTML of the public C++ and C headers.
find_package(Doxygen)
if(DOXYGEN_FOUND)
  set(DOXYGEN_PROJECT_NAME "libimucal")
  set(DOXYGEN_PROJECT_NUMBER "${PROJECT_VERSION}")
  set(DOXYGEN_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/docs")
  set(DOXYGEN_USE_MDFILE_AS_MAINPAGE "${PROJECT_SOURCE_DIR}/README.md")
  set(DOXYGEN_EXTRACT_ALL NO)
  # every public declaration is documented (a missing comment is a warning, hence an error)
  set(DOXYGEN_WARN_IF_UNDOCUMENTED YES)
  set(DOXYGEN_GENERATE_LATEX NO)
  # zero warnings: any warning fails the build (after all of them are printed)
  set(DOXYGEN_WARN_AS_ERROR FAIL_ON_WARNINGS)
  # formulas of the pages in cmake/docs/ and the headers, rendered in the browser
  set(DOXYGEN_USE_MATHJAX YES)
  # the README's screenshot (cmake/docs/images/report.png) is copied into the HTML
  set(DOXYGEN_IMAGE_PATH "${CMAKE_CURRENT_LIST_DIR}/docs/images")
  # MathJax from Debian's libjs-mathjax, so the formulas render offline: the pages load it from
  # html/mathjax, a link to /usr/share/javascript/mathjax made after Doxygen ran (as Debian's
  # own documentation packages do). Without the package the pages fall back to the CDN.
  set(IMUCAL_MATHJAX_DIR "/usr/share/javascript/mathjax" CACHE PATH
      "Local MathJax 2 (Debian libjs-mathjax) the API reference uses")
  if(EXISTS "${IMUCAL_MATHJAX_DIR}/MathJax.js")
    set(DOXYGEN_MATHJAX_RELPATH "mathjax")
    set(_imucal_mathjax_link COMMAND ${CMAKE_COMMAND} -E create_symlink "${IMUCAL_MATHJAX_DIR}"
                             "${PROJECT_BINARY_DIR}/docs/html/mathjax")
  else()
    message(STATUS "docs: no local MathJax at ${IMUCAL_MATHJAX_DIR} (install libjs-mathjax): "
                   "the formulas load MathJax from the network")
    set(_imucal_mathjax_link "")
  endif()
  # imucal.h's export macro (generated header) is not part of the documented API
  set(DOXYGEN_ENABLE_PREPROCESSING YES)
  set(DOXYGEN_MACRO_EXPANSION YES)
  set(DOXYGEN_EXPAND_ONLY_PREDEF YES)
  set(DOXYGEN_PREDEFINED "IMUCAL_C_API=")
  doxygen_add_docs(docs
    "${PROJECT_SOURCE_DIR}/README.md"
    "${CMAKE_CURRENT_LIST_DIR}/docs/model.md"
    "${CMAKE_CURRENT_LIST_DIR}/docs/procedure.md"
    "${CMAKE_CURRENT_LIST_DIR}/docs/methods.md"
    "${CMAKE_CURRENT_LIST_DIR}/docs/derivations.md"
    "${CMAKE_CURRENT_LIST_DIR}/docs/session.md"
    "${CMAKE_CURRENT_LIST_DIR}/docs/formats.md"
    "${CMAKE_CURRENT_LIST_DIR}/docs/performance.md"
    "${PROJECT_SOURCE_DIR}/include"
    "${PROJECT_SOURCE_DIR}/capi/include"
    COMMENT "Generating the libimucal API reference with Doxygen")
  if(_imucal_mathjax_link)
    add_custom_command(TARGET docs POST_BUILD
      COMMAND ${CMAKE_COMMAND} -E rm -f "${PROJECT_BINARY_DIR}/docs/html/mathjax"
      ${_imucal_mathjax_link}
      COMMENT "Linking the API reference to the local MathJax (${IMUCAL_MATHJAX_DIR})")
  endif()
else()
  add_custom_target(docs
    COMMAND ${CMAKE_COMMAND} -E echo "doxygen not found: run cmake/install-deps.sh"
    COMMAND ${CMAKE_COMMAND} -E false)
endif()
