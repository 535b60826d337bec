/* sincos_reduced.h: the sine and cosine of one angle within the reduction's range, as an inline
 * function: trig.c's lsvd_sincos and lsvd_sincos6 are loops of it, and a host that evaluates a
 * batch of configurations compiles the same loop for a wider vector unit (host/lsvd/_binding.c:
 * the lanes are bit for bit these, as no operation is contracted or reordered). Internal.
 *
 * sincos_reduced(x, &s, &c): for |x| < SINCOS_REDUCE_LIMIT; straight-line code, no branch, no
 * table, no state. Beyond the limit (and for infinities and NaN) its result is meaningless, and
 * the caller takes the C library's (see lsvd_sincos): sincos_far_again(x, s, c, n), after a loop
 * of it over n angles, takes them all again where one of them is out of range. */
#ifndef LSVD_SINCOS_REDUCED_H
#define LSVD_SINCOS_REDUCED_H

#include "lsvd/real.h"

#if !defined(LSVD_REAL_PROVIDED)

#include <math.h>
#include <stdint.h>

/* The magic-number rounding below needs each operation rounded to its own type (SSE, an FPU such
 * as the Cortex-M4F's), not to a wider one (x87): float_t and double_t are wider exactly when
 * FLT_EVAL_METHOD is not 0, and then this array's size is negative. */
typedef char trig_needs_evaluation_in_its_own_type
    [(sizeof(float_t) == sizeof(float) && sizeof(double_t) == sizeof(double)) ? 1 : -1];

/*
 * x = k pi/2 + r with |r| <= pi/4 (Cody and Waite: pi/2 split so that k times each part but
 * the last is exact for |k| below the reduction limit), then minimax polynomials on [-pi/4, pi/4]
 * and the quadrant k mod 4. Coefficients: FreeBSD's msun (k_sin.c, k_cos.c) for double, Cephes
 * (sinf.c, cosf.c) for float.
 */
#if defined(LSVD_REAL_DOUBLE)
#define SINCOS_REDUCE_LIMIT LSVD_R(1.0e5)
#define PIO2_1              LSVD_R(1.57079632673412561417e+00) /* the first 33 bits of pi/2 */
#define PIO2_2              LSVD_R(6.07710050650619224932e-11) /* pi/2 - PIO2_1 */
#else
#define SINCOS_REDUCE_LIMIT LSVD_R(8192.0)
#define PIO2_1              LSVD_R(1.5703125)
#define PIO2_2              LSVD_R(4.837512969970703125e-4)
#define PIO2_3              LSVD_R(7.54978995489188216e-8)
#endif
#define TWO_OVER_PI LSVD_R(0.636619772367581343)
/* 1.5 2^52 (2^23): adding and subtracting it rounds to an integer (|x 2/pi| below 2^51, 2^22) */
#if defined(LSVD_REAL_DOUBLE)
#define ROUND_MAGIC LSVD_R(6755399441055744.0)
#else
#define ROUND_MAGIC LSVD_R(12582912.0)
#endif

/* sin r, |r| <= pi/4, z = r^2 */
static inline real_t sin_kernel(real_t r, real_t z)
{
#if defined(LSVD_REAL_DOUBLE)
    const real_t p =
        -1.66666666666666324348e-01 +
        z * (8.33333333332248946124e-03 +
             z * (-1.98412698298579493134e-04 +
                  z * (2.75573137070700676789e-06 +
                       z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10))));
#else
    const real_t p = -1.6666654611e-1F + z * (8.3321608736e-3F + z * -1.9515295891e-4F);
#endif
    return r + r * z * p;
}

/* cos r, |r| <= pi/4, z = r^2 */
static inline real_t cos_kernel(real_t z)
{
#if defined(LSVD_REAL_DOUBLE)
    const real_t p =
        4.16666666666666019037e-02 +
        z * (-1.38888888888741095749e-03 +
             z * (2.48015872894767294178e-05 +
                  z * (-2.75573143513906633035e-07 +
                       z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))));
#else
    const real_t p =
        4.166664568298827e-2F + z * (-1.388731625493765e-3F + z * 2.443315711809948e-5F);
#endif
    return LSVD_R(1.0) - LSVD_R(0.5) * z + z * z * p;
}

/* The quadrant's bits: t = x 2/pi + ROUND_MAGIC holds n = round(x 2/pi) in the low bits of its
 * significand (two's complement, |n| below 2^22), so n mod 4 is read from t's representation. */
#if defined(LSVD_REAL_DOUBLE)
typedef uint64_t real_bits;
#define SIGN_SHIFT 62u /* bit 1 of n to the sign bit */
#else
typedef uint32_t real_bits;
#define SIGN_SHIFT 30u
#endif

/* sin x and cos x for |x| below SINCOS_REDUCE_LIMIT: x = n pi/2 + r, the polynomials of r, then the
 * quadrant n mod 4, (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s), by selecting and negating
 * bits. Straight-line code with no branch and no table, so that a loop of it over several
 * angles is vectorised (and a random quadrant costs what an ordered one does). */
static inline void sincos_reduced(real_t x, real_t *s, real_t *c)
{
    const real_t t = x * TWO_OVER_PI + ROUND_MAGIC;
    const real_t fk = t - ROUND_MAGIC;
#if defined(LSVD_REAL_DOUBLE)
    const real_t r = (x - fk * PIO2_1) - fk * PIO2_2;
#else
    const real_t r = ((x - fk * PIO2_1) - fk * PIO2_2) - fk * PIO2_3;
#endif
    const real_t z = r * r;
    const real_t sr = sin_kernel(r, z);
    const real_t cr = cos_kernel(z);
    /* the representations through unions (C99 6.5.2.3; memcpy would be a call in a
     * freestanding build) */
    union {
        real_t value;
        real_bits bits;
    } n, bs, bc;
    real_bits swap;
    n.value = t;
    bs.value = sr;
    bc.value = cr;
    swap = (real_bits)0u - (n.bits & 1u); /* all ones in the odd quadrants */
    {
        const real_bits sign_s = (n.bits & 2u) << SIGN_SHIFT;
        const real_bits sign_c = ((n.bits + 1u) & 2u) << SIGN_SHIFT;
        const real_bits out_s = ((bs.bits & ~swap) | (bc.bits & swap)) ^ sign_s;
        const real_bits out_c = ((bc.bits & ~swap) | (bs.bits & swap)) ^ sign_c;
        bs.bits = out_s;
        bc.bits = out_c;
    }
    *s = bs.value;
    *c = bc.value;
}

/* After a loop of sincos_reduced over x[0..n-1]: where any angle is beyond the reduction's range,
 * infinite or NaN, all n again by lsvd_sincos (one test per angle, then nothing in the common
 * case). */
static inline void sincos_far_again(const real_t *x, real_t *s, real_t *c, int n)
{
    int far = 0;
    int j;
    for (j = 0; j < n; ++j) {
        far |= !(lsvd_fabs(x[j]) < SINCOS_REDUCE_LIMIT);
    }
    if (far) {
        for (j = 0; j < n; ++j) {
            lsvd_sincos(x[j], &s[j], &c[j]);
        }
    }
}

#endif /* !LSVD_REAL_PROVIDED */

#endif /* LSVD_SINCOS_REDUCED_H */
