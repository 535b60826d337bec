/* pose.c: structured kinematics, the pose and factors of one sample. See lsvd/pose.h. */
#include "lsvd/pose.h"

#include <stddef.h>
#include <string.h>

#include "rotation.h"
#include "vec3.h"
#include "cold.h"

/* The structure is exact when it holds to this many units in the last place. */
#define EXACT_ULPS LSVD_R(64.0)

/* The wrist chain keeps its rotations by columns (G[j] is column j), so that each step reads
 * whole columns the way the step before wrote them (docs/benchmarks.md#notes-on-the-codes-layout). */

/* M = M Rx, M by columns: a rotation about the frame's own x touches columns 1 and 2 only;
 * the new column 1 also into col1 unless NULL. The turns write their copies (z3, z4, z5) as
 * they read or compute the columns, rather than load them back for a copy afterwards. */
static void turn_x(real_t M[3][3], real_t c, real_t s, real_t col1[3])
{
    int r;
    for (r = 0; r < 3; ++r) {
        const real_t y = M[1][r];
        const real_t z = M[2][r];
        M[1][r] = c * y + s * z;
        M[2][r] = c * z - s * y;
        if (col1 != NULL) {
            col1[r] = M[1][r];
        }
    }
}

/* M = M Ry, M by columns: columns 0 and 2 only; the old column 0 also into old0 (z3, which
 * the wrist's turns reach unchanged), the new one into col0 */
static void turn_y(real_t M[3][3], real_t c, real_t s, real_t old0[3], real_t col0[3])
{
    int r;
    for (r = 0; r < 3; ++r) {
        const real_t x = M[0][r];
        const real_t z = M[2][r];
        old0[r] = x;
        M[0][r] = c * x - s * z;
        M[2][r] = s * x + c * z;
        col0[r] = M[0][r];
    }
}

/* The arm plane's levers from the link directions: o4 - o2 = fore (cb, sb) and o4 - o1 =
 * upper (ca, sa) + (o4 - o2), in (u, z) for the PKS and (x, y) for the SCARA */
static void arm_plane_levers(const lsvd_structure_constants *k, const lsvd_factors *f,
                             lsvd_arm_plane *pl)
{
    pl->fu = k->fore * f->cb;
    pl->fz = k->fore * f->sb;
    pl->du = k->upper * f->ca + pl->fu;
    pl->dz = k->upper * f->sa + pl->fz;
}

void lsvd_pose_eval_generic(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t eps,
                            lsvd_pose *pose)
{
    lsvd_frames fr;
    lsvd_frames_eval(robot, q, &fr);
    lsvd_factorise(robot, &fr, eps, &pose->factors);
    arm_plane_levers(&robot->structured, &pose->factors, &pose->plane);
    pose->plane.rx = fr.o4[0] - robot->structured.base[0];
    pose->plane.ry = fr.o4[1] - robot->structured.base[1];
    memcpy(pose->o4, fr.o4, sizeof pose->o4);
    memcpy(pose->o6, fr.o6, sizeof pose->o6);
    memcpy(pose->tool, fr.tool, sizeof pose->tool);
}

/* The six angles whose sines and cosines the pose takes (eq. 12's a and e, the wrist's): the
 * SCARA's first angle is 0 (c1 = 1, s1 = 0). */
static inline void pose_angles(const lsvd_robot *robot, const real_t q[LSVD_JOINTS],
                               real_t angle[6])
{
    const lsvd_structure_constants *k = &robot->structured;
    if (robot->structure == LSVD_PKS) {
        angle[0] = q[0] + k->q1_offset;
        angle[1] = q[1] + k->upper_offset;
        angle[2] = robot->fore_sign > 0 ? k->elbow_offset + q[2] : k->elbow_offset - q[2];
    } else {
        angle[0] = LSVD_R(0.0);
        angle[1] = q[0] + k->upper_offset;
        angle[2] = k->elbow_offset + q[1];
    }
    angle[3] = q[3];
    angle[4] = q[4] - k->wrist_offset;
    angle[5] = q[5];
}

/* The sines and cosines of the six angles (pose_angles) into the factors, given in sn_given and
 * cs_given or computed when sn_given is NULL; c4, s4, c6, s6 out, for the wrist's turns. */
