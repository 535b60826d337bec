/* config_check.c: the one validation of a controller configuration, and the rule of its default
 * tool acceleration limits. See lsvd/controller.h. */
#include <stddef.h>

#include "lsvd/controller.h"
#include "cold.h"

#define PI_R LSVD_R(3.14159265358979323846)

/* The methods of this build: all, or the local inverse and its elbow-restricted variant in the
 * product build (LSVD_PRODUCT, controller.h). */
#ifdef LSVD_PRODUCT
#define METHODS_BUILT (LSVD_CTRL_LSVD_ELBOW_RESTRICTED + 1)
#else
#define METHODS_BUILT LSVD_CTRL_METHOD_COUNT
#endif

/* How a setting's range reads. */
enum {
    OPEN,   /* low < x <= high */
    CLOSED, /* low <= x <= high */
    LIMIT,  /* a safety limit: low <= x <= high when on, or 0 (none) unless an envelope's limit
             * x_e > 0 keeps it on and makes it low <= x <= x_e (it never loosens) */
    OPTION, /* a setting that 0 switches off: 0, or low <= x <= high (no envelope) */
};

#define FORCE(field)  offsetof(lsvd_controller_config, force) + offsetof(lsvd_force_config, field)
#define HYBRID(field) offsetof(lsvd_controller_config, hybrid) + offsetof(lsvd_hybrid_config, field)
#define R1            sizeof(real_t)

/* The real-valued settings of lsvd_controller_config, each with its range. A limit's low is the
 * smallest value that still lets the arm move (a smaller one freezes it while it reports
 * tracking). */
