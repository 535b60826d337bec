/* plant.c: see plant.h. */
#include "plant.h"

#include <math.h>
#include <string.h>

#include "lsvd/kinematics.h"

void plant_init(sim_plant *plant, const lsvd_robot *robot, const double q0[6])
{
    ftsensor_config config;
    int i;
    plant->robot = robot;
    for (i = 0; i < 6; ++i) {
        plant->q[i] = q0[i];
        plant->cmd[i] = q0[i];
    }
    plant->tau = 0.0;
    plant->quantum = 0.0;
    contact_env_init(&plant->env);
    ftsensor_config_init(&config);
    ftsensor_init(&plant->sensor, &config);
    memset(&plant->touch, 0, sizeof plant->touch);
    memset(plant->tool, 0, sizeof plant->tool);
    plant->sampled = false;
    plant->since_sample = 0.0;
    plant->steps = 0u;
    plant->time = 0.0;
}

/* The tool's rotation (row-major, columns x6 y6 z6) and point in the world at the true joints. */
static void tool_in_world(const sim_plant *plant, double R[9], double p[3])
{
    lsvd_frames fr;
    real_t qr[6];
    real_t pw[3];
    int i;
    int j;
    for (i = 0; i < 6; ++i) {
        qr[i] = (real_t)plant->q[i];
    }
    lsvd_frames_eval(plant->robot, qr, &fr);
    lsvd_rotation_to_world(plant->robot, fr.tool);
    lsvd_point_to_world(plant->robot, fr.o6, pw);
    for (i = 0; i < 3; ++i) {
        p[i] = (double)pw[i];
        for (j = 0; j < 3; ++j) {
            R[3 * i + j] = (double)fr.tool[i][j];
        }
    }
}

void plant_sample(sim_plant *plant, real_t angle[6], real_t force[6])
{
    double R[9];
    double p[3];
    double v[3] = {0.0, 0.0, 0.0};
    double wrench[6];
    int i;
    for (i = 0; i < 6; ++i) {
        double q = plant->q[i];
        if (plant->quantum > 0.0) {
            q = plant->quantum * floor(q / plant->quantum + 0.5);
        }
        angle[i] = (real_t)q;
    }
    tool_in_world(plant, R, p);
    if (plant->sampled && plant->since_sample > 0.0) {
        for (i = 0; i < 3; ++i) {
            v[i] = (p[i] - plant->tool[i]) / plant->since_sample;
        }
    }
    memcpy(plant->tool, p, sizeof plant->tool);
    plant->sampled = true;
    plant->since_sample = 0.0;
    contact_eval(&plant->env, p, v, &plant->touch);
    ftsensor_read(&plant->sensor, R, plant->touch.force, plant->time, wrench);
    for (i = 0; i < 6; ++i) {
        force[i] = (real_t)wrench[i];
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
    plant->steps += 1u;
    plant->time = (double)plant->steps * dt; /* as the log's t, cycle times dt */
    plant->since_sample += dt;
}
