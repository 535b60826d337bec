/*
 * csvlog.h: the per-cycle CSV log of the simulator (SI units, angles in radians).
 *
 * Columns: cycle, t, q1..q6 (plant joint positions sampled this cycle), qd1..qd6 (commanded joint
 * rates), x, y, z (tool position), pos_err (m), ori_err (rad: the angle between the tool's and the
 * target's orientation, controller.h), fx, fy, fz, tx, ty, tz (the force sensor's reading given
 * as current_force: N and N m in the sensor's frame, ftsensor.h), cfx, cfy, cfz (the contact force
 * on the tool point in the world frame, N, contact.h), depth (the tool point's deepest
 * penetration, m; 0 without contact), exec_ns, exec_cycles, regions, limited, status
 * (next_path_point's return code; -1 after an abort, when it is no longer called), scale (the
 * servo method's singularity scale, 0 halted .. 1; 1 for the other methods).
 */
#ifndef SIM_CSVLOG_H
#define SIM_CSVLOG_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "contact.h"
#include "lsvd/controller.h"

typedef struct {
    FILE *file;
    bool failed; /* a write failed: nothing more is written */
    int error;   /* errno of the first failure */
} csvlog;

/* Returns false (errno set) when the file cannot be opened. */
bool csvlog_open(csvlog *log, const char *path);
void csvlog_row(csvlog *log, uint32_t cycle, double t, const real_t q[6],
                const lsvd_controller_status *status, const real_t force[6],
                const contact_result *touch, double exec_ns, uint64_t exec_cycles, int code);
/* Flushes and closes; returns false if any write failed. */
bool csvlog_close(csvlog *log);

#endif
