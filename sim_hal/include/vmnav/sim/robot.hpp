// vmnav/sim/robot.hpp -- robot models integrating the commanded camera twist over one tick.
//
// All models take the camera twist xi = (v, omega) in the CURRENT camera frame (the navigator's
// output) and update the camera pose T_wc exactly for a constant command over dt.
#pragma once

#include <memory>
#include <string>

#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/sim/se3.hpp"

namespace vmnav::sim {

/// Mask of the twist components a DOF selection controls (1 = used).
Vec6 dof_mask(DofSelection dof);

class RobotModel {
 public:
  virtual ~RobotModel() = default;
  virtual const char* name() const = 0;
  /// Applies the command for dt [s]. Returns the twist actually applied to the camera.
  virtual Vec6 step(const Vec6& xi_cmd, Real dt) = 0;
  const Pose& camera_pose() const { return T_wc_; }

 protected:
  Pose T_wc_;
};

/// (a) Free-flying camera: T_wc <- T_wc exp(dt (mask .* xi)). Components outside the DOF
/// selection are ignored (set to zero). With NoOpticalAxisRotation it is a roll-free 5-DOF
/// camera (3 translations, tilt about camera x, pan about the world vertical z): omega_y is
/// realised by panning, which induces an omega_z (reported in the applied twist).
class FreeFlyingCamera : public RobotModel {
 public:
  FreeFlyingCamera(const Pose& initial, DofSelection dof);
  const char* name() const override { return "free_flying"; }
  Vec6 step(const Vec6& xi_cmd, Real dt) override;

 private:
  Vec6 mask_;
  bool pan_tilt_;
};

/// (b) Camera on a plane (experiment 3): only v_z and omega_y are applied,
/// T_wc <- T_wc exp(dt [0 0 vz 0 wy 0]). The camera y axis is invariant, so the centre stays on
/// the plane through the initial centre orthogonal to camera y (the floor-parallel plane when
/// camera y is vertical). The constructor throws std::invalid_argument if the initial camera
/// y axis is not within 1e-6 of `vertical_down` (pass a zero vector to skip the check).
class PlaneCamera : public RobotModel {
 public:
  PlaneCamera(const Pose& initial, const Vec3& vertical_down);
  const char* name() const override { return "plane"; }
  Vec6 step(const Vec6& xi_cmd, Real dt) override;
};

/// (c) Differential-drive (unicycle) robot moving on the world plane z = const, heading
/// theta (about +Z), commanded (v forward [m/s], omega yaw rate [rad/s], about +Z).
/// The camera is mounted at `offset` [m] ahead of the wheel axis along the forward axis,
/// looking forward, level (optical axis = heading, camera y = world -Z; the constructor throws
/// std::invalid_argument for a rolled or pitched initial camera).
///
/// Achievable camera twists (camera frame; wy = -omega since camera y points down):
///     xi = [ d*wy, 0, v, 0, wy, 0 ]       (the camera centre swings sideways when turning)
/// Mapping of a commanded twist to (v, wy) = least squares over the components the DOF
/// selection controls, rotation weighted by the length `rot_weight` rho [m]:
///     min (m_vx (vx - d wy))^2 + (m_vz (vz - v))^2 + (m_wy rho (wy_c - wy))^2
///  => v = vz (if vz is controlled, else 0),
///     wy = (m_vx d vx + m_wy rho^2 wy_c) / (m_vx d^2 + m_wy rho^2)
/// (m_* = 1 if the component is in the DOF selection). With z_and_yaw: v = vz, wy = wy_c
/// exactly, the side-slip d*wy being a disturbance. vy, wx, wz are never achievable: ignored.
/// Integration: exact unicycle (circular arc) of the wheel-axis pose, camera = pose * mount.
class UnicycleRobot : public RobotModel {
 public:
  UnicycleRobot(const Pose& initial_camera, Real offset, Real rot_weight, DofSelection dof);
  const char* name() const override { return "unicycle"; }
  Vec6 step(const Vec6& xi_cmd, Real dt) override;
  /// (v, omega_yaw) the last step applied.
  Real last_v() const { return v_; }
  Real last_omega() const { return w_; }
  Real x() const { return x_; }
  Real y() const { return y_; }
  Real heading() const { return th_; }
  Real offset() const { return d_; }

 private:
  void update_camera();
  Real d_, rho_;
  Vec6 mask_;
  Real x_{0}, y_{0}, z_{0}, th_{0}, pitch_{0};
  Real v_{0}, w_{0};
};

}  // namespace vmnav::sim
