// Sliding-window pose monitor, the up-direction correction and the table level check.
#include "imucal/pose_monitor.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "imucal/detail/numeric.hpp"

namespace imucal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Largest ring buffer create() accepts, samples.
constexpr double kMaxCapacity = 1e6;

constexpr const char* kAxisWords[3][2] = {{"tilt about -x", "tilt about +x"},
                                          {"tilt about -y", "tilt about +y"},
                                          {"tilt about -z", "tilt about +z"}};
// Indexed by the sign of `axis`; the body axis is -axis, hence the swap.
constexpr const char* kBodyWords[3][2] = {
    {"turn the sensor about its +x axis (right-hand rule)",
     "turn the sensor about its -x axis (right-hand rule)"},
    {"turn the sensor about its +y axis (right-hand rule)",
     "turn the sensor about its -y axis (right-hand rule)"},
    {"turn the sensor about its +z axis (right-hand rule)",
     "turn the sensor about its -z axis (right-hand rule)"}};

// v / |v|, scaled first so that tiny or huge vectors normalise safely; v non-zero, finite.
Vec3 unit(const Vec3& v) {
  const Vec3 w = v / v.cwiseAbs().maxCoeff();
  return w / w.norm();
}

bool nonzero_finite(const Vec3& v) { return v.allFinite() && v.cwiseAbs().maxCoeff() > 0.0; }

// Angle between sensor axis i and the direction u (unit, so the plain
// square root cannot overflow), accurate near 0 and pi.
double axis_angle(const Vec3& u, int i) {
  const int j = (i + 1) % 3, k = (i + 2) % 3;
  return std::atan2(std::sqrt(u(j) * u(j) + u(k) * u(k)), u(i));
}

// The correction math shared by the monitor and the placement check. Inputs
// must be non-zero and finite.
PoseCorrection correction_of(const Vec3& measured, const Vec3& required) noexcept {
  PoseCorrection c;
  const Vec3 m = unit(measured);
  const Vec3 r = unit(required);
  const Vec3 cr = m.cross(r);
  const double s = cr.norm();
  const double d = m.dot(r);
  c.angle_rad = std::atan2(s, d);
  if (s > 0.0) {
    c.axis = cr / s;
  } else if (d > 0.0) {
    c.angle_rad = 0.0;
    return c;  // aligned: no axis
  } else {
    // Opposite: any axis perpendicular to m; take the one perpendicular to
    // the sensor axis nearest to m (well conditioned).
    int k = 0;
    m.cwiseAbs().minCoeff(&k);
    c.axis = unit(m.cross(Vec3::Unit(k)));
    c.angle_rad = kPi;
  }
  int dom = 0;
  const Vec3 abs = c.axis.cwiseAbs();
  for (int i = 1; i < 3; ++i)
    if (abs(i) > abs(dom)) dom = i;
  c.dominant_axis = dom;
  c.dominant_sign = c.axis(dom) >= 0.0 ? 1 : -1;
  c.axis_words = kAxisWords[dom][c.dominant_sign > 0 ? 1 : 0];
  c.body_words = kBodyWords[dom][c.dominant_sign > 0 ? 1 : 0];
  return c;
}

PoseCorrection nan_correction() noexcept {
  PoseCorrection c;
  c.angle_rad = kNaN;
  c.axis = Vec3::Constant(kNaN);
  c.axis_words = "undefined (no reading)";
  c.body_words = "undefined (no reading)";
  return c;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string num(double v) { return detail::fmt_num(v, 6); }

Error bad(const std::string& msg) {
  return make_error(ErrorCode::invalid_argument, "PoseMonitor: " + msg);
}

bool nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

}  // namespace

// ------------------------------------------------------------------ canonical poses

const char* to_string(CanonicalPose pose) noexcept {
  switch (pose) {
    case CanonicalPose::pos_x: return "+x up";
    case CanonicalPose::neg_x: return "-x up";
    case CanonicalPose::pos_y: return "+y up";
    case CanonicalPose::neg_y: return "-y up";
    case CanonicalPose::pos_z: return "+z up";
    case CanonicalPose::neg_z: return "-z up";
  }
  return "?";
}

