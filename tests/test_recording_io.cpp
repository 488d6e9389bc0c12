// Tests of recording_io.hpp (CSV recordings) and detail/file_util.hpp.
#include "imucal/recording_io.hpp"

#include "imucal/csv_stream.hpp"

#include <gtest/gtest.h>

#include <algorithm>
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
#include "test_util.hpp"

namespace imucal {
namespace {

namespace fs = std::filesystem;
using test::bits;
using test::read_file;
using test::tmp_dir;
using test::write_tmp;

// Parses text that must fail with `code` (a parse error unless said);
// returns the error.
Error parse_fail(const std::string& text, const CsvReadOptions& opt = {},
                 const std::string& src = "rec.csv", ErrorCode code = ErrorCode::parse) {
  auto r = parse_recording_csv(text, src, opt);
  EXPECT_FALSE(r.ok()) << "parsed unexpectedly:\n" << text;
  if (r.ok()) return Error{};
  EXPECT_EQ(r.error().code, code) << r.error().message;
  return r.error();
}

// A fresh scratch folder for one test.
std::string scratch(const std::string& name) { return test::scratch_dir("recio_" + name); }

bool has_temp_files(const std::string& dir) { return !test::temp_files(dir).empty(); }

// ------------------------------------------------------------ column names

TEST(RecordingIo, CanonicalColumnNames) {
  const std::pair<const char*, const char*> cases[] = {{"t", "t"},
                                                       {"Time", "t"},
                                                       {" timestamp ", "t"},
                                                       {"t_s", "t"},
                                                       {"time_s", "t"},
                                                       {"time (s)", "t"},
                                                       {"\"t\"", "t"},
                                                       {"ax", "ax"},
                                                       {"acc_x", "ax"},
                                                       {"AccX", "ax"},
                                                       {"accel_y", "ay"},
                                                       {"a_z", "az"},
                                                       {"acc_x_g", "ax"},
                                                       {"ax_g", "ax"},
                                                       {"acc_z_mps2", "az"},
                                                       {"acc_x_m/s^2", "ax"},
                                                       {"acc x (g)", "ax"},
                                                       {"acc_y [m/s^2]", "ay"},
                                                       {"gx", "gx"},
                                                       {"gyr_x", "gx"},
                                                       {"gyro_y", "gy"},
                                                       {"gyrz", "gz"},
                                                       {"g_x", "gx"},
                                                       {"gx_dps", "gx"},
                                                       {"gyr_y_rads", "gy"},
                                                       {"mx", "mx"},
                                                       {"mag_x", "mx"},
                                                       {"magy", "my"},
                                                       {"m_z", "mz"},
                                                       {"mx_ut", "mx"},
                                                       {"temp", "temp"},
                                                       {"temperature", "temp"},
                                                       {"temp_C", "temp"},
                                                       {"t_c", "temp"},
                                                       {"part", ""},
                                                       {"n_samples", ""},
                                                       {"x (g)", ""},
                                                       {"samples", ""},
                                                       {"", ""},
                                                       {"time (s)x (g)", ""}};
  for (const auto& [name, want] : cases) EXPECT_EQ(canonical_csv_column(name), want) << name;

  double scale = 0.0;
  EXPECT_EQ(canonical_csv_column("time_us", &scale), "t");
  EXPECT_EQ(scale, 1e-6);
  EXPECT_EQ(canonical_csv_column("t_us", &scale), "t");
  EXPECT_EQ(scale, 1e-6);
  EXPECT_EQ(canonical_csv_column("timestamp (us)", &scale), "t");
  EXPECT_EQ(scale, 1e-6);
  EXPECT_EQ(canonical_csv_column("time_ms", &scale), "t");
  EXPECT_EQ(scale, 1e-3);
  EXPECT_EQ(canonical_csv_column("t_s", &scale), "t");
  EXPECT_EQ(scale, 1.0);
  EXPECT_EQ(canonical_csv_column("ax_us", &scale), "ax");  // a unit on a non-time column
  EXPECT_EQ(scale, 1.0);
}

// ------------------------------------------------------------ known answers

TEST(RecordingIo, ParsesHeaderedCsvKnownAnswer) {
  CsvReadInfo info;
  auto r = parse_recording_csv("t,ax,ay,az\n0,1,2,3\n0.5,-4.25,5e-3,6\n", "k.csv", {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Recording& rec = *r;
  ASSERT_EQ(rec.size(), 2u);
  EXPECT_EQ(rec.t_s[0], 0.0);
  EXPECT_EQ(rec.t_s[1], 0.5);
  EXPECT_EQ(rec.accel[0], Vec3(1, 2, 3));
  EXPECT_EQ(rec.accel[1], Vec3(-4.25, 5e-3, 6));
  EXPECT_FALSE(rec.has_gyro());
  EXPECT_FALSE(rec.has_mag());
  EXPECT_FALSE(rec.has_temp());
  EXPECT_TRUE(info.has_header);
  EXPECT_EQ(info.header_line, 1u);
  EXPECT_EQ(info.first_data_line, 2u);
  EXPECT_EQ(info.data_rows, 2u);
  EXPECT_EQ(info.delimiter, ',');
  EXPECT_FALSE(info.time_from_sample_rate);
  ASSERT_EQ(info.columns.size(), 4u);
  EXPECT_EQ(info.columns[1].name, "ax");
  EXPECT_EQ(info.columns[1].canonical, "ax");
}

TEST(RecordingIo, AliasesUnitsAndAllChannels) {
  const std::string text =
      "time_s,acc_x_g,acc_y_g,acc_z_g,gyr_x_dps,gyr_y_dps,gyr_z_dps,mag_x_uT,mag_y_uT,mag_z_uT,"
      "temp_C,part\n"
      "1.5,0.1,0.2,0.3,1,2,3,10,20,30,25.5,x_a\n"
      "1.75,0.4,0.5,0.6,4,5,6,40,50,60,26,x_b\n";
  CsvReadInfo info;
  auto r = parse_recording_csv(text, "all.csv", {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 2u);
  ASSERT_TRUE(r->has_gyro());
  ASSERT_TRUE(r->has_mag());
  ASSERT_TRUE(r->has_temp());
  EXPECT_EQ(r->t_s[1], 1.75);
  EXPECT_EQ(r->accel[1], Vec3(0.4, 0.5, 0.6));
  EXPECT_EQ(r->gyro[0], Vec3(1, 2, 3));
  EXPECT_EQ(r->mag[1], Vec3(40, 50, 60));
  EXPECT_EQ(r->temp_C[0], 25.5);
  ASSERT_EQ(info.columns.size(), 12u);
  const char* want[] = {"t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz", "temp", ""};
  for (std::size_t i = 0; i < 12; ++i) EXPECT_EQ(info.columns[i].canonical, want[i]) << i;
  EXPECT_EQ(info.columns[11].name, "part");
  EXPECT_EQ(info.columns[0].name, "time_s");
}

TEST(RecordingIo, ColumnOrderIsFree) {
  auto r = parse_recording_csv("az,gyr_z,ay,gyr_y,t,ax,gyr_x\n3,6,2,5,0.1,1,4\n", "o.csv");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->t_s[0], 0.1);
  EXPECT_EQ(r->accel[0], Vec3(1, 2, 3));
  EXPECT_EQ(r->gyro[0], Vec3(4, 5, 6));
}

TEST(RecordingIo, UnknownColumnsAreNotParsed) {
  auto r =
      parse_recording_csv("part,t,ax,ay,az,note\nx_a,0,1,2,3,hello\nz_rot,1,4,5,6,\n", "u.csv");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->size(), 2u);
  EXPECT_EQ(r->accel[1], Vec3(4, 5, 6));
}

TEST(RecordingIo, Delimiters) {
  const char* texts[] = {
      "t;ax;ay;az\n0;1;2;3\n1;4;5;6\n", "t\tax\tay\taz\n0\t1\t2\t3\n1\t4\t5\t6\n",
      "t ax  ay az\n  0 1   2\t3  \n1 4 5 6\n", "t, ax, ay, az\n0, 1, 2, 3\n1 , 4 ,5 , 6\n"};
  const char want_delim[] = {';', '\t', ' ', ','};
  for (int k = 0; k < 4; ++k) {
    CsvReadInfo info;
    auto r = parse_recording_csv(texts[k], "d.csv", {}, &info);
    ASSERT_TRUE(r.ok()) << texts[k] << r.error().message;
    ASSERT_EQ(r->size(), 2u) << texts[k];
    EXPECT_EQ(r->accel[0], Vec3(1, 2, 3)) << texts[k];
    EXPECT_EQ(r->accel[1], Vec3(4, 5, 6)) << texts[k];
    EXPECT_EQ(info.delimiter, want_delim[k]);
  }
  CsvReadOptions opt;
  opt.delimiter = '|';
  auto r = parse_recording_csv("t|ax|ay|az\n0|1|2|3\n", "p.csv", opt);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->accel[0], Vec3(1, 2, 3));
}

TEST(RecordingIo, CrlfBomCommentsAndBlankLines) {
  const std::string text =
      "\xEF\xBB\xBF# logged by foo\r\n\r\nt,ax,ay,az\r\n# a comment\r\n0,1,2,3\r\n\r\n   "
      "\r\n1,4,5,6\r\n";
  CsvReadInfo info;
  auto r = parse_recording_csv(text, "crlf.csv", {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ(r->accel[1], Vec3(4, 5, 6));
  EXPECT_EQ(info.header_line, 3u);
  EXPECT_EQ(info.first_data_line, 5u);
  // No final newline.
  auto r2 = parse_recording_csv("t,ax,ay,az\n0,1,2,3", "nonl.csv");
  ASSERT_TRUE(r2.ok()) << r2.error().message;
  EXPECT_EQ(r2->accel[0], Vec3(1, 2, 3));
}

TEST(RecordingIo, HeaderlessWithColumnsAndSkips) {
  CsvReadOptions opt;
  opt.columns = {"ax", "-", "ay", "az"};
  opt.sample_rate_hz = 4.0;
  CsvReadInfo info;
  auto r = parse_recording_csv("1,junk,2,3\n4,more,5,6\n7,x,8,9\n", "h.csv", opt, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ(r->t_s[0], 0.0);
  EXPECT_EQ(r->t_s[1], 0.25);
  EXPECT_EQ(r->t_s[2], 0.5);
  EXPECT_EQ(r->accel[2], Vec3(7, 8, 9));
  EXPECT_FALSE(info.has_header);
  EXPECT_TRUE(info.time_from_sample_rate);
  EXPECT_EQ(info.columns[1].canonical, "");
}

TEST(RecordingIo, ColumnsOverrideABadHeader) {
  CsvReadOptions opt;
  opt.columns = {"t", "ax", "ay", "az"};
  CsvReadInfo info;
  auto r = parse_recording_csv("time (s)x (g),y (g),z (g)\n0.5,1,2,3\n0.75,4,5,6\n", "b.csv", opt,
                               &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ(r->t_s[0], 0.5);
  EXPECT_EQ(r->accel[1], Vec3(4, 5, 6));
  EXPECT_TRUE(info.has_header);
  EXPECT_EQ(info.header_line, 1u);
}

TEST(RecordingIo, SkipLines) {
  CsvReadOptions opt;
  opt.skip_lines = 2;
  auto r =
      parse_recording_csv("Title line, with comma\n1 2 3 4 5\nt,ax,ay,az\n0,1,2,3\n", "s.csv", opt);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 1u);
  EXPECT_EQ(r->accel[0], Vec3(1, 2, 3));
}

TEST(RecordingIo, SampleRateIgnoredWithTimeColumn) {
  CsvReadOptions opt;
  opt.sample_rate_hz = 100.0;
  CsvReadInfo info;
  auto r = parse_recording_csv("t,ax,ay,az\n3,1,2,3\n4,1,2,3\n", "r.csv", opt, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->t_s[0], 3.0);
  EXPECT_EQ(r->t_s[1], 4.0);
  EXPECT_FALSE(info.time_from_sample_rate);
}

TEST(RecordingIo, TimeUnits) {
  CsvReadInfo info;
  auto us =
      parse_recording_csv("time_us,ax,ay,az\n1000000,1,2,3\n1500000,1,2,3\n", "us.csv", {}, &info);
  ASSERT_TRUE(us.ok()) << us.error().message;
  EXPECT_EQ(us->t_s[0], 1.0);
  EXPECT_EQ(us->t_s[1], 1.5);
  EXPECT_EQ(info.time_scale, 1e-6);

  auto par = parse_recording_csv("time (ms),ax,ay,az\n1000,1,2,3\n", "ms.csv");
  ASSERT_TRUE(par.ok()) << par.error().message;
  EXPECT_EQ(par->t_s[0], 1.0);

  CsvReadOptions opt;  // an explicit time_scale wins over the suffix
  opt.time_scale = 1e-3;
  auto ex = parse_recording_csv("t_us,ax,ay,az\n2000,1,2,3\n", "x.csv", opt);
  ASSERT_TRUE(ex.ok()) << ex.error().message;
  EXPECT_EQ(ex->t_s[0], 2.0);
  auto plain = parse_recording_csv("t,ax,ay,az\n2000,1,2,3\n", "x.csv", opt);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->t_s[0], 2.0);
}

TEST(RecordingIo, NumberSyntax) {
  auto r = parse_recording_csv("t,ax,ay,az\n+1,-0,.5,5.\n2,1E3,\"7\",2.5e-3\n", "n.csv");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->t_s[0], 1.0);
  EXPECT_TRUE(std::signbit(r->accel[0].x()));
  EXPECT_EQ(r->accel[0], Vec3(0, 0.5, 5));
  EXPECT_EQ(r->accel[1], Vec3(1000, 7, 2.5e-3));
}

TEST(RecordingIo, ReadsFileAndReportsMissingFile) {
  const std::string path = write_tmp("recio_read.csv", "t,ax,ay,az\n0,1,2,3\n");
  auto r = read_recording_csv(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->accel[0], Vec3(1, 2, 3));

  const std::string missing = tmp_dir() + "/recio_no_such_file.csv";
  auto m = read_recording_csv(missing);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::io);
  EXPECT_EQ(m.error().message, "cannot open '" + missing + "': No such file or directory");
}

// ------------------------------------------------------------ rejections

TEST(RecordingIo, RejectsNonNumericField) {
  const Error e = parse_fail("t,ax,ay,az\n0,1,2,3\n1,1,abc,3\n");
  EXPECT_HAS(e.message, "rec.csv:3:3:");
  EXPECT_HAS(e.message, "non-numeric value \"abc\"");
  EXPECT_HAS(e.message, "column 3 \"ay\"");
}

TEST(RecordingIo, RejectsEmptyField) {
  const Error e = parse_fail("t,ax_g,ay_g,az_g\n0,1,,3\n");
  EXPECT_HAS(e.message, "rec.csv:2:3:");
  EXPECT_HAS(e.message, "empty field");
  EXPECT_HAS(e.message, "\"ay_g\"");
}

TEST(RecordingIo, RejectsRaggedRows) {
  Error e = parse_fail("t,ax,ay,az\n0,1,2,3\n1,1,2,3,4\n");
  EXPECT_HAS(e.message, "rec.csv:3:5:");
  EXPECT_HAS(e.message, "expected 4 fields, found 5");
  e = parse_fail("t,ax,ay,az\n0,1,2\n");
  EXPECT_HAS(e.message, "rec.csv:2:4:");
  EXPECT_HAS(e.message, "expected 4 fields, found 3");
  e = parse_fail("t,ax,ay,az\n0,1,2,3,\n");  // a trailing delimiter is an extra field
  EXPECT_HAS(e.message, "rec.csv:2:5:");
  EXPECT_HAS(e.message, "expected 4 fields, found 5");
}

TEST(RecordingIo, RejectsNanAndInf) {
  Error e = parse_fail("t,ax,ay,az\n0,1,2,3\n1,NaN,2,3\n");
  EXPECT_HAS(e.message, "rec.csv:3:2:");
  EXPECT_HAS(e.message, "is NaN");
  EXPECT_HAS(e.message, "\"ax\"");
  e = parse_fail("t,ax,ay,az\n0,1,2,inf\n");
  EXPECT_HAS(e.message, "rec.csv:2:4:");
  EXPECT_HAS(e.message, "is +Inf");
  e = parse_fail("t,ax,ay,az\n0,1,-Infinity,3\n");
  EXPECT_HAS(e.message, "rec.csv:2:3:");
  EXPECT_HAS(e.message, "is -Inf");
  e = parse_fail("t,ax,ay,az\n0,1,2,1e999\n");
  EXPECT_HAS(e.message, "rec.csv:2:4:");
  EXPECT_HAS(e.message, "overflows");
  e = parse_fail("t,ax,ay,az\n0,1,2,1e-999\n");
  EXPECT_HAS(e.message, "rec.csv:2:4:");
  EXPECT_HAS(e.message, "underflow");
  e = parse_fail("t,ax,ay,az,temp\nnan,1,2,3,4\n");  // also in the time column
  EXPECT_HAS(e.message, "rec.csv:2:1:");
  EXPECT_HAS(e.message, "is NaN");
}

TEST(RecordingIo, RejectsNonMonotonicTime) {
  Error e = parse_fail("t,ax,ay,az\n0.5,1,2,3\n# c\n0.5,1,2,3\n");
  EXPECT_HAS(e.message, "rec.csv:4:1:");
  EXPECT_HAS(e.message, "timestamp 0.5 is not greater than the previous one, 0.5 (line 2)");
  e = parse_fail("ax,ay,az,time_us\n1,2,3,100\n1,2,3,200\n1,2,3,150\n");
  EXPECT_HAS(e.message, "rec.csv:4:4:");
  EXPECT_HAS(e.message, "timestamp 150 is not greater than the previous one, 200 (line 3)");
  EXPECT_HAS(e.message, "\"time_us\"");
}

TEST(RecordingIo, RejectsEmptyFileAndNoDataRows) {
  Error e = parse_fail("");
  EXPECT_HAS(e.message, "rec.csv:1:1: empty file");
  e = parse_fail("# only a comment\n\n");
  EXPECT_HAS(e.message, "rec.csv:3:1:");
  EXPECT_HAS(e.message, "no header and no data rows");
  e = parse_fail("t,ax,ay,az\n");
  EXPECT_HAS(e.message, "rec.csv:2:1:");
  EXPECT_HAS(e.message, "no data rows after the header (line 1)");
  CsvReadOptions opt;
  opt.skip_lines = 5;
  e = parse_fail("t,ax,ay,az\n0,1,2,3\n", opt);
  EXPECT_HAS(e.message, "rec.csv:3:1:");
  EXPECT_HAS(e.message, "no header and no data rows");
}

TEST(RecordingIo, RejectsIncompleteAccelColumns) {
  const Error e = parse_fail("t,ax,gx,gy,gz,temp\n0,1,2,3,4,5\n");
  EXPECT_HAS(e.message, "rec.csv:1:1:");
  EXPECT_HAS(e.message, "incomplete accelerometer columns: found ax but not ay, az");
  EXPECT_HAS(e.message, "columns found: t, ax, gx, gy, gz, temp");
}

TEST(RecordingIo, RejectsPartialChannelGroups) {
  Error e = parse_fail("t,ax,ay,az,gyr_x,gyr_y\n0,1,2,3,4,5\n");
  EXPECT_HAS(e.message, "rec.csv:1:1:");
  EXPECT_HAS(e.message, "incomplete gyroscope columns: found gx, gy but not gz");
  e = parse_fail("t,ax,ay,az,mag_z\n0,1,2,3,4\n");
  EXPECT_HAS(e.message, "incomplete magnetometer columns: found mz but not mx, my");
}

TEST(RecordingIo, RejectsMissingTimeWithoutRate) {
  const Error e = parse_fail("n_samples,acc_x,acc_y,acc_z\n0,1,2,3\n");
  EXPECT_HAS(e.message, "rec.csv:1:1:");
  EXPECT_HAS(e.message, "no time column");
  EXPECT_HAS(e.message, "no sample rate given (--rate HZ)");
  EXPECT_EQ(e.message.find("CsvReadOptions"), std::string::npos) << e.message;
}

TEST(RecordingIo, RejectsHeaderlessWithoutColumns) {
  const Error e = parse_fail("\n0,1,2,3\n");
  EXPECT_HAS(e.message, "rec.csv:2:1:");
  EXPECT_HAS(e.message, "no header row");
  EXPECT_HAS(e.message, "(--columns, e.g. t,ax,ay,az)");
}

TEST(RecordingIo, RejectsDuplicateColumns) {
  const Error e = parse_fail("t,ax,ay,az,acc_x\n0,1,2,3,4\n");
  EXPECT_HAS(e.message, "rec.csv:1:5:");
  EXPECT_HAS(e.message, "both map to 'ax'");
  CsvReadOptions opt;
  opt.columns = {"ax", "ay", "az", "a_z"};
  opt.sample_rate_hz = 1.0;
  const Error o = parse_fail("1,2,3,4\n", opt, "rec.csv", ErrorCode::invalid_argument);
  EXPECT_HAS(o.message, "both map to 'az'");
}

TEST(RecordingIo, RejectsBadOptions) {
  CsvReadOptions opt;
  opt.sample_rate_hz = 0.0;
  Error e = parse_fail("t,ax,ay,az\n0,1,2,3\n", opt, "rec.csv", ErrorCode::invalid_argument);
  EXPECT_HAS(e.message, "rec.csv: the sample rate (--rate) must be finite and positive");
  opt = {};
  opt.time_scale = -1.0;
  e = parse_fail("t,ax,ay,az\n0,1,2,3\n", opt, "rec.csv", ErrorCode::invalid_argument);
  EXPECT_HAS(e.message, "time_scale");
  opt = {};
  opt.columns = {"t", "axx", "ay", "az"};
  e = parse_fail("0,1,2,3\n", opt, "rec.csv", ErrorCode::invalid_argument);
  EXPECT_HAS(e.message, "--columns: name 2 \"axx\" is not a known column name");
  opt = {};
  opt.delimiter = '.';
  e = parse_fail("t,ax,ay,az\n0,1,2,3\n", opt, "rec.csv", ErrorCode::invalid_argument);
  EXPECT_HAS(e.message, "delimiter");
}

// ------------------------------------------------------------ writing

TEST(RecordingIo, FormatKnownAnswer) {
  Recording rec;
  rec.t_s = {0.0, 0.01};
  rec.accel = {Vec3(1, 0.5, -2), Vec3(0.1, 1.0 / 3.0, 1e-300)};
  auto t = format_recording_csv(rec);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(*t, "t,ax,ay,az\n0,1,0.5,-2\n0.01,0.1,0.3333333333333333,1e-300\n");
  rec.gyro = {Vec3(1, 2, 3), Vec3(4, 5, 6)};
  rec.temp_C = {25.0, 25.5};
  t = format_recording_csv(rec);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(*t,
            "t,ax,ay,az,gx,gy,gz,temp\n0,1,0.5,-2,1,2,3,25\n"
            "0.01,0.1,0.3333333333333333,1e-300,4,5,6,25.5\n");
  rec.mag = {Vec3(7, 8, 9), Vec3(10, 11, 12)};
  rec.temp_C.clear();
  t = format_recording_csv(rec);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->substr(0, t->find('\n')), "t,ax,ay,az,gx,gy,gz,mx,my,mz");
}

Recording random_recording(std::size_t n, bool gyro, bool mag, bool temp, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> ex(-320, 280);
  const double specials[] = {1.0 / 3.0,
                             -2.0 / 3.0,
                             0.1,
                             -0.0,
                             0.0,
                             std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::min(),
                             -std::numeric_limits<double>::min() / 7.0,
                             std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::lowest(),
                             std::numeric_limits<double>::epsilon(),
                             9.80665,
                             123456789.123456789};
  auto value = [&](std::size_t i) {
    if (i % 5 == 0) return specials[(i / 5) % (sizeof specials / sizeof specials[0])];
    return std::ldexp(u(rng), ex(rng) % 60) * (i % 7 == 0 ? std::pow(10.0, ex(rng)) : 1.0);
  };
  auto vec = [&](std::size_t i) { return Vec3(value(i), value(i + 1), value(i + 2)); };
  Recording rec;
  double t = 1.0 / 3.0;
  for (std::size_t i = 0; i < n; ++i) {
    rec.t_s.push_back(t);
    t += 0.01 + 1e-3 * std::abs(u(rng));
    rec.accel.push_back(vec(i));
    if (gyro) rec.gyro.push_back(vec(i + 1));
    if (mag) rec.mag.push_back(vec(i + 2));
    if (temp) rec.temp_C.push_back(value(i + 3));
  }
  return rec;
}

void expect_bit_equal(const Recording& a, const Recording& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.has_gyro(), b.has_gyro());
  ASSERT_EQ(a.has_mag(), b.has_mag());
  ASSERT_EQ(a.has_temp(), b.has_temp());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(bits(a.t_s[i]), bits(b.t_s[i])) << i;
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(bits(a.accel[i][k]), bits(b.accel[i][k])) << i << " " << a.accel[i][k];
      if (a.has_gyro()) {
        EXPECT_EQ(bits(a.gyro[i][k]), bits(b.gyro[i][k])) << i;
      }
      if (a.has_mag()) {
        EXPECT_EQ(bits(a.mag[i][k]), bits(b.mag[i][k])) << i;
      }
    }
    if (a.has_temp()) {
      EXPECT_EQ(bits(a.temp_C[i]), bits(b.temp_C[i])) << i;
    }
  }
}

