/* controller.c: the Cartesian controller of next_path_point. See lsvd/controller.h. */
#include "lsvd/controller.h"

#include <stddef.h>
#include <string.h>

#include "lsvd/jerk.h"
#include "lsvd/pose.h"
#include "lsvd/reference.h"
#include "lsvd/servo.h"
#include "vec3.h"
#include "cold.h"

#define DEG_R     LSVD_R(0.017453292519943295)
#define LIMIT_TOL LSVD_R(1e-4) /* rad: current_angle may sit this far outside a limit */

/* Preset-specific defaults; every other preset takes the first row's. */
static const struct {
    const char *preset;
    bool zebra_path;
    real_t step_max;       /* rad per sample */
    real_t tool_speed_max; /* m/s */
} preset_defaults[] = {
    {"irb2000", false, LSVD_R(0.0), LSVD_R(1.0)},
    {"zebra0", true, DEG_R, LSVD_R(0.25)}, /* the Zebra-0's 1 degree per sample, 1/4 scale */
};

LSVD_COLD int lsvd_controller_config_init(lsvd_controller_config *config, const char *preset)
{
    int rc;
    size_t k;
    size_t row = 0u;
    if (config == NULL || preset == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    memset(config, 0, sizeof *config);
    rc = lsvd_robot_preset(&config->robot, preset);
    if (rc != LSVD_OK) {
        return rc;
    }
    for (k = 0u; k < sizeof preset_defaults / sizeof preset_defaults[0]; ++k) {
        if (strcmp(preset, preset_defaults[k].preset) == 0) {
            row = k;
        }
    }
    config->method = LSVD_CTRL_LSVD;
    config->eps = LSVD_R(0.04);
    config->gain = LSVD_R(20.0);
    config->rate_hz = LSVD_R(140.0);
    config->source = LSVD_TARGET_PATH;
    config->target_timeout_cycles = 3u;
    config->target_jump_max = LSVD_R(0.05);
    config->target_turn_max = LSVD_R(0.5);
    config->tool_speed_max = preset_defaults[row].tool_speed_max;
    config->tool_angular_speed_max = LSVD_R(3.0);
    config->tool_accel_max = lsvd_tool_accel_default(config->gain, config->tool_speed_max);
    config->tool_angular_accel_max =
        lsvd_tool_accel_default(config->gain, config->tool_angular_speed_max);
    config->limit_tolerance = LIMIT_TOL;
    /* the comparison methods damp at the region bound: each is then tuned as lsvd is */
    config->wdls_lambda = config->eps;
    config->wdls_eps = LSVD_R(0.0); /* the fixed lambda on every singular value */
    config->svf_eps = config->eps;
    config->svf_lambda_max = config->eps;
    config->servo_lower = LSVD_SERVO_LOWER;
    config->servo_hard_stop = LSVD_SERVO_HARD_STOP;
    config->servo_leaving = LSVD_SERVO_LEAVING;
    config->step_max = preset_defaults[row].step_max;
    config->clik_order = 1u;
    lsvd_clik_gains_default(config->gain, config->rate_hz, &config->kp, &config->kd);
    if (preset_defaults[row].zebra_path) {
        lsvd_path_zebra(&config->path);
    } else {
        lsvd_path_paper(&config->path);
    }
    return lsvd_controller_config_check(config, NULL, NULL); /* the presets' too */
}

static bool positive(real_t x)
{
    return lsvd_isfinite(x) && x > LSVD_R(0.0);
}

/* x within [*low, *high], the upper bound compared first; each bound is read only where it is
 * compared or taken */
static inline real_t clamp(real_t x, const real_t *low, const real_t *high)
{
    return x > *high ? *high : x < *low ? *low : x;
}

/* A step scaled toward rest by mu (< 1): its joint rates, its tool twist and next_angle. */
static inline void scale_step(const lsvd_controller *ctrl, const real_t q[6], real_t mu,
                              real_t qdot[6], real_t twist[6], real_t next_angle[6])
{
    int i;
    for (i = 0; i < 6; ++i) {
        qdot[i] = qdot[i] * mu;
        twist[i] = twist[i] * mu;
        next_angle[i] = q[i] + qdot[i] * ctrl->dt;
    }
}

/* Braking before the position limits: a joint approaching a limit slows down at brake_accel so
 * that it arrives at rest, instead of stopping in one step at it (which the tool would feel as an
 * unbounded acceleration). brake_accel is the tool's acceleration limit over the joint's lever
 * (the reach for joints 1-3, the tool's offset from the wrist centre for 4-6), or the angular
 * acceleration limit or the joint's own qddot_max when that is smaller; the zone where it acts is
 * at least one largest step wide, so that outside it no step can cross a limit, and as wide as
 * the jerk-limited stop from the largest step accelerating (jerk.h), so that outside it the
 * bound of lsvd_jerk_limit_step never binds. */
LSVD_COLD static void derive_braking(lsvd_controller *ctrl)
{
    const lsvd_controller_config *cfg = &ctrl->config;
    const lsvd_robot *robot = &cfg->robot;
    const real_t tool_lever = vec3_distance(robot->tool_position, robot->wrist_centre);
    int i;
    for (i = 0; i < 6; ++i) {
        const bool prismatic = ((robot->prismatic >> i) & 1u) != 0u;
        const real_t lever = prismatic ? LSVD_R(1.0) : i < 3 ? robot->reach_radius : tool_lever;
        const real_t speed = ctrl->step_max_up[i] / ctrl->dt;
        real_t a = LSVD_R(0.0); /* 0: no tool acceleration limit (the joint's then) */
        real_t zone = ctrl->step_max_up[i];
        if (cfg->tool_accel_max > LSVD_R(0.0) && lever > LSVD_R(0.0)) {
            a = cfg->tool_accel_max / lever;
        }
        if (!prismatic && cfg->tool_angular_accel_max > LSVD_R(0.0) &&
            (a == LSVD_R(0.0) || cfg->tool_angular_accel_max < a)) {
            a = cfg->tool_angular_accel_max;
        }
        if (a == LSVD_R(0.0) || robot->qddot_max[i] < a) {
            a = robot->qddot_max[i]; /* a joint never brakes harder than it may accelerate */
        }
        if (speed * speed / (LSVD_R(2.0) * a) > zone) {
            zone = speed * speed / (LSVD_R(2.0) * a);
        }
        ctrl->brake_accel[i] = a;
        ctrl->brake_step[i] = a * ctrl->dt * ctrl->dt;
        {
            const real_t s = ctrl->step_max_up[i];
            const real_t jerk_zone =
                s + lsvd_jerk_stop_distance(s, ctrl->accel_step[i], ctrl->brake_step[i],
                                            ctrl->jerk_step[i]);
            zone = jerk_zone > zone ? jerk_zone : zone;
        }
        ctrl->brake_half[i] = LSVD_R(0.5) * a * ctrl->dt * ctrl->dt;
        ctrl->brake_half_sq[i] = ctrl->brake_half[i] * ctrl->brake_half[i];
        ctrl->brake_low[i] = robot->q_min[i] + zone;
        ctrl->brake_high[i] = robot->q_max[i] - zone;
    }
}

/* The largest step of joint i toward a limit `room` away: at rest there, never past it, never
 * more than its largest step. In sampled time, steps that shrink by a dt^2 each cover
 * s^2 / (2 a dt^2) + s / 2 before rest, so s = sqrt((a dt^2 / 2)^2 + 2 a dt^2 room) - a dt^2 / 2
 * (the continuous dt sqrt(2 a room) would stop with a last jump of up to twice a). */
static real_t braking_step(const lsvd_controller *ctrl, int i, real_t room)
{
    const real_t half = ctrl->brake_half[i];
    const real_t s = lsvd_sqrt(ctrl->brake_half_sq[i] + LSVD_R(4.0) * half * room) - half;
    const real_t step = s < ctrl->step_max_up[i] ? s : ctrl->step_max_up[i];
    return room < step ? room : step;
}

/* The bounds a step compares against, from the configuration (once, not per sample). */
LSVD_COLD static void derive_bounds(lsvd_controller *ctrl)
{
    const lsvd_controller_config *cfg = &ctrl->config;
    const real_t limits[4] = {cfg->tool_speed_max, cfg->tool_angular_speed_max,
                              cfg->tool_accel_max * ctrl->dt,
                              cfg->tool_angular_accel_max * ctrl->dt};
    int i;
    for (i = 0; i < 6; ++i) {
        const real_t speed_step = cfg->robot.qdot_max[i] * ctrl->dt;
        ctrl->reading_min[i] = cfg->robot.q_min[i] - cfg->limit_tolerance;
        ctrl->reading_max[i] = cfg->robot.q_max[i] + cfg->limit_tolerance;
        if (cfg->step_max > LSVD_R(0.0) && cfg->step_max < speed_step) {
            ctrl->step_max_up[i] = cfg->step_max;
            ctrl->step_limit_kind[i] = LSVD_LIMIT_STEP;
        } else {
            ctrl->step_max_up[i] = speed_step;
            ctrl->step_limit_kind[i] =
                (uint8_t)(cfg->step_max == speed_step ? LSVD_LIMIT_SPEED | LSVD_LIMIT_STEP
                                                      : LSVD_LIMIT_SPEED);
        }
        ctrl->step_max_down[i] = -ctrl->step_max_up[i];
        ctrl->accel_step[i] = cfg->robot.qddot_max[i] * ctrl->dt * ctrl->dt;
        ctrl->accel_rate[i] = cfg->robot.qddot_max[i] * ctrl->dt;
        ctrl->jerk_step[i] = cfg->robot.qdddot_max[i] * ctrl->dt * ctrl->dt * ctrl->dt;
        /* lsvd_jerk_speed_change(r, d) < x, for a change x <= accel_step toward the limit,
         * only where 2 d r < x^2 + x d + d^2 / 2 */
        {
            const real_t a = ctrl->accel_step[i];
            const real_t d = ctrl->jerk_step[i];
            ctrl->speed_zone[i] = (a * a + a * d + LSVD_R(0.5) * d * d) / (LSVD_R(2.0) * d);
        }
    }
    derive_braking(ctrl);
    for (i = 0; i < 4; ++i) {
        ctrl->has_tool_limit[i] = limits[i] > LSVD_R(0.0);
        ctrl->tool_limit[i] = limits[i];
        ctrl->tool_limit_sq[i] = limits[i] * limits[i];
    }
}

LSVD_COLD int lsvd_controller_init(lsvd_controller *ctrl, const lsvd_controller_config *config)
{
    lsvd_params params;
    real_t dt;
    real_t period = LSVD_R(0.0);
    int rc;
    if (ctrl == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    rc = lsvd_controller_config_check(config, NULL, NULL);
    if (rc != LSVD_OK) {
        return rc;
    }
    if (config->source == LSVD_TARGET_PATH && !positive(config->path.omega)) {
        return LSVD_ERR_ARGUMENT;
    }
    /* eps is checked before anything is written: a refused configuration leaves a running
     * controller as it was */
    if (lsvd_params_init(&params, config->eps) != LSVD_OK) {
        return LSVD_ERR_ARGUMENT;
    }
    dt = LSVD_R(1.0) / config->rate_hz;
    if (config->source == LSVD_TARGET_PATH) {
        period = lsvd_path_period(&config->path, dt);
        if (!(period >= LSVD_R(2.0) && period <= LSVD_PATH_PERIOD_MAX)) {
            return LSVD_ERR_ARGUMENT;
        }
    }
    memset(ctrl, 0, sizeof *ctrl);
    ctrl->params = params;
    ctrl->config = *config;
    ctrl->dt = dt;
    ctrl->path_wrap = period - LSVD_R(1.0);
    ctrl->path = config->path;
    if (config->robot.mounted) { /* the path's velocity is the world's */
        lsvd_vector_from_world(&config->robot, config->path.velocity, ctrl->path.velocity);
    }
    derive_bounds(ctrl);
    {
        const real_t down[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(-1.0)}; /* world gravity */
        lsvd_vector_from_world(&config->robot, down, ctrl->down0);
    }
    lsvd_force_init(&ctrl->force, &config->force, config->rate_hz);
    ctrl->initialised = true;
    return 0;
}

LSVD_COLD int lsvd_controller_tare(lsvd_controller *ctrl)
{
    if (ctrl == NULL || !ctrl->initialised || !lsvd_controller_at_rest(ctrl)) {
        return LSVD_ERR_ARGUMENT;
    }
    if (!ctrl->have_pose) {
        ctrl->force.tare_pending = true; /* no step yet: the first one tares its reading */
        return LSVD_OK;
    }
    /* tool_rotation holds R6 at the last reading, as pose.tool does */
    if (lsvd_force_tare(&ctrl->force, &ctrl->config.force, (const real_t(*)[3])ctrl->tool_rotation,
                        ctrl->down0) != LSVD_OK) {
        return LSVD_ERR_ARGUMENT;
    }
    copy_reals(ctrl->status.force, ctrl->force.filtered, 6);
    return LSVD_OK;
}

bool lsvd_controller_at_rest(const lsvd_controller *ctrl)
{
    int i;
    if (ctrl == NULL) {
        return true;
    }
    for (i = 0; i < 6; ++i) {
        if (ctrl->status.qdot[i] != LSVD_R(0.0)) {
            return false;
        }
    }
    return true;
}

void lsvd_controller_stop(lsvd_controller *ctrl)
{
    if (ctrl != NULL) {
        ctrl->have_target = false; /* the next step stops under control, as on a timeout */
    }
}

LSVD_COLD int lsvd_controller_resume(lsvd_controller *ctrl)
{
    if (ctrl == NULL || !ctrl->initialised || !lsvd_controller_at_rest(ctrl)) {
        return LSVD_ERR_ARGUMENT;
    }
    ctrl->force_stop = 0;
    return LSVD_OK;
}

/* Tool limits by index: speed, angular speed, accel x dt, angular accel x dt. */
#define TOOL_SPEED         0
#define TOOL_ANGULAR_SPEED 1
#define TOOL_ACCEL         2
#define TOOL_ANGULAR_ACCEL 3

/* |v| above tool limit `which` (none set: never) */
static bool above_limit(const lsvd_controller *ctrl, const real_t v[3], int which)
{
    return ctrl->has_tool_limit[which] && vec3_dot(v, v) > ctrl->tool_limit_sq[which];
}

/* |v - prev| above tool limit `which` (as above_limit of the difference). The components are
 * read one by one, as the stores that wrote v wrote them (docs/benchmarks.md#notes-on-the-codes-layout). */
static bool change_above_limit(const lsvd_controller *ctrl, const real_t v[3], const real_t prev[3],
                               int which)
{
    return ctrl->has_tool_limit[which] && vec3_distance_sq(v, prev) > ctrl->tool_limit_sq[which];
}

/* |v| > limit, for a limit of 0 meaning none */
static bool above(const real_t v[3], real_t limit)
{
    return limit > LSVD_R(0.0) && vec3_dot(v, v) > limit * limit;
}

/* The frame-0 copies of what the status gives in the world frame (robot.h, frames): the status
 * itself for a robot without a mount, the controller's own fields for a mounted one. */
static inline const real_t *measured_position(const lsvd_controller *ctrl)
{
    return ctrl->config.robot.mounted ? ctrl->tool_position : ctrl->status.position;
}

static inline const real_t *previous_twist(const lsvd_controller *ctrl)
{
    return ctrl->config.robot.mounted ? ctrl->step_twist : ctrl->status.twist;
}

/* The twist of the step commanded (frame 0) into the state: status.twist in the world frame,
 * and its frame-0 copy for a mounted robot. */
static void keep_twist(lsvd_controller *ctrl, const real_t twist[6])
{
    if (ctrl->config.robot.mounted) {
        copy_reals(ctrl->step_twist, twist, 6);
        lsvd_twist_to_world(&ctrl->config.robot, twist, ctrl->status.twist);
    } else {
        copy_reals(ctrl->status.twist, twist, 6);
    }
}

/* R_e = R_d R^T, row-major as lsvd_rotation_log takes it: the rotation that takes a tool of
 * orientation R to R_d, (R_e)_ij = R_d[i] . R[j] of their rows (Rd and R row-major, flat: C99
 * passes a real_t[3][3] as a const one only through a cast) */
static void rotation_to_target(const real_t *Rd, const real_t *R, real_t Re[9])
{
    int i;
    int j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            Re[3 * i + j] = vec3_dot(&Rd[3 * i], &R[3 * j]);
        }
    }
}

