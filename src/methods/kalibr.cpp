// The Kalibr imu.yaml of a calibration file's noise models (include/imucal/kalibr.hpp).
#include "imucal/kalibr.hpp"

#include <cmath>
#include <optional>
#include <string>

namespace imucal {
namespace {

std::optional<GyroUnit> gyro_unit_of(const std::string& u) {
  if (u == "rad/s") return GyroUnit::rad_per_s;
  if (u == "deg/s" || u == "dps") return GyroUnit::deg_per_s;
  return std::nullopt;
}

std::optional<AccelUnit> accel_unit_of(const std::string& u) {
  if (u == "m/s^2" || u == "m/s2" || u == "mps2") return AccelUnit::mps2;
  if (u == "g") return AccelUnit::g;
  return std::nullopt;
}

// The figure of calibrated axis i from the raw axes' figures: sqrt(sum_j S(i,j)^2 f_j^2).
NoiseFigure through(const Mat3& S, int i, const std::vector<AxisNoise>& axes,
                    NoiseFigure AxisNoise::*figure) {
  NoiseFigure out;
  double sum = 0.0;
  for (int j = 0; j < 3; ++j) {
    const NoiseFigure& f = axes[static_cast<std::size_t>(j)].*figure;
    if (f.status != NoiseFigureStatus::ok || !f.value) {
      if (S(i, j) == 0.0) continue;
      out = f;  // not reached on a raw axis this calibrated axis depends on
      out.note = "(raw axis '" + axes[static_cast<std::size_t>(j)].channel + "') " + f.note;
      return out;
    }
    sum += S(i, j) * S(i, j) * *f.value * *f.value;
  }
  out.status = NoiseFigureStatus::ok;
  out.value = std::sqrt(sum);
  return out;
}

// The block's noise model in a unit Kalibr's SI conversion knows, or why there is none.
Result<NoiseModel> model_of(const std::optional<CalibrationBlock>& blk, const char* name,
                            bool gyro) {
  if (!blk)
    return make_error(ErrorCode::invalid_argument,
                      std::string("Kalibr imu.yaml: the calibration has no ") + name +
                          " block (Kalibr needs the gyroscope and accelerometer noise)");
  if (!blk->noise)
    return make_error(ErrorCode::invalid_argument,
                      std::string("Kalibr imu.yaml: the ") + name +
                          " block has no noise model (\"noise\"): measure it on a still "
                          "recording first (imucal noise --calibration FILE); Kalibr's imu.yaml "
                          "holds noise densities, not the calibration");
  const NoiseModel& n = *blk->noise;
  const bool known = gyro ? gyro_unit_of(n.unit).has_value() : accel_unit_of(n.unit).has_value();
  if (known) return n;
  const bool raw = n.unit == "counts" || (!blk->input_unit.empty() && n.unit == blk->input_unit);
  const std::string accepted = gyro ? "rad/s or deg/s" : "m/s^2 or g";
  if (!raw)
    return make_error(ErrorCode::invalid_argument,
                      std::string("Kalibr imu.yaml: the ") + name + " noise model's unit \"" +
                          n.unit + "\" cannot be converted to SI (it must be " + accepted +
                          ", or the block's raw input unit)");
  const bool out_known = gyro ? gyro_unit_of(blk->output_unit).has_value()
                              : accel_unit_of(blk->output_unit).has_value();
  if (!out_known)
    return make_error(
        ErrorCode::invalid_argument,
        std::string("Kalibr imu.yaml: the ") + name + " noise model is in raw units (" + n.unit +
            ") and the block's output unit " +
            (blk->output_unit.empty() ? std::string("is not stated")
                                      : "\"" + blk->output_unit + "\" is not " + accepted) +
            ": the noise cannot be converted to SI");
  if (n.axes.size() != 3)
    return make_error(ErrorCode::invalid_argument,
                      std::string("Kalibr imu.yaml: the ") + name + " noise model has " +
                          std::to_string(n.axes.size()) +
                          " axes; converting raw units through the calibration needs 3");
  NoiseModel out = n;
  out.unit = blk->output_unit;
  for (int i = 0; i < 3; ++i) {
    AxisNoise& a = out.axes[static_cast<std::size_t>(i)];
    a.white_noise = through(blk->cal.S, i, n.axes, &AxisNoise::white_noise);
    a.rate_random_walk = through(blk->cal.S, i, n.axes, &AxisNoise::rate_random_walk);
    a.bias_instability = through(blk->cal.S, i, n.axes, &AxisNoise::bias_instability);
    double bound = 0.0;
    for (int j = 0; j < 3; ++j) {
      const double s =
          blk->cal.S(i, j) * n.axes[static_cast<std::size_t>(j)].rate_random_walk_bound;
      bound += s * s;
    }
    a.rate_random_walk_bound = std::sqrt(bound);
  }
  return out;
}

}  // namespace

Result<std::string> kalibr_imu_yaml(const CalibrationFile& file, const KalibrFileOptions& options) {
  auto g = model_of(file.gyroscope, "gyroscope", true);
  if (!g) return g.error();
  auto a = model_of(file.accelerometer, "accelerometer", false);
  if (!a) return a.error();
  KalibrYamlOptions ko;
  ko.units.gyro = *gyro_unit_of(g->unit);
  ko.units.accel = *accel_unit_of(a->unit);
  ko.rostopic = options.rostopic;
  ko.missing_random_walk = options.missing_random_walk;
  return kalibr_imu_yaml(*g, *a, ko);
}

}  // namespace imucal