TEST(RecordingIo, WriteReadRoundTripIsBitExact) {
  const std::string dir = scratch("roundtrip");
  unsigned seed = 1;
  for (bool gyro : {false, true})
    for (bool mag : {false, true})
      for (bool temp : {false, true}) {
        const Recording rec = random_recording(500, gyro, mag, temp, seed++);
        const std::string path = dir + "/r" + std::to_string(seed) + ".csv";
        const Status st = write_recording_csv(path, rec);
        ASSERT_TRUE(st.ok()) << st.error().message;
        CsvReadInfo info;
        auto back = read_recording_csv(path, {}, &info);
        ASSERT_TRUE(back.ok()) << back.error().message;
        expect_bit_equal(rec, *back);
        EXPECT_EQ(info.data_rows, 500u);
      }
  EXPECT_FALSE(has_temp_files(dir));
}

TEST(RecordingIo, WriteRejectsInvalidRecordings) {
  const std::string dir = scratch("invalid");
  const std::string path = dir + "/bad.csv";
  Recording empty;
  Status st = write_recording_csv(path, empty);
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(st.error().message, "cannot write '" + path + "'");
  EXPECT_HAS(st.error().message, "empty");

  Recording rec;
  rec.t_s = {0.0, 1.0};
  rec.accel = {Vec3::Zero()};
  st = write_recording_csv(path, rec);
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_HAS(st.error().message, "accel");

  rec.accel = {Vec3::Zero(), Vec3(std::nan(""), 0, 0)};
  st = write_recording_csv(path, rec);
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);

  rec.accel = {Vec3::Zero(), Vec3::Zero()};
  rec.t_s = {1.0, 1.0};
  st = write_recording_csv(path, rec);
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(has_temp_files(dir));
}

