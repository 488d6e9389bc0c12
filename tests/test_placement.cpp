// Tests of the placement model and check (include/imucal/placement.hpp):
// suites PlacementModel, PlacementCheck.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "imucal/placement.hpp"
#include "imucal/pose_monitor.hpp"
#include "imucal/sim.hpp"
#include "memory_probe.hpp"
#include "test_util.hpp"

namespace imucal {
namespace {

constexpr double kDeg = kRadPerDeg;
constexpr double kHundredthDeg = 0.01 * kRadPerDeg;

double angle(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

/// The source tree, from this file's path (tests/test_placement.cpp).
std::string source_dir() {
  const std::string f = __FILE__;
  const std::size_t p = f.rfind("/tests/");
  return p == std::string::npos ? std::string("..") : f.substr(0, p);
}

std::string lower_body_path() { return source_dir() + "/examples/placement/lower_body.json"; }

const char* const kSmallModel = R"({
  "format": "imucal-placement",
  "version": 1,
  "sensors": {
    "thigh_l": {"up": [1, 0, 0], "tolerance_deg": 10},
    "shank_l": {"up": [1, 0, 0], "tolerance_deg": 8}
  },
  "joints": {
    "knee_l": {"sensors": ["thigh_l", "shank_l"], "inclination_deg": 0, "tolerance_deg": 5}
  }
}
)";

/// kSmallModel with `from` replaced by `to` (which must occur once).
std::string small_with(const std::string& from, const std::string& to) {
  std::string s = kSmallModel;
  const std::size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

std::string parse_error(const std::string& text) {
  auto m = parse_placement_model(text, "m.json");
  EXPECT_FALSE(m.ok()) << text;
  if (m.ok()) return {};
  EXPECT_EQ(m.error().code, text.find("\"version\": 2") != std::string::npos
                                ? ErrorCode::unsupported
                                : ErrorCode::parse);
  return m.error().message;
}

// ------------------------------------------------------------------ model file

TEST(PlacementModel, LowerBodyExampleParses) {
  auto m = load_placement_model(lower_body_path());
  ASSERT_TRUE(m.ok()) << m.error().message;
  ASSERT_EQ(m->sensors.size(), 7u);
  const char* names[7] = {"pelvis", "thigh_l", "shank_l", "foot_l", "thigh_r", "shank_r", "foot_r"};
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(m->sensors[static_cast<std::size_t>(i)].name, names[i]);  // file order kept
    EXPECT_NEAR(m->sensors[static_cast<std::size_t>(i)].required_up.norm(), 1.0, 1e-15);
    EXPECT_FALSE(m->sensors[static_cast<std::size_t>(i)].description.empty());
  }
  EXPECT_EQ(m->sensors[1].required_up, Vec3(1, 0, 0));
  EXPECT_NEAR(m->find_sensor("pelvis")->tolerance_rad, 15 * kDeg, 1e-15);
  EXPECT_NEAR(m->find_sensor("shank_r")->tolerance_rad, 8 * kDeg, 1e-15);
  ASSERT_EQ(m->joints.size(), 6u);
  const PlacementJoint* hip = m->find_joint("hip_l");
  ASSERT_NE(hip, nullptr);
  EXPECT_EQ(hip->sensor_a, "pelvis");
  EXPECT_EQ(hip->sensor_b, "thigh_l");
  // No "inclination_deg": the angle between the required up directions (~15 deg).
  EXPECT_NEAR(hip->inclination_rad, 15 * kDeg, 0.05 * kDeg);
  EXPECT_EQ(m->find_joint("knee_r")->inclination_rad, 0.0);
  EXPECT_NEAR(m->find_joint("ankle_l")->inclination_rad, 110 * kDeg, 1e-15);
  EXPECT_EQ(m->find_joint("nope"), nullptr);
  EXPECT_FALSE(m->posture.empty());
  EXPECT_TRUE(m->validate().ok()) << m->validate().error().message;
  EXPECT_TRUE(PlacementCheck::create(*m).ok());
}

TEST(PlacementModel, SmallModelAndDefaultTolerance) {
  auto m = parse_placement_model(kSmallModel, "m.json");
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->sensors.size(), 2u);
  EXPECT_NEAR(m->joints[0].tolerance_rad, 5 * kDeg, 1e-15);
  std::string t = small_with("\"version\": 1,", "\"version\": 1, \"default_tolerance_deg\": 7,");
  const std::string shank_tol = ", \"tolerance_deg\": 8";
  t.replace(t.find(shank_tol), shank_tol.size(), "");
  auto d = parse_placement_model(t, "m.json");
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_NEAR(d->find_sensor("shank_l")->tolerance_rad, 7 * kDeg, 1e-15);
  EXPECT_NEAR(d->find_sensor("thigh_l")->tolerance_rad, 10 * kDeg, 1e-15);
  const std::string no_tol =
      R"({"format": "imucal-placement", "version": 1, "default_tolerance_deg": 7,
          "sensors": {"a": {"up": [0, 0, 2]}}})";
  auto n = parse_placement_model(no_tol, "m.json");
  ASSERT_TRUE(n.ok()) << n.error().message;
  EXPECT_NEAR(n->sensors[0].tolerance_rad, 7 * kDeg, 1e-15);
  EXPECT_EQ(n->sensors[0].required_up, Vec3(0, 0, 1));
  EXPECT_TRUE(n->joints.empty());
}

