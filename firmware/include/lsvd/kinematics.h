/*
 * lsvd/kinematics.h: forward kinematics, the Jacobians and the factors of the wrist Jacobian.
 *
 * The generic kinematics, by the product of exponentials: the reference the structured
 * kinematics of pose.h (what a control sample uses) are tested against, their fallback for a
 * robot whose structure holds only to the checks' tolerances, and what the Jacobian-based
 * reference solvers need. lsvd_frames_eval() gives the current joint axes z0..z5, a point on
 * each, the wrist centre o4, the tool pose (o6 and [x6 y6 z6]) and the sines and cosines of the
 * joint angles. Everything else is read off those frames:

 * Prismatic joints contribute [z_i; 0]. All results are in the robot's frame 0 (robot.h: joint 1
 * along z0), linear rows first; 6x6 matrices are flat row-major arrays (J[6 * row + column]).
 * The world frame is frame 0 placed by the robot's mount, p_w = M p_0 + t: the conversions at the
 * end of this header take a point, a direction, a rotation, a twist or a Jacobian from one to the
 * other (J_world = blockdiag(M, M) J_0, so xdot_world = J_world qdot when xdot_0 = J_0 qdot; the
 * wrist Jacobian's blocks turn the same way and stay block lower-triangular).
 *
 * Time: lsvd_frames_eval() is a fixed sequence of six Rodrigues rotations (a sin and a cos per
 * revolute joint; with lsvd_factorise() many times the flops of lsvd_pose_eval()); the others
 * are straight-line code. The flops of each call, counted by `make flops`: docs/algorithm.md#calls.
 * Memory: no allocation, no state; the caller owns the lsvd_frames and lsvd_factors.
 *
 * Integration: lsvd_frames_eval() -> lsvd_factorise() -> lsvd_inverse() (lsvd.h) works on
 * every robot; a control loop uses lsvd_pose_eval() (pose.h) -> lsvd_inverse() instead. These
 * are building blocks of the cycle (error.h): pointers non-NULL, unchecked, and robot the one
 * the frames were evaluated for, finished by lsvd_robot_finish() (robot.h).
 */
#ifndef LSVD_KINEMATICS_H
#define LSVD_KINEMATICS_H

#include <stdint.h>

#include "real.h"
#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The frames of one configuration, in frame 0 (lengths in m): written by
 * lsvd_frames_eval(), read by the other functions of this header. */
typedef struct {
    real_t z[LSVD_JOINTS][3]; /* current joint axes z0..z5 */
    real_t o[LSVD_JOINTS][3]; /* current point on each axis */
    real_t o4[3];             /* wrist centre */
    real_t o6[3];             /* tool point */
    real_t tool[3][3];        /* tool rotation, columns x6 y6 z6 (n s a, docs/paper.md) */
    real_t s[LSVD_JOINTS];    /* sin q_i (0 for prismatic joints) */
    real_t c[LSVD_JOINTS];    /* cos q_i (1 for prismatic joints) */
} lsvd_frames;

/* Region codes of the encoder-level tests: where the clamped eigenvalue is. */
#define LSVD_OUTSIDE   0u /* both 1 - c and 1 + c at least eps */
#define LSVD_NEAR_ZERO 1u /* 1 - c < eps: angle near 0, clamp 0.5/(1 - c) */
#define LSVD_NEAR_PI   2u /* 1 + c < eps: angle near pi, clamp 0.5/(1 + c) */

/* What the kernel of lsvd.h reads, eqs. (11)-(15): written by lsvd_factorise(). For the PKS the
 * arm-plane pair (a, b) is (q2, q2 + q3) of eq. (12); for the SCARA it is (q1, q1 + q2). Lengths
 * (J11_11, h) in m, the rest dimensionless. */
typedef struct {
    real_t c1, s1;              /* PKS: z1 = [c1 s1 0] (Omega_1) */
    real_t J11_11;              /* PKS: -alpha, the shoulder term (eq. 11 with erratum 1) */
    real_t ca, sa;              /* direction of the upper arm in the arm plane: c2, s2 */
    real_t cb, sb;              /* direction of elbow -> wrist centre: c23, s23 */
    real_t ce, se;              /* elbow angle between them: c3, s3 */
    real_t z3[3], z4[3], z5[3]; /* J22 */
    real_t c5, s5;              /* z3 . z5 and the matching sine */
    real_t h[3];                /* o6 - o4 */
    uint8_t elbow;              /* LSVD_OUTSIDE, LSVD_NEAR_ZERO or LSVD_NEAR_PI */
    uint8_t wrist;              /* same, for c5 */
} lsvd_factors;

