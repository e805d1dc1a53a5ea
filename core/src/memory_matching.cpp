// Descriptor matching and RANSAC verification of the visual memory (matching.hpp).
#include "vmnav/core/memory/matching.hpp"

#include "vmnav/core/geometry/robust.hpp"

namespace vmnav::memory {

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

using geometry::RobustModel;

geometry::RobustScratch scratch_of(MatchWorkspace& ws) {
  return geometry::RobustScratch{ws.inlier, ws.best_inlier, ws.order, ws.fit_a, ws.fit_b, kMaxKeypointsPerImage};
}

geometry::RobustParams robust_params(const VerifyParams& p) {
  geometry::RobustParams r;
  r.max_iterations = p.max_iterations;
  r.min_iterations = p.min_iterations;
  r.confidence = p.confidence;
  r.threshold = p.threshold_px;
  return r;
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
  geometry::RobustFit h, f;
  geometry::RobustScratch scratch = scratch_of(ws);
  const geometry::RobustParams rp = robust_params(params);
  if (params.model != GeometryModel::Fundamental)
    h = geometry::ransac_fit(RobustModel::Homography, ws.xa, ws.xb, n, rp, rng, scratch);
  // F's run overwrites ws.best_inlier; if h wins, its flags are recomputed below (cheaper
  // than a second flag array). A homography with every match an inlier cannot lose (F must
  // have more): F is not run, and ws.best_inlier still holds h's flags (all set).
  const bool h_took_all = params.model == GeometryModel::Best && h.inliers == n;
  if (params.model != GeometryModel::Homography && !h_took_all)
    f = geometry::ransac_fit(RobustModel::Fundamental, ws.xa, ws.xb, n, rp, rng, scratch);
  result.iterations = h.iterations + f.iterations;
  // The homography wins ties: it is the stronger constraint (a point, not a line).
  const bool use_f = params.model == GeometryModel::Fundamental ||
                     (params.model == GeometryModel::Best && f.inliers > h.inliers);
  const geometry::RobustFit& best = use_f ? f : h;
  if (best.inliers < params.min_inliers) return fail(MemoryStatus::VerificationFailed);
  if (!use_f && params.model == GeometryModel::Best && !h_took_all) {
    geometry::score_model(RobustModel::Homography, h.M, ws.xa, ws.xb, n, params.threshold_px, ws.inlier);  // h's flags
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
