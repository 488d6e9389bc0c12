/// @file procedure.hpp
/// @brief Calibration procedures run end to end on a recording: find the still
///        poses, take their statistics, pick the bias, run the method: the
///        table (Gram–Schmidt 3-pose) and the six-position procedures.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "imucal/bias.hpp"
#include "imucal/gram_schmidt.hpp"
#include "imucal/quality.hpp"
#include "imucal/recording.hpp"
#include "imucal/result.hpp"
#include "imucal/six_position.hpp"
#include "imucal/statistics.hpp"
#include "imucal/still.hpp"

namespace imucal {

/// Options of the table procedure (Gram–Schmidt 3-pose) on a recording.
struct TableProcedureOptions {
  GramSchmidtOptions method;  ///< gravity, units and acceptance limits
  StillOptions still;         ///< still detection (ignored with explicit segments)
  /// Bias in raw units; empty = the 3-pose rule (bias_three_pose()).
  std::optional<Vec3> bias;
  /// Standard uncertainty of a given `bias`, raw units (propagated into the
  /// result's uncertainty, independent of the pose means); ignored without `bias`.
  Vec3 bias_u = Vec3::Zero();
  /// The three pose segments (+X, +Y, +Z up) as sample ranges; empty = detect.
  std::vector<SampleRange> segments;
  /// A pose held still for less than this is reported in `warnings`, seconds.
  double min_pose_s = 5.0;
};

/// Result of the table procedure.
struct TableProcedureResult {
  /// The calibration and its figures, with the uncertainties propagated from
  /// the poses' u_A and the bias's u (has_uncertainty is true).
  GramSchmidtResult result;
  BiasEstimate bias;                             ///< the bias used and its uncertainty
  std::string bias_source;                       ///< "given" or "3-pose rule"
  double input_gravity = 1.0;                    ///< gravity in raw units used by the checks
  std::array<SampleRange, 3> segments{};         ///< the samples of each pose
  std::array<BlockStats, 3> raw_stats{};         ///< raw accelerometer statistics per pose
  std::array<BlockStats, 3> calibrated_stats{};  ///< calibrated statistics per pose
  std::optional<StillDetection> detection;       ///< the still detection, when it ran
  /// Residuals |S (m_j - b)| - gravity of the three pose means, and before
  /// calibration |m_j| - input_gravity (compute_quality()); its warnings
  /// (input already calibrated) are repeated in `warnings`.
  CalibrationQuality quality;
  std::vector<std::string> warnings;  ///< short poses, input already calibrated and the like
};

/// Runs the Gram–Schmidt table procedure on a recording holding the poses
/// +X up, +Y up, +Z up in that order with motion between them. Still intervals
/// are found with detect_still() (or taken from options.segments); consecutive
/// intervals in the same pose are one pose (the longest is used). Fails, naming
/// what was found, when the recording does not hold exactly these three poses
/// in order.
Result<TableProcedureResult> run_table_procedure(const Recording& recording,
                                                 const TableProcedureOptions& options = {});

/// Checks that pose segments given by hand do not share samples: two
/// segments that overlap (or are identical) would give two poses the same
/// readings, which the method would then misreport (as a magnitude or a
/// direction problem).
/// @param segments the segments, one per pose, in the method's pose order
/// @param what the procedure, for the message ("table procedure")
/// @param pose_name the name of pose i (e.g. gram_schmidt_pose_name()), or null
/// @return success, or ErrorCode::invalid_argument naming both segments (1-based,
///         with their poses and sample ranges) and the shared samples
Status check_segments_disjoint(const std::vector<SampleRange>& segments, const char* what,
                               const char* (*pose_name)(int));

/// Options of the six-position procedure on a recording.
struct SixPositionProcedureOptions {
  /// Gravity, limits and bias rule of the calibration.
  SixPositionOptions method;
  /// Still detection (ignored with explicit segments).
  StillOptions still;
  /// The six pose segments as sample ranges in the order +X, -X, +Y, -Y,
  /// +Z, -Z up; empty = detect them.
  std::vector<SampleRange> segments;
  /// A pose held still for less than this is reported in `warnings`, seconds.
  double min_pose_s = 5.0;
};

/// Result of the six-position procedure.
struct SixPositionProcedureResult {
  /// The closed-form calibration from the pose statistics (with uncertainties).
  SixPositionResult result;
  /// The least-squares fit on the same pose statistics.
  SixPositionLsResult least_squares;
  /// The samples used for each pose, order +X, -X, +Y, -Y, +Z, -Z up.
  std::array<SampleRange, kSixPositionPoses> segments{};
  /// Raw accelerometer statistics of each pose.
  std::array<BlockStats, kSixPositionPoses> raw_stats{};
  /// Calibrated (result.calibration) accelerometer statistics of each pose.
  std::array<BlockStats, kSixPositionPoses> calibrated_stats{};
  /// Still intervals assigned to each pose (1 with explicit segments).
  std::array<std::size_t, kSixPositionPoses> intervals_per_pose{};
  /// The still detection, when it ran.
  std::optional<StillDetection> detection;
  /// Short poses, poses seen more than once, and the like (the calibration's
  /// own warnings are in result.warnings).
  std::vector<std::string> warnings;
};

/// Runs the six-position calibration on a recording. Still intervals are
/// found with detect_still() (or taken from options.segments, in pose
/// order); each detected interval is assigned to the canonical pose nearest
/// to its raw accelerometer mean (nearest_six_position_pose(), so the raw
/// bias must be well below g / 2), in any order, and the longest interval of
/// each pose is used. Then calibrate_six_position() and
/// calibrate_six_position_least_squares() run on the pose statistics.
/// @param recording the samples; must pass Recording::validate()
/// @param options calibration, detection and segment options
/// @return the result; an ErrorCode::degenerate error naming the poses found
///         and missing and the number of intervals found vs needed when a
///         pose has no still interval; ErrorCode::invalid_argument /
///         out_of_range for bad segments; or the calibration's error
Result<SixPositionProcedureResult> run_six_position_procedure(
    const Recording& recording, const SixPositionProcedureOptions& options = {});

}  // namespace imucal
