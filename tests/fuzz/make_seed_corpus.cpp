// Writes the simulator-made seed inputs of the CSV and calibration fuzz targets
// (tests/fuzz/README.md): small recordings in the layouts real loggers produce
// and calibration files as the library writes them. Deterministic.
//
// Usage: imucal_fuzz_make_seed_corpus <tests/fuzz/corpus>
// (build: cmake --build build-fuzz --target imucal_fuzz_make_seed_corpus)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "imucal/calibration_io.hpp"
#include "imucal/formats.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/sim.hpp"

using namespace imucal;

namespace {

std::string corpus_dir;

void write(const std::string& target, const std::string& name, const std::string& text) {
  const std::string path = corpus_dir + "/" + target + "/" + name;
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) {
    std::cerr << "cannot write " << path << "\n";
    std::exit(1);
  }
}

// The same CSV seeds go to the three CSV targets.
void write_csv(const std::string& name, const std::string& text) {
  for (const char* t : {"recording_csv", "csv_stream", "csv_differential"}) write(t, name, text);
}

// Shortest round-trip text of a double; whole numbers as integers (as loggers print counts).
std::string num(double v) {
  char buf[32];
  if (v == static_cast<double>(static_cast<long long>(v)) && std::abs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v));
    return buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// A short six-position recording (2 samples still per pose at 10 Hz, 5 moving).
Recording six_position(const SimSensor& s, bool gyro, std::uint64_t seed) {
  SimOptions o;
  o.rate_hz = 10.0;
  o.seed = seed;
  o.with_gyro = gyro;
  auto r = simulate(s, six_position_poses(0.2, 0.5), o);
  if (!r) {
    std::cerr << r.error().message << "\n";
    std::exit(1);
  }
  return r->recording;
}

// A sensor in g and deg/s with a small error, 25.5 degC.
SimSensor sensor_g() {
  std::mt19937_64 rng(7);
  Mpu6050Population pop;
  pop.with_gyro = true;
  SimSensor s = random_mpu6050(rng, pop);
  // back to g and deg/s: keep the errors, drop the count scale
  s.accel.S *= 16384.0;
  s.accel.b /= 16384.0;
  s.accel_lsb = 1.0 / 16384.0;
  s.accel_full_scale = 2.0;
  s.accel_noise_density = 400e-6;
  s.gyro.S *= 131.0;
  s.gyro.b /= 131.0;
  s.gyro_lsb = 1.0 / 131.0;
  s.gyro_full_scale = 250.0;
  s.gyro_noise_density = 0.005;
  s.temp_C = 25.5;
  s.with_temp = true;
  return s;
}

// Raw unsigned 16-bit counts with the zero at 32768, about 4065 counts per g
// (the format of a widely used open-source calibration tool's sample data),
// gyroscope 131 counts per deg/s around 32768.
SimSensor sensor_unsigned_counts() {
  SimSensor s;
  s.accel.S = Mat3::Identity() / 4065.0;
  s.accel.S(0, 1) = 2e-6;
  s.accel.b = Vec3(32768.0 + 41.0, 32768.0 - 87.0, 32768.0 + 130.0);
  s.accel_lsb = 1.0;
  s.accel_noise_density = 0.5;
  s.gyro.S = Mat3::Identity() / 131.0;
  s.gyro.b = Vec3(32768.0 + 12.0, 32768.0 - 30.0, 32768.0 + 4.0);
  s.gyro_lsb = 1.0;
  s.gyro_noise_density = 0.3;
  return s;
}

struct Col {
  std::string name;
  int ch;  // 0 t, 1..3 accel, 4..6 gyro, 7..9 mag, 10 temp
};

// Formats rows of a recording with the given header names (empty header: none),
// delimiter, line end and time factor (the time column is t / time_unit).
std::string table(const Recording& r, const std::vector<Col>& cols, const std::string& delim,
                  const std::string& eol, double time_unit, bool header = true,
                  std::size_t max_rows = 1000) {
  std::ostringstream os;
  if (header) {
    for (std::size_t i = 0; i < cols.size(); ++i) os << (i ? delim : "") << cols[i].name;
    os << eol;
  }
  for (std::size_t k = 0; k < r.size() && k < max_rows; ++k) {
    for (std::size_t i = 0; i < cols.size(); ++i) {
      const int c = cols[i].ch;
      double v = 0.0;
      if (c == 0)
        v = r.t_s[k] / time_unit;
      else if (c <= 3)
        v = r.accel[k][c - 1];
      else if (c <= 6)
        v = r.has_gyro() ? r.gyro[k][c - 4] : 0.0;
      else if (c <= 9)
        v = 30.0 * r.accel[k][c - 7] / (r.accel[k].norm() + 1e-300) + 5.0 * (c - 7);
      else
        v = r.has_temp() ? r.temp_C[k] : 25.0;
      if (c == 0 && time_unit < 1.0)
        os << (i ? delim : "") << static_cast<long long>(v + 0.5);
      else
        os << (i ? delim : "") << num(v);
    }
    os << eol;
  }
  return os.str();
}

}  // namespace

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
    s.replace(p, from.size(), to);
  return s;
}

