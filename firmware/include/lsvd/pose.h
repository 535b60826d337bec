/*
 * lsvd/pose.h: structured kinematics, what one control sample needs and nothing more.
 *
 * Every robot the inverse applies to shares one structure (robot.h): joint 1 about z0, joints 2
 * and 3 parallel and perpendicular to it (the SCARA: 1 and 2 vertical, 3 sliding), a spherical
 * wrist. lsvd_pose_eval() uses it instead of the product of exponentials of kinematics.h:
 *
 *   - the arm plane: one sin/cos of q1 gives z1 = [c1 s1 0]; one of q2 + (upper-arm offset)
 *     gives the upper arm's direction (ca, sa); one of (elbow offset) +- q3 the elbow's (ce, se);
 *     the forearm's direction (cb, sb) by the angle-sum formulas; the wrist centre o4
 *     from the two link lengths (eq. 12's quantities, read directly);
 *   - the orientation as a chain of rotations about known axes: Rz(q1) Rx(b) for the arm, a
 *     constant C to the home wrist frame, then Rx(q4) Ry(q5 - gamma) Rx(q6) and a constant K to
 *     the tool frame. A rotation about a frame's own axis touches two of its columns,
 *     and C and K, signed permutations for twists of 0, +-90 and 180 degrees, move and negate
 *     columns without products. z3, z4 and z5 are columns met on the way;
 *   - h = o6 - o4 is one column scaled (the tool point on joint 6's axis), o6 = o4 + h.
 *
 * lsvd_robot_finish() derives the constants (robot.h, lsvd_structure_constants) and sets
 * `structured.exact` when the structure holds to rounding (64 units in the last place of the
 * directions, the wrist axes through one point). Otherwise lsvd_pose_eval() falls back to
 * lsvd_pose_eval_generic(): the product of exponentials (kinematics.h) and lsvd_factorise(), which
 * tests use as the reference (agreement to 1e-12 in double, float rounding in float).
 *
 * Time: fixed, one lsvd_sincos6 (real.h: the six angles' sines and cosines together; on the
 * SCARA the first angle is 0) and straight-line arithmetic; a robot whose twists are not
 * multiples of 90 degrees adds two full 3x3 products, a tool point off joint 6's axis a
 * rotation of h. The flops of each function on every preset, counted by `make flops`:
 * docs/algorithm.md#calls. Memory: no allocation, no state; the caller owns the lsvd_pose.
 *
 * Frames: everything here is in the robot's frame 0 (robot.h, frames), whose z is joint 1's axis;
 * kinematics.h's lsvd_*_to_world() give the world's.
 *
 * Integration: once per sample, lsvd_pose_eval() -> lsvd_inverse(pose.factors) (lsvd.h); for a
 * batch, lsvd_pose_angles() of several samples, their sines and cosines in one loop, then
 * lsvd_pose_eval_factors_sincos() of each. These are building blocks of the cycle (error.h):
 * pointers non-NULL, unchecked, and robot finished.
 */
#ifndef LSVD_POSE_H
#define LSVD_POSE_H

#include "kinematics.h"
#include "real.h"
#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The arm's levers for the twist (m): the wrist centre from joint 1's axis in x and y, and from
 * the arm plane's two joints: for the PKS joints 2 and 3, along (u, z) with u = z0 x z1; for the
 * SCARA joints 1 and 2, along (x, y), so that there rx = du and ry = dz. */
typedef struct {
    real_t rx, ry; /* o4 - o0, x and y */
    real_t du, dz; /* o4 - o1 (SCARA: o4 - o0) in the arm plane */
    real_t fu, fz; /* o4 - o2 (SCARA: o4 - o1) in the arm plane: the forearm */
} lsvd_arm_plane;

/* One sample's kinematics: the tool pose, the wrist centre, the factors of the inverse. */
typedef struct {
    real_t o4[3];         /* wrist centre, frame 0 (robot.h), m; as every field here */
    real_t o6[3];         /* tool point, m */
    real_t tool[3][3];    /* tool rotation, columns x6 y6 z6 */
    lsvd_arm_plane plane; /* for the twist */
    lsvd_factors factors; /* for lsvd_inverse(), every field written */
} lsvd_pose;

/*
 * The pose and factors at q, by the structured kinematics when robot->structured.exact, by
 * lsvd_pose_eval_generic() otherwise (the same results to rounding on a robot that is exact).
 *   robot  in: finished.   q  in: joint positions (rad; m for a prismatic joint), finite.
 *   eps    in: the singular-region bound for the region codes (as lsvd_factorise()).
 *   pose   out: every field written.
 * No return value, no checks. Time and memory: above.
 */
void lsvd_pose_eval(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t eps,
                    lsvd_pose *pose);

/*
 * The same without the tool rotation, for a caller that needs only the factors (lsvd_solve(), a
 * batch of inverses): pose->tool is unspecified, every other field written as by
 * lsvd_pose_eval() and equal to its. Skips the rotation by q6 where the tool point is
 * on joint 6's axis, and the constant K. Arguments, time and memory as lsvd_pose_eval().
 */
void lsvd_pose_eval_factors(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t eps,
                            lsvd_pose *pose);

/*
 * lsvd_pose_eval_factors() in two parts, for a caller that evaluates many configurations and
 * takes their sines and cosines together in a wider vector unit than six angles fill (a host's
 * batch): lsvd_pose_eval_factors(robot, q, eps, pose) is exactly
 *     lsvd_pose_angles(robot, q, angle);
 *     lsvd_sincos6(angle, sn, cs);
 *     lsvd_pose_eval_factors_sincos(robot, q, sn, cs, eps, pose);
 * and any sines and cosines bit for bit lsvd_sincos's of those angles give the same pose.
 *   angle   out: the six angles (rad) whose sines and cosines the pose takes.
 *   sn, cs  in: their sines and cosines; not read for a robot whose structure is not exact
 *           (the generic kinematics take q).
 * Other arguments as lsvd_pose_eval(). Time: lsvd_pose_angles a few additions, fixed;
 * lsvd_pose_eval_factors_sincos that of lsvd_pose_eval_factors() less the sines and cosines
 * (docs/algorithm.md#calls).
 */
