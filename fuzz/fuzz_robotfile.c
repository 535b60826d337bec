/* fuzz_robotfile.c: libFuzzer harness for the simulator's robot file reader (sim/robotfile.c):
 * any bytes are parsed as a robot file; a refusal is one non-empty line, and a file it accepts
 * holds what robotfile.h promises (unit axes, ordered limits, positive rates, a home within the
 * limits) and goes on to the firmware's robot and its start pose. Nothing may crash, leak or
 * read outside the input. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "robotfile.h"

static void check_accepted(const robotfile *f)
{
    int i;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        const double norm = sqrt(f->axis[i][0] * f->axis[i][0] + f->axis[i][1] * f->axis[i][1] +
                                 f->axis[i][2] * f->axis[i][2]);
        if (fabs(norm - 1.0) > 1e-12 || !(f->lower[i] <= f->upper[i]) || !(f->velocity[i] > 0.0) ||
            f->acceleration[i] < 0.0 || f->jerk[i] < 0.0 ||
            (f->has_home && (f->home[i] < f->lower[i] || f->home[i] > f->upper[i]))) {
            abort();
        }
    }
    if (f->name[ROBOTFILE_NAME_MAX - 1] != '\0') {
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[ROBOTFILE_ERROR_LEN];
    robotfile f;
    lsvd_robot robot;
    char *text = malloc(size + 1);
    if (text == NULL) {
        return 0;
    }
    memcpy(text, data, size);
    text[size] = '\0';
    err[0] = '\0';
    if (robotfile_parse(text, size, &f, err, sizeof err) == 0) {
        check_accepted(&f);
        if (robotfile_build(&f, &robot, err, sizeof err) == 0) {
            double q[LSVD_JOINTS];
            int i;
            robotfile_home(&f, &robot, q);
            for (i = 0; i < LSVD_JOINTS; ++i) {
                if (!(q[i] >= (double)robot.q_min[i] && q[i] <= (double)robot.q_max[i])) {
                    abort();
                }
            }
        }
    } else if (err[0] == '\0' || strchr(err, '\n') != NULL) {
        abort();
    }
    free(text);
    return 0;
}
