# The imucal command-line tool: every .cpp in this folder.
file(GLOB IMUCAL_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(imucal_cli ${IMUCAL_CLI_SOURCES})
set_target_properties(imucal_cli PROPERTIES OUTPUT_NAME imucal)
target_link_libraries(imucal_cli PRIVATE imucal_examples_common imucal::imucal CLI11::CLI11 nlohmann_json::nlohmann_json)
imucal_target_defaults(imucal_cli)
