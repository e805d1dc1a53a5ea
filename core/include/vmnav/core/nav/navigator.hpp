// vmnav/core/nav/navigator.hpp -- the navigation controller: one step() per camera tick.
//
// The loop of METHOD.md 1.4, run every tick on the tracked points of the current frame:
//   1. tracking input      (TrackedFrame: id + pixel of every tracked point)
//   2. point transfer      (path points not tracked are predicted in the current view, eq. 1-4)
//   3. visible points      (for every M_i, which of its points project inside the image)
//   4. interest set        (furthest set with enough of it in view, never going backwards)
//   5. control law         (qualitative law, eq. 27-28, on the interest set M_i)
//   6. final servo         (classical IBVS to psi_N, eq. 7, once M_{N-1} is in view) -> stop;
//                          for a (v, omega) ground robot, pose regulation from cHn first
//                          (FinalServoKind::GroundRobot, control/ground_regulation.hpp)
//
// The navigator owns no time source: the tick time is passed in. The same inputs give the
// same outputs, bit for bit. No heap; the state is this fixed-size object.
#pragma once

#include "vmnav/core/geometry/robust.hpp"
#include "vmnav/core/geometry/transfer.hpp"
#include "vmnav/core/nav/image_path.hpp"
#include "vmnav/core/nav/tracked_frame.hpp"
#include "vmnav/core/control/ground_pose_filter.hpp"
#include "vmnav/core/control/twist_solver.hpp"
#include "vmnav/core/status.hpp"

namespace vmnav {

/// Which camera velocity components the laws may use (the others are exactly zero):
/// All6, NoOpticalAxisRotation (5 DOF, experiments 1-2), ZAndYaw (vz, wy: experiment 3).
using DofSelection = control::DofSelection;

/// How the motion ends once M_{N-1} is the interest set (METHOD.md 4).
enum class FinalServoKind : std::uint8_t {
  ImageBased = 0,  ///< classical IBVS to psi_N, eq. (7): holonomic cameras (5 or 6 DOF)
  GroundRobot,     ///< pose regulation of a (v, omega) base from cHn (ground_regulation.hpp):
                   ///< with (v_z, omega_y) only, eq. (7) cannot cancel a lateral offset
};

/// Every tunable of the navigator, with the defaults of METHOD.md 6.5 (f = 800 px, dt = 0.04 s).
struct NavigatorParams {
  // Qualitative law (section 3).
  Real lambda{1};            ///< gain [1/s]
  Real p{0.2};               ///< area interval half-width, fraction of a_n* = 1 (eq. 10) [-]
  Real alpha_px{40};         ///< visibility margin inside the image border (eq. 19-20) [px]
  Real k{20};                ///< smooth-step curvature (eq. 12), normalized units [-]
  Real p_theta{0.1};         ///< orientation interval half-width (eq. 24) [rad]
  Real z_star{1};            ///< Z* of L_an (eq. 17) [m, unknown scale]
  Real d_plane{1};           ///< d_{i+1} of L_xj (eq. 21) [m, unknown scale]; also the metric
                             ///< scale of the GroundRobot final servo's pose
  bool use_eps{true};        ///< keep eps_1, eps_2 in L_an (eq. 18)
  bool weight_rows{true};    ///< weight rows by activation (METHOD.md 6.2)
  DofSelection dof{DofSelection::NoOpticalAxisRotation};

  // Interest-set selection (METHOD.md 6.3).
  Real select_fraction{0.8};       ///< M_j becomes the interest set when this share is in view
  Real satisfied_tolerance{0.05};  ///< advance when all constraints hold within this share
  Count min_visible_points{4};     ///< fewer visible points of the interest set = "lost" tick
  Count lost_ticks_to_fault{10};   ///< consecutive lost ticks before the SetLost fault
  Count resume_good_ticks{3};      ///< after any fault, this many consecutive good ticks (the
                                   ///< M-th one moves) before the velocity leaves zero; >= 1
  Count selection_lookahead{3};    ///< sets M_{i+1}..M_{i+L} examined per tick (cost bound)
  bool skip_needs_progress{true};  ///< skipping to M_j also needs psi_j's progress on M_j: its
                                   ///< area (eq. 8) or, without scale change, its image (see
                                   ///< navigator.cpp progress_reached); false = METHOD.md 6.3
  Real skip_scale_margin{0.05};    ///< area change psi_j -> psi_{j+1} that counts as a scale
                                   ///< change, and the image-distance tolerance [-]

