// Tests of calibration_io.hpp: imucal JSON calibration files and the
// reference tool's CSV.
#include "imucal/calibration_io.hpp"

#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>

#include "io/file_util.hpp"
#include "io/output_fault.hpp"
#include "memory_probe.hpp"
#include "test_util.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace imucal {
namespace {

namespace fs = std::filesystem;
using test::bits;
using test::read_file;
using test::tmp_dir;
using test::write_tmp;

// "L:C" of the n-th (0-based) occurrence of needle in text, counted here
// independently of the library.
std::string pos_of(const std::string& text, const std::string& needle, int nth = 0) {
  std::size_t at = text.find(needle);
  for (int i = 0; i < nth && at != std::string::npos; ++i) at = text.find(needle, at + 1);
  EXPECT_NE(at, std::string::npos) << needle;
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return std::to_string(line) + ":" + std::to_string(col);
}

// A fresh scratch folder for one test.
std::string scratch(const std::string& name) { return test::scratch_dir("calio_" + name); }

bool has_temp_files(const std::string& dir) { return !test::temp_files(dir).empty(); }

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

const std::string kGoodJson = R"({
  "format": "imucal-calibration",
  "version": 1,
  "comment": "extra keys are ignored",
  "accelerometer": {
    "matrix": [
      [1.01, 0.002, -0.003],
      [0, 0.99, 0.004],
      [0.0, 0.0, 1.02]
    ],
    "bias": [0.01, -0.02, 0.03],
    "gravity": 9.80665,
    "method": "gram-schmidt",
    "future": {"a": [1, 2], "matrix": "not this one"}
  },
  "gyroscope": {
    "matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    "bias": [0.5, -0.25, 0.125]
  }
}
)";

Error json_fail(const std::string& text, ErrorCode code = ErrorCode::parse) {
  auto r = parse_calibration_json(text, "cal.json");
  EXPECT_FALSE(r.ok()) << "parsed unexpectedly:\n" << text;
  if (r.ok()) return Error{};
  EXPECT_EQ(r.error().code, code) << r.error().message;
  return r.error();
}

Error csv_fail(const std::string& text) {
  auto r = parse_calibration_csv(text, "cal.csv");
  EXPECT_FALSE(r.ok()) << "parsed unexpectedly:\n" << text;
  if (r.ok()) return Error{};
  EXPECT_EQ(r.error().code, ErrorCode::parse) << r.error().message;
  return r.error();
}

TriadCalibration random_triad(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> ex(-40, 40);
  TriadCalibration c;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c.S(r, k) = (r == k ? 1.0 : 0.0) + 0.01 * u(rng);
  c.S *= std::ldexp(1.0, ex(rng));
  c.S(0, 1) = 1.0 / 3.0 * c.S(0, 0);
  c.S(2, 0) = -0.0;
  c.b = Vec3(u(rng) * std::pow(10.0, ex(rng)), std::numeric_limits<double>::denorm_min() * 3,
             -std::numeric_limits<double>::min() / 3.0);
  return c;
}

void expect_bit_equal(const TriadCalibration& a, const TriadCalibration& b) {
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(bits(a.S(r, k)), bits(b.S(r, k))) << r << "," << k;
  for (int k = 0; k < 3; ++k) EXPECT_EQ(bits(a.b[k]), bits(b.b[k])) << k;
}

// ------------------------------------------------------------ JSON

TEST(CalibrationIo, ToJsonKnownAnswer) {
  CalibrationFile f;
  CalibrationBlock a;
  a.cal.S << 1.0, 0.5, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0 / 3.0;
  a.cal.b = Vec3(0.1, -0.2, 1e-300);
  a.gravity = 9.80665;
  a.method = "gram-schmidt";
  f.accelerometer = a;
  CalibrationBlock m;
  m.cal.S = Mat3::Identity() * 2.0;
  m.cal.b = Vec3(-156.7, 52.79, 1e21);
  m.gravity = 369.4;
  m.method = "ellipsoid \"li\"";
  f.magnetometer = m;
  EXPECT_EQ(to_json(f), R"({
  "format": "imucal-calibration",
  "version": 1,
  "accelerometer": {
    "matrix": [
      [1.0, 0.5, 0.0],
      [0.0, 2.0, 0.0],
      [0.0, 0.0, 0.3333333333333333]
    ],
    "bias": [0.1, -0.2, 1e-300],
    "gravity": 9.80665,
    "method": "gram-schmidt"
  },
  "magnetometer": {
    "matrix": [
      [2.0, 0.0, 0.0],
      [0.0, 2.0, 0.0],
      [0.0, 0.0, 2.0]
    ],
    "bias": [-156.7, 52.79, 1e+21],
    "gravity": 369.4,
    "method": "ellipsoid \"li\""
  }
}
)");
}

TEST(CalibrationIo, ParseJsonKnownAnswer) {
  auto r = parse_calibration_json(kGoodJson, "good.json");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->accelerometer.has_value());
  ASSERT_TRUE(r->gyroscope.has_value());
  EXPECT_FALSE(r->magnetometer.has_value());
  Mat3 S;
  S << 1.01, 0.002, -0.003, 0, 0.99, 0.004, 0.0, 0.0, 1.02;
  EXPECT_EQ(r->accelerometer->cal.S, S);
  EXPECT_EQ(r->accelerometer->cal.b, Vec3(0.01, -0.02, 0.03));
  EXPECT_EQ(r->accelerometer->gravity, 9.80665);
  EXPECT_EQ(r->accelerometer->method, "gram-schmidt");
  EXPECT_EQ(r->gyroscope->cal.S, Mat3::Identity());
  EXPECT_EQ(r->gyroscope->cal.b, Vec3(0.5, -0.25, 0.125));
  EXPECT_EQ(r->gyroscope->gravity, 1.0);  // defaults
  EXPECT_EQ(r->gyroscope->method, "");
  // The model: calibrated = matrix * (raw - bias).
  const Vec3 raw(1.0, 2.0, 3.0);
  EXPECT_EIGEN_NEAR(r->accelerometer->cal.apply(raw), S * (raw - Vec3(0.01, -0.02, 0.03)), 0.0);
  // A UTF-8 byte order mark and CRLF line ends are fine.
  std::string crlf = "\xEF\xBB\xBF";
  for (char c : kGoodJson) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  EXPECT_TRUE(parse_calibration_json(crlf, "crlf.json").ok());
}

