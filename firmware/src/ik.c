/* ik.c: closed-form position inverse kinematics of the structured family. See lsvd/ik.h. */
#include "lsvd/ik.h"

#include <stdbool.h>
#include <stddef.h>

#include "lsvd/kinematics.h"
#include "rotation.h"
#include "vec3.h"

#define TWO_PI     LSVD_R(6.28318530717958647692)
#define INV_TWO_PI LSVD_R(0.15915494309189533577)
/* The singular bands (ik.h): of the arm's lengths relative to the reach radius (and the limits'
 * rounding), and of the wrist's sine, which carries the rounding of the arm's angles */
#define IK_TOL    (LSVD_R(16.0) * LSVD_EPSILON)
#define WRIST_TOL (LSVD_R(256.0) * LSVD_EPSILON)

/* The bands, in m: len, where a pose counts as singular (IK_TOL of the reach radius); reach,
 * beyond which it is out of reach: len for an exact robot, STRUCTURE_TOL of the reach radius for
 * one that is not, whose closed form then seeds Newton's method at the singular configuration
 * where its own arm falls short */
typedef struct {
    real_t len;
    real_t reach;
} bands;
#define STRUCTURE_TOL LSVD_R(2e-4)

/* One solution of the arm (joints 1 to 3) and the home wrist frame it carries: W = A C, the arm's
 * rotation A (pose.c, arm_pose) times the constant C, by columns. */
typedef struct {
    real_t q[3]; /* before the limits' shifts: rad, the SCARA's q3 in m */
    real_t W[3][3];
    uint8_t flags;
} arm_solution;

/* The two-link arm of the arm plane: links u and f from the first joint's axis reaching (du, dz),
 * per elbow the directions (ca, sa) of link 1 and (ce, se) of the elbow angle. */
typedef struct {
    real_t ca, sa, ce, se;
} planar_solution;

/* The row-major rotation into R: LSVD_OK when it is finite, orthonormal to LSVD_IK_ROTATION_TOL
 * and not a reflection, else LSVD_ERR_ARGUMENT or LSVD_ERR_QUATERNION */
static int take_rotation(const real_t rotation[9], real_t R[3][3])
{
    real_t cols[3][3];
    real_t d[3];
    int r;
    int c;
    if (!all_finite(rotation, 9)) {
        return LSVD_ERR_ARGUMENT;
    }
    for (c = 0; c < 3; ++c) {
        for (r = 0; r < 3; ++r) {
            R[r][c] = rotation[3 * r + c];
            cols[c][r] = R[r][c];
        }
    }
    for (r = 0; r < 3; ++r) {
        for (c = r; c < 3; ++c) {
            const real_t want = r == c ? LSVD_R(1.0) : LSVD_R(0.0);
            if (lsvd_fabs(vec3_dot(cols[r], cols[c]) - want) > LSVD_IK_ROTATION_TOL) {
                return LSVD_ERR_QUATERNION;
            }
        }
    }
    vec3_cross(cols[0], cols[1], d);
    return vec3_dot(d, cols[2]) > LSVD_R(0.0) ? LSVD_OK : LSVD_ERR_QUATERNION;
}

/* G = R K^T by columns (the wrist chain's frame before K, pose.c) and the wrist centre
 * o4 = p - G d, d the tool offset in that frame */
static void wrist_centre(const lsvd_structure_constants *k, real_t R[3][3], const real_t p[3],
                         real_t G[3][3], real_t o4[3])
{
    const lsvd_constant_rotation *K = &k->wrist_to_tool;
    int r;
    int j;
    for (j = 0; j < 3; ++j) {
        for (r = 0; r < 3; ++r) {
            if (K->is_permutation) {
                /* K's column j is +-e_perm[j]: R's column j is +-G's column perm[j] */
                G[K->perm[j]][r] = K->negate[j] ? -R[r][j] : R[r][j];
            } else {
                G[j][r] = R[r][0] * K->m[j][0] + R[r][1] * K->m[j][1] + R[r][2] * K->m[j][2];
            }
        }
    }
    for (r = 0; r < 3; ++r) {
        if (k->tool_axis >= 0) {
            o4[r] = p[r] - k->tool_offset[k->tool_axis] * G[k->tool_axis][r];
        } else {
            o4[r] = p[r] - (G[0][r] * k->tool_offset[0] + G[1][r] * k->tool_offset[1] +
                            G[2][r] * k->tool_offset[2]);
        }
    }
}

