/// @file quality.hpp
/// @brief How well a calibration fits the data it was computed from: the
///        residual |calibrated| - target before and after, shared by every
///        calibration method.
#pragma once

#include <string>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Residual statistics of a calibration on a set of still readings (pose
/// means or samples). The residual of reading a is |S (a - b)| - target;
/// "before" uses the raw readings as they are, |a| - raw_target.
struct CalibrationQuality {
  std::size_t count = 0;                ///< readings used
  double rms_before = 0.0;              ///< RMS of |a| - raw_target, raw units
  double rms_after = 0.0;               ///< RMS of |S (a - b)| - target, calibrated units
  double max_abs_after = 0.0;           ///< largest |residual| after, calibrated units
  std::vector<double> residuals_after;  ///< per reading, calibrated units
  std::vector<std::string> warnings;    ///< e.g. "input already calibrated ..."
};

/// Relative RMS residual of the raw readings (|a| vs raw_target) below which
/// the input is reported as already calibrated (0.5 %).
inline constexpr double kAlreadyCalibratedRelRms = 5e-3;

/// Computes the residuals of `cal` on `readings`.
/// @param readings   still readings, raw units
/// @param cal        the calibration
/// @param target     magnitude calibrated readings should have (gravity, field strength)
/// @param raw_target magnitude the raw readings would have if they were already
///                   calibrated (the same number when raw and calibrated units agree);
///                   when |a| is within kAlreadyCalibratedRelRms of it in the RMS sense a
///                   warning says the input looks already calibrated
CalibrationQuality compute_quality(const std::vector<Vec3>& readings, const TriadCalibration& cal,
                                   double target, double raw_target);

/// A hint on the units of a still accelerometer magnitude in raw units, for
/// the messages that find a magnitude far from the expected gravity: when
/// `magnitude` lies within 10 % of a common count value per g (16384, 8192,
/// 4096, 2048: parts at +-2, 4, 8, 16 g) or of 9.80665 (m/s^2), e.g. " 4065
/// is near 4096 counts per g (a +-8 g part): give 4096 as the gravity in the
/// input's units."; empty otherwise.
/// @param magnitude the still magnitude, raw units
/// @return the hint, a sentence starting with a space, or an empty string
std::string counts_per_g_hint(double magnitude);

}  // namespace imucal