TEST(CalibrationIo, JsonRoundTripIsBitExact) {
  const std::string dir = scratch("jsonrt");
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    CalibrationFile f;
    f.accelerometer = CalibrationBlock{random_triad(rng), 1.0 / 3.0, "gram-schmidt"};
    if (trial % 2 == 0) f.gyroscope = CalibrationBlock{random_triad(rng), 1.0, "bias only"};
    if (trial % 3 == 0)
      f.magnetometer =
          CalibrationBlock{random_triad(rng), 48.123456789012345, "\xC2\xB5T \\ \"q\""};
    const std::string path = dir + "/c" + std::to_string(trial) + ".json";
    const Status st = save_calibration_json(path, f);
    ASSERT_TRUE(st.ok()) << st.error().message;
    auto back = load_calibration_json(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    ASSERT_EQ(back->gyroscope.has_value(), f.gyroscope.has_value());
    ASSERT_EQ(back->magnetometer.has_value(), f.magnetometer.has_value());
    expect_bit_equal(f.accelerometer->cal, back->accelerometer->cal);
    EXPECT_EQ(bits(back->accelerometer->gravity), bits(1.0 / 3.0));
    EXPECT_EQ(back->accelerometer->method, "gram-schmidt");
    if (f.gyroscope) expect_bit_equal(f.gyroscope->cal, back->gyroscope->cal);
    if (f.magnetometer) {
      expect_bit_equal(f.magnetometer->cal, back->magnetometer->cal);
      EXPECT_EQ(back->magnetometer->method, f.magnetometer->method);
      EXPECT_EQ(back->magnetometer->gravity, f.magnetometer->gravity);
    }
    EXPECT_EQ(to_json(*back), read_file(path));
  }
  EXPECT_FALSE(has_temp_files(dir));
}

TEST(CalibrationIo, LoadJsonMissingFile) {
  const std::string path = tmp_dir() + "/calio_nothing_here.json";
  auto r = load_calibration_json(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::io);
  EXPECT_EQ(r.error().message, "cannot open '" + path + "': No such file or directory");
}

TEST(CalibrationIo, RejectsJsonSyntaxErrors) {
  std::string text =
      replaced(kGoodJson, "\"bias\": [0.01, -0.02, 0.03],", "\"bias\": [0.01, -0.02, 0.03]");
  Error e = json_fail(text);
  // The error is found at the next key, "gravity", where a ',' or '}' was due:
  // the position is that of the last character read, its closing quote.
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "\": 9.80665") + ": JSON syntax error: ");
  EXPECT_HAS(e.message, "unexpected string literal; expected '}'");

  text = replaced(kGoodJson, "\"version\": 1,", "\"version\": tru,");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:3:");
  EXPECT_HAS(e.message, "invalid literal");

  e = json_fail("{\"format\": \"imucal-calibration\",\n \"version\": 1,\n");
  EXPECT_HAS(e.message, "cal.json:3:");
  EXPECT_HAS(e.message, "unexpected end of input");

  e = json_fail("");
  EXPECT_HAS(e.message, "cal.json:1:1: JSON syntax error: empty file");
  e = json_fail("  \n ");
  EXPECT_HAS(e.message, "cal.json:2:2: JSON syntax error: empty file");

  text = replaced(kGoodJson, "[0.0, 0.0, 1.02]", "[0.0, 1e999, 1.02]");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "1e999") + ":");
  EXPECT_HAS(e.message, "1e999 is out of the range of a double");
}

TEST(CalibrationIo, RejectsJsonWrongFormatOrVersion) {
  Error e = json_fail("[1, 2]");
  EXPECT_HAS(e.message, "cal.json:1:1: expected a JSON object at the top level, found array");

  std::string text = replaced(kGoodJson, "\"format\": \"imucal-calibration\",", "");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:1:1: missing key \"format\"");

  text = replaced(kGoodJson, "\"imucal-calibration\"", "\"imu_tk\"");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:2:13: format: is \"imu_tk\", expected \"imucal-calibration\"");

  text = replaced(kGoodJson, "\"version\": 1,", "");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:1:1: missing key \"version\"");

  text = replaced(kGoodJson, "\"version\": 1,", "\"version\": \"1\",");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:3:14: version: must be an integer, found \"1\"");

  text = replaced(kGoodJson, "\"version\": 1,", "\"version\": 1.5,");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:3:14: version: must be an integer, found 1.5");

  text = replaced(kGoodJson, "\"version\": 1,", "\"version\": 0,");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:3:14: version: 0 is not a valid version (must be >= 1)");

  text = replaced(kGoodJson, "\"version\": 1,", "\"version\": -3,");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:3:14: version: -3 is not a valid version");

  text = replaced(kGoodJson, "\"version\": 1,", "\"version\": 99999999999999999999,");
  e = json_fail(text);  // beyond uint64: stored as a float, so not an integer
  EXPECT_HAS(e.message, "cal.json:3:14: version: must be an integer");

  text = replaced(kGoodJson, "\"version\": 1,", "\"version\": 2,");
  e = json_fail(text, ErrorCode::unsupported);
  EXPECT_HAS(
      e.message,
      "cal.json:3:14: version: 2 is newer than this library supports (it reads versions up to 1)");
}

TEST(CalibrationIo, RejectsJsonWithoutBlocks) {
  const Error e = json_fail("{\"format\": \"imucal-calibration\", \"version\": 1, \"extra\": {}}");
  EXPECT_HAS(e.message, "cal.json:1:1: no calibration block");
  EXPECT_HAS(e.message, "\"accelerometer\", \"gyroscope\", \"magnetometer\"");
}

