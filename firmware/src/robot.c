/* robot.c: robot models, the structure checks and the presets. See lsvd/robot.h. */
#include "lsvd/robot.h"

#include <stddef.h>
#include <string.h>

#include "lsvd/pose.h"
#include "vec3.h"
#include "cold.h"

#define DIRECTION_TOL LSVD_R(1e-4) /* unit length, perpendicular, parallel */
#define POINT_TOL     LSVD_R(1e-5) /* metres: axes meeting, link lengths */
#define PI_R          LSVD_R(3.14159265358979323846)

LSVD_COLD static void set3(real_t v[3], real_t x, real_t y, real_t z)
{
    v[0] = x;
    v[1] = y;
    v[2] = z;
}

LSVD_COLD static bool is_vertical(const real_t v[3], real_t sign)
{
    return lsvd_fabs(v[2] - sign) < DIRECTION_TOL;
}

/* The spherical wrist: axes 4, 5, 6 meet in o4 with 4 perp. 5 perp. 6. */
LSVD_COLD static int finish_wrist(lsvd_robot *robot)
{
    const real_t *u = robot->axis[3];
    const real_t *v = robot->axis[4];
    real_t w0[3];
    real_t on4[3];
    real_t on5[3];
    real_t uv;
    real_t d;
    real_t e;
    real_t denom;
    real_t s;
    real_t t;
    real_t v_x_w[3];
    int k;
    if ((robot->prismatic & 0x38u) != 0u) {
        return LSVD_ERR_PRISMATIC;
    }
    if (lsvd_fabs(vec3_dot(robot->axis[3], robot->axis[4])) > DIRECTION_TOL ||
        lsvd_fabs(vec3_dot(robot->axis[4], robot->axis[5])) > DIRECTION_TOL) {
        return LSVD_ERR_WRIST_ORTHO;
    }
    /* closest points of the lines of axes 4 and 5 (not parallel: they are perpendicular) */
    vec3_sub(robot->point[3], robot->point[4], w0);
    uv = vec3_dot(u, v);
    d = vec3_dot(u, w0);
    e = vec3_dot(v, w0);
    denom = LSVD_R(1.0) - uv * uv;
    s = (uv * e - d) / denom;
    t = (e - uv * d) / denom;
    for (k = 0; k < 3; ++k) {
        on4[k] = robot->point[3][k] + s * u[k];
        on5[k] = robot->point[4][k] + t * v[k];
    }
    vec3_sub(on4, on5, w0);
    if (lsvd_sqrt(vec3_dot(w0, w0)) > POINT_TOL) {
        return LSVD_ERR_WRIST_POINT;
    }
    for (k = 0; k < 3; ++k) {
        robot->wrist_centre[k] = on4[k];
    }
    if (vec3_distance_to_line(robot->wrist_centre, robot->point[5], robot->axis[5]) > POINT_TOL) {
        return LSVD_ERR_WRIST_POINT;
    }
    /* z3 . z5 as a function of q5 (the wrist cosine c5 of paper 2.3) */
    robot->wrist_cos_a = vec3_dot(robot->axis[3], robot->axis[5]);
    vec3_cross(robot->axis[4], robot->axis[5], v_x_w);
    robot->wrist_cos_b = vec3_dot(robot->axis[3], v_x_w);
    return LSVD_OK;
}

LSVD_COLD static int finish_arm_plane(lsvd_robot *robot, real_t upper, real_t fore)
{
    if (!(upper > POINT_TOL) || !(fore > POINT_TOL)) {
        return LSVD_ERR_LINK_LENGTH;
    }
    robot->inv_upper = LSVD_R(1.0) / upper;
    robot->inv_fore = LSVD_R(1.0) / fore;
    robot->neg_inv_fore = -robot->inv_fore;
    return LSVD_OK;
}

LSVD_COLD static int finish_pks(lsvd_robot *robot)
{
    real_t link[3];
    real_t upper;
    real_t fore;
    real_t along;
    if ((robot->prismatic & 0x07u) != 0u) {
        return LSVD_ERR_PRISMATIC;
    }
    if (lsvd_fabs(vec3_dot(robot->axis[0], robot->axis[1])) > DIRECTION_TOL) {
        return LSVD_ERR_SHOULDER;
    }
    along = vec3_dot(robot->axis[1], robot->axis[2]);
    if (LSVD_R(1.0) - lsvd_fabs(along) > DIRECTION_TOL) {
        return LSVD_ERR_ELBOW_PARALLEL;
    }
    robot->fore_sign = along > LSVD_R(0.0) ? 1 : -1;
    robot->lift_sign = 1;
    vec3_sub(robot->point[2], robot->point[1], link);
    upper = vec3_length_across(link, robot->axis[1]);
    vec3_sub(robot->wrist_centre, robot->point[2], link);
    fore = vec3_length_across(link, robot->axis[1]);
    vec3_sub(robot->wrist_centre, robot->point[0], link);
    robot->lateral_offset = vec3_dot(robot->axis[1], link);
    robot->has_lateral_offset = lsvd_fabs(robot->lateral_offset) > POINT_TOL;
    if (!robot->has_lateral_offset) {
        robot->lateral_offset = LSVD_R(0.0);
    }
    return finish_arm_plane(robot, upper, fore);
}

