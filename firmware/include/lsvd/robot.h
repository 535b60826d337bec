/*
 * lsvd/robot.h: robot models the local SVD inverse applies to, and their presets.
 *
 * A robot is stored as a product of exponentials: for every joint, its axis direction and one point
 * on the axis with all joints at zero, plus the tool frame at zero. Everything is expressed in the
 * robot's frame 0, whose z axis is joint 1 (z0 = [0 0 1], docs/paper.md, frame conventions), in
 * which the structured kinematics (pose.h) and the local inverse (lsvd.h) work. The mount places
 * frame 0 in the world: p_world = M p_0 + t (a rotation M and a translation t, m). Lengths are in
 * m, angles in rad. Two structures are accepted, the two of the paper:
 *
 *   LSVD_PKS    PUMA-type: joint 1 vertical, joint 2 perpendicular to it, joint 3 parallel to
 *               joint 2 (same or opposite sense), joints 4, 5, 6 a spherical wrist with
 *               z3 . z4 = z4 . z5 = 0. Lateral and elbow offsets are allowed (the industrial
 *               6R arms).
 *   LSVD_SCARA  joints 1 and 2 vertical (+z), joint 3 prismatic along +z or -z, spherical wrist
 *               (paper, section 2.5).
 *
 * lsvd_robot_finish() checks the structure and computes the constants the kernel needs once
 * (inverse link lengths, the wrist-cosine relation, the lateral offset, and the angle offsets and
 * constant rotations of the structured kinematics, pose.h), so the 140 Hz path never recomputes
 * them. A robot that fails the check is refused with a code that names the condition.
 *
 * Frames. The fields axis, point, tool_*, wrist_centre and reach_centre are in frame 0. Every
 * Cartesian quantity the integration API takes or gives (solve.h's xdot, the controller's targets,
 * path and status, controller.h and target.h, the node's targets, node.h) is in the world frame;
 * the building blocks of the cycle (kinematics.h, pose.h, lsvd_inverse() of lsvd.h) work in frame
 * 0, and kinematics.h's lsvd_*_to_world() / _from_world() convert at the boundaries: a point by
 * M p + t, a direction, a rotation and each half of a twist [v; w] by M, a Jacobian by
 * J_world = blockdiag(M, M) J_0. A robot whose mount is the identity (robot->mounted false, the
 * presets and every robot built without a mount) has world = frame 0 and no conversion runs.
 * Rule for a robot filled by hand: a mount_rotation left all zero (after a memset) is the
 * identity, and lsvd_robot_finish() writes the identity there; mount_position zero is no
 * translation. lsvd_robot_from_joints() takes a robot in its own base frame with joint 1 along
 * any direction, re-expresses it in frame 0 and folds the rotation into the mount.
 *
 * Memory: everything in one lsvd_robot (its size: docs/api.md#sizes), the structured
 * kinematics' constants (pose.h) included; no allocation, no state outside it. Time: the
 * constructors are O(1) (no loop that depends on data; the presets compare at most six names)
 * and not meant for the control loop.
 */
#ifndef LSVD_ROBOT_H
#define LSVD_ROBOT_H

#include <stdbool.h>
#include <stdint.h>

#include "error.h"
#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_JOINTS 6

/* The default joint acceleration limit is the joint's speed limit over this time (s): a joint
 * reaches its full speed from rest in 0.1 s, of the order of an industrial arm's axes. */
#define LSVD_JOINT_ACCEL_TIME LSVD_R(0.1)

/* The default joint jerk limit is the joint's acceleration limit over this time (s): a joint's
 * acceleration goes from 0 to its limit in 10 ms, at most 0.7 of the limit more or less from
 * one sample to the next at 140 Hz (docs/safety.md says why; an arm's own drives give theirs). */
#define LSVD_JOINT_JERK_TIME LSVD_R(0.01)

typedef enum {
    LSVD_PKS = 0,  /* PUMA-type structure, paper section 2 */
    LSVD_SCARA = 1 /* SCARA with a spherical wrist, paper section 2.5 */
} lsvd_structure;

