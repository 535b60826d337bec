/*
 * lsvd/jerk.h: jerk-limited motion of one joint in sampled time.
 *
 * The controller bounds each joint's step s (its rate times dt) per sample: the change of the
 * step, u = s_k - s_(k-1), by the acceleration limit a = qddot_max dt^2, and the change of u by
 * the jerk limit d = qdddot_max dt^3. With a jerk limit a joint cannot stop at once, nor stop
 * accelerating at once: the bounds of a sample must leave a jerk-limited way to rest before the
 * speed and position limits. This module gives that way and the bounds it implies:
 *
 *   the stop law    each sample, u moves by d toward -a (for s > 0), but never so far that the
 *                   ramp of u back to 0 (d per sample) would reverse the joint: from (s, u) that
 *                   ramp changes s by at most u^2 / (2 d) - |u| / 2 + d / 8 more; with d / 8
 *                   more to spare for rounding, u >= d / 2 - sqrt(2 d s - d^2 / 4) (u = -s,
 *                   one step to rest, once s <= d). A state
 *                   from which the ramp cannot avoid reversing moves by d and stops on the
 *                   other side;
 *   its distance    the continuous-time S-curve's stopping distance from (s, u), an upper bound
 *                   of the sampled stop law's (tests/c/test_kernel.c checks it against the
 *                   simulated law);
 *   speed bound     the largest change toward a speed limit r away whose ramp back to u = 0
 *                   stays within it, with the same spare: r (r <= d) or
 *                   sqrt(2 d r - d^2 / 4) - d / 2;
 *   position bound  the largest step toward a position limit from which the stop law still
 *                   comes to rest before it; at least the stop law's own step, so that a state
 *                   that could stop still can (the step after the bound's keeps that true).
 *
 * Units: steps and their changes in the joint's own (rad or m per sample, per sample^2 ...);
 * a > 0 and d > 0. Every function is pure: O(1), no state, stack only; the position bound
 * evaluates the distance at most three times (one square root each).
 */
#ifndef LSVD_JERK_H
#define LSVD_JERK_H

#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The stop law's next change of a step s whose last change was u: toward rest within the
 * acceleration limit a and the jerk limit d (see above). Returns the change; s + it is the next
 * step. (s, u) = (0, 0) returns 0. O(1): one square root. */
real_t lsvd_jerk_stop_change(real_t s, real_t u, real_t a, real_t d);

/* An upper bound of the distance the stop law (braking at a, jerk d) covers after a step s whose
 * change was u, in the direction of s >= 0; 0 when s <= 0 and u <= 0. O(1): one square root. */
real_t lsvd_jerk_stop_distance(real_t s, real_t u, real_t a, real_t d);

/* The largest change of a step toward a speed limit r >= 0 away (the limit less the step) after
 * which a ramp of the change back to 0 by d per sample stays within the limit; r < 0 (a step
 * above the limit) returns r. O(1): one square root when r > d. */
real_t lsvd_jerk_speed_change(real_t r, real_t d);

/* The largest step s_k in [stop, top] toward a position limit room >= 0 away (room from the
 * reading to the limit) after which the stop law (braking at a, jerk d) covers at most the
 * room left, s_k + lsvd_jerk_stop_distance(s_k, s_k - s, a, d) <= room, where s is the last
 * step, u its change and stop = s + lsvd_jerk_stop_change(s, u, a, d); stop when no step in
 * the interval satisfies it, top when top <= stop. O(1): at most three distances. */
real_t lsvd_jerk_limit_step(real_t room, real_t s, real_t u, real_t top, real_t a, real_t d);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_JERK_H */
