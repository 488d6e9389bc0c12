// CSV throughput of the streaming reader, the reader with the CSV writer and
// `imucal apply`, next to a baseline in the same run:
//   baseline/parse  - the loop a user writes: read(2) in 1 MiB blocks, split
//                     lines at '\n' and fields at ',', std::from_chars every
//                     number (the reading half of baseline/full)
//   baseline/full   - the same, and every number formatted again with
//                     std::to_chars (shortest round trip) into a buffer,
//                     emptied at 1 MiB (not written: disk bandwidth is not
//                     what is compared)
//   reader          - CsvStreamReader::read() in chunks of 4096 rows (parse
//                     and every check of the reader: field count, numbers,
//                     increasing time) - compare with baseline/parse
//   reader_writer   - the reader and append_csv_rows() with the columns
//                     `imucal apply` writes (accel and gyro as numbers, t and
//                     temp copied as text) into a buffer emptied at 1 MiB:
//                     the apply pipeline without the calibration - compare
//                     with baseline/full
//   apply_cli       - the `imucal` binary of this build run on the file
//                     (`imucal apply --input F --calibration cal.json --output
//                     /dev/null --no-progress`: the output is a device, written
//                     directly, so the disk is not measured either), timed from
//                     spawn to exit; its peak memory is the counter max_rss_MB,
//                     its CPU time (user + system) child_cpu_s
// The input is 10^7 rows (IMUCAL_BENCH_CSV_ROWS overrides it) of the shape of
// a logger's file: t (s, 2 decimals), ax ay az (g, 6 decimals), gx gy gz
// (deg/s, 4 decimals), temp (C, 2 decimals), made by a fixed-seed generator
// in a temporary directory that is deleted at exit. Throughput is input bytes
// per second for every variant (SetBytesProcessed), so ratios are direct.
// Run: bench_csv --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true
//        --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "imucal/csv_stream.hpp"

extern char** environ;

using namespace imucal;

namespace {

struct Fixture {
  std::string dir, input, calibration;
  std::uint64_t bytes = 0;
  std::uint64_t rows = 0;
};

void remove_dir(const std::string& dir) {
  for (const char* f : {"/in.csv", "/cal.json"}) std::remove((dir + f).c_str());
  ::rmdir(dir.c_str());
}

Fixture* g_fixture = nullptr;
void cleanup() {
  if (g_fixture != nullptr) remove_dir(g_fixture->dir);
}

// Writes the input file and the calibration once.
const Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    const char* tmp = std::getenv("TMPDIR");
    std::string templ =
        std::string(tmp != nullptr && *tmp != 0 ? tmp : "/tmp") + "/bench_csv.XXXXXX";
    if (::mkdtemp(templ.data()) == nullptr) {
      std::perror("bench_csv: mkdtemp");
      std::exit(1);
    }
    x.dir = templ;
    x.input = x.dir + "/in.csv";
    x.calibration = x.dir + "/cal.json";
    const char* env_rows = std::getenv("IMUCAL_BENCH_CSV_ROWS");
    x.rows = env_rows != nullptr ? std::strtoull(env_rows, nullptr, 10) : 10000000ULL;
    std::FILE* out = std::fopen(x.input.c_str(), "wb");
    std::FILE* cal = std::fopen(x.calibration.c_str(), "wb");
    if (out == nullptr || cal == nullptr) {
      std::perror("bench_csv: cannot write the input");
      std::exit(1);
    }
    std::fputs(
        "{\"format\": \"imucal-calibration\", \"version\": 1,\n \"accelerometer\": {\"matrix\": "
        "[[1.01, 0.002, -0.003], [0.001, 0.99, 0.004], "
        "[-0.002, 0.003, 1.02]], \"bias\": [0.03, -0.02, 0.05], \"units\": {\"input\": "
        "\"g\", \"output\": \"g\"}},\n \"gyroscope\": {\"matrix\": [[1.02, 0.001, 0.002], "
        "[-0.001, 0.98, 0.003], [0.002, -0.003, 1.01]], \"bias\": [0.4, -0.3, 0.2], "
        "\"units\": {\"input\": \"deg/s\", \"output\": \"deg/s\"}}}\n",
        cal);
    std::fclose(cal);
    std::string buf = "t,ax,ay,az,gx,gy,gz,temp\n";
    std::uint64_t state = 0x9E3779B97F4A7C15ULL;  // fixed seed
    const auto noise = [&state] {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return static_cast<double>(static_cast<std::int64_t>(state >> 11) - (1LL << 52)) /
             static_cast<double>(1LL << 52);  // -1 .. 1
    };
    char num[64];
    const auto put = [&](double v, int decimals, char end) {
      const auto r = std::to_chars(num, num + sizeof num, v, std::chars_format::fixed, decimals);
      buf.append(num, r.ptr);
      buf.push_back(end);
    };
    for (std::uint64_t i = 0; i < x.rows; ++i) {
      const double t = static_cast<double>(i) / 100.0, ph = 1e-4 * static_cast<double>(i);
      put(t, 2, ',');
      put(0.05 * std::sin(ph) + 0.002 * noise(), 6, ',');
      put(-0.03 * std::cos(ph) + 0.002 * noise(), 6, ',');
      put(0.998 + 0.002 * noise(), 6, ',');
      put(1.5 * std::sin(3 * ph) + 0.05 * noise(), 4, ',');
      put(-0.7 + 0.05 * noise(), 4, ',');
      put(0.2 * std::cos(2 * ph) + 0.05 * noise(), 4, ',');
      put(25.0 + 0.5 * std::sin(0.01 * ph) + 0.01 * noise(), 2, '\n');
      if (buf.size() > (1u << 20)) {
        std::fwrite(buf.data(), 1, buf.size(), out);
        x.bytes += buf.size();
        buf.clear();
      }
    }
    std::fwrite(buf.data(), 1, buf.size(), out);
    x.bytes += buf.size();
    if (std::fclose(out) != 0) {
      std::perror("bench_csv: cannot write the input");
      std::exit(1);
    }
    return x;
  }();
  if (g_fixture == nullptr) {
    g_fixture = &f;
    std::atexit(cleanup);
  }
  return f;
}

