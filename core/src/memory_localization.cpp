// Localization by image retrieval in the visual memory (localization.hpp).
#include "vmnav/core/memory/localization.hpp"

#include <cmath>

namespace vmnav::memory {

MemoryStatus localize(const VisualMemory& memory, const KeypointList& query,
                      const LocalizeParams& params, LocalizeWorkspace& ws, LocalizationResult& out) {
  out = LocalizationResult{};
  if (!memory.valid) return MemoryStatus::NotLoaded;
  if (check_params(params.match) != MemoryStatus::Ok || check_params(params.verify) != MemoryStatus::Ok)
    return MemoryStatus::InvalidArgument;
  if (params.candidates < 1 || params.min_verified_matches < 1 || !is_finite(params.min_score) ||
      params.min_score < 0 || params.min_score > 1 || !is_finite(params.tie_tolerance) ||
      params.tie_tolerance < 0 || params.tie_tolerance >= 1)
    return MemoryStatus::InvalidArgument;
  if (validate_keypoints(query) != MemoryStatus::Ok) return MemoryStatus::BadKeypoints;
  const Count n_images = memory.image_count;  // <= kMaxMemoryImages: memory is valid

  // Stage 1: raw descriptor matches against every image.
  for (Count j = 0; j < n_images; ++j) {
    const MemoryStatus s = match_descriptors(query, memory.images[j], params.match, ws.match, ws.matches);
    ws.raw_count[j] = s == MemoryStatus::Ok ? ws.matches.count : 0;
  }
  // The `candidates` images with the most raw matches (lowest index on ties), by selection.
  const Count n_cand = params.candidates < n_images ? params.candidates : n_images;
  for (Count c = 0; c < n_cand; ++c) {
    Count pick = -1;
    for (Count j = 0; j < n_images; ++j) {
      bool taken = false;
      for (Count q = 0; q < c; ++q) taken = taken || ws.candidate[q] == j;
      if (taken) continue;
      if (pick < 0 || ws.raw_count[j] > ws.raw_count[pick]) pick = j;
    }
    ws.candidate[c] = pick;
  }

  // Stage 2: geometric verification of the candidates. Candidates within tie_tolerance of
  // the most verified matches are equally similar by content; among them the closest
  // viewpoint wins: the smallest mean displacement of the verified keypoints [px].
  Count best = -1, best_verified = 0, second = -1, second_verified = 0;
  Real best_disp = 0;
  GeometryModel best_model = GeometryModel::Homography;
  for (Count c = 0; c < n_cand; ++c) {
    const Count j = ws.candidate[c];
    VerifyResult vr;
    const MemoryStatus s = match_and_verify(query, memory.images[j], static_cast<std::uint64_t>(j),
                                            params.match, params.verify, ws.match, ws.matches, vr);
    const Count v = s == MemoryStatus::Ok ? vr.inliers : 0;
    ws.verified[c] = v;
    Real disp = 0;
    for (Count m = 0; m < ws.matches.count; ++m) {
      const Keypoint& qa = query.points[ws.matches.matches[m].a];
      const Keypoint& mb = memory.images[j].points[ws.matches.matches[m].b];
      const Real du = static_cast<Real>(qa.u) - static_cast<Real>(mb.u);
      const Real dv = static_cast<Real>(qa.v) - static_cast<Real>(mb.v);
      disp += std::sqrt(du * du + dv * dv);
    }
    ws.displacement[c] = v > 0 ? disp / static_cast<Real>(v) : Real(0);
    if (v > best_verified) {
      best_verified = v;
      best_model = vr.model;
    }
  }
  // The most verified matches, scaled by (1 - tie_tolerance), is the bar for "as similar".
  const Real bar = (1 - params.tie_tolerance) * static_cast<Real>(best_verified);
  for (Count c = 0; c < n_cand && best_verified > 0; ++c) {
    const Count v = ws.verified[c];
    if (v == 0 || static_cast<Real>(v) < bar) continue;
    const Count j = ws.candidate[c];
    const Real d = ws.displacement[c];
    if (best < 0 || d < best_disp || (d == best_disp && (v > ws.verified[best] || (v == ws.verified[best] && j < ws.candidate[best])))) {
      best = c;
      best_disp = d;
    }
  }
  for (Count c = 0; c < n_cand; ++c) {  // runner-up: the most verified among the others
    if (c == best || ws.verified[c] == 0) continue;
    if (second < 0 || ws.verified[c] > second_verified) {
      second = c;
      second_verified = ws.verified[c];
    }
  }
  if (best >= 0) {
    best_verified = ws.verified[best];
    best = ws.candidate[best];
  }
  if (second >= 0) second = ws.candidate[second];
  if (best < 0) {
    out.best_candidate = n_cand > 0 ? ws.candidate[0] : -1;
    out.raw_matches = n_cand > 0 ? ws.raw_count[ws.candidate[0]] : 0;
    return MemoryStatus::NotLocalized;
  }
  const Count smaller = query.count < memory.images[best].count ? query.count : memory.images[best].count;
  out.best_candidate = best;
  out.raw_matches = ws.raw_count[best];
  out.verified_matches = best_verified;
  out.score = smaller > 0 ? static_cast<Real>(best_verified) / static_cast<Real>(smaller) : Real(0);
  out.runner_up = second;
  out.runner_up_verified = second_verified;
  out.model = best_model;
  out.mean_displacement_px = best_disp;
  if (best_verified < params.min_verified_matches || out.score < params.min_score)
    return MemoryStatus::NotLocalized;
  out.node = best;
  return MemoryStatus::Ok;
}

}  // namespace vmnav::memory
