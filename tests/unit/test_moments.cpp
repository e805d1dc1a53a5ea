// Centered moments, area (eq. 8), normalized area (eq. 9), eps_1, eps_2 (eq. 18).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "synthetic.hpp"
#include "vmnav/core/control/moments.hpp"

using namespace vmnav;
using namespace vmnav::control;

TEST(Moments, SquareKnownValues) {
  const Vec2 pts[4] = {Vec2(1, 2), Vec2(3, 2), Vec2(3, 4), Vec2(1, 4)};
  Moments m;
  ASSERT_EQ(compute_moments(pts, 4, m), Status::Ok);
  EXPECT_EQ(m.n, 4);
  EXPECT_DOUBLE_EQ(m.xg, 2);
  EXPECT_DOUBLE_EQ(m.yg, 3);
  EXPECT_DOUBLE_EQ(m.mu20, 4);
  EXPECT_DOUBLE_EQ(m.mu02, 4);
  EXPECT_DOUBLE_EQ(m.mu11, 0);
  EXPECT_DOUBLE_EQ(m.mu21, 0);
  EXPECT_DOUBLE_EQ(m.mu12, 0);
  EXPECT_DOUBLE_EQ(m.mu30, 0);
  EXPECT_DOUBLE_EQ(m.mu03, 0);
  EXPECT_DOUBLE_EQ(m.a, 8);
  Real e1 = 0, e2 = 0;
  ASSERT_EQ(area_eps(m, e1, e2), Status::Ok);
  EXPECT_DOUBLE_EQ(e1, 3 + (3 * 4.0) / 8);  // y_g + y_g mu02 / a
  EXPECT_DOUBLE_EQ(e2, 2 + (2 * 4.0) / 8);
}

TEST(Moments, RandomMatchesBruteForce) {
  test::Rng rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = rng.integer(3, 64);
    std::vector<Vec2> p;
    for (int i = 0; i < n; ++i) [&] { const auto r1 = rng.uniform(-0.3, 0.3); const auto r0 = rng.uniform(-0.4, 0.4); return p.emplace_back(r0, r1); }();
    Moments m;
    ASSERT_EQ(compute_moments(p.data(), n, m), Status::Ok);
    double xg = 0, yg = 0;
    for (auto& q : p) xg += q.x() / n, yg += q.y() / n;
    auto mu = [&](int i, int j) {
      double s = 0;
      for (auto& q : p) s += std::pow(q.x() - xg, i) * std::pow(q.y() - yg, j);
      return s;
    };
    EXPECT_NEAR(m.xg, xg, 1e-14);
    EXPECT_NEAR(m.yg, yg, 1e-14);
    EXPECT_NEAR(m.mu20, mu(2, 0), 1e-13);
    EXPECT_NEAR(m.mu02, mu(0, 2), 1e-13);
    EXPECT_NEAR(m.mu11, mu(1, 1), 1e-13);
    EXPECT_NEAR(m.mu21, mu(2, 1), 1e-13);
    EXPECT_NEAR(m.mu12, mu(1, 2), 1e-13);
    EXPECT_NEAR(m.mu30, mu(3, 0), 1e-13);
    EXPECT_NEAR(m.mu03, mu(0, 3), 1e-13);
    EXPECT_NEAR(m.a, mu(2, 0) + mu(0, 2), 1e-13);
    Real e1, e2;
    ASSERT_EQ(area_eps(m, e1, e2), Status::Ok);
    EXPECT_NEAR(e1, yg + (yg * mu(0, 2) + xg * mu(1, 1) + mu(2, 1) + mu(0, 3)) / m.a, 1e-12);
    EXPECT_NEAR(e2, xg + (xg * mu(2, 0) + yg * mu(1, 1) + mu(1, 2) + mu(3, 0)) / m.a, 1e-12);
  }
}

TEST(Moments, NormalizedArea) {
  Real an = -1;
  ASSERT_EQ(normalized_area(1.0, 4.0, an), Status::Ok);
  EXPECT_DOUBLE_EQ(an, 2.0);
  ASSERT_EQ(normalized_area(0.25, 0.25, an), Status::Ok);
  EXPECT_DOUBLE_EQ(an, 1.0);
  EXPECT_EQ(normalized_area(0.0, 1.0, an), Status::Degenerate);
  EXPECT_EQ(an, 0.0);
  EXPECT_EQ(normalized_area(1.0, 0.0, an), Status::Degenerate);
  EXPECT_EQ(normalized_area(std::nan(""), 1.0, an), Status::NonFiniteInput);
  EXPECT_EQ(an, 0.0);
  // a_n scales like 1/distance: points twice as small -> a_n = 2
  const Vec2 big[4] = {Vec2(-0.2, -0.2), Vec2(0.2, -0.2), Vec2(0.2, 0.2), Vec2(-0.2, 0.3)};
  Vec2 small[4];
  for (int i = 0; i < 4; ++i) small[i] = 0.5 * big[i];
  Moments mb, ms;
  ASSERT_EQ(compute_moments(big, 4, mb), Status::Ok);
  ASSERT_EQ(compute_moments(small, 4, ms), Status::Ok);
  ASSERT_EQ(normalized_area(ms.a, mb.a, an), Status::Ok);
  EXPECT_NEAR(an, 2.0, 1e-14);
}

