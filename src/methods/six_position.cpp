#include "imucal/six_position.hpp"

#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/numeric.hpp"
#include "core/raw_gravity.hpp"
#include "imucal/pose.hpp"

namespace imucal {

namespace {

using detail::angle_between;
using detail::fmt_num;
using detail::fmt_vec;

constexpr std::size_t kN = kSixPositionPoses;

/// "+X" of "+X up".
std::string axis_label(std::size_t j) { return std::string(six_position_pose_name(j), 2); }

Status check_options(const SixPositionOptions& o, const char* fn) {
  const auto bad = [&](const char* what, double v, const char* need) {
    return Status(make_error(ErrorCode::invalid_argument,
                             std::string(fn) + what + " must be " + need + ", got " + fmt_num(v)));
  };
  if (!(o.gravity > 0.0) || !std::isfinite(o.gravity)) return bad("gravity", o.gravity, "> 0");
  if (o.input_gravity && !(*o.input_gravity > 0.0 && std::isfinite(*o.input_gravity)))
    return bad("input_gravity", *o.input_gravity, "> 0 when set");
  if (!(o.magnitude_tolerance > 0.0) || !std::isfinite(o.magnitude_tolerance))
    return bad("magnitude_tolerance", o.magnitude_tolerance, "> 0");
  if (!(o.max_pose_error_deg > 0.0 && o.max_pose_error_deg <= 90.0))
    return bad("max_pose_error_deg", o.max_pose_error_deg, "in (0, 90]");
  if (!(o.max_pair_error_deg > 0.0 && o.max_pair_error_deg <= 180.0))
    return bad("max_pair_error_deg", o.max_pair_error_deg, "in (0, 180]");
  if (!(o.warn_pose_error_deg >= 0.0) || !std::isfinite(o.warn_pose_error_deg))
    return bad("warn_pose_error_deg", o.warn_pose_error_deg, ">= 0");
  if (!(o.warn_midpoint_spread >= 0.0) || !std::isfinite(o.warn_midpoint_spread))
    return bad("warn_midpoint_spread", o.warn_midpoint_spread, ">= 0");
  if (!(o.warn_residual >= 0.0) || !std::isfinite(o.warn_residual))
    return bad("warn_residual", o.warn_residual, ">= 0");
  return {};
}

/// What the pose checks find; shared by the closed form and the LS fit.
struct PoseCheck {
  Mat3 Up = Mat3::Zero();  ///< columns m_X+, m_Y+, m_Z+
  Mat3 Un = Mat3::Zero();  ///< columns m_X-, m_Y-, m_Z-
  Vec3 bias_per_axis = Vec3::Zero();
  Vec3 bias_mean_of_six = Vec3::Zero();
  std::array<Vec3, 3> midpoints{};
  double midpoint_spread = 0.0;
  double raw_gravity = 0.0;  ///< mean over the axes of |U_d col| / 2
  std::array<double, kN> pose_error_rad{};
  Vec3 pair_error_rad = Vec3::Zero();
  std::vector<std::string> warnings;
};

/// Validates the six means and computes the figures both methods report.
Result<PoseCheck> check_poses(const std::array<Vec3, kN>& m, const SixPositionOptions& o,
                              const char* fn) {
  if (auto st = check_options(o, fn); !st) return st.error();
  for (std::size_t j = 0; j < kN; ++j)
    if (!m[j].allFinite())
      return make_error(ErrorCode::degenerate, std::string(fn) + "pose " +
                                                   six_position_pose_name(j) +
                                                   ": mean reading is not finite " + fmt_vec(m[j]));
  PoseCheck c;
  for (int a = 0; a < 3; ++a) {
    c.Up.col(a) = m[2 * a];
    c.Un.col(a) = m[2 * a + 1];
  }
  // Ferraris Eq. 20: the bias is the diagonal of (U_p + U_n) / 2.
  const Mat3 B = (c.Up + c.Un) / 2.0;
  c.bias_per_axis = B.diagonal();
  for (std::size_t j = 0; j < kN; ++j) c.bias_mean_of_six += m[j];
  c.bias_mean_of_six /= static_cast<double>(kN);
  for (int a = 0; a < 3; ++a) c.midpoints[a] = B.col(a);
  for (int a = 0; a < 3; ++a)
    for (int k = a + 1; k < 3; ++k)
      c.midpoint_spread = std::max(c.midpoint_spread, (c.midpoints[a] - c.midpoints[k]).norm());

  // 1. Each reading, seen from the centre of all six, must point to its own
  //    pose (catches a pose taken the wrong way up or out of order before the
  //    bias it would spoil blames another pose; works for any raw offset).
  for (std::size_t j = 0; j < kN; ++j) {
    const std::size_t seen = nearest_six_position_pose(m[j] - c.bias_mean_of_six);
    if (seen != j)
      return make_error(ErrorCode::degenerate,
                        std::string(fn) + "pose " + six_position_pose_name(j) + ": the reading " +
                            fmt_vec(m[j]) + " looks like " + six_position_pose_name(seen) +
                            " (seen from the centre " + fmt_vec(c.bias_mean_of_six) +
                            " of the six readings): the sensor was turned the wrong way or the "
                            "poses are out of order (expected +X, -X, +Y, -Y, +Z, -Z up)");
  }
  // 2. Each bias-free reading must be near its axis.
  for (std::size_t j = 0; j < kN; ++j) {
    const Vec3 d = m[j] - c.bias_per_axis;
    const double e = angle_between(d, six_position_pose_direction(j));
    c.pose_error_rad[j] = e;
    if (e * kDegPerRad > o.max_pose_error_deg)
      return make_error(ErrorCode::degenerate,
                        std::string(fn) + "pose " + six_position_pose_name(j) +
                            ": the bias-free reading " + fmt_vec(d) + " is " +
                            fmt_num(e * kDegPerRad, 3) + " deg from the " + axis_label(j) +
                            " axis (limit " + fmt_num(o.max_pose_error_deg, 3) +
                            " deg): the fixture was tilted or the sensor moved");
  }
  // 3. The two poses of a pair must be opposite.
  for (int a = 0; a < 3; ++a) {
    const Vec3 dp = c.Up.col(a) - c.bias_per_axis;
    const Vec3 dn = c.Un.col(a) - c.bias_per_axis;
    const double e = angle_between(dp, -dn);
    c.pair_error_rad(a) = e;
    if (e * kDegPerRad > o.max_pair_error_deg)
      return make_error(
          ErrorCode::degenerate,
          std::string(fn) + "poses " + six_position_pose_name(2 * a) + " and " +
              six_position_pose_name(2 * a + 1) + " are not opposite: their bias-free readings " +
              fmt_vec(dp) + " and " + fmt_vec(dn) + " are " + fmt_num(180.0 - e * kDegPerRad, 4) +
              " deg apart, " + fmt_num(e * kDegPerRad, 3) + " deg from antiparallel (limit " +
              fmt_num(o.max_pair_error_deg, 3) + " deg)");
  }
  // 4. Magnitudes, when the raw gravity is known.
  if (o.input_gravity) {
    const double g_raw = *o.input_gravity;
    for (std::size_t j = 0; j < kN; ++j) {
      const double mag = (m[j] - c.bias_per_axis).norm();
      if (std::abs(mag - g_raw) > o.magnitude_tolerance * g_raw)
        return make_error(ErrorCode::degenerate,
                          std::string(fn) + "pose " + six_position_pose_name(j) +
                              ": bias-free reading magnitude " + fmt_num(mag) +
                              " is far from the gravity in the input's units " + fmt_num(g_raw) +
                              " (allowed +-" + fmt_num(100.0 * o.magnitude_tolerance) +
                              " %): was the sensor still, are the units right?" +
                              counts_per_g_hint(mag));
    }
  }
  const Mat3 Ud = c.Up - c.Un;
  if (detail::is_singular(Ud))
    return make_error(ErrorCode::degenerate,
                      std::string(fn) +
                          "the pair differences U_p - U_n are linearly dependent "
                          "(reciprocal condition number " +
                          fmt_num(detail::rcond(Ud), 3) + ")");
  c.raw_gravity = Ud.colwise().norm().mean() / 2.0;

  // Warnings.
  for (std::size_t j = 0; j < kN; ++j) {
    const double e = c.pose_error_rad[j] * kDegPerRad;
    if (e > o.warn_pose_error_deg)
      c.warnings.push_back(std::string("pose ") + six_position_pose_name(j) + " is " +
                           fmt_num(e, 3) + " deg from the " + axis_label(j) +
                           " axis: the fixture was tilted or the sensor sits askew in it; the "
                           "calibration absorbs this into R (output in the fixture frame)");
  }
  if (c.midpoint_spread > o.warn_midpoint_spread * c.raw_gravity)
    c.warnings.push_back("the pair midpoints (m+ + m-)/2 of the X, Y, Z pairs spread by " +
                         fmt_num(c.midpoint_spread, 4) + " raw units (" +
                         fmt_num(100.0 * c.midpoint_spread / c.raw_gravity, 3) +
                         " % of the raw gravity " + fmt_num(c.raw_gravity) +
                         "): the poses are not exact or the sensor is not affine; the per-axis "
                         "and mean-of-six biases differ by " +
                         fmt_num((c.bias_per_axis - c.bias_mean_of_six).norm(), 4));
  return c;
}

/// Per-pose residual warnings plus those of compute_quality().
void quality_warnings(const CalibrationQuality& q, const SixPositionOptions& o,
                      std::vector<std::string>& out) {
  for (std::size_t j = 0; j < q.residuals_after.size() && j < kN; ++j) {
    const double r = q.residuals_after[j];
    if (std::abs(r) > o.warn_residual * o.gravity)
      out.push_back(std::string("pose ") + six_position_pose_name(j) +
                    ": |S (m - b)| misses gravity by " + fmt_num(r, 4) + " (" +
                    fmt_num(100.0 * r / o.gravity, 3) +
                    " %): the six poses are not consistent with one affine model");
  }
  out.insert(out.end(), q.warnings.begin(), q.warnings.end());
}

Status check_blocks(const std::array<BlockStats, kN>& p, const char* fn) {
  for (std::size_t j = 0; j < kN; ++j)
    if (p[j].count == 0)
      return make_error(ErrorCode::invalid_argument,
                        std::string(fn) + "pose " + six_position_pose_name(j) + " has no samples");
  return {};
}

std::array<Vec3, kN> means_of(const std::array<BlockStats, kN>& p) {
  std::array<Vec3, kN> m;
  for (std::size_t j = 0; j < kN; ++j) m[j] = p[j].mean;
  return m;
}

std::vector<Vec3> canonical_truths(double g) {
  std::vector<Vec3> t(kN);
  for (std::size_t j = 0; j < kN; ++j) t[j] = g * six_position_pose_direction(j);
  return t;
}

/// The LS core: design rows [t^T 1]; fills everything but the uncertainties
/// and returns the pseudo-inverse P (4 x N) in *pinv.
Result<ForwardModelFit> fit_core(const std::vector<Vec3>& truth, const std::vector<Vec3>& meas,
                                 Eigen::MatrixXd* pinv) {
  const char* fn = "fit_forward_model: ";
  if (truth.size() != meas.size())
    return make_error(ErrorCode::invalid_argument,
                      std::string(fn) + "got " + std::to_string(truth.size()) +
                          " true values but " + std::to_string(meas.size()) + " measurements");
  const std::size_t n = truth.size();
  if (n < 4)
    return make_error(ErrorCode::degenerate,
                      std::string(fn) +
                          "need at least 4 readings for the 12 parameters (4 per "
                          "axis), got " +
                          std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (!truth[i].allFinite())
      return make_error(ErrorCode::degenerate, std::string(fn) + "true value " + std::to_string(i) +
                                                   " is not finite " + fmt_vec(truth[i]));
    if (!meas[i].allFinite())
      return make_error(ErrorCode::degenerate, std::string(fn) + "measurement " +
                                                   std::to_string(i) + " is not finite " +
                                                   fmt_vec(meas[i]));
  }
  const auto rows = static_cast<Eigen::Index>(n);
  Eigen::MatrixXd A(rows, 4);
  Eigen::MatrixXd Y(rows, 3);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const auto k = static_cast<std::size_t>(i);
    A.block<1, 3>(i, 0) = truth[k].transpose();
    A(i, 3) = 1.0;
    Y.row(i) = meas[k].transpose();
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  qr.setThreshold(1e-10);
  if (qr.rank() < 4)
    return make_error(ErrorCode::degenerate,
                      std::string(fn) +
                          "the true values do not determine the model (design "
                          "rank " +
                          std::to_string(qr.rank()) + " < 4): they must not all lie in one plane");
  const Eigen::MatrixXd X = qr.solve(Y);  // 4 x 3: column i = [S_f(i, 0..2) b_i]
  ForwardModelFit f;
  f.S_f = X.topRows<3>().transpose();
  f.b = X.row(3).transpose();
  if (detail::is_singular(f.S_f))
    return make_error(ErrorCode::degenerate, std::string(fn) + "the fitted S_f is singular");
  f.calibration.S = f.S_f.inverse();
  f.calibration.b = f.b;
  f.dof = n - 4;
  Vec3 ssr = Vec3::Zero();
  f.residuals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    f.residuals[i] = meas[i] - (f.S_f * truth[i] + f.b);
    ssr += f.residuals[i].cwiseAbs2();
  }
  f.rms_residual = (ssr / static_cast<double>(n)).cwiseSqrt();
  if (f.dof > 0) f.residual_std = (ssr / static_cast<double>(f.dof)).cwiseSqrt();
  if (pinv) *pinv = qr.solve(Eigen::MatrixXd::Identity(rows, rows));
  return f;
}

SixPositionLsResult ls_result(ForwardModelFit fit, PoseCheck&& check,
                              const std::array<Vec3, kN>& means, const SixPositionOptions& o) {
  SixPositionLsResult r;
  r.fit = std::move(fit);
  auto fe = to_ferraris(r.fit.calibration);  // S_f is non-singular here
  if (fe) r.ferraris = *fe;
  r.quality = compute_quality(std::vector<Vec3>(means.begin(), means.end()), r.fit.calibration,
                              o.gravity, detail::raw_gravity(o));
  r.warnings = std::move(check.warnings);
  quality_warnings(r.quality, o, r.warnings);
  return r;
}

}  // namespace

