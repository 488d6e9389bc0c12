// Registration of the commands that live in their own source files. Each
// add_*_command() adds its subcommand to the app and returns the function
// that runs it once the command line is parsed (the arguments it binds live
// as long as that function).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace imucal::cli {

/// A registered subcommand and the function that runs it (returns the exit status).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// The commands defined outside imucal.cpp, in the order they are listed in
/// --help. Each source file adds its own line to commands.cpp.
std::vector<Command> add_extra_commands(CLI::App& app);

}  // namespace imucal::cli
