/*
 * lsvd/controller.h: the Cartesian controller behind the paper's next_path_point().
 *
 * Every sample: forward kinematics at current_angle; the tracking error e = [p_d - p; e_o],
 * e_o = theta k the logarithm of R_e = R_d R^T, the rotation (angle theta in [0, pi] about the
 * unit axis k, frame 0) that takes the tool to its target (kinematics.h, lsvd_rotation_log); the
 * commanded tool velocity xdot = xdot_d + K e, shaped by the Cartesian limits (below). So K e_o
 * has the gain K at every angle: Chiaverini's 1/2 (n x n_d + s x s_d + a x a_d) = sin(theta) k,
 * which e_o equals to first order, loses it past 90 degrees and vanishes at a half turn, where
 * e_o = +-pi k takes the axis's component of largest magnitude positive (lsvd_rotation_log).
 * qdot from the selected method (local SVD inverse, its elbow-restricted variant, DLSI, the SVD
 * pseudo-inverse, damped least squares, the Servo-style scaling or singular-value filtering);
 * the per-joint speed limits (Table III), the per-step limit (1 degree for the Zebra-0) and the
 * joint position limits; then next_angle = current_angle + qdot dt. The desired
 * pose and velocity come from a target source: a path of path.h started at the pose of the first
 * call, or streamed targets (lsvd_controller_set_target, fed by the CAN link), which time out
 * after a number of cycles.
 *
 * Cartesian limits (what bounds the motion, whatever the targets say). With v_max, w_max the
 * tool speed limits and a_max, alpha_max the tool acceleration limits of the configuration:
 *   1. the commanded twist xdot is clipped to |v| <= v_max, |w| <= w_max, and then moved at most
 *      a_max dt (alpha_max dt) away from the (shaped) twist commanded in the previous sample,
 *      which is zero after a hold, a fault or a gap in the samples (lsvd_controller_missed).
 *      The reference is the command, not the motion it produced: inside a singular region the
 *      clamped inverse realises little of the command along the lost direction, and limiting
 *      the command by that motion would stall the escape from the region;
 *   2. after the inverse and the joint limits, the tool twist of the joint step itself,
 *      J(current_angle) qdot, is computed, and the whole step is scaled down when its linear or
 *      angular speed exceeds v_max or w_max. This holds inside the singular regions too, where
 *      the clamped inverse does not reproduce xdot exactly;
 *   3. the step's twist is then moved at most a_max dt (alpha_max dt) from the twist the
 *      previous sample commanded (zero after a hold or a gap), by blending its joint rates with
 *      that sample's: the motion itself keeps the acceleration limits, also where the command
 *      ran ahead of it (leaving a singular region) or a joint limit changed it. A convex blend
 *      of two steps within the joint and speed limits stays within them.
 * So |J qdot| never exceeds the speed limits and changes by at most a_max dt (alpha_max dt) per
 * sample, except at a fault whose reading cannot be trusted, which holds the reading (below).
 * With a_max >= K v_max / 2 the clipped feedback never overshoots a still target where the
 * joints' limits do not bind (the defaults are a_max = K v_max / 2; a joint's jerk limit makes
 * it lag a command whose acceleration starts at once, and the tool may then overshoot).
 * Targets are checked when set: finite values, a rotation (orthonormal columns to 1e-3 and a
 * determinant of +1, not a reflection), within reach, a feed-forward twist within the speed
 * limits, within target_jump_max of the measured tool position and within target_turn_max of the
 * measured tool orientation (a target set before any sample has measured the tool is checked at
 * its first use).
 *
 * Frames (robot.h): the targets, the path's velocity and the status's position and twist are in
 * the world frame, where the robot's mount places it; a step works in the robot's frame 0.
 * lsvd_controller_set_target() converts a target once, lsvd_controller_init() the path's
 * velocity; only a mounted robot's step converts the status it writes (its tool position and its
 * twist), a robot without a mount none. The limits and checks are norms and angles, the same in
 * either frame.
 *
 * Integration: fill an lsvd_controller_config (lsvd_controller_config_init gives the paper's
 * defaults for a preset), lsvd_controller_init() it, then call lsvd_controller_step() once per
 * sample, or bind it with lsvd_controller_bind() and call the paper's exact signature
 * next_path_point() (next_path_point.h). All state is in the lsvd_controller; no allocation.
 *
 * Second-order CLIK (config.clik_order = 2; Caccavale et al., the paper's eqs. (19)-(21)): the
 * joint rates are the controller's own state, qdot = status.qdot, the rates the previous sample
 * commanded after every limit (0 after a hold, a stop or a gap). From the same e as the first
 * order, with edot = xdot_d - J(q) qdot (its angular part w_d - w; xdot_d that of the period
 * J(q) qdot ended, xdot_d - xddot_d dt for a streamed target, whose feed-forward is the coming
 * period's, xdot_d - xddot_d dt / 2 for the path's instant velocity), the tool acceleration
 *   a = xddot_d - Jdot(q) qdot + K_D edot + K_P e         (K_P = kp I, K_D = kd I)
 * is the command of qddot = J^+ a, J^+ the configured method's inverse (the Servo-style
 * method's singularity scale s multiplies the rates kept too, s qdot + J^+_s (xdot - J qdot),
 * so that its halt stops the motion as in the first order); the commanded twist
 * xdot = J(q) qdot + a dt, the rates qdot + J^+ (xdot - J(q) qdot) = qdot + qddot dt and
 * next_angle = current_angle + (qdot + qddot dt) dt; from xdot on, the Cartesian limits 1.-3.,
 * the joint limits and the stops are the first order's, so that the joint acceleration limits
 * bound qddot itself. The orientation part of e is the first order's e_o = theta k, the
 * rotation's logarithm. xddot_d: the path's in closed form (lsvd_path_eval_accel); for
 * streamed targets the backward difference of successive targets' feed-forward velocities over
 * the cycles between them, 0 for the first target and after a hold, a stop, a timeout or a gap.
 * Outside the singular regions the error obeys the discrete form of eq. (21),
 * v' = v - dt (K_D v + K_P e), e' = e + dt v' (the rates integrate semi-implicitly), whose poles
 * are both z for K_D dt = 1 - z^2 and K_P dt^2 = (1 - z)^2 (lsvd_clik_gains_default).
 *
 * The end-effector force (force.h; config.force, config.hybrid, all off by default): after the
 * kinematics, current_force is checked (a sensor fault, FORCE_SENSOR), the tool's gravity and
 * the tare's bias removed (lsvd_controller_tare) and guarded (FORCE_LIMIT), both a controlled
 * stop from that sample that latches: every later step goes on stopping, then holds, with the
 * same code, whatever the path or the targets ask, until lsvd_controller_resume() (an arm that
 * hit something does not push again on its own); status.force holds the compensated wrench. With config.hybrid.select
 * the selected task axes' components of the commanded twist come from the admittance
 * K_f (F_d - F) (an approach before contact), after the CLIK's xdot and before the Cartesian
 * limits 1.-3., which bound it as any other command, through the same inverse.
 *
 * Joint acceleration and jerk limits: each joint's step differs from the previous sample's by
 * at most qddot_max dt^2, and that change from the previous sample's by at most qdddot_max dt^3
 * (robot.h), in every method and inside the singular regions: the step's bounds include them,
 * with the bounds of jerk.h that keep a jerk-limited way to rest before the joint's speed and
 * position limits. The blend of 3. starts from the previous steps within this sample's bounds,
 * or from the steps the previous acceleration predicts where their twist is the closer to the
 * previous one (the joints cannot end a change at once); a scaling of the step toward rest (the
 * speed limits of 2. and 3.) is followed by a blend toward the previous steps where it left a
 * joint's bounds, and by one toward the slowest steps within them where the speed limits still
 * ask for it. The order where they conflict: the
 * position and joint speed limits, the tool speed limits (LSVD_LIMIT_TOOL_FIRST says when they
 * scaled a step past an acceleration or jerk bound), the joint acceleration and jerk limits,
 * the tool acceleration limits.
 *
 * Contract of a step: returns LSVD_CTRL_OK or one of the fault codes below. On a fault the
 * robot stops in one of two ways (docs/safety.md):
 *   - a controlled stop (IEC 60204-1 category 2) for TARGET_TIMEOUT, TARGET_JUMP and
 *     TARGET_TURN (a target refused at its first use), SOLVER, NUMERIC, FORCE_LIMIT and
 *     FORCE_SENSOR (force.h; the stop starts in the sample of the reading, and a streamed
 *     target is forgotten, so that the motion resumes only with a new one): every joint's
 *     step scaled toward rest together, by jerk.h's stop law of one common scale (within each
 *     joint's qddot_max and qdddot_max and the tool's a_max and alpha_max: along the path),
 *     each step within the braking before its position limits; then a hold;
 *   - a hold (category 0) for INVALID_INPUT, JOINT_LIMIT and NOT_CONFIGURED, where the reading
 *     cannot be trusted: next_angle holds current_angle, joint by joint (clamped into the joint
 *     limits when it reads at most limit_tolerance outside them); a joint whose reading is not
 *     finite holds the last command (0 before any, when the fault says not to move; without an
 *     initialised controller all six are 0 then).
 * next_angle is never NaN. A fault does not latch: the next valid call resumes from the motion
 * the stop had reached (a streamed target that arrives again ends a timeout).
 *
 * Time: with the local inverse, one lsvd_pose_eval (the structured kinematics and the factors,
 * pose.h), one inverse and, where the inverse is not exact (a singular region) or a joint limit
 * changed the step, one lsvd_pose_twist (the step's tool twist); DLSI, pinv, WDLS, SVF and
 * Servo add the generic frames and J. Bounded, no loops that depend on data except the reference
 * solvers' fixed sweep bound (reference.h). `make flops` counts the whole step per preset and
 * method, and per phase (docs/algorithm.md#cycle); its instructions on a Cortex-M4F:
 * docs/platforms.md. Memory: everything in the lsvd_controller (its robot's constants included;
 * its size: docs/api.md#sizes). On a Cortex-M4F the step's stack with the local inverse holds
 * only what that method uses (the other methods' frames and J, and the blend of the motion
 * limit, are in frames of their own); its high-water mark and GCC's worst case, through the
 * Servo method's generic frames: docs/platforms.md, docs/benchmarks.md#cortex-m4f-build-make-cross.
 */
