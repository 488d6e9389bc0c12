// The Ferraris calibration of accelerometer and gyroscope (equations in
// include/imucal/ferraris.hpp), the automatic finding of its sections, and
// the readers of imucal's section lists and label columns.
#include "imucal/ferraris.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "imucal/pose.hpp"
#include "imucal/statistics.hpp"
#include "io/file_util.hpp"
#include "io/json_util.hpp"

namespace imucal {

namespace {

using json = nlohmann::json;
using detail::format_double;

constexpr const char* kSectionNames[kFerrarisSections] = {"x_p", "x_a",   "y_p",   "y_a",  "z_p",
                                                          "z_a", "x_rot", "y_rot", "z_rot"};
/// Axis j's letter ("x" of axis_name() "+x").
const char* axis_letter(int j) { return axis_name(static_cast<CanonicalPose>(2 * j)) + 1; }
/// The pose with axis j up, "+X up" (pose.hpp's one name).
const char* up_name(int j) { return to_string(static_cast<CanonicalPose>(2 * j)); }

std::string fmt(double v, int digits = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string samples_text(const SampleRange& r) {
  return "samples " + std::to_string(r.first) + "-" +
         std::to_string(r.second > 0 ? r.second - 1 : 0);
}

std::string section_text(std::size_t i, const SampleRange& r) {
  return std::string("the ") + kSectionNames[i] + " section (" + samples_text(r) + ")";
}

Error degenerate(const std::string& m) { return make_error(ErrorCode::degenerate, m); }
Error invalid(const std::string& m) { return make_error(ErrorCode::invalid_argument, m); }

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad;
}

// Output units per radian of the calibrated gyroscope.
double unit_per_rad(GyroUnit u) { return u == GyroUnit::deg_per_s ? kDegPerRad : 1.0; }

Status check_options(const FerrarisOptions& o) {
  if (!(std::isfinite(o.rotation_angle_rad) && std::abs(o.rotation_angle_rad) >= kPi / 18.0))
    return invalid("rotation angle must be finite and at least 10 degrees in size, is " +
                   format_double(o.rotation_angle_rad * kDegPerRad) + " deg");
  if (o.gyro_output_unit != GyroUnit::rad_per_s && o.gyro_output_unit != GyroUnit::deg_per_s)
    return invalid("the calibrated gyroscope is in rad/s or deg/s, not " +
                   std::string(to_string(o.gyro_output_unit)));
  if (!(std::isfinite(o.rate_hz) && o.rate_hz >= 0.0))
    return invalid("sample rate must be finite and >= 0, is " + format_double(o.rate_hz));
  if (!(std::isfinite(o.nominal_gyro_sensitivity) && o.nominal_gyro_sensitivity >= 0.0))
    return invalid("nominal gyroscope sensitivity must be finite and >= 0, is " +
                   format_double(o.nominal_gyro_sensitivity));
  if (!(std::isfinite(o.angle_tolerance) && o.angle_tolerance > 0.0 && o.angle_tolerance < 0.5))
    return invalid("angle tolerance must be in (0, 0.5), is " + format_double(o.angle_tolerance));
  if (!(std::isfinite(o.max_off_axis_deg) && o.max_off_axis_deg > 0.0 && o.max_off_axis_deg < 90.0))
    return invalid("largest off-axis angle must be in (0, 90) degrees, is " +
                   format_double(o.max_off_axis_deg));
  if (!(std::isfinite(o.gyro_full_scale) && o.gyro_full_scale >= 0.0))
    return invalid("gyroscope full scale must be finite and >= 0, is " +
                   format_double(o.gyro_full_scale));
  if (!(std::isfinite(o.min_pose_s) && o.min_pose_s >= 0.0))
    return invalid("shortest pose must be finite and >= 0 s, is " + format_double(o.min_pose_s));
  return {};
}

// Integration weights of the samples [begin, end): 1/rate with a rate,
// otherwise half the time between each sample's neighbours (one-sided at the
// ends of the recording). Fails at a timestamp gap inside the section.
Status integration_weights(const Recording& rec, const SampleRange& r, std::size_t section,
                           double rate_hz, double nominal_dt, std::vector<double>& w) {
  w.assign(r.second - r.first, 0.0);
  if (rate_hz > 0.0) {
    std::fill(w.begin(), w.end(), 1.0 / rate_hz);
    return {};
  }
  const std::size_t n = rec.size();
  const std::size_t lo = r.first > 0 ? r.first - 1 : 0;
  const std::size_t hi = std::min(r.second + 1, n);
  for (std::size_t i = lo + 1; i < hi; ++i) {
    const double dt = rec.t_s[i] - rec.t_s[i - 1];
    if (!(dt > 0.0))
      return degenerate(section_text(section, r) + ": the timestamp of sample " +
                        std::to_string(i) + " does not increase; the turn cannot be integrated");
    if (dt > 2.5 * nominal_dt)
      return degenerate(section_text(section, r) + ": a timestamp gap of " + fmt(dt, 3) +
                        " s before sample " + std::to_string(i) + " (the step is " +
                        format_double(nominal_dt) +
                        " s): samples were lost inside the turn, so its angle cannot be "
                        "integrated; record it again");
  }
  for (std::size_t i = r.first; i < r.second; ++i) {
    const double left = i > 0 ? rec.t_s[i] - rec.t_s[i - 1] : rec.t_s[i + 1] - rec.t_s[i];
    const double right = i + 1 < n ? rec.t_s[i + 1] - rec.t_s[i] : left;
    w[i - r.first] = 0.5 * (left + right);
  }
  return {};
}

// Median time step of the recording (the nominal step for gap checks).
double median_step(const Recording& rec) {
  if (rec.size() < 2) return 0.0;
  std::vector<double> d(rec.size() - 1);
  for (std::size_t i = 1; i < rec.size(); ++i) d[i - 1] = rec.t_s[i] - rec.t_s[i - 1];
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

double section_duration(const Recording& rec, const SampleRange& r, double rate_hz) {
  if (rate_hz > 0.0) return static_cast<double>(r.second - r.first) / rate_hz;
  return r.second > r.first ? rec.t_s[r.second - 1] - rec.t_s[r.first] : 0.0;
}

}  // namespace

const char* ferraris_section_name(std::size_t i) noexcept {
  return i < kFerrarisSections ? kSectionNames[i] : "?";
}

Result<FerrarisResult> calibrate_ferraris(
    const std::array<BlockStats, kSixPositionPoses>& acc_stats,
    const std::array<BlockStats, kSixPositionPoses>& gyr_stats,
    const std::array<FerrarisTurn, 3>& turns, const FerrarisOptions& o) {
  if (auto st = check_options(o); !st) return st.error();
  FerrarisResult out;
  out.gyro_output_unit = o.gyro_output_unit;
  const double g = o.accel.gravity;
  std::size_t n_still = 0;
  for (std::size_t j = 0; j < kSixPositionPoses; ++j) {
    if (gyr_stats[j].count == 0 || gyr_stats[j].count != acc_stats[j].count)
      return invalid(std::string("still pose ") + six_position_pose_name(j) + " has " +
                     std::to_string(gyr_stats[j].count) + " gyroscope and " +
                     std::to_string(acc_stats[j].count) +
                     " accelerometer samples (needs the same samples of both, at least one)");
    if (!gyr_stats[j].mean.allFinite())
      return degenerate(std::string("the gyroscope mean of ") + six_position_pose_name(j) +
                        " is not finite");
    out.gyro_pose_means[j] = gyr_stats[j].mean;
    n_still += gyr_stats[j].count;
  }
  for (int j = 0; j < 3; ++j) {
    const FerrarisTurn& t = turns[static_cast<std::size_t>(j)];
    if (!(std::isfinite(t.duration_s) && t.duration_s > 0.0 && std::isfinite(t.sum_dt2) &&
          t.sum_dt2 >= 0.0 && t.gyro_integral.allFinite() && t.accel_integral.allFinite()))
      return invalid((t.label.empty() ? std::string("the turn about ") + axis_letter(j) : t.label) +
                     ": its integrals or duration are not finite, or the duration is not > 0");
  }

  // ---- accelerometer: the six still poses
  auto acc = calibrate_six_position(acc_stats, o.accel);
  if (!acc) return acc.error();
  out.accel = std::move(*acc);
  const TriadCalibration& acal = out.accel.calibration;

  // ---- gyroscope bias: every sample of the six still poses alike
  Vec3 sum = Vec3::Zero();
  Vec3 pooled = Vec3::Zero();  // sum of (n - 1) s^2
  std::size_t pooled_dof = 0;
  for (std::size_t j = 0; j < kSixPositionPoses; ++j) {
    sum += static_cast<double>(gyr_stats[j].count) * gyr_stats[j].mean;
    if (gyr_stats[j].count > 1) {
      pooled += static_cast<double>(gyr_stats[j].count - 1) * gyr_stats[j].std.cwiseAbs2();
      pooled_dof += gyr_stats[j].count - 1;
    }
  }
  const Vec3 b_g = sum / static_cast<double>(n_still);
  const Vec3 sigma_g = pooled_dof > 0 ? Vec3((pooled / static_cast<double>(pooled_dof)).cwiseSqrt())
                                      : Vec3::Zero();
  out.gyro_bias_sigma = sigma_g / std::sqrt(static_cast<double>(n_still));

  // ---- g-sensitivity (Eq. 9): column j from the +j and -j up poses
  Mat3 K_ga;
  for (int j = 0; j < 3; ++j) {
    const auto p = static_cast<std::size_t>(2 * j), m = p + 1;
    K_ga.col(j) = (gyr_stats[p].mean - gyr_stats[m].mean) / (2.0 * g);
    for (int i = 0; i < 3; ++i)
      out.g_sensitivity_sigma(i, j) = sigma_g(i) *
                                      std::sqrt(1.0 / static_cast<double>(gyr_stats[p].count) +
                                                1.0 / static_cast<double>(gyr_stats[m].count)) /
                                      (2.0 * g);
  }

  // ---- rotations (Eq. 13-15)
  Mat3 W = Mat3::Zero();
  std::array<std::string, 3> label;
  for (int j = 0; j < 3; ++j) {
    const FerrarisTurn& t = turns[static_cast<std::size_t>(j)];
    label[static_cast<std::size_t>(j)] =
        t.label.empty() ? std::string("the turn about ") + axis_letter(j) : t.label;
    const std::string& what = label[static_cast<std::size_t>(j)];
    FerrarisRotation& rot = out.rotations[static_cast<std::size_t>(j)];
    rot.axis = j;
    rot.duration_s = t.duration_s;
    // integral of a = S_a (integral of raw_a - b_a T)
    const Vec3 acc_integral = acal.S * (t.accel_integral - acal.b * t.duration_s);
    const Vec3 integral = t.gyro_integral - b_g * t.duration_s - K_ga * acc_integral;
    W.col(j) = integral;
    rot.integral_raw = integral;
    for (int i = 0; i < 3; ++i) {
      double v = sigma_g(i) * sigma_g(i) * t.sum_dt2 +
                 t.duration_s * t.duration_s * out.gyro_bias_sigma(i) * out.gyro_bias_sigma(i);
      for (int m = 0; m < 3; ++m)
        v += acc_integral(m) * acc_integral(m) * out.g_sensitivity_sigma(i, m) *
             out.g_sensitivity_sigma(i, m);
      rot.integral_sigma(i) = std::sqrt(v);
    }

    const double along = integral(j);
    if (!(integral.norm() > 0.0))
      return degenerate(what + " shows no turn at all: the gyroscope reads its bias throughout");
    rot.off_axis_deg = angle_deg(integral.cwiseAbs(), Vec3::Unit(j));
    if (o.nominal_gyro_sensitivity > 0.0)
      rot.nominal_angle_deg = along / o.nominal_gyro_sensitivity * kDegPerRad;
    const std::string measured =
        rot.nominal_angle_deg
            ? " (it measures " + fmt(*rot.nominal_angle_deg) + " deg with the nominal sensitivity)"
            : "";
    if (rot.off_axis_deg > o.max_off_axis_deg) {
      int dom = 0;
      integral.cwiseAbs().maxCoeff(&dom);
      return degenerate(what + ": the turn is " + fmt(rot.off_axis_deg) + " deg away from the " +
                        axis_letter(j) + " axis" +
                        (dom != j ? std::string(", mostly about ") + axis_letter(dom) : "") +
                        " (at most " + fmt(o.max_off_axis_deg) + " deg): turn about " +
                        axis_letter(j) + " with " + up_name(j));
    }
    const bool reversed = (along > 0.0) != (o.rotation_angle_rad > 0.0);
    if (reversed) {
      const std::string w = what + " turned the opposite way to the expected " +
                            fmt(o.rotation_angle_rad * kDegPerRad) + " deg" + measured;
      if (!o.allow_reversed_rotation)
        return degenerate(w + ": the calibrated " + axis_letter(j) +
                          " axis would be reversed. Turn counter-clockwise seen from above for a "
                          "positive angle (the right-hand rule about " +
                          up_name(j) + "), or give the angle you turned with its sign");
      out.warnings.push_back(w + ": the calibrated " + axis_letter(j) +
                             " axis is reversed against the raw one (R_g(" + std::to_string(j) +
                             "," + std::to_string(j) + ") < 0)");
    }
    if (rot.nominal_angle_deg) {
      const double ratio =
          std::abs(*rot.nominal_angle_deg) / std::abs(o.rotation_angle_rad * kDegPerRad);
      if (std::abs(ratio - 1.0) > o.angle_tolerance)
        return degenerate(what + " measures " + fmt(*rot.nominal_angle_deg) +
                          " deg with the nominal sensitivity, not the expected " +
                          fmt(o.rotation_angle_rad * kDegPerRad) + " deg (beyond " +
                          fmt(100.0 * o.angle_tolerance, 0) +
                          " %): turn exactly the expected angle, from still to still");
    }
  }
  if (o.nominal_gyro_sensitivity <= 0.0) {
    double largest = 0.0;
    int big = 0;
    for (int j = 0; j < 3; ++j)
      if (std::abs(W(j, j)) > largest) {
        largest = std::abs(W(j, j));
        big = j;
      }
    for (int j = 0; j < 3; ++j) {
      const double frac = std::abs(W(j, j)) / largest;
      if (frac < 1.0 - 2.0 * o.angle_tolerance)
        return degenerate(label[static_cast<std::size_t>(j)] + " turns only " +
                          fmt(100.0 * frac, 0) + " % as far as the " +
                          axis_letter(static_cast<int>(big)) +
                          " rotation (in raw units; the axes' sensitivities differ by a few "
                          "percent): turn each axis the same expected " +
                          fmt(o.rotation_angle_rad * kDegPerRad) + " deg");
    }
  }

  const double theta = o.rotation_angle_rad * unit_per_rad(o.gyro_output_unit);
  const Mat3 M = W / theta;  // imucal: W_s @ inv(expected_angle * I)
  Eigen::FullPivLU<Mat3> lu(M);
  if (!lu.isInvertible())
    return degenerate(
        "the three rotations' integrals are linearly dependent: the turns were "
        "not about three different axes");
  const Mat3 S_g = lu.inverse();
  Vec3 k;
  for (int i = 0; i < 3; ++i) k(i) = M.row(i).norm();
  out.gyro_ferraris.k = k;
  out.gyro_ferraris.R = k.cwiseInverse().asDiagonal() * M;
  out.gyro_ferraris.b = b_g;
  out.gyro.triad.S = S_g;
  out.gyro.triad.b = b_g;
  out.gyro.g_sensitivity = K_ga;
  // u(S(k, l))^2 = sum_ij (S(k, i) S(j, l))^2 u(M(i, j))^2 (dS = -S dM S).
  Mat3 uM;
  for (int j = 0; j < 3; ++j)
    uM.col(j) = out.rotations[static_cast<std::size_t>(j)].integral_sigma / std::abs(theta);
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) {
      double v = 0.0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const double d = S_g(a, i) * S_g(j, c) * uM(i, j);
          v += d * d;
        }
      out.gyro_S_sigma(a, c) = std::sqrt(v);
    }
  if (!(S_g.allFinite() && out.gyro_S_sigma.allFinite()))
    return degenerate(
        "the gyroscope calibration is not finite (the rotation integrals are too "
        "small or too large for a double)");
  return out;
}

