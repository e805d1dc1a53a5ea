// vmnav/core/nav/tracked_frame.hpp -- what the point tracker hands the navigator each frame.
#pragma once

#include "vmnav/core/types.hpp"

namespace vmnav {

/// Stable identifier of a 3D interest point (shared by the tracker and the image path).
using PointId = std::int32_t;
constexpr PointId kInvalidPointId = -1;

/// One tracked point: its id and its pixel coordinates in the current image.
struct TrackedPoint {
  PointId id{kInvalidPointId};
  Vec2 xp{Vec2::Zero()};  ///< pixel coordinates (u right, v down), K of the path
};

/// The tracker's output for one camera frame. Fixed capacity; `count` valid entries.
/// Ids must be unique within a frame (the navigator reports duplicates as bad input).
struct TrackedFrame {
  Count count{0};
  TrackedPoint points[kMaxTrackedPoints];
};

}  // namespace vmnav
