// Point transfer with parallax (core/geometry/transfer.hpp), METHOD.md section 2 eq. (1)-(4):
// three synthetic views a, b, c of a 3D scene; the a-b structure gives beta_j (eq. 3), the a-c
// structure (same 4 reference points, estimated from a SUBSET of the points) predicts in c the
// points that were not used there (eq. 4). Noise-free accuracy, noise statistics, degeneracies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "synthetic.hpp"
#include "vmnav/core/geometry/conditioning.hpp"
#include "vmnav/core/geometry/homography.hpp"
#include "vmnav/core/geometry/transfer.hpp"

using namespace vmnav;
using namespace vmnav::test;

namespace {

constexpr int kCases = 1000;

struct ThreeViews {
  std::vector<Vec3> X;              // world points
  std::vector<Vec2> xa, xb, xc;     // noise-free projections
  Pose a, b, c;
};

bool project_views(ThreeViews& s) {
  s.xa.resize(s.X.size());
  s.xb.resize(s.X.size());
  s.xc.resize(s.X.size());
  for (size_t i = 0; i < s.X.size(); ++i) {
    if (!project(s.a, s.X[i], s.xa[i]) || !project(s.b, s.X[i], s.xb[i]) || !project(s.c, s.X[i], s.xc[i])) {
      return false;
    }
  }
  return true;
}

bool make_scene(Rng& rng, int n, bool planar, ThreeViews& s) {
  s = ThreeViews{};
  s.a = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  s.b = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  s.c = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  if (planar) {
    const Vec3 nrm = [&] { const auto r1 = rng.uniform(-0.8, 0.8); const auto r0 = rng.uniform(-0.8, 0.8); return Vec3(r0, r1, -1); }().normalized();
    s.X = random_points_on_plane(rng, nrm, rng.uniform(-0.3, 0.3), n, 1.0);
  } else {
    s.X = random_points_in_box(rng, n, 1.0);
  }
  return project_views(s);
}

void to_pixels(const Intrinsics& K, std::vector<Vec2>& v) {
  for (auto& x : v) x = K.to_pixel(x);
}

void add_noise(Rng& rng, Real sigma, std::vector<Vec2>& v) {
  for (auto& x : v) x += rng.gauss_vec2(sigma);
}

Real percentile(std::vector<Real> v, Real q) {
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(q * static_cast<Real>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

// The a-c correspondence set: the 4 reference points + the first `visible` points; returns
// the indices (into the full set) and the reference positions inside it.
void visible_subset(Count n, const Count ref[4], Count visible, std::vector<Count>& idx, Count ref_c[4]) {
  idx.clear();
  for (int k = 0; k < 4; ++k) idx.push_back(ref[k]);
  for (Count j = 0; j < std::min(visible, n); ++j) {
    if (std::find(idx.begin(), idx.end(), j) == idx.end()) idx.push_back(j);
  }
  for (int k = 0; k < 4; ++k) ref_c[k] = k;
}

struct TransferRun {
  Status status = Status::Ok;
  std::vector<Real> held_out_errors;  // |x_c predicted - x_c true| of points not used in a-c
  Real beta_consistency = 0;          // max |beta from a-b - beta from a-c| over the a-c points
  Real beta_ref_error = 0;            // max |beta(X0) - 1|, |beta(plane refs)|
};

// Full pipeline on measured (ma, mb, mc) with truth tc for view c.
TransferRun run_transfer(const std::vector<Vec2>& ma, const std::vector<Vec2>& mb, const std::vector<Vec2>& mc,
                         const std::vector<Vec2>& tc, Count visible, Real min_offplane) {
  TransferRun r;
  const Count n = static_cast<Count>(ma.size());
  Count ref[4];
  r.status = choose_reference_points(ma.data(), mb.data(), n, ref, min_offplane);
  if (r.status != Status::Ok) return r;
  AffineStructure bSa, cSa;
  r.status = estimate_affine_structure(ma.data(), mb.data(), n, ref, bSa);
  if (r.status != Status::Ok) return r;
  std::vector<Count> idx;
  Count ref_c[4];
  visible_subset(n, ref, visible, idx, ref_c);
  std::vector<Vec2> sa, sc;
  for (Count j : idx) {
    sa.push_back(ma[j]);
    sc.push_back(mc[j]);
  }
  r.status = estimate_affine_structure(sa.data(), sc.data(), static_cast<Count>(idx.size()), ref_c, cSa);
  if (r.status != Status::Ok) return r;
  for (int k = 0; k < 4; ++k) {
    Real beta;
    EXPECT_EQ(parallax(bSa, ma[ref[k]], mb[ref[k]], beta), Status::Ok);
    r.beta_ref_error = std::max(r.beta_ref_error, std::abs(beta - (k == 3 ? 1 : 0)));
  }
  for (size_t i = 0; i < idx.size(); ++i) {
    Real b1, b2;
    EXPECT_EQ(parallax(bSa, ma[idx[i]], mb[idx[i]], b1), Status::Ok);
    EXPECT_EQ(parallax(cSa, sa[i], sc[i], b2), Status::Ok);
    r.beta_consistency = std::max(r.beta_consistency, std::abs(b1 - b2));
  }
  for (Count j = 0; j < n; ++j) {
    if (std::find(idx.begin(), idx.end(), j) != idx.end()) continue;
    Real beta;
    Vec2 xc;
    EXPECT_EQ(parallax(bSa, ma[j], mb[j], beta), Status::Ok);
    EXPECT_EQ(transfer_point(cSa, ma[j], beta, xc), Status::Ok);
    r.held_out_errors.push_back((xc - tc[j]).norm());
  }
  return r;
}

void expect_cleared(const AffineStructure& s) {
  EXPECT_TRUE(all_finite(s.bHa));
  EXPECT_TRUE(all_finite(s.c_b));
  EXPECT_EQ(s.bHa.cwiseAbs().maxCoeff(), 0);
  EXPECT_EQ(s.c_b.cwiseAbs().maxCoeff(), 0);
  EXPECT_FALSE(s.planar);
}

}  // namespace

// ---------------------------------------------------------------- noise-free accuracy

TEST(Transfer, NoiseFreeNormalizedCoordinates) {
  Rng rng(401);
  Real worst = 0, worst_beta = 0, worst_ref = 0;
  int done = 0;
  while (done < kCases) {
    ThreeViews s;
    const int n = rng.integer(16, 50);
    if (!make_scene(rng, n, false, s)) continue;
    const TransferRun r = run_transfer(s.xa, s.xb, s.xc, s.xc, 10, kDefaultMinOffPlane);
    ASSERT_EQ(r.status, Status::Ok) << "case " << done;
    ASSERT_FALSE(r.held_out_errors.empty());
    for (Real e : r.held_out_errors) worst = std::max(worst, e);
    worst_beta = std::max(worst_beta, r.beta_consistency);
    worst_ref = std::max(worst_ref, r.beta_ref_error);
    ++done;
  }
  std::printf("[transfer] noise-free, normalized: max eq.(4) transfer error %.3g, max |beta_ab - beta_ac| %.3g, "
              "max reference beta error %.3g (%d cases)\n", worst, worst_beta, worst_ref, kCases);
  RecordProperty("max_error_normalized", std::to_string(worst));
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_beta, 1e-9);
  EXPECT_LT(worst_ref, 1e-9);
}

TEST(Transfer, NoiseFreePixelCoordinates) {
  Rng rng(402);
  const Intrinsics K;
  Real worst = 0;
  int done = 0;
  while (done < kCases) {
    ThreeViews s;
    const int n = rng.integer(16, 50);
    if (!make_scene(rng, n, false, s)) continue;
    to_pixels(K, s.xa);
    to_pixels(K, s.xb);
    to_pixels(K, s.xc);
    const TransferRun r = run_transfer(s.xa, s.xb, s.xc, s.xc, 10, kDefaultMinOffPlane);
    ASSERT_EQ(r.status, Status::Ok) << "case " << done;
    for (Real e : r.held_out_errors) worst = std::max(worst, e);
    ++done;
  }
  std::printf("[transfer] noise-free, pixel: max eq.(4) transfer error %.3g px (%d cases)\n", worst, kCases);
  RecordProperty("max_error_px", std::to_string(worst));
  EXPECT_LT(worst, 1e-6);
}

TEST(Transfer, LargeSetUsesBoundedTriangleSearch) {
  // n > kMaxPointsPerSet: the greedy largest-triangle path; still exact noise-free.
  Rng rng(403);
  Real worst = 0;
  int done = 0;
  while (done < 50) {
    ThreeViews s;
    if (!make_scene(rng, kMaxPointsPerSet + 40, false, s)) continue;
    const TransferRun r = run_transfer(s.xa, s.xb, s.xc, s.xc, 20, kDefaultMinOffPlane);
    ASSERT_EQ(r.status, Status::Ok);
    for (Real e : r.held_out_errors) worst = std::max(worst, e);
    ++done;
  }
  EXPECT_LT(worst, 1e-9);
}

// The first largest triangle in (i, j, k) order: what an exhaustive O(n^3) search finds.
Real first_largest_triangle(const std::vector<Vec2>& x, Count tri[3]) {
  const int n = static_cast<int>(x.size());
  Real best = -1;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k) {
        const Real a = std::abs(twice_signed_area(x[i], x[j], x[k]));
        if (a > best) {
          best = a;
          tri[0] = i;
          tri[1] = j;
          tri[2] = k;
        }
      }
  return best;
}

