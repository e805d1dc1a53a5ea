// The navigator's tick: input validation and safe state, determinism, transfer of occluded
// points, and a small closed loop (camera integrated with the core's exp_se3).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "synthetic.hpp"
#include "vmnav/core/geometry/rotation.hpp"
#include "vmnav/core/nav/navigator.hpp"

namespace vmnav {
namespace {

using test::Pose;

// World: three planes (a box corner) 3-5 m in front of the start; 12 points each.
std::vector<Vec3> corner_scene() {
  std::vector<Vec3> pts;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 3; ++b) {
      pts.emplace_back(-0.6 + 0.4 * a, -0.4 + 0.4 * b, 5.0);          // back wall
      pts.emplace_back(-0.9, -0.4 + 0.4 * b, 3.6 + 0.4 * a);          // left wall
      pts.emplace_back(-0.6 + 0.4 * a, 0.6, 3.6 + 0.4 * b);           // floor
    }
  return pts;
}

// Camera at centre C looking along +z, rotated by yaw about y.
Pose camera_at(const Vec3& C, Real yaw = 0) {
  Pose p;
  const Mat3 wRc = test::axis_angle(Vec3(0, 1, 0), yaw);
  p.cRw = wRc.transpose();
  p.ctw = -p.cRw * C;
  return p;
}

struct World {
  std::vector<Vec3> points = corner_scene();
  Intrinsics K{};
  Real width = 640, height = 480;
  // The id of point k: id_base + id_step * k (ids are labels: the outputs must not depend on them).
  std::int64_t id_base = 0;
  std::int64_t id_step = 1;

  void render(const Pose& pose, TrackedFrame& frame, const std::vector<bool>* hidden = nullptr) const {
    frame.count = 0;
    for (size_t k = 0; k < points.size(); ++k) {
      if (hidden && (*hidden)[k]) continue;
      Vec2 xn;
      if (!test::project(pose, points[k], xn)) continue;
      const Vec2 xp = K.to_pixel(xn);
      if (xp.x() < 0 || xp.x() > width || xp.y() < 0 || xp.y() > height) continue;
      frame.points[frame.count].id = static_cast<PointId>(id_base + id_step * static_cast<std::int64_t>(k));
      frame.points[frame.count].xp = xp;
      ++frame.count;
    }
  }

