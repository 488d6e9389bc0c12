#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "imucal/bias.hpp"
#include "imucal/statistics.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

/// Textbook two-pass statistics, independent of the library's code.
struct TwoPass {
  Vec3 mean, std;
};
TwoPass two_pass(const std::vector<Vec3>& v) {
  Vec3 sum = Vec3::Zero();
  for (const auto& x : v) sum += x;
  const Vec3 mean = sum / static_cast<double>(v.size());
  Vec3 ss = Vec3::Zero();
  for (const auto& x : v) ss += (x - mean).cwiseAbs2();
  return {mean, (ss / static_cast<double>(v.size() - 1)).cwiseSqrt()};
}

}  // namespace

TEST(Statistics, KnownAnswer) {
  // x: 1,2,3,4  -> mean 2.5, s = sqrt(5/3); y: constant 7; z: -1, 1, -1, 1 -> s = sqrt(4/3)
  const std::vector<Vec3> v = {{1, 7, -1}, {2, 7, 1}, {3, 7, -1}, {4, 7, 1}};
  auto s = block_stats(v);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->count, 4u);
  EXPECT_EIGEN_NEAR(s->mean, Vec3(2.5, 7, 0), 1e-15);
  EXPECT_EIGEN_NEAR(s->min, Vec3(1, 7, -1), 0.0);
  EXPECT_EIGEN_NEAR(s->max, Vec3(4, 7, 1), 0.0);
  const Vec3 sd(std::sqrt(5.0 / 3.0), 0.0, std::sqrt(4.0 / 3.0));
  EXPECT_EIGEN_NEAR(s->std, sd, 1e-15);
  EXPECT_EIGEN_NEAR(s->u_a, sd / 2.0, 1e-15);
  EXPECT_EIGEN_NEAR(s->u_a2(), sd, 1e-15);
  EXPECT_EIGEN_NEAR(s->u_a3(), 1.5 * sd, 1e-15);
  EXPECT_EIGEN_NEAR(s->range(), Vec3(3, 0, 2), 0.0);
}

TEST(Statistics, SingleSampleHasZeroSpread) {
  auto s = block_stats({Vec3(1, 2, 3)});
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->count, 1u);
  EXPECT_EIGEN_NEAR(s->std, Vec3::Zero(), 0.0);
  EXPECT_EIGEN_NEAR(s->u_a, Vec3::Zero(), 0.0);
}

TEST(Statistics, StreamingAndBatchAreIdentical) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0.0, 0.003);
  std::vector<Vec3> v;
  RunningStats rs;
  for (int i = 0; i < 10000; ++i) {
    v.emplace_back(0.04 + n(rng), 0.066 + n(rng), -1.034 + n(rng));
    rs.push(v.back());
  }
  auto b = block_stats(v);
  ASSERT_TRUE(b.ok());
  const BlockStats s = rs.stats();
  EXPECT_EQ(s.count, b->count);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.mean(i), b->mean(i));
    EXPECT_EQ(s.std(i), b->std(i));
    EXPECT_EQ(s.min(i), b->min(i));
    EXPECT_EQ(s.max(i), b->max(i));
    EXPECT_EQ(s.u_a(i), b->u_a(i));
  }
}

TEST(Statistics, AgreesWithTwoPassOnLargeOffset) {
  // Raw counts far from zero with tiny noise: the naive sum-of-squares formula
  // loses every digit here; Welford must not.
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0.0, 2.5);
  std::vector<Vec3> v;
  for (int i = 0; i < 20000; ++i) v.emplace_back(1e8 + n(rng), -16384.0 + n(rng), 3e6 + n(rng));
  auto b = block_stats(v);
  const TwoPass ref = two_pass(v);
  EXPECT_EIGEN_NEAR(b->mean, ref.mean, 1e-14 * 1e8);  // a few ulp of the largest mean
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(b->std(i), ref.std(i), 1e-9 * ref.std(i));
}

TEST(Statistics, MergeEqualsPushingEverything) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-5, 5);
  RunningStats all, a, b;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 x(u(rng), u(rng), u(rng));
    all.push(x);
    (i < 377 ? a : b).push(x);
  }
  a.merge(b);
  EXPECT_EQ(a.count(), all.count());
  EXPECT_EIGEN_NEAR(a.mean(), all.mean(), 1e-14);
  EXPECT_EIGEN_NEAR(a.variance(), all.variance(), 1e-12);
  EXPECT_EIGEN_NEAR(a.stats().min, all.stats().min, 0.0);
  EXPECT_EIGEN_NEAR(a.stats().max, all.stats().max, 0.0);
  RunningStats empty;
  empty.merge(all);
  EXPECT_EQ(empty.count(), all.count());
}

TEST(Statistics, RejectsEmptyOutOfRangeAndNonFinite) {
  std::vector<Vec3> v = {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}};
  auto e = block_stats(v, 2, 2);
  ASSERT_FALSE(e.ok());
  EXPECT_HAS(e.error().message, "empty block [2, 2)");
  EXPECT_EQ(e.error().code, ErrorCode::invalid_argument);
  auto o = block_stats(v, 0, 5);
  ASSERT_FALSE(o.ok());
  EXPECT_EQ(o.error().code, ErrorCode::out_of_range);
  EXPECT_HAS(o.error().message, "past the 3 samples");
  v[1].y() = std::numeric_limits<double>::infinity();
  auto n = block_stats(v);
  ASSERT_FALSE(n.ok());
  EXPECT_HAS(n.error().message, "sample 1 is not finite") << n.error().message;
  EXPECT_EQ(n.error().code, ErrorCode::invalid_argument);
}

