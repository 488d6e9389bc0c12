// Chunked CSV reading (see csv_stream.hpp). The header is analysed by
// parse_recording_csv() itself, fed the skipped lines, the header and a
// synthetic row of zeros, so both readers accept the same headers with the
// same messages; data rows are parsed here with the same rules.
#include "imucal/csv_stream.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sys/stat.h>

#include "imucal/detail/csv_fields.hpp"
#include "imucal/detail/file_util.hpp"

namespace imucal {
namespace {

using detail::detect_delimiter;
using detail::is_blank;
using detail::is_skippable;
using detail::NumberParse;
using detail::split_fields;
using detail::trim;
using detail::unquote;

enum Slot : int { kT, kAx, kAy, kAz, kGx, kGy, kGz, kMx, kMy, kMz, kTemp, kSlotCount };
constexpr std::array<const char*, kSlotCount> kSlotNames = {"t",  "ax", "ay", "az", "gx", "gy",
                                                            "gz", "mx", "my", "mz", "temp"};

int slot_of(std::string_view canonical) {
  for (int i = 0; i < kSlotCount; ++i)
    if (canonical == kSlotNames[static_cast<std::size_t>(i)]) return i;
  return -1;
}

std::string quoted(std::string_view s) { return "\"" + std::string(s) + "\""; }

Error parse_error_at(const std::string& source, std::size_t line, std::size_t column,
                     const std::string& reason) {
  return make_error(ErrorCode::parse, source + ":" + std::to_string(line) + ":" +
                                          std::to_string(column) + ": " + reason);
}

constexpr std::size_t kBufferBytes = std::size_t(1) << 20;

}  // namespace

void CsvStreamReader::FileCloser::operator()(std::FILE* f) const noexcept {
  if (f != nullptr && f != stdin) std::fclose(f);
}

CsvStreamReader::CsvStreamReader(CsvStreamReader&&) noexcept = default;
CsvStreamReader& CsvStreamReader::operator=(CsvStreamReader&&) noexcept = default;
CsvStreamReader::~CsvStreamReader() = default;

bool CsvStreamReader::next_line(std::string_view& line) {
  carry_.clear();
  bool carried = false;
  for (;;) {
    if (buf_pos_ < buf_end_) {
      const char* begin = buf_.data() + buf_pos_;
      const void* nl = std::memchr(begin, '\n', buf_end_ - buf_pos_);
      if (nl != nullptr) {
        const std::size_t len = static_cast<std::size_t>(static_cast<const char*>(nl) - begin);
        buf_pos_ += len + 1;
        bytes_read_ += len + 1;
        if (carried) {
          carry_.append(begin, len);
          line = carry_;
        } else {
          line = std::string_view(begin, len);
        }
        break;
      }
      carry_.append(begin, buf_end_ - buf_pos_);
      bytes_read_ += buf_end_ - buf_pos_;
      carried = true;
      buf_pos_ = buf_end_;
    }
    if (eof_) {
      if (!carried) return false;
      line = carry_;
      break;
    }
    buf_end_ = std::fread(buf_.data(), 1, buf_.size(), file_.get());
    buf_pos_ = 0;
    if (buf_end_ < buf_.size()) eof_ = true;
  }
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  ++line_no_;
  return true;
}

Result<CsvStreamReader> CsvStreamReader::open(const std::string& path, const CsvStreamOptions& opt) {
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
    if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode))
      r.total_bytes_ = static_cast<std::uint64_t>(st.st_size);
  }
  r.buf_.resize(kBufferBytes);

  // Skipped lines, then the first meaningful line (header or first data row).
  std::string prefix;
  std::string_view line;
  for (std::size_t i = 0; i < opt.csv.skip_lines; ++i) {
    if (!r.next_line(line)) break;
    prefix.append(line).push_back('\n');
  }
  bool have_first = false;
  std::string first;
  while (r.next_line(line)) {
    std::string_view probe = line;
    if (r.line_no_ == 1) probe.remove_prefix(detail::utf8_bom_size(probe));
    if (!is_skippable(probe)) {
      first.assign(line);
      have_first = true;
      break;
    }
    prefix.append(line).push_back('\n');
  }
  if (std::ferror(r.file_.get()))
    return make_error(ErrorCode::io, "cannot read '" + r.path_ + "': " + std::strerror(errno));
  if (!have_first) {  // let the batch reader name the problem
    auto p = parse_recording_csv(prefix, r.path_, opt.csv);
    return p.ok() ? make_error(ErrorCode::parse, r.path_ + ": no data rows") : p.error();
  }
  std::string_view first_view = first;
  if (r.line_no_ == 1) first_view.remove_prefix(detail::utf8_bom_size(first_view));
  const char delim = opt.csv.delimiter == 0 ? detect_delimiter(first_view) : opt.csv.delimiter;
  std::vector<std::string_view> fields;
  split_fields(first_view, delim, fields);
  bool header = false;
  const bool explicit_columns = !opt.csv.columns.empty();
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (explicit_columns && i < opt.csv.columns.size() && trim(opt.csv.columns[i]) == "-") continue;
    double v = 0.0;
    if (!fields[i].empty() && detail::parse_double(fields[i], v) == NumberParse::not_number)
      header = true;
  }
  // The header (if any) followed by a synthetic row of zeros.
  const std::size_t nfields =
      header || !explicit_columns ? fields.size() : opt.csv.columns.size();
  std::string zeros;
  for (std::size_t i = 0; i < nfields; ++i) {
    if (i) zeros.push_back(delim == ' ' ? ' ' : delim);
    zeros.push_back('0');
  }
  const std::size_t first_line_no = r.line_no_;
  if (header) prefix.append(first).push_back('\n');
  prefix.append(zeros).push_back('\n');
  auto probe = parse_recording_csv(prefix, r.path_, opt.csv, &r.info_);
  if (!probe) return probe.error();
  r.info_.data_rows = 0;
  r.info_.first_data_line = 0;
  r.ncols_ = r.info_.columns.size();
  r.slot_of_field_.assign(r.ncols_, -1);
  for (std::size_t i = 0; i < r.ncols_; ++i) r.slot_of_field_[i] = slot_of(r.info_.columns[i].canonical);
  for (int s : r.slot_of_field_) {
    r.gyro_ = r.gyro_ || s == kGx;
    r.mag_ = r.mag_ || s == kMx;
    r.temp_ = r.temp_ || s == kTemp;
    r.has_time_ = r.has_time_ || s == kT;
  }
  if (!header) {  // the first line is a data row
    const std::size_t saved = r.line_no_;
    r.line_no_ = first_line_no;
    if (Status st = r.parse_row(first_view, r.pending_); !st) return st.error();
    r.line_no_ = saved;
  }
  return r;
}

