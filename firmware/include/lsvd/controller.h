/*
 * lsvd/controller.h: the Cartesian controller behind the paper's next_path_point().
 *
 * Every sample (SPEC section 4): forward kinematics at current_angle; the tracking error
 * e = [p_d - p; e_o], e_o = 1/2 (n x n_d + s x s_d + a x a_d) (Chiaverini et al.); the commanded
 * tool velocity xdot = xdot_d + K e; qdot from the selected method (local SVD inverse, its
 * elbow-restricted variant, DLSI or the SVD pseudo-inverse); the per-joint speed limits (Table
 * III), the per-step limit (1 degree for the Zebra-0) and the joint position limits; then
 * next_angle = current_angle + qdot dt. The desired pose and velocity come from a target source:
 * a path of path.h started at the pose of the first call, or streamed targets
 * (lsvd_controller_set_target, fed by the CAN codec), which time out after a number of cycles.
 *
 * Integration: fill an lsvd_controller_config (lsvd_controller_config_init gives the paper's
 * defaults for a preset), lsvd_controller_init() it, then call lsvd_controller_step() once per
 * sample, or bind it with lsvd_controller_bind() and call the paper's exact signature
 * next_path_point() (next_path_point.h). All state is in the lsvd_controller; no allocation.
 *
 * Contract of a step: returns LSVD_CTRL_OK or one of the fault codes below. On any fault the
 * robot stops: next_angle holds current_angle, joint by joint; a joint whose reading is not
 * finite holds the last command (0 before any, when the fault says not to move); next_angle is
 * never NaN. A fault does not latch: the next valid call
 * resumes (a streamed target that arrives again ends a timeout).
 *
 * Time: one lsvd_frames_eval, one factorisation and one inverse per call; bounded, no loops that
 * depend on data except the DLSI/pinv reference solvers' fixed sweep bound. Memory: the
 * controller is about 300 reals; a few hundred bytes of stack.
 */
#ifndef LSVD_CONTROLLER_H
#define LSVD_CONTROLLER_H

#include <stdbool.h>
#include <stdint.h>

#include "kinematics.h"
#include "lsvd.h"
#include "path.h"
#include "real.h"
#include "robot.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef real_t vect6[6];

/* Return codes of a step (and of next_path_point). */
#define LSVD_CTRL_OK 0
#define LSVD_CTRL_ERR_NOT_CONFIGURED 1 /* no controller bound, or it was not initialised */
#define LSVD_CTRL_ERR_INVALID_INPUT 2  /* NULL, or NaN/Inf in current_angle or current_force */
#define LSVD_CTRL_ERR_JOINT_LIMIT 3    /* current_angle outside the joint position limits */
#define LSVD_CTRL_ERR_TARGET_TIMEOUT 4 /* streaming: no target yet, or none for too many cycles */
#define LSVD_CTRL_ERR_SOLVER 5         /* the solver refused (elbow-restricted in the elbow region) */
#define LSVD_CTRL_ERR_NUMERIC 6        /* a non-finite joint rate was computed */
#define LSVD_CTRL_ERR_INVALID_TARGET 7 /* lsvd_controller_set_target: non-finite values */
#define LSVD_CTRL_ERR_TARGET_UNREACHABLE 8 /* set_target: outside the robot's reach */
#define LSVD_CTRL_ERR_TARGET_JUMP 9        /* set_target: farther than target_jump_max from the
                                              previous target (or the tool, for the first) */

/* lsvd_controller_init() errors (negative) */
#define LSVD_CTRL_CONFIG_ERR_ARGUMENT (-1) /* NULL, eps/gain/rate not finite and > 0, bad method */

typedef enum {
    LSVD_CTRL_LSVD = 0,                  /* local SVD inverse, eq. (13)/(14) */
    LSVD_CTRL_LSVD_ELBOW_RESTRICTED = 1, /* eq. (14) only */
    LSVD_CTRL_DLSI = 2,                  /* eq. (16)/(17) */
    LSVD_CTRL_PINV = 3                   /* SVD pseudo-inverse */
} lsvd_ctrl_method;

