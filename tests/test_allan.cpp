// Allan deviation (NBS Monograph 140 reference values), the noise model read
// from it on simulated noise, the Kalibr imu.yaml text and the errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <string>
#include <vector>

#include "imucal/allan.hpp"
#include "imucal/sim_noise.hpp"
#include "imucal/types.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

// The value rounded to 7 significant digits, as the NBS 14 references are printed.
std::string sig7(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%.7g", x);
  return b;
}
#define EXPECT_7DIGITS(value, ref) EXPECT_EQ(sig7(value), #ref) << std::setprecision(17) << (value)

const AllanPoint* at_m(const AllanDeviation& a, std::size_t m, std::size_t c = 0) {
  for (const AllanPoint& p : a.curves[c])
    if (p.m == m) return &p;
  return nullptr;
}

std::vector<double> nbs9() { return {892, 809, 823, 798, 671, 644, 883, 903, 677}; }

std::vector<double> nbs1000() {
  std::vector<double> y;
  std::uint64_t x = 1234567890ULL;
  for (int i = 0; i < 1000; ++i) {
    y.push_back(static_cast<double>(x) / 2147483647.0);
    x = (16807ULL * x) % 2147483647ULL;
  }
  return y;
}

TEST(Allan, Nbs14NinePointsNonOverlapping) {
  const std::vector<double> y = nbs9();
  AllanOptions o;
  o.taus = AllanTaus::all;
  auto a = allan_deviation({{"y", y.data(), 1}}, y.size(), 1.0, o);
  ASSERT_TRUE(a.ok()) << a.error().message;
  // digits printed in the reference: 91.22945, 115.8082
  EXPECT_7DIGITS(at_m(*a, 1)->adev, 91.22945);
  EXPECT_7DIGITS(at_m(*a, 2)->adev, 115.8082);
  EXPECT_EQ(at_m(*a, 1)->terms, 8u);
  EXPECT_EQ(at_m(*a, 2)->terms, 3u);
}

TEST(Allan, Nbs14NinePointsOverlapping) {
  const std::vector<double> y = nbs9();
  AllanOptions o;
  o.taus = AllanTaus::all;
  auto a = overlapping_allan_deviation({{"y", y.data(), 1}}, y.size(), 1.0, o);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_7DIGITS(at_m(*a, 2)->adev, 85.95287);
  EXPECT_EQ(at_m(*a, 2)->terms, 6u);
  // m = 1: overlapping and non-overlapping coincide
  EXPECT_7DIGITS(at_m(*a, 1)->adev, 91.22945);
}

