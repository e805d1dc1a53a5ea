// Tests of geometry/decomposition.hpp: homography decomposition (candidates, selection rule),
// depth ratios eq. (5)-(6), degenerate inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "synthetic.hpp"
#include "vmnav/core/geometry/decomposition.hpp"
#include "vmnav/core/geometry/rotation.hpp"

using namespace vmnav;
using geometry::decompose_homography;
using geometry::depth_ratios;
using geometry::homography_candidates;
using geometry::HomographyCandidates;
using geometry::HomographyDecomposition;

namespace {

struct Case {
  Mat3 bRa;
  Vec3 bta;
  Vec3 n_a;  // unit, towards the plane from camera a
  Real d = 1;
  Mat3 H;    // true Euclidean homography bRa + bta n_a^T / d
  std::vector<Vec2> xa, xb;
  std::vector<Real> Za, Zb;
};

// Random camera pair looking at a random plane near the origin; noise-free projections.
bool make_case(test::Rng& rng, Case& c, int npts = 12) {
  const test::Pose a = test::random_camera_looking_at_origin(rng, 1.5, 4.0, 0.3);
  const test::Pose b = test::random_camera_looking_at_origin(rng, 1.5, 4.0, 0.3);
  test::relative_motion(a, b, c.bRa, c.bta);
  const Vec3 n_w = rng.unit_vector();
  const Real d_w = rng.uniform(-0.2, 0.2);
  Vec3 n_a = a.cRw * n_w;
  Real d_a = d_w + n_a.dot(a.ctw);
  if (d_a < 0) {
    n_a = -n_a;
    d_a = -d_a;
  }
  if (d_a < 0.2) return false;
  c.n_a = n_a;
  c.d = d_a;
  c.H = c.bRa + c.bta * c.n_a.transpose() / c.d;
  c.xa.clear();
  c.xb.clear();
  c.Za.clear();
  c.Zb.clear();
  for (const Vec3& Xw : test::random_points_on_plane(rng, n_w, d_w, 60, 0.6)) {
    const Vec3 Xa = a.to_camera(Xw), Xb = b.to_camera(Xw);
    if (Xa.z() < 0.1 || Xb.z() < 0.1) continue;
    const Vec2 pa(Xa.x() / Xa.z(), Xa.y() / Xa.z()), pb(Xb.x() / Xb.z(), Xb.y() / Xb.z());
    if (pa.cwiseAbs().maxCoeff() > 1 || pb.cwiseAbs().maxCoeff() > 1) continue;  // 90 deg FOV
    c.xa.push_back(pa);
    c.xb.push_back(pb);
    c.Za.push_back(Xa.z());
    c.Zb.push_back(Xb.z());
    if (static_cast<int>(c.xa.size()) == npts) break;
  }
  return c.xa.size() >= 4 && c.bta.norm() > 0.05;
}

Real rot_err(const Mat3& Rest, const Mat3& Rtrue) {
  Vec3 tu;
  if (geometry::theta_u_from_rotation(Rest.transpose() * Rtrue, tu) != Status::Ok) return 1e9;
  return tu.norm();
}

bool finite_out(const HomographyDecomposition& o) {
  return all_finite(o.bRa) && all_finite(o.bta_over_d) && all_finite(o.n_a);
}

bool is_safe_state(const HomographyDecomposition& o) {
  return o.bRa == Mat3::Identity() && o.bta_over_d == Vec3::Zero() && o.n_a == Vec3(0, 0, 1) &&
         !o.pure_rotation;
}

}  // namespace

TEST(Decomposition, RandomCasesRecoverTrueSolution) {
  test::Rng rng(123);
  int done = 0, tries = 0, n_one = 0;
  double max_r = 0, max_t = 0, max_n = 0;
  while (done < 2000 && tries < 100000) {
    ++tries;
    Case c;
    if (!make_case(rng, c)) continue;
    ++done;
    const Real scale = (done % 2 ? 1 : -1) * std::exp(rng.uniform(-3, 3));  // scale and sign
    HomographyDecomposition out;
    Count ns = -1;
    const Status s = decompose_homography(scale * c.H, c.xa.data(), c.xb.data(),
                                          static_cast<Count>(c.xa.size()), &c.n_a, out, &ns);
    ASSERT_EQ(s, Status::Ok) << "case " << done;
    EXPECT_TRUE(ns == 1 || ns == 2) << ns;
    n_one += ns == 1 ? 1 : 0;
    const double er = rot_err(out.bRa, c.bRa);
    const double et = (out.bta_over_d - c.bta / c.d).norm() / (c.bta / c.d).norm();
    const double en = (out.n_a - c.n_a).norm();
    max_r = std::max(max_r, er);
    max_t = std::max(max_t, et);
    max_n = std::max(max_n, en);
    ASSERT_LT(er, 1e-9) << "case " << done;
    ASSERT_LT(et, 1e-9) << "case " << done;
    ASSERT_LT(en, 1e-9) << "case " << done;
    EXPECT_FALSE(out.pure_rotation);
  }
  std::printf("[ decomposition ] %d cases: max R err %.3g rad, max t/d rel err %.3g, "
              "max n err %.3g; visibility alone left 1 candidate in %d cases\n", done, max_r,
              max_t, max_n, n_one);
  EXPECT_GE(done, 1000);
}