Result<FerrarisResult> calibrate_ferraris(const Recording& rec, const FerrarisSections& sections,
                                          const FerrarisOptions& o) {
  if (auto st = check_options(o); !st) return st.error();
  if (!rec.has_accel()) return invalid("the recording has no accelerometer");
  if (!rec.has_gyro()) return invalid("the recording has no gyroscope");
  if (auto st = rec.validate(); !st) return st.error();
  for (std::size_t s = 0; s < kFerrarisSections; ++s) {
    const SampleRange& r = sections.range[s];
    if (r.first >= r.second)
      return invalid(std::string("the ") + kSectionNames[s] + " section [" +
                     std::to_string(r.first) + ", " + std::to_string(r.second) +
                     ") is empty or reversed");
    if (r.second > rec.size())
      return invalid(std::string("the ") + kSectionNames[s] + " section [" +
                     std::to_string(r.first) + ", " + std::to_string(r.second) +
                     ") goes beyond the recording's " + std::to_string(rec.size()) + " samples");
  }

  std::vector<std::string> warnings;
  std::array<BlockStats, kSixPositionPoses> acc_stats, gyr_stats;
  for (std::size_t j = 0; j < kSixPositionPoses; ++j) {
    const SampleRange& r = sections.range[j];
    auto a = block_stats(rec.accel, r.first, r.second);
    if (!a) return a.error();
    auto w = block_stats(rec.gyro, r.first, r.second);
    if (!w) return w.error();
    acc_stats[j] = *a;
    gyr_stats[j] = *w;
    const double d = section_duration(rec, r, o.rate_hz);
    if (d < o.min_pose_s)
      warnings.push_back(section_text(j, r) + " lasts " + fmt(d, 2) + " s, less than " +
                         fmt(o.min_pose_s, 1) + " s: its mean is noisy");
  }

  const double nominal_dt = o.rate_hz > 0.0 ? 1.0 / o.rate_hz : median_step(rec);
  std::array<FerrarisTurn, 3> turns;
  std::vector<double> wt;
  for (int j = 0; j < 3; ++j) {
    const std::size_t s = 6 + static_cast<std::size_t>(j);
    const SampleRange& r = sections.range[s];
    FerrarisTurn& t = turns[static_cast<std::size_t>(j)];
    t.label = section_text(s, r);
    if (r.second - r.first < 3)
      return degenerate(t.label + " has " + std::to_string(r.second - r.first) +
                        " sample(s): a turn needs at least 3 to be integrated");
    if (auto st = integration_weights(rec, r, s, o.rate_hz, nominal_dt, wt); !st) return st.error();
    for (std::size_t i = r.first; i < r.second; ++i) {
      const Vec3& raw = rec.gyro[i];
      if (o.gyro_full_scale > 0.0 && raw.cwiseAbs().maxCoeff() >= o.gyro_full_scale) {
        int ax = 0;
        raw.cwiseAbs().maxCoeff(&ax);
        return degenerate(t.label + ": the gyroscope is saturated at sample " + std::to_string(i) +
                          " (g" + axis_letter(static_cast<int>(ax)) + " = " +
                          format_double(raw(ax)) +
                          "): the turn was too fast for the range; turn more slowly");
      }
      const double dt = wt[i - r.first];
      t.gyro_integral += raw * dt;
      t.accel_integral += rec.accel[i] * dt;
      t.duration_s += dt;
      t.sum_dt2 += dt * dt;
    }
  }
  auto out = calibrate_ferraris(acc_stats, gyr_stats, turns, o);
  if (!out) return out.error();
  out->sections = sections;
  for (int j = 0; j < 3; ++j)
    out->rotations[static_cast<std::size_t>(j)].range =
        sections.range[6 + static_cast<std::size_t>(j)];
  warnings.insert(warnings.end(), out->warnings.begin(), out->warnings.end());
  out->warnings = std::move(warnings);
  return out;
}