const char* six_position_pose_name(std::size_t j) noexcept {
  // The pose order +X, -X, +Y, -Y, +Z, -Z is CanonicalPose's.
  return j < kN ? to_string(static_cast<CanonicalPose>(j)) : "?";
}

Vec3 six_position_pose_direction(std::size_t j) noexcept {
  if (j >= kN) return Vec3::Zero();
  return (j % 2 == 0 ? 1.0 : -1.0) * Vec3::Unit(static_cast<Eigen::Index>(j / 2));
}

std::size_t nearest_six_position_pose(const Vec3& a) noexcept {
  // The pose order +X, -X, +Y, -Y, +Z, -Z is CanonicalPose's.
  return static_cast<std::size_t>(nearest_canonical_pose(a));
}

Result<SixPositionResult> calibrate_six_position(const std::array<Vec3, kN>& m,
                                                 const SixPositionOptions& o) {
  const char* fn = "six_position: ";
  auto chk = check_poses(m, o, fn);
  if (!chk) return chk.error();
  PoseCheck& c = *chk;

  SixPositionResult r;
  r.bias_per_axis = c.bias_per_axis;
  r.bias_mean_of_six = c.bias_mean_of_six;
  r.pair_midpoints = c.midpoints;
  r.midpoint_spread = c.midpoint_spread;
  r.pose_error_before_rad = c.pose_error_rad;
  r.pair_error_rad = c.pair_error_rad;
  const Vec3 b = o.bias_rule == SixPositionBiasRule::per_axis ? c.bias_per_axis
                                                              : c.bias_mean_of_six;

  // Ferraris Eq. 21-23 in imucal's order of operations:
  // U_d = U_p - U_n, k^2 = diag(U_d U_d^T) / (4 g^2), R = (K^-1 U_d) / (2 g).
  const double g = o.gravity;
  const Mat3 Ud = c.Up - c.Un;
  const Vec3 k_sq = (1.0 / (4.0 * (g * g))) * (Ud * Ud.transpose()).diagonal();
  r.ferraris.k = k_sq.cwiseSqrt();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.ferraris.R(i, j) = Ud(i, j) * (1.0 / r.ferraris.k(i)) / (2.0 * g);
  r.ferraris.b = b;
  r.forward = Ud / (2.0 * g);
  auto cal = from_ferraris(r.ferraris);
  if (!cal) return make_error(cal.error().code, std::string(fn) + cal.error().message);
  r.calibration = *cal;

  for (std::size_t j = 0; j < kN; ++j) {
    r.calibrated_pose_means[j] = r.calibration.apply(m[j]);
    r.pose_error_after_rad[j] =
        angle_between(r.calibrated_pose_means[j], six_position_pose_direction(j));
  }
  r.quality = compute_quality(std::vector<Vec3>(m.begin(), m.end()), r.calibration, g,
                              detail::raw_gravity(o));
  r.warnings = std::move(c.warnings);
  quality_warnings(r.quality, o, r.warnings);
  return r;
}

