/* test_mount.c: a robot mounted anyhow and a joint 1 along any direction (robot.h, frames): the
 * constructor from joints and its refusals, the mount's rule for a robot filled by hand, the
 * conversions of kinematics.h, and the controller of a mounted robot against the upright one
 * given the same targets turned into its frame. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "lsvd/controller.h"
#include "lsvd/kinematics.h"
#include "lsvd/pose.h"
#include "lsvd/robot.h"
#include "lsvd/solve.h"

#if defined(LSVD_REAL_DOUBLE)
#define MOUNT_TOL_M 1e-12 /* m, and dimensionless, for arms of about a metre */
#define STEP_TOL    1e-9  /* rad: two controllers whose arithmetic differs by the mount */
#else
#define MOUNT_TOL_M 3e-5
#define STEP_TOL    2e-4
#endif

static double max_diff(const real_t *a, const real_t *b, int n)
{
    double m = 0.0;
    int i;
    for (i = 0; i < n; ++i) {
        const double d = fabs((double)a[i] - (double)b[i]);
        m = d > m ? d : m;
    }
    return m;
}

/* R = Rx(a) Ry(b) Rz(c), row-major */
static void rotation_xyz(double a, double b, double c, real_t R[9])
{
    const double ca = cos(a), sa = sin(a), cb = cos(b), sb = sin(b), cc = cos(c), sc = sin(c);
    const double m[9] = {cb * cc,
                         -cb * sc,
                         sb,
                         sa * sb * cc + ca * sc,
                         -sa * sb * sc + ca * cc,
                         -sa * cb,
                         -ca * sb * cc + sa * sc,
                         ca * sb * sc + sa * cc,
                         ca * cb};
    int i;
    for (i = 0; i < 9; ++i) {
        R[i] = (real_t)m[i];
    }
}

/* out = G v (+ c when c is not NULL), G row-major */
static void turn(const real_t G[9], const real_t v[3], const real_t *c, real_t out[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        out[i] = G[3 * i] * v[0] + G[3 * i + 1] * v[1] + G[3 * i + 2] * v[2] +
                 (c != NULL ? c[i] : LSVD_R(0.0));
    }
}

/* A preset's joints given in a base frame turned by G and moved by c, with the mount G^T,
 * -G^T c that undoes it. */
static int turned_preset(const char *name, const real_t G[9], const real_t c[3], lsvd_robot *out)
{
    lsvd_robot p;
    real_t axis[18];
    real_t point[18];
    real_t tool_r[9];
    real_t tool_p[3];
    real_t mount_r[9];
    real_t mount_p[3];
    int i;
    int j;
    if (lsvd_robot_preset(&p, name) != LSVD_OK) {
        return -100;
    }
    for (i = 0; i < LSVD_JOINTS; ++i) {
        turn(G, p.axis[i], NULL, &axis[3 * i]);
        turn(G, p.point[i], c, &point[3 * i]);
    }
    turn(G, p.tool_position, c, tool_p);
    for (j = 0; j < 3; ++j) {
        real_t col[3];
        real_t out3[3];
        for (i = 0; i < 3; ++i) {
            col[i] = p.tool_rotation[i][j];
        }
        turn(G, col, NULL, out3);
        for (i = 0; i < 3; ++i) {
            tool_r[3 * i + j] = out3[i];
            mount_r[3 * i + j] = G[3 * j + i];
        }
    }
    for (i = 0; i < 3; ++i) {
        mount_p[i] = -(G[i] * c[0] + G[3 + i] * c[1] + G[6 + i] * c[2]);
    }
    return lsvd_robot_from_joints(out, p.structure, p.prismatic, axis, point, tool_r, tool_p,
                                  mount_r, mount_p);
}

/* The world pose of the tool at q (o6 and the rotation, row-major) */
static void world_pose(const lsvd_robot *r, const real_t q[6], real_t o6[3], real_t R[9])
{
    lsvd_frames fr;
    int i;
    lsvd_frames_eval(r, q, &fr);
    lsvd_rotation_to_world(r, fr.tool);
    lsvd_point_to_world(r, fr.o6, o6);
    for (i = 0; i < 9; ++i) {
        R[i] = fr.tool[i / 3][i % 3];
    }
}

