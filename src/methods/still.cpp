// Still-interval detection (see include/imucal/still.hpp for the method).
#include "imucal/still.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <tuple>
#include <utility>

#include "core/error.hpp"

namespace imucal {

namespace {

constexpr const char* kFn = "detect_still";

Error bad(const std::string& what) {
  return make_error(ErrorCode::invalid_argument, std::string(kFn) + ": " + what);
}

std::string num(double v, int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

/// Time steps longer than this many median periods cut still intervals.
constexpr double kGapFactor = 2.5;

bool nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

/// Checks that a channel is finite; returns the error message or "".
std::string nonfinite(const std::vector<Vec3>& x, const char* name) {
  static const char* const axes[] = {"x", "y", "z"};
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(x[i][a]))
        return std::string(name) + "[" + std::to_string(i) + "]." + axes[a] + " is not finite (" +
               num(x[i][a]) + ")";
  return {};
}

/// Sum of the three per-axis unbiased variances of every window of w
/// samples: element s covers samples [s, s + w). Running sums, restarted
/// every w steps around the window's first sample as reference (no
/// cancellation of large offsets, no drift of the sums). O(N).
std::vector<double> window_variance(const std::vector<Vec3>& x, std::size_t w) {
  const std::size_t m = x.size() - w + 1;
  std::vector<double> v(m);
  Eigen::Array3d ref = Eigen::Array3d::Zero(), s1 = Eigen::Array3d::Zero(),
                 s2 = Eigen::Array3d::Zero();
  const double wd = static_cast<double>(w);
  for (std::size_t s = 0; s < m; ++s) {
    if (s % w == 0) {
      ref = x[s].array();
      s1.setZero();
      s2.setZero();
      for (std::size_t j = s; j < s + w; ++j) {
        const Eigen::Array3d d = x[j].array() - ref;
        s1 += d;
        s2 += d * d;
      }
    } else {
      const Eigen::Array3d d_old = x[s - 1].array() - ref;
      const Eigen::Array3d d_new = x[s + w - 1].array() - ref;
      s1 += d_new - d_old;
      s2 += d_new * d_new - d_old * d_old;
    }
    v[s] = ((s2 - s1 * s1 / wd) / (wd - 1.0)).max(0.0).sum();
  }
  return v;
}

/// Sum of the per-axis unbiased variances of samples [begin, end) (two-pass).
double block_variance(const std::vector<Vec3>& x, std::size_t begin, std::size_t end) {
  Vec3 mean = Vec3::Zero();
  for (std::size_t j = begin; j < end; ++j) mean += x[j];
  mean /= static_cast<double>(end - begin);
  double ss = 0.0;
  for (std::size_t j = begin; j < end; ++j) ss += (x[j] - mean).squaredNorm();
  return ss / static_cast<double>(end - begin - 1);
}

/// Mean and per-axis standard deviation (n - 1) of samples [begin, end).
std::pair<Vec3, Vec3> mean_std(const std::vector<Vec3>& x, std::size_t begin, std::size_t end) {
  const double n = static_cast<double>(end - begin);
  Vec3 mean = Vec3::Zero();
  for (std::size_t j = begin; j < end; ++j) mean += x[j];
  mean /= n;
  Vec3 ss = Vec3::Zero();
  for (std::size_t j = begin; j < end; ++j) ss += (x[j] - mean).cwiseAbs2();
  const Vec3 sd = n > 1.0 ? Vec3((ss / (n - 1.0)).cwiseSqrt()) : Vec3::Zero();
  return {mean, sd};
}

/// The smallest variance floor: (1e-7 * range)^2, with range the largest
/// per-axis max - min of the channel. It only matters for noise-free data,
/// whose still windows have variances at the level of rounding errors.
double absolute_floor(const std::vector<Vec3>& x) {
  Vec3 lo = x.front(), hi = x.front();
  for (const Vec3& v : x) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double range = (hi - lo).maxCoeff();
  return std::max(1e-14 * range * range, std::numeric_limits<double>::min());
}

/// A threshold and the words that say how it was found.
struct Threshold {
  double value = 0.0;
  std::string kind;    ///< "user", "initial still period a–b s", "noise floor"
  std::string detail;  ///< e.g. "3 x variance 1.6e-05 of 1000 samples"; may be empty
};

/// Median (or, when that is 0, mean) of the window variances at most
/// `bound`; sets *count to how many there are (>= 1 when bound >= min v).
double cluster_level(const std::vector<double>& v, double bound, std::vector<double>& scratch,
                     std::size_t* count, bool* used_mean) {
  scratch.clear();
  for (double e : v)
    if (e <= bound) scratch.push_back(e);
  *count = scratch.size();
  *used_mean = false;
  if (scratch.empty()) return 0.0;
  const std::size_t mid = scratch.size() / 2;
  std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(mid),
                   scratch.end());
  double level = scratch[mid];
  if (level <= 0.0) {  // quantised data: most quiet windows have zero variance
    double sum = 0.0;
    for (double e : scratch) sum += e;
    level = sum / static_cast<double>(scratch.size());
    *used_mean = true;
  }
  return level;
}

/// The automatic rule: k times the noise floor, the median variance of the
/// cluster of quiet windows. The cluster is seeded with the windows at most
/// 10 times the 1st percentile, then narrowed to the windows at most
/// `spread` times the current floor until the floor settles (slowly moving
/// windows, just above the noise, drop out; still windows stay in, as their
/// variance rarely exceeds `spread` times its median).
Threshold noise_floor_threshold(const std::vector<double>& v, const std::vector<Vec3>& x, double k,
                                double spread) {
  std::vector<double> scratch = v;
  const std::size_t m = scratch.size();
  const std::size_t i1 = (m - 1) / 100;
  std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(i1),
                   scratch.end());
  double seed = scratch[i1];
  if (seed <= 0.0) {  // quantised data: many windows of zero variance
    double smallest_positive = std::numeric_limits<double>::infinity();
    for (double e : v)
      if (e > 0.0) smallest_positive = std::min(smallest_positive, e);
    seed = std::isfinite(smallest_positive) ? smallest_positive : 0.0;
  }
  std::size_t n = 0;
  bool used_mean = false;
  double floor = cluster_level(v, 10.0 * seed, scratch, &n, &used_mean);
  for (int iter = 0; iter < 50 && floor > 0.0 && !used_mean; ++iter) {
    std::size_t n_next = 0;
    bool mean_next = false;
    const double next = cluster_level(v, spread * floor, scratch, &n_next, &mean_next);
    if (!(next > 0.0) || mean_next) break;
    const bool settled = std::abs(next - floor) <= 1e-6 * floor;
    floor = next;
    n = n_next;
    if (settled) break;
  }
  Threshold t;
  t.kind = "noise floor";
  const double pct = 100.0 * static_cast<double>(n) / static_cast<double>(m);
  const double min_floor = absolute_floor(x);
  if (floor > min_floor) {
    t.value = k * floor;
    t.detail = num(k, 4) + " x " + (used_mean ? "mean" : "median") + " window variance " +
               num(floor, 4) + " of the quietest " + num(pct, 3) + " % of windows";
  } else {
    t.value = k * min_floor;
    t.detail = "noise-free data: " + num(k, 4) + " x (1e-7 x range)^2";
  }
  return t;
}

