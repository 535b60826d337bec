/*
 * main.c: lsvd-sim, the host-side simulator of a robot controller running next_path_point().
 *
 * Exit status: 0 the run completed (or the SYNC source ended, or it was stopped by a signal),
 * 2 bad arguments, 3 deadline overrun (the run was aborted and the robot left stopped), 4 a
 * runtime error (a transport, the log file), 5 the loop stalled (a gap of more missed periods
 * than --stall-max). The last line of standard output is always one JSON object with the run's
 * summary, whatever the exit status after argument checking.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <float.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "bus.h"
#include "can_node.h"
#include "csvlog.h"
#include "cycles.h"
#include "lsvd/controller.h"
#include "lsvd/next_path_point.h"
#include "options.h"
#include "plant.h"
#include "scheduler.h"
#include "settings.h"
#include "summary.h"
#include "transports.h"
#include "socketcand.h"

#define EXIT_USAGE   2
#define EXIT_OVERRUN 3
#define EXIT_RUNTIME 4
#define EXIT_STALL   5
#define DEG          (3.14159265358979323846 / 180.0)

static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static const char *const METHODS[] = {
    "lsvd", "lsvd-elbow-restricted", "dlsi", "pinv", "wdls", "servo",
    "svf"};                                                       /* lsvd_ctrl_method order */
static const char *const CLOCKS[] = {"realtime", "fast", "sync"}; /* sim_clock_mode order */
static const char *const SCENARIOS[] = {"paper", "zebra", "stream", "line"};

static int index_of(const char *const *names, int n, const char *name)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (strcmp(names[i], name) == 0) {
            return i;
        }
    }
    return -1;
}

static void robot_list(char *out, size_t cap)
{
    int i;
    size_t len = 0;
    out[0] = '\0';
    for (i = 0; lsvd_robot_preset_name(i) != NULL && len < cap; ++i) {
        len += (size_t)snprintf(out + len, cap - len, "%s%s", i > 0 ? ", " : "",
                                lsvd_robot_preset_name(i));
    }
}

static void usage(FILE *out, const sim_option *opts, int n)
{
    char robots[128];
    robot_list(robots, sizeof robots);
    fprintf(out,
            "usage: lsvd-sim [options]\n"
            "\n"
            "Runs next_path_point() of the lsvd firmware in a fixed-rate loop against a simulated\n"
            "robot, times every call in CPU cycles and aborts on a deadline overrun, like the\n"
            "Zebra-0's run_user_path(). The last line of output is a JSON summary.\n"
            "robots: %s\n\n",
            robots);
    options_usage(out, opts, n);
    fprintf(out, "  -h, --help               this text\n"
                 "\n"
                 "exit status: 0 completed (or stopped by SIGINT/SIGTERM), 2 bad arguments,\n"
                 "3 deadline overrun (aborted, robot stopped), 4 runtime error (transport, log),\n"
                 "5 the loop stalled (more consecutive missed periods than --stall-max)\n");
}

static int fail_usage(const char *fmt, const char *arg)
{
    fprintf(stderr, "lsvd-sim: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\n(try lsvd-sim --help)\n");
    return EXIT_USAGE;
}

/* n comma-separated finite numbers: 0, or -1 */
static int parse_numbers(const char *text, double *out, int n)
{
    const char *p = text;
    int i;
    for (i = 0; i < n; ++i) {
        char *end = NULL;
        errno = 0;
        out[i] = strtod(p, &end);
        if (end == p || errno != 0 || !isfinite(out[i]) || (i < n - 1 && *end != ',') ||
            (i == n - 1 && *end != '\0')) {
            return -1;
        }
        p = end + 1;
    }
    return 0;
}

static int stdin_sync(void *ctx)
{
    int c;
    (void)ctx;
    while ((c = getchar()) != EOF) {
        if (c == '\n') {
            return 1;
        }
    }
    return 0;
}

