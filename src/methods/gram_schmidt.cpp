#include "imucal/gram_schmidt.hpp"

#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "core/numeric.hpp"
#include "core/raw_gravity.hpp"
#include "imucal/pose.hpp"
#include "imucal/quality.hpp"

namespace imucal {

namespace {

using detail::angle_between;
using detail::fmt_num;

Vec3 row_angles(const Mat3& m) {
  return Vec3(angle_between(m.row(0).transpose(), m.row(1).transpose()),
              angle_between(m.row(0).transpose(), m.row(2).transpose()),
              angle_between(m.row(1).transpose(), m.row(2).transpose()));
}

/// M = L Q from the QR factorisation of M^T (Householder; the same factors as
/// Gram-Schmidt on the rows of M, computed stably), with a positive diagonal of L.
void factor_lq(const Mat3& M, Mat3& L, Mat3& Q) {
  Eigen::HouseholderQR<Mat3> qr(M.transpose());
  Mat3 Qt = qr.householderQ();
  Mat3 R = qr.matrixQR().triangularView<Eigen::Upper>();
  for (int i = 0; i < 3; ++i) {
    if (R(i, i) < 0.0) {
      R.row(i) *= -1.0;
      Qt.col(i) *= -1.0;
    }
  }
  L = R.transpose();
  Q = Qt.transpose();
}

/// Q = Rz(yaw) Ry(pitch) Rx(roll) -> (roll, pitch, yaw).
Vec3 rpy_of(const Mat3& Q) {
  return Vec3(std::atan2(Q(2, 1), Q(2, 2)), std::atan2(-Q(2, 0), std::hypot(Q(2, 1), Q(2, 2))),
              std::atan2(Q(1, 0), Q(0, 0)));
}

Vec3 row_norms(const Mat3& m) { return Vec3(m.row(0).norm(), m.row(1).norm(), m.row(2).norm()); }

/// The outputs whose uncertainty is propagated: S (9, column-major), b (3),
/// sensitivity (3), axis angles (3), mounting roll/pitch/yaw (3).
constexpr int kOutputs = 21;
using OutputVec = Eigen::Matrix<double, kOutputs, 1>;

/// The method's map from pose means and bias to the outputs (the same
/// computation as calibrate_gram_schmidt(), without its checks).
OutputVec outputs(const std::array<Vec3, 3>& means, const Vec3& bias, double gravity) {
  Mat3 M;
  for (int j = 0; j < 3; ++j) M.col(j) = means[j] - bias;
  Mat3 L, Q;
  factor_lq(M, L, Q);
  const Mat3 S = gravity * L.inverse();
  OutputVec y;
  y.segment<9>(0) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(S.data());
  y.segment<3>(9) = bias;
  y.segment<3>(12) = row_norms(M) / gravity;
  y.segment<3>(15) = row_angles(M);
  y.segment<3>(18) = rpy_of(Q);
  return y;
}

/// The 3-pose rule on plain means (bias_three_pose() without its checks).
Vec3 three_pose_rule(const std::array<Vec3, 3>& m) {
  return Vec3(0.5 * (m[1].x() + m[2].x()), 0.5 * (m[0].y() + m[2].y()),
              0.5 * (m[0].z() + m[1].z()));
}

/// First-order propagation (cmake/docs/derivations.md, Gram–Schmidt) of u(x)
/// through outputs(); with `bias_u` null the bias is the 3-pose rule of the perturbed means.
GramSchmidtUncertainty propagate(const std::array<BlockStats, 3>& poses, const Vec3& bias,
                                 const Vec3* bias_u, double gravity, double g_in) {
  const double h = kGramSchmidtJacobianStep * g_in;
  std::array<Vec3, 3> means{poses[0].mean, poses[1].mean, poses[2].mean};
  const auto eval = [&](const std::array<Vec3, 3>& m, const Vec3& b) {
    return outputs(m, bias_u ? b : three_pose_rule(m), gravity);
  };
  OutputVec var = OutputVec::Zero();
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      const double u = poses[j].u_a(i);
      if (u == 0.0) continue;
      std::array<Vec3, 3> mp = means, mm = means;
      mp[j](i) += h;
      mm[j](i) -= h;
      const OutputVec d = (eval(mp, bias) - eval(mm, bias)) / (2.0 * h);
      var += (d * u).cwiseAbs2();
    }
  }
  if (bias_u) {
    for (int i = 0; i < 3; ++i) {
      const double u = (*bias_u)(i);
      if (u == 0.0) continue;
      Vec3 bp = bias, bm = bias;
      bp(i) += h;
      bm(i) -= h;
      const OutputVec d = (eval(means, bp) - eval(means, bm)) / (2.0 * h);
      var += (d * u).cwiseAbs2();
    }
  }
  const OutputVec sd = var.cwiseSqrt();
  const OutputVec y = eval(means, bias);
  GramSchmidtUncertainty u;
  u.S = Eigen::Map<const Mat3>(sd.data());
  u.bias = sd.segment<3>(9);
  u.sensitivity_ppm = 1e6 * sd.segment<3>(12).cwiseQuotient(y.segment<3>(12));
  u.axis_angles_rad = sd.segment<3>(15);
  u.mounting_rpy_rad = sd.segment<3>(18);
  return u;
}