  // Final servo (section 4).
  Real final_lambda{1};            ///< IBVS gain [1/s]
  Real final_threshold{1e-5};      ///< convergence: RMS of s - s* (normalized) below this [-]
  Count final_converged_ticks{5};  ///< ... for this many consecutive ticks
  FinalServoKind final_servo{FinalServoKind::ImageBased};  ///< GroundRobot needs dof ZAndYaw
  Real base_offset_m{0};           ///< GroundRobot: camera ahead of the wheel axis [m], >= 0
  Real final_k_bearing{3};         ///< GroundRobot: bearing gain k [1/s] (final_lambda = gamma)
  Real final_h_approach{1};        ///< GroundRobot: approach-direction weight h [-]
  Real final_ibvs_distance_m{0.02};///< GroundRobot: eq. (7) takes over (latched) below this
                                   ///< base distance to psi_N (d_plane units) [m]; 0: never
  // GroundRobot under image noise: the pose from cHn's decomposition (3 reference points)
  // jitters by centimetres a tick near the goal, and the polar law's angles, atan2 of that
  // vanishing vector, with it. So the pose is filtered in the goal frame G (fixed): predicted
  // by the last command (unicycle kinematics), then corrected by gain * innovation, the
  // innovation clamped (a gross error moves the estimate by at most gain * gate); see
  // control/ground_pose_filter.hpp.
  bool final_pose_all_points{true};   ///< refine the pose on every tracked point of M_{N-1}
                                      ///< (navigator.cpp refine_ground_pose)
  Real final_pose_gain{0.3};         ///< correction gain per tick, (0, 1]; 1: no filtering [-]
  Real final_pose_gate_m{0.02};      ///< position innovation clamp: max(this, estimated
                                     ///< distance) [m, d_plane units], > 0
  Real final_pose_gate_rad{0.05};    ///< heading innovation clamp [rad], > 0
  /// This many measurements in a row outside either gate restart the estimate from the
  /// measurement: the gate follows the estimate, so a wrong estimate (a wild first
  /// measurement on the other side of the goal) would otherwise shrink to the goal before it
  /// grows out to the measurements (~50 ticks from 33 m off), the law turning the robot in
  /// place meanwhile. [ticks], >= 0; 0: never.
  Count final_pose_reset_ticks{5};
  // Pose-based end of the ground servo: within final_position_tolerance_m of the goal the
  // robot only turns in place to the goal heading (the polar law's e_min), and it has
  // converged once the heading is within final_heading_tolerance_rad too (for
  // final_converged_ticks ticks); the image criterion (final_threshold) still applies.
  Real final_position_tolerance_m{0};     ///< [m, d_plane units], >= 0; 0: off
  Real final_heading_tolerance_rad{0.005};///< [rad], > 0
  /// The ground servo's visibility bound (ground_regulation.hpp heading_max): no turn that
  /// takes the heading further than this from psi_N's, so that psi_N's points stay in view
  /// (0.2 rad: about half the half field of view of a 640 px image at f = 800 px). Near the
  /// goal, under pixel noise, the polar law's bearing of a 1-3 cm offset swings by up to
  /// +-pi/2: without it 11 of exp3's 600 Monte Carlo runs turned until the set was lost.
  /// While it holds the heading the base closes its lateral offset along that heading.
  /// [rad], in [0, pi/2); 0: no bound.
  Real final_heading_max_rad{static_cast<Real>(0.2)};

  // Outlier rejection (issue 7): each tick the interest set's correspondences psi_{j+1} <->
  // current view go through RANSAC (homography, then fundamental matrix when the homography
  // leaves more than 10 % out; geometry/robust.hpp, seeded by the tick: deterministic); a
  // tracked point off the model is treated as not tracked (its position is transferred).
  bool reject_outliers{true};
  Real outlier_threshold_px{2};    ///< inlier: transfer error / Sampson distance below this
                                   ///< [px]; also how far off the tracked points' plane in
                                   ///< psi_j a point may be for the planar fallback to transfer it
  Count robust_iterations{20};     ///< RANSAC budget per model (stops at the first sample with
                                   ///< every point an inlier, else adaptively after 5) [1, 1000]

