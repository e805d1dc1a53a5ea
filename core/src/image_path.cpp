#include "vmnav/core/nav/image_path.hpp"

namespace vmnav {
namespace {

bool inside_with_margin(const ImagePath& path, const Vec2& xp, Real margin_px) {
  return xp.x() >= margin_px && xp.x() <= path.width - margin_px && xp.y() >= margin_px &&
         xp.y() <= path.height - margin_px;
}

Status validate_shape(const ImagePath& path) {
  if (path.image_count < 2 || path.image_count > kMaxPathImages) return Status::InvalidArgument;
  if (!is_finite(path.width) || !is_finite(path.height) || !is_finite(path.K.fx) ||
      !is_finite(path.K.fy) || !is_finite(path.K.cx) || !is_finite(path.K.cy))
    return Status::NonFiniteInput;
  if (!(path.width > 0) || !(path.height > 0) || !(path.K.fx > 0) || !(path.K.fy > 0))
    return Status::InvalidArgument;
  for (Count i = 0; i < path.image_count; ++i) {
    const PathImage& img = path.images[i];
    if (img.count < 0 || img.count > kMaxPointsPerImage) return Status::InvalidArgument;
    for (Count k = 0; k < img.count; ++k) {
      if (!all_finite(img.points[k].xp())) return Status::NonFiniteInput;
      if (img.points[k].id < 0) return Status::InvalidArgument;
      for (Count m = 0; m < k; ++m)  // ids unique within an image
        if (img.points[m].id == img.points[k].id) return Status::InvalidArgument;
    }
  }
  return Status::Ok;
}

}  // namespace

Status validate_image_path(const ImagePath& path) {
  const Status s = validate_shape(path);
  if (s != Status::Ok) return s;
  for (Count i = 0; i < path.set_count(); ++i) {
    const PointSet& set = path.sets[i];
    if (set.count < 0 || set.count > kMaxPointsPerSet) return Status::InvalidArgument;
    if (set.count < 4) return Status::TooFewPoints;
    for (Count k = 0; k < set.count; ++k) {
      if (path.images[i].find(set.ids[k]) < 0 || path.images[i + 1].find(set.ids[k]) < 0)
        return Status::InvalidArgument;  // M_i must be points of both psi_i and psi_{i+1}
    }
  }
  return Status::Ok;
}

Status build_point_sets(ImagePath& path, Real margin_px) {
  if (!is_finite(margin_px)) return Status::NonFiniteInput;
  if (margin_px < 0) return Status::InvalidArgument;
  const Status s = validate_shape(path);
  if (s != Status::Ok) return s;
  Status result = Status::Ok;
  for (Count i = 0; i < path.set_count(); ++i) {
    const PathImage& a = path.images[i];
    const PathImage& b = path.images[i + 1];
    PointSet& set = path.sets[i];
    set.count = 0;
    for (Count k = 0; k < a.count && set.count < kMaxPointsPerSet; ++k) {
      const Count kb = b.find(a.points[k].id);
      if (kb < 0) continue;
      if (!inside_with_margin(path, a.points[k].xp(), margin_px)) continue;
      if (!inside_with_margin(path, b.points[kb].xp(), margin_px)) continue;
      set.ids[set.count++] = a.points[k].id;
    }
    if (set.count < 4) result = Status::TooFewPoints;
  }
  return result;
}

}  // namespace vmnav
