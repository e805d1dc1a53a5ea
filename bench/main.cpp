// vmnav-bench (issue 8, docs/benchmarks.md): the tick's cost against ViSP 3.5 and OpenCV on
// the same inputs, allocations per call, numerical agreement, the worst tick, the CAN bus load.
//
//   vmnav-bench [--out DIR] [google-benchmark flags]   all of it; exit 1 if one of our cases
//                                                      allocates or an agreement check fails
// Instruction counts: vmnav-bench-steps (steps_driver.cpp) under callgrind.
#include <benchmark/benchmark.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "alloc_counter.hpp"
#include "cases.hpp"
#include "vmnav/core/geometry/fundamental.hpp"
#include "vmnav/core/geometry/homography.hpp"
#include "vmnav/core/geometry/rotation.hpp"

using namespace vmnav;
using namespace vmnav::bench;

namespace {

const int kPointCounts[] = {4, 16, 64};

// ---- tolerances (docs/benchmarks.md, "Agreement") --------------------------------------------
constexpr double kTolExactH = 1e-6;     // noise-free pairs: max transfer difference [px]
constexpr double kTolNoisyH = 0.25;     // 0.3 px noise: max transfer difference between estimators [px]
constexpr double kTolOcvExactH = 1e-3;  // OpenCV converts the points to float [px]
constexpr double kTolRotation = 1e-6;   // noise-free general case: rotation vs truth [rad]
constexpr double kTolDecomp = 1e-9;     // same H in: R, t/d, n [abs]
constexpr double kTolF = 1e-6;          // noise-free 8-point F, unit norm, up to sign [abs]
constexpr double kTolVelocity = 1e-9;   // same inputs in: |v_a - v_b| / |v_a| [-]
constexpr double kTolTick = 1e-6;       // one tick, planar (n = 4): |v_ours - v_visp| / |v| [-]

struct Check {
  std::string what;
  int n;
  double value;
  double tol;
  std::string unit;
  bool pass() const { return std::isfinite(value) && value <= tol; }
};
std::vector<Check> g_checks;

void check(const std::string& what, int n, double value, double tol, const std::string& unit) {
  g_checks.push_back({what, n, value, tol, unit});
}

// Largest pixel distance between the transfers of the points xa by two homographies.
double transfer_difference_px(const Mat3& H1, const Mat3& H2, const std::vector<Vec2>& xa, const Intrinsics& K) {
  double worst = 0;
  for (const Vec2& x : xa) {
    Vec2 y1, y2;
    if (transfer_homography(H1, x, y1) != Status::Ok || transfer_homography(H2, x, y2) != Status::Ok) return INFINITY;
    worst = std::max(worst, (K.to_pixel(y1) - K.to_pixel(y2)).norm());
  }
  return worst;
}

double rotation_angle(const Mat3& A, const Mat3& B) {
  Vec3 tu;
  if (geometry::theta_u_from_rotation(A.transpose() * B, tu) != Status::Ok) return INFINITY;
  return tu.norm();
}

// Decomposition of a plane homography of the general case (the virtual plane through the
// reference points, or HLM's): the candidate rotation closest to the truth (twin ambiguity).
double best_rotation_error(const Mat3& H, const Mat3& truth) {
  geometry::HomographyCandidates c;
  if (geometry::homography_candidates(H / H.norm(), nullptr, nullptr, 0, c) != Status::Ok) return INFINITY;
  double best = INFINITY;
  for (Count k = 0; k < c.count; ++k) best = std::min(best, rotation_angle(c.solution[k].bRa, truth));
  return best;
}

double rel(const Vec6& a, const Vec6& b) { return (a - b).norm() / std::max(a.norm(), 1e-300); }

void agreement(const Inputs& in, Visp& vp, Ocv& cv) {
  const int n = in.n;
  const Intrinsics K;
  // Planar homography: noise-free (every estimator is exact) and noisy (each its own
  // least-squares criterion; they must agree to a fraction of the noise).
  Mat3 ours, other;
  estimate_homography_dlt(in.planar_exact.xa.data(), in.planar_exact.xb.data(), n, ours);
  vp.dlt_exact(other);
  check("homography DLT, noise-free: ours vs ViSP DLT (max transfer diff)", n,
        transfer_difference_px(ours, other, in.planar_exact.xa, K), kTolExactH, "px");
  cv.find_homography_exact(other);
  check("homography DLT, noise-free: ours vs OpenCV findHomography(0)", n,
        transfer_difference_px(ours, other, in.planar_exact.xa, K), kTolOcvExactH, "px");
  vp.dlt(other);
  check("homography DLT, 0.3 px noise: ours vs ViSP DLT", n,
        transfer_difference_px(in.H_planar, other, in.planar.xa, K), kTolNoisyH, "px");
  cv.find_homography(other);
  check("homography DLT, 0.3 px noise: ours vs OpenCV findHomography(0)", n,
        transfer_difference_px(in.H_planar, other, in.planar.xa, K), kTolNoisyH, "px");
  // General case (n >= 8): the plane differs (ours: through 3 reference points; HLM: its
  // own); the rotation does not: each decomposed, best candidate vs the true rotation.
  if (n >= 8) {
    AffineStructure s;
    estimate_affine_structure(in.general_exact.xa.data(), in.general_exact.xb.data(), n, in.general_exact.ref, s);
    check("general case, noise-free: rotation from ours (affine structure) vs truth", n,
          best_rotation_error(s.bHa, in.general_exact.bRa), kTolRotation, "rad");
    vp.hlm_exact(other);
    check("general case, noise-free: rotation from ViSP HLM vs truth", n,
          best_rotation_error(other, in.general_exact.bRa), kTolRotation, "rad");
    Mat3 F1, F2;
    estimate_fundamental_8pt(in.general_exact.xa.data(), in.general_exact.xb.data(), n, F1);
    cv.find_fundamental_exact(F2);
    F2 /= F2.norm();
    check("general case, noise-free: ours 8-point F vs OpenCV FM_8POINT (unit norm, sign)", n,
          std::min((F1 - F2).cwiseAbs().maxCoeff(), (F1 + F2).cwiseAbs().maxCoeff()), kTolF, "abs");
  }
  // Decomposition of the same H: our 4 candidates = OpenCV's 4 solutions (any order); ViSP's
  // one solution is one of ours; our selected one is one of the solutions OpenCV keeps.
  geometry::HomographyCandidates cand;
  geometry::homography_candidates(in.H_planar, in.planar.xa.data(), in.planar.xb.data(), n, cand);
  std::vector<Mat3> R;
  std::vector<Vec3> t, nn;
  std::vector<int> kept;
  cv.decompose(&R, &t, &nn, &kept);
  auto diff = [](const geometry::HomographyDecomposition& d, const Mat3& R2, const Vec3& t2, const Vec3& n2) {
    // t/d and n up to the common sign of the pair (the twin of a solution has (-t, -n)).
    const double e1 = std::max((d.bta_over_d - t2).cwiseAbs().maxCoeff(), (d.n_a - n2).cwiseAbs().maxCoeff());
    const double e2 = std::max((d.bta_over_d + t2).cwiseAbs().maxCoeff(), (d.n_a + n2).cwiseAbs().maxCoeff());
    return std::max((d.bRa - R2).cwiseAbs().maxCoeff(), std::min(e1, e2));
  };
  double worst = (cand.count == static_cast<Count>(R.size()) && cand.count > 0) ? 0 : INFINITY;
  for (Count k = 0; k < cand.count && std::isfinite(worst); ++k) {
    double best = INFINITY;
    for (size_t j = 0; j < R.size(); ++j) best = std::min(best, diff(cand.solution[k], R[j], t[j], nn[j]));
    worst = std::max(worst, best);
  }
  check("decomposition: our 4 candidates vs OpenCV decomposeHomographyMat (R, t/d, n)", n, worst, kTolDecomp, "abs");
  geometry::HomographyDecomposition sel;
  decompose_homography(in.H_planar, in.planar.xa.data(), in.planar.xb.data(), n, nullptr, sel);
  double best = INFINITY;
  for (int j : kept) best = std::min(best, diff(sel, R[j], t[j], nn[j]));
  check("decomposition: our selected solution among OpenCV's visible ones", n, best, kTolDecomp, "abs");
  Mat3 vR;
  Vec3 vt, vn;
  vp.decompose(vR, vt, vn);
  best = INFINITY;
  for (Count k = 0; k < cand.count; ++k) best = std::min(best, diff(cand.solution[k], vR, vt, vn));
  check("decomposition: ViSP computeDisplacement's solution among our candidates", n, best, kTolDecomp, "abs");
  // Control laws on the same inputs.
  const LawInputs& L = in.law;
  control::IbvsInput ii;
  ii.s = L.x.data();
  ii.s_star = L.x_final.data();
  ii.Z = L.Z.data();
  ii.n = n;
  control::IbvsOutput io;
  control::compute_ibvs(ii, L.ibvs, io);
  check("final servo: ours compute_ibvs vs vpServo::computeControlLaw (velocity)", n, rel(io.v, vp.ibvs()),
        kTolVelocity, "rel");
  control::QualitativeLawInput qi;
  qi.points = L.x.data();
  qi.points_next = L.x_next.data();
  qi.rho = L.rho.data();
  qi.n = n;
  qi.thetau = L.thetau;
  qi.bounds = L.bounds;
  control::QualitativeLawOutput qo;
  control::compute_qualitative_law(qi, L.law, qo);
  check("qualitative law: ours vs ViSP features + pseudo-inverse (velocity)", n, rel(qo.v, vp.law()), kTolVelocity,
        "rel");
  if (n < 8) {  // planar: the same homography, decomposition and law in both ticks
    OursStep step(in.nav, false, false);
    const NavOutput o = step.run();
    check("one tick (planar, n = 4, limits off): ours Navigator::step vs the ViSP tick", n, rel(o.v, vp.tick_on(0)),
          kTolTick, "rel");
  }
}

// ---- benchmarks -----------------------------------------------------------------------------
struct Row {
  double ns{NAN};       // CPU time per call
  double allocs{NAN};   // allocations per call
};
std::map<std::string, Row> g_rows;  // key: "case|impl|n"

std::string key(const std::string& c, const std::string& impl, int n) {
  return c + "|" + impl + "|" + std::to_string(n);
}

void add_case(const std::string& c, const std::string& impl, int n, std::function<void()> fn) {
  const std::string k = key(c, impl, n);
  // Steady-state allocations: after a warm-up (first-call caches, vector growth).
  for (int i = 0; i < 5; ++i) fn();
  g_rows[k].allocs = allocations_per_call(fn, 20);
  benchmark::RegisterBenchmark((c + "/" + impl + "/" + std::to_string(n)).c_str(),
                               [fn, k](benchmark::State& st) {
                                 for (auto _ : st) fn();
                                 st.counters["allocs"] = g_rows[k].allocs;
                               });
}

class Collector : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration) continue;
      std::string name = r.benchmark_name();
      std::replace(name.begin(), name.end(), '/', '|');
      g_rows[name].ns = r.GetAdjustedCPUTime();  // time unit: ns (default)
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

