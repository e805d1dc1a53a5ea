#include "vmnav/core/control/ibvs.hpp"

#include <cmath>

#include "vmnav/core/control/moments.hpp"
#include "vmnav/core/control/objectives.hpp"

namespace vmnav::control {

namespace {
bool finite_positive(Real v) { return is_finite(v) && v > 0; }

Status fail(Status st, IbvsOutput& out) {
  out = IbvsOutput{};
  out.status = st;
  return st;
}

Status check_depths(const Real* Z, Count n) {
  if (Z == nullptr) return Status::Ok;
  for (Count j = 0; j < n; ++j) {
    if (!is_finite(Z[j])) return Status::NonFiniteInput;
    if (!(Z[j] > 0)) return Status::InvalidArgument;
  }
  return Status::Ok;
}
}  // namespace

bool valid(const IbvsParams& q) {
  return finite_positive(q.lambda) && finite_positive(q.default_depth) &&
         finite_positive(q.v_max) && finite_positive(q.w_max) &&
         finite_positive(q.convergence_threshold) && valid(q.solver) &&
         (q.interaction == InteractionMatrixType::Current ||
          q.interaction == InteractionMatrixType::Desired ||
          q.interaction == InteractionMatrixType::Mean);
}

Status compute_ibvs(const IbvsInput& in, const IbvsParams& params, IbvsOutput& out) {
  out = IbvsOutput{};
  if (!valid(params)) return fail(Status::InvalidArgument, out);
  if (in.n < kMinIbvsPoints) return fail(Status::TooFewPoints, out);
  if (in.n > kMaxTrackedPoints) return fail(Status::CapacityExceeded, out);
  if (in.s == nullptr || in.s_star == nullptr) return fail(Status::InvalidArgument, out);
  Status st = check_depths(in.Z, in.n);
  if (!ok(st)) return fail(st, out);
  st = check_depths(in.Z_star, in.n);
  if (!ok(st)) return fail(st, out);
  // Finite coordinates and non-coincident point sets (both views).
  Moments m;
  st = compute_moments(in.s, in.n, m);
  if (!ok(st)) return fail(st, out);
  st = compute_moments(in.s_star, in.n, m);
  if (!ok(st)) return fail(st, out);

  RowAccumulator acc(params.dof);
  Real sq = 0;
  for (Count j = 0; j < in.n; ++j) {
    // eq. (7): e = s - s*
    const Vec2 e = in.s[j] - in.s_star[j];
    sq += e.squaredNorm();
    // eq. (21)-(22) at (s, Z) and/or (s*, Z*)
    const Real Z = in.Z != nullptr ? in.Z[j] : params.default_depth;
    const Real Zs = in.Z_star != nullptr ? in.Z_star[j] : params.default_depth;
    Mat26 L = Mat26::Zero();
    Mat26 Ls = Mat26::Zero();
    switch (params.interaction) {
      case InteractionMatrixType::Current:
        st = point_interaction_matrix(in.s[j], 1 / Z, L);
        break;
      case InteractionMatrixType::Desired:
        st = point_interaction_matrix(in.s_star[j], 1 / Zs, L);
        break;
      case InteractionMatrixType::Mean:
        st = point_interaction_matrix(in.s[j], 1 / Z, L);
        if (ok(st)) st = point_interaction_matrix(in.s_star[j], 1 / Zs, Ls);
        if (ok(st)) L = static_cast<Real>(0.5) * (L + Ls);
        break;
    }
    if (!ok(st)) return fail(st, out);
    acc.add_row(L.row(0), e.x(), 1);
    acc.add_row(L.row(1), e.y(), 1);
  }
  IbvsOutput o;
  o.error_rms = std::sqrt(sq / static_cast<Real>(in.n));
  if (!is_finite(o.error_rms)) return fail(Status::NumericalFailure, out);
  o.converged = o.error_rms < params.convergence_threshold;
  // eq. (7): v = -lambda L^+ (s - s*)
  Vec6 x;
  st = acc.solve(params.solver, x, o.rank);
  if (!ok(st)) return fail(st, out);
  o.v = -params.lambda * x;
  st = saturate_twist(o.v, params.v_max, params.w_max, &o.saturation_scale);
  if (!ok(st)) return fail(st, out);
  o.status = Status::Ok;
  out = o;
  return Status::Ok;
}

}  // namespace vmnav::control
