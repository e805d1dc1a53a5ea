// Shared by the hal tests that need a real navigation problem: experiment 1 of the host
// simulation (scene, image path, initial pose), loaded once per process.
#pragma once

#include <memory>
#include <string>

#include "vmnav/sim/scenario.hpp"

namespace vmnav::test {

struct Exp1 {
  sim::Scenario scenario;
  sim::RenderedPath path;
};

inline const Exp1& exp1() {
  static const std::unique_ptr<Exp1> e = [] {
    auto p = std::make_unique<Exp1>();
    p->scenario = sim::load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/exp1_object_5dof.json");
    p->path = sim::render_path(p->scenario);
    return p;
  }();
  return *e;
}

}  // namespace vmnav::test