/* Jump and turn checks of a target (frame 0) against the measured tool pose. The turn is the
 * angle of R_d R^T, as a step's tracking error measures it (status.ori_err): a target within
 * target_turn_max is one whose first step sees an ori_err within it. */
static int check_against_tool(const lsvd_controller *ctrl, const lsvd_target *target)
{
    const lsvd_controller_config *cfg = &ctrl->config;
    const real_t *position = measured_position(ctrl);
    real_t d[3];
    real_t Re[9];
    real_t w[3];
    int r;
    for (r = 0; r < 3; ++r) {
        d[r] = target->position[r] - position[r];
    }
    if (above(d, cfg->target_jump_max)) {
        return LSVD_CTRL_ERR_TARGET_JUMP;
    }
    rotation_to_target(&target->rotation[0][0], &ctrl->tool_rotation[0][0], Re);
    if (cfg->target_turn_max > LSVD_R(0.0) && lsvd_rotation_log(Re, w) > cfg->target_turn_max) {
        return LSVD_CTRL_ERR_TARGET_TURN;
    }
    return 0;
}

/* A target in the world frame, in frame 0 (robot.h, frames): the target itself without a mount,
 * else its conversion into *buffer. */
static const lsvd_target *target_in_frame0(const lsvd_robot *robot, const lsvd_target *target,
                                           lsvd_target *buffer)
{
    if (!robot->mounted) {
        return target;
    }
    *buffer = *target;
    lsvd_point_from_world(robot, buffer->position, buffer->position);
    lsvd_rotation_from_world(robot, buffer->rotation);
    lsvd_twist_from_world(robot, buffer->velocity, buffer->velocity);
    return buffer;
}

/* The feed-forward acceleration xddot_d of a streamed target (target, frame 0), for the second
 * order: the backward difference of its feed-forward twist and the previous target's over the
 * cycles between them; 0 for the first target and after a hold, a stop, a timeout or a gap
 * (target_continues false); unchanged when two arrive within one cycle. */
static void target_feed_accel(lsvd_controller *ctrl, const lsvd_target *target)
{
    int k;
    if (!ctrl->have_target || !ctrl->target_continues) {
        for (k = 0; k < 6; ++k) {
            ctrl->target_accel[k] = LSVD_R(0.0);
        }
    } else if (ctrl->target_age > 0u) {
        const real_t per_second = ctrl->config.rate_hz / (real_t)ctrl->target_age;
        for (k = 0; k < 6; ++k) {
            ctrl->target_accel[k] = (target->velocity[k] - ctrl->target.velocity[k]) * per_second;
        }
    }
    ctrl->target_continues = true;
}

