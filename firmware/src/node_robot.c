/* node_robot.c: the node's robot download (0x2300-0x230C): the staged set, held in the robot
 * file's terms (base frame, m, rad), the values an SDO client reads and writes, and its commit,
 * which checks the whole set as one robot and only then gives it to the controller. See
 * lsvd/node.h and docs/canopen.md#downloading-a-robot. */
#include <string.h>

#include "lsvd/node.h"
#include "node_od.h"
#include "od_fields.h"

#define ROTATION_TOL LSVD_R(1e-4) /* orthonormal columns, as robot.c's directions */

static real_t staged(const lsvd_node_geometry *g, unsigned slot)
{
    return lsvd_real32_value(g->value[slot]);
}

static void put(lsvd_node_geometry *g, unsigned slot, real_t x)
{
    g->value[slot] = lsvd_real32_bits(x);
}

void lsvd_node_geometry_stage(lsvd_node_geometry *g, const lsvd_robot *r)
{
    unsigned i;
    unsigned k;
    g->structure = (uint8_t)r->structure;
    g->prismatic = r->prismatic;
    for (i = 0u; i < LSVD_JOINTS; ++i) {
        for (k = 0u; k < 3u; ++k) {
            put(g, GEOM_AXIS + 3u * i + k, r->axis[i][k]);
            put(g, GEOM_POINT + 3u * i + k, r->point[i][k]);
        }
        put(g, GEOM_Q_MIN + i, r->q_min[i]);
        put(g, GEOM_Q_MAX + i, r->q_max[i]);
        put(g, GEOM_SPEED + i, r->qdot_max[i]);
        put(g, GEOM_ACCEL + i, r->qddot_max[i]);
        put(g, GEOM_JERK + i, r->qdddot_max[i]);
    }
    for (i = 0u; i < 3u; ++i) {
        for (k = 0u; k < 3u; ++k) {
            put(g, GEOM_TOOL_ROT + 3u * i + k, r->tool_rotation[i][k]);
            put(g, GEOM_MOUNT_ROT + 3u * i + k, r->mount_rotation[i][k]);
        }
        put(g, GEOM_TOOL_POS + i, r->tool_position[i]);
        put(g, GEOM_MOUNT_POS + i, r->mount_position[i]);
    }
    g->state = LSVD_NODE_GEOMETRY_IN_USE;
    g->refusal = LSVD_OK;
}

/* The staged rotation at slot (rows) is proper to ROTATION_TOL: orthonormal columns and a
 * determinant of +1, not a reflection. */
static bool proper_rotation(const lsvd_node_geometry *g, unsigned slot)
{
    real_t m[3][3];
    real_t det;
    unsigned i;
    unsigned j;
    for (i = 0u; i < 9u; ++i) {
        m[i / 3u][i % 3u] = staged(g, slot + i);
    }
    for (i = 0u; i < 3u; ++i) {
        for (j = 0u; j < 3u; ++j) {
            const real_t dot = m[0][i] * m[0][j] + m[1][i] * m[1][j] + m[2][i] * m[2][j];
            const real_t want = i == j ? LSVD_R(1.0) : LSVD_R(0.0);
            if (lsvd_fabs(dot - want) > ROTATION_TOL) {
                return false;
            }
        }
    }
    det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
          m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
          m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    return det > LSVD_R(0.0);
}

/* The staged values from slot on, n of them, as reals. */
static void staged_block(const lsvd_node_geometry *g, unsigned slot, unsigned n, real_t *out)
{
    unsigned k;
    for (k = 0u; k < n; ++k) {
        out[k] = staged(g, slot + k);
    }
}

/* The staged set as a robot: the one function that builds it. The tool's rotation, the joints'
 * limits (an acceleration or jerk limit of 0 is the firmware's default, robot.h), then
 * lsvd_robot_from_joints(): the geometry in the base frame with joint 1 along any direction,
 * the mount (world <- base, checked there), the firmware's structure checks. */