TEST(PlacementModel, ErrorsNameFileLineColumnAndPath) {
  // Zero direction: points at the array.
  EXPECT_EQ(parse_error(small_with("\"up\": [1, 0, 0], \"tolerance_deg\": 10",
                                   "\"up\": [0, 0, 0], \"tolerance_deg\": 10")),
            "m.json:5:23: sensors.thigh_l.up: direction [0,0,0] is zero: it must be a non-zero "
            "vector");
  // Unknown sensor in a joint.
  EXPECT_EQ(parse_error(small_with("[\"thigh_l\", \"shank_l\"]", "[\"thigh_l\", \"shank_x\"]")),
            "m.json:9:39: joints.knee_l.sensors[1]: unknown sensor \"shank_x\" (the model's "
            "sensors: thigh_l, shank_l)");
  // Duplicate sensor name: points at the second key and names the first.
  EXPECT_EQ(parse_error(small_with("\"shank_l\": {\"up\"", "\"thigh_l\": {\"up\"")),
            "m.json:6:5: sensors.thigh_l: duplicate sensor name \"thigh_l\" (first given at "
            "line 5, column 5)");
  // ... also when the duplicate is spelled with an escape.
  EXPECT_EQ(parse_error(small_with("\"shank_l\": {\"up\"", "\"\\u0074high_l\": {\"up\"")),
            "m.json:6:5: sensors.thigh_l: duplicate sensor name \"thigh_l\" (first given at "
            "line 5, column 5)");
  EXPECT_EQ(parse_error(small_with("\"knee_l\": {\"sensors\": [\"thigh_l\", \"shank_l\"], "
                                   "\"inclination_deg\": 0,",
                                   "\"knee_l\": {\"sensors\": [\"thigh_l\", \"shank_l\"], "
                                   "\"inclination_deg\": 0, \"inclination_deg\": 1,")),
            "m.json:9:73: joints.knee_l.inclination_deg: duplicate key \"inclination_deg\" "
            "(first given at line 9, column 51)");
  // Syntax error (missing comma).
  const std::string syn = parse_error(small_with("\"version\": 1,", "\"version\": 1"));
  EXPECT_EQ(syn.rfind("m.json:4:", 0), 0u) << syn;
  EXPECT_HAS(syn, "JSON syntax error");
  // Missing / wrong format and version.
  EXPECT_EQ(parse_error(small_with("\"format\": \"imucal-placement\",", "")),
            "m.json:1:1: missing key \"format\" (expected \"imucal-placement\"): not an imucal "
            "placement model");
  EXPECT_EQ(parse_error(small_with("\"imucal-placement\"", "\"imucal-calibration\"")),
            "m.json:2:13: format: is \"imucal-calibration\", expected \"imucal-placement\": not "
            "an imucal placement model");
  EXPECT_EQ(parse_error(small_with("\"version\": 1", "\"version\": 2")),
            "m.json:3:14: version: 2 is newer than this library supports (it reads versions up "
            "to 1)");
  // Bad values.
  EXPECT_EQ(
      parse_error(small_with("[1, 0, 0], \"tolerance_deg\": 10", "[1, 0], \"tolerance_deg\": 10")),
      "m.json:5:23: sensors.thigh_l.up: expected 3 numbers, found 2 elements");
  EXPECT_EQ(parse_error(small_with("[1, 0, 0], \"tolerance_deg\": 10",
                                   "[1, \"0\", 0], \"tolerance_deg\": 10")),
            "m.json:5:27: sensors.thigh_l.up[1]: expected a number, found string");
  EXPECT_EQ(parse_error(small_with("\"tolerance_deg\": 10", "\"tolerance_deg\": 200")),
            "m.json:5:51: sensors.thigh_l.tolerance_deg: 200 is out of range: must be in [0, "
            "180] degrees");
  EXPECT_EQ(parse_error(small_with(", \"tolerance_deg\": 10}", "}")),
            "m.json:5:16: sensors.thigh_l: missing key \"tolerance_deg\" (or give "
            "\"default_tolerance_deg\" at the top level)");
  EXPECT_EQ(parse_error(small_with("[\"thigh_l\", \"shank_l\"]", "[\"thigh_l\", \"thigh_l\"]")),
            "m.json:9:39: joints.knee_l.sensors[1]: a joint needs two different sensors, found "
            "\"thigh_l\" twice");
  const std::string unsat =
      parse_error(small_with("\"inclination_deg\": 0", "\"inclination_deg\": 40"));
  EXPECT_EQ(unsat.rfind("m.json:9:70: joints.knee_l.inclination_deg: expected inclination 40.00 "
                        "deg cannot be met: the required up directions of thigh_l and shank_l "
                        "are 0.00 deg apart",
                        0),
            0u)
      << unsat;
  EXPECT_EQ(parse_error(small_with("\"thigh_l\": {\"up\"", "\"thigh l\": {\"up\"")),
            "m.json:5:16: sensors.thigh l: sensor name \"thigh l\" may contain only letters, "
            "digits, '_' and '-'");
  EXPECT_EQ(parse_error(small_with("\"tolerance_deg\": 10", "\"tolerance_deg\": 1e400")),
            "m.json:5:51: JSON syntax error: number 1e400 is out of the range of a double (not "
            "finite)");
  EXPECT_EQ(parse_error(""), "m.json:1:1: JSON syntax error: empty file: expected a JSON object");
  EXPECT_EQ(parse_error(R"({"format": "imucal-placement", "version": 1, "sensors": {}})"),
            "m.json:1:57: sensors: no sensor: the model needs at least one");
  EXPECT_EQ(
      parse_error(
          R"({"format": "imucal-placement", "version": 1, "sensors": {"a": {"up": [0,0,1], "tolerance_deg": 1}}, "joints": []})"),
      "m.json:1:111: joints: expected an object of joints by name, found array");
  // Files.
  auto missing = load_placement_model(imucal::test::tmp_dir() + "/no_such_model.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::io);
  const std::string path = imucal::test::write_tmp(
      "bad_model.json", small_with("\"up\": [1, 0, 0], \"tolerance_deg\": 10",
                                   "\"up\": [0, 0, 0], \"tolerance_deg\": 10"));
  auto bad = load_placement_model(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message.rfind(path + ":5:23: sensors.thigh_l.up:", 0), 0u)
      << bad.error().message;
  EXPECT_EQ(bad.error().code, ErrorCode::parse);
}

TEST(PlacementModel, DuplicateJointNamesAndKeysInArrays) {
  const std::string knee =
      "\"knee_l\": {\"sensors\": [\"thigh_l\", \"shank_l\"], \"inclination_deg\": 0, "
      "\"tolerance_deg\": 5}";
  EXPECT_EQ(parse_error(small_with(knee, knee + ",\n    " + knee)),
            "m.json:10:5: joints.knee_l: duplicate joint name \"knee_l\" (first given at line 9, "
            "column 5)");
  // A duplicate inside an object inside an array names the element.
  EXPECT_EQ(parse_error(
                small_with("\"version\": 1,", "\"version\": 1, \"x\": [0, {\"k\": 1, \"k\": 2}],")),
            "m.json:3:35: x[1].k: duplicate key \"k\" (first given at line 3, column 27)");
}

TEST(PlacementModel, NestingDepthIsCappedAndMemoryBounded) {
  // 100 000 nested '[' (200 kB) took more than 9.7 GB and a minute: a path
  // string per level, each as long as the depth. Each file is parsed in a
  // child process whose address space is capped (tests/memory_probe.hpp), so
  // that a regression fails fast instead of taking the machine's memory.
  struct Case {
    std::string unit;
    bool closed;
    std::string where;  // of the bracket that opens level 65
  };
  for (const Case& c :
       {Case{"[", true, "1:65"}, Case{"[", false, "1:65"}, Case{"{\"a\":", true, "1:321"},
        Case{"{\"a\":", false, "1:321"}, Case{"[{\"a\":", true, "1:193"}}) {
    const std::string text = test::deeply_nested(c.unit, 100000, c.closed);
    const test::ChildMemory m = test::run_measuring_memory(
        [&] {
          auto r = parse_placement_model(text, "m.json");
          return r.ok() ? std::string("parsed") : r.error().message;
        },
        1024);
    ASSERT_TRUE(m.ran) << c.unit << ": " << m.failure;
    EXPECT_EQ(m.result,
              "m.json:" + c.where + ": nesting deeper than 64 levels of arrays and objects")
        << c.unit;
    EXPECT_LT(m.peak_growth_kb, 100 * 1024) << c.unit;
  }
  EXPECT_EQ(parse_error(small_with("\"version\": 1,",
                                   "\"version\": 1, \"x\": " + test::deeply_nested("[", 64) + ",")),
            "m.json:3:85: nesting deeper than 64 levels of arrays and objects");
  // 63 levels below the root object are within the limit.
  auto ok = parse_placement_model(
      small_with("\"version\": 1,", "\"version\": 1, \"x\": " + test::deeply_nested("[", 63) + ","),
      "m.json");
  EXPECT_TRUE(ok.ok()) << ok.error().message;
}

TEST(PlacementModel, ValidateModelsBuiltInCode) {
  PlacementModel m;
  m.sensors = {{"a", Vec3(0, 0, 5), 5 * kDeg, ""}, {"b", Vec3(1, 0, 0), 5 * kDeg, ""}};
  m.joints = {{"ab", "a", "b", 90 * kDeg, 5 * kDeg, ""}};
  EXPECT_TRUE(m.validate().ok()) << m.validate().error().message;
  auto chk = PlacementCheck::create(m);
  ASSERT_TRUE(chk.ok());
  EXPECT_EQ(chk->model().sensors[0].required_up, Vec3(0, 0, 1));  // normalised

  PlacementModel dup = m;
  dup.sensors[1].name = "a";
  EXPECT_ERROR(dup.validate(), ErrorCode::invalid_argument, "duplicate sensor name");
  PlacementModel unknown = m;
  unknown.joints[0].sensor_b = "c";
  EXPECT_ERROR(unknown.validate(), ErrorCode::invalid_argument, "unknown sensor \"c\"");
  PlacementModel zero = m;
  zero.sensors[0].required_up = Vec3::Zero();
  EXPECT_ERROR(zero.validate(), ErrorCode::invalid_argument, "is zero or not finite");
  PlacementModel unsat = m;
  unsat.joints[0].inclination_rad = 10 * kDeg;
  EXPECT_ERROR(unsat.validate(), ErrorCode::invalid_argument, "cannot be met");
  auto failed = PlacementCheck::create(unsat);
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().code, ErrorCode::invalid_argument);
  EXPECT_FALSE(PlacementModel{}.validate().ok());
}

