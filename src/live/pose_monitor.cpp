// Sliding-window pose monitor, the up-direction correction and the table level check.
#include "imucal/pose_monitor.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/numeric.hpp"
#include "core/pose_math.hpp"

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#endif

#if defined(__GNUC__)
#define IMUCAL_PM_INLINE __attribute__((always_inline)) inline
#define IMUCAL_PM_HOT __attribute__((hot))
#define IMUCAL_PM_UNLIKELY(x) __builtin_expect(!!(x), 0)
#else
#define IMUCAL_PM_INLINE inline
#define IMUCAL_PM_HOT
#define IMUCAL_PM_UNLIKELY(x) (x)
#endif

namespace imucal {
namespace {

using detail::axis_angle;
using detail::correction_of;
using detail::nan_correction;
using detail::nonzero_finite;
using detail::unit_vector;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Largest ring buffer create() accepts, samples.
constexpr double kMaxCapacity = 1e6;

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

// ------------------------------------------------------------------ options

StillThresholds StillThresholds::for_units(double accel_units_per_g, double gyro_units_per_dps) {
  StillThresholds t;
  const bool a_ok = std::isfinite(accel_units_per_g) && accel_units_per_g > 0.0;
  const bool g_ok = std::isfinite(gyro_units_per_dps) && gyro_units_per_dps > 0.0;
  t.accel_variance = a_ok ? kDefaultAccelVariance_g2 * accel_units_per_g * accel_units_per_g : kNaN;
  t.gyro_variance = g_ok ? kDefaultGyroVariance_dps2 * gyro_units_per_dps * gyro_units_per_dps
                         : kNaN;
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
  return valid() ? unit_vector(accel_mean) : Vec3::Constant(kNaN);
}

double PoseFeedback::magnitude() const noexcept {
  return window_samples > 0 ? accel_mean.norm() : kNaN;
}

double PoseFeedback::magnitude_error() const noexcept { return magnitude() - expected_magnitude; }

CanonicalPose PoseFeedback::nearest_pose() const noexcept {
  return nearest_canonical_pose(accel_mean);
}

double PoseFeedback::nearest_pose_angle_rad() const noexcept {
  if (!valid()) return kNaN;
  return detail::angle_between(accel_mean, canonical_up(nearest_pose()));
}

double PoseFeedback::angle_rad() const noexcept {
  if (!valid()) return kNaN;
  return detail::angle_between(unit_vector(accel_mean), required_up);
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
  const Vec3 u = unit_vector(accel_mean);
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
  o.required_up = unit_vector(o.required_up);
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
    return bad("accel_full_scale = " + num(o.accel_full_scale) +
               " must be finite and >= 0 (0: off)");
  if (!nonneg(o.gyro_full_scale))
    return bad("gyro_full_scale = " + num(o.gyro_full_scale) + " must be finite and >= 0 (0: off)");

  PoseMonitor m;
  m.opt_ = std::move(o);
  m.cap_ = cap;
  m.fixed_n_ = fixed_n;
  m.ring_.resize(cap);
  m.spike_k2_ = m.opt_.spike_sigma * m.opt_.spike_sigma;
  m.dt_ = fixed_n > 0 ? 1.0 / m.opt_.sample_rate_hz : 0.0;
  for (int c = 0; c < 3; ++c) {
    m.floor_[c] = 1e-6 * m.opt_.still.accel_variance / 3.0;
    m.floor_[c + 3] = 1e-6 * m.opt_.still.gyro_variance / 3.0;
  }
  m.reset();
  return m;
}

void PoseMonitor::clear_window() noexcept {
  head_ = 0;
  n_ = 0;
  b_n_ = 0;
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

// ------------------------------------------------------------------ monitor: the hot path
//
// The six channels (accel x, y, z, gyro x, y, z) are processed as three
// pairs (ax ay | az gx | gy gz), each pair one SSE2 register on x86-64 (a
// two-double struct elsewhere). Working on register pairs built directly
// from the inputs, instead of on a 6-double array written element-wise and
// read back in pairs, avoids a failed store-to-load forwarding (a stall of
// ~10+ cycles) in every push. The arithmetic is the same, operation for
// operation, as a plain per-channel loop.

namespace {

#if defined(__SSE2__) || defined(_M_X64)
struct Pair {
  __m128d v;
};
IMUCAL_PM_INLINE Pair load2(const double* p) noexcept { return {_mm_load_pd(p)}; }
IMUCAL_PM_INLINE Pair loadu2(const double* p) noexcept { return {_mm_loadu_pd(p)}; }
IMUCAL_PM_INLINE Pair set2(double lo, double hi) noexcept { return {_mm_set_pd(hi, lo)}; }
IMUCAL_PM_INLINE Pair zero2() noexcept { return {_mm_setzero_pd()}; }
IMUCAL_PM_INLINE void store2(double* p, Pair a) noexcept { _mm_store_pd(p, a.v); }
IMUCAL_PM_INLINE Pair operator+(Pair a, Pair b) noexcept { return {_mm_add_pd(a.v, b.v)}; }
IMUCAL_PM_INLINE Pair operator-(Pair a, Pair b) noexcept { return {_mm_sub_pd(a.v, b.v)}; }
IMUCAL_PM_INLINE Pair operator*(Pair a, Pair b) noexcept { return {_mm_mul_pd(a.v, b.v)}; }
// max(a, b) as `a > b ? a : b` per lane
// (MAXPD is exactly `a > b ? a : b` per lane.)
IMUCAL_PM_INLINE Pair max2(Pair a, Pair b) noexcept { return {_mm_max_pd(a.v, b.v)}; }
// Bit 0: lane 0 of a > b; bit 1: lane 1.
IMUCAL_PM_INLINE int gt_mask(Pair a, Pair b) noexcept {
  return _mm_movemask_pd(_mm_cmpgt_pd(a.v, b.v));
}
IMUCAL_PM_INLINE double lo(Pair a) noexcept { return _mm_cvtsd_f64(a.v); }
IMUCAL_PM_INLINE double hi(Pair a) noexcept { return _mm_cvtsd_f64(_mm_unpackhi_pd(a.v, a.v)); }
#else
struct Pair {
  double a, b;
};
IMUCAL_PM_INLINE Pair load2(const double* p) noexcept { return {p[0], p[1]}; }
IMUCAL_PM_INLINE Pair loadu2(const double* p) noexcept { return {p[0], p[1]}; }
IMUCAL_PM_INLINE Pair set2(double l, double h) noexcept { return {l, h}; }
IMUCAL_PM_INLINE Pair zero2() noexcept { return {0.0, 0.0}; }
IMUCAL_PM_INLINE void store2(double* p, Pair x) noexcept {
  p[0] = x.a;
  p[1] = x.b;
}
IMUCAL_PM_INLINE Pair operator+(Pair x, Pair y) noexcept { return {x.a + y.a, x.b + y.b}; }
IMUCAL_PM_INLINE Pair operator-(Pair x, Pair y) noexcept { return {x.a - y.a, x.b - y.b}; }
IMUCAL_PM_INLINE Pair operator*(Pair x, Pair y) noexcept { return {x.a * y.a, x.b * y.b}; }
IMUCAL_PM_INLINE Pair max2(Pair x, Pair y) noexcept {
  return {x.a > y.a ? x.a : y.a, x.b > y.b ? x.b : y.b};
}
IMUCAL_PM_INLINE int gt_mask(Pair x, Pair y) noexcept {
  return (x.a > y.a ? 1 : 0) | (x.b > y.b ? 2 : 0);
}
IMUCAL_PM_INLINE double lo(Pair x) noexcept { return x.a; }
IMUCAL_PM_INLINE double hi(Pair x) noexcept { return x.b; }
#endif

IMUCAL_PM_INLINE Pair splat2(double v) noexcept { return set2(v, v); }

}  // namespace

// Removes the oldest sample from the window (and from the fresh sums when
// they hold it). Used when more than one sample leaves (timestamp mode) and
// in the rare case that the fresh sums cover the whole window before a push.
void PoseMonitor::evict_oldest() noexcept {
  const Slot& s = ring_[head_];
  for (int c = 0; c < kCh; ++c) {
    const double d = s.v[c] - a_.ref[c];
    a_.s1[c] -= d;
    a_.s2[c] -= d * d;
  }
  if (b_n_ >= n_) {  // b_ holds the newest b_n_ samples: the oldest too
    for (int c = 0; c < kCh; ++c) {
      const double e = s.v[c] - b_.ref[c];
      b_.s1[c] -= e;
      b_.s2[c] -= e * e;
    }
    --b_n_;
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

IMUCAL_PM_HOT const PoseFeedback& PoseMonitor::push_impl(double t_in, const Vec3& raw_a,
                                                         const Vec3* raw_g) noexcept {
  const bool gyro_in = opt_.use_gyro && raw_g != nullptr;
  const bool fixed = fixed_n_ > 0;
  // x - x is 0 for a finite x and NaN otherwise: one test for all inputs.
  double nonfinite = (raw_a.x() - raw_a.x()) + (raw_a.y() - raw_a.y()) + (raw_a.z() - raw_a.z());
  if (gyro_in)
    nonfinite += (raw_g->x() - raw_g->x()) + (raw_g->y() - raw_g->y()) + (raw_g->z() - raw_g->z());
  if (!fixed) nonfinite += t_in - t_in;
  if (IMUCAL_PM_UNLIKELY(!(nonfinite == 0.0))) {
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

  // Calibrated values (pairs ax ay | az gx | gy gz) and raw-value flags.
  Pair x0, x1, x2;
  if (opt_.accel_calibration.has_value()) {
    const Vec3 a = opt_.accel_calibration->apply(raw_a);
    x0 = set2(a.x(), a.y());
    x1 = set2(a.z(), 0.0);
  } else {
    x0 = loadu2(raw_a.data());
    x1 = set2(raw_a.z(), 0.0);
  }
  std::uint32_t flags = 0;
  if (opt_.accel_full_scale > 0.0 && raw_a.cwiseAbs().maxCoeff() >= opt_.accel_full_scale)
    flags |= 2u;
  if (gyro_in) {
    if (opt_.gyro_calibration.has_value()) {
      const Vec3 g = opt_.gyro_calibration->apply(*raw_g);
      x1 = set2(lo(x1), g.x());
      x2 = set2(g.y(), g.z());
    } else {
      x1 = set2(lo(x1), raw_g->x());
      x2 = loadu2(raw_g->data() + 1);
    }
    flags |= 4u;
    if (opt_.gyro_full_scale > 0.0 && raw_g->cwiseAbs().maxCoeff() >= opt_.gyro_full_scale)
      flags |= 2u;
  } else {
    x2 = zero2();
  }

  // Spike test against the window as the previous push left it (its mean
  // and limits k^2 max(var, floor) were computed there).
  if (spike_ready_) {
    const Pair d0 = x0 - load2(mean_), d1 = x1 - load2(mean_ + 2), d2 = x2 - load2(mean_ + 4);
    const int m0 = gt_mask(d0 * d0, load2(lim_));
    const int m1 = gt_mask(d1 * d1, load2(lim_ + 2));
    // Lane 1 of pair 1 and pair 2 are gyroscope channels: tested only when
    // this sample and the whole window have one.
    const int m = gyro_in && spike_gyro_ ? (m0 | m1 | gt_mask(d2 * d2, load2(lim_ + 4)))
                                         : (m0 | (m1 & 1));
    if (m != 0) flags |= 1u;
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
  if (IMUCAL_PM_UNLIKELY(out_one && b_n_ >= n_)) {  // the fresh sums hold it too (rare)
    evict_oldest();
    out_one = false;
  }
  if (IMUCAL_PM_UNLIKELY(n_ == 0)) {
    store2(a_.ref, x0);
    store2(a_.ref + 2, x1);
    store2(a_.ref + 4, x2);
    for (int c = 0; c < kCh; ++c) {
      b_.ref[c] = a_.ref[c];
      a_.s1[c] = a_.s2[c] = b_.s1[c] = b_.s2[c] = 0.0;
    }
    b_n_ = 0;
  }

  // One pass: the sums in and out, then the window statistics.
  const std::size_t n_new = out_one ? n_ : n_ + 1;
  if (n_new != inv_for_n_) {  // the reciprocals change only with the window length
    inv_for_n_ = n_new;
    inv_n_ = 1.0 / static_cast<double>(n_new);
    inv_nm1_ = n_new > 1 ? 1.0 / static_cast<double>(n_new - 1) : 0.0;
  }
  Slot* const ring = ring_.data();
  const Slot& o = ring[head_];
  const Pair inv_n = splat2(inv_n_), inv_nm1 = splat2(inv_nm1_), k2 = splat2(spike_k2_);
  Pair var[3], mean[3];
  const Pair xs[3] = {x0, x1, x2};
  for (int p = 0; p < 3; ++p) {
    const int c = 2 * p;
    const Pair ref = load2(a_.ref + c);
    const Pair d = xs[p] - ref;
    Pair s1 = load2(a_.s1 + c), s2 = load2(a_.s2 + c);
    if (out_one) {
      const Pair od = load2(o.v + c) - ref;
      s1 = s1 + (d - od);
      s2 = s2 + (d * d - od * od);
    } else {
      s1 = s1 + d;
      s2 = s2 + d * d;
    }
    store2(a_.s1 + c, s1);
    store2(a_.s2 + c, s2);
    const Pair e = xs[p] - load2(b_.ref + c);
    store2(b_.s1 + c, load2(b_.s1 + c) + e);
    store2(b_.s2 + c, load2(b_.s2 + c) + e * e);
    const Pair md = s1 * inv_n;
    mean[p] = ref + md;
    store2(mean_ + c, mean[p]);
    const Pair v = max2((s2 - s1 * md) * inv_nm1, zero2());
    var[p] = v;
    store2(lim_ + c, k2 * max2(v, load2(floor_ + c)));
  }
  ++b_n_;

  // The ring: the new sample takes the next slot (the evicted one when full).
  if (out_one) {
    const std::uint32_t old_flags = o.flags;
    head_ = head_ + 1 == cap_ ? 0 : head_ + 1;
    spikes_ -= old_flags & 1u;
    saturated_ -= (old_flags >> 1) & 1u;
    gyro_count_ -= (old_flags >> 2) & 1u;
  } else {
    ++n_;
  }
  std::size_t idx = head_ + n_ - 1;
  if (idx >= cap_) idx -= cap_;
  Slot& slot = ring[idx];
  store2(slot.v, x0);
  store2(slot.v + 2, x1);
  store2(slot.v + 4, x2);
  slot.t = t;
  slot.flags = flags;
  spikes_ += flags & 1u;
  saturated_ += (flags >> 1) & 1u;
  gyro_count_ += (flags >> 2) & 1u;
  if (fixed) full_ = n_ == fixed_n_;
  const double oldest_t = ring[head_].t;

  // The fresh sums cover exactly the window: they replace the drifting ones
  // (from the next push on; this push's statistics differ only by rounding)
  // and restart from this sample as reference (about once per window).
  if (IMUCAL_PM_UNLIKELY(b_n_ >= n_)) {
    a_ = b_;
    store2(b_.ref, x0);
    store2(b_.ref + 2, x1);
    store2(b_.ref + 4, x2);
    for (int c = 0; c < kCh; ++c) b_.s1[c] = b_.s2[c] = 0.0;
    b_n_ = 0;
  }

  const bool has_gyro = opt_.use_gyro && gyro_count_ == n_;
  spike_ready_ = spike_k2_ > 0.0 && n_ >= kMinSpikeSamples;
  spike_gyro_ = has_gyro;
  const double acc_var = lo(var[0]) + hi(var[0]) + lo(var[1]);
  const double gyr_var = has_gyro ? hi(var[1]) + lo(var[2]) + hi(var[2]) : 0.0;
  bool still = full_ && n_ >= 2 && acc_var <= opt_.still.accel_variance;
  if (still && has_gyro) {
    still = gyr_var <= opt_.still.gyro_variance;
    if (opt_.still.max_gyro_rate > 0.0)
      still = still && mean_[3] * mean_[3] + mean_[4] * mean_[4] + mean_[5] * mean_[5] <=
                           opt_.still.max_gyro_rate * opt_.still.max_gyro_rate;
  }
  if (still && !still_) still_since_s_ = oldest_t;
  still_ = still;

  PoseFeedback& f = fb_;
  f.t_s = t;
  f.window_samples = n_;
  f.window_full = full_;
  if (!fixed) {
    const double span = t - oldest_t;
    f.sample_rate_hz = n_ > 1 && span > 0.0 ? static_cast<double>(n_ - 1) / span : 0.0;
  }
  f.still = still;
  f.still_duration_s = still ? t - still_since_s_ : 0.0;
  f.accel_mean = Vec3(lo(mean[0]), hi(mean[0]), lo(mean[1]));
  f.accel_variance = acc_var;
  f.has_gyro = has_gyro;
  f.gyro_mean = has_gyro ? Vec3(hi(mean[1]), lo(mean[2]), hi(mean[2])) : Vec3::Zero();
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
    return make_error(
        ErrorCode::invalid_argument,
        "check_table_level: tolerance_rad = " + num(o.tolerance_rad) + " must be finite and >= 0");
  if (!(std::isfinite(o.max_tilt_rad) && o.max_tilt_rad > 0.0 && o.max_tilt_rad <= kPi))
    return make_error(ErrorCode::invalid_argument, "check_table_level: max_tilt_rad = " +
                                                       num(o.max_tilt_rad) + " must be in (0, pi]");
  return {};
}

// Unit reading of a reference sensor that must lie flat, +Z up.
Result<Vec3> flat_reading(const Vec3& accel, const TableLevelOptions& o, const char* what) {
  if (!nonzero_finite(accel))
    return make_error(ErrorCode::invalid_argument, std::string("check_table_level: ") + what + " " +
                                                       detail::fmt_vec(accel) +
                                                       " is zero or not finite");
  const Vec3 u = unit_vector(accel);
  const double tilt = axis_angle(u, 2);
  if (tilt > o.max_tilt_rad)
    return make_error(ErrorCode::degenerate,
                      std::string("check_table_level: ") + what +
                          ": the reference sensor is not "
                          "lying flat with +Z up: its +z axis is " +
                          fmt("%.1f", tilt * kDegPerRad) + " deg from the vertical (limit " +
                          fmt("%.1f", o.max_tilt_rad * kDegPerRad) + " deg; it looks " +
                          to_string(nearest_canonical_pose(u)) + ")");
  return u;
}

// Elevation of the x and y axes above the horizontal for unit up u.
double slope(const Vec3& u, int i) {
  const int j = (i + 1) % 3, k = (i + 2) % 3;
  return std::atan2(u(i), std::hypot(u(j), u(k)));
}

/// What to do about axis i's slope; the sides are named by axis_name() ("+x", "-y").
std::string axis_advice(double slope_rad, double tol, int i) {
  const double deg = slope_rad * kDegPerRad;
  const char* letter = axis_name(static_cast<CanonicalPose>(2 * i)) + 1;  // "x" of "+x"
  if (std::abs(slope_rad) <= tol)
    return std::string(letter) + " is level (" + fmt("%+.2f", deg) + " deg)";
  // The low side is raised: -x when +x points up (positive slope), +x otherwise.
  const char* side = axis_name(static_cast<CanonicalPose>(2 * i + (slope_rad > 0.0 ? 1 : 0)));
  return std::string("raise the ") + side + " side by " + fmt("%.2f", std::abs(deg)) + " deg (" +
         fmt("%.1f", std::tan(std::abs(slope_rad)) * 1000.0) + " mm per m)";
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
    t.advice = axis_advice(t.x_slope_rad, o.tolerance_rad, 0) + "; " +
               axis_advice(t.y_slope_rad, o.tolerance_rad, 1);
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
    return make_error(
        ErrorCode::degenerate,
        "check_table_level: the reference sensor is not still (accelerometer "
        "variance " +
            num(reference.accel_variance) +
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
  TableLevel t = table_from_up(unit_vector(u), options);
  t.sensor_x_offset_rad = ox;
  t.sensor_y_offset_rad = oy;
  t.advice += "; the reference sensor itself reads x " + fmt("%+.2f", ox * kDegPerRad) +
              " deg, y " + fmt("%+.2f", oy * kDegPerRad) + " deg on a level table";
  return t;
}

}  // namespace imucal
