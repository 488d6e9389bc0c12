// imucal apply: calibrates a recording with a calibration file, streaming it
// through a StreamApplier in chunks (constant memory for any file size).
// --input - reads standard input, --output - writes standard output; a file
// output is written under a unique temporary name and renamed when complete
// (a device or FIFO is written directly): OutputFile, imucal/output_file.hpp.
// An error or a signal leaves an existing output untouched.
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/csv_stream.hpp"
#include "imucal/output_file.hpp"
#include "imucal/stream_applier.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

struct ApplyArgs {
  InputOptions in;
  std::string calibration, output;
  std::string non_finite = "propagate";
  double replacement = 0.0;
  std::size_t chunk_rows = 4096;
  bool no_progress = false;
  bool json_out = false;
};

// The name of a calibrated column: the canonical name and the unit the block
// states for its output, spelled so that imucal's reader maps it back to the
// same column and unit (ax_g, gx_dps, gx_rads, ax_mps2, mx_uT, mx [T]; another
// stated unit in brackets, ax [mG]); the bare name when the block states none.
std::string calibrated_name(const std::string& canonical, const std::string& unit) {
  static const std::pair<const char*, const char*> kSuffix[] = {
      {"g", "_g"},   {"m/s^2", "_mps2"},  {"deg/s", "_dps"}, {"rad/s", "_rads"},
      {"uT", "_uT"}, {"gauss", "_gauss"}, {"T", " [T]"}};
  if (unit.empty()) return canonical;
  for (const auto& [u, suffix] : kSuffix)
    if (unit == u) return canonical + suffix;
  if (unit.find_first_of(",;\t\"'[]()\r\n") == std::string::npos) {
    std::string name = canonical + " [" + unit + "]";
    if (canonical_csv_column(name) == canonical) return name;
  }
  return canonical;
}

// A --columns name "-" (a skipped column), blanks around it allowed.
bool is_skip_name(const std::string& name) {
  const std::size_t b = name.find_first_not_of(" \t");
  return b != std::string::npos && name[b] == '-' &&
         name.find_first_not_of(" \t", b + 1) == std::string::npos;
}

// A header name as append_csv_rows() writes a text field: quoted when needed.
std::string header_field(const std::string& name) {
  if (name.find_first_of(",\"\r\n") == std::string::npos) return name;
  std::string q = "\"";
  for (char ch : name) {
    if (ch == '"') q += '"';
    q += ch;
  }
  return q + "\"";
}

