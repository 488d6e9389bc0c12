// imucal simulate: writes a recording of a simulated sensor in a calibration
// procedure (the library's simulator, sim.hpp), and optionally its true
// calibration, so that every method can be tried, and tested, on data of a
// known sensor in the shapes real loggers write: signed MPU-6050 counts or
// raw unsigned 16-bit counts with the zero at 32768.
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/calibration_io.hpp"
#include "imucal/output_file.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/sim.hpp"
#include "imucal/sim_noise.hpp"
#include "options.hpp"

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
  std::vector<std::string> pose_specs;  // --pose, for --procedure sequence
  std::string sensor = "mpu6050";
  std::vector<std::string> noise_specs;  // --noise CH:N:K[:BIAS]
  // The shape of the file, as other loggers write it (tests of the reader).
  std::string header = "imucal";  // imucal, ros, plotjuggler, mpu6050-sketch
  std::string time_column = "s";  // s, millis, micros, ns
  bool banner = false;            // boot banner lines before the table
  bool truncate_last = false;     // the last line cut mid-number, no line end
};

constexpr double kBootMillis = 1234.0;           // millis() when the log starts
constexpr double kRosEpochS = 1766361600.0;      // 2025-12-22 00:00 UTC, ROS stamps
constexpr double kRosLatencyS = 0.0004;          // %time: the stamp + transport
constexpr double kSketchTempOffsetC = 36.53;     // MPU-6050: C = Tmp / 340 + 36.53
constexpr double kSketchTempCountsPerC = 340.0;  // the classic sketch prints raw Tmp
constexpr double kSimTemperatureC = 25.0;        // the temperature written

std::string num17(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

/// The recording in the shape --header, --time-column, --banner and
/// --truncate-last ask for. ros and plotjuggler are the sensor_msgs/Imu
/// fields of an ideal sensor in SI units (m/s^2, rad/s); the others are the
/// recording's units (counts, or g and deg/s).
std::string format_shaped(const SimulateArgs& a, const Recording& rec) {
  const bool ros = a.header == "ros", pj = a.header == "plotjuggler",
             sketch = a.header == "mpu6050-sketch";
  const double accel_factor = ros || pj ? kStandardGravity_mps2 : 1.0;  // g -> m/s^2
  const double gyro_factor = ros || pj ? kRadPerDeg : 1.0;              // deg/s -> rad/s
  std::string out;
  if (a.banner)
    out += sketch ? "Initializing I2C devices...\nTesting device connections...\nMPU6050 "
                    "connection successful\n"
                  : "imucal simulate logger v1\nboot ok\n";
  const std::string tname = a.time_column == "millis"   ? "millis"
                            : a.time_column == "micros" ? "micros"
                            : a.time_column == "ns"     ? "t_ns"
                                                        : "t";
  const bool gyro = rec.has_gyro();
  if (ros) {
    out +=
        "%time,field.header.seq,field.header.stamp,field.header.frame_id,field.orientation.x,"
        "field.orientation.y,field.orientation.z,field.orientation.w";
    if (gyro) out += ",field.angular_velocity.x,field.angular_velocity.y,field.angular_velocity.z";
    out += ",field.linear_acceleration.x,field.linear_acceleration.y,field.linear_acceleration.z\n";
  } else if (pj) {
    out += "__time";
    if (gyro) out += ",/imu/angular_velocity/x,/imu/angular_velocity/y,/imu/angular_velocity/z";
    out +=
        ",/imu/linear_acceleration/x,/imu/linear_acceleration/y,/imu/linear_acceleration/z,"
        "/imu/orientation/w\n";
  } else if (sketch) {
    out += tname + ",AcX,AcY,AcZ,Tmp" + (gyro ? ",GyX,GyY,GyZ" : "") + "\n";
  } else {
    out += tname + ",ax,ay,az" + (gyro ? ",gx,gy,gz" : "") + "\n";
  }
  const auto time_text = [&](double t) {
    if (a.time_column == "millis") return num17(std::round(kBootMillis + t * 1e3));
    if (a.time_column == "micros") return num17(std::round((kBootMillis + t * 1e3) * 1e3));
    if (a.time_column == "ns") return num17(std::round((kRosEpochS + t) * 1e9));
    return num17(t);
  };
  const auto put3 = [&](const Vec3& v, double f) {
    for (int k = 0; k < 3; ++k) out += "," + num17(v[k] * f);
  };
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const double t = rec.t_s[i];
    if (ros) {
      const auto ns = [](double s) {
        return std::to_string(static_cast<long long>(std::llround(s * 1e9)));
      };
      out += ns(kRosEpochS + t + kRosLatencyS) + "," + std::to_string(i) + "," +
             ns(kRosEpochS + t) + ",imu_link,0,0,0,1";
      if (gyro) put3(rec.gyro[i], gyro_factor);
      put3(rec.accel[i], accel_factor);
    } else if (pj) {
      out += num17(kRosEpochS + t);
      if (gyro) put3(rec.gyro[i], gyro_factor);
      put3(rec.accel[i], accel_factor);
      out += ",1";
    } else {
      out += time_text(t);
      put3(rec.accel[i], 1.0);
      if (sketch)
        out += "," +
               num17(std::round((kSimTemperatureC - kSketchTempOffsetC) * kSketchTempCountsPerC));
      if (gyro) put3(rec.gyro[i], 1.0);
    }
    out += '\n';
  }
  if (a.truncate_last) {
    // A logger killed mid-write: the last line stops inside its third field.
    out.pop_back();
    const std::size_t line_start = out.rfind('\n') + 1;
    std::size_t cut = line_start;
    for (int commas = 0; cut < out.size() && commas < 3; ++cut)
      if (out[cut] == ',') ++commas;
    out.resize(std::min(out.size(), cut + 2));
  }
  return out;
}

