// The wire format of examples/ble: layout, scale factors, sequence gaps,
// timestamp wrap-around and the rejection of malformed packets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "alloc_counter.hpp"
#include "imucal/sim.hpp"
#include "imucal_ble/cobs.hpp"
#include "imucal_ble/protocol.hpp"
#include "test_util.hpp"

namespace imucal::ble {
namespace {

// n samples at t0 + i * dt (µs, wrapping), with distinct register values.
std::vector<RawSample> ramp(std::size_t n, std::uint32_t t0, std::uint32_t dt, int base = 0) {
  std::vector<RawSample> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    v[i].t_us = t0 + static_cast<std::uint32_t>(i) * dt;
    const int k = base + static_cast<int>(i);
    v[i].accel = {static_cast<std::int16_t>(100 + k), static_cast<std::int16_t>(-200 - k),
                  static_cast<std::int16_t>(16384 - k)};
    v[i].gyro = {static_cast<std::int16_t>(3 * k), static_cast<std::int16_t>(-5 * k),
                 static_cast<std::int16_t>(7)};
    v[i].temp = static_cast<std::int16_t>(-1000 + k);
  }
  return v;
}

std::vector<std::uint8_t> packet(std::uint16_t seq, const std::vector<RawSample>& s,
                                 std::uint8_t flags = 0, AccelRange ar = AccelRange::g2,
                                 GyroRange gr = GyroRange::dps250) {
  PacketHeader h;
  h.seq = seq;
  h.flags = flags;
  h.accel_range = ar;
  h.gyro_range = gr;
  auto p = encode_packet(h, s);
  EXPECT_TRUE(p.ok()) << p.error().message;
  return p.ok() ? *p : std::vector<std::uint8_t>{};
}

Status feed(PacketDecoder& d, const std::vector<std::uint8_t>& p, DecodedPacket& out) {
  return d.decode(p.data(), p.size(), out);
}

TEST(BleProtocol, ScaleFactorsAreTheDatasheetSensitivities) {
  EXPECT_EQ(accel_lsb_per_g(AccelRange::g2), 16384.0);
  EXPECT_EQ(accel_lsb_per_g(AccelRange::g4), 8192.0);
  EXPECT_EQ(accel_lsb_per_g(AccelRange::g8), 4096.0);
  EXPECT_EQ(accel_lsb_per_g(AccelRange::g16), 2048.0);
  EXPECT_EQ(gyro_lsb_per_dps(GyroRange::dps250), 131.0);
  EXPECT_EQ(gyro_lsb_per_dps(GyroRange::dps500), 65.5);
  EXPECT_EQ(gyro_lsb_per_dps(GyroRange::dps1000), 32.8);
  EXPECT_EQ(gyro_lsb_per_dps(GyroRange::dps2000), 16.4);
  EXPECT_DOUBLE_EQ(temperature_C(0), 36.53);
  EXPECT_DOUBLE_EQ(temperature_C(340), 37.53);
  EXPECT_DOUBLE_EQ(temperature_C(-3400), 26.53);
  EXPECT_EQ(kMaxPacketSize, 242u);  // fits the 244-byte payload of a 247-byte ATT MTU
}

// The worked example of PROTOCOL.md, written out byte by byte (not by the encoder).
TEST(BleProtocol, DecodesTheDocumentedExampleBytes) {
  const std::vector<std::uint8_t> bytes = {
      0x01, 0x01, 0x34, 0x12, 0x00, 0x00, 0x01, 0x00,  // header
      0x40, 0x42, 0x0F, 0x00,                          // t = 1000000 us
      0x00, 0x40, 0x00, 0xC0, 0x00, 0x20,              // accel 16384, -16384, 8192
      0x83, 0x00, 0xFA, 0xFE, 0x00, 0x00,              // gyro 131, -262, 0
      0xAC, 0xFE};                                     // temp -340
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, bytes, p).ok());
  EXPECT_EQ(p.seq, 0x1234);
  EXPECT_EQ(p.flags, kFlagStreamStart);
  ASSERT_EQ(p.count, 1u);
  const DecodedSample& s = p.samples[0];
  EXPECT_EQ(s.index, 0x1234u);
  EXPECT_EQ(s.t_us, 1000000);
  EXPECT_DOUBLE_EQ(s.sample.t_s, 1.0);
  EXPECT_EIGEN_NEAR(s.sample.accel, Vec3(1.0, -1.0, 0.5), 0.0);
  ASSERT_TRUE(s.sample.gyro.has_value());
  EXPECT_EIGEN_NEAR(*s.sample.gyro, Vec3(1.0, -2.0, 0.0), 0.0);
  ASSERT_TRUE(s.sample.temp_C.has_value());
  EXPECT_DOUBLE_EQ(*s.sample.temp_C, 35.53);
  // and the encoder writes exactly these bytes
  RawSample r;
  r.t_us = 1000000;
  r.accel = {16384, -16384, 8192};
  r.gyro = {131, -262, 0};
  r.temp = -340;
  EXPECT_EQ(packet(0x1234, {r}, kFlagStreamStart), bytes);
}

