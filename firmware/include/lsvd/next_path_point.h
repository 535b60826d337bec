/*
 * lsvd/next_path_point.h: the paper's exact calling signature (Zebra-0's run_user_path()).
 *
 *   int next_path_point(vect6 current_angle, vect6 next_angle, vect6 current_force);
 *
 * runs lsvd_controller_step() on the controller bound with lsvd_controller_bind(). This pointer is
 * the firmware's only mutable global: the paper's signature has no context argument. Without a
 * bound controller the call returns LSVD_CTRL_ERR_NOT_CONFIGURED and next_angle = current_angle
 * (all six zero when a reading is not finite). Return codes, time and memory: those of
 * lsvd_controller_step() (controller.h).
 */
#ifndef LSVD_NEXT_PATH_POINT_H
#define LSVD_NEXT_PATH_POINT_H

#include "controller.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bind the controller that next_path_point() drives. ctrl (in, kept), or NULL, which unbinds:
 * initialised by lsvd_controller_init() and outliving the binding (the step checks it, not the
 * binding). Not thread-safe: bind before the first sample. O(1): one pointer store. */
void lsvd_controller_bind(lsvd_controller *ctrl);
/* The bound controller, or NULL. O(1), no side effect. */
lsvd_controller *lsvd_controller_bound(void);

/*
 * One sample of the bound controller: lsvd_controller_step(bound, current_angle, next_angle,
 * current_force), with its arguments (rad, m for a prismatic joint; current_force is only
 * checked to be finite), return codes (LSVD_CTRL_OK or a positive LSVD_CTRL_ERR_*), time and
 * memory.
 */
int next_path_point(vect6 current_angle, vect6 next_angle, vect6 current_force);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_NEXT_PATH_POINT_H */
