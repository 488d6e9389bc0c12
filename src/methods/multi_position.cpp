#include "imucal/multi_position.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unsupported/Eigen/NonLinearOptimization>

#include "core/numeric.hpp"
#include "core/raw_gravity.hpp"
#include "methods/lm_status.hpp"

namespace imucal {

namespace {

using detail::fmt_num;
using detail::fmt_vec;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using Row9 = Eigen::Matrix<double, 1, 9>;

const std::string kFn = "multi_position: ";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Smallest eigenvalue ratio of the (scaled) normal matrix accepted as "determined".
constexpr double kMinNormalRcond = 1e-12;

Error fail(ErrorCode code, const std::string& msg) { return make_error(code, kFn + msg); }

Mat3 t_of(const MultiPositionVector& th) {
  Mat3 T = Mat3::Identity();
  T(0, 1) = th(6);
  T(0, 2) = th(7);
  T(1, 2) = th(8);
  return T;
}

Mat3 s_of(const MultiPositionVector& th) { return t_of(th) * th.segment<3>(3).asDiagonal(); }

/// theta of an upper-triangular S with a non-zero diagonal.
MultiPositionVector theta_of_triangular(const Mat3& S, const Vec3& b) {
  MultiPositionVector th;
  th.head<3>() = b;
  th.segment<3>(3) = S.diagonal();
  th(6) = S(0, 1) / S(1, 1);
  th(7) = S(0, 2) / S(2, 2);
  th(8) = S(1, 2) / S(2, 2);
  return th;
}

/// Magnitude residual r = |T K (a - b)| - g of one pose; optionally its
/// gradient in theta (`row`) and in the reading a (`n = S^T y/|y|`).
double residual(const MultiPositionVector& th, const Vec3& a, double g, Row9* row, Vec3* grad_a) {
  const Mat3 T = t_of(th);
  const Vec3 k = th.segment<3>(3);
  const Vec3 x = a - th.head<3>();
  const Vec3 kx = k.cwiseProduct(x);
  const Vec3 y = T * kx;
  const double n = y.norm();
  Vec3 nvec = Vec3::Zero();
  if (n > 0.0) {
    const Vec3 yh = y / n;
    const Vec3 tty = T.transpose() * yh;  // d|y|/d(Kx)
    nvec = k.cwiseProduct(tty);           // S^T yh = K T^T yh
    if (row) {
      row->segment<3>(0) = -nvec.transpose();
      row->segment<3>(3) = tty.cwiseProduct(x).transpose();
      (*row)(6) = yh(0) * kx(1);
      (*row)(7) = yh(0) * kx(2);
      (*row)(8) = yh(1) * kx(2);
    }
  } else if (row) {
    row->setZero();
  }
  if (grad_a) *grad_a = nvec;
  return n - g;
}

/// First-order variance of r_i: n^T diag(var) n.
double residual_variance(const MultiPositionVector& th, const Vec3& a, double g, const Vec3& var) {
  Vec3 n;
  residual(th, a, g, nullptr, &n);
  return n.cwiseProduct(n).dot(var);
}

/// The residual functor of Eigen's Levenberg–Marquardt (MINPACK lmder).
struct MagnitudeFunctor {
  const std::vector<Vec3>* means = nullptr;
  const VecX* weights = nullptr;
  double g = 1.0;

  int values() const { return static_cast<int>(means->size()); }
  int inputs() const { return 9; }

  int operator()(const VecX& x, VecX& f) const {
    const MultiPositionVector th = x;
    f.resize(values());
    for (int i = 0; i < values(); ++i)
      f(i) = (*weights)(i)*residual(th, (*means)[static_cast<std::size_t>(i)], g, nullptr, nullptr);
    return f.allFinite() ? 0 : -1;
  }

