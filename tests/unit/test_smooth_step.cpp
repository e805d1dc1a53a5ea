// h, h', g, g' of eq. (12) against closed forms (std::atan, test side) and finite differences.
#include <gtest/gtest.h>

#include <cmath>

#include "vmnav/core/control/smooth_step.hpp"

using namespace vmnav;
using namespace vmnav::control;

namespace {
const double kKs[] = {1.0, 5.0, 20.0, 100.0};
const double kXs[] = {-2.0, -0.5, -0.1, -0.013, -1e-4, 0.0, 1e-4, 0.02, 0.1, 0.7, 3.0};
}  // namespace

TEST(SmoothStep, HMatchesClosedForm) {
  for (double k : kKs)
    for (double x : kXs) {
      const double ref = 0.5 + std::atan(k * M_PI * x) / M_PI;
      EXPECT_NEAR(smooth_step_h(x, k), ref, 1e-14) << "k=" << k << " x=" << x;
      EXPECT_NEAR(smooth_step_g(x, k), 0.5 * x * x * ref, 1e-14);
      EXPECT_GT(smooth_step_h(x, k), 0.0);
      EXPECT_LT(smooth_step_h(x, k), 1.0);
    }
  EXPECT_DOUBLE_EQ(smooth_step_h(0, 20), 0.5);
  EXPECT_DOUBLE_EQ(smooth_step_g(0, 20), 0.0);
  EXPECT_DOUBLE_EQ(smooth_step_dg(0, 20), 0.0);
}

TEST(SmoothStep, DerivativesMatchFiniteDifferences) {
  for (double k : kKs)
    for (double x : kXs) {
      const double d = 1e-6 / k;
      const double fd_h = (smooth_step_h(x + d, k) - smooth_step_h(x - d, k)) / (2 * d);
      const double fd_g = (smooth_step_g(x + d, k) - smooth_step_g(x - d, k)) / (2 * d);
      EXPECT_NEAR(smooth_step_dh(x, k), fd_h, 1e-6 * (1 + std::abs(fd_h))) << k << " " << x;
      EXPECT_NEAR(smooth_step_dg(x, k), fd_g, 1e-7 * (1 + std::abs(fd_g))) << k << " " << x;
    }
}

TEST(SmoothStep, ShapeAndLeak) {
  const double k = 20;
  // g ~ 0 on the left, ~ x^2/2 on the right
  EXPECT_LT(smooth_step_g(-1.0, k), 0.01);
  EXPECT_NEAR(smooth_step_g(1.0, k) / 0.5, 1.0, 0.02);
  // g' leaks to -1/(2 k pi^2) for x << 0 (METHOD.md 6.1)
  EXPECT_NEAR(smooth_step_dg(-50.0, k), -1.0 / (2 * k * M_PI * M_PI), 1e-5);
  // monotone h
  double prev = 0;
  for (int i = -100; i <= 100; ++i) {
    const double h = smooth_step_h(0.01 * i, k);
    EXPECT_GT(h, prev);
    prev = h;
  }
}