/* The two-link arm (u, f) reaching (du, dz): 2 u f cos e = D^2 - u^2 - f^2 = C and
 * (2 u f sin e)^2 = ((u + f)^2 - D^2)(D^2 - (u - f)^2) = P, the product form keeping P's rounding
 * small where the arm is stretched or folded; then link 1 along (du, dz) turned back by the
 * angle of (u + f cos e, f sin e), that is along (A du + S dz, A dz - S du) with A = 2u^2 + C and
 * S = 2 u f sin e. Within the bands' len (m) of D = u + f (C >= 0) or of D = |u - f| (C < 0),
 * where P is 8 u f D times the distance, one elbow (S = 0), and so beyond it up to their reach;
 * a point within len of the first axis (equal links folded) turns link 1 by a_free. Returns 0
 * (out of reach), 1 or 2 solutions, the first with sin e >= 0; *singular for one. */
static int planar(real_t u, real_t f, real_t du, real_t dz, const bands *tol, real_t a_free,
                  planar_solution out[2], bool *singular)
{
    const real_t d2 = du * du + dz * dz;
    const real_t sum = u + f;
    const real_t diff = u - f;
    const real_t c = d2 - (u * u + f * f);
    const real_t p = (sum * sum - d2) * (d2 - diff * diff);
    const real_t edge = LSVD_R(8.0) * u * f * (c < LSVD_R(0.0) ? lsvd_fabs(diff) : sum);
    const real_t a = LSVD_R(2.0) * u * u + c;
    const bool on_axis = d2 <= tol->len * tol->len;
    real_t s = LSVD_R(0.0);
    real_t ce;
    real_t se;
    int n = 1;
    int i;
    if (p < -edge * tol->reach) {
        return 0;
    }
    if (p > edge * tol->len && !on_axis) {
        s = lsvd_sqrt(p);
        n = 2;
    }
    *singular = n == 1;
    {
        const real_t inv = LSVD_R(1.0) / lsvd_sqrt(c * c + s * s);
        ce = c * inv;
        se = s * inv;
    }
    if (on_axis) {
        lsvd_sincos(a_free, &out[0].sa, &out[0].ca);
    } else {
        const real_t inv = LSVD_R(1.0) / lsvd_sqrt((a * a + s * s) * d2);
        const real_t adu = a * du * inv;
        const real_t adz = a * dz * inv;
        const real_t sdu = s * du * inv;
        const real_t sdz = s * dz * inv;
        out[0].ca = adu + sdz;
        out[0].sa = adz - sdu;
        out[1].ca = adu - sdz;
        out[1].sa = adz + sdu;
    }
    for (i = 0; i < n; ++i) {
        out[i].ce = ce;
        out[i].se = i == 0 ? se : -se;
    }
    return n;
}

/* The arm's joint 2 and 3 angles (SCARA 1 and 2) from a planar solution, and (ct, st) of the
 * arm's turn: b, or b - fore_angle when the structure turns back (pose.c, arm_pose) */
static void arm_plane_angles(const lsvd_robot *robot, const planar_solution *s, real_t q[2],
                             real_t *ct, real_t *st)
{
    const lsvd_structure_constants *k = &robot->structured;
    const real_t cb = s->ca * s->ce - s->sa * s->se;
    const real_t sb = s->sa * s->ce + s->ca * s->se;
    const real_t e = lsvd_atan2(s->se, s->ce) - k->elbow_offset;
    q[0] = lsvd_atan2(s->sa, s->ca) - k->upper_offset;
    q[1] = robot->fore_sign < 0 ? -e : e;
    if (k->turn_back) {
        *ct = cb * k->fore_cos + sb * k->fore_sin;
        *st = sb * k->fore_cos - cb * k->fore_sin;
    } else {
        *ct = cb;
        *st = sb;
    }
}

