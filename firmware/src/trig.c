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

/* The six angles as loops over the caller's arrays. On x86-64 (SSE2: vectors of four floats),
 * the first two angles and the last four are loops of their own: GCC vectorises them as one
 * vector of two and one of four, the shapes in which the pose stores its angles (a pair and a
 * quadruple), so that each load is forwarded from one store. One loop of six went as three
 * vectors of two (a longer control step, side by side), and a copy into two padded vectors of
 * four was slower still: loads that span several stores wait for them to
 * reach the cache. Elsewhere (the Cortex-M4F's scalar FPU) the first loop is empty and the code
 * is one loop's size. The results are the same either way: each angle goes through the same
 * operations. */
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