/*
 * Forward kinematics at q by the product of exponentials: fills every field of *frames.
 *   robot   in: finished (lsvd_robot_finish() or a constructor returned LSVD_OK).
 *   q       in: joint positions q1..q6, rad (m for a prismatic joint); finite. Not checked
 *           against the joint limits.
 *   frames  out: axes z_i and points o_i, o4, o6 (m), the tool rotation, sin and cos of each q_i.
 * No return value, no checks. Time: fixed, a sin and a cos per revolute joint and the flops of
 * docs/algorithm.md#calls. Memory: stack only, no state.
 */
void lsvd_frames_eval(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], lsvd_frames *frames);

/*
 * End-effector Jacobian J of eq. (2) at the frames' configuration: [v; w] of o6 = J qdot.
 *   robot   in: the robot the frames were evaluated for.   frames  in: from lsvd_frames_eval().
 *   J       out: 6x6 row-major, all 36 entries written: the linear rows (m/rad; dimensionless
 *           in a prismatic column), then the angular ones (dimensionless; 0 in a prismatic one).
 * No checks. Time: fixed (docs/algorithm.md#calls). Memory: stack only, no state.
 */
void lsvd_jacobian(const lsvd_robot *robot, const lsvd_frames *frames, real_t J[36]);

/*
 * Wrist Jacobian J_w of eq. (4), the Jacobian of the wrist centre o4: column i is
 * [z_i x (o4 - o_i); z_i] for joints 1..3 and [0; z_i] for the wrist joints 4..6 (their axes
 * pass through o4), so J_w = [[J11, 0], [J21, J22]] is block lower-triangular. A prismatic
 * column is [z_i; 0]. Arguments, units and checks as lsvd_jacobian(); Jw out, all 36 written.
 * Time: fixed (docs/algorithm.md#calls). Memory: stack only, no state.
 */
void lsvd_wrist_jacobian(const lsvd_robot *robot, const lsvd_frames *frames, real_t Jw[36]);

/*
 * The factors of J_w: J11 in the basis (z1, z0 x z1, z0) of eq. (12) with J11_11 = -alpha
 * (eq. 11, docs/errata.md#e1) for the PKS, the horizontal plane for the SCARA; J22 = [z3 z4 z5],
 * c5 = z3 . z5 and s5, h = o6 - o4; and the encoder-level elbow (c3; SCARA c2) and wrist (c5)
 * region codes, LSVD_NEAR_ZERO when 1 - c < eps, LSVD_NEAR_PI when 1 + c < eps (lsvd_region_of).
 *   robot, frames  in: as lsvd_jacobian().
 *   eps            in: the singular-region bound (docs/errata.md#e4), finite and > 0, 0.04 by
 *                  default (from 1 on every configuration is in both regions); the same eps as
 *                  the lsvd_params passed to lsvd_inverse().
 *   factors        out: every field written (SCARA: c1 = 1, s1 = 0, J11_11 = 0).
 * No checks. Time: fixed (docs/algorithm.md#calls). Memory: stack only, no state.
 */
void lsvd_factorise(const lsvd_robot *robot, const lsvd_frames *frames, real_t eps,
                    lsvd_factors *factors);

/*
 * The encoder-level region test of paper 2.1 and 2.3 (docs/errata.md#e4) on a cosine c (c3 for
 * the elbow, c5 for the wrist): LSVD_NEAR_ZERO when 1 - c < eps, LSVD_NEAR_PI when 1 + c < eps,
 * LSVD_OUTSIDE otherwise. Where both hold (eps > 1 + |c|) the sign bit decides: LSVD_NEAR_PI for
 * a negative c and for -0. No checks. Time: two comparisons and the sign bit, no branch. No state.
 */
uint8_t lsvd_region_of(real_t c, real_t eps);

