// Dijkstra on hand-made graphs, the ImagePath built along a node path (track chaining), and
// localization on seeded synthetic views.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <algorithm>
#include <cstdlib>
#include <map>
#include <tuple>
#include <memory>

#include "memory_fixture.hpp"
#include "vmnav/core/memory/localization.hpp"
#include "vmnav/core/memory/path_planning.hpp"

using namespace vmnav;
using namespace vmnav::memory;
using namespace vmnav::memtest;

namespace {

/// A memory with `n` nodes (one keypoint each, enough for validate_memory) and these edges.
std::unique_ptr<VisualMemory> graph(int n, std::initializer_list<std::tuple<int, int, float>> edges) {
  auto m = std::make_unique<VisualMemory>();
  m->reset();
  m->image_count = n;
  for (int i = 0; i < n; ++i) {
    m->images[i].count = 1;
    m->images[i].points[0] = Keypoint{};
  }
  for (const auto& [a, b, w] : edges) {
    MemoryEdge& e = m->edges[m->edge_count++];
    e.a = static_cast<std::uint16_t>(a);
    e.b = static_cast<std::uint16_t>(b);
    e.verified_matches = 20;
    e.weight = w;
  }
  EXPECT_EQ(seal_memory(*m), MemoryStatus::Ok);
  return m;
}

int shared_points(const KeypointList& a, const KeypointList& b) {
  int n = 0;
  for (Count i = 0; i < a.count; ++i)
    for (Count j = 0; j < b.count; ++j) n += a.points[i].debug_id == b.points[j].debug_id ? 1 : 0;
  return n;
}

std::vector<Count> nodes_of(const NodePath& p) { return std::vector<Count>(p.nodes, p.nodes + p.count); }

}  // namespace

TEST(MemoryDijkstra, ShortestByWeightNotByHops) {
  // 0-1-2-3 costs 3 x 1.1 = 3.3; 0-4-3 costs 2 x 1.9 = 3.8; 0-5-3 costs 1.0 + 5.
  const auto m = graph(6, {{0, 1, 1.1f}, {1, 2, 1.1f}, {2, 3, 1.1f}, {0, 4, 1.9f}, {4, 3, 1.9f}, {0, 5, 1.0f}, {5, 3, 5.0f}});
  NodePath p;
  ASSERT_EQ(shortest_path(*m, 0, 3, p), MemoryStatus::Ok);
  EXPECT_EQ(nodes_of(p), (std::vector<Count>{0, 1, 2, 3}));
  EXPECT_NEAR(p.cost, 3.3, 1e-6);
  // Reverse direction uses the same undirected edges.
  ASSERT_EQ(shortest_path(*m, 3, 0, p), MemoryStatus::Ok);
  EXPECT_EQ(nodes_of(p), (std::vector<Count>{3, 2, 1, 0}));
  ASSERT_EQ(shortest_path(*m, 4, 4, p), MemoryStatus::Ok);
  EXPECT_EQ(nodes_of(p), (std::vector<Count>{4}));
  EXPECT_EQ(p.cost, 0);
}

TEST(MemoryDijkstra, TiesAreBrokenTheSameWayEveryTime) {
  // Two equal paths 0-1-3 and 0-2-3: the lower index settles first, so 0-1-3.
  const auto m = graph(4, {{0, 2, 1.0f}, {2, 3, 1.0f}, {0, 1, 1.0f}, {1, 3, 1.0f}});
  NodePath p;
  ASSERT_EQ(shortest_path(*m, 0, 3, p), MemoryStatus::Ok);
  EXPECT_EQ(nodes_of(p), (std::vector<Count>{0, 1, 3}));
}

