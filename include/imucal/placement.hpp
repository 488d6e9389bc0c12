/// @file placement.hpp
/// @brief The placement model of a wearable sensor system (which sensor is
///        where, and which way up each must read in the reference posture),
///        its JSON file, and the check of a set of still readings against it.
///
/// JSON schema, version 1:
/// @code{.json}
/// {
///   "format": "imucal-placement",
///   "version": 1,
///   "name": "lower body",
///   "posture": "standing upright",
///   "default_tolerance_deg": 10,
///   "sensors": {
///     "thigh_l": { "up": [1, 0, 0], "tolerance_deg": 10, "description": "lateral thigh" },
///     "shank_l": { "up": [1, 0, 0] }
///   },
///   "joints": {
///     "knee_l": { "sensors": ["thigh_l", "shank_l"], "inclination_deg": 0, "tolerance_deg": 5 }
///   }
/// }
/// @endcode
/// - "format" and "version" are required ("version" newer than 1 is
///   ErrorCode::unsupported). "name", "posture" and the "description"s are
///   optional strings. Unknown keys are ignored.
/// - "sensors" (required, at least one): by name, each sensor's required
///   gravity-up direction "up" in its own frame in the reference posture
///   (three finite numbers, not all zero; normalised on reading; or a
///   canonical pose as text, "+x", "-Y", "z up", read by parse_pose()) and its
///   "tolerance_deg" in [0, 180].
/// - "joints" (optional): by name, a pair of distinct known "sensors", the
///   expected relative inclination "inclination_deg" in [0, 180] (the angle
///   between the two sensors' gravity directions, tilt.hpp
///   inclination_between(); default: the angle between their required "up"
///   directions) and "tolerance_deg". An expectation that cannot be met by
///   two sensors within their own tolerances (it differs from the angle
///   between their required "up" directions by more than the sum of the
///   three tolerances) is rejected.
/// - "tolerance_deg" may be left out of a sensor or joint when
///   "default_tolerance_deg" is given.
/// - Names are non-empty and made of letters, digits, '_' and '-'; a name
///   given twice in "sensors" (or in "joints") is an error.
///
/// Every rejection of a file's content is an ErrorCode::parse error whose
/// message starts with `file:line:column:` followed by the JSON path of the
/// offending value (e.g. `sensors.thigh_l.up[2]`) where there is one.
#pragma once

#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "imucal/pose_monitor.hpp"
#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// The value of the "format" key of a placement model file.
inline constexpr const char* kPlacementFormatName = "imucal-placement";
/// The newest placement model version this library reads.
inline constexpr int kPlacementFormatVersion = 1;

/// One sensor of a placement model.
struct PlacementSensor {
  std::string name;  ///< unique name, e.g. "thigh_l"
  Vec3 required_up =
      Vec3::UnitZ();           ///< unit gravity-up direction in the sensor frame, reference posture
  double tolerance_rad = 0.0;  ///< largest accepted angle to `required_up`, radians
  std::string description;     ///< where and how it is worn (free text, may be empty)
};

/// A pair of sensors whose relative inclination is checked.
struct PlacementJoint {
  std::string name;              ///< unique name, e.g. "knee_l"
  std::string sensor_a;          ///< first sensor (a PlacementSensor name)
  std::string sensor_b;          ///< second sensor, different from sensor_a
  double inclination_rad = 0.0;  ///< expected angle between the two gravity directions, [0, pi]
  double tolerance_rad = 0.0;    ///< largest accepted |measured - expected|, radians
  std::string description;       ///< free text, may be empty
};

/// A placement model: the sensors of a system and the joints between them.
struct PlacementModel {
  std::string name;                      ///< free text, may be empty
  std::string posture;                   ///< the reference posture, free text
  std::vector<PlacementSensor> sensors;  ///< in file order
  std::vector<PlacementJoint> joints;    ///< in file order

