/// @file protocol.hpp
/// @brief The wire format of an MPU-6050 sensor board streaming to libimucal
///        (examples/ble/PROTOCOL.md): packet layout, encoder, and a stateful
///        decoder that counts every rejected packet and every lost sample.
///
/// One packet (one BLE notification, or one COBS frame on a serial line) is
/// an 8-byte header followed by 1 to 13 samples of 18 bytes, little-endian:
///
/// | offset | size | field |
/// |---|---|---|
/// | 0 | 1 | format version (1) |
/// | 1 | 1 | flags (bit 0: stream start) |
/// | 2 | 2 | sequence number of the first sample, uint16 |
/// | 4 | 1 | accelerometer full-scale code AFS_SEL (0..3: ±2/4/8/16 g) |
/// | 5 | 1 | gyroscope full-scale code FS_SEL (0..3: ±250/500/1000/2000 °/s) |
/// | 6 | 1 | number of samples n (1..13) |
/// | 7 | 1 | reserved (0; ignored by the decoder) |
/// | 8 + 18 i | 4 | device time of sample i, µs, uint32 (wraps) |
/// | +4 | 12 | accel x, y, z then gyro x, y, z, int16 (register counts) |
/// | +16 | 2 | temperature, int16 (register counts) |
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "imucal/result.hpp"
#include "imucal/types.hpp"

