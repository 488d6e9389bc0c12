// Zero allocations on the hot paths of the C API: the stream applier's apply functions and
// the pose monitor's push / push_batch / feedback, counted with the test binary's global
// operator new (tests/alloc_counter.hpp), which also sees the allocations made inside
// libimucal_c and libimucal. Each test first proves that the counter sees an allocation the
// C API makes (a failing call builds its message; create allocates the handle).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "alloc_counter.hpp"
#include "imucal.h"

namespace {

constexpr std::size_t kSensors = 17;
constexpr std::size_t kN = 257;

struct Applier {
  imucal_stream_applier* h = nullptr;
  ~Applier() { imucal_stream_applier_destroy(h); }
};
struct Cal {
  imucal_calibration* h = nullptr;
  ~Cal() { imucal_calibration_destroy(h); }
};
struct Monitor {
  imucal_pose_monitor* h = nullptr;
  ~Monitor() { imucal_pose_monitor_destroy(h); }
};

// Every apply function of one kernel, with NaN samples so that the non-finite path (scan,
// count, replace) runs too.
void expect_no_allocation(imucal_simd_level level, imucal_non_finite_policy policy) {
  SCOPED_TRACE(imucal_simd_level_name(level));
  imucal_stream_applier_options o;
  imucal_stream_applier_options_init(&o);
  o.simd = level;
  o.non_finite = policy;
  o.replacement = 0.5;
  Applier a;
  {
    imucal::test::CountAllocations count;
    ASSERT_EQ(imucal_stream_applier_create(kSensors, &o, &a.h), IMUCAL_OK)
        << imucal_last_error_message();
    EXPECT_GT(count.count(), 0u) << "the counter must see the C API's allocations";
  }
  const double S[9] = {1.01, 0.02, -0.01, 0.0, 0.99, 0.03, 0.01, -0.02, 1.02};
  const double b[3] = {0.02, -0.03, 0.01};
  Cal cal;
  ASSERT_EQ(imucal_calibration_create(S, b, &cal.h), IMUCAL_OK);
  for (std::size_t j = 0; j < kSensors; ++j)
    for (imucal_triad t :
         {IMUCAL_TRIAD_ACCELEROMETER, IMUCAL_TRIAD_GYROSCOPE, IMUCAL_TRIAD_MAGNETOMETER})
      ASSERT_EQ(imucal_stream_applier_set_calibration(a.h, j, t, cal.h), IMUCAL_OK);

  std::vector<double> d(3 * kN * kSensors), od(d.size());
  std::vector<float> f(d.size()), of(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    d[i] = std::sin(0.37 * static_cast<double>(i));
    f[i] = static_cast<float>(d[i]);
  }
  d[7] = NAN;
  f[8] = INFINITY;
  std::vector<double> rec(5 * kN);
  std::vector<float> recf(5 * kN);
  for (std::size_t i = 0; i < rec.size(); ++i) recf[i] = static_cast<float>(rec[i] = 0.01 * i);
  const auto acc = IMUCAL_TRIAD_ACCELEROMETER;
  const auto gyr = IMUCAL_TRIAD_GYROSCOPE;

  // warm-up: every function once
  int calls = 0;
  auto run = [&] {
    int ok = 0;
    ok += imucal_stream_applier_apply_f64(a.h, 3, acc, d.data(), od.data()) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_f32(a.h, 3, acc, f.data(), of.data()) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_aos_f64(a.h, 1, acc, d.data(), od.data(), kN) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_aos_f64(a.h, 1, gyr, od.data(), od.data(), kN) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_aos_f32(a.h, 2, acc, f.data(), of.data(), kN) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_soa_f64(a.h, 4, acc, &d[0], &d[kN], &d[2 * kN], &od[0],
                                              &od[kN], &od[2 * kN], kN) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_soa_f32(a.h, 4, acc, &f[0], &f[kN], &f[2 * kN], &of[0],
                                              &of[kN], &of[2 * kN], kN) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_strided_f64(a.h, 5, acc, &rec[1], 5 * sizeof(double), &rec[1],
                                                  5 * sizeof(double), kN) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_strided_f32(a.h, 5, acc, &recf[1], 5 * sizeof(float),
                                                  &recf[1], 5 * sizeof(float), kN) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_frames_f64(a.h, acc, d.data(), od.data(), kN) == IMUCAL_OK;
    ok += imucal_stream_applier_apply_frames_f32(a.h, gyr, f.data(), of.data(), kN) == IMUCAL_OK;
    std::uint64_t c = 0;
    ok += imucal_stream_applier_non_finite_count(a.h, 1, acc, &c) == IMUCAL_OK;
    ok += imucal_stream_applier_non_finite_count_sensor(a.h, 1, &c) == IMUCAL_OK;
    calls = 13;
    return ok;
  };
  ASSERT_EQ(run(), 13) << imucal_last_error_message();
  {
    imucal::test::CountAllocations count;
    const int ok = run();
    EXPECT_EQ(count.count(), 0u);
    EXPECT_EQ(ok, calls);
  }
  std::uint64_t nf = 0;
  ASSERT_EQ(imucal_stream_applier_non_finite_count_sensor(a.h, 1, &nf), IMUCAL_OK);
  EXPECT_GT(nf, 0u) << "the NaN path ran";
  {
    // replacing a calibration does not allocate either (stream_applier.hpp)
    imucal::test::CountAllocations count;
    EXPECT_EQ(imucal_stream_applier_set_calibration(a.h, 0, acc, cal.h), IMUCAL_OK);
    EXPECT_EQ(imucal_stream_applier_reset_non_finite_counts(a.h), IMUCAL_OK);
    EXPECT_EQ(count.count(), 0u);
  }
  {
    // a failure builds its message: the counter sees it
    imucal::test::CountAllocations count;
    EXPECT_EQ(imucal_stream_applier_apply_aos_f64(a.h, 1000, acc, d.data(), od.data(), kN),
              IMUCAL_ERR_OUT_OF_RANGE);
    EXPECT_GT(count.count(), 0u);
  }
}

TEST(CapiNoAlloc, StreamApplierApplyPortable) {
  expect_no_allocation(IMUCAL_SIMD_PORTABLE, IMUCAL_NON_FINITE_PROPAGATE);
  expect_no_allocation(IMUCAL_SIMD_PORTABLE, IMUCAL_NON_FINITE_REPLACE);
}

TEST(CapiNoAlloc, StreamApplierApplyAvx2) {
  if (!imucal_simd_level_supported(IMUCAL_SIMD_AVX2)) GTEST_SKIP() << "no AVX2 here";
  expect_no_allocation(IMUCAL_SIMD_AVX2, IMUCAL_NON_FINITE_PROPAGATE);
  expect_no_allocation(IMUCAL_SIMD_AVX2, IMUCAL_NON_FINITE_REPLACE);
  if (imucal_simd_level_supported(IMUCAL_SIMD_AVX512)) {
    expect_no_allocation(IMUCAL_SIMD_AVX512, IMUCAL_NON_FINITE_PROPAGATE);
    expect_no_allocation(IMUCAL_SIMD_AVX512, IMUCAL_NON_FINITE_REPLACE);
  }
}

TEST(CapiNoAlloc, PoseMonitorPushBatchFeedback) {
  imucal_pose_monitor_options o;
  imucal_pose_monitor_options_init(&o);
  o.sample_rate_hz = 100.0;
  const double S[9] = {1.01, 0, 0, 0, 0.99, 0, 0, 0, 1.0};
  const double b[3] = {0.01, 0, -0.02};
  Cal cal;
  ASSERT_EQ(imucal_calibration_create(S, b, &cal.h), IMUCAL_OK);
  o.accel_calibration = cal.h;
  Monitor m;
  {
    imucal::test::CountAllocations count;
    ASSERT_EQ(imucal_pose_monitor_create(&o, &m.h), IMUCAL_OK) << imucal_last_error_message();
    EXPECT_GT(count.count(), 0u) << "the counter must see the C API's allocations";
  }
  constexpr std::size_t n = 300;  // three windows
  std::vector<double> t(n), acc(3 * n), gyro(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = 0.01 * static_cast<double>(i);
    acc[3 * i] = 0.01 * std::sin(0.1 * i);
    acc[3 * i + 1] = -0.02;
    acc[3 * i + 2] = 1.0 + 0.001 * std::cos(0.3 * i);
    gyro[3 * i] = 0.1 * std::sin(0.2 * i);
    gyro[3 * i + 1] = 0.05;
    gyro[3 * i + 2] = -0.1;
  }
  imucal_pose_feedback fb;
  fb.struct_size = sizeof fb;
  // warm-up: fill the window once
  ASSERT_EQ(imucal_pose_monitor_push_batch(m.h, t.data(), acc.data(), gyro.data(), n, &fb),
            IMUCAL_OK);
  ASSERT_TRUE(fb.window_full);
  {
    imucal::test::CountAllocations count;
    int ok = 0;
    for (std::size_t i = 0; i < n; ++i) {
      ok += imucal_pose_monitor_push(m.h, t[i] + 3.0, &acc[3 * i], &gyro[3 * i], &fb) == IMUCAL_OK;
      ok += imucal_pose_monitor_push(m.h, t[i] + 3.0, &acc[3 * i], nullptr, nullptr) == IMUCAL_OK;
    }
    ok += imucal_pose_monitor_push_batch(m.h, t.data(), acc.data(), gyro.data(), n, &fb) ==
          IMUCAL_OK;
    ok += imucal_pose_monitor_push_batch(m.h, nullptr, acc.data(), nullptr, n, nullptr) ==
          IMUCAL_OK;
    ok += imucal_pose_monitor_feedback(m.h, &fb) == IMUCAL_OK;
    EXPECT_EQ(count.count(), 0u);
    EXPECT_EQ(ok, static_cast<int>(2 * n + 3));
  }
  EXPECT_TRUE(fb.valid);
  EXPECT_NEAR(fb.magnitude, 1.0, 0.05);
  {
    // a rejected (non-finite) sample is an error with a message: the counter sees it
    const double bad[3] = {NAN, 0, 1};
    imucal::test::CountAllocations count;
    EXPECT_EQ(imucal_pose_monitor_push(m.h, 9.0, bad, nullptr, &fb), IMUCAL_ERR_INVALID_ARGUMENT);
    EXPECT_GT(count.count(), 0u);
  }
}

}  // namespace
