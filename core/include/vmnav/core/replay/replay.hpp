// vmnav/core/replay/replay.hpp -- golden replay: the navigator's inputs of a whole run (image
// path, parameters, every tick's tracked frame and time) and a hash of its outputs, so that
// any target (host gcc/clang at any -O, aarch64, the Cortex-M7 image) can re-run them and
// prove it computes the same bits (issue 6; toolchain/README.md).
//
// File (all little-endian, doubles as their IEEE-754 bit patterns):
//   header   "VMRP", u32 version (kVersion), u32 setup_bytes, u32 tick_count
//   setup    (setup_bytes) NavigatorParams, then the ImagePath (see replay.cpp for the order)
//   ticks    tick_count x { u32 record_bytes, f64 t, i32 count, count x {i32 id, f64 u, f64 v},
//                           u64 output hash of that tick }
//   trailer  u64 run hash = FNV-1a 64 over the tick hashes (8 bytes each, in order)
// Output hash of a tick: FNV-1a 64 over v (6 x f64 bits) and the status (state, fault, detail,
// interest set, visible / tracked / transferred counts, set_changed, V_an, V_s, V_theta,
// final_error, final_distance, min_border_margin_px as f64 bits).
//
// Reading is bounds-checked, with no heap and no I/O: from caller buffers, or streamed from a
// ByteSource the caller implements (fread on a host, SYS_READ over semihosting on a board).
// `run()` below is the whole replay (header, setup, every tick, trailer) in fixed memory: the
// setup is parsed as it streams, so no buffer of the file's size is ever needed.
#pragma once

#include <cstddef>
#include <cstdint>

#include "vmnav/core/nav/navigator.hpp"

namespace vmnav::replay {

constexpr std::uint32_t kVersion = 7;  ///< 2: resume rule, transition, outlier rejection; 3: input supervision; 4: ground pose filter; 5: track continuity; 6: the ground servo's heading bound; 7: its pose filter's reset
constexpr std::size_t kHeaderBytes = 16;
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;

enum class ReplayStatus : std::uint8_t {
  Ok = 0,
  Truncated,        ///< the buffer ends inside a field
  BadMagic,
  BadVersion,
  CapacityExceeded, ///< a count beyond the core's capacities
  BadValue,         ///< an enum or bool out of range, a size inconsistent with its contents
  TrailingBytes,    ///< bytes after the trailer (two files joined, or a tick count too small)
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

/// Where the bytes of a replay file come from, in order.
class ByteSource {
 public:
  /// Reads exactly n bytes into dst. Returns false when the source ends or fails first (the
  /// contents of dst are then unspecified).
  virtual bool read(std::uint8_t* dst, std::size_t n) = 0;

 protected:
  ByteSource() = default;
  ByteSource(const ByteSource&) = default;
  ByteSource& operator=(const ByteSource&) = default;
  ~ByteSource() = default;
};

/// A ByteSource over a buffer in memory.
class MemorySource final : public ByteSource {
 public:
  MemorySource(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  bool read(std::uint8_t* dst, std::size_t n) override;
  std::size_t left() const { return n_ - pos_; }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_{0};
};

/// Reads the setup section (exactly setup_bytes). Statuses: Ok, Truncated, CapacityExceeded,
/// BadValue (also when bytes remain after the path). On failure path.image_count = 0.
ReplayStatus read_setup(const std::uint8_t* p, std::size_t n, NavigatorParams& params, ImagePath& path);
/// The same, streamed: consumes exactly setup_bytes from src when the status is Ok.
ReplayStatus read_setup(ByteSource& src, std::uint32_t setup_bytes, NavigatorParams& params, ImagePath& path);

/// Reads one tick record (after its u32 record_bytes prefix: exactly record_bytes bytes).
/// Statuses: Ok, Truncated, CapacityExceeded (count > kMaxTrackedPoints), BadValue.
ReplayStatus read_tick(const std::uint8_t* p, std::size_t n, TrackedFrame& frame, double& t,
                       std::uint64_t& expected_hash);

/// Largest tick record (after its u32 length prefix) at the core's capacities.
constexpr std::size_t kMaxTickBytes = 8 + 4 + 20 * static_cast<std::size_t>(kMaxTrackedPoints) + 8;

/// Optional hooks around each navigator step (a board counts instructions per tick here;
/// vmnav-rerecord writes the recorded input with this build's output).
class TickObserver {
 public:
  /// The tick's recorded input, about to be stepped.
  virtual void before_step(std::uint32_t tick, const TrackedFrame& frame, double t) = 0;
  virtual void after_step(std::uint32_t tick, const NavOutput& out) = 0;

 protected:
  TickObserver() = default;
  TickObserver(const TickObserver&) = default;
  TickObserver& operator=(const TickObserver&) = default;
  ~TickObserver() = default;
};

/// All the memory a replay needs (about 90 kB at the default capacities): static storage on a
/// board, or a heap object on a host.
struct Workspace {
  ImagePath path;
  Navigator navigator;
  TrackedFrame frame;
  std::uint8_t tick_bytes[kMaxTickBytes];
};

/// Where a replay stopped, and what it found.
struct Result {
  ReplayStatus status{ReplayStatus::Ok};  ///< Ok: the file was read to its end, and ended there
  const char* section{""};                ///< on a file error: "header", "setup", "tick", "trailer"
  Status load{Status::Ok};                ///< Navigator::load on the recorded path and parameters
  std::uint32_t ticks{0};                 ///< ticks in the file (header)
  std::uint32_t ticks_run{0};             ///< ticks stepped
  Count path_images{0};
  std::uint64_t run_hash{kFnvOffset};     ///< computed here
  std::uint64_t recorded_run_hash{0};     ///< the file's trailer
  std::uint32_t mismatches{0};            ///< ticks whose output hash differs from the file's
  std::int64_t first_mismatch{-1};        ///< first such tick, -1 if none
  NavState final_state{NavState::Unloaded};

  /// The file was read completely and every output matched, bit for bit.
  bool match() const {
    return status == ReplayStatus::Ok && mismatches == 0 && run_hash == recorded_run_hash;
  }
};

/// Replays a whole file from src: loads the recorded path and parameters into a fresh
/// navigator, steps it on every recorded frame and compares each output hash. Stops at the
/// first file error (status + section). The source must end at the trailer: one more byte is
/// TrailingBytes (section "trailer"), not ignored. The observer may be null.
Result run(ByteSource& src, Workspace& ws, TickObserver* observer);

/// Little-endian decoding helpers (also used by the replay programs for the prefixes).
std::uint32_t load_u32(const std::uint8_t* p);
std::uint64_t load_u64(const std::uint8_t* p);

}  // namespace vmnav::replay
