// Accuracy of every calibration method against its baseline: a short version
// of bench/bench_accuracy.cpp (100 trials of the same simulated MPU-6050
// population), and the Cramér–Rao bound of known-pose designs
// (crb_known_poses) against closed-form values and the unknown-direction bound.
//
// Expected ratios of RMS error to the baseline (100 trials x 3 axes: the
// ratio of RMS values has a relative spread of about 1 / sqrt(2 * 300) = 4 %,
// so the bounds 0.8 and 1.2 lie 5 spreads away; the test takes about 2 s):
//  - multi-position and six-position least squares, Gram–Schmidt with the
//    true bias: 1 (efficient estimators);
//  - six-position closed form: sqrt(3) for the bias (each axis's bias from its
//    own 2 poses instead of all 6), 1 for scale and non-orthogonality (the same
//    S_f as least squares);
//  - Gram–Schmidt with the 3-pose bias rule: its error minus its systematic
//    error (the method on the noise-free means) is its first-order pose noise.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "imucal/ellipsoid.hpp"
#include "imucal/gram_schmidt.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/sim.hpp"
#include "imucal/six_position.hpp"
#include "imucal/statistics.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

constexpr double kLsbPerG = 16384.0;
constexpr double kRate = 100.0;
constexpr int kTrials = 100;

/// The population of bench_accuracy: bias <= 50 mg, scale <= 3 %,
/// non-orthogonality <= 2 deg, mounting <= 1 deg, 400 ug/sqrt(Hz) at 100 Hz.
SimSensor mpu6050(std::mt19937_64& rng) { return random_mpu6050(rng); }

SimResult sim_of(const SimSensor& s, const std::vector<SimPose>& poses, std::uint64_t seed) {
  SimOptions so;
  so.rate_hz = kRate;
  so.seed = seed;
  so.with_gyro = false;
  auto r = simulate(s, poses, so);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return *r;
}

/// Intrinsic-parameter errors: bias mg, scale ppm, non-orthogonality deg (stacked).
using Err9 = Eigen::Matrix<double, 9, 1>;
Err9 errors_of(const TriadCalibration& est, const TriadCalibration& truth) {
  const auto te = multi_position_parameters(est), tt = multi_position_parameters(truth);
  const auto tk = to_imu_tk(truth);
  EXPECT_TRUE(te.ok() && tt.ok() && tk.ok());
  Err9 e;
  e.head<3>() = 1e3 * from_imu_tk(*tk).S * (te->head<3>() - tt->head<3>());
  e.segment<3>(3) = 1e6 * (te->segment<3>(3) - tt->segment<3>(3)).cwiseQuotient(tt->segment<3>(3));
  e.tail<3>() = sensor_axis_nonorthogonality_deg(est.S) - sensor_axis_nonorthogonality_deg(truth.S);
  return e;
}

Err9 sigma_of(const MultiPositionUncertainty& u) {
  Err9 s;
  s << 1e3 * u.bias_sigma_calibrated, u.scale_sigma_ppm, u.nonorthogonality_sigma_deg;
  return s;
}

/// Sums of squared errors and baselines per group (bias, scale, non-orthogonality).
struct Acc {
  Eigen::Vector3d err2 = Eigen::Vector3d::Zero(), base2 = Eigen::Vector3d::Zero();
  int n = 0;
  void add(const Err9& e, const Err9& base) {
    for (int g = 0; g < 3; ++g) {
      err2(g) += e.segment<3>(3 * g).squaredNorm();
      base2(g) += base.segment<3>(3 * g).squaredNorm();
    }
    ++n;
  }
  double ratio(int g) const { return std::sqrt(err2(g) / base2(g)); }
  double rms(int g) const { return std::sqrt(err2(g) / (3.0 * n)); }
};

struct Pose {
  std::vector<BlockStats> stats;
  std::vector<Vec3> means, expected, truth;
  std::vector<double> sigma;
};

