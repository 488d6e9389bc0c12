// Other tools' calibration formats (imucal/formats.hpp, imucal/kalibr.hpp):
// imu_tk both ways with an exact round trip, imucal's (Python) JSON both ways
// and its shared example and legacy files against the Ferraris calibration
// this library reproduces from imucal's data, Magneto's .lis output against
// the ellipsoid fit on the same points, Fusion's form, the C header (its
// compilation is tests/cli/formats_test.sh), the Kalibr imu.yaml from the
// noise model, and every reader's errors with file:line:column.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <tuple>

#include "imucal/calibration_io.hpp"
#include "imucal/ellipsoid.hpp"
#include "imucal/ferraris.hpp"
#include "imucal/formats.hpp"
#include "imucal/kalibr.hpp"
#include "imucal/recording_io.hpp"
#include "test_util.hpp"

using namespace imucal;
using imucal::test::bits;

namespace {

// A double with a random 52-bit mantissa in [lo, hi): needs all 17 digits to print.
double full_digits(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return u(rng);
}

ImuTkMatrices random_imu_tk(std::mt19937_64& rng, bool upper) {
  ImuTkMatrices m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != j) m.T(i, j) = (upper && i > j) ? 0.0 : full_digits(rng, -0.05, 0.05);
  m.K = Mat3::Zero();
  for (int j = 0; j < 3; ++j) m.K(j, j) = full_digits(rng, 5e-5, 7e-5) * (j == 1 ? -1.0 : 1.0);
  for (int j = 0; j < 3; ++j) m.b[j] = full_digits(rng, -500.0, 500.0);
  return m;
}

bool same_bits(const Mat3& a, const Mat3& b) {
  for (int i = 0; i < 9; ++i)
    if (bits(a.data()[i]) != bits(b.data()[i])) return false;
  return true;
}

bool same_bits(const Vec3& a, const Vec3& b) {
  for (int i = 0; i < 3; ++i)
    if (bits(a[i]) != bits(b[i])) return false;
  return true;
}

double max_rel(const Mat3& a, const Mat3& b) {
  return ((a - b).cwiseAbs().array() / b.cwiseAbs().array().max(1e-300)).maxCoeff();
}

CalibrationFile two_blocks() {
  CalibrationFile f;
  Mat3 Sa;
  Sa << 6.1e-5, 2.0e-7, -1.0e-7, 1.5e-7, 6.05e-5, 3.0e-7, -2.0e-7, 1.0e-7, 5.98e-5;
  f.accelerometer =
      CalibrationBlock{TriadCalibration{Sa, Vec3(120.5, -80.25, 300.0)}, 1.0, "gram-schmidt"};
  f.accelerometer->input_unit = "counts";
  f.accelerometer->output_unit = "g";
  Mat3 Sg;
  Sg << 0.0076, 1e-5, -2e-5, -1e-5, 0.0077, 3e-5, 2e-5, -3e-5, 0.0075;
  f.gyroscope = CalibrationBlock{TriadCalibration{Sg, Vec3(-12.0, 7.5, 3.25)}, 1.0, "ferraris"};
  f.gyroscope->g_sensitivity = Mat3::Constant(0.5);
  f.gyroscope->input_unit = "counts";
  f.gyroscope->output_unit = "deg/s";
  return f;
}

}  // namespace

// ------------------------------------------------------------------ imu_tk

TEST(FormatsImuTk, TextRoundTripIsBitExactWithSeventeenDigits) {
  std::mt19937_64 rng(18);
  for (int n = 0; n < 200; ++n) {
    const ImuTkMatrices m = random_imu_tk(rng, n % 2 == 0);
    const std::string text = format_imu_tk_matrices(m);
    auto back = parse_imu_tk_matrices(text, "t.calib");
    ASSERT_TRUE(back.ok()) << back.error().message << "\n" << text;
    EXPECT_TRUE(same_bits(back->T, m.T)) << text;
    EXPECT_TRUE(same_bits(back->K, m.K)) << text;
    EXPECT_TRUE(same_bits(back->b, m.b)) << text;
    EXPECT_EQ(format_imu_tk_matrices(*back), text);
  }
  // The numbers do need 17 significant digits: 6 (imu_tk's own save()) would not do.
  const ImuTkMatrices m = random_imu_tk(rng, false);
  char six[64];
  std::snprintf(six, sizeof six, "%.6g", m.T(0, 1));
  EXPECT_NE(std::strtod(six, nullptr), m.T(0, 1));
}

TEST(FormatsImuTk, LayoutIsEigensAsSaveWritesIt) {
  ImuTkMatrices m;
  m.T << 1, -0.5, 0.25, 0, 1, 2, 0, 0, 1;
  m.K << 2, 0, 0, 0, 3, 0, 0, 0, 4;
  m.b = Vec3(0.1, -2, 3);
  EXPECT_EQ(format_imu_tk_matrices(m),
            "   1 -0.5 0.25\n"
            "   0    1    2\n"
            "   0    0    1\n"
            "\n"
            "2 0 0\n"
            "0 3 0\n"
            "0 0 4\n"
            "\n"
            "0.1\n"
            " -2\n"
            "  3\n"
            "\n");
  // imu_tk's calibrated = T K (raw - b).
  const TriadCalibration c = imu_tk_calibration(m);
  EXPECT_EIGEN_NEAR(c.S, Mat3(m.T * m.K), 0.0);
  const Vec3 raw(1, 2, 3);
  EXPECT_EIGEN_NEAR(c.apply(raw), Vec3(m.T * m.K * (raw - m.b)), 1e-15);
}

