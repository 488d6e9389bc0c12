// The CSV recording reader (see csv_stream.hpp). One reader for everything:
// CsvStreamReader reads a file, standard input or text in memory line by line
// in bounded memory, and read_recording_csv() / parse_recording_csv()
// (recording_io.cpp) run it to the end, so the whole-file and the streaming
// readers accept the same files with the same values and the same messages.
#include "imucal/csv_stream.hpp"

#include <sys/stat.h>
#include <unistd.h>
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <utility>

#include "io/csv_fields.hpp"
#include "io/file_util.hpp"

namespace imucal {
namespace {

using detail::detect_delimiter;
using detail::format_double;
using detail::is_skippable;
using detail::NumberParse;
using detail::split_fields;
using detail::trim;

enum Slot : int { kT, kAx, kAy, kAz, kGx, kGy, kGz, kMx, kMy, kMz, kTemp, kSlotCount };
constexpr std::array<const char*, kSlotCount> kSlotNames = {"t",  "ax", "ay", "az", "gx",  "gy",
                                                            "gz", "mx", "my", "mz", "temp"};

int slot_of(std::string_view canonical) {
  for (int i = 0; i < kSlotCount; ++i)
    if (canonical == kSlotNames[static_cast<std::size_t>(i)]) return i;
  return -1;
}

std::string quoted(std::string_view s) { return detail::quote_for_message(s); }

Error parse_error_at(const std::string& source, std::size_t line, std::size_t column,
                     const std::string& reason) {
  return make_error(ErrorCode::parse, source + ":" + std::to_string(line) + ":" +
                                          std::to_string(column) + ": " + reason);
}

void append_list(std::string& out, const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) out += ", ";
    if (names[i].empty()) {
      out += "''";
      continue;
    }
    const std::string q = quoted(names[i]);
    out.append(q, 1, q.size() - 2);  // without the quotes
  }
}

bool looks_numeric(std::string_view field) {
  double v = 0.0;
  return detail::parse_double(field, v) != NumberParse::not_number;
}

double unit_factor(CsvTimeUnit u) {
  switch (u) {
    case CsvTimeUnit::s: return 1.0;
    case CsvTimeUnit::ms: return 1e-3;
    case CsvTimeUnit::us: return 1e-6;
    case CsvTimeUnit::ns: return 1e-9;
    case CsvTimeUnit::automatic: break;
  }
  return 1.0;
}

const char* unit_name(double scale) {
  if (scale == 1.0) return "seconds";
  if (scale == 1e-3) return "milliseconds";
  if (scale == 1e-6) return "microseconds";
  if (scale == 1e-9) return "nanoseconds";
  return nullptr;
}

constexpr std::size_t kBufferBytes = std::size_t(1) << 20;
constexpr std::size_t kRateSteps = 64;  // time steps check_rate() looks at
constexpr double kMinImuRateHz = 1.0, kMaxImuRateHz = 1e5;
constexpr double kEpochNanoseconds = 1e17;  // 1973 in ns since 1970; 3e9 years in s

}  // namespace

void CsvStreamReader::FileCloser::operator()(std::FILE* f) const noexcept {
  if (f != nullptr && f != stdin) std::fclose(f);
}

CsvStreamReader::CsvStreamReader(CsvStreamReader&&) noexcept = default;
CsvStreamReader& CsvStreamReader::operator=(CsvStreamReader&&) noexcept = default;
CsvStreamReader::~CsvStreamReader() = default;

