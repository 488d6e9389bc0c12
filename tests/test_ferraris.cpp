// The whole-IMU Ferraris calibration on simulated sessions: recovery of a
// known gyroscope (scale, misalignment, bias, g-sensitivity) within the
// stated 1-sigma, the automatic sections (also on raw unsigned counts and
// with a turn made in four parts), and every error a session can have.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "imucal/ferraris.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/sim.hpp"
#include "test_util.hpp"

using namespace imucal;

namespace {

/// A gyroscope with 1-3 % scale errors, axes up to 2 deg off, a bias and a
/// g-sensitivity, in raw counts of 131 per deg/s; the MPU-6050 counts
/// accelerometer of the other tests. Calibrated gyro output: deg/s.
SimSensor gyro_sensor(std::uint64_t seed, double gyro_noise_density = 0.02 * 131.0) {
  SimSensor s = imucal::test::mpu6050_counts_sensor();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat3 A;  // raw = A omega_dps + b
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      A(i, j) = 131.0 * (i == j ? 1.0 + 0.03 * u(rng) : std::tan(2.0 * kRadPerDeg * u(rng)));
  s.gyro.S = A.inverse();
  s.gyro.b = Vec3(2.0 * 131.0 * u(rng), 2.0 * 131.0 * u(rng), 2.0 * 131.0 * u(rng));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s.gyro_g_sensitivity(i, j) = 0.05 * 131.0 * u(rng);  // 0.05 dps/g
  s.gyro_noise_density = gyro_noise_density;
  return s;
}

/// The nine sections from the simulator's ground truth: the first still of
/// each of the six poses, and the spins with a margin of still samples.
FerrarisSections truth_sections(const SimResult& sim) {
  FerrarisSections s;
  for (const auto& iv : sim.still)
    if (iv.pose < 6 && s.range[iv.pose].second == 0) s.range[iv.pose] = {iv.begin, iv.end};
  for (std::size_t k = 0; k < 3 && k < sim.spins.size(); ++k)
    s.range[6 + k] = {sim.spins[k].begin - 10, sim.spins[k].end + 10};
  return s;
}

FerrarisOptions deg_options() {
  FerrarisOptions o;
  o.gyro_output_unit = GyroUnit::deg_per_s;         // the simulator's calibrated unit
  o.nominal_gyro_sensitivity = 131.0 * kDegPerRad;  // counts per rad/s
  return o;
}

Result<SimResult> session(const SimSensor& s, std::uint64_t seed, double angle = 2.0 * kPi,
                          SimOptions so = {}) {
  so.seed = seed;
  so.rate_hz = 100.0;
  return simulate(s, ferraris_poses(4.0, 2.0, 4.0, angle), so);
}

}  // namespace