TEST(CalibrationIo, RejectsBadBlocks) {
  std::string text =
      replaced(kGoodJson,
               "\"gyroscope\": {\n    \"matrix\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],\n"
               "    \"bias\": [0.5, -0.25, 0.125]\n  }",
               "\"gyroscope\": [1, 2]");
  Error e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "[1, 2]", 1) +
                            ": gyroscope: expected an object, found array");

  text = replaced(kGoodJson, "\"bias\": [0.5, -0.25, 0.125]", "\"bias\": [0.5, -0.25]");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "[0.5, -0.25]") +
                            ": gyroscope.bias: expected 3 numbers, found 2 elements");

  text = replaced(kGoodJson, "\"bias\": [0.01, -0.02, 0.03]", "\"bias\": [0.01, null, 0.03]");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "null") +
                            ": accelerometer.bias[1]: expected a number, found null");

  text = replaced(kGoodJson, "\"bias\": [0.01, -0.02, 0.03]", "\"bias\": 0.01");
  e = json_fail(text);
  EXPECT_HAS(e.message, "accelerometer.bias: expected an array of 3 numbers, found number");

  text = replaced(kGoodJson, "\"bias\": [0.5, -0.25, 0.125]", "\"offset\": 1");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "{\n    \"matrix\": [[1") +
                            ": gyroscope: missing key \"bias\"");
}

TEST(CalibrationIo, RejectsBadMatrices) {
  std::string text = replaced(kGoodJson, "[0, 0.99, 0.004]", "[0, 0.99, \"x\"]");
  Error e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "\"x\"") +
                            ": accelerometer.matrix[1][2]: expected a number, found string");

  text = replaced(kGoodJson, "[0, 1, 0]", "[0, 1]");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "[0, 1]") +
                            ": gyroscope.matrix[1]: expected 3 numbers, found 2 elements");

  text = replaced(kGoodJson, ",\n      [0.0, 0.0, 1.02]", "");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "[\n      [1.01") +
                            ": accelerometer.matrix: expected 3 rows, found 2");

  text = replaced(kGoodJson, "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "\"identity\"");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "\"identity\"") +
                            ": gyroscope.matrix: expected a 3x3 array of numbers, found string");

  text = replaced(kGoodJson, "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "[[1, 0, 0], [0, 1, 0], 7]");
  e = json_fail(text);
  EXPECT_HAS(e.message, "gyroscope.matrix[2]: expected an array of 3 numbers, found number");

  text = replaced(kGoodJson, "    \"matrix\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],\n", "");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "{\n    \"bias\": [0.5") +
                            ": gyroscope: missing key \"matrix\"");

  text =
      replaced(kGoodJson, "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "[[1, 2, 3], [2, 4, 6], [0, 0, 1]]");
  e = json_fail(text);
  EXPECT_HAS(e.message,
             "cal.json:" + pos_of(text, "[[1, 2, 3]") + ": gyroscope.matrix: matrix is singular");

  text =
      replaced(kGoodJson, "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "[[0, 0, 0], [0, 0, 0], [0, 0, 0]]");
  e = json_fail(text);
  EXPECT_HAS(e.message, "gyroscope.matrix: matrix is singular");
}

TEST(CalibrationIo, RejectsBadGravityAndMethod) {
  std::string text = replaced(kGoodJson, "\"gravity\": 9.80665", "\"gravity\": -1");
  Error e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "-1,") +
                            ": accelerometer.gravity: must be finite and positive, found -1");
  text = replaced(kGoodJson, "\"gravity\": 9.80665", "\"gravity\": \"1g\"");
  e = json_fail(text);
  EXPECT_HAS(e.message, "accelerometer.gravity: expected a number, found string");
  text = replaced(kGoodJson, "\"method\": \"gram-schmidt\"", "\"method\": 3");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "3,\n    \"future\"") +
                            ": accelerometer.method: expected a string, found number");
}

TEST(CalibrationIo, NonFiniteValuesBecomeNullAndAreRejected) {
  CalibrationFile f;
  f.accelerometer = CalibrationBlock{};
  f.accelerometer->cal.b = Vec3(0.0, std::nan(""), 0.0);
  const std::string text = to_json(f);
  EXPECT_HAS(text, "\"bias\": [0.0, null, 0.0]");
  const Error e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "null") +
                            ": accelerometer.bias[1]: expected a number, found null");
}

