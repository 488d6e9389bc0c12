// The commands of the imucal tool, one source file each (see commands.hpp).
#include "commands.hpp"

namespace imucal::cli {

Command add_stats_command(CLI::App& app);       // cmd_stats.cpp
Command add_calibrate_command(CLI::App& app);   // cmd_calibrate.cpp
Command add_check_pose_command(CLI::App& app);  // cmd_check_pose.cpp
Command add_demo_command(CLI::App& app);        // cmd_demo.cpp
Command add_session_command(CLI::App& app);     // cmd_session.cpp
Command add_monitor_command(CLI::App& app);     // cmd_monitor.cpp
Command add_placement_command(CLI::App& app);   // cmd_placement.cpp
Command add_apply_command(CLI::App& app);       // cmd_apply.cpp
Command add_simulate_command(CLI::App& app);    // cmd_simulate.cpp
Command add_noise_command(CLI::App& app);       // cmd_noise.cpp
Command add_import_command(CLI::App& app);      // cmd_import.cpp
Command add_export_command(CLI::App& app);      // cmd_export.cpp
Command add_report_command(CLI::App& app);      // cmd_report.cpp

std::vector<Command> add_commands(CLI::App& app) {
  std::vector<Command> out;
  out.push_back(add_stats_command(app));
  out.push_back(add_calibrate_command(app));
  out.push_back(add_check_pose_command(app));
  out.push_back(add_demo_command(app));
  out.push_back(add_session_command(app));
  out.push_back(add_monitor_command(app));
  out.push_back(add_placement_command(app));
  out.push_back(add_apply_command(app));
  out.push_back(add_simulate_command(app));
  out.push_back(add_noise_command(app));
  out.push_back(add_import_command(app));
  out.push_back(add_export_command(app));
  out.push_back(add_report_command(app));
  return out;
}

}  // namespace imucal::cli