  // Continuity when the law changes (another interest set, the final servo, the ground servo's
  // switch to eq. 7): the jump between the last command and the next law's value is faded out
  // over this time with a C1 smooth step (Mansard, Remazeilles, Chaumette 2009). 0: off.
  Real transition_time_s{0.4};

  // Input supervision (issue 7): faults the frames themselves do not show.
  Real max_frame_gap_s{0.5};        ///< a frame more than this after the previous one is a
                                    ///< FrameGap fault (frames stopped or came late, or the clock
                                    ///< jumped): the resume rule follows. 0: off [s]
  Count frozen_frames_to_fault{5};  ///< this many frames in a row bit-identical to the one
                                    ///< before (ids and coordinates) while the command was above
                                    ///< 1 % of v_max or w_max: FrozenInput (a stuck camera or tracker; a real
                                    ///< camera's noise always changes some bit). 0: off
  // Track continuity: the tracked points cannot jump further than the command sent since the
  // last accepted frame explains (a tracker that re-associated its ids, frames of another
  // camera). A frame where more than track_jump_fraction of the points it shares with the last
  // accepted frame (at least kMinTrackJumpEvidence of them) moved by more than
  //   max_track_jump_px + max_image_speed_px_s * (time the command sent was not zero since then)
  // is a TrackJump fault; the last accepted frame stays the reference, so the fault holds
  // (the robot stopped: the allowance does not grow) until the points come back, rearm() (the
  // operator: the robot was moved on purpose) or load().
  // A frame of fewer than kMinTrackJumpEvidence points is not taken as the reference either.
  Real max_track_jump_px{30};       ///< jump allowed with a zero command (noise, a stopping base) [px]; 0: off
  Real max_image_speed_px_s{400};   ///< image speed a moving command can cause [px/s], >= 0
  Real track_jump_fraction{0.5};    ///< share of the shared points that must jump, (0, 1]

