// vmnav-fuzz-corpus: writes the seed corpus of the fuzz targets from real inputs
// (tests/fuzz/make_corpus.sh runs it; the output is committed under tests/fuzz/corpus/).
//
//   vmnav-fuzz-corpus MEMORY.vmm OUT_DIR
//
// memory_file/: cut-downs of a memory learnt by `vmnav-sim memory build` (MEMORY.vmm): the
//   first N images with their first K keypoints and the edges among them, sealed and written by
//   the project's writer (write_memory_file); each file twice, with the mode byte 0 (loaded as
//   is) and 1 (header repaired; see fuzz_memory_file.cpp). The learnt file itself is ~190 kB,
//   too large a seed for 20 s runs.
// wire/: streams in fuzz_wire.cpp's record format: the frames TickEncoder sends for a velocity
//   ramp and a fault / resume sequence (raw frames, DLC 8, the encoder's CRC), and the same as
//   encoded-tick records.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "vmnav/core/memory/memory_file.hpp"
#include "vmnav/hal/linux/feature_datagram.hpp"
#include "vmnav/wire/wire_format.hpp"

using namespace vmnav;
using namespace vmnav::memory;

namespace {

VisualMemory g_full, g_cut;

bool write_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  std::printf("  %s (%zu bytes)\n", path.c_str(), bytes.size());
  return static_cast<bool>(out);
}

bool memory_seed(const std::string& dir, int images, int keypoints) {
  g_cut.reset();
  g_cut.camera = g_full.camera;
  g_cut.image_count = images < g_full.image_count ? images : g_full.image_count;
  for (Count i = 0; i < g_cut.image_count; ++i) {
    const KeypointList& src = g_full.images[i];
    g_cut.images[i].count = src.count < keypoints ? src.count : keypoints;
    for (Count k = 0; k < g_cut.images[i].count; ++k) g_cut.images[i].points[k] = src.points[k];
  }
  for (Count e = 0; e < g_full.edge_count; ++e) {
    const MemoryEdge& edge = g_full.edges[e];
    if (edge.a < g_cut.image_count && edge.b < g_cut.image_count) g_cut.edges[g_cut.edge_count++] = edge;
  }
  if (seal_memory(g_cut) != MemoryStatus::Ok) return false;
  std::vector<std::uint8_t> file(memory_file_size(g_cut));
  std::size_t written = 0;
  if (write_memory_file(g_cut, file.data(), file.size(), written) != MemoryStatus::Ok) return false;
  const std::string stem = dir + "/learnt_" + std::to_string(g_cut.image_count) + "x" + std::to_string(keypoints);
  for (std::uint8_t mode = 0; mode < 2; ++mode) {
    std::vector<std::uint8_t> seed{mode};
    seed.insert(seed.end(), file.begin(), file.end());
    if (!write_file(stem + "_mode" + std::to_string(mode), seed)) return false;
  }
  return true;
}

void put_frame(std::vector<std::uint8_t>& s, int kind, std::uint8_t time_step, const wire::CanFrame& f) {
  s.push_back(static_cast<std::uint8_t>(kind | (time_step << 4)));  // no CRC repair, DLC 8
  s.insert(s.end(), f.data, f.data + wire::kCanMaxDataLength);
}

