// The six-position calibration reproducing published reference results.
//
// a) shared/data/imucal_ferraris (mad-lab-fau/imucal @ 8716e4c, MIT):
//    annotated_session.csv holds one raw session (a.u., 204.8 Hz) whose rows
//    carry the label of their section in the column `part`; the rows are
//    grouped by label (x_a first), and the column `samples` is the original
//    sample index. imucal's regression test computes example_cal.json from it
//    with FerrarisCalibration() (grav = 9.81): each section's mean is
//    np.mean over all rows of that label (pandas groupby), b_a = diag of
//    (U_p + U_n) / 2, K_a and R_a from U_p - U_n (Ferraris Eq. 19-23).
//    The readings are integers, so the section sums are exact in double and
//    the means are bit-identical to numpy's sum / n.
// b) shared/data/mpu9250_six_position (willward20/UCA-Honors-Capstone
//    Six-Position-Test): six pose means in g per trial (rows z+, z-, y+, y-,
//    x+, x-) and the published forward-model fits (optim_params, row 3:
//    b_x, b_y, b_z, Sxx, Sxy, Sxz, Syx, Syy, Syz, Szx, Szy, Szz of
//    measured = S true + b, scipy curve_fit per axis).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "imucal/procedure.hpp"
#include "imucal/six_position.hpp"
#include "test_util.hpp"

using namespace imucal;
using imucal::test::data_dir;
using imucal::test::json_numbers;
using imucal::test::max_rel_diff;

namespace {

std::vector<std::string> split(const std::string& line, char delim) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream is(line);
  while (std::getline(is, field, delim)) {
    while (!field.empty() && (field.back() == '\r' || field.back() == ' ')) field.pop_back();
    while (!field.empty() && field.front() == ' ') field.erase(field.begin());
    out.push_back(field);
  }
  return out;
}

double to_double(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  EXPECT_TRUE(end && *end == '\0' && !s.empty()) << "not a number: '" << s << "'";
  return v;
}

/// One labelled row of annotated_session.csv.
struct Row {
  std::string part;
  long sample = 0;
  Vec3 acc = Vec3::Zero();
};

const char* const kImucalLabels[6] = {"x_p", "x_a", "y_p", "y_a", "z_p", "z_a"};

