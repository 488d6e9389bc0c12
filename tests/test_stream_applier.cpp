// StreamApplier: every layout, precision, kernel and path against the exact
// reference on random calibrations; non-finite handling; errors; zero
// allocations; calibration swaps while other threads apply.
#include "imucal/stream_applier.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

std::vector<SimdLevel> levels() {
  std::vector<SimdLevel> out{SimdLevel::portable};
  if (simd_level_supported(SimdLevel::avx2)) out.push_back(SimdLevel::avx2);
  if (simd_level_supported(SimdLevel::avx512)) out.push_back(SimdLevel::avx512);
  return out;
}

TriadCalibration random_cal(std::mt19937_64& rng, double bias_scale = 50.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TriadCalibration cal;
  const double scale = std::exp(3.0 * u(rng));  // 0.05 .. 20
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) cal.S(r, k) = scale * ((r == k ? 1.0 : 0.0) + 0.05 * u(rng));
  for (int k = 0; k < 3; ++k) cal.b[k] = bias_scale * u(rng);
  return cal;
}

template <typename T>
std::vector<T> random_samples(std::mt19937_64& rng, std::size_t n, double scale = 100.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<T> v(3 * n);
  for (auto& x : v) x = static_cast<T>(u(rng));
  return v;
}

// The coefficients of precision T exactly as the documentation states them:
// S_T = T(S), c_T = T(round_double(S b evaluated in long double)).
template <typename T>
struct RefCoeffs {
  T S[3][3];
  T c[3];
  explicit RefCoeffs(const TriadCalibration& cal) {
    for (int r = 0; r < 3; ++r) {
      long double s = 0.0L;
      for (int k = 0; k < 3; ++k) {
        S[r][k] = static_cast<T>(cal.S(r, k));
        s += static_cast<long double>(cal.S(r, k)) * static_cast<long double>(cal.b[k]);
      }
      c[r] = static_cast<T>(static_cast<double>(s));
    }
  }
};

// Checks y against the exact S_T x - c_T within kStreamKappa * u * M.
template <typename T>
::testing::AssertionResult within_kappa(const RefCoeffs<T>& k, const T* x, const T* y) {
  const long double u = std::numeric_limits<T>::epsilon() / 2;
  for (int r = 0; r < 3; ++r) {
    long double exact = -static_cast<long double>(k.c[r]);
    long double m = std::fabs(static_cast<long double>(k.c[r]));
    for (int q = 0; q < 3; ++q) {
      exact += static_cast<long double>(k.S[r][q]) * static_cast<long double>(x[q]);
      m += std::fabs(static_cast<long double>(k.S[r][q]) * static_cast<long double>(x[q]));
    }
    const long double err = std::fabs(static_cast<long double>(y[r]) - exact);
    if (!(err <= kStreamKappa * u * m))
      return ::testing::AssertionFailure()
             << "component " << r << ": |y - exact| = " << static_cast<double>(err) << " > "
             << static_cast<double>(kStreamKappa * u * m) << " (kappa u M)";
  }
  return ::testing::AssertionSuccess();
}

StreamApplier make(std::size_t sensors, SimdLevel level, StreamApplierOptions o = {}) {
  o.simd = level;
  auto a = StreamApplier::create(sensors, o);
  EXPECT_TRUE(a.ok()) << a.error().message;
  return std::move(a).value();
}