// Every full-scale combination: simulated physical values -> counts -> packet -> values.
TEST(BleProtocol, RoundTripsEveryFullScaleSetting) {
  SimSensor sensor;
  sensor.accel_noise_density = 0.01;  // g/sqrt(Hz): spread the values over many counts
  sensor.gyro_noise_density = 0.5;
  sensor.with_temp = true;
  sensor.temp_C = 31.0;
  SimOptions so;
  so.rate_hz = 200.0;
  auto sim = simulate(sensor, six_position_poses(0.05, 2.0), so);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  const Recording& rec = sim->recording;
  for (int a = 0; a < 4; ++a) {
    for (int g = 0; g < 4; ++g) {
      const auto ar = static_cast<AccelRange>(a);
      const auto gr = static_cast<GyroRange>(g);
      PacketDecoder d;
      std::size_t i = 0;
      std::uint16_t seq = 0;
      while (i < rec.size()) {
        std::vector<RawSample> raw;
        std::vector<std::size_t> src;
        for (; i < rec.size() && raw.size() < kMaxSamplesPerPacket; ++i) {
          const auto t_us = static_cast<std::uint32_t>(std::llround(rec.t_s[i] * 1e6));
          raw.push_back(quantize_sample(rec.sample(i), t_us, ar, gr));
          src.push_back(i);
        }
        DecodedPacket p;
        const auto bytes = packet(seq, raw, seq == 0 ? kFlagStreamStart : 0, ar, gr);
        ASSERT_EQ(bytes.size(), kHeaderSize + raw.size() * kSampleSize);
        ASSERT_TRUE(feed(d, bytes, p).ok());
        ASSERT_EQ(p.count, raw.size());
        EXPECT_EQ(p.lost_before, 0u);
        EXPECT_EQ(p.accel_range, ar);
        EXPECT_EQ(p.gyro_range, gr);
        for (std::size_t k = 0; k < p.count; ++k) {
          const DecodedSample& s = p.samples[k];
          const Sample truth = rec.sample(src[k]);
          EXPECT_EQ(s.raw.accel, raw[k].accel);
          EXPECT_EQ(s.raw.gyro, raw[k].gyro);
          EXPECT_EQ(s.raw.temp, raw[k].temp);
          EXPECT_EQ(s.index, src[k]);
          EXPECT_NEAR(s.sample.t_s, truth.t_s, 0.5e-6);
          // within half a count of the truth (none saturates: |a| < 2 g, |w| < 250 dps)
          EXPECT_EIGEN_NEAR(s.sample.accel, truth.accel, 0.5 / accel_lsb_per_g(ar) + 1e-12);
          EXPECT_EIGEN_NEAR(*s.sample.gyro, *truth.gyro, 0.5 / gyro_lsb_per_dps(gr) + 1e-12);
          EXPECT_NEAR(*s.sample.temp_C, 31.0, 0.5 / 340.0 + 1e-12);
          // the decoder applies exactly the register scale
          for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(s.sample.accel[c], raw[k].accel[c] / accel_lsb_per_g(ar));
            EXPECT_EQ((*s.sample.gyro)[c], raw[k].gyro[c] / gyro_lsb_per_dps(gr));
          }
        }
        seq = static_cast<std::uint16_t>(seq + raw.size());
      }
      EXPECT_EQ(d.stats().samples, rec.size());
      EXPECT_EQ(d.stats().rejected(), 0u);
    }
  }
}

TEST(BleProtocol, QuantizeSaturatesLikeTheSensor) {
  Sample s;
  s.accel = Vec3(2.5, -2.5, 1.0);
  s.gyro = Vec3(300.0, -300.0, 1.0);
  const RawSample r = quantize_sample(s, 5, AccelRange::g2, GyroRange::dps250);
  EXPECT_EQ(r.accel[0], 32767);
  EXPECT_EQ(r.accel[1], -32768);
  EXPECT_EQ(r.accel[2], 16384);
  EXPECT_EQ(r.gyro[0], 32767);
  EXPECT_EQ(r.gyro[1], -32768);
  EXPECT_EQ(r.gyro[2], 131);
  EXPECT_EQ(r.t_us, 5u);
}

