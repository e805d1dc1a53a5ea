// elementary.cpp -- deterministic elementary functions (see math/elementary.hpp).
//
// Ported from the public-domain fdlibm / FreeBSD msun sources:
//   "Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//    Developed at SunPro, a Sun Microsystems, Inc. business.
//    Permission to use, copy, modify, and distribute this software is freely granted,
//    provided that this notice is preserved."
// Changes: no errno / no inexact flag games, no branch on the exponent for the extra
// reduction steps (all three Cody-Waite steps always run: fixed operation sequence),
// the documented safe values for NaN / out-of-range arguments, clamping for asin/acos.
// Constants are written as hexadecimal literals (exact bits of the fdlibm tables).
#include "vmnav/core/math/elementary.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace vmnav::math {
namespace {

using u64 = std::uint64_t;

inline u64 bits(double x) {
  u64 u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
inline double from_bits(u64 u) {
  double x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}
inline bool sign_bit(double x) { return (bits(x) >> 63) != 0u; }
inline bool is_nan(double x) { return x != x; }
/// x with its low 32 mantissa bits cleared (exact "high part" of x).
inline double clear_low_word(double x) { return from_bits(bits(x) & 0xFFFFFFFF00000000ull); }

// ---- constants (fdlibm) -------------------------------------------------------------
constexpr double kPio2Hi = 0x1.921fb54442d18p+0;   // pi/2 high
constexpr double kPio2Lo = 0x1.1a62633145c07p-54;  // pi/2 - kPio2Hi
constexpr double kPio4Hi = 0x1.921fb54442d18p-1;   // pi/4 high
constexpr double kPiD = 0x1.921fb54442d18p+1;      // pi rounded
constexpr double kPiLo = 0x1.1a62633145c07p-53;    // pi - kPiD

// Argument reduction by pi/2 (Cody-Waite, 3 x 33-bit parts + tails).
constexpr double kInvPio2 = 0x1.45f306dc9c883p-1;
constexpr double kPio2_1 = 0x1.921fb544p+0;
constexpr double kPio2_2 = 0x1.0b4611a6p-34;
constexpr double kPio2_2t = 0x1.3198a2e037073p-69;
constexpr double kPio2_3 = 0x1.3198a2ep-69;
constexpr double kPio2_3t = 0x1.b839a252049c1p-104;

constexpr double kS1 = -0x1.5555555555549p-3;
constexpr double kS2 = 0x1.111111110f8a6p-7;
constexpr double kS3 = -0x1.a01a019c161d5p-13;
constexpr double kS4 = 0x1.71de357b1fe7dp-19;
constexpr double kS5 = -0x1.ae5e68a2b9cebp-26;
constexpr double kS6 = 0x1.5d93a5acfd57cp-33;

constexpr double kC1 = 0x1.555555555554cp-5;
constexpr double kC2 = -0x1.6c16c16c15177p-10;
constexpr double kC3 = 0x1.a01a019cb159p-16;
constexpr double kC4 = -0x1.27e4f809c52adp-22;
constexpr double kC5 = 0x1.1ee9ebdb4b1c4p-29;
constexpr double kC6 = -0x1.8fae9be8838d4p-37;

constexpr double kAtanHi[4] = {0x1.dac670561bb4fp-2, 0x1.921fb54442d18p-1, 0x1.f730bd281f69bp-1,
                               0x1.921fb54442d18p+0};
constexpr double kAtanLo[4] = {0x1.a2b7f222f65e2p-56, 0x1.1a62633145c07p-55, 0x1.007887af0cbbdp-56,
                               0x1.1a62633145c07p-54};
constexpr double kAT[11] = {0x1.555555555550dp-2,  -0x1.999999998ebc4p-3, 0x1.24924920083ffp-3,
                            -0x1.c71c6fe231671p-4, 0x1.745cdc54c206ep-4,  -0x1.3b0f2af749a6dp-4,
                            0x1.10d66a0d03d51p-4,  -0x1.dde2d52defd9ap-5, 0x1.97b4b24760debp-5,
                            -0x1.2b4442c6a6c2fp-5, 0x1.0ad3ae322da11p-6};

constexpr double kPS0 = 0x1.5555555555555p-3;
constexpr double kPS1 = -0x1.4d61203eb6f7dp-2;
constexpr double kPS2 = 0x1.9c1550e884455p-3;
constexpr double kPS3 = -0x1.48228b5688f3bp-5;
constexpr double kPS4 = 0x1.9efe07501b288p-11;
constexpr double kPS5 = 0x1.23de10dfdf709p-15;
constexpr double kQS1 = -0x1.33a271c8a2d4bp+1;
constexpr double kQS2 = 0x1.02ae59c598ac8p+1;
constexpr double kQS3 = -0x1.6066c1b8d0159p-1;
constexpr double kQS4 = 0x1.3b8c5b12e9282p-4;

constexpr double kTiny27 = 0x1p-27;
constexpr double kTrigMax = 823549.0;  // <= 2^19 * pi/2: n < 2^20, n * kPio2_k exact

// ---- sine / cosine kernels on [-pi/4, pi/4]; x + y is the reduced argument ----------
inline double kernel_sin(double x, double y) {
  const double z = x * x;
  const double w = z * z;
  const double r = kS2 + z * (kS3 + z * kS4) + z * w * (kS5 + z * kS6);
  const double v = z * x;
  return x - ((z * (0.5 * y - v * r) - y) - v * kS1);
}

inline double kernel_cos(double x, double y) {
  const double z = x * x;
  double w = z * z;
  const double r = z * (kC1 + z * (kC2 + z * kC3)) + w * w * (kC4 + z * (kC5 + z * kC6));
  const double hz = 0.5 * z;
  w = 1.0 - hz;
  return w + (((1.0 - w) - hz) + (z * r - x * y));
}

/// Reduces ax in [0, kTrigMax] to y0 + y1 in [-pi/4, pi/4] (approximately), returns n with
/// ax = n * pi/2 + (y0 + y1). Three-step Cody-Waite (118+ bits of pi/2), fixed sequence.
inline int reduce_pio2(double ax, double& y0, double& y1) {
  if (ax <= kPio4Hi) {
    y0 = ax;
    y1 = 0.0;
    return 0;
  }
  // NOLINTNEXTLINE(bugprone-incorrect-roundings): fdlibm reduction, ax * 2/pi > 0.5 here; lround is a libm call
  const int n = static_cast<int>(ax * kInvPio2 + 0.5);
  const double fn = static_cast<double>(n);
  double r = ax - fn * kPio2_1;  // exact: fn * kPio2_1 has <= 53 bits
  double w = fn * kPio2_2;       // second step (fdlibm: the tail pio2_1t of pi/2 - pio2_1)
  double t = r;
  r = t - w;
  w = fn * kPio2_2t - ((t - r) - w);
  t = r;  // third step
  w = fn * kPio2_3;
  r = t - w;
  w = fn * kPio2_3t - ((t - r) - w);
  y0 = r - w;
  y1 = (r - y0) - w;
  return n;
}

/// sin and cos of a finite |x| <= kTrigMax.
inline void sincos_d(double x, double& s, double& c) {
  const bool neg = sign_bit(x);
  const double ax = neg ? -x : x;
  if (ax < kTiny27) {  // sin x = x, cos x = 1 to double precision (keeps sin(-0) = -0)
    s = x;
    c = 1.0;
    return;
  }
  double y0 = 0.0;
  double y1 = 0.0;
  const int n = reduce_pio2(ax, y0, y1);
  const double ks = kernel_sin(y0, y1);
  const double kc = kernel_cos(y0, y1);
  double sa = 0.0;
  switch (n & 3) {
    case 0: sa = ks; c = kc; break;
    case 1: sa = kc; c = -ks; break;
    case 2: sa = -ks; c = -kc; break;
    default: sa = -kc; c = ks; break;
  }
  s = neg ? -sa : sa;
}

inline bool trig_in_range(double x) { return !is_nan(x) && x <= kTrigMax && x >= -kTrigMax; }

double atan_d(double x) {
  if (is_nan(x)) return 0.0;
  const bool neg = sign_bit(x);
  double ax = neg ? -x : x;
  if (ax >= 0x1p66) return neg ? -(kAtanHi[3] + kAtanLo[3]) : kAtanHi[3] + kAtanLo[3];
  int id = -1;
  if (ax < 0.4375) {
    if (ax < 0x1p-29) return x;
    ax = x;  // signed argument, no reduction
  } else if (ax < 1.1875) {
    if (ax < 0.6875) {
      id = 0;
      ax = (2.0 * ax - 1.0) / (2.0 + ax);
    } else {
      id = 1;
      ax = (ax - 1.0) / (ax + 1.0);
    }
  } else if (ax < 2.4375) {
    id = 2;
    ax = (ax - 1.5) / (1.0 + 1.5 * ax);
  } else {
    id = 3;
    ax = -1.0 / ax;
  }
  const double z = ax * ax;
  const double w = z * z;
  const double s1 =
      z * (kAT[0] + w * (kAT[2] + w * (kAT[4] + w * (kAT[6] + w * (kAT[8] + w * kAT[10])))));
  const double s2 = w * (kAT[1] + w * (kAT[3] + w * (kAT[5] + w * (kAT[7] + w * kAT[9]))));
  if (id < 0) return ax - ax * (s1 + s2);
  const double r = kAtanHi[id] - ((ax * (s1 + s2) - kAtanLo[id]) - ax);
  return neg ? -r : r;
}

inline int biased_exponent(double x) { return static_cast<int>((bits(x) >> 52) & 0x7FFu); }

double atan2_d(double y, double x) {
  if (is_nan(x) || is_nan(y)) return 0.0;
  if (x == 1.0) return atan_d(y);
  const bool sy = sign_bit(y);
  const bool sx = sign_bit(x);
  const int m = (sy ? 1 : 0) | (sx ? 2 : 0);  // 2*sign(x) + sign(y)
  const double inf = 0x1.fffffffffffffp+1023 * 2.0;
  const double ay = sy ? -y : y;
  const double ax = sx ? -x : x;
  if (y == 0.0) {
    switch (m) {
      case 0:
      case 1: return y;        // atan2(+-0, +anything) = +-0
      case 2: return kPiD;     // atan2(+0, -anything) = pi
      default: return -kPiD;   // atan2(-0, -anything) = -pi
    }
  }
  if (x == 0.0) return sy ? -kPio2Hi : kPio2Hi;
  if (ax == inf) {
    if (ay == inf) {
      switch (m) {
        case 0: return kPio4Hi;
        case 1: return -kPio4Hi;
        case 2: return 3.0 * kPio4Hi;
        default: return -3.0 * kPio4Hi;
      }
    }
    switch (m) {
      case 0: return 0.0;
      case 1: return -0.0;
      case 2: return kPiD;
      default: return -kPiD;
    }
  }
  if (ay == inf) return sy ? -kPio2Hi : kPio2Hi;
  const int k = biased_exponent(ay) - biased_exponent(ax);
  double z = 0.0;
  if (k > 60) {
    z = kPio2Hi + 0.5 * kPiLo;  // |y/x| > 2^60
  } else if (sx && k < -60) {
    z = 0.0;  // |y|/x < -2^60
  } else {
    z = atan_d(ay / ax);
  }
  switch (m) {
    case 0: return z;
    case 1: return -z;
    case 2: return kPiD - (z - kPiLo);
    default: return (z - kPiLo) - kPiD;
  }
}

inline double rational_pq(double t) {
  const double p = t * (kPS0 + t * (kPS1 + t * (kPS2 + t * (kPS3 + t * (kPS4 + t * kPS5)))));
  const double q = 1.0 + t * (kQS1 + t * (kQS2 + t * (kQS3 + t * kQS4)));
  return p / q;
}

inline double clamp_unit(double x) { return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); }

double asin_d(double x) {
  if (is_nan(x)) return 0.0;
  x = clamp_unit(x);
  const bool neg = sign_bit(x);
  const double ax = neg ? -x : x;
  if (ax == 1.0) return x * kPio2Hi + x * kPio2Lo;
  if (ax < 0.5) {
    if (ax < kTiny27) return x;
    const double t = x * x;
    return x + x * rational_pq(t);
  }
  // 1/2 <= |x| < 1: asin x = pi/2 - 2 asin(sqrt((1-|x|)/2))
  const double w0 = 1.0 - ax;
  const double t = w0 * 0.5;
  const double r = rational_pq(t);
  const double s = std::sqrt(t);
  double res = 0.0;
  if (ax >= 0x1.f3333p-1) {  // |x| > ~0.975
    res = kPio2Hi - (2.0 * (s + s * r) - kPio2Lo);
  } else {
    const double w = clear_low_word(s);
    const double c = (t - w * w) / (s + w);
    const double p = 2.0 * s * r - (kPio2Lo - 2.0 * c);
    const double q = kPio4Hi - 2.0 * w;
    res = kPio4Hi - (p - q);
  }
  return neg ? -res : res;
}

double acos_d(double x) {
  if (is_nan(x)) return kPio2Hi;
  x = clamp_unit(x);
  if (x == 1.0) return 0.0;
  if (x == -1.0) return kPiD + 2.0 * kPio2Lo;
  const double ax = x < 0.0 ? -x : x;
  if (ax < 0.5) {
    if (ax <= 0x1p-57) return kPio2Hi + kPio2Lo;
    const double z = x * x;
    const double r = rational_pq(z);
    return kPio2Hi - (x - (kPio2Lo - x * r));
  }
  if (x < 0.0) {  // x < -0.5
    const double z = (1.0 + x) * 0.5;
    const double s = std::sqrt(z);
    const double r = rational_pq(z);
    const double w = r * s - kPio2Lo;
    return kPiD - 2.0 * (s + w);
  }
  // x > 0.5
  const double z = (1.0 - x) * 0.5;
  const double s = std::sqrt(z);
  const double df = clear_low_word(s);
  const double c = (z - df * df) / (s + df);
  const double r = rational_pq(z);
  const double w = r * s + c;
  return 2.0 * (df + w);
}

}  // namespace

