// vmnav/core/bytes.hpp -- explicit little-endian encoding for the core's file formats (the
// memory file, the golden replay): a bounded writer and a reader that never reads past its
// buffer. No heap; doubles and floats travel as their IEEE-754 bit patterns.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace vmnav::bytes {

inline std::uint32_t load_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

inline std::uint64_t load_u64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(load_u32(p)) | (static_cast<std::uint64_t>(load_u32(p + 4)) << 32);
}

/// Writer into a buffer the caller has sized (no bounds check: compute the size first).
struct Writer {
  std::uint8_t* p;
  std::size_t pos;
  void u8(std::uint8_t v) { p[pos++] = v; }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v & 0xFFu));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) u8(static_cast<std::uint8_t>((v >> (8 * k)) & 0xFFu));
  }
  void u64(std::uint64_t v) {
    for (int k = 0; k < 8; ++k) u8(static_cast<std::uint8_t>((v >> (8 * k)) & 0xFFu));
  }
  void f32(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);  // the bit pattern, not a value conversion
    u32(bits);
  }
  void f64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
  }
};

/// Reader that never reads past `size`: every read checks first and latches ok = false (the
/// values read after that are 0).
struct Reader {
  const std::uint8_t* p;
  std::size_t size;
  std::size_t pos;
  bool ok;
  bool have(std::size_t n) {
    if (!ok || size - pos < n) ok = false;  // pos <= size always holds
    return ok;
  }
  std::size_t left() const { return size - pos; }
  std::uint8_t u8() { return have(1) ? p[pos++] : std::uint8_t(0); }
  std::uint16_t u16() {
    if (!have(2)) return 0;
    const std::uint16_t v = static_cast<std::uint16_t>(p[pos] | (p[pos + 1] << 8));
    pos += 2;
    return v;
  }
  std::uint32_t u32() {
    if (!have(4)) return 0;
    const std::uint32_t v = load_u32(p + pos);
    pos += 4;
    return v;
  }
  std::uint64_t u64() {
    if (!have(8)) return 0;
    const std::uint64_t v = load_u64(p + pos);
    pos += 8;
    return v;
  }
  float f32() {
    const std::uint32_t bits = u32();
    float v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  double f64() {
    const std::uint64_t bits = u64();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
};

}  // namespace vmnav::bytes
