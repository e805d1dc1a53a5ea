// libFuzzer target: the visual-memory file loader (core/include/vmnav/core/memory/memory_file.hpp).
//
// Input: one mode byte, then the file bytes. Mode bit 0 set: the header's payload size and
// CRC-32 are rewritten to match the bytes that follow before loading, so that mutations reach
// the payload parser instead of stopping at BadCrc; mode bit 0 clear: the bytes are loaded as
// they are (header checks, truncation, size mismatch).
//
// Invariants checked on every input (not only "does not crash"):
//   - failure: the memory is in the "not loaded" state (valid false, counts 0);
//   - the documented first checks: null data -> InvalidArgument, size < 16 -> Truncated, bad
//     magic -> BadMagic;
//   - Ok: valid, 1 <= image_count <= kMaxMemoryImages, 0 <= edge_count <= kMaxMemoryEdges,
//     every keypoint count within kMaxKeypointsPerImage, validate_memory() Ok, and the file is
//     bit-exact: memory_file_size() = input size and write_memory_file() gives the input back;
//   - Ok: Dijkstra from node 0 to the last node on the loaded graph returns Ok or NoPath, and an
//     Ok path starts and ends where asked, visits distinct nodes joined by edges of the memory,
//     and its cost is the sum of their weights.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "fuzz_check.hpp"
#include "vmnav/core/memory/memory_file.hpp"
#include "vmnav/core/memory/path_planning.hpp"

using namespace vmnav;
using namespace vmnav::memory;

namespace {

// Static storage, as on the robot: the memory is ~373 kB.
VisualMemory g_memory;
constexpr std::size_t kMaxFileBytes = kMemoryHeaderBytes + kMemoryCameraBytes + 8 +
                                      kMaxMemoryImages * (4 + kMaxKeypointsPerImage * kMemoryKeypointBytes) +
                                      kMaxMemoryEdges * kMemoryEdgeBytes;
std::uint8_t g_rewritten[kMaxFileBytes];

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) p[k] = static_cast<std::uint8_t>(v >> (8 * k));
}

const MemoryEdge* find_edge(const VisualMemory& m, Count a, Count b) {
  for (Count e = 0; e < m.edge_count; ++e) {
    const MemoryEdge& x = m.edges[e];
    if ((x.a == a && x.b == b) || (x.a == b && x.b == a)) return &x;
  }
  return nullptr;
}

void check_path(const VisualMemory& m) {
  const Count goal = m.image_count - 1;
  NodePath path;
  const MemoryStatus s = shortest_path(m, 0, goal, path);
  VMNAV_FUZZ_CHECK(s == MemoryStatus::Ok || s == MemoryStatus::NoPath);
  if (s != MemoryStatus::Ok) {
    VMNAV_FUZZ_CHECK(path.count == 0);
    return;
  }
  VMNAV_FUZZ_CHECK(path.count >= 1 && path.count <= m.image_count);
  VMNAV_FUZZ_CHECK(path.nodes[0] == 0 && path.nodes[path.count - 1] == goal);
  double cost = 0;
  bool seen[kMaxMemoryImages] = {};
  for (Count i = 0; i < path.count; ++i) {
    VMNAV_FUZZ_CHECK(path.nodes[i] >= 0 && path.nodes[i] < m.image_count);
    VMNAV_FUZZ_CHECK(!seen[path.nodes[i]]);
    seen[path.nodes[i]] = true;
    if (i > 0) {
      const MemoryEdge* e = find_edge(m, path.nodes[i - 1], path.nodes[i]);
      VMNAV_FUZZ_CHECK(e != nullptr);
      cost += static_cast<double>(e->weight);
    }
  }
  VMNAV_FUZZ_CHECK(std::isfinite(static_cast<double>(path.cost)));
  VMNAV_FUZZ_CHECK(std::fabs(static_cast<double>(path.cost) - cost) <= 1e-9 * (1 + cost));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool repair = (data[0] & 1u) != 0;
  const std::uint8_t* file = data + 1;
  const std::size_t n = size - 1;

  // An exact-size copy (heap): ASan flags any read past its end. A repaired header patches
  // the copy, never libFuzzer's buffer.
  std::vector<std::uint8_t> bytes(file, file + n);
  if (repair && n >= kMemoryHeaderBytes) {
    const auto payload = static_cast<std::uint32_t>(n - kMemoryHeaderBytes);
    put_u32(&bytes[8], payload);
    put_u32(&bytes[12], crc32(bytes.data() + kMemoryHeaderBytes, payload));
  }

  const MemoryStatus s = load_memory_file(bytes.data(), bytes.size(), g_memory);
  const VisualMemory& m = g_memory;

  if (bytes.data() == nullptr) VMNAV_FUZZ_CHECK(s == MemoryStatus::InvalidArgument);  // empty input
  else if (bytes.size() < kMemoryHeaderBytes) VMNAV_FUZZ_CHECK(s == MemoryStatus::Truncated);
  else if (std::memcmp(bytes.data(), kMemoryMagic, 4) != 0) VMNAV_FUZZ_CHECK(s == MemoryStatus::BadMagic);

  if (s != MemoryStatus::Ok) {
    VMNAV_FUZZ_CHECK(!m.valid && m.image_count == 0 && m.edge_count == 0);
    return 0;
  }

  VMNAV_FUZZ_CHECK(m.valid);
  VMNAV_FUZZ_CHECK(m.image_count >= 1 && m.image_count <= kMaxMemoryImages);
  VMNAV_FUZZ_CHECK(m.edge_count >= 0 && m.edge_count <= kMaxMemoryEdges);
  for (Count i = 0; i < m.image_count; ++i)
    VMNAV_FUZZ_CHECK(m.images[i].count >= 0 && m.images[i].count <= kMaxKeypointsPerImage);
  VMNAV_FUZZ_CHECK(validate_memory(m) == MemoryStatus::Ok);

  // Bit-exact round trip: the loaded memory writes back the very bytes it was read from.
  VMNAV_FUZZ_CHECK(memory_file_size(m) == bytes.size());
  std::size_t written = 0;
  VMNAV_FUZZ_CHECK(write_memory_file(m, g_rewritten, sizeof g_rewritten, written) == MemoryStatus::Ok);
  VMNAV_FUZZ_CHECK(written == bytes.size());
  VMNAV_FUZZ_CHECK(std::memcmp(g_rewritten, bytes.data(), written) == 0);

  check_path(m);
  return 0;
}
