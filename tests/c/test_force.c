/* test_force.c: the force reading, guard and hybrid law (lsvd/force.h) through their own API and
 * the controller's: the ranges of config_check (every branch of the force settings' check), the
 * sensor faults and limits, the tare, and the hybrid law's approach, contact and release
 * against a spring along the task axis computed here. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "lsvd/controller.h"
#include "lsvd/error.h"
#include "lsvd/force.h"

static const double DEG = 0.017453292519943295;

static void hybrid_config(lsvd_controller_config *cfg)
{
    (void)lsvd_controller_config_init(cfg, "irb2000");
    cfg->source = LSVD_TARGET_STREAM;
    cfg->hybrid.select = 4u;
    cfg->hybrid.setpoint[2] = LSVD_R(10.0);
    cfg->hybrid.setpoint[0] = LSVD_R(3.0); /* not selected: no effect */
    cfg->hybrid.gain = LSVD_R(1e-3);
    cfg->hybrid.stiffness_max = LSVD_R(1e5);
    cfg->hybrid.approach_speed = LSVD_R(0.01);
    cfg->hybrid.contact_force = LSVD_R(2.0);
    cfg->hybrid.release_force = LSVD_R(0.5);
    cfg->hybrid.release_cycles = 3u;
}

static int check_with(const lsvd_controller_config *base, void (*change)(lsvd_controller_config *),
                      lsvd_setting_range *range)
{
    lsvd_controller_config cfg = *base;
    change(&cfg);
    return lsvd_controller_config_check(&cfg, NULL, range);
}

static void frozen_one(lsvd_controller_config *c)
{
    c->force.frozen_cycles = 1u;
}
static void frozen_many(lsvd_controller_config *c)
{
    c->force.frozen_cycles = 1001u;
}
static void select_high(lsvd_controller_config *c)
{
    c->hybrid.select = 8u;
}
static void frame_high(lsvd_controller_config *c)
{
    c->hybrid.frame = 2u;
}
static void release_many(lsvd_controller_config *c)
{
    c->hybrid.release_cycles = 1001u;
}
static void no_setpoint(lsvd_controller_config *c)
{
    c->hybrid.setpoint[2] = LSVD_R(0.0);
}
static void no_gain(lsvd_controller_config *c)
{
    c->hybrid.gain = LSVD_R(0.0);
}
static void no_stiffness(lsvd_controller_config *c)
{
    c->hybrid.stiffness_max = LSVD_R(0.0);
}
static void no_approach(lsvd_controller_config *c)
{
    c->hybrid.approach_speed = LSVD_R(0.0);
}
static void no_contact(lsvd_controller_config *c)
{
    c->hybrid.contact_force = LSVD_R(0.0);
}
static void no_release(lsvd_controller_config *c)
{
    c->hybrid.release_cycles = 0u;
}
static void release_above(lsvd_controller_config *c)
{
    c->hybrid.release_force = LSVD_R(2.0);
}
static void unstable(lsvd_controller_config *c)
{
    c->hybrid.gain = LSVD_R(1.5e-3);
}
static void filter_low(lsvd_controller_config *c)
{
    c->force.filter_hz = LSVD_R(0.01);
}

