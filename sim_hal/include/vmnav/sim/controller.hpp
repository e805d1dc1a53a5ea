// vmnav/sim/controller.hpp -- the controllers the simulation can drive: the vmnav::Navigator
// (qualitative law, default) and a sequential IBVS baseline (what the paper argues against).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vmnav/core/nav/navigator.hpp"
#include "vmnav/sim/scenario.hpp"

namespace vmnav::sim {

class Controller {
 public:
  virtual ~Controller() = default;
  virtual const char* name() const = 0;
  virtual NavOutput step(const TrackedFrame& frame, Real t) = 0;
  /// The path points the last step predicted in view without a track (Navigator::predictions);
  /// none for a controller without transfer (the baseline).
  virtual Predictions predictions() const { return Predictions{}; }
};

/// Wraps vmnav::Navigator (loaded on the rendered path). Throws ScenarioError if load() fails,
/// unless `must_load` is false: the navigator then stays Unloaded (zero velocity, fault
/// PathNotLoaded every tick), as a robot that could not plan.
/// Why Navigator::load() refused: "Navigator::load failed: <status>", and the parameter and
/// its rule when check_params() names one.
std::string load_failure(Status s, const NavigatorParams& params);

class QualitativeController : public Controller {
 public:
  QualitativeController(const ImagePath& path, const NavigatorParams& params, bool must_load = true);
  const char* name() const override { return "qualitative"; }
  NavOutput step(const TrackedFrame& frame, Real t) override { return nav_->step(frame, t); }
  Predictions predictions() const override { return nav_->predictions(); }

 private:
  std::unique_ptr<Navigator> nav_;
};

/// Sequential classical IBVS (eq. 7) to each key image psi_1..psi_N in turn:
///   features = the points of M_{j-1} tracked in the current frame, s* = their pixels in psi_j,
///   v = -lambda L*^+ (s - s*) (normalized coordinates), L* = point interaction matrices at the
///   desired pose with the TRUE desired depth (sim ground truth of psi_j), restricted to the
///   DOF selection; switch to psi_{j+1} when the RMS of s - s* (per coordinate) is below
///   threshold_intermediate; Converged after final_converged_ticks ticks below threshold_final
///   on psi_N. Same saturation (v_max, w_max) and rate limits (dv_max, dw_max) as the navigator.
/// Optional (stall_ticks > 0): also switch when the RMS has not improved by 1% for stall_ticks.
/// Reported interest set = j-1; state Navigating (j < N), FinalServo (j = N), Converged, or
/// Fault (SetLost after lost_ticks_to_fault ticks with fewer than min_points points).
class BaselineController : public Controller {
 public:
  BaselineController(const RenderedPath& path, const NavigatorParams& nav, const BaselineParams& bp);
  const char* name() const override { return "baseline"; }
  NavOutput step(const TrackedFrame& frame, Real t) override;
  Count target() const { return target_; }

 private:
  void compute(const TrackedFrame& frame, int& n, Real& rms, const int* cols, int nc,
               Eigen::Matrix<Real, Eigen::Dynamic, 1>& vs) const;
  const ImagePath& path_;
  const std::vector<std::vector<Real>>& depths_;
  NavigatorParams nav_;
  BaselineParams bp_;
  Count target_{1};
  Count lost_{0};
  Count below_{0};
  Real best_rms_{0};
  int stall_count_{0};
  bool converged_{false};
  bool fault_{false};
  bool first_{true};
  std::uint32_t tick_{0};
  Vec6 last_v_{Vec6::Zero()};
};

/// Saturation then rate limit (METHOD.md 6.4), on the norms of the v and omega parts.
Vec6 limit_velocity(const Vec6& v_raw, const Vec6& v_prev, const NavigatorParams& p);

}  // namespace vmnav::sim