/* Errors: LSVD_OK or the negative LSVD_ERR_* of error.h: ARGUMENT (NULL, unknown preset name or
 * structure, a non-finite value, a length out of its range), the structure checks
 * AXIS .. LIMITS and MOUNT (a mount rotation that is not a rotation). */

/* The mount rotation's tolerance: |M^T M - I| within it entry by entry, and det M > 0. Looser
 * than the robot file's 1e-6 (its readers refuse more), so that a mount those readers accept, a
 * float's rounding of it and a composition of two (lsvd_robot_mount()) all pass. */
#define LSVD_MOUNT_TOL LSVD_R(1e-5)

/* A constant rotation the structured kinematics multiply by (pose.h): a signed permutation when
 * the robot's twists are multiples of 90 degrees (column j of M is sign[j] times unit vector
 * perm[j], and multiplying by it moves and negates columns, no products), a full matrix
 * otherwise. */
typedef struct {
    real_t m[3][3];
    bool is_permutation;
    uint8_t perm[3];
    bool negate[3];
} lsvd_constant_rotation;

/* The constants of the structured kinematics (pose.h), derived by lsvd_robot_finish(). Angles in
 * rad, lengths in m. The arm plane of the PKS is spanned by u = z0 x z1 and z0; of the SCARA it
 * is the horizontal plane. */
typedef struct {
    bool exact;          /* the structure holds to rounding: lsvd_pose_eval() may use these */
    real_t q1_offset;    /* PKS: z1 = [cos(q1 + q1_offset), sin(q1 + q1_offset), 0] */
    real_t upper_offset; /* arm-plane angle of the upper arm at q = 0 */
    real_t elbow_offset; /* elbow angle (upper arm to forearm) at q = 0 */
    real_t wrist_offset; /* gamma: c5 = z3 . z5 = cos(q5 - gamma) */
    real_t upper;        /* upper-arm length in the arm plane */
    real_t fore;         /* elbow-to-wrist-centre length in the arm plane */
    real_t base[2];      /* x, y of joint 1's axis */
    real_t shoulder_u;   /* PKS: joint 2's axis in the arm plane, along u from joint 1's axis */
    real_t shoulder_z;   /* PKS: its height; SCARA: the wrist centre's height at q3 = 0 */
    real_t lateral;      /* PKS: z1 . (o4 - o0), exactly (lateral_offset is it, or 0 if tiny) */
    bool has_lateral;    /* lateral != 0 */
    bool turn_back;      /* the arm's rotation is Rx (SCARA: Rz) of b - fore_angle, not of b */
    real_t fore_cos;     /* cos and sin of fore_angle, the forearm's arm-plane angle at q = 0 */
    real_t fore_sin;
    lsvd_constant_rotation arm_to_wrist;  /* C: the home wrist frame in the arm's frame */
    lsvd_constant_rotation wrist_to_tool; /* K: the tool frame in the wrist's frame */
    real_t tool_offset[3];                /* o6 - o4 in the wrist's frame */
    int8_t tool_axis; /* 0..2 when tool_offset lies on that axis, -1 otherwise */
} lsvd_structure_constants;

/* A robot model. Set the first block (or use a constructor below), then lsvd_robot_finish(): the
 * derived block is valid only after it returned LSVD_OK, and every other module expects a robot
 * that passed it. Plain data, no pointers: copy it freely. Frames: above (frame 0 unless said). */