// Camera a at the world origin looking down +z, b looking at the scene from 3-6 m: the
// points X_k = (u_k z_k, v_k z_k, z_k) project in a to (u_k, v_k) (z_k a power of 2: exactly).
bool views_of_image_points(Rng& rng, const std::vector<Vec2>& uv, ThreeViews& s) {
  s = ThreeViews{};
  s.b = random_camera_looking_at_origin(rng, 3, 6, 0.15);
  s.c = s.b;
  const Vec3 centre(0, 0, 4);
  for (const Vec2& p : uv) {
    const Real z = (rng.uniform(0, 1) < 0.5) ? 2 : 8;
    s.X.push_back(Vec3(p.x() * z, p.y() * z, z) - centre);
  }
  s.a.ctw = centre;
  return project_views(s);
}

TEST(Transfer, ReferenceChoiceIsTheExhaustiveSearchsLargestTriangle) {
  // The triangle is searched over a's convex hull only (O(n^2 + h^3)): the same indices as
  // the exhaustive search over all n points, up to kMaxPointsPerSet points.
  Rng rng(404);
  int done = 0;
  while (done < kCases) {
    ThreeViews s;
    const int n = rng.integer(8, kMaxPointsPerSet);
    if (!make_scene(rng, n, false, s)) continue;
    Count ref[4];
    ASSERT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), n, ref), Status::Ok);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(ref[i], 0);
      EXPECT_LT(ref[i], n);
      for (int j = 0; j < i; ++j) EXPECT_NE(ref[i], ref[j]);
    }
    Count tri[3];
    const Real best = first_largest_triangle(s.xa, tri);
    EXPECT_EQ(std::abs(twice_signed_area(s.xa[ref[0]], s.xa[ref[1]], s.xa[ref[2]])), best);
    EXPECT_EQ(ref[0], tri[0]);
    EXPECT_EQ(ref[1], tri[1]);
    EXPECT_EQ(ref[2], tri[2]);
    ++done;
  }
}

