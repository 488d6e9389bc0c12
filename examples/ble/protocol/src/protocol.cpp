// The packet format of examples/ble/PROTOCOL.md: encoder, decoder, CRC, serial framing.
#include "imucal_ble/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "imucal_ble/cobs.hpp"

namespace imucal::ble {
namespace {

std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::int16_t get_i16(const std::uint8_t* p) { return static_cast<std::int16_t>(get_u16(p)); }
std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}

std::int16_t saturate_round(double v) {
  if (!std::isfinite(v)) return v > 0 ? 32767 : (v < 0 ? -32768 : 0);
  const double r = std::round(v);
  if (r >= 32767.0) return 32767;
  if (r <= -32768.0) return -32768;
  return static_cast<std::int16_t>(r);
}

}  // namespace

double accel_lsb_per_g(AccelRange r) noexcept {
  switch (r) {
    case AccelRange::g2: return 16384.0;
    case AccelRange::g4: return 8192.0;
    case AccelRange::g8: return 4096.0;
    case AccelRange::g16: return 2048.0;
  }
  return 0.0;
}

double gyro_lsb_per_dps(GyroRange r) noexcept {
  switch (r) {
    case GyroRange::dps250: return 131.0;
    case GyroRange::dps500: return 65.5;
    case GyroRange::dps1000: return 32.8;
    case GyroRange::dps2000: return 16.4;
  }
  return 0.0;
}

double temperature_C(std::int16_t raw) noexcept { return raw / 340.0 + 36.53; }

const char* to_string(DecodeErrorKind k) noexcept {
  switch (k) {
    case DecodeErrorKind::truncated: return "truncated";
    case DecodeErrorKind::oversized: return "oversized";
    case DecodeErrorKind::wrong_version: return "wrong version";
    case DecodeErrorKind::bad_scale: return "bad full-scale code";
    case DecodeErrorKind::bad_count: return "bad sample count";
    case DecodeErrorKind::out_of_order: return "out of order";
    case DecodeErrorKind::bad_frame: return "bad COBS frame";
    case DecodeErrorKind::bad_crc: return "CRC mismatch";
  }
  return "?";
}

std::uint64_t DecoderStats::rejected() const noexcept {
  std::uint64_t n = 0;
  for (auto e : errors) n += e;
  return n;
}

Result<std::vector<std::uint8_t>> encode_packet(const PacketHeader& h,
                                                const std::vector<RawSample>& samples) {
  if (samples.empty() || samples.size() > kMaxSamplesPerPacket)
    return make_error(ErrorCode::invalid_argument,
                      "encode_packet: " + std::to_string(samples.size()) +
                          " samples; a packet holds 1 to " + std::to_string(kMaxSamplesPerPacket));
  if (static_cast<unsigned>(h.accel_range) > 3 || static_cast<unsigned>(h.gyro_range) > 3)
    return make_error(ErrorCode::invalid_argument,
                      "encode_packet: full-scale code outside 0..3 (accel " +
                          std::to_string(static_cast<unsigned>(h.accel_range)) + ", gyro " +
                          std::to_string(static_cast<unsigned>(h.gyro_range)) + ")");
  std::vector<std::uint8_t> out(kHeaderSize + samples.size() * kSampleSize, 0);
  out[0] = kProtocolVersion;
  out[1] = h.flags;
  put_u16(&out[2], h.seq);
  out[4] = static_cast<std::uint8_t>(h.accel_range);
  out[5] = static_cast<std::uint8_t>(h.gyro_range);
  out[6] = static_cast<std::uint8_t>(samples.size());
  out[7] = 0;
  std::uint8_t* p = out.data() + kHeaderSize;
  for (const RawSample& s : samples) {
    put_u32(p, s.t_us);
    for (int i = 0; i < 3; ++i) put_u16(p + 4 + 2 * i, static_cast<std::uint16_t>(s.accel[i]));
    for (int i = 0; i < 3; ++i) put_u16(p + 10 + 2 * i, static_cast<std::uint16_t>(s.gyro[i]));
    put_u16(p + 16, static_cast<std::uint16_t>(s.temp));
    p += kSampleSize;
  }
  return out;
}

RawSample quantize_sample(const Sample& s, std::uint32_t t_us, AccelRange ar,
                          GyroRange gr) noexcept {
  RawSample r;
  r.t_us = t_us;
  const double ka = accel_lsb_per_g(ar), kg = gyro_lsb_per_dps(gr);
  for (int i = 0; i < 3; ++i) {
    r.accel[i] = saturate_round(s.accel[i] * ka);
    r.gyro[i] = s.gyro ? saturate_round((*s.gyro)[i] * kg) : std::int16_t{0};
  }
  r.temp = s.temp_C ? saturate_round((*s.temp_C - 36.53) * 340.0) : std::int16_t{0};
  return r;
}

Status PacketDecoder::reject(DecodeErrorKind kind, std::size_t size, const std::string& what) {
  ++stats_.errors[static_cast<std::size_t>(kind)];
  return make_error(ErrorCode::parse, "packet " + std::to_string(stats_.received) + " (" +
                                          std::to_string(size) + " bytes): " + to_string(kind) +
                                          ": " + what);
}