TEST(FormatsImuTk, CalibrationRoundTripKeepsKBiasAndTheProductBitForBit) {
  // imu_tk file -> S (as imu_tk computes T*K) -> imu_tk file: K and b come back
  // bit for bit, and T*K (what imu_tk applies) too; T itself can differ from
  // the original by an ulp where two doubles give the same product.
  std::mt19937_64 rng(7);
  int t_differs = 0;
  for (int n = 0; n < 2000; ++n) {
    const ImuTkMatrices m = random_imu_tk(rng, n % 2 == 0);
    const TriadCalibration s = imu_tk_calibration(m);
    auto back = imu_tk_matrices(s);
    ASSERT_TRUE(back.ok()) << back.error().message;
    ASSERT_TRUE(same_bits(back->K, m.K));
    ASSERT_TRUE(same_bits(back->b, m.b));
    ASSERT_TRUE(same_bits(imu_tk_calibration(*back).S, s.S));
    ASSERT_EQ(back->T.diagonal(), Vec3::Ones());
    if (!same_bits(back->T, m.T)) ++t_differs;
    // and through the text file
    auto parsed = parse_imu_tk_matrices(format_imu_tk_matrices(*back), "x");
    ASSERT_TRUE(parsed.ok());
    ASSERT_TRUE(same_bits(imu_tk_calibration(*parsed).S, s.S));
  }
  std::printf("imu_tk round trip: T*K, K, b bit-exact in 2000 cases; T differs by an ulp in %d\n",
              t_differs);
  // Any S (not from imu_tk): one ulp at most, and then a fixed point.
  for (int n = 0; n < 500; ++n) {
    TriadCalibration c;
    c.S = Mat3::Identity() * 0.01 + 1e-4 * test::random_vec3(rng).asDiagonal().toDenseMatrix();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i != j) c.S(i, j) = full_digits(rng, -1e-4, 1e-4);
    c.b = test::random_vec3(rng) * 100.0;
    auto m = imu_tk_matrices(c);
    ASSERT_TRUE(m.ok());
    const TriadCalibration once = imu_tk_calibration(*m);
    EXPECT_LE(max_rel(once.S, c.S), 2.3e-16);
    EXPECT_TRUE(same_bits(once.b, c.b));
    auto again = imu_tk_matrices(once);
    ASSERT_TRUE(again.ok());
    EXPECT_TRUE(same_bits(imu_tk_calibration(*again).S, once.S));
  }
}

TEST(FormatsImuTk, KeepsTheOutputFrameOfAFullMatrix) {
  TriadCalibration c;
  c.S << 1.0, 0.02, -0.01, 0.03, 1.1, 0.05, -0.02, 0.04, 0.9;
  auto m = imu_tk_matrices(c);
  ASSERT_TRUE(m.ok());
  EXPECT_EIGEN_NEAR(imu_tk_calibration(*m).S, c.S, 1e-16);
  EXPECT_EIGEN_NEAR(m->K.diagonal(), c.S.diagonal(), 0.0);
  // A matrix that swaps axes has no unit-diagonal form.
  c.S << 0, 1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_ERROR(imu_tk_matrices(c), ErrorCode::invalid_argument, "S[0][0] = 0 is zero");
}

TEST(FormatsImuTk, AcceptsTheBiasAsOneRowAndCrlf) {
  auto m = parse_imu_tk_matrices(
      "1 0 0\r\n0 1 0\r\n0 0 1\r\n\r\n2 0 0\r\n0 2 0\r\n0 0 2\r\n\r\n1 2 3\r\n", "r.calib");
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EIGEN_NEAR(m->b, Vec3(1, 2, 3), 0.0);
  EXPECT_EIGEN_NEAR(m->K, Mat3(2.0 * Mat3::Identity()), 0.0);
}

TEST(FormatsImuTk, BadInputNamesFileLineAndColumn) {
  const std::string good = "1 0 0\n0 1 0\n0 0 1\n\n2 0 0\n0 2 0\n0 0 2\n\n1\n2\n3\n\n";
  EXPECT_TRUE(parse_imu_tk_matrices(good, "a.calib").ok());
  EXPECT_ERROR(parse_imu_tk_matrices("1 0 0\n0 1 0 7\n", "a.calib"), ErrorCode::parse,
               "a.calib:2:7: expected 3 numbers in row 2 of the misalignment matrix T");
  EXPECT_ERROR(parse_imu_tk_matrices("1 0 0\n0 1\n", "a.calib"), ErrorCode::parse,
               "a.calib:2:4: expected 3 numbers in row 2 of the misalignment matrix T");
  EXPECT_ERROR(parse_imu_tk_matrices("1 0 0\n0 1 0\n0 0 1\n\n2 x 0\n", "a.calib"), ErrorCode::parse,
               "a.calib:5:3: \"x\" is not a number (row 1 of the scale matrix K");
  EXPECT_ERROR(parse_imu_tk_matrices("1 0 0\n0 1 0\n0 0 nan\n", "a.calib"), ErrorCode::parse,
               "a.calib:3:5: \"nan\" is NaN");
  EXPECT_ERROR(parse_imu_tk_matrices("1 0 0\n0 1 0\n0 0 1\n\n2 0 0\n", "a.calib"), ErrorCode::parse,
               "a.calib:6:1: truncated: expected row 2 of the scale matrix K");
  EXPECT_ERROR(parse_imu_tk_matrices(good.substr(0, good.size() - 4), "a.calib"), ErrorCode::parse,
               "truncated: expected row 3 of the bias vector b");
  EXPECT_ERROR(parse_imu_tk_matrices("", "a.calib"), ErrorCode::parse, "a.calib:1:1: empty file");
  EXPECT_ERROR(parse_imu_tk_matrices(good + "4\n", "a.calib"), ErrorCode::parse,
               "a.calib:13:1: unexpected text after the bias vector b");
  EXPECT_ERROR(parse_imu_tk_matrices("1 0 0\n0 1 0\n0 0 1\n2 0 0\n0 2 0\n0 0 2\n1 2\n", "a.calib"),
               ErrorCode::parse, "a.calib:7:3: expected 1 number in row 1 of the bias vector b");
  EXPECT_ERROR(parse_imu_tk_matrices("1 0 0\n0 1 0\n0 0 1\n0 0 0\n0 2 0\n0 0 2\n1\n2\n3\n", "s"),
               ErrorCode::parse, "s:1:1: T * K is singular");
  // through the entry point: the block must be given
  EXPECT_ERROR(import_calibration(good, "a.calib", ImportFormat::imu_tk),
               ErrorCode::invalid_argument, "does not say which triad");
}