int cmd_apply(const ApplyArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  auto cal = load_calibration(a.calibration);
  if (!cal) return fail(cal.error());
  CsvStreamOptions so;
  so.csv = read_options(a.in);
  so.allow_non_finite = true;
  so.keep_text = true;  // the columns apply does not calibrate are copied as they are
  auto reader = CsvStreamReader::open(a.in.input, so);
  if (!reader) return fail(reader.error());

  StreamApplierOptions ao;
  ao.non_finite = a.non_finite == "replace" ? NonFinitePolicy::replace : NonFinitePolicy::propagate;
  ao.replacement = a.replacement;
  auto applier = StreamApplier::create(1, ao);
  if (!applier) return fail(applier.error());
  struct Channel {
    Triad triad;
    const char* name;
    bool on;
  };
  std::vector<Channel> channels = {
      {Triad::accelerometer, "accelerometer",
       cal->accelerometer.has_value() && reader->has_accel()},
      {Triad::gyroscope, "gyroscope", cal->gyroscope.has_value() && reader->has_gyro()},
      {Triad::magnetometer, "magnetometer", cal->magnetometer.has_value() && reader->has_mag()}};
  std::vector<std::string> applied;
  for (const Channel& c : channels) {
    if (!c.on) continue;
    const auto& blk = c.triad == Triad::accelerometer ? cal->accelerometer
                      : c.triad == Triad::gyroscope   ? cal->gyroscope
                                                      : cal->magnetometer;
    if (auto st = applier->set_calibration(0, c.triad, blk->cal); !st) return fail(st.error());
    applied.emplace_back(c.name);
  }
  // The gyroscope's g-sensitivity needs the accelerometer calibrated in the same row.
  const Mat3* g_sensitivity = nullptr;
  if (cal->gyroscope && cal->gyroscope->g_sensitivity && reader->has_gyro()) {
    if (cal->accelerometer && reader->has_accel())
      g_sensitivity = &*cal->gyroscope->g_sensitivity;
    else
      std::cerr << "imucal: warning: the gyroscope block of '" << a.calibration
                << "' has a g-sensitivity, which needs calibrated accelerometer readings, but "
                << (cal->accelerometer ? "--input " + a.in.input + " has no accelerometer columns"
                                       : std::string("the file has no accelerometer block"))
                << ": the gyroscope is calibrated without it\n";
  }
  if (applied.empty())
    return fail(
        make_error(ErrorCode::invalid_argument,
                   "'" + a.calibration + "' calibrates no channel that '" + a.in.input + "' has"));

  const bool to_stdout = a.output == "-";
  if (a.json_out && to_stdout) set_json_errors("apply", true);  // stdout is the CSV
  if (auto st = check_output_is_not_input(
          a.output, "--output", {{a.in.input, "--input"}, {a.calibration, "--calibration"}});
      !st)
    return fail(st.error());
  auto out = OutputFile::open(a.output);
  if (!out) return fail(out.error());
  report_removed_stale(out->removed_stale());
  // Output columns in input order: the calibrated channels as numbers named
  // with the block's output unit, every other column (time, temperature, a
  // channel without block, sequence numbers, labels...) copied as text under
  // its input name. A file timed by --rate gets a first column t_s.
  const CsvReadInfo& info = reader->info();
  std::vector<CsvOutputColumn> cols;
  std::string header;
  const auto add = [&](CsvOutputColumn c, const std::string& name) {
    if (!cols.empty()) header += ',';
    header += header_field(name);
    cols.push_back(c);
  };
  using Src = CsvOutputColumn::Source;
  if (info.time_from_sample_rate || info.time_from_index) add({Src::time_s, 0}, "t_s");
  for (std::size_t i = 0; i < info.columns.size(); ++i) {
    const std::string& canon = info.columns[i].canonical;
    const int group = canon.size() == 2 && canon[1] >= 'x' && canon[1] <= 'z'
                          ? (canon[0] == 'a'   ? 0
                             : canon[0] == 'g' ? 1
                             : canon[0] == 'm' ? 2
                                               : -1)
                          : -1;
    if (group >= 0 && channels[static_cast<std::size_t>(group)].on) {
      const auto& blk = group == 0   ? cal->accelerometer
                        : group == 1 ? cal->gyroscope
                                     : cal->magnetometer;
      add({group == 0   ? Src::accel
           : group == 1 ? Src::gyro
                        : Src::mag,
           static_cast<std::size_t>(canon[1] - 'x')},
          calibrated_name(canon, blk->output_unit));
      continue;
    }
    const std::string& name = info.columns[i].name;
    add({Src::text, i}, is_skip_name(name) ? "column_" + std::to_string(i + 1) : name);
  }
  header += '\n';
  if (auto st = out->write(header); !st) return fail(st.error());

  const bool progress = !a.no_progress && isatty(fileno(stderr));
  auto last_progress = t0;
  CsvChunk chunk;
  std::string buf;  // the text of the rows, written in blocks of about kFlushBytes
  constexpr std::size_t kFlushBytes = std::size_t(1) << 20;
  buf.reserve(2 * kFlushBytes);
  std::uint64_t rows = 0;
  for (;;) {
    auto got = reader->read(chunk, a.chunk_rows);
    if (!got) return fail(got.error());
    const std::size_t n = *got;
    if (n == 0) {
      print_read_warnings(reader->info());  // implausible rate, cut-off last line
      break;
    }
    for (const Channel& c : channels) {
      if (!c.on) continue;
      std::vector<double>& v = c.triad == Triad::accelerometer ? chunk.accel
                               : c.triad == Triad::gyroscope   ? chunk.gyro
                                                               : chunk.mag;
      if (c.triad == Triad::gyroscope && g_sensitivity != nullptr) {
        // omega = S (raw - b - K_ga a): the accelerometer columns are calibrated by now.
        for (std::size_t i = 0; i < n; ++i) {
          const Eigen::Map<const Vec3> acc(chunk.accel.data() + 3 * i);
          Eigen::Map<Vec3> gyr(chunk.gyro.data() + 3 * i);
          gyr -= *g_sensitivity * acc;
        }
      }
      if (auto st = applier->apply_aos(0, c.triad, v.data(), v.data(), n); !st)
        return fail(st.error());
    }
    append_csv_rows(chunk, cols, buf);
    // A short chunk is a live stream that paused: pass its rows on now.
    if (n < a.chunk_rows || buf.size() >= kFlushBytes) {
      if (auto st = out->write(buf); !st) return fail(st.error());
      buf.clear();
    }
    rows += n;
    if (progress) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_progress > std::chrono::milliseconds(200)) {
        last_progress = now;
        const double s = std::chrono::duration<double>(now - t0).count();
        const double mb = static_cast<double>(reader->bytes_read()) / 1e6;
        if (reader->total_bytes() > 0) {
          const double frac = static_cast<double>(reader->bytes_read()) /
                              static_cast<double>(reader->total_bytes());
          const int width = 30, filled = static_cast<int>(frac * width);
          std::fprintf(stderr, "\r[%.*s%*s] %3.0f%%  %llu samples  %.1f MB/s ", filled,
                       "##############################", width - filled, "", 100.0 * frac,
                       static_cast<unsigned long long>(rows), s > 0 ? mb / s : 0.0);
        } else {
          std::fprintf(stderr, "\r%llu samples  %.1f MB  %.1f MB/s ",
                       static_cast<unsigned long long>(rows), mb, s > 0 ? mb / s : 0.0);
        }
        std::fflush(stderr);
      }
    }
  }
  if (auto st = out->write(buf); !st) return fail(st.error());
  if (auto st = out->commit(); !st) return fail(st.error());
  if (progress) std::fprintf(stderr, "\r%*s\r", 78, "");

  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double mbps = secs > 0 ? static_cast<double>(reader->bytes_read()) / 1e6 / secs : 0.0;
  std::uint64_t non_finite = 0;
  nlohmann::json nf = nlohmann::json::object();
  for (const Channel& c : channels)
    if (c.on) {
      nf[c.name] = applier->non_finite_count(0, c.triad);
      non_finite += applier->non_finite_count(0, c.triad);
    }
  std::ostream& os = to_stdout ? std::cerr : std::cout;
  if (a.json_out) {
    os << with_envelope({{"input", a.in.input},
                         {"output", a.output},
                         {"samples", rows},
                         {"sensors", 1},
                         {"applied", applied},
                         {"non_finite", nf},
                         {"non_finite_policy", a.non_finite},
                         {"seconds", secs},
                         {"input_mb_per_s", mbps},
                         {"samples_per_s", secs > 0 ? static_cast<double>(rows) / secs : 0.0}},
                        "apply")
              .dump(2)
       << "\n";
  } else {
    os << "applied";
    for (const auto& s : applied) os << " " << s;
    os << " calibration to " << rows << " samples -> " << a.output << "\n";
    char line[256];
    std::snprintf(line, sizeof line,
                  "summary: %llu samples, 1 sensor, %llu non-finite (%s), %.2f s, %.1f MB/s, %.0f "
                  "samples/s\n",
                  static_cast<unsigned long long>(rows),
                  static_cast<unsigned long long>(non_finite), a.non_finite.c_str(), secs, mbps,
                  secs > 0 ? static_cast<double>(rows) / secs : 0.0);
    os << line;
  }
  return 0;
}

}  // namespace