// Runs every layout and path of one precision on the same samples and checks
// that all agree exactly with the one-sample call and lie within the bound.
template <typename T>
void check_all_paths(SimdLevel level, std::size_t n, std::uint64_t seed, bool force_stream) {
  SCOPED_TRACE(std::string(to_string(level)) + " n=" + std::to_string(n) + " " +
               (sizeof(T) == 4 ? "float" : "double") + (force_stream ? " streaming" : ""));
  std::mt19937_64 rng(seed);
  StreamApplierOptions o;
  if (force_stream) o.streaming_store_bytes = 1;
  const std::size_t sensors = 3;
  StreamApplier a = make(sensors, level, o);
  std::vector<TriadCalibration> cals;
  for (std::size_t s = 0; s < sensors; ++s) {
    cals.push_back(random_cal(rng));
    ASSERT_TRUE(a.set_calibration(s, Triad::gyroscope, cals.back()).ok());
  }
  const std::size_t sensor = 1;
  const RefCoeffs<T> ref(cals[sensor]);
  const std::vector<T> in = random_samples<T>(rng, n);

  // The one-sample call is the reference of the kernel.
  std::vector<T> one(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(a.apply(sensor, Triad::gyroscope, &in[3 * i], &one[3 * i]).ok());
    ASSERT_TRUE(within_kappa(ref, &in[3 * i], &one[3 * i])) << "sample " << i;
  }
  // The literal S (x - b) in double, with the documented extra terms.
  if (sizeof(T) == 8) {
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 x(in[3 * i], in[3 * i + 1], in[3 * i + 2]);
      const Vec3 lit = cals[sensor].apply(x);
      for (int r = 0; r < 3; ++r) {
        const double m = (cals[sensor].S.row(r).cwiseAbs() * x.cwiseAbs()).value() +
                         std::fabs(ref.c[r]) +
                         (cals[sensor].S.row(r).cwiseAbs() * cals[sensor].b.cwiseAbs()).value();
        EXPECT_LE(std::fabs(lit[r] - static_cast<double>(one[3 * i + r])),
                  (kStreamKappa + 4.0) * 0x1p-53 * m)
            << "sample " << i << " component " << r;
      }
    }
  }
  auto expect_same = [&](const std::vector<T>& got, const char* what) {
    for (std::size_t i = 0; i < 3 * n; ++i)
      if (!(got[i] == one[i])) {
        ADD_FAILURE() << what << ": value " << i << " (sample " << i / 3 << ") is " << got[i]
                      << ", the one-sample call gives " << one[i];
        return;
      }
  };

  // AoS out of place and in place.
  std::vector<T> out(3 * n + 1, T(-7));
  ASSERT_TRUE(a.apply_aos(sensor, Triad::gyroscope, in.data(), out.data(), n).ok());
  EXPECT_EQ(out[3 * n], T(-7)) << "AoS wrote past the end";
  out.resize(3 * n);
  expect_same(out, "AoS");
  std::vector<T> inplace = in;
  ASSERT_TRUE(a.apply_aos(sensor, Triad::gyroscope, inplace.data(), inplace.data(), n).ok());
  expect_same(inplace, "AoS in place");

  // AoS split into uneven calls gives the same values.
  std::vector<T> split(3 * n);
  for (std::size_t i = 0, step = 1; i < n; i += step, step = step * 2 + 1) {
    const std::size_t m = std::min(step, n - i);
    ASSERT_TRUE(a.apply_aos(sensor, Triad::gyroscope, &in[3 * i], &split[3 * i], m).ok());
  }
  expect_same(split, "AoS split");

  // SoA out of place and in place.
  std::vector<T> x(n), y(n), z(n), ox(n + 1, T(-7)), oy(n + 1, T(-7)), oz(n + 1, T(-7));
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = in[3 * i];
    y[i] = in[3 * i + 1];
    z[i] = in[3 * i + 2];
  }
  ASSERT_TRUE(a.apply_soa(sensor, Triad::gyroscope, Soa3<const T>{x.data(), y.data(), z.data()},
                          Soa3<T>{ox.data(), oy.data(), oz.data()}, n)
                  .ok());
  EXPECT_TRUE(ox[n] == T(-7) && oy[n] == T(-7) && oz[n] == T(-7)) << "SoA wrote past the end";
  std::vector<T> soa(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    soa[3 * i] = ox[i];
    soa[3 * i + 1] = oy[i];
    soa[3 * i + 2] = oz[i];
  }
  expect_same(soa, "SoA");
  ASSERT_TRUE(a.apply_soa(sensor, Triad::gyroscope, Soa3<const T>{x.data(), y.data(), z.data()},
                          Soa3<T>{x.data(), y.data(), z.data()}, n)
                  .ok());
  for (std::size_t i = 0; i < n; ++i) {
    soa[3 * i] = x[i];
    soa[3 * i + 1] = y[i];
    soa[3 * i + 2] = z[i];
  }
  expect_same(soa, "SoA in place");

  // Strided records {t, x, y, z, temp}: only x, y, z change.
  struct Rec {
    T t, v[3], temp;
  };
  std::vector<Rec> recs(n), orecs(n);
  for (std::size_t i = 0; i < n; ++i) {
    recs[i] = {T(i), {in[3 * i], in[3 * i + 1], in[3 * i + 2]}, T(25)};
    orecs[i] = {T(-1), {T(0), T(0), T(0)}, T(-2)};
  }
  ASSERT_TRUE(a.apply_strided(sensor, Triad::gyroscope, recs.empty() ? nullptr : recs[0].v,
                              sizeof(Rec), orecs.empty() ? nullptr : orecs[0].v, sizeof(Rec), n)
                  .ok());
  std::vector<T> str(3 * n);
  bool fields_kept = true;
  for (std::size_t i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) str[3 * i + r] = orecs[i].v[r];
    fields_kept = fields_kept && orecs[i].t == T(-1) && orecs[i].temp == T(-2);
  }
  EXPECT_TRUE(fields_kept) << "strided wrote outside x, y, z";
  expect_same(str, "strided");
  ASSERT_TRUE(a.apply_strided(sensor, Triad::gyroscope, recs.empty() ? nullptr : recs[0].v,
                              sizeof(Rec), recs.empty() ? nullptr : recs[0].v, sizeof(Rec), n)
                  .ok());
  for (std::size_t i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) str[3 * i + r] = recs[i].v[r];
    fields_kept = fields_kept && recs[i].t == T(i) && recs[i].temp == T(25);
  }
  EXPECT_TRUE(fields_kept) << "strided in place wrote outside x, y, z";
  expect_same(str, "strided in place");

  // Frames: the samples of sensor 1 inside frames of 3 sensors.
  std::vector<T> fr = random_samples<T>(rng, n * sensors);
  for (std::size_t f = 0; f < n; ++f)
    for (int r = 0; r < 3; ++r) fr[3 * (f * sensors + sensor) + r] = in[3 * f + r];
  std::vector<T> fo(fr.size());
  ASSERT_TRUE(a.apply_frames(Triad::gyroscope, fr.data(), fo.data(), n).ok());
  std::vector<T> frs(3 * n);
  for (std::size_t f = 0; f < n; ++f)
    for (int r = 0; r < 3; ++r) frs[3 * f + r] = fo[3 * (f * sensors + sensor) + r];
  expect_same(frs, "frames");
  // ... and the other sensors of the frames got their own calibrations.
  for (std::size_t f = 0; f < n; ++f)
    for (std::size_t s = 0; s < sensors; ++s) {
      T e[3];
      ASSERT_TRUE(a.apply(s, Triad::gyroscope, &fr[3 * (f * sensors + s)], e).ok());
      for (int r = 0; r < 3; ++r)
        ASSERT_EQ(e[r], fo[3 * (f * sensors + s) + r]) << "frame " << f << " sensor " << s;
    }
  std::vector<T> fi = fr;
  ASSERT_TRUE(a.apply_frames(Triad::gyroscope, fi.data(), fi.data(), n).ok());
  for (std::size_t i = 0; i < fi.size(); ++i)
    ASSERT_EQ(fi[i], fo[i]) << "frames in place, value " << i;
  for (std::size_t s = 0; s < sensors; ++s) EXPECT_EQ(a.non_finite_count(s), 0u);
}

TEST(StreamApplier, EveryLayoutAndPathMatchesTheReference) {
  std::uint64_t seed = 1;
  for (SimdLevel level : levels())
    for (std::size_t n :
         {0, 1, 2, 3, 4, 5, 7, 8, 9, 13, 15, 16, 17, 31, 33, 63, 64, 65, 255, 256, 1000, 4099}) {
      check_all_paths<double>(level, n, ++seed, false);
      check_all_paths<float>(level, n, ++seed, false);
    }
}

TEST(StreamApplier, StreamingStoresGiveTheSameValues) {
  std::uint64_t seed = 100;
  for (SimdLevel level : levels())
    for (std::size_t n : {1023, 1024, 1025, 3 * 512 + 7, 5000}) {
      check_all_paths<double>(level, n, ++seed, true);
      check_all_paths<float>(level, n, ++seed, true);
    }
}

TEST(StreamApplier, StreamingStoresWithUnalignedOutput) {
  for (SimdLevel level : levels()) {
    StreamApplierOptions o;
    o.streaming_store_bytes = 1;
    StreamApplier a = make(1, level, o);
    std::mt19937_64 rng(7);
    ASSERT_TRUE(a.set_calibration(0, Triad::accelerometer, random_cal(rng)).ok());
    const std::size_t n = 3000;
    const std::vector<double> in = random_samples<double>(rng, n);
    std::vector<double> ref(3 * n);
    ASSERT_TRUE(a.apply_aos(0, Triad::accelerometer, in.data(), ref.data(), n).ok());
    for (std::size_t off = 0; off < 4; ++off) {
      std::vector<double> buf(3 * n + 8, -9.0);
      ASSERT_TRUE(a.apply_aos(0, Triad::accelerometer, in.data(), buf.data() + off, n).ok());
      for (std::size_t i = 0; i < 3 * n; ++i) ASSERT_EQ(buf[off + i], ref[i]) << "offset " << off;
      EXPECT_EQ(buf[off + 3 * n], -9.0);
      if (off) {
        EXPECT_EQ(buf[off - 1], -9.0);
      }
    }
  }
}

