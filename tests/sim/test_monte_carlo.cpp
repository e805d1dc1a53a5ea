// Monte Carlo (issue 7): every scenario from VMNAV_MC_RUNS seeded runs (default 200) with a
// random initial pose around the nominal one (+-5 cm, +-2 deg; in the ground plane for the
// ground robots), 0.5 px Gaussian pixel noise and 5 % wrong tracks (random pixels) on every
// frame. Success: converged, final error below 2 cm and 1 deg. Required: >= 95 % success.
// Two settings follow from the noise (measured): the image error never falls to the noise-free
// threshold (1e-5), so the final threshold is 1.5e-3 (1.2 px RMS at f = 800, above the 0.5 px
// noise); and the ground robots end on their metric pose instead of eq. (7): the image error
// cannot tell 1-3 cm of lateral offset, compensated by a yaw, from the noise (1.2 px RMS), and
// eq. (7) with (v_z, w_y) cannot remove that offset. So no hand-over to eq. (7)
// (final_ibvs_distance_m = 0); within 1 cm (d_plane units) of the goal the robot turns in
// place to the goal heading and stops there within 0.005 rad (final_position_tolerance_m,
// final_heading_tolerance_rad), on the pose refitted on all the points and filtered (the
// defaults final_pose_all_points, final_pose_gain).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "noisy_camera.hpp"
#include "vmnav/sim/runner.hpp"
#include "vmnav/sim/se3.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

int runs_per_scenario() {
  const char* e = std::getenv("VMNAV_MC_RUNS");
  const int n = e ? std::atoi(e) : 200;
  return n > 0 ? n : 200;
}

class MonteCarlo : public ::testing::TestWithParam<const char*> {};

TEST_P(MonteCarlo, NoiseOutliersAndRandomStartsConvergeInAtLeast95Percent) {
  const Scenario nominal = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + GetParam());
  const RenderedPath rp = render_path(nominal);
  const bool ground = nominal.robot.kind != RobotKind::FreeFlying;
  const int n = runs_per_scenario();
  std::vector<Real> err_m, err_deg;
  int success = 0, rejected_ticks = 0;
  std::vector<int> failed_seeds;
  for (int k = 0; k < n; ++k) {
    Scenario sc = nominal;
    const std::uint64_t seed = 7000 + static_cast<std::uint64_t>(k);
    sc.sim.seed = seed;
    test::use_noisy_camera(sc);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<Real> u(-1, 1);
    Vec3 dt(0.05 * u(rng), ground ? 0.0 : 0.05 * u(rng), 0.05 * u(rng));
    Vec3 axis = ground ? Vec3(0, 1, 0) : Vec3(u(rng), u(rng), u(rng));
    if (axis.norm() < 1e-6) axis = Vec3(0, 1, 0);
    const Real angle = 2.0 * M_PI / 180.0 * u(rng);
    sc.initial_pose.t += sc.initial_pose.R * dt;  // in the camera frame: level for the ground robots
    sc.initial_pose.R = sc.initial_pose.R * exp_so3(axis.normalized() * angle);
    RunOptions o;
    o.quiet = true;
    int rejected = 0;
    o.on_tick = [&](const TrackedFrame&, Real, const NavOutput& out) { rejected += out.status.rejected_count > 0; };
    const RunSummary S = run_scenario(sc, rp, o).summary;
    rejected_ticks += rejected;
    err_m.push_back(S.converged ? S.final_translation_error_m : 1e9);
    err_deg.push_back(S.converged ? S.final_rotation_error_deg : 1e9);
    const bool ok = S.converged && S.final_translation_error_m < 0.02 && S.final_rotation_error_deg < 1.0;
    if (ok) ++success; else failed_seeds.push_back(static_cast<int>(seed));
  }
  std::vector<Real> m = err_m, d = err_deg;
  std::sort(m.begin(), m.end());
  std::sort(d.begin(), d.end());
  const Real rate = static_cast<Real>(success) / n;
  std::printf("%s: %d runs, success %.1f %%, final error median %.3g m / %.3g deg, worst %.3g m / %.3g deg "
              "(1e9: not converged), %d ticks with rejected outliers\n",
              GetParam(), n, 100 * rate, m[m.size() / 2], d[d.size() / 2], m.back(), d.back(), rejected_ticks);
  for (int s : failed_seeds) std::printf("  failed: seed %d\n", s);
  EXPECT_GE(rate, 0.95);
  EXPECT_GT(rejected_ticks, 0);  // the outliers were there and were rejected
}

INSTANTIATE_TEST_SUITE_P(Paper, MonteCarlo,
                         ::testing::Values("exp1_object_5dof.json", "exp2_object_5dof_other_start.json"));

// The corridor (ground robots): the final servo ends on the filtered metric pose (above).
INSTANTIATE_TEST_SUITE_P(Corridor, MonteCarlo,
                         ::testing::Values("exp3_corridor_2dof.json", "exp4_corridor_unicycle.json"));

}  // namespace
