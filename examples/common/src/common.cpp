// What the example tools share (see common.hpp).
#include "imucal_examples/common.hpp"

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

}  // namespace imucal::examples