static const struct {
    const char *name;
    size_t offset;
    real_t low;
    real_t high;
    uint8_t kind;
} rules[] = {
    {"eps", offsetof(lsvd_controller_config, eps), LSVD_R(0.0), LSVD_R(1.0), OPEN},
    {"gain", offsetof(lsvd_controller_config, gain), LSVD_R(0.0), LSVD_R(1e4), OPEN},
    {"rate_hz", offsetof(lsvd_controller_config, rate_hz), LSVD_R(1.0), LSVD_R(1e4), CLOSED},
    {"step_max", offsetof(lsvd_controller_config, step_max), LSVD_R(1e-5), PI_R, LIMIT},
    {"target_jump_max", offsetof(lsvd_controller_config, target_jump_max), LSVD_R(1e-4),
     LSVD_R(1.0), LIMIT},
    {"target_turn_max", offsetof(lsvd_controller_config, target_turn_max), LSVD_R(1e-3), PI_R,
     LIMIT},
    {"tool_speed_max", offsetof(lsvd_controller_config, tool_speed_max), LSVD_R(1e-3), LSVD_R(10.0),
     LIMIT},
    {"tool_angular_speed_max", offsetof(lsvd_controller_config, tool_angular_speed_max),
     LSVD_R(1e-3), LSVD_R(100.0), LIMIT},
    {"tool_accel_max", offsetof(lsvd_controller_config, tool_accel_max), LSVD_R(1e-2), LSVD_R(1e3),
     LIMIT},
    {"tool_angular_accel_max", offsetof(lsvd_controller_config, tool_angular_accel_max),
     LSVD_R(1e-2), LSVD_R(1e4), LIMIT},
    {"limit_tolerance", offsetof(lsvd_controller_config, limit_tolerance), LSVD_R(1e-7),
     LSVD_R(0.1), LIMIT},
    {"wdls_lambda", offsetof(lsvd_controller_config, wdls_lambda), LSVD_R(0.0), LSVD_R(1.0), OPEN},
    {"wdls_eps", offsetof(lsvd_controller_config, wdls_eps), LSVD_R(0.0), LSVD_R(1.0), CLOSED},
    {"svf_eps", offsetof(lsvd_controller_config, svf_eps), LSVD_R(0.0), LSVD_R(1.0), OPEN},
    {"svf_lambda_max", offsetof(lsvd_controller_config, svf_lambda_max), LSVD_R(0.0), LSVD_R(1.0),
     OPEN},
    {"servo_lower", offsetof(lsvd_controller_config, servo_lower), LSVD_R(0.0), LSVD_R(1e6), OPEN},
    {"servo_hard_stop", offsetof(lsvd_controller_config, servo_hard_stop), LSVD_R(0.0), LSVD_R(1e6),
     OPEN},
    {"servo_leaving", offsetof(lsvd_controller_config, servo_leaving), LSVD_R(1.0), LSVD_R(100.0),
     CLOSED},
    {"kp", offsetof(lsvd_controller_config, kp), LSVD_R(0.0), LSVD_R(1e8), OPEN},
    {"kd", offsetof(lsvd_controller_config, kd), LSVD_R(0.0), LSVD_R(1e5), OPEN},
    /* the force sensor and its guard (force.h) */
    {"force.tool_mass", FORCE(tool_mass), LSVD_R(0.0), LSVD_R(100.0), CLOSED},
    {"force.tool_com", FORCE(tool_com), LSVD_R(-1.0), LSVD_R(1.0), CLOSED},
    {"force.tool_com", FORCE(tool_com) + R1, LSVD_R(-1.0), LSVD_R(1.0), CLOSED},
    {"force.tool_com", FORCE(tool_com) + 2u * R1, LSVD_R(-1.0), LSVD_R(1.0), CLOSED},
    {"force.filter_hz", FORCE(filter_hz), LSVD_R(0.1), LSVD_R(5e3), OPTION},
    {"force.force_max", FORCE(force_max), LSVD_R(0.1), LSVD_R(1e4), LIMIT},
    {"force.torque_max", FORCE(torque_max), LSVD_R(1e-2), LSVD_R(1e3), LIMIT},
    {"force.rate_max", FORCE(rate_max), LSVD_R(1.0), LSVD_R(1e7), LIMIT},
    {"force.saturation_force", FORCE(saturation_force), LSVD_R(1.0), LSVD_R(1e5), OPTION},
    {"force.saturation_torque", FORCE(saturation_torque), LSVD_R(0.1), LSVD_R(1e4), OPTION},
    {"force.step_max", FORCE(step_max), LSVD_R(1.0), LSVD_R(1e5), OPTION},
    /* the hybrid law (force.h); with select != 0, check_hybrid asks for more */
    {"hybrid.setpoint", HYBRID(setpoint), LSVD_R(-1e3), LSVD_R(1e3), CLOSED},
    {"hybrid.setpoint", HYBRID(setpoint) + R1, LSVD_R(-1e3), LSVD_R(1e3), CLOSED},
    {"hybrid.setpoint", HYBRID(setpoint) + 2u * R1, LSVD_R(-1e3), LSVD_R(1e3), CLOSED},
    {"hybrid.gain", HYBRID(gain), LSVD_R(0.0), LSVD_R(1.0), CLOSED},
    {"hybrid.stiffness_max", HYBRID(stiffness_max), LSVD_R(0.0), LSVD_R(1e8), CLOSED},
    {"hybrid.approach_speed", HYBRID(approach_speed), LSVD_R(0.0), LSVD_R(1.0), CLOSED},
    {"hybrid.contact_force", HYBRID(contact_force), LSVD_R(0.0), LSVD_R(1e3), CLOSED},
    {"hybrid.release_force", HYBRID(release_force), LSVD_R(0.0), LSVD_R(1e3), CLOSED},
};
#define N_RULES (sizeof rules / sizeof rules[0])