// Streaming stores in every layout, with outputs that start anywhere within
// a cache line (the AVX-512 kernels' LineWriter and line-aligned prologues),
// batches shorter than a line to thousands of lines, and a NaN sample: the
// values equal those of
// ordinary stores, nothing outside the output is written, the NaN is
// counted and replaced as without streaming.
template <typename T>
void check_streaming_layouts(SimdLevel level) {
  constexpr std::size_t kLine = 64 / sizeof(T);
  const std::size_t sensors = 17;  // frames: rows of 17 sensors never start on a line
  StreamApplierOptions plain_o, nt_o;
  plain_o.streaming_store_bytes = 0;
  plain_o.non_finite = nt_o.non_finite = NonFinitePolicy::replace;
  plain_o.replacement = nt_o.replacement = -7.0;
  nt_o.streaming_store_bytes = 1;
  StreamApplier plain = make(sensors, level, plain_o), nt = make(sensors, level, nt_o);
  std::mt19937_64 rng(11 + sizeof(T));
  for (std::size_t s = 0; s < sensors; ++s) {
    const TriadCalibration c = random_cal(rng);
    ASSERT_TRUE(plain.set_calibration(s, Triad::magnetometer, c).ok());
    ASSERT_TRUE(nt.set_calibration(s, Triad::magnetometer, c).ok());
  }
  const T guard = T(-12345.0);
  for (std::size_t n : {1, 3, 5, 17, 64, 200, 1401, 4099}) {
    std::vector<T> in = random_samples<T>(rng, n * sensors);
    if (n > 3) in[3 * (n / 2) + 1] = std::numeric_limits<T>::quiet_NaN();
    for (std::size_t off = 0; off < kLine; ++off) {
      SCOPED_TRACE(std::string(to_string(level)) + (sizeof(T) == 4 ? " float" : " double") +
                   " n=" + std::to_string(n) + " offset=" + std::to_string(off));
      const auto fresh = [&](std::size_t m) { return std::vector<T>(m + 2 * kLine, guard); };
      // b holds a's m values from b[at]; guard values everywhere else.
      const auto same = [&](const std::vector<T>& a, const std::vector<T>& b, std::size_t m,
                            std::size_t at) {
        for (std::size_t k = 0; k < at; ++k) ASSERT_EQ(b[k], guard) << "before the output";
        for (std::size_t k = 0; k < m; ++k)
          ASSERT_EQ(std::memcmp(&a[k], &b[at + k], sizeof(T)), 0) << "value " << k;
        for (std::size_t k = at + m; k < b.size(); ++k) ASSERT_EQ(b[k], guard) << "after";
      };
      // AoS
      std::vector<T> ref(3 * n), got = fresh(3 * n);
      ASSERT_TRUE(plain.apply_aos(0, Triad::magnetometer, in.data(), ref.data(), n).ok());
      ASSERT_TRUE(nt.apply_aos(0, Triad::magnetometer, in.data(), got.data() + off, n).ok());
      same(ref, got, 3 * n, off);
      // SoA: three outputs at three different places within their lines
      const Soa3<const T> si{in.data(), in.data() + n, in.data() + 2 * n};
      std::vector<T> rx(n), ry(n), rz(n), gx = fresh(n), gy = fresh(n), gz = fresh(n);
      ASSERT_TRUE(
          plain.apply_soa(3, Triad::magnetometer, si, {rx.data(), ry.data(), rz.data()}, n).ok());
      const std::size_t oy = (off + 3) % kLine, oz = (off + 5) % kLine;
      ASSERT_TRUE(nt.apply_soa(3, Triad::magnetometer, si,
                               {gx.data() + off, gy.data() + oy, gz.data() + oz}, n)
                      .ok());
      same(rx, gx, n, off);
      same(ry, gy, n, oy);
      same(rz, gz, n, oz);
      // Frames: n rows of 17 sensors
      std::vector<T> rf(3 * sensors * n), gf = fresh(3 * sensors * n);
      ASSERT_TRUE(plain.apply_frames(Triad::magnetometer, in.data(), rf.data(), n).ok());
      ASSERT_TRUE(nt.apply_frames(Triad::magnetometer, in.data(), gf.data() + off, n).ok());
      same(rf, gf, 3 * sensors * n, off);
    }
  }
  // The NaN sample was replaced and counted alike (AoS, SoA, frames, per offset).
  EXPECT_GT(nt.non_finite_count(0), 0u);
  for (std::size_t s = 0; s < sensors; ++s)
    EXPECT_EQ(nt.non_finite_count(s), plain.non_finite_count(s)) << "sensor " << s;
}

TEST(StreamApplier, StreamingStoresInEveryLayoutAndAlignment) {
  for (SimdLevel level : levels()) {
    check_streaming_layouts<double>(level);
    check_streaming_layouts<float>(level);
  }
}

// kStreamingStoresAutomatic resolves at create(): streaming above a quarter
// of the L3 (within 8-32 MiB) with the AVX-512 kernels, off with the others;
// an explicit value is kept.
TEST(StreamApplier, StreamingThresholdIsChosenAtCreate) {
  EXPECT_EQ(StreamApplierOptions{}.streaming_store_bytes, kStreamingStoresAutomatic);
  for (SimdLevel level : levels()) {
    StreamApplier a = make(1, level);
    if (level == SimdLevel::avx512) {
      EXPECT_GE(a.options().streaming_store_bytes, std::size_t(8) << 20);
      EXPECT_LE(a.options().streaming_store_bytes, std::size_t(32) << 20);
    } else {
      EXPECT_EQ(a.options().streaming_store_bytes, 0u) << to_string(level);
    }
    StreamApplierOptions o;
    o.streaming_store_bytes = 12345;
    EXPECT_EQ(make(1, level, o).options().streaming_store_bytes, 12345u);
    o.streaming_store_bytes = 0;
    EXPECT_EQ(make(1, level, o).options().streaming_store_bytes, 0u);
  }
}