typedef struct {
    lsvd_structure structure;
    uint8_t prismatic;            /* bit i set: joint i+1 is prismatic (SCARA joint 3) */
    real_t axis[LSVD_JOINTS][3];  /* joint i+1 axis direction at q = 0 (z_i of the paper) */
    real_t point[LSVD_JOINTS][3]; /* a point on that axis at q = 0, m */
    real_t tool_rotation[3][3];   /* tool frame at q = 0: columns x6, y6, z6 */
    real_t tool_position[3];      /* tool point o6 at q = 0, m */
    real_t q_min[LSVD_JOINTS];    /* joint position limits (rad or m) */
    real_t q_max[LSVD_JOINTS];
    real_t qdot_max[LSVD_JOINTS];   /* joint speed limits (rad/s or m/s), Table III */
    real_t qddot_max[LSVD_JOINTS];  /* joint acceleration limits (rad/s^2 or m/s^2); by default
                                      qdot_max / LSVD_JOINT_ACCEL_TIME */
    real_t qdddot_max[LSVD_JOINTS]; /* joint jerk limits (rad/s^3 or m/s^3); by default
                                       qddot_max / LSVD_JOINT_JERK_TIME */
    real_t mount_rotation[3][3];    /* M, world <- frame 0: columns x0, y0, z0 in the world;
                                       all zero: the identity (written so by finish) */
    real_t mount_position[3];       /* t: frame 0's origin in the world, m */

    /* Derived by lsvd_robot_finish(); the kernel reads only these and the factors. */
    bool mounted;            /* the mount is not exactly the identity: conversions run */
    int8_t mount_turn[3];    /* column j of M is sign * unit vector |v|-1 for v = mount_turn[j]
                                (+-1..3) when M is exactly a signed permutation; all 0 otherwise */
    real_t wrist_centre[3];  /* o4 at q = 0 */
    real_t inv_upper;        /* 1 / upper-arm length in the arm plane (Omega_4) */
    real_t inv_fore;         /* 1 / elbow-to-wrist-centre length */
    real_t neg_inv_fore;     /* -1 / elbow-to-wrist-centre length */
    real_t lateral_offset;   /* PKS: z1 . (o4 - o0); 0 on the paper's skeleton */
    bool has_lateral_offset; /* true when |lateral_offset| is not negligible */
    int8_t fore_sign;        /* PKS: +1 when z2 = z1, -1 when z2 = -z1 */
    int8_t lift_sign;        /* SCARA: +1 when joint 3 moves along +z, -1 along -z */
    real_t wrist_cos_a;      /* z3 . z5 = wrist_cos_a cos q5 + wrist_cos_b sin q5 */
    real_t wrist_cos_b;
    real_t reach_centre[3];              /* the tool point is always within reach_radius of */
    real_t reach_radius;                 /* this point (a bound, for rejecting targets) */
    lsvd_structure_constants structured; /* the structured kinematics' constants (pose.h) */
} lsvd_robot;

/*
 * Check the structure of a robot whose structure, prismatic, axis, point, tool, limit and mount
 * fields are set (frame 0: joint 1 along +z), and compute the derived fields. May be called
 * again after the limits or the mount are changed.
 *   robot  in/out: not NULL. An all-zero mount_rotation is replaced by the identity.
 * Returns LSVD_OK, or the code of the first failed check: LSVD_ERR_ARGUMENT (NULL, an unknown
 * structure, a non-finite axis, point, tool position or mount), _AXIS, _LIMITS, _MOUNT (the mount
 * rotation not orthonormal to LSVD_MOUNT_TOL, or a reflection), _BASE_AXIS (joint 1 not +z:
 * lsvd_robot_from_joints() takes any direction), _PRISMATIC, _WRIST_ORTHO, _WRIST_POINT,
 * _SHOULDER, _ELBOW_PARALLEL, _SCARA_AXES or _LINK_LENGTH. Tolerances: 1e-4 on directions,
 * 1e-5 m on points and lengths; the tool rotation is not checked. robot->mounted is set when
 * the mount is not exactly the identity. On error the derived fields may be partly written: do
 * not use the robot. O(1), stack only.
 */
int lsvd_robot_finish(lsvd_robot *robot);