Status PacketDecoder::decode(const std::uint8_t* d, std::size_t n, DecodedPacket& out) {
  ++stats_.received;
  using K = DecodeErrorKind;
  if (n == 0) return reject(K::truncated, n, "empty packet");
  if (n > kMaxPacketSize)
    return reject(K::oversized, n,
                  "longer than the largest packet (" + std::to_string(kMaxPacketSize) + " bytes)");
  if (d[0] != kProtocolVersion)
    return reject(K::wrong_version, n,
                  "format version " + std::to_string(d[0]) + ", this decoder reads version " +
                      std::to_string(kProtocolVersion));
  if (n < kHeaderSize)
    return reject(K::truncated, n,
                  "shorter than the " + std::to_string(kHeaderSize) + "-byte header");
  const std::uint8_t flags = d[1];
  const std::uint16_t seq = get_u16(d + 2);
  if (d[4] > 3)
    return reject(K::bad_scale, n,
                  "accelerometer full-scale code " + std::to_string(d[4]) + " (valid: 0..3)");
  if (d[5] > 3)
    return reject(K::bad_scale, n,
                  "gyroscope full-scale code " + std::to_string(d[5]) + " (valid: 0..3)");
  const std::size_t count = d[6];
  if (count == 0 || count > kMaxSamplesPerPacket)
    return reject(K::bad_count, n,
                  "sample count " + std::to_string(count) + " (valid: 1.." +
                      std::to_string(kMaxSamplesPerPacket) + ")");
  const std::size_t need = kHeaderSize + count * kSampleSize;
  if (n < need)
    return reject(K::truncated, n,
                  "the header announces " + std::to_string(count) + " samples (" +
                      std::to_string(need) + " bytes)");
  if (n > need)
    return reject(K::oversized, n,
                  std::to_string(n - need) + " bytes after the " + std::to_string(count) +
                      " announced samples (" + std::to_string(need) + " bytes)");

  // Raw samples and the ordering of their device times.
  const std::uint8_t* p = d + kHeaderSize;
  for (std::size_t i = 0; i < count; ++i, p += kSampleSize) {
    RawSample& r = out.samples[i].raw;
    r.t_us = get_u32(p);
    for (int k = 0; k < 3; ++k) r.accel[k] = get_i16(p + 4 + 2 * k);
    for (int k = 0; k < 3; ++k) r.gyro[k] = get_i16(p + 10 + 2 * k);
    r.temp = get_i16(p + 16);
    if (i > 0) {
      const std::uint32_t step = r.t_us - out.samples[i - 1].raw.t_us;
      if (step == 0 || step > 0x80000000u)
        return reject(K::out_of_order, n,
                      "sample " + std::to_string(i) + " at device time " + std::to_string(r.t_us) +
                          " us is not after sample " + std::to_string(i - 1) + " (" +
                          std::to_string(out.samples[i - 1].raw.t_us) + " us)");
    }
  }
  bool start = (flags & kFlagStreamStart) != 0;
  const std::uint32_t t_first = out.samples[0].raw.t_us;
  if (started_ && !start) {
    const std::uint32_t step = t_first - last_t32_;
    if (step == 0 || step > 0x80000000u) {
      // A device clock that jumped back (a reboot without the start flag)
      // would lock the stream out: resynchronise after a few such packets.
      if (++out_of_order_run_ < kResyncAfterOutOfOrder)
        return reject(K::out_of_order, n,
                      "first sample at device time " + std::to_string(t_first) +
                          " us is not after the last accepted sample (" +
                          std::to_string(last_t32_) + " us)");
      start = true;
    }
  }

  // Sequence and time base of the first sample.
  std::uint64_t lost = 0;
  std::uint64_t index = 0;
  std::int64_t t64 = 0;
  std::uint64_t wraps = 0;
  bool restarted = false;
  bool counter_fault = false;
  std::uint64_t claimed = 0;
  if (!started_) {
    index = seq;
    t64 = t_first;
  } else if (start) {
    restarted = true;
    index = next_index_;
    t64 = last_t64_ + std::max<std::int64_t>(1, std::llround(period_us_));
  } else {
    const std::uint32_t step = t_first - last_t32_;
    lost = static_cast<std::uint16_t>(seq - next_seq_);
    if (period_us_ > 0.0) {
      // The 16-bit counter cannot tell a gap of g from g + 65536 k; the clock can.
      const double est = static_cast<double>(step) / period_us_ - 1.0;
      if (est > static_cast<double>(lost) + 32768.0)
        lost += 65536u * static_cast<std::uint64_t>(
                             std::llround((est - static_cast<double>(lost)) / 65536.0));
      // A gap the clock contradicts is the counter's fault, not lost samples:
      // the clock's count is taken.
      const double clock_lost = std::max(est, 0.0);
      if (lost > 0 && std::fabs(static_cast<double>(lost) - clock_lost) >
                          kCounterToleranceSamples + kCounterToleranceFraction * clock_lost) {
        counter_fault = true;
        claimed = lost;
        lost = static_cast<std::uint64_t>(std::llround(clock_lost));
      }
    }
    index = next_index_ + lost;
    t64 = last_t64_ + step;
    if (t_first < last_t32_) ++wraps;
  }

  // Unwrapped times, physical units; sample period from the steps seen.
  double period = period_us_;
  auto learn = [&period](double step_us) {
    period = period == 0.0 ? step_us : period + 0.125 * (step_us - period);
  };
  if (started_ && !start && lost == 0) learn(static_cast<double>(t_first - last_t32_));
  const AccelRange ar = static_cast<AccelRange>(d[4]);
  const GyroRange gr = static_cast<GyroRange>(d[5]);
  const double ka = accel_lsb_per_g(ar), kg = gyro_lsb_per_dps(gr);
  for (std::size_t i = 0; i < count; ++i) {
    DecodedSample& s = out.samples[i];
    if (i > 0) {
      const std::uint32_t prev = out.samples[i - 1].raw.t_us;
      const std::uint32_t step = s.raw.t_us - prev;
      t64 += step;
      if (s.raw.t_us < prev) ++wraps;
      learn(static_cast<double>(step));
    }
    s.index = index + i;
    s.t_us = t64;
    s.sample.t_s = static_cast<double>(t64) * 1e-6;
    s.sample.accel = Vec3(s.raw.accel[0], s.raw.accel[1], s.raw.accel[2]) / ka;
    s.sample.gyro = Vec3(s.raw.gyro[0], s.raw.gyro[1], s.raw.gyro[2]) / kg;
    s.sample.mag.reset();
    s.sample.temp_C = temperature_C(s.raw.temp);
  }

  out.flags = flags;
  out.seq = seq;
  out.accel_range = ar;
  out.gyro_range = gr;
  out.lost_before = lost;
  out.expected_seq = next_seq_;
  out.restarted = restarted;
  out.counter_fault = counter_fault;
  out.counter_claimed_lost = claimed;
  out.count = count;

  started_ = true;
  out_of_order_run_ = 0;
  next_seq_ = static_cast<std::uint16_t>(seq + count);
  next_index_ = index + count;
  last_t32_ = out.samples[count - 1].raw.t_us;
  last_t64_ = out.samples[count - 1].t_us;
  period_us_ = period;
  ++stats_.accepted;
  stats_.samples += count;
  stats_.lost_samples += lost;
  if (lost > 0) ++stats_.gaps;
  if (restarted) ++stats_.restarts;
  if (counter_fault) {
    ++stats_.counter_faults;
    stats_.counter_claimed_lost += claimed;
  }
  stats_.timestamp_wraps += wraps;
  return Status::success();
}