typedef enum {
    LSVD_TARGET_PATH = 0,  /* the path of config.path, from the pose of the first call */
    LSVD_TARGET_STREAM = 1 /* targets set by lsvd_controller_set_target() */
} lsvd_target_source;

typedef struct {
    real_t position[3];    /* p_d, m, base frame */
    real_t rotation[3][3]; /* R_d = [n_d s_d a_d] */
    real_t velocity[6];    /* feed-forward xdot_d = [v; w] */
} lsvd_target;

typedef struct {
    lsvd_robot robot;
    lsvd_ctrl_method method;
    real_t eps;                     /* singular-region bound, 0.04 */
    real_t gain;                    /* K = gain I, 20 */
    real_t rate_hz;                 /* 140 */
    real_t step_max;                /* largest |next - current| per joint and step, rad; 0: none */
    lsvd_target_source source;
    lsvd_path path;                 /* for LSVD_TARGET_PATH */
    uint32_t target_timeout_cycles; /* for LSVD_TARGET_STREAM: default 3 */
    real_t target_jump_max;         /* m: largest accepted step between targets, 0.05; 0: none */
} lsvd_controller_config;

/* Bits of lsvd_controller_status.limited */
#define LSVD_LIMIT_SPEED 1u    /* a joint rate was clipped to qdot_max */
#define LSVD_LIMIT_STEP 2u     /* a step was clipped to step_max */
#define LSVD_LIMIT_POSITION 4u /* a command was clipped to the position limits */

typedef struct {
    uint32_t cycle;       /* calls so far, this one included */
    int fault;            /* the last return code */
    int regions;          /* LSVD_REGION_* of this sample */
    uint8_t limited;      /* LSVD_LIMIT_* of this sample */
    real_t t;             /* path time of this sample, s */
    real_t pos_err;       /* |p_d - p|, m */
    real_t ori_err;       /* |e_o| */
    real_t position[3];   /* tool position p at current_angle */
    real_t qdot[6];       /* the joint rates commanded (after limits) */
} lsvd_controller_status;

typedef struct {
    lsvd_controller_config config;
    lsvd_params params;
    real_t dt;
    bool initialised;
    bool started;           /* path: p0/R0 taken at the first call */
    real_t p0[3];
    real_t R0[3][3];
    bool have_target;       /* stream: a target has arrived */
    uint32_t target_age;    /* cycles since the newest target */
    lsvd_target target;
    bool have_last;         /* last commanded angles, for a stop when current_angle is invalid */
    real_t last[6];
    lsvd_controller_status status;
} lsvd_controller;

/* Defaults of SPEC section 4 for a preset: lsvd, eps 0.04, K = 20, 140 Hz, the paper's path
 * (the Zebra-0 path and the 1 degree step limit for "zebra0"), stream timeout 3 cycles. */
int lsvd_controller_config_init(lsvd_controller_config *config, const char *preset);

int lsvd_controller_init(lsvd_controller *ctrl, const lsvd_controller_config *config);

/* One sample. See the contract above. */
int lsvd_controller_step(lsvd_controller *ctrl, const real_t current_angle[6], real_t next_angle[6],
                         const real_t current_force[6]);

/* Streaming: the newest complete target. A target with non-finite values
 * (LSVD_CTRL_ERR_INVALID_TARGET), outside the robot's reach (_TARGET_UNREACHABLE) or farther than
 * target_jump_max from the previous target, or from the tool when it is the first
 * (_TARGET_JUMP), is refused and the previous one kept: the robot is never commanded from it. */
int lsvd_controller_set_target(lsvd_controller *ctrl, const lsvd_target *target);

const char *lsvd_controller_fault_text(int code);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_CONTROLLER_H */
