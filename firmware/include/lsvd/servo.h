/*
 * lsvd/servo.h: MoveIt Servo's singularity handling, for comparison with the local SVD inverse.
 *
 * The command is solved with the SVD pseudo-inverse and then scaled by a factor that falls as
 * the Jacobian's condition number kappa = sigma_max / sigma_min grows, as MoveIt 2's Servo does
 * (velocityScalingFactorForSingularity() in moveit_servo's utils, since moveit2 PR #620):
 *
 *   u      the left singular vector of sigma_min, "the vector towards the singularity"; its sign
 *          is settled by a look-ahead: q' = q + J^+ u / 100, and if kappa(J(q')) <= kappa the
 *          vector is flipped; the command moves towards the singularity when u . xdot > 0;
 *   scale  1 for kappa <= lower;
 *          1 - (kappa - lower) / (upper - lower) for lower < kappa < hard_stop, where upper is
 *          hard_stop towards the singularity and lower + (hard_stop - lower) * leaving away
 *          from it (a gentler ramp for leaving);
 *          0 (a halt) for kappa >= hard_stop, whichever the direction.
 *
 * MoveIt Servo's defaults: lower = 17 (lower_singularity_threshold), hard_stop = 30
 * (hard_stop_singularity_threshold), leaving = 2 (leaving_singularity_threshold_multiplier):
 * LSVD_SERVO_LOWER, LSVD_SERVO_HARD_STOP, LSVD_SERVO_LEAVING. An exact singularity has
 * kappa = infinity and halts. Servo also halts when commands stop coming (its
 * incoming_command_timeout, 0.1 s); the controller's target timeout (3 cycles) does that here.
 *
 * Time: two SVDs (lsvd_svd6, reference.h) and one kinematics evaluation more than the
 * pseudo-inverse, bounded by the SVD's sweep bound (its flops: docs/algorithm.md#calls).
 * Memory: stack only (on a Cortex-M4F, next_path_point's worst stack path runs through it:
 * docs/benchmarks.md#cortex-m4f-build-make-cross), no state. The product build (LSVD_PRODUCT,
 * controller.h) has neither function; the defaults stay, for the configuration's fields.
 */
#ifndef LSVD_SERVO_H
#define LSVD_SERVO_H

#include "error.h"
#include "real.h"
#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_SERVO_LOWER     LSVD_R(17.0) /* MoveIt Servo's lower_singularity_threshold */
#define LSVD_SERVO_HARD_STOP LSVD_R(30.0) /* MoveIt Servo's hard_stop_singularity_threshold */
#define LSVD_SERVO_LEAVING   LSVD_R(2.0)  /* leaving_singularity_threshold_multiplier */

#ifndef LSVD_PRODUCT

/*
 * The Servo-style joint rates at q.
 *   robot      in: finished (robot.h).       q      in: rad (m for a prismatic joint), finite.
 *   J          in: lsvd_jacobian() at q.     xdot   in: [v; w], m/s and rad/s, frame 0 as J.
 *   lower      in: the condition number where scaling starts, finite, > 0.
 *   hard_stop  in: the condition number where the command halts, finite, > lower.
 *   leaving_multiplier  in: the leaving ramp's length over the approaching one, finite, >= 1.
 *   qdot       out: scale * J^+ xdot, rad/s.
 *   scale      out: the factor applied, in [0, 1] (0: halted).
 * Returns LSVD_OK, LSVD_NOT_CONVERGED (reference.h: an SVD reached its sweep bound; the result
 * is computed all the same) or LSVD_ERR_ARGUMENT (a NULL pointer, bad thresholds; nothing
 * written). Time and memory: above.
 */
int lsvd_servo_inverse(const lsvd_robot *robot, const real_t q[6], const real_t J[36],
                       const real_t xdot[6], real_t lower, real_t hard_stop,
                       real_t leaving_multiplier, real_t qdot[6], real_t *scale);

/* The condition number sigma_max / sigma_min of singular values (in; any order, >= 0); a
 * huge value (1e30) for a zero sigma_min. Pointers non-NULL, unchecked. O(1), no state. */
real_t lsvd_condition_number(const real_t sigma[6]);

#endif /* LSVD_PRODUCT */

#ifdef __cplusplus
}
#endif

#endif /* LSVD_SERVO_H */
