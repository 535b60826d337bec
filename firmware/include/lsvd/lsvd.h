/*
 * lsvd/lsvd.h: the local SVD inverse of the wrist Jacobian (the paper's Section 2).
 *
 * Given the factors of J_w (kinematics.h) and a tool velocity xdot = [v; w], lsvd_inverse()
 * solves qdot = J_w^+ [v_w; w] with v_w = v - w x h, eq. (3), in the paper's three steps:
 *
 *   (8)  f1 = J11^+ v_w     PKS: Omega_4 Omega_3 Omega_2 Omega_1 (13) in the elbow region, the
 *                           perfect inverse (14) outside it; the shoulder clamp 1/alpha ->
 *                           sgn(alpha)/eps; the lateral-offset coupling when the arm has one.
 *                           SCARA: the cascade form of section 2.5.
 *   (9)  f2 = w - J21 f1
 *   (10) f3 = J22^+ f2      the SVD form inside the wrist region, the perfect inverse outside
 *                           (docs/errata.md#e3).
 *
 * Inside a region the clamped singular value is replaced by eps (docs/errata.md#e4), so the result
 * is exact outside all regions and bounded inside them: |f11| <= |x1| / eps for the shoulder and
 * every clamped eigenvalue of the 2x2 blocks is at most 0.5 / eps.
 *
 * Return: a non-negative bit mask of the regions that were active (LSVD_REGION_*), or a negative
 * error code. On error qdot is set to zero (the robot holds), unless qdot itself is NULL.
 *
 * Time: straight-line code with one branch per region; its flops per branch and preset, counted
 * by `make flops` from this source against the paper's: docs/algorithm.md#flops. Memory: a few
 * reals of stack (on a Cortex-M4F: docs/benchmarks.md#cortex-m4f-build-make-cross), no state.
 */
#ifndef LSVD_LSVD_H
#define LSVD_LSVD_H

#include "kinematics.h"
#include "error.h"
#include "real.h"
#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_REGION_SHOULDER 1 /* |alpha| < eps */
#define LSVD_REGION_ELBOW    2 /* 1 - c3 < eps or 1 + c3 < eps (SCARA: c2) */
#define LSVD_REGION_WRIST    4 /* 1 - c5 < eps or 1 + c5 < eps */

/* Which inverse of J11 step (8) uses. lsvd_inverse() treats any value other than
 * LSVD_METHOD_ELBOW_RESTRICTED as LSVD_METHOD_LSVD. */
typedef enum {
    LSVD_METHOD_LSVD = 0,            /* eq. (13) in the elbow region, (14) outside */
    LSVD_METHOD_ELBOW_RESTRICTED = 1 /* eq. (14) only: arms whose q3 range excludes the region */
} lsvd_method;

/* The region bound and the constants computed from it once (not counted: paper 2.1). Filled by
 * lsvd_params_init(); eps is in m for the shoulder test |alpha| < eps and dimensionless for the
 * cosine tests 1 -+ c < eps (docs/errata.md#e4). */
typedef struct {
    real_t eps;          /* region bound (default 0.04) */
    real_t inv_eps;      /* 1 / eps */
    real_t half_inv_eps; /* 0.5 / eps */
} lsvd_params;

/*
 * Fill params for the region bound eps: eps, 1/eps and 0.5/eps.
 *   params  out: written only on success.
 *   eps     in: finite and > 0 (the paper's 0.04).
 * Returns LSVD_OK, or LSVD_ERR_ARGUMENT for a NULL params or an eps that is not finite and > 0
 * (params untouched). Time: O(1), two divisions. Memory: no state.
 */
int lsvd_params_init(lsvd_params *params, real_t eps);

/*
 * The local SVD inverse qdot = J_w^+ [v - w x h; w], steps (8)-(10) above.
 *   robot    in: the finished robot the factors were computed for.
 *   params   in: from lsvd_params_init(), with the eps that was given to lsvd_factorise().
 *   method   in: LSVD_METHOD_LSVD, or LSVD_METHOD_ELBOW_RESTRICTED (eq. 14 only).
 *   factors  in: from lsvd_factorise() for this sample.
 *   xdot     in: [v; w] of the tool point o6, in frame 0 as the factors are (robot.h, frames:
 *            lsvd_twist_from_world() of kinematics.h takes a world twist there; lsvd_solve()
 *            of solve.h takes the world's), m/s and rad/s; finite (not checked: a NaN comes out
 *            in qdot).
 *   qdot     out: joint rates q1..q6, rad/s (m/s for a prismatic joint); written on every call.
 * Returns the mask of active regions (LSVD_REGION_*, >= 0; never SHOULDER for the SCARA), or,
 * with qdot zeroed: LSVD_ERR_ARGUMENT for a NULL pointer (qdot NULL: nothing written), or
 * LSVD_ERR_ELBOW_RESTRICTED for the restricted method inside the elbow region.
 * Time: straight-line (see above). Memory: stack only, no state.
 */
int lsvd_inverse(const lsvd_robot *robot, const lsvd_params *params, lsvd_method method,
                 const lsvd_factors *factors, const real_t xdot[6], real_t qdot[6]);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_LSVD_H */
