// Host side of the visual memory: simulated keypoints, learning stage, files, graph views
// (memory_learning.hpp).
#include "vmnav/sim/memory_learning.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

namespace vmnav::sim {

using memory::Descriptor;
using memory::KeypointList;
using memory::MemoryStatus;
using memory::VisualMemory;

Descriptor point_descriptor(PointId id, std::uint64_t seed) {
  Descriptor d;
  std::uint64_t x = memory::mix64(seed ^ memory::mix64(static_cast<std::uint64_t>(static_cast<std::uint32_t>(id))));
  for (int w = 0; w < memory::kDescriptorWords / 2; ++w) {
    x = memory::mix64(x + static_cast<std::uint64_t>(w));
    d.words[2 * w] = static_cast<std::uint32_t>(x);
    d.words[2 * w + 1] = static_cast<std::uint32_t>(x >> 32);
  }
  return d;
}

namespace {

double unit(memory::Pcg32& rng) { return (static_cast<double>(rng.next()) + 0.5) / 4294967296.0; }

void check_model(const KeypointModel& m) {
  if (m.flipped_bits < 0 || m.flipped_bits > 64)
    throw std::invalid_argument("keypoint model: flipped_bits must be in [0, 64]");
  if (!(m.random_fraction >= 0 && m.random_fraction <= 1) ||
      !(m.swapped_fraction >= 0 && m.swapped_fraction <= 1))
    throw std::invalid_argument("keypoint model: corruption fractions must be in [0, 1]");
  if (!(m.pixel_noise_px >= 0) || !std::isfinite(m.pixel_noise_px))
    throw std::invalid_argument("keypoint model: pixel_noise_px must be finite and >= 0");
}

}  // namespace

ViewStats render_keypoints(const Scene& scene, const Camera& cam, const Pose& T_wc,
                           Real max_incidence_deg, const KeypointModel& model,
                           std::uint64_t view_seed, KeypointList& out) {
  check_model(model);
  ViewStats st;
  out.count = 0;
  const std::uint64_t view_key = memory::mix64(view_seed ^ 0x76696577ull);
  for (std::size_t k = 0; k < scene.points.size(); ++k) {
    const Projection pr = project_point(scene, cam, T_wc, static_cast<int>(k), max_incidence_deg);
    if (!pr.visible) continue;
    ++st.visible;
    if (out.count >= memory::kMaxKeypointsPerImage) {
      ++st.dropped;
      continue;
    }
    const PointId id = scene.points[k].id;
    // One generator per (view, point): a keypoint's noise does not depend on the other points.
    memory::Pcg32 rng(memory::mix64(view_key ^ memory::mix64(static_cast<std::uint64_t>(static_cast<std::uint32_t>(id)))));
    // Fixed draws per keypoint, used or not: 2 pixel noise, 2 corruption, 1 swap target.
    const double n1 = unit(rng), n2 = unit(rng), c_random = unit(rng), c_swap = unit(rng);
    const std::uint32_t swap_index = rng.below(static_cast<std::uint32_t>(scene.points.size()));
    Vec2 xp = pr.xp;
    if (model.pixel_noise_px > 0) {
      const double r = std::sqrt(-2.0 * std::log(n1));
      xp.x() += model.pixel_noise_px * r * std::cos(2 * M_PI * n2);
      xp.y() += model.pixel_noise_px * r * std::sin(2 * M_PI * n2);
      if (!(xp.x() >= 0 && xp.x() < cam.width && xp.y() >= 0 && xp.y() < cam.height)) {
        ++st.dropped;
        continue;
      }
    }
    memory::Keypoint& kp = out.points[out.count];
    kp.u = static_cast<float>(xp.x());
    kp.v = static_cast<float>(xp.y());
    // Float rounding could reach the border: keep the keypoint strictly inside.
    if (!(static_cast<Real>(kp.u) < cam.width)) kp.u = std::nextafter(static_cast<float>(cam.width), 0.0f);
    if (!(static_cast<Real>(kp.v) < cam.height)) kp.v = std::nextafter(static_cast<float>(cam.height), 0.0f);
    kp.debug_id = id;
    if (c_random < model.random_fraction) {
      for (auto& w : kp.descriptor.words) w = rng.next();
      ++st.randomized;
    } else {
      PointId source = id;
      if (c_swap < model.swapped_fraction && scene.points.size() > 1) {
        std::size_t other = swap_index;
        if (scene.points[other].id == id) other = (other + 1) % scene.points.size();
        source = scene.points[other].id;
        ++st.swapped;
      }
      kp.descriptor = point_descriptor(source, model.seed);
    }
    std::uint32_t chosen[memory::kDescriptorWords] = {};
    for (int f = 0; f < model.flipped_bits; ++f) {
      std::uint32_t bit = rng.below(memory::kDescriptorBits);
      while (chosen[bit >> 5] & (1u << (bit & 31u))) bit = (bit + 1) % memory::kDescriptorBits;
      chosen[bit >> 5] |= 1u << (bit & 31u);
      kp.descriptor.words[bit >> 5] ^= 1u << (bit & 31u);
    }
    ++out.count;
    ++st.kept;
  }
  return st;
}

std::vector<KeypointList> render_views(const Scene& scene, const Camera& cam, const std::vector<Pose>& poses,
                                       Real max_incidence_deg, const KeypointModel& model,
                                       std::uint64_t base_seed, std::vector<ViewStats>* stats) {
  std::vector<KeypointList> views(poses.size());
  if (stats) stats->clear();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const ViewStats s = render_keypoints(scene, cam, poses[i], max_incidence_deg, model, base_seed + i, views[i]);
    if (stats) stats->push_back(s);
  }
  return views;
}

