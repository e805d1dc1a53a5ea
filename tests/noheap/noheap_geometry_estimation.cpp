// No heap in the geometric estimators: every function of conditioning.hpp, homography.hpp,
// fundamental.hpp and transfer.hpp is called (success and failure paths, largest capacity)
// under an allocation counter. Inputs are prepared outside the scopes.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "alloc_counter.hpp"
#include "synthetic.hpp"
#include "vmnav/core/geometry/conditioning.hpp"
#include "vmnav/core/geometry/fundamental.hpp"
#include "vmnav/core/geometry/homography.hpp"
#include "vmnav/core/geometry/transfer.hpp"

using namespace vmnav;
using namespace vmnav::test;

namespace {

struct Views {
  std::vector<Vec2> xa, xb, xc;
};

Views make_views(std::uint64_t seed, int n, bool planar) {
  Rng rng(seed);
  for (;;) {
    const Pose a = random_camera_looking_at_origin(rng, 3, 6, 0.15);
    const Pose b = random_camera_looking_at_origin(rng, 3, 6, 0.15);
    const Pose c = random_camera_looking_at_origin(rng, 3, 6, 0.15);
    const auto X = planar ? random_points_on_plane(rng, Vec3(0.2, -0.1, -1), 0.1, n, 1.0)
                          : random_points_in_box(rng, n, 1.0);
    Views v;
    v.xa.resize(n);
    v.xb.resize(n);
    v.xc.resize(n);
    bool ok = true;
    for (int i = 0; i < n && ok; ++i) {
      ok = project(a, X[i], v.xa[i]) && project(b, X[i], v.xb[i]) && project(c, X[i], v.xc[i]);
    }
    if (ok) return v;
  }
}

}  // namespace

TEST(GeometryEstimationNoHeap, Conditioning) {
  const Views v = make_views(1, kMaxCorrespondences, false);
  const std::vector<Vec2> same(10, Vec2(1, 1));
  Conditioning c;
  Mat3 T;
  Vec9 f, sv;
  LeastSquares9 ls;
  Vec9 row;
  row << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  AllocScope scope;
  EXPECT_EQ(validate_correspondences(v.xa.data(), v.xb.data(), kMaxCorrespondences, 8), Status::Ok);
  EXPECT_EQ(hartley_conditioning(v.xa.data(), kMaxCorrespondences, c), Status::Ok);
  EXPECT_EQ(hartley_normalize(v.xa.data(), kMaxCorrespondences, T), Status::Ok);
  EXPECT_EQ(hartley_conditioning(same.data(), 10, c), Status::Degenerate);
  EXPECT_EQ(count_distinct_points(v.xa.data(), kMaxCorrespondences, 1e-9, kMaxCorrespondences), kMaxCorrespondences);
  for (int i = 0; i < 20; ++i) ls.add_row(row * static_cast<Real>(i));
  EXPECT_EQ(ls.solve(f, sv), Status::Ok);
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(GeometryEstimationNoHeap, Homography) {
  const Views v = make_views(2, kMaxCorrespondences, true);
  const std::vector<Vec2> line{Vec2(0, 0), Vec2(1, 1), Vec2(2, 2), Vec2(3, 3), Vec2(4, 4)};
  std::vector<Vec2> nan = v.xa;
  nan[3].x() = std::numeric_limits<Real>::quiet_NaN();
  Mat3 H;
  Vec2 x;
  AllocScope scope;
  EXPECT_EQ(estimate_homography_dlt(v.xa.data(), v.xb.data(), kMaxCorrespondences, H), Status::Ok);
  EXPECT_EQ(estimate_homography_dlt(v.xa.data(), v.xb.data(), 4, H), Status::Ok);
  EXPECT_EQ(transfer_homography(H, v.xa[10], x), Status::Ok);
  EXPECT_EQ(estimate_homography_dlt(line.data(), v.xb.data(), 5, H), Status::Degenerate);
  EXPECT_EQ(estimate_homography_dlt(nan.data(), v.xb.data(), 10, H), Status::NonFiniteInput);
  EXPECT_EQ(transfer_homography(Mat3::Zero(), v.xa[0], x), Status::Degenerate);
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(GeometryEstimationNoHeap, Fundamental) {
  const Views v = make_views(3, kMaxCorrespondences, false);
  const Views p = make_views(4, 20, true);
  Mat3 F;
  Vec3 ca, cb;
  ConditionedFundamental cf;
  AllocScope scope;
  EXPECT_EQ(estimate_fundamental_8pt(v.xa.data(), v.xb.data(), kMaxCorrespondences, F), Status::Ok);
  EXPECT_EQ(epipoles(F, ca, cb), Status::Ok);
  EXPECT_TRUE(normalize_epipole(ca));
  EXPECT_EQ(estimate_fundamental_8pt_conditioned(v.xa.data(), v.xb.data(), 8, cf), Status::Ok);
  EXPECT_EQ(estimate_fundamental_8pt(p.xa.data(), p.xb.data(), 20, F), Status::Degenerate);
  EXPECT_EQ(epipoles(Mat3::Zero(), ca, cb), Status::Degenerate);
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(GeometryEstimationNoHeap, Transfer) {
  const Views v = make_views(5, kMaxCorrespondences, false);
  const Views small = make_views(6, kMaxPointsPerSet, false);
  const Views p = make_views(7, 20, true);
  Count ref[4], ref_small[4];
  AffineStructure bSa, cSa, planar;
  Mat3 F, Hp;
  Vec3 ca, cb;
  Real beta = 0;
  Vec2 xc;
  AllocScope scope;
  // Largest capacity (greedy triangle path) and the exhaustive path.
  EXPECT_EQ(choose_reference_points(v.xa.data(), v.xb.data(), kMaxCorrespondences, ref), Status::Ok);
  EXPECT_EQ(choose_reference_points(small.xa.data(), small.xb.data(), kMaxPointsPerSet, ref_small), Status::Ok);
  EXPECT_EQ(estimate_affine_structure(v.xa.data(), v.xb.data(), kMaxCorrespondences, ref, bSa), Status::Ok);
  EXPECT_EQ(estimate_affine_structure(v.xa.data(), v.xc.data(), kMaxCorrespondences, ref, cSa), Status::Ok);
  EXPECT_EQ(parallax(bSa, v.xa[9], v.xb[9], beta), Status::Ok);
  EXPECT_EQ(transfer_point(cSa, v.xa[9], beta, xc), Status::Ok);
  EXPECT_EQ(estimate_fundamental_8pt(v.xa.data(), v.xb.data(), 20, F), Status::Ok);
  EXPECT_EQ(epipoles(F, ca, cb), Status::Ok);
  EXPECT_EQ(plane_homography_from_fundamental(F, cb, v.xa.data(), v.xb.data(), Hp), Status::Ok);
  // Planar scene: the general case refuses, the planar case works.
  EXPECT_EQ(choose_reference_points(p.xa.data(), p.xb.data(), 20, ref), Status::Degenerate);
  EXPECT_EQ(estimate_planar_structure(p.xa.data(), p.xb.data(), 20, planar), Status::Ok);
  EXPECT_EQ(parallax(planar, p.xa[3], p.xb[3], beta), Status::Ok);
  EXPECT_EQ(transfer_point(planar, p.xa[3], beta, xc), Status::Ok);
  EXPECT_EQ(transfer_point(AffineStructure{}, p.xa[3], beta, xc), Status::Degenerate);
  EXPECT_EQ(scope.allocations(), 0u);
}
