// The SVG writer of the example tools' reports (see svg.hpp).
#include "imucal_examples/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace imucal::examples::svg {
namespace {

constexpr double kClamp = 1e6;

bool finite(double a) { return std::isfinite(a); }
bool finite(double a, double b) { return std::isfinite(a) && std::isfinite(b); }

std::string attr(std::string_view name, std::string_view value) {
  return " " + std::string(name) + "=\"" + escape(value) + "\"";
}

std::string attr(std::string_view name, double value) {
  return " " + std::string(name) + "=\"" + coord(value) + "\"";
}

// Rough width of a text in user units (for layout only).
double text_width(std::string_view s, double size) {
  return 0.58 * size * static_cast<double>(s.size());
}

// The finite range of values (positive only for a log axis).
bool data_range(const std::vector<const std::vector<double>*>& values, bool log, double& lo,
                double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (const auto* v : values)
    for (double a : *v) {
      if (!finite(a) || (log && a <= 0.0)) continue;
      lo = std::min(lo, a);
      hi = std::max(hi, a);
    }
  return lo <= hi;
}

// Widens a degenerate range and pads a linear one to its outer ticks.
void settle_range(double& lo, double& hi, bool log) {
  if (log) {
    if (hi <= lo) {
      lo /= 2.0;
      hi *= 2.0;
    }
    lo = std::pow(10.0, std::floor(std::log10(lo)));
    hi = std::pow(10.0, std::ceil(std::log10(hi)));
    if (hi <= lo) hi = lo * 10.0;
    return;
  }
  if (hi <= lo) {
    const double d = lo == 0.0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= d;
    hi += d;
  }
  const double pad = 0.04 * (hi - lo);
  lo -= pad;
  hi += pad;
}

struct Axis {
  double lo = 0.0, hi = 1.0, p0 = 0.0, p1 = 1.0;
  bool log = false;
  double map(double v) const {
    if (log) {
      if (!(v > 0.0)) return std::nan("");
      return p0 + (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo)) * (p1 - p0);
    }
    return p0 + (v - lo) / (hi - lo) * (p1 - p0);
  }
};

std::string tick_text(double v, bool log) {
  if (log) {
    const double e = std::round(std::log10(v));
    if (e >= -2 && e <= 3) return number(v, 4);
    char b[32];
    std::snprintf(b, sizeof b, "1e%d", static_cast<int>(e));
    return b;
  }
  return number(std::abs(v) < 1e-12 ? 0.0 : v, 6);
}

struct LegendEntry {
  std::string label, color, dash;
};

void legend(Canvas& c, const std::vector<LegendEntry>& entries, double x_end, double y) {
  double w = 0.0;
  for (const auto& e : entries) w += 26.0 + text_width(e.label, 10.5) + 10.0;
  double x = std::max(4.0, x_end - w);
  c.begin_group("legend");
  for (const auto& [label, color, dash] : entries) {
    c.line(x, y - 3.5, x + 20.0, y - 3.5, "legend-swatch", color, 2.0, dash);
    c.text(x + 24.0, y, label, "legend-label", "start", 10.5);
    x += 26.0 + text_width(label, 10.5) + 10.0;
  }
  c.end_group();
}

}  // namespace

namespace {

// Length of the valid UTF-8 sequence at text[i] (1 to 4), or 0 when it is not one.
std::size_t utf8_length(std::string_view text, std::size_t i) {
  const auto u = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = u(i);
  std::size_t n = c < 0x80           ? 1
                  : (c >> 5) == 0x6  ? 2
                  : (c >> 4) == 0xE  ? 3
                  : (c >> 3) == 0x1E ? 4
                                     : 0;
  if (n == 0 || i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((u(i + k) & 0xC0) != 0x80) return 0;
  if (n == 2 && c < 0xC2) return 0;                       // overlong
  if (n == 3 && c == 0xE0 && u(i + 1) < 0xA0) return 0;   // overlong
  if (n == 3 && c == 0xED && u(i + 1) >= 0xA0) return 0;  // surrogates
  if (n == 4 && (c > 0xF4 || (c == 0xF0 && u(i + 1) < 0x90) || (c == 0xF4 && u(i + 1) >= 0x90)))
    return 0;
  return n;
}

}  // namespace

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (static_cast<unsigned char>(ch) >= 0x80) {  // UTF-8 kept, other bytes become '?'
      const std::size_t n = utf8_length(text, i);
      if (n == 0) {
        out += '?';
      } else {
        out.append(text.substr(i, n));
        i += n - 1;
      }
      continue;
    }
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20 && ch != '\t' && ch != '\n' && ch != '\r')
          out += '?';
        else
          out += ch;
    }
  }
  return out;
}

