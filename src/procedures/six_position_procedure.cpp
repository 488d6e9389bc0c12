// The six-position recording pipeline (procedure.hpp); the method itself is in
// methods/six_position.cpp.
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/numeric.hpp"
#include "imucal/pose.hpp"
#include "imucal/procedure.hpp"
#include "procedures/pipeline.hpp"

namespace imucal {

namespace {

constexpr std::size_t kN = kSixPositionPoses;
constexpr const char* kSix = "six-position procedure";

/// The six poses in the method's order (+X, -X, +Y, -Y, +Z, -Z up: CanonicalPose's).
const std::vector<CanonicalPose>& six_poses() {
  static const std::vector<CanonicalPose> poses = [] {
    std::vector<CanonicalPose> p;
    for (std::size_t j = 0; j < kN; ++j) p.push_back(static_cast<CanonicalPose>(j));
    return p;
  }();
  return poses;
}

/// Assigns each detected interval to its pose (any order), keeps the longest of
/// each, counts them, and warns about poses seen more than once; the message names
/// the poses found and missing when one has no interval.
Result<std::vector<SampleRange>> pick_six_segments(const Recording& rec,
                                                   const detail::NamedDetection& nd,
                                                   SixPositionProcedureResult& out) {
  std::array<std::optional<SampleRange>, kN> longest;
  for (const auto& iv : nd.intervals) {
    const auto j = static_cast<std::size_t>(iv.pose);
    ++out.intervals_per_pose[j];
    const SampleRange& r = iv.range;
    if (!longest[j] || r.second - r.first > longest[j]->second - longest[j]->first) longest[j] = r;
  }
  std::vector<std::size_t> missing;
  for (std::size_t j = 0; j < kN; ++j)
    if (!longest[j]) missing.push_back(j);
  if (!missing.empty()) {
    const StillDetection& det = nd.detection;
    std::ostringstream os;
    os << kSix << ": need a still interval in each of the 6 poses ("
       << detail::pose_list(six_poses()) << "); found " << det.intervals.size()
       << " still interval(s), need at least " << kN << " (one per pose), covering "
       << (kN - missing.size()) << " pose(s)";
    bool first = true;
    for (std::size_t j = 0; j < kN; ++j) {
      if (!longest[j]) continue;
      os << (first ? ": " : ", ") << six_position_pose_name(j) << " (" << out.intervals_per_pose[j]
         << ")";
      first = false;
    }
    os << "; missing:";
    for (std::size_t k = 0; k < missing.size(); ++k)
      os << (k ? ", " : " ") << six_position_pose_name(missing[k]);
    detail::append_rejected(os, det, ", the first: ");
    detail::append_threshold(os, det, "accel threshold");
    detail::append_zero_note(os, nd.zero);
    return make_error(ErrorCode::degenerate, os.str());
  }
  std::vector<SampleRange> segments;
  for (std::size_t j = 0; j < kN; ++j) {
    segments.push_back(*longest[j]);
    if (out.intervals_per_pose[j] > 1) {
      const auto [b, e] = segments[j];
      out.warnings.push_back(std::string("pose ") + six_position_pose_name(j) + ": " +
                             std::to_string(out.intervals_per_pose[j]) +
                             " still intervals; the longest (" +
                             detail::fmt_num(rec.t_s[e - 1] - rec.t_s[b], 4) +
                             " s from t = " + detail::fmt_num(rec.t_s[b], 6) + " s) is used");
    }
  }
  return segments;
}

}  // namespace

Result<SixPositionProcedureResult> run_six_position_procedure(
    const Recording& rec, const SixPositionProcedureOptions& opt) {
  if (auto st = rec.validate(); !st) return st.error();
  if (!(opt.min_pose_s >= 0.0) || !std::isfinite(opt.min_pose_s))
    return detail::fail(ErrorCode::invalid_argument, kSix, "min_pose_s must be >= 0, got %s",
                        detail::fmt_num(opt.min_pose_s).c_str());
  SixPositionProcedureResult out;
  const auto& poses = six_poses();

  auto ps = detail::pose_segments(
      rec, opt.segments, opt.still, poses, kSix, detail::SegmentLabel::pose,
      [&](const detail::NamedDetection& nd) { return pick_six_segments(rec, nd, out); });
  if (!ps) return ps.error();
  const std::vector<SampleRange>& segments = ps->segments;
  out.detection = std::move(ps->detection);
  if (!out.detection) out.intervals_per_pose.fill(1);  // one given segment per pose
  for (std::size_t j = 0; j < kN; ++j) out.segments[j] = segments[j];

  auto raw = detail::pose_raw_stats(rec, segments, poses, opt.min_pose_s, out.warnings);
  if (!raw) return raw.error();
  for (std::size_t j = 0; j < kN; ++j) out.raw_stats[j] = (*raw)[j];

  auto r = calibrate_six_position(out.raw_stats, opt.method);
  if (!r) return r.error();
  out.result = std::move(r).value();
  auto ls = calibrate_six_position_least_squares(out.raw_stats, opt.method);
  if (!ls) return ls.error();
  out.least_squares = std::move(ls).value();

  const auto cal = detail::pose_calibrated_stats(rec, segments, out.result.calibration);
  for (std::size_t j = 0; j < kN; ++j) out.calibrated_stats[j] = cal[j];
  return out;
}

}  // namespace imucal