Pose interpolate(const Pose& a, const Pose& b, Real s) {
  const Vec3 w = log_so3(a.R.transpose() * b.R);
  return Pose{orthonormalize(a.R * exp_so3(s * w)), (1 - s) * a.t + s * b.t};
}

std::vector<Pose> densify(const std::vector<Pose>& key_poses, int between) {
  std::vector<Pose> out;
  for (std::size_t i = 0; i < key_poses.size(); ++i) {
    out.push_back(key_poses[i]);
    if (i + 1 == key_poses.size()) break;
    for (int k = 1; k <= between; ++k)
      out.push_back(interpolate(key_poses[i], key_poses[i + 1], static_cast<Real>(k) / (between + 1)));
  }
  return out;
}

namespace {

int count_wrong(const KeypointList& a, const KeypointList& b, const memory::MatchSet& m) {
  int wrong = 0;
  for (Count i = 0; i < m.count; ++i) {
    const std::int32_t da = a.points[m.matches[i].a].debug_id, db = b.points[m.matches[i].b].debug_id;
    if (da >= 0 && db >= 0 && da != db) ++wrong;
  }
  return wrong;
}

}  // namespace

MemoryStatus learn_memory(const std::vector<KeypointList>& views, const Camera& cam,
                          const LearningParams& params, VisualMemory& out, LearningReport* report) {
  out.reset();
  if (views.empty() || views.size() > static_cast<std::size_t>(memory::kMaxMemoryImages))
    return MemoryStatus::ImageCapacityExceeded;
  if (memory::check_params(params.match) != MemoryStatus::Ok ||
      memory::check_params(params.verify) != MemoryStatus::Ok ||
      params.min_edge_matches < params.verify.min_inliers || params.min_edge_matches > 65535 ||
      !(params.hop_cost > 0) || !std::isfinite(params.hop_cost) ||
      !(params.min_edge_share >= 0 && params.min_edge_share <= 1))
    return MemoryStatus::InvalidArgument;
  out.camera = memory::MemoryCamera{cam.K.fx, cam.K.fy, cam.K.cx, cam.K.cy, cam.width, cam.height};
  out.image_count = static_cast<Count>(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) out.images[i] = views[i];

  auto ws = std::make_unique<memory::MatchWorkspace>();
  auto matches = std::make_unique<memory::MatchSet>();
  LearningReport rep;
  std::vector<memory::MemoryEdge> candidates;
  for (Count a = 0; a < out.image_count; ++a) {
    for (Count b = a + 1; b < out.image_count; ++b) {
      PairResult pr;
      pr.a = a;
      pr.b = b;
      const KeypointList& A = out.images[a];
      const KeypointList& B = out.images[b];
      pr.status = memory::match_descriptors(A, B, params.match, *ws, *matches);
      if (pr.status == MemoryStatus::Ok) {
        pr.raw = matches->count;
        pr.wrong_raw = count_wrong(A, B, *matches);
        memory::VerifyResult vr;
        const std::uint64_t key = (static_cast<std::uint64_t>(a) << 16) | static_cast<std::uint64_t>(b);
        pr.status = memory::verify_matches(A, B, key, params.verify, *ws, *matches, vr);
        pr.model = vr.model;
        if (pr.status == MemoryStatus::Ok) {
          pr.verified = matches->count;
          pr.wrong_verified = count_wrong(A, B, *matches);
        }
      }
      const int larger_view = std::max(A.count, B.count);
      if (pr.status == MemoryStatus::Ok && pr.verified >= params.min_edge_matches &&
          pr.verified >= params.min_edge_share * larger_view) {
        // Weight: a fixed cost per hop plus the squared mean image motion of the verified
        // matches (normalized by the focal length). Convex in the motion, so two half steps
        // cost less than one long jump and the path follows neighbouring views, which the
        // navigator needs (sets M_i of nearby views); the per-hop cost keeps it short.
        double motion = 0;
        for (Count k = 0; k < matches->count; ++k) {
          const auto& ka = A.points[matches->matches[k].a];
          const auto& kb = B.points[matches->matches[k].b];
          motion += std::hypot(double(ka.u) - kb.u, double(ka.v) - kb.v);
        }
        motion /= std::max(1, static_cast<int>(matches->count)) * static_cast<double>(cam.K.fx);
        // ... and the share of the two views' keypoints they do not have in common (Jaccard
        // distance): forward along a corridor the far points barely move, but the near ones
        // come and go.
        const double shared = pr.verified;
        const double union_count = static_cast<double>(A.count) + B.count - shared;
        const double unshared = union_count > 0 ? 1.0 - shared / union_count : 1.0;
        pr.edge = true;
        pr.weight = static_cast<float>(params.hop_cost + motion * motion + unshared * unshared);
        memory::MemoryEdge e;
        e.a = static_cast<std::uint16_t>(a);
        e.b = static_cast<std::uint16_t>(b);
        e.verified_matches = static_cast<std::uint16_t>(pr.verified);
        e.weight = pr.weight;
        candidates.push_back(e);
      }
      rep.raw += pr.raw;
      rep.verified += pr.verified;
      rep.wrong_raw += pr.wrong_raw;
      rep.wrong_verified += pr.wrong_verified;
      rep.pairs.push_back(pr);
    }
  }
  if (candidates.size() > static_cast<std::size_t>(memory::kMaxMemoryEdges)) {
    // Keep the strongest edges (stable: pair order among equals).
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const memory::MemoryEdge& x, const memory::MemoryEdge& y) {
                       return x.verified_matches > y.verified_matches;
                     });
    rep.dropped_edges = static_cast<int>(candidates.size()) - memory::kMaxMemoryEdges;
    candidates.resize(static_cast<std::size_t>(memory::kMaxMemoryEdges));
    std::sort(candidates.begin(), candidates.end(), [](const memory::MemoryEdge& x, const memory::MemoryEdge& y) {
      return x.a != y.a ? x.a < y.a : x.b < y.b;
    });
    for (auto& pr : rep.pairs) {
      if (!pr.edge) continue;
      pr.edge = std::any_of(candidates.begin(), candidates.end(), [&](const memory::MemoryEdge& e) {
        return e.a == pr.a && e.b == pr.b;
      });
    }
  }
  out.edge_count = static_cast<Count>(candidates.size());
  std::copy(candidates.begin(), candidates.end(), out.edges);
  rep.edges = out.edge_count;
  if (report) *report = std::move(rep);
  return memory::seal_memory(out);
}

