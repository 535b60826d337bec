/* lsvd.c: the local SVD inverse of the paper's Section 2. See lsvd/lsvd.h. */
#include "lsvd/lsvd.h"

#include <stddef.h>

int lsvd_params_init(lsvd_params *params, real_t eps)
{
    if (params == NULL || !lsvd_isfinite(eps) || !(eps > LSVD_R(0.0))) {
        return LSVD_ERR_ARGUMENT;
    }
    params->eps = eps;
    params->inv_eps = LSVD_R(1.0) / eps;
    params->half_inv_eps = LSVD_R(0.5) / eps;
    return 0;
}

/*
 * The 2x2 block shared by the PKS arm plane and the SCARA: A = R L with
 * R = [[-sa, -sb], [ca, cb]] and L = [[La, 0], [Lb, sign Lb]] (eq. 12), so A^+ = L^-1 (R^T R)^+ R^T.
 * Inside the elbow region (R^T R)^+ is taken in its SVD form with the clamped eigenvalue 1 -+ ce
 * replaced by eps (Omega_3); outside it the perfect inverse
 * (14), R^-1 = (1/se) [[cb, sb], [-ca, -sa]]. y, z are the arm-plane components of v_w.
 */
static void arm_plane_inverse(const lsvd_robot *robot, const lsvd_params *params,
                              const lsvd_factors *f, bool use_svd_form, real_t y, real_t z,
                              real_t *fa, real_t *fb)
{
    if (use_svd_form) {
        /* Omega_2 = R^T */
        const real_t r1 = f->ca * z - f->sa * y;
        const real_t r2 = f->cb * z - f->sb * y;
        /* Omega_3 = V diag(0.5/(1+ce), 0.5/(1-ce)) V^T with the clamped one 0.5/eps */
        const real_t plus = r1 + r2;
        const real_t minus = r2 - r1;
        real_t p;
        real_t m;
        if (f->elbow == LSVD_NEAR_ZERO) {
            p = LSVD_R(0.5) * plus / (LSVD_R(1.0) + f->ce);
            m = minus * params->half_inv_eps;
        } else {
            p = plus * params->half_inv_eps;
            m = LSVD_R(0.5) * minus / (LSVD_R(1.0) - f->ce);
        }
        const real_t yp = p - m;
        const real_t zp = p + m;
        /* Omega_4 = L^-1 */
        *fa = yp * robot->inv_upper;
        if (robot->fore_sign > 0) {
            *fb = zp * robot->inv_fore - *fa;
        } else {
            *fb = *fa - zp * robot->inv_fore;
        }
    } else {
        /* eq. (14): R^-1, then Omega_4 */
        const real_t yp = (f->cb * y + f->sb * z) / f->se;
        const real_t w = (f->ca * y + f->sa * z) / f->se; /* z' = -w */
        *fa = yp * robot->inv_upper;
        if (robot->fore_sign > 0) {
            *fb = w * robot->neg_inv_fore - *fa;
        } else {
            *fb = w * robot->inv_fore + *fa;
        }
    }
}

/*
 * Step (10): f3 = (J22^T J22)^+ J22^T f2, J22^T J22 = [[1 0 c5], [0 1 0], [c5 0 1]], g = J22^T f2;
 * in the wrist region the SVD form with the clamped eigenvalue 0.5/eps (true returned), outside
 * it the perfect inverse (1/s5^2) [[1 0 -c5], [0 s5^2 0], [-c5 0 1]] (docs/errata.md#e3).
 */
static inline bool wrist_inverse(const lsvd_params *params, const lsvd_factors *f, real_t f2x,
                                 real_t f2y, real_t f2z, real_t *f31, real_t *f32, real_t *f33)
{
    const real_t g1 = f->z3[0] * f2x + f->z3[1] * f2y + f->z3[2] * f2z;
    const real_t g2 = f->z4[0] * f2x + f->z4[1] * f2y + f->z4[2] * f2z;
    const real_t g3 = f->z5[0] * f2x + f->z5[1] * f2y + f->z5[2] * f2z;
    *f32 = g2;
    if (f->wrist != LSVD_OUTSIDE) {
        /* SVD form (each branch's flops: docs/algorithm.md#flops) */
        const real_t plus = g1 + g3;
        const real_t minus = g3 - g1;
        real_t p;
        real_t m;
        if (f->wrist == LSVD_NEAR_ZERO) {
            p = LSVD_R(0.5) * plus / (LSVD_R(1.0) + f->c5);
            m = minus * params->half_inv_eps;
        } else {
            p = plus * params->half_inv_eps;
            m = LSVD_R(0.5) * minus / (LSVD_R(1.0) - f->c5);
        }
        *f31 = p - m;
        *f33 = p + m;
    } else {
        const real_t s5sq = f->s5 * f->s5;
        *f31 = (g1 - f->c5 * g3) / s5sq;
        *f33 = (g3 - f->c5 * g1) / s5sq;
    }
    return f->wrist != LSVD_OUTSIDE;
}

