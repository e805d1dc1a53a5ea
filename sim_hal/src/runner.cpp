#include "vmnav/sim/runner.hpp"

#include "vmnav/sim/memory_run.hpp"
#include "vmnav/sim/sim_hal.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

namespace vmnav::sim {

namespace {

constexpr Real kRad2Deg = Real(180) / Real(M_PI);

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// The increase of a navigator counter since `last` (a counter restarted by a load counts from
// 0); `last` takes the new value.
int count_since(std::uint32_t now, std::uint32_t& last) {
  const std::uint32_t d = now >= last ? now - last : now;
  last = now;
  return static_cast<int>(d);
}

}  // namespace

RunResult run_scenario(const Scenario& sc, const RenderedPath& rp, const RunOptions& opt) {
  auto log = [&](const std::string& s) {
    if (opt.quiet) return;
    if (opt.log) opt.log(s);
    else std::cout << s << "\n";
  };
  std::unique_ptr<RobotModel> robot = make_robot(sc);
  RunResult res;
  RunSummary& S = res.summary;

  // Occlusion windows: the points of the named planes (all if none) are not seen.
  auto hidden_at = [&](int tick) {
    return [&sc, tick](PointId id) {
      for (const Occlusion& w : sc.sim.occlusions) {
        if (tick < w.from_tick || tick >= w.to_tick) continue;
        if (w.planes.empty()) return true;
        const int idx = sc.scene.find(id);
        if (idx < 0) continue;
        const int pl = sc.scene.points[static_cast<std::size_t>(idx)].plane;
        if (pl < 0) continue;
        for (const std::string& name : w.planes)
          if (sc.scene.planes[static_cast<std::size_t>(pl)].name == name) return true;
      }
      return false;
    };
  };

  // The image path: the rendered key-pose path, or planned from the memory like the robot.
  std::vector<std::unique_ptr<ImagePath>> planned;  // every plan outlives its navigator
  const ImagePath* path_ptr = rp.path.get();
  auto query_seed = [&](int tick) {
    return sc.memory.query.seed ^ (0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(tick + 1));
  };
  if (opt.memory != nullptr) {
    if (opt.controller != "qualitative")
      throw ScenarioError("a run from a memory needs the qualitative controller");
    MemoryPlan plan = plan_from_pose(sc, *opt.memory, opt.goal_node, robot->camera_pose(),
                                     query_seed(0), hidden_at(0));
    S.start = "memory";
    S.plan_status = memory::to_string(plan.status);
    S.localized_node = plan.result.localization.node;
    S.localization_score = plan.result.localization.score;
    for (Count k = 0; k < plan.result.nodes.count; ++k) S.plan_nodes.push_back(plan.result.nodes.nodes[k]);
    log("plan from the initial view: " + S.plan_status + ", localized at node " +
        std::to_string(S.localized_node) + ", " + std::to_string(plan.path->image_count) + " images");
    planned.push_back(std::move(plan.path));
    path_ptr = planned.back().get();
  }
  // The navigator called directly, or behind the whole hardware path (sim_hal.hpp).
  auto make_qualitative = [&](const ImagePath& p, bool must_load) -> std::unique_ptr<Controller> {
    // Injected hardware failures need the hardware path: a scenario with "faults" takes it.
    if (opt.through_hal || !sc.faults.empty())
      return std::make_unique<HalController>(p, sc.nav, sc.sim.dt, must_load, sc.faults);
    return std::make_unique<QualitativeController>(p, sc.nav, must_load);
  };
  // The baseline has no hardware path: faults (injected on it) and through_hal would be ignored.
  if (opt.controller == "baseline" && opt.through_hal)
    throw ScenarioError("the baseline controller has no hardware path (through_hal)");
  if (opt.controller == "baseline" && !sc.faults.empty())
    throw ScenarioError("scenario " + sc.name + " has \"faults\", injected on the qualitative "
                        "navigator's hardware path only: the baseline would run without them");
  std::unique_ptr<Controller> ctrl;
  if (opt.controller == "qualitative")
    ctrl = make_qualitative(*path_ptr, opt.memory == nullptr);
  else if (opt.controller == "baseline") ctrl = std::make_unique<BaselineController>(rp, sc.nav, sc.baseline);
  else throw ScenarioError("unknown controller '" + opt.controller + "' (qualitative | baseline)");
  Tracker tracker(sc.scene, sc.camera, sc.sim.noise_px, sc.sim.loss_rate, sc.sim.seed);
  tracker.set_outlier_rate(sc.sim.outlier_rate);
  if (sc.sim.handover_radius_px > 0 && opt.controller == "baseline")
    throw ScenarioError("simulation.handover_radius_px: the baseline controller transfers no points, so "
                        "its tracker could never start on a later image's points");
  tracker.set_handover(sc.sim.handover_radius_px);
  bool handover_counted = false;
  auto frame = std::make_unique<TrackedFrame>();

  S.scenario = sc.name;
  S.controller = ctrl->name();
  S.initial_m0_visible_fraction = path_ptr->set_count() > 0 ? visible_fraction(sc, *path_ptr, 0, robot->camera_pose()) : 0;
  const Pose& goal = sc.key_poses.back();
  const int max_it = opt.max_iterations >= 0 ? opt.max_iterations : sc.sim.max_iterations;
  const std::size_t n_inter = sc.key_poses.size() > 2 ? sc.key_poses.size() - 2 : 0;
  S.closest_approach_to_intermediate_m.assign(n_inter, std::numeric_limits<Real>::infinity());
  S.min_border_margin_px = std::numeric_limits<Real>::infinity();
  // A cap much longer than the run (up to INT_MAX) must not be allocated up front.
  res.ticks.reserve(static_cast<std::size_t>(std::min(max_it, 100000)));

  int fault_run = 0;
  int first_drop_tick = -1;
  std::uint32_t last_pose_restarts = 0;
  std::uint32_t last_pose_refits = 0;
  Count last_set = -1;
  Vec6 last_v = Vec6::Zero();
  std::size_t next_bump = 0;
  for (int tick = 0; tick < max_it; ++tick) {
    const Real t = static_cast<Real>(tick) * sc.sim.dt;
    // Robot bumps (fault_injection.hpp): the robot displaced before this tick's frame, by what
    // its model makes of the displacement applied over one dt.
    while (next_bump < sc.faults.robot_bumps.size() &&
           seconds_to_ns(sc.faults.robot_bumps[next_bump].at_s) <= seconds_to_ns(t)) {
      (void)robot->step(sc.faults.robot_bumps[next_bump].displacement / sc.sim.dt, sc.sim.dt);
      log("tick " + std::to_string(tick) + ": robot bumped");
      ++next_bump;
    }
    TickRecord rec;
    rec.tick = tick;
    rec.t = t;
    rec.pose = robot->camera_pose();
    // Points beyond the frame's capacity never reach the navigator: counted, not lost silently.
    const int dropped = tracker.track(rec.pose, *frame);
    if (dropped > 0) {
      if (S.ticks_with_dropped_points == 0) first_drop_tick = tick;
      S.points_dropped_frame_full += dropped;
      ++S.ticks_with_dropped_points;
    }
    if (!sc.sim.occlusions.empty()) {
      const auto hidden = hidden_at(tick);
      Count n = 0;
      for (Count k = 0; k < frame->count; ++k)
        if (!hidden(frame->points[k].id)) frame->points[n++] = frame->points[k];
      if (n != frame->count) ++S.occluded_ticks;
      frame->count = n;
    }
    rec.frame_points = frame->count;
    const ImagePath& path = *path_ptr;
    const NavOutput out = ctrl->step(*frame, t);
    if (opt.on_tick) opt.on_tick(*frame, t, out);
    // These counts restart at each load (a re-plan): summed over the loads.
    S.final_pose_restarts += count_since(out.status.final_pose_restarts, last_pose_restarts);
    S.final_pose_refits += count_since(out.status.final_pose_refits, last_pose_refits);
    S.deferred_set_changes += out.status.set_change_deferred ? 1 : 0;
    // Handover: the tracker starts on what the navigator predicts in this view (next frame on).
    if (sc.sim.handover_radius_px > 0) {
      if (tick > 0) {
        const int f = frame->count;
        S.handover_min_followed = handover_counted ? std::min(S.handover_min_followed, f) : f;
        handover_counted = true;
      }
      if (opt.handover_acquires) S.handover_acquired += tracker.acquire(rec.pose, ctrl->predictions());
    }
    rec.v = out.v;
    rec.status = out.status;
    const Pose rel = relative(goal, rec.pose);
    rec.err_t = rel.t;
    rec.err_tu = log_so3(rel.R);
    // True border margin of the interest set's points.
    rec.min_margin_px = std::numeric_limits<Real>::quiet_NaN();
    const Count is = out.status.interest_set;
    if (is >= 0 && is < path.set_count()) {
      Real m = std::numeric_limits<Real>::infinity();
      const PointSet& set = path.sets[is];
      for (Count k = 0; k < set.count; ++k) {
        const int idx = sc.scene.find(set.ids[k]);
        if (idx < 0) continue;
        const Projection pr = project_point(sc.scene, sc.camera, rec.pose, idx, sc.camera.max_incidence_deg);
        if (!pr.in_front) {
          ++rec.interest_behind;
          continue;
        }
        m = std::min(m, border_margin(sc.camera, pr.xp));
      }
      if (std::isfinite(m)) {
        rec.min_margin_px = m;
        S.min_border_margin_px = std::min(S.min_border_margin_px, m);
      }
      if (last_set >= 0 && is != last_set) ++S.interest_set_changes;
      last_set = is;
    }
    // Velocity statistics.
    if (tick > 0) S.max_velocity_jump = std::max(S.max_velocity_jump, (out.v - last_v).norm());
    if (tick > 0 && out.status.set_changed)
      S.max_velocity_jump_at_set_change = std::max(S.max_velocity_jump_at_set_change, (out.v - last_v).norm());
    last_v = out.v;
    S.max_speed = std::max(S.max_speed, out.v.head<3>().norm());
    S.max_rot_speed = std::max(S.max_rot_speed, out.v.tail<3>().norm());
    for (std::size_t k = 0; k < n_inter; ++k)
      S.closest_approach_to_intermediate_m[k] = std::min(
          S.closest_approach_to_intermediate_m[k], (rec.pose.t - sc.key_poses[k + 1].t).norm());

    const NavState state = out.status.state;
    if (!opt.quiet && (tick % 100 == 0 || out.status.set_changed)) {
      std::ostringstream l;
      l << "tick " << tick << " t=" << fmt("%.2f", t) << "s state=" << to_string(state)
        << " set=" << is << " visible=" << out.status.visible_count << " tracked=" << frame->count
        << " |v|=" << fmt("%.4f", out.v.head<3>().norm()) << " |w|=" << fmt("%.4f", out.v.tail<3>().norm())
        << " err=" << fmt("%.4f", rel.t.norm()) << "m/" << fmt("%.3f", rec.err_tu.norm() * kRad2Deg) << "deg"
        << (out.status.set_changed ? " [set changed]" : "");
      if (state == NavState::Fault) l << " fault=" << to_string(out.status.fault);
      log(l.str());
    }
    const bool stop_conv = state == NavState::Converged;
    // Re-planning (from a memory): the interest set is lost, or there was no plan. The robot
    // stands still (the fault's zero velocity) while the current view cannot be localized.
    const bool can_replan = opt.memory != nullptr && S.replans < sc.memory.max_replans &&
                            (out.status.fault == FaultReason::SetLost ||
                             out.status.fault == FaultReason::PathNotLoaded);
    if (can_replan) {
      MemoryPlan plan = plan_from_pose(sc, *opt.memory, opt.goal_node, rec.pose, query_seed(tick),
                                       hidden_at(tick));
      if (plan.status == memory::MemoryStatus::Ok) {
        planned.push_back(std::move(plan.path));
        path_ptr = planned.back().get();
        ctrl = make_qualitative(*path_ptr, true);
        tracker.set_handover(sc.sim.handover_radius_px);  // started anew on the view planned from
        ++S.replans;
        S.replan_ticks.push_back(tick);
        last_set = -1;
        log("tick " + std::to_string(tick) + ": re-planned from node " +
            std::to_string(plan.result.localization.node) + " (" +
            std::to_string(path_ptr->image_count) + " images)");
      }
    }
    // While a re-plan is still possible the fault streak does not stop the run.
    // (Not localized at the start: retried every tick, but the streak counts.)
    const bool waiting = can_replan && out.status.fault == FaultReason::SetLost;
    const bool faulted = state == NavState::Fault || state == NavState::Unloaded;
    fault_run = (faulted && !waiting) ? fault_run + 1 : 0;
    const bool stop_fault = fault_run >= sc.sim.fault_stop_ticks;
    if (!stop_conv && !stop_fault) rec.v_applied = robot->step(out.v, sc.sim.dt);
    res.ticks.push_back(rec);
    if (tick > 0) S.path_length_m += (rec.pose.t - res.ticks[res.ticks.size() - 2].pose.t).norm();
    S.final_state = state;
    S.final_fault = out.status.fault;
    if (stop_conv || stop_fault) break;
  }
  // Final pose = the pose after the last integration.
  const Pose& fin = robot->camera_pose();
  if (!res.ticks.empty()) S.path_length_m += (fin.t - res.ticks.back().pose.t).norm();
  S.iterations = static_cast<int>(res.ticks.size());
  S.converged = S.final_state == NavState::Converged;
  S.final_translation_error_m = (fin.t - goal.t).norm();
  S.final_rotation_error_deg = rotation_angle_between(goal, fin) * kRad2Deg;
  // The time of the last simulated tick (the last row of trajectory.csv): a converged or
  // faulted run stops on it without integrating another dt.
  S.sim_time_s = res.ticks.empty() ? Real(0) : res.ticks.back().t;
  // A warning, not progress: printed even with quiet.
  if (S.points_dropped_frame_full > 0)
    std::cerr << "warning: " << sc.name << ": " << S.points_dropped_frame_full
              << " visible points did not fit the tracked frame (" << kMaxTrackedPoints
              << " points) and were dropped, on " << S.ticks_with_dropped_points
              << " ticks from tick " << first_drop_tick
              << " (summary.json points_dropped_frame_full)\n";
  if (!std::isfinite(S.min_border_margin_px)) S.min_border_margin_px = 0;
  if (!opt.quiet) {
    std::ostringstream l;
    l << "== " << sc.name << " [" << S.controller << "]: " << (S.converged ? "CONVERGED" : "NOT converged")
      << " after " << S.iterations << " iterations (" << fmt("%.2f", S.sim_time_s) << " s), final state "
      << to_string(S.final_state);
    if (S.final_state == NavState::Fault) l << " (" << to_string(S.final_fault) << ")";
    l << "\n   final error " << fmt("%.6f", S.final_translation_error_m) << " m, "
      << fmt("%.5f", S.final_rotation_error_deg) << " deg; path length " << fmt("%.3f", S.path_length_m)
      << " m; interest-set changes " << S.interest_set_changes << "; min border margin "
      << fmt("%.1f", S.min_border_margin_px) << " px; max velocity jump " << fmt("%.4f", S.max_velocity_jump);
    if (sc.nav.final_servo == FinalServoKind::GroundRobot)
      l << "; ground pose restarts " << S.final_pose_restarts << ", refits from the last pose " << S.final_pose_refits;
    if (S.deferred_set_changes > 0) l << "; deferred set changes " << S.deferred_set_changes;
    log(l.str());
  }
  return res;
}

void write_file_checked(const std::string& file, const std::function<void(std::ostream&)>& body) {
  std::ofstream f(file);
  auto why = [](int e) { return std::string(e != 0 ? std::strerror(e) : "write error"); };
  if (!f) throw ScenarioError("cannot write " + file + ": " + why(errno));
  errno = 0;
  body(f);
  f.flush();
  const int write_errno = errno;  // close() may overwrite it
  f.close();
  if (f.fail()) throw ScenarioError("writing " + file + " failed: " + why(write_errno));
}

void write_trajectory_csv(const RunResult& r, const std::string& file) {
  write_file_checked(file, [&r](std::ostream& f) {
    f << "tick,time_s,x,y,z,tu_x,tu_y,tu_z,qw,qx,qy,qz,err_x,err_y,err_z,err_tu_x,err_tu_y,err_tu_z,"
         "vx,vy,vz,wx,wy,wz,interest_set,state,fault,visible,tracked,transferred,frame_points,"
         "V_an,V_s,V_theta,final_error,min_margin_px,interest_behind,set_changed,"
         "applied_vx,applied_vy,applied_vz,applied_wx,applied_wy,applied_wz\n";
    char b[96];
    auto num = [&](double v) {
      std::snprintf(b, sizeof b, "%.10g", v);
      f << b;
    };
    for (const TickRecord& k : r.ticks) {
      f << k.tick << ',';
      num(k.t);
      const Vec3 tu = log_so3(k.pose.R);
      const Eigen::Quaternion<Real> q(k.pose.R);
      const Real vals[] = {k.pose.t.x(), k.pose.t.y(), k.pose.t.z(), tu.x(), tu.y(), tu.z(),
                           q.w(), q.x(), q.y(), q.z(), k.err_t.x(), k.err_t.y(), k.err_t.z(),
                           k.err_tu.x(), k.err_tu.y(), k.err_tu.z(), k.v(0), k.v(1), k.v(2),
                           k.v(3), k.v(4), k.v(5)};
      for (Real v : vals) {
        f << ',';
        num(v);
      }
      f << ',' << k.status.interest_set << ',' << to_string(k.status.state) << ','
        << (k.status.state == NavState::Fault || k.status.fault != FaultReason::None ? to_string(k.status.fault) : "none")
        << ',' << k.status.visible_count << ',' << k.status.tracked_count << ','
        << k.status.transferred_count << ',' << k.frame_points;
      for (Real v : {k.status.V_an, k.status.V_s, k.status.V_theta, k.status.final_error, k.min_margin_px}) {
        f << ',';
        num(v);
      }
      f << ',' << k.interest_behind << ',' << (k.status.set_changed ? 1 : 0);
      for (int c = 0; c < 6; ++c) {
        f << ',';
        num(k.v_applied(c));
      }
      f << '\n';
    }
  });
}

std::string summary_json(const RunResult& r) {
  const RunSummary& S = r.summary;
  nlohmann::ordered_json j;
  j["scenario"] = S.scenario;
  j["controller"] = S.controller;
  j["converged"] = S.converged;
  j["iterations"] = S.iterations;
  j["sim_time_s"] = S.sim_time_s;
  j["final_state"] = to_string(S.final_state);
  j["final_fault"] = to_string(S.final_fault);
  j["final_translation_error_m"] = S.final_translation_error_m;
  j["final_rotation_error_deg"] = S.final_rotation_error_deg;
  j["min_border_margin_px"] = S.min_border_margin_px;
  j["start"] = S.start;
  if (S.start == "memory") {
    j["plan_status"] = S.plan_status;
    j["localized_node"] = S.localized_node;
    j["localization_score"] = S.localization_score;
    j["plan_nodes"] = S.plan_nodes;
    j["replans"] = S.replans;
    j["replan_ticks"] = S.replan_ticks;
  }
  j["occluded_ticks"] = S.occluded_ticks;
  j["handover_acquired"] = S.handover_acquired;
  j["handover_min_followed"] = S.handover_min_followed;
  j["interest_set_changes"] = S.interest_set_changes;
  j["path_length_m"] = S.path_length_m;
  j["max_velocity_jump"] = S.max_velocity_jump;
  j["max_velocity_jump_at_set_change"] = S.max_velocity_jump_at_set_change;
  j["max_speed_m_s"] = S.max_speed;
  j["max_rot_speed_rad_s"] = S.max_rot_speed;
  j["closest_approach_to_intermediate_m"] = S.closest_approach_to_intermediate_m;
  j["initial_m0_visible_fraction"] = S.initial_m0_visible_fraction;
  j["points_dropped_frame_full"] = S.points_dropped_frame_full;
  j["ticks_with_dropped_points"] = S.ticks_with_dropped_points;
  j["final_pose_restarts"] = S.final_pose_restarts;
  j["deferred_set_changes"] = S.deferred_set_changes;
  j["final_pose_refits"] = S.final_pose_refits;
  return j.dump(2) + "\n";
}

int run_program(const std::vector<std::string>& argv, const std::string& cwd,
                const std::string& log_file) {
  if (argv.empty()) throw ScenarioError("run_program: no program");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const char* log_path = log_file.empty() ? "/dev/null" : log_file.c_str();
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = fork();
  if (pid < 0) throw ScenarioError(std::string("cannot start ") + argv[0] + ": fork: " + std::strerror(errno));
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec.
    // The log first: its path may be relative to our working directory, not to cwd.
    const int fd = open(log_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) _exit(127);
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(127);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    close(fd);
    execvp(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw ScenarioError(std::string("waiting for ") + argv[0] + ": " + std::strerror(errno));
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 127;
}

std::string gnuplot_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) {
    if (c == '\n' || c == '\r')
      throw ScenarioError("a line break cannot be passed to gnuplot: '" + s + "'");
    q += c;
    if (c == '\'') q += '\'';
  }
  return q + "'";
}

