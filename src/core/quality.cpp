#include "imucal/quality.hpp"

#include <algorithm>
#include <cmath>

#include "core/numeric.hpp"

namespace imucal {

CalibrationQuality compute_quality(const std::vector<Vec3>& readings, const TriadCalibration& cal,
                                   double target, double raw_target) {
  CalibrationQuality q;
  q.count = readings.size();
  if (readings.empty()) return q;
  double ss_before = 0.0, ss_after = 0.0;
  q.residuals_after.reserve(readings.size());
  for (const Vec3& a : readings) {
    const double rb = a.norm() - raw_target;
    const double ra = cal.apply(a).norm() - target;
    ss_before += rb * rb;
    ss_after += ra * ra;
    q.max_abs_after = std::max(q.max_abs_after, std::abs(ra));
    q.residuals_after.push_back(ra);
  }
  const double n = static_cast<double>(readings.size());
  q.rms_before = std::sqrt(ss_before / n);
  q.rms_after = std::sqrt(ss_after / n);
  if (raw_target > 0.0 && q.rms_before < kAlreadyCalibratedRelRms * raw_target)
    q.warnings.push_back("input already calibrated: |a| is within " +
                         detail::fmt_num(100.0 * q.rms_before / raw_target, 3) + " % (RMS) of " +
                         detail::fmt_num(raw_target) +
                         " before calibration; the result is close to identity");
  return q;
}

std::string counts_per_g_hint(double magnitude) {
  if (!std::isfinite(magnitude) || !(magnitude > 0.0)) return {};
  struct Unit {
    double per_g;
    const char* what;
  };
  static const Unit kUnits[] = {{16384.0, "counts per g (a +-2 g part)"},
                                {8192.0, "counts per g (a +-4 g part)"},
                                {4096.0, "counts per g (a +-8 g part)"},
                                {2048.0, "counts per g (a +-16 g part)"},
                                {kStandardGravity_mps2, "m/s^2"}};
  for (const Unit& u : kUnits) {
    if (std::abs(magnitude / u.per_g - 1.0) <= 0.10)
      return " " + detail::fmt_num(magnitude, 6) + " is near " + detail::fmt_num(u.per_g, 6) + " " +
             u.what + ": give " + detail::fmt_num(u.per_g, 6) +
             " as the gravity in the input's units.";
  }
  return {};
}

}  // namespace imucal