static void test_hand_filled_and_refusals(void)
{
    lsvd_robot r;
    lsvd_robot keep;
    lsvd_robot hand;
    real_t axis[18];
    real_t point[18];
    real_t tool_r[9];
    real_t tool_p[3];
    real_t bad[9];
    const real_t zero3[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    int i;
    /* a robot filled by hand after a memset: an all-zero mount is the identity, no mount */
    CHECK(lsvd_robot_preset(&hand, "kr5") == LSVD_OK && !hand.mounted, "a preset has no mount");
    memset(hand.mount_rotation, 0, sizeof hand.mount_rotation);
    CHECK(lsvd_robot_finish(&hand) == LSVD_OK && !hand.mounted &&
              hand.mount_rotation[0][0] == LSVD_R(1.0) &&
              hand.mount_rotation[1][1] == LSVD_R(1.0) &&
              hand.mount_rotation[2][2] == LSVD_R(1.0) && hand.mount_rotation[0][1] == LSVD_R(0.0),
          "an all-zero mount becomes the identity");
    r = hand;
    r.mount_position[2] = LSVD_R(2.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.mounted, "a translation alone is a mount");
    r = hand;
    r.mount_rotation[0][1] = (real_t)NAN;
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_ARGUMENT, "a NaN mount");
    r = hand;
    r.mount_position[0] = (real_t)INFINITY;
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_ARGUMENT, "an infinite mount position");
    r = hand;
    r.mount_rotation[2][2] = LSVD_R(-1.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_MOUNT, "a reflection");
    r = hand;
    r.mount_rotation[0][1] = LSVD_R(1e-3);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_MOUNT, "a sheared mount");
    r = hand;
    r.axis[0][0] = LSVD_R(1.0);
    r.axis[0][2] = LSVD_R(0.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_BASE_AXIS, "by hand, joint 1 must be frame 0's z");

    /* the constructor's refusals leave the robot untouched */
    for (i = 0; i < LSVD_JOINTS; ++i) {
        memcpy(&axis[3 * i], hand.axis[i], sizeof hand.axis[i]);
        memcpy(&point[3 * i], hand.point[i], sizeof hand.point[i]);
    }
    for (i = 0; i < 9; ++i) {
        tool_r[i] = hand.tool_rotation[i / 3][i % 3];
        bad[i] = i % 4 == 0 ? LSVD_R(1.0) : LSVD_R(0.0);
    }
    memcpy(tool_p, hand.tool_position, sizeof tool_p);
    keep = hand;
    CHECK(lsvd_robot_from_joints(NULL, LSVD_PKS, 0u, axis, point, tool_r, tool_p, NULL, NULL) ==
              LSVD_ERR_ARGUMENT,
          "NULL robot");
    CHECK(lsvd_robot_from_joints(&r, LSVD_PKS, 0u, NULL, point, tool_r, tool_p, NULL, NULL) ==
              LSVD_ERR_ARGUMENT,
          "NULL axes");
    r = keep;
    CHECK(lsvd_robot_from_joints(&r, (lsvd_structure)7, 0u, axis, point, tool_r, tool_p, NULL,
                                 NULL) == LSVD_ERR_ARGUMENT &&
              memcmp(&r, &keep, sizeof r) == 0,
          "an unknown structure, untouched");
    point[7] = (real_t)NAN;
    CHECK(lsvd_robot_from_joints(&r, LSVD_PKS, 0u, axis, point, tool_r, tool_p, NULL, NULL) ==
                  LSVD_ERR_ARGUMENT &&
              memcmp(&r, &keep, sizeof r) == 0,
          "a NaN point, untouched");
    point[7] = hand.point[2][1];
    axis[9] = axis[10] = axis[11] = LSVD_R(0.0);
    CHECK(lsvd_robot_from_joints(&r, LSVD_PKS, 0u, axis, point, tool_r, tool_p, NULL, NULL) ==
                  LSVD_ERR_AXIS &&
              memcmp(&r, &keep, sizeof r) == 0,
          "a zero axis, untouched");
    memcpy(&axis[9], hand.axis[3], sizeof hand.axis[3]);
    bad[1] = LSVD_R(1e-3);
    CHECK(lsvd_robot_from_joints(&r, LSVD_PKS, 0u, axis, point, tool_r, tool_p, bad, zero3) ==
                  LSVD_ERR_MOUNT &&
              memcmp(&r, &keep, sizeof r) == 0,
          "a sheared mount, untouched");
    bad[1] = (real_t)NAN;
    CHECK(lsvd_robot_from_joints(&r, LSVD_PKS, 0u, axis, point, tool_r, tool_p, bad, NULL) ==
              LSVD_ERR_ARGUMENT,
          "a NaN mount");
    CHECK(lsvd_robot_mount(&r, bad, zero3) == LSVD_ERR_ARGUMENT && memcmp(&r, &keep, sizeof r) == 0,
          "lsvd_robot_mount: NaN, untouched");
    bad[1] = LSVD_R(0.0);
    bad[8] = LSVD_R(-1.0);
    CHECK(lsvd_robot_mount(&r, bad, zero3) == LSVD_ERR_MOUNT && memcmp(&r, &keep, sizeof r) == 0,
          "lsvd_robot_mount: a reflection, untouched");
    CHECK(lsvd_robot_mount(NULL, bad, zero3) == LSVD_ERR_ARGUMENT, "lsvd_robot_mount: NULL");
    /* unit axes of any length: the same robot; the kr5's joint 1 given along +z is no turn */
    for (i = 0; i < 18; ++i) {
        axis[i] = axis[i] * LSVD_R(2.5);
    }
    CHECK(lsvd_robot_from_joints(&r, LSVD_PKS, 0u, axis, point, tool_r, tool_p, NULL, NULL) ==
                  LSVD_OK &&
              !r.mounted && max_diff(&r.axis[0][0], &hand.axis[0][0], 18) < 1e-6 &&
              memcmp(r.point, hand.point, sizeof r.point) == 0,
          "axes normalised, no turn for +z");
}

