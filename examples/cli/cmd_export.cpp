// imucal export: a calibration file in another tool's format (imu_tk,
// imucal's Python JSON, Fusion, a C header for firmware, Kalibr's imu.yaml,
// or the calibration file itself normalised). The conversions are the
// library's (imucal/formats.hpp, imucal/kalibr.hpp); the output goes through
// write_file_atomic() and is never one of the inputs.
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/calibration_io.hpp"
#include "imucal/formats.hpp"
#include "imucal/kalibr.hpp"
#include "imucal/output_file.hpp"

namespace imucal::cli {
namespace {

struct ExportArgs {
  std::string calibration;
  std::string format;
  std::string output = "-";
  std::string block;
  std::string rostopic = "/imu0";
  std::string guard = "IMUCAL_CALIBRATION_H";
  bool random_walk_bound = false;
};

int cmd_export(const ExportArgs& a, const CLI::App& c) {
  if (a.format != "imu_tk" && !a.block.empty())
    return fail_usage("--block chooses the triad of --format imu_tk; --format " + a.format +
                      " writes every block it can hold: leave --block out");
  if (a.format != "kalibr" && (c.count("--rostopic") > 0 || a.random_walk_bound))
    return fail_usage("--rostopic and --random-walk-bound are for --format kalibr; leave them out");
  if (a.format != "c-header" && c.count("--guard") > 0)
    return fail_usage("--guard is for --format c-header; leave it out");
  if (a.calibration == "-")
    return fail_usage("--calibration must name a calibration file (standard input is not read)");
  if (auto st = check_output_is_not_input(a.output, "--output", {{a.calibration, "--calibration"}});
      !st)
    return fail(st.error());
  auto cal = load_calibration(a.calibration);
  if (!cal) return fail(make_error(cal.error().code, "--calibration: " + cal.error().message));

  ExportText out;
  if (a.format == "kalibr") {
    KalibrFileOptions ko;
    ko.rostopic = a.rostopic;
    ko.missing_random_walk = a.random_walk_bound ? MissingRandomWalk::upper_bound
                                                 : MissingRandomWalk::error;
    auto y = kalibr_imu_yaml(*cal, ko);
    if (!y) {
      std::string m = y.error().message;
      const std::string hint = " (or write its upper bound explicitly)";
      if (const auto at = m.find(hint); at != std::string::npos)
        m.replace(at, hint.size(), "; or write its upper bound with --random-walk-bound");
      return fail(make_error(y.error().code, "--calibration " + a.calibration + ": " + m));
    }
    out.text = std::move(*y);
  } else {
    ExportFormat f = a.format == "imu_tk"        ? ExportFormat::imu_tk
                     : a.format == "imucal-json" ? ExportFormat::imucal_json
                     : a.format == "fusion"      ? ExportFormat::fusion
                     : a.format == "c-header"    ? ExportFormat::c_header
                                                 : ExportFormat::json;
    ExportOptions eo;
    if (!a.block.empty()) {
      auto k = parse_block_kind(a.block);
      if (!k) return fail_usage("--block: " + k.error().message);
      eo.block = *k;
    }
    eo.c_header.source_name = a.calibration;
    eo.c_header.guard = a.guard;
    auto r = export_calibration(*cal, f, eo);
    if (!r) {
      std::string m = r.error().message;
      if (ends_with(m, ": choose the block"))
        m += " with --block accelerometer or --block gyroscope";
      const std::string explicitly = "explicitly to write";
      if (const auto at = m.find(explicitly); at != std::string::npos)
        m.replace(at, explicitly.size(), "with --block magnetometer to write");
      if (c.count("--guard") > 0 && m.find("include guard") != std::string::npos)
        return fail_usage("--guard: " + m);
      return fail(make_error(r.error().code, "--calibration " + a.calibration + ": " + m));
    }
    out = std::move(*r);
  }
  for (const std::string& w : out.warnings) std::cerr << "imucal: warning: " << w << "\n";
  report_removed_stale(remove_stale_temporaries(a.output));
  if (auto st = write_file_atomic(a.output, out.text); !st) return fail(st.error());
  if (a.output != "-")
    std::cout << "exported " << a.calibration << " as " << a.format << " to " << a.output << "\n";
  return 0;
}

}  // namespace

Command add_export_command(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* c = app.add_subcommand(
      "export",
      "Write a calibration file in another tool's format (imu_tk, imucal, Fusion, C, Kalibr)");
  c->add_option("--calibration", args->calibration, "The calibration file (JSON or CSV)")
      ->required();
  c->add_option("--format", args->format,
                "imu_tk (one triad, imu_tk's text file), imucal-json (imucal's Python JSON), "
                "fusion (Fusion's C constants), c-header (C99 header for firmware), kalibr "
                "(imu.yaml from the noise model), json (this file normalised)")
      ->required()
      ->check(CLI::IsMember({"imu_tk", "imucal-json", "fusion", "c-header", "kalibr", "json"}));
  c->add_option("-o,--output", args->output, "Output file (- for standard output)")
      ->capture_default_str();
  c->add_option("--block", args->block,
                "--format imu_tk: the triad to write, accelerometer, gyroscope or magnetometer")
      ->check(CLI::IsMember({"accelerometer", "gyroscope", "magnetometer"}))
      ->default_str("the only accelerometer or gyroscope block");
  c->add_option("--rostopic", args->rostopic, "--format kalibr: the rostopic line")
      ->capture_default_str();
  c->add_flag("--random-walk-bound", args->random_walk_bound,
              "--format kalibr: write the upper bound of a random walk that was not reached");
  c->add_option("--guard", args->guard, "--format c-header: the include guard macro")
      ->capture_default_str();
  return {c, [args, c] { return cmd_export(*args, *c); }};
}

}  // namespace imucal::cli
