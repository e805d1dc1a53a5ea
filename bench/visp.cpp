// The ViSP 3.5 side: the same work with ViSP's classes, written as a ViSP user would
// (persistent objects across ticks, std::vector inputs, vpMatrix algebra).
//
// Conventions: ViSP's aHb maps points of b into a (x_a ~ aHb x_b); computeDisplacement
// returns aRb, atb / d and the normal in b. Here b = the key image (our a), a = the current
// view (our b): ViSP's aHb is our bHa.
#include <cmath>
#include <stdexcept>

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpColVector.h>
#include <visp3/core/vpMatrix.h>
#include <visp3/core/vpMomentAreaNormalized.h>
#include <visp3/core/vpMomentCentered.h>
#include <visp3/core/vpMomentDatabase.h>
#include <visp3/core/vpMomentGravityCenter.h>
#include <visp3/core/vpMomentObject.h>
#include <visp3/core/vpPixelMeterConversion.h>
#include <visp3/core/vpPoint.h>
#include <visp3/core/vpRotationMatrix.h>
#include <visp3/core/vpThetaUVector.h>
#include <visp3/core/vpTranslationVector.h>
#include <visp3/vision/vpHomography.h>
#include <visp3/visual_features/vpFeatureMomentAreaNormalized.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/visual_features/vpFeatureThetaU.h>
#include <visp3/vs/vpServo.h>

#include "cases.hpp"
#include "vmnav/core/control/objectives.hpp"

namespace vmnav::bench {
namespace {

struct VpPair {
  std::vector<double> xa, ya, xb, yb;  // ViSP's b = our a (key image), ViSP's a = our b
  explicit VpPair(const PairInputs& p) {
    for (int k = 0; k < p.n; ++k) {
      xb.push_back(p.xa[k].x());
      yb.push_back(p.xa[k].y());
      xa.push_back(p.xb[k].x());
      ya.push_back(p.xb[k].y());
    }
  }
  VpPair() = default;
};

Mat3 to_eigen(const vpArray2D<double>& H) {
  Mat3 M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) M(r, c) = H[r][c];
  return M;
}

// The qualitative law (eq. 27-28) with ViSP's features: vpFeaturePoint for L_xj,
// vpFeatureMomentAreaNormalized (discrete moments, plane A = B = 0, C = 1/a_n: the core's
// L_an with Z* = 1, checked), vpFeatureThetaU (cdRc) for L_thetau; the interval terms
// (gradients and row weights: no ViSP equivalent) with the core's scalar interval_term; the
// stacked weighted system solved as vpServo::computeControlLaw solves its own (vpMatrix
// pseudo-inverse, threshold 1e-6, relative to the largest singular value). vpServo itself
// cannot run this law: its error is s - s* and its rows cannot be weighted (and
// vpGenericFeature::error() is wrong for dimension > 1, PLATFORM.md).
struct VispLaw {
  control::QualitativeLawParams q;
  control::ImageBounds bounds;
  int n{0};
  std::vector<vpPoint> pts;
  vpMomentObject obj{3};
  vpMomentDatabase db;
  vpMomentGravityCenter g;
  vpMomentCentered mc;
  std::unique_ptr<vpMomentAreaNormalized> an;
  std::unique_ptr<vpFeatureMomentAreaNormalized> fan;
  std::vector<vpFeaturePoint> fp;
  vpFeatureThetaU ftu{vpFeatureThetaU::cdRc};

  void init(int n_points, const std::vector<Vec2>& x_next, const control::QualitativeLawParams& params,
            const control::ImageBounds& b) {
    n = n_points;
    q = params;
    bounds = b;
    pts.resize(n);
    fp.resize(n);
    // a* of the desired view (psi_{i+1}): constant while the interest set lasts.
    double xg = 0, yg = 0;
    for (int k = 0; k < n; ++k) {
      xg += x_next[k].x();
      yg += x_next[k].y();
    }
    xg /= n;
    yg /= n;
    double a_star = 0;
    for (int k = 0; k < n; ++k)
      a_star += (x_next[k].x() - xg) * (x_next[k].x() - xg) + (x_next[k].y() - yg) * (x_next[k].y() - yg);
    obj.setType(vpMomentObject::DISCRETE);
    an = std::make_unique<vpMomentAreaNormalized>(a_star, q.Z_star);
    g.linkTo(db);
    mc.linkTo(db);
    an->linkTo(db);
    fan = std::make_unique<vpFeatureMomentAreaNormalized>(db, 0, 0, 1);
  }

