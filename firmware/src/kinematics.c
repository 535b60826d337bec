/* kinematics.c: product-of-exponentials kinematics and the wrist-Jacobian factors. See
 * lsvd/kinematics.h. */
#include "lsvd/kinematics.h"

#include "vec3.h"

/* out = R v */
static void rotate(real_t R[3][3], const real_t v[3], real_t out[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        out[i] = R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2];
    }
}

/* Rodrigues: E = c I + s [w]x + (1 - c) w w^T for a unit axis w. */
static void rodrigues(const real_t w[3], real_t c, real_t s, real_t E[3][3])
{
    const real_t k = LSVD_R(1.0) - c;
    E[0][0] = c + k * w[0] * w[0];
    E[0][1] = k * w[0] * w[1] - s * w[2];
    E[0][2] = k * w[0] * w[2] + s * w[1];
    E[1][0] = k * w[1] * w[0] + s * w[2];
    E[1][1] = c + k * w[1] * w[1];
    E[1][2] = k * w[1] * w[2] - s * w[0];
    E[2][0] = k * w[2] * w[0] - s * w[1];
    E[2][1] = k * w[2] * w[1] + s * w[0];
    E[2][2] = c + k * w[2] * w[2];
}

void lsvd_frames_eval(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], lsvd_frames *fr)
{
    real_t R[3][3] = {{LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0)},
                      {LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.0)},
                      {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0)}};
    real_t t[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    int i;
    int r;
    int k;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        /* current axis and point: the joints before i applied to the home ones */
        rotate(R, robot->axis[i], fr->z[i]);
        rotate(R, robot->point[i], fr->o[i]);
        for (k = 0; k < 3; ++k) {
            fr->o[i][k] = fr->o[i][k] + t[k];
        }
        if ((robot->prismatic >> i) & 1u) {
            fr->s[i] = LSVD_R(0.0);
            fr->c[i] = LSVD_R(1.0);
            for (k = 0; k < 3; ++k) {
                t[k] = t[k] + fr->z[i][k] * q[i];
            }
        } else {
            real_t E[3][3];
            real_t Ep[3];
            real_t te[3];
            real_t Rte[3];
            real_t RE[3][3];
            fr->s[i] = lsvd_sin(q[i]);
            fr->c[i] = lsvd_cos(q[i]);
            rodrigues(robot->axis[i], fr->c[i], fr->s[i], E);
            /* exp(xi q) = (E, (I - E) p) */
            rotate(E, robot->point[i], Ep);
            for (k = 0; k < 3; ++k) {
                te[k] = robot->point[i][k] - Ep[k];
            }
            rotate(R, te, Rte);
            for (r = 0; r < 3; ++r) {
                t[r] = t[r] + Rte[r];
                for (k = 0; k < 3; ++k) {
                    RE[r][k] = R[r][0] * E[0][k] + R[r][1] * E[1][k] + R[r][2] * E[2][k];
                }
            }
            for (r = 0; r < 3; ++r) {
                for (k = 0; k < 3; ++k) {
                    R[r][k] = RE[r][k];
                }
            }
        }
    }
    rotate(R, robot->tool_position, fr->o6);
    rotate(R, robot->wrist_centre, fr->o4);
    for (k = 0; k < 3; ++k) {
        fr->o6[k] = fr->o6[k] + t[k];
        fr->o4[k] = fr->o4[k] + t[k];
    }
    for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k) {
            fr->tool[r][k] = R[r][0] * robot->tool_rotation[0][k] +
                             R[r][1] * robot->tool_rotation[1][k] +
                             R[r][2] * robot->tool_rotation[2][k];
        }
    }
}

/* Column i = [z_i x (target - o_i); z_i], or [z_i; 0] for a prismatic joint; the first arm_cols
 * columns use target, the rest (the wrist, for J_w) have a zero linear part. Row-major 6x6. */
static void jacobian_about(const lsvd_robot *robot, const lsvd_frames *fr, const real_t target[3],
                           int arm_cols, real_t J[36])
{
    int i;
    int k;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        real_t lin[3];
        if ((robot->prismatic >> i) & 1u) {
            for (k = 0; k < 3; ++k) {
                J[6 * k + i] = fr->z[i][k];
                J[6 * (k + 3) + i] = LSVD_R(0.0);
            }
            continue;
        }
        if (i < arm_cols) {
            real_t d[3];
            for (k = 0; k < 3; ++k) {
                d[k] = target[k] - fr->o[i][k];
            }
            vec3_cross(fr->z[i], d, lin);
        } else {
            lin[0] = lin[1] = lin[2] = LSVD_R(0.0);
        }
        for (k = 0; k < 3; ++k) {
            J[6 * k + i] = lin[k];
            J[6 * (k + 3) + i] = fr->z[i][k];
        }
    }
}

void lsvd_jacobian(const lsvd_robot *robot, const lsvd_frames *fr, real_t J[36])
{
    jacobian_about(robot, fr, fr->o6, LSVD_JOINTS, J);
}

