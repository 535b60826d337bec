/*
 * vec3.h: the 3-vector helpers the firmware's modules share (internal, not installed).
 *
 * Plain functions on real_t[3] (and a finiteness check on any length); static inline, so each
 * module gets its own copy and no call overhead. Time: a fixed handful of flops each, as
 * counted beside each function (the flop tool counts them where the kernel uses them). Memory:
 * no state.
 */
#ifndef LSVD_VEC3_H
#define LSVD_VEC3_H

#include <stdbool.h>

#include "lsvd/real.h"

/* a . b: 3 *, 2 + */
static inline real_t vec3_dot(const real_t a[3], const real_t b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* out = a x b (out must not alias a or b): 6 *, 3 - */
static inline void vec3_cross(const real_t a[3], const real_t b[3], real_t out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* acc = acc + a x b (acc must not alias a or b): 6 *, 3 -, 3 + */
static inline void vec3_cross_add(const real_t a[3], const real_t b[3], real_t acc[3])
{
    acc[0] = acc[0] + (a[1] * b[2] - a[2] * b[1]);
    acc[1] = acc[1] + (a[2] * b[0] - a[0] * b[2]);
    acc[2] = acc[2] + (a[0] * b[1] - a[1] * b[0]);
}

/* out = a (an assignment per component: no call to memcpy in a freestanding build) */
static inline void vec3_copy(const real_t a[3], real_t out[3])
{
    out[0] = a[0];
    out[1] = a[1];
    out[2] = a[2];
}

/* out[0..n) = in[0..n) for the control cycle's small copies (6-vectors): unrolled
 * by the compiler, where a freestanding build would call memcpy */
static inline void copy_reals(real_t *out, const real_t *in, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        out[i] = in[i];
    }
}

/* out = a - b: 3 - */
static inline void vec3_sub(const real_t a[3], const real_t b[3], real_t out[3])
{
    out[0] = a[0] - b[0];
    out[1] = a[1] - b[1];
    out[2] = a[2] - b[2];
}

/* |a - b|^2, each component's difference a scalar of its own: 3 -, 3 *, 2 + */
static inline real_t vec3_distance_sq(const real_t a[3], const real_t b[3])
{
    const real_t d0 = a[0] - b[0];
    const real_t d1 = a[1] - b[1];
    const real_t d2 = a[2] - b[2];
    return d0 * d0 + d1 * d1 + d2 * d2;
}

/* |a - b|: 3 -, 3 *, 2 +, a sqrt */
static inline real_t vec3_distance(const real_t a[3], const real_t b[3])
{
    real_t d[3];
    vec3_sub(a, b, d);
    return lsvd_sqrt(vec3_dot(d, d));
}

/* Length of v with its component along the unit axis n removed: 9 *, 7 +/-, a sqrt */
static inline real_t vec3_length_across(const real_t v[3], const real_t n[3])
{
    const real_t along = vec3_dot(v, n);
    real_t p[3];
    p[0] = v[0] - along * n[0];
    p[1] = v[1] - along * n[1];
    p[2] = v[2] - along * n[2];
    return lsvd_sqrt(vec3_dot(p, p));
}

/* Distance of point x from the line through p along the unit u */
static inline real_t vec3_distance_to_line(const real_t x[3], const real_t p[3], const real_t u[3])
{
    real_t d[3];
    vec3_sub(x, p, d);
    return vec3_length_across(d, u);
}

/* every one of the n values is finite (no NaN, no infinity); no flops */
static inline bool all_finite(const real_t *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!lsvd_isfinite(v[i])) {
            return false;
        }
    }
    return true;
}

#endif /* LSVD_VEC3_H */