TEST(Allan, Nbs14ThousandPoints) {
  const std::vector<double> y = nbs1000();
  ASSERT_NEAR(y[0], 1234567890.0 / 2147483647.0, 0.0);
  AllanOptions o;
  o.taus = AllanTaus::decade;
  auto a = allan_deviation({{"y", y.data(), 1}}, y.size(), 1.0, o);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_7DIGITS(at_m(*a, 1)->adev, 0.2922319);
  EXPECT_7DIGITS(at_m(*a, 10)->adev, 0.09965736);
  EXPECT_7DIGITS(at_m(*a, 100)->adev, 0.03897804);
  auto b = overlapping_allan_deviation({{"y", y.data(), 1}}, y.size(), 1.0, o);
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_7DIGITS(at_m(*b, 10)->adev, 0.09159953);
  EXPECT_7DIGITS(at_m(*b, 100)->adev, 0.03241343);
  EXPECT_EQ(at_m(*b, 100)->terms, 801u);
  EXPECT_NEAR(at_m(*b, 100)->rel_error, 1.0 / std::sqrt(2.0 * (10.0 - 1.0)), 1e-15);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

// White noise + rate random walk, 2 h at 100 Hz, 50 trials: the medians of N
// and K within 5 % of the simulated values.
TEST(AllanNoise, RecoversWhiteNoiseAndRateRandomWalk) {
  const double tau0 = 0.01, N = 3e-3, K = 5e-4;  // crossover sqrt(3) N / K = 10.4 s
  const std::size_t n = 720000;
  std::vector<double> ns, ks, rel_n, rel_k;
  for (int trial = 0; trial < 50; ++trial) {
    RateNoiseParams p;
    p.bias = 0.02;
    p.white_density = N;
    p.rate_random_walk = K;
    auto y = simulate_rate_noise(p, n, tau0, 1000 + static_cast<std::uint64_t>(trial));
    ASSERT_TRUE(y.ok()) << y.error().message;
    auto a = overlapping_allan_deviation({{"gx", y->data(), 1}}, n, tau0);
    ASSERT_TRUE(a.ok()) << a.error().message;
    auto m = estimate_noise(*a, "rad/s");
    ASSERT_TRUE(m.ok()) << m.error().message;
    const AxisNoise& ax = m->axes[0];
    ASSERT_EQ(ax.white_noise.status, NoiseFigureStatus::ok) << ax.white_noise.note;
    ns.push_back(*ax.white_noise.value);
    rel_n.push_back(ax.white_noise.rel_error);
    if (ax.rate_random_walk.status == NoiseFigureStatus::ok) {
      ks.push_back(*ax.rate_random_walk.value);
      rel_k.push_back(ax.rate_random_walk.rel_error);
    }
  }
  ASSERT_GE(ks.size(), 45u) << "the +1/2 region was found in too few trials";
  const double mn = median(ns), mk = median(ks);
  RecordProperty("median_N_rel_error", std::to_string(mn / N - 1.0));
  RecordProperty("median_K_rel_error", std::to_string(mk / K - 1.0));
  std::printf("median N / true = %.4f, median K / true = %.4f (%zu of 50 trials reached K)\n",
              mn / N, mk / K, ks.size());
  EXPECT_NEAR(mn / N, 1.0, 0.05);
  EXPECT_NEAR(mk / K, 1.0, 0.05);
}

// Flicker noise (Gauss-Markov components with correlation times 0.1 s .. 10^4 s,
// 3 per decade: one-sided PSD B^2 / (pi f), flat Allan deviation 0.664 B)
// under weak white noise and rate random walk: the bias instability is the
// simulated B (median of 12 trials within 10 %; the minimum of a noisy flat
// curve is biased low by a few %), read in the flicker band.
TEST(AllanNoise, RecoversBiasInstabilityOfFlickerNoise) {
  const double tau0 = 0.01, B = 1e-4;
  const std::size_t n = 720000;
  auto gm = flicker_components(B, 0.1, 1e4, 3);
  ASSERT_TRUE(gm.ok()) << gm.error().message;
  std::vector<double> bs, taus;
  for (int trial = 0; trial < 12; ++trial) {
    RateNoiseParams p;
    p.white_density = 2e-5;
    p.rate_random_walk = 5e-6;
    p.gauss_markov = *gm;
    auto y = simulate_rate_noise(p, n, tau0, 77 + static_cast<std::uint64_t>(trial));
    ASSERT_TRUE(y.ok()) << y.error().message;
    auto a = overlapping_allan_deviation({{"gz", y->data(), 1}}, n, tau0);
    ASSERT_TRUE(a.ok()) << a.error().message;
    auto m = estimate_noise(*a, "rad/s");
    ASSERT_TRUE(m.ok()) << m.error().message;
    const NoiseFigure& f = m->axes[0].bias_instability;
    ASSERT_EQ(f.status, NoiseFigureStatus::ok) << f.note;
    bs.push_back(*f.value);
    taus.push_back(f.tau_s);
  }
  const double mb = median(bs), mt = median(taus);
  std::printf("median B / true = %.4f at median tau %.4g s\n", mb / B, mt);
  EXPECT_NEAR(mb / B, 1.0, 0.10);
  EXPECT_GT(mt, 1.0);
  EXPECT_LT(mt, 2000.0);
}

// 3.6e6 values around 32768 (1 h at 1 kHz, counts scaled to a unit): the mean-removed long-double
// cumulative sum keeps the second differences exact to 1e-9 against sums
// formed directly from the samples; a plain double cumulative sum of the raw
// values would not (checked below, so the comparison can fail).
TEST(Allan, PrecisionAtMillionsOfRawCounts) {
  const std::size_t n = 3600000;
  RateNoiseParams p;
  p.bias = 32768.0;
  p.white_density = 3.0 * std::sqrt(1e-3);  // 3 counts per sample
  auto y = simulate_rate_noise(p, n, 1e-3, 5);
  ASSERT_TRUE(y.ok());
  AllanOptions o;
  o.max_m = 8;
  auto a = overlapping_allan_deviation({{"gx", y->data(), 1}}, n, 1e-3, o);
  ASSERT_TRUE(a.ok()) << a.error().message;
  std::vector<double> naive(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) naive[i + 1] = naive[i] + (*y)[i];
  double worst_naive = 0.0;
  for (std::size_t m : {1u, 2u, 8u}) {
    long double direct = 0.0L;  // window sums of a few values near 32768: errors ~1e-11
    double nv = 0.0;
    for (std::size_t k = 0; k + 2 * m <= n; ++k) {
      double s0 = 0.0, s1 = 0.0;
      for (std::size_t i = 0; i < m; ++i) {
        s0 += (*y)[k + i];
        s1 += (*y)[k + m + i];
      }
      direct += static_cast<long double>(s1 - s0) * (s1 - s0);
      const double d = naive[k + 2 * m] - 2.0 * naive[k + m] + naive[k];
      nv += d * d;
    }
    const double terms = static_cast<double>(n - 2 * m + 1);
    const double ref = std::sqrt(static_cast<double>(direct) / (2.0 * m * m * terms));
    const double naive_adev = std::sqrt(nv / (2.0 * m * m * terms));
    worst_naive = std::max(worst_naive, std::abs(naive_adev / ref - 1.0));
    EXPECT_NEAR(at_m(*a, m)->adev / ref, 1.0, 1e-9) << "m = " << m;
  }
  EXPECT_GT(worst_naive, 1e-9) << "the naive sum is as precise: the check is vacuous";
}

// The AVX2 kernel (when the processor has it) and the portable one give the
// same curve to rounding; the blocked sweep equals one pass per cluster size.
TEST(Allan, KernelsAgree) {
  RateNoiseParams p;
  p.bias = 3.0;
  p.white_density = 0.1;
  p.rate_random_walk = 0.01;
  const std::size_t n = 100003;  // not a multiple of the block or of the vector width
  auto y = simulate_rate_noise(p, n, 0.01, 8);
  ASSERT_TRUE(y.ok());
  AllanOptions portable;
  portable.simd = SimdLevel::portable;
  auto a = overlapping_allan_deviation({{"y", y->data(), 1}}, n, 0.01, portable);
  auto b = overlapping_allan_deviation({{"y", y->data(), 1}}, n, 0.01);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->curves[0].size(), b->curves[0].size());
  for (std::size_t i = 0; i < a->curves[0].size(); ++i)
    EXPECT_NEAR(a->curves[0][i].adev / b->curves[0][i].adev, 1.0, 1e-12) << i;
  // against a plain per-tau sum of averages (no phase, no blocks), at a few m
  for (std::size_t m : {1u, 3u, 64u, 4096u, 32768u}) {
    AllanOptions one;
    one.taus = AllanTaus::all;
    one.max_m = m;
    long double s = 0.0L;
    std::vector<long double> c(n + 1, 0.0L);
    for (std::size_t i = 0; i < n; ++i) c[i + 1] = c[i] + ((*y)[i] - 3.0L);
    for (std::size_t k = 0; k + 2 * m <= n; ++k) {
      const long double d = (c[k + 2 * m] - 2 * c[k + m] + c[k]) / m;
      s += d * d;
    }
    const double ref = std::sqrt(static_cast<double>(s / (2.0L * (n - 2 * m + 1))));
    const AllanPoint* q = nullptr;
    for (const AllanPoint& pt : b->curves[0])
      if (pt.m == m) q = &pt;
    if (q == nullptr) {  // not an octave size: compute it alone
      auto r = overlapping_allan_deviation({{"y", y->data(), 1}}, n, 0.01, one);
      ASSERT_TRUE(r.ok());
      EXPECT_NEAR(r->curves[0].back().adev / ref, 1.0, 1e-9) << "m = " << m;
      EXPECT_EQ(r->curves[0].back().m, m);
    } else {
      EXPECT_NEAR(q->adev / ref, 1.0, 1e-9) << "m = " << m;
    }
  }
}