std::string crlf(const std::string& s) { return replace_all(s, "\n", "\r\n"); }

// A matrix as imu_tk's save() prints it through Eigen (6 significant digits,
// right-aligned to the widest number of the matrix), then a blank line.
std::string imu_tk_save6(const Mat3& m) {
  char buf[32];
  std::string cells[3][3];
  std::size_t w = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      std::snprintf(buf, sizeof buf, "%g", m(i, j));
      cells[i][j] = buf;
      w = std::max(w, cells[i][j].size());
    }
  std::string out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      out += (j ? " " : "") + std::string(w - cells[i][j].size(), ' ') + cells[i][j];
    out += "\n";
  }
  return out + "\n";
}

// Magneto's printed output (.lis) for a correction matrix and a bias, as Magneto 1.4 prints it.
std::string magneto_lis(const TriadCalibration& c, const char* hm_text) {
  char buf[160];
  std::string out = "Magneto 1.4 4/24/2020 \nInput .csv file? mag.csv\n";
  out += "Average magnitude (default Hm) of 1000 vectors = 48.612\n\n";
  out += "Combined bias vector B:\n";
  std::snprintf(buf, sizeof buf, "%8.2f %8.2f %8.2f\n\n", c.b.x(), c.b.y(), c.b.z());
  out += buf;
  out += std::string("Correction matrix Ainv") + hm_text + ":\n";
  for (int i = 0; i < 3; ++i) {
    std::snprintf(buf, sizeof buf, "%9.5f %9.5f %9.5f\n", c.S(i, 0), c.S(i, 1), c.S(i, 2));
    out += buf;
  }
  return out + "\nWhere Hcalc = Ainv*(H-B)\n\nCode initialization statements...\n";
}