TEST(Transfer, ReferencesAndAffineStructureFromAGivenEightPointEstimate) {
  // The overloads taking the conditioned F (RANSAC's refit on the inliers, the navigator's F
  // on every correspondence) skip the fit only: bit for bit the same on the same points; on a
  // subset of the points F was fit on, references and a structure that still transfer.
  Rng rng(407);
  int done = 0;
  while (done < 200) {
    ThreeViews s;
    const int n = rng.integer(8, kMaxPointsPerSet);
    if (!make_scene(rng, n, false, s)) continue;
    add_noise(rng, 1e-3, s.xb);
    Count ref[4];
    if (choose_reference_points(s.xa.data(), s.xb.data(), n, ref) != Status::Ok) continue;
    ++done;
    AffineStructure fitted, given;
    const Status sf = estimate_affine_structure(s.xa.data(), s.xb.data(), n, ref, fitted);
    ConditionedFundamental cf;
    ASSERT_EQ(estimate_fundamental_8pt_conditioned(s.xa.data(), s.xb.data(), n, cf), Status::Ok);
    ASSERT_EQ(estimate_affine_structure(cf, s.xa.data(), s.xb.data(), n, ref, given), sf);
    EXPECT_TRUE((fitted.bHa.array() == given.bHa.array()).all()) << done;
    EXPECT_TRUE((fitted.c_b.array() == given.c_b.array()).all()) << done;
    // A zero or non-finite F, bad references, too few points: refused, out zero.
    ConditionedFundamental zero;
    EXPECT_EQ(estimate_affine_structure(zero, s.xa.data(), s.xb.data(), n, ref, given), Status::InvalidArgument);
    EXPECT_EQ(given.bHa.cwiseAbs().maxCoeff(), 0);
    ConditionedFundamental nan = cf;
    nan.F_hat(1, 1) = std::numeric_limits<Real>::quiet_NaN();
    EXPECT_EQ(estimate_affine_structure(nan, s.xa.data(), s.xb.data(), n, ref, given), Status::InvalidArgument);
    const Count same[4] = {ref[0], ref[0], ref[2], ref[3]};
    EXPECT_EQ(estimate_affine_structure(cf, s.xa.data(), s.xb.data(), n, same, given), Status::InvalidArgument);
    EXPECT_EQ(estimate_affine_structure(cf, s.xa.data(), s.xb.data(), 7, ref, given), Status::TooFewPoints);
    Count ref_given[4];
    ASSERT_EQ(choose_reference_points(cf, s.xa.data(), s.xb.data(), n, ref_given), Status::Ok);
    for (int r = 0; r < 4; ++r) EXPECT_EQ(ref_given[r], ref[r]) << done;
    EXPECT_EQ(choose_reference_points(zero, s.xa.data(), s.xb.data(), n, ref_given), Status::InvalidArgument);
    EXPECT_EQ(choose_reference_points(nan, s.xa.data(), s.xb.data(), n, ref_given), Status::InvalidArgument);
    EXPECT_EQ(choose_reference_points(cf, s.xa.data(), s.xb.data(), n, nullptr), Status::InvalidArgument);
    EXPECT_EQ(choose_reference_points(cf, s.xa.data(), s.xb.data(), n, ref_given, -1), Status::InvalidArgument);
    // The first 8 + n / 3 points with the F of all n: the triangle is the subset's largest, X0
    // one of its points, and the structure (same F) still transfers the others through eq. (4)
    // up to the noise.
    const Count k = 8 + n / 3;
    if (k >= n) continue;
    ASSERT_EQ(choose_reference_points(cf, s.xa.data(), s.xb.data(), k, ref_given), Status::Ok) << done;
    std::vector<Vec2> sub_a(s.xa.begin(), s.xa.begin() + k);
    Count tri[3];
    first_largest_triangle(sub_a, tri);
    for (int r = 0; r < 3; ++r) EXPECT_EQ(ref_given[r], tri[r]) << done;
    EXPECT_LT(ref_given[3], k);
    AffineStructure sub;
    ASSERT_EQ(estimate_affine_structure(cf, s.xa.data(), s.xb.data(), n, ref_given, sub), Status::Ok) << done;
    for (Count j = 0; j < n; ++j) {
      Real beta = 0;
      Vec2 xb;
      if (parallax(sub, s.xa[j], s.xb[j], beta) != Status::Ok) continue;
      ASSERT_EQ(transfer_point(sub, s.xa[j], beta, xb), Status::Ok);
      EXPECT_LT((xb - s.xb[j]).norm(), 1e-2) << done << " " << j;
    }
  }
}

