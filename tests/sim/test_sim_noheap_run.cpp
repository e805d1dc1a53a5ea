// No heap in the tick, over a whole run: the frames of a full experiment-1 (and corridor)
// run are recorded from the simulation, then replayed through a fresh Navigator under the
// allocation counter. The replay must also reproduce every output bit for bit (the same
// inputs give the same outputs).
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "vmnav/sim/runner.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

struct Recorded {
  std::vector<TrackedFrame> frames;
  std::vector<Real> times;
  std::vector<NavOutput> outputs;
};

bool same_bits(const NavOutput& a, const NavOutput& b) {
  return std::memcmp(a.v.data(), b.v.data(), sizeof(Real) * 6) == 0 &&
         a.status.state == b.status.state && a.status.fault == b.status.fault &&
         a.status.interest_set == b.status.interest_set &&
         a.status.visible_count == b.status.visible_count &&
         std::memcmp(&a.status.final_error, &b.status.final_error, sizeof(Real)) == 0;
}

// The counter is live in this binary (else the test below would pass vacuously).
TEST(FullRunCounter, CountsAnAllocation) {
  test::AllocScope scope;
  auto p = std::make_unique<std::vector<int>>(10);
  EXPECT_GE(scope.allocations(), 2u);
}

class FullRun : public ::testing::TestWithParam<const char*> {};

TEST_P(FullRun, StepNeverAllocatesAndReplaysBitIdentically) {
  const Scenario sc = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + GetParam());
  const RenderedPath rp = render_path(sc);
  Recorded rec;
  RunOptions o;
  o.quiet = true;
  o.on_tick = [&](const TrackedFrame& f, Real t, const NavOutput& out) {
    rec.frames.push_back(f);
    rec.times.push_back(t);
    rec.outputs.push_back(out);
  };
  const RunResult r = run_scenario(sc, rp, o);
  ASSERT_TRUE(r.summary.converged);
  ASSERT_EQ(rec.frames.size(), r.ticks.size());

  auto nav = std::make_unique<Navigator>();  // large: on the heap, before the scope
  ASSERT_EQ(nav->load(rp.path.get(), sc.nav), Status::Ok);
  std::size_t mismatches = 0;
  std::size_t first_mismatch = rec.frames.size();
  std::uint64_t allocations = 0;
  {
    test::AllocScope scope;
    for (std::size_t k = 0; k < rec.frames.size(); ++k) {
      const NavOutput out = nav->step(rec.frames[k], rec.times[k]);
      if (!same_bits(out, rec.outputs[k])) {
        if (mismatches == 0) first_mismatch = k;
        ++mismatches;
      }
    }
    allocations = scope.allocations();
  }
  std::printf("%s: %zu ticks replayed, %llu allocations, %zu mismatches\n", GetParam(),
              rec.frames.size(), static_cast<unsigned long long>(allocations), mismatches);
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(mismatches, 0u) << "first differing tick " << first_mismatch;
  EXPECT_EQ(nav->status().state, NavState::Converged);
}

INSTANTIATE_TEST_SUITE_P(Paper, FullRun,
                         ::testing::Values("exp1_object_5dof.json", "exp3_corridor_2dof.json"));

}  // namespace
