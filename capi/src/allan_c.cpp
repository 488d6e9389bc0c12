// The C API of the Allan deviation and the noise model (imucal/allan.hpp).
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "capi_internal.hpp"
#include "imucal/allan.hpp"

using namespace imucal_capi;

namespace {

imucal_status taus_from(const imucal_allan_taus& taus, imucal::AllanTaus& out, const char* fn) {
  switch (enum_value(taus)) {
    case IMUCAL_ALLAN_OCTAVE: out = imucal::AllanTaus::octave; return IMUCAL_OK;
    case IMUCAL_ALLAN_ALL: out = imucal::AllanTaus::all; return IMUCAL_OK;
    case IMUCAL_ALLAN_DECADE: out = imucal::AllanTaus::decade; return IMUCAL_OK;
    default:
      return fail(IMUCAL_ERR_OUT_OF_RANGE,
                  std::string(fn) + ": taus " + std::to_string(enum_value(taus)) + " is unknown");
  }
}

// The point count without computing: the cluster sizes the library uses.
std::size_t count_points(std::size_t n, imucal::AllanTaus taus, bool overlapping) {
  const std::size_t max_m = overlapping ? (n - 1) / 2 : n / 2;
  std::size_t c = 0;
  if (taus == imucal::AllanTaus::all) return max_m;
  const std::size_t f = taus == imucal::AllanTaus::decade ? 10 : 2;
  for (std::size_t m = 1; m <= max_m; m *= f) {
    ++c;
    if (m > max_m / f) break;
  }
  return c;
}

imucal_noise_figure figure_to(const imucal::NoiseFigure& f) {
  imucal_noise_figure r{};
  r.status = f.status == imucal::NoiseFigureStatus::ok ? IMUCAL_NOISE_OK : IMUCAL_NOISE_NOT_REACHED;
  r.value = f.value ? *f.value : 0.0;
  r.rel_error = f.rel_error;
  r.tau_s = f.tau_s;
  r.region_begin_s = f.region_begin_s;
  r.region_end_s = f.region_end_s;
  r.needed_duration_s = f.needed_duration_s;
  return r;
}

}  // namespace

extern "C" {

imucal_status imucal_allan_point_count(size_t n, imucal_allan_taus taus, int overlapping,
                                       size_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(count, fn);
    imucal::AllanTaus t{};
    IMUCAL_TRY(taus_from(taus, t, fn));
    const std::size_t min_n = overlapping ? 3 : 2;
    if (n < min_n)
      return fail(IMUCAL_ERR_INVALID_ARGUMENT, std::string(fn) + ": n is " + std::to_string(n) +
                                                   ", needs at least " + std::to_string(min_n));
    *count = count_points(n, t, overlapping != 0);
    return IMUCAL_OK;
  });
}

imucal_status imucal_allan_deviation(const double* data, size_t stride, size_t n, double tau0_s,
                                     imucal_allan_taus taus, int overlapping, double* tau_s,
                                     double* adev, double* rel_error, uint64_t* terms,
                                     size_t capacity, size_t* count) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(data, fn);
    IMUCAL_REQUIRE(tau_s, fn);
    IMUCAL_REQUIRE(adev, fn);
    IMUCAL_REQUIRE(count, fn);
    IMUCAL_REQUIRE_N(n, fn);
    IMUCAL_REQUIRE_N(stride, fn);
    imucal::AllanOptions o;
    IMUCAL_TRY(taus_from(taus, o.taus, fn));
    const std::vector<imucal::AllanChannel> ch = {{"data", data, stride}};
    auto a = overlapping ? imucal::overlapping_allan_deviation(ch, n, tau0_s, o)
                         : imucal::allan_deviation(ch, n, tau0_s, o);
    if (!a) return fail(fn, a.error());
    const auto& c = a->curves[0];
    if (capacity < c.size())
      return fail(IMUCAL_ERR_OUT_OF_RANGE, std::string(fn) + ": capacity " +
                                               std::to_string(capacity) + " is below the " +
                                               std::to_string(c.size()) + " points");
    for (std::size_t j = 0; j < c.size(); ++j) {
      tau_s[j] = c[j].tau_s;
      adev[j] = c[j].adev;
      if (rel_error) rel_error[j] = c[j].rel_error;
      if (terms) terms[j] = c[j].terms;
    }
    *count = c.size();
    return IMUCAL_OK;
  });
}

