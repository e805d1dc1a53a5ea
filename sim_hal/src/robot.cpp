#include "vmnav/sim/robot.hpp"

#include <cmath>
#include <stdexcept>

namespace vmnav::sim {

Vec6 dof_mask(DofSelection dof) {
  Vec6 m = Vec6::Ones();
  switch (dof) {
    case DofSelection::All6: break;
    case DofSelection::NoOpticalAxisRotation: m(5) = 0; break;
    case DofSelection::ZAndYaw: m << 0, 0, 1, 0, 1, 0; break;
  }
  return m;
}

FreeFlyingCamera::FreeFlyingCamera(const Pose& initial, DofSelection dof)
    : mask_(dof_mask(dof)), pan_tilt_(dof == DofSelection::NoOpticalAxisRotation) {
  T_wc_ = initial;
}

Vec6 FreeFlyingCamera::step(const Vec6& xi_cmd, Real dt) {
  Vec6 xi = xi_cmd.cwiseProduct(mask_);
  if (pan_tilt_) {
    // 5 DOF = 3 translations + tilt (about camera x) + pan (about the world vertical): the
    // camera never rolls. Commanded omega_y is realised by the pan rate wy / u_y, u = world up
    // in camera coordinates; this induces omega_z = pan * u_z (returned as applied). A body
    // twist with omega_z = 0 instead accumulates roll through non-commuting rotations and the
    // final image becomes unreachable for a 5-DOF law.
    const Vec3 u = T_wc_.R.transpose() * Vec3(0, 0, 1);
    const Real pan = std::abs(u.y()) > 1e-6 ? xi(4) / u.y() : 0;
    xi.tail<3>() = Vec3(xi(3), 0, 0) + pan * u;
    T_wc_ = integrate(T_wc_, xi, dt);
    // Re-level (second-order drift of the discrete step): camera x horizontal, axis kept.
    const Vec3 z = T_wc_.R.col(2);
    Vec3 x = z.cross(Vec3(0, 0, 1));  // horizontal and orthogonal to the optical axis
    if (x.norm() > 1e-9) {
      x.normalize();
      if (x.dot(T_wc_.R.col(0)) < 0) x = -x;
      T_wc_.R.col(0) = x;
      T_wc_.R.col(1) = z.cross(x);
    }
    return xi;
  }
  T_wc_ = integrate(T_wc_, xi, dt);
  return xi;
}

PlaneCamera::PlaneCamera(const Pose& initial, const Vec3& vertical_down) {
  if (vertical_down.norm() > 0 && (initial.R.col(1) - vertical_down.normalized()).norm() > 1e-6)
    throw std::invalid_argument("plane robot: the initial camera y axis must be vertical (down)");
  T_wc_ = initial;
}

Vec6 PlaneCamera::step(const Vec6& xi_cmd, Real dt) {
  Vec6 xi = Vec6::Zero();
  xi(2) = xi_cmd(2);
  xi(4) = xi_cmd(4);
  // Exact closed form of exp(dt [0 0 vz 0 wy 0]) in the camera x-z plane (keeps y exactly).
  const Real th = xi(4) * dt;
  const Real s = std::sin(th), c = std::cos(th);
  Vec3 dp;
  if (std::abs(th) < 1e-9) {
    dp = Vec3(xi(2) * dt * th / 2, 0, xi(2) * dt);
  } else {
    const Real r = xi(2) / xi(4);  // turning radius
    dp = Vec3(r * (1 - c), 0, r * s);
  }
  Mat3 Ry;
  Ry << c, 0, s, 0, 1, 0, -s, 0, c;
  Pose step{Ry, dp};
  T_wc_ = T_wc_ * step;
  T_wc_.R = orthonormalize(T_wc_.R);
  return xi;
}

UnicycleRobot::UnicycleRobot(const Pose& initial_camera, Real offset, Real rot_weight,
                             DofSelection dof)
    : d_(offset), rho_(rot_weight), mask_(dof_mask(dof)) {
  if (!(rot_weight > 0)) throw std::invalid_argument("unicycle: rotation_weight_m must be > 0");
  // The camera x axis must be horizontal (no roll): heading from the optical axis projected
  // on the floor, pitch from its elevation.
  const Vec3 z = initial_camera.R.col(2);
  const Vec3 x = initial_camera.R.col(0);
  if (std::abs(x.z()) > 1e-6)
    throw std::invalid_argument("unicycle: the initial camera x axis must be horizontal (no roll)");
  th_ = std::atan2(z.y(), z.x());
  pitch_ = std::asin(std::max(Real(-1), std::min(Real(1), -z.z())));
  if (std::abs(pitch_) > 1e-9)
    throw std::invalid_argument("unicycle: the initial camera must be level (optical axis horizontal)");
  x_ = initial_camera.t.x() - d_ * std::cos(th_);
  y_ = initial_camera.t.y() - d_ * std::sin(th_);
  z_ = initial_camera.t.z();
  update_camera();
}

void UnicycleRobot::update_camera() {
  T_wc_ = from_rpy(Vec3(x_ + d_ * std::cos(th_), y_ + d_ * std::sin(th_), z_), 0, pitch_, th_);
}

Vec6 UnicycleRobot::step(const Vec6& xi_cmd, Real dt) {
  const Real mvx = mask_(0), mvz = mask_(2), mwy = mask_(4);
  const Real v = mvz > 0 ? xi_cmd(2) : 0;
  const Real den = mvx * d_ * d_ + mwy * rho_ * rho_;
  const Real wy = den > 0 ? (mvx * d_ * xi_cmd(0) + mwy * rho_ * rho_ * xi_cmd(4)) / den : 0;
  v_ = v;
  w_ = -wy;  // yaw rate about +Z (camera y points down)
  // Exact unicycle integration (arc of a circle).
  const Real dth = w_ * dt;
  if (std::abs(dth) < 1e-9) {
    x_ += v_ * dt * std::cos(th_ + dth / 2);
    y_ += v_ * dt * std::sin(th_ + dth / 2);
  } else {
    const Real r = v_ / w_;
    x_ += r * (std::sin(th_ + dth) - std::sin(th_));
    y_ -= r * (std::cos(th_ + dth) - std::cos(th_));
  }
  th_ += dth;
  update_camera();
  Vec6 xi = Vec6::Zero();
  // Camera twist of the level camera (the constructor enforces pitch = 0).
  xi(0) = d_ * wy;
  xi(2) = v;
  xi(4) = wy;
  return xi;
}

}  // namespace vmnav::sim
