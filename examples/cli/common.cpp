// Helpers shared by the commands of the imucal tool (see common.hpp).
#include "common.hpp"
#include "options.hpp"
#include "report.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace imucal::cli {

void add_input_options(CLI::App* cmd, InputOptions& o, bool several) {
  const std::string name = cmd->get_name();
  cmd->add_option_function<std::vector<std::string>>(
         "--input,-i",
         [&o, several, name](const std::vector<std::string>& v) {
           if (v.size() > 1 && !several)
             throw CLI::ValidationError(
                 "--input", std::to_string(v.size()) + " files given; imucal " + name +
                                " reads one recording (several --input: imucal calibrate "
                                "--method multi-position or ellipsoid, or --output-dir)");
           o.inputs = v;
           o.input = v.empty() ? std::string() : v.front();
         },
         std::string("Recording (CSV with a header, or headerless with --columns); - reads "
                     "standard input") +
             (several ? "; may be given several times" : ""))
      ->required()
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->type_name("FILE");
  cmd->add_option("--columns", o.columns,
                  "Column names of a headerless file, e.g. t,ax,ay,az (- skips a column)")
      ->default_str("none: the header names the columns");
  cmd->add_option("--skip-lines", o.skip_lines, "Lines to skip before the header or data");
  cmd->add_option("--rate", o.rate_hz, "Sample rate (Hz) of a file without a time column")
      ->check(positive())
      ->default_str("none: from the time column");
  cmd->add_option("--time-scale", o.time_scale,
                  "Unit of the time column: s, ms, us, ns, or auto (the column name's unit: t_ms, "
                  "time_us, timestamp_ns, millis, micros; ns for epoch stamps ~1e18; else s)")
      ->check(CLI::IsMember({"auto", "s", "ms", "us", "ns"}));
}

CsvReadOptions read_options(const InputOptions& o, const InputNeeds& needs) {
  CsvReadOptions ro;
  if (!o.columns.empty()) ro.columns = split(o.columns, ',');
  ro.skip_lines = o.skip_lines;
  if (o.rate_hz > 0) ro.sample_rate_hz = o.rate_hz;
  ro.time_unit = o.time_scale == "s"    ? CsvTimeUnit::s
                 : o.time_scale == "ms" ? CsvTimeUnit::ms
                 : o.time_scale == "us" ? CsvTimeUnit::us
                 : o.time_scale == "ns" ? CsvTimeUnit::ns
                                        : CsvTimeUnit::automatic;
  ro.allow_no_time = !needs.time;
  ro.label_column = o.label_column;
  return ro;
}

std::string time_unit_note(const CsvReadInfo& info) {
  if (info.time_from_index || info.time_from_sample_rate || info.time_unit_source.empty())
    return std::string();
  const double f = info.time_scale;
  const std::string unit = f == 1.0    ? "seconds"
                           : f == 1e-3 ? "milliseconds"
                           : f == 1e-6 ? "microseconds"
                           : f == 1e-9 ? "nanoseconds"
                                       : "units of " + std::to_string(f) + " s";
  std::string column;
  for (const CsvColumn& c : info.columns)
    if (c.canonical == "t") column = c.name;
  return "the time column '" + column + "' is read as " + unit + " (from " + info.time_unit_source +
         (info.time_unit_source == "the options" ? ", --time-scale" : "") + ")";
}

void print_read_warnings(const CsvReadInfo& info, const std::string& source) {
  for (const std::string& w : info.warnings) std::cerr << "imucal: warning: " << w << "\n";
  const std::string t = time_unit_note(info);
  const std::string where = source.empty() ? std::string() : source + ": ";
  if (!t.empty()) std::cerr << "imucal: note: " << where << t << "\n";
  std::string units;
  for (auto [u, what] :
       {std::pair<const std::string*, const char*>{&info.accel_unit, "accelerometer"},
        {&info.gyro_unit, "gyroscope"},
        {&info.mag_unit, "magnetometer"}})
    if (!u->empty()) units += (units.empty() ? "" : ", ") + std::string(what) + " in " + *u;
  if (!units.empty())
    std::cerr << "imucal: note: " << where << "the column names say " << units << "\n";
}

void print_read_warnings(const CsvReadInfo& info) { print_read_warnings(info, std::string()); }

Status check_input_channels(const InputOptions& o, const InputNeeds& needs, bool has_accel,
                            bool has_mag) {
  const auto lacks = [&](const char* what, const char* cols) {
    return make_error(ErrorCode::invalid_argument, "--input " + o.input + " has no " + what +
                                                       " columns (" + cols +
                                                       "); this command needs them");
  };
  if (needs.accel && !has_accel) return lacks("accelerometer", "ax, ay, az");
  if (needs.mag && !has_mag) return lacks("magnetometer", "mx, my, mz");
  return {};
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(s);
  while (std::getline(is, cur, sep)) out.push_back(cur);
  return out;
}

