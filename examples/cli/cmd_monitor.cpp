// `imucal monitor`: replays a recording through a PoseMonitor at the
// recording's own pace (or N times faster, or as fast as possible) and prints
// live feedback: on a terminal one status block redrawn in place (tilt gauge,
// still/moving, correction hint), otherwise one line per update, or one JSON
// object per update with --json. Ends with a summary; the exit status says
// whether the final still window is within tolerance (0), not (3), or an
// error (1).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "commands.hpp"
#include "common.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

using nlohmann::json;

struct MonitorArgs {
  InputOptions in;
  std::string target = "+z";
  std::string target_vector;
  double tolerance_deg = 2.0;
  double window_s = 1.0;
  std::string calibration;
  double input_gravity = 1.0;
  double gyro_units_per_dps = 1.0;
  double speed = 1.0;
  bool as_fast_as_possible = false;
  double every_s = 0.1;
  bool json_out = false;
};

double deg(double rad) { return rad * kDegPerRad; }

json update_json(const PoseFeedback& fb) {
  const PoseCorrection c = fb.correction();
  return json{{"t_s", fb.t_s},
              {"still", fb.still},
              {"still_for_s", fb.still_duration_s},
              {"up", to_json(fb.up())},
              {"nearest_pose", fb.valid() ? json(to_string(fb.nearest_pose())) : json(nullptr)},
              {"angle_deg", deg(fb.angle_rad())},
              {"within_tolerance", fb.within_tolerance()},
              {"correction",
               {{"axis", to_json(c.axis)},
                {"axis_words", c.axis_words},
                {"body_words", c.body_words},
                {"angle_deg", deg(c.angle_rad)}}},
              {"axis_to_vertical_deg", to_json(Vec3(fb.axis_to_vertical_rad() * kDegPerRad))},
              {"magnitude_error", fb.magnitude_error()},
              {"spikes", fb.spikes},
              {"saturated", fb.saturated}};
}

const char* state_word(const PoseFeedback& fb) {
  if (!fb.window_full) return "FILLING";
  return fb.still ? "STILL" : "MOVING";
}

std::string tolerance_word(const PoseFeedback& fb) {
  if (!fb.valid()) return "no reading";
  return fb.within_tolerance() ? "within tolerance" : "OUT of tolerance";
}

// One plain line per update.
void print_line(const PoseFeedback& fb) {
  std::printf("t %8.2f s  %-7s", fb.t_s, state_word(fb));
  if (fb.still)
    std::printf(" %6.1f s", fb.still_duration_s);
  else
    std::printf("         ");
  std::printf("  angle %7.2f deg  %s  %s", deg(fb.angle_rad()), tolerance_word(fb).c_str(),
              describe(fb.correction()).c_str());
  if (fb.abnormal()) std::printf("  [spikes %zu, saturated %zu]", fb.spikes, fb.saturated);
  std::printf("\n");
}

// The status block redrawn in place on a terminal.
constexpr int kBlockLines = 4;
void draw_block(const PoseFeedback& fb, double tolerance_deg, bool first) {
  if (!first) std::printf("\x1b[%dA", kBlockLines);  // cursor up to the block's first line
  const double a = deg(fb.angle_rad());
  std::printf("\x1b[2K\rt %.2f s   %s", fb.t_s, state_word(fb));
  if (fb.still) std::printf(" for %.1f s", fb.still_duration_s);
  std::printf("\n\x1b[2K\rtilt %s %6.2f deg (tolerance %.2f deg) %s\n",
              tilt_gauge(a, tolerance_deg).c_str(), a, tolerance_deg, tolerance_word(fb).c_str());
  const Vec3 up = fb.up();
  std::printf(
      "\x1b[2K\rup (%.3f, %.3f, %.3f)  nearest %s  |a| - expected %+.4f  spikes %zu  "
      "saturated %zu\n",
      up.x(), up.y(), up.z(), fb.valid() ? to_string(fb.nearest_pose()) : "-", fb.magnitude_error(),
      fb.spikes, fb.saturated);
  std::printf("\x1b[2K\rcorrection: %s\n", describe(fb.correction()).c_str());
}

