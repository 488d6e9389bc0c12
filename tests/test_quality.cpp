#include <gtest/gtest.h>

#include "imucal/quality.hpp"
#include "test_util.hpp"

using namespace imucal;

TEST(Quality, KnownAnswer) {
  TriadCalibration cal;
  cal.S = Mat3::Identity() * 0.5;
  const std::vector<Vec3> r = {Vec3(2, 0, 0), Vec3(0, 2.2, 0)};
  const CalibrationQuality q = compute_quality(r, cal, 1.0, 2.0);
  EXPECT_EQ(q.count, 2u);
  EXPECT_NEAR(q.rms_before, std::sqrt(0.04 / 2), 1e-15);
  EXPECT_NEAR(q.rms_after, std::sqrt(0.01 / 2), 1e-15);
  EXPECT_NEAR(q.max_abs_after, 0.1, 1e-15);
  ASSERT_EQ(q.residuals_after.size(), 2u);
  EXPECT_NEAR(q.residuals_after[1], 0.1, 1e-15);
  EXPECT_TRUE(q.warnings.empty());
}

TEST(Quality, WarnsWhenInputIsAlreadyCalibrated) {
  const std::vector<Vec3> r = {Vec3(1.001, 0, 0), Vec3(0, 0.999, 0), Vec3(0, 0, 1)};
  const CalibrationQuality q = compute_quality(r, TriadCalibration::identity(), 1.0, 1.0);
  ASSERT_EQ(q.warnings.size(), 1u);
  EXPECT_HAS(q.warnings[0], "input already calibrated");
  EXPECT_TRUE(compute_quality({}, TriadCalibration::identity(), 1.0, 1.0).warnings.empty());
}
