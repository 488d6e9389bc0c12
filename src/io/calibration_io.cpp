// Reading and writing calibration files (imucal JSON, reference-tool CSV).
#include "imucal/calibration_io.hpp"

#include <sys/stat.h>
#include <Eigen/LU>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "io/file_util.hpp"
#include "io/json_util.hpp"

namespace imucal {
namespace {

using detail::format_double;
using detail::NumberParse;
using detail::parse_double;
using detail::position_of_offset;
using nlohmann::json;

constexpr const char* kBlockNames[3] = {"accelerometer", "gyroscope", "magnetometer"};

// |det S| at or below this fraction of ||S||_F^3 counts as singular.
constexpr double kSingularRelDet = 1e-12;

bool is_singular(const Mat3& S) {
  const double n = S.norm();
  return !(std::abs(S.determinant()) > kSingularRelDet * n * n * n);
}

// ------------------------------------------------------------------ JSON paths

using PathStep = detail::JsonPathStep;

std::string path_string(const std::vector<PathStep>& path) {
  const std::string s = detail::json_path_string(path);
  return s.empty() ? std::string("(root)") : s;
}

// Reads and checks the JSON document; errors carry line:column and JSON path.
class CalibrationJsonReader {
 public:
  CalibrationJsonReader(std::string_view text, const std::string& source)
      : text_(text), source_(source), loc_(text) {}

  Result<CalibrationFile> read(const json& root) {
    if (!root.is_object())
      return fail(
          {}, "expected a JSON object at the top level, found " + std::string(root.type_name()));
    const auto fmt = root.find("format");
    if (fmt == root.end())
      return fail({}, "missing key \"format\" (expected \"" + std::string(kCalibrationFormatName) +
                          "\"): not an imucal calibration file");
    if (!fmt->is_string() || fmt->get_ref<const std::string&>() != kCalibrationFormatName)
      return fail({{"format"}}, "is " + fmt->dump(-1, ' ', false, json::error_handler_t::replace) +
                                    ", expected \"" + kCalibrationFormatName +
                                    "\": not an imucal calibration file");
    const auto ver = root.find("version");
    if (ver == root.end()) return fail({}, "missing key \"version\"");
    if (!ver->is_number_integer())
      return fail({{"version"}}, "must be an integer, found " +
                                     ver->dump(-1, ' ', false, json::error_handler_t::replace));
    // Non-negative integers are stored unsigned, negative ones signed.
    if (ver->is_number_unsigned() &&
        ver->get<std::uint64_t>() > static_cast<std::uint64_t>(kCalibrationFormatVersion))
      return fail({{"version"}},
                  ver->dump() + " is newer than this library supports (it reads versions up to " +
                      std::to_string(kCalibrationFormatVersion) + ")",
                  ErrorCode::unsupported);
    if (ver->get<std::int64_t>() < 1)
      return fail({{"version"}}, ver->dump() + " is not a valid version (must be >= 1)");

    CalibrationFile file;
    std::optional<CalibrationBlock>* slots[3] = {&file.accelerometer, &file.gyroscope,
                                                 &file.magnetometer};
    bool any = false;
    for (int k = 0; k < 3; ++k) {
      const auto it = root.find(kBlockNames[k]);
      if (it == root.end()) continue;
      auto block = read_block(*it, kBlockNames[k]);
      if (!block) return block.error();
      *slots[k] = std::move(*block);
      any = true;
    }
    if (file.gyroscope && file.gyroscope->g_sensitivity && !file.accelerometer)
      return fail({{"gyroscope"}, {"g_sensitivity"}},
                  "needs the accelerometer block: the g-sensitivity multiplies the calibrated "
                  "accelerometer reading");
    if (!any)
      return fail({},
                  "no calibration block: the file needs at least one of \"accelerometer\", "
                  "\"gyroscope\", \"magnetometer\"");
    return file;
  }

 private:
  Error fail(const std::vector<PathStep>& path, const std::string& reason,
             ErrorCode code = ErrorCode::parse) const {
    std::string msg = detail::source_location(source_, text_, loc_.locate(path));
    if (!path.empty()) msg += path_string(path) + ": ";
    return make_error(code, msg + reason);
  }

  static std::string type_of(const json& j) { return j.type_name(); }

