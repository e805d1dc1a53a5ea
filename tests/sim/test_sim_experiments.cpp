// The paper's experiments with the qualitative navigator (noise-free): the runs that converge
// today are held to the bounds (< 1 mm, < 0.1 deg, interest points inside the image).
#include <gtest/gtest.h>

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
                                           "exp2_object_5dof_other_start.json"));

}  // namespace
