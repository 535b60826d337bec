/* controller.c: the Cartesian controller of next_path_point. See lsvd/controller.h. */
#include "lsvd/controller.h"

#include <stddef.h>
#include <string.h>

#include "lsvd/reference.h"

#define DEG_R LSVD_R(0.017453292519943295)
#define LIMIT_TOL LSVD_R(1e-4) /* rad: current_angle may sit this far outside a limit */

int lsvd_controller_config_init(lsvd_controller_config *config, const char *preset)
{
    int rc;
    if (config == NULL || preset == NULL) {
        return LSVD_CTRL_CONFIG_ERR_ARGUMENT;
    }
    memset(config, 0, sizeof *config);
    rc = lsvd_robot_preset(&config->robot, preset);
    if (rc != LSVD_ROBOT_OK) {
        return rc;
    }
    config->method = LSVD_CTRL_LSVD;
    config->eps = LSVD_R(0.04);
    config->gain = LSVD_R(20.0);
    config->rate_hz = LSVD_R(140.0);
    config->source = LSVD_TARGET_PATH;
    config->target_timeout_cycles = 3u;
    config->target_jump_max = LSVD_R(0.05);
    if (strcmp(preset, "zebra0") == 0) {
        lsvd_path_zebra(&config->path);
        config->step_max = DEG_R; /* the Zebra-0's 1 degree per sample */
    } else {
        lsvd_path_paper(&config->path);
        config->step_max = LSVD_R(0.0);
    }
    return 0;
}

static bool positive(real_t x)
{
    return lsvd_isfinite(x) && x > LSVD_R(0.0);
}

int lsvd_controller_init(lsvd_controller *ctrl, const lsvd_controller_config *config)
{
    if (ctrl == NULL || config == NULL || !positive(config->gain) || !positive(config->rate_hz) ||
        !lsvd_isfinite(config->step_max) || config->step_max < LSVD_R(0.0) ||
        !lsvd_isfinite(config->target_jump_max) || config->target_jump_max < LSVD_R(0.0) ||
        (unsigned)config->method > (unsigned)LSVD_CTRL_PINV ||
        (config->source == LSVD_TARGET_PATH && !positive(config->path.omega))) {
        return LSVD_CTRL_CONFIG_ERR_ARGUMENT;
    }
    memset(ctrl, 0, sizeof *ctrl);
    if (lsvd_params_init(&ctrl->params, config->eps) != 0) {
        return LSVD_CTRL_CONFIG_ERR_ARGUMENT;
    }
    ctrl->config = *config;
    ctrl->dt = LSVD_R(1.0) / config->rate_hz;
    ctrl->initialised = true;
    return 0;
}

static bool finite6(const real_t v[6])
{
    int i;
    for (i = 0; i < 6; ++i) {
        if (!lsvd_isfinite(v[i])) {
            return false;
        }
    }
    return true;
}

int lsvd_controller_set_target(lsvd_controller *ctrl, const lsvd_target *target)
{
    int r;
    int c;
    if (ctrl == NULL || target == NULL) {
        return LSVD_CTRL_ERR_INVALID_INPUT;
    }
    for (r = 0; r < 3; ++r) {
        if (!lsvd_isfinite(target->position[r])) {
            return LSVD_CTRL_ERR_INVALID_TARGET;
        }
        for (c = 0; c < 3; ++c) {
            if (!lsvd_isfinite(target->rotation[r][c])) {
                return LSVD_CTRL_ERR_INVALID_TARGET;
            }
        }
    }
    if (!finite6(target->velocity)) {
        return LSVD_CTRL_ERR_INVALID_TARGET;
    }
    {
        const lsvd_robot *robot = &ctrl->config.robot;
        real_t d2 = LSVD_R(0.0);
        real_t j2 = LSVD_R(0.0);
        const real_t *from = ctrl->have_target ? ctrl->target.position : ctrl->status.position;
        for (r = 0; r < 3; ++r) {
            const real_t d = target->position[r] - robot->reach_centre[r];
            const real_t j = target->position[r] - from[r];
            d2 = d2 + d * d;
            j2 = j2 + j * j;
        }
        if (d2 > robot->reach_radius * robot->reach_radius) {
            return LSVD_CTRL_ERR_TARGET_UNREACHABLE;
        }
        /* the first target is checked against the tool once a sample has measured it */
        if (ctrl->config.target_jump_max > LSVD_R(0.0) && (ctrl->have_target || ctrl->have_last) &&
            j2 > ctrl->config.target_jump_max * ctrl->config.target_jump_max) {
            return LSVD_CTRL_ERR_TARGET_JUMP;
        }
    }
    ctrl->target = *target;
    ctrl->have_target = true;
    ctrl->target_age = 0u;
    return 0;
}

static void cross_add(const real_t a[3], const real_t b[3], real_t acc[3])
{
    acc[0] = acc[0] + (a[1] * b[2] - a[2] * b[1]);
    acc[1] = acc[1] + (a[2] * b[0] - a[0] * b[2]);
    acc[2] = acc[2] + (a[0] * b[1] - a[1] * b[0]);
}

