// Fuzzing the decoder: random and mutated packets and serial byte streams never
// crash it, every packet is either accepted or counted as rejected, and what is
// accepted is consistent with the bytes given.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

#include "imucal_ble/cobs.hpp"
#include "imucal_ble/protocol.hpp"

namespace imucal::ble {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::size_t iterations() {
  if (const char* e = std::getenv("IMUCAL_BLE_FUZZ_ITERATIONS"); e && *e)
    return static_cast<std::size_t>(std::strtoull(e, nullptr, 10));
  return 100000;
}

// A valid packet continuing a stream (mostly), sometimes with a gap.
Bytes valid_packet(std::mt19937_64& rng, std::uint16_t& seq, std::uint32_t& t) {
  PacketHeader h;
  h.seq = seq;
  h.accel_range = static_cast<AccelRange>(rng() % 4);
  h.gyro_range = static_cast<GyroRange>(rng() % 4);
  h.flags = (rng() % 50 == 0) ? kFlagStreamStart : 0;
  std::vector<RawSample> s(1 + rng() % kMaxSamplesPerPacket);
  for (auto& r : s) {
    t += 1 + static_cast<std::uint32_t>(rng() % 5000);
    r.t_us = t;
    for (auto& a : r.accel) a = static_cast<std::int16_t>(rng());
    for (auto& g : r.gyro) g = static_cast<std::int16_t>(rng());
    r.temp = static_cast<std::int16_t>(rng());
  }
  if (rng() % 20 == 0) t += static_cast<std::uint32_t>(rng());  // long pause, maybe a wrap
  seq = static_cast<std::uint16_t>(seq + s.size() + (rng() % 10 == 0 ? rng() % 100 : 0));
  return *encode_packet(h, s);
}

void mutate(std::mt19937_64& rng, Bytes& p) {
  switch (rng() % 6) {
    case 0:  // flip bits
      for (int k = 0, n = 1 + static_cast<int>(rng() % 4); k < n && !p.empty(); ++k)
        p[rng() % p.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
      break;
    case 1:  // truncate
      p.resize(rng() % (p.size() + 1));
      break;
    case 2:  // extend
      for (int k = 0, n = 1 + static_cast<int>(rng() % 40); k < n; ++k)
        p.push_back(static_cast<std::uint8_t>(rng()));
      break;
    case 3:  // overwrite a header byte
      if (!p.empty())
        p[rng() % std::min<std::size_t>(p.size(), kHeaderSize)] = static_cast<std::uint8_t>(rng());
      break;
    case 4:  // pure noise
      p.assign(rng() % 300, 0);
      for (auto& b : p) b = static_cast<std::uint8_t>(rng());
      break;
    default:  // leave valid
      break;
  }
}

TEST(BleFuzz, MutatedPacketsAreAcceptedConsistentlyOrCountedAsRejected) {
  std::mt19937_64 rng(20240607);
  PacketDecoder d;
  DecodedPacket p;
  std::uint16_t seq = 0;
  std::uint32_t t = 0;
  std::uint64_t ok = 0, bad = 0, samples = 0, lost = 0;
  std::uint64_t next_index = 0;
  bool have_index = false;
  std::int64_t last_t = 0;
  const std::size_t n = iterations();
  for (std::size_t it = 0; it < n; ++it) {
    Bytes pk = valid_packet(rng, seq, t);
    mutate(rng, pk);
    const Status st = d.decode(pk.data(), pk.size(), p);
    if (!st.ok()) {
      ++bad;
      ASSERT_EQ(st.error().code, ErrorCode::parse);
      ASSERT_EQ(st.error().message.rfind("packet ", 0), 0u) << st.error().message;
      continue;
    }
    ++ok;
    ASSERT_GE(p.count, 1u);
    ASSERT_LE(p.count, kMaxSamplesPerPacket);
    ASSERT_EQ(pk.size(), kHeaderSize + p.count * kSampleSize);
    ASSERT_EQ(pk[0], kProtocolVersion);
    // indices are contiguous after the reported loss; time strictly increases
    if (have_index) {
      ASSERT_EQ(p.samples[0].index, next_index + p.lost_before);
      ASSERT_GT(p.samples[0].t_us, last_t);
    }
    for (std::size_t i = 1; i < p.count; ++i) {
      ASSERT_EQ(p.samples[i].index, p.samples[i - 1].index + 1);
      ASSERT_GT(p.samples[i].t_us, p.samples[i - 1].t_us);
    }
    for (std::size_t i = 0; i < p.count; ++i) {
      const std::uint8_t* b = pk.data() + kHeaderSize + i * kSampleSize;
      ASSERT_EQ(p.samples[i].raw.t_us,
                static_cast<std::uint32_t>(b[0] | b[1] << 8 | b[2] << 16 |
                                           static_cast<std::uint32_t>(b[3]) << 24));
      ASSERT_EQ(p.samples[i].raw.temp, static_cast<std::int16_t>(b[16] | b[17] << 8));
    }
    next_index = p.samples[p.count - 1].index + 1;
    last_t = p.samples[p.count - 1].t_us;
    have_index = true;
    samples += p.count;
    lost += p.lost_before;
  }
  const DecoderStats& s = d.stats();
  EXPECT_EQ(s.received, n);
  EXPECT_EQ(s.accepted, ok);
  EXPECT_EQ(s.rejected(), bad);
  EXPECT_EQ(s.samples, samples);
  EXPECT_EQ(s.lost_samples, lost);
  // the mutations hit every kind a packet can have (serial-only kinds aside)
  for (int k = 0; k <= static_cast<int>(DecodeErrorKind::out_of_order); ++k)
    EXPECT_GT(s.count(static_cast<DecodeErrorKind>(k)), 0u)
        << to_string(static_cast<DecodeErrorKind>(k));
  EXPECT_GT(ok, n / 10);
}

TEST(BleFuzz, RandomSerialStreamsNeverCrashTheFramer) {
  std::mt19937_64 rng(99);
  PacketDecoder d;
  DecodedPacket p;
  FrameSplitter split(cobs_max_encoded_size(kMaxPacketSize + 2) + 8);
  std::uint64_t frames = 0, ok = 0;
  std::uint16_t seq = 0;
  std::uint32_t t = 0;
  const std::size_t n = iterations() / 4;
  for (std::size_t it = 0; it < n; ++it) {
    Bytes chunk;
    if (rng() % 2) {
      chunk = encode_serial_frame(valid_packet(rng, seq, t));
      if (rng() % 3 == 0) mutate(rng, chunk);
    } else {
      chunk.resize(rng() % 64);
      for (auto& b : chunk) b = static_cast<std::uint8_t>(rng() % 4 == 0 ? 0 : rng());
    }
    split.feed(chunk.data(), chunk.size(), [&](const std::uint8_t* f, std::size_t len) {
      ++frames;
      if (d.decode_serial_frame(f, len, p).ok()) ++ok;
    });
  }
  EXPECT_EQ(d.stats().received, frames);
  EXPECT_EQ(d.stats().accepted + d.stats().rejected(), frames);
  EXPECT_EQ(d.stats().accepted, ok);
  EXPECT_GT(ok, 0u);
  EXPECT_GT(d.stats().count(DecodeErrorKind::bad_frame), 0u);
  EXPECT_GT(d.stats().count(DecodeErrorKind::bad_crc), 0u);
}

}  // namespace
}  // namespace imucal::ble
