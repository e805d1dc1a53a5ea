// vmnav/core/types.hpp -- fixed-size Eigen types of the core, and frame-naming conventions.
//
// Naming (ViSP style): bHa maps points of frame/view a into b: x_b ~ bHa * x_a.
// bRa, bta: pose of a expressed in b (X_b = bRa X_a + bta). cMo = homogeneous transform.
// Coordinates: "normalized" x_n = K^-1 x_p (metric image plane, Z = 1), "pixel" x_p = K x_n.
// Points are stored as 2-vectors (inhomogeneous) unless a name ends in h (homogeneous).
#pragma once

#include <Eigen/Core>

#include "vmnav/core/config.hpp"

namespace vmnav {

using Vec2 = Eigen::Matrix<Real, 2, 1>;
using Vec3 = Eigen::Matrix<Real, 3, 1>;
using Vec6 = Eigen::Matrix<Real, 6, 1>;
using Mat2 = Eigen::Matrix<Real, 2, 2>;
using Mat3 = Eigen::Matrix<Real, 3, 3>;
using Mat6 = Eigen::Matrix<Real, 6, 6>;

/// Camera intrinsics: x_p = K x_n with K = [fx 0 cx; 0 fy cy; 0 0 1] (no skew, no distortion).
struct Intrinsics {
  Real fx{800}, fy{800}, cx{320}, cy{240};

  Mat3 K() const {
    Mat3 k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
  Mat3 Kinv() const {
    Mat3 k;
    k << 1 / fx, 0, -cx / fx, 0, 1 / fy, -cy / fy, 0, 0, 1;
    return k;
  }
  Vec2 to_normalized(const Vec2& xp) const { return Vec2((xp.x() - cx) / fx, (xp.y() - cy) / fy); }
  Vec2 to_pixel(const Vec2& xn) const { return Vec2(fx * xn.x() + cx, fy * xn.y() + cy); }
};

/// True when every coefficient is finite (no NaN, no Inf). Bounded by the matrix size.
template <typename Derived>
inline bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      const Real v = m.coeff(r, c);
      if (!(v - v == v - v)) return false;  // NaN or Inf: v - v is NaN
    }
  }
  return true;
}

inline bool is_finite(Real v) { return v - v == v - v; }

}  // namespace vmnav
