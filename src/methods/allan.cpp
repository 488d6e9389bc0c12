// Allan deviation from cumulative sums, the noise model read from its slope
// regions, and the Kalibr imu.yaml text (see include/imucal/allan.hpp).
#include "imucal/allan.hpp"

#include <Eigen/Core>
#include <algorithm>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#if defined(__linux__)
#include <sys/mman.h>
#endif
#include <sstream>

#include "imucal/types.hpp"

namespace imucal {
namespace {

std::string fmt(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

std::vector<std::size_t> cluster_sizes(AllanTaus taus, std::size_t max_m) {
  std::vector<std::size_t> ms;
  switch (taus) {
    case AllanTaus::all:
      for (std::size_t m = 1; m <= max_m; ++m) ms.push_back(m);
      break;
    case AllanTaus::decade:
      for (std::size_t m = 1; m <= max_m; m *= 10) {
        ms.push_back(m);
        if (m > max_m / 10) break;
      }
      break;
    case AllanTaus::octave:
    default:
      for (std::size_t m = 1; m <= max_m; m *= 2) {
        ms.push_back(m);
        if (m > max_m / 2) break;
      }
      break;
  }
  return ms;
}

// Sum over k = 0, step, 2 step, ... (count terms) of (X[k+2m] - 2 X[k+m] + X[k])^2.
double second_difference_sum(const double* x, std::size_t m, std::size_t count, std::size_t step) {
  if (step == 1) {
    using Map = Eigen::Map<const Eigen::ArrayXd>;
    const auto len = static_cast<Eigen::Index>(count);
    const Map a0(x, len), a1(x + m, len), a2(x + 2 * m, len);
    return ((a2 - 2.0 * a1) + a0).square().sum();
  }
  double s[4] = {0.0, 0.0, 0.0, 0.0};
  std::size_t j = 0;
  for (std::size_t k = 0; j < count; k += step, ++j) {
    const double d = (x[k + 2 * m] - 2.0 * x[k + m]) + x[k];
    s[j & 3] += d * d;
  }
  return (s[0] + s[1]) + (s[2] + s[3]);
}

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#define IMUCAL_ALLAN_AVX2 1
// The step-1 sum with AVX2 and FMA (4 accumulators of 4 lanes; chosen at run
// time when the processor has them). Same terms, another summation order:
// the results agree with the portable path to rounding (about 1e-15 relative).
__attribute__((target("avx2,fma"))) double second_difference_sum_avx2(const double* x,
                                                                      std::size_t m,
                                                                      std::size_t count) {
  const __m256d two = _mm256_set1_pd(2.0);
  __m256d a0 = _mm256_setzero_pd(), a1 = a0, a2 = a0, a3 = a0;
  const double* p1 = x + m;
  const double* p2 = x + 2 * m;
  std::size_t k = 0;
  for (; k + 16 <= count; k += 16) {
#define IMUCAL_TERM(acc, off)                                                        \
  {                                                                                  \
    const __m256d d = _mm256_fnmadd_pd(                                              \
        two, _mm256_loadu_pd(p1 + k + off),                                          \
        _mm256_add_pd(_mm256_loadu_pd(p2 + k + off), _mm256_loadu_pd(x + k + off))); \
    acc = _mm256_fmadd_pd(d, d, acc);                                                \
  }
    IMUCAL_TERM(a0, 0)
    IMUCAL_TERM(a1, 4)
    IMUCAL_TERM(a2, 8)
    IMUCAL_TERM(a3, 12)
  }
  for (; k + 4 <= count; k += 4) IMUCAL_TERM(a0, 0)
#undef IMUCAL_TERM
  const __m256d t = _mm256_add_pd(_mm256_add_pd(a0, a1), _mm256_add_pd(a2, a3));
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, t);
  double s = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
  for (; k < count; ++k) {
    const double d = (x[k + 2 * m] + x[k]) - 2.0 * x[k + m];
    s += d * d;
  }
  return s;
}

#endif

// Overlapping sums of every cluster size at once, sweeping k in blocks so that
// the stretches of X each cluster size reads (at k, k+m, k+2m) are read while
// in cache: the octave sizes share them (2m of one is m of the next).
// sums[j] = sum_{k=0}^{n-2m_j} (X[k+2m_j] - 2 X[k+m_j] + X[k])^2, X of n+1 values.
void overlapping_sums(const double* x, std::size_t n, const std::vector<std::size_t>& ms,
                      std::vector<double>& sums, bool use_avx2) {
  constexpr std::size_t kBlock = 4096;
  sums.assign(ms.size(), 0.0);
#ifdef IMUCAL_ALLAN_AVX2
  const bool avx2 = use_avx2;
#else
  (void)use_avx2;
#endif
  for (std::size_t k0 = 0; k0 <= n; k0 += kBlock) {
    for (std::size_t j = 0; j < ms.size(); ++j) {
      const std::size_t m = ms[j];
      const std::size_t end = n - 2 * m + 1;  // terms of this size: k < end
      if (k0 >= end) continue;
      const std::size_t len = std::min(kBlock, end - k0);
#ifdef IMUCAL_ALLAN_AVX2
      if (avx2) {
        sums[j] += second_difference_sum_avx2(x + k0, m, len);
        continue;
      }
#endif
      sums[j] += second_difference_sum(x + k0, m, len, 1);
    }
  }
}

// The phase buffer. A large one is aligned to 2 MiB and, on Linux, asks for
// transparent huge pages: first touching tens of MB of 4 KiB pages costs as
// much as the whole computation on a virtual machine.
class PhaseBuffer {
 public:
  explicit PhaseBuffer(std::size_t n) {
    constexpr std::size_t kHuge = std::size_t(2) << 20;
    const std::size_t bytes = n * sizeof(double);
    if (bytes >= kHuge) {
      const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
      p_ = static_cast<double*>(std::aligned_alloc(kHuge, rounded));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
      if (p_) ::madvise(p_, rounded, MADV_HUGEPAGE);
#endif
    } else {
      p_ = static_cast<double*>(std::malloc(bytes));
    }
  }
  ~PhaseBuffer() { std::free(p_); }
  PhaseBuffer(const PhaseBuffer&) = delete;
  PhaseBuffer& operator=(const PhaseBuffer&) = delete;
  double* get() const { return p_; }

