// Synthetic scenes for the tests: seeded random poses, planes and point sets, projection.
// Host-only test support (may allocate); not part of the core.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "vmnav/core/types.hpp"

namespace vmnav::test {

/// Pose of a camera: X_c = cRw * X_w + ctw (world -> camera).
struct Pose {
  Mat3 cRw = Mat3::Identity();
  Vec3 ctw = Vec3::Zero();
  Vec3 to_camera(const Vec3& Xw) const { return cRw * Xw + ctw; }
};

/// Relative motion between two cameras a and b: X_b = bRa X_a + bta.
void relative_motion(const Pose& a, const Pose& b, Mat3& bRa, Vec3& bta);

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  Real uniform(Real lo, Real hi) { return std::uniform_real_distribution<Real>(lo, hi)(gen_); }
  Real gauss(Real sigma) { return std::normal_distribution<Real>(0, sigma)(gen_); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen_); }
  // Vectors of draws in a fixed order. Two draws as arguments of one call are unsequenced
  // (g++ evaluates them right to left, clang left to right): the scenes the tests were tuned
  // on are g++'s, so the last coordinate is drawn first, on every compiler.
  Vec2 uniform_vec2(Real x_lo, Real x_hi, Real y_lo, Real y_hi) {
    const Real y = uniform(y_lo, y_hi);
    return Vec2(uniform(x_lo, x_hi), y);
  }
  Vec2 gauss_vec2(Real sigma) {
    const Real y = gauss(sigma);
    return Vec2(gauss(sigma), y);
  }
  /// Uniformly distributed random rotation with angle at most max_angle (rad).
  Mat3 rotation(Real max_angle);
  Vec3 unit_vector();
  std::mt19937_64& engine() { return gen_; }

 private:
  std::mt19937_64 gen_;
};

/// A camera looking at the world origin region: positioned at distance [dmin,dmax] in front
/// of the points (camera z axis roughly towards the origin), random small roll/tilt.
Pose random_camera_looking_at_origin(Rng& rng, Real dmin, Real dmax, Real max_tilt);

/// n random points on the plane n^T X = d (world frame), within a disc of the given radius.
std::vector<Vec3> random_points_on_plane(Rng& rng, const Vec3& n, Real d, int count, Real radius);

/// n random points in a box [-h, h]^3 around the origin (non-planar).
std::vector<Vec3> random_points_in_box(Rng& rng, int count, Real half_size);

/// Normalized image coordinates of Xw seen from pose; false if behind the camera (Z <= eps).
bool project(const Pose& pose, const Vec3& Xw, Vec2& xn);

/// Rotation matrix from axis-angle (Rodrigues, libm: test-side only).
Mat3 axis_angle(const Vec3& axis, Real angle);

}  // namespace vmnav::test

// Appended (geometry tests): the support code and the tests use Vec3::cross and
// Mat3::determinant, which live in Eigen's Geometry and LU modules (types.hpp includes only
// Eigen/Core); without these the calls compile but do not link.
#include <Eigen/Geometry>
#include <Eigen/LU>
