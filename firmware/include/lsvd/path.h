/*
 * lsvd/path.h: the target paths of the paper's experiments (docs/paper.md, scenarios).
 *
 * A line path with a cosine velocity profile: pdot(t) = xdot_p cos(omega t), w = 0, orientation
 * held, so p(t) = p0 + xdot_p sin(omega t) / omega. The paper's Section 3 path is
 * xdot_p = [0.05 0.2 0.2] m/s, omega = pi/2; the Zebra-0 experiment's [0.01 0.05 0.05] m/s,
 * omega = pi/5. Time: a sin and a cos per call; no state.
 */
#ifndef LSVD_PATH_H
#define LSVD_PATH_H

#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    real_t velocity[3]; /* xdot_p, m/s */
    real_t omega;       /* rad/s */
} lsvd_path;

void lsvd_path_paper(lsvd_path *path); /* paper, Section 3 (irb2000) */
void lsvd_path_zebra(lsvd_path *path); /* Zebra-0 experiment */

/* Desired position p and velocity v at time t from the start position p0. */
void lsvd_path_eval(const lsvd_path *path, real_t t, const real_t p0[3], real_t p[3], real_t v[3]);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_PATH_H */
