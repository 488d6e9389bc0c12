// Other tools' calibration formats: imu_tk, imucal (Python), Magneto, Fusion
// and a C header (see include/imucal/formats.hpp and cmake/docs/formats.md).
#include "imucal/formats.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <utility>

#include "imucal/version.hpp"
#include "io/file_util.hpp"
#include "io/json_util.hpp"

namespace imucal {
namespace {

using detail::format_double;
using detail::NumberParse;
using detail::parse_double;
using nlohmann::json;

// |det| at or below this fraction of ||M||_F^3 counts as singular (as the calibration file).
constexpr double kSingularRelDet = 1e-12;

bool is_singular(const Mat3& m) {
  const double n = m.norm();
  return !(std::abs(m.determinant()) > kSingularRelDet * n * n * n);
}

// imu_tk's MultiPosCalibration and imucal's FerrarisCalibration default gravity, m/s^2.
constexpr double kToolDefaultGravity_mps2 = 9.81;

// ------------------------------------------------------------------ text scanning

// One blank-separated token of a line.
struct Token {
  std::string_view text;
  std::size_t column = 1;  // 1-based byte column
};

// One line of a text file, split into tokens.
struct Line {
  std::size_t number = 0;  // 1-based
  std::string_view text;   // without the line end
  std::vector<Token> tokens;
};

// The lines of a text (a BOM already removed), CR of CRLF dropped.
std::vector<Line> split_lines(std::string_view text) {
  std::vector<Line> lines;
  std::size_t pos = 0, number = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
    Line l;
    l.number = ++number;
    l.text = text.substr(pos, end - pos);
    if (!l.text.empty() && l.text.back() == '\r') l.text.remove_suffix(1);
    std::size_t i = 0;
    while (i < l.text.size()) {
      while (i < l.text.size() && (l.text[i] == ' ' || l.text[i] == '\t')) ++i;
      if (i >= l.text.size()) break;
      const std::size_t s = i;
      while (i < l.text.size() && l.text[i] != ' ' && l.text[i] != '\t') ++i;
      l.tokens.push_back({l.text.substr(s, i - s), s + 1});
    }
    lines.push_back(std::move(l));
    pos = nl == std::string_view::npos ? text.size() : nl + 1;
  }
  return lines;
}

std::string at(const std::string& source, std::size_t line, std::size_t column) {
  return source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
}

// "source:line:column: " of the end of the text.
std::string at_end(const std::string& source, std::string_view text) {
  const detail::TextPosition p = detail::position_of_offset(text, text.size());
  return at(source, p.line, p.column);
}

// A finite number, or the reason it is not one.
std::optional<std::string> number_of(std::string_view s, double& out) {
  const NumberParse r = parse_double(s, out);
  if (r == NumberParse::not_number) return "\"" + std::string(s) + "\" is not a number";
  if (r != NumberParse::ok) return "\"" + std::string(s) + "\" is out of the range of a double";
  if (std::isnan(out)) return "\"" + std::string(s) + "\" is NaN";
  if (std::isinf(out)) return "\"" + std::string(s) + "\" is infinite";
  return std::nullopt;
}

// The numbers of a line that must hold exactly `n` of them (what = "row 2 of T").
Result<std::vector<double>> line_numbers(const Line& l, std::size_t n, const std::string& what,
                                         const std::string& source) {
  if (l.tokens.size() != n) {
    const std::size_t col = l.tokens.size() > n ? l.tokens[n].column : l.text.size() + 1;
    return make_error(ErrorCode::parse, at(source, l.number, col) + "expected " +
                                            std::to_string(n) + (n == 1 ? " number" : " numbers") +
                                            " in " + what + ", found " +
                                            std::to_string(l.tokens.size()));
  }
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i)
    if (auto why = number_of(l.tokens[i].text, v[i]))
      return make_error(ErrorCode::parse, at(source, l.number, l.tokens[i].column) + *why + " (" +
                                              what + ", number " + std::to_string(i + 1) + ")");
  return v;
}

bool blank(const Line& l) { return l.tokens.empty(); }

// The number of a diagonal element small enough to make T or the misalignment explode.
constexpr double kMinDiagonalFraction = 1e-6;

// Checks that diag(S) can be the scale of a unit-diagonal misalignment.
std::optional<Error> check_diagonal(const TriadCalibration& cal, const char* form) {
  if (!cal.is_finite())
    return make_error(ErrorCode::invalid_argument, std::string(form) + ": S or b is not finite");
  for (int j = 0; j < 3; ++j) {
    const double col = cal.S.col(j).norm();
    if (!(std::abs(cal.S(j, j)) > kMinDiagonalFraction * col))
      return make_error(ErrorCode::invalid_argument,
                        std::string(form) + ": the diagonal element S[" + std::to_string(j) + "][" +
                            std::to_string(j) + "] = " + format_double(cal.S(j, j)) +
                            " is zero or negligible against its column (the calibration swaps "
                            "axes), which a unit-diagonal misalignment cannot hold");
  }
  return std::nullopt;
}

// A double t next to s / k with fl(t * k) == s when there is one (else the nearest quotient).
double exact_factor(double s, double k) {
  const double q = s / k;
  if (q * k == s) return q;
  double up = q, down = q;
  for (int step = 0; step < 4; ++step) {
    up = std::nextafter(up, HUGE_VAL);
    down = std::nextafter(down, -HUGE_VAL);
    if (up * k == s) return up;
    if (down * k == s) return down;
  }
  return q;
}

// ------------------------------------------------------------------ number text

std::string json_number(double x) {
  std::string s = format_double(x);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // 1 -> 1.0 (as Python writes)
  return s;
}