static LSVD_INLINE void pose_sincos(const lsvd_robot *robot, const real_t q[LSVD_JOINTS],
                                    const real_t *sn_given, const real_t *cs_given, lsvd_factors *f,
                                    real_t *c4, real_t *s4, real_t *c6, real_t *s6)
{
    real_t angle[6];
    real_t sn_own[6];
    real_t cs_own[6];
    const real_t *sn = sn_given;
    const real_t *cs = cs_given;
    if (sn == NULL) {
        pose_angles(robot, q, angle);
        lsvd_sincos6(angle, sn_own, cs_own);
        sn = sn_own;
        cs = cs_own;
    }
    f->c1 = cs[0];
    f->s1 = sn[0];
    f->ca = cs[1];
    f->sa = sn[1];
    f->ce = cs[2];
    f->se = sn[2];
    *c4 = cs[3];
    *s4 = sn[3];
    f->c5 = cs[4]; /* c5 = z3 . z5 (paper 2.3) */
    f->s5 = sn[4];
    *c6 = cs[5];
    *s6 = sn[5];
}

/* The arm, eq. (11)-(12): the forearm's direction (cb, sb) = the upper arm's at a turned by the
 * elbow's e, the levers of the arm plane, the wrist centre o4, and the arm's rotation before the
 * constant C, A by columns: Rz(q1 + offset) Rx(turn) for the PKS, Rz(turn) for the SCARA. */
static LSVD_INLINE void arm_pose(const lsvd_robot *robot, const real_t q[LSVD_JOINTS],
                                 lsvd_pose *pose, real_t A[3][3])
{
    const lsvd_structure_constants *k = &robot->structured;
    lsvd_factors *f = &pose->factors;
    lsvd_arm_plane *pl = &pose->plane;
    real_t ct;
    real_t st;
    f->cb = f->ca * f->ce - f->sa * f->se;
    f->sb = f->sa * f->ce + f->ca * f->se;
    /* the arm's turn: b itself, or b - fore_angle when that keeps C a permutation */
    if (k->turn_back) {
        ct = f->cb * k->fore_cos + f->sb * k->fore_sin;
        st = f->sb * k->fore_cos - f->cb * k->fore_sin;
    } else {
        ct = f->cb;
        st = f->sb;
    }
    if (robot->structure == LSVD_PKS) {
        /* the arm plane's levers (u along z0 x z1, z up): o4 - o2 = (fu, fz) and o4 - o1 =
         * (du, dz); r_u = alpha of eq. (11), o4 along u from joint 1's axis */
        real_t ru;
        arm_plane_levers(k, f, pl);
        ru = k->shoulder_u + pl->du;
        f->J11_11 = -ru;
        if (k->has_lateral) {
            pl->rx = k->lateral * f->c1 - ru * f->s1;
            pl->ry = k->lateral * f->s1 + ru * f->c1;
        } else {
            pl->rx = f->J11_11 * f->s1;
            pl->ry = ru * f->c1;
        }
        pose->o4[0] = k->base[0] + pl->rx;
        pose->o4[1] = k->base[1] + pl->ry;
        pose->o4[2] = k->shoulder_z + pl->dz;
        A[0][0] = f->c1;
        A[1][0] = -f->s1 * ct;
        A[2][0] = f->s1 * st;
        A[0][1] = f->s1;
        A[1][1] = f->c1 * ct;
        A[2][1] = -f->c1 * st;
        A[0][2] = LSVD_R(0.0);
        A[1][2] = st;
        A[2][2] = ct;
    } else {
        f->J11_11 = LSVD_R(0.0);
        arm_plane_levers(k, f, pl);
        pl->rx = pl->du;
        pl->ry = pl->dz;
        pose->o4[0] = k->base[0] + pl->rx;
        pose->o4[1] = k->base[1] + pl->ry;
        pose->o4[2] = robot->lift_sign > 0 ? k->shoulder_z + q[2] : k->shoulder_z - q[2];
        rotation_z(ct, st, A);
    }
}

