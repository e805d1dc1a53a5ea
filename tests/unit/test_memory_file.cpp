// The memory file: CRC-32 check value, bit-exact round trip, and every loader error on a
// corrupted buffer (each a distinct status, the output always left "not loaded"), every
// truncation offset and random bit flips.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "memory_fixture.hpp"
#include "vmnav/core/memory/memory_file.hpp"

using namespace vmnav;
using namespace vmnav::memory;

namespace {

using Bytes = std::vector<std::uint8_t>;

// Payload offsets (docs/memory-format.md).
constexpr std::size_t kP = kMemoryHeaderBytes;
constexpr std::size_t kImageCountAt = kP + 48;
constexpr std::size_t kEdgeCountAt = kP + 52;
constexpr std::size_t kFirstImageAt = kP + 56;

std::unique_ptr<VisualMemory> small_memory() {
  const memtest::World w = memtest::make_world(5, 30);
  auto m = memtest::make_line_memory(w, 3, 0.5);
  // A third edge 0 - 2 with a non-trivial weight.
  MemoryEdge& e = m->edges[m->edge_count++];
  e.a = 0;
  e.b = 2;
  e.verified_matches = 17;
  e.weight = 1.8125f;
  m->camera.cx = 319.5;
  EXPECT_EQ(seal_memory(*m), MemoryStatus::Ok);
  return m;
}

Bytes to_bytes(const VisualMemory& m) {
  Bytes b(memory_file_size(m));
  std::size_t written = 0;
  EXPECT_EQ(write_memory_file(m, b.data(), b.size(), written), MemoryStatus::Ok);
  EXPECT_EQ(written, b.size());
  return b;
}

void put_u16(Bytes& b, std::size_t at, std::uint16_t v) {
  b[at] = static_cast<std::uint8_t>(v & 0xFF);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
}
std::uint32_t get_u32(const Bytes& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(b[at + k]) << (8 * k);
  return v;
}
void put_f32(Bytes& b, std::size_t at, float f) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  put_u32(b, at, v);
}
void put_f64(Bytes& b, std::size_t at, double f) {
  std::uint64_t v;
  std::memcpy(&v, &f, 8);
  put_u32(b, at, static_cast<std::uint32_t>(v));
  put_u32(b, at + 4, static_cast<std::uint32_t>(v >> 32));
}
/// Rewrites the header's payload size and CRC for the current payload (a "valid" file that
/// the semantic checks must still refuse).
void fix_header(Bytes& b) {
  put_u32(b, 8, static_cast<std::uint32_t>(b.size() - kP));
  put_u32(b, 12, crc32(b.data() + kP, b.size() - kP));
}

std::size_t edges_at(const VisualMemory& m) { return memory_file_size(m) - m.edge_count * kMemoryEdgeBytes; }

/// Loads into a memory that was valid before, and checks the "not loaded" state on failure.
MemoryStatus load_expect_reset(const Bytes& b) {
  static std::unique_ptr<VisualMemory> out = std::make_unique<VisualMemory>();
  *out = *small_memory();
  const MemoryStatus s = load_memory_file(b.data(), b.size(), *out);
  if (s != MemoryStatus::Ok) {
    EXPECT_FALSE(out->valid);
    EXPECT_EQ(out->image_count, 0);
    EXPECT_EQ(out->edge_count, 0);
  } else {
    EXPECT_TRUE(out->valid);
  }
  return s;
}

}  // namespace

