// vmnav/core/memory/memory_types.hpp -- the visual memory (METHOD.md 1.1): a graph whose nodes
// are images (fixed-capacity keypoint lists) and whose edges say "the robot can move between
// these two images" (they share enough verified matches).
//
// Every structure has a compile-time capacity (override with -D at configure time, as the ones
// of config.hpp). Sizes with the defaults (Real = double, x86-64 and arm-none-eabi alike):
//   Keypoint       44 B   (2 x float32 pixel, 256-bit descriptor, int32 debug id)
//   KeypointList   4 + 128 x 44           =   5 636 B   (one image / one query view)
//   MemoryEdge     12 B
//   VisualMemory   ~ 64 x 5 636 + 1024 x 12 + 64 = 373 k B
// The default capacities fit the host simulation (its views see up to ~95 points). A Cortex-M7
// with 128 KiB of RAM cannot hold them: place the VisualMemory (it is written once, at boot,
// by load_memory_file(), then only read) in external SDRAM / a large AXI SRAM, or configure
// e.g. -DVMNAV_MAX_MEMORY_IMAGES=24 -DVMNAV_MAX_KEYPOINTS_PER_IMAGE=64 (~68 kB). The ImagePath
// the navigator consumes (~200 kB with the config.hpp defaults) has the same constraint.
//
// No heap: the VisualMemory is a plain fixed-size object the caller places (static storage).
#pragma once

#include <cstddef>
#include <cstdint>

#include "vmnav/core/config.hpp"

#ifndef VMNAV_MAX_MEMORY_IMAGES
#define VMNAV_MAX_MEMORY_IMAGES 64
#endif
#ifndef VMNAV_MAX_KEYPOINTS_PER_IMAGE
#define VMNAV_MAX_KEYPOINTS_PER_IMAGE 128
#endif
#ifndef VMNAV_MAX_MEMORY_EDGES
#define VMNAV_MAX_MEMORY_EDGES 1024
#endif