Vec3 canonical_up(CanonicalPose pose) noexcept {
  const int p = static_cast<int>(pose);
  if (p < 0 || p > 5) return Vec3::Zero();
  return Vec3::Unit(p / 2) * (p % 2 == 0 ? 1.0 : -1.0);
}

CanonicalPose nearest_canonical_pose(const Vec3& up) noexcept {
  if (!nonzero_finite(up)) return CanonicalPose::pos_z;
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(up(i)) > std::abs(up(k))) k = i;
  return static_cast<CanonicalPose>(2 * k + (up(k) >= 0.0 ? 0 : 1));
}

// ------------------------------------------------------------------ correction

Mat3 PoseCorrection::rotation() const {
  if (!(angle_rad != 0.0) || axis.isZero(0.0)) return Mat3::Identity();
  return Eigen::AngleAxisd(angle_rad, axis).toRotationMatrix();
}

Result<PoseCorrection> pose_correction(const Vec3& measured_up, const Vec3& required_up) {
  if (!nonzero_finite(measured_up))
    return make_error(ErrorCode::invalid_argument,
                      "pose_correction: measured up " + detail::fmt_vec(measured_up) +
                          " is zero or not finite");
  if (!nonzero_finite(required_up))
    return make_error(ErrorCode::invalid_argument,
                      "pose_correction: required up " + detail::fmt_vec(required_up) +
                          " is zero or not finite");
  return correction_of(measured_up, required_up);
}

std::string describe(const PoseCorrection& c) {
  if (std::isnan(c.angle_rad)) return "no reading";
  const double deg = c.angle_rad * kDegPerRad;
  if (c.dominant_axis < 0) return fmt("aligned (%.2f deg)", deg);
  return fmt("%.2f deg off: ", deg) + c.axis_words + " (" + c.body_words + ")";
}

// ------------------------------------------------------------------ options

StillThresholds StillThresholds::for_units(double accel_units_per_g, double gyro_units_per_dps) {
  StillThresholds t;
  const bool a_ok = std::isfinite(accel_units_per_g) && accel_units_per_g > 0.0;
  const bool g_ok = std::isfinite(gyro_units_per_dps) && gyro_units_per_dps > 0.0;
  t.accel_variance = a_ok ? kDefaultAccelVariance_g2 * accel_units_per_g * accel_units_per_g : kNaN;
  t.gyro_variance = g_ok ? kDefaultGyroVariance_dps2 * gyro_units_per_dps * gyro_units_per_dps : kNaN;
  t.max_gyro_rate = g_ok ? 0.0 : kNaN;
  return t;
}

PoseMonitorOptions& PoseMonitorOptions::set_units(double accel_units_per_g,
                                                  double gyro_units_per_dps) {
  still = StillThresholds::for_units(accel_units_per_g, gyro_units_per_dps);
  expected_magnitude = accel_units_per_g;
  return *this;
}

// ------------------------------------------------------------------ feedback

bool PoseFeedback::valid() const noexcept {
  return window_samples > 0 && nonzero_finite(accel_mean);
}

Vec3 PoseFeedback::up() const noexcept {
  return valid() ? unit(accel_mean) : Vec3::Constant(kNaN);
}

double PoseFeedback::magnitude() const noexcept {
  return window_samples > 0 ? accel_mean.norm() : kNaN;
}

double PoseFeedback::magnitude_error() const noexcept {
  return magnitude() - expected_magnitude;
}

CanonicalPose PoseFeedback::nearest_pose() const noexcept {
  return nearest_canonical_pose(accel_mean);
}

double PoseFeedback::nearest_pose_angle_rad() const noexcept {
  if (!valid()) return kNaN;
  return detail::angle_between(accel_mean, canonical_up(nearest_pose()));
}

double PoseFeedback::angle_rad() const noexcept {
  if (!valid()) return kNaN;
  return detail::angle_between(unit(accel_mean), required_up);
}

bool PoseFeedback::within_tolerance() const noexcept {
  return valid() && angle_rad() <= tolerance_rad;
}

PoseCorrection PoseFeedback::correction() const noexcept {
  if (!valid()) return nan_correction();
  return correction_of(accel_mean, required_up);
}

