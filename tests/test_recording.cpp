#include <gtest/gtest.h>

#include <cmath>

#include "imucal/recording.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {
Recording regular(std::size_t n, double rate) {
  Recording r;
  for (std::size_t i = 0; i < n; ++i) {
    Sample s;
    s.t_s = static_cast<double>(i) / rate;
    s.accel = Vec3(0, 0, 1);
    s.gyro = Vec3(0.1, 0.2, 0.3);
    EXPECT_TRUE(r.push_back(s).ok());
  }
  return r;
}
}  // namespace

TEST(Recording, PushAndSample) {
  Recording r = regular(10, 100);
  EXPECT_EQ(r.size(), 10u);
  EXPECT_TRUE(r.has_gyro());
  EXPECT_FALSE(r.has_mag());
  EXPECT_FALSE(r.has_temp());
  const Sample s = r.sample(3);
  EXPECT_DOUBLE_EQ(s.t_s, 0.03);
  ASSERT_TRUE(s.gyro.has_value());
  EXPECT_FALSE(s.mag.has_value());
  EXPECT_TRUE(r.validate().ok());
}

TEST(Recording, PushRejectsChannelMismatch) {
  Recording r = regular(2, 100);
  Sample s;
  s.t_s = 1.0;
  auto st = r.push_back(s);
  ASSERT_FALSE(st.ok());
  EXPECT_HAS(st.error().message, "sample 2 lacks channel 'gyro'");
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  s.gyro = Vec3::Zero();
  s.mag = Vec3::Zero();
  st = r.push_back(s);
  ASSERT_FALSE(st.ok());
  EXPECT_HAS(st.error().message, "carries channel 'mag'");
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(r.size(), 2u);  // nothing half-appended
  EXPECT_TRUE(r.validate().ok());
}

TEST(Recording, TimingAndGaps) {
  Recording r = regular(1000, 200);
  // Drop 5 samples after index 500: shift the rest by 5 periods.
  for (std::size_t i = 500; i < r.size(); ++i) r.t_s[i] += 5.0 / 200.0;
  auto t = r.timing();
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t->sample_rate_hz, 200.0, 1e-9);
  ASSERT_EQ(t->gaps.size(), 1u);
  EXPECT_EQ(t->gaps[0].index, 500u);
  EXPECT_EQ(t->gaps[0].missing, 5u);
  EXPECT_NEAR(t->gaps[0].duration_s, 6.0 / 200.0, 1e-12);
  EXPECT_NEAR(t->duration_s, 1004.0 / 200.0, 1e-9);
}

TEST(Recording, BurstyTimestampsUseTheMeanStep) {
  // Host-side timestamps of buffered reads: 5 samples 2 ms apart, then a 42 ms
  // pause, i.e. 100 Hz on average.
  Recording r;
  double t = 0.0;
  for (int i = 0; i < 500; ++i) {
    Sample s;
    s.t_s = t;
    t += (i % 5 == 4) ? 0.042 : 0.002;
    ASSERT_TRUE(r.push_back(s).ok());
  }
  auto tm = r.timing();
  ASSERT_TRUE(tm.ok());
  EXPECT_TRUE(tm->bursty);
  EXPECT_NEAR(tm->median_dt_s, 0.002, 1e-12);
  EXPECT_NEAR(tm->sample_rate_hz, 100.0, 1.0);
  EXPECT_TRUE(tm->gaps.empty());
  EXPECT_NEAR(tm->max_clock_deviation_s, 0.032, 0.002);  // 4th of a burst: 8 ms vs 40 ms
  Recording regular_rec = regular(100, 100);
  EXPECT_FALSE(regular_rec.timing()->bursty);
}

TEST(Recording, TimingNeedsTwoIncreasingSamples) {
  Recording r = regular(1, 100);
  EXPECT_ERROR(r.timing(), ErrorCode::invalid_argument, "at least 2 samples");
  r = regular(5, 100);
  r.t_s[3] = r.t_s[2];
  auto t = r.timing();
  ASSERT_FALSE(t.ok());
  EXPECT_HAS(t.error().message, "sample 3: timestamp");
  EXPECT_EQ(t.error().code, ErrorCode::invalid_argument);
}

TEST(Recording, ValidateNamesSampleAndChannel) {
  Recording r = regular(5, 100);
  r.gyro[4].x() = std::numeric_limits<double>::infinity();
  auto st = r.validate();
  ASSERT_FALSE(st.ok());
  EXPECT_HAS(st.error().message, "sample 4: channel 'gyro' is not finite");
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  r = regular(5, 100);
  r.accel.pop_back();
  EXPECT_ERROR(r.validate(), ErrorCode::invalid_argument, "'accel' has 4 samples");
  // No accelerometer is fine when another triad is there (a magnetometer
  // log), but a recording needs one triad.
  r = regular(5, 100);
  r.accel.clear();
  EXPECT_TRUE(r.validate().ok()) << r.validate().error().message;
  EXPECT_EQ(r.sample(2).accel, Vec3::Zero());
  r.gyro.clear();
  r.mag.clear();
  ASSERT_FALSE(r.validate().ok());
  EXPECT_ERROR(r.validate(), ErrorCode::invalid_argument, "no sensor channel");
  r = regular(5, 100);
  r.t_s[2] = 0.0;
  EXPECT_ERROR(r.validate(), ErrorCode::invalid_argument,
               "sample 2: timestamp 0 s does not increase");
}

TEST(Recording, Slice) {
  Recording r = regular(10, 100);
  Recording s = r.slice(2, 5);
  EXPECT_EQ(s.size(), 3u);
  EXPECT_EQ(s.gyro.size(), 3u);
  EXPECT_DOUBLE_EQ(s.t_s[0], r.t_s[2]);
  EXPECT_EQ(r.slice(8, 100).size(), 2u);
  EXPECT_EQ(r.slice(7, 3).size(), 0u);
}