TEST(FormatsImuTk, ImportAndExportChooseTheBlock) {
  ImportOptions io;
  io.block = CalibrationBlockKind::gyroscope;
  auto r = import_calibration("1 0 0\n0 1 0\n0 0 1\n\n2 0 0\n0 2 0\n0 0 2\n\n1\n2\n3\n\n",
                              "g.calib", ImportFormat::imu_tk, io);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->file.gyroscope.has_value());
  EXPECT_FALSE(r->file.accelerometer.has_value());
  EXPECT_EQ(r->file.gyroscope->gravity, 1.0);
  EXPECT_TRUE(r->warnings.empty());
  io.block = CalibrationBlockKind::accelerometer;
  r = import_calibration("1 0 0\n0 1 0\n0 0 1\n\n2 0 0\n0 2 0\n0 0 2\n\n1\n2\n3\n\n", "a.calib",
                         ImportFormat::imu_tk, io);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->file.accelerometer->gravity, 9.81);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_HAS(r->warnings[0], "assumed imu_tk's default 9.81");

  const CalibrationFile f = two_blocks();
  EXPECT_ERROR(export_calibration(f, ExportFormat::imu_tk), ErrorCode::invalid_argument,
               "choose the block");
  ExportOptions eo;
  eo.block = CalibrationBlockKind::gyroscope;
  auto e = export_calibration(f, ExportFormat::imu_tk, eo);
  ASSERT_TRUE(e.ok()) << e.error().message;
  ASSERT_EQ(e->warnings.size(), 1u);
  EXPECT_HAS(e->warnings[0], "g-sensitivity is left out");
  auto back = parse_imu_tk_matrices(e->text, "g.calib");
  ASSERT_TRUE(back.ok());
  EXPECT_LE(max_rel(imu_tk_calibration(*back).S, f.gyroscope->cal.S), 2.3e-16);
  eo.block = CalibrationBlockKind::magnetometer;
  EXPECT_ERROR(export_calibration(f, ExportFormat::imu_tk, eo), ErrorCode::invalid_argument,
               "no magnetometer block");
}

// ------------------------------------------------------------------ imucal (Python)

namespace {

const char* kImucalJson = R"({
    "acc_unit": "m/s^2",
    "gyr_unit": "deg/s",
    "from_acc_unit": "a.u.",
    "from_gyr_unit": "a.u.",
    "comment": null,
    "K_a": [[200.0, 0.0, 0.0], [0.0, 210.0, 0.0], [0.0, 0.0, 205.0]],
    "R_a": [[1.0, 0.01, -0.02], [0.0, 1.0, 0.03], [0.01, 0.0, 1.0]],
    "b_a": [1.0, -2.0, 3.0],
    "K_g": [[16.0, 0.0, 0.0], [0.0, 16.5, 0.0], [0.0, 0.0, 16.25]],
    "R_g": [[1.0, 0.0, 0.01], [0.02, 1.0, 0.0], [0.0, -0.01, 1.0]],
    "K_ga": [[0.001, 0.0, 0.0], [0.0, 0.002, 0.0], [0.0, 0.0, 0.003]],
    "b_g": [0.5, -0.25, 0.125],
    "cal_type": "Ferraris",
    "_format_version": "2.0"
})";

}  // namespace

