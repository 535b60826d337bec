/*
 * ftsensor.h: the simulated six-axis force/torque sensor at the robot's flange, what the
 * controller gets as current_force: the wrench [f; tau] (N, N m) the tool puts on the sensor, in
 * the sensor's frame.
 *
 * The sensor's frame has the tool frame's rotation R6 (the columns x6 y6 z6 of lsvd kinematics,
 * in the world) and its origin at the flange, o_s = o6 - R6 r, r the tool point in the sensor's
 * frame (the tool's length). What it reads, in order:
 *
 *   1. the contact force F (world, N) acting at the tool point o6 (sim/contact.h):
 *          f = R6^T F,   tau = R6^T ((o6 - o_s) x F) = r x f;
 *   2. plus the tool's weight, mass m at its centre of mass c (sensor frame) under gravity
 *      g = [0, 0, -FT_GRAVITY] in the world (the mount places the world, robot.h):
 *          f_g = R6^T (m g),   tau_g = c x f_g;
 *   3. plus a constant bias b (six values: the unloaded sensor's offset);
 *   4. plus Gaussian noise, independent per channel and sample, of standard deviation sigma_f on
 *      the forces and sigma_t on the torques, from a seeded generator (splitmix64, Box-Muller):
 *      one seed gives one sequence, so a run repeats exactly;
 *   5. a step fault adds FT_FAULT_STEP_N to fz from its time on;
 *   6. clipped to the range, +-range_f on each force and +-range_t on each torque: a saturated
 *      channel reads its range's end;
 *   7. from the fault's time on: nan, every channel NaN (a broken reading); saturate, every
 *      channel at its range's end, of the sign of its reading (+ for 0); freeze, the reading of
 *      the fault's first sample, held.
 *
 * Defaults (ftsensor_config_init, --help states them): m 1 kg, c [0, 0, 0.05] m, r [0, 0, 0.1] m,
 * b [0.8, -0.5, 1.2] N and [0.02, -0.01, 0.03] N m, sigma 0.1 N and 0.005 N m, range 500 N and
 * 20 N m, seed 1, no fault.
 *
 * Time: constant per reading (three Box-Muller pairs, two 3x3 products). Memory: the caller's
 * ftsensor, no heap; the generator's state is in it, none global.
 *
 * Integration: ftsensor_config_init(), the options over it (ftsensor_parse_fault for --ft-fault),
 * ftsensor_init() once, then ftsensor_read() once per sample, in time order (noise and freeze
 * follow the calls). The plant (sim/plant.h) does it and feeds the result to current_force.
 */
#ifndef SIM_FTSENSOR_H
#define SIM_FTSENSOR_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define FT_GRAVITY      9.81   /* m/s^2, along the world's -z */
#define FT_FAULT_STEP_N 1000.0 /* N: the step fault, on fz */
#define FT_ERROR_LEN    160    /* room for ftsensor_parse_fault's message */

typedef enum {
    FT_FAULT_NONE,
    FT_FAULT_NAN,
    FT_FAULT_SATURATE,
    FT_FAULT_FREEZE,
    FT_FAULT_STEP,
    FT_FAULT_COUNT
} ft_fault_kind;

/* The fault kinds' names (--ft-fault), in the order of ft_fault_kind ("none" first). */
extern const char *const ft_fault_names[FT_FAULT_COUNT];

typedef struct {
    double mass;          /* tool mass, kg, >= 0 */
    double com[3];        /* tool centre of mass in the sensor's frame, m */
    double tool_point[3]; /* the tool point (where the contact acts) in the sensor's frame, m */
    double bias[6];       /* N, N m */
    double sigma_f;       /* noise on each force, N, >= 0 */
    double sigma_t;       /* noise on each torque, N m, >= 0 */
    double range_f;       /* saturation of each force, N, > 0 */
    double range_t;       /* saturation of each torque, N m, > 0 */
    uint64_t seed;        /* the noise generator's seed */
    ft_fault_kind fault;  /* FT_FAULT_NONE: none */
    double fault_time;    /* s: the fault acts from the first sample at or after it */
} ftsensor_config;

typedef struct {
    ftsensor_config config;
    uint64_t state; /* splitmix64 */
    bool frozen;    /* freeze: held[] is the reading */
    double held[6];
} ftsensor;

/* The defaults above into *config. */
void ftsensor_config_init(ftsensor_config *config);

/* --ft-fault's text, KIND@T (KIND nan, saturate, freeze or step; T s, finite, >= 0), into
 * config's fault and fault_time. Returns 0, or -1 with err (cap bytes) saying what was wrong,
 * config unchanged. */
int ftsensor_parse_fault(const char *text, ftsensor_config *config, char *err, size_t cap);

/* The sensor with its configuration (copied), its generator seeded and no reading held. */
void ftsensor_init(ftsensor *sensor, const ftsensor_config *config);

/*
 * One reading into out[6] = [fx fy fz tx ty tz] (N, N m, the sensor's frame), the model above.
 *   R      in: the sensor's (the tool's) rotation in the world, row-major (columns x6 y6 z6).
 *   force  in: the contact force at the tool point, world frame, N (0: no contact).
 *   t      in: the sample's time, s (for the fault).
 * No checks; inputs finite. Time: constant. Memory: stack and *sensor (generator, held reading).
 */
void ftsensor_read(ftsensor *sensor, const double R[9], const double force[3], double t,
                   double out[6]);

#endif
