// vmnav/sim/memory_run.hpp -- a scenario's visual memory (its "memory" section): the views it
// is learnt from, the learning stage, and planning an image path from a camera pose the way
// the robot does it (render the current view's keypoints, localize, Dijkstra, build psi).
//
// Host only (allocates, throws ScenarioError). The planning itself is the core's
// memory::plan_from_view: the simulation only renders the query view.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vmnav/sim/memory_learning.hpp"
#include "vmnav/sim/scenario.hpp"

namespace vmnav::sim {

/// Memory views = the key poses with `between` poses interpolated in every segment, then the
/// scenario's extra views (branches, dead ends, other parts of the scene). Sets *goal_view to
/// the index of the last key pose (the goal node).
std::vector<Pose> memory_view_poses(const Scenario& sc, int* goal_view);

struct BuiltMemory {
  std::unique_ptr<memory::VisualMemory> memory;
  std::vector<Pose> poses;  ///< pose of each memory image (ground truth, for reports)
  int goal_node{-1};
  LearningReport report;
};

/// Renders the memory views and runs the learning stage. Throws ScenarioError when the
/// scenario has no memory section or learning fails.
BuiltMemory build_memory(const Scenario& sc);

/// A plan from one camera pose.
struct MemoryPlan {
  memory::MemoryStatus status{memory::MemoryStatus::NotLoaded};
  std::unique_ptr<ImagePath> path;  ///< image_count 0 when status != Ok
  memory::PlanResult result;
};

/// Renders the current view at T_wc (the scenario's query keypoint model, view seed
/// `view_seed`; points for which `hidden` is true are not seen), then
/// memory::plan_from_view to goal_node, the current view as psi_0.
MemoryPlan plan_from_pose(const Scenario& sc, const memory::VisualMemory& memory, int goal_node,
                          const Pose& T_wc, std::uint64_t view_seed,
                          const std::function<bool(PointId)>& hidden = {});

/// The localization parameters the scenario uses (memory.localize_* fields) and the path
/// building parameters (labels named by debug id, margin = controller.alpha_px).
memory::PlanParams plan_params(const Scenario& sc);

}  // namespace vmnav::sim