/* The pose at q; without the tool rotation (pose->tool unwritten) unless with_tool. The
 * angles' sines and cosines are given in sn_given and cs_given, or computed when sn_given is
 * NULL. */
static void pose_at(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t eps,
                    lsvd_pose *pose, bool with_tool, const real_t *sn_given, const real_t *cs_given)
{
    const lsvd_structure_constants *k = &robot->structured;
    lsvd_factors *f = &pose->factors;
    real_t A[3][3]; /* by columns, as G; A then holds the tool's rotation */
    real_t G[3][3];
    real_t c4;
    real_t s4;
    real_t c6;
    real_t s6;
    int r;
    if (!k->exact) {
        lsvd_pose_eval_generic(robot, q, eps, pose);
        return;
    }
    pose_sincos(robot, q, sn_given, cs_given, f, &c4, &s4, &c6, &s6);
    arm_pose(robot, q, pose, A);
    /* the wrist: C, then Rx(q4), Ry(q5 - gamma), Rx(q6); z3, z4, z5 are columns on the way */
    rotation_times_constant(A, &k->arm_to_wrist, G);
    turn_x(G, c4, s4, f->z4);
    turn_y(G, f->c5, f->s5, f->z3, f->z5);
    /* Rx(q6) leaves column 0, all that h needs for a tool point on joint 6's axis */
    if (with_tool || k->tool_axis != 0) {
        turn_x(G, c6, s6, NULL);
    }
    if (with_tool) {
        rotation_times_constant(G, &k->wrist_to_tool, A);
        /* the transpose entry by entry: A's entries read one by one, the tool rotation's rows
         * written whole, as the tracking error reads them */
        pose->tool[0][0] = A[0][0];
        pose->tool[0][1] = A[1][0];
        pose->tool[0][2] = A[2][0];
        pose->tool[1][0] = A[0][1];
        pose->tool[1][1] = A[1][1];
        pose->tool[1][2] = A[2][1];
        pose->tool[2][0] = A[0][2];
        pose->tool[2][1] = A[1][2];
        pose->tool[2][2] = A[2][2];
    }

    /* h = o6 - o4 and the tool point */
    if (k->tool_axis >= 0) {
        const real_t *axis = G[k->tool_axis];
        const real_t offset = k->tool_offset[k->tool_axis];
        for (r = 0; r < 3; ++r) {
            f->h[r] = offset * axis[r];
            pose->o6[r] = pose->o4[r] + f->h[r];
        }
    } else {
        for (r = 0; r < 3; ++r) {
            f->h[r] = G[0][r] * k->tool_offset[0] + G[1][r] * k->tool_offset[1] +
                      G[2][r] * k->tool_offset[2];
            pose->o6[r] = pose->o4[r] + f->h[r];
        }
    }
    f->elbow = lsvd_region_of(f->ce, eps);
    f->wrist = lsvd_region_of(f->c5, eps);
}

void lsvd_pose_eval(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t eps,
                    lsvd_pose *pose)
{
    pose_at(robot, q, eps, pose, true, NULL, NULL);
}

void lsvd_pose_eval_factors(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t eps,
                            lsvd_pose *pose)
{
    pose_at(robot, q, eps, pose, false, NULL, NULL);
}

void lsvd_pose_angles(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t angle[6])
{
    pose_angles(robot, q, angle);
}

void lsvd_pose_eval_factors_sincos(const lsvd_robot *robot, const real_t q[LSVD_JOINTS],
                                   const real_t sn[6], const real_t cs[6], real_t eps,
                                   lsvd_pose *pose)
{
    pose_at(robot, q, eps, pose, false, sn, cs);
}

/* w = J21 qdot_a + J22 qdot_w = sum z_i qdot_i */
static void angular_velocity(const lsvd_robot *robot, const lsvd_factors *f,
                             const real_t qdot[LSVD_JOINTS], real_t w[3])
{
    int r;
    for (r = 0; r < 3; ++r) {
        w[r] = f->z3[r] * qdot[3] + f->z4[r] * qdot[4] + f->z5[r] * qdot[5];
    }
    if (robot->structure == LSVD_PKS) {
        /* J21 qdot_a: z0 qdot1 + z1 (qdot2 +- qdot3), z2 = fore_sign z1 */
        const real_t q23 = robot->fore_sign > 0 ? qdot[1] + qdot[2] : qdot[1] - qdot[2];
        w[0] = w[0] + f->c1 * q23;
        w[1] = w[1] + f->s1 * q23;
        w[2] = w[2] + qdot[0];
    } else {
        /* SCARA: joints 1 and 2 about z0 */
        w[2] = w[2] + (qdot[0] + qdot[1]);
    }
}

