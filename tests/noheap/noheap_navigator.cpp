// No heap in the tick: Navigator::load and every step() of a closed loop make 0 allocations.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "alloc_counter.hpp"
#include "synthetic.hpp"
#include "vmnav/core/geometry/rotation.hpp"
#include "vmnav/core/nav/navigator.hpp"

namespace vmnav {
namespace {

void render(const std::vector<Vec3>& pts, const test::Pose& pose, const Intrinsics& K,
            TrackedFrame& f) {
  f.count = 0;
  for (size_t k = 0; k < pts.size(); ++k) {
    Vec2 xn;
    if (!test::project(pose, pts[k], xn)) continue;
    const Vec2 xp = K.to_pixel(xn);
    if (xp.x() < 0 || xp.x() > 640 || xp.y() < 0 || xp.y() > 480) continue;
    f.points[f.count].id = static_cast<PointId>(k);
    f.points[f.count].xp = xp;
    ++f.count;
  }
}

TEST(NoHeapNavigator, LoadAndEveryStepOfAClosedLoop) {
  std::vector<Vec3> pts;
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b < 4; ++b) {
      pts.emplace_back(-0.8 + 0.4 * a, -0.6 + 0.4 * b, 5.0);
      pts.emplace_back(-1.0, -0.6 + 0.4 * b, 3.4 + 0.4 * a);
    }
  std::vector<test::Pose> keys(3);
  for (int i = 0; i < 3; ++i) keys[i].ctw = -Vec3(0.05 * i, 0, 0.6 * i);
  auto path = std::make_unique<ImagePath>();
  auto frame = std::make_unique<TrackedFrame>();
  path->image_count = 3;
  for (int i = 0; i < 3; ++i) {
    render(pts, keys[i], path->K, *frame);
    path->images[i].count = frame->count;
    for (Count k = 0; k < frame->count; ++k) {
      path->images[i].points[k].id = frame->points[k].id;
      path->images[i].points[k].set_xp(frame->points[k].xp);
    }
  }
  ASSERT_EQ(build_point_sets(*path, 40), Status::Ok);
  auto nav = std::make_unique<Navigator>();
  NavigatorParams params;
  params.dof = DofSelection::All6;
  {
    test::AllocScope scope;
    ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  test::Pose pose = keys[0];
  std::uint64_t allocations = 0;
  int ticks = 0;
  for (; ticks < 2000; ++ticks) {
    render(pts, pose, path->K, *frame);
    if (ticks % 7 == 3) frame->count -= 3;  // some lost tracks: exercises the transfer
    NavOutput out;
    {
      test::AllocScope scope;
      out = nav->step(*frame, 0.04 * ticks);
      allocations += scope.allocations();
    }
    if (out.status.state == NavState::Converged) break;
    Mat3 dR;
    Vec3 dt;
    geometry::exp_se3(out.v * 0.04, dR, dt);
    const Mat3 wRc = pose.cRw.transpose() * dR;
    const Vec3 wtc = -pose.cRw.transpose() * pose.ctw + pose.cRw.transpose() * dt;
    pose.cRw = wRc.transpose();
    pose.ctw = -pose.cRw * wtc;
  }
  EXPECT_EQ(allocations, 0u) << "over " << ticks << " ticks";
  EXPECT_EQ(nav->status().state, NavState::Converged);
}

}  // namespace
}  // namespace vmnav