std::vector<Row> read_annotated_session(const std::string& path) {
  std::vector<Row> rows;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return rows;
  const auto head = split(line, ',');
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  for (const char* c : {"part", "samples", "acc_x", "acc_y", "acc_z"})
    EXPECT_TRUE(col.count(c)) << "column " << c << " missing in " << path;
  while (std::getline(in, line)) {
    if (line.empty() || line == "\r") continue;
    const auto f = split(line, ',');
    EXPECT_EQ(f.size(), head.size()) << line;
    if (f.size() != head.size()) continue;
    Row r;
    r.part = f[col["part"]];
    r.sample = std::lround(to_double(f[col["samples"]]));
    r.acc =
        Vec3(to_double(f[col["acc_x"]]), to_double(f[col["acc_y"]]), to_double(f[col["acc_z"]]));
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST(RealDataSixPosition, ReproducesImucalFerrarisExampleCalibration) {
  IMUCAL_REQUIRE_DATA();
  const std::string dir = data_dir() + "/imucal_ferraris/";
  if (!std::filesystem::exists(dir + "annotated_session.csv") ||
      !std::filesystem::exists(dir + "example_cal.json"))
    GTEST_SKIP() << "missing " << dir << "annotated_session.csv or example_cal.json";
  const auto rows = read_annotated_session(dir + "annotated_session.csv");
  ASSERT_EQ(rows.size(), 9414u);

  // What the real file holds: each static label is one contiguous block of
  // rows with consecutive sample indices (x_p 0-1027, x_a 1028-2088, y_p
  // 2089-2822, y_a 2823-3670, z_p 3671-4551, z_a 4552-5595; the rotations
  // x_rot, y_rot, z_rot follow up to 9413). The x_a block comes first in the
  // file. imucal's groupby takes all rows of a label, which here is the block.
  const long kFirst[6] = {0, 1028, 2089, 2823, 3671, 4552};
  const long kLast[6] = {1027, 2088, 2822, 3670, 4551, 5595};
  std::array<Vec3, 6> sum;
  sum.fill(Vec3::Zero());
  std::array<std::size_t, 6> count{};
  std::array<long, 6> lo, hi;
  lo.fill(1L << 40);
  hi.fill(-1);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    for (std::size_t j = 0; j < 6; ++j) {
      if (r.part != kImucalLabels[j]) continue;
      if (count[j] > 0) {
        ASSERT_EQ(rows[i - 1].part, r.part) << "label " << r.part << " is split at row " << i;
        ASSERT_EQ(rows[i - 1].sample + 1, r.sample) << "samples not consecutive at row " << i;
      }
      sum[j] += r.acc;
      ++count[j];
      lo[j] = std::min(lo[j], r.sample);
      hi[j] = std::max(hi[j], r.sample);
    }
  }
  std::array<Vec3, 6> means;
  for (std::size_t j = 0; j < 6; ++j) {
    SCOPED_TRACE(kImucalLabels[j]);
    EXPECT_EQ(lo[j], kFirst[j]);
    EXPECT_EQ(hi[j], kLast[j]);
    ASSERT_EQ(count[j], static_cast<std::size_t>(kLast[j] - kFirst[j] + 1));
    means[j] = sum[j] / static_cast<double>(count[j]);  // np.mean: exact sum / n
    // The label means what imucal says: x_p reads +1 g (~2048) on x, x_a -1 g.
    EXPECT_EQ(nearest_six_position_pose(means[j]), j) << means[j].transpose();
  }

  SixPositionOptions o;
  o.gravity = kImucalFerrarisGravity_mps2;  // imucal: FerrarisCalibration(grav=9.81)
  auto r = calibrate_six_position(means, o);
  ASSERT_TRUE(r.ok()) << r.error().message;

  const std::string json = imucal::test::read_file(dir + "example_cal.json");
  const auto K = json_numbers(json, "K_a", 9), R = json_numbers(json, "R_a", 9),
             b = json_numbers(json, "b_a", 3);
  ASSERT_EQ(K.size(), 9u);
  ASSERT_EQ(R.size(), 9u);
  ASSERT_EQ(b.size(), 3u);
  Mat3 K_ref, R_ref;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      K_ref(i, j) = K[static_cast<std::size_t>(3 * i + j)];
      R_ref(i, j) = R[static_cast<std::size_t>(3 * i + j)];
    }
  const Vec3 b_ref(b[0], b[1], b[2]);
  const Mat3 K_got = r->ferraris.k.asDiagonal();
  const double dK = max_rel_diff(K_got, K_ref), dR = max_rel_diff(r->ferraris.R, R_ref),
               db = max_rel_diff(r->ferraris.b, b_ref);
  std::printf("imucal example_cal.json: max rel diff K_a %.3g, R_a %.3g, b_a %.3g\n", dK, dR, db);
  EXPECT_LT(dK, 1e-9);
  EXPECT_LT(dR, 1e-9);
  EXPECT_LT(db, 1e-9);
  // imucal's b_a is the per-axis rule; the mean of six differs by up to ~20 a.u.
  EXPECT_EIGEN_NEAR(r->bias_per_axis, b_ref, 1e-9 * b_ref.norm());
  std::printf("  per-axis b_a %s; mean of six %s\n",
              ::testing::PrintToString(r->bias_per_axis.transpose()).c_str(),
              ::testing::PrintToString(r->bias_mean_of_six.transpose()).c_str());
  for (const auto& w : r->warnings) std::printf("  warning: %s\n", w.c_str());
  // The calibrated static means are 9.81 m/s^2 long to first order.
  EXPECT_LT(r->quality.max_abs_after, 0.05);

  // The same through the recording procedure, with the labelled sections as
  // explicit segments of a recording in sample order at 204.8 Hz.
  std::vector<Row> ordered = rows;
  std::sort(ordered.begin(), ordered.end(),
            [](const Row& a, const Row& c) { return a.sample < c.sample; });
  Recording rec;
  for (const auto& row : ordered) {
    Sample s;
    s.t_s = static_cast<double>(row.sample) / 204.8;
    s.accel = row.acc;
    ASSERT_TRUE(rec.push_back(s).ok());
  }
  SixPositionProcedureOptions po;
  po.method = o;
  for (std::size_t j = 0; j < 6; ++j)
    po.segments.push_back(
        {static_cast<std::size_t>(kFirst[j]), static_cast<std::size_t>(kLast[j] + 1)});
  auto pr = run_six_position_procedure(rec, po);
  ASSERT_TRUE(pr.ok()) << pr.error().message;
  EXPECT_LT(max_rel_diff(Mat3(pr->result.ferraris.k.asDiagonal()), K_ref), 1e-9);
  EXPECT_LT(max_rel_diff(pr->result.ferraris.R, R_ref), 1e-9);
  EXPECT_LT(max_rel_diff(pr->result.ferraris.b, b_ref), 1e-9);
  ASSERT_TRUE(pr->result.has_uncertainty);
  std::printf("  u(b_a) %s a.u., u(k) %s a.u./(m/s^2)\n",
              ::testing::PrintToString(pr->result.uncertainty.bias.transpose()).c_str(),
              ::testing::PrintToString(pr->result.uncertainty.k.transpose()).c_str());

  // With still detection instead of the labels: the intervals are shorter
  // (and may come from the rotation sections, which start in a static pose),
  // so the result is close to imucal's but not equal.
  po.segments.clear();
  auto dr = run_six_position_procedure(rec, po);
  ASSERT_TRUE(dr.ok()) << dr.error().message;
  const double dKd = max_rel_diff(Mat3(dr->result.ferraris.k.asDiagonal()), K_ref);
  const double dRd = (dr->result.ferraris.R - R_ref).cwiseAbs().maxCoeff();
  const double dbd = (dr->result.ferraris.b - b_ref).cwiseAbs().maxCoeff();
  std::printf(
      "  detected still intervals (%zu): rel diff K_a %.3g, abs diff R_a %.3g, b_a %.3g a.u.\n",
      dr->detection->intervals.size(), dKd, dRd, dbd);
  EXPECT_LT(dKd, 5e-3);
  EXPECT_LT(dRd, 5e-3);
  EXPECT_LT(dbd, 2.0);
}

