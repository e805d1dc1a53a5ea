// vmnav/sim/runner.hpp -- the lockstep simulation loop and its outputs.
//
// Time is owned by the loop: t = tick * dt (no wall clock anywhere), so the same scenario and
// controller give bit-identical logs. One tick:
//   track (project the scene at the current pose -> TrackedFrame) -> controller.step(frame, t)
//   -> log -> robot integrates the velocity over dt.
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "vmnav/sim/controller.hpp"
#include "vmnav/sim/scenario.hpp"

namespace vmnav::sim {

struct TickRecord {
  int tick{0};
  Real t{0};
  Pose pose;             ///< camera pose at which the frame was taken
  Vec3 err_t{Vec3::Zero()};   ///< camera centre in the last key view's frame [m]
  Vec3 err_tu{Vec3::Zero()};  ///< theta-u of R_N^T R_c [rad]
  Vec6 v{Vec6::Zero()};       ///< commanded velocity
  Vec6 v_applied{Vec6::Zero()};
  NavStatus status;
  int frame_points{0};
  Real min_margin_px{0};      ///< true min border distance of the interest set's points [px]
  int interest_behind{0};     ///< interest-set points behind the camera
};

struct RunSummary {
  std::string scenario, controller;
  bool converged{false};
  int iterations{0};
  NavState final_state{NavState::Unloaded};
  FaultReason final_fault{FaultReason::None};
  Real final_translation_error_m{0};
  Real final_rotation_error_deg{0};
  Real min_border_margin_px{0};
  int interest_set_changes{0};
  Real path_length_m{0};
  Real max_velocity_jump{0};
  Real max_velocity_jump_at_set_change{0};  ///< |v_k - v_{k-1}| at the ticks the interest set changed
  Real max_speed{0}, max_rot_speed{0};
  std::vector<Real> closest_approach_to_intermediate_m;
  // Runs from a visual memory (RunOptions::memory); start = "path" otherwise.
  std::string start{"path"};
  std::string plan_status;              ///< of the first plan (memory::to_string)
  int localized_node{-1};               ///< memory image of the initial view
  Real localization_score{0};
  std::vector<int> plan_nodes;          ///< memory nodes of the first plan
  int replans{0};                       ///< successful re-plans after the interest set was lost
  std::vector<int> replan_ticks;
  int occluded_ticks{0};                ///< ticks with an occlusion window active
  /// Handover tracker (sim.handover_radius_px > 0): tracks started from the navigator's
  /// predictions, and the fewest points followed on a tick after the first (0 when off).
  int handover_acquired{0};
  int handover_min_followed{0};
  Real initial_m0_visible_fraction{0};
  Real sim_time_s{0};                   ///< time of the last simulated tick (last CSV row)
  /// Visible points that did not fit the tracked frame (kMaxTrackedPoints), summed over the
  /// run, and the ticks that lost some: the navigator never saw them.
  int points_dropped_frame_full{0};
  int ticks_with_dropped_points{0};
  /// GroundRobot final servo: restarts of the base pose estimate (NavStatus::final_pose_restarts),
  /// summed over the loads of the run.
  int final_pose_restarts{0};
  /// Ticks on which a selected set's robust view had no geometry, so the interest set stayed
  /// (NavStatus::set_change_deferred).
  int deferred_set_changes{0};
  /// GroundRobot final servo: ticks measured by the refit from the last pose because the
  /// decomposition had no valid candidate (NavStatus::final_pose_refits), summed over the loads.
  int final_pose_refits{0};
};

struct RunOptions {
  std::string controller{"qualitative"};  ///< qualitative | baseline
  int max_iterations{-1};                 ///< < 0: the scenario's
  bool quiet{false};
  std::function<void(const std::string&)> log;  ///< progress lines (stdout if empty)
  /// Start from this visual memory (the scenario's): localize the initial view, plan to
  /// goal_node, re-plan (up to scenario memory.max_replans) when the interest set is lost.
  /// Qualitative controller only. Null: the rendered key-pose path.
  const memory::VisualMemory* memory{nullptr};
  /// Run the navigator behind the hardware path (sim_hal.hpp: NavigationTask, wire format,
  /// simulated CAN bus, reference receiver) instead of calling it directly.
  bool through_hal{false};
  int goal_node{-1};
  /// Handover tracker only (sim.handover_radius_px > 0): false, it never starts on the
  /// navigator's predictions and follows psi_0's points alone (tests: what the handover carries).
  bool handover_acquires{true};
  /// Called every tick with the controller's exact input and output (recording, replay).
  std::function<void(const TrackedFrame&, Real t, const NavOutput&)> on_tick;
};

struct RunResult {
  std::vector<TickRecord> ticks;
  RunSummary summary;
};

/// Renders the path, builds the controller and robot, runs the loop. Throws ScenarioError.
RunResult run_scenario(const Scenario& sc, const RenderedPath& path, const RunOptions& opt);

/// trajectory.csv, summary.json and, when `plots`, the PNGs (gnuplot). Throws ScenarioError
/// when a file cannot be written or a plot fails (gnuplot missing or failing, a PNG not made);
/// the PNGs of an earlier run in `dir` are deleted first, so none is left stale.
void write_trajectory_csv(const RunResult& r, const std::string& file);
std::string summary_json(const RunResult& r);
void write_outputs(const Scenario& sc, const RunResult& r, const std::string& dir, bool plots);

/// Writes what `body` puts on the stream to `file`, then flushes and closes it. Throws
/// ScenarioError naming the file if it cannot be opened or any write failed (disk full, a
/// directory in the way): an output is never lost silently.
void write_file_checked(const std::string& file, const std::function<void(std::ostream&)>& body);

/// Runs argv[0] (searched on PATH) with these arguments, without a shell (nothing in them is
/// interpreted), in directory `cwd` (empty: the current one), stdout and stderr to `log_file`
/// (empty: /dev/null). Returns its exit status; 127 if it could not be started, 128 + signal
/// if it was killed.
int run_program(const std::vector<std::string>& argv, const std::string& cwd,
                const std::string& log_file);

/// `s` as a gnuplot single-quoted string literal (a ' is written ''). Throws ScenarioError on a
/// line break, which would end the gnuplot command inside the string.
std::string gnuplot_quote(const std::string& s);

}  // namespace vmnav::sim
