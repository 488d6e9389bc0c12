#include "imucal/calibration.hpp"

#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <string>

#include "core/numeric.hpp"

namespace imucal {

using detail::is_singular;

namespace {

// m times 2^e, exactly (barring overflow and underflow).
Mat3 scaled(const Mat3& m, int e) {
  Mat3 out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = std::scalbn(m(i, j), e);
  return out;
}
Vec3 scaled(const Vec3& v, int e) {
  return Vec3(std::scalbn(v.x(), e), std::scalbn(v.y(), e), std::scalbn(v.z(), e));
}

// The power of two of the largest element of a finite, non-zero matrix: the
// functions below work on m * 2^-e, whose largest element is in [1, 2), so
// that no intermediate square or product overflows (entries of 1e200) or
// underflows (1e-200); as the scaling is exact, the results are the same
// bits as without it wherever no intermediate overflowed.
int exponent_of(const Mat3& m) { return std::ilogb(m.cwiseAbs().maxCoeff()); }

Error overflow(const std::string& what) {
  return make_error(ErrorCode::invalid_argument, what + " is too large for a double (overflow)");
}

}  // namespace

Result<TriadCalibration> TriadCalibration::inverse() const {
  if (!is_finite())
    return make_error(ErrorCode::invalid_argument, "calibration: S or b is not finite");
  if (is_singular(S))
    return make_error(ErrorCode::degenerate, "calibration: S is singular, no inverse exists");
  const int e = exponent_of(S);
  TriadCalibration inv;
  inv.S = scaled(Mat3(scaled(S, -e).inverse()), -e);
  inv.b = -(S * b);
  if (!inv.S.allFinite()) return overflow("calibration: an element of the inverse S^-1");
  if (!inv.b.allFinite()) return overflow("calibration: an element of the inverse's bias -S*b");
  return inv;
}

TriadCalibration TriadCalibration::compose(const TriadCalibration& first) const {
  // this(first(x)) = S (S1 (x - b1) - b) = S S1 (x - b1 - S1^-1 b).
  // Written without S1^-1: S S1 x - S (S1 b1 + b)  ->  bias b' solves S S1 b' = S(S1 b1 + b).
  // When S1 is singular the composition still exists as an affine map but not in
  // S*(x - b) form; fall back to the least-squares bias (exact when invertible).
  TriadCalibration out;
  out.S = S * first.S;
  const Vec3 offset = first.S * first.b + b;  // this(first(x)) = S*(first.S*x - offset)
  out.b = first.S.fullPivLu().solve(offset);
  return out;
}

bool TriadCalibration::is_finite() const { return S.allFinite() && b.allFinite(); }

Result<ImuTkForm> to_imu_tk(const TriadCalibration& cal, Mat3* frame_rotation) {
  if (!cal.is_finite())
    return make_error(ErrorCode::invalid_argument, "to_imu_tk: S or b is not finite");
  if (is_singular(cal.S)) return make_error(ErrorCode::degenerate, "to_imu_tk: S is singular");
  const int e = exponent_of(cal.S);
  Eigen::HouseholderQR<Mat3> qr(scaled(cal.S, -e));
  Mat3 Q = qr.householderQ();
  Mat3 U = qr.matrixQR().triangularView<Eigen::Upper>();
  // Make U's diagonal positive: S = (Q D)(D U) with D = diag(sign(U_ii)).
  for (int i = 0; i < 3; ++i) {
    if (U(i, i) < 0.0) {
      U.row(i) *= -1.0;
      Q.col(i) *= -1.0;
    }
  }
  ImuTkForm f;
  f.T = U * U.diagonal().cwiseInverse().asDiagonal();  // the same for U and U * 2^e
  f.T.diagonal().setOnes();                            // exact unit diagonal
  f.k = scaled(Vec3(U.diagonal()), e);
  f.b = cal.b;
  if (!f.k.allFinite()) return overflow("to_imu_tk: an element of K");
  if (!f.T.allFinite() || !Q.allFinite()) return overflow("to_imu_tk: an element of T");
  if (frame_rotation) *frame_rotation = Q;
  return f;
}

TriadCalibration from_imu_tk(const ImuTkForm& f) {
  TriadCalibration c;
  c.S = f.T * f.k.asDiagonal();
  c.b = f.b;
  return c;
}

Result<FerrarisForm> to_ferraris(const TriadCalibration& cal) {
  if (!cal.is_finite())
    return make_error(ErrorCode::invalid_argument, "to_ferraris: S or b is not finite");
  if (is_singular(cal.S)) return make_error(ErrorCode::degenerate, "to_ferraris: S is singular");
  const int e = exponent_of(cal.S);
  const Mat3 Sinv = scaled(cal.S, -e).inverse();  // = K R * 2^e
  const Vec3 k = Sinv.rowwise().norm();
  FerrarisForm f;
  f.R = k.cwiseInverse().asDiagonal() * Sinv;  // the same for K and K * 2^e
  f.k = scaled(k, -e);
  f.b = cal.b;
  if (!f.k.allFinite()) return overflow("to_ferraris: an element of K");
  if (!f.R.allFinite()) return overflow("to_ferraris: an element of R");
  return f;
}

Result<TriadCalibration> from_ferraris(const FerrarisForm& f) {
  if (!f.R.allFinite() || !f.k.allFinite() || !f.b.allFinite())
    return make_error(ErrorCode::invalid_argument, "from_ferraris: R, K or b is not finite");
  if (is_singular(f.R)) return make_error(ErrorCode::degenerate, "from_ferraris: R is singular");
  if ((f.k.array() == 0.0).any())
    return make_error(ErrorCode::degenerate, "from_ferraris: K has a zero on its diagonal");
  TriadCalibration c;
  c.S = f.R.inverse() * f.k.cwiseInverse().asDiagonal();
  c.b = f.b;
  if (!c.S.allFinite()) return overflow("from_ferraris: an element of S = R^-1 K^-1");
  return c;
}

const char* to_string(GyroUnit u) noexcept {
  switch (u) {
    case GyroUnit::rad_per_s: return "rad/s";
    case GyroUnit::deg_per_s: return "deg/s";
    case GyroUnit::counts: return "counts";
  }
  return "?";
}

}  // namespace imucal
