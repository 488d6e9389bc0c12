// `imucal calibrate`: calibrates the accelerometer (gram-schmidt, six-position,
// multi-position, ellipsoid; ferraris also the gyroscope; ellipsoid also the
// magnetometer) from a recording, prints the report and saves the block(s) to
// a calibration file. The methods other than gram-schmidt run in calibrate_methods.cpp.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "calibrate_methods.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "imucal/imucal.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

using nlohmann::json;

struct CalibrateArgs {
  InputOptions in;
  std::string method = "gram-schmidt";
  std::string output;
  std::string bias = "auto";
  std::string segments;
  double gravity = 1.0;
  double input_gravity = 0.0;
  double window_s = 0.5, min_still_s = 1.0, threshold = 0.0;
  std::string channel = "accel", target;
  double reject_sigma = 0.0;
  bool replace = false;
  bool json_out = false;
  std::string input_unit = "raw";
  std::string sections, parts_column, gyro_unit = "rad/s";
  double rotation_angle_deg = 360.0, gyro_counts_per_dps = 0.0, gyro_full_scale = 0.0;
  bool allow_reversed = false;

  CalibrationOutput output_target() const { return {output, replace, {{in.input, "--input"}}}; }
};

int cmd_calibrate_other(const CalibrateArgs& a, const Recording& rec,
                        const std::vector<LabelRun>& labels) {
  cli::MethodArgs m;
  m.sections = a.sections;
  m.parts_column = a.parts_column;
  m.label_runs = labels;
  m.input = a.in.input;
  m.rotation_angle_deg = a.rotation_angle_deg;
  m.gyro_unit = a.gyro_unit;
  m.gyro_counts_per_dps = a.gyro_counts_per_dps;
  m.gyro_full_scale = a.gyro_full_scale;
  m.allow_reversed = a.allow_reversed;
  m.gravity = a.gravity;
  m.input_gravity = a.input_gravity;
  m.still.window_s = a.window_s;
  m.still.min_duration_s = a.min_still_s;
  m.still.accel_threshold = a.threshold;
  m.channel = a.channel;
  m.target = a.target;
  m.reject_sigma = a.reject_sigma;
  m.json = a.json_out;
  auto r = a.method == "six-position"     ? cli::run_six_position(rec, m)
           : a.method == "multi-position" ? cli::run_multi_position(rec, m)
           : a.method == "ferraris"       ? cli::run_ferraris(rec, m)
                                          : cli::run_ellipsoid(rec, m);
  if (!r) return fail(r.error());
  std::string saved;
  if (!a.output.empty()) {
    CalibrationBlock main{r->calibration, r->magnitude, a.method};
    main.input_unit = a.input_unit;
    main.output_unit = r->output_unit;
    std::vector<std::pair<std::string, CalibrationBlock>> blocks = {{r->block, main}};
    if (r->gyro) {
      CalibrationBlock g = *r->gyro;
      g.input_unit = a.input_unit;
      blocks.emplace_back("gyroscope", g);
    }
    auto st = save_calibration_blocks(a.output_target(), blocks);
    if (!st) return fail(st.error());
    saved = *st;
  }
  if (a.json_out) {
    r->report["input"] = a.in.input;
    if (!a.output.empty()) r->report["output"] = a.output;
    std::cout << cli::with_envelope(r->report, "calibrate").dump(2) << "\n";
  } else if (!a.output.empty()) {
    (a.output == "-" ? std::cerr : std::cout) << saved << "\n";
  }
  return 0;
}

int cmd_calibrate(const CalibrateArgs& a) {
  if (a.output == "-" && a.json_out)
    return fail_usage(
        "--output - and --json both write to standard output; give --output a file name");
  if (!a.output.empty())  // before the work, not after it
    if (auto st = check_output_is_not_input(a.output, "--output", a.output_target().inputs); !st)
      return fail(st.error());
  InputNeeds needs;               // the accelerometer methods need it and its timestamps
  if (a.method == "ellipsoid") {  // points, not a time series
    needs.time = false;
    needs.accel = a.channel != "mag";
    needs.mag = a.channel == "mag";
  }
  CsvReadInfo info;
  InputOptions in = a.in;
  in.label_column = a.parts_column;
  auto rec = load_input(in, needs, &info);
  if (!rec) {
    if (!a.parts_column.empty() && rec.error().message.find("for the labels") != std::string::npos)
      return fail(make_error(rec.error().code, rec.error().message + " (--parts-column)"));
    return fail(rec.error());
  }
  if (a.method != "gram-schmidt") return cmd_calibrate_other(a, *rec, info.label_runs);
  TableProcedureOptions o;
  o.method.gravity = a.gravity;
  if (a.input_gravity > 0.0) o.method.input_gravity = a.input_gravity;  // 0: unset
  o.still.window_s = a.window_s;
  o.still.min_duration_s = a.min_still_s;
  o.still.accel_threshold = a.threshold;
  if (a.bias != "auto") {
    auto b = parse_vec3(a.bias, "--bias");
    if (!b) return fail(b.error());
    o.bias = *b;
  }
  if (!a.segments.empty()) {
    auto s = parse_segments(a.segments);
    if (!s) return fail(s.error());
    o.segments = *s;
  }
  auto r = run_table_procedure(*rec, o);
  if (!r) return fail(cli::with_input_gravity_option(r.error()));
  std::string saved;
  if (!a.output.empty()) {
    auto st = save_calibration_block(a.output_target(), "accelerometer",
                                     CalibrationBlock{r->result.calibration, a.gravity, a.method});
    if (!st) return fail(st.error());
    saved = *st;
  }
  if (a.json_out) {
    json out = cli::to_json(*r, a.gravity);
    out["input"] = a.in.input;
    if (!a.output.empty()) out["output"] = a.output;
    std::cout << cli::with_envelope(out, "calibrate").dump(2) << "\n";
  } else {
    std::ostream& os = a.output == "-" ? std::cerr : std::cout;  // the calibration owns stdout
    if (r->detection) cli::print_detection(os, *r->detection);
    os << "\n";
    cli::print_table_procedure(os, *r, a.gravity);
    if (!a.output.empty()) os << saved << "\n";
  }
  return 0;
}

}  // namespace