  std::unique_ptr<ImagePath> make_path(const std::vector<Pose>& keys) const {
    auto path = std::make_unique<ImagePath>();
    path->K = K;
    path->width = width;
    path->height = height;
    path->image_count = static_cast<Count>(keys.size());
    TrackedFrame f;
    for (size_t i = 0; i < keys.size(); ++i) {
      render(keys[i], f);
      PathImage& img = path->images[i];
      img.count = 0;
      for (Count k = 0; k < f.count && img.count < kMaxPointsPerImage; ++k) {
        img.points[img.count].id = f.points[k].id;
        img.points[img.count].set_xp(f.points[k].xp);
        ++img.count;
      }
    }
    EXPECT_EQ(build_point_sets(*path, 40), Status::Ok);
    return path;
  }
};

std::vector<Pose> straight_path() {
  return {camera_at(Vec3(0, 0, 0)), camera_at(Vec3(0.1, 0, 0.6), 0.05),
          camera_at(Vec3(0.15, -0.05, 1.2), 0.1), camera_at(Vec3(0.2, -0.05, 1.7), 0.1)};
}

// A 5-DOF camera (3 translations, pan about the world vertical y, tilt about the camera x):
// wRc = Ry(pan) Rx(tilt), never any roll. Commanded (wx, wy) in the camera frame become
// tilt rate wx and pan rate wy / cos(tilt). (Integrating the body twist with wz = 0 instead
// accumulates roll through non-commuting rotations: the final image becomes unreachable.)
Pose integrate(const Pose& p, const Vec6& v, Real dt) {
  const Mat3 wRc = p.cRw.transpose();
  const Vec3 wtc = -wRc * p.ctw;
  const Vec3 z = wRc.col(2);
  Real tilt = std::atan2(-z.y(), std::sqrt(z.x() * z.x() + z.z() * z.z()));
  Real pan = std::atan2(z.x(), z.z());
  Mat3 dR;
  Vec3 dt_c;
  geometry::exp_se3(v * dt, dR, dt_c);
  const Vec3 wtc2 = wtc + wRc * dt_c;
  tilt += v[3] * dt;
  pan += v[4] * dt / std::cos(tilt);
  const Mat3 wRc2 = test::axis_angle(Vec3(0, 1, 0), pan) * test::axis_angle(Vec3(1, 0, 0), tilt);
  Pose q;
  q.cRw = wRc2.transpose();
  q.ctw = -q.cRw * wtc2;
  return q;
}

// A free-flying 6-DOF camera: wMc <- wMc exp(dt [v, w]).
[[maybe_unused]] Pose integrate6(const Pose& p, const Vec6& v, Real dt) {
  Mat3 dR;
  Vec3 dt_c;
  geometry::exp_se3(v * dt, dR, dt_c);
  const Mat3 wRc = p.cRw.transpose();
  const Vec3 wtc = -wRc * p.ctw;
  const Mat3 wRc2 = wRc * dR;
  const Vec3 wtc2 = wtc + wRc * dt_c;
  Pose q;
  q.cRw = wRc2.transpose();
  q.ctw = -q.cRw * wtc2;
  return q;
}

class NavigatorTest : public ::testing::Test {
 protected:
  World world;
  std::vector<Pose> keys = straight_path();
  std::unique_ptr<ImagePath> path = world.make_path(keys);
  std::unique_ptr<Navigator> nav = std::make_unique<Navigator>();
  std::unique_ptr<TrackedFrame> frame = std::make_unique<TrackedFrame>();
  NavigatorParams params{};
};

TEST_F(NavigatorTest, StepBeforeLoadIsUnloadedWithZeroVelocity) {
  world.render(keys[0], *frame);
  const NavOutput out = nav->step(*frame, 0.0);
  EXPECT_EQ(out.status.state, NavState::Unloaded);
  EXPECT_EQ(out.status.fault, FaultReason::PathNotLoaded);
  EXPECT_TRUE(out.v.isZero(0));
}

TEST_F(NavigatorTest, LoadRejectsBadParametersAndPaths) {
  NavigatorParams bad = params;
  bad.lambda = std::nan("");
  EXPECT_EQ(nav->load(path.get(), bad), Status::InvalidArgument);
  bad = params;
  bad.v_max = -1;
  EXPECT_EQ(nav->load(path.get(), bad), Status::InvalidArgument);
  EXPECT_EQ(nav->load(nullptr, params), Status::InvalidArgument);
  ImagePath one = *path;
  one.image_count = 1;
  EXPECT_NE(nav->load(&one, params), Status::Ok);
  ImagePath nan_path = *path;
  nan_path.images[1].points[0].u = std::nanf("");
  EXPECT_EQ(nav->load(&nan_path, params), Status::NonFiniteInput);
  world.render(keys[0], *frame);
  EXPECT_EQ(nav->step(*frame, 0.0).status.state, NavState::Unloaded);
  EXPECT_EQ(nav->load(path.get(), params), Status::Ok);
}

// check_params names the parameter load() refuses and its rule; the defaults pass. Every real
// must be finite, then each field has its range.
TEST_F(NavigatorTest, CheckParamsNamesWhatLoadRefuses) {
  EXPECT_TRUE(check_params(params).ok());
  struct Case {
    void (*spoil)(NavigatorParams&);
    const char* field;
    const char* rule;
  };
  const Case cases[] = {
      {[](NavigatorParams& q) { q.lambda = std::nan(""); }, "lambda", "must be finite"},
      {[](NavigatorParams& q) { q.dw_max = std::numeric_limits<Real>::infinity(); }, "dw_max", "must be finite"},
      {[](NavigatorParams& q) { q.p = 1; }, "p", "must be in (0, 1)"},
      {[](NavigatorParams& q) { q.min_visible_points = 3; }, "min_visible_points", "must be in [4, kMaxPointsPerSet]"},
      {[](NavigatorParams& q) { q.min_visible_points = kMaxPointsPerSet + 1; }, "min_visible_points", "must be in"},
      {[](NavigatorParams& q) { q.satisfied_tolerance = 1; }, "satisfied_tolerance", "must be in [0, 1)"},
      {[](NavigatorParams& q) { q.selection_lookahead = kMaxPathImages; }, "selection_lookahead", "must be in"},
      {[](NavigatorParams& q) { q.final_servo = FinalServoKind::GroundRobot; }, "final_servo", "needs dof z_and_yaw"},
      {[](NavigatorParams& q) { q.robust_iterations = 1001; }, "robust_iterations", "must be in [1, 1000]"},
      {[](NavigatorParams& q) { q.track_jump_fraction = 0; }, "track_jump_fraction", "must be in (0, 1]"},
      {[](NavigatorParams& q) { q.w_max = 0; }, "w_max", "must be > 0"},
  };
  for (const Case& c : cases) {
    NavigatorParams q = params;
    c.spoil(q);
    const ParamsCheck check = check_params(q);
    ASSERT_FALSE(check.ok()) << c.field;
    EXPECT_STREQ(check.field, c.field);
    EXPECT_NE(std::string(check.rule).find(c.rule), std::string::npos) << check.rule;
    EXPECT_EQ(nav->load(path.get(), q), Status::InvalidArgument) << c.field;
  }
  params.final_servo = FinalServoKind::GroundRobot;  // valid with its dof
  params.dof = DofSelection::ZAndYaw;
  EXPECT_TRUE(check_params(params).ok());
}

TEST_F(NavigatorTest, BadInputGivesFaultAndExactlyZeroVelocity) {
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  world.render(keys[0], *frame);
  NavOutput ok = nav->step(*frame, 0.0);
  ASSERT_EQ(ok.status.fault, FaultReason::None) << to_string(ok.status.fault);

  TrackedFrame f = *frame;
  f.points[3].xp.y() = std::numeric_limits<Real>::infinity();
  NavOutput out = nav->step(f, 0.04);
  EXPECT_EQ(out.status.state, NavState::Fault);
  EXPECT_EQ(out.status.fault, FaultReason::NonFiniteInput);
  EXPECT_TRUE(out.v.isZero(0));

  f = *frame;
  f.points[2].id = f.points[5].id;  // duplicated id
  out = nav->step(f, 0.08);
  EXPECT_EQ(out.status.fault, FaultReason::BadInput);
  EXPECT_TRUE(out.v.isZero(0));

  out = nav->step(*frame, 0.08);  // time not increasing
  EXPECT_EQ(out.status.fault, FaultReason::BadInput);
  out = nav->step(*frame, std::nan(""));
  EXPECT_EQ(out.status.fault, FaultReason::NonFiniteInput);

  f = *frame;
  f.count = kMaxTrackedPoints + 1;
  out = nav->step(f, 0.12);
  EXPECT_EQ(out.status.fault, FaultReason::BadInput);
  EXPECT_TRUE(out.v.isZero(0));

  // Resuming needs resume_good_ticks (3) good ticks in a row: two at zero, the third moves.
  for (int k = 1; k <= 2; ++k) {
    out = nav->step(*frame, 0.12 + 0.04 * k);
    EXPECT_EQ(out.status.state, NavState::Fault);
    EXPECT_EQ(out.status.fault, FaultReason::Resuming);
    EXPECT_EQ(out.status.good_ticks, k);
    EXPECT_TRUE(out.v.isZero(0));
  }
  out = nav->step(*frame, 0.24);
  EXPECT_EQ(out.status.fault, FaultReason::None);
  EXPECT_EQ(out.status.state, NavState::Navigating);
  EXPECT_TRUE(out.v.allFinite());
  EXPECT_FALSE(out.v.isZero(0));
}

TEST_F(NavigatorTest, ResumeNeedsMConsecutiveGoodTicksAndABadOneRestartsTheCount) {
  params.resume_good_ticks = 4;
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  world.render(keys[0], *frame);
  Real t = 0;
  ASSERT_FALSE(nav->step(*frame, t).v.isZero(0));  // no fault yet: moves at once
  TrackedFrame bad = *frame;
  bad.points[0].xp.x() = std::nan("");
  EXPECT_EQ(nav->step(bad, t += 0.04).status.fault, FaultReason::NonFiniteInput);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(nav->step(*frame, t += 0.04).status.fault, FaultReason::Resuming);
  // A bad tick before the 4th good one: the count starts again.
  EXPECT_EQ(nav->step(bad, t += 0.04).status.fault, FaultReason::NonFiniteInput);
  for (int k = 0; k < 3; ++k) {
    const NavOutput out = nav->step(*frame, t += 0.04);
    EXPECT_EQ(out.status.fault, FaultReason::Resuming);
    EXPECT_TRUE(out.v.isZero(0));
  }
  NavOutput out = nav->step(*frame, t += 0.04);
  EXPECT_EQ(out.status.fault, FaultReason::None);
  // ... and from zero, rate-limited.
  EXPECT_LE(out.v.head<3>().norm(), params.dv_max * (1 + 1e-12));
  EXPECT_LE(out.v.tail<3>().norm(), params.dw_max * (1 + 1e-12));
  EXPECT_FALSE(out.v.isZero(0));

  params.resume_good_ticks = 1;  // 1: the first good tick moves (the rule off)
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  t = 0;
  nav->step(bad, t);
  out = nav->step(*frame, t += 0.04);
  EXPECT_EQ(out.status.fault, FaultReason::None);
  EXPECT_FALSE(out.v.isZero(0));
  params.resume_good_ticks = 0;
  EXPECT_EQ(nav->load(path.get(), params), Status::InvalidArgument);
}

// Input supervision (issue 7): a frame later than max_frame_gap_s after the previous one is
// a FrameGap fault, then the resume rule; 0 turns the check off.
TEST_F(NavigatorTest, ALateFrameIsAFrameGapFaultThenTheResumeRule) {
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  world.render(keys[0], *frame);
  TrackedFrame moved = *frame;
  for (Count k = 0; k < moved.count; ++k) moved.points[k].xp.x() += 0.01;  // not frozen
  ASSERT_FALSE(nav->step(*frame, 0.0).v.isZero(0));
  NavOutput out = nav->step(moved, 0.0 + params.max_frame_gap_s + 0.01);
  EXPECT_EQ(out.status.state, NavState::Fault);
  EXPECT_EQ(out.status.fault, FaultReason::FrameGap);
  EXPECT_TRUE(out.v.isZero(0));
  Real t = params.max_frame_gap_s + 0.01;
  for (Count k = 1; k < params.resume_good_ticks; ++k) {
    out = nav->step((k % 2) ? *frame : moved, t += 0.04);
    EXPECT_EQ(out.status.fault, FaultReason::Resuming);
  }
  out = nav->step(*frame, t += 0.04);
  EXPECT_EQ(out.status.fault, FaultReason::None);
  EXPECT_FALSE(out.v.isZero(0));
  // Exactly at the limit is not a gap; off: any gap is accepted.
  out = nav->step(moved, t += params.max_frame_gap_s);
  EXPECT_EQ(out.status.fault, FaultReason::None);
  params.max_frame_gap_s = 0;
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  nav->step(*frame, 0.0);
  EXPECT_EQ(nav->step(moved, 100.0).status.fault, FaultReason::None);
  params.max_frame_gap_s = -1;
  EXPECT_EQ(nav->load(path.get(), params), Status::InvalidArgument);
}

// A stuck source (the same frame, bit for bit, while the command moves the camera): after
// frozen_frames_to_fault such frames, FrozenInput, held while the frame stays the same (no
// pulses of motion), then the resume rule once it changes. Identical frames at rest are fine.
TEST_F(NavigatorTest, AFrozenFrameWhileMovingIsAFaultHeldUntilTheImageChanges) {
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  world.render(keys[0], *frame);
  Real t = 0;
  NavOutput out;
  // A live camera first (every frame a little different) until the command clearly moves.
  for (int k = 0; k < 10; ++k) {
    frame->points[0].xp.x() += 1e-6;
    out = nav->step(*frame, t += 0.04);
  }
  ASSERT_GT(out.v.head<3>().norm(), 0.01 * params.v_max);
  for (Count k = 1; k < params.frozen_frames_to_fault; ++k) {
    out = nav->step(*frame, t += 0.04);
    EXPECT_EQ(out.status.fault, FaultReason::None) << "frame " << k;
  }
  out = nav->step(*frame, t += 0.04);
  EXPECT_EQ(out.status.fault, FaultReason::FrozenInput);
  EXPECT_TRUE(out.v.isZero(0));
  for (int k = 0; k < 20; ++k) {  // still stuck: still stopped, never a pulse of motion
    out = nav->step(*frame, t += 0.04);
    EXPECT_EQ(out.status.fault, FaultReason::FrozenInput);
    EXPECT_TRUE(out.v.isZero(0));
  }
  TrackedFrame moved = *frame;
  moved.points[3].xp.y() += 1e-9;  // one coordinate's bits change: the source is alive
  out = nav->step(moved, t += 0.04);
  EXPECT_EQ(out.status.fault, params.resume_good_ticks > 1 ? FaultReason::Resuming : FaultReason::None);
  // The check is off with 0: the same frame forever keeps the command.
  params.frozen_frames_to_fault = 0;
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  t = 0;
  for (int k = 0; k < 50; ++k) out = nav->step(*frame, t += 0.04);
  EXPECT_EQ(out.status.fault, FaultReason::None);
  EXPECT_FALSE(out.v.isZero(0));
}

// Track continuity: every point under the next point's id (a tracker that re-associated its
// ids: plausible pixels, all wrong) is a TrackJump fault at the first such frame. The last
// good frame stays the reference and the stopped robot does not widen the allowance, so the
// same wrong ids hold the fault however long they last (a gap included); when the ids come
// back, the resume rule. A few points off (outliers) is not this fault. A moving command
// widens the allowance by max_image_speed_px_s for the time it was sent (a frame after a gap
// while moving may have moved far); with max_track_jump_px 0 the check is off.
TEST_F(NavigatorTest, TrackedPointsThatJumpAreAFaultHeldUntilTheyComeBack) {
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  world.render(keys[0], *frame);
  ASSERT_GE(frame->count, 16);
  Real t = 0;
  NavOutput out;
  for (int k = 0; k < 5; ++k) {
    frame->points[0].xp.x() += 1e-6;  // a live camera: never frozen
    out = nav->step(*frame, t += 0.04);
  }
  ASSERT_EQ(out.status.fault, FaultReason::None);
  ASSERT_FALSE(out.v.isZero(0));
  const Count set = out.status.interest_set;
  TrackedFrame shifted = *frame;
  for (Count k = 0; k < frame->count; ++k) shifted.points[k].id = frame->points[(k + 1) % frame->count].id;
  // A dropout first (3 points: too few for a verdict, and so not the reference either): the
  // shifted frame after it is still judged against the full frame before it.
  TrackedFrame dropout = *frame;
  dropout.count = 3;
  EXPECT_NE(nav->step(dropout, t += 0.04).status.fault, FaultReason::TrackJump);
  for (int k = 0; k < 50; ++k) {
    shifted.points[0].xp.x() += 1e-6;
    out = nav->step(shifted, t += (k == 20 ? 2.0 : 0.04));  // a 2 s gap at rest: still judged
    if (k == 20) {
      EXPECT_EQ(out.status.fault, FaultReason::FrameGap);
      continue;
    }
    EXPECT_EQ(out.status.fault, FaultReason::TrackJump) << "frame " << k;
    EXPECT_TRUE(out.v.isZero(0));
    EXPECT_EQ(out.status.interest_set, set);
  }
  for (Count k = 1; k < params.resume_good_ticks; ++k) {
    frame->points[0].xp.x() += 1e-6;
    EXPECT_EQ(nav->step(*frame, t += 0.04).status.fault, FaultReason::Resuming);
  }
  frame->points[0].xp.x() += 1e-6;
  out = nav->step(*frame, t += 0.04);
  EXPECT_EQ(out.status.fault, FaultReason::None);
  EXPECT_FALSE(out.v.isZero(0));

  // Coordinates beyond float's range (finite: valid input) in the reference: one such point
  // among many is no jump, and nothing non-finite comes out.
  TrackedFrame huge = *frame;
  huge.points[1].xp = Vec2(1e300, -std::numeric_limits<Real>::max());
  const NavOutput h = nav->step(huge, t += 0.04);
  EXPECT_TRUE(h.v.allFinite());
  EXPECT_NE(h.status.fault, FaultReason::TrackJump);  // one point of many
  frame->points[0].xp.x() += 1e-6;
  nav->step(*frame, t += 0.04);

  // Outliers: 3 points 200 px away are RANSAC's business, not a jump of the tracks.
  TrackedFrame few = *frame;
  for (Count k = 0; k < 3; ++k) few.points[k].xp.x() += 200;
  EXPECT_NE(nav->step(few, t += 0.04).status.fault, FaultReason::TrackJump);

  // Every point 100 px away, 2 s after a moving command (a gap): within the allowance
  // (30 + 400 px/s * 2 s), so FrameGap and then the resume rule, not a jump. At rest the same
  // displacement is a jump.
  frame->points[0].xp.x() += 1e-6;
  out = nav->step(*frame, t += 0.04);
  ASSERT_FALSE(out.v.isZero(0));
  TrackedFrame far = *frame;
  for (Count k = 0; k < far.count; ++k) far.points[k].xp.x() += 100;
  EXPECT_EQ(nav->step(far, t += 2.0).status.fault, FaultReason::FrameGap);
  far.points[0].xp.x() += 1e-6;
  EXPECT_EQ(nav->step(far, t += 0.04).status.fault, FaultReason::Resuming);
  TrackedFrame back = *frame;  // 100 px back while the command is zero (resuming)
  EXPECT_EQ(nav->step(back, t += 0.04).status.fault, FaultReason::TrackJump);

  // Off: the shifted ids are not judged by this check (what the geometry makes of them is
  // another matter).
  params.max_track_jump_px = 0;
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  t = 0;
  nav->step(*frame, t += 0.04);
  EXPECT_NE(nav->step(shifted, t += 0.04).status.fault, FaultReason::TrackJump);
  for (const auto& bad : {std::make_pair(-1.0, 0), std::make_pair(-1.0, 1), std::make_pair(0.0, 2),
                          std::make_pair(1.5, 2), std::make_pair(std::nan(""), 0)}) {
    NavigatorParams q{};
    Real* field[] = {&q.max_track_jump_px, &q.max_image_speed_px_s, &q.track_jump_fraction};
    *field[bad.second] = bad.first;
    EXPECT_EQ(nav->load(path.get(), q), Status::InvalidArgument) << bad.second << " = " << bad.first;
  }
}

// The operator's re-arm: a held TrackJump (the robot moved by hand while stopped) and a
// latched SetLost are lifted in place (the interest set kept, not M_0 as after a re-load); the
// motion resumes by the resume rule and the loop converges from where the robot was put.
TEST_F(NavigatorTest, RearmLiftsAHeldTrackJumpOrALatchedSetLostInPlace) {
  EXPECT_EQ(nav->rearm(), Status::InvalidArgument);  // unloaded
  params.lost_ticks_to_fault = 3;
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  EXPECT_EQ(nav->rearm(), Status::InvalidArgument);  // nothing held
  Pose pose = keys[0];
  Real t = 0;
  NavOutput out;
  auto tick = [&](const Pose& p) {
    world.render(p, *frame);
    out = nav->step(*frame, t += 0.04);
    return out;
  };
  for (int k = 0; k < 3000 && out.status.interest_set < 1; ++k) pose = integrate(pose, tick(pose).v, 0.04);
  ASSERT_EQ(out.status.interest_set, 1);
  ASSERT_FALSE(out.v.isZero(0));
  // Bumped: 0.2 rad of yaw, ~160 px of image motion, far beyond one tick's allowance.
  const Mat3 wRc = pose.cRw.transpose();
  const Vec3 C = -wRc * pose.ctw;
  Pose bumped = pose;
  bumped.cRw = (wRc * test::axis_angle(Vec3(0, 1, 0), 0.2)).transpose();
  bumped.ctw = -bumped.cRw * C;
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(tick(bumped).status.fault, FaultReason::TrackJump) << "frame " << k;  // held
    EXPECT_TRUE(out.v.isZero(0));
  }
  EXPECT_EQ(nav->rearm(), Status::Ok);
  EXPECT_EQ(nav->last_output().status.fault, FaultReason::TrackJump);  // not a tick
  EXPECT_TRUE(nav->last_output().v.isZero(0));
  for (Count k = 1; k < params.resume_good_ticks; ++k)
    EXPECT_EQ(tick(bumped).status.fault, FaultReason::Resuming) << "tick " << k;
  EXPECT_EQ(tick(bumped).status.fault, FaultReason::None);
  EXPECT_GE(out.status.interest_set, 1);  // in place, not back at M_0
  EXPECT_EQ(nav->rearm(), Status::InvalidArgument);  // nothing held any more
  pose = bumped;
  for (int k = 0; k < 20; ++k) pose = integrate(pose, tick(pose).v, 0.04);
  ASSERT_EQ(out.status.fault, FaultReason::None);
  const Count set = out.status.interest_set;