TEST(FormatsImucalJson, ReadsTheKeysAsImucalAppliesThem) {
  auto r = parse_imucal_python_json(kImucalJson, "c.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const CalibrationBlock& a = *r->file.accelerometer;
  const CalibrationBlock& g = *r->file.gyroscope;
  Mat3 Ka = Vec3(200, 210, 205).asDiagonal(), Ra;
  Ra << 1.0, 0.01, -0.02, 0.0, 1.0, 0.03, 0.01, 0.0, 1.0;
  EXPECT_EIGEN_NEAR(a.cal.S, Mat3(Ra.inverse() * Ka.inverse()), 1e-18);
  EXPECT_EIGEN_NEAR(a.cal.b, Vec3(1, -2, 3), 0.0);
  EXPECT_EQ(a.output_unit, "m/s^2");
  EXPECT_EQ(a.input_unit, "a.u.");
  EXPECT_EQ(g.output_unit, "deg/s");
  EXPECT_EQ(a.gravity, 9.81);
  EXPECT_EQ(a.method, "ferraris");
  ASSERT_TRUE(g.g_sensitivity.has_value());
  EXPECT_EIGEN_NEAR(*g.g_sensitivity, Mat3(Vec3(0.001, 0.002, 0.003).asDiagonal()), 0.0);
  // imucal: gyr = R_g^-1 K_g^-1 (raw - K_ga acc - b_g)
  Mat3 Kg = Vec3(16, 16.5, 16.25).asDiagonal(), Rg;
  Rg << 1.0, 0.0, 0.01, 0.02, 1.0, 0.0, 0.0, -0.01, 1.0;
  const Vec3 raw(100, -50, 25), acc(0.1, 0.2, 9.8);
  const GyroCalibration gc{g.cal, *g.g_sensitivity};
  EXPECT_EIGEN_NEAR(gc.apply(raw, acc),
                    Vec3(Rg.inverse() * Kg.inverse() * (raw - *g.g_sensitivity * acc - g.cal.b)),
                    1e-12);
  EXPECT_TRUE(r->warnings.empty());
}

TEST(FormatsImucalJson, WritesWhatImucalReadsAndReadsItBack) {
  auto r = parse_imucal_python_json(kImucalJson, "c.json");
  ASSERT_TRUE(r.ok());
  auto out = format_imucal_python_json(r->file);
  ASSERT_TRUE(out.ok()) << out.error().message;
  const std::string& t = out->text;
  // imucal's keys, in FerrarisCalibrationInfo.to_json()'s order
  std::size_t last = 0;
  for (const char* key :
       {"\"acc_unit\"", "\"gyr_unit\"", "\"from_acc_unit\"", "\"from_gyr_unit\"", "\"comment\"",
        "\"K_a\"", "\"R_a\"", "\"b_a\"", "\"K_g\"", "\"R_g\"", "\"K_ga\"", "\"b_g\"",
        "\"cal_type\": \"Ferraris\"", "\"_format_version\": \"2.0\""}) {
    const std::size_t at = t.find(key);
    ASSERT_NE(at, std::string::npos) << key << "\n" << t;
    EXPECT_GT(at, last) << key;
    last = at;
  }
  EXPECT_HAS(t, "    \"K_a\": [\n        [\n            200.0499");
  auto back = parse_imucal_python_json(t, "out.json");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_LE(max_rel(back->file.accelerometer->cal.S, r->file.accelerometer->cal.S), 1e-14);
  EXPECT_LE(max_rel(back->file.gyroscope->cal.S, r->file.gyroscope->cal.S), 1e-14);
  EXPECT_TRUE(same_bits(back->file.gyroscope->cal.b, r->file.gyroscope->cal.b));
  EXPECT_TRUE(same_bits(*back->file.gyroscope->g_sensitivity, *r->file.gyroscope->g_sensitivity));
  EXPECT_EQ(back->file.gyroscope->input_unit, "a.u.");
  // Both blocks are needed; a missing unit is null (with a warning).
  CalibrationFile only_acc;
  only_acc.accelerometer = r->file.accelerometer;
  EXPECT_ERROR(format_imucal_python_json(only_acc), ErrorCode::invalid_argument,
               "has no gyroscope block");
  CalibrationFile f = two_blocks();
  f.gyroscope->output_unit.clear();
  auto w = format_imucal_python_json(f);
  ASSERT_TRUE(w.ok());
  EXPECT_HAS(w->text, "\"gyr_unit\": null");
  ASSERT_EQ(w->warnings.size(), 1u);
}

TEST(FormatsImucalJson, SharedExampleAndLegacyFilesGiveTheReproducedCalibration) {
  IMUCAL_REQUIRE_DATA();
  const std::string dir = test::data_dir() + "/imucal_ferraris/";
  for (const char* f :
       {"example_cal.json", "legacy_calibration_pre_2.0.json", "annotated_session.csv"})
    if (!std::filesystem::exists(dir + f)) GTEST_SKIP() << "missing " << dir << f;
  // The calibration test_real_data_ferraris.cpp reproduces from imucal's data.
  CsvReadOptions ro;
  ro.label_column = "part";
  ro.sample_rate_hz = 204.8;
  CsvReadInfo info;
  auto rec = read_recording_csv(dir + "annotated_session.csv", ro, &info);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  auto sections = ferraris_sections_from_labels(info.label_runs, dir + "annotated_session.csv",
                                                "--parts-column");
  ASSERT_TRUE(sections.ok()) << sections.error().message;
  FerrarisOptions o;
  o.accel.gravity = kImucalFerrarisGravity_mps2;
  o.rotation_angle_rad = -2.0 * kPi;
  o.gyro_output_unit = GyroUnit::deg_per_s;
  o.rate_hz = 204.8;
  o.allow_reversed_rotation = true;
  auto ref = calibrate_ferraris(*rec, *sections, o);
  ASSERT_TRUE(ref.ok()) << ref.error().message;

  auto r = import_calibration_file(dir + "example_cal.json", ImportFormat::imucal_json);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const CalibrationBlock& a = *r->file.accelerometer;
  const CalibrationBlock& g = *r->file.gyroscope;
  const double dSa = max_rel(a.cal.S, ref->accel.calibration.S);
  const double dSg = max_rel(g.cal.S, ref->gyro.triad.S);
  const double dba = (a.cal.b - ref->accel.calibration.b).cwiseAbs().maxCoeff();
  const double dbg = (g.cal.b - ref->gyro.triad.b).cwiseAbs().maxCoeff();
  const double dK = max_rel(*g.g_sensitivity, ref->gyro.g_sensitivity);
  std::printf(
      "example_cal.json vs reproduced: rel S_a %.3g, S_g %.3g, K_ga %.3g; abs b_a %.3g, "
      "b_g %.3g\n",
      dSa, dSg, dK, dba, dbg);
  EXPECT_LT(dSa, 1e-9);
  EXPECT_LT(dSg, 1e-9);
  EXPECT_LT(dK, 1e-9);
  EXPECT_LT(dba, 1e-7);
  EXPECT_LT(dbg, 1e-7);
  EXPECT_EQ(a.input_unit, "a.u.");
  EXPECT_EQ(g.output_unit, "deg/s");
  EXPECT_TRUE(r->warnings.empty());

  // The legacy file: no _format_version, "gyro_unit"; K, R, b of its own (another sensor).
  auto l =
      import_calibration_file(dir + "legacy_calibration_pre_2.0.json", ImportFormat::imucal_json);
  ASSERT_TRUE(l.ok()) << l.error().message;
  ASSERT_EQ(l->warnings.size(), 1u);
  EXPECT_HAS(l->warnings[0], "legacy (before 2.0)");
  EXPECT_EQ(l->file.gyroscope->output_unit, "deg/s");
  EXPECT_EQ(l->file.accelerometer->output_unit, "m/s^2");
  const std::string text = test::read_file(dir + "legacy_calibration_pre_2.0.json");
  auto mat = [&](const char* key) {
    const auto v = test::json_numbers(text, key, 9);
    Mat3 m;
    for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = v[static_cast<std::size_t>(i)];
    return m;
  };
  EXPECT_EIGEN_NEAR(l->file.accelerometer->cal.S, Mat3(mat("R_a").inverse() * mat("K_a").inverse()),
                    1e-18);
  EXPECT_EIGEN_NEAR(l->file.gyroscope->cal.S, Mat3(mat("R_g").inverse() * mat("K_g").inverse()),
                    1e-16);
  EXPECT_EIGEN_NEAR(*l->file.gyroscope->g_sensitivity, mat("K_ga"), 0.0);

  // Written back, imucal's file again: the same K, R, b to rounding.
  auto w = format_imucal_python_json(r->file);
  ASSERT_TRUE(w.ok());
  const std::string orig = test::read_file(dir + "example_cal.json");
  for (const char* key : {"K_a", "R_a", "K_g", "R_g", "K_ga"}) {
    const auto x = test::json_numbers(w->text, key, 9), y = test::json_numbers(orig, key, 9);
    ASSERT_EQ(x.size(), 9u);
    for (std::size_t i = 0; i < 9; ++i)
      EXPECT_NEAR(x[i], y[i], 1e-14 * std::abs(y[i]) + 1e-17) << key;
  }
}

TEST(FormatsImucalJson, BadInputNamesTheKeyWithLineAndColumn) {
  const std::string good = kImucalJson;
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  EXPECT_ERROR(parse_imucal_python_json(replace("\"K_a\"", "\"K_x\""), "c.json"), ErrorCode::parse,
               "c.json:1:1: missing key \"K_a\"");
  EXPECT_ERROR(
      parse_imucal_python_json(replace("[[200.0, 0.0, 0.0], [0.0, 210.0, 0.0], [0.0, 0.0, 205.0]]",
                                       "[[200.0, 0.0], [0.0, 210.0]]"),
                               "c.json"),
      ErrorCode::parse, "c.json:7:12: K_a: expected 3 rows, found 2");
  EXPECT_ERROR(
      parse_imucal_python_json(replace("[0.5, -0.25, 0.125]", "[0.5, \"x\", 0.125]"), "c.json"),
      ErrorCode::parse, "c.json:13:18: b_g[1]: expected a number, found string");
  EXPECT_ERROR(parse_imucal_python_json(replace("[1.0, -2.0, 3.0]", "[1.0, -2.0]"), "c.json"),
               ErrorCode::parse, "c.json:9:12: b_a: expected 3 numbers, found 2 elements");
  EXPECT_ERROR(parse_imucal_python_json(good.substr(0, 200), "c.json"), ErrorCode::parse,
               "JSON syntax error");
  EXPECT_ERROR(parse_imucal_python_json(replace("\"2.0\"", "\"3.0\""), "c.json"),
               ErrorCode::unsupported, "c.json:15:24: _format_version: \"3.0\" is newer");
  EXPECT_ERROR(parse_imucal_python_json(replace("\"Ferraris\"", "\"Magic\""), "c.json"),
               ErrorCode::parse, "cal_type: \"Magic\" is not a calibration this library reads");
  EXPECT_ERROR(parse_imucal_python_json(replace("[0.0, 1.0, 0.03]", "[0.0, 0.0, 0.0]"), "c.json"),
               ErrorCode::parse, "R_a: matrix is singular");
  EXPECT_ERROR(parse_imucal_python_json(replace("\"m/s^2\"", "3"), "c.json"), ErrorCode::parse,
               "acc_unit: expected a string or null, found number");
  EXPECT_ERROR(parse_imucal_python_json("[1, 2]", "c.json"), ErrorCode::parse,
               "c.json:1:1: expected a JSON object");
}

// ------------------------------------------------------------------ Magneto

namespace {

const char* kMagneto =
    "Magneto 1.4 4/24/2020 \n"
    "Input .csv file? x.csv\n"
    "Combined bias vector B:\n"
    " -156.70   -52.79  -141.07\n"
    "\n"
    "Correction matrix Ainv, using Hm=   369.4:\n"
    "  1.12823  -0.01142   0.00980\n"
    " -0.01142   1.09539   0.00927\n"
    "  0.00980   0.00927   1.10625\n"
    "\n"
    "Where Hcalc = Ainv*(H-B)\n";

}  // namespace

TEST(FormatsMagneto, ReadsBAinvAndHm) {
  auto m = parse_magneto_output(kMagneto, "m.lis");
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EIGEN_NEAR(m->cal.b, Vec3(-156.70, -52.79, -141.07), 0.0);
  EXPECT_EQ(m->cal.S(1, 1), 1.09539);
  EXPECT_EQ(m->cal.S(0, 1), -0.01142);
  EXPECT_EQ(m->hm, 369.4);
  auto r = import_calibration(kMagneto, "m.lis", ImportFormat::magneto);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->file.magnetometer.has_value());
  EXPECT_EQ(r->file.magnetometer->gravity, 369.4);
  EXPECT_EQ(r->file.magnetometer->method, "magneto");
}

