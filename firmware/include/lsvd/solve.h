/*
 * lsvd/solve.h: one calling shape for every inverse-kinematics method, from joint angles.
 *
 *   int lsvd_solve(robot, q, xdot, eps, method, qdot)   local SVD inverse (lsvd.h); returns the
 *                                                       region mask (>= 0) or a negative error
 *   int lsvd_dlsi_solve(robot, q, xdot, eps, qdot)      DLSI with exact sigma_min (reference.h)
 *   int lsvd_pinv_solve(robot, q, xdot, qdot)           SVD pseudo-inverse (reference.h)
 *   int lsvd_wdls_solve(robot, q, xdot, lambda, qdot)   fixed-lambda damped least squares
 *   int lsvd_wdls_kdl_solve(robot, q, xdot, lambda, eps, qdot)  KDL's scheduled lambda
 *   int lsvd_svf_solve(robot, q, xdot, eps, lambda_max, qdot)   singular-value filtering
 *   int lsvd_servo_solve(robot, q, xdot, lower, hard_stop, leaving, qdot, scale)
 *                                                       MoveIt Servo-style scaling (servo.h)
 *
 * xdot = [v; w] of the tool point o6 in the world frame (robot.h, frames): for a mounted robot
 * each call turns it into frame 0 first (lsvd_twist_from_world(), kinematics.h), where the
 * kinematics and the inverses work; joint rates have no frame. Each call evaluates the kinematics
 * at q (kinematics.h) and then the method; nothing is kept between calls.
 *
 * For a control loop prefer lsvd_pose_eval() (pose.h) and lsvd_inverse() with lsvd_params
 * prepared once: these recompute everything per call. Time: the kinematics (lsvd_solve: the
 * structured ones and 6 sin/cos; the others: the generic ones and 6 sin/cos) plus the method
 * (lsvd.h, reference.h); the flops of each: docs/algorithm.md#calls. Memory: stack only. The
 * product build (LSVD_PRODUCT, controller.h) has lsvd_solve() and lsvd_solve_generic() only.
 */
#ifndef LSVD_SOLVE_H
#define LSVD_SOLVE_H

#include "kinematics.h"
#include "lsvd.h"
#include "real.h"
#include "reference.h"
#include "robot.h"
#include "servo.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Local SVD inverse at q: lsvd_params_init(), lsvd_pose_eval() (the structured kinematics,
 * pose.h), lsvd_inverse().
 *   robot   in: finished (robot.h).      q     in: rad (m for a prismatic joint), finite.
 *   xdot    in: m/s and rad/s, world.    eps   in: region bound, finite and > 0 (0.04).
 *   method  in: as lsvd_inverse().       qdot  out: rad/s (m/s), written on every call.
 * Returns the region mask (LSVD_REGION_*, >= 0), or with qdot zeroed (unless NULL)
 * LSVD_ERR_ARGUMENT (a NULL pointer, a bad eps) or LSVD_ERR_ELBOW_RESTRICTED.
 * Time: fixed, six sin/cos pairs and the flops of docs/algorithm.md#calls. Memory: stack only.
 */
int lsvd_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
               lsvd_method method, real_t qdot[6]);

/*
 * The same through the product of exponentials (lsvd_pose_eval_generic(), pose.h): the
 * reference lsvd_solve() is measured against. Arguments, results and errors as lsvd_solve().
 * Time: fixed, six sin/cos pairs and the flops of docs/algorithm.md#calls.
 */
int lsvd_solve_generic(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
                       lsvd_method method, real_t qdot[6]);

#ifndef LSVD_PRODUCT

/*
 * DLSI at q: lsvd_frames_eval(), lsvd_jacobian(), lsvd_dlsi_inverse(); arguments as
 * lsvd_solve(). Returns LSVD_OK, LSVD_NOT_CONVERGED (reference.h: qdot computed all the same)
 * or LSVD_ERR_ARGUMENT (a NULL pointer, eps not > 0), qdot then untouched.
 * Time: bounded by the sweep bound of reference.h. Memory: stack only, no state.
 */
int lsvd_dlsi_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
                    real_t qdot[6]);

/* SVD pseudo-inverse at q: as lsvd_dlsi_solve() with lsvd_pinv_inverse() and no eps. Returns
 * LSVD_OK, LSVD_NOT_CONVERGED or LSVD_ERR_ARGUMENT (a NULL pointer; qdot untouched). */
int lsvd_pinv_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6],
                    real_t qdot[6]);

/* Fixed-lambda damped least squares at q (lsvd_wdls_inverse(), lambda > 0); otherwise as
 * lsvd_dlsi_solve(). */
int lsvd_wdls_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t lambda,
                    real_t qdot[6]);

/* KDL's ChainIkSolverVel_wdls schedule at q (lsvd_wdls_kdl_inverse(): lambda, eps > 0);
 * otherwise as lsvd_dlsi_solve(). */
int lsvd_wdls_kdl_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6],
                        real_t lambda, real_t eps, real_t qdot[6]);

/* Singular-value filtering at q (lsvd_svf_inverse(): eps, lambda_max > 0); otherwise as
 * lsvd_dlsi_solve(). */
int lsvd_svf_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
                   real_t lambda_max, real_t qdot[6]);

/* The Servo-style rates at q (lsvd_servo_inverse(): thresholds, scale out); returns as it. */
int lsvd_servo_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t lower,
                     real_t hard_stop, real_t leaving_multiplier, real_t qdot[6], real_t *scale);

#endif /* LSVD_PRODUCT */

#ifdef __cplusplus
}
#endif

#endif /* LSVD_SOLVE_H */
