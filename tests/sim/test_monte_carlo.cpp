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
#include <fstream>
#include <iterator>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "noisy_camera.hpp"
#include "vmnav/core/replay/replay.hpp"
#include "vmnav/sim/replay_writer.hpp"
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

// VMNAV_MC_SEED=S: only the run of seed S (one the test printed as failed), with its progress
// lines; the verdict is then the run's summary alone (diagnostics: no rate is asserted).
// With it, VMNAV_MC_RECORD=FILE records the run's navigator inputs and outputs (the golden
// replay format: `vmnav-replay FILE` replays it on any target), VMNAV_MC_TICKS=N stops it
// after N ticks.
bool single_seed(std::uint64_t& seed) {
  const char* e = std::getenv("VMNAV_MC_SEED");
  if (e == nullptr || *e == '\0') return false;
  seed = std::strtoull(e, nullptr, 10);
  return true;
}

// VMNAV_MC_LOOKAHEAD=L: the scenarios run with NavigatorParams::selection_lookahead = L (>= 1)
// instead of their own: what a shorter look-ahead costs in convergence (docs/benchmarks.md,
// the worst tick's limits). Unset, empty or not a positive number: the scenario's value.
void apply_lookahead_override(Scenario& sc) {
  const char* e = std::getenv("VMNAV_MC_LOOKAHEAD");
  if (e == nullptr || *e == '\0') return;
  const int l = std::atoi(e);
  if (l >= 1) sc.nav.selection_lookahead = static_cast<Count>(l);
}

// One Monte Carlo run: seed's start pose, noise and outliers; `rejected` counts the ticks with
// rejected outliers; verbose: every tick's status (VMNAV_MC_SEED).
RunSummary run_seed(const Scenario& nominal, const RenderedPath& rp, std::uint64_t seed, bool verbose, int& rejected,
                    const std::function<void(const NavOutput&)>& observe = {},
                    std::optional<ReplayWriter>* record = nullptr,
                    int max_ticks = -1) {
  const bool ground = nominal.robot.kind != RobotKind::FreeFlying;
  Scenario sc = nominal;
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
  o.quiet = !verbose;
  o.max_iterations = max_ticks;
  rejected = 0;
  if (record != nullptr) record->emplace(sc.nav, *rp.path);  // the seed's parameters
  o.on_tick = [&](const TrackedFrame& f, Real t, const NavOutput& out) {
    if (record != nullptr) (*record)->add_tick(f, t, out);
    rejected += out.status.rejected_count > 0;
    if (observe) observe(out);
    if (!verbose) return;
    const NavStatus& st = out.status;
    std::printf("  t=%.2f %s (%s, %s) set %d visible %d tracked %d/%d rejected %d final d %.4f e %.2e "
                "margin %.0f px v %.4f %.4f %.4f w %.4f %.4f %.4f\n",
                static_cast<double>(t), to_string(st.state), to_string(st.fault), to_string(st.detail),
                static_cast<int>(st.interest_set), static_cast<int>(st.visible_count),
                static_cast<int>(st.tracked_count), static_cast<int>(f.count), static_cast<int>(st.rejected_count),
                static_cast<double>(st.final_distance), static_cast<double>(st.final_error),
                static_cast<double>(st.min_border_margin_px), out.v[0], out.v[1], out.v[2], out.v[3], out.v[4],
                out.v[5]);
  };
  return run_scenario(sc, rp, o).summary;
}

bool success(const RunSummary& S) {
  return S.converged && S.final_translation_error_m < 0.02 && S.final_rotation_error_deg < 1.0;
}

// A scenario of the Monte Carlo, and its bound on the stops for a geometry failure (per run,
// on average; < 0: none asserted).
struct McCase {
  const char* file;
  double max_geometry_failures_per_run;
};
void PrintTo(const McCase& c, std::ostream* os) { *os << c.file; }

class MonteCarlo : public ::testing::TestWithParam<McCase> {};

