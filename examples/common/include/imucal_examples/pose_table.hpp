/// @file pose_table.hpp
/// @brief The reference tool's per-pose parameter table, before and after a
///        calibration: per pose and axis the mean, min, max, u_A, 2 u_A and
///        3 u_A of the raw and of the calibrated samples, the "angle between
///        axes" of the pose and |mean| against gravity; and the angles
///        between the sensor's axes that the calibration implies. Computed
///        from the samples of each pose with imucal's RunningStats, printed
///        as text by `imucal-ble calibrate` (and available to a report).
#pragma once

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/result.hpp"
#include "imucal/statistics.hpp"
#include "imucal/types.hpp"

namespace imucal::examples {

/// One pose of the table.
struct PoseTableEntry {
  std::string label;           ///< e.g. "+X up", "pose 4"
  int up_axis = 2;             ///< sensor axis that points up (0, 1, 2): the angles' reference
  BlockStats raw;              ///< statistics of the raw samples (input units)
  BlockStats calibrated;       ///< statistics of the calibrated samples S (raw - b)
  Vec3 raw_angles_deg;         ///< the reference tool's angles of the raw mean (see below)
  Vec3 calibrated_angles_deg;  ///< the same of the calibrated mean
  /// |raw mean - b| - raw gravity (input units) and |calibrated mean| - gravity.
  double raw_magnitude_error = 0.0;
  double calibrated_magnitude_error = 0.0;
  double t_begin_s = 0.0;  ///< time of the first sample, s
  double t_end_s = 0.0;    ///< time of the last sample, s
};

/// The whole table: the poses, the calibration and its implied axis angles.
struct PoseTable {
  std::string method;            ///< the method, e.g. "six-position"
  TriadCalibration calibration;  ///< calibrated = S (raw - b)
  double gravity = 1.0;          ///< magnitude of calibrated output at rest
  double raw_gravity = 1.0;      ///< gravity in raw units (16384 for counts at +-2 g)
  std::string raw_unit = "g";    ///< unit of the raw samples, for the headings
  std::string calibrated_unit = "g";
  std::vector<PoseTableEntry> poses;
  /// Angles between the sensor's sensitive axes x-y, x-z, y-z, degrees, as the
  /// calibration implies them (rows of S^-1: raw axis i reads row i . a + b_i);
  /// after calibration they are 90 by construction.
  Vec3 sensor_axis_angles_deg = Vec3::Constant(90.0);
};

/// The reference tool's per-axis angles of a still mean: for the up axis its
/// angle to the vertical, for the two others the angle between that axis and
/// the horizontal plane's reading (imucal::legacy_axis_angle()); NaN where the
/// mean is degenerate.
/// @param mean the still mean (any units)
/// @param up_axis the sensor axis that points up (0, 1, 2)
/// @return degrees per axis
Vec3 pose_axis_angles_deg(const Vec3& mean, int up_axis);

/// Angles between the sensor's axes that a calibration implies (see
/// PoseTable::sensor_axis_angles_deg).
/// @param cal the calibration
/// @return x-y, x-z, y-z in degrees (NaN for a singular S)
Vec3 sensor_axis_angles_deg(const TriadCalibration& cal);

/// One pose's entry from its raw samples: statistics of the raw samples and of
/// S (raw - b), computed in one pass each (O(1) extra memory).
/// @param label the pose's name
/// @param up_axis the sensor axis up in the pose (0, 1, 2); -1: the axis of the
///        largest |calibrated mean| component
/// @param t_s the samples' times (same length as raw; may be empty)
/// @param raw the raw samples of the pose
/// @param cal the calibration
/// @param gravity magnitude of calibrated output at rest
/// @param raw_gravity gravity in raw units
/// @return the entry, or ErrorCode::invalid_argument for fewer than 2 samples
///         or a non-finite sample (naming the pose and the sample's index)
Result<PoseTableEntry> make_pose_table_entry(const std::string& label, int up_axis,
                                             const std::vector<double>& t_s,
                                             const std::vector<Vec3>& raw,
                                             const TriadCalibration& cal, double gravity,
                                             double raw_gravity);

/// Prints the table: "BEFORE calibration (raw)" then "AFTER calibration", per
/// pose the rows mean, min, max, u_A, 2 u_A, 3 u_A, angle between axes and
/// the magnitude error; then the angles between the sensor axes and the
/// calibration.
/// @param os the stream
/// @param t the table
void print_pose_table(std::ostream& os, const PoseTable& t);

/// The heading line of a small x, y, z table: the title, then the columns x, y, z.
/// @param os the stream
/// @param title the table's title
void print_xyz_header(std::ostream& os, const std::string& title);

/// One row of such a table: the label, then x, y, z with `precision` decimals
/// ("-" for a value that is not finite).
/// @param os the stream
/// @param label the row's label
/// @param v the values
/// @param precision decimals
void print_xyz_row(std::ostream& os, const std::string& label, const Vec3& v, int precision);

}  // namespace imucal::examples