namespace vmnav::memory {

/// Max images (graph nodes) of a memory. Node indices fit in 16 bits (file format).
constexpr Count kMaxMemoryImages = VMNAV_MAX_MEMORY_IMAGES;
/// Max keypoints of one memory image or query view.
constexpr Count kMaxKeypointsPerImage = VMNAV_MAX_KEYPOINTS_PER_IMAGE;
/// Max edges of the graph (undirected, each stored once).
constexpr Count kMaxMemoryEdges = VMNAV_MAX_MEMORY_EDGES;

static_assert(kMaxMemoryImages >= 2 && kMaxMemoryImages <= 65535, "node index is 16-bit");
static_assert(kMaxKeypointsPerImage >= 8 && kMaxKeypointsPerImage <= 65535,
              "8 points for the fundamental matrix; 16-bit counts in the file");
static_assert(kMaxKeypointsPerImage <= kMaxCorrespondences,
              "a refit over all the matches of two images must fit one estimator call");
static_assert(kMaxKeypointsPerImage <= kMaxPointsPerImage,
              "a memory image must fit one image of the navigator's path");
static_assert(kMaxMemoryEdges >= 1 && kMaxMemoryEdges <= 0x7FFFFFFF, "edge count");

/// Bits of a binary descriptor, and its 32-bit words.
constexpr Count kDescriptorBits = 256;
constexpr Count kDescriptorWords = kDescriptorBits / 32;

/// A 256-bit binary descriptor (bit k = bit (k % 32) of words[k / 32]).
struct Descriptor {
  std::uint32_t words[kDescriptorWords]{};
};

/// Number of set bits of a 32-bit word (SWAR: the same bits on every target, no builtin).
constexpr Count popcount32(std::uint32_t x) {
  x = x - ((x >> 1) & 0x55555555u);
  x = (x & 0x33333333u) + ((x >> 2) & 0x33333333u);
  x = (x + (x >> 4)) & 0x0F0F0F0Fu;
  return static_cast<Count>((x * 0x01010101u) >> 24);
}

/// Hamming distance of two descriptors, in [0, 256].
constexpr Count hamming_distance(const Descriptor& a, const Descriptor& b) {
  Count d = 0;
  for (Count w = 0; w < kDescriptorWords; ++w) d += popcount32(a.words[w] ^ b.words[w]);
  return d;
}

/// Debug id of a keypoint without ground truth (a real camera).
constexpr std::int32_t kNoDebugId = -1;

/// One keypoint of an image: pixel coordinates (u right, v down) and its descriptor.
/// debug_id: in the simulation, the id of the 3D point it was rendered from. It is ground
/// truth for tests and reports, and may name a track (PathLabeling::ChainNamedByDebugId);
/// it is NEVER used to decide which keypoints match.
struct Keypoint {
  float u{0};
  float v{0};
  Descriptor descriptor{};
  std::int32_t debug_id{kNoDebugId};
};

/// The keypoints of one image (a memory node, or the current camera view as a query).
struct KeypointList {
  Count count{0};
  Keypoint points[kMaxKeypointsPerImage];
};

/// An undirected edge a - b of the graph.
/// weight (> 0, finite) is the cost Dijkstra adds when the path crosses the edge. The learning
/// stage (vmnav::sim::learn_memory) writes w = c + m^2 + u^2: c the per-hop cost (hop_cost),
/// m the mean image motion of the verified matches (/ f_x), u the share of the two views'
/// keypoints they do not share (Jaccard distance, < 1): Dijkstra trades the number of images
/// against overlap and image motion (docs/memory-format.md).
struct MemoryEdge {
  std::uint16_t a{0};                 ///< node index (a != b)
  std::uint16_t b{0};                 ///< node index
  std::uint16_t verified_matches{0};  ///< matches that survived geometric verification
  std::uint16_t reserved{0};          ///< 0
  float weight{1};
};

/// The camera model of every image of the memory (pixel coordinates).
struct MemoryCamera {
  Real fx{800}, fy{800}, cx{320}, cy{240};
  Real width{640}, height{480};  ///< valid pixels: 0 <= u < width, 0 <= v < height
};

/// The visual memory. `valid` is true only after load_memory_file() or seal_memory() accepted
/// every count and value; the functions that use a memory refuse one that is not valid.
/// "Not loaded" state (reset()): valid = false, image_count = edge_count = 0 (the contents of
/// the arrays are then unspecified and never read).
struct VisualMemory {
  bool valid{false};
  MemoryCamera camera{};
  Count image_count{0};
  Count edge_count{0};
  KeypointList images[kMaxMemoryImages];
  MemoryEdge edges[kMaxMemoryEdges];