// ------------------------------------------------------------------ detection

Result<FerrarisDetection> detect_ferraris_sections(const Recording& rec, const FerrarisOptions& o) {
  if (auto st = check_options(o); !st) return st.error();
  if (!rec.has_accel()) return invalid("the recording has no accelerometer");
  if (!rec.has_gyro())
    return invalid("the recording has no gyroscope: the Ferraris rotations need one");
  auto det = detect_still(rec, o.still);
  if (!det) return det.error();
  FerrarisDetection out;
  const auto& iv = det->intervals;
  const std::size_t n = iv.size();
  if (n < 2)
    return degenerate("found " + std::to_string(n) +
                      " still interval(s); a Ferraris session has six still poses and a still "
                      "before and after each of three turns");

  // Name each still by its canonical pose, when it is within the pose limit.
  const Vec3 zero = pose_reference_zero(iv);
  std::vector<int> pose(n, -1);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 d = iv[k].accel_mean - zero;
    const std::size_t p = nearest_six_position_pose(d);
    if (angle_deg(d, six_position_pose_direction(p)) <= o.accel.max_pose_error_deg)
      pose[k] = static_cast<int>(p);
  }
  // Gyroscope bias estimate: duration-weighted mean of the stills.
  Vec3 bias = Vec3::Zero();
  double weight = 0.0;
  for (const auto& s : iv) {
    const double w = static_cast<double>(s.end - s.begin);
    bias += w * *s.gyro_mean;
    weight += w;
  }
  bias /= weight;

  // Integral of each motion between consecutive stills.
  std::vector<Vec3> motion(n - 1, Vec3::Zero());
  for (std::size_t k = 0; k + 1 < n; ++k)
    for (std::size_t i = iv[k].end; i < iv[k + 1].begin; ++i) {
      const double dt = i + 1 < rec.size() ? rec.t_s[i + 1] - rec.t_s[i]
                                           : rec.t_s[i] - rec.t_s[i - 1];
      motion[k] += (rec.gyro[i] - bias) * dt;
    }

  // Runs of motions between stills of one pose, about that pose's axis.
  struct Candidate {
    SampleRange range;
    int axis;
    Vec3 integral;
    std::size_t parts;
    int up_pose;
  };
  std::vector<Candidate> cand;
  for (std::size_t k = 0; k + 1 < n;) {
    const int p = pose[k];
    auto about_axis = [&](std::size_t m) {
      const int axis = p / 2;
      return p >= 0 && pose[m + 1] == p && motion[m].norm() > 0.0 &&
             angle_deg(motion[m].cwiseAbs(), Vec3::Unit(axis)) <= o.max_off_axis_deg;
    };
    if (!about_axis(k)) {
      ++k;
      continue;
    }
    Candidate c{{iv[k].end, iv[k + 1].begin}, p / 2, motion[k], 1, p};
    std::size_t m = k + 1;
    while (m + 1 < n && about_axis(m) && (motion[m](c.axis) > 0.0) == (c.integral(c.axis) > 0.0)) {
      c.range.second = iv[m + 1].begin;
      c.integral += motion[m];
      ++c.parts;
      ++m;
    }
    cand.push_back(c);
    k = m;
  }

  // Still poses: the longest still of each pose.
  std::array<std::ptrdiff_t, kSixPositionPoses> best{};
  best.fill(-1);
  for (std::size_t k = 0; k < n; ++k) {
    if (pose[k] < 0) continue;
    auto& b = best[static_cast<std::size_t>(pose[k])];
    if (b < 0 || iv[k].end - iv[k].begin >
                     iv[static_cast<std::size_t>(b)].end - iv[static_cast<std::size_t>(b)].begin)
      b = static_cast<std::ptrdiff_t>(k);
  }
  std::string missing;
  for (std::size_t j = 0; j < kSixPositionPoses; ++j)
    if (best[j] < 0)
      missing += std::string(missing.empty() ? "" : ", ") + six_position_pose_name(j);
  // Rotation per axis: the candidate with the largest turn about it.
  std::array<std::ptrdiff_t, 3> rot{};
  rot.fill(-1);
  for (std::size_t c = 0; c < cand.size(); ++c) {
    auto& r = rot[static_cast<std::size_t>(cand[c].axis)];
    if (r < 0 || std::abs(cand[c].integral(cand[c].axis)) >
                     std::abs(cand[static_cast<std::size_t>(r)].integral(cand[c].axis)))
      r = static_cast<std::ptrdiff_t>(c);
  }
  std::string missing_rot;
  for (int a = 0; a < 3; ++a)
    if (rot[static_cast<std::size_t>(a)] < 0)
      missing_rot +=
          std::string(missing_rot.empty() ? "" : ", ") + axis_letter(static_cast<int>(a));
  if (!missing.empty() || !missing_rot.empty()) {
    std::string found;
    for (std::size_t k = 0; k < n; ++k) {
      if (k >= 12) {
        found += ", ...";
        break;
      }
      found += std::string(k ? ", " : "") +
               (pose[k] >= 0 ? six_position_pose_name(static_cast<std::size_t>(pose[k]))
                             : "not an axis pose") +
               " at " + fmt(iv[k].t_begin_s, 1) + " s";
    }
    std::string m = "this is not a complete Ferraris session:";
    if (!missing.empty()) m += " no still interval with " + missing + ";";
    if (!missing_rot.empty())
      m += " no turn about " + missing_rot +
           " (a turn is motion between two stills of the same axis pose, about the axis pointing "
           "up: hold the axis up, still, turn, hold still again);";
    m += " found " + std::to_string(n) + " still intervals: " + found;
    return degenerate(m);
  }
  for (std::size_t j = 0; j < kSixPositionPoses; ++j) {
    const auto& s = iv[static_cast<std::size_t>(best[j])];
    out.sections.range[j] = {s.begin, s.end};
    out.report.push_back(
        std::string(kSectionNames[j]) + ": " + samples_text(out.sections.range[j]) + " (" +
        fmt(s.t_end_s - s.t_begin_s, 1) + " s still, " + six_position_pose_name(j) + ")");
  }
  for (int a = 0; a < 3; ++a) {
    const Candidate& c = cand[static_cast<std::size_t>(rot[static_cast<std::size_t>(a)])];
    out.sections.range[6 + static_cast<std::size_t>(a)] = c.range;
    std::string line = std::string(kSectionNames[6 + a]) + ": " + samples_text(c.range) + " (" +
                       fmt(rec.t_s[c.range.second - 1] - rec.t_s[c.range.first], 1) +
                       " s), a turn about " + (c.integral(a) >= 0.0 ? "+" : "-") +
                       axis_letter(static_cast<int>(a)) + " between two " +
                       six_position_pose_name(static_cast<std::size_t>(c.up_pose)) + " stills";
    if (c.parts > 1) line += " (" + std::to_string(c.parts) + " parts with pauses, merged)";
    out.report.push_back(line);
  }
  out.still = std::move(*det);
  return out;
}

