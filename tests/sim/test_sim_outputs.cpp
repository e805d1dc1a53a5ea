// The run's outputs: every write is checked (a lost file is an error, never exit 0), external
// programs run without a shell, strings in the gnuplot script are quoted, the summary reports
// what the tracker dropped and the time of the last tick.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "vmnav/sim/runner.hpp"

using namespace vmnav;
using namespace vmnav::sim;
namespace fs = std::filesystem;

namespace {

std::string scenario_file(const std::string& name) { return std::string(VMNAV_SCENARIO_DIR) + "/" + name; }

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = fs::path(::testing::TempDir()) / ("vmnav_outputs_" + tag);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read_text(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

RunResult run_exp1_from_path(int max_it = -1) {
  const Scenario sc = load_scenario(scenario_file("exp1_object_5dof.json"));
  RunOptions o;
  o.quiet = true;
  o.max_iterations = max_it;
  return run_scenario(sc, render_path(sc), o);
}

}  // namespace

TEST(SimOutputs, WriteFileCheckedThrowsWhenTheDiskIsFull) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  try {
    write_file_checked("/dev/full", [](std::ostream& f) { f << std::string(1 << 16, 'x'); });
    FAIL() << "a write to /dev/full passed as written";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
  }
}

TEST(SimOutputs, WriteOutputsThrowsWhenTheSummaryCannotBeWritten) {
  const Scenario sc = load_scenario(scenario_file("exp1_object_5dof.json"));
  const RunResult r = run_exp1_from_path(5);
  const fs::path dir = fresh_dir("summary_dir");
  fs::create_directories(dir / "summary.json");  // a directory in the way
  EXPECT_THROW(write_outputs(sc, r, dir.string(), false), ScenarioError);
}

TEST(SimOutputs, WriteOutputsThrowsWhenTheCsvIsLost) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const Scenario sc = load_scenario(scenario_file("exp1_object_5dof.json"));
  const RunResult r = run_exp1_from_path(50);
  const fs::path dir = fresh_dir("csv_full");
  fs::create_symlink("/dev/full", dir / "trajectory.csv");
  EXPECT_THROW(write_outputs(sc, r, dir.string(), false), ScenarioError);
}

TEST(SimOutputs, GnuplotQuoteDoublesApostrophesAndRefusesLineBreaks) {
  EXPECT_EQ(gnuplot_quote("plain"), "'plain'");
  EXPECT_EQ(gnuplot_quote("x'; system('touch y'); print '"), "'x''; system(''touch y''); print '''");
  EXPECT_THROW(gnuplot_quote("a\nsystem('touch y')"), ScenarioError);
  EXPECT_THROW(gnuplot_quote("a\r"), ScenarioError);
}

TEST(SimOutputs, RunProgramPassesArgumentsWithoutAShell) {
  const fs::path dir = fresh_dir("run_program");
  const fs::path log = dir / "log.txt";
  const std::string arg = "a'b; touch pwned; $(touch pwned2)";
  EXPECT_EQ(run_program({"echo", arg}, dir.string(), log.string()), 0);
  EXPECT_EQ(read_text(log), arg + "\n");
  EXPECT_FALSE(fs::exists(dir / "pwned"));
  EXPECT_FALSE(fs::exists(dir / "pwned2"));
  EXPECT_EQ(run_program({"false"}, "", ""), 1);
  EXPECT_EQ(run_program({"vmnav-no-such-program-here"}, "", ""), 127);
}

TEST(SimOutputs, SimTimeIsTheLastTicksTime) {
  const RunResult r = run_exp1_from_path();
  ASSERT_TRUE(r.summary.converged);
  ASSERT_FALSE(r.ticks.empty());
  // The converged tick is the last row of the CSV: no dt is integrated after it.
  EXPECT_DOUBLE_EQ(r.summary.sim_time_s, r.ticks.back().t);
}

TEST(SimOutputs, PointsBeyondTheFrameCapacityAreCountedAndReported) {
  Scenario sc = load_scenario(scenario_file("exp1_object_5dof.json"));
  const RenderedPath rp = render_path(sc);  // the key views as they are (<= 128 points each)
  // Then a dense 20 x 20 grid on the back wall, seen from the start: more than the frame holds.
  int wall = -1;
  for (std::size_t k = 0; k < sc.scene.planes.size(); ++k)
    if (sc.scene.planes[k].name == "back_wall") wall = static_cast<int>(k);
  ASSERT_GE(wall, 0);
  PointId next_id = 0;
  for (const ScenePoint& p : sc.scene.points) next_id = std::max(next_id, static_cast<PointId>(p.id + 1));
  add_grid_points(sc.scene, wall, 20, 20, 1.0, 0.0, 99, next_id);
  for (ScenePoint& p : sc.scene.points)
    if (p.id >= next_id - 400) p.size = 0;  // always detectable
  RunOptions o;
  o.quiet = true;  // the warning is printed anyway
  o.max_iterations = 3;
  ::testing::internal::CaptureStderr();
  const RunResult r = run_scenario(sc, rp, o);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_GT(r.summary.points_dropped_frame_full, 0);
  EXPECT_EQ(r.summary.ticks_with_dropped_points, 3);
  EXPECT_NE(err.find("points_dropped_frame_full"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one warning, not one a tick:\n" << err;
  const std::string json = summary_json(r);
  EXPECT_NE(json.find("\"points_dropped_frame_full\": " + std::to_string(r.summary.points_dropped_frame_full)),
            std::string::npos)
      << json;
}

TEST(SimOutputs, TheBaselineRefusesWhatItWouldIgnore) {
  nlohmann::json j = nlohmann::json::parse(read_text(scenario_file("exp1_object_5dof.json")));
  j["faults"] = {{"feature_source", {{{"type", "off"}, {"start_s", 2}, {"duration_s", 1}}}}};
  const Scenario with_faults = parse_scenario(j.dump());
  RunOptions o;
  o.quiet = true;
  o.max_iterations = 5;
  o.controller = "baseline";
  EXPECT_THROW(run_scenario(with_faults, render_path(with_faults), o), ScenarioError);
  const Scenario plain = load_scenario(scenario_file("exp1_object_5dof.json"));
  o.through_hal = true;
  EXPECT_THROW(run_scenario(plain, render_path(plain), o), ScenarioError);
  o.through_hal = false;
  EXPECT_NO_THROW(run_scenario(plain, render_path(plain), o));
}
