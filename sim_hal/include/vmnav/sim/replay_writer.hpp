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

}  // namespace vmnav::sim
