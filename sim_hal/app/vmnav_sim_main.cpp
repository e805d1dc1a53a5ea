// vmnav-sim: the host simulation's command line (usage() below is the manual).
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "vmnav/sim/memory_run.hpp"
#include "vmnav/sim/replay_writer.hpp"
#include "vmnav/sim/runner.hpp"

namespace {

using vmnav::sim::Scenario;

void usage(std::ostream& o) {
  o << "usage:\n"
       "  vmnav-sim --scenario FILE --out DIR [--controller qualitative|baseline]\n"
       "            [--quiet] [--max-iterations N (1..2147483647)] [--no-plots] [--memory FILE.vmm]\n"
       "            [--from-path] [--hal] [--record FILE.vmrp]\n"
       "      Runs a scenario in lockstep; writes DIR/trajectory.csv, summary.json and PNG plots.\n"
       "      A scenario with a \"memory\" section (start_from_memory true) starts from its visual\n"
       "      memory: learnt from the scenario's views (or loaded with --memory), the initial\n"
       "      view localized, the image path planned, re-planned when the interest set is lost;\n"
       "      DIR/memory.png shows the graph with the first plan. --from-path: the key poses'\n"
       "      path instead (the baseline always uses it). --hal: the navigator runs behind the\n"
       "      hardware path (hal::NavigationTask, CAN wire format on a simulated bus, the\n"
       "      reference receiver feeding the robot), as vmnav-fw runs it on the robot.\n"
       "      --record: also write the navigator's inputs and output hashes of the run (a golden\n"
       "      replay for vmnav-replay on other targets; needs --from-path, not with --hal or a\n"
       "      scenario with \"faults\").\n"
       "  vmnav-sim memory build --scenario FILE --out FILE.vmm [--png FILE.png]\n"
       "      Learns the scenario's memory and writes the memory file (docs/memory-format.md).\n"
       "  vmnav-sim memory inspect FILE.vmm [--png FILE.png]\n"
       "      Loads a memory file (every check of the robot's loader) and prints the graph.\n"
       "  vmnav-sim memory plan --memory FILE.vmm --scenario FILE [--pose x,y,z,r,p,y]\n"
       "                        [--png FILE.png]\n"
       "      Localizes the view from the scenario's initial pose (or --pose: metres and\n"
       "      roll, pitch, yaw in degrees) and plans to the goal; prints the path.\n"
       "      Each option is refused where it would be ignored (--hal, --memory with the\n"
       "      baseline; --memory with --from-path; the baseline with a scenario's \"faults\"; a\n"
       "      memory command's option it does not read).\n"
       "exit status: 0 converged / done, 1 not converged / not localized / bad memory,\n"
       "             2 command line, 3 scenario or I/O error (an output not written, a plot\n"
       "             not made: gnuplot or neato missing or failing; --no-plots skips them)\n";
}

[[noreturn]] void bad_usage(const std::string& what) {
  std::cerr << "vmnav-sim: " << what << "\n";
  usage(std::cerr);
  std::exit(2);
}

struct Args {
  std::vector<std::string> v;
  std::size_t i{0};
  bool done() const { return i >= v.size(); }
  std::string next() { return v[i++]; }
  std::string value(const std::string& flag) {
    if (done()) bad_usage(flag + " needs a value");
    return next();
  }
};

// Writes the graph as DOT and PNG (graphviz neato, run without a shell). Throws when either
// is not written; an old PNG is deleted first so a failure never leaves a stale one.
void write_graph_png(const std::string& dot_text, const std::string& png_file) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::remove(png_file, ec);
  if (ec) throw vmnav::sim::ScenarioError("cannot remove the old " + png_file + ": " + ec.message());
  const std::string dot_file = png_file + ".dot";
  vmnav::sim::write_file_checked(dot_file, [&](std::ostream& f) { f << dot_text; });
  const std::string log = png_file + ".log";
  const int rc = vmnav::sim::run_program({"neato", "-Tpng", dot_file, "-o", png_file}, "", log);
  if (rc == 127)
    throw vmnav::sim::ScenarioError("graphviz (neato) could not be run (not installed?): only " +
                                    dot_file + " written, see " + log);
  if (rc != 0 || fs::file_size(png_file, ec) == 0 || ec)
    throw vmnav::sim::ScenarioError("neato failed (exit " + std::to_string(rc) + "): " + png_file +
                                    " not written, see " + log);
  fs::remove(log, ec);  // nothing to see on success
}