Recording still_recording(std::size_t n, double tau0, std::uint64_t seed) {
  Recording r;
  std::vector<std::vector<double>> g;
  for (int k = 0; k < 3; ++k) {
    RateNoiseParams p;
    p.bias = 0.01 * k;
    p.white_density = 1e-3 * (k + 1);
    g.push_back(*simulate_rate_noise(p, n, tau0, seed + k));
  }
  for (std::size_t i = 0; i < n; ++i) {
    r.t_s.push_back(100.0 + tau0 * static_cast<double>(i));
    r.gyro.emplace_back(g[0][i], g[1][i], g[2][i]);
  }
  return r;
}

TEST(Allan, RecordingChannelsMatchTheArrayCall) {
  Recording r = still_recording(5000, 0.01, 3);
  auto a = overlapping_allan_deviation(r, {"gz", "gx"});
  ASSERT_TRUE(a.ok()) << a.error().message;
  std::vector<double> gz;
  for (const Vec3& v : r.gyro) gz.push_back(v.z());
  auto b = overlapping_allan_deviation({{"z", gz.data(), 1}}, gz.size(), 0.01);
  ASSERT_TRUE(b.ok());
  ASSERT_EQ(a->channels, (std::vector<std::string>{"gz", "gx"}));
  EXPECT_NEAR(a->tau0_s, 0.01, 1e-12);
  ASSERT_EQ(a->curves[0].size(), b->curves[0].size());
  for (std::size_t i = 0; i < b->curves[0].size(); ++i)
    EXPECT_NEAR(a->curves[0][i].adev, b->curves[0][i].adev, 1e-12 * b->curves[0][i].adev);
  // octave cluster sizes up to floor((N-1)/2)
  EXPECT_EQ(a->curves[0].back().m, 2048u);
}

