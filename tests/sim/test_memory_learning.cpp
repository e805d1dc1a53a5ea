// The visual memory on a real scenario (exp1): learning stage with wrong descriptors,
// localization accuracy of seeded query views, planning from the initial pose, memory file
// on disk (size, load time), graph views. Prints the figures the issue asks for.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include "vmnav/sim/memory_learning.hpp"
#include "vmnav/sim/scenario.hpp"

using namespace vmnav;
using namespace vmnav::sim;
using memory::KeypointList;
using memory::MemoryStatus;

namespace {

std::string scenario_file(const std::string& name) { return std::string(VMNAV_SCENARIO_DIR) + "/" + name; }

/// exp1's memory views: the 20 key views with one view between each pair (39), then 5 side
/// views (a branch 0.35 m to the right of every 4th key view): 44 views.
struct Exp1Memory {
  Scenario sc;
  std::vector<Pose> poses;
  std::vector<KeypointList> views;
  std::unique_ptr<memory::VisualMemory> memory;
  LearningReport report;
  double learn_seconds{0};
};

KeypointModel noisy_model() {
  KeypointModel m;
  m.swapped_fraction = 0.10;  // 10% of the descriptors are another point's
  m.pixel_noise_px = 0.3;
  return m;
}

const Exp1Memory& exp1() {
  static std::unique_ptr<Exp1Memory> cache;
  if (cache) return *cache;
  cache = std::make_unique<Exp1Memory>();
  Exp1Memory& e = *cache;
  e.sc = load_scenario(scenario_file("exp1_object_5dof.json"));
  e.poses = densify(e.sc.key_poses, 1);
  for (std::size_t k = 0; k < e.sc.key_poses.size(); k += 4) {
    Pose side = e.sc.key_poses[k];
    side.t += side.R * Vec3(0.35, 0, 0);
    e.poses.push_back(side);
  }
  e.views = render_views(e.sc.scene, e.sc.camera, e.poses, e.sc.path_max_incidence_deg, noisy_model(), 100);
  e.memory = make_memory();
  const auto t0 = std::chrono::steady_clock::now();
  const MemoryStatus s = learn_memory(e.views, e.sc.camera, LearningParams{}, *e.memory, &e.report);
  e.learn_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(s, MemoryStatus::Ok) << memory::to_string(s);
  return e;
}

int shared_points(const KeypointList& a, const KeypointList& b) {
  int n = 0;
  for (Count i = 0; i < a.count; ++i)
    for (Count j = 0; j < b.count; ++j) n += a.points[i].debug_id == b.points[j].debug_id ? 1 : 0;
  return n;
}

}  // namespace

TEST(SimMemory, LearningBuildsAConnectedGraphAndVerificationRemovesWrongMatches) {
  const Exp1Memory& e = exp1();
  ASSERT_TRUE(e.memory->valid);
  EXPECT_EQ(e.memory->image_count, 44);
  std::printf("exp1 memory: %d images, %d edges (%d pairs), learning %.2f s; matches raw %d (wrong %d) -> verified %d (wrong %d)\n",
              e.memory->image_count, e.memory->edge_count, static_cast<int>(e.report.pairs.size()), e.learn_seconds,
              e.report.raw, e.report.wrong_raw, e.report.verified, e.report.wrong_verified);
  EXPECT_GT(e.report.wrong_raw, 50);
  EXPECT_LT(e.report.wrong_verified * 5, e.report.wrong_raw);  // >= 80% of wrong matches removed
  // Every consecutive memory view along the key path is linked.
  for (std::size_t i = 0; i + 1 < 39; ++i) {
    bool linked = false;
    for (Count k = 0; k < e.memory->edge_count; ++k)
      linked = linked || (e.memory->edges[k].a == i && e.memory->edges[k].b == i + 1);
    EXPECT_TRUE(linked) << i;
  }
  for (Count k = 0; k < e.memory->edge_count; ++k) {
    EXPECT_GE(e.memory->edges[k].verified_matches, LearningParams{}.min_edge_matches);
    // hop_cost + m^2 + u^2: u <= 1, m (mean image motion / f) well below 1 here.
    EXPECT_GE(e.memory->edges[k].weight, static_cast<float>(LearningParams{}.hop_cost));
    EXPECT_LE(e.memory->edges[k].weight, 2.0f);
  }
  memory::NodePath p;
  ASSERT_EQ(memory::shortest_path(*e.memory, 0, 38, p), MemoryStatus::Ok);
  EXPECT_LE(p.count, kMaxPathImages);
  EXPECT_NE(describe_memory(*e.memory).find("connected components: 1"), std::string::npos);
  const std::string dot = memory_to_dot(*e.memory, &p, 0, 38);
  EXPECT_NE(dot.find("color=red"), std::string::npos);
  EXPECT_NE(dot.find("n0 -- n1"), std::string::npos);
}

