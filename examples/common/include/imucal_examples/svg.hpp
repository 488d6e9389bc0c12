/// @file svg.hpp
/// @brief A tiny SVG writer for the reports of the example tools: a canvas of
///        lines, polylines, rectangles, circles and text; x-y plots with axes,
///        ticks and units, lines, shaded labelled spans and a legend (linear or
///        log-log); grouped bar charts; text tables; and the min/max
///        decimation that keeps a plot of a long recording small.
///
/// Every text is XML-escaped. No coordinate is ever written as NaN or
/// infinity: non-finite points break a polyline, non-finite bars, spans and
/// circles are left out, and finite coordinates are clamped to +-1e6.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace imucal::examples::svg {

/// `text` with &, <, >, " and ' replaced by their XML entities (safe in
/// element content and in attribute values); bytes below 0x20 other than tab,
/// line feed and carriage return (not allowed in XML 1.0) become '?', and so
/// does every byte that is not part of valid UTF-8 (a Latin-1 file name).
std::string escape(std::string_view text);

/// A finite coordinate as SVG text, at most 1 decimal, a trailing ".0"
/// dropped ("12.5", "-3", "0"); clamped to +-1e6. Callers never pass
/// non-finite values (the writer checks before).
std::string coord(double v);

/// A number for a tick label or a table: up to `digits` significant digits,
/// "1e-05" style for very small or large magnitudes; "n/a" for NaN, "inf" /
/// "-inf" for infinities.
std::string number(double v, int digits = 4);

/// Tick positions of a linear axis: "nice" steps (1, 2, 5 times a power of
/// ten) from lo to hi, about `max_ticks` of them (the nice step nearest to
/// (hi - lo) / (max_ticks - 1)). Empty when lo or hi
/// is not finite or lo >= hi.
std::vector<double> linear_ticks(double lo, double hi, int max_ticks = 6);

/// Tick positions of a log axis: the powers of ten from lo to hi (lo > 0).
/// Empty when the range is not finite and positive.
std::vector<double> log_ticks(double lo, double hi);

/// An <svg> element under construction. Coordinates are user units, (0, 0)
/// top left. Elements carry a `class` so that tests (and CSS) can find them.
class Canvas {
 public:
  /// @param width, height size in user units (also the element's width/height)
  /// @param label the accessible name (aria-label and <title>)
  Canvas(double width, double height, std::string_view label);

  /// A line; left out when a coordinate is not finite.
  void line(double x1, double y1, double x2, double y2, std::string_view cls,
            std::string_view stroke = "#000", double stroke_width = 1.0,
            std::string_view dash = {});
  /// A polyline through the points; a non-finite point ends the current piece
  /// (each finite piece of 2 or more points is one <polyline>, a lone point a
  /// small circle). @return the number of elements written.
  int polyline(const std::vector<std::pair<double, double>>& points, std::string_view cls,
               std::string_view stroke, double stroke_width = 1.2, std::string_view dash = {});
  /// A filled rectangle (negative sizes are normalised); left out when not finite.
  void rect(double x, double y, double w, double h, std::string_view cls, std::string_view fill,
            std::string_view tooltip = {}, double opacity = 1.0);
  /// A circle; left out when not finite.
  void circle(double cx, double cy, double r, std::string_view cls, std::string_view fill,
              std::string_view stroke = "none", std::string_view tooltip = {});
  /// A text; anchor "start", "middle" or "end"; rotate: degrees about (x, y).
  void text(double x, double y, std::string_view content, std::string_view cls,
            std::string_view anchor = "start", double size = 11.0, double rotate = 0.0,
            std::string_view fill = "#222");
  /// Opens a <g> (with a clip-path when `clip_id` is given); close with end_group().
  void begin_group(std::string_view cls, std::string_view clip_id = {});
  void end_group();
  /// Defines a rectangular clip path `id`.
  void clip_rect(std::string_view id, double x, double y, double w, double h);

  double width() const { return width_; }
  double height() const { return height_; }
  /// The whole <svg> element.
  std::string str() const;

 private:
  double width_, height_;
  std::string label_;
  std::string defs_, body_;
  int open_groups_ = 0;
};

/// One line of a plot.
struct Series {
  std::string label;              ///< legend text ("" = not in the legend)
  std::string color = "#1f77b4";  ///< stroke colour
  std::vector<double> x, y;       ///< the points (same length)
  std::string dash;               ///< stroke-dasharray ("" = solid)
  double width = 1.2;             ///< stroke width
  bool markers = false;           ///< also a dot at each point
};

/// A shaded stretch of the x axis with a label (a still interval, a pose).
struct Span {
  double x0 = 0.0, x1 = 0.0;      ///< its ends, x units
  std::string label;              ///< written at the top of the span
  std::string color = "#d9ecd9";  ///< fill
};

/// An x-y plot: frame, ticks, tick labels, axis titles (with their units),
/// shaded spans, lines and a legend. Log axes take the positive values only.
struct Plot {
  std::string id = "plot";  ///< unique in the page (names the clip path)
  std::string title;        ///< above the plot
  std::string x_label;      ///< e.g. "time (s)"
  std::string y_label;      ///< e.g. "acceleration (raw counts)"
  double width = 760.0, height = 240.0;
  bool log_x = false, log_y = false;
  std::optional<double> x_min, x_max, y_min, y_max;  ///< fixed ranges (default: the data's)
  std::vector<Series> series;
  std::vector<Span> spans;
  /// Renders the plot; without finite data it draws the frame and says "no data".
  std::string render() const;
};

/// A grouped bar chart: one group per category (a pose), one bar per series
/// in each group, from zero to the value. Non-finite values get no bar and a
/// "n/a" mark.
struct BarChart {
  std::string id = "bars";
  std::string title;
  std::string y_label;                      ///< with its unit
  std::vector<std::string> series_labels;   ///< legend, one per bar of a group
  std::vector<std::string> colors;          ///< one per series
  std::vector<std::string> categories;      ///< group labels, under the axis
  std::vector<std::vector<double>> values;  ///< values[category][series]
  double width = 760.0, height = 220.0;
  std::string render() const;
};

/// A table drawn as SVG text: a header row and rows of cells, left column
/// left-aligned, the others right-aligned.
struct TextTable {
  std::string title;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  double column_width = 120.0, first_column_width = 160.0, row_height = 16.0;
  std::string render() const;
};

/// Min/max decimation: the x range [x_lo, x_hi] is cut into `columns` equal
/// bins; of the finite points in each bin the smallest and the largest y are
/// kept (in their order), so a polyline through the result covers the same
/// band as the full data at that width. At most 2 * columns points come out;
/// input with no more than that is returned as is (non-finite points dropped).
/// x must be non-decreasing.
void decimate_min_max(const std::vector<double>& x, const std::vector<double>& y,
                      std::size_t columns, std::vector<double>& out_x, std::vector<double>& out_y);

}  // namespace imucal::examples::svg
