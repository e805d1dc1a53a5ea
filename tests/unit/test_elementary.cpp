// Tests of vmnav::math elementary functions against the host libm (glibc here).
// Accuracy: max error in ulps of Real over >= 100000 seeded random arguments per function
// and range, printed and bounded; special values; symmetries; atan2 quadrants / signed zeros.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include "vmnav/core/math/elementary.hpp"

namespace vm = vmnav::math;
using vmnav::Real;

namespace {

constexpr int kSamples = 200000;

// Ordered integer image of a Real (monotone, -0 and +0 adjacent to 0).
std::int64_t ordered(Real x) {
  if (sizeof(Real) == 8) {
    std::int64_t i;
    std::memcpy(&i, &x, 8);
    return i < 0 ? std::numeric_limits<std::int64_t>::min() - i : i;
  }
  std::int32_t i;
  std::memcpy(&i, &x, 4);
  return i < 0 ? static_cast<std::int64_t>(std::numeric_limits<std::int32_t>::min()) - i : i;
}

std::int64_t ulp_distance(Real a, Real b) {
  const std::int64_t d = ordered(a) - ordered(b);
  return d < 0 ? -d : d;
}

// Reference computed by the host libm in double, rounded to Real.
template <class F>
Real ref1(F f, Real x) {
  return static_cast<Real>(f(static_cast<double>(x)));
}

struct Stat {
  std::int64_t max_ulp = 0;
  Real worst_x = 0;
  void add(Real got, Real want, Real x) {
    const std::int64_t d = ulp_distance(got, want);
    if (d > max_ulp) {
      max_ulp = d;
      worst_x = x;
    }
  }
};

void report(const char* name, const char* range, const Stat& s) {
  std::printf("[ elementary ] %-6s %-26s max error %lld ulp (at x = %.17g)\n", name, range,
              static_cast<long long>(s.max_ulp), static_cast<double>(s.worst_x));
}

constexpr std::int64_t kMaxUlp = 2;

double d_sin(double x) { return std::sin(x); }
double d_cos(double x) { return std::cos(x); }
double d_atan(double x) { return std::atan(x); }
double d_asin(double x) { return std::asin(x); }
double d_acos(double x) { return std::acos(x); }

}  // namespace

TEST(Elementary, SinCosRandomUlp) {
  struct Range {
    const char* name;
    double lo, hi;
  };
  const Range ranges[] = {{"[-pi/4, pi/4]", -0.7853981633974483, 0.7853981633974483},
                          {"[-10, 10]", -10.0, 10.0},
                          {"[-1e3, 1e3]", -1e3, 1e3},
                          {"[-1e5, 1e5]", -1e5, 1e5},
                          {"[-kTrigMax, kTrigMax]", -823549.0, 823549.0}};
  std::mt19937_64 gen(12345);
  for (const Range& r : ranges) {
    std::uniform_real_distribution<double> dist(r.lo, r.hi);
    Stat ss, sc, ssc;
    for (int i = 0; i < kSamples; ++i) {
      const Real x = static_cast<Real>(dist(gen));
      const Real s = vm::sin(x);
      const Real c = vm::cos(x);
      Real s2, c2;
      vm::sincos(x, s2, c2);
      ASSERT_EQ(ordered(s), ordered(s2));
      ASSERT_EQ(ordered(c), ordered(c2));
      ss.add(s, ref1(d_sin, x), x);
      sc.add(c, ref1(d_cos, x), x);
    }
    report("sin", r.name, ss);
    report("cos", r.name, sc);
    EXPECT_LE(ss.max_ulp, kMaxUlp) << r.name;
    EXPECT_LE(sc.max_ulp, kMaxUlp) << r.name;
  }
}

TEST(Elementary, SinCosNearMultiplesOfHalfPi) {
  // Worst cases of the reduction: arguments within a few ulps of k*pi/2. Absolute error
  // bound (the result is tiny there, glibc's reduction uses more bits of pi).
  Stat ss;
  double max_abs = 0;
  for (int k = 1; k < 20000; ++k) {
    const double base = k * 1.5707963267948966;
    double lo = base, hi = base;
    for (int d = 0; d < 4; ++d, lo = std::nextafter(lo, 0.0), hi = std::nextafter(hi, 1e300)) {
     for (double x : {lo, hi}) {
      const Real xr = static_cast<Real>(x);
      max_abs = std::max(max_abs, std::abs(static_cast<double>(vm::sin(xr)) - std::sin(static_cast<double>(xr))));
      max_abs = std::max(max_abs, std::abs(static_cast<double>(vm::cos(xr)) - std::cos(static_cast<double>(xr))));
      ss.add(vm::sin(xr), ref1(d_sin, xr), xr);
     }
    }
  }
  std::printf("[ elementary ] sin/cos near k*pi/2 (k < 20000): max abs error %.3g, sin %lld ulp\n",
              max_abs, static_cast<long long>(ss.max_ulp));
  EXPECT_LE(max_abs, sizeof(Real) == 8 ? 1e-15 : 1e-7);
}

