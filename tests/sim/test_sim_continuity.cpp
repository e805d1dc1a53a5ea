// Continuity of the velocity at changes of interest set (issue 7; Mansard, Remazeilles and
// Chaumette 2009): with the rate limiter off, so that nothing hides the law's own jump, the
// plain switch of law jumps at every set change; the transition term (NavigatorParams::
// transition_time_s) makes the command continuous there, and the runs still converge.
#include <gtest/gtest.h>

#include <string>

#include "vmnav/sim/runner.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

RunSummary run(const char* file, Real transition_time_s, bool rate_limit) {
  Scenario sc = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + file);
  sc.nav.transition_time_s = transition_time_s;
  if (!rate_limit) sc.nav.dv_max = sc.nav.dw_max = 0;
  const RenderedPath rp = render_path(sc);
  RunOptions o;
  o.quiet = true;
  return run_scenario(sc, rp, o).summary;
}

class Continuity : public ::testing::TestWithParam<const char*> {};

TEST_P(Continuity, TransitionTermRemovesTheJumpAtSetChanges) {
  const RunSummary before = run(GetParam(), 0, false);
  const RunSummary after = run(GetParam(), 0.4, false);
  const RunSummary deflt = run(GetParam(), 0.4, true);
  std::printf("%s, rate limit off: max jump at a set change %.4f without the transition term, %.4f with "
              "(%d / %d iterations); max jump overall %.4f / %.4f; defaults (rate limit on): %.4f at set "
              "changes, %.4f overall, %d iterations\n",
              GetParam(), before.max_velocity_jump_at_set_change, after.max_velocity_jump_at_set_change,
              before.iterations, after.iterations, before.max_velocity_jump, after.max_velocity_jump,
              deflt.max_velocity_jump_at_set_change, deflt.max_velocity_jump, deflt.iterations);
  ASSERT_GT(before.interest_set_changes, 3);
  EXPECT_TRUE(after.converged);
  EXPECT_TRUE(deflt.converged);
  EXPECT_GT(before.max_velocity_jump_at_set_change, 0);
  EXPECT_LT(after.max_velocity_jump_at_set_change, before.max_velocity_jump_at_set_change / 5);
  EXPECT_LE(after.max_velocity_jump_at_set_change, deflt.max_velocity_jump_at_set_change + 0.05);
}

INSTANTIATE_TEST_SUITE_P(Paper, Continuity,
                         ::testing::Values("exp1_object_5dof.json", "exp3_corridor_2dof.json"));

}  // namespace
