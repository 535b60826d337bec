/*
 * lsvd/path.h: the target paths of the paper's experiments (docs/paper.md, scenarios).
 *
 * A line path with a cosine velocity profile: pdot(t) = xdot_p cos(omega t), w = 0, orientation
 * held, so p(t) = p0 + xdot_p sin(omega t) / omega (or, from_rest, the same line started at rest:
 * p0 + xdot_p (1 - cos(omega t)) / omega). The paper's Section 3 path is
 * xdot_p = [0.05 0.2 0.2] m/s, omega = pi/2; the Zebra-0 experiment's [0.01 0.05 0.05] m/s,
 * omega = pi/5. Time: a sin and a cos per call; no state.
 */
#ifndef LSVD_PATH_H
#define LSVD_PATH_H

#include <stdbool.h>

#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A line path with a cosine velocity profile (above). lsvd_path_eval() works in whatever frame
 * velocity and p0 share; the controller's config.path gives the velocity in the world frame
 * (robot.h, frames) and lsvd_controller_init() turns it into frame 0, where p0 is taken. Filled by
 * lsvd_path_paper(), lsvd_path_zebra() or by hand; lsvd_controller_init() requires a finite
 * omega > 0 for a path source. */
typedef struct {
    real_t velocity[3]; /* xdot_p, m/s */
    real_t omega;       /* rad/s */
    bool from_rest;     /* p = p0 + xdot_p (1 - cos(omega t)) / omega, v = xdot_p sin(omega t):
                           the same line started at rest (false for the paper's paths) */
} lsvd_path;

/* Fill *path (out; pointers non-NULL, unchecked) with the path of the paper's Section 3 (irb2000):
 * xdot_p = [0.05 0.2 0.2] m/s, omega = pi/2 rad/s. O(1), no state. */
void lsvd_path_paper(lsvd_path *path);
/* As lsvd_path_paper(), the Zebra-0 experiment's: [0.01 0.05 0.05] m/s, omega = pi/5 rad/s. */
void lsvd_path_zebra(lsvd_path *path);

/*
 * The desired position and velocity at time t: p = p0 + xdot_p sin(omega t) / omega and
 * v = xdot_p cos(omega t) (the angular velocity is zero, the orientation the caller's).
 *   path  in: omega finite and != 0.     t   in: time since the start, s.
 *   p0    in: start position, m.         p   out: position, m (may be p0).
 *   v     out: linear velocity, m/s.
 * No checks of the values; pointers non-NULL, unchecked. Time: a sin, a cos and the flops of docs/algorithm.md#calls.
 * Memory: no state.
 */
void lsvd_path_eval(const lsvd_path *path, real_t t, const real_t p0[3], real_t p[3], real_t v[3]);

/*
 * lsvd_path_eval() and the acceleration a = dv/dt in closed form, the feed-forward xddot_d of
 * the second-order CLIK (eq. 19, controller.h): a = -xdot_p omega sin(omega t), or, from_rest,
 * a = xdot_p omega cos(omega t). a out, m/s^2; the rest as lsvd_path_eval(), whose p and v it
 * writes to the bit. Time: lsvd_path_eval()'s and the flops of docs/algorithm.md#calls (one
 * sin and cos). Memory: no state.
 */
void lsvd_path_eval_accel(const lsvd_path *path, real_t t, const real_t p0[3], real_t p[3],
                          real_t v[3], real_t a[3]);

/* The path's period in samples of dt seconds, 2 pi / (omega dt): what lsvd_controller_init()
 * bounds (controller.h, LSVD_PATH_PERIOD_MAX), computed as it does. path in: omega finite and
 * > 0; dt in: s, > 0. No checks (an infinite or NaN result for bad arguments). O(1). */
real_t lsvd_path_period(const lsvd_path *path, real_t dt);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_PATH_H */
