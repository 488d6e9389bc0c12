// Simulated rate noise (see include/imucal/sim_noise.hpp).
#include "imucal/sim_noise.hpp"

#include <cmath>
#include <string>

namespace imucal {
namespace {

// xoshiro256** (Blackman and Vigna), seeded through splitmix64.
class Xoshiro {
 public:
  explicit Xoshiro(std::uint64_t seed) {
    for (auto& s : s_) {
      seed += 0x9e3779b97f4a7c15ULL;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      s = z ^ (z >> 31);
    }
  }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  // Uniform in (-1, 1).
  double symmetric() {
    return static_cast<double>(static_cast<std::int64_t>(next()) >> 11) * 0x1.0p-52;
  }
  // Standard normal (polar Box-Muller, the second value kept).
  double normal() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    double u, v, q;
    do {
      u = symmetric();
      v = symmetric();
      q = u * u + v * v;
    } while (q >= 1.0 || q == 0.0);
    const double f = std::sqrt(-2.0 * std::log(q) / q);
    spare_ = v * f;
    have_ = true;
    return u * f;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool have_ = false;
};

bool nonneg(double x) { return std::isfinite(x) && x >= 0.0; }

}  // namespace

Result<std::vector<GaussMarkovNoise>> flicker_components(double bias_instability, double tau_lo_s,
                                                         double tau_hi_s, int per_decade) {
  if (!(bias_instability > 0.0) || !std::isfinite(bias_instability) || !(tau_lo_s > 0.0) ||
      !std::isfinite(tau_hi_s) || !(tau_hi_s > tau_lo_s) || per_decade < 1)
    return make_error(ErrorCode::invalid_argument,
                      "flicker components: need B > 0, 0 < tau_lo_s < tau_hi_s (finite) and "
                      "per_decade >= 1");
  const double ln_rho = std::log(10.0) / per_decade;
  // h_{-1} = sigma^2 / ln(rho) and B^2 = pi h_{-1} (one-sided PSD h_{-1} / f).
  const double sigma = bias_instability * std::sqrt(ln_rho / 3.14159265358979323846);
  std::vector<GaussMarkovNoise> out;
  const int count = static_cast<int>(std::floor(std::log(tau_hi_s / tau_lo_s) / ln_rho + 1e-9)) + 1;
  for (int i = 0; i < count; ++i) out.push_back({sigma, tau_lo_s * std::exp(ln_rho * i)});
  return out;
}

Result<std::vector<double>> simulate_rate_noise(const RateNoiseParams& p, std::size_t n,
                                                double tau0_s, std::uint64_t seed) {
  if (n == 0 || !(tau0_s > 0.0) || !std::isfinite(tau0_s))
    return make_error(ErrorCode::invalid_argument,
                      "simulated noise: need n >= 1 and a finite sample spacing > 0 s");
  if (!std::isfinite(p.bias) || !nonneg(p.white_density) || !nonneg(p.rate_random_walk))
    return make_error(ErrorCode::invalid_argument,
                      "simulated noise: the white density and rate random walk must be finite "
                      "and >= 0, the bias finite");
  std::vector<double> phi, drive, state;
  Xoshiro rng(seed);
  for (std::size_t j = 0; j < p.gauss_markov.size(); ++j) {
    const GaussMarkovNoise& g = p.gauss_markov[j];
    if (!nonneg(g.sigma) || !(g.correlation_time_s > 0.0) || !std::isfinite(g.correlation_time_s))
      return make_error(ErrorCode::invalid_argument,
                        "simulated noise: Gauss-Markov component " + std::to_string(j) +
                            ": sigma must be finite and >= 0, the correlation time finite and > 0");
    const double f = std::exp(-tau0_s / g.correlation_time_s);
    phi.push_back(f);
    drive.push_back(g.sigma * std::sqrt(1.0 - f * f));
    state.push_back(g.sigma * rng.normal());
  }
  std::vector<double> y(n);
  const double w = p.white_density / std::sqrt(tau0_s);
  const double k = p.rate_random_walk * std::sqrt(tau0_s);
  double walk = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double v = p.bias + walk;
    if (w > 0.0) v += w * rng.normal();
    for (std::size_t j = 0; j < state.size(); ++j) {
      v += state[j];
      state[j] = phi[j] * state[j] + drive[j] * rng.normal();
    }
    y[i] = v;
    if (k > 0.0) walk += k * rng.normal();
  }
  return y;
}

}  // namespace imucal
