// Simulator of a still-and-rotate IMU recording (see include/imucal/sim.hpp).
#include "imucal/sim.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>

namespace imucal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Largest recording simulate() builds (samples before dropping).
constexpr double kMaxSamples = 2.0e9;
/// Tolerance of the orthonormality check of rotation matrices.
constexpr double kRotationTol = 1e-6;

/// splitmix64 step: derives independent seeds for the random streams.
std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// A random stream: mt19937_64 with our own uniform and Gaussian conversions
/// (Box-Muller), so results do not depend on the standard library's
/// distributions.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : eng_(seed) {}

  /// Uniform in the open interval (0, 1).
  double uniform() { return (static_cast<double>(eng_() >> 11) + 0.5) * 0x1.0p-53; }

  /// Standard normal.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * kPi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

  /// Three independent standard normals.
  Vec3 normal3() {
    const double x = normal();
    const double y = normal();
    const double z = normal();
    return Vec3(x, y, z);
  }

 private:
  std::mt19937_64 eng_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

std::string num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

Error bad(const std::string& what) {
  return make_error(ErrorCode::invalid_argument, "simulate: " + what);
}

/// Empty string when R is a finite rotation (orthonormal, det +1), else why not.
std::string rotation_problem(const Mat3& R) {
  if (!R.allFinite()) return "is not finite";
  const double orth = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (orth > kRotationTol) return "is not orthonormal (max |R^T R - I| = " + num(orth) + ")";
  const double det = R.determinant();
  if (det <= 0.0) return "is not a rotation (det = " + num(det) + ")";
  return {};
}

/// True when v is finite and >= 0.
bool nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

/// Checks a calibration used to generate raw values and returns S^-1.
std::string calibration_problem(const TriadCalibration& c, Mat3* S_inv) {
  if (!c.S.allFinite()) return "S is not finite";
  if (!c.b.allFinite()) return "b is not finite";
  Eigen::FullPivLU<Mat3> lu(c.S);
  if (!lu.isInvertible()) return "S is singular";
  *S_inv = lu.inverse();
  return {};
}

/// Minimum-jerk angle profile on [0, 1] and its derivative.
double min_jerk(double tau) { return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau)); }
double min_jerk_rate(double tau) { return 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau); }

double quantise(double x, double lsb) { return lsb > 0.0 ? lsb * std::round(x / lsb) : x; }

Vec3 to_raw(const Vec3& value, const Mat3& S_inv, const Vec3& b, double lsb, double full_scale) {
  Vec3 raw = S_inv * value + b;
  for (int a = 0; a < 3; ++a) {
    raw[a] = quantise(raw[a], lsb);
    if (full_scale > 0.0) raw[a] = std::clamp(raw[a], -full_scale, full_scale);
  }
  return raw;
}

}  // namespace

Mat3 pose_from_up(const Vec3& up_in_housing) {
  const double n = up_in_housing.norm();
  if (!std::isfinite(n) || n == 0.0) return Mat3::Constant(kNaN);
  const Vec3 u = up_in_housing / n;
  const Vec3 z = Vec3::UnitZ();
  const Vec3 axis = u.cross(z);
  const double s = axis.norm();
  const double c = u.dot(z);
  if (s < 1e-12) {
    if (c > 0.0) return Mat3::Identity();
    return Eigen::AngleAxisd(kPi, Vec3::UnitX()).toRotationMatrix();
  }
  return Eigen::AngleAxisd(std::atan2(s, c), axis / s).toRotationMatrix();
}

Mat3 pose_axis_up(int axis, int sign) {
  if (axis < 0 || axis > 2 || (sign != 1 && sign != -1)) return Mat3::Constant(kNaN);
  Vec3 up = Vec3::Zero();
  up[axis] = static_cast<double>(sign);
  return pose_from_up(up);
}

std::vector<SimPose> gram_schmidt_poses(double still_s, double move_s) {
  std::vector<SimPose> poses;
  for (int axis = 0; axis < 3; ++axis) poses.push_back({pose_axis_up(axis, +1), still_s, move_s});
  return poses;
}

