/* fuzz_controller.c: libFuzzer harness for next_path_point's inputs: any bytes as current_angle and
 * current_force (NaN, Inf, huge, denormal), for every method; next_angle must never be NaN and a
 * successful step must respect the speed and position limits. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lsvd/controller.h"
#include "lsvd/next_path_point.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static lsvd_controller ctrl[4];
    static int ready = 0;
    vect6 q;
    vect6 force;
    vect6 next;
    int m;
    int k;
    if (!ready) {
        for (m = 0; m < 4; ++m) {
            lsvd_controller_config cfg;
            lsvd_controller_config_init(&cfg, m == 1 ? "zebra0" : "irb2000");
            cfg.method = (lsvd_ctrl_method)m;
            lsvd_controller_init(&ctrl[m], &cfg);
        }
        ready = 1;
    }
    if (size < sizeof q + sizeof force + 1) {
        return 0;
    }
    memcpy(q, data + 1, sizeof q);
    memcpy(force, data + 1 + sizeof q, sizeof force);
    m = data[0] % 4;
    lsvd_controller_bind(&ctrl[m]);
    if (next_path_point(q, next, force) == LSVD_CTRL_OK) {
        for (k = 0; k < 6; ++k) {
            const real_t step = next[k] - q[k];
            if (step > ctrl[m].config.robot.qdot_max[k] * ctrl[m].dt * 1.0001F + 1e-6F ||
                next[k] > ctrl[m].config.robot.q_max[k] ||
                next[k] < ctrl[m].config.robot.q_min[k]) {
                abort();
            }
        }
    }
    for (k = 0; k < 6; ++k) {
        if (!isfinite(next[k])) {
            abort();
        }
    }
    return 0;
}