void put_u16(std::vector<std::uint8_t>& s, std::uint16_t v) {
  s.push_back(static_cast<std::uint8_t>(v & 0xFFu));
  s.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put_u32(std::vector<std::uint8_t>& s, std::uint32_t v) {
  put_u16(s, static_cast<std::uint16_t>(v & 0xFFFFu));
  put_u16(s, static_cast<std::uint16_t>(v >> 16));
}

struct Tick {
  Vec6 v;
  wire::StatusReport report;
};

// Raw frames as the firmware sends them (TickEncoder, default configuration), every 40 ms.
std::vector<std::uint8_t> raw_stream(const std::vector<Tick>& ticks) {
  std::vector<std::uint8_t> s{0x00};  // receiver: resync 1, max step 1, 20 ms pair window, feedback on
  wire::TickEncoder enc;
  enc.configure(wire::WireConfig{});
  for (const Tick& t : ticks) {
    wire::TickFrames f;
    enc.encode(t.v, t.report, wire::OutputGuard::None, f);
    put_frame(s, 0, 8, f.linear);  // +40 ms
    put_frame(s, 1, 0, f.angular);
    put_frame(s, 2, 0, f.status);
  }
  return s;
}

// The same ticks as encoded-tick records (fuzz_wire.cpp: op 0x07, shift 4 = x1).
std::vector<std::uint8_t> encoded_stream(const std::vector<Tick>& ticks) {
  std::vector<std::uint8_t> s{0x00};
  for (const Tick& t : ticks) {
    s.push_back(0x07 | (8 << 4));
    s.push_back(4);
    for (int k = 0; k < 6; ++k) put_u16(s, static_cast<std::uint16_t>(static_cast<std::int16_t>(t.v[k] * 10000)));
    s.push_back(0);  // no NaN / Inf
    s.push_back(static_cast<std::uint8_t>(t.report.state));
    s.push_back(static_cast<std::uint8_t>(t.report.fault));
    put_u32(s, static_cast<std::uint32_t>(t.report.interest_set));
    put_u32(s, static_cast<std::uint32_t>(t.report.visible_count));
    put_u32(s, t.report.overrun_count);
    s.push_back(t.report.flags);  // not held, no forced guard
    s.push_back(0);                // every frame, linear first
  }
  return s;
}

std::vector<Tick> ramp() {
  std::vector<Tick> ticks;
  for (int i = 0; i < 12; ++i) {
    Tick t;
    const Real a = Real(i) / 11;
    t.v << 0.05 * a, -0.02 * a, 0.1 * a, 0.003 * a, -0.01 * a, 0.00004;
    t.report.state = NavState::Navigating;
    t.report.fault = FaultReason::None;
    t.report.interest_set = i / 4;
    t.report.visible_count = 40 + i;
    t.report.flags = static_cast<std::uint8_t>(wire::kFlagStepped | (i % 4 == 0 ? wire::kFlagSetChanged : 0));
    ticks.push_back(t);
  }
  return ticks;
}

// A fault (too few points, then set lost) and the resume rule (3 good ticks at zero, status
// Resuming, then moving again), as the navigator reports them.
std::vector<Tick> fault_and_resume() {
  std::vector<Tick> ticks;
  for (int i = 0; i < 10; ++i) {
    Tick t;
    t.v.setZero();
    const bool fault = i >= 2 && i < 5, resuming = i >= 5 && i < 8;
    if (i < 2) t.v << 0.05, 0, 0.1, 0, 0, 0;
    if (i >= 8) t.v << 0.01 * (i - 7), 0, 0.02, 0, 0, 0;
    t.report.state = fault ? NavState::Fault : NavState::Navigating;
    t.report.fault = i == 2 ? FaultReason::TooFewPoints
                     : fault ? FaultReason::SetLost
                     : resuming ? FaultReason::Resuming : FaultReason::None;
    t.report.interest_set = 3;
    t.report.visible_count = fault ? 2 : 30;
    t.report.overrun_count = static_cast<std::uint32_t>(i / 3);
    t.report.flags = wire::kFlagStepped;
    ticks.push_back(t);
  }
  return ticks;
}

// datagrams/: a mode byte (fuzz_datagrams.cpp) + a datagram as the encoders write it.
bool datagram_seed(const std::string& path, std::uint8_t mode, const std::uint8_t* bytes, std::size_t n) {
  std::vector<std::uint8_t> seed(1, mode);
  seed.insert(seed.end(), bytes, bytes + n);
  return write_file(path, seed);
}

bool datagram_seeds(const std::string& dir) {
  using namespace vmnav::hal::linux_impl;
  static TrackedFrame frame{};
  frame.count = 6;
  for (Count k = 0; k < frame.count; ++k) {
    frame.points[k].id = 100 + 3 * k;
    frame.points[k].xp = Vec2(40.25 + 90 * k, 300.5 - 35 * k);
  }
  std::vector<std::uint8_t> b(kFeatureMaxBytes > kPredictionMaxBytes ? kFeatureMaxBytes : kPredictionMaxBytes);
  std::size_t n = encode_feature_datagram(frame, 12, 480000000, false, b.data(), b.size());
  bool ok = n > 0 && datagram_seed(dir + "/feature_6", 0, b.data(), n);
  n = encode_feature_datagram(frame, 13, 0, true, b.data(), b.size());
  ok = ok && n > 0 && datagram_seed(dir + "/feature_end", 0, b.data(), n);
  PredictedPoint pts[4];
  for (int k = 0; k < 4; ++k) {
    pts[k].id = 200 + k;
    pts[k].u = 10.5f + 100.0f * static_cast<float>(k);
    pts[k].v = 470.25f - 50.0f * static_cast<float>(k);
    pts[k].set = static_cast<std::int16_t>(k / 2);
    pts[k].parallax = k != 3;
  }
  n = encode_prediction_datagram(Predictions{pts, 4, 1}, 12, 480000000, b.data(), b.size());
  ok = ok && n > 0 && datagram_seed(dir + "/prediction_4", 1, b.data(), n);
  n = encode_prediction_datagram(Predictions{}, 13, 520000000, b.data(), b.size());
  ok = ok && n > 0 && datagram_seed(dir + "/prediction_empty", 1, b.data(), n);
  static vmnav::memory::KeypointList view{};
  view.count = 3;
  for (Count k = 0; k < view.count; ++k) {
    view.points[k].u = 20.5f + 200.0f * static_cast<float>(k);
    view.points[k].v = 460.25f - 150.0f * static_cast<float>(k);
    for (Count w = 0; w < vmnav::memory::kDescriptorWords; ++w)
      view.points[k].descriptor.words[w] = 0x01234567u * static_cast<std::uint32_t>(8 * k + w + 1);
  }
  std::vector<std::uint8_t> v(kViewMaxBytes);
  n = encode_view_datagram(view, 1, 400000000, v.data(), v.size());
  ok = ok && n > 0 && datagram_seed(dir + "/view_3", 8, v.data(), n);
  vmnav::hal::ViewRequest request;
  request.state = NavState::Fault;
  request.fault = FaultReason::SetLost;
  request.capture_time = 560000000;
  n = encode_view_request_datagram(request, 1, v.data(), v.size());
  return ok && n > 0 && datagram_seed(dir + "/view_request", 9, v.data(), n);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s MEMORY.vmm OUT_DIR\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const MemoryStatus s = load_memory_file(bytes.data(), bytes.size(), g_full);
  if (s != MemoryStatus::Ok) {
    std::fprintf(stderr, "%s: %s\n", argv[1], to_string(s));
    return 1;
  }
  const std::string out = argv[2];
  std::printf("memory_file/ (from %s: %d images, %d edges)\n", argv[1], g_full.image_count, g_full.edge_count);
  bool ok = memory_seed(out + "/memory_file", 2, 8) && memory_seed(out + "/memory_file", 4, 12) &&
            memory_seed(out + "/memory_file", 7, 3) && memory_seed(out + "/memory_file", 1, 0);
  std::printf("wire/\n");
  ok = ok && write_file(out + "/wire/ramp_raw", raw_stream(ramp())) &&
       write_file(out + "/wire/fault_resume_raw", raw_stream(fault_and_resume())) &&
       write_file(out + "/wire/ramp_encoded", encoded_stream(ramp())) &&
       write_file(out + "/wire/fault_resume_encoded", encoded_stream(fault_and_resume()));
  std::printf("datagrams/\n");
  ok = ok && datagram_seeds(out + "/datagrams");
  if (!ok) {
    std::fprintf(stderr, "could not write the corpus\n");
    return 1;
  }
  return 0;
}
