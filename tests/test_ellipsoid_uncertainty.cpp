// Uncertainty of the ellipsoid fit (ellipsoid.hpp: first-order covariance of
// b and A^-1 from the linearised model |A^-1 (h - b)| = target and the
// residuals): against the structure it must have, by Monte Carlo on a
// simulated tumble of one MPU-6050-like sensor (sim.hpp), and on the real
// Magneto / calibrate3.py recordings of shared/data/icm20948_magneto.
//
// Monte Carlo tolerance. For T = 200 independent trials the sample standard
// deviation has a relative spread of 1 / sqrt(2 (T - 1)) = 5.0 %; the band
// 0.8 <= empirical / predicted <= 1.25 lies 4 and 5 spreads away (a chance
// below 1e-3 of a false failure over the 12 compared figures). The predicted
// sigma is the RMS over the trials of each trial's sigma (each from its own
// residuals). A missing factor (s^2 from N instead of N - 9 is 0.1 % here; a
// wrong Jacobian column or a forgotten off-diagonal factor 2 is 30 % or more)
// would show.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "imucal/ellipsoid.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/sim.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

constexpr double kLsbPerG = test::kMpu6050LsbPerG;

/// The MPU-6050-like sensor of test_util.hpp.
SimSensor sensor() { return test::mpu6050_counts_sensor(); }

/// A slow tumble through 12 well-spread orientations (0.5 s still, 3 s per
/// move, no linear acceleration): about 3900 points on the ellipsoid.
std::vector<Vec3> tumble(const SimSensor& s, std::uint64_t noise_seed) {
  SimOptions so;
  so.rate_hz = 100.0;
  so.seed = noise_seed;
  so.with_gyro = false;
  auto sim = simulate(s, random_poses(12, 5, 0.5, 3.0), so);
  EXPECT_TRUE(sim.ok()) << sim.error().message;
  return sim->recording.accel;
}

EllipsoidFit fit_g(const std::vector<Vec3>& pts) {
  EllipsoidFitOptions o;
  o.target = 1.0;  // calibrated output in g
  auto f = fit_ellipsoid(pts, o);
  EXPECT_TRUE(f.ok()) << f.error().message;
  return *f;
}

/// b (3), the 6 distinct elements of A^-1 (xx, yy, zz, yz, xz, xy), b in g (3).
using Fig = Eigen::Matrix<double, 12, 1>;
Fig values(const EllipsoidFit& f) {
  Fig y;
  const Mat3& w = f.a_inv;
  y << f.center, w(0, 0), w(1, 1), w(2, 2), w(1, 2), w(0, 2), w(0, 1), Vec3::Zero();
  return y;
}
Fig sigmas(const EllipsoidFit& f) {
  const auto& u = f.uncertainty;
  const Mat3& w = u.a_inv_sigma;
  Fig y;
  y << u.center_sigma, w(0, 0), w(1, 1), w(2, 2), w(1, 2), w(0, 2), w(0, 1),
      u.center_sigma_calibrated;
  return y;
}
const char* kNames[12] = {"b_x",     "b_y",     "b_z",     "Ainv_xx", "Ainv_yy", "Ainv_zz",
                          "Ainv_yz", "Ainv_xz", "Ainv_xy", "b_x (g)", "b_y (g)", "b_z (g)"};

}  // namespace

TEST(EllipsoidUncertainty, NoiseFreePointsHaveZeroSigmaAndTheRightShape) {
  const SimSensor s = [] {
    SimSensor x = sensor();
    x.accel_noise_density = 0.0;
    return x;
  }();
  const EllipsoidFit f = fit_g(tumble(s, 1));
  ASSERT_TRUE(f.has_uncertainty);
  EXPECT_EQ(f.uncertainty.dof, f.used - 9);
  EXPECT_LT(f.uncertainty.residual_sigma, 1e-9);
  EXPECT_LT(f.uncertainty.center_sigma.maxCoeff(), 1e-6);
  // The covariance is symmetric positive semi-definite and a_inv_sigma symmetric.
  const auto& c = f.uncertainty.covariance;
  EXPECT_EIGEN_NEAR(c, EllipsoidParameterMatrix(c.transpose()), 1e-12 * c.cwiseAbs().maxCoeff());
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<EllipsoidParameterMatrix>(c).eigenvalues()(0),
            -1e-12 * c.cwiseAbs().maxCoeff());
  EXPECT_EIGEN_NEAR(f.uncertainty.a_inv_sigma, Mat3(f.uncertainty.a_inv_sigma.transpose()), 0.0);
}