TEST(BleProtocol, EncoderRefusesBadInput) {
  PacketHeader h;
  EXPECT_FALSE(encode_packet(h, {}).ok());
  EXPECT_FALSE(encode_packet(h, ramp(14, 0, 1000)).ok());
  EXPECT_TRUE(encode_packet(h, ramp(13, 0, 1000)).ok());
  h.accel_range = static_cast<AccelRange>(4);
  auto r = encode_packet(h, ramp(1, 0, 1000));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("full-scale"), std::string::npos);
}

TEST(BleProtocol, SequenceGapIsReportedAsLostSamples) {
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, packet(0, ramp(3, 0, 1000), kFlagStreamStart), p).ok());
  EXPECT_EQ(p.lost_before, 0u);
  ASSERT_TRUE(feed(d, packet(3, ramp(3, 3000, 1000)), p).ok());
  EXPECT_EQ(p.lost_before, 0u);
  // samples 6..10 never arrive
  ASSERT_TRUE(feed(d, packet(11, ramp(3, 11000, 1000)), p).ok());
  EXPECT_EQ(p.lost_before, 5u);
  EXPECT_EQ(p.expected_seq, 6);
  EXPECT_EQ(p.samples[0].index, 11u);
  EXPECT_EQ(d.stats().lost_samples, 5u);
  EXPECT_EQ(d.stats().gaps, 1u);
  EXPECT_EQ(d.stats().samples, 9u);
}

TEST(BleProtocol, SequenceWrapsWithoutLoss) {
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, packet(65533, ramp(3, 0, 1000)), p).ok());
  ASSERT_TRUE(feed(d, packet(0, ramp(3, 3000, 1000)), p).ok());
  EXPECT_EQ(p.lost_before, 0u);
  EXPECT_EQ(p.samples[0].index, 65536u);
  ASSERT_TRUE(feed(d, packet(5, ramp(2, 8000, 1000)), p).ok());  // 2 lost across the wrap
  EXPECT_EQ(p.lost_before, 2u);
  EXPECT_EQ(p.samples[1].index, 65542u);
}

TEST(BleProtocol, LongDropoutIsResolvedByTheClock) {
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, packet(0, ramp(10, 0, 1000)), p).ok());
  EXPECT_DOUBLE_EQ(d.sample_period_us(), 1000.0);
  // 70000 samples (70 s at 1 kHz) lost: the 16-bit counter moved by 70000 mod 65536
  const std::uint32_t lost = 70000;
  const auto seq = static_cast<std::uint16_t>(10 + lost);
  ASSERT_TRUE(feed(d, packet(seq, ramp(3, (10 + lost) * 1000, 1000)), p).ok());
  EXPECT_EQ(p.lost_before, lost);
  EXPECT_EQ(p.samples[0].index, 10u + lost);
  EXPECT_EQ(d.stats().lost_samples, lost);
}