TEST(RecordingIo, WriteIntoMissingDirectoryFailsAndLeavesNothing) {
  const std::string dir = scratch("missingdir");
  const std::string path = dir + "/no/such/dir/out.csv";
  Recording rec = random_recording(3, false, false, false, 7);
  const Status st = write_recording_csv(path, rec);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::io);
  EXPECT_HAS(st.error().message, "cannot write '" + path + "'");
  EXPECT_HAS(st.error().message, "No such file or directory");
  EXPECT_FALSE(fs::exists(dir + "/no"));
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(RecordingIo, FailedWriteKeepsPreviousFile) {
  const std::string dir = scratch("keep");
  const std::string path = dir + "/keep.csv";
  const std::string old = "t,ax,ay,az\n0,1,2,3\n";
  write_tmp("recio_keep/keep.csv", old);
  ASSERT_EQ(read_file(path), old);
  // Creating the temporary file fails (injected: as root no permission stops it).
  detail::inject_output_fault(detail::OutputFault::create_temp, ENOSPC);
  const Recording rec = random_recording(10, true, false, true, 3);
  const Status st = write_recording_csv(path, rec);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::io);
  EXPECT_HAS(st.error().message, "cannot write '" + path + "'");
  EXPECT_HAS(st.error().message, "No space left on device");
  EXPECT_EQ(read_file(path), old);
  EXPECT_FALSE(has_temp_files(dir));
  // A failing write leaves the old file too, and no temporary file.
  detail::inject_output_fault(detail::OutputFault::write, EIO);
  ASSERT_FALSE(write_recording_csv(path, rec).ok());
  EXPECT_EQ(read_file(path), old);
  EXPECT_FALSE(has_temp_files(dir));

  // Now it works, replaces the old content and leaves no temporary file.
  ASSERT_TRUE(write_recording_csv(path, rec).ok());
  auto back = read_recording_csv(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  expect_bit_equal(rec, *back);
  EXPECT_FALSE(has_temp_files(dir));
}