/* v_o4 = J11 qdot_a from the arm's levers */
static void wrist_velocity(const lsvd_robot *robot, const lsvd_pose *pose,
                           const real_t qdot[LSVD_JOINTS], real_t v[3])
{
    const lsvd_factors *f = &pose->factors;
    const lsvd_arm_plane *pl = &pose->plane;
    if (robot->structure == LSVD_PKS) {
        /* joints 2 and 3 turn about z1: in-plane rates m2 along -u and m3 along z0; joint 1
         * moves o4 about z0 */
        real_t m2;
        real_t m3;
        if (robot->fore_sign > 0) {
            m2 = qdot[1] * pl->dz + qdot[2] * pl->fz;
            m3 = qdot[1] * pl->du + qdot[2] * pl->fu;
        } else {
            m2 = qdot[1] * pl->dz - qdot[2] * pl->fz;
            m3 = qdot[1] * pl->du - qdot[2] * pl->fu;
        }
        v[0] = m2 * f->s1 - pl->ry * qdot[0];
        v[1] = pl->rx * qdot[0] - m2 * f->c1;
        v[2] = m3;
    } else {
        /* SCARA: joints 1 and 2 about z0, joint 3 along lift_sign z0 */
        v[0] = -(pl->ry * qdot[0] + pl->fz * qdot[1]);
        v[1] = pl->rx * qdot[0] + pl->fu * qdot[1];
        v[2] = robot->lift_sign > 0 ? qdot[2] : -qdot[2];
    }
}

void lsvd_pose_twist_given(const lsvd_robot *robot, const lsvd_pose *pose,
                           const real_t qdot[LSVD_JOINTS], const real_t xdot[6], int given,
                           real_t twist[6])
{
    const real_t *h = pose->factors.h;
    real_t w[3];
    real_t v[3];    /* v_o4, then v at o6 */
    real_t turn[3]; /* the angular velocity that moves o6 about o4 */
    int r;
    if (given == LSVD_TWIST_GIVEN_ANGULAR) {
        vec3_copy(&xdot[3], w);
    } else {
        angular_velocity(robot, &pose->factors, qdot, w);
    }
    if (given == LSVD_TWIST_GIVEN_WRIST_CENTRE) {
        /* v_o4 = v - w_x x h with xdot's w_x: v = v + (w - w_x) x h */
        vec3_copy(xdot, v);
        vec3_sub(w, &xdot[3], turn);
    } else {
        wrist_velocity(robot, pose, qdot, v);
        vec3_copy(w, turn);
    }
    /* v at o6 = v_o4 + w x h (eq. 3 read the other way) */
    vec3_cross_add(turn, h, v);
    for (r = 0; r < 3; ++r) {
        twist[r] = v[r];
        twist[r + 3] = w[r];
    }
}

void lsvd_pose_twist(const lsvd_robot *robot, const lsvd_pose *pose, const real_t qdot[LSVD_JOINTS],
                     real_t twist[6])
{
    lsvd_pose_twist_given(robot, pose, qdot, NULL, LSVD_TWIST_GIVEN_NONE, twist);
}

/* The arm joints' angular velocities w_j and their shares a_j of the wrist centre's velocity
 * (wrist_velocity's terms, joint by joint) */