std::vector<SimPose> ferraris_poses(double still_s, double move_s, double spin_s,
                                    double spin_angle_rad) {
  std::vector<SimPose> poses = six_position_poses(still_s, move_s);
  for (int axis = 0; axis < 3; ++axis) {
    SimPose p{pose_axis_up(axis, +1), still_s, move_s};
    p.spin_axis_housing = Vec3::Unit(axis);
    p.spin_angle_rad = spin_angle_rad;
    p.spin_s = spin_s;
    p.still_after_spin_s = still_s;
    poses.push_back(p);
  }
  return poses;
}

std::vector<SimPose> six_position_poses(double still_s, double move_s) {
  std::vector<SimPose> poses;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {+1, -1}) poses.push_back({pose_axis_up(axis, sign), still_s, move_s});
  return poses;
}

std::vector<SimPose> random_poses(std::size_t n, std::uint64_t seed, double still_s,
                                  double move_s) {
  std::vector<SimPose> poses;
  if (n == 0) return poses;
  std::uint64_t state = seed;
  Rng rng(splitmix64(state));
  // One uniformly random rotation of the whole point set (Shoemake 1992).
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const Eigen::Quaterniond q(
      std::sqrt(u1) * std::cos(2.0 * kPi * u3), std::sqrt(1.0 - u1) * std::sin(2.0 * kPi * u2),
      std::sqrt(1.0 - u1) * std::cos(2.0 * kPi * u2), std::sqrt(u1) * std::sin(2.0 * kPi * u3));
  const Mat3 Q = q.normalized().toRotationMatrix();
  const double golden_angle = kPi * (3.0 - std::sqrt(5.0));
  poses.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / static_cast<double>(n);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * static_cast<double>(i);
    const Vec3 up = Q * Vec3(r * std::cos(phi), r * std::sin(phi), z);
    const double yaw = 2.0 * kPi * rng.uniform();
    const Mat3 R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix() * pose_from_up(up);
    poses.push_back({R, still_s, move_s});
  }
  return poses;
}