LSVD_COLD static int finish_scara(lsvd_robot *robot)
{
    real_t link[3];
    real_t upper;
    real_t fore;
    if ((robot->prismatic & 0x07u) != 0x04u) {
        return LSVD_ERR_PRISMATIC;
    }
    if (!is_vertical(robot->axis[1], LSVD_R(1.0))) {
        return LSVD_ERR_SCARA_AXES;
    }
    if (is_vertical(robot->axis[2], LSVD_R(1.0))) {
        robot->lift_sign = 1;
    } else if (is_vertical(robot->axis[2], LSVD_R(-1.0))) {
        robot->lift_sign = -1;
    } else {
        return LSVD_ERR_SCARA_AXES;
    }
    robot->fore_sign = 1;
    robot->lateral_offset = LSVD_R(0.0);
    robot->has_lateral_offset = false;
    vec3_sub(robot->point[1], robot->point[0], link);
    upper = vec3_length_across(link, robot->axis[0]);
    vec3_sub(robot->wrist_centre, robot->point[1], link);
    fore = vec3_length_across(link, robot->axis[0]);
    return finish_arm_plane(robot, upper, fore);
}

/* A sphere that holds every reachable tool point: centred on joint 1's axis at the height of
 * joint 2 (SCARA: of the quill's middle), radius upper + fore + |o6 - o4| (+ the lateral and
 * the shoulder offsets, + half the quill's stroke). A bound for rejecting targets, not the
 * exact workspace. */
LSVD_COLD static void finish_reach(lsvd_robot *robot)
{
    const real_t tool = vec3_distance(robot->tool_position, robot->wrist_centre);
    int k;
    for (k = 0; k < 3; ++k) {
        robot->reach_centre[k] = robot->point[0][k];
    }
    if (robot->structure == LSVD_PKS) {
        /* joint 2's axis is |shoulder| from joint 1's across z1 (the forward shoulder offset) */
        const real_t *z1 = robot->axis[1];
        const real_t shoulder = -z1[1] * (robot->point[1][0] - robot->point[0][0]) +
                                z1[0] * (robot->point[1][1] - robot->point[0][1]);
        robot->reach_centre[2] = robot->point[1][2];
        robot->reach_radius = LSVD_R(1.0) / robot->inv_upper + LSVD_R(1.0) / robot->inv_fore +
                              tool + lsvd_fabs(robot->lateral_offset) + lsvd_fabs(shoulder);
    } else {
        const real_t stroke = robot->q_max[2] - robot->q_min[2];
        robot->reach_centre[2] =
            robot->wrist_centre[2] + LSVD_R(0.5) * (robot->q_max[2] + robot->q_min[2]);
        robot->reach_radius = LSVD_R(1.0) / robot->inv_upper + LSVD_R(1.0) / robot->inv_fore +
                              tool + LSVD_R(0.5) * stroke;
    }
}

/* R (row-major 3x3) is a rotation: (R^T R)_ij within LSVD_MOUNT_TOL of the identity's, and
 * det R = (c0 x c1) . c2 > 0 (not a reflection). */
LSVD_COLD static bool is_rotation(const real_t R[9])
{
    real_t col[3][3];
    real_t c01[3];
    int i;
    int j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            col[j][i] = R[3 * i + j];
        }
    }
    for (i = 0; i < 3; ++i) {
        for (j = i; j < 3; ++j) {
            const real_t want = i == j ? LSVD_R(1.0) : LSVD_R(0.0);
            if (!(lsvd_fabs(vec3_dot(col[i], col[j]) - want) <= LSVD_MOUNT_TOL)) {
                return false;
            }
        }
    }
    vec3_cross(col[0], col[1], c01);
    return vec3_dot(c01, col[2]) > LSVD_R(0.0);
}

/* mount_turn: the mount rotation as a signed permutation when it is one exactly (every entry
 * 0 or +-1: the floor, the ceiling, a wall, a joint 1 along -z), so that the conversions move
 * and negate components instead of multiplying (kinematics.c); 0 in every slot otherwise. */
LSVD_COLD static void finish_mount_turn(lsvd_robot *robot)
{
    int i;
    int j;
    bool permutation = true;
    for (j = 0; j < 3; ++j) {
        robot->mount_turn[j] = 0;
        for (i = 0; i < 3; ++i) {
            const real_t m = robot->mount_rotation[i][j];
            if (m == LSVD_R(1.0) || m == LSVD_R(-1.0)) {
                robot->mount_turn[j] = (int8_t)(m > LSVD_R(0.0) ? i + 1 : -(i + 1));
            } else if (m != LSVD_R(0.0)) {
                permutation = false;
            }
        }
    }
    for (j = 0; !permutation && j < 3; ++j) {
        robot->mount_turn[j] = 0;
    }
}

/* The mount's rule (robot.h): all zero is the identity; finite; a rotation; mounted unless it is
 * exactly the identity. */