TEST(FormatsMagneto, BadInputNamesFileLineAndColumn) {
  const std::string good = kMagneto;
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  EXPECT_ERROR(parse_magneto_output("hello\n", "m.lis"), ErrorCode::parse,
               "m.lis:1:1: no \"Combined bias vector B\" line: not Magneto's output");
  EXPECT_ERROR(parse_magneto_output(good.substr(0, good.find(" -0.01142   1.09539")), "m.lis"),
               ErrorCode::parse, "m.lis:8:1: truncated: expected row 2 of the correction matrix");
  EXPECT_ERROR(parse_magneto_output(replace("-52.79", "abc"), "m.lis"), ErrorCode::parse,
               "m.lis:4:12: \"abc\" is not a number (the bias vector B, number 2)");
  EXPECT_ERROR(parse_magneto_output(replace("1.09539   0.00927", "1.09539"), "m.lis"),
               ErrorCode::parse,
               "m.lis:8:20: expected 3 numbers in row 2 of the correction matrix");
  EXPECT_ERROR(parse_magneto_output(replace("369.4", "x"), "m.lis"), ErrorCode::parse,
               "m.lis:6:37: Hm: \"x\" is not a number");
}

TEST(FormatsMagneto, SharedLisFilesGiveTheEllipsoidFitOfTheirPoints) {
  IMUCAL_REQUIRE_DATA();
  const std::string dir = test::data_dir() + "/icm20948_magneto/";
  for (auto [lis, csv, block] :
       {std::tuple<const char*, const char*, CalibrationBlockKind>{
            "cal_mag_1.lis", "icm_20948_cal_mag.csv", CalibrationBlockKind::magnetometer},
        {"cal_acc_1.lis", "icm_20948_cal_acc.csv", CalibrationBlockKind::accelerometer}}) {
    if (!std::filesystem::exists(dir + lis) || !std::filesystem::exists(dir + csv))
      GTEST_SKIP() << "missing " << dir << lis << " or " << csv;
    ImportOptions io;
    io.block = block;
    auto r = import_calibration_file(dir + lis, ImportFormat::magneto, io);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const CalibrationBlock& b = block == CalibrationBlockKind::magnetometer
                                    ? *r->file.magnetometer
                                    : *r->file.accelerometer;
    // The fit test_real_data_ellipsoid.cpp reproduces Magneto with.
    CsvReadOptions o;
    o.columns = {"ax", "ay", "az"};
    o.sample_rate_hz = 1.0;
    auto rec = read_recording_csv(dir + csv, o);
    ASSERT_TRUE(rec.ok()) << rec.error().message;
    auto fit = fit_ellipsoid(rec->accel, EllipsoidFitOptions::magneto(2.0));
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    const double db = (b.cal.b - fit->calibration.b).cwiseAbs().maxCoeff();
    const double dS = (b.cal.S - fit->calibration.S).cwiseAbs().maxCoeff();
    std::printf("%s: max |B - fit| = %.3g, max |Ainv - fit| = %.3g, Hm %.1f (fit %.4f)\n", lis, db,
                dS, b.gravity, fit->target);
    // every printed digit: B to 0.005, Ainv to 0.000005, Hm to 0.05
    EXPECT_LT(db, 0.005 + 1e-9);
    EXPECT_LT(dS, 0.000005 + 1e-12);
    EXPECT_NEAR(b.gravity, fit->target, 0.05 + 1e-9);
  }
}

