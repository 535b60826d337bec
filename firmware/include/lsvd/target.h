/*
 * lsvd/target.h: a Cartesian target of the controller, as the bus delivers it (codec.h assembles
 * it from Target1..5) and the controller follows it (controller.h, lsvd_controller_set_target).
 *
 * Plain data, no functions. Memory: 18 reals.
 */
#ifndef LSVD_TARGET_H
#define LSVD_TARGET_H

#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * One desired tool pose and twist, all in the world frame (robot.h, frames: the robot's frame 0
 * placed by its mount; frame 0 itself for a robot without one). lsvd_controller_set_target()
 * converts it into frame 0 once, when it accepts it. lsvd_target_assembler_feed() fills
 * every field; lsvd_controller_set_target() accepts it only when all 18 values are finite, the
 * columns of rotation are orthonormal (to 1e-3), position is within the robot's reach, the twist
 * within the tool speed limits and the pose near the measured tool's (controller.h).
 */
typedef struct {
    real_t position[3];    /* p_d, m, world frame */
    real_t rotation[3][3]; /* R_d = [n_d s_d a_d], a rotation matrix, world frame */
    real_t velocity[6];    /* feed-forward xdot_d = [v; w], m/s and rad/s, world frame: the
                              twist of the coming period (from this target's pose to the next
                              one's over one period), which the controller's step integrates;
                              an instant's twist works too, a little behind */
} lsvd_target;

#ifdef __cplusplus
}
#endif

#endif /* LSVD_TARGET_H */
