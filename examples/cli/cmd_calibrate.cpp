// `imucal calibrate`: calibrates the accelerometer (gram-schmidt, six-position,
// multi-position, ellipsoid; ferraris also the gyroscope; ellipsoid also the
// magnetometer) from a recording, prints the report and saves the block(s) to
// a calibration file. The methods other than gram-schmidt run in calibrate_methods.cpp.
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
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
  std::string report;      // --report: the report page
  std::string output_dir;  ///< --output-dir: one calibration per --input
  bool input_gravity_given = false, input_unit_given = false, gyro_sensitivity_given = false;
  bool method_given = false;  ///< --method was given (else gram-schmidt, the default)

  CalibrationOutput output_target() const {
    CalibrationOutput o{output, replace, {}};
    for (const std::string& i : in.inputs.empty() ? std::vector<std::string>{in.input} : in.inputs)
      o.inputs.push_back({i, "--input"});
    return o;
  }
};

// The words of the note and of the errors when --method is not given.
const char* const kDefaultMethodWhy =
    "gram-schmidt, the default (the three-pose table method: +X, +Y, +Z up, still, on a "
    "levelled table)";
const char* const kOtherMethods =
    "--method six-position (six faces), multi-position (>= 9 free poses), ellipsoid (a slow "
    "tumble; --channel mag) or ferraris (six poses and three turns, with the gyroscope)";

// The --json report with "method_source": "--method" when the option chose the
// method, "default" when calibrate used gram-schmidt because it was not given.
json with_method_source(json report, const CalibrateArgs& a) {
  report["method_source"] = a.method_given ? "--method" : "default";
  return report;
}

// An error of the default method, with what calibrate did and what else there is.
Error with_default_method_hint(Error e, const CalibrateArgs& a) {
  if (!a.method_given)
    e.message += std::string(" (no --method was given, so calibrate used ") + kDefaultMethodWhy +
                 "; for other recordings give " + kOtherMethods + ")";
  return e;
}

// Writes the report page of --report (the paths and units of the command line added).
Status write_page(const CalibrateArgs& a, const Recording& rec, bool time_is_index,
                  examples::ReportInput& page) {
  page.input_path = a.in.input;
  page.time_is_sample_index = time_is_index;
  page.output_path = a.output == "-" ? "standard output" : a.output;
  page.recording = &rec;
  page.input_gravity = a.input_gravity;
  page.raw_accel_unit = a.input_unit;
  page.raw_gyro_unit = a.input_unit;
  page.raw_mag_unit = a.input_unit;
  return examples::write_report_html(a.report, "--report", page);
}

// The checks of --report before the work: a file name, not the output, not an input.
Status check_report_path(const CalibrateArgs& a) {
  if (a.report.empty()) return {};
  if (a.report == "-")
    return make_error(ErrorCode::invalid_argument,
                      "--report -: the report page needs a file name (standard output carries "
                      "the text report)");
  if (a.report == a.output)
    return make_error(ErrorCode::invalid_argument,
                      "--report '" + a.report + "' is also --output: give the page its own name");
  std::vector<NamedPath> others = a.output_target().inputs;
  if (!a.output.empty() && a.output != "-") others.push_back({a.output, "--output"});
  return check_output_is_not_input(a.report, "--report", others);
}

// The units the column names state (ROS sensor_msgs: m/s^2 and rad/s) set
// what the options leave open: the raw gravity, the input unit written to the
// file and the nominal gyroscope sensitivity; a note says so.
void apply_named_units(CalibrateArgs& a, const CsvReadInfo& info) {
  if (info.accel_unit == "m/s^2" || info.accel_unit == "g") {
    const double g = info.accel_unit == "g" ? 1.0 : kStandardGravity_mps2;
    if (!a.input_gravity_given && a.channel != "mag" && g != 1.0) {
      a.input_gravity = g;
      std::cerr << "imucal: note: the accelerometer columns are in " << info.accel_unit
                << ": the raw gravity is " << g << " (--input-gravity overrides)\n";
    }
    if (!a.input_unit_given && a.channel != "mag") a.input_unit = info.accel_unit;
  }
  if (a.channel == "mag" && !info.mag_unit.empty() && !a.input_unit_given)
    a.input_unit = info.mag_unit;
  if ((info.gyro_unit == "rad/s" || info.gyro_unit == "deg/s") && !a.gyro_sensitivity_given &&
      a.method == "ferraris") {
    a.gyro_counts_per_dps = info.gyro_unit == "rad/s" ? kRadPerDeg : 1.0;
    std::cerr << "imucal: note: the gyroscope columns are in " << info.gyro_unit
              << ": the turns are checked against " << a.gyro_counts_per_dps
              << " raw units per deg/s (--gyro-sensitivity overrides)\n";
  }
}