  // Lost: lost_ticks_to_fault empty frames latch SetLost; the view coming back does not lift it.
  TrackedFrame empty;
  for (int k = 0; k < 3; ++k) nav->step(empty, t += 0.04);
  ASSERT_EQ(nav->status().fault, FaultReason::SetLost);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(tick(pose).status.fault, FaultReason::SetLost);
  EXPECT_EQ(nav->rearm(), Status::Ok);
  for (Count k = 1; k < params.resume_good_ticks; ++k) EXPECT_EQ(tick(pose).status.fault, FaultReason::Resuming);
  EXPECT_EQ(tick(pose).status.fault, FaultReason::None);
  EXPECT_EQ(out.status.interest_set, set);
  // Re-armed, a lost set latches again after lost_ticks_to_fault ticks, not at once.
  EXPECT_EQ(nav->step(empty, t += 0.04).status.fault, FaultReason::TooFewPoints);
  pose = integrate(pose, tick(pose).v, 0.04);

  for (int k = 0; k < 4000 && out.status.state != NavState::Converged; ++k) {
    ASSERT_TRUE(out.status.state != NavState::Fault || out.status.fault == FaultReason::Resuming)
        << to_string(out.status.fault) << " at " << k;
    pose = integrate(pose, tick(pose).v, 0.04);
  }
  ASSERT_EQ(out.status.state, NavState::Converged);
  const Pose& goal = keys.back();
  EXPECT_LT((pose.cRw.transpose() * pose.ctw - goal.cRw.transpose() * goal.ctw).norm(), 1e-3);
  EXPECT_EQ(nav->rearm(), Status::InvalidArgument);  // converged: the motion is over
}

