/*
 * lsvd/force.h: the end-effector force of next_path_point(current_angle, next_angle,
 * current_force): its reading, its guard and the hybrid force/position law that uses it.
 *
 * current_force is the six-axis force/torque sensor's wrench [f; tau] (N, N m) in the SENSOR
 * frame, which is the robot's tool frame (the pose's tool rotation R6, pose.h), its origin the
 * tool point o6: the load the tool puts on the sensor, so that the tool's weight reads
 * f = m R6^T g_0 and an environment that pushes the tool back reads that push.
 *
 * Reading (lsvd_force_read): the compensated wrench
 *   w = current_force - bias - [m g_s; c x m g_s],   g_s = R6^T M^T (0, 0, -g)
 * (m the tool's mass, c its centre of mass in the sensor frame, M the mount's rotation: gravity
 * is along the world's -z, robot.h's frames), then a first-order low-pass of cut-off
 * filter_hz on it (0: none), y' = y + a (w - y), a = 1 - exp(-2 pi filter_hz dt). The filter
 * trades noise for lag: its time constant 1 / (2 pi filter_hz) delays the force the hybrid law
 * sees, which lowers the admittance loop's stability margin (the bound below assumes none), so
 * keep filter_hz well above gain * stiffness_max / (2 pi) or off. The guard reads w unfiltered.
 * The tare (lsvd_force_tare) makes the bias the last reading less the gravity model, and the
 * next LSVD_FORCE_TARE_SAMPLES - 1 readings refine it to the mean of them all, so that the
 * sensor's noise averages out of it (keep the arm at rest and free of contact meanwhile); asked
 * for before the first reading (tare_pending), it starts at that reading, before its checks.
 *
 * Sensor faults (LSVD_CTRL_ERR_FORCE_SENSOR, a controlled stop; the joints' readings are good):
 * a non-finite value; a raw force component at or beyond saturation_force (a torque one at or
 * beyond saturation_torque); the same six raw values for frozen_cycles samples in a row (a
 * sensor with noise never repeats itself); a change of the raw force between two samples above
 * step_max (no contact force jumps that far in one sample). Guard (LSVD_CTRL_ERR_FORCE_LIMIT,
 * a controlled stop): |f| of w above force_max, |tau| above torque_max, |df/dt| (the change of
 * w's force over dt) above rate_max. Every bound 0 is off; the defaults are all off, so that an
 * arm without a sensor (current_force all zero) runs as it always did.
 *
 * Hybrid force/position control (lsvd_hybrid_twist; select != 0): the task frame's linear
 * axes whose bit is set are force-controlled, the task frame the tool's (frame 0) or the
 * world's (1). F = -R_task^T R6 f, the force the tool applies to its environment, along the
 * task axes; F_d = setpoint. Along a selected axis the commanded twist's linear component is
 * replaced by
 *   approach:  v_k = approach_speed F_d,k / |F_d|  (toward the surface at a limited speed),
 *   contact:   v_k = gain (F_d,k - F_k), its part along F_d,k at most approach_speed,
 * the admittance xdot_f = K_f (F_d - F); the other components are the CLIK's as always, and the
 * whole twist goes through the same limits and the same inverse. Contact starts when |F| over
 * the selected axes reaches contact_force, and in that sample the selected axes stop (v_k = 0):
 * the touch's reading is mostly the surface's damping at the approach speed, which the
 * admittance would answer with a retreat that lifts off a stiff surface; the next reading is
 * the spring's. Contact ends after |F| stays below release_force for release_cycles samples
 * (then the approach again: no lunge). Against a surface of stiffness k
 * the sampled loop F' = F + k dt K_f (F_d - F) settles without oscillating for K_f k dt < 1:
 * lsvd_controller_config_check refuses gain * stiffness_max / rate_hz >= 1. A surface's damping
 * c adds c times the last sample's speed to each reading: e' = (1 - K_f (k dt + c)) e +
 * K_f c e_prev (e = F - F_d), stable for K_f (k dt + 2 c) < 2, which the check cannot see; at
 * half the stiffness bound, K_f = rate_hz / (2 stiffness_max), any c below
 * 1.5 stiffness_max / rate_hz keeps it.
 *
 * Time: O(1), one exp at init, a few dozen operations per sample. Memory: the state lives in
 * lsvd_controller (lsvd_force_state, lsvd_hybrid_state); no allocation, no static state.
 * Integration: the fields are part of lsvd_controller_config (force, hybrid); the controller
 * calls these functions; lsvd_controller_tare() is the caller's entry to the tare.
 */
#ifndef LSVD_FORCE_H
#define LSVD_FORCE_H

#include <stdbool.h>
#include <stdint.h>

#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The readings a tare averages, its first included. */
#define LSVD_FORCE_TARE_SAMPLES 16u

/* Standard gravity, m/s^2, along the world's -z. */
#define LSVD_GRAVITY LSVD_R(9.80665)