static void arm_shares(const lsvd_robot *robot, const lsvd_pose *pose,
                       const real_t qdot[LSVD_JOINTS], real_t w[3][3], real_t a[3][3])
{
    const lsvd_factors *f = &pose->factors;
    const lsvd_arm_plane *pl = &pose->plane;
    int j;
    for (j = 0; j < 3; ++j) {
        w[j][0] = w[j][1] = w[j][2] = LSVD_R(0.0);
        a[j][2] = LSVD_R(0.0);
    }
    w[0][2] = qdot[0];
    a[0][0] = -pl->ry * qdot[0];
    a[0][1] = pl->rx * qdot[0];
    if (robot->structure == LSVD_PKS) {
        /* z1 = [c1 s1 0], z2 = fore_sign z1; z1 x (du u + dz z0) = [dz s1, -dz c1, du] */
        const real_t q3 = robot->fore_sign > 0 ? qdot[2] : -qdot[2];
        w[1][0] = f->c1 * qdot[1];
        w[1][1] = f->s1 * qdot[1];
        w[2][0] = f->c1 * q3;
        w[2][1] = f->s1 * q3;
        a[1][0] = pl->dz * f->s1 * qdot[1];
        a[1][1] = -pl->dz * f->c1 * qdot[1];
        a[1][2] = pl->du * qdot[1];
        a[2][0] = pl->fz * f->s1 * q3;
        a[2][1] = -pl->fz * f->c1 * q3;
        a[2][2] = pl->fu * q3;
    } else {
        /* SCARA: joint 2 about z0 through o1, joint 3 sliding along lift_sign z0 */
        w[1][2] = qdot[1];
        a[1][0] = -pl->fz * qdot[1];
        a[1][1] = pl->fu * qdot[1];
        a[2][0] = LSVD_R(0.0);
        a[2][1] = LSVD_R(0.0);
        a[2][2] = robot->lift_sign > 0 ? qdot[2] : -qdot[2];
    }
}

void lsvd_pose_jdot_qdot(const lsvd_robot *robot, const lsvd_pose *pose,
                         const real_t qdot[LSVD_JOINTS], real_t out[6])
{
    const lsvd_factors *f = &pose->factors;
    const real_t *wrist_axis[3] = {f->z3, f->z4, f->z5};
    real_t w[6][3];  /* w_j = z_j qdot_j */
    real_t a[3][3];  /* the arm joints' shares of the wrist centre's velocity */
    real_t omega[3]; /* omega_{j-1}, then omega_j */
    real_t sum[3];
    real_t turn[3];
    int j;
    int r;
    arm_shares(robot, pose, qdot, w, a);
    for (j = 3; j < 6; ++j) {
        for (r = 0; r < 3; ++r) {
            w[j][r] = wrist_axis[j - 3][r] * qdot[j];
        }
    }
    /* joint 0: omega_{-1} = 0, so alpha gets nothing and o4's term is w_0 x a_0 */
    vec3_cross(w[0], a[0], out);
    vec3_copy(w[0], omega);
    out[3] = out[4] = out[5] = LSVD_R(0.0);
    for (j = 1; j < 6; ++j) {
        vec3_cross_add(omega, w[j], &out[3]); /* alpha += omega_{j-1} x w_j */
        if (j < 3) {
            /* the wrist centre: (omega_{j-1} + omega_j) x a_j (the wrist joints' a_j = 0) */
            for (r = 0; r < 3; ++r) {
                sum[r] = omega[r] + omega[r] + w[j][r];
            }
            vec3_cross_add(sum, a[j], out);
        }
        for (r = 0; r < 3; ++r) {
            omega[r] = omega[r] + w[j][r];
        }
    }
    /* the tool point, fixed in link 6 at h from o4: + alpha x h + omega x (omega x h) */
    vec3_cross(omega, f->h, turn);
    vec3_cross_add(&out[3], f->h, out);
    vec3_cross_add(omega, turn, out);
}

/* ---- constants, once per robot ---- */

/* R = the rotation by angle about the frame's axis 0, 1 or 2 (x, y, z) */
LSVD_COLD static void axis_rotation(int axis, real_t angle, real_t R[3][3])
{
    const int a = (axis + 1) % 3;
    const int b = (axis + 2) % 3;
    memset(R, 0, 9 * sizeof R[0][0]);
    R[axis][axis] = LSVD_R(1.0);
    R[a][a] = lsvd_cos(angle);
    R[a][b] = -lsvd_sin(angle);
    R[b][a] = lsvd_sin(angle);
    R[b][b] = R[a][a];
}