// Issue 14 item 16: a board that skipped its counter. The device clock runs on without a
// gap, so the sequence jump is a counter fault, not lost samples; a jump of a few samples
// less than 65536 (the counter stepping back by one, repeated) once made 1.3 million
// "lost" samples of a 3 s run.
TEST(BleProtocol, SequenceJumpTheClockContradictsIsACounterFault) {
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, packet(0, ramp(3, 0, 1000), kFlagStreamStart), p).ok());
  ASSERT_TRUE(feed(d, packet(3, ramp(3, 3000, 1000)), p).ok());
  // The counter jumps by 20000, the clock shows the next sample one period later.
  ASSERT_TRUE(feed(d, packet(20006, ramp(3, 6000, 1000)), p).ok());
  EXPECT_TRUE(p.counter_fault);
  EXPECT_EQ(p.lost_before, 0u);
  EXPECT_EQ(p.counter_claimed_lost, 20000u);
  EXPECT_EQ(p.expected_seq, 6);
  EXPECT_EQ(p.samples[0].index, 6u);  // the index follows the clock
  // The counter is resynchronised: the next packet continues from the new number.
  ASSERT_TRUE(feed(d, packet(20009, ramp(3, 9000, 1000)), p).ok());
  EXPECT_FALSE(p.counter_fault);
  EXPECT_EQ(p.lost_before, 0u);
  EXPECT_EQ(p.samples[0].index, 9u);
  // The counter steps back by one (65535 "lost" at face value), 20 times in about 3 s at 1 kHz.
  std::uint16_t seq = 20012;
  std::uint32_t t = 12000;
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(feed(d, packet(static_cast<std::uint16_t>(seq - 1), ramp(3, t, 1000)), p).ok());
    EXPECT_TRUE(p.counter_fault) << k;
    EXPECT_EQ(p.lost_before, 0u) << k;
    EXPECT_EQ(p.counter_claimed_lost, 65535u) << k;
    seq = static_cast<std::uint16_t>(seq - 1 + 3);
    t += 3000;
    for (int j = 0; j < 50; ++j, seq = static_cast<std::uint16_t>(seq + 3), t += 3000)
      ASSERT_TRUE(feed(d, packet(seq, ramp(3, t, 1000)), p).ok());
  }
  EXPECT_EQ(d.stats().lost_samples, 0u);
  EXPECT_EQ(d.stats().gaps, 0u);
  EXPECT_EQ(d.stats().counter_faults, 21u);
  EXPECT_EQ(d.stats().counter_claimed_lost, 20000u + 20u * 65535u);
  EXPECT_EQ(d.stats().samples, 4u * 3u + 20u * 51u * 3u);
  EXPECT_GE(static_cast<double>(t) * 1e-6, 2.5);  // a run of about 3 s
  EXPECT_DOUBLE_EQ(d.sample_period_us(), 1000.0);
}

// A real loss the counter under-states is counted from the clock; a real loss it states
// within the tolerance is no fault, and a contiguous counter is taken as it is.
TEST(BleProtocol, CounterGapIsCheckedAgainstTheClockBothWays) {
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, packet(0, ramp(10, 0, 1000)), p).ok());
  // 100 samples lost by the clock (the first arrives 101 periods after the last), the
  // counter claims 5: a counter fault, 100 lost.
  ASSERT_TRUE(feed(d, packet(15, ramp(3, 9000 + 101000, 1000)), p).ok());
  EXPECT_TRUE(p.counter_fault);
  EXPECT_EQ(p.lost_before, 100u);
  EXPECT_EQ(p.counter_claimed_lost, 5u);
  EXPECT_EQ(p.samples[0].index, 110u);
  EXPECT_EQ(d.stats().lost_samples, 100u);
  EXPECT_EQ(d.stats().gaps, 1u);
  // 400 lost by both, with 1 % jitter on the clock (4 samples, within 2 + 5 %): no fault.
  ASSERT_TRUE(feed(d, packet(18 + 400, ramp(3, 112000 + 405000, 1000)), p).ok());
  EXPECT_FALSE(p.counter_fault);
  EXPECT_EQ(p.lost_before, 400u);
  EXPECT_EQ(d.stats().counter_faults, 1u);
  // A jump of 3 samples where the clock shows 10 is beyond 2 + 5 % of 10: a fault.
  ASSERT_TRUE(feed(d, packet(421 + 3, ramp(3, 519000 + 11000, 1000)), p).ok());
  EXPECT_TRUE(p.counter_fault);
  EXPECT_EQ(p.lost_before, 10u);
  EXPECT_EQ(p.counter_claimed_lost, 3u);
}

TEST(BleProtocol, TimestampWrapAroundIsUnwrapped) {
  PacketDecoder d;
  DecodedPacket p;
  const std::uint32_t t0 = 0xFFFFFFFFu - 4500;  // wraps between samples 4 and 5
  std::int64_t expect_t = t0;
  std::uint16_t seq = 0;
  for (int k = 0; k < 4; ++k) {
    const auto s = ramp(3, t0 + static_cast<std::uint32_t>(3000 * k), 1000);
    ASSERT_TRUE(feed(d, packet(seq, s), p).ok());
    for (std::size_t i = 0; i < p.count; ++i, expect_t += 1000) {
      EXPECT_EQ(p.samples[i].t_us, expect_t);
      EXPECT_DOUBLE_EQ(p.samples[i].sample.t_s, static_cast<double>(expect_t) * 1e-6);
    }
    seq = static_cast<std::uint16_t>(seq + 3);
  }
  EXPECT_EQ(d.stats().timestamp_wraps, 1u);
  EXPECT_EQ(d.stats().lost_samples, 0u);
  // a wrap exactly at a packet boundary
  PacketDecoder d2;
  ASSERT_TRUE(feed(d2, packet(0, ramp(2, 0xFFFFFFFFu - 1999, 1000)), p).ok());
  ASSERT_TRUE(feed(d2, packet(2, ramp(2, 1, 1000)), p).ok());
  EXPECT_EQ(p.samples[0].t_us, std::int64_t{0xFFFFFFFF} + 2);
  EXPECT_EQ(d2.stats().timestamp_wraps, 1u);
}

