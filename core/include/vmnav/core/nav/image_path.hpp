// vmnav/core/nav/image_path.hpp -- the image path psi_0..psi_N and its sets M_i (METHOD.md 1.3).
//
// Loaded once (from the visual memory, or built by the simulation from key poses), then
// read-only for the navigator. Fixed capacity: kMaxPathImages images of at most
// kMaxPointsPerImage points; M_i holds at most kMaxPointsPerSet ids.
#pragma once

#include <limits>

#include "vmnav/core/nav/tracked_frame.hpp"
#include "vmnav/core/status.hpp"

namespace vmnav {

/// An interest point of a path image: id and pixel coordinates in that image.
/// The coordinates are stored as float, as a detector gives them and as the visual memory
/// keeps its keypoints: 12 bytes a point instead of 24, so that a path of kMaxPathImages x
/// kMaxPointsPerImage fits a 128 KiB microcontroller (README, "Budgets"). Rounding is below
/// 3e-5 px on a 640 px image; all computation is in Real.
struct PathImagePoint {
  PointId id{kInvalidPointId};
  float u{0.0f};
  float v{0.0f};

  Vec2 xp() const { return Vec2(static_cast<Real>(u), static_cast<Real>(v)); }
  /// Stores p rounded to float. A finite value beyond float's range is stored as +-inf (the
  /// conversion would be undefined behaviour), so validate_image_path reports it.
  void set_xp(const Vec2& p) {
    u = to_storage(p.x());
    v = to_storage(p.y());
  }

 private:
  static float to_storage(Real x) {
    constexpr Real kMax = static_cast<Real>(std::numeric_limits<float>::max());
    if (x > kMax) return std::numeric_limits<float>::infinity();
    if (x < -kMax) return -std::numeric_limits<float>::infinity();
    return static_cast<float>(x);  // NaN stays NaN
  }
};

/// One image psi_i of the path.
struct PathImage {
  Count count{0};
  PathImagePoint points[kMaxPointsPerImage];

  /// Index of the point with this id in `points`, or -1. Linear search, bounded by count.
  Count find(PointId id) const {
    for (Count k = 0; k < count && k < kMaxPointsPerImage; ++k)
      if (points[k].id == id) return k;
    return -1;
  }

  /// find(id), the search starting at index `hint` and wrapping round (at most count steps):
  /// the same index, as ids are unique within an image (validate_image_path). Looking up ids
  /// in this image's own order with hint = the last index found + 1, each search takes a step
  /// or two instead of ~count / 2 (the navigator's key_slot; a set's ids are in psi_i's order).
  Count find_from(PointId id, Count hint) const {
    const Count n = count < kMaxPointsPerImage ? count : kMaxPointsPerImage;
    if (n <= 0) return -1;
    Count k = hint >= 0 && hint < n ? hint : 0;
    for (Count step = 0; step < n; ++step) {
      if (points[k].id == id) return k;
      k = k + 1 < n ? k + 1 : 0;
    }
    return -1;
  }
};

/// M_i: the ids of the points matched between psi_i and psi_{i+1}.
struct PointSet {
  Count count{0};
  PointId ids[kMaxPointsPerSet];
};

/// The image path: N+1 images, N sets, the camera model the images were taken with.
struct ImagePath {
  Intrinsics K{};
  Real width{640};   ///< image width [px]; valid pixels are 0 <= u < width
  Real height{480};  ///< image height [px]
  Count image_count{0};                ///< N + 1
  PathImage images[kMaxPathImages];    ///< psi_0 .. psi_N
  PointSet sets[kMaxPathImages - 1];   ///< M_0 .. M_{N-1}; sets[i] links images[i], images[i+1]

  Count set_count() const { return image_count > 0 ? image_count - 1 : 0; }
};

/// Builds M_i for every i from the images: the ids present in both psi_i and psi_{i+1} whose
/// pixels are at least `margin_px` inside the image border in both (METHOD.md 6.3), at most
/// kMaxPointsPerSet of them (the first ones in psi_i's order).
/// Returns InvalidArgument (image_count < 2 or > kMaxPathImages, a count out of range, a
/// non-positive size), NonFiniteInput (a non-finite coordinate), TooFewPoints (some set has
/// fewer than 4 points: the path cannot be followed), Ok otherwise.
Status build_point_sets(ImagePath& path, Real margin_px);

/// Checks every count, size and coordinate of a path (used before the navigator accepts it).
/// Same statuses as build_point_sets, without modifying anything.
Status validate_image_path(const ImagePath& path);

}  // namespace vmnav
