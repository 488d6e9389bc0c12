#include "report.hpp"

#include "imucal_examples/pose_table.hpp"

#include <cstdio>
#include <iomanip>

namespace imucal::cli {

using nlohmann::json;

json with_envelope(json j, const std::string& command) {
  j["command"] = command;
  j["version"] = version_string();
  return j;
}

json json_error(const std::string& command, const std::string& code, const std::string& message) {
  return with_envelope(json{{"error", {{"code", code}, {"message", message}}}}, command);
}

json to_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

json to_json(const Mat3& m) {
  json rows = json::array();
  for (int i = 0; i < 3; ++i) rows.push_back(json::array({m(i, 0), m(i, 1), m(i, 2)}));
  return rows;
}

json to_json(const BlockStats& s) {
  return json{{"count", s.count},          {"mean", to_json(s.mean)},  {"min", to_json(s.min)},
              {"max", to_json(s.max)},     {"std", to_json(s.std)},    {"u_a", to_json(s.u_a)},
              {"u_a2", to_json(s.u_a2())}, {"u_a3", to_json(s.u_a3())}};
}

json to_json(const TimingReport& t) {
  json gaps = json::array();
  for (const auto& g : t.gaps)
    gaps.push_back({{"index", g.index},
                    {"t_before_s", g.t_before_s},
                    {"t_after_s", g.t_after_s},
                    {"duration_s", g.duration_s},
                    {"missing", g.missing}});
  return json{{"sample_rate_hz", t.sample_rate_hz},
              {"nominal_dt_s", t.nominal_dt_s},
              {"median_dt_s", t.median_dt_s},
              {"mean_dt_s", t.mean_dt_s},
              {"bursty", t.bursty},
              {"max_clock_deviation_s", t.max_clock_deviation_s},
              {"min_dt_s", t.min_dt_s},
              {"max_dt_s", t.max_dt_s},
              {"duration_s", t.duration_s},
              {"gaps", gaps}};
}

json to_json(const StillDetection& d) {
  json iv = json::array();
  for (const auto& i : d.intervals) {
    json j{{"begin", i.begin},
           {"end", i.end},
           {"t_begin_s", i.t_begin_s},
           {"t_end_s", i.t_end_s},
           {"accel_mean", to_json(i.accel_mean)},
           {"accel_std", to_json(i.accel_std)},
           {"pose", nearest_pose_name(i.accel_mean)}};
    if (i.gyro_mean) j["gyro_mean"] = to_json(*i.gyro_mean);
    iv.push_back(j);
  }
  json rej = json::array();
  for (const auto& r : d.rejected)
    rej.push_back({{"begin", r.begin}, {"end", r.end}, {"reason", r.reason}});
  return json{{"sample_rate_hz", d.sample_rate_hz},
              {"window_samples", d.window_samples},
              {"accel_threshold", d.accel_threshold},
              {"gyro_threshold", d.gyro_threshold},
              {"threshold_source", d.threshold_source},
              {"intervals", iv},
              {"rejected", rej}};
}

json to_json(const TableProcedureResult& r, double gravity) {
  const auto& g = r.result;
  json poses = json::array();
  for (int j = 0; j < 3; ++j) {
    poses.push_back({{"pose", gram_schmidt_pose_name(j)},
                     {"begin", r.segments[j].first},
                     {"end", r.segments[j].second},
                     {"raw", to_json(r.raw_stats[j])},
                     {"calibrated", to_json(r.calibrated_stats[j])},
                     {"bias_free_magnitude_before", g.M.col(j).norm()},
                     {"magnitude_error_after", r.calibrated_stats[j].mean.norm() - gravity},
                     {"pose_error_before_deg", g.pose_error_before_rad(j) * kDegPerRad}});
  }
  json out{{"method", "gram-schmidt"},
           {"matrix", to_json(g.calibration.S)},
           {"bias", to_json(g.calibration.b)},
           {"bias_u", to_json(r.bias.u)},
           {"bias_source", r.bias_source},
           {"gravity", gravity},
           {"L", to_json(g.L)},
           {"mounting_rotation", to_json(g.Q)},
           {"mounting_rpy_deg", to_json(Vec3(g.mounting_rpy_rad * kDegPerRad))},
           {"mounting_angle_deg", g.mounting_angle_rad * kDegPerRad},
           {"axis_angles_before_deg", to_json(Vec3(g.axis_angles_before_rad * kDegPerRad))},
           {"axis_angles_after_deg", to_json(Vec3(g.axis_angles_after_rad * kDegPerRad))},
           {"sensitivity", to_json(g.sensitivity)},
           {"matrix_u", g.has_uncertainty ? to_json(g.uncertainty.S) : json(nullptr)},
           {"poses", poses},
           {"quality",
            {{"count", r.quality.count},
             {"rms_before", r.quality.rms_before},
             {"rms_after", r.quality.rms_after},
             {"max_abs_after", r.quality.max_abs_after}}},
           {"warnings", r.warnings}};
  if (g.has_uncertainty) {
    const auto& u = g.uncertainty;
    out["uncertainty"] = {{"bias", to_json(u.bias)},
                          {"matrix", to_json(u.S)},
                          {"sensitivity_ppm", to_json(u.sensitivity_ppm)},
                          {"axis_angles_deg", to_json(Vec3(u.axis_angles_rad * kDegPerRad))},
                          {"mounting_rpy_deg", to_json(Vec3(u.mounting_rpy_rad * kDegPerRad))},
                          {"source",
                           "first-order propagation of the pose means' u_A and the "
                           "bias's u"}};
  } else {
    out["uncertainty"] = nullptr;
  }
  if (r.detection) out["still_detection"] = to_json(*r.detection);
  return out;
}

namespace {

std::string num(double v, int precision) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

using examples::print_xyz_header;
using examples::print_xyz_row;

/// Per axis: the old tool's "angle between axes" for the non-up axes
/// (arccos of the axis's normalised reading), the angle to vertical for the up axis.
Vec3 legacy_angles_deg(const Vec3& mean, int up_axis) {
  Vec3 a;
  for (int i = 0; i < 3; ++i) {
    auto r = i == up_axis ? axis_angle_to_vertical(mean, i) : legacy_axis_angle(mean, up_axis, i);
    a(i) = r.ok() ? *r * kDegPerRad : std::nan("");
  }
  return a;
}

}  // namespace

void print_timing(std::ostream& os, const Recording& rec, const TimingReport& t) {
  std::string ch;
  for (auto [has, name] : {std::pair<bool, const char*>{rec.has_accel(), "accel"},
                           {rec.has_gyro(), "gyro"},
                           {rec.has_mag(), "mag"},
                           {rec.has_temp(), "temp"}})
    if (has) ch += (ch.empty() ? "" : ", ") + std::string(name);
  print_timing(os, rec.size(), ch, t);
}

void print_timing(std::ostream& os, std::size_t samples, const std::string& channels,
                  const TimingReport& t) {
  os << "samples: " << samples << "   channels: " << channels << "\n";
  os << "sample rate: " << num(t.sample_rate_hz, 3) << " Hz"
     << (t.bursty ? " (timestamps come in bursts: rate from the mean step)" : "")
     << " (median step " << num(t.median_dt_s * 1e3, 3) << " ms, min " << num(t.min_dt_s * 1e3, 3)
     << " ms, max " << num(t.max_dt_s * 1e3, 3) << " ms)   duration: " << num(t.duration_s, 3)
     << " s\n";
  if (t.bursty) {
    os << "gaps: not detectable from bursty timestamps (they stray up to "
       << num(t.max_clock_deviation_s * 1e3, 1) << " ms from a uniform clock)\n";
  } else if (t.gaps.empty()) {
    os << "gaps: none\n";
  } else {
    std::size_t lost = 0;
    for (const auto& g : t.gaps) lost += g.missing;
    os << "gaps: " << t.gaps.size() << " (about " << lost << " samples missing)\n";
    for (std::size_t i = 0; i < t.gaps.size() && i < 10; ++i) {
      const auto& g = t.gaps[i];
      os << "  before sample " << g.index << ": " << num(g.t_before_s, 4) << " -> "
         << num(g.t_after_s, 4) << " s (" << num(g.duration_s * 1e3, 2) << " ms, ~" << g.missing
         << " missing)\n";
    }
    if (t.gaps.size() > 10) os << "  ... " << t.gaps.size() - 10 << " more\n";
  }
}

void print_stats(std::ostream& os, const std::string& title, const BlockStats& s, int p) {
  print_xyz_header(os, title + " (n = " + std::to_string(s.count) + ")");
  print_xyz_row(os, "mean", s.mean, p);
  print_xyz_row(os, "std", s.std, p);
  print_xyz_row(os, "min", s.min, p);
  print_xyz_row(os, "max", s.max, p);
  print_xyz_row(os, "u_A = s/sqrt(n)", s.u_a, p + 1);
  print_xyz_row(os, "2 u_A", s.u_a2(), p + 1);
  print_xyz_row(os, "3 u_A", s.u_a3(), p + 1);
}

void print_detection(std::ostream& os, const StillDetection& d) {
  os << "still intervals: " << d.intervals.size() << " (window " << d.window_samples
     << " samples, accel variance threshold " << d.accel_threshold;
  if (d.gyro_threshold > 0) os << ", gyro " << d.gyro_threshold;
  os << "; " << d.threshold_source << ")\n";
  for (std::size_t i = 0; i < d.intervals.size(); ++i) {
    const auto& iv = d.intervals[i];
    os << "  #" << i + 1 << "  samples " << iv.begin << "-" << iv.end << "  "
       << num(iv.t_begin_s, 2) << "-" << num(iv.t_end_s, 2) << " s  "
       << nearest_pose_name(iv.accel_mean) << "  mean (" << num(iv.accel_mean.x(), 4) << ", "
       << num(iv.accel_mean.y(), 4) << ", " << num(iv.accel_mean.z(), 4) << ")\n";
  }
  for (const auto& r : d.rejected)
    os << "  rejected samples " << r.begin << "-" << r.end << ": " << r.reason << "\n";
}

void print_matrix(std::ostream& os, const std::string& title, const Mat3& m, int p) {
  os << title << "\n";
  char buf[64];
  for (int i = 0; i < 3; ++i) {
    os << "    [";
    for (int j = 0; j < 3; ++j) {
      std::snprintf(buf, sizeof buf, "%*.*g", p + 8, p, m(i, j));
      os << buf << (j < 2 ? "," : "");
    }
    os << " ]\n";
  }
}

void print_table_procedure(std::ostream& os, const TableProcedureResult& r, double gravity) {
  const auto& g = r.result;
  const int p = 5;
  os << "bias (" << r.bias_source << "): (" << num(r.bias.bias.x(), 6) << ", "
     << num(r.bias.bias.y(), 6) << ", " << num(r.bias.bias.z(), 6) << ")";
  if (r.bias.u.norm() > 0)
    os << "  u = (" << num(r.bias.u.x(), 7) << ", " << num(r.bias.u.y(), 7) << ", "
       << num(r.bias.u.z(), 7) << ")";
  os << "\n\n";
  for (int pass = 0; pass < 2; ++pass) {
    os << (pass == 0 ? "BEFORE calibration (raw)\n" : "AFTER calibration\n");
    for (int j = 0; j < 3; ++j) {
      const BlockStats& s = pass == 0 ? r.raw_stats[j] : r.calibrated_stats[j];
      print_xyz_header(os, std::string("pose ") + gram_schmidt_pose_name(j) + "  samples " +
                               std::to_string(r.segments[j].first) + "-" +
                               std::to_string(r.segments[j].second));
      if (pass == 0) print_xyz_row(os, "bias", r.bias.bias, p);
      print_xyz_row(os, "mean", s.mean, p);
      print_xyz_row(os, "min", s.min, p);
      print_xyz_row(os, "max", s.max, p);
      print_xyz_row(os, "u_A", s.u_a, p + 1);
      print_xyz_row(os, "angle between axes (deg)", legacy_angles_deg(s.mean, j), 3);
      if (pass == 0)
        os << "    |mean - bias| - g: " << num(g.M.col(j).norm() - r.input_gravity, p + 1)
           << " (raw units)\n";
      else
        os << "    |mean| - g: " << num(s.mean.norm() - gravity, p + 1) << "\n";
    }
    os << "\n";
  }
  const auto deg = [](const Vec3& v) { return Vec3(v * kDegPerRad); };
  os << "angles between sensor axes (deg)       x-y           x-z           y-z\n";
  print_xyz_row(os, "before", deg(g.axis_angles_before_rad), 4);
  if (g.has_uncertainty) print_xyz_row(os, "u (1 sigma)", deg(g.uncertainty.axis_angles_rad), 4);
  print_xyz_row(os, "after", deg(g.axis_angles_after_rad), 4);
  print_xyz_header(os, "sensitivity (raw per g)");
  print_xyz_row(os, "|row of M| / g", g.sensitivity, 6);
  if (g.has_uncertainty) print_xyz_row(os, "u (1 sigma, ppm)", g.uncertainty.sensitivity_ppm, 1);
  os << "pose error before calibration (deg):  +X "
     << num(g.pose_error_before_rad(0) * kDegPerRad, 3) << "  +Y "
     << num(g.pose_error_before_rad(1) * kDegPerRad, 3) << "  +Z "
     << num(g.pose_error_before_rad(2) * kDegPerRad, 3) << "\n";
  os << "mounting rotation: " << num(g.mounting_angle_rad * kDegPerRad, 3) << " deg (roll "
     << num(g.mounting_rpy_rad(0) * kDegPerRad, 3) << ", pitch "
     << num(g.mounting_rpy_rad(1) * kDegPerRad, 3) << ", yaw "
     << num(g.mounting_rpy_rad(2) * kDegPerRad, 3) << ")\n";
  if (g.has_uncertainty)
    os << "  u (1 sigma, deg):  roll " << num(g.uncertainty.mounting_rpy_rad(0) * kDegPerRad, 4)
       << ", pitch " << num(g.uncertainty.mounting_rpy_rad(1) * kDegPerRad, 4) << ", yaw "
       << num(g.uncertainty.mounting_rpy_rad(2) * kDegPerRad, 4) << "\n";
  print_matrix(os, "calibration matrix S (calibrated = S (raw - b)):", g.calibration.S, 7);
  if (g.has_uncertainty) {
    print_matrix(os, "u(S) (1 sigma):", g.uncertainty.S, 3);
    os << "bias u (1 sigma): (" << num(g.uncertainty.bias.x(), 7) << ", "
       << num(g.uncertainty.bias.y(), 7) << ", " << num(g.uncertainty.bias.z(), 7) << ")\n";
  }
  char line[256];
  std::snprintf(line, sizeof line,
                "residual |a| - target over %zu pose means: RMS before %.6g (raw units), after "
                "%.6g (target %.6g), max |residual| after %.6g (zero up to rounding: the method "
                "maps its 3 poses onto g exactly)\n",
                r.quality.count, r.quality.rms_before, r.quality.rms_after, gravity,
                r.quality.max_abs_after);
  os << line;
  for (const auto& w : r.warnings) os << "warning: " << w << "\n";
}

}  // namespace imucal::cli