std::string coord(double v) {
  if (!finite(v)) v = 0.0;  // never reached through the writer: it checks first
  v = std::clamp(v, -kClamp, kClamp);
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  std::string s = b;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

std::string number(double v, int digits) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", std::clamp(digits, 1, 17), v);
  return b;
}

namespace {
int max_tick_limit(int max_ticks) { return std::clamp(max_ticks, 2, 100); }
}  // namespace

std::vector<double> linear_ticks(double lo, double hi, int max_ticks) {
  std::vector<double> out;
  if (!finite(lo, hi) || !(lo < hi) || max_ticks < 2) return out;
  const double raw = (hi - lo) / (max_ticks - 1);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  // the nice step nearest to the raw one (in ratio): about max_ticks ticks, never fewer than ~4
  double step = p;
  for (double m : {2.0, 5.0, 10.0})
    if (std::abs(std::log(m * p / raw)) < std::abs(std::log(step / raw))) step = m * p;
  if (!(step > 0.0) || !finite(step)) return out;
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (int i = 0; i < 4 * max_tick_limit(max_ticks); ++i) {
    const double t = first + i * step;
    if (t > hi + step * 1e-9) break;
    out.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  }
  return out;
}

std::vector<double> log_ticks(double lo, double hi) {
  std::vector<double> out;
  if (!finite(lo, hi) || !(lo > 0.0) || !(lo < hi)) return out;
  for (int e = static_cast<int>(std::ceil(std::log10(lo) - 1e-9));
       e <= static_cast<int>(std::floor(std::log10(hi) + 1e-9)) && out.size() < 400; ++e)
    out.push_back(std::pow(10.0, e));
  return out;
}

Canvas::Canvas(double width, double height, std::string_view label)
    : width_(finite(width) && width > 0 ? width : 100.0),
      height_(finite(height) && height > 0 ? height : 100.0),
      label_(label) {}

void Canvas::line(double x1, double y1, double x2, double y2, std::string_view cls,
                  std::string_view stroke, double stroke_width, std::string_view dash) {
  if (!finite(x1, y1) || !finite(x2, y2)) return;
  body_ += "<line" + attr("class", cls) + attr("x1", x1) + attr("y1", y1) + attr("x2", x2) +
           attr("y2", y2) + attr("stroke", stroke) + attr("stroke-width", stroke_width);
  if (!dash.empty()) body_ += attr("stroke-dasharray", dash);
  body_ += "/>\n";
}

int Canvas::polyline(const std::vector<std::pair<double, double>>& points, std::string_view cls,
                     std::string_view stroke, double stroke_width, std::string_view dash) {
  int written = 0;
  std::string pts;
  int n = 0;
  double lx = 0.0, ly = 0.0;
  auto flush = [&]() {
    if (n >= 2) {
      body_ += "<polyline" + attr("class", cls) + " points=\"" + pts + "\"" + attr("fill", "none") +
               attr("stroke", stroke) + attr("stroke-width", stroke_width) +
               attr("stroke-linejoin", "round");
      if (!dash.empty()) body_ += attr("stroke-dasharray", dash);
      body_ += "/>\n";
      ++written;
    } else if (n == 1) {
      circle(lx, ly, stroke_width, cls, stroke);
      ++written;
    }
    pts.clear();
    n = 0;
  };
  for (const auto& [x, y] : points) {
    if (!finite(x, y)) {
      flush();
      continue;
    }
    if (n > 0) pts += ' ';
    pts += coord(x) + "," + coord(y);
    lx = x;
    ly = y;
    ++n;
  }
  flush();
  return written;
}