TEST(EllipsoidUncertainty, SigmaScalesWithTheNoiseAndTheSquareRootOfThePoints) {
  const SimSensor s = sensor();
  const std::vector<Vec3> pts = tumble(s, 3);
  const EllipsoidFit f = fit_g(pts);
  ASSERT_TRUE(f.has_uncertainty);
  // The residual sigma is the point noise along the normal, in g: 400 ug/sqrt(Hz) * 10.
  EXPECT_NEAR(f.uncertainty.residual_sigma, 4e-3, 0.2e-3);
  // Every point twice, with fresh noise: half the variance.
  std::vector<Vec3> twice = pts;
  const std::vector<Vec3> more = tumble(s, 4);
  twice.insert(twice.end(), more.begin(), more.end());
  const EllipsoidFit f2 = fit_g(twice);
  ASSERT_TRUE(f2.has_uncertainty);
  for (int k = 0; k < 12; ++k)
    EXPECT_NEAR(sigmas(f)(k) / sigmas(f2)(k), std::sqrt(2.0), 0.05 * std::sqrt(2.0)) << kNames[k];
}

TEST(EllipsoidUncertainty, MonteCarloOfASimulatedTumble) {
  const SimSensor s = sensor();
  const int trials = 200;
  Fig sum = Fig::Zero(), sum2 = Fig::Zero(), u2 = Fig::Zero();
  for (int t = 0; t < trials; ++t) {
    const EllipsoidFit f = fit_g(tumble(s, 100 + static_cast<std::uint64_t>(t)));
    ASSERT_TRUE(f.has_uncertainty);
    Fig y = values(f);
    // The centre in g, through the truth's A^-1 (fixed, so its spread is that of b).
    y.tail<3>() = s.accel.S * f.center;
    sum += y;
    sum2 += y.cwiseAbs2();
    u2 += sigmas(f).cwiseAbs2();
  }
  const double n = trials;
  const Fig mean = sum / n;
  const Fig emp = ((sum2 - n * mean.cwiseAbs2()) / (n - 1)).cwiseMax(0.0).cwiseSqrt();
  const Fig pred = (u2 / n).cwiseSqrt();
  std::printf("[ellipsoid MC] %d trials: figure, empirical std, predicted sigma, ratio\n", trials);
  for (int k = 0; k < 12; ++k) {
    const double ratio = emp(k) / pred(k);
    std::printf("[ellipsoid MC]   %-8s %12.5g %12.5g %7.3f\n", kNames[k], emp(k), pred(k), ratio);
    EXPECT_GT(ratio, 0.8) << kNames[k];
    EXPECT_LT(ratio, 1.25) << kNames[k];
  }
}