Result<SixPositionResult> calibrate_six_position(const std::array<BlockStats, kN>& p,
                                                 const SixPositionOptions& o) {
  if (auto st = check_blocks(p, "six_position: "); !st) return st.error();
  auto res = calibrate_six_position(means_of(p), o);
  if (!res) return res;
  SixPositionResult& r = *res;
  SixPositionUncertainty& u = r.uncertainty;
  const double g = o.gravity;
  for (int i = 0; i < 3; ++i) {
    if (o.bias_rule == SixPositionBiasRule::per_axis) {
      u.bias(i) = 0.5 * std::hypot(p[2 * i].u_a(i), p[2 * i + 1].u_a(i));
    } else {
      double s = 0.0;
      for (std::size_t j = 0; j < kN; ++j) s += p[j].u_a(i) * p[j].u_a(i);
      u.bias(i) = std::sqrt(s) / static_cast<double>(kN);
    }
    for (int j = 0; j < 3; ++j)
      u.forward(i, j) = std::hypot(p[2 * j].u_a(i), p[2 * j + 1].u_a(i)) / (2.0 * g);
  }
  const Mat3& S = r.calibration.S;
  const Mat3& R = r.ferraris.R;
  const Mat3 var_f = u.forward.cwiseAbs2();
  // dS = -S dS_f S  ->  var S(k,l) = sum_ij S(k,i)^2 var_f(i,j) S(j,l)^2.
  u.S = (S.cwiseAbs2() * var_f * S.cwiseAbs2()).cwiseSqrt();
  for (int i = 0; i < 3; ++i) {
    double vk = 0.0;
    for (int j = 0; j < 3; ++j) vk += R(i, j) * R(i, j) * var_f(i, j);
    u.k(i) = std::sqrt(vk);
    for (int j = 0; j < 3; ++j) {
      double vr = 0.0;
      for (int l = 0; l < 3; ++l) {
        const double c = (j == l ? 1.0 : 0.0) - R(i, j) * R(i, l);
        vr += c * c * var_f(i, l);
      }
      u.R(i, j) = std::sqrt(vr) / r.ferraris.k(i);
    }
  }
  r.has_uncertainty = true;
  return res;
}

