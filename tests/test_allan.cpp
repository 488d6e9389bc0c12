// Allan deviation (NBS Monograph 140 reference values), the noise model read
// from it on simulated noise, the Kalibr imu.yaml text and the errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iomanip>
#include <string>
#include <vector>

#include "imucal/allan.hpp"
#include "imucal/sim_noise.hpp"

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

}  // namespace
}  // namespace imucal
