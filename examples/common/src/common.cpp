// What the example tools share (see common.hpp).
#include "imucal_examples/common.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>

#include "imucal/pose.hpp"

namespace imucal::examples {

std::string tilt_gauge(double angle_deg, double tolerance_deg) {
  constexpr int kWidth = 40;
  const double full = std::max(2.0 * tolerance_deg, 1.0);
  const int mark = static_cast<int>(std::lround(kWidth * tolerance_deg / full));
  const int fill = std::isfinite(angle_deg)
                       ? static_cast<int>(std::lround(kWidth * std::min(angle_deg, full) / full))
                       : 0;
  std::string s = "[";
  for (int i = 0; i < kWidth; ++i) s += i == mark ? '|' : (i < fill ? '#' : '-');
  return s + (std::isfinite(angle_deg) && angle_deg > full ? ">" : "]");
}

Result<Vec3> parse_axis(const std::string& text, const std::string& option,
                        const std::string& expected) {
  auto pose = parse_pose(text);
  if (!pose)
    return make_error(ErrorCode::invalid_argument, option + ": '" + text + "' is not " + expected);
  return canonical_up(*pose);
}

Result<CalibrationFile> load_calibration_checked(const std::string& path, NeededBlocks needed) {
  auto file = load_calibration(path);
  if (!file) return file.error();
  if (needed == NeededBlocks::accelerometer && !file->accelerometer)
    return make_error(ErrorCode::invalid_argument,
                      "'" + path + "' has no accelerometer calibration");
  if (needed == NeededBlocks::accelerometer_or_gyroscope && !file->accelerometer &&
      !file->gyroscope)
    return make_error(ErrorCode::invalid_argument,
                      "'" + path + "' has no accelerometer or gyroscope calibration");
  return file;
}

Result<CalibrationBlock> load_accelerometer_calibration(const std::string& path) {
  auto file = load_calibration_checked(path, NeededBlocks::accelerometer);
  if (!file) return file.error();
  return *file->accelerometer;
}

namespace {

std::optional<CalibrationBlock>& block_slot(CalibrationFile& f, const std::string& block) {
  return block == "magnetometer" ? f.magnetometer
         : block == "gyroscope"  ? f.gyroscope
                                 : f.accelerometer;
}

}  // namespace

Result<std::string> write_calibration_blocks(
    const CalibrationOutput& out,
    const std::vector<std::pair<std::string, CalibrationBlock>>& blocks,
    std::vector<std::string>* removed_stale, CalibrationFile* written_file) {
  const std::string& path = out.path;
  if (auto st = check_output_is_not_input(path, "--output", out.inputs); !st) return st.error();
  std::vector<std::string> removed = remove_stale_temporaries(path);
  if (removed_stale) *removed_stale = std::move(removed);
  CalibrationFile file;
  std::vector<std::string> kept;
  struct stat st {};
  const bool existing_file = path != "-" && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
  auto written = [&](const std::string& name) {
    for (const auto& b : blocks)
      if (b.first == name) return true;
    return false;
  };
  if (existing_file && !out.replace) {
    auto old = load_calibration(path);
    if (!old)
      return make_error(ErrorCode::invalid_argument,
                        "--output '" + path + "' exists and is not a calibration file (" +
                            old.error().message +
                            "); refusing to overwrite it: choose another name or pass --replace");
    file = *old;
    for (const char* name : {"accelerometer", "gyroscope", "magnetometer"})
      if (!written(name) && block_slot(file, name).has_value()) kept.emplace_back(name);
  }
  std::string names;
  for (const auto& b : blocks) {
    block_slot(file, b.first) = b.second;
    names += (names.empty() ? "" : ", ") + b.first;
  }
  if (auto st2 = save_calibration(path, file); !st2) return st2.error();
  if (written_file) *written_file = file;
  std::string msg;
  if (existing_file && !out.replace) {
    msg = "updated " + names + (blocks.size() > 1 ? " blocks of " : " block of ") + path;
    if (!kept.empty()) {
      msg += "; kept";
      for (std::size_t i = 0; i < kept.size(); ++i) msg += (i == 0 ? " " : ", ") + kept[i];
    }
  } else {
    msg = "saved " + names + " calibration to " + (path == "-" ? "standard output" : path);
  }
  return msg;
}

const char* exit_codes_help() {
  return "Exit codes:\n"
         "  0  success\n"
         "  1  error (the message on standard error, or the error object with --json)\n"
         "  2  usage: unknown option, missing or bad value\n"
         "  3  a check ran and failed (check-pose, monitor, placement check)";
}

const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::ok: return "ok";
    case ErrorCode::invalid_argument: return "invalid_argument";
    case ErrorCode::io: return "io";
    case ErrorCode::parse: return "parse";
    case ErrorCode::degenerate: return "degenerate";
    case ErrorCode::not_converged: return "not_converged";
    case ErrorCode::out_of_range: return "out_of_range";
    case ErrorCode::unsupported: return "unsupported";
  }
  return "internal";
}

}  // namespace imucal::examples
