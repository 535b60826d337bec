/* fuzz_controller.c: libFuzzer harness for next_path_point's inputs: any bytes as current_angle and
 * current_force (NaN, Inf, huge, denormal), for every method, each with the force settings off and
 * with the sensor's checks, the guard and the hybrid law on. An input is one controller (its first
 * byte) and a sequence of samples: the first sample's joint angles from the data, each later one
 * the previous command (a closed loop, so the contact, release and latched stops are reached), a
 * force from the data each sample. next_angle must never be NaN; a successful step and a force
 * stop respect the speed and position limits; a faulty force reading is a force fault, never an
 * invalid input. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lsvd/controller.h"
#include "lsvd/next_path_point.h"

#define METHODS     4
#define CONTROLLERS (2 * METHODS)
#define SAMPLES_MAX 16

/* The force settings of the second half: every sensor check, the guard and the hybrid law along
 * the world's z, an admittance within its stability bound. */
static void force_on(lsvd_controller_config *cfg)
{
    cfg->force.tool_mass = 1.0F;
    cfg->force.tool_com[2] = -0.05F;
    cfg->force.filter_hz = 30.0F;
    cfg->force.force_max = 50.0F;
    cfg->force.torque_max = 5.0F;
    cfg->force.rate_max = 5000.0F;
    cfg->force.saturation_force = 500.0F;
    cfg->force.saturation_torque = 20.0F;
    cfg->force.step_max = 200.0F;
    cfg->force.frozen_cycles = 5u;
    cfg->hybrid.select = 4u;
    cfg->hybrid.frame = 1u;
    cfg->hybrid.setpoint[2] = -10.0F;
    cfg->hybrid.gain = 7e-4F;
    cfg->hybrid.stiffness_max = 1e5F;
    cfg->hybrid.approach_speed = 0.01F;
    cfg->hybrid.contact_force = 2.0F;
    cfg->hybrid.release_force = 1.0F;
    cfg->hybrid.release_cycles = 3u;
}

static void check_step(const lsvd_controller *c, const vect6 q, const vect6 next, int code)
{
    int k;
    for (k = 0; k < 6; ++k) {
        if (!isfinite(next[k])) {
            abort();
        }
    }
    if (code != LSVD_CTRL_OK && code != LSVD_CTRL_ERR_FORCE_LIMIT &&
        code != LSVD_CTRL_ERR_FORCE_SENSOR) {
        return;
    }
    for (k = 0; k < 6; ++k) {
        const real_t step = next[k] - q[k];
        if (fabsf(step) > c->config.robot.qdot_max[k] * c->dt * 1.0001F + 1e-6F ||
            next[k] > c->config.robot.q_max[k] || next[k] < c->config.robot.q_min[k]) {
            abort();
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static lsvd_controller ctrl[CONTROLLERS];
    static lsvd_controller fresh[CONTROLLERS];
    static int ready = 0;
    const size_t sample = sizeof(vect6);
    vect6 q;
    vect6 force;
    vect6 next;
    size_t at;
    int m;
    int n;
    int k;
    if (!ready) {
        for (m = 0; m < CONTROLLERS; ++m) {
            lsvd_controller_config cfg;
            lsvd_controller_config_init(&cfg, m % METHODS == 1 ? "zebra0" : "irb2000");
            cfg.method = (lsvd_ctrl_method)(m % METHODS);
            if (m >= METHODS) {
                force_on(&cfg);
            }
            if (lsvd_controller_init(&fresh[m], &cfg) != LSVD_OK) {
                abort(); /* the harness's own settings are valid */
            }
        }
        ready = 1;
    }
    if (size < 1 + 2 * sample) {
        return 0;
    }
    m = data[0] % CONTROLLERS;
    ctrl[m] = fresh[m]; /* each input from power-on: the sequence alone decides the state */
    lsvd_controller_bind(&ctrl[m]);
    memcpy(q, data + 1, sample);
    at = 1 + sample;
    for (n = 0; n < SAMPLES_MAX && at + sample <= size; ++n, at += sample) {
        int code;
        memcpy(force, data + at, sample);
        code = next_path_point(q, next, force);
        check_step(&ctrl[m], q, next, code);
        if (code == LSVD_CTRL_ERR_INVALID_INPUT) {
            for (k = 0; k < 6; ++k) {
                if (!isfinite(q[k])) {
                    break;
                }
            }
            if (k == 6) {
                abort(); /* finite joints: a bad force is a sensor fault, not invalid input */
            }
        }
        if (code != LSVD_CTRL_ERR_INVALID_INPUT && code != LSVD_CTRL_ERR_JOINT_LIMIT) {
            memcpy(q, next, sizeof q); /* the arm follows its command */
        }
    }
    return 0;
}
