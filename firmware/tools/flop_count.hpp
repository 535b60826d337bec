/*
 * flop_count.hpp: a counting real_t for executing the firmware source and counting its flops.
 *
 * Force-included (g++ -include flop_count.hpp) before the firmware's sources, so that lsvd/real.h
 * finds LSVD_REAL_PROVIDED and uses this real_t (C++ only; see firmware/tools/flops.cpp).
 * Counted, one each (the paper's rules, docs/paper.md, flop rules): binary + - * /, unary minus, the compound
 * assignments, every comparison, sqrt, floor (lsvd_ik's 2 pi shifts). Not counted: sin, cos and sincos (the encoders' trigonometry), atan2 and lsvd_angle (when a robot is finished, lsvd_ik's angles and lsvd_rotation_log's), exp (a configuration's default gains), fabs,
 * copysign and signbit (sign-bit operations), isfinite. LSVD_FLOP_STEP(n) and LSVD_FLOP_PHASE(n) record the running count
 * at the end of step n (phase n) so that a tool can split the total into the paper's C1, C2 and C3.
 */
#ifndef LSVD_FLOP_COUNT_HPP
#define LSVD_FLOP_COUNT_HPP
#define LSVD_REAL_PROVIDED 1

#include <cfloat>
#include <cmath>

extern unsigned long long lsvd_flops;           /* running count */
extern unsigned long long lsvd_flop_marks[4];   /* count at each LSVD_FLOP_STEP */
extern unsigned long long lsvd_flop_phases[10]; /* count at each LSVD_FLOP_PHASE */

struct lsvd_counted {
    double v;
    lsvd_counted() = default;
    lsvd_counted(double x) : v(x)
    {
    } /* NOLINT: implicit, like a literal */
};
typedef lsvd_counted real_t;

inline real_t operator+(real_t a, real_t b)
{
    ++lsvd_flops;
    return real_t(a.v + b.v);
}
inline real_t operator-(real_t a, real_t b)
{
    ++lsvd_flops;
    return real_t(a.v - b.v);
}
inline real_t operator*(real_t a, real_t b)
{
    ++lsvd_flops;
    return real_t(a.v * b.v);
}
inline real_t operator/(real_t a, real_t b)
{
    ++lsvd_flops;
    return real_t(a.v / b.v);
}
inline real_t operator-(real_t a)
{
    ++lsvd_flops;
    return real_t(-a.v);
}
inline real_t &operator+=(real_t &a, real_t b)
{
    a = a + b;
    return a;
}
inline real_t &operator-=(real_t &a, real_t b)
{
    a = a - b;
    return a;
}
inline real_t &operator*=(real_t &a, real_t b)
{
    a = a * b;
    return a;
}
inline real_t &operator/=(real_t &a, real_t b)
{
    a = a / b;
    return a;
}
inline bool operator<(real_t a, real_t b)
{
    ++lsvd_flops;
    return a.v < b.v;
}
inline bool operator>(real_t a, real_t b)
{
    ++lsvd_flops;
    return a.v > b.v;
}
inline bool operator<=(real_t a, real_t b)
{
    ++lsvd_flops;
    return a.v <= b.v;
}
inline bool operator>=(real_t a, real_t b)
{
    ++lsvd_flops;
    return a.v >= b.v;
}
inline bool operator==(real_t a, real_t b)
{
    ++lsvd_flops;
    return a.v == b.v;
}
inline bool operator!=(real_t a, real_t b)
{
    ++lsvd_flops;
    return a.v != b.v;
}

inline real_t lsvd_sqrt(real_t a)
{
    ++lsvd_flops;
    return real_t(std::sqrt(a.v));
}
inline real_t lsvd_sin(real_t a)
{
    return real_t(std::sin(a.v));
}
inline real_t lsvd_atan2(real_t y, real_t x)
{
    return real_t(std::atan2(y.v, x.v));
}
inline real_t lsvd_exp(real_t a)
{
    return real_t(std::exp(a.v));
}
inline real_t lsvd_cos(real_t a)
{
    return real_t(std::cos(a.v));
}
inline real_t lsvd_angle(real_t s, real_t c)
{
    return real_t(std::atan2(s.v, c.v));
}

inline void lsvd_sincos(real_t a, real_t *s, real_t *c)
{
    *s = real_t(std::sin(a.v));
    *c = real_t(std::cos(a.v));
}
inline void lsvd_sincos6(const real_t x[6], real_t s[6], real_t c[6])
{
    for (int j = 0; j < 6; ++j) {
        lsvd_sincos(x[j], &s[j], &c[j]);
    }
}
inline real_t lsvd_fabs(real_t a)
{
    return real_t(std::fabs(a.v));
}
inline real_t lsvd_floor(real_t a)
{
    ++lsvd_flops;
    return real_t(std::floor(a.v));
}
inline real_t lsvd_copysign(real_t a, real_t b)
{
    return real_t(std::copysign(a.v, b.v));
}
inline bool lsvd_signbit(real_t a)
{
    return std::signbit(a.v);
}
inline bool lsvd_isfinite(real_t a)
{
    return std::isfinite(a.v);
}

#define LSVD_R(x)              (real_t(x))
#define LSVD_EPSILON           DBL_EPSILON
#define LSVD_FLOP_STEP(step)   (lsvd_flop_marks[(step)] = lsvd_flops)
#define LSVD_FLOP_PHASE(phase) (lsvd_flop_phases[(phase)] = lsvd_flops)

#endif /* LSVD_FLOP_COUNT_HPP */