namespace {

struct Mpu9250Trial {
  std::array<Vec3, 6> means;   ///< pose order +X, -X, +Y, -Y, +Z, -Z up
  std::vector<Vec3> truth;     ///< file order
  std::vector<Vec3> measured;  ///< file order
};

/// Reads six_position_data_N.csv (rows z+, z-, y+, y-, x+, x-).
bool read_mpu9250_trial(const std::string& path, Mpu9250Trial& t) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return false;
  const auto head = split(line, ',');
  EXPECT_EQ(head.size(), 9u);
  EXPECT_EQ(head[0], "x_true (g)");
  EXPECT_EQ(head[1], "x_mean (g)");
  while (std::getline(in, line)) {
    if (line.empty() || line == "\r") continue;
    const auto f = split(line, ',');
    if (f.size() != 9) return false;
    t.truth.emplace_back(to_double(f[0]), to_double(f[3]), to_double(f[6]));
    t.measured.emplace_back(to_double(f[1]), to_double(f[4]), to_double(f[7]));
  }
  if (t.truth.size() != 6) return false;
  for (std::size_t r = 0; r < 6; ++r) {
    // The file's truth row decides the pose; it must be +-1 g on one axis.
    const std::size_t j = nearest_six_position_pose(t.truth[r]);
    EXPECT_EIGEN_NEAR(t.truth[r], six_position_pose_direction(j), 0.0);
    t.means[j] = t.measured[r];
  }
  return true;
}