// Faults found outside the navigator (the executive's overrun streak, the HAL's input
// watchdog): the safe state at once, the resume rule after; other reasons are refused.
TEST_F(NavigatorTest, ReportedFaultsStopAtOnceAndResumeByTheRule) {
  EXPECT_EQ(nav->report_fault(FaultReason::Watchdog), Status::Ok);  // unloaded: nothing to stop
  EXPECT_EQ(nav->status().state, NavState::Unloaded);
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  world.render(keys[0], *frame);
  Real t = 0;
  ASSERT_FALSE(nav->step(*frame, t).v.isZero(0));
  const std::uint32_t tick = nav->status().tick;
  EXPECT_EQ(nav->report_fault(FaultReason::TooFewPoints), Status::InvalidArgument);
  EXPECT_EQ(nav->status().fault, FaultReason::None);
  for (FaultReason r : {FaultReason::OverrunStreak, FaultReason::Watchdog}) {
    EXPECT_EQ(nav->report_fault(r), Status::Ok);
    EXPECT_EQ(nav->last_output().status.state, NavState::Fault);
    EXPECT_EQ(nav->last_output().status.fault, r);
    EXPECT_TRUE(nav->last_output().v.isZero(0));
    EXPECT_EQ(nav->status().tick, tick);  // not a tick
  }
  TrackedFrame moved = *frame;
  for (Count k = 1; k < params.resume_good_ticks; ++k) {
    moved.points[0].xp.x() += 0.01;
    EXPECT_EQ(nav->step(moved, t += 0.04).status.fault, FaultReason::Resuming);
  }
  moved.points[0].xp.x() += 0.01;
  const NavOutput out = nav->step(moved, t += 0.04);
  EXPECT_EQ(out.status.fault, FaultReason::None);
  EXPECT_LE(out.v.head<3>().norm(), params.dv_max * (1 + 1e-12));  // from zero, rate-limited
}

