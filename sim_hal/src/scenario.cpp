#include "vmnav/sim/scenario.hpp"

#include <cmath>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

namespace vmnav::sim {

using nlohmann::json;

namespace {

// Strict object reader: every key must be read (or is reported as unknown by finish()).
class Obj {
 public:
  Obj(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) fail("must be an object");
  }
  [[noreturn]] void fail(const std::string& what) const { throw ScenarioError(path_ + ": " + what); }
  [[noreturn]] void fail_key(const std::string& key, const std::string& what) const {
    throw ScenarioError(path_ + "." + key + ": " + what);
  }
  bool has(const std::string& key) {
    known_.insert(key);
    return j_.contains(key);
  }
  const json& at(const std::string& key) {
    known_.insert(key);
    if (!j_.contains(key)) fail_key(key, "missing (required)");
    return j_.at(key);
  }
  std::string sub(const std::string& key) const { return path_ + "." + key; }

  Real num(const std::string& key, Real def) { return has(key) ? num_req(key) : def; }
  Real num_req(const std::string& key) {
    const json& v = at(key);
    if (!v.is_number()) fail_key(key, "must be a number");
    const Real r = v.get<Real>();
    if (!std::isfinite(r)) fail_key(key, "must be finite");
    return r;
  }
  Real positive(const std::string& key, Real def) {
    const Real r = num(key, def);
    if (!(r > 0)) fail_key(key, "must be > 0");
    return r;
  }
  long long integer(const std::string& key, long long def) {
    if (!has(key)) return def;
    const json& v = at(key);
    if (!v.is_number_integer()) fail_key(key, "must be an integer");
    // An unsigned above LLONG_MAX would wrap in get<long long>().
    if (v.is_number_unsigned() && v.get<unsigned long long>() > 0x7FFFFFFFFFFFFFFFull)
      fail_key(key, "out of range");
    return v.get<long long>();
  }
  /// An integer that must fit an int (Count, int fields): checked before any narrowing, so
  /// 4294967297 is refused instead of read as 1.
  int int32(const std::string& key, int def) {
    const long long r = integer(key, def);
    if (r < -2147483647LL - 1 || r > 2147483647LL) fail_key(key, "out of range (32-bit)");
    return static_cast<int>(r);
  }
  bool boolean(const std::string& key, bool def) {
    if (!has(key)) return def;
    const json& v = at(key);
    if (!v.is_boolean()) fail_key(key, "must be true or false");
    return v.get<bool>();
  }
  std::string str(const std::string& key, const std::string& def) {
    if (!has(key)) return def;
    const json& v = at(key);
    if (!v.is_string()) fail_key(key, "must be a string");
    return v.get<std::string>();
  }
  Vec3 vec3(const std::string& key) {
    const json& v = at(key);
    if (!v.is_array() || v.size() != 3) fail_key(key, "must be an array of 3 numbers");
    Vec3 r;
    for (int k = 0; k < 3; ++k) {
      if (!v[static_cast<std::size_t>(k)].is_number()) fail_key(key, "must be an array of 3 numbers");
      r(k) = v[static_cast<std::size_t>(k)].get<Real>();
    }
    if (!all_finite(r)) fail_key(key, "must be finite");
    return r;
  }
  Vec3 vec3(const std::string& key, const Vec3& def) { return has(key) ? vec3(key) : def; }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!known_.count(it.key())) {
        std::string list;
        for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
        throw ScenarioError(path_ + ": unknown key '" + it.key() + "' (known keys: " + list + ")");
      }
    }
  }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> known_;
};

constexpr Real kDeg = Real(M_PI) / 180;

std::size_t sc_points_size(const Scene& s) { return s.points.size(); }

Pose parse_pose(const json& j, const std::string& path) {
  Obj o(j, path);
  const Vec3 pos = o.vec3("position");
  const bool la = o.has("look_at"), rpy = o.has("rpy_deg");
  if (la == rpy) o.fail("needs exactly one of 'look_at' (+ optional 'up') or 'rpy_deg'");
  Pose p;
  if (la) {
    const Vec3 target = o.vec3("look_at");
    const Vec3 up = o.vec3("up", Vec3(0, 0, 1));
    try {
      p = look_at(pos, target, up);
    } catch (const std::invalid_argument& e) {
      o.fail(e.what());
    }
  } else {
    if (o.has("up")) o.fail("'up' only goes with 'look_at'");
    const Vec3 a = o.vec3("rpy_deg") * kDeg;
    p = from_rpy(pos, a(0), a(1), a(2));
  }
  o.finish();
  return p;
}