// Raw unsigned counts of the example logger: 414 counts per m/s^2,
// 4770 counts per rad/s, the zero at 32768.
constexpr double kUnsignedCountsPerMps2 = 414.0;
constexpr double kUnsignedCountsPerRadps = 4770.0;

/// The ideal sensor of `--sensor ideal`: accelerometer in g and gyroscope in
/// deg/s, no scale error, misalignment, bias or g-sensitivity; white noise of
/// 200 ug/sqrt(Hz) and 0.005 deg/s/sqrt(Hz) (2 mg and 0.05 deg/s per sample at
/// 100 Hz), no quantisation. Tilts and angles of its recordings are known
/// exactly, the fixture of the monitor, placement and session tests.
SimSensor ideal_sensor() {
  SimSensor s;
  s.accel_noise_density = 2e-4;
  s.gyro_noise_density = 0.005;
  return s;
}

/// One `--pose UP:STILL_S[:MOVE_S]` of `--procedure sequence`: UP is the
/// housing direction that points up (+x, -y, z, ... or x,y,z), STILL_S the
/// time held still, MOVE_S the duration of the move to the next pose
/// (2 s when not given).
Result<SimPose> parse_pose_spec(const std::string& spec) {
  const auto bad = [&](const std::string& why) {
    return make_error(ErrorCode::invalid_argument,
                      "--pose: '" + spec + "': " + why +
                          " (expected UP:STILL_S[:MOVE_S], UP one of +x, -x, +y, -y, +z, -z "
                          "or a direction x,y,z)");
  };
  const std::vector<std::string> f = split(spec, ':');
  if (f.size() < 2 || f.size() > 3) return bad("wrong number of fields");
  Vec3 up;
  if (auto axis = parse_axis_target(f[0])) {
    up = *axis;
  } else if (auto v = parse_vec3(f[0], "--pose"); v && v->norm() > 0.0) {
    up = *v;
  } else {
    return bad("'" + f[0] + "' is not an axis or a nonzero direction");
  }
  double t[2] = {0.0, 2.0};
  for (std::size_t k = 1; k < f.size(); ++k) {
    auto n = parse_number(f[k], "--pose");
    if (!n || *n < 0.0 || *n > 86400.0)
      return bad("'" + f[k] + "' is not a number of seconds from 0 to 86400");
    t[k - 1] = *n;
  }
  SimPose p;
  p.housing_to_world = pose_from_up(up);
  p.still_s = t[0];
  p.move_s = t[1];
  return p;
}

