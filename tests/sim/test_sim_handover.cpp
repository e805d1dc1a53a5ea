// The handover tracker (simulation.handover_radius_px): instead of the oracle that reports
// every visible point by its true id, a tracker that follows only the points it was started on
// (psi_0's, the view before moving) and the path points the navigator predicts in view
// (Navigator::predictions(), the transfer of eq. 4) when its track seeded there lands on them.
// That is how the paper's loop gets the later images' points on a real camera.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "noisy_camera.hpp"
#include "vmnav/sim/memory_run.hpp"
#include "vmnav/sim/runner.hpp"
#include "vmnav/sim/scene.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

Scenario load(const char* file) { return load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + file); }

RunSummary run(const Scenario& sc, bool acquires = true, const memory::VisualMemory* memory = nullptr,
               int goal = -1) {
  const RenderedPath rp = render_path(sc);
  RunOptions o;
  o.quiet = true;
  o.handover_acquires = acquires;
  o.memory = memory;
  o.goal_node = goal;
  return run_scenario(sc, rp, o).summary;
}

void print(const std::string& what, const RunSummary& S) {
  std::printf("%s: converged %d, %d iterations, %.3g m, %.3g deg, fault %s, %d tracks started, "
              "fewest points delivered %d\n",
              what.c_str(), S.converged, S.iterations, S.final_translation_error_m, S.final_rotation_error_deg,
              to_string(S.final_fault), S.handover_acquired, S.handover_min_followed);
}

// --- The tracker model -------------------------------------------------------------------

TEST(HandoverTracker, StartsOnTheFirstViewThenOnlyOnPredictionsCloseToThePoint) {
  const Scenario sc = load("exp1_object_5dof.json");
  Tracker oracle(sc.scene, sc.camera, 0, 0, 1);
  Tracker t(sc.scene, sc.camera, 0, 0, 1);
  t.set_handover(3);
  TrackedFrame all{}, f{};
  const Pose start = sc.key_poses.front();
  oracle.track(start, all);
  t.track(start, f);
  ASSERT_GT(all.count, 20);
  EXPECT_EQ(f.count, all.count);  // started on every point of the first view
  EXPECT_EQ(t.followed_count(), all.count);

  // From a later key view: only the points still followed, fewer than the oracle's.
  const Pose later = sc.key_poses[3];
  TrackedFrame all_later{}, f_later{};
  oracle.track(later, all_later);
  t.track(later, f_later);
  EXPECT_LT(f_later.count, all_later.count);
  EXPECT_EQ(t.followed_count(), f_later.count);

  // A point visible there and not followed: a prediction 2 px off starts it, 4 px off does
  // not, an id the scene does not have is refused.
  PointId missing = kInvalidPointId;
  Vec2 at = Vec2::Zero();
  for (Count k = 0; k < all_later.count && missing < 0; ++k) {
    bool followed = false;
    for (Count q = 0; q < f_later.count; ++q) followed = followed || f_later.points[q].id == all_later.points[k].id;
    if (!followed) {
      missing = all_later.points[k].id;
      at = all_later.points[k].xp;
    }
  }
  ASSERT_GE(missing, 0);
  PredictedPoint p[2];
  p[0].id = missing;
  p[0].u = static_cast<float>(at.x() + 4);
  p[0].v = static_cast<float>(at.y());
  p[1].id = 1 << 30;  // a fresh chain label: no such scene point
  p[1].u = static_cast<float>(at.x());
  p[1].v = static_cast<float>(at.y());
  EXPECT_EQ(t.acquire(later, Predictions{p, 2, 0}), 0);
  p[0].u = static_cast<float>(at.x() + 2);
  EXPECT_EQ(t.acquire(later, Predictions{p, 2, 0}), 1);
  EXPECT_EQ(t.acquire(later, Predictions{p, 2, 0}), 0);  // followed already
  TrackedFrame g{};
  t.track(later, g);
  EXPECT_EQ(g.count, f_later.count + 1);
  bool delivered = false;
  for (Count q = 0; q < g.count; ++q) delivered = delivered || g.points[q].id == missing;
  EXPECT_TRUE(delivered);

  // Back at the start: the points that left the view are not followed any more.
  TrackedFrame back{};
  t.track(start, back);
  EXPECT_LT(back.count, all.count);
}

TEST(HandoverTracker, ALostPointIsNotFollowedAnyMore) {
  const Scenario sc = load("exp1_object_5dof.json");
  Tracker t(sc.scene, sc.camera, 0, 0.2, 5);  // 20 % of the points lost per frame
  t.set_handover(3);
  TrackedFrame f{};
  const Pose start = sc.key_poses.front();
  t.track(start, f);
  const int first = f.count;
  for (int k = 0; k < 5; ++k) t.track(start, f);
  // Without predictions, every loss is for good: about 0.8^6 of the view is left.
  EXPECT_LT(f.count, first / 2);
  EXPECT_EQ(t.followed_count(), f.count);
}