static void test_turned_and_mounted(void)
{
    static const char *const names[3] = {"irb2000", "kr5", "scara"};
    /* joint 1 along -z (Rx(pi)), along +x (Ry(pi/2)), anywhere */
    static const double turns[4][3] = {
        {3.14159265358979323846, 0.0, 0.0},
        {0.0, 1.57079632679489661923, 0.0},
        {1.1, -0.7, 2.9},
        {-2.4, 0.3, 0.2},
    };
    const real_t c[3] = {LSVD_R(0.3), LSVD_R(-0.2), LSVD_R(1.4)};
    const real_t q[6] = {LSVD_R(0.4), LSVD_R(0.9), LSVD_R(-0.1),
                         LSVD_R(0.5), LSVD_R(0.8), LSVD_R(-0.3)};
    int n;
    int k;
    for (n = 0; n < 3; ++n) {
        lsvd_robot upright;
        (void)lsvd_robot_preset(&upright, names[n]);
        for (k = 0; k < 4; ++k) {
            lsvd_robot r;
            real_t G[9];
            real_t o_up[3];
            real_t o_r[3];
            real_t R_up[9];
            real_t R_r[9];
            int rc;
            rotation_xyz(turns[k][0], turns[k][1], turns[k][2], G);
            rc = turned_preset(names[n], G, c, &r);
            CHECK(rc == LSVD_OK, "%s turned %d: %d", names[n], k, rc);
            /* frame 0 has joint 1 along +z exactly enough for the structured kinematics */
            CHECK(r.structured.exact, "%s turned %d: the structure is exact in frame 0", names[n],
                  k);
            world_pose(&upright, q, o_up, R_up);
            world_pose(&r, q, o_r, R_r);
            CHECK(max_diff(o_up, o_r, 3) < MOUNT_TOL_M && max_diff(R_up, R_r, 9) < MOUNT_TOL_M,
                  "%s turned %d: the preset's world pose (%g)", names[n], k,
                  max_diff(o_up, o_r, 3));
        }
    }
}

