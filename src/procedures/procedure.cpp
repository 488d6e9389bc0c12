#include "imucal/procedure.hpp"

#include <sstream>

#include "core/error.hpp"
#include "core/numeric.hpp"
#include "core/raw_gravity.hpp"
#include "imucal/pose.hpp"
#include "procedures/pipeline.hpp"

namespace imucal {

namespace {

constexpr const char* kTable = "table procedure";

/// The table poses in their order.
const std::vector<CanonicalPose>& table_poses() {
  static const std::vector<CanonicalPose> poses = {CanonicalPose::pos_x, CanonicalPose::pos_y,
                                                   CanonicalPose::pos_z};
  return poses;
}

/// Merges consecutive intervals in the same pose (keeping the longest) and requires
/// the three table poses in order; the message names what was found.
Result<std::vector<SampleRange>> pick_table_segments(const detail::NamedDetection& nd) {
  std::vector<detail::NamedInterval> poses;
  for (const auto& iv : nd.intervals) {
    if (!poses.empty() && poses.back().pose == iv.pose) {
      auto& l = poses.back().range;
      if (iv.range.second - iv.range.first > l.second - l.first) l = iv.range;
    } else {
      poses.push_back(iv);
    }
  }
  const auto& want = table_poses();
  bool match = poses.size() == want.size();
  for (std::size_t j = 0; match && j < want.size(); ++j) match = poses[j].pose == want[j];
  if (!match) {
    const StillDetection& det = nd.detection;
    std::ostringstream os;
    os << kTable << ": need the 3 poses +X up, +Y up, +Z up in that order; found "
       << det.intervals.size() << " still interval(s) in " << poses.size() << " pose(s)";
    os.precision(4);
    for (std::size_t i = 0; i < det.intervals.size(); ++i) {
      const auto& iv = det.intervals[i];
      os << (i ? ", " : ": ") << to_string(nd.intervals[i].pose) << " (" << iv.t_begin_s << "-"
         << iv.t_end_s << " s)";
    }
    detail::append_rejected(os, det, ": ");
    detail::append_threshold(os, det, "threshold");
    detail::append_zero_note(os, nd.zero);
    return make_error(ErrorCode::degenerate, os.str());
  }
  std::vector<SampleRange> out;
  for (const auto& p : poses) out.push_back(p.range);
  return out;
}

}  // namespace

Status check_segments_disjoint(const std::vector<SampleRange>& segments, const char* what,
                               const char* (*pose_name)(int)) {
  std::vector<const char*> names;
  if (pose_name)
    for (std::size_t i = 0; i < segments.size(); ++i)
      names.push_back(pose_name(static_cast<int>(i)));
  return detail::check_disjoint_named(segments, what, names);
}

Result<TableProcedureResult> run_table_procedure(const Recording& rec,
                                                 const TableProcedureOptions& opt) {
  if (auto st = rec.validate(); !st) return st.error();
  TableProcedureResult out;
  const auto& poses = table_poses();

  auto ps = detail::pose_segments(rec, opt.segments, opt.still, poses, kTable,
                                  detail::SegmentLabel::number, pick_table_segments);
  if (!ps) return ps.error();
  const std::vector<SampleRange>& segments = ps->segments;
  out.detection = std::move(ps->detection);
  for (std::size_t j = 0; j < 3; ++j) out.segments[j] = segments[j];

  auto raw = detail::pose_raw_stats(rec, segments, poses, opt.min_pose_s, out.warnings);
  if (!raw) return raw.error();
  std::vector<Vec3> means;
  for (std::size_t j = 0; j < 3; ++j) {
    out.raw_stats[j] = (*raw)[j];
    means.push_back((*raw)[j].mean);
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
  auto r = opt.bias ? calibrate_gram_schmidt(out.raw_stats, out.bias, opt.method)
                    : calibrate_gram_schmidt(out.raw_stats, opt.method);
  if (!r) return r.error();
  out.result = std::move(r).value();
  out.quality =
      compute_quality(means, out.result.calibration, opt.method.gravity, out.input_gravity);
  out.warnings.insert(out.warnings.end(), out.quality.warnings.begin(), out.quality.warnings.end());

  const auto cal = detail::pose_calibrated_stats(rec, segments, out.result.calibration);
  for (std::size_t j = 0; j < 3; ++j) out.calibrated_stats[j] = cal[j];
  return out;
}

}  // namespace imucal
