/*
 * lsvd/solve.h: one calling shape for every inverse-kinematics method, from joint angles.
 *
 *   int lsvd_solve(robot, q, xdot, eps, method, qdot)   local SVD inverse (lsvd.h); returns the
 *                                                       region mask (>= 0) or a negative error
 *   int lsvd_dlsi_solve(robot, q, xdot, eps, qdot)      DLSI with exact sigma_min (reference.h)
 *   int lsvd_pinv_solve(robot, q, xdot, qdot)           SVD pseudo-inverse (reference.h)
 *
 * xdot = [v; w] of the tool point o6 in the base frame. Each call evaluates the kinematics at q
 * (kinematics.h) and then the method; nothing is kept between calls.
 */
#ifndef LSVD_SOLVE_H
#define LSVD_SOLVE_H

#include "kinematics.h"
#include "lsvd.h"
#include "real.h"
#include "reference.h"
#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

int lsvd_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
               lsvd_method method, real_t qdot[6]);
int lsvd_dlsi_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
                    real_t qdot[6]);
int lsvd_pinv_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6],
                    real_t qdot[6]);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_SOLVE_H */