int lsvd_controller_set_target(lsvd_controller *ctrl, const lsvd_target *given)
{
    const lsvd_robot *robot;
    const lsvd_target *target;
    lsvd_target buffer;
    real_t cols[3][3];
    real_t d[3];
    int r;
    int c;
    if (ctrl == NULL || !ctrl->initialised) {
        return LSVD_CTRL_ERR_NOT_CONFIGURED;
    }
    if (given == NULL) {
        return LSVD_CTRL_ERR_INVALID_INPUT;
    }
    robot = &ctrl->config.robot;
    target = given;
    if (!all_finite(target->position, 3) || !all_finite(&target->rotation[0][0], 9) ||
        !all_finite(target->velocity, 6)) {
        return LSVD_CTRL_ERR_INVALID_TARGET;
    }
    /* a proper rotation: orthonormal columns (to float rounding of a quaternion's matrix) and
     * det R = (c0 x c1) . c2 = +1, not a reflection */
    for (c = 0; c < 3; ++c) {
        for (r = 0; r < 3; ++r) {
            cols[c][r] = target->rotation[r][c];
        }
    }
    for (r = 0; r < 3; ++r) {
        for (c = r; c < 3; ++c) {
            const real_t want = r == c ? LSVD_R(1.0) : LSVD_R(0.0);
            if (lsvd_fabs(vec3_dot(cols[r], cols[c]) - want) > LSVD_R(1e-3)) {
                return LSVD_CTRL_ERR_INVALID_TARGET;
            }
        }
    }
    vec3_cross(cols[0], cols[1], d);
    if (vec3_dot(d, cols[2]) < LSVD_R(0.0)) {
        return LSVD_CTRL_ERR_INVALID_TARGET;
    }
    /* from here on in frame 0, where the reach, the measured tool and the cycle are */
    target = target_in_frame0(robot, given, &buffer);
    for (r = 0; r < 3; ++r) {
        d[r] = target->position[r] - robot->reach_centre[r];
    }
    if (vec3_dot(d, d) > robot->reach_radius * robot->reach_radius) {
        return LSVD_CTRL_ERR_TARGET_UNREACHABLE;
    }
    if (above_limit(ctrl, &target->velocity[0], TOOL_SPEED) ||
        above_limit(ctrl, &target->velocity[3], TOOL_ANGULAR_SPEED)) {
        return LSVD_CTRL_ERR_TARGET_FEEDFORWARD;
    }
    if (ctrl->have_pose) {
        const int rc = check_against_tool(ctrl, target);
        if (rc != 0) {
            return rc;
        }
    }
    target_feed_accel(ctrl, target);
    ctrl->target = *target;
    ctrl->have_target = true;
    ctrl->target_checked = ctrl->have_pose;
    ctrl->target_age = 0u;
    return 0;
}

void lsvd_controller_missed(lsvd_controller *ctrl, uint32_t periods)
{
    int i;
    if (ctrl == NULL || periods == 0u) {
        return;
    }
    for (i = 0; i < 6; ++i) {
        ctrl->twist[i] = LSVD_R(0.0);
        ctrl->status.twist[i] = LSVD_R(0.0); /* the robot stood still meanwhile */
        ctrl->step_twist[i] = LSVD_R(0.0);
        ctrl->status.qdot[i] = LSVD_R(0.0);
        ctrl->step_change[i] = LSVD_R(0.0);
    }
    ctrl->twist_is_command = true;
    ctrl->target_continues = false;
    ctrl->target_age =
        ctrl->target_age > UINT32_MAX - periods ? UINT32_MAX : ctrl->target_age + periods;
}

/* Stop: next_angle holds current_angle, joint by joint; a joint whose reading is not finite holds
 * the last command (0 if there was none, and the fault tells the caller not to move). */
LSVD_COLD static int hold(lsvd_controller *ctrl, const real_t current_angle[6],
                          real_t next_angle[6], int fault)
{
    int i;
    for (i = 0; i < 6; ++i) {
        if (current_angle != NULL && lsvd_isfinite(current_angle[i])) {
            next_angle[i] = current_angle[i];
        } else {
            next_angle[i] = ctrl->have_last ? ctrl->last[i] : LSVD_R(0.0);
        }
        ctrl->last[i] = next_angle[i];
        ctrl->status.qdot[i] = LSVD_R(0.0);
        ctrl->step_change[i] = LSVD_R(0.0);
        ctrl->status.twist[i] = LSVD_R(0.0);
        ctrl->step_twist[i] = LSVD_R(0.0);
        ctrl->twist[i] = LSVD_R(0.0);
    }
    ctrl->twist_is_command = true;
    ctrl->target_continues = false;
    ctrl->have_last = true;
    ctrl->status.fault = fault;
    return fault;
}

#ifndef LSVD_PRODUCT /* the comparison methods: none in the product build */
/* qdot from a method on the whole Jacobian (DLSI, WDLS, SVF, the Servo-style method, the
 * pseudo-inverse), J built from the generic frames; returns the region mask the local inverse
 * would report. An inverse at its sweep bound (LSVD_NOT_CONVERGED, reference.h) leaves a usable
 * qdot, which is taken. Out of line, so that the frames and J take stack only while it runs, not
 * in every cycle of the local inverse. */
static LSVD_OWN_FRAME int solve_on_jacobian(lsvd_controller *ctrl, const lsvd_pose *pose,
                                            const real_t q[6], const real_t xdot[6], real_t qdot[6])
{
    const lsvd_robot *robot = &ctrl->config.robot;
    const lsvd_controller_config *cfg = &ctrl->config;
    const lsvd_factors *factors = &pose->factors;
    lsvd_frames fr;
    real_t J[36];
    int regions;
    lsvd_frames_eval(robot, q, &fr);
    lsvd_jacobian(robot, &fr, J);
    switch (cfg->method) {
    case LSVD_CTRL_DLSI:
        (void)lsvd_dlsi_inverse(J, ctrl->params.eps, xdot, qdot);
        break;
    case LSVD_CTRL_WDLS:
        if (cfg->wdls_eps > LSVD_R(0.0)) {
            (void)lsvd_wdls_kdl_inverse(J, cfg->wdls_lambda, cfg->wdls_eps, xdot, qdot);
        } else {
            (void)lsvd_wdls_inverse(J, cfg->wdls_lambda, xdot, qdot);
        }
        break;
    case LSVD_CTRL_SVF:
        (void)lsvd_svf_inverse(J, cfg->svf_eps, cfg->svf_lambda_max, xdot, qdot);
        break;
    case LSVD_CTRL_SERVO:
        (void)lsvd_servo_inverse(robot, q, J, xdot, cfg->servo_lower, cfg->servo_hard_stop,
                                 cfg->servo_leaving, qdot, &ctrl->status.scale);
        break;
    default:
        (void)lsvd_pinv_inverse(J, xdot, qdot);
        break;
    }
    /* the same region report as the local inverse gives */
    regions = factors->elbow != LSVD_OUTSIDE ? LSVD_REGION_ELBOW : 0;
    regions |= factors->wrist != LSVD_OUTSIDE ? LSVD_REGION_WRIST : 0;
    if (robot->structure == LSVD_PKS && lsvd_fabs(factors->J11_11) < ctrl->params.eps) {
        regions |= LSVD_REGION_SHOULDER;
    }
    return regions;
}
#endif /* LSVD_PRODUCT */

/* qdot from the configured method; returns the region mask (>= 0) or a negative code. The
 * Servo-style method writes its scale into ctrl->status.scale (1 for the others). The local
 * inverse reads the pose's factors; the other methods build J from the generic frames, and the
 * product build, which has none of them, refuses them (lsvd_controller_init() does first). */
static LSVD_INLINE int solve(lsvd_controller *ctrl, const lsvd_pose *pose, const real_t q[6],
                             const real_t xdot[6], real_t qdot[6])
{
    ctrl->status.scale = LSVD_R(1.0);
    switch (ctrl->config.method) {
    case LSVD_CTRL_LSVD:
        return lsvd_inverse(&ctrl->config.robot, &ctrl->params, LSVD_METHOD_LSVD, &pose->factors,
                            xdot, qdot);
    case LSVD_CTRL_LSVD_ELBOW_RESTRICTED:
        return lsvd_inverse(&ctrl->config.robot, &ctrl->params, LSVD_METHOD_ELBOW_RESTRICTED,
                            &pose->factors, xdot, qdot);
    default:
#ifdef LSVD_PRODUCT
        (void)q;
        return LSVD_ERR_SETTING_HIGH;
#else
        return solve_on_jacobian(ctrl, pose, q, xdot, qdot);
#endif
    }
}

/* The clips themselves, each in a function of its own, apart from its check, so that the
 * scaling's loads of v stay on the path that clips (docs/benchmarks.md#notes-on-the-codes-layout).
 * Each takes the squared length its check computed (above the limit's square), so that a clip
 * costs no second dot product. The checks are out of line too, for the size of the Cortex-M4F's
 * build. */

/* v scaled to the length of tool limit `which`, vv = |v|^2 */
static LSVD_OWN_FRAME void scale_to_limit(const lsvd_controller *ctrl, real_t v[3], real_t vv,
                                          int which)
{
    const real_t scale = ctrl->tool_limit[which] / lsvd_sqrt(vv);
    int k;
    for (k = 0; k < 3; ++k) {
        v[k] = v[k] * scale;
    }
}

