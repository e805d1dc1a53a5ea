// vmnav/core/config.hpp -- the scalar type and every compile-time capacity of the core.
//
// The core never allocates: every container is sized by one of the constants below.
// Change them here (or with -D at configure time) and rebuild; nothing else needs editing.
// RAM use grows linearly with them (see README, "Budgets").
#pragma once

#include <cstdint>

namespace vmnav {

/// The scalar used throughout the core: double. (-DVMNAV_REAL_FLOAT=1 would make it float; that
/// does not build yet, and CMake refuses the option: see CMakeLists.txt.)
#if defined(VMNAV_REAL_FLOAT) && VMNAV_REAL_FLOAT
using Real = float;
#else
using Real = double;
#endif

/// Index/count type of the core (points, images, sets). Signed, to match Eigen's Index use.
using Count = std::int32_t;

#ifndef VMNAV_MAX_POINTS_PER_SET
#define VMNAV_MAX_POINTS_PER_SET 64
#endif
#ifndef VMNAV_MAX_TRACKED_POINTS
#define VMNAV_MAX_TRACKED_POINTS 256
#endif
#ifndef VMNAV_MAX_PATH_IMAGES
#define VMNAV_MAX_PATH_IMAGES 32
#endif
#ifndef VMNAV_MAX_POINTS_PER_IMAGE
#define VMNAV_MAX_POINTS_PER_IMAGE 128
#endif

/// Max points in one set M_i (correspondences between psi_i and psi_{i+1}).
/// Bounds the rows of the qualitative law: 1 + 2*kMaxPointsPerSet + 3.
constexpr Count kMaxPointsPerSet = VMNAV_MAX_POINTS_PER_SET;
/// Max points tracked in one camera frame (the tracker's output, the navigator's input).
constexpr Count kMaxTrackedPoints = VMNAV_MAX_TRACKED_POINTS;
/// Max images psi_0..psi_N in one image path (so at most kMaxPathImages-1 sets M_i).
constexpr Count kMaxPathImages = VMNAV_MAX_PATH_IMAGES;
/// Max interest points stored for one image of the path.
constexpr Count kMaxPointsPerImage = VMNAV_MAX_POINTS_PER_IMAGE;
/// Max correspondences one estimator call (homography, fundamental matrix) accepts.
constexpr Count kMaxCorrespondences = VMNAV_MAX_TRACKED_POINTS;

static_assert(kMaxPointsPerSet >= 4, "a set needs at least 4 points");
static_assert(kMaxPathImages >= 2, "a path has at least psi_0 and psi_N");
static_assert(kMaxCorrespondences >= 8, "the 8-point algorithm needs 8 points");

}  // namespace vmnav
