// Unit tests of the SVG writer and the calibration report page (examples/common:
// svg.hpp, report_html.hpp): element counts, XML escaping, non-finite values,
// the decimation bound and the pages' size for a 10^6-sample recording.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "imucal/sim.hpp"
#include "imucal_examples/report_html.hpp"
#include "imucal_examples/svg.hpp"

namespace {

using namespace imucal;
namespace svg = imucal::examples::svg;

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

// No attribute value and no coordinate list holds a non-finite number (texts
// may say "n/a" or "inf" legitimately: only attribute values are looked at).
// A plain scan: std::regex takes minutes over a page in a sanitizer build.
bool has_non_finite(const std::string& s) {
  const auto letter = [](char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; };
  for (std::size_t at = s.find("=\""); at != std::string::npos; at = s.find("=\"", at + 2)) {
    const std::size_t end = s.find('"', at + 2);
    if (end == std::string::npos) return false;
    std::string v = s.substr(at + 2, end - at - 2);
    for (char& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    for (const std::string bad : {"nan", "inf", "infinity"})
      for (std::size_t k = v.find(bad); k != std::string::npos; k = v.find(bad, k + 1)) {
        const std::size_t e = k + bad.size();
        if ((k == 0 || !letter(v[k - 1])) && (e == v.size() || !letter(v[e]))) return true;
      }
    at = end - 1;
  }
  return false;
}

TEST(Svg, TheNonFiniteCheckFindsThem) {
  EXPECT_TRUE(has_non_finite("<polyline points=\"0,0 NaN,1\"/>"));
  EXPECT_TRUE(has_non_finite("<rect x=\"-inf\"/>"));
  EXPECT_TRUE(has_non_finite("<rect x=\"Infinity\"/>"));
  EXPECT_FALSE(has_non_finite("<rect class=\"info\" x=\"1\"/><text>n/a inf</text>"));
}

TEST(Svg, EscapesTextAndAttributes) {
  EXPECT_EQ(svg::escape("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
  EXPECT_EQ(svg::escape(std::string("x\x01y\tz", 5)), "x?y\tz");
  EXPECT_EQ(svg::escape("\xCF\x83 \xE2\x88\x92 \xF0\x9F\x98\x80"),
            "\xCF\x83 \xE2\x88\x92 \xF0\x9F\x98\x80");
  EXPECT_EQ(svg::escape("caf\xE9.csv"), "caf?.csv");  // Latin-1
  EXPECT_EQ(svg::escape("\xC0\xAF \xED\xA0\x80 \xE2\x88"),
            "?? ??? ??");  // overlong, surrogate, cut
  svg::Canvas c(100, 50, "t<&>");
  c.text(1, 2, "</svg><script>alert(1)</script>", "label");
  c.rect(0, 0, 10, 10, "r\"x", "#fff", "tip & <b>");
  const std::string s = c.str();
  EXPECT_EQ(count(s, "<script"), 0u);
  EXPECT_NE(s.find("&lt;/svg&gt;&lt;script&gt;"), std::string::npos);
  EXPECT_NE(s.find("aria-label=\"t&lt;&amp;&gt;\""), std::string::npos);
  EXPECT_NE(s.find("class=\"r&quot;x\""), std::string::npos);
  EXPECT_NE(s.find("<title>tip &amp; &lt;b&gt;</title>"), std::string::npos);
  EXPECT_EQ(count(s, "<svg"), 1u);
  EXPECT_EQ(count(s, "</svg>"), 1u);
}

TEST(Svg, NumbersAndCoordinates) {
  EXPECT_EQ(svg::coord(12.5), "12.5");
  EXPECT_EQ(svg::coord(-3.0), "-3");
  EXPECT_EQ(svg::coord(-0.01), "0");
  EXPECT_EQ(svg::coord(1e300), "1000000");
  EXPECT_EQ(svg::coord(std::nan("")), "0");  // never reached through the writer
  EXPECT_EQ(svg::number(std::nan("")), "n/a");
  EXPECT_EQ(svg::number(HUGE_VAL), "inf");
  EXPECT_EQ(svg::number(0.000123456, 3), "0.000123");
}

TEST(Svg, NonFiniteValuesAreNeverWritten) {
  svg::Canvas c(100, 100, "x");
  const double nan = std::nan("");
  EXPECT_EQ(
      c.polyline({{0, 0}, {1, 1}, {nan, 2}, {3, 3}, {4, 4}, {5, HUGE_VAL}, {6, 6}}, "l", "#000"),
      3);  // two pieces of two points and a lone point (a dot)
  EXPECT_EQ(c.polyline({{nan, nan}, {HUGE_VAL, 1}}, "l", "#000"), 0);
  c.line(0, 0, nan, 1, "l");
  c.rect(nan, 0, 1, 1, "r", "#000");
  c.rect(0, 0, -HUGE_VAL, 1, "r", "#000");
  c.circle(0, 0, nan, "c", "#000");
  c.text(nan, 0, "t", "t");
  const std::string s = c.str();
  EXPECT_EQ(count(s, "<polyline"), 2u);
  EXPECT_EQ(count(s, "<circle"), 1u);
  EXPECT_EQ(count(s, "<line"), 0u);
  EXPECT_EQ(count(s, "<rect"), 0u);
  EXPECT_EQ(count(s, "<text"), 0u);
  EXPECT_FALSE(has_non_finite(s)) << s;
}

TEST(Svg, Ticks) {
  EXPECT_EQ(svg::linear_ticks(0, 10, 6), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(svg::linear_ticks(-1.05, 1.05, 6), (std::vector<double>{-1, -0.5, 0, 0.5, 1}));
  for (double lo : {-4060.0, -1.0, 0.0, 3.3, 32768.0})
    for (double span : {1e-6, 0.37, 2.01, 7.0, 590.0, 1e5}) {
      const auto t = svg::linear_ticks(lo, lo + span, 6);
      EXPECT_GE(t.size(), 4u) << lo << " + " << span;
      EXPECT_LE(t.size(), 10u) << lo << " + " << span;
      EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
    }
  EXPECT_TRUE(svg::linear_ticks(1, 1).empty());
  EXPECT_TRUE(svg::linear_ticks(std::nan(""), 1).empty());
  EXPECT_EQ(svg::log_ticks(0.01, 100).size(), 5u);
  EXPECT_TRUE(svg::log_ticks(-1, 100).empty());
}

TEST(Svg, PlotHasItsElements) {
  svg::Plot p;
  p.id = "p1";
  p.title = "accel <raw> & more";
  p.x_label = "time (s)";
  p.y_label = "acceleration (g)";
  for (int a = 0; a < 3; ++a) {
    svg::Series s;
    s.label = std::string(1, "xyz"[a]);
    for (int i = 0; i <= 100; ++i) {
      s.x.push_back(i * 0.1);
      s.y.push_back(a == 1 && i == 50 ? std::nan("") : std::sin(i * 0.1 + a));
    }
    p.series.push_back(s);
  }
  p.spans = {{1.0, 3.0, "+X up", "#cfe8cf"},
             {5.0, 7.0, "-Y <up>", "#cfe8cf"},
             {std::nan(""), 2.0, "bad", "#cfe8cf"}};
  const std::string s = p.render();
  EXPECT_EQ(count(s, "class=\"line\""), 4u);  // the NaN splits the y line in two
  EXPECT_EQ(count(s, "class=\"span\""), 2u);
  EXPECT_EQ(count(s, "class=\"span-label\""), 2u);
  EXPECT_NE(s.find("-Y &lt;up&gt;"), std::string::npos);
  EXPECT_EQ(count(s, "class=\"legend-label\""), 3u);
  EXPECT_EQ(count(s, "class=\"tick-label\""), count(s, "class=\"tick\""));
  EXPECT_GE(count(s, "class=\"tick\""), 8u);
  EXPECT_NE(s.find(">time (s)</text>"), std::string::npos);
  EXPECT_NE(s.find(">acceleration (g)</text>"), std::string::npos);
  EXPECT_NE(s.find("accel &lt;raw&gt; &amp; more"), std::string::npos);
  EXPECT_NE(s.find("clip-path=\"url(#p1-clip)\""), std::string::npos);
  EXPECT_FALSE(has_non_finite(s));
}

TEST(Svg, PlotWithoutFiniteDataSaysSo) {
  svg::Plot p;
  p.series.push_back({"x", "#000", {0, 1}, {std::nan(""), HUGE_VAL}, "", 1.0, false});
  const std::string s = p.render();
  EXPECT_NE(s.find(">no data</text>"), std::string::npos);
  EXPECT_EQ(count(s, "class=\"line\""), 0u);
  EXPECT_FALSE(has_non_finite(s));
}

TEST(Svg, LogPlotLeavesOutNonPositiveValues) {
  svg::Plot p;
  p.log_x = p.log_y = true;
  p.series.push_back(
      {"adev", "#000", {0.01, 0.1, 1, 10, -1}, {1, 0.3, 0.1, 0, 0.05}, "", 1.0, true});
  const std::string s = p.render();
  EXPECT_EQ(count(s, "class=\"marker\""), 3u);  // (10, 0) and (-1, 0.05) are off a log axis
  EXPECT_GE(count(s, "class=\"tick-label\""), 5u);
  EXPECT_FALSE(has_non_finite(s));
}

TEST(Svg, BarChartBarsAndMissingValues) {
  svg::BarChart b;
  b.title = "residuals";
  b.series_labels = {"before", "after"};
  b.colors = {"#e08a3c", "#2a7ab9"};
  b.categories = {"+X up", "+Y up", "+Z up"};
  b.values = {{0.1, -0.01}, {std::nan(""), 0.02}, {-0.2, HUGE_VAL}};
  const std::string s = b.render();
  EXPECT_EQ(count(s, "class=\"bar\""), 4u);
  EXPECT_EQ(count(s, "class=\"bar-na\""), 2u);
  EXPECT_EQ(count(s, "class=\"category-label\""), 3u);
  EXPECT_EQ(count(s, "class=\"legend-label\""), 2u);
  EXPECT_FALSE(has_non_finite(s));
}

TEST(Svg, TextTableCells) {
  svg::TextTable t;
  t.title = "noise & <more>";
  t.header = {"axis", "N", "B"};
  t.rows = {{"gx", "1e-3", "2e-4"}, {"gy", "not reached", "1e-4"}};
  const std::string s = t.render();
  EXPECT_EQ(count(s, "class=\"table-head\""), 3u);
  EXPECT_EQ(count(s, "class=\"table-cell\""), 6u);
  EXPECT_NE(s.find("noise &amp; &lt;more&gt;"), std::string::npos);
}

TEST(Svg, DecimationKeepsTheBandWithinTheBound) {
  const std::size_t n = 1000000, columns = 500;
  std::vector<double> x(n), y(n);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = static_cast<double>(i) * 0.01;
    y[i] = std::sin(x[i] * 0.05) + noise(rng);
  }
  y[123456] = 50.0;   // a spike
  y[654321] = -40.0;  // and a dip
  y[777] = std::nan("");
  std::vector<double> ox, oy;
  svg::decimate_min_max(x, y, columns, ox, oy);
  EXPECT_LE(ox.size(), 2 * columns);
  EXPECT_GE(ox.size(), 2 * columns - 2);
  EXPECT_EQ(*std::max_element(oy.begin(), oy.end()), 50.0);
  EXPECT_EQ(*std::min_element(oy.begin(), oy.end()), -40.0);
  EXPECT_TRUE(std::is_sorted(ox.begin(), ox.end()));
  for (double v : oy) EXPECT_TRUE(std::isfinite(v));
  // short input: as is, non-finite points dropped
  svg::decimate_min_max({0, 1, 2}, {1, std::nan(""), 3}, columns, ox, oy);
  EXPECT_EQ(ox, (std::vector<double>{0, 2}));
  // unsorted x still keeps the bound
  std::vector<double> ux(5000), uy(5000);
  for (std::size_t i = 0; i < ux.size(); ++i) {
    ux[i] = static_cast<double>((i * 7919) % 5000);
    uy[i] = static_cast<double>(i);
  }
  svg::decimate_min_max(ux, uy, 100, ox, oy);
  EXPECT_LE(ox.size(), 200u);
}

// A recording of six still poses in raw counts (zero 32768, 16384 per g) with
// moves between them, at 100 Hz, `per_pose` samples per pose.
Recording six_pose_recording(std::size_t per_pose, bool gyro) {
  Recording r;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 30.0);
  const Vec3 ups[6] = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                       -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  const std::size_t move = 200;
  double t = 0.0;
  for (int p = 0; p < 6; ++p) {
    for (std::size_t i = 0; i < per_pose + move; ++i) {
      Vec3 up = ups[p];
      if (i >= per_pose && p < 5) {  // the move to the next pose
        const double f = static_cast<double>(i - per_pose) / move;
        up = ((1 - f) * ups[p] + f * ups[p + 1]).normalized();
      }
      Sample s;
      s.t_s = t;
      s.accel = Vec3::Constant(32768.0) + 16384.0 * up + Vec3(noise(rng), noise(rng), noise(rng));
      if (gyro) s.gyro = Vec3(noise(rng), noise(rng), noise(rng));
      EXPECT_TRUE(r.push_back(s).ok());
      t += 0.01;
    }
  }
  return r;
}

examples::ReportInput six_pose_report(const Recording& rec, std::size_t per_pose) {
  examples::ReportInput in;
  in.method = "six-position <test> & \"quotes\"";
  in.input_path = "rec<1>.csv";
  in.recording = &rec;
  CalibrationBlock b(TriadCalibration{Mat3::Identity() / 16384.0, Vec3::Constant(32768.0)}, 1.0,
                     "test");
  b.output_unit = "g";
  in.calibration.accelerometer = b;
  in.input_gravity = 16384.0;
  const char* names[6] = {"+X up", "-X up", "+Y up", "-Y up", "+Z up", "-Z up"};
  for (std::size_t p = 0; p < 6; ++p) {
    const std::size_t b0 = p * (per_pose + 200);
    examples::ReportPose pose;
    pose.label = names[p];
    pose.samples = SampleRange{b0, b0 + per_pose};
    pose.t_begin_s = rec.t_s[b0];
    pose.t_end_s = rec.t_s[b0 + per_pose - 1];
    in.poses.push_back(pose);
    in.spans.push_back({pose.t_begin_s, pose.t_end_s, names[p], examples::ReportSpanKind::pose});
  }
  in.parameters = examples::block_parameters("accelerometer", b);
  in.parameters.push_back({"with sigma", "raw", {1, 2, 3}, {0.1, 0.2, 0.3}, ""});
  in.parameters.push_back({"non-finite", "raw", {std::nan(""), HUGE_VAL, 1.0}, {}, ""});
  in.warnings = {"pose +Z up was short <5 s>"};
  return in;
}

TEST(ReportHtml, PageHasEverySectionAndEscapes) {
  const std::size_t per = 500;
  const Recording rec = six_pose_recording(per, true);
  examples::ReportInput in = six_pose_report(rec, per);
  examples::ReportSphere sphere;
  sphere.title = "directions";
  for (int i = 0; i < 50; ++i)
    sphere.directions.push_back(Vec3(std::cos(i), std::sin(i), i % 2 ? 0.5 : -0.5));
  sphere.directions.push_back(Vec3(std::nan(""), 0, 1));
  sphere.directions.push_back(Vec3::Zero());
  sphere.coverage = 0.4;
  in.spheres.push_back(sphere);
  examples::ReportNoise nz;
  nz.sensor = "gyroscope";
  nz.model.unit = "raw";
  nz.model.sample_rate_hz = 100.0;
  nz.model.duration_s = 3600.0;
  AxisNoise ax;
  ax.channel = "gx";
  ax.white_noise.status = NoiseFigureStatus::ok;
  ax.white_noise.value = 0.3;
  ax.white_noise.tau_s = 1.0;
  ax.rate_random_walk.note = "not reached: record longer than 7200 s";
  nz.model.axes.push_back(ax);
  in.noise.push_back(nz);

  auto page = examples::build_report_html(in);
  ASSERT_TRUE(page.ok()) << page.error().message;
  const std::string& h = *page;
  EXPECT_EQ(h.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(count(h, "<script"), 0u);
  EXPECT_EQ(count(h, "http://") + count(h, "https://"),
            count(h, "xmlns=\"http://www.w3.org/2000/svg\""));
  EXPECT_NE(h.find("six-position &lt;test&gt; &amp; &quot;quotes&quot;"), std::string::npos);
  EXPECT_NE(h.find("rec&lt;1&gt;.csv"), std::string::npos);
  EXPECT_NE(h.find("<li>pose +Z up was short &lt;5 s&gt;</li>"), std::string::npos);
  // accel raw + calibrated, gyro raw (no gyroscope block), bars, sphere, Allan
  for (const char* id : {"fig-accel-raw", "fig-accel-cal", "fig-gyro-raw", "fig-bars-before",
                         "fig-bars-after", "fig-sphere-0", "fig-allan-0"})
    EXPECT_NE(h.find(std::string("id=\"") + id + "\""), std::string::npos) << id;
  EXPECT_EQ(h.find("id=\"fig-gyro-cal\""), std::string::npos);
  EXPECT_EQ(count(h, "<svg"), 8u);  // 3 time plots, 2 bar charts, sphere, Allan plot and its table
  EXPECT_EQ(count(h, "class=\"span\""), 3u * 6u);
  EXPECT_EQ(count(h, "class=\"bar\""), 12u);
  EXPECT_EQ(count(h, "class=\"direction\""), 50u);
  EXPECT_EQ(count(h, "<th rowspan=\"7\">"), 6u);  // one block of 7 rows per pose
  EXPECT_NE(h.find("not reached: record longer than 7200 s"), std::string::npos);
  EXPECT_NE(h.find(">n/a</td>"), std::string::npos);
  EXPECT_FALSE(has_non_finite(h));
  // the calibrated poses are at 1 g: the after bars say |a| - g ~ 0, the table 90 deg angles
  EXPECT_NE(h.find("|S(m - b)| - g (g)"), std::string::npos);
}

TEST(ReportHtml, PosesNeedSamplesOrStatistics) {
  examples::ReportInput in;
  in.poses.push_back({"+Q up", std::nullopt, 0.0, 1.0, std::nullopt});
  auto page = examples::build_report_html(in);
  ASSERT_FALSE(page.ok());
  EXPECT_NE(page.error().message.find("pose '+Q up' has no samples"), std::string::npos);
  // with statistics and no recording: the table shows the calibrated mean only
  BlockStats st;
  st.count = 100;
  st.mean = Vec3(32768.0 + 16384.0, 32768.0, 32768.0);
  in.poses[0].raw = st;
  in.calibration.accelerometer =
      CalibrationBlock(TriadCalibration{Mat3::Identity() / 16384.0, Vec3::Constant(32768.0)});
  page = examples::build_report_html(in);
  ASSERT_TRUE(page.ok()) << page.error().message;
  EXPECT_NE(page->find("the samples (no recording given)"), std::string::npos);
  EXPECT_FALSE(has_non_finite(*page));
}

TEST(ReportHtml, NonFiniteSampleInAPoseIsAnErrorNamingIt) {
  const std::size_t per = 300;
  Recording rec = six_pose_recording(per, false);
  rec.accel[per + 200 + 10](1) = std::nan("");  // inside "-X up"
  rec.accel[per + 50](0) = HUGE_VAL;            // in a move: the plots skip it
  examples::ReportInput in = six_pose_report(rec, per);
  auto page = examples::build_report_html(in);
  ASSERT_FALSE(page.ok());
  EXPECT_NE(page.error().message.find("pose '-X up'"), std::string::npos) << page.error().message;
  in.poses.erase(in.poses.begin() + 1);
  page = examples::build_report_html(in);
  ASSERT_TRUE(page.ok()) << page.error().message;
  EXPECT_FALSE(has_non_finite(*page));
}

TEST(ReportHtml, MillionSamplePageStaysSmall) {
  const std::size_t per = 166000;  // 6 x (166000 + 200) ~ 10^6 samples
  const Recording rec = six_pose_recording(per, true);
  ASSERT_GE(rec.size(), 997000u);
  examples::ReportInput in = six_pose_report(rec, per);
  in.calibration.gyroscope =
      CalibrationBlock(TriadCalibration{Mat3::Identity() / 131.0, Vec3::Zero()});
  auto page = examples::build_report_html(in);
  ASSERT_TRUE(page.ok()) << page.error().message;
  EXPECT_LT(page->size(), 250000u) << "a 10^6-sample page should stay small";
  // every polyline holds at most 2 * plot_columns points
  const std::string head = "<polyline class=\"line\" points=\"";
  std::size_t lines = 0;
  for (std::size_t at = page->find(head); at != std::string::npos; at = page->find(head, at + 1)) {
    const std::size_t b = at + head.size();
    const std::string pts = page->substr(b, page->find('"', b) - b);
    EXPECT_LE(static_cast<std::size_t>(std::count(pts.begin(), pts.end(), ' ')) + 1,
              2 * in.plot_columns);
    ++lines;
  }
  EXPECT_EQ(lines, 3u + 4u + 3u + 3u);  // accel raw, accel calibrated + |v|, gyro raw, calibrated
  EXPECT_FALSE(has_non_finite(*page));
}

TEST(ReportHtml, WriteRefusesADirectoryNamingTheOption) {
  examples::ReportInput in;
  const Status st = examples::write_report_html(IMUCAL_TEST_TMP_DIR, "--report", in);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().message.rfind("--report ", 0), 0u) << st.error().message;
}

}  // namespace

namespace {

// What imucal-ble calibrate does with a finished session: add_session_result()
// on the session's result, the raw recording beside it.
TEST(ReportHtml, SessionResultFillsThePage) {
  std::mt19937_64 rng(3);
  auto sim = simulate(random_mpu6050(rng), six_position_poses(6.0, 2.0));
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  const Recording& rec = sim->recording;
  SessionOptions o;
  o.method = SessionMethod::six_position;
  o.still_time_s = 3.0;
  o.set_units(16384.0, 131.0);
  auto created = CalibrationSession::create(o);
  ASSERT_TRUE(created.ok()) << created.error().message;
  CalibrationSession& ses = *created;
  SessionEvent e;
  for (std::size_t i = 0; i < rec.size() && ses.state() != SessionState::done; ++i) {
    ses.push(rec.sample(i));
    while (ses.poll(e)) {
    }
  }
  ASSERT_EQ(ses.state(), SessionState::done) << ses.error().message;
  examples::ReportInput in;
  in.recording = &rec;
  in.input_gravity = 16384.0;
  examples::add_session_result(in, *ses.result());
  EXPECT_EQ(in.method, "session six-position");
  ASSERT_EQ(in.poses.size(), 6u);
  ASSERT_EQ(in.spans.size(), 6u);
  std::vector<std::string> labels;
  for (const auto& p : in.poses) labels.push_back(p.label);
  std::sort(labels.begin(), labels.end());
  EXPECT_EQ(labels,
            (std::vector<std::string>{"+X up", "+Y up", "+Z up", "-X up", "-Y up", "-Z up"}));
  ASSERT_TRUE(in.calibration.accelerometer.has_value());
  bool bias_with_sigma = false;
  for (const auto& p : in.parameters)
    bias_with_sigma = bias_with_sigma || (p.name == "accelerometer bias b" && p.sigmas.size() == 3);
  EXPECT_TRUE(bias_with_sigma);
  auto page = examples::build_report_html(in);
  ASSERT_TRUE(page.ok()) << page.error().message;
  EXPECT_EQ(count(*page, "<th rowspan=\"7\">"), 6u);
  EXPECT_EQ(count(*page, "class=\"bar\""), 12u);
  // the poses' samples are found by their times: n matches the capture's count
  for (const auto& c : ses.result()->captures)
    EXPECT_NE(page->find("n = " + std::to_string(c.raw.count) + "<"), std::string::npos)
        << c.raw.count;
  EXPECT_FALSE(has_non_finite(*page));
}

}  // namespace
