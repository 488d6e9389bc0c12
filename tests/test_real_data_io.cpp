// Reading the real reference recordings of shared/data with recording_io.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <string>

#include "imucal/recording_io.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

using test::data_dir;

std::string data_file(const std::string& rel) { return data_dir() + "/" + rel; }

// Logs the timing of a recording (rate, bursts, gaps) to the test output.
void report_timing(const std::string& name, const TimingReport& t) {
  std::size_t missing = 0;
  for (const auto& g : t.gaps) missing += g.missing;
  std::cout << "[ timing   ] " << name << ": " << t.sample_rate_hz << " Hz (median step "
            << t.median_dt_s << " s, mean " << t.mean_dt_s << " s, "
            << (t.bursty ? "bursty" : "regular") << "), steps " << t.min_dt_s << " .. "
            << t.max_dt_s << " s, " << t.gaps.size() << " gaps, ~" << missing
            << " samples missing, max clock deviation " << t.max_clock_deviation_s << " s\n";
  for (std::size_t i = 0; i < t.gaps.size() && i < 3; ++i)
    std::cout << "[ timing   ]   gap before sample " << t.gaps[i].index << ": "
              << t.gaps[i].t_before_s << " -> " << t.gaps[i].t_after_s << " s ("
              << t.gaps[i].duration_s << " s, ~" << t.gaps[i].missing << " missing)\n";
}

