// vmnav/core/memory/memory_file.hpp -- the memory file the robot boots from (docs/memory-format.md).
//
// Layout (all integers little-endian, floats IEEE-754 little-endian, written byte by byte):
//   header, 16 bytes:  "VMNM" | u16 version = 1 | u16 reserved = 0 | u32 payload size P |
//                      u32 CRC-32/ISO-HDLC of the P payload bytes
//   payload, P bytes:  camera (6 x f64: fx fy cx cy width height) | u16 image count |
//                      u16 reserved | u32 edge count | images (u16 keypoint count, u16 reserved,
//                      keypoints of 44 bytes: f32 u, f32 v, 8 x u32 descriptor, i32 debug id) |
//                      edges (12 bytes: u16 a, u16 b, u16 verified matches, u16 reserved,
//                      f32 weight)
// The loader reads a caller-provided byte buffer (no file I/O in the core) and trusts nothing.
// No heap.
#pragma once

#include <cstddef>
#include <cstdint>

#include "vmnav/core/memory/memory_types.hpp"

namespace vmnav::memory {

constexpr std::uint8_t kMemoryMagic[4] = {'V', 'M', 'N', 'M'};
constexpr std::uint16_t kMemoryFormatVersion = 1;
constexpr std::size_t kMemoryHeaderBytes = 16;
constexpr std::size_t kMemoryCameraBytes = std::size_t{6} * 8;
constexpr std::size_t kMemoryKeypointBytes = 4 + 4 + 4 * kDescriptorWords + 4;
constexpr std::size_t kMemoryEdgeBytes = 12;
static_assert(kMemoryKeypointBytes == 44, "file layout");

/// CRC-32/ISO-HDLC (the zlib/PNG/Ethernet CRC): reflected polynomial 0xEDB88320, initial value
/// 0xFFFFFFFF, final XOR 0xFFFFFFFF; crc32("123456789") = 0xCBF43926. Bitwise (no table:
/// 8 shifts per byte, 1 KiB of flash saved). `crc` chains calls: crc32(b, crc32(a)) is the
/// CRC of a followed by b; start with 0. data may be null only when size is 0.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

/// Bytes of the file that write_memory_file() produces for this memory (counts clamped to
/// the capacities). Never fails.
std::size_t memory_file_size(const VisualMemory& memory);

/// Serializes a valid memory into buffer[0 .. written). Bit-exact: loading the result gives
/// back the same numbers (floats are copied as their bit patterns; camera as f64).
/// Returns:
///   - Ok              written = memory_file_size(memory).
///   - NotLoaded       memory.valid is false (seal_memory() a memory built in RAM).
///   - validate_memory()'s status when the memory no longer passes it (changed after
///     seal_memory(): e.g. KeypointCapacityExceeded, EdgeToMissingNode); nothing written.
///   - InvalidArgument buffer null.
///   - BufferTooSmall  capacity < memory_file_size(memory) (nothing written).
/// On failure written = 0.
MemoryStatus write_memory_file(const VisualMemory& memory, std::uint8_t* buffer,
                               std::size_t capacity, std::size_t& written);

/// Parses and checks a memory file held in data[0 .. size) into `out`. Checks, in this order:
///   - data null                                     -> InvalidArgument
///   - size < 16                                     -> Truncated
///   - magic != "VMNM"                               -> BadMagic
///   - version != kMemoryFormatVersion               -> UnsupportedVersion
///   - header reserved != 0                          -> ValueOutOfRange
///   - size < 16 + P                                 -> Truncated
///   - size > 16 + P                                 -> SizeMismatch
///   - CRC-32 of the payload != header's             -> BadCrc
///   then, reading the payload with a bound check before every field:
///   - the payload ends before its contents          -> SizeMismatch
///   - image count 0 or > kMaxMemoryImages           -> ImageCapacityExceeded
///   - edge count > kMaxMemoryEdges                  -> EdgeCapacityExceeded
///   - keypoint count > kMaxKeypointsPerImage        -> KeypointCapacityExceeded
///   - bytes left after the last edge                -> SizeMismatch
///   then validate_memory() (NonFiniteValue, ValueOutOfRange, EdgeToMissingNode, InvalidEdge).
/// Returns Ok with out.valid = true; on any failure out is in the "not loaded" state
/// (VisualMemory::reset()). Time: one CRC pass plus one parse pass, O(size) + O(E^2) for the
/// duplicate-edge check.
MemoryStatus load_memory_file(const std::uint8_t* data, std::size_t size, VisualMemory& out);

}  // namespace vmnav::memory
