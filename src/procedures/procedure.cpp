#include "imucal/procedure.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "core/numeric.hpp"
#include "core/raw_gravity.hpp"
#include "imucal/pose.hpp"

namespace imucal {

namespace {

std::string describe_intervals(const StillDetection& d, const Vec3& zero) {
  std::ostringstream os;
  os.precision(4);
  for (std::size_t i = 0; i < d.intervals.size(); ++i) {
    const auto& iv = d.intervals[i];
    os << (i ? ", " : "") << nearest_pose_name(iv.accel_mean - zero) << " (" << iv.t_begin_s
       << "-" << iv.t_end_s << " s)";
  }
  return os.str();
}

}  // namespace

Status check_segments_disjoint(const std::vector<SampleRange>& segments, const char* what,
                               const char* (*pose_name)(int)) {
  for (std::size_t j = 0; j < segments.size(); ++j) {
    for (std::size_t k = j + 1; k < segments.size(); ++k) {
      const SampleRange& a = segments[j];
      const SampleRange& b = segments[k];
      const std::size_t lo = std::max(a.first, b.first), hi = std::min(a.second, b.second);
      if (lo >= hi) continue;
      const auto name = [&](std::size_t i) {
        const SampleRange& r = segments[i];
        std::string s = "segment " + std::to_string(i + 1);
        if (pose_name) s += std::string(" (") + pose_name(static_cast<int>(i)) + ")";
        return s + " [" + std::to_string(r.first) + ", " + std::to_string(r.second) + ")";
      };
      const std::string how =
          a == b ? " are identical"
                 : " overlap in samples [" + std::to_string(lo) + ", " + std::to_string(hi) + ")";
      return make_error(ErrorCode::invalid_argument,
                        std::string(what) + ": " + name(j) + " and " + name(k) + how +
                            ": each pose needs its own samples (one segment per pose, in the "
                            "order of the poses)");
    }
  }
  return {};
}

Result<TableProcedureResult> run_table_procedure(const Recording& rec,
                                                 const TableProcedureOptions& opt) {
  if (auto st = rec.validate(); !st) return st.error();
  TableProcedureResult out;

  if (!opt.segments.empty()) {
    if (opt.segments.size() != 3)
      return make_error(ErrorCode::invalid_argument,
                        "table procedure: need 3 segments (+X, +Y, +Z up), got " +
                            std::to_string(opt.segments.size()));
    for (std::size_t j = 0; j < 3; ++j) {
      const auto [b, e] = opt.segments[j];
      if (b >= e || e > rec.size())
        return make_error(ErrorCode::out_of_range,
                          "table procedure: segment " + std::to_string(j + 1) + " [" +
                              std::to_string(b) + ", " + std::to_string(e) +
                              ") is empty or past the " + std::to_string(rec.size()) +
                              " samples");
      out.segments[j] = opt.segments[j];
    }
    if (auto st = check_segments_disjoint(opt.segments, "table procedure", gram_schmidt_pose_name);
        !st)
      return st.error();
  } else {
    auto det = detect_still(rec, opt.still);
    if (!det) return det.error();
    // Merge consecutive intervals in the same canonical pose, keep the longest.
    struct Pose {
      std::string name;
      SampleRange longest;
    };
    std::vector<Pose> poses;
    // Poses are named from the sensor's zero, not the raw origin, when a zero
    // offset of several g dominates the readings (raw unsigned counts).
    const Vec3 zero = pose_reference_zero(det->intervals);
    for (const auto& iv : det->intervals) {
      const std::string name = nearest_pose_name(iv.accel_mean - zero);
      const SampleRange r{iv.begin, iv.end};
      if (!poses.empty() && poses.back().name == name) {
        auto& l = poses.back().longest;
        if (r.second - r.first > l.second - l.first) l = r;
      } else {
        poses.push_back({name, r});
      }
    }
    const char* want[3] = {"+X up", "+Y up", "+Z up"};
    bool match = poses.size() == 3;
    for (std::size_t j = 0; match && j < 3; ++j) match = poses[j].name == want[j];
    if (!match) {
      std::ostringstream os;
      os << "table procedure: need the 3 poses +X up, +Y up, +Z up in that order; found "
         << det->intervals.size() << " still interval(s) in " << poses.size() << " pose(s)";
      if (!det->intervals.empty()) os << ": " << describe_intervals(*det, zero);
      if (!det->rejected.empty()) {
        os << "; rejected " << det->rejected.size() << " interval(s): " << det->rejected[0].reason;
      }
      os << " (threshold " << detail::fmt_num(det->accel_threshold, 3) << ", "
         << det->threshold_source << ")";
      if (zero.norm() > 0.0)
        os << "; the poses are named as seen from " << detail::fmt_vec(zero)
           << ", the zero estimated from the readings, not from the raw origin: the readings "
              "carry a zero offset of several g (raw unsigned counts?)";
      return make_error(ErrorCode::degenerate, os.str());
    }
    for (std::size_t j = 0; j < 3; ++j) out.segments[j] = poses[j].longest;
    out.detection = std::move(det).value();
  }

  std::array<Vec3, 3> means;
  for (std::size_t j = 0; j < 3; ++j) {
    auto s = block_stats(rec.accel, out.segments[j].first, out.segments[j].second);
    if (!s) return s.error();
    out.raw_stats[j] = *s;
    means[j] = s->mean;
    const double dur =
        rec.t_s[out.segments[j].second - 1] - rec.t_s[out.segments[j].first];
    if (dur < opt.min_pose_s)
      out.warnings.push_back(std::string("pose ") + gram_schmidt_pose_name(static_cast<int>(j)) +
                             " was held still for only " + detail::fmt_num(dur, 3) +
                             " s (recommended >= " + detail::fmt_num(opt.min_pose_s, 3) + " s)");
  }

  if (opt.bias) {
    out.bias.bias = *opt.bias;
    out.bias.u = opt.bias_u;
    out.bias_source = "given";
  } else {
    auto b = bias_three_pose(out.raw_stats);
    if (!b) return b.error();
    out.bias = *b;
    out.bias_source = "3-pose rule";
  }

  out.input_gravity = detail::raw_gravity(opt.method);
  auto r = opt.bias ? gram_schmidt_calibrate(out.raw_stats, out.bias, opt.method)
                    : gram_schmidt_calibrate(out.raw_stats, opt.method);
  if (!r) return r.error();
  out.result = std::move(r).value();
  out.quality = compute_quality(std::vector<Vec3>(means.begin(), means.end()),
                                out.result.calibration, opt.method.gravity, out.input_gravity);
  out.warnings.insert(out.warnings.end(), out.quality.warnings.begin(), out.quality.warnings.end());

  for (std::size_t j = 0; j < 3; ++j) {
    RunningStats acc;
    for (std::size_t i = out.segments[j].first; i < out.segments[j].second; ++i)
      acc.push(out.result.calibration.apply(rec.accel[i]));
    out.calibrated_stats[j] = acc.stats();
  }
  return out;
}

}  // namespace imucal