namespace imucal::ble {

/// The format version this code writes and reads.
inline constexpr std::uint8_t kProtocolVersion = 1;
/// Bytes of the packet header.
inline constexpr std::size_t kHeaderSize = 8;
/// Bytes of one sample.
inline constexpr std::size_t kSampleSize = 18;
/// Most samples in one packet: 8 + 13 * 18 = 242 bytes fit the 244-byte
/// notification payload of a 247-byte ATT MTU.
inline constexpr std::size_t kMaxSamplesPerPacket = 13;
/// Largest valid packet, bytes.
inline constexpr std::size_t kMaxPacketSize = kHeaderSize + kMaxSamplesPerPacket * kSampleSize;
/// Flag bit: the first packet since the device (re)started sampling; its
/// sequence number starts a new count (no loss is inferred from it).
inline constexpr std::uint8_t kFlagStreamStart = 0x01;

/// UUID of the GATT service of the sensor board (lower case, as BlueZ reports it).
inline constexpr const char* kServiceUuid = "8e65ca46-d625-4273-9273-8767bf7d0001";
/// UUID of its notify characteristic carrying the packets.
inline constexpr const char* kSampleCharacteristicUuid = "8e65ca46-d625-4273-9273-8767bf7d0002";

/// Accelerometer full-scale range: the MPU-6050's AFS_SEL code (ACCEL_CONFIG bits 4:3).
enum class AccelRange : std::uint8_t {
  g2 = 0,   ///< ±2 g, 16384 LSB/g
  g4 = 1,   ///< ±4 g, 8192 LSB/g
  g8 = 2,   ///< ±8 g, 4096 LSB/g
  g16 = 3,  ///< ±16 g, 2048 LSB/g
};

/// Gyroscope full-scale range: the MPU-6050's FS_SEL code (GYRO_CONFIG bits 4:3).
enum class GyroRange : std::uint8_t {
  dps250 = 0,   ///< ±250 °/s, 131 LSB/(°/s)
  dps500 = 1,   ///< ±500 °/s, 65.5 LSB/(°/s)
  dps1000 = 2,  ///< ±1000 °/s, 32.8 LSB/(°/s)
  dps2000 = 3,  ///< ±2000 °/s, 16.4 LSB/(°/s)
};

/// Sensitivity of an accelerometer range (MPU-6050 datasheet, table 6.2).
/// @param r the range
/// @return counts per g (16384, 8192, 4096 or 2048; 0 outside the enumeration)
double accel_lsb_per_g(AccelRange r) noexcept;
/// Sensitivity of a gyroscope range (MPU-6050 datasheet, table 6.1).
/// @param r the range
/// @return counts per °/s (131, 65.5, 32.8 or 16.4; 0 outside the enumeration)
double gyro_lsb_per_dps(GyroRange r) noexcept;
/// Die temperature from the TEMP_OUT register: °C = raw / 340 + 36.53.
/// @param raw the register value
/// @return degrees Celsius
double temperature_C(std::int16_t raw) noexcept;

/// One sample as the MPU-6050 registers hold it, with the device time.
struct RawSample {
  std::uint32_t t_us = 0;               ///< device time, µs (wraps after 2^32 µs = 71.6 min)
  std::array<std::int16_t, 3> accel{};  ///< ACCEL_XOUT..ZOUT, counts
  std::array<std::int16_t, 3> gyro{};   ///< GYRO_XOUT..ZOUT, counts
  std::int16_t temp = 0;                ///< TEMP_OUT, counts
};

/// The header fields of a packet the encoder writes (the version is always
/// kProtocolVersion and the sample count that of the samples given).
struct PacketHeader {
  std::uint8_t flags = 0;                    ///< flag bits (kFlagStreamStart)
  std::uint16_t seq = 0;                     ///< sequence number of the first sample (mod 2^16)
  AccelRange accel_range = AccelRange::g2;   ///< accelerometer full scale
  GyroRange gyro_range = GyroRange::dps250;  ///< gyroscope full scale
};

/// Writes one packet (the host-side twin of the firmware's encoder).
/// @param header the header fields
/// @param samples 1 to kMaxSamplesPerPacket samples
/// @return the packet bytes, or ErrorCode::invalid_argument for no samples,
///         too many, or a range code outside the enumerations
Result<std::vector<std::uint8_t>> encode_packet(const PacketHeader& header,
                                                const std::vector<RawSample>& samples);

/// Converts a physical sample to register counts, rounding to nearest and
/// saturating at the int16 limits as the sensor does (for simulated fixtures).
/// @param s accelerometer in g, gyroscope in °/s (zero when absent),
///        temperature in °C (the register value for 36.53 °C when absent)
/// @param t_us the device time to store
/// @param accel_range accelerometer full scale
/// @param gyro_range gyroscope full scale
/// @return the register values
RawSample quantize_sample(const Sample& s, std::uint32_t t_us, AccelRange accel_range,
                          GyroRange gyro_range) noexcept;

/// Why a packet was rejected.
enum class DecodeErrorKind : int {
  truncated = 0,      ///< shorter than its header or its announced samples
  oversized = 1,      ///< longer than kMaxPacketSize or than its announced samples
  wrong_version = 2,  ///< a format version other than kProtocolVersion
  bad_scale = 3,      ///< a full-scale code outside 0..3
  bad_count = 4,      ///< a sample count of 0 or above kMaxSamplesPerPacket
  out_of_order = 5,   ///< its first sample is not later than the last accepted one
  bad_frame = 6,      ///< serial only: the COBS frame does not decode
  bad_crc = 7,        ///< serial only: the CRC-16 does not match
};
/// Number of DecodeErrorKind values.
inline constexpr std::size_t kDecodeErrorKinds = 8;
/// The kind's name, e.g. "truncated", "wrong version" (a static string).
/// @param k the kind
/// @return the name ("?" outside the enumeration)
const char* to_string(DecodeErrorKind k) noexcept;

/// One decoded sample.
struct DecodedSample {
  std::uint64_t index = 0;  ///< sample number: the 16-bit sequence unwrapped (restarts add up)
  std::int64_t t_us = 0;    ///< device time unwrapped to 64 bits, µs
  RawSample raw;            ///< the register values as received
  /// The sample in physical units: t_s = t_us / 1e6, accelerometer in g,
  /// gyroscope in °/s, temperature in °C.
  Sample sample;
};

/// One decoded packet. Fixed size: decoding allocates nothing.
struct DecodedPacket {
  std::uint8_t flags = 0;                    ///< the header's flags
  std::uint16_t seq = 0;                     ///< the header's sequence number
  AccelRange accel_range = AccelRange::g2;   ///< the header's accelerometer range
  GyroRange gyro_range = GyroRange::dps250;  ///< the header's gyroscope range
  /// Samples lost between the previous accepted packet and this one (from
  /// the sequence gap, or from the device clock on a counter fault; 0 for
  /// the first packet and after a stream start).
  std::uint64_t lost_before = 0;
  /// The sequence number this packet should have had (meaningful when
  /// `lost_before > 0` or `counter_fault`).
  std::uint16_t expected_seq = 0;
  /// The sequence number jumped where the device clock shows no such gap (a
  /// counter fault of the board, not lost samples): `lost_before` is then the
  /// clock's count of missing samples and `counter_claimed_lost` what the
  /// sequence number alone said.
  bool counter_fault = false;
  /// On a counter fault, the samples the sequence jump alone would have
  /// meant lost (0 otherwise).
  std::uint64_t counter_claimed_lost = 0;
  /// The device restarted its stream (kFlagStreamStart on a packet that is
  /// not the first).
  bool restarted = false;
  std::size_t count = 0;                                      ///< number of samples
  std::array<DecodedSample, kMaxSamplesPerPacket> samples{};  ///< the first `count` are valid
};

/// What a PacketDecoder has seen.
struct DecoderStats {
  std::uint64_t received = 0;  ///< packets given to the decoder (accepted or not)
  std::uint64_t accepted = 0;  ///< packets decoded
  std::uint64_t samples = 0;   ///< samples decoded
  /// Samples missing from sequence gaps (the device clock's count where it
  /// contradicts the sequence number: see counter_faults).
  std::uint64_t lost_samples = 0;
  std::uint64_t gaps = 0;  ///< sequence gaps (packets with lost_before > 0)
  /// Sequence jumps the device clock contradicts (packets with counter_fault);
  /// their claimed samples are not in lost_samples.
  std::uint64_t counter_faults = 0;
  /// Samples the counter faults claimed lost, summed (what lost_samples would
  /// have been increased by on the sequence number alone).
  std::uint64_t counter_claimed_lost = 0;
  std::uint64_t restarts = 0;         ///< stream restarts after the first packet
  std::uint64_t timestamp_wraps = 0;  ///< wrap-arounds of the 32-bit device clock
  /// Rejected packets by kind, indexed by DecodeErrorKind.
  std::array<std::uint64_t, kDecodeErrorKinds> errors{};
  /// Count of one kind of rejection.
  /// @param k the kind
  /// @return packets rejected for that reason
  std::uint64_t count(DecodeErrorKind k) const noexcept {
    return errors[static_cast<std::size_t>(k)];
  }
  /// All rejected packets.
  /// @return the sum over the kinds
  std::uint64_t rejected() const noexcept;
};

/// Stateful decoder of one sensor's packet stream.
///
/// **Sequence.** Each packet carries the 16-bit number of its first sample;
/// the next packet should carry that plus its sample count (mod 2^16). A
/// difference is reported as `lost_before` samples and added to
/// `stats().lost_samples` — a rejected packet's samples are therefore counted
/// as lost too. When the sample period is known (from earlier packets) the
/// device times resolve a gap of more than 65535 samples (a long dropout) to
/// the multiple of 2^16 that matches the elapsed time, and every gap is
/// cross-checked with them: a sequence jump of g samples where the device
/// clock shows e missing samples (the time since the last sample over the
/// period, less one) with |g - e| above kCounterToleranceSamples +
/// kCounterToleranceFraction * e is a **counter fault** (a board that skipped
/// or reset its counter): the packet is accepted with `lost_before` = round(e)
/// from the clock, `counter_fault` set, and counted in
/// `stats().counter_faults`, not as g lost samples. A contiguous sequence
/// (g = 0) is taken as it is, and before the period is known (a first packet
/// of one sample) a gap cannot be checked.
///
/// **Time.** The 32-bit µs device clock is unwrapped to 64 bits sample by
/// sample (a wrap is a step forward across 2^32). A step of zero or
/// backwards (more than 2^31 µs forward) rejects the packet as out_of_order;
/// the kResyncAfterOutOfOrder-th such packet in a row is taken as a stream
/// start instead (a board that rebooted without setting the flag would
/// otherwise be locked out). After a stream start
/// (kFlagStreamStart, e.g. the board rebooted) the device clock restarted:
/// the unwrapped time continues one sample period after the last sample
/// (the true length of the pause is unknown) and `index` continues by one.
///
/// Errors are counted by kind and returned as an ErrorCode::parse error whose
/// message names the packet number (1-based, counting every packet given),
/// its length and what is wrong. Decoding a valid packet allocates nothing.
class PacketDecoder {
 public:
  /// Consecutive out-of-order packets after which the decoder resynchronises
  /// (the last one is accepted as a stream start).
  static constexpr int kResyncAfterOutOfOrder = 3;
  /// Samples by which a sequence gap may differ from the device clock's count
  /// before it is a counter fault (sampling jitter).
  static constexpr double kCounterToleranceSamples = 2.0;
  /// Further tolerance, as a fraction of the clock's count (the error of the
  /// estimated period over a long dropout).
  static constexpr double kCounterToleranceFraction = 0.05;

