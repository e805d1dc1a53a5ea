// vmnav/core/geometry/robust.hpp -- RANSAC over the core's homography (4-point DLT) and
// fundamental-matrix (8-point) estimators, with a fixed iteration budget and the seeded
// generator of math/random.hpp: deterministic on every target, no heap, bounded.
// Used by the visual memory's match verification and by the navigator's outlier rejection.
#pragma once

#include <cstdint>

#include "vmnav/core/geometry/fundamental.hpp"
#include "vmnav/core/math/random.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::geometry {

enum class RobustModel : std::uint8_t {
  Homography,   ///< x_b ~ bHa x_a (4-point samples)
  Fundamental,  ///< x_b^T bFa x_a = 0 (8-point samples)
};

struct RobustParams {
  Count max_iterations{200};    ///< the fixed budget, >= 1
  Count min_iterations{20};     ///< the adaptive stop waits for this many (a sample whose
                                ///< model takes every point still ends the run at once)
  Real confidence{Real(0.999)}; ///< adaptive stop: P(an all-inlier sample was drawn), in (0, 1)
  Real threshold{2};            ///< inlier: transfer error (H) / Sampson distance (F) below this,
                                ///< in the units of the coordinates
  Count refit_min_inliers{0};   ///< least-squares refit only when the best sample has at least
                                ///< this many inliers (0: always; a probe that is only asked
                                ///< "does one model explain most points?" skips a hopeless refit)
  /// A model hypothesis from outside the data (a tracker's last frame: the camera moved
  /// little since), or null. After all_points_first, before any sample: scored, refit on its
  /// inliers (the refit below) and taken as the best model so far; taken outright (no sample
  /// drawn) when the refit explains all n points, else a sample must beat it. Points that were
  /// inliers last frame are the likeliest ones now: 20 samples of 8 often miss every all-inlier
  /// sample in noise and keep a model that passes a wrong track and rejects good ones.
  const Mat3* prior{nullptr};
  bool all_points_first{false}; ///< before any sample, the least-squares model of all n points:
                                ///< taken (no sample drawn, iterations 0) when every point is
                                ///< its inlier. That is the model a run ends with once a sample
                                ///< takes every point (its refit on all n: the same estimator on
                                ///< the same points); otherwise the run goes on as without it
  /// With all_points_first (RobustModel::Fundamental only): the caller's own
  /// estimate_fundamental_8pt_conditioned() of these same n points in this order, which returned
  /// Status::Ok, or null (the run computes it). Taken in place of that fit, with the same
  /// result: at a set change the navigator's selection view has already fitted the entered
  /// set's correspondences, a ~60-point fit of ~100 k instructions.
  const ConditionedFundamental* all_points_fit{nullptr};
  /// Local optimization (LO-RANSAC), once a run: the first sample that becomes the best model
  /// with at least half the points as inliers is refit on them at once (the refit below), so
  /// the adaptive stop counts the refit's inlier share, not the noisier sample's.
  bool local_refit{false};
};

/// Caller-owned working arrays of `capacity` entries each (a RobustWorkspace<N>, or the memory
/// matcher's own).
struct RobustScratch {
  std::uint8_t* inlier;       ///< current candidate's inliers
  std::uint8_t* best_inlier;  ///< best model's inliers (the result)
  std::uint16_t* order;       ///< sampling permutation
  Vec2* fit_a;                ///< inliers gathered for the refit
  Vec2* fit_b;
  Count capacity;
};

template <Count N>
struct RobustWorkspace {
  static_assert(N >= 8 && N <= 65535, "16-bit sample indices");
  std::uint8_t inlier[N];
  std::uint8_t best_inlier[N];
  std::uint16_t order[N];
  Vec2 fit_a[N];
  Vec2 fit_b[N];
  RobustScratch scratch() { return RobustScratch{inlier, best_inlier, order, fit_a, fit_b, N}; }
};

struct RobustFit {
  Mat3 M{Mat3::Zero()};  ///< bHa or bFa; zero when no sample gave a model
  Count inliers{0};
  Count iterations{0};
  /// Fundamental matrix only: M's least-squares refit left in its conditioned frames
  /// (estimate_fundamental_8pt_conditioned() of the refit's points), and whether those points
  /// are exactly the ones flagged in ws.best_inlier (then cf is that function's result on the
  /// flagged correspondences in index order, bit for bit, and a caller needing it, e.g.
  /// estimate_affine_structure() on the inliers, can take it instead of fitting again).
  ConditionedFundamental cf{};
  bool cf_is_of_the_inliers{false};
};

/// Marks in `inlier` which of the n correspondences xa[i] <-> xb[i] fit M within `threshold`
/// (H: transfer error, points mapping behind rejected; F: Sampson distance); returns their count.
Count score_model(RobustModel kind, const Mat3& M, const Vec2* xa, const Vec2* xb, Count n, Real threshold,
                  std::uint8_t* inlier);

/// RANSAC of one model on xa <-> xb [0, n): minimal samples drawn by `rng` (partial Fisher-
/// Yates), at most max_iterations, stopping early once min_iterations ran and
/// (1 - w^s)^k <= 1 - confidence (w the best inlier share, s the sample size, k the iterations),
/// or as soon as a sample's model has all n points as inliers (a model is replaced only by one
/// with more inliers: the full budget would end with the same one; only `iterations` differs);
/// then the best model is refit on its inliers (least squares), twice at most, keeping a refit
/// only when it has at least as many inliers (no refit below params.refit_min_inliers).
/// Degenerate samples count against the budget. With params.all_points_first the least-squares
/// model of all n points is tried before any sample and taken when it explains all of them
/// (F: cf and cf_is_of_the_inliers set as after a refit; the generator is not drawn from).
/// Then params.prior, when given (see RobustParams::prior; taken: the generator is not drawn
/// from either). With params.local_refit, one sample's model is refit within the run (see there)
/// and the final refit is skipped while that refit is still the best model.
/// The best model's inlier flags end in ws.best_inlier. Returns inliers = 0 when n is below the
/// sample size or above ws.capacity.
RobustFit ransac_fit(RobustModel kind, const Vec2* xa, const Vec2* xb, Count n, const RobustParams& params,
                     math::Pcg32& rng, RobustScratch& ws);

}  // namespace vmnav::geometry