TEST(CalibrationIo, SaveJsonRejectsInvalidCalibrations) {
  const std::string dir = scratch("savebad");
  const std::string path = dir + "/bad.json";
  CalibrationFile none;
  Status st = save_calibration_json(path, none);
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(st.error().message, "no block");

  CalibrationFile f;
  f.gyroscope = CalibrationBlock{};
  f.gyroscope->cal.S(1, 1) = std::numeric_limits<double>::infinity();
  st = save_calibration_json(path, f);
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(st.error().message, "gyroscope: matrix or bias is not finite");

  f.gyroscope->cal.S = Mat3::Zero();
  st = save_calibration_json(path, f);
  EXPECT_HAS(st.error().message, "gyroscope: matrix is singular");

  f.gyroscope->cal.S = Mat3::Identity();
  f.gyroscope->gravity = 0.0;
  st = save_calibration_json(path, f);
  EXPECT_HAS(st.error().message, "gravity must be finite and positive");
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(CalibrationIo, AtomicSaveFailuresLeaveNothingOrTheOldFile) {
  const std::string dir = scratch("atomic");
  CalibrationFile f;
  f.accelerometer = CalibrationBlock{};

  const std::string nowhere = dir + "/missing/sub/cal.json";
  Status st = save_calibration_json(nowhere, f);
  EXPECT_EQ(st.error().code, ErrorCode::io);
  EXPECT_HAS(st.error().message, "cannot write '" + nowhere + "'");
  EXPECT_HAS(st.error().message, "No such file or directory");
  st = save_calibration_csv(dir + "/missing/cal.csv", f.accelerometer->cal);
  EXPECT_EQ(st.error().code, ErrorCode::io);
  EXPECT_TRUE(fs::is_empty(dir));

  const std::string path = dir + "/cal.json";
  const std::string old = "{\"old\": true}\n";
  write_tmp("calio_atomic/cal.json", old);
  detail::inject_output_fault(detail::OutputFault::create_temp, ENOSPC);
  st = save_calibration_json(path, f);
  EXPECT_EQ(st.error().code, ErrorCode::io);
  EXPECT_EQ(read_file(path), old);

  const std::string csv = dir + "/cal.csv";
  write_tmp("calio_atomic/cal.csv", old);
  detail::inject_output_fault(detail::OutputFault::write, EIO);
  st = save_calibration_csv(csv, f.accelerometer->cal);
  EXPECT_EQ(st.error().code, ErrorCode::io);
  EXPECT_EQ(read_file(csv), old);

  ASSERT_TRUE(save_calibration_json(path, f).ok());
  ASSERT_TRUE(save_calibration_csv(csv, f.accelerometer->cal).ok());
  EXPECT_EQ(read_file(path), to_json(f));
  EXPECT_EQ(read_file(csv), to_csv(f.accelerometer->cal));
  EXPECT_FALSE(has_temp_files(dir));
}

// ------------------------------------------------------------ CSV

TEST(CalibrationIo, ToCsvKnownAnswer) {
  TriadCalibration c;
  c.S << 1.0, 0.5, 0.0, -0.25, 2.0, 0.0, 0.0, 0.0, 1.0 / 3.0;
  c.b = Vec3(0.1, -2.0, 1e-300);
  EXPECT_EQ(to_csv(c), "1,0.5,0\n-0.25,2,0\n0,0,0.3333333333333333\n0.1,-2,1e-300\n");
}

TEST(CalibrationIo, ParseCsvKnownAnswer) {
  const std::string text =
      "\xEF\xBB\xBF# S rows then b\r\n1.00847, 0.00470, "
      "-0.00428\r\n\r\n0.00470,1.00846,-0.00328\r\n"
      "-0.00428,-0.00328,0.99559\r\n79.60,-18.56,383.31\r\n\r\n";
  auto r = parse_calibration_csv(text, "m.csv");
  ASSERT_TRUE(r.ok()) << r.error().message;
  Mat3 S;
  S << 1.00847, 0.00470, -0.00428, 0.00470, 1.00846, -0.00328, -0.00428, -0.00328, 0.99559;
  EXPECT_EQ(r->S, S);
  EXPECT_EQ(r->b, Vec3(79.60, -18.56, 383.31));
  // Blank-separated rows are accepted too.
  auto w = parse_calibration_csv("2 0 0\n0\t2 0\n0 0 2\n1 2 3", "w.csv");
  ASSERT_TRUE(w.ok()) << w.error().message;
  EXPECT_EQ(w->S, 2.0 * Mat3::Identity());
  EXPECT_EQ(w->b, Vec3(1, 2, 3));
}

TEST(CalibrationIo, CsvRoundTripIsBitExact) {
  const std::string dir = scratch("csvrt");
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 30; ++trial) {
    const TriadCalibration c = random_triad(rng);
    const std::string path = dir + "/c" + std::to_string(trial) + ".csv";
    ASSERT_TRUE(save_calibration_csv(path, c).ok());
    auto back = load_calibration_csv(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    expect_bit_equal(c, *back);
  }
  EXPECT_FALSE(has_temp_files(dir));
}

TEST(CalibrationIo, RejectsCsvRowCounts) {
  Error e = csv_fail("1,0,0\n0,1,0\n0,0,1\n");
  EXPECT_HAS(e.message,
             "cal.csv:4:1: expected 4 rows (three rows of the matrix S, then the bias b), found 3");
  e = csv_fail("1,0,0\n0,1,0\n0,0,1\n0,0,0\n\n# c\n1,2,3\n");
  EXPECT_HAS(e.message, "cal.csv:7:1: unexpected row 5");
  e = csv_fail("");
  EXPECT_HAS(e.message, "cal.csv:1:1: empty file: expected 4 rows");
  e = csv_fail("# only a comment\n");
  EXPECT_HAS(e.message, "cal.csv:2:1: empty file: expected 4 rows");
}

TEST(CalibrationIo, RejectsCsvFieldCounts) {
  Error e = csv_fail("1,0,0\n0,1\n0,0,1\n0,0,0\n");
  EXPECT_HAS(e.message, "cal.csv:2:3: expected 3 fields in row 2 of the matrix, found 2");
  e = csv_fail("1,0,0\n0,1,0\n0,0,1\n0,0,0,4\n");
  EXPECT_HAS(e.message, "cal.csv:4:4: expected 3 fields in the bias row, found 4");
  e = csv_fail("1,0,0,\n0,1,0\n0,0,1\n0,0,0\n");
  EXPECT_HAS(e.message, "cal.csv:1:4: expected 3 fields in row 1 of the matrix, found 4");
}

TEST(CalibrationIo, RejectsCsvBadNumbers) {
  Error e = csv_fail("1,0,0\n0,1,0\n0,zero,1\n0,0,0\n");
  EXPECT_HAS(e.message, "cal.csv:3:2: non-numeric value \"zero\" in row 3 of the matrix, field 2");
  e = csv_fail("1,0,0\n0,1,0\n0,0,1\n0,,0\n");
  EXPECT_HAS(e.message, "cal.csv:4:2: empty field in the bias row");
  e = csv_fail("1,0,0\n0,nan,0\n0,0,1\n0,0,0\n");
  EXPECT_HAS(e.message, "cal.csv:2:2: value \"nan\" is NaN");
  e = csv_fail("1,0,0\n0,1,0\n0,0,1\n0,0,-inf\n");
  EXPECT_HAS(e.message, "cal.csv:4:3: value \"-inf\" is infinite");
  e = csv_fail("1e400,0,0\n0,1,0\n0,0,1\n0,0,0\n");
  EXPECT_HAS(e.message, "cal.csv:1:1: value \"1e400\" is out of the range of a double");
  e = csv_fail("# c\n1,2,3\n2,4,6\n0,0,1\n0,0,0\n");
  EXPECT_HAS(e.message, "cal.csv:2:1: the matrix is singular");
}

TEST(CalibrationIo, SaveCsvRejectsNonFinite) {
  const std::string dir = scratch("csvbad");
  TriadCalibration c;
  c.b[2] = std::nan("");
  const Status st = save_calibration_csv(dir + "/x.csv", c);
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(st.error().message, "not finite");
  EXPECT_TRUE(fs::is_empty(dir));
}

// ------------------------------------------------------------ load_calibration

TEST(CalibrationIo, LoadCalibrationChoosesTheFormat) {
  const std::string dir = scratch("choose");
  TriadCalibration c;
  c.S = Mat3::Identity() * 1.5;
  c.b = Vec3(1, 2, 3);
  CalibrationFile f;
  f.gyroscope = CalibrationBlock{c, 1.0, "static"};
  const std::string json = to_json(f);
  const std::string csv = to_csv(c);
  // .txt, like every name but .json and .csv, is read by its content (the old
  // rule read .txt as CSV, so JSON written to cal.txt did not read back).
  for (const std::string name : {"a.json", "a.JSON", "a.cal", "noext", "a.txt", "a.TXT"}) {
    const std::string path = write_tmp("calio_choose/" + name, json);
    auto r = load_calibration(path);
    ASSERT_TRUE(r.ok()) << name << ": " << r.error().message;
    ASSERT_TRUE(r->gyroscope.has_value()) << name;
    EXPECT_FALSE(r->accelerometer.has_value());
    EXPECT_EQ(r->gyroscope->cal.S, c.S);
    EXPECT_EQ(r->gyroscope->method, "static");
  }
  for (const std::string name : {"b.csv", "b.CSV", "b.txt", "b.cal", "dir.x/noext"}) {
    fs::create_directories(fs::path(dir) / fs::path(name).parent_path());
    const std::string path = write_tmp("calio_choose/" + name, "# S, b\n" + csv);
    auto r = load_calibration(path);
    ASSERT_TRUE(r.ok()) << name << ": " << r.error().message;
    ASSERT_TRUE(r->accelerometer.has_value()) << name;
    EXPECT_EQ(r->accelerometer->cal.S, c.S);
    EXPECT_EQ(r->accelerometer->cal.b, c.b);
    EXPECT_EQ(r->accelerometer->gravity, 1.0);
  }
  // The extension wins over the content: JSON text in a .csv file is a CSV error.
  const std::string wrong = write_tmp("calio_choose/wrong.csv", json);
  auto w = load_calibration(wrong);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().code, ErrorCode::parse);
  EXPECT_HAS(w.error().message, wrong + ":1:");
  EXPECT_HAS(w.error().message,
             "the file holds JSON text, but a .csv file is read as the "
             "reference CSV: name it .json");
  const std::string wrong_upper = write_tmp("calio_choose/wrong.CSV", json);
  EXPECT_ERROR(load_calibration(wrong_upper), ErrorCode::parse, "name it .json");
  auto missing = load_calibration(dir + "/none.json");
  EXPECT_EQ(missing.error().code, ErrorCode::io);
  EXPECT_HAS(missing.error().message, "No such file or directory");
}

