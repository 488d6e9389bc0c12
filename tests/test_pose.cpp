// The foundation pose module (pose.hpp): names, parser, nearest pose, angles.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "imucal/pose.hpp"

namespace imucal {
namespace {

constexpr CanonicalPose kAll[6] = {CanonicalPose::pos_x, CanonicalPose::neg_x,
                                   CanonicalPose::pos_y, CanonicalPose::neg_y,
                                   CanonicalPose::pos_z, CanonicalPose::neg_z};

TEST(Pose, OneNamePerPoseAndTheParserReadsItBack) {
  const char* names[6] = {"+X up", "-X up", "+Y up", "-Y up", "+Z up", "-Z up"};
  for (int i = 0; i < 6; ++i) {
    EXPECT_STREQ(to_string(kAll[i]), names[i]);
    auto back = parse_pose(names[i]);
    ASSERT_TRUE(back.ok()) << names[i];
    EXPECT_EQ(*back, kAll[i]);
    EXPECT_STREQ(nearest_pose_name(canonical_up(kAll[i]) * 9.81), names[i]);
  }
  EXPECT_STREQ(to_string(static_cast<CanonicalPose>(9)), "?");
  const char* axes[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  for (int i = 0; i < 6; ++i) EXPECT_STREQ(axis_name(kAll[i]), axes[i]);
  EXPECT_STREQ(axis_name(static_cast<CanonicalPose>(-1)), "?");
}

TEST(Pose, ParserTakesWhatUsersWrite) {
  EXPECT_EQ(*parse_pose("+x"), CanonicalPose::pos_x);
  EXPECT_EQ(*parse_pose("-Y"), CanonicalPose::neg_y);
  EXPECT_EQ(*parse_pose("z"), CanonicalPose::pos_z);
  EXPECT_EQ(*parse_pose("  -Z up "), CanonicalPose::neg_z);
  EXPECT_EQ(*parse_pose("+y UP"), CanonicalPose::pos_y);
  for (const char* bad : {"", "+", "w", "+xy", "x down", "--x", "1", "+X upp"}) {
    auto r = parse_pose(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
    EXPECT_NE(r.error().message.find(std::string("'") + bad + "'"), std::string::npos)
        << r.error().message;
    EXPECT_NE(r.error().message.find("e.g. +x, -Y, z"), std::string::npos);
  }
}

TEST(Pose, NearestPoseOfRawCountsAndTies) {
  // A raw reading after removing a 32768 zero, 45 deg off +y towards +z but a little more y.
  EXPECT_EQ(nearest_canonical_pose(Vec3(100.0, 4100.0, 4000.0)), CanonicalPose::pos_y);
  EXPECT_EQ(nearest_canonical_pose(Vec3(1.0, -1.0, 0.0)), CanonicalPose::pos_x);  // tie: x first
  EXPECT_EQ(nearest_canonical_pose(Vec3::Zero()), CanonicalPose::pos_z);
}

TEST(Pose, AnglesToADirectionAndToTheAxes) {
  const double a = 30.0 * kPi / 180.0;
  const Vec3 up(std::sin(a), 0.0, std::cos(a));
  EXPECT_NEAR(angle_to_direction_rad(up, canonical_up(CanonicalPose::pos_z)), a, 1e-15);
  EXPECT_NEAR(angle_to_direction_rad(16384.0 * up, Vec3(0, 0, -2)), kPi - a, 1e-15);
  // Accurate near 0 where acos(dot) loses half the digits.
  EXPECT_NEAR(angle_to_direction_rad(Vec3(1e-9, 0, 1), Vec3(0, 0, 1)), 1e-9, 1e-22);
  const Vec3 ax = axis_angles_rad(up);
  EXPECT_NEAR(ax.x(), kPi / 2 - a, 1e-15);
  EXPECT_NEAR(ax.y(), kPi / 2, 1e-15);
  EXPECT_NEAR(ax.z(), a, 1e-15);
  EXPECT_TRUE(std::isnan(angle_to_direction_rad(Vec3::Zero(), up)));
  EXPECT_TRUE(std::isnan(axis_angles_rad(Vec3(std::numeric_limits<double>::infinity(), 0, 0)).x()));
}

TEST(Pose, CorrectionErrorsNameTheBadDirection) {
  auto r = pose_correction(Vec3::Zero(), Vec3::UnitZ());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_NE(r.error().message.find("measured up direction"), std::string::npos);
  auto q = pose_correction(Vec3::UnitZ(), Vec3(0, std::nan(""), 1));
  ASSERT_FALSE(q.ok());
  EXPECT_NE(q.error().message.find("required up direction"), std::string::npos);
}

}  // namespace
}  // namespace imucal