void lsvd_wrist_jacobian(const lsvd_robot *robot, const lsvd_frames *fr, real_t Jw[36])
{
    jacobian_about(robot, fr, fr->o4, 3, Jw);
}

uint8_t lsvd_region_of(real_t c, real_t eps)
{
    /* 1 - |c| is 1 - c or 1 + c, rounded alike. Without a branch, so that configurations whose
     * regions come at random cost what ordered ones do: inside, 1 shifted by c's sign bit is
     * LSVD_NEAR_ZERO or LSVD_NEAR_PI; outside, 0 is LSVD_OUTSIDE. */
    const unsigned inside = LSVD_R(1.0) - lsvd_fabs(c) < eps;
    return (uint8_t)(inside << (unsigned)lsvd_signbit(c));
}

void lsvd_factorise(const lsvd_robot *robot, const lsvd_frames *fr, real_t eps, lsvd_factors *f)
{
    int k;
    real_t a[3];
    real_t w[3];
    if (robot->structure == LSVD_PKS) {
        /* basis (z1, z0 x z1, z0) with z1 = [c1 s1 0], z0 x z1 = [-s1 c1 0] (eq. 12) */
        real_t r[3];
        f->c1 = fr->z[1][0];
        f->s1 = fr->z[1][1];
        for (k = 0; k < 3; ++k) {
            r[k] = fr->o4[k] - fr->o[0][k];
            a[k] = fr->o[2][k] - fr->o[1][k];
            w[k] = fr->o4[k] - fr->o[2][k];
        }
        f->J11_11 = f->s1 * r[0] - f->c1 * r[1]; /* -alpha, alpha = (z0 x z1) . (o4 - o0) */
        f->ca = (f->c1 * a[1] - f->s1 * a[0]) * robot->inv_upper;
        f->sa = a[2] * robot->inv_upper;
        f->cb = (f->c1 * w[1] - f->s1 * w[0]) * robot->inv_fore;
        f->sb = w[2] * robot->inv_fore;
    } else {
        /* SCARA: the horizontal plane, links o0 -> o1 and o1 -> o4 */
        f->c1 = LSVD_R(1.0);
        f->s1 = LSVD_R(0.0);
        f->J11_11 = LSVD_R(0.0);
        for (k = 0; k < 3; ++k) {
            a[k] = fr->o[1][k] - fr->o[0][k];
            w[k] = fr->o4[k] - fr->o[1][k];
        }
        f->ca = a[0] * robot->inv_upper;
        f->sa = a[1] * robot->inv_upper;
        f->cb = w[0] * robot->inv_fore;
        f->sb = w[1] * robot->inv_fore;
    }
    f->ce = f->ca * f->cb + f->sa * f->sb;
    f->se = f->ca * f->sb - f->sa * f->cb;
    for (k = 0; k < 3; ++k) {
        f->z3[k] = fr->z[3][k];
        f->z4[k] = fr->z[4][k];
        f->z5[k] = fr->z[5][k];
        f->h[k] = fr->o6[k] - fr->o4[k];
    }
    f->c5 = robot->wrist_cos_a * fr->c[4] + robot->wrist_cos_b * fr->s[4];
    f->s5 = robot->wrist_cos_a * fr->s[4] - robot->wrist_cos_b * fr->c[4];
    f->elbow = lsvd_region_of(f->ce, eps);
    f->wrist = lsvd_region_of(f->c5, eps);
}

/* out = M v (transpose: M^T v) for the robot's mount; out may be v. A mount that is a signed
 * permutation (robot.h, mount_turn) moves and negates components: column j of M is s e_r, so
 * (M v)[r] = s v[j] and (M^T v)[j] = s v[r]. */
static void mount_turn(const lsvd_robot *robot, bool transpose, const real_t v[3], real_t out[3])
{
    const real_t(*M)[3] = robot->mount_rotation;
    const real_t x = v[0];
    const real_t y = v[1];
    const real_t z = v[2];
    int i;
    if (robot->mount_turn[0] != 0) {
        const real_t in[3] = {x, y, z};
        for (i = 0; i < 3; ++i) {
            const int t = robot->mount_turn[i];
            const int r = (t > 0 ? t : -t) - 1;
            if (transpose) {
                out[i] = t > 0 ? in[r] : -in[r];
            } else {
                out[r] = t > 0 ? in[i] : -in[i];
            }
        }
        return;
    }
    for (i = 0; i < 3; ++i) {
        out[i] = transpose ? M[0][i] * x + M[1][i] * y + M[2][i] * z
                           : M[i][0] * x + M[i][1] * y + M[i][2] * z;
    }
}

/* n consecutive 3-vectors of in, each turned (stride 3) */
static void mount_turn_all(const lsvd_robot *robot, bool transpose, const real_t *in, real_t *out,
                           int n)
{
    int k;
    for (k = 0; k < n; ++k) {
        if (robot->mounted) {
            mount_turn(robot, transpose, &in[3 * k], &out[3 * k]);
        } else {
            out[3 * k] = in[3 * k];
            out[3 * k + 1] = in[3 * k + 1];
            out[3 * k + 2] = in[3 * k + 2];
        }
    }
}