TEST(MemoryDijkstra, UnreachableGoalAndBadArguments) {
  const auto m = graph(5, {{0, 1, 1.0f}, {1, 2, 1.0f}, {3, 4, 1.0f}});
  NodePath p;
  EXPECT_EQ(shortest_path(*m, 0, 4, p), MemoryStatus::NoPath);
  EXPECT_EQ(p.count, 0);
  EXPECT_EQ(shortest_path(*m, 0, 5, p), MemoryStatus::InvalidArgument);
  EXPECT_EQ(shortest_path(*m, -1, 2, p), MemoryStatus::InvalidArgument);
  auto empty = graph(3, {});
  EXPECT_EQ(shortest_path(*empty, 0, 2, p), MemoryStatus::NoPath);
  empty->valid = false;
  EXPECT_EQ(shortest_path(*empty, 0, 2, p), MemoryStatus::NotLoaded);
}

TEST(MemoryDijkstra, LongChainAtCapacity) {
  auto m = std::make_unique<VisualMemory>();
  m->image_count = kMaxMemoryImages;
  for (Count i = 0; i < kMaxMemoryImages; ++i) m->images[i].count = 0;
  for (Count i = 0; i + 1 < kMaxMemoryImages; ++i) {
    MemoryEdge& e = m->edges[m->edge_count++];
    e.a = static_cast<std::uint16_t>(i + 1);  // stored reversed: direction does not matter
    e.b = static_cast<std::uint16_t>(i);
    e.verified_matches = 9;
    e.weight = 1.0f;
  }
  ASSERT_EQ(seal_memory(*m), MemoryStatus::Ok);
  NodePath p;
  ASSERT_EQ(shortest_path(*m, 0, kMaxMemoryImages - 1, p), MemoryStatus::Ok);
  ASSERT_EQ(p.count, kMaxMemoryImages);
  for (Count i = 0; i < p.count; ++i) EXPECT_EQ(p.nodes[i], i);
}

class MemoryPathBuild : public ::testing::Test {
 protected:
  void SetUp() override {
    world = make_world(8);
    memory = make_line_memory(world, 12, 0.5);
    ws = std::make_unique<PathBuildWorkspace>();
    path = std::make_unique<ImagePath>();
  }
  World world;
  std::unique_ptr<VisualMemory> memory;
  std::unique_ptr<PathBuildWorkspace> ws;
  std::unique_ptr<ImagePath> path;
};

TEST_F(MemoryPathBuild, ChainedLabelsNameTheTrue3DPointsWithCleanMatches) {
  NodePath nodes;
  ASSERT_EQ(shortest_path(*memory, 0, 7, nodes), MemoryStatus::Ok);
  PathBuildParams params;
  params.labeling = PathLabeling::ChainNamedByDebugId;
  PathBuildReport report;
  ASSERT_EQ(build_image_path(*memory, nodes, nullptr, nullptr, params, *ws, *path, report), MemoryStatus::Ok);
  ASSERT_EQ(path->image_count, 8);
  EXPECT_EQ(validate_image_path(*path), Status::Ok);
  for (Count i = 0; i < path->image_count; ++i) {
    EXPECT_EQ(report.node[i], i);
    EXPECT_EQ(report.wrong_links[i], 0);
    ASSERT_EQ(path->images[i].count, memory->images[i].count);
    for (Count k = 0; k < path->images[i].count; ++k) {
      EXPECT_EQ(path->images[i].points[k].id, memory->images[i].points[k].debug_id);
      EXPECT_EQ(path->images[i].points[k].xp().x(), static_cast<Real>(memory->images[i].points[k].u));
    }
  }
  for (Count i = 0; i + 1 < path->image_count; ++i) {
    EXPECT_GE(report.verified[i], 20);
    EXPECT_EQ(report.set_size[i], path->sets[i].count);
    EXPECT_GE(path->sets[i].count, 8);
  }
}

