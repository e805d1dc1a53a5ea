// The ground servo's pose filter. See ground_pose_filter.hpp for the model and why.
#include "vmnav/core/control/ground_pose_filter.hpp"

#include <cmath>

#include "vmnav/core/math/elementary.hpp"

namespace vmnav::control {
bool valid(const GroundPoseFilterParams& p) {
  return is_finite(p.gain) && is_finite(p.gate_m) && is_finite(p.gate_rad) && p.gain > 0 &&
         p.gain <= 1 && p.gate_m > 0 && p.gate_rad > 0 && p.reset_ticks >= 0;
}

void GroundPoseFilter::reset() {
  forget_estimate();
  restarts_ = 0;
}

void GroundPoseFilter::forget_estimate() {
  hat_ = PlanarPose{};
  valid_ = false;
  outside_ticks_ = 0;
}

Status GroundPoseFilter::update(const PlanarPose& measured, Real v, Real omega, Real dt,
                                const GroundPoseFilterParams& params, PlanarPose& out) {
  out = PlanarPose{};
  if (!valid(params)) return Status::InvalidArgument;
  if (!is_finite(measured.x) || !is_finite(measured.y) || !is_finite(measured.heading) ||
      !is_finite(v) || !is_finite(omega) || !is_finite(dt) || dt < 0)
    return Status::NonFiniteInput;
  if (!valid_) {  // outside_ticks_ is 0 here: forget_estimate() cleared it
    hat_ = measured;
    valid_ = true;
    out = hat_;
    return Status::Ok;
  }
  PlanarPose& h = hat_;
  // Predict: the unicycle over the tick.
  Real sh = 0;
  Real ch = 1;
  math::sincos(h.heading, sh, ch);
  h.x += v * ch * dt;
  h.y += v * sh * dt;
  h.heading = wrap_pi(h.heading + omega * dt);
  // Correct, the innovation clamped to the gate.
  const Real g = params.gain;
  const Real e_hat = std::sqrt(h.x * h.x + h.y * h.y);
  const Real gate = e_hat > params.gate_m ? e_hat : params.gate_m;
  const Real dx = measured.x - h.x;
  const Real dy = measured.y - h.y;
  const Real dh = wrap_pi(measured.heading - h.heading);
  const bool outside = std::fabs(dx) > gate || std::fabs(dy) > gate || std::fabs(dh) > params.gate_rad;
  outside_ticks_ = outside ? outside_ticks_ + 1 : 0;
  if (params.reset_ticks > 0 && outside_ticks_ >= params.reset_ticks) {
    h = measured;  // the estimate, not the measurements, was wrong: restart
    outside_ticks_ = 0;
    ++restarts_;
  } else {
    h.x += g * math::clamp_abs(dx, gate);
    h.y += g * math::clamp_abs(dy, gate);
    h.heading = wrap_pi(h.heading + g * math::clamp_abs(dh, params.gate_rad));
  }
  out = h;
  return Status::Ok;
}

}  // namespace vmnav::control
