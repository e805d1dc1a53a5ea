// Final IBVS (eq. 7): convergence from a nearby pose, saturation, DOF selection, statuses.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "control_sim.hpp"
#include "synthetic.hpp"
#include "vmnav/core/control/ibvs.hpp"
#include "vmnav/core/geometry/rotation.hpp"

using namespace vmnav;
using namespace vmnav::control;
using vmnav::test::ctl::Cam;

namespace {
struct IbvsScene {
  std::vector<Vec3> X;
  Cam goal;
  std::vector<Vec2> s_star;
  std::vector<Real> Z_star;
};

IbvsScene make_setup() {
  IbvsScene st;
  test::Rng rng(42);
  for (int i = 0; i < 8; ++i)
    [&] { const auto r2 = rng.uniform(0, 0.2); const auto r1 = rng.uniform(-0.2, 0.2); const auto r0 = rng.uniform(-0.25, 0.25); return st.X.emplace_back(r0, r1, r2); }();
  st.goal = test::ctl::look_at(Vec3(0, 0, -1), Vec3(0, 0, 0));
  st.s_star = test::ctl::project_all(st.goal, st.X);
  for (auto& X : st.X) st.Z_star.push_back(st.goal.to_cam(X).z());
  return st;
}

struct IbvsRun {
  IbvsOutput out;
  int iterations = 0;
  Cam cam;
};

IbvsRun run_ibvs(const IbvsScene& st, Cam cam, const IbvsParams& q, int max_it, double stop_rms) {
  IbvsRun r;
  for (int it = 0; it < max_it; ++it) {
    std::vector<Vec2> s = test::ctl::project_all(cam, st.X);
    std::vector<Real> Z;
    for (auto& X : st.X) Z.push_back(cam.to_cam(X).z());
    IbvsInput in;
    in.s = s.data();
    in.s_star = st.s_star.data();
    in.Z = Z.data();
    in.Z_star = st.Z_star.data();
    in.n = static_cast<Count>(s.size());
    EXPECT_EQ(compute_ibvs(in, q, r.out), Status::Ok);
    EXPECT_LE(r.out.v.head<3>().norm(), q.v_max * (1 + 1e-12));
    EXPECT_LE(r.out.v.tail<3>().norm(), q.w_max * (1 + 1e-12));
    r.iterations = it;
    if (r.out.error_rms < stop_rms) break;
    cam = cam.moved(r.out.v, 0.04);
  }
  r.cam = cam;
  return r;
}
}  // namespace

TEST(Ibvs, ConvergesFromNearbyPose) {
  const IbvsScene st = make_setup();
  Cam start = st.goal.moved((Vec6() << 0.05, -0.04, 0.08, 0.06, -0.05, 0.08).finished(), 1.0);
  for (InteractionMatrixType t :
       {InteractionMatrixType::Current, InteractionMatrixType::Desired, InteractionMatrixType::Mean}) {
    IbvsParams q;
    q.dof = DofSelection::All6;
    q.lambda = 1;
    q.interaction = t;
    q.convergence_threshold = 1e-6;
    const IbvsRun r = run_ibvs(st, start, q, 2000, 1e-7);
    EXPECT_LT(r.out.error_rms, 1e-6) << static_cast<int>(t);
    EXPECT_TRUE(r.out.converged);
    EXPECT_LT((r.cam.wtc - st.goal.wtc).norm(), 1e-5);
    Vec3 tu;
    ASSERT_EQ(geometry::theta_u_from_rotation(st.goal.wRc.transpose() * r.cam.wRc, tu), Status::Ok);
    EXPECT_LT(tu.norm(), 1e-5);
    EXPECT_EQ(r.out.rank, 6);
  }
}

TEST(Ibvs, FiveDofConvergesWhenOnlyFiveDofDiffer) {
  const IbvsScene st = make_setup();
  Cam start = st.goal.moved((Vec6() << 0.04, 0.03, -0.1, -0.04, 0.05, 0).finished(), 1.0);
  IbvsParams q;  // default: NoOpticalAxisRotation
  q.lambda = 1;
  q.convergence_threshold = 1e-6;
  const IbvsRun r = run_ibvs(st, start, q, 2000, 1e-7);
  // 5 DOF: the least-squares equilibrium keeps a tiny residual (omega_z is not controlled and
  // the path's rotations do not commute), so only a loose bound here.
  EXPECT_LT(r.out.error_rms, 1e-4);
  EXPECT_EQ(r.out.v(5), 0.0);
}