std::unique_ptr<VisualMemory> make_memory() {
  auto m = std::make_unique<VisualMemory>();
  m->reset();
  return m;
}

std::vector<std::uint8_t> memory_to_bytes(const VisualMemory& memory) {
  std::vector<std::uint8_t> bytes(memory::memory_file_size(memory));
  std::size_t written = 0;
  const MemoryStatus s = memory::write_memory_file(memory, bytes.data(), bytes.size(), written);
  if (s != MemoryStatus::Ok) throw std::runtime_error(std::string("memory file: ") + memory::to_string(s));
  bytes.resize(written);
  return bytes;
}

void save_memory_file(const VisualMemory& memory, const std::string& file) {
  const std::vector<std::uint8_t> bytes = memory_to_bytes(memory);
  std::ofstream f(file, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("cannot open " + file + " for writing");
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error("cannot write " + file);
}

MemoryStatus load_memory_from_disk(const std::string& file, VisualMemory& out, std::size_t* file_bytes) {
  std::ifstream f(file, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open " + file);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (file_bytes) *file_bytes = bytes.size();
  return memory::load_memory_file(bytes.data(), bytes.size(), out);
}

namespace {

/// Component index of every node (BFS over the edge list).
std::vector<int> components(const VisualMemory& m, int& count) {
  std::vector<int> comp(static_cast<std::size_t>(std::max<Count>(m.image_count, 0)), -1);
  count = 0;
  for (Count s = 0; s < m.image_count; ++s) {
    if (comp[s] >= 0) continue;
    std::vector<int> stack{s};
    comp[s] = count;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      for (Count e = 0; e < m.edge_count; ++e) {
        const int a = m.edges[e].a, b = m.edges[e].b;
        const int v = a == u ? b : (b == u ? a : -1);
        if (v >= 0 && comp[v] < 0) {
          comp[v] = count;
          stack.push_back(v);
        }
      }
    }
    ++count;
  }
  return comp;
}

}  // namespace

std::string describe_memory(const VisualMemory& m) {
  std::ostringstream os;
  os << "visual memory: " << (m.valid ? "valid" : "NOT VALID") << ", " << m.image_count << " images, "
     << m.edge_count << " edges, file " << memory::memory_file_size(m) << " bytes\n";
  os << "camera: fx " << m.camera.fx << " fy " << m.camera.fy << " cx " << m.camera.cx << " cy " << m.camera.cy
     << ", " << m.camera.width << " x " << m.camera.height << " px\n";
  int ncomp = 0;
  const std::vector<int> comp = components(m, ncomp);
  os << "connected components: " << ncomp << "\n";
  os << "nodes (index: keypoints, degree, component):\n";
  for (Count i = 0; i < m.image_count; ++i) {
    int degree = 0;
    for (Count e = 0; e < m.edge_count; ++e) degree += (m.edges[e].a == i || m.edges[e].b == i) ? 1 : 0;
    os << "  " << i << ": " << m.images[i].count << " keypoints, degree " << degree << ", component "
       << comp[static_cast<std::size_t>(i)] << "\n";
  }
  os << "edges (a - b: weight, verified matches):\n";
  for (Count e = 0; e < m.edge_count; ++e)
    os << "  " << m.edges[e].a << " - " << m.edges[e].b << ": " << m.edges[e].weight << ", "
       << m.edges[e].verified_matches << "\n";
  return os.str();
}

std::string memory_to_dot(const VisualMemory& m, const memory::NodePath* highlight, int start, int goal) {
  auto on_path = [&](int node) {
    if (!highlight) return false;
    for (Count i = 0; i < highlight->count; ++i)
      if (highlight->nodes[i] == node) return true;
    return false;
  };
  auto edge_on_path = [&](int a, int b) {
    if (!highlight) return false;
    for (Count i = 0; i + 1 < highlight->count; ++i) {
      const int x = highlight->nodes[i], y = highlight->nodes[i + 1];
      if ((x == a && y == b) || (x == b && y == a)) return true;
    }
    return false;
  };
  std::ostringstream os;
  os << "graph visual_memory {\n  overlap=false;\n  splines=false;\n  node [shape=circle, fontsize=10];\n";
  for (Count i = 0; i < m.image_count; ++i) {
    os << "  n" << i << " [label=\"" << i << "\\n" << m.images[i].count << "\"";
    if (i == start || i == goal) os << ", shape=doublecircle";
    if (on_path(i)) os << ", color=red, penwidth=2.5, fontcolor=red";
    os << "];\n";
  }
  for (Count e = 0; e < m.edge_count; ++e) {
    const int a = m.edges[e].a, b = m.edges[e].b;
    // Dense graphs (every view of an object sees most of it) are unreadable with every
    // weight written: then only the path's edges carry labels, the others are faint.
    const bool dense = m.edge_count > 3 * m.image_count;
    const bool path_edge = edge_on_path(a, b);
    os << "  n" << a << " -- n" << b << " [";
    if (!dense || path_edge) os << "label=\"" << m.edges[e].weight << "\", fontsize=8, ";
    if (path_edge) os << "color=red, penwidth=3";
    else if (dense) os << "color=gray85, penwidth=0.5";
    else os << "color=black";
    os << "];\n";
  }
  os << "}\n";
  return os.str();
}

}  // namespace vmnav::sim