std::string json_string(const std::string& s) {
  return json(s).dump(-1, ' ', false, json::error_handler_t::replace);
}

// A float literal (the nearest float, shortest text that reads back to it), or why not.
Result<std::string> float_literal(double x, const std::string& what) {
  if (!std::isfinite(x)) return make_error(ErrorCode::invalid_argument, what + " is not finite");
  if (std::abs(x) > static_cast<double>(FLT_MAX))
    return make_error(ErrorCode::invalid_argument,
                      what + " = " + format_double(x) + " is too large for a float");
  const float f = static_cast<float>(x);
  if (x != 0.0 && f == 0.0f)
    return make_error(ErrorCode::invalid_argument, what + " = " + format_double(x) +
                                                       " is too small for a float (it would be 0)");
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, f);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s + "f";
}

// Text safe inside a C block comment.
std::string comment_text(std::string s) {
  for (std::size_t i = 0; (i = s.find("*/", i)) != std::string::npos;) s.replace(i, 2, "* /");
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

// A C string literal of free text (non-ASCII bytes as octal escapes).
std::string c_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c >= 0x7f) {
      char b[8];
      b[0] = '\\';
      b[1] = static_cast<char>('0' + ((c >> 6) & 7));
      b[2] = static_cast<char>('0' + ((c >> 3) & 7));
      b[3] = static_cast<char>('0' + (c & 7));
      out.append(b, 4);
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

const std::optional<CalibrationBlock>& block_of(const CalibrationFile& f, CalibrationBlockKind k) {
  switch (k) {
    case CalibrationBlockKind::accelerometer: return f.accelerometer;
    case CalibrationBlockKind::gyroscope: return f.gyroscope;
    case CalibrationBlockKind::magnetometer: break;
  }
  return f.magnetometer;
}

std::optional<CalibrationBlock>& block_of(CalibrationFile& f, CalibrationBlockKind k) {
  return const_cast<std::optional<CalibrationBlock>&>(
      block_of(static_cast<const CalibrationFile&>(f), k));
}

constexpr CalibrationBlockKind kAllBlocks[3] = {CalibrationBlockKind::accelerometer,
                                                CalibrationBlockKind::gyroscope,
                                                CalibrationBlockKind::magnetometer};

// "counts -> g" or "units not stated".
std::string units_text(const CalibrationBlock& b) {
  if (b.input_unit.empty() && b.output_unit.empty()) return "units not stated";
  return (b.input_unit.empty() ? std::string("?") : b.input_unit) + " -> " +
         (b.output_unit.empty() ? std::string("?") : b.output_unit);
}

// ------------------------------------------------------------------ imucal JSON reading

class ImucalJsonReader {
 public:
  ImucalJsonReader(std::string_view text, const std::string& source)
      : text_(text), source_(source), loc_(text) {}

  Result<ImportedCalibration> read(const json& root, std::optional<double> gravity) {
    if (!root.is_object())
      return fail(
          {}, "expected a JSON object at the top level, found " + std::string(root.type_name()));
    ImportedCalibration out;
    const auto ver = root.find("_format_version");
    const bool legacy = ver == root.end();
    if (!legacy) {
      if (!ver->is_string())
        return fail({{"_format_version"}},
                    "expected a string such as \"2.0\", found " + std::string(ver->type_name()));
      const std::string v = ver->get<std::string>();
      int major = 0, minor = 0, patch = 0;
      if (!parse_version(v, major, minor, patch))
        return fail({{"_format_version"}}, "\"" + v + "\" is not a version such as \"2.0\"");
      if (major > 2 || (major == 2 && (minor > 0 || patch > 0)))
        return fail({{"_format_version"}},
                    "\"" + v + "\" is newer than the imucal format this library reads (2.0)",
                    ErrorCode::unsupported);
      if (major < 2)
        return fail({{"_format_version"}},
                    "\"" + v +
                        "\" is not a format imucal 2.0 wrote (a file without "
                        "_format_version is read as imucal's legacy format)");
    } else {
      out.warnings.push_back(
          source_ +
          ": no \"_format_version\": read as imucal's legacy (before 2.0) format, as "
          "imucal.legacy.load_v1_json() does");
    }
    const auto ct = root.find("cal_type");
    if (ct == root.end())
      return fail({}, "missing key \"cal_type\" (\"Ferraris\"): not an imucal calibration file");
    if (!ct->is_string())
      return fail({{"cal_type"}}, "expected a string, found " + std::string(ct->type_name()));
    const std::string cal_type = ct->get<std::string>();
    if (cal_type != "Ferraris" && cal_type != "Turntable")
      return fail({{"cal_type"}}, "\"" + cal_type +
                                      "\" is not a calibration this library reads (it reads "
                                      "\"Ferraris\" and \"Turntable\": K_a, R_a, b_a, K_g, R_g, "
                                      "K_ga, b_g)");
    Mat3 Ka, Ra, Kg, Rg;
    Vec3 ba, bg;
    for (auto [key, m] :
         {std::pair<const char*, Mat3*>{"K_a", &Ka}, {"R_a", &Ra}, {"K_g", &Kg}, {"R_g", &Rg}})
      if (auto e = read_matrix(root, key, *m, false)) return *e;
    for (auto [key, v] : {std::pair<const char*, Vec3*>{"b_a", &ba}, {"b_g", &bg}})
      if (auto e = read_vector(root, key, *v)) return *e;
    Mat3 Kga = Mat3::Zero();
    bool has_kga = false;
    if (auto e = read_matrix(root, "K_ga", Kga, true, &has_kga)) return *e;

    // units
    const char* gyr_key = "gyr_unit";
    if (legacy && root.find("gyr_unit") == root.end()) gyr_key = "gyro_unit";
    std::string acc_unit, gyr_unit, from_acc, from_gyr;
    for (auto [key, dest] : {std::pair<const char*, std::string*>{"acc_unit", &acc_unit},
                             {gyr_key, &gyr_unit},
                             {"from_acc_unit", &from_acc},
                             {"from_gyr_unit", &from_gyr}}) {
      const auto it = root.find(key);
      if (it == root.end() || it->is_null()) continue;
      if (!it->is_string())
        return fail({{key}}, "expected a string or null, found " + std::string(it->type_name()));
      *dest = it->get<std::string>();
    }

    const std::string method = cal_type == "Turntable" ? "ferraris-turntable" : "ferraris";
    CalibrationBlock acc, gyr;
    acc.cal.S = Ra.inverse() * Ka.inverse();
    acc.cal.b = ba;
    acc.method = method;
    acc.input_unit = from_acc;
    acc.output_unit = acc_unit;
    if (gravity) {
      acc.gravity = *gravity;
    } else if (acc_unit == "g") {
      acc.gravity = 1.0;
    } else {
      acc.gravity = kToolDefaultGravity_mps2;
      if (acc_unit != "m/s^2")
        out.warnings.push_back(
            source_ + ": the accelerometer unit is " +
            (acc_unit.empty() ? std::string("not stated") : "\"" + acc_unit + "\"") +
            ": assumed imucal's default gravity 9.81 (give the gravity to change it)");
    }
    gyr.cal.S = Rg.inverse() * Kg.inverse();
    gyr.cal.b = bg;
    gyr.method = method;
    gyr.input_unit = from_gyr;
    gyr.output_unit = gyr_unit;
    if (has_kga) gyr.g_sensitivity = Kga;
    for (auto [key, b] :
         {std::pair<const char*, const CalibrationBlock*>{"K_a", &acc}, {"K_g", &gyr}})
      if (!b->cal.is_finite())
        return fail({{key}}, "R^-1 K^-1 is not finite (a K or R too close to singular)");
    out.file.accelerometer = std::move(acc);
    out.file.gyroscope = std::move(gyr);
    return out;
  }

 private:
  using Path = detail::JsonPath;

  Error fail(const Path& path, const std::string& reason, ErrorCode code = ErrorCode::parse) const {
    std::string msg = detail::source_location(source_, text_, loc_.locate(path));
    const std::string p = detail::json_path_string(path);
    if (!p.empty()) msg += p + ": ";
    return make_error(code, msg + reason);
  }

  static bool parse_version(const std::string& v, int& major, int& minor, int& patch) {
    int parts[3] = {0, 0, 0};
    int n = 0;
    std::size_t i = 0;
    while (i < v.size() && n < 3) {
      const char* b = v.data() + i;
      const auto r = std::from_chars(b, v.data() + v.size(), parts[n]);
      if (r.ec != std::errc() || r.ptr == b) return false;
      ++n;
      i = static_cast<std::size_t>(r.ptr - v.data());
      if (i == v.size()) break;
      if (v[i] != '.') return false;
      ++i;
      if (i == v.size()) return false;
    }
    if (i != v.size() || n == 0) return false;
    major = parts[0];
    minor = parts[1];
    patch = parts[2];
    return true;
  }

  std::optional<Error> read_numbers(const json& j, Path path, double* out) const {
    if (!j.is_array())
      return fail(path, "expected an array of 3 numbers, found " + std::string(j.type_name()));
    if (j.size() != 3)
      return fail(path, "expected 3 numbers, found " + std::to_string(j.size()) + " elements");
    for (std::size_t i = 0; i < 3; ++i) {
      const Path p = detail::json_path_index(path, i);
      if (!j[i].is_number())
        return fail(p, "expected a number, found " + std::string(j[i].type_name()));
      out[i] = j[i].get<double>();
      if (!std::isfinite(out[i])) return fail(p, "value is not finite");
    }
    return std::nullopt;
  }

  std::optional<Error> read_vector(const json& root, const char* key, Vec3& v) const {
    const auto it = root.find(key);
    if (it == root.end()) return fail({}, std::string("missing key \"") + key + "\"");
    double x[3];
    if (auto e = read_numbers(*it, {{key}}, x)) return e;
    v = Vec3(x[0], x[1], x[2]);
    return std::nullopt;
  }

  std::optional<Error> read_matrix(const json& root, const char* key, Mat3& m, bool nullable,
                                   bool* present = nullptr) const {
    const auto it = root.find(key);
    if (it == root.end() || (nullable && it->is_null())) {
      if (nullable) return std::nullopt;
      return fail({}, std::string("missing key \"") + key + "\" (3x3 array of numbers)");
    }
    const Path path = {{key}};
    if (!it->is_array())
      return fail(path, "expected a 3x3 array of numbers, found " + std::string(it->type_name()));
    if (it->size() != 3) return fail(path, "expected 3 rows, found " + std::to_string(it->size()));
    for (std::size_t r = 0; r < 3; ++r) {
      double row[3];
      if (auto e = read_numbers((*it)[r], detail::json_path_index(path, r), row)) return e;
      for (int c = 0; c < 3; ++c) m(static_cast<int>(r), c) = row[c];
    }
    if (std::string_view(key) != "K_ga" && is_singular(m))  // K_ga may be anything
      return fail(path, "matrix is singular (determinant " + format_double(m.determinant()) + ")");
    if (present) *present = true;
    return std::nullopt;
  }

  std::string_view text_;
  const std::string& source_;
  detail::JsonLocator loc_;
};

// ------------------------------------------------------------------ imucal JSON writing

void append_py_matrix(std::string& out, const char* key, const Mat3& m) {
  out += "    \"" + std::string(key) + "\": [\n";
  for (int r = 0; r < 3; ++r) {
    out += "        [\n";
    for (int c = 0; c < 3; ++c)
      out += "            " + json_number(m(r, c)) + (c < 2 ? ",\n" : "\n");
    out += r < 2 ? "        ],\n" : "        ]\n";
  }
  out += "    ],\n";
}

void append_py_vector(std::string& out, const char* key, const Vec3& v) {
  out += "    \"" + std::string(key) + "\": [\n";
  for (int i = 0; i < 3; ++i) out += "        " + json_number(v[i]) + (i < 2 ? ",\n" : "\n");
  out += "    ],\n";
}

std::string py_string_or_null(const std::string& s) { return s.empty() ? "null" : json_string(s); }

// ------------------------------------------------------------------ C output

// "{{a, b, c},\n<indent>{d, e, f},\n<indent>{g, h, i}}": the rows aligned under the
// first when the text is placed after `column` characters of its line.
Result<std::string> c_matrix(const Mat3& m, const std::string& what, std::size_t column) {
  std::string out = "{";
  for (int r = 0; r < 3; ++r) {
    out += r == 0 ? "{" : ",\n" + std::string(column + 1, ' ') + "{";
    for (int c = 0; c < 3; ++c) {
      auto f =
          float_literal(m(r, c), what + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
      if (!f) return f.error();
      out += (c ? ", " : "") + *f;
    }
    out += "}";
  }
  return out + "}";
}

Result<std::string> c_vector(const Vec3& v, const std::string& what) {
  std::string out = "{";
  for (int i = 0; i < 3; ++i) {
    auto f = float_literal(v[i], what + "[" + std::to_string(i) + "]");
    if (!f) return f.error();
    out += (i ? ", " : "") + *f;
  }
  return out + "}";
}

bool is_c_identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

}  // namespace

// ------------------------------------------------------------------ block names

const char* to_string(CalibrationBlockKind k) noexcept {
  switch (k) {
    case CalibrationBlockKind::accelerometer: return "accelerometer";
    case CalibrationBlockKind::gyroscope: return "gyroscope";
    case CalibrationBlockKind::magnetometer: return "magnetometer";
  }
  return "?";
}

Result<CalibrationBlockKind> parse_block_kind(std::string_view name) {
  if (name == "accelerometer" || name == "accel") return CalibrationBlockKind::accelerometer;
  if (name == "gyroscope" || name == "gyro") return CalibrationBlockKind::gyroscope;
  if (name == "magnetometer" || name == "mag") return CalibrationBlockKind::magnetometer;
  return make_error(
      ErrorCode::invalid_argument,
      "unknown block \"" + std::string(name) + "\": one of accelerometer, gyroscope, magnetometer");
}

// ------------------------------------------------------------------ imu_tk

Result<ImuTkMatrices> parse_imu_tk_matrices(std::string_view text, const std::string& source_name) {
  text.remove_prefix(detail::utf8_bom_size(text));
  const std::vector<Line> lines = split_lines(text);
  static const char* kGroup[2] = {"the misalignment matrix T", "the scale matrix K"};
  ImuTkMatrices m;
  int row = 0;        // rows of T and K read (0..6)
  int bias_read = 0;  // numbers of b read
  bool bias_as_row = false;
  for (const Line& l : lines) {
    if (blank(l)) continue;
    if (row < 6) {
      const std::string what = "row " + std::to_string(row % 3 + 1) + " of " + kGroup[row / 3] +
                               " (imu_tk's save() writes three rows of three numbers)";
      auto v = line_numbers(l, 3, what, source_name);
      if (!v) return v.error();
      Mat3& M = row < 3 ? m.T : m.K;
      for (int c = 0; c < 3; ++c) M(row % 3, c) = (*v)[static_cast<std::size_t>(c)];
      ++row;
      continue;
    }
    if (bias_read == 3) {
      return make_error(ErrorCode::parse,
                        at(source_name, l.number, l.tokens[0].column) +
                            "unexpected text after the bias vector b: an imu_tk calibration file "
                            "holds T (3x3), K (3x3) and b (3) only");
    }
    if (bias_read == 0 && l.tokens.size() == 3) bias_as_row = true;
    if (bias_as_row) {
      auto v = line_numbers(l, 3, "the bias vector b", source_name);
      if (!v) return v.error();
      m.b = Vec3((*v)[0], (*v)[1], (*v)[2]);
      bias_read = 3;
      continue;
    }
    auto v = line_numbers(l, 1,
                          "row " + std::to_string(bias_read + 1) +
                              " of the bias vector b (imu_tk's save() writes it as a column, one "
                              "number per line)",
                          source_name);
    if (!v) return v.error();
    m.b[bias_read++] = (*v)[0];
  }
  if (row < 6 || bias_read < 3) {
    std::string where = row < 6 ? "row " + std::to_string(row % 3 + 1) + " of " + kGroup[row / 3]
                                : "row " + std::to_string(bias_read + 1) + " of the bias vector b";
    return make_error(ErrorCode::parse,
                      at_end(source_name, text) +
                          (row == 0 ? std::string("empty file: ") : std::string("truncated: ")) +
                          "expected " + where +
                          " (an imu_tk calibration file holds T (3x3), K (3x3) and b (3))");
  }
  const TriadCalibration cal = imu_tk_calibration(m);
  if (!cal.S.allFinite() || is_singular(cal.S))
    return make_error(ErrorCode::parse, at(source_name, 1, 1) +
                                            "T * K is singular or not finite (determinant " +
                                            format_double(cal.S.determinant()) + ")");
  return m;
}

std::string format_imu_tk_matrices(const ImuTkMatrices& m) {
  std::string out;
  auto matrix = [&](const auto& M, int rows, int cols) {
    std::vector<std::string> cells;
    std::size_t width = 0;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        cells.push_back(format_double(M(r, c)));
        width = std::max(width, cells.back().size());
      }
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const std::string& s = cells[static_cast<std::size_t>(r * cols + c)];
        if (c) out += ' ';
        out.append(width - s.size(), ' ');
        out += s;
      }
      out += '\n';
    }
    out += '\n';
  };
  matrix(m.T, 3, 3);
  matrix(m.K, 3, 3);
  matrix(m.b, 3, 1);
  return out;
}

