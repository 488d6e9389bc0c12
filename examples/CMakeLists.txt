add_subdirectory(cli)

# The C++ usage example of README.md, compiled so it stays true
# (tests/readme_sync.cmake checks that the README shows this very file).
add_executable(readme_example usage/readme_example.cpp)
target_link_libraries(readme_example PRIVATE imucal::imucal)
imucal_target_defaults(readme_example)