Vec3 PoseFeedback::axis_to_vertical_rad() const noexcept {
  if (!valid()) return Vec3::Constant(kNaN);
  const Vec3 u = unit(accel_mean);
  return Vec3(axis_angle(u, 0), axis_angle(u, 1), axis_angle(u, 2));
}

// ------------------------------------------------------------------ monitor

Result<PoseMonitor> PoseMonitor::create(const PoseMonitorOptions& options) {
  PoseMonitorOptions o = options;
  if (!(std::isfinite(o.window_s) && o.window_s > 0.0))
    return bad("window_s = " + num(o.window_s) + " must be finite and > 0");
  if (!nonneg(o.sample_rate_hz))
    return bad("sample_rate_hz = " + num(o.sample_rate_hz) +
               " must be finite and >= 0 (0: estimate from the timestamps)");
  std::size_t fixed_n = 0, cap = 0;
  if (o.sample_rate_hz > 0.0) {
    const double w = std::round(o.window_s * o.sample_rate_hz);
    if (w < 2.0)
      return bad("window_s * sample_rate_hz = " + num(o.window_s * o.sample_rate_hz) +
                 " gives fewer than 2 samples per window");
    if (w > kMaxCapacity)
      return bad("window_s * sample_rate_hz = " + num(w) + " samples exceeds the limit of " +
                 num(kMaxCapacity));
    fixed_n = static_cast<std::size_t>(w);
    cap = fixed_n;
  } else {
    if (!(std::isfinite(o.max_sample_rate_hz) && o.max_sample_rate_hz > 0.0))
      return bad("max_sample_rate_hz = " + num(o.max_sample_rate_hz) + " must be finite and > 0");
    const double c = std::ceil(o.window_s * o.max_sample_rate_hz) + 1.0;
    if (o.window_s * o.max_sample_rate_hz < 2.0)
      return bad("window_s * max_sample_rate_hz = " + num(o.window_s * o.max_sample_rate_hz) +
                 " gives fewer than 2 samples per window");
    if (c > kMaxCapacity)
      return bad("window_s * max_sample_rate_hz = " + num(c) + " samples exceeds the limit of " +
                 num(kMaxCapacity));
    cap = static_cast<std::size_t>(c);
  }
  if (!nonneg(o.still.accel_variance))
    return bad("still.accel_variance = " + num(o.still.accel_variance) +
               " must be finite and >= 0");
  if (!nonneg(o.still.gyro_variance))
    return bad("still.gyro_variance = " + num(o.still.gyro_variance) + " must be finite and >= 0");
  if (!nonneg(o.still.max_gyro_rate))
    return bad("still.max_gyro_rate = " + num(o.still.max_gyro_rate) +
               " must be finite and >= 0 (0: off)");
  if (!nonzero_finite(o.required_up))
    return bad("required_up " + detail::fmt_vec(o.required_up) +
               " is zero or not finite: it must be a direction");
  o.required_up = unit(o.required_up);
  if (!(std::isfinite(o.tolerance_rad) && o.tolerance_rad >= 0.0 && o.tolerance_rad <= kPi))
    return bad("tolerance_rad = " + num(o.tolerance_rad) + " must be in [0, pi]");
  const std::optional<TriadCalibration>* cals[2] = {&o.accel_calibration, &o.gyro_calibration};
  const char* cal_names[2] = {"accel_calibration", "gyro_calibration"};
  for (int i = 0; i < 2; ++i) {
    if (!*cals[i]) continue;
    if (!(*cals[i])->is_finite()) return bad(std::string(cal_names[i]) + " is not finite");
    if (detail::is_singular((*cals[i])->S))
      return bad(std::string(cal_names[i]) + ".S is singular");
  }
  if (!(std::isfinite(o.expected_magnitude) && o.expected_magnitude > 0.0))
    return bad("expected_magnitude = " + num(o.expected_magnitude) + " must be finite and > 0");
  if (!nonneg(o.spike_sigma))
    return bad("spike_sigma = " + num(o.spike_sigma) + " must be finite and >= 0 (0: off)");
  if (!nonneg(o.accel_full_scale))
    return bad("accel_full_scale = " + num(o.accel_full_scale) + " must be finite and >= 0 (0: off)");
  if (!nonneg(o.gyro_full_scale))
    return bad("gyro_full_scale = " + num(o.gyro_full_scale) + " must be finite and >= 0 (0: off)");

  PoseMonitor m;
  m.opt_ = std::move(o);
  m.cap_ = cap;
  m.fixed_n_ = fixed_n;
  m.ring_.resize(cap);
  m.spike_k2_ = m.opt_.spike_sigma * m.opt_.spike_sigma;
  m.dt_ = fixed_n > 0 ? 1.0 / m.opt_.sample_rate_hz : 0.0;
  m.floor_.head<3>().setConstant(1e-6 * m.opt_.still.accel_variance / 3.0);
  m.floor_.tail<3>().setConstant(1e-6 * m.opt_.still.gyro_variance / 3.0);
  m.reset();
  return m;
}