Command add_calibrate_command(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* c = app.add_subcommand(
      "calibrate",
      "Calibrate the accelerometer (and with ferraris the gyroscope) from a recording");
  add_input_options(c, a->in);
  c->add_option("--method", a->method, "Calibration method")
      ->check(CLI::IsMember(
          {"gram-schmidt", "six-position", "multi-position", "ellipsoid", "ferraris"}));
  auto* o_sections = c->add_option(
      "--sections", a->sections,
      "ferraris: imucal section list (JSON: x_p, x_a, ..., z_rot with start/end sample indices)");
  c->add_option("--parts-column", a->parts_column,
                "ferraris: the column labelling the sections (x_p, ..., z_rot), e.g. part")
      ->excludes(o_sections);
  c->add_option("--rotation-angle-deg", a->rotation_angle_deg,
                "ferraris: the signed angle of each turn, degrees (360: one turn "
                "counter-clockwise seen from above; -360 as imucal; 720 for a turntable)");
  c->add_option("--gyro-unit", a->gyro_unit, "ferraris: unit of the calibrated gyroscope")
      ->check(CLI::IsMember({"rad/s", "deg/s"}));
  c->add_option("--gyro-sensitivity", a->gyro_counts_per_dps,
                "ferraris: nominal gyroscope sensitivity, raw units per deg/s (131 for an "
                "MPU-6050 at +-250 deg/s, 1 for input in deg/s): checks each turn's angle")
      ->check(non_negative());
  c->add_option("--gyro-full-scale", a->gyro_full_scale,
                "ferraris: raw gyroscope |value| that means saturated (0 = no check)")
      ->check(non_negative());
  c->add_flag("--allow-reversed-rotation", a->allow_reversed,
              "ferraris: accept turns made the opposite way to --rotation-angle-deg (imucal does)");
  c->add_option("--input-unit", a->input_unit,
                "Unit of the raw input, written to the calibration file (default: raw)");
  c->add_option("--channel", a->channel, "ellipsoid: the triad to fit, accel or mag")
      ->check(CLI::IsMember({"accel", "mag"}));
  c->add_option("--target", a->target,
                "ellipsoid: calibrated magnitude, or 'mean' (mean |h|, as Magneto); "
                "default: --gravity for accel, mean for mag");
  c->add_option("--reject-sigma", a->reject_sigma,
                "ellipsoid: drop points whose |h| is more than k sigma from the mean (0 = off)")
      ->check(non_negative());
  c->add_option("--output,-o", a->output,
                "Calibration file to write (.json or .csv; - for standard output); an existing "
                "calibration file keeps its other blocks");
  c->add_flag("--replace", a->replace,
              "Rewrite --output whole instead of updating one block of it");
  c->add_option("--bias", a->bias, "auto (3-pose rule) or x,y,z in raw units");
  c->add_option("--segments", a->segments, "The three pose ranges begin:end,begin:end,begin:end");
  c->add_option("--gravity", a->gravity, "Magnitude calibrated output has at rest (1 = g)")
      ->check(positive());
  c->add_option("--input-gravity", a->input_gravity,
                "Gravity in raw units (16384 for counts at +-2 g); default = --gravity")
      ->check(non_negative());
  c->add_option("--window-s", a->window_s, "Still detection window, s")->check(positive());
  c->add_option("--min-still-s", a->min_still_s, "Shortest still interval, s")->check(positive());
  c->add_option("--threshold", a->threshold,
                "Accel variance threshold (raw units^2), 0 = automatic")
      ->check(non_negative());
  c->add_flag("--json", a->json_out, "Machine-readable output");
  return Command{
      c, [a, c]() {
        const std::vector<std::string> still_methods{"gram-schmidt", "six-position",
                                                     "multi-position", "ferraris"};
        const std::string unused =
            unused_option_error(*c, "--method", a->method,
                                {{"--bias", {"gram-schmidt"}},
                                 {"--segments", {"gram-schmidt"}},
                                 {"--channel", {"ellipsoid"}},
                                 {"--target", {"ellipsoid"}},
                                 {"--reject-sigma", {"ellipsoid"}},
                                 {"--input-gravity", still_methods},
                                 {"--window-s", still_methods},
                                 {"--min-still-s", still_methods},
                                 {"--threshold", still_methods},
                                 {"--sections", {"ferraris"}},
                                 {"--parts-column", {"ferraris"}},
                                 {"--rotation-angle-deg", {"ferraris"}},
                                 {"--gyro-unit", {"ferraris", "multi-position"}},
                                 {"--gyro-sensitivity", {"ferraris"}},
                                 {"--gyro-full-scale", {"ferraris"}},
                                 {"--allow-reversed-rotation", {"ferraris"}}});
        if (!unused.empty()) return fail_usage(unused);
        if (a->method == "ellipsoid" && a->channel == "mag" && c->count("--gravity") > 0)
          return fail_usage(
              "--gravity does nothing with --channel mag (the field magnitude is --target); "
              "leave it out");
        return cmd_calibrate(*a);
      }};
}

}  // namespace imucal::cli
