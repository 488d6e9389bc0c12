// Ellipsoid fit on the real ICM-20948 and magnetometer recordings of
// shared/data/icm20948_magneto (from jremington/ICM_20948-AHRS, see its
// REFERENCE.md), against the published outputs of Magneto 1.4
// (cal_acc_1.lis, cal_mag_1.lis: 2-sigma |H| rejection, Hm = mean |H| of all
// 300 points) and of calibrate3.py (mag3_out.txt: no rejection, F = 1000).
//
// The expected numbers are the ones printed in those files; the tolerance of
// each is half a unit of the last printed digit (plus rounding slack), i.e.
// the reproduction agrees with every digit the tools printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "imucal/ellipsoid.hpp"
#include "imucal/recording_io.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

std::string folder() { return test::data_dir() + "/icm20948_magneto"; }

/// Reads a headerless x,y,z file with the library's CSV reader.
std::vector<Vec3> read_xyz(const std::string& name) {
  CsvReadOptions o;
  o.columns = {"ax", "ay", "az"};
  o.sample_rate_hz = 1.0;  // no time column; the timestamps are not used
  auto rec = read_recording_csv(folder() + "/" + name, o);
  EXPECT_TRUE(rec.ok()) << rec.error().message;
  return rec.ok() ? rec->accel : std::vector<Vec3>{};
}

void print_fit(const char* title, const EllipsoidFit& f) {
  std::printf(
      "[%s] N = %zu, used %zu, rejected %zu, mean |h| = %.6f, sigma = %.6f, target = %.6f\n", title,
      f.used + f.rejected.size(), f.used, f.rejected.size(), f.mean_magnitude, f.sigma_magnitude,
      f.target);
  std::printf("[%s] rejected indices:", title);
  for (std::size_t i : f.rejected) std::printf(" %zu", i);
  std::printf("\n[%s] B    = [%.8f %.8f %.8f]\n", title, f.center(0), f.center(1), f.center(2));
  for (int r = 0; r < 3; ++r)
    std::printf("[%s] Ainv %s [%.8f %.8f %.8f]\n", title, r == 0 ? "=" : " ", f.a_inv(r, 0),
                f.a_inv(r, 1), f.a_inv(r, 2));
  std::printf(
      "[%s] radii = [%.4f %.4f %.4f], RMS residual %.4f -> %.4f, coverage %zu/%zu cells, "
      "scatter ratio %.3f\n",
      title, f.radii(0), f.radii(1), f.radii(2), f.quality.rms_before, f.quality.rms_after,
      f.coverage.cells_hit, f.coverage.cells_total, f.coverage.scatter_ratio);
  for (const auto& w : f.warnings) std::printf("[%s] warning: %s\n", title, w.c_str());
}

double max_abs_diff_vec(const Vec3& a, const Vec3& b) { return (a - b).cwiseAbs().maxCoeff(); }
double max_abs_diff_mat(const Mat3& a, const Mat3& b) { return (a - b).cwiseAbs().maxCoeff(); }

struct MagnetoCase {
  const char* csv;
  std::vector<std::size_t> rejected;  // "reject #i" lines of the .lis
  double hm, sigma;                   // "Average magnitude (default Hm) and sigma", 1 decimal
  Vec3 b;                             // "Combined bias vector B", 2 decimals
  Mat3 ainv;                          // "Correction matrix Ainv", 5 decimals
  bool far_centre;                    // centre far from the origin: |h| rejection is warned
};

MagnetoCase acc_case() {
  MagnetoCase c{"icm_20948_cal_acc.csv",
                {20, 67, 78, 79, 107, 153, 166, 195, 222, 242, 259},
                16604.0,
                1068.5,
                Vec3(79.60, -18.56, 383.31),
                Mat3(),
                false};
  c.ainv << 1.00847, 0.00470, -0.00428,  //
      0.00470, 1.00846, -0.00328,        //
      -0.00428, -0.00328, 0.99559;
  return c;
}

MagnetoCase mag_case() {
  MagnetoCase c{"icm_20948_cal_mag.csv",
                {73, 74, 100, 101, 102, 238, 239, 240, 241, 242},
                369.4,
                106.3,
                Vec3(-156.70, -52.79, -141.07),
                Mat3(),
                true};
  c.ainv << 1.12823, -0.01142, 0.00980,  //
      -0.01142, 1.09539, 0.00927,        //
      0.00980, 0.00927, 1.10625;
  return c;
}