/// Chooses one channel's threshold by the precedence rules of still.hpp.
Threshold choose_threshold(double user, std::size_t n_init, const std::string& init_kind,
                           const std::vector<double>& window_var, const std::vector<Vec3>& x,
                           double k, double spread) {
  Threshold t;
  if (user > 0.0) {
    t.value = user;
    t.kind = "user";
    return t;
  }
  if (n_init > 0) {
    const double var = block_variance(x, 0, n_init);
    t.kind = init_kind;
    const double min_floor = absolute_floor(x);
    if (var > min_floor) {
      t.value = k * var;
      t.detail =
          num(k, 4) + " x variance " + num(var, 4) + " of " + std::to_string(n_init) + " samples";
    } else {
      t.value = k * min_floor;
      t.detail = "noise-free period: " + num(k, 4) + " x (1e-7 x range)^2";
    }
    return t;
  }
  return noise_floor_threshold(window_var, x, k, spread);
}

std::string describe(const Threshold& t) {
  return t.detail.empty() ? t.kind : t.kind + " (" + t.detail + ")";
}

/// First sample of [begin, end) farther than `sigmas` standard deviations
/// from the mean on some axis; "" when none.
std::string find_spike(const std::vector<Vec3>& x, const Vec3& mean, const Vec3& sd, std::size_t j,
                       double sigmas, char prefix) {
  for (int a = 0; a < 3; ++a) {
    if (!(sd[a] > 0.0)) continue;
    const double dev = std::abs(x[j][a] - mean[a]) / sd[a];
    if (dev > sigmas)
      return "spike at sample " + std::to_string(j) + " (" + prefix + static_cast<char>('x' + a) +
             " = " + num(x[j][a]) + ", " + num(dev, 3) + " sigma from the interval mean " +
             num(mean[a]) + ")";
  }
  return {};
}