TriadCalibration imu_tk_calibration(const ImuTkMatrices& m) {
  TriadCalibration c;
  c.S = m.T * m.K;
  c.b = m.b;
  return c;
}

Result<ImuTkMatrices> imu_tk_matrices(const TriadCalibration& cal) {
  if (auto e = check_diagonal(cal, "imu_tk")) return *e;
  ImuTkMatrices m;
  m.K = Mat3::Zero();
  for (int j = 0; j < 3; ++j) {
    const double k = cal.S(j, j);
    m.K(j, j) = k;
    for (int i = 0; i < 3; ++i) m.T(i, j) = i == j ? 1.0 : exact_factor(cal.S(i, j), k);
  }
  m.b = cal.b;
  if (!m.T.allFinite())
    return make_error(ErrorCode::invalid_argument, "imu_tk: an element of T is too large");
  return m;
}

// ------------------------------------------------------------------ imucal (Python)

Result<ImportedCalibration> parse_imucal_python_json(std::string_view text,
                                                     const std::string& source_name,
                                                     std::optional<double> gravity) {
  text.remove_prefix(detail::utf8_bom_size(text));
  auto root = detail::parse_json_document(text, source_name);
  if (!root) return root.error();
  ImucalJsonReader reader(text, source_name);
  return reader.read(*root, gravity);
}

