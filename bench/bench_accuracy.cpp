// Accuracy of every accelerometer calibration method, measured, each figure
// next to its baseline (the Cramér–Rao bound of the method's own data design,
// or for a method biased by design its predicted systematic error):
//
//  (a) Monte Carlo on one simulated MPU-6050 population (noise 400 ug/sqrt(Hz)
//      at 100 Hz, bias up to 50 mg, scale error up to 3 %, non-orthogonality
//      up to 2 deg, chip misaligned in its housing by up to 1 deg, 1 LSB
//      quantisation at 16384 LSB/g), the same sensor for every method in a
//      trial:
//       - multi-position: 12–18 random well-spread poses of 3 s, efficient
//         weights; bound crb_multi_position() (pose directions unknown);
//       - ellipsoid: every still sample of the same recording, target 1 g;
//         same bound (the pose means are sufficient for those samples);
//       - six-position closed form (per-axis bias) and least squares: the six
//         poses +-X, +-Y, +-Z up of 5 s; bound crb_known_poses() (poses known);
//       - Gram–Schmidt 3-pose with the true bias: +X, +Y, +Z up of 5 s; bound
//         crb_known_poses(..., bias_known = true);
//       - Gram–Schmidt 3-pose with the 3-pose bias rule: no bound exists (12
//         unknowns, 9 readings: bias and misalignment are not separable); its
//         error is compared with its systematic error (the method on the
//         noise-free pose means) and the rest with the first-order
//         propagation of the pose noise through the method.
//      Errors are those of the 9 intrinsic parameters theta (b, k, T of the
//      triangular form S = T K, the output rotation dropped): bias in mg
//      (calibrated), scale in ppm, non-orthogonality angles in degrees.
//  (b) All methods on the same simulated recordings (the six axis poses, then
//      12 random poses): residual |a| - g RMS over all 18 pose means before
//      (nominal 16384 LSB/g) and after, and the parameter errors, as Markdown.
//  (c) With IMUCAL_DATA_DIR (environment): every method that applies on each
//      real dataset of shared/data, residual |a| - g RMS before (nominal
//      sensitivity) and after, as Markdown.
//
// IMUCAL_MC_TRIALS (environment) sets the number of trials (default 500).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "imucal/ellipsoid.hpp"
#include "imucal/gram_schmidt.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/procedure.hpp"
#include "imucal/quality.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/sim.hpp"
#include "imucal/six_position.hpp"
#include "imucal/statistics.hpp"

using namespace imucal;