// ------------------------------------------------------------------ check

/// A misplacement: the sensor sits in its ideal frame turned by angle about axis.
struct Misplacement {
  double angle_rad;
  Vec3 axis;  // perpendicular to the sensor's required up
};

TEST(PlacementCheck, ReportsTheKnownMisplacementOfEachSimulatedSensor) {
  auto model = load_placement_model(lower_body_path());
  ASSERT_TRUE(model.ok()) << model.error().message;
  auto check = PlacementCheck::create(*model);
  ASSERT_TRUE(check.ok());
  const Vec3 foot_side = Vec3(0.940, 0, 0.342).normalized();  // perpendicular to the foot's up
  const std::map<std::string, Misplacement> mis = {
      {"pelvis", {6 * kDeg, Vec3::UnitY()}},                // ok (15)
      {"thigh_l", {12 * kDeg, Vec3::UnitZ()}},              // out (10)
      {"shank_l", {3 * kDeg, Vec3::UnitY()}},               // ok (8)
      {"foot_l", {14 * kDeg, Vec3::UnitY()}},               // out (10)
      {"thigh_r", {4 * kDeg, Vec3(0, 1, 1).normalized()}},  // ok (10)
      {"shank_r", {9 * kDeg, Vec3::UnitZ()}},               // out (8)
      {"foot_r", {2 * kDeg, foot_side}},                    // ok (10)
  };
  std::map<std::string, PoseFeedback> feedback;
  std::map<std::string, Vec3> true_up;
  std::uint64_t seed = 11;
  for (const PlacementSensor& ps : check->model().sensors) {
    const Misplacement& mp = mis.at(ps.name);
    ASSERT_NEAR(mp.axis.dot(ps.required_up), 0.0, 1e-3) << ps.name;
    // The housing (the ideal sensor frame) is in the reference posture: its
    // required up is world up. The chip sits turned by the misplacement.
    SimSensor sen;
    sen.mounting = test::rotation_about(mp.angle_rad, mp.axis);
    // Low noise: the axis of a small misplacement is only as good as noise / angle.
    sen.accel_noise_density = 2e-6;
    sen.gyro_noise_density = 0.005;
    SimOptions so;
    so.seed = seed++;
    auto s = simulate(sen, {{pose_from_up(ps.required_up), 4.0, 0.0}}, so);
    ASSERT_TRUE(s.ok()) << s.error().message;
    PoseMonitorOptions o;
    o.window_s = 2.0;
    o.sample_rate_hz = 100.0;
    o.required_up = ps.required_up;
    o.tolerance_rad = ps.tolerance_rad;
    auto m = PoseMonitor::create(o);
    ASSERT_TRUE(m.ok());
    PoseFeedback fb;
    for (std::size_t i = 0; i < s->recording.size(); ++i) fb = m->push(s->recording.sample(i));
    ASSERT_TRUE(fb.still) << ps.name;
    feedback[ps.name] = fb;
    true_up[ps.name] = sen.mounting.transpose() * ps.required_up;
  }
  const PlacementReport rep = check->check(feedback);
  EXPECT_FALSE(rep.pass);
  EXPECT_TRUE(rep.unknown_sensors.empty());
  EXPECT_TRUE(rep.missing_sensors.empty());
  EXPECT_TRUE(rep.moving_sensors.empty());
  ASSERT_EQ(rep.sensors.size(), 7u);
  for (const SensorPlacement& sp : rep.sensors) {
    const Misplacement& mp = mis.at(sp.name);
    EXPECT_NEAR(sp.error_rad, mp.angle_rad, kHundredthDeg) << sp.name;
    EXPECT_NEAR(sp.correction.angle_rad, mp.angle_rad, kHundredthDeg) << sp.name;
    EXPECT_LT(angle(sp.correction.axis, mp.axis), kHundredthDeg) << sp.name;
    EXPECT_LT(angle(sp.measured_up, true_up.at(sp.name)), kHundredthDeg) << sp.name;
    // The same math as the monitor's own correction.
    const PoseCorrection own = feedback.at(sp.name).correction();
    EXPECT_NEAR(own.angle_rad, sp.correction.angle_rad, 1e-12);
    EXPECT_EIGEN_NEAR(own.axis, sp.correction.axis, 1e-12);
    const bool in = mp.angle_rad <= sp.tolerance_rad;
    EXPECT_EQ(sp.status, in ? SensorPlacementStatus::ok : SensorPlacementStatus::out_of_tolerance)
        << sp.name;
    EXPECT_EQ(sp.pass, in);
    EXPECT_EQ(sp.message.rfind(sp.name + (in ? ": ok, " : ": out of tolerance, "), 0), 0u)
        << sp.message;
    if (!in) {
      EXPECT_HAS(sp.message, sp.correction.axis_words);
    }
  }
  EXPECT_STREQ(rep.sensor("thigh_l")->correction.axis_words, "tilt about +z");
  EXPECT_STREQ(rep.sensor("foot_l")->correction.axis_words, "tilt about +y");

  ASSERT_EQ(rep.joints.size(), 6u);
  for (const JointPlacement& jp : rep.joints) {
    const double incl = angle(true_up.at(jp.sensor_a), true_up.at(jp.sensor_b));
    EXPECT_NEAR(jp.inclination_rad, incl, kHundredthDeg) << jp.name;
    EXPECT_NEAR(jp.error_rad, incl - jp.expected_rad, kHundredthDeg) << jp.name;
    const bool in = std::abs(incl - jp.expected_rad) <= jp.tolerance_rad;
    EXPECT_EQ(jp.status, in ? JointPlacementStatus::ok : JointPlacementStatus::out_of_tolerance)
        << jp.name << " " << jp.message;
    EXPECT_EQ(jp.pass, in);
  }
  // The knee between a thigh turned 12 deg about z and a shank turned 3 deg
  // about y: acos(cos 12 cos 3) = 12.36 deg, out of its 5 deg.
  EXPECT_NEAR(rep.joint("knee_l")->inclination_rad,
              std::acos(std::cos(12 * kDeg) * std::cos(3 * kDeg)), kHundredthDeg);
  EXPECT_EQ(rep.joint("knee_l")->status, JointPlacementStatus::out_of_tolerance);
  const std::string text = rep.summary();
  EXPECT_EQ(text.rfind("FAIL: 4 of 7 sensors ok, ", 0), 0u) << text;
  EXPECT_HAS(text, "  thigh_l: out of tolerance, 12.00 deg from the required up");
}

