// Golden replay files (core/include/vmnav/core/replay/replay.hpp): written by the simulation,
// read back by the core reader exactly (parameters, path, frames), replayed to the same
// output hashes, and every corruption reported with its status, never a crash.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>
#include <type_traits>
#include <string>
#include <vector>

#include "vmnav/sim/replay_writer.hpp"
#include "vmnav/sim/runner.hpp"

using namespace vmnav;
using namespace vmnav::sim;

namespace {

struct Recording {
  Scenario sc;
  RenderedPath rp;
  std::vector<std::uint8_t> bytes;
  std::uint32_t ticks{0};
};

const Recording& exp1_recording() {
  static Recording* r = [] {
    auto* x = new Recording;
    x->sc = load_scenario(std::string(VMNAV_SCENARIO_DIR) + "/exp1_object_5dof.json");
    x->rp = render_path(x->sc);
    ReplayWriter w(x->sc.nav, *x->rp.path);
    RunOptions o;
    o.quiet = true;
    o.on_tick = [&](const TrackedFrame& f, Real t, const NavOutput& out) { w.add_tick(f, t, out); };
    run_scenario(x->sc, x->rp, o);
    x->bytes = w.bytes();
    x->ticks = w.ticks();
    return x;
  }();
  return *r;
}

// A source over a buffer that records the largest single read (replay::run must stream).
class CountingSource final : public replay::ByteSource {
 public:
  explicit CountingSource(const std::vector<std::uint8_t>& b) : src_(b.data(), b.size()) {}
  bool read(std::uint8_t* dst, std::size_t n) override {
    if (n > largest) largest = n;
    ++reads;
    return src_.read(dst, n);
  }
  std::size_t left() const { return src_.left(); }
  std::size_t largest{0};
  std::size_t reads{0};

