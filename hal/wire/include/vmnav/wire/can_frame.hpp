// vmnav/wire/can_frame.hpp -- a classic CAN 2.0 data frame, as the wire format produces it.
//
// Portable (no OS headers): the encoder, the reference receiver and every CAN port use it.
#pragma once

#include <cstdint>

namespace vmnav::wire {

/// Largest payload of a classic CAN frame [bytes].
constexpr std::uint8_t kCanMaxDataLength = 8;
/// Largest standard (11-bit) identifier.
constexpr std::uint32_t kCanMaxStandardId = 0x7FF;

struct CanFrame {
  std::uint32_t id{0};        ///< 11-bit standard identifier (extended ids are not used)
  std::uint8_t length{0};     ///< data length code, 0..8
  std::uint8_t data[kCanMaxDataLength]{};
};

}  // namespace vmnav::wire
