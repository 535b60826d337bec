/* trig.c: the sine and cosine of one angle together. See lsvd/real.h (lsvd_sincos). */
#include <stdbool.h>
#include <stddef.h>

#include "lsvd/real.h"

#if !defined(LSVD_REAL_PROVIDED)

#include "sincos_reduced.h"

void lsvd_sincos(real_t x, real_t *s, real_t *c)
{
    if (lsvd_fabs(x) < SINCOS_REDUCE_LIMIT) {
        sincos_reduced(x, s, c);
    } else {
        /* far out, infinite or NaN: the C library's reduction */
        *s = lsvd_sin(x);
        *c = lsvd_cos(x);
    }
}

/* atan(t) for 0 <= t <= tan(pi/16), by its series: the terms to t^9 (float) or t^23 (double),
 * the first left out below the precision's half unit in the last place there. */
static real_t atan_small(real_t t)
{
#if defined(LSVD_REAL_DOUBLE)
    static const real_t coef[] = {
        -LSVD_R(1.0) / LSVD_R(23.0), LSVD_R(1.0) / LSVD_R(21.0),  -LSVD_R(1.0) / LSVD_R(19.0),
        LSVD_R(1.0) / LSVD_R(17.0),  -LSVD_R(1.0) / LSVD_R(15.0), LSVD_R(1.0) / LSVD_R(13.0),
        -LSVD_R(1.0) / LSVD_R(11.0), LSVD_R(1.0) / LSVD_R(9.0),   -LSVD_R(1.0) / LSVD_R(7.0),
        LSVD_R(1.0) / LSVD_R(5.0),   -LSVD_R(1.0) / LSVD_R(3.0)};
#else
    static const real_t coef[] = {LSVD_R(1.0) / LSVD_R(9.0), -LSVD_R(1.0) / LSVD_R(7.0),
                                  LSVD_R(1.0) / LSVD_R(5.0), -LSVD_R(1.0) / LSVD_R(3.0)};
#endif
    const real_t z = t * t;
    real_t p = coef[0];
    size_t i;
    for (i = 1; i < sizeof coef / sizeof coef[0]; ++i) {
        p = p * z + coef[i];
    }
    return t + t * z * p;
}

real_t lsvd_angle(real_t s, real_t c)
{
    const real_t ac = lsvd_fabs(c);
    const bool steep = s > ac;
    const real_t num = steep ? ac : s;
    const real_t den = steep ? s : ac;
    real_t t;
    real_t r;
    if (!(den > LSVD_R(0.0))) {
        return LSVD_R(0.0); /* s = c = 0 (or NaN): no angle */
    }
    /* t = tan(a) with a in [0, pi/4]; two halvings, tan(a/2) = t / (1 + sqrt(1 + t^2)), bring it
     * within tan(pi/16) */
    t = num / den;
    t = t / (LSVD_R(1.0) + lsvd_sqrt(LSVD_R(1.0) + t * t));
    t = t / (LSVD_R(1.0) + lsvd_sqrt(LSVD_R(1.0) + t * t));
    r = LSVD_R(4.0) * atan_small(t);
    if (steep) {
        r = LSVD_R(1.5707963267948966) - r;
    }
    return c < LSVD_R(0.0) ? LSVD_R(3.14159265358979323846) - r : r;
}

/* The six angles as loops over the caller's arrays. Where the FPU has vectors (SSE2), the first
 * two angles and the last four are loops of their own, in the shapes in which the pose stores
 * its angles (a pair and a quadruple), so that a compiler's vector loads are each forwarded from
 * one store; on a scalar FPU (the Cortex-M4F) the first loop is empty. Each angle goes through
 * the same operations either way (docs/benchmarks.md has the layouts compared). */
#define SINCOS_ANGLES 6
#if defined(__SSE2__)
#define SINCOS_FIRST_PAIR 2
#else
#define SINCOS_FIRST_PAIR 0
#endif

void lsvd_sincos6(const real_t x[restrict 6], real_t s[restrict 6], real_t c[restrict 6])
{
    int j;
    for (j = 0; j < SINCOS_FIRST_PAIR; ++j) {
        sincos_reduced(x[j], &s[j], &c[j]);
    }
    for (j = SINCOS_FIRST_PAIR; j < SINCOS_ANGLES; ++j) {
        sincos_reduced(x[j], &s[j], &c[j]);
    }
    sincos_far_again(x, s, c, SINCOS_ANGLES);
}

#endif /* !LSVD_REAL_PROVIDED */