TEST(CalibrationIo, LoadErrorsNameTheFile) {
  const std::string path = write_tmp("calio_named.json", "{\"format\": \"imucal-calibration\"}");
  auto r = load_calibration_json(path);
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, path + ":1:1: missing key \"version\"");
  EXPECT_EQ(r.error().code, ErrorCode::parse);
  const std::string csv = write_tmp("calio_named.csv", "1,2\n");
  auto c = load_calibration_csv(csv);
  ASSERT_FALSE(c.ok());
  EXPECT_HAS(c.error().message, csv + ":1:3: expected 3 fields");
  EXPECT_EQ(c.error().code, ErrorCode::parse);
}

// ------------------------------------------------------------ duplicate keys, nesting (issue 14:
// 8, 13)

TEST(CalibrationIo, RejectsDuplicateKeys) {
  // A key given twice in one object was accepted, the last one winning.
  std::string text = replaced(kGoodJson, "\"bias\": [0.01, -0.02, 0.03],",
                              "\"bias\": [0.01, -0.02, 0.03], \"bias\": [9, 9, 9],");
  Error e = json_fail(text);
  const std::string first = pos_of(text, "\"bias\"");
  EXPECT_EQ(e.message, "cal.json:" + pos_of(text, "\"bias\"", 1) +
                           ": accelerometer.bias: duplicate key \"bias\" (first given at line " +
                           first.substr(0, first.find(':')) + ", column " +
                           first.substr(first.find(':') + 1) + ")");
  // A whole block twice.
  text = replaced(kGoodJson, "\"gyroscope\": {", "\"accelerometer\": {");
  e = json_fail(text);
  EXPECT_HAS(e.message, "cal.json:" + pos_of(text, "\"accelerometer\"", 1) +
                            ": accelerometer: duplicate key \"accelerometer\" (first given at "
                            "line 5, column 3)");
  // The same key spelled with an escape, in an ignored object too.
  text = replaced(kGoodJson, "\"version\": 1,", "\"version\": 1, \"vers\\u0069on\": 1,");
  e = json_fail(text);
  EXPECT_HAS(e.message,
             "cal.json:3:17: version: duplicate key \"version\" (first given at line "
             "3, column 3)");
  text = replaced(kGoodJson, "{\"a\": [1, 2],", "{\"a\": [1, 2], \"a\": 3,");
  e = json_fail(text);
  EXPECT_HAS(e.message, "accelerometer.future.a: duplicate key \"a\"");
  // Keys that differ are fine, equal keys in different objects too.
  auto ok = parse_calibration_json(
      replaced(kGoodJson, "\"comment\": \"extra keys are ignored\",",
               "\"comment\": {\"bias\": 1, \"Bias\": 2}, \"bias\": {\"bias\": 3},"),
      "cal.json");
  EXPECT_TRUE(ok.ok()) << ok.error().message;
}