LSVD_COLD static int finish_mount(lsvd_robot *robot)
{
    real_t M[9];
    bool zero = true;
    bool identity = true;
    int i;
    for (i = 0; i < 9; ++i) {
        M[i] = robot->mount_rotation[i / 3][i % 3];
        zero = zero && M[i] == LSVD_R(0.0);
    }
    for (i = 0; zero && i < 9; ++i) {
        M[i] = i % 4 == 0 ? LSVD_R(1.0) : LSVD_R(0.0);
        robot->mount_rotation[i / 3][i % 3] = M[i];
    }
    if (!all_finite(M, 9) || !all_finite(robot->mount_position, 3)) {
        return LSVD_ERR_ARGUMENT;
    }
    if (!is_rotation(M)) {
        return LSVD_ERR_MOUNT;
    }
    for (i = 0; i < 9; ++i) {
        identity = identity && M[i] == (i % 4 == 0 ? LSVD_R(1.0) : LSVD_R(0.0));
    }
    for (i = 0; i < 3; ++i) {
        identity = identity && robot->mount_position[i] == LSVD_R(0.0);
    }
    robot->mounted = !identity;
    finish_mount_turn(robot);
    return LSVD_OK;
}

LSVD_COLD int lsvd_robot_finish(lsvd_robot *robot)
{
    int i;
    int rc;
    if (robot == NULL || (robot->structure != LSVD_PKS && robot->structure != LSVD_SCARA)) {
        return LSVD_ERR_ARGUMENT;
    }
    for (i = 0; i < LSVD_JOINTS; ++i) {
        if (!all_finite(robot->axis[i], 3) || !all_finite(robot->point[i], 3)) {
            return LSVD_ERR_ARGUMENT;
        }
        if (lsvd_fabs(vec3_dot(robot->axis[i], robot->axis[i]) - LSVD_R(1.0)) > DIRECTION_TOL) {
            return LSVD_ERR_AXIS;
        }
        if (!lsvd_isfinite(robot->q_min[i]) || !lsvd_isfinite(robot->q_max[i]) ||
            !(robot->q_min[i] <= robot->q_max[i]) || !lsvd_isfinite(robot->qdot_max[i]) ||
            !(robot->qdot_max[i] > LSVD_R(0.0)) || !lsvd_isfinite(robot->qddot_max[i]) ||
            !(robot->qddot_max[i] > LSVD_R(0.0)) || !lsvd_isfinite(robot->qdddot_max[i]) ||
            !(robot->qdddot_max[i] > LSVD_R(0.0))) {
            return LSVD_ERR_LIMITS;
        }
    }
    if (!all_finite(robot->tool_position, 3)) {
        return LSVD_ERR_ARGUMENT;
    }
    rc = finish_mount(robot);
    if (rc != LSVD_OK) {
        return rc;
    }
    if (!is_vertical(robot->axis[0], LSVD_R(1.0))) {
        return LSVD_ERR_BASE_AXIS;
    }
    rc = finish_wrist(robot);
    if (rc != LSVD_OK) {
        return rc;
    }
    rc = robot->structure == LSVD_PKS ? finish_pks(robot) : finish_scara(robot);
    if (rc == LSVD_OK) {
        finish_reach(robot);
        lsvd_pose_prepare(robot);
    }
    return rc;
}

LSVD_COLD static void default_limits(lsvd_robot *robot)
{
    int i;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        robot->q_min[i] = -PI_R;
        robot->q_max[i] = PI_R;
        robot->qdot_max[i] = LSVD_R(5.0);
        robot->qddot_max[i] = LSVD_R(5.0) / LSVD_JOINT_ACCEL_TIME;
        robot->qdddot_max[i] = robot->qddot_max[i] / LSVD_JOINT_JERK_TIME;
    }
}

LSVD_COLD static bool positive_finite(real_t x)
{
    return lsvd_isfinite(x) && x > LSVD_R(0.0);
}

/* out = R v for a row-major 3x3 R (out may be v) */
LSVD_COLD static void rotate_in(const real_t R[9], real_t v[3])
{
    const real_t x = v[0];
    const real_t y = v[1];
    const real_t z = v[2];
    int i;
    for (i = 0; i < 3; ++i) {
        v[i] = R[3 * i] * x + R[3 * i + 1] * y + R[3 * i + 2] * z;
    }
}

/* B (row-major): the rotation that takes the unit vector a to +z (robot.h,
 * lsvd_robot_from_joints()). With b = a, or b = Rx(pi) a = [a_x, -a_y, -a_z] when a_z < 0, so
 * that b_z >= 0: the shortest turn S about b x z takes b to z, S = I + [k]x + [k]x^2 / (1 + b_z)
 * with k = b x z; B = S, or S Rx(pi) (its last two columns negated). */
LSVD_COLD static void rotation_to_z(const real_t a[3], real_t B[9])
{
    const bool flip = a[2] < LSVD_R(0.0);
    const real_t bx = a[0];
    const real_t by = flip ? -a[1] : a[1];
    const real_t bz = flip ? -a[2] : a[2];
    const real_t k = LSVD_R(1.0) / (LSVD_R(1.0) + bz);
    const real_t sign = flip ? LSVD_R(-1.0) : LSVD_R(1.0);
    B[0] = LSVD_R(1.0) - bx * bx * k;
    B[1] = -(bx * by * k) * sign;
    B[2] = -bx * sign;
    B[3] = -(bx * by * k);
    B[4] = (LSVD_R(1.0) - by * by * k) * sign;
    B[5] = -by * sign;
    B[6] = bx;
    B[7] = by * sign;
    B[8] = bz * sign;
}

