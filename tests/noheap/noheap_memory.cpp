// No heap in the robot-side visual memory: loading a memory file, localization, Dijkstra,
// building the ImagePath, the whole plan_from_view, matching/verification and the writer,
// success and failure paths, under an allocation counter. Inputs are prepared outside.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "../unit/memory_fixture.hpp"
#include "alloc_counter.hpp"
#include "vmnav/core/memory/localization.hpp"
#include "vmnav/core/memory/matching.hpp"
#include "vmnav/core/memory/memory_file.hpp"
#include "vmnav/core/memory/path_planning.hpp"

using namespace vmnav;
using namespace vmnav::memory;
using namespace vmnav::memtest;

TEST(NoHeapMemory, LoadLocalizePlanBuildPath) {
  const World w = make_world(12);
  const auto source = make_line_memory(w, 10, 0.5);
  std::vector<std::uint8_t> file(memory_file_size(*source));
  std::vector<std::uint8_t> out_file(file.size());
  std::size_t written = 0;
  ASSERT_EQ(write_memory_file(*source, file.data(), file.size(), written), MemoryStatus::Ok);
  std::vector<std::uint8_t> corrupt = file;
  corrupt[100] ^= 4;
  auto memory = std::make_unique<VisualMemory>();
  auto query = std::make_unique<KeypointList>();
  render_view(w, camera_at(2.0), 321, ViewOptions{}, *query);
  auto lws = std::make_unique<LocalizeWorkspace>();
  auto pws = std::make_unique<PlanWorkspace>();
  auto bws = std::make_unique<PathBuildWorkspace>();
  auto mws = std::make_unique<MatchWorkspace>();
  auto matches = std::make_unique<MatchSet>();
  auto path = std::make_unique<ImagePath>();
  LocalizationResult loc;
  NodePath nodes;
  PathBuildReport report;
  PlanResult plan;
  VerifyResult vr;

  test::AllocScope scope;
  EXPECT_EQ(load_memory_file(corrupt.data(), corrupt.size(), *memory), MemoryStatus::BadCrc);
  EXPECT_EQ(load_memory_file(file.data(), 10, *memory), MemoryStatus::Truncated);
  EXPECT_EQ(localize(*memory, *query, LocalizeParams{}, *lws, loc), MemoryStatus::NotLoaded);
  EXPECT_EQ(load_memory_file(file.data(), file.size(), *memory), MemoryStatus::Ok);
  EXPECT_EQ(crc32(file.data(), file.size()), crc32(file.data(), file.size()));
  EXPECT_EQ(localize(*memory, *query, LocalizeParams{}, *lws, loc), MemoryStatus::Ok);
  EXPECT_EQ(loc.node, 4);
  EXPECT_EQ(shortest_path(*memory, 0, 99, nodes), MemoryStatus::InvalidArgument);
  EXPECT_EQ(shortest_path(*memory, loc.node, 9, nodes), MemoryStatus::Ok);
  EXPECT_EQ(build_image_path(*memory, nodes, query.get(), nullptr, PathBuildParams{}, *bws, *path, report),
            MemoryStatus::Ok);
  EXPECT_EQ(plan_from_view(*memory, *query, 0, PlanParams{}, *pws, *path, plan), MemoryStatus::Ok);
  EXPECT_EQ(match_and_verify(memory->images[0], memory->images[1], 1, MatchParams{}, VerifyParams{}, *mws,
                             *matches, vr),
            MemoryStatus::Ok);
  EXPECT_EQ(match_and_verify(memory->images[0], memory->images[9], 1, MatchParams{}, VerifyParams{}, *mws,
                             *matches, vr),
            MemoryStatus::TooFewMatches);
  EXPECT_EQ(write_memory_file(*memory, out_file.data(), out_file.size(), written), MemoryStatus::Ok);
  EXPECT_EQ(validate_memory(*memory), MemoryStatus::Ok);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(out_file, file);
  EXPECT_EQ(validate_image_path(*path), Status::Ok);
}