void Canvas::rect(double x, double y, double w, double h, std::string_view cls,
                  std::string_view fill, std::string_view tooltip, double opacity) {
  if (!finite(x, y) || !finite(w, h)) return;
  if (w < 0) {
    x += w;
    w = -w;
  }
  if (h < 0) {
    y += h;
    h = -h;
  }
  body_ += "<rect" + attr("class", cls) + attr("x", x) + attr("y", y) + attr("width", w) +
           attr("height", h) + attr("fill", fill);
  if (opacity < 1.0 && finite(opacity)) body_ += attr("fill-opacity", opacity);
  if (tooltip.empty()) {
    body_ += "/>\n";
  } else {
    body_ += "><title>" + escape(tooltip) + "</title></rect>\n";
  }
}

void Canvas::circle(double cx, double cy, double r, std::string_view cls, std::string_view fill,
                    std::string_view stroke, std::string_view tooltip) {
  if (!finite(cx, cy) || !finite(r) || r < 0) return;
  body_ += "<circle" + attr("class", cls) + attr("cx", cx) + attr("cy", cy) + attr("r", r) +
           attr("fill", fill) + attr("stroke", stroke);
  if (tooltip.empty()) {
    body_ += "/>\n";
  } else {
    body_ += "><title>" + escape(tooltip) + "</title></circle>\n";
  }
}

void Canvas::text(double x, double y, std::string_view content, std::string_view cls,
                  std::string_view anchor, double size, double rotate, std::string_view fill) {
  if (!finite(x, y)) return;
  body_ += "<text" + attr("class", cls) + attr("x", x) + attr("y", y) + attr("font-size", size) +
           attr("text-anchor", anchor) + attr("fill", fill);
  if (rotate != 0.0 && finite(rotate))
    body_ += " transform=\"rotate(" + coord(rotate) + " " + coord(x) + " " + coord(y) + ")\"";
  body_ += ">" + escape(content) + "</text>\n";
}

void Canvas::begin_group(std::string_view cls, std::string_view clip_id) {
  body_ += "<g" + attr("class", cls);
  if (!clip_id.empty()) body_ += " clip-path=\"url(#" + escape(clip_id) + ")\"";
  body_ += ">\n";
  ++open_groups_;
}

void Canvas::end_group() {
  if (open_groups_ == 0) return;
  body_ += "</g>\n";
  --open_groups_;
}

void Canvas::clip_rect(std::string_view id, double x, double y, double w, double h) {
  if (!finite(x, y) || !finite(w, h)) return;
  defs_ += "<clipPath" + attr("id", id) + "><rect" + attr("x", x) + attr("y", y) +
           attr("width", w) + attr("height", h) + "/></clipPath>\n";
}

std::string Canvas::str() const {
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\"" + attr("width", width_) +
                  attr("height", height_) + " viewBox=\"0 0 " + coord(width_) + " " +
                  coord(height_) + "\" role=\"img\"" + attr("aria-label", label_) +
                  " font-family=\"sans-serif\">\n<title>" + escape(label_) + "</title>\n";
  if (!defs_.empty()) s += "<defs>\n" + defs_ + "</defs>\n";
  s += body_;
  for (int i = 0; i < open_groups_; ++i) s += "</g>\n";
  return s + "</svg>\n";
}