  // Reads n numbers of the array at `path` into out.
  std::optional<Error> read_numbers(const json& j, std::vector<PathStep> path, int n,
                                    double* out) const {
    if (!j.is_array())
      return fail(path,
                  "expected an array of " + std::to_string(n) + " numbers, found " + type_of(j));
    if (j.size() != static_cast<std::size_t>(n))
      return fail(path, "expected " + std::to_string(n) + " numbers, found " +
                            std::to_string(j.size()) + " elements");
    for (int i = 0; i < n; ++i) {
      const json& e = j[static_cast<std::size_t>(i)];
      path.push_back({"", i});
      if (!e.is_number()) return fail(path, "expected a number, found " + type_of(e));
      const double x = e.get<double>();
      if (!std::isfinite(x)) return fail(path, "value is not finite");
      out[i] = x;
      path.pop_back();
    }
    return std::nullopt;
  }

  static std::vector<PathStep> sub(std::vector<PathStep> p, const char* key) {
    p.push_back({key});
    return p;
  }

  // A finite number at key, or `fallback` when absent; null allowed when nullable (then empty).
  Result<std::optional<double>> read_number(const json& obj, const std::vector<PathStep>& base,
                                            const char* key, bool required, bool nullable) const {
    const auto it = obj.find(key);
    if (it == obj.end()) {
      if (required) return fail(base, std::string("missing key \"") + key + "\"");
      return std::optional<double>();
    }
    if (it->is_null() && nullable) return std::optional<double>();
    if (!it->is_number())
      return fail(sub(base, key), "expected a number" + std::string(nullable ? " or null" : "") +
                                      ", found " + type_of(*it));
    const double x = it->get<double>();
    if (!std::isfinite(x)) return fail(sub(base, key), "value is not finite");
    return std::optional<double>(x);
  }

  Result<NoiseFigure> read_figure(const json& j, const std::vector<PathStep>& p) const {
    if (!j.is_object()) return fail(p, "expected an object, found " + type_of(j));
    NoiseFigure f;
    const auto st = j.find("status");
    if (st == j.end() || !st->is_string() ||
        (st->get<std::string>() != "ok" && st->get<std::string>() != "not_reached"))
      return fail(st == j.end() ? p : sub(p, "status"),
                  "\"status\" must be \"ok\" or \"not_reached\"");
    f.status = st->get<std::string>() == "ok" ? NoiseFigureStatus::ok
                                              : NoiseFigureStatus::not_reached;
    auto v = read_number(j, p, "value", f.status == NoiseFigureStatus::ok, true);
    if (!v) return v.error();
    if (f.status == NoiseFigureStatus::ok && !*v)
      return fail(sub(p, "value"), "a figure with status \"ok\" needs a value");
    if (f.status == NoiseFigureStatus::not_reached && *v)
      return fail(sub(p, "value"), "a figure that was not reached has no value (null)");
    f.value = *v;
    for (auto [key, dest] : {std::pair<const char*, double*>{"tau_s", &f.tau_s},
                             {"rel_error", &f.rel_error},
                             {"needed_duration_s", &f.needed_duration_s}}) {
      auto x = read_number(j, p, key, false, false);
      if (!x) return x.error();
      if (*x) *dest = **x;
    }
    if (const auto r = j.find("region_s"); r != j.end()) {
      double v2[2];
      if (auto e = read_numbers(*r, sub(p, "region_s"), 2, v2)) return *e;
      f.region_begin_s = v2[0];
      f.region_end_s = v2[1];
    }
    if (const auto n = j.find("note"); n != j.end()) {
      if (!n->is_string()) return fail(sub(p, "note"), "expected a string, found " + type_of(*n));
      f.note = n->get<std::string>();
    }
    return f;
  }