int run_monitor(const MonitorArgs& a) {
  Vec3 target;
  if (!a.target_vector.empty()) {
    auto v = parse_vec3(a.target_vector, "--target-vector");
    if (!v) return fail(v.error());
    if (!(v->allFinite() && v->norm() > 0.0))
      return fail(make_error(ErrorCode::invalid_argument,
                             "--target-vector: '" + a.target_vector + "' is the zero vector"));
    target = *v;
  } else {
    auto v = parse_axis_target(a.target);
    if (!v) return fail(v.error());
    target = *v;
  }
  auto rec = load_input(a.in);
  if (!rec) return fail(rec.error());
  if (rec->size() == 0)
    return fail(make_error(ErrorCode::invalid_argument, "'" + a.in.input + "' has no samples"));

  PoseMonitorOptions o;
  o.window_s = a.window_s;
  o.required_up = target;
  o.tolerance_rad = a.tolerance_deg * kRadPerDeg;
  double units_per_g = a.input_gravity;
  if (!a.calibration.empty()) {
    auto c = load_accelerometer_calibration(a.calibration);
    if (!c) return fail(c.error());
    o.accel_calibration = c->cal;
    units_per_g = c->gravity;
  }
  o.set_units(units_per_g, a.gyro_units_per_dps);
  // Size the ring for the recording's rate (twice its mean rate, at least 1 kHz).
  const double span_s = rec->t_s.back() - rec->t_s.front();
  if (rec->size() > 1 && span_s > 0.0)
    o.max_sample_rate_hz = std::max(1000.0, 2.0 * static_cast<double>(rec->size() - 1) / span_s);
  auto created = PoseMonitor::create(o);
  if (!created) return fail(created.error());
  PoseMonitor& m = *created;

  const bool tty = !a.json_out && isatty(STDOUT_FILENO) == 1;
  const auto wall0 = std::chrono::steady_clock::now();
  const double t0 = rec->t_s.front();
  const double step_tol = 1e-9;
  bool first_draw = true, printed_any = false;
  double last_print_t = -1e300;
  bool last_still = false, last_within = false;
  double still_s = 0.0, within_s = 0.0;
  std::optional<PoseFeedback> final_still;  // the last still window
  std::size_t accepted = 0;

  // Replay pauses at most this long, whatever the gap in the timestamps (a
  // logger restarted, a clock that jumped): the skipped time is taken off.
  constexpr double kMaxPauseS = 1.0;
  double skipped_s = 0.0;
  bool warned_gap = false;
  for (std::size_t i = 0; i < rec->size(); ++i) {
    if (!a.as_fast_as_possible) {
      if (i > 0) {
        const double step_s = (rec->t_s[i] - rec->t_s[i - 1]) / a.speed;
        if (step_s > kMaxPauseS) {
          skipped_s += step_s - kMaxPauseS;
          if (!warned_gap) {
            warned_gap = true;
            std::fprintf(stderr,
                         "imucal: warning: --input %s: the timestamps jump by %.6g s before sample "
                         "%zu (t = %.6g s -> %.6g s); the replay pauses %.0f s there instead "
                         "(and at any later gap)\n",
                         a.in.input.c_str(), rec->t_s[i] - rec->t_s[i - 1], i, rec->t_s[i - 1],
                         rec->t_s[i], kMaxPauseS);
          }
        }
      }
      const double due_s = (rec->t_s[i] - t0) / a.speed - skipped_s;
      const auto due = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(due_s));
      if (due > std::chrono::steady_clock::now()) std::this_thread::sleep_until(due);
    }
    const PoseFeedback& fb = m.push(rec->sample(i));
    if (fb.last_rejected) continue;
    ++accepted;
    const double dt = i + 1 < rec->size() ? rec->t_s[i + 1] - rec->t_s[i] : 0.0;
    if (fb.still && dt > 0.0) {
      still_s += dt;
      if (fb.within_tolerance()) within_s += dt;
    }
    if (fb.still) final_still = fb;
    const bool within = fb.within_tolerance();
    const bool changed = printed_any && (fb.still != last_still || within != last_within);
    const bool due = fb.t_s - last_print_t >= a.every_s - step_tol;
    if (!(changed || due || !printed_any || i + 1 == rec->size())) continue;
    last_print_t = fb.t_s;
    last_still = fb.still;
    last_within = within;
    printed_any = true;
    if (a.json_out) {
      json j = update_json(fb);
      j["event"] = changed ? "change" : "update";
      std::cout << with_envelope(j, "monitor").dump() << "\n" << std::flush;
    } else if (tty) {
      draw_block(fb, a.tolerance_deg, first_draw);
      first_draw = false;
      std::fflush(stdout);
    } else {
      print_line(fb);
      std::fflush(stdout);
    }
  }

  const PoseFeedback& last = m.feedback();
  const bool ok = final_still && final_still->within_tolerance();
  const char* verdict = !final_still ? "never still" : ok ? "within tolerance" : "out of tolerance";
  if (a.json_out) {
    json j{{"event", "summary"},
           {"input", a.in.input},
           {"samples", rec->size()},
           {"rejected_samples", last.rejected_samples},
           {"duration_s", span_s},
           {"still_s", still_s},
           {"within_tolerance_s", within_s},
           {"tolerance_deg", a.tolerance_deg},
           {"target", to_json(m.options().required_up)},
           {"verdict", verdict},
           {"within_tolerance", ok}};
    j["final_still"] = final_still ? update_json(*final_still) : json(nullptr);
    std::cout << with_envelope(j, "monitor").dump() << "\n";
  } else {
    std::printf(
        "summary: %zu samples (%zu accepted) over %.2f s; still %.2f s, within tolerance "
        "%.2f s\n",
        rec->size(), accepted, span_s, still_s, within_s);
    if (final_still) {
      std::printf(
          "final still window (t %.2f s, still for %.1f s): %.2f deg from the target "
          "(tolerance %.2f deg): %s\n",
          final_still->t_s, final_still->still_duration_s, deg(final_still->angle_rad()),
          a.tolerance_deg, ok ? "OK" : "OUT OF TOLERANCE");
      std::printf("correction: %s\n", describe(final_still->correction()).c_str());
    } else {
      std::printf("the sensor was never still (window %.2f s): no verdict, hold it still\n",
                  a.window_s);
    }
  }
  return ok ? 0 : kExitOutOfTolerance;
}

}  // namespace