// A strict decimal in [1, INT_MAX] (the scenario's simulation.max_iterations range): no sign,
// no spaces, no wrap-around (4294967297 is refused, not read as 1).
bool parse_positive_int(const std::string& s, int& out) {
  if (s.empty() || s.size() > 10) return false;
  long long v = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  if (v < 1 || v > INT_MAX) return false;
  out = static_cast<int>(v);
  return true;
}

vmnav::sim::Pose parse_pose_arg(const std::string& s) {
  std::vector<double> x;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    x.push_back(std::strtod(item.c_str(), &end));
    if (end == item.c_str() || *end) bad_usage("--pose needs x,y,z,roll,pitch,yaw");
  }
  if (x.size() != 6) bad_usage("--pose needs x,y,z,roll,pitch,yaw");
  const double d = M_PI / 180;
  return vmnav::sim::from_rpy(vmnav::Vec3(x[0], x[1], x[2]), x[3] * d, x[4] * d, x[5] * d);
}

void print_plan(const vmnav::memory::PlanResult& r, vmnav::memory::MemoryStatus st,
                const vmnav::ImagePath& path) {
  std::cout << "localization: " << (r.localization.node >= 0 ? "node " + std::to_string(r.localization.node)
                                                             : std::string("not localized"))
            << ", score " << r.localization.score << ", " << r.localization.verified_matches
            << " verified matches (best candidate " << r.localization.best_candidate << ", runner-up "
            << r.localization.runner_up << ")\n";
  std::cout << "plan: " << vmnav::memory::to_string(st);
  if (r.nodes.count > 0) {
    std::cout << ", nodes";
    for (vmnav::Count k = 0; k < r.nodes.count; ++k) std::cout << " " << r.nodes.nodes[k];
    std::cout << " (cost " << r.nodes.cost << ")";
  }
  std::cout << "\n";
  if (st == vmnav::memory::MemoryStatus::Ok) {
    std::cout << "image path: " << path.image_count << " images, |M_i|:";
    for (vmnav::Count i = 0; i < path.set_count(); ++i) std::cout << " " << path.sets[i].count;
    std::cout << "\n";
  }
}