// Every operation is rounded in every kernel (no FMA): the portable and the
// AVX2 kernels, and the inline one-sample path, give equal values, float and
// double, every batch length (whole groups and tails), AoS, SoA and frames.
template <typename T>
void check_kernels_identical(SimdLevel level) {
  SCOPED_TRACE(std::string(to_string(level)) + (sizeof(T) == 4 ? " float" : " double"));
  std::mt19937_64 rng(11);
  // 35 sensors: frames take whole lane groups (8 doubles, 16 floats), their
  // tails, and a second stack block of sensors (kFrameBlock = 32).
  // 23 sensors: a last partial lane group of 7 (more than one vector of
  // values for both precisions: the masked group).
  constexpr std::size_t kSensors = 35, kSensors2 = 23;
  StreamApplier p = make(kSensors, SimdLevel::portable), v = make(kSensors, level);
  StreamApplier p2 = make(kSensors2, SimdLevel::portable), v2 = make(kSensors2, level);
  for (int trial = 0; trial < 6; ++trial) {
    for (std::size_t s = 0; s < kSensors; ++s) {
      const TriadCalibration cal = random_cal(rng);
      ASSERT_TRUE(p.set_calibration(s, Triad::magnetometer, cal).ok());
      ASSERT_TRUE(v.set_calibration(s, Triad::magnetometer, cal).ok());
      if (s < kSensors2) {
        ASSERT_TRUE(p2.set_calibration(s, Triad::magnetometer, cal).ok());
        ASSERT_TRUE(v2.set_calibration(s, Triad::magnetometer, cal).ok());
      }
    }
    const RefCoeffs<T> ref(*p.calibration(0, Triad::magnetometer));
    // Lengths 1..70 cover every group tail; the longer ones (32 KiB and more
    // for both precisions) take the wide kernels' alignment peel.
    std::vector<std::size_t> lengths;
    for (std::size_t n = 1; n <= 70; ++n) lengths.push_back(n);
    for (std::size_t n : {1371, 2753, 4103}) lengths.push_back(n);
    for (std::size_t n : lengths) {
      const auto in = random_samples<T>(rng, n, 1e4);
      std::vector<T> a(in.size()), b(in.size()), one(in.size());
      ASSERT_TRUE(p.apply_aos(0, Triad::magnetometer, in.data(), a.data(), n).ok());
      ASSERT_TRUE(v.apply_aos(0, Triad::magnetometer, in.data(), b.data(), n).ok());
      for (std::size_t i = 0; i < n; ++i)
        ASSERT_TRUE(v.apply(0, Triad::magnetometer, &in[3 * i], &one[3 * i]).ok());
      for (std::size_t i = 0; i < 3 * n; ++i) {
        ASSERT_EQ(a[i], b[i]) << "AoS n " << n << " value " << i;
        ASSERT_EQ(a[i], one[i]) << "one sample, value " << i;
      }
      // Every alignment of input and output (the wide kernels peel samples
      // until the output is aligned).
      for (std::size_t shift = 1; shift < 8; ++shift) {
        std::vector<T> is(in.size() + 8), os(in.size() + 8);
        std::copy(in.begin(), in.end(), is.begin() + static_cast<std::ptrdiff_t>(8 - shift));
        const T* ip = is.data() + (8 - shift);
        ASSERT_TRUE(v.apply_aos(0, Triad::magnetometer, ip, os.data() + shift, n).ok());
        for (std::size_t i = 0; i < 3 * n; ++i)
          ASSERT_EQ(a[i], os[shift + i]) << "AoS shift " << shift << " n " << n << " value " << i;
        for (std::size_t j = 0; j < os.size(); ++j)  // nothing outside the batch (masked tails)
          if (j < shift || j >= shift + 3 * n) {
            ASSERT_EQ(os[j], T(0)) << "AoS wrote value " << j;
          }
      }
      for (std::size_t i = 0; i < n; ++i) ASSERT_TRUE(within_kappa(ref, &in[3 * i], &a[3 * i]));
      // SoA.
      std::vector<T> x(n), y(n), z(n), px(n), py(n), pz(n), vx(n), vy(n), vz(n);
      for (std::size_t i = 0; i < n; ++i) {
        x[i] = in[3 * i];
        y[i] = in[3 * i + 1];
        z[i] = in[3 * i + 2];
      }
      const Soa3<const T> si{x.data(), y.data(), z.data()};
      ASSERT_TRUE(
          p.apply_soa(0, Triad::magnetometer, si, Soa3<T>{px.data(), py.data(), pz.data()}, n)
              .ok());
      ASSERT_TRUE(
          v.apply_soa(0, Triad::magnetometer, si, Soa3<T>{vx.data(), vy.data(), vz.data()}, n)
              .ok());
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(px[i], vx[i]);
        ASSERT_EQ(py[i], vy[i]);
        ASSERT_EQ(pz[i], vz[i]);
        ASSERT_EQ(px[i], a[3 * i]);
      }
      for (std::size_t shift = 1; shift < 16; shift += 5) {  // unaligned x output
        std::vector<T> sx(n + 16), sy(n), sz(n);
        ASSERT_TRUE(v.apply_soa(0, Triad::magnetometer, si,
                                Soa3<T>{sx.data() + shift, sy.data(), sz.data()}, n)
                        .ok());
        for (std::size_t i = 0; i < n; ++i) {
          ASSERT_EQ(sx[shift + i], px[i]) << "SoA shift " << shift;
          ASSERT_EQ(sy[i], py[i]);
          ASSERT_EQ(sz[i], pz[i]);
        }
        for (std::size_t j = 0; j < sx.size(); ++j)  // nothing outside the batch (masked tails)
          if (j < shift || j >= shift + n) {
            ASSERT_EQ(sx[j], T(0)) << "SoA wrote x value " << j;
          }
      }
      // Frames of all the sensors.
      const auto fr = random_samples<T>(rng, kSensors * n, 1e4);
      std::vector<T> fp(fr.size()), fv(fr.size());
      ASSERT_TRUE(p.apply_frames(Triad::magnetometer, fr.data(), fp.data(), n).ok());
      ASSERT_TRUE(v.apply_frames(Triad::magnetometer, fr.data(), fv.data(), n).ok());
      for (std::size_t i = 0; i < fr.size(); ++i) ASSERT_EQ(fp[i], fv[i]) << "frames value " << i;
      const auto fr2 = random_samples<T>(rng, kSensors2 * n, 1e4);
      std::vector<T> fp2(fr2.size()), fv2(fr2.size());
      ASSERT_TRUE(p2.apply_frames(Triad::magnetometer, fr2.data(), fp2.data(), n).ok());
      ASSERT_TRUE(v2.apply_frames(Triad::magnetometer, fr2.data(), fv2.data(), n).ok());
      for (std::size_t i = 0; i < fr2.size(); ++i)
        ASSERT_EQ(fp2[i], fv2[i]) << "frames of 23, value " << i;
    }
  }
}

TEST(StreamApplier, KernelsGiveIdenticalResults) {
  if (!simd_level_supported(SimdLevel::avx2)) GTEST_SKIP() << "no AVX2 on this CPU";
  for (SimdLevel level : levels()) {
    if (level == SimdLevel::portable) continue;
    check_kernels_identical<double>(level);
    check_kernels_identical<float>(level);
    EXPECT_EQ(make(1, level).simd_level(), level);
  }
  EXPECT_EQ(best_simd_level(), levels().back());
  EXPECT_STREQ(to_string(SimdLevel::avx512), "avx512");
}

// One frame per call (a suit's tick) has its own AVX-512 path, compiled per
// number of lane groups and kind of last group: every sensor count from 1 to
// 33 (and 65: three blocks) against the portable kernel, out of place and in
// place, nothing written outside the frame, and a non-finite sample counted
// for its own sensor only.
template <typename T>
void check_one_frame(SimdLevel level) {
  SCOPED_TRACE(std::string(to_string(level)) + (sizeof(T) == 4 ? " float" : " double"));
  std::mt19937_64 rng(23);
  std::vector<std::size_t> counts;
  for (std::size_t k = 1; k <= 33; ++k) counts.push_back(k);
  counts.push_back(65);
  for (std::size_t ns : counts) {
    SCOPED_TRACE("sensors " + std::to_string(ns));
    StreamApplier p = make(ns, SimdLevel::portable), v = make(ns, level);
    for (std::size_t s = 0; s < ns; ++s) {
      const TriadCalibration cal = random_cal(rng);
      ASSERT_TRUE(p.set_calibration(s, Triad::gyroscope, cal).ok());
      ASSERT_TRUE(v.set_calibration(s, Triad::gyroscope, cal).ok());
    }
    const auto in = random_samples<T>(rng, ns, 1e4);
    std::vector<T> ref(in.size());
    ASSERT_TRUE(p.apply_frames(Triad::gyroscope, in.data(), ref.data(), 1).ok());
    constexpr std::size_t kPad = 20;
    std::vector<T> out(in.size() + 2 * kPad, T(-7));
    ASSERT_TRUE(v.apply_frames(Triad::gyroscope, in.data(), out.data() + kPad, 1).ok());
    for (std::size_t i = 0; i < out.size(); ++i)
      if (i < kPad || i >= kPad + in.size()) {
        ASSERT_EQ(out[i], T(-7)) << "wrote outside the frame at " << i;
      } else {
        ASSERT_EQ(out[i], ref[i - kPad]) << "value " << i - kPad;
      }
    std::vector<T> io = in;
    ASSERT_TRUE(v.apply_frames(Triad::gyroscope, io.data(), io.data(), 1).ok());
    for (std::size_t i = 0; i < io.size(); ++i) ASSERT_EQ(io[i], ref[i]) << "in place, value " << i;
    // A NaN in the last sensor's sample (the scalar or masked rest, or a
    // whole group): only that sensor's output is non-finite and counted.
    std::vector<T> bad = in, bo(in.size());
    bad[3 * (ns - 1) + 1] = std::numeric_limits<T>::quiet_NaN();
    ASSERT_TRUE(v.apply_frames(Triad::gyroscope, bad.data(), bo.data(), 1).ok());
    EXPECT_EQ(v.non_finite_count(ns - 1, Triad::gyroscope), 1u);
    for (std::size_t i = 0; i + 3 < bo.size(); ++i) ASSERT_EQ(bo[i], ref[i]) << "value " << i;
    for (std::size_t s = 0; s + 1 < ns; ++s) EXPECT_EQ(v.non_finite_count(s, Triad::gyroscope), 0u);
  }
}