/* Stop: next_angle holds current_angle, joint by joint; a joint whose reading is not finite holds
 * the last command (0 if there was none, and the fault tells the caller not to move). */
static int hold(lsvd_controller *ctrl, const real_t current_angle[6], real_t next_angle[6],
                int fault)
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
    }
    ctrl->have_last = true;
    ctrl->status.fault = fault;
    return fault;
}

/* qdot from the configured method; returns the region mask (>= 0) or a fault code (< 0). */
static int solve(const lsvd_controller *ctrl, const lsvd_frames *fr, const real_t xdot[6],
                 real_t qdot[6])
{
    const lsvd_robot *robot = &ctrl->config.robot;
    lsvd_factors factors;
    real_t J[36];
    int regions;
    lsvd_factorise(robot, fr, ctrl->params.eps, &factors);
    switch (ctrl->config.method) {
    case LSVD_CTRL_LSVD:
        return lsvd_inverse(robot, &ctrl->params, LSVD_METHOD_LSVD, &factors, xdot, qdot);
    case LSVD_CTRL_LSVD_ELBOW_RESTRICTED:
        return lsvd_inverse(robot, &ctrl->params, LSVD_METHOD_ELBOW_RESTRICTED, &factors, xdot,
                            qdot);
    default:
        break;
    }
    lsvd_jacobian(robot, fr, J);
    if (ctrl->config.method == LSVD_CTRL_DLSI) {
        (void)lsvd_dlsi_inverse(J, ctrl->params.eps, xdot, qdot);
    } else {
        (void)lsvd_pinv_inverse(J, xdot, qdot);
    }
    /* the same region report as the local inverse gives */
    regions = factors.elbow != LSVD_OUTSIDE ? LSVD_REGION_ELBOW : 0;
    regions |= factors.wrist != LSVD_OUTSIDE ? LSVD_REGION_WRIST : 0;
    if (robot->structure == LSVD_PKS && lsvd_fabs(factors.J11_11) < ctrl->params.eps) {
        regions |= LSVD_REGION_SHOULDER;
    }
    return regions;
}

