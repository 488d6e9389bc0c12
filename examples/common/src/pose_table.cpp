// The per-pose parameter table (pose_table.hpp).
#include "imucal_examples/pose_table.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <iomanip>

#include "imucal/tilt.hpp"

namespace imucal::examples {
namespace {

std::string num(double v, int precision) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

void row(std::ostream& os, const std::string& label, const Vec3& v, int precision) {
  print_xyz_row(os, label, v, precision);
}

void header(std::ostream& os, const std::string& title) { print_xyz_header(os, title); }

// Digits for values of about `scale`: 5 decimals for g, none for counts.
int precision_for(double scale) {
  if (!(scale > 0.0)) return 5;
  const int p = 5 - static_cast<int>(std::floor(std::log10(scale)));
  return std::max(0, std::min(8, p));
}

}  // namespace

Vec3 pose_axis_angles_deg(const Vec3& mean, int up_axis) {
  Vec3 a;
  for (int i = 0; i < 3; ++i) {
    auto r = i == up_axis ? axis_angle_to_vertical(mean, i) : legacy_axis_angle(mean, up_axis, i);
    a(i) = r.ok() ? *r * kDegPerRad : std::nan("");
  }
  return a;
}

Vec3 sensor_axis_angles_deg(const TriadCalibration& cal) {
  Eigen::FullPivLU<Mat3> lu(cal.S);
  if (!lu.isInvertible()) return Vec3::Constant(std::nan(""));
  const Mat3 inv = lu.inverse();
  auto angle = [&](int i, int j) {
    const Vec3 a = inv.row(i).transpose(), b = inv.row(j).transpose();
    return std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad;
  };
  return Vec3(angle(0, 1), angle(0, 2), angle(1, 2));
}

Result<PoseTableEntry> make_pose_table_entry(const std::string& label, int up_axis,
                                             const std::vector<double>& t_s,
                                             const std::vector<Vec3>& raw,
                                             const TriadCalibration& cal, double gravity,
                                             double raw_gravity) {
  if (raw.size() < 2)
    return make_error(ErrorCode::invalid_argument, "pose " + label + ": " +
                                                       std::to_string(raw.size()) +
                                                       " samples kept; the table needs at least 2");
  RunningStats r, c;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (!raw[i].allFinite())
      return make_error(ErrorCode::invalid_argument,
                        "pose " + label + ": sample " + std::to_string(i) + " is not finite");
    r.push(raw[i]);
    c.push(cal.apply(raw[i]));
  }
  PoseTableEntry e;
  e.label = label;
  e.raw = r.stats();
  e.calibrated = c.stats();
  if (up_axis < 0 || up_axis > 2) e.calibrated.mean.cwiseAbs().maxCoeff(&up_axis);
  e.up_axis = up_axis;
  e.raw_angles_deg = pose_axis_angles_deg(e.raw.mean, up_axis);
  e.calibrated_angles_deg = pose_axis_angles_deg(e.calibrated.mean, up_axis);
  e.raw_magnitude_error = (e.raw.mean - cal.b).norm() - raw_gravity;
  e.calibrated_magnitude_error = e.calibrated.mean.norm() - gravity;
  if (t_s.size() == raw.size()) {
    e.t_begin_s = t_s.front();
    e.t_end_s = t_s.back();
  }
  return e;
}

void print_pose_table(std::ostream& os, const PoseTable& t) {
  const int pr = precision_for(t.raw_gravity), pc = precision_for(t.gravity);
  for (int pass = 0; pass < 2; ++pass) {
    os << (pass == 0 ? "BEFORE calibration (raw, " + t.raw_unit + ")\n"
                     : "AFTER calibration (" + t.calibrated_unit + ", " + t.method + ")\n");
    for (const PoseTableEntry& e : t.poses) {
      const BlockStats& s = pass == 0 ? e.raw : e.calibrated;
      const int p = pass == 0 ? pr : pc;
      header(os, "pose " + e.label + "  n = " + std::to_string(s.count) + "  " +
                     num(e.t_begin_s, 2) + "-" + num(e.t_end_s, 2) + " s");
      if (pass == 0) row(os, "bias", t.calibration.b, p);
      row(os, "mean", s.mean, p);
      row(os, "min", s.min, p);
      row(os, "max", s.max, p);
      row(os, "u_A = s/sqrt(n)", s.u_a, p + 1);
      row(os, "2 u_A", s.u_a2(), p + 1);
      row(os, "3 u_A", s.u_a3(), p + 1);
      row(os, "angle between axes (deg)", pass == 0 ? e.raw_angles_deg : e.calibrated_angles_deg,
          3);
      if (pass == 0)
        os << "    |mean - bias| - g: " << num(e.raw_magnitude_error, p + 1) << " (" << t.raw_unit
           << ")\n";
      else
        os << "    |mean| - g: " << num(e.calibrated_magnitude_error, p + 1) << " ("
           << t.calibrated_unit << ")\n";
    }
    os << "\n";
  }
  os << "angles between sensor axes (deg)       x-y           x-z           y-z\n";
  row(os, "before (from S^-1)", t.sensor_axis_angles_deg, 4);
  row(os, "after", Vec3::Constant(90.0), 4);
}

void print_xyz_header(std::ostream& os, const std::string& title) {
  os << "  " << std::left << std::setw(28) << title << std::right << std::setw(14) << "x"
     << std::setw(14) << "y" << std::setw(14) << "z"
     << "\n";
}

void print_xyz_row(std::ostream& os, const std::string& label, const Vec3& v, int precision) {
  os << "    " << std::left << std::setw(26) << label << std::right;
  for (int i = 0; i < 3; ++i) os << std::setw(14) << num(v(i), precision);
  os << "\n";
}

}  // namespace imucal::examples
