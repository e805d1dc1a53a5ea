// vmnav/core/memory/matching.hpp -- keypoint matching between two images: descriptor matching
// (Hamming distance, ratio test, mutual check), then geometric verification by a robust
// estimator (RANSAC with a fixed iteration budget and the seeded generator below) over the
// core's homography (4-point DLT) and fundamental matrix (8-point) estimators.
//
// Deterministic: the same inputs and seed give the same matches on every target; the seed is
// mixed with the caller's pair key so a pair's result does not depend on the call order.
// No heap; the working arrays live in a caller-provided MatchWorkspace (~9 kB by default).
#pragma once

#include <cstdint>

#include "vmnav/core/math/random.hpp"
#include "vmnav/core/memory/memory_types.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::memory {

// The generator and seed mixer are the core's (math/random.hpp); the RANSAC is
// geometry/robust.hpp, run on this workspace's arrays.
using math::mix64;
using math::Pcg32;

/// One match: keypoint index in image a, keypoint index in image b, Hamming distance.
struct Match {
  std::uint16_t a{0};
  std::uint16_t b{0};
  std::uint16_t distance{0};
};

/// A set of one-to-one matches between two keypoint lists, in increasing order of `a`.
struct MatchSet {
  Count count{0};
  Match matches[kMaxKeypointsPerImage];
};

struct MatchParams {
  Count max_distance{64};   ///< a match needs Hamming distance <= this (of 256 bits)
  Real ratio{Real(0.8)};    ///< ... and best < ratio x second best (Lowe's ratio test), (0, 1]
  bool mutual{true};        ///< ... and a is also b's nearest keypoint in a
};

/// Working memory of matching and verification (members, not stack: 16 KiB M7 stack budget).
struct MatchWorkspace {
  std::int32_t best_of_a[kMaxKeypointsPerImage];     ///< nearest b of each a (-1: none)
  std::uint16_t best_dist_a[kMaxKeypointsPerImage];
  std::uint16_t second_dist_a[kMaxKeypointsPerImage];
  std::int32_t best_of_b[kMaxKeypointsPerImage];     ///< nearest a of each b (-1: none)
  std::uint16_t best_dist_b[kMaxKeypointsPerImage];
  Vec2 xa[kMaxKeypointsPerImage];                    ///< matched pixels in a
  Vec2 xb[kMaxKeypointsPerImage];                    ///< matched pixels in b
  std::uint8_t inlier[kMaxKeypointsPerImage];        ///< current candidate's inliers
  std::uint8_t best_inlier[kMaxKeypointsPerImage];   ///< best model's inliers
  std::uint16_t order[kMaxKeypointsPerImage];        ///< sampling permutation
  Vec2 fit_a[kMaxKeypointsPerImage];                 ///< inliers gathered for the refit
  Vec2 fit_b[kMaxKeypointsPerImage];
};


/// Descriptor matching of every keypoint of a against every keypoint of b (O(|a| |b|)).
/// A pair (ka, kb) is a match when kb is ka's nearest keypoint in b (the lowest index among
/// equal distances), its distance <= max_distance, best < ratio x second best (when b has a
/// second keypoint), and, if mutual, ka is kb's nearest in a. Without the mutual check, when
/// several a choose the same b, the closest (then the lowest a) keeps it: matches are
/// always one-to-one.
/// Returns:
///   - Ok               `out` holds the matches (possibly 0).
///   - InvalidArgument  max_distance outside [0, 256] or ratio not in (0, 1].
///   - BadKeypoints     a count out of [0, kMaxKeypointsPerImage].
/// On failure out.count = 0.
MemoryStatus match_descriptors(const KeypointList& a, const KeypointList& b,
                               const MatchParams& params, MatchWorkspace& ws, MatchSet& out);

enum class GeometryModel : std::uint8_t {
  Homography,   ///< x_b ~ bHa x_a: planar scene or pure rotation (4-point samples)
  Fundamental,  ///< x_b^T bFa x_a = 0: general scene (8-point samples)
  Best,         ///< both; keep the one with more inliers (the homography on ties)
};

struct VerifyParams {
  GeometryModel model{GeometryModel::Best};
  Count max_iterations{200};   ///< per model; the fixed budget, in [1, 100000]
  Count min_iterations{20};    ///< the adaptive stop waits for this many, <= max (a model
                               ///< with every match an inlier ends a model's run at once)
  Real confidence{Real(0.999)};///< adaptive stop: P(an all-inlier sample was drawn), in (0, 1)
  Real threshold_px{2};        ///< inlier: transfer error (H) / Sampson distance (F) < this [px]
  Count min_inliers{12};       ///< fewer verified matches: VerificationFailed, >= 4 (>= 8 for F)
  std::uint64_t seed{0x766D6E61760001ull};  ///< mixed with the caller's pair key
};

/// Parameter checks shared by every function that takes these parameters.
/// Returns Ok or InvalidArgument (ranges: see the struct members).
MemoryStatus check_params(const MatchParams& params);
MemoryStatus check_params(const VerifyParams& params);

struct VerifyResult {
  GeometryModel model{GeometryModel::Homography};  ///< the model kept
  Mat3 bXa{Mat3::Zero()};     ///< bHa or bFa (pixel coordinates), 0 on failure
  Count inliers{0};           ///< verified matches
  Count input_matches{0};     ///< matches before verification
  Count iterations{0};        ///< RANSAC iterations run (both models)
};

/// Geometric verification of `matches` between a and b: RANSAC over the chosen model(s) with
/// minimal samples drawn by Pcg32(mix64(seed ^ pair_key)), at most max_iterations per model,
/// stopping early once min_iterations ran and (1 - w^s)^k <= 1 - confidence (w the best
/// inlier share, s the sample size, k the iterations run) or at the first model with every
/// match an inlier (with model Best, F is then not run: it could not win). The best model is refit on all its
/// inliers (least squares) and the inliers recomputed, twice at most, keeping the refit only
/// when it has at least as many inliers. Degenerate samples count against the budget.
/// On Ok, `matches` keeps only the verified matches (order kept).
/// Returns:
///   - Ok                 result.inliers >= min_inliers.
///   - InvalidArgument    a parameter out of range (see VerifyParams).
///   - BadKeypoints       a match index out of its list, or a list count out of range.
///   - TooFewMatches      fewer matches than min_inliers (or than the model's sample).
///   - VerificationFailed no model reached min_inliers within the budget.
/// On failure matches.count = 0 and result = VerifyResult{} except input_matches / iterations.
MemoryStatus verify_matches(const KeypointList& a, const KeypointList& b, std::uint64_t pair_key,
                            const VerifyParams& params, MatchWorkspace& ws, MatchSet& matches,
                            VerifyResult& result);

/// match_descriptors() then verify_matches(): the verified matches of two images.
/// Same statuses as both (TooFewMatches when the descriptor stage leaves too few).
MemoryStatus match_and_verify(const KeypointList& a, const KeypointList& b, std::uint64_t pair_key,
                              const MatchParams& match_params, const VerifyParams& verify_params,
                              MatchWorkspace& ws, MatchSet& matches, VerifyResult& result);

}  // namespace vmnav::memory