TEST(CalibrationIo, NestingDepthIsCapped) {
  // The 65th '[' is at column 65; the 65th '{' of `{"a":` repeated at 64 * 5 + 1.
  // Each file is read in a child process whose memory is measured and capped
  // (tests/memory_probe.hpp).
  const std::string dir = scratch("deep");
  struct Case {
    std::string unit;
    bool closed;
    std::string where;
  };
  for (const Case& c : {Case{"[", true, "1:65"}, Case{"[", false, "1:65"},
                        Case{"{\"a\":", true, "1:321"}, Case{"{\"a\":", false, "1:321"}}) {
    const std::string path = dir + "/deep.json";
    write_tmp("calio_deep/deep.json", test::deeply_nested(c.unit, 100000, c.closed));
    const test::ChildMemory m = test::run_measuring_memory(
        [&] {
          auto r = load_calibration(path);
          return r.ok() ? std::string("parsed") : r.error().message;
        },
        1024);
    ASSERT_TRUE(m.ran) << c.unit << ": " << m.failure;
    EXPECT_EQ(m.result,
              path + ":" + c.where + ": nesting deeper than 64 levels of arrays and objects")
        << c.unit;
    EXPECT_LT(m.peak_growth_kb, 100 * 1024) << c.unit;
  }
  EXPECT_EQ(json_fail("{\"format\": \"imucal-calibration\",\n \"x\": " +
                      test::deeply_nested("[", 70) + "}")
                .message,
            "cal.json:2:70: nesting deeper than 64 levels of arrays and objects");
  // 64 levels are within the limit: the error is then about the content.
  EXPECT_HAS(json_fail(test::deeply_nested("[", 64)).message,
             "cal.json:1:1: expected a JSON object at the top level");
  EXPECT_HAS(json_fail(test::deeply_nested("[", 65)).message, "cal.json:1:65: nesting");
}

// ------------------------------------------------------------ save_calibration (issue 14: 6, 7)

CalibrationFile one_block(const char* which, double gravity = 1.0) {
  TriadCalibration c;
  c.S << 1.01, 0.002, -0.003, 0.0, 0.99, 0.004, 0.0, 0.0, 1.02;
  c.b = Vec3(0.01, -0.02, 0.03);
  CalibrationFile f;
  const CalibrationBlock b{c, gravity, "test"};
  if (std::string(which) == "accelerometer") f.accelerometer = b;
  if (std::string(which) == "gyroscope") f.gyroscope = b;
  if (std::string(which) == "magnetometer") f.magnetometer = b;
  return f;
}