/* A robot filled in its base frame, re-expressed in frame 0 (B above; nothing turns when joint
 * 1's axis is exactly +z, or not a unit vector, which lsvd_robot_finish() then refuses), its
 * mount set to M B^T and t: world <- frame 0 = (world <- base)(base <- frame 0). M NULL: the
 * identity; t NULL: zero. */
LSVD_COLD static void base_to_frame0(lsvd_robot *robot, const real_t M[9], const real_t t[3])
{
    static const real_t identity[9] = {LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0),
                                       LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.0),
                                       LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0)};
    const real_t *a = robot->axis[0];
    const real_t *m = M != NULL ? M : identity;
    real_t B[9];
    int i;
    int j;
    for (i = 0; i < 9; ++i) {
        B[i] = identity[i];
    }
    if (!(a[0] == LSVD_R(0.0) && a[1] == LSVD_R(0.0) && a[2] == LSVD_R(1.0)) &&
        lsvd_fabs(vec3_dot(a, a) - LSVD_R(1.0)) <= DIRECTION_TOL) {
        rotation_to_z(a, B);
        for (i = 0; i < LSVD_JOINTS; ++i) {
            rotate_in(B, robot->axis[i]);
            rotate_in(B, robot->point[i]);
        }
        rotate_in(B, robot->tool_position);
        for (j = 0; j < 3; ++j) {
            real_t column[3];
            for (i = 0; i < 3; ++i) {
                column[i] = robot->tool_rotation[i][j];
            }
            rotate_in(B, column);
            for (i = 0; i < 3; ++i) {
                robot->tool_rotation[i][j] = column[i];
            }
        }
    }
    /* M B^T: entry (i, j) is row i of M . row j of B */
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            robot->mount_rotation[i][j] =
                m[3 * i] * B[3 * j] + m[3 * i + 1] * B[3 * j + 1] + m[3 * i + 2] * B[3 * j + 2];
        }
        robot->mount_position[i] = t != NULL ? t[i] : LSVD_R(0.0);
    }
}

LSVD_COLD int lsvd_robot_from_joints(lsvd_robot *robot, lsvd_structure structure, uint8_t prismatic,
                                     const real_t axis[3 * LSVD_JOINTS],
                                     const real_t point[3 * LSVD_JOINTS],
                                     const real_t tool_rotation[9], const real_t tool_position[3],
                                     const real_t mount_rotation[9], const real_t mount_position[3])
{
    real_t length[LSVD_JOINTS];
    int i;
    int k;
    if (robot == NULL || axis == NULL || point == NULL || tool_rotation == NULL ||
        tool_position == NULL || (structure != LSVD_PKS && structure != LSVD_SCARA) ||
        !all_finite(axis, 3 * LSVD_JOINTS) || !all_finite(point, 3 * LSVD_JOINTS) ||
        !all_finite(tool_rotation, 9) || !all_finite(tool_position, 3) ||
        (mount_rotation != NULL && !all_finite(mount_rotation, 9)) ||
        (mount_position != NULL && !all_finite(mount_position, 3))) {
        return LSVD_ERR_ARGUMENT;
    }
    if (mount_rotation != NULL && !is_rotation(mount_rotation)) {
        return LSVD_ERR_MOUNT;
    }
    for (i = 0; i < LSVD_JOINTS; ++i) {
        length[i] = lsvd_sqrt(vec3_dot(&axis[3 * i], &axis[3 * i]));
        if (!(length[i] > LSVD_R(1e-6))) {
            return LSVD_ERR_AXIS;
        }
    }
    memset(robot, 0, sizeof *robot);
    robot->structure = structure;
    robot->prismatic = prismatic;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        for (k = 0; k < 3; ++k) {
            robot->axis[i][k] = axis[3 * i + k] / length[i];
            robot->point[i][k] = point[3 * i + k];
        }
    }
    for (i = 0; i < 3; ++i) {
        for (k = 0; k < 3; ++k) {
            robot->tool_rotation[i][k] = tool_rotation[3 * i + k];
        }
        robot->tool_position[i] = tool_position[i];
    }
    base_to_frame0(robot, mount_rotation, mount_position);
    default_limits(robot);
    return lsvd_robot_finish(robot);
}

LSVD_COLD int lsvd_robot_mount(lsvd_robot *robot, const real_t rotation[9],
                               const real_t position[3])
{
    real_t M[3][3];
    real_t t[3];
    int i;
    int j;
    int rc;
    if (robot == NULL || rotation == NULL || position == NULL || !all_finite(rotation, 9) ||
        !all_finite(position, 3)) {
        return LSVD_ERR_ARGUMENT;
    }
    if (!is_rotation(rotation)) {
        return LSVD_ERR_MOUNT;
    }
    rc = finish_mount(robot); /* the mount so far, an all-zero one the identity */
    if (rc != LSVD_OK) {
        return rc;
    }
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            M[i][j] = rotation[3 * i] * robot->mount_rotation[0][j] +
                      rotation[3 * i + 1] * robot->mount_rotation[1][j] +
                      rotation[3 * i + 2] * robot->mount_rotation[2][j];
        }
        t[i] = rotation[3 * i] * robot->mount_position[0] +
               rotation[3 * i + 1] * robot->mount_position[1] +
               rotation[3 * i + 2] * robot->mount_position[2] + position[i];
    }
    memcpy(robot->mount_rotation, M, sizeof M);
    memcpy(robot->mount_position, t, sizeof t);
    return lsvd_robot_finish(robot);
}

