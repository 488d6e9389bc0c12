// Reading and writing recordings as CSV.
#include "imucal/recording_io.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "imucal/detail/csv_fields.hpp"
#include "imucal/detail/file_util.hpp"

namespace imucal {
namespace {

using detail::format_double;
using detail::detect_delimiter;
using detail::is_blank;
using detail::is_skippable;
using detail::NumberParse;
using detail::split_fields;
using detail::trim;
using detail::unquote;
using detail::parse_double;

// Canonical channel slots, in output order.
enum Slot : int { kT, kAx, kAy, kAz, kGx, kGy, kGz, kMx, kMy, kMz, kTemp, kSlotCount };

constexpr std::array<const char*, kSlotCount> kSlotNames = {"t",  "ax", "ay", "az", "gx", "gy",
                                                            "gz", "mx", "my", "mz", "temp"};

int slot_of(std::string_view canonical) {
  for (int i = 0; i < kSlotCount; ++i)
    if (canonical == kSlotNames[static_cast<std::size_t>(i)]) return i;
  return -1;
}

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

// Names (after normalisation) that map to a canonical name directly.
std::string alias_lookup(std::string_view n) {
  if (n == "t" || n == "time" || n == "timestamp" || n == "t_s" || n == "time_s" ||
      n == "timestamp_s")
    return "t";
  if (n == "temp" || n == "temperature" || n == "temp_c" || n == "t_c" || n == "tmp" ||
      n == "temperature_c" || n == "die_temp")
    return "temp";
  if (n.size() < 2) return {};
  const char axis = n.back();
  if (axis != 'x' && axis != 'y' && axis != 'z') return {};
  std::string_view prefix = n.substr(0, n.size() - 1);
  if (!prefix.empty() && prefix.back() == '_') prefix.remove_suffix(1);
  static constexpr std::string_view acc[] = {"a",     "acc",          "accel",
                                              "accl",  "acceleration", "accelerometer"};
  static constexpr std::string_view gyr[] = {"g", "gyr", "gyro", "gyroscope", "gyrometer"};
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

void append_csv_list(std::string& out, const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) out += ", ";
    out += names[i].empty() ? std::string("''") : names[i];
  }
}

// A line of the input with its 1-based number.
struct Line {
  std::string_view text;
  std::size_t number = 0;
};

// Iterates over the lines of a text; strips the '\r' of CRLF line ends.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  bool next(Line& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t nl = text_.find('\n', pos_);
    const std::size_t end = nl == std::string_view::npos ? text_.size() : nl;
    std::string_view s = text_.substr(pos_, end - pos_);
    if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
    line.text = s;
    line.number = ++number_;
    pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
    return true;
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

bool looks_numeric(std::string_view field) {
  double v = 0.0;
  return parse_double(field, v) != NumberParse::not_number;
}

std::string quoted(std::string_view s) {
  std::string out = "\"";
  out.append(s.data(), s.size());
  out += '"';
  return out;
}

Error parse_error_at(const std::string& source, std::size_t line, std::size_t column,
                     const std::string& reason) {
  return make_error(ErrorCode::parse, source + ":" + std::to_string(line) + ":" +
                                          std::to_string(column) + ": " + reason);
}

}  // namespace

std::string canonical_csv_column(std::string_view header_name, double* time_unit_scale) {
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
      n = std::string(trim(std::string_view(n).substr(0, p)));
    }
  }
  // Blanks, '-' and '.' inside a name become single underscores.
  std::string m;
  m.reserve(n.size());
  for (char c : n) {
    const bool sep = is_blank(c) || c == '-' || c == '.';
    if (sep) {
      if (!m.empty() && m.back() != '_') m += '_';
    } else {
      m += c;
    }
  }
  while (!m.empty() && m.back() == '_') m.pop_back();

  std::string canonical = alias_lookup(m);
  if (canonical.empty()) {
    std::string_view best;
    for (auto suf : kUnitSuffixes)
      if (ends_with(m, suf) && suf.size() > best.size() && m.size() > suf.size()) best = suf;
    if (!best.empty()) {
      canonical = alias_lookup(std::string_view(m).substr(0, m.size() - best.size()));
      if (canonical == "t" && unit_scale == 0.0) unit_scale = time_unit_factor(best.substr(1));
    }
  }
  if (time_unit_scale != nullptr)
    *time_unit_scale = canonical == "t" && unit_scale != 0.0 ? unit_scale : 1.0;
  return canonical;
}