int cmd_memory(Args& a) {
  if (a.done()) bad_usage("memory needs build, inspect or plan");
  const std::string sub = a.next();
  std::string scenario_file, out_file, png_file, memory_file, pose_arg;
  // The options each command reads: any other is refused, not silently ignored.
  const std::string used = sub == "build"     ? " --scenario --out --png "
                           : sub == "inspect" ? " --memory --png "
                           : sub == "plan"    ? " --memory --scenario --pose --png "
                                              : "";
  while (!a.done()) {
    const std::string f = a.next();
    const bool known = f == "--scenario" || f == "--out" || f == "--png" || f == "--memory" || f == "--pose";
    if (known && !used.empty() && used.find(" " + f + " ") == std::string::npos)
      bad_usage("memory " + sub + " does not use " + f + " (it reads" + used.substr(0, used.size() - 1) + ")");
    if (f == "--scenario") scenario_file = a.value(f);
    else if (f == "--out") out_file = a.value(f);
    else if (f == "--png") png_file = a.value(f);
    else if (f == "--memory") memory_file = a.value(f);
    else if (f == "--pose") pose_arg = a.value(f);
    else if (sub == "inspect" && memory_file.empty() && f.rfind("--", 0) != 0) memory_file = f;
    else bad_usage("unknown argument '" + f + "'");
  }
  using namespace vmnav;
  if (sub == "build") {
    if (scenario_file.empty() || out_file.empty()) bad_usage("memory build needs --scenario and --out");
    const Scenario sc = sim::load_scenario(scenario_file);
    const sim::BuiltMemory bm = sim::build_memory(sc);
    sim::save_memory_file(*bm.memory, out_file);
    std::cout << "memory of " << sc.name << ": " << bm.memory->image_count << " images, "
              << bm.memory->edge_count << " edges (" << bm.report.edges << " learnt, "
              << bm.report.dropped_edges << " dropped), goal node " << bm.goal_node << "\n"
              << "matches: " << bm.report.raw << " raw (" << bm.report.wrong_raw << " wrong), "
              << bm.report.verified << " verified (" << bm.report.wrong_verified << " wrong)\n"
              << "written to " << out_file << "\n";
    if (!png_file.empty()) write_graph_png(sim::memory_to_dot(*bm.memory, nullptr, -1, bm.goal_node), png_file);
    return 0;
  }
  if (sub == "inspect") {
    if (memory_file.empty()) bad_usage("memory inspect needs a memory file");
    auto m = sim::make_memory();
    std::size_t bytes = 0;
    const memory::MemoryStatus st = sim::load_memory_from_disk(memory_file, *m, &bytes);
    if (st != memory::MemoryStatus::Ok) {
      std::cout << memory_file << ": refused: " << memory::to_string(st) << "\n";
      return 1;
    }
    std::cout << memory_file << ": " << bytes << " bytes\n" << sim::describe_memory(*m);
    if (!png_file.empty()) write_graph_png(sim::memory_to_dot(*m, nullptr), png_file);
    return 0;
  }
  if (sub == "plan") {
    if (scenario_file.empty() || memory_file.empty()) bad_usage("memory plan needs --memory and --scenario");
    const Scenario sc = sim::load_scenario(scenario_file);
    auto m = sim::make_memory();
    const memory::MemoryStatus ls = sim::load_memory_from_disk(memory_file, *m);
    if (ls != memory::MemoryStatus::Ok) {
      std::cout << memory_file << ": refused: " << memory::to_string(ls) << "\n";
      return 1;
    }
    int goal = -1;
    sim::memory_view_poses(sc, &goal);
    if (goal >= m->image_count) {
      std::cout << "the memory has no node " << goal << " (the scenario's goal view)\n";
      return 1;
    }
    const sim::Pose from = pose_arg.empty() ? sc.initial_pose : parse_pose_arg(pose_arg);
    const sim::MemoryPlan plan = sim::plan_from_pose(sc, *m, goal, from, sc.memory.query.seed);
    print_plan(plan.result, plan.status, *plan.path);
    if (!png_file.empty())
      write_graph_png(sim::memory_to_dot(*m, plan.status == memory::MemoryStatus::Ok ? &plan.result.nodes : nullptr,
                                         plan.result.localization.node, goal),
                      png_file);
    return plan.status == memory::MemoryStatus::Ok ? 0 : 1;
  }
  bad_usage("unknown memory command '" + sub + "' (build | inspect | plan)");
}