/* The sensor, the tool on it and the guard's bounds (lsvd_controller_config.force). */
typedef struct {
    real_t tool_mass;         /* kg: the tool's mass below the sensor; 0 */
    real_t tool_com[3];       /* m: its centre of mass in the sensor frame; 0 */
    real_t filter_hz;         /* Hz: the low-pass cut-off on the force the law reads; 0: none */
    real_t force_max;         /* N: largest |f| of the compensated wrench; 0: off */
    real_t torque_max;        /* N m: largest |tau|; 0: off */
    real_t rate_max;          /* N/s: largest |df/dt|; 0: off */
    real_t saturation_force;  /* N: a raw force component at or beyond is a sensor fault; 0: off */
    real_t saturation_torque; /* N m: the same for a torque component; 0: off */
    real_t step_max;          /* N: a larger change of the raw force in one sample is a sensor
                                 fault; 0: off */
    uint32_t frozen_cycles;   /* the same six raw values this many samples in a row is a sensor
                                 fault; 0: off, else 2 .. 1000 */
} lsvd_force_config;

/* The hybrid force/position law (lsvd_controller_config.hybrid). */
typedef struct {
    uint8_t select;          /* bits 0..2: task x, y, z force-controlled; 0: none (the default) */
    uint8_t frame;           /* the task frame: 0 the tool's, 1 the world's */
    real_t setpoint[3];      /* N: F_d along the task axes, the force the tool applies */
    real_t gain;             /* K_f, m/(N s): the admittance */
    real_t stiffness_max;    /* N/m: the stiffest environment, for the stability bound */
    real_t approach_speed;   /* m/s: the speed toward the surface before contact */
    real_t contact_force;    /* N: contact from |F| >= it */
    real_t release_force;    /* N: below contact_force; contact lost below it ... */
    uint32_t release_cycles; /* ... for this many samples, 1 .. 1000 */
} lsvd_hybrid_config;

/* The reading's state. */
typedef struct {
    real_t bias[6];      /* the tare's offset, sensor frame */
    real_t raw[6];       /* the last finite reading */
    real_t wrench[6];    /* the last compensated wrench w, unfiltered */
    real_t filtered[6];  /* the filter's output (w without a filter) */
    real_t alpha;        /* the filter's a; 1 without one */
    uint32_t same;       /* samples in a row whose raw reading equalled the previous one */
    bool have_raw;       /* raw and wrench hold a finite reading */
    bool tare_pending;   /* the next reading is tared (a tare asked for before the first) */
    uint32_t tare_count; /* readings in the tare's mean, up to LSVD_FORCE_TARE_SAMPLES; 0: none */
} lsvd_force_state;

/* The hybrid law's state. */
typedef struct {
    bool contact;
    uint32_t below; /* samples in contact with |F| below release_force */
} lsvd_hybrid_state;

/* The filter's coefficient and a cleared state (bias 0). rate_hz > 0; state out. O(1). */
void lsvd_force_init(lsvd_force_state *state, const lsvd_force_config *config, real_t rate_hz);

/* The tool's gravity wrench in the sensor frame, [m g_s; c x m g_s]. tool_rot: R6, frame 0 <-
 * tool, row-major (pose.tool, whose columns are x6, y6, z6); down0: the unit vector of gravity
 * in frame 0 (M^T (0, 0, -1)). out: N, N m. O(1), pointers non-NULL, unchecked. */
void lsvd_force_gravity(const lsvd_force_config *config, const real_t tool_rot[3][3],
                        const real_t down0[3], real_t out[6]);

/*
 * One sample's reading: the sensor checks, the compensation, the filter, the guard.
 *   reading    in: current_force, six values (any, NaN included).
 *   tool_rot, down0: as lsvd_force_gravity.
 *   dt         in: the sample period, s.
 * Returns 0, LSVD_CTRL_ERR_FORCE_SENSOR or LSVD_CTRL_ERR_FORCE_LIMIT (controller.h); the state
 * keeps the last finite reading (a non-finite one leaves it, but the next finite one is not
 * compared with it: have_raw false). O(1); pointers non-NULL, unchecked.
 */
int lsvd_force_read(lsvd_force_state *state, const lsvd_force_config *config,
                    const real_t reading[6], const real_t tool_rot[3][3], const real_t down0[3],
                    real_t dt);

/* The tare: the bias becomes the last finite reading less the gravity model at tool_rot (the
 * pose of that reading), so that w reads 0 there. Returns LSVD_OK, or LSVD_ERR_ARGUMENT when no
 * finite reading was taken yet (state unchanged). O(1); pointers non-NULL, unchecked. */
int lsvd_force_tare(lsvd_force_state *state, const lsvd_force_config *config,
                    const real_t tool_rot[3][3], const real_t down0[3]);

/*
 * The hybrid law on the commanded twist (above).
 *   xdot       in/out: the commanded twist [v; w], frame 0; its selected linear components
 *              along the task axes replaced.
 *   task_axes  in: task_axes[k] the task frame's axis k in frame 0 (the tool's: R6's column k;
 *              the world's: M^T's column k).
 *   tool_rot   in: R6 as lsvd_force_gravity takes it.
 *   force      in: the (filtered) compensated wrench, sensor frame.
 * Nothing when config->select is 0. O(1); pointers non-NULL, unchecked.
 */
void lsvd_hybrid_twist(lsvd_hybrid_state *state, const lsvd_hybrid_config *config,
                       const real_t task_axes[3][3], const real_t tool_rot[3][3],
                       const real_t force[6], real_t xdot[6]);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_FORCE_H */