// Property test (issue 7): 100 000 random and degenerate frames -- 0-3 points, duplicated ids
// and coordinates, collinear points, NaN, Inf, denormals, huge values, bad counts and times,
// and perturbed real views -- through one navigator: the velocity is always finite, exactly
// zero whenever the status is not ok, within v_max / w_max, and it never grows faster than
// dv_max / dw_max a tick (it may drop to zero at once: the safe state).
TEST_F(NavigatorTest, PropertiesHoldOnAHundredThousandRandomAndDegenerateFrames) {
  // Every frame is a view from a random pose: to the track continuity check each one jumps
  // (TrackedPointsThatJumpAreAFaultHeldUntilTheyComeBack tests it); off, so that the good
  // frames move the camera and the properties are tested on moving commands too.
  params.max_track_jump_px = 0;
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<Real> unit(0, 1);
  auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<std::uint64_t>(n)); };
  const Real special[] = {std::nan(""), std::numeric_limits<Real>::infinity(),
                          -std::numeric_limits<Real>::infinity(), std::numeric_limits<Real>::denorm_min(),
                          std::numeric_limits<Real>::max(), -std::numeric_limits<Real>::max(), 1e300, -1e-300, 0.0};
  auto f = std::make_unique<TrackedFrame>();
  Real t = 0;
  Vec6 v_prev = Vec6::Zero();
  int cases[8] = {0}, nonzero = 0, faults = 0;
  constexpr int kFrames = 100000;
  for (int k = 0; k < kFrames; ++k) {
    const int kind = pick(8);
    ++cases[kind];
    // A real view near the path, the base of most cases.
    const Pose pose = camera_at(Vec3(0.3 * (unit(rng) - 0.5), 0.2 * (unit(rng) - 0.5), 1.7 * unit(rng)),
                                0.3 * (unit(rng) - 0.5));
    world.render(pose, *f);
    switch (kind) {
      case 0: f->count = pick(4); break;                            // 0-3 points
      case 1:                                                       // duplicated ids or pixels
        if (f->count > 1) {
          const int a = pick(f->count), b = pick(f->count);
          if (pick(2)) f->points[a].id = f->points[b].id; else f->points[a].xp = f->points[b].xp;
        }
        break;
      case 2:                                                       // collinear pixels
        for (Count m = 0; m < f->count; ++m) f->points[m].xp = Vec2(20.0 + 6.0 * m, 100.0 + 3.0 * m);
        break;
      case 3:                                                       // a special value somewhere
        if (f->count > 0) f->points[pick(f->count)].xp[pick(2)] = special[pick(9)];
        break;
      case 4:                                                       // pixel noise up to 20 px
        for (Count m = 0; m < f->count; ++m) f->points[m].xp += Vec2(40 * (unit(rng) - 0.5), 40 * (unit(rng) - 0.5));
        break;
      case 5:                                                       // bad count or id
        if (pick(2)) f->count = pick(2) ? -1 - pick(5) : kMaxTrackedPoints + 1 + pick(5);
        else if (f->count > 0) f->points[pick(f->count)].id = -1 - pick(3);
        break;
      case 6: break;                                                // the plain view
      case 7:                                                       // all points on one spot
        for (Count m = 0; m < f->count; ++m) f->points[m].xp = Vec2(320, 240);
        break;
    }
    // Time: mostly forward; sometimes repeated, backwards or not finite.
    const int tk = pick(50);
    const Real tick_t = tk == 0 ? t : tk == 1 ? t - 1 : tk == 2 ? special[pick(3)] : (t += 0.04);
    const NavOutput out = nav->step(*f, tick_t);
    ASSERT_TRUE(out.v.allFinite()) << "frame " << k << " kind " << kind;
    const bool ok = out.status.fault == FaultReason::None &&
                    (out.status.state == NavState::Navigating || out.status.state == NavState::FinalServo);
    if (!ok) {
      ASSERT_TRUE(out.v.isZero(0)) << "frame " << k << ": " << to_string(out.status.fault);
      ++faults;
    } else if (!out.v.isZero(0)) {
      ++nonzero;
    }
    ASSERT_LE(out.v.head<3>().norm(), params.v_max * (1 + 1e-12)) << "frame " << k;
    ASSERT_LE(out.v.tail<3>().norm(), params.w_max * (1 + 1e-12)) << "frame " << k;
    if (!out.v.isZero(0)) {
      ASSERT_LE((out.v.head<3>() - v_prev.head<3>()).norm(), params.dv_max * (1 + 1e-9)) << "frame " << k;
      ASSERT_LE((out.v.tail<3>() - v_prev.tail<3>()).norm(), params.dw_max * (1 + 1e-9)) << "frame " << k;
    }
    v_prev = out.v;
    // A latched SetLost or a convergence ends the navigation: load again to keep testing.
    if (out.status.fault == FaultReason::SetLost || out.status.state == NavState::Converged) {
      ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
      v_prev = Vec6::Zero();
    }
  }
  std::printf("property test: %d frames, %d with a fault status (zero velocity), %d moving\n", kFrames, faults,
              nonzero);
  for (int c = 0; c < 8; ++c) EXPECT_GT(cases[c], kFrames / 10);
  EXPECT_GT(nonzero, kFrames / 50);  // the good frames did move the camera: not a vacuous test
  EXPECT_GT(faults, kFrames / 5);
}

TEST_F(NavigatorTest, EmptyFrameIsLostThenLatchedSetLost) {
  params.lost_ticks_to_fault = 3;
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  TrackedFrame empty;
  NavOutput out;
  for (int k = 0; k < 2; ++k) {
    out = nav->step(empty, 0.04 * k);
    EXPECT_EQ(out.status.fault, FaultReason::TooFewPoints);
    EXPECT_TRUE(out.v.isZero(0));
  }
  out = nav->step(empty, 0.08);
  EXPECT_EQ(out.status.fault, FaultReason::SetLost);
  world.render(keys[0], *frame);
  out = nav->step(*frame, 0.12);  // latched until a new load()
  EXPECT_EQ(out.status.fault, FaultReason::SetLost);
  EXPECT_TRUE(out.v.isZero(0));
}