DofSelection parse_dof(Obj& o, const std::string& key, DofSelection def) {
  if (!o.has(key)) return def;
  const std::string s = o.str(key, "");
  if (s == "all6") return DofSelection::All6;
  if (s == "no_optical_axis_rotation") return DofSelection::NoOpticalAxisRotation;
  if (s == "z_and_yaw") return DofSelection::ZAndYaw;
  o.fail_key(key, "unknown value '" + s + "' (all6 | no_optical_axis_rotation | z_and_yaw)");
}

void parse_plane(const json& j, const std::string& path, Scene& scene, PointId& next_id) {
  Obj o(j, path);
  Plane pl;
  pl.name = o.str("name", "plane" + std::to_string(scene.planes.size()));
  pl.centre = o.vec3("centre");
  pl.normal = o.vec3("normal");
  if (pl.normal.norm() < 1e-9) o.fail_key("normal", "must be non-zero");
  pl.normal.normalize();
  Vec3 u = o.vec3("axis_u");
  u -= u.dot(pl.normal) * pl.normal;
  if (u.norm() < 1e-9) o.fail_key("axis_u", "must not be parallel to the normal");
  pl.axis_u = u.normalized();
  if (o.has("axis_v")) {
    Vec3 v = o.vec3("axis_v");
    v -= v.dot(pl.normal) * pl.normal;
    v -= v.dot(pl.axis_u) * pl.axis_u;
    if (v.norm() < 1e-9) o.fail_key("axis_v", "must not lie in span(normal, axis_u)");
    pl.axis_v = v.normalized();
  } else {
    pl.axis_v = pl.normal.cross(pl.axis_u);
  }
  const json& hs = o.at("half_size");
  if (!hs.is_array() || hs.size() != 2 || !hs[0].is_number() || !hs[1].is_number())
    o.fail_key("half_size", "must be [half_u, half_v] in metres");
  pl.half_u = hs[0].get<Real>();
  pl.half_v = hs[1].get<Real>();
  if (!(pl.half_u > 0 && pl.half_v > 0)) o.fail_key("half_size", "must be > 0");
  scene.planes.push_back(pl);
  const int index = static_cast<int>(scene.planes.size()) - 1;
  if (o.has("points")) {
    Obj p(o.at("points"), o.sub("points"));
    const std::string layout = p.str("layout", "grid");
    const Real fill = p.num("fill", 0.8);
    if (!(fill > 0 && fill <= 1)) p.fail_key("fill", "must be in (0, 1]");
    const auto seed = static_cast<std::uint64_t>(p.integer("seed", 1));
    const std::size_t first = sc_points_size(scene);
    if (layout == "grid") {
      const long long rows = p.integer("rows", 3), cols = p.integer("cols", 3);
      // Each bounded first: rows * cols of two huge values would overflow.
      if (rows < 1 || cols < 1 || rows > 10000 || cols > 10000 || rows * cols > 10000)
        p.fail("rows, cols must be >= 1 and rows * cols <= 10000");
      const Real jitter = p.num("jitter", 0);
      if (!(jitter >= 0 && jitter < 0.5)) p.fail_key("jitter", "must be in [0, 0.5)");
      add_grid_points(scene, index, static_cast<int>(rows), static_cast<int>(cols), fill, jitter,
                      seed, next_id);
    } else if (layout == "random") {
      const long long count = p.integer("count", 12);
      if (count < 1 || count > 10000) p.fail_key("count", "must be in [1, 10000]");
      add_random_points(scene, index, static_cast<int>(count), fill, seed, next_id);
    } else {
      p.fail_key("layout", "unknown value '" + layout + "' (grid | random)");
    }
    if (p.has("feature_size_m")) {
      const json& fs = p.at("feature_size_m");
      Real lo = 0, hi = 0;
      if (fs.is_number()) {
        lo = hi = fs.get<Real>();
      } else if (fs.is_array() && fs.size() == 2 && fs[0].is_number() && fs[1].is_number()) {
        lo = fs[0].get<Real>();
        hi = fs[1].get<Real>();
      } else {
        p.fail_key("feature_size_m", "must be a size or [min, max] in metres");
      }
      if (!(lo > 0 && hi >= lo)) p.fail_key("feature_size_m", "must be > 0 (and min <= max)");
      // Log-uniform in [lo, hi], own stream (the layout's draws are unchanged).
      std::mt19937_64 g(seed ^ 0x9E3779B97F4A7C15ull);
      for (std::size_t k = first; k < scene.points.size(); ++k) {
        const Real u = static_cast<Real>(g() >> 11) * Real(1.0 / 9007199254740992.0);
        scene.points[k].size = lo * std::pow(hi / lo, u);
      }
    }
    p.finish();
  }
  o.finish();
}