Status check_poses(const std::array<BlockStats, 3>& poses) {
  for (int j = 0; j < 3; ++j) {
    if (poses[j].count == 0)
      return make_error(
          ErrorCode::invalid_argument,
          std::string("gram_schmidt: pose ") + gram_schmidt_pose_name(j) + " has no samples");
    if (!poses[j].u_a.allFinite() || (poses[j].u_a.array() < 0.0).any())
      return make_error(ErrorCode::invalid_argument,
                        std::string("gram_schmidt: pose ") + gram_schmidt_pose_name(j) +
                            ": u_A is not finite and >= 0 " + detail::fmt_vec(poses[j].u_a));
  }
  return {};
}

}  // namespace

const char* gram_schmidt_pose_name(int j) noexcept {
  // Pose j is axis j up: CanonicalPose 2 j (+X, +Y, +Z up).
  return (j >= 0 && j < 3) ? to_string(static_cast<CanonicalPose>(2 * j)) : "?";
}

Result<GramSchmidtResult> calibrate_gram_schmidt(const std::array<Vec3, 3>& pose_means,
                                                 const Vec3& bias, const GramSchmidtOptions& opt) {
  const char* fn = "gram_schmidt: ";
  if (!(opt.gravity > 0.0) || !std::isfinite(opt.gravity))
    return make_error(
        ErrorCode::invalid_argument,
        std::string(fn) + "gravity must be a positive number, got " + fmt_num(opt.gravity));
  if (opt.input_gravity && !(*opt.input_gravity > 0.0 && std::isfinite(*opt.input_gravity)))
    return make_error(
        ErrorCode::invalid_argument,
        std::string(fn) + "input_gravity must be > 0 when set, got " + fmt_num(*opt.input_gravity));
  if (!bias.allFinite())
    return make_error(ErrorCode::invalid_argument,
                      std::string(fn) + "bias is not finite " + detail::fmt_vec(bias));
  const double g_in = detail::raw_gravity(opt);

  GramSchmidtResult r;
  for (int j = 0; j < 3; ++j) {
    if (!pose_means[j].allFinite())
      return make_error(ErrorCode::invalid_argument,
                        std::string(fn) + "pose " + gram_schmidt_pose_name(j) +
                            ": mean reading is not finite " + detail::fmt_vec(pose_means[j]));
    r.M.col(j) = pose_means[j] - bias;
  }

  // 1. Each reading must be about one g.
  for (int j = 0; j < 3; ++j) {
    const double mag = r.M.col(j).norm();
    if (std::abs(mag - g_in) > opt.magnitude_tolerance * g_in)
      return make_error(
          ErrorCode::degenerate,
          std::string(fn) + "pose " + gram_schmidt_pose_name(j) + ": bias-free reading magnitude " +
              fmt_num(mag) + " is far from the gravity in the input's units " + fmt_num(g_in) +
              " (allowed +-" + fmt_num(100.0 * opt.magnitude_tolerance) +
              " %): was the sensor still, are the units right?" + counts_per_g_hint(mag));
  }
  // 2. The three poses must point in distinct directions.
  for (int j = 0; j < 3; ++j) {
    for (int k = j + 1; k < 3; ++k) {
      const double a = angle_between(r.M.col(j), r.M.col(k)) * kDegPerRad;
      if (a < opt.min_pose_separation_deg)
        return make_error(ErrorCode::degenerate,
                          std::string(fn) + "poses " + gram_schmidt_pose_name(j) + " and " +
                              gram_schmidt_pose_name(k) + " are only " + fmt_num(a, 3) +
                              " deg apart (need >= " + fmt_num(opt.min_pose_separation_deg, 3) +
                              " deg): the sensor was not turned between them");
    }
  }
  // 3. Each pose must be near its own axis.
  for (int j = 0; j < 3; ++j) {
    const double a = angle_between(r.M.col(j), Vec3::Unit(j)) * kDegPerRad;
    r.pose_error_before_rad(j) = a * kRadPerDeg;
    if (a > opt.max_pose_error_deg)
      return make_error(ErrorCode::degenerate,
                        std::string(fn) + "pose " + gram_schmidt_pose_name(j) +
                            ": the reading is " + fmt_num(a, 3) + " deg from the " +
                            std::string(gram_schmidt_pose_name(j), 2) + " axis (limit " +
                            fmt_num(opt.max_pose_error_deg, 3) + " deg); the sensor looks like " +
                            nearest_pose_name(r.M.col(j)));
  }
  // 4. M = L Q from the QR factorisation of M^T.
  factor_lq(r.M, r.L, r.Q);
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
  r.mounting_rpy_rad = rpy_of(Q);
  r.sensitivity = row_norms(r.M) / opt.gravity;
  r.mounting_angle_rad = std::acos(std::clamp((Q.trace() - 1.0) / 2.0, -1.0, 1.0));

  const Mat3 calibrated = r.calibration.S * r.M;
  r.axis_angles_before_rad = row_angles(r.M);
  r.axis_angles_after_rad = row_angles(calibrated);
  for (int j = 0; j < 3; ++j) r.calibrated_pose_means[j] = calibrated.col(j);
  return r;
}