Result<FerrarisResult> calibrate_ferraris(const Recording& rec, const FerrarisOptions& o) {
  auto det = detect_ferraris_sections(rec, o);
  if (!det) return det.error();
  auto r = calibrate_ferraris(rec, det->sections, o);
  if (!r) return r.error();
  r->sections_detected = true;
  return r;
}

// ------------------------------------------------------------------ section lists

namespace {

std::string name_duplicate_section(const detail::JsonPath&, const std::string& key) {
  return "section \"" + key + "\" is given twice";
}

}  // namespace

Result<FerrarisSections> parse_ferraris_sections_json(std::string_view text,
                                                      const std::string& source) {
  text.remove_prefix(detail::utf8_bom_size(text));
  auto root = detail::parse_json_document<json>(text, source, name_duplicate_section);
  if (!root) return root.error();
  const detail::JsonLocator loc(text);
  auto fail = [&](const detail::JsonPath& path, const std::string& why) {
    std::string m = detail::source_location(source, text, loc.locate(path));
    if (!path.empty()) m += detail::json_path_string(path) + ": ";
    return make_error(ErrorCode::parse, m + why);
  };
  if (!root->is_object())
    return fail({}, std::string("expected an object of the nine sections (x_p, x_a, y_p, y_a, z_p, "
                                "z_a, x_rot, y_rot, z_rot), found ") +
                        root->type_name());
  FerrarisSections out;
  for (auto it = root->begin(); it != root->end(); ++it) {
    const std::size_t idx = static_cast<std::size_t>(
        std::find(std::begin(kSectionNames), std::end(kSectionNames), it.key()) -
        std::begin(kSectionNames));
    const detail::JsonPath at = detail::json_path_key({}, it.key());
    if (idx >= kFerrarisSections)
      return fail(at,
                  "unknown section (the sections are x_p, x_a, y_p, y_a, z_p, z_a, x_rot, "
                  "y_rot, z_rot)");
    if (!it->is_object())
      return fail(at, std::string("expected {\"start\": i, \"end\": j}, found ") + it->type_name());
    std::size_t v[2] = {0, 0};
    const char* keys[2] = {"start", "end"};
    for (int e = 0; e < 2; ++e) {
      const auto f = it->find(keys[e]);
      if (f == it->end()) return fail(at, std::string("missing \"") + keys[e] + "\"");
      if (!f->is_number_unsigned())
        return fail(detail::json_path_key(at, keys[e]),
                    "expected a sample index (an integer >= 0), found " + f->dump());
      v[e] = static_cast<std::size_t>(f->get<std::uint64_t>());
    }
    if (v[1] <= v[0])
      return fail(at, "\"end\" " + std::to_string(v[1]) + " is not after \"start\" " +
                          std::to_string(v[0]) + " (end is exclusive)");
    out.range[idx] = {v[0], v[1]};
  }
  std::string missing;
  for (std::size_t s = 0; s < kFerrarisSections; ++s)
    if (out.range[s].second == 0)
      missing += std::string(missing.empty() ? "" : ", ") + kSectionNames[s];
  if (!missing.empty()) return fail({}, "missing section(s) " + missing);
  return out;
}

