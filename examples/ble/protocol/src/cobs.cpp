// Consistent Overhead Byte Stuffing.
#include "imucal_ble/cobs.hpp"

#include <string>

namespace imucal::ble {

std::size_t cobs_encode(const std::uint8_t* data, std::size_t size, std::uint8_t* out) noexcept {
  std::size_t o = 1, code_pos = 0;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == 0) {
      out[code_pos] = code;
      code_pos = o++;
      code = 1;
    } else {
      out[o++] = data[i];
      if (++code == 0xFF) {
        out[code_pos] = code;
        if (i + 1 == size) return o;  // a full block ends the input: no code byte follows
        code_pos = o++;
        code = 1;
      }
    }
  }
  out[code_pos] = code;
  return o;
}

std::vector<std::uint8_t> cobs_encode(const std::vector<std::uint8_t>& data) {
  std::vector<std::uint8_t> out(cobs_max_encoded_size(data.size()));
  out.resize(cobs_encode(data.data(), data.size(), out.data()));
  return out;
}

Result<std::size_t> cobs_decode(const std::uint8_t* data, std::size_t size, std::uint8_t* out,
                                std::size_t capacity) {
  if (size == 0) return make_error(ErrorCode::parse, "COBS: empty frame");
  std::size_t i = 0, o = 0;
  auto too_long = [&] {
    return make_error(ErrorCode::parse,
                      "COBS: frame decodes to more than " + std::to_string(capacity) + " bytes");
  };
  while (i < size) {
    const std::uint8_t code = data[i];
    if (code == 0)
      return make_error(ErrorCode::parse,
                        "COBS: 0x00 inside the frame at byte " + std::to_string(i));
    if (i + code > size)
      return make_error(ErrorCode::parse, "COBS: code byte " + std::to_string(code) + " at byte " +
                                              std::to_string(i) + " points past the end of the " +
                                              std::to_string(size) + "-byte frame");
    ++i;
    for (std::uint8_t k = 1; k < code; ++k, ++i) {
      if (data[i] == 0)
        return make_error(ErrorCode::parse,
                          "COBS: 0x00 inside the frame at byte " + std::to_string(i));
      if (o >= capacity) return too_long();
      out[o++] = data[i];
    }
    if (code != 0xFF && i < size) {
      if (o >= capacity) return too_long();
      out[o++] = 0;
    }
  }
  return o;
}

}  // namespace imucal::ble
