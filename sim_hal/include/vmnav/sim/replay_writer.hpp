// vmnav/sim/replay_writer.hpp -- writes golden replay files (core/include/vmnav/core/replay/
// replay.hpp): the navigator's inputs of a run and its output hashes. Host only.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vmnav/core/replay/replay.hpp"

namespace vmnav::sim {

class ReplayWriter {
 public:
  /// The run's setup: the navigator's parameters and the image path it was loaded with.
  ReplayWriter(const NavigatorParams& params, const ImagePath& path);
  /// One tick: the navigator's input and its output.
  void add_tick(const TrackedFrame& frame, Real t, const NavOutput& out);
  /// The whole file; throws std::runtime_error on an I/O error.
  void save(const std::string& file) const;
  std::vector<std::uint8_t> bytes() const;
  std::uint64_t run_hash() const { return run_.h; }
  std::uint32_t ticks() const { return ticks_; }

 private:
  std::vector<std::uint8_t> setup_;
  std::vector<std::uint8_t> ticks_bytes_;
  std::uint32_t ticks_{0};
  replay::Fnv1a64 run_;
};

/// The recording's inputs (parameters, image path, every tick's frame and time) stepped through
/// this build's navigator and written with its outputs: a golden recording brought up to date
/// after a deliberate change of the core's outputs (the frames stay those recorded, so the run
/// is open loop from the first tick whose output differs). A recording this build made comes
/// back byte for byte. Throws std::runtime_error when the recording does not read to its end.
struct Rerecorded {
  std::vector<std::uint8_t> bytes;  ///< the recording brought up to date
  std::uint32_t ticks{0};
  std::uint32_t changed{0};         ///< ticks whose output differs from the recorded one
  std::int64_t first_changed{-1};   ///< the first of them, -1 if none
};
Rerecorded rerecord(const std::vector<std::uint8_t>& recording);

}  // namespace vmnav::sim