void PoseMonitor::clear_window() noexcept {
  head_ = 0;
  n_ = 0;
  spikes_ = saturated_ = gyro_count_ = 0;
  full_ = false;
  still_ = false;
  spike_ready_ = false;
}

void PoseMonitor::reset() noexcept {
  clear_window();
  pushes_ = 0;
  rejected_ = 0;
  fb_ = PoseFeedback{};
  fb_.required_up = opt_.required_up;
  fb_.tolerance_rad = opt_.tolerance_rad;
  fb_.expected_magnitude = opt_.expected_magnitude;
  fb_.sample_rate_hz = fixed_n_ > 0 ? opt_.sample_rate_hz : 0.0;
}

// Inlined into push_impl, its hot caller (it is private to this file).
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline void PoseMonitor::evict_oldest() noexcept {
  const Slot& s = ring_[head_];
  const Arr6 d = s.v - a_.ref;
  a_.s1 -= d;
  a_.s2 -= d.square();
  if (s.seq >= b_seq_) {
    const Arr6 e = s.v - b_.ref;
    b_.s1 -= e;
    b_.s2 -= e.square();
  }
  spikes_ -= s.flags & 1u;
  saturated_ -= (s.flags >> 1) & 1u;
  gyro_count_ -= (s.flags >> 2) & 1u;
  head_ = head_ + 1 == cap_ ? 0 : head_ + 1;
  --n_;
}

const PoseFeedback& PoseMonitor::push(const Sample& s) noexcept {
  return push_impl(s.t_s, s.accel, s.gyro ? &*s.gyro : nullptr);
}

const PoseFeedback& PoseMonitor::push(double t_s, const Vec3& accel) noexcept {
  return push_impl(t_s, accel, nullptr);
}

const PoseFeedback& PoseMonitor::push(double t_s, const Vec3& accel, const Vec3& gyro) noexcept {
  return push_impl(t_s, accel, &gyro);
}