#ifndef LSVD_CONTROLLER_H
#define LSVD_CONTROLLER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "kinematics.h"
#include "lsvd.h"
#include "force.h"
#include "path.h"
#include "real.h"
#include "robot.h"
#include "target.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The paper's joint vector (next_path_point): six reals, rad (m for a prismatic joint). */
typedef real_t vect6[6];

/* Return codes of a step (and of next_path_point). The target checks measure from the tool
 * pose of the last sample (lsvd_controller_set_target()). */
#define LSVD_CTRL_OK                     0
#define LSVD_CTRL_ERR_NOT_CONFIGURED     1 /* no controller bound, or it was not initialised */
#define LSVD_CTRL_ERR_INVALID_INPUT      2 /* NULL input, or NaN/Inf in current_angle */
#define LSVD_CTRL_ERR_JOINT_LIMIT        3 /* current_angle outside the joint position limits */
#define LSVD_CTRL_ERR_TARGET_TIMEOUT     4 /* streaming: no target yet, or none for too many cycles */
#define LSVD_CTRL_ERR_SOLVER             5 /* solver refused: elbow-restricted in the elbow region */
#define LSVD_CTRL_ERR_NUMERIC            6  /* a non-finite joint rate was computed */
#define LSVD_CTRL_ERR_INVALID_TARGET     7  /* set_target: non-finite, or not a proper rotation */
#define LSVD_CTRL_ERR_TARGET_UNREACHABLE 8  /* set_target: outside the robot's reach */
#define LSVD_CTRL_ERR_TARGET_JUMP        9  /* set_target: farther than target_jump_max */
#define LSVD_CTRL_ERR_TARGET_FEEDFORWARD 10 /* set_target: feed-forward above the speed limits */
#define LSVD_CTRL_ERR_TARGET_TURN        11 /* set_target: turned more than target_turn_max */
#define LSVD_CTRL_ERR_FORCE_LIMIT        12 /* force.h: |f|, |tau| or |df/dt| above its bound */
#define LSVD_CTRL_ERR_FORCE_SENSOR       13 /* force.h: NaN/Inf, saturated, frozen or jumping */
#define LSVD_CTRL_FAULT_COUNT            14 /* codes are 0 .. LSVD_CTRL_FAULT_COUNT - 1 */

