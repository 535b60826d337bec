/* touch.c: see touch.h. */
#include "touch.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "options.h"

#define TOUCH_LENGTH_MAX 10.0 /* m: the largest coordinate of the centre of mass, the tool point */
#define TOUCH_VALUE_MAX  1e6  /* the largest bias, noise or range, N or N m */

/* An option of n numbers in [lo, hi] (lo excluded when lo_open), when given, into out. 0, or
 * SIM_EXIT_USAGE after saying what was wrong. */
static int option_numbers(const char *text, const char *option, double *out, int n, double lo,
                          double hi, int lo_open)
{
    if (text == NULL || options_numbers(text, out, n, lo, hi, lo_open) == 0) {
        return 0;
    }
    fprintf(stderr,
            "lsvd-sim: %s %s: needs %d comma-separated finite numbers, each in %s%g, %g]\n"
            "(try lsvd-sim --help)\n",
            option, text, n, lo_open ? "(" : "[", lo, hi);
    return SIM_EXIT_USAGE;
}

static int configure_objects(const settings *st, contact_env *env)
{
    char err[CONTACT_ERROR_LEN];
    int k;
    contact_env_init(env);
    if (!isnan(st->contact_z)) {
        (void)contact_add_plane(env, st->contact_z, st->contact_k, 0.0, 0.0);
    }
    for (k = 0; k < CONTACT_MAX_OBJECTS && st->contact[k] != NULL; ++k) {
        if (contact_parse(env, st->contact[k], err, sizeof err) != 0) {
            fprintf(stderr, "lsvd-sim: --contact %s: %s\n(try lsvd-sim --help)\n", st->contact[k],
                    err);
            return SIM_EXIT_USAGE;
        }
    }
    return 0;
}

static int configure_sensor(const settings *st, ftsensor_config *c)
{
    char err[FT_ERROR_LEN];
    double two[2] = {c->sigma_f, c->sigma_t};
    double range[2] = {c->range_f, c->range_t};
    if (option_numbers(st->ft_noise, "--ft-noise", two, 2, 0.0, TOUCH_VALUE_MAX, 0) != 0 ||
        option_numbers(st->ft_range, "--ft-range", range, 2, 0.0, TOUCH_VALUE_MAX, 1) != 0 ||
        option_numbers(st->ft_bias, "--ft-bias", c->bias, 6, -TOUCH_VALUE_MAX, TOUCH_VALUE_MAX,
                       0) != 0 ||
        option_numbers(st->tool_com, "--tool-com", c->com, 3, -TOUCH_LENGTH_MAX, TOUCH_LENGTH_MAX,
                       0) != 0 ||
        option_numbers(st->ft_tool_point, "--ft-tool-point", c->tool_point, 3, -TOUCH_LENGTH_MAX,
                       TOUCH_LENGTH_MAX, 0) != 0) {
        return SIM_EXIT_USAGE;
    }
    c->sigma_f = two[0];
    c->sigma_t = two[1];
    c->range_f = range[0];
    c->range_t = range[1];
    if (!isnan(st->tool_mass)) {
        c->mass = st->tool_mass;
    }
    if (st->ft_seed >= 0) {
        c->seed = (uint64_t)st->ft_seed;
    }
    if (st->ft_fault != NULL && ftsensor_parse_fault(st->ft_fault, c, err, sizeof err) != 0) {
        fprintf(stderr, "lsvd-sim: --ft-fault %s: %s\n(try lsvd-sim --help)\n", st->ft_fault, err);
        return SIM_EXIT_USAGE;
    }
    return 0;
}

int touch_configure(const settings *st, contact_env *env, ftsensor_config *config)
{
    int rc = configure_objects(st, env);
    ftsensor_config_init(config);
    return rc != 0 ? rc : configure_sensor(st, config);
}