const PoseFeedback& PoseMonitor::push_impl(double t_in, const Vec3& raw_a,
                                           const Vec3* raw_g) noexcept {
  const bool gyro_in = opt_.use_gyro && raw_g != nullptr;
  const bool fixed = fixed_n_ > 0;
  // x - x is 0 for a finite x and NaN otherwise: one test for all inputs.
  double nonfinite = (raw_a - raw_a).sum();
  if (gyro_in) nonfinite += (*raw_g - *raw_g).sum();
  if (!fixed) nonfinite += t_in - t_in;
  if (!(nonfinite == 0.0)) {
    ++rejected_;
    fb_.rejected_samples = rejected_;
    fb_.last_rejected = true;
    return fb_;
  }

  // Time base; in timestamp mode a long step or a step back restarts the window.
  double t;
  if (fixed) {
    t = static_cast<double>(pushes_) * dt_;
  } else {
    t = t_in;
    if (n_ > 0 && (t < t_last_ || t - t_last_ > opt_.window_s)) clear_window();
  }
  ++pushes_;
  t_last_ = t;

  // Calibrated values and raw-value flags.
  Arr6 x;
  x.head<3>() = (opt_.accel_calibration ? opt_.accel_calibration->apply(raw_a) : raw_a).array();
  std::uint8_t flags = 0;
  if (opt_.accel_full_scale > 0.0 && raw_a.cwiseAbs().maxCoeff() >= opt_.accel_full_scale)
    flags |= 2u;
  if (gyro_in) {
    x.tail<3>() =
        (opt_.gyro_calibration ? opt_.gyro_calibration->apply(*raw_g) : *raw_g).array();
    flags |= 4u;
    if (opt_.gyro_full_scale > 0.0 && raw_g->cwiseAbs().maxCoeff() >= opt_.gyro_full_scale)
      flags |= 2u;
  } else {
    x.tail<3>().setZero();
  }

  // Spike test against the window as the previous push left it (its mean
  // and limits k^2 max(var, floor) were computed there).
  if (spike_ready_ && n_ > 0) {
    const Arr6 dev2 = (x - mean_).square();
    const bool spike = gyro_in && spike_gyro_ ? (dev2 > spike_lim_).any()
                                              : (dev2.head<3>() > spike_lim_.head<3>()).any();
    if (spike) flags |= 1u;
  }

  // Samples leaving the window before this one joins. The usual case, one
  // sample out and one in, is fused into the single pass below.
  bool out_one = false;
  if (fixed) {
    out_one = n_ == fixed_n_;
  } else if (n_ > 0) {
    const double limit = opt_.window_s * (1.0 - 1e-9);
    if (t - ring_[head_].t >= limit) {
      full_ = true;
      out_one = true;
      const std::size_t second = head_ + 1 == cap_ ? 0 : head_ + 1;
      if (n_ > 1 && t - ring_[second].t >= limit) {
        while (n_ > 0 && t - ring_[head_].t >= limit) evict_oldest();
        out_one = false;
      }
    }
    if (!out_one && n_ == cap_) {
      full_ = true;  // buffer-bound
      out_one = true;
    }
  }
  if (out_one && ring_[head_].seq >= b_seq_) {  // the fresh sums hold it too (rare)
    evict_oldest();
    out_one = false;
  }
  if (n_ == 0) {
    a_.ref = b_.ref = x;
    a_.s1.setZero();
    a_.s2.setZero();
    b_.s1.setZero();
    b_.s2.setZero();
    b_seq_ = seq_;
  }

  // One pass: sums in and out, then the window statistics.
  const std::size_t n_new = out_one ? n_ : n_ + 1;
  if (n_new != inv_for_n_) {  // the reciprocals change only with the window length
    inv_for_n_ = n_new;
    inv_n_ = 1.0 / static_cast<double>(n_new);
    inv_nm1_ = n_new > 1 ? 1.0 / static_cast<double>(n_new - 1) : 0.0;
  }
  const Arr6 d = x - a_.ref;
  std::uint8_t old_flags = 0;
  if (out_one) {
    const Slot& o = ring_[head_];
    const Arr6 od = o.v - a_.ref;
    a_.s1 += d - od;
    a_.s2 += d.square() - od.square();
    old_flags = o.flags;
  } else {
    a_.s1 += d;
    a_.s2 += d.square();
  }
  const Arr6 e = x - b_.ref;
  b_.s1 += e;
  b_.s2 += e.square();
  const Arr6 md = a_.s1 * inv_n_;
  mean_ = a_.ref + md;
  const Arr6 var = ((a_.s2 - a_.s1 * md) * inv_nm1_).max(0.0);
  spike_lim_ = spike_k2_ * var.max(floor_);

  // The ring: the new sample takes the next slot (the evicted one when full).
  if (out_one) {
    head_ = head_ + 1 == cap_ ? 0 : head_ + 1;
    spikes_ -= old_flags & 1u;
    saturated_ -= (old_flags >> 1) & 1u;
    gyro_count_ -= (old_flags >> 2) & 1u;
  } else {
    ++n_;
  }
  std::size_t idx = head_ + n_ - 1;
  if (idx >= cap_) idx -= cap_;
  Slot& slot = ring_[idx];
  slot.v = x;
  slot.t = t;
  slot.seq = seq_++;
  slot.flags = flags;
  spikes_ += flags & 1u;
  saturated_ += (flags >> 1) & 1u;
  gyro_count_ += (flags >> 2) & 1u;
  if (fixed) full_ = n_ == fixed_n_;
  const Slot& oldest = ring_[head_];

  // The fresh sums cover exactly the window: they replace the drifting ones
  // (from the next push on; this push's statistics differ only by rounding).
  if (oldest.seq >= b_seq_) {
    a_ = b_;
    b_.ref = x;
    b_.s1.setZero();
    b_.s2.setZero();
    b_seq_ = seq_;
  }

  const bool has_gyro = opt_.use_gyro && gyro_count_ == n_;
  spike_ready_ = spike_k2_ > 0.0 && n_ >= kMinSpikeSamples;
  spike_gyro_ = has_gyro;
  const double acc_var = var.head<3>().sum();
  const double gyr_var = has_gyro ? var.tail<3>().sum() : 0.0;
  bool still = full_ && n_ >= 2 && acc_var <= opt_.still.accel_variance;
  if (still && has_gyro) {
    still = gyr_var <= opt_.still.gyro_variance;
    if (opt_.still.max_gyro_rate > 0.0)
      still = still && mean_.tail<3>().square().sum() <=
                           opt_.still.max_gyro_rate * opt_.still.max_gyro_rate;
  }
  if (still && !still_) still_since_s_ = oldest.t;
  still_ = still;

  PoseFeedback& f = fb_;
  f.t_s = t;
  f.window_samples = n_;
  f.window_full = full_;
  if (!fixed) {
    const double span = t - oldest.t;
    f.sample_rate_hz = n_ > 1 && span > 0.0 ? static_cast<double>(n_ - 1) / span : 0.0;
  }
  f.still = still;
  f.still_duration_s = still ? t - still_since_s_ : 0.0;
  f.accel_mean = mean_.head<3>().matrix();
  f.accel_variance = acc_var;
  f.has_gyro = has_gyro;
  f.gyro_mean = has_gyro ? Vec3(mean_.tail<3>().matrix()) : Vec3::Zero();
  f.gyro_variance = gyr_var;
  f.spikes = spikes_;
  f.saturated = saturated_;
  f.rejected_samples = rejected_;
  f.last_rejected = false;
  return f;
}

