// The integration inside the gyroscope multi-position fit against its
// references: the batched RK4 (windows side by side, vectorised) against the
// one-window scalar RK4, bit for bit; the adjoint Jacobian of the transition
// residuals against automatic differentiation through the scalar RK4.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

#include "imucal/sim.hpp"
#include "imucal/sim_gyro.hpp"
#include "methods/gyro_integration.hpp"

using namespace imucal;

namespace {

struct Fixture {
  SimSensor sensor;
  SimResult sim;
};

/// Raw unsigned counts (zero 32768), hand rotations, jittered timestamps.
Fixture unsigned_counts_session(std::uint64_t seed) {
  Fixture f;
  std::mt19937_64 rng(seed);
  f.sensor = unsigned_counts_sensor(rng, 414.0 * kStandardGravity_mps2, kUnsignedZeroCounts,
                                    4770.0 * kRadPerDeg);
  GyroPopulation gp;
  gp.counts_per_dps = 4770.0 * kRadPerDeg;
  gp.zero_counts = kUnsignedZeroCounts;
  apply_gyro_errors(rng, f.sensor, gp);
  SimOptions so;
  so.seed = seed;
  so.timestamp_jitter_s = 0.002;
  auto sim = simulate(f.sensor, hand_held_poses(12, seed, 5.0, 2.0, 5.3), so);
  EXPECT_TRUE(sim.ok()) << sim.error().message;
  if (sim) f.sim = std::move(*sim);
  return f;
}

/// Windows of every length class: the moves, plus short and uneven ones, 13
/// in all (not a multiple of the lanes).
std::vector<std::pair<std::size_t, std::size_t>> windows_of(const SimResult& sim) {
  std::vector<std::pair<std::size_t, std::size_t>> w;
  for (const SimMove& m : sim.moves) w.emplace_back(m.begin - 1, m.end);
  w.emplace_back(sim.moves[0].begin, sim.moves[0].begin + 2);  // 2 steps
  w.emplace_back(sim.moves[1].begin - 40, sim.moves[1].end + 40);
  return w;
}

}  // namespace

TEST(GyroIntegration, BatchedRotationsAreBitIdenticalToTheScalarIntegration) {
  const Fixture f = unsigned_counts_session(41);
  const auto windows = windows_of(f.sim);
  ASSERT_EQ(windows.size(), 13u);
  const Mat3 S = f.sensor.gyro.S * kRadPerDeg;  // rad/s per count
  const auto c = detail::gyro_integration_check(f.sim.recording, windows, S, f.sensor.gyro.b,
                                                Vec3::UnitZ(), Vec3::UnitX(), false);
  ASSERT_EQ(c.batch.size(), windows.size());
  ASSERT_EQ(c.scalar.size(), windows.size());
  for (std::size_t k = 0; k < windows.size(); ++k) {
    EXPECT_EQ(std::memcmp(c.batch[k].data(), c.scalar[k].data(), sizeof(Mat3)), 0)
        << "window " << k << ": batched\n"
        << c.batch[k] << "\nscalar\n"
        << c.scalar[k];
    // And they are rotations that turned (not the identity of an unused lane).
    EXPECT_NEAR((c.batch[k].transpose() * c.batch[k] - Mat3::Identity()).norm(), 0.0, 1e-12);
  }
  EXPECT_GT((c.batch[0] - Mat3::Identity()).norm(), 0.1);
  // A wrong bias turns the rotations: the comparison is not of constants.
  const auto d = detail::gyro_integration_check(f.sim.recording, windows, S,
                                                f.sensor.gyro.b + Vec3(50, 0, 0), Vec3::UnitZ(),
                                                Vec3::UnitX(), false);
  EXPECT_GT((d.batch[0] - c.batch[0]).norm(), 1e-3);
}

TEST(GyroIntegration, AdjointJacobianEqualsAutomaticDifferentiation) {
  const Fixture f = unsigned_counts_session(42);
  const auto windows = windows_of(f.sim);
  // A calibration off the truth (as during the fit): 2 % scale, a tilt, 1 deg/s of bias.
  Mat3 S = f.sensor.gyro.S * kRadPerDeg * 1.02;
  S(0, 1) += 0.01 * S(0, 0);
  const Vec3 b = f.sensor.gyro.b + Vec3(4.77 * 1.0, -2.0, 1.0);
  const Vec3 a0 = Vec3(0.3, -0.5, 0.8).normalized(), a1 = Vec3(-0.6, 0.2, 0.7).normalized();
  for (bool refine : {false, true}) {
    const auto c = detail::gyro_integration_check(f.sim.recording, windows, S, b, a0, a1, refine);
    ASSERT_EQ(c.adjoint.rows(), static_cast<Eigen::Index>(2 * windows.size()));
    ASSERT_EQ(c.adjoint.cols(), refine ? 12 : 9);
    ASSERT_EQ(c.automatic.cols(), c.adjoint.cols());
    EXPECT_LT((c.r_adjoint - c.r_automatic).norm(), 1e-12 * c.r_automatic.norm());
    for (Eigen::Index j = 0; j < c.adjoint.cols(); ++j) {
      const double scale = c.automatic.col(j).norm();
      ASSERT_GT(scale, 0.0) << "column " << j;
      EXPECT_LT((c.adjoint.col(j) - c.automatic.col(j)).norm(), 1e-10 * scale)
          << "column " << j << (refine ? " (bias refined)" : "");
    }
  }
}
