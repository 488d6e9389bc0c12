// libFuzzer target: the whole-file CSV recording reader, parse_recording_csv()
// (src/io/recording_io.cpp), under every option set of csv_option_sets().
//
// Properties: it never crashes, leaks or hits UB; a rejection is a parse error
// "source:line:column: ..." (or invalid_argument for the options); an accepted
// recording passes Recording::validate(), its CsvReadInfo agrees with it, and
// format_recording_csv() of it parses back to the same samples, bit for bit.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_util.hpp"
#include "imucal/recording_io.hpp"

using namespace imucal;
using imucal_fuzz::fail;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.csv";
  const auto sets = imucal_fuzz::csv_option_sets();
  for (std::size_t k = 0; k < sets.size(); ++k) {
    CsvReadInfo info;
    auto rec = parse_recording_csv(text, source, sets[k], &info);
    if (!rec) {
      const Error& e = rec.error();
      IMUCAL_FUZZ_CHECK(e.code == ErrorCode::parse || e.code == ErrorCode::invalid_argument,
                        "option set " + std::to_string(k) + ": unexpected error code " +
                            to_string(e.code) + ": " + e.message);
      if (e.code == ErrorCode::parse)
        IMUCAL_FUZZ_CHECK(imucal_fuzz::has_location_prefix(e.message, source),
                          "option set " + std::to_string(k) +
                              ": parse error without file:line:column: " + e.message);
      continue;
    }
    const Recording& r = *rec;
    if (Status st = r.validate(); !st)
      fail("option set " + std::to_string(k) +
           ": accepted recording fails validate(): " + st.error().message);
    IMUCAL_FUZZ_CHECK(r.size() > 0, "accepted an empty recording");
    IMUCAL_FUZZ_CHECK(info.data_rows == r.size(), "info.data_rows");
    IMUCAL_FUZZ_CHECK(r.size() <= size, "more rows than bytes");
    IMUCAL_FUZZ_CHECK(info.first_data_line >= 1 && info.first_data_line > info.header_line,
                      "info.first_data_line");
    IMUCAL_FUZZ_CHECK(info.has_header == (info.header_line != 0), "info.has_header");
    // Round trip: the writer's text reads back to the same doubles.
    auto text2 = format_recording_csv(r);
    if (!text2) fail("format_recording_csv of an accepted recording: " + text2.error().message);
    auto rec2 = parse_recording_csv(*text2, "roundtrip.csv");
    if (!rec2) fail("the written CSV does not read back: " + rec2.error().message);
    const std::string d = imucal_fuzz::recording_diff(r, *rec2);
    if (!d.empty()) fail("option set " + std::to_string(k) + ": round trip differs at " + d);
  }
  return 0;
}