  int df(const VecX& x, MatX& J) const {
    const MultiPositionVector th = x;
    J.resize(values(), 9);
    Row9 row;
    for (int i = 0; i < values(); ++i) {
      residual(th, (*means)[static_cast<std::size_t>(i)], g, &row, nullptr);
      J.row(i) = (*weights)(i)*row;
    }
    return J.allFinite() ? 0 : -1;
  }
};

using LmOutcome = detail::LmRun;

LmOutcome run_lm(const std::vector<Vec3>& means, const VecX& w, double g,
                 const MultiPositionOptions& opt, MultiPositionVector& th) {
  MagnitudeFunctor fn;
  fn.means = &means;
  fn.weights = &w;
  fn.g = g;
  VecX x = th;
  const LmOutcome out =
      detail::run_levenberg_marquardt(fn, opt.max_function_evaluations, opt.tolerance, x);
  if (out.converged) th = x;
  return out;
}

/// Inverse of a symmetric positive-definite matrix after scaling it to unit
/// diagonal; false (and the reciprocal condition number) when it is singular.
bool scaled_inverse(const MultiPositionMatrix& A, MultiPositionMatrix* inv, double* rcond) {
  *rcond = 0.0;
  const MultiPositionVector d = A.diagonal();
  if (!A.allFinite() || (d.array() <= 0.0).any()) return false;
  const MultiPositionVector s = d.cwiseSqrt().cwiseInverse();
  const MultiPositionMatrix C = s.asDiagonal() * A * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<MultiPositionMatrix> es(C);
  if (es.info() != Eigen::Success) return false;
  const MultiPositionVector ev = es.eigenvalues();
  *rcond = ev(8) > 0.0 ? ev(0) / ev(8) : 0.0;
  if (!(*rcond >= kMinNormalRcond)) return false;
  const MultiPositionMatrix Cinv =
      es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  *inv = s.asDiagonal() * Cinv * s.asDiagonal();
  *inv = 0.5 * (*inv + inv->transpose());
  return true;
}

/// Angles 90 deg - angle(row_i, row_j) of S^-1 = K^-1 T^-1, radians; only T matters.
Vec3 nonortho_rad_of_t(double txy, double txz, double tyz) {
  Mat3 T = Mat3::Identity();
  T(0, 1) = txy;
  T(0, 2) = txz;
  T(1, 2) = tyz;
  const Mat3 Ti = T.inverse();
  auto ang = [&](int i, int j) {
    return 0.5 * kPi - detail::angle_between(Ti.row(i).transpose(), Ti.row(j).transpose());
  };
  return Vec3(ang(0, 1), ang(0, 2), ang(1, 2));
}

/// The derived 1-sigma figures of a covariance at parameters th.
MultiPositionUncertainty derive(const MultiPositionMatrix& C, const MultiPositionVector& th) {
  MultiPositionUncertainty u;
  u.covariance = C;
  u.std_dev = C.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (!C.allFinite()) u.std_dev.setConstant(kNaN);
  u.bias_sigma = u.std_dev.head<3>();
  const Mat3 S = s_of(th);
  const Mat3 Cbb = C.topLeftCorner<3, 3>();
  u.bias_sigma_calibrated = (S * Cbb * S.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
  if (!Cbb.allFinite()) u.bias_sigma_calibrated.setConstant(kNaN);
  u.scale_sigma_ppm = 1e6 * u.std_dev.segment<3>(3).cwiseQuotient(th.segment<3>(3).cwiseAbs());
  // G = d(angles)/d(t) by central differences.
  Mat3 G;
  const double h = 1e-6;
  for (int j = 0; j < 3; ++j) {
    Vec3 tp = th.tail<3>(), tm = th.tail<3>();
    tp(j) += h;
    tm(j) -= h;
    G.col(j) = (nonortho_rad_of_t(tp(0), tp(1), tp(2)) - nonortho_rad_of_t(tm(0), tm(1), tm(2))) /
               (2.0 * h);
  }
  const Mat3 Ctt = C.bottomRightCorner<3, 3>();
  u.nonorthogonality_sigma_deg =
      kDegPerRad * (G * Ctt * G.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
  if (!Ctt.allFinite()) u.nonorthogonality_sigma_deg.setConstant(kNaN);
  return u;
}

struct Start {
  MultiPositionVector theta;
  std::string kind;
};

/// Algebraic starting point: ellipsoid fit, sphere fit as fallback.
Result<Start> algebraic_start(const std::vector<Vec3>& m, double g) {
  const std::size_t N = m.size();
  Vec3 c = Vec3::Zero();
  for (const Vec3& a : m) c += a;
  c /= static_cast<double>(N);
  double ss = 0.0;
  for (const Vec3& a : m) ss += (a - c).squaredNorm();
  const double s = std::sqrt(ss / static_cast<double>(N));
  if (!(s > 0.0)) return fail(ErrorCode::degenerate, "all pose means are equal");
  MatX D(static_cast<Eigen::Index>(N), 9);
  for (std::size_t i = 0; i < N; ++i) {
    const Vec3 z = (m[i] - c) / s;
    D.row(static_cast<Eigen::Index>(i)) << z.x() * z.x(), z.y() * z.y(), z.z() * z.z(),
        2 * z.x() * z.y(), 2 * z.x() * z.z(), 2 * z.y() * z.z(), 2 * z.x(), 2 * z.y(), 2 * z.z();
  }
  Eigen::JacobiSVD<MatX> svd(D, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const VecX sv = svd.singularValues();
  if (!(sv(8) > 1e-10 * sv(0)))
    return fail(ErrorCode::degenerate,
                "the pose directions do not determine an ellipsoid (singular value ratio " +
                    fmt_num(sv(0) > 0 ? sv(8) / sv(0) : 0.0, 3) +
                    "): they lie on one plane or cone; spread the poses over the sphere");
  const VecX p = svd.solve(VecX::Ones(static_cast<Eigen::Index>(N)));
  Mat3 M;
  M << p(0), p(3), p(4), p(3), p(1), p(5), p(4), p(5), p(2);
  const Vec3 v = p.tail<3>();
  Start st;
  Eigen::FullPivLU<Mat3> lu(M);
  if (lu.isInvertible()) {
    const Vec3 zc = -lu.solve(v);
    const double rho = 1.0 + zc.dot(M * zc);
    if (rho > 0.0 && zc.allFinite()) {
      Eigen::LLT<Mat3> llt(M / rho);
      if (llt.info() == Eigen::Success) {
        const Mat3 U = llt.matrixU();
        const Mat3 S = (g / s) * U;
        if (S.allFinite() && (S.diagonal().array() > 0.0).all()) {
          st.theta = theta_of_triangular(S, c + s * zc);
          st.kind = "ellipsoid";
          return st;
        }
      }
    }
  }
  // Fallback: sphere |z|^2 = 2 c'^T z + d.
  MatX A(static_cast<Eigen::Index>(N), 4);
  VecX rhs(static_cast<Eigen::Index>(N));
  for (std::size_t i = 0; i < N; ++i) {
    const Vec3 z = (m[i] - c) / s;
    A.row(static_cast<Eigen::Index>(i)) << 2 * z.x(), 2 * z.y(), 2 * z.z(), 1.0;
    rhs(static_cast<Eigen::Index>(i)) = z.squaredNorm();
  }
  const VecX q = A.colPivHouseholderQr().solve(rhs);
  const Vec3 cc = q.head<3>();
  const double r2 = q(3) + cc.squaredNorm();
  if (!(r2 > 0.0) || !q.allFinite())
    return fail(ErrorCode::degenerate, "neither an ellipsoid nor a sphere fits the pose means");
  st.theta = theta_of_triangular((g / (s * std::sqrt(r2))) * Mat3::Identity(), c + s * cc);
  st.kind = "sphere";
  return st;
}

/// Greedy count of distinct directions (each new direction farther than
/// min_deg from every earlier representative). A zero vector has no
/// direction and is not counted.
std::size_t count_distinct(const std::vector<Vec3>& m, double min_deg) {
  std::vector<Vec3> reps;
  const double cos_min = std::cos(min_deg * kRadPerDeg);
  for (const Vec3& a : m) {
    if (!(a.norm() > 0.0)) continue;
    const Vec3 u = a.normalized();
    bool seen = false;
    for (const Vec3& r : reps) {
      if (u.dot(r) > cos_min) {
        seen = true;
        break;
      }
    }
    if (!seen) reps.push_back(u);
  }
  return reps.size();
}

bool finite_pos(double x) { return std::isfinite(x) && x > 0.0; }

/// The weighted least-squares problem of the fit: the pose means, their
/// per-axis variances (absolute when `known`, relative otherwise), gravity and
/// the options.
struct FitProblem {
  const std::vector<Vec3>& m;       ///< pose means
  const std::vector<Vec3>& var;     ///< per-axis variance of each mean
  bool known;                       ///< whether var is absolute
  double g;                         ///< gravity of the calibrated output
  const MultiPositionOptions& opt;  ///< the options

  std::size_t size() const { return m.size(); }

  /// Weights w_i (see the header): 1, or 1/sqrt(v_i) (known noise), or
  /// sqrt(mean(rho)/rho_i) (noise known up to a common factor).
  VecX weights_at(const MultiPositionVector& t) const {
    const std::size_t N = size();
    VecX w = VecX::Ones(static_cast<Eigen::Index>(N));
    if (opt.weighting == MultiPositionWeighting::uniform) return w;
    VecX v(static_cast<Eigen::Index>(N));
    for (std::size_t i = 0; i < N; ++i)
      v(static_cast<Eigen::Index>(i)) = residual_variance(t, m[i], g, var[i]);
    if (!(v.array() > 0.0).all() || !v.allFinite()) return w;
    if (known) return VecX(v.cwiseSqrt().cwiseInverse());
    return VecX((v.mean() * v.cwiseInverse()).cwiseSqrt());
  }

  /// The weighted cost at t.
  double cost_at(const MultiPositionVector& t, const VecX& w) const {
    double c = 0.0;
    for (std::size_t i = 0; i < size(); ++i) {
      const double r = w(static_cast<Eigen::Index>(i)) * residual(t, m[i], g, nullptr, nullptr);
      c += r * r;
    }
    return c;
  }

  /// Inverse of the normal matrix J^T W J at t; false when it is singular
  /// (rc: its reciprocal condition number after scaling to unit diagonal).
  bool normal_inverse(const MultiPositionVector& t, const VecX& wt, MultiPositionMatrix* inv,
                      double* rc) const {
    MultiPositionMatrix A = MultiPositionMatrix::Zero();
    Row9 row;
    for (std::size_t i = 0; i < size(); ++i) {
      residual(t, m[i], g, &row, nullptr);
      const double w2 = wt(static_cast<Eigen::Index>(i)) * wt(static_cast<Eigen::Index>(i));
      A += w2 * row.transpose() * row;
    }
    return scaled_inverse(A, inv, rc);
  }

  /// The error of a normal matrix with reciprocal condition number rc.
  static Error degenerate_error(double rc) {
    return fail(ErrorCode::degenerate,
                "the poses do not determine all 9 parameters (reciprocal condition number of "
                "the normal matrix " +
                    fmt_num(rc, 3) + "): spread the poses over the whole sphere");
  }
};

/// Checks the options and the pose means (enough of them, finite, non-zero).
Status check_fit_input(const std::vector<Vec3>& m, const MultiPositionOptions& opt) {
  if (!finite_pos(opt.gravity))
    return fail(ErrorCode::invalid_argument,
                "gravity must be a positive number, got " + fmt_num(opt.gravity));
  if (opt.input_gravity && !(*opt.input_gravity > 0.0 && std::isfinite(*opt.input_gravity)))
    return fail(ErrorCode::invalid_argument,
                "input_gravity must be > 0 when set, got " + fmt_num(*opt.input_gravity));
  if (!(opt.min_distinct_deg >= 0.0 && opt.min_distinct_deg < 90.0))
    return fail(ErrorCode::invalid_argument,
                "min_distinct_deg must be in [0, 90), got " + fmt_num(opt.min_distinct_deg));
  if (!std::isfinite(opt.min_coverage))
    return fail(ErrorCode::invalid_argument, "min_coverage is not finite");
  if (opt.max_function_evaluations <= 0)
    return fail(ErrorCode::invalid_argument, "max_function_evaluations must be > 0, got " +
                                                 std::to_string(opt.max_function_evaluations));
  if (!(opt.tolerance >= 0.0) || !std::isfinite(opt.tolerance))
    return fail(ErrorCode::invalid_argument,
                "tolerance must be >= 0, got " + fmt_num(opt.tolerance));

  const std::size_t N = m.size();
  if (N < kMultiPositionMinPoses)
    return fail(ErrorCode::degenerate, "got " + std::to_string(N) + " pose means, need at least " +
                                           std::to_string(kMultiPositionMinPoses) +
                                           " (one per parameter: 3 biases, 3 " +
                                           "scales, 3 non-orthogonality terms)");
  for (std::size_t i = 0; i < N; ++i) {
    if (!m[i].allFinite())
      return fail(ErrorCode::invalid_argument,
                  "pose " + std::to_string(i) + ": mean is not finite " + fmt_vec(m[i]));
    if (m[i].squaredNorm() == 0.0)
      return fail(ErrorCode::invalid_argument, "pose " + std::to_string(i) + ": mean is zero");
  }
  return {};
}

/// The pose directions used to count distinct poses, seen from the sensor's zero.
std::vector<Vec3> pose_directions(const std::vector<Vec3>& m, const Result<Start>& start) {
  const std::size_t N = m.size();
  // The pose directions are those of the readings seen from the sensor's
  // zero, not from the origin of the raw units: a raw zero offset of several
  // g (unsigned counts, zero at 32768) makes every raw reading point nearly
  // the same way from the origin. With the algebraic start they are its
  // calibrated directions S0 (m_i - b0); when no ellipsoid fits (too few
  // distinct poses, a plane), the directions from the centroid of the means.
  std::vector<Vec3> dirs(N);
  if (start) {
    const Mat3 S0 = s_of(start->theta);
    const Vec3 b0 = start->theta.head<3>();
    for (std::size_t i = 0; i < N; ++i) dirs[i] = S0 * (m[i] - b0);
  } else {
    Vec3 c = Vec3::Zero();
    for (const Vec3& a : m) c += a;
    c /= static_cast<double>(N);
    for (std::size_t i = 0; i < N; ++i) dirs[i] = m[i] - c;
  }
  return dirs;
}

/// Solves from the start th (replaced by the solution): the normal matrix must be
/// regular at the start, then one Levenberg-Marquardt run (uniform weights) or two
/// (the weights re-evaluated at the first solution). Sets the solver figures of res
/// and returns the final weights.
Result<VecX> solve(const FitProblem& pb, MultiPositionVector& th, MultiPositionResult& res) {
  const std::vector<Vec3>& m = pb.m;
  const MultiPositionOptions& opt = pb.opt;
  const double g = pb.g;
  VecX w = pb.weights_at(th);
  // The poses must determine the 9 parameters at the start already (else the
  // solver would wander along the flat directions and report non-convergence).
  MultiPositionMatrix Ainv;
  double rc = 0.0;
  if (!pb.normal_inverse(th, w, &Ainv, &rc)) return FitProblem::degenerate_error(rc);
  res.initial_cost = pb.cost_at(th, w);
  const int runs = opt.weighting == MultiPositionWeighting::uniform ? 1 : 2;
  for (int run = 0; run < runs; ++run) {
    if (run > 0) w = pb.weights_at(th);
    const LmOutcome lm = run_lm(m, w, g, opt, th);
    res.iterations += lm.iterations;
    res.function_evaluations += lm.evaluations;
    res.solver_runs = run + 1;
    res.solver_status = lm.status;
    res.final_cost = lm.cost;
    if (!lm.converged)
      return fail(ErrorCode::not_converged,
                  "Levenberg-Marquardt did not converge (run " + std::to_string(run + 1) +
                      "): " + lm.status + " after " + std::to_string(res.iterations) +
                      " iterations and " + std::to_string(res.function_evaluations) +
                      " residual evaluations; last cost " + fmt_num(lm.cost) + " (initial cost " +
                      fmt_num(res.initial_cost) +
                      "); the means may not lie on an ellipsoid: check that every pose was "
                      "still and the data are accelerometer readings");
  }
  return w;
}

/// The canonical form of the solution th (positive diagonal of S) and the
/// calibration in its three forms.
Status canonical_form(MultiPositionVector& th, MultiPositionResult& res) {
  // Canonical form: positive diagonal (the cost is unchanged by the sign flip
  // of a row of S; to_imu_tk() flips it by its QR step).
  {
    TriadCalibration c{s_of(th), th.head<3>()};
    auto p = multi_position_parameters(c);
    if (!p) return fail(ErrorCode::degenerate, "the fitted S is singular");
    th = *p;
  }

  res.parameters = th;
  res.calibration.S = s_of(th);
  res.calibration.b = th.head<3>();
  {
    auto tk = to_imu_tk(res.calibration);
    if (!tk) return tk.error();
    res.imu_tk = *tk;
    auto fe = to_ferraris(res.calibration);
    if (!fe) return fe.error();
    res.ferraris = *fe;
  }
  res.nonorthogonality_deg = kDegPerRad * nonortho_rad_of_t(th(6), th(7), th(8));
  return {};
}

/// The covariance of the parameters at the solution th with weights w: the noise
/// scale known or from the residuals, and the chi-square and outlier warnings.
Status covariance(const FitProblem& pb, const MultiPositionVector& th, const VecX& w,
                  const char* noise_name, MultiPositionResult& res,
                  std::vector<std::string>& warnings) {
  const std::vector<Vec3>& m = pb.m;
  const std::vector<Vec3>& var = pb.var;
  const bool known = pb.known;
  const double g = pb.g;
  const std::size_t N = pb.size();
  MultiPositionMatrix Ainv;
  double rc = 0.0;
  // Residuals, Jacobian and per-pose variances at the solution.
  MultiPositionMatrix B = MultiPositionMatrix::Zero();
  VecX r(static_cast<Eigen::Index>(N)), rho(static_cast<Eigen::Index>(N));
  std::vector<Row9> rows(N);
  for (std::size_t i = 0; i < N; ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    r(ii) = residual(th, m[i], g, &rows[i], nullptr);
    rho(ii) = residual_variance(th, m[i], g, var[i]);
  }
  if (!pb.normal_inverse(th, w, &Ainv, &rc)) return FitProblem::degenerate_error(rc);
  // Noise scale: known, or s^2 from the residuals.
  double s2 = 1.0;
  const std::size_t dof = N - kMultiPositionMinPoses;
  if (!known) {
    if (dof > 0) {
      double chi = 0.0;
      for (Eigen::Index i = 0; i < r.size(); ++i) chi += r(i) * r(i) / rho(i);
      s2 = chi / static_cast<double>(dof);
    } else {
      s2 = kNaN;
    }
  }
  for (std::size_t i = 0; i < N; ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    const double w2 = w(ii) * w(ii);
    B += w2 * w2 * s2 * rho(ii) * rows[i].transpose() * rows[i];
  }
  const MultiPositionMatrix cov = Ainv * B * Ainv;
  res.uncertainty = derive(std::isfinite(s2) ? MultiPositionMatrix(0.5 * (cov + cov.transpose()))
                                             : MultiPositionMatrix::Constant(kNaN),
                           th);
  res.noise_known = known;
  res.reduced_chi2 = kNaN;
  if (known) {
    res.covariance_source = "per-pose noise (BlockStats)";
    if (dof > 0) {
      double chi = 0.0;
      for (Eigen::Index i = 0; i < r.size(); ++i) chi += r(i) * r(i) / rho(i);
      res.reduced_chi2 = chi / static_cast<double>(dof);
      const double limit = 1.0 + 4.0 * std::sqrt(2.0 / static_cast<double>(dof));
      if (res.reduced_chi2 > limit)
        warnings.push_back("residuals larger than the pose noise explains (reduced chi-square " +
                           fmt_num(res.reduced_chi2, 3) + " > " + fmt_num(limit, 3) +
                           "): poses not fully still or errors beyond the model; the "
                           "covariance from the noise is optimistic");
    }
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      const double z = std::abs(r(i)) / std::sqrt(rho(i));
      if (z > 6.0)
        warnings.push_back("pose " + std::to_string(i) + ": residual " + fmt_num(r(i), 3) + " is " +
                           fmt_num(z, 3) + " sigma of its noise (outlier?)");
    }
  } else if (dof > 0) {
    res.covariance_source = std::string("residuals (") + noise_name +
                            " s = " + fmt_num(std::sqrt(s2), 3) +
                            " raw units, N - 9 = " + std::to_string(dof) + " dof)";
  } else {
    res.covariance_source = "unavailable (9 poses without known noise: no residual dof)";
    warnings.push_back(
        "exactly 9 poses and unknown noise: the fit is exact, the covariance is unavailable "
        "(NaN); add poses or pass BlockStats");
  }

  return {};
}

/// Coverage: 3 lambda_min of the covariance of the unit calibrated directions,
/// the octants visited and the low-coverage warning.
void coverage(const std::vector<Vec3>& m, const MultiPositionOptions& opt, MultiPositionResult& res,
              std::vector<std::string>& warnings) {
  const std::size_t N = m.size();
  {
    Vec3 mean = Vec3::Zero();
    std::vector<Vec3> u(N);
    bool oct[8] = {false, false, false, false, false, false, false, false};
    for (std::size_t i = 0; i < N; ++i) {
      u[i] = res.calibration.apply(m[i]).normalized();
      mean += u[i];
      oct[(u[i].x() < 0 ? 1 : 0) + (u[i].y() < 0 ? 2 : 0) + (u[i].z() < 0 ? 4 : 0)] = true;
    }
    mean /= static_cast<double>(N);
    Mat3 C = Mat3::Zero();
    for (const Vec3& x : u) C += (x - mean) * (x - mean).transpose();
    C /= static_cast<double>(N);
    Eigen::SelfAdjointEigenSolver<Mat3> es(C, Eigen::EigenvaluesOnly);
    res.coverage = 3.0 * std::max(0.0, es.eigenvalues()(0));
    res.octants_covered = static_cast<int>(std::count(std::begin(oct), std::end(oct), true));
    if (res.coverage < opt.min_coverage)
      warnings.push_back("low pose coverage " + fmt_num(res.coverage, 3) + " (< " +
                         fmt_num(opt.min_coverage, 3) + "; " + std::to_string(res.octants_covered) +
                         " of 8 octants): bias and scale are poorly separated; spread the poses "
                         "over the whole sphere");
  }
}

/// The fit. var: per-axis variance of each mean (absolute when known,
/// relative otherwise).
/// `noise_name` names the noise scale s of the relative variances when the
/// noise is unknown ("noise of a mean", "per-sample noise").
Result<MultiPositionResult> fit(const std::vector<Vec3>& m, const std::vector<Vec3>& var,
                                bool known, const char* noise_name, const MultiPositionOptions& opt,
                                std::vector<std::string> warnings) {
  if (auto st = check_fit_input(m, opt); !st) return st.error();
  const std::size_t N = m.size();
  const double g = opt.gravity;
  auto start = algebraic_start(m, g);
  const std::vector<Vec3> dirs = pose_directions(m, start);
  const std::size_t distinct = count_distinct(dirs, opt.min_distinct_deg);
  if (distinct < kMultiPositionMinPoses)
    return fail(ErrorCode::degenerate,
                "the " + std::to_string(N) + " poses point in only " + std::to_string(distinct) +
                    " distinct directions (closer than " + fmt_num(opt.min_distinct_deg, 3) +
                    " deg count as one, seen from the " +
                    (start ? "fitted zero of the sensor" : "centre of the pose means") +
                    "), need at least " + std::to_string(kMultiPositionMinPoses) +
                    ": turn the sensor to more orientations");
  if (!start) return start.error();
  MultiPositionVector th = start->theta;

  MultiPositionResult res;
  res.initialisation = start->kind;
  const FitProblem pb{m, var, known, g, opt};
  auto w = solve(pb, th, res);
  if (!w) return w.error();
  if (auto st = canonical_form(th, res); !st) return st.error();
  res.pose_count = N;
  res.distinct_directions = distinct;
  if (auto st = covariance(pb, th, *w, noise_name, res, warnings); !st) return st.error();
  coverage(m, opt, res, warnings);

  const double raw_target = detail::raw_gravity(opt);
  res.quality = compute_quality(m, res.calibration, g, raw_target);
  if (res.quality.rms_after > kMultiPositionMaxRelRms * g)
    warnings.push_back("the fit leaves an RMS residual of " +
                       fmt_num(100.0 * res.quality.rms_after / g, 3) +
                       " % of gravity (initialisation: " + res.initialisation +
                       "): the means do not lie on an ellipsoid; poses not still, outliers or "
                       "not accelerometer data");
  for (const auto& s : res.quality.warnings) warnings.push_back(s);
  res.warnings = std::move(warnings);
  return res;
}

}  // namespace

Vec3 sensor_axis_nonorthogonality_deg(const Mat3& S) {
  if (detail::is_singular(S)) return Vec3::Constant(kNaN);
  const Mat3 Si = S.inverse();
  auto ang = [&](int i, int j) {
    return 0.5 * kPi - detail::angle_between(Si.row(i).transpose(), Si.row(j).transpose());
  };
  return kDegPerRad * Vec3(ang(0, 1), ang(0, 2), ang(1, 2));
}

Result<MultiPositionVector> multi_position_parameters(const TriadCalibration& cal) {
  auto tk = to_imu_tk(cal);
  if (!tk) return tk.error();
  MultiPositionVector th;
  th.head<3>() = tk->b;
  th.segment<3>(3) = tk->k;
  th(6) = tk->T(0, 1);
  th(7) = tk->T(0, 2);
  th(8) = tk->T(1, 2);
  return th;
}

Result<MultiPositionResult> calibrate_multi_position(const std::vector<Vec3>& means,
                                                     const MultiPositionOptions& options) {
  return fit(means, std::vector<Vec3>(means.size(), Vec3::Ones()), false, "noise of a mean",
             options, {});
}

Result<MultiPositionResult> calibrate_multi_position(const std::vector<Vec3>& means,
                                                     const std::vector<std::size_t>& counts,
                                                     const MultiPositionOptions& options) {
  if (counts.size() != means.size())
    return fail(ErrorCode::invalid_argument, "got " + std::to_string(means.size()) + " means but " +
                                                 std::to_string(counts.size()) + " counts");
  std::vector<Vec3> var(means.size());
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] == 0)
      return fail(ErrorCode::invalid_argument, "pose " + std::to_string(i) + ": count is 0");
    var[i] = Vec3::Constant(1.0 / static_cast<double>(counts[i]));
  }
  return fit(means, var, false, "per-sample noise", options, {});
}

