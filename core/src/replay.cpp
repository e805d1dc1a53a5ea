// Golden replay reader and output hash. See replay.hpp for the file layout.
#include "vmnav/core/replay/replay.hpp"

#include <cstring>

#include "vmnav/core/bytes.hpp"

namespace vmnav::replay {
namespace {

// The shared bounded reader (bytes.hpp) plus what the replay needs on top: Real fields,
// strict booleans and a "bad value" latch.
class Reader {
 public:
  Reader(const std::uint8_t* p, std::size_t n) : r_{p, n, 0, true} {}
  bool ok() const { return r_.ok; }
  std::size_t left() const { return r_.left(); }
  std::uint8_t u8() { return r_.u8(); }
  std::int32_t i32() { return static_cast<std::int32_t>(r_.u32()); }
  std::uint64_t u64() { return r_.u64(); }
  double f64() { return r_.f64(); }
  Real real() { return static_cast<Real>(r_.f64()); }
  bool boolean() {
    const std::uint8_t b = r_.u8();
    if (b > 1) bad_ = true;
    return b == 1;
  }
  bool bad() const { return bad_; }
  void mark_bad() { bad_ = true; }

 private:
  bytes::Reader r_;
  bool bad_{false};
};

// The same fields pulled from a ByteSource through a small window, never reading past the
// section's `limit` bytes: the setup streams in fixed memory whatever the path's size.
class StreamReader {
 public:
  StreamReader(ByteSource& src, std::uint32_t limit) : src_(src), limit_(limit) {}
  bool ok() const { return ok_; }
  std::size_t left() const { return (limit_ - streamed_) + (fill_ - pos_); }
  std::uint8_t u8() {
    std::uint8_t b[1] = {0};
    take(b, 1);
    return b[0];
  }
  std::int32_t i32() {
    std::uint8_t b[4] = {0, 0, 0, 0};
    take(b, 4);
    return static_cast<std::int32_t>(bytes::load_u32(b));
  }
  double f64() {
    std::uint8_t b[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    take(b, 8);
    const std::uint64_t bits = bytes::load_u64(b);
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  Real real() { return static_cast<Real>(f64()); }
  bool boolean() {
    const std::uint8_t b = u8();
    if (b > 1) bad_ = true;
    return b == 1;
  }
  bool bad() const { return bad_; }
  void mark_bad() { bad_ = true; }

 private:
  bool take(std::uint8_t* dst, std::size_t n) {
    if (!ok_ || left() < n) ok_ = false;
    for (std::size_t k = 0; ok_ && k < n; ++k) {  // bounded by n <= 8
      if (pos_ == fill_) {
        const std::size_t rest = limit_ - streamed_;
        const std::size_t chunk = rest < sizeof window_ ? rest : sizeof window_;
        if (!src_.read(window_, chunk)) {
          ok_ = false;
          break;
        }
        streamed_ += static_cast<std::uint32_t>(chunk);
        fill_ = chunk;
        pos_ = 0;
      }
      dst[k] = window_[pos_++];
    }
    return ok_;
  }

  ByteSource& src_;
  std::uint32_t limit_;
  std::uint32_t streamed_{0};
  std::uint8_t window_[256]{};
  std::size_t fill_{0};
  std::size_t pos_{0};
  bool ok_{true};
  bool bad_{false};
};

template <class R>
ReplayStatus finish(const R& r) {
  if (!r.ok()) return ReplayStatus::Truncated;
  if (r.bad()) return ReplayStatus::BadValue;
  return ReplayStatus::Ok;
}

}  // namespace

const char* to_string(ReplayStatus s) {
  switch (s) {
    case ReplayStatus::Ok: return "ok";
    case ReplayStatus::Truncated: return "truncated";
    case ReplayStatus::BadMagic: return "bad magic";
    case ReplayStatus::BadVersion: return "bad version";
    case ReplayStatus::CapacityExceeded: return "count beyond capacity";
    case ReplayStatus::BadValue: return "bad value";
    case ReplayStatus::TrailingBytes: return "bytes after the trailer";
  }
  return "unknown";
}

std::uint32_t load_u32(const std::uint8_t* p) { return bytes::load_u32(p); }

std::uint64_t load_u64(const std::uint8_t* p) { return bytes::load_u64(p); }

void Fnv1a64::bytes(const std::uint8_t* p, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    h ^= p[k];
    h *= 1099511628211ull;
  }
}

void Fnv1a64::u64(std::uint64_t v) {
  std::uint8_t b[8];
  for (int k = 0; k < 8; ++k) b[k] = static_cast<std::uint8_t>(v >> (8 * k));
  bytes(b, 8);
}

void Fnv1a64::f64(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  u64(b);
}

void Fnv1a64::i32(std::int32_t v) { u64(static_cast<std::uint64_t>(static_cast<std::uint32_t>(v))); }

std::uint64_t hash_output(const NavOutput& out) {
  Fnv1a64 f;
  for (int k = 0; k < 6; ++k) f.f64(static_cast<double>(out.v(k)));
  const NavStatus& s = out.status;
  f.i32(static_cast<std::int32_t>(s.state));
  f.i32(static_cast<std::int32_t>(s.fault));
  f.i32(static_cast<std::int32_t>(s.detail));
  f.i32(s.interest_set);
  f.i32(s.visible_count);
  f.i32(s.tracked_count);
  f.i32(s.transferred_count);
  f.i32(s.set_changed ? 1 : 0);
  f.f64(static_cast<double>(s.V_an));
  f.f64(static_cast<double>(s.V_s));
  f.f64(static_cast<double>(s.V_theta));
  f.f64(static_cast<double>(s.final_error));
  f.f64(static_cast<double>(s.final_distance));
  f.f64(static_cast<double>(s.min_border_margin_px));
  return f.h;
}

ReplayStatus read_header(const std::uint8_t* p, std::size_t n, Header& out) {
  out = Header{};
  if (n < kHeaderBytes) return ReplayStatus::Truncated;
  if (p[0] != 'V' || p[1] != 'M' || p[2] != 'R' || p[3] != 'P') return ReplayStatus::BadMagic;
  if (load_u32(p + 4) != kVersion) return ReplayStatus::BadVersion;
  out.setup_bytes = load_u32(p + 8);
  out.tick_count = load_u32(p + 12);
  return ReplayStatus::Ok;
}

bool MemorySource::read(std::uint8_t* dst, std::size_t n) {
  if (n > n_ - pos_) return false;
  if (n > 0) std::memcpy(dst, p_ + pos_, n);
  pos_ += n;
  return true;
}

ReplayStatus read_setup(const std::uint8_t* p, std::size_t n, NavigatorParams& q, ImagePath& path) {
  path.image_count = 0;
  if (n > 0xFFFFFFFFu) return ReplayStatus::BadValue;
  MemorySource src(p, n);
  return read_setup(src, static_cast<std::uint32_t>(n), q, path);
}

// The field order here is the file format (the writer, sim_hal/src/replay_writer.cpp, mirrors it).
ReplayStatus read_setup(ByteSource& src, std::uint32_t setup_bytes, NavigatorParams& q, ImagePath& path) {
  path.image_count = 0;
  StreamReader r(src, setup_bytes);
  q.lambda = r.real();
  q.p = r.real();
  q.alpha_px = r.real();
  q.k = r.real();
  q.p_theta = r.real();
  q.z_star = r.real();
  q.d_plane = r.real();
  q.use_eps = r.boolean();
  q.weight_rows = r.boolean();
  const std::uint8_t dof = r.u8();
  q.select_fraction = r.real();
  q.satisfied_tolerance = r.real();
  q.min_visible_points = r.i32();
  q.lost_ticks_to_fault = r.i32();
  q.resume_good_ticks = r.i32();
  q.selection_lookahead = r.i32();
  q.skip_needs_progress = r.boolean();
  q.skip_scale_margin = r.real();
  q.final_lambda = r.real();
  q.final_threshold = r.real();
  q.final_converged_ticks = r.i32();
  const std::uint8_t final_servo = r.u8();
  q.base_offset_m = r.real();
  q.final_k_bearing = r.real();
  q.final_h_approach = r.real();
  q.final_ibvs_distance_m = r.real();
  q.v_max = r.real();
  q.w_max = r.real();
  q.dv_max = r.real();
  q.dw_max = r.real();
  q.transition_time_s = r.real();
  q.reject_outliers = r.boolean();
  q.outlier_threshold_px = r.real();
  q.robust_iterations = r.i32();
  q.max_frame_gap_s = r.real();
  q.frozen_frames_to_fault = r.i32();
  q.final_pose_all_points = r.boolean();
  q.final_pose_gain = r.real();
  q.final_pose_gate_m = r.real();
  q.final_pose_gate_rad = r.real();
  q.final_position_tolerance_m = r.real();
  q.final_heading_tolerance_rad = r.real();
  q.max_track_jump_px = r.real();
  q.max_image_speed_px_s = r.real();
  q.track_jump_fraction = r.real();
  q.final_heading_max_rad = r.real();
  q.final_pose_reset_ticks = r.i32();
  if (dof > static_cast<std::uint8_t>(DofSelection::ZAndYaw) ||
      final_servo > static_cast<std::uint8_t>(FinalServoKind::GroundRobot))
    r.mark_bad();
  q.dof = static_cast<DofSelection>(dof);
  q.final_servo = static_cast<FinalServoKind>(final_servo);

  path.K.fx = r.real();
  path.K.fy = r.real();
  path.K.cx = r.real();
  path.K.cy = r.real();
  path.width = r.real();
  path.height = r.real();
  const std::int32_t images = r.i32();
  if (!r.ok()) return ReplayStatus::Truncated;
  if (images < 0 || images > kMaxPathImages) return ReplayStatus::CapacityExceeded;
  for (std::int32_t i = 0; i < images; ++i) {
    const std::int32_t count = r.i32();
    if (!r.ok()) return ReplayStatus::Truncated;
    if (count < 0 || count > kMaxPointsPerImage) return ReplayStatus::CapacityExceeded;
    PathImage& img = path.images[i];
    img.count = count;
    for (std::int32_t k = 0; k < count; ++k) {
      img.points[k].id = r.i32();
      const Real u = r.real();
      const Real v = r.real();
      img.points[k].set_xp(Vec2(u, v));
    }
  }
  const std::int32_t sets = images > 0 ? images - 1 : 0;
  for (std::int32_t i = 0; i < sets; ++i) {
    const std::int32_t count = r.i32();
    if (!r.ok()) return ReplayStatus::Truncated;
    if (count < 0 || count > kMaxPointsPerSet) return ReplayStatus::CapacityExceeded;
    path.sets[i].count = count;
    for (std::int32_t k = 0; k < count; ++k) path.sets[i].ids[k] = r.i32();
  }
  if (r.ok() && r.left() != 0) r.mark_bad();
  const ReplayStatus st = finish(r);
  path.image_count = st == ReplayStatus::Ok ? images : 0;
  return st;
}

ReplayStatus read_tick(const std::uint8_t* p, std::size_t n, TrackedFrame& frame, double& t,
                       std::uint64_t& expected_hash) {
  frame.count = 0;
  Reader r(p, n);
  t = r.f64();
  const std::int32_t count = r.i32();
  if (!r.ok()) return ReplayStatus::Truncated;
  if (count < 0 || count > kMaxTrackedPoints) return ReplayStatus::CapacityExceeded;
  for (std::int32_t k = 0; k < count; ++k) {
    frame.points[k].id = r.i32();
    frame.points[k].xp.x() = r.real();
    frame.points[k].xp.y() = r.real();
  }
  expected_hash = r.u64();
  if (r.ok() && r.left() != 0) r.mark_bad();
  const ReplayStatus st = finish(r);
  frame.count = st == ReplayStatus::Ok ? count : 0;
  return st;
}

}  // namespace vmnav::replay

namespace vmnav::replay {

Result run(ByteSource& src, Workspace& ws, TickObserver* observer) {
  Result res;
  const auto fail = [&res](const char* section, ReplayStatus st) {
    res.status = st;
    res.section = section;
    return res;
  };
  std::uint8_t head[kHeaderBytes];
  if (!src.read(head, sizeof head)) return fail("header", ReplayStatus::Truncated);
  Header h;
  ReplayStatus st = read_header(head, sizeof head, h);
  if (st != ReplayStatus::Ok) return fail("header", st);
  res.ticks = h.tick_count;

  NavigatorParams params;
  st = read_setup(src, h.setup_bytes, params, ws.path);
  if (st != ReplayStatus::Ok) return fail("setup", st);
  res.path_images = ws.path.image_count;
  res.load = ws.navigator.load(&ws.path, params);

  Fnv1a64 run_hash;
  for (std::uint32_t k = 0; k < h.tick_count; ++k) {  // bounded by the header's count
    std::uint8_t len[4];
    if (!src.read(len, sizeof len)) return fail("tick", ReplayStatus::Truncated);
    const std::uint32_t n = load_u32(len);
    if (n > kMaxTickBytes) return fail("tick", ReplayStatus::CapacityExceeded);
    if (!src.read(ws.tick_bytes, n)) return fail("tick", ReplayStatus::Truncated);
    double t = 0;
    std::uint64_t expected = 0;
    st = read_tick(ws.tick_bytes, n, ws.frame, t, expected);
    if (st != ReplayStatus::Ok) return fail("tick", st);
    if (observer != nullptr) observer->before_step(k, ws.frame, t);
    const NavOutput out = ws.navigator.step(ws.frame, static_cast<Real>(t));
    if (observer != nullptr) observer->after_step(k, out);
    const std::uint64_t got = hash_output(out);
    run_hash.u64(got);
    res.run_hash = run_hash.h;
    res.final_state = out.status.state;
    ++res.ticks_run;
    if (got != expected) {
      if (res.first_mismatch < 0) res.first_mismatch = k;
      ++res.mismatches;
    }
  }
  std::uint8_t tail[8];
  if (!src.read(tail, sizeof tail)) return fail("trailer", ReplayStatus::Truncated);
  res.recorded_run_hash = load_u64(tail);
  // A file that goes on is not the file the header describes (two recordings joined, a tick
  // count written short): its match would cover only part of it.
  std::uint8_t extra = 0;
  if (src.read(&extra, 1)) return fail("trailer", ReplayStatus::TrailingBytes);
  return res;
}

}  // namespace vmnav::replay