void lsvd_point_to_world(const lsvd_robot *robot, const real_t p0[3], real_t pw[3])
{
    int k;
    mount_turn_all(robot, false, p0, pw, 1);
    for (k = 0; robot->mounted && k < 3; ++k) {
        pw[k] = pw[k] + robot->mount_position[k];
    }
}

void lsvd_point_from_world(const lsvd_robot *robot, const real_t pw[3], real_t p0[3])
{
    real_t d[3];
    int k;
    for (k = 0; k < 3; ++k) {
        d[k] = robot->mounted ? pw[k] - robot->mount_position[k] : pw[k];
    }
    mount_turn_all(robot, true, d, p0, 1);
}

void lsvd_vector_to_world(const lsvd_robot *robot, const real_t v0[3], real_t vw[3])
{
    mount_turn_all(robot, false, v0, vw, 1);
}

void lsvd_vector_from_world(const lsvd_robot *robot, const real_t vw[3], real_t v0[3])
{
    mount_turn_all(robot, true, vw, v0, 1);
}

/* R = M R (transpose: M^T R), column by column */
static void mount_turn_rotation(const lsvd_robot *robot, bool transpose, real_t R[3][3])
{
    int i;
    int j;
    for (j = 0; robot->mounted && j < 3; ++j) {
        real_t column[3];
        for (i = 0; i < 3; ++i) {
            column[i] = R[i][j];
        }
        mount_turn(robot, transpose, column, column);
        for (i = 0; i < 3; ++i) {
            R[i][j] = column[i];
        }
    }
}

void lsvd_rotation_to_world(const lsvd_robot *robot, real_t R[3][3])
{
    mount_turn_rotation(robot, false, R);
}

void lsvd_rotation_from_world(const lsvd_robot *robot, real_t R[3][3])
{
    mount_turn_rotation(robot, true, R);
}

void lsvd_twist_to_world(const lsvd_robot *robot, const real_t x0[6], real_t xw[6])
{
    mount_turn_all(robot, false, x0, xw, 2);
}

void lsvd_twist_from_world(const lsvd_robot *robot, const real_t xw[6], real_t x0[6])
{
    mount_turn_all(robot, true, xw, x0, 2);
}

void lsvd_jacobian_to_world(const lsvd_robot *robot, const real_t J0[36], real_t Jw[36])
{
    int c;
    int r;
    for (c = 0; c < 6; ++c) {
        real_t column[6];
        for (r = 0; r < 6; ++r) {
            column[r] = J0[6 * r + c];
        }
        mount_turn_all(robot, false, column, column, 2);
        for (r = 0; r < 6; ++r) {
            Jw[6 * r + c] = column[r];
        }
    }
}

/* The axis beyond pi/2 (lsvd_rotation_log): from column m of the symmetric part, the column of
 * its largest diagonal entry, 2 ((R + R^T) / 2 - cos(theta) I) e_m = 2 (1 - cos theta) k_m k,
 * with c2 = tr R - 1 = 2 cos(theta); k . v >= 0 (k_m > 0 where k . v = 0). */
static void log_axis_from_symmetric(const real_t R[9], real_t c2, const real_t v[3], real_t theta,
                                    real_t w[3])
{
    const int m = R[4] > R[0] ? (R[8] > R[4] ? 2 : 1) : (R[8] > R[0] ? 2 : 0);
    real_t col[3];
    real_t sign;
    real_t scale;
    int j;
    for (j = 0; j < 3; ++j) {
        col[j] = R[3 * j + m] + R[3 * m + j];
    }
    col[m] = col[m] - c2; /* 2 R_mm - 2 cos(theta) = 2 (1 - cos theta) k_m^2 > 0 */
    sign = vec3_dot(col, v) < LSVD_R(0.0) ? LSVD_R(-1.0) : LSVD_R(1.0);
    scale = sign * theta / lsvd_sqrt(vec3_dot(col, col));
    for (j = 0; j < 3; ++j) {
        w[j] = scale * col[j];
    }
}

real_t lsvd_rotation_log(const real_t R[9], real_t w[3])
{
    /* v = 2 sin(theta) k, c2 = tr R - 1 = 2 cos(theta) */
    const real_t v[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]};
    const real_t c2 = R[0] + R[4] + R[8] - LSVD_R(1.0);
    const real_t s2 = lsvd_sqrt(vec3_dot(v, v));
    const real_t theta = lsvd_angle(s2, c2);
    int j;
    if (c2 >= LSVD_R(0.0)) {
        /* theta / (2 sin theta): its series near 0, where s2 may vanish or underflow */
        const real_t f = theta < LSVD_LOG_SERIES
                             ? LSVD_R(0.5) + theta * theta * LSVD_R(0.083333333333333333)
                             : theta / s2;
        for (j = 0; j < 3; ++j) {
            w[j] = f * v[j];
        }
    } else {
        log_axis_from_symmetric(R, c2, v, theta, w);
    }
    return theta;
}