TEST(Ibvs, SaturationAndDofSelection) {
  const IbvsScene st = make_setup();
  Cam cam = st.goal.moved((Vec6() << 0.3, -0.2, 0.5, 0.2, -0.3, 0.4).finished(), 1.0);
  std::vector<Vec2> s = test::ctl::project_all(cam, st.X);
  IbvsInput in;
  in.s = s.data();
  in.s_star = st.s_star.data();
  in.n = 8;  // depths: nullptr -> default_depth
  IbvsParams q;
  q.dof = DofSelection::All6;
  q.lambda = 10;
  IbvsParams qfree = q;
  qfree.v_max = qfree.w_max = 1e9;
  IbvsOutput o, of;
  ASSERT_EQ(compute_ibvs(in, q, o), Status::Ok);
  ASSERT_EQ(compute_ibvs(in, qfree, of), Status::Ok);
  EXPECT_GT(of.v.head<3>().norm() / q.v_max + of.v.tail<3>().norm() / q.w_max, 2.0);
  EXPECT_LE(o.v.head<3>().norm(), q.v_max * (1 + 1e-12));
  EXPECT_LE(o.v.tail<3>().norm(), q.w_max * (1 + 1e-12));
  EXPECT_LT((o.v - o.saturation_scale * of.v).norm(), 1e-12);
  EXPECT_FALSE(o.converged);
  for (auto c : {std::make_pair(DofSelection::NoOpticalAxisRotation, std::vector<int>{5}),
                 std::make_pair(DofSelection::ZAndYaw, std::vector<int>{0, 1, 3, 5})}) {
    q.dof = c.first;
    ASSERT_EQ(compute_ibvs(in, q, o), Status::Ok);
    for (int i : c.second) EXPECT_EQ(o.v(i), 0.0);
    EXPECT_GT(o.v.norm(), 0.0);
  }
}

TEST(Ibvs, DegenerateInputsGiveZeroVelocity) {
  const IbvsScene st = make_setup();
  std::vector<Vec2> s = st.s_star;
  s[0].x() += 0.01;
  IbvsInput in;
  in.s = s.data();
  in.s_star = st.s_star.data();
  in.n = 8;
  IbvsParams q;
  IbvsOutput o;
  ASSERT_EQ(compute_ibvs(in, q, o), Status::Ok);
  ASSERT_GT(o.v.norm(), 0.0);
  auto expect_zero = [&](Status want, const IbvsInput& i2, const IbvsParams& q2) {
    IbvsOutput oo;
    EXPECT_EQ(compute_ibvs(i2, q2, oo), want);
    EXPECT_EQ(oo.status, want);
    EXPECT_TRUE(oo.v.isZero(0));
    EXPECT_FALSE(oo.converged);
  };
  for (Count n = 0; n < 4; ++n) {
    IbvsInput i2 = in;
    i2.n = n;
    expect_zero(Status::TooFewPoints, i2, q);
  }
  {
    IbvsInput i2 = in;
    i2.s = nullptr;
    expect_zero(Status::InvalidArgument, i2, q);
  }
  {
    std::vector<Vec2> bad = s;
    bad[2].y() = std::numeric_limits<double>::quiet_NaN();
    IbvsInput i2 = in;
    i2.s = bad.data();
    expect_zero(Status::NonFiniteInput, i2, q);
  }
  {
    std::vector<Vec2> same(8, Vec2(0.1, 0.1));
    IbvsInput i2 = in;
    i2.s = same.data();
    expect_zero(Status::Degenerate, i2, q);
  }
  {
    std::vector<Real> Z(8, 1.0);
    Z[4] = -2;
    IbvsInput i2 = in;
    i2.Z = Z.data();
    expect_zero(Status::InvalidArgument, i2, q);
    Z[4] = std::numeric_limits<double>::infinity();
    expect_zero(Status::NonFiniteInput, i2, q);
  }
  {
    IbvsParams q2 = q;
    q2.lambda = -1;
    expect_zero(Status::InvalidArgument, in, q2);
    q2 = q;
    q2.solver.relative_threshold = 0;
    expect_zero(Status::InvalidArgument, in, q2);
  }
}