Result<ExportText> format_imucal_python_json(const CalibrationFile& file) {
  if (!file.accelerometer || !file.gyroscope)
    return make_error(ErrorCode::invalid_argument,
                      std::string("imucal's calibration JSON holds an accelerometer and a "
                                  "gyroscope calibration together; the file has no ") +
                          (file.accelerometer ? "gyroscope" : "accelerometer") + " block");
  const CalibrationBlock& a = *file.accelerometer;
  const CalibrationBlock& g = *file.gyroscope;
  auto fa = to_ferraris(a.cal);
  if (!fa) return make_error(fa.error().code, "accelerometer block: " + fa.error().message);
  auto fg = to_ferraris(g.cal);
  if (!fg) return make_error(fg.error().code, "gyroscope block: " + fg.error().message);
  ExportText out;
  if (file.magnetometer)
    out.warnings.push_back(
        "the magnetometer block is left out: imucal's calibration JSON has no magnetometer");
  const bool turntable = a.method == "ferraris-turntable" && g.method == "ferraris-turntable";
  std::string& t = out.text;
  t = "{\n";
  t += "    \"acc_unit\": " + py_string_or_null(a.output_unit) + ",\n";
  t += "    \"gyr_unit\": " + py_string_or_null(g.output_unit) + ",\n";
  t += "    \"from_acc_unit\": " + py_string_or_null(a.input_unit) + ",\n";
  t += "    \"from_gyr_unit\": " + py_string_or_null(g.input_unit) + ",\n";
  std::string comment = std::string("exported by libimucal ") + version_string();
  if (!a.method.empty() || !g.method.empty())
    comment += " (accelerometer: " + (a.method.empty() ? std::string("?") : a.method) +
               ", gyroscope: " + (g.method.empty() ? std::string("?") : g.method) + ")";
  t += "    \"comment\": " + json_string(comment) + ",\n";
  append_py_matrix(t, "K_a", Mat3(fa->k.asDiagonal()));
  append_py_matrix(t, "R_a", fa->R);
  append_py_vector(t, "b_a", fa->b);
  append_py_matrix(t, "K_g", Mat3(fg->k.asDiagonal()));
  append_py_matrix(t, "R_g", fg->R);
  append_py_matrix(t, "K_ga", g.g_sensitivity ? *g.g_sensitivity : Mat3::Zero());
  append_py_vector(t, "b_g", fg->b);
  t += std::string("    \"cal_type\": \"") + (turntable ? "Turntable" : "Ferraris") + "\",\n";
  t += std::string("    \"_format_version\": \"") + kImucalPythonFormatVersion + "\"\n}\n";
  for (const std::string* u : {&a.input_unit, &a.output_unit, &g.input_unit, &g.output_unit})
    if (u->empty()) {
      out.warnings.push_back(
          "a unit of the accelerometer or gyroscope block is not stated: written as null "
          "(imucal's calibrate() then needs that unit passed as None)");
      break;
    }
  return out;
}

