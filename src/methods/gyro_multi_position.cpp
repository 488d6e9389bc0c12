// Gyroscope multi-position calibration (see include/imucal/gyro_multi_position.hpp).
#include "imucal/gyro_multi_position.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <unsupported/Eigen/AutoDiff>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <unsupported/Eigen/NonLinearOptimization>
#include "methods/gyro_integration.hpp"
#include "methods/lm_status.hpp"

namespace imucal {

namespace {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using Mat32 = Eigen::Matrix<double, 3, 2>;
using Deriv = Eigen::Matrix<double, 12, 1>;
using AD = Eigen::AutoDiffScalar<Deriv>;

const std::string kFn = "gyro multi-position: ";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Error fail(ErrorCode code, const std::string& msg) { return make_error(code, kFn + msg); }

std::string num(double v, int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

const char* axis_name(int j) { return j == 0 ? "x" : (j == 1 ? "y" : "z"); }

// ---- quaternions (w, x, y, z), templated for automatic differentiation ----

template <typename T>
struct Quat {
  T w, x, y, z;
};

/// 0.5 * q (x) (0, w): the derivative of q under the body rate w.
template <typename T>
Quat<T> qdot(const Quat<T>& q, const Eigen::Matrix<T, 3, 1>& w) {
  return Quat<T>{T(-0.5) * (q.x * w(0) + q.y * w(1) + q.z * w(2)),
                 T(0.5) * (q.w * w(0) + q.y * w(2) - q.z * w(1)),
                 T(0.5) * (q.w * w(1) + q.z * w(0) - q.x * w(2)),
                 T(0.5) * (q.w * w(2) + q.x * w(1) - q.y * w(0))};
}

template <typename T>
Quat<T> axpy(const Quat<T>& q, double h, const Quat<T>& k) {
  return Quat<T>{q.w + h * k.w, q.x + h * k.x, q.y + h * k.y, q.z + h * k.z};
}

/// Rotation matrix of a unit quaternion (body frame at the end -> at the start).
template <typename T>
Eigen::Matrix<T, 3, 3> rotation_of(const Quat<T>& q) {
  Eigen::Matrix<T, 3, 3> R;
  const T ww = q.w * q.w, xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
  const T xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
  const T wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
  R(0, 0) = ww + xx - yy - zz;
  R(0, 1) = T(2) * (xy - wz);
  R(0, 2) = T(2) * (xz + wy);
  R(1, 0) = T(2) * (xy + wz);
  R(1, 1) = ww - xx + yy - zz;
  R(1, 2) = T(2) * (yz - wx);
  R(2, 0) = T(2) * (xz - wy);
  R(2, 1) = T(2) * (yz + wx);
  R(2, 2) = ww - xx - yy + zz;
  return R;
}

/// Integrates `dR/dt = R [w]x`, `w = S (raw - b)` (rad/s), over samples
/// [i0, i1] with RK4 (rate linear between samples); returns R.
template <typename T>
Eigen::Matrix<T, 3, 3> integrate(const Recording& rec, std::size_t i0, std::size_t i1,
                                 const Eigen::Matrix<T, 3, 3>& S, const Eigen::Matrix<T, 3, 1>& b) {
  using std::sqrt;
  Quat<T> q{T(1), T(0), T(0), T(0)};
  Eigen::Matrix<T, 3, 1> w0 = S * (rec.gyro[i0].template cast<T>() - b);
  for (std::size_t i = i0; i < i1; ++i) {
    const double h = rec.t_s[i + 1] - rec.t_s[i];
    const Eigen::Matrix<T, 3, 1> w1 = S * (rec.gyro[i + 1].template cast<T>() - b);
    const Eigen::Matrix<T, 3, 1> wm = T(0.5) * (w0 + w1);
    const Quat<T> k1 = qdot(q, w0);
    const Quat<T> k2 = qdot(axpy(q, 0.5 * h, k1), wm);
    const Quat<T> k3 = qdot(axpy(q, 0.5 * h, k2), wm);
    const Quat<T> k4 = qdot(axpy(q, h, k3), w1);
    const double h6 = h / 6.0;
    q.w = q.w + h6 * (k1.w + T(2) * k2.w + T(2) * k3.w + k4.w);
    q.x = q.x + h6 * (k1.x + T(2) * k2.x + T(2) * k3.x + k4.x);
    q.y = q.y + h6 * (k1.y + T(2) * k2.y + T(2) * k3.y + k4.y);
    q.z = q.z + h6 * (k1.z + T(2) * k2.z + T(2) * k3.z + k4.z);
    const T n = sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    q.w = q.w / n;
    q.x = q.x / n;
    q.y = q.y / n;
    q.z = q.z / n;
    w0 = w1;
  }
  return rotation_of(q);
}

/// One rotation to integrate by integrate_batch(): samples [i0, i1] of the
/// recording with the rate `S (raw - b)`.
struct Window {
  std::size_t i0 = 0, i1 = 0;
  Mat3 S = Mat3::Identity();
  Vec3 b = Vec3::Zero();
};

/// Number of windows integrate_batch() runs side by side: independent RK4
/// chains interleaved (and vectorised across) hide the latency of each step's
/// dependency chain (square root and divisions).
constexpr int kLanes = 8;

/// A pack of lanes for rk4_lanes(): SSE2 pairs where available (IEEE
/// operations lane by lane, so each lane's result equals the scalar one), one
/// double elsewhere.
#if defined(__SSE2__)
struct LaneVec {
  static constexpr int width = 2;
  __m128d v;
  static LaneVec load(const double* p) { return {_mm_loadu_pd(p)}; }
  static LaneVec all(double x) { return {_mm_set1_pd(x)}; }
  void store(double* p) const { _mm_storeu_pd(p, v); }
  friend LaneVec operator+(LaneVec a, LaneVec b) { return {_mm_add_pd(a.v, b.v)}; }
  friend LaneVec operator-(LaneVec a, LaneVec b) { return {_mm_sub_pd(a.v, b.v)}; }
  friend LaneVec operator*(LaneVec a, LaneVec b) { return {_mm_mul_pd(a.v, b.v)}; }
  friend LaneVec operator/(LaneVec a, LaneVec b) { return {_mm_div_pd(a.v, b.v)}; }
  friend LaneVec sqrt(LaneVec a) { return {_mm_sqrt_pd(a.v)}; }
  /// a where `on` is non-zero, else b.
  friend LaneVec select(LaneVec on, LaneVec a, LaneVec b) {
    const __m128d m = _mm_cmpneq_pd(on.v, _mm_setzero_pd());
    return {_mm_or_pd(_mm_and_pd(m, a.v), _mm_andnot_pd(m, b.v))};
  }
};
#else
struct LaneVec {
  static constexpr int width = 1;
  double v;
  static LaneVec load(const double* p) { return {*p}; }
  static LaneVec all(double x) { return {x}; }
  void store(double* p) const { *p = v; }
  friend LaneVec operator+(LaneVec a, LaneVec b) { return {a.v + b.v}; }
  friend LaneVec operator-(LaneVec a, LaneVec b) { return {a.v - b.v}; }
  friend LaneVec operator*(LaneVec a, LaneVec b) { return {a.v * b.v}; }
  friend LaneVec operator/(LaneVec a, LaneVec b) { return {a.v / b.v}; }
  friend LaneVec sqrt(LaneVec a) { return {std::sqrt(a.v)}; }
  friend LaneVec select(LaneVec on, LaneVec a, LaneVec b) { return on.v != 0.0 ? a : b; }
};
#endif

/// One RK4 step of lanes [l, l + V::width) with exactly the operations of
/// integrate<double>(), in its order: the quaternion from the rates w0 (at the
/// step's start) and w1 (at its end) over h; a lane with on = 0 keeps its
/// quaternion. nrm receives the norm each lane divided by.
template <typename V>
inline void rk4_lanes(int l, const double (*w0)[kLanes], const double (*w1)[kLanes],
                      const double* h, const double* on, double* qw, double* qx, double* qy,
                      double* qz, double* nrm) {
  const V half = V::all(0.5), mhalf = V::all(-0.5), two = V::all(2.0), six = V::all(6.0);
  const V a0 = V::load(w0[0] + l), a1 = V::load(w0[1] + l), a2 = V::load(w0[2] + l);
  const V c0 = V::load(w1[0] + l), c1 = V::load(w1[1] + l), c2 = V::load(w1[2] + l);
  const V m0 = half * (a0 + c0), m1 = half * (a1 + c1), m2 = half * (a2 + c2);
  const V hl = V::load(h + l);
  const V pw = V::load(qw + l), px = V::load(qx + l), py = V::load(qy + l), pz = V::load(qz + l);
  // qdot(u, w) = 1/2 u (0, w), written out as integrate<double>() does.
  struct Q {
    V w, x, y, z;
  };
  const auto qdot = [&](const Q& u, const V& w0_, const V& w1_, const V& w2_) {
    return Q{mhalf * (u.x * w0_ + u.y * w1_ + u.z * w2_),
             half * (u.w * w0_ + u.y * w2_ - u.z * w1_), half * (u.w * w1_ + u.z * w0_ - u.x * w2_),
             half * (u.w * w2_ + u.x * w1_ - u.y * w0_)};
  };
  const auto plus = [&](const V& s, const Q& k) {
    return Q{pw + s * k.w, px + s * k.x, py + s * k.y, pz + s * k.z};
  };
  const V hh = half * hl;
  const Q k1 = qdot(Q{pw, px, py, pz}, a0, a1, a2);  // at the step's start
  const Q k2 = qdot(plus(hh, k1), m0, m1, m2);       // at its middle, from k1
  const Q k3 = qdot(plus(hh, k2), m0, m1, m2);       // at its middle, from k2
  const Q k4 = qdot(plus(hl, k3), c0, c1, c2);       // at its end
  const V h6 = hl / six;
  const V nw = pw + h6 * (k1.w + two * k2.w + two * k3.w + k4.w);
  const V nx = px + h6 * (k1.x + two * k2.x + two * k3.x + k4.x);
  const V ny = py + h6 * (k1.y + two * k2.y + two * k3.y + k4.y);
  const V nz = pz + h6 * (k1.z + two * k2.z + two * k3.z + k4.z);
  const V n = sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
  const V act = V::load(on + l);
  select(act, nw / n, pw).store(qw + l);
  select(act, nx / n, px).store(qx + l);
  select(act, ny / n, py).store(qy + l);
  select(act, nz / n, pz).store(qz + l);
  n.store(nrm + l);
}

/// One RK4 step of all kLanes lanes (rk4_lanes()).
using StepLanes = void (*)(const double (*)[kLanes], const double (*)[kLanes], const double*,
                           const double*, double*, double*, double*, double*, double*);

void step_lanes_default(const double (*w0)[kLanes], const double (*w1)[kLanes], const double* h,
                        const double* on, double* qw, double* qx, double* qy, double* qz,
                        double* nrm) {
  for (int l = 0; l < kLanes; l += LaneVec::width)
    rk4_lanes<LaneVec>(l, w0, w1, h, on, qw, qx, qy, qz, nrm);
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define IMUCAL_GYRO_AVX 1
/// Four lanes in one AVX register: the same IEEE operations as LaneVec (no
/// fused multiply-add), so every lane's result is bit-identical to it.
struct LaneVec4 {
  static constexpr int width = 4;
  __m256d v;
  __attribute__((target("avx"))) static LaneVec4 load(const double* p) {
    return {_mm256_loadu_pd(p)};
  }
  __attribute__((target("avx"))) static LaneVec4 all(double x) { return {_mm256_set1_pd(x)}; }
  __attribute__((target("avx"))) void store(double* p) const { _mm256_storeu_pd(p, v); }
  __attribute__((target("avx"))) friend LaneVec4 operator+(LaneVec4 a, LaneVec4 b) {
    return {_mm256_add_pd(a.v, b.v)};
  }
  __attribute__((target("avx"))) friend LaneVec4 operator-(LaneVec4 a, LaneVec4 b) {
    return {_mm256_sub_pd(a.v, b.v)};
  }
  __attribute__((target("avx"))) friend LaneVec4 operator*(LaneVec4 a, LaneVec4 b) {
    return {_mm256_mul_pd(a.v, b.v)};
  }
  __attribute__((target("avx"))) friend LaneVec4 operator/(LaneVec4 a, LaneVec4 b) {
    return {_mm256_div_pd(a.v, b.v)};
  }
  __attribute__((target("avx"))) friend LaneVec4 sqrt(LaneVec4 a) { return {_mm256_sqrt_pd(a.v)}; }
  __attribute__((target("avx"))) friend LaneVec4 select(LaneVec4 on, LaneVec4 a, LaneVec4 b) {
    const __m256d m = _mm256_cmp_pd(on.v, _mm256_setzero_pd(), _CMP_NEQ_UQ);
    return {_mm256_blendv_pd(b.v, a.v, m)};
  }
};

__attribute__((target("avx"), flatten)) void step_lanes_avx(const double (*w0)[kLanes],
                                                            const double (*w1)[kLanes],
                                                            const double* h, const double* on,
                                                            double* qw, double* qx, double* qy,
                                                            double* qz, double* nrm) {
  for (int l = 0; l < kLanes; l += LaneVec4::width)
    rk4_lanes<LaneVec4>(l, w0, w1, h, on, qw, qx, qy, qz, nrm);
}
#endif

/// The step of this processor: AVX where it runs, else SSE2 (or scalar).
StepLanes step_lanes() {
#if defined(IMUCAL_GYRO_AVX)
  static const StepLanes best = __builtin_cpu_supports("avx") ? &step_lanes_avx
                                                              : &step_lanes_default;
  return best;
#else
  return &step_lanes_default;
#endif
}

/// integrate<double>() of several windows at once, each lane doing exactly
/// the operations of integrate<double>() in the same order (so the rotations
/// are bit-identical to it). `omega` is scratch space for the rates.
/// With `states`, it also receives every window's quaternion before the first
/// step and after each step, with the norm each step divided by (5 numbers
/// per entry, `steps + 1` entries per window, windows in order; see
/// state_offsets()).
void integrate_batch(const Recording& rec, const std::vector<Window>& win, std::vector<Mat3>& R,
                     std::vector<double>& omega, std::vector<double>* states = nullptr) {
  R.resize(win.size());
  // The rates of every window, in the order of the windows, 3 per sample.
  std::vector<std::size_t> off(win.size() + 1, 0);
  for (std::size_t k = 0; k < win.size(); ++k)
    off[k + 1] = off[k] + 3 * (win[k].i1 - win[k].i0 + 1);
  omega.resize(off.back());
  for (std::size_t k = 0; k < win.size(); ++k) {
    double* o = omega.data() + off[k];
    for (std::size_t i = win[k].i0; i <= win[k].i1; ++i, o += 3) {
      const Vec3 w = win[k].S * (rec.gyro[i].template cast<double>() - win[k].b);
      o[0] = w(0);
      o[1] = w(1);
      o[2] = w(2);
    }
  }
  std::vector<std::size_t> soff;
  if (states) {
    soff.assign(win.size() + 1, 0);
    for (std::size_t k = 0; k < win.size(); ++k)
      soff[k + 1] = soff[k] + 5 * (win[k].i1 - win[k].i0 + 1);
    states->resize(soff.back());
  }
  const double* t = rec.t_s.data();
  const StepLanes step = step_lanes();
  for (std::size_t first = 0; first < win.size(); first += kLanes) {
    const int lanes = static_cast<int>(std::min<std::size_t>(kLanes, win.size() - first));
    double qw[kLanes], qx[kLanes], qy[kLanes], qz[kLanes];
    double w0[3][kLanes], w1[3][kLanes], h[kLanes], nrm[kLanes];
    double on[kLanes];  // 1 while the lane's window has steps left
    const double* om[kLanes];
    const double* tl[kLanes];
    std::size_t steps[kLanes], most = 0;
    for (int l = 0; l < kLanes; ++l) {
      // Unused lanes repeat the first window (their results are dropped).
      const std::size_t k = first + static_cast<std::size_t>(l < lanes ? l : 0);
      steps[l] = win[k].i1 - win[k].i0;
      most = std::max(most, steps[l]);
      om[l] = omega.data() + off[k];
      tl[l] = t + win[k].i0;
      qw[l] = 1.0;
      qx[l] = qy[l] = qz[l] = 0.0;
      for (int j = 0; j < 3; ++j) w0[j][l] = om[l][j];
      if (states && l < lanes) {
        double* st = states->data() + soff[k];
        st[0] = 1.0;
        st[1] = st[2] = st[3] = 0.0;
        st[4] = 1.0;
      }
    }
    for (std::size_t s = 0; s < most; ++s) {
      for (int l = 0; l < kLanes; ++l) {
        const bool active = s < steps[l];
        on[l] = active ? 1.0 : 0.0;
        const std::size_t s1 = active ? s + 1 : steps[l];
        h[l] = active ? tl[l][s + 1] - tl[l][s] : 0.0;
        for (int j = 0; j < 3; ++j) w1[j][l] = om[l][3 * s1 + static_cast<std::size_t>(j)];
      }
      // Every lane computes (an inactive one with h = 0), then keeps its
      // quaternion when inactive.
      step(w0, w1, h, on, qw, qx, qy, qz, nrm);
      for (int j = 0; j < 3; ++j)
        for (int l = 0; l < kLanes; ++l) w0[j][l] = w1[j][l];
      if (states)
        for (int l = 0; l < lanes; ++l)
          if (on[l] != 0.0) {
            double* st = states->data() + soff[first + static_cast<std::size_t>(l)] + 5 * (s + 1);
            st[0] = qw[l];
            st[1] = qx[l];
            st[2] = qy[l];
            st[3] = qz[l];
            st[4] = nrm[l];
          }
    }
    for (int l = 0; l < lanes; ++l)
      R[first + static_cast<std::size_t>(l)] =
          rotation_of(Quat<double>{qw[l], qx[l], qy[l], qz[l]});
  }
}

/// `qdot(y, w)` of quaternions given as 4 packs (w, x, y, z), y the
/// adjoints of the two residuals in the lanes, w the same rate in both.
template <typename V>
inline void qdot_pack(const V* y, const V* w, V* out) {
  const V half = V::all(0.5), mhalf = V::all(-0.5);
  out[0] = mhalf * (y[1] * w[0] + y[2] * w[1] + y[3] * w[2]);
  out[1] = half * (y[0] * w[0] + y[2] * w[2] - y[3] * w[1]);
  out[2] = half * (y[0] * w[1] + y[3] * w[0] - y[1] * w[2]);
  out[3] = half * (y[0] * w[2] + y[1] * w[1] - y[2] * w[0]);
}

/// Adds the gradient of `l . qdot(y, w)` with respect to w to g (l the
/// adjoints in the lanes, y the same quaternion in both).
template <typename V>
inline void qdot_w_gradient(const V* y, const V* l, V* g) {
  const V half = V::all(0.5);
  g[0] = g[0] + half * (l[1] * y[0] - l[0] * y[1] + l[2] * y[3] - l[3] * y[2]);
  g[1] = g[1] + half * (l[2] * y[0] - l[0] * y[2] - l[1] * y[3] + l[3] * y[1]);
  g[2] = g[2] + half * (l[3] * y[0] - l[0] * y[3] + l[1] * y[2] - l[2] * y[1]);
}

/// `qdot(y, w)` of one quaternion (4 numbers w, x, y, z).
inline void qdot4(const double* y, const double* w, double* out) {
  out[0] = -0.5 * (y[1] * w[0] + y[2] * w[1] + y[3] * w[2]);
  out[1] = 0.5 * (y[0] * w[0] + y[2] * w[2] - y[3] * w[1]);
  out[2] = 0.5 * (y[0] * w[1] + y[3] * w[0] - y[1] * w[2]);
  out[3] = 0.5 * (y[0] * w[2] + y[1] * w[1] - y[2] * w[0]);
}

/// The reverse sweep of window_jacobian() for the adjoints in lanes
/// [m0, m0 + V::width) of lam (lam[j][m]: component j, residual m).
template <typename V>
void adjoint_sweep(const Recording& rec, const Window& win, const double* omega, const double* st,
                   int m0, double (*lam)[2], double (*G)[3][2], double (*gs)[2]) {
  const std::size_t steps = win.i1 - win.i0;
  const double* t = rec.t_s.data() + win.i0;
  V l4[4], Gv[3][3], gv[3];
  for (int j = 0; j < 4; ++j) l4[j] = V::load(&lam[j][m0]);
  for (int j = 0; j < 3; ++j) {
    gv[j] = V::all(0.0);
    for (int i = 0; i < 3; ++i) Gv[j][i] = V::all(0.0);
  }
  const V half = V::all(0.5);
  for (std::size_t s = steps; s-- > 0;) {
    const double* q = st + 5 * s;
    const double* w0 = omega + 3 * s;
    const double* w1 = omega + 3 * (s + 1);
    const double wm[3] = {0.5 * (w0[0] + w1[0]), 0.5 * (w0[1] + w1[1]), 0.5 * (w0[2] + w1[2])};
    const double h = t[s + 1] - t[s];
    // The stages of the step (forward, as integrate_batch()).
    double k[4], y2[4], y3[4], y4[4];
    qdot4(q, w0, k);
    for (int j = 0; j < 4; ++j) y2[j] = q[j] + 0.5 * h * k[j];
    qdot4(y2, wm, k);
    for (int j = 0; j < 4; ++j) y3[j] = q[j] + 0.5 * h * k[j];
    qdot4(y3, wm, k);
    for (int j = 0; j < 4; ++j) y4[j] = q[j] + h * k[j];
    V vq[4], vy2[4], vy3[4], vy4[4], v0[3], v1[3], vm[3];
    for (int j = 0; j < 4; ++j) {
      vq[j] = V::all(q[j]);
      vy2[j] = V::all(y2[j]);
      vy3[j] = V::all(y3[j]);
      vy4[j] = V::all(y4[j]);
    }
    for (int j = 0; j < 3; ++j) {
      v0[j] = V::all(w0[j]);
      v1[j] = V::all(w1[j]);
      vm[j] = V::all(wm[j]);
    }
    const V inv_n = V::all(1.0 / st[5 * (s + 1) + 4]);
    const V vh = V::all(h), vhh = V::all(0.5 * h), h6 = V::all(h / 6.0), h3 = V::all(h / 3.0);
    V lq[4], lk1[4], lk2[4], lk3[4], lk4[4], tmp[4];
    for (int j = 0; j < 4; ++j) {
      const V l = l4[j] * inv_n;
      lq[j] = l;
      lk1[j] = lk4[j] = h6 * l;
      lk2[j] = lk3[j] = h3 * l;
    }
    V g0[3], g1[3], gm[3];
    for (int j = 0; j < 3; ++j) g0[j] = g1[j] = gm[j] = V::all(0.0);
    // k4 = qdot(y4, w1), y4 = q + h k3 (qdot's matrix is skew: its transpose is -qdot).
    qdot_pack(lk4, v1, tmp);
    qdot_w_gradient(vy4, lk4, g1);
    for (int j = 0; j < 4; ++j) {
      lq[j] = lq[j] - tmp[j];
      lk3[j] = lk3[j] - vh * tmp[j];
    }
    // k3 = qdot(y3, wm), y3 = q + h/2 k2
    qdot_pack(lk3, vm, tmp);
    qdot_w_gradient(vy3, lk3, gm);
    for (int j = 0; j < 4; ++j) {
      lq[j] = lq[j] - tmp[j];
      lk2[j] = lk2[j] - vhh * tmp[j];
    }
    // k2 = qdot(y2, wm), y2 = q + h/2 k1
    qdot_pack(lk2, vm, tmp);
    qdot_w_gradient(vy2, lk2, gm);
    for (int j = 0; j < 4; ++j) {
      lq[j] = lq[j] - tmp[j];
      lk1[j] = lk1[j] - vhh * tmp[j];
    }
    // k1 = qdot(q, w0)
    qdot_pack(lk1, v0, tmp);
    qdot_w_gradient(vq, lk1, g0);
    for (int j = 0; j < 4; ++j) l4[j] = lq[j] - tmp[j];
    // The rates are S (raw - b) at both ends (wm their mean).
    const Vec3 u0 = rec.gyro[win.i0 + s] - win.b, u1 = rec.gyro[win.i0 + s + 1] - win.b;
    for (int j = 0; j < 3; ++j) {
      const V a = g0[j] + half * gm[j], b = g1[j] + half * gm[j];
      gv[j] = gv[j] + (a + b);
      for (int i = 0; i < 3; ++i) Gv[j][i] = Gv[j][i] + (a * V::all(u0(i)) + b * V::all(u1(i)));
    }
  }
  for (int j = 0; j < 3; ++j) {
    gv[j].store(&gs[j][m0]);
    for (int i = 0; i < 3; ++i) Gv[j][i].store(&G[j][i][m0]);
  }
}

/// Jacobian (2 x 12: the 9 elements of P row by row, then the bias) of the
/// residual `E1^T R^T a0` of one window integrated by integrate_batch() with
/// `S = c P`, `b = b0 + beta`, by the adjoint (reverse) of its RK4 steps. Each
/// step is linear in the quaternion, `q' = M(w_i, w_i+1) q / n_i`, and the
/// result is the exact derivative of the computed residual (the same as
/// automatic differentiation, to rounding), at the cost of about two
/// evaluations instead of twelve. `omega` and `st` are the window's rates and
/// states from integrate_batch().
Eigen::Matrix<double, 2, 12> window_jacobian(const Recording& rec, const Window& win,
                                             const double* omega, const double* st, double c,
                                             const Vec3& a0, const Mat32& E1) {
  const std::size_t steps = win.i1 - win.i0;
  // d r / d q at the end, through the final rotation_of() (a polynomial of q).
  using AD4 = Eigen::AutoDiffScalar<Eigen::Vector4d>;
  const double* qe = st + 5 * steps;
  const Quat<AD4> qa{AD4(qe[0], Eigen::Vector4d::Unit(0)), AD4(qe[1], Eigen::Vector4d::Unit(1)),
                     AD4(qe[2], Eigen::Vector4d::Unit(2)), AD4(qe[3], Eigen::Vector4d::Unit(3))};
  const Eigen::Matrix<AD4, 3, 3> Ra = rotation_of(qa);
  const Eigen::Matrix<AD4, 3, 1> v = Ra.transpose() * a0.cast<AD4>();
  // The steps divide by the norm they compute, so the end quaternion is unit:
  // its derivative is the un-normalised one projected off q.
  const Eigen::Vector4d qn(qe[0], qe[1], qe[2], qe[3]);
  double lam[4][2];  // adjoints of the end quaternion, one per residual
  for (int m = 0; m < 2; ++m) {
    const AD4 rm = E1.col(m).cast<AD4>().dot(v);
    const Eigen::Vector4d g = rm.derivatives() - qn * qn.dot(rm.derivatives());
    for (int j = 0; j < 4; ++j) lam[j][m] = g(j);
  }
  // Gradients with respect to the rates: sum_i g_i u_i^T and sum_i g_i.
  double G[3][3][2], gs[3][2];
  for (int m0 = 0; m0 < 2; m0 += LaneVec::width)
    adjoint_sweep<LaneVec>(rec, win, omega, st, m0, lam, G, gs);
  // w_i = c P u_i: d/dP_ji = c sum g_j u_i; d/dbeta = -S^T sum g.
  Eigen::Matrix<double, 2, 12> J;
  for (int m = 0; m < 2; ++m) {
    for (int i = 0; i < 9; ++i) J(m, i) = c * G[i / 3][i % 3][m];
    const Vec3 gb = -(win.S.transpose() * Vec3(gs[0][m], gs[1][m], gs[2][m]));
    for (int j = 0; j < 3; ++j) J(m, 9 + j) = gb(j);
  }
  return J;
}

/// Orthonormal basis of the plane perpendicular to the unit vector a (a
/// deterministic, locally smooth function of a).
Mat32 tangent_basis(const Vec3& a) {
  int j = 0;
  a.cwiseAbs().minCoeff(&j);
  const Vec3 helper = Vec3::Unit(j);
  const Vec3 e1 = a.cross(helper).normalized();
  const Vec3 e2 = a.cross(e1);
  Mat32 E;
  E.col(0) = e1;
  E.col(1) = e2;
  return E;
}

// ---- the problem ---------------------------------------------------------

/// Per-interval statistics computed from the recording.
struct IntervalStats {
  std::size_t n = 0;
  Vec3 accel_mean = Vec3::Zero();
  Vec3 accel_var = Vec3::Zero();  ///< per-sample variance
  Vec3 gyro_mean = Vec3::Zero();
  Vec3 gyro_var = Vec3::Zero();
};

IntervalStats interval_stats(const Recording& rec, std::size_t begin, std::size_t end) {
  IntervalStats s;
  s.n = end - begin;
  for (std::size_t i = begin; i < end; ++i) {
    s.accel_mean += rec.accel[i];
    s.gyro_mean += rec.gyro[i];
  }
  const double n = static_cast<double>(s.n);
  s.accel_mean /= n;
  s.gyro_mean /= n;
  if (s.n > 1) {
    for (std::size_t i = begin; i < end; ++i) {
      s.accel_var += (rec.accel[i] - s.accel_mean).cwiseAbs2();
      s.gyro_var += (rec.gyro[i] - s.gyro_mean).cwiseAbs2();
    }
    s.accel_var /= (n - 1.0);
    s.gyro_var /= (n - 1.0);
  }
  return s;
}

/// One transition as the fit sees it.
struct Tr {
  std::size_t report = 0;  ///< index into the reported transitions
  std::size_t from = 0;    ///< interval it starts from
  std::size_t i0 = 0, i1 = 0;
  Vec3 a0 = Vec3::Zero(), a1 = Vec3::Zero();          ///< measured unit gravity directions
  Mat32 E1 = Mat32::Zero();                           ///< tangent basis at a1
  Mat3 cov_a0 = Mat3::Zero(), cov_a1 = Mat3::Zero();  ///< direction covariances
  double w2 = 0.0;  ///< sum of the squared RK4 trapezoid weights, s^2
};

/// Direction covariance of normalize(S (m - b)) for a mean with covariance diag(var_m).
Mat3 direction_cov(const Mat3& S, const Vec3& m, const Vec3& b, const Vec3& var_m) {
  const Vec3 v = S * (m - b);
  const double n = v.norm();
  const Vec3 a = v / n;
  const Mat3 J = (Mat3::Identity() - a * a.transpose()) * S / n;
  return J * var_m.asDiagonal() * J.transpose();
}

/// The fit's parametrisation: S_rad = c P, b = b0 + beta.
struct Problem {
  const Recording* rec = nullptr;
  std::vector<Tr> tr;
  double c = 1.0;
  Vec3 b0 = Vec3::Zero();
  bool refine_bias = false;
  bool has_prior = false;
  Vec3 prior_sigma = Vec3::Ones();  ///< raw units
  /// Lower Cholesky factor of the residual covariance (2K x 2K).
  MatX L;
  /// Scratch space of residuals() (kept between calls: no allocation per evaluation).
  mutable std::vector<Window> windows_;
  mutable std::vector<Mat3> rotations_;
  mutable std::vector<double> omega_;
  mutable std::vector<double> states_;
  /// Jacobian by automatic differentiation of the integration (the
  /// reference the adjoint Jacobian is checked against) instead of the
  /// adjoint; no cache.
  bool ad_jacobian = false;
  /// One evaluation of residuals(), with what it depends on.
  struct Evaluation {
    VecX x;
    double c = 0.0;
    Vec3 b0 = Vec3::Zero();
    bool refine_bias = false;
    VecX r;
    std::vector<Mat3> R;
    bool has_jacobian = false;
    MatX J;
    bool matches(const VecX& x2, double c2, const Vec3& b2, bool refine2) const {
      // Exact (bitwise) equality: the cached values are those of this point.
      return x.size() == x2.size() && refine_bias == refine2 &&
             std::memcmp(&c, &c2, sizeof c) == 0 &&
             std::memcmp(b0.data(), b2.data(), 3 * sizeof(double)) == 0 &&
             std::memcmp(x.data(), x2.data(),
                         static_cast<std::size_t>(x.size()) * sizeof(double)) == 0;
    }
  };
  mutable std::array<Evaluation, 4> cache_;
  mutable std::size_t next_cache_ = 0;

  int inputs() const { return refine_bias ? 12 : 9; }
  int values() const {
    return static_cast<int>(2 * tr.size()) + (refine_bias && has_prior ? 3 : 0);
  }

  /// Unwhitened transition residuals (2K), and optionally their Jacobian
  /// (2K x inputs) and the rotations R_k.
  void residuals(const VecX& x, VecX& r, MatX* J, std::vector<Mat3>* R) const {
    if (!ad_jacobian) {
      // The solver and the reweighting ask again for points they had
      // (the accepted step, the start of the next run): answered from the
      // cache of the last evaluations, bit for bit what they were.
      for (const Evaluation& e : cache_)
        if (e.matches(x, c, b0, refine_bias) && (!J || e.has_jacobian)) {
          r = e.r;
          if (J) *J = e.J;
          if (R) *R = e.R;
          return;
        }
      evaluate(x, r, J, R);
      Evaluation& e = cache_[next_cache_];
      next_cache_ = (next_cache_ + 1) % cache_.size();
      e.x = x;
      e.c = c;
      e.b0 = b0;
      e.refine_bias = refine_bias;
      e.r = r;
      e.R = rotations_;
      e.has_jacobian = J != nullptr;
      if (J) e.J = *J;
      return;
    }
    evaluate(x, r, J, R);
  }

  /// residuals() without the cache.
  void evaluate(const VecX& x, VecX& r, MatX* J, std::vector<Mat3>* R) const {
    const std::size_t K = tr.size();
    r.resize(static_cast<Eigen::Index>(2 * K));
    if (J) J->resize(static_cast<Eigen::Index>(2 * K), inputs());
    if (R) R->resize(K);
    if (J && !ad_jacobian) {
      Mat3 P;
      P << x(0), x(1), x(2), x(3), x(4), x(5), x(6), x(7), x(8);
      const Mat3 S = c * P;
      const Vec3 b = refine_bias ? Vec3(b0 + x.segment<3>(9)) : b0;
      windows_.resize(K);
      for (std::size_t k = 0; k < K; ++k) windows_[k] = Window{tr[k].i0, tr[k].i1, S, b};
      integrate_batch(*rec, windows_, rotations_, omega_, &states_);
      std::size_t oo = 0, so = 0;
      for (std::size_t k = 0; k < K; ++k) {
        const Mat3& Rk = rotations_[k];
        const auto row = static_cast<Eigen::Index>(2 * k);
        r.segment<2>(row) = tr[k].E1.transpose() * (Rk.transpose() * tr[k].a0);
        if (R) (*R)[k] = Rk;
        const Eigen::Matrix<double, 2, 12> Jk = window_jacobian(
            *rec, windows_[k], omega_.data() + oo, states_.data() + so, c, tr[k].a0, tr[k].E1);
        J->middleRows<2>(row) = Jk.leftCols(inputs());
        const std::size_t n = tr[k].i1 - tr[k].i0 + 1;
        oo += 3 * n;
        so += 5 * n;
      }
      return;
    }
    if (!J) {
      Mat3 P;
      P << x(0), x(1), x(2), x(3), x(4), x(5), x(6), x(7), x(8);
      const Mat3 S = c * P;
      const Vec3 b = refine_bias ? Vec3(b0 + x.segment<3>(9)) : b0;
      windows_.resize(K);
      for (std::size_t k = 0; k < K; ++k) windows_[k] = Window{tr[k].i0, tr[k].i1, S, b};
      integrate_batch(*rec, windows_, rotations_, omega_);
      for (std::size_t k = 0; k < K; ++k) {
        const Mat3& Rk = rotations_[k];
        r.segment<2>(static_cast<Eigen::Index>(2 * k)) =
            tr[k].E1.transpose() * (Rk.transpose() * tr[k].a0);
        if (R) (*R)[k] = Rk;
      }
      return;
    }
    Eigen::Matrix<AD, 3, 3> S;
    Eigen::Matrix<AD, 3, 1> b;
    for (int i = 0; i < 9; ++i) {
      AD v(x(i), Deriv::Unit(i));
      S(i / 3, i % 3) = v * c;
    }
    for (int j = 0; j < 3; ++j) {
      if (refine_bias)
        b(j) = AD(b0(j) + x(9 + j), Deriv::Unit(9 + j));
      else
        b(j) = AD(b0(j), Deriv::Zero());
    }
    for (std::size_t k = 0; k < K; ++k) {
      const Eigen::Matrix<AD, 3, 3> Rk = integrate<AD>(*rec, tr[k].i0, tr[k].i1, S, b);
      const Eigen::Matrix<AD, 3, 1> v = Rk.transpose() * tr[k].a0.cast<AD>();
      for (int m = 0; m < 2; ++m) {
        const AD rm = tr[k].E1.col(m).cast<AD>().dot(v);
        const auto row = static_cast<Eigen::Index>(2 * k + static_cast<std::size_t>(m));
        r(row) = rm.value();
        J->row(row) = rm.derivatives().head(inputs()).transpose();
      }
      if (R) {
        Mat3 Rd;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) Rd(i, j) = Rk(i, j).value();
        (*R)[k] = Rd;
      }
    }
  }

  /// Whitened residuals with the prior rows.
  void whitened(const VecX& x, VecX& f, MatX* J) const {
    VecX r;
    MatX Jr;
    residuals(x, r, J ? &Jr : nullptr, nullptr);
    const auto n2 = r.size();
    f.resize(values());
    f.head(n2) = L.triangularView<Eigen::Lower>().solve(r);
    if (J) {
      J->setZero(values(), inputs());
      J->topRows(n2) = L.triangularView<Eigen::Lower>().solve(Jr);
    }
    if (refine_bias && has_prior) {
      for (int j = 0; j < 3; ++j) {
        f(n2 + j) = x(9 + j) / prior_sigma(j);
        if (J) (*J)(n2 + j, 9 + j) = 1.0 / prior_sigma(j);
      }
    }
  }
};

/// Residual covariance (2K x 2K) of cmake/docs/derivations.md (gyroscope) at the rotations R.
MatX residual_covariance(const std::vector<Tr>& tr, const std::vector<Mat3>& R, double sigma_w2,
                         bool noise_known) {
  const std::size_t K = tr.size();
  MatX C = MatX::Zero(static_cast<Eigen::Index>(2 * K), static_cast<Eigen::Index>(2 * K));
  for (std::size_t k = 0; k < K; ++k) {
    const auto i = static_cast<Eigen::Index>(2 * k);
    const Mat32& E = tr[k].E1;
    if (!noise_known) {
      C.block<2, 2>(i, i) = tr[k].w2 * Eigen::Matrix2d::Identity();
      continue;
    }
    C.block<2, 2>(i, i) = E.transpose() * R[k].transpose() * tr[k].cov_a0 * R[k] * E +
                          E.transpose() * tr[k].cov_a1 * E +
                          sigma_w2 * tr[k].w2 * Eigen::Matrix2d::Identity();
    if (k + 1 < K && tr[k + 1].from == tr[k].from + 1) {
      const Eigen::Matrix2d X = -E.transpose() * tr[k].cov_a1 * R[k + 1] * tr[k + 1].E1;
      C.block<2, 2>(i, i + 2) = X;
      C.block<2, 2>(i + 2, i) = X.transpose();
    }
  }
  return C;
}

/// Cholesky factor with a tiny diagonal guard.
MatX cholesky_lower(const MatX& C) {
  Eigen::LLT<MatX> llt(C);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  MatX D = C;
  const double eps = 1e-12 * C.diagonal().maxCoeff();
  D.diagonal().array() += eps;
  Eigen::LLT<MatX> llt2(D);
  return llt2.matrixL();
}

/// Eigen's LM functor around a Problem.
struct Functor {
  const Problem* p = nullptr;
  int values() const { return p->values(); }
  int inputs() const { return p->inputs(); }
  int operator()(const VecX& x, VecX& f) const {
    p->whitened(x, f, nullptr);
    return f.allFinite() ? 0 : -1;
  }
  int df(const VecX& x, MatX& J) const {
    VecX f;
    p->whitened(x, f, &J);
    return J.allFinite() ? 0 : -1;
  }
};

using LmOutcome = detail::LmRun;

LmOutcome run_lm(const Problem& p, const GyroMultiPositionOptions& opt, VecX& x) {
  Functor fn;
  fn.p = &p;
  return detail::run_levenberg_marquardt(fn, opt.max_function_evaluations, opt.tolerance, x);
}

/// Inverse of a symmetric positive semi-definite matrix after scaling to unit
/// diagonal; eigenvalues below 1e-14 of the largest are clamped there (a huge
/// variance for an undetermined direction). Sets *clamped when that happened.
MatX guarded_inverse(const MatX& A, bool* clamped) {
  const auto n = A.rows();
  VecX d(n);
  for (Eigen::Index i = 0; i < n; ++i) d(i) = A(i, i) > 0.0 ? 1.0 / std::sqrt(A(i, i)) : 1.0;
  const MatX B = d.asDiagonal() * A * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<MatX> es(B);
  VecX ev = es.eigenvalues();
  const double floor = 1e-14 * std::max(ev.maxCoeff(), 1e-300);
  *clamped = false;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(ev(i) > floor)) {
      ev(i) = floor;
      *clamped = true;
    }
  const MatX Binv =
      es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  return d.asDiagonal() * Binv * d.asDiagonal();
}

/// Scale (length of row j of S^-1) relative to a reference, and the tangent
/// components of the axis direction (row j of S^-1, normalised) in the
/// reference's tangent bases: 9 figures.
Eigen::Matrix<double, 9, 1> axis_figures(const Mat3& S, const Mat3& Sinv_ref) {
  const Mat3 Si = S.inverse();
  Eigen::Matrix<double, 9, 1> f;
  for (int j = 0; j < 3; ++j) {
    const Vec3 ref = Sinv_ref.row(j).transpose();
    const Vec3 row = Si.row(j).transpose();
    f(j) = row.norm() / ref.norm() - 1.0;
    const Mat32 E = tangent_basis(ref.normalized());
    const Eigen::Vector2d t = E.transpose() * row.normalized();
    f(3 + 2 * j) = t(0);
    f(4 + 2 * j) = t(1);
  }
  return f;
}

GyroMultiPositionUncertainty derive(const GyroParameterMatrix& C, const Mat3& S) {
  GyroMultiPositionUncertainty u;
  u.covariance = C;
  for (int i = 0; i < 9; ++i) u.S_sigma(i / 3, i % 3) = std::sqrt(std::max(0.0, C(i, i)));
  for (int j = 0; j < 3; ++j) u.bias_sigma(j) = std::sqrt(std::max(0.0, C(9 + j, 9 + j)));
  const Mat3 Cbb = C.block<3, 3>(9, 9);
  const Mat3 Cb = S * Cbb * S.transpose();
  for (int j = 0; j < 3; ++j) u.bias_sigma_calibrated(j) = std::sqrt(std::max(0.0, Cb(j, j)));
  // Derived figures by central differences over the 9 elements of S.
  const Mat3 Sinv = S.inverse();
  Eigen::Matrix<double, 9, 9> G;
  const double h = 1e-6 * S.cwiseAbs().maxCoeff();
  for (int i = 0; i < 9; ++i) {
    Mat3 Sp = S, Sm = S;
    Sp(i / 3, i % 3) += h;
    Sm(i / 3, i % 3) -= h;
    G.col(i) = (axis_figures(Sp, Sinv) - axis_figures(Sm, Sinv)) / (2.0 * h);
  }
  const Eigen::Matrix<double, 9, 9> Cf = G * C.topLeftCorner<9, 9>() * G.transpose();
  for (int j = 0; j < 3; ++j) {
    u.scale_sigma_ppm(j) = std::sqrt(std::max(0.0, Cf(j, j))) * 1e6;
    u.axis_sigma_deg(j) =
        std::sqrt(std::max(0.0, Cf(3 + 2 * j, 3 + 2 * j) + Cf(4 + 2 * j, 4 + 2 * j))) * kDegPerRad;
  }
  return u;
}

/// Accelerometer S = T K and b from the multi-position parameters.
void accel_of_theta(const MultiPositionVector& th, Mat3* S, Vec3* b) {
  Mat3 T = Mat3::Identity();
  T(0, 1) = th(6);
  T(0, 2) = th(7);
  T(1, 2) = th(8);
  *S = T * Vec3(th(3), th(4), th(5)).asDiagonal();
  *b = th.head<3>();
}

/// Central-difference step of accelerometer parameter i: 1e-6 of its value
/// plus its typical size (bias: one calibrated unit in raw units; scale: the
/// mean scale; misalignment terms: 1).
double accel_step(const MultiPositionVector& th, int i) {
  const double kmean = (std::abs(th(3)) + std::abs(th(4)) + std::abs(th(5))) / 3.0;
  const double typical = i < 3 ? 1.0 / kmean : (i < 6 ? kmean : 1.0);
  return 1e-6 * (std::abs(th(i)) + typical);
}

bool upper_triangular(const Mat3& S) {
  const double tol = 1e-12 * S.cwiseAbs().maxCoeff();
  return std::abs(S(1, 0)) <= tol && std::abs(S(2, 0)) <= tol && std::abs(S(2, 1)) <= tol;
}

/// Checks the samples of rotation windows: finite, increasing timestamps,
/// finite gyro. Returns an error naming the sample, or success; sets *gap to
/// the first sample after a gap (or SIZE_MAX).
Status check_window(const Recording& rec, std::size_t k, std::size_t i0, std::size_t i1,
                    double max_step, std::size_t* gap) {
  *gap = static_cast<std::size_t>(-1);
  const std::string where = " inside rotation " + std::to_string(k) + " (samples " +
                            std::to_string(i0) + "–" + std::to_string(i1) + ")";
  for (std::size_t i = i0; i <= i1; ++i) {
    if (!std::isfinite(rec.t_s[i]))
      return fail(ErrorCode::invalid_argument,
                  "timestamp missing (not a finite number) at sample " + std::to_string(i) + where);
    for (int j = 0; j < 3; ++j)
      if (!std::isfinite(rec.gyro[i](j)))
        return fail(ErrorCode::invalid_argument, std::string("g") + axis_name(j) +
                                                     " is not a finite number at sample " +
                                                     std::to_string(i) + where);
    if (i > i0) {
      const double dt = rec.t_s[i] - rec.t_s[i - 1];
      if (!(dt > 0.0))
        return fail(ErrorCode::invalid_argument, "timestamps do not increase at sample " +
                                                     std::to_string(i) +
                                                     " (t = " + num(rec.t_s[i], 10) + " s after " +
                                                     num(rec.t_s[i - 1], 10) + " s)" + where);
      if (dt > max_step && *gap == static_cast<std::size_t>(-1)) *gap = i;
    }
  }
  return Status();
}

/// First sample of a run of at least kClipRun samples inside [i0, i1] where a
/// gyro axis sits at the recording's extreme value of that axis (a clipped,
/// saturated reading); SIZE_MAX when none. *axis receives the axis.
constexpr std::size_t kClipRun = 3;
std::size_t find_clipping(const Recording& rec, std::size_t i0, std::size_t i1, const Vec3& lo,
                          const Vec3& hi, int* axis) {
  for (int j = 0; j < 3; ++j) {
    std::size_t run = 0;
    for (std::size_t i = i0; i <= i1; ++i) {
      const double v = rec.gyro[i](j);
      run = (v == hi(j) || v == lo(j)) ? run + 1 : 0;
      if (run >= kClipRun) {
        *axis = j;
        return i + 1 - run;
      }
    }
  }
  return static_cast<std::size_t>(-1);
}

/// Sum of the squared trapezoid weights of the samples [i0, i1], s^2.
double trapezoid_w2(const Recording& rec, std::size_t i0, std::size_t i1) {
  double s = 0.0;
  for (std::size_t i = i0; i <= i1; ++i) {
    const double left = i > i0 ? rec.t_s[i] - rec.t_s[i - 1] : 0.0;
    const double right = i < i1 ? rec.t_s[i + 1] - rec.t_s[i] : 0.0;
    const double w = 0.5 * (left + right);
    s += w * w;
  }
  return s;
}

double median_step(const Recording& rec) {
  std::vector<double> d;
  d.reserve(rec.size());
  for (std::size_t i = 1; i < rec.size(); ++i) {
    const double x = rec.t_s[i] - rec.t_s[i - 1];
    if (std::isfinite(x) && x > 0.0) d.push_back(x);
  }
  if (d.empty()) return kNaN;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// Rotation vector of a rotation matrix.
Vec3 rotation_vector(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

}  // namespace

namespace detail {

GyroIntegrationCheck gyro_integration_check(
    const Recording& rec, const std::vector<std::pair<std::size_t, std::size_t>>& windows,
    const Mat3& S, const Vec3& b, const Vec3& a0, const Vec3& a1, bool refine_bias) {
  GyroIntegrationCheck out;
  Problem p;
  p.rec = &rec;
  p.c = 1.0;
  p.b0 = b;
  p.refine_bias = refine_bias;
  std::vector<Window> win;
  for (const auto& w : windows) {
    Tr t;
    t.i0 = w.first;
    t.i1 = w.second;
    t.a0 = a0;
    t.a1 = a1;
    t.E1 = tangent_basis(a1);
    p.tr.push_back(t);
    win.push_back(Window{w.first, w.second, S, b});
    out.scalar.push_back(integrate<double>(rec, w.first, w.second, S, b));
  }
  std::vector<double> omega;
  integrate_batch(rec, win, out.batch, omega);
  VecX x = VecX::Zero(p.inputs());
  for (int i = 0; i < 9; ++i) x(i) = S(i / 3, i % 3);
  p.residuals(x, out.r_adjoint, &out.adjoint, nullptr);
  p.ad_jacobian = true;
  p.residuals(x, out.r_automatic, &out.automatic, nullptr);
  return out;
}

}  // namespace detail

GyroAxisErrors gyro_axis_errors(const Mat3& estimate, const Mat3& truth) {
  GyroAxisErrors e;
  const Eigen::FullPivLU<Mat3> le(estimate), lt(truth);
  if (!estimate.allFinite() || !truth.allFinite() || !le.isInvertible() || !lt.isInvertible()) {
    e.scale.setConstant(kNaN);
    e.axis_rad.setConstant(kNaN);
    return e;
  }
  const Mat3 Ei = estimate.inverse(), Ti = truth.inverse();
  for (int j = 0; j < 3; ++j) {
    const Vec3 re = Ei.row(j).transpose(), rt = Ti.row(j).transpose();
    e.scale(j) = re.norm() / rt.norm() - 1.0;
    e.axis_rad(j) = angle_between(re, rt);
  }
  return e;
}

namespace {

// clip_rec: the raw recording in which saturated gyro samples are looked for
// (rec itself, or the recording rec was corrected from).
Result<GyroMultiPositionResult> calibrate_gyro_core(const Recording& rec,
                                                    const TriadCalibration& accel,
                                                    const std::vector<StillInterval>& still,
                                                    const GyroMultiPositionOptions& opt,
                                                    const Recording& clip_rec);

}  // namespace

Result<GyroMultiPositionResult> calibrate_gyro_multi_position(
    const Recording& rec, const TriadCalibration& accel, const std::vector<StillInterval>& still,
    const GyroMultiPositionOptions& opt) {
  if (!opt.estimate_g_sensitivity || !rec.has_gyro() || !rec.has_accel() ||
      rec.gyro.size() != rec.size() || rec.accel.size() != rec.size() || !accel.is_finite())
    return calibrate_gyro_core(rec, accel, still, opt, rec);
  // The still means: gyro_k = b + K_ga a_k, a_k = accel.S (raw accel mean - b_a).
  std::vector<Vec3> a_mean, g_mean;
  std::vector<double> weight;
  for (const StillInterval& iv : still) {
    if (!(iv.begin < iv.end && iv.end <= rec.size()))
      return calibrate_gyro_core(rec, accel, still, opt, rec);
    Vec3 sa = Vec3::Zero(), sg = Vec3::Zero();
    for (std::size_t i = iv.begin; i < iv.end; ++i) {
      sa += rec.accel[i];
      sg += rec.gyro[i];
    }
    const double n = static_cast<double>(iv.end - iv.begin);
    a_mean.push_back(accel.apply(sa / n));
    g_mean.push_back(sg / n);
    weight.push_back(n);
  }
  const std::size_t m = a_mean.size();
  std::string why_not;
  Mat3 K = Mat3::Zero(), K_sigma = Mat3::Zero();
  if (m < 6) {
    why_not = "only " + std::to_string(m) + " still intervals (needs 6)";
  } else {
    Eigen::MatrixXd X(static_cast<Eigen::Index>(m), 4);
    Eigen::MatrixXd Y(static_cast<Eigen::Index>(m), 3);
    for (std::size_t k = 0; k < m; ++k) {
      const auto r = static_cast<Eigen::Index>(k);
      const double w = std::sqrt(weight[k]);
      X(r, 0) = w;
      X.block<1, 3>(r, 1) = w * a_mean[k].transpose();
      Y.row(r) = w * g_mean[k].transpose();
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
    qr.setThreshold(1e-9);
    if (qr.rank() < 4) {
      why_not = "the still poses' gravity directions do not span three dimensions";
    } else {
      const Eigen::MatrixXd coef = qr.solve(Y);  // 4 x 3: row 0 the bias, rows 1..3 K^T
      K = coef.bottomRows(3).transpose();
      const Eigen::MatrixXd resid = Y - X * coef;
      const Eigen::MatrixXd XtX_inv = (X.transpose() * X).inverse();
      const double dof = static_cast<double>(m) - 4.0;
      for (int i = 0; i < 3; ++i) {
        const double s2 = dof > 0.0 ? resid.col(i).squaredNorm() / dof : 0.0;
        for (int j = 0; j < 3; ++j) K_sigma(i, j) = std::sqrt(s2 * XtX_inv(j + 1, j + 1));
      }
    }
  }
  if (!why_not.empty()) {
    auto r = calibrate_gyro_core(rec, accel, still, opt, rec);
    if (r) r->warnings.push_back("the gyro's g-sensitivity was not estimated: " + why_not);
    return r;
  }
  Recording corrected = rec;
  for (std::size_t i = 0; i < corrected.size(); ++i)
    corrected.gyro[i] -= K * accel.apply(rec.accel[i]);
  auto r = calibrate_gyro_core(corrected, accel, still, opt, rec);
  if (!r) return r;
  r->g_sensitivity = K;
  r->g_sensitivity_sigma = K_sigma;
  return r;
}

namespace {

Result<GyroMultiPositionResult> calibrate_gyro_core(const Recording& rec,
                                                    const TriadCalibration& accel,
                                                    const std::vector<StillInterval>& still,
                                                    const GyroMultiPositionOptions& opt,
                                                    const Recording& clip_rec) {
  // ---- arguments ----------------------------------------------------------
  if (!rec.has_gyro())
    return fail(ErrorCode::invalid_argument,
                "the recording has no gyroscope channel (gx, gy, gz columns)");
  if (!rec.has_accel())
    return fail(ErrorCode::invalid_argument,
                "the recording has no accelerometer channel (ax, ay, az columns)");
  if (rec.gyro.size() != rec.size() || rec.accel.size() != rec.size())
    return fail(ErrorCode::invalid_argument, "the recording's channels differ in length");
  if (!(std::isfinite(opt.output_per_rad_s) && opt.output_per_rad_s > 0.0))
    return fail(ErrorCode::invalid_argument,
                "output_per_rad_s = " + num(opt.output_per_rad_s) +
                    " must be finite and > 0 (1 = rad/s, 57.2958 = deg/s)");
  if (!(std::isfinite(opt.max_gap_factor) && opt.max_gap_factor > 1.0))
    return fail(ErrorCode::invalid_argument,
                "max_gap_factor = " + num(opt.max_gap_factor) + " must be finite and > 1");
  if (!(std::isfinite(opt.min_rotation_deg) && opt.min_rotation_deg >= 0.0))
    return fail(ErrorCode::invalid_argument,
                "min_rotation_deg = " + num(opt.min_rotation_deg) + " must be finite and >= 0");
  if (opt.max_function_evaluations <= 0 || !(opt.tolerance > 0.0 && opt.tolerance < 1.0))
    return fail(ErrorCode::invalid_argument,
                "max_function_evaluations must be > 0 and tolerance in (0, 1)");
  if (!accel.is_finite() || !Eigen::FullPivLU<Mat3>(accel.S).isInvertible())
    return fail(ErrorCode::invalid_argument,
                "the accelerometer calibration is singular or not finite");
  if (opt.bias && !opt.bias->allFinite())
    return fail(ErrorCode::invalid_argument, "the given gyro bias is not finite");
  if (opt.initial_S &&
      (!opt.initial_S->allFinite() || !Eigen::FullPivLU<Mat3>(*opt.initial_S).isInvertible()))
    return fail(ErrorCode::invalid_argument, "initial_S is singular or not finite");
  if (still.size() < 2)
    return fail(ErrorCode::degenerate, "found " + std::to_string(still.size()) +
                                           " still intervals: need at least " +
                                           std::to_string(kGyroMultiPositionMinTransitions + 1) +
                                           " (still poses with a rotation between each two)");
  for (std::size_t k = 0; k < still.size(); ++k) {
    const auto& iv = still[k];
    if (!(iv.begin < iv.end && iv.end <= rec.size()))
      return fail(ErrorCode::invalid_argument,
                  "still interval " + std::to_string(k) + " = [" + std::to_string(iv.begin) + ", " +
                      std::to_string(iv.end) + ") is empty or beyond the " +
                      std::to_string(rec.size()) + " samples");
    if (k > 0 && iv.begin < still[k - 1].end)
      return fail(ErrorCode::invalid_argument,
                  "still interval " + std::to_string(k) + " starts at sample " +
                      std::to_string(iv.begin) + ", before the previous one ends (" +
                      std::to_string(still[k - 1].end) + "): intervals must be in time order");
  }

  GyroMultiPositionResult out;
  const double f_out = opt.output_per_rad_s;

  // ---- still statistics and bias -----------------------------------------
  std::vector<IntervalStats> st(still.size());
  for (std::size_t k = 0; k < still.size(); ++k) {
    st[k] = interval_stats(rec, still[k].begin, still[k].end);
    if (!st[k].accel_mean.allFinite() || !st[k].gyro_mean.allFinite())
      return fail(ErrorCode::invalid_argument, "still interval " + std::to_string(k) +
                                                   " (samples " + std::to_string(still[k].begin) +
                                                   "–" + std::to_string(still[k].end - 1) +
                                                   ") holds a non-finite sample");
  }
  Vec3 pooled = Vec3::Zero();
  double pooled_dof = 0.0;
  for (const auto& s : st) {
    pooled += s.gyro_var * static_cast<double>(s.n - 1);
    pooled_dof += static_cast<double>(s.n - 1);
  }
  if (pooled_dof > 0) pooled /= pooled_dof;
  out.still_noise_raw = pooled.cwiseSqrt();

  std::size_t bias_samples = 0;
  Vec3 b_still = Vec3::Zero();
  if (opt.bias) {
    b_still = *opt.bias;
    out.bias_source = "given";
  } else if (opt.bias_source == GyroBiasSource::all_stills) {
    for (const auto& s : st) {
      b_still += s.gyro_mean * static_cast<double>(s.n);
      bias_samples += s.n;
    }
    b_still /= static_cast<double>(bias_samples);
    out.bias_source = "mean of " + std::to_string(st.size()) + " still intervals (" +
                      std::to_string(bias_samples) + " samples)";
  } else {
    std::size_t pick = 0;
    if (opt.bias_source == GyroBiasSource::longest_still)
      for (std::size_t k = 1; k < st.size(); ++k)
        if (st[k].n > st[pick].n) pick = k;
    b_still = st[pick].gyro_mean;
    bias_samples = st[pick].n;
    out.bias_source =
        std::string(opt.bias_source == GyroBiasSource::first_still ? "first" : "longest") +
        " still interval (" + std::to_string(pick) + ", " + std::to_string(bias_samples) +
        " samples)";
  }
  out.still_bias = b_still;

  // ---- transitions ----------------------------------------------------------
  const double dt_med = median_step(rec);
  if (!(dt_med > 0.0))
    return fail(ErrorCode::invalid_argument, "the timestamps do not increase anywhere");
  Problem prob;
  prob.rec = &rec;
  bool accel_noise_known = true;
  Vec3 gyro_lo = clip_rec.gyro.front(), gyro_hi = clip_rec.gyro.front();
  for (const Vec3& g : clip_rec.gyro)
    if (g.allFinite()) {
      gyro_lo = gyro_lo.cwiseMin(g);
      gyro_hi = gyro_hi.cwiseMax(g);
    }
  std::size_t left_gap = 0, left_clip = 0;
  for (std::size_t k = 0; k + 1 < still.size(); ++k) {
    GyroTransition gt;
    gt.from_interval = k;
    gt.begin = still[k].end - 1;
    gt.end = still[k + 1].begin;
    if (gt.end < gt.begin + 2)
      return fail(ErrorCode::invalid_argument,
                  "rotation " + std::to_string(k) + " between still intervals " +
                      std::to_string(k) + " and " + std::to_string(k + 1) + " spans only samples " +
                      std::to_string(gt.begin) + "–" + std::to_string(gt.end) +
                      ": too short to integrate (at least 3 samples from the last still sample "
                      "to the next still one)");
    std::size_t gap = 0;
    if (auto s = check_window(rec, k, gt.begin, gt.end, opt.max_gap_factor * dt_med, &gap); !s)
      return s.error();
    gt.duration_s = rec.t_s[gt.end] - rec.t_s[gt.begin];
    const Vec3 v0 = accel.apply(st[k].accel_mean), v1 = accel.apply(st[k + 1].accel_mean);
    if (!(v0.norm() > 0.0) || !(v1.norm() > 0.0) || !v0.allFinite() || !v1.allFinite())
      return fail(ErrorCode::degenerate, "the calibrated gravity of still interval " +
                                             std::to_string(v0.norm() > 0.0 ? k + 1 : k) +
                                             " has zero length or is not finite");
    gt.gravity_angle_deg = angle_between(v0, v1) * kDegPerRad;
    int clip_axis = 0;
    const std::size_t clip =
        find_clipping(clip_rec, gt.begin, gt.end, gyro_lo, gyro_hi, &clip_axis);
    if (gap != static_cast<std::size_t>(-1)) {
      gt.note = "time gap of " + num(rec.t_s[gap] - rec.t_s[gap - 1]) + " s before sample " +
                std::to_string(gap) + " (median step " + num(dt_med) + " s): left out";
      ++left_gap;
    } else if (clip != static_cast<std::size_t>(-1)) {
      gt.note = std::string("g") + axis_name(clip_axis) + " saturated from sample " +
                std::to_string(clip) + " (" + std::to_string(kClipRun) +
                " or more samples at its extreme " + num(clip_rec.gyro[clip](clip_axis), 8) +
                "): left out; turn more slowly or use a larger gyro range";
      ++left_clip;
    }
    if (!gt.note.empty()) {
      gt.used = false;
      out.warnings.push_back("rotation " + std::to_string(k) + ": " + gt.note);
      out.transitions.push_back(gt);
      continue;
    }
    Tr t;
    t.report = out.transitions.size();
    t.from = k;
    t.i0 = gt.begin;
    t.i1 = gt.end;
    t.a0 = v0.normalized();
    t.a1 = v1.normalized();
    t.E1 = tangent_basis(t.a1);
    const Vec3 va0 = st[k].accel_var / static_cast<double>(st[k].n);
    const Vec3 va1 = st[k + 1].accel_var / static_cast<double>(st[k + 1].n);
    if (!(va0.minCoeff() > 0.0 && va1.minCoeff() > 0.0)) accel_noise_known = false;
    t.cov_a0 = direction_cov(accel.S, st[k].accel_mean, accel.b, va0);
    t.cov_a1 = direction_cov(accel.S, st[k + 1].accel_mean, accel.b, va1);
    t.w2 = trapezoid_w2(rec, t.i0, t.i1);
    prob.tr.push_back(t);
    out.transitions.push_back(gt);
  }
  const std::size_t K = prob.tr.size();
  out.transitions_used = K;
  if (K < kGyroMultiPositionMinTransitions)
    return fail(ErrorCode::degenerate,
                "only " + std::to_string(K) + " usable rotations between still intervals (" +
                    std::to_string(left_gap) + " left out for time gaps, " +
                    std::to_string(left_clip) + " for a saturated gyro), need at least " +
                    std::to_string(kGyroMultiPositionMinTransitions) +
                    ": hold still in more poses and rotate between them");
  const bool gyro_noise_known = pooled.minCoeff() > 0.0;
  out.noise_known = gyro_noise_known && accel_noise_known;

  // ---- start ---------------------------------------------------------------
  prob.b0 = b_still;
  prob.refine_bias = false;
  double c = 0.0;
  Mat3 P0 = Mat3::Identity();
  if (opt.initial_S) {
    const Mat3 S_rad = *opt.initial_S / f_out;
    c = S_rad.cwiseAbs().maxCoeff();
    P0 = S_rad / c;
    out.initialisation = "given initial_S";
  } else {
    double turned = 0.0, path = 0.0;
    for (const auto& t : prob.tr) {
      turned += angle_between(t.a0, t.a1);
      for (std::size_t i = t.i0; i < t.i1; ++i)
        path += 0.5 * ((rec.gyro[i] - b_still).norm() + (rec.gyro[i + 1] - b_still).norm()) *
                (rec.t_s[i + 1] - rec.t_s[i]);
    }
    if (!(path > 0.0) || !(turned > 0.0))
      return fail(ErrorCode::degenerate,
                  "the gyroscope reads its still bias throughout every rotation (or the gravity "
                  "direction never changes): no rotation to calibrate from");
    const double c_min = turned / path;
    constexpr int kGrid = 61;
    constexpr double kSpan = 30.0;
    double best = std::numeric_limits<double>::infinity();
    VecX x = VecX::Zero(9);
    x << 1, 0, 0, 0, 1, 0, 0, 0, 1;
    VecX r;
    for (int g = 0; g < kGrid; ++g) {
      prob.c = c_min * std::pow(kSpan, static_cast<double>(g) / (kGrid - 1));
      prob.residuals(x, r, nullptr, nullptr);
      const double cost = r.squaredNorm();
      if (cost < best) {
        best = cost;
        c = prob.c;
      }
    }
    out.initialisation = "scale search: S = c I, c = " + num(c * f_out) +
                         " output units per raw unit (lower bound " + num(c_min * f_out) + ")";
  }
  prob.c = c;

  // Noise per sample of the calibrated rate, (rad/s)^2 (isotropic average).
  auto sigma_w2_of = [&](const Mat3& S_rad) {
    const Mat3 Cw = S_rad * pooled.asDiagonal() * S_rad.transpose();
    return Cw.trace() / 3.0;
  };

  VecX x(9);
  for (int i = 0; i < 9; ++i) x(i) = P0(i / 3, i % 3);
  std::vector<Mat3> R;
  VecX r;
  prob.residuals(x, r, nullptr, &R);
  for (std::size_t k = 0; k < K; ++k)
    out.transitions[prob.tr[k].report].initial_residual_deg =
        r.segment<2>(static_cast<Eigen::Index>(2 * k)).norm() * kDegPerRad;
  out.initial_rms_residual_deg = std::sqrt(r.squaredNorm() / static_cast<double>(K)) * kDegPerRad;

  // ---- run 1: S only, weights at the start ---------------------------------------
  prob.L = cholesky_lower(residual_covariance(prob.tr, R, sigma_w2_of(c * P0), out.noise_known));
  LmOutcome lo = run_lm(prob, opt, x);
  out.iterations += lo.iterations;
  out.function_evaluations += lo.evaluations;
  if (!lo.converged)
    return fail(ErrorCode::not_converged, "the scale fit did not converge (" + lo.status + ")");

  // ---- bias refinement decision ---------------------------------------------------
  bool refine = false;
  prob.has_prior = gyro_noise_known && bias_samples > 1 && !opt.bias;
  if (prob.has_prior)
    prob.prior_sigma = out.still_noise_raw / std::sqrt(static_cast<double>(bias_samples));
  if (opt.bias_refinement == GyroBiasRefinement::joint) {
    refine = true;
  } else if (opt.bias_refinement == GyroBiasRefinement::automatic) {
    if (prob.has_prior) {
      refine = true;
    } else {
      Problem p12 = prob;
      p12.refine_bias = true;
      p12.has_prior = false;
      VecX x12(12);
      x12 << x, 0, 0, 0;
      VecX f;
      MatX J;
      p12.whitened(x12, f, &J);
      VecX norms = J.colwise().norm().transpose();
      for (Eigen::Index i = 0; i < norms.size(); ++i)
        if (norms(i) > 0) J.col(i) /= norms(i);
      Eigen::JacobiSVD<MatX> svd(J);
      const VecX sv = svd.singularValues();
      refine = norms.minCoeff() > 0.0 && sv(sv.size() - 1) > 1e-6 * sv(0);
      if (!refine)
        out.warnings.push_back(
            "gyro bias held at the still estimate: the still intervals show no gyro noise "
            "(no prior) and the rotations alone do not determine it");
    }
  }
  prob.refine_bias = refine;
  out.bias_refined = refine;
  if (refine) {
    VecX x12(12);
    x12 << x, 0, 0, 0;
    x = x12;
  }

  // ---- runs 2..: weights at the previous solution, final parameter set, until
  // the weights stop moving the solution (the covariance depends on R_k and S).
  LmOutcome lo2;
  for (int run = 0; run < 4; ++run) {
    Mat3 Pr;
    Pr << x(0), x(1), x(2), x(3), x(4), x(5), x(6), x(7), x(8);
    prob.residuals(x, r, nullptr, &R);
    prob.L = cholesky_lower(residual_covariance(prob.tr, R, sigma_w2_of(c * Pr), out.noise_known));
    const VecX before = x;
    lo2 = run_lm(prob, opt, x);
    out.iterations += lo2.iterations;
    out.function_evaluations += lo2.evaluations;
    if (!lo2.converged) break;
    if ((x - before).head(9).cwiseAbs().maxCoeff() < 1e-9) break;
  }
  lo = lo2;
  out.solver_status = lo.status;
  if (!lo.converged)
    return fail(ErrorCode::not_converged, "the " +
                                              std::string(refine ? "scale and bias" : "scale") +
                                              " fit did not converge (" + lo.status + ")");

  // ---- solution ---------------------------------------------------------------
  Mat3 P;
  P << x(0), x(1), x(2), x(3), x(4), x(5), x(6), x(7), x(8);
  const Mat3 S_rad = c * P;
  const Vec3 b = refine ? Vec3(b_still + x.segment<3>(9)) : b_still;
  out.calibration.S = S_rad * f_out;
  out.calibration.b = b;
  if (!out.calibration.is_finite() || !Eigen::FullPivLU<Mat3>(out.calibration.S).isInvertible())
    return fail(ErrorCode::not_converged, "the fit ended at a singular or non-finite S");
  if (auto fr = to_ferraris(out.calibration)) out.ferraris = *fr;
  for (int i = 0; i < 9; ++i) out.parameters(i) = out.calibration.S(i / 3, i % 3);
  out.parameters.tail<3>() = b;
  out.bias_source += refine ? (prob.has_prior ? ", refined with the rotations (still mean as prior)"
                                              : ", refined with the rotations")
                            : ", held";

  VecX f;
  MatX Jw;
  prob.whitened(x, f, &Jw);
  prob.residuals(x, r, nullptr, &R);
  const auto n_res = static_cast<double>(f.size());
  const auto n_par = static_cast<double>(prob.inputs());
  const double dof = n_res - n_par;
  out.reduced_chi2 = dof > 0 ? f.squaredNorm() / dof : kNaN;
  out.rms_residual_deg = std::sqrt(r.squaredNorm() / static_cast<double>(K)) * kDegPerRad;
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  double spread_norm = 0.0;
  std::size_t small = 0;
  for (std::size_t k = 0; k < K; ++k) {
    GyroTransition& gt = out.transitions[prob.tr[k].report];
    gt.residual_deg = r.segment<2>(static_cast<Eigen::Index>(2 * k)).norm() * kDegPerRad;
    const Vec3 phi = rotation_vector(R[k]);
    gt.rotation_deg = phi.norm() * kDegPerRad;
    gt.axis = phi.norm() > 0 ? Vec3(phi.normalized()) : Vec3::Zero();
    spread += phi * phi.transpose();
    spread_norm += phi.squaredNorm();
    if (gt.rotation_deg < opt.min_rotation_deg) ++small;
  }
  if (spread_norm > 0) {
    Eigen::SelfAdjointEigenSolver<Mat3> es(spread / spread_norm, Eigen::EigenvaluesOnly);
    out.rotation_axis_spread = es.eigenvalues();
  }

  // ---- covariance ------------------------------------------------------------------
  bool clamped = false;
  const MatX N = Jw.transpose() * Jw;
  const MatX Ninv = guarded_inverse(N, &clamped);
  MatX C_accel = MatX::Zero(prob.inputs(), prob.inputs());
  out.expected_reduced_chi2 = 1.0;
  // Accelerometer calibration uncertainty, carried through the directions.
  if (opt.accel_covariance) {
    if (!upper_triangular(accel.S) || !opt.accel_covariance->allFinite()) {
      out.warnings.push_back(
          "accelerometer covariance not propagated: it needs a finite covariance and the "
          "triangular S of the multi-position fit");
    } else {
      const auto th_a = multi_position_parameters(accel);
      if (th_a) {
        MatX Ja(f.size(), 9);
        Ja.setZero();
        for (int i = 0; i < 9; ++i) {
          const double h = accel_step(*th_a, i);
          VecX rp(static_cast<Eigen::Index>(2 * K)), rm(static_cast<Eigen::Index>(2 * K));
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            MultiPositionVector th = *th_a;
            th(i) += sgn * h;
            Mat3 Sa;
            Vec3 ba;
            accel_of_theta(th, &Sa, &ba);
            VecX& rr = sgn > 0 ? rp : rm;
            for (std::size_t k = 0; k < K; ++k) {
              const auto& t = prob.tr[k];
              const Vec3 a0 = (Sa * (st[t.from].accel_mean - ba)).normalized();
              const Vec3 a1 = (Sa * (st[t.from + 1].accel_mean - ba)).normalized();
              rr.segment<2>(static_cast<Eigen::Index>(2 * k)) =
                  tangent_basis(a1).transpose() * (R[k].transpose() * a0);
            }
          }
          Ja.col(i).head(static_cast<Eigen::Index>(2 * K)) =
              prob.L.triangularView<Eigen::Lower>().solve(VecX((rp - rm) / (2.0 * h)));
        }
        const MatX D = -Ninv * (Jw.transpose() * Ja);
        C_accel = D * (*opt.accel_covariance) * D.transpose();
        // The accelerometer's error also inflates the residuals: their
        // expected chi-square grows by trace(P Ja C_a Ja^T), P the projector
        // off the Jacobian's range.
        if (dof > 0) {
          const MatX Pp = MatX::Identity(f.size(), f.size()) - Jw * Ninv * Jw.transpose();
          const MatX A = Ja * (*opt.accel_covariance) * Ja.transpose();
          out.expected_reduced_chi2 = 1.0 + (Pp * A).trace() / dof;
        }
      }
    }
  }
  double s2 = 1.0;
  if (out.noise_known) {
    // Known noise: scaled up only when the residuals exceed the model.
    s2 = std::isfinite(out.reduced_chi2)
             ? std::max(1.0, out.reduced_chi2 / out.expected_reduced_chi2)
             : 1.0;
  } else if (std::isfinite(out.reduced_chi2)) {
    s2 = out.reduced_chi2 / out.expected_reduced_chi2;
  } else {
    out.warnings.push_back("no degrees of freedom left for the noise: uncertainties unavailable");
    s2 = kNaN;
  }
  const MatX Cx = s2 * Ninv + C_accel;
  GyroParameterMatrix C12 = GyroParameterMatrix::Zero();
  {
    VecX scale = VecX::Constant(prob.inputs(), 1.0);
    scale.head(9).setConstant(c * f_out);
    const MatX Cs = scale.asDiagonal() * Cx * scale.asDiagonal();
    C12.topLeftCorner(prob.inputs(), prob.inputs()) = Cs;
  }
  out.uncertainty = derive(C12, out.calibration.S);
  {
    MatX Jn = Jw;
    VecX norms = Jn.colwise().norm().transpose();
    for (Eigen::Index i = 0; i < norms.size(); ++i)
      if (norms(i) > 0) Jn.col(i) /= norms(i);
    Eigen::JacobiSVD<MatX> svd(Jn);
    out.singular_values = svd.singularValues();
    if (clamped ||
        out.singular_values(out.singular_values.size() - 1) < 1e-6 * out.singular_values(0))
      out.warnings.push_back(
          "the rotations do not determine every gyro parameter (smallest normalised singular "
          "value " +
          num(out.singular_values(out.singular_values.size() - 1) / out.singular_values(0), 3) +
          "): rotate about all three axes, each by 90 deg or more");
  }

  // ---- warnings -----------------------------------------------------------------------
  if (K < 12)
    out.warnings.push_back("only " + std::to_string(K) +
                           " rotations: 12 or more (about every axis) are recommended");
  if (2 * small > K)
    out.warnings.push_back(std::to_string(small) + " of " + std::to_string(K) +
                           " rotations turn by less than " + num(opt.min_rotation_deg) +
                           " deg: small rotations determine the scale poorly");
  const Vec3& sp = out.rotation_axis_spread;
  if (sp(1) < 0.02) {
    out.warnings.push_back(
        "the rotations all turn about nearly one axis (axis spread " + num(sp(0), 2) + ", " +
        num(sp(1), 2) + ", " + num(sp(2), 2) +
        "): the scale and misalignment of the other axes are not determined; rotate about all "
        "three axes");
  } else if (sp(0) < 0.02) {
    out.warnings.push_back("the rotations all turn about axes in one plane (axis spread " +
                           num(sp(0), 2) + ", " + num(sp(1), 2) + ", " + num(sp(2), 2) +
                           "): rotate about the third axis as well");
  }
  for (int j = 0; j < 3; ++j) {
    const double ss = out.uncertainty.scale_sigma_ppm(j) * 1e-6;
    if (!(ss <= opt.max_scale_sigma))
      out.warnings.push_back(std::string("the scale of gyro axis ") + axis_name(j) +
                             " is poorly determined (1-sigma " + num(ss * 100.0, 3) +
                             " %): rotate more about it");
    const double as = out.uncertainty.axis_sigma_deg(j);
    if (!(as <= opt.max_axis_sigma_deg))
      out.warnings.push_back(std::string("the direction of gyro axis ") + axis_name(j) +
                             " is poorly determined (1-sigma " + num(as, 3) +
                             " deg): rotate about the other axes too");
  }
  if (out.noise_known && std::isfinite(out.reduced_chi2) &&
      out.reduced_chi2 > 4.0 * out.expected_reduced_chi2)
    out.warnings.push_back("the residuals are " + num(std::sqrt(out.reduced_chi2), 3) +
                           " times the noise (reduced chi-square " + num(out.reduced_chi2, 3) +
                           "): motion during the still poses or bias drift; the uncertainties "
                           "are scaled up accordingly");
  return out;
}

}  // namespace

Result<ImuMultiPositionResult> calibrate_imu_multi_position(const Recording& recording,
                                                            const MultiPositionOptions& accel,
                                                            const GyroMultiPositionOptions& gyro,
                                                            const StillOptions& still) {
  if (!recording.has_gyro())
    return fail(ErrorCode::invalid_argument,
                "the recording has no gyroscope channel (gx, gy, gz columns)");
  auto a = calibrate_multi_position(recording, accel, still);
  if (!a) return make_error(a.error().code, "accelerometer " + a.error().message);
  GyroMultiPositionOptions go = gyro;
  go.accel_covariance = a->fit.uncertainty.covariance;
  auto g = calibrate_gyro_multi_position(recording, a->fit.calibration, a->detection.intervals, go);
  if (!g) return g.error();
  ImuMultiPositionResult out;
  out.detection = std::move(a->detection);
  out.accel = std::move(a->fit);
  out.gyro = std::move(*g);
  return out;
}

Result<GyroMultiPositionUncertainty> crb_gyro_multi_position(
    const Recording& rec, const std::vector<StillInterval>& still,
    const TriadCalibration& accel_truth, const TriadCalibration& gyro_truth, double accel_sigma_raw,
    double gyro_sigma_raw, const GyroCrbOptions& opt) {
  const std::string fn = "Cramér–Rao bound: ";
  if (!rec.has_gyro() || !rec.has_accel())
    return fail(ErrorCode::invalid_argument,
                fn + "the recording needs accelerometer and gyroscope");
  if (!(accel_sigma_raw > 0.0) || !(gyro_sigma_raw > 0.0) || !std::isfinite(accel_sigma_raw) ||
      !std::isfinite(gyro_sigma_raw))
    return fail(ErrorCode::invalid_argument, fn + "the noise sigmas must be finite and > 0");
  if (!(opt.output_per_rad_s > 0.0) || !(opt.gravity > 0.0))
    return fail(ErrorCode::invalid_argument, fn + "output_per_rad_s and gravity must be > 0");
  if (still.size() < 2) return fail(ErrorCode::degenerate, fn + "fewer than 2 still intervals");
  for (std::size_t k = 0; k < still.size(); ++k)
    if (!(still[k].begin < still[k].end && still[k].end <= rec.size()) ||
        (k > 0 && still[k].begin < still[k - 1].end))
      return fail(ErrorCode::invalid_argument, fn + "still interval " + std::to_string(k) +
                                                   " is empty, out of range or out of order");
  Mat3 Q;
  auto tk = to_imu_tk(accel_truth, &Q);
  if (!tk)
    return fail(ErrorCode::invalid_argument, fn + "accelerometer truth: " + tk.error().message);
  auto th_a = multi_position_parameters(accel_truth);
  if (!th_a) return fail(ErrorCode::invalid_argument, fn + th_a.error().message);
  if (!gyro_truth.is_finite() || !Eigen::FullPivLU<Mat3>(gyro_truth.S).isInvertible())
    return fail(ErrorCode::invalid_argument, fn + "the gyro truth is singular or not finite");
  Mat3 Sa;
  Vec3 ba;
  accel_of_theta(*th_a, &Sa, &ba);
  const Mat3 Sg_out = Q.transpose() * gyro_truth.S;  // into the triangular frame
  const Mat3 Sg_rad = Sg_out / opt.output_per_rad_s;
  const std::size_t M = still.size();
  std::vector<Vec3> u(M);
  std::vector<std::size_t> n(M);
  std::size_t n_all = 0;
  for (std::size_t k = 0; k < M; ++k) {
    const IntervalStats s = interval_stats(rec, still[k].begin, still[k].end);
    u[k] = (Sa * (s.accel_mean - ba)).normalized();
    n[k] = s.n;
    n_all += s.n;
  }
  // The gyro part through the fit's Problem with c = 1, P = S_rad, b0 = b.
  Problem prob;
  prob.rec = &rec;
  prob.c = 1.0;
  prob.b0 = gyro_truth.b;
  prob.refine_bias = opt.bias_estimated;
  for (std::size_t k = 0; k + 1 < M; ++k) {
    Tr t;
    t.from = k;
    t.i0 = still[k].end - 1;
    t.i1 = still[k + 1].begin;
    t.a0 = u[k];
    t.a1 = u[k + 1];
    t.E1 = tangent_basis(u[k + 1]);
    t.w2 = trapezoid_w2(rec, t.i0, t.i1);
    prob.tr.push_back(t);
  }
  const std::size_t K = prob.tr.size();
  const int pg = prob.inputs();
  const int pa = opt.accel_estimated ? 9 : 0;
  const int pu = static_cast<int>(2 * M);
  const int P = pg + pa + pu;
  const int nm = static_cast<int>(3 * M + 2 * K) + (opt.bias_estimated ? 3 : 0);
  MatX J = MatX::Zero(nm, P);
  VecX w = VecX::Zero(nm);  // inverse variances
  VecX x(pg);
  for (int i = 0; i < 9; ++i) x(i) = Sg_rad(i / 3, i % 3);
  if (opt.bias_estimated) x.tail<3>().setZero();
  VecX r;
  MatX Jg;
  prob.residuals(x, r, &Jg, nullptr);
  const double sigma_w2 =
      (Sg_rad * Sg_rad.transpose()).trace() / 3.0 * gyro_sigma_raw * gyro_sigma_raw;
  // Rows: accelerometer means 0..3M-1, transitions 3M.., bias prior last.
  const int row_tr = static_cast<int>(3 * M);
  J.block(row_tr, 0, static_cast<Eigen::Index>(2 * K), pg) = Jg;
  std::vector<Mat3> R;
  {
    VecX r2;
    prob.residuals(x, r2, nullptr, &R);
  }
  auto perturbed_u = [&](std::size_t k, int comp, double h) {
    const Mat32 E = tangent_basis(u[k]);
    return Vec3((u[k] + h * E.col(comp)).normalized());
  };
  const double hu = 1e-6;
  for (std::size_t k = 0; k < K; ++k) {
    const auto row = static_cast<Eigen::Index>(row_tr + 2 * static_cast<int>(k));
    w.segment<2>(row).setConstant(1.0 / (sigma_w2 * prob.tr[k].w2));
    for (int comp = 0; comp < 2; ++comp) {
      // d r_k / d u_k
      const Vec3 up = perturbed_u(k, comp, hu), um = perturbed_u(k, comp, -hu);
      const Mat32 E1 = prob.tr[k].E1;
      J.block<2, 1>(row, pg + pa + static_cast<int>(2 * k) + comp) =
          (E1.transpose() * (R[k].transpose() * up) - E1.transpose() * (R[k].transpose() * um)) /
          (2 * hu);
      // d r_k / d u_{k+1}
      const Vec3 vp = perturbed_u(k + 1, comp, hu), vm = perturbed_u(k + 1, comp, -hu);
      const Vec3 v = R[k].transpose() * u[k];
      J.block<2, 1>(row, pg + pa + static_cast<int>(2 * (k + 1)) + comp) =
          (tangent_basis(vp).transpose() * v - tangent_basis(vm).transpose() * v) / (2 * hu);
    }
  }
  // Accelerometer means: m_k = Sa^-1 g u_k + ba.
  auto mean_of = [&](const MultiPositionVector& th, const Vec3& uk) {
    Mat3 S;
    Vec3 b;
    accel_of_theta(th, &S, &b);
    return Vec3(S.inverse() * (opt.gravity * uk) + b);
  };
  for (std::size_t k = 0; k < M; ++k) {
    const auto row = static_cast<Eigen::Index>(3 * k);
    w.segment<3>(row).setConstant(static_cast<double>(n[k]) / (accel_sigma_raw * accel_sigma_raw));
    for (int i = 0; i < pa; ++i) {
      const double h = accel_step(*th_a, i);
      MultiPositionVector tp = *th_a, tm = *th_a;
      tp(i) += h;
      tm(i) -= h;
      J.block<3, 1>(row, pg + i) = (mean_of(tp, u[k]) - mean_of(tm, u[k])) / (2 * h);
    }
    for (int comp = 0; comp < 2; ++comp)
      J.block<3, 1>(row, pg + pa + static_cast<int>(2 * k) + comp) =
          (mean_of(*th_a, perturbed_u(k, comp, hu)) - mean_of(*th_a, perturbed_u(k, comp, -hu))) /
          (2 * hu);
  }
  if (opt.bias_estimated) {
    const int row = nm - 3;
    for (int j = 0; j < 3; ++j) {
      J(row + j, 9 + j) = 1.0;
      w(row + j) = static_cast<double>(n_all) / (gyro_sigma_raw * gyro_sigma_raw);
    }
  }
  const MatX F = J.transpose() * w.asDiagonal() * J;
  bool clamped = false;
  const MatX Finv = guarded_inverse(F, &clamped);
  if (clamped)
    return fail(ErrorCode::degenerate, fn + "the design does not determine the gyro parameters");
  GyroParameterMatrix C12 = GyroParameterMatrix::Zero();
  VecX scale = VecX::Constant(pg, 1.0);
  scale.head(9).setConstant(opt.output_per_rad_s);
  C12.topLeftCorner(pg, pg) = scale.asDiagonal() * Finv.topLeftCorner(pg, pg) * scale.asDiagonal();
  return derive(C12, Sg_out);
}

}  // namespace imucal