imucal_status imucal_noise_estimate(const double* data, size_t stride, size_t n, double tau0_s,
                                    imucal_noise_axis* out) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(data, fn);
    IMUCAL_TRY(check_out(out, fn, "out"));
    IMUCAL_REQUIRE_N(n, fn);
    IMUCAL_REQUIRE_N(stride, fn);
    auto a = imucal::overlapping_allan_deviation({{"data", data, stride}}, n, tau0_s);
    if (!a) return fail(fn, a.error());
    auto m = imucal::estimate_noise(*a, "");
    if (!m) return fail(fn, m.error());
    const imucal::AxisNoise& ax = m->axes[0];
    imucal_noise_axis r{};
    r.white_noise = figure_to(ax.white_noise);
    r.bias_instability = figure_to(ax.bias_instability);
    r.rate_random_walk = figure_to(ax.rate_random_walk);
    r.rate_random_walk_bound = ax.rate_random_walk_bound;
    write_out(out, r);
    return IMUCAL_OK;
  });
}

void imucal_kalibr_options_init(imucal_kalibr_options* options) {
  if (!options) return;
  *options = imucal_kalibr_options{};
  options->struct_size = sizeof(*options);
  options->gyro_unit = IMUCAL_GYRO_RAD_PER_S;
  options->accel_unit = IMUCAL_ACCEL_MPS2;
}

imucal_status imucal_kalibr_imu_yaml(const double* gyro, const double* accel, size_t n,
                                     double tau0_s, const imucal_kalibr_options* options, char* out,
                                     size_t capacity, size_t* length) {
  return guarded(__func__, [&, fn = __func__] {
    IMUCAL_REQUIRE(gyro, fn);
    IMUCAL_REQUIRE(accel, fn);
    IMUCAL_REQUIRE(length, fn);
    if (out == nullptr && capacity > 0)
      return fail(IMUCAL_ERR_NULL_POINTER,
                  std::string(fn) + ": out is NULL with capacity " + std::to_string(capacity));
    IMUCAL_REQUIRE_N(n, fn);
    imucal_kalibr_options o{};
    imucal_kalibr_options_init(&o);
    IMUCAL_TRY(read_struct(options, o, fn, "options"));
    imucal::KalibrYamlOptions ko;
    switch (enum_value(o.gyro_unit)) {
      case IMUCAL_GYRO_RAD_PER_S: ko.units.gyro = imucal::GyroUnit::rad_per_s; break;
      case IMUCAL_GYRO_DEG_PER_S: ko.units.gyro = imucal::GyroUnit::deg_per_s; break;
      case IMUCAL_GYRO_COUNTS: ko.units.gyro = imucal::GyroUnit::counts; break;
      default:
        return fail(IMUCAL_ERR_OUT_OF_RANGE, std::string(fn) + ": options->gyro_unit " +
                                                 std::to_string(enum_value(o.gyro_unit)) +
                                                 " is unknown");
    }
    switch (enum_value(o.accel_unit)) {
      case IMUCAL_ACCEL_MPS2: ko.units.accel = imucal::AccelUnit::mps2; break;
      case IMUCAL_ACCEL_G: ko.units.accel = imucal::AccelUnit::g; break;
      case IMUCAL_ACCEL_COUNTS: ko.units.accel = imucal::AccelUnit::counts; break;
      default:
        return fail(IMUCAL_ERR_OUT_OF_RANGE, std::string(fn) + ": options->accel_unit " +
                                                 std::to_string(enum_value(o.accel_unit)) +
                                                 " is unknown");
    }
    ko.units.gyro_counts_per_rad_s = o.gyro_counts_per_rad_s;
    ko.units.accel_counts_per_mps2 = o.accel_counts_per_mps2;
    ko.missing_random_walk = o.random_walk_upper_bound ? imucal::MissingRandomWalk::upper_bound
                                                       : imucal::MissingRandomWalk::error;
    const auto triad = [&](const double* v, const char* p) {
      const std::string s(p);
      return std::vector<imucal::AllanChannel>{
          {s + "x", v, 3}, {s + "y", v + 1, 3}, {s + "z", v + 2, 3}};
    };
    auto ga = imucal::overlapping_allan_deviation(triad(gyro, "g"), n, tau0_s);
    if (!ga) return fail(fn, ga.error());
    auto aa = imucal::overlapping_allan_deviation(triad(accel, "a"), n, tau0_s);
    if (!aa) return fail(fn, aa.error());
    auto gm = imucal::estimate_noise(*ga, "gyro unit");
    if (!gm) return fail(fn, gm.error());
    auto am = imucal::estimate_noise(*aa, "accel unit");
    if (!am) return fail(fn, am.error());
    auto y = imucal::kalibr_imu_yaml(*gm, *am, ko);
    if (!y) return fail(fn, y.error());
    if (capacity <= y->size()) {
      *length = y->size();
      return fail(IMUCAL_ERR_OUT_OF_RANGE, std::string(fn) + ": capacity " +
                                               std::to_string(capacity) + " is too small for " +
                                               std::to_string(y->size() + 1) + " bytes");
    }
    std::memcpy(out, y->c_str(), y->size() + 1);
    *length = y->size();
    return IMUCAL_OK;
  });
}

}  // extern "C"
