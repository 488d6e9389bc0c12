/// @file cobs.hpp
/// @brief Consistent Overhead Byte Stuffing (Cheshire & Baker, IEEE/ACM
///        Trans. Networking 7(2), 1999) and a splitter of a byte stream into
///        0x00-delimited frames, for the serial transport.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "imucal/result.hpp"

namespace imucal::ble {

/// Largest COBS encoding of `n` bytes: one code byte per started block of 254.
/// @param n the input length
/// @return n + n / 254 + 1
constexpr std::size_t cobs_max_encoded_size(std::size_t n) noexcept { return n + n / 254 + 1; }

/// COBS-encodes bytes (no 0x00 in the output; the delimiter is not added).
/// @param data the input
/// @param size its length
/// @param out at least cobs_max_encoded_size(size) bytes
/// @return the encoded length
std::size_t cobs_encode(const std::uint8_t* data, std::size_t size, std::uint8_t* out) noexcept;

/// COBS-encodes bytes into a vector (no delimiter).
/// @param data the input
/// @return the encoding
std::vector<std::uint8_t> cobs_encode(const std::vector<std::uint8_t>& data);

/// Decodes a COBS frame (without its delimiter).
/// @param data the encoded bytes
/// @param size their number
/// @param out the output buffer (the decoded length is below `size`)
/// @param capacity its size
/// @return the decoded length, or an ErrorCode::parse error naming the byte
///         offset of a 0x00 inside the frame, a code byte pointing past its
///         end, an empty frame, or an output longer than `capacity`
Result<std::size_t> cobs_decode(const std::uint8_t* data, std::size_t size, std::uint8_t* out,
                                std::size_t capacity);

/// Splits a byte stream at 0x00 delimiters into frames of bounded length.
///
/// Bytes are buffered until a delimiter; empty frames (repeated delimiters,
/// which a sender may use to resynchronise) are skipped; a frame longer than
/// `max_frame` is dropped whole up to the next delimiter and counted. The
/// buffer is allocated once by the constructor; feed() allocates nothing.
class FrameSplitter {
 public:
  /// @param max_frame the longest frame accepted, bytes (the encoded length)
  explicit FrameSplitter(std::size_t max_frame) : max_(max_frame) { buf_.reserve(max_frame); }

  /// Feeds bytes; calls `on_frame(const std::uint8_t* frame, std::size_t size)`
  /// for every complete frame (valid until the call returns).
  /// @param data the bytes
  /// @param size their number
  /// @param on_frame the callback
  template <typename F>
  void feed(const std::uint8_t* data, std::size_t size, F&& on_frame) {
    for (std::size_t i = 0; i < size; ++i) {
      const std::uint8_t b = data[i];
      if (b == 0) {
        if (overflow_) {
          overflow_ = false;
        } else if (!buf_.empty()) {
          ++frames_;
          on_frame(static_cast<const std::uint8_t*>(buf_.data()), buf_.size());
        }
        buf_.clear();
      } else if (!overflow_) {
        if (buf_.size() == max_) {
          overflow_ = true;
          ++overlong_;
          buf_.clear();
        } else {
          buf_.push_back(b);
        }
      }
    }
  }
  /// Frames delivered so far.
  /// @return the count
  std::uint64_t frames() const noexcept { return frames_; }
  /// Frames dropped for exceeding max_frame.
  /// @return the count
  std::uint64_t overlong_frames() const noexcept { return overlong_; }
  /// Bytes buffered of an incomplete frame.
  /// @return the count
  std::size_t pending() const noexcept { return buf_.size(); }

 private:
  std::size_t max_;
  std::vector<std::uint8_t> buf_;
  bool overflow_ = false;
  std::uint64_t frames_ = 0;
  std::uint64_t overlong_ = 0;
};

}  // namespace imucal::ble