/* v moved toward prev to tool limit `which` from it, dd = |v - prev|^2 */
static LSVD_OWN_FRAME void move_to_limit(const lsvd_controller *ctrl, real_t v[3],
                                         const real_t prev[3], real_t dd, int which)
{
    const real_t scale = ctrl->tool_limit[which] / lsvd_sqrt(dd);
    int k;
    for (k = 0; k < 3; ++k) {
        v[k] = prev[k] + (v[k] - prev[k]) * scale;
    }
}

/* Clip v to tool limit `which`; true when it clipped. */
static LSVD_OWN_FRAME bool clip_norm(const lsvd_controller *ctrl, real_t v[3], int which)
{
    real_t vv;
    if (!ctrl->has_tool_limit[which]) {
        return false;
    }
    vv = vec3_dot(v, v);
    if (!(vv > ctrl->tool_limit_sq[which])) {
        return false;
    }
    scale_to_limit(ctrl, v, vv, which);
    return true;
}

/* Move v at most tool limit `which` away from prev; true when it limited. */
static LSVD_OWN_FRAME bool limit_change(const lsvd_controller *ctrl, real_t v[3],
                                        const real_t prev[3], int which)
{
    real_t dd;
    if (!ctrl->has_tool_limit[which]) {
        return false;
    }
    dd = vec3_distance_sq(v, prev);
    if (!(dd > ctrl->tool_limit_sq[which])) {
        return false;
    }
    move_to_limit(ctrl, v, prev, dd, which);
    return true;
}

/* Step 1 of the Cartesian limits (controller.h): speed, then acceleration against the twist
 * commanded (after this shaping) in the previous sample. Both hold after it: the result lies
 * between the previous twist and the speed-clipped one, inside the speed ball. */
static bool shape_twist(const lsvd_controller *ctrl, real_t xdot[6])
{
    bool limited = clip_norm(ctrl, &xdot[0], TOOL_SPEED);
    limited = clip_norm(ctrl, &xdot[3], TOOL_ANGULAR_SPEED) || limited;
    limited = limit_change(ctrl, &xdot[0], &ctrl->twist[0], TOOL_ACCEL) || limited;
    limited = limit_change(ctrl, &xdot[3], &ctrl->twist[3], TOOL_ANGULAR_ACCEL) || limited;
    return limited;
}

/* The factor (<= 1) that brings a twist's linear and angular speeds within the limits. */
static real_t speed_of_twist(const lsvd_controller *ctrl, const real_t twist[6])
{
    real_t scale = LSVD_R(1.0);
    if (above_limit(ctrl, &twist[0], TOOL_SPEED)) {
        scale = ctrl->tool_limit[TOOL_SPEED] / lsvd_sqrt(vec3_dot(&twist[0], &twist[0]));
    }
    if (above_limit(ctrl, &twist[3], TOOL_ANGULAR_SPEED)) {
        const real_t s =
            ctrl->tool_limit[TOOL_ANGULAR_SPEED] / lsvd_sqrt(vec3_dot(&twist[3], &twist[3]));
        scale = s < scale ? s : scale;
    }
    return scale;
}

/* Step 2: twist = J qdot of the step actually commanded (structured, pose.h); returns the
 * factor (<= 1) that brings its linear and angular speeds within the limits. J_w is block
 * lower-triangular (eq. 4), so where the local inverse's block is exact and no joint bound cut
 * the step, that block's motion is the command's own: outside the wrist region w = xdot's w;
 * outside the shoulder and elbow regions v_o4 = v_w = v - w x h, so v = v + (w_m - w) x h.
 * Out of line: it runs only where the inverse is not exact, so an exact step does not carry its
 * frame. */
static LSVD_OWN_FRAME real_t speed_scale(const lsvd_controller *ctrl, const lsvd_pose *pose,
                                         const real_t xdot[6], const real_t qdot[6],
                                         real_t twist[6])
{
    const lsvd_robot *robot = &ctrl->config.robot;
    const uint8_t joint_limits =
        LSVD_LIMIT_SPEED | LSVD_LIMIT_STEP | LSVD_LIMIT_POSITION | LSVD_LIMIT_ACCEL;
    const bool by_blocks = (ctrl->config.method == LSVD_CTRL_LSVD ||
                            ctrl->config.method == LSVD_CTRL_LSVD_ELBOW_RESTRICTED) &&
                           (ctrl->status.limited & joint_limits) == 0u;
    int given = LSVD_TWIST_GIVEN_NONE;
    if (by_blocks && (ctrl->status.regions & (LSVD_REGION_SHOULDER | LSVD_REGION_ELBOW)) == 0) {
        given = LSVD_TWIST_GIVEN_WRIST_CENTRE;
    } else if (by_blocks && (ctrl->status.regions & LSVD_REGION_WRIST) == 0) {
        given = LSVD_TWIST_GIVEN_ANGULAR;
    }
    lsvd_pose_twist_given(robot, pose, qdot, xdot, given, twist);
    return speed_of_twist(ctrl, twist);
}

/* The largest lambda in [0, 1] with |d + lambda e| <= r (1 without a limit); when even lambda = 0
 * is outside, the lambda in [0, 1] that comes closest. */
static real_t largest_fraction(const lsvd_controller *ctrl, const real_t d[3], const real_t e[3],
                               int which)
{
    real_t a;
    real_t b;
    real_t c;
    real_t disc;
    real_t lambda;
    if (!ctrl->has_tool_limit[which]) {
        return LSVD_R(1.0);
    }
    a = vec3_dot(e, e);
    b = vec3_dot(d, e);
    c = vec3_dot(d, d) - ctrl->tool_limit_sq[which];
    if (!(a > LSVD_R(0.0))) {
        return LSVD_R(1.0); /* the twist is p itself */
    }
    if (c > LSVD_R(0.0)) {
        /* even p is too far from the previous twist: the lambda closest to it */
        lambda = -b / a;
        return lambda < LSVD_R(0.0) ? LSVD_R(0.0) : lambda > LSVD_R(1.0) ? LSVD_R(1.0) : lambda;
    }
    disc = b * b - a * c; /* >= 0 since c <= 0 */
    lambda = (lsvd_sqrt(disc) - b) / a;
    return lambda < LSVD_R(1.0) ? lambda : LSVD_R(1.0);
}

/* Step 3 of the Cartesian limits: the motion's own acceleration. True when the step's twist is
 * farther from the twist the previous sample commanded, prev, than a_max dt (alpha_max dt). */
static bool motion_above_limit(const lsvd_controller *ctrl, const real_t twist[6])
{
    const real_t *prev = previous_twist(ctrl);
    return change_above_limit(ctrl, &twist[0], &prev[0], TOOL_ACCEL) ||
           change_above_limit(ctrl, &twist[3], &prev[3], TOOL_ANGULAR_ACCEL);
}

/* Where a blend starts from, as rates within this sample's bounds (a joint braking before a
 * limit may not go on as fast; one with an acceleration the jerk limit keeps from ending at once
 * goes on changing): the previous sample's steps (with_change false), whose twist is close to
 * the previous one, or those steps plus their last change (true), the steps the previous
 * acceleration predicts, whose twist is close to the previous twist plus its change: the one
 * within the tool's acceleration limits of it where the joints' jerk limits allow nothing
 * closer. */
static void previous_rates(const lsvd_controller *ctrl, const real_t step_low[6],
                           const real_t step_high[6], bool with_change, real_t rates[6])
{
    int i;
    for (i = 0; i < 6; ++i) {
        const real_t step =
            ctrl->status.qdot[i] * ctrl->dt + (with_change ? ctrl->step_change[i] : LSVD_R(0.0));
        rates[i] = clamp(step, &step_low[i], &step_high[i]) / ctrl->dt;
    }
}

/* How far a twist is from the previous sample's, in units of the tool's acceleration limits
 * (the larger of its linear and angular change over a_max dt and alpha_max dt; a limit that is
 * off counts 0). */
static real_t excess(const lsvd_controller *ctrl, const real_t twist[6])
{
    const real_t *prev = previous_twist(ctrl);
    real_t worst = LSVD_R(0.0);
    int which;
    for (which = TOOL_ACCEL; which <= TOOL_ANGULAR_ACCEL; ++which) {
        const int at = which == TOOL_ACCEL ? 0 : 3;
        if (ctrl->has_tool_limit[which]) {
            const real_t r = vec3_distance_sq(&twist[at], &prev[at]) / ctrl->tool_limit_sq[which];
            worst = r > worst ? r : worst;
        }
    }
    return worst; /* squared: compared only */
}

/* Where it is (motion_above_limit), the step's twist is moved to within those limits of prev by
 * blending the joint rates with the predicted ones, qdot_prev (previous_rates): J(q) (qdot_prev
 * + lambda (qdot - qdot_prev)) = p + lambda (twist - p) with p = J(q) qdot_prev, lambda as large
 * as both limits allow. A convex combination of two steps within the bounds stays within them,
 * and its speed within the larger of the two. Out of line: its arrays take stack only when it
 * blends. */