TEST(Ferraris, RecoversAKnownGyroscopeWithinItsStatedSigma) {
  // Monte Carlo: the errors of S_g, b_g and K_ga divided by their stated
  // 1-sigma have an RMS near 1 (the figures are neither optimistic nor
  // pessimistic).
  double z2_S = 0.0, z2_b = 0.0, z2_K = 0.0;
  int nS = 0, nb = 0, nK = 0;
  // For the README table: scale (diagonal, ppm) and cross-axis (off-diagonal
  // relative to its column's diagonal, deg) errors and stated 1-sigma.
  double e2_scale = 0.0, s2_scale = 0.0, e2_cross = 0.0, s2_cross = 0.0;
  int n_scale = 0, n_cross = 0;
  for (std::uint64_t trial = 1; trial <= 40; ++trial) {
    const SimSensor s = gyro_sensor(trial);
    auto sim = session(s, trial);
    ASSERT_TRUE(sim.ok()) << sim.error().message;
    auto r = calibrate_ferraris(sim->recording, truth_sections(*sim), deg_options());
    ASSERT_TRUE(r.ok()) << r.error().message;
    for (int i = 0; i < 3; ++i) {
      z2_b += std::pow((r->gyro.triad.b(i) - s.gyro.b(i)) / r->gyro_bias_sigma(i), 2);
      ++nb;
      for (int j = 0; j < 3; ++j) {
        z2_S += std::pow((r->gyro.triad.S(i, j) - s.gyro.S(i, j)) / r->gyro_S_sigma(i, j), 2);
        z2_K += std::pow((r->gyro.g_sensitivity(i, j) - s.gyro_g_sensitivity(i, j)) /
                             r->g_sensitivity_sigma(i, j),
                         2);
        ++nS;
        ++nK;
        const double d = s.gyro.S(j, j);
        const double e = (r->gyro.triad.S(i, j) - s.gyro.S(i, j)) / d,
                     u = r->gyro_S_sigma(i, j) / d;
        if (i == j) {
          e2_scale += e * e * 1e12;
          s2_scale += u * u * 1e12;
          ++n_scale;
        } else {
          e2_cross += e * e * kDegPerRad * kDegPerRad;
          s2_cross += u * u * kDegPerRad * kDegPerRad;
          ++n_cross;
        }
      }
    }
    if (trial == 1) {
      // One sensor in detail: S_g to a few 1e-4 relative.
      EXPECT_LT(((r->gyro.triad.S - s.gyro.S).cwiseAbs().array() / s.gyro.S.cwiseAbs().maxCoeff())
                    .maxCoeff(),
                1e-3);
      EXPECT_TRUE(r->warnings.empty()) << r->warnings.front();
    }
  }
  const double zS = std::sqrt(z2_S / nS), zb = std::sqrt(z2_b / nb), zK = std::sqrt(z2_K / nK);
  std::printf("Ferraris gyroscope, 40 sensors: RMS z of S_g %.2f, b_g %.2f, K_ga %.2f\n", zS, zb,
              zK);
  std::printf(
      "  scale: RMS error %.1f ppm, RMS stated 1-sigma %.1f ppm; cross-axis: RMS error %.5f deg, "
      "stated %.5f deg\n",
      std::sqrt(e2_scale / n_scale), std::sqrt(s2_scale / n_scale), std::sqrt(e2_cross / n_cross),
      std::sqrt(s2_cross / n_cross));
  EXPECT_GT(zS, 0.6);
  EXPECT_LT(zS, 1.4);
  EXPECT_GT(zb, 0.7);
  EXPECT_LT(zb, 1.3);
  EXPECT_GT(zK, 0.7);
  EXPECT_LT(zK, 1.3);
}

TEST(Ferraris, TimestampsAndRateIntegrateAlikeOnEvenSampling) {
  const SimSensor s = gyro_sensor(7);
  auto sim = session(s, 7);
  ASSERT_TRUE(sim.ok());
  FerrarisOptions o = deg_options();
  auto a = calibrate_ferraris(sim->recording, truth_sections(*sim), o);
  o.rate_hz = 100.0;
  auto b = calibrate_ferraris(sim->recording, truth_sections(*sim), o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EIGEN_NEAR(a->gyro.triad.S, b->gyro.triad.S, 1e-12);
  // With timestamps the jitter of a real clock is followed; a wrong --rate is not.
  o.rate_hz = 102.4;
  auto c = calibrate_ferraris(sim->recording, truth_sections(*sim), o);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->gyro.triad.S(0, 0) / a->gyro.triad.S(0, 0), 102.4 / 100.0, 1e-9);
}

TEST(Ferraris, RadiansPerSecondIsTheDefaultOutput) {
  const SimSensor s = gyro_sensor(3);
  auto sim = session(s, 3);
  ASSERT_TRUE(sim.ok());
  FerrarisOptions o;
  auto r = calibrate_ferraris(sim->recording, truth_sections(*sim), o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->gyro_output_unit, GyroUnit::rad_per_s);
  EXPECT_LT(((r->gyro.triad.S - s.gyro.S * kRadPerDeg).cwiseAbs().maxCoeff()) /
                (s.gyro.S * kRadPerDeg).cwiseAbs().maxCoeff(),
            1e-3);
  EXPECT_STREQ(to_string(GyroUnit::rad_per_s), "rad/s");
  EXPECT_STREQ(to_string(GyroUnit::deg_per_s), "deg/s");
}