static void test_force_ranges(void)
{
    lsvd_controller_config cfg;
    lsvd_controller_config env;
    lsvd_setting_range range;
    real_t low;
    real_t high;
    bool open;
    bool off;
    hybrid_config(&cfg);
    CHECK(lsvd_controller_config_check(&cfg, NULL, &range) == LSVD_OK, "hybrid config");
    CHECK(check_with(&cfg, frozen_one, &range) == LSVD_ERR_SETTING_LOW, "frozen 1");
    CHECK(check_with(&cfg, frozen_many, &range) == LSVD_ERR_SETTING_HIGH, "frozen 1001");
    CHECK(check_with(&cfg, select_high, &range) == LSVD_ERR_SETTING_HIGH &&
              strcmp(range.name, "hybrid.select") == 0,
          "select");
    CHECK(check_with(&cfg, frame_high, &range) == LSVD_ERR_SETTING_HIGH &&
              strcmp(range.name, "hybrid.frame") == 0,
          "frame");
    CHECK(check_with(&cfg, release_many, &range) == LSVD_ERR_SETTING_HIGH &&
              strcmp(range.name, "hybrid.release_cycles") == 0,
          "release cycles");
    CHECK(check_with(&cfg, no_setpoint, &range) == LSVD_ERR_SETTING_LOW, "setpoint");
    CHECK(check_with(&cfg, no_gain, &range) == LSVD_ERR_SETTING_LOW, "gain");
    CHECK(check_with(&cfg, no_stiffness, &range) == LSVD_ERR_SETTING_LOW, "stiffness");
    CHECK(check_with(&cfg, no_approach, &range) == LSVD_ERR_SETTING_LOW, "approach");
    CHECK(check_with(&cfg, no_contact, &range) == LSVD_ERR_SETTING_LOW, "contact");
    CHECK(check_with(&cfg, no_release, &range) == LSVD_ERR_SETTING_LOW, "release");
    CHECK(check_with(&cfg, release_above, &range) == LSVD_ERR_SETTING_ORDER, "release order");
    /* K_f k dt < 1: 1.5e-3 * 1e5 / 140 > 1 */
    CHECK(check_with(&cfg, unstable, &range) == LSVD_ERR_SETTING_HIGH &&
              strcmp(range.name, "hybrid.gain") == 0 &&
              fabs((double)range.high - 140.0 / 1e5) < 1e-9,
          "stability bound");
    CHECK(check_with(&cfg, filter_low, &range) == LSVD_ERR_SETTING_LOW, "filter low");
    /* an option ignores the envelope; a limit is kept on by it */
    env = cfg;
    env.force.filter_hz = LSVD_R(10.0);
    env.force.force_max = LSVD_R(100.0);
    CHECK(lsvd_controller_config_check(&cfg, &env, &range) == LSVD_ERR_SETTING_LOW &&
              strcmp(range.name, "force.force_max") == 0,
          "force_max kept on");
    cfg.force.force_max = LSVD_R(50.0);
    CHECK(lsvd_controller_config_check(&cfg, &env, &range) == LSVD_OK, "filter off is fine");
    CHECK(lsvd_controller_setting_range(offsetof(lsvd_controller_config, force.filter_hz), &low,
                                        &high, &open, &off) == LSVD_OK &&
              off && !open,
          "option range");
    CHECK(lsvd_controller_setting_range(offsetof(lsvd_controller_config, hybrid.gain), &low, &high,
                                        &open, &off) == LSVD_OK &&
              !off,
          "closed range");
}

/* A reading of `fz` N along the sensor's z, the rest 0 (plus a small distinct offset, so that two
 * readings are never the same unless meant). */
static void reading(real_t out[6], real_t fz, real_t salt)
{
    int k;
    for (k = 0; k < 6; ++k) {
        out[k] = salt * (real_t)(k + 1);
    }
    out[2] = fz + salt;
}

static void test_force_read(void)
{
    lsvd_force_config fc;
    lsvd_force_state st;
    const real_t R[3][3] = {{LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0)},
                            {LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.0)},
                            {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0)}};
    const real_t down[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(-1.0)};
    const real_t dt = LSVD_R(1.0) / LSVD_R(140.0);
    real_t f[6];
    real_t g[6];
    int k;
    memset(&fc, 0, sizeof fc);
    fc.tool_mass = LSVD_R(2.0);
    fc.tool_com[0] = LSVD_R(0.1);
    lsvd_force_gravity(&fc, R, down, g);
    /* upright: f = (0, 0, -m g), tau = c x f = (0, m g c_x, 0) */
    CHECK(fabs((double)g[2] + 2.0 * 9.80665) < 1e-4 && fabs((double)g[4] - 0.2 * 9.80665) < 1e-4,
          "gravity wrench");
    fc.filter_hz = LSVD_R(20.0);
    fc.force_max = LSVD_R(50.0);
    fc.torque_max = LSVD_R(5.0);
    fc.rate_max = LSVD_R(2000.0);
    fc.saturation_force = LSVD_R(400.0);
    fc.saturation_torque = LSVD_R(40.0);
    fc.step_max = LSVD_R(300.0);
    fc.frozen_cycles = 3u;
    lsvd_force_init(&st, &fc, LSVD_R(140.0));
    CHECK(lsvd_force_tare(&st, &fc, R, down) == LSVD_ERR_ARGUMENT, "tare without a reading");
    reading(f, g[2], LSVD_R(0.001));
    f[4] = g[4];
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == 0, "gravity alone");
    CHECK(fabs((double)st.wrench[2] - 0.001) < 1e-4, "compensated");
    CHECK(lsvd_force_tare(&st, &fc, R, down) == LSVD_OK && st.filtered[2] == LSVD_R(0.0), "tare");
    for (k = 1; k < (int)LSVD_FORCE_TARE_SAMPLES; ++k) { /* the tare's mean: at rest, free */
        reading(f, g[2], LSVD_R(0.001) * (real_t)(k % 2));
        f[4] = g[4];
        CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == 0, "the tare's readings");
    }
    CHECK(st.tare_count == LSVD_FORCE_TARE_SAMPLES, "the tare's mean complete");
    reading(f, g[2] + LSVD_R(10.0), LSVD_R(0.002));
    f[4] = g[4];
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == 0, "10 N");
    CHECK(st.filtered[2] > LSVD_R(0.0) && st.filtered[2] < st.wrench[2], "filtered lags");
    reading(f, g[2] + LSVD_R(30.0), LSVD_R(0.003));
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == LSVD_CTRL_ERR_FORCE_LIMIT, "rate");
    reading(f, g[2] + LSVD_R(60.0), LSVD_R(0.004));
    fc.rate_max = LSVD_R(0.0);
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == LSVD_CTRL_ERR_FORCE_LIMIT, "force");
    reading(f, g[2], LSVD_R(0.005));
    f[3] = LSVD_R(6.0);
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == LSVD_CTRL_ERR_FORCE_LIMIT, "torque");
    f[3] = LSVD_R(41.0);
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == LSVD_CTRL_ERR_FORCE_SENSOR, "torque sat.");
    reading(f, LSVD_R(-401.0), LSVD_R(0.006));
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == LSVD_CTRL_ERR_FORCE_SENSOR, "force sat.");
    reading(f, LSVD_R(350.0), LSVD_R(0.007));
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == LSVD_CTRL_ERR_FORCE_SENSOR, "jump");
    reading(f, LSVD_R(0.0), LSVD_R(0.008));
    f[0] = (real_t)NAN;
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == LSVD_CTRL_ERR_FORCE_SENSOR && !st.have_raw,
          "nan");
    reading(f, g[2], LSVD_R(0.009));
    f[4] = g[4];
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == 0, "after the nan: no rate against it");
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == 0, "the same twice");
    CHECK(lsvd_force_read(&st, &fc, f, R, down, dt) == LSVD_CTRL_ERR_FORCE_SENSOR, "frozen");
}

