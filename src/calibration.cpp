#include "imucal/calibration.hpp"

#include <Eigen/LU>
#include <Eigen/QR>

#include "imucal/detail/numeric.hpp"

namespace imucal {

using detail::is_singular;

Result<TriadCalibration> TriadCalibration::inverse() const {
  if (!is_finite())
    return make_error(ErrorCode::invalid_argument, "calibration: S or b is not finite");
  if (is_singular(S))
    return make_error(ErrorCode::degenerate, "calibration: S is singular, no inverse exists");
  TriadCalibration inv;
  inv.S = S.inverse();
  inv.b = -(S * b);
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
  if (is_singular(cal.S))
    return make_error(ErrorCode::degenerate, "to_imu_tk: S is singular");
  Eigen::HouseholderQR<Mat3> qr(cal.S);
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
  f.k = U.diagonal();
  f.T = U * f.k.cwiseInverse().asDiagonal();
  f.T.diagonal().setOnes();  // exact unit diagonal
  f.b = cal.b;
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
  if (is_singular(cal.S))
    return make_error(ErrorCode::degenerate, "to_ferraris: S is singular");
  const Mat3 Sinv = cal.S.inverse();  // = K R
  FerrarisForm f;
  f.k = Sinv.rowwise().norm();
  f.R = f.k.cwiseInverse().asDiagonal() * Sinv;
  f.b = cal.b;
  return f;
}

Result<TriadCalibration> from_ferraris(const FerrarisForm& f) {
  if (!f.R.allFinite() || !f.k.allFinite() || !f.b.allFinite())
    return make_error(ErrorCode::invalid_argument, "from_ferraris: R, K or b is not finite");
  if (is_singular(f.R))
    return make_error(ErrorCode::degenerate, "from_ferraris: R is singular");
  if ((f.k.array() == 0.0).any())
    return make_error(ErrorCode::degenerate, "from_ferraris: K has a zero on its diagonal");
  TriadCalibration c;
  c.S = f.R.inverse() * f.k.cwiseInverse().asDiagonal();
  c.b = f.b;
  return c;
}

}  // namespace imucal