Result<MultiPositionResult> calibrate_multi_position(const std::vector<BlockStats>& poses,
                                                     const MultiPositionOptions& options) {
  std::vector<Vec3> means(poses.size()), var(poses.size());
  bool known = true;
  std::size_t zero_pose = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const BlockStats& p = poses[i];
    if (p.count == 0)
      return fail(ErrorCode::invalid_argument, "pose " + std::to_string(i) + ": count is 0");
    if (!p.u_a.allFinite() || (p.u_a.array() < 0.0).any())
      return fail(ErrorCode::invalid_argument,
                  "pose " + std::to_string(i) + ": u_a is not finite and >= 0 " + fmt_vec(p.u_a));
    means[i] = p.mean;
    var[i] = p.u_a.cwiseProduct(p.u_a);
    if (known && (p.u_a.array() == 0.0).any()) {
      known = false;
      zero_pose = i;
    }
  }
  std::vector<std::string> warnings;
  if (!known) {
    for (std::size_t i = 0; i < poses.size(); ++i)
      var[i] = Vec3::Constant(1.0 / static_cast<double>(poses[i].count));
    warnings.push_back("pose " + std::to_string(zero_pose) +
                       " has zero spread on an axis (quantised or synthetic data): pose noise "
                       "taken as unknown, s^2 / n_i, with s from the residuals");
  }
  return fit(means, var, known, "per-sample noise", options, std::move(warnings));
}

