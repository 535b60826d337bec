/*
 * arm.h: an imported arm (a robot file's robot, docs/robot-file.md) as plain data, for the
 * benchmark programs that cannot read a robot file: the emulated Cortex-M4F compiles its arms in
 * from a header that `python -m lsvd.tools.arm header` generates at build time
 * (firmware/tools/m4/main.c), lsvd-flops reads one from the text that `lsvd.tools.arm data`
 * writes (firmware/tools/flops.cpp, --arm).
 *
 * The data are lsvd_robot_from_joints()' inputs as the host passes them to the firmware for the
 * same file (lsvd.Robot.of_description: the TCP is the flange times the tool), the file's joint
 * limits and its home; lsvd_arm_robot() builds the robot as the simulator's reader does
 * (sim/robotfile.c, robotfile_build): from the joints, then the file's limits, an acceleration
 * or jerk limit of 0 (absent from the file) being the firmware's default, the speed limit over
 * LSVD_JOINT_ACCEL_TIME and that over LSVD_JOINT_JERK_TIME.
 *
 * Time: O(1) (lsvd_robot_from_joints and lsvd_robot_finish). Memory: the lsvd_arm (plain data)
 * and the robot, wherever the caller keeps them; stack only. Not for the control loop.
 */
#ifndef LSVD_TOOLS_ARM_H
#define LSVD_TOOLS_ARM_H

#include "lsvd/robot.h"

/* An imported arm. Lengths in m, angles in rad (m for a prismatic joint), the frames as
 * lsvd_robot_from_joints() takes them: in the robot's base frame at q = 0, rotations row-major. */
typedef struct {
    const char *label; /* a word naming the arm in the programs' output: its file's stem */
    const char *name;  /* the robot file's name */
    lsvd_structure structure;
    uint8_t prismatic;                /* bit i: joint i+1 is prismatic */
    real_t axis[3 * LSVD_JOINTS];     /* joint i+1's axis, in axis[3 i .. 3 i + 2] */
    real_t point[3 * LSVD_JOINTS];    /* a point on it */
    real_t tool_rotation[9];          /* the TCP at q = 0 (flange times tool) */
    real_t tool_position[3];          /* m */
    real_t mount_rotation[9];         /* the base frame in the world, world <- base */
    real_t mount_position[3];         /* m */
    real_t lower[LSVD_JOINTS];        /* position limits, rad or m */
    real_t upper[LSVD_JOINTS];        /* rad or m, >= lower */
    real_t velocity[LSVD_JOINTS];     /* speed limits, rad/s or m/s, > 0 */
    real_t acceleration[LSVD_JOINTS]; /* rad/s^2 or m/s^2; 0: the firmware's default */
    real_t jerk[LSVD_JOINTS];         /* rad/s^3 or m/s^3; 0: the firmware's default */
    real_t home[LSVD_JOINTS];         /* where the arm's scenario starts, within the limits */
} lsvd_arm;

/* The firmware's robot of an arm.
 *   robot  out: finished (robot.h) on LSVD_OK; do not use it otherwise.
 *   arm    in: not NULL.
 * Returns LSVD_OK or the code of lsvd_robot_from_joints() or lsvd_robot_finish() (robot.h): a
 * structure outside the family, a bad limit. O(1), stack only. */
static inline int lsvd_arm_robot(lsvd_robot *robot, const lsvd_arm *arm)
{
    int i;
    int rc = lsvd_robot_from_joints(robot, arm->structure, arm->prismatic, arm->axis, arm->point,
                                    arm->tool_rotation, arm->tool_position, arm->mount_rotation,
                                    arm->mount_position);
    if (rc != LSVD_OK) {
        return rc;
    }
    for (i = 0; i < LSVD_JOINTS; ++i) {
        robot->q_min[i] = arm->lower[i];
        robot->q_max[i] = arm->upper[i];
        robot->qdot_max[i] = arm->velocity[i];
        robot->qddot_max[i] = arm->acceleration[i] > LSVD_R(0.0)
                                  ? arm->acceleration[i]
                                  : arm->velocity[i] / LSVD_JOINT_ACCEL_TIME;
        robot->qdddot_max[i] =
            arm->jerk[i] > LSVD_R(0.0) ? arm->jerk[i] : robot->qddot_max[i] / LSVD_JOINT_JERK_TIME;
    }
    return lsvd_robot_finish(robot);
}

#endif /* LSVD_TOOLS_ARM_H */
