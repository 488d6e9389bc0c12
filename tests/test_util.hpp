// Shared helpers of the unit tests.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>
#include <fstream>
#include <sstream>
#include <string>

#include "imucal/sim.hpp"

namespace imucal::test {

/// Max |a - b| over all elements; fails the assertion with both matrices.
template <typename A, typename B>
::testing::AssertionResult eigen_near(const char* ea, const char* eb, const char*, const A& a,
                                      const B& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    return ::testing::AssertionFailure() << ea << " and " << eb << " differ in shape";
  const double d = (a - b).cwiseAbs().maxCoeff();
  if (d <= tol) return ::testing::AssertionSuccess();
  Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "\n", "[", "]");
  return ::testing::AssertionFailure() << "max |" << ea << " - " << eb << "| = " << d << " > "
                                       << tol << "\n"
                                       << ea << " =\n"
                                       << a.format(fmt) << "\n"
                                       << eb << " =\n"
                                       << b.format(fmt);
}

#define EXPECT_EIGEN_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::imucal::test::eigen_near, a, b, tol)
#define ASSERT_EIGEN_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::imucal::test::eigen_near, a, b, tol)

/// The real-data folder (shared/data): $IMUCAL_DATA_DIR, else the CMake
/// option IMUCAL_DATA_DIR; empty when neither is set.
inline std::string data_dir() {
  if (const char* env = std::getenv("IMUCAL_DATA_DIR"); env && *env) return env;
  return IMUCAL_DATA_DIR_DEFAULT;
}

/// Skips the current test with a clear message when the real data are absent.
#define IMUCAL_REQUIRE_DATA()                                                           \
  do {                                                                                  \
    if (::imucal::test::data_dir().empty())                                             \
      GTEST_SKIP() << "real-data test skipped: set IMUCAL_DATA_DIR (or the CMake "      \
                      "option IMUCAL_DATA_DIR) to the shared/data folder";              \
  } while (0)

/// A scratch folder for files the tests write.
inline std::string tmp_dir() {
  if (const char* env = std::getenv("IMUCAL_TEST_TMP_DIR"); env && *env) return env;
  return IMUCAL_TEST_TMP_DIR;
}

/// Writes text to a file in tmp_dir() and returns its path.
inline std::string write_tmp(const std::string& name, const std::string& text) {
  const std::string path = tmp_dir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The first `count` numbers after `"key"` in a JSON text (nested arrays are
/// flattened row by row). Enough for the flat calibration files used here.
inline std::vector<double> json_numbers(const std::string& text, const std::string& key,
                                 std::size_t count) {
  std::vector<double> out;
  std::size_t pos = text.find("\"" + key + "\"");
  if (pos == std::string::npos) return out;
  pos = text.find(':', pos) + 1;
  while (out.size() < count && pos < text.size()) {
    const char c = text[pos];
    if (c == '-' || c == '+' || c == '.' || (c >= '0' && c <= '9')) {
      char* end = nullptr;
      out.push_back(std::strtod(text.c_str() + pos, &end));
      pos = static_cast<std::size_t>(end - text.c_str());
    } else {
      ++pos;
    }
  }
  return out;
}

/// max |got - want| / |want| over the elements with want != 0, and max
/// |got - want| over those with want == 0 (added).
template <typename A, typename B>
double max_rel_diff(const A& got, const B& want) {
  double d = 0.0;
  for (Eigen::Index i = 0; i < want.size(); ++i) {
    const double w = want.data()[i], g = got.data()[i];
    d = std::max(d, w != 0.0 ? std::abs(g - w) / std::abs(w) : std::abs(g));
  }
  return d;
}

/// Raw counts per g of an MPU-6050 at +-2 g.
inline constexpr double kMpu6050LsbPerG = 16384.0;

/// An MPU-6050-like accelerometer at +-2 g in raw counts, fixed values: scale
/// errors of 1-3 %, axes 0.3-0.8 deg off orthogonal, tens of mg of bias,
/// 400 ug/sqrt(Hz) of noise (65.5 counts per sample at 100 Hz), no
/// quantisation, no mounting rotation.
inline SimSensor mpu6050_counts_sensor() {
  Mat3 A;  // raw counts = A f + b, in units of kMpu6050LsbPerG
  A << 1.021, 0.004, -0.002,  //
      0.009, 0.987, 0.006,    //
      -0.005, 0.013, 1.013;
  SimSensor s;
  s.accel.S = (kMpu6050LsbPerG * A).inverse();
  s.accel.b = Vec3(0.035, -0.021, 0.047) * kMpu6050LsbPerG;
  s.accel_noise_density = 400e-6 * kMpu6050LsbPerG;
  return s;
}

}  // namespace imucal::test
