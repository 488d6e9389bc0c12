// The calibration report page (see report_html.hpp).
#include "imucal_examples/report_html.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "imucal/output_file.hpp"
#include "imucal/tilt.hpp"
#include "imucal/version.hpp"
#include "imucal_examples/svg.hpp"

namespace imucal::examples {
namespace {

using svg::escape;

const char* const kAxisColor[3] = {"#d62728", "#2ca02c", "#1f77b4"};
const char* const kAxisName[3] = {"x", "y", "z"};

std::string num(double v, int digits = 6) { return svg::number(v, digits); }

std::string span_color(ReportSpanKind k) {
  switch (k) {
    case ReportSpanKind::turn: return "#cfe0f5";
    case ReportSpanKind::still: return "#e4e4e4";
    case ReportSpanKind::rejected: return "#f6cccc";
    case ReportSpanKind::pose: break;
  }
  return "#cfe8cf";
}

std::vector<svg::Span> plot_spans(const ReportInput& in) {
  std::vector<svg::Span> out;
  for (const ReportSpan& s : in.spans)
    out.push_back({s.t_begin_s, s.t_end_s, s.label, span_color(s.kind)});
  return out;
}

std::string unit_or(const std::string& unit, const std::string& fallback) {
  return unit.empty() ? fallback : unit;
}

// A time plot of the three axes of a triad (and its magnitude).
std::string triad_plot(const std::string& id, const std::string& title, const std::string& y_label,
                       const std::string& x_label, const std::vector<double>& t,
                       const std::vector<Vec3>& v, bool magnitude,
                       const std::vector<svg::Span>& spans, std::size_t columns) {
  svg::Plot p;
  p.id = id;
  p.title = title;
  p.x_label = x_label;
  p.y_label = y_label;
  const std::size_t n = std::min(t.size(), v.size());
  std::vector<double> comp(n);
  for (int a = 0; a < (magnitude ? 4 : 3); ++a) {
    for (std::size_t i = 0; i < n; ++i) comp[i] = a < 3 ? v[i](a) : v[i].norm();
    svg::Series s;
    s.label = a < 3 ? kAxisName[a] : "|v|";
    s.color = a < 3 ? kAxisColor[a] : "#333";
    s.width = a < 3 ? 1.1 : 1.4;
    svg::decimate_min_max(t, comp, columns, s.x, s.y);
    p.series.push_back(std::move(s));
  }
  p.spans = spans;
  return p.render();
}

// Per axis: the reference tool's "angle between axes" of a pose mean: for the
// up axis (the largest component) its angle to the vertical, for the others
// legacy_axis_angle(), degrees; NaN when undefined.
Vec3 angles_deg(const Vec3& mean) {
  Vec3 out = Vec3::Constant(std::nan(""));
  if (!mean.allFinite() || mean.norm() == 0.0) return out;
  int up = 0;
  mean.cwiseAbs().maxCoeff(&up);
  for (int i = 0; i < 3; ++i) {
    auto r = i == up ? axis_angle_to_vertical(mean, i) : legacy_axis_angle(mean, up, i);
    if (r) out(i) = *r * kDegPerRad;
  }
  return out;
}

struct PoseRow {
  std::string label;
  BlockStats raw;
  bool cal_full = false;  // cal holds every statistic (from the samples), else the mean only
  BlockStats cal;
  Vec3 bias_removed = Vec3::Zero();  // m - b (raw units)
};

Result<std::vector<PoseRow>> pose_rows(const ReportInput& in) {
  std::vector<PoseRow> rows;
  const Recording* rec = in.recording;
  const std::optional<CalibrationBlock>& acc = in.calibration.accelerometer;
  for (const ReportPose& p : in.poses) {
    PoseRow row;
    row.label = p.label;
    std::size_t b = 0, e = 0;
    if (rec != nullptr && rec->has_accel()) {
      if (p.samples && p.samples->first < p.samples->second &&
          p.samples->second <= rec->accel.size()) {
        b = p.samples->first;
        e = p.samples->second;
      } else if (!p.samples) {
        b = static_cast<std::size_t>(
            std::lower_bound(rec->t_s.begin(), rec->t_s.end(), p.t_begin_s) - rec->t_s.begin());
        e = static_cast<std::size_t>(std::upper_bound(rec->t_s.begin(), rec->t_s.end(), p.t_end_s) -
                                     rec->t_s.begin());
      }
    }
    if (b < e) {
      auto st = block_stats(rec->accel, b, e);
      if (!st)
        return make_error(st.error().code, "report: pose '" + p.label + "': " + st.error().message);
      row.raw = *st;
      if (acc) {
        std::vector<Vec3> c(e - b);
        for (std::size_t i = b; i < e; ++i) c[i - b] = acc->cal.apply(rec->accel[i]);
        auto cs = block_stats(c, 0, c.size());
        if (!cs)
          return make_error(cs.error().code,
                            "report: pose '" + p.label + "' calibrated: " + cs.error().message);
        row.cal = *cs;
        row.cal_full = true;
      }
    } else if (p.raw) {
      row.raw = *p.raw;
      if (acc) {
        row.cal.count = row.raw.count;
        row.cal.mean = acc->cal.apply(row.raw.mean);
      }
    } else {
      return make_error(
          ErrorCode::invalid_argument,
          "report: pose '" + p.label + "' has no samples in the recording and no statistics");
    }
    if (acc) row.bias_removed = row.raw.mean - acc->cal.b;
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string vec_cells(const Vec3& v, int digits) {
  std::string s;
  for (int i = 0; i < 3; ++i)
    s += std::isnan(v(i)) ? std::string("<td class=\"num\">&mdash;</td>")
                          : "<td class=\"num\">" + escape(num(v(i), digits)) + "</td>";
  return s;
}

std::string section_poses(const ReportInput& in, const std::vector<PoseRow>& rows) {
  if (rows.empty()) return {};
  const std::optional<CalibrationBlock>& acc = in.calibration.accelerometer;
  std::string h = "<section id=\"poses\"><h2>Poses: |a| &minus; g before and after</h2>\n";
  if (acc) {
    double g_in = in.input_gravity;
    std::string before_title =
        "before: |m &minus; b| &minus; g, raw units (g = --input-gravity " + num(g_in) + ")";
    if (!(g_in > 0.0)) {
      double sum = 0.0;
      for (const PoseRow& r : rows) sum += r.bias_removed.norm();
      g_in = sum / static_cast<double>(rows.size());
      before_title =
          "before: |m &minus; b| &minus; mean |m &minus; b| of the poses, raw units "
          "(gravity in raw units not given)";
    }
    svg::BarChart before, after;
    before.id = "bars-before";
    before.title = "before calibration (bias removed), raw " + in.raw_accel_unit;
    before.y_label = "|m - b| - g (" + in.raw_accel_unit + ")";
    before.series_labels = {"before"};
    before.colors = {"#e08a3c"};
    after.id = "bars-after";
    after.title = "after calibration";
    after.y_label = "|S(m - b)| - g (" + unit_or(acc->output_unit, "calibrated units") + ")";
    after.series_labels = {"after"};
    after.colors = {"#2a7ab9"};
    for (const PoseRow& r : rows) {
      before.categories.push_back(r.label);
      after.categories.push_back(r.label);
      before.values.push_back({r.bias_removed.norm() - g_in});
      after.values.push_back({r.cal.mean.norm() - acc->gravity});
    }
    h += "<p class=\"how\">" + before_title +
         "; after: |S (m &minus; b)| &minus; g with g = " + escape(num(acc->gravity)) +
         ". Each bar is one pose's mean m; the after bars should be near zero (the scales "
         "differ).</p>\n";
    h += "<figure class=\"plot\" id=\"fig-bars-before\">" + before.render() + "</figure>\n";
    h += "<figure class=\"plot\" id=\"fig-bars-after\">" + after.render() + "</figure>\n";
  } else {
    h += "<p class=\"how\">No accelerometer calibration: raw statistics only.</p>\n";
  }
  return h + "</section>\n";
}

// The reference tool's table: per pose, before and after.
std::string pose_table_section(const ReportInput& in, const std::vector<PoseRow>& rows) {
  if (rows.empty()) return {};
  const std::optional<CalibrationBlock>& acc = in.calibration.accelerometer;
  std::string h = "<section id=\"pose-table-section\">\n";
  h += "<h2>Parameter table of the poses (reference method)</h2>\n<table class=\"poses\" "
       "id=\"pose-table\">\n"
       "<thead><tr><th rowspan=\"2\">pose</th><th rowspan=\"2\">quantity</th>"
       "<th colspan=\"3\">before (raw)</th><th colspan=\"3\">after (calibrated)</th></tr>\n"
       "<tr><th>x</th><th>y</th><th>z</th><th>x</th><th>y</th><th>z</th></tr></thead>\n<tbody>\n";
  const Vec3 none = Vec3::Constant(std::nan(""));
  for (const PoseRow& r : rows) {
    struct Line {
      const char* what;
      Vec3 before, after;
      int digits_before, digits_after;
    };
    const bool full = acc && r.cal_full;
    const std::vector<Line> lines = {
        {"mean", r.raw.mean, acc ? r.cal.mean : none, 7, 6},
        {"min", r.raw.min, full ? r.cal.min : none, 7, 6},
        {"max", r.raw.max, full ? r.cal.max : none, 7, 6},
        {"u_A", r.raw.u_a, full ? r.cal.u_a : none, 3, 3},
        {"2 u_A", r.raw.u_a2(), full ? r.cal.u_a2() : none, 3, 3},
        {"3 u_A", r.raw.u_a3(), full ? r.cal.u_a3() : none, 3, 3},
        {"angle between axes (deg; before: of m - b)", acc ? angles_deg(r.bias_removed) : none,
         acc ? angles_deg(r.cal.mean) : none, 5, 5}};
    for (std::size_t i = 0; i < lines.size(); ++i) {
      h += "<tr" + std::string(i == 0 ? " class=\"first\"" : "") + ">";
      if (i == 0)
        h += "<th rowspan=\"" + std::to_string(lines.size()) + "\">" + escape(r.label) +
             "<br><small>n = " + std::to_string(r.raw.count) + "</small></th>";
      h += "<td>" + escape(lines[i].what) + "</td>" +
           vec_cells(lines[i].before, lines[i].digits_before) +
           vec_cells(lines[i].after, lines[i].digits_after) + "</tr>\n";
    }
  }
  h += "</tbody></table>\n";
  if (acc && !rows.empty() && !rows[0].cal_full)
    h += "<p class=\"how\">Calibrated statistics other than the mean need the samples (no "
         "recording given).</p>\n";
  return h + "</section>\n";
}

// The two hemispheres of a set of directions.
std::string hemispheres_svg(const ReportSphere& s) {
  const double R = 125.0, W = 760.0, H = 320.0;
  svg::Canvas c(W, H, s.title);
  c.text(10.0, 18.0, s.title, "plot-title", "start", 13.0);
  const double cx[2] = {W / 4.0, 3.0 * W / 4.0}, cy = 170.0;
  std::size_t count[2] = {0, 0};
  std::vector<Vec3> dirs;
  for (const Vec3& d : s.directions)
    if (d.allFinite() && d.norm() > 0.0) dirs.push_back(d.normalized());
  const std::size_t step = s.max_points == 0 || dirs.size() <= s.max_points
                               ? 1
                               : (dirs.size() + s.max_points - 1) / s.max_points;
  for (int h = 0; h < 2; ++h) {
    c.begin_group(h == 0 ? "hemisphere upper" : "hemisphere lower");
    c.circle(cx[h], cy, R, "hemisphere-disc", "#fafafa", "#555");
    for (double deg : {30.0, 60.0}) {
      const double r = R * std::sqrt(1.0 - std::cos(deg * kRadPerDeg));
      c.circle(cx[h], cy, r, "ring", "none", "#ccc");
    }
    c.line(cx[h] - R, cy, cx[h] + R, cy, "axis", "#bbb", 1.0);
    c.line(cx[h], cy - R, cx[h], cy + R, "axis", "#bbb", 1.0);
    // upper seen from +z: +x right, +y up; lower seen from -z: +x left, +y up
    const double xs = h == 0 ? 1.0 : -1.0;
    c.text(cx[h] + xs * (R + 12.0), cy + 4.0, "+x", "axis-name", "middle", 11.0);
    c.text(cx[h], cy - R - 6.0, "+y", "axis-name", "middle", 11.0);
    c.text(cx[h], cy, h == 0 ? "+z" : "-z", "axis-name", "middle", 10.0, 0.0, "#888");
    for (std::size_t i = 0; i < dirs.size(); i += step) {
      const Vec3& d = dirs[i];
      if ((d.z() >= 0.0) != (h == 0)) continue;
      const double rr = std::sqrt(std::max(0.0, 1.0 - std::abs(d.z())));
      const double rho = std::hypot(d.x(), d.y());
      const double ux = rho > 0 ? d.x() / rho : 0.0, uy = rho > 0 ? d.y() / rho : 0.0;
      char tip[96];
      std::snprintf(tip, sizeof tip, "(%.3f, %.3f, %.3f)", d.x(), d.y(), d.z());
      c.circle(cx[h] + xs * R * rr * ux, cy - R * rr * uy, 3.2, "direction", kAxisColor[2 - h],
               "#fff", dirs.size() / step <= 300 ? std::string_view(tip) : std::string_view());
      ++count[h];
    }
    c.end_group();
    const std::string caption = std::string(h == 0 ? "upper hemisphere (z >= 0), seen from +z"
                                                   : "lower hemisphere (z < 0), seen from -z") +
                                ": " + std::to_string(count[h]) + " shown";
    c.text(cx[h], cy + R + 22.0, caption, "hemisphere-label", "middle", 10.5);
  }
  std::string cov = s.coverage_text;
  if (cov.empty() && s.coverage) cov = "coverage " + num(*s.coverage, 3);
  if (cov.empty()) cov = "the fit reports no coverage";
  cov += " (" + std::to_string(dirs.size()) + " directions" +
         (step > 1 ? ", every " + std::to_string(step) + "th drawn" : std::string()) + ")";
  c.text(W - 10.0, 18.0, cov, "coverage", "end", 11.0);
  return c.str();
}

std::string figure_text(const NoiseFigure& f) {
  if (f.status != NoiseFigureStatus::ok || !f.value) return "not reached";
  char b[64];
  std::snprintf(b, sizeof b, "%.3e (+-%.2g %%)", *f.value, 100.0 * f.rel_error);
  return b;
}

std::string noise_section(const ReportInput& in) {
  if (in.noise.empty()) return {};
  std::string h =
      "<section id=\"noise\"><h2>Noise: Allan deviation</h2>\n<p class=\"how\">Log-log: "
      "the points are the overlapping Allan deviation per axis; the dashed line of "
      "slope &minus;&frac12; is the white noise N (read at &tau; = 1 s), the dotted "
      "line of slope +&frac12; the rate random walk K (at &tau; = 3 s), the short "
      "solid line the bias instability level 0.664 B at the minimum.</p>\n";
  int k = 0;
  std::string notes;  // after the figures (they sit side by side on a wide screen)
  for (const ReportNoise& nz : in.noise) {
    const std::string& u = nz.model.unit;
    svg::Plot p;
    p.id = "allan-" + std::to_string(k++);
    p.title = "Allan deviation, " + nz.sensor + " (" + u + ")";
    p.x_label = "cluster time tau (s)";
    p.y_label = "Allan deviation (" + u + ")";
    p.log_x = p.log_y = true;
    p.height = 300.0;
    double tlo = nz.model.sample_rate_hz > 0 ? 1.0 / nz.model.sample_rate_hz : 0.01;
    double thi = nz.model.duration_s > 0 ? nz.model.duration_s / 2.0 : 100.0;
    if (nz.curves)
      for (const auto& curve : nz.curves->curves)
        if (!curve.empty()) {
          tlo = std::min(tlo, curve.front().tau_s);
          thi = std::max(thi, curve.back().tau_s);
        }
    if (nz.curves) {
      for (std::size_t c = 0; c < nz.curves->curves.size(); ++c) {
        svg::Series s;
        s.label = c < nz.curves->channels.size() ? nz.curves->channels[c] : "";
        s.color = kAxisColor[c % 3];
        s.markers = true;
        for (const AllanPoint& pt : nz.curves->curves[c]) {
          s.x.push_back(pt.tau_s);
          s.y.push_back(pt.adev);
        }
        p.series.push_back(std::move(s));
      }
    }
    for (std::size_t a = 0; a < nz.model.axes.size(); ++a) {
      const AxisNoise& ax = nz.model.axes[a];
      const std::string col = kAxisColor[a % 3];
      if (ax.white_noise.status == NoiseFigureStatus::ok && ax.white_noise.value) {
        const double n = *ax.white_noise.value;
        p.series.push_back(
            {"", col, {tlo, thi}, {n / std::sqrt(tlo), n / std::sqrt(thi)}, "6 3", 1.0});
      }
      if (ax.rate_random_walk.status == NoiseFigureStatus::ok && ax.rate_random_walk.value) {
        const double kk = *ax.rate_random_walk.value;
        p.series.push_back({"",
                            col,
                            {tlo, thi},
                            {kk * std::sqrt(tlo / 3.0), kk * std::sqrt(thi / 3.0)},
                            "2 3",
                            1.0});
      }
      if (ax.bias_instability.status == NoiseFigureStatus::ok && ax.bias_instability.value &&
          ax.bias_instability.tau_s > 0) {
        const double b = 0.664 * *ax.bias_instability.value, t = ax.bias_instability.tau_s;
        p.series.push_back({"", col, {t / 4.0, t * 4.0}, {b, b}, "", 2.0});
      }
    }
    // y range from the curves (the lines may run far beyond them)
    double ylo = HUGE_VAL, yhi = -HUGE_VAL;
    for (const svg::Series& s : p.series)
      if (!s.label.empty() || !nz.curves)
        for (double y : s.y)
          if (std::isfinite(y) && y > 0) {
            ylo = std::min(ylo, y);
            yhi = std::max(yhi, y);
          }
    if (ylo <= yhi) {
      p.y_min = ylo / 3.0;
      p.y_max = yhi * 3.0;
    }
    p.x_min = tlo;
    p.x_max = thi;
    p.series.push_back({"N: slope -1/2", "#666", {}, {}, "6 3", 1.0});
    p.series.push_back({"K: slope +1/2", "#666", {}, {}, "2 3", 1.0});
    p.series.push_back({"0.664 B", "#666", {}, {}, "", 2.0});
    h += "<figure class=\"plot\" id=\"fig-" + p.id + "\">" + p.render();
    svg::TextTable t;
    t.title = "noise model, " + nz.sensor;
    t.header = {"axis", "N (" + u + "/sqrt(Hz))", "B (" + u + ")", "K (" + u + "/s/sqrt(Hz))"};
    t.column_width = 190.0;
    t.first_column_width = 80.0;
    for (const AxisNoise& ax : nz.model.axes)
      t.rows.push_back({ax.channel, figure_text(ax.white_noise), figure_text(ax.bias_instability),
                        figure_text(ax.rate_random_walk)});
    h += t.render() + "</figure>\n";
    for (const AxisNoise& ax : nz.model.axes)
      for (const NoiseFigure* f : {&ax.white_noise, &ax.bias_instability, &ax.rate_random_walk})
        if (f->status != NoiseFigureStatus::ok && !f->note.empty())
          notes += "<p class=\"note\">" + escape(nz.sensor) + " " + escape(ax.channel) + ": " +
                   escape(f->note) + "</p>\n";
  }
  return h + notes + "</section>\n";
}

std::string parameters_section(const ReportInput& in) {
  std::string h = "<section id=\"parameters\"><h2>Parameters</h2>\n";
  if (in.parameters.empty()) return h + "<p>No parameters given.</p></section>\n";
  h += "<p class=\"how\">calibrated = S (raw &minus; b). The 1-&sigma; columns are the method's "
       "own uncertainty; &ldquo;&mdash;&rdquo; where the method gives none.</p>\n"
       "<table class=\"params\" id=\"parameter-table\"><thead><tr><th>parameter</th><th>unit</th>"
       "<th>x</th><th>y</th><th>z</th><th>1&sigma; x</th><th>1&sigma; y</th><th>1&sigma; z</th>"
       "</tr></thead>\n<tbody>\n";
  for (const ReportParameter& p : in.parameters) {
    h += "<tr><th>" + escape(p.name) + "</th><td>" + escape(p.unit) + "</td>";
    for (std::size_t i = 0; i < 3; ++i)
      h +=
          "<td class=\"num\">" + (i < p.values.size() ? escape(num(p.values[i], 8)) : "") + "</td>";
    for (std::size_t i = 0; i < 3; ++i)
      h += "<td class=\"num sigma\">" +
           (i < p.sigmas.size() ? escape(num(p.sigmas[i], 3)) +
                                      (p.sigma_unit.empty() ? "" : " " + escape(p.sigma_unit))
                                : std::string("&mdash;")) +
           "</td>";
    h += "</tr>\n";
  }
  return h + "</tbody></table></section>\n";
}

const char* kCss = R"(
body { font-family: sans-serif; color: #222; max-width: 800px; margin: 1.2em auto; padding: 0 10px; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; }
h2 { font-size: 1.2em; border-bottom: 1px solid #bbb; margin-top: 1.6em; }
h3 { font-size: 1.0em; }
dl.summary { display: grid; grid-template-columns: max-content auto; gap: 2px 14px; }
dl.summary dt { font-weight: bold; }
dl.summary dd { margin: 0; }
.warnings { border: 1px solid #d9a400; background: #fff7d6; padding: 4px 12px; margin: 1em 0; }
.warnings h2 { border: none; margin: 0.3em 0; font-size: 1.05em; }
.how { color: #444; font-size: 0.9em; }
.note { color: #555; font-size: 0.85em; margin: 0.2em 0; }
figure.plot { margin: 0.6em 0; }
table { border-collapse: collapse; font-size: 0.8em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 2px 6px; }
table.params td:nth-child(2) { white-space: nowrap; }
ul.notes { font-size: 0.9em; }
thead th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.first td, tr.first th { border-top: 2px solid #888; }
svg { max-width: 100%; height: auto; }
footer { margin-top: 2em; color: #777; font-size: 0.8em; }
@media screen and (min-width: 1500px) {
  body { max-width: 1620px; }
  section#time, section#poses, section#directions, section#noise { display: grid; grid-template-columns: 1fr 1fr; gap: 0 28px; }
  section#time > :not(figure), section#poses > :not(figure), section#directions > :not(figure),
  section#noise > :not(figure) { grid-column: 1 / -1; }
}
@media print { body { max-width: none; } section, figure, table { break-inside: avoid; } }
)";

}  // namespace

std::vector<ReportParameter> block_parameters(const std::string& block,
                                              const CalibrationBlock& value) {
  std::vector<ReportParameter> out;
  const std::string in_unit = unit_or(value.input_unit, "raw");
  for (int i = 0; i < 3; ++i)
    out.push_back({block + " S row " + std::to_string(i + 1),
                   unit_or(value.output_unit, "out") + " per " + in_unit,
                   {value.cal.S(i, 0), value.cal.S(i, 1), value.cal.S(i, 2)},
                   {},
                   {}});
  out.push_back(
      {block + " bias b", in_unit, {value.cal.b.x(), value.cal.b.y(), value.cal.b.z()}, {}, {}});
  if (value.g_sensitivity)
    for (int i = 0; i < 3; ++i)
      out.push_back({block + " K_ga row " + std::to_string(i + 1),
                     in_unit + " per accel unit",
                     {(*value.g_sensitivity)(i, 0), (*value.g_sensitivity)(i, 1),
                      (*value.g_sensitivity)(i, 2)},
                     {},
                     {}});
  return out;
}

namespace {

std::vector<double> v3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
std::vector<double> row3(const Mat3& m, int i) { return {m(i, 0), m(i, 1), m(i, 2)}; }

void add_matrix(std::vector<ReportParameter>& out, const std::string& name, const std::string& unit,
                const Mat3& m, const Mat3* sigma) {
  for (int i = 0; i < 3; ++i)
    out.push_back({name + " row " + std::to_string(i + 1),
                   unit,
                   row3(m, i),
                   sigma ? row3(*sigma, i) : std::vector<double>{},
                   {}});
}

void append(std::vector<ReportParameter>& to, const std::vector<ReportParameter>& more) {
  to.insert(to.end(), more.begin(), more.end());
}

}  // namespace

std::vector<ReportParameter> six_position_parameters(const SixPositionResult& s) {
  std::vector<ReportParameter> out;
  const bool u = s.has_uncertainty;
  add_matrix(out, "accelerometer S", "per raw", s.calibration.S, u ? &s.uncertainty.S : nullptr);
  out.push_back({"accelerometer bias b",
                 "raw",
                 v3(s.calibration.b),
                 u ? v3(s.uncertainty.bias) : std::vector<double>{},
                 {}});
  out.push_back({"Ferraris K (sensitivity)",
                 "raw per g",
                 v3(s.ferraris.k),
                 u ? v3(s.uncertainty.k) : std::vector<double>{},
                 {}});
  return out;
}

std::vector<ReportParameter> gram_schmidt_parameters(const GramSchmidtResult& g) {
  std::vector<ReportParameter> out;
  const bool u = g.has_uncertainty;
  const std::vector<double> none;
  add_matrix(out, "accelerometer S", "per raw", g.calibration.S, u ? &g.uncertainty.S : nullptr);
  out.push_back(
      {"accelerometer bias b", "raw", v3(g.calibration.b), u ? v3(g.uncertainty.bias) : none, {}});
  out.push_back({"sensitivity |row of M| / g", "raw per g", v3(g.sensitivity),
                 u ? v3(g.uncertainty.sensitivity_ppm) : none, "ppm"});
  out.push_back({"angles x-y, x-z, y-z before",
                 "deg",
                 v3(Vec3(g.axis_angles_before_rad * kDegPerRad)),
                 u ? v3(Vec3(g.uncertainty.axis_angles_rad * kDegPerRad)) : none,
                 {}});
  out.push_back({"angles x-y, x-z, y-z after",
                 "deg",
                 v3(Vec3(g.axis_angles_after_rad * kDegPerRad)),
                 none,
                 {}});
  out.push_back({"mounting roll, pitch, yaw",
                 "deg",
                 v3(Vec3(g.mounting_rpy_rad * kDegPerRad)),
                 u ? v3(Vec3(g.uncertainty.mounting_rpy_rad * kDegPerRad)) : none,
                 {}});
  return out;
}

std::vector<ReportParameter> multi_position_parameters(const MultiPositionResult& f) {
  std::vector<ReportParameter> out;
  add_matrix(out, "accelerometer S", "per raw", f.calibration.S, nullptr);
  out.push_back(
      {"accelerometer bias b", "raw", v3(f.calibration.b), v3(f.uncertainty.bias_sigma), {}});
  out.push_back(
      {"scale K (imu_tk)", "per raw", v3(f.imu_tk.k), v3(f.uncertainty.scale_sigma_ppm), "ppm"});
  out.push_back({"non-orthogonality",
                 "deg",
                 v3(f.nonorthogonality_deg),
                 v3(f.uncertainty.nonorthogonality_sigma_deg),
                 {}});
  return out;
}

std::vector<ReportParameter> ellipsoid_parameters(const EllipsoidFit& f, const std::string& block) {
  std::vector<ReportParameter> out;
  const bool u = f.has_uncertainty;
  add_matrix(out, block + " S = A^-1", "per raw", f.calibration.S,
             u ? &f.uncertainty.a_inv_sigma : nullptr);
  out.push_back({block + " centre b",
                 "raw",
                 v3(f.calibration.b),
                 u ? v3(f.uncertainty.center_sigma) : std::vector<double>{},
                 {}});
  out.push_back({block + " radii", "raw", v3(f.radii), {}, {}});
  return out;
}

std::vector<ReportParameter> ferraris_gyro_parameters(const FerrarisResult& f) {
  std::vector<ReportParameter> out;
  add_matrix(out, "gyroscope S", to_string(f.gyro_output_unit) + std::string(" per raw"),
             f.gyro.triad.S, &f.gyro_S_sigma);
  out.push_back({"gyroscope bias b", "raw", v3(f.gyro.triad.b), v3(f.gyro_bias_sigma), {}});
  add_matrix(out, "gyroscope K_ga", "raw per accel unit", f.gyro.g_sensitivity,
             &f.g_sensitivity_sigma);
  return out;
}

std::vector<ReportParameter> gyro_multi_position_parameters(const GyroMultiPositionResult& g) {
  std::vector<ReportParameter> out;
  add_matrix(out, "gyroscope S", "per raw", g.calibration.S, &g.uncertainty.S_sigma);
  out.push_back({"gyroscope bias b", "raw", v3(g.calibration.b), v3(g.uncertainty.bias_sigma), {}});
  return out;
}

ReportSphere multi_position_sphere(const MultiPositionResult& f,
                                   const std::vector<Vec3>& raw_means) {
  ReportSphere s;
  s.title = "accelerometer pose directions (calibrated)";
  for (const Vec3& m : raw_means) s.directions.push_back(f.calibration.apply(m));
  s.coverage = f.coverage;
  char b[128];
  std::snprintf(b, sizeof b, "coverage %.2f, %d of 8 octants, %zu distinct directions", f.coverage,
                f.octants_covered, f.distinct_directions);
  s.coverage_text = b;
  return s;
}

void add_still_detection(ReportInput& in, const StillDetection& d, const Recording& rec,
                         const std::vector<SampleRange>& used) {
  const auto t_of = [&](std::size_t i) {
    return rec.t_s.empty() ? 0.0 : rec.t_s[std::min(i, rec.t_s.size() - 1)];
  };
  for (const StillInterval& iv : d.intervals) {
    bool is_pose = false;
    for (const SampleRange& u : used)
      is_pose = is_pose || (iv.begin < u.second && u.first < iv.end);
    if (!is_pose) in.spans.push_back({iv.t_begin_s, iv.t_end_s, "still", ReportSpanKind::still});
  }
  for (const RejectedInterval& r : d.rejected)
    in.spans.push_back({t_of(r.begin), t_of(r.end > 0 ? r.end - 1 : 0), "rejected: " + r.reason,
                        ReportSpanKind::rejected});
  char b[256];
  std::snprintf(b, sizeof b,
                "still detection: %zu intervals (%zu rejected), window %zu samples, accel variance "
                "threshold %.4g",
                d.intervals.size(), d.rejected.size(), d.window_samples, d.accel_threshold);
  in.notes.push_back(std::string(b) + " (" + d.threshold_source + ")");
}

void add_session_result(ReportInput& in, const SessionResult& r) {
  const char* method = to_string(r.method);
  if (in.method.empty()) in.method = std::string("session ") + method;
  CalibrationBlock acc(r.calibration, r.gravity, std::string("session ") + method);
  if (r.gravity == 1.0) acc.output_unit = "g";
  in.calibration.accelerometer = acc;
  if (r.ferraris) {
    CalibrationBlock g(r.ferraris->gyro.triad, 1.0, std::string("session ") + method);
    g.g_sensitivity = r.ferraris->gyro.g_sensitivity;
    g.output_unit = to_string(r.ferraris->gyro_output_unit);
    in.calibration.gyroscope = g;
  }
  int turn = 0;
  for (const SessionCapture& c : r.captures) {
    std::string label;
    if (c.turn) {
      label = std::string("turn ") + "xyz"[std::min(turn++, 2)];
      in.spans.push_back({c.t_begin_s, c.t_end_s, label, ReportSpanKind::turn});
      continue;
    }
    if (r.method == SessionMethod::multi_position) {
      label = "pose " + std::to_string(c.pose + 1);
    } else if (r.method == SessionMethod::gram_schmidt) {
      label = c.pose == 0 ? "+X up" : c.pose == 1 ? "+Y up" : "+Z up";
    } else {
      label = to_string(static_cast<CanonicalPose>(c.pose));
    }
    if (c.manual) label += " (manual)";
    in.spans.push_back({c.t_begin_s, c.t_end_s, label, ReportSpanKind::pose});
    ReportPose p;
    p.label = label;
    p.t_begin_s = c.t_begin_s;
    p.t_end_s = c.t_end_s;
    p.raw = c.raw;
    in.poses.push_back(p);
  }
  if (r.gram_schmidt) {
    append(in.parameters, gram_schmidt_parameters(*r.gram_schmidt));
  } else if (r.six_position) {
    append(in.parameters, six_position_parameters(*r.six_position));
  } else if (r.multi_position) {
    append(in.parameters, multi_position_parameters(*r.multi_position));
    std::vector<Vec3> means;
    for (const SessionCapture& c : r.captures)
      if (!c.turn) means.push_back(c.raw.mean);
    in.spheres.push_back(multi_position_sphere(*r.multi_position, means));
  } else if (r.ferraris) {
    append(in.parameters, six_position_parameters(r.ferraris->accel));
  }
  if (r.ferraris) {
    const auto g = ferraris_gyro_parameters(*r.ferraris);
    in.parameters.insert(in.parameters.end(), g.begin(), g.end());
  }
  char q[200];
  std::snprintf(
      q, sizeof q,
      "residual |S (m - b)| - g over the %zu pose means: RMS %.3g (max %.3g); raw RMS %.3g",
      r.quality.count, r.quality.rms_after, r.quality.max_abs_after, r.quality.rms_before);
  in.notes.emplace_back(q);
  in.warnings.insert(in.warnings.end(), r.warnings.begin(), r.warnings.end());
}

Result<std::string> build_report_html(const ReportInput& in) {
  auto rows = pose_rows(in);
  if (!rows) return rows.error();
  const Recording* rec = in.recording;
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                  escape(in.title) + "</title>\n<style>" + kCss + "</style>\n</head>\n<body>\n";
  h += "<h1>" + escape(in.title) + "</h1>\n<dl class=\"summary\">\n";
  auto item = [&](const std::string& k, const std::string& v) {
    h += "<dt>" + escape(k) + "</dt><dd>" + escape(v) + "</dd>\n";
  };
  item("method", in.method.empty() ? "not stated" : in.method);
  item("recording", in.input_path.empty() ? "(none)" : in.input_path);
  item("calibration file written", in.output_path.empty() ? "(none)" : in.output_path);
  if (rec != nullptr && !rec->t_s.empty()) {
    std::string ch;
    for (auto [has, name] : {std::pair<bool, const char*>{rec->has_accel(), "accelerometer"},
                             {rec->has_gyro(), "gyroscope"},
                             {rec->has_mag(), "magnetometer"}})
      if (has) ch += (ch.empty() ? "" : ", ") + std::string(name);
    std::string t = std::to_string(rec->size()) + " samples (" + ch + ")";
    if (auto tm = rec->timing(); tm)
      t += ", " + num(tm->duration_s, 5) + " s at " + num(tm->sample_rate_hz, 5) + " Hz";
    item("samples", t);
  }
  std::string blocks;
  for (auto [b, name] : {std::pair<const std::optional<CalibrationBlock>*, const char*>{
                             &in.calibration.accelerometer, "accelerometer"},
                         {&in.calibration.gyroscope, "gyroscope"},
                         {&in.calibration.magnetometer, "magnetometer"}})
    if (b->has_value())
      blocks += (blocks.empty() ? "" : ", ") + std::string(name) +
                ((*b)->method.empty() ? "" : " (" + (*b)->method + ")");
  item("calibration blocks", blocks.empty() ? "none" : blocks);
  h += "</dl>\n";
  h += "<div class=\"warnings\" id=\"warnings\"><h2>Warnings</h2>";
  if (in.warnings.empty()) {
    h += "<p>none</p>";
  } else {
    h += "<ul>";
    for (const std::string& w : in.warnings) h += "<li>" + escape(w) + "</li>";
    h += "</ul>";
  }
  h += "</div>\n";
  if (!in.notes.empty()) {
    h += "<section id=\"notes\"><h2>The run</h2><ul class=\"notes\">";
    for (const std::string& n : in.notes) h += "<li>" + escape(n) + "</li>";
    h += "</ul></section>\n";
  }

  // the recording over time
  if (rec != nullptr && !rec->t_s.empty()) {
    h += "<section id=\"time\"><h2>Recording over time</h2>\n<p class=\"how\">Each line is one "
         "axis (x red, y green, z blue); shaded: green the poses used, blue the turns, grey other "
         "still intervals, red the rejected ones. Long recordings are drawn as the minimum and "
         "maximum of each pixel column.</p>\n";
    // time on x, or the sample index when the file has no usable timestamps
    const bool timed = rec->timing().ok() &&
                       std::adjacent_find(rec->t_s.begin(), rec->t_s.end(), [](double a, double b) {
                         return !(b > a);
                       }) == rec->t_s.end();
    std::vector<double> index;
    if (!timed)
      for (std::size_t i = 0; i < rec->size(); ++i) index.push_back(static_cast<double>(i));
    const std::vector<double>& tx = timed ? rec->t_s : index;
    const std::string x_label = !timed                    ? "sample index (no timestamps)"
                                : in.time_is_sample_index ? "sample index (no time column)"
                                                          : "time (s)";
    const std::vector<svg::Span> spans = timed ? plot_spans(in) : std::vector<svg::Span>{};
    std::vector<Vec3> acc_cal;
    const auto& cal = in.calibration;
    struct Triad {
      const char* id;
      const char* name;
      const std::vector<Vec3>* raw;
      const std::optional<CalibrationBlock>* block;
      const std::string* raw_unit;
    };
    for (const Triad& tr :
         {Triad{"accel", "accelerometer", &rec->accel, &cal.accelerometer, &in.raw_accel_unit},
          Triad{"gyro", "gyroscope", &rec->gyro, &cal.gyroscope, &in.raw_gyro_unit},
          Triad{"mag", "magnetometer", &rec->mag, &cal.magnetometer, &in.raw_mag_unit}}) {
      if (tr.raw->empty()) continue;
      const bool mag_line = std::string(tr.id) != "gyro";
      h += "<figure class=\"plot\" id=\"fig-" + std::string(tr.id) + "-raw\">" +
           triad_plot(std::string(tr.id) + "-raw", std::string(tr.name) + ", raw",
                      std::string(tr.name) + " (" + *tr.raw_unit + ")", x_label, tx, *tr.raw, false,
                      spans, in.plot_columns) +
           "</figure>\n";
      if (!tr.block->has_value()) {
        h += "<p class=\"note\">No " + std::string(tr.name) +
             " block in the calibration: raw only.</p>\n";
        continue;
      }
      const CalibrationBlock& b = **tr.block;
      std::vector<Vec3> c(tr.raw->size());
      const bool with_kga = b.g_sensitivity && !acc_cal.empty() && acc_cal.size() == c.size();
      if (b.g_sensitivity && !with_kga)
        h += "<p class=\"note\">The gyroscope block has a g-sensitivity K_ga but no calibrated "
             "accelerometer goes with it here: drawn without K_ga.</p>\n";
      for (std::size_t i = 0; i < c.size(); ++i)
        c[i] = with_kga ? GyroCalibration{b.cal, *b.g_sensitivity}.apply((*tr.raw)[i], acc_cal[i])
                        : b.cal.apply((*tr.raw)[i]);
      h += "<figure class=\"plot\" id=\"fig-" + std::string(tr.id) + "-cal\">" +
           triad_plot(std::string(tr.id) + "-cal", std::string(tr.name) + ", calibrated",
                      std::string(tr.name) + " (" + unit_or(b.output_unit, "calibrated") + ")",
                      x_label, tx, c, mag_line, spans, in.plot_columns) +
           "</figure>\n";
      if (std::string(tr.id) == "accel") acc_cal = std::move(c);
    }
    h += "</section>\n";
  }

  h += section_poses(in, *rows);
  const std::string pose_table = pose_table_section(in, *rows);

  if (!in.spheres.empty()) {
    h += "<section id=\"directions\"><h2>Directions on the sphere</h2>\n<p class=\"how\">Each dot "
         "is "
         "one direction in the sensor frame; left the upper hemisphere seen from above, right the "
         "lower one seen from below (equal-area; rings at 30&deg; and 60&deg; from the pole). A "
         "good fit has dots spread over both.</p>\n";
    int i = 0;
    for (const ReportSphere& s : in.spheres) {
      h += "<figure class=\"plot\" id=\"fig-sphere-" + std::to_string(i) + "\">" +
           hemispheres_svg(s) + "</figure>\n";
      ++i;
    }
    h += "</section>\n";
  }

  h += parameters_section(in);
  h += noise_section(in);
  h += pose_table;
  h += "<footer>imucal " + escape(version_string()) + "</footer>\n</body>\n</html>\n";
  return h;
}

Status write_report_html(const std::string& path, const std::string& option,
                         const ReportInput& in) {
  auto page = build_report_html(in);
  if (!page) return make_error(page.error().code, option + ": " + page.error().message);
  if (auto st = write_file_atomic(path, *page); !st)
    return make_error(st.error().code, option + " " + path + ": " + st.error().message);
  return {};
}

}  // namespace imucal::examples