TEST(RecordingIo, FailedRenameRemovesTemporary) {
  const std::string dir = scratch("rename");
  const std::string target = dir + "/target.csv";
  write_tmp("recio_rename/target.csv", "old");
  detail::inject_output_fault(detail::OutputFault::rename, EXDEV);
  const Recording rec = random_recording(4, false, false, false, 5);
  const Status st = write_recording_csv(target, rec);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::io);
  EXPECT_HAS(st.error().message, "cannot rename");
  EXPECT_FALSE(has_temp_files(dir));
  EXPECT_EQ(read_file(target), "old");
}

TEST(RecordingIo, WriteOverDirectoryIsRefused) {
  const std::string dir = scratch("ontodir");
  const std::string target = dir + "/target.csv";
  fs::create_directory(target);
  write_tmp("recio_ontodir/target.csv/inside.txt", "x");
  const Status st = write_recording_csv(target, random_recording(4, false, false, false, 5));
  ASSERT_FALSE(st.ok());
  EXPECT_HAS(st.error().message, "is a directory");
  EXPECT_EQ(st.error().code, ErrorCode::invalid_argument);
  EXPECT_FALSE(has_temp_files(dir));
  EXPECT_EQ(read_file(target + "/inside.txt"), "x");
}

// ------------------------------------------------------------ file_util

