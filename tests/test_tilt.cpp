#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "imucal/tilt.hpp"
#include "test_util.hpp"

using namespace imucal;

TEST(Tilt, FlatZUp) {
  auto t = tilt_from_accel(Vec3(0, 0, 1));
  ASSERT_TRUE(t.ok());
  EXPECT_EIGEN_NEAR(t->axis_to_vertical_rad, Vec3(kPi / 2, kPi / 2, 0), 1e-15);
  EXPECT_NEAR(t->roll_rad, 0, 1e-15);
  EXPECT_NEAR(t->pitch_rad, 0, 1e-15);
  EXPECT_NEAR(t->magnitude, 1, 1e-15);
}

TEST(Tilt, KnownAngles) {
  // Rolled 30 deg about x: gravity-up reads (0, sin30, cos30) in any units.
  const double r = 30 * kRadPerDeg;
  auto t = tilt_from_accel(Vec3(0, std::sin(r), std::cos(r)) * 9.81);
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t->roll_rad, r, 1e-14);
  EXPECT_NEAR(t->axis_to_vertical_rad.z(), r, 1e-14);
  EXPECT_NEAR(t->axis_to_vertical_rad.y(), kPi / 2 - r, 1e-14);
  EXPECT_NEAR(t->magnitude, 9.81, 1e-14);
  // Pitched nose-up by 20 deg: x axis points 20 deg above horizontal, reads +sin20.
  const double p = 20 * kRadPerDeg;
  auto t2 = tilt_from_accel(Vec3(std::sin(p), 0, std::cos(p)));
  EXPECT_NEAR(t2->pitch_rad, -p, 1e-14);
  EXPECT_NEAR(*axis_angle_to_vertical(Vec3(std::sin(p), 0, std::cos(p)), 0), kPi / 2 - p, 1e-14);
  // Upside down.
  EXPECT_NEAR(*axis_angle_to_vertical(Vec3(0, 0, -1), 2), kPi, 1e-15);
}

TEST(Tilt, SmallAnglesAreAccurate) {
  // acos(dot) loses half the digits near 0; the library must not.
  const double e = 1e-9;
  auto a = inclination_between(Vec3(0, 0, 1), Vec3(std::sin(e), 0, std::cos(e)));
  ASSERT_TRUE(a.ok());
  EXPECT_NEAR(*a, e, 1e-20);
}

TEST(Tilt, InclinationBetweenSensorsInDifferentUnits) {
  auto a = inclination_between(Vec3(0, 0, 16384), Vec3(0, 9.80665, 0));
  ASSERT_TRUE(a.ok());
  EXPECT_NEAR(*a, kPi / 2, 1e-15);
  EXPECT_NEAR(*angle_between(Vec3(1, 0, 0), Vec3(-1, 0, 0)), kPi, 1e-15);
}

TEST(Tilt, LegacyAxisAngle) {
  // Lying +Z up but tilted 1 deg about x: the old tool reports acos(a_y/|a|) = 89 deg.
  const double r = 1 * kRadPerDeg;
  const Vec3 a(0, std::sin(r), std::cos(r));
  auto l = legacy_axis_angle(a, 2, 1);
  ASSERT_TRUE(l.ok());
  EXPECT_NEAR(*l * kDegPerRad, 89.0, 1e-12);
  EXPECT_NEAR(*legacy_axis_angle(a, 2, 0) * kDegPerRad, 90.0, 1e-12);
}

TEST(Tilt, RejectsBadInput) {
  auto z = tilt_from_accel(Vec3::Zero());
  ASSERT_FALSE(z.ok());
  EXPECT_HAS(z.error().message, "reading is zero");
  EXPECT_EQ(z.error().code, ErrorCode::invalid_argument);
  auto n = tilt_from_accel(Vec3(0, std::nan(""), 1));
  ASSERT_FALSE(n.ok());
  EXPECT_HAS(n.error().message, "not finite");
  EXPECT_EQ(n.error().code, ErrorCode::invalid_argument);
  auto ax = axis_angle_to_vertical(Vec3(0, 0, 1), 3);
  ASSERT_FALSE(ax.ok());
  EXPECT_EQ(ax.error().code, ErrorCode::out_of_range);
  EXPECT_HAS(ax.error().message, "axis 3 is not 0 (x), 1 (y) or 2 (z)");
  EXPECT_FALSE(legacy_axis_angle(Vec3(0, 0, 1), 2, 2).ok());
  auto ib = inclination_between(Vec3(0, 0, 1), Vec3::Zero());
  ASSERT_FALSE(ib.ok());
  EXPECT_HAS(ib.error().message, "sensor b");
  EXPECT_EQ(ib.error().code, ErrorCode::invalid_argument);
}