Pose poses_of(const SimResult& sim, const SimSensor& s) {
  Pose p;
  for (const auto& iv : sim.still) {
    p.stats.push_back(*block_stats(sim.recording.accel, iv.begin, iv.end));
    p.means.push_back(p.stats.back().mean);
    p.expected.push_back(iv.accel_raw_expected);
    p.truth.push_back(iv.specific_force);
    p.sigma.push_back(s.accel_noise_density * std::sqrt(kRate) /
                      std::sqrt(static_cast<double>(iv.end - iv.begin)));
  }
  return p;
}

template <std::size_t N>
std::array<Vec3, N> arr(const std::vector<Vec3>& v) {
  std::array<Vec3, N> a;
  for (std::size_t i = 0; i < N; ++i) a[i] = v[i];
  return a;
}

struct Mc {
  Acc mp, ell, six_cf, six_ls, gs_known, gs_rule_random;
  double gs_rule_total2 = 0.0, gs_rule_sys2 = 0.0, six_cf_bias_sys2 = 0.0;
  double cf_ls_scale_diff = 0.0;  ///< max |scale error CF - LS|, ppm
};

const Mc& monte_carlo() {
  static const Mc mc = [] {
    Mc m;
    GramSchmidtOptions go;
    go.input_gravity = kLsbPerG;
    SixPositionOptions so;
    so.input_gravity = kLsbPerG;
    for (int t = 0; t < kTrials; ++t) {
      const std::uint64_t seed = 9000 + static_cast<std::uint64_t>(t);
      std::mt19937_64 rng(seed);
      const SimSensor s = mpu6050(rng);
      const TriadCalibration& truth = s.accel;
      {
        const SimResult sim =
            sim_of(s, random_poses(12 + static_cast<std::size_t>(t % 7), seed, 3.0, 2.0), seed);
        const Pose p = poses_of(sim, s);
        auto crb = crb_multi_position(truth, p.expected, p.sigma, 1.0);
        MultiPositionOptions o;
        o.input_gravity = kLsbPerG;
        auto r = calibrate_multi_position(p.stats, o);
        EXPECT_TRUE(crb.ok() && r.ok());
        if (crb && r) m.mp.add(errors_of(r->calibration, truth), sigma_of(*crb));
        std::vector<Vec3> pts;
        for (const auto& iv : sim.still)
          for (std::size_t i = iv.begin; i < iv.end; ++i) pts.push_back(sim.recording.accel[i]);
        EllipsoidFitOptions eo;
        eo.target = 1.0;
        auto f = fit_ellipsoid(pts, eo);
        EXPECT_TRUE(f.ok());
        if (crb && f) m.ell.add(errors_of(f->calibration, truth), sigma_of(*crb));
      }
      {
        const SimResult sim = sim_of(s, six_position_poses(5.0, 2.0), seed + 100000);
        const Pose p = poses_of(sim, s);
        auto crb = crb_known_poses(truth, p.truth, p.sigma);
        auto cf = calibrate_six_position(arr<6>(p.means), so);
        auto cf0 = calibrate_six_position(arr<6>(p.expected), so);
        auto ls = calibrate_six_position_least_squares(arr<6>(p.means), so);
        EXPECT_TRUE(crb.ok() && cf.ok() && cf0.ok() && ls.ok());
        if (!crb || !cf || !cf0 || !ls) continue;
        const Err9 ecf = errors_of(cf->calibration, truth),
                   els = errors_of(ls->fit.calibration, truth);
        m.six_cf.add(ecf, sigma_of(*crb));
        m.six_ls.add(els, sigma_of(*crb));
        m.six_cf_bias_sys2 += errors_of(cf0->calibration, truth).head<3>().squaredNorm();
        m.cf_ls_scale_diff = std::max(
            m.cf_ls_scale_diff, (ecf.segment<6>(3) - els.segment<6>(3)).cwiseAbs().maxCoeff());
      }
      {
        const SimResult sim = sim_of(s, gram_schmidt_poses(5.0, 2.0), seed + 200000);
        const Pose p = poses_of(sim, s);
        auto crb = crb_known_poses(truth, p.truth, p.sigma, true);
        auto gk = calibrate_gram_schmidt(arr<3>(p.means), truth.b, go);
        auto gr = calibrate_gram_schmidt(arr<3>(p.means), go);
        auto gr0 = calibrate_gram_schmidt(arr<3>(p.expected), go);
        EXPECT_TRUE(crb.ok() && gk.ok() && gr.ok() && gr0.ok());
        if (!crb || !gk || !gr || !gr0) continue;
        m.gs_known.add(errors_of(gk->calibration, truth), sigma_of(*crb));
        const Err9 e = errors_of(gr->calibration, truth), e0 = errors_of(gr0->calibration, truth);
        m.gs_rule_total2 += e.head<3>().squaredNorm();
        m.gs_rule_sys2 += e0.head<3>().squaredNorm();
        // First-order noise of the method: central differences in the 9 mean components.
        Eigen::Matrix<double, 9, 9> J;
        const auto m0 = arr<3>(p.expected);
        for (int c = 0; c < 9; ++c) {
          auto mp = m0, mm = m0;
          mp[c / 3](c % 3) += 0.05;
          mm[c / 3](c % 3) -= 0.05;
          J.col(c) = (errors_of(calibrate_gram_schmidt(mp, go)->calibration, truth) -
                      errors_of(calibrate_gram_schmidt(mm, go)->calibration, truth)) /
                     0.1 * p.sigma[static_cast<std::size_t>(c / 3)];
        }
        m.gs_rule_random.add(e - e0, (J * J.transpose()).diagonal().cwiseSqrt());
      }
    }
    return m;
  }();
  return mc;
}