// One line without its line end (LF, CRLF or CR). Returns 1 with a line, 0 at
// the end of the input, -1 for a line longer than max_line_bytes or a read
// error (line_error_), 2 when return_before_wait_ is set and no whole line is
// buffered (reading on would wait for a pipe).
int CsvStreamReader::next_line(std::string_view& line) {
  carry_.clear();
  bool carried = false;
  const std::size_t cap = opt_.csv.max_line_bytes;
  const auto too_long = [&] {
    line_error_ = parse_error_at(
        path_, line_no_ + 1, 1,
        "line " + std::to_string(line_no_ + 1) + " is longer than " + std::to_string(cap) +
            " bytes, the longest line accepted (binary data, or a file without line ends?)");
    return -1;
  };
  for (;;) {
    if (skip_lf_ && buf_pos_ < buf_end_) {
      skip_lf_ = false;
      if (data_[buf_pos_] == '\n') {
        ++buf_pos_;
        ++bytes_read_;
      }
    }
    if (buf_pos_ < buf_end_) {
      const char* begin = data_ + buf_pos_;
      const std::size_t avail = buf_end_ - buf_pos_;
      const void* nl = std::memchr(begin, '\n', avail);
      const std::size_t to_nl =
          nl != nullptr ? static_cast<std::size_t>(static_cast<const char*>(nl) - begin) : avail;
      const void* cr = std::memchr(begin, '\r', to_nl);
      if (nl != nullptr || cr != nullptr) {
        std::size_t len = to_nl, used = to_nl + 1;
        if (cr != nullptr) {
          len = static_cast<std::size_t>(static_cast<const char*>(cr) - begin);
          used = len + 1;
          if (used < avail) {
            if (begin[used] == '\n') ++used;
          } else {
            skip_lf_ = true;  // CR at the end of the block: a LF may start the next
          }
        }
        if (carry_.size() + len > cap) return too_long();
        buf_pos_ += used;
        bytes_read_ += used;
        if (carried) {
          carry_.append(begin, len);
          line = carry_;
        } else {
          line = std::string_view(begin, len);
        }
        last_terminated_ = true;
        break;
      }
      if (carry_.size() + avail > cap) return too_long();
      carry_.append(begin, avail);
      bytes_read_ += avail;
      carried = true;
      buf_pos_ = buf_end_;
    }
    if (eof_) {
      if (!carried) return 0;
      line = carry_;
      last_terminated_ = false;
      break;
    }
    // read(2), not fread(): a pipe gives what has arrived (a live stream is
    // calibrated as it comes, not a megabyte later); 0 is the end. With rows
    // already in the chunk, a pipe's reader hands them over first (2).
    if (return_before_wait_ && !carried) return 2;
    ssize_t got = 0;
    do {
      got = ::read(fileno(file_.get()), buf_.data(), buf_.size());
    } while (got < 0 && errno == EINTR);
    buf_pos_ = 0;
    if (got < 0) {
      buf_end_ = 0;
      eof_ = true;
      line_error_ =
          make_error(ErrorCode::io, "cannot read '" + path_ + "': " + std::strerror(errno));
      return -1;
    }
    buf_end_ = static_cast<std::size_t>(got);
    if (got == 0) eof_ = true;
  }
  ++line_no_;
  if (line_no_ == 1) line.remove_prefix(detail::utf8_bom_size(line));
  last_len_ = line.size();
  return 1;
}

Error CsvStreamReader::eof_error(const std::string& what) const {
  // The position just after the last character, as an editor shows it.
  if (line_no_ == 0) return parse_error_at(path_, 1, 1, what);
  if (last_terminated_) return parse_error_at(path_, line_no_ + 1, 1, what);
  return parse_error_at(path_, line_no_, last_len_ + 1, what);
}

Result<CsvStreamReader> CsvStreamReader::open(const std::string& path,
                                              const CsvStreamOptions& opt) {
  CsvStreamReader r;
  r.path_ = path == "-" ? std::string("<stdin>") : path;
  r.opt_ = opt;
  if (path == "-") {
    r.file_.reset(stdin);
  } else {
    r.file_.reset(std::fopen(path.c_str(), "rb"));
    if (!r.file_)
      return make_error(ErrorCode::io, "cannot open '" + path + "': " + std::strerror(errno));
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) {
      if (S_ISDIR(st.st_mode))
        return make_error(ErrorCode::io, "cannot read '" + path + "': it is a directory");
      if (S_ISREG(st.st_mode)) r.total_bytes_ = static_cast<std::uint64_t>(st.st_size);
    }
  }
  r.buf_.resize(kBufferBytes);
  r.data_ = r.buf_.data();
  return start(std::move(r));
}

Result<CsvStreamReader> CsvStreamReader::open_text(std::string_view text,
                                                   const std::string& source_name,
                                                   const CsvStreamOptions& opt) {
  CsvStreamReader r;
  r.path_ = source_name;
  r.opt_ = opt;
  r.data_ = text.data();
  r.buf_end_ = text.size();
  r.eof_ = true;
  r.total_bytes_ = text.size();
  return start(std::move(r));
}

