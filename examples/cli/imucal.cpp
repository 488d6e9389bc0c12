// imucal: command-line tool of libimucal.
//
//   imucal stats       statistics of a recording (whole, per segment, per still interval)
//   imucal calibrate   calibrate an accelerometer from a recording (--method gram-schmidt)
//   imucal apply       apply a calibration file to a recording, streaming (cmd_apply.cpp)
//   imucal check-pose  check that a still sensor lies in a required pose
//   imucal monitor     live pose feedback over a replayed recording (cmd_monitor.cpp)
//   imucal session     the guided calibration session over a recording (cmd_session.cpp)
//   imucal placement   check every sensor of a body setup (cmd_placement.cpp)
//   imucal demo        simulate a sensor, calibrate it, and compare with the truth
//
// Exit status: 0 success, 1 error (message on stderr), 3 check-pose / monitor / placement out of tolerance,
// CLI11's codes for bad command lines.

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cstdio>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "imucal/imucal.hpp"
#include "imucal/csv_stream.hpp"
#include "commands.hpp"
#include "options.hpp"
#include "common.hpp"
#include "methods.hpp"
#include "report.hpp"

using namespace imucal;
using nlohmann::json;
using namespace imucal::cli;

namespace {

// ---------------------------------------------------------------- stats
struct StatsArgs {
  InputOptions in;
  std::string segments;
  bool still = false;
  double window_s = 0.5, min_still_s = 1.0;
  bool json_out = false;
};

// The statistics of one block, per channel present.
struct BlockAcc {
  std::size_t begin = 0, end = 0;
  RunningStats accel, gyro, mag, temp;
};

json temp_json(const BlockStats& st) {
  return {{"mean", st.mean.x()}, {"std", st.std.x()}, {"min", st.min.x()}, {"max", st.max.x()}};
}

// "(x, y, z)" with 6 significant digits.
std::string vec_text(const Vec3& v) {
  std::ostringstream os;
  os.precision(6);
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

// Adds a sample to one channel's statistics; an error naming the sample when
// they overflow (values near the largest double), never a NaN mean.
Status push_checked(RunningStats& acc, const Vec3& x, const char* channel, std::size_t index,
                    const std::string& input) {
  acc.push(x);
  if (acc.finite()) return {};
  return make_error(ErrorCode::invalid_argument,
                    input + ": sample " + std::to_string(index) + ": " + channel + " " +
                        vec_text(x) +
                        ": the mean or the variance overflows a double (values too large to "
                        "average; rescale them)");
}

// imucal stats streams the recording through CsvStreamReader: the statistics
// are Welford accumulators (the ones block_stats() runs, so the numbers are
// the same bit for bit), one per block and channel. What is kept: one
// timestamp per sample (8 bytes) for the timing report, whose median step and
// gap list need them all. --still needs the whole recording (still detection
// looks back and forth over windows) and reads it into memory.
int cmd_stats(const StatsArgs& a) {
  const bool still_mode = a.still && a.segments.empty();  // --segments wins, as before
  InputNeeds needs;
  needs.accel = still_mode;  // still detection needs the accelerometer; statistics take any triad
  std::vector<SampleRange> ranges;
  if (!a.segments.empty()) {
    auto s = parse_segments(a.segments);
    if (!s) return fail(s.error());
    ranges = *s;
  }

  Recording timeline;  // timestamps only (all of them with --still: the whole recording)
  std::optional<StillDetection> det;
  std::vector<BlockAcc> blocks;
  bool has_accel = false, has_gyro = false, has_mag = false, has_temp = false;
  if (still_mode) {
    auto rec = load_input(a.in, needs);
    if (!rec) return fail(rec.error());
    StillOptions so;
    so.window_s = a.window_s;
    so.min_duration_s = a.min_still_s;
    auto d = detect_still(*rec, so);
    if (!d) return fail(d.error());
    det = *d;
    has_accel = rec->has_accel(), has_gyro = rec->has_gyro(), has_mag = rec->has_mag(),
    has_temp = rec->has_temp();
    for (const auto& iv : d->intervals) {
      BlockAcc b;
      b.begin = iv.begin;
      b.end = iv.end;
      for (std::size_t i = b.begin; i < b.end; ++i) {
        if (auto st = push_checked(b.accel, rec->accel[i], "accelerometer", i, a.in.input); !st)
          return fail(st.error());
        if (has_gyro)
          if (auto st = push_checked(b.gyro, rec->gyro[i], "gyroscope", i, a.in.input); !st)
            return fail(st.error());
        if (has_mag)
          if (auto st = push_checked(b.mag, rec->mag[i], "magnetometer", i, a.in.input); !st)
            return fail(st.error());
        if (has_temp)
          if (auto st = push_checked(b.temp, Vec3::Constant(rec->temp_C[i]), "temperature", i,
                                     a.in.input);
              !st)
            return fail(st.error());
      }
      blocks.push_back(std::move(b));
    }
    timeline.t_s = std::move(rec->t_s);
  } else {
    CsvStreamOptions so;
    so.csv = read_options(a.in, needs);
    auto reader = CsvStreamReader::open(a.in.input, so);
    if (!reader) return fail(reader.error());
    has_accel = reader->has_accel(), has_gyro = reader->has_gyro(), has_mag = reader->has_mag(),
    has_temp = reader->has_temp();
    if (ranges.empty()) ranges.emplace_back(0, std::numeric_limits<std::size_t>::max());
    for (const auto& [b, e] : ranges) {
      BlockAcc acc;
      acc.begin = b;
      acc.end = e;
      blocks.push_back(acc);
    }
    CsvChunk chunk;
    std::size_t row = 0;
    for (;;) {
      auto got = reader->read(chunk, 4096);
      if (!got) return fail(got.error());
      if (*got == 0) break;
      timeline.t_s.insert(timeline.t_s.end(), chunk.t_s.begin(), chunk.t_s.end());
      for (std::size_t i = 0; i < *got; ++i, ++row) {
        for (BlockAcc& b : blocks) {
          if (row < b.begin || row >= b.end) continue;
          const auto v3 = [](const std::vector<double>& v, std::size_t k) {
            return Vec3(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
          };
          if (has_accel)
            if (auto st = push_checked(b.accel, v3(chunk.accel, i), "accelerometer", row, a.in.input); !st)
              return fail(st.error());
          if (has_gyro)
            if (auto st = push_checked(b.gyro, v3(chunk.gyro, i), "gyroscope", row, a.in.input); !st)
              return fail(st.error());
          if (has_mag)
            if (auto st = push_checked(b.mag, v3(chunk.mag, i), "magnetometer", row, a.in.input); !st)
              return fail(st.error());
          if (has_temp)
            if (auto st = push_checked(b.temp, Vec3::Constant(chunk.temp_C[i]), "temperature", row,
                                       a.in.input);
                !st)
              return fail(st.error());
        }
      }
    }
    print_read_warnings(reader->info());
    if (a.segments.empty()) blocks.front().end = row;
    for (const BlockAcc& b : blocks)
      if (b.end > row)
        return fail(make_error(ErrorCode::out_of_range,
                               "--segments: range " + std::to_string(b.begin) + ":" +
                                   std::to_string(b.end) + " is past the " + std::to_string(row) +
                                   " samples"));
  }
  auto timing = timeline.timing();
  if (!timing) return fail(timing.error());

  std::string channels;
  for (auto [has, name] : {std::pair<bool, const char*>{has_accel, "accel"},
                           {has_gyro, "gyro"}, {has_mag, "mag"}, {has_temp, "temp"}})
    if (has) channels += (channels.empty() ? "" : ", ") + std::string(name);
  const std::vector<double>& t_s = timeline.t_s;
  json jblocks = json::array();
  std::ostringstream text;
  cli::print_timing(text, t_s.size(), channels, *timing);
  if (det) cli::print_detection(text, *det);
  for (const BlockAcc& blk : blocks) {
    const std::size_t b = blk.begin, e = blk.end;
    json jb{{"begin", b}, {"end", e}, {"t_begin_s", t_s[b]}, {"t_end_s", t_s[e - 1]}};
    text << "\nsamples " << b << "-" << e << " (" << t_s[b] << " - " << t_s[e - 1] << " s)\n";
    if (has_accel) {
      jb["accel"] = cli::to_json(blk.accel.stats());
      cli::print_stats(text, "accelerometer", blk.accel.stats(), 6);
    }
    if (has_gyro) {
      jb["gyro"] = cli::to_json(blk.gyro.stats());
      cli::print_stats(text, "gyroscope", blk.gyro.stats(), 6);
    }
    if (has_mag) {
      jb["mag"] = cli::to_json(blk.mag.stats());
      cli::print_stats(text, "magnetometer", blk.mag.stats(), 6);
    }
    if (has_temp) {
      const BlockStats st = blk.temp.stats();
      jb["temp_C"] = temp_json(st);
      text << "  temperature: mean " << st.mean.x() << " C, std " << st.std.x() << ", min "
           << st.min.x() << ", max " << st.max.x() << "\n";
    }
    jblocks.push_back(jb);
  }
  if (a.json_out) {
    json out{{"input", a.in.input}, {"samples", t_s.size()}, {"timing", cli::to_json(*timing)},
             {"blocks", jblocks}};
    if (det) out["still_detection"] = cli::to_json(*det);
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << text.str();
  }
  return 0;
}

// ------------------------------------------------------------ calibrate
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

  CalibrationOutput output_target() const {
    return {output, replace, {{in.input, "--input"}}};
  }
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
    std::cout << r->report.dump(2) << "\n";
  } else if (!a.output.empty()) {
    (a.output == "-" ? std::cerr : std::cout) << saved << "\n";
  }
  return 0;
}

int cmd_calibrate(const CalibrateArgs& a) {
  if (a.output == "-" && a.json_out)
    return fail_usage("--output - and --json both write to standard output; give --output a file name");
  if (!a.output.empty())  // before the work, not after it
    if (auto st = check_output_is_not_input(a.output, "--output", a.output_target().inputs); !st)
      return fail(st.error());
  InputNeeds needs;  // the accelerometer methods need it and its timestamps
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
    std::cout << out.dump(2) << "\n";
  } else {
    std::ostream& os = a.output == "-" ? std::cerr : std::cout;  // the calibration owns stdout
    if (r->detection) cli::print_detection(os, *r->detection);
    os << "\n";
    cli::print_table_procedure(os, *r, a.gravity);
    if (!a.output.empty()) os << saved << "\n";
  }
  return 0;
}

