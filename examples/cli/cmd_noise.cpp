// imucal noise: the overlapping Allan deviation of a still recording and the
// noise model read from it (white noise density, bias instability, rate
// random walk per axis), optionally written as a Kalibr imu.yaml (--yaml) and
// the curves as CSV (--csv). Outputs go through write_file_atomic(): a
// regular file is replaced whole, a link written through, a device or FIFO
// written directly, and an output that is one of the inputs is refused.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/allan.hpp"
#include "imucal/calibration_io.hpp"
#include "imucal/output_file.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

struct NoiseArgs {
  InputOptions in;
  std::string channels;  // empty: every gyro and accel channel the input has
  std::string yaml, csv;
  std::string calibration;            // --calibration: store the noise in its blocks
  std::string gyro_unit, accel_unit;  // empty: not given (nor stated by the column names)
  std::string mag_unit;               // the magnetometer's unit the column names state, or ""
  double gyro_scale = 0.0, accel_scale = 0.0;
  std::string taus = "octave";
  std::string rostopic = "/imu0";
  bool random_walk_bound = false;
  bool json_out = false;
};

std::string num(double x) {
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, x);
  return std::string(b, r.ptr);
}

std::string sci(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%.4e", x);
  return b;
}

// The unit of a channel's data as named in reports.
std::string unit_of(char group, const NoiseArgs& a) {
  if (group == 'g') {
    if (a.gyro_unit == "dps") return "deg/s";
    if (a.gyro_unit == "rads") return "rad/s";
    if (a.gyro_unit == "counts") return "counts";
  } else if (group == 'a') {
    if (a.accel_unit == "g") return "g";
    if (a.accel_unit == "mps2") return "m/s^2";
    if (a.accel_unit == "counts") return "counts";
  } else if (group == 'm' && !a.mag_unit.empty()) {
    return a.mag_unit;
  }
  return "input unit";
}

// The curves of the channels whose name starts with `group`.
AllanDeviation select(const AllanDeviation& all, char group) {
  AllanDeviation out = all;
  out.channels.clear();
  out.curves.clear();
  for (std::size_t c = 0; c < all.channels.size(); ++c)
    if (all.channels[c][0] == group) {
      out.channels.push_back(all.channels[c]);
      out.curves.push_back(all.curves[c]);
    }
  return out;
}

nlohmann::json figure_json(const NoiseFigure& f) {
  nlohmann::json j;
  j["status"] = f.status == NoiseFigureStatus::ok ? "ok" : "not_reached";
  j["value"] = f.value ? nlohmann::json(*f.value) : nlohmann::json(nullptr);
  j["tau_s"] = f.tau_s;
  if (f.status == NoiseFigureStatus::ok) {
    j["rel_error"] = f.rel_error;
    j["region_s"] = {f.region_begin_s, f.region_end_s};
  } else {
    j["note"] = f.note;
    if (f.needed_duration_s > 0) j["needed_duration_s"] = f.needed_duration_s;
  }
  return j;
}

std::string figure_text(const char* name, const NoiseFigure& f, const std::string& unit,
                        const char* at) {
  if (f.status != NoiseFigureStatus::ok) return std::string(name) + " " + f.note;
  char b[256];
  std::snprintf(b, sizeof b, "%s = %s %s %s (+-%.1f %%, tau %s-%s s)", name, sci(*f.value).c_str(),
                unit.c_str(), at, 100.0 * f.rel_error, num(f.region_begin_s).c_str(),
                num(f.region_end_s).c_str());
  return b;
}

// The units the column names state (ROS sensor_msgs, PlotJuggler: m/s^2 and
// rad/s; `_g`, `_dps`, `_mps2`, `_rads` suffixes) fill in --gyro-unit and
// --accel-unit when they are not given, as `imucal calibrate` reads them; a
// note says so.
void apply_named_units(NoiseArgs& a, const CsvReadInfo& info) {
  if (a.gyro_unit.empty() && (info.gyro_unit == "rad/s" || info.gyro_unit == "deg/s")) {
    a.gyro_unit = info.gyro_unit == "rad/s" ? "rads" : "dps";
    std::cerr << "imucal: note: the gyroscope columns are in " << info.gyro_unit
              << " (from the column names; --gyro-unit overrides)\n";
  }
  if (a.accel_unit.empty() && (info.accel_unit == "m/s^2" || info.accel_unit == "g")) {
    a.accel_unit = info.accel_unit == "m/s^2" ? "mps2" : "g";
    std::cerr << "imucal: note: the accelerometer columns are in " << info.accel_unit
              << " (from the column names; --accel-unit overrides)\n";
  }
}

