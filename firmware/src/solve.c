/* solve.c: every method behind one calling shape. See lsvd/solve.h. */
#include "lsvd/solve.h"

#include <stddef.h>

#include "lsvd/pose.h"

/* xdot (world) in frame 0 (robot.h, frames): xdot itself for a robot without a mount, else its
 * turn into x0; NULL stays NULL (the inverses refuse it) */
static const real_t *twist_in_frame0(const lsvd_robot *robot, const real_t xdot[6], real_t x0[6])
{
    if (robot == NULL || xdot == NULL || !robot->mounted) {
        return xdot;
    }
    lsvd_twist_from_world(robot, xdot, x0);
    return x0;
}

static int solve_at(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
                    lsvd_method method, real_t qdot[6], bool generic)
{
    lsvd_pose pose;
    lsvd_params params;
    real_t x0[6];
    if (robot == NULL || q == NULL || lsvd_params_init(&params, eps) != 0) {
        return lsvd_inverse(NULL, NULL, method, NULL, xdot, qdot);
    }
    if (generic) {
        lsvd_pose_eval_generic(robot, q, eps, &pose);
    } else {
        lsvd_pose_eval_factors(robot, q, eps, &pose);
    }
    return lsvd_inverse(robot, &params, method, &pose.factors, twist_in_frame0(robot, xdot, x0),
                        qdot);
}

int lsvd_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
               lsvd_method method, real_t qdot[6])
{
    return solve_at(robot, q, xdot, eps, method, qdot, false);
}

int lsvd_solve_generic(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
                       lsvd_method method, real_t qdot[6])
{
    return solve_at(robot, q, xdot, eps, method, qdot, true);
}

#ifndef LSVD_PRODUCT /* the comparison methods: none in the product build */

/* J at q (robot and q non-NULL): LSVD_OK, or LSVD_ERR_ARGUMENT with J untouched. */
static int jacobian_at(const lsvd_robot *robot, const real_t q[6], real_t J[36])
{
    lsvd_frames frames;
    if (robot == NULL || q == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    lsvd_frames_eval(robot, q, &frames);
    lsvd_jacobian(robot, &frames, J);
    return LSVD_OK;
}

int lsvd_dlsi_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
                    real_t qdot[6])
{
    real_t J[36];
    real_t x0[6];
    const int rc = jacobian_at(robot, q, J);
    return rc != LSVD_OK ? rc : lsvd_dlsi_inverse(J, eps, twist_in_frame0(robot, xdot, x0), qdot);
}

int lsvd_pinv_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6],
                    real_t qdot[6])
{
    real_t J[36];
    real_t x0[6];
    const int rc = jacobian_at(robot, q, J);
    return rc != LSVD_OK ? rc : lsvd_pinv_inverse(J, twist_in_frame0(robot, xdot, x0), qdot);
}

int lsvd_wdls_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t lambda,
                    real_t qdot[6])
{
    real_t J[36];
    real_t x0[6];
    const int rc = jacobian_at(robot, q, J);
    return rc != LSVD_OK ? rc
                         : lsvd_wdls_inverse(J, lambda, twist_in_frame0(robot, xdot, x0), qdot);
}

int lsvd_wdls_kdl_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6],
                        real_t lambda, real_t eps, real_t qdot[6])
{
    real_t J[36];
    real_t x0[6];
    const int rc = jacobian_at(robot, q, J);
    return rc != LSVD_OK
               ? rc
               : lsvd_wdls_kdl_inverse(J, lambda, eps, twist_in_frame0(robot, xdot, x0), qdot);
}

int lsvd_svf_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t eps,
                   real_t lambda_max, real_t qdot[6])
{
    real_t J[36];
    real_t x0[6];
    const int rc = jacobian_at(robot, q, J);
    return rc != LSVD_OK
               ? rc
               : lsvd_svf_inverse(J, eps, lambda_max, twist_in_frame0(robot, xdot, x0), qdot);
}

int lsvd_servo_solve(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6], real_t lower,
                     real_t hard_stop, real_t leaving_multiplier, real_t qdot[6], real_t *scale)
{
    real_t J[36];
    real_t x0[6];
    const int rc = jacobian_at(robot, q, J);
    return rc != LSVD_OK ? rc
                         : lsvd_servo_inverse(robot, q, J, twist_in_frame0(robot, xdot, x0), lower,
                                              hard_stop, leaving_multiplier, qdot, scale);
}

#endif /* LSVD_PRODUCT */