void print(const char* name, const Acc& a) {
  std::printf("%-34s ratio bias %.3f scale %.3f non-orth %.3f (RMS %.4f mg, %.1f ppm, %.4f deg)\n",
              name, a.ratio(0), a.ratio(1), a.ratio(2), a.rms(0), a.rms(1), a.rms(2));
}

TEST(Accuracy, MultiPositionWithin1p2OfItsBound) {
  const Mc& m = monte_carlo();
  ASSERT_EQ(m.mp.n, kTrials);
  print("multi-position", m.mp);
  for (int g = 0; g < 3; ++g) {
    EXPECT_LE(m.mp.ratio(g), 1.2) << "group " << g;
    EXPECT_GE(m.mp.ratio(g), 0.8) << "group " << g << ": below the bound, the bound is wrong";
  }
}

TEST(Accuracy, SixPositionLeastSquaresAtItsKnownPoseBound) {
  const Mc& m = monte_carlo();
  ASSERT_EQ(m.six_ls.n, kTrials);
  print("six-position least squares", m.six_ls);
  for (int g = 0; g < 3; ++g) {
    EXPECT_LE(m.six_ls.ratio(g), 1.25) << "group " << g;
    EXPECT_GE(m.six_ls.ratio(g), 0.8) << "group " << g;
  }
}

TEST(Accuracy, SixPositionClosedFormBiasIsSqrt3AboveTheBound) {
  const Mc& m = monte_carlo();
  ASSERT_EQ(m.six_cf.n, kTrials);
  print("six-position closed form", m.six_cf);
  // Per-axis bias: 2 of the 6 poses per axis -> variance 3x the bound.
  EXPECT_NEAR(m.six_cf.ratio(0), std::sqrt(3.0), 0.25);
  // The same S_f as least squares: identical scale and non-orthogonality errors.
  EXPECT_LT(m.cf_ls_scale_diff, 1e-6);
  // Unbiased: the noise-free means give the truth.
  EXPECT_LT(std::sqrt(m.six_cf_bias_sys2 / (3.0 * kTrials)), 1e-6);
}

