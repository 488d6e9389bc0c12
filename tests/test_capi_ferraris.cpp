// The Ferraris calibration through the C API gives what the C++ API gives, on a
// simulated session (found sections and given ones), and its errors arrive as
// statuses with the library's message.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "imucal.h"
#include "imucal/ferraris.hpp"
#include "imucal/session.hpp"
#include "imucal/sim.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

struct View {
  std::vector<double> t, a, g;
  imucal_recording_view v;
  explicit View(const Recording& r) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      t.push_back(r.t_s[i]);
      for (int k = 0; k < 3; ++k) {
        a.push_back(r.accel[i](k));
        g.push_back(r.gyro[i](k));
      }
    }
    imucal_recording_view_init(&v);
    v.count = r.size();
    v.t_s = t.data();
    v.accel = a.data();
    v.gyro = g.data();
  }
};

}  // namespace

TEST(CapiFerraris, GivesWhatTheCppApiGives) {
  SimSensor s = imucal::test::mpu6050_counts_sensor();
  s.gyro.S = Mat3::Identity() / 131.0;
  s.gyro.S(0, 1) = 2e-5;
  s.gyro.b = Vec3(30, -20, 10);
  s.gyro_noise_density = 2.0;
  auto sim = simulate(s, ferraris_poses(4.0, 2.0, 4.0, 2.0 * kPi));
  ASSERT_TRUE(sim.ok());
  auto cpp = calibrate_ferraris(sim->recording);
  ASSERT_TRUE(cpp.ok()) << cpp.error().message;

  View view(sim->recording);
  imucal_ferraris* fr = nullptr;
  ASSERT_EQ(imucal_ferraris_calibrate(&view.v, nullptr, nullptr, nullptr, &fr), IMUCAL_OK)
      << imucal_last_error_message();
  imucal_ferraris_info info;
  info.struct_size = sizeof info;
  ASSERT_EQ(imucal_ferraris_get_info(fr, &info), IMUCAL_OK);
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(info.gyro_S[i], cpp->gyro.triad.S(i / 3, i % 3));
    EXPECT_EQ(info.g_sensitivity[i], cpp->gyro.g_sensitivity(i / 3, i % 3));
    EXPECT_EQ(info.u_gyro_S[i], cpp->gyro_S_sigma(i / 3, i % 3));
  }
  EXPECT_EQ(info.sections_detected, 1);
  EXPECT_EQ(info.gyro_output_unit, IMUCAL_GYRO_RAD_PER_S);
  EXPECT_EQ(info.has_nominal_angle, 0);
  for (std::size_t k = 0; k < kFerrarisSections; ++k) {
    EXPECT_EQ(info.sections[2 * k], cpp->sections.range[k].first);
    EXPECT_EQ(info.sections[2 * k + 1], cpp->sections.range[k].second);
  }
  // The gyroscope and accelerometer calibrations and the applier with K_ga.
  imucal_calibration *acc = nullptr, *gyr = nullptr;
  ASSERT_EQ(imucal_ferraris_accel_calibration(fr, &acc), IMUCAL_OK);
  ASSERT_EQ(imucal_ferraris_gyro_calibration(fr, &gyr), IMUCAL_OK);
  double S[9], b[3];
  ASSERT_EQ(imucal_calibration_get(gyr, S, b), IMUCAL_OK);
  EXPECT_EQ(b[1], cpp->gyro.triad.b(1));
  double raw_a[3], cal_a[3], raw_g[3], w[3];
  const std::size_t i = sim->spins[0].begin + 50;
  for (int k = 0; k < 3; ++k) {
    raw_a[k] = sim->recording.accel[i](k);
    raw_g[k] = sim->recording.gyro[i](k);
  }
  ASSERT_EQ(imucal_calibration_apply(acc, raw_a, cal_a), IMUCAL_OK);
  ASSERT_EQ(imucal_ferraris_apply_gyro(fr, raw_g, cal_a, w), IMUCAL_OK);
  const Vec3 want = cpp->gyro.apply(sim->recording.gyro[i],
                                    cpp->accel.calibration.apply(sim->recording.accel[i]));
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(w[k], want(k));
  size_t n = 99;
  ASSERT_EQ(imucal_ferraris_warning_count(fr, &n), IMUCAL_OK);
  EXPECT_EQ(n, cpp->warnings.size() + cpp->accel.warnings.size());
  imucal_calibration_destroy(acc);
  imucal_calibration_destroy(gyr);

  // Given sections: a turn too short to integrate is an error with the library's message.
  size_t sec[18];
  std::memcpy(sec, info.sections, sizeof sec);
  sec[2 * 7 + 1] = sec[2 * 7] + 2;
  imucal_ferraris* bad = nullptr;
  EXPECT_EQ(imucal_ferraris_calibrate(&view.v, sec, nullptr, nullptr, &bad), IMUCAL_ERR_DEGENERATE);
  EXPECT_HAS(std::string(imucal_last_error_message()), "y_rot section")
      << imucal_last_error_message();
  EXPECT_EQ(bad, nullptr);
  imucal_ferraris_destroy(fr);

  // A section list file.
  const std::string path = imucal::test::write_tmp(
      "capi_sections.json",
      R"({"x_p":{"start":1,"end":2},"x_a":{"start":3,"end":4},"y_p":{"start":5,"end":6},"y_a":{"start":7,"end":8},)"
      R"("z_p":{"start":9,"end":10},"z_a":{"start":11,"end":12},"x_rot":{"start":13,"end":14},"y_rot":{"start":15,"end":16},"z_rot":{"start":17,"end":18}})");
  ASSERT_EQ(imucal_ferraris_load_sections(path.c_str(), sec), IMUCAL_OK)
      << imucal_last_error_message();
  for (std::size_t k = 0; k < 18; ++k) EXPECT_EQ(sec[k], k + 1);
}