TEST(Transfer, ReferenceChoiceOnAGridIsTheFirstOfTheTiedLargestTriangles) {
  // A 5 x 5 to 7 x 7 grid in a: many equal largest triangles, with collinear points along the
  // hull's edges (16-24 of them: the exhaustive search over the hull). The hull keeps collinear
  // points, so the tie goes the exhaustive search's way (checked to fail when they are dropped).
  Rng rng(405);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Vec2> uv;
    const int side = 5 + trial % 3;
    for (int r = 0; r < side; ++r)
      for (int c = 0; c < side; ++c) uv.push_back(Vec2(0.0625 * (c - 3), 0.0625 * (r - 3)));
    // Shuffled: a point inside an edge often comes first among the tied triangles' vertices.
    for (int k = static_cast<int>(uv.size()) - 1; k > 0; --k) std::swap(uv[k], uv[rng.integer(0, k)]);
    ThreeViews s;
    ASSERT_TRUE(views_of_image_points(rng, uv, s));
    const Count n = static_cast<Count>(uv.size());
    Count ref[4];
    ASSERT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), n, ref), Status::Ok) << trial;
    Count tri[3];
    first_largest_triangle(s.xa, tri);
    EXPECT_EQ(ref[0], tri[0]) << trial;
    EXPECT_EQ(ref[1], tri[1]) << trial;
    EXPECT_EQ(ref[2], tri[2]) << trial;
  }
}

