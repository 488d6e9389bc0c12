// The entry-point names before the one API style still compile and forward to the new
// functions (deprecated_names.hpp), with the same results.
#include <gtest/gtest.h>

#include "imucal/imucal.hpp"

#if defined(__GNUC__) || defined(__clang__)
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#endif

namespace imucal {
namespace {

TEST(DeprecatedNames, OldEntryPointsForwardToTheNewOnes) {
  // Three table poses of a sensor with a small misalignment and bias, in g.
  const Vec3 b(0.02, -0.01, 0.03);
  const std::array<Vec3, 3> m{Vec3(1.01, 0.02, 0.00) + b, Vec3(0.01, 0.99, 0.01) + b,
                              Vec3(0.00, 0.02, 1.02) + b};
  auto now = calibrate_gram_schmidt(m, b);
  auto old = gram_schmidt_calibrate(m, b);
  ASSERT_TRUE(now.ok() && old.ok());
  EXPECT_EQ(now->calibration.S, old->calibration.S);

  std::array<Vec3, kSixPositionPoses> six;
  for (std::size_t j = 0; j < kSixPositionPoses; ++j)
    six[j] = 1.01 * canonical_up(static_cast<CanonicalPose>(j)) + b;
  auto sp_now = calibrate_six_position(six);
  auto sp_old = six_position_calibrate(six);
  ASSERT_TRUE(sp_now.ok() && sp_old.ok()) << (sp_now.ok() ? "" : sp_now.error().message);
  EXPECT_EQ(sp_now->calibration.b, sp_old->calibration.b);
}

}  // namespace
}  // namespace imucal