// The method options of the command line (every method but gram-schmidt).
cli::MethodArgs method_args(const CalibrateArgs& a) {
  cli::MethodArgs m;
  m.sections = a.sections;
  m.parts_column = a.parts_column;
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
  return m;
}

int cmd_calibrate_other(const CalibrateArgs& a, const Recording& rec, const CsvReadInfo& info) {
  cli::MethodArgs m = method_args(a);
  m.label_runs = info.label_runs;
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
  if (!a.report.empty()) {
    examples::ReportInput& page = r->page;
    page.method = a.method + (a.method == "ellipsoid" ? " --channel " + a.channel : "");
    CalibrationBlock main{r->calibration, r->magnitude, a.method};
    main.input_unit = a.input_unit;
    main.output_unit = r->output_unit;
    (r->block == "magnetometer" ? page.calibration.magnetometer : page.calibration.accelerometer) =
        main;
    if (r->gyro) page.calibration.gyroscope = *r->gyro;
    if (auto st = write_page(a, rec, info.time_from_index, page); !st) return fail(st.error());
  }
  if (a.json_out) {
    r->report["input"] = a.in.input;
    if (!a.output.empty()) r->report["output"] = a.output;
    if (!a.report.empty()) r->report["report"] = a.report;
    std::cout << cli::with_envelope(with_method_source(r->report, a), "calibrate").dump(2) << "\n";
  } else {
    std::ostream& os = a.output == "-" ? std::cerr : std::cout;
    if (!a.output.empty()) os << saved << "\n";
    if (!a.report.empty()) os << "wrote the report page to " << a.report << "\n";
  }
  return 0;
}

int cmd_calibrate_one(CalibrateArgs a);

