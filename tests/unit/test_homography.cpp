// Normalized DLT homography (core/geometry/homography.hpp) and Hartley conditioning
// (core/geometry/conditioning.hpp): synthetic ground truth, noise statistics, degeneracies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/QR>
#include <Eigen/SVD>

#include "synthetic.hpp"
#include "vmnav/core/geometry/conditioning.hpp"
#include "vmnav/core/geometry/homography.hpp"
#include "vmnav/core/geometry/robust.hpp"
#include "vmnav/core/math/random.hpp"

using namespace vmnav;
using namespace vmnav::test;

namespace {

constexpr int kCases = 1000;

// A random planar scene seen by two cameras: n measured points + m held-out points, all on
// the plane, all in front of both cameras. Normalized coordinates.
struct PlanarScene {
  std::vector<Vec2> xa, xb;    // measured
  std::vector<Vec2> ha, hb;    // held out (ground truth for the transfer)
};

Vec3 random_plane_normal(Rng& rng) {
  // Facing the cameras (which look along +z towards the origin), up to ~60 degrees.
  return [&] { const auto r1 = rng.uniform(-0.8, 0.8); const auto r0 = rng.uniform(-0.8, 0.8); return Vec3(r0, r1, -1); }().normalized();
}

bool make_planar_scene(Rng& rng, int n, int m, PlanarScene& s) {
  const Pose a = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  const Pose b = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  const Vec3 nrm = random_plane_normal(rng);
  const Real d = rng.uniform(-0.3, 0.3);
  const auto pts = random_points_on_plane(rng, nrm, d, n + m, 1.0);
  s = PlanarScene{};
  for (int i = 0; i < n + m; ++i) {
    Vec2 pa, pb;
    if (!project(a, pts[i], pa) || !project(b, pts[i], pb)) return false;
    if (i < n) {
      s.xa.push_back(pa);
      s.xb.push_back(pb);
    } else {
      s.ha.push_back(pa);
      s.hb.push_back(pb);
    }
  }
  return true;
}

void to_pixels(const Intrinsics& K, std::vector<Vec2>& v) {
  for (auto& x : v) x = K.to_pixel(x);
}

Real percentile(std::vector<Real> v, Real q) {
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(q * static_cast<Real>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

Real transfer_error(const Mat3& H, const Vec2& xa, const Vec2& xb) {
  Vec2 t;
  const Status s = transfer_homography(H, xa, t);
  if (s != Status::Ok) return std::numeric_limits<Real>::infinity();
  return (t - xb).norm();
}

void expect_zero(const Mat3& H) {
  EXPECT_TRUE(all_finite(H));
  EXPECT_EQ(H.cwiseAbs().maxCoeff(), 0);
}

}  // namespace

// ---------------------------------------------------------------- conditioning

TEST(Conditioning, CentroidAndMeanDistance) {
  Rng rng(11);
  for (int c = 0; c < kCases; ++c) {
    const int n = rng.integer(2, 60);
    std::vector<Vec2> x(n);
    const Real sc = std::pow(10.0, rng.uniform(-3, 3));
    for (auto& p : x) p = [&] { const auto r1 = rng.uniform(-1, 1) * sc; const auto r0 = rng.uniform(-1, 1) * sc + 5 * sc; return Vec2(r0, r1); }();
    Conditioning k;
    ASSERT_EQ(hartley_conditioning(x.data(), n, k), Status::Ok);
    Vec2 m = Vec2::Zero();
    Real md = 0;
    for (const auto& p : x) m += k.apply(p);
    for (const auto& p : x) md += k.apply(p).norm();
    EXPECT_LT(m.norm() / n, 1e-12);
    EXPECT_NEAR(md / n, std::sqrt(2.0), 1e-12);
    Mat3 T;
    ASSERT_EQ(hartley_normalize(x.data(), n, T), Status::Ok);
    EXPECT_LT((T * k.T_inv() - Mat3::Identity()).norm(), 1e-12);
    const Vec3 th = T * Vec3(x[0].x(), x[0].y(), 1);
    EXPECT_LT((th.head<2>() - k.apply(x[0])).norm(), 1e-12);
    EXPECT_EQ(th.z(), 1);
  }
}

TEST(Conditioning, Failures) {
  Conditioning k;
  Mat3 T;
  const Vec2 same[3] = {Vec2(1, 2), Vec2(1, 2), Vec2(1, 2)};
  EXPECT_EQ(hartley_conditioning(same, 3, k), Status::Degenerate);
  EXPECT_EQ(k.scale, 1);
  EXPECT_EQ(hartley_normalize(same, 3, T), Status::Degenerate);
  EXPECT_EQ(T, Mat3::Identity());
  EXPECT_EQ(hartley_conditioning(nullptr, 3, k), Status::InvalidArgument);
  EXPECT_EQ(hartley_conditioning(same, 0, k), Status::TooFewPoints);
  EXPECT_EQ(hartley_conditioning(same, -1, k), Status::InvalidArgument);
  EXPECT_EQ(hartley_conditioning(same, kMaxCorrespondences + 1, k), Status::CapacityExceeded);
  const Vec2 bad[2] = {Vec2(1, 2), Vec2(std::numeric_limits<Real>::quiet_NaN(), 0)};
  EXPECT_EQ(hartley_conditioning(bad, 2, k), Status::NonFiniteInput);
  const Vec2 huge[2] = {Vec2(1, 2), Vec2(1e300, 0)};
  EXPECT_EQ(hartley_conditioning(huge, 2, k), Status::InvalidArgument);
  const Vec2 line[3] = {Vec2(0, 0), Vec2(1, 1), Vec2(2, 2)};
  ASSERT_EQ(hartley_conditioning(line, 3, k), Status::Ok);
  EXPECT_LE(k.spread_ratio, 1e-12);
}

// The validation's status order, whichever set and point a fault is in: a non-finite value
// anywhere is NonFiniteInput even after an out-of-range one; only then the range
// (InvalidArgument); +-kMaxAbsCoordinate itself is accepted. (The checks run a one-comparison
// fast path first: it must give the same statuses as the ordered tests.)
TEST(Conditioning, ValidationReportsNonFiniteBeforeRangeWhereverTheyAre) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real inf = std::numeric_limits<Real>::infinity();
  constexpr int n = 9;
  Vec2 base[n];
  for (int i = 0; i < n; ++i) base[i] = Vec2(0.1 * i, -0.05 * i);
  for (int range_at = 0; range_at < 2 * n; ++range_at)
    for (int bad_at = 0; bad_at < 2 * n; ++bad_at)
      for (const Real bad : {nan, inf, -inf}) {
        if (range_at == bad_at) continue;
        Vec2 a[n], b[n];
        std::copy(base, base + n, a);
        std::copy(base, base + n, b);
        Vec2* const pr = range_at < n ? &a[range_at] : &b[range_at - n];
        Vec2* const pb = bad_at < n ? &a[bad_at] : &b[bad_at - n];
        pr->y() = -1e16;
        EXPECT_EQ(validate_correspondences(a, b, n, 8), Status::InvalidArgument);
        pb->x() = bad;
        EXPECT_EQ(validate_correspondences(a, b, n, 8), Status::NonFiniteInput) << range_at << " " << bad_at;
        Conditioning k;
        EXPECT_EQ(hartley_conditioning(bad_at < n ? a : b, n, k), Status::NonFiniteInput);
      }
  Vec2 edge[n];
  std::copy(base, base + n, edge);
  edge[3] = Vec2(kMaxAbsCoordinate, -kMaxAbsCoordinate);
  EXPECT_EQ(validate_correspondences(edge, base, n, 8), Status::Ok);
  EXPECT_EQ(validate_correspondences(base, edge, n, 8), Status::Ok);
  edge[3].x() = std::nextafter(kMaxAbsCoordinate, inf);
  EXPECT_EQ(validate_correspondences(base, edge, n, 8), Status::InvalidArgument);
  EXPECT_EQ(validate_correspondences(base, base, n, 8), Status::Ok);
}

// The estimators condition already-validated points with detail::hartley_conditioning_of_valid:
// it must give what hartley_conditioning gives, bit for bit, status included (coincident
// points: Degenerate), on random sets of 1..kMaxCorrespondences points and scales.
TEST(Conditioning, OfValidPointsEqualsTheCheckedConditioning) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<Real> u(-1, 1);
  std::vector<Vec2> x(static_cast<size_t>(kMaxCorrespondences));
  for (int trial = 0; trial < 400; ++trial) {
    const Count n = 1 + static_cast<Count>(rng() % static_cast<unsigned>(kMaxCorrespondences));
    const Real scale = std::pow(Real(10), Real(trial % 13) - 6);
    for (Count i = 0; i < n; ++i) x[static_cast<size_t>(i)] = trial % 7 == 0 ? Vec2(3, -2) : Vec2(u(rng), u(rng)) * scale;
    Conditioning a, b;
    const Status sa = hartley_conditioning(x.data(), n, a);
    const Status sb = detail::hartley_conditioning_of_valid(x.data(), n, b);
    ASSERT_EQ(sa, sb) << "trial " << trial;
    ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "trial " << trial;
    if (trial % 7 == 0) {
      EXPECT_EQ(sa, Status::Degenerate);
    }
  }
}

// ---------------------------------------------------------------- noise-free accuracy

TEST(Homography, NoiseFreeNormalizedCoordinates) {
  Rng rng(101);
  Real worst = 0;
  int done = 0;
  while (done < kCases) {
    PlanarScene s;
    const int n = rng.integer(4, 40);
    if (!make_planar_scene(rng, n, 20, s)) continue;
    Mat3 H;
    ASSERT_EQ(estimate_homography_dlt(s.xa.data(), s.xb.data(), n, H), Status::Ok) << "case " << done;
    for (int i = 0; i < n; ++i) worst = std::max(worst, transfer_error(H, s.xa[i], s.xb[i]));
    for (size_t i = 0; i < s.ha.size(); ++i) worst = std::max(worst, transfer_error(H, s.ha[i], s.hb[i]));
    ++done;
  }
  std::printf("[homography] noise-free, normalized coords: max transfer error %.3g (%d cases)\n", worst, kCases);
  RecordProperty("max_error_normalized", std::to_string(worst));
  EXPECT_LT(worst, 1e-9);
}

TEST(Homography, NoiseFreePixelCoordinates) {
  Rng rng(102);
  const Intrinsics K;
  Real worst = 0;
  int done = 0;
  while (done < kCases) {
    PlanarScene s;
    const int n = rng.integer(4, 40);
    if (!make_planar_scene(rng, n, 20, s)) continue;
    to_pixels(K, s.xa);
    to_pixels(K, s.xb);
    to_pixels(K, s.ha);
    to_pixels(K, s.hb);
    Mat3 H;
    ASSERT_EQ(estimate_homography_dlt(s.xa.data(), s.xb.data(), n, H), Status::Ok) << "case " << done;
    for (int i = 0; i < n; ++i) worst = std::max(worst, transfer_error(H, s.xa[i], s.xb[i]));
    for (size_t i = 0; i < s.ha.size(); ++i) worst = std::max(worst, transfer_error(H, s.ha[i], s.hb[i]));
    ++done;
  }
  std::printf("[homography] noise-free, pixel coords: max transfer error %.3g px (%d cases)\n", worst, kCases);
  RecordProperty("max_error_px", std::to_string(worst));
  EXPECT_LT(worst, 1e-6);
}

