/*
 * main.c: the firmware on an emulated Cortex-M4F (QEMU's mps2-an386), run by `make m4-test`.
 *
 * Runs the paper's Section 3 scenario (irb2000, 1120 calls of next_path_point), the same with
 * the force settings on (irb2000-force, 1120 calls: a force-controlled cycle, the hybrid law in
 * contact), the Zebra-0 scenario (zebra0, 1400 calls), the kr5's default path (the paper's line) from its home pose
 * and, on each imported arm compiled in (arms.h, generated at build time from its robot file by
 * `python -m lsvd.tools.arm header`), the paper's path from the arm's home (1120 calls each),
 * with an ideal plant (the joints follow each command exactly), prints every command as the
 * bits of its floats, and measures on the emulated core:
 *   - the instructions of each call, from SysTick under QEMU's -icount (virtual time advances by
 *     a fixed step per instruction, and SysTick counts virtual time: its ticks are proportional
 *     to instructions; the ratio is calibrated here on a loop of known length);
 *   - where they go on the paper's configurations: lsvd_pose_eval (the structured kinematics,
 *     with its lsvd_sincos6), lsvd_sincos6 alone, and for comparison the generic
 *     lsvd_frames_eval with newlib's sinf and cosf, those alone, lsvd_factorise, lsvd_jacobian;
 *     lsvd_inverse;
 *   - the stack high-water mark of next_path_point and of lsvd_inverse, by painting the stack.
 * Output lines: "START scenario h1..h6" (where it starts), "Q scenario k h1..h6", "T name count
 * median max" (ticks), "CAL ticks instructions", "STACK name bytes", "ERROR scenario" (refused),
 * "DONE".
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lsvd/controller.h"
#include "lsvd/kinematics.h"
#include "lsvd/pose.h"
#include "lsvd/lsvd.h"
#include "lsvd/next_path_point.h"
#include "lsvd/path.h"

/* generated (lsvd.tools.arm, firmware/tools/arm.h): LSVD_ARMS, LSVD_ARM_COUNT and
 * LSVD_ARM_CLOSEST, the preset they are compared with */
#include "arms.h"

#define SYST_CSR  (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR  (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR  (*(volatile uint32_t *)0xE000E018u)
#define PAINT     0xA5A5A5A5u
#define MAX_CALLS 1400

extern uint32_t __stack_limit;

static uint32_t ticks[MAX_CALLS];
static real_t configurations[MAX_CALLS][6];
static real_t commands[MAX_CALLS][6];
static volatile real_t sink;

static inline uint32_t now(void)
{
    return SYST_CVR; /* counts down */
}

static inline uint32_t elapsed(uint32_t start, uint32_t end)
{
    return (start - end) & 0x00FFFFFFu;
}

static void spin(uint32_t n)
{
    __asm volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
}

static int compare_u32(const void *a, const void *b)
{
    const uint32_t x = *(const uint32_t *)a;
    const uint32_t y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static void report(const char *name, uint32_t *t, int n)
{
    qsort(t, (size_t)n, sizeof t[0], compare_u32);
    printf("T %s %d %lu %lu\n", name, n, (unsigned long)t[n / 2], (unsigned long)t[n - 1]);
}

static inline __attribute__((always_inline)) uint32_t *sp(void)
{
    uint32_t *p;
    __asm volatile("mov %0, sp" : "=r"(p));
    return p;
}

/* Inlined, so that painting does not write over its own frame: the paint ends at the caller's
 * stack pointer, and what lies below it after the calls is what they used. */
static inline __attribute__((always_inline)) void paint(uint32_t *below)
{
    volatile uint32_t *p; /* volatile: not turned into a call of memset, which has a frame */
    for (p = &__stack_limit; p < below; ++p) {
        *p = PAINT;
    }
}

static inline __attribute__((always_inline)) unsigned long used(const uint32_t *below)
{
    const uint32_t *p = &__stack_limit;
    while (p < below && *p == PAINT) {
        ++p;
    }
    return (unsigned long)((const char *)below - (const char *)p);
}

static void print_bits(const real_t v[6])
{
    int i;
    for (i = 0; i < 6; ++i) {
        uint32_t u;
        const float f = (float)v[i];
        memcpy(&u, &f, sizeof u);
        printf(" %08lx", (unsigned long)u);
    }
    printf("\n");
}

/* The force sensor's reading at call k of the force scenario (N, N m, sensor frame; the host's
 * reference, lsvd.tools.m4.force_reading, computes the same floats): every value a multiple of a
 * power of two, exact in float, and a different six values at each call (the frozen check does
 * not trip); |f| stays near 10 N, above the contact force, so the hybrid law is in contact. */
static void force_reading(int k, real_t force[6])
{
    force[0] = LSVD_R(0.25) * (real_t)(k % 3);
    force[1] = LSVD_R(0.0);
    force[2] = LSVD_R(10.0) + LSVD_R(0.125) * (real_t)(k % 8);
    force[3] = LSVD_R(0.0);
    force[4] = LSVD_R(0.0078125) * (real_t)(k % 5);
    force[5] = LSVD_R(0.0);
}

/* A scenario: the controller of cfg from q0 (rad, m), `calls` samples; label names it in the
 * output. reading gives current_force at each call (computed outside the measured call); NULL:
 * zero, an arm without a force sensor. */
static int run(const char *label, const lsvd_controller_config *cfg, const real_t q0[6], int calls,
               int record, void (*reading)(int k, real_t force[6]))
{
    static lsvd_controller ctrl;
    real_t q[6];
    real_t force[6] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0),
                       LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    real_t next[6];
    uint32_t *top;
    int k;
    if (lsvd_controller_init(&ctrl, cfg) != 0) {
        printf("ERROR %s\n", label);
        return 1;
    }
    memcpy(q, q0, sizeof q);
    printf("START %s", label);
    print_bits(q);
    lsvd_controller_bind(&ctrl);
    top = sp();
    paint(top);
    for (k = 0; k < calls; ++k) {
        uint32_t t0;
        uint32_t t1;
        if (record) {
            memcpy(configurations[k], q, sizeof q);
        }
        if (reading != NULL) {
            reading(k, force);
        }
        t0 = now();
        (void)next_path_point(q, next, force);
        t1 = now();
        ticks[k] = elapsed(t0, t1);
        memcpy(commands[k], next, sizeof next);
        memcpy(q, next, sizeof q);
    }
    printf("STACK next_path_point_%s %lu\n", label, used(top));
    for (k = 0; k < calls; ++k) {
        printf("Q %s %d", label, k);
        print_bits(commands[k]);
    }
    report(label, ticks, calls);
    return 0;
}