TEST(RecordingIo, FileUtilReadErrorsAndAtomicWrite) {
  const std::string dir = scratch("futil");
  auto missing = detail::read_file_text(dir + "/nope.txt");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::io);
  EXPECT_EQ(missing.error().message,
            "cannot open '" + dir + "/nope.txt': No such file or directory");
  auto isdir = detail::read_file_text(dir);
  ASSERT_FALSE(isdir.ok());
  EXPECT_EQ(isdir.error().code, ErrorCode::io);
  EXPECT_HAS(isdir.error().message, "'" + dir + "'");

  const std::string path = dir + "/a.bin";
  const std::string data("bin\0ary\r\n", 9);
  ASSERT_TRUE(write_file_atomic(path, data).ok());
  auto back = detail::read_file_text(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, data);
  ASSERT_TRUE(write_file_atomic(path, "").ok());
  EXPECT_EQ(*detail::read_file_text(path), "");
  EXPECT_FALSE(has_temp_files(dir));
  EXPECT_EQ(write_file_atomic("", "x").error().code, ErrorCode::invalid_argument);
}

TEST(RecordingIo, FileUtilNumbers) {
  double x = 0.0;
  EXPECT_EQ(detail::parse_double("1.5", x), detail::NumberParse::ok);
  EXPECT_EQ(x, 1.5);
  EXPECT_EQ(detail::parse_double("+2", x), detail::NumberParse::ok);
  EXPECT_EQ(x, 2.0);
  EXPECT_EQ(detail::parse_double("+-2", x), detail::NumberParse::not_number);
  EXPECT_EQ(detail::parse_double("", x), detail::NumberParse::not_number);
  EXPECT_EQ(detail::parse_double("1.5x", x), detail::NumberParse::not_number);
  EXPECT_EQ(detail::parse_double("0x10", x), detail::NumberParse::not_number);
  EXPECT_EQ(detail::parse_double(" 1", x), detail::NumberParse::not_number);
  EXPECT_EQ(detail::parse_double("1e400", x), detail::NumberParse::overflow);
  EXPECT_EQ(detail::parse_double("-123456e395", x), detail::NumberParse::overflow);
  EXPECT_EQ(detail::parse_double("1e-400", x), detail::NumberParse::underflow);
  EXPECT_EQ(detail::parse_double("0.0001e-320", x), detail::NumberParse::underflow);
  EXPECT_EQ(detail::parse_double("5e-324", x), detail::NumberParse::ok);
  EXPECT_EQ(x, std::numeric_limits<double>::denorm_min());
  EXPECT_EQ(detail::parse_double("nan", x), detail::NumberParse::ok);
  EXPECT_TRUE(std::isnan(x));
  EXPECT_EQ(detail::format_double(0.1), "0.1");
  EXPECT_EQ(detail::format_double(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(detail::format_double(1e21), "1e+21");
  EXPECT_EQ(detail::format_double(-0.0), "-0");
  const auto p = detail::position_of_offset("ab\ncd\n", 4);
  EXPECT_EQ(p.line, 2u);
  EXPECT_EQ(p.column, 2u);
}

// ------------------------------------------- both readers, side by side (issue 14)

// A recording as the stream reader delivers it, chunk by chunk.
Result<Recording> read_streaming(const std::string& path, const CsvReadOptions& opt,
                                 std::size_t chunk_rows, CsvReadInfo* info = nullptr) {
  CsvStreamOptions so;
  so.csv = opt;
  auto r = CsvStreamReader::open(path, so);
  if (!r) return r.error();
  Recording rec;
  CsvChunk c;
  for (;;) {
    auto got = r->read(c, chunk_rows);
    if (!got) return got.error();
    if (*got == 0) break;
    EXPECT_TRUE(c.accel.empty() || c.accel.size() == 3 * c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
      rec.t_s.push_back(c.t_s[i]);
      if (!c.accel.empty())
        rec.accel.emplace_back(c.accel[3 * i], c.accel[3 * i + 1], c.accel[3 * i + 2]);
      if (!c.gyro.empty())
        rec.gyro.emplace_back(c.gyro[3 * i], c.gyro[3 * i + 1], c.gyro[3 * i + 2]);
      if (!c.mag.empty()) rec.mag.emplace_back(c.mag[3 * i], c.mag[3 * i + 1], c.mag[3 * i + 2]);
      if (!c.temp_C.empty()) rec.temp_C.push_back(c.temp_C[i]);
    }
  }
  if (info != nullptr) *info = r->info();
  return rec;
}

bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (bits(a[i][k]) != bits(b[i][k])) return false;
  return true;
}

// Reads `text` with parse_recording_csv(), read_recording_csv() of a file
// holding it, and CsvStreamReader over that file in chunks of 1, 3 and 4096
// rows; expects the same recording or the same error from all, and returns
// the first.
Result<Recording> read_both(const std::string& name, const std::string& text,
                            const CsvReadOptions& opt = {}, CsvReadInfo* info = nullptr) {
  const std::string path = write_tmp(name, text);
  CsvReadInfo i0;
  auto whole = parse_recording_csv(text, path, opt, &i0);
  std::vector<std::pair<std::string, Result<Recording>>> others;
  CsvReadInfo i1;
  others.emplace_back("read_recording_csv", read_recording_csv(path, opt, &i1));
  for (std::size_t rows : {std::size_t(1), std::size_t(3), std::size_t(4096)})
    others.emplace_back("stream " + std::to_string(rows), read_streaming(path, opt, rows));
  for (auto& [what, r] : others) {
    EXPECT_EQ(whole.ok(), r.ok()) << what << ": "
                                  << (r.ok() ? whole.error().message : r.error().message);
    if (!whole.ok() || !r.ok()) {
      if (!whole.ok() && !r.ok()) {
        EXPECT_EQ(whole.error().message, r.error().message) << what;
        EXPECT_EQ(whole.error().code, r.error().code) << what;
      }
      continue;
    }
    EXPECT_EQ(whole->size(), r->size()) << what;
    bool t_same = whole->t_s.size() == r->t_s.size();
    for (std::size_t k = 0; t_same && k < r->t_s.size(); ++k)
      t_same = bits(whole->t_s[k]) == bits(r->t_s[k]);
    EXPECT_TRUE(t_same) << what;
    EXPECT_TRUE(same_bits(whole->accel, r->accel)) << what;
    EXPECT_TRUE(same_bits(whole->gyro, r->gyro)) << what;
    EXPECT_TRUE(same_bits(whole->mag, r->mag)) << what;
    EXPECT_EQ(whole->temp_C.size(), r->temp_C.size()) << what;
  }
  if (whole.ok()) {
    EXPECT_EQ(i0.warnings, i1.warnings);
    EXPECT_EQ(i0.time_scale, i1.time_scale);
  }
  if (info != nullptr) *info = i0;
  return whole;
}

TEST(RecordingIoIssue14, MagnetometerOnlyRecording) {
  CsvReadInfo info;
  auto r = read_both("magonly.csv", "t,mx,my,mz\n0,10,20,30\n0.01,11,21,31\n0.02,12,22,-32\n", {},
                     &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->has_accel());
  EXPECT_FALSE(info.has_accel);
  ASSERT_TRUE(r->has_mag());
  EXPECT_EQ(r->size(), 3u);
  EXPECT_EQ(r->mag[2], Vec3(12, 22, -32));
  EXPECT_TRUE(r->validate().ok());
  // It writes and reads back without accelerometer columns.
  auto text = format_recording_csv(*r);
  ASSERT_TRUE(text.ok()) << text.error().message;
  EXPECT_EQ(text->substr(0, text->find('\n')), "t,mx,my,mz");
  auto back = parse_recording_csv(*text, "back.csv");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(same_bits(back->mag, r->mag));
  // Gyroscope only, too.
  auto g = read_both("gyroonly.csv", "t,gx,gy,gz\n0,1,2,3\n1,4,5,6\n");
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_FALSE(g->has_accel());
  EXPECT_TRUE(g->has_gyro());
}

TEST(RecordingIoIssue14, PointsWithoutTime) {
  const std::string text = "mx,my,mz\n10,20,30\n11,21,31\n12,22,32\n";
  auto no = read_both("points_notime.csv", text);
  ASSERT_FALSE(no.ok());
  EXPECT_HAS(no.error().message, "no time column");
  EXPECT_EQ(no.error().code, ErrorCode::parse);
  EXPECT_HAS(no.error().message, "--rate");
  CsvReadOptions opt;
  opt.allow_no_time = true;
  CsvReadInfo info;
  auto r = read_both("points_notime.csv", text, opt, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(info.time_from_index);
  EXPECT_FALSE(info.time_from_sample_rate);
  EXPECT_EQ(r->t_s, (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(r->mag[1], Vec3(11, 21, 31));
}

TEST(RecordingIoIssue14, RejectsFileWithoutSensorColumns) {
  auto r = read_both("nosensor.csv", "t,temp,x\n0,25,1\n1,25,2\n");
  ASSERT_FALSE(r.ok());
  EXPECT_HAS(r.error().message, ":1:1: no sensor columns");
  EXPECT_EQ(r.error().code, ErrorCode::parse);
  EXPECT_HAS(r.error().message, "columns found: t, temp, x");
}

TEST(RecordingIoIssue14, LongLineIsAnErrorWithItsNumber) {
  CsvReadOptions opt;
  opt.max_line_bytes = 100;
  const std::string text = "t,ax,ay,az\n0,1,2,3\n1," + std::string(200, '7') + ",2,3\n2,1,2,3\n";
  auto r = read_both("longline.csv", text, opt);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::parse);
  EXPECT_HAS(r.error().message, "longline.csv:3:1: line 3 is longer than 100 bytes");
  // A line of exactly the limit is read.
  const std::string fit = "t,ax,ay,az\n0,1,2,3\n1," + std::string(100 - 6, '7') + ",2,3\n";
  ASSERT_EQ(fit.size() - fit.rfind('\n', fit.size() - 2) - 2, 100u);
  EXPECT_TRUE(read_both("fitline.csv", fit, opt).ok());
  // The default limit (1 MiB) over a file with no line end at all: zero bytes
  // as /dev/zero gives them. Old readers took the whole file as one line.
  const std::string zeros(3u << 20, '\0');
  auto z = read_both("zeros.csv", zeros);
  ASSERT_FALSE(z.ok());
  EXPECT_HAS(z.error().message, "zeros.csv:1:1: line 1 is longer than 1048576 bytes");
  EXPECT_EQ(z.error().code, ErrorCode::parse);
  opt.max_line_bytes = 0;
  EXPECT_FALSE(read_both("longline.csv", text, opt).ok());
}

TEST(RecordingIoIssue14, CarriageReturnOnlyLineEnds) {
  CsvReadInfo info;
  auto r = read_both("mac.csv", "t,ax,ay,az\r0,1,2,3\r0.5,4,5,6\r", {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ(r->accel[1], Vec3(4, 5, 6));
  EXPECT_EQ(info.first_data_line, 2u);
  auto bad = read_both("mac_bad.csv", "t,ax,ay,az\r0,1,2,3\r0.5,4,x,6\r");
  ASSERT_FALSE(bad.ok());
  EXPECT_HAS(bad.error().message, "mac_bad.csv:3:3:");
  EXPECT_EQ(bad.error().code, ErrorCode::parse);
  // Mixed LF, CRLF and CR.
  auto mixed = read_both("mixed.csv", "t,ax,ay,az\n0,1,2,3\r\n1,4,5,6\r2,7,8,9\n3,1,1,1");
  ASSERT_TRUE(mixed.ok()) << mixed.error().message;
  EXPECT_EQ(mixed->size(), 4u);
}

TEST(RecordingIoIssue14, LineEndsAcrossTheReadBlocks) {
  // Rows around the stream reader's 1 MiB block boundary, with CRLF line ends
  // whose CR is the last byte of a block, and a bad row at the end: both
  // readers give the same rows and the same line number.
  for (std::size_t shift = 0; shift < 3; ++shift) {
    std::string text = "t,ax,ay,az\r\n";
    std::size_t i = 0;
    while (text.size() < (1u << 20) - 40) text += std::to_string(i++) + ",1,2,3\r\n";
    // Pad one row so that a CR falls on byte 2^20 - 1 (+ shift).
    std::string row = std::to_string(i++) + ",1,2,3";
    const std::size_t target = (1u << 20) - 1 + shift;
    while (text.size() + row.size() < target) row.insert(row.find(','), 1, ' ');
    text += row + "\r\n";
    for (int k = 0; k < 10; ++k) text += std::to_string(i++) + ",1,2,3\r\n";
    text += std::to_string(i++) + ",1,oops,3\r\n";
    auto r = read_both("blocks.csv", text);
    ASSERT_FALSE(r.ok());
    const std::size_t lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
    EXPECT_HAS(r.error().message, "blocks.csv:" + std::to_string(lines) + ":3:");
    EXPECT_EQ(r.error().code, ErrorCode::parse);
  }
}

TEST(RecordingIoIssue14, MessagesEscapeBinaryAndCutLongFields) {
  auto r = read_both("binary.csv", std::string("t,ax,ay,az\n0,1,\x01\x02\x7f"
                                               "ab\xff,3\n"));
  ASSERT_FALSE(r.ok());
  const std::string& m = r.error().message;
  EXPECT_HAS(m, "\"\\x01\\x02\\x7fab\\xff\"");
  for (char c : m) EXPECT_TRUE(static_cast<unsigned char>(c) >= 0x20) << m;
  // A valid UTF-8 name is shown as it is.
  auto u = read_both("utf8.csv",
                     "t,ax,ay,az,\xC2\xB5"
                     "x\n0,1,2,3,4\n");
  EXPECT_TRUE(u.ok());
  // A 1 MB field is cut to 40 characters and an ellipsis.
  const std::string big(1000000, 'q');
  auto b = read_both("bigfield.csv", "t,ax,ay,az\n0,1," + big + ",3\n");
  ASSERT_FALSE(b.ok());
  EXPECT_LT(b.error().message.size(), 300u) << b.error().message.substr(0, 300);
  EXPECT_HAS(b.error().message, "\"" + std::string(40, 'q') + "\xE2\x80\xA6\"");
  EXPECT_EQ(b.error().code, ErrorCode::parse);
}

TEST(RecordingIoIssue14, TimeUnitsFromNamesOptionsAndEpochStamps) {
  struct Case {
    const char* name;
    double scale;
  };
  for (const Case& c :
       {Case{"t_ms", 1e-3}, Case{"time_us", 1e-6}, Case{"timestamp_ns", 1e-9}, Case{"millis", 1e-3},
        Case{"micros", 1e-6}, Case{"nanos", 1e-9}, Case{"time (ms)", 1e-3}}) {
    CsvReadInfo info;
    const std::string text = std::string(c.name) + ",ax,ay,az\n0,1,2,3\n10,1,2,3\n20,1,2,3\n";
    auto r = read_both("unit.csv", text, {}, &info);
    ASSERT_TRUE(r.ok()) << c.name << ": " << r.error().message;
    EXPECT_EQ(info.time_scale, c.scale) << c.name;
    EXPECT_EQ(r->t_s[1], 10 * c.scale) << c.name;
  }
  // Nanoseconds since 1970 under a bare name: 100 Hz.
  std::string text = "t,ax,ay,az\n";
  for (int i = 0; i < 5; ++i)
    text += std::to_string(1765000000000000000LL + i * 10000000LL) + ",0,0,1\n";
  CsvReadInfo info;
  auto r = read_both("epoch.csv", text, {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(info.time_scale, 1e-9);
  EXPECT_NEAR(r->t_s[1] - r->t_s[0], 0.01, 1e-6);
  EXPECT_TRUE(info.warnings.empty()) << info.warnings.front();
  // An explicit unit wins over the name, both ways.
  CsvReadOptions opt;
  opt.time_unit = CsvTimeUnit::s;
  auto s = read_both("unit.csv", "t_ms,ax,ay,az\n0,1,2,3\n0.01,1,2,3\n", opt, &info);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(info.time_scale, 1.0);
  opt.time_unit = CsvTimeUnit::ms;
  auto ms = read_both("unit.csv", "t,ax,ay,az\n0,1,2,3\n10,1,2,3\n", opt, &info);
  ASSERT_TRUE(ms.ok());
  EXPECT_EQ(ms->t_s[1], 10 * 1e-3);
  EXPECT_TRUE(info.warnings.empty());
}

TEST(RecordingIoIssue14, WarnsOfAnImplausibleRate) {
  // Milliseconds under a column called t: 0.1 Hz read as seconds.
  std::string text = "t,ax,ay,az\n";
  for (int i = 0; i < 200; ++i) text += std::to_string(i * 10) + ",0,0,1\n";
  CsvReadInfo info;
  auto r = read_both("ms_as_s.csv", text, {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_HAS(info.warnings[0],
             "ms_as_s.csv: the time column \"t\", read as seconds, gives a "
             "sample rate of 0.1 Hz");
  EXPECT_HAS(info.warnings[0], "--time-scale");
  // A short file is checked at its end; seconds at 100 Hz are not warned of.
  auto few = read_both("few.csv", "t,ax,ay,az\n0,0,0,1\n10,0,0,1\n", {}, &info);
  ASSERT_TRUE(few.ok());
  EXPECT_EQ(info.warnings.size(), 1u);
  auto fine = read_both("fine.csv", "t,ax,ay,az\n0,0,0,1\n0.01,0,0,1\n0.02,0,0,1\n", {}, &info);
  ASSERT_TRUE(fine.ok());
  EXPECT_TRUE(info.warnings.empty());
}

TEST(RecordingIoIssue14, TruncatedLastLineIsDroppedWithAWarning) {
  CsvReadInfo info;
  auto r = read_both("cut.csv", "t,ax,ay,az\n0,1,2,3\n0.01,1,2,3\n0.02,1,2", {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->size(), 2u);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_HAS(info.warnings[0], "cut.csv:4:4: ragged row: expected 4 fields, found 3");
  EXPECT_HAS(info.warnings[0], "no line end");
  auto num = read_both("cut2.csv", "t,ax,ay,az\n0,1,2,3\n0.01,1,2,3e", {}, &info);
  ASSERT_TRUE(num.ok()) << num.error().message;
  EXPECT_EQ(num->size(), 1u);
  // A complete last line without line end is a row; a cut line with a line
  // end, or a last line with too many fields, is an error.
  auto whole = read_both("cut3.csv", "t,ax,ay,az\n0,1,2,3\n0.01,1,2,3", {}, &info);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(whole->size(), 2u);
  EXPECT_TRUE(info.warnings.empty());
  EXPECT_FALSE(read_both("cut4.csv", "t,ax,ay,az\n0,1,2,3\n0.01,1,2\n").ok());
  EXPECT_FALSE(read_both("cut5.csv", "t,ax,ay,az\n0,1,2,3\n0.01,1,2,3,4").ok());
}

TEST(RecordingIoIssue14, BootBannerBeforeTheHeaderIsSkippedWithAHint) {
  CsvReadInfo info;
  auto r = read_both("banner.csv",
                     "MPU6050 ready\nCalibrating... done\n\nt,ax,ay,az\n0,1,2,3\n0.01,1,2,3\n", {},
                     &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->size(), 2u);
  EXPECT_EQ(info.header_line, 4u);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_HAS(info.warnings[0], "banner.csv:4: the header is on line 4");
  EXPECT_HAS(info.warnings[0], "--skip-lines 3");
  // Without a header further down, the first line is the one reported.
  auto bad = read_both("nobanner.csv", "hello world\nfoo bar\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_HAS(bad.error().message, "nobanner.csv:1:1: no sensor columns");
  EXPECT_EQ(bad.error().code, ErrorCode::parse);
}

TEST(RecordingIoIssue14, ReadersAgreeOnEveryError) {
  const std::vector<std::string> texts = {
      "",
      "\n\n# c\n",
      "t,ax,ay,az\n",
      "t,ax,ay,az\n0,1,2",  // cut off: dropped, and then no data row
      "t,ax,ay,az\n0,1,2,3\n0,1,2,3\n",
      "t,ax,ay\n0,1,2\n",
      "t,ax,ay,az\n0,nan,2,3\n",
      "t,ax,ay,az\n0,1e999,2,3\n",
      "1,2,3,4\n",
      "t,ax,ax,az\n0,1,2,3\n",
      "t,ax,ay,az\n0,1,2,3\n1,1,2,3,4\n",
      "\xEF\xBB\xBFt,ax,ay,az\n0,1,,3\n",
      "\xEF\xBB\xBF",
  };
  for (std::size_t i = 0; i < texts.size(); ++i) {
    SCOPED_TRACE(i);
    auto r = read_both("agree.csv", texts[i]);
    EXPECT_FALSE(r.ok());
  }
}

// ------------------------------------------------------------ issue 18: input shapes

TEST(RecordingIoIssue18, RosPlotJugglerAndSketchNames) {
  struct Case {
    const char* name;
    const char* canonical;
    const char* unit;
    double time_scale;
  };
  const Case cases[] = {
      {"field.linear_acceleration.x", "ax", "m/s^2", 1.0},
      {"field.angular_velocity.y", "gy", "rad/s", 1.0},
      {"field.magnetic_field.z", "mz", "T", 1.0},
      {"/imu/linear_acceleration/x", "ax", "m/s^2", 1.0},
      {"/mavros/imu/data_raw/angular_velocity/z", "gz", "rad/s", 1.0},
      {"linear_acceleration.y", "ay", "m/s^2", 1.0},
      {"field.orientation.x", "", "", 1.0},
      {"/imu/orientation/w", "", "", 1.0},
      {"field.header.seq", "", "", 1.0},
      {"field.header.frame_id", "", "", 1.0},
      {"field.angular_velocity_covariance0", "", "", 1.0},
      {"nonlinear_acceleration.x", "", "", 1.0},  // not after a separator
      {"%time", "t", "", 1e-9},
      {"field.header.stamp", "t", "", 1e-9},
      {"/imu/header/stamp", "t", "", 1e-9},
      {"__time", "t", "", 1.0},
      {"AcX", "ax", "", 1.0},
      {"AcY", "ay", "", 1.0},
      {"AcZ", "az", "", 1.0},
      {"Tmp", "temp", "", 1.0},
      {"GyX", "gx", "", 1.0},
      {"GyY", "gy", "", 1.0},
      {"GyZ", "gz", "", 1.0},
      {"millis", "t", "", 1e-3},
      {"micros", "t", "", 1e-6},
      {"acc_x_m/s^2", "ax", "m/s^2", 1.0},
      {"acc_z_mps2", "az", "m/s^2", 1.0},
      {"acc x (g)", "ax", "g", 1.0},
      {"gx_dps", "gx", "deg/s", 1.0},
      {"gyr_y_rads", "gy", "rad/s", 1.0},
      {"gyro_z (deg/s)", "gz", "deg/s", 1.0},
      {"mx_ut", "mx", "uT", 1.0},
      {"ax", "ax", "", 1.0},
  };
  for (const Case& c : cases) {
    double scale = 0.0;
    EXPECT_EQ(canonical_csv_column(c.name, &scale), c.canonical) << c.name;
    EXPECT_EQ(scale, c.time_scale) << c.name;
    EXPECT_EQ(csv_column_unit(c.name), c.unit) << c.name;
  }
}

TEST(RecordingIoIssue18, RostopicEchoUsesTheStampInNanosecondsAndSiUnits) {
  // %time (received) is 0.4 ms after field.header.stamp (the sensor's): the stamp is the time.
  const std::string head =
      "%time,field.header.seq,field.header.stamp,field.header.frame_id,field.orientation.x,"
      "field.orientation.y,field.orientation.z,field.orientation.w,field.angular_velocity.x,"
      "field.angular_velocity.y,field.angular_velocity.z,field.linear_acceleration.x,"
      "field.linear_acceleration.y,field.linear_acceleration.z\n";
  std::string text = head;
  for (int i = 0; i < 4; ++i)
    text += std::to_string(1766361600000400000LL + i * 10000000LL) + "," + std::to_string(i) + "," +
            std::to_string(1766361600000000000LL + i * 10000000LL) +
            ",imu_link,0,0,0,1,0.01,-0.02,0.03,0.1,0.2,9.8\n";
  CsvReadInfo info;
  auto r = read_both("ros.csv", text, {}, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 4u);
  EXPECT_EQ(info.time_scale, 1e-9);
  EXPECT_EQ(info.time_unit_source, "the column name");
  EXPECT_NEAR(r->t_s[0], 1766361600.0, 1e-6);  // the stamp, not %time
  EXPECT_NEAR(r->t_s[1] - r->t_s[0], 0.01, 1e-6);
  EXPECT_EQ(r->accel[0], Vec3(0.1, 0.2, 9.8));
  EXPECT_EQ(r->gyro[0], Vec3(0.01, -0.02, 0.03));
  EXPECT_EQ(info.accel_unit, "m/s^2");
  EXPECT_EQ(info.gyro_unit, "rad/s");
  EXPECT_EQ(info.mag_unit, "");
  EXPECT_TRUE(info.warnings.empty());
  ASSERT_EQ(info.columns.size(), 14u);
  EXPECT_EQ(info.columns[0].canonical, "");  // %time ignored
  EXPECT_EQ(info.columns[2].canonical, "t");
  // %time alone is the time, in nanoseconds.
  auto only = read_both("ros_time.csv",
                        "%time,field.linear_acceleration.x,field.linear_acceleration.y,"
                        "field.linear_acceleration.z\n"
                        "1766361600000000000,0,0,9.8\n1766361600010000000,0,0,9.8\n",
                        {}, &info);
  ASSERT_TRUE(only.ok()) << only.error().message;
  EXPECT_NEAR(only->t_s[1] - only->t_s[0], 0.01, 1e-6);
  // Axes in different units state no unit.
  auto mixed = read_both("mixed.csv", "t,ax_g,ay_g,az_mps2\n0,0,0,1\n0.01,0,0,1\n", {}, &info);
  ASSERT_TRUE(mixed.ok());
  EXPECT_EQ(info.accel_unit, "");
}

TEST(RecordingIoIssue18, PlotJugglerAndTheMpu6050Sketch) {
  CsvReadInfo info;
  auto pj = read_both("pj.csv",
                      "__time,/imu/angular_velocity/x,/imu/angular_velocity/y,/imu/angular_"
                      "velocity/z,/imu/linear_acceleration/x,/imu/linear_acceleration/y,/imu/"
                      "linear_acceleration/z,/imu/orientation/w\n"
                      "1766361600.00,0.1,0.2,0.3,1,2,9.8,1\n1766361600.01,0.1,0.2,0.3,1,2,9.8,1\n",
                      {}, &info);
  ASSERT_TRUE(pj.ok()) << pj.error().message;
  EXPECT_EQ(info.time_scale, 1.0);
  EXPECT_EQ(info.time_unit_source, "");
  EXPECT_EQ(pj->gyro[1], Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(pj->accel[1], Vec3(1, 2, 9.8));
  EXPECT_EQ(info.accel_unit, "m/s^2");
  EXPECT_EQ(info.gyro_unit, "rad/s");

  auto sk = read_both("sketch.csv",
                      "millis,AcX,AcY,AcZ,Tmp,GyX,GyY,GyZ\n1234,-120,340,16500,-3920,-50,12,7\n"
                      "1244,-118,338,16490,-3921,-51,13,6\n",
                      {}, &info);
  ASSERT_TRUE(sk.ok()) << sk.error().message;
  EXPECT_EQ(info.time_scale, 1e-3);
  EXPECT_EQ(info.time_unit_source, "the column name");
  EXPECT_EQ(sk->t_s[1], 1244 * 1e-3);
  EXPECT_EQ(sk->accel[0], Vec3(-120, 340, 16500));
  EXPECT_EQ(sk->gyro[1], Vec3(-51, 13, 6));
  EXPECT_EQ(sk->temp_C[0], -3920);  // the sketch's raw Tmp, read as written
  EXPECT_EQ(info.accel_unit, "");
}

TEST(RecordingIoIssue18, BannerBeforeHeaderlessDataIsSkippedOrHinted) {
  CsvReadOptions opt;
  opt.columns = {"t", "ax", "ay", "az"};
  CsvReadInfo info;
  auto r = read_both("banner_cols.csv",
                     "Initializing I2C devices...\nTesting device connections...\nMPU6050 "
                     "connection successful\n0,1,2,3\n0.01,1,2,3\n",
                     opt, &info);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->size(), 2u);
  EXPECT_EQ(r->accel[0], Vec3(1, 2, 3));
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_HAS(info.warnings[0], "banner_cols.csv:4: the first data row is on line 4");
  EXPECT_HAS(info.warnings[0], "the 3 lines before it");
  EXPECT_HAS(info.warnings[0], "--skip-lines 3");
  // --skip-lines as the hint says: no warning.
  opt.skip_lines = 3;
  auto s = read_both("banner_cols.csv",
                     "Initializing I2C devices...\nTesting device connections...\nMPU6050 "
                     "connection successful\n0,1,2,3\n0.01,1,2,3\n",
                     opt, &info);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_TRUE(info.warnings.empty());
  // A banner, then a table whose names are unknown: an error with the hint.
  auto u = read_both("banner_unknown.csv",
                     "MPU6050 connection successful\nboot ok\nfoo,bar,baz\n1,2,3\n");
  ASSERT_FALSE(u.ok());
  EXPECT_HAS(u.error().message, "banner_unknown.csv:1:1: no sensor columns");
  EXPECT_HAS(u.error().message, "if the table starts on line 3, give --skip-lines 2");
  // --columns and no data row anywhere: the first line and the counts.
  opt.skip_lines = 0;
  auto n = read_both("banner_none.csv", "MPU6050 connection successful\nstill booting\n", opt);
  ASSERT_FALSE(n.ok());
  EXPECT_HAS(n.error().message,
             "banner_none.csv:1:1: line 1 has 3 fields, --columns names 4, and no data row");
}

TEST(RecordingIoIssue18, OnlyACutLastLineIsDropped) {
  // A bad line in the middle stays an error with file:line:column.
  auto mid = read_both("mid.csv", "t,ax,ay,az\n0,1,2,3\n0.01,1,2\n0.02,1,2,3");
  ASSERT_FALSE(mid.ok());
  EXPECT_HAS(mid.error().message, "mid.csv:3:4: ragged row: expected 4 fields, found 3");
  auto midnum = read_both("midnum.csv", "t,ax,ay,az\n0,1,2,3\n0.01,1,2,3x\n0.02,1,2,3\n");
  ASSERT_FALSE(midnum.ok());
  EXPECT_HAS(midnum.error().message, "midnum.csv:3:4: non-numeric value \"3x\"");
  // Cut mid-number ("-0."): dropped, the warning names the file and the line.
  CsvReadInfo info;
  auto cut = read_both("cut.csv", "t,ax,ay,az\n0,1,2,3\n0.01,1,2,3\n0.02,1,-", {}, &info);
  ASSERT_TRUE(cut.ok()) << cut.error().message;
  EXPECT_EQ(cut->size(), 2u);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_HAS(info.warnings[0], "cut.csv:4:");
  EXPECT_HAS(info.warnings[0], "dropped");
}

}  // namespace
}  // namespace imucal
