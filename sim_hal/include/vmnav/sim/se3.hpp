// vmnav/sim/se3.hpp -- host-side rigid-body helpers of the simulation (libm allowed).
//
// Convention (METHOD.md 6.1): a camera pose T_wc = (R_wc, t_wc) maps camera coordinates into
// the world: X_w = R_wc X_c + t_wc, i.e. X_c = R_wc^T (X_w - t_wc). t_wc is the camera centre.
// Camera axes: x right, y down, z along the optical axis. Velocities (v, omega) are expressed
// in the CURRENT camera frame and applied on the right: T_wc <- T_wc exp(dt [v, omega]).
#pragma once

#include <Eigen/Geometry>

#include "vmnav/core/types.hpp"

namespace vmnav::sim {

struct Pose {
  Mat3 R{Mat3::Identity()};  ///< R_wc: camera axes expressed in the world
  Vec3 t{Vec3::Zero()};      ///< t_wc: camera centre in the world [m]

  /// World point -> camera coordinates.
  Vec3 to_camera(const Vec3& Xw) const { return R.transpose() * (Xw - t); }
  /// this * other (other expressed in this frame).
  Pose operator*(const Pose& o) const { return Pose{R * o.R, t + R * o.t}; }
  Pose inverse() const { return Pose{R.transpose(), -(R.transpose() * t)}; }
};

/// [w]x
Mat3 skew(const Vec3& w);
/// Rotation exp (Rodrigues), exact, with a Taylor expansion near 0.
Mat3 exp_so3(const Vec3& w);
/// theta-u of a rotation (log map), robust near 0 and pi (Eigen::AngleAxis).
Vec3 log_so3(const Mat3& R);
/// Exact SE(3) exponential of the twist xi = (v, omega) (first 3: v, last 3: omega).
Pose exp_se3(const Vec6& xi);
/// Re-orthonormalizes R (through a normalized quaternion): keeps long integrations rigid.
Mat3 orthonormalize(const Mat3& R);
/// T <- T exp(dt xi), re-orthonormalized.
Pose integrate(const Pose& T, const Vec6& xi, Real dt);

/// Camera at `position` looking at `target`; `up` is the world direction shown up in the image
/// (camera y = -up projected orthogonally to the optical axis, camera x = y cross z).
/// Throws std::invalid_argument when target == position or up is parallel to the optical axis.
Pose look_at(const Vec3& position, const Vec3& target, const Vec3& up);

/// Camera from roll/pitch/yaw [rad] in a z-up world: the zero-angle camera looks along world
/// +X with world +Z up in the image (camera z = +X, x = -Y, y = -Z); then
/// R_wc = Rz(yaw) Ry(pitch) Rx(roll) R_base: yaw turns left (about +Z), positive pitch looks
/// DOWN, roll turns about the optical axis.
Pose from_rpy(const Vec3& position, Real roll, Real pitch, Real yaw);

/// Relative pose of b in a: T_ab = T_wa^{-1} T_wb.
inline Pose relative(const Pose& a, const Pose& b) { return a.inverse() * b; }

/// Angle [rad] of the rotation R_a^T R_b.
Real rotation_angle_between(const Pose& a, const Pose& b);

}  // namespace vmnav::sim
