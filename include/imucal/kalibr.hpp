/// @file kalibr.hpp
/// @brief The Kalibr `imu.yaml` of a calibration file: the noise models
///        stored in its gyroscope and accelerometer blocks, in SI units.
#pragma once

#include <string>

#include "imucal/allan.hpp"
#include "imucal/calibration_io.hpp"
#include "imucal/result.hpp"

namespace imucal {

/// Options of kalibr_imu_yaml() on a calibration file.
struct KalibrFileOptions {
  std::string rostopic = "/imu0";  ///< the `rostopic:` line (empty: none)
  MissingRandomWalk missing_random_walk = MissingRandomWalk::error;  ///< see MissingRandomWalk
};

/// The Kalibr `imu.yaml` of the noise models ("noise") of a calibration
/// file's gyroscope and accelerometer blocks (see the kalibr_imu_yaml() of
/// two NoiseModel for what each key holds):
///  - accelerometer_noise_density: the accelerometer's white noise density N
///    (Allan deviation slope -1/2, read at tau = 1 s), m/s^2/sqrt(Hz);
///  - accelerometer_random_walk: its rate random walk K (slope +1/2, read at
///    tau = 3 s), m/s^3/sqrt(Hz);
///  - gyroscope_noise_density: the gyroscope's N, rad/s/sqrt(Hz);
///  - gyroscope_random_walk: its K, rad/s^2/sqrt(Hz);
///  - update_rate: the gyroscope noise record's sample rate, Hz; rostopic.
/// The bias instability B has no Kalibr key. A model in rad/s, deg/s, m/s^2
/// or g is converted to SI directly. A model in the block's raw input unit
/// ("counts", or the block's input unit) is first taken through the block's
/// matrix: the noise of calibrated axis i is sqrt(sum_j S(i,j)^2 N_j^2) (the
/// raw axes' noises independent), in the block's output unit, which must
/// then be one of those four.
/// @param file the calibration
/// @param options rostopic and what to do with a random walk not reached
/// @return the YAML text, or ErrorCode::invalid_argument for a missing
///         gyroscope or accelerometer block, a block without a noise model, or
///         a unit that cannot be converted to SI; or the errors of
///         kalibr_imu_yaml() (ErrorCode::degenerate naming an axis whose
///         figure was not reached)
Result<std::string> kalibr_imu_yaml(const CalibrationFile& file,
                                    const KalibrFileOptions& options = {});

}  // namespace imucal
