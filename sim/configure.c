/* configure.c: see configure.h. */
#include "configure.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "options.h"
#include "lsvd/path.h"
#include "lsvd/robot.h"
#include "robotfile.h"

#define PI  3.14159265358979323846
#define DEG (PI / 180.0)

#define NOT_A_NUMBER SIZE_MAX /* a setting that is not one double of the settings */

/* The controller's settings by the configuration's field name (lsvd_setting_range.name), with
 * their options, the option's unit over the field's, and the setting the option sets. */
static const struct {
    const char *field;
    const char *option;
    double per_unit; /* the option's value = the field's / per_unit */
    size_t config;   /* offsetof the field in lsvd_controller_config (a real_t) */
    size_t setting;  /* offsetof its double in settings, or NOT_A_NUMBER */
} setting_options[] = {
#define ROW(field, option, per_unit, setting)                                                      \
    {#field, option, per_unit, offsetof(lsvd_controller_config, field), offsetof(settings, setting)}
#define OTHER(field, option) {#field, option, 1.0, 0, NOT_A_NUMBER}
    ROW(eps, "--eps", 1.0, eps),
    ROW(gain, "--gain", 1.0, gain),
    ROW(rate_hz, "--rate-hz", 1.0, rate),
    ROW(step_max, "--step-max-deg", DEG, step_deg),
    ROW(target_jump_max, "--target-jump-max", 1.0, target_jump),
    ROW(target_turn_max, "--target-turn-max-deg", DEG, target_turn_deg),
    ROW(tool_speed_max, "--tool-speed-max", 1.0, tool_speed),
    ROW(tool_angular_speed_max, "--tool-angular-speed-max", 1.0, tool_angular_speed),
    ROW(tool_accel_max, "--tool-accel-max", 1.0, tool_accel),
    ROW(tool_angular_accel_max, "--tool-angular-accel-max", 1.0, tool_angular_accel),
    OTHER(limit_tolerance, "--encoder-counts (its count, rad)"),
    ROW(wdls_lambda, "--wdls-lambda", 1.0, wdls_lambda),
    ROW(wdls_eps, "--wdls-eps", 1.0, wdls_eps),
    ROW(svf_eps, "--svf-eps", 1.0, svf_eps),
    ROW(svf_lambda_max, "--svf-lambda-max", 1.0, svf_lambda_max),
    ROW(servo_lower, "--servo-lower", 1.0, servo_lower),
    ROW(servo_hard_stop, "--servo-hard-stop", 1.0, servo_hard_stop),
    ROW(servo_leaving, "--servo-leaving", 1.0, servo_leaving),
    ROW(kp, "--kp", 1.0, kp),
    ROW(kd, "--kd", 1.0, kd),
    ROW(force.force_max, "--force-max", 1.0, force_max),
    ROW(force.torque_max, "--torque-max", 1.0, torque_max),
    ROW(force.rate_max, "--force-rate-max", 1.0, force_rate_max),
    OTHER(force.tool_mass, "--tool-mass (the simulated sensor's tool)"),
    ROW(force.filter_hz, "--force-filter-hz", 1.0, force_filter_hz),
    ROW(hybrid.gain, "--force-gain", 1.0, force_gain),
    ROW(hybrid.stiffness_max, "--force-stiffness-max", 1.0, force_stiffness_max),
    ROW(hybrid.approach_speed, "--approach-speed", 1.0, approach_speed),
    ROW(hybrid.contact_force, "--contact-force", 1.0, contact_force),
    ROW(hybrid.release_force, "--release-force", 1.0, release_force),
    OTHER(hybrid.setpoint, "--force-setpoint"),
    OTHER(hybrid.select, "--force-axes"),
    OTHER(hybrid.frame, "--force-frame"),
    OTHER(hybrid.release_cycles, "--release-cycles"),
    OTHER(clik_order, "--clik"),
    OTHER(robot.qdot_max, "--joint-speed-max"),
    OTHER(robot.qddot_max, "--joint-accel-max"),
    OTHER(robot.qdddot_max, "--joint-jerk-max"),
    OTHER(target_timeout_cycles, "--target-timeout"),
#undef ROW
#undef OTHER
};
#define N_SETTING_OPTIONS (sizeof setting_options / sizeof setting_options[0])

/* n comma-separated finite numbers: 0, or -1 */
static int parse_numbers(const char *text, double *out, int n)
{
    return options_numbers(text, out, n, -HUGE_VAL, HUGE_VAL, 0);
}

/* Six joint limits from an option (one number for all six, or six), over the preset's; their
 * ranges are the firmware's (check_settings). 0, or -1 after saying what was wrong. */
static int set_joint_limits(const char *text, const char *option, real_t limits[6])
{
    double v[6];
    int i;
    if (text == NULL) {
        return 0;
    }
    if (parse_numbers(text, v, 1) == 0) {
        for (i = 1; i < 6; ++i) {
            v[i] = v[0];
        }
    } else if (parse_numbers(text, v, 6) != 0) {
        fprintf(stderr,
                "lsvd-sim: %s needs one number or six comma-separated numbers, got '%s'\n"
                "(try lsvd-sim --help)\n",
                option, text);
        return -1;
    }
    for (i = 0; i < 6; ++i) {
        limits[i] = (real_t)v[i];
    }
    return 0;
}

/* The firmware's one validation of the configuration (lsvd_controller_config_check), said in the
 * options' terms; defaults is the configuration before the options (the robot's defaults). 0, or
 * SIM_EXIT_USAGE after saying what was wrong. */
static int check_settings(const lsvd_controller_config *config,
                          const lsvd_controller_config *defaults)
{
    lsvd_setting_range range;
    lsvd_controller_config envelope = *defaults;
    int rc;
    /* the robot's own envelope: its joints' speed, acceleration and jerk limits; every other
     * limit within its range only (0 in the envelope: no bound beyond the range) */
    envelope.step_max = envelope.target_jump_max = envelope.target_turn_max = LSVD_R(0.0);
    envelope.tool_speed_max = envelope.tool_angular_speed_max = LSVD_R(0.0);
    envelope.tool_accel_max = envelope.tool_angular_accel_max = LSVD_R(0.0);
    envelope.limit_tolerance = LSVD_R(0.0);
    envelope.target_timeout_cycles = UINT32_MAX;
    rc = lsvd_controller_config_check(config, &envelope, &range);
    const char *option = range.name;
    double per_unit = 1.0;
    size_t k;
    char joint[32] = "";
    if (rc == LSVD_OK) {
        return 0;
    }
    for (k = 0; k < N_SETTING_OPTIONS; ++k) {
        if (strcmp(setting_options[k].field, range.name) == 0) {
            option = setting_options[k].option;
            per_unit = setting_options[k].per_unit;
        }
    }
    if (range.joint >= 0) {
        snprintf(joint, sizeof joint, " (joint %d)", range.joint + 1);
    }
    if (strcmp(range.name, "hybrid") == 0) {
        fprintf(stderr, "lsvd-sim: --force-axes: the hybrid law needs a --force-setpoint that is "
                        "not 0 along a selected axis, and --force-gain, --force-stiffness-max,\n"
                        "--approach-speed, --contact-force and --release-cycles above 0\n");
    } else if (rc == LSVD_ERR_SETTING_ORDER && strcmp(range.name, "hybrid.release_force") == 0) {
        fprintf(stderr, "lsvd-sim: --release-force %g must be below --contact-force (%g)\n",
                (double)range.value, (double)range.high);
    } else if (rc == LSVD_ERR_SETTING_ORDER) {
        fprintf(stderr, "lsvd-sim: --servo-hard-stop must be above --servo-lower (%g)\n",
                (double)range.low);
    } else {
        fprintf(stderr, "lsvd-sim: %s%s %g is outside the controller's range %s%g, %g] (%s)\n",
                option, joint, (double)range.value / per_unit, range.low_open ? "(" : "[",
                (double)range.low / per_unit, (double)range.high / per_unit, lsvd_error_text(rc));
    }
    if (strcmp(range.name, "hybrid.gain") == 0) {
        fprintf(stderr, "(the admittance is stable for --force-gain * --force-stiffness-max / "
                        "--rate-hz below 1, force.h)\n");
    }
    fprintf(stderr, "(try lsvd-sim --help)\n");
    return SIM_EXIT_USAGE;
}

static bool same_path(const lsvd_path *a, const lsvd_path *b)
{
    return a->velocity[0] == b->velocity[0] && a->velocity[1] == b->velocity[1] &&
           a->velocity[2] == b->velocity[2] && a->omega == b->omega && a->from_rest == b->from_rest;
}

/* The scenario's path or target source: --scenario's, else stream with --can, else the preset's
 * own path (lsvd_controller_config_init's choice). 0, or SIM_EXIT_USAGE. */
static int choose_path(settings *st, lsvd_controller_config *config)
{
    int scenario;
    if (st->scenario == NULL) {
        lsvd_path zebra;
        lsvd_path_zebra(&zebra);
        scenario = st->n_can > 0                      ? SCENARIO_STREAM
                   : same_path(&config->path, &zebra) ? SCENARIO_ZEBRA
                                                      : SCENARIO_PAPER;
        st->scenario = cli_scenarios[scenario];
    } else {
        scenario = cli_index(cli_scenarios, 4, st->scenario);
    }
    if (scenario == SCENARIO_PAPER) {
        lsvd_path_paper(&config->path);
    } else if (scenario == SCENARIO_ZEBRA) {
        lsvd_path_zebra(&config->path);
    } else if (scenario == SCENARIO_STREAM) {
        config->source = LSVD_TARGET_STREAM;
    } else if (scenario == SCENARIO_LINE) {
        double v[3];
        int k;
        if (st->path_velocity == NULL || parse_numbers(st->path_velocity, v, 3) != 0) {
            return cli_fail("--scenario line needs --path-velocity VX,VY,VZ (m/s), got '%s'",
                            st->path_velocity != NULL ? st->path_velocity : "nothing");
        }
        lsvd_path_paper(&config->path); /* its omega unless --path-omega */
        for (k = 0; k < 3; ++k) {
            config->path.velocity[k] = (real_t)v[k];
        }
        if (!isnan(st->path_omega)) {
            config->path.omega = (real_t)st->path_omega;
        }
        config->path.from_rest = st->path_from_rest != 0;
    } else {
        return cli_fail("unknown --scenario '%s' (paper, zebra, stream, line)", st->scenario);
    }
    if (st->path_velocity != NULL && scenario != SCENARIO_LINE) {
        return cli_fail("--path-velocity is for --scenario line, not '%s'", st->scenario);
    }
    return 0;
}

/* The controller's bounds on the path's period (controller.h), by its own formula, said in the
 * options' terms. 0, or SIM_EXIT_USAGE. */
static int check_path_period(const settings *st, const lsvd_controller_config *config)
{
    double period;
    char why[240];
    if (config->source != LSVD_TARGET_PATH) {
        return 0;
    }
    period = (double)lsvd_path_period(&config->path, LSVD_R(1.0) / config->rate_hz);
    if (period >= 2.0 && period <= (double)LSVD_PATH_PERIOD_MAX) {
        return 0;
    }
    snprintf(why, sizeof why,
             "the path's omega %g rad/s at --rate-hz %g gives a period of %.8g samples; it "
             "must be 2 to %.0f samples (omega from %.3g to %.4g rad/s)",
             (double)config->path.omega, st->rate, period, (double)LSVD_PATH_PERIOD_MAX,
             2.0 * PI * st->rate / (double)LSVD_PATH_PERIOD_MAX, PI * st->rate);
    return cli_fail("%s", why);
}

/* Each number given over the firmware's default; the tool's acceleration limits not given
 * follow the gain and speed limits in force by the firmware's rule, and the second order's
 * gains not given the gain and rate in force (lsvd_clik_gains_default). */
static void set_given(const settings *st, lsvd_controller_config *config)
{
    size_t k;
    for (k = 0; k < N_SETTING_OPTIONS; ++k) {
        const double value =
            setting_options[k].setting == NOT_A_NUMBER
                ? NAN
                : *(const double *)(const void *)((const char *)st + setting_options[k].setting);
        if (!isnan(value)) {
            *(real_t *)(void *)((char *)config + setting_options[k].config) =
                (real_t)(value * setting_options[k].per_unit);
        }
    }
    if (st->target_timeout >= 0) {
        config->target_timeout_cycles = (uint32_t)st->target_timeout;
    }
    if (isnan(st->tool_accel)) {
        config->tool_accel_max = lsvd_tool_accel_default(config->gain, config->tool_speed_max);
    }
    if (isnan(st->tool_angular_accel)) {
        config->tool_angular_accel_max =
            lsvd_tool_accel_default(config->gain, config->tool_angular_speed_max);
    }
    if (st->clik >= 0) {
        config->clik_order = (uint8_t)st->clik;
    }
    if (config->gain > LSVD_R(0.0) && config->rate_hz > LSVD_R(0.0)) {
        real_t kp;
        real_t kd;
        lsvd_clik_gains_default(config->gain, config->rate_hz, &kp, &kd);
        config->kp = isnan(st->kp) ? kp : config->kp;
        config->kd = isnan(st->kd) ? kd : config->kd;
    }
}

/* The task axes of --force-axes ("x", "yz", ...: each of x, y, z at most once) as select's bits,
 * or -1. */
static int force_axes(const char *text)
{
    int select = 0;
    const char *p;
    for (p = text; *p != '\0'; ++p) {
        const int bit = *p == 'x' ? 1 : *p == 'y' ? 2 : *p == 'z' ? 4 : 0;
        if (bit == 0 || (select & bit) != 0) {
            return -1;
        }
        select |= bit;
    }
    return select != 0 ? select : -1;
}

/* The hybrid law of --force-axes and its options over the firmware's (all off), the others not
 * given the simulator's defaults (cli.h): the gain a share of the stability bound at the rate in
 * force. A hybrid option without --force-axes is refused. 0, or SIM_EXIT_USAGE. */
static int set_hybrid(const settings *st, lsvd_controller_config *config)
{
    lsvd_hybrid_config *h = &config->hybrid;
    double fd[3];
    int select;
    int k;
    if (st->force_axes == NULL) {
        const bool given = st->force_frame != NULL || st->force_setpoint != NULL ||
                           !isnan(st->force_gain) || !isnan(st->force_stiffness_max) ||
                           !isnan(st->approach_speed) || !isnan(st->contact_force) ||
                           !isnan(st->release_force) || st->release_cycles >= 0;
        return given ? cli_fail("%s", "the hybrid law's options need --force-axes") : 0;
    }
    select = force_axes(st->force_axes);
    if (select < 0) {
        return cli_fail("--force-axes needs some of x, y, z, each once, got '%s'", st->force_axes);
    }
    if (st->force_frame != NULL && strcmp(st->force_frame, "tool") != 0 &&
        strcmp(st->force_frame, "world") != 0) {
        return cli_fail("--force-frame is tool or world, got '%s'", st->force_frame);
    }
    if (st->force_setpoint == NULL || parse_numbers(st->force_setpoint, fd, 3) != 0) {
        return cli_fail("--force-axes needs --force-setpoint FX,FY,FZ (N), got '%s'",
                        st->force_setpoint != NULL ? st->force_setpoint : "nothing");
    }
    if (isnan(st->force_stiffness_max)) {
        return cli_fail("%s", "--force-axes needs --force-stiffness-max K (N/m), the stiffest "
                              "surface, for the admittance's stability bound");
    }
    h->select = (uint8_t)select;
    h->frame = st->force_frame != NULL && strcmp(st->force_frame, "world") == 0 ? 1u : 0u;
    for (k = 0; k < 3; ++k) {
        h->setpoint[k] = (real_t)fd[k];
    }
    if (isnan(st->force_gain) && h->stiffness_max > LSVD_R(0.0)) {
        h->gain = (real_t)SIM_FORCE_GAIN_SHARE * config->rate_hz / h->stiffness_max;
    }
    h->approach_speed = isnan(st->approach_speed) ? (real_t)SIM_APPROACH_SPEED : h->approach_speed;
    h->contact_force = isnan(st->contact_force) ? (real_t)SIM_CONTACT_FORCE : h->contact_force;
    h->release_force = isnan(st->release_force) ? (real_t)SIM_RELEASE_FORCE : h->release_force;
    h->release_cycles =
        (uint32_t)(st->release_cycles >= 0 ? st->release_cycles : SIM_RELEASE_CYCLES);
    return 0;
}

/* The joints' limits given, and the tolerance of a quantised reading. 0, or SIM_EXIT_USAGE. */
static int set_joint_limits_given(const settings *st, lsvd_controller_config *config)
{
    if (set_joint_limits(st->joint_speed, "--joint-speed-max", config->robot.qdot_max) != 0 ||
        set_joint_limits(st->joint_accel, "--joint-accel-max", config->robot.qddot_max) != 0) {
        return SIM_EXIT_USAGE;
    }
    if (st->joint_accel != NULL && st->joint_jerk == NULL) {
        /* the jerk limits follow the acceleration limits given, as the firmware's default */
        int i;
        for (i = 0; i < 6; ++i) {
            config->robot.qdddot_max[i] = config->robot.qddot_max[i] / LSVD_JOINT_JERK_TIME;
        }
    }
    if (set_joint_limits(st->joint_jerk, "--joint-jerk-max", config->robot.qdddot_max) != 0) {
        return SIM_EXIT_USAGE;
    }
    if (st->encoder_counts > 0.0) {
        /* a quantised reading may sit up to a count outside a limit the joint is within */
        const double quantum = 2.0 * PI / st->encoder_counts;
        config->limit_tolerance =
            (real_t)(quantum > (double)config->limit_tolerance ? quantum
                                                               : (double)config->limit_tolerance);
    }
    return 0;
}

/* A robot file's joint limit that the controller's range refuses, in the file's terms. Returns
 * SIM_EXIT_USAGE. */
static int file_range_fail(const settings *st, const robotfile *file,
                           const lsvd_setting_range *range, int rc)
{
    static const char *const fields[3][2] = {{"robot.qdot_max", "velocity"},
                                             {"robot.qddot_max", "acceleration"},
                                             {"robot.qdddot_max", "jerk"}};
    const char *key = NULL;
    bool given = true;
    int k;
    for (k = 0; k < 3; ++k) {
        if (range->name != NULL && strcmp(range->name, fields[k][0]) == 0) {
            key = fields[k][1];
        }
    }
    if (key == NULL || range->joint < 0 || range->joint >= LSVD_JOINTS) {
        fprintf(stderr, "lsvd-sim: %s: the controller refuses the robot: %s\n", st->robot_file,
                lsvd_error_text(rc));
        return SIM_EXIT_USAGE;
    }
    if (strcmp(key, "acceleration") == 0) {
        given = file->acceleration[range->joint] > 0.0;
    } else if (strcmp(key, "jerk") == 0) {
        given = file->jerk[range->joint] > 0.0;
    }
    fprintf(stderr,
            "lsvd-sim: %s: joints[%d].%s%s %g is outside the controller's range %s%g, %g] (%s)\n",
            st->robot_file, range->joint, key, given ? "" : " (its default)", (double)range->value,
            range->low_open ? "(" : "[", (double)range->low, (double)range->high,
            lsvd_error_text(rc));
    return SIM_EXIT_USAGE;
}

/* The robot of --robot-file into *file and the configuration: SIM_FILE_ROBOT_DEFAULTS's defaults
 * with the file's robot, named by the file's name. 0, or SIM_EXIT_USAGE after saying in one line
 * what was wrong. */
static int init_from_file(settings *st, robotfile *file, lsvd_controller_config *config)
{
    char err[ROBOTFILE_ERROR_LEN];
    lsvd_robot robot;
    lsvd_setting_range range;
    int rc;
    if (st->robot != NULL) {
        return cli_fail("%s", "--robot and --robot-file: give one of them");
    }
    if (robotfile_load(st->robot_file, file, err, sizeof err) != 0 ||
        robotfile_build(file, &robot, err, sizeof err) != 0) {
        fprintf(stderr, "lsvd-sim: %s: %s\n", st->robot_file, err);
        return SIM_EXIT_USAGE;
    }
    (void)lsvd_controller_config_init(config, SIM_FILE_ROBOT_DEFAULTS);
    config->robot = robot;
    rc = lsvd_controller_config_check(config, NULL, &range);
    if (rc != LSVD_OK) {
        return file_range_fail(st, file, &range, rc);
    }
    st->robot = file->name;
    return 0;
}

/* The robot's defaults: the preset's (lsvd_controller_config_init) or the robot file's. 0, or
 * SIM_EXIT_USAGE after saying what was wrong. */
static int init_robot(settings *st, robotfile *file, lsvd_controller_config *config)
{
    if (st->robot_file != NULL) {
        return init_from_file(st, file, config);
    }
    if (st->robot == NULL) {
        st->robot = SIM_ROBOT_DEFAULT;
    }
    if (lsvd_controller_config_init(config, st->robot) != LSVD_OK) {
        char robots[128];
        cli_robot_list(robots, sizeof robots);
        fprintf(stderr, "lsvd-sim: unknown --robot '%s' (%s)\n(try lsvd-sim --help)\n", st->robot,
                robots);
        return SIM_EXIT_USAGE;
    }
    return 0;
}

int configure(settings *st, robotfile *file, lsvd_controller_config *config)
{
    lsvd_controller_config defaults;
    int rc = init_robot(st, file, config);
    if (rc != 0) {
        return rc;
    }
    defaults = *config;
    if (st->method != NULL) {
        config->method =
            (lsvd_ctrl_method)cli_index(cli_methods, LSVD_CTRL_METHOD_COUNT, st->method);
    }
    st->method = cli_methods[config->method];
    st->clik = st->clik >= 0 ? st->clik : (long long)config->clik_order;
    if (isnan(st->rate)) {
        st->rate = (double)config->rate_hz;
    }
    set_given(st, config);
    rc = set_hybrid(st, config);
    if (rc == 0) {
        rc = choose_path(st, config);
    }
    if (rc == 0) {
        rc = check_path_period(st, config);
    }
    if (rc == 0) {
        rc = set_joint_limits_given(st, config);
    }
    return rc == 0 ? check_settings(config, &defaults) : rc;
}

int initial_pose(const settings *st, const robotfile *file, const lsvd_robot *robot, double q0[6])
{
    int i;
    if (st->q0 == NULL && st->robot_file != NULL) {
        robotfile_home(file, robot, q0); /* in rad and m, within the limits */
        return 0;
    }
    if (st->q0 != NULL) {
        if (parse_numbers(st->q0, q0, 6) != 0) {
            return cli_fail("--q0-deg needs six comma-separated numbers, got '%s'", st->q0);
        }
    } else {
        real_t home[6];
        /* the preset is known: lsvd_controller_config_init took it */
        (void)lsvd_robot_preset_home(st->robot, home);
        for (i = 0; i < 6; ++i) {
            q0[i] = (double)home[i];
        }
    }
    for (i = 0; i < 6; ++i) {
        if (!((robot->prismatic >> i) & 1u)) {
            q0[i] *= DEG;
        }
        if (q0[i] < (double)robot->q_min[i] || q0[i] > (double)robot->q_max[i]) {
            fprintf(stderr,
                    "lsvd-sim: --q0-deg: joint %d is outside its limits [%g, %g]\n(try lsvd-sim "
                    "--help)\n",
                    i + 1, (double)robot->q_min[i], (double)robot->q_max[i]);
            return SIM_EXIT_USAGE;
        }
    }
    return 0;
}
