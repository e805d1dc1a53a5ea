#include "vmnav/hal/linux/image_path_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace vmnav::hal::linux_impl {
namespace {

using Kind = ParamKind;
struct ParamField {
  ParamName id;
  Real NavigatorParams::*real_field;
  Count NavigatorParams::*count_field;
  bool NavigatorParams::*bool_field;
};

// Every NavigatorParams field, by its C++ name (test ImagePathFile.EveryByteOfTheParametersIsWritten
// fails on a field missing here).
const ParamField kParamFields[] = {
    {{"lambda", Kind::Real}, &NavigatorParams::lambda, nullptr, nullptr},
    {{"p", Kind::Real}, &NavigatorParams::p, nullptr, nullptr},
    {{"alpha_px", Kind::Real}, &NavigatorParams::alpha_px, nullptr, nullptr},
    {{"k", Kind::Real}, &NavigatorParams::k, nullptr, nullptr},
    {{"p_theta", Kind::Real}, &NavigatorParams::p_theta, nullptr, nullptr},
    {{"z_star", Kind::Real}, &NavigatorParams::z_star, nullptr, nullptr},
    {{"d_plane", Kind::Real}, &NavigatorParams::d_plane, nullptr, nullptr},
    {{"use_eps", Kind::Bool}, nullptr, nullptr, &NavigatorParams::use_eps},
    {{"weight_rows", Kind::Bool}, nullptr, nullptr, &NavigatorParams::weight_rows},
    {{"dof", Kind::Dof}, nullptr, nullptr, nullptr},
    {{"select_fraction", Kind::Real}, &NavigatorParams::select_fraction, nullptr, nullptr},
    {{"satisfied_tolerance", Kind::Real}, &NavigatorParams::satisfied_tolerance, nullptr, nullptr},
    {{"min_visible_points", Kind::Count}, nullptr, &NavigatorParams::min_visible_points, nullptr},
    {{"lost_ticks_to_fault", Kind::Count}, nullptr, &NavigatorParams::lost_ticks_to_fault, nullptr},
    {{"resume_good_ticks", Kind::Count}, nullptr, &NavigatorParams::resume_good_ticks, nullptr},
    {{"selection_lookahead", Kind::Count}, nullptr, &NavigatorParams::selection_lookahead, nullptr},
    {{"skip_needs_progress", Kind::Bool}, nullptr, nullptr, &NavigatorParams::skip_needs_progress},
    {{"skip_scale_margin", Kind::Real}, &NavigatorParams::skip_scale_margin, nullptr, nullptr},
    {{"final_lambda", Kind::Real}, &NavigatorParams::final_lambda, nullptr, nullptr},
    {{"final_threshold", Kind::Real}, &NavigatorParams::final_threshold, nullptr, nullptr},
    {{"final_converged_ticks", Kind::Count}, nullptr, &NavigatorParams::final_converged_ticks, nullptr},
    {{"final_servo", Kind::FinalServo}, nullptr, nullptr, nullptr},
    {{"base_offset_m", Kind::Real}, &NavigatorParams::base_offset_m, nullptr, nullptr},
    {{"final_k_bearing", Kind::Real}, &NavigatorParams::final_k_bearing, nullptr, nullptr},
    {{"final_h_approach", Kind::Real}, &NavigatorParams::final_h_approach, nullptr, nullptr},
    {{"final_ibvs_distance_m", Kind::Real}, &NavigatorParams::final_ibvs_distance_m, nullptr, nullptr},
    {{"v_max", Kind::Real}, &NavigatorParams::v_max, nullptr, nullptr},
    {{"w_max", Kind::Real}, &NavigatorParams::w_max, nullptr, nullptr},
    {{"dv_max", Kind::Real}, &NavigatorParams::dv_max, nullptr, nullptr},
    {{"dw_max", Kind::Real}, &NavigatorParams::dw_max, nullptr, nullptr},
    {{"transition_time_s", Kind::Real}, &NavigatorParams::transition_time_s, nullptr, nullptr},
    {{"max_frame_gap_s", Kind::Real}, &NavigatorParams::max_frame_gap_s, nullptr, nullptr},
    {{"frozen_frames_to_fault", Kind::Count}, nullptr, &NavigatorParams::frozen_frames_to_fault, nullptr},
    {{"max_track_jump_px", Kind::Real}, &NavigatorParams::max_track_jump_px, nullptr, nullptr},
    {{"max_image_speed_px_s", Kind::Real}, &NavigatorParams::max_image_speed_px_s, nullptr, nullptr},
    {{"track_jump_fraction", Kind::Real}, &NavigatorParams::track_jump_fraction, nullptr, nullptr},
    {{"reject_outliers", Kind::Bool}, nullptr, nullptr, &NavigatorParams::reject_outliers},
    {{"outlier_threshold_px", Kind::Real}, &NavigatorParams::outlier_threshold_px, nullptr, nullptr},
    {{"robust_iterations", Kind::Count}, nullptr, &NavigatorParams::robust_iterations, nullptr},
    {{"final_pose_all_points", Kind::Bool}, nullptr, nullptr, &NavigatorParams::final_pose_all_points},
    {{"final_pose_gain", Kind::Real}, &NavigatorParams::final_pose_gain, nullptr, nullptr},
    {{"final_pose_gate_m", Kind::Real}, &NavigatorParams::final_pose_gate_m, nullptr, nullptr},
    {{"final_pose_gate_rad", Kind::Real}, &NavigatorParams::final_pose_gate_rad, nullptr, nullptr},
    {{"final_pose_reset_ticks", Kind::Count}, nullptr, &NavigatorParams::final_pose_reset_ticks, nullptr},
    {{"final_position_tolerance_m", Kind::Real}, &NavigatorParams::final_position_tolerance_m, nullptr, nullptr},
    {{"final_heading_tolerance_rad", Kind::Real}, &NavigatorParams::final_heading_tolerance_rad, nullptr, nullptr},
    {{"final_heading_max_rad", Kind::Real}, &NavigatorParams::final_heading_max_rad, nullptr, nullptr},
};

// The enums' names in the file, one table each: the writer and the parser read the same one.
struct DofName {
  DofSelection value;
  const char* name;
};
constexpr DofName kDofNames[] = {
    {DofSelection::All6, "all6"},
    {DofSelection::NoOpticalAxisRotation, "no_optical_axis_rotation"},
    {DofSelection::ZAndYaw, "z_and_yaw"},
};
struct FinalServoName {
  FinalServoKind value;
  const char* name;
};
constexpr FinalServoName kFinalServoNames[] = {
    {FinalServoKind::ImageBased, "image_based"},
    {FinalServoKind::GroundRobot, "ground_robot"},
};

// nullptr: not a value of the enum (the writer refuses it rather than write another one).
template <typename Enum, typename Entry, std::size_t N>
const char* name_of(Enum value, const Entry (&table)[N]) {
  for (const Entry& e : table)
    if (e.value == value) return e.name;
  return nullptr;
}

// false: not a name of the table (the parser refuses the line).
template <typename Enum, typename Entry, std::size_t N>
bool value_of(const std::string& name, const Entry (&table)[N], Enum& out) {
  for (const Entry& e : table)
    if (name == e.name) {
      out = e.value;
      return true;
    }
  return false;
}

const char* dof_name(DofSelection d) { return name_of(d, kDofNames); }
const char* final_servo_name(FinalServoKind k) { return name_of(k, kFinalServoNames); }

bool parse_real(const std::string& s, Real& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (errno != 0 || end == s.c_str() || *end != '\0') return false;
  out = static_cast<Real>(v);
  return is_finite(out);
}

bool parse_count(const std::string& s, long max_value, Count& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || v < 0 || v > max_value) return false;
  out = static_cast<Count>(v);
  return true;
}

}  // namespace