// ----------------------------------------------------------- check-pose
struct CheckPoseArgs {
  InputOptions in;
  std::string target = "+z";
  std::string calibration;
  double tolerance_deg = 2.0;
  double window_s = 0.5, min_still_s = 1.0;
  bool json_out = false;
};

int cmd_check_pose(const CheckPoseArgs& a) {
  auto target = parse_axis_target(a.target);
  if (!target) return fail(target.error());
  auto rec = load_input(a.in);
  if (!rec) return fail(rec.error());
  std::optional<CalibrationBlock> cal;
  if (!a.calibration.empty()) {
    auto c = load_calibration(a.calibration);
    if (!c) return fail(c.error());
    if (!c->accelerometer)
      return fail(make_error(ErrorCode::invalid_argument,
                             "'" + a.calibration + "' has no accelerometer calibration"));
    cal = c->accelerometer;
    for (auto& v : rec->accel) v = cal->cal.apply(v);
  }
  // Use the longest still interval; the whole recording when none is found.
  StillOptions so;
  so.window_s = a.window_s;
  so.min_duration_s = a.min_still_s;
  auto det = detect_still(*rec, so);
  if (!det) return fail(det.error());
  SampleRange block{0, rec->size()};
  bool still = false;
  for (const auto& iv : det->intervals) {
    if (!still || iv.end - iv.begin > block.second - block.first) block = {iv.begin, iv.end};
    still = true;
  }
  auto stats = block_stats(rec->accel, block.first, block.second);
  if (!stats) return fail(stats.error());
  auto tilt = tilt_from_accel(stats->mean);
  if (!tilt) return fail(tilt.error());
  const double err_deg = *angle_between(stats->mean, *target) * kDegPerRad;
  const bool ok = still && err_deg <= a.tolerance_deg;
  // The rotation that brings the measured up direction onto the target.
  const Vec3 axis = tilt->up.cross(*target);
  const Vec3 axis_unit = axis.norm() > 1e-12 ? Vec3(axis.normalized()) : Vec3::Zero();

  if (a.json_out) {
    json out{{"input", a.in.input},
             {"target", cli::to_json(*target)},
             {"still", still},
             {"samples", {block.first, block.second}},
             {"mean", cli::to_json(stats->mean)},
             {"u_a", cli::to_json(stats->u_a)},
             {"up", cli::to_json(tilt->up)},
             {"nearest_pose", nearest_pose_name(stats->mean)},
             {"error_deg", err_deg},
             {"tolerance_deg", a.tolerance_deg},
             {"within_tolerance", ok},
             {"axis_to_vertical_deg", cli::to_json(Vec3(tilt->axis_to_vertical_rad * kDegPerRad))},
             {"roll_deg", tilt->roll_rad * kDegPerRad},
             {"pitch_deg", tilt->pitch_rad * kDegPerRad},
             {"magnitude", tilt->magnitude},
             {"correction_axis", cli::to_json(axis_unit)},
             {"correction_deg", err_deg},
             {"calibrated", cal.has_value()}};
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("samples %zu-%zu (%s)\n", block.first, block.second,
                still ? "longest still interval" : "no still interval found: whole recording");
    std::printf("mean reading   (%.5f, %.5f, %.5f)%s, |a| = %.5f\n", stats->mean.x(),
                stats->mean.y(), stats->mean.z(), cal ? " calibrated" : " raw", tilt->magnitude);
    std::printf("nearest pose   %s\n", nearest_pose_name(stats->mean));
    std::printf("axis to vertical (deg)   x %.3f   y %.3f   z %.3f\n",
                tilt->axis_to_vertical_rad.x() * kDegPerRad,
                tilt->axis_to_vertical_rad.y() * kDegPerRad,
                tilt->axis_to_vertical_rad.z() * kDegPerRad);
    std::printf("roll %.3f deg, pitch %.3f deg\n", tilt->roll_rad * kDegPerRad,
                tilt->pitch_rad * kDegPerRad);
    std::printf("target %s: off by %.3f deg (tolerance %.3f deg) -> %s\n", a.target.c_str(),
                err_deg, a.tolerance_deg, ok ? "OK" : (still ? "OUT OF TOLERANCE" : "NOT STILL"));
    if (!ok && axis_unit.norm() > 0)
      std::printf("correction: rotate %.3f deg about sensor axis (%.3f, %.3f, %.3f)\n", err_deg,
                  axis_unit.x(), axis_unit.y(), axis_unit.z());
  }
  return ok ? 0 : kExitOutOfTolerance;
}