TEST(CalibrationIo, SaveCalibrationWritesWhatLoadCalibrationReads) {
  const std::string dir = scratch("save");
  // JSON for .json in any case, with every block kept.
  CalibrationFile all = one_block("accelerometer", 9.80665);
  all.gyroscope = one_block("gyroscope").gyroscope;
  all.magnetometer = one_block("magnetometer", 48.5).magnetometer;
  for (const std::string name : {"a.json", "b.JSON", "c.Json", "d.x.json"}) {
    const std::string path = dir + "/" + name;
    ASSERT_TRUE(save_calibration(path, all).ok()) << name;
    EXPECT_EQ(read_file(path), to_json(all)) << name;
    auto back = load_calibration(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(to_json(*back), to_json(all)) << name;
  }
  // The reference CSV for .csv in any case: an accelerometer of gravity 1.
  const CalibrationFile acc = one_block("accelerometer");
  for (const std::string name : {"e.csv", "f.CSV", "g.Csv"}) {
    const std::string path = dir + "/" + name;
    ASSERT_TRUE(save_calibration(path, acc).ok()) << name;
    EXPECT_EQ(read_file(path), to_csv(acc.accelerometer->cal)) << name;
    auto back = load_calibration(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    ASSERT_TRUE(back->accelerometer.has_value());
    EXPECT_FALSE(back->gyroscope || back->magnetometer);
    expect_bit_equal(back->accelerometer->cal, acc.accelerometer->cal);
    EXPECT_EQ(back->accelerometer->gravity, 1.0);
  }
}

TEST(CalibrationIo, SaveCalibrationRefusesOtherNames) {
  const std::string dir = scratch("savenames");
  const CalibrationFile acc = one_block("accelerometer");
  // cal.txt and cal.CSV came out as JSON before and then read as CSV.
  const std::string accepted =
      "a calibration file is named .json (the imucal JSON, any block) or .csv (the reference "
      "CSV, an accelerometer block only)";
  for (const std::string name : {"cal.txt", "cal.cal", "cal.", "cal.json.bak", "cal.csv~"}) {
    const std::string path = dir + "/" + name;
    const Status st = save_calibration(path, acc);
    ASSERT_FALSE(st.ok()) << name;
    EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
    EXPECT_HAS(st.error().message, "cannot write '" + path + "': unknown extension \"");
    EXPECT_HAS(st.error().message, accepted);
  }
  EXPECT_EQ(save_calibration(dir + "/cal.txt", acc).error().message,
            "cannot write '" + dir + "/cal.txt': unknown extension \".txt\"; " + accepted);
  // No extension: a regular file, a missing one, a folder with a dot in its name.
  write_tmp("calio_savenames/existing", "x");
  fs::create_directories(dir + "/dir.json");
  for (const std::string name : {"calibration", "existing", "dir.json/cal"}) {
    const std::string path = dir + "/" + name;
    const Status st = save_calibration(path, acc);
    ASSERT_FALSE(st.ok()) << name;
    EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
    EXPECT_EQ(st.error().message, "cannot write '" + path + "': no extension; " + accepted +
                                      " (a device, a FIFO or - get JSON)");
  }
  EXPECT_EQ(read_file(dir + "/existing"), "x");
  // Devices, FIFOs and the standard streams by name are JSON. Seen here
  // without writing to the machine's devices or the test's output: an empty
  // calibration gets past the name to the JSON writer's check.
  for (const std::string name :
       {"-", "/dev/null", "/dev/stdout", "/dev/stderr", "/dev/fd/1", "/proc/self/fd/2"}) {
    const Status st = save_calibration(name, CalibrationFile{});
    ASSERT_FALSE(st.ok()) << name;
    EXPECT_EQ(st.error().message, "cannot write '" + name + "': the calibration has no block");
  }
  EXPECT_ERROR(save_calibration(dir + "/calibration", CalibrationFile{}),
               ErrorCode::invalid_argument, "no extension");
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);  // only "existing": nothing was written

  // The format functions refuse a name that load_calibration() reads as the other format.
  const Status j = save_calibration_json(dir + "/x.CSV", acc);
  EXPECT_EQ(j.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(j.error().message,
             "x.CSV' as JSON: a .csv calibration file is read as the "
             "reference CSV; name it .json");
  const Status c = save_calibration_csv(dir + "/x.json", acc.accelerometer->cal);
  EXPECT_EQ(c.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(c.error().message,
             "x.json' as the reference CSV: a .json calibration file is read "
             "as JSON; name it .csv");
}

TEST(CalibrationIo, SaveCalibrationToAFifoWithoutExtensionWritesJson) {
  const std::string dir = scratch("fifo");
  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  // A reader, so that writing into the FIFO does not wait for one.
  const int rd = open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(rd, 0);
  const CalibrationFile mag = one_block("magnetometer", 48.5);
  const Status st = save_calibration(fifo, mag);
  ASSERT_TRUE(st.ok()) << st.error().message;
  std::string got;
  char buf[4096];
  for (ssize_t n; (n = read(rd, buf, sizeof buf)) > 0;)
    got.append(buf, static_cast<std::size_t>(n));
  close(rd);
  // (a writer that replaces the FIFO by a file leaves the text there instead)
  if (got.empty()) got = read_file(fifo);
  EXPECT_EQ(got, to_json(mag));
}

TEST(CalibrationIo, SaveCalibrationCsvHoldsAnAccelerometerOnly) {
  const std::string dir = scratch("savecsv");
  const std::string path = dir + "/cal.csv";
  // An ellipsoid magnetometer calibration saved as CSV was later read as an
  // accelerometer calibration.
  Status st = save_calibration(path, one_block("magnetometer", 48.5));
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(st.error().message,
            "cannot write '" + path +
                "': the reference CSV format holds an accelerometer calibration only; save the "
                "magnetometer block as .json");
  st = save_calibration(path, one_block("gyroscope"));
  EXPECT_HAS(st.error().message, "save the gyroscope block as .json");
  CalibrationFile both = one_block("accelerometer");
  both.gyroscope = one_block("gyroscope").gyroscope;
  both.magnetometer = one_block("magnetometer").magnetometer;
  st = save_calibration(dir + "/both.CSV", both);
  EXPECT_HAS(st.error().message, "save the gyroscope and magnetometer blocks as .json");
  // The CSV holds no gravity: one other than 1 would not read back.
  st = save_calibration(path, one_block("accelerometer", 9.80665));
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(st.error().message,
             "the reference CSV format holds no gravity, and this "
             "accelerometer calibration is to gravity 9.80665");
  EXPECT_HAS(st.error().message, "save it as .json");
  EXPECT_EQ(save_calibration(path, CalibrationFile{}).error().code, ErrorCode::invalid_argument);
  EXPECT_TRUE(fs::is_empty(dir));
  // The same calibrations go to JSON whole.
  ASSERT_TRUE(save_calibration(dir + "/cal.json", both).ok());
  EXPECT_EQ(to_json(*load_calibration(dir + "/cal.json")), to_json(both));
}

}  // namespace
}  // namespace imucal

namespace imucal {
namespace {

TEST(CalibrationIo, GyroscopeGSensitivityAndUnitsRoundTrip) {
  const std::string dir = scratch("gsens");
  std::mt19937_64 rng(7);
  CalibrationFile f;
  f.accelerometer = CalibrationBlock{random_triad(rng), 9.81, "ferraris"};
  f.accelerometer->input_unit = "counts";
  f.accelerometer->output_unit = "m/s^2";
  f.gyroscope = CalibrationBlock{random_triad(rng), 1.0, "ferraris"};
  Mat3 K;
  K << 0.0022926499308660976, -0.016134632407810497, 0.018465435717563698, 0.0138737, 0.0054436,
      -0.0088124, -0.0092591, 0.0085063, -0.0039353;
  f.gyroscope->g_sensitivity = K;
  f.gyroscope->output_unit = "deg/s";  // input left unstated
  const std::string path = dir + "/g.json";
  ASSERT_TRUE(save_calibration_json(path, f).ok());
  const std::string text = read_file(path);
  EXPECT_HAS(text, "\"units\": {\"input\": \"counts\", \"output\": \"m/s^2\"}") << text;
  EXPECT_HAS(text, "\"units\": {\"output\": \"deg/s\"}");
  auto back = load_calibration_json(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_TRUE(back->gyroscope->g_sensitivity.has_value());
  for (int i = 0; i < 9; ++i)
    EXPECT_EQ(bits(back->gyroscope->g_sensitivity->data()[i]), bits(K.data()[i]));
  EXPECT_EQ(back->gyroscope->output_unit, "deg/s");
  EXPECT_EQ(back->gyroscope->input_unit, "");
  EXPECT_EQ(back->accelerometer->input_unit, "counts");
  EXPECT_FALSE(back->accelerometer->g_sensitivity.has_value());
  EXPECT_EQ(to_json(*back), text);

  // A file of the old version (no units, no g-sensitivity) reads as before.
  const std::string old_file = R"({"format": "imucal-calibration", "version": 1,
    "gyroscope": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [1, 2, 3]}})";
  auto o = parse_calibration_json(old_file, "old.json");
  ASSERT_TRUE(o.ok()) << o.error().message;
  EXPECT_FALSE(o->gyroscope->g_sensitivity.has_value());
  EXPECT_EQ(o->gyroscope->output_unit, "");
}

TEST(CalibrationIo, RejectsBadGSensitivityAndUnits) {
  const std::string head = R"({"format": "imucal-calibration", "version": 1, )";
  const std::string acc =
      R"("accelerometer": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0, 0, 0]})";
  const std::string gyro =
      R"("gyroscope": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0, 0, 0], )";
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {head + gyro + R"("g_sensitivity": [[1, 0, 0], [0, 1, 0]]}, )" + acc + "}",
       "gyroscope.g_sensitivity: expected a 3x3 array of numbers"},
      {head + gyro + R"("g_sensitivity": [[1, 0, 0], [0, 1, 0], [0, "x", 0]]}, )" + acc + "}",
       "gyroscope.g_sensitivity[2][1]: expected a number, found string"},
      {head + gyro + R"("g_sensitivity": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}})",
       "gyroscope.g_sensitivity: needs the accelerometer block"},
      {head +
           R"("accelerometer": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0, 0, 0], "g_sensitivity": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}})",
       "accelerometer.g_sensitivity: only the gyroscope block has a g-sensitivity"},
      {head + gyro + R"("units": "rad/s"}})", "gyroscope.units: expected an object"},
      {head + gyro + R"("units": {"output": 1}}})", "gyroscope.units.output: expected a string"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    auto r = parse_calibration_json(c.text, "c.json");
    ASSERT_FALSE(r.ok());
    EXPECT_HAS(r.error().message, c.expect);
    EXPECT_EQ(r.error().code, ErrorCode::parse);
    EXPECT_EQ(r.error().message.rfind("c.json:1:", 0), 0u) << r.error().message;
  }
  CalibrationFile f;
  f.gyroscope = CalibrationBlock{TriadCalibration{}, 1.0, "ferraris"};
  f.gyroscope->g_sensitivity = Mat3::Identity();
  const Status st = save_calibration_json(scratch("gsens_bad") + "/x.json", f);
  ASSERT_FALSE(st.ok());
  EXPECT_HAS(st.error().message, "needs the accelerometer block");
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
}

}  // namespace
}  // namespace imucal

