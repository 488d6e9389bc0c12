/// @file noise_model.hpp
/// @brief The noise model of a sensor: white noise density, bias instability and
///        rate random walk per axis, as read from Allan deviation curves
///        (estimate_noise() in allan.hpp) and stored in calibration files.
#pragma once

#include "imucal/result.hpp"  // first: its C++17 check gives a C++14 build one clear message

#include <optional>
#include <string>
#include <vector>

namespace imucal {

/// Whether a noise figure could be read from the curve.
enum class NoiseFigureStatus {
  ok,           ///< `value` holds the figure
  not_reached,  ///< the curve does not show the slope region: `note` says how long to record
};

/// One noise figure of one axis.
struct NoiseFigure {
  NoiseFigureStatus status = NoiseFigureStatus::not_reached;  ///< ok or not reached
  /// The figure (units: see NoiseModel); empty when not reached, never a
  /// made-up number.
  std::optional<double> value;
  /// Relative 1-sigma uncertainty of the figure: that of the weighted mean of
  /// the curve points used (from their AllanPoint::rel_error); 0 when not reached.
  double rel_error = 0.0;
  /// The tau the figure is read at, seconds: 1 s for the white noise, the tau
  /// of the minimum for the bias instability, 3 s for the rate random walk.
  double tau_s = 0.0;
  double region_begin_s = 0.0;  ///< shortest tau of the slope region used (0 when not reached)
  double region_end_s = 0.0;    ///< longest tau of the slope region used (0 when not reached)
  /// When not reached: the record duration needed at least, seconds (the
  /// note's "record longer than X s"); 0 when ok.
  double needed_duration_s = 0.0;
  /// When not reached: "not reached: ...; record longer than X s"; when ok, empty.
  std::string note;
};

/// Noise figures of one axis, read from its overlapping Allan deviation.
struct AxisNoise {
  std::string channel;           ///< channel name (gx, ax, ...)
  NoiseFigure white_noise;       ///< N, unit * sqrt(s) (= unit / sqrt(Hz))
  NoiseFigure bias_instability;  ///< B, unit
  NoiseFigure rate_random_walk;  ///< K, unit / sqrt(s) (= unit/s / sqrt(Hz))
  /// Upper bound of K from the longest usable tau, sigma(tau) * sqrt(3 / tau),
  /// unit / sqrt(s): the random walk cannot be larger than this (every noise
  /// adds to the Allan variance). Always set; useful when K is not reached.
  double rate_random_walk_bound = 0.0;
};

/// The noise model of one sensor (a triad or any set of channels) read from
/// Allan deviation curves (IEEE Std 952-1997 Annex C), self-contained so that
/// it can be stored (e.g. as a "noise" object in a calibration file).
///
/// Figures, with `unit` the unit of the data (e.g. "rad/s", "m/s^2", "counts"):
/// - white noise density N (angle/velocity random walk), `unit * sqrt(s)`,
///   i.e. unit/sqrt(Hz): the line of slope -1/2, sigma = N / sqrt(tau), read at tau = 1 s;
/// - bias instability B, `unit`: the minimum of the curve / 0.664
///   (0.664 = sqrt(2 ln 2 / pi)), at the tau of the minimum;
/// - rate random walk K, `unit / sqrt(s)`, i.e. unit/s/sqrt(Hz): the line of
///   slope +1/2, sigma = K sqrt(tau / 3), read at tau = 3 s.
///
/// How the slope regions are found (estimate_noise() (allan.hpp)): only points with
/// at least NoiseOptions::min_terms terms and an error bar of at most
/// NoiseOptions::max_rel_error are used (the "usable" points).
/// The local slope of the log-log curve over the interval between
/// neighbouring points i, i+1 is
/// `s_i = ln(sigma_{i+1}/sigma_i) / ln(tau_{i+1}/tau_i)`, with the 1-sigma
/// error `e_i = hypot(rel_error_i, rel_error_{i+1}) / ln(tau_{i+1}/tau_i)`;
/// an interval matches slope S when
/// |s_i - S| <= max(NoiseOptions::slope_tolerance, e_i) (the tolerance where
/// the curve is precise, one sigma of the slope at long tau). Let i_min
/// be the point of the smallest deviation. The -1/2 region is the first run
/// of consecutive matching intervals (slope -1/2) among the intervals before
/// i_min; the +1/2 region is the last run of consecutive matching intervals
/// (slope +1/2) among those after i_min; a region's points are the ends of its
/// intervals (at least 2 points). A line of the fixed slope is fitted to the
/// region's points in log-log space, each weighted by 1/rel_error^2, and read
/// at the tau above (the figure's rel_error treats the points as
/// independent, which overlapping points are not: it is optimistic). The
/// minimum counts as a bias instability only when it is neither the first
/// nor the last usable point (otherwise the curve still falls, or rises from
/// the start, and has no minimum).
struct NoiseModel {
  std::string unit;             ///< unit of the data the figures refer to ("rad/s", "m/s^2", ...)
  double sample_rate_hz = 0.0;  ///< 1 / tau0_s
  double duration_s = 0.0;      ///< N * tau0_s, the record length used
  std::vector<AxisNoise> axes;  ///< one entry per channel, in the curves' order
};

}  // namespace imucal