/*
 * The rotation's logarithm: the angle theta in [0, pi] and the vector w = theta k (rad) of a
 * rotation R = exp([w]x) = cos(theta) I + sin(theta) [k]x + (1 - cos theta) k k^T (Rodrigues),
 * k the unit axis. The controller's orientation error (controller.h) is the logarithm of
 * R_e = R_d R^T, the rotation that takes the tool to its target.
 *   R      in: row-major (R[3 r + c]), a rotation (orthonormal to rounding, det +1); finite.
 *          Any finite R gives a finite theta in [0, pi] and a finite w.
 *   w      out: theta k.
 * Returns theta. From the skew part v = (R21 - R12, R02 - R20, R10 - R01) = 2 sin(theta) k and
 * the trace, theta = atan2(|v|, tr R - 1); then one of three ways to w:
 *   - theta < LSVD_LOG_SERIES: w = (1/2 + theta^2 / 12) v, the series of theta / (2 sin theta)
 *     to second order (its remainder, 7 theta^4 / 720, is below the rounding of a double), so
 *     that w = v / 2 to first order (for R_e, Chiaverini's 1/2 (n x n_d + s x s_d + a x a_d))
 *     and w = 0 at R = I;
 *   - tr R >= 1 (theta <= pi/2): w = theta v / |v|;
 *   - tr R < 1 (theta > pi/2), where v vanishes toward pi: the axis from the symmetric part,
 *     (R + R^T) / 2 = cos(theta) I + (1 - cos theta) k k^T: its column m of the largest diagonal
 *     entry (the first of equal ones), less cos(theta) on the diagonal, is
 *     (1 - cos theta) k_m k, normalised to k with k_m > 0 (twice its entry m, 2 R_mm - tr R + 1,
 *     is above 2/3 for any R with tr R < 1: no division by a small number). The sign then
 *     follows v (k . v >= 0), and
 *     where k . v = 0, as at exactly pi (R symmetric, v = 0), k keeps k_m > 0: of the two
 *     logarithms +-pi k of a half turn, the one whose component of largest magnitude is
 *     positive. Near pi, where v is of the order of R's rounding, its sign is that rounding's;
 *     either logarithm is one of R to that rounding.
 * No checks. Time: fixed per way, one atan2 and one sqrt (two beyond pi/2); the flops:
 * docs/algorithm.md#calls. Memory: stack only, no state.
 */
#define LSVD_LOG_SERIES LSVD_R(1e-4) /* rad: below it, the series of theta / (2 sin theta) */
real_t lsvd_rotation_log(const real_t R[9], real_t w[3]);

/*
 * The mount's conversions (robot.h): frame 0 to the world (_to_world) and back (_from_world).
 * A point p_w = M p_0 + t (m); a direction v_w = M v_0 and a rotation R_w = M R_0 (columns the
 * frame's axes; in place, R[3][3] being both, since C99 takes a real_t[3][3] for a const
 * parameter only through a cast); a twist [v; w] (m/s, rad/s: the velocity of a point and the
 * angular velocity, which the mount only turns) by M on each half; a 6x6 Jacobian
 * J_w = blockdiag(M, M) J_0. Back: M^T (p_w - t), M^T v_w, M^T R_w, blockdiag(M^T, M^T). For a
 * robot whose mount is the identity (robot->mounted false) each copies its input (the rotations:
 * nothing); the cycle tests robot->mounted itself and skips them. in and out may be the same
 * array. robot finished; pointers non-NULL, unchecked. Time: fixed, at most 9 multiplications and
 * 6 additions per 3-vector. Memory: stack only.
 */
void lsvd_point_to_world(const lsvd_robot *robot, const real_t p0[3], real_t pw[3]);
void lsvd_point_from_world(const lsvd_robot *robot, const real_t pw[3], real_t p0[3]);
void lsvd_vector_to_world(const lsvd_robot *robot, const real_t v0[3], real_t vw[3]);
void lsvd_vector_from_world(const lsvd_robot *robot, const real_t vw[3], real_t v0[3]);
void lsvd_rotation_to_world(const lsvd_robot *robot, real_t R[3][3]);
void lsvd_rotation_from_world(const lsvd_robot *robot, real_t R[3][3]);
void lsvd_twist_to_world(const lsvd_robot *robot, const real_t x0[6], real_t xw[6]);
void lsvd_twist_from_world(const lsvd_robot *robot, const real_t xw[6], real_t x0[6]);
void lsvd_jacobian_to_world(const lsvd_robot *robot, const real_t J0[36], real_t Jw[36]);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_KINEMATICS_H */
