/*
 * lsvd/ik.h: closed-form position inverse kinematics of the structured family (robot.h): every
 * joint configuration that puts the tool frame at a given pose, within the joint limits.
 *
 * It inverts the structured forward map of pose.h step by step (docs/algorithm.md#ik):
 *   - the wrist centre o4 = p - R K^T d from the tool pose (R, p), K and d the constant tool
 *     rotation and offset in the wrist's frame (lsvd_structure_constants);
 *   - the arm. PKS: joint 1 from o4's horizontal position and the lateral offset,
 *     (x, y) = Rz(q1 + q1_offset) (lateral, r_u), two signs of r_u (the shoulder); then the
 *     two-link arm of the arm plane (upper, fore) reaching (r_u - shoulder_u, z - shoulder_z),
 *     two signs of the elbow's sine. SCARA: the two-link arm in the horizontal plane, two
 *     elbows, and the quill q3 from the height;
 *   - the wrist: M = (Rz Rx C)^T R K^T = Rx(q4) Ry(q5 - gamma) Rx(q6), an x-y-x Euler
 *     decomposition with two solutions, (q4, q5, q6) and (q4 + pi, 2 gamma - q5, q6 + pi).
 * So at most 2 x 2 x 2 = 8 solutions for the PKS and 2 x 2 = 4 for the SCARA (a full
 * roll-pitch-roll wrist, so its flip exists; the preset's joint 5 range is symmetric, so both
 * are within its limits).
 *
 * Each solution carries its configuration flags (LSVD_IK_*, below), lies within the joint limits
 * (a revolute joint takes the 2 pi shift within its limits nearest q_near, or nearest 0 without
 * q_near; a configuration with no shift within the limits of one of its joints is dropped), and
 * the solutions come nearest to q_near first (the squared joint distance, rad^2 and m^2), equal
 * distances and every solution without q_near in the configuration order, flags & 7
 * ascending (front before back, elbow up (SCARA right) before down (left), no flip before flip).
 *
 * Singular poses, where two configurations meet, give the one solution there, flagged:
 *   - the wrist (sin(q5 - gamma) = 0, axes 4 and 6 aligned): only q4 + q6 (or q4 - q6) is
 *     determined; q4 is kept from q_near (0 without), q6 takes the rest, no flip;
 *   - the shoulder (r_u = 0: the wrist centre on the cylinder of radius |lateral| about joint 1's
 *     axis; without a lateral offset on that axis, where q1 is free and kept from q_near);
 *   - the elbow (the arm stretched or folded, sin e = 0); and the wrist centre on joint 2's axis
 *     (SCARA: joint 1's), reachable only with equal link lengths, where q2 (SCARA q1) is kept
 *     from q_near.
 * Within a band of a singularity the pose counts as singular: 16 units in the last place of the
 * reach radius for the arm's lengths (where the two solutions meet to second order, so that the
 * position error this costs is of the band's order), 256 of sin(q5 - gamma) for the wrist (its
 * rounding carries the arm's; the rotation error is of the band's order). Near an arm
 * singularity the arm's angles round worse, and a wrist meant singular may come out as two
 * solutions, exact, with q4 set by the rounding.
 *
 * A robot whose structure is not exact (robot->structured.exact false: it holds only to
 * lsvd_robot_finish()'s tolerances) is solved by the closed form of its structured constants
 * (the exact robot nearest it), its arm's reach widened by the structure's tolerance; then each
 * solution is refined by Newton's method on the product of exponentials (kinematics.h, at most
 * LSVD_IK_NEWTON_STEPS steps), kept if it then meets the pose to LSVD_IK_ACCEPT and is not one
 * kept before, and flagged LSVD_IK_REFINED. Refining rather than refusing: away from the
 * singularities the closed form is within the structure's tolerance of the answer, where
 * Newton's method converges in a few steps, and a robot built from a measured DH table is
 * rarely exact. Within the square root of that tolerance (relative) of a shoulder or elbow
 * singularity, where two solutions meet and Newton's method converges slowly, such a robot may
 * lose solutions there, or all of them (LSVD_ERR_IK_UNREACHABLE).
 *
 * Time: fixed bounds, no loop that depends on data. The closed form: at most two shoulder and
 * four arm solutions, each a few square roots and divisions and three atan2; per arm within its
 * joint limits, the wrist's square root and division and its solutions' atan2 (three each);
 * per revolute joint a floor; an insertion sort of at most eight; a sine and cosine only for
 * an angle kept at a singular pose. The flops per preset: docs/algorithm.md#calls. A robot
 * that is not exact adds, per solution, at most
 * LSVD_IK_NEWTON_STEPS + 1 evaluations of lsvd_frames_eval() and LSVD_IK_NEWTON_STEPS of
 * lsvd_jacobian() and a 6x6 Cholesky solve. Memory: stack only (with Newton an lsvd_frames and
 * two 6x6 matrices), no state; the caller owns the solutions.
 *
 * Integration: the pose is in the world frame (robot.h, frames: the mount's; frame 0 for a robot
 * without a mount), as the controller's targets are, and is turned into frame 0 first; the call
 * is not meant for the control cycle (a target's joint configuration, a start pose).
 * An entry point of the integration API (error.h): pointers checked.
 */
