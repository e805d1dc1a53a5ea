// No heap in the control core: moments, objectives, qualitative law, IBVS, solver.
#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "vmnav/core/control/ibvs.hpp"
#include "vmnav/core/control/moments.hpp"
#include "vmnav/core/control/objectives.hpp"
#include "vmnav/core/control/qualitative_law.hpp"
#include "vmnav/core/control/smooth_step.hpp"
#include "vmnav/core/control/twist_solver.hpp"

using namespace vmnav;
using namespace vmnav::control;

namespace {
// Fixed arrays (no std::vector), filled before the scopes.
struct Data {
  Vec2 cur[kMaxPointsPerSet];
  Vec2 nxt[kMaxPointsPerSet];
  Real rho[kMaxPointsPerSet];
  Count n = kMaxPointsPerSet;
  Data() {
    for (Count i = 0; i < n; ++i) {
      const Real a = static_cast<Real>(i) * static_cast<Real>(0.7);
      const Real r = static_cast<Real>(0.05) + static_cast<Real>(0.002) * static_cast<Real>(i);
      nxt[i] = Vec2(r * std::cos(a), r * std::sin(a) * static_cast<Real>(0.8));
      cur[i] = static_cast<Real>(0.6) * nxt[i] + Vec2(0.03, -0.02);
      rho[i] = static_cast<Real>(1.6) + static_cast<Real>(0.01) * static_cast<Real>(i % 5);
    }
  }
};
}  // namespace

TEST(NoHeapControl, MomentsAndObjectives) {
  Data d;
  Moments m, mn;
  Real e1 = 0, e2 = 0, an = 0;
  AreaObjective ao;
  PointVisibilityObjective pv;
  OrientationObjective oo;
  Mat26 L;
  Mat3 Lw;
  IntervalTerm t;
  Real acc = 0;
  vmnav::test::AllocScope scope;
  EXPECT_EQ(compute_moments(d.cur, d.n, m), Status::Ok);
  EXPECT_EQ(compute_moments(d.nxt, d.n, mn), Status::Ok);
  EXPECT_EQ(area_eps(m, e1, e2), Status::Ok);
  EXPECT_EQ(normalized_area(m.a, mn.a, an), Status::Ok);
  EXPECT_EQ(area_objective(m, mn, AreaParams{}, ao), Status::Ok);
  EXPECT_EQ(interval_term(0.1, -0.2, 0.3, 20, 0.05, t), Status::Ok);
  EXPECT_EQ(point_interaction_matrix(d.cur[3], 0.7, L), Status::Ok);
  EXPECT_EQ(point_visibility_objective(d.cur[3], 1.5, 1, ImageBounds{}, VisibilityParams{}, pv),
            Status::Ok);
  EXPECT_EQ(thetau_interaction_matrix(Vec3(0.1, -0.2, 0.05), Lw), Status::Ok);
  EXPECT_EQ(orientation_objective(Vec3(0.1, -0.2, 0.05), OrientationParams{}, oo), Status::Ok);
  acc += smooth_step_h(0.1, 20) + smooth_step_dh(0.1, 20) + smooth_step_g(0.1, 20) +
         smooth_step_dg(0.1, 20);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_TRUE(is_finite(acc));
}

TEST(NoHeapControl, QualitativeLawAndIbvs) {
  Data d;
  QualitativeLawInput in;
  in.points = d.cur;
  in.points_next = d.nxt;
  in.rho = d.rho;
  in.n = d.n;
  in.thetau = Vec3(0.15, -0.05, 0.02);
  QualitativeLawOutput o;
  QualitativeLawParams q;
  IbvsInput ii;
  ii.s = d.cur;
  ii.s_star = d.nxt;
  ii.Z = d.rho;
  ii.n = d.n;
  IbvsOutput io;
  IbvsParams iq;
  Vec6 v = Vec6::Ones();
  vmnav::test::AllocScope scope;
  for (DofSelection dof :
       {DofSelection::All6, DofSelection::NoOpticalAxisRotation, DofSelection::ZAndYaw}) {
    q.dof = dof;
    iq.dof = dof;
    for (int tick = 0; tick < 10; ++tick) {
      EXPECT_EQ(compute_qualitative_law(in, q, o), Status::Ok);
      EXPECT_EQ(compute_ibvs(ii, iq, io), Status::Ok);
    }
    for (InteractionMatrixType t : {InteractionMatrixType::Desired, InteractionMatrixType::Mean}) {
      iq.interaction = t;
      EXPECT_EQ(compute_ibvs(ii, iq, io), Status::Ok);
    }
    iq.interaction = InteractionMatrixType::Current;
  }
  // failure paths too
  in.n = 2;
  EXPECT_EQ(compute_qualitative_law(in, q, o), Status::TooFewPoints);
  ii.n = 2;
  EXPECT_EQ(compute_ibvs(ii, iq, io), Status::TooFewPoints);
  SolverParams damped;
  damped.damping = 0.1;
  RowAccumulator acc(DofSelection::All6);
  for (int i = 0; i < 6; ++i) acc.add_row(RowVec6::Ones() + RowVec6::Unit(i), 1, 0.5);
  Vec6 x;
  Count rank = 0;
  EXPECT_EQ(acc.solve(damped, x, rank), Status::Ok);
  EXPECT_EQ(saturate_twist(v, 0.5, 0.5), Status::Ok);
  EXPECT_EQ(scope.allocations(), 0u);
}