TEST_F(MemoryPathBuild, FreshLabelsAreConsistentChains) {
  NodePath nodes;
  ASSERT_EQ(shortest_path(*memory, 0, 5, nodes), MemoryStatus::Ok);
  KeypointList* view = new KeypointList;  // the current view as psi_0 (seed 5000, near node 0)
  render_view(world, camera_at(0.1), 5000, ViewOptions{}, *view);
  PathBuildReport report;
  ASSERT_EQ(build_image_path(*memory, nodes, view, nullptr, PathBuildParams{}, *ws, *path, report), MemoryStatus::Ok);
  ASSERT_EQ(path->image_count, 7);
  EXPECT_EQ(report.node[0], -1);
  EXPECT_EQ(report.node[1], 0);
  EXPECT_EQ(validate_image_path(*path), Status::Ok);
  // Every label denotes one physical point, and a point keeps its label along its chain.
  std::map<PointId, std::int32_t> truth_of;
  for (Count i = 0; i < path->image_count; ++i) {
    const KeypointList& src = i == 0 ? *view : memory->images[i - 1];
    for (Count k = 0; k < path->images[i].count; ++k) {
      const auto [it, inserted] = truth_of.emplace(path->images[i].points[k].id, src.points[k].debug_id);
      EXPECT_EQ(it->second, src.points[k].debug_id) << "label " << it->first;
      (void)inserted;
    }
  }
  delete view;
}

TEST_F(MemoryPathBuild, Errors) {
  NodePath nodes;
  PathBuildReport report;
  nodes.count = 1;
  EXPECT_EQ(build_image_path(*memory, nodes, nullptr, nullptr, PathBuildParams{}, *ws, *path, report),
            MemoryStatus::PathTooShort);
  nodes.count = kMaxPathImages + 1;
  for (Count i = 0; i < nodes.count; ++i) nodes.nodes[i] = i % 2;
  EXPECT_EQ(build_image_path(*memory, nodes, nullptr, nullptr, PathBuildParams{}, *ws, *path, report),
            MemoryStatus::PathTooLong);
  nodes.count = 2;
  nodes.nodes[1] = 99;
  EXPECT_EQ(build_image_path(*memory, nodes, nullptr, nullptr, PathBuildParams{}, *ws, *path, report),
            MemoryStatus::InvalidArgument);
  // Two images too far apart to share points: the pair fails, the report says which.
  nodes.count = 3;
  nodes.nodes[0] = 0;
  nodes.nodes[1] = 1;
  nodes.nodes[2] = 11;
  const MemoryStatus s = build_image_path(*memory, nodes, nullptr, nullptr, PathBuildParams{}, *ws, *path, report);
  EXPECT_TRUE(s == MemoryStatus::TooFewMatches || s == MemoryStatus::VerificationFailed) << to_string(s);
  EXPECT_EQ(report.first_failed_pair, 1);
  EXPECT_EQ(path->image_count, 0);
  EXPECT_NE(validate_image_path(*path), Status::Ok);  // the navigator refuses it
  PathBuildParams bad;
  bad.margin_px = -1;
  nodes.nodes[2] = 2;
  EXPECT_EQ(build_image_path(*memory, nodes, nullptr, nullptr, bad, *ws, *path, report), MemoryStatus::InvalidArgument);
  memory->valid = false;
  EXPECT_EQ(build_image_path(*memory, nodes, nullptr, nullptr, PathBuildParams{}, *ws, *path, report),
            MemoryStatus::NotLoaded);
}

