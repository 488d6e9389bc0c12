// Registration of the commands, one source file each (cmd_<name>.cpp). Each
// add_<name>_command() adds its subcommand to the app and returns the function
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

/// Adds every command to the app, in the order --help lists them. Each
/// cmd_<name>.cpp adds its own line to commands.cpp.
std::vector<Command> add_commands(CLI::App& app);

}  // namespace imucal::cli