Result<CsvStreamReader> CsvStreamReader::start(CsvStreamReader r) {
  const CsvReadOptions& o = r.opt_.csv;
  const std::string& source = r.path_;
  if (o.sample_rate_hz && !(std::isfinite(*o.sample_rate_hz) && *o.sample_rate_hz > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      source + ": the sample rate (--rate) must be finite and positive, got " +
                          format_double(*o.sample_rate_hz));
  if (!(std::isfinite(o.time_scale) && o.time_scale > 0.0))
    return make_error(ErrorCode::invalid_argument,
                      source + ": the time scale (time_scale) must be finite and positive, got " +
                          format_double(o.time_scale));
  if (o.max_line_bytes == 0)
    return make_error(ErrorCode::invalid_argument,
                      source + ": the longest line accepted (max_line_bytes) must be positive");
  if (o.delimiter != 0 && ((o.delimiter >= '0' && o.delimiter <= '9') || o.delimiter == '.' ||
                           o.delimiter == '-' || o.delimiter == '+' || o.delimiter == '#' ||
                           o.delimiter == '"' || o.delimiter == '\n' || o.delimiter == '\r'))
    return make_error(
        ErrorCode::invalid_argument,
        source + ": the delimiter '" + std::string(1, o.delimiter) + "' cannot separate numbers");

  std::string_view line;
  for (std::size_t i = 0; i < o.skip_lines; ++i) {
    const int got = r.next_line(line);
    if (got < 0) return r.line_error_;
    if (got == 0) break;
  }
  bool have_first = false;
  for (;;) {
    const int got = r.next_line(line);
    if (got < 0) return r.line_error_;
    if (got == 0) break;
    if (!is_skippable(line)) {
      have_first = true;
      break;
    }
  }
  if (!have_first)
    return r.eof_error(r.line_no_ == 0 ||
                               (r.line_no_ == 1 && r.last_len_ == 0 && !r.last_terminated_)
                           ? "empty file"
                           : "no header and no data rows (only blank, comment or skipped lines)");
  const std::string first(line);  // the line buffer is reused by the next read
  const char delim = o.delimiter == 0 ? detect_delimiter(first) : o.delimiter;
  r.info_.delimiter = delim;
  std::vector<std::string_view> fields;
  split_fields(first, delim, fields);
  // A header has a non-numeric field; with explicit column names only the
  // fields of used (not "-") columns count, so text in skipped columns of a
  // headerless file does not make its first row a header.
  const bool explicit_columns = !o.columns.empty();
  bool header = false;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (explicit_columns && i < o.columns.size() && trim(o.columns[i]) == "-") continue;
    if (!fields[i].empty() && !looks_numeric(fields[i])) header = true;
  }
  // A boot banner before the table ("MPU6050 connection successful",
  // "Initializing I2C devices..."): a first line that names no sensor column
  // (with a header), or that is not a data row of the --columns (without).
  // The next 32 lines are searched for the header (a line naming a sensor
  // column) or, with --columns, the first data row (all used fields numbers,
  // as many fields as --columns); found, that is unambiguous and the lines
  // before it are skipped with a warning naming --skip-lines. Not found, the
  // error names the first line and, when a line further down looks like the
  // start of a table (two or more delimited fields), the --skip-lines that
  // reaches it.
  const auto known = [](const std::vector<std::string_view>& fs) {
    for (auto f : fs) {
      const int s = slot_of(canonical_csv_column(f));
      if (s >= kAx && s <= kMz) return true;
    }
    return false;
  };
  const auto data_row = [&](const std::vector<std::string_view>& fs) {
    if (fs.size() != o.columns.size()) return false;
    for (std::size_t i = 0; i < fs.size(); ++i)
      if (trim(o.columns[i]) != "-" && !looks_numeric(fs[i])) return false;
    return true;
  };
  const bool banner = header &&
                      (explicit_columns ? fields.size() != o.columns.size() : !known(fields));
  if (banner) {
    const std::size_t first_no = r.line_no_;
    std::size_t table_line = 0;  // a line that looks like the start of a table
    std::size_t text_lines = 1, last_text = first_no;  // lines before the found one
    for (int k = 0; k < 32; ++k) {
      const int got = r.next_line(line);
      if (got < 0) return r.line_error_;
      if (got == 0) break;
      if (is_skippable(line)) continue;
      std::vector<std::string_view> f2;
      const char d2 = o.delimiter == 0 ? detect_delimiter(line) : o.delimiter;
      split_fields(line, d2, f2);
      if (table_line == 0 && d2 != ' ' && f2.size() >= 2) table_line = r.line_no_;
      const bool found = explicit_columns ? data_row(f2) : known(f2);
      if (!found) {
        ++text_lines;
        last_text = r.line_no_;
        continue;
      }
      r.info_.delimiter = d2;
      const std::size_t n = r.line_no_ - 1;
      // With --columns, one line before the first data row is a header they
      // override (a bad one): no warning for it.
      if (!explicit_columns || text_lines > 1)
        r.info_.warnings.push_back(
            r.path_ + ":" + std::to_string(r.line_no_) + ": the " +
            (explicit_columns ? "first data row" : "header") + " is on line " +
            std::to_string(r.line_no_) + "; the " + std::to_string(n - first_no + 1) +
            " lines before it (from line " + std::to_string(first_no) + ", " +
            detail::quote_for_message(first) + ": a boot banner?) were skipped (--skip-lines " +
            std::to_string(n) + " says so)");
      const std::string found_line(line);
      if (Status st = r.layout(found_line, r.line_no_, !explicit_columns); !st) return st.error();
      if (explicit_columns) {
        r.info_.has_header = true;  // the line before the data, overridden by --columns
        r.info_.header_line = last_text;
        if (Status st = r.parse_row(found_line, r.pending_); !st) return st.error();
      }
      return r;
    }
    const std::string hint = table_line > first_no
                                 ? " (line " + std::to_string(first_no) + ", " +
                                       detail::quote_for_message(first) +
                                       ", looks like a boot banner; if the table starts on line " +
                                       std::to_string(table_line) + ", give --skip-lines " +
                                       std::to_string(table_line - 1) + ")"
                                 : std::string();
    if (explicit_columns)
      return parse_error_at(r.path_, first_no, 1,
                            "line " + std::to_string(first_no) + " has " +
                                std::to_string(fields.size()) + " fields, --columns names " +
                                std::to_string(o.columns.size()) +
                                ", and no data row follows in the next 32 lines" + hint);
    // No header further down: the first line is reported (no sensor columns).
    Status st = r.layout(first, first_no, header);
    if (!st && !hint.empty()) return make_error(st.error().code, st.error().message + hint);
    if (!st) return st.error();
    return r;
  }
  if (Status st = r.layout(first, r.line_no_, header); !st) return st.error();
  if (!header)
    if (Status st = r.parse_row(first, r.pending_); !st) return st.error();
  return r;
}