/* The joints' limits: in the robot of the configuration, always on. */
static const struct {
    const char *name;
    size_t offset;
    real_t low;
    real_t high;
} joint_rules[] = {
    {"robot.qdot_max", offsetof(lsvd_controller_config, robot) + offsetof(lsvd_robot, qdot_max),
     LSVD_R(1e-3), LSVD_R(100.0)},
    {"robot.qddot_max", offsetof(lsvd_controller_config, robot) + offsetof(lsvd_robot, qddot_max),
     LSVD_R(1e-2), LSVD_R(1e5)},
    {"robot.qdddot_max", offsetof(lsvd_controller_config, robot) + offsetof(lsvd_robot, qdddot_max),
     LSVD_R(1e-1), LSVD_R(1e7)},
};

LSVD_COLD int lsvd_controller_setting_range(size_t offset, real_t *low, real_t *high, bool *open,
                                            bool *off)
{
    size_t k;
    if (low == NULL || high == NULL || open == NULL || off == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    for (k = 0; k < N_RULES; ++k) {
        if (rules[k].offset == offset) {
            *low = rules[k].low;
            *high = rules[k].high;
            *open = rules[k].kind == OPEN;
            *off = rules[k].kind == LIMIT || rules[k].kind == OPTION;
            return LSVD_OK;
        }
    }
    for (k = 0; k < sizeof joint_rules / sizeof joint_rules[0]; ++k) {
        if (offset >= joint_rules[k].offset &&
            offset < joint_rules[k].offset + LSVD_JOINTS * sizeof(real_t) &&
            (offset - joint_rules[k].offset) % sizeof(real_t) == 0u) {
            *low = joint_rules[k].low;
            *high = joint_rules[k].high;
            *open = false;
            *off = false;
            return LSVD_OK;
        }
    }
    return LSVD_ERR_ARGUMENT;
}

static real_t value_at(const lsvd_controller_config *c, size_t offset)
{
    return *(const real_t *)(const void *)((const char *)c + offset);
}

static void tell(lsvd_setting_range *range, const char *name, int joint, real_t value, real_t low,
                 real_t high, bool low_open)
{
    if (range != NULL) {
        range->name = name;
        range->value = value;
        range->joint = joint;
        range->low = low;
        range->high = high;
        range->low_open = low_open;
    }
}

/* One value against its range; LSVD_OK or the code that says which side it fails on. */
static int check_value(real_t x, real_t low, real_t high, bool low_open)
{
    if (!lsvd_isfinite(x)) {
        return LSVD_ERR_ARGUMENT;
    }
    if (low_open ? !(x > low) : !(x >= low)) {
        return LSVD_ERR_SETTING_LOW;
    }
    return x > high ? LSVD_ERR_SETTING_HIGH : LSVD_OK;
}

/* A limit's range: [low, high], and 0 (off) too unless it must stay on (required, or the
 * envelope has it on: then high is at most the envelope's). */
static int check_limit(real_t x, real_t low, real_t high, const lsvd_controller_config *envelope,
                       size_t offset, bool required, lsvd_setting_range *range, const char *name,
                       int joint)
{
    int rc;
    if (envelope != NULL) {
        const real_t e = value_at(envelope, offset);
        if (e > LSVD_R(0.0)) { /* the envelope has it on */
            required = true;
            high = e < high ? e : high;
        }
    }
    if (!required && x == LSVD_R(0.0)) {
        return LSVD_OK;
    }
    rc = check_value(x, low, high, false);
    if (rc != LSVD_OK) {
        tell(range, name, joint, x, low, high, false);
    }
    return rc;
}

LSVD_COLD real_t lsvd_tool_accel_default(real_t gain, real_t speed_max)
{
    return LSVD_R(0.5) * gain * speed_max;
}

LSVD_COLD void lsvd_clik_gains_default(real_t gain, real_t rate_hz, real_t *kp, real_t *kd)
{
    const real_t z = lsvd_exp(-gain / rate_hz);
    const real_t one_less = LSVD_R(1.0) - z;
    *kd = (LSVD_R(1.0) - z * z) * rate_hz;
    *kp = one_less * one_less * rate_hz * rate_hz;
}

/* The integer settings of the force reading and the hybrid law, and the hybrid law's whole:
 * select within bits 0..2, frame 0 or 1, frozen_cycles 0 or 2 .. 1000, release_cycles at most
 * 1000; with select != 0 a setpoint along a selected axis, gain, stiffness_max, approach_speed,
 * contact_force and release_cycles on, release_force below contact_force, and the admittance
 * stable against the stiffest surface: gain stiffness_max dt < 1 (force.h). */
static int check_hybrid(const lsvd_controller_config *config, lsvd_setting_range *range)
{
    const lsvd_hybrid_config *h = &config->hybrid;
    const uint32_t frozen = config->force.frozen_cycles;
    const real_t bound =
        config->rate_hz / (h->stiffness_max > LSVD_R(0.0) ? h->stiffness_max : LSVD_R(1.0));
    real_t fd2 = LSVD_R(0.0);
    int k;
    if (frozen == 1u || frozen > 1000u) {
        tell(range, "force.frozen_cycles", -1, (real_t)frozen, LSVD_R(2.0), LSVD_R(1000.0), false);
        return frozen == 1u ? LSVD_ERR_SETTING_LOW : LSVD_ERR_SETTING_HIGH;
    }
    if (h->select > 7u || h->frame > 1u || h->release_cycles > 1000u) {
        const bool select = h->select > 7u;
        const bool frame = !select && h->frame > 1u;
        tell(range,
             select  ? "hybrid.select"
             : frame ? "hybrid.frame"
                     : "hybrid.release_cycles",
             -1,
             (real_t)(select  ? h->select
                      : frame ? h->frame
                              : h->release_cycles),
             LSVD_R(0.0),
             select  ? LSVD_R(7.0)
             : frame ? LSVD_R(1.0)
                     : LSVD_R(1000.0),
             false);
        return LSVD_ERR_SETTING_HIGH;
    }
    if (h->select == 0u) {
        return LSVD_OK;
    }
    for (k = 0; k < 3; ++k) {
        fd2 += ((h->select >> k) & 1u) != 0u ? h->setpoint[k] * h->setpoint[k] : LSVD_R(0.0);
    }
    if (!(fd2 > LSVD_R(0.0) && h->gain > LSVD_R(0.0) && h->stiffness_max > LSVD_R(0.0) &&
          h->approach_speed > LSVD_R(0.0) && h->contact_force > LSVD_R(0.0) &&
          h->release_cycles > 0u)) {
        tell(range, "hybrid", -1, LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), true);
        return LSVD_ERR_SETTING_LOW;
    }
    if (!(h->release_force < h->contact_force)) {
        tell(range, "hybrid.release_force", -1, h->release_force, LSVD_R(0.0), h->contact_force,
             false);
        return LSVD_ERR_SETTING_ORDER;
    }
    if (!(h->gain < bound)) {
        tell(range, "hybrid.gain", -1, h->gain, LSVD_R(0.0), bound, true);
        return LSVD_ERR_SETTING_HIGH;
    }
    return LSVD_OK;
}