int cmd_noise(NoiseArgs a) {
  // usage checks first (exit 2)
  if (a.gyro_unit == "counts" && !(a.gyro_scale > 0))
    return fail_usage("--gyro-unit counts needs --gyro-scale (counts per rad/s)");
  if (a.accel_unit == "counts" && !(a.accel_scale > 0))
    return fail_usage("--accel-unit counts needs --accel-scale (counts per m/s^2)");
  if (a.gyro_scale > 0 && a.gyro_unit != "counts")
    return fail_usage("--gyro-scale is only used with --gyro-unit counts; leave it out");
  if (a.accel_scale > 0 && a.accel_unit != "counts")
    return fail_usage("--accel-scale is only used with --accel-unit counts; leave it out");
  const int to_stdout = (a.yaml == "-") + (a.csv == "-") + (a.json_out ? 1 : 0);
  if (a.calibration == "-")
    return fail_usage(
        "--calibration must name a calibration file (its blocks are updated in place)");
  if (to_stdout > 1)
    return fail_usage("only one of --yaml -, --csv - and --json can write standard output");

  InputNeeds needs;
  needs.accel = false;
  CsvReadInfo info;
  auto rec = load_input(a.in, needs, &info);
  if (!rec) return fail(rec.error());
  apply_named_units(a, info);
  if (!a.yaml.empty() && (a.gyro_unit.empty() || a.accel_unit.empty()))
    return fail_usage(
        "--yaml writes SI units: give the units of the recording with --gyro-unit (dps, rads or "
        "counts) and --accel-unit (g, mps2 or counts); the column names of --input " +
        a.in.input + " do not state them");
  a.mag_unit = info.mag_unit;
  std::vector<std::string> names;
  if (a.channels.empty()) {
    if (rec->has_gyro()) names.insert(names.end(), {"gx", "gy", "gz"});
    if (rec->has_accel()) names.insert(names.end(), {"ax", "ay", "az"});
    if (names.empty())
      return fail(make_error(ErrorCode::invalid_argument,
                             "--input " + a.in.input +
                                 " has no gyroscope (gx, gy, gz) or accelerometer (ax, ay, az) "
                                 "columns; name the channels with --channels"));
  } else {
    names = split(a.channels, ',');
    for (const std::string& n : names)
      if (n.empty()) return fail_usage("--channels: empty channel name in '" + a.channels + "'");
  }
  AllanOptions ao;
  ao.taus = a.taus == "all"      ? AllanTaus::all
            : a.taus == "decade" ? AllanTaus::decade
                                 : AllanTaus::octave;
  auto adev = overlapping_allan_deviation(*rec, names, ao);
  if (!adev) {
    const std::string& m = adev.error().message;
    const bool about_channel = m.rfind("unknown channel", 0) == 0 || m.rfind("channel '", 0) == 0;
    return fail(make_error(adev.error().code,
                           (about_channel ? "--channels: " : "--input " + a.in.input + ": ") + m));
  }

  // one model per sensor (the units differ)
  struct Sensor {
    char group;
    const char* name;
    Result<NoiseModel> model = make_error(ErrorCode::invalid_argument, "");
    bool present = false;
  };
  std::vector<Sensor> sensors;
  for (auto [g, nm] : {std::pair<char, const char*>{'g', "gyroscope"},
                       {'a', "accelerometer"},
                       {'m', "magnetometer"}}) {
    AllanDeviation part = select(*adev, g);
    if (part.channels.empty()) continue;
    Sensor s{g, nm, estimate_noise(part, unit_of(g, a)), true};
    if (!s.model)
      return fail(make_error(s.model.error().code,
                             "--input " + a.in.input + ": " + s.model.error().message));
    sensors.push_back(std::move(s));
  }

  std::string yaml_text;
  if (!a.yaml.empty()) {
    const NoiseModel* gm = nullptr;
    const NoiseModel* am = nullptr;
    for (const Sensor& s : sensors) {
      if (s.group == 'g' && s.model->axes.size() == 3) gm = &*s.model;
      if (s.group == 'a' && s.model->axes.size() == 3) am = &*s.model;
    }
    if (gm == nullptr || am == nullptr)
      return fail_usage(
          "--yaml needs the three gyroscope and three accelerometer channels "
          "(--channels gx,gy,gz,ax,ay,az)");
    KalibrYamlOptions ko;
    ko.units.gyro = a.gyro_unit == "dps"    ? GyroUnit::deg_per_s
                    : a.gyro_unit == "rads" ? GyroUnit::rad_per_s
                                            : GyroUnit::counts;
    ko.units.gyro_counts_per_rad_s = a.gyro_scale;
    ko.units.accel = a.accel_unit == "g"      ? AccelUnit::g
                     : a.accel_unit == "mps2" ? AccelUnit::mps2
                                              : AccelUnit::counts;
    ko.units.accel_counts_per_mps2 = a.accel_scale;
    ko.rostopic = a.rostopic;
    ko.missing_random_walk = a.random_walk_bound ? MissingRandomWalk::upper_bound
                                                 : MissingRandomWalk::error;
    auto y = kalibr_imu_yaml(*gm, *am, ko);
    if (!y) {
      std::string m = y.error().message;
      const std::string hint = " (or write its upper bound explicitly)";
      if (const auto at = m.find(hint); at != std::string::npos)
        m.replace(at, hint.size(), "; or write its upper bound with --random-walk-bound");
      return fail(make_error(y.error().code, "--yaml: " + m));
    }
    yaml_text = std::move(*y);
  }

  std::string csv_text;
  if (!a.csv.empty()) {
    csv_text = "tau_s,m,terms";
    for (const std::string& c : adev->channels) csv_text += "," + c + "_adev," + c + "_rel_error";
    csv_text += "\n";
    const std::size_t rows = adev->curves.empty() ? 0 : adev->curves[0].size();
    for (std::size_t i = 0; i < rows; ++i) {
      const AllanPoint& p0 = adev->curves[0][i];
      csv_text += num(p0.tau_s) + "," + std::to_string(p0.m) + "," + std::to_string(p0.terms);
      for (const auto& curve : adev->curves)
        csv_text += "," + num(curve[i].adev) + "," + num(curve[i].rel_error);
      csv_text += "\n";
    }
  }

  // write the outputs (never over an input)
  std::vector<NamedPath> inputs = {{a.in.input, "--input"}};
  for (const auto& [path, option, text] :
       {std::tuple<const std::string&, const char*, const std::string&>{a.yaml, "--yaml",
                                                                        yaml_text},
        {a.csv, "--csv", csv_text}}) {
    if (path.empty()) continue;
    if (auto st = check_output_is_not_input(path, option, inputs); !st) return fail(st.error());
    if (auto st = write_file_atomic(path, text); !st) return fail(st.error());
    inputs.push_back({path, option});
  }

  // the noise objects of an existing calibration file's blocks
  std::string saved;
  if (!a.calibration.empty()) {
    auto cal = load_calibration(a.calibration);
    if (!cal)
      return fail(make_error(cal.error().code,
                             "--calibration: " + cal.error().message +
                                 " (the noise is added to the blocks of an existing calibration "
                                 "file: calibrate first)"));
    std::vector<std::pair<std::string, CalibrationBlock>> blocks;
    for (const Sensor& s : sensors) {
      std::optional<CalibrationBlock>& blk = s.group == 'g'   ? cal->gyroscope
                                             : s.group == 'a' ? cal->accelerometer
                                                              : cal->magnetometer;
      if (!blk) {
        std::cerr << "imucal: warning: --calibration " << a.calibration << " has no " << s.name
                  << " block: its noise is not stored (calibrate the " << s.name << " first)\n";
        continue;
      }
      CalibrationBlock b = *blk;
      b.noise = *s.model;
      blocks.emplace_back(s.name, std::move(b));
    }
    if (blocks.empty())
      return fail(make_error(ErrorCode::invalid_argument,
                             "--calibration " + a.calibration +
                                 " has no block for the measured channels: nothing to store"));
    auto st = save_calibration_blocks({a.calibration, false, inputs}, blocks);
    if (!st) return fail(st.error());
    saved = "noise: " + *st;
  }

  std::ostream& os = (a.yaml == "-" || a.csv == "-") ? std::cerr : std::cout;
  if (a.json_out) {
    nlohmann::json j;
    j["input"] = a.in.input;
    j["samples"] = adev->samples;
    j["sample_rate_hz"] = 1.0 / adev->tau0_s;
    j["duration_s"] = static_cast<double>(adev->samples) * adev->tau0_s;
    nlohmann::json axes = nlohmann::json::array();
    for (const Sensor& s : sensors)
      for (const AxisNoise& ax : s.model->axes) {
        const std::string& u = s.model->unit;
        axes.push_back({{"channel", ax.channel},
                        {"sensor", s.name},
                        {"unit", u},
                        {"white_noise", figure_json(ax.white_noise)},
                        {"white_noise_unit", u + "/sqrt(Hz)"},
                        {"bias_instability", figure_json(ax.bias_instability)},
                        {"bias_instability_unit", u},
                        {"rate_random_walk", figure_json(ax.rate_random_walk)},
                        {"rate_random_walk_unit", u + "/s/sqrt(Hz)"},
                        {"rate_random_walk_bound", ax.rate_random_walk_bound}});
      }
    j["axes"] = axes;
    if (!a.yaml.empty()) j["yaml"] = a.yaml;
    if (!a.csv.empty()) j["csv"] = a.csv;
    if (!a.calibration.empty()) j["calibration"] = a.calibration;
    os << with_envelope(j, "noise").dump(2) << "\n";
    return 0;
  }
  char head[256];
  std::snprintf(head, sizeof head,
                "%zu samples at %s Hz (%s s); %zu cluster sizes up to tau = %s s\n", adev->samples,
                num(1.0 / adev->tau0_s).c_str(),
                num(static_cast<double>(adev->samples) * adev->tau0_s).c_str(),
                adev->curves[0].size(), num(adev->curves[0].back().tau_s).c_str());
  os << head;
  for (const Sensor& s : sensors)
    for (const AxisNoise& ax : s.model->axes) {
      const std::string& u = s.model->unit;
      os << ax.channel << ": " << figure_text("N", ax.white_noise, u + "/sqrt(Hz)", "at 1 s")
         << "\n    " << figure_text("B", ax.bias_instability, u, "(min/0.664)") << "\n    "
         << figure_text("K", ax.rate_random_walk, u + "/s/sqrt(Hz)", "at 3 s") << "\n";
    }
  if (!a.yaml.empty()) os << "wrote Kalibr noise parameters to " << a.yaml << "\n";
  if (!a.csv.empty()) os << "wrote the Allan deviation curves to " << a.csv << "\n";
  if (!saved.empty()) os << saved << "\n";
  return 0;
}

}  // namespace