LSVD_COLD int lsvd_robot_pks(lsvd_robot *robot, real_t l1, real_t l2, real_t l3bar, real_t l5)
{
    if (robot == NULL || !lsvd_isfinite(l1) || !positive_finite(l2) || !positive_finite(l3bar) ||
        !lsvd_isfinite(l5) || l5 < LSVD_R(0.0)) {
        return LSVD_ERR_ARGUMENT;
    }
    memset(robot, 0, sizeof *robot);
    robot->structure = LSVD_PKS;
    /* docs/paper.md, frame conventions at q = 0: the arm horizontal along +y, z1 = z2 = +x, z3 = z5 = +y, z4 = +x */
    set3(robot->axis[0], LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0));
    set3(robot->axis[1], LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0));
    set3(robot->axis[2], LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0));
    set3(robot->axis[3], LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.0));
    set3(robot->axis[4], LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0));
    set3(robot->axis[5], LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.0));
    set3(robot->point[0], LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0));
    set3(robot->point[1], LSVD_R(0.0), LSVD_R(0.0), l1);
    set3(robot->point[2], LSVD_R(0.0), l2, l1);
    set3(robot->point[3], LSVD_R(0.0), l2 + l3bar, l1);
    set3(robot->point[4], LSVD_R(0.0), l2 + l3bar, l1);
    set3(robot->point[5], LSVD_R(0.0), l2 + l3bar, l1);
    /* tool: z6 = z5, x6 = z4, y6 = z6 x x6 */
    set3(robot->tool_position, LSVD_R(0.0), l2 + l3bar + l5, l1);
    robot->tool_rotation[0][0] = LSVD_R(1.0);  /* x6 = +x */
    robot->tool_rotation[2][1] = LSVD_R(-1.0); /* y6 = -z */
    robot->tool_rotation[1][2] = LSVD_R(1.0);  /* z6 = +y */
    default_limits(robot);
    return lsvd_robot_finish(robot);
}

LSVD_COLD int lsvd_robot_scara(lsvd_robot *robot, real_t d1, real_t l1, real_t l2, real_t l5)
{
    if (robot == NULL || !lsvd_isfinite(d1) || !positive_finite(l1) || !positive_finite(l2) ||
        !lsvd_isfinite(l5) || l5 < LSVD_R(0.0)) {
        return LSVD_ERR_ARGUMENT;
    }
    memset(robot, 0, sizeof *robot);
    robot->structure = LSVD_SCARA;
    robot->prismatic = 0x04u;
    /* q = 0: both links along +x, quill along +z, wrist roll and tool pointing down */
    set3(robot->axis[0], LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0));
    set3(robot->axis[1], LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0));
    set3(robot->axis[2], LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0));
    set3(robot->axis[3], LSVD_R(0.0), LSVD_R(0.0), LSVD_R(-1.0));
    set3(robot->axis[4], LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.0));
    set3(robot->axis[5], LSVD_R(0.0), LSVD_R(0.0), LSVD_R(-1.0));
    set3(robot->point[0], LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0));
    set3(robot->point[1], l1, LSVD_R(0.0), LSVD_R(0.0));
    set3(robot->point[2], l1 + l2, LSVD_R(0.0), d1);
    set3(robot->point[3], l1 + l2, LSVD_R(0.0), d1);
    set3(robot->point[4], l1 + l2, LSVD_R(0.0), d1);
    set3(robot->point[5], l1 + l2, LSVD_R(0.0), d1);
    set3(robot->tool_position, l1 + l2, LSVD_R(0.0), d1 - l5);
    robot->tool_rotation[0][0] = LSVD_R(1.0);  /* x6 = +x */
    robot->tool_rotation[1][1] = LSVD_R(-1.0); /* y6 = -y */
    robot->tool_rotation[2][2] = LSVD_R(-1.0); /* z6 = -z */
    default_limits(robot);
    return lsvd_robot_finish(robot);
}

/* out = A B for row-major 4x4 homogeneous transforms */
LSVD_COLD static void compose(const real_t A[16], const real_t B[16], real_t out[16])
{
    int r;
    int c;
    for (r = 0; r < 4; ++r) {
        for (c = 0; c < 4; ++c) {
            out[4 * r + c] = A[4 * r] * B[c] + A[4 * r + 1] * B[4 + c] + A[4 * r + 2] * B[8 + c] +
                             A[4 * r + 3] * B[12 + c];
        }
    }
}

LSVD_COLD static void identity4(real_t T[16])
{
    int i;
    for (i = 0; i < 16; ++i) {
        T[i] = (i % 5 == 0) ? LSVD_R(1.0) : LSVD_R(0.0);
    }
}

