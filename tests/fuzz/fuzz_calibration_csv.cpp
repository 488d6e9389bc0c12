// libFuzzer target: the reference tool's calibration CSV reader,
// parse_calibration_csv() (src/io/calibration_io.cpp).
//
// Properties: it never crashes, leaks or hits UB; a rejection is a parse error
// "source:line:column: ..."; an accepted calibration is finite with a
// non-singular matrix, and to_csv() of it parses back to the same numbers, bit
// for bit.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_util.hpp"
#include "imucal/calibration_io.hpp"

using namespace imucal;
using imucal_fuzz::fail;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz_cal.csv";
  auto cal = parse_calibration_csv(text, source);
  if (!cal) {
    const Error& e = cal.error();
    IMUCAL_FUZZ_CHECK(e.code == ErrorCode::parse,
                      std::string("unexpected error code ") + to_string(e.code) + ": " + e.message);
    IMUCAL_FUZZ_CHECK(imucal_fuzz::has_location_prefix(e.message, source),
                      "error without file:line:column: " + e.message);
    return 0;
  }
  for (int i = 0; i < 9; ++i)
    IMUCAL_FUZZ_CHECK(std::isfinite(cal->S.data()[i]), "matrix not finite");
  for (int i = 0; i < 3; ++i) IMUCAL_FUZZ_CHECK(std::isfinite(cal->b[i]), "bias not finite");
  IMUCAL_FUZZ_CHECK(cal->S.determinant() != 0.0, "singular matrix accepted");
  const std::string out = to_csv(*cal);
  auto again = parse_calibration_csv(out, "roundtrip.csv");
  if (!again) fail("to_csv() output does not read back: " + again.error().message + "\n" + out);
  for (int i = 0; i < 9; ++i)
    if (!imucal_fuzz::same_bits(cal->S.data()[i], again->S.data()[i]))
      fail("round trip: matrix differs");
  for (int i = 0; i < 3; ++i)
    if (!imucal_fuzz::same_bits(cal->b[i], again->b[i])) fail("round trip: bias differs");
  return 0;
}
