// Unit tests of examples/common (imucal_examples_common), what the imucal tool
// and imucal-ble share: the tilt gauge, the axis parser, calibration loading.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "imucal/calibration_io.hpp"
#include "imucal_examples/common.hpp"
#include "test_util.hpp"

namespace imucal::test {
namespace {

using examples::load_accelerometer_calibration;
using examples::load_calibration_checked;
using examples::NeededBlocks;
using examples::parse_axis;
using examples::tilt_gauge;

std::string cells(int n, char c) { return std::string(static_cast<std::size_t>(n), c); }

TEST(ExamplesGauge, FillsUpToTheAngleAndMarksTheTolerance) {
  // 40 cells over 0..4 deg: 1 deg fills 10, the tolerance mark sits at cell 20.
  EXPECT_EQ(tilt_gauge(1.0, 2.0),
            "[" + cells(10, '#') + cells(10, '-') + "|" + cells(19, '-') + "]");
  // Past twice the tolerance: full bar, '>' at the end.
  EXPECT_EQ(tilt_gauge(10.0, 2.0), "[" + cells(20, '#') + "|" + cells(19, '#') + ">");
  // The bar spans at least 1 deg: tolerance 0.1 deg marks cell 4, 0.2 deg fills 8.
  EXPECT_EQ(tilt_gauge(0.2, 0.1), "[" + cells(4, '#') + "|" + cells(3, '#') + cells(32, '-') + "]");
  // No reading (NaN): an empty bar, never a crash.
  EXPECT_EQ(tilt_gauge(std::numeric_limits<double>::quiet_NaN(), 2.0),
            "[" + cells(20, '-') + "|" + cells(19, '-') + "]");
}

TEST(ExamplesAxis, ReadsTheAxesAsTheToolsAlwaysDid) {
  EXPECT_EIGEN_NEAR(*parse_axis("+x", "--target"), Vec3(1, 0, 0), 0.0);
  EXPECT_EIGEN_NEAR(*parse_axis("-Y", "--target"), Vec3(0, -1, 0), 0.0);
  EXPECT_EIGEN_NEAR(*parse_axis("z", "--target"), Vec3(0, 0, 1), 0.0);
  EXPECT_EIGEN_NEAR(*parse_axis("-z", "--target"), Vec3(0, 0, -1), 0.0);
}

TEST(ExamplesAxis, ReadsThePoseNamesOfTheReports) {
  // The name the reports print ("nearest +X up") is accepted back (parse_pose()).
  EXPECT_EIGEN_NEAR(*parse_axis("+X up", "--target"), Vec3(1, 0, 0), 0.0);
  EXPECT_EIGEN_NEAR(*parse_axis(" -Z up ", "--target"), Vec3(0, 0, -1), 0.0);
}

TEST(ExamplesAxis, RefusesWhatIsNotAnAxisNamingTheOption) {
  EXPECT_ERROR(parse_axis("w", "--target"), ErrorCode::invalid_argument,
               "--target: 'w' is not one of +x, -x, +y, -y, +z, -z");
  // A vector is not an axis (the monitor takes one through --target-vector).
  EXPECT_ERROR(parse_axis("0,0,1", "--target"), ErrorCode::invalid_argument, "'0,0,1'");
  EXPECT_ERROR(parse_axis("", "--target"), ErrorCode::invalid_argument, "--target: ''");
  EXPECT_ERROR(parse_axis("+", "--target"), ErrorCode::invalid_argument, "'+'");
  EXPECT_ERROR(parse_axis("xy", "--target"), ErrorCode::invalid_argument, "'xy'");
  // imucal-ble's wording.
  EXPECT_ERROR(parse_axis("up", "--target", "an axis (expected +x, -x, +y, -y, +z or -z)"),
               ErrorCode::invalid_argument, "--target: 'up' is not an axis (expected");
}

TEST(ExamplesCalibration, ChecksTheBlocksAToolNeeds) {
  const std::string dir = scratch_dir("examples_common");
  TriadCalibration c;
  c.S = Mat3::Identity() / 131.0;
  c.b = Vec3(40, -25, 12);
  CalibrationFile gyro_only;
  gyro_only.gyroscope = CalibrationBlock{c, 1.0, "bias only"};
  const std::string gyro = dir + "/gyro.json";
  ASSERT_TRUE(save_calibration(gyro, gyro_only).ok());
  CalibrationFile mag_only;
  mag_only.magnetometer = CalibrationBlock{c, 48.0, "ellipsoid"};
  const std::string mag = dir + "/mag.json";
  ASSERT_TRUE(save_calibration(mag, mag_only).ok());
  CalibrationFile accel;
  accel.accelerometer = CalibrationBlock{c, 9.80665, "gram-schmidt"};
  const std::string acc = dir + "/accel.json";
  ASSERT_TRUE(save_calibration(acc, accel).ok());

  EXPECT_ERROR(load_accelerometer_calibration(gyro), ErrorCode::invalid_argument,
               "'" + gyro + "' has no accelerometer calibration");
  EXPECT_TRUE(load_calibration_checked(gyro, NeededBlocks::accelerometer_or_gyroscope).ok());
  EXPECT_ERROR(load_calibration_checked(mag, NeededBlocks::accelerometer_or_gyroscope),
               ErrorCode::invalid_argument,
               "'" + mag + "' has no accelerometer or gyroscope calibration");
  auto block = load_accelerometer_calibration(acc);
  ASSERT_TRUE(block.ok()) << block.error().message;
  EXPECT_EQ(block->gravity, 9.80665);
  EXPECT_EIGEN_NEAR(block->cal.b, c.b, 0.0);
  // load_calibration()'s own error passes through (a missing file).
  auto missing = load_accelerometer_calibration(dir + "/none.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_HAS(missing.error().message, "none.json");
}

}  // namespace
}  // namespace imucal::test
