// Lockstep runs: the sequential IBVS baseline converges on exp1 (validates the scenario
// geometry independently of the qualitative law) and runs are bit-identical.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <fstream>
#include <sstream>

#include "vmnav/sim/runner.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

std::string scenario_file(const std::string& name) { return std::string(VMNAV_SCENARIO_DIR) + "/" + name; }

std::string csv_of(const RunResult& r, const std::string& tag) {
  const std::string f = ::testing::TempDir() + "vmnav_sim_" + tag + ".csv";
  write_trajectory_csv(r, f);
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  std::remove(f.c_str());
  return ss.str();
}

RunOptions quiet(const std::string& controller, int max_it = -1) {
  RunOptions o;
  o.controller = controller;
  o.quiet = true;
  o.max_iterations = max_it;
  return o;
}

}  // namespace

TEST(SimRun, BaselineConvergesOnExp1AndIsBitIdentical) {
  const Scenario sc = load_scenario(scenario_file("exp1_object_5dof.json"));
  const RenderedPath rp = render_path(sc);
  const RunResult a = run_scenario(sc, rp, quiet("baseline"));
  const RunSummary& S = a.summary;
  EXPECT_TRUE(S.converged);
  EXPECT_LT(S.iterations, sc.sim.max_iterations);
  EXPECT_LT(S.final_translation_error_m, 1e-3);
  EXPECT_LT(S.final_rotation_error_deg, 0.05);
  EXPECT_EQ(S.interest_set_changes, static_cast<int>(sc.key_poses.size()) - 2);
  EXPECT_GT(S.min_border_margin_px, 0);  // the interest points stayed in the image
  EXPECT_LE(S.max_speed, sc.nav.v_max + 1e-12);
  EXPECT_LE(S.max_rot_speed, sc.nav.w_max + 1e-12);
  // Sequential servo: passes (almost) through every intermediate key pose.
  ASSERT_EQ(S.closest_approach_to_intermediate_m.size(), sc.key_poses.size() - 2);
  for (Real d : S.closest_approach_to_intermediate_m) EXPECT_LT(d, 0.05);
  // Never rotates about the optical axis (5 DOF).
  for (const TickRecord& k : a.ticks) ASSERT_EQ(k.v(5), 0);
  const RunResult b = run_scenario(sc, rp, quiet("baseline"));
  EXPECT_EQ(csv_of(a, "a"), csv_of(b, "b"));
  EXPECT_EQ(summary_json(a), summary_json(b));
}

TEST(SimRun, NoisyRunsAreBitIdenticalForTheSameSeed) {
  Scenario sc = load_scenario(scenario_file("exp2_object_5dof_other_start.json"));
  sc.sim.noise_px = 0.5;
  sc.sim.loss_rate = 0.05;
  const RenderedPath rp = render_path(sc);
  const RunResult a = run_scenario(sc, rp, quiet("baseline", 300));
  const RunResult b = run_scenario(sc, rp, quiet("baseline", 300));
  EXPECT_EQ(csv_of(a, "na"), csv_of(b, "nb"));
  sc.sim.seed = 2;
  const RunResult c = run_scenario(sc, rp, quiet("baseline", 300));
  EXPECT_NE(csv_of(a, "na"), csv_of(c, "nc"));
}

TEST(SimRun, QualitativeControllerPlumbingRuns) {
  // Independent of the law's quality: the navigator loads the rendered path, the loop runs the
  // requested ticks (or stops on convergence / a persistent fault) and logs every tick.
  const Scenario sc = load_scenario(scenario_file("exp3_corridor_2dof.json"));
  const RenderedPath rp = render_path(sc);
  const RunResult r = run_scenario(sc, rp, quiet("qualitative", 50));
  ASSERT_GE(r.summary.iterations, 1);
  ASSERT_LE(r.summary.iterations, 50);
  EXPECT_EQ(r.ticks.size(), static_cast<std::size_t>(r.summary.iterations));
  for (std::size_t k = 0; k < r.ticks.size(); ++k) {
    EXPECT_EQ(r.ticks[k].tick, static_cast<int>(k));
    EXPECT_DOUBLE_EQ(r.ticks[k].t, static_cast<Real>(k) * sc.sim.dt);
    EXPECT_NEAR(r.ticks[k].pose.t.z(), 1.0, 1e-9);  // the plane robot keeps its height
  }
  EXPECT_THROW(run_scenario(sc, rp, quiet("nonsense", 5)), ScenarioError);
}

TEST(SimRun, OutputsHaveTheDocumentedFields) {
  const Scenario sc = load_scenario(scenario_file("exp4_corridor_unicycle.json"));
  const RenderedPath rp = render_path(sc);
  const RunResult r = run_scenario(sc, rp, quiet("baseline", 120));
  const std::string dir = ::testing::TempDir() + "vmnav_sim_outputs";
  write_outputs(sc, r, dir, /*plots=*/false);
  std::ifstream in(dir + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* k : {"scenario", "converged", "iterations", "final_translation_error_m",
                        "final_rotation_error_deg", "min_border_margin_px", "interest_set_changes",
                        "path_length_m", "max_velocity_jump", "closest_approach_to_intermediate_m",
                        "final_pose_restarts", "deferred_set_changes", "final_pose_refits"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["scenario"], "exp4_corridor_unicycle");
  EXPECT_EQ(j["iterations"], 120);
  EXPECT_EQ(j["closest_approach_to_intermediate_m"].size(), sc.key_poses.size() - 2);
  std::ifstream csv(dir + "/trajectory.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("tick,time_s,x,y,z,", 0), 0u);
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 120);
  // Unicycle: the applied twist is the achievable one (side-slip vx = d * wy).
  for (const TickRecord& k : r.ticks) {
    EXPECT_NEAR(k.v_applied(0), sc.robot.camera_offset_m * k.v_applied(4), 1e-15);
    EXPECT_EQ(k.v_applied(1), 0);
    EXPECT_EQ(k.v_applied(3), 0);
    EXPECT_EQ(k.v_applied(5), 0);
  }
  std::filesystem::remove_all(dir);
}
