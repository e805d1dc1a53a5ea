// vmnav-sim: runs a scenario in lockstep and writes trajectory.csv, summary.json and plots.
//   vmnav-sim --scenario FILE --out DIR [--controller qualitative|baseline] [--quiet]
//             [--max-iterations N] [--no-plots]
#include <cstdlib>
#include <iostream>
#include <string>

#include "vmnav/sim/runner.hpp"

namespace {
void usage(std::ostream& o) {
  o << "usage: vmnav-sim --scenario FILE --out DIR [--controller qualitative|baseline]\n"
       "                 [--quiet] [--max-iterations N] [--no-plots]\n";
}
}  // namespace

int main(int argc, char** argv) {
  std::string scenario_file, out_dir;
  vmnav::sim::RunOptions opt;
  bool plots = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "vmnav-sim: " << a << " needs a value\n";
        usage(std::cerr);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scenario") scenario_file = value();
    else if (a == "--out") out_dir = value();
    else if (a == "--controller") opt.controller = value();
    else if (a == "--quiet") opt.quiet = true;
    else if (a == "--no-plots") plots = false;
    else if (a == "--max-iterations") {
      const std::string v = value();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (!end || *end || n < 1) {
        std::cerr << "vmnav-sim: --max-iterations needs a positive integer\n";
        return 2;
      }
      opt.max_iterations = static_cast<int>(n);
    } else if (a == "-h" || a == "--help") {
      usage(std::cout);
      return 0;
    } else {
      std::cerr << "vmnav-sim: unknown argument '" << a << "'\n";
      usage(std::cerr);
      return 2;
    }
  }
  if (scenario_file.empty() || out_dir.empty()) {
    usage(std::cerr);
    return 2;
  }
  if (opt.controller != "qualitative" && opt.controller != "baseline") {
    std::cerr << "vmnav-sim: --controller must be qualitative or baseline\n";
    return 2;
  }
  try {
    const vmnav::sim::Scenario sc = vmnav::sim::load_scenario(scenario_file);
    const vmnav::sim::RenderedPath rp = vmnav::sim::render_path(sc);
    if (!opt.quiet) {
      std::cout << "scenario " << sc.name << ": " << sc.scene.planes.size() << " planes, "
                << sc.scene.points.size() << " points, " << rp.path->image_count
                << " key views, robot " << vmnav::sim::to_string(sc.robot.kind) << ", dof "
                << vmnav::sim::dof_to_string(sc.nav.dof) << ", controller " << opt.controller << "\n  sets:";
      for (vmnav::Count i = 0; i < rp.path->set_count(); ++i) std::cout << " " << rp.path->sets[i].count;
      std::cout << "\n  share of M_i visible from the initial pose:";
      for (vmnav::Count i = 0; i < rp.path->set_count(); ++i)
        std::cout << " " << static_cast<int>(100 * vmnav::sim::visible_fraction(sc, *rp.path, i, sc.initial_pose) + 0.5) << "%";
      std::cout << "\n";
    }
    const vmnav::Real f0 = vmnav::sim::visible_fraction(sc, *rp.path, 0, sc.initial_pose);
    if (f0 < sc.nav.select_fraction)
      std::cerr << "warning: only " << f0 * 100 << "% of M_0 is visible from the initial pose\n";
    const vmnav::sim::RunResult r = vmnav::sim::run_scenario(sc, rp, opt);
    vmnav::sim::write_outputs(sc, r, out_dir, plots, opt.quiet);
    if (!opt.quiet) std::cout << "outputs written to " << out_dir << "\n";
    return r.summary.converged ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "vmnav-sim: error: " << e.what() << "\n";
    return 3;
  }
}
