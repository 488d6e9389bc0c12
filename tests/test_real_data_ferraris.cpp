// The whole-IMU Ferraris calibration on imucal's published example data
// (shared/data/imucal_ferraris, mad-lab-fau/imucal @ 8716e4c, MIT):
//  a) annotated_session.csv (raw a.u., 204.8 Hz, a "part" column labelling
//     the nine sections) -> example_cal.json, computed by imucal's
//     FerrarisCalibration() with its defaults (grav 9.81, expected angle
//     -360 deg, output deg/s): its gyroscope part K_g, R_g, b_g, K_ga.
//  b) example_ferraris_session.csv (m/s^2 and deg/s) with the sections of
//     example_ferraris_session_list.json -> the first 50 calibrated rows,
//     ferraris_example.csv (imucal's examples/basic_ferraris.py snapshot).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "imucal/ferraris.hpp"
#include "imucal/recording_io.hpp"
#include "test_util.hpp"

using namespace imucal;
using imucal::test::data_dir;
using imucal::test::json_numbers;
using imucal::test::max_rel_diff;

namespace {

Mat3 mat_of(const std::vector<double>& v) {
  Mat3 m = Mat3::Zero();
  if (v.size() != 9) return m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = v[static_cast<std::size_t>(3 * i + j)];
  return m;
}

/// imucal's FerrarisCalibration() defaults.
FerrarisOptions imucal_options(double rate_hz) {
  FerrarisOptions o;
  o.accel.gravity = kImucalFerrarisGravity_mps2;
  o.rotation_angle_rad = -2.0 * kPi;
  o.gyro_output_unit = GyroUnit::deg_per_s;
  o.rate_hz = rate_hz;
  o.allow_reversed_rotation = true;  // imucal does not check the sense of a turn
  return o;
}

}  // namespace

TEST(RealDataFerraris, ReproducesImucalExampleCalibrationGyroscope) {
  IMUCAL_REQUIRE_DATA();
  const std::string dir = data_dir() + "/imucal_ferraris/";
  if (!std::filesystem::exists(dir + "annotated_session.csv"))
    GTEST_SKIP() << "missing " << dir << "annotated_session.csv";
  CsvReadOptions ro;
  ro.label_column = "part";
  ro.sample_rate_hz = 204.8;
  CsvReadInfo info;
  auto rec = read_recording_csv(dir + "annotated_session.csv", ro, &info);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  ASSERT_EQ(rec->size(), 9414u);
  auto sections = ferraris_sections_from_labels(info.label_runs, dir + "annotated_session.csv",
                                                "--parts-column");
  ASSERT_TRUE(sections.ok()) << sections.error().message;
  auto r = calibrate_ferraris(*rec, *sections, imucal_options(204.8));
  ASSERT_TRUE(r.ok()) << r.error().message;

  const std::string json = imucal::test::read_file(dir + "example_cal.json");
  const Mat3 K_ref = mat_of(json_numbers(json, "K_g", 9)),
             R_ref = mat_of(json_numbers(json, "R_g", 9)),
             Kga_ref = mat_of(json_numbers(json, "K_ga", 9));
  const auto bv = json_numbers(json, "b_g", 3);
  ASSERT_EQ(bv.size(), 3u);
  const Vec3 b_ref(bv[0], bv[1], bv[2]);
  const double dK = max_rel_diff(Mat3(r->gyro_ferraris.k.asDiagonal()), K_ref);
  const double dR = max_rel_diff(r->gyro_ferraris.R, R_ref);
  const double db = max_rel_diff(r->gyro_ferraris.b, b_ref);
  const double dKga = max_rel_diff(r->gyro.g_sensitivity, Kga_ref);
  std::printf(
      "imucal example_cal.json gyroscope: max rel diff K_g %.3g, R_g %.3g, b_g %.3g, K_ga %.3g\n",
      dK, dR, db, dKga);
  EXPECT_LT(dK, 1e-9);
  EXPECT_LT(dR, 1e-9);
  EXPECT_LT(db, 1e-9);
  EXPECT_LT(dKga, 1e-9);
  // The accelerometer half is the six-position closed form (its own test
  // checks it against K_a, R_a, b_a as well).
  EXPECT_LT(
      max_rel_diff(Mat3(r->accel.ferraris.k.asDiagonal()), mat_of(json_numbers(json, "K_a", 9))),
      1e-9);
  // The session's turns were counter-clockwise while imucal expects -360:
  // all three calibrated axes come out reversed, which is reported.
  EXPECT_EQ(r->warnings.size(), 3u);
  for (const auto& w : r->warnings) std::printf("  warning: %s\n", w.c_str());
  // With the sense checked (the library's default), the reversed turns are an error.
  FerrarisOptions strict = imucal_options(204.8);
  strict.allow_reversed_rotation = false;
  auto s = calibrate_ferraris(*rec, *sections, strict);
  ASSERT_FALSE(s.ok());
  EXPECT_HAS(s.error().message, "x_rot section (samples ");
  EXPECT_EQ(s.error().code, ErrorCode::degenerate);
  EXPECT_HAS(s.error().message, "opposite way");
  // And with the sense it was turned (+360 deg) the calibration is imucal's
  // with the signs of R_g's rows flipped.
  strict.rotation_angle_rad = 2.0 * kPi;
  auto p = calibrate_ferraris(*rec, *sections, strict);
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_LT(max_rel_diff(p->gyro_ferraris.R, Mat3(-R_ref)), 1e-9);
  // The 1-sigma figures are small against the values themselves.
  EXPECT_GT(r->gyro_S_sigma.maxCoeff(), 0.0);
  EXPECT_LT((r->gyro_S_sigma.array() / r->gyro.triad.S.cwiseAbs().array().max(1e-3)).maxCoeff(),
            0.05);
}