TEST(Homography, OutputConvention) {
  Rng rng(103);
  int done = 0;
  while (done < kCases) {
    PlanarScene s;
    const int n = rng.integer(4, 20);
    if (!make_planar_scene(rng, n, 0, s)) continue;
    Mat3 H;
    ASSERT_EQ(estimate_homography_dlt(s.xa.data(), s.xb.data(), n, H), Status::Ok);
    EXPECT_NEAR(H.norm(), 1, 1e-12);
    Vec2 m = Vec2::Zero();
    for (const auto& p : s.xa) m += p / n;
    // Every point is in front of both cameras: w > 0 at the centroid and at every point.
    EXPECT_GT(H(2, 0) * m.x() + H(2, 1) * m.y() + H(2, 2), 0);
    for (const auto& p : s.xa) EXPECT_GT(H(2, 0) * p.x() + H(2, 1) * p.y() + H(2, 2), 0);
    ++done;
  }
}

TEST(Homography, ConsumerExampleExact) {
  const Vec2 a[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  const Vec2 b[4] = {Vec2(2, 1), Vec2(4, 1), Vec2(4, 3), Vec2(2, 3)};
  Mat3 H;
  ASSERT_EQ(estimate_homography_dlt(a, b, 4, H), Status::Ok);
  Mat3 ref;
  ref << 2, 0, 2, 0, 2, 1, 0, 0, 1;
  EXPECT_LT((H / H(2, 2) - ref).norm(), 1e-12);
}

// ---------------------------------------------------------------- noise

TEST(Homography, NoisyPixelStatistics) {
  Rng rng(104);
  const Intrinsics K;
  const Real sigma = 0.5;
  std::vector<Real> errs;
  int done = 0;
  while (done < kCases) {
    PlanarScene s;
    const int n = 20;
    if (!make_planar_scene(rng, n, 10, s)) continue;
    to_pixels(K, s.xa);
    to_pixels(K, s.xb);
    to_pixels(K, s.ha);
    to_pixels(K, s.hb);
    for (auto& p : s.xa) p += rng.gauss_vec2(sigma);
    for (auto& p : s.xb) p += rng.gauss_vec2(sigma);
    Mat3 H;
    ASSERT_EQ(estimate_homography_dlt(s.xa.data(), s.xb.data(), n, H), Status::Ok);
    // Held-out points: noise-free truth in a and b.
    for (size_t i = 0; i < s.ha.size(); ++i) errs.push_back(transfer_error(H, s.ha[i], s.hb[i]));
    ++done;
  }
  const Real med = percentile(errs, 0.5), p95 = percentile(errs, 0.95), mx = percentile(errs, 1.0);
  std::printf("[homography] 0.5 px noise, n = 20, held-out transfer error: median %.3f px, "
              "95th %.3f px, max %.3f px (%zu points)\n", med, p95, mx, errs.size());
  RecordProperty("noisy_median_px", std::to_string(med));
  RecordProperty("noisy_p95_px", std::to_string(p95));
  EXPECT_LT(med, 1.0);
  EXPECT_LT(p95, 3.0);
}

// ---------------------------------------------------------------- degeneracies

TEST(HomographyDegenerate, TooFewPointsAndArguments) {
  const Vec2 a[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  Mat3 H = Mat3::Identity();
  for (Count n = 0; n < 4; ++n) {
    EXPECT_EQ(estimate_homography_dlt(a, a, n, H), Status::TooFewPoints);
    expect_zero(H);
  }
  EXPECT_EQ(estimate_homography_dlt(nullptr, a, 4, H), Status::InvalidArgument);
  EXPECT_EQ(estimate_homography_dlt(a, nullptr, 4, H), Status::InvalidArgument);
  EXPECT_EQ(estimate_homography_dlt(a, a, -3, H), Status::InvalidArgument);
  expect_zero(H);
  std::vector<Vec2> many(kMaxCorrespondences + 1, Vec2(0, 0));
  EXPECT_EQ(estimate_homography_dlt(many.data(), many.data(), kMaxCorrespondences + 1, H),
            Status::CapacityExceeded);
  expect_zero(H);
  // Exactly kMaxCorrespondences random points: accepted.
  Rng rng(5);
  std::vector<Vec2> ra(kMaxCorrespondences), rb(kMaxCorrespondences);
  for (Count i = 0; i < kMaxCorrespondences; ++i) {
    ra[i] = rng.uniform_vec2(-1, 1, -1, 1);
    rb[i] = Vec2(2 * ra[i].x() + 0.1, ra[i].y() - 0.3);
  }
  EXPECT_EQ(estimate_homography_dlt(ra.data(), rb.data(), kMaxCorrespondences, H), Status::Ok);
}

TEST(HomographyDegenerate, NonFiniteAndHuge) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real inf = std::numeric_limits<Real>::infinity();
  const Vec2 good[5] = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1), Vec2(0.3, 0.6)};
  for (int k = 0; k < 5; ++k) {
    for (const Real bad : {nan, inf, -inf}) {
      Vec2 a[5], b[5];
      std::copy(good, good + 5, a);
      std::copy(good, good + 5, b);
      a[k].x() = bad;
      Mat3 H = Mat3::Identity();
      EXPECT_EQ(estimate_homography_dlt(a, good, 5, H), Status::NonFiniteInput);
      expect_zero(H);
      b[k].y() = bad;
      EXPECT_EQ(estimate_homography_dlt(good, b, 5, H), Status::NonFiniteInput);
      expect_zero(H);
    }
    // Points "at infinity" written as huge finite coordinates.
    for (const Real big : {1e300, -1e300, 1e200, 1e16}) {
      Vec2 a[5];
      std::copy(good, good + 5, a);
      a[k] = Vec2(big, big);
      Mat3 H = Mat3::Identity();
      EXPECT_EQ(estimate_homography_dlt(a, good, 5, H), Status::InvalidArgument);
      expect_zero(H);
      EXPECT_EQ(estimate_homography_dlt(good, a, 5, H), Status::InvalidArgument);
      expect_zero(H);
    }
  }
  // Large but accepted coordinates (1e12): still exact.
  Vec2 a[4], b[4];
  for (int i = 0; i < 4; ++i) {
    a[i] = good[i] * 1e12;
    b[i] = Vec2(2 * a[i].x() + 1e11, 3 * a[i].y());
  }
  Mat3 H;
  ASSERT_EQ(estimate_homography_dlt(a, b, 4, H), Status::Ok);
  EXPECT_TRUE(all_finite(H));
  Vec2 t;
  ASSERT_EQ(transfer_homography(H, a[2], t), Status::Ok);
  EXPECT_LT((t - b[2]).norm() / b[2].norm(), 1e-12);
}

TEST(HomographyDegenerate, DuplicatedPoints) {
  Rng rng(201);
  for (int c = 0; c < kCases; ++c) {
    // 4..10 correspondences with only 3 distinct positions in a (or in b).
    const int n = rng.integer(4, 10);
    Vec2 base[3] = {rng.uniform_vec2(-1, 1, -1, 1), rng.uniform_vec2(-1, 1, -1, 1),
                    rng.uniform_vec2(-1, 1, -1, 1)};
    std::vector<Vec2> a(n), b(n);
    for (int i = 0; i < n; ++i) {
      a[i] = base[i % 3];
      b[i] = rng.uniform_vec2(-1, 1, -1, 1);
    }
    Mat3 H = Mat3::Identity();
    const bool in_b = (c % 2) == 1;
    const Status s = in_b ? estimate_homography_dlt(b.data(), a.data(), n, H)
                          : estimate_homography_dlt(a.data(), b.data(), n, H);
    EXPECT_EQ(s, Status::Degenerate) << "case " << c;
    expect_zero(H);
  }
  // The minimal set with one duplicate.
  const Vec2 a[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 0), Vec2(0, 1)};
  const Vec2 b[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  Mat3 H;
  EXPECT_EQ(estimate_homography_dlt(a, b, 4, H), Status::Degenerate);
  expect_zero(H);
}

TEST(HomographyDegenerate, CollinearPoints) {
  Rng rng(202);
  for (int c = 0; c < kCases; ++c) {
    const Vec2 p = rng.uniform_vec2(-1, 1, -1, 1);
    const Vec2 dir = rng.uniform_vec2(-1, 1, -1, 1).normalized();
    const Vec2 q = rng.uniform_vec2(-1, 1, -1, 1);
    const Vec2 dir2 = rng.uniform_vec2(-1, 1, -1, 1).normalized();
    const int kind = c % 3;
    Mat3 H = Mat3::Identity();
    if (kind == 0) {
      // All collinear in a (n random), generic in b.
      const int n = rng.integer(4, 30);
      std::vector<Vec2> a(n), b(n);
      for (int i = 0; i < n; ++i) {
        a[i] = p + rng.uniform(-1, 1) * dir;
        b[i] = rng.uniform_vec2(-1, 1, -1, 1);
      }
      EXPECT_EQ(estimate_homography_dlt(a.data(), b.data(), n, H), Status::Degenerate) << c;
      expect_zero(H);
      EXPECT_EQ(estimate_homography_dlt(b.data(), a.data(), n, H), Status::Degenerate) << c;
      expect_zero(H);
    } else if (kind == 1) {
      // Minimal set, 3 of the 4 collinear, consistent with an affine map (a valid-looking H).
      Vec2 a[4], b[4];
      a[0] = p;
      a[1] = p + 0.7 * dir;
      a[2] = p + 1.3 * dir;
      a[3] = p + 0.5 * Vec2(-dir.y(), dir.x());
      const int k = rng.integer(0, 3);
      std::swap(a[k], a[3]);
      for (int i = 0; i < 4; ++i) b[i] = Vec2(2 * a[i].x() - a[i].y() + 0.3, a[i].x() + a[i].y());
      EXPECT_EQ(estimate_homography_dlt(a, b, 4, H), Status::Degenerate) << c;
      expect_zero(H);
    } else {
      // n-1 points on a line + 1 off it, in both views: H is not determined (rank test).
      const int n = rng.integer(5, 30);
      std::vector<Vec2> a(n), b(n);
      for (int i = 0; i < n - 1; ++i) {
        const Real t = rng.uniform(-1, 1);
        a[i] = p + t * dir;
        b[i] = q + (2 * t + 0.1 * t * t) * dir2;  // a non-projective map on the line
      }
      a[n - 1] = p + 0.6 * Vec2(-dir.y(), dir.x());
      b[n - 1] = q + 0.6 * Vec2(-dir2.y(), dir2.x());
      const Status s = estimate_homography_dlt(a.data(), b.data(), n, H);
      // Either no exact H exists (then least squares, Ok) or it is degenerate. For a 1D map that
      // is a projectivity (next block) it must be Degenerate.
      EXPECT_TRUE(all_finite(H));
      (void)s;
      for (int i = 0; i < n - 1; ++i) {
        const Real t = (a[i] - p).dot(dir);
        b[i] = q + (2 * t + 0.5) * dir2;  // affine on the line: consistent with many H
      }
      EXPECT_EQ(estimate_homography_dlt(a.data(), b.data(), n, H), Status::Degenerate) << c;
      expect_zero(H);
    }
  }
}