void parse_controller(const json& j, const std::string& path, NavigatorParams& n) {
  Obj o(j, path);
  n.lambda = o.num("lambda", n.lambda);
  n.p = o.num("p", n.p);
  n.alpha_px = o.num("alpha_px", n.alpha_px);
  n.k = o.num("k", n.k);
  n.p_theta = o.num("p_theta", n.p_theta);
  n.z_star = o.num("z_star", n.z_star);
  n.d_plane = o.num("d_plane", n.d_plane);
  n.use_eps = o.boolean("use_eps", n.use_eps);
  n.weight_rows = o.boolean("weight_rows", n.weight_rows);
  n.dof = parse_dof(o, "dof", n.dof);
  n.select_fraction = o.num("select_fraction", n.select_fraction);
  n.satisfied_tolerance = o.num("satisfied_tolerance", n.satisfied_tolerance);
  n.min_visible_points = o.int32("min_visible_points", n.min_visible_points);
  n.lost_ticks_to_fault = o.int32("lost_ticks_to_fault", n.lost_ticks_to_fault);
  n.resume_good_ticks = o.int32("resume_good_ticks", n.resume_good_ticks);
  n.selection_lookahead = o.int32("selection_lookahead", n.selection_lookahead);
  n.skip_needs_progress = o.boolean("skip_needs_progress", n.skip_needs_progress);
  n.skip_scale_margin = o.num("skip_scale_margin", n.skip_scale_margin);
  n.final_lambda = o.num("final_lambda", n.final_lambda);
  n.final_threshold = o.num("final_threshold", n.final_threshold);
  n.final_converged_ticks = o.int32("final_converged_ticks", n.final_converged_ticks);
  if (o.has("final_servo")) {
    const std::string fs = o.str("final_servo", "");
    if (fs == "image_based") n.final_servo = FinalServoKind::ImageBased;
    else if (fs == "ground_robot") n.final_servo = FinalServoKind::GroundRobot;
    else o.fail_key("final_servo", "unknown value '" + fs + "' (image_based | ground_robot)");
  }
  n.base_offset_m = o.num("base_offset_m", n.base_offset_m);
  n.final_k_bearing = o.num("final_k_bearing", n.final_k_bearing);
  n.final_h_approach = o.num("final_h_approach", n.final_h_approach);
  n.final_ibvs_distance_m = o.num("final_ibvs_distance_m", n.final_ibvs_distance_m);
  n.final_pose_all_points = o.boolean("final_pose_all_points", n.final_pose_all_points);
  n.final_pose_gain = o.num("final_pose_gain", n.final_pose_gain);
  n.final_pose_gate_m = o.num("final_pose_gate_m", n.final_pose_gate_m);
  n.final_pose_gate_rad = o.num("final_pose_gate_rad", n.final_pose_gate_rad);
  n.final_position_tolerance_m = o.num("final_position_tolerance_m", n.final_position_tolerance_m);
  n.final_heading_tolerance_rad = o.num("final_heading_tolerance_rad", n.final_heading_tolerance_rad);
  n.final_heading_max_rad = o.num("final_heading_max_rad", n.final_heading_max_rad);
  n.final_pose_reset_ticks = o.int32("final_pose_reset_ticks", n.final_pose_reset_ticks);
  n.v_max = o.num("v_max", n.v_max);
  n.w_max = o.num("w_max", n.w_max);
  n.dv_max = o.num("dv_max", n.dv_max);
  n.dw_max = o.num("dw_max", n.dw_max);
  n.transition_time_s = o.num("transition_time_s", n.transition_time_s);
  n.max_frame_gap_s = o.num("max_frame_gap_s", n.max_frame_gap_s);
  n.frozen_frames_to_fault = o.int32("frozen_frames_to_fault", n.frozen_frames_to_fault);
  n.max_track_jump_px = o.num("max_track_jump_px", n.max_track_jump_px);
  n.max_image_speed_px_s = o.num("max_image_speed_px_s", n.max_image_speed_px_s);
  n.track_jump_fraction = o.num("track_jump_fraction", n.track_jump_fraction);
  n.reject_outliers = o.boolean("reject_outliers", n.reject_outliers);
  n.outlier_threshold_px = o.num("outlier_threshold_px", n.outlier_threshold_px);
  n.robust_iterations = o.int32("robust_iterations", n.robust_iterations);
  // The ranges are the navigator's own (check_params: what Navigator::load refuses), named.
  const ParamsCheck c = check_params(n);
  if (!c.ok()) o.fail_key(c.field, c.rule);
  o.finish();
}

