// A scenario's visual memory: views, learning, planning from a pose. See memory_run.hpp.
#include "vmnav/sim/memory_run.hpp"

namespace vmnav::sim {

std::vector<Pose> memory_view_poses(const Scenario& sc, int* goal_view) {
  std::vector<Pose> poses = densify(sc.key_poses, sc.memory.between);
  if (goal_view != nullptr) *goal_view = static_cast<int>(poses.size()) - 1;
  poses.insert(poses.end(), sc.memory.extra_views.begin(), sc.memory.extra_views.end());
  return poses;
}

BuiltMemory build_memory(const Scenario& sc) {
  if (!sc.memory.present) throw ScenarioError(sc.name + ": the scenario has no 'memory' section");
  BuiltMemory bm;
  bm.poses = memory_view_poses(sc, &bm.goal_node);
  if (bm.poses.size() > static_cast<std::size_t>(memory::kMaxMemoryImages))
    throw ScenarioError(sc.name + ": " + std::to_string(bm.poses.size()) +
                        " memory views, more than kMaxMemoryImages = " +
                        std::to_string(memory::kMaxMemoryImages));
  const std::vector<memory::KeypointList> views =
      render_views(sc.scene, sc.camera, bm.poses, sc.path_max_incidence_deg, sc.memory.keypoints,
                   sc.memory.keypoints.seed);
  LearningParams lp;
  lp.min_edge_matches = sc.memory.min_edge_matches;
  lp.hop_cost = sc.memory.hop_cost;
  lp.min_edge_share = sc.memory.min_edge_share;
  bm.memory = make_memory();
  const memory::MemoryStatus st = learn_memory(views, sc.camera, lp, *bm.memory, &bm.report);
  if (st != memory::MemoryStatus::Ok)
    throw ScenarioError(sc.name + ": learning the memory failed: " + memory::to_string(st));
  return bm;
}

memory::PlanParams plan_params(const Scenario& sc) {
  memory::PlanParams p;
  p.path.labeling = memory::PathLabeling::ChainNamedByDebugId;
  p.path.margin_px = sc.nav.alpha_px;
  p.include_current_view = true;
  return p;
}

MemoryPlan plan_from_pose(const Scenario& sc, const memory::VisualMemory& memory, int goal_node,
                          const Pose& T_wc, std::uint64_t view_seed,
                          const std::function<bool(PointId)>& hidden) {
  MemoryPlan plan;
  plan.path = std::make_unique<ImagePath>();
  auto view = std::make_unique<memory::KeypointList>();
  render_keypoints(sc.scene, sc.camera, T_wc, sc.camera.max_incidence_deg, sc.memory.query, view_seed,
                   *view);
  if (hidden) {
    Count n = 0;
    for (Count k = 0; k < view->count; ++k)
      if (!hidden(view->points[k].debug_id)) view->points[n++] = view->points[k];
    view->count = n;
  }
  auto ws = std::make_unique<memory::PlanWorkspace>();
  plan.status = memory::plan_from_view(memory, *view, goal_node, plan_params(sc), *ws, *plan.path,
                                       plan.result);
  return plan;
}

}  // namespace vmnav::sim