LSVD_COLD int lsvd_robot_from_dh(lsvd_robot *robot, const lsvd_dh_joint dh[LSVD_JOINTS],
                                 const real_t base[16], const real_t tool[16])
{
    real_t T[16];
    real_t next[16];
    real_t A[16];
    int i;
    int k;
    if (robot == NULL || dh == NULL || (base != NULL && !all_finite(base, 16)) ||
        (tool != NULL && !all_finite(tool, 16))) {
        return LSVD_ERR_ARGUMENT;
    }
    memset(robot, 0, sizeof *robot);
    if (base != NULL) {
        memcpy(T, base, sizeof T);
    } else {
        identity4(T);
    }
    for (i = 0; i < LSVD_JOINTS; ++i) {
        const real_t ct = lsvd_cos(dh[i].offset);
        const real_t st = lsvd_sin(dh[i].offset);
        const real_t ca = lsvd_cos(dh[i].alpha);
        const real_t sa = lsvd_sin(dh[i].alpha);
        if (!lsvd_isfinite(dh[i].d) || !lsvd_isfinite(dh[i].a) || !lsvd_isfinite(dh[i].alpha) ||
            !lsvd_isfinite(dh[i].offset)) {
            return LSVD_ERR_ARGUMENT;
        }
        /* joint i+1 turns about (or slides along) z of frame i, through its origin */
        for (k = 0; k < 3; ++k) {
            robot->axis[i][k] = T[4 * k + 2];
            robot->point[i][k] = T[4 * k + 3];
        }
        if (dh[i].prismatic) {
            robot->prismatic = (uint8_t)(robot->prismatic | (1u << i));
        }
        A[0] = ct;
        A[1] = -st * ca;
        A[2] = st * sa;
        A[3] = dh[i].a * ct;
        A[4] = st;
        A[5] = ct * ca;
        A[6] = -ct * sa;
        A[7] = dh[i].a * st;
        A[8] = LSVD_R(0.0);
        A[9] = sa;
        A[10] = ca;
        A[11] = dh[i].d;
        A[12] = A[13] = A[14] = LSVD_R(0.0);
        A[15] = LSVD_R(1.0);
        compose(T, A, next);
        memcpy(T, next, sizeof T);
    }
    if (tool != NULL) {
        compose(T, tool, next);
        memcpy(T, next, sizeof T);
    }
    for (k = 0; k < 3; ++k) {
        robot->tool_position[k] = T[4 * k + 3];
        robot->tool_rotation[k][0] = T[4 * k];
        robot->tool_rotation[k][1] = T[4 * k + 1];
        robot->tool_rotation[k][2] = T[4 * k + 2];
    }
    robot->structure = dh[2].prismatic ? LSVD_SCARA : LSVD_PKS;
    base_to_frame0(robot, NULL, NULL); /* the world frame is the base frame here */
    default_limits(robot);
    return lsvd_robot_finish(robot);
}

#define DEG(x) ((x) * LSVD_R(0.017453292519943295))

/* Table III of the paper (ABB IRb 2000 joint speed ranges), rad/s. */
static const real_t table_iii[LSVD_JOINTS] = {LSVD_R(2.01), LSVD_R(2.01), LSVD_R(2.01),
                                              LSVD_R(4.89), LSVD_R(5.24), LSVD_R(5.24)};

LSVD_COLD static void set_limits(lsvd_robot *robot, const real_t qmin[LSVD_JOINTS],
                                 const real_t qmax[LSVD_JOINTS], const real_t qdot[LSVD_JOINTS])
{
    int i;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        robot->q_min[i] = qmin[i];
        robot->q_max[i] = qmax[i];
        robot->qdot_max[i] = qdot[i];
        robot->qddot_max[i] = qdot[i] / LSVD_JOINT_ACCEL_TIME;
        robot->qdddot_max[i] = robot->qddot_max[i] / LSVD_JOINT_JERK_TIME;
    }
}

/* Position limits of the skeletons, chosen (the paper gives none): q3 excludes the elbow region
 * (the IRb-2000 restriction) and both skeletons keep the paper's start q0 = (0 120 -60 0 0 0) deg. */
static const real_t pks_qmin[LSVD_JOINTS] = {LSVD_R(-3.14159265), LSVD_R(-0.6981317),
                                             LSVD_R(-2.8448866),  LSVD_R(-3.49065850),
                                             LSVD_R(-2.0943951),  LSVD_R(-3.49065850)};
static const real_t pks_qmax[LSVD_JOINTS] = {LSVD_R(3.14159265), LSVD_R(3.3161256),
                                             LSVD_R(-0.2967060), LSVD_R(3.49065850),
                                             LSVD_R(2.0943951),  LSVD_R(3.49065850)};
/* The Zebra-0 is not elbow-restricted: q3 +-170 deg (chosen), so its path may cross the elbow
 * region, which the local inverse handles. */
static const real_t zebra_qmin[LSVD_JOINTS] = {LSVD_R(-3.14159265), LSVD_R(-0.6981317),
                                               LSVD_R(-2.9670597),  LSVD_R(-3.49065850),
                                               LSVD_R(-2.0943951),  LSVD_R(-3.49065850)};
static const real_t zebra_qmax[LSVD_JOINTS] = {LSVD_R(3.14159265), LSVD_R(3.3161256),
                                               LSVD_R(2.9670597),  LSVD_R(3.49065850),
                                               LSVD_R(2.0943951),  LSVD_R(3.49065850)};
