// `imucal session`: replays a recording through the guided calibration
// session (imucal/session.hpp), prints every event with its time (or one JSON
// object per line), then the calibration. Exit 1 when the session does not
// complete, naming the missing poses.
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "calibrate_methods.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "imucal/session.hpp"
#include "imucal_examples/report_html.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

using nlohmann::json;

struct SessionArgs {
  InputOptions in;
  std::string method = "six-position";
  double still_s = 5.0;
  double tolerance_deg = 10.0;
  double separation_deg = 30.0;
  std::size_t poses = 12;
  double settle_s = 2.0;
  bool in_order = false;
  double gravity = 1.0;
  double input_gravity = 1.0;
  std::string accel_zero;
  double gyro_units_per_dps = 1.0;
  bool no_progress = false;
  std::string output;
  bool replace = false;
  bool json_out = false;
  bool method_given = false;          // --method was on the command line
  double rotation_angle_deg = 360.0;  // ferraris
  std::string gyro_unit = "rad/s";    // ferraris
  bool allow_reversed = false;        // ferraris
  std::string report;                 // --report: the report page
  bool input_gravity_given = false, gyro_units_given = false;
};

// The units the column names state (ROS sensor_msgs, PlotJuggler: m/s^2 and
// rad/s; `_g`, `_dps` suffixes) set the raw gravity and gyroscope sensitivity
// the options leave open, as `imucal calibrate` does; a note says so.
void apply_named_units(SessionArgs& a, const CsvReadInfo& info) {
  if ((info.accel_unit == "m/s^2" || info.accel_unit == "g") && !a.input_gravity_given) {
    a.input_gravity = info.accel_unit == "g" ? 1.0 : kStandardGravity_mps2;
    if (a.input_gravity != 1.0)
      std::cerr << "imucal: note: the accelerometer columns are in " << info.accel_unit
                << ": the raw gravity is " << a.input_gravity << " (--input-gravity overrides)\n";
  }
  if ((info.gyro_unit == "rad/s" || info.gyro_unit == "deg/s") && !a.gyro_units_given) {
    a.gyro_units_per_dps = info.gyro_unit == "rad/s" ? kRadPerDeg : 1.0;
    if (a.gyro_units_per_dps != 1.0)
      std::cerr << "imucal: note: the gyroscope columns are in " << info.gyro_unit << ": "
                << a.gyro_units_per_dps
                << " raw units per deg/s (--gyro-units-per-dps overrides)\n";
  }
}

json event_json(const SessionEvent& e) {
  json j{{"t_s", e.t_s},
         {"event", to_string(e.kind)},
         {"state", to_string(e.state)},
         {"pose", e.pose},
         {"captured", e.captured_count},
         {"required", e.required_count},
         {"progress_pct", e.progress_pct},
         {"overall_pct", e.overall_pct},
         {"message", e.message}};
  j["wanted"] = e.has_wanted ? json(to_string(e.wanted)) : json(nullptr);
  j["actual"] = e.has_actual ? json(to_string(e.actual)) : json(nullptr);
  if (e.kind == SessionEventKind::rejected) j["reason"] = to_string(e.reason);
  if (e.kind == SessionEventKind::rejected || e.kind == SessionEventKind::captured)
    j["angle_deg"] = e.angle_rad * kDegPerRad;
  if (e.kind == SessionEventKind::done) {
    j["residual_rms"] = e.residual_rms;
    j["residual_max"] = e.residual_max;
  }
  return j;
}

const char* pose_label(const SessionResult& r, const SessionCapture& c) {
  static char buf[32];
  if (r.method == SessionMethod::multi_position) {
    std::snprintf(buf, sizeof buf, "pose %d", c.pose + 1);
    return buf;
  }
  if (r.method == SessionMethod::ferraris && c.pose >= 6) {
    std::snprintf(buf, sizeof buf, "turn %c", "xyz"[c.pose - 6]);
    return buf;
  }
  const CanonicalPose p = r.method == SessionMethod::gram_schmidt
                              ? (c.pose == 0   ? CanonicalPose::pos_x
                                 : c.pose == 1 ? CanonicalPose::pos_y
                                               : CanonicalPose::pos_z)
                              : static_cast<CanonicalPose>(c.pose);
  return to_string(p);
}