// ------------------------------------------------------------------ Magneto

Result<MagnetoOutput> parse_magneto_output(std::string_view text, const std::string& source_name) {
  text.remove_prefix(detail::utf8_bom_size(text));
  const std::vector<Line> lines = split_lines(text);
  constexpr std::string_view kB = "Combined bias vector B";
  constexpr std::string_view kA = "Correction matrix Ainv";
  std::size_t bi = lines.size(), ai = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (bi == lines.size() && lines[i].text.find(kB) != std::string_view::npos) bi = i;
    if (ai == lines.size() && lines[i].text.find(kA) != std::string_view::npos) ai = i;
  }
  if (bi == lines.size() || ai == lines.size())
    return make_error(ErrorCode::parse,
                      at(source_name, 1, 1) + "no \"" + std::string(bi == lines.size() ? kB : kA) +
                          "\" line: not Magneto's output (the .lis text it prints, with the "
                          "bias vector B and the correction matrix Ainv)");
  // The non-blank lines after line i, up to n of them.
  auto following = [&](std::size_t i, std::size_t n) {
    std::vector<const Line*> out;
    for (std::size_t k = i + 1; k < lines.size() && out.size() < n; ++k)
      if (!blank(lines[k])) out.push_back(&lines[k]);
    return out;
  };
  MagnetoOutput m;
  const auto brow = following(bi, 1);
  if (brow.empty())
    return make_error(ErrorCode::parse, at_end(source_name, text) +
                                            "truncated: expected the three numbers of B after "
                                            "line " +
                                            std::to_string(lines[bi].number));
  auto b = line_numbers(*brow[0], 3, "the bias vector B", source_name);
  if (!b) return b.error();
  m.cal.b = Vec3((*b)[0], (*b)[1], (*b)[2]);
  const auto arows = following(ai, 3);
  for (std::size_t r = 0; r < 3; ++r) {
    if (r >= arows.size())
      return make_error(ErrorCode::parse, at_end(source_name, text) + "truncated: expected row " +
                                              std::to_string(r + 1) +
                                              " of the correction matrix Ainv");
    auto v = line_numbers(*arows[r], 3,
                          "row " + std::to_string(r + 1) + " of the correction matrix Ainv",
                          source_name);
    if (!v) return v.error();
    for (int c = 0; c < 3; ++c) m.cal.S(static_cast<int>(r), c) = (*v)[static_cast<std::size_t>(c)];
  }
  // "Correction matrix Ainv, using Hm=   369.4:"
  const std::string_view head = lines[ai].text;
  const std::size_t eq = head.find("Hm=");
  if (eq != std::string_view::npos) {
    std::size_t s = eq + 3;
    while (s < head.size() && (head[s] == ' ' || head[s] == '\t')) ++s;
    std::size_t e = s;
    while (e < head.size() && head[e] != ':' && head[e] != ' ' && head[e] != '\t') ++e;
    double hm = 0.0;
    if (auto why = number_of(head.substr(s, e - s), hm); why || !(hm > 0.0))
      return make_error(ErrorCode::parse, at(source_name, lines[ai].number, s + 1) +
                                              "Hm: " + (why ? *why : "must be positive"));
    m.hm = hm;
  }
  if (is_singular(m.cal.S))
    return make_error(ErrorCode::parse, at(source_name, arows[0]->number, 1) +
                                            "the correction matrix Ainv is singular");
  return m;
}