/* Configuration errors are negative (error.h's rule): see lsvd_controller_config_init() and
 * lsvd_controller_init() below. A fault is positive: a step that returns one still writes a valid
 * command, next_angle, that stops or holds the robot (the contract of a step, above). */

/* The inverse a step uses (config.method); lsvd_controller_init() refuses any other value. */
typedef enum {
    LSVD_CTRL_LSVD = 0,                  /* local SVD inverse, eq. (13)/(14) */
    LSVD_CTRL_LSVD_ELBOW_RESTRICTED = 1, /* eq. (14) only */
    LSVD_CTRL_DLSI = 2,                  /* eq. (16)/(17) */
    LSVD_CTRL_PINV = 3,                  /* SVD pseudo-inverse */
    LSVD_CTRL_WDLS = 4,  /* damped least squares (reference.h): a fixed lambda on every singular
                           value, or with wdls_eps > 0 KDL's ChainIkSolverVel_wdls schedule */
    LSVD_CTRL_SERVO = 5, /* pseudo-inverse scaled and halted by the condition number, MoveIt
                            Servo's singularity handling (servo.h) */
    LSVD_CTRL_SVF = 6    /* singular-value filtering: sigma_min alone damped (reference.h) */
} lsvd_ctrl_method;
#define LSVD_CTRL_METHOD_COUNT 7