/* The PKS's joint 1 for one sign of r_u: (x, y) = Rz(theta1) (lateral, r_u), so (c1, s1) is
 * along (x lateral + y r_u, y lateral - x r_u); on joint 1's axis, theta1 = q1_free +
 * q1_offset. */
static void pks_joint1(const lsvd_structure_constants *k, real_t x, real_t y, real_t ru,
                       bool on_axis, real_t q1_free, real_t *c1, real_t *s1)
{
    if (on_axis) {
        lsvd_sincos(q1_free + k->q1_offset, s1, c1);
    } else {
        const real_t c = x * k->lateral + y * ru;
        const real_t s = y * k->lateral - x * ru;
        const real_t inv = LSVD_R(1.0) / lsvd_sqrt(c * c + s * s);
        *c1 = c * inv;
        *s1 = s * inv;
    }
}

/* The PKS's arm solutions (at most four) for the wrist centre o4; returns their number, 0 when
 * out of reach. */
static int pks_arm(const lsvd_robot *robot, const real_t o4[3], const real_t ref[LSVD_JOINTS],
                   const bands *tol, arm_solution out[4])
{
    const real_t len_tol = tol->len;
    const lsvd_structure_constants *k = &robot->structured;
    const real_t x = o4[0] - k->base[0];
    const real_t y = o4[1] - k->base[1];
    const real_t r2 = x * x + y * y;
    const real_t ru2 = r2 - k->lateral * k->lateral;
    /* r_u^2 within band of 0: r_u = 0 moves o4 by at most len_tol (second order in r_u when
     * lateral != 0, first order on the axis) */
    const real_t band = (LSVD_R(2.0) * lsvd_fabs(k->lateral) + len_tol) * len_tol;
    const real_t reach = (LSVD_R(2.0) * lsvd_fabs(k->lateral) + tol->reach) * tol->reach;
    real_t ru = LSVD_R(0.0);
    int shoulders = 1;
    int n = 0;
    int sh;
    if (ru2 < -reach) {
        return 0;
    }
    if (ru2 > band) {
        ru = lsvd_sqrt(ru2);
        shoulders = 2;
    }
    for (sh = 0; sh < shoulders; ++sh) {
        const real_t r_u = sh == 0 ? ru : -ru;
        planar_solution ps[2];
        bool elbow_singular = false;
        real_t c1;
        real_t s1;
        int m;
        int i;
        pks_joint1(k, x, y, r_u, r2 <= band, ref[0], &c1, &s1);
        m = planar(k->upper, k->fore, r_u - k->shoulder_u, o4[2] - k->shoulder_z, tol,
                   ref[1] + k->upper_offset, ps, &elbow_singular);
        for (i = 0; i < m; ++i) {
            arm_solution *a = &out[n++];
            real_t A[3][3];
            real_t ct;
            real_t st;
            a->q[0] = lsvd_atan2(s1, c1) - k->q1_offset;
            arm_plane_angles(robot, &ps[i], &a->q[1], &ct, &st);
            /* Rz(theta1) Rx(turn), by columns, then C */
            A[0][0] = c1;
            A[0][1] = s1;
            A[0][2] = LSVD_R(0.0);
            A[1][0] = -s1 * ct;
            A[1][1] = c1 * ct;
            A[1][2] = st;
            A[2][0] = s1 * st;
            A[2][1] = -c1 * st;
            A[2][2] = ct;
            rotation_times_constant(A, &k->arm_to_wrist, a->W);
            a->flags = (uint8_t)((sh == 1 ? LSVD_IK_SHOULDER_BACK : 0u) |
                                 (shoulders == 1 ? LSVD_IK_SHOULDER_SINGULAR : 0u) |
                                 (elbow_singular ? LSVD_IK_ELBOW_SINGULAR : 0u));
            /* elbow down: sin e r_u > 0 (sin e > 0 where r_u = 0), ik.h */
            if (m == 2 && (i == 0) != (sh == 1)) {
                a->flags = (uint8_t)(a->flags | LSVD_IK_ELBOW_DOWN);
            }
        }
    }
    return n;
}