TEST(Transfer, ReferenceChoiceOfPointsInConvexPositionIsALocalMaximum) {
  // 25-64 points on an ellipse in a: all on the hull, over the exhaustive search's bound (24
  // hull points), so the greedy search: no single-vertex swap enlarges its triangle, and it is
  // within 10 % of the largest.
  Rng rng(406);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = rng.integer(25, kMaxPointsPerSet);
    std::vector<Vec2> uv;
    const Real phase = rng.uniform(0, 1);
    for (int k = 0; k < n; ++k) {
      const Real t = 2 * M_PI * (k + phase * rng.uniform(0.2, 0.8)) / n;
      uv.push_back(Vec2(0.3 * std::cos(t), 0.2 * std::sin(t)));
    }
    ThreeViews s;
    ASSERT_TRUE(views_of_image_points(rng, uv, s));
    Count ref[4];
    ASSERT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), n, ref), Status::Ok) << trial;
    const Real area = std::abs(twice_signed_area(s.xa[ref[0]], s.xa[ref[1]], s.xa[ref[2]]));
    for (int v = 0; v < 3; ++v)
      for (int i = 0; i < n; ++i) {
        Count t[3] = {ref[0], ref[1], ref[2]};
        t[v] = i;
        EXPECT_LE(std::abs(twice_signed_area(s.xa[t[0]], s.xa[t[1]], s.xa[t[2]])), area) << trial;
      }
    Count tri[3];
    EXPECT_GE(area, 0.9 * first_largest_triangle(s.xa, tri)) << trial;
  }
}

// ---------------------------------------------------------------- noise

TEST(Transfer, NoisyPixelStatistics) {
  Rng rng(405);
  const Intrinsics K;
  const Real sigma = 0.5;
  std::vector<Real> errs;
  int done = 0, failed = 0;
  while (done < kCases) {
    ThreeViews s;
    if (!make_scene(rng, 40, false, s)) continue;
    to_pixels(K, s.xa);
    to_pixels(K, s.xb);
    to_pixels(K, s.xc);
    auto ma = s.xa, mb = s.xb, mc = s.xc;
    add_noise(rng, sigma, ma);
    add_noise(rng, sigma, mb);
    add_noise(rng, sigma, mc);
    const TransferRun r = run_transfer(ma, mb, mc, s.xc, 25, kDefaultMinOffPlane);
    if (r.status != Status::Ok) {
      ++failed;
      continue;
    }
    errs.insert(errs.end(), r.held_out_errors.begin(), r.held_out_errors.end());
    ++done;
  }
  const Real med = percentile(errs, 0.5), p95 = percentile(errs, 0.95);
  std::printf("[transfer] 0.5 px noise, n = 40 (25 used in a-c), eq.(4) error of held-out points: "
              "median %.3f px, 95th %.3f px (%zu points, %d pipeline failures)\n", med, p95, errs.size(), failed);
  RecordProperty("noisy_median_px", std::to_string(med));
  RecordProperty("noisy_p95_px", std::to_string(p95));
  EXPECT_EQ(failed, 0);
  EXPECT_LT(med, 3.0);
  EXPECT_LT(p95, 20.0);
}

