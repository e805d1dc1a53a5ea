// The paper's experiments with the qualitative navigator (noise-free), all four scenarios held
// to the bounds (< 1 mm, < 0.1 deg, interest points inside the image), and the
// corridor runs to the paper's claim that the robot does not converge to the turned views.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "vmnav/sim/runner.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

class Experiment : public ::testing::TestWithParam<const char*> {};

TEST_P(Experiment, QualitativeNavigatorConverges) {
  const Scenario sc = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + GetParam());
  const RenderedPath rp = render_path(sc);
  RunOptions o;
  o.controller = "qualitative";
  o.quiet = true;
  const RunResult r = run_scenario(sc, rp, o);
  const RunSummary& S = r.summary;
  std::printf("%s: converged %d, %d iterations, %.3g m, %.3g deg, margin %.1f px, path %.3f m\n",
              GetParam(), S.converged, S.iterations, S.final_translation_error_m,
              S.final_rotation_error_deg, S.min_border_margin_px, S.path_length_m);
  EXPECT_TRUE(S.converged);
  EXPECT_LT(S.final_translation_error_m, 1e-3);
  EXPECT_LT(S.final_rotation_error_deg, 0.1);
  EXPECT_GT(S.min_border_margin_px, 0);
  EXPECT_LE(S.max_speed, sc.nav.v_max + 1e-12);
  EXPECT_LE(S.max_rot_speed, sc.nav.w_max + 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Paper, Experiment,
                         ::testing::Values("exp1_object_5dof.json",
                                           "exp2_object_5dof_other_start.json",
                                           "exp3_corridor_2dof.json",
                                           "exp4_corridor_unicycle.json"));

// METHOD.md 5.3: psi_1, psi_3 and psi_6 are turned 20-25 deg from the direction of travel; the
// robot must pass them without converging to them (its heading never comes within 10 deg of
// theirs), and every interest set is visited in order.
TEST(Corridor, DoesNotConvergeToTheTurnedViews) {
  for (const char* file : {"exp3_corridor_2dof.json", "exp4_corridor_unicycle.json"}) {
    const Scenario sc = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + file);
    const RenderedPath rp = render_path(sc);
    RunOptions o;
    o.quiet = true;
    const RunResult r = run_scenario(sc, rp, o);
    ASSERT_TRUE(r.summary.converged) << file;
    EXPECT_EQ(r.summary.interest_set_changes, static_cast<int>(sc.key_poses.size()) - 2) << file;
    for (std::size_t k : {std::size_t{1}, std::size_t{3}, std::size_t{6}}) {
      const Mat3 kR = sc.key_poses[k].R;
      Real closest_deg = 180;
      for (const TickRecord& rec : r.ticks) {
        const Real c = ((kR.transpose() * rec.pose.R).trace() - 1) / 2;
        const Real deg = std::acos(std::max(Real(-1), std::min(Real(1), c))) * 180 / M_PI;
        closest_deg = std::min(closest_deg, deg);
      }
      std::printf("%s: closest heading to psi_%zu: %.1f deg\n", file, k, closest_deg);
      EXPECT_GT(closest_deg, 10.0) << file << " psi_" << k;
    }
  }
}

}  // namespace
