/* force.c: the force reading, its guard and the hybrid force/position law. See lsvd/force.h. */
#include "lsvd/force.h"

#include <string.h>

#include "lsvd/controller.h"
#include "lsvd/error.h"
#include "vec3.h"
#include "cold.h"

#define TWO_PI_R LSVD_R(6.283185307179586)

LSVD_COLD void lsvd_force_init(lsvd_force_state *state, const lsvd_force_config *config,
                               real_t rate_hz)
{
    memset(state, 0, sizeof *state);
    state->alpha = config->filter_hz > LSVD_R(0.0)
                       ? LSVD_R(1.0) - lsvd_exp(-TWO_PI_R * config->filter_hz / rate_hz)
                       : LSVD_R(1.0);
}

void lsvd_force_gravity(const lsvd_force_config *config, const real_t tool_rot[3][3],
                        const real_t down0[3], real_t out[6])
{
    const real_t weight = config->tool_mass * LSVD_GRAVITY;
    int k;
    for (k = 0; k < 3; ++k) { /* R6^T g, sensor frame */
        out[k] = weight * (tool_rot[0][k] * down0[0] + tool_rot[1][k] * down0[1] +
                           tool_rot[2][k] * down0[2]);
    }
    vec3_cross(config->tool_com, out, &out[3]);
}

/* A component of v[0..2] at or beyond bound (0: off). */
static bool saturated(const real_t v[3], real_t bound)
{
    int k;
    if (!(bound > LSVD_R(0.0))) {
        return false;
    }
    for (k = 0; k < 3; ++k) {
        if (lsvd_fabs(v[k]) >= bound) {
            return true;
        }
    }
    return false;
}

/* A sensor fault of the raw reading: not finite, at its saturation, frozen, or a jump. */
static bool sensor_fault(lsvd_force_state *state, const lsvd_force_config *config,
                         const real_t reading[6])
{
    real_t jump[3];
    if (!all_finite(reading, 6)) {
        state->have_raw = false;
        state->same = 0u;
        return true;
    }
    if (saturated(&reading[0], config->saturation_force) ||
        saturated(&reading[3], config->saturation_torque)) {
        return true;
    }
    if (!state->have_raw) {
        return false;
    }
    if (config->frozen_cycles > 0u) {
        const bool same = memcmp(reading, state->raw, 6 * sizeof reading[0]) == 0;
        state->same = same ? state->same + 1u : 0u;
        if (state->same + 1u >= config->frozen_cycles) {
            return true;
        }
    }
    if (!(config->step_max > LSVD_R(0.0))) {
        return false;
    }
    vec3_sub(reading, state->raw, jump);
    return vec3_dot(jump, jump) > config->step_max * config->step_max;
}

/* |v| above a bound (0: off), without a square root. */
static bool beyond(const real_t v[3], real_t bound)
{
    return bound > LSVD_R(0.0) && vec3_dot(v, v) > bound * bound;
}

/* |df| of the force over a sample above bound (0: off). */
static bool beyond_rate(const real_t w[6], const real_t before[6], real_t bound)
{
    real_t change[3];
    if (!(bound > LSVD_R(0.0))) {
        return false;
    }
    vec3_sub(w, before, change);
    return vec3_dot(change, change) > bound * bound;
}

/* A reading's part in a tare (force.h): a pending tare takes it as its first sample; each of
 * the LSVD_FORCE_TARE_SAMPLES - 1 readings after a tare's first refines the bias to the mean of
 * the readings less the gravity model, bias += (r - g - bias) / n. */
static void tare_sample(lsvd_force_state *state, const lsvd_force_config *config,
                        const real_t reading[6], const real_t tool_rot[3][3], const real_t down0[3])
{
    real_t g[6];
    real_t n;
    int k;
    if (state->tare_pending) {
        copy_reals(state->raw, reading, 6);
        state->have_raw = true;
        (void)lsvd_force_tare(state, config, tool_rot, down0);
        state->tare_pending = false;
        return;
    }
    if (state->tare_count == 0u || state->tare_count >= LSVD_FORCE_TARE_SAMPLES) {
        return;
    }
    lsvd_force_gravity(config, tool_rot, down0, g);
    state->tare_count += 1u;
    n = (real_t)state->tare_count;
    for (k = 0; k < 6; ++k) {
        state->bias[k] += (reading[k] - g[k] - state->bias[k]) / n;
    }
}