TEST(Ferraris, FindsTheSectionsWithoutLabels) {
  const SimSensor s = gyro_sensor(11);
  auto sim = session(s, 11);
  ASSERT_TRUE(sim.ok());
  auto r = calibrate_ferraris(sim->recording, deg_options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->sections_detected);
  for (std::size_t k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    // The rotation section holds the whole spin.
    EXPECT_LE(r->sections.range[6 + k].first, sim->spins[k].begin);
    EXPECT_GE(r->sections.range[6 + k].second, sim->spins[k].end);
    ASSERT_TRUE(r->rotations[k].nominal_angle_deg.has_value());
    EXPECT_NEAR(*r->rotations[k].nominal_angle_deg, 360.0, 12.0);
  }
  EXPECT_LT(
      ((r->gyro.triad.S - s.gyro.S).cwiseAbs().array() / s.gyro.S.cwiseAbs().maxCoeff()).maxCoeff(),
      2e-3);
}

TEST(Ferraris, FindsTheSectionsOfARawUnsignedCountSession) {
  std::mt19937_64 rng(5);
  SimSensor s = unsigned_counts_sensor(rng);  // zero at 32768, about 8 g away
  s.gyro_noise_density = 0.02 * 131.0;
  s.accel_noise_density = 400e-6 * kUnsignedCountsPerG;
  auto sim = session(s, 5);
  ASSERT_TRUE(sim.ok());
  FerrarisOptions o = deg_options();
  auto r = calibrate_ferraris(sim->recording, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(
      ((r->gyro.triad.S - s.gyro.S).cwiseAbs().array() / s.gyro.S.cwiseAbs().maxCoeff()).maxCoeff(),
      2e-3);
  EXPECT_LT((r->accel.calibration.b - s.accel.b).cwiseAbs().maxCoeff(), 5.0);  // counts
}

TEST(Ferraris, MergesATurnMadeInFourParts) {
  // The x turn in four quarter turns with a pause after each (as the
  // operator of imucal's example session did).
  const SimSensor s = gyro_sensor(13);
  std::vector<SimPose> poses = six_position_poses(4.0, 2.0);
  Mat3 R = pose_axis_up(0, +1);
  for (int q = 0; q < 4; ++q) {
    SimPose p{R, q == 0 ? 4.0 : 0.0, 0.0};
    p.spin_axis_housing = Vec3::UnitX();
    p.spin_angle_rad = kPi / 2.0;
    p.spin_s = 1.0;
    p.still_after_spin_s = q == 3 ? 4.0 : 1.5;
    poses.push_back(p);
    R = R * Eigen::AngleAxisd(kPi / 2.0, Vec3::UnitX()).toRotationMatrix();
  }
  poses.back().move_s = 2.0;
  for (int axis = 1; axis < 3; ++axis) {
    SimPose p{pose_axis_up(axis, +1), 4.0, 2.0};
    p.spin_axis_housing = Vec3::Unit(axis);
    p.spin_angle_rad = 2.0 * kPi;
    p.spin_s = 4.0;
    p.still_after_spin_s = 4.0;
    poses.push_back(p);
  }
  SimOptions so;
  so.seed = 13;
  auto sim = simulate(s, poses, so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  auto det = detect_ferraris_sections(sim->recording, deg_options());
  ASSERT_TRUE(det.ok()) << det.error().message;
  EXPECT_HAS(det->report[6], "4 parts");
  EXPECT_LE(det->sections.range[6].first, sim->spins[0].begin);
  EXPECT_GE(det->sections.range[6].second, sim->spins[3].end);
  auto r = calibrate_ferraris(sim->recording, det->sections, deg_options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(*r->rotations[0].nominal_angle_deg, 360.0, 12.0);
}

TEST(Ferraris, AMissingTurnIsNamed) {
  const SimSensor s = gyro_sensor(17);
  std::vector<SimPose> poses = ferraris_poses(4.0, 2.0, 4.0, 2.0 * kPi);
  poses.back().spin_angle_rad = 0.0;  // no z turn
  auto sim = simulate(s, poses);
  ASSERT_TRUE(sim.ok());
  auto r = calibrate_ferraris(sim->recording, deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "no turn about z");
}

TEST(Ferraris, ATurnAboutTheWrongAxisIsNamed) {
  const SimSensor s = gyro_sensor(19);
  std::vector<SimPose> poses = ferraris_poses(4.0, 2.0, 4.0, 2.0 * kPi);
  poses[6].spin_axis_housing = Vec3::UnitY();  // with +X up, turned about y
  auto sim = simulate(s, poses);
  ASSERT_TRUE(sim.ok());
  FerrarisSections sec = truth_sections(*sim);
  auto r = calibrate_ferraris(sim->recording, sec, deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "x_rot section");
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "mostly about y");
  // Without labels there is then no turn about x.
  auto d = calibrate_ferraris(sim->recording, deg_options());
  ASSERT_FALSE(d.ok());
  EXPECT_HAS(d.error().message, "no turn about x");
  EXPECT_EQ(d.error().code, ErrorCode::degenerate);
}

TEST(Ferraris, ATurnShortOfTheAngleSaysHowFarItTurned) {
  const SimSensor s = gyro_sensor(23);
  std::vector<SimPose> poses = ferraris_poses(4.0, 2.0, 4.0, 2.0 * kPi);
  poses[8].spin_angle_rad = 1.5 * kPi;  // z turned 270 deg
  auto sim = simulate(s, poses);
  ASSERT_TRUE(sim.ok());
  auto r = calibrate_ferraris(sim->recording, truth_sections(*sim), deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "z_rot section");
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "measures 27");
  // Without a nominal sensitivity: compared with the other turns.
  FerrarisOptions o = deg_options();
  o.nominal_gyro_sensitivity = 0.0;
  auto q = calibrate_ferraris(sim->recording, truth_sections(*sim), o);
  ASSERT_FALSE(q.ok());
  EXPECT_HAS(q.error().message, "turns only 7");
  EXPECT_EQ(q.error().code, ErrorCode::degenerate);
}

TEST(Ferraris, AReversedTurnIsAnErrorUnlessAllowed) {
  const SimSensor s = gyro_sensor(29);
  auto sim = session(s, 29, -2.0 * kPi);
  ASSERT_TRUE(sim.ok());
  auto r = calibrate_ferraris(sim->recording, truth_sections(*sim), deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "opposite way to the expected 360.0 deg");
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  FerrarisOptions o = deg_options();
  o.rotation_angle_rad = -2.0 * kPi;  // said how it was turned: fine
  auto ok = calibrate_ferraris(sim->recording, truth_sections(*sim), o);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_LT((ok->gyro.triad.S - s.gyro.S).cwiseAbs().maxCoeff(),
            1e-3 * s.gyro.S.cwiseAbs().maxCoeff());
  o = deg_options();
  o.allow_reversed_rotation = true;
  auto rev = calibrate_ferraris(sim->recording, truth_sections(*sim), o);
  ASSERT_TRUE(rev.ok());
  EXPECT_EQ(rev->warnings.size(), 3u);
  EXPECT_LT(rev->gyro_ferraris.R(0, 0), 0.0);
}

TEST(Ferraris, LostSamplesInsideATurnAreAnError) {
  const SimSensor s = gyro_sensor(31);
  auto base = session(s, 31);
  ASSERT_TRUE(base.ok());
  const std::size_t mid = (base->spins[1].begin + base->spins[1].end) / 2;
  SimOptions so;
  so.drop_ranges = {{mid, mid + 20}};
  auto sim = session(s, 31, 2.0 * kPi, so);
  ASSERT_TRUE(sim.ok());
  auto r = calibrate_ferraris(sim->recording, truth_sections(*sim), deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "y_rot section");
  EXPECT_EQ(r.error().code, ErrorCode::degenerate);
  EXPECT_HAS(r.error().message, "timestamp gap of 0.210 s before sample " + std::to_string(mid));
}

TEST(Ferraris, SaturationTooFewSamplesAndBadSectionsAreErrors) {
  const SimSensor s = gyro_sensor(37);
  auto sim = session(s, 37);
  ASSERT_TRUE(sim.ok());
  FerrarisSections sec = truth_sections(*sim);
  FerrarisOptions o = deg_options();
  o.gyro_full_scale = 131.0 * 100.0;  // the turns peak near 170 deg/s
  auto r = calibrate_ferraris(sim->recording, sec, o);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "saturated at sample");

  FerrarisSections two = sec;
  two.range[7] = {sec.range[7].first, sec.range[7].first + 2};
  r = calibrate_ferraris(sim->recording, two, deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "has 2 sample(s): a turn needs at least 3");

  FerrarisSections beyond = sec;
  beyond.range[0] = {0, sim->recording.size() + 1};
  r = calibrate_ferraris(sim->recording, beyond, deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(r.error().message, "x_p section");

  FerrarisSections empty = sec;
  empty.range[5] = {10, 10};
  r = calibrate_ferraris(sim->recording, empty, deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "z_a section [10, 10) is empty");

  Recording no_gyro = sim->recording;
  no_gyro.gyro.clear();
  r = calibrate_ferraris(no_gyro, sec, deg_options());
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, "no gyroscope");

  o = deg_options();
  o.rotation_angle_rad = 0.0;
  r = calibrate_ferraris(sim->recording, sec, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_argument);
}

