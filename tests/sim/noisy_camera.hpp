// The tracker errors and end-of-motion tolerances of the Monte Carlo test (test_monte_carlo),
// shared by the tests that run a scenario on a noisy camera.
#pragma once

#include "vmnav/sim/scenario.hpp"

namespace vmnav::sim::test {

/// 0.5 px noise, 5 % wrong tracks; a final threshold the noise lets the servo reach (1.5e-3),
/// and for a ground robot's final servo: no IBVS finish, 1 cm and 0.005 rad.
inline void use_noisy_camera(Scenario& sc) {
  sc.sim.noise_px = 0.5;
  sc.sim.outlier_rate = 0.05;
  sc.nav.final_threshold = 1.5e-3;
  if (sc.nav.final_servo == FinalServoKind::GroundRobot) {
    sc.nav.final_ibvs_distance_m = 0;
    sc.nav.final_position_tolerance_m = 0.01;
    sc.nav.final_heading_tolerance_rad = 0.005;
  }
}

}  // namespace vmnav::sim::test
