// `imucal check-pose`: checks that a still sensor lies in a required pose
// (the longest still interval against --target within --tolerance-deg) and
// says how to correct it; exit status 3 when out of tolerance.
#include <Eigen/Geometry>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/imucal.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

using nlohmann::json;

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
    auto c = load_accelerometer_calibration(a.calibration);
    if (!c) return fail(c.error());
    cal = *c;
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
             {"begin", block.first},
             {"end", block.second},
             {"samples", block.second - block.first},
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
    std::cout << cli::with_envelope(out, "check-pose").dump(2) << "\n";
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

}  // namespace

Command add_check_pose_command(CLI::App& app) {
  auto a = std::make_shared<CheckPoseArgs>();
  CLI::App* c = app.add_subcommand("check-pose", "Check that a still sensor is in a required pose");
  add_input_options(c, a->in);
  c->add_option("--target", a->target, "Required up axis: +x, -x, +y, -y, +z, -z");
  c->add_option("--tolerance-deg", a->tolerance_deg, "Allowed angle, degrees")->check(positive());
  c->add_option("--calibration,-c", a->calibration, "Calibrate the accelerometer first")
      ->default_str("none: the raw accelerometer");
  c->add_option("--window-s", a->window_s, "Still detection window, s")->check(positive());
  c->add_option("--min-still-s", a->min_still_s, "Shortest still interval, s")->check(positive());
  c->add_flag("--json", a->json_out, "Machine-readable output");
  return Command{c, [a]() { return cmd_check_pose(*a); }};
}

}  // namespace imucal::cli
