// COBS encoding (Cheshire & Baker 1999) and the 0x00 frame splitter.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "imucal_ble/cobs.hpp"

namespace imucal::ble {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes decode_ok(const Bytes& enc) {
  Bytes out(enc.size() + 1);
  auto n = cobs_decode(enc.data(), enc.size(), out.data(), out.size());
  EXPECT_TRUE(n.ok()) << n.error().message;
  out.resize(n.ok() ? *n : 0);
  return out;
}

Bytes iota(std::size_t n, std::uint8_t first) {
  Bytes v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(first + i);
  return v;
}

// The published examples (Wikipedia "Consistent Overhead Byte Stuffing", after the paper).
TEST(BleCobs, EncodesTheReferenceExamples) {
  struct Case {
    Bytes in, out;
  };
  std::vector<Case> cases = {
      {{}, {0x01}},
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x00, 0x11, 0x00}, {0x01, 0x02, 0x11, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
  };
  // 01..FE (254 bytes) -> FF 01..FE
  Bytes out254 = {0xFF};
  for (auto b : iota(254, 1)) out254.push_back(b);
  cases.push_back({iota(254, 1), out254});
  // 00..FE (255 bytes) -> 01 FF 01..FE
  Bytes in255 = iota(255, 0);
  Bytes out255 = {0x01, 0xFF};
  for (auto b : iota(254, 1)) out255.push_back(b);
  cases.push_back({in255, out255});
  // 01..FF (255 bytes) -> FF 01..FE 02 FF
  Bytes out255b = out254;
  out255b.push_back(0x02);
  out255b.push_back(0xFF);
  cases.push_back({iota(255, 1), out255b});
  for (const Case& c : cases) {
    EXPECT_EQ(cobs_encode(c.in), c.out) << "input of " << c.in.size() << " bytes";
    EXPECT_EQ(decode_ok(c.out), c.in);
  }
}

TEST(BleCobs, RoundTripsRandomDataOfEveryLength) {
  std::mt19937 rng(7);
  for (std::size_t n = 0; n <= 1100; ++n) {
    Bytes in(n);
    const int zero_every = 1 + static_cast<int>(n % 7) * 40;  // from many zeros to almost none
    for (auto& b : in)
      b = (rng() % zero_every == 0) ? 0 : static_cast<std::uint8_t>(1 + rng() % 255);
    const Bytes enc = cobs_encode(in);
    ASSERT_LE(enc.size(), cobs_max_encoded_size(n));
    for (auto b : enc) ASSERT_NE(b, 0);
    ASSERT_EQ(decode_ok(enc), in) << n;
  }
}

TEST(BleCobs, DecodeNamesWhatIsWrong) {
  std::uint8_t out[16];
  auto r = cobs_decode(nullptr, 0, out, sizeof out);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("empty frame"), std::string::npos);
  const std::uint8_t zero[] = {0x03, 0x11, 0x00};
  r = cobs_decode(zero, sizeof zero, out, sizeof out);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("0x00 inside the frame at byte 2"), std::string::npos)
      << r.error().message;
  const std::uint8_t past[] = {0x05, 0x11, 0x22};
  r = cobs_decode(past, sizeof past, out, sizeof out);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("points past the end"), std::string::npos) << r.error().message;
  const Bytes big = cobs_encode(iota(20, 1));
  r = cobs_decode(big.data(), big.size(), out, sizeof out);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("more than 16 bytes"), std::string::npos) << r.error().message;
}

TEST(BleCobs, SplitterDeliversFramesAcrossFeedsAndDropsOverlongOnes) {
  FrameSplitter split(8);
  std::vector<Bytes> got;
  auto sink = [&](const std::uint8_t* f, std::size_t n) { got.emplace_back(f, f + n); };
  const Bytes stream = {0x00, 0x00, 0x02, 0x11, 0x00,  // leading zeros, frame
                        1,    2,    3,    4,    5,    6,    7,
                        8,    9,    10,   0x00,                     // overlong: dropped
                        0x03, 0x22, 0x33, 0x00, 0x00, 0x02, 0x44};  // frame, empty, partial
  // feed one byte at a time, then everything at once: same frames
  for (auto b : stream) split.feed(&b, 1, sink);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], (Bytes{0x02, 0x11}));
  EXPECT_EQ(got[1], (Bytes{0x03, 0x22, 0x33}));
  EXPECT_EQ(split.overlong_frames(), 1u);
  EXPECT_EQ(split.pending(), 2u);
  const std::uint8_t end = 0;
  split.feed(&end, 1, sink);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[2], (Bytes{0x02, 0x44}));
  EXPECT_EQ(split.frames(), 3u);

  FrameSplitter whole(8);
  std::vector<Bytes> got2;
  whole.feed(stream.data(), stream.size(),
             [&](const std::uint8_t* f, std::size_t n) { got2.emplace_back(f, f + n); });
  ASSERT_EQ(got2.size(), 2u);
  EXPECT_EQ(got2[1], got[1]);
  // a frame of exactly max_frame bytes is kept
  FrameSplitter exact(3);
  const Bytes three = {1, 2, 3, 0};
  std::size_t n3 = 0;
  exact.feed(three.data(), three.size(), [&](const std::uint8_t*, std::size_t n) { n3 = n; });
  EXPECT_EQ(n3, 3u);
  EXPECT_EQ(exact.overlong_frames(), 0u);
}

}  // namespace
}  // namespace imucal::ble
