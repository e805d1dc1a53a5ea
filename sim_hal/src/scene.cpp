#include "vmnav/sim/scene.hpp"

#include <cmath>

namespace vmnav::sim {

bool Plane::blocks(const Vec3& from, const Vec3& to) const {
  const Vec3 d = to - from;
  const Real den = normal.dot(d);
  if (std::abs(den) < 1e-12) return false;
  const Real s = normal.dot(centre - from) / den;
  if (!(s > 1e-6 && s < 1 - 1e-6)) return false;
  const Vec3 q = from + s * d - centre;
  return std::abs(q.dot(axis_u)) <= half_u && std::abs(q.dot(axis_v)) <= half_v;
}

int Scene::find(PointId id) const {
  for (std::size_t k = 0; k < points.size(); ++k)
    if (points[k].id == id) return static_cast<int>(k);
  return -1;
}

namespace {
Real u01(std::mt19937_64& g) { return static_cast<Real>(g() >> 11) * Real(1.0 / 9007199254740992.0); }
}  // namespace

void add_grid_points(Scene& scene, int plane, int rows, int cols, Real fill, Real jitter,
                     std::uint64_t seed, PointId& next_id) {
  const Plane& p = scene.planes[static_cast<std::size_t>(plane)];
  std::mt19937_64 g(seed);
  const Real cu = cols > 1 ? 2 * p.half_u * fill / (cols - 1) : 0;
  const Real cv = rows > 1 ? 2 * p.half_v * fill / (rows - 1) : 0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      Real a = cols > 1 ? -p.half_u * fill + c * cu : 0;
      Real b = rows > 1 ? -p.half_v * fill + r * cv : 0;
      if (jitter > 0) {
        a += (2 * u01(g) - 1) * jitter * cu;
        b += (2 * u01(g) - 1) * jitter * cv;
      }
      scene.points.push_back(ScenePoint{next_id++, p.centre + a * p.axis_u + b * p.axis_v, plane});
    }
  }
}

void add_random_points(Scene& scene, int plane, int count, Real fill, std::uint64_t seed,
                       PointId& next_id) {
  const Plane& p = scene.planes[static_cast<std::size_t>(plane)];
  std::mt19937_64 g(seed);
  for (int k = 0; k < count; ++k) {
    const Real a = (2 * u01(g) - 1) * p.half_u * fill;
    const Real b = (2 * u01(g) - 1) * p.half_v * fill;
    scene.points.push_back(ScenePoint{next_id++, p.centre + a * p.axis_u + b * p.axis_v, plane});
  }
}

Projection project_point(const Scene& scene, const Camera& cam, const Pose& T_wc, int index,
                         Real max_incidence_deg) {
  Projection pr;
  const ScenePoint& sp = scene.points[static_cast<std::size_t>(index)];
  const Vec3 Xc = T_wc.to_camera(sp.X);
  pr.Z = Xc.z();
  if (!(Xc.z() > cam.z_min)) return pr;
  pr.in_front = true;
  pr.xp = cam.K.to_pixel(Vec2(Xc.x() / Xc.z(), Xc.y() / Xc.z()));
  const bool inside = pr.xp.x() >= 0 && pr.xp.x() < cam.width && pr.xp.y() >= 0 && pr.xp.y() < cam.height;
  if (!inside) return pr;
  if (sp.size > 0) {
    const Real px = cam.K.fx * sp.size / Xc.z();
    if (cam.min_feature_px > 0 && px < cam.min_feature_px) return pr;
    if (cam.max_feature_px > 0 && px > cam.max_feature_px) return pr;
  }
  if (sp.plane >= 0) {
    const Plane& pl = scene.planes[static_cast<std::size_t>(sp.plane)];
    const Vec3 to_cam = T_wc.t - sp.X;
    const Real c = pl.normal.dot(to_cam) / to_cam.norm();
    if (!(c > 0)) return pr;  // back face
    const Real max_inc = max_incidence_deg * Real(M_PI) / 180;
    if (c < std::cos(max_inc)) return pr;  // grazing
  }
  if (cam.occlusion) {
    for (std::size_t k = 0; k < scene.planes.size(); ++k) {
      if (static_cast<int>(k) == sp.plane) continue;
      if (scene.planes[k].blocks(T_wc.t, sp.X)) return pr;
    }
  }
  pr.visible = true;
  return pr;
}