Command add_noise_command(CLI::App& app) {
  auto args = std::make_shared<NoiseArgs>();
  CLI::App* c = app.add_subcommand(
      "noise", "Allan deviation of a still recording and its noise model (N, B, K; Kalibr yaml)");
  add_input_options(c, args->in);
  c->add_option("--channels", args->channels, "Channels, e.g. gx,gy,gz,ax,ay,az")
      ->default_str("every gyroscope and accelerometer channel");
  c->add_option("--yaml", args->yaml, "Write a Kalibr imu.yaml (SI units; - for standard output)")
      ->default_str("none: not written");
  c->add_option("--csv", args->csv,
                "Write the Allan deviation curves as CSV (- for standard output)")
      ->default_str("none: not written");
  c->add_option("--gyro-unit", args->gyro_unit, "Unit of the gyro columns: dps, rads or counts")
      ->check(CLI::IsMember({"dps", "rads", "counts"}))
      ->default_str("the unit the column names state, else none (figures in the input unit)");
  c->add_option("--gyro-scale", args->gyro_scale, "Gyro counts per rad/s (with --gyro-unit counts)")
      ->check(positive())
      ->default_str("none (needed with --gyro-unit counts)");
  c->add_option("--accel-unit", args->accel_unit, "Unit of the accel columns: g, mps2 or counts")
      ->check(CLI::IsMember({"g", "mps2", "counts"}))
      ->default_str("the unit the column names state, else none (figures in the input unit)");
  c->add_option("--accel-scale", args->accel_scale,
                "Accel counts per m/s^2 (with --accel-unit counts)")
      ->check(positive())
      ->default_str("none (needed with --accel-unit counts)");
  c->add_option("--taus", args->taus, "Cluster sizes: octave, all or decade")
      ->check(CLI::IsMember({"octave", "all", "decade"}));
  c->add_option("--rostopic", args->rostopic, "rostopic of the Kalibr yaml");
  c->add_flag("--random-walk-bound", args->random_walk_bound,
              "--yaml: write the upper bound of a random walk that was not reached (marked)");
  c->add_option("--calibration", args->calibration,
                "Store the noise figures in the blocks of this existing calibration file (JSON)")
      ->default_str("none: not stored");
  c->add_flag("--json", args->json_out, "Machine-readable report");
  return {c, [args] { return cmd_noise(*args); }};
}

}  // namespace imucal::cli