int lsvd_node_geometry_robot(const lsvd_node_geometry *g, lsvd_robot *robot, uint32_t *abort)
{
    real_t axis[3u * LSVD_JOINTS];
    real_t point[3u * LSVD_JOINTS];
    real_t tool_r[9];
    real_t tool_p[3];
    real_t mount_r[9];
    real_t mount_p[3];
    unsigned i;
    int rc;
    if (!proper_rotation(g, GEOM_TOOL_ROT)) {
        *abort = LSVD_SDO_ABORT_RANGE;
        return LSVD_ERR_QUATERNION;
    }
    for (i = 0u; i < LSVD_JOINTS; ++i) {
        if (staged(g, GEOM_Q_MIN + i) > staged(g, GEOM_Q_MAX + i)) {
            *abort = LSVD_SDO_ABORT_MAX_MIN;
            return LSVD_ERR_LIMITS;
        }
    }
    staged_block(g, GEOM_AXIS, 3u * LSVD_JOINTS, axis);
    staged_block(g, GEOM_POINT, 3u * LSVD_JOINTS, point);
    staged_block(g, GEOM_TOOL_ROT, 9u, tool_r);
    staged_block(g, GEOM_TOOL_POS, 3u, tool_p);
    staged_block(g, GEOM_MOUNT_ROT, 9u, mount_r);
    staged_block(g, GEOM_MOUNT_POS, 3u, mount_p);
    rc = lsvd_robot_from_joints(robot, (lsvd_structure)g->structure, g->prismatic, axis, point,
                                tool_r, tool_p, mount_r, mount_p);
    if (rc == LSVD_OK) {
        for (i = 0u; i < LSVD_JOINTS; ++i) {
            const real_t accel = staged(g, GEOM_ACCEL + i);
            const real_t jerk = staged(g, GEOM_JERK + i);
            robot->q_min[i] = staged(g, GEOM_Q_MIN + i);
            robot->q_max[i] = staged(g, GEOM_Q_MAX + i);
            robot->qdot_max[i] = staged(g, GEOM_SPEED + i);
            robot->qddot_max[i] =
                accel == LSVD_R(0.0) ? robot->qdot_max[i] / LSVD_JOINT_ACCEL_TIME : accel;
            robot->qdddot_max[i] =
                jerk == LSVD_R(0.0) ? robot->qddot_max[i] / LSVD_JOINT_JERK_TIME : jerk;
        }
        rc = lsvd_robot_finish(robot);
    }
    /* the values are finite (each write checks it): a limit <= 0, or the structure, the mount */
    *abort = rc == LSVD_OK ? 0u : rc == LSVD_ERR_LIMITS ? LSVD_SDO_ABORT_LOW : LSVD_SDO_ABORT_RANGE;
    return rc;
}

/* The commit ("load" to 0x2300:1): the staged set as a robot, only with the arm at rest; the
 * controller's configuration with that robot goes through lsvd_controller_init (the ranges of
 * lsvd_controller_config_check on its joint limits) and the controller restarts from rest. The
 * robot's limits are then the envelope of the joint limits' settings, and the robot NMT reset
 * node restores and 0x1010 stores; the other settings keep theirs. A refusal keeps the robot in
 * use. */
static uint32_t commit(lsvd_node *n)
{
    lsvd_node_geometry *g = &n->geometry;
    lsvd_controller_config cfg = n->ctrl->config;
    uint32_t abort = 0u;
    int rc = lsvd_node_geometry_robot(g, &cfg.robot, &abort);
    if (rc == LSVD_OK && !lsvd_controller_at_rest(n->ctrl)) {
        return LSVD_SDO_ABORT_STATE; /* the arm is still stopping: not a refusal of the set */
    }
    if (rc == LSVD_OK) {
        /* a refusal leaves n->ctrl running as it was: a joint limit outside its range */
        rc = lsvd_controller_init(n->ctrl, &cfg);
        abort = rc == LSVD_ERR_SETTING_LOW ? LSVD_SDO_ABORT_LOW : LSVD_SDO_ABORT_HIGH;
    }
    if (rc != LSVD_OK) {
        g->state = LSVD_NODE_GEOMETRY_REFUSED;
        g->refusal = rc;
        return abort;
    }
    n->defaults.robot = cfg.robot;
    n->robot_downloaded = true;
    g->state = LSVD_NODE_GEOMETRY_IN_USE;
    g->refusal = LSVD_OK;
    g->loads += 1u;
    n->settings_changes += 1u;
    return 0u;
}

uint32_t lsvd_node_geometry_raw(const lsvd_node_geometry *g, const lsvd_od_entry *e)
{
    switch (e->field) {
    case F_GEOM_STRUCTURE:
        return g->structure;
    case F_GEOM_PRISMATIC:
        return g->prismatic;
    default: /* F_GEOM_REAL */
        return g->value[(unsigned)e->low + e->sub - 1u];
    }
}

uint32_t lsvd_node_geometry_value(const lsvd_node *n, const lsvd_od_entry *e)
{
    const lsvd_node_geometry *g = &n->geometry;
    switch (e->field) {
    case F_GEOM_COMMIT:
        return 0u;
    case F_GEOM_STATE:
        return g->state;
    case F_GEOM_REFUSAL:
        return (uint32_t)g->refusal;
    case F_GEOM_LOADS:
        return g->loads;
    default: /* the staged values */
        return lsvd_node_geometry_raw(g, e);
    }
}

uint32_t lsvd_node_geometry_store(lsvd_node *n, const lsvd_od_entry *e, uint32_t raw)
{
    lsvd_node_geometry *g = &n->geometry;
    switch (e->field) {
    case F_GEOM_COMMIT:
        return raw == LSVD_NODE_GEOMETRY_LOAD ? commit(n) : LSVD_SDO_ABORT_RANGE;
    case F_GEOM_STRUCTURE: /* 0 or 1 (the entry's range) */
        g->structure = (uint8_t)raw;
        break;
    case F_GEOM_PRISMATIC:
        g->prismatic = (uint8_t)raw;
        break;
    default: /* F_GEOM_REAL */
        if (!lsvd_isfinite(lsvd_real32_value(raw))) {
            return LSVD_SDO_ABORT_RANGE;
        }
        g->value[(unsigned)e->low + e->sub - 1u] = raw;
        break;
    }
    g->state = LSVD_NODE_GEOMETRY_CHANGED;
    return 0u;
}