void print_result(const SessionResult& r) {
  std::printf("\ncalibration (%s): calibrated = S (raw - b), gravity %g\n", to_string(r.method),
              r.gravity);
  for (int i = 0; i < 3; ++i)
    std::printf("  S  [% .8f % .8f % .8f]\n", r.calibration.S(i, 0), r.calibration.S(i, 1),
                r.calibration.S(i, 2));
  std::printf("  b  [% .8g % .8g % .8g]\n", r.calibration.b.x(), r.calibration.b.y(),
              r.calibration.b.z());
  std::printf(
      "residual |S (m - b)| - g over the %zu pose means: RMS %.3g (max %.3g); raw RMS %.3g\n",
      r.quality.count, r.quality.rms_after, r.quality.max_abs_after, r.quality.rms_before);
  std::printf("poses:\n");
  for (const SessionCapture& c : r.captures) {
    if (c.turn) {
      std::printf(
          "  %-8s %8.2f .. %8.2f s  turned, raw gyro integral (% .6g, % .6g, % .6g) over %.2f s\n",
          pose_label(r, c), c.t_begin_s, c.t_end_s, c.turn->gyro_integral.x(),
          c.turn->gyro_integral.y(), c.turn->gyro_integral.z(), c.turn->duration_s);
      continue;
    }
    std::printf("  %-8s %8.2f .. %8.2f s  %5zu samples  mean (% .6g, % .6g, % .6g)%s\n",
                pose_label(r, c), c.t_begin_s, c.t_end_s, c.raw.count, c.raw.mean.x(),
                c.raw.mean.y(), c.raw.mean.z(), c.manual ? "  manual" : "");
  }
  if (r.ferraris) {
    const GyroCalibration& g = r.ferraris->gyro;
    std::printf("gyroscope (%s): omega = S (raw - b - K_ga a)\n",
                to_string(r.ferraris->gyro_output_unit));
    for (int i = 0; i < 3; ++i)
      std::printf("  S  [% .8g % .8g % .8g]   K_ga [% .5g % .5g % .5g]\n", g.triad.S(i, 0),
                  g.triad.S(i, 1), g.triad.S(i, 2), g.g_sensitivity(i, 0), g.g_sensitivity(i, 1),
                  g.g_sensitivity(i, 2));
    std::printf("  b  [% .8g % .8g % .8g]  (1 sigma % .3g % .3g % .3g)\n", g.triad.b.x(),
                g.triad.b.y(), g.triad.b.z(), r.ferraris->gyro_bias_sigma.x(),
                r.ferraris->gyro_bias_sigma.y(), r.ferraris->gyro_bias_sigma.z());
  }
  for (const std::string& w : r.warnings) std::printf("warning: %s\n", w.c_str());
}

json result_json(const SessionResult& r) {
  json caps = json::array();
  for (const SessionCapture& c : r.captures)
    caps.push_back({{"pose", c.pose},
                    {"name", pose_label(r, c)},
                    {"t_begin_s", c.t_begin_s},
                    {"t_end_s", c.t_end_s},
                    {"up", to_json(c.up)},
                    {"raw", to_json(c.raw)}});
  json out{{"event", "result"},
           {"method", to_string(r.method)},
           {"matrix", to_json(r.calibration.S)},
           {"bias", to_json(r.calibration.b)},
           {"gravity", r.gravity},
           {"rms_before", r.quality.rms_before},
           {"rms_after", r.quality.rms_after},
           {"max_abs_after", r.quality.max_abs_after},
           {"captures", caps},
           {"warnings", r.warnings}};
  if (r.ferraris)
    out["gyroscope"] = {{"matrix", to_json(r.ferraris->gyro.triad.S)},
                        {"bias", to_json(r.ferraris->gyro.triad.b)},
                        {"g_sensitivity", to_json(r.ferraris->gyro.g_sensitivity)},
                        {"unit", to_string(r.ferraris->gyro_output_unit)},
                        {"matrix_u", to_json(r.ferraris->gyro_S_sigma)},
                        {"bias_u", to_json(r.ferraris->gyro_bias_sigma)}};
  return out;
}