TEST(StreamApplier, OneFrameEverySensorCount) {
  for (SimdLevel level : levels()) {
    if (level == SimdLevel::portable) continue;
    check_one_frame<double>(level);
    check_one_frame<float>(level);
  }
}

// Batches of many frames of every block size 1..32 sensors, over 32 KB (the
// wide kernels' one-stream path with its table of lane coefficients, whose
// pattern repeats every nk / gcd(W, nk) groups) and under it, with ordinary
// and streaming stores, against the portable kernel; a NaN in one sample of
// the last frame is counted for its sensor alone.
template <typename T>
void check_many_frames(SimdLevel level) {
  SCOPED_TRACE(std::string(to_string(level)) + (sizeof(T) == 4 ? " float" : " double"));
  std::mt19937_64 rng(29);
  StreamApplierOptions nt_o;
  nt_o.streaming_store_bytes = 1;
  for (std::size_t ns = 1; ns <= 32; ++ns) {
    StreamApplier p = make(ns, SimdLevel::portable), v = make(ns, level),
                  nt = make(ns, level, nt_o);
    for (std::size_t s = 0; s < ns; ++s) {
      const TriadCalibration cal = random_cal(rng);
      ASSERT_TRUE(p.set_calibration(s, Triad::gyroscope, cal).ok());
      ASSERT_TRUE(v.set_calibration(s, Triad::gyroscope, cal).ok());
      ASSERT_TRUE(nt.set_calibration(s, Triad::gyroscope, cal).ok());
    }
    const std::size_t big = (64 * 1024) / (3 * sizeof(T) * ns) + 3;  // frames in over 64 KB
    for (std::size_t nf : {std::size_t(7), big}) {
      SCOPED_TRACE("sensors " + std::to_string(ns) + " frames " + std::to_string(nf));
      auto in = random_samples<T>(rng, ns * nf, 1e4);
      in[in.size() - 2] = std::numeric_limits<T>::quiet_NaN();  // sensor ns-1, last frame
      std::vector<T> ref(in.size()), a(in.size()), b(in.size() + 1);
      ASSERT_TRUE(p.apply_frames(Triad::gyroscope, in.data(), ref.data(), nf).ok());
      ASSERT_TRUE(v.apply_frames(Triad::gyroscope, in.data(), a.data(), nf).ok());
      ASSERT_TRUE(nt.apply_frames(Triad::gyroscope, in.data(), b.data() + 1, nf).ok());
      for (std::size_t i = 0; i < in.size(); ++i) {
        ASSERT_EQ(std::memcmp(&a[i], &ref[i], sizeof(T)), 0) << "value " << i;
        ASSERT_EQ(std::memcmp(&b[i + 1], &ref[i], sizeof(T)), 0) << "streaming, value " << i;
      }
      for (std::size_t s = 0; s < ns; ++s) {
        const std::uint64_t want = s + 1 == ns ? 1 : 0;
        ASSERT_EQ(v.non_finite_count(s, Triad::gyroscope), want) << "sensor " << s;
        ASSERT_EQ(nt.non_finite_count(s, Triad::gyroscope), want) << "streaming, sensor " << s;
      }
      v.reset_non_finite_counts();
      nt.reset_non_finite_counts();
    }
  }
}

TEST(StreamApplier, ManyFramesEverySensorCount) {
  for (SimdLevel level : levels()) {
    if (level == SimdLevel::portable) continue;
    check_many_frames<double>(level);
    check_many_frames<float>(level);
  }
}

template <typename T>
void check_non_finite(SimdLevel level, NonFinitePolicy policy, std::size_t n) {
  SCOPED_TRACE(std::string(to_string(level)) + (sizeof(T) == 4 ? " float" : " double") +
               (policy == NonFinitePolicy::replace ? " replace" : " propagate") + " n " +
               std::to_string(n));
  StreamApplierOptions o;
  o.non_finite = policy;
  o.replacement = -1234.5;
  StreamApplier a = make(2, level, o);
  std::mt19937_64 rng(5);
  const TriadCalibration cal = random_cal(rng);
  ASSERT_TRUE(a.set_calibration(0, Triad::accelerometer, cal).ok());
  ASSERT_TRUE(a.set_calibration(1, Triad::accelerometer, random_cal(rng)).ok());
  std::vector<T> in = random_samples<T>(rng, n);
  std::vector<T> clean(3 * n);
  ASSERT_TRUE(a.apply_aos(0, Triad::accelerometer, in.data(), clean.data(), n).ok());
  // One bad component in samples 0, 17, 18, 150 and n-1 (n is at least 20).
  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  std::vector<std::pair<std::size_t, T>> bad = {{0, nan}, {17, inf}, {18, -inf}};
  if (n > 150) bad.push_back({150, nan});
  bad.push_back({n - 1, inf});
  std::vector<bool> is_bad(n, false);
  for (auto [i, v] : bad) {
    in[3 * i + i % 3] = v;
    is_bad[i] = true;
  }
  auto check = [&](const std::vector<T>& got, const char* what) {
    for (std::size_t i = 0; i < n; ++i)
      for (int r = 0; r < 3; ++r) {
        const T g = got[3 * i + r];
        if (!is_bad[i]) {
          ASSERT_EQ(g, clean[3 * i + r]) << what << ": clean sample " << i << " changed";
        } else if (policy == NonFinitePolicy::replace) {
          ASSERT_EQ(g, T(-1234.5)) << what << ": sample " << i << " not replaced";
        } else {
          ASSERT_FALSE(std::isfinite(g)) << what << ": sample " << i << " component " << r;
        }
      }
  };
  std::uint64_t expected = 0;
  std::vector<T> out(3 * n);
  ASSERT_TRUE(a.apply_aos(0, Triad::accelerometer, in.data(), out.data(), n).ok());
  check(out, "AoS");
  EXPECT_EQ(a.non_finite_count(0, Triad::accelerometer), expected += bad.size());
  std::vector<T> ip = in;
  ASSERT_TRUE(a.apply_aos(0, Triad::accelerometer, ip.data(), ip.data(), n).ok());
  check(ip, "AoS in place");
  EXPECT_EQ(a.non_finite_count(0, Triad::accelerometer), expected += bad.size());
  // Sample by sample.
  for (std::size_t i = 0; i < n; ++i)
    ASSERT_TRUE(a.apply(0, Triad::accelerometer, &in[3 * i], &out[3 * i]).ok());
  check(out, "one sample");
  EXPECT_EQ(a.non_finite_count(0, Triad::accelerometer), expected += bad.size());
  // SoA.
  std::vector<T> x(n), y(n), z(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = in[3 * i];
    y[i] = in[3 * i + 1];
    z[i] = in[3 * i + 2];
  }
  ASSERT_TRUE(a.apply_soa(0, Triad::accelerometer, Soa3<const T>{x.data(), y.data(), z.data()},
                          Soa3<T>{x.data(), y.data(), z.data()}, n)
                  .ok());
  for (std::size_t i = 0; i < n; ++i) {
    out[3 * i] = x[i];
    out[3 * i + 1] = y[i];
    out[3 * i + 2] = z[i];
  }
  check(out, "SoA in place");
  EXPECT_EQ(a.non_finite_count(0, Triad::accelerometer), expected += bad.size());
  // Strided (stride 4 values).
  std::vector<T> rec(4 * n), orec(4 * n, T(3));
  for (std::size_t i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r) rec[4 * i + r] = in[3 * i + r];
  ASSERT_TRUE(a.apply_strided(0, Triad::accelerometer, rec.data(), 4 * sizeof(T), orec.data(),
                              4 * sizeof(T), n)
                  .ok());
  for (std::size_t i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) out[3 * i + r] = orec[4 * i + r];
    ASSERT_EQ(orec[4 * i + 3], T(3));
  }
  check(out, "strided");
  EXPECT_EQ(a.non_finite_count(0, Triad::accelerometer), expected += bad.size());
  // Frames: sensor 0 gets the bad samples, sensor 1 only clean ones.
  std::vector<T> fr(6 * n), fo(6 * n);
  const std::vector<T> other = random_samples<T>(rng, n);
  for (std::size_t f = 0; f < n; ++f)
    for (int r = 0; r < 3; ++r) {
      fr[6 * f + r] = in[3 * f + r];
      fr[6 * f + 3 + r] = other[3 * f + r];
    }
  ASSERT_TRUE(a.apply_frames(Triad::accelerometer, fr.data(), fo.data(), n).ok());
  for (std::size_t f = 0; f < n; ++f)
    for (int r = 0; r < 3; ++r) {
      out[3 * f + r] = fo[6 * f + r];
      ASSERT_TRUE(std::isfinite(fo[6 * f + 3 + r])) << "frame " << f << ": sensor 1 caught a NaN";
    }
  check(out, "frames");
  EXPECT_EQ(a.non_finite_count(0, Triad::accelerometer), expected += bad.size());
  EXPECT_EQ(a.non_finite_count(1, Triad::accelerometer), 0u);
  EXPECT_EQ(a.non_finite_count(0), expected);
  a.reset_non_finite_counts();
  EXPECT_EQ(a.non_finite_count(0), 0u);
}

