// The OpenCV side: cv::findHomography without RANSAC (method 0: least squares on all the
// points, then Levenberg-Marquardt refinement of the reprojection error), the 8-point
// fundamental matrix (the nearest OpenCV analogue of the general case: F only, no plane or
// parallax), cv::decomposeHomographyMat + filterHomographyDecompByVisibleRefpoints.
// Inputs in normalized coordinates (K = I), prepared once as cv::Point2d vectors.
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "cases.hpp"

namespace vmnav::bench {
namespace {

std::vector<cv::Point2d> points(const std::vector<Vec2>& x) {
  std::vector<cv::Point2d> p;
  for (const Vec2& v : x) p.emplace_back(v.x(), v.y());
  return p;
}

Mat3 to_eigen(const cv::Mat& M) {
  Mat3 E = Mat3::Zero();
  if (M.rows != 3 || M.cols != 3) return E;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) E(r, c) = M.at<double>(r, c);
  return E;
}

}  // namespace

struct OcvImpl {
  std::vector<cv::Point2d> pa, pb, pa_e, pb_e, ga, gb, ga_e, gb_e;
  std::vector<cv::Point2f> fa, fb;  // filterHomographyDecompByVisibleRefpoints wants CV_32FC2
  cv::Mat H, K;
  std::vector<cv::Mat> Rs, ts, ns;
  std::vector<int> kept;
  explicit OcvImpl(const Inputs& in)
      : pa(points(in.planar.xa)), pb(points(in.planar.xb)), pa_e(points(in.planar_exact.xa)),
        pb_e(points(in.planar_exact.xb)), H(3, 3, CV_64F), K(cv::Mat::eye(3, 3, CV_64F)) {
    if (in.n >= 8) {
      ga = points(in.general.xa);
      gb = points(in.general.xb);
      ga_e = points(in.general_exact.xa);
      gb_e = points(in.general_exact.xb);
    }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H.at<double>(r, c) = in.H_planar(r, c);
    for (int k = 0; k < in.n; ++k) {
      fa.emplace_back(static_cast<float>(pa[k].x), static_cast<float>(pa[k].y));
      fb.emplace_back(static_cast<float>(pb[k].x), static_cast<float>(pb[k].y));
    }
  }
};

Ocv::Ocv(const Inputs& in) : p_(std::make_unique<OcvImpl>(in)) {}
Ocv::~Ocv() = default;

void Ocv::find_homography(Mat3& bHa) { bHa = to_eigen(cv::findHomography(p_->pa, p_->pb, 0)); }
void Ocv::find_homography_exact(Mat3& bHa) { bHa = to_eigen(cv::findHomography(p_->pa_e, p_->pb_e, 0)); }
void Ocv::find_fundamental(Mat3& bFa) { bFa = to_eigen(cv::findFundamentalMat(p_->ga, p_->gb, cv::FM_8POINT)); }
void Ocv::find_fundamental_exact(Mat3& bFa) {
  bFa = to_eigen(cv::findFundamentalMat(p_->ga_e, p_->gb_e, cv::FM_8POINT));
}

int Ocv::decompose(std::vector<Mat3>* R, std::vector<Vec3>* t, std::vector<Vec3>* nrm, std::vector<int>* kept) {
  const int count = cv::decomposeHomographyMat(p_->H, p_->K, p_->Rs, p_->ts, p_->ns);
  cv::filterHomographyDecompByVisibleRefpoints(p_->Rs, p_->ns, p_->fa, p_->fb, p_->kept);
  if (R != nullptr) {
    R->clear();
    t->clear();
    nrm->clear();
    for (int k = 0; k < count; ++k) {
      R->push_back(to_eigen(p_->Rs[k]));
      t->emplace_back(p_->ts[k].at<double>(0), p_->ts[k].at<double>(1), p_->ts[k].at<double>(2));
      nrm->emplace_back(p_->ns[k].at<double>(0), p_->ns[k].at<double>(1), p_->ns[k].at<double>(2));
    }
    kept->clear();
    for (int i = 0; i < static_cast<int>(p_->kept.size()); ++i) kept->push_back(p_->kept[i]);
  }
  return count;
}

}  // namespace vmnav::bench
