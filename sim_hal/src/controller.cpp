#include "vmnav/sim/controller.hpp"

#include <cmath>

#include <Eigen/SVD>

#include "vmnav/sim/robot.hpp"

namespace vmnav::sim {

std::string load_failure(Status s, const NavigatorParams& params) {
  std::string m = std::string("Navigator::load failed: ") + vmnav::to_string(s);
  const ParamsCheck c = check_params(params);
  if (!c.ok()) m += std::string(" (") + c.field + " " + c.rule + ")";
  return m;
}

QualitativeController::QualitativeController(const ImagePath& path, const NavigatorParams& params,
                                             bool must_load)
    : nav_(std::make_unique<Navigator>()) {
  const Status s = nav_->load(&path, params);
  if (s != Status::Ok && must_load) throw ScenarioError(load_failure(s, params));
}

Vec6 limit_velocity(const Vec6& v_raw, const Vec6& v_prev, const NavigatorParams& p) {
  Vec6 v = v_raw;
  const Real nv = v.head<3>().norm(), nw = v.tail<3>().norm();
  if (nv > p.v_max) v.head<3>() *= p.v_max / nv;
  if (nw > p.w_max) v.tail<3>() *= p.w_max / nw;
  if (p.dv_max > 0) {
    const Vec3 d = v.head<3>() - v_prev.head<3>();
    if (d.norm() > p.dv_max) v.head<3>() = v_prev.head<3>() + d * (p.dv_max / d.norm());
  }
  if (p.dw_max > 0) {
    const Vec3 d = v.tail<3>() - v_prev.tail<3>();
    if (d.norm() > p.dw_max) v.tail<3>() = v_prev.tail<3>() + d * (p.dw_max / d.norm());
  }
  return v;
}

BaselineController::BaselineController(const RenderedPath& path, const NavigatorParams& nav,
                                       const BaselineParams& bp)
    : path_(*path.path), depths_(path.depths), nav_(nav), bp_(bp) {}

void BaselineController::compute(const TrackedFrame& frame, int& n, Real& rms, const int* cols,
                                 int nc, Eigen::Matrix<Real, Eigen::Dynamic, 1>& vs) const {
  const PointSet& set = path_.sets[target_ - 1];
  const PathImage& des = path_.images[target_];
  const Intrinsics& K = path_.K;
  // Features: the points of M_{j-1} tracked now; s* = their pixels in psi_j, Z* = true depth.
  Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic> L(2 * set.count, nc);
  Eigen::Matrix<Real, Eigen::Dynamic, 1> e(2 * set.count);
  n = 0;
  for (Count k = 0; k < set.count; ++k) {
    const PointId id = set.ids[k];
    int fi = -1;
    for (Count m = 0; m < frame.count; ++m)
      if (frame.points[m].id == id) { fi = m; break; }
    if (fi < 0) continue;
    const Count di = des.find(id);
    if (di < 0) continue;
    const Vec2 s = K.to_normalized(frame.points[fi].xp);
    const Vec2 sd = K.to_normalized(des.points[di].xp());
    const Real Z = depths_[static_cast<std::size_t>(target_)][static_cast<std::size_t>(di)];
    const Real x = sd.x(), y = sd.y();
    Eigen::Matrix<Real, 2, 6> Lp;
    Lp << -1 / Z, 0, x / Z, x * y, -(1 + x * x), y,
          0, -1 / Z, y / Z, 1 + y * y, -x * y, -x;
    for (int c = 0; c < nc; ++c) {
      L(2 * n, c) = Lp(0, cols[c]);
      L(2 * n + 1, c) = Lp(1, cols[c]);
    }
    e(2 * n) = s.x() - sd.x();
    e(2 * n + 1) = s.y() - sd.y();
    ++n;
  }
  rms = 0;
  vs.setZero(nc);
  if (n == 0) return;
  const auto en = e.head(2 * n);
  rms = std::sqrt(en.squaredNorm() / (2 * n));
  Eigen::JacobiSVD<Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>> svd(
      L.topRows(2 * n), Eigen::ComputeThinU | Eigen::ComputeThinV);
  vs = -bp_.lambda * svd.solve(en);
}

NavOutput BaselineController::step(const TrackedFrame& frame, Real t) {
  (void)t;
  NavOutput out;
  NavStatus& st = out.status;
  st.tick = tick_++;
  st.fault = FaultReason::None;
  const Count N = path_.image_count - 1;
  st.interest_set = target_ - 1;
  if (converged_ || fault_) {
    st.state = converged_ ? NavState::Converged : NavState::Fault;
    st.fault = fault_ ? FaultReason::SetLost : FaultReason::None;
    last_v_.setZero();
    return out;
  }
  // Switching is decided on the error to the current target at the START of the tick; after a
  // switch the features and the command of this tick are those of the new target (so that
  // interest_set / set_changed describe the velocity of this tick, like the navigator).
  Eigen::Matrix<Real, Eigen::Dynamic, 1> vs;
  int n = 0;
  Real rms = 0;
  const Vec6 mask = dof_mask(nav_.dof);
  int cols[6], nc = 0;
  for (int c = 0; c < 6; ++c)
    if (mask(c) > 0) cols[nc++] = c;
  for (;;) {
    compute(frame, n, rms, cols, nc, vs);
    if (n < bp_.min_points || target_ >= N) break;
    bool stalled = false;
    if (bp_.stall_ticks > 0) {
      if (stall_count_ == 0 || rms < Real(0.99) * best_rms_) {
        best_rms_ = rms;
        stall_count_ = 1;
      } else {
        stalled = ++stall_count_ > bp_.stall_ticks;
      }
    }
    if (!(rms < bp_.threshold_intermediate || stalled)) break;
    ++target_;
    stall_count_ = 0;
    st.set_changed = true;
  }
  st.interest_set = target_ - 1;
  st.visible_count = n;
  st.tracked_count = n;
  st.state = target_ == N ? NavState::FinalServo : NavState::Navigating;
  if (n < bp_.min_points) {
    st.fault = FaultReason::TooFewPoints;
    if (++lost_ >= nav_.lost_ticks_to_fault) {
      fault_ = true;
      st.state = NavState::Fault;
      st.fault = FaultReason::SetLost;
    }
    last_v_.setZero();
    return out;
  }
  lost_ = 0;
  st.final_error = rms;
  Vec6 v = Vec6::Zero();
  for (int c = 0; c < nc; ++c) v(cols[c]) = vs(c);
  v = limit_velocity(v, first_ ? Vec6::Zero() : last_v_, nav_);
  first_ = false;
  if (target_ == N) {
    if (rms < bp_.threshold_final) {
      if (++below_ >= nav_.final_converged_ticks) {
        converged_ = true;
        st.state = NavState::Converged;
        v.setZero();
      }
    } else {
      below_ = 0;
    }
  }
  last_v_ = v;
  out.v = v;
  return out;
}

}  // namespace vmnav::sim
