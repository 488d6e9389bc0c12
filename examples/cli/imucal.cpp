// imucal: command-line tool of libimucal. main(): the commands are registered
// (commands.cpp, one cmd_<name>.cpp each), the command line parsed, the chosen
// command run.
//
//   imucal stats       statistics of a recording (whole, per segment, per still interval)
//   imucal calibrate   calibrate an accelerometer (gyroscope, magnetometer) from a recording
//   imucal check-pose  check that a still sensor lies in a required pose
//   imucal demo        simulate a sensor, calibrate it, and compare with the truth
//   imucal session     the guided calibration session over a recording
//   imucal monitor     live pose feedback over a replayed recording
//   imucal placement   check every sensor of a body setup
//   imucal apply       apply a calibration file to a recording, streaming
//   imucal simulate    write a simulated recording
//   imucal noise       noise characterisation (Allan deviation) of a still recording
//   imucal import      read another tool's calibration (imu_tk, imucal, Magneto)
//   imucal export      write a calibration in another tool's format (imu_tk, imucal, Fusion, C,
//   Kalibr)
//   imucal report      the calibration report page (HTML, SVG plots) of a recording
//
// Exit status: 0 success, 1 error (message on stderr), 2 bad command line,
// 3 check-pose / monitor / placement out of tolerance.

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/imucal.hpp"
#include "imucal_examples/help.hpp"
#include "options.hpp"

int main(int argc, char** argv) {
  using namespace imucal;
  using namespace imucal::cli;
  CLI::App app{"imucal: calibrate and check inertial sensors (libimucal " +
               std::string(version_string()) + ")"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(version_string()));
  const std::vector<Command> commands = add_commands(app);

  harden_number_options(app);
  examples::prepare_help(app);  // the defaults, then the exit codes, in every --help
  // --json: errors are also a JSON object on stdout (README, "JSON output").
  std::string json_command;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints the help, the version or the usage error
    if (rc == 0) return 0;
    // A usage error: the command is the first argument naming one; --json anywhere.
    bool json = false;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--json") json = true;
      for (const Command& c : commands)
        if (json_command.empty() && arg == c.app->get_name()) json_command = arg;
    }
    if (json) print_json_error(json_command.empty() ? "imucal" : json_command, "usage", e.what());
    return kExitUsage;
  }
  for (const Command& c : commands)
    if (*c.app)
      if (const CLI::Option* o = c.app->get_option_no_throw("--json"); o && o->count() > 0) {
        json_command = c.app->get_name();
        set_json_errors(json_command);
      }
  remove_temporaries_on_signal();
  try {
    for (const Command& c : commands)
      if (*c.app) return c.run();
  } catch (const std::exception& e) {
    std::cerr << "imucal: internal error: " << e.what() << "\n";
    if (!json_command.empty()) print_json_error(json_command, "internal", e.what());
    return kExitError;
  }
  return kExitError;
}