/*
 * A robot from its joints as a robot file gives them (docs/api.md#robot-from-joints): every
 * direction and point in the robot's own base frame at q = 0, joint 1's axis any direction.
 *   robot          out: overwritten and finished (on an argument error, untouched).
 *   structure      in: LSVD_PKS or LSVD_SCARA.   prismatic  in: bit i, joint i+1 prismatic.
 *   axis           in: joint i+1's axis direction in axis[3 i .. 3 i + 2], finite, of any
 *                  length above 1e-6 (normalised here).
 *   point          in: a point on that axis in point[3 i .. 3 i + 2], m, finite.
 *   tool_rotation  in: the tool frame at q = 0, row-major 3x3 (columns x6 y6 z6), finite (not
 *                  checked further).
 *   tool_position  in: the tool point at q = 0, m, finite.
 *   mount_rotation in, or NULL (the identity): the base frame in the world, world <- base,
 *                  row-major 3x3, a rotation (orthonormal to LSVD_MOUNT_TOL, det +1).
 *   mount_position in, or NULL (zero): the base frame's origin in the world, m, finite.
 * Flat arrays, as lsvd_robot_from_dh()'s transforms: C99 passes a real_t[6][3] to a const
 * parameter only through a cast.
 * Frame 0 is the base frame turned by B, the rotation that takes joint 1's axis a to +z: the
 * identity when a is exactly +z; otherwise, for a_z >= 0 the shortest turn about a x z, and for
 * a_z < 0 first Rx(pi) (a -> [a_x, -a_y, -a_z]) and then the shortest turn, so that the turn's
 * 1 / (1 + a_z) never cancels and B is exact for a = -z (B = Rx(pi)). The axes, points and tool
 * are stored as B times them and the mount as M B^T, t: the world-frame kinematics are the
 * base-frame ones placed by the mount given. Limits: +-pi, 5 rad/s (m/s), 50 and 5000 per s^2 and s^3 on every joint;
 * set them and call lsvd_robot_finish() again.
 * Returns LSVD_OK, LSVD_ERR_ARGUMENT (a NULL robot, axis, point or tool, a non-finite value;
 * robot untouched), LSVD_ERR_AXIS (an axis of length 1e-6 or less; untouched), LSVD_ERR_MOUNT
 * (untouched) or a code of lsvd_robot_finish(). O(1), stack only.
 */
int lsvd_robot_from_joints(lsvd_robot *robot, lsvd_structure structure, uint8_t prismatic,
                           const real_t axis[3 * LSVD_JOINTS], const real_t point[3 * LSVD_JOINTS],
                           const real_t tool_rotation[9], const real_t tool_position[3],
                           const real_t mount_rotation[9], const real_t mount_position[3]);

/*
 * Place a finished robot in a new world frame: its world frame so far (the base frame of a robot
 * built without a mount) sits at rotation, position in the new one, so the mount becomes
 * (rotation, position) after the old one: M' = rotation M, t' = rotation t + position.
 *   robot     in/out: finished; re-finished.
 *   rotation  in: world' <- world, row-major 3x3, a rotation (orthonormal to LSVD_MOUNT_TOL,
 *             det +1).
 *   position  in: the old world's origin in the new one, m, finite.
 * Returns LSVD_OK, LSVD_ERR_ARGUMENT (NULL, a non-finite value), LSVD_ERR_MOUNT (robot untouched
 * on both; the robot's own mount refused: its code) or a code of lsvd_robot_finish(). O(1), stack
 * only.
 */
int lsvd_robot_mount(lsvd_robot *robot, const real_t rotation[9], const real_t position[3]);

/*
 * The paper's PUMA-type skeleton (docs/paper.md, frame conventions), arm horizontal along +y at
 * q = 0: shoulder height l1, upper arm l2, forearm l3bar = l3 + l4, wrist-to-tool l5, all m.
 *   robot  out: overwritten and finished.
 *   l1 finite; l2 and l3bar finite and > 0; l5 finite and >= 0.
 * Limits: +-pi rad, 5 rad/s, 50 rad/s^2 and 5000 rad/s^3 on every joint; adjust and re-finish. Returns LSVD_OK,
 * LSVD_ERR_ARGUMENT (NULL, a length out of its range; robot untouched) or a code of
 * lsvd_robot_finish() (LSVD_ERR_LINK_LENGTH for l2 or l3bar below 1e-5 m). O(1), stack only.
 */
int lsvd_robot_pks(lsvd_robot *robot, real_t l1, real_t l2, real_t l3bar, real_t l5);