/* The SCARA's arm solutions (at most two); returns their number, 0 when out of reach. */
static int scara_arm(const lsvd_robot *robot, const real_t o4[3], const real_t ref[LSVD_JOINTS],
                     const bands *tol, arm_solution out[2])
{
    const lsvd_structure_constants *k = &robot->structured;
    const real_t lift = o4[2] - k->shoulder_z;
    planar_solution ps[2];
    bool elbow_singular = false;
    int m;
    int i;
    m = planar(k->upper, k->fore, o4[0] - k->base[0], o4[1] - k->base[1], tol,
               ref[0] + k->upper_offset, ps, &elbow_singular);
    for (i = 0; i < m; ++i) {
        arm_solution *a = &out[i];
        real_t A[3][3];
        real_t ct;
        real_t st;
        arm_plane_angles(robot, &ps[i], a->q, &ct, &st);
        a->q[2] = robot->lift_sign > 0 ? lift : -lift;
        /* Rz(turn), by columns, then C */
        rotation_z(ct, st, A);
        rotation_times_constant(A, &k->arm_to_wrist, a->W);
        /* left: sin e < 0, the second solution */
        a->flags = (uint8_t)((i == 1 ? LSVD_IK_ELBOW_LEFT : 0u) |
                             (elbow_singular ? LSVD_IK_ELBOW_SINGULAR : 0u));
    }
    return m;
}

/* The wrist of one arm solution: M = W^T G = Rx(q4) Ry(q5 - gamma) Rx(q6), M_ij = W_i . G_j. With
 * q4 = alpha given, P = Rx(alpha)^T M = Ry(beta) Rx(q6): beta = atan2(-P20, P00) and q6 =
 * atan2(-P12, P11), exact for any alpha that zeroes P10; alpha = atan2(M10, -M20) does, and
 * alpha + pi (the flip), both where sin(beta) = |(M10, M20)| is beyond the singular band; inside
 * it alpha is q4_free, one solution. q456 rows: (q4, q5, q6) per solution; returns 1 or 2. */
static int wrist_solutions(const lsvd_robot *robot, real_t W[3][3], real_t G[3][3], real_t q4_free,
                           real_t q456[2][3], bool *singular)
{
    const real_t m00 = vec3_dot(W[0], G[0]);
    const real_t m10 = vec3_dot(W[1], G[0]);
    const real_t m20 = vec3_dot(W[2], G[0]);
    const real_t m11 = vec3_dot(W[1], G[1]);
    const real_t m21 = vec3_dot(W[2], G[1]);
    const real_t m12 = vec3_dot(W[1], G[2]);
    const real_t m22 = vec3_dot(W[2], G[2]);
    const real_t sb2 = m10 * m10 + m20 * m20;
    const real_t gamma = robot->structured.wrist_offset;
    real_t ca;
    real_t sa;
    real_t sb;
    real_t p11;
    real_t p12;
    *singular = sb2 <= WRIST_TOL * WRIST_TOL;
    if (*singular) {
        lsvd_sincos(q4_free, &sa, &ca);
        sb = sa * m10 - ca * m20;
    } else {
        sb = lsvd_sqrt(sb2);
        {
            const real_t inv = LSVD_R(1.0) / sb;
            ca = -m20 * inv;
            sa = m10 * inv;
        }
    }
    p11 = ca * m11 + sa * m21;
    p12 = ca * m12 + sa * m22;
    q456[0][0] = lsvd_atan2(sa, ca);
    q456[0][1] = gamma + lsvd_atan2(sb, m00);
    q456[0][2] = lsvd_atan2(-p12, p11);
    if (*singular) {
        return 1;
    }
    q456[1][0] = lsvd_atan2(-sa, -ca);
    q456[1][1] = gamma + lsvd_atan2(-sb, m00);
    q456[1][2] = lsvd_atan2(p12, -p11);
    return 2;
}