/* SCARA, chosen (Cobra s600-like): links 0.325 / 0.275 m, 0.21 m quill stroke. */
static const real_t scara_qmin[LSVD_JOINTS] = {LSVD_R(-2.5307), LSVD_R(-2.6180), LSVD_R(-0.21),
                                               LSVD_R(-6.2832), LSVD_R(-2.0944), LSVD_R(-6.2832)};
static const real_t scara_qmax[LSVD_JOINTS] = {LSVD_R(2.5307), LSVD_R(2.6180), LSVD_R(0.0),
                                               LSVD_R(6.2832), LSVD_R(2.0944), LSVD_R(6.2832)};
static const real_t scara_qdot[LSVD_JOINTS] = {LSVD_R(6.73), LSVD_R(12.57), LSVD_R(1.1),
                                               LSVD_R(20.9), LSVD_R(5.24),  LSVD_R(5.24)};

/* The industrial 6R family, from standard DH tables (d, a, alpha; offsets 0); docs/algorithm.md. */
static const real_t puma560_dh[3][LSVD_JOINTS] = {
    {LSVD_R(0.67183), LSVD_R(0.0), LSVD_R(0.15005), LSVD_R(0.4318), LSVD_R(0.0), LSVD_R(0.0)},
    {LSVD_R(0.0), LSVD_R(0.4318), LSVD_R(0.0203), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)},
    {LSVD_R(90.0), LSVD_R(0.0), LSVD_R(-90.0), LSVD_R(90.0), LSVD_R(-90.0), LSVD_R(0.0)}};
static const real_t irb140_dh[3][LSVD_JOINTS] = {
    {LSVD_R(0.352), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.38), LSVD_R(0.0), LSVD_R(0.065)},
    {LSVD_R(0.07), LSVD_R(0.36), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)},
    {LSVD_R(-90.0), LSVD_R(0.0), LSVD_R(-90.0), LSVD_R(90.0), LSVD_R(-90.0), LSVD_R(0.0)}};
static const real_t kr5_dh[3][LSVD_JOINTS] = {
    {LSVD_R(0.4), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(-0.62), LSVD_R(0.0), LSVD_R(-0.115)},
    {LSVD_R(0.18), LSVD_R(0.6), LSVD_R(0.12), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)},
    {LSVD_R(-90.0), LSVD_R(0.0), LSVD_R(90.0), LSVD_R(-90.0), LSVD_R(90.0), LSVD_R(180.0)}};
/* PUMA 560 joint ranges (deg) in this DH convention: Wang & Chen (IEEE T-RA 7(4), 1991), as used
 * by P. Corke's Robotics Toolbox (mdl_puma560); speeds chosen (no source at hand). */
static const real_t puma560_qmin[LSVD_JOINTS] = {LSVD_R(-160.0), LSVD_R(-45.0),  LSVD_R(-225.0),
                                                 LSVD_R(-110.0), LSVD_R(-100.0), LSVD_R(-266.0)};
static const real_t puma560_qmax[LSVD_JOINTS] = {LSVD_R(160.0), LSVD_R(225.0), LSVD_R(45.0),
                                                 LSVD_R(170.0), LSVD_R(100.0), LSVD_R(266.0)};
static const real_t puma560_qdot[LSVD_JOINTS] = {LSVD_R(1.4), LSVD_R(1.3), LSVD_R(2.1),
                                                 LSVD_R(4.0), LSVD_R(4.2), LSVD_R(4.0)};
/* IRB 140 and KR 5: ranges and speeds chosen, of the order of the manufacturers' published
 * figures but not checked against a data sheet; the DH zero of joints 2 and 3 differs from the
 * controllers' zero, so joints 2 and 3 get +-180 deg. */
static const real_t irb140_qmin[LSVD_JOINTS] = {LSVD_R(-180.0), LSVD_R(-180.0), LSVD_R(-180.0),
                                                LSVD_R(-200.0), LSVD_R(-115.0), LSVD_R(-400.0)};
static const real_t irb140_qmax[LSVD_JOINTS] = {LSVD_R(180.0), LSVD_R(180.0), LSVD_R(180.0),
                                                LSVD_R(200.0), LSVD_R(115.0), LSVD_R(400.0)};
static const real_t irb140_qdot[LSVD_JOINTS] = {LSVD_R(3.49), LSVD_R(3.49), LSVD_R(4.54),
                                                LSVD_R(6.28), LSVD_R(6.28), LSVD_R(7.85)};
static const real_t kr5_qmin[LSVD_JOINTS] = {LSVD_R(-155.0), LSVD_R(-180.0), LSVD_R(-180.0),
                                             LSVD_R(-350.0), LSVD_R(-130.0), LSVD_R(-350.0)};
static const real_t kr5_qmax[LSVD_JOINTS] = {LSVD_R(155.0), LSVD_R(180.0), LSVD_R(180.0),
                                             LSVD_R(350.0), LSVD_R(130.0), LSVD_R(350.0)};
static const real_t kr5_qdot[LSVD_JOINTS] = {LSVD_R(2.69), LSVD_R(2.69), LSVD_R(3.98),
                                             LSVD_R(5.99), LSVD_R(6.70), LSVD_R(12.58)};