// ------------------------------------------------------------------ Fusion

TEST(FormatsFusion, FormIsMisalignmentTimesSensitivity) {
  const CalibrationFile f = two_blocks();
  auto ff = fusion_form(f.accelerometer->cal);
  ASSERT_TRUE(ff.ok());
  EXPECT_EIGEN_NEAR(Mat3(ff->misalignment * ff->sensitivity.asDiagonal()), f.accelerometer->cal.S,
                    1e-20);
  EXPECT_EIGEN_NEAR(ff->misalignment.diagonal(), Vec3::Ones(), 0.0);
  EXPECT_EIGEN_NEAR(ff->offset, f.accelerometer->cal.b, 0.0);
  // Fusion: misalignment * ((u - offset) * sensitivity) == S (u - b)
  const Vec3 u(1000, -2000, 16000);
  EXPECT_EIGEN_NEAR(Vec3(ff->misalignment * (u - ff->offset).cwiseProduct(ff->sensitivity)),
                    f.accelerometer->cal.apply(u), 1e-15);
  CalibrationFile m = f;
  m.magnetometer = CalibrationBlock{TriadCalibration{Mat3::Identity() * 0.15, Vec3(1, 2, 3)}};
  auto t = format_fusion(m);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_HAS(t->text, "const FusionMatrix gyroscopeMisalignment = {{{1.0f, ");
  EXPECT_HAS(t->text, "const FusionVector accelerometerSensitivity = {{6.1e-05f, ");
  EXPECT_HAS(t->text, "const FusionVector accelerometerOffset = {{120.5f, -80.25f, 300.0f}};");
  EXPECT_HAS(t->text, "const FusionMatrix softIronMatrix = {{{0.15f, 0.0f, 0.0f},");
  EXPECT_HAS(t->text, "const FusionVector hardIronOffset = {{1.0f, 2.0f, 3.0f}};");
  ASSERT_EQ(t->warnings.size(), 1u);  // the g-sensitivity; deg/s and g are Fusion's units
  EXPECT_HAS(t->warnings[0], "g-sensitivity is left out");
  EXPECT_ERROR(format_fusion(CalibrationFile{}), ErrorCode::invalid_argument, "no block");
}