/* The product build: with LSVD_PRODUCT defined for every source (`make cross`'s
 * libfirmware-product.a) the firmware carries the local inverse and its elbow-restricted variant
 * only, none of the comparison solvers (reference.h, servo.h, the other methods of solve.h).
 * lsvd_controller_config_check(), and so lsvd_controller_init() and a running node's settings,
 * refuses any other method with LSVD_ERR_SETTING_HIGH (range "method", 0 .. 1), and a step's
 * inverse refuses it too (LSVD_CTRL_ERR_SOLVER, should one be set by hand). The configuration
 * keeps all of its fields. */

/* Where the desired pose comes from (config.source); a step takes any value other than
 * LSVD_TARGET_PATH as LSVD_TARGET_STREAM. */
typedef enum {
    LSVD_TARGET_PATH = 0,  /* the path of config.path, from the pose of the first call */
    LSVD_TARGET_STREAM = 1 /* targets set by lsvd_controller_set_target() */
} lsvd_target_source;

/* What lsvd_controller_init() checks and copies; lsvd_controller_config_init() fills the
 * defaults given below. A limit of 0 means none. */
typedef struct {
    lsvd_robot robot; /* finished (robot.h); not re-checked by the controller */
    lsvd_ctrl_method method;
    real_t eps;      /* singular-region bound (lsvd.h), 0.04 */
    real_t gain;     /* K = gain I, 1/s, 20 */
    real_t rate_hz;  /* sample rate, Hz (dt = 1 / rate_hz), 140 */
    real_t step_max; /* largest |next - current| per joint and step, rad; 0: none */
    lsvd_target_source source;
    lsvd_path path;                 /* for LSVD_TARGET_PATH; its velocity in the world frame */
    uint32_t target_timeout_cycles; /* for LSVD_TARGET_STREAM: default 3; at least 1 */
    real_t target_jump_max;         /* m: largest accepted distance between a target and the
                                       measured tool position, 0.05; 0: none */
    real_t target_turn_max;         /* rad: largest accepted angle between a target's and the
                                       measured tool's orientation, 0.5; 0: none */
    real_t tool_speed_max;          /* m/s: v_max of the tool point (1, zebra0 0.25); 0: none */
    real_t tool_angular_speed_max;  /* rad/s: w_max of the tool (3); 0: none */
    real_t tool_accel_max;          /* m/s^2: a_max (K v_max / 2); 0: none */
    real_t tool_angular_accel_max;  /* rad/s^2: alpha_max (K w_max / 2); 0: none */
    real_t limit_tolerance;         /* rad (m): how far current_angle may read outside a joint
                                       limit before it is a fault; 1e-4, at least the encoder's
                                       quantum when the readings are quantised */
    real_t wdls_lambda;             /* LSVD_CTRL_WDLS: the damping factor, > 0; 0.04 (eps);
                                       with wdls_eps > 0 the largest one (KDL's setLambda) */
    real_t wdls_eps;                /* LSVD_CTRL_WDLS: 0 (the default) damps every singular
                                       value by wdls_lambda; > 0, KDL's schedule: those below
                                       it by wdls_lambda sqrt(1 - (sigma_min / wdls_eps)^2),
                                       the others exact (KDL's setEps) */
    real_t svf_eps;                 /* LSVD_CTRL_SVF: the bound on sigma_min below which it
                                       damps, > 0; 0.04 */
    real_t svf_lambda_max;          /* LSVD_CTRL_SVF: the damping at sigma_min = 0, > 0; 0.04,
                                       so that it damps sigma_min as DLSI does */
    real_t servo_lower;             /* LSVD_CTRL_SERVO: condition number where scaling starts,
                                       > 0; 17 (LSVD_SERVO_LOWER) */
    real_t servo_hard_stop;         /* LSVD_CTRL_SERVO: condition number where it halts, above
                                       servo_lower; 30 (LSVD_SERVO_HARD_STOP) */
    real_t servo_leaving;           /* LSVD_CTRL_SERVO: the leaving ramp's length over the
                                       approaching one, >= 1; 2 (LSVD_SERVO_LEAVING) */
    bool generic_kinematics;        /* true: the product of exponentials every sample
                                       (lsvd_pose_eval_generic, pose.h), the reference the
                                       structured kinematics are measured against; false */
    uint8_t clik_order;             /* 1: the first-order CLIK xdot = xdot_d + K e (the
                                       default); 2: the second-order one of eq. (19) (above) */
    real_t kp;                      /* clik_order 2: K_P = kp I, 1/s^2; default
                                       lsvd_clik_gains_default(gain, rate_hz) */
    real_t kd;                      /* clik_order 2: K_D = kd I, 1/s; default as kp */
    lsvd_force_config force;        /* the force reading and its guard (force.h); all off */
    lsvd_hybrid_config hybrid;      /* hybrid force/position control (force.h); select 0: off */
} lsvd_controller_config;

