/*
 * lsvd/kinematics.h: forward kinematics, the Jacobians and the factors of the wrist Jacobian.
 *
 * lsvd_frames_eval() evaluates the product of exponentials once per sample: the current joint axes
 * z0..z5, a point on each, the wrist centre o4, the tool pose (o6 and [x6 y6 z6]) and the sines and
 * cosines of the joint angles (what the encoders' trigonometry gives). Everything else is read off
 * those frames:
 *
 *   lsvd_jacobian()        end-effector Jacobian J, eq. (2): column i = [z_i x (o6 - o_i); z_i]
 *   lsvd_wrist_jacobian()  wrist Jacobian J_w, eq. (4): column i = [z_i x (o4 - o_i); z_i]
 *   lsvd_factorise()       the quantities the local SVD inverse needs (J11 in the basis
 *                          (z1, z0 x z1, z0), eq. (12); J22 = [z3 z4 z5]; c5, s5; h = o6 - o4)
 *                          and the encoder-level elbow and wrist region tests (paper 2.1, 2.3).
 *
 * Prismatic joints contribute [z_i; 0]. All results are in the base frame 0, linear rows first;
 * 6x6 matrices are flat row-major arrays (J[6 * row + column]).
 *
 * Time: lsvd_frames_eval() is a fixed sequence of six Rodrigues rotations (12 sin/cos and about
 * 330 flops); the others are straight-line code. No allocation, no state.
 */
#ifndef LSVD_KINEMATICS_H
#define LSVD_KINEMATICS_H

#include <stdint.h>

#include "real.h"
#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    real_t z[LSVD_JOINTS][3];  /* current joint axes z0..z5 */
    real_t o[LSVD_JOINTS][3];  /* current point on each axis */
    real_t o4[3];              /* wrist centre */
    real_t o6[3];              /* tool point */
    real_t tool[3][3];         /* tool rotation, columns x6 y6 z6 (n s a of docs/paper.md, scenarios) */
    real_t s[LSVD_JOINTS];     /* sin q_i (0 for prismatic joints) */
    real_t c[LSVD_JOINTS];     /* cos q_i (1 for prismatic joints) */
} lsvd_frames;

/* Region codes of the encoder-level tests: where the clamped eigenvalue is. */
#define LSVD_OUTSIDE 0u  /* both 1 - c and 1 + c at least eps */
#define LSVD_NEAR_ZERO 1u /* 1 - c < eps: angle near 0, clamp 0.5/(1 - c) */
#define LSVD_NEAR_PI 2u   /* 1 + c < eps: angle near pi, clamp 0.5/(1 + c) */

/* What the kernel of lsvd.h reads, eqs. (11)-(15). For the PKS the arm-plane pair (a, b) is
 * (q2, q2 + q3) of eq. (12); for the SCARA it is (q1, q1 + q2). */
typedef struct {
    real_t c1, s1;          /* PKS: z1 = [c1 s1 0] (Omega_1) */
    real_t J11_11;          /* PKS: -alpha, the shoulder term (eq. 11 with erratum 1) */
    real_t ca, sa;          /* direction of the upper arm in the arm plane: c2, s2 */
    real_t cb, sb;          /* direction of elbow -> wrist centre: c23, s23 */
    real_t ce, se;          /* elbow angle between them: c3, s3 */
    real_t z3[3], z4[3], z5[3]; /* J22 */
    real_t c5, s5;          /* z3 . z5 and the matching sine */
    real_t h[3];            /* o6 - o4 */
    uint8_t elbow;          /* LSVD_OUTSIDE, LSVD_NEAR_ZERO or LSVD_NEAR_PI */
    uint8_t wrist;          /* same, for c5 */
} lsvd_factors;

void lsvd_frames_eval(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], lsvd_frames *frames);
void lsvd_jacobian(const lsvd_robot *robot, const lsvd_frames *frames, real_t J[36]);
void lsvd_wrist_jacobian(const lsvd_robot *robot, const lsvd_frames *frames, real_t Jw[36]);
/* eps: the singular-region bound (docs/errata.md#e4); the region tests are 1 -+ c < eps. */
void lsvd_factorise(const lsvd_robot *robot, const lsvd_frames *frames, real_t eps,
                    lsvd_factors *factors);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_KINEMATICS_H */