/* Every conversion, mounted and not, there and back. */
static void test_conversions(void)
{
    lsvd_robot up;
    lsvd_robot m;
    real_t M[9];
    const real_t t[3] = {LSVD_R(0.5), LSVD_R(-1.0), LSVD_R(2.0)};
    const real_t p[3] = {LSVD_R(0.1), LSVD_R(0.2), LSVD_R(0.3)};
    const real_t x[6] = {LSVD_R(0.4),  LSVD_R(-0.5), LSVD_R(0.6),
                         LSVD_R(-0.7), LSVD_R(0.8),  LSVD_R(0.9)};
    real_t a[6];
    real_t b[6];
    real_t R[3][3];
    real_t R0[3][3];
    real_t J[36];
    real_t Jw[36];
    lsvd_frames fr;
    int i;
    (void)lsvd_robot_preset(&up, "irb2000");
    m = up;
    rotation_xyz(0.3, -1.2, 2.0, M);
    CHECK(lsvd_robot_mount(&m, M, t) == LSVD_OK && m.mounted, "mounted");
    lsvd_point_to_world(&m, p, a);
    turn(M, p, t, b);
    CHECK(max_diff(a, b, 3) < MOUNT_TOL_M, "a point to the world: M p + t");
    lsvd_point_from_world(&m, a, a);
    CHECK(max_diff(a, p, 3) < MOUNT_TOL_M, "and back");
    lsvd_vector_to_world(&m, p, a);
    turn(M, p, NULL, b);
    CHECK(max_diff(a, b, 3) < MOUNT_TOL_M, "a direction: M v");
    lsvd_vector_from_world(&m, a, a);
    CHECK(max_diff(a, p, 3) < MOUNT_TOL_M, "and back");
    lsvd_twist_to_world(&m, x, a);
    turn(M, &x[0], NULL, &b[0]);
    turn(M, &x[3], NULL, &b[3]);
    CHECK(max_diff(a, b, 6) < MOUNT_TOL_M, "a twist: M on each half");
    lsvd_twist_from_world(&m, a, a);
    CHECK(max_diff(a, x, 6) < MOUNT_TOL_M, "and back");
    lsvd_frames_eval(&m, x, &fr);
    memcpy(R, fr.tool, sizeof R);
    memcpy(R0, fr.tool, sizeof R0);
    lsvd_rotation_to_world(&m, R);
    lsvd_rotation_from_world(&m, R);
    CHECK(max_diff(&R[0][0], &R0[0][0], 9) < MOUNT_TOL_M, "a rotation there and back");
    lsvd_jacobian(&m, &fr, J);
    lsvd_jacobian_to_world(&m, J, Jw);
    for (i = 0; i < 6; ++i) {
        real_t col[6];
        real_t want[6];
        int r;
        for (r = 0; r < 6; ++r) {
            col[r] = J[6 * r + i];
        }
        turn(M, &col[0], NULL, &want[0]);
        turn(M, &col[3], NULL, &want[3]);
        for (r = 0; r < 6; ++r) {
            col[r] = Jw[6 * r + i];
        }
        CHECK(max_diff(col, want, 6) < MOUNT_TOL_M, "J_world column %d: blockdiag(M, M) J_0", i);
    }
    /* without a mount every conversion copies */
    lsvd_point_to_world(&up, p, a);
    lsvd_point_from_world(&up, p, b);
    CHECK(memcmp(a, p, sizeof p) == 0 && memcmp(b, p, sizeof p) == 0, "points copied");
    lsvd_vector_to_world(&up, p, a);
    lsvd_vector_from_world(&up, p, b);
    CHECK(memcmp(a, p, sizeof p) == 0 && memcmp(b, p, sizeof p) == 0, "directions copied");
    lsvd_twist_to_world(&up, x, a);
    lsvd_twist_from_world(&up, x, b);
    CHECK(memcmp(a, x, sizeof x) == 0 && memcmp(b, x, sizeof x) == 0, "twists copied");
    memcpy(R, R0, sizeof R);
    lsvd_rotation_to_world(&up, R);
    lsvd_rotation_from_world(&up, R);
    CHECK(memcmp(R, R0, sizeof R) == 0, "rotations untouched");
    lsvd_jacobian_to_world(&up, J, Jw);
    CHECK(memcmp(J, Jw, sizeof J) == 0, "Jacobians copied");
    /* lsvd_solve takes the world's twist: the upright robot's rates for the turned twist */
    {
        real_t q0[6];
        real_t qa[6];
        real_t qb[6];
        int ra;
        int rb;
        lsvd_twist_from_world(&m, x, q0);
        ra = lsvd_solve(&m, x, x, LSVD_R(0.04), LSVD_METHOD_LSVD, qa);
        rb = lsvd_solve(&up, x, q0, LSVD_R(0.04), LSVD_METHOD_LSVD, qb);
        CHECK(ra == rb && memcmp(qa, qb, sizeof qa) == 0, "lsvd_solve of a world twist");
        ra = lsvd_pinv_solve(&m, x, x, qa);
        rb = lsvd_pinv_solve(&up, x, q0, qb);
        CHECK(ra == rb && max_diff(qa, qb, 6) < STEP_TOL, "lsvd_pinv_solve of a world twist");
        CHECK(lsvd_solve(&m, x, NULL, LSVD_R(0.04), LSVD_METHOD_LSVD, qa) == LSVD_ERR_ARGUMENT,
              "a NULL twist of a mounted robot");
    }
}

