// `imucal stats`: statistics of a recording (whole, per segment with
// --segments, per detected still interval with --still), as text or JSON.
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "imucal/csv_stream.hpp"
#include "imucal/imucal.hpp"
#include "options.hpp"
#include "report.hpp"

namespace imucal::cli {
namespace {

using nlohmann::json;

struct StatsArgs {
  InputOptions in;
  std::string segments;
  bool still = false;
  double window_s = 0.5, min_still_s = 1.0;
  bool json_out = false;
};

// The statistics of one block, per channel present.
struct BlockAcc {
  std::size_t begin = 0, end = 0;
  RunningStats accel, gyro, mag, temp;
};

json temp_json(const BlockStats& st) {
  return {{"mean", st.mean.x()}, {"std", st.std.x()}, {"min", st.min.x()}, {"max", st.max.x()}};
}

// "(x, y, z)" with 6 significant digits.
std::string vec_text(const Vec3& v) {
  std::ostringstream os;
  os.precision(6);
  os << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

// Adds a sample to one channel's statistics; an error naming the sample when
// they overflow (values near the largest double), never a NaN mean.
Status push_checked(RunningStats& acc, const Vec3& x, const char* channel, std::size_t index,
                    const std::string& input) {
  acc.push(x);
  if (acc.finite()) return {};
  return make_error(ErrorCode::invalid_argument,
                    input + ": sample " + std::to_string(index) + ": " + channel + " " +
                        vec_text(x) +
                        ": the mean or the variance overflows a double (values too large to "
                        "average; rescale them)");
}

// imucal stats streams the recording through CsvStreamReader: the statistics
// are Welford accumulators (the ones block_stats() runs, so the numbers are
// the same bit for bit), one per block and channel. What is kept: one
// timestamp per sample (8 bytes) for the timing report, whose median step and
// gap list need them all. --still needs the whole recording (still detection
// looks back and forth over windows) and reads it into memory.
int cmd_stats(const StatsArgs& a) {
  const bool still_mode = a.still && a.segments.empty();  // --segments wins, as before
  InputNeeds needs;
  needs.accel = still_mode;  // still detection needs the accelerometer; statistics take any triad
  std::vector<SampleRange> ranges;
  if (!a.segments.empty()) {
    auto s = parse_segments(a.segments);
    if (!s) return fail(s.error());
    ranges = *s;
  }

  Recording timeline;  // timestamps only (all of them with --still: the whole recording)
  std::optional<StillDetection> det;
  std::vector<BlockAcc> blocks;
  bool has_accel = false, has_gyro = false, has_mag = false, has_temp = false;
  if (still_mode) {
    auto rec = load_input(a.in, needs);
    if (!rec) return fail(rec.error());
    StillOptions so;
    so.window_s = a.window_s;
    so.min_duration_s = a.min_still_s;
    auto d = detect_still(*rec, so);
    if (!d) return fail(d.error());
    det = *d;
    has_accel = rec->has_accel(), has_gyro = rec->has_gyro(), has_mag = rec->has_mag(),
    has_temp = rec->has_temp();
    for (const auto& iv : d->intervals) {
      BlockAcc b;
      b.begin = iv.begin;
      b.end = iv.end;
      for (std::size_t i = b.begin; i < b.end; ++i) {
        if (auto st = push_checked(b.accel, rec->accel[i], "accelerometer", i, a.in.input); !st)
          return fail(st.error());
        if (has_gyro)
          if (auto st = push_checked(b.gyro, rec->gyro[i], "gyroscope", i, a.in.input); !st)
            return fail(st.error());
        if (has_mag)
          if (auto st = push_checked(b.mag, rec->mag[i], "magnetometer", i, a.in.input); !st)
            return fail(st.error());
        if (has_temp)
          if (auto st = push_checked(b.temp, Vec3::Constant(rec->temp_C[i]), "temperature", i,
                                     a.in.input);
              !st)
            return fail(st.error());
      }
      blocks.push_back(std::move(b));
    }
    timeline.t_s = std::move(rec->t_s);
  } else {
    CsvStreamOptions so;
    so.csv = read_options(a.in, needs);
    auto reader = CsvStreamReader::open(a.in.input, so);
    if (!reader) return fail(reader.error());
    has_accel = reader->has_accel(), has_gyro = reader->has_gyro(), has_mag = reader->has_mag(),
    has_temp = reader->has_temp();
    if (ranges.empty()) ranges.emplace_back(0, std::numeric_limits<std::size_t>::max());
    for (const auto& [b, e] : ranges) {
      BlockAcc acc;
      acc.begin = b;
      acc.end = e;
      blocks.push_back(acc);
    }
    CsvChunk chunk;
    std::size_t row = 0;
    for (;;) {
      auto got = reader->read(chunk, 4096);
      if (!got) return fail(got.error());
      if (*got == 0) break;
      timeline.t_s.insert(timeline.t_s.end(), chunk.t_s.begin(), chunk.t_s.end());
      for (std::size_t i = 0; i < *got; ++i, ++row) {
        for (BlockAcc& b : blocks) {
          if (row < b.begin || row >= b.end) continue;
          const auto v3 = [](const std::vector<double>& v, std::size_t k) {
            return Vec3(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
          };
          if (has_accel)
            if (auto st =
                    push_checked(b.accel, v3(chunk.accel, i), "accelerometer", row, a.in.input);
                !st)
              return fail(st.error());
          if (has_gyro)
            if (auto st = push_checked(b.gyro, v3(chunk.gyro, i), "gyroscope", row, a.in.input);
                !st)
              return fail(st.error());
          if (has_mag)
            if (auto st = push_checked(b.mag, v3(chunk.mag, i), "magnetometer", row, a.in.input);
                !st)
              return fail(st.error());
          if (has_temp)
            if (auto st = push_checked(b.temp, Vec3::Constant(chunk.temp_C[i]), "temperature", row,
                                       a.in.input);
                !st)
              return fail(st.error());
        }
      }
    }
    print_read_warnings(reader->info());
    if (a.segments.empty()) blocks.front().end = row;
    for (const BlockAcc& b : blocks)
      if (b.end > row)
        return fail(
            make_error(ErrorCode::out_of_range, "--segments: range " + std::to_string(b.begin) +
                                                    ":" + std::to_string(b.end) + " is past the " +
                                                    std::to_string(row) + " samples"));
  }
  auto timing = timeline.timing();
  if (!timing) return fail(timing.error());

  std::string channels;
  for (auto [has, name] : {std::pair<bool, const char*>{has_accel, "accel"},
                           {has_gyro, "gyro"},
                           {has_mag, "mag"},
                           {has_temp, "temp"}})
    if (has) channels += (channels.empty() ? "" : ", ") + std::string(name);
  const std::vector<double>& t_s = timeline.t_s;
  json jblocks = json::array();
  std::ostringstream text;
  cli::print_timing(text, t_s.size(), channels, *timing);
  if (det) cli::print_detection(text, *det);
  for (const BlockAcc& blk : blocks) {
    const std::size_t b = blk.begin, e = blk.end;
    json jb{{"begin", b}, {"end", e}, {"t_begin_s", t_s[b]}, {"t_end_s", t_s[e - 1]}};
    text << "\nsamples " << b << "-" << e << " (" << t_s[b] << " - " << t_s[e - 1] << " s)\n";
    if (has_accel) {
      jb["accel"] = cli::to_json(blk.accel.stats());
      cli::print_stats(text, "accelerometer", blk.accel.stats(), 6);
    }
    if (has_gyro) {
      jb["gyro"] = cli::to_json(blk.gyro.stats());
      cli::print_stats(text, "gyroscope", blk.gyro.stats(), 6);
    }
    if (has_mag) {
      jb["mag"] = cli::to_json(blk.mag.stats());
      cli::print_stats(text, "magnetometer", blk.mag.stats(), 6);
    }
    if (has_temp) {
      const BlockStats st = blk.temp.stats();
      jb["temp_C"] = temp_json(st);
      text << "  temperature: mean " << st.mean.x() << " C, std " << st.std.x() << ", min "
           << st.min.x() << ", max " << st.max.x() << "\n";
    }
    jblocks.push_back(jb);
  }
  if (a.json_out) {
    json out{{"input", a.in.input},
             {"samples", t_s.size()},
             {"timing", cli::to_json(*timing)},
             {"blocks", jblocks}};
    if (det) out["still_detection"] = cli::to_json(*det);
    std::cout << cli::with_envelope(out, "stats").dump(2) << "\n";
  } else {
    std::cout << text.str();
  }
  return 0;
}

}  // namespace

Command add_stats_command(CLI::App& app) {
  auto a = std::make_shared<StatsArgs>();
  CLI::App* c = app.add_subcommand("stats", "Statistics of a recording: mean, min, max, std, u_A");
  add_input_options(c, a->in);
  c->add_option("--segments", a->segments, "Sample ranges begin:end[,begin:end...]")
      ->default_str("the whole recording");
  auto* still_flag =
      c->add_flag("--still", a->still,
                  "Statistics of each detected still interval (reads the whole recording "
                  "into memory; otherwise stats streams it, keeping one timestamp per sample)");
  still_flag->excludes("--segments");
  c->add_option("--window-s", a->window_s, "Still detection window, s (with --still)")
      ->check(positive())
      ->needs(still_flag);
  c->add_option("--min-still-s", a->min_still_s, "Shortest still interval, s (with --still)")
      ->check(positive())
      ->needs(still_flag);
  c->add_flag("--json", a->json_out, "Machine-readable output");
  return Command{c, [a]() { return cmd_stats(*a); }};
}

}  // namespace imucal::cli