// ---- the worst tick -------------------------------------------------------------------------
struct TickStats {
  int n;
  double min_us, median_us, p99_us, p999_us, max_us;
  bool fifo;
};

double now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e9 + ts.tv_nsec;
}

// As the executive runs it: SCHED_FIFO 80 and locked memory when permitted.
class RealTime {
 public:
  RealTime() {
    sched_param sp{};
    sp.sched_priority = 80;
    old_policy_ = sched_getscheduler(0);
    sched_getparam(0, &old_sp_);
    fifo_ = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
    mlockall(MCL_CURRENT | MCL_FUTURE);
  }
  ~RealTime() {
    if (fifo_) sched_setscheduler(0, old_policy_, &old_sp_);
    munlockall();
  }
  bool fifo() const { return fifo_; }
  void yield_now_and_then(int i) const {  // let the kernel's threads run: no RT throttling
    if (fifo_ && i % 100 == 99) sched_yield();
  }

 private:
  int old_policy_{0};
  sched_param old_sp_{};
  bool fifo_{false};
};

TickStats stats_of(int n, std::vector<double>& t, bool fifo) {
  std::sort(t.begin(), t.end());
  auto q = [&](double p) { return t[std::min<size_t>(t.size() - 1, static_cast<size_t>(p * t.size()))]; };
  return {n, t.front(), q(0.5), q(0.99), q(0.999), t.back(), fifo};
}

