// The live BLE path of imucal-ble, per packet of 13 samples (the board's
// packet, examples/ble/PROTOCOL.md), all in this binary and run:
//   decode          - ble::PacketDecoder::decode alone (the baseline: what any
//                     reader of the board pays)
//   decode_apply    - decode, then the accelerometer and gyroscope of the 13
//                     samples through StreamApplier::apply_aos (13-sample AoS
//                     batches, double), as imucal-ble gathers them
//   session         - ble_app::Session::on_packet, the whole per-packet path of
//                     `imucal-ble stream --calibration`: decode, calibrate both
//                     triads, push every sample into the PoseMonitor
//   session_nocal   - the same without a calibration (decode + monitor)
// Time per packet is the iteration time (one packet per iteration; the packets
// cycle through 1024 pre-encoded ones, the decoder restarting at each cycle).
#include <benchmark/benchmark.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <memory>
#include <ostream>
#include <random>
#include <streambuf>
#include <string>
#include <vector>

#include "imucal/calibration_io.hpp"
#include "imucal/stream_applier.hpp"
#include "imucal_ble/protocol.hpp"
#include "session.hpp"

using namespace imucal;

namespace {

constexpr std::size_t kPackets = 1024;
constexpr std::size_t kPerPacket = ble::kMaxSamplesPerPacket;  // 13

// 1024 packets of a sensor held still at 100 Hz with noise, as the board sends them.
const std::vector<std::vector<std::uint8_t>>& packets() {
  static const std::vector<std::vector<std::uint8_t>> all = [] {
    std::vector<std::vector<std::uint8_t>> v;
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, 0.004);
    std::uint32_t t_us = 0;
    std::uint16_t seq = 0;
    for (std::size_t p = 0; p < kPackets; ++p) {
      std::vector<ble::RawSample> raw;
      for (std::size_t i = 0; i < kPerPacket; ++i, t_us += 10000) {
        Sample s;
        s.accel = Vec3(0.02 + noise(rng), -0.01 + noise(rng), 1.0 + noise(rng));
        s.gyro = Vec3(0.3 + 50 * noise(rng), -0.2 + 50 * noise(rng), 0.1 + 50 * noise(rng));
        s.temp_C = 25.0;
        raw.push_back(ble::quantize_sample(s, t_us, ble::AccelRange::g2, ble::GyroRange::dps250));
      }
      ble::PacketHeader h;
      h.seq = seq;
      h.flags = p == 0 ? ble::kFlagStreamStart : 0;
      seq = static_cast<std::uint16_t>(seq + kPerPacket);
      auto bytes = ble::encode_packet(h, raw);
      if (!bytes) std::abort();
      v.push_back(std::move(*bytes));
    }
    return v;
  }();
  return all;
}

TriadCalibration cal_of(double e) {
  TriadCalibration c;
  c.S << 1.01 + e, 0.002, -0.003, 0.001, 0.99 - e, 0.004, -0.002, 0.003, 1.02;
  c.b = Vec3(0.03 + e, -0.02, 0.05 - e);
  return c;
}

// A calibration file with an accelerometer and a gyroscope block, removed at exit.
const std::string& calibration_path() {
  static const struct File {
    std::string path;
    File() {
      char tmpl[] = "/tmp/imucal_bench_ble_XXXXXX";
      const int fd = mkstemp(tmpl);
      if (fd < 0) std::abort();
      close(fd);
      path = std::string(tmpl) + ".json";
      std::remove(tmpl);
      CalibrationFile f;
      f.accelerometer = CalibrationBlock(cal_of(0.0), 1.0, "bench");
      f.gyroscope = CalibrationBlock(cal_of(0.01), 1.0, "bench");
      if (!save_calibration(path, f)) std::abort();
    }
    ~File() { std::remove(path.c_str()); }
  } file;
  return file.path;
}

struct NullBuf : std::streambuf {
  int overflow(int c) override { return c; }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

void BM_decode(benchmark::State& st) {
  const auto& pk = packets();
  ble::PacketDecoder dec;
  auto packet = std::make_unique<ble::DecodedPacket>();
  std::size_t k = 0, bad = 0;
  for (auto _ : st) {
    if (k == kPackets) {
      k = 0;
      dec.reset();
    }
    bad += !dec.decode(pk[k].data(), pk[k].size(), *packet).ok();
    ++k;
    benchmark::DoNotOptimize(packet->samples[0].sample.accel(0));
  }
  if (bad) st.SkipWithError("a packet did not decode");
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * kPerPacket));
  st.counters["samples_per_packet"] = static_cast<double>(kPerPacket);
}

void BM_decode_apply(benchmark::State& st) {
  const auto& pk = packets();
  ble::PacketDecoder dec;
  auto packet = std::make_unique<ble::DecodedPacket>();
  auto applier = StreamApplier::create(1);
  if (!applier) return st.SkipWithError(applier.error().message.c_str());
  (void)applier->set_calibration(0, Triad::accelerometer, cal_of(0.0));
  (void)applier->set_calibration(0, Triad::gyroscope, cal_of(0.01));
  double in[3 * kPerPacket], acc[3 * kPerPacket], gyr[3 * kPerPacket];
  std::size_t k = 0, bad = 0;
  for (auto _ : st) {
    if (k == kPackets) {
      k = 0;
      dec.reset();
    }
    bad += !dec.decode(pk[k].data(), pk[k].size(), *packet).ok();
    ++k;
    const std::size_t n = packet->count;
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) in[3 * i + c] = packet->samples[i].sample.accel(c);
    bad += !applier->apply_aos(0, Triad::accelerometer, in, acc, n).ok();
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) in[3 * i + c] = (*packet->samples[i].sample.gyro)(c);
    bad += !applier->apply_aos(0, Triad::gyroscope, in, gyr, n).ok();
    benchmark::DoNotOptimize(acc);
    benchmark::DoNotOptimize(gyr);
    benchmark::ClobberMemory();
  }
  if (bad) st.SkipWithError("a packet did not decode or calibrate");
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * kPerPacket));
  st.counters["samples_per_packet"] = static_cast<double>(kPerPacket);
}

void run_session(benchmark::State& st, bool calibrated) {
  const auto& pk = packets();
  NullBuf nb;
  std::ostream null_out(&nb), null_err(&nb);
  ble_app::SessionOptions o;
  if (calibrated) o.calibration_path = calibration_path();
  o.status_interval_s = 0.0;
  auto make = [&] { return ble_app::Session::create(o, null_out, null_err); };
  auto s = make();
  if (!s) return st.SkipWithError(s.error().message.c_str());
  std::size_t k = 0;
  for (auto _ : st) {
    if (k == kPackets) {  // a new session: its decoder starts again at packet 0
      st.PauseTiming();
      k = 0;
      s = make();
      st.ResumeTiming();
    }
    (*s)->on_packet(pk[k].data(), pk[k].size());
    ++k;
    benchmark::ClobberMemory();
  }
  if ((*s)->samples() == 0) st.SkipWithError("the session took no samples");
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations() * kPerPacket));
  st.counters["samples_per_packet"] = static_cast<double>(kPerPacket);
}

void BM_session(benchmark::State& st) { run_session(st, true); }
void BM_session_nocal(benchmark::State& st) { run_session(st, false); }

}  // namespace

BENCHMARK(BM_decode)->Name("ble/packet13/decode");
BENCHMARK(BM_decode_apply)->Name("ble/packet13/decode_apply");
BENCHMARK(BM_session)->Name("ble/packet13/session");
BENCHMARK(BM_session_nocal)->Name("ble/packet13/session_nocal");

BENCHMARK_MAIN();
