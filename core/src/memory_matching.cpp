// Descriptor matching and RANSAC verification of the visual memory (matching.hpp).
#include "vmnav/core/memory/matching.hpp"

#include "vmnav/core/geometry/conditioning.hpp"
#include "vmnav/core/geometry/fundamental.hpp"
#include "vmnav/core/geometry/homography.hpp"

namespace vmnav::memory {

void Pcg32::reseed(std::uint64_t seed, std::uint64_t stream) {
  state_ = 0;
  inc_ = (stream << 1) | 1u;  // the LCG increment must be odd
  next();
  state_ += seed;
  next();
}

std::uint32_t Pcg32::next() {
  const std::uint64_t old = state_;
  state_ = old * 6364136223846793005ull + inc_;
  const std::uint32_t xorshifted = static_cast<std::uint32_t>(((old >> 18) ^ old) >> 27);
  const std::uint32_t rot = static_cast<std::uint32_t>(old >> 59);
  return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

std::uint32_t Pcg32::below(std::uint32_t n) {
  return static_cast<std::uint32_t>((static_cast<std::uint64_t>(next()) * n) >> 32);
}

std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

MemoryStatus check_params(const MatchParams& p) {
  if (p.max_distance < 0 || p.max_distance > kDescriptorBits) return MemoryStatus::InvalidArgument;
  if (!is_finite(p.ratio) || !(p.ratio > 0) || p.ratio > 1) return MemoryStatus::InvalidArgument;
  return MemoryStatus::Ok;
}

MemoryStatus check_params(const VerifyParams& p) {
  if (p.model != GeometryModel::Homography && p.model != GeometryModel::Fundamental &&
      p.model != GeometryModel::Best)
    return MemoryStatus::InvalidArgument;
  if (p.max_iterations < 1 || p.max_iterations > 100000) return MemoryStatus::InvalidArgument;
  if (p.min_iterations < 0 || p.min_iterations > p.max_iterations) return MemoryStatus::InvalidArgument;
  if (!is_finite(p.confidence) || !(p.confidence > 0) || !(p.confidence < 1))
    return MemoryStatus::InvalidArgument;
  if (!is_finite(p.threshold_px) || !(p.threshold_px > 0)) return MemoryStatus::InvalidArgument;
  const Count floor = p.model == GeometryModel::Fundamental ? 8 : 4;
  if (p.min_inliers < floor || p.min_inliers > kMaxKeypointsPerImage) return MemoryStatus::InvalidArgument;
  return MemoryStatus::Ok;
}

namespace {

constexpr std::uint16_t kNoDistance = 0xFFFF;

bool count_ok(const KeypointList& l) { return l.count >= 0 && l.count <= kMaxKeypointsPerImage; }

}  // namespace

MemoryStatus match_descriptors(const KeypointList& a, const KeypointList& b,
                               const MatchParams& params, MatchWorkspace& ws, MatchSet& out) {
  out.count = 0;
  const MemoryStatus ps = check_params(params);
  if (ps != MemoryStatus::Ok) return ps;
  if (!count_ok(a) || !count_ok(b)) return MemoryStatus::BadKeypoints;

  for (Count kb = 0; kb < b.count; ++kb) {
    ws.best_of_b[kb] = -1;
    ws.best_dist_b[kb] = kNoDistance;
  }
  // One pass over the distance matrix: nearest and second nearest of every a, nearest of
  // every b (strict < keeps the lowest index among ties).
  for (Count ka = 0; ka < a.count; ++ka) {
    std::int32_t best = -1;
    std::uint16_t bd = kNoDistance, sd = kNoDistance;
    for (Count kb = 0; kb < b.count; ++kb) {
      const std::uint16_t d =
          static_cast<std::uint16_t>(hamming_distance(a.points[ka].descriptor, b.points[kb].descriptor));
      if (d < bd) {
        sd = bd;
        bd = d;
        best = kb;
      } else if (d < sd) {
        sd = d;
      }
      if (d < ws.best_dist_b[kb]) {
        ws.best_dist_b[kb] = d;
        ws.best_of_b[kb] = ka;
      }
    }
    ws.best_of_a[ka] = best;
    ws.best_dist_a[ka] = bd;
    ws.second_dist_a[ka] = sd;
  }

  // Descriptor tests of each a's nearest b.
  for (Count ka = 0; ka < a.count; ++ka) {
    const std::int32_t kb = ws.best_of_a[ka];
    if (kb < 0) continue;
    const std::uint16_t bd = ws.best_dist_a[ka], sd = ws.second_dist_a[ka];
    bool accept = static_cast<Count>(bd) <= params.max_distance;
    // Ratio test: an ambiguous nearest neighbour (a second one almost as close) is rejected.
    if (accept && sd != kNoDistance) accept = static_cast<Real>(bd) < params.ratio * static_cast<Real>(sd);
    if (accept && params.mutual) accept = ws.best_of_b[kb] == ka;
    if (!accept) ws.best_of_a[ka] = -1;
  }
  if (!params.mutual) {
    // One-to-one: each b goes to the closest a that chose it (lowest a among ties).
    for (Count kb = 0; kb < b.count; ++kb) ws.best_of_b[kb] = -1;
    for (Count ka = 0; ka < a.count; ++ka) {
      const std::int32_t kb = ws.best_of_a[ka];
      if (kb < 0) continue;
      const std::int32_t owner = ws.best_of_b[kb];
      if (owner < 0 || ws.best_dist_a[ka] < ws.best_dist_a[owner]) ws.best_of_b[kb] = ka;
    }
  }
  for (Count ka = 0; ka < a.count; ++ka) {
    const std::int32_t kb = ws.best_of_a[ka];
    if (kb < 0 || ws.best_of_b[kb] != ka) continue;
    Match& m = out.matches[out.count++];
    m.a = static_cast<std::uint16_t>(ka);
    m.b = static_cast<std::uint16_t>(kb);
    m.distance = ws.best_dist_a[ka];
  }
  return MemoryStatus::Ok;
}

namespace {

/// Marks the inliers of a model among the n correspondences ws.xa <-> ws.xb; returns their count.
Count score_model(GeometryModel kind, const Mat3& M, Count n, Real threshold_px, MatchWorkspace& ws) {
  const Real thr2 = threshold_px * threshold_px;
  Count count = 0;
  for (Count i = 0; i < n; ++i) {
    const Vec3 ha = homogeneous(ws.xa[i]);
    bool in = false;
    if (kind == GeometryModel::Homography) {
      const Vec3 p = M * ha;
      // w > 0: the point maps in front (the estimator's sign convention), and no division by ~0.
      if (p.z() > 0) {
        const Real du = p.x() / p.z() - ws.xb[i].x();
        const Real dv = p.y() / p.z() - ws.xb[i].y();
        const Real e2 = du * du + dv * dv;
        in = is_finite(e2) && e2 < thr2;
      }
    } else {
      // Sampson distance: first-order geometric distance to the epipolar constraint.
      const Vec3 hb = homogeneous(ws.xb[i]);
      const Vec3 Fa = M * ha;
      const Vec3 Ftb = M.transpose() * hb;
      const Real e = hb.dot(Fa);
      const Real den = Fa.x() * Fa.x() + Fa.y() * Fa.y() + Ftb.x() * Ftb.x() + Ftb.y() * Ftb.y();
      if (den > 0) {
        const Real d2 = e * e / den;
        in = is_finite(d2) && d2 < thr2;
      }
    }
    ws.inlier[i] = in ? 1u : 0u;
    count += in ? 1 : 0;
  }
  return count;
}

Status estimate(GeometryModel kind, const Vec2* xa, const Vec2* xb, Count n, Mat3& M) {
  return kind == GeometryModel::Homography ? estimate_homography_dlt(xa, xb, n, M)
                                           : estimate_fundamental_8pt(xa, xb, n, M);
}

/// (1 - w^s)^k <= 1 - confidence: the chance that no all-inlier sample was drawn in k
/// iterations is small enough. Exponentiation by squaring (no log).
bool confident(Real w, Count s, Count k, Real confidence) {
  Real ws_pow = 1;
  for (Count j = 0; j < s; ++j) ws_pow *= w;
  Real base = 1 - ws_pow, fail = 1;
  for (Count e = k; e > 0; e >>= 1) {  // <= 17 rounds for k <= 100000
    if (e & 1) fail *= base;
    base *= base;
  }
  return fail <= 1 - confidence;
}

struct ModelFit {
  Mat3 M{Mat3::Zero()};
  Count inliers{0};
  Count iterations{0};
};

/// RANSAC for one model over ws.xa/ws.xb[0..n); the best inlier flags end in ws.best_inlier.
ModelFit ransac(GeometryModel kind, Count n, const VerifyParams& p, Pcg32& rng, MatchWorkspace& ws) {
  ModelFit fit;
  const Count s = kind == GeometryModel::Homography ? 4 : 8;
  if (n < s) return fit;
  for (Count i = 0; i < n; ++i) ws.order[i] = static_cast<std::uint16_t>(i);
  Vec2 sa[8], sb[8];
  for (Count it = 0; it < p.max_iterations; ++it) {
    ++fit.iterations;
    // Partial Fisher-Yates: the first s entries of `order` become a uniform random sample.
    for (Count j = 0; j < s; ++j) {
      const Count r = j + static_cast<Count>(rng.below(static_cast<std::uint32_t>(n - j)));
      const std::uint16_t t = ws.order[j];
      ws.order[j] = ws.order[r];
      ws.order[r] = t;
      sa[j] = ws.xa[ws.order[j]];
      sb[j] = ws.xb[ws.order[j]];
    }
    Mat3 M;
    if (estimate(kind, sa, sb, s, M) == Status::Ok) {
      const Count c = score_model(kind, M, n, p.threshold_px, ws);
      if (c > fit.inliers) {
        fit.inliers = c;
        fit.M = M;
        for (Count i = 0; i < n; ++i) ws.best_inlier[i] = ws.inlier[i];
      }
    }
    if (it + 1 >= p.min_iterations && fit.inliers > 0 &&
        confident(static_cast<Real>(fit.inliers) / static_cast<Real>(n), s, it + 1, p.confidence))
      break;
  }
  // Least-squares refit on the inliers (the minimal sample's model is noisier).
  for (Count round = 0; round < 2 && fit.inliers >= s; ++round) {
    Count m = 0;
    for (Count i = 0; i < n; ++i)
      if (ws.best_inlier[i]) {
        ws.fit_a[m] = ws.xa[i];
        ws.fit_b[m] = ws.xb[i];
        ++m;
      }
    Mat3 M;
    if (estimate(kind, ws.fit_a, ws.fit_b, m, M) != Status::Ok) break;
    const Count c = score_model(kind, M, n, p.threshold_px, ws);
    if (c < fit.inliers) break;
    const bool grew = c > fit.inliers;
    fit.inliers = c;
    fit.M = M;
    for (Count i = 0; i < n; ++i) ws.best_inlier[i] = ws.inlier[i];
    if (!grew) break;
  }
  return fit;
}

}  // namespace

MemoryStatus verify_matches(const KeypointList& a, const KeypointList& b, std::uint64_t pair_key,
                            const VerifyParams& params, MatchWorkspace& ws, MatchSet& matches,
                            VerifyResult& result) {
  result = VerifyResult{};
  const Count n = matches.count;
  auto fail = [&](MemoryStatus s) {
    matches.count = 0;
    result.bXa.setZero();
    result.inliers = 0;
    return s;
  };
  const MemoryStatus ps = check_params(params);
  if (ps != MemoryStatus::Ok) return fail(ps);
  if (!count_ok(a) || !count_ok(b) || n < 0 || n > kMaxKeypointsPerImage)
    return fail(MemoryStatus::BadKeypoints);
  result.input_matches = n;
  for (Count i = 0; i < n; ++i) {
    const Match& m = matches.matches[i];
    if (m.a >= a.count || m.b >= b.count) return fail(MemoryStatus::BadKeypoints);
    ws.xa[i] = Vec2(static_cast<Real>(a.points[m.a].u), static_cast<Real>(a.points[m.a].v));
    ws.xb[i] = Vec2(static_cast<Real>(b.points[m.b].u), static_cast<Real>(b.points[m.b].v));
    if (!all_finite(ws.xa[i]) || !all_finite(ws.xb[i])) return fail(MemoryStatus::BadKeypoints);
  }
  const Count sample = params.model == GeometryModel::Fundamental ? 8 : 4;
  if (n < params.min_inliers || n < sample) return fail(MemoryStatus::TooFewMatches);

  Pcg32 rng(mix64(params.seed ^ pair_key));
  ModelFit h, f;
  if (params.model != GeometryModel::Fundamental) h = ransac(GeometryModel::Homography, n, params, rng, ws);
  // F's run overwrites ws.best_inlier; if h wins, its flags are recomputed below (cheaper
  // than a second flag array).
  if (params.model != GeometryModel::Homography) f = ransac(GeometryModel::Fundamental, n, params, rng, ws);
  result.iterations = h.iterations + f.iterations;
  // The homography wins ties: it is the stronger constraint (a point, not a line).
  const bool use_f = params.model == GeometryModel::Fundamental ||
                     (params.model == GeometryModel::Best && f.inliers > h.inliers);
  const ModelFit& best = use_f ? f : h;
  if (best.inliers < params.min_inliers) return fail(MemoryStatus::VerificationFailed);
  if (!use_f && params.model == GeometryModel::Best) {
    score_model(GeometryModel::Homography, h.M, n, params.threshold_px, ws);  // restores h's flags
    for (Count i = 0; i < n; ++i) ws.best_inlier[i] = ws.inlier[i];
  }
  Count kept = 0;
  for (Count i = 0; i < n; ++i)
    if (ws.best_inlier[i]) matches.matches[kept++] = matches.matches[i];
  matches.count = kept;
  result.model = use_f ? GeometryModel::Fundamental : GeometryModel::Homography;
  result.bXa = best.M;
  result.inliers = kept;
  return MemoryStatus::Ok;
}

MemoryStatus match_and_verify(const KeypointList& a, const KeypointList& b, std::uint64_t pair_key,
                              const MatchParams& match_params, const VerifyParams& verify_params,
                              MatchWorkspace& ws, MatchSet& matches, VerifyResult& result) {
  result = VerifyResult{};
  const MemoryStatus ms = match_descriptors(a, b, match_params, ws, matches);
  if (ms != MemoryStatus::Ok) return ms;
  return verify_matches(a, b, pair_key, verify_params, ws, matches, result);
}

}  // namespace vmnav::memory