TEST(MemoryFile, Crc32CheckValueAndChaining) {
  const char* s = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(s);
  EXPECT_EQ(crc32(p, 9), 0xCBF43926u);
  EXPECT_EQ(crc32(p + 4, 5, crc32(p, 4)), 0xCBF43926u);
  EXPECT_EQ(crc32(p, 0), 0u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
  const std::uint8_t zero = 0;
  EXPECT_EQ(crc32(&zero, 1), 0xD202EF8Du);  // zlib.crc32(b"\0")
}

TEST(MemoryFile, RoundTripIsBitIdentical) {
  const auto m = small_memory();
  const Bytes b = to_bytes(*m);
  EXPECT_EQ(b.size(), memory_file_size(*m));
  EXPECT_EQ(b.size(), 16 + 56 + (m->images[0].count + m->images[1].count + m->images[2].count) * 44 + 4 * 3 + 3 * 12u);
  auto loaded = std::make_unique<VisualMemory>();
  ASSERT_EQ(load_memory_file(b.data(), b.size(), *loaded), MemoryStatus::Ok);
  EXPECT_TRUE(loaded->valid);
  const Bytes again = to_bytes(*loaded);
  EXPECT_EQ(again, b);
  ASSERT_EQ(loaded->image_count, m->image_count);
  ASSERT_EQ(loaded->edge_count, m->edge_count);
  EXPECT_EQ(loaded->camera.cx, 319.5);
  for (Count i = 0; i < m->image_count; ++i) {
    ASSERT_EQ(loaded->images[i].count, m->images[i].count);
    EXPECT_EQ(std::memcmp(loaded->images[i].points, m->images[i].points, sizeof(Keypoint) * m->images[i].count), 0);
  }
  for (Count e = 0; e < m->edge_count; ++e) {
    EXPECT_EQ(loaded->edges[e].a, m->edges[e].a);
    EXPECT_EQ(loaded->edges[e].b, m->edges[e].b);
    EXPECT_EQ(loaded->edges[e].verified_matches, m->edges[e].verified_matches);
    EXPECT_EQ(std::memcmp(&loaded->edges[e].weight, &m->edges[e].weight, 4), 0);
  }
  // The header: magic, version 1, payload size, CRC of the payload.
  EXPECT_EQ(std::memcmp(b.data(), "VMNM", 4), 0);
  EXPECT_EQ(b[4], 1);
  EXPECT_EQ(b[5], 0);
  EXPECT_EQ(get_u32(b, 8), b.size() - 16);
  EXPECT_EQ(get_u32(b, 12), crc32(b.data() + 16, b.size() - 16));
}

TEST(MemoryFile, WriterErrors) {
  auto m = small_memory();
  Bytes b(memory_file_size(*m));
  std::size_t written = 7;
  EXPECT_EQ(write_memory_file(*m, nullptr, b.size(), written), MemoryStatus::InvalidArgument);
  EXPECT_EQ(written, 0u);
  EXPECT_EQ(write_memory_file(*m, b.data(), b.size() - 1, written), MemoryStatus::BufferTooSmall);
  m->valid = false;
  EXPECT_EQ(write_memory_file(*m, b.data(), b.size(), written), MemoryStatus::NotLoaded);
  // Changed after seal_memory(): valid is still true, the writer checks again and writes
  // nothing (a count beyond the capacity was written past the computed size).
  m->valid = true;
  const Bytes before = b;
  m->images[0].count = kMaxKeypointsPerImage + 1;
  EXPECT_EQ(write_memory_file(*m, b.data(), b.size(), written), MemoryStatus::KeypointCapacityExceeded);
  EXPECT_EQ(written, 0u);
  EXPECT_EQ(b, before);
  m = small_memory();
  m->edges[0].b = static_cast<std::uint16_t>(m->image_count);
  EXPECT_EQ(write_memory_file(*m, b.data(), b.size(), written), MemoryStatus::EdgeToMissingNode);
  EXPECT_EQ(written, 0u);
}

TEST(MemoryFile, HeaderErrorsEachHaveTheirStatus) {
  const auto m = small_memory();
  const Bytes good = to_bytes(*m);
  auto out = std::make_unique<VisualMemory>();
  EXPECT_EQ(load_memory_file(nullptr, 100, *out), MemoryStatus::InvalidArgument);
  EXPECT_FALSE(out->valid);
  EXPECT_EQ(load_expect_reset(Bytes(good.begin(), good.begin() + 15)), MemoryStatus::Truncated);
  Bytes b = good;
  b[0] = 'X';
  EXPECT_EQ(load_expect_reset(b), MemoryStatus::BadMagic);
  b = good;
  put_u16(b, 4, 2);
  EXPECT_EQ(load_expect_reset(b), MemoryStatus::UnsupportedVersion);
  b = good;
  put_u16(b, 6, 1);
  EXPECT_EQ(load_expect_reset(b), MemoryStatus::ValueOutOfRange);
  EXPECT_EQ(load_expect_reset(Bytes(good.begin(), good.end() - 1)), MemoryStatus::Truncated);
  b = good;
  b.push_back(0);
  EXPECT_EQ(load_expect_reset(b), MemoryStatus::SizeMismatch);
  b = good;
  put_u32(b, 8, 0xFFFFFFFFu);  // a huge payload size: no overflow, just truncated
  EXPECT_EQ(load_expect_reset(b), MemoryStatus::Truncated);
  b = good;
  b[kFirstImageAt + 4 + 10] ^= 0x10;  // one descriptor bit
  EXPECT_EQ(load_expect_reset(b), MemoryStatus::BadCrc);
  b = good;
  b[12] ^= 1;  // the CRC itself
  EXPECT_EQ(load_expect_reset(b), MemoryStatus::BadCrc);
  EXPECT_EQ(load_expect_reset(good), MemoryStatus::Ok);
}

TEST(MemoryFile, PayloadErrorsWithAValidCrcEachHaveTheirStatus) {
  const auto m = small_memory();
  const Bytes good = to_bytes(*m);
  const std::size_t k0 = kFirstImageAt + 4;  // first keypoint of image 0
  const std::size_t e0 = edges_at(*m);       // first edge
  struct Case {
    const char* what;
    MemoryStatus expected;
    void (*corrupt)(Bytes&, std::size_t k0, std::size_t e0);
  };
  const Case cases[] = {
      {"image count 0", MemoryStatus::ImageCapacityExceeded, [](Bytes& b, std::size_t, std::size_t) { put_u16(b, kImageCountAt, 0); }},
      {"image count > capacity", MemoryStatus::ImageCapacityExceeded,
       [](Bytes& b, std::size_t, std::size_t) { put_u16(b, kImageCountAt, static_cast<std::uint16_t>(kMaxMemoryImages + 1)); }},
      {"edge count > capacity", MemoryStatus::EdgeCapacityExceeded,
       [](Bytes& b, std::size_t, std::size_t) { put_u32(b, kEdgeCountAt, static_cast<std::uint32_t>(kMaxMemoryEdges) + 1); }},
      {"edge count huge", MemoryStatus::EdgeCapacityExceeded, [](Bytes& b, std::size_t, std::size_t) { put_u32(b, kEdgeCountAt, 0xFFFFFFFFu); }},
      {"keypoint count > capacity", MemoryStatus::KeypointCapacityExceeded,
       [](Bytes& b, std::size_t, std::size_t) { put_u16(b, kFirstImageAt, static_cast<std::uint16_t>(kMaxKeypointsPerImage + 1)); }},
      {"keypoint count larger than the data", MemoryStatus::SizeMismatch,
       [](Bytes& b, std::size_t, std::size_t) { put_u16(b, kFirstImageAt, static_cast<std::uint16_t>(kMaxKeypointsPerImage)); }},
      {"one more edge than stored", MemoryStatus::SizeMismatch, [](Bytes& b, std::size_t, std::size_t) { put_u32(b, kEdgeCountAt, 4); }},
      {"one edge fewer than stored (bytes left over)", MemoryStatus::SizeMismatch,
       [](Bytes& b, std::size_t, std::size_t) { put_u32(b, kEdgeCountAt, 2); }},
      {"payload reserved", MemoryStatus::ValueOutOfRange, [](Bytes& b, std::size_t, std::size_t) { put_u16(b, kImageCountAt + 2, 9); }},
      {"image reserved", MemoryStatus::ValueOutOfRange, [](Bytes& b, std::size_t, std::size_t) { put_u16(b, kFirstImageAt + 2, 1); }},
      {"NaN keypoint", MemoryStatus::NonFiniteValue,
       [](Bytes& b, std::size_t k, std::size_t) { put_f32(b, k, std::numeric_limits<float>::quiet_NaN()); }},
      {"Inf keypoint", MemoryStatus::NonFiniteValue,
       [](Bytes& b, std::size_t k, std::size_t) { put_f32(b, k + 4, std::numeric_limits<float>::infinity()); }},
      {"Inf camera", MemoryStatus::NonFiniteValue,
       [](Bytes& b, std::size_t, std::size_t) { put_f64(b, kP + 8, std::numeric_limits<double>::infinity()); }},
      {"NaN width", MemoryStatus::NonFiniteValue,
       [](Bytes& b, std::size_t, std::size_t) { put_f64(b, kP + 32, std::numeric_limits<double>::quiet_NaN()); }},
      {"fx <= 0", MemoryStatus::ValueOutOfRange, [](Bytes& b, std::size_t, std::size_t) { put_f64(b, kP, -800.0); }},
      {"keypoint outside the image", MemoryStatus::ValueOutOfRange, [](Bytes& b, std::size_t k, std::size_t) { put_f32(b, k, 640.0f); }},
      {"negative keypoint", MemoryStatus::ValueOutOfRange, [](Bytes& b, std::size_t k, std::size_t) { put_f32(b, k + 4, -0.5f); }},
      {"edge to a missing node", MemoryStatus::EdgeToMissingNode, [](Bytes& b, std::size_t, std::size_t e) { put_u16(b, e + 2, 3); }},
      {"edge to node 65535", MemoryStatus::EdgeToMissingNode, [](Bytes& b, std::size_t, std::size_t e) { put_u16(b, e, 0xFFFF); }},
      {"self loop", MemoryStatus::InvalidEdge, [](Bytes& b, std::size_t, std::size_t e) { put_u16(b, e + 2, 0); }},
      {"duplicate edge (reversed)", MemoryStatus::InvalidEdge,
       [](Bytes& b, std::size_t, std::size_t e) { put_u16(b, e + 12, 1); put_u16(b, e + 14, 0); }},
      {"zero verified matches", MemoryStatus::InvalidEdge, [](Bytes& b, std::size_t, std::size_t e) { put_u16(b, e + 4, 0); }},
      {"edge reserved", MemoryStatus::InvalidEdge, [](Bytes& b, std::size_t, std::size_t e) { put_u16(b, e + 6, 5); }},
      {"weight 0", MemoryStatus::InvalidEdge, [](Bytes& b, std::size_t, std::size_t e) { put_f32(b, e + 8, 0.0f); }},
      {"negative weight", MemoryStatus::InvalidEdge, [](Bytes& b, std::size_t, std::size_t e) { put_f32(b, e + 8, -1.0f); }},
      {"NaN weight", MemoryStatus::NonFiniteValue,
       [](Bytes& b, std::size_t, std::size_t e) { put_f32(b, e + 8, std::numeric_limits<float>::quiet_NaN()); }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Bytes b = good;
    c.corrupt(b, k0, e0);
    fix_header(b);
    EXPECT_EQ(load_expect_reset(b), c.expected);
  }
}

TEST(MemoryFile, EveryTruncationOffsetIsRefused) {
  const Bytes good = to_bytes(*small_memory());
  auto out = std::make_unique<VisualMemory>();
  for (std::size_t len = 0; len < good.size(); ++len) {
    *out = *small_memory();
    ASSERT_EQ(load_memory_file(good.data(), len, *out), MemoryStatus::Truncated) << len;
    ASSERT_FALSE(out->valid);
    ASSERT_EQ(out->image_count, 0);
  }
}

TEST(MemoryFile, RandomBitFlipsAreAlwaysDetected) {
  const Bytes good = to_bytes(*small_memory());
  auto out = std::make_unique<VisualMemory>();
  std::mt19937_64 rng(4);
  int by_status[64] = {};
  for (int trial = 0; trial < 3000; ++trial) {
    Bytes b = good;
    const int flips = 1 + static_cast<int>(rng() % 3);  // 1 to 3 bits: CRC-32 detects all
    for (int f = 0; f < flips; ++f) {
      const std::size_t bit = rng() % (b.size() * 8);
      b[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    }
    if (b == good) continue;
    const MemoryStatus s = load_memory_file(b.data(), b.size(), *out);
    ASSERT_NE(s, MemoryStatus::Ok) << "trial " << trial;
    ASSERT_FALSE(out->valid);
    ++by_status[static_cast<int>(s)];
  }
  EXPECT_GT(by_status[static_cast<int>(MemoryStatus::BadCrc)], 2000);
}

TEST(MemoryFile, RandomPayloadCorruptionWithAValidCrcNeverLoadsGarbage) {
  // Fuzz the semantic checks: random bytes overwritten, the header fixed, then either a clear
  // error (and "not loaded") or a memory that passes validate_memory().
  const Bytes good = to_bytes(*small_memory());
  auto out = std::make_unique<VisualMemory>();
  std::mt19937_64 rng(11);
  int ok = 0, refused = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    Bytes b = good;
    const int n = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < n; ++k) b[kP + rng() % (b.size() - kP)] = static_cast<std::uint8_t>(rng());
    if (rng() % 4 == 0) b.resize(kP + rng() % (b.size() - kP));  // sometimes a short payload too
    fix_header(b);
    const MemoryStatus s = load_memory_file(b.data(), b.size(), *out);
    if (s == MemoryStatus::Ok) {
      ++ok;
      ASSERT_TRUE(out->valid);
      ASSERT_EQ(validate_memory(*out), MemoryStatus::Ok);
    } else {
      ++refused;
      ASSERT_FALSE(out->valid);
      ASSERT_EQ(out->image_count, 0);
      ASSERT_STRNE(to_string(s), "unknown memory status");
    }
  }
  EXPECT_GT(refused, 0);
  EXPECT_GT(ok, 0);  // a changed descriptor bit is a valid (different) memory
}

TEST(MemoryFile, StatusStringsAreDistinct) {
  for (int a = 0; a <= static_cast<int>(MemoryStatus::PathBuildFailed); ++a)
    for (int b = a + 1; b <= static_cast<int>(MemoryStatus::PathBuildFailed); ++b)
      EXPECT_STRNE(to_string(static_cast<MemoryStatus>(a)), to_string(static_cast<MemoryStatus>(b)));
}