/* Two stream controllers, irb2000 upright and on the ceiling: the same targets (the mounted
 * one's in the world) give the same joints, and the status in the world frame. */
static void test_controller_on_the_ceiling(void)
{
    static lsvd_controller up;
    static lsvd_controller ceiling;
    lsvd_controller_config cfg;
    const real_t Rx_pi[9] = {LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(-1.0),
                             LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(-1.0)};
    const real_t t[3] = {LSVD_R(0.2), LSVD_R(-0.1), LSVD_R(3.0)};
    const real_t force[6] = {0};
    real_t qa[6] = {LSVD_R(0.0), LSVD_R(2.0943951), LSVD_R(-1.0471976),
                    LSVD_R(0.0), LSVD_R(0.0),       LSVD_R(0.0)};
    real_t qb[6];
    real_t next_a[6];
    real_t next_b[6];
    lsvd_target target;
    lsvd_target world;
    lsvd_frames fr;
    double worst = 0.0;
    double status_worst = 0.0;
    int ok = 1;
    int k;
    int i;
    memcpy(qb, qa, sizeof qb);
    (void)lsvd_controller_config_init(&cfg, "irb2000");
    cfg.source = LSVD_TARGET_STREAM;
    CHECK(lsvd_controller_init(&up, &cfg) == 0, "upright");
    CHECK(lsvd_robot_mount(&cfg.robot, Rx_pi, t) == LSVD_OK, "ceiling mount");
    CHECK(lsvd_controller_init(&ceiling, &cfg) == 0, "ceiling");
    lsvd_frames_eval(&up.config.robot, qa, &fr);
    for (k = 0; k < 100; ++k) {
        /* a target 3 cm from the start, along frame 0's -z, and turning slowly */
        for (i = 0; i < 3; ++i) {
            target.position[i] = fr.o6[i] + (i == 2 ? LSVD_R(-0.03) : LSVD_R(0.0));
            memcpy(target.rotation[i], fr.tool[i], sizeof target.rotation[i]);
        }
        for (i = 0; i < 6; ++i) {
            target.velocity[i] = LSVD_R(0.0);
        }
        world = target;
        lsvd_point_to_world(&ceiling.config.robot, target.position, world.position);
        lsvd_rotation_to_world(&ceiling.config.robot, world.rotation);
        ok = ok && lsvd_controller_set_target(&up, &target) == 0 &&
             lsvd_controller_set_target(&ceiling, &world) == 0;
        ok = ok && lsvd_controller_step(&up, qa, next_a, force) == LSVD_CTRL_OK &&
             lsvd_controller_step(&ceiling, qb, next_b, force) == LSVD_CTRL_OK;
        worst = fmax(worst, max_diff(next_a, next_b, 6));
        {
            real_t p[3];
            real_t v[6];
            lsvd_point_to_world(&ceiling.config.robot, up.status.position, p);
            lsvd_twist_to_world(&ceiling.config.robot, up.status.twist, v);
            status_worst = fmax(status_worst, max_diff(p, ceiling.status.position, 3));
            status_worst = fmax(status_worst, max_diff(v, ceiling.status.twist, 6));
        }
        memcpy(qa, next_a, sizeof qa);
        memcpy(qb, next_b, sizeof qb);
    }
    CHECK(ok, "both follow their targets");
    CHECK(worst < STEP_TOL, "the same joints (%g)", worst);
    CHECK(status_worst < 10.0 * STEP_TOL, "the status in the world frame (%g)", status_worst);
    CHECK(ceiling.status.pos_err < LSVD_R(1e-3), "the world target reached: %g",
          (double)ceiling.status.pos_err);
    /* the world target is below the tool when upright, above it on the ceiling */
    CHECK(ceiling.status.position[2] > LSVD_R(3.0) - fr.o6[2] + LSVD_R(0.025),
          "the ceiling robot moved up in the world");
    /* a world target out of the mounted robot's reach is refused in the world */
    world.position[2] = LSVD_R(-5.0);
    CHECK(lsvd_controller_set_target(&ceiling, &world) == LSVD_CTRL_ERR_TARGET_UNREACHABLE,
          "unreachable in the world");
    /* a gap and a stop keep the frame-0 twist in step with the status */
    lsvd_controller_missed(&ceiling, 2u);
    CHECK(ceiling.step_twist[0] == LSVD_R(0.0) && ceiling.status.twist[0] == LSVD_R(0.0),
          "a gap zeroes both");
    for (k = 0; k < 3; ++k) {
        ok = ok && lsvd_controller_step(&ceiling, qb, next_b, force) >= 0;
        memcpy(qb, next_b, sizeof qb);
    }
    qb[0] = (real_t)NAN;
    CHECK(lsvd_controller_step(&ceiling, qb, next_b, force) == LSVD_CTRL_ERR_INVALID_INPUT &&
              ceiling.step_twist[3] == LSVD_R(0.0),
          "a hold zeroes both");
}

