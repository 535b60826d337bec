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

/* The six angles as one loop over the caller's arrays. GCC vectorises it on x86-64 in vectors
 * of two (three iterations of a 64-bit vector of floats, or of a 128-bit one of doubles), whose
 * loads lie inside the stores that the pose makes of its angles (a pair and a quadruple), so
 * that they are forwarded from them. A copy into two padded vectors of four floats was slower in
 * the control cycle: its loads span several of those stores and wait for them to reach the
 * cache. */
#define SINCOS_ANGLES 6

void lsvd_sincos6(const real_t x[restrict 6], real_t s[restrict 6], real_t c[restrict 6])
{
    int far = 0;
    int j;
    for (j = 0; j < SINCOS_ANGLES; ++j) {
        sincos_reduced(x[j], &s[j], &c[j]);
    }
    for (j = 0; j < SINCOS_ANGLES; ++j) {
        far |= !(lsvd_fabs(x[j]) < SINCOS_REDUCE_LIMIT);
    }
    if (far) {
        for (j = 0; j < SINCOS_ANGLES; ++j) {
            lsvd_sincos(x[j], &s[j], &c[j]);
        }
    }
}

#endif /* !LSVD_REAL_PROVIDED */