int lsvd_force_read(lsvd_force_state *state, const lsvd_force_config *config,
                    const real_t reading[6], const real_t tool_rot[3][3], const real_t down0[3],
                    real_t dt)
{
    real_t g[6];
    real_t w[6];
    const bool had = state->have_raw;
    bool limit;
    int k;
    if (sensor_fault(state, config, reading)) {
        if (all_finite(reading, 6)) {
            copy_reals(state->raw, reading, 6);
        }
        return LSVD_CTRL_ERR_FORCE_SENSOR;
    }
    tare_sample(state, config, reading, tool_rot, down0);
    /* each part only when it is on: without a sensor's settings, the subtraction of the bias */
    for (k = 0; k < 6; ++k) {
        w[k] = reading[k] - state->bias[k];
    }
    if (config->tool_mass != LSVD_R(0.0)) {
        lsvd_force_gravity(config, tool_rot, down0, g);
        for (k = 0; k < 6; ++k) {
            w[k] = w[k] - g[k];
        }
    }
    limit = had && beyond_rate(w, state->wrench, config->rate_max * dt);
    copy_reals(state->raw, reading, 6);
    if (had && state->alpha < LSVD_R(1.0)) {
        for (k = 0; k < 6; ++k) {
            state->filtered[k] = state->filtered[k] + state->alpha * (w[k] - state->filtered[k]);
        }
    } else {
        copy_reals(state->filtered, w, 6);
    }
    copy_reals(state->wrench, w, 6);
    state->have_raw = true;
    return limit || beyond(&w[0], config->force_max) || beyond(&w[3], config->torque_max)
               ? LSVD_CTRL_ERR_FORCE_LIMIT
               : 0;
}

LSVD_COLD int lsvd_force_tare(lsvd_force_state *state, const lsvd_force_config *config,
                              const real_t tool_rot[3][3], const real_t down0[3])
{
    real_t g[6];
    int k;
    if (!state->have_raw) {
        return LSVD_ERR_ARGUMENT;
    }
    lsvd_force_gravity(config, tool_rot, down0, g);
    for (k = 0; k < 6; ++k) {
        state->bias[k] = state->raw[k] - g[k];
        state->wrench[k] = LSVD_R(0.0);
        state->filtered[k] = LSVD_R(0.0);
    }
    state->tare_count = 1u;
    return LSVD_OK;
}

/* The contact's state from |F| over the selected axes (f2: its square). */
static void update_contact(lsvd_hybrid_state *state, const lsvd_hybrid_config *config, real_t f2)
{
    if (!state->contact) {
        state->contact = f2 >= config->contact_force * config->contact_force;
        state->below = 0u;
    } else if (f2 < config->release_force * config->release_force) {
        state->below = state->below + 1u;
        state->contact = state->below < config->release_cycles;
    } else {
        state->below = 0u;
    }
}

void lsvd_hybrid_twist(lsvd_hybrid_state *state, const lsvd_hybrid_config *config,
                       const real_t task_axes[3][3], const real_t tool_rot[3][3],
                       const real_t force[6], real_t xdot[6])
{
    real_t f0[3]; /* the force the tool applies, frame 0: -R6 f */
    real_t fd2 = LSVD_R(0.0);
    real_t f2 = LSVD_R(0.0);
    real_t fd_norm;
    bool touched;
    int k;
    int j;
    if (config->select == 0u) {
        return;
    }
    for (j = 0; j < 3; ++j) {
        f0[j] = -vec3_dot(tool_rot[j], force);
    }
    for (k = 0; k < 3; ++k) {
        if ((config->select >> k) & 1u) {
            const real_t fk = vec3_dot(task_axes[k], f0);
            fd2 += config->setpoint[k] * config->setpoint[k];
            f2 += fk * fk;
        }
    }
    touched = !state->contact;
    update_contact(state, config, f2);
    touched = touched && state->contact;
    fd_norm = lsvd_sqrt(fd2);
    for (k = 0; k < 3; ++k) {
        if ((config->select >> k) & 1u) {
            const real_t *axis = task_axes[k];
            const real_t now = vec3_dot(axis, xdot);
            const real_t toward = fd_norm > LSVD_R(0.0)
                                      ? config->approach_speed * config->setpoint[k] / fd_norm
                                      : LSVD_R(0.0);
            real_t v = toward;
            if (touched) {
                /* the touch's reading is mostly the surface's damping at the approach speed:
                 * the axis stops for this sample, and the admittance reads the next at rest */
                v = LSVD_R(0.0);
            } else if (state->contact) {
                v = config->gain * (config->setpoint[k] - vec3_dot(axis, f0));
                /* toward the surface never faster than the approach */
                if (toward > LSVD_R(0.0) && v > toward) {
                    v = toward;
                } else if (toward < LSVD_R(0.0) && v < toward) {
                    v = toward;
                }
            }
            for (j = 0; j < 3; ++j) {
                xdot[j] += (v - now) * axis[j];
            }
        }
    }
}