KeypointModel parse_keypoint_model(const json& j, const std::string& path, KeypointModel m) {
  Obj o(j, path);
  // Without "seed" the given model's seed is kept whole ("query" = "keypoints"); it used to pass
  // through a 47-bit mask, so a query section without a seed changed the seed above 2^47.
  // Range: [0, 2^63 - 1], larger values refused by integer() ("out of range").
  if (o.has("seed")) {
    const long long seed = o.integer("seed", 0);
    if (seed < 0) o.fail_key("seed", "must be >= 0");
    m.seed = static_cast<std::uint64_t>(seed);
  }
  m.flipped_bits = o.int32("flipped_bits", m.flipped_bits);
  m.random_fraction = o.num("random_fraction", m.random_fraction);
  m.swapped_fraction = o.num("swapped_fraction", m.swapped_fraction);
  m.pixel_noise_px = o.num("pixel_noise_px", m.pixel_noise_px);
  if (m.flipped_bits < 0 || m.flipped_bits > 64) o.fail_key("flipped_bits", "must be in [0, 64]");
  if (!(m.random_fraction >= 0 && m.random_fraction <= 1)) o.fail_key("random_fraction", "must be in [0, 1]");
  if (!(m.swapped_fraction >= 0 && m.swapped_fraction <= 1)) o.fail_key("swapped_fraction", "must be in [0, 1]");
  if (!(m.pixel_noise_px >= 0)) o.fail_key("pixel_noise_px", "must be >= 0");
  o.finish();
  return m;
}

void parse_memory(const json& j, const std::string& path, MemorySpec& m) {
  Obj o(j, path);
  m.present = true;
  m.start_from_memory = o.boolean("start_from_memory", m.start_from_memory);
  m.between = o.int32("between", m.between);
  if (m.between < 0 || m.between > 10) o.fail_key("between", "must be in [0, 10]");
  if (o.has("extra_views")) {
    const json& ev = o.at("extra_views");
    if (!ev.is_array()) o.fail_key("extra_views", "must be an array of poses");
    for (std::size_t k = 0; k < ev.size(); ++k)
      m.extra_views.push_back(parse_pose(ev[k], o.sub("extra_views[" + std::to_string(k) + "]")));
  }
  if (o.has("keypoints")) m.keypoints = parse_keypoint_model(o.at("keypoints"), o.sub("keypoints"), m.keypoints);
  m.query = m.keypoints;  // the robot's camera sees the world like the memory's did, unless said
  if (o.has("query")) m.query = parse_keypoint_model(o.at("query"), o.sub("query"), m.query);
  m.min_edge_matches = o.int32("min_edge_matches", m.min_edge_matches);
  m.hop_cost = o.positive("hop_cost", m.hop_cost);
  m.min_edge_share = o.num("min_edge_share", m.min_edge_share);
  if (!(m.min_edge_share >= 0 && m.min_edge_share <= 1)) o.fail_key("min_edge_share", "must be in [0, 1]");
  m.max_replans = o.int32("max_replans", m.max_replans);
  if (m.min_edge_matches < 8) o.fail_key("min_edge_matches", "must be >= 8");
  if (m.max_replans < 0) o.fail_key("max_replans", "must be >= 0");
  o.finish();
}

}  // namespace

const char* to_string(RobotKind k) {
  switch (k) {
    case RobotKind::FreeFlying: return "free_flying";
    case RobotKind::Plane: return "plane";
    case RobotKind::Unicycle: return "unicycle";
  }
  return "unknown";
}

const char* dof_to_string(DofSelection d) {
  switch (d) {
    case DofSelection::All6: return "all6";
    case DofSelection::NoOpticalAxisRotation: return "no_optical_axis_rotation";
    case DofSelection::ZAndYaw: return "z_and_yaw";
  }
  return "unknown";
}

