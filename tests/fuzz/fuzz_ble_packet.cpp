// libFuzzer target: the BLE packet decoder, imucal::ble::PacketDecoder::decode()
// (examples/ble/protocol/src/protocol.cpp), fed a stream of packets.
//
// Input: a sequence of records [n][n bytes]; each record is one packet (one
// BLE notification) given to one decoder in order; a last record shorter than
// announced is given as it is. tests/fuzz/corpus/ble_packet/ holds such streams
// written by make_ble_seeds.py from tests/ble/imucal_packets.py.
//
// Properties (those of tests/ble/test_ble_fuzz.cpp, on any bytes): it never
// crashes, leaks or hits UB; a rejection is a parse error "packet N ..." and
// counted; an accepted packet has 1..13 samples, the exact size they need,
// version 1, range codes 0..3, raw values equal to the bytes, indices
// contiguous after the reported loss, strictly increasing device time; the
// counters add up.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.hpp"
#include "imucal_ble/protocol.hpp"

using namespace imucal;
using namespace imucal::ble;

namespace {

std::uint32_t u32(const std::uint8_t* b) {
  return static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8 |
         static_cast<std::uint32_t>(b[2]) << 16 | static_cast<std::uint32_t>(b[3]) << 24;
}
std::int16_t i16(const std::uint8_t* b) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(b[0] | b[1] << 8));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  PacketDecoder d;
  DecodedPacket p;
  std::uint64_t given = 0, ok = 0, bad = 0, samples = 0, lost = 0;
  bool have_index = false;
  std::uint64_t next_index = 0;
  std::int64_t last_t = 0;
  std::size_t pos = 0;
  while (pos < size) {
    const std::size_t n = data[pos++];
    const std::size_t len = n < size - pos ? n : size - pos;
    const std::uint8_t* pk = data + pos;
    pos += len;
    ++given;
    const Status st = d.decode(pk, len, p);
    if (!st.ok()) {
      ++bad;
      IMUCAL_FUZZ_CHECK(st.error().code == ErrorCode::parse, st.error().message);
      IMUCAL_FUZZ_CHECK(st.error().message.rfind("packet ", 0) == 0, st.error().message);
      continue;
    }
    ++ok;
    IMUCAL_FUZZ_CHECK(p.count >= 1 && p.count <= kMaxSamplesPerPacket, "sample count");
    IMUCAL_FUZZ_CHECK(len == kHeaderSize + p.count * kSampleSize, "packet size");
    IMUCAL_FUZZ_CHECK(pk[0] == kProtocolVersion, "version");
    IMUCAL_FUZZ_CHECK(pk[4] <= 3 && pk[5] <= 3, "range codes");
    IMUCAL_FUZZ_CHECK(p.seq == static_cast<std::uint16_t>(pk[2] | pk[3] << 8), "sequence number");
    if (have_index) {
      IMUCAL_FUZZ_CHECK(p.samples[0].index == next_index + p.lost_before,
                        "index " + std::to_string(p.samples[0].index) + " after " +
                            std::to_string(next_index) + " with " + std::to_string(p.lost_before) +
                            " lost");
    }
    if (have_index) IMUCAL_FUZZ_CHECK(p.samples[0].t_us > last_t, "device time goes back");
    for (std::size_t i = 0; i < p.count; ++i) {
      const DecodedSample& s = p.samples[i];
      const std::uint8_t* b = pk + kHeaderSize + i * kSampleSize;
      IMUCAL_FUZZ_CHECK(s.raw.t_us == u32(b), "raw time");
      for (int k = 0; k < 3; ++k) {
        IMUCAL_FUZZ_CHECK(s.raw.accel[k] == i16(b + 4 + 2 * k), "raw accel");
        IMUCAL_FUZZ_CHECK(s.raw.gyro[k] == i16(b + 10 + 2 * k), "raw gyro");
        IMUCAL_FUZZ_CHECK(
            std::isfinite(s.sample.accel[k]) && s.sample.gyro && std::isfinite((*s.sample.gyro)[k]),
            "physical sample not finite");
      }
      IMUCAL_FUZZ_CHECK(s.raw.temp == i16(b + 16), "raw temperature");
      if (i > 0) {
        IMUCAL_FUZZ_CHECK(s.index == p.samples[i - 1].index + 1, "indices inside a packet");
        IMUCAL_FUZZ_CHECK(s.t_us > p.samples[i - 1].t_us, "device time inside a packet");
      }
    }
    next_index = p.samples[p.count - 1].index + 1;
    last_t = p.samples[p.count - 1].t_us;
    have_index = true;
    samples += p.count;
    lost += p.lost_before;
  }
  const DecoderStats& s = d.stats();
  IMUCAL_FUZZ_CHECK(s.received == given, "stats().received");
  IMUCAL_FUZZ_CHECK(s.accepted == ok, "stats().accepted");
  IMUCAL_FUZZ_CHECK(s.rejected() == bad, "stats().rejected()");
  IMUCAL_FUZZ_CHECK(s.samples == samples, "stats().samples");
  IMUCAL_FUZZ_CHECK(s.lost_samples == lost, "stats().lost_samples");
  IMUCAL_FUZZ_CHECK(std::isfinite(d.sample_period_us()) && d.sample_period_us() >= 0,
                    "sample period");
  return 0;
}