// ------------------------------------------------------------------ detect_still's steps

/// Step 1: the options' domains.
Status check_still_options(const StillOptions& opt) {
  if (!std::isfinite(opt.window_s) || opt.window_s <= 0.0)
    return detail::fail(ErrorCode::invalid_argument, kFn, "window_s = %g must be finite and > 0",
                        opt.window_s);
  const std::pair<const char*, double> nonneg_options[] = {
      {"min_duration_s", opt.min_duration_s},
      {"accel_threshold", opt.accel_threshold},
      {"gyro_threshold", opt.gyro_threshold},
      {"init_still_s", opt.init_still_s},
      {"threshold_factor", opt.threshold_factor},
      {"accel_full_scale", opt.accel_full_scale},
      {"spike_sigma", opt.spike_sigma}};
  for (const auto& [name, v] : nonneg_options)
    if (!nonneg(v))
      return detail::fail(ErrorCode::invalid_argument, kFn, "%s = %g must be finite and >= 0", name,
                          v);
  return {};
}

/// Step 2: the recording (lengths, finite values, Recording::validate()).
Status check_still_recording(const Recording& rec) {
  const std::size_t N = rec.size();
  if (N < 2) return bad("the recording has " + std::to_string(N) + " sample(s); need at least 2");
  if (rec.accel.size() != N)
    return bad("accel has " + std::to_string(rec.accel.size()) + " samples, t_s has " +
               std::to_string(N));
  if (rec.has_gyro() && rec.gyro.size() != N)
    return bad("gyro has " + std::to_string(rec.gyro.size()) + " samples, t_s has " +
               std::to_string(N));
  for (std::size_t i = 0; i < N; ++i)
    if (!std::isfinite(rec.t_s[i]))
      return bad("t_s[" + std::to_string(i) + "] is not finite (" + num(rec.t_s[i]) + ")");
  if (auto p = nonfinite(rec.accel, "accel"); !p.empty()) return bad(p);
  if (auto p = nonfinite(rec.gyro, "gyro"); !p.empty()) return bad(p);
  if (Status st = rec.validate(); !st.ok()) return bad(st.error().message);
  return {};
}

/// What the window steps work with: rate, window, gaps, threshold factor and
/// the initial still period.
struct StillWindows {
  double rate = 0.0;             ///< sample rate, Hz
  std::size_t w = 0;             ///< window length, samples
  double spread = 1.0;           ///< upper bound of still window variances over their mean
  double k = 3.0;                ///< threshold factor
  std::size_t n_init = 0;        ///< samples of the initial still period (0 = none)
  std::string init_kind;         ///< its description, as a threshold kind
  std::vector<char> gap_before;  ///< 1 where a gap precedes the sample
};