Result<ForwardModelFit> fit_forward_model(const std::vector<Vec3>& truth,
                                          const std::vector<Vec3>& measured) {
  return fit_core(truth, measured, nullptr);
}

Result<ForwardModelFit> fit_forward_model(const std::vector<Vec3>& truth,
                                          const std::vector<BlockStats>& measured) {
  std::vector<Vec3> m(measured.size());
  for (std::size_t i = 0; i < measured.size(); ++i) {
    if (measured[i].count == 0)
      return make_error(ErrorCode::invalid_argument,
                        "fit_forward_model: measurement " + std::to_string(i) + " has no samples");
    m[i] = measured[i].mean;
  }
  Eigen::MatrixXd P;
  auto f = fit_core(truth, m, &P);
  if (!f) return f;
  // theta_i = P y_i  ->  var theta_ik = sum_n P(k, n)^2 u_n(i)^2.
  for (int i = 0; i < 3; ++i) {
    Eigen::VectorXd var_y(static_cast<Eigen::Index>(measured.size()));
    for (std::size_t n = 0; n < measured.size(); ++n)
      var_y(static_cast<Eigen::Index>(n)) = measured[n].u_a(i) * measured[n].u_a(i);
    const Eigen::VectorXd var_theta = P.cwiseAbs2() * var_y;
    for (int j = 0; j < 3; ++j) f->u_S_f(i, j) = std::sqrt(var_theta(j));
    f->u_b(i) = std::sqrt(var_theta(3));
  }
  f->has_uncertainty = true;
  return f;
}