  Result<NoiseModel> read_noise(const json& j, const std::vector<PathStep>& p) const {
    if (!j.is_object()) return fail(p, "expected an object, found " + type_of(j));
    NoiseModel n;
    if (const auto u = j.find("unit"); u != j.end()) {
      if (!u->is_string()) return fail(sub(p, "unit"), "expected a string, found " + type_of(*u));
      n.unit = u->get<std::string>();
    }
    for (auto [key, dest] : {std::pair<const char*, double*>{"sample_rate_hz", &n.sample_rate_hz},
                             {"duration_s", &n.duration_s}}) {
      auto x = read_number(j, p, key, false, false);
      if (!x) return x.error();
      if (*x) *dest = **x;
    }
    const auto ax = j.find("axes");
    if (ax == j.end()) return fail(p, "missing key \"axes\" (one object per channel)");
    if (!ax->is_array()) return fail(sub(p, "axes"), "expected an array, found " + type_of(*ax));
    for (std::size_t i = 0; i < ax->size(); ++i) {
      std::vector<PathStep> ap = sub(p, "axes");
      ap.push_back({"", static_cast<long>(i)});
      const json& a = (*ax)[i];
      if (!a.is_object()) return fail(ap, "expected an object, found " + type_of(a));
      AxisNoise axis;
      if (const auto c = a.find("channel"); c != a.end()) {
        if (!c->is_string())
          return fail(sub(ap, "channel"), "expected a string, found " + type_of(*c));
        axis.channel = c->get<std::string>();
      }
      for (auto [key, dest] :
           {std::pair<const char*, NoiseFigure*>{"white_noise", &axis.white_noise},
            {"bias_instability", &axis.bias_instability},
            {"rate_random_walk", &axis.rate_random_walk}}) {
        const auto f = a.find(key);
        if (f == a.end()) return fail(ap, std::string("missing key \"") + key + "\"");
        auto fig = read_figure(*f, sub(ap, key));
        if (!fig) return fig.error();
        *dest = std::move(*fig);
      }
      auto bound = read_number(a, ap, "rate_random_walk_bound", false, false);
      if (!bound) return bound.error();
      if (*bound) axis.rate_random_walk_bound = **bound;
      n.axes.push_back(std::move(axis));
    }
    return n;
  }

  Result<CalibrationBlock> read_block(const json& j, const std::string& name) const {
    const std::vector<PathStep> base = {{name}};
    if (!j.is_object()) return fail(base, "expected an object, found " + type_of(j));
    CalibrationBlock b;

    auto path = [&](const char* key) {
      std::vector<PathStep> p = base;
      p.push_back({key});
      return p;
    };
    const auto m = j.find("matrix");
    if (m == j.end()) return fail(base, "missing key \"matrix\" (3x3 array of numbers)");
    if (!m->is_array())
      return fail(path("matrix"), "expected a 3x3 array of numbers, found " + type_of(*m));
    if (m->size() != 3)
      return fail(path("matrix"), "expected 3 rows, found " + std::to_string(m->size()));
    for (int r = 0; r < 3; ++r) {
      std::vector<PathStep> p = path("matrix");
      p.push_back({"", r});
      double row[3];
      if (auto e = read_numbers((*m)[static_cast<std::size_t>(r)], p, 3, row)) return *e;
      for (int c = 0; c < 3; ++c) b.cal.S(r, c) = row[c];
    }
    const auto bias = j.find("bias");
    if (bias == j.end()) return fail(base, "missing key \"bias\" (array of 3 numbers)");
    {
      double v[3];
      if (auto e = read_numbers(*bias, path("bias"), 3, v)) return *e;
      b.cal.b = Vec3(v[0], v[1], v[2]);
    }
    if (const auto g = j.find("gravity"); g != j.end()) {
      if (!g->is_number()) return fail(path("gravity"), "expected a number, found " + type_of(*g));
      b.gravity = g->get<double>();
      if (!(std::isfinite(b.gravity) && b.gravity > 0.0))
        return fail(path("gravity"), "must be finite and positive, found " + g->dump());
    }
    if (const auto me = j.find("method"); me != j.end()) {
      if (!me->is_string()) return fail(path("method"), "expected a string, found " + type_of(*me));
      b.method = me->get<std::string>();
    }
    if (const auto u = j.find("units"); u != j.end()) {
      if (!u->is_object())
        return fail(
            path("units"),
            "expected an object {\"input\": \"...\", \"output\": \"...\"}, found " + type_of(*u));
      for (auto [key, dest] : {std::pair<const char*, std::string*>{"input", &b.input_unit},
                               std::pair<const char*, std::string*>{"output", &b.output_unit}}) {
        const auto v = u->find(key);
        if (v == u->end()) continue;
        std::vector<PathStep> p = path("units");
        p.push_back({key});
        if (!v->is_string()) return fail(p, "expected a string, found " + type_of(*v));
        *dest = v->get<std::string>();
      }
    }
    if (const auto gs = j.find("g_sensitivity"); gs != j.end()) {
      if (name != "gyroscope")
        return fail(path("g_sensitivity"),
                    "only the gyroscope block has a g-sensitivity (its response to acceleration)");
      if (!gs->is_array() || gs->size() != 3)
        return fail(path("g_sensitivity"), "expected a 3x3 array of numbers");
      Mat3 K;
      for (int r = 0; r < 3; ++r) {
        std::vector<PathStep> p = path("g_sensitivity");
        p.push_back({"", r});
        double row[3];
        if (auto e = read_numbers((*gs)[static_cast<std::size_t>(r)], p, 3, row)) return *e;
        for (int c = 0; c < 3; ++c) K(r, c) = row[c];
      }
      b.g_sensitivity = K;
    }
    if (const auto nz = j.find("noise"); nz != j.end()) {
      auto n = read_noise(*nz, path("noise"));
      if (!n) return n.error();
      b.noise = std::move(*n);
    }
    if (is_singular(b.cal.S))
      return fail(path("matrix"),
                  "matrix is singular (determinant " + format_double(b.cal.S.determinant()) + ")");
    return b;
  }

