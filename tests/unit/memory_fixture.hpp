// Test fixture of the visual-memory tests (core only, no sim_hal): a seeded synthetic world
// (points on two walls and a floor), views of it as keypoint lists with hashed descriptors and
// seeded bit noise, and small memories built from those views. Host test code (allocates).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "synthetic.hpp"
#include "vmnav/core/memory/matching.hpp"
#include "vmnav/core/memory/memory_types.hpp"

namespace vmnav::memtest {

using memory::Descriptor;
using memory::KeypointList;
using memory::VisualMemory;

/// Base descriptor of point `id` (SplitMix64 words).
inline Descriptor descriptor_of(std::int32_t id, std::uint64_t seed) {
  Descriptor d;
  std::uint64_t x = memory::mix64(seed ^ (static_cast<std::uint64_t>(id) * 0x9E3779B97F4A7C15ull));
  for (int w = 0; w < memory::kDescriptorWords; ++w) {
    x = memory::mix64(x + static_cast<std::uint64_t>(w));
    d.words[w] = static_cast<std::uint32_t>(x >> 16);
  }
  return d;
}

/// `flips` distinct random bits of d flipped.
inline void flip_bits(Descriptor& d, int flips, memory::Pcg32& rng) {
  std::uint32_t chosen[memory::kDescriptorWords] = {};
  for (int f = 0; f < flips; ++f) {
    std::uint32_t bit = rng.below(256);
    while (chosen[bit >> 5] & (1u << (bit & 31u))) bit = (bit + 1) % 256;
    chosen[bit >> 5] |= 1u << (bit & 31u);
    d.words[bit >> 5] ^= 1u << (bit & 31u);
  }
}

/// A world of points: a back wall (z = 6), a left wall (x = -2) and a floor (y = 1.2).
struct World {
  std::vector<Vec3> X;
  std::uint64_t descriptor_seed{77};
};

inline World make_world(std::uint64_t seed, int per_surface = 120) {
  test::Rng rng(seed);
  World w;
  for (int k = 0; k < per_surface; ++k) [&] { const auto r1 = rng.uniform(-1.5, 1.2); const auto r0 = rng.uniform(-3, 9); return w.X.emplace_back(r0, r1, 6.0); }();
  for (int k = 0; k < per_surface; ++k) [&] { const auto r2 = rng.uniform(1, 6); const auto r1 = rng.uniform(-1.5, 1.2); return w.X.emplace_back(-2.0, r1, r2); }();
  for (int k = 0; k < per_surface; ++k) [&] { const auto r2 = rng.uniform(1, 6); const auto r0 = rng.uniform(-2, 9); return w.X.emplace_back(r0, 1.2, r2); }();
  return w;
}

/// Camera at (x, 0, 0) looking along +z, yawed by `yaw` (rad, about y).
inline test::Pose camera_at(Real x, Real yaw = 0) {
  test::Pose p;
  p.cRw = test::axis_angle(Vec3(0, 1, 0), yaw).transpose();
  p.ctw = -(p.cRw * Vec3(x, 0, 0));
  return p;
}

struct ViewOptions {
  int flips{8};
  double random_fraction{0};   ///< descriptor replaced by random bits
  double swapped_fraction{0};  ///< descriptor of another world point
};

/// Keypoints of the world seen from `pose` (640 x 480, K default), scene order, capped.
inline void render_view(const World& w, const test::Pose& pose, std::uint64_t view_seed,
                        const ViewOptions& opt, KeypointList& out) {
  const Intrinsics K;
  out.count = 0;
  for (std::size_t i = 0; i < w.X.size() && out.count < memory::kMaxKeypointsPerImage; ++i) {
    Vec2 xn;
    if (!test::project(pose, w.X[i], xn)) continue;
    if (pose.to_camera(w.X[i]).z() < 0.3) continue;
    const Vec2 xp = K.to_pixel(xn);
    if (!(xp.x() >= 0 && xp.x() < 640 && xp.y() >= 0 && xp.y() < 480)) continue;
    memory::Pcg32 rng(memory::mix64(view_seed * 1000003u + i));
    memory::Keypoint& kp = out.points[out.count++];
    kp.u = static_cast<float>(xp.x());
    kp.v = static_cast<float>(xp.y());
    if (!(kp.u < 640.0f)) kp.u = 639.99f;
    if (!(kp.v < 480.0f)) kp.v = 479.99f;
    kp.debug_id = static_cast<std::int32_t>(i);
    const double r1 = (rng.next() + 0.5) / 4294967296.0, r2 = (rng.next() + 0.5) / 4294967296.0;
    const std::uint32_t other = rng.below(static_cast<std::uint32_t>(w.X.size()));
    if (r1 < opt.random_fraction) {
      for (auto& word : kp.descriptor.words) word = rng.next();
    } else {
      const std::int32_t src = r2 < opt.swapped_fraction && other != i ? static_cast<std::int32_t>(other)
                                                                      : static_cast<std::int32_t>(i);
      kp.descriptor = descriptor_of(src, w.descriptor_seed);
    }
    flip_bits(kp.descriptor, opt.flips, rng);
  }
}

/// A memory of views at x = 0, step, 2 step, ... (count views), chain edges i - i+1 with the
/// given weight, plus the extra edges. Sealed.
inline std::unique_ptr<VisualMemory> make_line_memory(const World& w, int count, Real step,
                                                      float weight = 1.5f) {
  auto m = std::make_unique<VisualMemory>();
  m->reset();
  m->image_count = count;
  for (int i = 0; i < count; ++i) render_view(w, camera_at(step * i), 1000 + i, ViewOptions{}, m->images[i]);
  m->edge_count = 0;
  for (int i = 0; i + 1 < count; ++i) {
    memory::MemoryEdge& e = m->edges[m->edge_count++];
    e.a = static_cast<std::uint16_t>(i);
    e.b = static_cast<std::uint16_t>(i + 1);
    e.verified_matches = 30;
    e.weight = weight;
  }
  memory::seal_memory(*m);
  return m;
}

}  // namespace vmnav::memtest