static void set_if(real_t *field, double value, double scale)
{
    if (!isnan(value)) {
        *field = (real_t)(value * scale);
    }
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

/* The options that set the controller's settings, by the configuration's field name
 * (lsvd_setting_range.name), with the option's unit over the field's. */
static const struct {
    const char *field;
    const char *option;
    double per_unit; /* the option's value = the field's / per_unit */
} setting_options[] = {
    {"eps", "--eps", 1.0},
    {"gain", "--gain", 1.0},
    {"rate_hz", "--rate-hz", 1.0},
    {"step_max", "--step-max-deg", DEG},
    {"target_jump_max", "--target-jump-max", 1.0},
    {"target_turn_max", "--target-turn-max-deg", DEG},
    {"tool_speed_max", "--tool-speed-max", 1.0},
    {"tool_angular_speed_max", "--tool-angular-speed-max", 1.0},
    {"tool_accel_max", "--tool-accel-max", 1.0},
    {"tool_angular_accel_max", "--tool-angular-accel-max", 1.0},
    {"limit_tolerance", "--encoder-counts (its count, rad)", 1.0},
    {"wdls_lambda", "--wdls-lambda", 1.0},
    {"wdls_eps", "--wdls-eps", 1.0},
    {"svf_eps", "--svf-eps", 1.0},
    {"svf_lambda_max", "--svf-lambda-max", 1.0},
    {"servo_lower", "--servo-lower", 1.0},
    {"servo_hard_stop", "--servo-hard-stop", 1.0},
    {"servo_leaving", "--servo-leaving", 1.0},
    {"robot.qdot_max", "--joint-speed-max", 1.0},
    {"robot.qddot_max", "--joint-accel-max", 1.0},
    {"robot.qdddot_max", "--joint-jerk-max", 1.0},
    {"target_timeout_cycles", "--target-timeout", 1.0},
};

/* The firmware's one validation of the configuration (lsvd_controller_config_check), said in the
 * options' terms. 0, or EXIT_USAGE after saying what was wrong. */
static int check_settings(const lsvd_controller_config *config, const char *preset)
{
    lsvd_setting_range range;
    lsvd_controller_config envelope;
    int rc;
    /* the robot's own envelope: its joints' speed, acceleration and jerk limits; every other
     * limit within its range only (0 in the envelope: no bound beyond the range) */
    (void)lsvd_controller_config_init(&envelope, preset);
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
    for (k = 0; k < sizeof setting_options / sizeof setting_options[0]; ++k) {
        if (strcmp(setting_options[k].field, range.name) == 0) {
            option = setting_options[k].option;
            per_unit = setting_options[k].per_unit;
        }
    }
    if (range.joint >= 0) {
        snprintf(joint, sizeof joint, " (joint %d)", range.joint + 1);
    }
    if (rc == LSVD_ERR_SETTING_ORDER) {
        fprintf(stderr, "lsvd-sim: --servo-hard-stop must be above --servo-lower (%g)\n",
                (double)range.low);
    } else {
        fprintf(stderr, "lsvd-sim: %s%s %g is outside the controller's range %s%g, %g] (%s)\n",
                option, joint, (double)range.value / per_unit, range.low_open ? "(" : "[",
                (double)range.low / per_unit, (double)range.high / per_unit, lsvd_error_text(rc));
    }
    fprintf(stderr, "(try lsvd-sim --help)\n");
    return EXIT_USAGE;
}

/* The controller's configuration from the command line: the preset's defaults, then what was
 * given. 0, or EXIT_USAGE after saying what was wrong. */
static int configure(settings *st, int method, lsvd_controller_config *config)
{
    if (lsvd_controller_config_init(config, st->robot) != LSVD_OK) {
        char robots[128];
        robot_list(robots, sizeof robots);
        fprintf(stderr, "lsvd-sim: unknown --robot '%s' (%s)\n(try lsvd-sim --help)\n", st->robot,
                robots);
        return EXIT_USAGE;
    }
    if (st->scenario == NULL) {
        st->scenario =
            st->n_can > 0 ? "stream" : (strcmp(st->robot, "zebra0") == 0 ? "zebra" : "paper");
    }
    switch (index_of(SCENARIOS, 4, st->scenario)) {
    case 0:
        lsvd_path_paper(&config->path);
        break;
    case 1:
        lsvd_path_zebra(&config->path);
        break;
    case 2:
        config->source = LSVD_TARGET_STREAM;
        break;
    case 3: {
        double v[3];
        int k;
        if (st->path_velocity == NULL || parse_numbers(st->path_velocity, v, 3) != 0) {
            return fail_usage("--scenario line needs --path-velocity VX,VY,VZ (m/s), got '%s'",
                              st->path_velocity != NULL ? st->path_velocity : "nothing");
        }
        for (k = 0; k < 3; ++k) {
            config->path.velocity[k] = (real_t)v[k];
        }
        config->path.omega = (real_t)st->path_omega;
        config->path.from_rest = st->path_from_rest != 0;
        break;
    }
    default:
        return fail_usage("unknown --scenario '%s' (paper, zebra, stream, line)", st->scenario);
    }
    if (st->path_velocity != NULL && index_of(SCENARIOS, 4, st->scenario) != 3) {
        return fail_usage("--path-velocity is for --scenario line, not '%s'", st->scenario);
    }
    config->wdls_lambda = (real_t)st->wdls_lambda;
    config->wdls_eps = (real_t)st->wdls_eps;
    config->svf_eps = (real_t)st->svf_eps;
    config->svf_lambda_max = (real_t)st->svf_lambda_max;
    config->servo_lower = (real_t)st->servo_lower;
    config->servo_hard_stop = (real_t)st->servo_hard_stop;
    config->servo_leaving = (real_t)st->servo_leaving;
    config->method = (lsvd_ctrl_method)method;
    config->eps = (real_t)st->eps;
    config->gain = (real_t)st->gain;
    config->rate_hz = (real_t)st->rate;
    if (config->source == LSVD_TARGET_PATH) {
        /* the controller's bounds on the path's period (controller.h), by its own formula, said
         * in the options' terms */
        const double period =
            (double)lsvd_path_period(&config->path, LSVD_R(1.0) / config->rate_hz);
        if (!(period >= 2.0 && period <= (double)LSVD_PATH_PERIOD_MAX)) {
            char why[240];
            snprintf(why, sizeof why,
                     "the path's omega %g rad/s at --rate-hz %g gives a period of %.8g samples; it "
                     "must be 2 to %.0f samples (omega from %.3g to %.4g rad/s)",
                     (double)config->path.omega, st->rate, period, (double)LSVD_PATH_PERIOD_MAX,
                     6.283185307179586 * st->rate / (double)LSVD_PATH_PERIOD_MAX,
                     3.141592653589793 * st->rate);
            return fail_usage("%s", why);
        }
    }
    config->target_timeout_cycles = (uint32_t)st->target_timeout;
    set_if(&config->step_max, st->step_deg, DEG);
    set_if(&config->target_jump_max, st->target_jump, 1.0);
    set_if(&config->target_turn_max, st->target_turn_deg, DEG);
    set_if(&config->tool_speed_max, st->tool_speed, 1.0);
    set_if(&config->tool_angular_speed_max, st->tool_angular_speed, 1.0);
    /* a_max = K v_max / 2 unless given (controller.h) */
    config->tool_accel_max = (real_t)(0.5 * st->gain * (double)config->tool_speed_max);
    config->tool_angular_accel_max =
        (real_t)(0.5 * st->gain * (double)config->tool_angular_speed_max);
    set_if(&config->tool_accel_max, st->tool_accel, 1.0);
    set_if(&config->tool_angular_accel_max, st->tool_angular_accel, 1.0);
    if (set_joint_limits(st->joint_speed, "--joint-speed-max", config->robot.qdot_max) != 0 ||
        set_joint_limits(st->joint_accel, "--joint-accel-max", config->robot.qddot_max) != 0) {
        return EXIT_USAGE;
    }
    if (st->joint_accel != NULL && st->joint_jerk == NULL) {
        /* the jerk limits follow the acceleration limits given, as the firmware's default */
        int i;
        for (i = 0; i < 6; ++i) {
            config->robot.qdddot_max[i] = config->robot.qddot_max[i] / LSVD_JOINT_JERK_TIME;
        }
    }
    if (set_joint_limits(st->joint_jerk, "--joint-jerk-max", config->robot.qdddot_max) != 0) {
        return EXIT_USAGE;
    }
    if (st->encoder_counts > 0.0) {
        /* a quantised reading may sit up to a count outside a limit the joint is within */
        const double quantum = 2.0 * 3.14159265358979323846 / st->encoder_counts;
        config->limit_tolerance =
            (real_t)(quantum > (double)config->limit_tolerance ? quantum
                                                               : (double)config->limit_tolerance);
    }
    return 0;
}

/* Where the robot starts, in radians (metres for a prismatic joint): --q0-deg or the preset's
 * home pose, inside the joint limits. 0, or EXIT_USAGE after saying what was wrong. */
static int initial_pose(const settings *st, const lsvd_robot *robot, double q0[6])
{
    int i;
    if (st->q0 != NULL) {
        if (parse_numbers(st->q0, q0, 6) != 0) {
            return fail_usage("--q0-deg needs six comma-separated numbers, got '%s'", st->q0);
        }
    } else {
        real_t home[6];
        (void)lsvd_robot_preset_home(st->robot,
                                     home); /* the preset is known: config_init took it */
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
            return EXIT_USAGE;
        }
    }

    return 0;
}