int lsvd_controller_step(lsvd_controller *ctrl, const real_t current_angle[6], real_t next_angle[6],
                         const real_t current_force[6])
{
    const lsvd_controller_config *cfg;
    lsvd_frames fr;
    real_t pd[3];
    real_t xdot[6];
    real_t qdot[6];
    real_t (*Rd)[3];
    int i;
    int k;
    if (next_angle == NULL) {
        return LSVD_CTRL_ERR_INVALID_INPUT;
    }
    if (ctrl == NULL || !ctrl->initialised) {
        if (current_angle != NULL && finite6(current_angle)) {
            memcpy(next_angle, current_angle, 6 * sizeof next_angle[0]);
        } else {
            for (i = 0; i < 6; ++i) {
                next_angle[i] = LSVD_R(0.0);
            }
        }
        return LSVD_CTRL_ERR_NOT_CONFIGURED;
    }
    cfg = &ctrl->config;
    ctrl->status.cycle = ctrl->status.cycle + 1u;
    ctrl->status.limited = 0u;
    ctrl->status.t = (real_t)(ctrl->status.cycle - 1u) * ctrl->dt;
    if (current_angle == NULL || current_force == NULL || !finite6(current_angle) ||
        !finite6(current_force)) {
        return hold(ctrl, current_angle, next_angle, LSVD_CTRL_ERR_INVALID_INPUT);
    }
    for (i = 0; i < 6; ++i) {
        if (current_angle[i] < cfg->robot.q_min[i] - LIMIT_TOL ||
            current_angle[i] > cfg->robot.q_max[i] + LIMIT_TOL) {
            return hold(ctrl, current_angle, next_angle, LSVD_CTRL_ERR_JOINT_LIMIT);
        }
    }

    lsvd_frames_eval(&cfg->robot, current_angle, &fr);
    for (k = 0; k < 3; ++k) {
        ctrl->status.position[k] = fr.o6[k];
    }

    /* the target: desired pose p_d, R_d and feed-forward velocity xdot_d */
    if (cfg->source == LSVD_TARGET_PATH) {
        if (!ctrl->started) {
            memcpy(ctrl->p0, fr.o6, sizeof ctrl->p0);
            memcpy(ctrl->R0, fr.tool, sizeof ctrl->R0);
            ctrl->started = true;
        }
        lsvd_path_eval(&cfg->path, ctrl->status.t, ctrl->p0, pd, xdot);
        xdot[3] = xdot[4] = xdot[5] = LSVD_R(0.0);
        Rd = ctrl->R0;
    } else {
        if (!ctrl->have_target || ctrl->target_age >= cfg->target_timeout_cycles) {
            ctrl->target_age = ctrl->have_target ? ctrl->target_age + 1u : 0u;
            return hold(ctrl, current_angle, next_angle, LSVD_CTRL_ERR_TARGET_TIMEOUT);
        }
        ctrl->target_age = ctrl->target_age + 1u;
        memcpy(pd, ctrl->target.position, sizeof pd);
        memcpy(xdot, ctrl->target.velocity, sizeof xdot);
        Rd = ctrl->target.rotation;
    }

    /* tracking error e = [p_d - p; e_o], e_o = 1/2 (n x n_d + s x s_d + a x a_d) */
    {
        real_t eo[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
        real_t ep[3];
        for (k = 0; k < 3; ++k) {
            const real_t col[3] = {fr.tool[0][k], fr.tool[1][k], fr.tool[2][k]};
            const real_t cold[3] = {Rd[0][k], Rd[1][k], Rd[2][k]};
            cross_add(col, cold, eo);
        }
        for (k = 0; k < 3; ++k) {
            eo[k] = LSVD_R(0.5) * eo[k];
            ep[k] = pd[k] - fr.o6[k];
            /* xdot = xdot_d + K e */
            xdot[k] = xdot[k] + cfg->gain * ep[k];
            xdot[k + 3] = xdot[k + 3] + cfg->gain * eo[k];
        }
        ctrl->status.pos_err = lsvd_sqrt(ep[0] * ep[0] + ep[1] * ep[1] + ep[2] * ep[2]);
        ctrl->status.ori_err = lsvd_sqrt(eo[0] * eo[0] + eo[1] * eo[1] + eo[2] * eo[2]);
    }

    {
        const int regions = solve(ctrl, &fr, xdot, qdot);
        if (regions < 0) {
            return hold(ctrl, current_angle, next_angle, LSVD_CTRL_ERR_SOLVER);
        }
        ctrl->status.regions = regions;
    }
    if (!finite6(qdot)) {
        return hold(ctrl, current_angle, next_angle, LSVD_CTRL_ERR_NUMERIC);
    }

    /* limits: speed (Table III), step, position; then next = current + qdot dt */
    for (i = 0; i < 6; ++i) {
        const real_t vmax = cfg->robot.qdot_max[i];
        real_t step;
        if (qdot[i] > vmax) {
            qdot[i] = vmax;
            ctrl->status.limited |= LSVD_LIMIT_SPEED;
        } else if (qdot[i] < -vmax) {
            qdot[i] = -vmax;
            ctrl->status.limited |= LSVD_LIMIT_SPEED;
        }
        step = qdot[i] * ctrl->dt;
        if (cfg->step_max > LSVD_R(0.0)) {
            if (step > cfg->step_max) {
                step = cfg->step_max;
                ctrl->status.limited |= LSVD_LIMIT_STEP;
            } else if (step < -cfg->step_max) {
                step = -cfg->step_max;
                ctrl->status.limited |= LSVD_LIMIT_STEP;
            }
        }
        next_angle[i] = current_angle[i] + step;
        if (next_angle[i] > cfg->robot.q_max[i]) {
            next_angle[i] = cfg->robot.q_max[i];
            ctrl->status.limited |= LSVD_LIMIT_POSITION;
        } else if (next_angle[i] < cfg->robot.q_min[i]) {
            next_angle[i] = cfg->robot.q_min[i];
            ctrl->status.limited |= LSVD_LIMIT_POSITION;
        }
        ctrl->status.qdot[i] = (next_angle[i] - current_angle[i]) / ctrl->dt;
    }
    memcpy(ctrl->last, next_angle, sizeof ctrl->last);
    ctrl->have_last = true;
    ctrl->status.fault = LSVD_CTRL_OK;
    return LSVD_CTRL_OK;
}

const char *lsvd_controller_fault_text(int code)
{
    switch (code) {
    case LSVD_CTRL_OK:
        return "ok";
    case LSVD_CTRL_ERR_NOT_CONFIGURED:
        return "controller not configured";
    case LSVD_CTRL_ERR_INVALID_INPUT:
        return "invalid input (NULL, NaN or Inf in current_angle or current_force)";
    case LSVD_CTRL_ERR_JOINT_LIMIT:
        return "current_angle outside the joint position limits";
    case LSVD_CTRL_ERR_TARGET_TIMEOUT:
        return "no streamed target (none yet, or timed out)";
    case LSVD_CTRL_ERR_SOLVER:
        return "the inverse kinematics refused the configuration";
    case LSVD_CTRL_ERR_NUMERIC:
        return "a non-finite joint rate was computed";
    case LSVD_CTRL_ERR_INVALID_TARGET:
        return "invalid target (NaN or Inf)";
    case LSVD_CTRL_ERR_TARGET_UNREACHABLE:
        return "target outside the robot's reach";
    case LSVD_CTRL_ERR_TARGET_JUMP:
        return "target jumps farther than target_jump_max";
    default:
        return "unknown fault";
    }
}