bool render_path_image(const Scene& scene, const Camera& cam, const Pose& T_wc,
                       Real max_incidence_deg, PathImage& out, std::vector<Real>* depths) {
  out.count = 0;
  if (depths) depths->clear();
  bool ok = true;
  for (std::size_t k = 0; k < scene.points.size(); ++k) {
    const Projection pr = project_point(scene, cam, T_wc, static_cast<int>(k), max_incidence_deg);
    if (!pr.visible) continue;
    if (out.count >= kMaxPointsPerImage) {
      ok = false;
      continue;
    }
    out.points[out.count].id = scene.points[k].id;
    out.points[out.count].set_xp(pr.xp);
    ++out.count;
    if (depths) depths->push_back(pr.Z);
  }
  return ok;
}

Real border_margin(const Camera& cam, const Vec2& xp) {
  return std::min(std::min(xp.x(), cam.width - xp.x()), std::min(xp.y(), cam.height - xp.y()));
}

Tracker::Tracker(const Scene& scene, const Camera& cam, Real noise_px, Real loss_rate,
                 std::uint64_t seed)
    : scene_(scene), cam_(cam), noise_px_(noise_px), loss_rate_(loss_rate), rng_(seed) {}

Real Tracker::uniform01() { return u01(rng_); }

void Tracker::set_handover(Real acquire_radius_px) {
  handover_ = acquire_radius_px > 0;
  acquire_radius_px_ = acquire_radius_px;
  started_ = false;
  followed_.assign(scene_.points.size(), 0);
}

int Tracker::followed_count() const {
  int n = 0;
  for (const std::uint8_t f : followed_) n += f;
  return n;
}

int Tracker::acquire(const Pose& T_wc, const Predictions& predictions) {
  if (!handover_) return 0;
  int started = 0;
  for (Count q = 0; q < predictions.count; ++q) {
    const PredictedPoint& p = predictions.points[q];
    const int k = scene_.find(p.id);
    if (k < 0 || followed_[static_cast<std::size_t>(k)]) continue;
    const Projection pr = project_point(scene_, cam_, T_wc, k, cam_.max_incidence_deg);
    if (!pr.visible) continue;
    if ((pr.xp - Vec2(p.u, p.v)).norm() > acquire_radius_px_) continue;
    followed_[static_cast<std::size_t>(k)] = 1;
    ++started;
  }
  return started;
}

int Tracker::track(const Pose& T_wc, TrackedFrame& frame) {
  frame.count = 0;
  int dropped = 0;
  const bool start = handover_ && !started_;
  started_ = started_ || handover_;
  for (std::size_t k = 0; k < scene_.points.size(); ++k) {
    const Projection pr = project_point(scene_, cam_, T_wc, static_cast<int>(k), cam_.max_incidence_deg);
    if (!pr.visible) {
      if (handover_) followed_[k] = 0;  // out of view: the track is gone
      continue;
    }
    if (start) followed_[k] = 1;
    // Fixed draws per visible point: 2 uniforms (Box-Muller) + 1 uniform (loss), whether used or not.
    const Real u1 = uniform01(), u2 = uniform01(), u3 = uniform01();
    Vec2 xp = pr.xp;
    if (noise_px_ > 0) {
      const Real r = std::sqrt(-2 * std::log(1 - u1));  // 1 - u1 in (0, 1]
      xp.x() += noise_px_ * r * std::cos(2 * Real(M_PI) * u2);
      xp.y() += noise_px_ * r * std::sin(2 * Real(M_PI) * u2);
      if (!(xp.x() >= 0 && xp.x() < cam_.width && xp.y() >= 0 && xp.y() < cam_.height)) {
        if (handover_) followed_[k] = 0;
        continue;
      }
    }
    if (loss_rate_ > 0 && u3 < loss_rate_) {
      if (handover_) followed_[k] = 0;
      continue;
    }
    if (outlier_rate_ > 0) {
      const Real u4 = uniform01(), u5 = uniform01(), u6 = uniform01();
      if (u4 < outlier_rate_) xp = Vec2(u5 * cam_.width, u6 * cam_.height);
    }
    if (handover_ && !followed_[k]) continue;  // visible, but nobody started a track on it
    if (frame.count >= kMaxTrackedPoints) {
      ++dropped;
      continue;
    }
    frame.points[frame.count].id = scene_.points[k].id;
    frame.points[frame.count].xp = xp;
    ++frame.count;
  }
  return dropped;
}

}  // namespace vmnav::sim