const ParamName* param_name(std::size_t i) {
  return i < sizeof(kParamFields) / sizeof(kParamFields[0]) ? &kParamFields[i].id : nullptr;
}

namespace {

constexpr std::size_t kParamCount = sizeof(kParamFields) / sizeof(kParamFields[0]);

// The next line with a keyword: `words` holds its text after the keyword (# comments and blank
// lines skipped, line_no counted); false at the end of the file.
bool next_keyword(std::istream& in, int& line_no, std::istringstream& words, std::string& key) {
  std::string line;
  while (std::getline(in, line)) {
    ++line_no;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    words.clear();
    words.str(line);
    if (words >> key) return true;
  }
  return false;
}

// One 'param NAME VALUE' line into p; false with `what` (unknown, twice, bad value).
bool set_param(const std::string& name, const std::string& value, int line_no, NavigatorParams& p,
               bool (&seen)[kParamCount], int (&line)[kParamCount], std::string& what) {
  for (std::size_t fi = 0; fi < kParamCount; ++fi) {
    const ParamField& f = kParamFields[fi];
    if (name != f.id.name) continue;
    if (seen[fi]) {
      what = "param " + name + " given twice";
      return false;
    }
    seen[fi] = true;
    line[fi] = line_no;
    bool ok = false;
    switch (f.id.kind) {
      case Kind::Real: ok = parse_real(value, p.*(f.real_field)); break;
      case Kind::Count: ok = parse_count(value, kMaxParamCount, p.*(f.count_field)); break;
      case Kind::Bool:
        ok = value == "0" || value == "1";
        if (ok) p.*(f.bool_field) = value == "1";
        break;
      case Kind::Dof: ok = value_of(value, kDofNames, p.dof); break;
      case Kind::FinalServo: ok = value_of(value, kFinalServoNames, p.final_servo); break;
    }
    if (!ok) what = std::string("bad value '").append(value).append("' for param ").append(name);
    return ok;
  }
  what = "unknown param '" + name + "'";
  return false;
}

// The navigator's ranges (what Navigator::load refuses), named, at the line that gave it
// (0: a default, or a pair such as final_servo and dof); true when they hold.
bool check_param_ranges(const NavigatorParams& p, const int (&line)[kParamCount], int& line_no, std::string& what) {
  const ParamsCheck check = check_params(p);
  if (check.ok()) return true;
  line_no = 0;
  for (std::size_t fi = 0; fi < kParamCount; ++fi)
    if (std::strcmp(kParamFields[fi].id.name, check.field) == 0) line_no = line[fi];
  what = std::string("param ") + check.field + " " + check.rule;
  return false;
}

}  // namespace