int run_session(SessionArgs a) {
  if (!a.output.empty())  // before the work, not after it
    if (auto st = check_output_is_not_input(a.output, "--output", {{a.in.input, "--input"}}); !st)
      return fail(st.error());
  if (!a.report.empty()) {  // before the work too
    if (a.report == "-")
      return fail(make_error(ErrorCode::invalid_argument,
                             "--report -: the report page needs a file name (standard output "
                             "carries the events)"));
    if (a.report == a.output)
      return fail(
          make_error(ErrorCode::invalid_argument,
                     "--report '" + a.report + "' is also --output: give the page its own name"));
    std::vector<NamedPath> others = {{a.in.input, "--input"}};
    if (!a.output.empty() && a.output != "-") others.push_back({a.output, "--output"});
    if (auto st = check_output_is_not_input(a.report, "--report", others); !st)
      return fail(st.error());
  }
  if (!a.method_given)  // say which procedure runs and why, before its output
    std::cerr << "imucal: note: no --method given: the session runs six-position, the default "
                 "(+-X, +-Y, +-Z up, any order); other procedures: --method gram-schmidt, "
                 "multi-position, ferraris\n";
  StdoutToStderr redirect(a.output == "-");  // with --output -, the report goes to stderr
  auto method = parse_session_method(a.method);
  if (!method) return fail(method.error());
  CsvReadInfo info;
  auto rec = load_input(a.in, {}, &info);
  if (!rec) return fail(rec.error());
  if (auto st = rec->validate(); !st) return fail(st.error());
  apply_named_units(a, info);

  SessionOptions o;
  o.method = *method;
  o.still_time_s = a.still_s;
  o.tolerance_rad = a.tolerance_deg * kRadPerDeg;
  o.min_separation_rad = a.separation_deg * kRadPerDeg;
  o.poses = a.poses;
  o.settle_s = a.settle_s;
  o.any_order = !a.in_order;
  o.set_units(a.input_gravity, a.gyro_units_per_dps);
  if (!a.accel_zero.empty()) {
    auto z = parse_vec3(a.accel_zero, "--accel-zero");
    if (!z) return fail_usage(z.error().message);
    o.accel_zero = *z;
  }
  o.set_gravity(a.gravity);
  o.ferraris.rotation_angle_rad = a.rotation_angle_deg * kRadPerDeg;
  o.ferraris.gyro_output_unit = a.gyro_unit == "deg/s" ? GyroUnit::deg_per_s : GyroUnit::rad_per_s;
  o.ferraris.allow_reversed_rotation = a.allow_reversed;
  if (*method == SessionMethod::ferraris && !rec->has_gyro())
    return fail(make_error(ErrorCode::invalid_argument,
                           "--method ferraris: --input " + a.in.input +
                               " has no gyroscope columns (gx, gy, gz); the turns need them"));
  auto created = CalibrationSession::create(o);
  if (!created) return fail(created.error());
  CalibrationSession& ses = *created;

  SessionEvent e;
  auto flush = [&]() {
    while (ses.poll(e)) {
      if (a.no_progress && e.kind == SessionEventKind::progress) continue;
      if (a.json_out)
        std::cout << with_envelope(event_json(e), "session").dump() << "\n";
      else
        std::printf("%9.2f s  %-9s %s\n", e.t_s, to_string(e.kind), e.message);
    }
  };
  flush();
  for (std::size_t i = 0; i < rec->size(); ++i) {
    const SessionState st = ses.push(rec->sample(i));
    flush();
    if (st == SessionState::done) break;
  }
  std::fflush(stdout);

  if (ses.state() == SessionState::failed)
    return fail(make_error(ses.error().code,
                           "session failed: " + with_input_gravity_option(ses.error()).message));
  if (ses.state() != SessionState::done) {
    // Why nothing was still, with the option that sets the units.
    std::string why = ses.stillness_hint();
    if (!why.empty()) {
      const SessionStillness k = ses.stillness();
      why = "; " + why +
            (k.gyro_only_moving > 0 ? " (--gyro-units-per-dps 131)" : " (--input-gravity)");
    }
    return fail(make_error(ErrorCode::degenerate,
                           "session incomplete: " + std::to_string(ses.captured_count()) + " of " +
                               std::to_string(ses.required_count()) + " poses captured in " +
                               std::to_string(rec->size()) + " samples of " + a.in.input +
                               "; missing: " + ses.missing_description() + why));
  }
  const SessionResult& r = *ses.result();
  if (a.json_out) {
    json j = result_json(r);
    j["input"] = a.in.input;
    if (!a.output.empty()) j["output"] = a.output;
    std::cout << with_envelope(j, "session").dump() << "\n";
  } else {
    print_result(r);
  }
  if (!a.report.empty()) {
    examples::ReportInput page;
    examples::add_session_result(page, r);
    page.input_path = a.in.input;
    page.output_path = a.output == "-" ? "standard output" : a.output;
    page.recording = &*rec;
    page.input_gravity = a.input_gravity;
    if (auto st = examples::write_report_html(a.report, "--report", page); !st)
      return fail(st.error());
    if (!a.json_out) std::cout << "wrote the report page to " << a.report << "\n";
  }
  if (!a.output.empty()) {
    redirect.restore();  // standard output belongs to the calibration now
    const std::string method = std::string("session ") + to_string(r.method);
    std::vector<std::pair<std::string, CalibrationBlock>> blocks;
    CalibrationBlock acc{r.calibration, r.gravity, method};
    acc.input_unit = info.accel_unit;  // "" (not stated) or the unit the column names state
    acc.output_unit = accel_unit_of_gravity(r.gravity);
    blocks.emplace_back("accelerometer", acc);
    if (r.ferraris) {
      CalibrationBlock g{r.ferraris->gyro.triad, 1.0, method};
      g.g_sensitivity = r.ferraris->gyro.g_sensitivity;
      g.input_unit = info.gyro_unit;
      g.output_unit = to_string(r.ferraris->gyro_output_unit);
      blocks.emplace_back("gyroscope", g);
    }
    auto st = save_calibration_blocks({a.output, a.replace, {{a.in.input, "--input"}}}, blocks);
    if (!st) return fail(st.error());
    if (!a.json_out) (a.output == "-" ? std::cerr : std::cout) << *st << "\n";
  }
  return 0;
}

}  // namespace