// ------------------------------------------------------------------ C header

TEST(FormatsCHeader, HoldsEveryBlockAsFloats) {
  CalibrationFile f = two_blocks();
  f.magnetometer = CalibrationBlock{TriadCalibration{Mat3::Identity() * 0.15, Vec3(1, 2, 3)}};
  auto h = format_c_header(f, {"cal.json", "MY_CAL_H"});
  ASSERT_TRUE(h.ok()) << h.error().message;
  for (const char* part :
       {"#ifndef MY_CAL_H",
        "static const float IMUCAL_ACCEL_S[3][3] = {{6.1e-05f, 2e-07f, -1e-07f},",
        "static const float IMUCAL_ACCEL_B[3] = {120.5f, -80.25f, 300.0f};",
        "static const float IMUCAL_GYRO_G_SENSITIVITY[3][3]", "#define IMUCAL_HAVE_MAG 1",
        "#define IMUCAL_GYRO_OUTPUT_UNIT \"deg/s\"", "/* bias, counts */",
        "static inline void imucal_gyro_apply(const float raw[3], const float accel[3], float "
        "out[3])",
        "from cal.json"})
    EXPECT_HAS(*h, part);
  CalibrationFile big;
  big.accelerometer = CalibrationBlock{TriadCalibration{Mat3::Identity(), Vec3(1e39, 0, 0)}};
  EXPECT_ERROR(format_c_header(big), ErrorCode::invalid_argument,
               "accelerometer B[0] = 1e+39 is too large for a float");
  EXPECT_ERROR(format_c_header(f, {"", "1BAD"}), ErrorCode::invalid_argument, "not a C identifier");
  // Free text cannot end a comment or a string early.
  f.accelerometer->method = "a */ b";
  f.accelerometer->output_unit = "\"g\"";
  h = format_c_header(f);
  ASSERT_TRUE(h.ok());
  EXPECT_HAS(*h, "method a * / b");
  EXPECT_HAS(*h, "#define IMUCAL_ACCEL_OUTPUT_UNIT \"\\\"g\\\"\"");
}

// ------------------------------------------------------------------ Kalibr

namespace {

NoiseModel model(const std::string& unit, double n0, double k0, double rate = 100.0) {
  NoiseModel m;
  m.unit = unit;
  m.sample_rate_hz = rate;
  m.duration_s = 7200;
  for (int i = 0; i < 3; ++i) {
    AxisNoise a;
    a.channel = unit == "deg/s" || unit == "rad/s" ? "g" + std::string(1, "xyz"[i])
                                                   : "a" + std::string(1, "xyz"[i]);
    a.white_noise.status = NoiseFigureStatus::ok;
    a.white_noise.value = n0 * (i + 1);
    a.rate_random_walk.status = NoiseFigureStatus::ok;
    a.rate_random_walk.value = k0 * (i + 1);
    a.rate_random_walk_bound = 2 * k0 * (i + 1);
    m.axes.push_back(a);
  }
  return m;
}

double yaml_value(const std::string& y, const std::string& key) {
  const std::size_t at = y.find(key + ": ");
  if (at == std::string::npos) return NAN;
  return std::strtod(y.c_str() + at + key.size() + 2, nullptr);
}

}  // namespace