/// Applies one `--noise CH:N:K[:BIAS]`: channel CH (ax ... gz) of the
/// recording becomes BIAS + white noise of density N (unit sqrt(s)) + a rate
/// random walk K (unit / sqrt(s)), drawn by simulate_rate_noise() with the
/// seed `seed` + the channel's index, so that its Allan deviation is known.
Status apply_noise_spec(const std::string& spec, std::uint64_t seed, double rate_hz,
                        Recording& rec) {
  const auto bad = [&](const std::string& why) {
    return make_error(ErrorCode::invalid_argument,
                      "--noise: '" + spec + "': " + why +
                          " (expected CHANNEL:N:K[:BIAS], CHANNEL one of ax, ay, az, gx, gy, gz)");
  };
  const std::vector<std::string> f = split(spec, ':');
  if (f.size() < 3 || f.size() > 4) return bad("wrong number of fields");
  static const char* const kChannels[] = {"ax", "ay", "az", "gx", "gy", "gz"};
  int ch = -1;
  for (int i = 0; i < 6; ++i)
    if (f[0] == kChannels[i]) ch = i;
  if (ch < 0) return bad("unknown channel '" + f[0] + "'");
  double v[3] = {0.0, 0.0, 0.0};
  for (std::size_t k = 1; k < f.size(); ++k) {
    auto n = parse_number(f[k], "--noise");
    if (!n || (k < 3 && *n < 0.0))
      return bad("'" + f[k] + "' is not a " + (k < 3 ? "density >= 0" : "finite bias"));
    v[k - 1] = *n;
  }
  std::vector<Vec3>& triad = ch < 3 ? rec.accel : rec.gyro;
  if (triad.empty()) return bad("the recording has no such channel");
  RateNoiseParams p;
  p.white_density = v[0];
  p.rate_random_walk = v[1];
  p.bias = v[2];
  auto x =
      simulate_rate_noise(p, triad.size(), 1.0 / rate_hz, seed + static_cast<std::uint64_t>(ch));
  if (!x) return x.error();
  for (std::size_t i = 0; i < triad.size(); ++i) triad[i](ch % 3) = (*x)[i];
  return {};
}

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
  if (a.procedure == "sequence" && a.pose_specs.empty())
    return fail_usage("--procedure sequence needs its poses: --pose UP:STILL_S[:MOVE_S] ...");
  if (a.procedure != "sequence" && !a.pose_specs.empty())
    return fail_usage("--pose goes with --procedure sequence");
  if ((a.header == "ros" || a.header == "plotjuggler") && a.sensor != "ideal")
    return fail_usage(
        "--header " + a.header +
        " writes sensor_msgs/Imu in SI units (m/s^2, rad/s): it needs --sensor ideal");
  if ((a.header == "ros" || a.header == "plotjuggler") && a.time_column != "s")
    return fail_usage("--header " + a.header +
                      " has its own time columns: leave out --time-column");
  if (a.sensor == "ideal" && a.counts != "signed")
    return fail_usage("--sensor ideal writes g and deg/s, not counts: leave out --counts");
  std::mt19937_64 rng(a.seed);
  const SimSensor sensor = a.sensor == "ideal" ? ideal_sensor() : make_sensor(a, rng);
  std::vector<SimPose> poses;
  if (a.procedure == "sequence") {
    for (const std::string& spec : a.pose_specs) {
      auto p = parse_pose_spec(spec);
      if (!p) return fail(p.error());
      poses.push_back(*p);
    }
  } else if (a.procedure == "ferraris") {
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
  for (const std::string& spec : a.noise_specs)
    if (auto st = apply_noise_spec(spec, a.seed, a.rate_hz, sim->recording); !st)
      return fail(st.error());

  if (!a.truth.empty()) {
    CalibrationFile truth;
    const bool counts = a.sensor != "ideal";
    CalibrationBlock acc(sensor.accel, 1.0, "truth (imucal simulate)");
    acc.input_unit = counts ? "counts" : "g";
    acc.output_unit = "g";
    truth.accelerometer = acc;
    TriadCalibration g = sensor.gyro;
    g.S *= kRadPerDeg;  // the simulator's deg/s to rad/s
    CalibrationBlock gyr(g, 1.0, "truth (imucal simulate)");
    gyr.g_sensitivity = sensor.gyro_g_sensitivity;  // per g of specific force
    gyr.input_unit = counts ? "counts" : "deg/s";
    gyr.output_unit = "rad/s";
    truth.gyroscope = gyr;
    if (a.header == "ros" || a.header == "plotjuggler") {
      // The file holds f times the recording (m/s^2 and rad/s): S / f, f b.
      truth.accelerometer->cal.S /= kStandardGravity_mps2;
      truth.accelerometer->cal.b *= kStandardGravity_mps2;
      truth.accelerometer->input_unit = "m/s^2";
      truth.gyroscope->cal.S /= kRadPerDeg;
      truth.gyroscope->cal.b *= kRadPerDeg;
      truth.gyroscope->input_unit = "rad/s";
      if (truth.gyroscope->g_sensitivity) *truth.gyroscope->g_sensitivity *= kRadPerDeg;
    }
    if (auto st = save_calibration(a.truth, truth); !st) return fail(st.error());
  }
  if (auto st = check_output_is_not_input(a.output, "--output", {{a.truth, "--truth"}}); !st)
    return fail(st.error());
  const bool shaped = a.header != "imucal" || a.time_column != "s" || a.banner || a.truncate_last;
  if (auto st = shaped ? write_file_atomic(a.output, format_shaped(a, sim->recording))
                       : write_recording_csv(a.output, sim->recording);
      !st)
    return fail(st.error());
  (a.output == "-" ? std::cerr : std::cout)
      << "wrote " << sim->recording.size() << " samples (" << a.procedure << ", "
      << (a.sensor == "ideal" ? std::string("ideal sensor, g and deg/s") : a.counts + " counts")
      << ", " << a.rate_hz << " Hz) to "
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
                "--poses), still (--duration-s, for noise), sequence (the poses given by --pose)")
      ->check(CLI::IsMember({"ferraris", "six-position", "multi-position", "still", "sequence"}));
  c->add_option("--counts", args->counts,
                "signed (MPU-6050: 16384 per g, 131 per deg/s) or unsigned (zero at 32768, 414 "
                "per m/s^2, 4770 per rad/s)")
      ->check(CLI::IsMember({"signed", "unsigned"}));
  c->add_option("--output,-o", args->output, "The recording (CSV; - for standard output)")
      ->required();
  c->add_option(
       "--truth", args->truth,
       "Also write the sensor's true calibration (JSON; accelerometer in g, gyroscope in rad/s)")
      ->default_str("none: not written");
  c->add_option("--seed", args->seed, "Random seed (sensor and noise)");
  c->add_option("--rate", args->rate_hz, "Sample rate, Hz")->check(in_range(1.0, 100000.0));
  c->add_option("--poses", args->poses, "multi-position: number of poses")
      ->check(count_in_range(9, 1000));
  c->add_option("--duration-s", args->duration_s, "still: length of the recording, s")
      ->check(in_range(1.0, 86400.0));
  c->add_option("--turn-deg", args->turn_deg, "ferraris: signed angle of each turn, degrees")
      ->check(in_range(-1080.0, 1080.0));
  c->add_option("--pose", args->pose_specs,
                "sequence: one pose UP:STILL_S[:MOVE_S] per value, in order: UP the housing "
                "direction pointing up (+x, -y, ... or x,y,z), held still STILL_S seconds, then "
                "moved to the next pose in MOVE_S seconds (default 2)");
  c->add_option("--sensor", args->sensor,
                "mpu6050 (a random sensor of the --counts format) or ideal (g and deg/s, no "
                "error, 2 mg and 0.05 deg/s of noise per sample at 100 Hz)")
      ->check(CLI::IsMember({"mpu6050", "ideal"}));
  c->add_option("--noise", args->noise_specs,
                "CHANNEL:N:K[:BIAS]: channel ax ... gz becomes BIAS + white noise of density N + "
                "a rate random walk K (its units, per sqrt(Hz) and per sqrt(s)), for the Allan "
                "deviation");
  c->add_option("--header", args->header,
                "The column names of the file: imucal (t, ax, ..., gz), ros (rostopic echo -p of "
                "sensor_msgs/Imu: %time, field.header.stamp in ns, field.linear_acceleration.x "
                "in m/s^2, field.angular_velocity.x in rad/s; needs --sensor ideal), plotjuggler "
                "(__time in s, /imu/linear_acceleration/x, ...; needs --sensor ideal), "
                "mpu6050-sketch (AcX, AcY, AcZ, Tmp as raw counts, GyX, GyY, GyZ)")
      ->check(CLI::IsMember({"imucal", "ros", "plotjuggler", "mpu6050-sketch"}));
  c->add_option("--time-column", args->time_column,
                "imucal and mpu6050-sketch: the time column: s (t, seconds), millis or micros "
                "(Arduino's, from 1234 ms after boot), ns (t_ns, nanoseconds since 1970)")
      ->check(CLI::IsMember({"s", "millis", "micros", "ns"}));
  c->add_flag("--banner", args->banner,
              "Write a logger's boot banner before the table (\"Initializing I2C devices...\", "
              "\"MPU6050 connection successful\" with mpu6050-sketch)");
  c->add_flag("--truncate-last", args->truncate_last,
              "Cut the last line inside its third field, without a line end (a logger killed "
              "mid-write)");
  return {c, [args] { return run_simulate(*args); }};
}

}  // namespace imucal::cli