TEST(RealDataFerraris, ReproducesImucalBasicFerrarisCalibratedOutput) {
  IMUCAL_REQUIRE_DATA();
  const std::string dir = data_dir() + "/imucal_ferraris/";
  for (const char* f : {"example_ferraris_session.csv", "example_ferraris_session_list.json",
                        "ferraris_example.csv"})
    if (!std::filesystem::exists(dir + f)) GTEST_SKIP() << "missing " << dir << f;
  constexpr double kRate = 102.4;
  CsvReadOptions ro;
  ro.sample_rate_hz = kRate;
  auto rec = read_recording_csv(dir + "example_ferraris_session.csv", ro);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  ASSERT_EQ(rec->size(), 10376u);
  auto sections = load_ferraris_sections(dir + "example_ferraris_session_list.json");
  ASSERT_TRUE(sections.ok()) << sections.error().message;
  auto r = calibrate_ferraris(*rec, *sections, imucal_options(kRate));
  ASSERT_TRUE(r.ok()) << r.error().message;

  ro.sample_rate_hz = 1.0;
  auto want = read_recording_csv(dir + "ferraris_example.csv", ro);
  ASSERT_TRUE(want.ok()) << want.error().message;
  ASSERT_EQ(want->size(), 50u);
  double worst_a = 0.0, worst_g = 0.0;
  for (std::size_t i = 0; i < 50; ++i) {
    const Vec3 a = r->accel.calibration.apply(rec->accel[i]);
    const Vec3 w = r->gyro.apply(rec->gyro[i], a);
    for (int k = 0; k < 3; ++k) {
      worst_a = std::max(
          worst_a, std::abs(a(k) - want->accel[i](k)) / std::max(1.0, std::abs(want->accel[i](k))));
      worst_g = std::max(
          worst_g, std::abs(w(k) - want->gyro[i](k)) / std::max(1.0, std::abs(want->gyro[i](k))));
    }
  }
  std::printf("imucal ferraris_example.csv, 50 rows: max diff accel %.3g m/s^2, gyro %.3g deg/s\n",
              worst_a, worst_g);
  EXPECT_LT(worst_a, 1e-9);
  EXPECT_LT(worst_g, 1e-9);
}

TEST(RealDataFerraris, FindsTheSectionsOfTheExampleSessionWithoutLabels) {
  IMUCAL_REQUIRE_DATA();
  const std::string dir = data_dir() + "/imucal_ferraris/";
  if (!std::filesystem::exists(dir + "example_ferraris_session.csv"))
    GTEST_SKIP() << "missing " << dir << "example_ferraris_session.csv";
  CsvReadOptions ro;
  ro.sample_rate_hz = 102.4;
  auto rec = read_recording_csv(dir + "example_ferraris_session.csv", ro);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  auto labelled = load_ferraris_sections(dir + "example_ferraris_session_list.json");
  ASSERT_TRUE(labelled.ok());
  FerrarisOptions o = imucal_options(102.4);
  o.nominal_gyro_sensitivity = kDegPerRad;  // the input is deg/s
  auto det = detect_ferraris_sections(*rec, o);
  ASSERT_TRUE(det.ok()) << det.error().message;
  for (const auto& line : det->report) std::printf("  %s\n", line.c_str());
  // Each detected section overlaps the hand-labelled one.
  for (std::size_t s = 0; s < kFerrarisSections; ++s) {
    SCOPED_TRACE(ferraris_section_name(s));
    const auto& d = det->sections.range[s];
    const auto& l = labelled->range[s];
    EXPECT_LT(std::max(d.first, l.first), std::min(d.second, l.second));
  }
  auto r = calibrate_ferraris(*rec, det->sections, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto ref = calibrate_ferraris(*rec, *labelled, o);
  ASSERT_TRUE(ref.ok());
  const Mat3 dS = r->gyro.triad.S - ref->gyro.triad.S;
  std::printf(
      "  detected vs labelled sections: max |dS_g| %.3g (|S_g| ~ %.3g), angles %.1f %.1f %.1f "
      "deg\n",
      dS.cwiseAbs().maxCoeff(), ref->gyro.triad.S.cwiseAbs().maxCoeff(),
      *r->rotations[0].nominal_angle_deg, *r->rotations[1].nominal_angle_deg,
      *r->rotations[2].nominal_angle_deg);
  EXPECT_LT(dS.cwiseAbs().maxCoeff(), 0.01 * ref->gyro.triad.S.cwiseAbs().maxCoeff());
}
