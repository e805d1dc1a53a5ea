// Final servo of a two-input ground robot: polar-coordinate pose regulation. See
// ground_regulation.hpp for the law, its source and its frames.
#include "vmnav/core/control/ground_regulation.hpp"

#include <cmath>

#include "vmnav/core/math/elementary.hpp"

namespace vmnav::control {
namespace {

struct PolarTerms {
  Real e, theta, alpha;
};

PolarTerms polar(Real x, Real y, Real heading) {
  PolarTerms p;
  p.e = std::sqrt(x * x + y * y);
  p.theta = math::atan2(-y, -x);
  p.alpha = wrap_pi(p.theta - heading);
  return p;
}

constexpr Real kModeSwitchBearing = static_cast<Real>(0.75) * math::kPi;

}  // namespace

Status planar_pose_from_camera(const Mat3& gRc, const Vec3& gtc, Real offset_m, PlanarPose& out) {
  out = PlanarPose{};
  if (!all_finite(gRc) || !all_finite(gtc) || !is_finite(offset_m)) return Status::NonFiniteInput;
  if (offset_m < 0) return Status::InvalidArgument;
  // Camera axes (x right, y down, z forward) -> G (x forward, y left, z up): (z, -x, -y).
  // Heading: the current optical axis gRc e_z seen in G's ground plane.
  const Real heading = math::atan2(-gRc(0, 2), gRc(2, 2));
  Real s = 0;
  Real c = 1;
  math::sincos(heading, s, c);
  // The goal camera is at (offset, 0) in G; the base is `offset` behind its camera.
  out.x = offset_m + gtc.z() - offset_m * c;
  out.y = -gtc.x() - offset_m * s;
  out.heading = heading;
  return Status::Ok;
}

Real wrap_pi(Real a) {
  if (a > math::kPi) a -= 2 * math::kPi;
  if (a <= -math::kPi) a += 2 * math::kPi;
  return a;
}

bool valid(const GroundRegulationParams& p) {
  const Real reals[] = {p.gamma, p.k, p.h, p.v_max, p.w_max, p.e_min, p.heading_max};
  for (Real r : reals)
    if (!is_finite(r)) return false;
  return p.gamma > 0 && p.k > 0 && p.h > 0 && p.v_max > 0 && p.w_max > 0 && p.e_min >= 0 &&
         p.heading_max >= 0 && p.heading_max < math::kHalfPi;
}

Status compute_ground_regulation(const PlanarPose& pose, bool backward,
                                 const GroundRegulationParams& params,
                                 GroundRegulationOutput& out) {
  out = GroundRegulationOutput{};
  out.backward = backward;
  if (!valid(params)) return out.status = Status::InvalidArgument;
  if (!is_finite(pose.x) || !is_finite(pose.y) || !is_finite(pose.heading))
    return out.status = Status::NonFiniteInput;

  // Backward mode: the robot turned by pi in G turned by pi: pose (-x, -y, phi), v negated.
  const Real sign_of_mode = backward ? -1 : 1;
  PolarTerms p = polar(sign_of_mode * pose.x, sign_of_mode * pose.y, pose.heading);
  if (p.e >= params.e_min && (p.alpha > kModeSwitchBearing || p.alpha < -kModeSwitchBearing)) {
    backward = !backward;  // the goal is well behind in this mode: use the other one
    const Real sign = backward ? -1 : 1;
    p = polar(sign * pose.x, sign * pose.y, pose.heading);
  }
  out.backward = backward;
  out.e = p.e;

  Real v = 0;
  Real omega = 0;
  if (p.e < params.e_min) {
    // At the goal position: bearing and approach direction are undefined; turn in place.
    omega = -params.k * wrap_pi(pose.heading);
  } else {
    const Real ca = math::cos(p.alpha);
    // Aicardi et al. 1995, eq. (15)-(16): v = gamma cos(a) e,
    // omega = k a + gamma cos(a) sinc(a) (a + h theta).
    v = params.gamma * ca * p.e;
    omega = params.k * p.alpha + params.gamma * ca * math::sinc(p.alpha) * (p.alpha + params.h * p.theta);
    out.alpha = p.alpha;
    out.theta = p.theta;
  }
  if (backward) v = -v;
  // The visibility bound: no turn further out than heading_max (dphi/dt = omega), any turn back.
  const Real hm = params.heading_max;
  if (hm > 0 && ((pose.heading >= hm && omega > 0) || (pose.heading <= -hm && omega < 0))) {
    omega = 0;
    out.heading_bound = true;
    // With the heading held, v = gamma cos(alpha) e would stop the robot where its line passes
    // closest to the goal (alpha = +-pi/2): a stall off the goal, for good (the law keeps asking
    // for the blocked turn). Instead the robot closes the lateral offset along the line it is
    // held on, dy/dt = v sin(phi) = -gamma y, at most at the law's own speed gamma e; once y is
    // small the law turns back by itself. |sin(phi)| >= sin(heading_max) > 0 here.
    const Real lateral_speed = -params.gamma * pose.y / math::sin(pose.heading);
    const Real cap = params.gamma * p.e;
    v = math::clamp_abs(lateral_speed, cap);
  }

  // One scale for both: the commanded path keeps its curvature under saturation.
  Real scale = 1;
  const Real av = v < 0 ? -v : v;
  const Real aw = omega < 0 ? -omega : omega;
  if (av * scale > params.v_max) scale = params.v_max / av;
  if (aw * scale > params.w_max) scale = params.w_max / aw;
  out.v = v * scale;
  out.omega = omega * scale;
  if (!is_finite(out.v) || !is_finite(out.omega)) {
    out.v = 0;
    out.omega = 0;
    return out.status = Status::NumericalFailure;
  }
  return out.status = Status::Ok;
}

Vec6 camera_twist_from_base(Real v, Real omega, Real offset_m) {
  Vec6 xi = Vec6::Zero();
  xi(0) = -offset_m * omega;  // the camera point ahead of the axle swings sideways
  xi(2) = v;
  xi(4) = -omega;             // y_camera points down: counter-clockwise yaw is -w_y
  return xi;
}

}  // namespace vmnav::control
