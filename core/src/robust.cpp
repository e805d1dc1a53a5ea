// RANSAC over the homography and fundamental-matrix estimators (robust.hpp).
#include "vmnav/core/geometry/robust.hpp"

#include "vmnav/core/geometry/conditioning.hpp"
#include "vmnav/core/geometry/fundamental.hpp"
#include "vmnav/core/geometry/homography.hpp"

namespace vmnav::geometry {
namespace {

// The model of n correspondences; for F also its conditioned form (RobustFit::cf) in *cf when
// given (estimate_fundamental_8pt() is these two steps).
Status estimate(RobustModel kind, const Vec2* xa, const Vec2* xb, Count n, Mat3& M,
                ConditionedFundamental* cf = nullptr) {
  if (kind == RobustModel::Homography) {
    // The minimal sample in closed form; refits (n > 4) by the DLT.
    return n == 4 ? estimate_homography_4pt(xa, xb, M) : estimate_homography_dlt(xa, xb, n, M);
  }
  // The minimal sample (n = 8, the only call without cf): a hypothesis, rank 8 certified or
  // skipped (no SVD; see fundamental.hpp). Refits keep the conditioned F.
  if (cf == nullptr) return estimate_fundamental_hypothesis(xa, xb, M);
  const Status s = estimate_fundamental_8pt_conditioned(xa, xb, n, *cf);
  return s == Status::Ok ? decondition_fundamental(*cf, M) : s;
}

/// (1 - w^s)^k <= 1 - confidence: the chance that no all-inlier sample was drawn in k
/// iterations is small enough. Exponentiation by squaring (no log).
bool confident(Real w, Count s, Count k, Real confidence) {
  Real ws_pow = 1;
  for (Count j = 0; j < s; ++j) ws_pow *= w;
  Real base = 1 - ws_pow, fail = 1;
  for (Count e = k; e > 0; e >>= 1) {  // <= 31 rounds
    if (e & 1) fail *= base;
    base *= base;
  }
  return fail <= 1 - confidence;
}

// score_model(), stopping as soon as the count cannot exceed must_beat any more (then the
// count returned is <= must_beat and the flags after that point are not written): RANSAC
// replaces its best model only by one with more inliers, so a hopeless sample is not scored
// to the end. must_beat < 0: every point scored.
Count score_model_to_beat(RobustModel kind, const Mat3& M, const Vec2* xa, const Vec2* xb, Count n, Real threshold,
                          std::uint8_t* inlier, Count must_beat) {
  const Real thr2 = threshold * threshold;
  Count count = 0;
  for (Count i = 0; i < n; ++i) {
    if (count + (n - i) <= must_beat) return count;
    const Vec3 ha = homogeneous(xa[i]);
    bool in = false;
    if (kind == RobustModel::Homography) {
      const Vec3 p = M * ha;
      // w > 0: the point maps in front (the estimator's sign convention), and no division by ~0.
      if (p.z() > 0) {
        const Real du = p.x() / p.z() - xb[i].x();
        const Real dv = p.y() / p.z() - xb[i].y();
        const Real e2 = du * du + dv * dv;
        in = is_finite(e2) && e2 < thr2;
      }
    } else {
      // Sampson distance: first-order geometric distance to the epipolar constraint.
      const Vec3 hb = homogeneous(xb[i]);
      const Vec3 Fa = M * ha;
      const Vec3 Ftb = M.transpose() * hb;
      const Real e = hb.dot(Fa);
      const Real den = Fa.x() * Fa.x() + Fa.y() * Fa.y() + Ftb.x() * Ftb.x() + Ftb.y() * Ftb.y();
      if (den > 0) {
        const Real d2 = e * e / den;
        in = is_finite(d2) && d2 < thr2;
      }
    }
    inlier[i] = in ? 1u : 0u;
    count += in ? 1 : 0;
  }
  return count;
}

// Least-squares refit of fit's model on its inliers (ws.best_inlier; the minimal sample's
// model is noisier), twice at most, keeping a refit only when it has at least as many inliers.
// True when a refit was kept (fit.M is then a least-squares model).
bool refit_on_inliers(RobustModel kind, const Vec2* xa, const Vec2* xb, Count n, const RobustParams& p,
                      RobustScratch& ws, RobustFit& fit) {
  bool kept = false;
  const Count s = kind == RobustModel::Homography ? 4 : 8;
  for (Count round = 0; round < 2 && fit.inliers >= s && fit.inliers >= p.refit_min_inliers; ++round) {
    Count m = 0;
    for (Count i = 0; i < n; ++i)
      if (ws.best_inlier[i]) {
        ws.fit_a[m] = xa[i];
        ws.fit_b[m] = xb[i];
        ++m;
      }
    Mat3 M;
    ConditionedFundamental cf;
    if (estimate(kind, ws.fit_a, ws.fit_b, m, M, &cf) != Status::Ok) break;
    const Count c = score_model(kind, M, xa, xb, n, p.threshold, ws.inlier);
    if (c < fit.inliers) break;
    const bool grew = c > fit.inliers;
    fit.inliers = c;
    fit.M = M;
    bool same_points = kind == RobustModel::Fundamental;
    for (Count i = 0; i < n; ++i) {
      same_points = same_points && ws.best_inlier[i] == ws.inlier[i];
      ws.best_inlier[i] = ws.inlier[i];
    }
    fit.cf = cf;
    fit.cf_is_of_the_inliers = same_points;
    kept = true;
    if (!grew) break;
  }
  return kept;
}

}  // namespace

Count score_model(RobustModel kind, const Mat3& M, const Vec2* xa, const Vec2* xb, Count n, Real threshold,
                  std::uint8_t* inlier) {
  return score_model_to_beat(kind, M, xa, xb, n, threshold, inlier, -1);
}

RobustFit ransac_fit(RobustModel kind, const Vec2* xa, const Vec2* xb, Count n, const RobustParams& p,
                     math::Pcg32& rng, RobustScratch& ws) {
  RobustFit fit;
  const Count s = kind == RobustModel::Homography ? 4 : 8;
  if (n < s || n > ws.capacity) return fit;
  if (p.all_points_first) {
    Mat3 M;
    ConditionedFundamental cf{};
    // The caller's fit of these points: estimate() is these two steps.
    const bool given = kind == RobustModel::Fundamental && p.all_points_fit != nullptr;
    if (given) cf = *p.all_points_fit;
    if ((given ? decondition_fundamental(cf, M) : estimate(kind, xa, xb, n, M, &cf)) == Status::Ok &&
        score_model_to_beat(kind, M, xa, xb, n, p.threshold, ws.best_inlier, n - 1) == n) {
      fit.M = M;
      fit.inliers = n;
      fit.cf = cf;
      fit.cf_is_of_the_inliers = kind == RobustModel::Fundamental;
      return fit;
    }
  }
  // The prior, refit: the best model so far (a sample must beat it), or the result.
  bool best_is_refit = false;
  if (p.prior != nullptr) {
    const Count c = score_model(kind, *p.prior, xa, xb, n, p.threshold, ws.best_inlier);
    if (c >= s) {
      fit.inliers = c;
      fit.M = *p.prior;
      refit_on_inliers(kind, xa, xb, n, p, ws, fit);
      if (fit.inliers == n) return fit;
      best_is_refit = true;
    }
  }
  for (Count i = 0; i < n; ++i) ws.order[i] = static_cast<std::uint16_t>(i);
  bool local_refit_done = false;
  Vec2 sa[8], sb[8];
  for (Count it = 0; it < p.max_iterations; ++it) {
    ++fit.iterations;
    // Partial Fisher-Yates: the first s entries of `order` become a uniform random sample.
    for (Count j = 0; j < s; ++j) {
      const Count r = j + static_cast<Count>(rng.below(static_cast<std::uint32_t>(n - j)));
      const std::uint16_t t = ws.order[j];
      ws.order[j] = ws.order[r];
      ws.order[r] = t;
      sa[j] = xa[ws.order[j]];
      sb[j] = xb[ws.order[j]];
    }
    Mat3 M;
    if (estimate(kind, sa, sb, s, M) == Status::Ok) {
      const Count c = score_model_to_beat(kind, M, xa, xb, n, p.threshold, ws.inlier, fit.inliers);
      if (c > fit.inliers) {
        fit.inliers = c;
        fit.M = M;
        best_is_refit = false;
        fit.cf_is_of_the_inliers = false;  // cf is an earlier refit's (prior, local), not of M
        for (Count i = 0; i < n; ++i) ws.best_inlier[i] = ws.inlier[i];
        if (p.local_refit && !local_refit_done && 2 * c >= n) {
          local_refit_done = true;
          best_is_refit = refit_on_inliers(kind, xa, xb, n, p, ws, fit);
        }
      }
    }
    // Every point an inlier: no later sample can replace this model (that takes strictly more
    // inliers), so the rest of the budget, min_iterations included, would end with this one.
    if (fit.inliers == n) break;
    if (it + 1 >= p.min_iterations && fit.inliers > 0 &&
        confident(static_cast<Real>(fit.inliers) / static_cast<Real>(n), s, it + 1, p.confidence))
      break;
  }
  // The best sample's model refit (the prior's was, when no sample beat it).
  if (!best_is_refit) refit_on_inliers(kind, xa, xb, n, p, ws, fit);
  return fit;
}

}  // namespace vmnav::geometry
