# The calibration report pages rendered by a real browser: headless Chromium
# loads each page (every method of `imucal calibrate --report`, a magnetometer
# ellipsoid, `imucal session --report`, `imucal report` with the Allan
# deviation), must log no console message (a bad SVG attribute is one), and
# its dumped DOM must hold every plot's SVG elements and labels. The PNGs stay
# in this build folder (tests/report/*.png) as CI artifacts. Runs only where
# Chromium is installed (.ci/run installs it).
find_program(IMUCAL_CHROMIUM NAMES chromium chromium-browser)
if(IMUCAL_CHROMIUM AND IMUCAL_BUILD_EXAMPLES)
  add_test(NAME report.browser
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.sh $<TARGET_FILE:imucal_cli>
            ${IMUCAL_CHROMIUM} ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(report.browser PROPERTIES TIMEOUT 900)
else()
  message(STATUS "imucal: no chromium found: the report.browser test is not run")
endif()