Result<Recording> parse_recording_csv(std::string_view text, const std::string& source,
                                      const CsvReadOptions& opt, CsvReadInfo* info) {
  // --- options
  if (opt.sample_rate_hz && !(std::isfinite(*opt.sample_rate_hz) && *opt.sample_rate_hz > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      source + ": CsvReadOptions::sample_rate_hz must be finite and positive, got " +
                          format_double(*opt.sample_rate_hz));
  if (!(std::isfinite(opt.time_scale) && opt.time_scale > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      source + ": CsvReadOptions::time_scale must be finite and positive, got " +
                          format_double(opt.time_scale));
  if (opt.delimiter != 0 &&
      ((opt.delimiter >= '0' && opt.delimiter <= '9') || opt.delimiter == '.' ||
       opt.delimiter == '-' || opt.delimiter == '+' || opt.delimiter == '#' ||
       opt.delimiter == '"' || opt.delimiter == '\n' || opt.delimiter == '\r'))
    return make_error(ErrorCode::invalid_argument,
                      source + ": CsvReadOptions::delimiter '" + std::string(1, opt.delimiter) +
                          "' cannot separate numbers");

  text.remove_prefix(detail::utf8_bom_size(text));
  const detail::TextPosition eof = detail::position_of_offset(text, text.size());

  LineReader reader(text);
  Line line;
  for (std::size_t i = 0; i < opt.skip_lines; ++i)
    if (!reader.next(line)) break;

  // --- first meaningful line: header or first data row
  bool have_first = false;
  while (reader.next(line)) {
    if (!is_skippable(line.text)) {
      have_first = true;
      break;
    }
  }
  if (!have_first) {
    const std::string what =
        text.empty() ? "empty file" : "no header and no data rows (only blank, comment or skipped lines)";
    return parse_error_at(source, eof.line, eof.column, what);
  }

  const char delim = opt.delimiter == 0 ? detect_delimiter(line.text) : opt.delimiter;
  std::vector<std::string_view> fields;
  split_fields(line.text, delim, fields);
  // A header has a non-numeric field; with explicit column names only the
  // fields of used (not "-") columns count, so text in skipped columns of a
  // headerless file does not make its first row a header.
  const bool explicit_columns = !opt.columns.empty();
  bool header = false;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (explicit_columns && i < opt.columns.size() && trim(opt.columns[i]) == "-") continue;
    if (!fields[i].empty() && !looks_numeric(fields[i])) header = true;
  }

  CsvReadInfo inf;
  inf.delimiter = delim;
  inf.has_header = header;
  inf.header_line = header ? line.number : 0;
  const std::size_t names_line = line.number;  // where the column names live (or row 1)

  std::vector<double> unit_scales;
  if (explicit_columns) {
    for (std::size_t i = 0; i < opt.columns.size(); ++i) {
      const std::string& name = opt.columns[i];
      if (trim(name) == "-") {
        inf.columns.push_back({name, ""});
        unit_scales.push_back(1.0);
        continue;
      }
      double sc = 1.0;
      std::string c = canonical_csv_column(name, &sc);
      if (c.empty())
        return make_error(ErrorCode::invalid_argument,
                          source + ": CsvReadOptions::columns[" + std::to_string(i) + "] " +
                              quoted(name) +
                              " is not a known column name (t, ax, ay, az, gx, gy, gz, mx, my, "
                              "mz, temp or an alias; \"-\" skips a column)");
      inf.columns.push_back({name, std::move(c)});
      unit_scales.push_back(sc);
    }
  } else if (header) {
    for (auto f : fields) {
      double sc = 1.0;
      std::string c = canonical_csv_column(f, &sc);
      inf.columns.push_back({std::string(f), std::move(c)});
      unit_scales.push_back(sc);
    }
  } else {
    return parse_error_at(source, line.number, 1,
                          "no header row (the first line is all numbers) and no column names "
                          "given in CsvReadOptions::columns");
  }

  const std::size_t ncols = inf.columns.size();
  std::array<int, kSlotCount> field_of{};  // field index of each slot, -1 when absent
  field_of.fill(-1);
  std::vector<std::string> found_names;
  for (std::size_t i = 0; i < ncols; ++i) {
    found_names.push_back(inf.columns[i].name);
    const int s = slot_of(inf.columns[i].canonical);
    if (s < 0) continue;
    if (field_of[static_cast<std::size_t>(s)] >= 0) {
      const auto first = static_cast<std::size_t>(field_of[static_cast<std::size_t>(s)]);
      const std::string what = "column " + std::to_string(i + 1) + " " +
                               quoted(inf.columns[i].name) + " and column " +
                               std::to_string(first + 1) + " " + quoted(inf.columns[first].name) +
                               " both map to '" + inf.columns[i].canonical + "'";
      if (explicit_columns)
        return make_error(ErrorCode::invalid_argument, source + ": CsvReadOptions::columns: " + what);
      return parse_error_at(source, names_line, i + 1, what);
    }
    field_of[static_cast<std::size_t>(s)] = static_cast<int>(i);
  }
  auto columns_found = [&] {
    std::string s = "; columns found: ";
    append_csv_list(s, found_names);
    return s;
  };

  // --- required and grouped channels
  {
    std::vector<std::string> missing;
    for (int s : {kAx, kAy, kAz})
      if (field_of[static_cast<std::size_t>(s)] < 0) missing.emplace_back(kSlotNames[static_cast<std::size_t>(s)]);
    if (!missing.empty()) {
      std::string what = "missing accelerometer column";
      what += missing.size() > 1 ? "s " : " ";
      append_csv_list(what, missing);
      return parse_error_at(source, names_line, 1, what + columns_found());
    }
  }
  for (auto [first, label] : {std::pair<int, const char*>{kGx, "gyroscope"},
                              std::pair<int, const char*>{kMx, "magnetometer"}}) {
    std::vector<std::string> have, lack;
    for (int s = first; s < first + 3; ++s)
      (field_of[static_cast<std::size_t>(s)] >= 0 ? have : lack)
          .emplace_back(kSlotNames[static_cast<std::size_t>(s)]);
    if (!have.empty() && !lack.empty()) {
      std::string what = std::string("incomplete ") + label + " columns: found ";
      append_csv_list(what, have);
      what += " but not ";
      append_csv_list(what, lack);
      what += " (a channel group must be complete or absent)";
      return parse_error_at(source, names_line, 1, what + columns_found());
    }
  }
  const int t_field = field_of[kT];
  if (t_field < 0 && !opt.sample_rate_hz)
    return parse_error_at(source, names_line, 1,
                          "no time column (t, time, timestamp, t_s, ...) and "
                          "CsvReadOptions::sample_rate_hz is not set" +
                              columns_found());
  inf.time_from_sample_rate = t_field < 0;
  if (t_field >= 0)
    inf.time_scale = opt.time_scale != 1.0 ? opt.time_scale
                                           : unit_scales[static_cast<std::size_t>(t_field)];
  else
    inf.time_scale = 1.0;

  const bool gyro = field_of[kGx] >= 0;
  const bool mag = field_of[kMx] >= 0;
  const bool temp = field_of[kTemp] >= 0;

  // Fields to parse: (field index, slot), in field order.
  std::vector<std::pair<std::size_t, int>> used;
  for (std::size_t i = 0; i < ncols; ++i) {
    const int s = slot_of(inf.columns[i].canonical);
    if (s >= 0) used.emplace_back(i, s);
  }

  Recording rec;
  {
    std::size_t lines_estimate = 1;
    for (char c : text) lines_estimate += c == '\n';
    rec.t_s.reserve(lines_estimate);
    rec.accel.reserve(lines_estimate);
    if (gyro) rec.gyro.reserve(lines_estimate);
    if (mag) rec.mag.reserve(lines_estimate);
    if (temp) rec.temp_C.reserve(lines_estimate);
  }

  // The first meaningful line is a data row unless it was a header.
  bool pending_first = !header;
  double prev_t_raw = 0.0;
  std::size_t prev_t_line = 0;
  std::array<double, kSlotCount> v{};
  for (;;) {
    if (pending_first) {
      pending_first = false;
    } else {
      if (!reader.next(line)) break;
      if (is_skippable(line.text)) continue;
      split_fields(line.text, delim, fields);
    }
    if (fields.size() != ncols) {
      const std::size_t col = (fields.size() < ncols ? fields.size() : ncols) + 1;
      return parse_error_at(source, line.number, col,
                            "ragged row: expected " + std::to_string(ncols) + " fields, found " +
                                std::to_string(fields.size()));
    }
    for (const auto& [fi, slot] : used) {
      const std::string_view f = fields[fi];
      double x = 0.0;
      const NumberParse r = parse_double(f, x);
      std::string reason;
      if (r == NumberParse::not_number)
        reason = f.empty() ? std::string("empty field") : "non-numeric value " + quoted(f);
      else if (r == NumberParse::overflow)
        reason = "value " + quoted(f) + " overflows a double (would be Inf)";
      else if (r == NumberParse::underflow)
        reason = "value " + quoted(f) + " is too small for a double (underflow)";
      else if (std::isnan(x))
        reason = "value " + quoted(f) + " is NaN";
      else if (std::isinf(x))
        reason = "value " + quoted(f) + " is " + (x > 0 ? "+Inf" : "-Inf");
      if (!reason.empty())
        return parse_error_at(source, line.number, fi + 1,
                              reason + " in column " + std::to_string(fi + 1) + " " +
                                  quoted(inf.columns[fi].name));
      v[static_cast<std::size_t>(slot)] = x;
    }
    double t = 0.0;
    if (t_field >= 0) {
      const double raw = v[kT];
      t = raw * inf.time_scale;
      if (!rec.t_s.empty() && !(t > rec.t_s.back()))
        return parse_error_at(
            source, line.number, static_cast<std::size_t>(t_field) + 1,
            "timestamp " + format_double(raw) + " is not greater than the previous one, " +
                format_double(prev_t_raw) + " (line " + std::to_string(prev_t_line) +
                "), in column " + std::to_string(t_field + 1) + " " +
                quoted(inf.columns[static_cast<std::size_t>(t_field)].name) +
                " (timestamps must strictly increase)");
      prev_t_raw = raw;
      prev_t_line = line.number;
    } else {
      t = static_cast<double>(rec.t_s.size()) / *opt.sample_rate_hz;
    }
    if (rec.t_s.empty()) inf.first_data_line = line.number;
    rec.t_s.push_back(t);
    rec.accel.emplace_back(v[kAx], v[kAy], v[kAz]);
    if (gyro) rec.gyro.emplace_back(v[kGx], v[kGy], v[kGz]);
    if (mag) rec.mag.emplace_back(v[kMx], v[kMy], v[kMz]);
    if (temp) rec.temp_C.push_back(v[kTemp]);
  }
  if (rec.t_s.empty()) {
    return parse_error_at(source, eof.line, eof.column,
                          "no data rows after the header (line " + std::to_string(names_line) +
                              ")");
  }
  inf.data_rows = rec.t_s.size();
  if (info != nullptr) *info = std::move(inf);
  return rec;
}

Result<Recording> read_recording_csv(const std::string& path, const CsvReadOptions& opt,
                                     CsvReadInfo* info) {
  auto text = detail::read_file_text(path);
  if (!text) return text.error();
  return parse_recording_csv(*text, path, opt, info);
}

Result<std::string> format_recording_csv(const Recording& rec) {
  const std::size_t n = rec.t_s.size();
  if (n == 0) return make_error(ErrorCode::invalid_argument, "the recording is empty");
  if (Status st = rec.validate(); !st.ok()) return st.error();

  const bool gyro = rec.has_gyro(), mag = rec.has_mag(), temp = rec.has_temp();
  std::string out = "t,ax,ay,az";
  if (gyro) out += ",gx,gy,gz";
  if (mag) out += ",mx,my,mz";
  if (temp) out += ",temp";
  out += '\n';
  out.reserve(out.size() + n * (16 + 3 * 24 + (gyro ? 3 * 24 : 0) + (mag ? 3 * 24 : 0)));
  auto put3 = [&out](const Vec3& x) {
    for (int k = 0; k < 3; ++k) {
      out += ',';
      out += format_double(x[k]);
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    out += format_double(rec.t_s[i]);
    put3(rec.accel[i]);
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
  return detail::write_file_atomic(path, *text);
}

}  // namespace imucal
