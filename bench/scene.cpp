#include "scene.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Geometry>

namespace vmnav::bench {
namespace {

Mat3 rotation(const Vec3& axis, double angle) {
  return Eigen::AngleAxis<Real>(angle, axis.normalized()).toRotationMatrix();
}

}  // namespace

PairInputs make_pair(int n, bool planar, std::uint64_t seed, double noise_px) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-0.3, 0.3), uy(-0.22, 0.22), uz(4.0, 7.0);
  std::normal_distribution<double> noise(0.0, noise_px > 0 ? noise_px : 1.0);
  PairInputs p;
  p.n = n;
  p.planar = planar;
  p.bRa = rotation(Vec3(0.3, 1.0, -0.2), 6.0 * M_PI / 180.0);
  const Vec3 bta(0.3, -0.1, 0.4);
  const double d = 5.0;
  p.n_a = Vec3(0.2, -0.1, 1.0).normalized();
  p.bta_over_d = bta / d;
  while (static_cast<int>(p.xa.size()) < n) {
    // Stratified over the four quadrants of the image (4 points: no three nearly collinear).
    const int q = static_cast<int>(p.xa.size()) % 4;
    const Vec3 m((q % 2 ? 1 : -1) * (0.05 + std::fabs(ux(rng)) * 0.85),
                 (q / 2 ? 1 : -1) * (0.04 + std::fabs(uy(rng)) * 0.85), 1.0);
    const Vec3 X = planar ? Vec3(m * (d / p.n_a.dot(m))) : Vec3(m * uz(rng));
    const Vec3 Xb = p.bRa * X + bta;
    if (Xb.z() < 0.5) continue;
    Vec2 xb(Xb.x() / Xb.z(), Xb.y() / Xb.z());
    Vec2 pb = p.K.to_pixel(xb);
    if (noise_px > 0) pb += Vec2(noise(rng), noise(rng));
    if (pb.x() < 20 || pb.x() > 620 || pb.y() < 20 || pb.y() > 460) continue;
    const Vec2 xa(m.x(), m.y());
    p.xa.push_back(xa);
    p.pa.push_back(p.K.to_pixel(xa));
    p.pb.push_back(pb);
    p.xb.push_back(p.K.to_normalized(pb));
  }
  return p;
}

NavInputs make_nav(int n, std::uint64_t seed, double noise_px) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-0.9, 0.9), uy(-0.6, 0.6);
  std::normal_distribution<double> noise(0.0, noise_px > 0 ? noise_px : 1.0);
  std::vector<Vec3> X;
  for (int k = 0; k < n; ++k) {
    const double z = (n < 8 || k % 2 == 0) ? 6.0 : 7.5;
    X.emplace_back(ux(rng), uy(rng), z);
  }
  NavInputs in;
  in.n = n;
  in.path = std::make_unique<ImagePath>();
  in.frame = std::make_unique<TrackedFrame>();
  ImagePath& path = *in.path;
  path.image_count = 3;
  const double ahead[3] = {0.0, 2.0, 3.0};
  for (int i = 0; i < 3; ++i) {
    PathImage& img = path.images[i];
    img.count = n;
    for (int k = 0; k < n; ++k) {
      const Vec3 Xc = X[k] - Vec3(0, 0, ahead[i]);
      img.points[k].id = k;
      img.points[k].set_xp(path.K.to_pixel(Vec2(Xc.x() / Xc.z(), Xc.y() / Xc.z())));
    }
  }
  if (build_point_sets(path, 40) != Status::Ok || path.sets[0].count != n || path.sets[1].count != n)
    throw std::runtime_error("make_nav: a point of the path is too close to the border");
  in.cRw = rotation(Vec3(0.3, 1.0, 0.2), 2.0 * M_PI / 180.0);
  in.ctw = Vec3(0.05, -0.03, -0.1);
  for (int r = 0; r < kFrames; ++r) {
    auto f = std::make_unique<TrackedFrame>();
    f->count = n;
    for (int k = 0; k < n; ++k) {
      const Vec3 Xc = in.cRw * X[k] + in.ctw;
      Vec2 px = path.K.to_pixel(Vec2(Xc.x() / Xc.z(), Xc.y() / Xc.z()));
      if (noise_px > 0) px += Vec2(noise(rng), noise(rng));
      f->points[k].id = k;
      f->points[k].xp = px;
    }
    in.frames.push_back(std::move(f));
  }
  in.frame = std::make_unique<TrackedFrame>(*in.frames[0]);
  return in;
}

}  // namespace vmnav::bench