// ------------------------------------------------------------------ Fusion

Result<FusionForm> fusion_form(const TriadCalibration& cal) {
  if (auto e = check_diagonal(cal, "Fusion")) return *e;
  FusionForm f;
  f.sensitivity = cal.S.diagonal();
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i)
      f.misalignment(i, j) = i == j ? 1.0 : exact_factor(cal.S(i, j), f.sensitivity[j]);
  f.offset = cal.b;
  return f;
}

Result<ExportText> format_fusion(const CalibrationFile& file) {
  ExportText out;
  std::string& t = out.text;
  t = "/* Fusion (xioTechnologies) calibration, libimucal ";
  t += version_string();
  t += ".\n * FusionCalibrationInertial: calibrated = misalignment * ((uncalibrated - offset) * "
       "sensitivity)\n * FusionCalibrationMagnetic: calibrated = softIronMatrix * (uncalibrated - "
       "hardIronOffset)\n * Fusion's AHRS takes the gyroscope in deg/s and the accelerometer in g. "
       "*/\n";
  bool any = false;
  for (CalibrationBlockKind k : kAllBlocks) {
    const auto& blk = block_of(file, k);
    if (!blk) continue;
    any = true;
    const std::string name = to_string(k);
    t += "\n/* " + name + ": " + comment_text(units_text(*blk)) +
         (blk->method.empty() ? "" : ", method " + comment_text(blk->method)) + " */\n";
    if (k == CalibrationBlockKind::magnetometer) {
      const std::string head = "const FusionMatrix softIronMatrix = {";
      auto m = c_matrix(blk->cal.S, "magnetometer S", head.size());
      if (!m) return m.error();
      auto v = c_vector(blk->cal.b, "magnetometer b");
      if (!v) return v.error();
      t += head + *m + "};\n";
      t += "const FusionVector hardIronOffset = {" + *v + "};\n";
      continue;
    }
    auto f = fusion_form(blk->cal);
    if (!f) return make_error(f.error().code, name + " block: " + f.error().message);
    const std::string prefix = k == CalibrationBlockKind::gyroscope ? "gyroscope" : "accelerometer";
    const std::string head = "const FusionMatrix " + prefix + "Misalignment = {";
    auto m = c_matrix(f->misalignment, name + " misalignment", head.size());
    if (!m) return m.error();
    auto s = c_vector(f->sensitivity, name + " sensitivity");
    if (!s) return s.error();
    auto o = c_vector(f->offset, name + " offset");
    if (!o) return o.error();
    t += head + *m + "};\n";
    t += "const FusionVector " + prefix + "Sensitivity = {" + *s + "};\n";
    t += "const FusionVector " + prefix + "Offset = {" + *o + "};\n";
    const std::string& u = blk->output_unit;
    if (k == CalibrationBlockKind::gyroscope) {
      if (!u.empty() && u != "deg/s" && u != "dps")
        out.warnings.push_back("the gyroscope's output unit is " + u +
                               "; Fusion's AHRS takes deg/s (scale the sensitivity)");
      if (blk->g_sensitivity && !blk->g_sensitivity->isZero(0.0))
        out.warnings.push_back(
            "the gyroscope's g-sensitivity is left out: Fusion's calibration model has none");
    } else if (!u.empty() && u != "g") {
      out.warnings.push_back("the accelerometer's output unit is " + u +
                             "; Fusion's AHRS takes g (scale the sensitivity)");
    }
  }
  if (!any)
    return make_error(ErrorCode::invalid_argument, "the calibration has no block to export");
  return out;
}