TEST(PlacementCheck, ReportsUnknownMissingMovingAndInvalidSensors) {
  auto model = load_placement_model(lower_body_path());
  ASSERT_TRUE(model.ok()) << model.error().message;
  auto check = PlacementCheck::create(*model);
  ASSERT_TRUE(check.ok());
  std::map<std::string, SensorReading> perfect;
  for (const auto& s : check->model().sensors) perfect[s.name] = {s.required_up * 9.81, true};
  const PlacementReport good = check->check(perfect);
  EXPECT_TRUE(good.pass) << good.summary();
  EXPECT_EQ(good.summary().rfind("PASS: 7 of 7 sensors ok, 6 of 6 joints ok\n", 0), 0u);

  std::map<std::string, SensorReading> r = perfect;
  r.erase("foot_r");
  r["wrist_r"] = {Vec3(0, 0, 1), true};
  r["shank_l"].still = false;
  r["thigh_r"].accel_mean = Vec3::Zero();
  const PlacementReport rep = check->check(r);
  EXPECT_FALSE(rep.pass);
  EXPECT_EQ(rep.unknown_sensors, std::vector<std::string>{"wrist_r"});
  EXPECT_EQ(rep.missing_sensors, std::vector<std::string>{"foot_r"});
  EXPECT_EQ(rep.moving_sensors, std::vector<std::string>{"shank_l"});
  EXPECT_EQ(rep.invalid_sensors, std::vector<std::string>{"thigh_r"});
  EXPECT_EQ(rep.sensor("foot_r")->status, SensorPlacementStatus::missing);
  EXPECT_TRUE(std::isnan(rep.sensor("foot_r")->error_rad));
  EXPECT_EQ(rep.sensor("foot_r")->message, "foot_r: missing (no reading)");
  EXPECT_EQ(rep.sensor("shank_l")->status, SensorPlacementStatus::moving);
  EXPECT_NEAR(rep.sensor("shank_l")->error_rad, 0.0, 1e-12);  // computed for guidance
  EXPECT_EQ(rep.sensor("thigh_r")->status, SensorPlacementStatus::invalid_reading);
  EXPECT_EQ(rep.sensor("pelvis")->status, SensorPlacementStatus::ok);
  EXPECT_EQ(rep.sensor("wrist_r"), nullptr);

  EXPECT_EQ(rep.joint("knee_l")->status, JointPlacementStatus::not_checked);
  EXPECT_EQ(rep.joint("knee_l")->message.rfind(
                "knee_l (thigh_l-shank_l): not checked: shank_l is moving (now 0.00 deg", 0),
            0u)
      << rep.joint("knee_l")->message;
  EXPECT_FALSE(std::isnan(rep.joint("knee_l")->inclination_rad));
  EXPECT_EQ(rep.joint("knee_r")->message,
            "knee_r (thigh_r-shank_r): not checked: thigh_r has an invalid reading");
  EXPECT_TRUE(std::isnan(rep.joint("knee_r")->inclination_rad));
  EXPECT_EQ(rep.joint("ankle_r")->message,
            "ankle_r (shank_r-foot_r): not checked: foot_r is missing");
  EXPECT_EQ(rep.joint("hip_l")->status, JointPlacementStatus::ok);
  const std::string text = rep.summary();
  EXPECT_HAS(text, "  unknown sensors (not in the model): wrist_r\n");
  EXPECT_HAS(text, "  missing sensors (no reading): foot_r\n");
  EXPECT_HAS(text, "  moving sensors: shank_l\n");
  EXPECT_HAS(text, "  sensors with an invalid reading: thigh_r\n");

  // An unknown sensor alone fails, unless allowed.
  std::map<std::string, SensorReading> extra = perfect;
  extra["wrist_r"] = {Vec3(0, 0, 1), true};
  EXPECT_FALSE(check->check(extra).pass);
  PlacementCheckOptions allow;
  allow.allow_unknown_sensors = true;
  auto lenient = PlacementCheck::create(*model, allow);
  ASSERT_TRUE(lenient.ok());
  const PlacementReport le = lenient->check(extra);
  EXPECT_TRUE(le.pass);
  EXPECT_EQ(le.unknown_sensors, std::vector<std::string>{"wrist_r"});
}