TEST(Allan, RecordingErrorsNameTheSampleAndChannel) {
  Recording r = still_recording(2000, 0.01, 4);
  {
    auto a = overlapping_allan_deviation(r, {"gx", "gq"});
    ASSERT_FALSE(a.ok());
    EXPECT_HAS(a.error().message, "unknown channel 'gq'");
    EXPECT_EQ(a.error().code, ErrorCode::invalid_argument);
  }
  {
    auto a = overlapping_allan_deviation(r, {"ax"});
    ASSERT_FALSE(a.ok());
    EXPECT_HAS(a.error().message, "no accelerometer");
    EXPECT_EQ(a.error().code, ErrorCode::invalid_argument);
  }
  {
    Recording bad = r;
    bad.t_s[500] = bad.t_s[499];
    auto a = overlapping_allan_deviation(bad, {"gx"});
    ASSERT_FALSE(a.ok());
    EXPECT_HAS(a.error().message, "sample 500");
    EXPECT_EQ(a.error().code, ErrorCode::invalid_argument);
    EXPECT_HAS(a.error().message, "does not increase");
  }
  {
    Recording gap = r;
    for (std::size_t i = 300; i < gap.size(); ++i) gap.t_s[i] += 0.5;
    auto a = overlapping_allan_deviation(gap, {"gx"});
    ASSERT_FALSE(a.ok());
    EXPECT_HAS(a.error().message, "sample 300: gap");
    EXPECT_EQ(a.error().code, ErrorCode::invalid_argument);
  }
  {
    Recording nan = r;
    nan.gyro[42].y() = std::nan("");
    auto a = overlapping_allan_deviation(nan, {"gy"});
    ASSERT_FALSE(a.ok());
    EXPECT_HAS(a.error().message, "'gy', sample 42");
    EXPECT_EQ(a.error().code, ErrorCode::invalid_argument);
  }
  {
    auto a = overlapping_allan_deviation(r.slice(0, 2), {"gx"});
    ASSERT_FALSE(a.ok());
    auto b = overlapping_allan_deviation({{"y", r.t_s.data(), 1}}, 100, 0.0);
    ASSERT_FALSE(b.ok());
    auto c = overlapping_allan_deviation({{"y", nullptr, 1}}, 100, 0.01);
    ASSERT_FALSE(c.ok());
  }
}

