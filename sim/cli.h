/*
 * cli.h: lsvd-sim's command line: its options (one table, cli.c), the simulator's own defaults,
 * the names the options take, and the usage text. The defaults the usage states are those in
 * force: the firmware's (lsvd_controller_config_init, the robot presets, lsvd_node_identity_init)
 * and the simulator's own, each printed from where it is set.
 */
#ifndef SIM_CLI_H
#define SIM_CLI_H

#include <stddef.h>

#include "lsvd/controller.h"
#include "settings.h"

/* The robot preset without --robot or --robot-file. */
#define SIM_ROBOT_DEFAULT "irb2000"

/* The preset whose controller defaults a robot file's robot takes: controller.c gives every
 * preset without defaults of its own the first row's, irb2000's (no step limit, 1 m/s, the paper's
 * path). */
#define SIM_FILE_ROBOT_DEFAULTS "irb2000"

/* The hybrid law's defaults with --force-axes (force.h): the admittance K_f a share of its
 * stability bound rate_hz / stiffness_max (the sampled loop F' = F + k dt K_f (F_d - F) then
 * settles without oscillating, with a margin for the sample the reading lags), the approach
 * speed, the contact and release forces (well above the sensor's default noise) and the
 * release's samples. */
#define SIM_FORCE_GAIN_SHARE 0.5
#define SIM_APPROACH_SPEED   0.02 /* m/s */
#define SIM_CONTACT_FORCE    1.0  /* N */
#define SIM_RELEASE_FORCE    0.5  /* N */
#define SIM_RELEASE_CYCLES   10

/* Exit statuses (the usage text lists them). */
#define SIM_EXIT_USAGE   2 /* bad arguments */
#define SIM_EXIT_OVERRUN 3 /* a deadline overrun: the run was aborted, the robot left stopped */
#define SIM_EXIT_RUNTIME 4 /* a transport or the log failed */
#define SIM_EXIT_STALL   5 /* the loop stalled (a gap of more missed periods than --stall-max) */

/* The names --method, --clock, --scenario and --deadline-clock take, in the order of
 * lsvd_ctrl_method, sim_clock_mode, cli_scenario and sim_schedule.wall_deadline. */
typedef enum { SCENARIO_PAPER, SCENARIO_ZEBRA, SCENARIO_STREAM, SCENARIO_LINE } cli_scenario;
extern const char *const cli_methods[LSVD_CTRL_METHOD_COUNT];
extern const char *const cli_clocks[3];
extern const char *const cli_scenarios[4];
extern const char *const cli_deadline_clocks[2];

/* The index of name in names[0 .. n - 1], or -1. */
int cli_index(const char *const *names, int n, const char *name);

/* The presets' names, comma-separated, into out (cap bytes, cut short if they do not fit). */
void cli_robot_list(char *out, size_t cap);

/* The simulator's defaults into *st, then argv over them. Returns 0 to run, 1 after printing the
 * usage on stdout (--help), or -1 after saying on stderr what was wrong. */
int cli_parse(settings *st, int argc, char **argv);

/* Say on stderr "lsvd-sim: " fmt (with arg for its one %s) and where help is. Returns
 * SIM_EXIT_USAGE. */
int cli_fail(const char *fmt, const char *arg);

#endif
