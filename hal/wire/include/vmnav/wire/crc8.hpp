// vmnav/wire/crc8.hpp -- CRC-8/AUTOSAR (the CRC of AUTOSAR E2E profile 2).
//
// Parameters: width 8, polynomial 0x2F, initial value 0xFF, no input/output reflection,
// final XOR 0xFF. Check value: crc8_autosar("123456789") = 0xDF.
#pragma once

#include <cstdint>

namespace vmnav::wire {

constexpr std::uint8_t kCrc8AutosarPoly = 0x2F;
constexpr std::uint8_t kCrc8AutosarInit = 0xFF;
constexpr std::uint8_t kCrc8AutosarXorOut = 0xFF;
constexpr std::uint8_t kCrc8AutosarCheck = 0xDF;

/// Continues a CRC-8/AUTOSAR computation: `register_value` is the raw register (start with
/// kCrc8AutosarInit, XOR with kCrc8AutosarXorOut at the end). Bounded by `length`.
std::uint8_t crc8_autosar_update(std::uint8_t register_value, const std::uint8_t* data,
                                 std::uint32_t length);

/// CRC-8/AUTOSAR of `length` bytes (init and final XOR applied). A null `data` with
/// length 0 is allowed (returns the CRC of the empty message, 0x00).
std::uint8_t crc8_autosar(const std::uint8_t* data, std::uint32_t length);

}  // namespace vmnav::wire
