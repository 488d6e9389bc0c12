# The imucal command-line tool.
add_executable(imucal_cli imucal.cpp report.cpp methods.cpp)
set_target_properties(imucal_cli PROPERTIES OUTPUT_NAME imucal)
target_link_libraries(imucal_cli PRIVATE imucal::imucal CLI11::CLI11 nlohmann_json::nlohmann_json)
imucal_target_defaults(imucal_cli)