// Seeds of the three formats of other tools (src/io/formats.cpp): written by the
// library's own writers from a simulated sensor, in the layouts the tools print,
// and with the faults of hand-edited or cut files.
void write_format_seeds() {
  std::mt19937_64 rng(11);
  Mpu6050Population pop;
  pop.with_gyro = true;
  const SimSensor s = random_mpu6050(rng, pop);
  // imu_tk
  {
    auto acc = imu_tk_matrices(s.accel);
    auto gyr = imu_tk_matrices(s.gyro);
    if (!acc || !gyr) {
      std::cerr << "imu_tk_matrices: " << (acc ? gyr.error() : acc.error()).message << "\n";
      std::exit(1);
    }
    write("imu_tk", "acc_written.calib", format_imu_tk_matrices(*acc));
    write("imu_tk", "gyro_written_crlf.calib", crlf(format_imu_tk_matrices(*gyr)));
    const std::string save6 = imu_tk_save6(acc->T) + imu_tk_save6(acc->K) + [&] {
      char buf[96];
      std::snprintf(buf, sizeof buf, "%g\n%g\n%g\n\n", acc->b.x(), acc->b.y(), acc->b.z());
      return std::string(buf);
    }();
    write("imu_tk", "acc_save_6_digits.calib", save6);
    {  // -0 off the diagonal (as Eigen prints a negative zero): the same K as 0
      Mat3 k = acc->K;
      k(2, 0) = -0.0;
      k(0, 1) = -0.0;
      write("imu_tk", "negative_zeros.calib",
            imu_tk_save6(acc->T) + imu_tk_save6(k) + "-657.645\n630.612\n-173.099\n");
    }
    // no blank lines between the groups, the bias on one line
    {
      std::istringstream in(format_imu_tk_matrices(*gyr));
      std::string line, compact, bias;
      int group = 0;
      while (std::getline(in, line)) {
        if (line.empty()) {
          ++group;
          continue;
        }
        if (group < 2)
          compact += line + "\n";
        else
          bias += (bias.empty() ? "" : " ") + line;
      }
      write("imu_tk", "gyro_compact_bias_row.calib", compact + bias + "\n");
    }
    write("imu_tk", "truncated.calib", save6.substr(0, save6.size() * 2 / 3));
    write("imu_tk", "bad_values.calib",
          "1 0.01 nan\n0 1 0\n0 0 1\n\n1 0 0\n0 1e999 0\n0 0 1\n\n0.1\n0.2\n0.3\nextra\n");
    write("imu_tk", "short_row.calib", "1 0\n0 1 0\n0 0 1\n\n1 0 0\n0 1 0\n0 0 1\n\n0\n0\n0\n");
  }
  // imucal (Python) JSON
  {
    CalibrationFile f;
    CalibrationBlock a{s.accel, 9.81, "ferraris"};
    a.input_unit = "a.u.";
    a.output_unit = "m/s^2";
    CalibrationBlock g{s.gyro, 1.0, "ferraris"};
    g.input_unit = "a.u.";
    g.output_unit = "deg/s";
    Mat3 kga = Mat3::Zero();
    kga(0, 1) = 0.0021;
    kga(2, 0) = -0.0013;
    g.g_sensitivity = kga;
    f.accelerometer = a;
    f.gyroscope = g;
    auto t = format_imucal_python_json(f);
    if (!t) {
      std::cerr << "format_imucal_python_json: " << t.error().message << "\n";
      std::exit(1);
    }
    write("imucal_json", "ferraris_written.json", t->text);
    f.accelerometer->method = f.gyroscope->method = "ferraris-turntable";
    f.accelerometer->output_unit = "g";
    f.gyroscope->input_unit.clear();
    auto tt = format_imucal_python_json(f);
    write("imucal_json", "turntable_g_null_unit.json", tt ? tt->text : std::string("{}"));
    // imucal before 2.0: no _format_version, no from_ units, "gyro_unit" for "gyr_unit"
    {
      std::istringstream in(t->text);
      std::string line, legacy;
      while (std::getline(in, line)) {
        if (line.find("\"from_") != std::string::npos ||
            line.find("\"comment\"") != std::string::npos ||
            line.find("_format_version") != std::string::npos)
          continue;
        legacy += line + "\n";
      }
      legacy = replace_all(legacy, "\"cal_type\": \"Ferraris\",", "\"cal_type\": \"Ferraris\"");
      write("imucal_json", "legacy_pre_2_0.json",
            replace_all(legacy, "\"gyr_unit\"", "\"gyro_unit\""));
    }
    write("imucal_json", "newer_version.json", replace_all(t->text, "\"2.0\"", "\"3.0\""));
    write("imucal_json", "unknown_cal_type_crlf.json",
          "\xEF\xBB\xBF" + crlf(replace_all(t->text, "Ferraris", "Magic")));
    write("imucal_json", "singular_short_vector.json",
          replace_all(replace_all(t->text, "\"R_a\": [", "\"R_a\": [[0.0, 0.0, 0.0], "),
                      "\"b_g\": [", "\"b_g\": [1e999, "));
    write("imucal_json", "truncated.json", t->text.substr(0, t->text.size() / 2));
  }
  // Magneto
  {
    TriadCalibration mag;
    mag.S << 1.12823, -0.01142, 0.00980, -0.01142, 1.09539, 0.00927, 0.00980, 0.00927, 1.10625;
    mag.b = Vec3(-156.70, -52.79, -141.07);
    write("magneto", "magneto_1_4.lis", magneto_lis(mag, ", using Hm=   369.4"));
    write("magneto", "no_hm_crlf.lis", crlf(magneto_lis(mag, "")));
    TriadCalibration acc = s.accel;
    acc.S *= 16384.0;
    acc.b /= 16384.0;
    write("magneto", "accelerometer_hm_1.lis", magneto_lis(acc, ", using Hm= 1.000"));
    const std::string m = magneto_lis(mag, ", using Hm=   369.4");
    write("magneto", "truncated.lis", m.substr(0, m.find("-0.01142   1.09539")));
    TriadCalibration sing = mag;
    sing.S.row(2) = sing.S.row(1);
    write("magneto", "singular_bad_hm.lis",
          magneto_lis(sing, ", using Hm= -3") + magneto_lis(sing, ", using Hm= 2"));
    write("magneto", "not_a_number.lis", replace_all(m, "-52.79", "-52,79"));
  }
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " <corpus dir>\n";
    return 2;
  }
  corpus_dir = argv[1];
  const Recording g = six_position(sensor_g(), true, 1);
  const Recording counts = six_position(sensor_unsigned_counts(), true, 2);
  const std::vector<Col> accel = {{"ax", 1}, {"ay", 2}, {"az", 3}};
  auto with = [](std::vector<Col> a, const std::vector<Col>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };

  // --- recordings
  {  // the library's own writer
    auto t = format_recording_csv(g);
    write_csv("imucal_written.csv", *t);
  }
  // Arduino sketch: millis() and raw unsigned counts, truncated last line (power cut).
  {
    std::string s = table(
        counts, {{"t_ms", 0}, {"ax", 1}, {"ay", 2}, {"az", 3}, {"gx", 4}, {"gy", 5}, {"gz", 6}},
        ",", "\n", 1e-3);
    s += "3700,328";  // the last line, cut
    write_csv("arduino_counts_ms_truncated.csv", s);
  }
  // The same without a header (read with explicit column names t_ms,ax..gz), a boot banner.
  write_csv("arduino_headerless.csv",
            "MPU6050 connection successful\n" +
                table(counts, {{"", 0}, {"", 1}, {"", 2}, {"", 3}, {"", 4}, {"", 5}, {"", 6}}, ",",
                      "\n", 1e-3, false, 8));
  // ROS `rostopic echo -p /imu` style (names the reader does not know: rejected).
  write_csv("ros_rostopic_echo.csv", table(g,
                                           {{"%time", 0},
                                            {"field.header.seq", 10},
                                            {"field.linear_acceleration.x", 1},
                                            {"field.linear_acceleration.y", 2},
                                            {"field.linear_acceleration.z", 3},
                                            {"field.angular_velocity.x", 4},
                                            {"field.angular_velocity.y", 5},
                                            {"field.angular_velocity.z", 6}},
                                           ",", "\n", 1e-9, true, 6));
  // ROS bag export with known aliases, time in nanoseconds.
  write_csv("ros_bag_export_ns.csv", table(g,
                                           {{"timestamp_ns", 0},
                                            {"accel_x", 1},
                                            {"accel_y", 2},
                                            {"accel_z", 3},
                                            {"gyro_x", 4},
                                            {"gyro_y", 5},
                                            {"gyro_z", 6}},
                                           ",", "\n", 1e-9, true, 8));
  // Windows logger: BOM, CRLF, comment lines, ';' and units in brackets.
  write_csv("bom_crlf_semicolon_units.csv",
            "\xEF\xBB\xBF# logger v2.1\r\n# sensor 3\r\n" + table(g,
                                                                  {{"Time (s)", 0},
                                                                   {"Acc X [g]", 1},
                                                                   {"Acc Y [g]", 2},
                                                                   {"Acc Z [g]", 3},
                                                                   {"Temperature (C)", 10}},
                                                                  ";", "\r\n", 1.0, true, 10));
  // Everything: gyroscope, magnetometer, temperature, time in microseconds.
  write_csv("full_us.csv", table(g,
                                 {{"t_us", 0},
                                  {"acc_x_g", 1},
                                  {"acc_y_g", 2},
                                  {"acc_z_g", 3},
                                  {"gyr_x_dps", 4},
                                  {"gyr_y_dps", 5},
                                  {"gyr_z_dps", 6},
                                  {"mag_x_ut", 7},
                                  {"mag_y_ut", 8},
                                  {"mag_z_ut", 9},
                                  {"temp_c", 10}},
                                 ",", "\n", 1e-6, true, 10));
  // A magnetometer-only log (issue 14 item 10).
  write_csv("mag_only.csv", table(g, {{"mx", 7}, {"my", 8}, {"mz", 9}}, ",", "\n", 1.0, true, 8));
  // Tab delimited, quoted names and values, an ignored column, no time column (needs a rate).
  {
    std::string s = "\"sample\"\t\"ax\"\t\"ay\"\t\"az\"\n";
    for (std::size_t k = 0; k < 8; ++k)
      s += "\"" + std::to_string(k) + "\"\t\"" + num(g.accel[k][0]) + "\"\t" + num(g.accel[k][1]) +
           "\t" + num(g.accel[k][2]) + "\n";
    write_csv("tab_quoted_no_time.tsv", s);
  }
  // Two title lines, then ';' (read with skip_lines 2, ';' and a rate).
  write_csv("title_lines_semicolon.csv",
            "Recording 2024-05-01 10:31\nOperator: A\n" +
                table(g, with({{"idx", 10}}, accel), ";", "\n", 1.0, true, 8));
  // Blank-delimited, headerless, a counter in the first column (columns -,ax,ay,az).
  {
    std::string s;
    for (std::size_t k = 0; k < 8; ++k)
      s += std::to_string(100 + k) + "  " + num(g.accel[k][0]) + "\t" + num(g.accel[k][1]) + " " +
           num(g.accel[k][2]) + "\n";
    write_csv("blank_delimited_headerless.txt", s);
  }
  // nan / inf in a sensor column, an empty field, a ragged row, a repeated timestamp.
  write_csv("bad_values.csv",
            "t,ax,ay,az\n0,0.01,0.02,0.99\n0.01,nan,0.02,0.99\n0.02,inf,-inf,1\n"
            "0.03,,0.1,1\n0.04,1,2\n0.04,0,0,1\n");
  // Blank lines, CR-only line ends, a short file, scientific notation, signs.
  write_csv("cr_only_scientific.csv", "t,ax,ay,az\r0,1e-3,+2.5E-2,-9.9e-1\r1,0,0,1\r");
  write_csv("header_only.csv", "time,ax,ay,az,gx,gy,gz\n\n# no data\n");

  // --- calibration files
  {
    std::mt19937_64 rng(3);
    Mpu6050Population pop;
    pop.with_gyro = true;
    const SimSensor s = random_mpu6050(rng, pop);
    CalibrationFile f;
    f.accelerometer = CalibrationBlock{s.accel, 1.0, "gram-schmidt"};
    f.gyroscope = CalibrationBlock{s.gyro, 1.0, "bias"};
    TriadCalibration mag;
    mag.S = Mat3::Identity() * 0.0213;
    mag.S(1, 0) = mag.S(0, 1) = 0.0004;
    mag.b = Vec3(112.5, -48.25, 301.0);
    f.magnetometer = CalibrationBlock{mag, 48.6, "ellipsoid"};
    write("calibration_json", "three_blocks.json", to_json(f));
    CalibrationFile a;
    a.accelerometer = f.accelerometer;
    write("calibration_json", "accelerometer.json", to_json(a));
    CalibrationFile m;
    m.magnetometer = f.magnetometer;
    std::string mj = to_json(m);
    std::string crlf;
    for (char c : mj) {
      if (c == '\n') crlf += '\r';
      crlf += c;
    }
    write("calibration_json", "magnetometer_bom_crlf.json", "\xEF\xBB\xBF" + crlf);
    write("calibration_json", "newer_version.json",
          "{\"format\": \"imucal-calibration\", \"version\": 2, \"accelerometer\": "
          "{\"matrix\": [[1,0,0],[0,1,0],[0,0,1]], \"bias\": [0,0,0], \"future\": true}}\n");
    write("calibration_json", "duplicate_keys.json",
          "{\"format\": \"imucal-calibration\", \"version\": 1,\n \"accelerometer\": "
          "{\"matrix\": [[1,0,0],[0,1,0],[0,0,1]], \"bias\": [0,0,0], \"bias\": [1,2,3]}}\n");
    write("calibration_json", "singular_and_nan.json",
          "{\"format\": \"imucal-calibration\", \"version\": 1,\n \"gyroscope\": "
          "{\"matrix\": [[1,2,3],[2,4,6],[0,0,1]], \"bias\": [null, 1e999, -0.0], "
          "\"gravity\": -1, \"method\": 7}}\n");

    write("calibration_csv", "accelerometer.csv", to_csv(s.accel));
    write("calibration_csv", "magnetometer.csv", to_csv(mag));
    std::string c = to_csv(s.gyro), cr;
    for (char ch : c) {
      if (ch == '\n') cr += '\r';
      cr += ch;
    }
    write("calibration_csv", "bom_crlf_comments.csv",
          "\xEF\xBB\xBF# imu_tk style\r\n\r\n" + cr + "# end\r\n");
    write("calibration_csv", "blank_separated.txt",
          "1.0021 0.0003 -0.0012\n0 0.9987 0.0004\n0 0 1.0043\n0.012 -0.034 0.051\n");
    write("calibration_csv", "bad_rows.csv", "1,0,0\n0,1\n0,0,1,9\nnan,0,0\n");
  }
  write_format_seeds();
  std::cout << "seeds written to " << corpus_dir << "\n";
  return 0;
}