namespace {
// An optional array of objects under `key`: `read` takes each one (named "key[k]" in errors),
// then its unknown keys are refused; not an array: `not_array` on the key.
template <class Read>
void each_object(Obj& parent, const std::string& key, const char* not_array, Read&& read) {
  if (!parent.has(key)) return;
  const json& arr = parent.at(key);
  if (!arr.is_array()) parent.fail_key(key, not_array);
  for (std::size_t k = 0; k < arr.size(); ++k) {
    Obj w(arr[k], parent.sub(key + "[" + std::to_string(k) + "]"));
    read(w);
    w.finish();
  }
}

// "faults" (docs/scenario-format.md): windows of failure types, tick delays, clock jumps,
// robot bumps, operator re-arms.
std::vector<FailureWindow> parse_failure_windows(Obj& parent, const std::string& key, bool can_port) {
  std::vector<FailureWindow> out;
  each_object(parent, key, "must be an array of failure windows", [&](Obj& w) {
    FailureWindow fw;
    const std::string type = w.str("type", "");
    if (!failure_type_from_string(type.c_str(), fw.type))
      w.fail_key("type", "unknown value '" + type +
                             "' (ok | off | stuck | garbage | wrong | slow | delayed | intermittent" +
                             (can_port ? " | bus_off)" : ")"));
    if (fw.type == FailureType::BusOff && !can_port) w.fail_key("type", "bus_off is a CAN port failure");
    fw.start_s = w.num("start_s", 0);
    fw.duration_s = w.num("duration_s", 0);
    fw.rate = w.num("rate", fw.rate);
    fw.delay_s = w.num("delay_s", fw.delay_s);
    fw.period_s = w.num("period_s", fw.period_s);
    if (!(fw.start_s >= 0)) w.fail_key("start_s", "must be >= 0");
    if (!(fw.duration_s >= 0)) w.fail_key("duration_s", "must be >= 0 (0: until the end)");
    if (!(fw.rate >= 0 && fw.rate <= 1)) w.fail_key("rate", "must be in [0, 1]");
    if (!(fw.delay_s >= 0)) w.fail_key("delay_s", "must be >= 0");
    if (!(fw.period_s > 0)) w.fail_key("period_s", "must be > 0");
    out.push_back(fw);
  });
  return out;
}

FaultPlan parse_faults(const json& j, const std::string& path) {
  Obj o(j, path);
  FaultPlan plan;
  const long long seed = o.integer("seed", static_cast<long long>(plan.seed));
  if (seed < 0) o.fail_key("seed", "must be >= 0");
  plan.seed = static_cast<std::uint64_t>(seed);
  plan.feature_source = parse_failure_windows(o, "feature_source", false);
  plan.can_port = parse_failure_windows(o, "can_port", true);
  each_object(o, "tick_delays", "must be an array", [&](Obj& w) {
    TickDelay d;
    d.start_s = w.num("start_s", 0);
    d.duration_s = w.num("duration_s", 0);
    d.delay_s = w.num_req("delay_s");
    if (!(d.start_s >= 0 && d.duration_s >= 0)) w.fail("start_s, duration_s must be >= 0");
    if (!(d.delay_s >= 0)) w.fail_key("delay_s", "must be >= 0");
    plan.tick_delays.push_back(d);
  });
  each_object(o, "clock_jumps", "must be an array", [&](Obj& w) {
    ClockJump c;
    c.at_s = w.num_req("at_s");
    c.jump_s = w.num_req("jump_s");
    if (!(c.at_s >= 0)) w.fail_key("at_s", "must be >= 0");
    plan.clock_jumps.push_back(c);
  });
  each_object(o, "robot_bumps", "must be an array", [&](Obj& w) {
    RobotBump b;
    b.at_s = w.num_req("at_s");
    if (!(b.at_s >= 0)) w.fail_key("at_s", "must be >= 0");
    b.displacement.head<3>() = w.vec3("translation_m", Vec3::Zero());
    b.displacement.tail<3>() = w.vec3("rotation_rad", Vec3::Zero());
    plan.robot_bumps.push_back(b);
  });
  if (o.has("operator_rearms_s")) {
    const json& arr = o.at("operator_rearms_s");
    if (!arr.is_array()) o.fail_key("operator_rearms_s", "must be an array of times [s]");
    for (std::size_t k = 0; k < arr.size(); ++k) {
      if (!arr[k].is_number() || !(arr[k].get<double>() >= 0))
        o.fail_key("operator_rearms_s", "element " + std::to_string(k) + " must be a time >= 0 [s]");
      plan.operator_rearms_s.push_back(static_cast<Real>(arr[k].get<double>()));
    }
  }
  o.finish();
  return plan;
}

// nlohmann::json keeps the last of two equal keys in an object, silently dropping the first
// value: refused instead (strict parsing). Follows the parser's events to name the object's path
// as Obj does ("scenario.simulation", "scenario.scene.planes[2]").
class DuplicateKeyCheck {
 public:
  bool operator()(json::parse_event_t event, const json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start: levels_.push_back({true, child_path(), {}, {}, 0}); break;
      case json::parse_event_t::array_start: levels_.push_back({false, child_path(), {}, {}, 0}); break;
      case json::parse_event_t::key: {
        Level& l = levels_.back();
        l.key = parsed.get<std::string>();
        if (!l.keys.insert(l.key).second)
          throw ScenarioError(l.path + ": key '" + l.key + "' given twice (each key at most once per object)");
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        levels_.pop_back();
        element_done();
        break;
      case json::parse_event_t::value: element_done(); break;
    }
    return true;  // keep everything: the tree is the one json::parse builds without a callback
  }