void lsvd_pose_angles(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t angle[6]);
void lsvd_pose_eval_factors_sincos(const lsvd_robot *robot, const real_t q[LSVD_JOINTS],
                                   const real_t sn[6], const real_t cs[6], real_t eps,
                                   lsvd_pose *pose);

/*
 * The same by the product of exponentials: lsvd_frames_eval() then lsvd_factorise(). Arguments
 * as lsvd_pose_eval(). Time: fixed, six sin/cos pairs and many times the flops of
 * lsvd_pose_eval() (docs/algorithm.md#calls). Kept as the reference and the fallback.
 */
void lsvd_pose_eval_generic(const lsvd_robot *robot, const real_t q[LSVD_JOINTS], real_t eps,
                            lsvd_pose *pose);

/*
 * The tool twist J qdot at the pose (eq. 2), from the structure, in its two blocks (eq. 4): the
 * angular velocity w = J21 qdot_a + J22 qdot_w = sum z_i qdot_i, the wrist centre's velocity
 * v_o4 = J11 qdot_a from the arm's levers (lsvd_arm_plane), and v = v_o4 + w x h.
 * lsvd_pose_twist() takes both blocks from qdot. lsvd_pose_twist_given() takes one of them from
 * a twist xdot = [v; w] that the caller knows the step to have in that block (as the local
 * inverse's is exact where its block is outside the singular regions):
 *   LSVD_TWIST_GIVEN_NONE          both from qdot (xdot unused, may be NULL): lsvd_pose_twist;
 *   LSVD_TWIST_GIVEN_ANGULAR       w = xdot's w, v_o4 from qdot;
 *   LSVD_TWIST_GIVEN_WRIST_CENTRE  v_o4 = xdot's v_w = v - w x h, w from qdot, so that
 *                                  v = xdot's v + (w - xdot's w) x h.
 *   robot, pose  in: as evaluated.   qdot  in: joint rates.   twist  out: [v; w], m/s and rad/s.
 * Exact for a robot whose structure is exact; within the structure's tolerances otherwise.
 * No checks. Time: fixed; less given a block than from qdot alone (docs/algorithm.md#calls).
 * Memory: stack only.
 */
#define LSVD_TWIST_GIVEN_NONE         0
#define LSVD_TWIST_GIVEN_ANGULAR      1
#define LSVD_TWIST_GIVEN_WRIST_CENTRE 2
void lsvd_pose_twist(const lsvd_robot *robot, const lsvd_pose *pose, const real_t qdot[LSVD_JOINTS],
                     real_t twist[6]);
void lsvd_pose_twist_given(const lsvd_robot *robot, const lsvd_pose *pose,
                           const real_t qdot[LSVD_JOINTS], const real_t xdot[6], int given,
                           real_t twist[6]);

/*
 * The velocity product Jdot qdot at the pose, the term of the second-order CLIK (eq. 19) that
 * the joints' motion adds to the tool's acceleration with qddot = 0: the tool point's classical
 * acceleration and the angular one. With w_j = z_j qdot_j (0 for a prismatic joint), the
 * angular velocity of link j omega_j = w_0 + .. + w_j, and c_j joint j's share of the tool's
 * velocity (z_j x (o6 - o_j) qdot_j, or z_j qdot_j for a prismatic joint), the derivatives
 * zdot_j = omega_{j-1} x z_j and d/dt (z_j x (o6 - o_j)) = omega_{j-1} x (z_j x (o6 - o_j)) +
 * z_j x (sum_{i >= j} c_i) (Jacobi's identity) sum to
 *   Jdot qdot = [ sum_j (omega_{j-1} + omega_j) x c_j ;  sum_j omega_{j-1} x w_j ],
 * a prismatic joint's 2 omega_{j-1} x c_j its Coriolis term. Computed as the structure has it:
 * the wrist axes pass through o4, so o4's acceleration takes the arm joints' terms alone, and
 * the tool point, fixed in link 6 at h = o6 - o4, adds alpha x h + omega x (omega x h) (alpha
 * the angular part above, omega the tool's angular velocity). The axes and levers are
 * lsvd_pose_twist's (z0, z1 = [c1 s1 0], the wrist's z3 z4 z5, h).
 *   robot, pose  in: as evaluated (lsvd_pose_eval or _generic).   qdot  in: joint rates.
 *   out          out: [a; alpha], m/s^2 and rad/s^2, frame 0 (robot.h's lsvd_*_to_world turn
 *                it to the world's: a mount is fixed, so the derivative turns as a vector).
 * Exact for a robot whose structure is exact; within the structure's tolerances otherwise.
 * No checks. Time: fixed, six joints' cross products (docs/algorithm.md#calls). Memory: stack
 * only.
 */
void lsvd_pose_jdot_qdot(const lsvd_robot *robot, const lsvd_pose *pose,
                         const real_t qdot[LSVD_JOINTS], real_t out[6]);

/*
 * Derive robot->structured from a robot whose structure checks passed (called by
 * lsvd_robot_finish(); exact is false when the structure holds only to the checks' tolerances).
 * O(1), stack only.
 */
void lsvd_pose_prepare(lsvd_robot *robot);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_POSE_H */