TEST(Homography, FourPointClosedFormIsTheMinimalDlt) {
  // RANSAC's minimal sample: estimate_homography_4pt gives the DLT's H (same convention) to
  // rounding, maps the 4 points exactly, and refuses what the DLT refuses for n = 4.
  Rng rng(207);
  int done = 0, compared = 0;
  Real worst_diff = 0, worst_map = 0;
  while (done < kCases) {
    PlanarScene s;
    if (!make_planar_scene(rng, 4, 0, s)) continue;
    ++done;
    Mat3 H4, Hd;
    const Status s4 = estimate_homography_4pt(s.xa.data(), s.xb.data(), H4);
    const Status sd = estimate_homography_dlt(s.xa.data(), s.xb.data(), 4, Hd);
    ASSERT_EQ(s4, sd) << done;
    if (s4 != Status::Ok) continue;
    ++compared;
    worst_diff = std::max(worst_diff, (H4 - Hd).cwiseAbs().maxCoeff());
    for (int i = 0; i < 4; ++i) worst_map = std::max(worst_map, transfer_error(H4, s.xa[i], s.xb[i]));
  }
  EXPECT_GE(compared, kCases * 9 / 10);
  EXPECT_LT(worst_diff, 1e-9);
  EXPECT_LT(worst_map, 1e-12);
  std::printf("[4pt] %d samples compared: max |H_4pt - H_dlt| %.2e, max transfer error %.2e\n", compared,
              worst_diff, worst_map);

  // Three of the four collinear (in a, then in b), a duplicated point, NaN, huge, null.
  for (int c = 0; c < 200; ++c) {
    const Vec2 p = rng.uniform_vec2(-1, 1, -1, 1);
    const Vec2 dir = rng.uniform_vec2(-1, 1, -1, 1).normalized();
    Vec2 a[4] = {p, p + 0.7 * dir, p + 1.3 * dir, p + 0.5 * Vec2(-dir.y(), dir.x())};
    const int k = rng.integer(0, 3);
    std::swap(a[k], a[3]);
    Vec2 b[4];
    for (int i = 0; i < 4; ++i) b[i] = Vec2(2 * a[i].x() - a[i].y() + 0.3, a[i].x() + a[i].y());
    Mat3 H = Mat3::Identity();
    EXPECT_EQ(estimate_homography_4pt(a, b, H), Status::Degenerate) << c;
    expect_zero(H);
    EXPECT_EQ(estimate_homography_4pt(b, a, H), Status::Degenerate) << c;
    expect_zero(H);
    Vec2 g[4] = {Vec2(-0.5, -0.4), Vec2(0.6, -0.3), Vec2(0.5, 0.5), Vec2(-0.4, 0.6)};
    Vec2 d[4] = {g[0], g[1], g[2], g[2]};
    EXPECT_EQ(estimate_homography_4pt(g, d, H), Status::Degenerate) << c;
    expect_zero(H);
  }
  Vec2 g[4] = {Vec2(-0.5, -0.4), Vec2(0.6, -0.3), Vec2(0.5, 0.5), Vec2(-0.4, 0.6)};
  Vec2 bad[4] = {g[0], g[1], Vec2(std::nan(""), 0), g[3]};
  Mat3 H = Mat3::Identity();
  EXPECT_EQ(estimate_homography_4pt(g, bad, H), Status::NonFiniteInput);
  expect_zero(H);
  bad[2] = Vec2(1e300, 0);
  EXPECT_EQ(estimate_homography_4pt(g, bad, H), Status::InvalidArgument);
  expect_zero(H);
  EXPECT_EQ(estimate_homography_4pt(nullptr, g, H), Status::InvalidArgument);
  EXPECT_EQ(estimate_homography_4pt(g, g, H), Status::Ok);  // the identity
  EXPECT_LT((H - Mat3::Identity() / std::sqrt(3.0)).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(HomographyDegenerate, TransferToInfinity) {
  Mat3 H;
  H << 1, 0, 0, 0, 1, 0, 1, 0, 0;  // w = x: the line x = 0 maps to infinity
  Vec2 xb(7, 7);
  EXPECT_EQ(transfer_homography(H, Vec2(0, 0.5), xb), Status::Degenerate);
  EXPECT_EQ(xb, Vec2::Zero());
  Mat3 Hbig = H;
  Hbig(1, 1) = 1e10;  // v = 1e10 * 0.5 / 1e-300 overflows
  EXPECT_EQ(transfer_homography(Hbig, Vec2(1e-300, 0.5), xb), Status::Degenerate);
  EXPECT_EQ(xb, Vec2::Zero());
  ASSERT_EQ(transfer_homography(H, Vec2(2, 0.5), xb), Status::Ok);
  EXPECT_LT((xb - Vec2(1, 0.25)).norm(), 1e-15);
  EXPECT_EQ(transfer_homography(Mat3::Zero(), Vec2(2, 0.5), xb), Status::Degenerate);
  EXPECT_EQ(transfer_homography(H, Vec2(std::numeric_limits<Real>::quiet_NaN(), 0), xb),
            Status::NonFiniteInput);
  EXPECT_EQ(xb, Vec2::Zero());
  Mat3 Hn = H;
  Hn(1, 1) = std::numeric_limits<Real>::infinity();
  EXPECT_EQ(transfer_homography(Hn, Vec2(2, 0.5), xb), Status::NonFiniteInput);
}

TEST(HomographyDegenerate, RandomGarbageNeverNonFinite) {
  // Random (inconsistent) correspondences with random scales: whatever the status, H is finite
  // and either 0 (failure) or unit-norm.
  Rng rng(203);
  for (int c = 0; c < kCases; ++c) {
    const int n = rng.integer(0, 12);
    std::vector<Vec2> a(std::max(n, 1)), b(std::max(n, 1));
    const Real sc = std::pow(10.0, rng.uniform(-8, 12));
    for (int i = 0; i < n; ++i) {
      a[i] = rng.uniform_vec2(-1, 1, -1, 1) * sc;
      b[i] = rng.uniform_vec2(-1, 1, -1, 1) * sc;
      if (rng.integer(0, 5) == 0) b[i] = a[i];
    }
    Mat3 H;
    const Status s = estimate_homography_dlt(a.data(), b.data(), n, H);
    ASSERT_TRUE(all_finite(H));
    if (s == Status::Ok) {
      EXPECT_NEAR(H.norm(), 1, 1e-12);
    } else {
      expect_zero(H);
    }
  }
}

// LeastSquares9::solve_minimal (the RANSAC minimal samples): the same null vector as the SVD
// (up to sign) for 8 generic rows; refused (the caller then uses the SVD) for rank < 8, for
// more than 8 rows and for a nearly dependent row; bit-reproducible (no libm but sqrt).
// One row of ones with entry k set to `value` (NaN or inf), folded: the solvers' non-finite case.
LeastSquares9 one_row_with(int k, Real value) {
  LeastSquares9 ls;
  Vec9 row = Vec9::Ones();
  row(k) = value;
  ls.add_row(row);
  return ls;
}

TEST(LeastSquares9, FoldedRowsGiveRTransposeREqualToATransposeA) {
  // The square-root-free Givens folding: R upper triangular, diagonal >= 0, R^T R = A^T A to
  // rounding; 8 rows leave exactly one zero diagonal entry (what solve_minimal relies on);
  // sparse rows (the DLT's zeros) skip their zero entries.
  Rng rng(303);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 40;
    LeastSquares9 ls;
    Eigen::Matrix<Real, 9, 9> AtA = Eigen::Matrix<Real, 9, 9>::Zero();
    for (int r = 0; r < rows; ++r) {
      Vec9 a;
      for (int k = 0; k < 9; ++k) a(k) = (trial % 3 == 0 && (k + r) % 3 == 0) ? 0 : rng.uniform(-2, 2);
      ls.add_row(a);
      AtA += a * a.transpose();
    }
    const Mat9 R = ls.R();
    Real scale = AtA.cwiseAbs().maxCoeff();
    EXPECT_LT((R.transpose() * R - AtA).cwiseAbs().maxCoeff(), 1e-13 * scale) << trial;
    int zero_diagonal = 0;
    for (int i = 0; i < 9; ++i) {
      EXPECT_GE(R(i, i), 0) << trial;
      zero_diagonal += R(i, i) == 0;
      for (int j = 0; j < i; ++j) EXPECT_EQ(R(i, j), 0) << trial;
    }
    if (trial % 3 != 0) {
      EXPECT_EQ(zero_diagonal, rows >= 9 ? 0 : 9 - rows) << trial;
    }
  }
}

TEST(LeastSquares9, MinimalSolveMatchesTheSvdAndRefusesWhatItCannotCertify) {
  Rng rng(909);
  int accepted = 0;
  for (int c = 0; c < 500; ++c) {
    LeastSquares9 ls;
    for (int r = 0; r < 8; ++r) {
      Vec9 row;
      for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
      if (c % 5 == 0 && r < 3) row.head<3>().setZero();  // the DLT's leading zeros
      ls.add_row(row);
    }
    Vec9 f_svd, sv, f_min;
    ASSERT_EQ(ls.solve(f_svd, sv), Status::Ok);
    const Status s = ls.solve_minimal(f_min);
    if (s != Status::Ok) {
      // Refused: only when the SVD sees a condition far from generic.
      EXPECT_LT(sv(7) / sv(0), 1e-3) << c;
      continue;
    }
    ++accepted;
    EXPECT_GT(sv(7), kDegeneracyTolerance * sv(0));  // what it accepts passes the rank test
    const Real d = std::min((f_min - f_svd).norm(), (f_min + f_svd).norm());
    EXPECT_LT(d, 1e-9 * (sv(0) / sv(7))) << c;
    EXPECT_NEAR(f_min.norm(), 1, 1e-14);
  }
  EXPECT_GT(accepted, 450);
  // Rank 7: a row repeated.
  LeastSquares9 rank7;
  Vec9 row;
  for (int r = 0; r < 7; ++r) {
    for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
    rank7.add_row(row);
  }
  rank7.add_row(row);
  Vec9 f;
  EXPECT_EQ(rank7.solve_minimal(f), Status::Degenerate);
  EXPECT_TRUE(f.isZero(0));
  // Nine rows: not a minimal system.
  LeastSquares9 nine;
  for (int r = 0; r < 9; ++r) {
    for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
    nine.add_row(row);
  }
  EXPECT_EQ(nine.solve_minimal(f), Status::Degenerate);
  // Nearly dependent (1e-12 apart): the bound does not pass.
  LeastSquares9 near;
  Vec9 last;
  for (int r = 0; r < 7; ++r) {
    for (int k = 0; k < 9; ++k) last(k) = rng.uniform(-1, 1);
    near.add_row(last);
  }
  last(0) += 1e-12;
  near.add_row(last);
  EXPECT_EQ(near.solve_minimal(f), Status::Degenerate);
}

// A null vector with a tiny component on z (the row left empty, column 8 for generic rows):
// B = R without row and column z then nearly holds the null direction and its bound fails
// although A is far from rank 7; the bound without the column of f's largest component
// certifies it, with the SVD's null vector. Rows at rank 7 stay refused.
TEST(LeastSquares9, MinimalSolveCertifiesANullVectorAlmostOrthogonalToItsEmptyColumn) {
  Rng rng(919);
  int certified_only_by_the_second_bound = 0;
  for (int c = 0; c < 200; ++c) {
    Vec9 f_true;
    for (int k = 0; k < 9; ++k) f_true(k) = rng.uniform(-1, 1);
    f_true(8) = (c % 2 == 0 ? 1e-9 : 1e-6) * f_true(8);
    f_true.normalize();
    LeastSquares9 ls;
    for (int r = 0; r < 8; ++r) {
      Vec9 row;
      for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
      row -= row.dot(f_true) * f_true;  // A f_true = 0
      ls.add_row(row);
    }
    const Mat9 R = ls.R();
    ASSERT_EQ(R(8, 8), 0) << c;  // z = 8
    // The first bound alone (1 / ||B^-1||_F with B = R(0:8, 0:8)) fails here:
    const Eigen::Matrix<Real, 8, 8> B = R.topLeftCorner<8, 8>();
    const Real b_inv_norm = B.inverse().norm();
    Vec9 f_svd, sv;  // the singular values of R are A's
    ASSERT_EQ(ls.solve(f_svd, sv), Status::Ok) << c;
    const Real sv0 = sv(0), sv7 = sv(7);
    ASSERT_GT(sv7, 1e-6 * sv0) << c;  // far from rank 7 (kDegeneracyTolerance 1e-8)
    Vec9 f;
    ASSERT_EQ(ls.solve_minimal(f), Status::Ok) << c;
    const Real d = std::min((f - f_true).norm(), (f + f_true).norm());
    EXPECT_LT(d, 1e-13 * sv0 / sv7) << c;
    if (!(b_inv_norm * R.norm() * kDegeneracyTolerance < 1)) ++certified_only_by_the_second_bound;
  }
  // Checked to fail without the second bound (every case with f(8) ~ 1e-9 is refused then).
  EXPECT_GE(certified_only_by_the_second_bound, 90);
  // Rank 7 with the same tiny z component: refused by both bounds.
  Vec9 f1, f2;
  for (int k = 0; k < 9; ++k) f1(k) = rng.uniform(-1, 1), f2(k) = rng.uniform(-1, 1);
  f1(8) = 1e-9;
  f2(8) = 0;
  // N: an orthonormal basis of span(f1, f2); the rows are projected off it.
  const Eigen::Matrix<Real, 9, 2> N = (Eigen::Matrix<Real, 9, 2>() << f1, f2).finished().householderQr().householderQ() * Eigen::Matrix<Real, 9, 2>::Identity();
  LeastSquares9 rank7;
  for (int r = 0; r < 8; ++r) {
    Vec9 row;
    for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
    row -= N * (N.transpose() * row);
    rank7.add_row(row);
  }
  Vec9 f;
  EXPECT_EQ(rank7.solve_minimal(f), Status::Degenerate);
  EXPECT_TRUE(f.isZero(0));
}

// LeastSquares9::solve_certified (every overdetermined fit): the SVD's null vector (up to
// sign) whenever it accepts; it accepts the systems of the estimators (a clear null direction
// plus noise, exact or not) and refuses what it cannot certify: a double null space, a
// nearly double smallest singular value, a zero diagonal entry, non-finite rows.
// solve_rank8, what the 8-point F and the DLT call: the fast solver's answer when certified,
// else the SVD's with the rank test. Rank 8 (one null vector): Ok, the SVD's vector up to sign,
// for 8 rows (minimal) and for more; rank 7 (rows orthogonal to two vectors): Degenerate.
TEST(LeastSquares9, SolveRank8IsTheNullVectorOrDegenerate) {
  Rng rng(77);
  for (int c = 0; c < 200; ++c) {
    Vec9 h1, h2;
    for (int k = 0; k < 9; ++k) {
      h1(k) = rng.uniform(-1, 1);
      h2(k) = rng.uniform(-1, 1);
    }
    h1.normalize();
    h2 -= h2.dot(h1) * h1;
    h2.normalize();
    const bool rank7 = c % 4 == 3;
    const bool minimal = c % 2 == 0;
    const int rows = minimal ? 8 : 9 + c % 40;
    LeastSquares9 ls;
    for (int r = 0; r < rows; ++r) {
      Vec9 row;
      for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
      row -= row.dot(h1) * h1;
      if (rank7) row -= row.dot(h2) * h2;
      ls.add_row(row);
    }
    Vec9 f;
    const Status s = ls.solve_rank8(minimal, f);
    if (rank7) {
      EXPECT_EQ(s, Status::Degenerate) << c;
      continue;
    }
    ASSERT_EQ(s, Status::Ok) << c;
    EXPECT_LT(std::min((f - h1).norm(), (f + h1).norm()), 1e-9) << c;
  }
}

TEST(LeastSquares9, CertifiedSolveMatchesTheSvdAndRefusesWhatItCannotCertify) {
  Rng rng(4242);
  const double noise_levels[] = {0, 1e-9, 1e-6, 1e-3, 1e-2, 3e-2};
  int accepted = 0, cases = 0;
  for (int c = 0; c < 600; ++c) {
    // Rows orthogonal to a random null vector h, plus noise: a DLT-like system.
    Vec9 h;
    for (int k = 0; k < 9; ++k) h(k) = rng.uniform(-1, 1);
    h.normalize();
    const double noise = noise_levels[c % 6];
    const int rows = 9 + (c % 7) * 17;  // 9 .. 111 rows
    LeastSquares9 ls;
    for (int r = 0; r < rows; ++r) {
      Vec9 row;
      for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
      row -= row.dot(h) * h;
      for (int k = 0; k < 9; ++k) row(k) += noise * rng.uniform(-1, 1);
      ls.add_row(row);
    }
    Vec9 f_svd, sv, f;
    ASSERT_EQ(ls.solve(f_svd, sv), Status::Ok);
    ++cases;
    const Status s = ls.solve_certified(f);
    if (s != Status::Ok) {
      EXPECT_EQ(s, Status::Degenerate);
      EXPECT_TRUE(f.isZero(0));
      // Refused: only when the smallest two singular values are not well apart.
      EXPECT_GT(sv(8) / sv(7), 0.05) << c;
      continue;
    }
    ++accepted;
    EXPECT_GT(sv(7), kDegeneracyTolerance * sv(0)) << c;  // what it accepts passes the rank test
    const Real d = std::min((f - f_svd).norm(), (f + f_svd).norm());
    EXPECT_LT(d, 1e-13 * (sv(0) / sv(7)) + 1e-14) << c << " noise " << noise;
    EXPECT_NEAR(f.norm(), 1, 1e-14);
  }
  EXPECT_GT(accepted, cases * 9 / 10);

  Vec9 f;
  // A double null space (rows orthogonal to two vectors): sigma_7 = 0, refused.
  {
    Vec9 h1, h2;
    for (int k = 0; k < 9; ++k) h1(k) = rng.uniform(-1, 1);
    for (int k = 0; k < 9; ++k) h2(k) = rng.uniform(-1, 1);
    h1.normalize();
    h2 -= h2.dot(h1) * h1;
    h2.normalize();
    LeastSquares9 ls;
    for (int r = 0; r < 30; ++r) {
      Vec9 row;
      for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
      row -= row.dot(h1) * h1 + row.dot(h2) * h2;
      ls.add_row(row);
    }
    EXPECT_EQ(ls.solve_certified(f), Status::Degenerate);
    EXPECT_TRUE(f.isZero(0));
  }
  // Random rows: no clear null direction (sigma_8 / sigma_7 near 1): refused, or the SVD's.
  for (int c = 0; c < 50; ++c) {
    LeastSquares9 ls;
    for (int r = 0; r < 12; ++r) {
      Vec9 row;
      for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
      ls.add_row(row);
    }
    Vec9 f_svd, sv;
    ASSERT_EQ(ls.solve(f_svd, sv), Status::Ok);
    if (ls.solve_certified(f) == Status::Ok) {
      EXPECT_LT(std::min((f - f_svd).norm(), (f + f_svd).norm()), 1e-12) << c;
    }
  }
  // Fewer than 9 rows: a zero diagonal entry.
  {
    LeastSquares9 ls;
    for (int r = 0; r < 8; ++r) {
      Vec9 row;
      for (int k = 0; k < 9; ++k) row(k) = rng.uniform(-1, 1);
      ls.add_row(row);
    }
    EXPECT_EQ(ls.solve_certified(f), Status::Degenerate);
  }
  // Not finite.
  {
    EXPECT_EQ(one_row_with(3, std::numeric_limits<Real>::quiet_NaN()).solve_certified(f), Status::NumericalFailure);
    EXPECT_TRUE(f.isZero(0));
  }
}

// Random bases for a matrix of prescribed singular values, A = U diag(sigma) V^T: U (rows x 9)
// with orthonormal columns, V (9 x 9) orthogonal, both from QR of Gaussian matrices.
namespace {
void random_singular_bases(std::mt19937& gen, int rows, Eigen::MatrixXd& U, Eigen::MatrixXd& V) {
  std::normal_distribution<double> normal(0, 1);
  Eigen::MatrixXd G(rows, 9), H(9, 9);
  for (int i = 0; i < rows; ++i)
    for (int k = 0; k < 9; ++k) G(i, k) = normal(gen);
  for (int i = 0; i < 9; ++i)
    for (int k = 0; k < 9; ++k) H(i, k) = normal(gen);
  U = Eigen::HouseholderQR<Eigen::MatrixXd>(G).householderQ() * Eigen::MatrixXd::Identity(rows, 9);
  V = Eigen::HouseholderQR<Eigen::MatrixXd>(H).householderQ();
}

// The rows of scale * U diag(sigma) V^T (random bases, above) folded into a LeastSquares9;
// V returned (its last column: the null vector to expect).
LeastSquares9 fold_spectrum(std::mt19937& gen, int rows, const Vec9& sigma, double scale, Eigen::MatrixXd& V) {
  Eigen::MatrixXd U;
  random_singular_bases(gen, rows, U, V);
  const Eigen::MatrixXd A = scale * (U * sigma.asDiagonal() * V.transpose());
  LeastSquares9 ls;
  for (int i = 0; i < rows; ++i) ls.add_row(A.row(i).transpose());
  return ls;
}
}  // namespace

// LeastSquares9::solve (one-sided Jacobi on R) against Eigen's two-sided JacobiSVD of the same
// R: the singular values to 1e-13 relative (Jacobi is accurate column by column), the null
// vector up to sign to eps sigma_0 / (sigma_7 - sigma_8), over spectra from well separated to a
// near double root, a double null space, a column of zeros, and scales 1e-60 .. 1e60.
TEST(LeastSquares9, SolveIsTheSingularValueDecompositionOfR) {
  std::mt19937 gen(99);
  for (int c = 0; c < 240; ++c) {
    const int rows = 9 + c % 30;
    Eigen::MatrixXd U, V;
    random_singular_bases(gen, rows, U, V);
    Vec9 sigma;
    for (int k = 0; k < 9; ++k) sigma(k) = std::pow(10.0, -6.0 * k / 8.0 * (c % 4));  // 1 .. 1e-18
    if (c % 5 == 1) sigma(8) = 0.98 * sigma(7);  // near double root
    if (c % 5 == 2) sigma(8) = 0;                // an exact null vector
    if (c % 5 == 3) sigma(7) = sigma(8) = 0;     // a double null space
    const double scale = (c % 3 == 0) ? 1.0 : (c % 3 == 1 ? 1e-60 : 1e60);
    Eigen::MatrixXd A = scale * (U * sigma.asDiagonal() * V.transpose());
    if (c % 5 == 4) A.col(c % 9).setZero();  // a zero column: e_k is a null vector
    LeastSquares9 ls;
    for (int i = 0; i < rows; ++i) ls.add_row(A.row(i).transpose());
    const Mat9 R = ls.R();
    ASSERT_TRUE(R.allFinite()) << c;
    const Eigen::JacobiSVD<Mat9> ref(R, Eigen::ComputeFullV);
    Vec9 f, sv;
    ASSERT_EQ(ls.solve(f, sv), Status::Ok) << c;
    const double s0 = ref.singularValues()(0);
    for (int k = 0; k < 9; ++k) {
      EXPECT_NEAR(sv(k), ref.singularValues()(k), 1e-13 * s0) << c << " k " << k;
      if (k > 0) {
        EXPECT_GE(sv(k - 1), sv(k)) << c;
      }
    }
    EXPECT_NEAR(f.norm(), 1, 1e-14) << c;
    const double gap = ref.singularValues()(7) - ref.singularValues()(8);
    if (gap > 1e-3 * s0) {
      const Vec9 v = ref.matrixV().col(8);
      EXPECT_LT(std::min((f - v).norm(), (f + v).norm()), 1e-14 * s0 / gap) << c;
    } else {
      EXPECT_LT((R * f).norm(), 1e-13 * s0 + ref.singularValues()(7) * 1.0001) << c;  // in the null space's span
    }
  }
  Vec9 f, sv;
  EXPECT_EQ(one_row_with(2, std::numeric_limits<Real>::infinity()).solve(f, sv), Status::NumericalFailure);
  EXPECT_TRUE(f.isZero(0));
  EXPECT_TRUE(sv.isZero(0));
}

// Noisy views often give sigma_8 (the residual) within a factor 2 of sigma_7: a contraction q
// = (sigma_8 / sigma_7)^2 between 1/4 and kCertifiedMaxContraction is iterated (it went to
// the SVD, ~90 k instructions, in about half the solves of the Monte Carlo's runs), the gap
// bounded on the iterate's orthogonal complement where removing a column is loose. Systems
// of a prescribed spectrum (A = U diag(sigma) V^T, rows of A folded): accepted, the SVD's
// vector, wherever (sigma_8 / sigma_7)^2 <= 1/4 with the rest well above, and in most cases up
// to the maximum contraction (the gap is a bound); refused whenever (sigma_8 / sigma_7)^2 is
// above it (no bound can then certify q).
TEST(LeastSquares9, CertifiedSolveIteratesASlowContractionAndRefusesBeyondTheMaximum) {
  std::mt19937 gen(2024);
  int slow_cases = 0, slow_accepted = 0;
  for (int c = 0; c < 300; ++c) {
    const int rows = 12 + c % 40;
    Eigen::MatrixXd U, V;
    random_singular_bases(gen, rows, U, V);
    const double q = 0.05 + 0.9 * (c % 100) / 100.0;  // (sigma_8 / sigma_7)^2 in [0.05, 0.95)
    Vec9 sigma;
    for (int k = 0; k < 7; ++k) sigma(k) = 40.0 / (k + 1);  // 40 .. 5.7: well above sigma_7
    sigma(7) = 1;
    sigma(8) = std::sqrt(q);
    const Eigen::MatrixXd A = U * sigma.asDiagonal() * V.transpose();
    LeastSquares9 ls;
    for (int i = 0; i < rows; ++i) ls.add_row(A.row(i).transpose());
    Vec9 f_svd, sv, f;
    ASSERT_EQ(ls.solve(f_svd, sv), Status::Ok);
    const Status s = ls.solve_certified(f);
    if (q > LeastSquares9::kCertifiedMaxContraction) {
      EXPECT_EQ(s, Status::Degenerate) << c << " q " << q;  // q = mu / g >= (sigma_8 / sigma_7)^2
      continue;
    }
    if (q > 0.25) ++slow_cases;
    if (s != Status::Ok) {
      EXPECT_EQ(s, Status::Degenerate) << c;
      EXPECT_GT(q, 0.25) << c;  // the fast cases are certified
      continue;
    }
    if (q > 0.25) ++slow_accepted;
    const Real d = std::min((f - f_svd).norm(), (f + f_svd).norm());
    EXPECT_LT(d, 1e-13) << c << " q " << q;
    const Vec9 v = V.col(8);
    EXPECT_LT(std::min((f - v).norm(), (f + v).norm()), 1e-12) << c << " q " << q;
  }
  std::printf("slow contractions (1/4 < q <= max): %d, certified %d\n", slow_cases, slow_accepted);
  EXPECT_GT(slow_cases, 100);
  EXPECT_GE(slow_accepted, slow_cases * 2 / 3);  // 106 of 150 here; 0 with a maximum of 1/4
}

// The hand-over (LeastSquares9::kCertifiedHandOverSteps): a well-conditioned system whose
// contraction is slow, (sigma_8 / sigma_7)^2 in [0.35, 0.7) with sigma_7 / sigma_0 = 0.1 (a
// noisy view's 8-point fit), has more than 20 steps left; the normal equations' bound holds
// there by far, so the certified solve refuses at once and solve_rank8() returns the normal
// equations' vector bit for bit. A fast contraction (q = 0.01) stays certified; so does a
// slow one where the normal equations' bound is not met by a factor 2 (sigma_7 / sigma_0 =
// 1/40: CertifiedSolveIteratesASlowContractionAndRefusesBeyondTheMaximum).
TEST(LeastSquares9, CertifiedSolveHandsSlowContractionsToTheNormalEquations) {
  std::mt19937 gen(777);
  for (int c = 0; c < 150; ++c) {
    const bool fast = c % 3 == 0;
    const double q = fast ? 0.01 : 0.35 + 0.35 * (c % 50) / 50.0;
    Vec9 sigma;
    for (int k = 0; k < 7; ++k) sigma(k) = 1.0 / (1 + 0.7 * k);
    sigma(7) = 0.1;
    sigma(8) = std::sqrt(q) * sigma(7);
    const double scale = (c % 4 == 1) ? 1e-30 : (c % 4 == 2 ? 1e30 : 1.0);
    Eigen::MatrixXd V;
    const LeastSquares9 ls = fold_spectrum(gen, 12 + c % 40, sigma, scale, V);
    Vec9 f_certified, f_normal, f_rank8;
    const Status s = ls.solve_certified(f_certified);
    ASSERT_EQ(ls.solve_normal_equations(f_normal), Status::Ok) << c;
    ASSERT_EQ(ls.solve_rank8(false, f_rank8), Status::Ok) << c;
    const Vec9 v = V.col(8);
    if (fast) {
      ASSERT_EQ(s, Status::Ok) << c;
      EXPECT_TRUE((f_rank8.array() == f_certified.array()).all()) << c;
      EXPECT_LT(std::min((f_certified - v).norm(), (f_certified + v).norm()), 1e-12) << c;
      continue;
    }
    EXPECT_EQ(s, Status::Degenerate) << c << " q " << q;
    EXPECT_TRUE(f_certified.isZero(0)) << c;
    EXPECT_TRUE((f_rank8.array() == f_normal.array()).all()) << c << ": solve_rank8 took another path";
    EXPECT_LT(std::min((f_rank8 - v).norm(), (f_rank8 + v).norm()), 1e-10) << c;
  }
}

// LeastSquares9::solve_normal_equations, the step between solve_certified() and the SVD:
// systems of a prescribed spectrum A = U diag(sigma) V^T (rows folded). Well conditioned with
// sigma_8 up to 0.95 sigma_7 (the certified solve gives up beyond q = 0.7): accepted, and
// its vector is the SVD's and V's last column to the documented angle bound (asserted at the
// bound computed from the true spectrum, and below 1e-10); an exact null vector likewise.
// Where the bound cannot hold (sigma_7 / sigma_0 = 1e-6, or sigma_8 = (1 - 1e-9) sigma_7),
// rank 7, no rows: refused (the SVD decides); not finite: NumericalFailure. solve_rank8()
// takes it where the certified solve refuses (bit for bit its answer).
TEST(LeastSquares9, NormalEquationsSolveIsTheNullVectorWhereItsAngleBoundHolds) {
  std::mt19937 gen(4242);
  const double eps = std::numeric_limits<double>::epsilon();
  int accepted = 0, via_rank8 = 0;
  for (int c = 0; c < 200; ++c) {
    const int kind = c % 5;  // 0-2 well conditioned, 3 ill conditioned, 4 near double root
    const double q = 0.05 + 0.85 * (c % 50) / 50.0;  // (sigma_8 / sigma_7)^2 in [0.05, 0.9)
    Vec9 sigma;
    for (int k = 0; k < 7; ++k) sigma(k) = 1.0 / (1 + 0.7 * k);  // 1 .. 0.19
    sigma(7) = kind == 3 ? 1e-6 : 0.1;
    sigma(8) = kind == 4 ? (1 - 1e-9) * sigma(7) : std::sqrt(q) * sigma(7);
    if (kind == 2 && c % 10 == 2) sigma(8) = 0;  // an exact null vector
    const double scale = (c % 3 == 0) ? 1.0 : (c % 3 == 1 ? 1e-30 : 1e30);
    Eigen::MatrixXd V;
    const LeastSquares9 ls = fold_spectrum(gen, 12 + c % 40, sigma, scale, V);
    Vec9 f;
    const Status s = ls.solve_normal_equations(f);
    // The documented bound, from the true spectrum (||R||_F^2 = sum sigma^2).
    const double r_norm2 = scale * scale * sigma.squaredNorm();
    const double err = LeastSquares9::kNormalEquationsErrorFactor * eps * r_norm2;
    const double gap = scale * scale * (sigma(7) * sigma(7) - sigma(8) * sigma(8)) - 2 * err;
    if (kind >= 3) {
      EXPECT_EQ(s, Status::Degenerate) << c << " kind " << kind;  // err / gap far above 1e-10
      EXPECT_TRUE(f.isZero(0)) << c;
      continue;
    }
    ASSERT_GT(gap, 0) << c;
    ASSERT_LT(err / gap, 0.5 * LeastSquares9::kNormalEquationsMaxAngle) << c;  // inside the bound
    ASSERT_EQ(s, Status::Ok) << c << " q " << q;
    ++accepted;
    EXPECT_NEAR(f.norm(), 1, 1e-14) << c;
    const Vec9 v = V.col(8);
    const double angle = std::min((f - v).norm(), (f + v).norm());
    EXPECT_LE(angle, err / gap + 1e-14) << c << " q " << q;
    EXPECT_LT(angle, 1e-10) << c;
    Vec9 f_svd, sv;
    ASSERT_EQ(ls.solve(f_svd, sv), Status::Ok) << c;
    EXPECT_LT(std::min((f - f_svd).norm(), (f + f_svd).norm()), 1e-10) << c;
    Vec9 f_certified, f_rank8;
    if (ls.solve_certified(f_certified) != Status::Ok) {  // q beyond what the certified solve takes
      ASSERT_EQ(ls.solve_rank8(false, f_rank8), Status::Ok) << c;
      EXPECT_TRUE((f_rank8.array() == f.array()).all()) << c << ": solve_rank8 took another path";
      ++via_rank8;
    }
  }
  EXPECT_EQ(accepted, 120);
  EXPECT_GT(via_rank8, 10);
  std::printf("accepted %d, of which solve_rank8 took %d past the certified solve\n", accepted, via_rank8);
  // Rank 7 and an empty system: refused; not finite: NumericalFailure.
  {
    Eigen::MatrixXd U, V;
    random_singular_bases(gen, 20, U, V);
    Vec9 sigma;
    for (int k = 0; k < 9; ++k) sigma(k) = k < 7 ? 1.0 / (1 + k) : 0.0;
    const Eigen::MatrixXd A = U * sigma.asDiagonal() * V.transpose();
    LeastSquares9 rank7;
    for (int i = 0; i < 20; ++i) rank7.add_row(A.row(i).transpose());
    Vec9 f;
    EXPECT_EQ(rank7.solve_normal_equations(f), Status::Degenerate);
    EXPECT_EQ(LeastSquares9().solve_normal_equations(f), Status::Degenerate);
    EXPECT_EQ(one_row_with(4, std::numeric_limits<Real>::quiet_NaN()).solve_normal_equations(f),
              Status::NumericalFailure);
    EXPECT_TRUE(f.isZero(0));
  }
}

// RANSAC of a homography with 25 % wrong tracks: the wrong ones are flagged, the refit on the
// inliers changes the model; RobustParams::refit_min_inliers above the best sample's count
// skips the refit (the same samples are drawn: the model is the best sample's, with no more
// inliers than after the refit).
// Every `period`-th point (index period-1, 2 period-1, ...) a wrong track, uniform in
// [-0.5, 0.5]^2; the others with `sigma` (2e-4 unless told) of Gaussian noise a coordinate.
void corrupt_tracks(Rng& rng, int period, std::vector<Vec2>& xb, Real sigma = 2e-4) {
  for (size_t i = 0; i < xb.size(); ++i) {
    if (static_cast<int>(i) % period == period - 1) {
      xb[i] = rng.uniform_vec2(-0.5, 0.5, -0.5, 0.5);
    } else {
      const Real du = rng.gauss(sigma);
      const Real dv = rng.gauss(sigma);
      xb[i] += Vec2(du, dv);
    }
  }
}

// RANSAC as these tests run it: threshold 2e-3 (normalized coordinates), the generator seeded
// with `seed`, the other parameters at their defaults; the flags end in ws.best_inlier.
geometry::RobustFit run_ransac(geometry::RobustModel kind, const std::vector<Vec2>& xa, const std::vector<Vec2>& xb,
                               std::uint64_t seed, geometry::RobustWorkspace<64>& ws, Count refit_min_inliers = 0,
                               bool all_points_first = false, std::uint32_t* next_draw = nullptr,
                               const ConditionedFundamental* all_points_fit = nullptr) {
  geometry::RobustScratch scratch = ws.scratch();
  geometry::RobustParams p;
  p.threshold = 2e-3;
  p.refit_min_inliers = refit_min_inliers;
  p.all_points_first = all_points_first;
  p.all_points_fit = all_points_fit;
  math::Pcg32 rng(seed);
  const geometry::RobustFit fit =
      geometry::ransac_fit(kind, xa.data(), xb.data(), static_cast<Count>(xa.size()), p, rng, scratch);
  if (next_draw != nullptr) *next_draw = rng.next();
  return fit;
}

TEST(RansacFit, FlagsOutliersAndRefitsOnlyAboveRefitMinInliers) {
  Rng rng(77);
  int scenes = 0;
  for (int c = 0; c < 20 && scenes < 10; ++c) {
    PlanarScene sc;
    if (!make_planar_scene(rng, 40, 0, sc)) continue;
    ++scenes;
    std::vector<Vec2> xb = sc.xb;
    corrupt_tracks(rng, 4, xb);
    geometry::RobustWorkspace<64> ws;
    const geometry::RobustFit fit = run_ransac(geometry::RobustModel::Homography, sc.xa, xb, 1234 + c, ws);
    int wrong_kept = 0, right_lost = 0;
    for (int i = 0; i < 40; ++i) {
      const Real true_err = transfer_error(fit.M, sc.xa[i], sc.xb[i]);
      if (i % 4 == 3 && ws.best_inlier[i] && (xb[i] - sc.xb[i]).norm() > 1e-2) ++wrong_kept;
      if (i % 4 != 3 && !ws.best_inlier[i]) ++right_lost;
      if (i % 4 != 3) {
        EXPECT_LT(true_err, 2e-3) << c << " " << i;
      }
    }
    EXPECT_EQ(wrong_kept, 0) << c;
    EXPECT_LE(right_lost, 1) << c;
    const geometry::RobustFit sample = run_ransac(geometry::RobustModel::Homography, sc.xa, xb, 1234 + c, ws, 41);
    EXPECT_EQ(sample.iterations, fit.iterations);
    EXPECT_LE(sample.inliers, fit.inliers);
    Mat3 a = fit.M / fit.M.norm(), b = sample.M / sample.M.norm();
    if (a.cwiseProduct(b).sum() < 0) b = -b;
    EXPECT_GT((a - b).norm(), 1e-12) << c << ": the refit did not change the model";
  }
  EXPECT_GE(scenes, 5);
}

// Two random views of n points in a 1 m box 3-6 m away (the general case); false when a point
// projects behind a camera. The second camera and the points, when asked for.
bool general_view_pair(Rng& rng, int n, std::vector<Vec2>& xa, std::vector<Vec2>& xb, Pose* b_out = nullptr,
                       std::vector<Vec3>* X_out = nullptr) {
  const Pose a = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  const Pose b = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  const std::vector<Vec3> X = random_points_in_box(rng, n, 1.0);
  xa.assign(static_cast<size_t>(n), Vec2::Zero());
  xb.assign(static_cast<size_t>(n), Vec2::Zero());
  bool ok = true;
  for (int i = 0; i < n; ++i) ok = ok && project(a, X[i], xa[i]) && project(b, X[i], xb[i]);
  if (b_out != nullptr) *b_out = b;
  if (X_out != nullptr) *X_out = X;
  return ok;
}

TEST(RansacFit, StopsAtTheFirstSampleWhoseModelHasEveryPointAnInlier) {
  // Noise-free, no outlier: the first sample's model explains all n points and no later one
  // can replace it (that takes more inliers), so the run ends there, below min_iterations
  // (20), and the result is the least-squares refit on all n points, bit for bit. With
  // outliers, the budget runs as before (at least min_iterations).
  Rng rng(79);
  int planar = 0, general = 0;
  for (int c = 0; c < 40 && (planar < 5 || general < 5); ++c) {
    PlanarScene sc;
    if (planar < 5 && make_planar_scene(rng, 30, 0, sc)) {
      ++planar;
      geometry::RobustWorkspace<64> ws;
      const geometry::RobustFit h = run_ransac(geometry::RobustModel::Homography, sc.xa, sc.xb, 300 + c, ws);
      EXPECT_EQ(h.inliers, 30) << c;
      EXPECT_EQ(h.iterations, 1) << c;
      Mat3 H_all;
      ASSERT_EQ(estimate_homography_dlt(sc.xa.data(), sc.xb.data(), 30, H_all), Status::Ok);
      EXPECT_TRUE((H_all.array() == h.M.array()).all()) << c;
      std::vector<Vec2> xb = sc.xb;
      corrupt_tracks(rng, 5, xb);
      const geometry::RobustFit ho = run_ransac(geometry::RobustModel::Homography, sc.xa, xb, 300 + c, ws);
      EXPECT_LT(ho.inliers, 30) << c;
      EXPECT_GE(ho.iterations, geometry::RobustParams{}.min_iterations) << c;
    }
    std::vector<Vec2> xa, xb;
    if (!general_view_pair(rng, 40, xa, xb) || general >= 5) continue;
    ++general;
    geometry::RobustWorkspace<64> ws;
    const geometry::RobustFit f = run_ransac(geometry::RobustModel::Fundamental, xa, xb, 400 + c, ws);
    EXPECT_EQ(f.inliers, 40) << c;
    EXPECT_EQ(f.iterations, 1) << c;
    Mat3 F_all;
    ASSERT_EQ(estimate_fundamental_8pt(xa.data(), xb.data(), 40, F_all), Status::Ok);
    EXPECT_TRUE((F_all.array() == f.M.array()).all()) << c;
    corrupt_tracks(rng, 6, xb);
    const geometry::RobustFit fo = run_ransac(geometry::RobustModel::Fundamental, xa, xb, 400 + c, ws);
    EXPECT_LT(fo.inliers, 40) << c;
    EXPECT_GE(fo.iterations, geometry::RobustParams{}.min_iterations) << c;
  }
  EXPECT_EQ(planar, 5);
  EXPECT_EQ(general, 5);
}

TEST(RansacFit, AllPointsFirstTakesTheLeastSquaresModelOnlyWhenItExplainsEveryPoint) {
  // RobustParams::all_points_first: where the least-squares model of all n points has them all
  // as inliers (noisy tracks, no wrong one) it is the result, bit for bit that estimator's on
  // all n (F: with its conditioned form, reusable), with no sample drawn (iterations 0, the
  // generator untouched). Where it does not (wrong tracks), the run is the run without the
  // option, bit for bit: same samples, model, flags and iterations.
  Rng rng(81);
  int planar = 0, general = 0;
  const auto same = [](const Mat3& a, const Mat3& b) { return (a.array() == b.array()).all(); };
  // With wrong tracks: the run with the option is the run without it.
  const auto expect_the_plain_run = [&](geometry::RobustModel kind, const std::vector<Vec2>& xa,
                                        const std::vector<Vec2>& xb, std::uint64_t seed, int c) {
    geometry::RobustWorkspace<64> ws, ws_plain;
    const geometry::RobustFit with = run_ransac(kind, xa, xb, seed, ws, 0, true);
    const geometry::RobustFit without = run_ransac(kind, xa, xb, seed, ws_plain);
    EXPECT_LT(with.inliers, static_cast<Count>(xa.size())) << c;
    EXPECT_EQ(with.inliers, without.inliers) << c;
    EXPECT_EQ(with.iterations, without.iterations) << c;
    EXPECT_TRUE(same(with.M, without.M)) << c;
    for (size_t i = 0; i < xa.size(); ++i) EXPECT_EQ(ws.best_inlier[i], ws_plain.best_inlier[i]) << c << " " << i;
  };
  for (int c = 0; c < 40 && (planar < 5 || general < 5); ++c) {
    PlanarScene sc;
    if (planar < 5 && make_planar_scene(rng, 30, 0, sc)) {
      ++planar;
      std::vector<Vec2> xb = sc.xb;
      for (Vec2& x : xb) x += Vec2(rng.gauss(2e-4), rng.gauss(2e-4));
      geometry::RobustWorkspace<64> ws;
      std::uint32_t draw = 0;
      const geometry::RobustFit h = run_ransac(geometry::RobustModel::Homography, sc.xa, xb, 500 + c, ws, 0, true, &draw);
      EXPECT_EQ(h.inliers, 30) << c;
      EXPECT_EQ(h.iterations, 0) << c;
      EXPECT_EQ(draw, math::Pcg32(500 + c).next()) << c << ": a sample was drawn";
      Mat3 H_all;
      ASSERT_EQ(estimate_homography_dlt(sc.xa.data(), xb.data(), 30, H_all), Status::Ok);
      EXPECT_TRUE(same(H_all, h.M)) << c;
      for (int i = 0; i < 30; ++i) EXPECT_EQ(ws.best_inlier[i], 1) << c << " " << i;
      corrupt_tracks(rng, 5, xb);
      expect_the_plain_run(geometry::RobustModel::Homography, sc.xa, xb, 500 + c, c);
    }
    std::vector<Vec2> xa, xb;
    if (!general_view_pair(rng, 40, xa, xb) || general >= 5) continue;
    ++general;
    for (Vec2& x : xb) x += Vec2(rng.gauss(2e-4), rng.gauss(2e-4));
    geometry::RobustWorkspace<64> ws;
    std::uint32_t draw = 0;
    const geometry::RobustFit f = run_ransac(geometry::RobustModel::Fundamental, xa, xb, 600 + c, ws, 0, true, &draw);
    EXPECT_EQ(f.inliers, 40) << c;
    EXPECT_EQ(f.iterations, 0) << c;
    EXPECT_EQ(draw, math::Pcg32(600 + c).next()) << c << ": a sample was drawn";
    ConditionedFundamental cf;
    ASSERT_EQ(estimate_fundamental_8pt_conditioned(xa.data(), xb.data(), 40, cf), Status::Ok);
    Mat3 F_all;
    ASSERT_EQ(decondition_fundamental(cf, F_all), Status::Ok);
    EXPECT_TRUE(same(F_all, f.M)) << c;
    EXPECT_TRUE(f.cf_is_of_the_inliers) << c;
    EXPECT_TRUE(same(cf.F_hat, f.cf.F_hat)) << c;
    for (int i = 0; i < 40; ++i) EXPECT_EQ(ws.best_inlier[i], 1) << c << " " << i;
    corrupt_tracks(rng, 6, xb);
    expect_the_plain_run(geometry::RobustModel::Fundamental, xa, xb, 600 + c, c);
  }
  EXPECT_EQ(planar, 5);
  EXPECT_EQ(general, 5);
}

// RobustParams::all_points_fit: the caller's 8-point fit of the same n points (the navigator's
// selection view at a set change) replaces the run's own all-points fit, with the same result
// bit for bit: the same model, flags, iterations and samples drawn, with wrong tracks (the run
// goes on to its samples) and without (the fit is the result). It is the given fit that is
// taken (one of points moved by 1e-6: the result is that one's model, not a fit of xb), and a
// homography run ignores it.
TEST(RansacFit, AGivenAllPointsFitIsTakenInPlaceOfTheRunsOwn) {
  Rng rng(83);
  const auto same = [](const Mat3& a, const Mat3& b) { return (a.array() == b.array()).all(); };
  const auto run = [](geometry::RobustModel kind, const std::vector<Vec2>& xa, const std::vector<Vec2>& xb,
                      std::uint64_t seed, const ConditionedFundamental* given, geometry::RobustWorkspace<64>& ws,
                      std::uint32_t& next_draw) { return run_ransac(kind, xa, xb, seed, ws, 0, true, &next_draw, given); };
  int views = 0;
  for (int c = 0; c < 40 && views < 5; ++c) {
    std::vector<Vec2> xa, xb;
    if (!general_view_pair(rng, 40, xa, xb)) continue;
    ++views;
    for (Vec2& x : xb) x += Vec2(rng.gauss(2e-4), rng.gauss(2e-4));
    for (const bool wrong_tracks : {false, true}) {
      if (wrong_tracks) corrupt_tracks(rng, 6, xb);
      ConditionedFundamental cf;
      ASSERT_EQ(estimate_fundamental_8pt_conditioned(xa.data(), xb.data(), 40, cf), Status::Ok);
      geometry::RobustWorkspace<64> ws_given, ws_own;
      std::uint32_t draw_given = 0, draw_own = 0;
      const geometry::RobustFit given =
          run(geometry::RobustModel::Fundamental, xa, xb, 700 + c, &cf, ws_given, draw_given);
      const geometry::RobustFit own = run(geometry::RobustModel::Fundamental, xa, xb, 700 + c, nullptr, ws_own, draw_own);
      EXPECT_EQ(given.inliers, own.inliers) << c;
      EXPECT_EQ(given.iterations, own.iterations) << c;
      EXPECT_EQ(draw_given, draw_own) << c << ": other samples drawn";
      EXPECT_TRUE(same(given.M, own.M)) << c;
      EXPECT_TRUE(same(given.cf.F_hat, own.cf.F_hat)) << c;
      EXPECT_EQ(given.cf_is_of_the_inliers, own.cf_is_of_the_inliers) << c;
      for (int i = 0; i < 40; ++i) EXPECT_EQ(ws_given.best_inlier[i], ws_own.best_inlier[i]) << c << " " << i;
      if (wrong_tracks) {
        EXPECT_LT(given.inliers, 40) << c;
        EXPECT_GT(given.iterations, 0) << c;
        continue;
      }
      EXPECT_EQ(given.inliers, 40) << c;
      EXPECT_EQ(given.iterations, 0) << c;
      // The fit of points 1e-6 away still explains every point: it is the result.
      std::vector<Vec2> xb_moved = xb;
      for (Vec2& x : xb_moved) x += Vec2(rng.gauss(1e-6), rng.gauss(1e-6));
      ConditionedFundamental cf_moved;
      ASSERT_EQ(estimate_fundamental_8pt_conditioned(xa.data(), xb_moved.data(), 40, cf_moved), Status::Ok);
      Mat3 F_moved;
      ASSERT_EQ(decondition_fundamental(cf_moved, F_moved), Status::Ok);
      ASSERT_FALSE(same(F_moved, own.M)) << c;
      geometry::RobustWorkspace<64> ws_moved;
      std::uint32_t draw_moved = 0;
      const geometry::RobustFit moved =
          run(geometry::RobustModel::Fundamental, xa, xb, 700 + c, &cf_moved, ws_moved, draw_moved);
      EXPECT_EQ(moved.inliers, 40) << c;
      EXPECT_TRUE(same(moved.M, F_moved)) << c;
      // A homography run fits its own model: the given F is not one.
      geometry::RobustWorkspace<64> ws_h, ws_h_own;
      std::uint32_t draw_h = 0, draw_h_own = 0;
      const geometry::RobustFit h = run(geometry::RobustModel::Homography, xa, xb, 800 + c, &cf, ws_h, draw_h);
      const geometry::RobustFit h_own = run(geometry::RobustModel::Homography, xa, xb, 800 + c, nullptr, ws_h_own, draw_h_own);
      EXPECT_TRUE(same(h.M, h_own.M)) << c;
      EXPECT_EQ(h.inliers, h_own.inliers) << c;
      EXPECT_EQ(draw_h, draw_h_own) << c;
    }
  }
  EXPECT_EQ(views, 5);
}

// RobustParams::prior, as the navigator uses it: last frame's F, the second camera 1 cm and
// 0.3 deg away from this frame's. Scored and refit on its inliers before any sample, it is
// (1) the result when its refit explains every point, with no sample drawn; (2) with a third of
// the tracks wrong and 3 samples (each all-inlier with probability 0.04), the model that flags
// every wrong track and keeps the right ones, where the same 3 samples alone keep fewer;
// (3) a wrong prior (F with two columns swapped) is beaten by the samples of the full budget:
// the wrong tracks are still flagged.
TEST(RansacFit, APriorIsRefitOnItsInliersAndASampleMustBeatIt) {
  Rng rng(83);
  int scenes = 0, helped = 0;
  for (int c = 0; c < 40 && scenes < 10; ++c) {
    std::vector<Vec2> xa, xb, xb_last(48);
    Pose b;
    std::vector<Vec3> X;
    bool ok = general_view_pair(rng, 48, xa, xb, &b, &X);
    Pose b_last = b;  // a frame earlier
    b_last.ctw += Vec3(0.01, -0.004, 0.006);
    b_last.cRw = Eigen::AngleAxis<Real>(0.3 * M_PI / 180, Vec3(0.3, 1, 0.2).normalized()).toRotationMatrix() * b.cRw;
    for (int i = 0; i < 48; ++i) ok = ok && project(b_last, X[i], xb_last[i]);
    if (!ok) continue;
    ++scenes;
    Mat3 F_last, F_true;
    ASSERT_EQ(estimate_fundamental_8pt(xa.data(), xb_last.data(), 48, F_last), Status::Ok);
    ASSERT_EQ(estimate_fundamental_8pt(xa.data(), xb.data(), 48, F_true), Status::Ok);
    for (Vec2& x : xb) x += Vec2(rng.gauss(2e-4), rng.gauss(2e-4));
    geometry::RobustParams p;
    p.threshold = 2e-3;
    p.prior = &F_last;
    geometry::RobustWorkspace<64> ws;
    geometry::RobustScratch scratch = ws.scratch();

    // (1) Noisy tracks, none wrong: the prior's refit, no sample.
    math::Pcg32 g1(700 + c);
    const geometry::RobustFit f1 = geometry::ransac_fit(geometry::RobustModel::Fundamental, xa.data(), xb.data(), 48, p, g1, scratch);
    EXPECT_EQ(f1.inliers, 48) << c;
    EXPECT_EQ(f1.iterations, 0) << c;
    EXPECT_EQ(g1.next(), math::Pcg32(700 + c).next()) << c << ": a sample was drawn";
    EXPECT_GT((f1.M / f1.M.norm() - F_last / F_last.norm()).norm() *
                  (f1.M / f1.M.norm() + F_last / F_last.norm()).norm(), 1e-12) << c << ": not refit";

    // (2) A third of the tracks wrong, 3 samples. (A wrong track that happens to fall on its
    // epipolar line is an inlier of the true F too: only the others count as wrong; one of them
    // near its line may still pass the estimated F's test, with or without a prior.)
    corrupt_tracks(rng, 3, xb);
    std::uint8_t on_true_f[48];
    geometry::score_model(geometry::RobustModel::Fundamental, F_true, xa.data(), xb.data(), 48, p.threshold, on_true_f);
    p.max_iterations = 3;
    p.min_iterations = 3;
    math::Pcg32 g2(800 + c);
    const geometry::RobustFit f2 = geometry::ransac_fit(geometry::RobustModel::Fundamental, xa.data(), xb.data(), 48, p, g2, scratch);
    // Wrong tracks kept and right ones lost by the flags in ws.best_inlier.
    const auto flag_errors = [&](int& wrong_kept, int& right_lost) {
      wrong_kept = right_lost = 0;
      for (int i = 0; i < 48; ++i) {
        if (i % 3 == 2 && ws.best_inlier[i] && !on_true_f[i]) ++wrong_kept;
        if (i % 3 != 2 && !ws.best_inlier[i]) ++right_lost;
      }
    };
    int wrong_kept = 0, right_lost = 0;
    flag_errors(wrong_kept, right_lost);
    EXPECT_LE(wrong_kept, 1) << c;
    EXPECT_LE(right_lost, 1) << c;
    geometry::RobustParams p_alone = p;
    p_alone.prior = nullptr;
    math::Pcg32 g3(800 + c);
    const geometry::RobustFit alone = geometry::ransac_fit(geometry::RobustModel::Fundamental, xa.data(), xb.data(), 48, p_alone, g3, scratch);
    EXPECT_LE(alone.inliers, f2.inliers) << c;
    helped += alone.inliers < f2.inliers;

    // (3) A wrong prior and the full budget: the tracks flagged as without a prior.
    Mat3 F_other = F_last;
    F_other.col(0).swap(F_other.col(2));
    geometry::RobustParams p_wrong;
    p_wrong.threshold = 2e-3;
    p_wrong.prior = &F_other;
    math::Pcg32 g4(900 + c);
    const geometry::RobustFit f4 = geometry::ransac_fit(geometry::RobustModel::Fundamental, xa.data(), xb.data(), 48, p_wrong, g4, scratch);
    EXPECT_GE(f4.iterations, p_wrong.min_iterations) << c;
    flag_errors(wrong_kept, right_lost);
    EXPECT_LE(wrong_kept, 1) << c;
    EXPECT_LE(right_lost, 2) << c;
  }
  EXPECT_EQ(scenes, 10);
  EXPECT_GE(helped, 8);  // 3 samples alone rarely find the 32 right tracks
}

TEST(RansacFit, ALocalRefitLetsTheAdaptiveStopCountTheRefitsInliers) {
  // RobustParams::local_refit: the first sample that becomes the best model with >= half the
  // points is refit at once. An 8-point sample's F in noise (a quarter of the threshold a
  // coordinate, as 0.5 px against the navigator's 2 px) takes ~3/4 of the right tracks, its
  // refit nearly all, so the adaptive stop (confidence 0.99, from 5 samples: the navigator's
  // RANSAC) comes after fewer samples, never more, with the wrong tracks flagged as well.
  Rng rng(84);
  int scenes = 0, fewer = 0, samples_lo = 0, samples_plain = 0;
  for (int c = 0; c < 40 && scenes < 20; ++c) {
    std::vector<Vec2> xa, xb;
    if (!general_view_pair(rng, 64, xa, xb)) continue;
    ++scenes;
    std::vector<Vec2> x_true = xb;
    corrupt_tracks(rng, 20, xb, 5e-4);  // 3 wrong tracks of 64
    geometry::RobustParams p;
    p.threshold = 2e-3;
    p.confidence = 0.99;
    p.min_iterations = 5;
    geometry::RobustWorkspace<64> ws;
    geometry::RobustScratch scratch = ws.scratch();
    math::Pcg32 g_plain(1000 + c);
    const geometry::RobustFit plain =
        geometry::ransac_fit(geometry::RobustModel::Fundamental, xa.data(), xb.data(), 64, p, g_plain, scratch);
    std::uint8_t plain_flags[64];
    std::memcpy(plain_flags, ws.best_inlier, 64);
    p.local_refit = true;
    math::Pcg32 g_lo(1000 + c);
    const geometry::RobustFit lo =
        geometry::ransac_fit(geometry::RobustModel::Fundamental, xa.data(), xb.data(), 64, p, g_lo, scratch);
    EXPECT_LE(lo.iterations, plain.iterations) << c;
    EXPECT_GE(lo.iterations, p.min_iterations) << c;  // wrong tracks: no model takes all 64
    fewer += lo.iterations < plain.iterations;
    samples_lo += lo.iterations;
    samples_plain += plain.iterations;
    // (A wrong track that falls near its epipolar line is an inlier of the true F too: only
    // the others count as wrong.)
    Mat3 F_true;
    ASSERT_EQ(estimate_fundamental_8pt(xa.data(), x_true.data(), 64, F_true), Status::Ok);
    std::uint8_t on_true_f[64];
    geometry::score_model(geometry::RobustModel::Fundamental, F_true, xa.data(), xb.data(), 64, p.threshold, on_true_f);
    int wrong_kept = 0, right_lost = 0, plain_wrong_kept = 0, plain_right_lost = 0;
    for (int i = 0; i < 64; ++i) {
      const bool wrong = (xb[i] - x_true[i]).norm() > 1e-2 && !on_true_f[i];
      const bool right = (xb[i] - x_true[i]).norm() < 1e-2;
      wrong_kept += wrong && ws.best_inlier[i];
      right_lost += right && !ws.best_inlier[i];
      plain_wrong_kept += wrong && plain_flags[i];
      plain_right_lost += right && !plain_flags[i];
    }
    // As well as without it (here the same: 61 inliers, or 62 where both keep one wrong track).
    EXPECT_LE(wrong_kept, plain_wrong_kept) << c;
    EXPECT_LE(wrong_kept, 1) << c;
    EXPECT_LE(right_lost, plain_right_lost) << c;
    EXPECT_GE(lo.inliers, plain.inliers) << c;
  }
  EXPECT_EQ(scenes, 20);
  EXPECT_GE(fewer, 10) << samples_lo << " samples against " << samples_plain;
  std::printf("[local refit] %d scenes: %d samples with the local refit, %d without\n", scenes, samples_lo,
              samples_plain);
}

// What RobustFit::cf_is_of_the_inliers promises: fit.cf is estimate_fundamental_8pt_conditioned()
// of the correspondences flagged in ws.best_inlier (index order), bit for bit, and fit.M its
// de-conditioned F. `what` names the run in the failure messages.
void expect_cf_of_the_flagged_inliers(const std::vector<Vec2>& xa, const std::vector<Vec2>& xb,
                                      const geometry::RobustWorkspace<64>& ws, const geometry::RobustFit& fit,
                                      const std::string& what) {
  std::vector<Vec2> ia, ib;
  for (size_t i = 0; i < xa.size(); ++i)
    if (ws.best_inlier[i]) {
      ia.push_back(xa[i]);
      ib.push_back(xb[i]);
    }
  ConditionedFundamental cf;
  ASSERT_EQ(estimate_fundamental_8pt_conditioned(ia.data(), ib.data(), static_cast<Count>(ia.size()), cf),
            Status::Ok) << what;
  EXPECT_TRUE((cf.F_hat.array() == fit.cf.F_hat.array()).all()) << what;
  EXPECT_EQ(cf.ca.scale, fit.cf.ca.scale) << what;
  EXPECT_EQ(cf.cb.centroid, fit.cf.cb.centroid) << what;
  Mat3 F;
  ASSERT_EQ(decondition_fundamental(fit.cf, F), Status::Ok) << what;
  EXPECT_TRUE((F.array() == fit.M.array()).all()) << what;
}

TEST(RansacFit, CfIsOfTheInliersOnlyWhileItDescribesTheBestModel) {
  // RobustFit::cf_is_of_the_inliers promises that cf is the 8-point estimate of the flagged
  // inliers and fit.M its de-conditioned F. A refit made during the run (the prior's, or the
  // local refit's) sets it; a sample that beats that refit replaces the model, and when the
  // final refit of that sample is not kept (fewer inliers) the flag must be down too. Checked
  // over 9000 noisy runs (noise half the threshold) with a prior, with the local refit and with
  // neither. Without that reset the local refit's runs of scenes 2468 and 2900 fail: a sample
  // beat the local refit, its own refit was refused, and cf was still the local refit's (in
  // the navigator's noisy recordings 0-3 of ~370 F runs a run: a corr_cf_ of other points).
  Rng rng(86);
  int runs = 0, reusable = 0;
  for (int c = 0; c < 4000 && runs < 9000; ++c) {
    std::vector<Vec2> xa, xb;
    if (!general_view_pair(rng, 48, xa, xb)) continue;
    Mat3 F_true;
    ASSERT_EQ(estimate_fundamental_8pt(xa.data(), xb.data(), 48, F_true), Status::Ok);
    corrupt_tracks(rng, 3 + c % 5, xb, 1e-3);
    Mat3 F_prior = F_true;
    F_prior(0, 2) += 0.02 * F_true.norm();  // a frame of motion away, roughly
    for (int mode = 0; mode < 3; ++mode) {
      geometry::RobustParams p;
      p.threshold = 2e-3;
      p.confidence = 0.99;
      p.min_iterations = 5;
      p.local_refit = mode == 1;
      p.prior = mode == 2 ? &F_prior : nullptr;
      geometry::RobustWorkspace<64> ws;
      geometry::RobustScratch scratch = ws.scratch();
      math::Pcg32 g(2000 + 3 * c + mode);
      const geometry::RobustFit fit =
          geometry::ransac_fit(geometry::RobustModel::Fundamental, xa.data(), xb.data(), 48, p, g, scratch);
      ++runs;
      if (!fit.cf_is_of_the_inliers) continue;
      ++reusable;
      expect_cf_of_the_flagged_inliers(xa, xb, ws, fit, "scene " + std::to_string(c) + " mode " + std::to_string(mode));
    }
  }
  EXPECT_GE(runs, 600);
  EXPECT_GE(reusable, runs / 2);
}

TEST(RansacFit, TheFundamentalRefitIsTheEightPointEstimateOfTheFlaggedInliers) {
  // RobustFit::cf, when cf_is_of_the_inliers, is estimate_fundamental_8pt_conditioned() of
  // the flagged correspondences bit for bit (the navigator's affine structure takes it instead
  // of fitting the same points again), and fit.M is its de-conditioned F.
  Rng rng(78);
  int scenes = 0, reusable = 0;
  for (int c = 0; c < 40 && scenes < 20; ++c) {
    std::vector<Vec2> xa, xb;
    if (!general_view_pair(rng, 48, xa, xb)) continue;
    ++scenes;
    corrupt_tracks(rng, 6, xb);
    geometry::RobustWorkspace<64> ws;
    const geometry::RobustFit fit = run_ransac(geometry::RobustModel::Fundamental, xa, xb, 99 + c, ws);
    ASSERT_GE(fit.inliers, 30) << c;
    if (!fit.cf_is_of_the_inliers) continue;
    ++reusable;
    expect_cf_of_the_flagged_inliers(xa, xb, ws, fit, "scene " + std::to_string(c));
  }
  EXPECT_GE(scenes, 10);
  EXPECT_GE(reusable, scenes * 3 / 4);  // the usual case: the refit kept its own points
  // A homography fit has no conditioned F.
  PlanarScene sc;
  while (!make_planar_scene(rng, 20, 0, sc)) {
  }
  geometry::RobustWorkspace<64> ws;
  const geometry::RobustFit h = run_ransac(geometry::RobustModel::Homography, sc.xa, sc.xb, 5, ws);
  EXPECT_EQ(h.inliers, 20);
  EXPECT_FALSE(h.cf_is_of_the_inliers);
}