int cmd_run(Args& a) {
  std::string scenario_file, out_dir, memory_file, record_file;
  vmnav::sim::RunOptions opt;
  bool plots = true;
  bool from_path = false;
  while (!a.done()) {
    const std::string f = a.next();
    if (f == "--scenario") scenario_file = a.value(f);
    else if (f == "--out") out_dir = a.value(f);
    else if (f == "--controller") opt.controller = a.value(f);
    else if (f == "--quiet") opt.quiet = true;
    else if (f == "--no-plots") plots = false;
    else if (f == "--memory") memory_file = a.value(f);
    else if (f == "--from-path") from_path = true;
    else if (f == "--hal") opt.through_hal = true;
    else if (f == "--record") record_file = a.value(f);
    else if (f == "--max-iterations") {
      if (!parse_positive_int(a.value(f), opt.max_iterations))
        bad_usage("--max-iterations needs a decimal integer from 1 to " + std::to_string(INT_MAX));
    } else if (f == "-h" || f == "--help") {
      usage(std::cout);
      return 0;
    } else {
      bad_usage("unknown argument '" + f + "'");
    }
  }
  if (scenario_file.empty() || out_dir.empty()) bad_usage("--scenario and --out are required");
  if (opt.controller != "qualitative" && opt.controller != "baseline")
    bad_usage("--controller must be qualitative or baseline");
  if (!record_file.empty() && (opt.controller != "qualitative" || opt.through_hal || !from_path))
    bad_usage("--record needs the qualitative navigator called directly on the key poses' path "
              "(--from-path, no --hal)");
  // The baseline is called directly on the key poses' path: options it would ignore are refused.
  if (opt.controller == "baseline" && opt.through_hal)
    bad_usage("--hal runs the qualitative navigator behind the hardware path; the baseline "
              "controller has no hardware path (drop --hal or --controller baseline)");
  if (!memory_file.empty() && opt.controller == "baseline")
    bad_usage("--memory: the baseline controller always runs on the key poses' path, never from a memory");
  if (!memory_file.empty() && from_path)
    bad_usage("--memory and --from-path contradict each other: a run starts from a memory or "
              "from the key poses' path");
  using namespace vmnav;
  const Scenario sc = sim::load_scenario(scenario_file);
  // A scenario with faults runs through the HAL path (runner.cpp): a recording of it would
  // hold the receiver's side, not the navigator's own inputs and outputs, and never replay.
  if (!record_file.empty() && !sc.faults.empty())
    bad_usage("--record: the scenario has \"faults\", which run through the HAL path; a recording "
              "holds the navigator's own inputs and outputs only (remove the faults to record)");
  // Faults are injected on the hardware path, which only the qualitative navigator has.
  if (opt.controller == "baseline" && !sc.faults.empty())
    bad_usage("--controller baseline: the scenario has \"faults\", which are injected on the "
              "qualitative navigator's hardware path only; the baseline would run without them");
  const sim::RenderedPath rp = sim::render_path(sc);
  if (!opt.quiet) {
    std::cout << "scenario " << sc.name << ": " << sc.scene.planes.size() << " planes, "
              << sc.scene.points.size() << " points, " << rp.path->image_count << " key views, robot "
              << sim::to_string(sc.robot.kind) << ", dof " << sim::dof_to_string(sc.nav.dof)
              << ", controller " << opt.controller << "\n  sets:";
    for (Count i = 0; i < rp.path->set_count(); ++i) std::cout << " " << rp.path->sets[i].count;
    std::cout << "\n";
  }
  const bool use_memory = opt.controller == "qualitative" && !from_path &&
                          (!memory_file.empty() || (sc.memory.present && sc.memory.start_from_memory));
  std::unique_ptr<memory::VisualMemory> mem;
  if (use_memory) {
    int goal = -1;
    sim::memory_view_poses(sc, &goal);
    if (!memory_file.empty()) {
      mem = sim::make_memory();
      const memory::MemoryStatus ls = sim::load_memory_from_disk(memory_file, *mem);
      if (ls != memory::MemoryStatus::Ok) {
        // The robot refuses to move: no run at all.
        std::cerr << "vmnav-sim: " << memory_file << " refused: " << memory::to_string(ls) << "\n";
        return 1;
      }
    } else {
      sim::BuiltMemory bm = sim::build_memory(sc);
      mem = std::move(bm.memory);
      if (!opt.quiet)
        std::cout << "memory: " << mem->image_count << " images, " << mem->edge_count << " edges\n";
    }
    opt.memory = mem.get();
    opt.goal_node = goal;
  }
  std::unique_ptr<sim::ReplayWriter> recorder;
  if (!record_file.empty()) {
    recorder = std::make_unique<sim::ReplayWriter>(sc.nav, *rp.path);
    opt.on_tick = [&](const TrackedFrame& f, Real t, const NavOutput& out) { recorder->add_tick(f, t, out); };
  }
  if (use_memory && plots) {
    // A stale memory.png of an earlier run must not survive a run that stops before its plot.
    std::error_code ec;
    std::filesystem::remove(out_dir + "/memory.png", ec);
  }
  const sim::RunResult r = sim::run_scenario(sc, rp, opt);
  sim::write_outputs(sc, r, out_dir, plots);
  if (recorder) {
    recorder->save(record_file);
    std::printf("golden replay: %u ticks, run hash %016llx, written to %s\n", recorder->ticks(),
                static_cast<unsigned long long>(recorder->run_hash()), record_file.c_str());
  }
  if (use_memory && plots) {
    memory::NodePath first;
    first.count = static_cast<Count>(r.summary.plan_nodes.size());
    for (std::size_t k = 0; k < r.summary.plan_nodes.size(); ++k) first.nodes[k] = r.summary.plan_nodes[k];
    write_graph_png(sim::memory_to_dot(*mem, first.count > 0 ? &first : nullptr, r.summary.localized_node,
                                       opt.goal_node),
                    out_dir + "/memory.png");
  }
  if (!opt.quiet) std::cout << "outputs written to " << out_dir << "\n";
  return r.summary.converged ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) a.v.emplace_back(argv[i]);
  try {
    if (!a.done() && a.v[0] == "memory") {
      a.next();
      return cmd_memory(a);
    }
    if (!a.done() && a.v[0] == "run") a.next();
    return cmd_run(a);
  } catch (const std::exception& e) {
    std::cerr << "vmnav-sim: error: " << e.what() << "\n";
    return 3;
  }
}
