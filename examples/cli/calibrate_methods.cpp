#include "calibrate_methods.hpp"

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "report.hpp"

namespace imucal::cli {

using nlohmann::json;

namespace {

json quality_json(const CalibrationQuality& q) {
  return json{{"count", q.count},
              {"rms_before", q.rms_before},
              {"rms_after", q.rms_after},
              {"max_abs_after", q.max_abs_after}};
}

void print_quality(const CalibrationQuality& q, double target) {
  std::printf(
      "residual |a| - target over %zu readings: RMS before %.6g (raw units), after %.6g "
      "(target %.6g), max |residual| after %.6g\n",
      q.count, q.rms_before, q.rms_after, target, q.max_abs_after);
}

void print_vec(const char* label, const Vec3& v, const char* fmt = "%14.7g") {
  std::printf("  %-28s", label);
  for (int i = 0; i < 3; ++i) std::printf(fmt, v(i));
  std::printf("\n");
}

void print_warnings(const std::vector<std::string>& w) {
  for (const auto& s : w) std::printf("warning: %s\n", s.c_str());
}

}  // namespace

double sample_time(const Recording& rec, std::size_t i) {
  if (rec.t_s.empty()) return 0.0;
  return rec.t_s[std::min(i, rec.t_s.size() - 1)];
}

namespace {

// A pose of the report page: its samples, times and raw statistics.
void add_page_pose(examples::ReportInput& page, const Recording& rec, const std::string& label,
                   const SampleRange& seg, const std::optional<BlockStats>& raw) {
  examples::ReportPose p;
  p.label = label;
  p.samples = seg;
  p.t_begin_s = sample_time(rec, seg.first);
  p.t_end_s = sample_time(rec, seg.second > 0 ? seg.second - 1 : 0);
  p.raw = raw;
  page.poses.push_back(p);
  page.spans.push_back({p.t_begin_s, p.t_end_s, label, examples::ReportSpanKind::pose});
}

void add_page_quality(examples::ReportInput& page, const CalibrationQuality& q, double target) {
  char b[256];
  std::snprintf(b, sizeof b,
                "residual |a| - target over %zu readings: RMS before %.6g (raw units), after %.6g "
                "(target %.6g), max |residual| after %.6g",
                q.count, q.rms_before, q.rms_after, target, q.max_abs_after);
  page.notes.emplace_back(b);
}

void append(std::vector<examples::ReportParameter>& to,
            const std::vector<examples::ReportParameter>& more) {
  to.insert(to.end(), more.begin(), more.end());
}

}  // namespace

Error with_input_gravity_option(const Error& e) {
  const std::string words = "the gravity in the input's units";
  std::string m = e.message;
  for (std::size_t at = m.find(words); at != std::string::npos; at = m.find(words, at)) {
    at += words.size();
    m.insert(at, " (--input-gravity)");
  }
  return make_error(e.code, m);
}

Result<MethodOutcome> run_six_position(const Recording& rec, const MethodArgs& a) {
  SixPositionProcedureOptions o;
  o.method.gravity = a.gravity;
  if (a.input_gravity > 0.0) o.method.input_gravity = a.input_gravity;  // 0: unset
  o.still = a.still;
  auto r = run_six_position_procedure(rec, o);
  if (!r) return with_input_gravity_option(r.error());
  const SixPositionResult& s = r->result;
  MethodOutcome out;
  out.calibration = s.calibration;
  out.magnitude = a.gravity;
  json poses = json::array();
  for (std::size_t j = 0; j < kSixPositionPoses; ++j)
    poses.push_back({{"pose", six_position_pose_name(j)},
                     {"begin", r->segments[j].first},
                     {"end", r->segments[j].second},
                     {"raw", to_json(r->raw_stats[j])},
                     {"calibrated_mean", to_json(r->calibrated_stats[j].mean)},
                     {"pose_error_before_deg", s.pose_error_before_rad[j] * kDegPerRad}});
  std::vector<std::string> warnings = r->warnings;
  warnings.insert(warnings.end(), s.warnings.begin(), s.warnings.end());
  out.report = {{"method", "six-position"},
                {"matrix", to_json(s.calibration.S)},
                {"bias", to_json(s.calibration.b)},
                {"gravity", a.gravity},
                {"ferraris", {{"K", to_json(Vec3(s.ferraris.k))}, {"R", to_json(s.ferraris.R)}}},
                {"bias_u", s.has_uncertainty ? to_json(s.uncertainty.bias) : json(nullptr)},
                {"matrix_u", s.has_uncertainty ? to_json(s.uncertainty.S) : json(nullptr)},
                {"least_squares",
                 {{"forward_matrix", to_json(r->least_squares.fit.S_f)},
                  {"bias", to_json(r->least_squares.fit.b)},
                  {"matrix", to_json(r->least_squares.fit.calibration.S)},
                  {"quality", quality_json(r->least_squares.quality)}}},
                {"midpoint_spread", s.midpoint_spread},
                {"poses", poses},
                {"quality", quality_json(s.quality)},
                {"warnings", warnings}};
  if (r->detection) out.report["still_detection"] = to_json(*r->detection);
  {
    std::vector<SampleRange> used;
    for (std::size_t j = 0; j < kSixPositionPoses; ++j) {
      add_page_pose(out.page, rec, six_position_pose_name(j), r->segments[j], r->raw_stats[j]);
      used.push_back(r->segments[j]);
    }
    if (r->detection) examples::add_still_detection(out.page, *r->detection, rec, used);
    out.page.parameters = examples::six_position_parameters(s);
    out.page.warnings = warnings;
    add_page_quality(out.page, s.quality, a.gravity);
  }
  if (!a.json) {
    if (r->detection) print_detection(std::cout, *r->detection);
    std::printf("\nsix-position (closed form, bias = (m+ + m-)/2, S from (m+ - m-)/2g)\n");
    for (std::size_t j = 0; j < kSixPositionPoses; ++j) {
      const Vec3& m = r->raw_stats[j].mean;
      const Vec3& c = r->calibrated_stats[j].mean;
      std::printf(
          "  %-6s samples %6zu-%-6zu raw (%.6g, %.6g, %.6g)  calibrated (%.5f, %.5f, %.5f)\n",
          six_position_pose_name(j), r->segments[j].first, r->segments[j].second, m.x(), m.y(),
          m.z(), c.x(), c.y(), c.z());
    }
    print_vec("bias", s.calibration.b);
    if (s.has_uncertainty) print_vec("bias u (1 sigma)", s.uncertainty.bias);
    print_vec("Ferraris K (sensitivity)", s.ferraris.k);
    print_matrix(std::cout, "  S (calibrated = S (raw - b)):", s.calibration.S, 8);
    if (s.has_uncertainty) print_matrix(std::cout, "  u(S) (1 sigma):", s.uncertainty.S, 3);
    print_quality(s.quality, a.gravity);
    std::printf(
        "least squares on the six means: bias (%.7g, %.7g, %.7g), residual RMS after %.6g\n",
        r->least_squares.fit.b.x(), r->least_squares.fit.b.y(), r->least_squares.fit.b.z(),
        r->least_squares.quality.rms_after);
    print_warnings(warnings);
  }
  return out;
}

namespace {

// The outcome and report of a multi-position fit; the gyroscope is
// calibrated too when `gyro_rec` (the one recording of the fit) has one.
Result<MethodOutcome> multi_position_outcome(const Result<MultiPositionRecordingResult>& r,
                                             const Recording& rec, const MethodArgs& a);

}  // namespace

Result<MethodOutcome> run_multi_position(const Recording& rec, const MethodArgs& a) {
  MultiPositionOptions o;
  o.gravity = a.gravity;
  if (a.input_gravity > 0.0) o.input_gravity = a.input_gravity;  // 0: unset
  auto r = calibrate_multi_position(rec, o, a.still);
  if (!r) return r.error();
  return multi_position_outcome(r, rec, a);
}

Result<MethodOutcome> run_multi_position_files(const std::vector<Recording>& recs,
                                               const std::vector<std::string>& names,
                                               const MethodArgs& a) {
  MultiPositionOptions o;
  o.gravity = a.gravity;
  if (a.input_gravity > 0.0) o.input_gravity = a.input_gravity;  // 0: unset
  // The still intervals of every file, each detected in its own file.
  MultiPositionRecordingResult all;
  std::vector<BlockStats> poses;
  json files = json::array();
  std::string counts;
  for (std::size_t k = 0; k < recs.size(); ++k) {
    auto det = detect_still(recs[k], a.still);
    if (!det)
      return make_error(det.error().code,
                        "--input " + names[k] + ": still detection: " + det.error().message);
    for (const StillInterval& iv : det->intervals) {
      BlockStats p;
      p.count = iv.end - iv.begin;
      p.mean = iv.accel_mean;
      p.std = iv.accel_std;
      p.u_a = p.std / std::sqrt(static_cast<double>(p.count));
      p.min = p.max = p.mean;  // not used by the fit
      poses.push_back(p);
    }
    files.push_back({{"input", names[k]},
                     {"samples", recs[k].size()},
                     {"still_intervals", det->intervals.size()},
                     {"rejected", det->rejected.size()}});
    counts += (k ? ", " : "") + names[k] + ": " + std::to_string(det->intervals.size());
    if (k == 0) {
      all.detection = *det;
    } else {
      all.detection.intervals.insert(all.detection.intervals.end(), det->intervals.begin(),
                                     det->intervals.end());
      all.detection.rejected.insert(all.detection.rejected.end(), det->rejected.begin(),
                                    det->rejected.end());
    }
  }
  all.detection.threshold_source =
      "each file its own (" + all.detection.threshold_source + ", ...)";
  if (poses.size() < kMultiPositionMinPoses)
    return make_error(ErrorCode::degenerate,
                      "found " + std::to_string(poses.size()) + " still intervals in the " +
                          std::to_string(recs.size()) + " inputs (" + counts + "), need at least " +
                          std::to_string(kMultiPositionMinPoses) + " in distinct orientations");
  auto f = calibrate_multi_position(poses, o);
  if (!f)
    return make_error(f.error().code,
                      f.error().message + " (still intervals per --input: " + counts + ")");
  all.fit = std::move(*f);
  if (!a.json) {
    std::printf("%zu recordings fitted together; still intervals per input: %s\n", recs.size(),
                counts.c_str());
    if (recs.front().has_gyro())
      std::printf(
          "note: the gyroscope is not calibrated from several recordings (the rotations "
          "between poses of different files are unknown); give one --input for it\n");
  }
  Result<MultiPositionRecordingResult> r(std::move(all));
  Recording no_gyro;  // the gyroscope part needs one recording
  auto out = multi_position_outcome(r, no_gyro, a);
  if (!out) return out;
  out->report["inputs"] = files;
  if (recs.front().has_gyro())
    out->report["gyroscope"] = {
        {"error",
         "not calibrated from several recordings (the rotations between poses of "
         "different files are unknown); give one --input for it"}};
  return out;
}

namespace {

Result<MethodOutcome> multi_position_outcome(const Result<MultiPositionRecordingResult>& r,
                                             const Recording& rec, const MethodArgs& a) {
  const MultiPositionResult& f = r->fit;
  MethodOutcome out;
  out.calibration = f.calibration;
  out.magnitude = a.gravity;
  out.output_unit = accel_unit_of_gravity(a.gravity);
  const auto& u = f.uncertainty;
  // The gyroscope too, in the accelerometer's frame, when the recording has one.
  std::optional<GyroMultiPositionResult> gyro;
  std::string gyro_error;
  if (rec.has_gyro()) {
    GyroMultiPositionOptions go;
    go.output_per_rad_s = a.gyro_unit == "deg/s" ? kDegPerRad : 1.0;
    go.accel_covariance = f.uncertainty.covariance;
    auto g = calibrate_gyro_multi_position(rec, f.calibration, r->detection.intervals, go);
    if (g) {
      gyro = std::move(*g);
      CalibrationBlock gb(gyro->calibration, 1.0, "multi-position");
      gb.output_unit = a.gyro_unit;
      gb.g_sensitivity = gyro->g_sensitivity;
      out.gyro = gb;
    } else {
      gyro_error = g.error().message;
    }
  }
  out.report = {{"method", "multi-position"},
                {"matrix", to_json(f.calibration.S)},
                {"bias", to_json(f.calibration.b)},
                {"gravity", a.gravity},
                {"imu_tk", {{"T", to_json(f.imu_tk.T)}, {"K", to_json(Vec3(f.imu_tk.k))}}},
                {"nonorthogonality_deg", to_json(f.nonorthogonality_deg)},
                {"bias_u", to_json(u.bias_sigma)},
                {"uncertainty",
                 {{"bias", to_json(u.bias_sigma)},
                  {"scale_ppm", to_json(u.scale_sigma_ppm)},
                  {"nonorthogonality_deg", to_json(u.nonorthogonality_sigma_deg)},
                  {"source", f.covariance_source}}},
                {"poses", f.pose_count},
                {"distinct_directions", f.distinct_directions},
                {"coverage", f.coverage},
                {"octants_covered", f.octants_covered},
                {"iterations", f.iterations},
                {"final_cost", f.final_cost},
                {"solver_status", f.solver_status},
                {"initialisation", f.initialisation},
                {"reduced_chi2", f.reduced_chi2},
                {"quality", quality_json(f.quality)},
                {"warnings", f.warnings},
                {"still_detection", to_json(r->detection)}};
  if (gyro) {
    const GyroMultiPositionResult& g = *gyro;
    json transitions = json::array();
    for (const GyroTransition& t : g.transitions)
      transitions.push_back({{"begin", t.begin},
                             {"end", t.end},
                             {"duration_s", t.duration_s},
                             {"gravity_angle_deg", t.gravity_angle_deg},
                             {"rotation_deg", t.rotation_deg},
                             {"residual_deg", t.residual_deg},
                             {"used", t.used},
                             {"note", t.note}});
    out.report["gyroscope"] = {
        {"matrix", to_json(g.calibration.S)},
        {"bias", to_json(g.calibration.b)},
        {"unit", a.gyro_unit},
        {"bias_refined", g.bias_refined},
        {"g_sensitivity", g.g_sensitivity ? to_json(*g.g_sensitivity) : json(nullptr)},
        {"g_sensitivity_u", g.g_sensitivity ? to_json(g.g_sensitivity_sigma) : json(nullptr)},
        {"matrix_u", to_json(g.uncertainty.S_sigma)},
        {"bias_u", to_json(g.uncertainty.bias_sigma)},
        {"uncertainty",
         {{"bias", to_json(g.uncertainty.bias_sigma)},
          {"matrix", to_json(g.uncertainty.S_sigma)},
          {"scale_ppm", to_json(g.uncertainty.scale_sigma_ppm)},
          {"axis_deg", to_json(g.uncertainty.axis_sigma_deg)}}},
        {"rms_residual_deg", g.rms_residual_deg},
        {"transitions_used", g.transitions_used},
        {"transitions", transitions},
        {"solver_status", g.solver_status},
        {"warnings", g.warnings}};
  } else if (rec.has_gyro()) {
    out.report["gyroscope"] = {{"error", gyro_error}};
  }
  {
    std::vector<Vec3> means;
    std::vector<SampleRange> used;
    for (std::size_t i = 0; i < r->detection.intervals.size(); ++i) {
      const StillInterval& iv = r->detection.intervals[i];
      // the statistics come from the samples
      add_page_pose(out.page, rec, "pose " + std::to_string(i + 1), {iv.begin, iv.end},
                    std::nullopt);
      means.push_back(iv.accel_mean);
      used.emplace_back(iv.begin, iv.end);
    }
    examples::add_still_detection(out.page, r->detection, rec, used);
    out.page.parameters = examples::multi_position_parameters(f);
    out.page.spheres.push_back(examples::multi_position_sphere(f, means));
    out.page.warnings = f.warnings;
    add_page_quality(out.page, f.quality, a.gravity);
    if (gyro) {
      append(out.page.parameters, examples::gyro_multi_position_parameters(*gyro));
      for (const GyroTransition& t : gyro->transitions)
        if (t.used)
          out.page.spans.push_back({sample_time(rec, t.begin), sample_time(rec, t.end), "",
                                    examples::ReportSpanKind::turn});
      out.page.warnings.insert(out.page.warnings.end(), gyro->warnings.begin(),
                               gyro->warnings.end());
    } else if (rec.has_gyro()) {
      out.page.warnings.push_back("the gyroscope was not calibrated: " + gyro_error);
    }
  }
  if (!a.json) {
    print_detection(std::cout, r->detection);
    std::printf(
        "\nmulti-position (Levenberg-Marquardt on sum (|S (a - b)| - g)^2, S = T K upper "
        "triangular)\n");
    std::printf(
        "  %zu poses, %zu distinct directions, coverage %.2f, %d of 8 octants; %d iterations, "
        "cost %.4g -> %.4g (%s)\n",
        f.pose_count, f.distinct_directions, f.coverage, f.octants_covered, f.iterations,
        f.initial_cost, f.final_cost, f.solver_status.c_str());
    print_vec("bias", f.calibration.b);
    print_vec("bias sigma", u.bias_sigma);
    print_vec("scale K", f.imu_tk.k);
    print_vec("scale sigma (ppm)", u.scale_sigma_ppm, "%14.1f");
    print_vec("non-orthogonality (deg)", f.nonorthogonality_deg, "%14.4f");
    print_vec("non-orthogonality sigma", u.nonorthogonality_sigma_deg, "%14.4f");
    print_matrix(std::cout, "  S (calibrated = S (raw - b)):", f.calibration.S, 8);
    print_quality(f.quality, a.gravity);
    print_warnings(f.warnings);
    if (gyro) {
      const GyroMultiPositionResult& g = *gyro;
      std::printf(
          "\ngyroscope (%s, in the accelerometer's frame; %zu of %zu rotations used, "
          "residual RMS %.3f deg, %s)\n",
          a.gyro_unit.c_str(), g.transitions_used, g.transitions.size(), g.rms_residual_deg,
          g.solver_status.c_str());
      print_vec("bias", g.calibration.b);
      print_vec("bias sigma", g.uncertainty.bias_sigma);
      print_vec("scale sigma (ppm)", g.uncertainty.scale_sigma_ppm, "%14.1f");
      print_vec("axis sigma (deg)", g.uncertainty.axis_sigma_deg, "%14.4f");
      if (g.g_sensitivity) {
        print_matrix(std::cout, "  S (omega = S (raw - b - K_ga a)):", g.calibration.S, 8);
        print_matrix(std::cout, "  K_ga (raw per calibrated accelerometer unit):", *g.g_sensitivity,
                     5);
      } else {
        print_matrix(std::cout, "  S (omega = S (raw - b)):", g.calibration.S, 8);
      }
      print_warnings(g.warnings);
    } else if (rec.has_gyro()) {
      std::printf(
          "\nwarning: the gyroscope was not calibrated: %s; only the accelerometer block "
          "is written\n",
          gyro_error.c_str());
    }
  }
  return out;
}

}  // namespace

Result<MethodOutcome> run_ellipsoid(const Recording& rec, const MethodArgs& a) {
  const bool mag = a.channel == "mag";
  if (mag && !rec.has_mag())
    return make_error(ErrorCode::invalid_argument,
                      "--channel mag: the recording has no magnetometer columns (mx, my, mz)");
  const std::vector<Vec3>& points = mag ? rec.mag : rec.accel;
  EllipsoidFitOptions o;
  o.reject_sigma = a.reject_sigma;
  if (a.target.empty()) {
    if (!mag) o.target = a.gravity;  // accelerometer: calibrated output in gravity units
  } else if (a.target != "mean") {
    try {
      std::size_t used = 0;
      const double t = std::stod(a.target, &used);
      if (used != a.target.size() || !(t > 0)) throw std::invalid_argument(a.target);
      o.target = t;
    } catch (const std::exception&) {
      return make_error(ErrorCode::invalid_argument,
                        "--target: '" + a.target + "' is neither a positive number nor 'mean'");
    }
  }
  auto f = fit_ellipsoid(points, o);
  if (!f) return f.error();
  json unc = nullptr;
  if (f->has_uncertainty) {
    const EllipsoidUncertainty& u = f->uncertainty;
    unc = {{"bias", to_json(u.center_sigma)},
           {"bias_calibrated", to_json(u.center_sigma_calibrated)},
           {"matrix", to_json(u.a_inv_sigma)},
           {"scale_ppm", to_json(u.scale_sigma_ppm)},
           {"residual_std", u.residual_sigma},
           {"dof", u.dof},
           {"source", "residuals (s = " + std::to_string(u.residual_sigma) +
                          ", N - 9 = " + std::to_string(u.dof) + " dof)"}};
  }
  MethodOutcome out;
  out.calibration = f->calibration;
  out.magnitude = f->target;
  out.block = mag ? "magnetometer" : "accelerometer";
  out.report = {{"method", "ellipsoid"},
                {"channel", a.channel},
                {"matrix", to_json(f->calibration.S)},
                {"bias", to_json(f->calibration.b)},
                {"magnitude", f->target},
                {"mean_magnitude", f->mean_magnitude},
                {"points", points.size()},
                {"used", f->used},
                {"rejected", f->rejected},
                {"radii", to_json(f->radii)},
                {"bias_u", unc.is_null() ? json(nullptr) : unc["bias"]},
                {"matrix_u", unc.is_null() ? json(nullptr) : unc["matrix"]},
                {"uncertainty", unc},
                {"coverage",
                 {{"cell_fraction", f->coverage.cell_fraction},
                  {"scatter_ratio", f->coverage.scatter_ratio}}},
                {"quality", quality_json(f->quality)},
                {"warnings", f->warnings}};
  {
    examples::ReportSphere sphere;
    sphere.title = std::string(mag ? "magnetometer" : "accelerometer") + " points (calibrated)";
    for (const Vec3& p : points) sphere.directions.push_back(f->calibration.apply(p));
    sphere.coverage = f->coverage.cell_fraction;
    char b[160];
    std::snprintf(b, sizeof b, "coverage %zu of %zu cells (%.0f %%), scatter ratio %.2f",
                  f->coverage.cells_hit, f->coverage.cells_total, 100.0 * f->coverage.cell_fraction,
                  f->coverage.scatter_ratio);
    sphere.coverage_text = b;
    out.page.spheres.push_back(std::move(sphere));
    out.page.parameters = examples::ellipsoid_parameters(*f, out.block);
    out.page.warnings = f->warnings;
    add_page_quality(out.page, f->quality, f->target);
    out.page.notes.push_back(std::to_string(points.size()) + " points, " + std::to_string(f->used) +
                             " used, " + std::to_string(f->rejected.size()) + " rejected");
  }
  if (!mag) out.report["gravity"] = f->target;
  if (!a.json) {
    std::printf(
        "ellipsoid fit (Li & Griffiths 2004) of %zu %s points: %zu used, %zu rejected "
        "(|h| beyond %.3g sigma)\n",
        points.size(), mag ? "magnetometer" : "accelerometer", f->used, f->rejected.size(),
        a.reject_sigma);
    print_vec("centre b", f->calibration.b);
    if (f->has_uncertainty) {
      print_vec("centre sigma", f->uncertainty.center_sigma);
      print_vec("centre sigma (calibrated)", f->uncertainty.center_sigma_calibrated);
    }
    print_vec("radii", f->radii);
    print_matrix(std::cout, "  A^-1 (calibrated = A^-1 (h - b)):", f->calibration.S, 8);
    if (f->has_uncertainty) {
      print_matrix(std::cout, "  u(A^-1) (1 sigma):", f->uncertainty.a_inv_sigma, 3);
      print_vec("scale sigma (ppm)", f->uncertainty.scale_sigma_ppm, "%14.1f");
      std::printf("  uncertainties from the residuals: s = %.6g (calibrated units), %zu dof\n",
                  f->uncertainty.residual_sigma, f->uncertainty.dof);
    }
    std::printf("  target magnitude %.6g (mean |h| %.6g); sphere coverage %.0f %% of cells\n",
                f->target, f->mean_magnitude, 100.0 * f->coverage.cell_fraction);
    print_quality(f->quality, f->target);
    print_warnings(f->warnings);
  }
  return out;
}

std::string accel_unit_of_gravity(double gravity) {
  if (gravity == 1.0) return "g";
  if (gravity >= 9.7 && gravity <= 9.9) return "m/s^2";
  return "";
}

Result<MethodOutcome> run_ferraris(const Recording& rec, const MethodArgs& a) {
  if (!rec.has_gyro())
    return make_error(ErrorCode::invalid_argument,
                      "--method ferraris: --input " + a.input +
                          " has no gyroscope columns (gx, gy, gz); the Ferraris turns need them");
  FerrarisOptions o;
  o.accel.gravity = a.gravity;
  if (a.input_gravity > 0.0) o.accel.input_gravity = a.input_gravity;  // 0: unset
  o.rotation_angle_rad = a.rotation_angle_deg * kRadPerDeg;
  o.gyro_output_unit = a.gyro_unit == "deg/s" ? GyroUnit::deg_per_s : GyroUnit::rad_per_s;
  o.nominal_gyro_sensitivity = a.gyro_counts_per_dps * kDegPerRad;
  o.gyro_full_scale = a.gyro_full_scale;
  o.allow_reversed_rotation = a.allow_reversed;
  o.still = a.still;
  std::vector<std::string> report_lines;
  FerrarisSections sections_used;
  bool detected = false;
  if (!a.sections.empty()) {
    auto sec = load_ferraris_sections(a.sections);
    if (!sec) return make_error(sec.error().code, "--sections: " + sec.error().message);
    sections_used = *sec;
  } else if (!a.parts_column.empty()) {
    auto sec =
        ferraris_sections_from_labels(a.label_runs, a.input, "--parts-column " + a.parts_column);
    if (!sec) return sec.error();
    sections_used = *sec;
  } else {
    auto det = detect_ferraris_sections(rec, o);
    if (!det) return det.error();
    report_lines = det->report;
    sections_used = det->sections;
    detected = true;
  }
  auto r = calibrate_ferraris(rec, sections_used, o);
  if (r) r->sections_detected = detected;
  if (!r) {
    std::string m = r.error().message;
    // Name the options behind the library's words.
    for (auto [words, option] :
         {std::pair<const char*, const char*>{"give the angle you turned with its sign",
                                              " (--rotation-angle-deg)"},
          {"turn more slowly", " (or raise --gyro-full-scale if it is not the range)"},
          {"with the nominal sensitivity", " (--gyro-sensitivity)"}}) {
      const std::size_t at = m.find(words);
      if (at != std::string::npos) m.insert(at + std::string(words).size(), option);
    }
    return with_input_gravity_option(make_error(r.error().code, m));
  }
  const FerrarisResult& f = *r;
  const SixPositionResult& s = f.accel;
  MethodOutcome out;
  out.calibration = s.calibration;
  out.magnitude = a.gravity;
  out.output_unit = accel_unit_of_gravity(a.gravity);
  CalibrationBlock gyro;
  gyro.cal = f.gyro.triad;
  gyro.method = "ferraris";
  gyro.g_sensitivity = f.gyro.g_sensitivity;
  gyro.output_unit = to_string(f.gyro_output_unit);
  out.gyro = gyro;
  json sections = json::array();
  for (std::size_t i = 0; i < kFerrarisSections; ++i)
    sections.push_back({{"section", ferraris_section_name(i)},
                        {"begin", f.sections.range[i].first},
                        {"end", f.sections.range[i].second}});
  json rotations = json::array();
  for (const FerrarisRotation& t : f.rotations)
    rotations.push_back(
        {{"axis", std::string(1, "xyz"[t.axis])},
         {"begin", t.range.first},
         {"end", t.range.second},
         {"duration_s", t.duration_s},
         {"integral_raw", to_json(t.integral_raw)},
         {"off_axis_deg", t.off_axis_deg},
         {"nominal_angle_deg", t.nominal_angle_deg ? json(*t.nominal_angle_deg) : json(nullptr)}});
  std::vector<std::string> warnings = f.warnings;
  warnings.insert(warnings.end(), s.warnings.begin(), s.warnings.end());
  out.report = {
      {"method", "ferraris"},
      {"accelerometer",
       {{"matrix", to_json(s.calibration.S)},
        {"bias", to_json(s.calibration.b)},
        {"gravity", a.gravity},
        {"ferraris", {{"K", to_json(Vec3(s.ferraris.k))}, {"R", to_json(s.ferraris.R)}}},
        {"bias_u", s.has_uncertainty ? to_json(s.uncertainty.bias) : json(nullptr)},
        {"matrix_u", s.has_uncertainty ? to_json(s.uncertainty.S) : json(nullptr)},
        {"quality", quality_json(s.quality)}}},
      {"gyroscope",
       {{"matrix", to_json(f.gyro.triad.S)},
        {"bias", to_json(f.gyro.triad.b)},
        {"g_sensitivity", to_json(f.gyro.g_sensitivity)},
        {"unit", to_string(f.gyro_output_unit)},
        {"ferraris", {{"K", to_json(Vec3(f.gyro_ferraris.k))}, {"R", to_json(f.gyro_ferraris.R)}}},
        {"bias_u", to_json(f.gyro_bias_sigma)},
        {"matrix_u", to_json(f.gyro_S_sigma)},
        {"g_sensitivity_u", to_json(f.g_sensitivity_sigma)},
        {"rotations", rotations}}},
      {"sections", sections},
      {"sections_detected", f.sections_detected},
      {"sections_report", report_lines},
      {"warnings", warnings}};
  {
    for (std::size_t i = 0; i < kFerrarisSections; ++i) {
      const SampleRange& seg = f.sections.range[i];
      if (i < kSixPositionPoses) {
        add_page_pose(out.page, rec, ferraris_section_name(i), seg, std::nullopt);
      } else {
        out.page.spans.push_back({sample_time(rec, seg.first),
                                  sample_time(rec, seg.second > 0 ? seg.second - 1 : 0),
                                  ferraris_section_name(i), examples::ReportSpanKind::turn});
      }
    }
    out.page.parameters = examples::six_position_parameters(s);
    append(out.page.parameters, examples::ferraris_gyro_parameters(f));
    out.page.warnings = warnings;
    out.page.notes = report_lines;
    add_page_quality(out.page, s.quality, a.gravity);
  }
  // The accelerometer at the top level too: every method reports its main block there.
  for (const char* k : {"matrix", "bias", "gravity", "bias_u", "matrix_u", "quality"})
    out.report[k] = out.report["accelerometer"][k];
  if (!a.json) {
    std::printf("Ferraris calibration (%s)\n",
                f.sections_detected ? "sections found in the recording"
                : !a.sections.empty()
                    ? ("sections from " + a.sections).c_str()
                    : ("sections from the " + a.parts_column + " column").c_str());
    for (const auto& line : report_lines) std::printf("  %s\n", line.c_str());
    if (report_lines.empty())
      for (std::size_t i = 0; i < kFerrarisSections; ++i)
        std::printf("  %-6s samples %zu-%zu\n", ferraris_section_name(i), f.sections.range[i].first,
                    f.sections.range[i].second - 1);
    std::printf("\naccelerometer (six still poses, closed form)\n");
    print_vec("bias", s.calibration.b);
    if (s.has_uncertainty) print_vec("bias u (1 sigma)", s.uncertainty.bias);
    print_matrix(std::cout, "  S (calibrated = S (raw - b)):", s.calibration.S, 8);
    print_quality(s.quality, a.gravity);
    std::printf("\ngyroscope (%s; omega = S (raw - b - K_ga a))\n", to_string(f.gyro_output_unit));
    print_vec("bias", f.gyro.triad.b);
    print_vec("bias u (1 sigma)", f.gyro_bias_sigma);
    print_matrix(std::cout, "  S:", f.gyro.triad.S, 8);
    print_matrix(std::cout, "  u(S) (1 sigma, noise only):", f.gyro_S_sigma, 3);
    print_matrix(std::cout, "  K_ga (raw per calibrated accelerometer unit):", f.gyro.g_sensitivity,
                 5);
    for (const FerrarisRotation& t : f.rotations) {
      std::printf("  turn about %c: samples %zu-%zu, %.2f s, %.1f deg off the axis", "xyz"[t.axis],
                  t.range.first, t.range.second - 1, t.duration_s, t.off_axis_deg);
      if (t.nominal_angle_deg)
        std::printf(", %.1f deg with the nominal sensitivity", *t.nominal_angle_deg);
      std::printf("\n");
    }
    print_warnings(warnings);
  }
  return out;
}

}  // namespace imucal::cli