TEST(StreamApplier, NonFiniteInputIsCountedAndPropagatedOrReplaced) {
  for (SimdLevel level : levels())
    for (NonFinitePolicy p : {NonFinitePolicy::propagate, NonFinitePolicy::replace}) {
      // 20 and 64 samples take apply_aos()'s inline path, 300 the library's.
      for (std::size_t n : {20, 64, 300}) {
        check_non_finite<double>(level, p, n);
        check_non_finite<float>(level, p, n);
      }
    }
}

TEST(StreamApplier, OverflowOfFiniteInputCountsAsNonFinite) {
  for (SimdLevel level : levels()) {
    StreamApplier a = make(1, level);
    TriadCalibration cal;
    cal.S = Mat3::Identity() * 1e30;
    ASSERT_TRUE(a.set_calibration(0, Triad::gyroscope, cal).ok());
    float in[6] = {1, 2, 3, 1e10f, 0, 0}, out[6];
    ASSERT_TRUE(a.apply_aos(0, Triad::gyroscope, in, out, 2).ok());
    EXPECT_EQ(out[0], 1e30f);
    EXPECT_TRUE(std::isinf(out[3]));  // 1e40 does not fit a float
    EXPECT_EQ(a.non_finite_count(0, Triad::gyroscope), 1u);
  }
}

// The one-sample apply() tests each component on its own: with a diagonal
// S, a value that overflows in one component leaves the other two finite,
// and that sample is still counted (and replaced), in every component,
// float and double, as by the batch.
template <typename T>
void check_one_sample_component_overflow(SimdLevel level) {
  StreamApplierOptions o;
  o.non_finite = NonFinitePolicy::replace;
  o.replacement = 5.0;
  StreamApplier a = make(1, level, o);
  TriadCalibration cal;
  cal.S = Mat3::Identity() * 1e30;
  ASSERT_TRUE(a.set_calibration(0, Triad::gyroscope, cal).ok());
  const T big = sizeof(T) == 4 ? T(1e10) : T(1e300);  // times 1e30: past the type's range
  std::uint64_t counted = 0;
  for (int r = 0; r < 3; ++r) {
    SCOPED_TRACE(std::string(to_string(level)) + (sizeof(T) == 4 ? " float" : " double") +
                 " component " + std::to_string(r));
    T in[3] = {1, 2, 3}, out[3] = {0, 0, 0};
    in[r] = big;
    ASSERT_TRUE(a.apply(0, Triad::gyroscope, in, out).ok());
    for (int k = 0; k < 3; ++k) EXPECT_EQ(out[k], T(5)) << "out[" << k << "]";
    EXPECT_EQ(a.non_finite_count(0, Triad::gyroscope), ++counted);
    // and a finite sample next to it is not counted
    const T fine[3] = {1, 2, 3};
    ASSERT_TRUE(a.apply(0, Triad::gyroscope, fine, out).ok());
    EXPECT_EQ(out[2], static_cast<T>(1e30) * T(3));
    EXPECT_EQ(a.non_finite_count(0, Triad::gyroscope), counted);
  }
}

TEST(StreamApplier, OneSampleCountsANonFiniteValueInAnyComponent) {
  for (SimdLevel level : levels()) {
    check_one_sample_component_overflow<double>(level);
    check_one_sample_component_overflow<float>(level);
  }
}