std::string Plot::render() const {
  Canvas c(width, height, title.empty() ? "plot" : title);
  const double left = 70.0, right = 14.0, top = 38.0, bottom = 42.0;
  const double pw = std::max(10.0, width - left - right),
               ph = std::max(10.0, height - top - bottom);
  std::vector<const std::vector<double>*> xs, ys;
  for (const Series& s : series) {
    xs.push_back(&s.x);
    ys.push_back(&s.y);
  }
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0;
  const bool have_x = data_range(xs, log_x, xlo, xhi);
  const bool have_y = data_range(ys, log_y, ylo, yhi);
  if (x_min && finite(*x_min) && (!log_x || *x_min > 0)) xlo = *x_min;
  if (x_max && finite(*x_max) && (!log_x || *x_max > 0)) xhi = *x_max;
  if (y_min && finite(*y_min) && (!log_y || *y_min > 0)) ylo = *y_min;
  if (y_max && finite(*y_max) && (!log_y || *y_max > 0)) yhi = *y_max;
  const bool have_data = have_x && have_y;
  if (!have_data) {
    xlo = log_x ? 1.0 : 0.0;
    xhi = log_x ? 10.0 : 1.0;
    ylo = log_y ? 1.0 : 0.0;
    yhi = log_y ? 10.0 : 1.0;
  }
  // x: the data's (or the given) range, no padding; y: padded unless both ends are given
  if (log_x || xhi <= xlo) settle_range(xlo, xhi, log_x);
  if (log_y || yhi <= ylo || !(y_min && y_max)) settle_range(ylo, yhi, log_y);
  Axis ax{xlo, xhi, left, left + pw, log_x};
  Axis ay{ylo, yhi, top + ph, top, log_y};

  c.text(left, 16.0, title, "plot-title", "start", 13.0);
  c.clip_rect(id + "-clip", left, top, pw, ph);
  c.rect(left, top, pw, ph, "plot-area", "#fff");
  // spans, under everything
  c.begin_group("spans", id + "-clip");
  int k = 0;
  for (const Span& s : spans) {
    if (!finite(s.x0, s.x1)) continue;
    const double a = ax.map(std::max(std::min(s.x0, s.x1), xlo));
    const double b = ax.map(std::min(std::max(s.x0, s.x1), xhi));
    if (!finite(a, b) || b < a) continue;
    c.rect(a, top, std::max(b - a, 1.0), ph, "span", s.color, s.label, 0.8);
  }
  c.end_group();
  for (const Span& s : spans) {
    if (!finite(s.x0, s.x1) || s.label.empty()) continue;
    const double a = ax.map(std::max(std::min(s.x0, s.x1), xlo));
    const double b = ax.map(std::min(std::max(s.x0, s.x1), xhi));
    if (!finite(a, b) || b < a) continue;
    if (text_width(s.label, 9.5) + 4.0 <= b - a) {  // fits: across the span, two rows
      c.text((a + b) / 2.0, top + 11.0 + 10.0 * (k++ % 2), s.label, "span-label", "middle", 9.5,
             0.0, "#355e35");
    } else {  // narrow: upright along the span's left edge
      c.text((a + b) / 2.0 + 3.0, top + 4.0, s.label, "span-label", "end", 9.0, -90.0, "#355e35");
    }
  }
  // grid and ticks
  const std::vector<double> xt = log_x ? log_ticks(xlo, xhi) : linear_ticks(xlo, xhi, 9);
  const std::vector<double> yt = log_y ? log_ticks(ylo, yhi) : linear_ticks(ylo, yhi, 6);
  c.begin_group("x-ticks");
  for (double t : xt) {
    const double x = ax.map(t);
    c.line(x, top, x, top + ph, "grid", "#e4e4e4", 1.0);
    c.line(x, top + ph, x, top + ph + 4.0, "tick", "#444", 1.0);
    c.text(x, top + ph + 15.0, tick_text(t, log_x), "tick-label", "middle", 10.0);
  }
  c.end_group();
  c.begin_group("y-ticks");
  for (double t : yt) {
    const double y = ay.map(t);
    c.line(left, y, left + pw, y, "grid", "#e4e4e4", 1.0);
    c.line(left - 4.0, y, left, y, "tick", "#444", 1.0);
    c.text(left - 6.0, y + 3.5, tick_text(t, log_y), "tick-label", "end", 10.0);
  }
  c.end_group();
  if (!log_y && ylo < 0.0 && yhi > 0.0)
    c.line(left, ay.map(0.0), left + pw, ay.map(0.0), "zero", "#999", 1.0);
  // the lines
  c.begin_group("series", id + "-clip");
  std::vector<std::pair<double, double>> pts;
  for (const Series& s : series) {
    pts.clear();
    const std::size_t n = std::min(s.x.size(), s.y.size());
    pts.reserve(n);
    for (std::size_t i = 0; i < n; ++i) pts.emplace_back(ax.map(s.x[i]), ay.map(s.y[i]));
    c.polyline(pts, "line", s.color, s.width, s.dash);
    if (s.markers)
      for (const auto& [x, y] : pts) c.circle(x, y, 2.6, "marker", s.color);
  }
  c.end_group();
  if (!have_data)
    c.text(left + pw / 2.0, top + ph / 2.0, "no data", "no-data", "middle", 12.0, 0.0, "#888");
  c.rect(left, top, pw, ph, "frame", "none");
  c.line(left, top + ph, left + pw, top + ph, "axis", "#444", 1.0);
  c.line(left, top, left, top + ph, "axis", "#444", 1.0);
  c.text(left + pw / 2.0, height - 6.0, x_label, "axis-label", "middle", 11.0);
  c.text(14.0, top + ph / 2.0, y_label, "axis-label", "middle", 11.0, -90.0);
  std::vector<LegendEntry> entries;
  for (const Series& s : series)
    if (!s.label.empty()) entries.push_back({s.label, s.color, s.dash});
  if (!entries.empty()) legend(c, entries, left + pw, 30.0);
  return c.str();
}

