// libFuzzer target: the calibration file reader, parse_calibration_json()
// (src/io/calibration_io.cpp).
//
// Properties: it never crashes, leaks or hits UB; a rejection is a parse error
// "source:line:column: ..." or an unsupported (newer version) error; an
// accepted file has at least one block, finite values, a positive gravity and
// a non-singular matrix, and to_json() of it parses back to the same
// calibration, bit for bit.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "fuzz_util.hpp"
#include "imucal/calibration_io.hpp"

using namespace imucal;
using imucal_fuzz::fail;

namespace {

void check_block(const std::optional<CalibrationBlock>& b, const char* name) {
  if (!b) return;
  for (int i = 0; i < 9; ++i)
    IMUCAL_FUZZ_CHECK(std::isfinite(b->cal.S.data()[i]), std::string(name) + ": matrix not finite");
  for (int i = 0; i < 3; ++i)
    IMUCAL_FUZZ_CHECK(std::isfinite(b->cal.b[i]), std::string(name) + ": bias not finite");
  IMUCAL_FUZZ_CHECK(std::isfinite(b->gravity) && b->gravity > 0, std::string(name) + ": gravity");
  IMUCAL_FUZZ_CHECK(b->cal.S.determinant() != 0.0,
                    std::string(name) + ": singular matrix accepted");
}

std::string block_diff(const std::optional<CalibrationBlock>& a,
                       const std::optional<CalibrationBlock>& b, const char* name) {
  if (a.has_value() != b.has_value()) return std::string(name) + " present in one only";
  if (!a) return {};
  for (int i = 0; i < 9; ++i)
    if (!imucal_fuzz::same_bits(a->cal.S.data()[i], b->cal.S.data()[i]))
      return std::string(name) + ".matrix";
  for (int i = 0; i < 3; ++i)
    if (!imucal_fuzz::same_bits(a->cal.b[i], b->cal.b[i])) return std::string(name) + ".bias";
  if (!imucal_fuzz::same_bits(a->gravity, b->gravity)) return std::string(name) + ".gravity";
  if (a->method != b->method) return std::string(name) + ".method";
  return {};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.json";
  auto cal = parse_calibration_json(text, source);
  if (!cal) {
    const Error& e = cal.error();
    IMUCAL_FUZZ_CHECK(e.code == ErrorCode::parse || e.code == ErrorCode::unsupported,
                      std::string("unexpected error code ") + to_string(e.code) + ": " + e.message);
    IMUCAL_FUZZ_CHECK(imucal_fuzz::has_location_prefix(e.message, source),
                      "error without file:line:column: " + e.message);
    return 0;
  }
  const CalibrationFile& f = *cal;
  IMUCAL_FUZZ_CHECK(f.accelerometer || f.gyroscope || f.magnetometer,
                    "accepted a file without blocks");
  check_block(f.accelerometer, "accelerometer");
  check_block(f.gyroscope, "gyroscope");
  check_block(f.magnetometer, "magnetometer");
  const std::string out = to_json(f);
  auto again = parse_calibration_json(out, "roundtrip.json");
  if (!again) fail("to_json() output does not read back: " + again.error().message + "\n" + out);
  for (std::string d : {block_diff(f.accelerometer, again->accelerometer, "accelerometer"),
                        block_diff(f.gyroscope, again->gyroscope, "gyroscope"),
                        block_diff(f.magnetometer, again->magnetometer, "magnetometer")})
    if (!d.empty()) fail("round trip differs: " + d);
  return 0;
}