TEST(StreamApplier, ErrorsNameWhatIsWrongAndLeaveTheOutputAlone) {
  EXPECT_EQ(StreamApplier::create(0).error().code, ErrorCode::invalid_argument);
  StreamApplierOptions bad;
  bad.replacement = std::nan("");
  EXPECT_EQ(StreamApplier::create(2, bad).error().code, ErrorCode::invalid_argument);
  StreamApplier a = make(17, SimdLevel::automatic);
  TriadCalibration cal;
  cal.b = Vec3(1, 2, 3);
  ASSERT_TRUE(a.set_calibration(16, Triad::accelerometer, cal).ok());
  double in[3] = {1, 2, 3}, out[3] = {7, 7, 7};
  auto st = a.apply(17, Triad::accelerometer, in, out);
  EXPECT_EQ(st.error().code, ErrorCode::out_of_range);
  EXPECT_HAS(st.error().message, "sensor index 17");
  st = a.apply_aos(3, Triad::gyroscope, in, out, 1);
  EXPECT_EQ(st.error().code, ErrorCode::out_of_range);
  EXPECT_HAS(st.error().message, "sensor 3 has no gyroscope calibration");
  EXPECT_EQ(out[0], 7.0);
  st = a.apply_frames(Triad::accelerometer, in, out, 1);  // sensors 0..15 have none
  EXPECT_EQ(st.error().code, ErrorCode::out_of_range);
  EXPECT_EQ(out[0], 7.0);
  EXPECT_EQ(a.apply_aos(16, Triad::accelerometer, nullptr, out, 1).error().code,
            ErrorCode::invalid_argument);
  EXPECT_TRUE(
      a.apply_aos(16, Triad::accelerometer, static_cast<const double*>(nullptr), nullptr, 0).ok());
  EXPECT_EQ(
      a.apply_strided(16, Triad::accelerometer, in, 2 * sizeof(double), out, 24, 1).error().code,
      ErrorCode::invalid_argument);
  EXPECT_EQ(a.apply_strided(16, Triad::accelerometer, in, 25, out, 24, 1).error().code,
            ErrorCode::invalid_argument);
  TriadCalibration nanc;
  nanc.S(1, 2) = std::nan("");
  st = a.set_calibration(2, Triad::magnetometer, nanc);
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(st.error().message, "sensor 2 magnetometer");
  EXPECT_EQ(a.set_calibration(99, Triad::magnetometer, cal).error().code, ErrorCode::out_of_range);
  // Round trip and clearing.
  auto back = a.calibration(16, Triad::accelerometer);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->S, cal.S);
  EXPECT_EQ(back->b, cal.b);
  ASSERT_TRUE(a.apply(16, Triad::accelerometer, in, out).ok());
  EXPECT_EQ(out[0], 0.0);
  EXPECT_EQ(out[2], 0.0);
  ASSERT_TRUE(a.clear_calibration(16, Triad::accelerometer).ok());
  EXPECT_EQ(a.apply(16, Triad::accelerometer, in, out).error().code, ErrorCode::out_of_range);
  // The inline apply() of a slot without a calibration (never set, or
  // cleared): an error naming it, the output untouched, nothing counted as
  // non-finite (such a slot computes NaN and falls back to the library).
  for (std::size_t sensor : {std::size_t(5), std::size_t(16)}) {
    double od[3] = {7, 7, 7};
    float fi[3] = {1, 2, 3}, of[3] = {7, 7, 7};
    st = a.apply(sensor, Triad::accelerometer, in, od);
    EXPECT_EQ(st.error().code, ErrorCode::out_of_range);
    EXPECT_HAS(st.error().message,
               "sensor " + std::to_string(sensor) + " has no accelerometer calibration");
    EXPECT_EQ(a.apply(sensor, Triad::accelerometer, fi, of).error().code, ErrorCode::out_of_range);
    EXPECT_EQ(od[0], 7.0);
    EXPECT_EQ(of[2], 7.0f);
    EXPECT_EQ(a.non_finite_count(sensor), 0u);
  }
  EXPECT_EQ(a.calibration(16, Triad::accelerometer).error().code, ErrorCode::out_of_range);
  EXPECT_STREQ(to_string(Triad::magnetometer), "magnetometer");
  EXPECT_STREQ(to_string(SimdLevel::portable), "portable");
}

TEST(StreamApplier, ANewCalibrationIsUsedByTheNextCall) {
  StreamApplier a = make(1, SimdLevel::automatic);
  TriadCalibration A, B;
  B.S = Mat3::Identity() * 2.0;
  ASSERT_TRUE(a.set_calibration(0, Triad::gyroscope, A).ok());
  float v[3] = {1, 2, 3};
  ASSERT_TRUE(a.apply(0, Triad::gyroscope, v, v).ok());
  EXPECT_EQ(v[1], 2.0f);
  ASSERT_TRUE(a.set_calibration(0, Triad::gyroscope, B).ok());
  ASSERT_TRUE(a.apply(0, Triad::gyroscope, v, v).ok());
  EXPECT_EQ(v[1], 4.0f);
}

// Frames read every sensor's calibration from the triad's frame table, which
// set_calibration() and clear_calibration() keep with the slots: replaced,
// cleared and set again, on every kernel.
TEST(StreamApplier, FramesFollowSetReplaceAndClear) {
  for (SimdLevel level : levels()) {
    SCOPED_TRACE(to_string(level));
    StreamApplier a = make(19, level);
    TriadCalibration A, B;
    B.S = Mat3::Identity() * 2.0;
    B.b = Vec3(0.5, 0, 0);
    const std::size_t n = 19;
    std::vector<double> in(3 * n), out(3 * n, 7.0);
    for (std::size_t i = 0; i < in.size(); ++i) in[i] = static_cast<double>(i % 5);
    for (std::size_t s = 0; s < n; ++s) ASSERT_TRUE(a.set_calibration(s, Triad::gyroscope, A).ok());
    ASSERT_TRUE(a.apply_frames(Triad::gyroscope, in.data(), out.data(), 1).ok());
    EXPECT_EQ(out, in);
    ASSERT_TRUE(a.set_calibration(18, Triad::gyroscope, B).ok());  // replaced, still 19 present
    ASSERT_TRUE(a.set_calibration(18, Triad::gyroscope, B).ok());
    ASSERT_TRUE(a.apply_frames(Triad::gyroscope, in.data(), out.data(), 1).ok());
    EXPECT_EQ(out[3 * 18], 2.0 * (in[3 * 18] - 0.5));
    EXPECT_EQ(out[3 * 18 + 1], 2.0 * in[3 * 18 + 1]);
    EXPECT_EQ(out[3 * 17], in[3 * 17]);
    ASSERT_TRUE(a.clear_calibration(9, Triad::gyroscope).ok());
    ASSERT_TRUE(a.clear_calibration(9, Triad::gyroscope).ok());  // twice: counted once
    std::vector<double> untouched(3 * n, 7.0);
    Status st = a.apply_frames(Triad::gyroscope, in.data(), untouched.data(), 1);
    ASSERT_FALSE(st.ok());
    EXPECT_HAS(st.error().message, "sensor 9 has no gyroscope");
    EXPECT_EQ(st.error().code, ErrorCode::out_of_range);
    EXPECT_EQ(untouched, std::vector<double>(3 * n, 7.0));
    ASSERT_TRUE(a.set_calibration(9, Triad::gyroscope, B).ok());
    ASSERT_TRUE(a.apply_frames(Triad::gyroscope, in.data(), out.data(), 1).ok());
    EXPECT_EQ(out[3 * 9 + 2], 2.0 * in[3 * 9 + 2]);
    // Other triads have their own tables.
    EXPECT_FALSE(a.apply_frames(Triad::accelerometer, in.data(), out.data(), 1).ok());
  }
}