/* out = A B (out may alias neither) */
LSVD_COLD static void product(real_t A[3][3], real_t B[3][3], real_t out[3][3])
{
    int r;
    int c;
    for (r = 0; r < 3; ++r) {
        for (c = 0; c < 3; ++c) {
            out[r][c] = A[r][0] * B[0][c] + A[r][1] * B[1][c] + A[r][2] * B[2][c];
        }
    }
}

/* M->m as a signed permutation when every entry is 0 or +-1 to tol (a rotation: at most one
 * +-1 in a column) */
LSVD_COLD static void classify(lsvd_constant_rotation *M, real_t tol)
{
    int i;
    int j;
    M->is_permutation = true;
    for (j = 0; j < 3; ++j) {
        int found = -1;
        for (i = 0; i < 3; ++i) {
            const real_t a = lsvd_fabs(M->m[i][j]);
            if (lsvd_fabs(a - LSVD_R(1.0)) <= tol) {
                found = i;
            } else if (a > tol) {
                M->is_permutation = false;
            }
        }
        if (found < 0) {
            M->is_permutation = false;
        } else {
            M->perm[j] = (uint8_t)found;
            M->negate[j] = M->m[found][j] < LSVD_R(0.0);
        }
    }
}

LSVD_COLD static real_t larger(real_t a, real_t b)
{
    return a > b ? a : b;
}

/* How far the structure is from exact (the checks of lsvd_robot_finish() allow 1e-4): the
 * largest deviation of a direction, and of a wrist axis from the wrist centre over scale. */
LSVD_COLD static real_t structure_deviation(const lsvd_robot *robot, real_t scale)
{
    const real_t(*z)[3] = robot->axis;
    const real_t sign = robot->fore_sign > 0 ? LSVD_R(1.0) : LSVD_R(-1.0);
    real_t dev = larger(lsvd_fabs(z[0][0]), lsvd_fabs(z[0][1]));
    int i;
    int k;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        dev = larger(dev, lsvd_fabs(vec3_dot(z[i], z[i]) - LSVD_R(1.0)));
    }
    if (robot->structure == LSVD_PKS) {
        dev = larger(dev, lsvd_fabs(z[1][2]));
        for (k = 0; k < 3; ++k) {
            dev = larger(dev, lsvd_fabs(z[2][k] - sign * z[1][k]));
        }
    } else {
        for (i = 1; i < 3; ++i) {
            dev = larger(dev, larger(lsvd_fabs(z[i][0]), lsvd_fabs(z[i][1])));
        }
    }
    dev = larger(dev, lsvd_fabs(vec3_dot(z[3], z[4])));
    dev = larger(dev, lsvd_fabs(vec3_dot(z[4], z[5])));
    for (i = 3; i < LSVD_JOINTS; ++i) {
        dev =
            larger(dev, vec3_distance_to_line(robot->wrist_centre, robot->point[i], z[i]) / scale);
    }
    return dev;
}

