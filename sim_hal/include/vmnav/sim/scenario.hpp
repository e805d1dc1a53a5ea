// vmnav/sim/scenario.hpp -- scenario files (JSON, docs/scenario-format.md) and the rendered
// image path.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "vmnav/sim/fault_injection.hpp"
#include "vmnav/core/nav/image_path.hpp"
#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/sim/memory_learning.hpp"
#include "vmnav/sim/robot.hpp"
#include "vmnav/sim/scene.hpp"

namespace vmnav::sim {

/// Any problem in a scenario file (syntax, unknown key, wrong type, bad value, bad geometry).
struct ScenarioError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class RobotKind { FreeFlying, Plane, Unicycle };

struct RobotSpec {
  RobotKind kind{RobotKind::FreeFlying};
  Real camera_offset_m{0.3};    ///< unicycle: camera ahead of the wheel axis [m]
  Real rotation_weight_m{1.0};  ///< unicycle: rho of the least-squares mapping [m]
};

struct BaselineParams {
  Real lambda{1};                     ///< IBVS gain [1/s]
  Real threshold_intermediate{1e-3};  ///< RMS (normalized) to switch to the next key image
  Real threshold_final{1e-5};         ///< RMS (normalized) for convergence on the last one
  Count min_points{4};                ///< fewer tracked points of the set: zero velocity
  /// > 0: also switch to the next INTERMEDIATE key image when the RMS has not improved by 1%
  /// over this many ticks (a stalled IBVS, e.g. a 2-DOF robot that cannot reach an off-axis
  /// key pose). 0 = the classical rule only.
  int stall_ticks{0};
};

/// A window of ticks [from_tick, to_tick) during which the tracker loses every point of the
/// named planes (all points when `planes` is empty): a section of the path occluded.
struct Occlusion {
  int from_tick{0};
  int to_tick{0};
  std::vector<std::string> planes;
};

/// The scenario's visual memory (docs/scenario-format.md, "memory").
struct MemorySpec {
  bool present{false};
  bool start_from_memory{true};  ///< a run localizes its start and plans (else: the key poses)
  int between{1};                ///< views interpolated between consecutive key poses
  std::vector<Pose> extra_views; ///< branches, dead ends, other parts of the scene
  KeypointModel keypoints{};     ///< descriptors / pixels of the memory views
  KeypointModel query{};         ///< ... of the robot's current view when it (re)plans
  int min_edge_matches{20};      ///< verified matches for an edge
  double hop_cost{0.02};         ///< fixed part of an edge weight
  double min_edge_share{0};      ///< an edge needs this share of the larger view verified
  int max_replans{5};            ///< re-plans allowed after the interest set is lost
};

struct SimParams {
  Real dt{0.04};                  ///< tick [s]
  int max_iterations{3000};
  Real noise_px{0};               ///< Gaussian pixel noise sigma [px]
  Real loss_rate{0};              ///< per point and frame probability of a tracking loss
  Real outlier_rate{0};           ///< per point and frame probability of a wrong track (random pixel)
  std::uint64_t seed{1};          ///< seed of the tracker's random stream
  /// > 0: the tracker follows only the points it was started on and the predicted points it
  /// finds within this radius of the prediction (Tracker::set_handover); 0: every visible
  /// point, by its true id (the oracle tracker) [px]
  Real handover_radius_px{0};
  int fault_stop_ticks{25};       ///< stop after this many consecutive Fault ticks
  std::vector<Occlusion> occlusions;
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source_file;
  Camera camera;
  Scene scene;
  std::vector<Pose> key_poses;    ///< psi_0 .. psi_N
  Real path_max_incidence_deg{70};
  int min_shared_points{8};
  Pose initial_pose;
  RobotSpec robot;
  NavigatorParams nav;
  BaselineParams baseline;
  SimParams sim;
  MemorySpec memory;
  FaultPlan faults;               ///< "faults": hardware failures (runs through the HAL path)
};

/// Parses a scenario (strict: unknown keys, wrong types and bad values throw ScenarioError
/// with the JSON path of the offending field).
Scenario parse_scenario(const std::string& json_text, const std::string& source_name = "<string>");
Scenario load_scenario(const std::string& file);

const char* to_string(RobotKind k);
const char* dof_to_string(DofSelection d);

/// The image path rendered from the key poses, plus the sim-side ground truth.
struct RenderedPath {
  std::unique_ptr<ImagePath> path;          ///< heap: the struct is large
  std::vector<std::vector<Real>> depths;    ///< depths[i][k] = Z of path->images[i].points[k]
};

/// Renders psi_i from the key poses (every visible point), builds M_i with margin alpha_px
/// (vmnav::build_point_sets) and checks every M_i has >= min_shared_points points.
/// Throws ScenarioError with a per-set report when a check fails.
RenderedPath render_path(const Scenario& sc);

/// Fraction of M_0's points visible from a pose (used to check the initial pose).
Real visible_fraction(const Scenario& sc, const ImagePath& path, Count set, const Pose& T_wc);

std::unique_ptr<RobotModel> make_robot(const Scenario& sc);

}  // namespace vmnav::sim