/* Bits of lsvd_controller_status.limited */
#define LSVD_LIMIT_SPEED    1u /* a joint rate was clipped to qdot_max */
#define LSVD_LIMIT_STEP     2u /* a step was clipped to step_max */
#define LSVD_LIMIT_POSITION 4u /* a command was clipped to the position limits */
#define LSVD_LIMIT_TOOL     8u /* the Cartesian speed or acceleration limits shaped the command */
#define LSVD_LIMIT_ACCEL                                                                           \
    16u /* a joint's acceleration or jerk limit bound its step (not on the wire: Status carries
           the four bits above) */
#define LSVD_LIMIT_TOOL_FIRST                                                                      \
    32u /* the tool's speed limits scaled a step past a joint's acceleration or jerk bound (the
           speed limits come first; not on the wire) */

/* What the last step measured and commanded (lsvd_controller.status, read-only for callers). */
typedef struct {
    uint32_t cycle;     /* calls so far, this one included */
    int fault;          /* the last return code */
    int regions;        /* LSVD_REGION_* of this sample */
    uint8_t limited;    /* LSVD_LIMIT_* of this sample */
    real_t t;           /* time of this sample since the first, (cycle - 1) dt, s (float: its
                           resolution falls to about dt after some 18 hours at 140 Hz; the
                           path's own time, path_sample dt, stays within one period) */
    real_t pos_err;     /* |p_d - p|, m */
    real_t ori_err;     /* theta = |e_o|, rad: the angle between the tool's orientation and
                           the target's, in [0, pi] */
    real_t position[3]; /* tool position p at current_angle, m, world frame */
    real_t qdot[6];     /* the joint rates commanded (after limits), rad/s (m/s) */
    real_t twist[6];    /* J(current_angle) qdot: the tool twist [v; w] commanded, m/s, rad/s,
                           world frame (0 after a hold or a gap: the reference of step 3 of the
                           limits) */
    real_t scale;       /* LSVD_CTRL_SERVO: the singularity scale applied, 0 (halted) .. 1;
                           1 for every other method */
    real_t force[6];    /* the compensated (filtered) wrench [f; tau], N, N m, sensor frame */
    bool contact;       /* hybrid control: in contact (force law), else approaching */
} lsvd_controller_status;

/* A controller: all of its state, no pointers. Start it with lsvd_controller_init(); callers
 * read status and change nothing but through the functions below. The state is in the robot's
 * frame 0 (robot.h, frames), where the cycle works; status.position and status.twist are in the
 * world frame. */
typedef struct {
    lsvd_controller_config config;
    lsvd_params params;
    real_t dt;
    bool initialised;
    bool started;       /* path: p0/R0 taken at the first call */
    real_t path_sample; /* path: samples into its current period, 0 <= path_sample < period */
    real_t path_wrap;   /* path: the period less one (exact), lsvd_path_period(path, dt) - 1: a
                         * count from it on wraps */
    real_t p0[3];
    real_t R0[3][3];
    lsvd_path path;      /* config.path with its velocity in frame 0 (lsvd_controller_init()) */
    bool have_target;    /* stream: a target has arrived */
    bool target_checked; /* it was checked against a measured tool pose */
    uint32_t target_age; /* cycles since the newest target */
    lsvd_target target;  /* the newest, in frame 0 (lsvd_controller_set_target() converted it) */
    bool have_pose;      /* a sample has measured the tool: */
    real_t tool_rotation[3][3]; /* its orientation (position in status.position) */
    real_t tool_position[3];    /* a mounted robot: its position (status.position: the world's) */
    real_t twist[6];            /* the shaped xdot of the last sample (0 after a hold or a gap) */
    real_t step_twist[6];       /* a mounted robot: status.twist, in frame 0 (without a mount
                                   the cycle reads status.position and status.twist themselves) */
    bool twist_is_command;      /* status.twist of the last sample equals this twist (the step
                                   was exact, or a hold or gap zeroed both) */
    bool have_last; /* last commanded angles, for a stop when current_angle is invalid */
    real_t last[6];
    real_t step_change[6]; /* the last sample's step less the one before (0 after a hold or a
                              gap): the acceleration the jerk limit starts from */
    lsvd_controller_status status;
    /* derived from the configuration by lsvd_controller_init(), so that a step only compares */
    real_t reading_min[6];      /* q_min - limit_tolerance: a reading below is a fault */
    real_t reading_max[6];      /* q_max + limit_tolerance */
    real_t step_max_up[6];      /* the largest step of each joint, min(qdot_max dt, step_max) */
    real_t step_max_down[6];    /* its negative */
    uint8_t step_limit_kind[6]; /* LSVD_LIMIT_SPEED or _STEP (both when equal): which binds */
    real_t brake_accel[6];      /* a joint's braking before its position limits, rad/s^2 (m/s^2) */
    real_t brake_half[6];       /* brake_accel dt^2 / 2, and its square: braking_step's terms */
    real_t brake_half_sq[6];
    real_t accel_step[6];    /* qddot_max dt^2: the most a joint's step changes per sample */
    real_t accel_rate[6];    /* qddot_max dt: the most its rate changes per sample */
    real_t jerk_step[6];     /* qdddot_max dt^3: the most that change changes per sample */
    real_t speed_zone[6];    /* within it of a speed limit, the jerk's speed bound may bind */
    real_t brake_step[6];    /* brake_accel dt^2: the change of the braking before a limit */
    real_t brake_low[6];     /* q_min + the braking distance from the largest step: below, */
    real_t brake_high[6];    /* (above q_max - it) a step toward the limit is bounded */
    real_t target_accel[6];  /* stream: xddot_d of the newest target, frame 0 */
    real_t feed_accel[6];    /* the second order: this sample's xddot_d, frame 0 (here, not on
                                the step's stack, which the inverse's deepest path shares) */
    bool target_continues;   /* stream: no hold, stop or gap since the newest target, whose
                                feed-forward velocity the next one's differences */
    bool has_tool_limit[4];  /* tool speed, angular speed, accel, angular accel set */
    real_t tool_limit[4];    /* those limits, the accelerations times dt */
    real_t tool_limit_sq[4]; /* and squared */
    real_t down0[3];         /* gravity's direction in frame 0, M^T (0, 0, -1) */
    lsvd_force_state force;  /* the force reading (force.h) */
    int force_stop;          /* a latched FORCE_LIMIT or FORCE_SENSOR; 0: none */
    lsvd_hybrid_state hybrid;
} lsvd_controller;