namespace {

/// Checks the options and the sensor; sets the inverse sensitivities of the
/// accelerometer (and of the gyroscope with options.with_gyro).
Status check_sensor_and_options(const SimSensor& sensor, const SimOptions& options,
                                Mat3& accel_S_inv, Mat3& gyro_S_inv) {
  const double rate = options.rate_hz;
  if (!std::isfinite(rate) || rate <= 0.0)
    return bad("options.rate_hz = " + num(rate) + " must be finite and > 0");
  if (!std::isfinite(options.t0_s)) return bad("options.t0_s is not finite");
  if (!nonneg(options.timestamp_jitter_s) || options.timestamp_jitter_s >= 0.5 / rate)
    return bad("options.timestamp_jitter_s = " + num(options.timestamp_jitter_s) +
               " must be >= 0 and below half the sample period (" + num(0.5 / rate) + " s)");
  if (!nonneg(options.move_accel_rms))
    return bad("options.move_accel_rms = " + num(options.move_accel_rms) +
               " must be finite and >= 0");

  if (auto p = calibration_problem(sensor.accel, &accel_S_inv); !p.empty())
    return bad("sensor.accel." + p);
  if (options.with_gyro) {
    if (auto p = calibration_problem(sensor.gyro, &gyro_S_inv); !p.empty())
      return bad("sensor.gyro." + p);
  }
  if (!nonneg(sensor.accel_noise_density))
    return bad("sensor.accel_noise_density = " + num(sensor.accel_noise_density) +
               " must be finite and >= 0");
  if (!sensor.gyro_g_sensitivity.allFinite()) return bad("sensor.gyro_g_sensitivity is not finite");
  if (!nonneg(sensor.gyro_noise_density))
    return bad("sensor.gyro_noise_density = " + num(sensor.gyro_noise_density) +
               " must be finite and >= 0");
  if (auto p = rotation_problem(sensor.mounting); !p.empty()) return bad("sensor.mounting " + p);
  if (!std::isfinite(sensor.gravity) || sensor.gravity <= 0.0)
    return bad("sensor.gravity = " + num(sensor.gravity) + " must be finite and > 0");
  if (!nonneg(sensor.accel_full_scale))
    return bad("sensor.accel_full_scale = " + num(sensor.accel_full_scale) +
               " must be finite and >= 0");
  if (!nonneg(sensor.gyro_full_scale))
    return bad("sensor.gyro_full_scale = " + num(sensor.gyro_full_scale) +
               " must be finite and >= 0");
  if (!nonneg(sensor.accel_lsb))
    return bad("sensor.accel_lsb = " + num(sensor.accel_lsb) + " must be finite and >= 0");
  if (!nonneg(sensor.gyro_lsb))
    return bad("sensor.gyro_lsb = " + num(sensor.gyro_lsb) + " must be finite and >= 0");
  if (sensor.with_temp && !std::isfinite(sensor.temp_C)) return bad("sensor.temp_C is not finite");

  return {};
}

/// The sample counts of each pose's phases and the samples kept after
/// options.drop_ranges.
struct Schedule {
  std::vector<std::size_t> n_still, n_move, n_spin, n_still_after;  ///< samples per phase
  std::vector<char> keep;                ///< whether each simulated sample is kept
  std::vector<std::size_t> kept_before;  ///< kept samples before index i (size total + 1)
};

/// Checks the poses and options.drop_ranges and counts the samples.
Result<Schedule> schedule(const std::vector<SimPose>& poses, const SimOptions& options) {
  const double rate = options.rate_hz;
  if (poses.empty()) return bad("no poses");
  Schedule sc;
  sc.n_still.assign(poses.size(), 0);
  sc.n_move.assign(poses.size(), 0);
  sc.n_spin.assign(poses.size(), 0);
  sc.n_still_after.assign(poses.size(), 0);
  double total_d = 0.0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const SimPose& p = poses[k];
    const std::string where = "pose " + std::to_string(k) + ": ";
    if (auto prob = rotation_problem(p.housing_to_world); !prob.empty())
      return bad(where + "housing_to_world " + prob);
    if (!nonneg(p.still_s))
      return bad(where + "still_s = " + num(p.still_s) + " must be finite and >= 0");
    if (!nonneg(p.move_s))
      return bad(where + "move_s = " + num(p.move_s) + " must be finite and >= 0");
    if (!std::isfinite(p.spin_angle_rad)) return bad(where + "spin_angle_rad is not finite");
    double nsp = 0.0, ns2 = 0.0;
    if (p.spin_angle_rad != 0.0) {
      if (!(p.spin_axis_housing.allFinite() && p.spin_axis_housing.norm() > 0.0))
        return bad(where + "spin_axis_housing must be finite and non-zero");
      if (!(std::isfinite(p.spin_s) && p.spin_s > 0.0))
        return bad(where + "spin_s = " + num(p.spin_s) + " must be finite and > 0 with a spin");
      if (!nonneg(p.still_after_spin_s))
        return bad(where + "still_after_spin_s = " + num(p.still_after_spin_s) +
                   " must be finite and >= 0");
      nsp = std::round(p.spin_s * rate);
      ns2 = std::round(p.still_after_spin_s * rate);
    }
    const double ns = std::round(p.still_s * rate);
    const double nm = k + 1 < poses.size() ? std::round(p.move_s * rate) : 0.0;
    total_d += ns + nm + nsp + ns2;
    if (!(total_d <= kMaxSamples))
      return bad(where + "the recording would exceed " + num(kMaxSamples) + " samples");
    sc.n_still[k] = static_cast<std::size_t>(ns);
    sc.n_move[k] = static_cast<std::size_t>(nm);
    sc.n_spin[k] = static_cast<std::size_t>(nsp);
    sc.n_still_after[k] = static_cast<std::size_t>(ns2);
  }
  const auto total = static_cast<std::size_t>(total_d);
  if (total == 0) return bad("no samples: every still_s and move_s rounds to 0 samples");

