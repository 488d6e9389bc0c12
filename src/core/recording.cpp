#include "imucal/recording.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace imucal {

namespace {

std::string vec_str(const Vec3& v) {
  std::ostringstream os;
  os.precision(17);
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

Status check_column(const std::vector<Vec3>& col, const char* name, std::size_t n) {
  if (col.empty()) return {};
  if (col.size() != n)
    return make_error(ErrorCode::invalid_argument, std::string("recording: channel '") + name +
                                                       "' has " + std::to_string(col.size()) +
                                                       " samples, timestamps have " +
                                                       std::to_string(n));
  for (std::size_t i = 0; i < n; ++i)
    if (!col[i].allFinite())
      return make_error(ErrorCode::invalid_argument, std::string("recording: sample ") +
                                                         std::to_string(i) + ": channel '" + name +
                                                         "' is not finite " + vec_str(col[i]));
  return {};
}

}  // namespace

Sample Recording::sample(std::size_t i) const {
  Sample s;
  s.t_s = t_s.at(i);
  if (has_accel()) s.accel = accel.at(i);
  if (has_gyro()) s.gyro = gyro.at(i);
  if (has_mag()) s.mag = mag.at(i);
  if (has_temp()) s.temp_C = temp_C.at(i);
  return s;
}

Status Recording::push_back(const Sample& s) {
  const bool first = empty();
  if (!first) {
    const auto mismatch = [&](const char* ch, bool has, bool got) -> Status {
      if (has == got) return {};
      return make_error(ErrorCode::invalid_argument,
                        std::string("recording: sample ") + std::to_string(size()) +
                            (got ? " carries channel '" : " lacks channel '") + ch +
                            (got ? "' that earlier samples lack" : "' that earlier samples carry"));
    };
    if (auto st = mismatch("gyro", has_gyro(), s.gyro.has_value()); !st) return st;
    if (auto st = mismatch("mag", has_mag(), s.mag.has_value()); !st) return st;
    if (auto st = mismatch("temp", has_temp(), s.temp_C.has_value()); !st) return st;
  }
  const bool keep_accel = first || has_accel();  // a recording without accel ignores it
  t_s.push_back(s.t_s);
  if (keep_accel) accel.push_back(s.accel);
  if (s.gyro) gyro.push_back(*s.gyro);
  if (s.mag) mag.push_back(*s.mag);
  if (s.temp_C) temp_C.push_back(*s.temp_C);
  return {};
}

Status Recording::validate() const {
  const std::size_t n = t_s.size();
  if (n > 0 && accel.empty() && gyro.empty() && mag.empty())
    return make_error(ErrorCode::invalid_argument,
                      "recording: no sensor channel (accel, gyro or mag) for the " +
                          std::to_string(n) + " timestamps");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(t_s[i]))
      return make_error(ErrorCode::invalid_argument,
                        "recording: sample " + std::to_string(i) + ": timestamp is not finite");
    if (i > 0 && !(t_s[i] > t_s[i - 1])) {
      std::ostringstream os;
      os.precision(17);
      os << "recording: sample " << i << ": timestamp " << t_s[i]
         << " s does not increase (previous " << t_s[i - 1] << " s)";
      return make_error(ErrorCode::invalid_argument, os.str());
    }
  }
  if (auto st = check_column(accel, "accel", n); !st) return st;
  if (auto st = check_column(gyro, "gyro", n); !st) return st;
  if (auto st = check_column(mag, "mag", n); !st) return st;
  if (!temp_C.empty()) {
    if (temp_C.size() != n)
      return make_error(ErrorCode::invalid_argument,
                        "recording: channel 'temp' has " + std::to_string(temp_C.size()) +
                            " samples, timestamps have " + std::to_string(n));
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(temp_C[i]))
        return make_error(ErrorCode::invalid_argument, "recording: sample " + std::to_string(i) +
                                                           ": channel 'temp' is not finite");
  }
  return {};
}

Recording Recording::slice(std::size_t begin, std::size_t end) const {
  end = std::min(end, size());
  begin = std::min(begin, end);
  Recording r;
  const auto cut = [&](const auto& col, auto& out) {
    if (!col.empty())
      out.assign(col.begin() + static_cast<std::ptrdiff_t>(begin),
                 col.begin() + static_cast<std::ptrdiff_t>(end));
  };
  cut(t_s, r.t_s);
  cut(accel, r.accel);
  cut(gyro, r.gyro);
  cut(mag, r.mag);
  cut(temp_C, r.temp_C);
  return r;
}

Result<TimingReport> Recording::timing(double gap_factor) const {
  if (size() < 2)
    return make_error(ErrorCode::invalid_argument,
                      "recording: timing needs at least 2 samples, got " + std::to_string(size()));
  if (!(gap_factor > 1.0) || !std::isfinite(gap_factor))
    return make_error(ErrorCode::invalid_argument, "recording: gap_factor must be > 1");
  std::vector<double> dt(size() - 1);
  for (std::size_t i = 1; i < size(); ++i) {
    dt[i - 1] = t_s[i] - t_s[i - 1];
    if (!(dt[i - 1] > 0.0) || !std::isfinite(dt[i - 1])) {
      std::ostringstream os;
      os.precision(17);
      os << "recording: sample " << i << ": timestamp " << t_s[i]
         << " s does not increase (previous " << t_s[i - 1] << " s)";
      return make_error(ErrorCode::invalid_argument, os.str());
    }
  }
  TimingReport rep;
  std::vector<double> sorted = dt;
  const std::size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid), sorted.end());
  double median = sorted[mid];
  if (sorted.size() % 2 == 0) {
    const double lower =
        *std::max_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid));
    median = 0.5 * (median + lower);
  }
  rep.median_dt_s = median;
  rep.duration_s = t_s.back() - t_s.front();
  rep.mean_dt_s = rep.duration_s / static_cast<double>(dt.size());
  rep.bursty = median < 0.5 * rep.mean_dt_s;
  const double nominal = rep.bursty ? rep.mean_dt_s : median;
  rep.nominal_dt_s = nominal;
  rep.sample_rate_hz = 1.0 / nominal;
  const auto [mn, mx] = std::minmax_element(dt.begin(), dt.end());
  rep.min_dt_s = *mn;
  rep.max_dt_s = *mx;
  for (std::size_t i = 0; i < size(); ++i)
    rep.max_clock_deviation_s =
        std::max(rep.max_clock_deviation_s,
                 std::abs(t_s[i] - (t_s[0] + static_cast<double>(i) * rep.mean_dt_s)));
  for (std::size_t i = 0; i < dt.size() && !rep.bursty; ++i) {
    if (dt[i] > gap_factor * nominal) {
      TimeGap g;
      g.index = i + 1;
      g.t_before_s = t_s[i];
      g.t_after_s = t_s[i + 1];
      g.duration_s = dt[i];
      const double steps = std::round(dt[i] / nominal);
      g.missing = steps >= 1.0 ? static_cast<std::size_t>(steps) - 1 : 0;
      rep.gaps.push_back(g);
    }
  }
  return rep;
}

}  // namespace imucal