/* The second order's error dynamics stable at the sampling rate (Jury's test on
 * [[1 - kp dt^2, dt (1 - kd dt)], [-kp dt, 1 - kd dt]]: det 1 - kd dt, trace 2 - kd dt - kp dt^2):
 * kd dt < 2, kp dt^2 < 4 - 2 kd dt (kp, kd > 0 already checked). */
static int check_clik_order(const lsvd_controller_config *config, lsvd_setting_range *range)
{
    const real_t dt = LSVD_R(1.0) / config->rate_hz;
    real_t kp_high;
    if (config->clik_order < 1u || config->clik_order > 2u) {
        tell(range, "clik_order", -1, (real_t)config->clik_order, LSVD_R(1.0), LSVD_R(2.0), false);
        return config->clik_order < 1u ? LSVD_ERR_SETTING_LOW : LSVD_ERR_SETTING_HIGH;
    }
    if (config->clik_order == 1u) {
        return LSVD_OK;
    }
    if (!(config->kd * dt < LSVD_R(2.0))) {
        tell(range, "kd", -1, config->kd, LSVD_R(0.0), LSVD_R(2.0) * config->rate_hz, true);
        return LSVD_ERR_SETTING_HIGH;
    }
    kp_high = (LSVD_R(4.0) - LSVD_R(2.0) * config->kd * dt) * config->rate_hz * config->rate_hz;
    if (!(config->kp < kp_high)) {
        tell(range, "kp", -1, config->kp, LSVD_R(0.0), kp_high, true);
        return LSVD_ERR_SETTING_HIGH;
    }
    return LSVD_OK;
}

