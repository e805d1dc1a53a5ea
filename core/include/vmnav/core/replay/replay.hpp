// vmnav/core/replay/replay.hpp -- golden replay: the navigator's inputs of a whole run (image
// path, parameters, every tick's tracked frame and time) and a hash of its outputs, so that
// any target (host gcc/clang at any -O, aarch64, the Cortex-M7 image) can re-run them and
// prove it computes the same bits (issue 6, docs/replay-format.md).
//
// File (all little-endian, doubles as their IEEE-754 bit patterns):
//   header   "VMRP", u32 version = 1, u32 setup_bytes, u32 tick_count
//   setup    (setup_bytes) NavigatorParams, then the ImagePath (see replay.cpp for the order)
//   ticks    tick_count x { u32 record_bytes, f64 t, i32 count, count x {i32 id, f64 u, f64 v},
//                           u64 output hash of that tick }
//   trailer  u64 run hash = FNV-1a 64 over the tick hashes (8 bytes each, in order)
// Output hash of a tick: FNV-1a 64 over v (6 x f64 bits) and the status (state, fault, detail,
// interest set, visible / tracked / transferred counts, set_changed, V_an, V_s, V_theta,
// final_error, final_distance, min_border_margin_px as f64 bits).
//
// Reading is from caller buffers, bounds-checked: no heap, no I/O (the caller reads the file:
// fread on a host or over semihosting).
#pragma once

#include <cstddef>
#include <cstdint>

#include "vmnav/core/nav/navigator.hpp"

namespace vmnav::replay {

constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 16;
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;

enum class ReplayStatus : std::uint8_t {
  Ok = 0,
  Truncated,        ///< the buffer ends inside a field
  BadMagic,
  BadVersion,
  CapacityExceeded, ///< a count beyond the core's capacities
  BadValue,         ///< an enum or bool out of range, a size inconsistent with its contents
};
const char* to_string(ReplayStatus s);

/// FNV-1a 64, byte by byte (the same on every target).
struct Fnv1a64 {
  std::uint64_t h{kFnvOffset};
  void bytes(const std::uint8_t* p, std::size_t n);
  void u64(std::uint64_t v);   ///< little-endian
  void f64(double v);          ///< bit pattern, little-endian
  void i32(std::int32_t v);
};

/// The tick's output hash (see the header comment).
std::uint64_t hash_output(const NavOutput& out);

struct Header {
  std::uint32_t setup_bytes{0};
  std::uint32_t tick_count{0};
};

/// Reads the 16-byte header. Statuses: Ok, Truncated (n < 16), BadMagic, BadVersion.
ReplayStatus read_header(const std::uint8_t* p, std::size_t n, Header& out);

/// Reads the setup section (exactly setup_bytes). Statuses: Ok, Truncated, CapacityExceeded,
/// BadValue (also when bytes remain after the path). On failure path.image_count = 0.
ReplayStatus read_setup(const std::uint8_t* p, std::size_t n, NavigatorParams& params, ImagePath& path);

/// Reads one tick record (after its u32 record_bytes prefix: exactly record_bytes bytes).
/// Statuses: Ok, Truncated, CapacityExceeded (count > kMaxTrackedPoints), BadValue.
ReplayStatus read_tick(const std::uint8_t* p, std::size_t n, TrackedFrame& frame, double& t,
                       std::uint64_t& expected_hash);

/// Little-endian decoding helpers (also used by the replay programs for the prefixes).
std::uint32_t load_u32(const std::uint8_t* p);
std::uint64_t load_u64(const std::uint8_t* p);

}  // namespace vmnav::replay
