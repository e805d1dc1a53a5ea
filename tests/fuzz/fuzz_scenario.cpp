// libFuzzer target: the scenario JSON parser (sim_hal, vmnav::sim::parse_scenario).
//
// The contract (sim_hal/include/vmnav/sim/scenario.hpp): any problem in a scenario file
// throws ScenarioError. So this target catches ScenarioError only; any other exception
// escapes and aborts (libFuzzer reports it with the input).
//
// Invariants checked on a scenario the parser accepts (the ranges docs/scenario-format.md
// and the parser's own checks promise):
//   - a name, 2..kMaxPathImages key poses, at least one scene point, each with a unique id
//     and finite coordinates;
//   - camera: fx, fy, width, height, z_min > 0, max incidence in (0, 90], feature sizes >= 0;
//   - every plane: half sizes > 0, unit normal and axes;
//   - every pose (key poses, initial pose, extra memory views) finite with a rotation matrix;
//   - simulation: dt > 0, max_iterations >= 1, noise >= 0, loss and outlier rates in [0, 1),
//     fault_stop_ticks >= 1, occlusion windows 0 <= from < to;
//   - controller: p in (0, 1), select_fraction in (0, 1], robust_iterations in [1, 1000],
//     min_visible_points, lost_ticks_to_fault, resume_good_ticks, final_converged_ticks >= 1;
//   - memory: between in [0, 10], min_edge_matches >= 8, min_edge_share in [0, 1],
//     max_replans >= 0, flipped_bits in [0, 64]; without a "query" section the query model is
//     the keypoints model, seed included (it was cut to 47 bits);
//   - the parse is deterministic: parsing the same text again gives the same points.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz_check.hpp"
#include "vmnav/sim/scenario.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

void check_unit(const Vec3& v) {
  VMNAV_FUZZ_CHECK(finite3(v));
  VMNAV_FUZZ_CHECK(std::fabs(v.norm() - 1) < 1e-6);
}

