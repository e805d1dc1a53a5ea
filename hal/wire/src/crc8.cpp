#include "vmnav/wire/crc8.hpp"

namespace vmnav::wire {

std::uint8_t crc8_autosar_update(std::uint8_t register_value, const std::uint8_t* data,
                                 std::uint32_t length) {
  if (data == nullptr) return register_value;
  std::uint8_t crc = register_value;
  for (std::uint32_t i = 0; i < length; ++i) {
    crc = static_cast<std::uint8_t>(crc ^ data[i]);
    // Bitwise (MSB first, not reflected): 8 shifts per byte, no table to keep in flash.
    for (int bit = 0; bit < 8; ++bit) {
      const bool msb = (crc & 0x80u) != 0;
      crc = static_cast<std::uint8_t>(crc << 1);
      if (msb) crc = static_cast<std::uint8_t>(crc ^ kCrc8AutosarPoly);
    }
  }
  return crc;
}

std::uint8_t crc8_autosar(const std::uint8_t* data, std::uint32_t length) {
  return static_cast<std::uint8_t>(crc8_autosar_update(kCrc8AutosarInit, data, length) ^
                                   kCrc8AutosarXorOut);
}

}  // namespace vmnav::wire