// The Givens update's hypot is direct for ordinary magnitudes and scaled beyond 2^+-509: rows
// scaled by 1e200 or 1e-200 (whose squares overflow or underflow) give the least-squares
// solution of the unscaled rows (x does not depend on a common row scale), to rounding; the
// direct path agrees with the normal equations.
TEST(TwistSolver, ExtremeRowScalesGiveTheSameSolution) {
  test::Rng rng(77);
  for (int c = 0; c < 50; ++c) {
    RowVec6 rows[12];
    Real e[12];
    Eigen::Matrix<Real, 12, 6> L;
    Eigen::Matrix<Real, 12, 1> ev;
    for (int r = 0; r < 12; ++r) {
      for (int k = 0; k < 6; ++k) rows[r](k) = rng.uniform(-1, 1);
      e[r] = rng.uniform(-1, 1);
      L.row(r) = rows[r];
      ev(r) = e[r];
    }
    const Vec6 x_ls = (L.transpose() * L).ldlt().solve(L.transpose() * ev);
    for (const Real scale : {1.0, 1e200, 1e-200}) {
      RowAccumulator acc(DofSelection::All6);
      for (int r = 0; r < 12; ++r) acc.add_row(rows[r], e[r], scale);
      Vec6 x;
      Count rank = 0;
      ASSERT_EQ(acc.solve(SolverParams{}, x, rank), Status::Ok) << c << " scale " << scale;
      EXPECT_EQ(rank, 6);
      EXPECT_LT((x - x_ls).norm(), 1e-10 * (1 + x_ls.norm())) << c << " scale " << scale;
    }
  }
}

// solve() takes the back substitution where R's condition is certified (twist_solver.cpp) and
// the SVD elsewhere: either way it is the thresholded pseudo-inverse of the stacked rows,
// computed here by JacobiSVD of the 12 x 6 matrix, for conditions from 1 to 1e9 around the
// threshold (1e-6: rank 6 below ~1e6, 5 above), every dof selection.
TEST(TwistSolver, EveryConditionGivesTheThresholdedPseudoInverse) {
  test::Rng rng(91);
  const DofSelection dofs[] = {DofSelection::All6, DofSelection::NoOpticalAxisRotation, DofSelection::ZAndYaw};
  int cases = 0;
  for (const DofSelection dof : dofs) {
    Count idx[6];
    const Count k = dof_indices(dof, idx);
    for (const Real cond : {1.0, 10.0, 1e3, 1e4, 8e4, 1e5, 3e5, 1e7, 1e9}) {
      for (int c = 0; c < 20; ++c, ++cases) {
        // A = U diag(s) V^T on the selected columns, s from 1 down to 1 / cond.
        Eigen::Matrix<Real, 12, 12> Q1 = Eigen::Matrix<Real, 12, 12>::Zero();
        for (int r = 0; r < 12; ++r)
          for (int q = 0; q < 12; ++q) Q1(r, q) = rng.uniform(-1, 1);
        const Eigen::Matrix<Real, 12, 12> U = Q1.householderQr().householderQ();
        Eigen::MatrixXd Q2(k, k);
        for (int r = 0; r < k; ++r)
          for (int q = 0; q < k; ++q) Q2(r, q) = rng.uniform(-1, 1);
        const Eigen::MatrixXd V = Q2.householderQr().householderQ();
        Eigen::VectorXd sv(k);
        for (int i = 0; i < k; ++i) sv(i) = k == 1 ? 1.0 : std::pow(cond, -static_cast<Real>(i) / (k - 1));
        const Eigen::MatrixXd A = U.leftCols(k) * sv.asDiagonal() * V.transpose();
        Eigen::Matrix<Real, 12, 1> e;
        for (int r = 0; r < 12; ++r) e(r) = rng.uniform(-1, 1);
        RowAccumulator acc(dof);
        for (int r = 0; r < 12; ++r) {
          RowVec6 row = RowVec6::Zero();
          for (int j = 0; j < k; ++j) row(idx[j]) = A(r, j);
          if (k < 6) row(5) = 3.0;  // column 5 (w_z) is never selected below 6 dof: ignored
          acc.add_row(row, e(r), 1.0);
        }
        Vec6 x;
        Count rank = 0;
        ASSERT_EQ(acc.solve(SolverParams{}, x, rank), Status::Ok) << cond;
        // The reference: thresholded pseudo-inverse of A (relative threshold 1e-6).
        Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
        const Eigen::VectorXd& s = svd.singularValues();
        Eigen::VectorXd x_ref = Eigen::VectorXd::Zero(k);
        Count rank_ref = 0;
        for (int i = 0; i < k; ++i) {
          if (!(s(i) > 1e-6 * s(0))) continue;
          ++rank_ref;
          x_ref += svd.matrixV().col(i) * (svd.matrixU().col(i).dot(e) / s(i));
        }
        EXPECT_EQ(rank, rank_ref) << "k " << k << " cond " << cond;
        const Real kept_cond = std::min(cond, 1e6);
        for (int j = 0; j < k; ++j)
          EXPECT_NEAR(x(idx[j]), x_ref(j), 1e-13 * kept_cond * (1 + x_ref.norm())) << "k " << k << " cond " << cond;
        for (int i = 0; i < 6; ++i) {
          bool selected = false;
          for (int j = 0; j < k; ++j) selected = selected || idx[j] == i;
          if (!selected) EXPECT_EQ(x(i), 0.0);
        }
      }
    }
  }
  EXPECT_EQ(cases, 3 * 9 * 20);
}