Command add_monitor_command(CLI::App& app) {
  auto a = std::make_shared<MonitorArgs>();
  CLI::App* c = app.add_subcommand(
      "monitor", "Replay a recording with live pose feedback (tilt, still/moving, correction)");
  add_input_options(c, a->in);
  auto* t = c->add_option("--target", a->target, "Required up axis: +x, -x, +y, -y, +z, -z");
  c->add_option("--target-vector", a->target_vector,
                "Required up direction x,y,z in the sensor frame (instead of --target)")
      ->excludes(t)
      ->default_str("none: --target");
  c->add_option("--tolerance-deg", a->tolerance_deg, "Allowed angle to the target, degrees")
      ->check(in_range(0.0, 180.0));
  c->add_option("--window-s", a->window_s, "Sliding window, s")->check(positive());
  c->add_option("--calibration,-c", a->calibration,
                "Calibration file; its accelerometer block is applied to every sample")
      ->default_str("none: the raw accelerometer");
  c->add_option("--input-gravity", a->input_gravity,
                "Gravity in raw accelerometer units (16384 for counts at +-2 g); scales the still "
                "thresholds (ignored with --calibration)")
      ->check(positive());
  c->add_option("--gyro-units-per-dps", a->gyro_units_per_dps,
                "Raw gyroscope units per deg/s (131 for counts at +-250 dps)")
      ->check(positive());
  auto* sp = c->add_option("--speed", a->speed,
                           "Replay at N times real time, using the recording's timestamps")
                 ->check(positive());
  c->add_flag("--as-fast-as-possible", a->as_fast_as_possible, "Replay without waiting")
      ->excludes(sp);
  c->add_option("--every-s", a->every_s,
                "Recording time between feedback updates, s (also on every change still/moving "
                "and in/out of tolerance)")
      ->check(non_negative());
  c->add_flag("--json", a->json_out, "One JSON object per update, then a summary object");
  return Command{c, [a]() { return run_monitor(*a); }};
}

}  // namespace imucal::cli