Real atan(Real x) { return static_cast<Real>(atan_d(static_cast<double>(x))); }

Real atan2(Real y, Real x) {
  return static_cast<Real>(atan2_d(static_cast<double>(y), static_cast<double>(x)));
}

void sincos(Real x, Real& s, Real& c) {
  const double xd = static_cast<double>(x);
  if (!trig_in_range(xd)) {
    s = Real(0);
    c = Real(1);
    return;
  }
  double sd = 0.0;
  double cd = 1.0;
  sincos_d(xd, sd, cd);
  s = static_cast<Real>(sd);
  c = static_cast<Real>(cd);
}

Real sin(Real x) {
  Real s;
  Real c;
  sincos(x, s, c);
  return s;
}

Real cos(Real x) {
  Real s;
  Real c;
  sincos(x, s, c);
  return c;
}

Real asin(Real x) { return static_cast<Real>(asin_d(static_cast<double>(x))); }

Real acos(Real x) { return static_cast<Real>(acos_d(static_cast<double>(x))); }

Real sinc(Real x) {
  const double xd = static_cast<double>(x);
  if (is_nan(xd)) return Real(1);
  const double ax = xd < 0.0 ? -xd : xd;
  if (ax < 0x1p-10) {
    const double z = xd * xd;
    return static_cast<Real>(1.0 - z * (1.0 / 6.0 - z * (1.0 / 120.0)));
  }
  if (!trig_in_range(xd)) return Real(0);
  double sd = 0.0;
  double cd = 1.0;
  sincos_d(xd, sd, cd);
  return static_cast<Real>(sd / xd);
}

}  // namespace vmnav::math