static LSVD_OWN_FRAME void blend_motion(const lsvd_controller *ctrl, const lsvd_pose *pose,
                                        const real_t q[6], const real_t step_low[6],
                                        const real_t step_high[6], real_t qdot[6], real_t twist[6],
                                        real_t next_angle[6])
{
    const real_t *prev = previous_twist(ctrl);
    real_t qdot_prev[6];
    real_t d[6];
    real_t e[6];
    real_t p[6];
    real_t lambda;
    real_t angular;
    int i;
    previous_rates(ctrl, step_low, step_high, false, qdot_prev);
    lsvd_pose_twist(&ctrl->config.robot, pose, qdot_prev, p);
    if (motion_above_limit(ctrl, p)) {
        /* the joints' jerk limits keep the previous rates' twist out of reach (the previous
         * changes do not end at once): the predicted steps, where their twist is closer */
        real_t qdot_pred[6];
        real_t p_pred[6];
        previous_rates(ctrl, step_low, step_high, true, qdot_pred);
        lsvd_pose_twist(&ctrl->config.robot, pose, qdot_pred, p_pred);
        if (excess(ctrl, p_pred) < excess(ctrl, p)) {
            copy_reals(qdot_prev, qdot_pred, 6);
            copy_reals(p, p_pred, 6);
        }
    }
    for (i = 0; i < 6; ++i) {
        d[i] = p[i] - prev[i];
        e[i] = twist[i] - p[i];
    }
    lambda = largest_fraction(ctrl, &d[0], &e[0], TOOL_ACCEL);
    angular = largest_fraction(ctrl, &d[3], &e[3], TOOL_ANGULAR_ACCEL);
    lambda = angular < lambda ? angular : lambda;
    for (i = 0; i < 6; ++i) {
        qdot[i] = qdot_prev[i] + lambda * (qdot[i] - qdot_prev[i]);
        next_angle[i] = q[i] + qdot[i] * ctrl->dt;
        twist[i] = p[i] + lambda * e[i];
    }
}

/* The smallest mu in [0, 1] with |v + mu (w - v)| within tool limit `which` (a speed): 0 when v
 * is within it or the limit is off, 1 when the segment never enters it. */
static real_t entry_fraction(const lsvd_controller *ctrl, const real_t v[3], const real_t w[3],
                             int which)
{
    real_t e[3];
    real_t a;
    real_t b;
    real_t c;
    real_t disc;
    real_t mu;
    if (!above_limit(ctrl, v, which)) {
        return LSVD_R(0.0);
    }
    e[0] = w[0] - v[0];
    e[1] = w[1] - v[1];
    e[2] = w[2] - v[2];
    a = vec3_dot(e, e);
    b = vec3_dot(v, e);
    c = vec3_dot(v, v) - ctrl->tool_limit_sq[which]; /* > 0 */
    disc = b * b - a * c;
    if (!(a > LSVD_R(0.0)) || !(disc >= LSVD_R(0.0)) || !(b < LSVD_R(0.0))) {
        return LSVD_R(1.0); /* the line misses the ball, or leads away from it */
    }
    mu = (-b - lsvd_sqrt(disc)) / a;
    return mu < LSVD_R(1.0) ? mu : LSVD_R(1.0);
}

/* After a scaling toward rest (the speed limits), a joint's step may lie outside its bounds
 * (its acceleration and jerk limits): the step is then moved toward the previous steps
 * (previous_rates, within the bounds), anchor + mu (step - anchor), with the largest mu that
 * brings every joint within its bounds. Its twist lies between the two rates' twists, so the
 * speed and tool acceleration limits hold as for either. True when it moved the step. Out of
 * line: its arrays take stack only when it acts. */
static LSVD_OWN_FRAME bool keep_joint_accel(lsvd_controller *ctrl, const lsvd_pose *pose,
                                            const real_t q[6], const real_t step_low[6],
                                            const real_t step_high[6], real_t qdot[6],
                                            real_t twist[6], real_t next_angle[6])
{
    real_t anchor[6];
    real_t p[6];
    real_t mu = LSVD_R(1.0);
    int i;
    previous_rates(ctrl, step_low, step_high, false, anchor);
    for (i = 0; i < 6; ++i) {
        const real_t step = qdot[i] * ctrl->dt;
        const real_t from = anchor[i] * ctrl->dt;
        if (step > step_high[i] || step < step_low[i]) {
            const bool up = step > step_high[i];
            const real_t bound = up ? step_high[i] : step_low[i];
            /* from lies within the bounds but for the rounding of its rate: where that puts it
             * beyond step, the blend stays at from (mu 0) */
            const real_t gap = step - from;
            const real_t m =
                (up ? gap > LSVD_R(0.0) : gap < LSVD_R(0.0)) ? (bound - from) / gap : LSVD_R(0.0);
            mu = m < mu ? (m > LSVD_R(0.0) ? m : LSVD_R(0.0)) : mu;
        }
    }
    if (!(mu < LSVD_R(1.0))) {
        return false;
    }
    lsvd_pose_twist(&ctrl->config.robot, pose, anchor, p);
    for (i = 0; i < 6; ++i) {
        const real_t step =
            clamp((anchor[i] + mu * (qdot[i] - anchor[i])) * ctrl->dt, &step_low[i], &step_high[i]);
        qdot[i] = step / ctrl->dt;
        next_angle[i] = q[i] + step;
        twist[i] = p[i] + mu * (twist[i] - p[i]);
    }
    /* the previous rates' twist at this pose may be over the speed limits by the Jacobian's
     * change over a sample: toward the slowest steps within the bounds (each joint's closest to
     * rest) as far as the speed limits ask, then, where even those are too fast, the speed
     * limits come first */
    if (speed_of_twist(ctrl, twist) < LSVD_R(1.0)) {
        for (i = 0; i < 6; ++i) {
            anchor[i] = (step_low[i] > LSVD_R(0.0)    ? step_low[i]
                         : step_high[i] < LSVD_R(0.0) ? step_high[i]
                                                      : LSVD_R(0.0)) /
                        ctrl->dt;
        }
        lsvd_pose_twist(&ctrl->config.robot, pose, anchor, p);
        mu = entry_fraction(ctrl, &twist[0], &p[0], TOOL_SPEED);
        {
            const real_t angular = entry_fraction(ctrl, &twist[3], &p[3], TOOL_ANGULAR_SPEED);
            mu = angular > mu ? angular : mu;
        }
        for (i = 0; i < 6; ++i) {
            qdot[i] = qdot[i] + mu * (anchor[i] - qdot[i]);
            twist[i] = twist[i] + mu * (p[i] - twist[i]);
            next_angle[i] = q[i] + qdot[i] * ctrl->dt;
        }
        mu = speed_of_twist(ctrl, twist);
        if (mu < LSVD_R(1.0)) {
            scale_step(ctrl, q, mu, qdot, twist, next_angle);
            ctrl->status.limited |= LSVD_LIMIT_TOOL_FIRST;
        }
    }
    ctrl->status.limited |= LSVD_LIMIT_ACCEL;
    return true;
}

/* A controlled stop (IEC 60204-1 category 2), for a fault after the pose is known: the steps
 * scaled toward rest together, s' = (1 + rho) s, rho from jerk.h's stop law of the common
 * scale (1, rho_prev) with the limits of the joint that binds first, each joint's qddot_max dt^2
 * and qdddot_max dt^3 over its |s|, and the tool's a_max dt and alpha_max dt over its speeds of
 * now (the law is homogeneous: scaling every step by 1 + rho each sample follows the one law of
 * the scale that started at 1). So the tool decelerates along its path, every joint within its
 * limits and none reverses, and all reach rest in the same sample. rho is kept where every
 * joint's jerk allows it; where the previous changes are not along the steps (the motion
 * turns), each joint's change moves toward rho s by at most its jerk step until they are.
 * Each step then within this sample's bounds (the braking before the position limits); at
 * rest, a hold. Returns fault. */
static LSVD_OWN_FRAME int stop_motion(lsvd_controller *ctrl, const lsvd_pose *pose,
                                      const real_t q[6], const real_t step_low[6],
                                      const real_t step_high[6], real_t next_angle[6], int fault)
{
    const lsvd_robot *robot = &ctrl->config.robot;
    real_t now[6];
    real_t alpha = LSVD_R(0.0); /* the scale's limits, from the joint that binds first */
    real_t delta = LSVD_R(0.0);
    real_t lead = LSVD_R(0.0); /* the largest |s|, whose change gives rho_prev */
    real_t rho_prev = LSVD_R(0.0);
    real_t low = LSVD_R(-1.0); /* rho within every joint's jerk: [low, high] */
    real_t high = LSVD_R(1.0);
    real_t rho;
    bool along = true;
    int i;
    ctrl->target_continues = false; /* the next target's acceleration starts from 0 */
    if (lsvd_controller_at_rest(ctrl)) {
        return hold(ctrl, q, next_angle, fault);
    }
    for (i = 0; i < 6; ++i) {
        const real_t s = ctrl->status.qdot[i] * ctrl->dt;
        const real_t size = lsvd_fabs(s);
        if (size > LSVD_R(0.0)) {
            const real_t a = ctrl->accel_step[i] / size;
            const real_t d = ctrl->jerk_step[i] / size;
            const real_t u = ctrl->step_change[i] / s;
            alpha = alpha == LSVD_R(0.0) || a < alpha ? a : alpha;
            delta = delta == LSVD_R(0.0) || d < delta ? d : delta;
            low = u - d > low ? u - d : low;
            high = u + d < high ? u + d : high;
            if (size > lead) {
                lead = size;
                rho_prev = u;
            }
        } else if (lsvd_fabs(ctrl->step_change[i]) > ctrl->jerk_step[i]) {
            along = false; /* a joint at rest whose change its jerk cannot end now */
        }
    }
    lsvd_pose_twist(robot, pose, ctrl->status.qdot, now);
    for (i = TOOL_ACCEL; i <= TOOL_ANGULAR_ACCEL; ++i) {
        const real_t *v = i == TOOL_ACCEL ? &now[0] : &now[3];
        const real_t vv = vec3_dot(v, v);
        if (ctrl->has_tool_limit[i] && alpha * alpha * vv > ctrl->tool_limit_sq[i]) {
            alpha = ctrl->tool_limit[i] / lsvd_sqrt(vv);
        }
    }
    rho = lsvd_jerk_stop_change(LSVD_R(1.0), rho_prev, alpha, delta);
    along = along && low <= high;
    if (along) {
        rho = rho < low ? low : rho > high ? high : rho;
    }
    for (i = 0; i < 6; ++i) {
        const real_t s = ctrl->status.qdot[i] * ctrl->dt;
        const real_t u = ctrl->step_change[i];
        real_t change = rho * s;
        real_t step;
        if (!along) {
            const real_t d = ctrl->jerk_step[i];
            change = change > u + d ? u + d : change < u - d ? u - d : change;
        }
        step = clamp(s + change, &step_low[i], &step_high[i]);
        ctrl->step_change[i] = step - s;
        ctrl->status.qdot[i] = step / ctrl->dt;
        next_angle[i] = q[i] + step;
        ctrl->last[i] = next_angle[i];
    }
    lsvd_pose_twist(robot, pose, ctrl->status.qdot, ctrl->twist);
    keep_twist(ctrl, ctrl->twist);
    ctrl->twist_is_command = true;
    ctrl->have_last = true;
    ctrl->status.fault = fault;
    return fault;
}