Status PacketDecoder::decode_serial_frame(const std::uint8_t* frame, std::size_t size,
                                          DecodedPacket& out) {
  constexpr std::size_t kMaxDecoded = kMaxPacketSize + 2;
  if (size > cobs_max_encoded_size(kMaxDecoded)) {
    ++stats_.received;
    return reject(DecodeErrorKind::oversized, size,
                  "serial frame of " + std::to_string(size) + " encoded bytes, longer than the " +
                      std::to_string(cobs_max_encoded_size(kMaxDecoded)) +
                      " of the largest packet");
  }
  std::uint8_t buf[kMaxDecoded];
  auto len = cobs_decode(frame, size, buf, sizeof buf);
  if (!len) {
    ++stats_.received;
    return reject(DecodeErrorKind::bad_frame, size, len.error().message);
  }
  if (*len < 3) {
    ++stats_.received;
    return reject(DecodeErrorKind::bad_frame, size,
                  "frame of " + std::to_string(*len) + " bytes cannot hold a packet and its CRC");
  }
  const std::size_t n = *len - 2;
  const std::uint16_t want = get_u16(buf + n);
  const std::uint16_t got = crc16_ccitt(buf, n);
  if (want != got) {
    ++stats_.received;
    char hex[48];
    std::snprintf(hex, sizeof hex, "CRC-16 0x%04X, computed 0x%04X", want, got);
    return reject(DecodeErrorKind::bad_crc, size, hex);
  }
  return decode(buf, n, out);
}

std::uint16_t crc16_ccitt(const std::uint8_t* data, std::size_t size) noexcept {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < size; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (static_cast<std::uint16_t>(data[i]) << 8));
    for (int b = 0; b < 8; ++b)
      crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                           : static_cast<std::uint16_t>(crc << 1);
  }
  return crc;
}

std::vector<std::uint8_t> encode_serial_frame(const std::vector<std::uint8_t>& packet) {
  std::vector<std::uint8_t> raw(packet);
  const std::uint16_t crc = crc16_ccitt(packet.data(), packet.size());
  raw.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  raw.push_back(static_cast<std::uint8_t>(crc >> 8));
  std::vector<std::uint8_t> out = cobs_encode(raw);
  out.push_back(0);
  return out;
}

}  // namespace imucal::ble