  /// The sensor of that name, or null.
  /// @param sensor_name the name
  /// @return a pointer into `sensors`, valid while the model is unchanged
  const PlacementSensor* find_sensor(std::string_view sensor_name) const;
  /// The joint of that name, or null.
  /// @param joint_name the name
  /// @return a pointer into `joints`, valid while the model is unchanged
  const PlacementJoint* find_joint(std::string_view joint_name) const;
  /// Checks a model built in code by the rules of the file format (names,
  /// non-zero finite directions, tolerances and inclinations in range, known
  /// and distinct joint sensors, a satisfiable inclination). `required_up`
  /// need not be unit here; PlacementCheck::create() normalises it.
  /// @return success or an ErrorCode::invalid_argument error naming the
  ///         sensor or joint
  Status validate() const;
};

/// Parses a placement model (see the schema above).
/// @param text the JSON text
/// @param source_name the name used in error messages (usually the path)
/// @return the model (directions normalised, angles in radians), an
///         ErrorCode::parse error "source:line:column: json.path: reason",
///         or ErrorCode::unsupported for a newer version
Result<PlacementModel> parse_placement_model(std::string_view text, const std::string& source_name);

/// Reads and parses a placement model file.
/// @param path the file
/// @return the model, an ErrorCode::io error when the file cannot be read, or
///         an error as parse_placement_model()
Result<PlacementModel> load_placement_model(const std::string& path);

// ------------------------------------------------------------------ check

/// The current reading of one sensor, as the placement check needs it.
struct SensorReading {
  /// Still (window mean) accelerometer reading, sensor frame, any units
  /// (only its direction is used).
  Vec3 accel_mean = Vec3::Zero();
  /// Whether the sensor is still; a moving sensor fails the check.
  bool still = false;

  /// The reading of a PoseMonitor's feedback: its window mean, and still
  /// when it is still and its window holds no spike or saturated sample.
  /// @param fb the feedback
  /// @return the reading
  static SensorReading from(const PoseFeedback& fb);
};

/// How one sensor of the model fared.
enum class SensorPlacementStatus : int {
  ok = 0,                ///< still and within tolerance
  out_of_tolerance = 1,  ///< still but farther from the required up than the tolerance
  moving = 2,            ///< not still (values computed from its reading for guidance)
  missing = 3,           ///< no reading for this sensor
  invalid_reading = 4,   ///< the reading is zero or not finite
};
/// "ok", "out of tolerance", "moving", "missing", "invalid reading".
/// @param s the status
/// @return a static string
const char* to_string(SensorPlacementStatus s) noexcept;

/// How one joint of the model fared.
enum class JointPlacementStatus : int {
  ok = 0,                ///< both sensors still, inclination within tolerance
  out_of_tolerance = 1,  ///< both sensors still, inclination off by more than the tolerance
  not_checked = 2,       ///< a sensor is missing, moving or has an invalid reading
};
/// "ok", "out of tolerance", "not checked".
/// @param s the status
/// @return a static string
const char* to_string(JointPlacementStatus s) noexcept;

/// The result for one sensor.
struct SensorPlacement {
  std::string name;                                               ///< the sensor
  SensorPlacementStatus status = SensorPlacementStatus::missing;  ///< the verdict
  bool pass = false;                                              ///< status == ok
  /// Measured unit up direction; NaN when missing or invalid.
  Vec3 measured_up = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  Vec3 required_up = Vec3::UnitZ();  ///< from the model (unit)
  /// Angle between measured and required up, radians; NaN when missing or invalid.
  double error_rad = std::numeric_limits<double>::quiet_NaN();
  double tolerance_rad = 0.0;  ///< from the model
  /// The rotation bringing the measured up onto the required one
  /// (pose_correction(); angle NaN when missing or invalid).
  PoseCorrection correction;
  /// The canonical pose nearest to the measured up (pos_z when missing).
  CanonicalPose nearest_pose = CanonicalPose::pos_z;
  /// One line for display, e.g. "thigh_l: out of tolerance, 12.30 deg from the
  /// required up (tolerance 10.00 deg); correction: tilt about -y (turn the
  /// sensor about its +y axis (right-hand rule)); it reads +X up nearest".
  std::string message;
};