// Issue 14 item 15: the norm of (1e300, 1e300, 1e300) overflowed, and
// tilt_from_accel returned success with up = (0, 0, 0); 1e-300 was "zero".
TEST(Tilt, ExtremeMagnitudesGiveTheAnglesOfTheDirection) {
  const Vec3 dir = Vec3(1, 2, 3).normalized();
  const auto ref = tilt_from_accel(Vec3(1, 2, 3));
  ASSERT_TRUE(ref.ok());
  for (const double scale : {1e300, 1e-300, 1e200, 1e-200, 1e-307}) {
    const Vec3 a = Vec3(1, 2, 3) * scale;
    auto t = tilt_from_accel(a);
    ASSERT_TRUE(t.ok()) << scale << ": " << t.error().message;
    EXPECT_EIGEN_NEAR(t->up, dir, 1e-15) << scale;
    EXPECT_TRUE(t->up.allFinite());
    EXPECT_NEAR(t->magnitude / scale / std::sqrt(14.0), 1.0, 1e-15);
    EXPECT_EIGEN_NEAR(t->axis_to_vertical_rad, ref->axis_to_vertical_rad, 1e-15) << scale;
    EXPECT_NEAR(t->roll_rad, ref->roll_rad, 1e-15);
    EXPECT_NEAR(t->pitch_rad, ref->pitch_rad, 1e-15);
    EXPECT_NEAR(*axis_angle_to_vertical(a, 2), ref->axis_to_vertical_rad.z(), 1e-15) << scale;
    EXPECT_NEAR(*legacy_axis_angle(a, 2, 0), std::acos(1 / std::sqrt(14.0)), 1e-15) << scale;
    // The angle of the direction to itself and to its opposite, also across scales.
    EXPECT_NEAR(*angle_between(a, Vec3(1, 2, 3)), 0.0, 1e-15) << scale;
    EXPECT_NEAR(*inclination_between(a, -a), kPi, 1e-15) << scale;
    EXPECT_NEAR(*angle_between(a, Vec3(-2, 1, 0) * scale), kPi / 2, 1e-15) << scale;
  }
  const auto t = tilt_from_accel(Vec3(1e300, 1e300, 1e300));
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t->magnitude, std::sqrt(3.0) * 1e300, 1e285);
  EXPECT_EIGEN_NEAR(t->up, Vec3::Ones().normalized(), 1e-15);
  // The smallest subnormal reading is not zero.
  const double tiny = std::numeric_limits<double>::denorm_min();
  const auto s = tilt_from_accel(Vec3(0, tiny, 0));
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->up, Vec3(0, 1, 0));
  EXPECT_EQ(s->magnitude, tiny);
}

TEST(Tilt, MagnitudeOverflowIsAnError) {
  // |a| = 1.7e308 * sqrt(3) is beyond the largest double (1.8e308).
  const double big = 1.7e308;
  auto t = tilt_from_accel(Vec3(big, big, big));
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(t.error().message, "is too large for a double (overflow)") << t.error().message;
  EXPECT_HAS(t.error().message, "1.7e+308");
  // The angles need no magnitude and stay defined.
  EXPECT_NEAR(*axis_angle_to_vertical(Vec3(big, big, big), 0), std::acos(1 / std::sqrt(3.0)),
              1e-15);
  EXPECT_NEAR(*inclination_between(Vec3(big, big, big), Vec3(0, 0, -big)),
              kPi - std::acos(1 / std::sqrt(3.0)), 1e-15);
  // The largest finite reading along an axis still has a magnitude.
  const double max = std::numeric_limits<double>::max();
  auto m = tilt_from_accel(Vec3(0, 0, -max));
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->magnitude, max);
  EXPECT_EQ(m->up, Vec3(0, 0, -1));
}