TEST_P(MonteCarlo, NoiseOutliersAndRandomStartsConvergeInAtLeast95Percent) {
  const char* const file = GetParam().file;
  Scenario nominal = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + file);
  apply_lookahead_override(nominal);
  const RenderedPath rp = render_path(nominal);
  std::uint64_t only_seed = 0;
  const bool single = single_seed(only_seed);
  const int n = single ? 1 : runs_per_scenario();
  std::vector<Real> err_m, err_deg;
  int successes = 0, rejected_ticks = 0, deferred_changes = 0, pose_refits = 0;
  int fault_ticks = 0, geometry_faults = 0;
  std::vector<int> failed_seeds;
  for (int k = 0; k < n; ++k) {
    const std::uint64_t seed = single ? only_seed : 7000 + static_cast<std::uint64_t>(k);
    int rejected = 0;
    const char* record_file = single ? std::getenv("VMNAV_MC_RECORD") : nullptr;
    const char* ticks_env = single ? std::getenv("VMNAV_MC_TICKS") : nullptr;
    std::optional<ReplayWriter> recording;  // made by run_seed with the seed's parameters
    const RunSummary S = run_seed(
        nominal, rp, seed, single, rejected,
        [&](const NavOutput& out) {
          fault_ticks += out.status.state == NavState::Fault;
          geometry_faults += out.status.state == NavState::Fault && out.status.fault == FaultReason::GeometryFailure;
        },
        record_file != nullptr ? &recording : nullptr, ticks_env != nullptr ? std::atoi(ticks_env) : -1);
    if (recording) {
      recording->save(record_file);
      std::printf("recorded %u ticks to %s, run hash %016llx\n", static_cast<unsigned>(recording->ticks()), record_file,
                  static_cast<unsigned long long>(recording->run_hash()));
    }
    rejected_ticks += rejected;
    deferred_changes += S.deferred_set_changes;
    pose_refits += S.final_pose_refits;
    err_m.push_back(S.converged ? S.final_translation_error_m : 1e9);
    err_deg.push_back(S.converged ? S.final_rotation_error_deg : 1e9);
    if (success(S)) ++successes; else failed_seeds.push_back(static_cast<int>(seed));
  }
  std::vector<Real> m = err_m, d = err_deg;
  std::sort(m.begin(), m.end());
  std::sort(d.begin(), d.end());
  const Real rate = static_cast<Real>(successes) / n;
  std::printf("%s (selection_lookahead %d): %d runs, success %.1f %%, final error median %.3g m / %.3g deg, worst %.3g m / %.3g deg "
              "(1e9: not converged), %d ticks with rejected outliers; %d fault ticks at v = 0 (%d geometry "
              "failures, the rest mostly the resume rule's), %d deferred set changes, %d ground pose refits\n",
              file, static_cast<int>(nominal.nav.selection_lookahead), n, 100 * rate, m[m.size() / 2], d[d.size() / 2], m.back(), d.back(), rejected_ticks,
              fault_ticks, geometry_faults, deferred_changes, pose_refits);
  for (int s : failed_seeds) std::printf("  failed: seed %d\n", s);
  if (single) GTEST_SKIP() << "VMNAV_MC_SEED=" << only_seed << ": one run, diagnostics only (no rate asserted)";
  EXPECT_GE(rate, 0.95);
  EXPECT_GT(rejected_ticks, 0);  // the outliers were there and were rejected
  // Each geometry failure stops the robot from full speed (and 2 more ticks while resuming).
  // A mean over 100 runs or more: the sanitize preset's 20 (VMNAV_MC_RUNS) would see 1.5 of
  // them a scenario, too few for a bound.
  if (GetParam().max_geometry_failures_per_run >= 0 && n >= 100) {
    EXPECT_LE(static_cast<double>(geometry_faults) / n, GetParam().max_geometry_failures_per_run);
  }
}

// exp1 and exp2: 0.08 and 0.06 geometry failures a run (200 runs), 0.42 and 0.28 before
// RANSAC took last tick's F as its prior (RobustParams::prior); the bound sits between.
INSTANTIATE_TEST_SUITE_P(Paper, MonteCarlo,
                         ::testing::Values(McCase{"exp1_object_5dof.json", 0.2},
                                           McCase{"exp2_object_5dof_other_start.json", 0.2}));

// The corridor (ground robots): the final servo ends on the filtered metric pose (above).
INSTANTIATE_TEST_SUITE_P(Corridor, MonteCarlo,
                         ::testing::Values(McCase{"exp3_corridor_2dof.json", -1},
                                           McCase{"exp4_corridor_unicycle.json", -1}));