/* The step commands exactly the shaped twist: the local inverse outside every region, no joint
 * limit touched. */
static bool exact_step(const lsvd_controller *ctrl)
{
    const uint8_t joint_limits =
        LSVD_LIMIT_SPEED | LSVD_LIMIT_STEP | LSVD_LIMIT_POSITION | LSVD_LIMIT_ACCEL;
    return (ctrl->config.method == LSVD_CTRL_LSVD ||
            ctrl->config.method == LSVD_CTRL_LSVD_ELBOW_RESTRICTED) &&
           ctrl->status.regions == 0 && (ctrl->status.limited & joint_limits) == 0u;
}

/* The work of one cycle, from the reading to the command, passed from phase to phase (on the
 * step's stack). */
typedef struct {
    real_t q[6];         /* the reading, within the joint limits */
    real_t step_low[6];  /* this step's bounds, per joint */
    real_t step_high[6]; /* (the speed, step, braking, acceleration and jerk limits) */
    lsvd_pose pose;      /* the pose and the factors at q */
    real_t xdot[6];      /* the tool twist: xdot_d, then xdot_d + K e (the second order:
                            J(q) qdot + a dt), then shaped */
    real_t held[6];      /* the second order: J(q) qdot of the previous rates */
} cycle_work;

/* The motion commanded, from the inverse on: apart from cycle_work, so that it takes the stack
 * the target and the tracking error took before it. */
typedef struct {
    real_t qdot[6];  /* the joint rates: the inverse's, then within the limits */
    real_t twist[6]; /* the step's own tool twist, J(q) qdot */
} joint_motion;

/* The orientation R_d of a target, by rows. */
typedef real_t rotation_row[3];

/* No controller to run: next_angle holds a finite reading, or is 0 (nothing else is known). */
static int hold_unconfigured(const real_t current_angle[6], real_t next_angle[6])
{
    int i;
    if (current_angle != NULL && all_finite(current_angle, 6)) {
        memcpy(next_angle, current_angle, 6 * sizeof next_angle[0]);
    } else {
        for (i = 0; i < 6; ++i) {
            next_angle[i] = LSVD_R(0.0);
        }
    }
    return LSVD_CTRL_ERR_NOT_CONFIGURED;
}

/* The sample's clock: the status's time, and the path's within its period (returned, 0 for a
 * streamed source). */
static real_t advance_clock(lsvd_controller *ctrl)
{
    real_t path_t = LSVD_R(0.0);
    ctrl->status.cycle = ctrl->status.cycle + 1u;
    ctrl->status.limited = 0u;
    ctrl->status.t = (real_t)(ctrl->status.cycle - 1u) * ctrl->dt;
    if (ctrl->config.source == LSVD_TARGET_PATH) {
        /* the path's time within its period, from a count of samples that stays exact: one
         * more sample, or, from path_wrap = period - 1 on, one more less the period, as one
         * subtraction (exact by Sterbenz's lemma: the count is within [path_wrap, period));
         * every count is a multiple of the period's last place below the period, so each sum
         * is exact too. Its sine's argument stays below 2 pi. */
        path_t = ctrl->path_sample * ctrl->dt;
        if (ctrl->path_sample >= ctrl->path_wrap) {
            ctrl->path_sample = ctrl->path_sample - ctrl->path_wrap;
        } else {
            ctrl->path_sample = ctrl->path_sample + LSVD_R(1.0);
        }
    }
    return path_t;
}

/* Joint i's acceleration and jerk bounds on its step: within accel_step of the previous step,
 * its change within jerk_step of the previous change; then a jerk-limited way to rest left
 * before the speed and position limits (jerk.h), which comes first where they conflict, and the
 * bounds of the reading first of all (a limit is never crossed). Bit i of accel_low
 * (accel_high) is set where these bounds set the step's lower (upper) bound. */
static void accel_bounds(const lsvd_controller *ctrl, int i, cycle_work *c, unsigned *accel_low,
                         unsigned *accel_high)
{
    const lsvd_controller_config *cfg = &ctrl->config;
    const real_t prev = ctrl->status.qdot[i] * ctrl->dt;
    const real_t u = ctrl->step_change[i];
    const real_t d = ctrl->jerk_step[i];
    /* as changes of the step first: within accel_step, within d of u */
    real_t up = u + d < ctrl->accel_step[i] ? u + d : ctrl->accel_step[i];
    real_t down = u - d > -ctrl->accel_step[i] ? u - d : -ctrl->accel_step[i];
    real_t v;
    /* the speed bound binds only within speed_zone of the limit (derive_bounds) */
    if (ctrl->step_max_up[i] - prev < ctrl->speed_zone[i]) {
        v = lsvd_jerk_speed_change(ctrl->step_max_up[i] - prev, d);
        up = v < up ? v : up;
        down = v < down ? v : down;
    }
    if (prev - ctrl->step_max_down[i] < ctrl->speed_zone[i]) {
        v = -lsvd_jerk_speed_change(prev - ctrl->step_max_down[i], d);
        down = v > down ? v : down;
        up = v > up ? v : up;
    }
    up = prev + up;
    down = prev + down;
    bool up_by_limit = false; /* the position limit's bound is the one that binds */
    bool down_by_limit = false;
    if (c->q[i] > ctrl->brake_high[i]) {
        v = lsvd_jerk_limit_step(cfg->robot.q_max[i] - c->q[i], prev, u, up, ctrl->brake_step[i],
                                 d);
        up_by_limit = v < up;
        up = v < up ? v : up;
        down = v < down ? v : down;
    }
    if (c->q[i] < ctrl->brake_low[i]) {
        v = -lsvd_jerk_limit_step(c->q[i] - cfg->robot.q_min[i], -prev, -u, -down,
                                  ctrl->brake_step[i], d);
        down_by_limit = v > down;
        down = v > down ? v : down;
        up = v > up ? v : up;
    }
    if (up < c->step_high[i]) {
        c->step_high[i] = up < c->step_low[i] ? c->step_low[i] : up;
        *accel_high |= up_by_limit ? 0u : 1u << i;
    }
    if (down > c->step_low[i]) {
        c->step_low[i] = down > c->step_high[i] ? c->step_high[i] : down;
        *accel_low |= down_by_limit ? 0u : 1u << i;
    }
}

/* The reading and the bounds of each joint's step (reading). A reading within the tolerance
 * outside a limit is taken as at the limit, so that every command below lies within the limits;
 * farther out it is a fault (false). Near a limit the step toward it is bounded by the braking
 * distance (derive_braking), and everywhere by the joint's acceleration and jerk. */
static bool read_joints(const lsvd_controller *ctrl, const real_t current_angle[6], cycle_work *c,
                        unsigned *accel_low, unsigned *accel_high)
{
    const lsvd_controller_config *cfg = &ctrl->config;
    int i;
    for (i = 0; i < 6; ++i) {
        c->q[i] = current_angle[i];
        c->step_low[i] = ctrl->step_max_down[i];
        c->step_high[i] = ctrl->step_max_up[i];
        /* inside both braking zones' bounds (none when the zones overlap): nothing to do */
        if (!(c->q[i] >= ctrl->brake_low[i] && c->q[i] <= ctrl->brake_high[i])) {
            if (c->q[i] < ctrl->reading_min[i] || c->q[i] > ctrl->reading_max[i]) {
                return false;
            }
            if (c->q[i] < cfg->robot.q_min[i]) {
                c->q[i] = cfg->robot.q_min[i];
            } else if (c->q[i] > cfg->robot.q_max[i]) {
                c->q[i] = cfg->robot.q_max[i];
            }
            if (c->q[i] < ctrl->brake_low[i]) {
                c->step_low[i] = -braking_step(ctrl, i, c->q[i] - cfg->robot.q_min[i]);
            }
            if (c->q[i] > ctrl->brake_high[i]) {
                c->step_high[i] = braking_step(ctrl, i, cfg->robot.q_max[i] - c->q[i]);
            }
        }
        accel_bounds(ctrl, i, c, accel_low, accel_high);
    }
    return true;
}

/* The pose and the factors at the reading (kinematics), and the tool's pose they measure, which
 * the targets are checked against (frame 0; status.position in the world frame). */