TEST(Elementary, AtanRandomUlp) {
  std::mt19937_64 gen(777);
  std::uniform_real_distribution<double> lin(-10.0, 10.0);
  std::uniform_real_distribution<double> expo(-30.0, 30.0);
  Stat s1, s2;
  for (int i = 0; i < kSamples; ++i) {
    const Real x = static_cast<Real>(lin(gen));
    s1.add(vm::atan(x), ref1(d_atan, x), x);
    const double m = std::ldexp(1.0, static_cast<int>(expo(gen))) * (1.0 + std::abs(lin(gen)) / 10.0);
    const Real y = static_cast<Real>(i % 2 ? m : -m);
    s2.add(vm::atan(y), ref1(d_atan, y), y);
  }
  report("atan", "[-10, 10]", s1);
  report("atan", "+-2^[-30,30]", s2);
  EXPECT_LE(s1.max_ulp, kMaxUlp);
  EXPECT_LE(s2.max_ulp, kMaxUlp);
}

TEST(Elementary, Atan2RandomUlp) {
  std::mt19937_64 gen(4242);
  std::uniform_real_distribution<double> lin(-2.0, 2.0);
  std::uniform_real_distribution<double> expo(-40.0, 40.0);
  Stat s1, s2;
  for (int i = 0; i < kSamples; ++i) {
    const Real y = static_cast<Real>(lin(gen));
    const Real x = static_cast<Real>(lin(gen));
    s1.add(vm::atan2(y, x), static_cast<Real>(std::atan2(static_cast<double>(y), static_cast<double>(x))), y);
    const Real yy = static_cast<Real>(lin(gen) * std::ldexp(1.0, static_cast<int>(expo(gen))));
    const Real xx = static_cast<Real>(lin(gen) * std::ldexp(1.0, static_cast<int>(expo(gen))));
    s2.add(vm::atan2(yy, xx), static_cast<Real>(std::atan2(static_cast<double>(yy), static_cast<double>(xx))), yy);
  }
  report("atan2", "[-2, 2]^2", s1);
  report("atan2", "scaled 2^[-40,40]", s2);
  EXPECT_LE(s1.max_ulp, kMaxUlp);
  EXPECT_LE(s2.max_ulp, kMaxUlp);
}

TEST(Elementary, AsinAcosRandomUlp) {
  std::mt19937_64 gen(99);
  std::uniform_real_distribution<double> lin(-1.0, 1.0);
  std::uniform_real_distribution<double> expo(-50.0, 0.0);
  Stat sa, sc, sa2, sc2;
  for (int i = 0; i < kSamples; ++i) {
    const Real x = static_cast<Real>(lin(gen));
    sa.add(vm::asin(x), ref1(d_asin, x), x);
    sc.add(vm::acos(x), ref1(d_acos, x), x);
    // near +-1 and near 0 (log-spaced distance)
    const double e = std::ldexp(1.0, static_cast<int>(expo(gen))) * (0.5 + 0.5 * std::abs(lin(gen)));
    const Real near1 = static_cast<Real>(i % 2 ? 1.0 - e : -1.0 + e);
    const Real near0 = static_cast<Real>(i % 2 ? e : -e);
    sa2.add(vm::asin(near1), ref1(d_asin, near1), near1);
    sc2.add(vm::acos(near1), ref1(d_acos, near1), near1);
    sa2.add(vm::asin(near0), ref1(d_asin, near0), near0);
    sc2.add(vm::acos(near0), ref1(d_acos, near0), near0);
  }
  report("asin", "[-1, 1]", sa);
  report("acos", "[-1, 1]", sc);
  report("asin", "near 0 and +-1", sa2);
  report("acos", "near 0 and +-1", sc2);
  EXPECT_LE(sa.max_ulp, kMaxUlp);
  EXPECT_LE(sc.max_ulp, kMaxUlp);
  EXPECT_LE(sa2.max_ulp, kMaxUlp);
  EXPECT_LE(sc2.max_ulp, kMaxUlp);
}