std::string BarChart::render() const {
  // category labels wider than their group are written slanted, below a deeper margin
  const double left = 70.0, right = 14.0, top = 38.0;
  const double pw = std::max(10.0, width - left - right);
  double widest = 0.0;
  for (const std::string& cat : categories) widest = std::max(widest, text_width(cat, 10.0));
  const bool slant = !categories.empty() &&
                     widest > pw / static_cast<double>(categories.size()) - 4.0;
  const double bottom = slant ? 30.0 + 0.8 * widest : 40.0;
  const double ph = std::max(10.0, height - top - 40.0);
  Canvas c(width, top + ph + bottom, title.empty() ? "bar chart" : title);
  double lo = 0.0, hi = 0.0;
  for (const auto& g : values)
    for (double v : g)
      if (finite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  settle_range(lo, hi, false);
  if (lo > 0.0) lo = 0.0;
  if (hi < 0.0) hi = 0.0;
  Axis ay{lo, hi, top + ph, top, false};
  c.text(left, 16.0, title, "plot-title", "start", 13.0);
  c.rect(left, top, pw, ph, "plot-area", "#fff");
  c.begin_group("y-ticks");
  for (double t : linear_ticks(lo, hi, 6)) {
    const double y = ay.map(t);
    c.line(left, y, left + pw, y, "grid", "#e4e4e4", 1.0);
    c.line(left - 4.0, y, left, y, "tick", "#444", 1.0);
    c.text(left - 6.0, y + 3.5, tick_text(t, false), "tick-label", "end", 10.0);
  }
  c.end_group();
  const std::size_t groups = categories.size();
  const std::size_t per = series_labels.empty() ? 1 : series_labels.size();
  const double gw = groups == 0 ? pw : pw / static_cast<double>(groups);
  const double bw = std::max(1.0, 0.8 * gw / static_cast<double>(per));
  const double y0 = ay.map(0.0);
  c.begin_group("bars");
  for (std::size_t g = 0; g < groups; ++g) {
    const double gx = left + gw * static_cast<double>(g) + 0.1 * gw;
    for (std::size_t s = 0; s < per; ++s) {
      const double v = g < values.size() && s < values[g].size() ? values[g][s] : std::nan("");
      const double x = gx + bw * static_cast<double>(s);
      const std::string color = s < colors.size() ? colors[s] : "#1f77b4";
      const std::string name =
          categories[g] + (s < series_labels.size() ? ", " + series_labels[s] : "");
      if (!finite(v)) {
        c.text(x + bw / 2.0, y0 - 3.0, "n/a", "bar-na", "middle", 9.0, 0.0, "#888");
        continue;
      }
      const double y = ay.map(v);
      c.rect(x, std::min(y, y0), bw, std::max(std::abs(y - y0), 0.5), "bar", color,
             name + ": " + number(v, 5));
    }
    if (slant)
      c.text(left + gw * (static_cast<double>(g) + 0.5) + 3.0, top + ph + 10.0, categories[g],
             "category-label", "end", 10.0, -60.0);
    else
      c.text(left + gw * (static_cast<double>(g) + 0.5), top + ph + 15.0, categories[g],
             "category-label", "middle", 10.0);
  }
  c.end_group();
  c.line(left, y0, left + pw, y0, "zero", "#444", 1.0);
  c.line(left, top, left, top + ph, "axis", "#444", 1.0);
  c.text(14.0, top + ph / 2.0, y_label, "axis-label", "middle", 11.0, -90.0);
  std::vector<LegendEntry> entries;
  for (std::size_t s = 0; s < series_labels.size(); ++s)
    entries.push_back({series_labels[s], s < colors.size() ? colors[s] : "#1f77b4", ""});
  if (!entries.empty()) legend(c, entries, left + pw, 30.0);
  return c.str();
}

std::string TextTable::render() const {
  std::size_t cols = header.size();
  for (const auto& r : rows) cols = std::max(cols, r.size());
  const double w =
      first_column_width + column_width * static_cast<double>(cols > 0 ? cols - 1 : 0) + 8.0;
  const double top = title.empty() ? 4.0 : 22.0;
  const double h = top + row_height * static_cast<double>(rows.size() + 1) + 6.0;
  Canvas c(w, h, title.empty() ? "table" : title);
  if (!title.empty()) c.text(4.0, 15.0, title, "table-title", "start", 12.0);
  auto put_row = [&](const std::vector<std::string>& cells, double y, std::string_view cls) {
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (i == 0)
        c.text(4.0, y, cells[i], cls, "start", 11.0);
      else
        c.text(first_column_width + column_width * static_cast<double>(i) - 4.0, y, cells[i], cls,
               "end", 11.0);
    }
  };
  double y = top + row_height - 4.0;
  c.begin_group("table-header");
  put_row(header, y, "table-head");
  c.end_group();
  c.line(4.0, y + 4.0, w - 4.0, y + 4.0, "table-rule", "#888", 1.0);
  c.begin_group("table-rows");
  for (const auto& r : rows) {
    y += row_height;
    put_row(r, y, "table-cell");
  }
  c.end_group();
  return c.str();
}