Result<FerrarisSections> load_ferraris_sections(const std::string& path) {
  auto text = detail::read_file_text(path, detail::kMaxSmallFileBytes);
  if (!text) return text.error();
  return parse_ferraris_sections_json(*text, path);
}

Result<FerrarisSections> ferraris_sections_from_labels(const std::vector<LabelRun>& runs,
                                                       const std::string& source,
                                                       const std::string& option) {
  FerrarisSections out;
  std::array<const LabelRun*, kFerrarisSections> seen{};
  for (const LabelRun& run : runs) {
    const std::size_t idx = static_cast<std::size_t>(
        std::find(std::begin(kSectionNames), std::end(kSectionNames), run.label) -
        std::begin(kSectionNames));
    if (idx >= kFerrarisSections) continue;
    if (seen[idx] != nullptr)
      return invalid(source + ": " + option + ": the label " + run.label +
                     " is split: it labels the rows from line " + std::to_string(seen[idx]->line) +
                     " and again from line " + std::to_string(run.line) +
                     "; each section must be one run of rows");
    seen[idx] = &run;
    out.range[idx] = {run.begin, run.end};
  }
  std::string missing;
  for (std::size_t s = 0; s < kFerrarisSections; ++s)
    if (seen[s] == nullptr) missing += std::string(missing.empty() ? "" : ", ") + kSectionNames[s];
  if (!missing.empty())
    return invalid(source + ": " + option + ": no rows labelled " + missing +
                   " (a Ferraris session needs x_p, x_a, y_p, y_a, z_p, z_a, x_rot, y_rot, z_rot)");
  return out;
}

}  // namespace imucal