  // x: current points (normalized), rho: depth ratios, tu: theta-u of cdRc.
  Vec6 run(const double* x, const double* y, const double* rho, const vpThetaUVector& tu) {
    const int dof_idx[5] = {0, 1, 2, 3, 4};  // NoOpticalAxisRotation (the navigator's default)
    const int kdof = q.dof == control::DofSelection::All6 ? 6 : 5;
    const int rows = 1 + 2 * n + 2;
    vpMatrix L(rows, kdof);
    vpColVector e(rows);
    int r = 0;
    auto add = [&](const vpMatrix& Lf, unsigned row, const control::IntervalTerm& t) {
      const double w = q.row_weighting ? t.weight : 1.0;
      for (int c = 0; c < kdof; ++c) L[r][c] = w * Lf[row][kdof == 6 ? c : dof_idx[c]];
      e[r] = w * t.gradient;
      ++r;
    };
    // A. area
    for (int k = 0; k < n; ++k) {
      pts[k].set_x(x[k]);
      pts[k].set_y(y[k]);
    }
    obj.fromVector(pts);
    db.updateAll(obj);
    g.compute();
    mc.compute();
    an->compute();
    const double a_n = an->get()[0];
    control::IntervalTerm t;
    control::interval_term(a_n / q.Z_star, 1 - q.p, 1 + q.p, q.k, q.tolerance, t);
    fan->update(0, 0, 1.0 / a_n);
    fan->compute_interaction();
    add(fan->interaction(), 0, t);
    // B. visibility
    for (int k = 0; k < n; ++k) {
      fp[k].buildFrom(x[k], y[k], q.d_next * rho[k]);
      const vpMatrix Lp = fp[k].interaction();
      control::IntervalTerm tx, ty;
      control::interval_term(x[k], bounds.x_min + q.alpha, bounds.x_max - q.alpha, q.k, q.tolerance, tx);
      control::interval_term(y[k], bounds.y_min + q.alpha, bounds.y_max - q.alpha, q.k, q.tolerance, ty);
      add(Lp, 0, tx);
      add(Lp, 1, ty);
    }
    // C. orientation (theta u_x, theta u_y)
    vpThetaUVector tuc = tu;
    ftu.buildFrom(tuc);
    const vpMatrix Lt = ftu.interaction(vpFeatureThetaU::selectTUx() | vpFeatureThetaU::selectTUy());
    for (unsigned i = 0; i < 2; ++i) {
      control::interval_term(tu[i], -q.p_theta, q.p_theta, q.k, q.tolerance, t);
      add(Lt, i, t);
    }
    const vpColVector vs = -q.lambda * (L.pseudoInverse(1e-6) * e);
    Vec6 v = Vec6::Zero();
    for (int c = 0; c < kdof; ++c) v(kdof == 6 ? c : dof_idx[c]) = vs[c];
    const double nv = v.head<3>().norm(), nw = v.tail<3>().norm();
    double s = 1;
    if (nv > q.v_max) s = std::min(s, q.v_max / nv);
    if (nw > q.w_max) s = std::min(s, q.w_max / nw);
    return v * s;
  }
};

}  // namespace

struct VispImpl {
  const Inputs& in;
  VpPair planar, general, planar_exact, general_exact;
  vpHomography H_planar;
  // final servo
  vpServo task;
  std::vector<vpFeaturePoint> s, sd;
  // law alone
  VispLaw law;
  std::vector<double> lx, ly;
  vpThetaUVector ltu;
  // tick
  vpCameraParameters cam;
  VpPair next1, next2;   // psi_1 and psi_2 (normalized, ViSP's "b"); current filled per tick
  VispLaw tick_law;
  std::vector<double> cx, cy, rho;