Result<double> parse_number(const std::string& s, const std::string& what) {
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    return make_error(ErrorCode::invalid_argument, what + ": '" + s + "' is not a finite number");
  }
}

Result<Vec3> parse_vec3(const std::string& s, const std::string& what) {
  const auto parts = split(s, ',');
  if (parts.size() != 3)
    return make_error(ErrorCode::invalid_argument,
                      what + ": expected three comma-separated numbers x,y,z, got '" + s + "'");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    auto n = parse_number(parts[static_cast<std::size_t>(i)], what);
    if (!n) return n.error();
    v(i) = *n;
  }
  return v;
}

Result<std::vector<SampleRange>> parse_segments(const std::string& s) {
  std::vector<SampleRange> out;
  for (const auto& part : split(s, ',')) {
    const auto ab = split(part, ':');
    if (ab.size() != 2)
      return make_error(
          ErrorCode::invalid_argument,
          "--segments: expected begin:end sample ranges separated by commas, got '" + part + "'");
    try {
      std::size_t u1 = 0, u2 = 0;
      const unsigned long long b = std::stoull(ab[0], &u1), e = std::stoull(ab[1], &u2);
      if (u1 != ab[0].size() || u2 != ab[1].size() || b >= e) throw std::invalid_argument(part);
      out.emplace_back(static_cast<std::size_t>(b), static_cast<std::size_t>(e));
    } catch (const std::exception&) {
      return make_error(ErrorCode::invalid_argument,
                        "--segments: '" + part + "' is not a range begin:end with begin < end");
    }
  }
  return out;
}

Result<Recording> load_input(const InputOptions& o, const InputNeeds& needs,
                             CsvReadInfo* info_out) {
  CsvReadInfo info;
  auto rec = read_recording_csv(o.input, read_options(o, needs), &info);
  if (!rec) return rec.error();
  print_read_warnings(info, o.input);
  if (info_out != nullptr) *info_out = info;
  if (auto st = check_input_channels(o, needs, rec->has_accel(), rec->has_mag()); !st)
    return st.error();
  return rec;
}

namespace {
std::string& json_error_command() {
  static std::string command;  // empty: the command has no --json or it was not given
  return command;
}
bool& json_errors_to_stderr() {
  static bool to_stderr = false;
  return to_stderr;
}
}  // namespace

void set_json_errors(const std::string& command, bool to_stderr) {
  json_error_command() = command;
  json_errors_to_stderr() = to_stderr;
}

void print_json_error(const std::string& command, const std::string& code,
                      const std::string& message) {
  (json_errors_to_stderr() ? std::cerr : std::cout)
      << json_error(command, code, message)
             .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
      << std::endl;
}

int fail(const Error& e) {
  std::cerr << "imucal: error: " << e.message << "\n";
  if (!json_error_command().empty())
    print_json_error(json_error_command(), error_code_name(e.code), e.message);
  return kExitError;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

int fail_usage(const std::string& message) {
  std::cerr << "imucal: error: " << message << "\n";
  if (!json_error_command().empty()) print_json_error(json_error_command(), "usage", message);
  return kExitUsage;
}

StdoutToStderr::StdoutToStderr(bool active) {
  if (!active) return;
  std::cout.flush();
  std::fflush(stdout);
  saved_ = ::dup(STDOUT_FILENO);
  if (saved_ >= 0) ::dup2(STDERR_FILENO, STDOUT_FILENO);
}

StdoutToStderr::~StdoutToStderr() { restore(); }

void StdoutToStderr::restore() {
  if (saved_ < 0) return;
  std::cout.flush();
  std::fflush(stdout);
  ::dup2(saved_, STDOUT_FILENO);
  ::close(saved_);
  saved_ = -1;
}

void report_removed_stale(const std::vector<std::string>& removed) {
  for (const std::string& f : removed)
    std::cerr << "imucal: removed stale temporary file '" << f
              << "' left by an interrupted earlier run\n";
}

Result<std::string> save_calibration_block(const CalibrationOutput& out, const std::string& block,
                                           const CalibrationBlock& value) {
  return save_calibration_blocks(out, {{block, value}});
}

Result<std::string> save_calibration_blocks(
    const CalibrationOutput& out,
    const std::vector<std::pair<std::string, CalibrationBlock>>& blocks) {
  std::vector<std::string> removed;
  auto r = examples::write_calibration_blocks(out, blocks, &removed);
  report_removed_stale(removed);
  return r;
}

}  // namespace imucal::cli