/* A preset's scenario (its default path), from q0, or from its home pose when q0 is NULL. */
static int run_preset(const char *preset, const real_t *q0, int calls, int record)
{
    lsvd_controller_config cfg;
    real_t home[6];
    int i;
    if (lsvd_controller_config_init(&cfg, preset) != 0 ||
        lsvd_robot_preset_home(preset, home) != 0) {
        printf("ERROR %s\n", preset);
        return 1;
    }
    for (i = 0; i < 6; ++i) {
        const int prismatic = (cfg.robot.prismatic >> i) & 1u;
        home[i] = prismatic ? home[i] : home[i] * LSVD_R(0.017453292519943295);
    }
    return run(preset, &cfg, q0 != NULL ? q0 : home, calls, record, NULL);
}

/* The paper's scenario with the force settings on (force.h): a 1 kg tool whose weight is
 * compensated, every guard and sensor check on, and the hybrid law force-controlling the world's
 * z toward F_d = (0, 0, -10) N, the readings of force_reading. Every value is exact in binary, so
 * that the host's reference (lsvd.tools.m4.FORCE, converted from double) has the same floats; no
 * filter, whose coefficient's exp differs between C libraries. */
static int run_force(const real_t q0[6], int calls)
{
    lsvd_controller_config cfg;
    lsvd_force_config *f = &cfg.force;
    lsvd_hybrid_config *h = &cfg.hybrid;
    if (lsvd_controller_config_init(&cfg, "irb2000") != 0) {
        printf("ERROR irb2000-force\n");
        return 1;
    }
    f->tool_mass = LSVD_R(1.0);
    f->tool_com[2] = LSVD_R(-0.0625);
    f->filter_hz = LSVD_R(0.0);
    f->force_max = LSVD_R(64.0);
    f->torque_max = LSVD_R(8.0);
    f->rate_max = LSVD_R(4096.0);
    f->saturation_force = LSVD_R(512.0);
    f->saturation_torque = LSVD_R(32.0);
    f->step_max = LSVD_R(256.0);
    f->frozen_cycles = 5u;
    h->select = 4u; /* the task frame's z */
    h->frame = 1u;  /* the world's */
    h->setpoint[2] = LSVD_R(-10.0);
    h->gain = LSVD_R(0.00048828125); /* 2^-11 m/(N s): gain stiffness_max / rate_hz < 1 */
    h->stiffness_max = LSVD_R(1e5);
    h->approach_speed = LSVD_R(0.0078125);
    h->contact_force = LSVD_R(2.0);
    h->release_force = LSVD_R(1.0);
    h->release_cycles = 3u;
    return run("irb2000-force", &cfg, q0, calls, 0, force_reading);
}

/* An imported arm's scenario: the paper's path from the arm's home, with the configuration of a
 * robot that is not a preset (irb2000's, as the host's). */
static int run_arm(const lsvd_arm *arm, int calls)
{
    lsvd_controller_config cfg;
    if (lsvd_controller_config_init(&cfg, "irb2000") != 0 ||
        lsvd_arm_robot(&cfg.robot, arm) != LSVD_OK) {
        printf("ERROR %s\n", arm->label);
        return 1;
    }
    lsvd_path_paper(&cfg.path);
    return run(arm->label, &cfg, arm->home, calls, 0, NULL);
}