Status CsvStreamReader::layout(std::string_view first, std::size_t names_line, bool header) {
  const CsvReadOptions& o = opt_.csv;
  const std::string& source = path_;
  CsvReadInfo& inf = info_;
  inf.has_header = header;
  inf.header_line = header ? names_line : 0;
  std::vector<std::string_view> fields;
  split_fields(first, inf.delimiter, fields);
  const bool explicit_columns = !o.columns.empty();

  std::vector<double> unit_scales;
  if (explicit_columns) {
    for (std::size_t i = 0; i < o.columns.size(); ++i) {
      const std::string& name = o.columns[i];
      if (trim(name) == "-") {
        inf.columns.push_back({name, ""});
        unit_scales.push_back(1.0);
        continue;
      }
      double sc = 1.0;
      std::string c = canonical_csv_column(name, &sc);
      if (c.empty())
        return make_error(ErrorCode::invalid_argument,
                          source + ": --columns: name " + std::to_string(i + 1) + " " +
                              quoted(name) +
                              " is not a known column name (t, ax, ay, az, gx, gy, gz, mx, my, "
                              "mz, temp or an alias; \"-\" skips a column)");
      inf.columns.push_back({name, std::move(c)});
      unit_scales.push_back(sc);
    }
  } else if (header) {
    for (auto f : fields) {
      double sc = 1.0;
      std::string c = canonical_csv_column(f, &sc);
      inf.columns.push_back({std::string(f), std::move(c)});
      unit_scales.push_back(sc);
    }
  } else {
    return parse_error_at(source, names_line, 1,
                          "no header row (the first line is all numbers) and no column names "
                          "given (--columns, e.g. t,ax,ay,az)");
  }

  ncols_ = inf.columns.size();
  // rostopic echo -p writes both %time (when the message was received) and
  // field.header.stamp (the sensor's stamp): the stamp is the time column.
  {
    std::size_t times = 0;
    for (const CsvColumn& c : inf.columns) times += c.canonical == "t" ? 1 : 0;
    if (times == 2)
      for (CsvColumn& c : inf.columns)
        if (c.canonical == "t" && trim(detail::unquote(trim(c.name))) == "%time")
          c.canonical.clear();
  }
  std::array<int, kSlotCount> field_of{};  // field index of each slot, -1 when absent
  field_of.fill(-1);
  std::vector<std::string> found_names;
  for (std::size_t i = 0; i < ncols_; ++i) {
    found_names.push_back(inf.columns[i].name);
    const int s = slot_of(inf.columns[i].canonical);
    if (s < 0) continue;
    if (field_of[static_cast<std::size_t>(s)] >= 0) {
      const auto firsti = static_cast<std::size_t>(field_of[static_cast<std::size_t>(s)]);
      const std::string what = "column " + std::to_string(i + 1) + " " +
                               quoted(inf.columns[i].name) + " and column " +
                               std::to_string(firsti + 1) + " " + quoted(inf.columns[firsti].name) +
                               " both map to '" + inf.columns[i].canonical + "'";
      if (explicit_columns)
        return make_error(ErrorCode::invalid_argument, source + ": --columns: " + what);
      return parse_error_at(source, names_line, i + 1, what);
    }
    field_of[static_cast<std::size_t>(s)] = static_cast<int>(i);
  }
  auto columns_found = [&] {
    std::string s = "; columns found: ";
    if (found_names.size() > 32) {
      found_names.resize(32);
      found_names.emplace_back("...");
    }
    append_list(s, found_names);
    return s;
  };

  // --- channel groups: each complete or absent, at least one present
  bool any_group = false;
  for (auto [firsts, label] : {std::pair<int, const char*>{kAx, "accelerometer"},
                               std::pair<int, const char*>{kGx, "gyroscope"},
                               std::pair<int, const char*>{kMx, "magnetometer"}}) {
    std::vector<std::string> have, lack;
    for (int s = firsts; s < firsts + 3; ++s)
      (field_of[static_cast<std::size_t>(s)] >= 0 ? have : lack)
          .emplace_back(kSlotNames[static_cast<std::size_t>(s)]);
    if (!have.empty() && !lack.empty()) {
      std::string what = std::string("incomplete ") + label + " columns: found ";
      append_list(what, have);
      what += " but not ";
      append_list(what, lack);
      what += " (a channel group must be complete or absent)";
      return parse_error_at(source, names_line, 1, what + columns_found());
    }
    any_group = any_group || !have.empty();
  }
  if (!any_group)
    return parse_error_at(source, names_line, 1,
                          "no sensor columns: none of accelerometer (ax, ay, az), gyroscope (gx, "
                          "gy, gz) or magnetometer (mx, my, mz)" +
                              columns_found());
  const int t_field = field_of[kT];
  if (t_field < 0 && !o.sample_rate_hz && !o.allow_no_time)
    return parse_error_at(source, names_line, 1,
                          "no time column (t, time, timestamp, t_s, ...) and no sample rate "
                          "given (--rate HZ)" +
                              columns_found());
  inf.time_from_sample_rate = t_field < 0 && o.sample_rate_hz.has_value();
  inf.time_from_index = t_field < 0 && !o.sample_rate_hz;
  inf.time_scale = 1.0;
  inf.time_unit_source.clear();
  if (t_field >= 0) {
    t_field_ = static_cast<std::size_t>(t_field);
    if (o.time_unit != CsvTimeUnit::automatic) {
      inf.time_scale = unit_factor(o.time_unit);
      inf.time_unit_source = "the options";
    } else if (o.time_scale != 1.0) {
      inf.time_scale = o.time_scale;
      inf.time_unit_source = "the options";
    } else {
      inf.time_scale = unit_scales[t_field_];
      // A bare name ("t", "time"): the first timestamp decides (ns epoch stamps).
      time_scale_open_ = inf.time_scale == 1.0;
      if (!time_scale_open_) inf.time_unit_source = "the column name";
    }
  }
  // The units the names state, per group, when its three axes agree.
  for (auto [first, unit] : {std::pair<int, std::string*>{kAx, &inf.accel_unit},
                             std::pair<int, std::string*>{kGx, &inf.gyro_unit},
                             std::pair<int, std::string*>{kMx, &inf.mag_unit}}) {
    unit->clear();
    if (field_of[static_cast<std::size_t>(first)] < 0) continue;
    std::string u;
    for (int k = 0; k < 3; ++k) {
      const std::string uk = csv_column_unit(
          inf.columns[static_cast<std::size_t>(field_of[static_cast<std::size_t>(first + k)])]
              .name);
      if (k == 0) u = uk;
      if (uk != u) u.clear();
    }
    *unit = u;
  }

  if (!o.label_column.empty()) {
    auto lower = [](std::string_view v) {
      std::string r(detail::unquote(trim(v)));
      for (char& ch : r) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      return r;
    };
    const std::string want = lower(o.label_column);
    for (std::size_t i = 0; i < ncols_ && label_field_ < 0; ++i)
      if (lower(inf.columns[i].name) == want) label_field_ = static_cast<std::ptrdiff_t>(i);
    if (label_field_ < 0)
      return parse_error_at(
          source, names_line, 1,
          "no column " + quoted(o.label_column) + " for the labels" + columns_found());
  }
  slot_of_field_.assign(ncols_, -1);
  for (std::size_t i = 0; i < ncols_; ++i) slot_of_field_[i] = slot_of(inf.columns[i].canonical);
  accel_ = field_of[kAx] >= 0;
  gyro_ = field_of[kGx] >= 0;
  mag_ = field_of[kMx] >= 0;
  temp_ = field_of[kTemp] >= 0;
  has_time_ = t_field >= 0;
  inf.has_accel = accel_;
  return {};
}

