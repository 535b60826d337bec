/* link_check.c: a minimal Cortex-M program that links the firmware library the way a user's
 * application does (make cross), so that the report can list what it pulls in. */
#include "lsvd/controller.h"
#include "lsvd/next_path_point.h"

static lsvd_controller controller;

int main(void)
{
    lsvd_controller_config cfg;
    vect6 q = {0, 0, 0, 0, 0, 0};
    vect6 next;
    vect6 force = {0, 0, 0, 0, 0, 0};
    if (lsvd_controller_config_init(&cfg, "irb2000") != 0 ||
        lsvd_controller_init(&controller, &cfg) != 0) {
        return 1;
    }
    lsvd_controller_bind(&controller);
    return next_path_point(q, next, force);
}
