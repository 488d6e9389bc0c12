// libFuzzer target: Magneto's printed output (.lis), parse_magneto_output() and
// import_calibration(..., ImportFormat::magneto) (src/io/formats.cpp).
//
// Properties: it never crashes, leaks or hits UB; a rejection is a parse error
// "source:line:column: ..."; an accepted output has a finite, non-singular Ainv,
// a finite B and an Hm that is 0 (not printed) or finite and positive; the import
// gives the magnetometer block S = Ainv, b = B with the gravity Hm (1 without
// one), and that block is a valid calibration file: to_json() reads back.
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

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.lis";
  auto m = parse_magneto_output(text, source);
  auto imported = import_calibration(text, source, ImportFormat::magneto);
  IMUCAL_FUZZ_CHECK(m.ok() == imported.ok(), "the parse and the import disagree");
  if (!m) {
    const Error& e = m.error();
    IMUCAL_FUZZ_CHECK(e.code == ErrorCode::parse,
                      std::string("unexpected error code ") + to_string(e.code) + ": " + e.message);
    IMUCAL_FUZZ_CHECK(imucal_fuzz::has_location_prefix(e.message, source),
                      "error without file:line:column: " + e.message);
    return 0;
  }
  IMUCAL_FUZZ_CHECK(m->cal.S.allFinite() && m->cal.b.allFinite(), "non-finite value accepted");
  IMUCAL_FUZZ_CHECK(m->cal.S.determinant() != 0.0, "singular Ainv accepted");
  IMUCAL_FUZZ_CHECK(m->hm == 0.0 || (std::isfinite(m->hm) && m->hm > 0.0), "bad Hm accepted");
  const CalibrationFile& f = imported->file;
  IMUCAL_FUZZ_CHECK(f.magnetometer && !f.accelerometer && !f.gyroscope,
                    "the import fills the magnetometer block only");
  const CalibrationBlock& b = *f.magnetometer;
  for (int i = 0; i < 9; ++i)
    IMUCAL_FUZZ_CHECK(same_bits(b.cal.S.data()[i], m->cal.S.data()[i]), "imported S is not Ainv");
  for (int i = 0; i < 3; ++i)
    IMUCAL_FUZZ_CHECK(same_bits(b.cal.b[i], m->cal.b[i]), "imported b is not B");
  IMUCAL_FUZZ_CHECK(b.gravity == (m->hm > 0.0 ? m->hm : 1.0), "imported gravity is not Hm");
  const std::string json = to_json(f);
  auto again = parse_calibration_json(json, "roundtrip.json");
  if (!again)
    fail("the imported block is not a valid calibration file: " + again.error().message + "\n" +
         json);
  return 0;
}
