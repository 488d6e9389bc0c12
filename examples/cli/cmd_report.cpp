// `imucal report`: the calibration report page (examples/common report_html)
// of a recording and a calibration file: the recording over time raw and
// calibrated with the still intervals it finds shaded and named, per pose
// |a| - g before and after and the reference tool's parameter table, the
// directions on the sphere, the parameters, and the noise (the calibration
// file's noise model; the Allan deviation curves with --noise-input).
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/allan.hpp"
#include "imucal/pose.hpp"
#include "imucal/still.hpp"
#include "imucal_examples/report_html.hpp"
#include "options.hpp"

namespace imucal::cli {
namespace {

struct ReportArgs {
  InputOptions in;
  std::string calibration;
  std::string output;
  std::string noise_input;
  std::string title = "imucal calibration report";
  double input_gravity = 0.0;
  double window_s = 0.5, min_still_s = 1.0, threshold = 0.0;
};

// The Allan deviation and noise model of one sensor of the noise recording.
Result<examples::ReportNoise> noise_of(const Recording& rec, const std::vector<std::string>& ch,
                                       const std::string& sensor, const std::string& unit,
                                       const std::string& input) {
  auto adev = overlapping_allan_deviation(rec, ch);
  if (!adev)
    return make_error(adev.error().code, "--noise-input " + input + ": " + adev.error().message);
  auto model = estimate_noise(*adev, unit);
  if (!model)
    return make_error(model.error().code, "--noise-input " + input + ": " + model.error().message);
  examples::ReportNoise n;
  n.sensor = sensor;
  n.model = *model;
  n.curves = *adev;
  return n;
}

int cmd_report(const ReportArgs& a) {
  std::vector<NamedPath> inputs = {{a.in.input, "--input"}, {a.calibration, "--calibration"}};
  if (!a.noise_input.empty()) inputs.push_back({a.noise_input, "--noise-input"});
  for (const NamedPath& p : inputs)
    if (p.path == a.output && a.output != "-")
      return fail(make_error(ErrorCode::invalid_argument,
                             "--output '" + a.output + "' is the same file as " + p.option + " '" +
                                 p.path + "': choose another name for the report"));
  if (auto st = check_output_is_not_input(a.output, "--output", inputs); !st)
    return fail(st.error());
  auto cal = load_calibration(a.calibration);
  if (!cal) return fail(make_error(cal.error().code, "--calibration: " + cal.error().message));
  InputNeeds needs;
  needs.accel = false;
  CsvReadInfo info;
  auto rec = load_input(a.in, needs, &info);
  if (!rec) return fail(rec.error());
  const bool accel = cal->accelerometer && rec->has_accel();
  const bool gyro = cal->gyroscope && rec->has_gyro();
  const bool mag = cal->magnetometer && rec->has_mag();
  if (!accel && !gyro && !mag)
    return fail(make_error(ErrorCode::invalid_argument,
                           "--input " + a.in.input +
                               " has no columns of the triads that --calibration " + a.calibration +
                               " calibrates (accelerometer ax, ay, az; gyroscope gx, gy, gz; "
                               "magnetometer mx, my, mz)"));

  examples::ReportInput r;
  r.title = a.title;
  r.input_path = a.in.input;
  r.recording = &*rec;
  r.time_is_sample_index = info.time_from_index;
  r.calibration = *cal;
  r.input_gravity = a.input_gravity;
  r.warnings = info.warnings;
  for (auto [b, name] : {std::pair<const std::optional<CalibrationBlock>*, const char*>{
                             &cal->accelerometer, "accelerometer"},
                         {&cal->gyroscope, "gyroscope"},
                         {&cal->magnetometer, "magnetometer"}}) {
    if (!b->has_value()) continue;
    if (r.method.empty()) r.method = (*b)->method.empty() ? "" : (*b)->method;
    const auto p = examples::block_parameters(name, **b);
    r.parameters.insert(r.parameters.end(), p.begin(), p.end());
    if ((*b)->noise) r.noise.push_back({name, *(*b)->noise, std::nullopt});
  }
  if (r.method.empty()) r.method = "not stated in " + a.calibration;
  r.method = "from " + a.calibration + ": " + r.method;
  if (cal->accelerometer && !cal->accelerometer->input_unit.empty())
    r.raw_accel_unit = cal->accelerometer->input_unit;
  if (cal->gyroscope && !cal->gyroscope->input_unit.empty())
    r.raw_gyro_unit = cal->gyroscope->input_unit;
  if (cal->magnetometer && !cal->magnetometer->input_unit.empty())
    r.raw_mag_unit = cal->magnetometer->input_unit;

  // the still intervals, named by their calibrated direction
  if (accel) {
    StillOptions so;
    so.window_s = a.window_s;
    so.min_duration_s = a.min_still_s;
    so.accel_threshold = a.threshold;
    auto d = detect_still(*rec, so);
    if (!d) {
      r.warnings.push_back("no still intervals: " + d.error().message);
    } else {
      examples::ReportSphere sphere;
      sphere.title = "accelerometer still directions (calibrated)";
      std::vector<SampleRange> used;
      for (std::size_t i = 0; i < d->intervals.size(); ++i) {
        const StillInterval& iv = d->intervals[i];
        const Vec3 up = cal->accelerometer->cal.apply(iv.accel_mean);
        const std::string label = "#" + std::to_string(i + 1) + " " + nearest_pose_name(up);
        r.spans.push_back({iv.t_begin_s, iv.t_end_s, label, examples::ReportSpanKind::pose});
        examples::ReportPose p;
        p.label = label;
        p.samples = SampleRange{iv.begin, iv.end};
        p.t_begin_s = iv.t_begin_s;
        p.t_end_s = iv.t_end_s;
        r.poses.push_back(p);
        used.emplace_back(iv.begin, iv.end);
        sphere.directions.push_back(up);
      }
      examples::add_still_detection(r, *d, *rec, used);
      if (!d->intervals.empty()) {  // how well the file's calibration maps these poses onto g
        std::vector<Vec3> means;
        for (const StillInterval& iv : d->intervals) means.push_back(iv.accel_mean);
        const CalibrationBlock& b = *cal->accelerometer;
        const CalibrationQuality q = compute_quality(
            means, b.cal, b.gravity, a.input_gravity > 0 ? a.input_gravity : b.gravity);
        char line[256];
        std::snprintf(line, sizeof line,
                      "residual |S (m - b)| - g over the %zu still means: RMS %.3g, max %.3g "
                      "(g = %g)",
                      q.count, q.rms_after, q.max_abs_after, b.gravity);
        r.notes.insert(r.notes.begin(), line);
      }
      if (!sphere.directions.empty()) {
        const SphereCoverage c = sphere_coverage(sphere.directions);
        sphere.coverage = c.cell_fraction;
        sphere.coverage_text = "coverage " + std::to_string(c.cells_hit) + " of " +
                               std::to_string(c.cells_total) + " cells (sphere_coverage)";
        r.spheres.push_back(std::move(sphere));
      }
    }
  }
  if (mag) {
    examples::ReportSphere sphere;
    sphere.title = "magnetometer directions (calibrated)";
    for (const Vec3& m : rec->mag) sphere.directions.push_back(cal->magnetometer->cal.apply(m));
    const SphereCoverage c = sphere_coverage(sphere.directions);
    sphere.coverage = c.cell_fraction;
    sphere.coverage_text = "coverage " + std::to_string(c.cells_hit) + " of " +
                           std::to_string(c.cells_total) + " cells (sphere_coverage)";
    r.spheres.push_back(std::move(sphere));
  }
  if (!a.noise_input.empty()) {
    InputOptions ni = a.in;
    ni.input = a.noise_input;
    CsvReadInfo ninfo;
    auto nrec = read_recording_csv(ni.input, read_options(ni, needs), &ninfo);
    if (!nrec) return fail(make_error(nrec.error().code, "--noise-input: " + nrec.error().message));
    print_read_warnings(ninfo);
    if (!nrec->has_gyro() && !nrec->has_accel())
      return fail(make_error(ErrorCode::invalid_argument,
                             "--noise-input " + a.noise_input +
                                 " has no gyroscope (gx, gy, gz) or accelerometer (ax, ay, az) "
                                 "columns"));
    r.noise.clear();  // the curves replace the file's figures
    if (nrec->has_gyro()) {
      auto n = noise_of(*nrec, {"gx", "gy", "gz"}, "gyroscope", r.raw_gyro_unit, a.noise_input);
      if (!n) return fail(n.error());
      r.noise.push_back(std::move(*n));
    }
    if (nrec->has_accel()) {
      auto n =
          noise_of(*nrec, {"ax", "ay", "az"}, "accelerometer", r.raw_accel_unit, a.noise_input);
      if (!n) return fail(n.error());
      r.noise.push_back(std::move(*n));
    }
  }
  if (auto st = examples::write_report_html(a.output, "--output", r); !st) return fail(st.error());
  (a.output == "-" ? std::cerr : std::cout)
      << "wrote the report (" << r.poses.size() << " still intervals, " << r.spheres.size()
      << " sphere plots, " << r.noise.size() << " Allan plots) to "
      << (a.output == "-" ? "standard output" : a.output) << "\n";
  return 0;
}

}  // namespace

Command add_report_command(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  CLI::App* c = app.add_subcommand(
      "report", "Calibration report page (HTML with SVG plots) of a recording and a calibration");
  add_input_options(c, a->in);
  c->add_option("--calibration", a->calibration, "Calibration file (.json or .csv)")->required();
  c->add_option("--output,-o", a->output, "The report page to write (.html; - for standard output)")
      ->required();
  c->add_option("--noise-input", a->noise_input,
                "A still recording: its Allan deviation and noise model go into the report")
      ->default_str("none");
  c->add_option("--title", a->title, "Title of the page");
  c->add_option("--input-gravity", a->input_gravity,
                "Gravity in raw units, for the 'before' bars (16384 for counts at +-2 g)")
      ->check(non_negative())
      ->default_str("the poses' mean |m - b|");
  c->add_option("--window-s", a->window_s, "Still detection window, s")->check(positive());
  c->add_option("--min-still-s", a->min_still_s, "Shortest still interval, s")->check(positive());
  c->add_option("--threshold", a->threshold, "Accel variance threshold, raw units^2")
      ->check(non_negative())
      ->default_str("0: automatic");
  return {c, [a] { return cmd_report(*a); }};
}

}  // namespace imucal::cli