void check_magneto(const MagnetoCase& c) {
  const std::string path = folder() + "/" + c.csv;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "missing " << path;
  const std::vector<Vec3> pts = read_xyz(c.csv);
  ASSERT_EQ(pts.size(), 300u);

  auto fit = fit_ellipsoid(pts, EllipsoidFitOptions::magneto(2.0));
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  print_fit(c.csv, *fit);
  std::printf("[%s] max |B - Magneto| = %.3g, max |Ainv - Magneto| = %.3g\n", c.csv,
              max_abs_diff_vec(fit->center, c.b), max_abs_diff_mat(fit->a_inv, c.ainv));

  EXPECT_EQ(fit->rejected, c.rejected);
  EXPECT_EQ(fit->used, 300u - c.rejected.size());
  EXPECT_NEAR(fit->mean_magnitude, c.hm, 0.05 + 1e-9);
  EXPECT_NEAR(fit->sigma_magnitude, c.sigma, 0.05 + 1e-9);
  EXPECT_DOUBLE_EQ(fit->target, fit->mean_magnitude);
  // Every printed digit: B to 0.005, Ainv to 0.000005 (>= 4 significant digits).
  EXPECT_EIGEN_NEAR(fit->center, c.b, 0.005 + 1e-9);
  EXPECT_EIGEN_NEAR(fit->a_inv, c.ainv, 0.000005 + 1e-12);
  EXPECT_EIGEN_NEAR(fit->calibration.S, fit->a_inv, 0.0);
  EXPECT_EIGEN_NEAR(fit->calibration.b, fit->center, 0.0);
  // The calibration maps the points used close to the sphere of radius Hm.
  EXPECT_LT(fit->quality.rms_after, fit->quality.rms_before);
  EXPECT_LT(fit->quality.rms_after, 0.05 * fit->target);
  // Slow hand tumbles that cover most of the sphere.
  EXPECT_FALSE(fit->poor_coverage);
  EXPECT_GT(fit->coverage.cell_fraction, 0.75);
  EXPECT_GT(fit->determinacy, 0.1);
  // The only warning: the magnetometer's hard iron (0.67 radii) makes Magneto's
  // |H| test reject points of the near side of the ellipsoid (#73, #74, ...
  // have |H| of about 100 where the radius is 330).
  ASSERT_EQ(fit->warnings.size(), c.far_centre ? 1u : 0u);
  if (c.far_centre) {
    EXPECT_HAS(fit->warnings[0], "rejected by their raw magnitude");
  }
}

}  // namespace

TEST(RealDataEllipsoid, MagnetoAccelerometerIcm20948) {
  IMUCAL_REQUIRE_DATA();
  check_magneto(acc_case());
}

TEST(RealDataEllipsoid, MagnetoMagnetometerIcm20948) {
  IMUCAL_REQUIRE_DATA();
  check_magneto(mag_case());
}

TEST(RealDataEllipsoid, Calibrate3PyMag3) {
  IMUCAL_REQUIRE_DATA();
  const std::string path = folder() + "/mag3_raw.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "missing " << path;
  const std::vector<Vec3> pts = read_xyz("mag3_raw.csv");
  ASSERT_EQ(pts.size(), 541u);

  auto fit = fit_ellipsoid(pts, EllipsoidFitOptions::calibrate3());
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  print_fit("mag3_raw.csv", *fit);

  // mag3_out.txt: "Hard iron bias" and "Soft iron transformation matrix".
  const Vec3 b_ref(9955.151669, -7948.26463057, 8511.80447932);
  Mat3 a_ref;
  a_ref << 0.25060005, 0.02941951, -0.02954944,  //
      0.02941951, 0.31691521, 0.00788726,        //
      -0.02954944, 0.00788726, 0.30592214;
  const double db = max_abs_diff_vec(fit->center, b_ref);
  const double da = max_abs_diff_mat(fit->a_inv, a_ref);
  std::printf("[mag3_raw.csv] max |b - calibrate3.py| = %.3g, max |A_1 - calibrate3.py| = %.3g\n",
              db, da);
  EXPECT_TRUE(fit->rejected.empty());
  EXPECT_DOUBLE_EQ(fit->target, 1000.0);
  EXPECT_TRUE(fit->warnings.empty());
  EXPECT_FALSE(fit->poor_coverage);
  // Printed with 6-8 decimals; allow half a unit of the 6th decimal of b and
  // of the 8th of A_1 (plus rounding slack).
  EXPECT_EIGEN_NEAR(fit->center, b_ref, 0.5e-6 + 1e-9);
  EXPECT_EIGEN_NEAR(fit->a_inv, a_ref, 0.5e-8 + 1e-12);

  // "First 5 rows calibrated" of mag3_out.txt.
  Eigen::Matrix<double, 5, 3> first5;
  first5 << 60.64654651, -372.98462916, -870.16095076,  //
      67.99038344, -369.25358306, -886.32630768,        //
      68.65301555, -367.84245288, -884.24195196,        //
      67.19033982, -363.51898503, -872.73165005,        //
      75.04994215, -357.88068996, -889.79699925;
  double dc = 0.0;
  for (int i = 0; i < 5; ++i)
    dc = std::max(dc, max_abs_diff_vec(fit->calibration.apply(pts[static_cast<std::size_t>(i)]),
                                       first5.row(i).transpose()));
  std::printf("[mag3_raw.csv] max |calibrated - calibrate3.py| over the first 5 rows = %.3g\n", dc);
  EXPECT_LT(dc, 1e-5);
}
