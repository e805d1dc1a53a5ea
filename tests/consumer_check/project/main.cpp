// A program outside the vmnav tree: estimates a homography with the installed core.
#include <cstdio>

#include "vmnav/core/geometry/homography.hpp"

int main() {
  using vmnav::Vec2;
  const Vec2 a[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  const Vec2 b[4] = {Vec2(2, 1), Vec2(4, 1), Vec2(4, 3), Vec2(2, 3)};  // scale 2, shift (2,1)
  vmnav::Mat3 bHa;
  const vmnav::Status s = vmnav::estimate_homography_dlt(a, b, 4, bHa);
  if (s != vmnav::Status::Ok) {
    std::printf("consumer: %s\n", vmnav::to_string(s));
    return 1;
  }
  const double err = (bHa / bHa(2, 2) - (vmnav::Mat3() << 2, 0, 2, 0, 2, 1, 0, 0, 1).finished()).norm();
  std::printf("consumer: linked vmnav::core, homography error %.3g\n", err);
  return err < 1e-9 ? 0 : 1;
}