 private:
  struct Level {
    bool object;
    std::string path;
    std::set<std::string> keys;  // object: the keys seen so far
    std::string key;             // object: the key of the value being parsed
    std::size_t index;           // array: the index of the element being parsed
  };
  std::string child_path() const {
    if (levels_.empty()) return "scenario";
    const Level& p = levels_.back();
    return p.object ? p.path + "." + p.key : p.path + "[" + std::to_string(p.index) + "]";
  }
  void element_done() {
    if (!levels_.empty() && !levels_.back().object) ++levels_.back().index;
  }
  std::vector<Level> levels_;
};

Scenario parse_scenario_unguarded(const std::string& json_text, const std::string& source_name) {
  json root;
  try {
    DuplicateKeyCheck dup;
    root = json::parse(json_text, [&dup](int /*depth*/, json::parse_event_t e, json& parsed) {
      return dup(e, parsed);
    });
  } catch (const json::parse_error& e) {
    throw ScenarioError(source_name + ": JSON syntax error: " + e.what());
  } catch (const json::exception& e) {  // e.g. out_of_range.406: a number like 1e400
    throw ScenarioError(source_name + ": JSON value error: " + e.what());
  }
  Scenario sc;
  sc.source_file = source_name;
  Obj o(root, "scenario");
  sc.name = o.str("name", "");
  if (sc.name.empty()) o.fail_key("name", "missing or empty (required)");
  sc.description = o.str("description", "");
  o.has("comment");  // free text, ignored

  {  // camera
    Obj c(o.at("camera"), o.sub("camera"));
    sc.camera.K.fx = c.positive("fx", 800);
    sc.camera.K.fy = c.positive("fy", sc.camera.K.fx);
    sc.camera.width = c.positive("width", 640);
    sc.camera.height = c.positive("height", 480);
    sc.camera.K.cx = c.num("cx", sc.camera.width / 2);
    sc.camera.K.cy = c.num("cy", sc.camera.height / 2);
    sc.camera.z_min = c.positive("z_min", 0.05);
    sc.camera.max_incidence_deg = c.positive("max_incidence_deg", 80);
    sc.camera.occlusion = c.boolean("occlusion", true);
    sc.camera.min_feature_px = c.num("min_feature_px", 0);
    sc.camera.max_feature_px = c.num("max_feature_px", 0);
    if (sc.camera.min_feature_px < 0 || sc.camera.max_feature_px < 0)
      c.fail_key("min_feature_px", "min_feature_px and max_feature_px must be >= 0");
    if (sc.camera.max_incidence_deg > 90) c.fail_key("max_incidence_deg", "must be <= 90");
    c.finish();
  }
  {  // scene
    Obj s(o.at("scene"), o.sub("scene"));
    PointId next_id = 0;
    const json& planes = s.at("planes");
    if (!planes.is_array()) s.fail_key("planes", "must be an array");
    for (std::size_t k = 0; k < planes.size(); ++k)
      parse_plane(planes[k], s.sub("planes[" + std::to_string(k) + "]"), sc.scene, next_id);
    if (s.has("free_points")) {
      const json& fp = s.at("free_points");
      if (!fp.is_array()) s.fail_key("free_points", "must be an array of [x,y,z]");
      for (std::size_t k = 0; k < fp.size(); ++k) {
        const json& p = fp[k];
        if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
          s.fail_key("free_points[" + std::to_string(k) + "]", "must be [x, y, z]");
        sc.scene.points.push_back(ScenePoint{next_id++, Vec3(p[0].get<Real>(), p[1].get<Real>(), p[2].get<Real>()), -1});
      }
    }
    if (sc.scene.points.empty()) s.fail("the scene has no interest points");
    s.finish();
  }
  {  // path
    Obj p(o.at("path"), o.sub("path"));
    const json& kp = p.at("key_poses");
    if (!kp.is_array() || kp.size() < 2) p.fail_key("key_poses", "must be an array of >= 2 poses");
    if (kp.size() > static_cast<std::size_t>(kMaxPathImages))
      p.fail_key("key_poses", "more than kMaxPathImages = " + std::to_string(kMaxPathImages) + " poses");
    for (std::size_t k = 0; k < kp.size(); ++k)
      sc.key_poses.push_back(parse_pose(kp[k], p.sub("key_poses[" + std::to_string(k) + "]")));
    sc.path_max_incidence_deg = p.positive("max_incidence_deg", 70);
    sc.min_shared_points = p.int32("min_shared_points", 8);
    if (sc.min_shared_points < 4) p.fail_key("min_shared_points", "must be >= 4");
    p.finish();
  }
  sc.initial_pose = parse_pose(o.at("initial_pose"), o.sub("initial_pose"));
  if (o.has("robot")) {
    Obj r(o.at("robot"), o.sub("robot"));
    const std::string m = r.str("model", "free_flying");
    if (m == "free_flying") sc.robot.kind = RobotKind::FreeFlying;
    else if (m == "plane") sc.robot.kind = RobotKind::Plane;
    else if (m == "unicycle") sc.robot.kind = RobotKind::Unicycle;
    else r.fail_key("model", "unknown value '" + m + "' (free_flying | plane | unicycle)");
    sc.robot.camera_offset_m = r.num("camera_offset_m", sc.robot.camera_offset_m);
    sc.robot.rotation_weight_m = r.positive("rotation_weight_m", sc.robot.rotation_weight_m);
    r.finish();
  }
  if (o.has("controller")) parse_controller(o.at("controller"), o.sub("controller"), sc.nav);
  if (o.has("baseline")) {
    Obj b(o.at("baseline"), o.sub("baseline"));
    sc.baseline.lambda = b.positive("lambda", sc.baseline.lambda);
    sc.baseline.threshold_intermediate = b.positive("threshold_intermediate", sc.baseline.threshold_intermediate);
    sc.baseline.threshold_final = b.positive("threshold_final", sc.baseline.threshold_final);
    sc.baseline.min_points = b.int32("min_points", sc.baseline.min_points);
    sc.baseline.stall_ticks = b.int32("stall_ticks", sc.baseline.stall_ticks);
    if (sc.baseline.min_points < 3) b.fail_key("min_points", "must be >= 3");
    if (sc.baseline.stall_ticks < 0) b.fail_key("stall_ticks", "must be >= 0");
    b.finish();
  }
  if (o.has("simulation")) {
    Obj s(o.at("simulation"), o.sub("simulation"));
    sc.sim.dt = s.positive("dt", sc.sim.dt);
    sc.sim.max_iterations = s.int32("max_iterations", sc.sim.max_iterations);
    sc.sim.noise_px = s.num("noise_px", sc.sim.noise_px);
    sc.sim.loss_rate = s.num("loss_rate", sc.sim.loss_rate);
    sc.sim.outlier_rate = s.num("outlier_rate", sc.sim.outlier_rate);
    sc.sim.handover_radius_px = s.num("handover_radius_px", sc.sim.handover_radius_px);
    const long long seed = s.integer("seed", 1);
    if (seed < 0) s.fail_key("seed", "must be >= 0");
    sc.sim.seed = static_cast<std::uint64_t>(seed);
    sc.sim.fault_stop_ticks = s.int32("fault_stop_ticks", sc.sim.fault_stop_ticks);
    if (sc.sim.max_iterations < 1) s.fail_key("max_iterations", "must be >= 1");
    if (!(sc.sim.noise_px >= 0)) s.fail_key("noise_px", "must be >= 0");
    if (!(sc.sim.loss_rate >= 0 && sc.sim.loss_rate < 1)) s.fail_key("loss_rate", "must be in [0, 1)");
    if (!(sc.sim.outlier_rate >= 0 && sc.sim.outlier_rate < 1)) s.fail_key("outlier_rate", "must be in [0, 1)");
    if (!(sc.sim.handover_radius_px >= 0 && sc.sim.handover_radius_px <= 1000))
      s.fail_key("handover_radius_px", "must be in [0, 1000]");
    if (sc.sim.fault_stop_ticks < 1) s.fail_key("fault_stop_ticks", "must be >= 1");
    if (s.has("occlusions")) {
      const json& oc = s.at("occlusions");
      if (!oc.is_array()) s.fail_key("occlusions", "must be an array");
      for (std::size_t k = 0; k < oc.size(); ++k) {
        Obj w(oc[k], s.sub("occlusions[" + std::to_string(k) + "]"));
        Occlusion occ;
        occ.from_tick = w.int32("from_tick", 0);
        occ.to_tick = w.int32("to_tick", 0);
        if (occ.from_tick < 0 || occ.to_tick <= occ.from_tick) w.fail("needs 0 <= from_tick < to_tick");
        if (w.has("planes")) {
          const json& pl = w.at("planes");
          if (!pl.is_array()) w.fail_key("planes", "must be an array of plane names");
          for (const json& name : pl) {
            if (!name.is_string()) w.fail_key("planes", "must be an array of plane names");
            bool found = false;
            for (const Plane& p : sc.scene.planes) found = found || p.name == name.get<std::string>();
            if (!found) w.fail_key("planes", "no plane named '" + name.get<std::string>() + "'");
            occ.planes.push_back(name.get<std::string>());
          }
        }
        w.finish();
        sc.sim.occlusions.push_back(occ);
      }
    }
    s.finish();
  }
  if (o.has("memory")) parse_memory(o.at("memory"), o.sub("memory"), sc.memory);
  if (o.has("faults")) sc.faults = parse_faults(o.at("faults"), o.sub("faults"));
  o.finish();
  return sc;
}
}  // namespace