Result<GramSchmidtResult> calibrate_gram_schmidt(const std::array<Vec3, 3>& pose_means,
                                                 const GramSchmidtOptions& options) {
  auto bias = bias_three_pose(pose_means);
  if (!bias) return bias.error();
  return calibrate_gram_schmidt(pose_means, bias->bias, options);
}

Result<GramSchmidtResult> calibrate_gram_schmidt(const std::array<BlockStats, 3>& poses,
                                                 const BiasEstimate& bias,
                                                 const GramSchmidtOptions& options) {
  if (auto st = check_poses(poses); !st) return st.error();
  if (!bias.u.allFinite() || (bias.u.array() < 0.0).any())
    return make_error(
        ErrorCode::invalid_argument,
        "gram_schmidt: the bias uncertainty is not finite and >= 0 " + detail::fmt_vec(bias.u));
  const std::array<Vec3, 3> means{poses[0].mean, poses[1].mean, poses[2].mean};
  auto r = calibrate_gram_schmidt(means, bias.bias, options);
  if (!r) return r;
  const double g_in = detail::raw_gravity(options);
  r->uncertainty = propagate(poses, bias.bias, &bias.u, options.gravity, g_in);
  r->has_uncertainty = true;
  return r;
}

Result<GramSchmidtResult> calibrate_gram_schmidt(const std::array<BlockStats, 3>& poses,
                                                 const GramSchmidtOptions& options) {
  if (auto st = check_poses(poses); !st) return st.error();
  auto bias = bias_three_pose(poses);
  if (!bias) return bias.error();
  const std::array<Vec3, 3> means{poses[0].mean, poses[1].mean, poses[2].mean};
  auto r = calibrate_gram_schmidt(means, bias->bias, options);
  if (!r) return r;
  const double g_in = detail::raw_gravity(options);
  r->uncertainty = propagate(poses, bias->bias, nullptr, options.gravity, g_in);
  r->has_uncertainty = true;
  return r;
}

}  // namespace imucal