// Warns once when the first time steps give a rate no IMU has (a time column
// in ms or us read as seconds, or the reverse).
void CsvStreamReader::check_rate() {
  rate_checked_ = true;
  if (!has_time_ || first_steps_.empty()) return;
  std::vector<double> d = first_steps_;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  const double rate = 1.0 / d[d.size() / 2];
  if (rate >= kMinImuRateHz && rate <= kMaxImuRateHz) return;
  const char* unit = unit_name(info_.time_scale);
  std::string read_as = unit != nullptr ? std::string(unit)
                                        : "a factor of " + format_double(info_.time_scale);
  std::string w = path_ + ": the time column " + quoted(info_.columns[t_field_].name) +
                  ", read as " + read_as + ", gives a sample rate of " + format_double(rate) +
                  " Hz over its first " + std::to_string(first_steps_.size() + 1) +
                  " rows, implausible for an IMU (1 Hz to 100 kHz): if it counts another unit, "
                  "say which (--time-scale s|ms|us|ns)";
  info_.warnings.push_back(std::move(w));
  first_steps_.clear();
  first_steps_.shrink_to_fit();
}

namespace {

// The common row in one pass: `ncols` fields split at `delim` (',', ';' or
// tab), each used field (slot >= 0) a finite number read by std::from_chars
// where it starts (the number's characters are scanned once), written to
// v[slot]; the fields as split_fields() gives them in `fields`. Returns false
// for anything else (a field count, a quote, a '+', text, NaN, Inf, a range
// error): the caller then splits and checks the row the careful way, for
// its message or its non-finite values, so both ways accept the same rows
// with the same values.
bool split_and_parse_fast(std::string_view line, char delim, std::size_t ncols,
                          const std::vector<int>& slot_of_field,
                          std::vector<std::string_view>& fields, double* v) {
  fields.clear();
  const char* p = line.data();
  const char* const end = p + line.size();
  const auto blank = [delim](char ch) { return ch != delim && detail::is_blank(ch); };
  for (std::size_t fi = 0;; ++fi) {
    if (fi == ncols) return false;  // more fields than columns
    while (p != end && blank(*p)) ++p;
    const int slot = slot_of_field[fi];
    if (slot >= 0) {
      if (p == end || *p == '"' || *p == '\'' || *p == '+') return false;
      double x = 0.0;
      const auto r = std::from_chars(p, end, x);
      if (r.ec != std::errc() || !std::isfinite(x)) return false;
      const char* q = r.ptr;
      while (q != end && blank(*q)) ++q;
      if (q != end && *q != delim) return false;
      fields.emplace_back(p, static_cast<std::size_t>(r.ptr - p));
      v[slot] = x;
      p = q;
    } else {
      const char* b = p;
      while (p != end && *p != delim) ++p;
      const char* e = p;
      while (e != b && blank(e[-1])) --e;
      if (e != b && (*b == '"' || *b == '\'')) return false;  // quotes: the careful way
      fields.emplace_back(b, static_cast<std::size_t>(e - b));
    }
    if (p == end) return fi + 1 == ncols;
    ++p;  // the delimiter
  }
}

}  // namespace

