// libFuzzer target: COBS framing of the serial transport
// (examples/ble/protocol/src/cobs.cpp) and the serial frame decoder
// PacketDecoder::decode_serial_frame() (protocol.cpp).
//
// Properties on any bytes: it never crashes, leaks or hits UB;
//  - cobs_encode() writes no 0x00, at most cobs_max_encoded_size() bytes, and
//    cobs_decode() of it gives the input back;
//  - cobs_decode() of the input as one frame either fails or gives fewer bytes
//    than the frame, and re-encoding and decoding that gives the same bytes;
//    a too small output capacity is an error, never an overrun;
//  - FrameSplitter over the input (fed in pieces) delivers frames without
//    0x00, never longer than its limit, and every frame given to
//    decode_serial_frame() is either accepted or counted as rejected.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_util.hpp"
#include "imucal_ble/cobs.hpp"
#include "imucal_ble/protocol.hpp"

using namespace imucal;
using namespace imucal::ble;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Encoding round trip.
  {
    std::vector<std::uint8_t> enc(cobs_max_encoded_size(size));
    const std::size_t n = cobs_encode(data, size, enc.data());
    IMUCAL_FUZZ_CHECK(n <= enc.size(), "encoded length above cobs_max_encoded_size()");
    IMUCAL_FUZZ_CHECK(n >= 1, "empty encoding");
    for (std::size_t i = 0; i < n; ++i) IMUCAL_FUZZ_CHECK(enc[i] != 0, "0x00 in an encoding");
    std::vector<std::uint8_t> dec(size + 1);
    auto m = cobs_decode(enc.data(), n, dec.data(), dec.size());
    IMUCAL_FUZZ_CHECK(m.ok(), "decoding an encoding fails: " + m.error().message);
    IMUCAL_FUZZ_CHECK(*m == size && std::memcmp(dec.data(), data, size) == 0,
                      "decode(encode(x)) != x");
  }
  // The input as one frame. Exact-size heap buffers so ASan sees any overrun.
  if (size > 0) {
    std::vector<std::uint8_t> frame(data, data + size);
    std::vector<std::uint8_t> out(size);
    auto m = cobs_decode(frame.data(), frame.size(), out.data(), out.size());
    if (m.ok()) {
      IMUCAL_FUZZ_CHECK(*m < size, "decoded length not below the frame length");
      out.resize(*m);
      const std::vector<std::uint8_t> re = cobs_encode(out);
      std::vector<std::uint8_t> out2(out.size() + 1);
      auto m2 = cobs_decode(re.data(), re.size(), out2.data(), out2.size());
      IMUCAL_FUZZ_CHECK(
          m2.ok() && *m2 == out.size() && std::equal(out.begin(), out.end(), out2.begin()),
          "decode(encode(decode(x))) != decode(x)");
      if (*m > 0) {  // one byte short of room: an error, no overrun
        std::vector<std::uint8_t> small(*m - 1);
        auto m3 = cobs_decode(frame.data(), frame.size(), small.data(), small.size());
        IMUCAL_FUZZ_CHECK(!m3.ok(), "decoded into a buffer too small");
      }
    } else {
      IMUCAL_FUZZ_CHECK(m.error().code == ErrorCode::parse, m.error().message);
    }
  }
  // The input as a serial byte stream, fed in pieces whose lengths come from the bytes.
  {
    const std::size_t max_frame = cobs_max_encoded_size(kMaxPacketSize + 2) + 8;
    FrameSplitter split(max_frame);
    PacketDecoder d;
    DecodedPacket p;
    std::uint64_t frames = 0, ok = 0;
    std::size_t pos = 0;
    while (pos < size) {
      const std::size_t piece = 1 + (data[pos] % 97);
      const std::size_t len = piece < size - pos ? piece : size - pos;
      split.feed(data + pos, len, [&](const std::uint8_t* f, std::size_t n) {
        ++frames;
        IMUCAL_FUZZ_CHECK(n >= 1 && n <= max_frame, "frame length");
        for (std::size_t i = 0; i < n; ++i) IMUCAL_FUZZ_CHECK(f[i] != 0, "0x00 inside a frame");
        const Status st = d.decode_serial_frame(f, n, p);
        if (st.ok()) {
          ++ok;
          IMUCAL_FUZZ_CHECK(p.count >= 1 && p.count <= kMaxSamplesPerPacket, "sample count");
        } else {
          IMUCAL_FUZZ_CHECK(st.error().code == ErrorCode::parse, st.error().message);
        }
      });
      pos += len;
      IMUCAL_FUZZ_CHECK(split.pending() <= max_frame, "pending bytes above the frame limit");
    }
    IMUCAL_FUZZ_CHECK(split.frames() == frames, "FrameSplitter::frames()");
    IMUCAL_FUZZ_CHECK(d.stats().received == frames, "stats().received");
    IMUCAL_FUZZ_CHECK(d.stats().accepted == ok, "stats().accepted");
    IMUCAL_FUZZ_CHECK(d.stats().accepted + d.stats().rejected() == frames, "accepted + rejected");
  }
  return 0;
}