TEST(TwistSolver, RankZeroAndDamping) {
  RowAccumulator acc(DofSelection::ZAndYaw);
  Vec6 x;
  Count rank = 7;
  EXPECT_EQ(acc.solve(SolverParams{}, x, rank), Status::Degenerate);  // no row
  // rows that only touch unselected columns: rank 0
  RowVec6 r = RowVec6::Zero();
  r(0) = 1;
  r(5) = 2;
  acc.add_row(r, 1.0, 1.0);
  EXPECT_EQ(acc.solve(SolverParams{}, x, rank), Status::Degenerate);
  EXPECT_TRUE(x.isZero(0));
  EXPECT_EQ(rank, 0);
  // nearly dependent columns: the small singular value is dropped
  RowAccumulator b(DofSelection::All6);
  for (int i = 0; i < 6; ++i) {
    RowVec6 row = RowVec6::Zero();
    row(i) = i == 5 ? 1e-9 : 1.0;
    b.add_row(row, 1.0, 1.0);
  }
  ASSERT_EQ(b.solve(SolverParams{}, x, rank), Status::Ok);
  EXPECT_EQ(rank, 5);
  EXPECT_EQ(x(5), 0.0);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(x(i), 1.0, 1e-14);
  SolverParams damped;
  damped.damping = 1.0;
  ASSERT_EQ(b.solve(damped, x, rank), Status::Ok);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(x(i), 0.5, 1e-14);  // sigma / (sigma^2 + 1)
  // non-finite rows latch
  RowAccumulator c(DofSelection::All6);
  c.add_row(RowVec6::Ones(), std::numeric_limits<double>::quiet_NaN(), 1.0);
  EXPECT_EQ(c.solve(SolverParams{}, x, rank), Status::NonFiniteInput);
  EXPECT_TRUE(x.isZero(0));
  // saturation contract
  Vec6 v;
  v << 3, 4, 0, 0, 0, 0.1;
  Real s = 0;
  ASSERT_EQ(saturate_twist(v, 0.5, 0.5, &s), Status::Ok);
  EXPECT_NEAR(s, 0.1, 1e-15);
  EXPECT_NEAR(v.head<3>().norm(), 0.5, 1e-15);
  v << 1, 0, 0, std::nan(""), 0, 0;
  EXPECT_EQ(saturate_twist(v, 0.5, 0.5), Status::NonFiniteInput);
  EXPECT_TRUE(v.isZero(0));
  v.setOnes();
  EXPECT_EQ(saturate_twist(v, 0, 0.5), Status::InvalidArgument);
  EXPECT_TRUE(v.isZero(0));
}