  // Velocity limits (METHOD.md 6.4), applied in this order: saturation, then rate limit.
  Real v_max{0.5};                 ///< |v| limit [m/s]
  Real w_max{0.5};                 ///< |omega| limit [rad/s]
  Real dv_max{0.1};                ///< max change of |v| per tick [m/s per tick]; <= 0: off
  Real dw_max{0.1};                ///< max change of |omega| per tick [rad/s per tick]; <= 0: off
};

enum class NavState : std::uint8_t {
  Unloaded = 0,   ///< no valid image path: velocity zero, step() refuses to move
  Navigating,     ///< qualitative law on the interest set
  FinalServo,     ///< classical IBVS towards psi_N
  Converged,      ///< final error below threshold: velocity zero, latched
  Fault,          ///< a fault: velocity zero; `fault` says why
};

enum class FaultReason : std::uint8_t {
  None = 0,
  PathNotLoaded,      ///< step() before a successful load()
  NonFiniteInput,     ///< a tracked coordinate or the time is NaN/Inf
  BadInput,           ///< count out of range, duplicated ids, time going backwards
  TooFewPoints,       ///< too few points of the interest set visible (this tick)
  SetLost,            ///< too few points for lost_ticks_to_fault consecutive ticks
  GeometryFailure,    ///< transfer / homography / decomposition failed
  LawFailure,         ///< the interaction matrix was singular or the law failed
  Resuming,           ///< good ticks after a fault, fewer than resume_good_ticks so far: v = 0
  FrameGap,           ///< more than max_frame_gap_s since the last frame (frames stopped or
                      ///< came late, or the clock jumped forward)
  FrozenInput,        ///< frozen_frames_to_fault frames in a row identical to the one before
                      ///< while the command was not zero (a stuck camera or tracker)
  OverrunStreak,      ///< reported by the executive (report_fault): ticks overran in a row
  Watchdog,           ///< reported by the HAL (report_fault): no input within its timeout
  TrackJump,          ///< most tracked points jumped away from the last accepted frame (wrong
                      ///< ids, another camera): held until they come back (max_track_jump_px)
};
/// The last value of FaultReason: decoders (the wire format's 4-bit field) check against it.
constexpr FaultReason kLastFaultReason = FaultReason::TrackJump;

constexpr const char* to_string(NavState s) {
  switch (s) {
    case NavState::Unloaded: return "unloaded";
    case NavState::Navigating: return "navigating";
    case NavState::FinalServo: return "final-servo";
    case NavState::Converged: return "converged";
    case NavState::Fault: return "fault";
  }
  return "unknown";
}
constexpr const char* to_string(FaultReason f) {
  switch (f) {
    case FaultReason::None: return "none";
    case FaultReason::PathNotLoaded: return "path not loaded";
    case FaultReason::NonFiniteInput: return "non-finite input";
    case FaultReason::BadInput: return "bad input";
    case FaultReason::TooFewPoints: return "too few points";
    case FaultReason::SetLost: return "interest set lost";
    case FaultReason::GeometryFailure: return "geometry failure";
    case FaultReason::LawFailure: return "control law failure";
    case FaultReason::Resuming: return "resuming after a fault";
    case FaultReason::FrameGap: return "frame gap";
    case FaultReason::FrozenInput: return "frozen input";
    case FaultReason::OverrunStreak: return "tick overrun streak";
    case FaultReason::Watchdog: return "input watchdog";
    case FaultReason::TrackJump: return "tracked points jumped";
  }
  return "unknown";
}

/// What one tick reports besides the velocity.
struct NavStatus {
  NavState state{NavState::Unloaded};
  FaultReason fault{FaultReason::PathNotLoaded};
  Status detail{Status::Ok};        ///< the failing core function's status, if any
  std::uint32_t tick{0};            ///< ticks since load()
  Count good_ticks{0};              ///< consecutive good ticks since the last fault (resume rule)
  Count rejected_count{0};          ///< tracked points of the interest set's image rejected as outliers
  Count interest_set{-1};           ///< i of the interest set M_i (-1: none)
  Count visible_count{0};           ///< points of M_i in view (tracked or transferred)
  Count tracked_count{0};           ///< points of M_i measured by the tracker this tick
  Count transferred_count{0};       ///< points of M_i predicted by transfer (not tracked)
  Real V_an{0}, V_s{0}, V_theta{0}; ///< objective values of the qualitative law
  Real final_error{0};              ///< RMS of s - s* in the final servo (normalized)
  Real final_distance{0};           ///< GroundRobot final servo: base distance to psi_N's [m]
  Real min_border_margin_px{0};     ///< min distance of M_i's points to the image border [px]
  bool set_changed{false};          ///< the interest set changed this tick
  /// GroundRobot final servo: restarts of the base pose estimate since load(), each after
  /// final_pose_reset_ticks measurements in a row outside its gate (the estimate, not the
  /// measurements, was wrong). Not counted: the fresh start after rearm().
  std::uint32_t final_pose_restarts{0};
  /// A further set was selected this tick, but its robust view had no geometry (RANSAC or the
  /// planar fallback's fit check took it away): the tick stayed on M_i (interest_set), and
  /// the selection runs again next tick.
  bool set_change_deferred{false};
  /// Ticks with set_change_deferred since load().
  std::uint32_t deferred_set_changes{0};
  /// GroundRobot final servo, since load(): ticks whose decomposition had no valid candidate,
  /// measured instead by the fit on all the tracked points (final_pose_all_points) started
  /// from the last tick's pose, where they used to be GeometryFailure ticks.
  std::uint32_t final_pose_refits{0};
};

struct NavOutput {
  Vec6 v{Vec6::Zero()};  ///< camera velocity (vx vy vz [m/s], wx wy wz [rad/s]), camera frame
  NavStatus status{};
};

/// A path point the tracker does not follow, predicted inside the current view by the transfer
/// (eq. 4): where a tracker should start following it. The paper's step 2: the transfer tells
/// which further points come into the camera's field of view, so a tracker that knows only the
/// points it was started on (psi_0's) picks up the later images' points from these.
struct PredictedPoint {
  PointId id{kInvalidPointId};
  float u{0};             ///< pixel column in the current view (inside the image)
  float v{0};             ///< pixel row
  std::int16_t set{-1};   ///< the set M_j whose transfer placed it
  /// true: the transfer with parallax (eq. 4, 8 or more tracked correspondences), exact up to
  /// the tracking noise; false: the planar fallback (beta = 0, fewer correspondences). That
  /// transfers only the points the key images place on the plane of the tracked points (within
  /// outlier_threshold_px in psi_j); its error grows with the current view's distance to
  /// psi_{j+1} against the key images' baseline: a tracker may search wider.
  bool parallax{false};
};

/// Room for the predictions of one tick: two sets' worth (the interest set and the next one
/// seen, the points a tracker needs next). More are counted (Predictions::dropped), not kept.
constexpr Count kMaxPredictedPoints = 2 * kMaxPointsPerSet;

/// The predictions of the last step() (Navigator::predictions()).
struct Predictions {
  const PredictedPoint* points{nullptr};
  Count count{0};    ///< entries of points[0, count)
  Count dropped{0};  ///< predicted inside the image but beyond kMaxPredictedPoints this tick
};

namespace detail {
/// The smallest power of two >= n (n >= 1): the size of the navigator's id table.
constexpr Count power_of_two_at_least(Count n) {
  Count s = 1;
  while (s < n) s *= 2;
  return s;
}
}  // namespace detail

/// The verdict of check_params(): the first parameter outside its range (the field's name in
/// NavigatorParams, as the scenario and image-path files spell it, and the rule it breaks, e.g.
/// "must be > 0"), or field == nullptr when every one is valid. Static strings.
struct ParamsCheck {
  const char* field{nullptr};
  const char* rule{nullptr};
  bool ok() const { return field == nullptr; }
};

/// The ranges Navigator::load() enforces, in field order: every real finite, then each
/// field's own range (documented on the field). load() refuses exactly what this rejects.
ParamsCheck check_params(const NavigatorParams& p);

class Navigator {
 public:
  /// Validates params and path (validate_image_path) and resets the state. The path must
  /// outlive the navigator and must not change while loaded (it is not copied; the structure
  /// of its key images is cached per set). On failure the navigator stays Unloaded.
  /// Returns InvalidArgument (bad parameter or null path) or the path's validation status.
  Status load(const ImagePath* path, const NavigatorParams& params);