/* A path controller on a robot turned about the path's own direction: the same joints as the
 * upright one, the path in the world. */
static void test_path_on_a_mounted_robot(void)
{
    static lsvd_controller up;
    static lsvd_controller turned;
    lsvd_controller_config cfg;
    const real_t force[6] = {0};
    real_t qa[6] = {LSVD_R(0.0), LSVD_R(2.0943951), LSVD_R(-1.0471976),
                    LSVD_R(0.0), LSVD_R(0.0),       LSVD_R(0.0)};
    real_t qb[6];
    real_t na[6];
    real_t nb[6];
    real_t M[9];
    const real_t t[3] = {LSVD_R(1.0), LSVD_R(2.0), LSVD_R(0.5)};
    double u[3];
    double worst = 0.0;
    int ok = 1;
    int k;
    int i;
    memcpy(qb, qa, sizeof qb);
    (void)lsvd_controller_config_init(&cfg, "irb2000");
    CHECK(lsvd_controller_init(&up, &cfg) == 0, "upright path");
    /* Rodrigues' rotation by 1 rad about the unit path direction u: M u = u */
    {
        const double n = sqrt(0.05 * 0.05 + 0.2 * 0.2 + 0.2 * 0.2);
        const double cs = cos(1.0), sn = sin(1.0), kk = 1.0 - cs;
        double m[9];
        u[0] = 0.05 / n;
        u[1] = 0.2 / n;
        u[2] = 0.2 / n;
        m[0] = cs + kk * u[0] * u[0];
        m[1] = kk * u[0] * u[1] - sn * u[2];
        m[2] = kk * u[0] * u[2] + sn * u[1];
        m[3] = kk * u[1] * u[0] + sn * u[2];
        m[4] = cs + kk * u[1] * u[1];
        m[5] = kk * u[1] * u[2] - sn * u[0];
        m[6] = kk * u[2] * u[0] - sn * u[1];
        m[7] = kk * u[2] * u[1] + sn * u[0];
        m[8] = cs + kk * u[2] * u[2];
        for (i = 0; i < 9; ++i) {
            M[i] = (real_t)m[i];
        }
    }
    CHECK(lsvd_robot_mount(&cfg.robot, M, t) == LSVD_OK, "turned about the path");
    CHECK(lsvd_controller_init(&turned, &cfg) == 0 &&
              max_diff(turned.path.velocity, cfg.path.velocity, 3) < 1e-6,
          "the path's velocity is the same in frame 0");
    for (k = 0; k < 70; ++k) {
        ok = ok && lsvd_controller_step(&up, qa, na, force) == LSVD_CTRL_OK &&
             lsvd_controller_step(&turned, qb, nb, force) == LSVD_CTRL_OK;
        worst = fmax(worst, max_diff(na, nb, 6));
        memcpy(qa, na, sizeof qa);
        memcpy(qb, nb, sizeof qb);
    }
    CHECK(ok, "both follow the path");
    CHECK(worst < 100.0 * STEP_TOL, "the same joints (%g)", worst);
}

void test_mount(void)
{
    test_hand_filled_and_refusals();
    test_turned_and_mounted();
    test_conversions();
    test_controller_on_the_ceiling();
    test_path_on_a_mounted_robot();
}
