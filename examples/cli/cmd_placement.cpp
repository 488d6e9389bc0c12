// `imucal placement`: checks the placement of a set of worn sensors against
// a placement model (imucal/placement.hpp). Each sensor's recording is
// replayed through a PoseMonitor; its last still window (without spikes or
// saturated samples) is its reading, or, when it never rests, its final
// window as a moving reading. Prints the report (or JSON); exit 0 when the
// check passes, 3 when it fails, 1 on an error.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

using nlohmann::json;

struct PlacementArgs {
  std::string model;
  std::vector<std::string> inputs;        // NAME=file.csv
  std::vector<std::string> calibrations;  // NAME=cal.json
  std::string columns;
  std::size_t skip_lines = 0;
  double rate_hz = 0.0;
  double window_s = 1.0;
  double input_gravity = 1.0;
  double gyro_units_per_dps = 1.0;
  bool allow_unknown = false;
  bool json_out = false;
};

// "NAME=path" -> (NAME, path), or an error naming the option.
Result<std::pair<std::string, std::string>> split_named(const std::string& s, const char* option) {
  const auto eq = s.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == s.size())
    return make_error(ErrorCode::invalid_argument,
                      std::string(option) + ": expected NAME=FILE, got '" + s + "'");
  return std::make_pair(s.substr(0, eq), s.substr(eq + 1));
}

// What one sensor's recording gave.
struct SensorInput {
  std::string file;
  std::string calibration;
  std::size_t samples = 0;
  std::optional<PoseFeedback> last_still;  // the last still, clean window
  PoseFeedback final_fb;                   // the window at the end of the recording
};

Result<SensorInput> read_sensor(const PlacementArgs& a, const std::string& file,
                                const std::string& cal_path) {
  InputOptions io;
  io.input = file;
  io.columns = a.columns;
  io.skip_lines = a.skip_lines;
  io.rate_hz = a.rate_hz;
  auto rec = load_input(io);
  if (!rec) return rec.error();
  if (rec->size() == 0)
    return make_error(ErrorCode::invalid_argument, "'" + file + "' has no samples");
  PoseMonitorOptions o;
  o.window_s = a.window_s;
  double units_per_g = a.input_gravity;
  if (!cal_path.empty()) {
    auto c = load_accelerometer_calibration(cal_path);
    if (!c) return c.error();
    o.accel_calibration = c->cal;
    units_per_g = c->gravity;
  }
  o.set_units(units_per_g, a.gyro_units_per_dps);
  const double span_s = rec->t_s.back() - rec->t_s.front();
  if (rec->size() > 1 && span_s > 0.0)
    o.max_sample_rate_hz = std::max(1000.0, 2.0 * static_cast<double>(rec->size() - 1) / span_s);
  auto m = PoseMonitor::create(o);
  if (!m) return make_error(m.error().code, file + ": " + m.error().message);
  SensorInput s;
  s.file = file;
  s.calibration = cal_path;
  s.samples = rec->size();
  for (std::size_t i = 0; i < rec->size(); ++i) {
    const PoseFeedback& fb = m->push(rec->sample(i));
    if (fb.still && !fb.abnormal()) s.last_still = fb;
  }
  s.final_fb = m->feedback();
  return s;
}

json nan_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json vec_or_null(const Vec3& v) { return v.allFinite() ? to_json(v) : json(nullptr); }

json report_json(const PlacementReport& r, const PlacementModel& model,
                 const std::map<std::string, SensorInput>& inputs) {
  json sensors = json::array();
  for (const SensorPlacement& s : r.sensors) {
    json j{{"name", s.name},
           {"status", to_string(s.status)},
           {"pass", s.pass},
           {"measured_up", vec_or_null(s.measured_up)},
           {"target", to_json(s.required_up)},
           {"error_deg", nan_null(s.error_rad * kDegPerRad)},
           {"tolerance_deg", s.tolerance_rad * kDegPerRad},
           {"correction",
            {{"axis", vec_or_null(s.correction.axis)},
             {"axis_words", s.correction.axis_words},
             {"body_words", s.correction.body_words},
             {"angle_deg", nan_null(s.correction.angle_rad * kDegPerRad)}}},
           {"message", s.message}};
    j["nearest_pose"] = std::isfinite(s.error_rad) ? json(to_string(s.nearest_pose))
                                                   : json(nullptr);
    const auto it = inputs.find(s.name);
    if (it != inputs.end()) {
      j["input"] = it->second.file;
      j["samples"] = it->second.samples;
      j["still_window_t_s"] = it->second.last_still ? json(it->second.last_still->t_s)
                                                    : json(nullptr);
    }
    sensors.push_back(j);
  }
  json joints = json::array();
  for (const JointPlacement& jp : r.joints) {
    joints.push_back(json{{"name", jp.name},
                          {"sensors", {jp.sensor_a, jp.sensor_b}},
                          {"status", to_string(jp.status)},
                          {"pass", jp.pass},
                          {"inclination_deg", nan_null(jp.inclination_rad * kDegPerRad)},
                          {"expected_deg", jp.expected_rad * kDegPerRad},
                          {"error_deg", nan_null(jp.error_rad * kDegPerRad)},
                          {"tolerance_deg", jp.tolerance_rad * kDegPerRad},
                          {"message", jp.message}});
  }
  return json{{"model", model.name},
              {"posture", model.posture},
              {"pass", r.pass},
              {"sensors", sensors},
              {"joints", joints},
              {"unknown_sensors", r.unknown_sensors},
              {"missing_sensors", r.missing_sensors},
              {"moving_sensors", r.moving_sensors},
              {"invalid_sensors", r.invalid_sensors}};
}

