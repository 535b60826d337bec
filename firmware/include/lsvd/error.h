/*
 * lsvd/error.h: the error codes of the whole firmware, in one space.
 *
 * Every function of the firmware that can refuse its arguments returns LSVD_OK (0) or one of the
 * negative codes below; no two modules give a code two meanings, so a code can be passed up
 * through any number of layers and still be named by lsvd_error_text().
 *
 * Positive values are not errors of a call: they are the outcome of one control step, the
 * controller's faults (LSVD_CTRL_ERR_* in controller.h, 1..LSVD_CTRL_FAULT_COUNT-1), returned only
 * by lsvd_controller_step(), lsvd_controller_set_target() and next_path_point(), and sent on the
 * bus in the Status frame's fault byte. A fault holds the robot; it does not mean the call was
 * misused. lsvd_inverse() and lsvd_solve() return a non-negative region mask on success (lsvd.h);
 * the few functions that return a count or a flag say so in their contracts.
 *
 * Time: lsvd_error_text() is a switch, O(1). Memory: static strings, no state.
 */
#ifndef LSVD_ERROR_H
#define LSVD_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_OK 0

/* any module */
#define LSVD_ERR_ARGUMENT (-1) /* NULL pointer, unknown name, or a value outside its domain */
/* lsvd.h */
#define LSVD_ERR_ELBOW_RESTRICTED (-2) /* elbow-restricted variant called inside the elbow region */
/* codec.h */
#define LSVD_ERR_RANGE      (-3) /* a value does not fit its field on the wire */
#define LSVD_ERR_NOT_FINITE (-4) /* NaN or infinity where a number is encoded */
#define LSVD_ERR_LENGTH     (-5) /* a frame's length is not its message's */
#define LSVD_ERR_QUATERNION (-6) /* the rotation is not a unit quaternion / rotation matrix */
/* robot.h: the structure checks of lsvd_robot_finish() */
#define LSVD_ERR_AXIS           (-7)  /* an axis direction is not a unit vector */
#define LSVD_ERR_BASE_AXIS      (-8)  /* joint 1 is not the base z axis */
#define LSVD_ERR_SHOULDER       (-9)  /* PKS: joint 2 not perpendicular to joint 1 */
#define LSVD_ERR_ELBOW_PARALLEL (-10) /* PKS: joint 3 not parallel to joint 2 */
#define LSVD_ERR_WRIST_POINT    (-11) /* axes 4, 5, 6 do not meet in one point */
#define LSVD_ERR_WRIST_ORTHO    (-12) /* wrist axes not 4 perp. 5 perp. 6 */
#define LSVD_ERR_SCARA_AXES     (-13) /* SCARA: joints 1, 2 not +z or joint 3 not along z */
#define LSVD_ERR_LINK_LENGTH    (-14) /* a link of the arm plane has zero length */
#define LSVD_ERR_PRISMATIC      (-15) /* a prismatic joint where the structure has a revolute one */
#define LSVD_ERR_LIMITS         (-16) /* a joint limit not finite, min > max, speed or accel <= 0 */
/* reference.h */
#define LSVD_ERR_NOT_CONVERGED (-17) /* the Jacobi SVD reached its sweep bound (result used) */

/* controller.h: lsvd_controller_config_check(), a setting outside its range */
#define LSVD_ERR_SETTING_LOW   (-18) /* below its range (or 0 where a limit must stay on) */
#define LSVD_ERR_SETTING_HIGH  (-19) /* above its range, or looser than the envelope's limit */
#define LSVD_ERR_SETTING_ORDER (-20) /* a pair out of order: servo_hard_stop <= servo_lower */

#define LSVD_ERR_LAST LSVD_ERR_SETTING_ORDER /* the most negative code */

/*
 * A short English description of a code.
 *   code  in: LSVD_OK, a negative LSVD_ERR_* or a positive LSVD_CTRL_ERR_* (controller.h); any
 *         other int is accepted too.
 * Returns a static, NUL-terminated string, never NULL: "unknown code" for anything else.
 * Time: one switch, O(1). Memory: no state, reentrant.
 */
const char *lsvd_error_text(int code);

#ifdef __cplusplus
}
#endif

#endif