static void measure_tool(lsvd_controller *ctrl, cycle_work *c)
{
    int k;
    if (ctrl->config.generic_kinematics) {
        lsvd_pose_eval_generic(&ctrl->config.robot, c->q, ctrl->params.eps, &c->pose);
    } else {
        lsvd_pose_eval(&ctrl->config.robot, c->q, ctrl->params.eps, &c->pose);
    }
    if (ctrl->config.robot.mounted) {
        vec3_copy(c->pose.o6, ctrl->tool_position);
        lsvd_point_to_world(&ctrl->config.robot, c->pose.o6, ctrl->status.position);
    } else {
        vec3_copy(c->pose.o6, ctrl->status.position);
    }
    for (k = 0; k < 3; ++k) {
        vec3_copy(c->pose.tool[k], ctrl->tool_rotation[k]);
    }
    ctrl->have_pose = true;
}

/* The target of this sample (target): the desired pose p_d, R_d and feed-forward xdot_d, from
 * the path (started at the pose of the first call) or the streamed target, and xddot_d into
 * xddot_d unless NULL (the second order). Returns 0, or the
 * fault that stops the motion: a streamed target refused at its first use, or none (timeout). */
static int desired_motion(lsvd_controller *ctrl, real_t path_t, cycle_work *c, real_t pd[3],
                          rotation_row **Rd, real_t *xddot_d)
{
    const lsvd_controller_config *cfg = &ctrl->config;
    if (cfg->source == LSVD_TARGET_PATH) {
        if (!ctrl->started) {
            memcpy(ctrl->p0, c->pose.o6, sizeof ctrl->p0);
            memcpy(ctrl->R0, c->pose.tool, sizeof ctrl->R0);
            ctrl->started = true;
        }
        if (xddot_d != NULL) {
            lsvd_path_eval_accel(&ctrl->path, path_t, ctrl->p0, pd, c->xdot, xddot_d);
            xddot_d[3] = xddot_d[4] = xddot_d[5] = LSVD_R(0.0);
        } else {
            lsvd_path_eval(&ctrl->path, path_t, ctrl->p0, pd, c->xdot);
        }
        c->xdot[3] = c->xdot[4] = c->xdot[5] = LSVD_R(0.0);
        *Rd = ctrl->R0;
        return 0;
    }
    if (ctrl->have_target && !ctrl->target_checked) {
        /* set before any sample had measured the tool: checked now, at its first use */
        const int rc = check_against_tool(ctrl, &ctrl->target);
        ctrl->target_checked = true;
        if (rc != 0) {
            ctrl->have_target = false;
            return rc;
        }
    }
    if (!ctrl->have_target || ctrl->target_age >= cfg->target_timeout_cycles) {
        ctrl->target_age = ctrl->have_target ? ctrl->target_age + 1u : 0u;
        return LSVD_CTRL_ERR_TARGET_TIMEOUT;
    }
    ctrl->target_age = ctrl->target_age + 1u;
    vec3_copy(ctrl->target.position, pd);
    copy_reals(c->xdot, ctrl->target.velocity, 6);
    if (xddot_d != NULL) {
        copy_reals(xddot_d, ctrl->target_accel, 6);
    }
    *Rd = ctrl->target.rotation;
    return 0;
}

/* The tracking error e = [p_d - p; e_o], e_o = theta k the logarithm of R_e = R_d R^T (the
 * rotation that takes the tool to its target, lsvd_rotation_log), and for the first order the
 * command xdot = xdot_d + K e (tracking; the second order's law is second_order()'s, from
 * xdot_d as it is); |p_d - p| and theta into the status. e in: p_d in its first three; out:
 * [p_d - p; e_o]. R_e's skew part is Chiaverini's n x n_d + s x s_d + a x a_d. A frame of its
 * own: R_e is not on the stack of the inverse. */
static LSVD_OWN_FRAME void track(lsvd_controller *ctrl, cycle_work *c, rotation_row *Rd,
                                 real_t e[6])
{
    real_t *ep = &e[0];
    real_t *eo = &e[3];
    real_t Re[9];
    int k;
    rotation_to_target(&Rd[0][0], &c->pose.tool[0][0], Re);
    ctrl->status.ori_err = lsvd_rotation_log(Re, eo);
    for (k = 0; k < 3; ++k) {
        ep[k] = ep[k] - c->pose.o6[k];
    }
    if (ctrl->config.clik_order != 2u) {
        for (k = 0; k < 6; ++k) {
            c->xdot[k] = c->xdot[k] + ctrl->config.gain * e[k];
        }
    }
    ctrl->status.pos_err = lsvd_sqrt(vec3_dot(ep, ep));
}

/* The second-order CLIK's command (eq. 19, controller.h), after track(): with qdot the previous
 * rates, the tool acceleration a = xddot_d - Jdot(q) qdot + K_D edot + K_P e and the commanded
 * twist xdot = J(q) qdot + a dt into c->xdot, J(q) qdot into c->held (the inverse takes the
 * difference). J(q) qdot is the twist of the period just ended, so edot compares it with that
 * period's desired twist: xdot_d - xddot_d dt for a streamed target, whose feed-forward is its
 * coming period's (target.h), and xdot_d - xddot_d dt / 2 for the path, whose velocity is the
 * instant's. xdot_d in c->xdot (overwritten), xddot_d in; e in: track()'s [p_d - p; e_o]. */
static LSVD_OWN_FRAME void second_order(const lsvd_controller *ctrl, cycle_work *c,
                                        const real_t xddot_d[6], const real_t e[6])
{
    const real_t *xdot_d = c->xdot; /* track() left it as the target gave it */
    const lsvd_controller_config *cfg = &ctrl->config;
    const real_t lag = cfg->source == LSVD_TARGET_PATH ? LSVD_R(0.5) * ctrl->dt : ctrl->dt;
    real_t jdot[6];
    int k;
    lsvd_pose_twist(&cfg->robot, &c->pose, ctrl->status.qdot, c->held);
    lsvd_pose_jdot_qdot(&cfg->robot, &c->pose, ctrl->status.qdot, jdot);
    for (k = 0; k < 6; ++k) {
        const real_t edot = xdot_d[k] - lag * xddot_d[k] - c->held[k];
        const real_t a = xddot_d[k] - jdot[k] + cfg->kd * edot + cfg->kp * e[k];
        c->xdot[k] = c->held[k] + a * ctrl->dt;
    }
}

/* The joint rates of the shaped twist by the configured method (inverse). Returns 0, or the
 * fault that stops the motion: the inverse refused the configuration, or a rate not finite. */
static int invert(lsvd_controller *ctrl, const cycle_work *c, joint_motion *m)
{
    int regions;
    int i;
    if (ctrl->config.clik_order == 2u) {
        /* qdot + qddot dt = qdot + J^+ (xdot - J(q) qdot): the inverse of the change; the
         * Servo-style method's scale (1 for the others) scales the rates kept too, so that
         * its halt stops the motion as in the first order */
        real_t change[6];
        for (i = 0; i < 6; ++i) {
            change[i] = c->xdot[i] - c->held[i];
        }
        regions = solve(ctrl, &c->pose, c->q, change, m->qdot);
        for (i = 0; i < 6; ++i) {
            m->qdot[i] = ctrl->status.scale * ctrl->status.qdot[i] + m->qdot[i];
        }
    } else {
        regions = solve(ctrl, &c->pose, c->q, c->xdot, m->qdot);
    }
    if (regions < 0) {
        return LSVD_CTRL_ERR_SOLVER;
    }
    ctrl->status.regions = regions;
    return all_finite(m->qdot, 6) ? 0 : LSVD_CTRL_ERR_NUMERIC;
}

/* The joints' limits (joints): speed (Table III), step and the braking before the position
 * limits as one bound on each step (the reading's); a step beyond it is clipped to it, or,
 * where the acceleration or jerk limit set the bound, moved toward the step the stop law of the
 * difference wants. next_angle = q + qdot dt. */
static void bound_joints(lsvd_controller *ctrl, const cycle_work *c, unsigned accel_low,
                         unsigned accel_high, joint_motion *m, real_t next_angle[6])
{
    int i;
    for (i = 0; i < 6; ++i) {
        real_t step = m->qdot[i] * ctrl->dt;
        if (step > c->step_high[i] || step < c->step_low[i]) {
            const bool up = step > c->step_high[i];
            const real_t bound = up ? c->step_high[i] : c->step_low[i];
            const real_t largest = up ? ctrl->step_max_up[i] : ctrl->step_max_down[i];
            const bool by_accel = (((up ? accel_high : accel_low) >> i) & 1u) != 0u;
            if (by_accel) {
                /* toward the step wanted by the stop law of the difference, so that the joint
                 * arrives at it without overshooting (as if it stayed), within the bounds */
                const real_t prev = ctrl->status.qdot[i] * ctrl->dt;
                const real_t change = lsvd_jerk_stop_change(
                    prev - step, ctrl->step_change[i], ctrl->accel_step[i], ctrl->jerk_step[i]);
                step = clamp(prev + change, &c->step_low[i], &c->step_high[i]);
            } else {
                step = bound;
            }
            ctrl->status.limited |= by_accel           ? (uint8_t)LSVD_LIMIT_ACCEL
                                    : bound == largest ? ctrl->step_limit_kind[i]
                                                       : (uint8_t)LSVD_LIMIT_POSITION;
            m->qdot[i] = step / ctrl->dt;
        }
        next_angle[i] = c->q[i] + step;
    }
}