  std::string_view text_;
  const std::string& source_;
  detail::JsonLocator loc_;
};

// ------------------------------------------------------------------ JSON writing

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  std::string s = format_double(x);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string json_string(const std::string& s) {
  return json(s).dump(-1, ' ', false, json::error_handler_t::replace);
}

void append_figure(std::string& out, const char* name, const NoiseFigure& f) {
  out += "\"";
  out += name;
  out += "\": {\"status\": ";
  out += f.status == NoiseFigureStatus::ok ? "\"ok\"" : "\"not_reached\"";
  out += ", \"value\": " + (f.value ? json_number(*f.value) : std::string("null"));
  out += ", \"tau_s\": " + json_number(f.tau_s);
  if (f.status == NoiseFigureStatus::ok) {
    out += ", \"rel_error\": " + json_number(f.rel_error) + ", \"region_s\": [" +
           json_number(f.region_begin_s) + ", " + json_number(f.region_end_s) + "]";
  } else {
    out += ", \"note\": " + json_string(f.note);
    if (f.needed_duration_s > 0.0)
      out += ", \"needed_duration_s\": " + json_number(f.needed_duration_s);
  }
  out += "}";
}

void append_noise(std::string& out, const NoiseModel& n) {
  out += ",\n    \"noise\": {\"unit\": " + json_string(n.unit) +
         ", \"sample_rate_hz\": " + json_number(n.sample_rate_hz) +
         ", \"duration_s\": " + json_number(n.duration_s) + ",\n      \"axes\": [";
  for (std::size_t i = 0; i < n.axes.size(); ++i) {
    const AxisNoise& a = n.axes[i];
    out += i == 0 ? "\n        {" : ",\n        {";
    out += "\"channel\": " + json_string(a.channel) + ",\n         ";
    append_figure(out, "white_noise", a.white_noise);
    out += ",\n         ";
    append_figure(out, "bias_instability", a.bias_instability);
    out += ",\n         ";
    append_figure(out, "rate_random_walk", a.rate_random_walk);
    out += ",\n         \"rate_random_walk_bound\": " + json_number(a.rate_random_walk_bound) + "}";
  }
  out += n.axes.empty() ? "]}" : "\n      ]}";
}

void append_block(std::string& out, const char* name, const CalibrationBlock& b) {
  out += "  \"";
  out += name;
  out += "\": {\n    \"matrix\": [\n";
  for (int r = 0; r < 3; ++r) {
    out += "      [" + json_number(b.cal.S(r, 0)) + ", " + json_number(b.cal.S(r, 1)) + ", " +
           json_number(b.cal.S(r, 2)) + "]";
    out += r < 2 ? ",\n" : "\n";
  }
  out += "    ],\n    \"bias\": [" + json_number(b.cal.b[0]) + ", " + json_number(b.cal.b[1]) +
         ", " + json_number(b.cal.b[2]) + "],\n";
  out += "    \"gravity\": " + json_number(b.gravity) + ",\n";
  out += "    \"method\": " + json_string(b.method);
  if (b.g_sensitivity) {
    const Mat3& K = *b.g_sensitivity;
    out += ",\n    \"g_sensitivity\": [\n";
    for (int r = 0; r < 3; ++r) {
      out += "      [" + json_number(K(r, 0)) + ", " + json_number(K(r, 1)) + ", " +
             json_number(K(r, 2)) + "]";
      out += r < 2 ? ",\n" : "\n";
    }
    out += "    ]";
  }
  if (!b.input_unit.empty() || !b.output_unit.empty()) {
    out += ",\n    \"units\": {";
    if (!b.input_unit.empty()) out += "\"input\": " + json_string(b.input_unit);
    if (!b.output_unit.empty())
      out += std::string(b.input_unit.empty() ? "" : ", ") +
             "\"output\": " + json_string(b.output_unit);
    out += "}";
  }
  if (b.noise) append_noise(out, *b.noise);
  out += "\n  }";
}

std::optional<Error> check_triad(const TriadCalibration& cal, const std::string& what) {
  if (!cal.S.allFinite() || !cal.b.allFinite())
    return make_error(ErrorCode::invalid_argument, what + ": matrix or bias is not finite");
  if (is_singular(cal.S))
    return make_error(ErrorCode::invalid_argument, what + ": matrix is singular");
  return std::nullopt;
}

// ------------------------------------------------------------------ CSV

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

void split_csv_row(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  if (line.find(',') != std::string_view::npos) {
    std::size_t start = 0;
    for (;;) {
      const std::size_t d = line.find(',', start);
      if (d == std::string_view::npos) {
        out.push_back(trim(line.substr(start)));
        return;
      }
      out.push_back(trim(line.substr(start, d - start)));
      start = d + 1;
    }
  }
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size()) break;
    const std::size_t s = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    out.push_back(line.substr(s, i - s));
  }
}