LSVD_COLD static int preset_dh(lsvd_robot *robot, const real_t table[3][LSVD_JOINTS],
                               const real_t qmin_deg[LSVD_JOINTS],
                               const real_t qmax_deg[LSVD_JOINTS], const real_t qdot[LSVD_JOINTS])
{
    lsvd_dh_joint dh[LSVD_JOINTS];
    real_t qmin[LSVD_JOINTS];
    real_t qmax[LSVD_JOINTS];
    int i;
    int rc;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        dh[i].d = table[0][i];
        dh[i].a = table[1][i];
        dh[i].alpha = DEG(table[2][i]);
        dh[i].offset = LSVD_R(0.0);
        dh[i].prismatic = false;
        qmin[i] = DEG(qmin_deg[i]);
        qmax[i] = DEG(qmax_deg[i]);
    }
    rc = lsvd_robot_from_dh(robot, dh, NULL, NULL);
    if (rc == LSVD_OK) {
        set_limits(robot, qmin, qmax, qdot);
    }
    return rc;
}

LSVD_COLD static int preset_irb2000(lsvd_robot *robot)
{
    /* paper section 3: l2 = l3bar = 0.85 m, l5 = 0.10 m; shoulder height 0.75 m chosen */
    const int rc = lsvd_robot_pks(robot, LSVD_R(0.75), LSVD_R(0.85), LSVD_R(0.85), LSVD_R(0.10));
    set_limits(robot, pks_qmin, pks_qmax, table_iii);
    return rc;
}

LSVD_COLD static int preset_zebra0(lsvd_robot *robot)
{
    /* a quarter of irb2000 (IMI Zebra-0, paper section 3) */
    const int rc =
        lsvd_robot_pks(robot, LSVD_R(0.1875), LSVD_R(0.2125), LSVD_R(0.2125), LSVD_R(0.025));
    set_limits(robot, zebra_qmin, zebra_qmax, table_iii);
    return rc;
}

LSVD_COLD static int preset_scara(lsvd_robot *robot)
{
    const int rc = lsvd_robot_scara(robot, LSVD_R(0.3), LSVD_R(0.325), LSVD_R(0.275), LSVD_R(0.1));
    set_limits(robot, scara_qmin, scara_qmax, scara_qdot);
    return rc;
}

LSVD_COLD static int preset_puma560(lsvd_robot *robot)
{
    return preset_dh(robot, puma560_dh, puma560_qmin, puma560_qmax, puma560_qdot);
}

LSVD_COLD static int preset_irb140(lsvd_robot *robot)
{
    return preset_dh(robot, irb140_dh, irb140_qmin, irb140_qmax, irb140_qdot);
}

LSVD_COLD static int preset_kr5(lsvd_robot *robot)
{
    return preset_dh(robot, kr5_dh, kr5_qmin, kr5_qmax, kr5_qdot);
}

/* The presets, one row each: name, model, home pose (degrees; metres for a prismatic joint). The
 * skeletons start at the paper's q0 = (0 120 -60 0 0 0) deg, the others at a regular pose. */
static const struct {
    const char *name;
    int (*build)(lsvd_robot *robot);
    real_t home[LSVD_JOINTS];
} presets[] = {
    {"irb2000", preset_irb2000, {LSVD_R(0.0), LSVD_R(120.0), LSVD_R(-60.0), 0, 0, 0}},
    {"zebra0", preset_zebra0, {LSVD_R(0.0), LSVD_R(120.0), LSVD_R(-60.0), 0, 0, 0}},
    {"scara", preset_scara, {LSVD_R(0.0), LSVD_R(60.0), LSVD_R(-0.1), 0, LSVD_R(30.0), 0}},
    {"puma560", preset_puma560, {LSVD_R(0.0), LSVD_R(30.0), LSVD_R(30.0), 0, LSVD_R(45.0), 0}},
    {"irb140", preset_irb140, {LSVD_R(0.0), LSVD_R(30.0), LSVD_R(30.0), 0, LSVD_R(45.0), 0}},
    {"kr5", preset_kr5, {LSVD_R(0.0), LSVD_R(30.0), LSVD_R(30.0), 0, LSVD_R(45.0), 0}},
};
#define N_PRESETS ((int)(sizeof presets / sizeof presets[0]))

static int preset_index(const char *name)
{
    int i;
    for (i = 0; name != NULL && i < N_PRESETS; ++i) {
        if (strcmp(name, presets[i].name) == 0) {
            return i;
        }
    }
    return -1;
}

const char *lsvd_robot_preset_name(int index)
{
    return index >= 0 && index < N_PRESETS ? presets[index].name : NULL;
}

LSVD_COLD int lsvd_robot_preset(lsvd_robot *robot, const char *name)
{
    const int i = preset_index(name);
    int rc;
    if (robot == NULL || i < 0) {
        return LSVD_ERR_ARGUMENT;
    }
    rc = presets[i].build(robot);
    return rc != LSVD_OK ? rc : lsvd_robot_finish(robot);
}

LSVD_COLD int lsvd_robot_preset_home(const char *name, real_t q_home[LSVD_JOINTS])
{
    const int i = preset_index(name);
    int k;
    if (q_home == NULL || i < 0) {
        return LSVD_ERR_ARGUMENT;
    }
    for (k = 0; k < LSVD_JOINTS; ++k) {
        q_home[k] = presets[i].home[k];
    }
    return LSVD_OK;
}