/* The longest path period a controller runs, in samples (2^23: 16.6 hours at 140 Hz). The path's
 * time is counted in samples within its current period, so that its phase keeps the resolution
 * of the first period (and lsvd_sincos its reduced range) however long the controller runs. */
#define LSVD_PATH_PERIOD_MAX LSVD_R(8388608.0)

/* The defaults for a preset (robot.h): lsvd, eps 0.04, K = 20, 140 Hz, the paper's path (the
 * Zebra-0 path and the 1 degree step limit for "zebra0"), stream timeout 3 cycles, the Cartesian
 * limits of the fields above. config out (cleared, then filled); preset in, a preset's name.
 * Returns LSVD_OK (the defaults pass lsvd_controller_config_check, which it calls), or
 * LSVD_ERR_ARGUMENT for a NULL argument (config untouched) or an unknown preset (config left
 * cleared). O(number of presets), stack only. */
int lsvd_controller_config_init(lsvd_controller_config *config, const char *preset);

/* The rule of the default tool acceleration limits: a_max = K v_max / 2 for tool_accel_max and
 * alpha_max = K w_max / 2 for tool_angular_accel_max, with which the clipped feedback never
 * overshoots a still target. gain: K, 1/s; speed_max: v_max or w_max (0: off, and so is the
 * result). Returns gain speed_max / 2. O(1), no state. */
real_t lsvd_tool_accel_default(real_t gain, real_t speed_max);

/* The rule of the second-order CLIK's default gains: critically damped at the sampling rate,
 * with the first order's decay. Its error dynamics (v' = v - dt (K_D v + K_P e), e' = e + dt v')
 * have the double pole z for K_D dt = 1 - z^2 and K_P dt^2 = (1 - z)^2; z = exp(-K dt) is the
 * first order's pole (e' = e - K dt e to first order in K dt), so both modes decay at the same
 * rate. gain: K, 1/s, > 0; rate_hz: 1 / dt, Hz, > 0. kp out: K_P, 1/s^2; kd out: K_D, 1/s.
 * O(1), one exp, no state; pointers non-NULL, unchecked. */
void lsvd_clik_gains_default(real_t gain, real_t rate_hz, real_t *kp, real_t *kd);

/* A setting's accepted range, as lsvd_controller_config_check() reports the first one that
 * failed: the field's name, the joint (0..5) for a joint's limit (-1 otherwise), the value, and
 * low .. high
 * (low itself excluded when low_open). */
typedef struct {
    const char *name; /* the field of lsvd_controller_config: "gain", "robot.qdot_max", ... */
    int joint;
    real_t value; /* the value refused */
    real_t low;
    real_t high;
    bool low_open;
} lsvd_setting_range;

