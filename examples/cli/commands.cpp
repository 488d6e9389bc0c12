// The list of commands defined in their own source files (see commands.hpp).
#include "commands.hpp"

namespace imucal::cli {

std::vector<Command> add_extra_commands(CLI::App& /*app*/) {
  std::vector<Command> out;
  return out;
}

}  // namespace imucal::cli
