// vmnav/core/memory/path_planning.hpp -- the image path from the visual memory (METHOD.md 1.3):
// shortest path in the graph (Dijkstra on fixed arrays), then the navigator's ImagePath
// psi_0..psi_N with point ids made consistent along the path by chaining verified matches.
//
// Track chaining (how the ids of the ImagePath are made): the images of the path are
// psi_0..psi_N (optionally the current view first and/or the desired view last, then the
// memory images of the node sequence). Every keypoint of psi_0 gets a label. For i = 0..N-1,
// the keypoints of psi_i and psi_{i+1} are matched and verified (matching.hpp); a keypoint of
// psi_{i+1} matched to a keypoint of psi_i inherits its label, every other keypoint of
// psi_{i+1} gets a fresh label. So a label is a chain of verified matches, and M_i (built by
// vmnav::build_point_sets from the labels shared by psi_i and psi_{i+1}) holds exactly the
// verified matches of the pair that are far enough from the border. Labels are unique within
// an image (matches are one-to-one). A wrong match that passes verification continues a chain
// with another physical point, just as on a real robot.
// New labels: PathLabeling::ChainFresh numbers them 0, 1, 2, ... along the path (a real robot;
// its tracker is initialized by matching the current view against psi_0). ChainNamedByDebugId
// (simulation): a fresh label is the keypoint's debug id when it is >= 0 and not yet used in
// that image, else kFreshLabelBase + a counter; so with correct matches every label equals the
// 3D point id the simulated tracker reports, and a wrong match shows up as a mislabeled point.
// The debug id only NAMES a chain; which keypoints are chained is decided by descriptors and
// geometry alone.
//
// No heap; the ImagePath (large) and the workspace are provided by the caller.
#pragma once

#include "vmnav/core/memory/localization.hpp"
#include "vmnav/core/memory/matching.hpp"
#include "vmnav/core/memory/memory_types.hpp"
#include "vmnav/core/nav/image_path.hpp"

namespace vmnav::memory {

/// A node sequence start .. goal, and its total weight.
struct NodePath {
  Count count{0};
  Count nodes[kMaxMemoryImages]{};
  Real cost{0};
};

/// Dijkstra, O(V^2 + V E) on the fixed arrays of the memory (no priority queue), undirected
/// edges with their weights. Ties: the node with the lowest index is settled first, and a
/// distance is only replaced by a strictly smaller one, so the result is deterministic.
/// Returns:
///   - Ok               out.nodes[0] = start, out.nodes[count-1] = goal (count = 1 if equal).
///   - NotLoaded        memory.valid is false.
///   - InvalidArgument  start or goal not in [0, image_count).
///   - NoPath           the goal is not reachable from the start.
/// On failure out = NodePath{} (count 0).
MemoryStatus shortest_path(const VisualMemory& memory, Count start, Count goal, NodePath& out);

enum class PathLabeling : std::uint8_t { ChainFresh, ChainNamedByDebugId };

/// Labels of fresh chains in ChainNamedByDebugId mode start here when the debug id is missing
/// or taken (debug ids of the simulation are far below it).
constexpr PointId kFreshLabelBase = PointId(1) << 30;

struct PathBuildParams {
  MatchParams match{};
  VerifyParams verify{};
  PathLabeling labeling{PathLabeling::ChainFresh};
  Real margin_px{40};   ///< build_point_sets margin (use the navigator's alpha_px), >= 0
};

/// What the path building found, per image / per pair (ground-truth columns need debug ids).
struct PathBuildReport {
  Count image_count{0};
  Count node[kMaxPathImages]{};          ///< memory node of psi_i; -1 for the first/last view
  Count verified[kMaxPathImages - 1]{};  ///< verified matches psi_i - psi_{i+1}
  Count set_size[kMaxPathImages - 1]{};  ///< |M_i| after the margin
  /// Chained keypoints of psi_i whose debug id differs from the debug id of the chain's
  /// previous keypoint (wrong matches that passed verification). 0 without debug ids.
  Count wrong_links[kMaxPathImages]{};
  Count first_failed_pair{-1};           ///< i of the pair that failed, -1 if none
};

struct PathBuildWorkspace {
  MatchWorkspace match{};
  MatchSet matches{};
  PointId label_prev[kMaxKeypointsPerImage]{};
  PointId label_cur[kMaxKeypointsPerImage]{};
  std::int32_t debug_prev[kMaxKeypointsPerImage]{};  ///< debug id of the labelled keypoint
};

/// Builds the navigator's ImagePath along `nodes`: psi = [first_view] + nodes + [last_view]
/// (either view may be null). Keypoints become PathImagePoints (label, (u, v)); the camera of
/// the path is the memory's; M_i = vmnav::build_point_sets(out, margin_px). Pair i is verified
/// with pair key (i << 32) ^ (node_i << 16) ^ node_{i+1} (node = 0xFFFF for a view).
/// Returns:
///   - Ok               `out` valid for Navigator::load (validate_image_path() == Ok).
///   - NotLoaded        memory.valid is false.
///   - InvalidArgument  nodes.count < 0 or > kMaxMemoryImages, a node out of range, or a
///                      parameter out of range.
///   - BadKeypoints     first_view / last_view count out of range or non-finite.
///   - PathTooShort     fewer than 2 images in total.
///   - PathTooLong      more than kMaxPathImages images.
///   - TooFewMatches / VerificationFailed  a consecutive pair cannot be verified
///                      (report.first_failed_pair says which).
///   - PathSetTooSmall  build_point_sets left some M_i with < 4 points.
///   - PathBuildFailed  build_point_sets failed otherwise.
/// On failure out.image_count = 0 (Navigator::load refuses it).
MemoryStatus build_image_path(const VisualMemory& memory, const NodePath& nodes,
                              const KeypointList* first_view, const KeypointList* last_view,
                              const PathBuildParams& params, PathBuildWorkspace& ws,
                              ImagePath& out, PathBuildReport& report);

struct PlanParams {
  LocalizeParams localize{};
  PathBuildParams path{};
  bool include_current_view{true};  ///< psi_0 = the current view (else the localized image)
};

struct PlanWorkspace {
  LocalizeWorkspace localize{};
  PathBuildWorkspace path{};
};

struct PlanResult {
  LocalizationResult localization{};
  NodePath nodes{};
  PathBuildReport report{};
};

/// The whole robot-side planning step (boot, or re-planning after the interest set is lost):
/// localize `current_view`, Dijkstra from its node to goal_node, build_image_path with the
/// current view as psi_0 (if include_current_view) and the goal's memory image as psi_N.
/// Returns the first failing step's status (localize, shortest_path, build_image_path);
/// InvalidArgument if goal_node is out of range. On failure out.image_count = 0.
MemoryStatus plan_from_view(const VisualMemory& memory, const KeypointList& current_view,
                            Count goal_node, const PlanParams& params, PlanWorkspace& ws,
                            ImagePath& out, PlanResult& result);

}  // namespace vmnav::memory
