#include "lsvd/error.h"

#include "lsvd/controller.h"

/* The codes are defined in error.h (negative) and controller.h (positive faults); a test checks
 * that every one of them has a text of its own. Other positive values (a region mask,
 * LSVD_NOT_CONVERGED) are the contracts of their functions, not codes of this space. */
const char *lsvd_error_text(int code)
{
    switch (code) {
    case LSVD_OK:
        return "ok";
    case LSVD_ERR_ARGUMENT:
        return "invalid argument (NULL, an unknown name, or a value outside its domain)";
    case LSVD_ERR_ELBOW_RESTRICTED:
        return "the elbow-restricted inverse was called inside the elbow region";
    case LSVD_ERR_RANGE:
        return "a value does not fit its field on the wire";
    case LSVD_ERR_NOT_FINITE:
        return "NaN or infinity where a number is encoded";
    case LSVD_ERR_LENGTH:
        return "the frame's length is not its message's";
    case LSVD_ERR_QUATERNION:
        return "not a unit quaternion (or not a rotation matrix)";
    case LSVD_ERR_AXIS:
        return "a joint axis direction is not a unit vector";
    case LSVD_ERR_BASE_AXIS:
        return "joint 1 is not frame 0's z axis (z0 = [0 0 1]; lsvd_robot_from_joints takes any "
               "direction)";
    case LSVD_ERR_SHOULDER:
        return "joint 2 is not perpendicular to joint 1";
    case LSVD_ERR_ELBOW_PARALLEL:
        return "joint 3 is not parallel to joint 2";
    case LSVD_ERR_WRIST_POINT:
        return "wrist axes 4, 5 and 6 do not meet in one point";
    case LSVD_ERR_WRIST_ORTHO:
        return "wrist axes are not 4 perpendicular to 5 perpendicular to 6";
    case LSVD_ERR_SCARA_AXES:
        return "SCARA: joints 1 and 2 must be +z and joint 3 must move along z";
    case LSVD_ERR_LINK_LENGTH:
        return "a link of the arm plane has zero length";
    case LSVD_ERR_PRISMATIC:
        return "a prismatic joint where the structure needs a revolute one (or the reverse)";
    case LSVD_ERR_LIMITS:
        return "a joint limit is not finite, min > max, or a speed or acceleration limit is not "
               "positive";
    case LSVD_ERR_SETTING_LOW:
        return "a controller setting is below its range (or 0 where a limit must stay on)";
    case LSVD_ERR_SETTING_HIGH:
        return "a controller setting is above its range, or looser than its envelope allows";
    case LSVD_ERR_SETTING_ORDER:
        return "a pair of controller settings is out of order (servo_hard_stop <= servo_lower)";
    case LSVD_ERR_MOUNT:
        return "the mount rotation is not a rotation (not orthonormal to 1e-5, or a reflection)";
    case LSVD_ERR_IK_UNREACHABLE:
        return "no configuration of the arm reaches the pose (beyond its reach)";
    case LSVD_ERR_IK_LIMITS:
        return "configurations reach the pose, but none within the joint limits";
    case LSVD_ERR_STORED:
        return "a stored parameter set refused (size, checksum, layout or a value): defaults";
        /* the controller's step faults (positive) */

    case LSVD_CTRL_ERR_NOT_CONFIGURED:
        return "controller not configured";
    case LSVD_CTRL_ERR_INVALID_INPUT:
        return "invalid input (NULL, or NaN or Inf in current_angle)";
    case LSVD_CTRL_ERR_JOINT_LIMIT:
        return "current_angle outside the joint position limits";
    case LSVD_CTRL_ERR_TARGET_TIMEOUT:
        return "no streamed target (none yet, or timed out)";
    case LSVD_CTRL_ERR_SOLVER:
        return "the inverse kinematics refused the configuration";
    case LSVD_CTRL_ERR_NUMERIC:
        return "a non-finite joint rate was computed";
    case LSVD_CTRL_ERR_INVALID_TARGET:
        return "invalid target (NaN or Inf, or not a rotation)";
    case LSVD_CTRL_ERR_TARGET_UNREACHABLE:
        return "target outside the robot's reach";
    case LSVD_CTRL_ERR_TARGET_JUMP:
        return "target farther than target_jump_max from the tool";
    case LSVD_CTRL_ERR_TARGET_FEEDFORWARD:
        return "target feed-forward above the tool speed limits";
    case LSVD_CTRL_ERR_TARGET_TURN:
        return "target turned more than target_turn_max from the tool";
    case LSVD_CTRL_ERR_FORCE_LIMIT:
        return "end-effector force, torque or force rate above its limit";
    case LSVD_CTRL_ERR_FORCE_SENSOR:
        return "force sensor fault (not finite, saturated, frozen or a jump)";
    default:
        return "unknown code";
    }
}
