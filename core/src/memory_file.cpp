// The memory file: explicit little-endian serialization, CRC-32, and a loader that checks
// every size and value before using it (memory_file.hpp, docs/memory-format.md).
#include "vmnav/core/memory/memory_file.hpp"

#include "vmnav/core/bytes.hpp"

namespace vmnav::memory {

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  if (data == nullptr) return crc;
  std::uint32_t c = ~crc;
  for (std::size_t i = 0; i < size; ++i) {
    c ^= data[i];
    for (int bit = 0; bit < 8; ++bit) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

namespace {

std::size_t clamp_count(Count c, Count cap) {
  return static_cast<std::size_t>(c < 0 ? 0 : (c > cap ? cap : c));
}

using Writer = bytes::Writer;
using Reader = bytes::Reader;

std::size_t payload_size(const VisualMemory& m) {
  const std::size_t images = clamp_count(m.image_count, kMaxMemoryImages);
  std::size_t bytes = kMemoryCameraBytes + 2 + 2 + 4;
  for (std::size_t i = 0; i < images; ++i)
    bytes += 4 + clamp_count(m.images[i].count, kMaxKeypointsPerImage) * kMemoryKeypointBytes;
  return bytes + clamp_count(m.edge_count, kMaxMemoryEdges) * kMemoryEdgeBytes;
}

}  // namespace

std::size_t memory_file_size(const VisualMemory& memory) {
  return kMemoryHeaderBytes + payload_size(memory);
}

MemoryStatus write_memory_file(const VisualMemory& memory, std::uint8_t* buffer,
                               std::size_t capacity, std::size_t& written) {
  written = 0;
  if (buffer == nullptr) return MemoryStatus::InvalidArgument;
  if (!memory.valid) return MemoryStatus::NotLoaded;
  // Checked again, not trusted: a memory changed after seal_memory() keeps valid = true, and
  // a count beyond its capacity would be written past the size computed below (clamped).
  const MemoryStatus vs = validate_memory(memory);
  if (vs != MemoryStatus::Ok) return vs;
  const std::size_t total = memory_file_size(memory);
  if (capacity < total) return MemoryStatus::BufferTooSmall;

  Writer w{buffer, kMemoryHeaderBytes};
  const MemoryCamera& c = memory.camera;
  w.f64(static_cast<double>(c.fx));
  w.f64(static_cast<double>(c.fy));
  w.f64(static_cast<double>(c.cx));
  w.f64(static_cast<double>(c.cy));
  w.f64(static_cast<double>(c.width));
  w.f64(static_cast<double>(c.height));
  w.u16(static_cast<std::uint16_t>(memory.image_count));  // valid: <= kMaxMemoryImages <= 65535
  w.u16(0);
  w.u32(static_cast<std::uint32_t>(memory.edge_count));
  for (Count i = 0; i < memory.image_count; ++i) {
    const KeypointList& img = memory.images[i];
    w.u16(static_cast<std::uint16_t>(img.count));
    w.u16(0);
    for (Count k = 0; k < img.count; ++k) {
      const Keypoint& kp = img.points[k];
      w.f32(kp.u);
      w.f32(kp.v);
      for (Count q = 0; q < kDescriptorWords; ++q) w.u32(kp.descriptor.words[q]);
      w.u32(static_cast<std::uint32_t>(kp.debug_id));
    }
  }
  for (Count e = 0; e < memory.edge_count; ++e) {
    const MemoryEdge& edge = memory.edges[e];
    w.u16(edge.a);
    w.u16(edge.b);
    w.u16(edge.verified_matches);
    w.u16(edge.reserved);
    w.f32(edge.weight);
  }
  const std::size_t payload = w.pos - kMemoryHeaderBytes;
  Writer h{buffer, 0};
  for (int k = 0; k < 4; ++k) h.u8(kMemoryMagic[k]);
  h.u16(kMemoryFormatVersion);
  h.u16(0);
  h.u32(static_cast<std::uint32_t>(payload));
  h.u32(crc32(buffer + kMemoryHeaderBytes, payload));
  written = w.pos;
  return MemoryStatus::Ok;
}

namespace {

MemoryStatus parse(const std::uint8_t* data, std::size_t size, VisualMemory& out) {
  if (data == nullptr) return MemoryStatus::InvalidArgument;
  if (size < kMemoryHeaderBytes) return MemoryStatus::Truncated;
  Reader h{data, kMemoryHeaderBytes, 0, true};
  for (int k = 0; k < 4; ++k)
    if (h.u8() != kMemoryMagic[k]) return MemoryStatus::BadMagic;
  if (h.u16() != kMemoryFormatVersion) return MemoryStatus::UnsupportedVersion;
  if (h.u16() != 0) return MemoryStatus::ValueOutOfRange;
  const std::uint32_t payload = h.u32();
  const std::uint32_t crc = h.u32();
  // size >= 16 here, so the subtraction cannot wrap; the comparison works for any u32 payload.
  if (size - kMemoryHeaderBytes < payload) return MemoryStatus::Truncated;
  if (size - kMemoryHeaderBytes > payload) return MemoryStatus::SizeMismatch;
  if (crc32(data + kMemoryHeaderBytes, payload) != crc) return MemoryStatus::BadCrc;

  Reader r{data + kMemoryHeaderBytes, payload, 0, true};
  MemoryCamera& c = out.camera;
  c.fx = static_cast<Real>(r.f64());
  c.fy = static_cast<Real>(r.f64());
  c.cx = static_cast<Real>(r.f64());
  c.cy = static_cast<Real>(r.f64());
  c.width = static_cast<Real>(r.f64());
  c.height = static_cast<Real>(r.f64());
  const std::uint16_t images = r.u16();
  const std::uint16_t reserved = r.u16();
  const std::uint32_t edges = r.u32();
  if (!r.ok) return MemoryStatus::SizeMismatch;
  if (images == 0 || images > kMaxMemoryImages) return MemoryStatus::ImageCapacityExceeded;
  if (edges > static_cast<std::uint32_t>(kMaxMemoryEdges)) return MemoryStatus::EdgeCapacityExceeded;
  if (reserved != 0) return MemoryStatus::ValueOutOfRange;
  for (Count i = 0; i < images; ++i) {
    KeypointList& img = out.images[i];
    const std::uint16_t count = r.u16();
    const std::uint16_t img_reserved = r.u16();
    if (!r.ok) return MemoryStatus::SizeMismatch;
    if (count > kMaxKeypointsPerImage) return MemoryStatus::KeypointCapacityExceeded;
    if (img_reserved != 0) return MemoryStatus::ValueOutOfRange;
    if (!r.have(static_cast<std::size_t>(count) * kMemoryKeypointBytes)) return MemoryStatus::SizeMismatch;
    img.count = count;
    for (Count k = 0; k < count; ++k) {
      Keypoint& kp = img.points[k];
      kp.u = r.f32();
      kp.v = r.f32();
      for (Count q = 0; q < kDescriptorWords; ++q) kp.descriptor.words[q] = r.u32();
      kp.debug_id = static_cast<std::int32_t>(r.u32());
    }
  }
  out.image_count = images;
  if (!r.have(static_cast<std::size_t>(edges) * kMemoryEdgeBytes)) return MemoryStatus::SizeMismatch;
  for (std::uint32_t e = 0; e < edges; ++e) {
    MemoryEdge& edge = out.edges[e];
    edge.a = r.u16();
    edge.b = r.u16();
    edge.verified_matches = r.u16();
    edge.reserved = r.u16();
    edge.weight = r.f32();
  }
  out.edge_count = static_cast<Count>(edges);
  if (!r.ok) return MemoryStatus::SizeMismatch;
  if (r.pos != payload) return MemoryStatus::SizeMismatch;
  return validate_memory(out);
}

}  // namespace

MemoryStatus load_memory_file(const std::uint8_t* data, std::size_t size, VisualMemory& out) {
  out.reset();
  const MemoryStatus s = parse(data, size, out);
  if (s != MemoryStatus::Ok) {
    out.reset();
    return s;
  }
  out.valid = true;
  return MemoryStatus::Ok;
}

}  // namespace vmnav::memory
