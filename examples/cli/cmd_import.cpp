// imucal import: another tool's calibration (imu_tk's text file, imucal's
// Python JSON, Magneto's output) into a calibration file. The readers are the
// library's (imucal/formats.hpp); the blocks are saved like the other
// commands' (an existing calibration file keeps its other blocks, the output
// is written atomically and is never the input).
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/formats.hpp"
#include "options.hpp"

namespace imucal::cli {
namespace {

struct ImportArgs {
  std::string format;
  std::string input;
  std::string block;
  std::string output;
  double gravity = 0.0;  // 0: not given
  bool replace = false;
};

int cmd_import(const ImportArgs& a) {
  ImportOptions io;
  if (!a.block.empty()) {
    auto k = parse_block_kind(a.block);
    if (!k) return fail_usage("--block: " + k.error().message);
    io.block = *k;
  }
  if (a.format == "imu_tk" && !io.block)
    return fail_usage(
        "--format imu_tk needs --block accelerometer or --block gyroscope: an imu_tk calibration "
        "file does not say which triad it holds");
  if (a.input == "-") return fail_usage("--input must name a file (standard input is not read)");
  if (a.gravity > 0.0) io.gravity = a.gravity;
  const ImportFormat f = a.format == "imu_tk"    ? ImportFormat::imu_tk
                         : a.format == "magneto" ? ImportFormat::magneto
                                                 : ImportFormat::imucal_json;
  if (auto st = check_output_is_not_input(a.output, "--output", {{a.input, "--input"}}); !st)
    return fail(st.error());
  auto r = import_calibration_file(a.input, f, io);
  if (!r) return fail(make_error(r.error().code, "--input: " + r.error().message));
  for (std::string w : r->warnings) {
    const std::string give = "(give the gravity";
    if (const auto at = w.find(give); at != std::string::npos)
      w.replace(at, give.size(), "(give it with --gravity");
    std::cerr << "imucal: warning: " << w << "\n";
  }
  std::vector<std::pair<std::string, CalibrationBlock>> blocks;
  for (auto [name, blk] : {std::pair<const char*, const std::optional<CalibrationBlock>*>{
                               "accelerometer", &r->file.accelerometer},
                           {"gyroscope", &r->file.gyroscope},
                           {"magnetometer", &r->file.magnetometer}})
    if (*blk) blocks.emplace_back(name, **blk);
  StdoutToStderr redirect(a.output == "-");
  auto saved = save_calibration_blocks({a.output, a.replace, {{a.input, "--input"}}}, blocks);
  if (!saved) return fail(saved.error());
  redirect.restore();
  (a.output == "-" ? std::cerr : std::cout)
      << "imported " << a.input << " (" << a.format << "): " << *saved << "\n";
  return 0;
}

}  // namespace

Command add_import_command(CLI::App& app) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* c = app.add_subcommand(
      "import",
      "Read another tool's calibration (imu_tk, imucal, Magneto) into a calibration file");
  c->add_option("--format", args->format,
                "imu_tk (imu_tk's text calibration file, one triad), imucal-json (imucal's "
                "Python JSON: accelerometer and gyroscope), magneto (Magneto's .lis output)")
      ->required()
      ->check(CLI::IsMember({"imu_tk", "imucal-json", "magneto"}));
  c->add_option("--input", args->input, "The other tool's file")->required();
  c->add_option("--block", args->block,
                "The block to fill: accelerometer, gyroscope or magnetometer (imucal-json: keep "
                "only this block)")
      ->check(CLI::IsMember({"accelerometer", "gyroscope", "magnetometer"}))
      ->default_str("imu_tk: none (required); magneto: magnetometer; imucal-json: every block");
  c->add_option("-o,--output", args->output,
                "The calibration file to write (.json; an existing one keeps its other blocks)")
      ->required();
  c->add_flag("--replace", args->replace,
              "Rewrite --output with the imported blocks only (instead of updating it)");
  c->add_option("--gravity", args->gravity,
                "Reference magnitude of the calibrated output, in its unit (g, m/s^2, uT)")
      ->check(positive())
      ->default_str("imu_tk 9.81; imucal 9.81 for m/s^2, 1 for g; magneto its Hm");
  return {c, [args] { return cmd_import(*args); }};
}

}  // namespace imucal::cli
