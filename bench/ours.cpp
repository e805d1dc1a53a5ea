// Inputs of every case, and the core's side of the step case.
#include <stdexcept>

#include <Eigen/Geometry>

#include "cases.hpp"
#include "vmnav/core/geometry/homography.hpp"
#include "vmnav/core/geometry/rotation.hpp"

namespace vmnav::bench {

LawInputs make_law_inputs(const NavInputs& nav) {
  LawInputs L;
  L.n = nav.n;
  const ImagePath& path = *nav.path;
  const Intrinsics& K = path.K;
  // The true depths of the current view and the rotation psi_1 <- current. psi_1 is the
  // camera 2 m ahead of psi_0 with psi_0's orientation (scene.cpp); d_1 = 6 - 2 = 4 m.
  const Mat3 wRc = nav.cRw.transpose();
  const Vec3 wtc = -wRc * nav.ctw;
  for (int k = 0; k < nav.n; ++k) {
    L.x.push_back(K.to_normalized(nav.frame->points[k].xp));
    L.x_next.push_back(K.to_normalized(path.images[1].points[k].xp()));
    L.x_final.push_back(K.to_normalized(path.images[2].points[k].xp()));
    // depth: back-project the noise-free psi_0 point is not available here; use the ray of
    // psi_1's point at its plane depth and move it into the current frame.
    const double z1 = (nav.n < 8 || k % 2 == 0) ? 4.0 : 5.5;
    const Vec2 m1 = L.x_next.back();
    const Vec3 Xw = Vec3(m1.x() * z1, m1.y() * z1, z1) + Vec3(0, 0, 2.0);
    const Vec3 Xc = nav.cRw * Xw + nav.ctw;
    L.Z.push_back(Xc.z());
    L.rho.push_back(Xc.z() / 4.0);
  }
  // nRc: current -> psi_1 (psi_1 frame = world shifted by 2 m, same axes): nRc = wRc.
  (void)wtc;
  if (geometry::theta_u_from_rotation(wRc, L.thetau) != Status::Ok)
    throw std::runtime_error("make_law_inputs: theta-u");
  L.bounds = control::ImageBounds::from_pixels(K, path.width, path.height);
  const NavigatorParams np;
  L.law.lambda = np.lambda;
  L.law.p = np.p;
  L.law.alpha = np.alpha_px / K.fx;
  L.law.k = np.k;
  L.law.p_theta = np.p_theta;
  L.law.use_eps = np.use_eps;
  L.law.Z_star = np.z_star;
  L.law.d_next = np.d_plane;
  L.law.row_weighting = np.weight_rows;
  L.law.dof = np.dof;
  L.law.v_max = np.v_max;
  L.law.w_max = np.w_max;
  L.law.tolerance = np.satisfied_tolerance;
  L.ibvs.lambda = np.final_lambda;
  L.ibvs.dof = control::DofSelection::All6;
  L.ibvs.interaction = control::InteractionMatrixType::Current;
  L.ibvs.v_max = 1e9;
  L.ibvs.w_max = 1e9;
  return L;
}

Inputs make_inputs(int n) {
  Inputs in;
  in.n = n;
  in.planar = make_pair(n, true, 1000 + n, kNoisePx);
  in.planar_exact = make_pair(n, true, 1000 + n, 0);
  if (n >= 8) {
    in.general = make_pair(n, false, 2000 + n, kNoisePx);
    in.general_exact = make_pair(n, false, 2000 + n, 0);
    // The reference points are chosen once (the navigator keeps them while the set lasts).
    if (choose_reference_points(in.general.xa.data(), in.general.xb.data(), n, in.general.ref) != Status::Ok ||
        choose_reference_points(in.general_exact.xa.data(), in.general_exact.xb.data(), n,
                                in.general_exact.ref) != Status::Ok)
      throw std::runtime_error("make_inputs: reference points");
  }
  in.nav = make_nav(n, 3000 + n, kNoisePx);
  in.law = make_law_inputs(in.nav);
  if (estimate_homography_dlt(in.planar.xa.data(), in.planar.xb.data(), n, in.H_planar) != Status::Ok)
    throw std::runtime_error("make_inputs: DLT");
  return in;
}

OursStep::OursStep(const NavInputs& nav, bool robust, bool limits)
    : nav_(nav), navigator_(std::make_unique<Navigator>()) {
  NavigatorParams p;
  p.reject_outliers = robust;
  if (!limits) {
    p.v_max = p.w_max = 1e9;
    p.dv_max = p.dw_max = 0;
    p.transition_time_s = 0;
  }
  if (navigator_->load(nav.path.get(), p) != Status::Ok) throw std::runtime_error("Navigator::load");
}

NavOutput OursStep::run() {
  t_ += static_cast<Real>(0.001);
  const TrackedFrame& f = *nav_.frames[static_cast<size_t>(tick_)];
  tick_ = (tick_ + 1) % kFrames;
  return navigator_->step(f, t_);
}

}  // namespace vmnav::bench