  /// Decodes one packet.
  /// @param data the packet bytes
  /// @param size their number
  /// @param out receives the packet (left unspecified on error)
  /// @return success, or an ErrorCode::parse error describing the rejection
  Status decode(const std::uint8_t* data, std::size_t size, DecodedPacket& out);
  /// Decodes one serial frame: COBS-encoded bytes between two 0x00
  /// delimiters (without them), holding a packet and its CRC-16 (see
  /// PROTOCOL.md). A frame that does not COBS-decode counts as bad_frame, a
  /// CRC mismatch as bad_crc.
  /// @param frame the encoded frame
  /// @param size its length
  /// @param out receives the packet
  /// @return success or an ErrorCode::parse error
  Status decode_serial_frame(const std::uint8_t* frame, std::size_t size, DecodedPacket& out);
  /// What the decoder has seen so far.
  /// @return the counters
  const DecoderStats& stats() const noexcept { return stats_; }
  /// The estimated sample period, µs (0 until two samples were decoded).
  /// @return the period
  double sample_period_us() const noexcept { return period_us_; }
  /// Forgets the stream (the next packet is a first packet) and the counters.
  void reset() noexcept { *this = PacketDecoder{}; }

 private:
  Status reject(DecodeErrorKind kind, std::size_t size, const std::string& what);

  DecoderStats stats_;
  bool started_ = false;
  std::uint16_t next_seq_ = 0;    // expected sequence number of the next packet
  std::uint64_t next_index_ = 0;  // unwrapped index of the next sample
  std::uint32_t last_t32_ = 0;    // device time of the last accepted sample
  std::int64_t last_t64_ = 0;     // its unwrapped time
  double period_us_ = 0.0;        // smoothed sample period
  int out_of_order_run_ = 0;      // consecutive out-of-order packets
};

/// CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, no
/// reflection, no final XOR; check value 0x29B1 for "123456789").
/// @param data the bytes
/// @param size their number
/// @return the CRC
std::uint16_t crc16_ccitt(const std::uint8_t* data, std::size_t size) noexcept;

/// Builds one serial frame: COBS(packet, CRC-16 little-endian) followed by
/// the 0x00 delimiter.
/// @param packet the packet bytes
/// @return the frame, delimiter included
std::vector<std::uint8_t> encode_serial_frame(const std::vector<std::uint8_t>& packet);

}  // namespace imucal::ble