TEST(Moments, DegenerateInputs) {
  Moments m;
  const Vec2 p3[3] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  for (Count n = 0; n < 3; ++n) {
    EXPECT_EQ(compute_moments(p3, n, m), Status::TooFewPoints);
    EXPECT_EQ(m.a, 0.0);
  }
  EXPECT_EQ(compute_moments(nullptr, 4, m), Status::InvalidArgument);
  EXPECT_EQ(compute_moments(p3, 3, m), Status::Ok);
  EXPECT_EQ(compute_moments(p3, kMaxTrackedPoints + 1, m), Status::CapacityExceeded);
  const Vec2 same[5] = {Vec2(0.1, 0.2), Vec2(0.1, 0.2), Vec2(0.1, 0.2), Vec2(0.1, 0.2),
                        Vec2(0.1, 0.2)};
  EXPECT_EQ(compute_moments(same, 5, m), Status::Degenerate);
  EXPECT_EQ(m.a, 0.0);
  EXPECT_EQ(m.xg, 0.0);
  Vec2 nan_pts[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, std::nan("")), Vec2(1, 1)};
  EXPECT_EQ(compute_moments(nan_pts, 4, m), Status::NonFiniteInput);
  nan_pts[2] = Vec2(std::numeric_limits<double>::infinity(), 0);
  EXPECT_EQ(compute_moments(nan_pts, 4, m), Status::NonFiniteInput);
  EXPECT_EQ(m.a, 0.0);
  // collinear but distinct: accepted
  const Vec2 line[4] = {Vec2(0, 0), Vec2(0.1, 0.1), Vec2(0.2, 0.2), Vec2(0.3, 0.3)};
  EXPECT_EQ(compute_moments(line, 4, m), Status::Ok);
  Real e1 = 1, e2 = 1;
  EXPECT_EQ(area_eps(Moments{}, e1, e2), Status::Degenerate);
  EXPECT_EQ(e1, 0.0);
  EXPECT_EQ(e2, 0.0);
}

// compute_area is compute_moments' a, bit for bit, on random sets of 3-64 points (the
// navigator's progress test switched to it with its outputs unchanged), and gives its
// statuses on the degenerate inputs; only a third-order overflow is not its failure.
TEST(Moments, AreaAloneIsTheMomentsAreaBitForBitWithTheSameStatuses) {
  test::Rng rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = rng.integer(3, 64);
    const Real scale = std::pow(10.0, rng.uniform(-4, 3));
    std::vector<Vec2> p;
    for (int i = 0; i < n; ++i) {
      const Real u = rng.uniform(-scale, scale);
      const Real v = rng.uniform(-scale, scale);
      p.emplace_back(u + 0.3, v - 0.2);
    }
    Moments m;
    Real a = -1;
    ASSERT_EQ(compute_moments(p.data(), n, m), Status::Ok);
    ASSERT_EQ(compute_area(p.data(), n, a), Status::Ok);
    EXPECT_EQ(std::memcmp(&a, &m.a, sizeof a), 0) << trial << ": " << a << " vs " << m.a;
  }
  Real a = 1;
  const Vec2 p3[3] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  EXPECT_EQ(compute_area(p3, 2, a), Status::TooFewPoints);
  EXPECT_EQ(a, 0.0);
  EXPECT_EQ(compute_area(nullptr, 4, a), Status::InvalidArgument);
  EXPECT_EQ(compute_area(p3, kMaxTrackedPoints + 1, a), Status::CapacityExceeded);
  const Vec2 same[4] = {Vec2(0.1, 0.2), Vec2(0.1, 0.2), Vec2(0.1, 0.2), Vec2(0.1, 0.2)};
  a = 1;
  EXPECT_EQ(compute_area(same, 4, a), Status::Degenerate);
  EXPECT_EQ(a, 0.0);
  const Vec2 nan_pts[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, std::nan("")), Vec2(1, 1)};
  EXPECT_EQ(compute_area(nan_pts, 4, a), Status::NonFiniteInput);
  const Vec2 square_overflow[4] = {Vec2(0, 0), Vec2(1e200, 0), Vec2(0, 1e200), Vec2(1e200, 1e200)};
  EXPECT_EQ(compute_area(square_overflow, 4, a), Status::NonFiniteInput);
  // Large enough for mu30 to overflow, not a: the documented difference.
  const Vec2 cube_overflow[4] = {Vec2(0, 0), Vec2(1e110, 0), Vec2(0, 1e110), Vec2(1e110, 1e110)};
  Moments m;
  EXPECT_EQ(compute_moments(cube_overflow, 4, m), Status::NonFiniteInput);
  EXPECT_EQ(compute_area(cube_overflow, 4, a), Status::Ok);
  EXPECT_GT(a, 0.0);
}