  sc.keep.assign(total, 1);
  std::vector<char>& keep = sc.keep;
  for (std::size_t r = 0; r < options.drop_ranges.size(); ++r) {
    const auto [first, second] = options.drop_ranges[r];
    const std::string where = "options.drop_ranges[" + std::to_string(r) + "] = [" +
                              std::to_string(first) + ", " + std::to_string(second) + ")";
    if (first > second) return bad(where + " is reversed");
    if (second > total)
      return bad(where + " goes beyond the " + std::to_string(total) + " simulated samples");
    std::fill(keep.begin() + static_cast<std::ptrdiff_t>(first),
              keep.begin() + static_cast<std::ptrdiff_t>(second), 0);
  }
  // kept_before[i] = number of kept samples with index < i.
  sc.kept_before.assign(total + 1, 0);
  std::vector<std::size_t>& kept_before = sc.kept_before;
  for (std::size_t i = 0; i < total; ++i) kept_before[i + 1] = kept_before[i] + (keep[i] ? 1 : 0);
  const std::size_t n_kept = kept_before[total];
  if (n_kept == 0) return bad("options.drop_ranges remove every sample");
  return sc;
}

/// Generates the samples of the schedule and the ground truth (still intervals,
/// moves and spins).
SimResult generate(const SimSensor& sensor, const std::vector<SimPose>& poses,
                   const SimOptions& options, const Schedule& sc, const Mat3& accel_S_inv,
                   const Mat3& gyro_S_inv) {
  std::uint64_t state = options.seed;
  Rng accel_rng(splitmix64(state));
  Rng gyro_rng(splitmix64(state));
  Rng jitter_rng(splitmix64(state));
  Rng motion_rng(splitmix64(state));

  const double rate = options.rate_hz;
  const std::size_t n_kept = sc.kept_before.back();
  const std::vector<char>& keep = sc.keep;
  const std::vector<std::size_t>& kept_before = sc.kept_before;
  const double accel_sigma = sensor.accel_noise_density * std::sqrt(rate);
  const double gyro_sigma = sensor.gyro_noise_density * std::sqrt(rate);
  const Mat3& M = sensor.mounting;
  const Vec3 up_force(0.0, 0.0, sensor.gravity);

  SimResult out;
  Recording& rec = out.recording;
  rec.t_s.reserve(n_kept);
  rec.accel.reserve(n_kept);
  if (options.with_gyro) rec.gyro.reserve(n_kept);
  if (sensor.with_temp) rec.temp_C.reserve(n_kept);

  std::size_t i = 0;  // index into the full (undropped) sequence
  // Emits sample i from the true specific force (sensor frame, calibrated
  // units) and angular velocity (sensor frame, deg/s). Random numbers are
  // drawn for dropped samples too, so dropping does not change the others.
  auto emit = [&](const Vec3& force, const Vec3& omega_dps) {
    // Noise is added in raw (output) units, before quantisation and clipping.
    Vec3 a_noise = Vec3::Zero();
    if (accel_sigma > 0.0) a_noise = accel_sigma * accel_rng.normal3();
    Vec3 g_noise = Vec3::Zero();
    if (options.with_gyro && gyro_sigma > 0.0) g_noise = gyro_sigma * gyro_rng.normal3();
    double jitter = 0.0;
    if (options.timestamp_jitter_s > 0.0)
      jitter = options.timestamp_jitter_s * (2.0 * jitter_rng.uniform() - 1.0);
    if (keep[i]) {
      rec.t_s.push_back(options.t0_s + static_cast<double>(i) / rate + jitter);
      rec.accel.push_back(to_raw(force, accel_S_inv, sensor.accel.b + a_noise, sensor.accel_lsb,
                                 sensor.accel_full_scale));
      if (options.with_gyro)
        rec.gyro.push_back(to_raw(omega_dps, gyro_S_inv,
                                  sensor.gyro.b + sensor.gyro_g_sensitivity * force + g_noise,
                                  sensor.gyro_lsb, sensor.gyro_full_scale));
      if (sensor.with_temp) rec.temp_C.push_back(sensor.temp_C);
    }
    ++i;
  };

  // Holds orientation R still for n samples (ground truth of pose k).
  auto hold = [&](const Mat3& R, std::size_t n, std::size_t k) {
    const Vec3 f_still = (R * M).transpose() * up_force;
    const std::size_t still_begin = i;
    for (std::size_t m = 0; m < n; ++m) emit(f_still, Vec3::Zero());
    if (n > 0 && kept_before[still_begin] < kept_before[i]) {
      SimInterval iv;
      iv.begin = kept_before[still_begin];
      iv.end = kept_before[i];
      iv.pose = k;
      iv.specific_force = f_still;
      iv.accel_raw_expected = accel_S_inv * f_still + sensor.accel.b;
      iv.gyro_raw_expected = options.with_gyro
                                 ? Vec3(sensor.gyro.b + sensor.gyro_g_sensitivity * f_still)
                                 : Vec3::Zero();
      out.still.push_back(iv);
    }
  };

  for (std::size_t k = 0; k < poses.size(); ++k) {
    Mat3 R_k = poses[k].housing_to_world;
    hold(R_k, sc.n_still[k], k);
    if (poses[k].spin_angle_rad != 0.0) {
      // Spin about the housing-fixed axis: R(t) = R_k * exp(theta(t) [axis]x).
      const Vec3 axis_h = poses[k].spin_axis_housing.normalized();
      const double angle = poses[k].spin_angle_rad;
      const std::size_t n = sc.n_spin[k];
      const double duration_s = static_cast<double>(n + 1) / rate;
      const std::size_t spin_begin = i;
      for (std::size_t j = 0; j < n; ++j) {
        const double tau = static_cast<double>(j + 1) / static_cast<double>(n + 1);
        const Mat3 R = R_k * Eigen::AngleAxisd(angle * min_jerk(tau), axis_h).toRotationMatrix();
        const Vec3 omega_housing_rad = axis_h * (angle * min_jerk_rate(tau) / duration_s);
        emit((R * M).transpose() * up_force, M.transpose() * omega_housing_rad * kDegPerRad);
      }
      if (n > 0 && kept_before[spin_begin] < kept_before[i]) {
        SimMove sp;
        sp.begin = kept_before[spin_begin];
        sp.end = kept_before[i];
        sp.from_pose = k;
        sp.angle_rad = angle;
        sp.axis_sensor = M.transpose() * axis_h;
        sp.duration_s = duration_s;
        out.spins.push_back(sp);
      }
      R_k = R_k * Eigen::AngleAxisd(angle, axis_h).toRotationMatrix();
      hold(R_k, sc.n_still_after[k], k);
    }
    if (k + 1 == poses.size()) break;

    // Move from pose k to pose k+1 along the geodesic, in the housing frame
    // of pose k: R(t) = R_k * exp(theta(t) [axis]x).
    const Eigen::AngleAxisd rel(R_k.transpose() * poses[k + 1].housing_to_world);
    const double angle = rel.angle();
    const Vec3 axis_h = rel.axis();
    const std::size_t n = sc.n_move[k];
    const double duration_s = static_cast<double>(n + 1) / rate;
    Vec3 disturbance = Vec3::Zero();
    if (options.move_accel_rms > 0.0) disturbance = options.move_accel_rms * motion_rng.normal3();

    const std::size_t move_begin = i;
    for (std::size_t j = 0; j < n; ++j) {
      const double tau = static_cast<double>(j + 1) / static_cast<double>(n + 1);
      const Mat3 R = R_k * Eigen::AngleAxisd(angle * min_jerk(tau), axis_h).toRotationMatrix();
      const Vec3 omega_housing_rad = axis_h * (angle * min_jerk_rate(tau) / duration_s);
      const Vec3 a_lin = disturbance * (std::sqrt(2.0) * std::sin(2.0 * kPi * tau));
      const Vec3 force = (R * M).transpose() * (up_force + a_lin);
      emit(force, M.transpose() * omega_housing_rad * kDegPerRad);
    }
    if (n > 0 && kept_before[move_begin] < kept_before[i]) {
      SimMove mv;
      mv.begin = kept_before[move_begin];
      mv.end = kept_before[i];
      mv.from_pose = k;
      mv.angle_rad = angle;
      mv.axis_sensor = angle > 0.0 ? Vec3(M.transpose() * axis_h) : Vec3::Zero();
      mv.duration_s = duration_s;
      out.moves.push_back(mv);
    }
  }

  return out;
}