// Where the formatted text goes: the buffer is seen by the compiler as used,
// counted and emptied.
void consume(std::string& buf, std::uint64_t& bytes) {
  benchmark::DoNotOptimize(buf.data());
  benchmark::ClobberMemory();
  bytes += buf.size();
  buf.clear();
}

// The baseline: what a user writes for "read the numbers, write them again".
// format = false stops after parsing (the sum keeps the values alive).
void baseline(benchmark::State& state, bool format) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    const int in = ::open(f.input.c_str(), O_RDONLY);
    std::uint64_t out_bytes = 0;
    std::vector<char> block(std::size_t(1) << 20);
    std::string carry, obuf;
    obuf.reserve((std::size_t(1) << 20) + 4096);
    double sum = 0.0;
    std::uint64_t rows = 0;
    bool header = true;
    double v[16];
    const auto line = [&](const char* b, const char* e) {
      if (header) {  // the header line is copied
        header = false;
        if (format) obuf.append(b, e).push_back('\n');
        return;
      }
      int n = 0;
      while (b < e && n < 16) {
        const char* c =
            static_cast<const char*>(std::memchr(b, ',', static_cast<std::size_t>(e - b)));
        if (c == nullptr) c = e;
        std::from_chars(b, c, v[n++]);
        b = c + 1;
      }
      ++rows;
      if (!format) {
        for (int k = 0; k < n; ++k) sum += v[k];
        return;
      }
      char tmp[32 * 16];
      char* p = tmp;
      for (int k = 0; k < n; ++k) {
        if (k) *p++ = ',';
        p = std::to_chars(p, tmp + sizeof tmp, v[k]).ptr;
      }
      *p++ = '\n';
      obuf.append(tmp, p);
      if (obuf.size() >= (std::size_t(1) << 20)) consume(obuf, out_bytes);
    };
    for (;;) {
      const ssize_t got = ::read(in, block.data(), block.size());
      if (got <= 0) break;
      const char* p = block.data();
      const char* end = p + got;
      while (p < end) {
        const char* nl =
            static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
        if (nl == nullptr) {
          carry.append(p, end);
          break;
        }
        if (!carry.empty()) {
          carry.append(p, nl);
          line(carry.data(), carry.data() + carry.size());
          carry.clear();
        } else {
          line(p, nl);
        }
        p = nl + 1;
      }
    }
    if (!carry.empty()) line(carry.data(), carry.data() + carry.size());
    if (format) consume(obuf, out_bytes);
    ::close(in);
    benchmark::DoNotOptimize(out_bytes);
    benchmark::DoNotOptimize(sum);
    if (rows != f.rows) state.SkipWithError("baseline: wrong row count");
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * f.bytes));
}