Result<MultiPositionRecordingResult> calibrate_multi_position(const Recording& recording,
                                                              const MultiPositionOptions& options,
                                                              const StillOptions& still) {
  auto det = detect_still(recording, still);
  if (!det) return fail(det.error().code, "still detection: " + det.error().message);
  const auto& iv = det->intervals;
  if (iv.size() < kMultiPositionMinPoses)
    return fail(ErrorCode::degenerate,
                "found " + std::to_string(iv.size()) + " still intervals (" +
                    std::to_string(det->rejected.size()) + " more rejected), need at least " +
                    std::to_string(kMultiPositionMinPoses) + " in distinct orientations");
  std::vector<BlockStats> poses(iv.size());
  for (std::size_t i = 0; i < iv.size(); ++i) {
    BlockStats& p = poses[i];
    p.count = iv[i].end - iv[i].begin;
    p.mean = iv[i].accel_mean;
    p.std = iv[i].accel_std;
    p.u_a = p.std / std::sqrt(static_cast<double>(p.count));
    p.min = p.max = p.mean;  // not used by the fit
  }
  auto f = calibrate_multi_position(poses, options);
  if (!f) return f.error();
  MultiPositionRecordingResult out;
  out.detection = std::move(*det);
  out.fit = std::move(*f);
  return out;
}