  /// One tick. `t` is the tick time [s] (monotonic, passed in by the executive).
  /// Never fails silently: the status says what happened; on any fault v is exactly zero.
  NavOutput step(const TrackedFrame& frame, Real t);

  const NavStatus& status() const { return last_.status; }
  /// The output of the last step() or report_fault().
  const NavOutput& last_output() const { return last_; }

  /// A fault detected outside the navigator: FaultReason::OverrunStreak (the executive) or
  /// FaultReason::Watchdog (the HAL's input timeout or a watchdog). The navigator enters the
  /// safe state at once (last_output(): zero velocity, state Fault, that reason) and the next
  /// steps follow the resume rule, as after its own faults. Not a tick (status.tick unchanged).
  /// Unloaded or Converged: the velocity is zero already, nothing changes (the motion is over,
  /// or never began). Returns Ok, or InvalidArgument (nothing changed) for any other reason.
  Status report_fault(FaultReason reason);

  /// The operator's re-arm, in place, of a fault that would otherwise hold until load():
  ///   - SetLost (latched after lost_ticks_to_fault lost ticks): the latch is lifted and the
  ///     lost ticks count anew, so the interest set must be seen again within that many ticks;
  ///   - TrackJump held (the frames keep jumping from the last accepted one: the robot was
  ///     moved while stopped, or the camera was swapped).
  /// Either way the track continuity reference is dropped (the robot may have been moved to
  /// where the set is seen again): the next frame of >= kMinTrackJumpEvidence points becomes
  /// the reference, judged by the geometry alone, and the GroundRobot servo's pose estimate
  /// is dropped (the next measurement starts it). The interest set, the final-servo state and the caches
  /// are kept (a re-load would restart at M_0 and lose the way along the path). Not a tick:
  /// last_output() stays zero until the next step(), and the motion restarts only by the
  /// resume rule (resume_good_ticks good ticks in a row, then from zero, rate-limited).
  /// Whoever sends it vouches for the view: after a TrackJump, tracks of wrong ids that keep
  /// their geometry would be followed.
  /// Returns Ok (something was lifted), or InvalidArgument (nothing changed: unloaded,
  /// converged, or neither fault held).
  Status rearm();
  /// The path points the last step() predicted inside the image without a track: every set
  /// it viewed (the look-ahead sets of the selection, then the interest set), each id once,
  /// the interest set's position winning (its view is the one cleared of wrong tracks, where
  /// a rejected track's point is predicted too). In the order first found; valid until the
  /// next step(), load() or fault. Empty when every point seen was tracked (nothing to
  /// transfer), and after any fault (no geometry to trust): a tracker acquires from here.
  Predictions predictions() const { return Predictions{predicted_, predicted_count_, predicted_dropped_}; }
  /// The parameters of the last successful load (defaults before).
  const NavigatorParams& params() const { return params_; }