// ------------------------------------------------------------------ C header

Result<std::string> format_c_header(const CalibrationFile& file, const CHeaderOptions& options) {
  if (!is_c_identifier(options.guard))
    return make_error(ErrorCode::invalid_argument,
                      "the include guard \"" + options.guard + "\" is not a C identifier");
  std::string t = "/* Calibration constants generated by libimucal ";
  t += version_string();
  if (!options.source_name.empty()) t += " from " + comment_text(options.source_name);
  t += ".\n * Each block: calibrated = S * (raw - B); the gyroscope also subtracts\n"
       " * G_SENSITIVITY * (calibrated accelerometer) from the raw reading first:\n"
       " * calibrated = S * (raw - B - G_SENSITIVITY * accel_calibrated).\n"
       " * Nearest floats of the file's doubles (about 7 significant digits). C99. */\n";
  t += "#ifndef " + options.guard + "\n#define " + options.guard + "\n";
  static const char* kPrefix[3] = {"ACCEL", "GYRO", "MAG"};
  static const char* kFn[3] = {"accel", "gyro", "mag"};
  bool any = false;
  for (int k = 0; k < 3; ++k) {
    const auto& blk = block_of(file, kAllBlocks[k]);
    if (!blk) continue;
    any = true;
    const std::string P = std::string("IMUCAL_") + kPrefix[k];
    const std::string name = to_string(kAllBlocks[k]);
    const std::string in = blk->input_unit.empty() ? "raw units (not stated)" : blk->input_unit;
    const std::string outu = blk->output_unit.empty() ? "calibrated units (not stated)"
                                                      : blk->output_unit;
    t += "\n/* " + name + ": " + comment_text(in) + " -> " + comment_text(outu) +
         (blk->method.empty() ? "" : "; method " + comment_text(blk->method)) + " */\n";
    t += "#define " + P.substr(0, 7) + "HAVE_" + kPrefix[k] + " 1\n";
    t += "#define " + P + "_INPUT_UNIT " + c_string(blk->input_unit) + "\n";
    t += "#define " + P + "_OUTPUT_UNIT " + c_string(blk->output_unit) + "\n";
    const std::string s_head = "static const float " + P + "_S[3][3] = ";
    auto S = c_matrix(blk->cal.S, name + " S", s_head.size());
    if (!S) return S.error();
    auto B = c_vector(blk->cal.b, name + " B");
    if (!B) return B.error();
    auto G = float_literal(blk->gravity, name + " gravity");
    if (!G) return G.error();
    t += "/* scale and misalignment: " + comment_text(outu) + " per " + comment_text(in) + " */\n";
    t += s_head + *S + ";\n";
    t += "/* bias, " + comment_text(in) + " */\n";
    t += "static const float " + P + "_B[3] = " + *B + ";\n";
    t += "/* reference magnitude of the calibrated output, " + comment_text(outu) + " */\n";
    t += "static const float " + P + "_GRAVITY = " + *G + ";\n";
    const bool gs = k == 1 && blk->g_sensitivity.has_value();
    if (gs) {
      const std::string k_head = "static const float " + P + "_G_SENSITIVITY[3][3] = ";
      auto K = c_matrix(*blk->g_sensitivity, "gyroscope g-sensitivity", k_head.size());
      if (!K) return K.error();
      const std::string au = file.accelerometer && !file.accelerometer->output_unit.empty()
                                 ? file.accelerometer->output_unit
                                 : "calibrated accelerometer unit";
      t += "/* g-sensitivity: " + comment_text(in) + " per " + comment_text(au) + " */\n";
      t += k_head + *K + ";\n";
    }
    const std::string fn = std::string("imucal_") + kFn[k] + "_apply";
    if (k == 1) {
      t += "/* out = S * (raw - B" + std::string(gs ? " - G_SENSITIVITY * accel" : "") +
           "); accel: the calibrated accelerometer reading" +
           (gs ? "" : " (unused: no g-sensitivity)") + "; out may be raw */\n";
      t += "static inline void " + fn +
           "(const float raw[3], const float accel[3], float out[3]) {\n";
      t += "  float d[3];\n  int i;\n  for (i = 0; i < 3; ++i)\n";
      if (gs)
        t += "    d[i] = raw[i] - " + P + "_B[i] - (" + P + "_G_SENSITIVITY[i][0] * accel[0] + " +
             P + "_G_SENSITIVITY[i][1] * accel[1] + " + P + "_G_SENSITIVITY[i][2] * accel[2]);\n";
      else
        t += "    d[i] = raw[i] - " + P + "_B[i];\n";
      if (!gs) t += "  (void)accel;\n";
    } else {
      t += "/* out = S * (raw - B); out may be raw */\n";
      t += "static inline void " + fn + "(const float raw[3], float out[3]) {\n";
      t += "  float d[3];\n  int i;\n  for (i = 0; i < 3; ++i) d[i] = raw[i] - " + P + "_B[i];\n";
    }
    t += "  for (i = 0; i < 3; ++i)\n    out[i] = " + P + "_S[i][0] * d[0] + " + P +
         "_S[i][1] * d[1] + " + P + "_S[i][2] * d[2];\n}\n";
  }
  if (!any)
    return make_error(ErrorCode::invalid_argument, "the calibration has no block to export");
  t += "\n#endif /* " + options.guard + " */\n";
  return t;
}

// ------------------------------------------------------------------ entry points