/* The hybrid law alone against a spring of stiffness k along the task's z (the tool's, R = I):
 * the position x along z, the applied force k (x - wall) when positive. */
static void test_hybrid_law(void)
{
    lsvd_controller_config cfg;
    lsvd_hybrid_state st;
    const real_t I[3][3] = {{LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0)},
                            {LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.0)},
                            {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0)}};
    const double k = 1e5;
    const double dt = 1.0 / 140.0;
    double x = 0.0;
    double wall = 0.002;
    bool touched = false;
    bool lost = false;
    int n;
    hybrid_config(&cfg);
    memset(&st, 0, sizeof st);
    for (n = 0; n < 400; ++n) {
        const double applied = x > wall ? k * (x - wall) : 0.0;
        real_t force[6] = {LSVD_R(0.0), LSVD_R(0.0), (real_t)-applied,
                           LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
        real_t xdot[6] = {LSVD_R(0.1), LSVD_R(0.0), LSVD_R(0.5),
                          LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
        if (n == 250) {
            wall = wall + 0.003; /* the surface falls away */
        }
        lsvd_hybrid_twist(&st, &cfg.hybrid, I, I, force, xdot);
        CHECK(xdot[0] == LSVD_R(0.1), "the other axes untouched");
        CHECK((double)xdot[2] <= 0.01 + 1e-7, "never faster than the approach toward");
        x += (double)xdot[2] * dt;
        touched = touched || st.contact;
        lost = lost || (n > 250 && touched && !st.contact);
        if (n == 240) {
            CHECK(fabs(applied - 10.0) < 0.1, "pressing at the setpoint: %g", applied);
        }
    }
    CHECK(touched && lost && st.contact, "touched, lost, touched again");
    /* a negative setpoint approaches the other way, and its clip is the mirror */
    cfg.hybrid.setpoint[2] = LSVD_R(-10.0);
    memset(&st, 0, sizeof st);
    st.contact = true;
    {
        real_t force[6] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(-1.0),
                           LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
        real_t xdot[6] = {LSVD_R(0.0)};
        lsvd_hybrid_twist(&st, &cfg.hybrid, I, I, force, xdot);
        CHECK(fabs((double)xdot[2] + 0.01) < 1e-7, "mirror clip");
        cfg.hybrid.select = 0u;
        xdot[2] = LSVD_R(0.5);
        lsvd_hybrid_twist(&st, &cfg.hybrid, I, I, force, xdot);
        CHECK(xdot[2] == LSVD_R(0.5), "select 0: nothing");
        cfg.hybrid.select = 1u; /* x selected, its setpoint 3 N */
        cfg.hybrid.setpoint[0] = LSVD_R(0.0);
        st.contact = false;
        xdot[0] = LSVD_R(0.3);
        lsvd_hybrid_twist(&st, &cfg.hybrid, I, I, force, xdot);
        CHECK(xdot[0] == LSVD_R(0.0), "no setpoint: no approach");
    }
}

/* The controller's side: a sensor fault stops under control, the world task frame runs, the
 * tare needs rest and, asked for before the first step, tares that step's reading. */
static void test_force_controller(void)
{
    real_t first;
    lsvd_controller_config cfg;
    lsvd_controller ctrl;
    lsvd_target t;
    real_t q[6];
    real_t next[6];
    real_t f[6] = {LSVD_R(0.0)};
    int i;
    int n;
    hybrid_config(&cfg);
    cfg.hybrid.frame = 1u;
    cfg.force.tool_mass = LSVD_R(1.0);
    CHECK(lsvd_controller_init(&ctrl, &cfg) == LSVD_OK, "init");
    CHECK(lsvd_controller_tare(NULL) == LSVD_ERR_ARGUMENT, "tare NULL");
    CHECK(lsvd_controller_tare(&ctrl) == LSVD_OK && ctrl.force.tare_pending,
          "a tare before the first reading waits for it");
    {
        const double deg[6] = {10.0, 110.0, -70.0, 20.0, 40.0, 10.0};
        for (i = 0; i < 6; ++i) {
            q[i] = (real_t)(deg[i] * DEG);
        }
    }
    f[2] = LSVD_R(-9.80665); /* the tool's weight, sensor z roughly along gravity or not */
    f[0] = LSVD_R(0.8);      /* and a bias */
    f[5] = LSVD_R(0.03);
    CHECK(lsvd_controller_step(&ctrl, q, next, f) == LSVD_CTRL_ERR_TARGET_TIMEOUT, "no target");
    CHECK(!ctrl.force.tare_pending, "the first reading tared");
    for (i = 0; i < 6; ++i) {
        CHECK(fabs((double)ctrl.status.force[i]) < 1e-5, "the first reading reads 0");
    }
    /* the next readings refine the bias to the mean: 0.8 once, then 0.4 fifteen times */
    first = ctrl.force.bias[0]; /* 0.8 less the weight's x */
    f[0] = LSVD_R(0.4);
    for (n = 1; n < (int)LSVD_FORCE_TARE_SAMPLES; ++n) {
        CHECK(lsvd_controller_step(&ctrl, q, next, f) == LSVD_CTRL_ERR_TARGET_TIMEOUT, "rest");
    }
    CHECK(ctrl.force.tare_count == LSVD_FORCE_TARE_SAMPLES &&
              fabs((double)(ctrl.force.bias[0] - first) - ((0.8 + 0.4 * 15.0) / 16.0 - 0.8)) < 1e-5,
          "the tare's bias is the mean of its readings");
    f[0] = LSVD_R(0.0);
    f[5] = LSVD_R(0.0);
    CHECK(lsvd_controller_step(&ctrl, q, next, f) == LSVD_CTRL_ERR_TARGET_TIMEOUT, "no target");
    CHECK(fabs((double)ctrl.status.force[0] + 0.425) < 1e-5 &&
              fabs((double)(ctrl.force.bias[0] - first) + 0.375) < 1e-5,
          "after the tare's readings the bias stays");
    CHECK(lsvd_controller_tare(&ctrl) == LSVD_OK, "tare at rest");
    memset(&t, 0, sizeof t);
    for (i = 0; i < 3; ++i) {
        t.position[i] = ctrl.status.position[i];
        t.rotation[i][0] = ctrl.tool_rotation[i][0];
        t.rotation[i][1] = ctrl.tool_rotation[i][1];
        t.rotation[i][2] = ctrl.tool_rotation[i][2];
    }
    for (n = 0; n < 20; ++n) {
        CHECK(lsvd_controller_set_target(&ctrl, &t) == 0, "target");
        CHECK(lsvd_controller_step(&ctrl, q, next, f) == LSVD_CTRL_OK, "approach");
        memcpy(q, next, sizeof q);
    }
    CHECK(!ctrl.status.contact && !lsvd_controller_at_rest(&ctrl), "approaching, world's z");
    CHECK(lsvd_controller_tare(&ctrl) == LSVD_ERR_ARGUMENT, "tare while moving");
    f[0] = (real_t)INFINITY;
    CHECK(lsvd_controller_step(&ctrl, q, next, f) == LSVD_CTRL_ERR_FORCE_SENSOR, "inf");
    CHECK(ctrl.status.fault == LSVD_CTRL_ERR_FORCE_SENSOR && !ctrl.have_target,
          "the streamed target forgotten");
    CHECK(lsvd_controller_step(&ctrl, q, next, NULL) == LSVD_CTRL_ERR_INVALID_INPUT, "NULL");
}

void test_force(void)
{
    test_force_ranges();
    test_force_read();
    test_hybrid_law();
    test_force_controller();
}