// Runs the closed loop from `start`; returns the final pose and the number of ticks.
struct RunResult {
  Pose pose;
  int ticks = 0;
  NavStatus status;
  std::vector<Vec6> velocities;
  Count max_transferred = 0;
};

RunResult run_loop(const World& world, const ImagePath& path, const NavigatorParams& params,
                   Pose pose, int max_ticks, const std::vector<bool>* hidden = nullptr) {
  Navigator nav;
  EXPECT_EQ(nav.load(&path, params), Status::Ok);
  auto frame = std::make_unique<TrackedFrame>();
  RunResult r;
  const Real dt = 0.04;
  for (int k = 0; k < max_ticks; ++k) {
    world.render(pose, *frame, hidden);
    const NavOutput out = nav.step(*frame, dt * k);
    r.status = out.status;
    r.velocities.push_back(out.v);
    r.max_transferred = std::max(r.max_transferred, out.status.transferred_count);
    r.ticks = k + 1;
    if (out.status.state == NavState::Converged || out.status.state == NavState::Fault) break;
    pose = integrate(pose, out.v, dt);
  }
  r.pose = pose;
  return r;
}

TEST_F(NavigatorTest, ClosedLoopReachesTheLastImage) {
  const RunResult r = run_loop(world, *path, params, keys[0], 3000);
  ASSERT_EQ(r.status.state, NavState::Converged)
      << "state " << to_string(r.status.state) << " fault " << to_string(r.status.fault)
      << " set " << r.status.interest_set << " after " << r.ticks << " ticks";
  const Pose& goal = keys.back();
  const Real t_err = (r.pose.cRw.transpose() * r.pose.ctw - goal.cRw.transpose() * goal.ctw).norm();
  Vec3 tu;
  ASSERT_EQ(geometry::theta_u_from_rotation(r.pose.cRw * goal.cRw.transpose(), tu), Status::Ok);
  std::printf("closed loop: %d ticks, final error %.3g m, %.3g deg\n", r.ticks, t_err,
              tu.norm() * 180 / M_PI);
  EXPECT_LT(t_err, 1e-3);
  EXPECT_LT(tu.norm() * 180 / M_PI, 0.1);
  for (const Vec6& v : r.velocities) {
    ASSERT_TRUE(v.allFinite());
    EXPECT_LE(v.head<3>().norm(), params.v_max + 1e-12);
    EXPECT_LE(v.tail<3>().norm(), params.w_max + 1e-12);
    EXPECT_EQ(v[5], 0.0);  // 5 DOF: no rotation about the optical axis
  }
}

TEST_F(NavigatorTest, OccludedPointsAreTransferredAndTheLoopStillConverges) {
  std::vector<bool> hidden(world.points.size(), false);
  for (size_t k = 0; k < hidden.size(); k += 4) hidden[k] = true;  // a quarter never tracked
  const RunResult r = run_loop(world, *path, params, keys[0], 3000, &hidden);
  EXPECT_GT(r.max_transferred, 0);
  EXPECT_EQ(r.status.state, NavState::Converged) << to_string(r.status.fault);
}

// The paper's step 2 for the tracker: the points it does not follow, predicted in view.
TEST_F(NavigatorTest, PredictionsAreTheUntrackedPointsInViewWhereTheyTrulyAre) {
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  EXPECT_EQ(nav->predictions().count, 0);
  std::vector<bool> hidden(world.points.size(), false);
  for (size_t k = 0; k < hidden.size(); k += 4) hidden[k] = true;  // a quarter never tracked
  const Pose pose = keys[0];
  world.render(pose, *frame, &hidden);
  NavOutput out = nav->step(*frame, 0);
  ASSERT_NE(out.status.state, NavState::Fault) << to_string(out.status.fault);
  const Predictions p = nav->predictions();
  ASSERT_GT(p.count, 0);
  EXPECT_EQ(p.dropped, 0);
  const auto truth = [&](PointId id, Vec2& xp) {
    Vec2 xn;
    if (!test::project(pose, world.points[static_cast<size_t>(id)], xn)) return false;
    xp = world.K.to_pixel(xn);
    return true;
  };
  for (Count q = 0; q < p.count; ++q) {
    const PredictedPoint& pp = p.points[q];
    ASSERT_GE(pp.id, 0);
    EXPECT_TRUE(hidden[static_cast<size_t>(pp.id)]) << "point " << pp.id << " is tracked";
    for (Count r = 0; r < q; ++r) EXPECT_NE(p.points[r].id, pp.id);  // each id once
    Vec2 xp;
    ASSERT_TRUE(truth(pp.id, xp));
    EXPECT_TRUE(pp.parallax);
    EXPECT_NEAR(pp.u, xp.x(), 0.01) << pp.id;  // noise-free: the transfer with parallax is exact
    EXPECT_NEAR(pp.v, xp.y(), 0.01) << pp.id;
    EXPECT_GE(pp.u, 0);
    EXPECT_LE(pp.u, world.width);
    EXPECT_GE(pp.set, out.status.interest_set);
  }
  // Every hidden point of the interest set truly inside the image is among them.
  const PointSet& set = path->sets[out.status.interest_set];
  Count expected = 0;
  for (Count k = 0; k < set.count; ++k) {
    Vec2 xp;
    const PointId id = set.ids[k];
    if (!hidden[static_cast<size_t>(id)] || !truth(id, xp)) continue;
    if (xp.x() < 1 || xp.x() > world.width - 1 || xp.y() < 1 || xp.y() > world.height - 1) continue;
    ++expected;
    bool found = false;
    for (Count q = 0; q < p.count; ++q) found = found || p.points[q].id == id;
    EXPECT_TRUE(found) << "point " << id << " of M_" << out.status.interest_set;
  }
  EXPECT_GT(expected, 0);

  // Every point in view tracked: nothing to predict.
  world.render(pose, *frame);
  out = nav->step(*frame, 0.04);
  ASSERT_NE(out.status.state, NavState::Fault);
  EXPECT_EQ(nav->predictions().count, 0);
  // A fault: no geometry to trust, no predictions.
  world.render(pose, *frame, &hidden);
  (void)nav->step(*frame, 0.08);
  EXPECT_GT(nav->predictions().count, 0);
  frame->points[0].xp.x() = std::numeric_limits<Real>::quiet_NaN();
  out = nav->step(*frame, 0.12);
  EXPECT_EQ(out.status.fault, FaultReason::NonFiniteInput);
  EXPECT_EQ(nav->predictions().count, 0);
  world.render(pose, *frame, &hidden);
  (void)nav->step(*frame, 0.16);
  EXPECT_GT(nav->predictions().count, 0);
  EXPECT_EQ(nav->report_fault(FaultReason::Watchdog), Status::Ok);
  EXPECT_EQ(nav->predictions().count, 0);
}

