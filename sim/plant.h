/*
 * plant.h: the robot the simulated controller drives, its surroundings and its force sensor.
 *
 * Joints follow their commands ideally or with a first-order servo lag (time constant tau), stay
 * inside the robot's position limits, and are read back through an optional encoder quantisation.
 * Each sample also places the tool in the world (the true joints through lsvd_frames_eval's product
 * of exponentials, in double, and the robot's mount), takes the tool point's velocity from the previous sample's tool point (0 at the
 * first sample), finds the contact force of the surroundings on it (sim/contact.h) and reads the
 * force/torque sensor at the flange (sim/ftsensor.h) into the force given to next_path_point.
 *
 * Time: constant per sample and per step (one forward kinematics, the objects of contact.h).
 * Memory: the caller's sim_plant, no heap.
 *
 * Integration: plant_init(), then set tau, quantum, env and the sensor (ftsensor_init) as wanted;
 * per cycle plant_sample(), plant_command(), plant_advance() with the cycle's dt.
 */
#ifndef SIM_PLANT_H
#define SIM_PLANT_H

#include <stdbool.h>
#include <stdint.h>

#include "contact.h"
#include "ftsensor.h"
#include "lsvd/robot.h"

typedef struct {
    const lsvd_robot *robot;
    double q[6];          /* joint positions */
    double cmd[6];        /* commanded positions */
    double tau;           /* servo lag time constant, s; 0: ideal */
    double quantum;       /* encoder resolution, rad (m for prismatic); 0: exact */
    contact_env env;      /* the surroundings (no objects: no contact) */
    ftsensor sensor;      /* the force/torque sensor */
    contact_result touch; /* the last sample's contact */
    double tool[3];       /* the last sample's tool point in the world, m */
    bool sampled;         /* tool[] holds a sample */
    double since_sample;  /* s advanced since the last sample */
    uint64_t steps;       /* plant_advance() calls */
    double time;          /* steps times the last dt, s: the time of the next sample */
} sim_plant;

/* The robot at q0, still, no objects, the sensor's defaults (ftsensor_config_init). */
void plant_init(sim_plant *plant, const lsvd_robot *robot, const double q0[6]);
/* The encoder reading into angle and the force sensor's reading into force (sensor frame, N and
 * N m; ftsensor.h); the contact into plant->touch. Call once per sample, in time order. */
void plant_sample(sim_plant *plant, real_t angle[6], real_t force[6]);
void plant_command(sim_plant *plant, const real_t next[6]);
/* Stop where it is: the command becomes the current position. */
void plant_stop(sim_plant *plant);
/* Move the joints over dt s (> 0) toward their commands. */
void plant_advance(sim_plant *plant, double dt);

#endif