TEST(BleProtocol, StreamStartContinuesIndexAndTimeWithoutLoss) {
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, packet(100, ramp(3, 50000, 1000), kFlagStreamStart), p).ok());
  EXPECT_FALSE(p.restarted);  // the first packet is no restart
  // the board reboots: sequence and clock start again from 0
  ASSERT_TRUE(feed(d, packet(0, ramp(3, 10, 1000), kFlagStreamStart), p).ok());
  EXPECT_TRUE(p.restarted);
  EXPECT_EQ(p.lost_before, 0u);
  EXPECT_EQ(p.samples[0].index, 103u);
  EXPECT_EQ(p.samples[0].t_us, 52000 + 1000);  // one period after the last sample
  EXPECT_EQ(p.samples[2].t_us, 55000);
  EXPECT_EQ(d.stats().restarts, 1u);
  EXPECT_EQ(d.stats().lost_samples, 0u);
  ASSERT_TRUE(feed(d, packet(3, ramp(1, 3010, 1000)), p).ok());
  EXPECT_EQ(p.lost_before, 0u);
  EXPECT_EQ(p.samples[0].index, 106u);
}

// Each malformed packet is rejected, counted by kind, named in the message,
// and its samples show up as lost in the next good packet.
TEST(BleProtocol, RejectsMalformedPacketsAndCountsThem) {
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, packet(0, ramp(3, 0, 1000)), p).ok());
  struct Case {
    std::vector<std::uint8_t> bytes;
    DecodeErrorKind kind;
    const char* text;
  };
  auto good = packet(3, ramp(3, 3000, 1000));
  std::vector<Case> cases;
  cases.push_back({{}, DecodeErrorKind::truncated, "empty packet"});
  cases.push_back({std::vector<std::uint8_t>(good.begin(), good.begin() + 5),
                   DecodeErrorKind::truncated, "8-byte header"});
  cases.push_back({std::vector<std::uint8_t>(good.begin(), good.end() - 1),
                   DecodeErrorKind::truncated, "announces 3 samples (62 bytes)"});
  auto longer = good;
  longer.push_back(0);
  cases.push_back({longer, DecodeErrorKind::oversized, "1 bytes after the 3 announced samples"});
  cases.push_back({std::vector<std::uint8_t>(300, 1), DecodeErrorKind::oversized,
                   "largest packet (242 bytes)"});
  auto v2 = good;
  v2[0] = 2;
  cases.push_back({v2, DecodeErrorKind::wrong_version, "format version 2"});
  auto scale = good;
  scale[4] = 4;
  cases.push_back({scale, DecodeErrorKind::bad_scale, "accelerometer full-scale code 4"});
  scale = good;
  scale[5] = 9;
  cases.push_back({scale, DecodeErrorKind::bad_scale, "gyroscope full-scale code 9"});
  auto count = good;
  count[6] = 0;
  cases.push_back({count, DecodeErrorKind::bad_count, "sample count 0"});
  count[6] = 14;
  cases.push_back({count, DecodeErrorKind::bad_count, "sample count 14"});
  cases.push_back({packet(0, ramp(3, 0, 1000)), DecodeErrorKind::out_of_order,
                   "not after the last accepted sample"});  // a repeated packet
  auto backwards = ramp(3, 3000, 1000);
  backwards[2].t_us = 3500;
  cases.push_back({packet(3, backwards), DecodeErrorKind::out_of_order, "sample 2 at device time"});
  std::uint64_t received = 1;
  for (const Case& c : cases) {
    const auto before = d.stats().count(c.kind);
    Status st = feed(d, c.bytes, p);
    ++received;
    ASSERT_FALSE(st.ok()) << c.text;
    EXPECT_EQ(st.error().code, ErrorCode::parse);
    const std::string& m = st.error().message;
    EXPECT_NE(m.find("packet " + std::to_string(received) + " (" + std::to_string(c.bytes.size()) +
                     " bytes)"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find(to_string(c.kind)), std::string::npos) << m;
    EXPECT_NE(m.find(c.text), std::string::npos) << m;
    EXPECT_EQ(d.stats().count(c.kind), before + 1) << m;
  }
  EXPECT_EQ(d.stats().received, received);
  EXPECT_EQ(d.stats().rejected(), cases.size());
  EXPECT_EQ(d.stats().accepted, 1u);
  // the sequence survived: packet 3..5 was never accepted, so 6.. reports 3 lost
  ASSERT_TRUE(feed(d, packet(6, ramp(3, 6000, 1000)), p).ok());
  EXPECT_EQ(p.lost_before, 3u);
  EXPECT_EQ(d.stats().lost_samples, 3u);
}