// ------------------------------------------------------------------ table level

namespace {

Status check_table_options(const TableLevelOptions& o) {
  if (!nonneg(o.tolerance_rad))
    return make_error(ErrorCode::invalid_argument,
                      "check_table_level: tolerance_rad = " + num(o.tolerance_rad) +
                          " must be finite and >= 0");
  if (!(std::isfinite(o.max_tilt_rad) && o.max_tilt_rad > 0.0 && o.max_tilt_rad <= kPi))
    return make_error(ErrorCode::invalid_argument,
                      "check_table_level: max_tilt_rad = " + num(o.max_tilt_rad) +
                          " must be in (0, pi]");
  return {};
}

// Unit reading of a reference sensor that must lie flat, +z up.
Result<Vec3> flat_reading(const Vec3& accel, const TableLevelOptions& o, const char* what) {
  if (!nonzero_finite(accel))
    return make_error(ErrorCode::invalid_argument, std::string("check_table_level: ") + what +
                                                       " " + detail::fmt_vec(accel) +
                                                       " is zero or not finite");
  const Vec3 u = unit(accel);
  const double tilt = axis_angle(u, 2);
  if (tilt > o.max_tilt_rad)
    return make_error(ErrorCode::degenerate,
                      std::string("check_table_level: ") + what + ": the reference sensor is not "
                          "lying flat with +z up: its +z axis is " + fmt("%.1f", tilt * kDegPerRad) +
                          " deg from the vertical (limit " +
                          fmt("%.1f", o.max_tilt_rad * kDegPerRad) + " deg; it looks " +
                          to_string(nearest_canonical_pose(u)) + ")");
  return u;
}

// Elevation of the x and y axes above the horizontal for unit up u.
double slope(const Vec3& u, int i) {
  const int j = (i + 1) % 3, k = (i + 2) % 3;
  return std::atan2(u(i), std::hypot(u(j), u(k)));
}

std::string axis_advice(double slope_rad, double tol, char axis) {
  const double deg = slope_rad * kDegPerRad;
  if (std::abs(slope_rad) <= tol) return std::string(1, axis) + " is level (" + fmt("%+.2f", deg) + " deg)";
  const char raise = slope_rad > 0.0 ? '-' : '+';
  return std::string("raise the ") + raise + axis + " side by " + fmt("%.2f", std::abs(deg)) +
         " deg (" + fmt("%.1f", std::tan(std::abs(slope_rad)) * 1000.0) + " mm per m)";
}

TableLevel table_from_up(const Vec3& u, const TableLevelOptions& o) {
  TableLevel t;
  t.up = u;
  t.tilt_rad = axis_angle(u, 2);
  t.roll_rad = std::atan2(u.y(), u.z());
  t.pitch_rad = std::atan2(-u.x(), std::hypot(u.y(), u.z()));
  t.x_slope_rad = slope(u, 0);
  t.y_slope_rad = slope(u, 1);
  t.tolerance_rad = o.tolerance_rad;
  const bool x_ok = std::abs(t.x_slope_rad) <= o.tolerance_rad;
  const bool y_ok = std::abs(t.y_slope_rad) <= o.tolerance_rad;
  t.level = x_ok && y_ok;
  t.raise_x = x_ok ? 0 : (t.x_slope_rad > 0.0 ? -1 : 1);
  t.raise_y = y_ok ? 0 : (t.y_slope_rad > 0.0 ? -1 : 1);
  if (t.level) {
    t.advice = "level within +/-" + fmt("%.2f", o.tolerance_rad * kDegPerRad) + " deg (x " +
               fmt("%+.2f", t.x_slope_rad * kDegPerRad) + " deg, y " +
               fmt("%+.2f", t.y_slope_rad * kDegPerRad) + " deg)";
  } else {
    t.advice = axis_advice(t.x_slope_rad, o.tolerance_rad, 'x') + "; " +
               axis_advice(t.y_slope_rad, o.tolerance_rad, 'y');
  }
  return t;
}

}  // namespace

