/* servo.c: MoveIt Servo's singularity scaling over the pseudo-inverse. See lsvd/servo.h. */
#include "lsvd/servo.h"

#include <stddef.h>

#include "lsvd/kinematics.h"
#include "lsvd/reference.h"

#ifndef LSVD_PRODUCT /* a comparison method: none in the product build */

#define KAPPA_INFINITE LSVD_R(1e30)
#define LOOK_AHEAD     LSVD_R(100.0) /* Servo's scale of the look-ahead step */

static real_t largest_of(const real_t sigma[6])
{
    real_t hi = sigma[0];
    int j;
    for (j = 1; j < 6; ++j) {
        hi = sigma[j] > hi ? sigma[j] : hi;
    }
    return hi;
}

real_t lsvd_condition_number(const real_t sigma[6])
{
    real_t lo = sigma[0];
    real_t hi = sigma[0];
    int j;
    for (j = 1; j < 6; ++j) {
        lo = sigma[j] < lo ? sigma[j] : lo;
        hi = sigma[j] > hi ? sigma[j] : hi;
    }
    return lo * KAPPA_INFINITE > hi ? hi / lo : KAPPA_INFINITE;
}

/* u, the unit left singular vector of the smallest singular value: W's column over sigma; for a
 * (numerically) zero sigma, whose column is rounding noise, the unit vector orthogonal to the
 * columns of the others that are not zero (Gram-Schmidt of the base vector with the largest
 * residual; W's columns are orthogonal, of length sigma). */
static void towards_singularity(const real_t W[36], const real_t sigma[6], real_t u[6])
{
    const real_t tiny = LSVD_R(1e-6) * largest_of(sigma);
    real_t best = LSVD_R(-1.0);
    int jmin = 0;
    int j;
    int i;
    int k;
    for (j = 1; j < 6; ++j) {
        jmin = sigma[j] < sigma[jmin] ? j : jmin;
    }
    if (sigma[jmin] > tiny) {
        for (i = 0; i < 6; ++i) {
            u[i] = W[6 * i + jmin] / sigma[jmin];
        }
        return;
    }
    for (k = 0; k < 6; ++k) {
        real_t r[6];
        real_t n2 = LSVD_R(0.0);
        for (i = 0; i < 6; ++i) {
            r[i] = i == k ? LSVD_R(1.0) : LSVD_R(0.0);
        }
        for (j = 0; j < 6; ++j) {
            real_t d = LSVD_R(0.0);
            if (!(sigma[j] > tiny)) {
                continue;
            }
            for (i = 0; i < 6; ++i) {
                d += W[6 * i + j] * r[i];
            }
            d = d / (sigma[j] * sigma[j]);
            for (i = 0; i < 6; ++i) {
                r[i] -= d * W[6 * i + j];
            }
        }
        for (i = 0; i < 6; ++i) {
            n2 += r[i] * r[i];
        }
        if (n2 > best) {
            const real_t inv = LSVD_R(1.0) / lsvd_sqrt(n2);
            best = n2;
            for (i = 0; i < 6; ++i) {
                u[i] = r[i] * inv;
            }
        }
    }
}

int lsvd_servo_inverse(const lsvd_robot *robot, const real_t q[6], const real_t J[36],
                       const real_t xdot[6], real_t lower, real_t hard_stop,
                       real_t leaving_multiplier, real_t qdot[6], real_t *scale)
{
    real_t W[36];
    real_t V[36];
    real_t sigma[6];
    real_t u[6];
    real_t step[6];
    real_t q_ahead[6];
    real_t J_ahead[36];
    lsvd_frames frames;
    real_t kappa;
    real_t dot = LSVD_R(0.0);
    real_t s = LSVD_R(1.0);
    int rc;
    int rc_ahead;
    int i;
    if (robot == NULL || q == NULL || J == NULL || xdot == NULL || qdot == NULL || scale == NULL ||
        !lsvd_isfinite(lower) || !lsvd_isfinite(hard_stop) || !(lower > LSVD_R(0.0)) ||
        !(hard_stop > lower) || !lsvd_isfinite(leaving_multiplier) ||
        !(leaving_multiplier >= LSVD_R(1.0))) {
        return LSVD_ERR_ARGUMENT;
    }
    rc = lsvd_svd6(J, W, V, sigma);
    kappa = lsvd_condition_number(sigma);
    towards_singularity(W, sigma, u);
    (void)lsvd_pinv_svd(W, V, sigma, xdot, qdot); /* J^+ xdot, scaled below */
    /* the look-ahead settles the singular vector's sign: q' = q + J^+ u / 100 */
    for (i = 0; i < 6; ++i) {
        u[i] = u[i] / LOOK_AHEAD;
    }
    (void)lsvd_pinv_svd(W, V, sigma, u, step);
    for (i = 0; i < 6; ++i) {
        q_ahead[i] = q[i] + step[i];
    }
    lsvd_frames_eval(robot, q_ahead, &frames);
    lsvd_jacobian(robot, &frames, J_ahead);
    /* W, V and sigma are free again: the look-ahead's SVD goes there (a smaller stack) */
    rc_ahead = lsvd_svd6(J_ahead, W, V, sigma);
    if (kappa >= lsvd_condition_number(sigma)) {
        for (i = 0; i < 6; ++i) {
            u[i] = -u[i];
        }
    }
    for (i = 0; i < 6; ++i) {
        dot += u[i] * xdot[i];
    }
    /* the ramp ends at hard_stop towards the singularity, further out (by the leaving
     * multiplier) away from it; at or above hard_stop the command halts either way */
    if (kappa >= hard_stop) {
        s = LSVD_R(0.0);
    } else if (kappa > lower) {
        const real_t upper =
            dot > LSVD_R(0.0) ? hard_stop : lower + (hard_stop - lower) * leaving_multiplier;
        s = LSVD_R(1.0) - (kappa - lower) / (upper - lower);
    }
    for (i = 0; i < 6; ++i) {
        qdot[i] = s * qdot[i];
    }
    *scale = s;
    return rc != LSVD_OK ? rc : rc_ahead;
}

#endif /* LSVD_PRODUCT */
