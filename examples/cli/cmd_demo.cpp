// `imucal demo`: simulates an MPU-6050 on a levelled table, calibrates it
// with the three-pose Gram-Schmidt procedure (the reference tool's method) and
// compares with the truth; then lays the same sensor on its six faces and
// calibrates it with the recommended six-position least squares, and compares
// the two methods on the sensor's noise-free readings in 26 directions.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/imucal.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

using nlohmann::json;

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
    if (auto st = check_output_is_not_input(a.recording, "--recording", {{a.output, "--output"}});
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
  A << 1.021 * lsb, 0, 0,                                        //
      std::sin(0.5 * kRadPerDeg) * 0.987 * lsb, 0.987 * lsb, 0,  //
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
  sensor.mounting =
      Eigen::AngleAxisd(0.4 * kRadPerDeg, Vec3(1, 2, 3).normalized()).toRotationMatrix();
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
  auto exact = calibrate_gram_schmidt(means, sensor.accel.b, o.method);
  if (!exact) return fail(exact.error());
  const double s_err_true_bias = rel_err(exact->calibration.S);

  // The recommended method on the same sensor: its six faces up, then the
  // six-position least squares. Both calibrations are judged on what the
  // sensor reads, without noise, in 26 directions none of the fits saw as
  // such (the faces, edges and corners of a cube): |S (raw - b)| - 1 g, a
  // frame-free figure (the two methods return S in different frames).
  SimOptions so6 = so;
  so6.seed = a.seed + 1;
  auto sim6 = simulate(sensor, six_position_poses(5.0, 3.0), so6);
  if (!sim6) return fail(sim6.error());
  SixPositionProcedureOptions po;
  po.method.gravity = 1.0;
  po.method.input_gravity = lsb;
  auto r6 = run_six_position_procedure(sim6->recording, po);
  if (!r6) return fail(r6.error());
  std::vector<Vec3> held_out;  // raw = S_true^-1 f + b for |f| = 1 g
  const Mat3 S_inv = sensor.accel.S.inverse();
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        if (x != 0 || y != 0 || z != 0)
          held_out.push_back(S_inv * Vec3(x, y, z).normalized() + sensor.accel.b);
  struct Row {
    const char* method;
    const char* role;
    const char* poses;
    const TriadCalibration* cal;
  };
  const TriadCalibration& cal6 = r6->least_squares.fit.calibration;
  const Row rows[] = {
      {"gram-schmidt", "reference", "+X +Y +Z", &r->result.calibration},
      {"six-position", "recommended", "+-X +-Y +-Z", &cal6},
  };
  json comparison = json::array();
  for (const Row& row : rows) {
    const CalibrationQuality q = compute_quality(held_out, *row.cal, 1.0, lsb);
    const Vec3 be = (row.cal->b - sensor.accel.b) / lsb * 1e3;
    comparison.push_back({{"method", row.method},
                          {"role", row.role},
                          {"poses", row.poses},
                          {"bias_error_mg", be.cwiseAbs().maxCoeff()},
                          {"residual_rms_mg", q.rms_after * 1e3},
                          {"residual_max_mg", q.max_abs_after * 1e3}});
  }
  const double before_mg =
      compute_quality(held_out, TriadCalibration{}, lsb, lsb).rms_after / lsb * 1e3;
  if (a.json_out) {
    json out = cli::to_json(*r, 1.0);
    out["true_matrix"] = cli::to_json(S_true);
    out["true_bias"] = cli::to_json(sensor.accel.b);
    out["bias_error"] = cli::to_json(b_err);
    out["matrix_max_relative_error"] = s_err;
    out["matrix_max_relative_error_true_bias"] = s_err_true_bias;
    out["input"] = a.recording.empty() ? std::string("(simulated)") : a.recording;
    out["output"] = a.output;
    out["comparison"] = comparison;
    out["comparison_residual_before_mg"] = before_mg;
    out["recommended_method"] = "six-position";
    std::cout << cli::with_envelope(out, "demo").dump(2) << "\n";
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
  std::printf("  true bias      (%.2f, %.2f, %.2f) counts\n", sensor.accel.b.x(),
              sensor.accel.b.y(), sensor.accel.b.z());
  std::printf("  recovered bias (%.2f, %.2f, %.2f) counts  [%s]\n", r->result.calibration.b.x(),
              r->result.calibration.b.y(), r->result.calibration.b.z(), r->bias_source.c_str());
  std::printf("  bias error     (%.2f, %.2f, %.2f) counts = (%.2f, %.2f, %.2f) mg\n", b_err.x(),
              b_err.y(), b_err.z(), b_err.x() / lsb * 1e3, b_err.y() / lsb * 1e3,
              b_err.z() / lsb * 1e3);
  std::printf(
      "  (the 3-pose bias rule carries g*sin(e)/2 for every axis tilted by e toward the\n"
      "   up direction, by skew or mounting; six opposite poses remove it)\n");
  std::cout << std::flush;
  std::printf(
      "\nthe recommended method on the same sensor: six faces up (+-X, +-Y, +-Z, 5 s each),\n"
      "six-position least squares; both judged on the sensor's noise-free readings in 26\n"
      "directions (cube faces, edges, corners): |S (raw - b)| - 1 g, where the nominal\n"
      "16384 LSB/g gives %.1f mg RMS:\n",
      before_mg);
  std::printf("  %-26s %-12s %16s %18s %17s\n", "method", "poses", "max |bias err| mg",
              "residual RMS mg", "residual max mg");
  for (const json& row : comparison) {
    const std::string name =
        row["method"].get<std::string>() + " (" + row["role"].get<std::string>() + ")";
    std::printf("  %-26s %-12s %16.3f %18.3f %17.3f\n", name.c_str(),
                row["poses"].get<std::string>().c_str(), row["bias_error_mg"].get<double>(),
                row["residual_rms_mg"].get<double>(), row["residual_max_mg"].get<double>());
  }
  std::printf(
      "  recommended: `imucal calibrate --method six-position` when the sensor can lie on its six\n"
      "  faces; `--method multi-position` (9 or more still orientations) without a table; the\n"
      "  3-pose method only with a bias known from elsewhere (`--bias`).\n");
  std::fflush(stdout);
  std::cout << "\n" << saved << "\n";
  if (!a.recording.empty()) std::cout << "recording: " << a.recording << "\n";
  return 0;
}

}  // namespace

Command add_demo_command(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* c =
      app.add_subcommand("demo", "Simulate a sensor, calibrate it, compare with the truth");
  c->add_option("--output,-o", a->output, "Calibration file to write");
  c->add_option("--recording", a->recording, "Also write the simulated recording (CSV)")
      ->default_str("none: not written");
  c->add_option("--seed", a->seed, "Random seed of the simulation");
  c->add_flag("--json", a->json_out, "Machine-readable output");
  return Command{c, [a]() { return cmd_demo(*a); }};
}

}  // namespace imucal::cli