// exp3's Monte Carlo seeds 7067 and 7084 reached the goal position (6-10 mm) with the polar
// law's bearing swinging under noise, and turned 35 deg until psi_N's points left the view (the
// set lost, not converged). The heading bound (final_heading_max_rad) keeps them in view: both
// converge. (With final_heading_max_rad = 0 both fail again: checked by hand.)
TEST(MonteCarloSeeds, TheGroundServoKeepsTheGoalsPointsInViewNearTheGoal) {
  const Scenario nominal = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/exp3_corridor_2dof.json");
  ASSERT_GT(nominal.nav.final_heading_max_rad, 0);
  const RenderedPath rp = render_path(nominal);
  for (const std::uint64_t seed : {7067u, 7084u}) {
    int rejected = 0;
    const RunSummary S = run_seed(nominal, rp, seed, false, rejected);
    EXPECT_TRUE(success(S)) << "seed " << seed << ": " << to_string(S.final_state) << " ("
                            << to_string(S.final_fault) << "), " << S.final_translation_error_m << " m, "
                            << S.final_rotation_error_deg << " deg";
  }
}

// exp3's seed 7204 and exp4's seed 7186 took the final set ~9 m from the goal, and the first
// pose measurement of the ground servo (the planar fallback's, at the set change, from a
// homography that did not fit its correspondences) put the robot 33 m off on the wrong side.
// The filter's gate follows its estimate, so the estimate shrank to the goal before it could
// grow out to the measurements: "at the goal", the law turned in place until the set was
// lost. Two fixes, each enough for both seeds (checked by hand, each without the other): the
// planar fallback takes no homography that misses its correspondences, and measurements
// outside the gate for final_pose_reset_ticks ticks restart the estimate. (Without both,
// both seeds lose the set again.)
TEST(MonteCarloSeeds, TheGroundServoStartsFromARightPoseFarFromTheGoal) {
  const std::pair<const char*, std::uint64_t> runs[] = {{"exp3_corridor_2dof.json", 7204u},
                                                        {"exp4_corridor_unicycle.json", 7186u}};
  for (const auto& [file, seed] : runs) {
    const Scenario nominal = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + file);
    ASSERT_GT(nominal.nav.final_pose_reset_ticks, 0);
    const RenderedPath rp = render_path(nominal);
    int rejected = 0;
    const RunSummary S = run_seed(nominal, rp, seed, false, rejected);
    EXPECT_TRUE(success(S)) << file << " seed " << seed << ": " << to_string(S.final_state) << " ("
                            << to_string(S.final_fault) << "), " << S.final_translation_error_m << " m, "
                            << S.final_rotation_error_deg << " deg";
  }
}