// The steady tick: the same work every tick (the scene keeps M_0 with every point tracked).
TickStats worst_tick(const Inputs& in, int steps) {
  OursStep s(in.nav, true, true);
  for (int i = 0; i < 100; ++i) s.run();
  std::vector<double> t(steps);
  const RealTime rt;
  for (int i = 0; i < steps; ++i) {
    const double t0 = now_ns();
    benchmark::DoNotOptimize(s.run());
    t[i] = (now_ns() - t0) / 1e3;
    rt.yield_now_and_then(i);
  }
  return stats_of(in.n, t, rt.fifo());
}

// The first tick after load(): every structure computed (the reference points and the key
// images' structure of the interest set and of the look-ahead set, RANSAC without its
// homography probe): the bench scene's set change (a real path's, with up to three
// look-ahead sets in view, can cost more: vmnav-bench-replay times those). load() is not timed.
TickStats first_tick(const Inputs& in, int reps) {
  auto nav = std::make_unique<Navigator>();
  const NavigatorParams p;
  std::vector<double> t(reps);
  const RealTime rt;
  for (int i = 0; i < reps; ++i) {
    if (nav->load(in.nav.path.get(), p) != Status::Ok) throw std::runtime_error("Navigator::load");
    const double t0 = now_ns();
    const NavOutput o = nav->step(*in.nav.frames[0], 0.001 * (i + 1));
    t[i] = (now_ns() - t0) / 1e3;
    if (o.status.state != NavState::Navigating) throw std::runtime_error("first tick: not navigating");
    rt.yield_now_and_then(i);
  }
  return stats_of(in.n, t, rt.fifo());
}