 private:
  /// M_j seen from the current camera: every point of the set with its position in the
  /// current view (tracked, or transferred from psi_{j+1}) and in psi_{j+1}.
  struct SetView {
    Count set{-1};
    Count n{0};                        ///< points of M_j with a known current position
    Vec2 x[kMaxPointsPerSet];          ///< current view, normalized
    Vec2 x_next[kMaxPointsPerSet];     ///< psi_{j+1}, normalized
    Vec2 x_prev[kMaxPointsPerSet];     ///< psi_j, normalized
    Real rho[kMaxPointsPerSet];        ///< depth ratio Z_current / d_{j+1} (eq. 6)
    Count n_tracked{0};                ///< of n, measured by the tracker
    Count n_transferred{0};            ///< of n, predicted by transfer (eq. 4)
    Count n_inside{0};                 ///< of n, inside the image
    Count set_size{0};                 ///< |M_j|
    bool has_geometry{false};          ///< structure current <- psi_{j+1} estimated
    bool general{false};               ///< ... with parallax (eq. 4), else planar DLT
    Mat3 cHn{Mat3::Zero()};            ///< (virtual) plane homography psi_{j+1} -> current
    Vec3 c_c{Vec3::Zero()};            ///< epipole in the current view (general case)
    Count ref_ids[4]{-1, -1, -1, -1};  ///< reference points (general case)
    Count ref_count{0};                ///< 4 (general) or 0
    Count ref_pos[4]{-1, -1, -1, -1};  ///< index of each reference point in x / x_next
    Real min_margin_px{0};             ///< min distance of the n points to the border [px]
    bool tracked[kMaxPointsPerSet]{};  ///< x[k] measured (else transferred)
    Mat3 pHn{Mat3::Zero()};            ///< general case: the same plane's homography psi_{j+1} -> psi_j
  };

  /// What the key images of M_j give, constant while the path is loaded, so computed once per
  /// set (and per choice of reference points) instead of every tick: where each point of the
  /// set is in psi_{j+1} and psi_j, and for the reference points ref_ids the affine structure
  /// psi_{j+1} -> psi_j (its plane homography pHn) with the parallax beta of every point of
  /// the set (eq. 3).
  struct KeyStructure {
    Count set{-1};                          ///< -1: empty slot
    std::int16_t next_idx[kMaxPointsPerSet]{};  ///< index of the set's k-th point in psi_{j+1}
    std::int16_t prev_idx[kMaxPointsPerSet]{};  ///< ... in psi_j
    PointId ref_ids[4]{-1, -1, -1, -1};     ///< the reference points of pHn and beta
    bool has_refs{false};                   ///< pHn, beta and status computed for ref_ids
    /// The 8-point estimate psi_{j+1} -> psi_j on the set's points: it does not depend on the
    /// reference points, so other ones (a set change) only redo the plane, X0 and the betas.
    ConditionedFundamental pFn{};
    Status pFn_status{Status::Degenerate};
    bool has_pFn{false};
    Status status{Status::Degenerate};      ///< Ok: pHn and every beta valid
    Mat3 pHn{Mat3::Zero()};
    Real beta[kMaxPointsPerSet]{};          ///< eq. (3), index-aligned with the set's ids
    std::uint64_t last_used{0};             ///< for the replacement (least recently used)
  };
  static_assert(kMaxPointsPerImage <= 32767, "KeyStructure indexes points with int16");
  /// Slots of the cache: the interest set and the look-ahead sets of one tick
  /// (selection_lookahead 3 by default). More look-ahead sets work, recomputing.
  static constexpr Count kKeyStructureSlots = 4;