std::string row_label(int row) {
  return row < 3 ? "row " + std::to_string(row + 1) + " of the matrix"
                 : std::string("the bias row");
}

std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::size_t dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string e = path.substr(dot);
  for (char& c : e)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return e;
}

// The two formats of a calibration file.
enum class CalFormat { json, csv };

constexpr const char* kAcceptedExtensions =
    "a calibration file is named .json (the imucal JSON, any block) or .csv (the reference "
    "CSV, an accelerometer block only)";

bool is_device_or_fifo(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;  // follows symbolic links
  return S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode);
}

// The format a calibration is written in at `path`, or why none is.
Result<CalFormat> format_for_writing(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".json") return CalFormat::json;
  if (ext == ".csv") return CalFormat::csv;
  if (!ext.empty())
    return make_error(
        ErrorCode::invalid_argument,
        "cannot write '" + path + "': unknown extension \"" + ext + "\"; " + kAcceptedExtensions);
  // The standard streams by name are JSON whatever stdout is (a terminal, a
  // pipe, or a regular file it was redirected to).
  const bool stream_name = path == "-" || path == "/dev/stdout" || path == "/dev/stderr" ||
                           path.rfind("/dev/fd/", 0) == 0 || path.rfind("/proc/self/fd/", 0) == 0;
  if (stream_name || is_device_or_fifo(path)) return CalFormat::json;
  return make_error(ErrorCode::invalid_argument, "cannot write '" + path + "': no extension; " +
                                                     kAcceptedExtensions +
                                                     " (a device, a FIFO or - get JSON)");
}

// The first non-blank character of a file's text, after a BOM.
char first_char(std::string_view t) {
  t.remove_prefix(detail::utf8_bom_size(t));
  const std::size_t first = t.find_first_not_of(" \t\r\n");
  return first == std::string_view::npos ? '\0' : t[first];
}

}  // namespace

// ------------------------------------------------------------------ public API

std::string to_json(const CalibrationFile& file) {
  std::string out = "{\n  \"format\": \"";
  out += kCalibrationFormatName;
  out += "\",\n  \"version\": " + std::to_string(kCalibrationFormatVersion);
  const std::optional<CalibrationBlock>* blocks[3] = {&file.accelerometer, &file.gyroscope,
                                                      &file.magnetometer};
  for (int k = 0; k < 3; ++k) {
    if (!*blocks[k]) continue;
    out += ",\n";
    append_block(out, kBlockNames[k], **blocks[k]);
  }
  out += "\n}\n";
  return out;
}

