#include "vmnav/core/control/qualitative_law.hpp"

#include "vmnav/core/control/moments.hpp"

namespace vmnav::control {

namespace {
bool finite_positive(Real v) { return is_finite(v) && v > 0; }

Status fail(Status st, QualitativeLawOutput& out) {
  out = QualitativeLawOutput{};
  out.status = st;
  return st;
}
}  // namespace

bool valid(const QualitativeLawParams& q) {
  return finite_positive(q.lambda) && finite_positive(q.p) && q.p < 1 && is_finite(q.alpha) &&
         q.alpha >= 0 && finite_positive(q.k) && finite_positive(q.p_theta) &&
         finite_positive(q.Z_star) && finite_positive(q.d_next) && finite_positive(q.v_max) &&
         finite_positive(q.w_max) && is_finite(q.tolerance) && q.tolerance >= 0 &&
         valid(q.solver) && (q.use_area || q.use_visibility || q.use_orientation);
}

Status compute_qualitative_law(const QualitativeLawInput& in, const QualitativeLawParams& params,
                               QualitativeLawOutput& out) {
  out = QualitativeLawOutput{};
  if (!valid(params)) return fail(Status::InvalidArgument, out);
  if (in.n < kMinLawPoints) return fail(Status::TooFewPoints, out);
  if (in.n > kMaxPointsPerSet) return fail(Status::CapacityExceeded, out);
  if (in.points == nullptr || in.points_next == nullptr) return fail(Status::InvalidArgument, out);
  if (!all_finite(in.thetau) || !is_finite(in.bounds.x_min) || !is_finite(in.bounds.x_max) ||
      !is_finite(in.bounds.y_min) || !is_finite(in.bounds.y_max)) {
    return fail(Status::NonFiniteInput, out);
  }
  for (Count j = 0; j < in.n; ++j) {
    if (!all_finite(in.points[j]) || !all_finite(in.points_next[j])) {
      return fail(Status::NonFiniteInput, out);
    }
    if (in.rho != nullptr) {
      if (!is_finite(in.rho[j])) return fail(Status::NonFiniteInput, out);
      if (!(in.rho[j] > 0)) return fail(Status::InvalidArgument, out);
    }
  }

  // The moments are needed for the area term only, but coincident points are degenerate for
  // the whole law (the interest set is meaningless): always checked.
  Moments m_cur;
  Moments m_next;
  Status st = compute_moments(in.points, in.n, m_cur);
  if (!ok(st)) return fail(st, out);
  st = compute_moments(in.points_next, in.n, m_next);
  if (!ok(st)) return fail(st, out);

  QualitativeLawOutput o;
  o.area_satisfied = true;
  o.visibility_satisfied = true;
  o.orientation_satisfied = true;
  RowAccumulator acc(params.dof);

  // eq. (27): stack (e_an ; e_s ; e_theta) against (L_an ; L_s ; L_thetau), row-weighted.
  if (params.use_area) {
    AreaParams ap;
    ap.p = params.p;
    ap.k = params.k;
    ap.use_eps = params.use_eps;
    ap.Z_star = params.Z_star;
    ap.tolerance = params.tolerance;
    AreaObjective area;
    st = area_objective(m_cur, m_next, ap, area);  // eq. (9)-(13), (17)-(18)
    if (!ok(st)) return fail(st, out);
    o.a_n = area.a_n;
    o.V_an = area.term.value;
    o.area_satisfied = area.term.satisfied;
    acc.add_row(area.L, area.term.gradient, params.row_weighting ? area.term.weight : 1);
  } else {
    Real a_n = 0;
    if (ok(normalized_area(m_cur.a, m_next.a, a_n))) o.a_n = a_n;
  }

  if (params.use_visibility) {
    VisibilityParams vp;
    vp.alpha = params.alpha;
    vp.k = params.k;
    vp.tolerance = params.tolerance;
    for (Count j = 0; j < in.n; ++j) {
      const Real rho = in.rho != nullptr ? in.rho[j] : Real(1);
      PointVisibilityObjective pv;
      st = point_visibility_objective(in.points[j], rho, params.d_next, in.bounds, vp, pv);
      if (!ok(st)) return fail(st, out);  // eq. (19)-(22)
      o.V_s += pv.value;
      if (!pv.term_x.satisfied || !pv.term_y.satisfied) {
        o.visibility_satisfied = false;
        ++o.points_unsatisfied;
      }
      acc.add_row(pv.L.row(0), pv.term_x.gradient, params.row_weighting ? pv.term_x.weight : 1);
      acc.add_row(pv.L.row(1), pv.term_y.gradient, params.row_weighting ? pv.term_y.weight : 1);
    }
  }

  if (params.use_orientation) {
    OrientationParams op;
    op.p_theta = params.p_theta;
    op.k = params.k;
    op.tolerance = params.tolerance;
    OrientationObjective ori;
    st = orientation_objective(in.thetau, op, ori);  // eq. (24)-(26)
    if (!ok(st)) return fail(st, out);
    const Count n_rows = params.use_thetau_z ? 3 : 2;
    for (Count i = 0; i < n_rows; ++i) {
      o.V_theta += ori.term[i].value;
      if (!ori.term[i].satisfied) o.orientation_satisfied = false;
      acc.add_row(ori.L.row(i), ori.term[i].gradient,
                  params.row_weighting ? ori.term[i].weight : 1);
    }
  }
  o.all_satisfied = o.area_satisfied && o.visibility_satisfied && o.orientation_satisfied;
  o.rows = acc.rows();

  // eq. (28): v = -lambda (W L_S)^+ (W e)
  Vec6 x;
  Count rank = 0;
  st = acc.solve(params.solver, x, rank);
  if (!ok(st)) return fail(st, out);
  o.rank = rank;
  o.v = -params.lambda * x;
  st = saturate_twist(o.v, params.v_max, params.w_max, &o.saturation_scale);
  if (!ok(st)) return fail(st, out);
  if (!all_finite(o.v) || !is_finite(o.V_an) || !is_finite(o.V_s) || !is_finite(o.V_theta)) {
    return fail(Status::NumericalFailure, out);
  }
  o.status = Status::Ok;
  out = o;
  return Status::Ok;
}

}  // namespace vmnav::control