// Several --input: multi-position and ellipsoid fit the union of the files;
// with --output-dir every method calibrates each file on its own.
int cmd_calibrate_files(const CalibrateArgs& a) {
  const std::vector<std::string>& files = a.in.inputs;
  for (std::size_t i = 0; i < files.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (files[i] == files[j]) return fail_usage("--input " + files[i] + " is given twice");
  if (a.in.input == "-" || std::find(files.begin(), files.end(), "-") != files.end())
    if (files.size() > 1)
      return fail_usage("--input -: standard input cannot be one of several inputs");
  if (a.method != "multi-position" && a.method != "ellipsoid")
    return fail_usage("--method " + a.method + " calibrates from one recording; " +
                      std::to_string(files.size()) +
                      " --input are fitted together only by multi-position and ellipsoid (for one "
                      "calibration per file, give --output-dir DIR)");
  if (!a.parts_column.empty()) return fail_usage("--parts-column goes with one --input");
  if (!a.output.empty())
    if (auto st = check_output_is_not_input(a.output, "--output", a.output_target().inputs); !st)
      return fail(st.error());
  InputNeeds needs;
  if (a.method == "ellipsoid") {
    needs.time = false;
    needs.accel = a.channel != "mag";
    needs.mag = a.channel == "mag";
  }
  CalibrateArgs b = a;
  std::vector<Recording> recs;
  std::optional<CsvReadInfo> units;
  for (const std::string& f : files) {
    InputOptions in = a.in;
    in.input = f;
    CsvReadInfo info;
    auto rec = load_input(in, needs, &info);
    if (!rec) return fail(rec.error());
    if (!units) {
      units = info;
    } else if (units->accel_unit != info.accel_unit || units->mag_unit != info.mag_unit) {
      return fail(make_error(ErrorCode::invalid_argument,
                             "--input " + f + ": its column names state other units than --input " +
                                 files.front() + "'s (accelerometer '" + info.accel_unit +
                                 "' vs '" + units->accel_unit + "', magnetometer '" +
                                 info.mag_unit + "' vs '" + units->mag_unit +
                                 "'); the files of one fit must share their units"));
    }
    recs.push_back(std::move(*rec));
  }
  apply_named_units(b, *units);
  const cli::MethodArgs m = method_args(b);  // the units the column names state applied
  Result<MethodOutcome> r = make_error(ErrorCode::invalid_argument, "no method");
  if (a.method == "multi-position") {
    r = cli::run_multi_position_files(recs, files, m);
  } else {
    // The ellipsoid: the points of every file, in order.
    Recording all;
    for (const Recording& rec : recs) {
      all.accel.insert(all.accel.end(), rec.accel.begin(), rec.accel.end());
      all.mag.insert(all.mag.end(), rec.mag.begin(), rec.mag.end());
    }
    all.t_s.resize(std::max(all.accel.size(), all.mag.size()));
    for (std::size_t i = 0; i < all.t_s.size(); ++i) all.t_s[i] = static_cast<double>(i);
    if (a.channel == "mag") all.accel.clear();
    if (!m.json) {
      std::string per;
      for (std::size_t k = 0; k < recs.size(); ++k)
        per += (k ? ", " : "") + files[k] + ": " + std::to_string(recs[k].size());
      std::printf("%zu recordings fitted together; points per input: %s\n", recs.size(),
                  per.c_str());
    }
    r = cli::run_ellipsoid(all, m);
    if (r) {
      json per = json::array();
      for (std::size_t k = 0; k < recs.size(); ++k)
        per.push_back({{"input", files[k]}, {"points", recs[k].size()}});
      r->report["inputs"] = per;
    }
  }
  if (!r) return fail(r.error());
  std::string saved;
  if (!a.output.empty()) {
    CalibrationBlock main{r->calibration, r->magnitude, a.method};
    main.input_unit = b.input_unit;
    main.output_unit = r->output_unit;
    auto st = save_calibration_blocks(a.output_target(), {{r->block, main}});
    if (!st) return fail(st.error());
    saved = *st;
  }
  if (a.json_out) {
    r->report["input"] = files;
    if (!a.output.empty()) r->report["output"] = a.output;
    std::cout << cli::with_envelope(with_method_source(r->report, a), "calibrate").dump(2) << "\n";
  } else if (!a.output.empty()) {
    (a.output == "-" ? std::cerr : std::cout) << saved << "\n";
  }
  return 0;
}

// The calibration file of `input` in `dir`: its name without the folders and
// the extension, then ".json".
std::string batch_output(const std::string& dir, const std::string& input) {
  std::string base = input.substr(input.find_last_of('/') + 1);
  const std::size_t dot = base.find_last_of('.');
  if (dot != std::string::npos && dot > 0) base.resize(dot);
  return (dir.empty() || dir.back() == '/' ? dir : dir + "/") + base + ".json";
}

// --output-dir DIR: one calibration per --input, DIR/<name>.json.
int cmd_calibrate_batch(const CalibrateArgs& a) {
  if (a.json_out)
    return fail_usage("--json goes with one calibration: leave it out with --output-dir");
  if (!a.output.empty()) return fail_usage("--output and --output-dir exclude each other");
  struct stat st {};
  if (::stat(a.output_dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    return fail(make_error(ErrorCode::io, "--output-dir " + a.output_dir + " is not a directory"));
  std::vector<std::string> outs;
  for (const std::string& f : a.in.inputs) {
    if (f == "-")
      return fail_usage("--input - cannot go with --output-dir (no file name to derive)");
    const std::string o = batch_output(a.output_dir, f);
    for (std::size_t j = 0; j < outs.size(); ++j)
      if (outs[j] == o)
        return fail_usage("--output-dir: --input " + a.in.inputs[j] + " and --input " + f +
                          " would both be calibrated into " + o + "; rename one");
    outs.push_back(o);
  }
  for (const std::string& o : outs)  // before any work: no output over any input
    if (auto s = check_output_is_not_input(o, "--output-dir", a.output_target().inputs); !s)
      return fail(s.error());
  std::vector<std::string> failed;
  for (std::size_t k = 0; k < outs.size(); ++k) {
    std::cout << (k ? "\n" : "") << "== " << a.in.inputs[k] << " -> " << outs[k] << "\n"
              << std::flush;
    CalibrateArgs one = a;
    one.in.input = a.in.inputs[k];
    one.in.inputs = {a.in.inputs[k]};
    one.output = outs[k];
    one.output_dir.clear();
    if (cmd_calibrate_one(one) != 0) failed.push_back(a.in.inputs[k]);
    std::cout << std::flush;
  }
  if (!failed.empty()) {
    std::string list;
    for (const std::string& f : failed) list += (list.empty() ? "" : ", ") + f;
    return fail(make_error(ErrorCode::invalid_argument,
                           std::to_string(failed.size()) + " of " + std::to_string(outs.size()) +
                               " inputs were not calibrated: " + list));
  }
  return 0;
}

int cmd_calibrate(const CalibrateArgs& a) {
  if (!a.method_given)  // say which method runs and why, before its output
    std::cerr << "imucal: note: no --method given: calibrating with " << kDefaultMethodWhy
              << "; for other recordings give " << kOtherMethods << "\n";
  if (!a.report.empty() && (!a.output_dir.empty() || a.in.inputs.size() > 1))
    return fail_usage(
        "--report: the page is of one recording; with several --input or "
        "--output-dir, run calibrate --report once per file");
  if (!a.output_dir.empty()) return cmd_calibrate_batch(a);
  if (a.in.inputs.size() > 1) return cmd_calibrate_files(a);
  return cmd_calibrate_one(a);
}

int cmd_calibrate_one(CalibrateArgs a) {
  if (a.output == "-" && a.json_out)
    return fail_usage(
        "--output - and --json both write to standard output; give --output a file name");
  if (!a.output.empty())  // before the work, not after it
    if (auto st = check_output_is_not_input(a.output, "--output", a.output_target().inputs); !st)
      return fail(st.error());
  if (auto st = check_report_path(a); !st) return fail(st.error());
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
  apply_named_units(a, info);
  if (a.method != "gram-schmidt") return cmd_calibrate_other(a, *rec, info);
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
  if (!r) return fail(with_default_method_hint(cli::with_input_gravity_option(r.error()), a));
  std::string saved;
  if (!a.output.empty()) {
    CalibrationBlock block{r->result.calibration, a.gravity, a.method};
    if (a.input_unit != "raw") block.input_unit = a.input_unit;  // given, or stated by the names
    auto st = save_calibration_block(a.output_target(), "accelerometer", block);
    if (!st) return fail(st.error());
    saved = *st;
  }
  if (!a.report.empty()) {
    examples::ReportInput page;
    page.method = a.method;
    std::vector<SampleRange> used;
    for (int j = 0; j < 3; ++j) {
      const SampleRange& seg = r->segments[static_cast<std::size_t>(j)];
      examples::ReportPose p;
      p.label = gram_schmidt_pose_name(j);
      p.samples = seg;
      p.t_begin_s = cli::sample_time(*rec, seg.first);
      p.t_end_s = cli::sample_time(*rec, seg.second > 0 ? seg.second - 1 : 0);
      page.poses.push_back(p);
      page.spans.push_back({p.t_begin_s, p.t_end_s, p.label, examples::ReportSpanKind::pose});
      used.push_back(seg);
    }
    if (r->detection) examples::add_still_detection(page, *r->detection, *rec, used);
    page.parameters = examples::gram_schmidt_parameters(r->result);
    page.warnings = r->warnings;
    CalibrationBlock b{r->result.calibration, a.gravity, a.method};
    b.input_unit = a.input_unit;
    b.output_unit = accel_unit_of_gravity(a.gravity);
    page.calibration.accelerometer = b;
    CalibrateArgs with_gravity = a;
    with_gravity.input_gravity = r->input_gravity;  // the one the method used
    if (auto st = write_page(with_gravity, *rec, info.time_from_index, page); !st)
      return fail(st.error());
  }
  if (a.json_out) {
    json out = cli::to_json(*r, a.gravity);
    out["input"] = a.in.input;
    if (!a.output.empty()) out["output"] = a.output;
    if (!a.report.empty()) out["report"] = a.report;
    std::cout << cli::with_envelope(with_method_source(out, a), "calibrate").dump(2) << "\n";
  } else {
    std::ostream& os = a.output == "-" ? std::cerr : std::cout;  // the calibration owns stdout
    if (r->detection) cli::print_detection(os, *r->detection);
    os << "\n";
    cli::print_table_procedure(os, *r, a.gravity);
    if (!a.output.empty()) os << saved << "\n";
    if (!a.report.empty()) os << "wrote the report page to " << a.report << "\n";
  }
  return 0;
}

}  // namespace

Command add_calibrate_command(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* c = app.add_subcommand(
      "calibrate",
      "Calibrate the accelerometer (and with ferraris the gyroscope) from a recording");
  add_input_options(c, a->in, true);
  c->add_option("--method", a->method,
                "Calibration method (README: picking a method); not given: gram-schmidt, said in "
                "a note on standard error and as \"method_source\": \"default\" in --json")
      ->check(CLI::IsMember(
          {"gram-schmidt", "six-position", "multi-position", "ellipsoid", "ferraris"}));
  auto* o_sections = c->add_option("--sections", a->sections,
                                   "ferraris: imucal section list (JSON: x_p, x_a, ..., z_rot with "
                                   "start/end sample indices)")
                         ->default_str("none");
  c->add_option("--parts-column", a->parts_column,
                "ferraris: the column labelling the sections (x_p, ..., z_rot), e.g. part")
      ->excludes(o_sections)
      ->default_str("none");
  c->add_option("--rotation-angle-deg", a->rotation_angle_deg,
                "ferraris: the signed angle of each turn, degrees (360: one turn "
                "counter-clockwise seen from above; -360 as imucal; 720 for a turntable)");
  c->add_option("--gyro-unit", a->gyro_unit, "ferraris: unit of the calibrated gyroscope")
      ->check(CLI::IsMember({"rad/s", "deg/s"}));
  c->add_option("--gyro-sensitivity", a->gyro_counts_per_dps,
                "ferraris: nominal gyroscope sensitivity, raw units per deg/s (131 for an "
                "MPU-6050 at +-250 deg/s, 1 for input in deg/s): checks each turn's angle")
      ->check(non_negative())
      ->default_str("0: not checked; 1 for deg/s, 0.0174533 for rad/s column names");
  c->add_option("--gyro-full-scale", a->gyro_full_scale,
                "ferraris: gyroscope |value| that means saturated, raw units")
      ->check(non_negative())
      ->default_str("0: no check");
  c->add_flag("--allow-reversed-rotation", a->allow_reversed,
              "ferraris: accept turns made the opposite way to --rotation-angle-deg (imucal does)");
  c->add_option("--input-unit", a->input_unit,
                "Unit of the raw input, written to the calibration file")
      ->default_str("raw; the unit the column names state (m/s^2, g)");
  c->add_option("--channel", a->channel, "ellipsoid: the triad to fit, accel or mag")
      ->check(CLI::IsMember({"accel", "mag"}));
  c->add_option("--target", a->target,
                "ellipsoid: calibrated magnitude (in the output unit), or 'mean' (mean |h|, as "
                "Magneto)")
      ->default_str("--gravity for accel, mean for mag");
  c->add_option("--reject-sigma", a->reject_sigma,
                "ellipsoid: drop points whose |h| is more than k sigma from the mean")
      ->check(non_negative())
      ->default_str("0: off");
  c->add_option("--output,-o", a->output,
                "Calibration file to write (.json or .csv; - for standard output); an existing "
                "calibration file keeps its other blocks")
      ->default_str("none: nothing is saved");
  c->add_flag("--replace", a->replace,
              "Rewrite --output whole instead of updating one block of it");
  c->add_option("--report", a->report,
                "Also write the calibration report page (HTML with SVG plots) to this file")
      ->default_str("none");
  c->add_option("--bias", a->bias, "auto (3-pose rule) or x,y,z in raw units");
  c->add_option("--segments", a->segments, "The three pose ranges begin:end,begin:end,begin:end")
      ->default_str("found by still detection");
  c->add_option("--gravity", a->gravity, "Magnitude calibrated output has at rest (1 = g)")
      ->check(positive());
  c->add_option("--input-gravity", a->input_gravity,
                "Gravity in raw units (16384 for counts at +-2 g)")
      ->check(non_negative())
      ->default_str("--gravity; 9.80665 for m/s^2 column names");
  c->add_option("--window-s", a->window_s, "Still detection window, seconds")->check(positive());
  c->add_option("--min-still-s", a->min_still_s, "Shortest still interval, seconds")
      ->check(positive());
  c->add_option("--threshold", a->threshold, "Accel variance threshold, raw units^2")
      ->check(non_negative())
      ->default_str("0: automatic");
  c->add_flag("--json", a->json_out, "Machine-readable output");
  c->add_option("--output-dir", a->output_dir,
                "One calibration per --input, each written to DIR/<input name without its "
                "extension>.json (never over an input)")
      ->default_str("none");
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
                                 {"--allow-reversed-rotation", {"ferraris"}}},
                                c->count("--method") > 0);
        if (!unused.empty()) return fail_usage(unused);
        a->method_given = c->count("--method") > 0;
        a->input_gravity_given = c->count("--input-gravity") > 0;
        a->input_unit_given = c->count("--input-unit") > 0;
        a->gyro_sensitivity_given = c->count("--gyro-sensitivity") > 0;
        if (a->method == "ellipsoid" && a->channel == "mag" && c->count("--gravity") > 0)
          return fail_usage(
              "--gravity does nothing with --channel mag (the field magnitude is --target); "
              "leave it out");
        return cmd_calibrate(*a);
      }};
}

}  // namespace imucal::cli
