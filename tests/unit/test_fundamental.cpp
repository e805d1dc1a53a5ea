// Normalized 8-point fundamental matrix and epipoles (core/geometry/fundamental.hpp):
// synthetic ground truth (bFa = [bta]x bRa in normalized coordinates), noise statistics,
// degenerate scenes (planar, pure rotation, collinear, duplicates, too few, NaN, huge).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "synthetic.hpp"
#include "vmnav/core/geometry/fundamental.hpp"

using namespace vmnav;
using namespace vmnav::test;

namespace {

constexpr int kCases = 1000;

Mat3 skew(const Vec3& t) {
  Mat3 m;
  m << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return m;
}

struct TwoViewScene {
  std::vector<Vec2> xa, xb;  // measured
  std::vector<Vec2> ha, hb;  // held out
  Mat3 bRa = Mat3::Identity();
  Vec3 bta = Vec3::Zero();
};

bool project_all(const Pose& a, const Pose& b, const std::vector<Vec3>& pts, int n, TwoViewScene& s) {
  for (size_t i = 0; i < pts.size(); ++i) {
    Vec2 pa, pb;
    if (!project(a, pts[i], pa) || !project(b, pts[i], pb)) return false;
    if (static_cast<int>(i) < n) {
      s.xa.push_back(pa);
      s.xb.push_back(pb);
    } else {
      s.ha.push_back(pa);
      s.hb.push_back(pb);
    }
  }
  relative_motion(a, b, s.bRa, s.bta);
  return true;
}

bool make_general_scene(Rng& rng, int n, int m, TwoViewScene& s) {
  s = TwoViewScene{};
  const Pose a = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  const Pose b = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  return project_all(a, b, random_points_in_box(rng, n + m, 1.0), n, s);
}

Mat3 unit_sign(const Mat3& F) {
  Mat3 G = F / F.norm();
  Eigen::Index r, c;
  G.cwiseAbs().maxCoeff(&r, &c);
  return G(r, c) < 0 ? Mat3(-G) : G;
}

Real percentile(std::vector<Real> v, Real q) {
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(q * static_cast<Real>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

// Symmetric epipolar distance (in the coordinates of F), the mean of the two point-line distances.
Real epipolar_distance(const Mat3& F, const Vec2& xa, const Vec2& xb) {
  const Vec3 a(xa.x(), xa.y(), 1), b(xb.x(), xb.y(), 1);
  const Vec3 lb = F * a, la = F.transpose() * b;
  const Real r = b.dot(F * a);
  return 0.5 * (std::abs(r) / lb.head<2>().norm() + std::abs(r) / la.head<2>().norm());
}

void to_pixels(const Intrinsics& K, std::vector<Vec2>& v) {
  for (auto& x : v) x = K.to_pixel(x);
}

void expect_zero(const Mat3& F) {
  EXPECT_TRUE(all_finite(F));
  EXPECT_EQ(F.cwiseAbs().maxCoeff(), 0);
}

}  // namespace

// ---------------------------------------------------------------- noise-free accuracy

TEST(Fundamental, NoiseFreeNormalizedMatchesGroundTruth) {
  Rng rng(301);
  Real worst_f = 0, worst_e = 0, worst_d = 0, worst_rank = 0;
  int done = 0;
  while (done < kCases) {
    TwoViewScene s;
    const int n = rng.integer(8, 40);
    if (!make_general_scene(rng, n, 20, s)) continue;
    Mat3 F;
    ASSERT_EQ(estimate_fundamental_8pt(s.xa.data(), s.xb.data(), n, F), Status::Ok) << "case " << done;
    EXPECT_NEAR(F.norm(), 1, 1e-12);
    const Mat3 Ft = unit_sign(skew(s.bta) * s.bRa);
    worst_f = std::max(worst_f, (F - Ft).norm());
    worst_rank = std::max(worst_rank, std::abs(F.determinant()));
    Vec3 ca, cb;
    ASSERT_EQ(epipoles(F, ca, cb), Status::Ok);
    Vec3 ca_t = -s.bRa.transpose() * s.bta, cb_t = s.bta;
    ASSERT_TRUE(normalize_epipole(ca_t));
    ASSERT_TRUE(normalize_epipole(cb_t));
    worst_e = std::max({worst_e, (ca - ca_t).norm(), (cb - cb_t).norm()});
    EXPECT_LT((F * ca).norm(), 1e-12);
    EXPECT_LT((cb.transpose() * F).norm(), 1e-12);
    for (size_t i = 0; i < s.ha.size(); ++i) worst_d = std::max(worst_d, epipolar_distance(F, s.ha[i], s.hb[i]));
    ++done;
  }
  std::printf("[fundamental] noise-free, normalized: max |F - F_true| %.3g, max epipole error %.3g, "
              "max epipolar distance %.3g, max |det F| %.3g (%d cases)\n",
              worst_f, worst_e, worst_d, worst_rank, kCases);
  EXPECT_LT(worst_f, 1e-9);
  EXPECT_LT(worst_e, 1e-9);
  EXPECT_LT(worst_d, 1e-9);
  EXPECT_LT(worst_rank, 1e-14);
}

TEST(Fundamental, NoiseFreePixelCoordinates) {
  Rng rng(302);
  const Intrinsics K;
  Real worst_d = 0, worst_f = 0;
  int done = 0;
  while (done < kCases) {
    TwoViewScene s;
    const int n = rng.integer(8, 40);
    if (!make_general_scene(rng, n, 20, s)) continue;
    to_pixels(K, s.xa);
    to_pixels(K, s.xb);
    to_pixels(K, s.ha);
    to_pixels(K, s.hb);
    Mat3 F;
    ASSERT_EQ(estimate_fundamental_8pt(s.xa.data(), s.xb.data(), n, F), Status::Ok) << "case " << done;
    const Mat3 Ft = unit_sign(K.Kinv().transpose() * skew(s.bta) * s.bRa * K.Kinv());
    worst_f = std::max(worst_f, (F - Ft).norm());
    for (size_t i = 0; i < s.ha.size(); ++i) worst_d = std::max(worst_d, epipolar_distance(F, s.ha[i], s.hb[i]));
    ++done;
  }
  std::printf("[fundamental] noise-free, pixel: max epipolar distance %.3g px, max |F - F_true| %.3g (%d cases)\n",
              worst_d, worst_f, kCases);
  EXPECT_LT(worst_d, 1e-6);
  EXPECT_LT(worst_f, 1e-9);
}

TEST(Fundamental, NoisyPixelStatistics) {
  Rng rng(303);
  const Intrinsics K;
  const Real sigma = 0.5;
  std::vector<Real> dist;
  int done = 0;
  while (done < kCases) {
    TwoViewScene s;
    const int n = 30;
    if (!make_general_scene(rng, n, 10, s)) continue;
    to_pixels(K, s.xa);
    to_pixels(K, s.xb);
    to_pixels(K, s.ha);
    to_pixels(K, s.hb);
    for (auto& p : s.xa) p += rng.gauss_vec2(sigma);
    for (auto& p : s.xb) p += rng.gauss_vec2(sigma);
    Mat3 F;
    ASSERT_EQ(estimate_fundamental_8pt(s.xa.data(), s.xb.data(), n, F), Status::Ok);
    for (size_t i = 0; i < s.ha.size(); ++i) dist.push_back(epipolar_distance(F, s.ha[i], s.hb[i]));
    ++done;
  }
  const Real med = percentile(dist, 0.5), p95 = percentile(dist, 0.95);
  std::printf("[fundamental] 0.5 px noise, n = 30: held-out symmetric epipolar distance median %.3f px, "
              "95th %.3f px (%zu points)\n", med, p95, dist.size());
  RecordProperty("noisy_epipolar_median_px", std::to_string(med));
  RecordProperty("noisy_epipolar_p95_px", std::to_string(p95));
  EXPECT_LT(med, 1.0);
  EXPECT_LT(p95, 2.5);
}

// ---------------------------------------------------------------- degeneracies

TEST(FundamentalDegenerate, AllPointsOnOnePlane) {
  Rng rng(311);
  int done = 0;
  while (done < kCases) {
    TwoViewScene s;
    const Pose a = random_camera_looking_at_origin(rng, 3, 6, 0.15);
    const Pose b = random_camera_looking_at_origin(rng, 3, 6, 0.15);
    const Vec3 nrm = [&] { const auto r1 = rng.uniform(-0.8, 0.8); const auto r0 = rng.uniform(-0.8, 0.8); return Vec3(r0, r1, -1); }().normalized();
    const int n = rng.integer(8, 40);
    if (!project_all(a, b, random_points_on_plane(rng, nrm, rng.uniform(-0.3, 0.3), n, 1.0), n, s)) continue;
    Mat3 F = Mat3::Identity();
    EXPECT_EQ(estimate_fundamental_8pt(s.xa.data(), s.xb.data(), n, F), Status::Degenerate) << done;
    expect_zero(F);
    ++done;
  }
}

// The epipoles an estimate carries (from the rank-2 enforcement's SVD) are epipoles(F_hat):
// the same convention, to rounding, and null vectors of F_hat.
TEST(Fundamental, ConditionedEstimateCarriesItsEpipoles) {
  Rng rng(341);
  int done = 0;
  while (done < kCases) {
    TwoViewScene s;
    const int n = rng.integer(8, 40);
    if (!make_general_scene(rng, n, 0, s)) continue;
    ConditionedFundamental cf;
    ASSERT_EQ(estimate_fundamental_8pt_conditioned(s.xa.data(), s.xb.data(), n, cf), Status::Ok) << done;
    ASSERT_TRUE(cf.has_epipoles) << done;
    Vec3 ca, cb;
    ASSERT_EQ(epipoles(cf.F_hat, ca, cb), Status::Ok) << done;
    EXPECT_LT((cf.c_hat_a - ca).norm(), 1e-12) << done;
    EXPECT_LT((cf.c_hat_b - cb).norm(), 1e-12) << done;
    EXPECT_LT((cf.F_hat * cf.c_hat_a).norm(), 1e-14) << done;
    EXPECT_LT((cf.c_hat_b.transpose() * cf.F_hat).norm(), 1e-14) << done;
    ++done;
  }
  ConditionedFundamental failed;
  std::vector<Vec2> few(7, Vec2(0.1, 0.2));
  EXPECT_NE(estimate_fundamental_8pt_conditioned(few.data(), few.data(), 7, failed), Status::Ok);
  EXPECT_FALSE(failed.has_epipoles);
}

// RANSAC's hypotheses (estimate_fundamental_hypothesis): where rank 8 is certified, exactly
// estimate_fundamental_8pt()'s F, bit for bit; otherwise Degenerate, never an F that the
// 8-point estimate would refuse; generic samples are almost all certified; samples with 7 of
// their 8 points on one plane (rank 7, noise-free) are refused.
TEST(FundamentalHypothesis, TheEightPointEstimateWhereCertifiedElseDegenerate) {
  Rng rng(331);
  int generic = 0, certified = 0;
  while (generic < kCases) {
    TwoViewScene s;
    if (!make_general_scene(rng, 8, 0, s)) continue;
    ++generic;
    Mat3 F8, Fh = Mat3::Identity();
    const Status s8 = estimate_fundamental_8pt(s.xa.data(), s.xb.data(), 8, F8);
    const Status sh = estimate_fundamental_hypothesis(s.xa.data(), s.xb.data(), Fh);
    if (sh == Status::Ok) {
      ++certified;
      ASSERT_EQ(s8, Status::Ok) << generic;
      for (int k = 0; k < 9; ++k) ASSERT_EQ(Fh(k), F8(k)) << generic;  // bit for bit
    } else {
      EXPECT_EQ(sh, Status::Degenerate) << generic;
      expect_zero(Fh);
    }
  }
  EXPECT_GE(certified, kCases * 99 / 100);
  int planar = 0;
  while (planar < kCases) {
    TwoViewScene s;
    const Pose a = random_camera_looking_at_origin(rng, 3, 6, 0.15);
    const Pose b = random_camera_looking_at_origin(rng, 3, 6, 0.15);
    std::vector<Vec3> pts = random_points_on_plane(rng, Vec3(0.2, -0.1, -1).normalized(), 0.1, 7, 1.0);
    const std::vector<Vec3> off = random_points_in_box(rng, 1, 1.0);
    pts.insert(pts.begin() + rng.integer(0, 7), off[0]);
    if (!project_all(a, b, pts, 8, s)) continue;
    ++planar;
    Mat3 Fh = Mat3::Identity();
    EXPECT_EQ(estimate_fundamental_hypothesis(s.xa.data(), s.xb.data(), Fh), Status::Degenerate) << planar;
    expect_zero(Fh);
  }
  std::printf("[fundamental] hypotheses: %d of %d generic 8-point samples certified; %d samples with "
              "7 coplanar refused\n", certified, kCases, planar);
}

TEST(FundamentalDegenerate, PureRotation) {
  Rng rng(312);
  const Intrinsics K;
  int done = 0;
  while (done < kCases) {
    TwoViewScene s;
    const Pose a = random_camera_looking_at_origin(rng, 3, 6, 0.15);
    Pose b;
    const Mat3 R = rng.rotation(0.3);
    b.cRw = R * a.cRw;
    b.ctw = R * a.ctw;  // same centre: X_b = R X_a
    const int n = rng.integer(8, 40);
    if (!project_all(a, b, random_points_in_box(rng, n, 1.0), n, s)) continue;
    if (done % 2) {
      to_pixels(K, s.xa);
      to_pixels(K, s.xb);
    }
    Mat3 F = Mat3::Identity();
    EXPECT_EQ(estimate_fundamental_8pt(s.xa.data(), s.xb.data(), n, F), Status::Degenerate) << done;
    expect_zero(F);
    ++done;
  }
}

TEST(FundamentalDegenerate, CollinearDuplicatesTooFew) {
  Rng rng(313);
  for (int c = 0; c < kCases; ++c) {
    const int n = rng.integer(8, 30);
    std::vector<Vec2> a(n), b(n);
    for (int i = 0; i < n; ++i) b[i] = rng.uniform_vec2(-1, 1, -1, 1);
    Mat3 F = Mat3::Identity();
    // Collinear in a.
    const Vec2 p = rng.uniform_vec2(-1, 1, -1, 1);
    const Vec2 dir = rng.uniform_vec2(-1, 1, -1, 1).normalized();
    for (int i = 0; i < n; ++i) a[i] = p + rng.uniform(-1, 1) * dir;
    EXPECT_EQ(estimate_fundamental_8pt(a.data(), b.data(), n, F), Status::Degenerate);
    expect_zero(F);
    EXPECT_EQ(estimate_fundamental_8pt(b.data(), a.data(), n, F), Status::Degenerate);
    expect_zero(F);
    // Only 7 distinct points in a.
    for (int i = 0; i < n; ++i) a[i] = (i < 7) ? rng.uniform_vec2(-1, 1, -1, 1) : a[i % 7];
    EXPECT_EQ(estimate_fundamental_8pt(a.data(), b.data(), n, F), Status::Degenerate);
    expect_zero(F);
    // Too few.
    const Count m = rng.integer(0, 7);
    EXPECT_EQ(estimate_fundamental_8pt(a.data(), b.data(), m, F), Status::TooFewPoints);
    expect_zero(F);
  }
  Mat3 F;
  std::vector<Vec2> many(kMaxCorrespondences + 1, Vec2(0, 0));
  EXPECT_EQ(estimate_fundamental_8pt(many.data(), many.data(), kMaxCorrespondences + 1, F), Status::CapacityExceeded);
  EXPECT_EQ(estimate_fundamental_8pt(nullptr, many.data(), 8, F), Status::InvalidArgument);
  EXPECT_EQ(estimate_fundamental_8pt(many.data(), nullptr, 8, F), Status::InvalidArgument);
  expect_zero(F);
}

TEST(FundamentalDegenerate, NonFiniteAndHuge) {
  Rng rng(314);
  TwoViewScene s;
  while (!make_general_scene(rng, 12, 0, s)) {
  }
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real inf = std::numeric_limits<Real>::infinity();
  for (int k = 0; k < 12; ++k) {
    for (const Real bad : {nan, inf, -inf}) {
      auto a = s.xa, b = s.xb;
      a[k].y() = bad;
      Mat3 F = Mat3::Identity();
      EXPECT_EQ(estimate_fundamental_8pt(a.data(), s.xb.data(), 12, F), Status::NonFiniteInput);
      expect_zero(F);
      b[k].x() = bad;
      EXPECT_EQ(estimate_fundamental_8pt(s.xa.data(), b.data(), 12, F), Status::NonFiniteInput);
      expect_zero(F);
    }
    auto a = s.xa;
    a[k] = Vec2(1e300, -1e300);
    Mat3 F = Mat3::Identity();
    EXPECT_EQ(estimate_fundamental_8pt(a.data(), s.xb.data(), 12, F), Status::InvalidArgument);
    expect_zero(F);
  }
  Mat3 F;
  ASSERT_EQ(estimate_fundamental_8pt(s.xa.data(), s.xb.data(), 12, F), Status::Ok);
}

TEST(FundamentalDegenerate, Epipoles) {
  Vec3 ca(1, 1, 1), cb(1, 1, 1);
  EXPECT_EQ(epipoles(Mat3::Zero(), ca, cb), Status::Degenerate);
  EXPECT_EQ(ca, Vec3::Zero());
  EXPECT_EQ(cb, Vec3::Zero());
  const Mat3 rank1 = Vec3(1, 2, 3) * Vec3(0.5, -1, 2).transpose();
  EXPECT_EQ(epipoles(rank1, ca, cb), Status::Degenerate);
  EXPECT_EQ(ca, Vec3::Zero());
  Mat3 bad = Mat3::Identity();
  bad(0, 1) = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_EQ(epipoles(bad, ca, cb), Status::NonFiniteInput);
  EXPECT_EQ(cb, Vec3::Zero());
  // Sideways translation: epipoles at infinity; convention = largest coordinate positive.
  const Mat3 F = skew(Vec3(-1, 0, 0));  // R = I, t = (-1, 0, 0)
  ASSERT_EQ(epipoles(F, ca, cb), Status::Ok);
  EXPECT_LT((ca - Vec3(1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((cb - Vec3(1, 0, 0)).norm(), 1e-15);
  // Random scales of F: same unit epipoles.
  Rng rng(315);
  for (int c = 0; c < kCases; ++c) {
    const Vec3 t = rng.unit_vector();
    const Mat3 R = rng.rotation(1.0);
    const Mat3 G = std::pow(10.0, rng.uniform(-100, 100)) * skew(t) * R;
    ASSERT_EQ(epipoles(G, ca, cb), Status::Ok);
    Vec3 cb_t = t, ca_t = -R.transpose() * t;
    normalize_epipole(cb_t);
    normalize_epipole(ca_t);
    EXPECT_LT((cb - cb_t).norm(), 1e-12);
    EXPECT_LT((ca - ca_t).norm(), 1e-12);
    EXPECT_GE(cb.z(), 0);
  }
}
