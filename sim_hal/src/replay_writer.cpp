// Golden replay files: the writer side of core/src/replay.cpp (same field order).
#include "vmnav/sim/replay_writer.hpp"

#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

namespace vmnav::sim {
namespace {

void put_u8(std::vector<std::uint8_t>& b, std::uint8_t v) { b.push_back(v); }
void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
}
void put_i32(std::vector<std::uint8_t>& b, std::int32_t v) { put_u32(b, static_cast<std::uint32_t>(v)); }
void put_u64(std::vector<std::uint8_t>& b, std::uint64_t v) {
  for (int k = 0; k < 8; ++k) b.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
}
void put_f64(std::vector<std::uint8_t>& b, double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  put_u64(b, u);
}

}  // namespace

ReplayWriter::ReplayWriter(const NavigatorParams& q, const ImagePath& path) {
  auto& b = setup_;
  put_f64(b, q.lambda);
  put_f64(b, q.p);
  put_f64(b, q.alpha_px);
  put_f64(b, q.k);
  put_f64(b, q.p_theta);
  put_f64(b, q.z_star);
  put_f64(b, q.d_plane);
  put_u8(b, q.use_eps ? 1 : 0);
  put_u8(b, q.weight_rows ? 1 : 0);
  put_u8(b, static_cast<std::uint8_t>(q.dof));
  put_f64(b, q.select_fraction);
  put_f64(b, q.satisfied_tolerance);
  put_i32(b, q.min_visible_points);
  put_i32(b, q.lost_ticks_to_fault);
  put_i32(b, q.resume_good_ticks);
  put_i32(b, q.selection_lookahead);
  put_u8(b, q.skip_needs_progress ? 1 : 0);
  put_f64(b, q.skip_scale_margin);
  put_f64(b, q.final_lambda);
  put_f64(b, q.final_threshold);
  put_i32(b, q.final_converged_ticks);
  put_u8(b, static_cast<std::uint8_t>(q.final_servo));
  put_f64(b, q.base_offset_m);
  put_f64(b, q.final_k_bearing);
  put_f64(b, q.final_h_approach);
  put_f64(b, q.final_ibvs_distance_m);
  put_f64(b, q.v_max);
  put_f64(b, q.w_max);
  put_f64(b, q.dv_max);
  put_f64(b, q.dw_max);
  put_f64(b, q.transition_time_s);
  put_u8(b, q.reject_outliers ? 1 : 0);
  put_f64(b, q.outlier_threshold_px);
  put_i32(b, q.robust_iterations);
  put_f64(b, q.max_frame_gap_s);
  put_i32(b, q.frozen_frames_to_fault);
  put_u8(b, q.final_pose_all_points ? 1 : 0);
  put_f64(b, q.final_pose_gain);
  put_f64(b, q.final_pose_gate_m);
  put_f64(b, q.final_pose_gate_rad);
  put_f64(b, q.final_position_tolerance_m);
  put_f64(b, q.final_heading_tolerance_rad);
  put_f64(b, q.max_track_jump_px);
  put_f64(b, q.max_image_speed_px_s);
  put_f64(b, q.track_jump_fraction);
  put_f64(b, q.final_heading_max_rad);
  put_i32(b, q.final_pose_reset_ticks);
  put_f64(b, path.K.fx);
  put_f64(b, path.K.fy);
  put_f64(b, path.K.cx);
  put_f64(b, path.K.cy);
  put_f64(b, path.width);
  put_f64(b, path.height);
  put_i32(b, path.image_count);
  for (Count i = 0; i < path.image_count; ++i) {
    const PathImage& img = path.images[i];
    put_i32(b, img.count);
    for (Count k = 0; k < img.count; ++k) {
      put_i32(b, img.points[k].id);
      put_f64(b, img.points[k].xp().x());
      put_f64(b, img.points[k].xp().y());
    }
  }
  for (Count i = 0; i < path.set_count(); ++i) {
    put_i32(b, path.sets[i].count);
    for (Count k = 0; k < path.sets[i].count; ++k) put_i32(b, path.sets[i].ids[k]);
  }
}

void ReplayWriter::add_tick(const TrackedFrame& frame, Real t, const NavOutput& out) {
  std::vector<std::uint8_t> r;
  put_f64(r, t);
  put_i32(r, frame.count);
  for (Count k = 0; k < frame.count; ++k) {
    put_i32(r, frame.points[k].id);
    put_f64(r, frame.points[k].xp.x());
    put_f64(r, frame.points[k].xp.y());
  }
  const std::uint64_t h = replay::hash_output(out);
  put_u64(r, h);
  put_u32(ticks_bytes_, static_cast<std::uint32_t>(r.size()));
  ticks_bytes_.insert(ticks_bytes_.end(), r.begin(), r.end());
  run_.u64(h);
  ++ticks_;
}

std::vector<std::uint8_t> ReplayWriter::bytes() const {
  std::vector<std::uint8_t> b;
  b.push_back('V');
  b.push_back('M');
  b.push_back('R');
  b.push_back('P');
  put_u32(b, replay::kVersion);
  put_u32(b, static_cast<std::uint32_t>(setup_.size()));
  put_u32(b, ticks_);
  b.insert(b.end(), setup_.begin(), setup_.end());
  b.insert(b.end(), ticks_bytes_.begin(), ticks_bytes_.end());
  put_u64(b, run_.h);
  return b;
}

void ReplayWriter::save(const std::string& file) const {
  const std::vector<std::uint8_t> b = bytes();
  std::ofstream f(file, std::ios::binary);
  if (!f) throw std::runtime_error("cannot write " + file);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  if (!f) throw std::runtime_error("error writing " + file);
}

Rerecorded rerecord(const std::vector<std::uint8_t>& recording) {
  // replay::run reads the file and steps the navigator; this observer writes each recorded
  // input with the output it got (the writer is made at the first tick, after the load).
  struct Writer final : replay::TickObserver {
    explicit Writer(const replay::Workspace& w) : ws(w) {}
    void before_step(std::uint32_t, const TrackedFrame&, double time) override { t = time; }
    void after_step(std::uint32_t, const NavOutput& o) override {
      if (!out) out = std::make_unique<ReplayWriter>(ws.navigator.params(), ws.path);
      out->add_tick(ws.frame, static_cast<Real>(t), o);
    }
    const replay::Workspace& ws;
    double t{0};
    std::unique_ptr<ReplayWriter> out;
  };
  auto ws = std::make_unique<replay::Workspace>();  // ~90 kB: not on the stack
  Writer writer(*ws);
  replay::MemorySource src(recording.data(), recording.size());
  const replay::Result res = replay::run(src, *ws, &writer);
  if (res.status != replay::ReplayStatus::Ok)
    throw std::runtime_error(std::string("recording: ") + replay::to_string(res.status) + " in " + res.section);
  if (res.load != Status::Ok)
    throw std::runtime_error("recording: the navigator does not load its path and parameters");
  Rerecorded r;
  r.ticks = res.ticks_run;
  r.changed = res.mismatches;
  r.first_changed = res.first_mismatch;
  r.bytes = writer.out ? writer.out->bytes() : ReplayWriter(ws->navigator.params(), ws->path).bytes();
  return r;
}

}  // namespace vmnav::sim