Result<MultiPositionUncertainty> crb_multi_position(const TriadCalibration& truth,
                                                    const std::vector<Vec3>& raw_means,
                                                    const std::vector<double>& sigma_mean,
                                                    double gravity) {
  const std::string fn = "crb_multi_position: ";
  if (!finite_pos(gravity))
    return make_error(ErrorCode::invalid_argument,
                      fn + "gravity must be a positive number, got " + fmt_num(gravity));
  if (sigma_mean.size() != raw_means.size())
    return make_error(ErrorCode::invalid_argument,
                      fn + "got " + std::to_string(raw_means.size()) + " means but " +
                          std::to_string(sigma_mean.size()) + " sigmas");
  auto thr = multi_position_parameters(truth);
  if (!thr) return make_error(thr.error().code, fn + "truth: " + thr.error().message);
  const MultiPositionVector th = *thr;
  const Mat3 S = s_of(th);
  const Mat3 Sinv = S.inverse();
  const Vec3 b = th.head<3>();
  MultiPositionMatrix F = MultiPositionMatrix::Zero();
  Row9 row;
  for (std::size_t i = 0; i < raw_means.size(); ++i) {
    const std::string pose = "pose " + std::to_string(i) + ": ";
    if (!raw_means[i].allFinite())
      return make_error(ErrorCode::invalid_argument,
                        fn + pose + "mean is not finite " + fmt_vec(raw_means[i]));
    if (!finite_pos(sigma_mean[i]))
      return make_error(ErrorCode::invalid_argument,
                        fn + pose + "sigma must be > 0, got " + fmt_num(sigma_mean[i]));
    const Vec3 y = S * (raw_means[i] - b);
    if (!(y.norm() > 0.0))
      return make_error(ErrorCode::invalid_argument, fn + pose + "mean equals the bias");
    const Vec3 a = b + Sinv * (gravity * y.normalized());  // on the ellipsoid
    Vec3 n;
    residual(th, a, gravity, &row, &n);
    const double v = sigma_mean[i] * sigma_mean[i] * n.squaredNorm();
    F += row.transpose() * row / v;
  }
  MultiPositionMatrix C;
  double rc = 0.0;
  if (!scaled_inverse(F, &C, &rc))
    return make_error(ErrorCode::degenerate,
                      fn + "the " + std::to_string(raw_means.size()) +
                          " poses do not determine the 9 parameters (reciprocal condition " +
                          "number of the Fisher information " + fmt_num(rc, 3) + ")");
  return derive(C, th);
}