 private:
  replay::MemorySource src_;
};

// Replays a buffer the way vmnav-replay does (replay::run); returns the first mismatching
// tick, -1 on a full match, -2 on a file error (st says which).
long replay_buffer(const std::vector<std::uint8_t>& b, replay::ReplayStatus& st) {
  static replay::Workspace* ws = new replay::Workspace;  // ~90 kB, reused
  CountingSource src(b);
  const replay::Result r = replay::run(src, *ws, nullptr);
  st = r.status;
  if (st != replay::ReplayStatus::Ok) return -2;
  return r.match() ? -1 : static_cast<long>(r.first_mismatch);
}

TEST(Replay, RoundTripReadsBackTheExactSetup) {
  const Recording& r = exp1_recording();
  replay::Header h;
  ASSERT_EQ(replay::read_header(r.bytes.data(), r.bytes.size(), h), replay::ReplayStatus::Ok);
  EXPECT_EQ(h.tick_count, r.ticks);
  auto path = std::make_unique<ImagePath>();
  NavigatorParams q;
  ASSERT_EQ(replay::read_setup(r.bytes.data() + replay::kHeaderBytes, h.setup_bytes, q, *path),
            replay::ReplayStatus::Ok);
  const ImagePath& p = *r.rp.path;
  ASSERT_EQ(path->image_count, p.image_count);
  for (Count i = 0; i < p.image_count; ++i) {
    ASSERT_EQ(path->images[i].count, p.images[i].count);
    for (Count k = 0; k < p.images[i].count; ++k) {
      EXPECT_EQ(path->images[i].points[k].id, p.images[i].points[k].id);
      EXPECT_EQ(path->images[i].points[k].xp(), p.images[i].points[k].xp());
    }
  }
  for (Count i = 0; i < p.set_count(); ++i) {
    ASSERT_EQ(path->sets[i].count, p.sets[i].count);
    for (Count k = 0; k < p.sets[i].count; ++k) EXPECT_EQ(path->sets[i].ids[k], p.sets[i].ids[k]);
  }
  EXPECT_EQ(q.lambda, r.sc.nav.lambda);
  EXPECT_EQ(q.skip_needs_progress, r.sc.nav.skip_needs_progress);
  EXPECT_EQ(q.final_servo, r.sc.nav.final_servo);
  EXPECT_EQ(q.dw_max, r.sc.nav.dw_max);
}

// Every byte of NavigatorParams travels through the replay format (ReplayWriter -> read_setup),
// without a list of fields to keep in step with the struct: a field added to NavigatorParams
// and forgotten by the writer or the reader fails here. The struct's own bytes are told from
// its padding by constructing it over two different fill patterns (an initialized member has
// the same bytes in both); then each of those bytes in turn has its lowest bit flipped,
// is written and read back: it must come back flipped (or be refused as a bad value, e.g. an
// enum out of range: then the reader looked at it).
TEST(Replay, EveryByteOfTheParametersIsRecorded) {
  static_assert(std::is_trivially_copyable<NavigatorParams>::value, "compared byte by byte");
  constexpr std::size_t n = sizeof(NavigatorParams);
  alignas(NavigatorParams) unsigned char fill_a[n];
  alignas(NavigatorParams) unsigned char fill_b[n];
  std::memset(fill_a, 0xAA, n);
  std::memset(fill_b, 0x55, n);
  new (fill_a) NavigatorParams;  // default-initialized: the padding keeps its fill
  new (fill_b) NavigatorParams;
  std::vector<std::size_t> field_bytes;
  for (std::size_t i = 0; i < n; ++i)
    if (fill_a[i] == fill_b[i]) field_bytes.push_back(i);
  ASSERT_GT(field_bytes.size(), n / 2);
  const Recording& r = exp1_recording();
  auto path = std::make_unique<ImagePath>();
  int refused = 0;
  for (const std::size_t i : field_bytes) {
    NavigatorParams flipped;
    unsigned char bytes[n];
    std::memcpy(bytes, fill_a, n);
    bytes[i] ^= 1u;
    std::memcpy(&flipped, bytes, n);
    const std::vector<std::uint8_t> file = sim::ReplayWriter(flipped, *r.rp.path).bytes();
    replay::Header h;
    ASSERT_EQ(replay::read_header(file.data(), file.size(), h), replay::ReplayStatus::Ok);
    alignas(NavigatorParams) unsigned char back[n];
    std::memcpy(back, fill_a, n);
    auto* q = new (back) NavigatorParams;
    const replay::ReplayStatus st = replay::read_setup(file.data() + replay::kHeaderBytes, h.setup_bytes, *q, *path);
    if (st == replay::ReplayStatus::BadValue) {
      ++refused;
      continue;
    }
    ASSERT_EQ(st, replay::ReplayStatus::Ok) << "byte " << i;
    unsigned char got[n];
    std::memcpy(got, q, n);
    for (const std::size_t k : field_bytes)
      ASSERT_EQ(got[k], bytes[k]) << "byte " << k << " of NavigatorParams (flipped: byte " << i
                                  << ") does not survive the replay format: a field the writer or read_setup misses";
  }
  std::printf("NavigatorParams: %zu bytes, %zu of them fields, each recorded (%d flips refused as bad values)\n", n,
              field_bytes.size(), refused);
}

// Where tick k's record starts (its u32 length prefix).
std::size_t tick_offset(const std::vector<std::uint8_t>& b, int k) {
  replay::Header h;
  replay::read_header(b.data(), b.size(), h);
  std::size_t at = replay::kHeaderBytes + h.setup_bytes;
  for (int q = 0; q < k; ++q) at += 4 + replay::load_u32(b.data() + at);
  return at;
}

TEST(Replay, ReplayReproducesEveryTickAndAChangedInputIsFound) {
  const Recording& r = exp1_recording();
  replay::ReplayStatus st;
  EXPECT_EQ(replay_buffer(r.bytes, st), -1);
  EXPECT_EQ(st, replay::ReplayStatus::Ok);
  // One pixel of one tracked point of tick 100 moved by 1e-9 px: found at that tick (or
  // later, when it does not change that tick's rounded outputs).
  std::vector<std::uint8_t> b = r.bytes;
  const std::size_t u_at = tick_offset(b, 100) + 4 + 8 + 4 + 4;  // record length, t, count, first point's id
  double u;
  std::memcpy(&u, b.data() + u_at, 8);
  u += 1e-9;
  std::memcpy(b.data() + u_at, &u, 8);
  const long first = replay_buffer(b, st);
  std::printf("a 1e-9 px change at tick 100: first differing tick %ld\n", first);
  EXPECT_GE(first, 100);
}

// sim::rerecord (vmnav-rerecord): a recording of this build comes back byte for byte; one
// whose recorded outputs are not this build's (here: a tick's hash altered, as a deliberate
// change of the core would) is written with this build's outputs and then replays MATCH,
// with the frames untouched; a broken recording is refused.
TEST(Replay, RerecordKeepsTheFramesAndWritesThisBuildsOutputs) {
  const Recording& r = exp1_recording();
  const Rerecorded same = rerecord(r.bytes);
  EXPECT_EQ(same.ticks, r.ticks);
  EXPECT_EQ(same.changed, 0u);
  EXPECT_EQ(same.first_changed, -1);
  EXPECT_TRUE(same.bytes == r.bytes);

  std::vector<std::uint8_t> b = r.bytes;
  const std::size_t at = tick_offset(b, 200);
  const std::size_t hash_at = at + 4 + replay::load_u32(b.data() + at) - 8;  // the record's last field
  b[hash_at] ^= 0x5a;
  replay::ReplayStatus st;
  ASSERT_EQ(replay_buffer(b, st), 200);
  const Rerecorded mended = rerecord(b);
  EXPECT_EQ(mended.changed, 1u);
  EXPECT_EQ(mended.first_changed, 200);
  EXPECT_EQ(replay_buffer(mended.bytes, st), -1);
  EXPECT_TRUE(mended.bytes == r.bytes);  // the frames, the setup and the other hashes as they were

  std::vector<std::uint8_t> cut(r.bytes.begin(), r.bytes.end() - 3);
  EXPECT_THROW(rerecord(cut), std::runtime_error);
  std::vector<std::uint8_t> longer = r.bytes;
  longer.push_back(0);
  EXPECT_THROW(rerecord(longer), std::runtime_error);
}

TEST(Replay, RunStreamsTheFileInFixedMemoryAndObservesEveryTick) {
  const Recording& r = exp1_recording();
  struct Observer final : replay::TickObserver {
    std::uint32_t before{0}, after{0};
    bool in_order{true};
    void before_step(std::uint32_t tick, const TrackedFrame&, double) override { in_order = in_order && tick == before++; }
    void after_step(std::uint32_t tick, const NavOutput&) override { in_order = in_order && tick == after++; }
  } obs;
  auto ws = std::make_unique<replay::Workspace>();
  CountingSource src(r.bytes);
  const replay::Result res = replay::run(src, *ws, &obs);
  EXPECT_TRUE(res.match());
  EXPECT_EQ(res.load, Status::Ok);
  EXPECT_EQ(res.ticks, r.ticks);
  EXPECT_EQ(res.ticks_run, r.ticks);
  EXPECT_EQ(obs.before, r.ticks);
  EXPECT_EQ(obs.after, r.ticks);
  EXPECT_TRUE(obs.in_order);
  EXPECT_EQ(res.final_state, NavState::Converged);
  EXPECT_EQ(src.left(), 0u);  // read to the last byte, not beyond
  // No read is larger than a tick record: the setup (tens of kB) streams in 256-byte pieces.
  EXPECT_LE(src.largest, replay::kMaxTickBytes);
  replay::Header h;
  replay::read_header(r.bytes.data(), r.bytes.size(), h);
  EXPECT_GT(h.setup_bytes, 10 * 256u);
  EXPECT_GE(src.reads, 2u * r.ticks + h.setup_bytes / 256);
  std::printf("exp1 replay: %u ticks, %zu reads, largest %zu bytes, run hash %016llx\n", res.ticks, src.reads,
              src.largest, static_cast<unsigned long long>(res.run_hash));
  // A cut inside the ticks is reported with its section after the ticks before it ran.
  std::vector<std::uint8_t> cut(r.bytes.begin(), r.bytes.begin() + static_cast<long>(r.bytes.size() / 2));
  CountingSource half(cut);
  const replay::Result part = replay::run(half, *ws, nullptr);
  EXPECT_EQ(part.status, replay::ReplayStatus::Truncated);
  EXPECT_STREQ(part.section, "tick");
  EXPECT_GT(part.ticks_run, 0u);
  EXPECT_LT(part.ticks_run, r.ticks);
  EXPECT_FALSE(part.match());
}

TEST(Replay, PathPointsAreStoredAsFloatAndOutOfRangeBecomesInfinite) {
  PathImagePoint p;
  p.set_xp(Vec2(320.123456789, -1e-3));
  EXPECT_EQ(p.xp().x(), static_cast<Real>(320.123456789f));
  EXPECT_LT(std::abs(p.xp().x() - 320.123456789), 3e-5);
  p.set_xp(Vec2(1e300, -1e300));  // a plain cast would be undefined behaviour
  EXPECT_TRUE(std::isinf(p.xp().x()) && p.xp().x() > 0);
  EXPECT_TRUE(std::isinf(p.xp().y()) && p.xp().y() < 0);
  p.set_xp(Vec2(std::nan(""), 0));
  EXPECT_TRUE(std::isnan(p.xp().x()));
}

TEST(Replay, CorruptionsGiveAStatusNeverACrash) {
  const Recording& r = exp1_recording();
  replay::ReplayStatus st;
  std::vector<std::uint8_t> b = r.bytes;
  b[0] = 'X';
  replay_buffer(b, st);
  EXPECT_EQ(st, replay::ReplayStatus::BadMagic);
  b = r.bytes;
  b[4] = static_cast<std::uint8_t>(replay::kVersion + 1);  // not the version this build reads
  replay_buffer(b, st);
  EXPECT_EQ(st, replay::ReplayStatus::BadVersion);
  // Truncations: every byte of the header, every 7th of the setup, 25 cuts among the ticks
  // (each of those replays the ticks before the cut).
  replay::Header h;
  replay::read_header(r.bytes.data(), r.bytes.size(), h);
  const std::size_t setup_end = replay::kHeaderBytes + h.setup_bytes;
  std::vector<std::size_t> cuts;
  for (std::size_t n = 0; n < setup_end; n += (n < replay::kHeaderBytes ? 1 : 7)) cuts.push_back(n);
  for (int k = 0; k < 25; ++k) cuts.push_back(setup_end + (r.bytes.size() - 8 - setup_end) * k / 25 + 3);
  for (std::size_t n : cuts) {
    std::vector<std::uint8_t> t(r.bytes.begin(), r.bytes.begin() + static_cast<long>(n));
    replay_buffer(t, st);
    ASSERT_EQ(st, replay::ReplayStatus::Truncated) << "at " << n;
  }
  // An image count beyond capacity.
  b = r.bytes;
  const std::size_t params_bytes = 7 * 8 + 3 + 2 * 8 + 4 * 4 + 1 + 8 + 2 * 8 + 4 + 1 + 4 * 8 + 5 * 8 + 1 + 8 + 4 + 8 + 4 + 1 + 5 * 8 + 3 * 8 + 8 + 4;
  const std::size_t count_at = replay::kHeaderBytes + params_bytes + 6 * 8;
  b[count_at] = 0xFF;
  b[count_at + 1] = 0x7F;
  replay_buffer(b, st);
  EXPECT_EQ(st, replay::ReplayStatus::CapacityExceeded);
  // A bad enum.
  b = r.bytes;
  b[replay::kHeaderBytes + 7 * 8 + 2] = 9;  // dof
  replay_buffer(b, st);
  EXPECT_EQ(st, replay::ReplayStatus::BadValue);
}

// A file must end at its trailer: a byte more, or a second recording joined to the first, is
// refused after the whole first run replayed (its match would cover only part of the file).
TEST(Replay, BytesAfterTheTrailerAreRefused) {
  const Recording& r = exp1_recording();
  static replay::Workspace* ws = new replay::Workspace;
  std::vector<std::uint8_t> one_more = r.bytes;
  one_more.push_back(0);
  std::vector<std::uint8_t> joined = r.bytes;
  joined.insert(joined.end(), r.bytes.begin(), r.bytes.end());
  for (const std::vector<std::uint8_t>* b : {&one_more, &joined}) {
    replay::MemorySource src(b->data(), b->size());
    const replay::Result res = replay::run(src, *ws, nullptr);
    EXPECT_EQ(res.status, replay::ReplayStatus::TrailingBytes);
    EXPECT_STREQ(res.section, "trailer");
    EXPECT_EQ(res.ticks_run, r.ticks);
    EXPECT_EQ(res.mismatches, 0u);
    EXPECT_FALSE(res.match());
  }
  // The file itself still ends where it should.
  replay::MemorySource whole(r.bytes.data(), r.bytes.size());
  EXPECT_TRUE(replay::run(whole, *ws, nullptr).match());
  EXPECT_STREQ(replay::to_string(replay::ReplayStatus::TrailingBytes), "bytes after the trailer");
}

}  // namespace