TEST(Ferraris, SectionListsParseAsImucalWritesThem) {
  const std::string good =
      R"({"x_p":{"start":540,"end":1271},"x_a":{"start":1620,"end":2361},"y_p":{"start":2814,"end":3298},)"
      R"("y_a":{"start":3740,"end":4152},"z_p":{"start":4522,"end":4975},"z_a":{"start":5376,"end":5983},)"
      R"("x_rot":{"start":6770,"end":7093},"y_rot":{"start":8081,"end":8405},"z_rot":{"start":9205,"end":9512}})";
  auto s = parse_ferraris_sections_json(good, "list.json");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->range[0], SampleRange(540, 1271));
  EXPECT_EQ(s->range[8], SampleRange(9205, 9512));
  EXPECT_STREQ(ferraris_section_name(6), "x_rot");
  EXPECT_STREQ(ferraris_section_name(9), "?");

  struct Case {
    std::string text, expect;
  };
  const std::string tail = good.substr(good.find(",\"x_a\""));
  const Case cases[] = {
      {"[1, 2]", "list.json:1:1: expected an object of the nine sections"},
      {R"({"x_p":{"start":1,"end":2}})", "missing section(s) x_a, y_p"},
      {R"({"q_p":{"start":1,"end":2}})", "q_p: unknown section"},
      {"{\"x_p\":{\"start\":5,\"end\":5}" + tail, "\"end\" 5 is not after \"start\" 5"},
      {"{\"x_p\":{\"start\":-5,\"end\":5}" + tail, "x_p.start: expected a sample index"},
      {"{\"x_p\":{\"end\":5}" + tail, "missing \"start\""},
      {"{\"x_p\":{\"start\":1,\"end\":5},\"x_p\":{\"start\":1,\"end\":5}" + tail,
       "section \"x_p\" is given twice"},
      {"{\"x_p\":\n  [1, 5]" + tail, "list.json:2:3: x_p: expected {\"start\": i, \"end\": j}"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    auto r = parse_ferraris_sections_json(c.text, "list.json");
    ASSERT_FALSE(r.ok());
    EXPECT_HAS(r.error().message, c.expect);
    EXPECT_EQ(r.error().code, ErrorCode::parse);
  }
}