/// Row `row` (1-based, after the two title lines) of optim_params_N.csv.
std::vector<double> read_optim_row(const std::string& path, int row) {
  std::ifstream in(path);
  std::string line;
  for (int i = 0; i < 2 + row && std::getline(in, line);) ++i;
  std::vector<double> out;
  for (const auto& f : split(line, ',')) out.push_back(to_double(f));
  return out;
}

}  // namespace

TEST(RealDataSixPosition, ReproducesMpu9250PublishedLeastSquaresFits) {
  IMUCAL_REQUIRE_DATA();
  const std::string dir = data_dir() + "/mpu9250_six_position/";
  double max_diff = 0.0, max_rel = 0.0;
  for (int trial = 1; trial <= 3; ++trial) {
    SCOPED_TRACE(trial);
    const std::string data = dir + "six_position_data_" + std::to_string(trial) + ".csv";
    const std::string params = dir + "optim_params_" + std::to_string(trial) + ".csv";
    if (!std::filesystem::exists(data) || !std::filesystem::exists(params))
      GTEST_SKIP() << "missing " << data << " or " << params;
    Mpu9250Trial t;
    ASSERT_TRUE(read_mpu9250_trial(data, t)) << data;
    const auto p = read_optim_row(params, 3);
    ASSERT_EQ(p.size(), 12u) << params;
    const Vec3 b_ref(p[0], p[1], p[2]);
    Mat3 S_ref;
    S_ref << p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11];

    SixPositionOptions o;  // gravity 1: the truths are +-1 g
    auto ls = calibrate_six_position_least_squares(t.means, o);
    ASSERT_TRUE(ls.ok()) << ls.error().message;
    const double dS = (ls->fit.S_f - S_ref).cwiseAbs().maxCoeff();
    const double db = (ls->fit.b - b_ref).cwiseAbs().maxCoeff();
    EXPECT_LT(dS, 1e-9);
    EXPECT_LT(db, 1e-9);
    max_diff = std::max({max_diff, dS, db});
    max_rel = std::max({max_rel, max_rel_diff(ls->fit.S_f, S_ref), max_rel_diff(ls->fit.b, b_ref)});

    // The generic fit on the file's own truth columns gives the same.
    auto g = fit_forward_model(t.truth, t.measured);
    ASSERT_TRUE(g.ok()) << g.error().message;
    EXPECT_EIGEN_NEAR(g->S_f, ls->fit.S_f, 1e-12);
    EXPECT_EIGEN_NEAR(g->b, ls->fit.b, 1e-12);

    // The closed form: the same S_f, the per-axis bias instead of the mean of six.
    auto cf = calibrate_six_position(t.means, o);
    ASSERT_TRUE(cf.ok()) << cf.error().message;
    EXPECT_EIGEN_NEAR(cf->forward, S_ref, 1e-9);
    EXPECT_EIGEN_NEAR(cf->bias_mean_of_six, b_ref, 1e-9);
    const Vec3 bdiff = cf->calibration.b - b_ref;
    std::printf(
        "MPU-9250 trial %d: LS |diff| S %.3g, b %.3g; closed form S_f |diff| %.3g, per-axis b - "
        "published b = (%.6f, %.6f, %.6f) g, midpoint spread %.4f g, residuals after rms %.2e g\n",
        trial, dS, db, (cf->forward - S_ref).cwiseAbs().maxCoeff(), bdiff.x(), bdiff.y(), bdiff.z(),
        cf->midpoint_spread, cf->quality.rms_after);
    // Close: the biases differ by the spread of the pair midpoints (< 1 %).
    EXPECT_LT(bdiff.cwiseAbs().maxCoeff(), 0.01);
    EXPECT_LT(cf->quality.rms_after, ls->quality.rms_after + 0.01);
  }
  std::printf("MPU-9250 six-position fits: max |diff| %.3g, max rel diff %.3g\n", max_diff,
              max_rel);
}
