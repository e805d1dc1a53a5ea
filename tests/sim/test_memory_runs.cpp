// Runs that start from the visual memory (issue 4), end to end like the robot: learn the
// memory from the scenario's views, localize the initial view, plan, navigate, converge; with
// corrupted descriptors; from a view that matches nothing; and with a section of the path
// occluded (the interest set is lost, the robot re-plans and goes on).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "vmnav/sim/memory_run.hpp"
#include "vmnav/sim/runner.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

Scenario load(const char* file) { return load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + file); }

RunResult run_from_memory(const Scenario& sc, const BuiltMemory& bm) {
  const RenderedPath rp = render_path(sc);
  RunOptions o;
  o.quiet = true;
  o.memory = bm.memory.get();
  o.goal_node = bm.goal_node;
  return run_scenario(sc, rp, o);
}

void print(const char* what, const RunSummary& S) {
  std::printf("%s: %s, localized at %d (score %.2f), %zu plan nodes, converged %d, %d iterations, "
              "%.3g m, %.3g deg, margin %.1f px, %d re-plans\n",
              what, S.plan_status.c_str(), S.localized_node, S.localization_score, S.plan_nodes.size(),
              S.converged, S.iterations, S.final_translation_error_m, S.final_rotation_error_deg,
              S.min_border_margin_px, S.replans);
}

void expect_converged(const RunSummary& S) {
  EXPECT_EQ(S.start, "memory");
  EXPECT_EQ(S.plan_status, "ok");
  EXPECT_TRUE(S.converged);
  EXPECT_LT(S.final_translation_error_m, 1e-3);
  EXPECT_LT(S.final_rotation_error_deg, 0.1);
  EXPECT_GT(S.min_border_margin_px, 0);
}

class FromMemory : public ::testing::TestWithParam<const char*> {};

TEST_P(FromMemory, LocalizesPlansNavigatesAndConverges) {
  const Scenario sc = load(GetParam());
  ASSERT_TRUE(sc.memory.present);
  const BuiltMemory bm = build_memory(sc);
  EXPECT_GE(bm.memory->image_count, 40);
  EXPECT_GT(static_cast<std::size_t>(bm.memory->image_count), sc.key_poses.size());
  const RunResult r = run_from_memory(sc, bm);
  print(GetParam(), r.summary);
  expect_converged(r.summary);
  // The initial pose is the first key view (exp2: near it): localized at the start of the path.
  EXPECT_LE(r.summary.localized_node, 2);
  EXPECT_EQ(r.summary.plan_nodes.back(), bm.goal_node);
}

INSTANTIATE_TEST_SUITE_P(Paper, FromMemory,
                         ::testing::Values("exp1_object_5dof.json", "exp2_object_5dof_other_start.json",
                                           "exp3_corridor_2dof.json", "exp4_corridor_unicycle.json"));

// 10% of the descriptors corrupted, in the memory and in the robot's view: half replaced by
// random bits, half by another point's (plausible wrong matches for verification to catch).
TEST(FromMemoryRobustness, TenPercentCorruptedDescriptors) {
  Scenario sc = load("exp1_object_5dof.json");
  for (KeypointModel* m : {&sc.memory.keypoints, &sc.memory.query}) {
    m->random_fraction = 0.05;
    m->swapped_fraction = 0.05;
  }
  const BuiltMemory bm = build_memory(sc);
  std::printf("learning: %d raw matches (%d wrong), %d verified (%d wrong)\n", bm.report.raw,
              bm.report.wrong_raw, bm.report.verified, bm.report.wrong_verified);
  EXPECT_GT(bm.report.wrong_raw, 0);
  EXPECT_LT(bm.report.wrong_verified * 5, bm.report.wrong_raw);
  const RunResult r = run_from_memory(sc, bm);
  print("exp1, 10% corrupted", r.summary);
  expect_converged(r.summary);
  EXPECT_LE(r.summary.localized_node, 2);
}