TEST(PlacementCheck, FeedbackWithAbnormalValuesIsNotStill) {
  PoseFeedback fb;
  fb.window_samples = 10;
  fb.accel_mean = Vec3(0, 0, 1);
  fb.still = true;
  EXPECT_TRUE(SensorReading::from(fb).still);
  fb.spikes = 1;
  EXPECT_FALSE(SensorReading::from(fb).still);
  EXPECT_EQ(SensorReading::from(PoseFeedback{}).accel_mean, Vec3::Zero());
  EXPECT_STREQ(to_string(SensorPlacementStatus::invalid_reading), "invalid reading");
  EXPECT_STREQ(to_string(JointPlacementStatus::not_checked), "not checked");
}

}  // namespace
}  // namespace imucal

namespace imucal {

// Issue 16: a sensor's "up" may name a canonical pose as text, read by pose.hpp's
// parse_pose() (before, a string was "expected an array of 3 numbers").
TEST(PlacementModel, UpMayBeACanonicalPoseAsText) {
  auto m = parse_placement_model(
      R"({"format": "imucal-placement", "version": 1,
          "sensors": {"a": {"up": "-Y", "tolerance_deg": 5}, "b": {"up": "+x up", "tolerance_deg": 5}}})",
      "m.json");
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->find_sensor("a")->required_up, Vec3(0, -1, 0));
  EXPECT_EQ(m->find_sensor("b")->required_up, Vec3(1, 0, 0));
  auto bad = parse_placement_model(
      R"({"format": "imucal-placement", "version": 1,
          "sensors": {"a": {"up": "w", "tolerance_deg": 5}}})",
      "m.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::parse);
  EXPECT_HAS(bad.error().message, "sensors.a.up: pose 'w' is not a pose: expected an axis");
}

}  // namespace imucal