 private:
  double* p_ = nullptr;
};

// X[0] = 0, X[i+1] = X[i] + (y_i - mean) for i < n; false when X is not
// finite (a value of y is not). Blocks of 4 x 256 values
// are summed as 4 independent chains from 0 (small, precise partial sums),
// joined, and added to the running total kept as a double-double, so that
// rounding errors do not accumulate over millions of samples (each X is
// rounded once, to eps |X|).
bool phase(const double* y, std::size_t stride, std::size_t n, double mean, double* x) {
  constexpr std::size_t kSub = 256, kBlk = 4 * kSub;
  double hi = 0.0, lo = 0.0;  // running total X at the block start
  x[0] = 0.0;
  double loc[kBlk];
  for (std::size_t b = 0; b < n; b += kBlk) {
    const std::size_t len = std::min(kBlk, n - b);
    const double* yb = y + b * stride;
    if (len == kBlk) {
      double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
      for (std::size_t i = 0; i < kSub; ++i) {
        s0 += yb[i * stride] - mean;
        s1 += yb[(i + kSub) * stride] - mean;
        s2 += yb[(i + 2 * kSub) * stride] - mean;
        s3 += yb[(i + 3 * kSub) * stride] - mean;
        loc[i] = s0;
        loc[i + kSub] = s1;
        loc[i + 2 * kSub] = s2;
        loc[i + 3 * kSub] = s3;
      }
      const double b1 = s0, b2 = b1 + s1, b3 = b2 + s2;
      for (std::size_t i = 0; i < kSub; ++i) {
        loc[i + kSub] += b1;
        loc[i + 2 * kSub] += b2;
        loc[i + 3 * kSub] += b3;
      }
    } else {
      double s = 0;
      for (std::size_t i = 0; i < len; ++i) loc[i] = (s += yb[i * stride] - mean);
    }
    for (std::size_t i = 0; i < len; ++i) x[b + i + 1] = hi + (lo + loc[i]);
    // hi + lo += block total (two-sum)
    const double t = loc[len - 1];
    const double sum = hi + t;
    const double bp = sum - hi;
    lo += (hi - (sum - bp)) + (t - bp);
    hi = sum;
  }
  return std::isfinite(hi) && std::isfinite(lo);
}

Result<AllanDeviation> compute(const std::vector<AllanChannel>& channels, std::size_t n,
                               double tau0_s, const AllanOptions& options, bool overlapping) {
  const char* what = overlapping ? "overlapping Allan deviation" : "Allan deviation";
  if (channels.empty())
    return make_error(ErrorCode::invalid_argument, std::string(what) + ": no channel given");
  if (!std::isfinite(tau0_s) || !(tau0_s > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      std::string(what) +
                          ": the sample spacing must be a finite number > 0 s, got " + fmt(tau0_s));
  const std::size_t min_n = overlapping ? 3 : 2;
  if (n < min_n)
    return make_error(ErrorCode::invalid_argument, std::string(what) + " needs at least " +
                                                       std::to_string(min_n) + " samples, got " +
                                                       std::to_string(n));
  for (std::size_t c = 0; c < channels.size(); ++c)
    if (channels[c].data == nullptr || channels[c].stride == 0)
      return make_error(ErrorCode::invalid_argument,
                        std::string(what) + ": channel " + std::to_string(c) + " ('" +
                            channels[c].name + "') has no data or a zero stride");
  bool use_avx2 = false;
  if (options.simd != SimdLevel::portable) {
    const SimdLevel want = options.simd == SimdLevel::automatic ? best_simd_level() : options.simd;
    if (options.simd != SimdLevel::automatic && !simd_level_supported(want))
      return make_error(
          ErrorCode::unsupported,
          std::string(what) + ": this processor or build has no " + to_string(want) + " kernel");
#ifdef IMUCAL_ALLAN_AVX2
    // the kernel also needs FMA (every AVX2 processor so far has it)
    use_avx2 = (want == SimdLevel::avx2 || want == SimdLevel::avx512) &&
               __builtin_cpu_supports("fma");
#endif
  }
  const std::size_t largest = overlapping ? (n - 1) / 2 : n / 2;
  const std::size_t max_m = options.max_m == 0 ? largest : std::min(options.max_m, largest);
  const std::vector<std::size_t> ms = cluster_sizes(options.taus, max_m);

  AllanDeviation out;
  out.tau0_s = tau0_s;
  out.samples = n;
  out.overlapping = overlapping;
  // the phase in samples, offset removed; reused per channel (not zeroed: every value is written)
  PhaseBuffer x(n + 1);
  if (!x.get())
    return make_error(ErrorCode::invalid_argument,
                      std::string(what) + ": no memory for " + std::to_string(n + 1) + " values");
  std::vector<double> sums;
  for (const AllanChannel& ch : channels) {
    // The offset taken off: the mean of the first samples (up to 1024). It
    // only keeps the phase small (an error of it is a constant in y, which
    // second differences cancel); one pass less than the whole mean.
    const std::size_t head = std::min<std::size_t>(n, 1024);
    double acc[4] = {0.0, 0.0, 0.0, 0.0};
    for (std::size_t i = 0; i < head; ++i) acc[i & 3] += ch.data[i * ch.stride];
    const double mean = ((acc[0] + acc[1]) + (acc[2] + acc[3])) / static_cast<double>(head);
    if (!phase(ch.data, ch.stride, n, std::isfinite(mean) ? mean : 0.0, x.get())) {
      for (std::size_t i = 0; i < n; ++i)
        if (!std::isfinite(ch.data[i * ch.stride]))
          return make_error(ErrorCode::invalid_argument,
                            std::string(what) + ": channel '" + ch.name + "', sample " +
                                std::to_string(i) + ": value is not finite");
      return make_error(ErrorCode::invalid_argument,
                        std::string(what) + ": channel '" + ch.name +
                            "': the values are too large (their sum overflows)");
    }
    if (overlapping) overlapping_sums(x.get(), n, ms, sums, use_avx2);
    std::vector<AllanPoint> curve;
    curve.reserve(ms.size());
    for (std::size_t j = 0; j < ms.size(); ++j) {
      const std::size_t m = ms[j];
      // overlapping: k = 0 .. n-2m (n-2m+1 terms); non-overlapping: k = 0, m, .. (M-1 terms)
      const std::size_t terms = overlapping ? n - 2 * m + 1 : n / m - 1;
      if (terms == 0) continue;
      const double sum = overlapping ? sums[j] : second_difference_sum(x.get(), m, terms, m);
      const double md = static_cast<double>(m);
      AllanPoint p;
      p.m = m;
      p.tau_s = md * tau0_s;
      p.terms = terms;
      p.adev = std::sqrt(sum / (2.0 * md * md * static_cast<double>(terms)));
      const double clusters = static_cast<double>(n) / md;
      p.rel_error = clusters > 1.0 ? 1.0 / std::sqrt(2.0 * (clusters - 1.0))
                                   : std::numeric_limits<double>::infinity();
      curve.push_back(p);
    }
    out.channels.push_back(ch.name);
    out.curves.push_back(std::move(curve));
  }
  return out;
}

struct ChannelRef {
  const char* name;
  int group;  // 0 accel, 1 gyro, 2 mag
  int axis;
};
constexpr ChannelRef kChannels[] = {{"gx", 1, 0}, {"gy", 1, 1}, {"gz", 1, 2},
                                    {"ax", 0, 0}, {"ay", 0, 1}, {"az", 0, 2},
                                    {"mx", 2, 0}, {"my", 2, 1}, {"mz", 2, 2}};

// Weighted mean of v_i with weights 1/rel_i^2; its relative error.
struct Fit {
  double log_value = 0.0;
  double rel_error = 0.0;
};
Fit fixed_slope_fit(const std::vector<AllanPoint>& p, std::size_t first, std::size_t last,
                    double slope, double tau_read) {
  double sw = 0.0, swv = 0.0;
  for (std::size_t i = first; i <= last; ++i) {
    const double w = 1.0 / (p[i].rel_error * p[i].rel_error);
    // log sigma = log value + slope * log(tau / tau_read)
    swv += w * (std::log(p[i].adev) - slope * std::log(p[i].tau_s / tau_read));
    sw += w;
  }
  return {swv / sw, 1.0 / std::sqrt(sw)};
}

}  // namespace

Result<AllanDeviation> overlapping_allan_deviation(const std::vector<AllanChannel>& channels,
                                                   std::size_t n, double tau0_s,
                                                   const AllanOptions& options) {
  return compute(channels, n, tau0_s, options, true);
}

Result<AllanDeviation> allan_deviation(const std::vector<AllanChannel>& channels, std::size_t n,
                                       double tau0_s, const AllanOptions& options) {
  return compute(channels, n, tau0_s, options, false);
}

Result<AllanDeviation> overlapping_allan_deviation(const Recording& rec,
                                                   const std::vector<std::string>& channel_names,
                                                   const AllanOptions& options) {
  if (channel_names.empty())
    return make_error(ErrorCode::invalid_argument, "Allan deviation: no channel given");
  std::vector<AllanChannel> chans;
  for (const std::string& name : channel_names) {
    const ChannelRef* ref = nullptr;
    for (const ChannelRef& r : kChannels)
      if (name == r.name) ref = &r;
    if (ref == nullptr)
      return make_error(
          ErrorCode::invalid_argument,
          "unknown channel '" + name + "' (known: gx, gy, gz, ax, ay, az, mx, my, mz)");
    const std::vector<Vec3>& v = ref->group == 0 ? rec.accel : ref->group == 1 ? rec.gyro : rec.mag;
    if (v.empty()) {
      static const char* const groups[] = {"accelerometer", "gyroscope", "magnetometer"};
      return make_error(
          ErrorCode::invalid_argument,
          "channel '" + name + "': the recording has no " + groups[ref->group] + " columns");
    }
    if (v.size() != rec.size())
      return make_error(ErrorCode::invalid_argument,
                        "channel '" + name + "': " + std::to_string(v.size()) + " values for " +
                            std::to_string(rec.size()) + " time stamps");
    chans.push_back({name, v.front().data() + ref->axis, 3});
  }
  if (rec.size() < 3)
    return make_error(
        ErrorCode::invalid_argument,
        "overlapping Allan deviation needs at least 3 samples, got " + std::to_string(rec.size()));
  auto timing = rec.timing();
  if (!timing) return timing.error();  // names the sample whose time stamp does not increase
  if (!timing->gaps.empty()) {
    const TimeGap& g = timing->gaps.front();
    return make_error(ErrorCode::invalid_argument,
                      "recording: sample " + std::to_string(g.index) + ": gap of " +
                          fmt(g.duration_s) + " s after t = " + fmt(g.t_before_s) + " s (about " +
                          std::to_string(g.missing) + " samples missing, " +
                          std::to_string(timing->gaps.size()) +
                          " gap(s) in all); the Allan deviation needs equally spaced samples: "
                          "use a part without gaps");
  }
  return overlapping_allan_deviation(chans, rec.size(), timing->mean_dt_s, options);
}

Result<NoiseModel> estimate_noise(const AllanDeviation& adev, const std::string& unit,
                                  const NoiseOptions& options) {
  if (!adev.overlapping)
    return make_error(ErrorCode::invalid_argument,
                      "noise model: needs an overlapping Allan deviation");
  if (options.min_terms < 1 || !(options.slope_tolerance > 0.0) ||
      !(options.slope_tolerance <= 0.5) || !(options.max_rel_error > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      "noise model: min_terms must be >= 1, slope_tolerance in (0, 0.5] and "
                      "max_rel_error > 0");
  if (!(adev.tau0_s > 0.0) || adev.curves.size() != adev.channels.size() || adev.curves.empty())
    return make_error(ErrorCode::invalid_argument, "noise model: no curve or no sample spacing");
  NoiseModel model;
  model.unit = unit;
  model.sample_rate_hz = 1.0 / adev.tau0_s;
  model.duration_s = static_cast<double>(adev.samples) * adev.tau0_s;
  if (adev.samples < kNoiseMinSamples) {
    const double need = static_cast<double>(kNoiseMinSamples) * adev.tau0_s;
    return make_error(
        ErrorCode::degenerate,
        "the still recording is too short for a noise figure: " + fmt(model.duration_s) + " s (" +
            std::to_string(adev.samples) + " samples at " + fmt(model.sample_rate_hz) +
            " Hz); it must be at least " + fmt(need) + " s (" + std::to_string(kNoiseMinSamples) +
            " samples) for the white noise, and much longer (typically 1-3 h) to reach the bias "
            "instability and the rate random walk");
  }
  const double longer = 2.0 * model.duration_s;
  for (std::size_t c = 0; c < adev.curves.size(); ++c) {
    AxisNoise ax;
    ax.channel = adev.channels[c];
    std::vector<AllanPoint> p;
    for (const AllanPoint& q : adev.curves[c])
      if (q.terms >= options.min_terms && q.rel_error <= options.max_rel_error && q.adev > 0.0 &&
          std::isfinite(q.adev))
        p.push_back(q);
    if (p.size() < 3) {
      return make_error(ErrorCode::degenerate,
                        "noise model: channel '" + ax.channel + "' has " +
                            std::to_string(p.size()) +
                            " usable Allan deviation points (a constant signal, or too few "
                            "cluster sizes); at least 3 are needed");
    }
    const std::size_t last = p.size() - 1;
    std::size_t imin = 0;
    for (std::size_t i = 1; i < p.size(); ++i)
      if (p[i].adev < p[imin].adev) imin = i;
    std::vector<double> s(last), stol(last);
    for (std::size_t i = 0; i < last; ++i) {
      const double lt = std::log(p[i + 1].tau_s / p[i].tau_s);
      s[i] = std::log(p[i + 1].adev / p[i].adev) / lt;
      // the tolerance, or the 1-sigma error of the slope when that is larger
      const double sig = std::hypot(p[i].rel_error, p[i + 1].rel_error) / lt;
      stol[i] = std::max(options.slope_tolerance, sig);
    }
    const double tau_max = p[last].tau_s;

    // -1/2: the first run of matching intervals among those up to the minimum.
    {
      std::size_t b = last, e = last;  // interval indices [b, e)
      for (std::size_t i = 0; i < imin; ++i) {
        if (std::abs(s[i] + 0.5) <= stol[i]) {
          b = i;
          e = i;
          while (e < imin && std::abs(s[e] + 0.5) <= stol[e]) ++e;
          break;
        }
      }
      NoiseFigure& f = ax.white_noise;
      f.tau_s = 1.0;
      if (b < e) {
        const Fit fit = fixed_slope_fit(p, b, e, -0.5, 1.0);
        f.status = NoiseFigureStatus::ok;
        f.value = std::exp(fit.log_value);
        f.rel_error = fit.rel_error;
        f.region_begin_s = p[b].tau_s;
        f.region_end_s = p[e].tau_s;
      } else {
        f.note = "not reached: no slope of -1/2 between tau = " + fmt(p[0].tau_s) + " and " +
                 fmt(p[imin].tau_s) + " s (first slope " + fmt(s[0]) +
                 "); the data may be filtered, quantised or correlated at the sample rate";
        if (imin + 1 >= p.size() - 1) {
          f.needed_duration_s = longer;
          f.note += "; record longer than " + fmt(longer) + " s";
        }
      }
    }
    // bias instability: an interior minimum.
    {
      NoiseFigure& f = ax.bias_instability;
      if (imin > 0 && imin < last) {
        f.status = NoiseFigureStatus::ok;
        f.value = p[imin].adev / 0.664;
        f.rel_error = p[imin].rel_error;
        f.tau_s = p[imin].tau_s;
        f.region_begin_s = p[imin - 1].tau_s;
        f.region_end_s = p[imin + 1].tau_s;
      } else if (imin == last) {
        f.needed_duration_s = longer;
        f.note = "not reached: the Allan deviation still falls at the longest usable tau (" +
                 fmt(tau_max) + " s); record longer than " + fmt(longer) + " s";
      } else {
        f.note = "not reached: the Allan deviation rises from the shortest tau (" +
                 fmt(p[0].tau_s) + " s): no minimum";
      }
    }
    // +1/2: the last run of matching intervals among those after the minimum.
    {
      NoiseFigure& f = ax.rate_random_walk;
      f.tau_s = 3.0;
      std::size_t b = 0, e = 0;
      for (std::size_t i = last; i-- > imin;) {
        if (std::abs(s[i] - 0.5) <= stol[i]) {
          e = i + 1;
          b = i;
          while (b > imin && std::abs(s[b - 1] - 0.5) <= stol[b - 1]) --b;
          break;
        }
      }
      if (b < e) {
        const Fit fit = fixed_slope_fit(p, b, e, 0.5, 3.0);
        f.status = NoiseFigureStatus::ok;
        f.value = std::exp(fit.log_value);
        f.rel_error = fit.rel_error;
        f.region_begin_s = p[b].tau_s;
        f.region_end_s = p[e].tau_s;
      } else {
        f.needed_duration_s = longer;
        f.note = "not reached: no slope of +1/2 up to tau = " + fmt(tau_max) +
                 " s (the longest tau with an error bar of at most " +
                 fmt(100.0 * options.max_rel_error) + " %); record longer than " + fmt(longer) +
                 " s";
      }
    }
    ax.rate_random_walk_bound =
        p[last].adev * (1.0 + p[last].rel_error) * std::sqrt(3.0 / p[last].tau_s);
    model.axes.push_back(std::move(ax));
  }
  return model;
}

namespace {

Result<double> to_si_factor(bool gyro, const NoiseUnits& u) {
  if (gyro) {
    switch (u.gyro) {
      case GyroUnit::rad_per_s: return 1.0;
      case GyroUnit::deg_per_s: return kRadPerDeg;
      case GyroUnit::counts:
        if (!(u.gyro_counts_per_rad_s > 0.0) || !std::isfinite(u.gyro_counts_per_rad_s))
          return make_error(ErrorCode::invalid_argument,
                            "Kalibr imu.yaml: the gyroscope is in counts but its scale "
                            "(counts per rad/s) is not a finite number > 0");
        return 1.0 / u.gyro_counts_per_rad_s;
    }
  } else {
    switch (u.accel) {
      case AccelUnit::mps2: return 1.0;
      case AccelUnit::g: return kStandardGravity_mps2;
      case AccelUnit::counts:
        if (!(u.accel_counts_per_mps2 > 0.0) || !std::isfinite(u.accel_counts_per_mps2))
          return make_error(ErrorCode::invalid_argument,
                            "Kalibr imu.yaml: the accelerometer is in counts but its scale "
                            "(counts per m/s^2) is not a finite number > 0");
        return 1.0 / u.accel_counts_per_mps2;
    }
  }
  return make_error(ErrorCode::invalid_argument, "Kalibr imu.yaml: unknown unit");
}

struct Worst {
  double white = 0.0, walk = 0.0;
  bool walk_is_bound = false;
};

Result<Worst> worst_axes(const NoiseModel& m, const char* sensor, double factor,
                         MissingRandomWalk missing) {
  if (m.axes.empty())
    return make_error(ErrorCode::invalid_argument,
                      std::string("Kalibr imu.yaml: the ") + sensor + " noise model has no axis");
  Worst w;
  for (const AxisNoise& a : m.axes) {
    if (a.white_noise.status != NoiseFigureStatus::ok || !a.white_noise.value)
      return make_error(ErrorCode::degenerate, std::string("Kalibr imu.yaml: ") + sensor +
                                                   " axis '" + a.channel + "': white noise " +
                                                   a.white_noise.note);
    w.white = std::max(w.white, *a.white_noise.value * factor);
    if (a.rate_random_walk.status == NoiseFigureStatus::ok && a.rate_random_walk.value) {
      w.walk = std::max(w.walk, *a.rate_random_walk.value * factor);
    } else if (missing == MissingRandomWalk::upper_bound) {
      w.walk = std::max(w.walk, a.rate_random_walk_bound * factor);
      w.walk_is_bound = true;
    } else {
      return make_error(ErrorCode::degenerate, std::string("Kalibr imu.yaml: ") + sensor +
                                                   " axis '" + a.channel + "': rate random walk " +
                                                   a.rate_random_walk.note +
                                                   " (or write its upper bound explicitly)");
    }
  }
  return w;
}

std::string sci(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6e", x);
  return b;
}

}  // namespace

Result<std::string> kalibr_imu_yaml(const NoiseModel& gyro, const NoiseModel& accel,
                                    const KalibrYamlOptions& options) {
  auto gf = to_si_factor(true, options.units);
  if (!gf) return gf.error();
  auto af = to_si_factor(false, options.units);
  if (!af) return af.error();
  auto g = worst_axes(gyro, "gyroscope", *gf, options.missing_random_walk);
  if (!g) return g.error();
  auto a = worst_axes(accel, "accelerometer", *af, options.missing_random_walk);
  if (!a) return a.error();
  if (!(gyro.sample_rate_hz > 0.0) || !std::isfinite(gyro.sample_rate_hz))
    return make_error(ErrorCode::invalid_argument,
                      "Kalibr imu.yaml: the gyroscope noise model has no sample rate");
  const char* bound = "  # UPPER BOUND: the +1/2 slope was not reached; record longer";
  std::string y;
  y += "# Kalibr IMU noise parameters from the Allan deviation (libimucal).\n";
  y += "# Largest of the axes; continuous-time densities, no inflation applied.\n";
  y += "#Accelerometers\n";
  y += "accelerometer_noise_density: " + sci(a->white) + "  # m/s^2/sqrt(Hz)\n";
  y += "accelerometer_random_walk: " + sci(a->walk) + "  # m/s^3/sqrt(Hz)" +
       (a->walk_is_bound ? bound : "") + "\n";
  y += "#Gyroscopes\n";
  y += "gyroscope_noise_density: " + sci(g->white) + "  # rad/s/sqrt(Hz)\n";
  y += "gyroscope_random_walk: " + sci(g->walk) + "  # rad/s^2/sqrt(Hz)" +
       (g->walk_is_bound ? bound : "") + "\n";
  if (!options.rostopic.empty()) y += "rostopic: " + options.rostopic + "\n";
  char rate[64];
  std::snprintf(rate, sizeof rate, "%.10g", gyro.sample_rate_hz);
  y += std::string("update_rate: ") + rate + "  # Hz\n";
  return y;
}

}  // namespace imucal