TEST(Accuracy, GramSchmidtWithTrueBiasAtItsBound) {
  const Mc& m = monte_carlo();
  ASSERT_EQ(m.gs_known.n, kTrials);
  print("Gram-Schmidt, true bias", m.gs_known);
  for (int g = 1; g < 3; ++g) {  // the bias is given: group 0 has no error
    EXPECT_LE(m.gs_known.ratio(g), 1.25) << "group " << g;
    EXPECT_GE(m.gs_known.ratio(g), 0.8) << "group " << g;
  }
  EXPECT_EQ(m.gs_known.err2(0), 0.0);
}

TEST(Accuracy, GramSchmidtThreePoseRuleErrorIsItsSystematicErrorPlusNoise) {
  const Mc& m = monte_carlo();
  ASSERT_EQ(m.gs_rule_random.n, kTrials);
  const double total = std::sqrt(m.gs_rule_total2 / (3.0 * kTrials));
  const double sys = std::sqrt(m.gs_rule_sys2 / (3.0 * kTrials));
  std::printf("Gram-Schmidt, 3-pose rule: bias error RMS %.3f mg, systematic %.3f mg\n", total,
              sys);
  print("  error minus systematic error", m.gs_rule_random);
  // Misalignment of up to 2 + 1 deg leaks g sin(e) / 2 into the bias: several mg,
  // far above the noise (about 0.1 mg).
  EXPECT_GT(sys, 3.0);
  EXPECT_NEAR(total / sys, 1.0, 0.05);
  for (int g = 0; g < 3; ++g) {
    EXPECT_LE(m.gs_rule_random.ratio(g), 1.25) << "group " << g;
    EXPECT_GE(m.gs_rule_random.ratio(g), 0.8) << "group " << g;
  }
}

TEST(Accuracy, EllipsoidFitAtTheSameBoundAsMultiPosition) {
  // On still poses of 3 s (per-sample noise 4 mg, 0.4 % of g) the algebraic
  // fit of all samples is as good as the efficient magnitude fit of the means
  // (bench_accuracy, 500 trials: 1.02 / 1.00 / 0.99); its noise-induced bias
  // (~ sigma^2 / g^2 = 16 ppm) is far below the 150 ppm bound.
  const Mc& m = monte_carlo();
  ASSERT_EQ(m.ell.n, kTrials);
  print("ellipsoid", m.ell);
  for (int g = 0; g < 3; ++g) {
    EXPECT_GE(m.ell.ratio(g), 0.8) << "group " << g;
    EXPECT_LE(m.ell.ratio(g), 1.25) << "group " << g;
  }
}

// ------------------------------------------------------------------ crb_known_poses

std::vector<Vec3> six_truths(double g) {
  std::vector<Vec3> t;
  for (std::size_t j = 0; j < kSixPositionPoses; ++j)
    t.push_back(g * six_position_pose_direction(j));
  return t;
}

TEST(CrbKnownPoses, SixPosesMatchTheClosedFormVariances) {
  // S = diag(k): S_f = diag(1/k); with t = +-g e_axis and equal sigma the
  // per-axis information is diag(2 g^2, 2 g^2, 2 g^2, 6) / sigma^2, so
  // sd(b) = sigma / sqrt(6) and sd(S_f(i, j)) = sigma / (sqrt(2) g); with
  // k_i = 1 / S_f(i, i), sd(k_i) / k_i = k_i sigma / (sqrt(2) g).
  const double sigma = 3.0, g = 1.0;
  TriadCalibration truth;
  const Vec3 k(1.0 / 16000.0, 1.0 / 16500.0, 1.0 / 17000.0);
  truth.S = k.asDiagonal();
  truth.b = Vec3(100, -200, 300);
  auto c = crb_known_poses(truth, six_truths(g), std::vector<double>(6, sigma));
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EIGEN_NEAR(c->bias_sigma, Vec3::Constant(sigma / std::sqrt(6.0)), 1e-9);
  const Vec3 ppm = 1e6 * sigma / (std::sqrt(2.0) * g) * k;
  EXPECT_EIGEN_NEAR(c->scale_sigma_ppm, ppm, 1e-6 * ppm.maxCoeff());
  // Non-orthogonality (x, y) = 90 deg - angle(rows 0 and 1 of S_f)
  // ~ k_1 S_f(0, 1) + k_0 S_f(1, 0) radians to first order.
  const double sxy = kDegPerRad * std::sqrt(std::pow(sigma / (std::sqrt(2.0) * g) * k(1), 2) +
                                            std::pow(sigma / (std::sqrt(2.0) * g) * k(0), 2));
  EXPECT_NEAR(c->nonorthogonality_sigma_deg(0), sxy, 1e-6 * sxy);
  // A known bias: no bias uncertainty, the same S_f uncertainty (orthogonal design).
  auto ck = crb_known_poses(truth, six_truths(g), std::vector<double>(6, sigma), true);
  ASSERT_TRUE(ck.ok());
  EXPECT_EIGEN_NEAR(ck->bias_sigma, Vec3::Zero(), 0.0);
  EXPECT_EIGEN_NEAR(ck->scale_sigma_ppm, c->scale_sigma_ppm, 1e-9 * ppm.maxCoeff());
}

