#include "imucal/statistics.hpp"

#include <cmath>

#include "core/numeric.hpp"

namespace imucal {

void RunningStats::push(const Vec3& x) noexcept {
  if (n_ == 0) {
    min_ = x;
    max_ = x;
  } else {
    min_ = min_.cwiseMin(x);
    max_ = max_.cwiseMax(x);
  }
  ++n_;
  const Vec3 delta = x - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_ += delta.cwiseProduct(x - mean_);
  if (first_bad_ == 0 && !(mean_.allFinite() && m2_.allFinite())) first_bad_ = n_;
}

void RunningStats::merge(const RunningStats& o) noexcept {
  if (o.n_ == 0) return;
  if (n_ == 0) {
    *this = o;
    return;
  }
  const double na = static_cast<double>(n_), nb = static_cast<double>(o.n_);
  const double n = na + nb;
  const Vec3 delta = o.mean_ - mean_;
  mean_ += delta * (nb / n);
  m2_ += o.m2_ + delta.cwiseProduct(delta) * (na * nb / n);
  min_ = min_.cwiseMin(o.min_);
  max_ = max_.cwiseMax(o.max_);
  if (first_bad_ == 0 && o.first_bad_ != 0) first_bad_ = n_ + o.first_bad_;
  n_ += o.n_;
  if (first_bad_ == 0 && !(mean_.allFinite() && m2_.allFinite())) first_bad_ = n_;
}

Vec3 RunningStats::variance() const noexcept {
  if (n_ < 2) return Vec3::Zero();
  return m2_ / static_cast<double>(n_ - 1);
}

BlockStats RunningStats::stats() const noexcept {
  BlockStats s;
  s.count = n_;
  s.mean = mean_;
  s.min = min_;
  s.max = max_;
  s.std = variance().cwiseSqrt();
  s.u_a = n_ > 0 ? Vec3(s.std / std::sqrt(static_cast<double>(n_))) : Vec3::Zero();
  return s;
}

Result<BlockStats> block_stats(const std::vector<Vec3>& samples, std::size_t begin,
                               std::size_t end) {
  if (begin >= end)
    return make_error(
        ErrorCode::invalid_argument,
        "block_stats: empty block [" + std::to_string(begin) + ", " + std::to_string(end) + ")");
  if (end > samples.size())
    return make_error(ErrorCode::out_of_range, "block_stats: block end " + std::to_string(end) +
                                                   " is past the " +
                                                   std::to_string(samples.size()) + " samples");
  RunningStats acc;
  for (std::size_t i = begin; i < end; ++i) {
    if (!samples[i].allFinite())
      return make_error(ErrorCode::invalid_argument, "block_stats: sample " + std::to_string(i) +
                                                         " is not finite " +
                                                         detail::fmt_vec(samples[i]));
    acc.push(samples[i]);
    if (!acc.finite())
      return make_error(ErrorCode::invalid_argument,
                        "block_stats: sample " + std::to_string(i) + " " +
                            detail::fmt_vec(samples[i]) +
                            ": the mean or the variance overflows a double (values too large to "
                            "average; rescale them)");
  }
  return acc.stats();
}

Result<BlockStats> block_stats(const std::vector<Vec3>& samples) {
  return block_stats(samples, 0, samples.size());
}

}  // namespace imucal