Status CsvStreamReader::parse_row(std::string_view line, CsvChunk& c) {
  split_fields(line, info_.delimiter, fields_);
  if (fields_.size() != ncols_) {
    const std::size_t col = (fields_.size() < ncols_ ? fields_.size() : ncols_) + 1;
    return parse_error_at(path_, line_no_, col,
                          "ragged row: expected " + std::to_string(ncols_) + " fields, found " +
                              std::to_string(fields_.size()));
  }
  std::array<double, kSlotCount> v{};
  for (std::size_t fi = 0; fi < ncols_; ++fi) {
    const int slot = slot_of_field_[fi];
    if (slot < 0) continue;
    const std::string_view f = fields_[fi];
    double x = 0.0;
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
      return parse_error_at(path_, line_no_, fi + 1,
                            reason + " in column " + std::to_string(fi + 1) + " " +
                                quoted(info_.columns[fi].name));
    v[static_cast<std::size_t>(slot)] = x;
  }
  double t = 0.0;
  if (has_time_) {
    const double raw = v[kT];
    t = raw * info_.time_scale;
    if (rows_ > 0 && !(t > prev_t_)) {
      std::size_t tf = 0;
      while (slot_of_field_[tf] != kT) ++tf;
      return parse_error_at(path_, line_no_, tf + 1,
                            "timestamp " + detail::format_double(raw) +
                                " is not greater than the previous one, " +
                                detail::format_double(prev_t_raw_) + " (line " +
                                std::to_string(prev_t_line_) + "), in column " +
                                std::to_string(tf + 1) + " " + quoted(info_.columns[tf].name) +
                                " (timestamps must strictly increase)");
    }
    prev_t_raw_ = raw;
    prev_t_line_ = line_no_;
  } else {
    t = static_cast<double>(rows_) / *opt_.csv.sample_rate_hz;
  }
  prev_t_ = t;
  if (rows_ == 0) info_.first_data_line = line_no_;
  ++rows_;
  c.t_s.push_back(t);
  c.accel.insert(c.accel.end(), {v[kAx], v[kAy], v[kAz]});
  if (gyro_) c.gyro.insert(c.gyro.end(), {v[kGx], v[kGy], v[kGz]});
  if (mag_) c.mag.insert(c.mag.end(), {v[kMx], v[kMy], v[kMz]});
  if (temp_) c.temp_C.push_back(v[kTemp]);
  return {};
}

Result<std::size_t> CsvStreamReader::read(CsvChunk& c, std::size_t max_rows) {
  c.t_s.clear();
  c.accel.clear();
  c.gyro.clear();
  c.mag.clear();
  c.temp_C.clear();
  if (max_rows == 0) return std::size_t(0);
  if (pending_.size() > 0) {
    c = pending_;
    pending_ = CsvChunk{};
  }
  std::string_view line;
  while (c.size() < max_rows && next_line(line)) {
    if (is_skippable(line)) continue;
    if (Status st = parse_row(line, c); !st) return st.error();
  }
  if (std::ferror(file_.get()))
    return make_error(ErrorCode::io, "cannot read '" + path_ + "': " + std::strerror(errno));
  if (c.size() == 0 && rows_ == 0)
    return parse_error_at(path_, line_no_ + 1, 1,
                          "no data rows after the header (line " +
                              std::to_string(info_.header_line) + ")");
  info_.data_rows = rows_;
  return c.size();
}

}  // namespace imucal
