// The list of commands defined in their own source files (see commands.hpp).
#include "commands.hpp"

namespace imucal::cli {

Command add_session_command(CLI::App& app);
Command add_monitor_command(CLI::App& app);
Command add_placement_command(CLI::App& app);
Command add_apply_command(CLI::App& app);
Command add_simulate_command(CLI::App& app);
Command add_noise_command(CLI::App& app);

std::vector<Command> add_extra_commands(CLI::App& app) {
  std::vector<Command> out;
  out.push_back(add_session_command(app));
  out.push_back(add_monitor_command(app));
  out.push_back(add_placement_command(app));
  out.push_back(add_apply_command(app));
  out.push_back(add_simulate_command(app));
  out.push_back(add_noise_command(app));
  return out;
}

}  // namespace imucal::cli