bool load_navigator_params_file(const std::string& file, NavigatorParams& params, std::string& message) {
  std::ifstream in(file);
  if (!in) {
    message = file + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  NavigatorParams p = params;
  bool header = false;
  bool seen[kParamCount] = {};
  int line_of[kParamCount] = {};
  std::string what, key;
  std::istringstream words;
  int line_no = 0, given = 0;
  auto fail = [&](const std::string& w) {
    message = file + ":" + std::to_string(line_no) + ": " + w;
    return false;
  };
  while (next_keyword(in, line_no, words, key)) {
    std::string a0, a1, extra;
    const bool two = static_cast<bool>(words >> a0) && static_cast<bool>(words >> a1);
    if (words >> extra) return fail("too many values after '" + key + "'");
    if (!header) {
      if (key != "vmnav-params" || a0 != "1" || !a1.empty()) return fail("the first line must be 'vmnav-params 1'");
      header = true;
      continue;
    }
    if (key != "param") return fail("unknown keyword '" + key + "' (only 'param NAME VALUE')");
    if (!two) return fail("'param NAME VALUE'");
    if (!set_param(a0, a1, line_no, p, seen, line_of, what)) return fail(what);
    ++given;
  }
  if (!header) {
    line_no = 0;
    return fail("empty file");
  }
  if (!check_param_ranges(p, line_of, line_no, what)) return fail(what);
  params = p;
  message = file + ": " + std::to_string(given) + " params";
  return true;
}

bool load_image_path_file(const std::string& file, ImagePath& path, NavigatorParams& params,
                          std::string& message) {
  std::ifstream in(file);
  if (!in) {
    message = file + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  path = ImagePath{};
  NavigatorParams p = params;
  Real margin = 0;
  // The camera, the image size and the margin are required (a default camera would skew every
  // normalized coordinate without a word), and nothing may be given twice (the last one
  // silently winning is how a ground robot's final_servo got lost).
  bool header = false, have_images = false, have_K = false, have_size = false, have_margin = false;
  bool param_seen[kParamCount] = {};
  int param_line[kParamCount] = {};  // where each was given
  Count current = -1, remaining = 0, declared_images = 0, next_image = 0;
  std::string key;
  std::istringstream words;
  int line_no = 0;
  auto fail = [&](const std::string& what) {
    message = file + ":" + std::to_string(line_no) + ": " + what;
    return false;
  };
  while (next_keyword(in, line_no, words, key)) {
    std::string a[4], extra;
    int n = 0;
    while (n < 4 && (words >> a[n])) ++n;
    if (words >> extra) return fail("too many values after '" + key + "'");
    if (!header) {
      if (key != "vmnav-image-path" || n != 1 || a[0] != "1")
        return fail("the first line must be 'vmnav-image-path 1'");
      header = true;
      continue;
    }
    if (remaining > 0 && key != "point") return fail("expected 'point ID U V' (" + std::to_string(remaining) + " left in image " + std::to_string(current) + ")");
    if ((key == "intrinsics" && have_K) || (key == "image_size" && have_size) ||
        (key == "set_margin_px" && have_margin))
      return fail("'" + key + "' given twice");
    if (key == "intrinsics") {
      have_K = true;
      Intrinsics K;
      if (n != 4 || !parse_real(a[0], K.fx) || !parse_real(a[1], K.fy) || !parse_real(a[2], K.cx) ||
          !parse_real(a[3], K.cy) || K.fx <= 0 || K.fy <= 0)
        return fail("'intrinsics FX FY CX CY' with FX, FY > 0");
      path.K = K;
    } else if (key == "image_size") {
      have_size = true;
      if (n != 2 || !parse_real(a[0], path.width) || !parse_real(a[1], path.height) ||
          path.width <= 0 || path.height <= 0)
        return fail("'image_size WIDTH HEIGHT' with positive sizes");
    } else if (key == "set_margin_px") {
      have_margin = true;
      if (n != 1 || !parse_real(a[0], margin) || margin < 0) return fail("'set_margin_px M' with M >= 0");
    } else if (key == "param") {
      if (n != 2) return fail("'param NAME VALUE'");
      std::string what;
      if (!set_param(a[0], a[1], line_no, p, param_seen, param_line, what)) return fail(what);
    } else if (key == "images") {
      if (have_images || n != 1 || !parse_count(a[0], kMaxPathImages, declared_images) || declared_images < 2)
        return fail("'images N' once, 2 <= N <= " + std::to_string(kMaxPathImages));
      have_images = true;
      path.image_count = declared_images;
    } else if (key == "image") {
      Count index = 0, count = 0;
      if (!have_images) return fail("'images N' must come before 'image'");
      if (n != 2 || !parse_count(a[0], kMaxPathImages, index) || index != next_image || index >= declared_images)
        return fail("'image INDEX COUNT' with INDEX = " + std::to_string(next_image));
      if (!parse_count(a[1], kMaxPointsPerImage, count))
        return fail("point count must be 0.." + std::to_string(kMaxPointsPerImage));
      current = index;
      remaining = count;
      path.images[index].count = 0;
      ++next_image;
    } else if (key == "point") {
      if (remaining <= 0) return fail("'point' outside an image or beyond its count");
      PathImage& img = path.images[current];
      PathImagePoint& pt = img.points[img.count];
      Real u = 0, v = 0;
      long id = 0;
      char* end = nullptr;
      errno = 0;
      id = n == 3 ? std::strtol(a[0].c_str(), &end, 10) : -1;
      if (n != 3 || errno != 0 || end == a[0].c_str() || *end != '\0' || id < 0 || id > 2147483647L ||
          !parse_real(a[1], u) || !parse_real(a[2], v))
        return fail("'point ID U V' with ID >= 0 and finite pixels");
      pt.id = static_cast<PointId>(id);
      pt.set_xp(Vec2(u, v));
      ++img.count;
      --remaining;
    } else {
      return fail("unknown keyword '" + key + "'");
    }
  }
  if (!header) { line_no = 0; return fail("empty file"); }
  if (!have_K || !have_size || !have_margin) {
    line_no = 0;
    return fail(std::string("missing '") + (!have_K ? "intrinsics" : !have_size ? "image_size" : "set_margin_px") +
                "' (required)");
  }
  if (remaining > 0) return fail("image " + std::to_string(current) + " is missing points");
  if (!have_images || next_image != declared_images)
    return fail("expected " + std::to_string(declared_images) + " images, found " + std::to_string(next_image));
  std::string what;
  if (!check_param_ranges(p, param_line, line_no, what)) return fail(what);
  const Status st = build_point_sets(path, margin);
  if (st != Status::Ok) return fail(std::string("the sets M_i cannot be built: ") + to_string(st));
  params = p;
  message = file + ": " + std::to_string(path.image_count) + " images";
  return true;
}

namespace {

// What the reader would not read back as written: false with `message`, before any file is touched.
bool params_writable(const std::string& file, const NavigatorParams& p, std::string& message) {
  if (dof_name(p.dof) == nullptr || final_servo_name(p.final_servo) == nullptr) {
    message = file + ": not written: dof or final_servo is not a value of its enum";
    return false;
  }
  for (const ParamField& pf : kParamFields) {
    const bool bad = (pf.id.kind == Kind::Real && !is_finite(p.*(pf.real_field))) ||
                     (pf.id.kind == Kind::Count && !(p.*(pf.count_field) >= 0 && p.*(pf.count_field) <= kMaxParamCount));
    if (bad) {
      message = file + ": not written: param " + pf.id.name + " cannot be read back (not finite, or a count outside 0.." +
                std::to_string(kMaxParamCount) + ")";
      return false;
    }
  }
  return true;
}

// Every parameter as a 'param NAME VALUE' line (%.17g reals).
void write_param_lines(std::FILE* f, const NavigatorParams& p) {
  for (const ParamField& pf : kParamFields) {
    switch (pf.id.kind) {
      case Kind::Real: (void)std::fprintf(f, "param %s %.17g\n", pf.id.name, double(p.*(pf.real_field))); break;
      case Kind::Count: (void)std::fprintf(f, "param %s %d\n", pf.id.name, int(p.*(pf.count_field))); break;
      case Kind::Bool: (void)std::fprintf(f, "param %s %d\n", pf.id.name, p.*(pf.bool_field) ? 1 : 0); break;
      case Kind::Dof: (void)std::fprintf(f, "param %s %s\n", pf.id.name, dof_name(p.dof)); break;
      case Kind::FinalServo: (void)std::fprintf(f, "param %s %s\n", pf.id.name, final_servo_name(p.final_servo)); break;
    }
  }
}

// Opens `file` for writing, or false with `message`.
std::FILE* open_for_writing(const std::string& file, std::string& message) {
  // NOLINTNEXTLINE(cppcoreguidelines-owning-memory): no GSL owner<> here; closed by close_written
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) message = file + ": cannot write (" + std::strerror(errno) + ")";
  return f;
}

// Closes a file written with unchecked (void) writes: stdio keeps a sticky error flag.
bool close_written(std::FILE* f, const std::string& file, std::string& message) {
  const bool write_error = std::ferror(f) != 0;
  const bool ok = std::fclose(f) == 0 && !write_error;  // NOLINT(cppcoreguidelines-owning-memory): open_for_writing's
  if (!ok) message = file + ": write failed";
  return ok;
}

}  // namespace

bool save_image_path_file(const std::string& file, const ImagePath& path, Real margin_px,
                          const NavigatorParams& p, std::string& message) {
  if (!params_writable(file, p, message)) return false;
  std::FILE* f = open_for_writing(file, message);
  if (f == nullptr) return false;
  (void)std::fprintf(f, "vmnav-image-path 1\n");
  (void)std::fprintf(f, "intrinsics %.17g %.17g %.17g %.17g\n", double(path.K.fx), double(path.K.fy),
                     double(path.K.cx), double(path.K.cy));
  (void)std::fprintf(f, "image_size %.17g %.17g\n", double(path.width), double(path.height));
  (void)std::fprintf(f, "set_margin_px %.17g\n", double(margin_px));
  write_param_lines(f, p);
  (void)std::fprintf(f, "images %d\n", int(path.image_count));
  for (Count i = 0; i < path.image_count && i < kMaxPathImages; ++i) {
    const PathImage& img = path.images[i];
    (void)std::fprintf(f, "image %d %d\n", int(i), int(img.count));
    for (Count k = 0; k < img.count && k < kMaxPointsPerImage; ++k)
      (void)std::fprintf(f, "point %d %.17g %.17g\n", int(img.points[k].id), double(img.points[k].u),
                         double(img.points[k].v));
  }
  return close_written(f, file, message);
}

bool save_navigator_params_file(const std::string& file, const NavigatorParams& p, std::string& message) {
  if (!params_writable(file, p, message)) return false;
  std::FILE* f = open_for_writing(file, message);
  if (f == nullptr) return false;
  (void)std::fprintf(f, "vmnav-params 1\n");
  write_param_lines(f, p);
  return close_written(f, file, message);
}

}  // namespace vmnav::hal::linux_impl
