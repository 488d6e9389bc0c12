#include "imucal/bias.hpp"

#include <cmath>

#include "core/numeric.hpp"

namespace imucal {

namespace {

const char* const kThreePoseNames[3] = {"+X up", "+Y up", "+Z up"};
const char* const kSixPoseNames[6] = {"+X up", "-X up", "+Y up", "-Y up", "+Z up", "-Z up"};

template <std::size_t N>
Status check_finite(const std::array<Vec3, N>& means, const char* const (&names)[N],
                    const char* fn) {
  for (std::size_t j = 0; j < N; ++j)
    if (!means[j].allFinite())
      return make_error(ErrorCode::invalid_argument, std::string(fn) + ": mean of pose " +
                                                         names[j] + " is not finite " +
                                                         detail::fmt_vec(means[j]));
  return {};
}

template <std::size_t N>
Status check_blocks(const std::array<BlockStats, N>& blocks, const char* const (&names)[N],
                    const char* fn) {
  for (std::size_t j = 0; j < N; ++j)
    if (blocks[j].count == 0)
      return make_error(ErrorCode::invalid_argument,
                        std::string(fn) + ": pose " + names[j] + " has no samples");
  return {};
}

}  // namespace

Result<BiasEstimate> bias_from_still(const BlockStats& block, const Vec3& expected) {
  if (block.count == 0)
    return make_error(ErrorCode::invalid_argument, "bias_from_still: the block has no samples");
  if (!block.mean.allFinite() || !expected.allFinite())
    return make_error(ErrorCode::invalid_argument,
                      "bias_from_still: block mean or expected reading is not finite");
  return BiasEstimate{block.mean - expected, block.u_a};
}

Result<BiasEstimate> bias_three_pose(const std::array<Vec3, 3>& m) {
  if (auto st = check_finite(m, kThreePoseNames, "bias_three_pose"); !st) return st.error();
  BiasEstimate e;
  e.bias.x() = 0.5 * (m[1].x() + m[2].x());
  e.bias.y() = 0.5 * (m[0].y() + m[2].y());
  e.bias.z() = 0.5 * (m[0].z() + m[1].z());
  return e;
}

Result<BiasEstimate> bias_three_pose(const std::array<BlockStats, 3>& p) {
  if (auto st = check_blocks(p, kThreePoseNames, "bias_three_pose"); !st) return st.error();
  auto r = bias_three_pose(std::array<Vec3, 3>{p[0].mean, p[1].mean, p[2].mean});
  if (!r) return r;
  const auto h = [](double a, double b) { return 0.5 * std::hypot(a, b); };
  r->u = Vec3(h(p[1].u_a.x(), p[2].u_a.x()), h(p[0].u_a.y(), p[2].u_a.y()),
              h(p[0].u_a.z(), p[1].u_a.z()));
  return r;
}

Result<BiasEstimate> bias_six_position(const std::array<Vec3, 6>& m) {
  if (auto st = check_finite(m, kSixPoseNames, "bias_six_position"); !st) return st.error();
  BiasEstimate e;
  for (int axis = 0; axis < 3; ++axis)
    e.bias(axis) = 0.5 * (m[2 * axis](axis) + m[2 * axis + 1](axis));
  return e;
}

Result<BiasEstimate> bias_six_position(const std::array<BlockStats, 6>& p) {
  if (auto st = check_blocks(p, kSixPoseNames, "bias_six_position"); !st) return st.error();
  std::array<Vec3, 6> m;
  for (std::size_t j = 0; j < 6; ++j) m[j] = p[j].mean;
  auto r = bias_six_position(m);
  if (!r) return r;
  for (int axis = 0; axis < 3; ++axis)
    r->u(axis) = 0.5 * std::hypot(p[2 * axis].u_a(axis), p[2 * axis + 1].u_a(axis));
  return r;
}

}  // namespace imucal