TEST(SimMemory, LocalizationAccuracyOnSeededQueriesWithTenPercentWrongDescriptors) {
  const Exp1Memory& e = exp1();
  auto ws = std::make_unique<memory::LocalizeWorkspace>();
  auto query = std::make_unique<KeypointList>();
  int right = 0, within = 0, total = 0;
  Real extra = 0;
  int close = 0;
  for (std::size_t i = 0; i + 1 < e.sc.key_poses.size(); ++i) {
    for (Real s : {0.25, 0.75}) {
      const Pose q = interpolate(e.sc.key_poses[i], e.sc.key_poses[i + 1], s);
      render_keypoints(e.sc.scene, e.sc.camera, q, e.sc.camera.max_incidence_deg, noisy_model(),
                       90000 + 10 * i + static_cast<int>(4 * s), *query);
      memory::LocalizationResult r;
      const MemoryStatus st = memory::localize(*e.memory, *query, memory::LocalizeParams{}, *ws, r);
      ++total;
      if (st != MemoryStatus::Ok) {
        ADD_FAILURE() << "query " << i << "+" << s << ": " << memory::to_string(st);
        continue;
      }
      // Ground truth: (1) the memory image sharing the most 3D points with the query (content),
      // (2) the memory view nearest in pose (centre distance + 0.5 m/rad x rotation angle).
      int best = 0;
      Real nearest_d = 1e9;
      int nearest = -1;
      for (Count j = 0; j < e.memory->image_count; ++j) {
        best = std::max(best, shared_points(*query, e.memory->images[j]));
        const Real d = (e.poses[j].t - q.t).norm() + 0.5 * rotation_angle_between(e.poses[j], q);
        if (d < nearest_d) {
          nearest_d = d;
          nearest = j;
        }
      }
      const int got = shared_points(*query, e.memory->images[r.node]);
      const Real got_d = (e.poses[r.node].t - q.t).norm() + 0.5 * rotation_angle_between(e.poses[r.node], q);
      right += r.node == nearest ? 1 : 0;
      close += got_d <= nearest_d + 0.1 ? 1 : 0;
      within += got * 10 >= best * 9 ? 1 : 0;
      extra += got_d - nearest_d;
      if (r.node != nearest)
        std::printf("  query %zu+%.2f -> node %d (%.2f m), nearest view %d (%.2f m)\n", i, s, r.node, got_d, nearest, nearest_d);
    }
  }
  std::printf("exp1 localization: %d / %d queries on the nearest memory view, %d / %d within 0.1 m of it (mean excess %.3f m), %d / %d within 90%% of the best shared points\n",
              right, total, close, total, extra / total, within, total);
  EXPECT_GE(close * 10, total * 8);  // measured 32 / 38
  EXPECT_EQ(within, total);
}

