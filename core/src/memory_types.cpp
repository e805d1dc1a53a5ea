// The checks shared by the file loader and memories built in RAM (memory_types.hpp).
#include "vmnav/core/memory/memory_types.hpp"

#include "vmnav/core/types.hpp"

namespace vmnav::memory {
namespace {

bool finite_float(float x) { return x - x == x - x; }  // NaN or Inf: x - x is NaN

MemoryStatus validate_camera(const MemoryCamera& c) {
  if (!is_finite(c.fx) || !is_finite(c.fy) || !is_finite(c.cx) || !is_finite(c.cy) ||
      !is_finite(c.width) || !is_finite(c.height))
    return MemoryStatus::NonFiniteValue;
  if (!(c.fx > 0) || !(c.fy > 0) || !(c.width > 0) || !(c.height > 0) || c.width > 65535 ||
      c.height > 65535)
    return MemoryStatus::ValueOutOfRange;
  return MemoryStatus::Ok;
}

MemoryStatus validate_image(const KeypointList& img, const MemoryCamera& cam) {
  if (img.count < 0 || img.count > kMaxKeypointsPerImage) return MemoryStatus::KeypointCapacityExceeded;
  for (Count k = 0; k < img.count; ++k) {
    const Keypoint& p = img.points[k];
    if (!finite_float(p.u) || !finite_float(p.v)) return MemoryStatus::NonFiniteValue;
    // A memory image only holds what its camera saw.
    if (!(p.u >= 0) || !(static_cast<Real>(p.u) < cam.width) || !(p.v >= 0) ||
        !(static_cast<Real>(p.v) < cam.height))
      return MemoryStatus::ValueOutOfRange;
  }
  return MemoryStatus::Ok;
}

}  // namespace

MemoryStatus validate_memory(const VisualMemory& m) {
  if (m.image_count < 1 || m.image_count > kMaxMemoryImages) return MemoryStatus::ImageCapacityExceeded;
  if (m.edge_count < 0 || m.edge_count > kMaxMemoryEdges) return MemoryStatus::EdgeCapacityExceeded;
  MemoryStatus s = validate_camera(m.camera);
  if (s != MemoryStatus::Ok) return s;
  for (Count i = 0; i < m.image_count; ++i) {
    s = validate_image(m.images[i], m.camera);
    if (s != MemoryStatus::Ok) return s;
  }
  for (Count e = 0; e < m.edge_count; ++e) {
    const MemoryEdge& edge = m.edges[e];
    if (edge.a >= m.image_count || edge.b >= m.image_count) return MemoryStatus::EdgeToMissingNode;
    if (edge.a == edge.b || edge.verified_matches == 0 || edge.reserved != 0)
      return MemoryStatus::InvalidEdge;
    if (!finite_float(edge.weight)) return MemoryStatus::NonFiniteValue;
    if (!(edge.weight > 0)) return MemoryStatus::InvalidEdge;
    for (Count f = 0; f < e; ++f) {  // O(E^2 / 2): once, at load
      const MemoryEdge& o = m.edges[f];
      if ((o.a == edge.a && o.b == edge.b) || (o.a == edge.b && o.b == edge.a))
        return MemoryStatus::InvalidEdge;
    }
  }
  return MemoryStatus::Ok;
}

MemoryStatus seal_memory(VisualMemory& m) {
  const MemoryStatus s = validate_memory(m);
  m.valid = (s == MemoryStatus::Ok);
  return s;
}

MemoryStatus validate_keypoints(const KeypointList& list) {
  if (list.count < 0 || list.count > kMaxKeypointsPerImage) return MemoryStatus::BadKeypoints;
  for (Count k = 0; k < list.count; ++k)
    if (!finite_float(list.points[k].u) || !finite_float(list.points[k].v))
      return MemoryStatus::BadKeypoints;
  return MemoryStatus::Ok;
}

}  // namespace vmnav::memory
