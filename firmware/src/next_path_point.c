/* next_path_point.c: the paper's signature over the bound controller. See
 * lsvd/next_path_point.h. This file holds the firmware's only mutable global. */
#include "lsvd/next_path_point.h"

#include <stddef.h>

static lsvd_controller *bound_controller = NULL;

void lsvd_controller_bind(lsvd_controller *ctrl)
{
    bound_controller = ctrl;
}

lsvd_controller *lsvd_controller_bound(void)
{
    return bound_controller;
}

int next_path_point(vect6 current_angle, vect6 next_angle, vect6 current_force)
{
    return lsvd_controller_step(bound_controller, current_angle, next_angle, current_force);
}