#ifndef LSVD_IK_H
#define LSVD_IK_H

#include <stdint.h>

#include "error.h"
#include "real.h"
#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_IK_MAX_SOLUTIONS 8

/* The configuration flags of a solution. The low three bits are the configuration, the order
 * of solutions without q_near: */
#define LSVD_IK_WRIST_FLIP 0x01u /* sin(q5 - gamma) < 0 (gamma: the wrist offset, robot.h) */
/* PKS, with e the elbow's angle (lsvd_factors' ce, se) and r_u the wrist centre's distance along
 * u = z0 x z1 from joint 1's axis: down is sin e r_u > 0 (r_u = 0: sin e > 0), the elbow below the
 * line from joint 2's axis to the wrist centre for an arm reaching out from joint 1's axis. */
#define LSVD_IK_ELBOW_DOWN 0x02u
/* SCARA, e the elbow's angle from link 1 to link 2 about +z: left is sin e < 0, the elbow to the
 * left of the line from joint 1's axis to the wrist centre seen from above (the same bit). */
#define LSVD_IK_ELBOW_LEFT    0x02u
#define LSVD_IK_SHOULDER_BACK 0x04u /* PKS: r_u < 0, the arm reaching over behind joint 1's axis */
/* Singular and refined solutions (informative, not part of the order): */
#define LSVD_IK_WRIST_SINGULAR    0x08u /* q4 kept from q_near, no flip solution */
#define LSVD_IK_ELBOW_SINGULAR    0x10u /* stretched or folded: one elbow solution */
#define LSVD_IK_SHOULDER_SINGULAR 0x20u /* r_u = 0: one shoulder solution */
#define LSVD_IK_REFINED           0x40u /* not exact: refined by Newton's method */
#define LSVD_IK_CONFIGURATION     0x07u /* the configuration's bits */

/* Newton steps at most per solution of a robot that is not exact, and the pose error it must
 * reach: LSVD_IK_ACCEPT m per m of reach radius (plus one) in position, LSVD_IK_ACCEPT rad in
 * orientation. */
#define LSVD_IK_NEWTON_STEPS 10
#define LSVD_IK_ACCEPT       (LSVD_R(64.0) * LSVD_EPSILON)

/* The rotation given must be orthonormal to this (every entry of R^T R - I), with det R > 0. */
#define LSVD_IK_ROTATION_TOL LSVD_R(1e-5)

/* One solution: the joint positions and their configuration flags. */
typedef struct {
    real_t q[LSVD_JOINTS]; /* rad (m for the SCARA's joint 3), within the joint limits */
    uint8_t flags;         /* LSVD_IK_* */
} lsvd_ik_solution;

/*
 * Every joint configuration, within the joint limits, that puts the tool frame at the pose.
 *   robot     in: finished (robot.h), not NULL.
 *   rotation  in: the tool frame's rotation in the world frame, row-major (rotation[3 r + c]),
 *             columns x6 y6 z6 (kernel.forward's); finite,
 *             orthonormal to LSVD_IK_ROTATION_TOL, det > 0. Not NULL.
 *   position  in: the tool point o6 in the world frame, m; finite. Not NULL.
 *   q_near    in: rad (m), finite, or NULL: the configuration the solutions are ordered by
 *             and the 2 pi shifts chosen near (NULL: near 0, in the configuration order); its
 *             q4 is the singular wrist's (its q1 the singular shoulder's, q2 the folded arm's).
 *   out       out: LSVD_IK_MAX_SOLUTIONS slots, the first *count written. Not NULL.
 *   count     out: the number of solutions, 0 .. LSVD_IK_MAX_SOLUTIONS (0 on any error).
 * Returns LSVD_OK (*count >= 1), or with *count = 0 (when count is not NULL) and out's slots
 * unspecified:
 *   LSVD_ERR_ARGUMENT        a NULL pointer, a non-finite value;
 *   LSVD_ERR_QUATERNION      rotation is not a rotation (not orthonormal, or a reflection);
 *   LSVD_ERR_IK_UNREACHABLE  no configuration reaches the pose (the wrist centre beyond the
 *                            arm's reach, or nearer joint 1's axis than the lateral offset, or
 *                            inside the inner radius |upper - fore|; for a robot that is not
 *                            exact, also no solution refined to LSVD_IK_ACCEPT);
 *   LSVD_ERR_IK_LIMITS       configurations reach it (for a robot that is not exact: refined
 *                            to it), none within the joint limits (the SCARA's quill beyond
 *                            its stroke among them).
 * Time and memory: above.
 */
int lsvd_ik(const lsvd_robot *robot, const real_t rotation[9], const real_t position[3],
            const real_t q_near[LSVD_JOINTS], lsvd_ik_solution out[LSVD_IK_MAX_SOLUTIONS],
            int *count);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_IK_H */