// ---------------------------------------------------------------- planar case

TEST(TransferPlanar, AllPointsOnPlaneIsDegenerateThenPlanarCaseIsExact) {
  Rng rng(411);
  const Intrinsics K;
  Real worst_n = 0, worst_p = 0;
  int done = 0;
  while (done < kCases) {
    ThreeViews s;
    const int n = rng.integer(8, 40);
    if (!make_scene(rng, n, true, s)) continue;
    const bool pixel = (done % 2) == 1;
    if (pixel) {
      to_pixels(K, s.xa);
      to_pixels(K, s.xb);
      to_pixels(K, s.xc);
    }
    Count ref[4] = {7, 7, 7, 7};
    EXPECT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), n, ref), Status::Degenerate) << done;
    EXPECT_EQ(ref[0], 0);
    EXPECT_EQ(ref[3], 0);
    const Count r4[4] = {0, 1, 2, 3};
    AffineStructure bSa;
    bSa.planar = true;
    EXPECT_EQ(estimate_affine_structure(s.xa.data(), s.xb.data(), n, r4, bSa), Status::Degenerate);
    expect_cleared(bSa);
    // Planar case: beta = 0, x_c ~ cHa x_a. a-c from the first half only.
    AffineStructure cSa;
    ASSERT_EQ(estimate_planar_structure(s.xa.data(), s.xb.data(), n, bSa), Status::Ok);
    ASSERT_EQ(estimate_planar_structure(s.xa.data(), s.xc.data(), 4 + n / 4, cSa), Status::Ok);
    EXPECT_TRUE(bSa.planar);
    EXPECT_EQ(bSa.c_b, Vec3::Zero());
    for (int j = 0; j < n; ++j) {
      Real beta = 7;
      ASSERT_EQ(parallax(bSa, s.xa[j], s.xb[j], beta), Status::Ok);
      EXPECT_EQ(beta, 0);
      Vec2 xc;
      ASSERT_EQ(transfer_point(cSa, s.xa[j], beta, xc), Status::Ok);
      (pixel ? worst_p : worst_n) = std::max(pixel ? worst_p : worst_n, (xc - s.xc[j]).norm());
    }
    ++done;
  }
  std::printf("[transfer] planar case: max transfer error %.3g (normalized), %.3g px (pixel)\n", worst_n, worst_p);
  EXPECT_LT(worst_n, 1e-9);
  EXPECT_LT(worst_p, 1e-6);
}

TEST(TransferPlanar, PlanarStructureFailures) {
  AffineStructure s;
  const Vec2 a[3] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  EXPECT_EQ(estimate_planar_structure(a, a, 3, s), Status::TooFewPoints);
  EXPECT_FALSE(s.planar);
  EXPECT_EQ(estimate_planar_structure(nullptr, a, 4, s), Status::InvalidArgument);
}

// ---------------------------------------------------------------- degeneracies

TEST(TransferDegenerate, ReferencePointsOnThePlaneOrCollinear) {
  Rng rng(421);
  int done = 0;
  while (done < kCases) {
    ThreeViews s;
    const int n = rng.integer(12, 30);
    if (!make_scene(rng, n, false, s)) continue;
    const Real u = rng.uniform(0.1, 0.5), v = rng.uniform(0.1, 0.4);
    // X0 (index 3) on the plane through X[0..2].
    ThreeViews t = s;
    t.X[3] = u * s.X[0] + v * s.X[1] + (1 - u - v) * s.X[2];
    // Index 2 on the line X0 X1 (collinear plane points) in u.
    ThreeViews w = s;
    w.X[2] = u * s.X[0] + (1 - u) * s.X[1];
    if (!project_views(t) || !project_views(w)) continue;
    const Count ref[4] = {0, 1, 2, 3};
    AffineStructure out;
    EXPECT_EQ(estimate_affine_structure(t.xa.data(), t.xb.data(), n, ref, out), Status::Degenerate) << done;
    expect_cleared(out);
    EXPECT_EQ(estimate_affine_structure(w.xa.data(), w.xb.data(), n, ref, out), Status::Degenerate) << done;
    expect_cleared(out);
    // The same data with a valid reference choice works.
    Count good[4];
    ASSERT_EQ(choose_reference_points(t.xa.data(), t.xb.data(), n, good), Status::Ok);
    EXPECT_EQ(estimate_affine_structure(t.xa.data(), t.xb.data(), n, good, out), Status::Ok);
    ++done;
  }
}