LSVD_COLD void lsvd_pose_prepare(lsvd_robot *robot)
{
    lsvd_structure_constants *k = &robot->structured;
    const real_t tol = EXACT_ULPS * LSVD_EPSILON;
    const real_t *o4 = robot->wrist_centre;
    real_t W[3][3];   /* the home wrist frame: columns z3, z4, z3 x z4 */
    real_t WT[3][3];  /* its transpose */
    real_t arm[3][3]; /* the arm's constant turn back to q = 0 */
    real_t tmp[3][3];
    real_t Ry[3][3];
    real_t x3x4[3];
    real_t d[3];
    real_t scale;
    real_t fore_angle;
    int r;
    int c;
    memset(k, 0, sizeof *k);
    k->base[0] = robot->point[0][0];
    k->base[1] = robot->point[0][1];
    if (robot->structure == LSVD_PKS) {
        const real_t *e1 = robot->axis[1];
        const real_t u[3] = {-e1[1], e1[0], LSVD_R(0.0)}; /* z0 x z1 */
        real_t P[3][2]; /* joints 2, 3 and the wrist centre in the plane (u, z) */
        const real_t *pts[3] = {robot->point[1], robot->point[2], o4};
        for (r = 0; r < 3; ++r) {
            P[r][0] = u[0] * (pts[r][0] - k->base[0]) + u[1] * (pts[r][1] - k->base[1]);
            P[r][1] = pts[r][2];
        }
        k->q1_offset = lsvd_atan2(e1[1], e1[0]);
        k->shoulder_u = P[0][0];
        k->shoulder_z = P[0][1];
        k->upper_offset = lsvd_atan2(P[1][1] - P[0][1], P[1][0] - P[0][0]);
        fore_angle = lsvd_atan2(P[2][1] - P[1][1], P[2][0] - P[1][0]);
        k->lateral = e1[0] * (o4[0] - k->base[0]) + e1[1] * (o4[1] - k->base[1]);
        k->has_lateral = k->lateral != LSVD_R(0.0);
        /* the arm's constant turn back to q = 0: Rx(-fore_angle) Rz(-q1_offset) */
        axis_rotation(0, -fore_angle, Ry); /* (Ry as scratch here) */
        axis_rotation(2, -k->q1_offset, tmp);
        product(Ry, tmp, arm);
    } else {
        const real_t *o1 = robot->point[1];
        k->shoulder_z = o4[2];
        k->upper_offset = lsvd_atan2(o1[1] - k->base[1], o1[0] - k->base[0]);
        fore_angle = lsvd_atan2(o4[1] - o1[1], o4[0] - o1[0]);
        /* Rz(-fore_angle) */
        axis_rotation(2, -fore_angle, arm);
    }
    k->elbow_offset = fore_angle - k->upper_offset;
    k->wrist_offset = lsvd_atan2(robot->wrist_cos_b, robot->wrist_cos_a);
    k->upper = LSVD_R(1.0) / robot->inv_upper;
    k->fore = LSVD_R(1.0) / robot->inv_fore;

    vec3_cross(robot->axis[3], robot->axis[4], x3x4);
    for (r = 0; r < 3; ++r) {
        W[r][0] = robot->axis[3][r];
        W[r][1] = robot->axis[4][r];
        W[r][2] = x3x4[r];
        for (c = 0; c < 3; ++c) {
            WT[c][r] = W[r][c];
        }
    }
    /* C = (the arm's turn back) W; when that is no permutation but W turned back by q1's offset
     * alone is, the arm turns by b - fore_angle instead (an elbow offset such as the PUMA's) */
    k->fore_cos = lsvd_cos(fore_angle);
    k->fore_sin = lsvd_sin(fore_angle);
    product(arm, W, k->arm_to_wrist.m);
    classify(&k->arm_to_wrist, tol);
    if (!k->arm_to_wrist.is_permutation) {
        lsvd_constant_rotation turned;
        axis_rotation(2, robot->structure == LSVD_PKS ? -k->q1_offset : LSVD_R(0.0), arm);
        product(arm, W, turned.m);
        classify(&turned, tol);
        if (turned.is_permutation) {
            k->arm_to_wrist = turned;
            k->turn_back = true;
        }
    }
    /* K = Ry(gamma) W^T tool, and the tool point in the same frame */
    axis_rotation(1, k->wrist_offset, Ry);
    product(Ry, WT, tmp);
    product(tmp, robot->tool_rotation, k->wrist_to_tool.m);
    vec3_sub(robot->tool_position, o4, d);
    for (r = 0; r < 3; ++r) {
        k->tool_offset[r] = tmp[r][0] * d[0] + tmp[r][1] * d[1] + tmp[r][2] * d[2];
    }
    scale = LSVD_R(1.0) + vec3_distance(robot->tool_position, o4);
    k->tool_axis = -1;
    for (r = 0; r < 3; ++r) {
        if (lsvd_fabs(k->tool_offset[(r + 1) % 3]) <= tol * scale &&
            lsvd_fabs(k->tool_offset[(r + 2) % 3]) <= tol * scale) {
            k->tool_axis = (int8_t)r;
        }
    }
    classify(&k->wrist_to_tool, tol);
    scale = scale + k->upper + k->fore + lsvd_fabs(k->lateral);
    k->exact = structure_deviation(robot, scale) <= tol;
}