Result<SixPositionLsResult> calibrate_six_position_least_squares(const std::array<Vec3, kN>& m,
                                                                 const SixPositionOptions& o) {
  const char* fn = "calibrate_six_position_least_squares: ";
  auto chk = check_poses(m, o, fn);
  if (!chk) return chk.error();
  auto fit = fit_forward_model(canonical_truths(o.gravity), std::vector<Vec3>(m.begin(), m.end()));
  if (!fit) return make_error(fit.error().code, std::string(fn) + fit.error().message);
  return ls_result(std::move(fit).value(), std::move(chk).value(), m, o);
}

Result<SixPositionLsResult> calibrate_six_position_least_squares(
    const std::array<BlockStats, kN>& p, const SixPositionOptions& o) {
  const char* fn = "calibrate_six_position_least_squares: ";
  if (auto st = check_blocks(p, fn); !st) return st.error();
  const auto m = means_of(p);
  auto chk = check_poses(m, o, fn);
  if (!chk) return chk.error();
  auto fit =
      fit_forward_model(canonical_truths(o.gravity), std::vector<BlockStats>(p.begin(), p.end()));
  if (!fit) return make_error(fit.error().code, std::string(fn) + fit.error().message);
  return ls_result(std::move(fit).value(), std::move(chk).value(), m, o);
}

}  // namespace imucal