TEST(FormatsKalibr, ImuYamlFromTheNoiseBlocksInSi) {
  CalibrationFile f = two_blocks();
  EXPECT_ERROR(kalibr_imu_yaml(f), ErrorCode::invalid_argument,
               "the gyroscope block has no noise model");
  f.gyroscope->noise = model("deg/s", 0.01, 0.001);
  f.accelerometer->noise = model("g", 1e-4, 1e-5);
  auto y = kalibr_imu_yaml(f, {"/imu/data", MissingRandomWalk::error});
  ASSERT_TRUE(y.ok()) << y.error().message;
  // the largest axis, converted: deg/s -> rad/s, g -> m/s^2
  EXPECT_NEAR(yaml_value(*y, "gyroscope_noise_density"), 0.03 * kRadPerDeg,
              1e-6 * 0.03 * kRadPerDeg);
  EXPECT_NEAR(yaml_value(*y, "gyroscope_random_walk"), 0.003 * kRadPerDeg,
              1e-6 * 0.003 * kRadPerDeg);
  EXPECT_NEAR(yaml_value(*y, "accelerometer_noise_density"), 3e-4 * kStandardGravity_mps2, 1e-9);
  EXPECT_NEAR(yaml_value(*y, "accelerometer_random_walk"), 3e-5 * kStandardGravity_mps2, 1e-10);
  EXPECT_HAS(*y, "rostopic: /imu/data\n");
  EXPECT_HAS(*y, "update_rate: 100");
  // The same text as the noise command's yaml of the two models.
  KalibrYamlOptions ko;
  ko.units.gyro = GyroUnit::deg_per_s;
  ko.units.accel = AccelUnit::g;
  ko.rostopic = "/imu/data";
  auto direct = kalibr_imu_yaml(*f.gyroscope->noise, *f.accelerometer->noise, ko);
  ASSERT_TRUE(direct.ok());
  EXPECT_EQ(*y, *direct);

  // A model in raw counts goes through the calibration into its output unit.
  f.gyroscope->noise = model("counts", 2.0, 0.2);
  f.gyroscope->cal.S = Mat3(Vec3(0.5, 0.25, 0.125).asDiagonal());
  f.gyroscope->cal.S(0, 2) = 0.5;
  f.gyroscope->output_unit = "rad/s";
  y = kalibr_imu_yaml(f);
  ASSERT_TRUE(y.ok()) << y.error().message;
  // axis x: sqrt(0.5^2 * 2^2 + 0.5^2 * 6^2) = sqrt(10); y: 0.25 * 4 = 1; z: 0.125 * 6
  EXPECT_NEAR(yaml_value(*y, "gyroscope_noise_density"), std::sqrt(10.0), 1e-6);
  EXPECT_NEAR(yaml_value(*y, "gyroscope_random_walk"), 0.1 * std::sqrt(10.0), 1e-7);
  f.gyroscope->output_unit = "furlong/fortnight";
  EXPECT_ERROR(kalibr_imu_yaml(f), ErrorCode::invalid_argument,
               "output unit \"furlong/fortnight\" is not rad/s or deg/s");
  f.gyroscope->noise->unit = "input unit";
  EXPECT_ERROR(kalibr_imu_yaml(f), ErrorCode::invalid_argument,
               "unit \"input unit\" cannot be converted to SI");
  // A random walk not reached: refused unless the bound is asked for.
  f.gyroscope->noise = model("rad/s", 0.01, 0.001);
  f.gyroscope->noise->axes[1].rate_random_walk = NoiseFigure{};
  f.gyroscope->noise->axes[1].rate_random_walk.note = "not reached: record longer than 9000 s";
  EXPECT_ERROR(kalibr_imu_yaml(f), ErrorCode::degenerate, "record longer than 9000 s");
  y = kalibr_imu_yaml(f, {"/imu0", MissingRandomWalk::upper_bound});
  ASSERT_TRUE(y.ok());
  EXPECT_HAS(*y, "UPPER BOUND");
  f.accelerometer.reset();
  f.gyroscope->g_sensitivity.reset();
  EXPECT_ERROR(kalibr_imu_yaml(f), ErrorCode::invalid_argument, "has no accelerometer block");
}

// ------------------------------------------------------------------ json

TEST(FormatsJson, OwnFileNormalised) {
  const CalibrationFile f = two_blocks();
  auto e = export_calibration(f, ExportFormat::json);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->text, to_json(f));
  auto back = parse_calibration_json(e->text, "x.json");
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(same_bits(back->gyroscope->cal.S, f.gyroscope->cal.S));
  EXPECT_ERROR(export_calibration(CalibrationFile{}, ExportFormat::json),
               ErrorCode::invalid_argument, "no block");
}

TEST(FormatsBadInput, EveryTruncationIsAnErrorWithFileLineColumnOrAValidFile) {
  // Every prefix of a good file (a logger or an editor cut off mid-write):
  // either still a valid file or an error "name:line:column: ...", never a crash.
  ImuTkMatrices m;
  m.T << 1, -0.0123456789012345, 0.5, 0, 1, 2.25, 0, 0, 1;
  m.K = Mat3(Vec3(6.1e-5, 6.2e-5, 5.9e-5).asDiagonal());
  m.b = Vec3(100.125, -3.5, 7.0);
  const std::string tk = format_imu_tk_matrices(m);
  const std::string py = kImucalJson;
  const std::string lis = kMagneto;
  auto located = [](const std::string& msg, const std::string& name) {
    std::size_t line = 0, col = 0;
    char rest[2] = {0, 0};
    const std::string fmt = name + ":%zu:%zu:%1c";
    return std::sscanf(msg.c_str(), fmt.c_str(), &line, &col, rest) == 3 && line >= 1 && col >= 1;
  };
  int errors = 0;
  for (std::size_t n = 0; n < tk.size(); ++n) {
    auto r = parse_imu_tk_matrices(tk.substr(0, n), "tk.calib");
    if (r.ok()) continue;
    ++errors;
    EXPECT_EQ(r.error().code, ErrorCode::parse);
    EXPECT_TRUE(located(r.error().message, "tk.calib")) << n << ": " << r.error().message;
  }
  for (std::size_t n = 0; n < py.size(); ++n) {
    auto r = parse_imucal_python_json(py.substr(0, n), "c.json");
    ASSERT_FALSE(r.ok()) << n;  // a JSON object is complete only at its last brace
    ++errors;
    EXPECT_TRUE(located(r.error().message, "c.json")) << n << ": " << r.error().message;
  }
  for (std::size_t n = 0; n < lis.size(); ++n) {
    auto r = parse_magneto_output(lis.substr(0, n), "m.lis");
    if (r.ok()) continue;
    ++errors;
    EXPECT_TRUE(located(r.error().message, "m.lis")) << n << ": " << r.error().message;
  }
  EXPECT_GT(errors, 900);
}

TEST(FormatsBlocks, NamesAndErrors) {
  EXPECT_EQ(*parse_block_kind("gyro"), CalibrationBlockKind::gyroscope);
  EXPECT_STREQ(to_string(CalibrationBlockKind::magnetometer), "magnetometer");
  EXPECT_ERROR(parse_block_kind("baro"), ErrorCode::invalid_argument,
               "one of accelerometer, gyroscope, magnetometer");
  EXPECT_ERROR(import_calibration_file("/nonexistent/x.calib", ImportFormat::magneto),
               ErrorCode::io, "/nonexistent/x.calib");
}