/* The parts of a cycle, each on the paper's configurations. */
static void components(int calls)
{
    lsvd_robot robot;
    lsvd_params params;
    lsvd_frames fr;
    lsvd_factors f;
    lsvd_pose pose;
    real_t J[36];
    real_t qdot[6];
    const real_t xdot[6] = {LSVD_R(0.05), LSVD_R(0.2), LSVD_R(0.2),
                            LSVD_R(0.0),  LSVD_R(0.0), LSVD_R(0.0)};
    uint32_t *top;
    int k;
    int i;
    lsvd_robot_preset(&robot, "irb2000");
    lsvd_params_init(&params, LSVD_R(0.04));
    for (k = 0; k < calls; ++k) {
        const uint32_t t0 = now();
        lsvd_pose_eval(&robot, configurations[k], params.eps, &pose);
        ticks[k] = elapsed(t0, now());
    }
    report("pose_eval", ticks, calls);
    for (k = 0; k < calls; ++k) {
        const uint32_t t0 = now();
        real_t sn[6];
        real_t cs[6];
        lsvd_sincos6(configurations[k], sn, cs);
        ticks[k] = elapsed(t0, now());
        sink = sn[5];
        sink = cs[5];
    }
    report("sincos_6", ticks, calls);
    for (k = 0; k < calls; ++k) {
        const uint32_t t0 = now();
        lsvd_frames_eval(&robot, configurations[k], &fr);
        ticks[k] = elapsed(t0, now());
    }
    report("frames_eval", ticks, calls);
    for (k = 0; k < calls; ++k) {
        const uint32_t t0 = now();
        for (i = 0; i < 6; ++i) {
            sink = lsvd_sin(configurations[k][i]);
            sink = lsvd_cos(configurations[k][i]);
        }
        ticks[k] = elapsed(t0, now());
    }
    report("sin_cos_6", ticks, calls);
    for (k = 0; k < calls; ++k) {
        uint32_t t0;
        lsvd_frames_eval(&robot, configurations[k], &fr);
        t0 = now();
        lsvd_factorise(&robot, &fr, params.eps, &f);
        ticks[k] = elapsed(t0, now());
    }
    report("factorise", ticks, calls);
    for (k = 0; k < calls; ++k) {
        uint32_t t0;
        lsvd_frames_eval(&robot, configurations[k], &fr);
        t0 = now();
        lsvd_jacobian(&robot, &fr, J);
        ticks[k] = elapsed(t0, now());
    }
    report("jacobian", ticks, calls);
    for (k = 0; k < calls; ++k) {
        uint32_t t0;
        lsvd_frames_eval(&robot, configurations[k], &fr);
        lsvd_factorise(&robot, &fr, params.eps, &f);
        t0 = now();
        (void)lsvd_inverse(&robot, &params, LSVD_METHOD_LSVD, &f, xdot, qdot);
        ticks[k] = elapsed(t0, now());
    }
    report("lsvd_inverse", ticks, calls);
    {
        /* lsvd_inverse's own stack: painted right around the call */
        lsvd_frames_eval(&robot, configurations[0], &fr);
        lsvd_factorise(&robot, &fr, params.eps, &f);
        top = sp();
        paint(top);
        (void)lsvd_inverse(&robot, &params, LSVD_METHOD_LSVD, &f, xdot, qdot);
        printf("STACK lsvd_inverse %lu\n", used(top));
    }
}

int main(void)
{
    static const real_t paper_q0[6] = {LSVD_R(0.0), LSVD_R(2.0943951), LSVD_R(-1.0471976),
                                       LSVD_R(0.0), LSVD_R(0.0),       LSVD_R(0.0)};
    static char buffer[4096];
    uint32_t empty[32];
    int k;
    setvbuf(stdout, buffer, _IOFBF, sizeof buffer);
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* enabled, the processor clock, no interrupt */
    /* calibration: a loop of exactly 2 instructions per turn, minus the empty measurement */
    for (k = 0; k < 32; ++k) {
        const uint32_t t0 = now();
        empty[k] = elapsed(t0, now());
    }
    qsort(empty, 32, sizeof empty[0], compare_u32);
    {
        const uint32_t t0 = now();
        spin(100000u);
        printf("CAL %lu 200000\n", (unsigned long)elapsed(t0, now()));
    }
    printf("EMPTY %lu\n", (unsigned long)empty[16]);
    if (run_preset("irb2000", paper_q0, 1120, 1) != 0 || run_force(paper_q0, 1120) != 0 ||
        run_preset("zebra0", paper_q0, 1400, 0) != 0 ||
        run_preset(LSVD_ARM_CLOSEST, NULL, 1120, 0) != 0) {
        return 1;
    }
    for (k = 0; k < LSVD_ARM_COUNT; ++k) {
        if (run_arm(&LSVD_ARMS[k], 1120) != 0) {
            return 1;
        }
    }
    components(1120);
    printf("DONE\n");
    fflush(stdout);
    return 0;
}