TEST(SimMemory, PlanFromTheInitialPoseToTheGoal) {
  const Exp1Memory& e = exp1();
  auto ws = std::make_unique<memory::PlanWorkspace>();
  auto path = std::make_unique<ImagePath>();
  auto view = std::make_unique<KeypointList>();
  render_keypoints(e.sc.scene, e.sc.camera, e.sc.initial_pose, e.sc.camera.max_incidence_deg, noisy_model(), 777, *view);
  memory::PlanParams params;
  params.path.labeling = memory::PathLabeling::ChainNamedByDebugId;
  params.path.margin_px = e.sc.nav.alpha_px;
  memory::PlanResult result;
  const Count goal = 38;  // the last key view
  ASSERT_EQ(memory::plan_from_view(*e.memory, *view, goal, params, *ws, *path, result), MemoryStatus::Ok)
      << "pair " << result.report.first_failed_pair;
  EXPECT_EQ(validate_image_path(*path), Status::Ok);
  std::printf("exp1 plan: start node %d (verified %d, score %.2f), %d nodes, cost %.2f, psi_0..psi_%d; wrong links:",
              result.localization.node, result.localization.verified_matches, result.localization.score,
              result.nodes.count, result.nodes.cost, path->image_count - 1);
  int wrong = 0, labels = 0;
  for (Count i = 0; i < path->image_count; ++i) {
    wrong += result.report.wrong_links[i];
    labels += path->images[i].count;
    std::printf(" %d", result.report.wrong_links[i]);
  }
  std::printf("\n  |M_i|:");
  for (Count i = 0; i + 1 < path->image_count; ++i) {
    std::printf(" %d", path->sets[i].count);
    EXPECT_GE(path->sets[i].count, 8) << i;
  }
  std::printf("\n");
  EXPECT_LT(wrong * 50, labels);  // < 2% of the path's points are on a wrong chain
  EXPECT_LE(result.localization.node, 2);
  EXPECT_EQ(result.nodes.nodes[result.nodes.count - 1], goal);
}

TEST(SimMemory, ViewThatMatchesNothingIsNotLocalized) {
  const Exp1Memory& e = exp1();
  KeypointModel garbage = noisy_model();
  garbage.random_fraction = 1.0;
  auto view = std::make_unique<KeypointList>();
  render_keypoints(e.sc.scene, e.sc.camera, e.sc.initial_pose, e.sc.camera.max_incidence_deg, garbage, 5, *view);
  ASSERT_GT(view->count, 20);
  auto ws = std::make_unique<memory::PlanWorkspace>();
  auto path = std::make_unique<ImagePath>();
  memory::PlanResult result;
  EXPECT_EQ(memory::plan_from_view(*e.memory, *view, 38, memory::PlanParams{}, *ws, *path, result),
            MemoryStatus::NotLocalized);
  EXPECT_EQ(result.localization.node, -1);
  EXPECT_EQ(path->image_count, 0);
  EXPECT_NE(validate_image_path(*path), Status::Ok);
}

TEST(SimMemory, FileOnDiskRoundTripSizeAndLoadTime) {
  const Exp1Memory& e = exp1();
  const std::string file = ::testing::TempDir() + "vmnav_exp1_memory.vmm";
  save_memory_file(*e.memory, file);
  auto loaded = make_memory();
  std::size_t bytes = 0;
  ASSERT_EQ(load_memory_from_disk(file, *loaded, &bytes), MemoryStatus::Ok);
  EXPECT_EQ(bytes, memory::memory_file_size(*e.memory));
  EXPECT_EQ(memory_to_bytes(*loaded), memory_to_bytes(*e.memory));
  const std::vector<std::uint8_t> image = memory_to_bytes(*e.memory);
  const int reps = 50;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) ASSERT_EQ(memory::load_memory_file(image.data(), image.size(), *loaded), MemoryStatus::Ok);
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / reps;
  std::printf("exp1 memory file: %zu bytes, load_memory_file %.0f us (host, from RAM); sizeof VisualMemory %zu, KeypointList %zu, Keypoint %zu, MemoryEdge %zu\n",
              bytes, us, sizeof(memory::VisualMemory), sizeof(KeypointList), sizeof(memory::Keypoint), sizeof(memory::MemoryEdge));
  std::remove(file.c_str());
}
