// Reading and writing recordings as CSV.
#include "imucal/recording_io.hpp"

#include <cmath>
#include <utility>

#include "imucal/csv_stream.hpp"
#include "io/csv_fields.hpp"
#include "io/file_util.hpp"

namespace imucal {
namespace {

using detail::format_double;
using detail::is_blank;
using detail::trim;
using detail::unquote;

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// Time factor implied by a unit name ("us" -> 1e-6); 0 when not a time unit.
double time_unit_factor(std::string_view unit) {
  if (unit == "s" || unit == "sec") return 1.0;
  if (unit == "ms") return 1e-3;
  if (unit == "us" || unit == "\xC2\xB5s" || unit == "\xCE\xBCs") return 1e-6;
  if (unit == "ns") return 1e-9;
  return 0.0;
}

// The ROS sensor_msgs fields (`rostopic echo -p`: field.linear_acceleration.x;
// PlotJuggler: /imu/linear_acceleration/x, any topic before it), in SI units.
struct RosField {
  std::string_view suffix;  // the normalised name ends with it (after '_' or at the start)
  char group;               // 'a', 'g', 'm'
  const char* unit;         // sensor_msgs is SI
};
constexpr RosField kRosFields[] = {{"linear_acceleration_", 'a', "m/s^2"},
                                   {"angular_velocity_", 'g', "rad/s"},
                                   {"magnetic_field_", 'm', "T"}};

// The ROS field a normalised name is (nullptr when none), with its axis.
const RosField* ros_field(std::string_view n, char* axis) {
  if (n.size() < 3) return nullptr;
  const char a = n.back();
  if (a != 'x' && a != 'y' && a != 'z') return nullptr;
  const std::string_view stem = n.substr(0, n.size() - 1);
  for (const RosField& f : kRosFields) {
    if (stem.size() < f.suffix.size() || stem.substr(stem.size() - f.suffix.size()) != f.suffix)
      continue;
    const std::size_t at = stem.size() - f.suffix.size();
    if (at != 0 && stem[at - 1] != '_') continue;
    *axis = a;
    return &f;
  }
  return nullptr;
}

// Time columns in nanoseconds by their name: rostopic's %time (the time the
// message was received) and field.header.stamp (the sensor's stamp).
bool ros_time_ns(std::string_view n) {
  return n == "%time" || n == "field_header_stamp" || n == "header_stamp" ||
         (n.size() > 13 && n.substr(n.size() - 13) == "_header_stamp");
}

// Names (after normalisation) that map to a canonical name directly.
std::string alias_lookup(std::string_view n) {
  if (n == "t" || n == "time" || n == "timestamp" || n == "t_s" || n == "time_s" ||
      n == "timestamp_s" || n == "millis" || n == "micros" || n == "nanos" || ros_time_ns(n))
    return "t";
  if (char axis = 0; const RosField* f = ros_field(n, &axis))
    return std::string(1, f->group) + axis;
  if (n == "temp" || n == "temperature" || n == "temp_c" || n == "t_c" || n == "tmp" ||
      n == "temperature_c" || n == "die_temp")
    return "temp";
  if (n.size() < 2) return {};
  const char axis = n.back();
  if (axis != 'x' && axis != 'y' && axis != 'z') return {};
  std::string_view prefix = n.substr(0, n.size() - 1);
  if (!prefix.empty() && prefix.back() == '_') prefix.remove_suffix(1);
  // "ac" and "gy": the classic MPU-6050 sketch's AcX, AcY, AcZ, GyX, GyY, GyZ.
  static constexpr std::string_view acc[] = {"a",    "ac",           "acc",          "accel",
                                             "accl", "acceleration", "accelerometer"};
  static constexpr std::string_view gyr[] = {"g", "gy", "gyr", "gyro", "gyroscope", "gyrometer"};
  static constexpr std::string_view mag[] = {"m", "mag", "magn", "magnetometer", "magnetic"};
  for (auto p : acc)
    if (prefix == p) return std::string("a") + axis;
  for (auto p : gyr)
    if (prefix == p) return std::string("g") + axis;
  for (auto p : mag)
    if (prefix == p) return std::string("m") + axis;
  return {};
}

// Unit suffixes stripped from a name; the longest matching one is removed.
constexpr std::string_view kUnitSuffixes[] = {
    "_m/s^2", "_m/s2", "_rad/s", "_deg/s", "_mps2", "_degc", "_rads", "_degs", "_ms2", "_sec",
    "_dps",   "_rps",  "_ut",    "_ms",    "_us",   "_ns",   "_g",    "_c",    "_s",   "_gauss"};

}  // namespace

namespace {

// The unit a sensor column's name states ("acc_x_mps2", "gx (deg/s)"), in
// the spelling of CsvReadInfo::accel_unit and friends; "" when none is known.
std::string sensor_unit_of(std::string_view unit) {
  if (!unit.empty() && unit.front() == '_') unit.remove_prefix(1);
  if (unit == "m/s^2" || unit == "m/s2" || unit == "mps2" || unit == "ms2" || unit == "m_s^2" ||
      unit == "m_s2")
    return "m/s^2";
  if (unit == "g") return "g";
  if (unit == "deg/s" || unit == "dps" || unit == "degs" || unit == "deg_s" || unit == "Â°/s")
    return "deg/s";
  if (unit == "rad/s" || unit == "rads" || unit == "rps" || unit == "rad_s") return "rad/s";
  if (unit == "ut" || unit == "Âµt" || unit == "Î¼t") return "uT";
  if (unit == "gauss") return "gauss";
  if (unit == "t" || unit == "tesla") return "T";
  return {};
}

struct ColumnName {
  std::string canonical;
  double time_scale = 0.0;  // 0: the name states no time unit
  std::string unit;         // a sensor column's unit, "" when the name states none
};

ColumnName parse_column_name(std::string_view header_name) {
  ColumnName out;
  double time_unit_scale_value = 1.0;
  double* time_unit_scale = &time_unit_scale_value;
  std::string bracket_unit;
  std::string_view s = unquote(trim(header_name));
  std::string n;
  n.reserve(s.size());
  for (char c : s) n += c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;  // ASCII only

  // A trailing parenthesised or bracketed unit: "x (g)", "time [us]".
  double unit_scale = 0.0;
  if (!n.empty() && (n.back() == ')' || n.back() == ']')) {
    const char open = n.back() == ')' ? '(' : '[';
    const std::size_t p = n.rfind(open);
    if (p != std::string::npos) {
      const std::string unit(trim(std::string_view(n).substr(p + 1, n.size() - p - 2)));
      unit_scale = time_unit_factor(unit);
      bracket_unit = unit;
      n = std::string(trim(std::string_view(n).substr(0, p)));
    }
  }
  // Blanks, '-', '.' and '/' inside a name become single underscores
  // (field.linear_acceleration.x, /imu/angular_velocity/x, PlotJuggler's
  // __time); leading ones are dropped.
  std::string m;
  m.reserve(n.size());
  const bool slashes = n.find('/') != std::string::npos && n.find("m/s") == std::string::npos &&
                       n.find("rad/s") == std::string::npos && n.find("deg/s") == std::string::npos;
  for (char c : n) {
    const bool sep = is_blank(c) || c == '-' || c == '.' || (slashes && c == '/') ||
                     (c == '_' && m.empty());
    if (sep) {
      if (!m.empty() && m.back() != '_') m += '_';
    } else {
      m += c;
    }
  }
  while (!m.empty() && m.back() == '_') m.pop_back();

  std::string canonical = alias_lookup(m);
  if (unit_scale == 0.0)
    unit_scale = m == "millis"                    ? 1e-3
                 : m == "micros"                  ? 1e-6
                 : m == "nanos" || ros_time_ns(m) ? 1e-9
                                                  : 0.0;
  if (canonical.empty()) {
    std::string_view best;
    for (auto suf : kUnitSuffixes)
      if (ends_with(m, suf) && suf.size() > best.size() && m.size() > suf.size()) best = suf;
    if (!best.empty()) {
      canonical = alias_lookup(std::string_view(m).substr(0, m.size() - best.size()));
      if (canonical == "t" && unit_scale == 0.0) unit_scale = time_unit_factor(best.substr(1));
      if (!canonical.empty() && canonical != "t" && canonical != "temp")
        out.unit = sensor_unit_of(best);
    }
  } else if (char axis = 0; const RosField* f = ros_field(m, &axis)) {
    out.unit = f->unit;
  }
  if (!bracket_unit.empty() && !canonical.empty() && canonical != "t" && canonical != "temp")
    out.unit = sensor_unit_of(bracket_unit);
  *time_unit_scale = canonical == "t" && unit_scale != 0.0 ? unit_scale : 0.0;
  out.canonical = std::move(canonical);
  out.time_scale = *time_unit_scale;
  return out;
}

}  // namespace

std::string canonical_csv_column(std::string_view header_name, double* time_unit_scale) {
  ColumnName c = parse_column_name(header_name);
  if (time_unit_scale != nullptr) *time_unit_scale = c.time_scale != 0.0 ? c.time_scale : 1.0;
  return std::move(c.canonical);
}

std::string csv_column_unit(std::string_view header_name) {
  return parse_column_name(header_name).unit;
}

namespace {

// Runs the reader to the end into a Recording.
Result<Recording> read_all(Result<CsvStreamReader> reader, CsvReadInfo* info) {
  if (!reader) return reader.error();
  Recording rec;
  CsvChunk chunk;
  for (;;) {
    auto got = reader->read(chunk, 8192);
    if (!got) return got.error();
    if (*got == 0) break;
    rec.t_s.insert(rec.t_s.end(), chunk.t_s.begin(), chunk.t_s.end());
    for (std::size_t i = 0; i < chunk.accel.size(); i += 3)
      rec.accel.emplace_back(chunk.accel[i], chunk.accel[i + 1], chunk.accel[i + 2]);
    for (std::size_t i = 0; i < chunk.gyro.size(); i += 3)
      rec.gyro.emplace_back(chunk.gyro[i], chunk.gyro[i + 1], chunk.gyro[i + 2]);
    for (std::size_t i = 0; i < chunk.mag.size(); i += 3)
      rec.mag.emplace_back(chunk.mag[i], chunk.mag[i + 1], chunk.mag[i + 2]);
    rec.temp_C.insert(rec.temp_C.end(), chunk.temp_C.begin(), chunk.temp_C.end());
  }
  if (info != nullptr) *info = reader->info();
  return rec;
}

}  // namespace

Result<Recording> parse_recording_csv(std::string_view text, const std::string& source,
                                      const CsvReadOptions& opt, CsvReadInfo* info) {
  CsvStreamOptions so;
  so.csv = opt;
  return read_all(CsvStreamReader::open_text(text, source, so), info);
}

Result<Recording> read_recording_csv(const std::string& path, const CsvReadOptions& opt,
                                     CsvReadInfo* info) {
  CsvStreamOptions so;
  so.csv = opt;
  return read_all(CsvStreamReader::open(path, so), info);
}

Result<std::string> format_recording_csv(const Recording& rec) {
  const std::size_t n = rec.t_s.size();
  if (n == 0) return make_error(ErrorCode::invalid_argument, "the recording is empty");
  if (Status st = rec.validate(); !st.ok()) return st.error();

  const bool accel = rec.has_accel(), gyro = rec.has_gyro(), mag = rec.has_mag(),
             temp = rec.has_temp();
  std::string out = "t";
  if (accel) out += ",ax,ay,az";
  if (gyro) out += ",gx,gy,gz";
  if (mag) out += ",mx,my,mz";
  if (temp) out += ",temp";
  out += '\n';
  out.reserve(out.size() +
              n * (16 + (accel ? 3 * 24 : 0) + (gyro ? 3 * 24 : 0) + (mag ? 3 * 24 : 0)));
  auto put3 = [&out](const Vec3& x) {
    for (int k = 0; k < 3; ++k) {
      out += ',';
      out += format_double(x[k]);
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    out += format_double(rec.t_s[i]);
    if (accel) put3(rec.accel[i]);
    if (gyro) put3(rec.gyro[i]);
    if (mag) put3(rec.mag[i]);
    if (temp) {
      out += ',';
      out += format_double(rec.temp_C[i]);
    }
    out += '\n';
  }
  return out;
}

Status write_recording_csv(const std::string& path, const Recording& rec) {
  auto text = format_recording_csv(rec);
  if (!text)
    return make_error(text.error().code, "cannot write '" + path + "': " + text.error().message);
  return write_file_atomic(path, *text);
}

}  // namespace imucal
