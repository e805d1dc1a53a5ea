// vmnav/core/control/ground_pose_filter.hpp -- the ground servo's pose estimate: the base pose
// in the goal frame G (ground_regulation.hpp), filtered over the ticks.
//
// Why: under image noise the pose measured from cHn jitters by centimetres a tick near the
// goal, and the polar law's angles (atan2 of that vanishing vector) with it, with now and
// then a gross error. So the estimate is predicted by the last command (unicycle kinematics
// in G, fixed), then corrected by gain * innovation, the innovation clamped to a gate (a gross
// error moves the estimate by at most gain * gate):
//
//   predict   x += v cos(phi) dt,  y += v sin(phi) dt,  phi += omega dt
//   correct   x += g clamp(x_m - x, gate),  y likewise,  phi += g clamp(phi_m - phi, gate_rad)
//             gate = max(gate_m, |(x, y)|)   (a gross error far away is larger in metres)
//
// Restart: the gate follows the estimate, so an estimate that is itself wrong (a wild first
// measurement, on the other side of the goal) first shrinks to the goal, down to the least
// gate, and only then grows out to the measurements: ~50 ticks from 33 m off, while the law,
// told the robot is at the goal, turns it in place (exp3's Monte Carlo seed 7204 lost the set
// so). So reset_ticks measurements in a row outside either gate restart the estimate from the
// measurement.
#pragma once

#include "vmnav/core/control/ground_regulation.hpp"
#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::control {

struct GroundPoseFilterParams {
  Real gain{static_cast<Real>(0.3)};      ///< correction gain per tick, (0, 1] [-]
  Real gate_m{static_cast<Real>(0.02)};   ///< least position gate [m], > 0
  Real gate_rad{static_cast<Real>(0.05)}; ///< heading gate [rad], > 0
  Count reset_ticks{5};                   ///< restart after this many outside in a row; 0: never
};

bool valid(const GroundPoseFilterParams& params);

class GroundPoseFilter {
 public:
  /// Forgets the estimate and the restart count: the next update() starts from its measurement.
  void reset();
  /// Forgets the estimate, keeps restarts(): the base was moved by something the commands do
  /// not tell (Navigator::rearm after a push), so the next update() starts from its measurement.
  void forget_estimate();

  /// One tick. `v`, `omega`: the base command applied since the last update (m/s, rad/s,
  /// counter-clockwise), over `dt` seconds. The first update after reset() (or a restart)
  /// takes the measurement as is. Status: Ok (`out` = the estimate); InvalidArgument
  /// (params); NonFiniteInput (a non-finite measurement, command or dt, or dt < 0). On non-Ok
  /// the estimate is left as it was and `out` = {0, 0, 0}.
  Status update(const PlanarPose& measured, Real v, Real omega, Real dt,
                const GroundPoseFilterParams& params, PlanarPose& out);

  bool has_estimate() const { return valid_; }
  const PlanarPose& estimate() const { return hat_; }
  /// Restarts from the measurement (reset_ticks outside the gate) since reset().
  std::uint32_t restarts() const { return restarts_; }

 private:
  PlanarPose hat_{};
  bool valid_{false};
  Count outside_ticks_{0};
  std::uint32_t restarts_{0};
};

}  // namespace vmnav::control
