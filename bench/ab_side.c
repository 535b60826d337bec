/*
 * ab_side.c: one side of `make ab` (bench/ab.py): a firmware build's controller steps, timed
 * for bench/ab.c. Compiled once per side with -DAB_SIDE=a or -DAB_SIDE=b against that side's
 * firmware headers, and linked with that side's firmware into one relocatable object whose only
 * global symbols are the three below (the firmware's own are made local), so that two builds of
 * the firmware, the working tree's and another revision's, live in one process.
 *
 *   ab_X_setup(robot)             two controllers on the robot's default path from the paper's
 *                                 pose: 0 with the structured kinematics, 1 with the generic ones
 *   ab_X_chunk(kind, n, cycles)   n steps of controller `kind`, each timed alone in counter ticks
 *                                 (the robot follows exactly: the next reading is the command)
 *   ab_X_state(kind, q)           controller `kind`'s joint angles now
 *
 * Both return 0, or the controller's fault code (setup: 2 for an unknown robot or a refused
 * configuration). No allocation; the controllers are this file's own state. It repeats bench.c's
 * start and timing loop rather than sharing them: it must compile against the headers of an
 * older revision, and uses only what the controller's API has had since it had generic
 * kinematics (lsvd_controller_config_init, config.generic_kinematics, lsvd_controller_step).
 */
#include <string.h>

#include "cycles.h"
#include "lsvd/controller.h"

#define AB_CAT2(a, b) ab_##a##_##b
#define AB_CAT(a, b)  AB_CAT2(a, b)
#define AB_NAME(name) AB_CAT(AB_SIDE, name)

int AB_NAME(setup)(const char *robot);
int AB_NAME(chunk)(int kind, int n, double *cycles);
void AB_NAME(state)(int kind, double q[6]);

static lsvd_controller controllers[2];
static real_t angles[2][6];

int AB_NAME(setup)(const char *robot)
{
    /* the paper's pose (0, 120, -60, 0, 0, 0) deg, as the bench's cycles start */
    const real_t q0[6] = {0, (real_t)2.0943951023931953, (real_t)-1.0471975511965976, 0, 0, 0};
    int kind;
    for (kind = 0; kind < 2; ++kind) {
        lsvd_controller_config cfg;
        if (lsvd_controller_config_init(&cfg, robot) != 0) {
            return 2;
        }
        cfg.generic_kinematics = kind == 1;
        if (lsvd_controller_init(&controllers[kind], &cfg) != 0) {
            return 2;
        }
        memcpy(angles[kind], q0, sizeof q0);
    }
    return 0;
}

int AB_NAME(chunk)(int kind, int n, double *cycles)
{
    const real_t force[6] = {0, 0, 0, 0, 0, 0};
    int i;
    for (i = 0; i < n; ++i) {
        real_t next[6];
        const uint64_t c0 = cycles_now();
        const int rc = lsvd_controller_step(&controllers[kind], angles[kind], next, force);
        const uint64_t c1 = cycles_now();
        if (rc != 0) {
            return rc;
        }
        cycles[i] = (double)(c1 - c0);
        memcpy(angles[kind], next, sizeof next);
    }
    return 0;
}

void AB_NAME(state)(int kind, double q[6])
{
    int j;
    for (j = 0; j < 6; ++j) {
        q[j] = (double)angles[kind][j];
    }
}