Scenario parse_scenario(const std::string& json_text, const std::string& source_name) {
  // Any library exception left (a type or range error the checks above missed) becomes a
  // ScenarioError: the caller sees one error type, never an escaped json exception.
  try {
    return parse_scenario_unguarded(json_text, source_name);
  } catch (const json::exception& e) {
    throw ScenarioError(source_name + ": JSON value error: " + e.what());
  }
}

Scenario load_scenario(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ScenarioError("cannot open scenario file '" + file + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), file);
}

RenderedPath render_path(const Scenario& sc) {
  RenderedPath rp;
  rp.path = std::make_unique<ImagePath>();
  ImagePath& path = *rp.path;
  path.K = sc.camera.K;
  path.width = sc.camera.width;
  path.height = sc.camera.height;
  path.image_count = static_cast<Count>(sc.key_poses.size());
  rp.depths.resize(sc.key_poses.size());
  for (std::size_t i = 0; i < sc.key_poses.size(); ++i) {
    if (!render_path_image(sc.scene, sc.camera, sc.key_poses[i], sc.path_max_incidence_deg,
                           path.images[i], &rp.depths[i]))
      throw ScenarioError(sc.name + ": key view " + std::to_string(i) + " sees more than " +
                          std::to_string(kMaxPointsPerImage) + " points (kMaxPointsPerImage)");
  }
  const Status st = build_point_sets(path, sc.nav.alpha_px);
  std::ostringstream err;
  for (Count i = 0; i < path.set_count(); ++i) {
    if (path.sets[i].count < sc.min_shared_points)
      err << "\n  M_" << i << " (psi_" << i << " -> psi_" << i + 1 << "): " << path.sets[i].count
          << " shared points after the " << sc.nav.alpha_px << " px margin (need >= "
          << sc.min_shared_points << "; psi_" << i << " sees " << path.images[i].count
          << ", psi_" << i + 1 << " sees " << path.images[i + 1].count << ")";
  }
  if (!err.str().empty())
    throw ScenarioError(sc.name + ": consecutive key views share too few points:" + err.str());
  if (st != Status::Ok)
    throw ScenarioError(sc.name + ": build_point_sets failed: " + vmnav::to_string(st));
  return rp;
}

