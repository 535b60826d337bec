/* trig.c: the sine and cosine of one angle together. See lsvd/real.h (lsvd_sincos). */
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