Result<TableLevel> check_table_level(const Vec3& accel_mean, const TableLevelOptions& options) {
  if (auto st = check_table_options(options); !st) return st.error();
  auto u = flat_reading(accel_mean, options, "reading");
  if (!u) return u.error();
  return table_from_up(*u, options);
}

Result<TableLevel> check_table_level(const PoseFeedback& reference,
                                     const TableLevelOptions& options) {
  if (!reference.valid())
    return make_error(ErrorCode::invalid_argument,
                      "check_table_level: the reference sensor's window has no reading");
  if (!reference.still)
    return make_error(ErrorCode::degenerate,
                      "check_table_level: the reference sensor is not still (accelerometer "
                      "variance " + num(reference.accel_variance) +
                          (reference.window_full ? std::string() : std::string(", window not full")) +
                          "): wait until it rests");
  if (reference.abnormal())
    return make_error(ErrorCode::degenerate,
                      "check_table_level: the reference sensor's window holds " +
                          std::to_string(reference.spikes) + " spike(s) and " +
                          std::to_string(reference.saturated) + " saturated sample(s)");
  return check_table_level(reference.accel_mean, options);
}

Result<TableLevel> check_table_level_reversal(const Vec3& accel_first, const Vec3& accel_turned,
                                              const TableLevelOptions& options) {
  if (auto st = check_table_options(options); !st) return st.error();
  auto ua = flat_reading(accel_first, options, "first reading");
  if (!ua) return ua.error();
  auto ub = flat_reading(accel_turned, options, "turned reading");
  if (!ub) return ub.error();
  // Turning the sensor 180 deg about z negates the table's slopes it reads,
  // not its own offset.
  const double tx = 0.5 * (slope(*ua, 0) - slope(*ub, 0));
  const double ty = 0.5 * (slope(*ua, 1) - slope(*ub, 1));
  const double ox = 0.5 * (slope(*ua, 0) + slope(*ub, 0));
  const double oy = 0.5 * (slope(*ua, 1) + slope(*ub, 1));
  const double sx = std::sin(tx), sy = std::sin(ty);
  const Vec3 u(sx, sy, std::sqrt(std::max(0.0, 1.0 - sx * sx - sy * sy)));
  TableLevel t = table_from_up(unit(u), options);
  t.sensor_x_offset_rad = ox;
  t.sensor_y_offset_rad = oy;
  t.advice += "; the reference sensor itself reads x " + fmt("%+.2f", ox * kDegPerRad) +
              " deg, y " + fmt("%+.2f", oy * kDegPerRad) + " deg on a level table";
  return t;
}

}  // namespace imucal