namespace imucal {
namespace {

TEST(CalibrationIo, NoiseModelRoundTripsAndIsChecked) {
  CalibrationFile f;
  f.gyroscope = CalibrationBlock{TriadCalibration{}, 1.0, "ferraris"};
  NoiseModel n;
  n.unit = "rad/s";
  n.sample_rate_hz = 100.0;
  n.duration_s = 7200.0;
  AxisNoise ax;
  ax.channel = "gx";
  ax.white_noise.status = NoiseFigureStatus::ok;
  ax.white_noise.value = 8.7e-5;
  ax.white_noise.rel_error = 0.004;
  ax.white_noise.tau_s = 1.0;
  ax.white_noise.region_begin_s = 0.01;
  ax.white_noise.region_end_s = 20.48;
  ax.bias_instability.status = NoiseFigureStatus::ok;
  ax.bias_instability.value = 1.0 / 3.0;
  ax.bias_instability.tau_s = 163.84;
  ax.rate_random_walk.tau_s = 3.0;
  ax.rate_random_walk.note = "not reached: \"no +1/2 slope\"; record longer than 14400 s";
  ax.rate_random_walk.needed_duration_s = 14400.0;
  ax.rate_random_walk_bound = 2.5e-6;
  n.axes = {ax, ax};
  n.axes[1].channel = "gy";
  f.gyroscope->noise = n;
  const std::string text = to_json(f);
  auto back = parse_calibration_json(text, "n.json");
  ASSERT_TRUE(back.ok()) << back.error().message << "\n" << text;
  ASSERT_TRUE(back->gyroscope->noise.has_value());
  const NoiseModel& b = *back->gyroscope->noise;
  EXPECT_EQ(b.unit, "rad/s");
  ASSERT_EQ(b.axes.size(), 2u);
  EXPECT_EQ(b.axes[1].channel, "gy");
  EXPECT_EQ(*b.axes[0].white_noise.value, 8.7e-5);
  EXPECT_EQ(*b.axes[0].bias_instability.value, 1.0 / 3.0);
  EXPECT_EQ(b.axes[0].white_noise.region_end_s, 20.48);
  EXPECT_FALSE(b.axes[0].rate_random_walk.value.has_value());
  EXPECT_EQ(b.axes[0].rate_random_walk.status, NoiseFigureStatus::not_reached);
  EXPECT_EQ(b.axes[0].rate_random_walk.note, ax.rate_random_walk.note);
  EXPECT_EQ(b.axes[0].rate_random_walk.needed_duration_s, 14400.0);
  EXPECT_EQ(b.axes[0].rate_random_walk_bound, 2.5e-6);
  EXPECT_EQ(to_json(*back), text);

  const std::string head =
      R"({"format": "imucal-calibration", "version": 1, "gyroscope": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0, 0, 0], "noise": )";
  const std::string fig_ok = R"({"status": "ok", "value": 1.0, "tau_s": 1.0})";
  struct Case {
    std::string noise, expect;
  };
  const Case cases[] = {
      {"[]", "gyroscope.noise: expected an object"},
      {R"({"unit": "rad/s"})", "gyroscope.noise: missing key \"axes\""},
      {R"({"axes": [{"channel": "gx", "white_noise": )" + fig_ok + "}]}",
       "gyroscope.noise.axes[0]: missing key \"bias_instability\""},
      {R"({"axes": [{"white_noise": {"status": "fine"}, "bias_instability": )" + fig_ok +
           R"(, "rate_random_walk": )" + fig_ok + "}]}",
       "gyroscope.noise.axes[0].white_noise.status: \"status\" must be \"ok\" or \"not_reached\""},
      {R"({"axes": [{"white_noise": {"status": "ok", "value": null}, "bias_instability": )" +
           fig_ok + R"(, "rate_random_walk": )" + fig_ok + "}]}",
       "white_noise.value: a figure with status \"ok\" needs a value"},
      {R"({"axes": [{"white_noise": {"status": "not_reached", "value": 3}, "bias_instability": )" +
           fig_ok + R"(, "rate_random_walk": )" + fig_ok + "}]}",
       "white_noise.value: a figure that was not reached has no value (null)"},
      {R"({"axes": [{"white_noise": {"status": "ok", "value": "1"}, "bias_instability": )" +
           fig_ok + R"(, "rate_random_walk": )" + fig_ok + "}]}",
       "white_noise.value: expected a number or null, found string"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.noise);
    auto r = parse_calibration_json(head + c.noise + "}}", "n.json");
    ASSERT_FALSE(r.ok());
    EXPECT_HAS(r.error().message, c.expect);
    EXPECT_EQ(r.error().code, ErrorCode::parse);
  }
}

}  // namespace
}  // namespace imucal