// The planar fallback (fewer than 8 tracked correspondences): its homography is exact only on
// the plane of the tracked points, so a point the key images place off that plane is not
// transferred (it used to be, 10-140 px off, and counted in view by the selection).
TEST_F(NavigatorTest, ThePlanarFallbackTransfersOnlyThePointsOnItsPlane) {
  const auto truth = [&](const Pose& pose, PointId id, Vec2& xp) {
    Vec2 xn;
    if (!test::project(pose, world.points[static_cast<size_t>(id)], xn)) return false;
    xp = world.K.to_pixel(xn);
    return true;
  };
  const auto is_floor = [](PointId id) { return id % 3 == 2; };  // corner_scene's order
  // Only 6 floor points tracked: every set's view is planar (6 < 8 correspondences).
  std::vector<bool> hidden(world.points.size(), true);
  int shown = 0;
  for (size_t k = 2; k < hidden.size() && shown < 6; k += 6, ++shown) hidden[k] = false;
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  const Pose pose = camera_at(Vec3(0.05, 0, 0.3), 0.02);  // between psi_0 and psi_1
  world.render(pose, *frame, &hidden);
  ASSERT_EQ(frame->count, 6);
  const NavOutput out = nav->step(*frame, 0);
  ASSERT_NE(out.status.state, NavState::Fault) << to_string(out.status.fault);
  const Predictions p = nav->predictions();
  Count floor_predicted = 0;
  for (Count q = 0; q < p.count; ++q) {
    const PredictedPoint& pp = p.points[q];
    EXPECT_FALSE(pp.parallax) << pp.id;
    EXPECT_TRUE(is_floor(pp.id)) << "point " << pp.id << " is off the floor's plane";
    Vec2 xp;
    ASSERT_TRUE(truth(pose, pp.id, xp));
    EXPECT_NEAR(pp.u, xp.x(), 0.01) << pp.id;  // on the plane: exact
    EXPECT_NEAR(pp.v, xp.y(), 0.01) << pp.id;
    floor_predicted += is_floor(pp.id) ? 1 : 0;
  }
  EXPECT_GT(floor_predicted, 0);
  // The transferred count is the floor's untracked points in the interest set, no more.
  const PointSet& set = path->sets[out.status.interest_set];
  Count floor_untracked = 0;
  for (Count k = 0; k < set.count; ++k)
    floor_untracked += is_floor(set.ids[k]) && hidden[static_cast<size_t>(set.ids[k])] ? 1 : 0;
  EXPECT_EQ(out.status.transferred_count, floor_untracked);
  EXPECT_GT(floor_untracked, 0);

  // The back wall never tracked: M_2's 6 correspondences from psi_3 are too few for the
  // parallax. Its fallback no longer places the set's off-plane points in view, so the
  // selection does not jump to it: every prediction is where the point truly is.
  Navigator nav2;
  ASSERT_EQ(nav2.load(path.get(), params), Status::Ok);
  std::vector<bool> back_wall(world.points.size(), false);
  for (size_t k = 0; k < back_wall.size(); k += 3) back_wall[k] = true;
  world.render(keys[0], *frame, &back_wall);
  const NavOutput out2 = nav2.step(*frame, 0);
  ASSERT_NE(out2.status.state, NavState::Fault) << to_string(out2.status.fault);
  EXPECT_EQ(out2.status.interest_set, 0);  // M_2 was taken at this tick, on 10-140 px errors
  const Predictions q2 = nav2.predictions();
  ASSERT_GT(q2.count, 0);
  for (Count q = 0; q < q2.count; ++q) {
    Vec2 xp;
    ASSERT_TRUE(truth(keys[0], q2.points[q].id, xp));
    EXPECT_LT((Vec2(q2.points[q].u, q2.points[q].v) - xp).norm(), 0.01) << q2.points[q].id;
  }
}

// The planar fallback's own homography must fit the correspondences it was fitted on. Seven
// points tracked (fewer than 8: no parallax), five on the floor and two on the left wall,
// seen after a translation, and kept (RANSAC off here; with it on, a set of F's inliers too
// small for the parallax is the same case): no homography fits them, and the motion
// estimated from one (the rotation the law servoes) would be wrong. No geometry: a lost tick
// (TooFewPoints) at zero velocity, SetLost after lost_ticks_to_fault of them; the floor points
// alone (coplanar) are fine.
TEST_F(NavigatorTest, ThePlanarFallbackNeedsAHomographyThatFitsItsCorrespondences) {
  params.reject_outliers = false;
  const Pose pose = camera_at(Vec3(-0.1, 0.05, -0.2), -0.03);  // behind psi_0: 0.8 m from psi_1
  for (const bool with_wall : {false, true}) {
    std::vector<bool> hidden(world.points.size(), true);
    const int floor_points = with_wall ? 5 : 6;
    for (int q = 0; q < floor_points; ++q) hidden[static_cast<size_t>(2 + 6 * q)] = false;  // floor
    if (with_wall) hidden[13] = hidden[19] = false;  // left wall (corner_scene's order)
    Navigator n;
    ASSERT_EQ(n.load(path.get(), params), Status::Ok);
    world.render(pose, *frame, &hidden);
    ASSERT_EQ(frame->count, 7 - (with_wall ? 0 : 1));
    const NavOutput out = n.step(*frame, 0);
    if (with_wall) {
      EXPECT_EQ(out.status.state, NavState::Fault);
      EXPECT_EQ(out.status.fault, FaultReason::TooFewPoints) << to_string(out.status.fault);
      EXPECT_TRUE(out.v.isZero(0));
      EXPECT_EQ(out.status.transferred_count, 0);
      // As good as lost: a streak of such views latches SetLost (a re-plan's cue).
      NavOutput later = out;
      for (Count k = 1; k < params.lost_ticks_to_fault; ++k) later = n.step(*frame, 0.04 * k);
      EXPECT_EQ(later.status.fault, FaultReason::SetLost) << to_string(later.status.fault);
      EXPECT_TRUE(later.v.isZero(0));
    } else {
      EXPECT_EQ(out.status.state, NavState::Navigating) << to_string(out.status.fault);
      EXPECT_GT(out.status.transferred_count, 0);
    }
  }
}

TEST_F(NavigatorTest, WithoutLookaheadTheQualitativeLawWalksEverySet) {
  params.selection_lookahead = 0;  // advance only when M_i is satisfied (METHOD.md 6.3)
  Navigator n;
  ASSERT_EQ(n.load(path.get(), params), Status::Ok);
  Pose pose = keys[0];
  int navigating = 0;
  Count last_set = 0;
  NavOutput out;
  for (int k = 0; k < 4000; ++k) {
    world.render(pose, *frame);
    out = n.step(*frame, 0.04 * k);
    ASSERT_NE(out.status.state, NavState::Fault) << to_string(out.status.fault) << " at " << k;
    if (out.status.state == NavState::Navigating) ++navigating;
    EXPECT_GE(out.status.interest_set, last_set);  // never backwards
    EXPECT_LE(out.status.interest_set, last_set + 1);
    last_set = out.status.interest_set;
    if (out.status.state == NavState::Converged) break;
    pose = integrate(pose, out.v, 0.04);
  }
  EXPECT_EQ(out.status.state, NavState::Converged);
  EXPECT_GT(navigating, 10);
  EXPECT_EQ(last_set, path->set_count() - 1);
}

