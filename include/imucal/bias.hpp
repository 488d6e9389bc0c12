/// @file bias.hpp
/// @brief Bias (zero-offset) estimation of a triad from still data.
#pragma once

#include <array>

#include "imucal/result.hpp"
#include "imucal/statistics.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// A bias estimate with its standard uncertainty per axis (propagated from the
/// type-A uncertainties of the input means; zero when plain means were given).
struct BiasEstimate {
  Vec3 bias = Vec3::Zero();  ///< raw units
  Vec3 u = Vec3::Zero();     ///< standard uncertainty of `bias`, raw units
};

/// Bias from one still block whose true reading is known:
/// `bias = mean - expected` (e.g. expected = (0, 0, 1 g) lying flat, +Z up;
/// a gyroscope at rest: expected = 0). u = u_A of the block.
Result<BiasEstimate> bias_from_still(const BlockStats& block, const Vec3& expected);

/// The 3-pose rule of the table method: given the mean readings of the poses
/// +X up, +Y up, +Z up (in that order), each axis's bias is the mean of its
/// readings in the two poses where it is horizontal:
/// `b_x = (m_Y.x + m_Z.x) / 2`, `b_y = (m_X.y + m_Z.y) / 2`, `b_z = (m_X.z + m_Y.z) / 2`.
/// @note Biased by axis skew and mounting tilt: an axis tilted by a small angle
///       e toward the up direction reads b + g*sin(e) in that pose, so the
///       estimate carries g*sin(e)/2 per tilted pose. The six-position estimate
///       cancels this because opposite poses see +g*sin(e) and -g*sin(e).
Result<BiasEstimate> bias_three_pose(const std::array<Vec3, 3>& pose_means);
/// As above from block statistics (propagates u_A: u = sqrt(u1^2 + u2^2) / 2).
Result<BiasEstimate> bias_three_pose(const std::array<BlockStats, 3>& poses);

/// Bias from six opposite poses, in the order +X, -X, +Y, -Y, +Z, -Z up:
/// per axis `b = (m_plus + m_minus) / 2` using that axis's own readings in its
/// up and down poses. Skew and scale errors cancel to first order.
Result<BiasEstimate> bias_six_position(const std::array<Vec3, 6>& pose_means);
/// As above from block statistics (propagates u_A).
Result<BiasEstimate> bias_six_position(const std::array<BlockStats, 6>& poses);

}  // namespace imucal