TEST(Ferraris, LabelRunsGiveTheSections) {
  std::vector<LabelRun> runs;
  const char* names[] = {"x_a", "x_p", "y_p", "y_a", "z_p", "z_a", "x_rot", "y_rot", "z_rot"};
  std::size_t row = 0;
  for (const char* n : names) {
    runs.push_back({n, row, row + 100, row + 2});
    row += 100;
  }
  runs.insert(runs.begin() + 3, LabelRun{"idle", 0, 0, 7});  // other labels are ignored
  auto s = ferraris_sections_from_labels(runs, "a.csv", "--parts-column");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->range[0], SampleRange(100, 200));  // x_p
  EXPECT_EQ(s->range[1], SampleRange(0, 100));    // x_a
  runs.push_back({"x_p", 900, 950, 903});
  auto split = ferraris_sections_from_labels(runs, "a.csv", "--parts-column");
  ASSERT_FALSE(split.ok());
  EXPECT_HAS(split.error().message, "a.csv: --parts-column: the label x_p is split");
  EXPECT_EQ(split.error().code, ErrorCode::invalid_argument);
  runs.erase(runs.begin() + 4, runs.end());
  auto missing = ferraris_sections_from_labels(runs, "a.csv", "--parts-column");
  ASSERT_FALSE(missing.ok());
  EXPECT_HAS(missing.error().message, "no rows labelled y_a, z_p");
  EXPECT_EQ(missing.error().code, ErrorCode::invalid_argument);
}

