// libFuzzer target: imucal's (Python) calibration JSON, parse_imucal_python_json()
// and import_calibration(..., ImportFormat::imucal_json) (src/io/formats.cpp).
//
// Properties: it never crashes, leaks or hits UB; a rejection is a parse error
// "source:line:column: ..." or an unsupported (newer _format_version) error; an
// accepted file has the accelerometer and gyroscope blocks, finite and
// non-singular, with a positive gravity; format_imucal_python_json() of them
// reads back, with the same biases bit for bit and the same S to a relative
// 1e-9 of its norm times its condition number (S = R^-1 K^-1 and back); the
// import with one block asked for keeps that block alone.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/LU>  // Mat3::inverse() (without it, Eigen recurses forever)

#include "fuzz_util.hpp"
#include "imucal/formats.hpp"

using namespace imucal;
using imucal_fuzz::fail;
using imucal_fuzz::same_bits;

namespace {

void check_block(const std::optional<CalibrationBlock>& b, const char* name) {
  IMUCAL_FUZZ_CHECK(b.has_value(), std::string("accepted without the ") + name + " block");
  IMUCAL_FUZZ_CHECK(b->cal.S.allFinite() && b->cal.b.allFinite(),
                    std::string(name) + ": non-finite value accepted");
  IMUCAL_FUZZ_CHECK(std::isfinite(b->gravity) && b->gravity > 0, std::string(name) + ": gravity");
  IMUCAL_FUZZ_CHECK(b->cal.S.determinant() != 0.0, std::string(name) + ": singular S accepted");
  if (b->g_sensitivity)
    IMUCAL_FUZZ_CHECK(b->g_sensitivity->allFinite(), std::string(name) + ": K_ga not finite");
}

void check_same(const CalibrationBlock& a, const CalibrationBlock& b, const char* name) {
  for (int i = 0; i < 3; ++i)
    IMUCAL_FUZZ_CHECK(same_bits(a.cal.b[i], b.cal.b[i]),
                      std::string(name) + ": the bias changes in the round trip");
  const Mat3 inv = a.cal.S.inverse();
  const double cond = a.cal.S.norm() * inv.norm();
  if (!std::isfinite(cond) || cond > 1e6) return;  // too ill-conditioned to compare
  const double err = (a.cal.S - b.cal.S).norm();
  IMUCAL_FUZZ_CHECK(err <= 1e-9 * cond * a.cal.S.norm(),
                    std::string(name) + ": S changes in the round trip by " + std::to_string(err));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz_cal.json";
  auto r = parse_imucal_python_json(text, source);
  if (!r) {
    const Error& e = r.error();
    IMUCAL_FUZZ_CHECK(e.code == ErrorCode::parse || e.code == ErrorCode::unsupported,
                      std::string("unexpected error code ") + to_string(e.code) + ": " + e.message);
    IMUCAL_FUZZ_CHECK(imucal_fuzz::has_location_prefix(e.message, source),
                      "error without file:line:column: " + e.message);
    return 0;
  }
  const CalibrationFile& f = r->file;
  check_block(f.accelerometer, "accelerometer");
  check_block(f.gyroscope, "gyroscope");
  IMUCAL_FUZZ_CHECK(!f.magnetometer, "a magnetometer block from imucal's JSON");
  auto only = import_calibration(text, source, ImportFormat::imucal_json,
                                 ImportOptions{CalibrationBlockKind::accelerometer, {}});
  IMUCAL_FUZZ_CHECK(only.ok() && only->file.accelerometer && !only->file.gyroscope,
                    "the import of the accelerometer block alone");
  auto out = format_imucal_python_json(f);
  if (!out) return 0;  // e.g. a matrix to_ferraris() cannot split: refused in words
  auto again = parse_imucal_python_json(out->text, "roundtrip.json");
  if (!again)
    fail("format_imucal_python_json() does not read back: " + again.error().message + "\n" +
         out->text);
  check_same(*f.accelerometer, *again->file.accelerometer, "accelerometer");
  check_same(*f.gyroscope, *again->file.gyroscope, "gyroscope");
  return 0;
}
