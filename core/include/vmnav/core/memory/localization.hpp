// vmnav/core/memory/localization.hpp -- qualitative localization by image retrieval
// (METHOD.md 1.2): which memory image is the current camera view most similar to?
//
// Two stages: (1) descriptor matching of the query against every memory image (cheap,
// O(images x keypoints^2) popcounts), the `candidates` images with the most raw matches kept;
// (2) geometric verification (matching.hpp) of those candidates only. Every candidate with
// at least (1 - tie_tolerance) x the most verified matches is "as similar" by content (views
// of a small object often all see the same points); among them the node is the one with the
// smallest mean image displacement of its verified matches (the closest viewpoint), then the
// most verified matches, then the lowest index.
// No heap; workspace provided by the caller.
#pragma once

#include "vmnav/core/memory/matching.hpp"
#include "vmnav/core/memory/memory_types.hpp"

namespace vmnav::memory {

struct LocalizeParams {
  MatchParams match{};
  VerifyParams verify{};
  Count candidates{8};             ///< images verified after the descriptor stage, >= 1
  Real tie_tolerance{Real(0.1)};   ///< share of the best verified count that still ties, [0, 1)
  Count min_verified_matches{15};  ///< below: NotLocalized, >= 1
  Real min_score{Real(0.2)};       ///< below: NotLocalized, in [0, 1]
};

/// score = verified matches / min(query count, image count), in [0, 1]: the share of the
/// smaller view explained by the verified geometry.
struct LocalizationResult {
  Count node{-1};               ///< the memory image of the current view, -1 if not localized
  Count verified_matches{0};    ///< of `node` (of the best candidate if not localized)
  Real score{0};                ///< of `node` (of the best candidate if not localized)
  Count best_candidate{-1};     ///< the best verified candidate even when not localized
  Count raw_matches{0};         ///< descriptor matches of best_candidate before verification
  Count runner_up{-1};          ///< second-best verified candidate (-1: none): ambiguity check
  Count runner_up_verified{0};
  GeometryModel model{GeometryModel::Homography};  ///< of the candidate with the most matches
  Real mean_displacement_px{0}; ///< mean |x_query - x_node| of the verified matches of `node`
};

struct LocalizeWorkspace {
  MatchWorkspace match{};
  MatchSet matches{};
  Count raw_count[kMaxMemoryImages]{};   ///< descriptor matches of each image
  Count candidate[kMaxMemoryImages]{};   ///< indices of the images to verify
  Count verified[kMaxMemoryImages]{};    ///< verified matches of each candidate
  Real displacement[kMaxMemoryImages]{}; ///< mean displacement of each candidate [px]
};

/// Localizes `query` in `memory` (cost: image_count descriptor matchings + `candidates`
/// verifications). The pair key of the verification of image j is j, so the
/// result does not depend on which other images were candidates.
/// Returns:
///   - Ok               out.node >= 0 with >= min_verified_matches and score >= min_score.
///   - NotLoaded        memory.valid is false.
///   - InvalidArgument  a parameter out of range (also those of match / verify).
///   - BadKeypoints     the query's count is out of range or a coordinate is not finite.
///   - NotLocalized     no candidate passed both thresholds (out.node = -1; the best
///                      candidate's figures are still reported for diagnostics).
/// On NotLoaded / InvalidArgument / BadKeypoints out = LocalizationResult{}.
MemoryStatus localize(const VisualMemory& memory, const KeypointList& query,
                      const LocalizeParams& params, LocalizeWorkspace& ws, LocalizationResult& out);

}  // namespace vmnav::memory
