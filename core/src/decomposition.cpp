// decomposition.cpp -- see geometry/decomposition.hpp.
#include "vmnav/core/geometry/decomposition.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

namespace vmnav::geometry {
namespace {

inline Vec3 hom(const Vec2& x) { return Vec3(x.x(), x.y(), Real(1)); }

inline Real det3(const Mat3& m) {
  return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
         m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
         m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
}

Status check_points(const Vec2* xa, const Vec2* xb, Count n) {
  if (n < 0) return Status::InvalidArgument;
  if (n > kMaxCorrespondences) return Status::CapacityExceeded;
  if (n > 0 && (xa == nullptr || xb == nullptr)) return Status::InvalidArgument;
  for (Count j = 0; j < n; ++j) {
    if (!all_finite(xa[j]) || !all_finite(xb[j])) return Status::NonFiniteInput;
  }
  return Status::Ok;
}

/// R = W U^T with U = [v2, u, v2 x u], W = [H v2, H u, H v2 x H u]; n = v2 x u; t/d = (H - R) n.
void candidate(const Mat3& H, const Vec3& v2, const Vec3& u, HomographyDecomposition& s) {
  Mat3 U;
  U.col(0) = v2;
  U.col(1) = u;
  U.col(2) = v2.cross(u);
  const Vec3 hv2 = H * v2;
  const Vec3 hu = H * u;
  Mat3 W;
  W.col(0) = hv2;
  W.col(1) = hu;
  W.col(2) = hv2.cross(hu);
  s.bRa = W * U.transpose();
  s.n_a = U.col(2);
  s.bta_over_d = (H - s.bRa) * s.n_a;
  s.pure_rotation = false;
}

}  // namespace

Status homography_candidates(const Mat3& bHa_n, const Vec2* xa_n, const Vec2* xb_n, Count n,
                             HomographyCandidates& out) {
  out = HomographyCandidates{};
  if (!all_finite(bHa_n)) return Status::NonFiniteInput;
  const Status ps = check_points(xa_n, xb_n, n);
  if (ps != Status::Ok) return ps;

  const Eigen::JacobiSVD<Mat3> svd(bHa_n, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3& sv = svd.singularValues();  // decreasing, >= 0
  if (!all_finite(sv) || !(sv(0) > Real(0))) return Status::Degenerate;
  if (!(sv(1) > kHomographyRankTolerance * sv(0))) return Status::Degenerate;
  if (!(sv(2) > kHomographyRankTolerance * sv(1))) return Status::Degenerate;

  // 1. scale: middle singular value = 1
  Mat3 H = bHa_n / sv(1);
  // 2. sign: m_b^T H m_a > 0 for the points (majority), det H > 0 without points
  Count vote = 0;
  for (Count j = 0; j < n; ++j) {
    const Real q = hom(xb_n[j]).dot(H * hom(xa_n[j]));
    if (q > Real(0)) ++vote;
    if (q < Real(0)) --vote;
  }
  const bool flip = n > 0 ? vote < 0 : det3(H) < Real(0);
  if (flip) H = -H;
  if (!all_finite(H)) return Status::NumericalFailure;

  const Real s1 = sv(0) / sv(1);
  const Real s3 = sv(2) / sv(1);
  const Mat3& V = svd.matrixV();

  if (s1 - s3 <= kPureRotationTolerance) {
    // Pure rotation: H is (up to rounding) a rotation. Nearest rotation U diag(1,1,+-1) V^T.
    const Mat3 Uu = flip ? Mat3(-svd.matrixU()) : Mat3(svd.matrixU());
    Mat3 D = Mat3::Identity();
    if (det3(Uu * V.transpose()) < Real(0)) D(2, 2) = Real(-1);
    HomographyDecomposition& s = out.solution[0];
    s.bRa = Uu * D * V.transpose();
    s.bta_over_d.setZero();
    s.n_a = Vec3(Real(0), Real(0), Real(1));
    s.pure_rotation = true;
    out.count = 1;
    out.bHa_normalized = H;
    bool vis = n > 0;
    for (Count j = 0; j < n; ++j) {
      if (!(hom(xb_n[j]).dot(H * hom(xa_n[j])) > Real(0))) vis = false;
    }
    out.visible[0] = vis;
    if (!all_finite(s.bRa)) {
      out = HomographyCandidates{};
      return Status::NumericalFailure;
    }
    return Status::Ok;
  }

  // 3. H^T H = V diag(s1^2, 1, s3^2) V^T (V from the SVD of H: no squaring of H).
  //    u_{1,2} = (sqrt(1 - s3^2) v1 +- sqrt(s1^2 - 1) v3) / sqrt(s1^2 - s3^2)
  Real one_m_s3 = (Real(1) - s3) * (Real(1) + s3);
  Real s1_m_one = (s1 - Real(1)) * (s1 + Real(1));
  // Snap to the exact "t parallel to n" case (s1 = 1 or s3 = 1) when within the SVD's own
  // rounding (8 eps): there the sqrt would turn rounding noise into sqrt(eps) errors.
  const Real snap = Real(8) * Eigen::NumTraits<Real>::epsilon();
  if (!(Real(1) - s3 > snap)) one_m_s3 = Real(0);
  if (!(s1 - Real(1) > snap)) s1_m_one = Real(0);
  const Real den = std::sqrt((s1 - s3) * (s1 + s3));
  const Real c1 = std::sqrt(one_m_s3) / den;
  const Real c3 = std::sqrt(s1_m_one) / den;
  const Vec3 v1 = V.col(0);
  const Vec3 v2 = V.col(1);
  const Vec3 v3 = V.col(2);
  const Vec3 u1 = c1 * v1 + c3 * v3;
  const Vec3 u2 = c1 * v1 - c3 * v3;
  candidate(H, v2, u1, out.solution[0]);
  candidate(H, v2, u2, out.solution[2]);
  for (int k = 0; k < 4; k += 2) {
    out.solution[k + 1].bRa = out.solution[k].bRa;
    out.solution[k + 1].bta_over_d = -out.solution[k].bta_over_d;
    out.solution[k + 1].n_a = -out.solution[k].n_a;
    out.solution[k + 1].pure_rotation = false;
  }
  for (int k = 0; k < 4; ++k) {
    const HomographyDecomposition& s = out.solution[k];
    if (!all_finite(s.bRa) || !all_finite(s.bta_over_d) || !all_finite(s.n_a)) {
      out = HomographyCandidates{};
      return Status::NumericalFailure;
    }
  }
  out.count = 4;
  out.bHa_normalized = H;

  // Visibility (1): in front of b (shared by all candidates), in front of a (per candidate).
  bool front_b = n > 0;
  for (Count j = 0; j < n; ++j) {
    if (!(hom(xb_n[j]).dot(H * hom(xa_n[j])) > Real(0))) front_b = false;
  }
  for (int k = 0; k < 4; ++k) {
    bool vis = front_b;
    for (Count j = 0; j < n && vis; ++j) {
      if (!(out.solution[k].n_a.dot(hom(xa_n[j])) > Real(0))) vis = false;
    }
    out.visible[k] = vis;
  }
  return Status::Ok;
}

Status decompose_homography(const Mat3& bHa_n, const Vec2* xa_n, const Vec2* xb_n, Count n,
                            const Vec3* normal_prior, HomographyDecomposition& out,
                            Count* n_solutions) {
  out = HomographyDecomposition{};
  if (n_solutions != nullptr) *n_solutions = 0;
  if (!all_finite(bHa_n)) return Status::NonFiniteInput;
  if (n < 1) return n < 0 ? Status::InvalidArgument : Status::TooFewPoints;

  HomographyCandidates cand;
  const Status s = homography_candidates(bHa_n, xa_n, xb_n, n, cand);
  if (s != Status::Ok) return s;

  // (2) prior normal, default (0, 0, 1)
  Vec3 prior(Real(0), Real(0), Real(1));
  if (normal_prior != nullptr && all_finite(*normal_prior)) {
    const Real pn = normal_prior->norm();
    if (pn > Real(0) && is_finite(pn)) prior = *normal_prior / pn;
  }

  int best = -1;
  Count nvis = 0;
  Real best_dot = Real(0);
  for (int k = 0; k < cand.count; ++k) {
    if (!cand.visible[k]) continue;
    ++nvis;
    const Real dp = cand.solution[k].n_a.dot(prior);
    if (best < 0 || dp > best_dot) {
      best = k;
      best_dot = dp;
    }
  }
  if (best < 0) return Status::NoValidSolution;
  out = cand.solution[best];
  if (out.pure_rotation) out.n_a = prior;
  if (n_solutions != nullptr) *n_solutions = nvis;
  return Status::Ok;
}

Status depth_ratios(const Mat3& bRa, const Vec3& bta_over_d, const Vec2& xa_n, const Vec2& xb_n,
                    Real& tau, Real& rho) {
  tau = Real(1);
  rho = Real(1);
  if (!all_finite(bRa) || !all_finite(bta_over_d) || !all_finite(xa_n) || !all_finite(xb_n)) {
    return Status::NonFiniteInput;
  }
  const Real tn = bta_over_d.norm();
  if (!(tn > static_cast<Real>(1e-12))) return Status::Degenerate;
  const Vec3 ma = hom(xa_n);
  const Vec3 mb = hom(xb_n);
  const Vec3 Rma = bRa * ma;
  const Vec3 t_x_Rma = bta_over_d.cross(Rma);
  const Vec3 t_x_mb = bta_over_d.cross(mb);
  const Real num = t_x_Rma.norm();
  const Real den = t_x_mb.norm();
  const Real sin_tol = static_cast<Real>(1e-9);
  if (!(den > sin_tol * tn * mb.norm()) || !(num > sin_tol * tn * Rma.norm())) {
    return Status::Degenerate;
  }
  // eq. (5): tau = Z_b / Z_a = ||[t]x R m_a|| / ||[t]x m_b||
  const Real tau_j = num / den;
  // eq. (5): t / Z_a = tau m_b - R m_a
  const Vec3 t_over_za = tau_j * mb - Rma;
  const Real tz = t_over_za.norm();
  if (!(tz > Real(0))) return Status::Degenerate;
  // eq. (6): rho = Z_b / d = tau ||t/d|| / ||t/Z_a||
  const Real rho_j = tau_j * tn / tz;
  if (!is_finite(tau_j) || !is_finite(rho_j)) return Status::NumericalFailure;
  tau = tau_j;
  rho = rho_j;
  return Status::Ok;
}

}  // namespace vmnav::geometry