/*
 * The one validation of a configuration: lsvd_controller_init() calls it, and so does every path
 * that changes a running controller's settings (the node's object dictionary, with its power-on
 * configuration as the envelope).
 *   config    in: the configuration to check.
 *   envelope  in, or NULL: the limits it may not loosen. A safety limit (step_max, the target
 *             jump and turn bounds, the tool's speed and acceleration limits, limit_tolerance,
 *             each joint's qdot_max and qddot_max, target_timeout_cycles) must then be on and at
 *             most the envelope's wherever the envelope's is on.
 *   range     out, or NULL: on a refusal, the setting and the range it had to be in.
 * Ranges (units of the fields): eps (0, 1]; gain (0, 1e4]; rate_hz [1, 1e4]; wdls_lambda
 * (0, 1]; wdls_eps [0, 1]; svf_eps (0, 1]; svf_lambda_max (0, 1]; servo_lower and
 * servo_hard_stop (0, 1e6] with servo_lower < servo_hard_stop; servo_leaving [1, 100];
 * target_timeout_cycles 1 .. rate_hz / 10 (0.1 s; at least 1); method a lsvd_ctrl_method;
 * clik_order 1 or 2; kp (0, 1e8] and kd (0, 1e5], and with clik_order 2 the discrete error
 * dynamics stable (Jury's test): kd dt < 2 (refused as kd _HIGH) and
 * kp dt^2 < 4 - 2 kd dt (refused as kp _HIGH). The limits, 0 meaning off where nothing keeps
 * them on: step_max [1e-5, pi];
 * target_jump_max [1e-4, 1]; target_turn_max [1e-3, pi]; tool_speed_max [1e-3, 10];
 * tool_angular_speed_max [1e-3, 100]; tool_accel_max and tool_angular_accel_max [1e-2, 1e3] and
 * [1e-2, 1e4]; limit_tolerance [1e-7, 0.1]; the force guard's force.force_max [0.1, 1e4],
 * force.torque_max [1e-2, 1e3], force.rate_max [1, 1e7]; and always on, per joint, robot.qdot_max
 * [1e-3, 100] and robot.qddot_max [1e-2, 1e5] and robot.qdddot_max [1e-1, 1e7]. A limit's low is
 * the smallest that still lets the arm move. The force settings that 0 switches off, without an
 * envelope: force.filter_hz [0.1, 5e3], force.saturation_force [1, 1e5], saturation_torque
 * [0.1, 1e4], step_max [1, 1e5], frozen_cycles 2 .. 1000; force.tool_mass [0, 100],
 * force.tool_com [-1, 1]; the hybrid law's setpoint [-1e3, 1e3], gain [0, 1], stiffness_max
 * [0, 1e8], approach_speed [0, 1], contact_force and release_force [0, 1e3], select 0 .. 7,
 * frame 0 or 1, release_cycles at most 1000, and with select != 0 the law whole (a setpoint on a
 * selected axis, gain, stiffness_max, approach_speed, contact_force and release_cycles > 0, else
 * _LOW; release_force < contact_force, else _ORDER) and stable: gain stiffness_max dt < 1 (else
 * hybrid.gain _HIGH).
 * Returns LSVD_OK, LSVD_ERR_ARGUMENT (config NULL, a value not finite), LSVD_ERR_SETTING_LOW,
 * _HIGH (above its range or the envelope's) or _ORDER (servo_hard_stop <= servo_lower).
 * The robot's structure is lsvd_robot_finish()'s to check. O(number of settings), no state.
 */
int lsvd_controller_config_check(const lsvd_controller_config *config,
                                 const lsvd_controller_config *envelope, lsvd_setting_range *range);

/*
 * The range of the real-valued setting at byte offset `offset` of lsvd_controller_config (the
 * table lsvd_controller_config_check() checks against, so that an EDS or a tool shows the same
 * ranges: one source). A joint limit's offset may point at any of its six joints.
 *   low, high  out: the range, in the field's units (not written on an error).
 *   open       out: low itself is refused (low < x <= high); else low <= x <= high.
 *   off        out: 0 is accepted too, and switches the limit off (where no envelope keeps it on).
 * Returns LSVD_OK, or LSVD_ERR_ARGUMENT for a NULL output or an offset that is not a real-valued
 * setting. O(number of settings), no state.
 */
int lsvd_controller_setting_range(size_t offset, real_t *low, real_t *high, bool *open, bool *off);

/*
 * Check the configuration and start a controller from it (no target, no motion yet).
 *   ctrl    out: on success cleared, then set (all its previous state is lost).
 *   config  in: copied; its robot finished.
 * Returns LSVD_OK, a code of lsvd_controller_config_check(config, NULL, NULL), or
 * LSVD_ERR_ARGUMENT: ctrl NULL; for a path source, path.omega not finite and > 0 or a period
 * 2 pi / (path.omega dt) outside 2 to LSVD_PATH_PERIOD_MAX samples (faster than half the sampling
 * rate, or slower than 16 hours at 140 Hz). A refused configuration leaves ctrl untouched (a
 * running controller keeps running as it was). O(1). Memory: state in *ctrl only.
 */