LSVD_COLD int lsvd_controller_config_check(const lsvd_controller_config *config,
                                           const lsvd_controller_config *envelope,
                                           lsvd_setting_range *range)
{
    size_t k;
    int i;
    int rc;
    real_t timeout_max;
    if (config == NULL) {
        tell(range, "config", -1, LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), false);
        return LSVD_ERR_ARGUMENT;
    }
    if ((unsigned)config->method >= (unsigned)METHODS_BUILT) {
        tell(range, "method", -1, (real_t)config->method, LSVD_R(0.0), (real_t)(METHODS_BUILT - 1),
             false);
        return LSVD_ERR_SETTING_HIGH;
    }
    for (k = 0u; k < N_RULES; ++k) {
        const real_t x = value_at(config, rules[k].offset);
        if (rules[k].kind == LIMIT || rules[k].kind == OPTION) {
            rc = check_limit(x, rules[k].low, rules[k].high,
                             rules[k].kind == LIMIT ? envelope : NULL, rules[k].offset, false,
                             range, rules[k].name, -1);
        } else {
            rc = check_value(x, rules[k].low, rules[k].high, rules[k].kind == OPEN);
            if (rc != LSVD_OK) {
                tell(range, rules[k].name, -1, x, rules[k].low, rules[k].high,
                     rules[k].kind == OPEN);
            }
        }
        if (rc != LSVD_OK) {
            return rc;
        }
    }
    for (k = 0u; k < sizeof joint_rules / sizeof joint_rules[0]; ++k) {
        for (i = 0; i < LSVD_JOINTS; ++i) {
            const size_t offset = joint_rules[k].offset + (size_t)i * sizeof(real_t);
            rc = check_limit(value_at(config, offset), joint_rules[k].low, joint_rules[k].high,
                             envelope, offset, true, range, joint_rules[k].name, i);
            if (rc != LSVD_OK) {
                return rc;
            }
        }
    }
    rc = check_clik_order(config, range);
    if (rc == LSVD_OK) {
        rc = check_hybrid(config, range);
    }
    if (rc != LSVD_OK) {
        return rc;
    }
    if (!(config->servo_hard_stop > config->servo_lower)) {
        tell(range, "servo_hard_stop", -1, config->servo_hard_stop, config->servo_lower,
             LSVD_R(1e6), true);
        return LSVD_ERR_SETTING_ORDER;
    }
    /* a streamed target is followed for at most 0.1 s without a newer one (one cycle at least) */
    timeout_max = config->rate_hz * LSVD_R(0.1);
    timeout_max = timeout_max < LSVD_R(1.0) ? LSVD_R(1.0) : timeout_max;
    if (envelope != NULL && (real_t)envelope->target_timeout_cycles < timeout_max) {
        timeout_max = (real_t)envelope->target_timeout_cycles;
    }
    if (config->target_timeout_cycles < 1u || (real_t)config->target_timeout_cycles > timeout_max) {
        tell(range, "target_timeout_cycles", -1, (real_t)config->target_timeout_cycles, LSVD_R(1.0),
             timeout_max, false);
        return config->target_timeout_cycles < 1u ? LSVD_ERR_SETTING_LOW : LSVD_ERR_SETTING_HIGH;
    }
    return LSVD_OK;
}