  Status compute_set_view(const TrackedFrame& frame, Count j, SetView& view, bool robust);
  /// The cache slot of M_j (its point indices filled on a miss).
  KeyStructure& key_slot(Count j);
  /// pHn and the betas of `key` for these reference points (indices in the set's ids),
  /// computed when they differ from the cached ones, from x_next (psi_{j+1}) and x_prev
  /// (psi_j) in set order. Returns their status.
  Status key_structure(KeyStructure& key, const Count ref_set[4], const Vec2* x_next, const Vec2* x_prev);
  Count reject_outliers(Count m, Count j, const ConditionedFundamental* all_points_fit);
  Status estimate_motion(SetView& view, Vec3& thetau);
  /// A robust view the interest set can be servoed on: computed, enough points in view, and
  /// a geometry (else the set is as good as lost, and a set change waits).
  bool servoable(Status view_status, const SetView& view) const {
    return view_status == Status::Ok && view.n_inside >= params_.min_visible_points && view.has_geometry;
  }
  Status refine_ground_pose(const SetView& view, Mat3& cRn, Vec3& ctn_over_d) const;
  NavOutput fault(FaultReason reason, Status detail);
  Vec6 limit(const Vec6& v);
  Vec6 with_transition(const Vec6& v_law, bool switched, Real t);
  /// Index in the current frame of the tracked point `id`, or -1 (the id table below).
  Count find_tracked(PointId id) const;

