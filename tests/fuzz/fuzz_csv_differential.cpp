// libFuzzer target: the two CSV recording readers agree. For the default
// options and one more option set of csv_option_sets() chosen by the input's
// length (each stream open allocates 1 MiB: two opens keep the fuzzer fast; with
// IMUCAL_FUZZ_ALL_SETS=1, as in the replay ctests, every set), the
// whole-file parse_recording_csv()
// (src/io/recording_io.cpp) and the streaming CsvStreamReader (src/csv_stream.cpp,
// allow_non_finite off, chunks of 1 to 64 rows) must both accept or both
// reject the input, with the same error code; on acceptance they must deliver
// the same samples bit for bit and the same layout (columns, header line,
// first data line, delimiter, time scale, row count).
//
// Inputs are small, and CsvStreamReader reads 1 MiB at a time: for one input in 16 the
// comparison is repeated (default options) with the input placed after ~1 MiB of
// comment lines, so that the buffer refill (a line carried across two reads) falls
// inside it, at an offset chosen by the input's first byte.
//
// With IMUCAL_FUZZ_COMPARE_MESSAGES=1 in the environment the error messages
// must be equal too (the stream reader documents "the same error messages";
// off by default, see README.md).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_util.hpp"
#include "imucal/csv_stream.hpp"
#include "imucal/recording_io.hpp"

using namespace imucal;
using imucal_fuzz::fail;

namespace {

std::string printable(std::string_view s) {
  std::string out;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", u);
      out += b;
    }
  }
  return out;
}

bool compare_messages() {
  static const bool on = [] {
    const char* e = std::getenv("IMUCAL_FUZZ_COMPARE_MESSAGES");
    return e != nullptr && std::string(e) == "1";
  }();
  return on;
}

// CsvStreamReader's read size (kBufferBytes in src/csv_stream.cpp).
constexpr std::size_t kStreamBufferBytes = std::size_t(1) << 20;

// ~1 MiB of '#' comment lines (each under 1000 bytes) ending `back` bytes before
// the stream reader's first refill, then the input.
std::string padded(std::string_view text, std::size_t back) {
  std::string out;
  out.reserve(kStreamBufferBytes + text.size());
  const std::size_t target = kStreamBufferBytes - back;
  while (out.size() < target) {
    const std::size_t len = std::min<std::size_t>(1000, target - out.size());  // with its '\n'
    if (len >= 2) out.append("#").append(len - 2, 'c');
    out.push_back('\n');  // a 1-byte remainder is a blank line
  }
  out.append(text);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const imucal_fuzz::MemFile file(data, size);
  const auto sets = imucal_fuzz::csv_option_sets();
  static constexpr std::size_t kChunkRows[] = {64, 1, 3, 2, 7};
  std::vector<std::size_t> ks = {0, 1 + size % (sets.size() - 1)};
  if (imucal_fuzz::all_csv_sets()) {
    ks.clear();
    for (std::size_t k = 0; k < sets.size(); ++k) ks.push_back(k);
  }
  for (std::size_t k : ks) {
    if (!imucal_fuzz::csv_set_enabled(k)) continue;
    const std::string where = "option set " + std::to_string(k) + ": ";
    CsvReadInfo info;
    auto whole = parse_recording_csv(text, file.path(), sets[k], &info);
    CsvStreamOptions sopt;
    sopt.csv = sets[k];
    const imucal_fuzz::StreamRead s =
        imucal_fuzz::read_stream(file.path(), sopt, kChunkRows[k % std::size(kChunkRows)]);
    if (whole.ok() != s.ok)
      fail(where + (whole.ok() ? "whole-file reader accepts (" + std::to_string(whole->size()) +
                                     " rows), stream reader rejects: " + printable(s.error.message)
                               : "stream reader accepts (" + std::to_string(s.rec.size()) +
                                     " rows), whole-file reader rejects: " +
                                     printable(whole.error().message)));
    if (!s.ok) {
      if (whole.error().code != s.error.code)
        fail(where + "error codes differ: whole-file " + to_string(whole.error().code) + " (" +
             printable(whole.error().message) + "), stream " + to_string(s.error.code) + " (" +
             printable(s.error.message) + ")");
      if (compare_messages() && whole.error().message != s.error.message)
        fail(where + "messages differ:\n  whole-file: " + printable(whole.error().message) +
             "\n  stream:     " + printable(s.error.message));
      continue;
    }
    const std::string d = imucal_fuzz::recording_diff(*whole, s.rec);
    if (!d.empty()) fail(where + "samples differ at " + d);
    IMUCAL_FUZZ_CHECK(info.columns.size() == s.info.columns.size(), where + "column count");
    for (std::size_t i = 0; i < info.columns.size(); ++i) {
      IMUCAL_FUZZ_CHECK(info.columns[i].name == s.info.columns[i].name, where + "column name");
      IMUCAL_FUZZ_CHECK(info.columns[i].canonical == s.info.columns[i].canonical,
                        where + "column mapping");
    }
    IMUCAL_FUZZ_CHECK(info.has_header == s.info.has_header, where + "has_header");
    IMUCAL_FUZZ_CHECK(info.header_line == s.info.header_line,
                      where + "header_line " + std::to_string(info.header_line) + " vs " +
                          std::to_string(s.info.header_line));
    IMUCAL_FUZZ_CHECK(info.first_data_line == s.info.first_data_line,
                      where + "first_data_line " + std::to_string(info.first_data_line) + " vs " +
                          std::to_string(s.info.first_data_line));
    IMUCAL_FUZZ_CHECK(info.data_rows == s.info.data_rows, where + "data_rows");
    IMUCAL_FUZZ_CHECK(info.delimiter == s.info.delimiter, where + "delimiter");
    IMUCAL_FUZZ_CHECK(imucal_fuzz::same_bits(info.time_scale, s.info.time_scale),
                      where + "time_scale");
    IMUCAL_FUZZ_CHECK(info.time_from_sample_rate == s.info.time_from_sample_rate,
                      where + "time_from_sample_rate");
  }
  if (size > 0 && (size % 16 == 0 || imucal_fuzz::all_csv_sets()) &&
      imucal_fuzz::csv_set_enabled(0)) {
    const std::string big = padded(text, 1 + data[0] % 128);
    const imucal_fuzz::MemFile big_file(reinterpret_cast<const std::uint8_t*>(big.data()),
                                        big.size());
    auto whole = parse_recording_csv(big, big_file.path());
    const imucal_fuzz::StreamRead s = imucal_fuzz::read_stream(big_file.path(), {}, 5);
    if (whole.ok() != s.ok)
      fail("after 1 MiB of comments: " +
           (whole.ok()
                ? "whole-file reader accepts, stream reader rejects: " + printable(s.error.message)
                : "stream reader accepts, whole-file reader rejects: " +
                      printable(whole.error().message)));
    if (s.ok) {
      const std::string d = imucal_fuzz::recording_diff(*whole, s.rec);
      if (!d.empty()) fail("after 1 MiB of comments: samples differ at " + d);
    } else if (whole.error().code != s.error.code) {
      fail("after 1 MiB of comments: error codes differ");
    }
  }
  return 0;
}