// ----------------------------------------------------------------- demo
struct DemoArgs {
  std::string output = "demo-calibration.json";
  std::string recording;
  std::uint64_t seed = 2026;
  bool json_out = false;
};

int cmd_demo(const DemoArgs& a) {
  if (a.output == "-" && a.recording == "-")
    return fail_usage("--output - and --recording - both write to standard output");
  if (a.recording == "-" && a.json_out)
    return fail_usage("--recording - and --json both write to standard output");
  if (a.output == "-" && a.json_out)
    return fail_usage("--output - and --json both write to standard output");
  if (!a.recording.empty()) {
    if (auto st = check_output_is_not_input(a.recording, "--recording",
                                                    {{a.output, "--output"}});
        !st)
      return fail(st.error());
    if (a.recording == a.output)
      return fail_usage("--recording and --output name the same file '" + a.output + "'");
  }
  // An MPU-6050 at +-2 g (16384 LSB/g) with realistic errors: scale +-3 %, axes
  // 0.3-0.6 deg off orthogonal, bias tens of mg, chip rotated 0.4 deg in its box.
  SimSensor sensor;
  Mat3 A;  // raw counts = A * f_g + b: lower triangular = the method's frame
  const double lsb = 16384.0;
  A << 1.021 * lsb, 0, 0,                                             //
      std::sin(0.5 * kRadPerDeg) * 0.987 * lsb, 0.987 * lsb, 0,        //
      std::sin(-0.3 * kRadPerDeg) * 1.013 * lsb, std::sin(0.6 * kRadPerDeg) * 1.013 * lsb,
      1.013 * lsb;
  sensor.accel.S = A.inverse();
  sensor.accel.b = Vec3(0.035, -0.021, 0.047) * lsb;
  sensor.accel_noise_density = 400e-6 * lsb;  // 400 ug/sqrt(Hz), the MPU-6050 datasheet figure
  sensor.accel_lsb = 1.0;
  sensor.accel_full_scale = 32767.0;
  sensor.gyro.S = Mat3::Identity() / 131.0;
  sensor.gyro.b = Vec3(40, -25, 12);
  sensor.gyro_noise_density = 0.005 * 131.0;
  sensor.gyro_lsb = 1.0;
  sensor.with_temp = true;
  sensor.mounting = Eigen::AngleAxisd(0.4 * kRadPerDeg, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  SimOptions so;
  so.rate_hz = 100.0;
  so.seed = a.seed;
  auto sim = simulate(sensor, gram_schmidt_poses(8.0, 3.0), so);
  if (!sim) return fail(sim.error());
  if (!a.recording.empty()) {
    report_removed_stale(remove_stale_temporaries(a.recording));
    if (auto st = write_recording_csv(a.recording, sim->recording); !st) return fail(st.error());
  }

  TableProcedureOptions o;
  o.method.gravity = 1.0;
  o.method.input_gravity = lsb;
  auto r = run_table_procedure(sim->recording, o);
  if (!r) return fail(r.error());
  std::string saved;
  {
    auto st = save_calibration_block({a.output, false, {}}, "accelerometer",
                                     CalibrationBlock{r->result.calibration, 1.0, "gram-schmidt"});
    if (!st) return fail(st.error());
    saved = *st;
  }
  StdoutToStderr report_redirect(a.output == "-" || a.recording == "-");  // report to stderr

  // The truth in the method's frame: the method returns S in the frame of the
  // sensor's own x axis and x-y plane, which is the frame A is written in.
  const Mat3& S_true = sensor.accel.S;
  const Mat3& S_rec = r->result.calibration.S;
  const Vec3 b_err = r->result.calibration.b - sensor.accel.b;
  const auto rel_err = [&](const Mat3& S) {
    return (S - S_true).cwiseAbs().maxCoeff() / S_true.cwiseAbs().maxCoeff();
  };
  const double s_err = rel_err(S_rec);
  // The method itself, fed the true bias: what remains is noise.
  std::array<Vec3, 3> means;
  for (int j = 0; j < 3; ++j) means[j] = r->raw_stats[j].mean;
  auto exact = gram_schmidt_calibrate(means, sensor.accel.b, o.method);
  if (!exact) return fail(exact.error());
  const double s_err_true_bias = rel_err(exact->calibration.S);
  if (a.json_out) {
    json out = cli::to_json(*r, 1.0);
    out["true_matrix"] = cli::to_json(S_true);
    out["true_bias"] = cli::to_json(sensor.accel.b);
    out["bias_error"] = cli::to_json(b_err);
    out["matrix_max_relative_error"] = s_err;
    out["matrix_max_relative_error_true_bias"] = s_err_true_bias;
    out["output"] = a.output;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << "imucal demo: a simulated MPU-6050 (+-2 g, 16384 LSB/g, 400 ug/sqrt(Hz), 100 Hz)\n"
               "lies on a levelled table +X up, +Y up, +Z up for 8 s each, turned by hand in "
               "between.\n\n";
  cli::print_detection(std::cout, *r->detection);
  std::cout << "\n";
  cli::print_table_procedure(std::cout, *r, 1.0);
  std::cout << "\nrecovered vs true\n";
  cli::print_matrix(std::cout, "  true S:", S_true, 9);
  cli::print_matrix(std::cout, "  recovered S:", S_rec, 9);
  std::printf("  max |S error| / max|S| = %.2e with the 3-pose bias, %.2e with the true bias\n",
              s_err, s_err_true_bias);
  std::printf("  true bias      (%.2f, %.2f, %.2f) counts\n", sensor.accel.b.x(), sensor.accel.b.y(),
              sensor.accel.b.z());
  std::printf("  recovered bias (%.2f, %.2f, %.2f) counts  [%s]\n", r->result.calibration.b.x(),
              r->result.calibration.b.y(), r->result.calibration.b.z(), r->bias_source.c_str());
  std::printf("  bias error     (%.2f, %.2f, %.2f) counts = (%.2f, %.2f, %.2f) mg\n", b_err.x(),
              b_err.y(), b_err.z(), b_err.x() / lsb * 1e3, b_err.y() / lsb * 1e3,
              b_err.z() / lsb * 1e3);
  std::printf("  (the 3-pose bias rule carries g*sin(e)/2 for every axis tilted by e toward the\n"
              "   up direction, by skew or mounting; six opposite poses remove it)\n");
  std::cout << "\n" << saved << "\n";
  if (!a.recording.empty()) std::cout << "recording: " << a.recording << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"imucal: calibrate and check inertial sensors (libimucal " +
               std::string(version_string()) + ")"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(version_string()));

  StatsArgs stats;
  auto* c_stats = app.add_subcommand("stats", "Statistics of a recording: mean, min, max, std, u_A");
  add_input_options(c_stats, stats.in);
  c_stats->add_option("--segments", stats.segments, "Sample ranges begin:end[,begin:end...]");
  auto* still_flag =
      c_stats->add_flag("--still", stats.still, "Statistics of each detected still interval (reads the whole recording "
                        "into memory; otherwise stats streams it, keeping one timestamp per sample)");
  still_flag->excludes("--segments");
  c_stats->add_option("--window-s", stats.window_s, "Still detection window, s (with --still)")
      ->check(positive())
      ->needs(still_flag);
  c_stats->add_option("--min-still-s", stats.min_still_s, "Shortest still interval, s (with --still)")
      ->check(positive())
      ->needs(still_flag);
  c_stats->add_flag("--json", stats.json_out, "Machine-readable output");

  CalibrateArgs cal;
  auto* c_cal = app.add_subcommand("calibrate", "Calibrate the accelerometer (and with ferraris the gyroscope) from a recording");
  add_input_options(c_cal, cal.in);
  c_cal->add_option("--method", cal.method, "Calibration method")
      ->check(CLI::IsMember({"gram-schmidt", "six-position", "multi-position", "ellipsoid", "ferraris"}));
  auto* o_sections = c_cal->add_option(
      "--sections", cal.sections,
      "ferraris: imucal section list (JSON: x_p, x_a, ..., z_rot with start/end sample indices)");
  c_cal->add_option("--parts-column", cal.parts_column,
                    "ferraris: the column labelling the sections (x_p, ..., z_rot), e.g. part")
      ->excludes(o_sections);
  c_cal->add_option("--rotation-angle-deg", cal.rotation_angle_deg,
                    "ferraris: the signed angle of each turn, degrees (360: one turn "
                    "counter-clockwise seen from above; -360 as imucal; 720 for a turntable)");
  c_cal->add_option("--gyro-unit", cal.gyro_unit, "ferraris: unit of the calibrated gyroscope")
      ->check(CLI::IsMember({"rad/s", "deg/s"}));
  c_cal->add_option("--gyro-sensitivity", cal.gyro_counts_per_dps,
                    "ferraris: nominal gyroscope sensitivity, raw units per deg/s (131 for an "
                    "MPU-6050 at +-250 deg/s, 1 for input in deg/s): checks each turn's angle")
      ->check(non_negative());
  c_cal->add_option("--gyro-full-scale", cal.gyro_full_scale,
                    "ferraris: raw gyroscope |value| that means saturated (0 = no check)")
      ->check(non_negative());
  c_cal->add_flag("--allow-reversed-rotation", cal.allow_reversed,
                  "ferraris: accept turns made the opposite way to --rotation-angle-deg (imucal does)");
  c_cal->add_option("--input-unit", cal.input_unit,
                    "Unit of the raw input, written to the calibration file (default: raw)");
  c_cal->add_option("--channel", cal.channel, "ellipsoid: the triad to fit, accel or mag")
      ->check(CLI::IsMember({"accel", "mag"}));
  c_cal->add_option("--target", cal.target,
                    "ellipsoid: calibrated magnitude, or 'mean' (mean |h|, as Magneto); "
                    "default: --gravity for accel, mean for mag");
  c_cal->add_option("--reject-sigma", cal.reject_sigma,
                    "ellipsoid: drop points whose |h| is more than k sigma from the mean (0 = off)")
      ->check(non_negative());
  c_cal->add_option("--output,-o", cal.output,
                    "Calibration file to write (.json or .csv; - for standard output); an existing "
                    "calibration file keeps its other blocks");
  c_cal->add_flag("--replace", cal.replace,
                  "Rewrite --output whole instead of updating one block of it");
  c_cal->add_option("--bias", cal.bias, "auto (3-pose rule) or x,y,z in raw units");
  c_cal->add_option("--segments", cal.segments, "The three pose ranges begin:end,begin:end,begin:end");
  c_cal->add_option("--gravity", cal.gravity, "Magnitude calibrated output has at rest (1 = g)")
      ->check(positive());
  c_cal->add_option("--input-gravity", cal.input_gravity,
                    "Gravity in raw units (16384 for counts at +-2 g); default = --gravity")
      ->check(non_negative());
  c_cal->add_option("--window-s", cal.window_s, "Still detection window, s")->check(positive());
  c_cal->add_option("--min-still-s", cal.min_still_s, "Shortest still interval, s")->check(positive());
  c_cal->add_option("--threshold", cal.threshold, "Accel variance threshold (raw units^2), 0 = automatic")
      ->check(non_negative());
  c_cal->add_flag("--json", cal.json_out, "Machine-readable output");

  CheckPoseArgs cp;
  auto* c_cp = app.add_subcommand("check-pose", "Check that a still sensor is in a required pose");
  add_input_options(c_cp, cp.in);
  c_cp->add_option("--target", cp.target, "Required up axis: +x, -x, +y, -y, +z, -z");
  c_cp->add_option("--tolerance-deg", cp.tolerance_deg, "Allowed angle, degrees")->check(positive());
  c_cp->add_option("--calibration,-c", cp.calibration, "Calibrate the accelerometer first");
  c_cp->add_option("--window-s", cp.window_s, "Still detection window, s")->check(positive());
  c_cp->add_option("--min-still-s", cp.min_still_s, "Shortest still interval, s")->check(positive());
  c_cp->add_flag("--json", cp.json_out, "Machine-readable output");

  DemoArgs demo;
  auto* c_demo = app.add_subcommand("demo", "Simulate a sensor, calibrate it, compare with the truth");
  c_demo->add_option("--output,-o", demo.output, "Calibration file to write");
  c_demo->add_option("--recording", demo.recording, "Also write the simulated recording (CSV)");
  c_demo->add_option("--seed", demo.seed, "Random seed of the simulation");
  c_demo->add_flag("--json", demo.json_out, "Machine-readable output");

  std::vector<Command> extra = add_extra_commands(app);

  harden_number_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints the help, the version or the usage error
    return rc == 0 ? 0 : kExitUsage;
  }
  remove_temporaries_on_signal();
  try {
    for (const Command& c : extra)
      if (*c.app) return c.run();
    if (*c_stats) return cmd_stats(stats);
    if (*c_cal) {
      const std::vector<std::string> still_methods{"gram-schmidt", "six-position", "multi-position",
                                                   "ferraris"};
      const std::string unused = unused_option_error(
          *c_cal, "--method", cal.method,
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
      if (cal.method == "ellipsoid" && cal.channel == "mag" && c_cal->count("--gravity") > 0)
        return fail_usage(
            "--gravity does nothing with --channel mag (the field magnitude is --target); "
            "leave it out");
      return cmd_calibrate(cal);
    }
    if (*c_cp) return cmd_check_pose(cp);
    if (*c_demo) return cmd_demo(demo);
  } catch (const std::exception& e) {
    std::cerr << "imucal: internal error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitError;
}