// ---- CAN bus load ---------------------------------------------------------------------------
// Classic CAN, 11-bit id, DLC s bytes: 47 + 8 s bits without stuffing (SOF, id, RTR, IDE, r0,
// DLC, data, CRC, CRC delim., ACK, ACK delim., EOF 7, IFS 3), and at most
// floor((34 + 8 s - 1) / 4) stuff bits (the 34 + 8 s bits from SOF to the CRC are stuffed:
// Davis, Burns, Bril, Lukkien 2007). Three frames of DLC 8 a tick (docs/wire-format.md).
struct BusLoad {
  int bits_min, bits_max;
};
BusLoad frame_bits(int dlc) { return {47 + 8 * dlc, 47 + 8 * dlc + (34 + 8 * dlc - 1) / 4}; }

}  // namespace

int main(int argc, char** argv) {
  std::string out_dir = "out/bench";
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out_dir = argv[++i];
    } else {
      args.push_back(argv[i]);
    }
  }
  cv::setNumThreads(1);  // ours is single-threaded; these problems are too small to split
  std::map<int, std::unique_ptr<Inputs>> inputs;
  std::map<int, std::unique_ptr<Visp>> visp;
  std::map<int, std::unique_ptr<Ocv>> ocv;
  std::map<int, std::unique_ptr<OursStep>> step, step_norobust;
  for (int n : kPointCounts) {
    inputs[n] = std::make_unique<Inputs>(make_inputs(n));
    visp[n] = std::make_unique<Visp>(*inputs[n]);
    ocv[n] = std::make_unique<Ocv>(*inputs[n]);
    step[n] = std::make_unique<OursStep>(inputs[n]->nav, true, true);
    step_norobust[n] = std::make_unique<OursStep>(inputs[n]->nav, false, true);
    // The scene keeps the navigator on M_0 with every point tracked: same work every tick.
    for (int i = 0; i < 50; ++i) {
      for (OursStep* s : {step[n].get(), step_norobust[n].get()}) {
        const NavOutput o = s->run();
        if (o.status.state != NavState::Navigating || o.status.interest_set != 0 || o.status.tracked_count != n) {
          std::fprintf(stderr, "vmnav-bench: the %d-point scene left M_0 (state %s, set %d, tracked %d)\n", n,
                       to_string(o.status.state), o.status.interest_set, o.status.tracked_count);
          return 2;
        }
      }
    }
    agreement(*inputs[n], *visp[n], *ocv[n]);
  }
  std::printf("== agreement on the same inputs\n");
  bool agree = true;
  for (const Check& c : g_checks) {
    std::printf("  %-4s n=%-2d %-86s %.3g %s (tol %.0e)\n", c.pass() ? "ok" : "FAIL", c.n, c.what.c_str(), c.value,
                c.unit.c_str(), c.tol);
    agree = agree && c.pass();
  }

  for (int n : kPointCounts) {
    Inputs& in = *inputs[n];
    Visp& vp = *visp[n];
    Ocv& cv = *ocv[n];
    OursStep& s = *step[n];
    OursStep& sn = *step_norobust[n];
    add_case("step", "ours", n, [&s] { benchmark::DoNotOptimize(s.run()); });
    add_case("step_norobust", "ours", n, [&sn] { benchmark::DoNotOptimize(sn.run()); });
    add_case("step", "visp", n, [&vp] { benchmark::DoNotOptimize(vp.tick()); });
    add_case("law", "ours", n, [&in] {
      const LawInputs& L = in.law;
      control::QualitativeLawInput qi;
      qi.points = L.x.data();
      qi.points_next = L.x_next.data();
      qi.rho = L.rho.data();
      qi.n = L.n;
      qi.thetau = L.thetau;
      qi.bounds = L.bounds;
      control::QualitativeLawOutput qo;
      control::compute_qualitative_law(qi, L.law, qo);
      benchmark::DoNotOptimize(qo);
    });
    add_case("law", "visp", n, [&vp] { benchmark::DoNotOptimize(vp.law()); });
    add_case("final_servo", "ours", n, [&in] {
      const LawInputs& L = in.law;
      control::IbvsInput ii;
      ii.s = L.x.data();
      ii.s_star = L.x_final.data();
      ii.Z = L.Z.data();
      ii.n = L.n;
      control::IbvsOutput io;
      control::compute_ibvs(ii, L.ibvs, io);
      benchmark::DoNotOptimize(io);
    });
    add_case("final_servo", "visp", n, [&vp] { benchmark::DoNotOptimize(vp.ibvs()); });
    add_case("homography_planar", "ours", n, [&in] {
      Mat3 H;
      estimate_homography_dlt(in.planar.xa.data(), in.planar.xb.data(), in.n, H);
      benchmark::DoNotOptimize(H);
    });
    add_case("homography_planar", "visp", n, [&vp] {
      Mat3 H;
      vp.dlt(H);
      benchmark::DoNotOptimize(H);
    });
    add_case("homography_planar", "opencv", n, [&cv] {
      Mat3 H;
      cv.find_homography(H);
      benchmark::DoNotOptimize(H);
    });
    if (n >= 8) {
      add_case("homography_general", "ours", n, [&in] {
        AffineStructure a;
        estimate_affine_structure(in.general.xa.data(), in.general.xb.data(), in.n, in.general.ref, a);
        benchmark::DoNotOptimize(a);
      });
      add_case("homography_general", "visp", n, [&vp] {
        Mat3 H;
        vp.hlm(H);
        benchmark::DoNotOptimize(H);
      });
      add_case("homography_general", "opencv", n, [&cv] {
        Mat3 F;
        cv.find_fundamental(F);
        benchmark::DoNotOptimize(F);
      });
    }
    add_case("decomposition", "ours", n, [&in] {
      geometry::HomographyDecomposition d;
      geometry::decompose_homography(in.H_planar, in.planar.xa.data(), in.planar.xb.data(), in.n, nullptr, d);
      benchmark::DoNotOptimize(d);
    });
    add_case("decomposition", "visp", n, [&vp] {
      Mat3 R;
      Vec3 t, nn;
      vp.decompose(R, t, nn);
      benchmark::DoNotOptimize(R);
    });
    add_case("decomposition", "opencv", n, [&cv] { benchmark::DoNotOptimize(cv.decompose()); });
  }
  int bargc = static_cast<int>(args.size());
  benchmark::Initialize(&bargc, args.data());
  Collector collector;
  benchmark::RunSpecifiedBenchmarks(&collector);
  benchmark::Shutdown();

  std::vector<TickStats> ticks;
  for (int n : kPointCounts) ticks.push_back(worst_tick(*inputs[n], 20000));
  std::vector<TickStats> firsts;
  for (int n : kPointCounts) firsts.push_back(first_tick(*inputs[n], 2000));

  // ---- tables ----
  struct CaseDef {
    const char* id;
    const char* label;
    const char* ours_id;
  };
  const CaseDef cases[] = {
      {"step", "navigator step (ours: default, RANSAC on)", "step"},
      {"step", "navigator step (ours: RANSAC off)", "step_norobust"},
      {"law", "qualitative law alone", "law"},
      {"final_servo", "final servo alone (IBVS)", "final_servo"},
      {"homography_planar", "homography, planar DLT", "homography_planar"},
      {"homography_general", "general case (ours: affine structure; ViSP: HLM; OpenCV: 8-point F)",
       "homography_general"},
      {"decomposition", "decomposition (+ visibility selection)", "decomposition"},
  };
  std::ostringstream md, csv;
  csv << "case,n,ours_ns,visp_ns,opencv_ns,ours_over_visp,ours_over_opencv,ours_allocs,visp_allocs,opencv_allocs\n";
  md << "| case | n | ours [us] | ViSP [us] | OpenCV [us] | ours/ViSP | ours/OpenCV | allocs ours / ViSP / OpenCV |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  bool zero_allocs = true;
  auto fmt = [](double v, const char* f) {
    if (!std::isfinite(v)) return std::string("-");
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return std::string(b);
  };
  for (const CaseDef& c : cases) {
    for (int n : kPointCounts) {
      const auto o = g_rows.find(key(c.ours_id, "ours", n));
      if (o == g_rows.end()) continue;
      const Row& r = o->second;
      const Row v = g_rows.count(key(c.id, "visp", n)) ? g_rows[key(c.id, "visp", n)] : Row{};
      const Row cvr = g_rows.count(key(c.id, "opencv", n)) ? g_rows[key(c.id, "opencv", n)] : Row{};
      if (r.allocs != 0) zero_allocs = false;
      csv << c.ours_id << "," << n << "," << r.ns << "," << v.ns << "," << cvr.ns << "," << r.ns / v.ns << ","
          << r.ns / cvr.ns << "," << r.allocs << "," << v.allocs << "," << cvr.allocs << "\n";
      md << "| " << c.label << " | " << n << " | " << fmt(r.ns / 1e3, "%.2f") << " | " << fmt(v.ns / 1e3, "%.2f")
         << " | " << fmt(cvr.ns / 1e3, "%.2f") << " | " << fmt(r.ns / v.ns, "%.3f") << " ("
         << fmt(v.ns / r.ns, "%.1f") << "x) | " << fmt(r.ns / cvr.ns, "%.3f") << " (" << fmt(cvr.ns / r.ns, "%.1f")
         << "x) | " << fmt(r.allocs, "%.0f") << " / " << fmt(v.allocs, "%.1f") << " / " << fmt(cvr.allocs, "%.1f")
         << " |\n";
    }
  }
  md << "\n(x): how many times faster ours is (other / ours); below 1x ours is slower. '-': no such case.\n";
  std::ostringstream tk;
  tk << "| tick | n | min [us] | median [us] | p99 [us] | p99.9 [us] | max [us] | max / 1 ms | SCHED_FIFO |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  std::ofstream dat(out_dir + "/tick_cost.dat");
  dat << "# n ours_step_us ours_step_norobust_us visp_step_us ours_final_servo_us visp_final_servo_us "
         "ours_steady_tick_p999_us ours_first_tick_p999_us\n";
  auto tick_row = [&](const char* kind, const TickStats& t) {
    tk << "| " << kind << " | " << t.n << " | " << fmt(t.min_us, "%.1f") << " | " << fmt(t.median_us, "%.1f") << " | "
       << fmt(t.p99_us, "%.1f") << " | " << fmt(t.p999_us, "%.1f") << " | " << fmt(t.max_us, "%.1f") << " | "
       << fmt(t.max_us / 1000.0 * 100, "%.1f") << " % | " << (t.fifo ? "yes" : "no") << " |\n";
  };
  for (size_t i = 0; i < ticks.size(); ++i) {
    const TickStats& t = ticks[i];
    tick_row("steady (20000)", t);
    dat << t.n << " " << g_rows[key("step", "ours", t.n)].ns / 1e3 << " "
        << g_rows[key("step_norobust", "ours", t.n)].ns / 1e3 << " " << g_rows[key("step", "visp", t.n)].ns / 1e3 << " "
        << g_rows[key("final_servo", "ours", t.n)].ns / 1e3 << " " << g_rows[key("final_servo", "visp", t.n)].ns / 1e3
        << " " << t.p999_us << " " << firsts[i].p999_us << "\n";
    csv << "worst_tick," << t.n << "," << t.max_us * 1e3 << ",,,,,,,\n";
  }
  for (const TickStats& t : firsts) {
    tick_row("first after load (2000)", t);
    csv << "first_tick_max," << t.n << "," << t.max_us * 1e3 << ",,,,,,,\n";
  }
  std::ostringstream bus;
  const BusLoad f = frame_bits(8);
  bus << "| bus | bits a tick (3 frames, DLC 8) | load at 1 kHz, no stuffing | worst-case stuffing |\n"
      << "|---|---|---|---|\n";
  for (double rate : {500e3, 1e6}) {
    bus << "| " << rate / 1e3 << " kbit/s | " << 3 * f.bits_min << " - " << 3 * f.bits_max << " | "
        << fmt(3 * f.bits_min * 1000.0 / rate * 100, "%.1f") << " % | " << fmt(3 * f.bits_max * 1000.0 / rate * 100, "%.1f")
        << " % |\n";
  }
  std::ostringstream ag;
  ag << "| check | n | value | tolerance | |\n|---|---|---|---|---|\n";
  for (const Check& c : g_checks)
    ag << "| " << c.what << " | " << c.n << " | " << fmt(c.value, "%.2g") << " " << c.unit << " | "
       << fmt(c.tol, "%.0e") << " | " << (c.pass() ? "ok" : "**FAIL**") << " |\n";

  std::ofstream(out_dir + "/results.csv") << csv.str();
  std::ofstream(out_dir + "/results.md") << "## Cost per call (CPU time, same run)\n\n"
                                         << md.str() << "\n## The tick, call by call (ours, default params; steady: "
                                         << "20000 steps; first after load: 2000 loads, load() not timed)\n\n"
                                         << tk.str() << "\n## CAN bus load of the wire format\n\n"
                                         << bus.str() << "\n## Agreement\n\n"
                                         << ag.str();
  std::printf("\n%s\n%s\n%s\n", md.str().c_str(), tk.str().c_str(), bus.str().c_str());
  std::printf("results: %s/results.md, %s/results.csv, %s/tick_cost.dat\n", out_dir.c_str(), out_dir.c_str(),
              out_dir.c_str());
  if (!zero_allocs) std::printf("FAIL: one of our cases allocates (see the allocs column)\n");
  if (!agree) std::printf("FAIL: an agreement check failed (see above)\n");
  return zero_allocs && agree ? 0 : 1;
}
