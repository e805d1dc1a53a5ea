// The navigator: METHOD.md 1.4, one step() per camera tick. See navigator.hpp for the contract.
#include "vmnav/core/nav/navigator.hpp"

#include <cmath>
#include <cstring>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "vmnav/core/control/ground_regulation.hpp"
#include "vmnav/core/control/ibvs.hpp"
#include "vmnav/core/control/moments.hpp"
#include "vmnav/core/control/qualitative_law.hpp"
#include "vmnav/core/geometry/decomposition.hpp"
#include "vmnav/core/geometry/rotation.hpp"
#include "vmnav/core/geometry/transfer.hpp"
#include "vmnav/core/math/elementary.hpp"
#include "vmnav/core/math/random.hpp"

namespace vmnav {

ParamsCheck check_params(const NavigatorParams& p) {
  struct RealField {
    const char* name;
    Real value;
  };
  const RealField reals[] = {
      {"lambda", p.lambda}, {"p", p.p}, {"alpha_px", p.alpha_px}, {"k", p.k}, {"p_theta", p.p_theta},
      {"z_star", p.z_star}, {"d_plane", p.d_plane}, {"select_fraction", p.select_fraction},
      {"satisfied_tolerance", p.satisfied_tolerance}, {"skip_scale_margin", p.skip_scale_margin},
      {"final_lambda", p.final_lambda}, {"final_threshold", p.final_threshold},
      {"base_offset_m", p.base_offset_m}, {"final_k_bearing", p.final_k_bearing},
      {"final_h_approach", p.final_h_approach}, {"final_ibvs_distance_m", p.final_ibvs_distance_m},
      {"final_pose_gain", p.final_pose_gain}, {"final_pose_gate_m", p.final_pose_gate_m},
      {"final_pose_gate_rad", p.final_pose_gate_rad},
      {"final_position_tolerance_m", p.final_position_tolerance_m},
      {"final_heading_tolerance_rad", p.final_heading_tolerance_rad},
      {"final_heading_max_rad", p.final_heading_max_rad},
      {"outlier_threshold_px", p.outlier_threshold_px}, {"transition_time_s", p.transition_time_s},
      {"max_frame_gap_s", p.max_frame_gap_s}, {"max_track_jump_px", p.max_track_jump_px},
      {"max_image_speed_px_s", p.max_image_speed_px_s}, {"track_jump_fraction", p.track_jump_fraction},
      {"v_max", p.v_max}, {"w_max", p.w_max}, {"dv_max", p.dv_max}, {"dw_max", p.dw_max}};
  for (const RealField& r : reals)
    if (!is_finite(r.value)) return {r.name, "must be finite"};
  struct Rule {
    bool holds;
    const char* field;
    const char* rule;
  };
  const Rule rules[] = {
      {p.lambda > 0, "lambda", "must be > 0"},
      {p.p > 0 && p.p < 1, "p", "must be in (0, 1)"},
      {p.alpha_px >= 0, "alpha_px", "must be >= 0"},
      {p.k > 0, "k", "must be > 0"},
      {p.p_theta > 0, "p_theta", "must be > 0"},
      {p.z_star > 0, "z_star", "must be > 0"},
      {p.d_plane > 0, "d_plane", "must be > 0"},
      {p.select_fraction > 0 && p.select_fraction <= 1, "select_fraction", "must be in (0, 1]"},
      {p.satisfied_tolerance >= 0 && p.satisfied_tolerance < 1, "satisfied_tolerance", "must be in [0, 1)"},
      {p.min_visible_points >= 4 && p.min_visible_points <= kMaxPointsPerSet, "min_visible_points",
       "must be in [4, kMaxPointsPerSet] (4: a homography's points)"},
      {p.lost_ticks_to_fault >= 1, "lost_ticks_to_fault", "must be >= 1"},
      {p.resume_good_ticks >= 1, "resume_good_ticks", "must be >= 1"},
      {p.selection_lookahead >= 0 && p.selection_lookahead < kMaxPathImages, "selection_lookahead",
       "must be in [0, kMaxPathImages - 1]"},
      {p.skip_scale_margin >= 0, "skip_scale_margin", "must be >= 0"},
      {p.final_lambda > 0, "final_lambda", "must be > 0"},
      {p.final_threshold > 0, "final_threshold", "must be > 0"},
      {p.final_converged_ticks >= 1, "final_converged_ticks", "must be >= 1"},
      {p.final_servo == FinalServoKind::ImageBased ||
           (p.final_servo == FinalServoKind::GroundRobot && p.dof == DofSelection::ZAndYaw),
       "final_servo", "ground_robot needs dof z_and_yaw"},
      {p.base_offset_m >= 0, "base_offset_m", "must be >= 0"},
      {p.final_k_bearing > 0, "final_k_bearing", "must be > 0"},
      {p.final_h_approach > 0, "final_h_approach", "must be > 0"},
      {p.final_ibvs_distance_m >= 0, "final_ibvs_distance_m", "must be >= 0"},
      {p.final_pose_gain > 0 && p.final_pose_gain <= 1, "final_pose_gain", "must be in (0, 1]"},
      {p.final_pose_gate_m > 0, "final_pose_gate_m", "must be > 0"},
      {p.final_pose_gate_rad > 0, "final_pose_gate_rad", "must be > 0"},
      {p.final_pose_reset_ticks >= 0, "final_pose_reset_ticks", "must be >= 0 (0: never)"},
      {p.final_position_tolerance_m >= 0, "final_position_tolerance_m", "must be >= 0 (0: off)"},
      {p.final_heading_tolerance_rad > 0, "final_heading_tolerance_rad", "must be > 0"},
      {p.final_heading_max_rad >= 0 && p.final_heading_max_rad < math::kHalfPi, "final_heading_max_rad",
       "must be in [0, pi/2) (0: off)"},
      {p.outlier_threshold_px > 0, "outlier_threshold_px", "must be > 0"},
      {p.robust_iterations >= 1 && p.robust_iterations <= 1000, "robust_iterations", "must be in [1, 1000]"},
      {p.transition_time_s >= 0, "transition_time_s", "must be >= 0"},
      {p.max_frame_gap_s >= 0, "max_frame_gap_s", "must be >= 0 (0: off)"},
      {p.frozen_frames_to_fault >= 0, "frozen_frames_to_fault", "must be >= 0 (0: off)"},
      {p.max_track_jump_px >= 0, "max_track_jump_px", "must be >= 0 (0: off)"},
      {p.max_image_speed_px_s >= 0, "max_image_speed_px_s", "must be >= 0"},
      {p.track_jump_fraction > 0 && p.track_jump_fraction <= 1, "track_jump_fraction", "must be in (0, 1]"},
      {p.v_max > 0, "v_max", "must be > 0"},
      {p.w_max > 0, "w_max", "must be > 0"},
  };
  for (const Rule& r : rules)
    if (!r.holds) return {r.field, r.rule};
  return {};
}

namespace {

control::QualitativeLawParams law_params(const NavigatorParams& p, const Intrinsics& K) {
  control::QualitativeLawParams q;
  q.lambda = p.lambda;
  q.p = p.p;
  q.alpha = p.alpha_px / K.fx;  // the law works in normalized coordinates
  q.k = p.k;
  q.p_theta = p.p_theta;
  q.use_eps = p.use_eps;
  q.Z_star = p.z_star;
  q.d_next = p.d_plane;
  q.row_weighting = p.weight_rows;
  q.dof = p.dof;
  q.v_max = p.v_max;
  q.w_max = p.w_max;
  q.tolerance = p.satisfied_tolerance;
  return q;
}

control::IbvsParams ibvs_params(const NavigatorParams& p) {
  control::IbvsParams q;
  q.lambda = p.final_lambda;
  q.dof = p.dof;
  q.interaction = control::InteractionMatrixType::Current;
  q.default_depth = p.d_plane;
  q.v_max = p.v_max;
  q.w_max = p.w_max;
  q.convergence_threshold = p.final_threshold;
  return q;
}

control::GroundPoseFilterParams ground_filter_params(const NavigatorParams& p) {
  control::GroundPoseFilterParams q;
  q.gain = p.final_pose_gain;
  q.gate_m = p.final_pose_gate_m;
  q.gate_rad = p.final_pose_gate_rad;
  q.reset_ticks = p.final_pose_reset_ticks;
  return q;
}

control::GroundRegulationParams ground_params(const NavigatorParams& p) {
  control::GroundRegulationParams q;
  q.gamma = p.final_lambda;
  q.k = p.final_k_bearing;
  q.h = p.final_h_approach;
  q.v_max = p.v_max;
  q.w_max = p.w_max;
  // Within the position tolerance the law only turns in place (ground_regulation.hpp e_min).
  q.e_min = p.final_position_tolerance_m > q.e_min ? p.final_position_tolerance_m : q.e_min;
  q.heading_max = p.final_heading_max_rad;
  return q;
}

// RMS over the n points of |s - s*| (normalized), the final servo's convergence measure.
Real rms_error(const Vec2* s, const Vec2* s_star, Count n) {
  Real sum = 0;
  for (Count k = 0; k < n; ++k) sum += (s[k] - s_star[k]).squaredNorm();
  return n > 0 ? std::sqrt(sum / static_cast<Real>(n)) : 0;
}

// Has the camera made psi_j's progress on M_j (METHOD.md 6.3, amended)? When the scene stays
// in view (an object, a corridor) far sets are "visible" long before the robot is near them;
// skipping to M_j on visibility alone made the robot jump to the last set within 5 ticks and
// run the final servo from the start. So a skip also needs: when M_j's area (eq. 8, same
// points) changes by more than `margin` from psi_j to psi_{j+1}, the current area has passed
// psi_j's in that direction; otherwise (rising, turning, sideways) the current image of M_j is
// no further from psi_{j+1}'s than psi_j's is (RMS, within 1 + margin). Undecidable
// (degenerate moments): no.
bool progress_reached(const Vec2* x, const Vec2* x_prev, const Vec2* x_next, Count n, Real margin) {
  Real a_c = 0;
  Real a_prev = 0;
  Real a_next = 0;
  if (control::compute_area(x, n, a_c) != Status::Ok || control::compute_area(x_prev, n, a_prev) != Status::Ok ||
      control::compute_area(x_next, n, a_next) != Status::Ok)
    return false;
  if (a_next > a_prev * (1 + margin)) return a_c >= a_prev;  // approaching M_j
  if (a_next < a_prev * (1 - margin)) return a_c <= a_prev;  // moving away from M_j
  // No scale change (rising, turning, sideways): the image of M_j must be no further from psi_{j+1}'s than psi_j's is.
  Real d_next = 0;
  Real d_key = 0;
  for (Count k = 0; k < n; ++k) {
    d_next += (x[k] - x_next[k]).squaredNorm();
    d_key += (x_prev[k] - x_next[k]).squaredNorm();
  }
  return d_next <= d_key * (1 + margin) * (1 + margin);
}

// Of the candidates with every point in front of both cameras, the one that best fits a motion
// model: `score(R, t)` (larger is better). A pure rotation has one candidate, taken as is.
// Statuses: those of homography_candidates; NoValidSolution (no visible candidate).
template <typename Score>
Status select_candidate(const Mat3& cHn, const Vec2* xn, const Vec2* xc, Count n, Score score,
                        geometry::HomographyDecomposition& out) {
  out = geometry::HomographyDecomposition{};
  geometry::HomographyCandidates cands;
  const Status s = geometry::homography_candidates(cHn, xn, xc, n, cands);
  if (s != Status::Ok) return s;
  Count best = -1;
  Real best_score = 0;
  for (Count k = 0; k < cands.count; ++k) {
    if (!cands.visible[k] && cands.count > 1) continue;
    const Real sk = score(cands.solution[k].bRa, cands.solution[k].bta_over_d);
    if (best < 0 || sk > best_score) {
      best = k;
      best_score = sk;
    }
  }
  if (best < 0) return Status::NoValidSolution;
  out = cands.solution[best];
  return Status::Ok;
}

// A count that stops at its maximum instead of wrapping to 0.
void saturating_increment(std::uint32_t& n) {
  if (n != UINT32_MAX) ++n;
}

// A ground motion: rotation about the camera's y axis only, translation with no y component.
Real planar_motion_score(const Mat3& R, const Vec3& t) {
  const Real tn = t.norm();
  return -(std::fabs(R(0, 1)) + std::fabs(R(1, 0)) + std::fabs(R(1, 2)) + std::fabs(R(2, 1)) +
           (tn > 0 ? std::fabs(t.y()) / tn : 0));
}

bool inside_image(const ImagePath& path, const Vec2& xn, Real& margin_px) {
  const Vec2 xp = path.K.to_pixel(xn);
  const Real mu = xp.x() < path.width - xp.x() ? xp.x() : path.width - xp.x();
  const Real mv = xp.y() < path.height - xp.y() ? xp.y() : path.height - xp.y();
  margin_px = mu < mv ? mu : mv;
  return margin_px >= 0;
}

// Clamps the change of a 3-vector to max_step (Euclidean norm); max_step <= 0: no limit.
Eigen::Matrix<Real, 3, 1> rate_limit3(const Vec3& target, const Vec3& prev, Real max_step) {
  if (!(max_step > 0)) return target;
  const Vec3 d = target - prev;
  const Real n = d.norm();
  if (n <= max_step) return target;
  return prev + d * (max_step / n);
}

// Scales a 3-vector down to norm max_norm if it is longer (direction kept).
Vec3 saturate3(const Vec3& v, Real max_norm) {
  const Real n = v.norm();
  return n > max_norm ? Vec3(v * (max_norm / n)) : v;
}

// The last command should visibly move the camera: above 1 % of a limit (a smaller one may
// not move the robot at all: sub-LSB on the wire, a motor's deadband, the last millimetres).
bool commands_motion(const Vec6& v, const NavigatorParams& p) {
  return v.head<3>().norm() > static_cast<Real>(0.01) * p.v_max ||
         v.tail<3>().norm() > static_cast<Real>(0.01) * p.w_max;
}

// FNV-style chain through mix64 over the frame's count, ids and coordinate bit patterns
// (integer arithmetic: the same on every target).
std::uint64_t frame_hash(const TrackedFrame& frame) {
  static_assert(sizeof(Real) == sizeof(std::uint64_t), "the hash reads a coordinate's 64 bits");
  std::uint64_t h = math::mix64(static_cast<std::uint64_t>(frame.count));
  for (Count k = 0; k < frame.count; ++k) {
    std::uint64_t u = 0;
    std::uint64_t w = 0;
    std::memcpy(&u, &frame.points[k].xp.x(), sizeof u);
    std::memcpy(&w, &frame.points[k].xp.y(), sizeof w);
    h = math::mix64(h ^ static_cast<std::uint64_t>(static_cast<std::uint32_t>(frame.points[k].id)));
    h = math::mix64(h ^ u);
    h = math::mix64(h ^ w);
  }
  return h;
}

}  // namespace

Status Navigator::load(const ImagePath* path, const NavigatorParams& params) {
  path_ = nullptr;
  last_ = NavOutput{};
  predicted_count_ = predicted_dropped_ = 0;
  v_prev_ = Vec6::Zero();
  has_last_t_ = false;
  interest_set_ = 0;
  lost_ticks_ = 0;
  converged_ticks_ = 0;
  final_servo_ = false;
  advance_pending_ = false;
  deferred_set_changes_ = 0;
  set_lost_latched_ = false;
  has_normal_prior_ = false;
  prior_set_ = -1;
  cRn_ = Mat3::Identity();
  ctn_over_d_ = Vec3::Zero();
  ground_backward_ = false;
  ground_ibvs_ = false;
  ground_filter_.reset();
  ground_t_prev_ = 0;
  has_ground_pose_ = false;
  final_pose_refits_ = 0;
  resuming_ = false;
  transition_ = false;
  ground_switch_pending_ = false;
  frame_hash_ = 0;
  has_frame_hash_ = false;
  frozen_frames_ = 0;
  frozen_latched_ = false;
  track_ref_count_ = 0;
  track_motion_s_ = 0;
  track_jump_held_ = false;
  v_sent_ = Vec6::Zero();
  // compute_set_view() writes every field of a view before step() reads it: marking it empty
  // is enough (assigning SetView{} made a 3.6 kB temporary on the stack).
  view_.set = -1;
  view_.n = 0;
  view_.has_geometry = false;
  // Another path: nothing cached. An empty slot (set -1) is refilled before it is read, and
  // has_refs / has_pFn false make its structure recomputed.
  for (KeyStructure& e : key_cache_) {
    e.set = -1;
    e.has_refs = false;
    e.has_pFn = false;
    e.last_used = 0;
  }
  key_clock_ = 0;
  for (Count q = 0; q < kMaxPathImages; ++q) set_ref_count_[q] = 0;
  homography_probe_set_ = -1;
  fundamental_prior_set_ = -1;
  if (path == nullptr || !check_params(params).ok()) return Status::InvalidArgument;
  const Status s = validate_image_path(*path);
  if (s != Status::Ok) return s;
  path_ = path;
  params_ = params;
  last_.status.state = NavState::Navigating;
  last_.status.fault = FaultReason::None;
  last_.status.interest_set = 0;
  return Status::Ok;
}

namespace {
// Fibonacci hashing of an id onto [0, slots) (slots a power of two): integer arithmetic only.
std::uint32_t id_hash(PointId id, Count slots) {
  return (static_cast<std::uint32_t>(id) * 2654435769u) & static_cast<std::uint32_t>(slots - 1);
}
}  // namespace

bool Navigator::index_id(PointId id, Count k) {
  std::uint32_t s = id_hash(id, kIdSlots);
  for (Count probe = 0; probe < kIdSlots; ++probe) {  // bounded; the table is never full
    if (id_at_[s] < 0) {
      id_key_[s] = id;
      id_at_[s] = static_cast<std::int16_t>(k);
      return true;
    }
    if (id_key_[s] == id) return false;
    s = (s + 1) & static_cast<std::uint32_t>(kIdSlots - 1);
  }
  return false;
}

Count Navigator::find_tracked(PointId id) const {
  std::uint32_t s = id_hash(id, kIdSlots);
  for (Count probe = 0; probe < kIdSlots; ++probe) {  // an empty slot ends the chain (load <= 1/2)
    const Count k = id_at_[s];
    if (k < 0) return -1;
    if (id_key_[s] == id) return rejected_[k] == 0 ? k : -1;
    s = (s + 1) & static_cast<std::uint32_t>(kIdSlots - 1);
  }
  return -1;
}

// RANSAC over the m correspondences corr_a_ <-> corr_c_ of psi_{j+1}: flags the outliers in
// rejected_ and compacts the correspondences to the inliers. Nothing is rejected unless a
// model explains a clear majority (>= 8 points and >= 60 %): with fewer, no track can be
// called wrong. Returns the inlier count (the compacted m). all_points_fit: the 8-point
// estimate of these m correspondences, already computed this tick, or null.
Count Navigator::reject_outliers(Count m, Count j, const ConditionedFundamental* all_points_fit) {
  rejected_count_ = 0;  // (has_corr_cf_: cleared by compute_set_view, set below)
  if (!params_.reject_outliers || m < 8) return m;
  geometry::RobustParams rp;
  rp.max_iterations = params_.robust_iterations;
  rp.min_iterations = params_.robust_iterations < 5 ? params_.robust_iterations : 5;
  rp.confidence = static_cast<Real>(0.99);
  rp.threshold = params_.outlier_threshold_px / path_->K.fx;  // normalized coordinates
  geometry::RobustScratch scratch = robust_ws_.scratch();
  // Seeded by the tick and the set: the same inputs draw the same samples on every target.
  math::Pcg32 rng(math::mix64(0x766D6E61764F5554ull ^ (static_cast<std::uint64_t>(last_.status.tick) << 8) ^
                              static_cast<std::uint64_t>(j)));
  // The homography first: taken alone when it explains >= 90 % of the points (one plane, or
  // too little parallax to tell: near a key pose); else the fundamental matrix too, and the
  // model with more inliers wins (ties: the homography). Where F won for this set last tick
  // and the homography explained < 60 % of the points, it only gets kHomographyProbeSamples
  // samples: enough to find a plane that explains >= 90 % (an all-inlier sample missed with
  // probability (1 - 0.9^4)^10 ~ 2e-5), while in a scene of two planes (ratio ~1/2) the full
  // run costs ~70 samples for nothing. (Running F first instead let F's weaker test keep the
  // outliers near the goal: exp1's Monte Carlo median final error went from 2.3 to 5.1 mm;
  // probing whenever F won cost exp3's Monte Carlo 98.7 -> 97.2 % over 600 runs.)
  using geometry::RobustModel;
  geometry::RobustParams rp_h = rp;
  if (homography_probe_set_ == j && rp_h.max_iterations > kHomographyProbeSamples) {
    rp_h.max_iterations = kHomographyProbeSamples;
    if (rp_h.min_iterations > rp_h.max_iterations) rp_h.min_iterations = rp_h.max_iterations;
    rp_h.refit_min_inliers = (3 * m + 3) / 4;  // a refit takes >= 75 % to the 90 % test, not ~1/2
  }
  geometry::RobustFit fit = geometry::ransac_fit(RobustModel::Homography, corr_a_, corr_c_, m, rp_h, rng, scratch);
  RobustModel won = RobustModel::Homography;
  const Count h_inliers = fit.inliers;
  if (fit.inliers * 10 < m * 9) {  // not one plane: the general case, x_c^T cFn x_n = 0
    const Mat3 cHn = fit.M;
    // F of all the correspondences first (a tracked stream rarely holds a wrong track): taken
    // when it explains every one, as F's run would end once a sample did, without the samples.
    // Only after the homography's search: alone, F fits anything on one plane, and near a key
    // pose (little parallax) it passes wrong tracks that the homography's test rejects (taking
    // the least-squares homography first too cost exp1's Monte Carlo 2.1 -> 5.6 mm).
    geometry::RobustParams rp_f = rp;
    rp_f.all_points_first = true;
    rp_f.all_points_fit = all_points_fit;
    // Last tick's F of this set, a frame of motion away: its inliers, refit, are this tick's
    // likeliest ones (exp1's Monte Carlo: geometry failures 83 -> 15 in 200 runs; 20 samples of
    // 8 had often kept an F passing a wrong track, at times a reference point).
    if (fundamental_prior_set_ == j) rp_f.prior = &fundamental_prior_;
    // Without it (a set change), the first sample with >= half the points is refit at once
    // (LO-RANSAC): the stop counts the refit's inliers (~95 %), not the 8-point sample's (~75 %
    // in 0.5 px noise). Noisy exp1's worst ticks (set changes): 1.30-1.36 -> 1.10-1.14 M.
    rp_f.local_refit = rp_f.prior == nullptr;
    const geometry::RobustFit f = geometry::ransac_fit(RobustModel::Fundamental, corr_a_, corr_c_, m, rp_f, rng, scratch);
    if (f.inliers > h_inliers) {
      fit = f;
      won = RobustModel::Fundamental;
    } else if (h_inliers > 0) {  // F's run overwrote the flags: the homography's again
      geometry::score_model(RobustModel::Homography, cHn, corr_a_, corr_c_, m, rp.threshold, robust_ws_.best_inlier);
      fit.inliers = h_inliers;
    }
  }
  // The model rejects outliers only when it explains >= 60 % of the points (and >= 8).
  const bool rejects = fit.inliers >= 8 && fit.inliers * 10 >= m * 6;
  // The prior of the next tick: this F, when it is the one the outliers were rejected by.
  fundamental_prior_set_ = -1;
  if (won == RobustModel::Fundamental && rejects) {
    fundamental_prior_ = fit.M;
    fundamental_prior_set_ = j;
  }
  // Probe next tick only in a clear case: F won and the homography explained < 60 %.
  homography_probe_set_ = (won == RobustModel::Fundamental && fit.inliers > 0 && h_inliers * 10 < m * 6) ? j : -1;
  if (!rejects) return m;
  Count kept = 0;
  for (Count q = 0; q < m; ++q) {
    if (robust_ws_.best_inlier[q] == 0) {
      rejected_[corr_t_[q]] = 1;
      ++rejected_count_;
      continue;
    }
    corr_a_[kept] = corr_a_[q];
    corr_c_[kept] = corr_c_[q];
    corr_id_[kept] = corr_id_[q];
    corr_t_[kept] = corr_t_[q];
    ++kept;
  }
  // corr_*[0, kept) are now the inliers in index order: the points F was refit on, if so.
  if (won == RobustModel::Fundamental && fit.cf_is_of_the_inliers) {
    corr_cf_ = fit.cf;
    has_corr_cf_ = true;
  }
  return kept;
}

Status Navigator::report_fault(FaultReason reason) {
  if (reason != FaultReason::OverrunStreak && reason != FaultReason::Watchdog) return Status::InvalidArgument;
  if (path_ == nullptr || last_.status.state == NavState::Converged) return Status::Ok;
  (void)fault(reason, Status::Ok);
  return Status::Ok;
}

Status Navigator::rearm() {
  if (path_ == nullptr || last_.status.state == NavState::Converged) return Status::InvalidArgument;
  if (!set_lost_latched_ && !track_jump_held_) return Status::InvalidArgument;
  set_lost_latched_ = false;
  lost_ticks_ = 0;
  // The next frame becomes the track continuity reference, judged by the geometry alone: the
  // robot may have been moved to where the set is seen again (after a SetLost as well).
  track_jump_held_ = false;
  track_ref_count_ = 0;
  track_motion_s_ = 0;
  // The ground servo's pose estimate, predicted by the commands, knows nothing of the push:
  // the next measurement starts it again (not counted as a restart).
  ground_filter_.forget_estimate();
  has_ground_pose_ = false;
  fundamental_prior_set_ = -1;  // the geometry before the push
  return Status::Ok;
}

void Navigator::record_prediction(PointId id, const Vec2& xp, Count set, bool parallax) {
  PredictedPoint p;
  p.id = id;
  p.u = static_cast<float>(xp.x());
  p.v = static_cast<float>(xp.y());
  p.set = static_cast<std::int16_t>(set);
  p.parallax = parallax;
  for (Count k = 0; k < predicted_count_; ++k)
    if (predicted_[k].id == id) {
      predicted_[k] = p;  // a later view of this tick: the interest set's comes last
      return;
    }
  if (predicted_count_ < kMaxPredictedPoints)
    predicted_[predicted_count_++] = p;
  else
    ++predicted_dropped_;
}

NavOutput Navigator::fault(FaultReason reason, Status detail) {
  predicted_count_ = predicted_dropped_ = 0;  // no geometry to trust
  NavOutput out{};
  out.status = last_.status;
  out.status.state = (reason == FaultReason::PathNotLoaded) ? NavState::Unloaded : NavState::Fault;
  out.status.fault = reason;
  out.status.detail = detail;
  out.status.set_changed = false;
  out.status.good_ticks = 0;
  out.v = Vec6::Zero();  // the safe state: zero velocity, immediately (no ramp down)
  v_prev_ = Vec6::Zero();
  resuming_ = reason != FaultReason::PathNotLoaded;
  transition_ = false;  // the command restarts from zero (rate-limited), nothing to fade
  last_ = out;
  return out;
}

// Continuity at a change of law (set change, final servo, eq. 7 after the polar law): at the
// switch tick t0 the offset between the last command and the next law's value is stored, then
//   v(t) = v_law(t) + (1 - s(tau)) (v(t0-) - v_law(t0)),  tau = (t - t0) / transition_time_s,
//   s(tau) = 3 tau^2 - 2 tau^3 (C1 smooth step, 0 -> 1 on [0, 1]; polynomial: no libm),
// so the command is continuous at t0 and the next law alone from t0 + transition_time_s on.
Vec6 Navigator::with_transition(const Vec6& v_law, bool switched, Real t) {
  if (!(params_.transition_time_s > 0)) return v_law;
  if (switched && !resuming_ && !v_prev_.isZero(0)) {
    transition_ = true;
    transition_offset_ = v_prev_ - v_law;
    transition_t0_ = t;
  }
  if (!transition_) return v_law;
  const Real tau = (t - transition_t0_) / params_.transition_time_s;
  if (!(tau < 1)) {
    transition_ = false;
    return v_law;
  }
  const Real s = tau * tau * (3 - 2 * tau);
  return v_law + (1 - s) * transition_offset_;
}

Vec6 Navigator::limit(const Vec6& v) {
  // Saturation (direction kept) is applied by the laws; again here as the last guard, so that
  // no law can exceed v_max / w_max; then the rate limit (6.4).
  const Vec3 lin = saturate3(v.head<3>(), params_.v_max);
  const Vec3 ang = saturate3(v.tail<3>(), params_.w_max);
  Vec6 out;
  out.head<3>() = rate_limit3(lin, v_prev_.head<3>(), params_.dv_max);
  out.tail<3>() = rate_limit3(ang, v_prev_.tail<3>(), params_.dw_max);
  v_prev_ = out;
  return out;
}

// Builds the view of M_j from the current frame: tracked points are taken as measured; the
// others are transferred from psi_{j+1} (eq. 4 with parallax when >= 8 points of M_j are
// tracked and not all coplanar; the planar homography otherwise).
Status Navigator::compute_set_view(const TrackedFrame& frame, Count j, SetView& view, bool robust) {
  const ImagePath& path = *path_;
  const PathImage& next = path.images[j + 1];
  const PathImage& prev = path.images[j];
  const PointSet& set = path.sets[j];
  const PointId* const old_refs = set_ref_ids_[j];
  const Count old_ref_count = set_ref_count_[j];
  view.set = j;
  view.set_size = set.count;
  view.n = view.n_tracked = view.n_transferred = view.n_inside = 0;
  view.has_geometry = false;
  view.general = false;
  view.ref_count = 0;
  for (Count r = 0; r < 4; ++r) view.ref_pos[r] = -1;

  // Correspondences psi_{j+1} <-> current view, over every tracked point of psi_{j+1}.
  for (Count k = 0; k < frame.count; ++k) rejected_[k] = 0;
  rejected_count_ = 0;
  has_corr_cf_ = false;
  Count m = 0;
  for (Count k = 0; k < next.count; ++k) {
    const Count t = find_tracked(next.points[k].id);
    if (t < 0) continue;
    corr_a_[m] = path.K.to_normalized(next.points[k].xp());
    corr_c_[m] = path.K.to_normalized(frame.points[t].xp);
    corr_id_[m] = next.points[k].id;
    corr_t_[m] = t;
    ++m;
  }
  // Wrong tracks out before any geometry: from here on find_tracked() skips them. At a set
  // change the selection has just fitted F to these same m correspondences (the same frame,
  // set and order, nothing rejected yet): RANSAC takes that fit instead of repeating it.
  if (robust) {
    const bool fitted = selection_cf_set_ == j && selection_cf_count_ == m;
    m = reject_outliers(m, j, fitted ? &selection_cf_ : nullptr);
  }
  // M_j in psi_{j+1} (view.x_next, full, index-aligned with set.ids) and in psi_j; the
  // tracked subset (sub_*) is where the reference points are chosen.
  Count ns = 0;
  KeyStructure& key = key_slot(j);
  for (Count k = 0; k < set.count; ++k) {
    const PointId id = set.ids[k];
    view.x_next[k] = path.K.to_normalized(next.points[key.next_idx[k]].xp());
    set_prev_[k] = path.K.to_normalized(prev.points[key.prev_idx[k]].xp());
    const Count t = find_tracked(id);
    if (t < 0) continue;
    sub_a_[ns] = view.x_next[k];
    sub_c_[ns] = path.K.to_normalized(frame.points[t].xp);
    sub_id_[ns] = id;
    ++ns;
  }

  // Geometry current <- psi_{j+1}. General case, eq. (1)-(4): the same 4 reference points
  // (tracked, in M_j) define the structure of psi_{j+1} w.r.t. the current view and w.r.t.
  // psi_j, so the parallax beta measured between psi_{j+1} and psi_j (eq. 3) transfers.
  // The 8-point estimate current <- psi_{j+1} on every correspondence, once: RANSAC's refit
  // when it was fit on exactly the kept ones, else fitted here; the reference choice (the set's
  // tracked points are a subset of the correspondences) and eq. (1)-(2) both use it.
  // A look-ahead set's view (robust = false: the selection reads n_inside and the tracked
  // positions only) needs no geometry when every point of M_j is tracked: nothing to transfer.
  // Skipped, with its sticky reference points left as they were (a set taken as the interest
  // set chooses them afresh): ~18 % of a 16-point tick. Outputs unchanged on exp1 and exp3
  // (pinned hashes) and in 800 Monte Carlo runs; a look-ahead set that later loses a point may
  // choose other reference points than it would have (another virtual plane, the same transfer
  // up to noise).
  const bool need_geometry = robust || ns < set.count;
  if (need_geometry && m >= 8 && ns >= 8 && !has_corr_cf_) {
    has_corr_cf_ = estimate_fundamental_8pt_conditioned(corr_a_, corr_c_, m, corr_cf_) == Status::Ok;
    if (!robust && has_corr_cf_) {  // every correspondence (no RANSAC ran): kept for j's robust view
      selection_cf_ = corr_cf_;
      selection_cf_set_ = j;
      selection_cf_count_ = m;
    }
  }
  if (need_geometry && m >= 8 && ns >= 8 && has_corr_cf_) {
    Count ref_sub[4] = {-1, -1, -1, -1};
    bool have_refs = false;
    if (old_ref_count == 4) {  // sticky references: the virtual plane stays the same
      have_refs = true;
      for (Count r = 0; r < 4 && have_refs; ++r) {
        ref_sub[r] = -1;
        for (Count q = 0; q < ns; ++q)
          if (sub_id_[q] == old_refs[r]) ref_sub[r] = q;
        have_refs = ref_sub[r] >= 0;
      }
    }
    if (!have_refs) have_refs = choose_reference_points(corr_cf_, sub_a_, sub_c_, ns, ref_sub) == Status::Ok;
    if (have_refs) {
      Count ref_corr[4];
      Count ref_set[4];
      for (Count r = 0; r < 4; ++r) {
        const PointId id = sub_id_[ref_sub[r]];
        view.ref_ids[r] = id;
        ref_corr[r] = ref_set[r] = -1;
        for (Count q = 0; q < m; ++q)
          if (corr_id_[q] == id) ref_corr[r] = q;
        for (Count q = 0; q < set.count; ++q)
          if (set.ids[q] == id) ref_set[r] = q;
      }
      AffineStructure cSn;
      const Status s = estimate_affine_structure(corr_cf_, corr_a_, corr_c_, m, ref_corr, cSn);
      if (s == Status::Ok) {
        // pSn and the betas of eq. (3): key images only, cached per (set, references).
        if (key_structure(key, ref_set, view.x_next, set_prev_) == Status::Ok) {
          view.cHn = cSn.bHa;
          view.c_c = cSn.c_b;
          view.pHn = key.pHn;
          view.general = true;
          view.has_geometry = true;
          view.ref_count = 4;
        }
      }
    }
  }
  if (need_geometry) {
    set_ref_count_[j] = view.ref_count;
    for (Count r = 0; r < 4; ++r) set_ref_ids_[j][r] = view.ref_ids[r];
  }
  // Planar case (beta = 0): cHn is exact only for the points on the plane of its
  // correspondences. The key images tell which points of M_j are on it: the plane through the
  // tracked points of M_j (a subset of those correspondences) maps psi_{j+1} to psi_j by a
  // homography too, and a point off that plane misses it there by its parallax. An untracked point is transferred only when psi_j
  // sees it within outlier_threshold_px of that plane homography (and the tracked points
  // themselves fit it: they are coplanar), else it has no current position. Its error in the
  // current view is then about that residual times the baseline ratio |current - psi_{j+1}| /
  // |psi_j - psi_{j+1}|. Without it, points 10-140 px off were counted in view and selected.
  // cHn itself must fit every correspondence it was fitted on (within outlier_threshold_px
  // in the current view): correspondences off one plane (RANSAC kept them for F, or there was
  // no RANSAC) give a homography that transfers nothing right, and a pose far off (exp3's
  // Monte Carlo seed 7204: 33 m on the wrong side of the goal). Then there is no geometry.
  AffineStructure key_plane;  // psi_{j+1} -> psi_j, planar
  bool key_plane_ok = false;
  if (need_geometry && !view.has_geometry && m >= 4) {
    AffineStructure cSn;
    if (fit_plane(corr_a_, corr_c_, m, cSn)) {
      view.cHn = cSn.bHa;
      view.c_c = Vec3::Zero();
      view.has_geometry = true;
      key_plane_ok = ns >= 4 && fit_key_plane(set, ns, key_plane);
    }
  }

  // Visible points update: every point of M_j with a current position, compacted in place
  // (index n <= k, so x_next[k] is read before it can be overwritten).
  Real min_margin = 0;
  bool first = true;
  for (Count k = 0; k < set.count; ++k) {
    const PointId id = set.ids[k];
    const Count t = find_tracked(id);
    Vec2 xc;
    if (t >= 0) {
      xc = path.K.to_normalized(frame.points[t].xp);
      ++view.n_tracked;
    } else if (view.has_geometry) {
      AffineStructure cSn;
      cSn.bHa = view.cHn;
      cSn.c_b = view.c_c;
      cSn.planar = !view.general;
      // eq. (4): x_c ~ cHn x_n + beta c_c, for a point the camera does not see.
      // beta_k of eq. (3) from the key images' cache (valid for these references when
      // general), 0 in the planar case.
      const Real beta = view.general ? key.beta[k] : static_cast<Real>(0);
      if (!view.general && !(key_plane_ok && on_plane(key_plane, view.x_next[k], set_prev_[k])))
        continue;
      if (transfer_point(cSn, view.x_next[k], beta, xc) != Status::Ok) continue;
      ++view.n_transferred;
    } else {
      continue;
    }
    for (Count r = 0; r < view.ref_count; ++r)
      if (view.ref_ids[r] == id) view.ref_pos[r] = view.n;
    Real margin = 0;
    if (inside_image(path, xc, margin)) {
      ++view.n_inside;
      if (t < 0) record_prediction(id, path.K.to_pixel(xc), j, view.general);
    }
    if (first || margin < min_margin) min_margin = margin;
    first = false;
    view.x[view.n] = xc;
    view.tracked[view.n] = t >= 0;
    view.x_next[view.n] = view.x_next[k];
    view.x_prev[view.n] = set_prev_[k];
    view.rho[view.n] = 1;
    ++view.n;
  }
  view.min_margin_px = min_margin;
  return view.n > 0 ? Status::Ok : Status::TooFewPoints;
}

// The planar fallback's check (compute_set_view): the homography psi_{j+1} -> psi_j of the
// tracked points of M_j (sub_a_, and their psi_j positions written into sub_c_, which the
// planar case no longer needs), accepted when every one of them is within
// outlier_threshold_px of it in psi_j. False: no plane to trust (too few or not coplanar).
bool Navigator::fit_key_plane(const PointSet& set, Count ns, AffineStructure& pSn) {
  Count q = 0;
  for (Count k = 0; k < set.count && q < ns; ++k)
    if (find_tracked(set.ids[k]) >= 0) sub_c_[q++] = set_prev_[k];
  return q == ns && fit_plane(sub_a_, sub_c_, ns, pSn);
}

// The homography a -> b of n correspondences, accepted when it puts every one of them within
// outlier_threshold_px (on_plane): both planar checks of compute_set_view.
bool Navigator::fit_plane(const Vec2* a, const Vec2* b, Count n, AffineStructure& bSa) const {
  if (estimate_planar_structure(a, b, n, bSa) != Status::Ok) return false;
  for (Count r = 0; r < n; ++r)
    if (!on_plane(bSa, a[r], b[r])) return false;
  return true;
}

// x_prev (psi_j) within outlier_threshold_px of the plane's transfer of x_next (psi_{j+1}).
bool Navigator::on_plane(const AffineStructure& pSn, const Vec2& x_next, const Vec2& x_prev) const {
  Vec2 xp;
  if (transfer_point(pSn, x_next, 0, xp) != Status::Ok) return false;
  const Real tol = params_.outlier_threshold_px / path_->K.fx;  // normalized, as RANSAC's
  const Vec2 d = xp - x_prev;
  return d.x() * d.x() + d.y() * d.y() <= tol * tol;
}

Navigator::KeyStructure& Navigator::key_slot(Count j) {
  ++key_clock_;
  Count slot = 0;
  for (Count q = 0; q < kKeyStructureSlots; ++q) {
    KeyStructure& e = key_cache_[q];
    if (e.set == j) {
      e.last_used = key_clock_;
      return e;
    }
    if (e.last_used < key_cache_[slot].last_used) slot = q;  // least recently used (empty: 0)
  }
  KeyStructure& e = key_cache_[slot];
  const PointSet& set = path_->sets[j];
  const PathImage& next = path_->images[j + 1];
  const PathImage& prev = path_->images[j];
  e.set = j;
  e.has_refs = false;
  e.has_pFn = false;
  e.last_used = key_clock_;
  // validate_image_path: every id of M_j is in both images. M_j lists its ids in psi_j's
  // order (build_point_sets), usually psi_{j+1}'s too: each search starts after the last hit.
  Count next_hint = 0;
  Count prev_hint = 0;
  for (Count k = 0; k < set.count; ++k) {
    const Count kn = next.find_from(set.ids[k], next_hint);
    const Count kp = prev.find_from(set.ids[k], prev_hint);
    e.next_idx[k] = static_cast<std::int16_t>(kn);
    e.prev_idx[k] = static_cast<std::int16_t>(kp);
    next_hint = kn + 1;
    prev_hint = kp + 1;
  }
  return e;
}

Status Navigator::key_structure(KeyStructure& e, const Count ref_set[4], const Vec2* x_next, const Vec2* x_prev) {
  const PointSet& set = path_->sets[e.set];
  bool same = e.has_refs;
  for (Count r = 0; r < 4 && same; ++r) same = e.ref_ids[r] == set.ids[ref_set[r]];
  if (same) return e.status;
  for (Count r = 0; r < 4; ++r) e.ref_ids[r] = set.ids[ref_set[r]];
  e.has_refs = true;
  if (!e.has_pFn) {
    e.pFn_status = estimate_fundamental_8pt_conditioned(x_next, x_prev, set.count, e.pFn);
    e.has_pFn = true;
  }
  AffineStructure pSn;
  e.status = e.pFn_status == Status::Ok ? estimate_affine_structure(e.pFn, x_next, x_prev, set.count, ref_set, pSn)
                                        : e.pFn_status;
  e.pHn = pSn.bHa;
  // eq. (3): parallax of every point of M_j, measured between psi_{j+1} and psi_j.
  for (Count k = 0; k < set.count && e.status == Status::Ok; ++k)
    e.status = parallax(pSn, x_next[k], x_prev[k], e.beta[k]);
  return e.status;
}

// Rotation and depth ratios between the current view and psi_{i+1}, from the Euclidean
// homography of the (virtual) plane: decomposition, theta-u of nRc (METHOD.md 6.1), rho_j
// (eq. 5-6).
Status Navigator::estimate_motion(SetView& view, Vec3& thetau) {
  thetau = Vec3::Zero();
  if (!view.has_geometry) return Status::TooFewPoints;
  // Points on the plane of cHn: the 3 reference points (general case) or all points (planar).
  Vec2 pa[kMaxPointsPerSet];
  Vec2 pc[kMaxPointsPerSet];
  Count np = 0;
  if (view.general) {
    for (Count r = 0; r < 3; ++r) {
      const Count k = view.ref_pos[r];
      if (k < 0 || k >= view.n) return Status::Degenerate;
      pa[np] = view.x_next[k];
      pc[np] = view.x[k];
      ++np;
    }
  } else {
    for (Count k = 0; k < view.n; ++k) {
      pa[np] = view.x_next[k];
      pc[np] = view.x[k];
      ++np;
    }
  }
  geometry::HomographyDecomposition dec;
  if (params_.dof == DofSelection::ZAndYaw) {
    // A camera on the ground: the true motion is a yaw with a horizontal translation, which
    // picks the physical candidate far better than a normal prior (the virtual plane of the
    // reference points changes with them, and the twin solution is then chosen at random).
    const Status s = select_candidate(view.cHn, pa, pc, np, planar_motion_score, dec);
    if (s != Status::Ok) return s;
  } else if (view.general && view.c_c.norm() > 0) {
    // With parallax the epipole c_c (the direction of c t n) is measured by all the points:
    // the physical candidate is the one whose translation lies along it; the normal prior
    // cannot tell the twins apart at a change of set (it is reset) or of reference points.
    // The translation most nearly parallel to the epipole (either sign: it is projective).
    const Vec3 e = view.c_c.normalized();
    auto along_epipole = [&e](const Mat3&, const Vec3& t) {
      const Real tn = t.norm();
      return tn > 0 ? std::fabs(t.dot(e)) / tn : Real(1);
    };
    const Status s = select_candidate(view.cHn, pa, pc, np, along_epipole, dec);
    if (s != Status::Ok) return s;
  } else {
    const Vec3* prior = (has_normal_prior_ && prior_set_ == view.set) ? &normal_prior_ : nullptr;
    const Status s = geometry::decompose_homography(view.cHn, pa, pc, np, prior, dec);
    if (s != Status::Ok) return s;
  }
  normal_prior_ = dec.n_a;
  has_normal_prior_ = true;
  cRn_ = dec.bRa;
  ctn_over_d_ = dec.bta_over_d;
  prior_set_ = view.set;
  // theta-u of nRc = cRn^T: the rotation taking current camera coordinates into psi_{i+1}'s.
  const Status st = geometry::theta_u_from_rotation(dec.bRa.transpose(), thetau);
  if (st != Status::Ok) return st;
  for (Count k = 0; k < view.n; ++k) {
    Real tau = 1;
    Real rho = 1;
    // eq. (5)-(6): rho_j = Z_current / d_{i+1}.
    if (geometry::depth_ratios(dec.bRa, dec.bta_over_d, view.x_next[k], view.x[k], tau, rho) ==
            Status::Ok &&
        rho > 0) {
      view.rho[k] = rho;
    } else {
      // No translation (at a key pose): Z_current ~ Z_next = d / (n^T m_next).
      const Real nm = dec.n_a.x() * view.x_next[k].x() + dec.n_a.y() * view.x_next[k].y() + dec.n_a.z();
      view.rho[k] = nm > static_cast<Real>(1e-6) ? 1 / nm : 1;
    }
  }
  return Status::Ok;
}

// GroundRobot final servo: the pose of the current view relative to psi_N from every tracked
// point of M_{N-1}, not only from the virtual plane of the 3 reference points. The depths
// come from the key images, which do not change: psi_{N-1} <- psi_N (the same plane's
// homography pHn, decomposed) triangulates each point's inverse depth w_k = d / Z_k in psi_N
// (d: distance of psi_N to the reference plane, the scale of cHn's t / d). The current view
// then sees X_c / Z_k = R m_k + (t / d) w_k (m_k = (x_next, 1)): a planar motion (yaw about
// the camera's y axis, t in the x-z plane) fitted to the points by Gauss-Newton (fixed
// iteration count) from cHn's decomposition, with Huber weights (outlier_threshold_px).
// Statuses: Ok (cRn, ctn_over_d replaced); Degenerate (no parallax between the key images,
// fewer than 6 usable points, singular normal equations): inputs kept.
Status Navigator::refine_ground_pose(const SetView& view, Mat3& cRn, Vec3& ctn_over_d) const {
  if (!view.general || view.n < 6) return Status::Degenerate;
  geometry::HomographyDecomposition pd;
  if (select_candidate(view.pHn, view.x_next, view.x_prev, view.n, planar_motion_score, pd) != Status::Ok ||
      pd.pure_rotation)
    return Status::Degenerate;
  Real w[kMaxPointsPerSet];
  Count usable = 0;
  for (Count k = 0; k < view.n; ++k) {
    w[k] = -1;
    if (!view.tracked[k]) continue;
    // x_p ~ R_p m + t_p w: least squares in w of [x_p]x (R_p m + t_p w) = 0.
    const Vec3 m(view.x_next[k].x(), view.x_next[k].y(), 1);
    const Vec3 xp(view.x_prev[k].x(), view.x_prev[k].y(), 1);
    const Vec3 a = xp.cross(pd.bRa * m);
    const Vec3 b = xp.cross(pd.bta_over_d);
    const Real bb = b.squaredNorm();
    if (!(bb > static_cast<Real>(1e-12))) continue;
    w[k] = -a.dot(b) / bb;
    if (w[k] > 0) ++usable;
  }
  if (usable < 6) return Status::Degenerate;
  Real phi = math::atan2(cRn(0, 2), cRn(2, 2));
  Real tx = ctn_over_d.x();
  Real tz = ctn_over_d.z();
  const Real huber = params_.outlier_threshold_px / path_->K.fx;
  for (int it = 0; it < 8; ++it) {
    Real s = 0;
    Real c = 1;
    math::sincos(phi, s, c);
    Mat3 A = Mat3::Zero();
    Vec3 g = Vec3::Zero();
    for (Count k = 0; k < view.n; ++k) {
      if (!(w[k] > 0)) continue;
      const Real mx = view.x_next[k].x();
      const Real my = view.x_next[k].y();
      // P = R(phi) m + (tx, 0, tz) w, R(phi) = [[c, 0, s], [0, 1, 0], [-s, 0, c]].
      const Real X = c * mx + s + tx * w[k];
      const Real Y = my;
      const Real Z = -s * mx + c + tz * w[k];
      if (!(Z > static_cast<Real>(1e-6))) continue;
      const Real iz = 1 / Z;
      const Real rx = X * iz - view.x[k].x();
      const Real ry = Y * iz - view.x[k].y();
      // d(X, Z)/d(phi, tx, tz); Y does not depend on them.
      const Real dX[3] = {-s * mx + c, w[k], 0};
      const Real dZ[3] = {-c * mx - s, 0, w[k]};
      Real jx[3];
      Real jy[3];
      for (int q = 0; q < 3; ++q) {
        jx[q] = (dX[q] - X * iz * dZ[q]) * iz;
        jy[q] = -Y * iz * dZ[q] * iz;
      }
      const Real r = std::sqrt(rx * rx + ry * ry);
      const Real wt = r > huber ? huber / r : 1;
      for (int a = 0; a < 3; ++a) {
        g(a) += wt * (jx[a] * rx + jy[a] * ry);
        for (int b = 0; b < 3; ++b) A(a, b) += wt * (jx[a] * jx[b] + jy[a] * jy[b]);
      }
    }
    const Real det = A.determinant();
    if (!(std::fabs(det) > static_cast<Real>(1e-30)) || !is_finite(det)) return Status::Degenerate;
    const Vec3 step = -(A.inverse() * g);
    if (!all_finite(step)) return Status::Degenerate;
    phi += step(0);
    tx += step(1);
    tz += step(2);
  }
  Real s = 0;
  Real c = 1;
  math::sincos(phi, s, c);
  cRn << c, 0, s, 0, 1, 0, -s, 0, c;
  ctn_over_d = Vec3(tx, 0, tz);
  return Status::Ok;
}

namespace {
// A validated coordinate (finite, any size) as the float of the reference: clamped to +-1e30
// first. C++ leaves a double beyond float's range undefined on conversion (IEEE targets give
// +-inf, and clang's float-cast-overflow check does not flag it); a point that far has jumped
// from anything in the image either way.
float to_ref_coordinate(Real v) {
  const Real c = static_cast<Real>(1e30);
  return static_cast<float>(v > c ? c : (v < -c ? -c : v));
}
}  // namespace

bool Navigator::tracks_jumped(const TrackedFrame& frame) const {
  const Real allowed = params_.max_track_jump_px + params_.max_image_speed_px_s * track_motion_s_;
  const Real allowed2 = allowed * allowed;
  Count shared = 0;
  Count jumped = 0;
  for (Count k = 0; k < track_ref_count_; ++k) {
    const Count c = find_tracked(track_ref_[k].id);
    if (c < 0) continue;
    ++shared;
    const Real dx = frame.points[c].xp.x() - static_cast<Real>(track_ref_[k].x);
    const Real dy = frame.points[c].xp.y() - static_cast<Real>(track_ref_[k].y);
    if (dx * dx + dy * dy > allowed2) ++jumped;
  }
  return shared >= kMinTrackJumpEvidence &&
         static_cast<Real>(jumped) > params_.track_jump_fraction * static_cast<Real>(shared);
}

NavOutput Navigator::step(const TrackedFrame& frame, Real t) {
  NavOutput out = step_once(frame, t);
  // The counters since load(), written here once for every return path of step_once.
  const auto write_counters = [this](NavStatus& s) {
    s.final_pose_restarts = ground_filter_.restarts();
    s.deferred_set_changes = deferred_set_changes_;
    s.final_pose_refits = final_pose_refits_;
  };
  write_counters(out.status);
  write_counters(last_.status);
  v_sent_ = out.v;
  return out;
}

NavOutput Navigator::step_once(const TrackedFrame& frame, Real t) {
  last_.status.tick += 1;
  last_.status.set_change_deferred = false;  // this tick's, like set_changed (every output starts from last_)
  predicted_count_ = predicted_dropped_ = 0;
  if (path_ == nullptr) return fault(FaultReason::PathNotLoaded, Status::InvalidArgument);
  if (set_lost_latched_) return fault(FaultReason::SetLost, Status::TooFewPoints);

  // 1. Tracking input: validate everything before using anything.
  if (!is_finite(t)) return fault(FaultReason::NonFiniteInput, Status::NonFiniteInput);
  if (has_last_t_ && !(t > last_t_)) return fault(FaultReason::BadInput, Status::InvalidArgument);
  // A late frame (the source stopped, or the clock jumped): what it shows may be fine, but the
  // command held meanwhile was not: stop, then the resume rule.
  const bool gap = has_last_t_ && params_.max_frame_gap_s > 0 && t - last_t_ > params_.max_frame_gap_s;
  // The base may have moved since the last tick only if the command sent then was not zero
  // (a gap included: the HAL holds the last command for a while).
  if (has_last_t_ && !v_sent_.isZero(0)) track_motion_s_ += t - last_t_;
  last_t_ = t;  // a valid tick time, even if the frame turns out bad
  has_last_t_ = true;
  if (gap) return fault(FaultReason::FrameGap, Status::Ok);
  if (frame.count < 0 || frame.count > kMaxTrackedPoints)
    return fault(FaultReason::BadInput, Status::CapacityExceeded);
  for (Count q = 0; q < kIdSlots; ++q) id_at_[q] = -1;
  selection_cf_set_ = -1;  // of the last frame's correspondences
  for (Count k = 0; k < frame.count; ++k) {
    if (!all_finite(frame.points[k].xp)) return fault(FaultReason::NonFiniteInput, Status::NonFiniteInput);
    const PointId id = frame.points[k].id;
    if (id < 0) return fault(FaultReason::BadInput, Status::InvalidArgument);
    if (!index_id(id, k)) return fault(FaultReason::BadInput, Status::InvalidArgument);  // a duplicate id
  }
  // Track continuity (NavigatorParams::max_track_jump_px): a frame that jumped is not taken as
  // the reference, so the next frames are judged against the last good one; nor is a frame of
  // fewer points than a verdict needs (a dropout would leave the next frame unjudged).
  if (params_.max_track_jump_px > 0) {
    track_jump_held_ = tracks_jumped(frame);
    if (track_jump_held_) return fault(FaultReason::TrackJump, Status::Ok);
    if (frame.count >= kMinTrackJumpEvidence) {
      for (Count k = 0; k < frame.count; ++k) {
        track_ref_[k].id = frame.points[k].id;
        track_ref_[k].x = to_ref_coordinate(frame.points[k].xp.x());
        track_ref_[k].y = to_ref_coordinate(frame.points[k].xp.y());
      }
      track_ref_count_ = frame.count;
      track_motion_s_ = 0;
    }
  }
  // A stuck source repeats the same frame: while the robot is commanded to move, the image
  // must change. Compared by a 64-bit hash of every id and coordinate bit pattern.
  // (Not hashed when the check is off: frozen_frames_to_fault = 0, the same frame on purpose.)
  const bool check_frozen = params_.frozen_frames_to_fault > 0;
  const std::uint64_t hash = check_frozen ? frame_hash(frame) : 0;
  const bool same = check_frozen && has_frame_hash_ && hash == frame_hash_;
  frame_hash_ = hash;
  has_frame_hash_ = check_frozen;
  if (!same) {
    frozen_frames_ = 0;
    frozen_latched_ = false;  // the image moves again: the resume rule takes over
  } else if (commands_motion(v_prev_, params_)) {
    ++frozen_frames_;
  }
  if (params_.frozen_frames_to_fault > 0 &&
      (frozen_latched_ || frozen_frames_ >= params_.frozen_frames_to_fault)) {
    frozen_latched_ = true;  // held while the frame stays the same (no pulses of motion)
    frozen_frames_ = 0;
    return fault(FaultReason::FrozenInput, Status::Ok);
  }
  NavOutput out{};
  out.status = last_.status;
  out.status.fault = FaultReason::None;
  out.status.detail = Status::Ok;
  out.status.set_changed = false;
  if (last_.status.state == NavState::Converged) {
    out.status.state = NavState::Converged;
    v_prev_ = Vec6::Zero();
    last_ = out;
    return out;
  }

  const ImagePath& path = *path_;
  const Count last_set = path.set_count() - 1;

  // 4. Interest set selection (METHOD.md 6.3): the furthest M_j (within the lookahead) with
  // at least select_fraction of its points in view, never going backwards; or M_{i+1} when
  // every constraint of M_i was satisfied last tick.
  Count i = interest_set_;
  if (!final_servo_) {
    const Count last_candidate =
        (i + params_.selection_lookahead < last_set) ? i + params_.selection_lookahead : last_set;
    // The view of the last candidate computed, M_{i+1} when no further set was taken: the
    // advance test below reads it instead of computing the same view of the same frame again
    // (at a set change the second computation was ~10 % of the tick).
    Count candidate_of = -1;
    Status candidate_status = Status::InvalidArgument;
    for (Count j = last_candidate; j > i; --j) {
      candidate_status = compute_set_view(frame, j, candidate_, false);
      candidate_of = j;
      if (candidate_status != Status::Ok) continue;
      const Real needed = params_.select_fraction * static_cast<Real>(candidate_.set_size);
      if (static_cast<Real>(candidate_.n_inside) >= needed &&
          (!params_.skip_needs_progress ||
           progress_reached(candidate_.x, candidate_.x_prev, candidate_.x_next, candidate_.n,
                        params_.skip_scale_margin))) {
        i = j;
        break;
      }
    }
    if (i == interest_set_ && advance_pending_ && i < last_set) {
      if (candidate_of != i + 1) candidate_status = compute_set_view(frame, i + 1, candidate_, false);
      if (candidate_status == Status::Ok && candidate_.n_inside >= params_.min_visible_points)
        i = i + 1;
    }
    advance_pending_ = false;
  }

  // 2-3. Transfer and visible points of the interest set.
  Status vs = Status::Ok;
  if (i != interest_set_) {
    // The change is committed only once the selected set's robust view (RANSAC, the planar
    // fallback's fit check: the selection's view runs neither) can be servoed on. Otherwise
    // this tick stays on M_i, whose view worked last tick, instead of a lost tick at zero
    // velocity and a resume from standstill (exp4's Monte Carlo seed 7186: 0.5 m/s to 0 at
    // the change to its last set, 3 ticks stopped). The selection runs again next tick.
    const bool prior_before = has_normal_prior_;
    set_ref_count_[i] = 0;  // set changed: fresh reference points, no normal prior
    has_normal_prior_ = false;
    vs = compute_set_view(frame, i, view_, true);
    if (servoable(vs, view_)) {
      out.status.set_changed = true;
      interest_set_ = i;
    } else {
      set_ref_count_[i] = 0;  // a later selection of M_j chooses its reference points afresh too
      has_normal_prior_ = prior_before;
      out.status.set_change_deferred = true;
      saturating_increment(deferred_set_changes_);
      i = interest_set_;
      vs = compute_set_view(frame, i, view_, true);
    }
  } else {
    vs = compute_set_view(frame, i, view_, true);
  }
  if (interest_set_ == last_set) final_servo_ = true;  // 6. M_{N-1} in view: classical servo to psi_N
  out.status.rejected_count = rejected_count_;
  out.status.interest_set = i;
  out.status.visible_count = view_.n_inside;
  out.status.tracked_count = view_.n_tracked;
  out.status.transferred_count = view_.n_transferred;
  out.status.min_border_margin_px = view_.min_margin_px;
  // A view without geometry (too few correspondences, or none of a homography that fits
  // them) cannot be servoed on either: the set is as good as lost, and a streak of such views
  // latches SetLost (a re-plan's cue), not a GeometryFailure nothing recovers from.
  if (!servoable(vs, view_)) {
    ++lost_ticks_;
    last_ = out;
    if (lost_ticks_ >= params_.lost_ticks_to_fault) {
      set_lost_latched_ = true;
      return fault(FaultReason::SetLost, Status::TooFewPoints);
    }
    return fault(FaultReason::TooFewPoints, Status::TooFewPoints);
  }
  lost_ticks_ = 0;

  Vec3 thetau;
  const Status ms = estimate_motion(view_, thetau);

  Vec6 v = Vec6::Zero();
  const bool switch_now = out.status.set_changed || ground_switch_pending_;
  ground_switch_pending_ = false;
  bool law_switched = false;
  if (final_servo_ && params_.final_servo == FinalServoKind::GroundRobot && !ground_ibvs_) {
    // 6'. Final servo of a (v, omega) base: the pose of the current view in psi_N's frame
    // from cHn's decomposition (metric with d_plane), refitted on all the tracked points
    // (refine_ground_pose; on Degenerate the decomposition's pose is used as is), filtered
    // (NavigatorParams::final_pose_gain), then the polar law.
    Mat3 cRn = cRn_;
    Vec3 ctn_over_d = ctn_over_d_;
    if (ms != Status::Ok) {
      // The plane of the 3 reference points decomposed into no candidate with them in front
      // (NoValidSolution: ~7 ticks a noisy corridor run, each a stop and a resume from
      // zero). The fit on all the tracked points needs only a start near the pose: last
      // tick's, a frame of motion away. Without one (or without the fit) it is a fault.
      if (!params_.final_pose_all_points || !has_ground_pose_) return fault(FaultReason::GeometryFailure, ms);
      cRn = ground_cRn_;
      ctn_over_d = ground_ctn_over_d_;
      if (refine_ground_pose(view_, cRn, ctn_over_d) != Status::Ok) return fault(FaultReason::GeometryFailure, ms);
      saturating_increment(final_pose_refits_);
    } else if (params_.final_pose_all_points) {
      (void)refine_ground_pose(view_, cRn, ctn_over_d);
    }
    ground_cRn_ = cRn;
    ground_ctn_over_d_ = ctn_over_d;
    has_ground_pose_ = true;
    const Mat3 nRc = cRn.transpose();
    const Vec3 ntc = -(nRc * ctn_over_d) * params_.d_plane;
    control::PlanarPose meas;
    const Status ps = control::planar_pose_from_camera(nRc, ntc, params_.base_offset_m, meas);
    if (ps != Status::Ok) return fault(FaultReason::GeometryFailure, ps);
    control::PlanarPose pose = meas;
    if (params_.final_pose_gain < 1) {
      // Filtered in G (control/ground_pose_filter.hpp), predicted with the command sent last
      // tick (v_prev_ is the camera twist: base v = v_z, omega = -w_y).
      const Status fs = ground_filter_.update(meas, v_prev_(2), -v_prev_(4), t - ground_t_prev_,
                                              ground_filter_params(params_), pose);
      if (fs != Status::Ok) return fault(FaultReason::GeometryFailure, fs);
    }
    ground_t_prev_ = t;
    control::GroundRegulationOutput go;
    const Status gs =
        control::compute_ground_regulation(pose, ground_backward_, ground_params(params_), go);
    if (gs != Status::Ok) return fault(FaultReason::LawFailure, gs);
    ground_backward_ = go.backward;
    // Close to the goal the polar angles lose their meaning (atan2 of a vanishing t/d); the
    // lateral offset is gone, so eq. (7) with (v_z, w_y) can finish the last millimetres.
    if (go.e < params_.final_ibvs_distance_m) {
      ground_ibvs_ = true;
      law_switched = true;  // next tick eq. (7) takes over: fade from this command
    }
    out.status.final_error = rms_error(view_.x, view_.x_next, view_.n);
    out.status.final_distance = go.e;
    out.status.state = NavState::FinalServo;
    // Converged: the image criterion, or (when enabled) the pose within both tolerances.
    const bool pose_reached = params_.final_position_tolerance_m > 0 &&
                              go.e < params_.final_position_tolerance_m &&
                              std::fabs(pose.heading) < params_.final_heading_tolerance_rad;
    converged_ticks_ =
        (out.status.final_error < params_.final_threshold || pose_reached) ? converged_ticks_ + 1 : 0;
    if (converged_ticks_ >= params_.final_converged_ticks) {
      out.status.state = NavState::Converged;
      out.v = Vec6::Zero();
      v_prev_ = Vec6::Zero();
      last_ = out;
      return out;
    }
    // Only (v_z, omega_y) are commanded (dof ZAndYaw): the sideways motion of a camera
    // ahead of the axle (camera_twist_from_base's v_x) is the base's doing, not an input.
    v = control::camera_twist_from_base(go.v, go.omega, params_.base_offset_m);
    v(0) = 0;
  } else if (final_servo_) {
    // 6. Final servo, eq. (7): s = M_{N-1} in the current view, s* = the same in psi_N.
    Real Z[kMaxPointsPerSet];
    for (Count k = 0; k < view_.n; ++k) Z[k] = params_.d_plane * view_.rho[k];
    control::IbvsInput in;
    in.s = view_.x;
    in.s_star = view_.x_next;
    in.Z = (ms == Status::Ok) ? Z : nullptr;
    in.n = view_.n;
    control::IbvsOutput io;
    const Status s = control::compute_ibvs(in, ibvs_params(params_), io);
    if (s != Status::Ok) return fault(FaultReason::LawFailure, s);
    out.status.final_error = io.error_rms;
    out.status.state = NavState::FinalServo;
    converged_ticks_ = io.converged ? converged_ticks_ + 1 : 0;
    if (converged_ticks_ >= params_.final_converged_ticks) {
      out.status.state = NavState::Converged;
      out.v = Vec6::Zero();
      v_prev_ = Vec6::Zero();
      last_ = out;
      return out;
    }
    v = io.v;
  } else {
    if (ms != Status::Ok) return fault(FaultReason::GeometryFailure, ms);
    // 5. Control law update: the qualitative law on M_i, eq. (27)-(28).
    control::QualitativeLawInput in;
    in.points = view_.x;
    in.points_next = view_.x_next;
    in.rho = view_.rho;
    in.n = view_.n;
    in.thetau = thetau;
    in.bounds = control::ImageBounds::from_pixels(path.K, path.width, path.height);
    control::QualitativeLawOutput lo;
    const Status s = control::compute_qualitative_law(in, law_params(params_, path.K), lo);
    if (s != Status::Ok) return fault(FaultReason::LawFailure, s);
    out.status.V_an = lo.V_an;
    out.status.V_s = lo.V_s;
    out.status.V_theta = lo.V_theta;
    out.status.state = NavState::Navigating;
    advance_pending_ = lo.all_satisfied;
    v = lo.v;
  }
  if (!all_finite(v)) return fault(FaultReason::LawFailure, Status::NumericalFailure);
  ground_switch_pending_ = law_switched;
  v = with_transition(v, switch_now, t);
  // The safe state is left only after resume_good_ticks good ticks in a row: one good frame
  // between bad ones (a flickering tracker) does not move the robot. Then from zero, rate-limited.
  out.status.good_ticks = last_.status.good_ticks + 1;
  if (resuming_ && out.status.good_ticks < params_.resume_good_ticks) {
    out.status.state = NavState::Fault;
    out.status.fault = FaultReason::Resuming;
    out.v = Vec6::Zero();
    v_prev_ = Vec6::Zero();
    last_ = out;
    return out;
  }
  resuming_ = false;
  out.v = limit(v);
  last_ = out;
  return out;
}

}  // namespace vmnav
