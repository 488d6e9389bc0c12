#include "imucal/gram_schmidt.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <Eigen/QR>
#include <cmath>

#include "imucal/detail/numeric.hpp"
#include "imucal/procedure.hpp"

namespace imucal {

namespace {

using detail::angle_between;
using detail::fmt_num;

const char* const kPoseNames[3] = {"+X up", "+Y up", "+Z up"};

Vec3 row_angles(const Mat3& m) {
  return Vec3(angle_between(m.row(0).transpose(), m.row(1).transpose()),
              angle_between(m.row(0).transpose(), m.row(2).transpose()),
              angle_between(m.row(1).transpose(), m.row(2).transpose()));
}

}  // namespace

const char* gram_schmidt_pose_name(int j) noexcept {
  return (j >= 0 && j < 3) ? kPoseNames[j] : "?";
}

Result<GramSchmidtResult> gram_schmidt_calibrate(const std::array<Vec3, 3>& pose_means,
                                                 const Vec3& bias,
                                                 const GramSchmidtOptions& opt) {
  const char* fn = "gram_schmidt: ";
  if (!(opt.gravity > 0.0) || !std::isfinite(opt.gravity))
    return make_error(ErrorCode::invalid_argument,
                      std::string(fn) + "gravity must be a positive number, got " +
                          fmt_num(opt.gravity));
  if (!(opt.input_gravity >= 0.0) || !std::isfinite(opt.input_gravity))
    return make_error(ErrorCode::invalid_argument,
                      std::string(fn) + "input_gravity must be >= 0, got " +
                          fmt_num(opt.input_gravity));
  if (!bias.allFinite())
    return make_error(ErrorCode::invalid_argument,
                      std::string(fn) + "bias is not finite " + detail::fmt_vec(bias));
  const double g_in = opt.input_gravity > 0.0 ? opt.input_gravity : opt.gravity;

  GramSchmidtResult r;
  for (int j = 0; j < 3; ++j) {
    if (!pose_means[j].allFinite())
      return make_error(ErrorCode::invalid_argument, std::string(fn) + "pose " + kPoseNames[j] +
                                                         ": mean reading is not finite " +
                                                         detail::fmt_vec(pose_means[j]));
    r.M.col(j) = pose_means[j] - bias;
  }

  // 1. Each reading must be about one g.
  for (int j = 0; j < 3; ++j) {
    const double mag = r.M.col(j).norm();
    if (std::abs(mag - g_in) > opt.magnitude_tolerance * g_in)
      return make_error(
          ErrorCode::degenerate,
          std::string(fn) + "pose " + kPoseNames[j] + ": bias-free reading magnitude " +
              fmt_num(mag) + " is far from gravity " + fmt_num(g_in) + " (allowed +-" +
              fmt_num(100.0 * opt.magnitude_tolerance) +
              " %): was the sensor still, are the units right (see input_gravity)?");
  }
  // 2. The three poses must point in distinct directions.
  for (int j = 0; j < 3; ++j) {
    for (int k = j + 1; k < 3; ++k) {
      const double a = angle_between(r.M.col(j), r.M.col(k)) * kDegPerRad;
      if (a < opt.min_pose_separation_deg)
        return make_error(ErrorCode::degenerate,
                          std::string(fn) + "poses " + kPoseNames[j] + " and " + kPoseNames[k] +
                              " are only " + fmt_num(a, 3) + " deg apart (need >= " +
                              fmt_num(opt.min_pose_separation_deg, 3) +
                              " deg): the sensor was not turned between them");
    }
  }
  // 3. Each pose must be near its own axis.
  for (int j = 0; j < 3; ++j) {
    const double a = angle_between(r.M.col(j), Vec3::Unit(j)) * kDegPerRad;
    r.pose_error_before_rad(j) = a * kRadPerDeg;
    if (a > opt.max_pose_error_deg)
      return make_error(ErrorCode::degenerate,
                        std::string(fn) + "pose " + kPoseNames[j] + ": the reading is " +
                            fmt_num(a, 3) + " deg from the " + std::string(kPoseNames[j], 2) +
                            " axis (limit " + fmt_num(opt.max_pose_error_deg, 3) +
                            " deg); the sensor looks like " + canonical_pose_name(r.M.col(j)));
  }
  // 4. M = L Q from the QR factorisation of M^T (Householder; the same
  //    factors as Gram-Schmidt on the rows of M, computed stably).
  Eigen::HouseholderQR<Mat3> qr(r.M.transpose());
  Mat3 Qt = qr.householderQ();
  Mat3 R = qr.matrixQR().triangularView<Eigen::Upper>();
  for (int i = 0; i < 3; ++i) {
    if (R(i, i) < 0.0) {
      R.row(i) *= -1.0;
      Qt.col(i) *= -1.0;
    }
  }
  r.L = R.transpose();
  r.Q = Qt.transpose();
  if (r.Q.determinant() < 0.0)
    return make_error(ErrorCode::degenerate,
                      std::string(fn) +
                          "the three poses form a left-handed set: one pose was taken upside "
                          "down or two poses were swapped (expected +X, +Y, +Z up in that order)");
  if (detail::is_singular(r.L))
    return make_error(ErrorCode::degenerate, std::string(fn) + "the pose matrix is singular");

  r.calibration.S = opt.gravity * r.L.inverse();
  r.calibration.b = bias;

  // Mounting: Q = Rz(yaw) Ry(pitch) Rx(roll).
  const Mat3& Q = r.Q;
  r.mounting_rpy_rad = Vec3(std::atan2(Q(2, 1), Q(2, 2)),
                            std::atan2(-Q(2, 0), std::hypot(Q(2, 1), Q(2, 2))),
                            std::atan2(Q(1, 0), Q(0, 0)));
  r.mounting_angle_rad = std::acos(std::clamp((Q.trace() - 1.0) / 2.0, -1.0, 1.0));

  const Mat3 calibrated = r.calibration.S * r.M;
  r.axis_angles_before_rad = row_angles(r.M);
  r.axis_angles_after_rad = row_angles(calibrated);
  for (int j = 0; j < 3; ++j) r.calibrated_pose_means[j] = calibrated.col(j);
  return r;
}

Result<GramSchmidtResult> gram_schmidt_calibrate(const std::array<Vec3, 3>& pose_means,
                                                 const GramSchmidtOptions& options) {
  auto bias = bias_three_pose(pose_means);
  if (!bias) return bias.error();
  return gram_schmidt_calibrate(pose_means, bias->bias, options);
}

}  // namespace imucal
