/*
 * lsvd/error.h: the error rule of the whole firmware, and its error codes in one space.
 *
 * The rule, which every header's contracts follow:
 *   - A function that can fail returns int. LSVD_OK (0): done as asked. Negative (the
 *     LSVD_ERR_* below): refused or failed; the contract says which outputs are then untouched.
 *     No two modules give a negative code two meanings, so a code passed up through any number
 *     of layers still names one condition, lsvd_error_text()'s.
 *   - Non-negative means the outputs are valid to use. A positive value is a success that
 *     carries something the caller must know, and what it carries is the function's contract:
 *       the region mask of lsvd_inverse() and lsvd_solve() (LSVD_REGION_*, lsvd.h);
 *       LSVD_NOT_CONVERGED of the reference solvers (reference.h, servo.h, solve.h), a bit above
 *       the region bits: the Jacobi SVD reached its sweep bound, and the result, from its last
 *       sweep, is degraded but usable;
 *       a controller fault (LSVD_CTRL_ERR_*, controller.h, 1 .. LSVD_CTRL_FAULT_COUNT - 1): from
 *       lsvd_controller_step() and next_path_point() a valid command that stops or holds the
 *       robot, sent on the bus in the Status frame's fault byte; from
 *       lsvd_controller_set_target() the fault a refused target would raise, the controller
 *       going on with the target it had;
 *       the node's LSVD_NODE_SYNC (a SYNC arrived) and LSVD_NODE_FRAME (a frame to send was
 *       copied), node.h;
 *       a count (lsvd_codec_signal_count()) or a completion (lsvd_target_assembler_feed()'s 1).
 *   - Protocol codes (the CiA 301 SDO abort codes, the EMCY codes) are data on the wire, never
 *     the return value of a function of these headers.
 *   - Pointers. The integration API checks its pointer arguments: the controller
 *     (controller.h, next_path_point.h), the node (node.h), the codec (codec.h), the robot's
 *     set-up (robot.h), the solvers' entry points (lsvd_params_init() and
 *     lsvd_inverse() of lsvd.h, solve.h, the inverses of reference.h and servo.h) and the
 *     inverse kinematics of the position (lsvd_ik(), ik.h). A NULL one
 *     there returns LSVD_ERR_ARGUMENT (a step, its fault), a void function given NULL does
 *     nothing, and a function that returns anything else says what it returns for NULL; an
 *     argument whose contract reads "or NULL" takes NULL as a value (lsvd_controller_bind(NULL)
 *     unbinds). The
 *     kernel's building blocks called inside the control cycle (kinematics.h, pose.h, jerk.h,
 *     path.h, lsvd_sincos() and lsvd_sincos6() of real.h, lsvd_svd6() and
 *     lsvd_condition_number(), and the internal helpers) take non-NULL pointers unchecked, and
 *     their contracts say so in these words: "pointers non-NULL, unchecked".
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
#define LSVD_ERR_BASE_AXIS      (-8)  /* joint 1 is not frame 0's z axis (filled by hand) */
#define LSVD_ERR_SHOULDER       (-9)  /* PKS: joint 2 not perpendicular to joint 1 */
#define LSVD_ERR_ELBOW_PARALLEL (-10) /* PKS: joint 3 not parallel to joint 2 */
#define LSVD_ERR_WRIST_POINT    (-11) /* axes 4, 5, 6 do not meet in one point */
#define LSVD_ERR_WRIST_ORTHO    (-12) /* wrist axes not 4 perp. 5 perp. 6 */
#define LSVD_ERR_SCARA_AXES     (-13) /* SCARA: joints 1, 2 not +z or joint 3 not along z */
#define LSVD_ERR_LINK_LENGTH    (-14) /* a link of the arm plane has zero length */
#define LSVD_ERR_PRISMATIC      (-15) /* a prismatic joint where the structure has a revolute one */
#define LSVD_ERR_LIMITS         (-16) /* a joint limit not finite, min > max, speed or accel <= 0 */
/* -17 is not used: the Jacobi SVD at its sweep bound is the positive LSVD_NOT_CONVERGED
 * (reference.h), a usable result */

/* controller.h: lsvd_controller_config_check(), a setting outside its range */
#define LSVD_ERR_SETTING_LOW   (-18) /* below its range (or 0 where a limit must stay on) */
#define LSVD_ERR_SETTING_HIGH  (-19) /* above its range, or looser than the envelope's limit */
#define LSVD_ERR_SETTING_ORDER (-20) /* a pair out of order: servo_hard_stop <= servo_lower */

/* robot.h: the mount of lsvd_robot_finish(), lsvd_robot_from_joints(), lsvd_robot_mount() */
#define LSVD_ERR_MOUNT (-21) /* the mount rotation is not a rotation (orthonormal, det +1) */

/* ik.h: lsvd_ik(), a pose without a solution */
#define LSVD_ERR_IK_UNREACHABLE (-22) /* no configuration of the arm reaches the pose */
#define LSVD_ERR_IK_LIMITS      (-23) /* configurations reach the pose, none within the limits */

/* node.h: lsvd_node_restore_block(), a stored parameter set the node refuses */
#define LSVD_ERR_STORED (-24) /* its size, checksum, layout or a value failed: defaults in force */

#define LSVD_ERR_LAST LSVD_ERR_STORED /* the most negative code */

/*
 * A short English description of a code.
 *   code  in: LSVD_OK, a negative LSVD_ERR_* or a positive LSVD_CTRL_ERR_* (controller.h); any
 *         other int is accepted too (the other positive values are not codes of this space).
 * Returns a static, NUL-terminated string, never NULL: "unknown code" for anything else.
 * Time: one switch, O(1). Memory: no state, reentrant.
 */
const char *lsvd_error_text(int code);

#ifdef __cplusplus
}
#endif

#endif