TEST(Elementary, SincRandomUlp) {
  std::mt19937_64 gen(31337);
  std::uniform_real_distribution<double> lin(-10.0, 10.0);
  std::uniform_real_distribution<double> expo(-40.0, 0.0);
  Stat s1, s2;
  for (int i = 0; i < kSamples; ++i) {
    const Real x = static_cast<Real>(lin(gen));
    // reference: long double sin(x)/x rounded to Real (one rounding)
    const long double xl = static_cast<long double>(x);
    s1.add(vm::sinc(x), static_cast<Real>(std::sin(xl) / xl), x);
    const Real t = static_cast<Real>(std::ldexp(1.0, static_cast<int>(expo(gen))) * (1.0 + std::abs(lin(gen))));
    const long double tl = static_cast<long double>(t);
    s2.add(vm::sinc(t), static_cast<Real>(std::sin(tl) / tl), t);
  }
  report("sinc", "[-10, 10]", s1);
  report("sinc", "2^[-40,0]*[1,11]", s2);
  EXPECT_LE(s1.max_ulp, kMaxUlp + 1);  // sin (<=1 ulp) then one division
  EXPECT_LE(s2.max_ulp, kMaxUlp);
  EXPECT_EQ(vm::sinc(Real(0)), Real(1));
  EXPECT_EQ(vm::sinc(-Real(0)), Real(1));
}

TEST(Elementary, SpecialValues) {
  const Real inf = std::numeric_limits<Real>::infinity();
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real den = std::numeric_limits<Real>::denorm_min();
  const Real tiny = std::numeric_limits<Real>::min();
  const Real pi = vm::kPi;
  // zeros and signs
  EXPECT_EQ(ordered(vm::sin(Real(0))), ordered(Real(0)));
  EXPECT_TRUE(std::signbit(vm::sin(-Real(0))));
  EXPECT_TRUE(std::signbit(vm::atan(-Real(0))));
  EXPECT_TRUE(std::signbit(vm::asin(-Real(0))));
  EXPECT_EQ(vm::cos(Real(0)), Real(1));
  EXPECT_EQ(vm::cos(-Real(0)), Real(1));
  EXPECT_EQ(vm::acos(Real(1)), Real(0));
  EXPECT_EQ(vm::acos(Real(-1)), static_cast<Real>(std::acos(-1.0)));
  EXPECT_EQ(vm::asin(Real(1)), static_cast<Real>(std::asin(1.0)));
  EXPECT_EQ(vm::asin(Real(-1)), static_cast<Real>(std::asin(-1.0)));
  EXPECT_EQ(vm::atan(Real(1)), static_cast<Real>(std::atan(1.0)));
  EXPECT_EQ(vm::atan(Real(-1)), static_cast<Real>(std::atan(-1.0)));
  // tiny / denormal: identity for odd functions, 1 for cos
  for (Real t : {den, tiny, Real(1e-300 > 0 ? tiny : tiny), static_cast<Real>(1e-20)}) {
    EXPECT_EQ(vm::sin(t), t);
    EXPECT_EQ(vm::sin(-t), -t);
    EXPECT_EQ(vm::atan(t), t);
    EXPECT_EQ(vm::asin(t), t);
    EXPECT_EQ(vm::cos(t), Real(1));
    EXPECT_EQ(vm::sinc(t), Real(1));
    EXPECT_EQ(vm::acos(t), static_cast<Real>(std::acos(0.0)));
  }
  // +-pi, +-1
  for (Real x : {pi, -pi, Real(1), Real(-1), pi / 2, -pi / 2}) {
    EXPECT_LE(ulp_distance(vm::sin(x), ref1(d_sin, x)), 1) << x;
    EXPECT_LE(ulp_distance(vm::cos(x), ref1(d_cos, x)), 1) << x;
  }
  // huge / out of range / non-finite -> documented safe values
  for (Real x : {inf, -inf, nan, static_cast<Real>(1e6), static_cast<Real>(-1e30),
                 std::numeric_limits<Real>::max()}) {
    EXPECT_EQ(vm::sin(x), Real(0));
    EXPECT_EQ(vm::cos(x), Real(1));
    Real s, c;
    vm::sincos(x, s, c);
    EXPECT_EQ(s, Real(0));
    EXPECT_EQ(c, Real(1));
    EXPECT_EQ(vm::sinc(x), x != x ? Real(1) : Real(0));
  }
  EXPECT_EQ(vm::atan(inf), static_cast<Real>(std::atan(1e300)));
  EXPECT_EQ(vm::atan(-inf), -static_cast<Real>(std::atan(1e300)));
  EXPECT_EQ(vm::atan(std::numeric_limits<Real>::max()), static_cast<Real>(std::atan(1e300)));
  EXPECT_EQ(vm::atan(nan), Real(0));
  EXPECT_EQ(vm::asin(nan), Real(0));
  EXPECT_EQ(vm::acos(nan), static_cast<Real>(std::acos(0.0)));
  EXPECT_EQ(vm::atan2(nan, Real(1)), Real(0));
  EXPECT_EQ(vm::atan2(Real(1), nan), Real(0));
  // clamping
  EXPECT_EQ(vm::acos(Real(1.0000001)), Real(0));
  EXPECT_EQ(vm::acos(Real(-5)), vm::acos(Real(-1)));
  EXPECT_EQ(vm::asin(Real(2)), vm::asin(Real(1)));
  EXPECT_EQ(vm::asin(-inf), vm::asin(Real(-1)));
  // the largest accepted argument still gives an accurate result
  const Real xm = vm::kTrigMaxArgument;
  EXPECT_LE(ulp_distance(vm::sin(xm), ref1(d_sin, xm)), kMaxUlp);
  EXPECT_LE(ulp_distance(vm::cos(xm), ref1(d_cos, xm)), kMaxUlp);
}