Status CsvStreamReader::parse_row(std::string_view line, CsvChunk& c) {
  std::array<double, kSlotCount> v{};
  const char delim = info_.delimiter;
  if (!((delim == ',' || delim == ';' || delim == '\t') &&
        split_and_parse_fast(line, delim, ncols_, slot_of_field_, fields_, v.data())))
    if (Status st = parse_fields(line, v.data()); !st) return st;
  return add_row(c, v.data());
}

// The careful way of parse_row(): split, count, then each used field parsed
// with its message on failure.
Status CsvStreamReader::parse_fields(std::string_view line, double* v) {
  split_fields(line, info_.delimiter, fields_);
  if (fields_.size() != ncols_) {
    const std::size_t col = (fields_.size() < ncols_ ? fields_.size() : ncols_) + 1;
    return parse_error_at(path_, line_no_, col,
                          "ragged row: expected " + std::to_string(ncols_) + " fields, found " +
                              std::to_string(fields_.size()));
  }
  for (std::size_t fi = 0; fi < ncols_; ++fi) {
    const int slot = slot_of_field_[fi];
    if (slot < 0) continue;
    const std::string_view f = fields_[fi];
    double x = 0.0;
    // The common case, a field that is a whole finite number, straight from
    // std::from_chars; anything else (a '+', NaN, Inf, text, out of range)
    // goes through parse_double() and the checks below, for their messages.
    if (!f.empty() && f.front() != '+') {
      const auto r = std::from_chars(f.data(), f.data() + f.size(), x);
      if (r.ec == std::errc() && r.ptr == f.data() + f.size() && std::isfinite(x)) {
        v[static_cast<std::size_t>(slot)] = x;
        continue;
      }
    }
    const NumberParse pr = detail::parse_double(f, x);
    std::string reason;
    if (pr == NumberParse::not_number)
      reason = f.empty() ? std::string("empty field") : "non-numeric value " + quoted(f);
    else if (pr == NumberParse::overflow)
      reason = "value " + quoted(f) + " overflows a double (would be Inf)";
    else if (pr == NumberParse::underflow)
      reason = "value " + quoted(f) + " is too small for a double (underflow)";
    else if (!std::isfinite(x) && (slot == kT || !opt_.allow_non_finite))
      reason = "value " + quoted(f) + " is " + (std::isnan(x) ? "NaN" : x > 0 ? "+Inf" : "-Inf");
    if (!reason.empty())
      return parse_error_at(
          path_, line_no_, fi + 1,
          reason + " in column " + std::to_string(fi + 1) + " " + quoted(info_.columns[fi].name));
    v[static_cast<std::size_t>(slot)] = x;
  }
  return {};
}

