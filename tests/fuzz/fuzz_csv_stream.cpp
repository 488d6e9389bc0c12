// libFuzzer target: the streaming CSV recording reader, CsvStreamReader
// (src/io/csv_stream.cpp), opened on the input as an in-memory file, under one
// option set of csv_option_sets() chosen by the input's length (each open
// allocates a 1 MiB buffer: opening once per input keeps the fuzzer fast), in
// chunks of 1 to 64 rows, with or without CsvStreamOptions::allow_non_finite
// (with IMUCAL_FUZZ_ALL_SETS=1, as in the replay ctests: every set, both ways).
//
// Properties: it never crashes, leaks or hits UB; a rejection is an io error or
// a parse error "path:line:column: ..." (or invalid_argument for the options);
// every chunk is consistent (read_stream() in fuzz_util.hpp) and info()
// counts the rows delivered.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_util.hpp"
#include "imucal/csv_stream.hpp"

using namespace imucal;

namespace {
void check(const imucal_fuzz::MemFile& file, const std::vector<CsvReadOptions>& sets, std::size_t k,
           bool allow_non_finite, std::size_t chunk_rows);
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const imucal_fuzz::MemFile file(data, size);
  const auto sets = imucal_fuzz::csv_option_sets();
  static constexpr std::size_t kChunkRows[] = {1, 3, 64, 2, 7};
  // (set, allow_non_finite, chunk rows): one picked by length, or all of them.
  struct Run {
    std::size_t k;
    bool allow;
    std::size_t chunk;
  };
  std::vector<Run> runs;
  if (imucal_fuzz::all_csv_sets()) {
    for (std::size_t k = 0; k < sets.size(); ++k)
      for (bool allow : {false, true}) runs.push_back({k, allow, kChunkRows[k]});
  } else {
    runs.push_back({size % sets.size(), (size / sets.size()) % 2 == 1,
                    kChunkRows[(size / 2) % std::size(kChunkRows)]});
  }
  for (const Run& run : runs) check(file, sets, run.k, run.allow, run.chunk);
  return 0;
}

namespace {

void check(const imucal_fuzz::MemFile& file, const std::vector<CsvReadOptions>& sets, std::size_t k,
           bool allow_non_finite, std::size_t chunk_rows) {
  if (!imucal_fuzz::csv_set_enabled(k)) return;
  CsvStreamOptions opt;
  opt.csv = sets[k];
  opt.allow_non_finite = allow_non_finite;
  const imucal_fuzz::StreamRead s = imucal_fuzz::read_stream(file.path(), opt, chunk_rows);
  if (!s.ok) {
    const Error& e = s.error;
    IMUCAL_FUZZ_CHECK(e.code == ErrorCode::parse || e.code == ErrorCode::invalid_argument,
                      "option set " + std::to_string(k) + ": unexpected error code " +
                          to_string(e.code) + ": " + e.message);
    if (e.code == ErrorCode::parse)
      IMUCAL_FUZZ_CHECK(imucal_fuzz::has_location_prefix(e.message, file.path()),
                        "option set " + std::to_string(k) +
                            ": parse error without file:line:column: " + e.message);
    return;
  }
  IMUCAL_FUZZ_CHECK(s.rec.size() > 0, "accepted an input without rows");
  IMUCAL_FUZZ_CHECK(s.info.first_data_line >= 1 && s.info.first_data_line > s.info.header_line,
                    "info().first_data_line");
}

}  // namespace