Result<MultiPositionUncertainty> crb_known_poses(const TriadCalibration& truth,
                                                 const std::vector<Vec3>& true_values,
                                                 const std::vector<double>& sigma_mean,
                                                 bool bias_known) {
  const std::string fn = "crb_known_poses: ";
  if (sigma_mean.size() != true_values.size())
    return make_error(ErrorCode::invalid_argument,
                      fn + "got " + std::to_string(true_values.size()) + " poses but " +
                          std::to_string(sigma_mean.size()) + " sigmas");
  if (!truth.S.allFinite() || !truth.b.allFinite() || detail::is_singular(truth.S))
    return make_error(ErrorCode::invalid_argument, fn + "truth: S is singular or not finite");
  const std::size_t need = bias_known ? 3 : 4;
  if (true_values.size() < need)
    return make_error(ErrorCode::degenerate, fn + "got " + std::to_string(true_values.size()) +
                                                 " poses, need at least " + std::to_string(need) +
                                                 (bias_known ? " (bias known)" : ""));
  // Per raw axis: F = sum_j x_j x_j^T / sigma_j^2 (the same for every axis).
  const int P = bias_known ? 3 : 4;
  Eigen::Matrix4d F = Eigen::Matrix4d::Zero();
  for (std::size_t j = 0; j < true_values.size(); ++j) {
    const std::string pose = "pose " + std::to_string(j) + ": ";
    if (!true_values[j].allFinite())
      return make_error(ErrorCode::invalid_argument,
                        fn + pose + "true value is not finite " + fmt_vec(true_values[j]));
    if (!finite_pos(sigma_mean[j]))
      return make_error(ErrorCode::invalid_argument,
                        fn + pose + "sigma must be > 0, got " + fmt_num(sigma_mean[j]));
    Eigen::Vector4d x;
    x << true_values[j], 1.0;
    F += x * x.transpose() / (sigma_mean[j] * sigma_mean[j]);
  }
  const Eigen::MatrixXd Fp = F.topLeftCorner(P, P);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Fp);
  const Eigen::VectorXd ev = es.eigenvalues();
  if (es.info() != Eigen::Success || !(ev(0) > 1e-12 * ev(P - 1)))
    return make_error(ErrorCode::degenerate,
                      fn + "the " + std::to_string(true_values.size()) +
                          " poses do not determine the forward model (they lie in one plane" +
                          (bias_known ? " through the origin" : "") + ")");
  const Eigen::MatrixXd Cp =
      es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();

  auto thr = multi_position_parameters(truth);
  if (!thr) return make_error(thr.error().code, fn + "truth: " + thr.error().message);
  const MultiPositionVector th = *thr;
  // d(k, t)/d(S_f) by central differences; theta's bias is b itself.
  const Mat3 Sf = truth.S.inverse();
  const double h = 1e-6 * Sf.cwiseAbs().maxCoeff();
  Eigen::Matrix<double, 6, 9> G;
  for (int e = 0; e < 9; ++e) {
    Mat3 Sp = Sf, Sm = Sf;
    Sp(e / 3, e % 3) += h;
    Sm(e / 3, e % 3) -= h;
    auto tp = multi_position_parameters(TriadCalibration{Sp.inverse(), truth.b});
    auto tm = multi_position_parameters(TriadCalibration{Sm.inverse(), truth.b});
    if (!tp || !tm)
      return make_error(ErrorCode::invalid_argument, fn + "truth: S is too close to singular");
    G.col(e) = (tp->tail<6>() - tm->tail<6>()) / (2.0 * h);
  }
  // Covariance of (S_f row-major, b): axis i's block Cp over (S_f(i, 0..2), b_i).
  Eigen::Matrix<double, 12, 12> C12 = Eigen::Matrix<double, 12, 12>::Zero();
  for (int i = 0; i < 3; ++i) {
    C12.block<3, 3>(3 * i, 3 * i) = Cp.topLeftCorner(3, 3);
    if (!bias_known) {
      C12.block<3, 1>(3 * i, 9 + i) = Cp.topRightCorner(3, 1);
      C12.block<1, 3>(9 + i, 3 * i) = Cp.bottomLeftCorner(1, 3);
      C12(9 + i, 9 + i) = Cp(3, 3);
    }
  }
  Eigen::Matrix<double, 9, 12> H = Eigen::Matrix<double, 9, 12>::Zero();
  H.block<3, 3>(0, 9).setIdentity();
  H.block<6, 9>(3, 0) = G;
  const MultiPositionMatrix C = H * C12 * H.transpose();
  return derive(0.5 * (C + C.transpose()), th);
}

Result<MultiPositionUncertainty> crb_multi_position(const TriadCalibration& truth,
                                                    const std::vector<Vec3>& raw_means,
                                                    double sample_sigma,
                                                    const std::vector<std::size_t>& counts,
                                                    double gravity) {
  if (counts.size() != raw_means.size())
    return make_error(ErrorCode::invalid_argument,
                      "crb_multi_position: got " + std::to_string(raw_means.size()) +
                          " means but " + std::to_string(counts.size()) + " counts");
  std::vector<double> sig(counts.size());
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] == 0)
      return make_error(ErrorCode::invalid_argument,
                        "crb_multi_position: pose " + std::to_string(i) + ": count is 0");
    sig[i] = sample_sigma / std::sqrt(static_cast<double>(counts[i]));
  }
  return crb_multi_position(truth, raw_means, sig, gravity);
}

}  // namespace imucal
