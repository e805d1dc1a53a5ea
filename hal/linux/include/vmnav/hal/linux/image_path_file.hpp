// vmnav/hal/linux/image_path_file.hpp -- the image-path file vmnav-fw loads (text format,
// docs/wire-format.md "Image-path file"): camera intrinsics, image size, the images psi_i
// with their points, the margin M_i are built with, and optional navigator parameters (every
// NavigatorParams field, by its C++ name).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "vmnav/core/nav/image_path.hpp"
#include "vmnav/core/nav/navigator.hpp"

namespace vmnav::hal::linux_impl {

/// How a parameter's VALUE is written: a real (%.17g), a count (decimal), a bool (0 / 1),
/// `dof` (all6 | no_optical_axis_rotation | z_and_yaw), `final_servo` (image_based | ground_robot).
enum class ParamKind : std::uint8_t { Real, Count, Bool, Dof, FinalServo };

struct ParamName {
  const char* name;  ///< the NavigatorParams field's C++ name
  ParamKind kind;
};

/// The i-th parameter of the file format, in the order save_image_path_file writes them;
/// nullptr past the last one. (Other formats with the same names, e.g. a scenario's
/// "controller" object, are checked against this list.)
const ParamName* param_name(std::size_t i);

/// Largest value a count parameter may have in the file (the reader refuses more).
constexpr long kMaxParamCount = 1000000;

/// Parses `file`; fills `path` (sets M_i built by build_point_sets with the file's margin)
/// and overrides the `params` fields the file names. Returns false with `message` (file:line:
/// what) on any error: unknown keyword, bad number, counts out of capacity, failed sets,
/// `intrinsics` / `image_size` / `set_margin_px` missing, a keyword or a param given twice.
bool load_image_path_file(const std::string& file, ImagePath& path, NavigatorParams& params,
                          std::string& message);

/// Parses a parameters file: a first line 'vmnav-params 1', then 'param NAME VALUE' lines as in
/// an image-path file (# comments, blank lines). Overrides the `params` fields it names; false
/// with `message` (file:line: what) on any error, `params` unchanged: another keyword, an
/// unknown param, a bad value, a param given twice, or values Navigator::load would refuse.
bool load_navigator_params_file(const std::string& file, NavigatorParams& params, std::string& message);

/// Writes a file load_navigator_params_file reads back exactly (every parameter, %.17g), with
/// the refusals of save_image_path_file.
bool save_navigator_params_file(const std::string& file, const NavigatorParams& params, std::string& message);

/// Writes a file load_image_path_file reads back exactly (%.17g numbers), every parameter
/// included. Returns false with `message`, writing nothing, when a parameter cannot be read
/// back as it is (an enum outside its values, a real not finite, a count outside
/// 0..kMaxParamCount), or when the file cannot be written.
bool save_image_path_file(const std::string& file, const ImagePath& path, Real margin_px,
                          const NavigatorParams& params, std::string& message);

}  // namespace vmnav::hal::linux_impl
