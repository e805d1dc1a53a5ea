// The benchmarked work, per library, on the same inputs (docs/benchmarks.md, "Cases").
// ours.cpp: the core; visp.cpp: ViSP 3.5; ocv.cpp: OpenCV. Each object prepares its inputs in
// the library's own types once (untimed), then run() does one call's work (timed).
#pragma once

#include <memory>
#include <vector>

#include "scene.hpp"
#include "vmnav/core/control/ibvs.hpp"
#include "vmnav/core/control/qualitative_law.hpp"
#include "vmnav/core/geometry/decomposition.hpp"
#include "vmnav/core/geometry/transfer.hpp"
#include "vmnav/core/nav/navigator.hpp"

namespace vmnav::bench {

/// Inputs of the control laws alone, taken from the navigator scene: the current view
/// (normalized, noisy), psi_1 (the interest set's next image), psi_2 (the final image),
/// rho_j = Z_j / d_1 (true depths, d_1 = 4 m), Z_j, theta-u of nRc (psi_1 <- current, true).
struct LawInputs {
  int n{0};
  std::vector<Vec2> x, x_next, x_final;
  std::vector<Real> rho, Z;
  Vec3 thetau{Vec3::Zero()};
  control::ImageBounds bounds{};
  control::QualitativeLawParams law{};  ///< the navigator's defaults (law_params of navigator.cpp)
  control::IbvsParams ibvs{};           ///< All6, Current, no saturation (1e9)
};
LawInputs make_law_inputs(const NavInputs& nav);

/// Everything one point count needs.
struct Inputs {
  int n{0};
  PairInputs planar, general;              ///< noisy (0.3 px): benchmarked and checked
  PairInputs planar_exact, general_exact;  ///< same scene, no noise: tight agreement checks
  NavInputs nav;
  LawInputs law;
  Mat3 H_planar{Mat3::Zero()};  ///< ours DLT on `planar`: the input of every decomposition
};
Inputs make_inputs(int n);

// ---- ours ----------------------------------------------------------------------------------
class OursStep {
 public:
  /// robust: RANSAC on (the default); limits: saturation / rate limit / transition as default
  /// (false: off, for the agreement check of one tick).
  OursStep(const NavInputs& nav, bool robust, bool limits);
  NavOutput run();

 private:
  const NavInputs& nav_;
  std::unique_ptr<Navigator> navigator_;
  Real t_{0};
  int tick_{0};
};

// ---- ViSP -----------------------------------------------------------------------------------
struct VispImpl;
class Visp {
 public:
  explicit Visp(const Inputs& in);
  ~Visp();
  void dlt(Mat3& bHa);          ///< vpHomography::DLT on `planar` (normalized coordinates)
  void hlm(Mat3& bHa);          ///< vpHomography::HLM, non-planar, on `general`
  void dlt_exact(Mat3& bHa);    ///< same on the noise-free pairs
  void hlm_exact(Mat3& bHa);
  void decompose(Mat3& bRa, Vec3& bta_over_d, Vec3& n_a);  ///< computeDisplacement(H_planar)
  Vec6 ibvs();                  ///< vpServo::computeControlLaw, n vpFeaturePoint
  Vec6 law();                   ///< the qualitative law from ViSP features (see visp.cpp)
  Vec6 tick();                  ///< the navigator's tick with ViSP (see visp.cpp), cycling
                                ///< through the frames as OursStep does
  Vec6 tick_on(int frame);      ///< the same on nav.frames[frame]
 private:
  std::unique_ptr<VispImpl> p_;
};

// ---- OpenCV ---------------------------------------------------------------------------------
struct OcvImpl;
class Ocv {
 public:
  explicit Ocv(const Inputs& in);
  ~Ocv();
  void find_homography(Mat3& bHa);        ///< cv::findHomography(method 0) on `planar`
  void find_homography_exact(Mat3& bHa);
  void find_fundamental(Mat3& bFa);       ///< cv::findFundamentalMat(FM_8POINT) on `general`
  void find_fundamental_exact(Mat3& bFa);
  /// decomposeHomographyMat(H_planar, I) + filterHomographyDecompByVisibleRefpoints; returns
  /// the solutions (all, then the indices kept by the filter).
  int decompose(std::vector<Mat3>* R = nullptr, std::vector<Vec3>* t = nullptr,
                std::vector<Vec3>* nrm = nullptr, std::vector<int>* kept = nullptr);
 private:
  std::unique_ptr<OcvImpl> p_;
};

}  // namespace vmnav::bench