/// Step 3: the sample rate and gaps, the window length, the threshold factor and
/// the initial still period.
Result<StillWindows> plan_still_windows(const Recording& rec, const StillOptions& opt) {
  const std::size_t N = rec.size();
  StillWindows p;
  // Gaps longer than 2.5 periods (two or more missing samples) cut
  // intervals; shorter steps are timestamp jitter or a single lost sample.
  auto timing = rec.timing(kGapFactor);
  if (!timing.ok()) return bad(timing.error().message);
  p.rate = timing->sample_rate_hz;
  const double rate = p.rate;
  if (!std::isfinite(rate) || rate <= 0.0)
    return bad("cannot estimate the sample rate from the timestamps (" + num(rate) + " Hz)");

  const double w_d = std::round(opt.window_s * rate);
  if (w_d < 2.0)
    return bad("window_s = " + num(opt.window_s) + " s is " + num(w_d) + " sample(s) at " +
               num(rate) + " Hz; need at least 2 samples per window");
  if (w_d > static_cast<double>(N))
    return bad("the recording is too short: " + std::to_string(N) + " samples (" +
               num(static_cast<double>(N) / rate) + " s) is shorter than one window of " +
               num(w_d) + " samples (window_s = " + num(opt.window_s) + " s)");
  p.w = static_cast<std::size_t>(w_d);

  // Still noise: the window variance (sum of 3 axes) is about chi-square
  // with 3(w-1) degrees of freedom over its mean; `spread` bounds it from
  // above (6 standard deviations).
  p.spread = 1.0 + 6.0 * std::sqrt(2.0 / (3.0 * (w_d - 1.0)));
  p.k = opt.threshold_factor > 0.0 ? opt.threshold_factor : std::max(3.0, p.spread);

  // Initial still period: the samples within init_still_s of the first one.
  if (opt.init_still_s > 0.0) {
    const double span_s = rec.t_s.back() - rec.t_s.front() + 1.0 / rate;
    if (opt.init_still_s > span_s)
      return bad("init_still_s = " + num(opt.init_still_s) + " s is longer than the recording (" +
                 num(span_s) + " s)");
    const double t_end = rec.t_s.front() + opt.init_still_s;
    while (p.n_init < N && rec.t_s[p.n_init] < t_end) ++p.n_init;
    if (p.n_init < p.w)
      return bad("init_still_s = " + num(opt.init_still_s) + " s holds " +
                 std::to_string(p.n_init) + " samples, fewer than one window (" +
                 std::to_string(p.w) + " samples)");
    p.init_kind = "initial still period 0\u2013" + num(opt.init_still_s) + " s";
  }

  p.gap_before.assign(N, 0);
  for (const TimeGap& g : timing->gaps)
    if (g.index < N) p.gap_before[g.index] = 1;
  return p;
}

/// Step 4's description of the thresholds, for StillDetection::threshold_source.
std::string threshold_source(const Threshold& ta, const Threshold& tg, bool use_gyro) {
  if (!use_gyro) return describe(ta);
  if (ta.kind == tg.kind)
    return ta.detail.empty() && tg.detail.empty()
               ? ta.kind
               : ta.kind + " (accel " + ta.detail + "; gyro " + tg.detail + ")";
  return "accel: " + describe(ta) + "; gyro: " + describe(tg);
}

/// Step 5, per still run [b, e): the interval with its statistics, rejected when it
/// saturates or holds a spike; runs shorter than `min_n` samples are dropped.
void add_still_run(const Recording& rec, const StillOptions& opt, bool use_gyro, double min_n,
                   std::size_t b, std::size_t e, StillDetection& det) {
  if (static_cast<double>(e - b) < min_n) return;
  std::string reason;
  if (opt.accel_full_scale > 0.0) {
    for (std::size_t j = b; j < e && reason.empty(); ++j)
      for (int a = 0; a < 3; ++a)
        if (std::abs(rec.accel[j][a]) >= opt.accel_full_scale) {
          reason = "saturated at sample " + std::to_string(j) + " (a" + static_cast<char>('x' + a) +
                   " = " + num(rec.accel[j][a]) + ")";
          break;
        }
  }
  StillInterval iv;
  iv.begin = b;
  iv.end = e;
  iv.t_begin_s = rec.t_s[b];
  iv.t_end_s = rec.t_s[e - 1];
  std::tie(iv.accel_mean, iv.accel_std) = mean_std(rec.accel, b, e);
  if (rec.has_gyro()) {
    auto [gm, gs] = mean_std(rec.gyro, b, e);
    iv.gyro_mean = gm;
    iv.gyro_std = gs;
  }
  if (reason.empty() && opt.spike_sigma > 0.0) {
    for (std::size_t j = b; j < e && reason.empty(); ++j) {
      reason = find_spike(rec.accel, iv.accel_mean, iv.accel_std, j, opt.spike_sigma, 'a');
      if (reason.empty() && use_gyro)
        reason = find_spike(rec.gyro, *iv.gyro_mean, *iv.gyro_std, j, opt.spike_sigma, 'g');
    }
  }
  if (reason.empty())
    det.intervals.push_back(std::move(iv));
  else
    det.rejected.push_back({b, e, std::move(reason)});
}

}  // namespace