// The checks of a row across rows (increasing time, the rate, labels) and
// the row added to the chunk.
Status CsvStreamReader::add_row(CsvChunk& c, const double* v) {
  double t = 0.0;
  if (has_time_) {
    const double raw = v[kT];
    if (time_scale_open_) {
      time_scale_open_ = false;
      if (std::abs(raw) >= kEpochNanoseconds) {
        info_.time_scale = 1e-9;
        info_.time_unit_source = "the first timestamp";
      }
    }
    t = raw * info_.time_scale;
    if (rows_ > 0 && !(t > prev_t_)) {
      return parse_error_at(
          path_, line_no_, t_field_ + 1,
          "timestamp " + format_double(raw) + " is not greater than the previous one, " +
              format_double(prev_t_raw_) + " (line " + std::to_string(prev_t_line_) +
              "), in column " + std::to_string(t_field_ + 1) + " " +
              quoted(info_.columns[t_field_].name) + " (timestamps must strictly increase)");
    }
    if (rows_ > 0 && !rate_checked_) {
      first_steps_.push_back(t - prev_t_);
      if (first_steps_.size() == kRateSteps) check_rate();
    }
    prev_t_raw_ = raw;
    prev_t_line_ = line_no_;
  } else if (opt_.csv.sample_rate_hz) {
    t = static_cast<double>(rows_) / *opt_.csv.sample_rate_hz;
  } else {
    t = static_cast<double>(rows_);
  }
  prev_t_ = t;
  if (label_field_ >= 0) {
    const std::string_view lab = fields_[static_cast<std::size_t>(label_field_)];
    auto& runs = info_.label_runs;
    if (!runs.empty() && runs.back().label == lab)
      ++runs.back().end;
    else
      runs.push_back({std::string(lab), static_cast<std::size_t>(rows_),
                      static_cast<std::size_t>(rows_) + 1, line_no_});
  }
  if (rows_ == 0) info_.first_data_line = line_no_;
  ++rows_;
  c.t_s.push_back(t);
  if (accel_) c.accel.insert(c.accel.end(), {v[kAx], v[kAy], v[kAz]});
  if (gyro_) c.gyro.insert(c.gyro.end(), {v[kGx], v[kGy], v[kGz]});
  if (mag_) c.mag.insert(c.mag.end(), {v[kMx], v[kMy], v[kMz]});
  if (temp_) c.temp_C.push_back(v[kTemp]);
  if (opt_.keep_text)
    for (const std::string_view f : fields_) {
      c.text.append(f.data(), f.size());
      c.field_end.push_back(c.text.size());
    }
  return {};
}

