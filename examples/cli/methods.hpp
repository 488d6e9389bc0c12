// `imucal calibrate` for the methods that need no table: six-position,
// multi-position and ellipsoid. Each prints (or emits as JSON) what it found,
// the parameters with their uncertainties and the residuals before and after.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "imucal/imucal.hpp"

namespace imucal::cli {

/// Settings of `imucal calibrate` shared by every method.
struct MethodArgs {
  double gravity = 1.0;        ///< magnitude of calibrated output at rest
  double input_gravity = 0.0;  ///< gravity in raw units (0 = same as gravity)
  StillOptions still;          ///< still detection
  std::string channel = "accel";  ///< ellipsoid: accel or mag
  std::string target;          ///< ellipsoid: magnitude, or "mean" (Magneto's Hm)
  double reject_sigma = 0.0;   ///< ellipsoid: outlier rejection k (0 = off)
  bool json = false;
};

/// The calibration a method produced, for saving.
struct MethodOutcome {
  TriadCalibration calibration;
  double magnitude = 1.0;        ///< the gravity / field magnitude it is scaled to
  std::string block = "accelerometer";  ///< accelerometer or magnetometer
  nlohmann::json report;         ///< the machine-readable report (printed with --json)
};

/// The error with the CLI option named where the library says "the gravity
/// in the input's units": "... (--input-gravity)".
Error with_input_gravity_option(const Error& e);

Result<MethodOutcome> run_six_position(const Recording& rec, const MethodArgs& a);
Result<MethodOutcome> run_multi_position(const Recording& rec, const MethodArgs& a);
Result<MethodOutcome> run_ellipsoid(const Recording& rec, const MethodArgs& a);

}  // namespace imucal::cli