Result<StillDetection> detect_still(const Recording& rec, const StillOptions& opt) {
  // ---- options, recording -----------------------------------------------
  if (auto st = check_still_options(opt); !st) return st.error();
  if (auto st = check_still_recording(rec); !st) return st.error();
  auto plan = plan_still_windows(rec, opt);
  if (!plan) return plan.error();
  const StillWindows& p = *plan;
  const std::size_t N = rec.size();
  const std::size_t w = p.w;
  const bool use_gyro = opt.use_gyro && rec.has_gyro();

  // ---- window variances and thresholds ----------------------------------
  const std::vector<double> va = window_variance(rec.accel, w);
  std::vector<double> vg;
  if (use_gyro) vg = window_variance(rec.gyro, w);

  const Threshold ta =
      choose_threshold(opt.accel_threshold, p.n_init, p.init_kind, va, rec.accel, p.k, p.spread);
  Threshold tg;
  if (use_gyro)
    tg = choose_threshold(opt.gyro_threshold, p.n_init, p.init_kind, vg, rec.gyro, p.k, p.spread);

  StillDetection det;
  det.sample_rate_hz = p.rate;
  det.window_samples = w;
  det.accel_threshold = ta.value;
  det.gyro_threshold = use_gyro ? tg.value : 0.0;
  det.threshold_source = threshold_source(ta, tg, use_gyro);

  // ---- still samples, runs, intervals -----------------------------------
  const std::size_t m = va.size();  // window positions
  const std::size_t half = (w - 1) / 2;
  auto window_of = [&](std::size_t i) { return i < half ? 0 : std::min(i - half, m - 1); };
  auto is_still = [&](std::size_t i) {
    const std::size_t s = window_of(i);
    return va[s] < ta.value && (!use_gyro || vg[s] < tg.value);
  };

  const double min_n_d = std::max(1.0, std::round(opt.min_duration_s * p.rate));
  bool in_run = false;
  std::size_t run_begin = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const bool still = is_still(i);
    if (in_run && (!still || p.gap_before[i])) {
      add_still_run(rec, opt, use_gyro, min_n_d, run_begin, i, det);
      in_run = false;
    }
    if (still && !in_run) {
      in_run = true;
      run_begin = i;
    }
  }
  if (in_run) add_still_run(rec, opt, use_gyro, min_n_d, run_begin, N, det);

  return Result<StillDetection>(std::move(det));
}

Vec3 pose_reference_zero(const std::vector<StillInterval>& iv) {
  const std::size_t n = iv.size();
  if (n < 2) return Vec3::Zero();
  Vec3 lo = iv[0].accel_mean, hi = iv[0].accel_mean;
  double noise = 0.0;
  for (const StillInterval& s : iv) {
    if (!s.accel_mean.allFinite()) return Vec3::Zero();
    lo = lo.cwiseMin(s.accel_mean);
    hi = hi.cwiseMax(s.accel_mean);
    if (s.accel_std.allFinite()) noise = std::max(noise, s.accel_std.norm());
  }
  const double spread = (hi - lo).maxCoeff();
  // A single pose (means within their noise): no zero to estimate.
  if (!(spread > 10.0 * noise) || !(spread > 0.0)) return Vec3::Zero();
  // Poses: greedy clusters of means within spread / 4 of the cluster's first.
  std::vector<Vec3> first, sum;
  std::vector<double> count;
  for (const StillInterval& s : iv) {
    std::size_t c = 0;
    while (c < first.size() && (s.accel_mean - first[c]).norm() > 0.25 * spread) ++c;
    if (c == first.size()) {
      first.push_back(s.accel_mean);
      sum.push_back(Vec3::Zero());
      count.push_back(0.0);
    }
    sum[c] += s.accel_mean;
    count[c] += 1.0;
  }
  const std::size_t k = first.size();
  if (k < 3) return Vec3::Zero();  // two poses do not fix a zero
  Vec3 zero;
  std::vector<double> v(k);
  for (int a = 0; a < 3; ++a) {
    for (std::size_t c = 0; c < k; ++c) v[c] = sum[c](a) / count[c];
    std::sort(v.begin(), v.end());
    zero(a) = k % 2 ? v[k / 2] : 0.5 * (v[k / 2 - 1] + v[k / 2]);
  }
  return zero.norm() > spread ? zero : Vec3::Zero();
}

}  // namespace imucal
