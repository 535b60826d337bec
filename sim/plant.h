/*
 * plant.h: the robot the simulated controller drives.
 *
 * Joints follow their commands ideally or with a first-order servo lag (time constant tau), stay
 * inside the robot's position limits, and are read back through an optional encoder quantisation.
 * The force sensor reads zero, or a spring contact: a horizontal plane at height contact_z with
 * stiffness contact_k (N/m) pushes the tool point up when it is below the plane.
 */
#ifndef SIM_PLANT_H
#define SIM_PLANT_H

#include <stdbool.h>

#include "lsvd/robot.h"

typedef struct {
    const lsvd_robot *robot;
    double q[6];      /* joint positions */
    double cmd[6];    /* commanded positions */
    double tau;       /* servo lag time constant, s; 0: ideal */
    double quantum;   /* encoder resolution, rad (m for prismatic); 0: exact */
    bool contact;     /* spring contact on */
    double contact_z; /* m */
    double contact_k; /* N/m */
} sim_plant;

void plant_init(sim_plant *plant, const lsvd_robot *robot, const double q0[6]);
/* The encoder reading and the force sensor. */
void plant_sample(const sim_plant *plant, real_t angle[6], real_t force[6]);
void plant_command(sim_plant *plant, const real_t next[6]);
/* Stop where it is: the command becomes the current position. */
void plant_stop(sim_plant *plant);
void plant_advance(sim_plant *plant, double dt);

#endif