Command add_apply_command(CLI::App& app) {
  auto args = std::make_shared<ApplyArgs>();
  CLI::App* c = app.add_subcommand("apply", "Apply a calibration file to a recording (streamed)");
  c->footer(
      "Output columns: the input's, in its order. Calibrated channels are renamed with the unit "
      "their block states for its output (ax_g, ax_mps2, gx_dps, gx_rads, mx_uT, mx_gauss, "
      "mx [T], another unit in brackets; ax when the block states none) and written as the "
      "shortest text that reads back to the same double. Every other column (time, "
      "temperature, a channel without block, sequence numbers, labels) is copied as it was "
      "written, under its input name. A file timed by --rate gets a first column t_s.");
  add_input_options(c, args->in);
  c->add_option("--calibration,-c", args->calibration, "Calibration file (.json or .csv)")
      ->required();
  c->add_option("--output,-o", args->output, "Calibrated recording (CSV; - for standard output)")
      ->required();
  c->add_option("--non-finite", args->non_finite,
                "NaN/Inf samples: propagate (write them as computed) or replace")
      ->check(CLI::IsMember({"propagate", "replace"}));
  c->add_option("--replacement", args->replacement,
                "Value written by --non-finite replace, in the unit of the calibrated output (g, "
                "deg/s, uT: as the block states)");
  c->add_option("--chunk-rows", args->chunk_rows, "Rows read and calibrated at a time")
      ->transform(count_in_range(1, 1ULL << 24));
  c->add_flag("--no-progress", args->no_progress, "No progress bar on a terminal");
  c->add_flag("--json", args->json_out, "Machine-readable summary");
  return {c, [args] { return cmd_apply(*args); }};
}

}  // namespace imucal::cli