// exp4's seed 7186 selected its last set M_8 at t = 2.44 s on a view of 18 tracked points
// whose robust view had no geometry (the planar fallback's fit check; the selection's view runs
// no RANSAC and no fit check). The navigator stopped the robot from 0.5 m/s (TooFewPoints),
// held zero while resuming, and started the ground servo from standstill. The change now waits
// for a view it can servo on: that tick stays on M_7 (set_change_deferred), the next one
// changes, and the robot keeps its speed. (With the change committed regardless, there is no
// deferred tick: checked.)
// A run's first ticks are replayed from a recording (tests/sim/data/): the simulation differs
// in its last bits between compilers, and a noisy run then diverges, but the core does not, so
// every build sees the same ticks. Seed 7186's recording (70 ticks of the closed loop at
// 6131751) stopped exercising the change with the local refit of the set change's RANSAC: on
// its deferred tick M_7's view, refit on 28 inliers instead of 26, met the corridor's
// decomposition failure (a GeometryFailure stop; see the ground servo's test below). The
// recording is now exp4's seed 9028: of 5000 runs at that commit (exp3 and exp4, seeds
// 7000-9499), three deferred a change (exp3's 7418 and 9028, exp4's 9028), and this one keeps
// 0.5 m/s through it with no fault (exp3's 7418 slowed to 0.4 m/s on its deferred tick, the
// rate limit's step; its 9028 had fault ticks). Its first 30 ticks, made with
// VMNAV_MC_SEED=9028 VMNAV_MC_TICKS=30 VMNAV_MC_RECORD=... build/host/bin/test_monte_carlo
// --gtest_filter='Corridor/*/1' (the change to M_8 is deferred at tick 21, committed at 22).
TEST(MonteCarloSeeds, ASetChangeWithoutGeometryStaysOnTheSetItLeavesInsteadOfStopping) {
  std::ifstream in(std::string(VMNAV_TEST_DATA_DIR) + "/exp4_seed9028_set_change.vmrp", std::ios::binary);
  ASSERT_TRUE(in.good());
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  struct Watch final : replay::TickObserver {
    std::vector<NavOutput> outs;
    void before_step(std::uint32_t, const TrackedFrame&, double) override {}
    void after_step(std::uint32_t, const NavOutput& out) override { outs.push_back(out); }
  } watch;
  auto ws = std::make_unique<replay::Workspace>();
  replay::MemorySource src(bytes.data(), bytes.size());
  const replay::Result r = replay::run(src, *ws, &watch);
  ASSERT_TRUE(r.match()) << replay::to_string(r.status) << " in " << r.section << ", first mismatch "
                         << r.first_mismatch;  // the recorded outputs, bit for bit, in this build
  const Count last_set = ws->path.set_count() - 1;
  int deferred = 0, first_deferred = -1, first_final = -1, faults_in_between = 0;
  for (int k = 0; k < static_cast<int>(watch.outs.size()); ++k) {
    const NavOutput& out = watch.outs[static_cast<std::size_t>(k)];
    const NavStatus& st = out.status;
    if (st.set_change_deferred) {
      if (deferred++ == 0) first_deferred = k;
      EXPECT_EQ(st.interest_set, last_set - 1) << k;   // stayed on M_7
      EXPECT_GT(out.v.head<3>().norm(), 0.4) << k;     // the corridor's 0.5 m/s, not a stop
    }
    if (first_final < 0 && st.interest_set == last_set) first_final = k;
    // From the deferred tick to the change: where the old code stopped and resumed.
    if (first_deferred >= 0 && first_final < 0 && st.state == NavState::Fault) ++faults_in_between;
    EXPECT_EQ(st.deferred_set_changes, static_cast<std::uint32_t>(deferred)) << k;  // counted since load()
  }
  ASSERT_GE(deferred, 1);
  EXPECT_GT(first_final, first_deferred);
  EXPECT_EQ(faults_in_between, 0);
}

// In a noisy corridor run the plane of the 3 reference points often decomposes into no
// candidate with them in front (NoValidSolution): ~7 ticks a run in the ground servo, each a
// GeometryFailure, a stop and a resume from zero (2852 such ticks in 400 runs of exp3 and exp4
// at f98588f). The pose is then fitted on all the tracked points from the last tick's pose.
// Counted over 10 seeds of each corridor scenario, not one: a noisy closed loop reaches another
// tick at the slightest change of the core (or of the compiler's simulation), and a fault
// remains possible where the last tick's pose was itself off. Without the refit these runs
// see 44 (exp3) and 75 (exp4) faults in the servo (checked); with it, 0 and 1.
TEST(MonteCarloSeeds, TheGroundServoMeasuresItsPoseWhenTheDecompositionFails) {
  for (const char* file : {"exp3_corridor_2dof.json", "exp4_corridor_unicycle.json"}) {
    const Scenario nominal = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/" + file);
    ASSERT_TRUE(nominal.nav.final_pose_all_points);
    const RenderedPath rp = render_path(nominal);
    const Count last_set = rp.path->set_count() - 1;
    int geometry_faults_in_servo = 0;
    std::uint32_t refits = 0;
    for (std::uint64_t seed = 7180; seed < 7190; ++seed) {
      bool servo_measured = false;
      int rejected = 0;
      const RunSummary S = run_seed(nominal, rp, seed, false, rejected, [&](const NavOutput& out) {
        const NavStatus& st = out.status;
        if (st.interest_set != last_set) return;
        if (st.state == NavState::FinalServo) servo_measured = true;
        if (servo_measured && st.state == NavState::Fault && st.fault == FaultReason::GeometryFailure)
          ++geometry_faults_in_servo;
      });
      refits += S.final_pose_refits;
      EXPECT_TRUE(success(S)) << file << " seed " << seed << ": " << to_string(S.final_state) << " ("
                              << to_string(S.final_fault) << "), " << S.final_translation_error_m << " m";
    }
    std::printf("%s, seeds 7180-7189: %d geometry faults in the ground servo, %u pose refits\n", file,
                geometry_faults_in_servo, refits);
    EXPECT_LE(geometry_faults_in_servo, 4) << file;
    EXPECT_GT(refits, 0u) << file;
  }
}

}  // namespace
