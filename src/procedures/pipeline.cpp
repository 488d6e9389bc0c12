// The shared skeleton of the recording-to-calibration pipelines (procedures/pipeline.hpp).
#include "procedures/pipeline.hpp"

#include <algorithm>
#include <utility>

#include "core/error.hpp"
#include "core/numeric.hpp"
#include "imucal/procedure.hpp"

namespace imucal::detail {

std::string pose_list(const std::vector<CanonicalPose>& poses) {
  std::string s;
  for (std::size_t j = 0; j < poses.size(); ++j) {
    if (j) s += ", ";
    s.append(to_string(poses[j]), 2);  // "+X" of "+X up"
  }
  return s + " up";
}

Status check_disjoint_named(const std::vector<SampleRange>& segments, const char* what,
                            const std::vector<const char*>& names) {
  for (std::size_t j = 0; j < segments.size(); ++j) {
    for (std::size_t k = j + 1; k < segments.size(); ++k) {
      const SampleRange& a = segments[j];
      const SampleRange& b = segments[k];
      const std::size_t lo = std::max(a.first, b.first), hi = std::min(a.second, b.second);
      if (lo >= hi) continue;
      const auto name = [&](std::size_t i) {
        const SampleRange& r = segments[i];
        std::string s = "segment " + std::to_string(i + 1);
        if (i < names.size()) s += std::string(" (") + names[i] + ")";
        return s + " [" + std::to_string(r.first) + ", " + std::to_string(r.second) + ")";
      };
      const std::string how =
          a == b ? " are identical"
                 : " overlap in samples [" + std::to_string(lo) + ", " + std::to_string(hi) + ")";
      return fail(ErrorCode::invalid_argument, what,
                  "%s and %s%s: each pose needs its own samples (one segment per pose, in the "
                  "order of the poses)",
                  name(j).c_str(), name(k).c_str(), how.c_str());
    }
  }
  return {};
}

Status check_given_segments(const Recording& rec, const std::vector<SampleRange>& segments,
                            const std::vector<CanonicalPose>& poses, const char* what,
                            SegmentLabel label) {
  if (segments.size() != poses.size())
    return fail(ErrorCode::invalid_argument, what, "need %zu segments (%s), got %zu", poses.size(),
                pose_list(poses).c_str(), segments.size());
  for (std::size_t j = 0; j < segments.size(); ++j) {
    const auto [b, e] = segments[j];
    if (b >= e || e > rec.size()) {
      const std::string seg = label == SegmentLabel::pose
                                  ? std::string("segment of pose ") + to_string(poses[j])
                                  : "segment " + std::to_string(j + 1);
      return fail(ErrorCode::out_of_range, what, "%s [%zu, %zu) is empty or past the %zu samples",
                  seg.c_str(), b, e, rec.size());
    }
  }
  std::vector<const char*> names;
  for (CanonicalPose p : poses) names.push_back(to_string(p));
  return check_disjoint_named(segments, what, names);
}

Result<NamedDetection> detect_named_intervals(const Recording& rec, const StillOptions& still) {
  auto det = detect_still(rec, still);
  if (!det) return det.error();
  NamedDetection out;
  out.detection = std::move(det).value();
  out.zero = pose_reference_zero(out.detection.intervals);
  for (const auto& iv : out.detection.intervals)
    out.intervals.push_back({nearest_canonical_pose(iv.accel_mean - out.zero), {iv.begin, iv.end}});
  return out;
}

Result<PoseSegments> pose_segments(const Recording& rec, const std::vector<SampleRange>& given,
                                   const StillOptions& still,
                                   const std::vector<CanonicalPose>& poses, const char* what,
                                   SegmentLabel label, const SegmentPicker& pick) {
  PoseSegments out;
  if (!given.empty()) {
    if (auto st = check_given_segments(rec, given, poses, what, label); !st) return st.error();
    out.segments = given;
    return out;
  }
  auto nd = detect_named_intervals(rec, still);
  if (!nd) return nd.error();
  auto picked = pick(*nd);
  if (!picked) return picked.error();
  out.segments = std::move(picked).value();
  out.detection = std::move(nd->detection);
  return out;
}

void append_rejected(std::ostream& os, const StillDetection& det, const char* sep) {
  if (!det.rejected.empty())
    os << "; rejected " << det.rejected.size() << " interval(s)" << sep << det.rejected[0].reason;
}

void append_threshold(std::ostream& os, const StillDetection& det, const char* label) {
  os << " (" << label << " " << fmt_num(det.accel_threshold, 3) << ", " << det.threshold_source
     << ")";
}

void append_zero_note(std::ostream& os, const Vec3& zero) {
  if (zero.norm() > 0.0)
    os << "; the poses are named as seen from " << fmt_vec(zero)
       << ", the zero estimated from the readings, not from the raw origin: the readings carry a "
          "zero offset of several g (raw unsigned counts?)";
}

Result<std::vector<BlockStats>> pose_raw_stats(const Recording& rec,
                                               const std::vector<SampleRange>& segments,
                                               const std::vector<CanonicalPose>& poses,
                                               double min_pose_s,
                                               std::vector<std::string>& warnings) {
  std::vector<BlockStats> out;
  for (std::size_t j = 0; j < segments.size(); ++j) {
    const auto [b, e] = segments[j];
    auto s = block_stats(rec.accel, b, e);
    if (!s) return s.error();
    out.push_back(*s);
    const double dur = rec.t_s[e - 1] - rec.t_s[b];
    if (dur < min_pose_s)
      warnings.push_back(std::string("pose ") + to_string(poses[j]) + " was held still for only " +
                         fmt_num(dur, 3) + " s (recommended >= " + fmt_num(min_pose_s, 3) + " s)");
  }
  return out;
}

std::vector<BlockStats> pose_calibrated_stats(const Recording& rec,
                                              const std::vector<SampleRange>& segments,
                                              const TriadCalibration& calibration) {
  std::vector<BlockStats> out;
  for (const auto& [b, e] : segments) {
    RunningStats acc;
    for (std::size_t i = b; i < e; ++i) acc.push(calibration.apply(rec.accel[i]));
    out.push_back(acc.stats());
  }
  return out;
}

}  // namespace imucal::detail