TEST(Bias, FromStillBlock) {
  BlockStats s;
  s.count = 100;
  s.mean = Vec3(0.02, -0.01, 1.03);
  s.u_a = Vec3(1e-4, 2e-4, 3e-4);
  auto b = bias_from_still(s, Vec3(0, 0, 1));
  ASSERT_TRUE(b.ok());
  EXPECT_EIGEN_NEAR(b->bias, Vec3(0.02, -0.01, 0.03), 1e-15);
  EXPECT_EIGEN_NEAR(b->u, s.u_a, 0.0);
  EXPECT_FALSE(bias_from_still(BlockStats{}, Vec3::Zero()).ok());
}

TEST(Bias, ThreePoseRuleKnownAnswer) {
  const Vec3 b(0.05, -0.02, 0.1);
  // Ideal sensor with bias b: pose j reads e_j + b.
  const std::array<Vec3, 3> m = {Vec3(1, 0, 0) + b, Vec3(0, 1, 0) + b, Vec3(0, 0, 1) + b};
  auto e = bias_three_pose(m);
  ASSERT_TRUE(e.ok());
  EXPECT_EIGEN_NEAR(e->bias, b, 1e-15);
}

TEST(Bias, ThreePoseRuleIsBiasedBySkewSixPositionIsNot) {
  // Sensor x axis tilted by eps toward y: in pose +Y up, x reads g*sin(eps).
  const double eps = 0.01;
  const Vec3 b(0.05, -0.02, 0.1);
  Mat3 A = Mat3::Identity();  // raw = A * true + b
  A(0, 1) = std::sin(eps);
  std::array<Vec3, 3> m3;
  std::array<Vec3, 6> m6;
  for (int j = 0; j < 3; ++j) {
    m3[j] = A * Vec3::Unit(j) + b;
    m6[2 * j] = A * Vec3::Unit(j) + b;
    m6[2 * j + 1] = -A * Vec3::Unit(j) + b;
  }
  auto e3 = bias_three_pose(m3);
  auto e6 = bias_six_position(m6);
  EXPECT_NEAR(e3->bias.x() - b.x(), std::sin(eps) / 2.0, 1e-15);
  EXPECT_EIGEN_NEAR(e6->bias, b, 1e-15);
}

TEST(Bias, UncertaintyPropagation) {
  std::array<BlockStats, 6> p;
  for (int j = 0; j < 6; ++j) {
    p[j].count = 100;
    p[j].mean = (j % 2 ? -1.0 : 1.0) * Vec3::Unit(j / 2);
    p[j].u_a = Vec3::Constant(0.001 * (j + 1));
  }
  auto e = bias_six_position(p);
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(e->u.x(), 0.5 * std::hypot(0.001, 0.002), 1e-15);
  EXPECT_NEAR(e->u.z(), 0.5 * std::hypot(0.005, 0.006), 1e-15);
  std::array<BlockStats, 3> q = {p[0], p[2], p[4]};
  auto t = bias_three_pose(q);
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t->u.x(), 0.5 * std::hypot(0.003, 0.005), 1e-15);
}

TEST(Bias, RejectsNonFiniteNamingThePose) {
  std::array<Vec3, 6> m;
  for (auto& v : m) v = Vec3::Ones();
  m[3].x() = std::nan("");
  auto e = bias_six_position(m);
  ASSERT_FALSE(e.ok());
  EXPECT_HAS(e.error().message, "-Y up");
  EXPECT_EQ(e.error().code, ErrorCode::invalid_argument);
  std::array<BlockStats, 3> empty{};
  auto t = bias_three_pose(empty);
  ASSERT_FALSE(t.ok());
  EXPECT_HAS(t.error().message, "pose +X up has no samples") << t.error().message;
  EXPECT_EQ(t.error().code, ErrorCode::invalid_argument);
}

// Issue 14 item 15: +-1e308 gave a mean of -nan and success.
TEST(Statistics, OverflowIsAnErrorNamingTheSample) {
  std::vector<Vec3> v = {Vec3(1, 2, 3), Vec3(1e308, 0, 0), Vec3(-1e308, 0, 0), Vec3(1, 2, 3)};
  auto s = block_stats(v);
  ASSERT_FALSE(s.ok()) << "mean " << s->mean.transpose();
  EXPECT_EQ(s.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(s.error().message, "sample 1 ");
  EXPECT_HAS(s.error().message, "overflows");
  // The accumulator itself says so, and from which sample.
  RunningStats acc;
  for (const Vec3& x : v) acc.push(x);
  EXPECT_FALSE(acc.finite());
  EXPECT_EQ(acc.first_non_finite(), 1u);  // 1e308 after 1: the squared deviation overflows
  RunningStats fine;
  fine.push(Vec3(1e300, -1e300, 0));
  fine.push(Vec3(1e300, -1e300, 0));
  EXPECT_TRUE(fine.finite());
  EXPECT_EQ(fine.first_non_finite(), 2u);
  // A merge of an overflowed accumulator keeps the position.
  RunningStats m = fine;
  m.merge(acc);
  EXPECT_FALSE(m.finite());
  EXPECT_EQ(m.first_non_finite(), 3u);
  // Large but harmless values still work.
  auto ok = block_stats(std::vector<Vec3>{Vec3::Constant(1e150), Vec3::Constant(-1e150)});
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_TRUE(ok->std.allFinite());
}