TEST(Decomposition, CandidatesReproduceHAndTwinPairs) {
  test::Rng rng(321);
  int done = 0;
  double max_h = 0;
  while (done < 1000) {
    Case c;
    if (!make_case(rng, c)) continue;
    ++done;
    HomographyCandidates cand;
    ASSERT_EQ(homography_candidates(3 * c.H, c.xa.data(), c.xb.data(),
                                    static_cast<Count>(c.xa.size()), cand),
              Status::Ok);
    ASSERT_EQ(cand.count, 4);
    // normalization recovered the true H exactly (scale and sign)
    max_h = std::max(max_h, static_cast<double>((cand.bHa_normalized - c.H).cwiseAbs().maxCoeff()));
    int nvis = 0, ntrue = 0;
    for (int k = 0; k < 4; ++k) {
      const HomographyDecomposition& s = cand.solution[k];
      const Mat3 Hk = s.bRa + s.bta_over_d * s.n_a.transpose();
      ASSERT_LT((Hk - cand.bHa_normalized).cwiseAbs().maxCoeff(), 1e-12);
      ASSERT_NEAR(s.n_a.norm(), 1.0, 1e-13);
      ASSERT_LT((s.bRa.transpose() * s.bRa - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-13);
      ASSERT_NEAR(s.bRa.determinant(), 1.0, 1e-13);
      nvis += cand.visible[k] ? 1 : 0;
      if (rot_err(s.bRa, c.bRa) < 1e-9 && (s.n_a - c.n_a).norm() < 1e-9) {
        ++ntrue;
        EXPECT_TRUE(cand.visible[k]);
      }
    }
    EXPECT_TRUE(nvis == 1 || nvis == 2) << nvis;
    EXPECT_EQ(ntrue, 1);
    // twins (R, t, n) / (R, -t, -n): at most one of each pair visible
    EXPECT_FALSE(cand.visible[0] && cand.visible[1]);
    EXPECT_FALSE(cand.visible[2] && cand.visible[3]);
  }
  std::printf("[ decomposition ] normalized H vs true H: max abs err %.3g\n", max_h);
  EXPECT_LT(max_h, 1e-12);
}

TEST(Decomposition, SelectionRuleWithPriors) {
  // (2): the visible candidate whose normal is closest to the prior. Measure how often a
  // perturbed prior (10 deg) and the default (0,0,1) pick the true solution (informative), and
  // check the rule itself on every case.
  test::Rng rng(555);
  int done = 0, ok_perturbed = 0, ok_default = 0;
  while (done < 1000) {
    Case c;
    if (!make_case(rng, c)) continue;
    ++done;
    const Count n = static_cast<Count>(c.xa.size());
    HomographyCandidates cand;
    ASSERT_EQ(homography_candidates(c.H, c.xa.data(), c.xb.data(), n, cand), Status::Ok);
    const Vec3 prior = test::axis_angle(rng.unit_vector(), 10 * M_PI / 180) * c.n_a;
    for (int variant = 0; variant < 2; ++variant) {
      const Vec3 p = variant == 0 ? prior : Vec3(0, 0, 1);
      HomographyDecomposition out;
      ASSERT_EQ(decompose_homography(c.H, c.xa.data(), c.xb.data(), n, variant == 0 ? &p : nullptr,
                                     out),
                Status::Ok);
      int best = -1;
      for (int k = 0; k < 4; ++k) {
        if (cand.visible[k] && (best < 0 || cand.solution[k].n_a.dot(p) > cand.solution[best].n_a.dot(p)))
          best = k;
      }
      ASSERT_GE(best, 0);
      EXPECT_EQ(out.n_a, cand.solution[best].n_a);
      EXPECT_EQ(out.bRa, cand.solution[best].bRa);
      const bool is_true = (out.n_a - c.n_a).norm() < 1e-9;
      (variant == 0 ? ok_perturbed : ok_default) += is_true ? 1 : 0;
    }
    // the prior set to the twin's normal selects the twin
    int other = -1;
    for (int k = 0; k < 4; ++k)
      if (cand.visible[k] && (cand.solution[k].n_a - c.n_a).norm() > 1e-6) other = k;
    if (other >= 0) {
      HomographyDecomposition out;
      ASSERT_EQ(decompose_homography(c.H, c.xa.data(), c.xb.data(), n, &cand.solution[other].n_a, out),
                Status::Ok);
      EXPECT_EQ(out.n_a, cand.solution[other].n_a);
    }
  }
  std::printf("[ decomposition ] true solution chosen: prior 10 deg off %d/%d, default prior "
              "(0,0,1) %d/%d\n", ok_perturbed, done, ok_default, done);
  EXPECT_GE(ok_perturbed, done * 9 / 10);
}

TEST(Decomposition, DepthRatiosMatchTruth) {
  test::Rng rng(777);
  int done = 0;
  double max_tau = 0, max_rho = 0, max_tau_d = 0, max_rho_d = 0;
  while (done < 1000) {
    Case c;
    if (!make_case(rng, c)) continue;
    ++done;
    HomographyDecomposition out;
    ASSERT_EQ(decompose_homography(c.H, c.xa.data(), c.xb.data(), static_cast<Count>(c.xa.size()),
                                   &c.n_a, out),
              Status::Ok);
    for (size_t j = 0; j < c.xa.size(); ++j) {
      const double tau_true = c.Zb[j] / c.Za[j];
      const double rho_true = c.Zb[j] / c.d;
      Real tau, rho;
      // with the true motion
      const Status s = depth_ratios(c.bRa, c.bta / c.d, c.xa[j], c.xb[j], tau, rho);
      if (s == Status::Degenerate) continue;  // point on the epipolar direction (rare)
      ASSERT_EQ(s, Status::Ok);
      max_tau = std::max(max_tau, std::abs(tau - tau_true) / tau_true);
      max_rho = std::max(max_rho, std::abs(rho - rho_true) / rho_true);
      // with the decomposed motion
      ASSERT_EQ(depth_ratios(out.bRa, out.bta_over_d, c.xa[j], c.xb[j], tau, rho), Status::Ok);
      max_tau_d = std::max(max_tau_d, std::abs(tau - tau_true) / tau_true);
      max_rho_d = std::max(max_rho_d, std::abs(rho - rho_true) / rho_true);
    }
  }
  std::printf("[ decomposition ] depth ratios rel err: true motion tau %.3g rho %.3g; decomposed "
              "tau %.3g rho %.3g\n", max_tau, max_rho, max_tau_d, max_rho_d);
  EXPECT_LT(max_tau, 1e-9);
  EXPECT_LT(max_rho, 1e-9);
  EXPECT_LT(max_tau_d, 1e-9);
  EXPECT_LT(max_rho_d, 1e-9);
}

TEST(Decomposition, TranslationAlongNormal) {
  // t parallel to n (s1 or s3 = 1): the twin candidates merge; ill-conditioned (sqrt(eps)).
  test::Rng rng(9);
  double max_n = 0, max_t = 0, max_r = 0;
  for (int i = 0; i < 200; ++i) {
    const Mat3 R = rng.rotation(0.3);
    const Vec3 n = [&] { const auto r1 = rng.uniform(-0.2, 0.2); const auto r0 = rng.uniform(-0.2, 0.2); return Vec3(r0, r1, 1); }().normalized();
    const Real d = rng.uniform(1, 3);
    const Vec3 t = rng.uniform(-0.5, 0.5) * d * (R * n);  // moving along the normal
    if (t.norm() < 0.05) continue;
    const Mat3 H = R + t * n.transpose() / d;
    std::vector<Vec2> xa, xb;
    for (int j = 0; j < 8; ++j) {
      const Vec2 p = rng.uniform_vec2(-0.5, 0.5, -0.5, 0.5);
      const Vec3 m = H * Vec3(p.x(), p.y(), 1);
      xa.push_back(p);
      xb.push_back(Vec2(m.x() / m.z(), m.y() / m.z()));
    }
    HomographyDecomposition out;
    ASSERT_EQ(decompose_homography(H, xa.data(), xb.data(), 8, &n, out), Status::Ok);
    max_n = std::max(max_n, (out.n_a - n).norm());
    max_t = std::max(max_t, (out.bta_over_d - t / d).norm() / (t / d).norm());
    max_r = std::max(max_r, rot_err(out.bRa, R));
  }
  std::printf("[ decomposition ] t // n: max R err %.3g, t/d rel %.3g, n err %.3g\n", max_r, max_t,
              max_n);
  EXPECT_LT(max_r, 1e-9);
  EXPECT_LT(max_t, 1e-9);
  EXPECT_LT(max_n, 1e-9);
  // nearly parallel (t tilted by 1e-9 .. 1e-3 rad from R n): ill-conditioned, ~sqrt(eps) worst
  max_n = max_t = max_r = 0;
  for (int i = 0; i < 500; ++i) {
    const Mat3 R = rng.rotation(0.3);
    const Vec3 n = [&] { const auto r1 = rng.uniform(-0.2, 0.2); const auto r0 = rng.uniform(-0.2, 0.2); return Vec3(r0, r1, 1); }().normalized();
    const Real d = rng.uniform(1, 3);
    const Real tilt = std::exp(rng.uniform(std::log(1e-9), std::log(1e-3)));
    const Vec3 t = (i % 2 ? 0.3 : -0.3) * d * (test::axis_angle(rng.unit_vector(), tilt) * (R * n));
    const Mat3 H = R + t * n.transpose() / d;
    std::vector<Vec2> xa, xb;
    for (int j = 0; j < 8; ++j) {
      const Vec2 p = rng.uniform_vec2(-0.5, 0.5, -0.5, 0.5);
      const Vec3 m = H * Vec3(p.x(), p.y(), 1);
      xa.push_back(p);
      xb.push_back(Vec2(m.x() / m.z(), m.y() / m.z()));
    }
    HomographyDecomposition out;
    ASSERT_EQ(decompose_homography(H, xa.data(), xb.data(), 8, &n, out), Status::Ok);
    max_n = std::max(max_n, (out.n_a - n).norm());
    max_t = std::max(max_t, (out.bta_over_d - t / d).norm() / (t / d).norm());
    max_r = std::max(max_r, rot_err(out.bRa, R));
  }
  std::printf("[ decomposition ] t nearly // n: max R err %.3g, t/d rel %.3g, n err %.3g\n", max_r,
              max_t, max_n);
  EXPECT_LT(max_r, 1e-6);
  EXPECT_LT(max_t, 1e-6);
  EXPECT_LT(max_n, 1e-6);
}

TEST(Decomposition, PureRotation) {
  test::Rng rng(4);
  for (int i = 0; i < 100; ++i) {
    const Mat3 R = rng.rotation(1.0);
    std::vector<Vec2> xa, xb;
    for (int j = 0; j < 6; ++j) {
      const Vec2 p = rng.uniform_vec2(-0.5, 0.5, -0.5, 0.5);
      const Vec3 m = R * Vec3(p.x(), p.y(), 1);
      if (m.z() <= 0) continue;
      xa.push_back(p);
      xb.push_back(Vec2(m.x() / m.z(), m.y() / m.z()));
    }
    if (xa.size() < 4) continue;
    const Count n = static_cast<Count>(xa.size());
    HomographyDecomposition out;
    Count ns = -1;
    ASSERT_EQ(decompose_homography(-2.5 * R, xa.data(), xb.data(), n, nullptr, out, &ns), Status::Ok);
    EXPECT_TRUE(out.pure_rotation);
    EXPECT_EQ(ns, 1);
    EXPECT_LT(rot_err(out.bRa, R), 1e-12);
    EXPECT_EQ(out.bta_over_d, Vec3::Zero());
    EXPECT_EQ(out.n_a, Vec3(0, 0, 1));
    const Vec3 prior(0, 3, 4);
    ASSERT_EQ(decompose_homography(R, xa.data(), xb.data(), n, &prior, out), Status::Ok);
    EXPECT_LT((out.n_a - Vec3(0, 0.6, 0.8)).norm(), 1e-15);
    // depth ratios unobservable without translation
    Real tau = 7, rho = 7;
    EXPECT_EQ(depth_ratios(out.bRa, out.bta_over_d, xa[0], xb[0], tau, rho), Status::Degenerate);
    EXPECT_EQ(tau, 1);
    EXPECT_EQ(rho, 1);
  }
}

TEST(Decomposition, DegenerateInputs) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real inf = std::numeric_limits<Real>::infinity();
  test::Rng rng(1);
  Case c;
  while (!make_case(rng, c)) {
  }
  const Count n = static_cast<Count>(c.xa.size());
  HomographyDecomposition out;
  Count ns = 5;
  auto run = [&](const Mat3& H, const Vec2* xa, const Vec2* xb, Count nn) {
    out.bRa.setConstant(nan);
    ns = 5;
    return decompose_homography(H, xa, xb, nn, &c.n_a, out, &ns);
  };
  Mat3 H = c.H;
  H(1, 1) = nan;
  EXPECT_EQ(run(H, c.xa.data(), c.xb.data(), n), Status::NonFiniteInput);
  EXPECT_TRUE(is_safe_state(out));
  EXPECT_EQ(ns, 0);
  H(1, 1) = inf;
  EXPECT_EQ(run(H, c.xa.data(), c.xb.data(), n), Status::NonFiniteInput);
  EXPECT_TRUE(is_safe_state(out));
  EXPECT_EQ(run(Mat3::Zero(), c.xa.data(), c.xb.data(), n), Status::Degenerate);
  EXPECT_TRUE(is_safe_state(out));
  // rank 1 and rank 2
  const Vec3 p(1, 2, 3), q(-1, 0.5, 2);
  EXPECT_EQ(run(p * q.transpose(), c.xa.data(), c.xb.data(), n), Status::Degenerate);
  EXPECT_TRUE(is_safe_state(out));
  Mat3 r2 = c.H;
  r2.row(2) = r2.row(0) + 2 * r2.row(1);
  EXPECT_EQ(run(r2, c.xa.data(), c.xb.data(), n), Status::Degenerate);
  EXPECT_TRUE(is_safe_state(out));
  EXPECT_EQ(ns, 0);
  // tiny-but-valid scale is fine
  EXPECT_EQ(run(1e-200 * c.H, c.xa.data(), c.xb.data(), n), Status::Ok);
  EXPECT_TRUE(finite_out(out));
  // points
  EXPECT_EQ(run(c.H, c.xa.data(), c.xb.data(), 0), Status::TooFewPoints);
  EXPECT_TRUE(is_safe_state(out));
  EXPECT_EQ(run(c.H, nullptr, c.xb.data(), n), Status::InvalidArgument);
  EXPECT_TRUE(is_safe_state(out));
  EXPECT_EQ(run(c.H, c.xa.data(), c.xb.data(), -3), Status::InvalidArgument);
  EXPECT_EQ(run(c.H, c.xa.data(), c.xb.data(), kMaxCorrespondences + 1), Status::CapacityExceeded);
  EXPECT_TRUE(is_safe_state(out));
  std::vector<Vec2> xbad = c.xa;
  xbad[1].x() = nan;
  EXPECT_EQ(run(c.H, xbad.data(), c.xb.data(), n), Status::NonFiniteInput);
  EXPECT_TRUE(is_safe_state(out));
  // a point behind camera b (m_b^T H m_a < 0 against the majority): NoValidSolution
  std::vector<Vec2> xa = c.xa, xb = c.xb;
  const Vec3 hm = c.H * Vec3(xa[0].x(), xa[0].y(), 1);
  xb[0] = -10 * Vec2(hm.x(), hm.y()) / Vec2(hm.x(), hm.y()).squaredNorm() * std::abs(hm.z() + 1);
  EXPECT_EQ(run(c.H, xa.data(), xb.data(), n), Status::NoValidSolution);
  EXPECT_TRUE(is_safe_state(out));
  EXPECT_EQ(ns, 0);
  // candidates: safe and finite on failure too
  HomographyCandidates cbad;
  EXPECT_EQ(homography_candidates(Mat3::Zero(), c.xa.data(), c.xb.data(), n, cbad), Status::Degenerate);
  EXPECT_EQ(cbad.count, 0);
  EXPECT_TRUE(all_finite(cbad.bHa_normalized));
  // depth ratios
  Real tau = 3, rho = 3;
  EXPECT_EQ(depth_ratios(c.bRa, Vec3(nan, 0, 0), c.xa[0], c.xb[0], tau, rho), Status::NonFiniteInput);
  EXPECT_EQ(tau, 1);
  EXPECT_EQ(rho, 1);
  EXPECT_EQ(depth_ratios(c.bRa, Vec3::Zero(), c.xa[0], c.xb[0], tau, rho), Status::Degenerate);
  EXPECT_EQ(tau, 1);
  EXPECT_EQ(rho, 1);
  // point on the epipolar direction: t parallel to m_b
  const Vec3 t(0.1, -0.2, 1);
  EXPECT_EQ(depth_ratios(Mat3::Identity(), t, Vec2(0.1, -0.2), Vec2(0.1, -0.2), tau, rho),
            Status::Degenerate);
  EXPECT_EQ(tau, 1);
  EXPECT_EQ(rho, 1);
}