TEST(AllanNoise, TooShortSaysHowLongItMustBe) {
  Recording r = still_recording(100, 0.01, 5);
  auto a = overlapping_allan_deviation(r, {"gx"});
  ASSERT_TRUE(a.ok());
  auto m = estimate_noise(*a, "rad/s");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::degenerate);
  EXPECT_HAS(m.error().message, "1 s (100 samples at 100 Hz)") << m.error().message;
  EXPECT_HAS(m.error().message, "at least 2.56 s (256 samples)") << m.error().message;
  // a constant channel: no usable point
  std::vector<double> flat(1000, 1.0);
  auto f = overlapping_allan_deviation({{"flat", flat.data(), 1}}, flat.size(), 0.01);
  ASSERT_TRUE(f.ok());
  auto fm = estimate_noise(*f, "rad/s");
  ASSERT_FALSE(fm.ok());
  EXPECT_HAS(fm.error().message, "'flat'");
  EXPECT_EQ(fm.error().code, ErrorCode::degenerate);
}

// White noise only over 10 min: N is read, the random walk and the bias
// instability are "not reached" with no value, and the Kalibr export refuses
// it unless the upper bound is asked for explicitly.
TEST(AllanNoise, NotReachedIsNeverAFigure) {
  Recording r = still_recording(60000, 0.01, 6);
  auto a = overlapping_allan_deviation(r, {"gx", "gy", "gz"});
  ASSERT_TRUE(a.ok());
  auto m = estimate_noise(*a, "rad/s");
  ASSERT_TRUE(m.ok()) << m.error().message;
  ASSERT_EQ(m->axes.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const AxisNoise& ax = m->axes[static_cast<std::size_t>(k)];
    ASSERT_EQ(ax.white_noise.status, NoiseFigureStatus::ok);
    EXPECT_NEAR(*ax.white_noise.value / (1e-3 * (k + 1)), 1.0, 0.03);
    EXPECT_EQ(ax.rate_random_walk.status, NoiseFigureStatus::not_reached);
    EXPECT_FALSE(ax.rate_random_walk.value.has_value());
    EXPECT_HAS(ax.rate_random_walk.note, "record longer than 1200 s") << ax.rate_random_walk.note;
    EXPECT_DOUBLE_EQ(ax.rate_random_walk.needed_duration_s, 1200.0);
    EXPECT_GT(ax.rate_random_walk_bound, 0.0);
  }
  auto y = kalibr_imu_yaml(*m, *m);
  ASSERT_FALSE(y.ok());
  EXPECT_HAS(y.error().message, "rate random walk not reached") << y.error().message;
  EXPECT_EQ(y.error().code, ErrorCode::degenerate);
  KalibrYamlOptions o;
  o.missing_random_walk = MissingRandomWalk::upper_bound;
  auto yb = kalibr_imu_yaml(*m, *m, o);
  ASSERT_TRUE(yb.ok()) << yb.error().message;
  EXPECT_HAS(*yb, "UPPER BOUND");
}

double yaml_value(const std::string& y, const std::string& key) {
  const std::size_t at = y.find("\n" + key + ": ");
  if (at == std::string::npos) return std::nan("");
  return std::strtod(y.c_str() + at + key.size() + 3, nullptr);
}

