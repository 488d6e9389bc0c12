// Helpers shared by the libFuzzer targets of tests/fuzz (see README.md there).
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "imucal/csv_stream.hpp"
#include "imucal/recording.hpp"
#include "imucal/recording_io.hpp"
#include "imucal/result.hpp"

namespace imucal_fuzz {

/// Reports a broken property and aborts, so that libFuzzer saves the input as a crash.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "\nFUZZ PROPERTY VIOLATED: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// Checks a property; fails with the message when it does not hold.
#define IMUCAL_FUZZ_CHECK(cond, msg)                                                  \
  do {                                                                                \
    if (!(cond)) ::imucal_fuzz::fail(std::string(#cond) + " -- " + std::string(msg)); \
  } while (0)

/// Two doubles are the same bits (NaN and -0 compared exactly).
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Two recordings hold the same samples, bit for bit. Returns a description
/// of the first difference, empty when equal.
inline std::string recording_diff(const imucal::Recording& a, const imucal::Recording& b) {
  if (a.t_s.size() != b.t_s.size())
    return "sizes " + std::to_string(a.t_s.size()) + " vs " + std::to_string(b.t_s.size());
  auto vec_col = [&](const std::vector<imucal::Vec3>& x, const std::vector<imucal::Vec3>& y,
                     const char* name) -> std::string {
    if (x.size() != y.size())
      return std::string(name) + " sizes " + std::to_string(x.size()) + " vs " +
             std::to_string(y.size());
    for (std::size_t i = 0; i < x.size(); ++i)
      for (int k = 0; k < 3; ++k)
        if (!same_bits(x[i][k], y[i][k]))
          return std::string(name) + "[" + std::to_string(i) + "][" + std::to_string(k) + "]";
    return {};
  };
  auto scalar_col = [&](const std::vector<double>& x, const std::vector<double>& y,
                        const char* name) -> std::string {
    if (x.size() != y.size())
      return std::string(name) + " sizes " + std::to_string(x.size()) + " vs " +
             std::to_string(y.size());
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!same_bits(x[i], y[i])) return std::string(name) + "[" + std::to_string(i) + "]";
    return {};
  };
  for (std::string d : {scalar_col(a.t_s, b.t_s, "t_s"), vec_col(a.accel, b.accel, "accel"),
                        vec_col(a.gyro, b.gyro, "gyro"), vec_col(a.mag, b.mag, "mag"),
                        scalar_col(a.temp_C, b.temp_C, "temp_C")})
    if (!d.empty()) return d;
  return {};
}

/// The option sets every CSV input is read with: the defaults (a header row
/// with a time column), a sample rate (no time column), Arduino-style column
/// names for a headerless file (time in ms), skipped title lines with a
/// forced ';', and a whitespace-delimited headerless file with a skipped
/// first column.
inline std::vector<imucal::CsvReadOptions> csv_option_sets() {
  std::vector<imucal::CsvReadOptions> sets(5);
  sets[1].sample_rate_hz = 100.0;
  sets[2].columns = {"t_ms", "ax", "ay", "az", "gx", "gy", "gz"};
  sets[3].skip_lines = 2;
  sets[3].delimiter = ';';
  sets[3].sample_rate_hz = 50.0;
  sets[4].columns = {"-", "ax", "ay", "az"};
  sets[4].delimiter = ' ';
  sets[4].sample_rate_hz = 200.0;
  sets[4].time_scale = 1e-3;
  return sets;
}

/// Whether to read every input under every option set (IMUCAL_FUZZ_ALL_SETS=1, set by
/// the replay ctests) instead of the one or two a fuzzing run picks by input length.
inline bool all_csv_sets() {
  static const bool on = [] {
    const char* e = std::getenv("IMUCAL_FUZZ_ALL_SETS");
    return e != nullptr && std::string(e) == "1";
  }();
  return on;
}

/// Whether option set k is enabled: all unless IMUCAL_FUZZ_CSV_SETS lists some
/// (comma separated indices, e.g. "0,1,3", to fuzz past a known bug of one set).
inline bool csv_set_enabled(std::size_t k) {
  static const std::string sets = [] {
    const char* e = std::getenv("IMUCAL_FUZZ_CSV_SETS");
    return e != nullptr ? std::string(e) : std::string();
  }();
  if (sets.empty()) return true;
  std::size_t pos = 0;
  while (pos <= sets.size()) {
    const std::size_t comma = std::min(sets.find(',', pos), sets.size());
    if (sets.substr(pos, comma - pos) == std::to_string(k)) return true;
    pos = comma + 1;
  }
  return false;
}

/// A parse error's message starts with "source:line:column: " (line and
/// column decimal, >= 1), as every reader documents.
inline bool has_location_prefix(const std::string& msg, const std::string& source) {
  if (msg.compare(0, source.size(), source) != 0) return false;
  std::size_t i = source.size();
  for (int part = 0; part < 2; ++part) {
    if (i >= msg.size() || msg[i] != ':') return false;
    ++i;
    const std::size_t start = i;
    while (i < msg.size() && std::isdigit(static_cast<unsigned char>(msg[i]))) ++i;
    if (i == start || (i - start == 1 && msg[start] == '0')) return false;
  }
  return i + 1 < msg.size() && msg[i] == ':' && msg[i + 1] == ' ';
}

/// The fuzz input as an in-memory file (memfd) that CsvStreamReader::open()
/// can open by path (/proc/self/fd/N): no disk, no temp file left behind.
class MemFile {
 public:
  MemFile(const std::uint8_t* data, std::size_t size) {
    fd_ = ::memfd_create("imucal-fuzz", MFD_CLOEXEC);
    if (fd_ < 0) fail(std::string("memfd_create: ") + std::strerror(errno));
    std::size_t done = 0;
    while (done < size) {
      const ssize_t w = ::write(fd_, data + done, size - done);
      if (w <= 0) fail(std::string("write to memfd: ") + std::strerror(errno));
      done += static_cast<std::size_t>(w);
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;
  ~MemFile() { ::close(fd_); }
  /// A path that opens the contents from the start (each open has its own offset).
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

/// What CsvStreamReader delivered for a whole input.
struct StreamRead {
  bool ok = false;
  imucal::Error error;
  imucal::Recording rec;
  imucal::CsvReadInfo info;
  bool accel = false, gyro = false, mag = false, temp = false;
};

/// Reads a whole input with CsvStreamReader in chunks of `chunk_rows` rows,
/// checking the chunk invariants on the way (sizes, at most chunk_rows rows,
/// strictly increasing finite timestamps, finite samples unless allowed).
inline StreamRead read_stream(const std::string& path, const imucal::CsvStreamOptions& opt,
                              std::size_t chunk_rows) {
  StreamRead out;
  auto r = imucal::CsvStreamReader::open(path, opt);
  if (!r) {
    out.error = r.error();
    return out;
  }
  imucal::CsvStreamReader& reader = *r;
  out.accel = reader.has_accel();
  out.gyro = reader.has_gyro();
  out.mag = reader.has_mag();
  out.temp = reader.has_temp();
  imucal::CsvChunk chunk;
  for (;;) {
    auto n = reader.read(chunk, chunk_rows);
    if (!n) {
      out.error = n.error();
      return out;
    }
    if (*n == 0) break;
    IMUCAL_FUZZ_CHECK(*n == chunk.size() && *n <= chunk_rows, "chunk row count");
    IMUCAL_FUZZ_CHECK(chunk.accel.size() == (out.accel ? 3 * *n : 0), "accel size of a chunk");
    IMUCAL_FUZZ_CHECK(chunk.gyro.size() == (out.gyro ? 3 * *n : 0), "gyro size of a chunk");
    IMUCAL_FUZZ_CHECK(chunk.mag.size() == (out.mag ? 3 * *n : 0), "mag size of a chunk");
    IMUCAL_FUZZ_CHECK(chunk.temp_C.size() == (out.temp ? *n : 0), "temp size of a chunk");
    for (std::size_t i = 0; i < *n; ++i) {
      const double t = chunk.t_s[i];
      IMUCAL_FUZZ_CHECK(std::isfinite(t), "timestamp not finite");
      IMUCAL_FUZZ_CHECK(
          out.rec.t_s.empty() || t > out.rec.t_s.back(),
          "timestamps not strictly increasing at row " + std::to_string(out.rec.t_s.size()));
      out.rec.t_s.push_back(t);
      if (out.accel)
        out.rec.accel.emplace_back(chunk.accel[3 * i], chunk.accel[3 * i + 1],
                                   chunk.accel[3 * i + 2]);
      if (out.gyro)
        out.rec.gyro.emplace_back(chunk.gyro[3 * i], chunk.gyro[3 * i + 1], chunk.gyro[3 * i + 2]);
      if (out.mag)
        out.rec.mag.emplace_back(chunk.mag[3 * i], chunk.mag[3 * i + 1], chunk.mag[3 * i + 2]);
      if (out.temp) out.rec.temp_C.push_back(chunk.temp_C[i]);
    }
    if (!opt.allow_non_finite) {
      for (double v : chunk.accel) IMUCAL_FUZZ_CHECK(std::isfinite(v), "non-finite accel accepted");
      for (double v : chunk.gyro) IMUCAL_FUZZ_CHECK(std::isfinite(v), "non-finite gyro accepted");
      for (double v : chunk.mag) IMUCAL_FUZZ_CHECK(std::isfinite(v), "non-finite mag accepted");
      for (double v : chunk.temp_C) IMUCAL_FUZZ_CHECK(std::isfinite(v), "non-finite temp accepted");
    }
    // Guard against unbounded growth: an input of N bytes has fewer than N rows.
    IMUCAL_FUZZ_CHECK(out.rec.t_s.size() <= reader.bytes_read() + 1, "more rows than bytes");
  }
  out.info = reader.info();
  IMUCAL_FUZZ_CHECK(out.info.data_rows == out.rec.t_s.size(),
                    "info().data_rows " + std::to_string(out.info.data_rows) + " but " +
                        std::to_string(out.rec.t_s.size()) + " rows delivered");
  out.ok = true;
  return out;
}

}  // namespace imucal_fuzz