/* Step 2 of the Cartesian limits (twist): the tool twist of the step itself, and the step scaled
 * down to the speed limits, which then hold even where the inverse is not exact (the scaled
 * step lies between the reading and the joint-limited command). Where the step is exact (the
 * local inverse outside every region, no joint limit touched) its twist is the shaped command,
 * within them already. Returns whether it is exact; *scaled, whether it was scaled. */
static bool bound_tool_speed(lsvd_controller *ctrl, const cycle_work *c, joint_motion *m,
                             real_t next_angle[6], bool *scaled)
{
    const bool exact = exact_step(ctrl);
    real_t scale;
    if (exact) {
        copy_reals(m->twist, c->xdot, 6);
        scale = LSVD_R(1.0);
    } else {
        scale = speed_scale(ctrl, &c->pose, c->xdot, m->qdot, m->twist);
    }
    *scaled = scale < LSVD_R(1.0);
    if (*scaled) {
        ctrl->status.limited |= LSVD_LIMIT_TOOL;
        scale_step(ctrl, c->q, scale, m->qdot, m->twist, next_angle);
    }
    return exact;
}

/* Step 3 of the Cartesian limits (motion): the motion's own acceleration, by the blend with the
 * previous rates where the step's twist is too far from the previous one (an exact step after
 * an exact one is not: the shaping bounded its change), the speed limits again after the blend,
 * and, after any scaling toward rest, the joints' acceleration and jerk bounds. Returns whether
 * a blend moved the step. */
static bool bound_motion_accel(lsvd_controller *ctrl, const cycle_work *c, bool exact, bool scaled,
                               joint_motion *m, real_t next_angle[6])
{
    bool blended = !(exact && ctrl->twist_is_command) && motion_above_limit(ctrl, m->twist);
    if (blended) {
        real_t scale;
        blend_motion(ctrl, &c->pose, c->q, c->step_low, c->step_high, m->qdot, m->twist,
                     next_angle);
        ctrl->status.limited |= LSVD_LIMIT_TOOL;
        /* the blend stays within the larger of two speeds, and the previous rates' twist here
         * may exceed the limits: the speed limits come first */
        scale = speed_of_twist(ctrl, m->twist);
        if (scale < LSVD_R(1.0)) {
            scaled = true;
            scale_step(ctrl, c->q, scale, m->qdot, m->twist, next_angle);
        }
    }
    /* a scaling toward rest may have changed a joint's rate by more than it may accelerate */
    if (scaled && keep_joint_accel(ctrl, &c->pose, c->q, c->step_low, c->step_high, m->qdot,
                                   m->twist, next_angle)) {
        blended = true;
    }
    return blended;
}

/* The step commanded: its rates, their change (the acceleration the jerk limit starts from) and
 * its twist into the state, next_angle kept for a hold. */
static int command(lsvd_controller *ctrl, const joint_motion *m, const real_t next_angle[6],
                   bool twist_is_command)
{
    int i;
    ctrl->twist_is_command = twist_is_command;
    for (i = 0; i < 6; ++i) {
        ctrl->step_change[i] = (m->qdot[i] - ctrl->status.qdot[i]) * ctrl->dt;
        ctrl->status.qdot[i] = m->qdot[i];
    }
    keep_twist(ctrl, m->twist);
    copy_reals(ctrl->last, next_angle, 6);
    ctrl->have_last = true;
    ctrl->status.fault = LSVD_CTRL_OK;
    return LSVD_CTRL_OK;
}

/* The force reading at the pose of this sample (force.h): its compensated (filtered) wrench
 * into the status. Returns 0, or the fault that stops the motion (FORCE_SENSOR, FORCE_LIMIT),
 * latched in force_stop until lsvd_controller_resume(), which also forgets a streamed target:
 * after it the motion resumes with a new target only. The latched fault while it lasts. */
static LSVD_OWN_FRAME int read_force(lsvd_controller *ctrl, const cycle_work *c,
                                     const real_t current_force[6])
{
    int rc;
    if (ctrl->force.tare_count != 0u && ctrl->force.tare_count < LSVD_FORCE_TARE_SAMPLES &&
        !lsvd_controller_at_rest(ctrl)) {
        ctrl->force.tare_count = LSVD_FORCE_TARE_SAMPLES; /* the tare's mean takes rest only */
    }
    rc = lsvd_force_read(&ctrl->force, &ctrl->config.force, current_force, c->pose.tool,
                         ctrl->down0, ctrl->dt);
    copy_reals(ctrl->status.force, ctrl->force.filtered, 6);
    if (rc != 0) {
        ctrl->force_stop = rc;
    }
    if (ctrl->force_stop != 0) {
        ctrl->have_target = false;
        ctrl->hybrid.contact = false;
        ctrl->status.contact = false;
    }
    return ctrl->force_stop;
}

/* Hybrid control (force.h): the force-controlled components of the commanded twist, along the
 * task axes of the tool (R6's columns) or of the world (M^T's: the world's axes in frame 0). */
static LSVD_OWN_FRAME void force_law(lsvd_controller *ctrl, cycle_work *c)
{
    const lsvd_hybrid_config *h = &ctrl->config.hybrid;
    real_t axes[3][3];
    int k;
    int j;
    if (h->select == 0u) {
        return;
    }
    for (k = 0; k < 3; ++k) {
        if (h->frame != 0u) {
            real_t axis[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
            axis[k] = LSVD_R(1.0);
            lsvd_vector_from_world(&ctrl->config.robot, axis, axes[k]);
        } else {
            for (j = 0; j < 3; ++j) {
                axes[k][j] = c->pose.tool[j][k]; /* R6's column k */
            }
        }
    }
    lsvd_hybrid_twist(&ctrl->hybrid, h, (const real_t(*)[3])axes, (const real_t(*)[3])c->pose.tool,
                      ctrl->force.filtered, c->xdot);
    ctrl->status.contact = ctrl->hybrid.contact;
}

/* One sample: the phases of the cycle in order, each ended by its LSVD_FLOP_PHASE mark (real.h),
 * a fault stopping or holding the robot (controller.h). */
int lsvd_controller_step(lsvd_controller *ctrl, const real_t current_angle[6], real_t next_angle[6],
                         const real_t current_force[6])
{
    cycle_work c;
    joint_motion m;
    real_t path_t;
    unsigned accel_low = 0u; /* bit i: the acceleration or jerk limit set joint i's lower bound */
    unsigned accel_high = 0u;
    bool exact;
    bool scaled;
    bool blended;
    int rc;
    if (next_angle == NULL) {
        return LSVD_CTRL_ERR_INVALID_INPUT;
    }
    if (ctrl == NULL || !ctrl->initialised) {
        return hold_unconfigured(current_angle, next_angle);
    }
    path_t = advance_clock(ctrl);
    if (current_angle == NULL || current_force == NULL || !all_finite(current_angle, 6)) {
        return hold(ctrl, current_angle, next_angle, LSVD_CTRL_ERR_INVALID_INPUT);
    }
    if (!read_joints(ctrl, current_angle, &c, &accel_low, &accel_high)) {
        return hold(ctrl, current_angle, next_angle, LSVD_CTRL_ERR_JOINT_LIMIT);
    }
    LSVD_FLOP_PHASE(LSVD_PHASE_READING);
    measure_tool(ctrl, &c);
    LSVD_FLOP_PHASE(LSVD_PHASE_KINEMATICS);
    rc = read_force(ctrl, &c, current_force);
    if (rc != 0) {
        return stop_motion(ctrl, &c.pose, c.q, c.step_low, c.step_high, next_angle, rc);
    }
    LSVD_FLOP_PHASE(LSVD_PHASE_FORCE);
    {
        real_t e[6]; /* p_d from the target, then the tracking error [p_d - p; e_o] */
        rotation_row *Rd;
        const bool second = ctrl->config.clik_order == 2u;
        rc = desired_motion(ctrl, path_t, &c, e, &Rd, second ? ctrl->feed_accel : NULL);
        if (rc != 0) {
            return stop_motion(ctrl, &c.pose, c.q, c.step_low, c.step_high, next_angle, rc);
        }
        LSVD_FLOP_PHASE(LSVD_PHASE_TARGET);
        track(ctrl, &c, Rd, e);
        if (second) {
            second_order(ctrl, &c, ctrl->feed_accel, e);
        }
    }
    force_law(ctrl, &c);
    LSVD_FLOP_PHASE(LSVD_PHASE_TRACKING);
    if (shape_twist(ctrl, c.xdot)) {
        ctrl->status.limited |= LSVD_LIMIT_TOOL;
    }
    copy_reals(ctrl->twist, c.xdot, 6);
    LSVD_FLOP_PHASE(LSVD_PHASE_SHAPING);
    rc = invert(ctrl, &c, &m);
    if (rc != 0) {
        return stop_motion(ctrl, &c.pose, c.q, c.step_low, c.step_high, next_angle, rc);
    }
    LSVD_FLOP_PHASE(LSVD_PHASE_INVERSE);
    bound_joints(ctrl, &c, accel_low, accel_high, &m, next_angle);
    LSVD_FLOP_PHASE(LSVD_PHASE_JOINTS);
    exact = bound_tool_speed(ctrl, &c, &m, next_angle, &scaled);
    LSVD_FLOP_PHASE(LSVD_PHASE_TWIST);
    blended = bound_motion_accel(ctrl, &c, exact, scaled, &m, next_angle);
    LSVD_FLOP_PHASE(LSVD_PHASE_MOTION);
    return command(ctrl, &m, next_angle, exact && !blended);
}