TEST(RealDataIo, Mpu6050StaticXUp) {
  IMUCAL_REQUIRE_DATA();
  const std::string path = data_file("mpu6050_static/mpu6050_static_z-pointing-front-and-x-up.csv");
  CsvReadInfo info;
  auto r = read_recording_csv(path, {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Recording& rec = *r;
  ASSERT_EQ(rec.size(), 13181u);
  ASSERT_TRUE(rec.has_gyro());
  ASSERT_TRUE(rec.has_temp());
  EXPECT_FALSE(rec.has_mag());
  EXPECT_TRUE(info.has_header);
  EXPECT_EQ(info.first_data_line, 2u);
  const char* want[] = {"t", "ax", "ay", "az", "gx", "gy", "gz", "temp"};
  ASSERT_EQ(info.columns.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(info.columns[i].canonical, want[i]);
  EXPECT_EQ(info.columns[7].name, "temp_C");

  // First row: 0.0111143348,-0.996826172,0.0261230469,0.00805664062,
  //            4.51908397,0.0839694656,1.28244275,25.0005882
  EXPECT_EQ(rec.t_s[0], 0.0111143348);
  EXPECT_EQ(rec.accel[0], Vec3(-0.996826172, 0.0261230469, 0.00805664062));
  EXPECT_EQ(rec.gyro[0], Vec3(4.51908397, 0.0839694656, 1.28244275));
  EXPECT_EQ(rec.temp_C[0], 25.0005882);
  // Last row:
  // 132.44727,-0.991210938,0.0244140625,0.00366210938,4.59541985,-0.152671756,1,24.9064706
  EXPECT_EQ(rec.t_s.back(), 132.44727);
  EXPECT_EQ(rec.accel.back(), Vec3(-0.991210938, 0.0244140625, 0.00366210938));
  EXPECT_EQ(rec.gyro.back(), Vec3(4.59541985, -0.152671756, 1.0));
  EXPECT_EQ(rec.temp_C.back(), 24.9064706);

  auto t = rec.timing();
  ASSERT_TRUE(t.ok()) << t.error().message;
  report_timing("mpu6050 x-up", *t);
  // Host timestamps in bursts (median step ~2.1 ms): the nominal rate is the
  // mean rate, 13180 steps over 132.436 s = 99.52 Hz (the data set's "~99.3 Hz").
  EXPECT_TRUE(t->bursty);
  EXPECT_NEAR(t->sample_rate_hz, 99.52, 0.01);
  EXPECT_NEAR(t->sample_rate_hz, 99.3, 1.0);
  EXPECT_NEAR(t->median_dt_s, 0.00209, 0.00001);
  EXPECT_DOUBLE_EQ(t->duration_s, 132.44727 - 0.0111143348);
  // The longest step, 0.2526 s, comes between samples 11 and 12 (rows 13, 14).
  EXPECT_DOUBLE_EQ(t->max_dt_s, 0.285915186 - 0.0333395912);
  EXPECT_TRUE(t->gaps.empty());  // single steps of bursty timestamps are not gaps
  EXPECT_EQ(rec.t_s[11], 0.0333395912);
  EXPECT_EQ(rec.t_s[12], 0.285915186);
}

TEST(RealDataIo, Mpu6050StaticYDown) {
  IMUCAL_REQUIRE_DATA();
  const std::string path =
      data_file("mpu6050_static/mpu6050_static_z-pointing-front-and-y-down.csv");
  auto r = read_recording_csv(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Recording& rec = *r;
  ASSERT_EQ(rec.size(), 10178u);
  ASSERT_TRUE(rec.has_gyro());
  ASSERT_TRUE(rec.has_temp());
  // First row: 0,0.0288085938,1.01904297,0.046875,7.00763359,0.0687022901,1.06870229,24.9064706
  EXPECT_EQ(rec.t_s[0], 0.0);
  EXPECT_EQ(rec.accel[0], Vec3(0.0288085938, 1.01904297, 0.046875));
  EXPECT_EQ(rec.gyro[0], Vec3(7.00763359, 0.0687022901, 1.06870229));
  EXPECT_EQ(rec.temp_C[0], 24.9064706);
  EXPECT_EQ(rec.t_s.back(), 102.385405);

  auto t = rec.timing();
  ASSERT_TRUE(t.ok()) << t.error().message;
  report_timing("mpu6050 y-down", *t);
  EXPECT_TRUE(t->bursty);
  EXPECT_NEAR(t->sample_rate_hz, 99.40, 0.01);  // 10177 steps over 102.385 s
  EXPECT_NEAR(t->sample_rate_hz, 99.3, 1.0);
  EXPECT_NEAR(t->max_dt_s, 0.0714, 0.0001);
  EXPECT_TRUE(t->gaps.empty());  // bursty
}

TEST(RealDataIo, Mpu6050WriteReadRoundTrip) {
  IMUCAL_REQUIRE_DATA();
  auto r = read_recording_csv(
      data_file("mpu6050_static/mpu6050_static_z-pointing-front-and-y-down.csv"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const std::string out = test::tmp_dir() + "/realio_roundtrip.csv";
  ASSERT_TRUE(write_recording_csv(out, *r).ok());
  auto back = read_recording_csv(out);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->size(), r->size());
  for (std::size_t i = 0; i < r->size(); ++i) {
    ASSERT_EQ(back->t_s[i], r->t_s[i]) << i;
    ASSERT_EQ(back->accel[i], r->accel[i]) << i;
    ASSERT_EQ(back->gyro[i], r->gyro[i]) << i;
    ASSERT_EQ(back->temp_C[i], r->temp_C[i]) << i;
  }
  std::filesystem::remove(out);
}

TEST(RealDataIo, Mpu9250SixPositionTestData) {
  IMUCAL_REQUIRE_DATA();
  const std::string path = data_file("mpu9250_six_position/six_position_test_data_1_zup_60s.csv");
  // Line 1 is a title, line 2 the broken header "time (s)x (g),y (g),z (g)".
  CsvReadOptions opt;
  opt.skip_lines = 2;
  opt.columns = {"t", "ax", "ay", "az"};
  CsvReadInfo info;
  auto r = read_recording_csv(path, opt, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Recording& rec = *r;
  ASSERT_EQ(rec.size(), 10763u);
  EXPECT_FALSE(rec.has_gyro());
  EXPECT_FALSE(rec.has_temp());
  EXPECT_FALSE(info.has_header);
  EXPECT_EQ(info.first_data_line, 3u);
  // First row: 0.011778593063354492,0.1005859375,0.063720703125,0.78173828125
  EXPECT_EQ(rec.t_s[0], 0.011778593063354492);
  EXPECT_EQ(rec.accel[0], Vec3(0.1005859375, 0.063720703125, 0.78173828125));
  EXPECT_EQ(rec.t_s.back(), 60.003469467163086);

  auto t = rec.timing();
  ASSERT_TRUE(t.ok()) << t.error().message;
  report_timing("mpu9250 z-up", *t);
  EXPECT_FALSE(t->bursty);
  EXPECT_NEAR(t->sample_rate_hz, 181.84, 0.05);  // median step 5.499 ms (python loop)
  EXPECT_NEAR(t->max_dt_s, 0.0280, 0.0001);

  // With only the title skipped, the broken header is detected and the
  // explicit names replace it: the same recording.
  opt.skip_lines = 1;
  auto r1 = read_recording_csv(path, opt, &info);
  ASSERT_TRUE(r1.ok()) << r1.error().message;
  EXPECT_TRUE(info.has_header);
  EXPECT_EQ(info.header_line, 2u);
  ASSERT_EQ(r1->size(), rec.size());
  EXPECT_EQ(r1->t_s, rec.t_s);
  EXPECT_EQ(r1->accel, rec.accel);

  // Without the explicit names the broken header is an error that says why.
  CsvReadOptions bare;
  bare.skip_lines = 1;
  auto bad = read_recording_csv(path, bare);
  ASSERT_FALSE(bad.ok());
  EXPECT_HAS(bad.error().message,
             path + ":2:1: no sensor columns: none of accelerometer (ax, ay, az)");
  EXPECT_EQ(bad.error().code, ErrorCode::parse);
}

TEST(RealDataIo, Icm20948HeaderlessCounts) {
  IMUCAL_REQUIRE_DATA();
  CsvReadOptions opt;
  opt.columns = {"ax", "ay", "az"};
  opt.sample_rate_hz = 5.0;
  CsvReadInfo info;
  auto r = read_recording_csv(data_file("icm20948_magneto/icm_20948_cal_acc.csv"), opt, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Recording& rec = *r;
  ASSERT_EQ(rec.size(), 300u);  // CRLF line ends
  EXPECT_FALSE(info.has_header);
  EXPECT_TRUE(info.time_from_sample_rate);
  EXPECT_EQ(rec.accel[0], Vec3(-1416, 6632, 15360));
  EXPECT_EQ(rec.accel.back(), Vec3(-15472, 4296, -1664));
  EXPECT_EQ(rec.t_s[0], 0.0);
  EXPECT_EQ(rec.t_s[1], 0.2);
  EXPECT_EQ(rec.t_s.back(), 299.0 / 5.0);
  auto t = rec.timing();
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_NEAR(t->sample_rate_hz, 5.0, 1e-9);
  EXPECT_TRUE(t->gaps.empty());
}

TEST(RealDataIo, ImucalFerrarisSession) {
  IMUCAL_REQUIRE_DATA();
  // Header n_samples,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z: no time column.
  CsvReadOptions opt;
  opt.sample_rate_hz = 102.4;
  CsvReadInfo info;
  auto r =
      read_recording_csv(data_file("imucal_ferraris/example_ferraris_session.csv"), opt, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Recording& rec = *r;
  ASSERT_EQ(rec.size(), 10376u);  // samples 0 .. 10375
  ASSERT_TRUE(rec.has_gyro());
  EXPECT_FALSE(rec.has_temp());
  EXPECT_EQ(info.columns[0].name, "n_samples");
  EXPECT_EQ(info.columns[0].canonical, "");
  EXPECT_EQ(info.columns[1].canonical, "gx");
  EXPECT_EQ(info.columns[4].canonical, "ax");
  // First row:
  // 0,-0.6103515625,-0.30517578125,0.06103515625,10.332114257812501,-0.5795947265625,0.51732421875
  EXPECT_EQ(rec.gyro[0], Vec3(-0.6103515625, -0.30517578125, 0.06103515625));
  EXPECT_EQ(rec.accel[0], Vec3(10.332114257812501, -0.5795947265625, 0.51732421875));
  EXPECT_EQ(rec.accel.back(), Vec3(0.45984375, -0.5700146484375, 10.432705078125));
  EXPECT_EQ(rec.t_s.back(), 10375.0 / 102.4);
  auto t = rec.timing();
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_NEAR(t->sample_rate_hz, 102.4, 1e-9);
  EXPECT_TRUE(t->gaps.empty());
}

TEST(RealDataIo, ImucalAnnotatedSessionIgnoresLabelColumns) {
  IMUCAL_REQUIRE_DATA();
  // Header part,samples,acc_x,...,gyr_z; "part" holds text labels (x_a, z_rot, ...).
  CsvReadOptions opt;
  opt.sample_rate_hz = 204.8;
  auto r = read_recording_csv(data_file("imucal_ferraris/annotated_session.csv"), opt);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 9414u);
  ASSERT_TRUE(r->has_gyro());
  EXPECT_EQ(r->accel[0], Vec3(-2052, -28, -73));
  EXPECT_EQ(r->gyro[0], Vec3(1, 0, -5));
  EXPECT_EQ(r->accel.back(), Vec3(-45, 23, 2061));
}

}  // namespace
}  // namespace imucal