  const ImagePath* path_{nullptr};
  NavigatorParams params_{};
  NavOutput last_{};
  Vec6 v_prev_{Vec6::Zero()};
  Real last_t_{0};
  bool has_last_t_{false};
  Count interest_set_{0};
  Count lost_ticks_{0};
  Count converged_ticks_{0};
  bool final_servo_{false};
  bool advance_pending_{false};   ///< all constraints of M_i satisfied last tick
  std::uint32_t deferred_set_changes_{0};  ///< NavStatus::deferred_set_changes
  bool set_lost_latched_{false};
  Vec3 normal_prior_{0, 0, 1};
  bool has_normal_prior_{false};
  Count prior_set_{-1};
  Mat3 cRn_{Mat3::Identity()};     ///< last estimate_motion: rotation psi_{i+1} -> current
  Vec3 ctn_over_d_{Vec3::Zero()};  ///< ... and translation / d_{i+1}, current frame
  bool ground_backward_{false};    ///< GroundRobot final servo: backing up to the goal
  bool resuming_{false};           ///< a fault happened: the resume rule holds v at zero
  bool ground_switch_pending_{false};  ///< the polar law handed over to eq. (7) last tick
  bool transition_{false};         ///< fading out transition_offset_ (continuity at a switch)
  Vec6 transition_offset_{Vec6::Zero()};
  Real transition_t0_{0};
  bool ground_ibvs_{false};        ///< GroundRobot final servo: near the goal, eq. (7) finishes
  control::GroundPoseFilter ground_filter_{};  ///< GroundRobot: the base pose in G, filtered
  Real ground_t_prev_{0};             ///< time of the last filter update [s]
  Mat3 ground_cRn_{Mat3::Identity()};  ///< GroundRobot: the last tick's pose measurement (cRn, ...
  Vec3 ground_ctn_over_d_{Vec3::Zero()};  ///< ... ctn / d), the start of a refit without decomposition
  bool has_ground_pose_{false};
  std::uint32_t final_pose_refits_{0};  ///< NavStatus::final_pose_refits
  std::uint64_t frame_hash_{0};    ///< hash of the last frame's ids and coordinate bits
  bool has_frame_hash_{false};
  Count frozen_frames_{0};         ///< consecutive frames equal to the one before, while moving
  bool frozen_latched_{false};     ///< FrozenInput raised: held until the frame changes
  /// Track continuity (max_track_jump_px): the last accepted frame's points, as float (a
  /// threshold of pixels; 12 bytes a point where a TrackedPoint takes 24: RAM on the M7).
  struct TrackRef {
    PointId id;
    float x;
    float y;
  };
  TrackRef track_ref_[kMaxTrackedPoints]{};
  Count track_ref_count_{0};
  Real track_motion_s_{0};         ///< time the command sent was not zero since that frame [s]
  bool track_jump_held_{false};    ///< the last frame judged was a TrackJump (rearm() lifts it)
  Vec6 v_sent_{Vec6::Zero()};      ///< what the last step() returned (report_fault leaves it)
  /// Fewer shared points than this: no verdict (the geometry judges the frame).
  static constexpr Count kMinTrackJumpEvidence = 8;
  /// The step's work; step() records what it sent.
  NavOutput step_once(const TrackedFrame& frame, Real t);
  /// True when `frame` (indexed in the id table) jumped away from track_ref_.
  bool tracks_jumped(const TrackedFrame& frame) const;
  /// predictions(): filled by compute_set_view, cleared by each step and fault.
  PredictedPoint predicted_[kMaxPredictedPoints]{};
  Count predicted_count_{0};
  Count predicted_dropped_{0};
  /// Records (or, from a later set view, moves) the prediction of `id` at pixel xp.
  void record_prediction(PointId id, const Vec2& xp, Count set, bool parallax);
  bool fit_key_plane(const PointSet& set, Count ns, AffineStructure& pSn);
  bool fit_plane(const Vec2* a, const Vec2* b, Count n, AffineStructure& bSa) const;
  /// x_prev within outlier_threshold_px of pSn's image of x_next (pSn planar: beta = 0).
  bool on_plane(const AffineStructure& pSn, const Vec2& x_next, const Vec2& x_prev) const;
  // Working memory (members, not stack: the M7 stack budget is 16 KiB).
  SetView view_{};
  SetView candidate_{};
  Vec2 corr_a_[kMaxPointsPerImage];   ///< psi_{j+1} side of the current correspondences
  Vec2 corr_c_[kMaxPointsPerImage];   ///< current side
  PointId corr_id_[kMaxPointsPerImage]{};
  Count corr_t_[kMaxPointsPerImage]{};  ///< frame index of each correspondence
  std::uint8_t rejected_[kMaxTrackedPoints]{};  ///< frame points rejected as outliers (this view)
  Count rejected_count_{0};
  geometry::RobustWorkspace<kMaxPointsPerImage> robust_ws_;
  /// The 8-point estimate on corr_*[0, m) of this view: RANSAC's refit on exactly the kept
  /// correspondences (reject_outliers), or fitted once in compute_set_view; the reference
  /// choice and the affine structure share it.
  ConditionedFundamental corr_cf_{};
  bool has_corr_cf_{false};
  /// The last selection view's (robust = false) 8-point estimate on all its m correspondences,
  /// this tick's frame: set j's robust view fits the same m points first (RANSAC's
  /// all_points_first), so at a set change it takes this one (RobustParams::all_points_fit).
  /// -1: none this tick (cleared with the frame's id table).
  ConditionedFundamental selection_cf_{};
  Count selection_cf_set_{-1};
  Count selection_cf_count_{0};
  Vec2 set_prev_[kMaxPointsPerSet];   ///< M_j in psi_j
  Vec2 sub_a_[kMaxPointsPerSet];
  Vec2 sub_c_[kMaxPointsPerSet];
  PointId sub_id_[kMaxPointsPerSet]{};
  KeyStructure key_cache_[kKeyStructureSlots]{};
  std::uint64_t key_clock_{0};
  /// Sticky reference points of each set (the virtual plane stays the same while its 4
  /// points stay tracked), for the interest set and the look-ahead sets alike.
  PointId set_ref_ids_[kMaxPathImages][4]{};
  /// 4, or 0: choose them afresh. A fixed-size member array, zero-initialized with the Navigator
  /// (wherever the caller places it: static storage on the firmware), not an allocation.
  Count set_ref_count_[kMaxPathImages]{};
  Count homography_probe_set_{-1};  ///< the set whose last RANSAC chose F over a homography of < 60 %, or -1
  /// The fundamental matrix current <- psi_{j+1} that rejected set j's outliers last tick
  /// (normalized coordinates): the next tick's RANSAC prior (RobustParams::prior) on that set.
  Mat3 fundamental_prior_{Mat3::Zero()};
  Count fundamental_prior_set_{-1};  ///< j, or -1: none
  /// RANSAC samples of the homography on that set (reject_outliers).
  static constexpr Count kHomographyProbeSamples = 10;
  /// The frame's ids, an open-addressing table (linear probing) rebuilt every tick: find_tracked
  /// takes one or two probes where a bisection of the sorted ids took ~8 data-dependent steps
  /// (~1500 look-ups a tick at 64 points). Twice the capacity at least: the load stays <= 1/2.
  static constexpr Count kIdSlots = detail::power_of_two_at_least(2 * kMaxTrackedPoints);
  static_assert(kMaxTrackedPoints <= 32767, "the id table indexes the frame with int16");
  /// Inserts (id, frame index k); false when the id is already there (a duplicate).
  bool index_id(PointId id, Count k);
  PointId id_key_[kIdSlots]{};     ///< the id in a slot (meaningful where id_at_ >= 0)
  std::int16_t id_at_[kIdSlots]{}; ///< its index in the frame, -1: empty slot
};

}  // namespace vmnav