// Kalibr figures in SI from a gyroscope in deg/s and an accelerometer in g:
// the largest axis, converted.
TEST(AllanNoise, KalibrYamlInSiUnits) {
  const double tau0 = 0.005;  // 200 Hz
  const std::size_t n = 200 * 1800;
  std::vector<std::vector<double>> g, acc;
  const double Ng[3] = {0.01, 0.012, 0.008}, Kg[3] = {4e-3, 3e-3, 5e-3};  // deg/s based
  const double Na[3] = {8e-5, 9e-5, 1e-4}, Ka[3] = {2e-4, 1.5e-4, 1e-4};  // g based
  for (int k = 0; k < 3; ++k) {
    RateNoiseParams p;
    p.white_density = Ng[k];
    p.rate_random_walk = Kg[k];
    g.push_back(*simulate_rate_noise(p, n, tau0, 40 + k));
    p.white_density = Na[k];
    p.rate_random_walk = Ka[k];
    acc.push_back(*simulate_rate_noise(p, n, tau0, 50 + k));
  }
  auto ga = overlapping_allan_deviation(
      {{"gx", g[0].data(), 1}, {"gy", g[1].data(), 1}, {"gz", g[2].data(), 1}}, n, tau0);
  auto aa = overlapping_allan_deviation(
      {{"ax", acc[0].data(), 1}, {"ay", acc[1].data(), 1}, {"az", acc[2].data(), 1}}, n, tau0);
  ASSERT_TRUE(ga.ok() && aa.ok());
  auto gm = estimate_noise(*ga, "deg/s");
  auto am = estimate_noise(*aa, "g");
  ASSERT_TRUE(gm.ok() && am.ok());
  KalibrYamlOptions o;
  o.units.gyro = GyroUnit::deg_per_s;
  o.units.accel = AccelUnit::g;
  auto y = kalibr_imu_yaml(*gm, *am, o);
  ASSERT_TRUE(y.ok()) << y.error().message;
  EXPECT_NEAR(yaml_value(*y, "gyroscope_noise_density") / (0.012 * kRadPerDeg), 1.0, 0.05) << *y;
  EXPECT_NEAR(yaml_value(*y, "gyroscope_random_walk") / (5e-3 * kRadPerDeg), 1.0, 0.25) << *y;
  EXPECT_NEAR(yaml_value(*y, "accelerometer_noise_density") / (1e-4 * kStandardGravity_mps2), 1.0,
              0.05)
      << *y;
  EXPECT_NEAR(yaml_value(*y, "accelerometer_random_walk") / (2e-4 * kStandardGravity_mps2), 1.0,
              0.25)
      << *y;
  EXPECT_DOUBLE_EQ(yaml_value(*y, "update_rate"), 200.0);
  EXPECT_HAS(*y, "\nrostopic: /imu0\n");
  // counts without a scale are refused
  o.units.gyro = GyroUnit::counts;
  auto bad = kalibr_imu_yaml(*gm, *am, o);
  ASSERT_FALSE(bad.ok());
  EXPECT_HAS(bad.error().message, "counts per rad/s");
  EXPECT_EQ(bad.error().code, ErrorCode::invalid_argument);
  o.units.gyro_counts_per_rad_s = 4770.0 * kDegPerRad;  // counts per rad/s of data in deg/s
  auto counts = kalibr_imu_yaml(*gm, *am, o);
  ASSERT_TRUE(counts.ok());
  EXPECT_NEAR(yaml_value(*counts, "gyroscope_noise_density"),
              yaml_value(*y, "gyroscope_noise_density") / 4770.0, 1e-12);
}

TEST(SimNoise, SameSeedSameSamplesAndBadArguments) {
  RateNoiseParams p;
  p.white_density = 1.0;
  p.gauss_markov.push_back({0.5, 2.0});
  auto a = simulate_rate_noise(p, 1000, 0.01, 9);
  auto b = simulate_rate_noise(p, 1000, 0.01, 9);
  auto c = simulate_rate_noise(p, 1000, 0.01, 10);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(*a, *b);
  EXPECT_NE(*a, *c);
  p.white_density = -1.0;
  EXPECT_FALSE(simulate_rate_noise(p, 10, 0.01, 1).ok());
  p.white_density = 1.0;
  p.gauss_markov[0].correlation_time_s = 0.0;
  EXPECT_FALSE(simulate_rate_noise(p, 10, 0.01, 1).ok());
  EXPECT_FALSE(flicker_components(1.0, 10.0, 1.0).ok());
}

}  // namespace
}  // namespace imucal