/* Whether v is within [lo, hi] but for the rounding (IK_TOL relative), v then put onto them */
static bool within(real_t lo, real_t hi, real_t *v)
{
    if (*v > hi) {
        if (*v > hi + IK_TOL * (LSVD_R(1.0) + lsvd_fabs(hi))) {
            return false;
        }
        *v = hi;
    } else if (*v < lo) {
        if (*v < lo - IK_TOL * (LSVD_R(1.0) + lsvd_fabs(lo))) {
            return false;
        }
        *v = lo;
    }
    return true;
}

/* q[j] into the limits: the 2 pi shift of a revolute joint nearest ref (clamped into the
 * limits), or the next one towards the limits. Returns false when no shift is within them. */
static bool into_limits(const lsvd_robot *robot, int j, real_t ref, real_t *q)
{
    const real_t lo = robot->q_min[j];
    const real_t hi = robot->q_max[j];
    real_t v = *q;
    if (((robot->prismatic >> j) & 1u) == 0u) {
        const real_t near = ref < lo ? lo : ref > hi ? hi : ref;
        v = v + TWO_PI * lsvd_floor((near - v) * INV_TWO_PI + LSVD_R(0.5));
        if (!within(lo, hi, &v)) {
            v = v > hi ? v - TWO_PI : v + TWO_PI;
        }
    }
    if (!within(lo, hi, &v)) {
        return false;
    }
    *q = v;
    return true;
}

/* 0.5 sum_i t_i x R_i: the rotation from the tool's R to the target's T (columns), to first
 * order */
static void rotation_error(real_t R[3][3], real_t T[3][3], real_t e[3])
{
    int i;
    e[0] = e[1] = e[2] = LSVD_R(0.0);
    for (i = 0; i < 3; ++i) {
        const real_t r[3] = {R[0][i], R[1][i], R[2][i]};
        const real_t t[3] = {T[0][i], T[1][i], T[2][i]};
        vec3_cross_add(r, t, e);
    }
    for (i = 0; i < 3; ++i) {
        e[i] = LSVD_R(0.5) * e[i];
    }
}

/* x = (J^T J + mu I)^-1 J^T e by Cholesky: mu a relative IK_TOL of the trace keeps it
 * definite at a singular configuration, where the step stays bounded */
static void damped_solve(const real_t J[36], const real_t e[6], real_t x[6])
{
    real_t A[6][6];
    real_t b[6];
    real_t trace = LSVD_R(0.0);
    int i;
    int j;
    int m;
    for (i = 0; i < 6; ++i) {
        b[i] = LSVD_R(0.0);
        for (m = 0; m < 6; ++m) {
            b[i] = b[i] + J[6 * m + i] * e[m];
        }
        for (j = 0; j <= i; ++j) {
            A[i][j] = LSVD_R(0.0);
            for (m = 0; m < 6; ++m) {
                A[i][j] = A[i][j] + J[6 * m + i] * J[6 * m + j];
            }
        }
        trace = trace + A[i][i];
    }
    /* A = L L^T in A's lower triangle, then L y = b and L^T x = y */
    for (j = 0; j < 6; ++j) {
        real_t d = A[j][j] + IK_TOL * (trace + LSVD_R(1.0));
        for (m = 0; m < j; ++m) {
            d = d - A[j][m] * A[j][m];
        }
        A[j][j] = lsvd_sqrt(d);
        for (i = j + 1; i < 6; ++i) {
            real_t s = A[i][j];
            for (m = 0; m < j; ++m) {
                s = s - A[i][m] * A[j][m];
            }
            A[i][j] = s / A[j][j];
        }
    }
    for (i = 0; i < 6; ++i) {
        for (m = 0; m < i; ++m) {
            b[i] = b[i] - A[i][m] * b[m];
        }
        b[i] = b[i] / A[i][i];
    }
    for (i = 5; i >= 0; --i) {
        for (m = i + 1; m < 6; ++m) {
            b[i] = b[i] - A[m][i] * x[m];
        }
        x[i] = b[i] / A[i][i];
    }
}

