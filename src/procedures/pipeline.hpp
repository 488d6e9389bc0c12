/// @file procedures/pipeline.hpp
/// @brief Private: the shared skeleton of the recording-to-calibration pipelines
///        (run_table_procedure(), run_six_position_procedure()).
///
/// Every pipeline runs the same steps: take the pose segments given by hand
/// (check_given_segments()) or detect the still intervals and name each after its
/// nearest pose (detect_named_intervals()); pick the samples of each pose (the
/// pipeline's own rule); take the raw statistics of each pose and warn about short
/// poses (pose_raw_stats()); run the method; take the calibrated statistics of each
/// pose (pose_calibrated_stats()). The messages name the pipeline (`what`).
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/pose.hpp"
#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/statistics.hpp"
#include "imucal/still.hpp"

namespace imucal::detail {

/// How a segment given by hand is named in the "empty or past the end" message.
enum class SegmentLabel {
  number,  ///< "segment 2"
  pose,    ///< "segment of pose -X up"
};

/// The poses of a pipeline in their order, e.g. "+X, +Y, +Z up".
/// @param poses the poses
/// @return the axes of the poses, comma separated, then " up"
std::string pose_list(const std::vector<CanonicalPose>& poses);

/// check_segments_disjoint() with the segments' pose names given as a list.
/// @param segments the segments
/// @param what the pipeline, for the message
/// @param names the name of segment i's pose (none for i past the list)
/// @return success, or ErrorCode::invalid_argument naming both segments
Status check_disjoint_named(const std::vector<SampleRange>& segments, const char* what,
                            const std::vector<const char*>& names);

/// Checks the segments given by hand: one per pose, each non-empty inside the
/// recording, no two sharing samples (check_segments_disjoint()).
/// @param rec the recording
/// @param segments the segments, in the order of `poses`
/// @param poses the pipeline's poses
/// @param what the pipeline, for the messages ("table procedure")
/// @param label how the range message names a segment
/// @return success, or ErrorCode::invalid_argument (count, overlap) /
///         ErrorCode::out_of_range (empty, past the end)
Status check_given_segments(const Recording& rec, const std::vector<SampleRange>& segments,
                            const std::vector<CanonicalPose>& poses, const char* what,
                            SegmentLabel label);

/// A still interval and the pose it is nearest to.
struct NamedInterval {
  CanonicalPose pose = CanonicalPose::pos_z;  ///< nearest pose, seen from `zero`
  SampleRange range{};                        ///< its samples
};

/// The still detection of a pipeline and the pose of each interval.
struct NamedDetection {
  StillDetection detection;              ///< what detect_still() found
  Vec3 zero = Vec3::Zero();              ///< pose_reference_zero() of the intervals
  std::vector<NamedInterval> intervals;  ///< in time order, one per detected interval
};

/// Runs detect_still() and names each interval after the canonical pose nearest to
/// its mean seen from the sensor's zero (pose_reference_zero(): not the raw origin
/// when a zero offset of several g dominates, as with raw unsigned counts).
/// @param rec the recording
/// @param still the detection options
/// @return the named detection, or detect_still()'s error
Result<NamedDetection> detect_named_intervals(const Recording& rec, const StillOptions& still);

/// A pipeline's rule picking each pose's samples from the named still intervals
/// (one segment per pose, in the pipeline's order), or the error naming what was found.
using SegmentPicker = std::function<Result<std::vector<SampleRange>>(const NamedDetection&)>;

/// The samples of each pose and the detection they came from.
struct PoseSegments {
  std::vector<SampleRange> segments;        ///< one per pose, in the pipeline's order
  std::optional<StillDetection> detection;  ///< the still detection, when it ran
};

/// The first step of every pipeline: the segments given by hand
/// (check_given_segments()), or else detect_named_intervals() and the pipeline's
/// picker.
/// @param rec the recording
/// @param given the segments given by hand; empty = detect
/// @param still the detection options
/// @param poses the pipeline's poses
/// @param what the pipeline, for the messages
/// @param label how a given segment is named in the range message
/// @param pick the pipeline's rule for detected intervals
/// @return the segments, or the first error
Result<PoseSegments> pose_segments(const Recording& rec, const std::vector<SampleRange>& given,
                                   const StillOptions& still,
                                   const std::vector<CanonicalPose>& poses, const char* what,
                                   SegmentLabel label, const SegmentPicker& pick);

/// Appends to a "pose not found" message what the detection rejected: "; rejected
/// N interval(s)<sep><the first reason>", nothing when none was rejected.
/// @param os the message
/// @param det the detection
/// @param sep what goes between the count and the first reason
void append_rejected(std::ostream& os, const StillDetection& det, const char* sep);

/// Appends " (<label> <threshold>, <source>)".
/// @param os the message
/// @param det the detection
/// @param label e.g. "threshold"
void append_threshold(std::ostream& os, const StillDetection& det, const char* label);

/// Appends the note that the poses are named from the estimated zero, when `zero`
/// is not the origin.
/// @param os the message
/// @param zero the zero the poses were named from
void append_zero_note(std::ostream& os, const Vec3& zero);

/// Raw accelerometer statistics of each pose, and a warning for each pose held
/// still for less than `min_pose_s` ("pose +X up was held still for only ...").
/// @param rec the recording
/// @param segments the samples of each pose
/// @param poses the pose of each segment
/// @param min_pose_s the recommended still time, seconds
/// @param warnings where the warnings go (appended)
/// @return the statistics in segment order, or block_stats()'s error
Result<std::vector<BlockStats>> pose_raw_stats(const Recording& rec,
                                               const std::vector<SampleRange>& segments,
                                               const std::vector<CanonicalPose>& poses,
                                               double min_pose_s,
                                               std::vector<std::string>& warnings);

/// Statistics of each pose's accelerometer samples after a calibration.
/// @param rec the recording
/// @param segments the samples of each pose
/// @param calibration the calibration to apply
/// @return the statistics in segment order
std::vector<BlockStats> pose_calibrated_stats(const Recording& rec,
                                              const std::vector<SampleRange>& segments,
                                              const TriadCalibration& calibration);

}  // namespace imucal::detail