Real visible_fraction(const Scenario& sc, const ImagePath& path, Count set, const Pose& T_wc) {
  const PointSet& s = path.sets[set];
  if (s.count == 0) return 0;
  int vis = 0;
  for (Count k = 0; k < s.count; ++k) {
    const int idx = sc.scene.find(s.ids[k]);
    if (idx >= 0 && project_point(sc.scene, sc.camera, T_wc, idx, sc.camera.max_incidence_deg).visible) ++vis;
  }
  return static_cast<Real>(vis) / static_cast<Real>(s.count);
}

std::unique_ptr<RobotModel> make_robot(const Scenario& sc) {
  try {
    switch (sc.robot.kind) {
      case RobotKind::FreeFlying: return std::make_unique<FreeFlyingCamera>(sc.initial_pose, sc.nav.dof);
      case RobotKind::Plane: return std::make_unique<PlaneCamera>(sc.initial_pose, Vec3(0, 0, -1));
      case RobotKind::Unicycle:
        return std::make_unique<UnicycleRobot>(sc.initial_pose, sc.robot.camera_offset_m,
                                               sc.robot.rotation_weight_m, sc.nav.dof);
    }
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(sc.name + ": " + e.what());
  }
  throw ScenarioError("unknown robot model");
}

}  // namespace vmnav::sim