/*
 * SCARA of paper section 2.5, both links along +x at q = 0: height d1 of the wrist centre at
 * q3 = 0, links l1 and l2, wrist-to-tool l5 (tool pointing down), all m; joint 3 prismatic
 * along +z. d1 finite; l1, l2 finite and > 0; l5 finite and >= 0. Limits, results and bounds as
 * lsvd_robot_pks() (joint 3 too: +-pi m and 5 m/s).
 */
int lsvd_robot_scara(lsvd_robot *robot, real_t d1, real_t l1, real_t l2, real_t l5);

/* One joint of a standard Denavit-Hartenberg table: frame i-1 -> i is
 * Rz(theta) Tz(d) Tx(a) Rx(alpha) with theta = q + offset (revolute) or d = d + q (prismatic).
 * All four reals must be finite. */
typedef struct {
    real_t d;      /* m */
    real_t a;      /* m */
    real_t alpha;  /* rad */
    real_t offset; /* rad: theta at q = 0 */
    bool prismatic;
} lsvd_dh_joint;

/* A robot from a standard DH table. base (world <- DH frame 0) and tool (frame 6 <- tool frame)
 * are row-major 4x4 homogeneous transforms, or NULL for the identity; the tool point is the
 * origin of the tool frame (frame 6 by default). The chain is evaluated in the world frame and
 * built as lsvd_robot_from_joints() builds it: a base that keeps joint 1 along the world's +z
 * (translations and rotations about z) gives the identity mount and the world as frame 0; a
 * base that tilts it (a wall or ceiling mount; its rotation part must be a rotation) is folded
 * into the mount. The structure is LSVD_SCARA when joint 3 is prismatic, LSVD_PKS
 * otherwise, and lsvd_robot_finish() checks the family: joint 1 perp. joint 2, joint 2 parallel
 * to joint 3, axes 4, 5, 6 meeting in one point with 4 perp. 5 perp. 6. Limits default to
 * +-pi, 5 rad/s, 50 rad/s^2 and 5000 rad/s^3. Translations of base and tool in m.
 * Returns LSVD_OK, LSVD_ERR_ARGUMENT (robot or dh NULL, a non-finite value in base or tool:
 * robot untouched; a non-finite DH value: robot already cleared) or a code of
 * lsvd_robot_finish(). O(1): seven 4x4 products; stack only (three 4x4 matrices).
 */
int lsvd_robot_from_dh(lsvd_robot *robot, const lsvd_dh_joint dh[LSVD_JOINTS],
                       const real_t base[16], const real_t tool[16]);

/* Presets by name: "irb2000", "zebra0", "scara", "puma560", "irb140", "kr5" (docs/algorithm.md
 * gives the figures and their sources), with their own joint limits (Table III speeds for the
 * skeletons irb2000 and zebra0; accelerations qdot_max / LSVD_JOINT_ACCEL_TIME, jerks qddot_max / LSVD_JOINT_JERK_TIME). robot out, finished; name in, NUL-terminated.
 * Returns LSVD_OK, or LSVD_ERR_ARGUMENT for a NULL robot or name or an unknown name (robot
 * untouched); the shipped tables pass every check. O(number of presets), stack only. */
int lsvd_robot_preset(lsvd_robot *robot, const char *name);

/* Name of a preset by index (0, 1, ...): a static string, or NULL for a negative index or one
 * past the last preset (for listing). O(1), no state. */
const char *lsvd_robot_preset_name(int index);

/* The home pose of a preset, where a simulated robot starts: degrees for revolute joints, metres
 * for a prismatic one (the caller converts; lsvd_robot.prismatic says which). The skeletons'
 * home is the paper's q0 = (0, 120, -60, 0, 0, 0) deg. Returns LSVD_OK, or LSVD_ERR_ARGUMENT for
 * a NULL q_home or an unknown name (q_home untouched). O(number of presets), no state. */
int lsvd_robot_preset_home(const char *name, real_t q_home[LSVD_JOINTS]);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_ROBOT_H */
