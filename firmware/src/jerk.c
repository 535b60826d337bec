/* jerk.c: jerk-limited motion of one joint in sampled time. See lsvd/jerk.h. */
#include "lsvd/jerk.h"

#include <stdbool.h>

/* 2 d m for the spare m = d / 8 of the no-reversal and speed bounds */
#define SPARE LSVD_R(0.25)

real_t lsvd_jerk_stop_change(real_t s, real_t u, real_t a, real_t d)
{
    const bool negative = s < LSVD_R(0.0);
    real_t floor_a;
    real_t change;
    real_t keep_sign;
    if (negative) { /* the law for s >= 0, mirrored */
        s = -s;
        u = -u;
    }
    /* toward -a by d, or back toward it by d from beyond it */
    floor_a = u + d < -a ? u + d : -a;
    change = u - d > floor_a ? u - d : floor_a;
    /* no reversal, where the jerk limit allows it (jerk.h), with d / 8 of s to spare for the
     * rounding of the steps */
    keep_sign = s <= d ? -s : LSVD_R(0.5) * d - lsvd_sqrt(LSVD_R(2.0) * d * s - SPARE * d * d);
    keep_sign = keep_sign < u + d ? keep_sign : u + d;
    change = change > keep_sign ? change : keep_sign;
    return negative ? -change : change;
}

/* The continuous S-curve from (s, u): u ramps to 0 if positive, then down to -peak, holds -a
 * when peak reaches a, and ramps back to 0 as s reaches 0; its distance, phase by phase. */
real_t lsvd_jerk_stop_distance(real_t s, real_t u, real_t a, real_t d)
{
    real_t dist = LSVD_R(0.0);
    real_t peak;
    real_t t1;
    real_t t2 = LSVD_R(0.0);
    real_t t3;
    real_t s1;
    if (!(s > LSVD_R(0.0)) && !(u > LSVD_R(0.0))) {
        return LSVD_R(0.0);
    }
    if (u < -a) {
        u = -a; /* braking harder than a only shortens the stop */
    }
    if (u > LSVD_R(0.0)) {
        const real_t t = u / d;
        dist = t * (s + u * t / LSVD_R(3.0));
        s = s + LSVD_R(0.5) * u * t;
        u = LSVD_R(0.0);
    }
    if (!(s > LSVD_R(0.0))) {
        return LSVD_R(0.0); /* the ramp of u ends moving away: it never came this way */
    }
    if (LSVD_R(2.0) * d * s < u * u) {
        /* (u < 0, no ramp of u before) the ramp back reverses the joint before u reaches 0: it
         * covers less than s |u| / d */
        return s * (-u) / d;
    }
    peak = lsvd_sqrt(d * s + LSVD_R(0.5) * u * u);
    if (peak > a) {
        t2 = (s + LSVD_R(0.5) * u * u / d - a * a / d) / a;
        peak = a;
    }
    t1 = (peak + u) / d;
    dist = dist + t1 * (s + t1 * (LSVD_R(0.5) * u - d * t1 / LSVD_R(6.0)));
    s1 = s + t1 * (u - LSVD_R(0.5) * d * t1);
    dist = dist + t2 * (s1 - LSVD_R(0.5) * a * t2);
    s1 = s1 - a * t2;
    t3 = peak / d;
    return dist + t3 * (s1 - t3 * (LSVD_R(0.5) * peak - d * t3 / LSVD_R(6.0)));
}

real_t lsvd_jerk_speed_change(real_t r, real_t d)
{
    return r <= d ? r : lsvd_sqrt(LSVD_R(2.0) * d * r - SPARE * d * d) - LSVD_R(0.5) * d;
}

/* A bound of lsvd_jerk_stop_distance without a square root, for the common case far from the
 * limit: from (s, 0) the S-curve covers s T / 2 with T = s / a + a / d when it reaches a, and
 * s sqrt(s / d) <= s^2 / (2 a) + s a / (2 d) (the arithmetic-geometric mean) when it does not;
 * a change u > 0 first adds its ramp, s u / d + u^3 / (3 d^2), and u^2 / (2 d) more step.
 * s > 0. */
static real_t distance_bound(real_t s, real_t u, real_t a, real_t d)
{
    real_t dist = LSVD_R(0.0);
    if (u > LSVD_R(0.0)) {
        const real_t t = u / d;
        dist = t * (s + u * t / LSVD_R(3.0));
        s = s + LSVD_R(0.5) * u * t;
    }
    return dist + s * (s / (LSVD_R(2.0) * a) + a / (LSVD_R(2.0) * d)); /* s > 0: the callers' */
}

real_t lsvd_jerk_limit_step(real_t room, real_t s, real_t u, real_t top, real_t a, real_t d)
{
    real_t stop;
    real_t over_top;
    real_t over_stop;
    real_t step;
    if (!(top > LSVD_R(0.0)) || top + distance_bound(top, top - s, a, d) <= room) {
        return top; /* moving away, or far enough from the limit at the box's top */
    }
    stop = s + lsvd_jerk_stop_change(s, u, a, d);
    if (!(top > stop)) {
        return top;
    }
    over_top = top + lsvd_jerk_stop_distance(top, top - s, a, d) - room;
    if (!(over_top > LSVD_R(0.0))) {
        return top;
    }
    over_stop = stop + lsvd_jerk_stop_distance(stop, stop - s, a, d) - room;
    if (!(over_stop < LSVD_R(0.0))) {
        return stop;
    }
    /* the chord's zero: the distance grows convexly with the step, so the chord lies above it
     * and its zero satisfies the bound; checked, since rounding may not */
    step = stop + (top - stop) * (-over_stop / (over_top - over_stop));
    return step + lsvd_jerk_stop_distance(step, step - s, a, d) <= room ? step : stop;
}
