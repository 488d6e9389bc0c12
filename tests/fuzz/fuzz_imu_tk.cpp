// libFuzzer target: imu_tk's text calibration file, parse_imu_tk_matrices() and
// import_calibration(..., ImportFormat::imu_tk) (src/io/formats.cpp).
//
// Properties: it never crashes, leaks or hits UB; a rejection is a parse error
// "source:line:column: ..."; accepted matrices are finite, and
// format_imu_tk_matrices() of them reads back to the same matrices, bit for bit;
// the import gives the block S = T K and b of the parse; for a file in imu_tk's
// own form (unit diagonal T, diagonal K) the export imu_tk_matrices() of that S
// gives back the same K (values) and b (bits) and a T whose product with K is S again.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_util.hpp"
#include "imucal/formats.hpp"

using namespace imucal;
using imucal_fuzz::fail;
using imucal_fuzz::same_bits;

namespace {

std::string mat_diff(const Mat3& a, const Mat3& b, const char* name) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (!same_bits(a(i, j), b(i, j)))
        return std::string(name) + "(" + std::to_string(i) + "," + std::to_string(j) + ")";
  return {};
}

std::string vec_diff(const Vec3& a, const Vec3& b, const char* name) {
  for (int i = 0; i < 3; ++i)
    if (!same_bits(a[i], b[i])) return std::string(name) + "[" + std::to_string(i) + "]";
  return {};
}

bool imu_tk_own_form(const ImuTkMatrices& m) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (i == j && m.T(i, j) != 1.0) return false;
      if (i != j && m.K(i, j) != 0.0) return false;
    }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz_acc.calib";
  auto m = parse_imu_tk_matrices(text, source);
  auto imported = import_calibration(text, source, ImportFormat::imu_tk,
                                     ImportOptions{CalibrationBlockKind::gyroscope, {}});
  IMUCAL_FUZZ_CHECK(m.ok() == imported.ok(), "the parse and the import disagree");
  if (!m) {
    const Error& e = m.error();
    IMUCAL_FUZZ_CHECK(e.code == ErrorCode::parse,
                      std::string("unexpected error code ") + to_string(e.code) + ": " + e.message);
    IMUCAL_FUZZ_CHECK(imucal_fuzz::has_location_prefix(e.message, source),
                      "error without file:line:column: " + e.message);
    return 0;
  }
  IMUCAL_FUZZ_CHECK(m->T.allFinite() && m->K.allFinite() && m->b.allFinite(),
                    "non-finite value accepted");
  const std::string out = format_imu_tk_matrices(*m);
  auto again = parse_imu_tk_matrices(out, "roundtrip.calib");
  if (!again) fail("format_imu_tk_matrices() does not read back: " + again.error().message);
  for (std::string d : {mat_diff(m->T, again->T, "T"), mat_diff(m->K, again->K, "K"),
                        vec_diff(m->b, again->b, "b")})
    if (!d.empty()) fail("round trip differs: " + d + "\n" + out);

  const TriadCalibration cal = imu_tk_calibration(*m);
  IMUCAL_FUZZ_CHECK(
      imported->file.gyroscope && !imported->file.accelerometer && !imported->file.magnetometer,
      "the import fills the block asked for only");
  const CalibrationBlock& g = *imported->file.gyroscope;
  if (std::string d = mat_diff(cal.S, g.cal.S, "S") + vec_diff(cal.b, g.cal.b, "b"); !d.empty())
    fail("the imported block is not T K, b of the file: " + d);
  if (!imu_tk_own_form(*m) || !cal.S.allFinite()) return 0;
  auto back = imu_tk_matrices(cal);
  if (!back) return 0;  // a zero or tiny diagonal of S: refused in words (imu_tk cannot hold it)
  // K: the same values (a -0 off the diagonal comes back as 0), b: the same bits
  IMUCAL_FUZZ_CHECK(m->K == back->K, "imu_tk_matrices() of an imu_tk file's S changes K");
  if (std::string d = vec_diff(m->b, back->b, "b"); !d.empty())
    fail("imu_tk_matrices() of an imu_tk file's S changes " + d);
  const Mat3 S2 = imu_tk_calibration(*back).S;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      IMUCAL_FUZZ_CHECK(
          S2(i, j) == cal.S(i, j),
          "T' K of the export is not S at (" + std::to_string(i) + "," + std::to_string(j) + ")");
  return 0;
}
