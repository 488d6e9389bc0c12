// Shared helpers of the unit tests.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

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
  return ::testing::AssertionFailure()
         << "max |" << ea << " - " << eb << "| = " << d << " > " << tol << "\n"
         << ea << " =\n"
         << a.format(fmt) << "\n"
         << eb << " =\n"
         << b.format(fmt);
}

#define EXPECT_EIGEN_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::imucal::test::eigen_near, a, b, tol)
#define ASSERT_EIGEN_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::imucal::test::eigen_near, a, b, tol)

/// Expects `needle` in the string `haystack` (an error message, a report),
/// showing the whole haystack when it is missing.
#define EXPECT_HAS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "message: " << (haystack)

/// Whether `result` (a Result<T> or a Status) failed with `code` and a
/// message containing `needle`; for EXPECT_ERROR.
template <typename R>
::testing::AssertionResult fails_with(const char* er, const char*, const char*, const R& result,
                                      ErrorCode code, const std::string& needle) {
  if (result.ok()) return ::testing::AssertionFailure() << er << " succeeded";
  const Error& e = result.error();
  if (e.code == code && e.message.find(needle) != std::string::npos)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << er << " failed with " << to_string(e.code) << " (want " << to_string(code)
         << ") and message\n  " << e.message << "\n(want it to contain \"" << needle << "\")";
}

/// Expects `result` (a Result<T> or Status) to be an error of ErrorCode `code`
/// whose message contains `needle`.
#define EXPECT_ERROR(result, code, needle) \
  EXPECT_PRED_FORMAT3(::imucal::test::fails_with, result, code, needle)

/// Whether `text` contains `part`.
inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// Whether one of the strings (warnings, notes) contains `part`.
inline bool any_contains(const std::vector<std::string>& texts, const std::string& part) {
  return std::any_of(texts.begin(), texts.end(),
                     [&](const std::string& t) { return contains(t, part); });
}

/// The 64 bits of a double, to compare values bit for bit (NaN payloads, -0).
inline std::uint64_t bits(double x) {
  std::uint64_t u = 0;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

/// A vector uniform in [-1, 1]^3 (as Eigen's Random(), but from a seeded
/// generator and drawn x, y, z in that order): tests never read the global
/// rand() state, so they give the same numbers in any order.
template <typename Rng>
Vec3 random_vec3(Rng& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double x = u(rng), y = u(rng), z = u(rng);
  return Vec3(x, y, z);
}

/// A random rotation (a normalised Gaussian quaternion).
template <typename Rng>
Mat3 random_rotation(Rng& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

/// The rotation by `angle_rad` about `axis` (need not be unit).
inline Mat3 rotation_about(double angle_rad, const Vec3& axis) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

/// `levels` repetitions of `unit` (`[` or `{"a":`), closed when `closed` (a
/// well-formed document: 100 000 levels make 200 kB or 600 kB) or cut off:
/// the input of the nesting-depth tests of the JSON readers.
inline std::string deeply_nested(const std::string& unit, int levels = 100000, bool closed = true) {
  std::string s;
  s.reserve((unit.size() + 1) * static_cast<std::size_t>(levels) + 1);
  for (int i = 0; i < levels; ++i) s += unit;
  if (!closed) return s;
  if (unit.back() == ':') s += '1';
  for (int i = levels - 1; i >= 0; --i) {
    // close the unit's brackets in reverse order
    for (std::size_t k = unit.size(); k-- > 0;) {
      if (unit[k] == '[') s += ']';
      if (unit[k] == '{') s += '}';
    }
  }
  return s;
}

/// The real-data folder (shared/data): $IMUCAL_DATA_DIR, else the CMake
/// option IMUCAL_DATA_DIR; empty when neither is set.
inline std::string data_dir() {
  if (const char* env = std::getenv("IMUCAL_DATA_DIR"); env && *env) return env;
  return IMUCAL_DATA_DIR_DEFAULT;
}

/// Skips the current test with a clear message when the real data are absent.
#define IMUCAL_REQUIRE_DATA()                                                      \
  do {                                                                             \
    if (::imucal::test::data_dir().empty())                                        \
      GTEST_SKIP() << "real-data test skipped: set IMUCAL_DATA_DIR (or the CMake " \
                      "option IMUCAL_DATA_DIR) to the shared/data folder";         \
  } while (0)

/// A scratch folder for files the tests write.
inline std::string tmp_dir() {
  if (const char* env = std::getenv("IMUCAL_TEST_TMP_DIR"); env && *env) return env;
  return IMUCAL_TEST_TMP_DIR;
}

/// A fresh, empty folder `name` in tmp_dir() for one test; returns its path.
inline std::string scratch_dir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(tmp_dir()) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// The temporary files (`*.tmp.*`) the atomic writers left in `dir`.
inline std::vector<std::string> temp_files(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos)
      out.push_back(e.path().string());
  return out;
}

/// Writes text to a file in tmp_dir() and returns its path.
inline std::string write_tmp(const std::string& name, const std::string& text) {
  const std::string path = tmp_dir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

/// The whole content of a file (empty when it cannot be read).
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
  Mat3 A;                     // raw counts = A f + b, in units of kMpu6050LsbPerG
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

namespace imucal {
/// Prints an ErrorCode by its name in gtest's failure messages.
inline void PrintTo(ErrorCode code, std::ostream* os) { *os << to_string(code); }
}  // namespace imucal
