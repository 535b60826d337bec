/* ftsensor.c: see ftsensor.h. */
#include "ftsensor.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TWO_PI 6.28318530717958647692

const char *const ft_fault_names[FT_FAULT_COUNT] = {"none", "nan", "saturate", "freeze", "step"};

void ftsensor_config_init(ftsensor_config *config)
{
    static const double bias[6] = {0.8, -0.5, 1.2, 0.02, -0.01, 0.03};
    memset(config, 0, sizeof *config);
    config->mass = 1.0;
    config->com[2] = -0.05;
    memcpy(config->bias, bias, sizeof bias);
    config->sigma_f = 0.1;
    config->sigma_t = 0.005;
    config->range_f = 500.0;
    config->range_t = 20.0;
    config->seed = 1u;
    config->fault = FT_FAULT_NONE;
    config->fault_time = 0.0;
}

int ftsensor_parse_fault(const char *text, ftsensor_config *config, char *err, size_t cap)
{
    const char *at = strchr(text, '@');
    char *end = NULL;
    double t;
    int k;
    int kind = -1;
    for (k = 1; at != NULL && k < FT_FAULT_COUNT; ++k) {
        if (strlen(ft_fault_names[k]) == (size_t)(at - text) &&
            strncmp(ft_fault_names[k], text, (size_t)(at - text)) == 0) {
            kind = k;
        }
    }
    if (kind < 0) {
        snprintf(err, cap, "%s", "needs KIND@T, KIND nan, saturate, freeze or step");
        return -1;
    }
    errno = 0;
    t = strtod(at + 1, &end);
    if (end == at + 1 || *end != '\0' || errno != 0 || !isfinite(t) || t < 0.0) {
        snprintf(err, cap, "%s", "the time T after '@' must be a finite number of seconds >= 0");
        return -1;
    }
    config->fault = (ft_fault_kind)kind;
    config->fault_time = t;
    return 0;
}

void ftsensor_init(ftsensor *sensor, const ftsensor_config *config)
{
    memset(sensor, 0, sizeof *sensor);
    sensor->config = *config;
    sensor->state = config->seed;
}

/* splitmix64 (Steele, Lea, Flood 2014): the next 64 random bits. */
static uint64_t next_bits(uint64_t *state)
{
    uint64_t z = (*state += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

/* A uniform number in (0, 1]: 53 random bits. */
static double uniform(uint64_t *state)
{
    return ((double)(next_bits(state) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}

/* Six independent standard normal numbers (Box-Muller, three pairs). */
static void gaussians(uint64_t *state, double z[6])
{
    int i;
    for (i = 0; i < 6; i += 2) {
        const double r = sqrt(-2.0 * log(uniform(state)));
        const double a = TWO_PI * uniform(state);
        z[i] = r * cos(a);
        z[i + 1] = r * sin(a);
    }
}

static void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* R^T v for a row-major R. */
static void transpose_times(const double R[9], const double v[3], double out[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        out[i] = R[i] * v[0] + R[3 + i] * v[1] + R[6 + i] * v[2];
    }
}

/* The true wrench at the sensor, in its frame: the contact's and the tool's weight (steps 1, 2). */
static void true_wrench(const ftsensor_config *c, const double R[9], const double force[3],
                        double w[6])
{
    const double weight[3] = {0.0, 0.0, -FT_GRAVITY * c->mass};
    double f[3];
    double fg[3];
    double tau[3];
    double tau_g[3];
    int i;
    transpose_times(R, force, f);
    transpose_times(R, weight, fg);
    cross(c->tool_point, f, tau);
    cross(c->com, fg, tau_g);
    for (i = 0; i < 3; ++i) {
        w[i] = f[i] + fg[i];
        w[3 + i] = tau[i] + tau_g[i];
    }
}

void ftsensor_read(ftsensor *sensor, const double R[9], const double force[3], double t,
                   double out[6])
{
    const ftsensor_config *c = &sensor->config;
    const bool faulty = c->fault != FT_FAULT_NONE && t >= c->fault_time;
    double z[6];
    int i;
    true_wrench(c, R, force, out);
    gaussians(&sensor->state, z); /* drawn every sample, so a fault leaves the sequence alone */
    for (i = 0; i < 6; ++i) {
        out[i] += c->bias[i] + (i < 3 ? c->sigma_f : c->sigma_t) * z[i];
    }
    if (faulty && c->fault == FT_FAULT_STEP) {
        out[2] += FT_FAULT_STEP_N;
    }
    for (i = 0; i < 6; ++i) {
        const double range = i < 3 ? c->range_f : c->range_t;
        const bool rail = faulty && c->fault == FT_FAULT_SATURATE;
        if (rail || out[i] > range || out[i] < -range) {
            out[i] = out[i] < 0.0 ? -range : range;
        }
        if (faulty && c->fault == FT_FAULT_NAN) {
            out[i] = NAN;
        }
    }
    if (faulty && c->fault == FT_FAULT_FREEZE) {
        if (!sensor->frozen) {
            memcpy(sensor->held, out, sizeof sensor->held);
            sensor->frozen = true;
        }
        memcpy(out, sensor->held, sizeof sensor->held);
    }
}