TEST(TransferDegenerate, PureRotation) {
  Rng rng(422);
  int done = 0;
  while (done < kCases) {
    ThreeViews s;
    if (!make_scene(rng, 20, false, s)) continue;
    const Mat3 R = rng.rotation(0.3);
    s.b.cRw = R * s.a.cRw;
    s.b.ctw = R * s.a.ctw;
    if (!project_views(s)) continue;
    Count ref[4];
    EXPECT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), 20, ref), Status::Degenerate);
    const Count r4[4] = {0, 1, 2, 3};
    AffineStructure out;
    EXPECT_EQ(estimate_affine_structure(s.xa.data(), s.xb.data(), 20, r4, out), Status::Degenerate);
    expect_cleared(out);
    ++done;
  }
}

TEST(TransferDegenerate, ArgumentsAndNonFinite) {
  Rng rng(423);
  ThreeViews s;
  while (!make_scene(rng, 12, false, s)) {
  }
  const Count n = 12;
  AffineStructure out;
  const Count ok_ref[4] = {0, 1, 2, 3};
  ASSERT_EQ(estimate_affine_structure(s.xa.data(), s.xb.data(), n, ok_ref, out), Status::Ok);
  for (const auto& bad : {std::vector<Count>{0, 1, 2, 2}, std::vector<Count>{0, 1, 2, 12},
                          std::vector<Count>{-1, 1, 2, 3}, std::vector<Count>{5, 5, 5, 5}}) {
    EXPECT_EQ(estimate_affine_structure(s.xa.data(), s.xb.data(), n, bad.data(), out), Status::InvalidArgument);
    expect_cleared(out);
  }
  EXPECT_EQ(estimate_affine_structure(s.xa.data(), s.xb.data(), n, nullptr, out), Status::InvalidArgument);
  EXPECT_EQ(estimate_affine_structure(nullptr, s.xb.data(), n, ok_ref, out), Status::InvalidArgument);
  EXPECT_EQ(estimate_affine_structure(s.xa.data(), s.xb.data(), 7, ok_ref, out), Status::TooFewPoints);
  EXPECT_EQ(estimate_affine_structure(s.xa.data(), s.xb.data(), kMaxCorrespondences + 1, ok_ref, out),
            Status::CapacityExceeded);
  expect_cleared(out);
  Count ref[4];
  EXPECT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), 7, ref), Status::TooFewPoints);
  EXPECT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), n, nullptr), Status::InvalidArgument);
  EXPECT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), n, ref, -1), Status::InvalidArgument);
  EXPECT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), n, ref, std::numeric_limits<Real>::quiet_NaN()),
            Status::InvalidArgument);
  EXPECT_EQ(choose_reference_points(s.xa.data(), s.xb.data(), n, ref, 1e6), Status::Degenerate);
  EXPECT_EQ(ref[0], 0);

  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real inf = std::numeric_limits<Real>::infinity();
  for (int k = 0; k < n; ++k) {
    for (const Real bad : {nan, inf}) {
      auto a = s.xa;
      a[k].x() = bad;
      EXPECT_EQ(estimate_affine_structure(a.data(), s.xb.data(), n, ok_ref, out), Status::NonFiniteInput);
      expect_cleared(out);
      EXPECT_EQ(choose_reference_points(s.xa.data(), a.data(), n, ref), Status::NonFiniteInput);
    }
    auto a = s.xa;
    a[k] = Vec2(1e300, 1e300);
    EXPECT_EQ(estimate_affine_structure(a.data(), s.xb.data(), n, ok_ref, out), Status::InvalidArgument);
    expect_cleared(out);
    EXPECT_EQ(choose_reference_points(a.data(), s.xb.data(), n, ref), Status::InvalidArgument);
  }
}