TEST(Elementary, Symmetries) {
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> lin(0.0, 100.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 100000; ++i) {
    const Real x = static_cast<Real>(lin(gen));
    const Real u = static_cast<Real>(unit(gen));
    ASSERT_EQ(vm::sin(-x), -vm::sin(x));
    ASSERT_EQ(vm::cos(-x), vm::cos(x));
    ASSERT_EQ(vm::atan(-x), -vm::atan(x));
    ASSERT_EQ(vm::sinc(-x), vm::sinc(x));
    ASSERT_EQ(vm::asin(-u), -vm::asin(u));
    // acos(-u) = pi - acos(u) up to rounding
    ASSERT_LE(std::abs(static_cast<double>(vm::acos(-u)) - (3.141592653589793 - static_cast<double>(vm::acos(u)))),
              sizeof(Real) == 8 ? 1e-15 : 1e-6);
    // sin^2 + cos^2 = 1
    const Real s = vm::sin(x), c = vm::cos(x);
    ASSERT_NEAR(static_cast<double>(s * s + c * c), 1.0, sizeof(Real) == 8 ? 4e-16 : 3e-7);
    // atan2 odd in y
    ASSERT_EQ(vm::atan2(-x, u), -vm::atan2(x, u));
    ASSERT_EQ(vm::atan2(-x, -u), -vm::atan2(x, -u));
  }
}

TEST(Elementary, Atan2QuadrantsAndSignedZeros) {
  const Real inf = std::numeric_limits<Real>::infinity();
  const Real pi = static_cast<Real>(3.141592653589793);
  const Real z = Real(0);
  // signed zeros
  EXPECT_EQ(ordered(vm::atan2(z, z)), ordered(z));
  EXPECT_EQ(ordered(vm::atan2(-z, z)), ordered(-z));
  EXPECT_EQ(vm::atan2(z, -z), pi);
  EXPECT_EQ(vm::atan2(-z, -z), -pi);
  EXPECT_EQ(vm::atan2(z, Real(-1)), pi);
  EXPECT_EQ(vm::atan2(-z, Real(-1)), -pi);
  EXPECT_EQ(ordered(vm::atan2(-z, Real(1))), ordered(-z));
  EXPECT_EQ(vm::atan2(Real(1), z), pi / 2);
  EXPECT_EQ(vm::atan2(Real(1), -z), pi / 2);
  EXPECT_EQ(vm::atan2(Real(-1), z), -pi / 2);
  // quadrants
  EXPECT_GT(vm::atan2(Real(1), Real(1)), Real(0));
  EXPECT_LT(vm::atan2(Real(1), Real(1)), pi / 2);
  EXPECT_GT(vm::atan2(Real(1), Real(-1)), pi / 2);
  EXPECT_LT(vm::atan2(Real(-1), Real(-1)), -pi / 2);
  EXPECT_LT(vm::atan2(Real(-1), Real(1)), Real(0));
  EXPECT_GT(vm::atan2(Real(-1), Real(1)), -pi / 2);
  // every special pair against libm
  const Real vals[] = {z, -z, Real(1), Real(-1), inf, -inf, Real(1e-300 > 0 ? 1e-30 : 1e-30),
                       std::numeric_limits<Real>::denorm_min(), static_cast<Real>(1e30)};
  for (Real y : vals) {
    for (Real x : vals) {
      const Real want = static_cast<Real>(std::atan2(static_cast<double>(y), static_cast<double>(x)));
      EXPECT_LE(ulp_distance(vm::atan2(y, x), want), 1) << "y=" << y << " x=" << x;
    }
  }
}