int lsvd_controller_init(lsvd_controller *ctrl, const lsvd_controller_config *config);

/*
 * One sample (the contract of a step is above).
 *   ctrl           in/out: initialised by lsvd_controller_init(); status is updated.
 *   current_angle  in: joint readings, rad (m for a prismatic joint).
 *   next_angle     out: the command for the next sample, rad (m); written on every call.
 *   current_force  in: the sensor's wrench [f; tau], N, N m, sensor (tool) frame (force.h):
 *                  read, compensated and guarded by config.force, and the force law's input
 *                  with config.hybrid.
 * Returns LSVD_CTRL_OK or a fault: NOT_CONFIGURED (ctrl NULL or not initialised), INVALID_INPUT
 * (a NULL input or a non-finite current_angle; with next_angle NULL nothing is written or
 * changed), JOINT_LIMIT, TARGET_TIMEOUT, TARGET_JUMP or TARGET_TURN (a streamed target set
 * before the first sample, refused at its first use), SOLVER, NUMERIC, FORCE_SENSOR (a
 * non-finite current_force is one whatever the settings) or FORCE_LIMIT. Time and memory: as
 * above, state in *ctrl only.
 */
int lsvd_controller_step(lsvd_controller *ctrl, const real_t current_angle[6], real_t next_angle[6],
                         const real_t current_force[6]);

/* Streaming: the newest complete target (ctrl in/out, initialised; target in, world frame,
 * copied in frame 0 when accepted). Refused, with the previous one kept so that the robot is never commanded from it:
 * ctrl NULL or not initialised (LSVD_CTRL_ERR_NOT_CONFIGURED), target NULL (_INVALID_INPUT),
 * non-finite values, or a rotation that is not proper (columns not orthonormal to 1e-3, or a
 * reflection: det R < 0) (_INVALID_TARGET), outside the robot's reach (_TARGET_UNREACHABLE), a
 * feed-forward twist above the tool speed limits (_TARGET_FEEDFORWARD), farther than
 * target_jump_max from the measured tool position (_TARGET_JUMP) or turned more than
 * target_turn_max from its orientation (_TARGET_TURN); the last two only once a step has measured
 * the tool. Returns 0 when accepted (the target's age restarts). Accepted whatever the source, but
 * only LSVD_TARGET_STREAM follows it. O(1), one cos. Memory: state in *ctrl only. */
int lsvd_controller_set_target(lsvd_controller *ctrl, const lsvd_target *target);

/* The force sensor's tare (force.h): at rest, the bias becomes the last step's reading less
 * the tool's gravity at the last step's pose, so that status.force reads 0 there, and the next
 * steps' readings refine it to their mean (LSVD_FORCE_TARE_SAMPLES in all); before the first
 * step, the tare starts at the first step's reading, before its checks. Returns LSVD_OK, or
 * LSVD_ERR_ARGUMENT (nothing changed) for ctrl NULL or not initialised, no finite reading since
 * a non-finite one, or an arm not at rest (lsvd_controller_at_rest). O(1). */
int lsvd_controller_tare(lsvd_controller *ctrl);

/* True when the last step commanded no motion: every joint rate 0 (before the first step, after
 * a hold, at the end of a controlled stop); true for NULL. Settings change only then (the
 * node). O(1), no side effect. */
bool lsvd_controller_at_rest(const lsvd_controller *ctrl);

/* Stop the motion under control: a streamed target is forgotten, so the next steps decelerate to
 * rest within the joint and tool acceleration limits and then hold, as on a target timeout (the
 * code they return), until a new target is accepted. For LSVD_TARGET_STREAM (a path source
 * goes on). Nothing for NULL. O(1). Memory: state in *ctrl only. */
void lsvd_controller_stop(lsvd_controller *ctrl);

/* Ends a latched force stop (FORCE_LIMIT, FORCE_SENSOR): at rest, the next step follows the path
 * or a new target again (a streamed one: the stop forgot the last). Returns LSVD_OK (also with
 * nothing latched), or LSVD_ERR_ARGUMENT for NULL, not initialised, or an arm still stopping.
 * The guard reads as always: an arm left pressing above its limit stops again at the next step
 * (raise the limit, a setting at rest, to back it out). O(1). Memory: state in *ctrl only. */
int lsvd_controller_resume(lsvd_controller *ctrl);

/* The caller skipped `periods` samples (a stalled loop): the robot held its last command
 * meanwhile, so the commanded tool twist restarts from zero (the acceleration limit ramps it up
 * again) and a streamed target ages by `periods` cycles (saturating). Nothing for NULL or for
 * periods = 0. Call it before the next step. O(1). Memory: state in *ctrl only. */
void lsvd_controller_missed(lsvd_controller *ctrl, uint32_t periods);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_CONTROLLER_H */