TEST(CapiFerraris, TheSessionGivesTheGyroscope) {
  SimSensor s = imucal::test::mpu6050_counts_sensor();
  s.gyro.S = Mat3::Identity() / 131.0;
  s.gyro.b = Vec3(30, -20, 10);
  s.gyro_noise_density = 0.65;
  SimOptions so;
  so.seed = 4;
  auto sim = simulate(s, ferraris_poses(6.0, 2.0, 4.0, 2.0 * kPi), so);
  ASSERT_TRUE(sim.ok());
  imucal_pose_monitor_options mo;
  imucal_pose_monitor_options_init(&mo);
  imucal_session_options o;
  imucal_session_options_init(&o);
  o.method = IMUCAL_SESSION_FERRARIS;
  o.input_gravity = imucal::test::kMpu6050LsbPerG;
  imucal_session_turn_options t;
  imucal_session_turn_options_init(&t);
  t.gyro_units_per_dps = 131.0;
  t.gyro_output_unit = IMUCAL_GYRO_DEG_PER_S;
  // the still thresholds in counts, as SessionOptions::set_units() sets them
  SessionOptions ref;
  ref.set_units(imucal::test::kMpu6050LsbPerG, 131.0);
  mo.still_accel_variance = ref.monitor.still.accel_variance;
  mo.still_gyro_variance = ref.monitor.still.gyro_variance;
  o.monitor = &mo;
  imucal_session* ses = nullptr;
  ASSERT_EQ(imucal_session_create_with_turns(&o, &t, &ses), IMUCAL_OK)
      << imucal_last_error_message();
  for (std::size_t i = 0; i < sim->recording.size(); ++i) {
    const Vec3& a = sim->recording.accel[i];
    const Vec3& g = sim->recording.gyro[i];
    const double av[3] = {a.x(), a.y(), a.z()}, gv[3] = {g.x(), g.y(), g.z()};
    int state = -1;
    ASSERT_EQ(imucal_session_push(ses, sim->recording.t_s[i], av, gv, &state), IMUCAL_OK);
    imucal_session_event ev;
    ev.struct_size = sizeof ev;
    int has = 1;
    while (imucal_session_poll(ses, &ev, &has) == IMUCAL_OK && has) {
    }
  }
  imucal_calibration* gyr = nullptr;
  double K[9];
  ASSERT_EQ(imucal_session_gyro_calibration(ses, &gyr, K), IMUCAL_OK)
      << imucal_last_error_message();
  double S[9], b[3];
  ASSERT_EQ(imucal_calibration_get(gyr, S, b), IMUCAL_OK);
  EXPECT_NEAR(S[0] * 131.0, 1.0, 2e-3);  // deg/s per count
  EXPECT_NEAR(S[4] * 131.0, 1.0, 2e-3);
  EXPECT_NEAR(b[0], 30.0, 0.5);
  imucal_calibration_destroy(gyr);
  imucal_session_destroy(ses);
}