void decimate_min_max(const std::vector<double>& x, const std::vector<double>& y,
                      std::size_t columns, std::vector<double>& out_x, std::vector<double>& out_y) {
  out_x.clear();
  out_y.clear();
  const std::size_t n = std::min(x.size(), y.size());
  columns = std::max<std::size_t>(columns, 1);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < n; ++i)
    if (finite(x[i], y[i])) {
      lo = std::min(lo, x[i]);
      hi = std::max(hi, x[i]);
    }
  if (!(lo <= hi)) return;
  if (n <= 2 * columns || !(hi > lo)) {
    for (std::size_t i = 0; i < n; ++i)
      if (finite(x[i], y[i])) {
        out_x.push_back(x[i]);
        out_y.push_back(y[i]);
      }
    if (out_x.size() <= 2 * columns) return;
    out_x.resize(2 * columns);  // all at one x: the bounded prefix is as good as any
    out_y.resize(2 * columns);
    return;
  }
  out_x.reserve(2 * columns);
  out_y.reserve(2 * columns);
  const double scale = static_cast<double>(columns) / (hi - lo);
  std::size_t bin = std::numeric_limits<std::size_t>::max();
  std::size_t imin = 0, imax = 0;
  bool open = false;
  auto close = [&]() {
    if (!open) return;
    const std::size_t a = std::min(imin, imax), b = std::max(imin, imax);
    out_x.push_back(x[a]);
    out_y.push_back(y[a]);
    if (b != a) {
      out_x.push_back(x[b]);
      out_y.push_back(y[b]);
    }
    open = false;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite(x[i], y[i])) continue;
    const std::size_t b =
        std::min(columns - 1, static_cast<std::size_t>(std::max(0.0, (x[i] - lo) * scale)));
    if (!open || b != bin) {
      close();
      bin = b;
      imin = imax = i;
      open = true;
      continue;
    }
    if (y[i] < y[imin]) imin = i;
    if (y[i] > y[imax]) imax = i;
  }
  close();
  if (out_x.size() > 2 * columns) {  // x was not sorted: thin evenly to the bound
    const std::size_t m = out_x.size();
    std::vector<double> tx, ty;
    for (std::size_t k = 0; k < 2 * columns; ++k) {
      tx.push_back(out_x[k * m / (2 * columns)]);
      ty.push_back(out_y[k * m / (2 * columns)]);
    }
    out_x.swap(tx);
    out_y.swap(ty);
  }
}

}  // namespace imucal::examples::svg