/// The result for one joint.
struct JointPlacement {
  std::string name;                                                 ///< the joint
  std::string sensor_a;                                             ///< its first sensor
  std::string sensor_b;                                             ///< its second sensor
  JointPlacementStatus status = JointPlacementStatus::not_checked;  ///< the verdict
  bool pass = false;                                                ///< status == ok
  /// Measured relative inclination (inclination_between()), radians; computed
  /// whenever both readings are valid (also when one is moving); else NaN.
  double inclination_rad = std::numeric_limits<double>::quiet_NaN();
  double expected_rad = 0.0;  ///< from the model
  /// Measured minus expected inclination, radians (signed); NaN when not measured.
  double error_rad = std::numeric_limits<double>::quiet_NaN();
  double tolerance_rad = 0.0;  ///< from the model
  /// One line for display, e.g. "knee_l (thigh_l-shank_l): ok, 2.10 deg
  /// (expected 0.00 +/- 5.00 deg)" or "knee_l (...): not checked: shank_l is moving".
  std::string message;
};

/// The result of a placement check.
struct PlacementReport {
  /// Every sensor is ok, every joint is ok, and (unless allowed) no reading
  /// names an unknown sensor.
  bool pass = false;
  std::vector<SensorPlacement> sensors;      ///< one per model sensor, in model order
  std::vector<JointPlacement> joints;        ///< one per model joint, in model order
  std::vector<std::string> unknown_sensors;  ///< readings whose name is not in the model (sorted)
  std::vector<std::string> missing_sensors;  ///< model sensors without a reading (model order)
  std::vector<std::string> moving_sensors;   ///< model sensors that are not still (model order)
  std::vector<std::string> invalid_sensors;  ///< model sensors with a zero or non-finite reading

  /// The result of the sensor of that name, or null.
  /// @param name the sensor
  /// @return a pointer into `sensors`
  const SensorPlacement* sensor(std::string_view name) const;
  /// The result of the joint of that name, or null.
  /// @param name the joint
  /// @return a pointer into `joints`
  const JointPlacement* joint(std::string_view name) const;
  /// A multi-line summary: "PASS"/"FAIL", then one line per sensor and
  /// joint, then the unknown/missing/moving lists.
  /// @return the text, ending with a newline
  std::string summary() const;
};

/// Options of a PlacementCheck.
struct PlacementCheckOptions {
  /// When false (the default), a reading for a sensor the model does not
  /// know fails the check (it is usually a misnamed sensor); it is reported
  /// in `unknown_sensors` either way.
  bool allow_unknown_sensors = false;
};

/// Checks the still readings of all sensors against a placement model: per
/// sensor the angle to its required up and the correction (the same
/// pose_correction() as the PoseMonitor), per joint the relative inclination
/// and its error, and the overall verdict. Nothing is silently skipped:
/// unknown, missing, moving and invalid sensors are listed and fail.
class PlacementCheck {
 public:
  /// Validates the model (PlacementModel::validate()) and keeps it, with the
  /// required directions normalised.
  /// @param model the placement model
  /// @param options the options
  /// @return the check, or the model's validation error
  static Result<PlacementCheck> create(PlacementModel model, PlacementCheckOptions options = {});

  /// Checks readings given by sensor name.
  /// @param readings the current reading of each sensor
  /// @return the report
  PlacementReport check(const std::map<std::string, SensorReading>& readings) const;
  /// Checks the feedback of one PoseMonitor per sensor (SensorReading::from()).
  /// @param feedback the current feedback of each sensor's monitor
  /// @return the report
  PlacementReport check(const std::map<std::string, PoseFeedback>& feedback) const;

  /// The model (directions normalised).
  const PlacementModel& model() const noexcept { return model_; }
  /// The options.
  const PlacementCheckOptions& options() const noexcept { return options_; }

 private:
  PlacementCheck(PlacementModel model, PlacementCheckOptions options)
      : model_(std::move(model)), options_(options) {}
  PlacementModel model_;
  PlacementCheckOptions options_;
};

}  // namespace imucal