namespace {

constexpr double kLsbPerG = 16384.0;  // MPU-6050 accelerometer at +-2 g
constexpr double kRate = 100.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int mc_trials() {
  if (const char* e = std::getenv("IMUCAL_MC_TRIALS"); e && *e) {
    const int n = std::atoi(e);
    if (n > 0) return n;
  }
  return 500;
}

/// The MPU-6050 population: errors uniform within the budget, the chip
/// turned in its housing by up to 1 deg about a random axis.
SimSensor mpu6050(std::mt19937_64& rng) { return random_mpu6050(rng); }

double sample_sigma(const SimSensor& s) { return s.accel_noise_density * std::sqrt(kRate); }

SimResult simulate_or_die(const SimSensor& s, const std::vector<SimPose>& poses,
                          std::uint64_t seed) {
  SimOptions so;
  so.rate_hz = kRate;
  so.seed = seed;
  so.with_gyro = false;
  auto r = simulate(s, poses, so);
  if (!r) {
    std::fprintf(stderr, "simulate: %s\n", r.error().message.c_str());
    std::abort();
  }
  return *r;
}

/// Errors of the intrinsic parameters of `est` against `truth`: bias (mg,
/// calibrated by the true S), scale (ppm), non-orthogonality (deg).
struct ParamErrors {
  Vec3 bias_mg = Vec3::Zero(), scale_ppm = Vec3::Zero(), nonortho_deg = Vec3::Zero();
  Eigen::Matrix<double, 9, 1> stacked() const {
    Eigen::Matrix<double, 9, 1> v;
    v << bias_mg, scale_ppm, nonortho_deg;
    return v;
  }
};

std::optional<ParamErrors> errors_of(const TriadCalibration& est, const TriadCalibration& truth) {
  auto te = multi_position_parameters(est);
  auto tt = multi_position_parameters(truth);
  auto tk = to_imu_tk(truth);
  if (!te || !tt || !tk) return std::nullopt;
  ParamErrors e;
  e.bias_mg = 1e3 * from_imu_tk(*tk).S * (te->head<3>() - tt->head<3>());
  e.scale_ppm = 1e6 * (te->segment<3>(3) - tt->segment<3>(3)).cwiseQuotient(tt->segment<3>(3));
  e.nonortho_deg =
      sensor_axis_nonorthogonality_deg(est.S) - sensor_axis_nonorthogonality_deg(truth.S);
  return e;
}

/// RMS of an error over the trials and axes, next to the RMS of its baseline.
struct Group {
  double err2 = 0.0, base2 = 0.0, sys2 = 0.0;
  int n = 0;
  bool has_base = true;
  void add(const Vec3& err, const Vec3& base, const Vec3& sys) {
    err2 += err.squaredNorm();
    if (base.allFinite())
      base2 += base.squaredNorm();
    else
      has_base = false;
    sys2 += sys.squaredNorm();
    n += 3;
  }
  double rms() const { return n ? std::sqrt(err2 / n) : kNaN; }
  double base() const { return n && has_base ? std::sqrt(base2 / n) : kNaN; }
  double ratio() const { return n && has_base && base2 > 0 ? std::sqrt(err2 / base2) : kNaN; }
  double sys() const { return n ? std::sqrt(sys2 / n) : kNaN; }
};

struct MethodStats {
  MethodStats() = default;
  MethodStats(std::string n, std::string d, std::string b)
      : name(std::move(n)), data(std::move(d)), baseline(std::move(b)) {}
  std::string name, data, baseline;
  Group bias, scale, nonortho;
  bool bias_estimated = true;
  int trials = 0, failures = 0;
  std::string first_failure;
  void add(const ParamErrors& e, const MultiPositionUncertainty* crb, const ParamErrors& sys) {
    const Vec3 nan3 = Vec3::Constant(kNaN);
    bias.add(e.bias_mg, crb ? Vec3(1e3 * crb->bias_sigma_calibrated) : nan3, sys.bias_mg);
    scale.add(e.scale_ppm, crb ? crb->scale_sigma_ppm : nan3, sys.scale_ppm);
    nonortho.add(e.nonortho_deg, crb ? crb->nonorthogonality_sigma_deg : nan3, sys.nonortho_deg);
    ++trials;
  }
  void fail(const std::string& why) {
    if (failures++ == 0) first_failure = why;
  }
};

/// The pose means and counts of the true still segments.
struct Poses {
  std::vector<BlockStats> stats;
  std::vector<Vec3> means, expected, truth;
  std::vector<double> sigma_mean;
};

Poses poses_of(const SimResult& sim, const SimSensor& s,
               const std::vector<std::size_t>& which = {}) {
  Poses p;
  const double sig = sample_sigma(s);
  const std::size_t n = which.empty() ? sim.still.size() : which.size();
  for (std::size_t q = 0; q < n; ++q) {
    const SimInterval& iv = sim.still[which.empty() ? q : which[q]];
    p.stats.push_back(*block_stats(sim.recording.accel, iv.begin, iv.end));
    p.means.push_back(p.stats.back().mean);
    p.expected.push_back(iv.accel_raw_expected);
    p.truth.push_back(iv.specific_force);
    p.sigma_mean.push_back(sig / std::sqrt(static_cast<double>(iv.end - iv.begin)));
  }
  return p;
}

template <std::size_t N>
std::array<Vec3, N> to_array(const std::vector<Vec3>& v) {
  std::array<Vec3, N> a;
  for (std::size_t i = 0; i < N; ++i) a[i] = v[i];
  return a;
}

std::vector<Vec3> still_samples(const SimResult& sim) {
  std::vector<Vec3> pts;
  for (const auto& iv : sim.still)
    for (std::size_t i = iv.begin; i < iv.end; ++i) pts.push_back(sim.recording.accel[i]);
  return pts;
}

GramSchmidtOptions gs_options() {
  GramSchmidtOptions o;
  o.input_gravity = kLsbPerG;
  return o;
}

SixPositionOptions six_options() {
  SixPositionOptions o;
  o.input_gravity = kLsbPerG;
  return o;
}

/// First-order standard deviation of the parameter errors of the 3-pose
/// Gram–Schmidt method (3-pose bias rule) from isotropic pose noise
/// sigma_mean: central differences of the method in the 9 mean components.
std::optional<ParamErrors> gs_rule_noise_sd(const std::array<Vec3, 3>& expected,
                                            const std::vector<double>& sigma_mean,
                                            const TriadCalibration& truth) {
  Eigen::Matrix<double, 9, 9> J;
  const double h = 0.05;  // raw counts; the method is smooth on this scale
  for (int c = 0; c < 9; ++c) {
    std::array<Vec3, 3> p = expected, m = expected;
    p[c / 3](c % 3) += h;
    m[c / 3](c % 3) -= h;
    auto rp = calibrate_gram_schmidt(p, gs_options());
    auto rm = calibrate_gram_schmidt(m, gs_options());
    if (!rp || !rm) return std::nullopt;
    auto ep = errors_of(rp->calibration, truth), em = errors_of(rm->calibration, truth);
    if (!ep || !em) return std::nullopt;
    J.col(c) =
        (ep->stacked() - em->stacked()) / (2.0 * h) * sigma_mean[static_cast<std::size_t>(c / 3)];
  }
  const Eigen::Matrix<double, 9, 1> sd = (J * J.transpose()).diagonal().cwiseSqrt();
  ParamErrors e;
  e.bias_mg = sd.head<3>();
  e.scale_ppm = sd.segment<3>(3);
  e.nonortho_deg = sd.tail<3>();
  return e;
}

struct AccuracyMc {
  MethodStats mp, ell, six_cf, six_ls, gs_known, gs_rule;
  MethodStats gs_rule_random;  ///< error minus systematic error vs its first-order noise
};

AccuracyMc run_accuracy_mc(int trials) {
  AccuracyMc a;
  a.mp = {"multi-position (efficient weights)", "12–18 random poses x 3 s",
          "√CRB, directions unknown"};
  a.ell = {"ellipsoid (Li & Griffiths), target 1 g", "all still samples of the same poses",
           "√CRB, directions unknown"};
  a.six_cf = {"six-position, closed form (per-axis bias)", "±X, ±Y, ±Z up x 5 s",
              "√CRB, poses known"};
  a.six_ls = {"six-position, least squares", "±X, ±Y, ±Z up x 5 s", "√CRB, poses known"};
  a.gs_known = {"Gram–Schmidt, true bias given", "+X, +Y, +Z up x 5 s",
                "√CRB, poses and bias known"};
  a.gs_known.bias_estimated = false;
  a.gs_rule = {"Gram–Schmidt, 3-pose bias rule", "+X, +Y, +Z up x 5 s",
               "none (bias not identifiable)"};
  a.gs_rule_random = {"  its error minus its systematic error", "", "first-order pose noise"};
  for (int t = 0; t < trials; ++t) {
    const std::uint64_t seed = 9000 + static_cast<std::uint64_t>(t);
    std::mt19937_64 rng(seed);
    const SimSensor s = mpu6050(rng);
    const TriadCalibration& truth = s.accel;
    const ParamErrors zero;

    // Multi-position and ellipsoid on the same random-pose recording.
    {
      const std::size_t n_poses = 12 + static_cast<std::size_t>(t % 7);
      const SimResult sim = simulate_or_die(s, random_poses(n_poses, seed, 3.0, 2.0), seed);
      const Poses p = poses_of(sim, s);
      auto crb = crb_multi_position(truth, p.expected, p.sigma_mean, 1.0);
      MultiPositionOptions o;
      o.input_gravity = kLsbPerG;
      auto r = calibrate_multi_position(p.stats, o);
      auto r0 = calibrate_multi_position(p.expected, o);
      if (r && crb && r0) {
        a.mp.add(*errors_of(r->calibration, truth), &*crb, *errors_of(r0->calibration, truth));
      } else {
        a.mp.fail(!r ? r.error().message : !crb ? crb.error().message : r0.error().message);
      }
      EllipsoidFitOptions eo;
      eo.target = 1.0;
      auto f = fit_ellipsoid(still_samples(sim), eo);
      auto f0 = fit_ellipsoid(p.expected, eo);
      if (f && crb && f0) {
        a.ell.add(*errors_of(f->calibration, truth), &*crb, *errors_of(f0->calibration, truth));
      } else {
        a.ell.fail(!f ? f.error().message : !crb ? crb.error().message : f0.error().message);
      }
    }
    // Six-position.
    {
      const SimResult sim = simulate_or_die(s, six_position_poses(5.0, 2.0), seed + 100000);
      const Poses p = poses_of(sim, s);
      auto crb = crb_known_poses(truth, p.truth, p.sigma_mean);
      auto cf = calibrate_six_position(to_array<6>(p.means), six_options());
      auto cf0 = calibrate_six_position(to_array<6>(p.expected), six_options());
      auto ls = calibrate_six_position_least_squares(to_array<6>(p.means), six_options());
      auto ls0 = calibrate_six_position_least_squares(to_array<6>(p.expected), six_options());
      if (cf && cf0 && crb)
        a.six_cf.add(*errors_of(cf->calibration, truth), &*crb,
                     *errors_of(cf0->calibration, truth));
      else
        a.six_cf.fail(!cf ? cf.error().message : !crb ? crb.error().message : cf0.error().message);
      if (ls && ls0 && crb)
        a.six_ls.add(*errors_of(ls->fit.calibration, truth), &*crb,
                     *errors_of(ls0->fit.calibration, truth));
      else
        a.six_ls.fail(!ls ? ls.error().message : !crb ? crb.error().message : ls0.error().message);
    }
    // Gram–Schmidt.
    {
      const SimResult sim = simulate_or_die(s, gram_schmidt_poses(5.0, 2.0), seed + 200000);
      const Poses p = poses_of(sim, s);
      const auto m = to_array<3>(p.means), m0 = to_array<3>(p.expected);
      auto crb = crb_known_poses(truth, p.truth, p.sigma_mean, /*bias_known=*/true);
      auto gk = calibrate_gram_schmidt(m, truth.b, gs_options());
      auto gk0 = calibrate_gram_schmidt(m0, truth.b, gs_options());
      if (gk && gk0 && crb)
        a.gs_known.add(*errors_of(gk->calibration, truth), &*crb,
                       *errors_of(gk0->calibration, truth));
      else
        a.gs_known.fail(!gk    ? gk.error().message
                        : !crb ? crb.error().message
                               : gk0.error().message);
      auto gr = calibrate_gram_schmidt(m, gs_options());
      auto gr0 = calibrate_gram_schmidt(m0, gs_options());
      auto sd = gs_rule_noise_sd(m0, p.sigma_mean, truth);
      if (gr && gr0 && sd) {
        const ParamErrors e = *errors_of(gr->calibration, truth);
        const ParamErrors e0 = *errors_of(gr0->calibration, truth);
        a.gs_rule.add(e, nullptr, e0);
        ParamErrors d;
        d.bias_mg = e.bias_mg - e0.bias_mg;
        d.scale_ppm = e.scale_ppm - e0.scale_ppm;
        d.nonortho_deg = e.nonortho_deg - e0.nonortho_deg;
        MultiPositionUncertainty u;
        u.bias_sigma_calibrated = 1e-3 * sd->bias_mg;
        u.scale_sigma_ppm = sd->scale_ppm;
        u.nonorthogonality_sigma_deg = sd->nonortho_deg;
        a.gs_rule_random.add(d, &u, zero);
      } else {
        a.gs_rule.fail(!gr ? gr.error().message : "noise-free run or propagation failed");
      }
    }
  }
  return a;
}

std::string fmt(double v, const char* f) {
  if (!std::isfinite(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void print_accuracy_table(const AccuracyMc& a) {
  std::printf(
      "\n### Accuracy per method: %d trials, simulated MPU-6050 (400 ug/sqrt(Hz), 100 Hz, "
      "bias <= 50 mg, scale <= 3 %%, non-orthogonality <= 2 deg, mounting <= 1 deg)\n\n",
      a.mp.trials + a.mp.failures);
  std::printf(
      "| method | data | baseline | bias RMS (mg) | baseline | ratio | scale RMS (ppm) | "
      "baseline | ratio | non-orth. RMS (deg) | baseline | ratio | noise-free error "
      "(mg / ppm / deg) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const MethodStats* m :
       {&a.mp, &a.ell, &a.six_cf, &a.six_ls, &a.gs_known, &a.gs_rule, &a.gs_rule_random}) {
    const bool b = m->bias_estimated;
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s / %s / %s |\n",
                m->name.c_str(), m->data.c_str(), m->baseline.c_str(),
                b ? fmt(m->bias.rms(), "%.4f").c_str() : "given",
                b ? fmt(m->bias.base(), "%.4f").c_str() : "—",
                b ? fmt(m->bias.ratio(), "%.2f").c_str() : "—", fmt(m->scale.rms(), "%.1f").c_str(),
                fmt(m->scale.base(), "%.1f").c_str(), fmt(m->scale.ratio(), "%.2f").c_str(),
                fmt(m->nonortho.rms(), "%.4f").c_str(), fmt(m->nonortho.base(), "%.4f").c_str(),
                fmt(m->nonortho.ratio(), "%.2f").c_str(), fmt(m->bias.sys(), "%.3g").c_str(),
                fmt(m->scale.sys(), "%.3g").c_str(), fmt(m->nonortho.sys(), "%.3g").c_str());
    if (m->failures)
      std::printf("|   %d trial(s) failed, the first: %s |||||||||||||\n", m->failures,
                  m->first_failure.c_str());
  }
  std::fflush(stdout);
}

void BM_Accuracy_AllMethods(benchmark::State& st) {
  AccuracyMc a;
  for (auto _ : st) a = run_accuracy_mc(mc_trials());
  print_accuracy_table(a);
  auto put = [&](const std::string& p, const MethodStats& m) {
    st.counters[p + "_bias_ratio"] = m.bias.ratio();
    st.counters[p + "_scale_ratio"] = m.scale.ratio();
    st.counters[p + "_nonortho_ratio"] = m.nonortho.ratio();
  };
  st.counters["trials"] = a.mp.trials;
  put("mp", a.mp);
  put("ell", a.ell);
  put("six_cf", a.six_cf);
  put("six_ls", a.six_ls);
  put("gs_known", a.gs_known);
  put("gs_rule_random", a.gs_rule_random);
  st.counters["gs_rule_bias_rms_mg"] = a.gs_rule.bias.rms();
  st.counters["gs_rule_bias_sys_mg"] = a.gs_rule.bias.sys();
  const double worst_mp = std::max({a.mp.bias.ratio(), a.mp.scale.ratio(), a.mp.nonortho.ratio()});
  if (!(worst_mp <= 1.2))
    std::printf("GOAL MISSED: multi-position worst ratio %.3f > 1.2\n", worst_mp);
}

// ------------------------------------------------------------------ (b) same simulated data

struct Compare {
  Compare(std::string n, std::string p) : name(std::move(n)), poses(std::move(p)) {}
  std::string name, poses;
  double before2 = 0.0, after2 = 0.0;
  Group bias, scale, nonortho;
  bool bias_estimated = true;
  int n = 0, failures = 0;
  std::string first_failure;
};

/// RMS over the pose means of |a| / 16384 - 1 (before) and |S (a - b)| - 1 (after), mg.
std::pair<double, double> residuals_mg(const std::vector<Vec3>& means, const TriadCalibration& c) {
  auto q = compute_quality(means, c, 1.0, kLsbPerG);
  return {1e3 * q.rms_before / kLsbPerG, 1e3 * q.rms_after};
}

std::vector<Compare> run_comparison(int sensors) {
  std::vector<Compare> rows = {
      {"Gram–Schmidt, 3-pose bias rule", "+X, +Y, +Z up"},
      {"Gram–Schmidt, true bias given", "+X, +Y, +Z up"},
      {"six-position, closed form", "±X, ±Y, ±Z up"},
      {"six-position, least squares", "±X, ±Y, ±Z up"},
      {"multi-position", "all 18 poses"},
      {"ellipsoid, target 1 g", "all still samples of the 18 poses"},
  };
  rows[1].bias_estimated = false;
  const Vec3 z = Vec3::Zero();
  for (int t = 0; t < sensors; ++t) {
    const std::uint64_t seed = 40000 + static_cast<std::uint64_t>(t);
    std::mt19937_64 rng(seed);
    const SimSensor s = mpu6050(rng);
    std::vector<SimPose> poses = six_position_poses(5.0, 2.0);
    for (const SimPose& p : random_poses(12, seed, 3.0, 2.0)) poses.push_back(p);
    const SimResult sim = simulate_or_die(s, poses, seed);
    const Poses all = poses_of(sim, s);
    const Poses six = poses_of(sim, s, {0, 1, 2, 3, 4, 5});
    const Poses gs = poses_of(sim, s, {0, 2, 4});
    std::vector<std::optional<TriadCalibration>> cal(rows.size());
    std::vector<std::string> why(rows.size());
    auto take = [&](std::size_t i, const auto& r, auto get) {
      if (r)
        cal[i] = get(*r);
      else
        why[i] = r.error().message;
    };
    take(0, calibrate_gram_schmidt(to_array<3>(gs.means), gs_options()),
         [](const GramSchmidtResult& r) { return r.calibration; });
    take(1, calibrate_gram_schmidt(to_array<3>(gs.means), s.accel.b, gs_options()),
         [](const GramSchmidtResult& r) { return r.calibration; });
    take(2, calibrate_six_position(to_array<6>(six.means), six_options()),
         [](const SixPositionResult& r) { return r.calibration; });
    take(3, calibrate_six_position_least_squares(to_array<6>(six.means), six_options()),
         [](const SixPositionLsResult& r) { return r.fit.calibration; });
    MultiPositionOptions mo;
    mo.input_gravity = kLsbPerG;
    take(4, calibrate_multi_position(all.stats, mo),
         [](const MultiPositionResult& r) { return r.calibration; });
    EllipsoidFitOptions eo;
    eo.target = 1.0;
    take(5, fit_ellipsoid(still_samples(sim), eo),
         [](const EllipsoidFit& r) { return r.calibration; });
    for (std::size_t i = 0; i < rows.size(); ++i) {
      Compare& c = rows[i];
      if (!cal[i]) {
        if (c.failures++ == 0) c.first_failure = why[i];
        continue;
      }
      const auto [before, after] = residuals_mg(all.means, *cal[i]);
      c.before2 += before * before;
      c.after2 += after * after;
      const ParamErrors e = *errors_of(*cal[i], s.accel);
      const Vec3 nan3 = Vec3::Constant(kNaN);
      c.bias.add(e.bias_mg, nan3, z);
      c.scale.add(e.scale_ppm, nan3, z);
      c.nonortho.add(e.nonortho_deg, nan3, z);
      ++c.n;
    }
  }
  return rows;
}

void print_comparison(const std::vector<Compare>& rows, int sensors) {
  std::printf(
      "\n### All methods on the same simulated recordings (%d MPU-6050 sensors; each "
      "recording: ±X, ±Y, ±Z up for 5 s, then 12 random poses for 3 s)\n\n",
      sensors);
  std::printf(
      "Residual |a| - g: RMS over all 18 pose means of each recording (before: raw / "
      "16384 LSB/g), then RMS over the sensors. Parameter errors: RMS over sensors and "
      "axes.\n\n");
  std::printf(
      "| method | poses used | residual before (mg) | residual after (mg) | bias error "
      "(mg) | scale error (ppm) | non-orth. error (deg) |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const Compare& c : rows) {
    const double n = c.n;
    std::printf("| %s | %s | %s | %s | %s | %s | %s |\n", c.name.c_str(), c.poses.c_str(),
                fmt(std::sqrt(c.before2 / n), "%.1f").c_str(),
                fmt(std::sqrt(c.after2 / n), "%.3f").c_str(),
                c.bias_estimated ? fmt(c.bias.rms(), "%.3f").c_str() : "given",
                fmt(c.scale.rms(), "%.0f").c_str(), fmt(c.nonortho.rms(), "%.4f").c_str());
    if (c.failures)
      std::printf("|   %d sensor(s) failed, the first: %s ||||||\n", c.failures,
                  c.first_failure.c_str());
  }
  std::fflush(stdout);
}

void BM_Comparison_SameSimulatedData(benchmark::State& st) {
  const int sensors = std::min(mc_trials(), 200);
  std::vector<Compare> rows;
  for (auto _ : st) rows = run_comparison(sensors);
  print_comparison(rows, sensors);
  st.counters["sensors"] = sensors;
  for (std::size_t i = 0; i < rows.size(); ++i)
    st.counters["after_mg_" + std::to_string(i)] = std::sqrt(rows[i].after2 / rows[i].n);
}

// ------------------------------------------------------------------ (c) real data

std::string data_dir() {
  const char* e = std::getenv("IMUCAL_DATA_DIR");
  return e && *e ? e : "";
}

struct RealRow {
  RealRow(std::string d, std::string m, std::string on)
      : data(std::move(d)), method(std::move(m)), evaluated_on(std::move(on)) {}
  std::string data, method, evaluated_on;
  double before_mg = kNaN, after_mg = kNaN;
  std::string note;
};

/// Residual rows of one calibration: on `eval` (raw), before with the nominal
/// sensitivity `lsb_per_g` (raw units per g), after in mg of the output
/// gravity `g_out`.
RealRow real_row(const std::string& data, const std::string& method, const std::string& on,
                 const std::vector<Vec3>& eval, const TriadCalibration& c, double lsb_per_g,
                 double g_out) {
  auto q = compute_quality(eval, c, g_out, lsb_per_g);
  RealRow r{data, method, on};
  r.before_mg = 1e3 * q.rms_before / lsb_per_g;
  r.after_mg = 1e3 * q.rms_after / g_out;
  return r;
}

RealRow not_applicable(const std::string& data, const std::string& method, const std::string& why) {
  RealRow r{data, method, "—"};
  r.note = why;
  return r;
}

std::vector<std::string> split(const std::string& line, char d) {
  std::vector<std::string> out;
  std::string f;
  std::istringstream is(line);
  while (std::getline(is, f, d)) {
    while (!f.empty() && (f.back() == '\r' || f.back() == ' ')) f.pop_back();
    out.push_back(f);
  }
  return out;
}

/// All methods on a recording with six labelled (or given) pose segments in
/// the order +X, -X, +Y, -Y, +Z, -Z up.
void six_pose_session(std::vector<RealRow>& out, const std::string& name, const Recording& rec,
                      const std::array<SampleRange, 6>& seg, double lsb_per_g, double g_out) {
  std::array<Vec3, 6> means;
  std::vector<Vec3> eval;
  for (std::size_t j = 0; j < 6; ++j) {
    means[j] = block_stats(rec.accel, seg[j].first, seg[j].second)->mean;
    eval.push_back(means[j]);
  }
  const std::string on = "the 6 pose means";
  SixPositionOptions so;
  so.gravity = g_out;
  so.input_gravity = lsb_per_g;
  if (auto r = calibrate_six_position(means, so))
    out.push_back(
        real_row(name, "six-position, closed form", on, eval, r->calibration, lsb_per_g, g_out));
  else
    out.push_back(not_applicable(name, "six-position, closed form", r.error().message));
  if (auto r = calibrate_six_position_least_squares(means, so))
    out.push_back(real_row(name, "six-position, least squares", on, eval, r->fit.calibration,
                           lsb_per_g, g_out));
  else
    out.push_back(not_applicable(name, "six-position, least squares", r.error().message));
  GramSchmidtOptions go;
  go.gravity = g_out;
  go.input_gravity = lsb_per_g;
  const std::array<Vec3, 3> gs{means[0], means[2], means[4]};
  if (auto r = calibrate_gram_schmidt(gs, go))
    out.push_back(real_row(name, "Gram–Schmidt, 3-pose rule (+X, +Y, +Z)", on, eval, r->calibration,
                           lsb_per_g, g_out));
  else
    out.push_back(not_applicable(name, "Gram–Schmidt", r.error().message));
  MultiPositionOptions mo;
  mo.gravity = g_out;
  mo.input_gravity = lsb_per_g;
  if (auto r = calibrate_multi_position(rec, mo))
    out.push_back(real_row(name, "multi-position (still intervals detected)", on, eval,
                           r->fit.calibration, lsb_per_g, g_out));
  else
    out.push_back(not_applicable(name, "multi-position", r.error().message));
  EllipsoidFitOptions eo;
  eo.target = g_out;
  if (auto r = fit_ellipsoid(rec.accel, eo)) {
    out.push_back(
        real_row(name, "ellipsoid (all samples)", on, eval, r->calibration, lsb_per_g, g_out));
    RealRow all = real_row(name, "ellipsoid (all samples)",
                           "all " + std::to_string(rec.size()) + " samples (poses and moves)",
                           rec.accel, r->calibration, lsb_per_g, g_out);
    out.push_back(all);
  } else {
    out.push_back(not_applicable(name, "ellipsoid", r.error().message));
  }
}

std::vector<RealRow> real_data_rows(const std::string& dir) {
  std::vector<RealRow> out;
  namespace fs = std::filesystem;
  // imucal Ferraris annotated session: raw a.u. (~2048 LSB/g), 204.8 Hz, labelled parts.
  if (const std::string p = dir + "/imucal_ferraris/annotated_session.csv"; fs::exists(p)) {
    std::ifstream in(p);
    std::string line;
    std::getline(in, line);
    struct R {
      long s;
      std::string part;
      Vec3 a;
    };
    std::vector<R> rows;
    while (std::getline(in, line)) {
      const auto f = split(line, ',');
      if (f.size() < 5) continue;
      rows.push_back(
          {std::stol(f[1]), f[0], Vec3(std::stod(f[2]), std::stod(f[3]), std::stod(f[4]))});
    }
    std::sort(rows.begin(), rows.end(), [](const R& a, const R& b) { return a.s < b.s; });
    Recording rec;
    std::map<std::string, SampleRange> part;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      Sample smp;
      smp.t_s = static_cast<double>(rows[i].s) / 204.8;
      smp.accel = rows[i].a;
      (void)rec.push_back(smp);
      auto it = part.find(rows[i].part);
      if (it == part.end())
        part[rows[i].part] = {i, i + 1};
      else
        it->second.second = i + 1;
    }
    const std::array<SampleRange, 6> seg{part["x_p"], part["x_a"], part["y_p"],
                                         part["y_a"], part["z_p"], part["z_a"]};
    six_pose_session(out, "imucal Ferraris session (raw a.u., 2048 LSB/g nominal, g = 9.81)", rec,
                     seg, 2048.0, kImucalFerrarisGravity_mps2);
  }
  // imucal example Ferraris session: m/s^2, 102.4 Hz, sections in the session list.
  if (const std::string p = dir + "/imucal_ferraris/example_ferraris_session.csv",
      l = dir + "/imucal_ferraris/example_ferraris_session_list.json";
      fs::exists(p) && fs::exists(l)) {
    CsvReadOptions o;
    o.sample_rate_hz = 102.4;
    auto rec = read_recording_csv(p, o);
    std::ifstream in(l);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string js = ss.str();
    auto range = [&](const std::string& key) {
      const std::size_t k = js.find("\"" + key + "\"");
      const std::size_t a = js.find("\"start\":", k), b = js.find("\"end\":", k);
      return SampleRange{std::stoul(js.substr(a + 8)), std::stoul(js.substr(b + 6))};
    };
    if (rec) {
      const std::array<SampleRange, 6> seg{range("x_p"), range("x_a"), range("y_p"),
                                           range("y_a"), range("z_p"), range("z_a")};
      six_pose_session(out, "imucal example Ferraris session (m/s², g = 9.81)", *rec, seg,
                       kImucalFerrarisGravity_mps2, kImucalFerrarisGravity_mps2);
    } else {
      out.push_back(not_applicable("imucal example Ferraris session", "all", rec.error().message));
    }
  }
  // MPU-9250 six-position trials (six means in g) and their held-out 60 s z-up recordings.
  for (int trial = 1; trial <= 3; ++trial) {
    const std::string p =
        dir + "/mpu9250_six_position/six_position_data_" + std::to_string(trial) + ".csv";
    const std::string z = dir + "/mpu9250_six_position/six_position_test_data_" +
                          std::to_string(trial) + "_zup_60s.csv";
    if (!fs::exists(p)) continue;
    std::ifstream in(p);
    std::string line;
    std::getline(in, line);
    std::array<Vec3, 6> means;
    while (std::getline(in, line)) {
      const auto f = split(line, ',');
      if (f.size() != 9) continue;
      const Vec3 t(std::stod(f[0]), std::stod(f[3]), std::stod(f[6]));
      means[nearest_six_position_pose(t)] = Vec3(std::stod(f[1]), std::stod(f[4]), std::stod(f[7]));
    }
    std::vector<Vec3> eval(means.begin(), means.end());
    std::vector<Vec3> held;
    if (fs::exists(z)) {
      CsvReadOptions o;
      o.skip_lines = 2;
      o.columns = {"t", "ax", "ay", "az"};
      if (auto r = read_recording_csv(z, o)) held.push_back(block_stats(r->accel)->mean);
    }
    const std::string name = "MPU-9250 trial " + std::to_string(trial) + " (g)";
    std::vector<std::pair<std::string, std::optional<TriadCalibration>>> cals;
    SixPositionOptions so;
    so.input_gravity = 1.0;
    auto cf = calibrate_six_position(means, so);
    auto ls = calibrate_six_position_least_squares(means, so);
    GramSchmidtOptions go;
    go.input_gravity = 1.0;
    auto gs = calibrate_gram_schmidt({means[0], means[2], means[4]}, go);
    cals.push_back(
        {"six-position, closed form", cf ? std::optional(cf->calibration) : std::nullopt});
    cals.push_back(
        {"six-position, least squares", ls ? std::optional(ls->fit.calibration) : std::nullopt});
    cals.push_back({"Gram–Schmidt, 3-pose rule (+X, +Y, +Z)",
                    gs ? std::optional(gs->calibration) : std::nullopt});
    for (const auto& [m, c] : cals) {
      if (!c) {
        out.push_back(not_applicable(name, m, "failed"));
        continue;
      }
      out.push_back(real_row(name, m, "the 6 pose means", eval, *c, 1.0, 1.0));
      if (!held.empty())
        out.push_back(
            real_row(name, m, "held-out 60 s z-up recording (its mean)", held, *c, 1.0, 1.0));
    }
    out.push_back(not_applicable(name, "multi-position, ellipsoid",
                                 "6 pose means only (need >= 9 poses / 10 points)"));
  }
  // ICM-20948 accelerometer turned slowly by hand: 300 quasi-static samples, counts.
  if (const std::string p = dir + "/icm20948_magneto/icm_20948_cal_acc.csv"; fs::exists(p)) {
    CsvReadOptions o;
    o.columns = {"ax", "ay", "az"};
    o.sample_rate_hz = 5.0;
    auto rec = read_recording_csv(p, o);
    const std::string name = "ICM-20948 accelerometer, 300 hand-held samples (16384 LSB/g)";
    if (rec) {
      const std::string on = "all 300 samples";
      EllipsoidFitOptions eo;
      eo.target = 1.0;
      if (auto f = fit_ellipsoid(rec->accel, eo))
        out.push_back(
            real_row(name, "ellipsoid, target 1 g", on, rec->accel, f->calibration, kLsbPerG, 1.0));
      else
        out.push_back(not_applicable(name, "ellipsoid", f.error().message));
      MultiPositionOptions mo;
      mo.input_gravity = kLsbPerG;
      if (auto m = calibrate_multi_position(rec->accel, mo))
        out.push_back(real_row(name, "multi-position (each sample a pose)", on, rec->accel,
                               m->calibration, kLsbPerG, 1.0));
      else
        out.push_back(not_applicable(name, "multi-position", m.error().message));
      out.push_back(not_applicable(name, "six-position, Gram–Schmidt", "no discrete axis poses"));
    }
  }
  // MPU-6050 static recordings: one orientation per file.
  for (const char* f : {"mpu6050_static_z-pointing-front-and-x-up.csv",
                        "mpu6050_static_z-pointing-front-and-y-down.csv"}) {
    const std::string p = dir + "/mpu6050_static/" + f;
    if (!fs::exists(p)) continue;
    auto rec = read_recording_csv(p);
    if (!rec) continue;
    RealRow r = real_row(std::string("MPU-6050 static, ") + f, "none applies", "its mean",
                         {block_stats(rec->accel)->mean}, TriadCalibration{}, 1.0, 1.0);
    r.after_mg = kNaN;
    r.note = "one orientation per file (every method needs >= 3 poses)";
    out.push_back(r);
  }
  return out;
}

void BM_RealData_Residuals(benchmark::State& st) {
  const std::string dir = data_dir();
  if (dir.empty()) {
    st.SkipWithError("IMUCAL_DATA_DIR is not set: no real-data table");
    for (auto _ : st) {
    }
    return;
  }
  std::vector<RealRow> rows;
  for (auto _ : st) rows = real_data_rows(dir);
  std::printf("\n### Residual |a| - g on the real data (before: nominal sensitivity; mg)\n\n");
  std::printf("| data | method | evaluated on | RMS before (mg) | RMS after (mg) | note |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const RealRow& r : rows)
    std::printf("| %s | %s | %s | %s | %s | %s |\n", r.data.c_str(), r.method.c_str(),
                r.evaluated_on.c_str(), fmt(r.before_mg, "%.1f").c_str(),
                fmt(r.after_mg, "%.3f").c_str(), r.note.c_str());
  std::fflush(stdout);
  st.counters["rows"] = static_cast<double>(rows.size());
}

}  // namespace

BENCHMARK(BM_Accuracy_AllMethods)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Comparison_SameSimulatedData)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealData_Residuals)->Iterations(1)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