void check_pose(const Pose& p) {
  VMNAV_FUZZ_CHECK(p.R.allFinite() && p.t.allFinite());
  VMNAV_FUZZ_CHECK((p.R.transpose() * p.R - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-6);
  VMNAV_FUZZ_CHECK(p.R.determinant() > 0);
}

void check_model(const KeypointModel& m) {
  VMNAV_FUZZ_CHECK(m.flipped_bits >= 0 && m.flipped_bits <= 64);
  VMNAV_FUZZ_CHECK(m.random_fraction >= 0 && m.random_fraction <= 1);
  VMNAV_FUZZ_CHECK(m.swapped_fraction >= 0 && m.swapped_fraction <= 1);
  VMNAV_FUZZ_CHECK(m.pixel_noise_px >= 0);
}

void check(const Scenario& sc, const std::string& text) {
  VMNAV_FUZZ_CHECK(!sc.name.empty());
  VMNAV_FUZZ_CHECK(sc.key_poses.size() >= 2 && sc.key_poses.size() <= static_cast<std::size_t>(kMaxPathImages));
  VMNAV_FUZZ_CHECK(!sc.scene.points.empty());
  std::set<PointId> ids;
  for (const ScenePoint& p : sc.scene.points) {
    VMNAV_FUZZ_CHECK(ids.insert(p.id).second);
    VMNAV_FUZZ_CHECK(finite3(p.X));
  }

  const Camera& c = sc.camera;
  VMNAV_FUZZ_CHECK(c.K.fx > 0 && c.K.fy > 0 && c.width > 0 && c.height > 0 && c.z_min > 0);
  VMNAV_FUZZ_CHECK(std::isfinite(c.K.cx) && std::isfinite(c.K.cy));
  VMNAV_FUZZ_CHECK(c.max_incidence_deg > 0 && c.max_incidence_deg <= 90);
  VMNAV_FUZZ_CHECK(c.min_feature_px >= 0 && c.max_feature_px >= 0);

  for (const Plane& pl : sc.scene.planes) {
    VMNAV_FUZZ_CHECK(pl.half_u > 0 && pl.half_v > 0);
    check_unit(pl.normal);
    check_unit(pl.axis_u);
    check_unit(pl.axis_v);
  }
  for (const Pose& p : sc.key_poses) check_pose(p);
  check_pose(sc.initial_pose);
  VMNAV_FUZZ_CHECK(sc.path_max_incidence_deg > 0 && sc.min_shared_points >= 4);

  const SimParams& s = sc.sim;
  VMNAV_FUZZ_CHECK(s.dt > 0 && std::isfinite(s.dt) && s.max_iterations >= 1 && s.fault_stop_ticks >= 1);
  VMNAV_FUZZ_CHECK(s.noise_px >= 0 && s.loss_rate >= 0 && s.loss_rate < 1);
  VMNAV_FUZZ_CHECK(s.outlier_rate >= 0 && s.outlier_rate < 1);
  for (const Occlusion& o : s.occlusions) VMNAV_FUZZ_CHECK(o.from_tick >= 0 && o.to_tick > o.from_tick);

  const NavigatorParams& n = sc.nav;
  VMNAV_FUZZ_CHECK(n.p > 0 && n.p < 1 && n.select_fraction > 0 && n.select_fraction <= 1);
  VMNAV_FUZZ_CHECK(n.lambda > 0 && n.k > 0 && n.z_star > 0 && n.d_plane > 0 && n.v_max > 0 && n.w_max > 0);
  VMNAV_FUZZ_CHECK(n.robust_iterations >= 1 && n.robust_iterations <= 1000);
  VMNAV_FUZZ_CHECK(n.min_visible_points >= 1 && n.lost_ticks_to_fault >= 1 && n.resume_good_ticks >= 1 &&
                   n.final_converged_ticks >= 1);
  VMNAV_FUZZ_CHECK(n.selection_lookahead >= 0 && n.selection_lookahead < kMaxPathImages);
  VMNAV_FUZZ_CHECK(sc.baseline.min_points >= 3 && sc.baseline.stall_ticks >= 0);

  if (sc.memory.present) {
    const MemorySpec& m = sc.memory;
    VMNAV_FUZZ_CHECK(m.between >= 0 && m.between <= 10);
    VMNAV_FUZZ_CHECK(m.min_edge_matches >= 8 && m.max_replans >= 0);
    VMNAV_FUZZ_CHECK(m.min_edge_share >= 0 && m.min_edge_share <= 1 && m.hop_cost > 0);
    for (const Pose& p : m.extra_views) check_pose(p);
    check_model(m.keypoints);
    check_model(m.query);
    if (!nlohmann::json::parse(text).at("memory").contains("query")) {  // parsed above: valid JSON
      VMNAV_FUZZ_CHECK(m.query.seed == m.keypoints.seed && m.query.flipped_bits == m.keypoints.flipped_bits);
      VMNAV_FUZZ_CHECK(m.query.random_fraction == m.keypoints.random_fraction &&
                       m.query.swapped_fraction == m.keypoints.swapped_fraction &&
                       m.query.pixel_noise_px == m.keypoints.pixel_noise_px);
    }
  }

  // Deterministic: the same text gives the same scene.
  const Scenario again = parse_scenario(text, "fuzz");
  VMNAV_FUZZ_CHECK(again.scene.points.size() == sc.scene.points.size());
  for (std::size_t k = 0; k < sc.scene.points.size(); ++k) {
    const ScenePoint& a = sc.scene.points[k];
    const ScenePoint& b = again.scene.points[k];
    VMNAV_FUZZ_CHECK(a.id == b.id && a.plane == b.plane);
    VMNAV_FUZZ_CHECK(std::memcmp(a.X.data(), b.X.data(), 3 * sizeof(Real)) == 0);  // bitwise
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scenario sc;
  try {
    sc = parse_scenario(text, "fuzz");
  } catch (const ScenarioError&) {
    return 0;  // a rejected file: the documented outcome
  }
  check(sc, text);
  return 0;
}