TEST(CrbKnownPoses, NeverAboveTheUnknownDirectionBound) {
  // Knowing the poses adds information: every variance of theta is at most
  // that of crb_multi_position for the same poses.
  std::mt19937_64 rng(3);
  const SimSensor s = mpu6050(rng);
  const SimResult sim = sim_of(s, random_poses(15, 3, 3.0, 2.0), 3);
  const Pose p = poses_of(sim, s);
  auto known = crb_known_poses(s.accel, p.truth, p.sigma);
  auto unknown = crb_multi_position(s.accel, p.expected, p.sigma, 1.0);
  ASSERT_TRUE(known.ok() && unknown.ok());
  for (int i = 0; i < 9; ++i)
    EXPECT_LE(known->std_dev(i), unknown->std_dev(i) * (1.0 + 1e-9)) << "parameter " << i;
}

TEST(CrbKnownPoses, RejectsBadInputNamingIt) {
  TriadCalibration truth;
  auto sizes = crb_known_poses(truth, six_truths(1.0), std::vector<double>(5, 1.0));
  ASSERT_FALSE(sizes.ok());
  EXPECT_EQ(sizes.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(sizes.error().message, "6 poses but 5 sigmas");
  std::vector<double> sig(6, 1.0);
  sig[4] = 0.0;
  auto zero = crb_known_poses(truth, six_truths(1.0), sig);
  ASSERT_FALSE(zero.ok());
  EXPECT_HAS(zero.error().message, "pose 4");
  EXPECT_EQ(zero.error().code, ErrorCode::invalid_argument);
  std::vector<Vec3> t = six_truths(1.0);
  t[2](1) = std::nan("");
  auto nan = crb_known_poses(truth, t, std::vector<double>(6, 1.0));
  ASSERT_FALSE(nan.ok());
  EXPECT_HAS(nan.error().message, "pose 2");
  EXPECT_EQ(nan.error().code, ErrorCode::invalid_argument);
  // Three poses determine S_f only when the bias is known.
  const std::vector<Vec3> three{Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  auto few = crb_known_poses(truth, three, std::vector<double>(3, 1.0));
  ASSERT_FALSE(few.ok());
  EXPECT_EQ(few.error().code, ErrorCode::degenerate);
  EXPECT_HAS(few.error().message, "need at least 4");
  EXPECT_TRUE(crb_known_poses(truth, three, std::vector<double>(3, 1.0), true).ok());
  // Poses in one plane (here all with z = 0) do not determine the z column.
  const std::vector<Vec3> flat{Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY()};
  auto plane = crb_known_poses(truth, flat, std::vector<double>(4, 1.0));
  ASSERT_FALSE(plane.ok());
  EXPECT_EQ(plane.error().code, ErrorCode::degenerate);
  TriadCalibration singular;
  singular.S.setZero();
  EXPECT_EQ(crb_known_poses(singular, six_truths(1.0), std::vector<double>(6, 1.0)).error().code,
            ErrorCode::invalid_argument);
}

}  // namespace
}  // namespace imucal
