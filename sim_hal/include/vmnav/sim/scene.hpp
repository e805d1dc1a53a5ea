// vmnav/sim/scene.hpp -- the simulated world (planes carrying interest points) and the camera.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "vmnav/core/nav/image_path.hpp"
#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/core/nav/tracked_frame.hpp"
#include "vmnav/sim/se3.hpp"

namespace vmnav::sim {

/// A rectangle: centre, unit normal (the visible side), two unit in-plane axes, half sizes.
struct Plane {
  std::string name;
  Vec3 centre{Vec3::Zero()};
  Vec3 normal{Vec3::UnitZ()};
  Vec3 axis_u{Vec3::UnitX()};
  Vec3 axis_v{Vec3::UnitY()};
  Real half_u{1}, half_v{1};
  /// True when the ray from `from` to `to` crosses the rectangle strictly between the two
  /// (fractions (eps, 1-eps) of the segment): used for occlusion.
  bool blocks(const Vec3& from, const Vec3& to) const;
};

/// An interest point with its stable id; plane = index in Scene::planes, -1 for a free point.
/// size: physical size of the feature [m] (0 = always detectable). With the camera's
/// min_feature_px / max_feature_px, a point is detected only when its projected size
/// f * size / Z lies in that range (an interest point exists at a scale: fine details appear
/// only from close, so a path image taken close to the object holds points not seen from far).
struct ScenePoint {
  PointId id{kInvalidPointId};
  Vec3 X{Vec3::Zero()};
  int plane{-1};
  Real size{0};
};

struct Scene {
  std::vector<Plane> planes;
  std::vector<ScenePoint> points;  ///< ids unique; order = projection order
  /// Index of the point with this id in `points`, or -1.
  int find(PointId id) const;
};

/// Grid of rows x cols points covering `fill` of the rectangle (centred), each jittered by up
/// to `jitter` of a cell (uniform, seeded). Appends to scene.points with ids next_id, next_id+1...
void add_grid_points(Scene& scene, int plane, int rows, int cols, Real fill, Real jitter,
                     std::uint64_t seed, PointId& next_id);
/// `count` uniformly random points over `fill` of the rectangle (seeded).
void add_random_points(Scene& scene, int plane, int count, Real fill, std::uint64_t seed,
                       PointId& next_id);

/// Pinhole camera: x_p = K (X/Z, Y/Z), image [0,width) x [0,height).
struct Camera {
  Intrinsics K{};
  Real width{640}, height{480};
  Real z_min{0.05};               ///< points closer than this along the optical axis: not seen [m]
  Real max_incidence_deg{80};     ///< angle between the plane normal and the viewing ray [deg]
  bool occlusion{true};           ///< a point hidden behind another plane is not seen
  Real min_feature_px{0};         ///< detection scale range of sized points [px]; 0 = off
  Real max_feature_px{0};         ///< 0 = no upper limit
};

/// True projection of one point (no noise). visible = in front, inside the image, front-facing,
/// incidence below the limit, not occluded.
struct Projection {
  bool in_front{false};   ///< Z > z_min
  bool visible{false};
  Vec2 xp{Vec2::Zero()};  ///< pixel (valid when in_front)
  Real Z{0};              ///< depth in the camera frame [m]
};

Projection project_point(const Scene& scene, const Camera& cam, const Pose& T_wc, int index,
                         Real max_incidence_deg);

/// Renders one noise-free view into a path image (every visible point), and its depths.
/// Returns false when there are more visible points than kMaxPointsPerImage (extra ones dropped).
bool render_path_image(const Scene& scene, const Camera& cam, const Pose& T_wc,
                       Real max_incidence_deg, PathImage& out, std::vector<Real>* depths);

/// Distance of a pixel to the nearest image border [px] (negative outside the image).
Real border_margin(const Camera& cam, const Vec2& xp);

/// The simulated tracker: projects the scene, adds seeded Gaussian pixel noise and drops points
/// with the given loss probability (a fresh draw every frame). Deterministic: the random
/// stream is std::mt19937_64(seed), consumed in point order, with a fixed number of draws per
/// visible point (Box-Muller from the raw 64-bit outputs, no std::*_distribution).
class Tracker {
 public:
  Tracker(const Scene& scene, const Camera& cam, Real noise_px, Real loss_rate, std::uint64_t seed);
  /// Fills `frame` (points in scene order). Returns the number of visible points dropped
  /// because the frame is full (kMaxTrackedPoints).
  int track(const Pose& T_wc, TrackedFrame& frame);
  /// Wrong tracks: each delivered point is, with this probability, moved to a uniformly random
  /// pixel of the image (a tracker's false match). 0 (default) draws nothing extra, so the
  /// noise and loss sequences of a seed do not change.
  void set_outlier_rate(Real rate) { outlier_rate_ = rate; }
  /// Handover (sim.handover_radius_px > 0): a tracker that follows only the points it was
  /// started on, as a real one does, instead of every visible point by its true id. The
  /// first frame starts it on every point then visible (psi_0 is that view); afterwards a
  /// point is delivered only while followed, and stops being followed when it leaves the view
  /// or is lost (loss_rate, noise off the image). acquire() starts following a predicted
  /// point. The random draws per visible point are the same as without handover.
  void set_handover(Real acquire_radius_px);
  /// Handover: starts following each predicted point (Navigator::predictions()) not followed
  /// yet, visible from T_wc (the pose of the frame the prediction was made on) and truly
  /// within the acquire radius of the prediction: a tracker seeded there converges onto it.
  /// A prediction of an id the scene does not have (a fresh chain label) or too far off is
  /// refused. It is delivered from the next frame on. Returns the number started.
  int acquire(const Pose& T_wc, const Predictions& predictions);
  /// Handover: how many points are followed now.
  int followed_count() const;

 private:
  Real uniform01();
  bool handover_{false};
  bool started_{false};
  Real acquire_radius_px_{0};
  std::vector<std::uint8_t> followed_;  ///< per scene point (handover)
  const Scene& scene_;
  Camera cam_;
  Real noise_px_, loss_rate_;
  Real outlier_rate_{0};
  std::mt19937_64 rng_;
};

}  // namespace vmnav::sim