TEST(MemoryLocalization, FindsTheNodeOfSeededViewsAndRefusesUnknownOnes) {
  const World w = make_world(9);
  const auto memory = make_line_memory(w, 12, 0.5);
  auto ws = std::make_unique<LocalizeWorkspace>();
  auto query = std::make_unique<KeypointList>();
  int right = 0, total = 0;
  for (int i = 0; i < 12; ++i) {
    for (int rep = 0; rep < 3; ++rep) {
      // Near node i (within 0.1 m and 0.03 rad), fresh descriptor noise, some corrupted.
      ViewOptions opt;
      opt.random_fraction = 0.1;
      render_view(w, camera_at(0.5 * i + 0.05 * (rep - 1), 0.015 * (rep - 1)), 7000 + 10 * i + rep, opt, *query);
      LocalizationResult r;
      ASSERT_EQ(localize(*memory, *query, LocalizeParams{}, *ws, r), MemoryStatus::Ok) << i;
      ++total;
      // Right: the node sharing the most 3D points with the query (ground truth by debug id).
      int best_shared = 0;
      for (int j = 0; j < 12; ++j) best_shared = std::max(best_shared, shared_points(*query, memory->images[j]));
      // Right: node i, the nearest memory view by construction (and it shares >= 90% of the
      // best shared points, ground truth by debug id).
      const bool ok = r.node == i;
      EXPECT_GE(10 * shared_points(*query, memory->images[r.node]), 9 * best_shared);
      right += ok ? 1 : 0;
      EXPECT_LE(std::abs(r.node - i), 1);
      if (!ok)
        std::printf("query near %d -> %d (verified %d, raw %d, runner-up %d with %d)\n", i, r.node,
                    r.verified_matches, r.raw_matches, r.runner_up, r.runner_up_verified);
      EXPECT_GE(r.verified_matches, 15);
      EXPECT_GT(r.score, 0.2);
    }
  }
  std::printf("localization on seeded synthetic views: %d / %d right\n", right, total);
  EXPECT_GE(right, total - 2);  // a miss is a tie in verified matches with a neighbour

  // A view whose descriptors match nothing: not localized.
  ViewOptions garbage;
  garbage.random_fraction = 1.0;
  render_view(w, camera_at(1.0), 9999, garbage, *query);
  LocalizationResult r;
  EXPECT_EQ(localize(*memory, *query, LocalizeParams{}, *ws, r), MemoryStatus::NotLocalized);
  EXPECT_EQ(r.node, -1);
  // A view from far away (sees other points): not localized either.
  render_view(w, camera_at(30.0), 9998, ViewOptions{}, *query);
  EXPECT_EQ(localize(*memory, *query, LocalizeParams{}, *ws, r), MemoryStatus::NotLocalized);

  LocalizeParams bad;
  bad.candidates = 0;
  EXPECT_EQ(localize(*memory, *query, bad, *ws, r), MemoryStatus::InvalidArgument);
  query->points[0].u = std::numeric_limits<float>::quiet_NaN();
  query->count = 1;
  EXPECT_EQ(localize(*memory, *query, LocalizeParams{}, *ws, r), MemoryStatus::BadKeypoints);
  auto unloaded = std::make_unique<VisualMemory>();
  EXPECT_EQ(localize(*unloaded, *query, LocalizeParams{}, *ws, r), MemoryStatus::NotLoaded);
}

TEST(MemoryLocalization, PlanFromViewGivesALoadableImagePath) {
  const World w = make_world(10);
  const auto memory = make_line_memory(w, 10, 0.5);
  auto ws = std::make_unique<PlanWorkspace>();
  auto path = std::make_unique<ImagePath>();
  auto view = std::make_unique<KeypointList>();
  render_view(w, camera_at(1.55), 4242, ViewOptions{}, *view);  // near node 3
  PlanParams params;
  params.path.labeling = PathLabeling::ChainNamedByDebugId;
  PlanResult result;
  ASSERT_EQ(plan_from_view(*memory, *view, 8, params, *ws, *path, result), MemoryStatus::Ok);
  EXPECT_EQ(result.localization.node, 3);
  EXPECT_EQ(nodes_of(result.nodes), (std::vector<Count>{3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(path->image_count, 7);  // the current view + 6 memory images
  EXPECT_EQ(validate_image_path(*path), Status::Ok);
  EXPECT_EQ(plan_from_view(*memory, *view, 10, params, *ws, *path, result), MemoryStatus::InvalidArgument);
  EXPECT_EQ(path->image_count, 0);
}