/// Checks that the timestamps increase (t0_s large against the rate loses them).
Status check_timestamps(const std::vector<double>& t_s, const SimOptions& options) {
  const double rate = options.rate_hz;
  for (std::size_t s = 1; s < t_s.size(); ++s) {
    if (!(t_s[s] > t_s[s - 1]))
      return bad("timestamps do not increase at sample " + std::to_string(s) + " (options.t0_s = " +
                 num(options.t0_s) + " is too large for rate_hz = " + num(rate) + ")");
  }
  return {};
}

}  // namespace

Result<SimResult> simulate(const SimSensor& sensor, const std::vector<SimPose>& poses,
                           const SimOptions& options) {
  Mat3 accel_S_inv, gyro_S_inv;
  if (auto st = check_sensor_and_options(sensor, options, accel_S_inv, gyro_S_inv); !st)
    return st.error();
  auto sc = schedule(poses, options);
  if (!sc) return sc.error();
  SimResult out = generate(sensor, poses, options, *sc, accel_S_inv, gyro_S_inv);
  if (auto st = check_timestamps(out.recording.t_s, options); !st) return st.error();
  return Result<SimResult>(std::move(out));
}

SimSensor random_mpu6050(std::mt19937_64& rng, const Mpu6050Population& p) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  Mat3 T = Mat3::Identity();
  T(0, 1) = std::tan(p.max_nonorthogonality_deg * kRadPerDeg * u(rng));
  T(0, 2) = std::tan(p.max_nonorthogonality_deg * kRadPerDeg * u(rng));
  T(1, 2) = std::tan(p.max_nonorthogonality_deg * kRadPerDeg * u(rng));
  Vec3 k;
  for (int j = 0; j < 3; ++j) k(j) = 1.0 / (p.lsb_per_g * (1.0 + p.max_scale_error * u(rng)));
  Mat3 R;
  if (p.random_output_rotation) {
    const double w = n(rng), x = n(rng), y = n(rng), z = n(rng);
    R = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  } else {
    const double ax = n(rng), ay = n(rng), az = n(rng);
    const Vec3 axis = Vec3(ax, ay, az).normalized();
    R = Eigen::AngleAxisd(p.max_misalignment_deg * kRadPerDeg * 0.5 * (1.0 + u(rng)), axis)
            .toRotationMatrix();
  }
  SimSensor s;
  s.accel.S = R * T * k.asDiagonal();
  for (int j = 0; j < 3; ++j) s.accel.b(j) = p.max_bias_g * p.lsb_per_g * u(rng);
  s.accel_noise_density = p.noise_density_g * p.lsb_per_g;
  s.accel_lsb = p.lsb;
  s.accel_full_scale = p.accel_full_scale;
  if (p.with_gyro) {
    s.gyro.S = Mat3::Identity() / p.gyro_lsb_per_dps;
    for (int j = 0; j < 3; ++j) s.gyro.b(j) = p.max_gyro_bias_dps * p.gyro_lsb_per_dps * u(rng);
    s.gyro_noise_density = p.gyro_noise_density_dps * p.gyro_lsb_per_dps;
    s.gyro_lsb = p.lsb;
    s.gyro_full_scale = p.accel_full_scale;
  }
  return s;
}

SimSensor unsigned_counts_sensor(std::mt19937_64& rng, double counts_per_g, double zero_counts,
                                 double gyro_counts_per_dps) {
  Mpu6050Population p;
  p.lsb_per_g = counts_per_g;
  p.accel_full_scale = 0.0;  // the unsigned range [0, 65535] is not reached by a still sensor
  p.with_gyro = true;
  p.gyro_lsb_per_dps = gyro_counts_per_dps;
  SimSensor s = random_mpu6050(rng, p);
  s.accel.b += Vec3::Constant(zero_counts);
  s.gyro.b += Vec3::Constant(zero_counts);
  return s;
}

std::vector<SimPose> hand_held_poses(std::size_t n, std::uint64_t seed, double first_still_s,
                                     double still_s, double move_s) {
  std::vector<SimPose> poses = random_poses(n, seed, still_s, move_s);
  if (!poses.empty()) poses.front().still_s = first_still_s;
  return poses;
}

}  // namespace imucal
