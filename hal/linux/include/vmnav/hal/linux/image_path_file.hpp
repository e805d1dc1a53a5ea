// vmnav/hal/linux/image_path_file.hpp -- the image-path file vmnav-fw loads (text format,
// docs/wire-format.md "Image-path file"): camera intrinsics, image size, the images psi_i
// with their points, the margin M_i are built with, and optional navigator parameters.
// Until the visual-memory file (issue 4) exists, this is the controller's input.
#pragma once

#include <string>

#include "vmnav/core/nav/image_path.hpp"
#include "vmnav/core/nav/navigator.hpp"

namespace vmnav::hal::linux_impl {

/// Parses `file`; fills `path` (sets M_i built by build_point_sets with the file's margin)
/// and overrides the `params` fields the file names. Returns false with `message` (file:line:
/// what) on any error: unknown keyword, bad number, counts out of capacity, failed sets.
bool load_image_path_file(const std::string& file, ImagePath& path, NavigatorParams& params,
                          std::string& message);

/// Writes a file load_image_path_file reads back exactly (%.17g numbers).
bool save_image_path_file(const std::string& file, const ImagePath& path, Real margin_px,
                          const NavigatorParams& params, std::string& message);

}  // namespace vmnav::hal::linux_impl