Result<CalibrationFile> parse_calibration_json(std::string_view text,
                                               const std::string& source_name) {
  text.remove_prefix(detail::utf8_bom_size(text));
  auto root = detail::parse_json_document(text, source_name);
  if (!root) return root.error();
  CalibrationJsonReader reader(text, source_name);
  return reader.read(*root);
}

Status save_calibration_json(const std::string& path, const CalibrationFile& file) {
  if (lower_extension(path) == ".csv")
    return make_error(ErrorCode::invalid_argument,
                      "cannot write '" + path +
                          "' as JSON: a .csv calibration file is read as "
                          "the reference CSV; name it .json");
  const std::optional<CalibrationBlock>* blocks[3] = {&file.accelerometer, &file.gyroscope,
                                                      &file.magnetometer};
  bool any = false;
  for (int k = 0; k < 3; ++k) {
    if (!*blocks[k]) continue;
    any = true;
    const std::string what = "cannot write '" + path + "': " + kBlockNames[k];
    if (auto e = check_triad((*blocks[k])->cal, what)) return *e;
    const double g = (*blocks[k])->gravity;
    if (!(std::isfinite(g) && g > 0.0))
      return make_error(ErrorCode::invalid_argument,
                        what + ": gravity must be finite and positive, is " + format_double(g));
    if ((*blocks[k])->g_sensitivity && !(*blocks[k])->g_sensitivity->allFinite())
      return make_error(ErrorCode::invalid_argument, what + ": g_sensitivity is not finite");
  }
  if (!any)
    return make_error(ErrorCode::invalid_argument,
                      "cannot write '" + path + "': the calibration has no block");
  if (file.gyroscope && file.gyroscope->g_sensitivity && !file.accelerometer)
    return make_error(
        ErrorCode::invalid_argument,
        "cannot write '" + path +
            "': the gyroscope's g-sensitivity needs the "
            "accelerometer block (it multiplies the calibrated accelerometer reading)");
  return write_file_atomic(path, to_json(file));
}

Result<CalibrationFile> load_calibration_json(const std::string& path) {
  auto text = detail::read_file_text(path, detail::kMaxSmallFileBytes);
  if (!text) return text.error();
  return parse_calibration_json(*text, path);
}

std::string to_csv(const TriadCalibration& cal) {
  std::string out;
  for (int r = 0; r < 3; ++r)
    out += format_double(cal.S(r, 0)) + "," + format_double(cal.S(r, 1)) + "," +
           format_double(cal.S(r, 2)) + "\n";
  out += format_double(cal.b[0]) + "," + format_double(cal.b[1]) + "," + format_double(cal.b[2]) +
         "\n";
  return out;
}