// --- Whole runs ----------------------------------------------------------------------------

class HandoverRun : public ::testing::TestWithParam<const char*> {};

TEST_P(HandoverRun, ConvergesOnTheTracksItStartsFromThePredictions) {
  Scenario sc = load(GetParam());
  sc.sim.handover_radius_px = 3;
  const RunSummary S = run(sc);
  print(std::string(GetParam()) + " handover", S);
  EXPECT_TRUE(S.converged);
  EXPECT_LT(S.final_translation_error_m, 1e-3);
  EXPECT_LT(S.final_rotation_error_deg, 0.1);
  EXPECT_GT(S.handover_acquired, 0);
  EXPECT_GE(S.handover_min_followed, 8);

  // psi_0's points alone, no losses: printed, not asserted (in these scenes enough of them
  // stay in view to the goal, so the scenes alone do not show what the handover carries).
  const RunSummary first_only = run(sc, false);
  print(std::string(GetParam()) + " psi_0's points only", first_only);
  EXPECT_EQ(first_only.handover_acquired, 0);

  // A tracker that loses 1 % of its points a frame: without the predictions every loss is for
  // good and the interest set is lost; with them the lost points are picked up again.
  sc.sim.loss_rate = 0.01;
  const RunSummary lossy = run(sc);
  print(std::string(GetParam()) + " handover, 1 % lost a frame", lossy);
  EXPECT_TRUE(lossy.converged);
  EXPECT_LT(lossy.final_translation_error_m, 1e-3);
  EXPECT_GT(lossy.handover_acquired, S.handover_acquired);
  const RunSummary none = run(sc, false);
  print(std::string(GetParam()) + " psi_0's points only, 1 % lost a frame", none);
  EXPECT_EQ(none.handover_acquired, 0);
  EXPECT_FALSE(none.converged);
  EXPECT_EQ(none.final_fault, FaultReason::SetLost);
}

INSTANTIATE_TEST_SUITE_P(Experiments, HandoverRun,
                         ::testing::Values("exp1_object_5dof.json", "exp2_object_5dof_other_start.json",
                                           "exp3_corridor_2dof.json", "exp4_corridor_unicycle.json"),
                         [](const ::testing::TestParamInfo<const char*>& i) {
                           return std::string(i.param).substr(0, 4);
                         });

TEST(HandoverRun, FromTheMemoryWithNoiseAndWrongTracks) {
  // The robot's whole pipeline on a camera that knows no ids: localized in the learnt memory,
  // planned, then tracks started on psi_0 (the current view) and from the predictions; the
  // Monte Carlo test's tracker errors (0.5 px noise, 5 % wrong tracks) and its final threshold.
  for (const char* file : {"exp1_object_5dof.json", "exp3_corridor_2dof.json"}) {
    Scenario sc = load(file);
    const BuiltMemory bm = build_memory(sc);
    sc.sim.handover_radius_px = 3;
    test::use_noisy_camera(sc);
    const RunSummary S = run(sc, true, bm.memory.get(), bm.goal_node);
    print(std::string(file) + " from the memory, noisy", S);
    EXPECT_EQ(S.plan_status, "ok");
    EXPECT_TRUE(S.converged);
    EXPECT_LT(S.final_translation_error_m, 0.02);
    EXPECT_LT(S.final_rotation_error_deg, 1.0);
    EXPECT_GT(S.handover_acquired, 0);
  }
}

TEST(HandoverRun, TheBaselineIsRefused) {
  Scenario sc = load("exp1_object_5dof.json");
  sc.sim.handover_radius_px = 3;
  const RenderedPath rp = render_path(sc);
  RunOptions o;
  o.quiet = true;
  o.controller = "baseline";
  EXPECT_THROW(run_scenario(sc, rp, o), ScenarioError);
}

TEST(HandoverScenario, TheRadiusIsReadAndRangeChecked) {
  std::ifstream in(std::string(VMNAV_SCENARIO_DIR) + "/exp1_object_5dof.json");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(text.str());
  EXPECT_EQ(parse_scenario(j.dump()).sim.handover_radius_px, 0);  // off unless asked for
  j["simulation"]["handover_radius_px"] = 2.5;
  EXPECT_EQ(parse_scenario(j.dump()).sim.handover_radius_px, 2.5);
  for (const double bad : {-1.0, 1001.0}) {
    j["simulation"]["handover_radius_px"] = bad;
    try {
      (void)parse_scenario(j.dump());
      ADD_FAILURE() << bad << " accepted";
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find("handover_radius_px"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
