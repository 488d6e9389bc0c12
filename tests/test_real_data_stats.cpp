// Statistics of the real MPU-6050 still recordings (shared/data/mpu6050_static).
//
// REFERENCE.md of that folder publishes the author's per-axis means and sample
// standard deviations for the 10-minute recording, which is not among the files
// shipped in the folder; for the two recordings that are shipped, the expected
// values below were computed independently of libimucal (Python: exact rational
// mean with fractions.Fraction, statistics.stdev for the sample std, ddof = 1).
// The 10-minute figures are still used as a plausibility band for the noise.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "imucal/recording_io.hpp"
#include "imucal/statistics.hpp"
#include "imucal/still.hpp"
#include "test_util.hpp"

using namespace imucal;
using imucal::test::data_dir;

namespace {

struct Expected {
  const char* file;
  std::size_t rows;
  Vec3 acc_mean, acc_std, gyr_mean, gyr_std;
};

const Expected kFiles[] = {
    {"mpu6050_static_z-pointing-front-and-x-up.csv", 13181,
     Vec3(-0.9964490975519308, 0.024974654273492148, -0.002713348641006752),
     Vec3(0.003004247654914072, 0.0030698945787640307, 0.005149981803293017),
     Vec3(4.54478717062059, 0.06584946758246718, 1.1104956184721189),
     Vec3(0.1264239590258624, 0.09610591103926693, 0.11422641967338354)},
    {"mpu6050_static_z-pointing-front-and-y-down.csv", 10178,
     Vec3(0.03503552296473767, 1.0132079405874435, 0.04934295996110238),
     Vec3(0.003153513424155924, 0.003098274335242687, 0.005090689683230167),
     Vec3(4.546501284875221, 0.06504299800505699, 1.1092357561249755),
     Vec3(0.13668036282839538, 0.09185941561755331, 0.11274338271252676)},
};

void expect_rel(const Vec3& got, const Vec3& want, double rel, const char* what) {
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(got(i), want(i), rel * std::abs(want(i))) << what << " axis " << i;
}

}  // namespace

TEST(RealDataStats, Mpu6050StillRecordingsMeansAndStd) {
  IMUCAL_REQUIRE_DATA();
  for (const auto& e : kFiles) {
    SCOPED_TRACE(e.file);
    const std::string path = data_dir() + "/mpu6050_static/" + e.file;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "missing " << path;
    auto rec = read_recording_csv(path);
    ASSERT_TRUE(rec.ok()) << rec.error().message;
    ASSERT_EQ(rec->size(), e.rows);
    auto a = block_stats(rec->accel);
    auto g = block_stats(rec->gyro);
    ASSERT_TRUE(a.ok() && g.ok());
    expect_rel(a->mean, e.acc_mean, 1e-12, "accel mean");
    expect_rel(a->std, e.acc_std, 1e-10, "accel std");
    expect_rel(g->mean, e.gyr_mean, 1e-12, "gyro mean");
    expect_rel(g->std, e.gyr_std, 1e-10, "gyro std");
    EXPECT_NEAR(a->u_a.x(), e.acc_std.x() / std::sqrt(static_cast<double>(e.rows)), 1e-15);
    // Same sensor as the 10-minute reference: accel noise 3.1-5.0 mg, gyro 0.09-0.13 dps.
    EXPECT_GT(a->std.minCoeff(), 0.002);
    EXPECT_LT(a->std.maxCoeff(), 0.006);
    EXPECT_NEAR(g->mean.x(), 4.53532, 0.05);  // gyro x bias of the 10-minute reference
  }
}

TEST(RealDataStats, Mpu6050WholeRecordingIsOneStillInterval) {
  IMUCAL_REQUIRE_DATA();
  const std::string path = data_dir() + "/mpu6050_static/" + kFiles[0].file;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "missing " << path;
  auto rec = read_recording_csv(path);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  auto t = rec->timing();
  ASSERT_TRUE(t.ok());
  EXPECT_TRUE(t->bursty);  // host timestamps of buffered reads
  EXPECT_NEAR(t->sample_rate_hz, 99.5, 0.3);
  auto d = detect_still(*rec);
  ASSERT_TRUE(d.ok()) << d.error().message;
  ASSERT_EQ(d->intervals.size(), 1u);
  EXPECT_GT(d->intervals[0].end - d->intervals[0].begin, rec->size() * 95 / 100);
}