/* The pose error at q: [T's p - o6; rotation error] and whether it is within LSVD_IK_ACCEPT */
static bool pose_error(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t R[3][3],
                       const real_t p[3], lsvd_frames *fr, real_t e[6])
{
    const real_t pos_tol = LSVD_IK_ACCEPT * (LSVD_R(1.0) + robot->reach_radius);
    lsvd_frames_eval(robot, q, fr);
    vec3_sub(p, fr->o6, e);
    rotation_error(fr->tool, R, &e[3]);
    return vec3_dot(e, e) <= pos_tol * pos_tol &&
           vec3_dot(&e[3], &e[3]) <= LSVD_IK_ACCEPT * LSVD_IK_ACCEPT;
}

/* Newton's method on the product of exponentials from q, for a robot that is not exact: at most
 * LSVD_IK_NEWTON_STEPS steps, stopping once within LSVD_IK_ACCEPT. Returns whether q meets the
 * pose to LSVD_IK_ACCEPT. */
static bool refine(const lsvd_robot *robot, real_t R[3][3], const real_t p[3],
                   real_t q[LSVD_JOINTS])
{
    lsvd_frames fr;
    real_t J[36];
    real_t e[6];
    real_t dq[6];
    int step;
    int j;
    for (step = 0; step < LSVD_IK_NEWTON_STEPS; ++step) {
        if (pose_error(robot, q, R, p, &fr, e)) {
            return true;
        }
        lsvd_jacobian(robot, &fr, J);
        damped_solve(J, e, dq);
        for (j = 0; j < LSVD_JOINTS; ++j) {
            q[j] = q[j] + dq[j];
        }
    }
    return pose_error(robot, q, R, p, &fr, e);
}

/* Whether s is within sqrt(LSVD_IK_ACCEPT) in every joint of one of the n solutions before it:
 * two seeds of a robot that is not exact refined to the same solution */
static bool repeated(const lsvd_ik_solution out[], int n, const lsvd_ik_solution *s)
{
    const real_t tol = lsvd_sqrt(LSVD_IK_ACCEPT);
    int i;
    int j;
    for (i = 0; i < n; ++i) {
        bool same = true;
        for (j = 0; j < LSVD_JOINTS; ++j) {
            same = same && lsvd_fabs(out[i].q[j] - s->q[j]) <= tol;
        }
        if (same) {
            return true;
        }
    }
    return false;
}

/* The squared joint distance from ref */
static real_t distance2(const real_t q[LSVD_JOINTS], const real_t ref[LSVD_JOINTS])
{
    real_t d2 = LSVD_R(0.0);
    int j;
    for (j = 0; j < LSVD_JOINTS; ++j) {
        const real_t d = q[j] - ref[j];
        d2 = d2 + d * d;
    }
    return d2;
}

/* Insertion sort of n <= LSVD_IK_MAX_SOLUTIONS solutions: nearest q_near first (key[]), then the
 * configuration order; by the configuration alone without q_near */
static void sort_solutions(lsvd_ik_solution out[], real_t key[], int n, bool by_distance)
{
    int i;
    int j;
    for (i = 1; i < n; ++i) {
        const lsvd_ik_solution s = out[i];
        const real_t k = key[i];
        const unsigned config = s.flags & LSVD_IK_CONFIGURATION;
        for (j = i; j > 0; --j) {
            const unsigned before = out[j - 1].flags & LSVD_IK_CONFIGURATION;
            const bool after = by_distance
                                   ? (k < key[j - 1] || (!(key[j - 1] < k) && config < before))
                                   : config < before;
            if (!after) {
                break;
            }
            out[j] = out[j - 1];
            key[j] = key[j - 1];
        }
        out[j] = s;
        key[j] = k;
    }
}

/* One full solution from an arm solution and a wrist one: into the limits, the wrist's joints
 * (the arm's are, lsvd_ik), or every joint after refining it for a robot that is not exact.
 * Returns KEPT, OUTSIDE_LIMITS or NOT_REFINED. */