Result<std::size_t> CsvStreamReader::read(CsvChunk& c, std::size_t max_rows) {
  c.t_s.clear();
  c.accel.clear();
  c.gyro.clear();
  c.mag.clear();
  c.temp_C.clear();
  c.text.clear();
  c.field_end.clear();
  if (max_rows == 0) return std::size_t(0);
  if (pending_.size() > 0) {
    c = pending_;
    pending_ = CsvChunk{};
  }
  c.fields_per_row = ncols_;
  std::string_view line;
  bool at_end = false;
  while (c.size() < max_rows) {
    return_before_wait_ = c.size() > 0 && total_bytes_ == 0 && data_ == buf_.data();
    const int got = next_line(line);
    return_before_wait_ = false;
    if (got == 2) break;  // a pipe with no complete line buffered: give what we have
    if (got < 0) return line_error_;
    if (got == 0) {
      at_end = true;
      break;
    }
    if (is_skippable(line)) continue;
    if (Status st = parse_row(line, c); !st) {
      // A last line without line end that is short of fields or does not
      // parse was cut off mid-write (a logger killed): dropped with a warning.
      if (last_terminated_ || fields_.size() > ncols_) return st.error();
      info_.warnings.push_back(st.error().message +
                               "; it is the last line and has no line end (a logger stopped "
                               "mid-write?): dropped");
    }
  }
  if (at_end && !rate_checked_) check_rate();
  if (c.size() == 0 && rows_ == 0)
    return eof_error("no data rows after the header (line " + std::to_string(info_.header_line) +
                     ")");
  info_.data_rows = rows_;
  return c.size();
}

void append_csv_rows(const CsvChunk& c, const std::vector<CsvOutputColumn>& columns,
                     std::string& out) {
  using Src = CsvOutputColumn::Source;
  const std::size_t n = c.size();
  if (n == 0 || columns.empty()) return;
  // One resize for the chunk: at most 24 characters for a shortest double,
  // a text field at most doubled plus its quotes, one delimiter per column.
  std::size_t numbers = 0, texts = 0;
  for (const CsvOutputColumn& col : columns) (col.source == Src::text ? texts : numbers) += 1;
  const std::size_t bound =
      n * (numbers * 25 + texts * 3 + 1) + (texts > 0 ? 2 * c.text.size() : 0);
  const std::size_t start = out.size();
  out.resize(start + bound);
  char* p = out.data() + start;
  char* const end = out.data() + out.size();
  const auto put_text = [&p](std::string_view f) {
    bool plain = true;
    for (const char ch : f)
      if (ch == ',' || ch == '"' || ch == '\n' || ch == '\r') {
        plain = false;
        break;
      }
    if (plain) {
      std::memcpy(p, f.data(), f.size());
      p += f.size();
      return;
    }
    *p++ = '"';
    for (const char ch : f) {
      if (ch == '"') *p++ = '"';
      *p++ = ch;
    }
    *p++ = '"';
  };
  for (std::size_t i = 0; i < n; ++i) {
    bool first = true;
    for (const CsvOutputColumn& col : columns) {
      if (!first) *p++ = ',';
      first = false;
      double x = 0.0;
      switch (col.source) {
        case Src::time_s: x = c.t_s[i]; break;
        case Src::accel: x = c.accel[3 * i + col.index]; break;
        case Src::gyro: x = c.gyro[3 * i + col.index]; break;
        case Src::mag: x = c.mag[3 * i + col.index]; break;
        case Src::temp: x = c.temp_C[i]; break;
        case Src::text: put_text(c.field(i, col.index)); continue;
      }
      p = std::to_chars(p, end, x).ptr;
    }
    *p++ = '\n';
  }
  out.resize(static_cast<std::size_t>(p - out.data()));
}

}  // namespace imucal