  explicit VispImpl(const Inputs& i)
      : in(i), planar(i.planar), planar_exact(i.planar_exact),
        cam(i.nav.path->K.fx, i.nav.path->K.fy, i.nav.path->K.cx, i.nav.path->K.cy) {
    if (i.n >= 8) {
      general = VpPair(i.general);
      general_exact = VpPair(i.general_exact);
    }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H_planar[r][c] = i.H_planar(r, c);
    const LawInputs& L = i.law;
    // vpServo: default constructor + setServo (PLATFORM.md: the vpServoType constructor leaves
    // the pseudo-inverse threshold uninitialised).
    task.setServo(vpServo::EYEINHAND_CAMERA);
    task.setInteractionMatrixType(vpServo::CURRENT, vpServo::PSEUDO_INVERSE);
    task.setLambda(L.ibvs.lambda);
    s.resize(L.n);
    sd.resize(L.n);
    for (int k = 0; k < L.n; ++k) {
      sd[k].buildFrom(L.x_final[k].x(), L.x_final[k].y(), 1.0);
      s[k].buildFrom(L.x[k].x(), L.x[k].y(), L.Z[k]);
      task.addFeature(s[k], sd[k]);
    }
    law.init(L.n, L.x_next, L.law, L.bounds);
    for (int k = 0; k < L.n; ++k) {
      lx.push_back(L.x[k].x());
      ly.push_back(L.x[k].y());
    }
    ltu = vpThetaUVector(L.thetau.x(), L.thetau.y(), L.thetau.z());
    // tick: the path's psi_1 and psi_2 in normalized coordinates (the memory's, constant).
    const ImagePath& path = *i.nav.path;
    for (int k = 0; k < i.n; ++k) {
      for (int img = 1; img <= 2; ++img) {
        VpPair& P = img == 1 ? next1 : next2;
        double xn = 0, yn = 0;
        const Vec2 px = path.images[img].points[k].xp();
        vpPixelMeterConversion::convertPoint(cam, px.x(), px.y(), xn, yn);
        P.xb.push_back(xn);
        P.yb.push_back(yn);
      }
    }
    std::vector<Vec2> x1;
    for (int k = 0; k < i.n; ++k) x1.push_back(Vec2(next1.xb[k], next1.yb[k]));
    tick_law.init(i.n, x1, L.law, L.bounds);
    cx.resize(i.n);
    cy.resize(i.n);
    rho.resize(i.n);
  }

  static void estimate(const VpPair& P, bool planar, vpHomography& aHb) {
    if (planar)
      vpHomography::DLT(P.xb, P.yb, P.xa, P.ya, aHb, true);
    else
      vpHomography::HLM(P.xb, P.yb, P.xa, P.ya, false, aHb);
  }