namespace {

// The PNGs write_plots makes, in the output directory.
const char* const kPlotFiles[] = {"trajectory.png", "translation.png", "thetau.png", "velocity.png"};

void write_plots(const Scenario& sc, const RunResult& r, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  const fs::path data = dir / "plot_data";
  fs::create_directories(data);
  write_file_checked((data / "traj.dat").string(), [&r](std::ostream& f) {
    for (const auto& k : r.ticks)
      f << k.tick << ' ' << k.pose.t.x() << ' ' << k.pose.t.y() << ' ' << k.pose.t.z() << ' '
        << k.err_t.x() << ' ' << k.err_t.y() << ' ' << k.err_t.z() << ' ' << k.err_tu.x() * kRad2Deg
        << ' ' << k.err_tu.y() * kRad2Deg << ' ' << k.err_tu.z() * kRad2Deg << ' ' << k.v(0) << ' '
        << k.v(1) << ' ' << k.v(2) << ' ' << k.v(3) << ' ' << k.v(4) << ' ' << k.v(5) << '\n';
  });
  write_file_checked((data / "keys.dat").string(), [&sc](std::ostream& f) {
    for (std::size_t i = 0; i < sc.key_poses.size(); ++i) {
      const Pose& p = sc.key_poses[i];
      const Vec3 a = p.t + 0.15 * p.R.col(2);  // a short optical-axis tick
      f << p.t.x() << ' ' << p.t.y() << ' ' << p.t.z() << ' ' << i << ' ' << (a - p.t).x() << ' '
        << (a - p.t).y() << ' ' << (a - p.t).z() << '\n';
    }
  });
  write_file_checked((data / "planes.dat").string(), [&sc](std::ostream& f) {
    for (const Plane& pl : sc.scene.planes) {
      const Real su[] = {-1, 1, 1, -1, -1}, sv[] = {-1, -1, 1, 1, -1};
      for (int c = 0; c < 5; ++c) {
        const Vec3 q = pl.centre + su[c] * pl.half_u * pl.axis_u + sv[c] * pl.half_v * pl.axis_v;
        f << q.x() << ' ' << q.y() << ' ' << q.z() << '\n';
      }
      f << "\n\n";
    }
  });
  write_file_checked((data / "points.dat").string(), [&sc](std::ostream& g) {
    for (const ScenePoint& p : sc.scene.points) g << p.X.x() << ' ' << p.X.y() << ' ' << p.X.z() << '\n';
  });
  std::string arrows;
  for (const auto& k : r.ticks)
    if (k.status.set_changed)
      arrows += "set arrow from " + std::to_string(k.tick) + ", graph 0 to " + std::to_string(k.tick) +
                ", graph 1 nohead lc rgb '#aaaaaa' dt 2\n";
  // gnuplot runs in plot_data/: the script names its files relative to it, so the output
  // path never enters the script. Every string in it is quoted (gnuplot_quote).
  auto q = gnuplot_quote;
  auto png = [](const char* name) { return gnuplot_quote(std::string("../") + name); };
  // A title is cosmetic: its line breaks become spaces rather than refusing the run.
  std::string name = sc.name + " (" + r.summary.controller + ")";
  for (char& c : name)
    if (c == '\n' || c == '\r') c = ' ';
  auto title = [&](const std::string& what) { return q(name + ": " + what); };
  const std::string planes = q("planes.dat"), points = q("points.dat"), traj = q("traj.dat"),
                    keys = q("keys.dat");
  write_file_checked((data / "plots.gp").string(), [&](std::ostream& s) {
    s << "set terminal pngcairo size 1000,750 noenhanced\n"
      << "set datafile separator whitespace\n"
      << "set output " << png("trajectory.png") << "\n"
      << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset key outside right top\n";
    if (sc.robot.kind == RobotKind::FreeFlying) {
      // 3D view with the scene's planes and the key poses (optical axes as short ticks).
      s << "set title " << title("camera trajectory, key poses psi_i (red)") << "\n"
        << "set zlabel 'z [m]'\nset view equal xyz\nset view 62,35\n"
        << "splot " << planes << " with lines lc rgb '#999999' title 'scene planes', \\\n"
        << "  " << points << " with points pt 7 ps 0.3 lc rgb '#666666' title 'interest points', \\\n"
        << "  " << traj << " using 2:3:4 with lines lw 2 lc rgb '#0060c0' title 'camera', \\\n"
        << "  " << keys << " using 1:2:3 with points pt 7 ps 1 lc rgb '#d00000' title 'key poses', \\\n"
        << "  " << keys << " using 1:2:3:5:6:7 with vectors nohead lc rgb '#d00000' notitle, \\\n"
        << "  " << keys << " using 1:2:3:(sprintf('%d',$4)) with labels offset 1,1 font ',8' notitle\n";
    } else {
      // Top view for the planar robots, key poses with their optical axis.
      s << "set title " << title("top view, key poses psi_i (red, with optical axis)") << "\n"
        << "set size ratio -1\nset grid\n"
        << "plot " << planes << " using 1:2 with lines lc rgb '#999999' title 'scene planes', \\\n"
        << "  " << points << " using 1:2 with points pt 7 ps 0.3 lc rgb '#666666' title 'interest points', \\\n"
        << "  " << traj << " using 2:3 with lines lw 2 lc rgb '#0060c0' title 'camera', \\\n"
        << "  " << keys << " using 1:2 with points pt 7 ps 1 lc rgb '#d00000' title 'key poses', \\\n"
        << "  " << keys << " using 1:2:($5*4):($6*4) with vectors lc rgb '#d00000' notitle, \\\n"
        << "  " << keys << " using 1:2:(sprintf('%d',$4)) with labels offset 0,-1 font ',8' notitle\n";
    }
    s
      // time series
      << "reset\nset terminal pngcairo size 1000,600 noenhanced\nset grid\nset xlabel 'iteration'\n" << arrows
      << "set output " << png("translation.png") << "\n"
      << "set title " << title("camera translation w.r.t. the last key view psi_N") << "\nset ylabel '[m]'\n"
      << "plot " << traj << " u 1:5 w l lw 2 t 't_x', '' u 1:6 w l lw 2 t 't_y', '' u 1:7 w l lw 2 t 't_z'\n"
      << "set output " << png("thetau.png") << "\n"
      << "set title " << title("theta-u of R_N^T R_c") << "\nset ylabel '[deg]'\n"
      << "plot " << traj << " u 1:8 w l lw 2 t 'thetau_x', '' u 1:9 w l lw 2 t 'thetau_y', '' u 1:10 w l lw 2 t 'thetau_z'\n"
      << "set output " << png("velocity.png") << "\n"
      << "set title " << title("camera velocity (dashed: interest-set changes)") << "\nset ylabel '[m/s], [rad/s]'\n"
      << "plot " << traj << " u 1:11 w l t 'v_x', '' u 1:12 w l t 'v_y', '' u 1:13 w l t 'v_z', "
      << "'' u 1:14 w l t 'w_x', '' u 1:15 w l t 'w_y', '' u 1:16 w l t 'w_z'\n"
      << "unset output\n";  // closes the last PNG before gnuplot exits
  });
  const std::string log = (data / "gnuplot.log").string();
  const int rc = run_program({"gnuplot", "plots.gp"}, data.string(), log);
  if (rc == 127)
    throw ScenarioError("plots: gnuplot could not be run (not installed?), see " + log +
                        " (--no-plots to skip the plots)");
  if (rc != 0)
    throw ScenarioError("plots: gnuplot failed (exit " + std::to_string(rc) + "), see " + log);
  for (const char* f : kPlotFiles) {
    std::error_code ec;
    const auto size = fs::file_size(dir / f, ec);
    if (ec || size == 0)
      throw ScenarioError("plots: gnuplot did not write " + (dir / f).string() + ", see " + log);
  }
}

}  // namespace

void write_outputs(const Scenario& sc, const RunResult& r, const std::string& dir_s, bool plots) {
  namespace fs = std::filesystem;
  const fs::path dir(dir_s);
  fs::create_directories(dir);
  // The PNGs of an earlier run in this directory would pass for this run's if the plot fails.
  for (const char* f : kPlotFiles) {
    std::error_code ec;
    fs::remove(dir / f, ec);
    if (ec) throw ScenarioError("cannot remove the old " + (dir / f).string() + ": " + ec.message());
  }
  write_trajectory_csv(r, (dir / "trajectory.csv").string());
  write_file_checked((dir / "summary.json").string(), [&r](std::ostream& f) { f << summary_json(r); });
  if (plots) write_plots(sc, r, dir);
}

}  // namespace vmnav::sim