TEST_F(NavigatorTest, SameInputsGiveBitIdenticalOutputs) {
  const RunResult a = run_loop(world, *path, params, keys[0], 400);
  const RunResult b = run_loop(world, *path, params, keys[0], 400);
  ASSERT_EQ(a.velocities.size(), b.velocities.size());
  for (size_t k = 0; k < a.velocities.size(); ++k)
    for (int c = 0; c < 6; ++c)
      ASSERT_EQ(std::memcmp(&a.velocities[k][c], &b.velocities[k][c], sizeof(Real)), 0) << k;
}

// The navigator caches what the key images give per set (point indices, pSn, the betas of
// eq. 3, sticky reference points): load() of another path must forget all of it. A navigator
// that first ran on another path then gives bit for bit what a fresh one gives.
TEST_F(NavigatorTest, ReloadingForgetsWhatTheLastPathCached) {
  const std::vector<Pose> other_keys = {camera_at(Vec3(0.05, 0, 0)), camera_at(Vec3(-0.1, 0.02, 0.5), -0.05),
                                        camera_at(Vec3(-0.15, 0.0, 1.1), -0.1), camera_at(Vec3(-0.2, 0.0, 1.6), -0.1)};
  const std::unique_ptr<ImagePath> other = world.make_path(other_keys);
  ASSERT_EQ(nav->load(other.get(), params), Status::Ok);
  Pose pose = other_keys[0];
  int navigating = 0;
  for (int k = 0; k < 100; ++k) {
    world.render(pose, *frame);
    const NavOutput out = nav->step(*frame, 0.04 * k);
    navigating += out.status.state == NavState::Navigating ? 1 : 0;
    pose = integrate(pose, out.v, 0.04);
  }
  ASSERT_GT(navigating, 50);
  const RunResult fresh = run_loop(world, *path, params, keys[0], 300);
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  pose = keys[0];
  for (size_t k = 0; k < fresh.velocities.size(); ++k) {
    world.render(pose, *frame);
    const NavOutput out = nav->step(*frame, 0.04 * static_cast<Real>(k));
    for (int c = 0; c < 6; ++c)
      ASSERT_EQ(std::memcmp(&out.v[c], &fresh.velocities[k][c], sizeof(Real)), 0) << "tick " << k;
    pose = integrate(pose, out.v, 0.04);
  }
}

// Point ids are labels: relabelling every point (in the path and in the frames alike) must not
// change a single bit of the run. The labellings stress the navigator's id table: multiples
// of 4096 all hash to one slot of a table of <= 4096 slots (one long probe chain), ids
// counting down from INT32_MAX, and the default 0, 1, 2, ...
TEST_F(NavigatorTest, RelabelledIdsGiveBitIdenticalRuns) {
  const RunResult ref = run_loop(world, *path, params, keys[0], 400);
  ASSERT_GT(ref.ticks, 100);
  const std::int64_t labellings[][2] = {{0, 4096}, {2147483647, -1}, {1000003, 7}};
  for (const auto& lab : labellings) {
    World w = world;
    w.id_base = lab[0];
    w.id_step = lab[1];
    const std::unique_ptr<ImagePath> p = w.make_path(keys);
    const RunResult r = run_loop(w, *p, params, keys[0], 400);
    ASSERT_EQ(r.ticks, ref.ticks) << "ids " << lab[0] << " + " << lab[1] << " k";
    EXPECT_EQ(r.status.state, ref.status.state);
    for (size_t k = 0; k < ref.velocities.size(); ++k)
      for (int c = 0; c < 6; ++c)
        ASSERT_EQ(std::memcmp(&r.velocities[k][c], &ref.velocities[k][c], sizeof(Real)), 0)
            << "ids " << lab[0] << " + " << lab[1] << " k, tick " << k;
  }
}

// A navigator is a plain value: a copy taken mid-run continues exactly as the original would
// (every cache, sticky reference and filter state is in the object; nothing points into it).
// vmnav-bench-replay relies on it (each recorded tick stepped from a restored copy), and so
// can a board that checkpoints the state. Checked bit for bit over set changes and the final
// servo, against the same navigator run on without the copy.
TEST_F(NavigatorTest, ACopyTakenMidRunContinuesBitForBit) {
  ASSERT_EQ(nav->load(path.get(), params), Status::Ok);
  const auto copy = std::make_unique<Navigator>();
  std::vector<Pose> poses;
  std::vector<NavOutput> outs;
  Pose pose = keys[0];
  int set_changes_after_copy = 0;
  int final_servo_ticks = 0;
  constexpr int kCopyAt = 40;
  for (int k = 0; k < 400; ++k) {
    if (k == kCopyAt) *copy = *nav;
    world.render(pose, *frame);
    const NavOutput out = nav->step(*frame, 0.04 * k);
    poses.push_back(pose);
    outs.push_back(out);
    if (k >= kCopyAt && out.status.set_changed) ++set_changes_after_copy;
    if (out.status.state == NavState::FinalServo) ++final_servo_ticks;
    pose = integrate(pose, out.v, 0.04);
  }
  ASSERT_GE(set_changes_after_copy, 1) << "the copy must be exercised across a set change";
  ASSERT_GT(final_servo_ticks, 0) << "and in the final servo";
  *nav = Navigator{};  // the original's state gone: only the copy carries it on
  for (int k = kCopyAt; k < 400; ++k) {
    world.render(poses[static_cast<size_t>(k)], *frame);
    const NavOutput out = copy->step(*frame, 0.04 * k);
    const NavOutput& ref = outs[static_cast<size_t>(k)];
    ASSERT_EQ(out.status.state, ref.status.state) << "tick " << k;
    ASSERT_EQ(out.status.interest_set, ref.status.interest_set) << "tick " << k;
    for (int c = 0; c < 6; ++c)
      ASSERT_EQ(std::memcmp(&out.v[c], &ref.v[c], sizeof(Real)), 0) << "tick " << k;
  }
}

// key_slot looks a set's ids up with PathImage::find_from (the search starts after the last
// hit): it must find what find() finds for every id and every hint, ids in any order, absent
// ids and hints out of range included.
TEST(PathImageTest, FindFromFindsWhatFindFindsFromAnyHint) {
  auto image = std::make_unique<PathImage>();
  std::mt19937 rng(17);
  for (const Count count : {0, 1, 2, 7, 64, kMaxPointsPerImage}) {
    image->count = count;
    std::vector<PointId> ids(static_cast<size_t>(count));
    for (Count k = 0; k < count; ++k) ids[static_cast<size_t>(k)] = 3 * k + 1;  // 0, 2 mod 3: absent
    std::shuffle(ids.begin(), ids.end(), rng);
    for (Count k = 0; k < count; ++k) image->points[k].id = ids[static_cast<size_t>(k)];
    for (PointId id = -1; id < 3 * count + 3; ++id)
      for (const Count hint : {-5, -1, 0, 1, count / 2, count - 1, count, count + 9}) {
        ASSERT_EQ(image->find_from(id, hint), image->find(id)) << "count " << count << " id " << id << " hint " << hint;
      }
  }
}

}  // namespace
}  // namespace vmnav