int main(int argc, char **argv)
{
    static settings st;
    static lsvd_controller ctrl;
    static sim_bus bus;
    static can_node node;
    static sim_result res;
    char errbuf[320] = "";
    const char *error = NULL;
    lsvd_controller_config config;
    sim_schedule sched;
    sim_plant plant;
    csvlog log;
    double q0[6];
    int method;
    int mode;
    int status;
    int rc;
    struct sigaction sa;
    const sim_option opts[] = {
        {"robot and controller", "robot", "NAME", OPT_STRING, &st.robot, 0, 0, false,
         "the robot preset (irb2000)"},
        {NULL, "method", "NAME", OPT_STRING, &st.method, 0, 0, false,
         "lsvd (default), lsvd-elbow-restricted, dlsi, pinv, wdls\n(damped least squares), "
         "servo (pseudo-inverse scaled by the\ncondition number, MoveIt Servo's singularity "
         "handling),\nsvf (singular-value filtering: sigma_min alone damped)"},
        {NULL, "wdls-lambda", "L", OPT_NUMBER, &st.wdls_lambda, -FLT_MAX, FLT_MAX, false,
         "wdls: the damping factor lambda (0.04); with --wdls-eps,\nthe largest one"},
        {NULL, "wdls-eps", "E", OPT_NUMBER, &st.wdls_eps, -FLT_MAX, FLT_MAX, false,
         "wdls: 0 (default) damps every singular value by lambda;\nE > 0, KDL's "
         "ChainIkSolverVel_wdls: those below E by\nlambda sqrt(1 - (sigma_min/E)^2), the "
         "others exact"},
        {NULL, "svf-eps", "E", OPT_NUMBER, &st.svf_eps, -FLT_MAX, FLT_MAX, false,
         "svf: damp sigma_min when below E (0.04)"},
        {NULL, "svf-lambda-max", "L", OPT_NUMBER, &st.svf_lambda_max, -FLT_MAX, FLT_MAX, false,
         "svf: the damping at sigma_min = 0; lambda^2 =\n(1 - (sigma_min/E)^2) L^2 (0.04)"},
        {NULL, "servo-lower", "K", OPT_NUMBER, &st.servo_lower, -FLT_MAX, FLT_MAX, false,
         "servo: condition number where scaling starts (17)"},
        {NULL, "servo-hard-stop", "K", OPT_NUMBER, &st.servo_hard_stop, -FLT_MAX, FLT_MAX, false,
         "servo: condition number where it halts (30)"},
        {NULL, "servo-leaving", "M", OPT_NUMBER, &st.servo_leaving, -FLT_MAX, FLT_MAX, false,
         "servo: the leaving ramp's length over the approaching one (2)"},
        {NULL, "scenario", "NAME", OPT_STRING, &st.scenario, 0, 0, false,
         "paper (default; zebra for zebra0; stream with --can): the\n"
         "paper's Section 3 path; zebra: the Zebra-0 path; line: the\n"
         "line of --path-velocity and --path-omega; stream: targets\n"
         "from the CAN link (without one the robot holds)"},
        {NULL, "path-velocity", "VX,VY,VZ", OPT_STRING, &st.path_velocity, 0, 0, false,
         "line: p(t) = p0 + v sin(omega t) / omega, v in m/s, orientation\nheld (the paper's "
         "path is 0.05,0.2,0.2 with omega pi/2)"},
        {NULL, "path-omega", "W", OPT_NUMBER, &st.path_omega, 0, 1e3, true,
         "line: omega, rad/s (1.5707963: out and back in 2 s); up to\npi --rate-hz, "
         "a period of two samples"},
        {NULL, "path-from-rest", NULL, OPT_FLAG, &st.path_from_rest, 0, 0, false,
         "line: start at rest, p0 + v (1 - cos(omega t)) / omega"},
        {NULL, "target-timeout", "N", OPT_COUNT, &st.target_timeout, 0, 1e9, false,
         "stream: stop under control after N cycles without a new\ntarget (3; at most 0.1 s of "
         "cycles)"},
        {NULL, "target-jump-max", "M", OPT_NUMBER, &st.target_jump, -FLT_MAX, FLT_MAX, false,
         "stream: refuse a target more than M metres from the\nmeasured tool (0.05; 0: off)"},
        {NULL, "target-turn-max-deg", "D", OPT_NUMBER, &st.target_turn_deg, -FLT_MAX, FLT_MAX,
         false,
         "stream: refuse a target turned more than D degrees from\nthe measured tool (28.6; 0: "
         "off)"},
        {NULL, "tool-speed-max", "V", OPT_NUMBER, &st.tool_speed, -FLT_MAX, FLT_MAX, false,
         "largest commanded tool speed, m/s (1; zebra0 0.25; 0: off)"},
        {NULL, "tool-angular-speed-max", "W", OPT_NUMBER, &st.tool_angular_speed, -FLT_MAX, FLT_MAX,
         false, "largest commanded tool angular speed, rad/s (3; 0: off)"},
        {NULL, "tool-accel-max", "A", OPT_NUMBER, &st.tool_accel, -FLT_MAX, FLT_MAX, false,
         "largest change of the commanded tool velocity, m/s^2\n(K v_max / 2; 0: off)"},
        {NULL, "tool-angular-accel-max", "A", OPT_NUMBER, &st.tool_angular_accel, -FLT_MAX, FLT_MAX,
         false, "the same for the angular velocity, rad/s^2 (K w_max / 2)"},
        {NULL, "eps", "E", OPT_NUMBER, &st.eps, -FLT_MAX, FLT_MAX, false,
         "singular-region bound (0.04)"},
        {NULL, "gain", "K", OPT_NUMBER, &st.gain, -FLT_MAX, FLT_MAX, false,
         "feedback gain, K = k I (20)"},
        {NULL, "joint-speed-max", "V[,V2..V6]", OPT_STRING, &st.joint_speed, 0, 0, false,
         "joint speed limits, rad/s (m/s): one for all or six, at most\nthe preset's (its "
         "default; the ranges of every setting are\nthe firmware's, lsvd_controller_config_check)"},
        {NULL, "joint-accel-max", "A[,A2..A6]", OPT_STRING, &st.joint_accel, 0, 0, false,
         "joint acceleration limits, rad/s^2 (m/s^2): one or six, at\nmost the preset's (its "
         "default: its speed limits over 0.1 s)"},
        {NULL, "joint-jerk-max", "J[,J2..J6]", OPT_STRING, &st.joint_jerk, 0, 0, false,
         "joint jerk limits, rad/s^3 (m/s^3): one or six, at most the\npreset's (its default: "
         "the acceleration limits over 0.01 s)"},
        {NULL, "step-max-deg", "D", OPT_NUMBER, &st.step_deg, -FLT_MAX, FLT_MAX, false,
         "per-step joint limit in degrees (1 for zebra0, else off)"},
        {NULL, "q0-deg", "A,B,C,D,E,F", OPT_STRING, &st.q0, 0, 0, false,
         "initial joint angles in degrees (metres for a prismatic\njoint); default: the "
         "paper's (0,120,-60,0,0,0) for the\nskeletons, a regular pose for the others"},
        {"CAN (CANopen node, firmware/lsvd.dbc)", "can", "TRANSPORT", OPT_LIST, st.can, 0,
         BUS_MAX_TRANSPORTS, false,
         "socketcand:HOST:PORT[:BUS] serves socketcand on HOST:PORT\n(PORT 0: any free port, "
         "printed on stderr) for python-can's\nsocketcand interface; BUS is the bus name "
         "(vcan0).\nsocketcan:IFNAME: a SocketCAN interface (vcan0, can0).\nGiven twice: "
         "both transports serve the same bus"},
        {NULL, "node-id", "N", OPT_COUNT, &st.node_id, 1, 127, false, "CANopen node id (1)"},
        {NULL, "heartbeat-ms", "MS", OPT_COUNT, &st.heartbeat_ms, 0, 65535, false,
         "heartbeat period, the power-on value of 0x1017 (100; 0: none)"},
        {NULL, "max-clients", "N", OPT_COUNT, &st.max_clients, 1, SOCKETCAND_MAX_CLIENTS, false,
         "socketcand clients at most (8; more are refused)"},
        {NULL, "client-rate", "F", OPT_NUMBER, &st.client_rate, 0, 1e6, true,
         "frames per second one socketcand client may send\n(10000; a faster one is slowed "
         "down)"},
        {NULL, "sync-timeout", "S", OPT_NUMBER, &st.sync_timeout, 0, 1e6, false,
         "sync mode: end after S seconds without a SYNC (0: never)"},
        {"loop", "clock", "MODE", OPT_STRING, &st.clock, 0, 0, false,
         "fast (default), realtime, sync (one cycle per SYNC: a CAN\nSYNC with --can, else a "
         "line on stdin)"},
        {NULL, "duration", "SECONDS", OPT_NUMBER, &st.duration, 0, 1e9, false,
         "simulated time (8; 0: until SIGINT/SIGTERM)"},
        {NULL, "rate-hz", "HZ", OPT_NUMBER, &st.rate, 0, 1e5, true, "sampling rate (140)"},
        {NULL, "deadline-us", "US", OPT_NUMBER, &st.deadline, 0, 1e6, true,
         "deadline per call (1500)"},
        {NULL, "stall-max", "N", OPT_COUNT, &st.stall_max, 0, 1e6, false,
         "realtime: a gap of more than N missed periods is a stall:\nEMCY 0x6110, counted, "
         "exit status 5 at the end (70, 0.5 s; 0: off)"},
        {NULL, "inject-overrun-at", "N", OPT_COUNT, &st.inject, -1, 1e15, false,
         "make call N (0-based) overrun the deadline for real"},
        {NULL, "inject-preemption-at", "N", OPT_COUNT, &st.inject_preempt, -1, 1e15, false,
         "make call N sleep past the deadline (wall time only)"},
        {NULL, "post-abort-cycles", "N", OPT_COUNT, &st.post_abort, 0, 1e7, false,
         "after an abort, log N more plant cycles (robot stopped)"},
        {NULL, "deadline-clock", "C", OPT_STRING, &st.deadline_clock, 0, 0, false,
         "replay (default): a call over the deadline is replayed from\nthe controller's state "
         "before it; if a replay meets the\ndeadline the host preempted the first (counted as\n"
         "preempted_calls), else the run aborts; wall: abort at once"},
        {NULL, "rt-priority", "P", OPT_NUMBER, &st.rt_priority, 0, 99, false,
         "lock memory and run SCHED_FIFO at priority P (needs the\nprivilege; a warning if "
         "refused)"},
        {"plant", "servo-tau", "SECONDS", OPT_NUMBER, &st.servo_tau, 0, 100, false,
         "first-order servo lag (0: joints follow exactly)"},
        {NULL, "encoder-counts", "N", OPT_NUMBER, &st.encoder_counts, 0, 1e9, false,
         "encoder counts per revolution (0: exact); the joint-limit\ntolerance becomes one "
         "count"},
        {NULL, "contact-z", "Z", OPT_NUMBER, &st.contact_z, -100, 100, false,
         "spring contact plane at height Z (m), off by default"},
        {NULL, "contact-k", "K", OPT_NUMBER, &st.contact_k, 0, 1e9, false,
         "contact stiffness, N/m (10000)"},
        {"output", "log", "FILE.csv", OPT_STRING, &st.log, 0, 0, false, "per-cycle CSV log"},
        {NULL, "progress", NULL, OPT_FLAG, &st.progress, 0, 0, false,
         "a progress line on stderr (default when stderr is a tty)"},
        {NULL, "quiet", NULL, OPT_FLAG, &st.quiet, 0, 0, false, "only the JSON line"},
    };
    const int n_opts = (int)(sizeof opts / sizeof opts[0]);

    st.robot = "irb2000";
    st.method = "lsvd";
    st.clock = "fast";
    st.deadline_clock = "replay";
    st.duration = 8.0;
    st.rate = 140.0;
    st.deadline = 1500.0;
    st.eps = 0.04;
    st.gain = 20.0;
    st.step_deg = NAN;
    st.contact_z = NAN;
    st.contact_k = 10000.0;
    st.heartbeat_ms = 100;
    st.target_jump = NAN;
    st.target_turn_deg = NAN;
    st.tool_speed = NAN;
    st.tool_angular_speed = NAN;
    st.tool_accel = NAN;
    st.tool_angular_accel = NAN;
    st.client_rate = SOCKETCAND_CLIENT_RATE;
    st.wdls_lambda = 0.04;
    st.wdls_eps = 0.0;
    st.svf_eps = 0.04;
    st.svf_lambda_max = 0.04;
    st.servo_lower = 17.0;
    st.servo_hard_stop = 30.0;
    st.servo_leaving = 2.0;
    st.path_omega = 1.5707963267948966;
    st.inject = -1;
    st.inject_preempt = -1;
    st.node_id = 1;
    st.max_clients = 8;
    st.target_timeout = 3;
    st.stall_max = 70;
    st.progress = -1;

    rc = options_parse("lsvd-sim", opts, n_opts, argc, argv);
    if (rc == 1) {
        usage(stdout, opts, n_opts);
        return 0;
    }
    if (rc != 0) {
        return EXIT_USAGE;
    }
    if (st.quiet) {
        st.progress = 0;
    } else if (st.progress != 1) {
        st.progress = isatty(STDERR_FILENO);
    }
    method = index_of(METHODS, LSVD_CTRL_METHOD_COUNT, st.method);
    if (method < 0) {
        return fail_usage("unknown --method '%s' (lsvd, lsvd-elbow-restricted, dlsi, pinv, wdls, "
                          "servo, svf)",
                          st.method);
    }
    mode = index_of(CLOCKS, 3, st.clock);
    if (mode < 0) {
        return fail_usage("unknown --clock '%s' (fast, realtime, sync)", st.clock);
    }
    if (index_of((const char *const[]){"replay", "wall"}, 2, st.deadline_clock) < 0) {
        return fail_usage("unknown --deadline-clock '%s' (replay, wall)", st.deadline_clock);
    }
    while (st.n_can < BUS_MAX_TRANSPORTS && st.can[st.n_can] != NULL) {
        ++st.n_can;
    }
    rc = configure(&st, method, &config);
    if (rc != 0) {
        return rc;
    }
    rc = check_settings(&config, st.robot);
    if (rc != 0) {
        return rc;
    }
    if (lsvd_controller_init(&ctrl, &config) != 0) {
        return fail_usage("%s", "the controller refused the configuration");
    }
    lsvd_controller_bind(&ctrl);
    rc = initial_pose(&st, &config.robot, q0);
    if (rc != 0) {
        return rc;
    }

    memset(&sched, 0, sizeof sched);
    sched.mode = (sim_clock_mode)mode;
    if (sched.mode == SIM_CLOCK_SYNC) {
        sched.sync_wait = stdin_sync; /* replaced by the CAN SYNC below with --can */
    }
    sched.rate_hz = st.rate;
    sched.deadline_us = st.deadline;
    sched.cycles = st.duration > 0.0 ? (uint64_t)llround(st.duration * st.rate) : UINT64_MAX;
    sched.stop = &stop_requested;
    sched.wall_deadline = strcmp(st.deadline_clock, "wall") == 0;
    sched.inject_overrun_at = st.inject;
    sched.inject_preemption_at = st.inject_preempt;
    sched.post_abort_cycles = (uint32_t)st.post_abort;
    sched.progress = st.progress != 0;
    sched.stall_periods_max = (uint32_t)st.stall_max;

    /* the CAN link: every transport is opened before anything runs */
    bus_init(&bus);
    rc = transports_open(&st, &bus, errbuf, sizeof errbuf);
    if (rc != TRANSPORTS_OK) {
        bus_close(&bus);
        if (rc == TRANSPORTS_USAGE) {
            return fail_usage("%s", errbuf);
        }
        fprintf(stderr, "lsvd-sim: %s\n", errbuf);
        return EXIT_RUNTIME;
    }

    if (st.rt_priority > 0.0) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = (int)st.rt_priority;
        if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0 ||
            sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
            fprintf(stderr,
                    "lsvd-sim: warning: --rt-priority refused (%s); running as a normal process\n",
                    strerror(errno));
        }
    }
    /* persistent handlers: a second SIGTERM still ends the run with its summary */
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sa.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &sa, NULL);

    plant_init(&plant, &config.robot, q0);
    plant.tau = st.servo_tau;
    plant.quantum =
        st.encoder_counts > 0.0 ? 2.0 * 3.14159265358979323846 / st.encoder_counts : 0.0;
    if (!isnan(st.contact_z)) {
        plant.contact = true;
        plant.contact_z = st.contact_z;
        plant.contact_k = st.contact_k;
    }
    if (st.log != NULL) {
        if (!csvlog_open(&log, st.log)) {
            fprintf(stderr, "lsvd-sim: cannot write the log '%s': %s\n", st.log, strerror(errno));
            return EXIT_RUNTIME;
        }
        sched.log = &log;
    }
    if (st.n_can > 0) {
        lsvd_node_identity identity;
        lsvd_node_identity_init(&identity);
        identity.hardware_version = "lsvd-sim (host simulator)";
        identity.heartbeat_ms = (uint16_t)st.heartbeat_ms;
        (void)can_node_init(&node, &bus, &ctrl, (uint8_t)st.node_id, &identity);
        node.stop = &stop_requested;
        node.sync_timeout_s = st.sync_timeout;
        sched.before_call = can_node_before_call;
        sched.after_call = can_node_after_call;
        sched.on_stall = can_node_stall;
        sched.hook_ctx = &node;
        if (sched.mode == SIM_CLOCK_SYNC) {
            sched.sync_wait = can_node_sync_wait;
            sched.sync_ctx = &node;
            node.sync_mode = true;
        }
    }

    sim_run(&sched, &ctrl, &plant, &res);
    if (st.n_can > 0) {
        /* let the clients read the last frames (an abort's EMCY) before the bus goes away */
        const double until = monotonic_seconds() + (res.aborted ? 0.5 : 0.05);
        while (monotonic_seconds() < until) {
            can_node_idle(&node, 10);
        }
    }
    status = res.aborted ? EXIT_OVERRUN : (res.stalls > 0 ? EXIT_STALL : 0);
    if (st.log != NULL && !csvlog_close(&log)) {
        snprintf(errbuf, sizeof errbuf, "writing the log '%s' failed: %s", st.log,
                 strerror(log.error != 0 ? log.error : EIO));
        error = errbuf;
        fprintf(stderr, "lsvd-sim: %s\n", errbuf);
        status = status != 0 ? status : EXIT_RUNTIME;
    }
    if (!st.quiet) {
        summary_text(&st, &sched, &res);
    }
    summary_json(&st, &sched, &res, &bus, &node, error, status);
    bus_close(&bus);
    return status;
}