TEST(BleProtocol, ResynchronisesAfterAClockThatJumpedBack) {
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(feed(d, packet(500, ramp(3, 900000, 1000)), p).ok());
  // the board rebooted without setting the stream-start flag: its clock restarted
  EXPECT_FALSE(feed(d, packet(0, ramp(3, 100, 1000)), p).ok());
  EXPECT_FALSE(feed(d, packet(3, ramp(3, 3100, 1000)), p).ok());
  ASSERT_TRUE(feed(d, packet(6, ramp(3, 6100, 1000)), p).ok());  // the third: taken as a start
  EXPECT_TRUE(p.restarted);
  EXPECT_EQ(p.lost_before, 0u);
  EXPECT_EQ(p.samples[0].index, 503u);
  EXPECT_GT(p.samples[0].t_us, 902000);
  EXPECT_EQ(d.stats().count(DecodeErrorKind::out_of_order), 2u);
  EXPECT_EQ(d.stats().restarts, 1u);
  ASSERT_TRUE(feed(d, packet(9, ramp(3, 9100, 1000)), p).ok());  // and the stream goes on
  EXPECT_EQ(p.lost_before, 0u);
  EXPECT_EQ(p.samples[0].index, 506u);
}

TEST(BleProtocol, DecodingAValidPacketDoesNotAllocate) {
  PacketDecoder d;
  DecodedPacket p;
  const auto a = packet(0, ramp(13, 0, 1000));
  const auto b = packet(13, ramp(13, 13000, 1000));
  const auto frame = encode_serial_frame(packet(26, ramp(13, 26000, 1000)));
  test::CountAllocations count;
  ASSERT_TRUE(d.decode(a.data(), a.size(), p).ok());
  ASSERT_TRUE(d.decode(b.data(), b.size(), p).ok());
  ASSERT_TRUE(d.decode_serial_frame(frame.data(), frame.size() - 1, p).ok());
  EXPECT_EQ(count.count(), 0u);
}

TEST(BleProtocol, Crc16CheckValue) {
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc16_ccitt(check, sizeof check), 0x29B1);
}

TEST(BleProtocol, SerialFrameRoundTripAndCorruption) {
  const auto pk = packet(7, ramp(4, 100, 2000), kFlagStreamStart);
  auto frame = encode_serial_frame(pk);
  ASSERT_EQ(frame.back(), 0);
  for (std::size_t i = 0; i + 1 < frame.size(); ++i) ASSERT_NE(frame[i], 0) << i;
  PacketDecoder d;
  DecodedPacket p;
  ASSERT_TRUE(d.decode_serial_frame(frame.data(), frame.size() - 1, p).ok());
  EXPECT_EQ(p.seq, 7);
  EXPECT_EQ(p.count, 4u);
  // one bit flipped in the payload: CRC mismatch
  std::vector<std::uint8_t> raw = pk;
  raw[9] ^= 0x10;
  const std::uint16_t crc = crc16_ccitt(pk.data(), pk.size());
  raw.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  raw.push_back(static_cast<std::uint8_t>(crc >> 8));
  const std::vector<std::uint8_t> bad = cobs_encode(raw);
  Status st = d.decode_serial_frame(bad.data(), bad.size(), p);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("CRC mismatch"), std::string::npos) << st.error().message;
  EXPECT_EQ(d.stats().count(DecodeErrorKind::bad_crc), 1u);
  // a code byte pointing past the end: not a COBS frame
  const std::uint8_t broken[] = {0x09, 0x01, 0x02};
  st = d.decode_serial_frame(broken, sizeof broken, p);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("bad COBS frame"), std::string::npos) << st.error().message;
  EXPECT_EQ(d.stats().count(DecodeErrorKind::bad_frame), 1u);
  EXPECT_EQ(d.stats().received, 3u);
}

}  // namespace
}  // namespace imucal::ble