TEST(Ferraris, SimulatedSpinsHaveTheirGroundTruth) {
  SimSensor s;
  s.gyro.S = Mat3::Identity();
  auto sim = simulate(s, ferraris_poses(1.0, 1.0, 2.0, 2.0 * kPi));
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  ASSERT_EQ(sim->spins.size(), 3u);
  EXPECT_EQ(sim->still.size(), 12u);  // six poses, and one before and after each spin
  for (std::size_t k = 0; k < 3; ++k) {
    Vec3 integral = Vec3::Zero();
    for (std::size_t i = sim->spins[k].begin; i < sim->spins[k].end; ++i)
      integral += sim->recording.gyro[i] / 100.0;
    EXPECT_EIGEN_NEAR(integral, Vec3(Vec3::Unit(static_cast<int>(k)) * 360.0), 1e-6);
    EXPECT_EIGEN_NEAR(sim->spins[k].axis_sensor, Vec3(Vec3::Unit(static_cast<int>(k))), 1e-12);
  }
  // A full turn ends where it began: the accelerometer after equals before.
  EXPECT_EIGEN_NEAR(sim->still[7].specific_force, sim->still[6].specific_force, 1e-12);
}

TEST(Ferraris, TheCsvReaderCollectsLabelRuns) {
  const std::string text =
      "# "
      "boot\npart,t,ax,ay,az\n\"x_p\",0,1,0,0\nx_p,0.01,1,0,0\n\nx_a,0.02,-1,0,0\nX_P,0.03,1,0,"
      "0\nx_a,0.04";
  CsvReadOptions ro;
  ro.label_column = " PART ";
  CsvReadInfo info;
  auto rec = parse_recording_csv(text, "l.csv", ro, &info);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  EXPECT_EQ(rec->size(), 4u);  // the cut-off last line is dropped, and its label with it
  ASSERT_EQ(info.label_runs.size(), 3u);
  EXPECT_EQ(info.label_runs[0].label, "x_p");
  EXPECT_EQ(info.label_runs[0].begin, 0u);
  EXPECT_EQ(info.label_runs[0].end, 2u);
  EXPECT_EQ(info.label_runs[0].line, 3u);
  EXPECT_EQ(info.label_runs[1].label, "x_a");
  EXPECT_EQ(info.label_runs[1].line, 6u);
  EXPECT_EQ(info.label_runs[2].label, "X_P");  // labels are case-sensitive
  ro.label_column = "section";
  auto bad = parse_recording_csv(text, "l.csv", ro, &info);
  ASSERT_FALSE(bad.ok());
  EXPECT_HAS(bad.error().message, "l.csv:2:1: no column \"section\" for the labels");
  EXPECT_EQ(bad.error().code, ErrorCode::parse);
}