int run_placement(const PlacementArgs& a) {
  auto model = load_placement_model(a.model);
  if (!model) return fail(model.error());
  std::map<std::string, std::string> files, cals;
  for (const std::string& s : a.inputs) {
    auto nf = split_named(s, "--input");
    if (!nf) return fail(nf.error());
    if (!files.emplace(nf->first, nf->second).second)
      return fail(make_error(ErrorCode::invalid_argument,
                             "--input: sensor '" + nf->first + "' is given twice"));
  }
  for (const std::string& s : a.calibrations) {
    auto nf = split_named(s, "--calibration");
    if (!nf) return fail(nf.error());
    if (!files.count(nf->first))
      return fail(make_error(ErrorCode::invalid_argument,
                             "--calibration: sensor '" + nf->first + "' has no --input"));
    if (!cals.emplace(nf->first, nf->second).second)
      return fail(make_error(ErrorCode::invalid_argument,
                             "--calibration: sensor '" + nf->first + "' is given twice"));
  }
  PlacementCheckOptions po;
  po.allow_unknown_sensors = a.allow_unknown;
  auto check = PlacementCheck::create(*model, po);
  if (!check) return fail(check.error());

  std::map<std::string, SensorInput> inputs;
  std::map<std::string, SensorReading> readings;
  for (const auto& [name, file] : files) {
    const auto c = cals.find(name);
    auto s = read_sensor(a, file, c == cals.end() ? std::string() : c->second);
    if (!s) return fail(make_error(s.error().code, "sensor '" + name + "': " + s.error().message));
    SensorReading r = s->last_still ? SensorReading::from(*s->last_still)
                                    : SensorReading{s->final_fb.accel_mean, false};
    readings.emplace(name, r);
    inputs.emplace(name, std::move(*s));
  }
  const PlacementReport rep = check->check(readings);

  if (a.json_out) {
    json j = report_json(rep, check->model(), inputs);
    j["model_file"] = a.model;
    std::cout << with_envelope(j, "placement").dump(2) << "\n";
  } else {
    const PlacementModel& m = check->model();
    std::printf("placement model: %s (%s)\n", m.name.empty() ? a.model.c_str() : m.name.c_str(),
                m.posture.empty() ? "no posture given" : m.posture.c_str());
    for (const auto& [name, s] : inputs) {
      std::printf("  %-10s %s: %zu samples, ", name.c_str(), s.file.c_str(), s.samples);
      if (s.last_still)
        std::printf("last still window ends at t %.2f s%s\n", s.last_still->t_s,
                    s.calibration.empty() ? "" : (", calibrated by " + s.calibration).c_str());
      else
        std::printf("never still: its final window is used as a moving reading\n");
    }
    std::printf("\n%s", rep.summary().c_str());
  }
  return rep.pass ? 0 : kExitOutOfTolerance;
}

}  // namespace

Command add_placement_command(CLI::App& app) {
  auto a = std::make_shared<PlacementArgs>();
  CLI::App* c = app.add_subcommand("placement",
                                   "Check the placement of worn sensors against a placement model");
  c->add_option("--model,-m", a->model,
                "Placement model (JSON, e.g. examples/placement/lower_body.json)")
      ->required();
  c->add_option("--input,-i", a->inputs, "NAME=recording.csv, one per sensor (repeat the option)")
      ->required();
  c->add_option("--calibration,-c", a->calibrations,
                "NAME=cal.json: apply that file's accelerometer block to sensor NAME (repeatable)");
  c->add_option("--columns", a->columns,
                "Column names of headerless files, e.g. t,ax,ay,az (- skips a column)")
      ->default_str("none: the header names the columns");
  c->add_option("--skip-lines", a->skip_lines, "Lines to skip before the header or data");
  c->add_option("--rate", a->rate_hz, "Sample rate (Hz) of files without a time column")
      ->check(positive())
      ->default_str("none: from the time column");
  c->add_option("--window-s", a->window_s, "Still window, s")->check(positive());
  c->add_option("--input-gravity", a->input_gravity,
                "Gravity in raw accelerometer units (scales the still thresholds; a sensor's "
                "calibration sets its own)")
      ->check(positive());
  c->add_option("--gyro-units-per-dps", a->gyro_units_per_dps,
                "Raw gyroscope units per deg/s (131 for counts at +-250 dps)")
      ->check(positive());
  c->add_flag("--allow-unknown", a->allow_unknown,
              "A recording named after no sensor of the model is reported but does not fail");
  c->add_flag("--json", a->json_out, "Machine-readable report");
  return Command{c, [a]() { return run_placement(*a); }};
}

}  // namespace imucal::cli