// A start view that matches nothing (looking away from the object, at a bare floor): not
// localized, the robot stands still with zero velocity, and the status says why.
TEST(FromMemoryRobustness, StartViewThatMatchesNothingIsNotLocalized) {
  Scenario sc = load("exp1_object_5dof.json");
  const BuiltMemory bm = build_memory(sc);
  sc.initial_pose = look_at(Vec3(0, -3.5, 0.3), Vec3(0, -4.5, 0.3), Vec3(0, 0, 1));
  const RunResult r = run_from_memory(sc, bm);
  print("exp1, looking away", r.summary);
  EXPECT_EQ(r.summary.plan_status, "not localized");
  EXPECT_FALSE(r.summary.converged);
  EXPECT_EQ(r.summary.final_fault, FaultReason::PathNotLoaded);
  ASSERT_FALSE(r.ticks.empty());
  for (const TickRecord& t : r.ticks) {
    EXPECT_EQ(t.status.state, NavState::Unloaded);
    EXPECT_EQ(t.status.fault, FaultReason::PathNotLoaded);
    EXPECT_EQ(t.v, Vec6::Zero());
  }
  EXPECT_EQ(r.summary.path_length_m, 0);
  EXPECT_EQ(static_cast<int>(r.ticks.size()), sc.sim.fault_stop_ticks);  // then the run stops
}

// The whole view occluded for 60 ticks in the middle of the run (2.4 s): the interest set is
// lost (latched), the robot stops, re-plans from its current view once it sees again, and
// converges with the same bounds.
TEST(FromMemoryRobustness, OccludedSectionLosesTheSetThenReplansAndConverges) {
  Scenario sc = load("exp1_object_5dof.json");
  Occlusion w;
  w.from_tick = 400;
  w.to_tick = 460;
  sc.sim.occlusions.push_back(w);
  const BuiltMemory bm = build_memory(sc);
  const RunResult r = run_from_memory(sc, bm);
  print("exp1, occluded 400-460", r.summary);
  bool lost = false;
  for (const TickRecord& t : r.ticks) {
    if (t.tick >= w.from_tick && t.tick < w.to_tick) {
      EXPECT_EQ(t.v, Vec6::Zero()) << "tick " << t.tick;
    }
    lost = lost || t.status.fault == FaultReason::SetLost;
  }
  EXPECT_TRUE(lost);
  EXPECT_EQ(r.summary.occluded_ticks, w.to_tick - w.from_tick);
  ASSERT_GE(r.summary.replans, 1);
  EXPECT_GE(r.summary.replan_ticks.front(), w.to_tick);
  expect_converged(r.summary);
}

}  // namespace

namespace {

// The robot boots from a memory file: a corrupted file is refused by the loader (a clear
// status), the memory stays "not loaded", and a run from it never moves.
TEST(FromMemoryRobustness, CorruptedMemoryFileIsRefusedAndTheRobotDoesNotMove) {
  const Scenario sc = load("exp1_object_5dof.json");
  const BuiltMemory bm = build_memory(sc);
  std::vector<std::uint8_t> bytes = memory_to_bytes(*bm.memory);
  bytes[bytes.size() / 2] ^= 0x10;  // one bit in the payload
  auto loaded = make_memory();
  const memory::MemoryStatus st = memory::load_memory_file(bytes.data(), bytes.size(), *loaded);
  std::printf("corrupted memory file: %s\n", memory::to_string(st));
  EXPECT_EQ(st, memory::MemoryStatus::BadCrc);
  EXPECT_FALSE(loaded->valid);
  const RenderedPath rp = render_path(sc);
  RunOptions o;
  o.quiet = true;
  o.memory = loaded.get();
  o.goal_node = bm.goal_node;
  const RunResult r = run_scenario(sc, rp, o);
  EXPECT_EQ(r.summary.plan_status, memory::to_string(memory::MemoryStatus::NotLoaded));
  EXPECT_FALSE(r.summary.converged);
  EXPECT_EQ(r.summary.path_length_m, 0);
  for (const TickRecord& t : r.ticks) EXPECT_EQ(t.v, Vec6::Zero());
}

}  // namespace