Result<TriadCalibration> parse_calibration_csv(std::string_view text,
                                               const std::string& source_name) {
  text.remove_prefix(detail::utf8_bom_size(text));
  auto at = [&](std::size_t line, std::size_t col) {
    return source_name + ":" + std::to_string(line) + ":" + std::to_string(col) + ": ";
  };
  TriadCalibration cal;
  int rows = 0;
  std::size_t first_row_line = 0;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  std::vector<std::string_view> fields;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
    const std::string_view line = text.substr(pos, end - pos);
    pos = nl == std::string_view::npos ? text.size() : nl + 1;
    ++line_no;
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    if (rows == 4)
      return make_error(ErrorCode::parse,
                        at(line_no, 1) +
                            "unexpected row 5: expected 4 rows (three rows of the "
                            "matrix S, then the bias b)");
    split_csv_row(t, fields);
    if (fields.size() != 3)
      return make_error(ErrorCode::parse, at(line_no, (fields.size() < 3 ? fields.size() : 3) + 1) +
                                              "expected 3 fields in " + row_label(rows) +
                                              ", found " + std::to_string(fields.size()));
    for (int c = 0; c < 3; ++c) {
      const std::string_view f = fields[static_cast<std::size_t>(c)];
      double x = 0.0;
      const NumberParse r = parse_double(f, x);
      std::string reason;
      if (r == NumberParse::not_number)
        reason = f.empty() ? std::string("empty field")
                           : "non-numeric value \"" + std::string(f) + "\"";
      else if (r != NumberParse::ok)
        reason = "value \"" + std::string(f) + "\" is out of the range of a double";
      else if (std::isnan(x))
        reason = "value \"" + std::string(f) + "\" is NaN";
      else if (std::isinf(x))
        reason = "value \"" + std::string(f) + "\" is infinite";
      if (!reason.empty())
        return make_error(ErrorCode::parse, at(line_no, static_cast<std::size_t>(c) + 1) + reason +
                                                " in " + row_label(rows) + ", field " +
                                                std::to_string(c + 1));
      if (rows < 3)
        cal.S(rows, c) = x;
      else
        cal.b[c] = x;
    }
    if (rows == 0) first_row_line = line_no;
    ++rows;
  }
  if (rows < 4) {
    const detail::TextPosition eof = position_of_offset(text, text.size());
    return make_error(ErrorCode::parse,
                      at(eof.line, eof.column) +
                          (rows == 0 ? std::string("empty file: ") : std::string()) +
                          "expected 4 rows (three rows of the matrix S, then the bias b), found " +
                          std::to_string(rows));
  }
  if (is_singular(cal.S))
    return make_error(ErrorCode::parse, at(first_row_line, 1) +
                                            "the matrix is singular (determinant " +
                                            format_double(cal.S.determinant()) + ")");
  return cal;
}

Status save_calibration_csv(const std::string& path, const TriadCalibration& cal) {
  if (lower_extension(path) == ".json")
    return make_error(ErrorCode::invalid_argument,
                      "cannot write '" + path +
                          "' as the reference CSV: a .json calibration file "
                          "is read as JSON; name it .csv");
  if (auto e = check_triad(cal, "cannot write '" + path + "'")) return *e;
  return write_file_atomic(path, to_csv(cal));
}

Result<TriadCalibration> load_calibration_csv(const std::string& path) {
  auto text = detail::read_file_text(path, detail::kMaxSmallFileBytes);
  if (!text) return text.error();
  return parse_calibration_csv(*text, path);
}

Result<CalibrationFile> load_calibration(const std::string& path) {
  auto text = detail::read_file_text(path, detail::kMaxSmallFileBytes);
  if (!text) return text.error();
  const std::string ext = lower_extension(path);
  const bool looks_json = first_char(*text) == '{';
  const bool is_json = ext == ".json" || (ext != ".csv" && looks_json);
  if (is_json) return parse_calibration_json(*text, path);
  auto cal = parse_calibration_csv(*text, path);
  if (!cal) {
    if (!looks_json) return cal.error();
    Error e = cal.error();
    e.message +=
        " (the file holds JSON text, but a .csv file is read as the reference CSV: "
        "name it .json)";
    return e;
  }
  CalibrationFile file;
  file.accelerometer = CalibrationBlock{*cal, 1.0, ""};
  return file;
}

Status save_calibration(const std::string& path, const CalibrationFile& file) {
  auto format = format_for_writing(path);
  if (!format) return format.error();
  if (*format == CalFormat::json) return save_calibration_json(path, file);
  std::string others;
  if (file.gyroscope) others = "gyroscope";
  if (file.magnetometer) others += std::string(others.empty() ? "" : " and ") + "magnetometer";
  if (!others.empty())
    return make_error(ErrorCode::invalid_argument,
                      "cannot write '" + path +
                          "': the reference CSV format holds an accelerometer calibration only; "
                          "save the " +
                          others + " block" + (file.gyroscope && file.magnetometer ? "s" : "") +
                          " as .json");
  if (!file.accelerometer)
    return make_error(ErrorCode::invalid_argument,
                      "cannot write '" + path + "': the calibration has no block");
  const CalibrationBlock& acc = *file.accelerometer;
  if (acc.gravity != 1.0)
    return make_error(ErrorCode::invalid_argument,
                      "cannot write '" + path +
                          "': the reference CSV format holds no gravity, "
                          "and this accelerometer calibration is to gravity " +
                          format_double(acc.gravity) +
                          " (it would read back as 1); save it as .json");
  return save_calibration_csv(path, acc.cal);
}

}  // namespace imucal