int lsvd_inverse(const lsvd_robot *robot, const lsvd_params *params, lsvd_method method,
                 const lsvd_factors *f, const real_t xdot[6], real_t qdot[6])
{
    int i;
    if (qdot == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    for (i = 0; i < 6; ++i) {
        qdot[i] = LSVD_R(0.0);
    }
    if (robot == NULL || params == NULL || f == NULL || xdot == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    const bool elbow_region = f->elbow != LSVD_OUTSIDE;
    if (elbow_region && method == LSVD_METHOD_ELBOW_RESTRICTED) {
        return LSVD_ERR_ELBOW_RESTRICTED;
    }
    int regions = elbow_region ? LSVD_REGION_ELBOW : 0;

    /* v_w = v - w x h, eq. (3); excluded from the paper's count */
    const real_t *w = &xdot[3];
    const real_t vwx = xdot[0] - (w[1] * f->h[2] - w[2] * f->h[1]);
    const real_t vwy = xdot[1] - (w[2] * f->h[0] - w[0] * f->h[2]);
    const real_t vwz = xdot[2] - (w[0] * f->h[1] - w[1] * f->h[0]);
    LSVD_FLOP_STEP(LSVD_STEP_VW);

    real_t f11;
    real_t f12;
    real_t f13;
    real_t f2x;
    real_t f2y;
    real_t f2z;
    real_t f31;
    real_t f32;
    real_t f33;
    /* the arm plane's two components: (8) with Omega_1 for the PKS, the horizontal plane for
     * the SCARA (one call of arm_plane_inverse, so that it is taken in line) */
    const bool pks = robot->structure == LSVD_PKS;
    real_t plane_y;
    real_t plane_z;
    if (pks) {
        /* (8) with Omega_1: v_w in the basis (z1, z0 x z1, z0) */
        const real_t x1 = f->c1 * vwx + f->s1 * vwy;
        real_t x2 = f->c1 * vwy - f->s1 * vwx;
        /* shoulder: 1/alpha -> sgn(alpha)/eps when |alpha| < eps (one counted comparison) */
        if (lsvd_fabs(f->J11_11) < params->eps) {
            f11 = x1 * lsvd_copysign(params->inv_eps, f->J11_11);
            regions |= LSVD_REGION_SHOULDER;
        } else {
            f11 = x1 / f->J11_11;
        }
        if (robot->has_lateral_offset) {
            /* the lateral offset couples the shoulder rate into the arm plane */
            x2 = x2 - robot->lateral_offset * f11;
        }
        plane_y = x2;
        plane_z = vwz;
    } else {
        /* SCARA, section 2.5: the cascade form on the horizontal plane, joint 3 along z */
        plane_y = vwx;
        plane_z = vwy;
        f13 = robot->lift_sign > 0 ? vwz : -vwz;
    }
    {
        real_t fa;
        real_t fb;
        arm_plane_inverse(robot, params, f, elbow_region, plane_y, plane_z, &fa, &fb);
        LSVD_FLOP_STEP(LSVD_STEP_C1);
        if (pks) {
            f12 = fa;
            f13 = fb;
            /* (9): J21 = [z0 z1 z2], z0 = [0 0 1], z2 = fore_sign z1 */
            const real_t fs = robot->fore_sign > 0 ? f12 + f13 : f12 - f13;
            f2x = w[0] - fs * f->c1;
            f2y = w[1] - fs * f->s1;
            f2z = w[2] - f11;
        } else {
            f11 = fa;
            f12 = fb;
            /* (9): J21 = [[0 0 0], [0 0 0], [1 1 0]] (docs/errata.md#e5) */
            f2x = w[0];
            f2y = w[1];
            f2z = w[2] - f11 - f12;
        }
    }
    LSVD_FLOP_STEP(LSVD_STEP_C2);

    /* (10) */
    if (wrist_inverse(params, f, f2x, f2y, f2z, &f31, &f32, &f33)) {
        regions |= LSVD_REGION_WRIST;
    }
    LSVD_FLOP_STEP(LSVD_STEP_C3);

    qdot[0] = f11;
    qdot[1] = f12;
    qdot[2] = f13;
    qdot[3] = f31;
    qdot[4] = f32;
    qdot[5] = f33;
    return regions;
}
