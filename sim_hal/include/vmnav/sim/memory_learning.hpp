// vmnav/sim/memory_learning.hpp -- the host side of the visual memory (issue 4): simulated
// keypoints with binary descriptors, the learning stage (match every pair of views, verify,
// add an edge), memory files on disk, and text / graphviz views of the graph.
//
// Host only (allocates, may throw). The robot side (localization, Dijkstra, ImagePath,
// loader) is in core/include/vmnav/core/memory/.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vmnav/core/memory/localization.hpp"
#include "vmnav/core/memory/matching.hpp"
#include "vmnav/core/memory/memory_file.hpp"
#include "vmnav/core/memory/memory_types.hpp"
#include "vmnav/core/memory/path_planning.hpp"
#include "vmnav/sim/scene.hpp"
#include "vmnav/sim/se3.hpp"

namespace vmnav::sim {

/// How simulated keypoints get their descriptors and pixels.
/// Descriptor of a 3D point: 256 bits from SplitMix64 hashes of (seed, point id) -- two
/// points differ in ~128 bits. Each view then flips `flipped_bits` distinct bits chosen by a
/// generator seeded with (view_seed, point id), so two views of one point differ in at most
/// 2 x flipped_bits bits. Corruptions, drawn per keypoint from the same generator:
///   - random_fraction:  the descriptor is replaced by random bits (matches nothing),
///   - swapped_fraction: the descriptor is the one of another scene point (a plausible wrong
///                       match that only geometric verification can reject).
struct KeypointModel {
  std::uint64_t seed{0x6D656D6F7279ull};
  int flipped_bits{8};          ///< per keypoint and view, in [0, 64]
  double random_fraction{0};    ///< in [0, 1]
  double swapped_fraction{0};   ///< in [0, 1]
  Real pixel_noise_px{0};       ///< Gaussian pixel noise sigma [px]
};

/// The noise-free descriptor of a 3D point.
memory::Descriptor point_descriptor(PointId id, std::uint64_t seed);

struct ViewStats {
  int visible{0};   ///< points the camera sees
  int kept{0};      ///< keypoints written (<= kMaxKeypointsPerImage)
  int dropped{0};   ///< visible points beyond the capacity (or pushed out of the image by noise)
  int randomized{0};
  int swapped{0};
};

/// The keypoints of one view: every visible point (scene order, the first
/// kMaxKeypointsPerImage), pixel + descriptor of the model, debug_id = the point's id.
/// Deterministic in (scene, camera, pose, model, view_seed). Throws std::invalid_argument on a
/// bad model.
ViewStats render_keypoints(const Scene& scene, const Camera& cam, const Pose& T_wc,
                           Real max_incidence_deg, const KeypointModel& model,
                           std::uint64_t view_seed, memory::KeypointList& out);

/// render_keypoints() for each pose; view i uses view_seed = base_seed + i.
std::vector<memory::KeypointList> render_views(const Scene& scene, const Camera& cam,
                                               const std::vector<Pose>& poses, Real max_incidence_deg,
                                               const KeypointModel& model, std::uint64_t base_seed,
                                               std::vector<ViewStats>* stats = nullptr);

/// Pose between a (s = 0) and b (s = 1): centre linear, rotation along the geodesic.
Pose interpolate(const Pose& a, const Pose& b, Real s);

/// Key poses with `between` interpolated poses inserted in every segment (denser memories).
std::vector<Pose> densify(const std::vector<Pose>& key_poses, int between);

struct LearningParams {
  memory::MatchParams match{};
  memory::VerifyParams verify{};
  int min_edge_matches{20};   ///< verified matches needed for an edge, >= verify.min_inliers
  double hop_cost{0.02};      ///< fixed part of an edge weight (see learn_memory), > 0
  double min_edge_share{0};   ///< ... and verified >= this share of the larger view, [0, 1]
};

/// One pair (a < b) of the learning stage. wrong_* count matches whose debug ids differ.
struct PairResult {
  int a{0}, b{0};
  int raw{0}, verified{0};
  int wrong_raw{0}, wrong_verified{0};
  memory::MemoryStatus status{memory::MemoryStatus::Ok};
  memory::GeometryModel model{memory::GeometryModel::Homography};
  bool edge{false};
  float weight{0};
};

struct LearningReport {
  std::vector<PairResult> pairs;
  int edges{0};
  int dropped_edges{0};       ///< candidate edges beyond kMaxMemoryEdges (the weakest dropped)
  int wrong_raw{0};           ///< over all pairs
  int wrong_verified{0};      ///< ... left after verification
  int raw{0}, verified{0};
};

/// The learning stage: memory images = views (in order), every pair a < b matched and
/// verified (pair key (a << 16) | b), an edge when >= min_edge_matches verified matches
/// remain, weight hop_cost + m^2 + u^2, m = mean image motion of the verified matches / f_x,
/// u = 1 - verified / (|a| + |b| - verified) (the share of keypoints not in common). Convex:
/// the path follows neighbouring views instead of jumping. If there are more edges
/// than kMaxMemoryEdges the ones with the fewest verified matches are dropped. The camera of
/// the memory is `cam`. The result is sealed (valid) on success.
/// Returns the core's status: Ok; ImageCapacityExceeded (no view or more than
/// kMaxMemoryImages); InvalidArgument (bad parameters); or validate_memory()'s status.
memory::MemoryStatus learn_memory(const std::vector<memory::KeypointList>& views, const Camera& cam,
                                  const LearningParams& params, memory::VisualMemory& out,
                                  LearningReport* report = nullptr);

/// A VisualMemory on the heap (it is ~370 kB), in the "not loaded" state.
std::unique_ptr<memory::VisualMemory> make_memory();

/// write_memory_file() into a vector. Throws std::runtime_error on failure (memory not valid).
std::vector<std::uint8_t> memory_to_bytes(const memory::VisualMemory& memory);
/// Writes the file; throws std::runtime_error on an I/O error or an invalid memory.
void save_memory_file(const memory::VisualMemory& memory, const std::string& file);
/// Reads the whole file and runs the core loader on it. I/O errors throw std::runtime_error;
/// format errors are returned (out is then "not loaded").
memory::MemoryStatus load_memory_from_disk(const std::string& file, memory::VisualMemory& out,
                                           std::size_t* file_bytes = nullptr);

/// Text for `vmnav-sim memory inspect`: camera, nodes (keypoint counts), edges with weights
/// and verified matches, connected components.
std::string describe_memory(const memory::VisualMemory& memory);

/// Graphviz (dot) text of the graph; the nodes and edges of `highlight` (if any) are drawn in
/// red and thick; `start` / `goal` >= 0 get a double circle. Render with
/// `neato -Tpng graph.dot -o graph.png` (or dot).
std::string memory_to_dot(const memory::VisualMemory& memory, const memory::NodePath* highlight,
                          int start = -1, int goal = -1);

}  // namespace vmnav::sim
