/// @file statistics.hpp
/// @brief Per-axis statistics of a block of 3-axis samples, with the type-A
///        standard uncertainty of the mean (GUM, JCGM 100:2008, 4.2).
#pragma once

#include <cstddef>
#include <vector>

#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// Statistics of one block, per axis (x, y, z in the vector components).
struct BlockStats {
  std::size_t count = 0;     ///< number of samples n
  Vec3 mean = Vec3::Zero();  ///< arithmetic mean
  Vec3 min = Vec3::Zero();   ///< smallest value
  Vec3 max = Vec3::Zero();   ///< largest value
  Vec3 std = Vec3::Zero();   ///< sample standard deviation s (divides by n - 1)
  Vec3 u_a = Vec3::Zero();   ///< type-A standard uncertainty of the mean, s / sqrt(n)

  /// Expanded uncertainty k * u_A (k = 2: ~95 %, k = 3: ~99.7 % for normal data).
  Vec3 expanded(double k) const { return k * u_a; }
  Vec3 u_a2() const { return expanded(2.0); }  ///< 2 u_A
  Vec3 u_a3() const { return expanded(3.0); }  ///< 3 u_A
  /// max - min per axis.
  Vec3 range() const { return max - min; }
};

/// Streaming statistics (Welford's update, Chan et al.'s merge): push samples
/// one at a time in O(1) memory. `block_stats()` of a vector gives the same
/// result bit for bit because it runs this accumulator.
class RunningStats {
 public:
  /// Adds one sample. Non-finite samples are the caller's to reject: they make
  /// the statistics non-finite, as do finite samples so large that the mean
  /// or the sum of squared deviations overflows (see finite()).
  void push(const Vec3& x) noexcept;
  /// Merges another accumulator (as if its samples had been pushed here).
  void merge(const RunningStats& other) noexcept;
  /// Forgets all samples.
  void reset() noexcept { *this = RunningStats(); }

  std::size_t count() const noexcept { return n_; }  ///< samples pushed
  /// @return whether mean and variance are finite numbers; false from the
  ///         sample on that overflowed them (or was not finite).
  bool finite() const noexcept { return first_bad_ == 0; }
  /// @return the 0-based position, among the samples pushed, of the sample
  ///         after which the statistics stopped being finite; count() when
  ///         they are finite.
  std::size_t first_non_finite() const noexcept { return first_bad_ == 0 ? n_ : first_bad_ - 1; }
  const Vec3& mean() const noexcept { return mean_; }  ///< mean so far
  /// Sample variance (n - 1); zero for fewer than 2 samples.
  Vec3 variance() const noexcept;
  /// The statistics so far (std and u_A are 0 for fewer than 2 samples).
  BlockStats stats() const noexcept;

 private:
  std::size_t n_ = 0;
  Vec3 mean_ = Vec3::Zero();
  Vec3 m2_ = Vec3::Zero();
  Vec3 min_ = Vec3::Zero();
  Vec3 max_ = Vec3::Zero();
  std::size_t first_bad_ = 0;  // 1-based sample that made the statistics non-finite, 0: none
};

/// Statistics of samples [begin, end) of `samples`. Fails on an empty range,
/// a range past the end, a non-finite sample, or samples so large that the
/// mean or variance would overflow (the message names the sample's index):
/// never a NaN or infinite statistic.
Result<BlockStats> block_stats(const std::vector<Vec3>& samples, std::size_t begin,
                               std::size_t end);
/// Statistics of all of `samples`.
Result<BlockStats> block_stats(const std::vector<Vec3>& samples);

}  // namespace imucal