namespace {

std::string folder() { return test::data_dir() + "/icm20948_magneto"; }

std::vector<Vec3> read_xyz(const std::string& name) {
  CsvReadOptions o;
  o.columns = {"ax", "ay", "az"};
  o.sample_rate_hz = 1.0;
  auto rec = read_recording_csv(folder() + "/" + name, o);
  EXPECT_TRUE(rec.ok()) << rec.error().message;
  return rec.ok() ? rec->accel : std::vector<Vec3>{};
}

/// Fits the real points with the reference tool's options, prints the sigmas,
/// checks that they are finite, positive and small against the values, and
/// that the fits of the even- and odd-numbered points agree within them.
void check_real(const std::string& name, const EllipsoidFitOptions& o, std::size_t n_points) {
  const std::string path = folder() + "/" + name;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "missing " << path;
  const std::vector<Vec3> pts = read_xyz(name);
  ASSERT_EQ(pts.size(), n_points);
  auto f = fit_ellipsoid(pts, o);
  ASSERT_TRUE(f.ok()) << f.error().message;
  ASSERT_TRUE(f->has_uncertainty);
  const auto& u = f->uncertainty;
  std::printf("[%s] N used %zu, residual sigma %.5g (target %.6g, %.3g %%), dof %zu\n",
              name.c_str(), f->used, u.residual_sigma, f->target,
              100.0 * u.residual_sigma / f->target, u.dof);
  std::printf("[%s] B = (%.3f, %.3f, %.3f) +- (%.3f, %.3f, %.3f) raw\n", name.c_str(),
              f->center.x(), f->center.y(), f->center.z(), u.center_sigma.x(), u.center_sigma.y(),
              u.center_sigma.z());
  for (int r = 0; r < 3; ++r)
    std::printf("[%s] Ainv %s [%.6f %.6f %.6f] +- [%.6f %.6f %.6f]\n", name.c_str(),
                r == 0 ? "=" : " ", f->a_inv(r, 0), f->a_inv(r, 1), f->a_inv(r, 2),
                u.a_inv_sigma(r, 0), u.a_inv_sigma(r, 1), u.a_inv_sigma(r, 2));
  std::printf("[%s] scale sigma (ppm) (%.0f, %.0f, %.0f)\n", name.c_str(), u.scale_sigma_ppm.x(),
              u.scale_sigma_ppm.y(), u.scale_sigma_ppm.z());
  EXPECT_TRUE(u.covariance.allFinite());
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(u.center_sigma(i), 0.0);
    // Small against the ellipsoid: the centre to within 2 % of the smallest radius.
    EXPECT_LT(u.center_sigma(i), 0.02 * f->radii(0));
    EXPECT_GT(u.scale_sigma_ppm(i), 0.0);
    EXPECT_LT(u.scale_sigma_ppm(i), 2e4);  // 2 %
    for (int j = 0; j < 3; ++j) {
      EXPECT_GT(u.a_inv_sigma(i, j), 0.0);
      EXPECT_LT(u.a_inv_sigma(i, j), 0.02 * f->a_inv.diagonal().minCoeff());
    }
  }
  // Even- and odd-numbered points: two fits of about half the data each.
  std::vector<Vec3> even, odd;
  for (std::size_t i = 0; i < pts.size(); ++i) (i % 2 ? odd : even).push_back(pts[i]);
  auto fe = fit_ellipsoid(even, o), fo = fit_ellipsoid(odd, o);
  ASSERT_TRUE(fe.ok() && fo.ok());
  ASSERT_TRUE(fe->has_uncertainty && fo->has_uncertainty);
  const Vec3 z = (fe->center - fo->center)
                     .cwiseQuotient((fe->uncertainty.center_sigma.cwiseAbs2() +
                                     fo->uncertainty.center_sigma.cwiseAbs2())
                                        .cwiseSqrt());
  std::printf("[%s] even/odd halves: centre difference / combined sigma = (%.2f, %.2f, %.2f)\n",
              name.c_str(), z.x(), z.y(), z.z());
  EXPECT_LT(z.cwiseAbs().maxCoeff(), 5.0);
}

}  // namespace

TEST(EllipsoidUncertainty, RealMagnetoAccelerometerIcm20948) {
  IMUCAL_REQUIRE_DATA();
  check_real("icm_20948_cal_acc.csv", EllipsoidFitOptions::magneto(2.0), 300);
}

TEST(EllipsoidUncertainty, RealMagnetoMagnetometerIcm20948) {
  IMUCAL_REQUIRE_DATA();
  check_real("icm_20948_cal_mag.csv", EllipsoidFitOptions::magneto(2.0), 300);
}

TEST(EllipsoidUncertainty, RealCalibrate3PyMag3) {
  IMUCAL_REQUIRE_DATA();
  check_real("mag3_raw.csv", EllipsoidFitOptions::calibrate3(), 541);
}

}  // namespace imucal
