// vmnav/core/control/ground_regulation.hpp -- the final servo of a ground robot with two
// inputs (forward speed, yaw rate): pose regulation in polar coordinates.
//
// Why not eq. (7): with only (v_z, omega_y) the camera cannot translate sideways, so the
// classical image-based servo to psi_N stalls on any lateral offset (a unicycle cannot be
// stabilised to a pose by a smooth static feedback, Brockett 1983). The final pose is reached
// instead by the polar-coordinate law of Aicardi, Casalino, Bicchi and Balestrino, "Closed
// loop steering of unicycle-like vehicles via Lyapunov techniques" (IEEE RAM 1995), fed with
// the pose of the current view relative to psi_N estimated from the homography (its
// decomposition, geometry/decomposition.hpp), as in homography-based mobile-robot servoing.
//
// Frames: the goal base frame G (origin = wheel-axis centre of the robot at psi_N, x forward
// = psi_N's optical axis, y to the left, z up). The base B carries the camera at `offset`
// metres ahead of the wheel axis, optical axis forward, y_camera down (a level camera).
//
//   e     = |(x, y)|                        distance of B to the goal
//   theta = atan2(-y, -x)                   direction of the goal from B, in G
//   alpha = wrap(theta - phi)               the goal's bearing from B's heading phi
//   v     = gamma cos(alpha) e                                        (Aicardi eq. 15)
//   omega = k alpha + gamma cos(alpha) sinc(alpha) (alpha + h theta)  (Aicardi eq. 16)
// With gamma, k, h > 0, V = (e^2 + alpha^2 + h theta^2) / 2 decreases to 0: e, alpha, theta
// and so phi = theta - alpha all converge to 0. Backward mode (the goal behind the robot):
// the same law on the robot turned by pi (pose (-x, -y, phi), v negated), so the robot
// backs up instead of turning round.
//
// Visibility bound (heading_max): the camera sees psi_N's points only while the heading stays
// near the goal heading. Close to the goal the bearing alpha of a small offset is ill-defined
// (a 1-3 cm lateral offset under pixel noise swings it by up to +-pi/2), and omega = k alpha
// turns the robot until the points leave the image. So omega is set to 0 where it would take
// |phi| beyond heading_max; it may always turn back (the paper's qualitative idea: keep the
// points in good observation conditions, rather than follow the law at any cost). While the
// bound holds the heading, v = -gamma y / sin(phi) (|v| <= gamma e) closes the lateral offset
// y along the held heading: with the law's v the robot would stop for good where its line
// passes closest to the goal (alpha = +-pi/2). The cost: a start far off to the side may go
// past the goal along x (up to |y| / tan(heading_max) - |x|) before the law backs it up.
#pragma once

#include "vmnav/core/status.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::control {

/// Pose of the wheel-axis centre in the goal base frame G (see the header comment).
struct PlanarPose {
  Real x{0};        ///< forward [m]
  Real y{0};        ///< left [m]
  Real heading{0};  ///< phi, counter-clockwise seen from above [rad], in (-pi, pi]
};

/// Base pose in G from the current camera's pose in psi_N's camera frame:
/// gRc (rotation current camera -> psi_N camera) and gtc (current camera centre in psi_N's
/// camera frame [m]). The camera is level and `offset_m` ahead of the wheel axis.
/// Status: Ok; NonFiniteInput; InvalidArgument (offset < 0). On non-Ok: out = {0, 0, 0}.
Status planar_pose_from_camera(const Mat3& gRc, const Vec3& gtc, Real offset_m, PlanarPose& out);

struct GroundRegulationParams {
  Real gamma{1};        ///< distance gain [1/s], > 0
  Real k{3};            ///< bearing gain [1/s], > 0
  Real h{1};            ///< weight of the approach direction theta [-], > 0
  Real v_max{0.5};      ///< |v| saturation [m/s], > 0 (v and omega scaled together)
  Real w_max{0.5};      ///< |omega| saturation [rad/s], > 0
  Real e_min{1e-12};    ///< below this distance only the heading is regulated [m], >= 0
  Real heading_max{0};  ///< no turn that takes |phi| beyond this [rad], in [0, pi/2); 0: no bound
};

bool valid(const GroundRegulationParams& params);

/// a wrapped into (-pi, pi], for a in (-3 pi, 3 pi] (a difference of two angles in (-pi, pi],
/// or one plus a step of less than pi).
Real wrap_pi(Real a);

struct GroundRegulationOutput {
  Real v{0};               ///< forward speed of the base [m/s]
  Real omega{0};           ///< yaw rate, counter-clockwise seen from above [rad/s]
  Real e{0};               ///< distance to the goal [m]
  Real alpha{0};           ///< bearing of the goal in the chosen mode [rad]
  Real theta{0};           ///< approach direction in the chosen mode [rad]
  bool backward{false};    ///< the mode used (after the hysteresis below)
  bool heading_bound{false};  ///< omega set to 0 by heading_max this tick (and v to close y)
  Status status{Status::InvalidArgument};
};

/// One tick. `backward` is the mode of the previous tick (false at the first): it switches
/// only when the goal's bearing in the current mode exceeds 3 pi / 4, so the mode does not
/// chatter around |alpha| = pi / 2. Status: Ok; InvalidArgument (params); NonFiniteInput.
/// On non-Ok: v = omega = 0, the mode is kept.
Status compute_ground_regulation(const PlanarPose& pose, bool backward,
                                 const GroundRegulationParams& params,
                                 GroundRegulationOutput& out);

/// The camera twist realised by base velocities (v, omega) for the level camera `offset_m`
/// ahead of the wheel axis: (v_x, v_y, v_z, w_x, w_y, w_z) = (-offset omega, 0, v, 0, -omega, 0)
/// in the camera frame (x right, y down, z forward).
Vec6 camera_twist_from_base(Real v, Real omega, Real offset_m);

}  // namespace vmnav::control
