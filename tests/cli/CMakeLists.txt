# End-to-end tests of the imucal tool, driven by cli_test.sh.
add_test(NAME cli.end_to_end
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:imucal_cli>
          ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(cli.end_to_end PROPERTIES TIMEOUT 300)