TEST(TransferDegenerate, ParallaxAndTransferEdgeCases) {
  Rng rng(424);
  ThreeViews s;
  while (!make_scene(rng, 12, false, s)) {
  }
  AffineStructure bSa;
  const Count ref[4] = {0, 1, 2, 3};
  ASSERT_EQ(estimate_affine_structure(s.xa.data(), s.xb.data(), 12, ref, bSa), Status::Ok);
  Real beta = 5;
  // x_b at the epipole: beta undetermined.
  if (std::abs(bSa.c_b.z()) > 1e-6) {
    const Vec2 e(bSa.c_b.x() / bSa.c_b.z(), bSa.c_b.y() / bSa.c_b.z());
    EXPECT_EQ(parallax(bSa, s.xa[5], e, beta), Status::Degenerate);
    EXPECT_EQ(beta, 0);
  }
  beta = 5;
  EXPECT_EQ(parallax(AffineStructure{}, s.xa[5], s.xb[5], beta), Status::Degenerate);
  EXPECT_EQ(beta, 0);
  beta = 5;
  EXPECT_EQ(parallax(bSa, Vec2(std::numeric_limits<Real>::quiet_NaN(), 0), s.xb[5], beta), Status::NonFiniteInput);
  EXPECT_EQ(beta, 0);
  AffineStructure broken = bSa;
  broken.c_b.setZero();
  EXPECT_EQ(parallax(broken, s.xa[5], s.xb[5], beta), Status::Degenerate);

  Vec2 xc(3, 3);
  EXPECT_EQ(transfer_point(AffineStructure{}, s.xa[5], 0.5, xc), Status::Degenerate);
  EXPECT_EQ(xc, Vec2::Zero());
  EXPECT_EQ(transfer_point(bSa, s.xa[5], std::numeric_limits<Real>::infinity(), xc), Status::NonFiniteInput);
  EXPECT_EQ(xc, Vec2::Zero());
  // A beta that sends the point to the line at infinity: w = (H x_a)_3 + beta c_3 = 0.
  const Vec3 hx = bSa.bHa * Vec3(s.xa[5].x(), s.xa[5].y(), 1);
  if (std::abs(bSa.c_b.z()) > 1e-6) {
    const Real beta_inf = -hx.z() / bSa.c_b.z();
    AffineStructure exact = bSa;
    exact.c_b.z() = 1;
    exact.bHa.row(2) = Vec3(0, 0, -beta_inf).transpose();  // w = -beta_inf + beta_inf = 0
    EXPECT_EQ(transfer_point(exact, s.xa[5], beta_inf, xc), Status::Degenerate);
    EXPECT_EQ(xc, Vec2::Zero());
  }
  // Sanity: the true point.
  ASSERT_EQ(parallax(bSa, s.xa[7], s.xb[7], beta), Status::Ok);
  ASSERT_EQ(transfer_point(bSa, s.xa[7], beta, xc), Status::Ok);
  EXPECT_LT((xc - s.xb[7]).norm(), 1e-12);
}

TEST(TransferDegenerate, PlaneHomographyFromFundamental) {
  Mat3 H = Mat3::Identity();
  const Vec2 a[3] = {Vec2(0, 0), Vec2(1, 1), Vec2(2, 2)};  // collinear
  const Vec2 b[3] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  Mat3 F;
  F << 0, -1, 0, 1, 0, 0, 0, 0, 0;
  EXPECT_EQ(plane_homography_from_fundamental(F, Vec3(0, 0, 1), a, b, H), Status::Degenerate);
  EXPECT_EQ(H, Mat3::Zero());
  EXPECT_EQ(plane_homography_from_fundamental(F, Vec3(0, 0, 1), nullptr, b, H), Status::InvalidArgument);
  EXPECT_EQ(plane_homography_from_fundamental(F, Vec3::Zero(), b, b, H), Status::Degenerate);
  Mat3 Fn = F;
  Fn(2, 2) = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_EQ(plane_homography_from_fundamental(Fn, Vec3(0, 0, 1), b, b, H), Status::NonFiniteInput);
  EXPECT_EQ(H, Mat3::Zero());
}
