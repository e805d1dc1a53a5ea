// Shortest path in the memory graph and the navigator's ImagePath along it (path_planning.hpp).
#include "vmnav/core/memory/path_planning.hpp"

namespace vmnav::memory {

namespace {
// Dijkstra's arrays stay on the stack: 14 bytes per node (< 1 kB with the defaults).
static_assert(kMaxMemoryImages * (sizeof(Real) + sizeof(Count) + 2) <= 4096,
              "move Dijkstra's arrays into a workspace for larger memories");
}  // namespace

MemoryStatus shortest_path(const VisualMemory& memory, Count start, Count goal, NodePath& out) {
  out = NodePath{};
  if (!memory.valid) return MemoryStatus::NotLoaded;
  const Count n = memory.image_count;
  if (start < 0 || start >= n || goal < 0 || goal >= n) return MemoryStatus::InvalidArgument;

  Real dist[kMaxMemoryImages];
  Count prev[kMaxMemoryImages];
  bool done[kMaxMemoryImages];
  for (Count i = 0; i < n; ++i) {
    dist[i] = 0;
    prev[i] = -1;
    done[i] = false;
  }
  bool reached[kMaxMemoryImages];
  for (Count i = 0; i < n; ++i) reached[i] = false;
  reached[start] = true;

  for (Count round = 0; round < n; ++round) {
    // Settle the closest reached node (lowest index on ties): O(V).
    Count u = -1;
    for (Count i = 0; i < n; ++i)
      if (reached[i] && !done[i] && (u < 0 || dist[i] < dist[u])) u = i;
    if (u < 0 || u == goal) break;
    done[u] = true;
    // Relax every edge of u: O(E).
    for (Count e = 0; e < memory.edge_count; ++e) {
      const MemoryEdge& edge = memory.edges[e];
      Count v = -1;
      if (edge.a == u) v = edge.b;
      else if (edge.b == u) v = edge.a;
      if (v < 0 || done[v]) continue;
      const Real d = dist[u] + static_cast<Real>(edge.weight);
      if (!reached[v] || d < dist[v]) {
        reached[v] = true;
        dist[v] = d;
        prev[v] = u;
      }
    }
  }
  if (!reached[goal]) return MemoryStatus::NoPath;

  // Walk back goal -> start (at most n nodes), then reverse into out.
  Count count = 0;
  for (Count v = goal; v >= 0 && count < n; v = prev[v]) out.nodes[count++] = v;
  for (Count i = 0; i < count / 2; ++i) {
    const Count t = out.nodes[i];
    out.nodes[i] = out.nodes[count - 1 - i];
    out.nodes[count - 1 - i] = t;
  }
  out.count = count;
  out.cost = dist[goal];
  return MemoryStatus::Ok;
}

namespace {

/// Whether `label` is among labels[0..n).
bool label_used(const PointId* labels, Count n, PointId label) {
  for (Count k = 0; k < n; ++k)
    if (labels[k] == label) return true;
  return false;
}

struct Labeler {
  PathLabeling mode;
  PointId next_fresh;
  /// A label for a keypoint that starts a chain; `labels[0..n)` are the image's labels so far.
  PointId fresh(const Keypoint& kp, const PointId* labels, Count n) {
    if (mode == PathLabeling::ChainNamedByDebugId && kp.debug_id >= 0 && kp.debug_id < kFreshLabelBase &&
        !label_used(labels, n, kp.debug_id))
      return kp.debug_id;
    return next_fresh++;  // < kFreshLabelBase + kMaxPathImages * kMaxKeypointsPerImage
  }
};

void copy_image(const KeypointList& src, const PointId* labels, PathImage& dst) {
  dst.count = src.count;
  for (Count k = 0; k < src.count; ++k) {
    dst.points[k].id = labels[k];
    dst.points[k].u = src.points[k].u;  // both float: copied bit for bit
    dst.points[k].v = src.points[k].v;
  }
}

}  // namespace

MemoryStatus build_image_path(const VisualMemory& memory, const NodePath& nodes,
                              const KeypointList* first_view, const KeypointList* last_view,
                              const PathBuildParams& params, PathBuildWorkspace& ws,
                              ImagePath& out, PathBuildReport& report) {
  out.image_count = 0;
  report = PathBuildReport{};
  if (!memory.valid) return MemoryStatus::NotLoaded;
  if (nodes.count < 0 || nodes.count > kMaxMemoryImages) return MemoryStatus::InvalidArgument;
  for (Count i = 0; i < nodes.count; ++i)
    if (nodes.nodes[i] < 0 || nodes.nodes[i] >= memory.image_count) return MemoryStatus::InvalidArgument;
  if (check_params(params.match) != MemoryStatus::Ok || check_params(params.verify) != MemoryStatus::Ok ||
      !is_finite(params.margin_px) || params.margin_px < 0 ||
      (params.labeling != PathLabeling::ChainFresh && params.labeling != PathLabeling::ChainNamedByDebugId))
    return MemoryStatus::InvalidArgument;
  if ((first_view && validate_keypoints(*first_view) != MemoryStatus::Ok) ||
      (last_view && validate_keypoints(*last_view) != MemoryStatus::Ok))
    return MemoryStatus::BadKeypoints;
  const Count offset = first_view ? 1 : 0;
  const Count total = nodes.count + offset + (last_view ? 1 : 0);
  if (total < 2) return MemoryStatus::PathTooShort;
  if (total > kMaxPathImages) return MemoryStatus::PathTooLong;

  auto node_of = [&](Count i) -> Count {
    const Count j = i - offset;
    return (j >= 0 && j < nodes.count) ? nodes.nodes[j] : -1;
  };
  auto image_of = [&](Count i) -> const KeypointList& {
    const Count node = node_of(i);
    if (node >= 0) return memory.images[node];
    return (i == 0 && first_view) ? *first_view : *last_view;
  };

  report.image_count = total;
  for (Count i = 0; i < total; ++i) report.node[i] = node_of(i);
  out.K.fx = memory.camera.fx;
  out.K.fy = memory.camera.fy;
  out.K.cx = memory.camera.cx;
  out.K.cy = memory.camera.cy;
  out.width = memory.camera.width;
  out.height = memory.camera.height;

  Labeler labeler{params.labeling,
                  params.labeling == PathLabeling::ChainFresh ? PointId(0) : kFreshLabelBase};
  const KeypointList& first = image_of(0);
  for (Count k = 0; k < first.count; ++k) {
    ws.label_prev[k] = labeler.fresh(first.points[k], ws.label_prev, k);
    ws.debug_prev[k] = first.points[k].debug_id;
  }
  copy_image(first, ws.label_prev, out.images[0]);

  for (Count i = 0; i + 1 < total; ++i) {
    const KeypointList& a = image_of(i);
    const KeypointList& b = image_of(i + 1);
    const auto node16 = [&](Count k) -> std::uint64_t {
      const Count nd = node_of(k);
      return nd >= 0 ? static_cast<std::uint64_t>(nd) : 0xFFFFu;
    };
    const std::uint64_t key = (static_cast<std::uint64_t>(i) << 32) ^ (node16(i) << 16) ^ node16(i + 1);
    VerifyResult vr;
    const MemoryStatus s = match_and_verify(a, b, key, params.match, params.verify, ws.match, ws.matches, vr);
    if (s != MemoryStatus::Ok) {
      report.first_failed_pair = i;
      out.image_count = 0;
      return s;
    }
    report.verified[i] = ws.matches.count;
    for (Count k = 0; k < b.count; ++k) ws.label_cur[k] = kInvalidPointId;
    for (Count m = 0; m < ws.matches.count; ++m) {
      const Match& mt = ws.matches.matches[m];
      ws.label_cur[mt.b] = ws.label_prev[mt.a];
      const std::int32_t was = ws.debug_prev[mt.a], now = b.points[mt.b].debug_id;
      if (was >= 0 && now >= 0 && was != now) ++report.wrong_links[i + 1];
    }
    // New chains: after every inherited label is in place, so fresh ones never collide.
    for (Count k = 0; k < b.count; ++k) {
      if (ws.label_cur[k] != kInvalidPointId) continue;
      ws.label_cur[k] = labeler.fresh(b.points[k], ws.label_cur, b.count);
    }
    for (Count k = 0; k < b.count; ++k) {
      ws.label_prev[k] = ws.label_cur[k];
      ws.debug_prev[k] = b.points[k].debug_id;
    }
    copy_image(b, ws.label_prev, out.images[i + 1]);
  }
  out.image_count = total;
  const Status ps = build_point_sets(out, params.margin_px);
  for (Count i = 0; i + 1 < total; ++i) report.set_size[i] = out.sets[i].count;
  if (ps == Status::TooFewPoints) {
    out.image_count = 0;
    return MemoryStatus::PathSetTooSmall;
  }
  if (ps != Status::Ok) {
    out.image_count = 0;
    return MemoryStatus::PathBuildFailed;
  }
  return MemoryStatus::Ok;
}

MemoryStatus plan_from_view(const VisualMemory& memory, const KeypointList& current_view,
                            Count goal_node, const PlanParams& params, PlanWorkspace& ws,
                            ImagePath& out, PlanResult& result) {
  out.image_count = 0;
  result.localization = LocalizationResult{};
  result.nodes = NodePath{};
  result.report = PathBuildReport{};
  if (!memory.valid) return MemoryStatus::NotLoaded;
  if (goal_node < 0 || goal_node >= memory.image_count) return MemoryStatus::InvalidArgument;
  MemoryStatus s = localize(memory, current_view, params.localize, ws.localize, result.localization);
  if (s != MemoryStatus::Ok) return s;
  s = shortest_path(memory, result.localization.node, goal_node, result.nodes);
  if (s != MemoryStatus::Ok) return s;
  return build_image_path(memory, result.nodes, params.include_current_view ? &current_view : nullptr,
                          nullptr, params.path, ws.path, out, result.report);
}

}  // namespace vmnav::memory
