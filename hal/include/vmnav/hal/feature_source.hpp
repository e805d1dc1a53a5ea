// vmnav/hal/feature_source.hpp -- where the tracked points of the current camera frame come
// from (a tracker on the robot, a simulator over a socket, a replay file).
#pragma once

#include <cstdint>

#include "vmnav/core/nav/tracked_frame.hpp"
#include "vmnav/hal/clock.hpp"

namespace vmnav::hal {

enum class FeatureResult : std::uint8_t {
  NewFrame = 0,  ///< `frame` and `capture_time` hold a frame not returned before
  NoNewFrame,    ///< nothing new since the last call (outputs untouched)
  EndOfStream,   ///< the source ended (replay finished, peer closed); nothing more will come
  Malformed,     ///< a frame arrived but was invalid (counted, dropped; outputs untouched)
  Error,         ///< the source failed (outputs untouched)
};

const char* to_string(FeatureResult r);

/// Non-blocking: poll() returns at once. When several frames are pending, the newest is
/// returned and the older ones are dropped (the controller acts on the latest view).
class FeatureSource {
 public:
  /// capture_time: when the camera took the frame [ns] (the source's time base).
  virtual FeatureResult poll(TrackedFrame& frame, Nanoseconds& capture_time) = 0;

 protected:
  ~FeatureSource() = default;
};

}  // namespace vmnav::hal