void BM_baseline_parse(benchmark::State& state) { baseline(state, false); }
void BM_baseline_full(benchmark::State& state) { baseline(state, true); }

// The streaming reader alone, or with the writer of `imucal apply`.
void reader(benchmark::State& state, bool write) {
  const Fixture& f = fixture();
  using Src = CsvOutputColumn::Source;
  // t and temp copied as text, the six channels as numbers: apply's columns.
  const std::vector<CsvOutputColumn> cols = {{Src::text, 0},  {Src::accel, 0}, {Src::accel, 1},
                                             {Src::accel, 2}, {Src::gyro, 0},  {Src::gyro, 1},
                                             {Src::gyro, 2},  {Src::text, 7}};
  for (auto _ : state) {
    CsvStreamOptions so;
    so.allow_non_finite = true;
    so.keep_text = write;
    auto r = CsvStreamReader::open(f.input, so);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    std::uint64_t out_bytes = 0;
    std::string obuf;
    if (write) obuf = "t,ax_g,ay_g,az_g,gx_dps,gy_dps,gz_dps,temp\n";
    CsvChunk chunk;
    std::uint64_t rows = 0;
    double sum = 0.0;
    for (;;) {
      auto got = r->read(chunk, 4096);
      if (!got) {
        state.SkipWithError(got.error().message.c_str());
        return;
      }
      if (*got == 0) break;
      rows += *got;
      if (write) {
        append_csv_rows(chunk, cols, obuf);
        if (obuf.size() >= (std::size_t(1) << 20)) consume(obuf, out_bytes);
      } else {
        sum += chunk.accel[0] + chunk.gyro[0];
      }
    }
    if (write) consume(obuf, out_bytes);
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(out_bytes);
    if (rows != f.rows) state.SkipWithError("reader: wrong row count");
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * f.bytes));
}

void BM_reader(benchmark::State& state) { reader(state, false); }
void BM_reader_writer(benchmark::State& state) { reader(state, true); }

// `imucal apply` itself: the binary is what users run, so it is timed as a
// process (the few ms of start-up are noise next to seconds of streaming).
void BM_apply_cli(benchmark::State& state) {
#ifdef IMUCAL_CLI_PATH
  const Fixture& f = fixture();
  std::vector<std::string> args = {IMUCAL_CLI_PATH, "apply",         "--input",
                                   f.input,         "--calibration", f.calibration,
                                   "--output",      "/dev/null",     "--no-progress"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  double max_rss_mb = 0.0, cpu_s = 0.0;
  for (auto _ : state) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    pid_t pid = 0;
    if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) {
      posix_spawn_file_actions_destroy(&fa);
      state.SkipWithError("cannot run imucal");
      return;
    }
    posix_spawn_file_actions_destroy(&fa);
    int status = 0;
    struct rusage ru {};
    ::wait4(pid, &status, 0, &ru);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      state.SkipWithError("imucal apply failed");
      return;
    }
    max_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;
    cpu_s += static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
             1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  }
  state.counters["max_rss_MB"] = max_rss_mb;
  state.counters["child_cpu_s"] = benchmark::Counter(cpu_s, benchmark::Counter::kAvgIterations);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * f.bytes));
#else
  state.SkipWithError("built without the imucal CLI (IMUCAL_BUILD_EXAMPLES=OFF)");
#endif
}

}  // namespace

BENCHMARK(BM_baseline_parse)
    ->Name("csv/baseline_parse")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK(BM_baseline_full)
    ->Name("csv/baseline_full")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK(BM_reader)
    ->Name("csv/reader")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK(BM_reader_writer)
    ->Name("csv/reader_writer")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
BENCHMARK(BM_apply_cli)
    ->Name("csv/apply_cli")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

BENCHMARK_MAIN();
