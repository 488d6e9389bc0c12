// Tests of imucal-ble calibrate's per-packet path (examples/ble/calibrate.hpp),
// driven without a transport: simulated poses (imucal's simulator) encoded as
// packets of 13 samples, fed to LiveCalibration as BLE notifications. Suite
// BleCalibrate: no allocation per packet, the whole session to the saved file,
// a sequence gap mid-capture, the keys.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "calibrate.hpp"
#include "imucal/calibration_io.hpp"
#include "imucal/sim.hpp"
#include "imucal_ble/protocol.hpp"
#include "test_util.hpp"

namespace imucal::ble_app {
namespace {

constexpr double kRate = 100.0;

/// The packets (13 samples each, 16-bit sequence = sample index) of a simulated
/// ideal-sensor recording of `poses`, in g and deg/s; samples [skip_begin,
/// skip_end) are left out (lost).
std::vector<std::vector<std::uint8_t>> packets_of(const std::vector<SimPose>& poses,
                                                  std::uint64_t seed, std::size_t skip_begin = 0,
                                                  std::size_t skip_end = 0) {
  SimSensor s;
  s.accel.S = Mat3::Identity() * 0.98;
  s.accel.b = Vec3(0.02, -0.01, 0.03);
  s.accel_noise_density = 3e-4;
  s.gyro_noise_density = 0.005;
  SimOptions o;
  o.rate_hz = kRate;
  o.seed = seed;
  auto sim = simulate(s, poses, o);
  EXPECT_TRUE(sim.ok()) << sim.error().message;
  const Recording& rec = sim->recording;
  std::vector<std::vector<std::uint8_t>> out;
  std::vector<ble::RawSample> batch;
  std::size_t first = 0;
  auto flush = [&] {
    if (batch.empty()) return;
    ble::PacketHeader h;
    h.flags = out.empty() ? ble::kFlagStreamStart : 0;
    h.seq = static_cast<std::uint16_t>(first);
    auto p = ble::encode_packet(h, batch);
    EXPECT_TRUE(p.ok()) << p.error().message;
    out.push_back(*p);
    batch.clear();
  };
  for (std::size_t i = 0; i < rec.size(); ++i) {
    if (i >= skip_begin && i < skip_end) {
      flush();
      continue;
    }
    if (batch.empty()) first = i;
    const auto t_us = static_cast<std::uint32_t>(1000000 + std::llround(rec.t_s[i] * 1e6));
    batch.push_back(
        ble::quantize_sample(rec.sample(i), t_us, ble::AccelRange::g2, ble::GyroRange::dps250));
    if (batch.size() == ble::kMaxSamplesPerPacket) flush();
  }
  flush();
  return out;
}

std::string tmp(const std::string& name) { return std::string(IMUCAL_TEST_TMP_DIR) + "/" + name; }

CalibrateOptions options(const std::string& output, const char* method = "gram-schmidt") {
  CalibrateOptions o;
  o.method = method;
  o.output = output;
  o.replace = true;
  o.still_s = 2.0;
  o.status_interval_s = 0.0;
  std::remove(output.c_str());
  return o;
}

std::unique_ptr<LiveCalibration> make(const CalibrateOptions& o, std::ostream& out,
                                      std::ostream& err) {
  auto s = LiveCalibration::create(o, out, err);
  EXPECT_TRUE(s.ok()) << s.error().message;
  return s.ok() ? std::move(*s) : nullptr;
}

const std::vector<SimPose> kGramSchmidt = {
    {pose_axis_up(1, -1), 5.0, 2.0},  // -Y up: not a gram-schmidt pose (rejected)
    {pose_axis_up(0, 1), 5.0, 2.0},
    {pose_axis_up(1, 1), 5.0, 2.0},
    {pose_axis_up(2, 1), 5.0, 2.0}};

TEST(BleCalibrate, APacketIsDecodedAndPushedWithoutAllocating) {
  const auto packets = packets_of(kGramSchmidt, 3);
  std::ostringstream out, err;
  CalibrateOptions o = options(tmp("alloc.json"));
  o.record_path = tmp("alloc.csv");  // recorded to CSV and kept for a report as well
  o.keep_recording_s = 30.0;
  auto cal = make(o, out, err);
  ASSERT_TRUE(cal);
  // The first packet creates the session (allocates: the counter sees it); the rest of
  // -Y up (a wrong pose, rejected), the move and most of the +X capture allocate nothing.
  {
    test::CountAllocations count;
    cal->on_packet(packets[0].data(), packets[0].size());
    EXPECT_GT(count.count(), 0u);
  }
  ASSERT_NE(cal->session(), nullptr);
  const std::size_t x_capture_end = (5 + 2 + 2) * 100 / ble::kMaxSamplesPerPacket;  // ~t 9 s
  std::size_t allocations = 0;
  {
    test::CountAllocations count;
    for (std::size_t k = 1; k < x_capture_end; ++k)
      cal->on_packet(packets[k].data(), packets[k].size());
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0u);
  // The packets did reach the session: it rejected -Y up and is capturing +X up.
  EXPECT_EQ(cal->samples(), x_capture_end * ble::kMaxSamplesPerPacket);
  EXPECT_EQ(cal->session()->state(), SessionState::capturing);
  cal->refresh();
  EXPECT_HAS(out.str(), "REJECTED (wrong pose): wrong pose: sensor is in -Y up");
  EXPECT_HAS(out.str(), "state: capturing +X up");
  EXPECT_EQ(cal->recording().size(), cal->samples());
}

TEST(BleCalibrate, AWholeSessionSavesTheCalibrationAndKeepsTheCaptures) {
  const auto packets = packets_of(kGramSchmidt, 5);
  std::ostringstream out, err;
  CalibrateOptions o = options(tmp("whole.json"));
  o.keep_recording_s = 60.0;
  auto cal = make(o, out, err);
  ASSERT_TRUE(cal);
  std::size_t fed = 0;
  for (const auto& p : packets) {
    if (cal->done()) break;
    cal->on_packet(p.data(), p.size());
    fed += ble::kMaxSamplesPerPacket;
  }
  ASSERT_TRUE(cal->done());
  ASSERT_EQ(cal->session()->state(), SessionState::done);
  cal->print_summary("done");
  EXPECT_EQ(cal->exit_status(0), 0) << out.str() << err.str();
  // Every captured sample is kept for the table: 2 s at 100 Hz, both ends.
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(cal->kept_samples(k),
              cal->session()->captures()[static_cast<std::size_t>(k)].raw.count);
    EXPECT_EQ(cal->kept_samples(k), 201u);
  }
  const std::string text = out.str();
  EXPECT_HAS(text, "BEFORE calibration (raw, g)");
  EXPECT_HAS(text, "AFTER calibration (g, gram-schmidt)");
  EXPECT_HAS(text, "pose +X up  n = 201");
  EXPECT_HAS(text, "3 u_A");
  EXPECT_HAS(text, "saved accelerometer calibration to " + o.output);
  auto file = load_calibration(o.output);
  ASSERT_TRUE(file.ok()) << file.error().message;
  ASSERT_TRUE(file->accelerometer.has_value());
  EXPECT_EIGEN_NEAR(file->accelerometer->cal.S, cal->session()->result()->calibration.S, 1e-12);
  EXPECT_EQ(file->accelerometer->input_unit, "g");
  // The report hook: the recording and the capture intervals with their labels.
  const LiveReportInput in = cal->report_input();
  ASSERT_NE(in.recording, nullptr);
  EXPECT_EQ(in.recording->size(), cal->samples());
  EXPECT_LE(cal->samples(), fed);
  ASSERT_EQ(in.captures.size(), 3u);
  EXPECT_EQ(in.captures[0].label, "+X up");
  EXPECT_EQ(in.captures[2].label, "+Z up");
  EXPECT_NEAR(in.captures[1].t_end_s - in.captures[1].t_begin_s, 2.0, 1e-6);
  ASSERT_NE(in.table, nullptr);
  EXPECT_EQ(in.table->poses.size(), 3u);
  ASSERT_NE(in.blocks, nullptr);
  EXPECT_TRUE(in.blocks->accelerometer.has_value());
}

TEST(BleCalibrate, SamplesLostMidCaptureRestartItAndSaySo) {
  // 12 samples lost 1.5 s into +X up (its capture began about 0.85 s in).
  const std::size_t gap = (5 + 2) * 100 + 150;
  const auto packets = packets_of(kGramSchmidt, 7, gap, gap + 12);
  std::ostringstream out, err;
  auto cal = make(options(tmp("gap.json")), out, err);
  ASSERT_TRUE(cal);
  for (const auto& p : packets) {
    if (cal->done()) break;
    cal->on_packet(p.data(), p.size());
  }
  cal->refresh();
  EXPECT_HAS(out.str(), "REJECTED (capture interrupted): capture interrupted: +X up after 0.");
  EXPECT_HAS(out.str(), "(12 samples lost): capturing it again once still");
  ASSERT_EQ(cal->session()->state(), SessionState::done) << out.str();
  // The +X capture is made of samples after the gap only.
  EXPECT_GT(cal->session()->captures()[0].t_begin_s, 1.0 + (gap + 12) / kRate);
}

TEST(BleCalibrate, KeysRedoCancelCaptureNowAndQuit) {
  const auto packets = packets_of(kGramSchmidt, 9);
  std::ostringstream out, err;
  auto cal = make(options(tmp("keys.json")), out, err);
  ASSERT_TRUE(cal);
  cal->on_key('r');  // before any packet
  std::size_t k = 0;
  auto feed_until = [&](double t_s) {
    const std::size_t end = static_cast<std::size_t>(t_s * kRate) / ble::kMaxSamplesPerPacket;
    for (; k < end && k < packets.size(); ++k) cal->on_packet(packets[k].data(), packets[k].size());
  };
  feed_until(8.5);  // capturing +X up for about 0.5 s
  ASSERT_EQ(cal->session()->state(), SessionState::capturing);
  cal->on_key('c');
  EXPECT_EQ(cal->session()->state(), SessionState::waiting);
  cal->on_key('r');  // nothing captured yet
  feed_until(9.8);
  ASSERT_EQ(cal->session()->state(), SessionState::capturing);
  cal->on_key(' ');  // captured now, short
  EXPECT_TRUE(cal->session()->is_captured(0));
  EXPECT_TRUE(cal->session()->captures()[0].manual);
  EXPECT_EQ(cal->kept_samples(0), cal->session()->captures()[0].raw.count);
  cal->on_key('r');  // redo it
  EXPECT_FALSE(cal->session()->is_captured(0));
  EXPECT_EQ(cal->kept_samples(0), 0u);
  cal->on_key('q');
  EXPECT_TRUE(cal->done());
  EXPECT_EQ(cal->session()->state(), SessionState::cancelled);
  cal->print_summary("quit");
  EXPECT_EQ(cal->exit_status(0), 1);
  const std::string text = out.str();
  EXPECT_HAS(text, "key r: no samples yet");
  EXPECT_HAS(text, "capture interrupted: +X up after 0.");
  EXPECT_HAS(text, "(cancelled with the c key)");
  EXPECT_HAS(text, "key r: no pose captured yet, nothing to redo");
  EXPECT_HAS(text, "captured +X up (pose 1 of 3) (manual)");
  EXPECT_HAS(text, "key r: redo +X up: place it again");
  EXPECT_HAS(text, "quit: 0 of 3 poses captured; nothing saved to " + tmp("keys.json"));
  std::ifstream f(tmp("keys.json"));
  EXPECT_FALSE(f.good());
}

TEST(BleStream, APacketIsDecodedCalibratedAndMonitoredWithoutAllocating) {
  // `imucal-ble stream --calibration cal.json --record rec.csv`: the per-packet path
  // of the reader applies both triads' calibrations (StreamApplier) and feeds the
  // pose monitor.
  const auto packets = packets_of(kGramSchmidt, 13);
  CalibrationFile file;
  TriadCalibration a;
  a.S << 1.01, 0.002, 0.0, 0.0, 0.99, -0.003, 0.001, 0.0, 1.005;
  a.b = Vec3(0.007, -0.015, 0.025);
  file.accelerometer = CalibrationBlock(a, 1.0, "test");
  TriadCalibration g;
  g.b = Vec3(0.2, -0.1, 0.04);
  file.gyroscope = CalibrationBlock(g, 1.0, "test");
  ASSERT_TRUE(save_calibration_json(tmp("stream-cal.json"), file).ok());
  SessionOptions o;
  o.calibration_path = tmp("stream-cal.json");
  o.record_path = tmp("stream.csv");
  o.status_interval_s = 0.0;
  std::ostringstream out, err;
  auto s = Session::create(o, out, err);
  ASSERT_TRUE(s.ok()) << s.error().message;
  Session& ses = **s;
  ses.on_packet(packets[0].data(), packets[0].size());
  std::size_t allocations = 0;
  {
    test::CountAllocations count;
    for (std::size_t k = 1; k < 60; ++k) ses.on_packet(packets[k].data(), packets[k].size());
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(ses.samples(), 60u * ble::kMaxSamplesPerPacket);
  EXPECT_TRUE(err.str().empty()) << err.str();
}

TEST(BleCalibrate, OptionsOutOfRangeAreNamed) {
  std::ostringstream out, err;
  CalibrateOptions o = options(tmp("opt.json"));
  o.still_s = 0.0;
  auto s = LiveCalibration::create(o, out, err);
  ASSERT_FALSE(s.ok());
  EXPECT_HAS(s.error().message, "--still-s: 0 is out of range");
  o = options(tmp("opt.json"));
  o.tolerance_deg = 60.0;
  s = LiveCalibration::create(o, out, err);
  ASSERT_FALSE(s.ok());
  EXPECT_HAS(s.error().message, "--tolerance-deg: 60 is out of range (0, 45] degrees");
  o = options(tmp("opt.json"));
  o.method = "seven-position";
  s = LiveCalibration::create(o, out, err);
  ASSERT_FALSE(s.ok());
  EXPECT_HAS(s.error().message, "--method: ");
  o = options(tmp("same.csv"));
  o.record_path = tmp("same.csv");
  s = LiveCalibration::create(o, out, err);
  ASSERT_FALSE(s.ok());
  EXPECT_HAS(s.error().message, "is the same file as --record");
}

}  // namespace
}  // namespace imucal::ble_app
