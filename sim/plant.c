/* plant.c: see plant.h. */
#include "plant.h"

#include <math.h>
#include <string.h>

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

/* v = R a for a 3x3 row-major R. */
static void rotate(const double R[9], const double a[3], double v[3])
{
    int r;
    for (r = 0; r < 3; ++r) {
        v[r] = R[3 * r] * a[0] + R[3 * r + 1] * a[1] + R[3 * r + 2] * a[2];
    }
}

/* C = A B, 3x3 row-major; C may not be A or B. */
static void multiply(const double A[9], const double B[9], double C[9])
{
    int r;
    int k;
    for (r = 0; r < 3; ++r) {
        for (k = 0; k < 3; ++k) {
            C[3 * r + k] = A[3 * r] * B[k] + A[3 * r + 1] * B[3 + k] + A[3 * r + 2] * B[6 + k];
        }
    }
}

/* One joint of the product of exponentials, the robot's home axis a through point p turned by
 * q (revolute: Rodrigues, exp(xi q) = (E, (I - E) p)) or slid by q along a (prismatic), applied
 * after the joints before it, (R, t). */
static void joint_step(const double a[3], const double p[3], bool prismatic, double q, double R[9],
                       double t[3])
{
    const double c = cos(q);
    const double s = sin(q);
    const double v = 1.0 - c;
    const double E[9] = {
        c + a[0] * a[0] * v,        a[0] * a[1] * v - a[2] * s, a[0] * a[2] * v + a[1] * s,
        a[1] * a[0] * v + a[2] * s, c + a[1] * a[1] * v,        a[1] * a[2] * v - a[0] * s,
        a[2] * a[0] * v - a[1] * s, a[2] * a[1] * v + a[0] * s, c + a[2] * a[2] * v};
    double Ep[3];
    double te[3];
    double Rte[3];
    double RE[9];
    int k;
    if (prismatic) {
        rotate(R, a, Rte);
        for (k = 0; k < 3; ++k) {
            t[k] += Rte[k] * q;
        }
        return;
    }
    rotate(E, p, Ep);
    for (k = 0; k < 3; ++k) {
        te[k] = p[k] - Ep[k];
    }
    rotate(R, te, Rte);
    multiply(R, E, RE);
    for (k = 0; k < 3; ++k) {
        t[k] += Rte[k];
    }
    memcpy(R, RE, sizeof RE);
}

/* The tool's rotation (row-major, columns x6 y6 z6) and point in the world at the true joints:
 * lsvd_frames_eval's product of exponentials and the mount, in double (the plant is the world,
 * not the controller: its tool point's velocity differences positions of metres that the
 * firmware's float would round to a fraction of a micrometre). */
static void tool_in_world(const sim_plant *plant, double Rw[9], double pw[3])
{
    const lsvd_robot *robot = plant->robot;
    double R[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
    double t[3] = {0.0, 0.0, 0.0};
    double T[9];
    double M[9];
    double p[3];
    double Rtool[9];
    int i;
    int k;
    for (i = 0; i < 6; ++i) {
        const double a[3] = {(double)robot->axis[i][0], (double)robot->axis[i][1],
                             (double)robot->axis[i][2]};
        const double pt[3] = {(double)robot->point[i][0], (double)robot->point[i][1],
                              (double)robot->point[i][2]};
        joint_step(a, pt, ((robot->prismatic >> i) & 1u) != 0u, plant->q[i], R, t);
    }
    for (i = 0; i < 3; ++i) {
        p[i] = (double)robot->tool_position[i];
        for (k = 0; k < 3; ++k) {
            T[3 * i + k] = (double)robot->tool_rotation[i][k];
            M[3 * i + k] = (double)robot->mount_rotation[i][k];
        }
    }
    rotate(R, p, pw);
    multiply(R, T, Rtool);
    for (i = 0; i < 3; ++i) {
        p[i] = pw[i] + t[i];
    }
    /* the world: p_w = M p_0 + t_mount, R_w = M R_0 (robot.h; M the identity unless mounted) */
    rotate(M, p, pw);
    multiply(M, Rtool, Rw);
    for (i = 0; i < 3; ++i) {
        pw[i] += (double)robot->mount_position[i];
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