  void reset() {
    valid = false;
    image_count = 0;
    edge_count = 0;
  }
};

/// Result codes of the memory module (localization, planning, file). Kept apart from
/// vmnav::Status so a failure reads as what went wrong with the memory.
enum class MemoryStatus : std::uint8_t {
  Ok = 0,
  NotLoaded,                 ///< the memory is not valid (not loaded, or a load failed)
  InvalidArgument,           ///< a null pointer, or a parameter out of its documented range
  // Memory file.
  Truncated,                 ///< the buffer is shorter than the header, or than header + payload
  BadMagic,                  ///< the first 4 bytes are not "VMNM"
  UnsupportedVersion,        ///< format version other than kMemoryFormatVersion
  BadCrc,                    ///< CRC-32 of the payload differs from the header's
  SizeMismatch,              ///< bytes after the payload, or payload not filled exactly by its contents
  ImageCapacityExceeded,     ///< image count > kMaxMemoryImages (or < 1)
  KeypointCapacityExceeded,  ///< an image has more than kMaxKeypointsPerImage keypoints
  EdgeCapacityExceeded,      ///< edge count > kMaxMemoryEdges
  NonFiniteValue,            ///< a NaN or Inf among the numbers (camera, keypoints, weights)
  ValueOutOfRange,           ///< camera not positive, keypoint outside the image, reserved != 0
  EdgeToMissingNode,         ///< an edge names a node index >= image count
  InvalidEdge,               ///< self loop, duplicate edge, weight <= 0, zero matches
  BufferTooSmall,            ///< writer: the output buffer cannot hold the file
  // Matching, localization, planning.
  BadKeypoints,              ///< a query/keypoint list count out of range or a non-finite coordinate
  TooFewMatches,             ///< fewer matches than the verification needs
  VerificationFailed,        ///< no model with enough inliers within the iteration budget
  NotLocalized,              ///< the best image has too few verified matches / too low a score
  NoPath,                    ///< the goal is not reachable from the start
  PathTooLong,               ///< the path has more images than kMaxPathImages
  PathTooShort,              ///< start = goal and no extra view: a path needs >= 2 images
  PathSetTooSmall,           ///< some M_i of the built path has fewer than 4 points
  PathBuildFailed,           ///< the navigator's build_point_sets refused the path
};

/// Human-readable, static, never null.
constexpr const char* to_string(MemoryStatus s) {
  switch (s) {
    case MemoryStatus::Ok: return "ok";
    case MemoryStatus::NotLoaded: return "memory not loaded";
    case MemoryStatus::InvalidArgument: return "invalid argument";
    case MemoryStatus::Truncated: return "memory file truncated";
    case MemoryStatus::BadMagic: return "not a memory file (bad magic)";
    case MemoryStatus::UnsupportedVersion: return "unsupported memory file version";
    case MemoryStatus::BadCrc: return "memory file CRC mismatch";
    case MemoryStatus::SizeMismatch: return "memory file size mismatch";
    case MemoryStatus::ImageCapacityExceeded: return "image count beyond capacity";
    case MemoryStatus::KeypointCapacityExceeded: return "keypoint count beyond capacity";
    case MemoryStatus::EdgeCapacityExceeded: return "edge count beyond capacity";
    case MemoryStatus::NonFiniteValue: return "non-finite value in memory";
    case MemoryStatus::ValueOutOfRange: return "value out of range in memory";
    case MemoryStatus::EdgeToMissingNode: return "edge to a missing node";
    case MemoryStatus::InvalidEdge: return "invalid edge";
    case MemoryStatus::BufferTooSmall: return "output buffer too small";
    case MemoryStatus::BadKeypoints: return "bad keypoint list";
    case MemoryStatus::TooFewMatches: return "too few matches";
    case MemoryStatus::VerificationFailed: return "geometric verification failed";
    case MemoryStatus::NotLocalized: return "not localized";
    case MemoryStatus::NoPath: return "no path to the goal";
    case MemoryStatus::PathTooLong: return "path longer than kMaxPathImages";
    case MemoryStatus::PathTooShort: return "path needs at least two images";
    case MemoryStatus::PathSetTooSmall: return "a set M_i of the path has fewer than 4 points";
    case MemoryStatus::PathBuildFailed: return "image path rejected";
  }
  return "unknown memory status";
}

/// Checks every count and value of a memory (the same rules as the file loader, after
/// parsing): 1 <= image_count <= kMaxMemoryImages, 0 <= edge_count <= kMaxMemoryEdges, the
/// camera finite with fx, fy, width, height > 0 and width, height <= 65535, every keypoint
/// count in [0, kMaxKeypointsPerImage], every keypoint finite and inside the image, every
/// edge between existing distinct nodes, no duplicate (a-b and b-a are the same edge),
/// verified_matches >= 1, reserved = 0, weight finite and > 0.
/// Returns Ok, ImageCapacityExceeded, KeypointCapacityExceeded, EdgeCapacityExceeded,
/// NonFiniteValue, ValueOutOfRange, EdgeToMissingNode or InvalidEdge (first problem found,
/// in that order of the structure: camera, images, edges). Does not read or change `valid`.
MemoryStatus validate_memory(const VisualMemory& memory);

/// validate_memory(), then valid = (result == Ok). For memories built in RAM (host learning).
MemoryStatus seal_memory(VisualMemory& memory);

/// Checks a keypoint list given as a query: 0 <= count <= kMaxKeypointsPerImage and every
/// coordinate finite. Returns Ok or BadKeypoints.
MemoryStatus validate_keypoints(const KeypointList& list);

}  // namespace vmnav::memory
