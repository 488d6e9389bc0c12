// imucal simulate: writes a recording of a simulated sensor in a calibration
// procedure (the library's simulator, sim.hpp), and optionally its true
// calibration, so that every method can be tried, and tested, on data of a
// known sensor in the shapes real loggers write: signed MPU-6050 counts or
// raw unsigned 16-bit counts with the zero at 32768.
#include <Eigen/LU>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <random>
#include <string>

#include "commands.hpp"
#include "common.hpp"
#include "options.hpp"
#include "imucal/calibration_io.hpp"
#include "imucal/output_file.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/sim.hpp"

namespace imucal::cli {
namespace {

struct SimulateArgs {
  std::string procedure = "ferraris";
  std::string counts = "signed";
  std::string output, truth;
  std::uint64_t seed = 1;
  double rate_hz = 100.0;
  std::size_t poses = 41;
  double duration_s = 600.0;
  double turn_deg = 360.0;
};

// Raw unsigned counts of the example logger: 414 counts per m/s^2,
// 4770 counts per rad/s, the zero at 32768.
constexpr double kUnsignedCountsPerMps2 = 414.0;
constexpr double kUnsignedCountsPerRadps = 4770.0;

/// A sensor of the chosen output format, with gyroscope scale errors of up
/// to 3 %, axes up to 2 deg off and a g-sensitivity of up to 0.05 deg/s per g.
SimSensor make_sensor(const SimulateArgs& a, std::mt19937_64& rng) {
  SimSensor s;
  double gyro_counts_per_dps = 131.0;
  if (a.counts == "unsigned") {
    s = unsigned_counts_sensor(rng, kUnsignedCountsPerMps2 * kStandardGravity_mps2,
                               kUnsignedZeroCounts, kUnsignedCountsPerRadps * kRadPerDeg);
    gyro_counts_per_dps = kUnsignedCountsPerRadps * kRadPerDeg;
    s.accel_noise_density = 400e-6 * kUnsignedCountsPerMps2 * kStandardGravity_mps2;
  } else {
    Mpu6050Population p;
    p.with_gyro = true;
    s = random_mpu6050(rng, p);
  }
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat3 A;  // raw = A omega_dps + b
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      A(i, j) = gyro_counts_per_dps *
                (i == j ? 1.0 + 0.03 * u(rng) : std::tan(2.0 * kRadPerDeg * u(rng)));
  s.gyro.S = A.inverse();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s.gyro_g_sensitivity(i, j) = 0.05 * gyro_counts_per_dps * u(rng);
  s.gyro_noise_density = 0.005 * gyro_counts_per_dps;
  s.gyro_lsb = 1.0;
  s.accel_lsb = 1.0;
  return s;
}

int run_simulate(const SimulateArgs& a) {
  if (a.output == "-" && a.truth == "-")
    return fail_usage("--output - and --truth - both write to standard output");
  std::mt19937_64 rng(a.seed);
  const SimSensor sensor = make_sensor(a, rng);
  std::vector<SimPose> poses;
  if (a.procedure == "ferraris") {
    poses = ferraris_poses(5.0, 2.0, 4.0 * std::max(1.0, std::abs(a.turn_deg) / 360.0),
                           a.turn_deg * kRadPerDeg);
  } else if (a.procedure == "six-position") {
    poses = six_position_poses(5.0, 2.0);
  } else if (a.procedure == "multi-position") {
    poses = hand_held_poses(a.poses, a.seed);
  } else {  // still
    poses = {SimPose{pose_axis_up(2, +1), a.duration_s, 0.0}};
  }
  SimOptions so;
  so.rate_hz = a.rate_hz;
  so.seed = a.seed;
  auto sim = simulate(sensor, poses, so);
  if (!sim) return fail(sim.error());

  if (!a.truth.empty()) {
    CalibrationFile truth;
    CalibrationBlock acc(sensor.accel, 1.0, "truth (imucal simulate)");
    acc.input_unit = "counts";
    acc.output_unit = "g";
    truth.accelerometer = acc;
    TriadCalibration g = sensor.gyro;
    g.S *= kRadPerDeg;  // the simulator's deg/s to rad/s
    CalibrationBlock gyr(g, 1.0, "truth (imucal simulate)");
    gyr.g_sensitivity = sensor.gyro_g_sensitivity;  // per g of specific force
    gyr.input_unit = "counts";
    gyr.output_unit = "rad/s";
    truth.gyroscope = gyr;
    if (auto st = save_calibration(a.truth, truth); !st) return fail(st.error());
  }
  if (auto st = check_output_is_not_input(a.output, "--output", {{a.truth, "--truth"}}); !st)
    return fail(st.error());
  if (auto st = write_recording_csv(a.output, sim->recording); !st) return fail(st.error());
  (a.output == "-" ? std::cerr : std::cout)
      << "wrote " << sim->recording.size() << " samples (" << a.procedure << ", "
      << a.counts << " counts, " << a.rate_hz << " Hz) to "
      << (a.output == "-" ? std::string("standard output") : a.output) << "\n";
  return 0;
}

}  // namespace

Command add_simulate_command(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* c = app.add_subcommand(
      "simulate", "Write a recording of a simulated sensor in a calibration procedure");
  c->add_option("--procedure", args->procedure,
                "ferraris (six poses and three turns), six-position, multi-position (hand-held, "
                "--poses), still (--duration-s, for noise)")
      ->check(CLI::IsMember({"ferraris", "six-position", "multi-position", "still"}));
  c->add_option("--counts", args->counts,
                "signed (MPU-6050: 16384 per g, 131 per deg/s) or unsigned (zero at 32768, 414 "
                "per m/s^2, 4770 per rad/s)")
      ->check(CLI::IsMember({"signed", "unsigned"}));
  c->add_option("--output,-o", args->output, "The recording (CSV; - for standard output)")
      ->required();
  c->add_option("--truth", args->truth,
                "Also write the sensor's true calibration (JSON; accelerometer in g, gyroscope in rad/s)");
  c->add_option("--seed", args->seed, "Random seed (sensor and noise)");
  c->add_option("--rate", args->rate_hz, "Sample rate, Hz")->check(in_range(1.0, 100000.0));
  c->add_option("--poses", args->poses, "multi-position: number of poses")
      ->check(count_in_range(9, 1000));
  c->add_option("--duration-s", args->duration_s, "still: length of the recording, s")
      ->check(in_range(1.0, 86400.0));
  c->add_option("--turn-deg", args->turn_deg, "ferraris: signed angle of each turn, degrees")
      ->check(in_range(-1080.0, 1080.0));
  return {c, [args] { return run_simulate(*args); }};
}

}  // namespace imucal::cli
