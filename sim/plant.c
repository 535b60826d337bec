/* plant.c: see plant.h. */
#include "plant.h"

#include <math.h>

#include "lsvd/kinematics.h"

void plant_init(sim_plant *plant, const lsvd_robot *robot, const double q0[6])
{
    int i;
    plant->robot = robot;
    for (i = 0; i < 6; ++i) {
        plant->q[i] = q0[i];
        plant->cmd[i] = q0[i];
    }
    plant->tau = 0.0;
    plant->quantum = 0.0;
    plant->contact = false;
    plant->contact_z = 0.0;
    plant->contact_k = 0.0;
}

void plant_sample(const sim_plant *plant, real_t angle[6], real_t force[6])
{
    int i;
    for (i = 0; i < 6; ++i) {
        double q = plant->q[i];
        if (plant->quantum > 0.0) {
            q = plant->quantum * floor(q / plant->quantum + 0.5);
        }
        angle[i] = (real_t)q;
        force[i] = 0;
    }
    if (plant->contact) {
        lsvd_frames fr;
        real_t qr[6];
        for (i = 0; i < 6; ++i) {
            qr[i] = (real_t)plant->q[i];
        }
        lsvd_frames_eval(plant->robot, qr, &fr);
        if ((double)fr.o6[2] < plant->contact_z) {
            force[2] = (real_t)(plant->contact_k * (plant->contact_z - (double)fr.o6[2]));
        }
    }
}

void plant_command(sim_plant *plant, const real_t next[6])
{
    int i;
    for (i = 0; i < 6; ++i) {
        plant->cmd[i] = (double)next[i];
    }
}

void plant_stop(sim_plant *plant)
{
    int i;
    for (i = 0; i < 6; ++i) {
        plant->cmd[i] = plant->q[i];
    }
}

void plant_advance(sim_plant *plant, double dt)
{
    const double k = plant->tau > 0.0 ? 1.0 - exp(-dt / plant->tau) : 1.0;
    int i;
    for (i = 0; i < 6; ++i) {
        double q =
            plant->tau > 0.0 ? plant->q[i] + k * (plant->cmd[i] - plant->q[i]) : plant->cmd[i];
        const double lo = (double)plant->robot->q_min[i];
        const double hi = (double)plant->robot->q_max[i];
        plant->q[i] = q < lo ? lo : (q > hi ? hi : q);
    }
}