#define KEPT           0
#define OUTSIDE_LIMITS 1
#define NOT_REFINED    2
static int complete(const lsvd_robot *robot, const arm_solution *arm, const real_t q456[3],
                    real_t R[3][3], const real_t p[3], const real_t ref[LSVD_JOINTS],
                    lsvd_ik_solution *s)
{
    int j = 3;
    int i;
    for (i = 0; i < 3; ++i) {
        s->q[i] = arm->q[i];
        s->q[i + 3] = q456[i];
    }
    if (!robot->structured.exact) {
        if (!refine(robot, R, p, s->q)) {
            return NOT_REFINED;
        }
        s->flags = (uint8_t)(s->flags | LSVD_IK_REFINED);
        j = 0;
    }
    for (; j < LSVD_JOINTS; ++j) {
        if (!into_limits(robot, j, ref[j], &s->q[j])) {
            return OUTSIDE_LIMITS;
        }
    }
    return KEPT;
}

int lsvd_ik(const lsvd_robot *robot, const real_t rotation[9], const real_t position[3],
            const real_t q_near[LSVD_JOINTS], lsvd_ik_solution out[LSVD_IK_MAX_SOLUTIONS],
            int *count)
{
    static const real_t zero[LSVD_JOINTS] = {0};
    const real_t *ref = q_near != NULL ? q_near : zero;
    arm_solution arms[4];
    real_t key[LSVD_IK_MAX_SOLUTIONS];
    real_t R[3][3];
    real_t p0[3];
    real_t G[3][3];
    real_t o4[3];
    int rc;
    int n_arms;
    int n = 0;
    int outside = 0;
    int a;
    if (count != NULL) {
        *count = 0;
    }
    if (robot == NULL || rotation == NULL || position == NULL || out == NULL || count == NULL ||
        !all_finite(position, 3) || (q_near != NULL && !all_finite(q_near, LSVD_JOINTS))) {
        return LSVD_ERR_ARGUMENT;
    }
    rc = take_rotation(rotation, R);
    if (rc != LSVD_OK) {
        return rc;
    }
    /* the pose is the world's (robot.h, frames): the arm is solved in frame 0 */
    lsvd_rotation_from_world(robot, R);
    lsvd_point_from_world(robot, position, p0);
    {
        bands tol;
        tol.len = IK_TOL * robot->reach_radius;
        tol.reach = robot->structured.exact ? tol.len : STRUCTURE_TOL * robot->reach_radius;
        wrist_centre(&robot->structured, R, p0, G, o4);
        n_arms = robot->structure == LSVD_PKS ? pks_arm(robot, o4, ref, &tol, arms)
                                              : scara_arm(robot, o4, ref, &tol, arms);
    }
    for (a = 0; a < n_arms; ++a) {
        real_t q456[2][3];
        bool singular = false;
        int m;
        int w;
        /* an exact robot's arm into its limits first: no wrist for an arm outside them */
        for (w = 0; w < 3 && robot->structured.exact; ++w) {
            if (!into_limits(robot, w, ref[w], &arms[a].q[w])) {
                break;
            }
        }
        if (robot->structured.exact && w < 3) {
            ++outside;
            continue;
        }
        m = wrist_solutions(robot, arms[a].W, G, ref[3], q456, &singular);
        for (w = 0; w < m; ++w) {
            lsvd_ik_solution *s = &out[n];
            s->flags = (uint8_t)(arms[a].flags | (w == 1 ? LSVD_IK_WRIST_FLIP : 0u) |
                                 (singular ? LSVD_IK_WRIST_SINGULAR : 0u));
            rc = complete(robot, &arms[a], q456[w], R, p0, ref, s);
            if (rc == KEPT && !robot->structured.exact && repeated(out, n, s)) {
                continue;
            }
            if (rc == KEPT) {
                key[n] = q_near != NULL ? distance2(s->q, q_near) : LSVD_R(0.0);
                ++n;
            }
            outside += rc == OUTSIDE_LIMITS ? 1 : 0;
        }
    }
    if (n == 0) {
        return outside > 0 ? LSVD_ERR_IK_LIMITS : LSVD_ERR_IK_UNREACHABLE;
    }
    sort_solutions(out, key, n, q_near != NULL);
    *count = n;
    return LSVD_OK;
}