  // One navigator tick with ViSP: the current frame's pixels to normalized coordinates; the
  // look-ahead set M_1 (psi_2 <- current) and the interest set M_0 (psi_1 <- current): their
  // homography (DLT for n < 8, HLM non-planar otherwise, as the core's planar / general
  // cases); for M_0 the decomposition (computeDisplacement), theta-u of cdRc, the depth ratios
  // (eq. 5-6 with ViSP vectors), then the law (VispLaw). Not done (the core does them): RANSAC,
  // transfer of untracked points (ViSP has no parallax transfer), the id lookup, the
  // progress test and the status.
  int tick_index = 0;
  Vec6 tick() {
    const Vec6 v = tick_on(tick_index);
    tick_index = (tick_index + 1) % kFrames;
    return v;
  }
  Vec6 tick_on(int frame) {
    const TrackedFrame& f = *in.nav.frames[static_cast<size_t>(frame)];
    const int n = in.n;
    for (int k = 0; k < n; ++k)
      vpPixelMeterConversion::convertPoint(cam, f.points[k].xp.x(), f.points[k].xp.y(), cx[k], cy[k]);
    const bool planar = n < 8;
    next2.xa = cx;
    next2.ya = cy;
    vpHomography H2;
    estimate(next2, planar, H2);
    next1.xa = cx;
    next1.ya = cy;
    vpHomography H1;
    estimate(next1, planar, H1);
    vpRotationMatrix cRn;
    vpTranslationVector ctn;
    vpColVector nrm;
    vpHomography::computeDisplacement(H1, cRn, ctn, nrm);
    const vpRotationMatrix nRc = cRn.t();
    const vpThetaUVector tu(nRc);
    const vpColVector t(ctn);
    for (int k = 0; k < n; ++k) {
      vpColVector ma(3), mb(3);
      ma[0] = next1.xb[k];
      ma[1] = next1.yb[k];
      ma[2] = 1;
      mb[0] = cx[k];
      mb[1] = cy[k];
      mb[2] = 1;
      const vpColVector Rma = static_cast<vpMatrix>(cRn) * ma;
      const double den = vpColVector::crossProd(t, mb).frobeniusNorm();
      const double tau = den > 0 ? vpColVector::crossProd(t, Rma).frobeniusNorm() / den : 1;
      const vpColVector tz = tau * mb - Rma;
      const double ntz = tz.frobeniusNorm();
      rho[k] = (ntz > 0 && t.frobeniusNorm() > 1e-12) ? tau * t.frobeniusNorm() / ntz : 1;
    }
    return tick_law.run(cx.data(), cy.data(), rho.data(), tu);
  }
};

Visp::Visp(const Inputs& in) : p_(std::make_unique<VispImpl>(in)) {}
Visp::~Visp() = default;

void Visp::dlt(Mat3& bHa) {
  vpHomography H;
  vpHomography::DLT(p_->planar.xb, p_->planar.yb, p_->planar.xa, p_->planar.ya, H, true);
  bHa = to_eigen(H);
}
void Visp::dlt_exact(Mat3& bHa) {
  vpHomography H;
  vpHomography::DLT(p_->planar_exact.xb, p_->planar_exact.yb, p_->planar_exact.xa, p_->planar_exact.ya, H, true);
  bHa = to_eigen(H);
}
void Visp::hlm(Mat3& bHa) {
  vpHomography H;
  vpHomography::HLM(p_->general.xb, p_->general.yb, p_->general.xa, p_->general.ya, false, H);
  bHa = to_eigen(H);
}
void Visp::hlm_exact(Mat3& bHa) {
  vpHomography H;
  vpHomography::HLM(p_->general_exact.xb, p_->general_exact.yb, p_->general_exact.xa, p_->general_exact.ya,
                    false, H);
  bHa = to_eigen(H);
}
void Visp::decompose(Mat3& bRa, Vec3& bta_over_d, Vec3& n_a) {
  vpRotationMatrix R;
  vpTranslationVector t;
  vpColVector nrm;
  vpHomography::computeDisplacement(p_->H_planar, R, t, nrm);
  bRa = to_eigen(R);
  bta_over_d = Vec3(t[0], t[1], t[2]);
  n_a = Vec3(nrm[0], nrm[1], nrm[2]);
}
Vec6 Visp::ibvs() {
  const LawInputs& L = p_->in.law;
  for (int k = 0; k < L.n; ++k) p_->s[k].buildFrom(L.x[k].x(), L.x[k].y(), L.Z[k]);
  const vpColVector v = p_->task.computeControlLaw();
  Vec6 out;
  for (int c = 0; c < 6; ++c) out(c) = v[c];
  return out;
}
Vec6 Visp::law() {
  return p_->law.run(p_->lx.data(), p_->ly.data(), p_->in.law.rho.data(), p_->ltu);
}
Vec6 Visp::tick() { return p_->tick(); }
Vec6 Visp::tick_on(int frame) { return p_->tick_on(frame); }

}  // namespace vmnav::bench