TEST(StreamApplier, NoAllocationOnAnyApplyPath) {
  for (SimdLevel level : levels()) {
    StreamApplierOptions o;
    o.non_finite = NonFinitePolicy::replace;
    o.streaming_store_bytes = 4096;
    StreamApplier a = make(40, level, o);  // > one stack block of frame sensors
    std::mt19937_64 rng(3);
    for (std::size_t s = 0; s < 40; ++s)
      ASSERT_TRUE(a.set_calibration(s, Triad::accelerometer, random_cal(rng)).ok());
    const std::size_t n = 4000;
    std::vector<double> d = random_samples<double>(rng, 40 * n), od(d.size());
    std::vector<float> f(d.begin(), d.end()), of(f.size());
    d[5] = std::nan("");
    f[7] = std::numeric_limits<float>::infinity();
    std::size_t allocations = 0;
    {
      test::CountAllocations count;
      bool ok = true;
      ok &= a.apply(1, Triad::accelerometer, d.data(), od.data()).ok();
      ok &= a.apply(1, Triad::accelerometer, f.data(), of.data()).ok();
      ok &= a.apply_aos(1, Triad::accelerometer, d.data(), od.data(), n).ok();
      ok &= a.apply_aos(1, Triad::accelerometer, f.data(), of.data(), n).ok();
      ok &= a.apply_aos(1, Triad::accelerometer, od.data(), od.data(), n).ok();
      ok &= a.apply_soa(2, Triad::accelerometer, Soa3<const double>{&d[0], &d[n], &d[2 * n]},
                        Soa3<double>{&od[0], &od[n], &od[2 * n]}, n)
                .ok();
      ok &= a.apply_soa(2, Triad::accelerometer, Soa3<const float>{&f[0], &f[n], &f[2 * n]},
                        Soa3<float>{&of[0], &of[n], &of[2 * n]}, n)
                .ok();
      ok &= a.apply_strided(3, Triad::accelerometer, d.data(), 48, od.data(), 48, n).ok();
      ok &= a.apply_strided(3, Triad::accelerometer, f.data(), 16, of.data(), 16, n).ok();
      ok &= a.apply_frames(Triad::accelerometer, d.data(), od.data(), n).ok();
      ok &= a.apply_frames(Triad::accelerometer, f.data(), of.data(), n).ok();
      ok &= a.non_finite_count(1) > 0;
      allocations = count.count();
      EXPECT_TRUE(ok);
    }
    EXPECT_EQ(allocations, 0u) << to_string(level);
  }
}

// The counter itself works (the test above could not pass by accident).
TEST(StreamApplier, AllocationCounterSeesAnAllocation) {
  test::CountAllocations count;
  auto p = std::make_unique<int>(3);
  EXPECT_EQ(count.count(), 1u);
  EXPECT_EQ(*p, 3);
}

// One writer swaps between A and B while readers apply: every batch must equal
// A's result or B's result whole (run under ThreadSanitizer in CI).
TEST(StreamApplierConcurrency, SwapsNeverTearABatch) {
  StreamApplier a = make(2, SimdLevel::automatic);
  std::mt19937_64 rng(42);
  const TriadCalibration A = random_cal(rng), B = random_cal(rng);
  ASSERT_TRUE(a.set_calibration(0, Triad::accelerometer, A).ok());
  ASSERT_TRUE(a.set_calibration(1, Triad::accelerometer, A).ok());
  const std::size_t n = 64;
  const std::vector<double> in = random_samples<double>(rng, 2 * n);
  const std::vector<float> inf(in.begin(), in.end());
  // Expected results under A and B (computed before the threads start).
  auto expect = [&](const TriadCalibration& cal, auto tag) {
    using T = decltype(tag);
    StreamApplier e = make(2, SimdLevel::automatic);
    EXPECT_TRUE(e.set_calibration(0, Triad::accelerometer, cal).ok());
    EXPECT_TRUE(e.set_calibration(1, Triad::accelerometer, cal).ok());
    std::vector<T> src(in.begin(), in.end()), out(src.size());
    EXPECT_TRUE(e.apply_frames(Triad::accelerometer, src.data(), out.data(), n).ok());
    return out;  // frames of 2 sensors == AoS of each sensor's samples interleaved
  };
  const std::vector<double> dA = expect(A, 0.0), dB = expect(B, 0.0);
  const std::vector<float> fA = expect(A, 0.0f), fB = expect(B, 0.0f);

  std::atomic<bool> stop{false};
  std::atomic<int> failures{0};
  std::atomic<long> seenA{0}, seenB{0}, batches{0};
  auto classify = [&](const auto& got, const auto& ea, const auto& eb, std::size_t off,
                      std::size_t stride, std::size_t count) {
    bool isA = true, isB = true;
    for (std::size_t i = 0; i < count; ++i)
      for (int r = 0; r < 3; ++r) {
        const std::size_t j = off + i * stride + r;
        isA = isA && got[3 * i + r] == ea[j];
        isB = isB && got[3 * i + r] == eb[j];
      }
    if (isA) ++seenA;
    if (isB) ++seenB;
    if (!isA && !isB) ++failures;
    ++batches;
  };
  auto reader = [&](int kind) {
    std::vector<double> d(6 * n);
    std::vector<float> f(6 * n);
    while (!stop.load(std::memory_order_relaxed)) {
      if (kind == 0) {
        // AoS double of sensor 0's samples (frame slots 0, 2, 4, ...).
        std::vector<double>& src = d;
        for (std::size_t i = 0; i < n; ++i)
          for (int r = 0; r < 3; ++r) src[3 * i + r] = in[6 * i + r];
        if (!a.apply_aos(0, Triad::accelerometer, src.data(), src.data(), n).ok()) ++failures;
        classify(src, dA, dB, 0, 6, n);
      } else if (kind == 1) {
        // SoA float of sensor 1's samples.
        float* x = f.data();
        float* y = x + n;
        float* z = y + n;
        for (std::size_t i = 0; i < n; ++i) {
          x[i] = inf[6 * i + 3];
          y[i] = inf[6 * i + 4];
          z[i] = inf[6 * i + 5];
        }
        if (!a.apply_soa(1, Triad::accelerometer, Soa3<const float>{x, y, z}, Soa3<float>{x, y, z},
                         n)
                 .ok())
          ++failures;
        std::vector<float> got(3 * n);
        for (std::size_t i = 0; i < n; ++i) {
          got[3 * i] = x[i];
          got[3 * i + 1] = y[i];
          got[3 * i + 2] = z[i];
        }
        classify(got, fA, fB, 3, 6, n);
      } else if (kind == 3) {
        // Frames of both sensors, double; each sensor's samples are all A or all B.
        std::vector<double>& o = d;
        if (!a.apply_frames(Triad::accelerometer, in.data(), o.data(), n).ok()) ++failures;
        for (std::size_t j = 0; j < 2; ++j) {
          std::vector<double> got(3 * n);
          for (std::size_t i = 0; i < n; ++i)
            for (int r = 0; r < 3; ++r) got[3 * i + r] = o[6 * i + 3 * j + r];
          classify(got, dA, dB, 3 * j, 6, n);
        }
      } else {
        // One sample, double.
        double o[3];
        if (!a.apply(0, Triad::accelerometer, in.data(), o).ok()) ++failures;
        classify(o, dA, dB, 0, 6, 1);
      }
    }
  };
  std::vector<std::thread> readers;
  for (int k = 0; k < 4; ++k) readers.emplace_back(reader, k);
  const auto t_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(400);
  long swaps = 0;
  while (std::chrono::steady_clock::now() < t_end || seenB.load() == 0 || seenA.load() == 0) {
    const TriadCalibration& c = swaps % 2 ? A : B;
    if (!a.set_calibration(0, Triad::accelerometer, c).ok()) ++failures;
    if (!a.set_calibration(1, Triad::accelerometer, c).ok()) ++failures;
    ++swaps;
    if (std::chrono::steady_clock::now() > t_end + std::chrono::seconds(20)) break;
  }
  stop = true;
  for (auto& t : readers) t.join();
  EXPECT_EQ(failures.load(), 0) << "torn or failed batches out of " << batches.load();
  EXPECT_GT(seenA.load(), 0);
  EXPECT_GT(seenB.load(), 0);
  EXPECT_GT(swaps, 10);
}

}  // namespace
}  // namespace imucal
