// Synthetic inputs of vmnav-bench: a view pair (homography / decomposition cases) and a
// three-image path with a tracked frame (navigator step). Seeded, noise in pixels on the
// current view only. Host-only (std::vector, <random>); not part of the core.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "vmnav/core/nav/image_path.hpp"
#include "vmnav/core/nav/tracked_frame.hpp"
#include "vmnav/core/types.hpp"

namespace vmnav::bench {

constexpr double kNoisePx = 0.3;  ///< Gaussian noise on the current view's pixels [px]
constexpr int kFrames = 8;        ///< noise realizations of the navigator's current frame

/// n correspondences view a (a key image psi_{j+1}) -> view b (the current view).
struct PairInputs {
  int n{0};
  bool planar{true};
  Intrinsics K{};
  std::vector<Vec2> xa, xb;    ///< normalized coordinates (xb noisy unless noise 0)
  std::vector<Vec2> pa, pb;    ///< pixels
  Mat3 bRa{Mat3::Identity()};  ///< ground truth X_b = bRa X_a + bta
  Vec3 bta_over_d{Vec3::Zero()};
  Vec3 n_a{0, 0, 1};           ///< plane normal in a (planar), d = 5 m
  Count ref[4]{0, 1, 2, 3};    ///< general case: reference points (chosen once, untimed)
};

/// Planar: points of the plane n^T X = 5 (n slanted ~13 deg) seen by a and b; general: depths
/// uniform in [4, 7] m. b: translated (0.3, -0.1, 0.4) m and rotated 6 deg from a.
PairInputs make_pair(int n, bool planar, std::uint64_t seed, double noise_px);

/// Navigator inputs: psi_0, psi_1, psi_2 (no noise) and the current frame (noisy), n points in
/// every image (n = 4: one plane z = 6; n >= 8: half on z = 6, half on z = 7.5 in psi_0's
/// frame), psi_1 2 m and psi_2 3 m ahead of psi_0; the current camera 0.1 m off psi_0, rotated
/// 2 deg. The navigator stays on M_0 (the area of M_0 is 1.5x off its interval; M_1's progress
/// is not reached), so every step does the same work.
struct NavInputs {
  int n{0};
  std::unique_ptr<ImagePath> path;
  std::unique_ptr<TrackedFrame> frame;  ///< frames[0]
  /// kFrames noise realizations of the current view: the steps cycle through them (a real
  /// camera's noise changes every frame; the same frame again and again is a frozen input).
  std::vector<std::unique_ptr<TrackedFrame>> frames;
  Mat3 cRw{Mat3::Identity()};  ///< the current camera (world = psi_0's frame)
  Vec3 ctw{Vec3::Zero()};
};
NavInputs make_nav(int n, std::uint64_t seed, double noise_px);

}  // namespace vmnav::bench