Command add_session_command(CLI::App& app) {
  auto a = std::make_shared<SessionArgs>();
  CLI::App* c = app.add_subcommand(
      "session", "Replay a recording through the guided calibration session and calibrate");
  add_input_options(c, a->in);
  c->add_option("--method", a->method,
                "Procedure: gram-schmidt, six-position, multi-position, ferraris (six poses and "
                "a turn about each axis: accelerometer and gyroscope); without it six-position, "
                "with a note on standard error")
      ->check(CLI::IsMember({"gram-schmidt", "six-position", "multi-position", "ferraris"}));
  c->add_option(
       "--rotation-angle-deg", a->rotation_angle_deg,
       "ferraris: signed angle of each turn, degrees (360: counter-clockwise seen from above)")
      ->check(in_range(-1080.0, 1080.0));
  c->add_option("--gyro-unit", a->gyro_unit, "ferraris: unit of the calibrated gyroscope")
      ->check(CLI::IsMember({"rad/s", "deg/s"}));
  c->add_flag("--allow-reversed-rotation", a->allow_reversed,
              "ferraris: accept a turn made the other way to --rotation-angle-deg");
  c->add_option("--still-s", a->still_s, "Time each pose must be held still, s")->check(positive());
  c->add_option("--tolerance-deg", a->tolerance_deg,
                "gram-schmidt, six-position: largest angle from the pose's axis, degrees")
      ->check(in_range(0.01, 45.0));
  c->add_option("--separation-deg", a->separation_deg,
                "multi-position: smallest angle between two captured directions, degrees")
      ->check(in_range(0.01, 90.0));
  c->add_option("--poses", a->poses, "multi-position: poses to capture (>= 9)")
      ->transform(count_in_range(9, 1000));
  c->add_option("--settle-s", a->settle_s, "Still this long before a pose is rejected, s")
      ->check(non_negative());
  c->add_flag("--in-order", a->in_order,
              "Capture the poses only in the method's order (default: any order)");
  c->add_option("--gravity", a->gravity, "Magnitude calibrated output has at rest (1 = g)")
      ->check(positive());
  c->add_option("--accel-zero", a->accel_zero,
                "Raw accelerometer reading at zero specific force, x,y,z (32768,32768,32768 for "
                "unsigned 16-bit counts)")
      ->default_str("0,0,0");
  c->add_option("--input-gravity", a->input_gravity,
                "Gravity in raw units (16384 for counts at +-2 g); scales the still thresholds")
      ->check(positive())
      ->default_str("1; 9.80665 for m/s^2 column names");
  c->add_option("--gyro-units-per-dps", a->gyro_units_per_dps,
                "Raw gyroscope units per deg/s (131 for counts at +-250 dps)")
      ->check(positive())
      ->default_str("1; 0.0174533 for rad/s column names");
  c->add_flag("--no-progress", a->no_progress, "Leave out the progress events");
  c->add_option("--output,-o", a->output,
                "Calibration file to write (.json or .csv); an existing calibration file keeps "
                "its other blocks")
      ->default_str("none: nothing is saved");
  c->add_flag("--replace", a->replace, "Rewrite --output whole instead of updating one block");
  c->add_option("--report", a->report,
                "Also write the calibration report page (HTML with SVG plots) to this file")
      ->default_str("none");
  c->add_flag("--json", a->json_out, "One JSON object per line: the events, then the result");
  return Command{c, [a, c]() {
                   const std::vector<std::string> axis{"gram-schmidt", "six-position", "ferraris"};
                   const std::string unused =
                       unused_option_error(*c, "--method", a->method,
                                           {{"--tolerance-deg", axis},
                                            {"--in-order", axis},
                                            {"--rotation-angle-deg", {"ferraris"}},
                                            {"--gyro-unit", {"ferraris"}},
                                            {"--allow-reversed-rotation", {"ferraris"}},
                                            {"--separation-deg", {"multi-position"}},
                                            {"--poses", {"multi-position"}}},
                                           c->count("--method") > 0);
                   if (!unused.empty()) return fail_usage(unused);
                   a->method_given = c->count("--method") > 0;
                   a->input_gravity_given = c->count("--input-gravity") > 0;
                   a->gyro_units_given = c->count("--gyro-units-per-dps") > 0;
                   return run_session(*a);
                 }};
}

}  // namespace imucal::cli