Result<ImportedCalibration> import_calibration(std::string_view text,
                                               const std::string& source_name, ImportFormat format,
                                               const ImportOptions& options) {
  if (options.gravity && !(std::isfinite(*options.gravity) && *options.gravity > 0.0))
    return make_error(ErrorCode::invalid_argument, "the gravity must be finite and positive, is " +
                                                       format_double(*options.gravity));
  ImportedCalibration out;
  switch (format) {
    case ImportFormat::imu_tk: {
      if (!options.block)
        return make_error(ErrorCode::invalid_argument,
                          source_name +
                              ": an imu_tk calibration file does not say which triad it holds: "
                              "give the block (accelerometer or gyroscope)");
      auto m = parse_imu_tk_matrices(text, source_name);
      if (!m) return m.error();
      CalibrationBlock b(imu_tk_calibration(*m), 1.0, "imu_tk");
      if (options.gravity) {
        b.gravity = *options.gravity;
      } else if (*options.block == CalibrationBlockKind::accelerometer) {
        b.gravity = kToolDefaultGravity_mps2;
        out.warnings.push_back(source_name +
                               ": imu_tk files hold no gravity: assumed imu_tk's default 9.81 "
                               "(give the gravity the calibration used to change it)");
      }
      block_of(out.file, *options.block) = std::move(b);
      return out;
    }
    case ImportFormat::imucal_json: {
      auto r = parse_imucal_python_json(text, source_name, options.gravity);
      if (!r) return r.error();
      if (options.block) {
        if (*options.block == CalibrationBlockKind::magnetometer)
          return make_error(ErrorCode::invalid_argument,
                            source_name + ": imucal's calibration JSON has no magnetometer block");
        if (*options.block == CalibrationBlockKind::accelerometer) {
          r->file.gyroscope.reset();
        } else {
          r->file.accelerometer.reset();
          if (r->file.gyroscope->g_sensitivity) {
            r->file.gyroscope->g_sensitivity.reset();
            r->warnings.push_back(source_name +
                                  ": the gyroscope's g-sensitivity K_ga is left out: it needs the "
                                  "accelerometer block, which was not imported");
          }
        }
      }
      return r;
    }
    case ImportFormat::magneto: {
      auto m = parse_magneto_output(text, source_name);
      if (!m) return m.error();
      const CalibrationBlockKind k = options.block.value_or(CalibrationBlockKind::magnetometer);
      CalibrationBlock b(m->cal, 1.0, "magneto");
      if (options.gravity) {
        b.gravity = *options.gravity;
      } else if (m->hm > 0.0) {
        b.gravity = m->hm;
      } else {
        out.warnings.push_back(source_name +
                               ": no \"Hm=\" in the correction matrix line: the field norm is "
                               "taken as 1");
      }
      block_of(out.file, k) = std::move(b);
      return out;
    }
  }
  return make_error(ErrorCode::invalid_argument, "unknown import format");
}

Result<ImportedCalibration> import_calibration_file(const std::string& path, ImportFormat format,
                                                    const ImportOptions& options) {
  auto text = detail::read_file_text(path, detail::kMaxSmallFileBytes);
  if (!text) return text.error();
  return import_calibration(*text, path, format, options);
}

Result<ExportText> export_calibration(const CalibrationFile& file, ExportFormat format,
                                      const ExportOptions& options) {
  switch (format) {
    case ExportFormat::imu_tk: {
      CalibrationBlockKind k = CalibrationBlockKind::accelerometer;
      if (options.block) {
        k = *options.block;
      } else if (file.accelerometer && file.gyroscope) {
        return make_error(ErrorCode::invalid_argument,
                          "the calibration has an accelerometer and a gyroscope block and an "
                          "imu_tk file holds one triad: choose the block");
      } else if (file.gyroscope) {
        k = CalibrationBlockKind::gyroscope;
      } else if (!file.accelerometer) {
        return make_error(ErrorCode::invalid_argument,
                          "the calibration has no accelerometer or gyroscope block (choose the "
                          "magnetometer block explicitly to write it in imu_tk's form)");
      }
      const auto& blk = block_of(file, k);
      if (!blk)
        return make_error(ErrorCode::invalid_argument,
                          std::string("the calibration has no ") + to_string(k) + " block");
      auto m = imu_tk_matrices(blk->cal);
      if (!m)
        return make_error(m.error().code,
                          std::string(to_string(k)) + " block: " + m.error().message);
      ExportText out{format_imu_tk_matrices(*m), {}};
      if (blk->g_sensitivity && !blk->g_sensitivity->isZero(0.0))
        out.warnings.push_back(
            "the gyroscope's g-sensitivity is left out: imu_tk's calibration model has none");
      return out;
    }
    case ExportFormat::imucal_json: return format_imucal_python_json(file);
    case ExportFormat::fusion: return format_fusion(file);
    case ExportFormat::c_header: {
      auto h = format_c_header(file, options.c_header);
      if (!h) return h.error();
      return ExportText{std::move(*h), {}};
    }
    case ExportFormat::json: {
      bool any = false;
      for (CalibrationBlockKind k : kAllBlocks) {
        const auto& blk = block_of(file, k);
        if (!blk) continue;
        any = true;
        if (!blk->cal.is_finite() || (blk->g_sensitivity && !blk->g_sensitivity->allFinite()))
          return make_error(ErrorCode::invalid_argument,
                            std::string(to_string(k)) + " block: a value is not finite");
      }
      if (!any)
        return make_error(ErrorCode::invalid_argument, "the calibration has no block to export");
      return ExportText{to_json(file), {}};
    }
  }
  return make_error(ErrorCode::invalid_argument, "unknown export format");
}

}  // namespace imucal
