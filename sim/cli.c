/* cli.c: see cli.h. */
#include "cli.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "contact.h"
#include "ftsensor.h"
#include "lsvd/node.h"
#include "lsvd/path.h"
#include "lsvd/robot.h"
#include "options.h"
#include "socketcand.h"

#define PI  3.14159265358979323846
#define DEG (PI / 180.0)

const char *const cli_methods[LSVD_CTRL_METHOD_COUNT] = {
    "lsvd", "lsvd-elbow-restricted", "dlsi", "pinv", "wdls", "servo", "svf"};
const char *const cli_clocks[3] = {"realtime", "fast", "sync"};
const char *const cli_scenarios[4] = {"paper", "zebra", "stream", "line"};
const char *const cli_deadline_clocks[2] = {"replay", "wall"};

/* The simulator's own defaults; what is not set here is the firmware's (settings.h). */
static const settings sim_defaults = {
    .robot = NULL, /* SIM_ROBOT_DEFAULT unless --robot-file (configure) */
    .clock = "fast",
    .deadline_clock = "replay",
    .duration = 8.0,
    .rate = NAN,
    .deadline = 1500.0,
    .eps = NAN,
    .gain = NAN,
    .step_deg = NAN,
    .contact_z = NAN,
    .contact_k = 10000.0,
    .tool_mass = NAN,
    .ft_seed = -1,
    .target_jump = NAN,
    .target_turn_deg = NAN,
    .tool_speed = NAN,
    .tool_angular_speed = NAN,
    .tool_accel = NAN,
    .tool_angular_accel = NAN,
    .client_rate = SOCKETCAND_CLIENT_RATE,
    .wdls_lambda = NAN,
    .servo_lower = NAN,
    .servo_hard_stop = NAN,
    .servo_leaving = NAN,
    .path_omega = NAN,
    .wdls_eps = NAN,
    .svf_eps = NAN,
    .svf_lambda_max = NAN,
    .kp = NAN,
    .kd = NAN,
    .force_max = NAN,
    .torque_max = NAN,
    .force_rate_max = NAN,
    .force_filter_hz = NAN,
    .force_gain = NAN,
    .force_stiffness_max = NAN,
    .approach_speed = NAN,
    .contact_force = NAN,
    .release_force = NAN,
    .release_cycles = -1,
    .clik = -1,
    .inject = -1,
    .inject_preempt = -1,
    .node_id = 1,
    .max_clients = 8,
    .target_timeout = -1,
    .stall_max = 70,
    .heartbeat_ms = -1,
    .progress = -1,
};

/* The defaults the usage text states (sim_option.shows), each formatted by default_texts(). */
enum {
    D_NONE,
    D_ROBOT,
    D_FILE_ROBOT_DEFAULTS,
    D_METHOD,
    D_WDLS_LAMBDA,
    D_WDLS_EPS,
    D_SVF_EPS,
    D_SVF_LAMBDA_MAX,
    D_SERVO_LOWER,
    D_SERVO_HARD_STOP,
    D_SERVO_LEAVING,
    D_PAPER_VELOCITY,
    D_PAPER_OMEGA,
    D_PI_OVER_OMEGA,
    D_TARGET_TIMEOUT,
    D_TARGET_JUMP,
    D_TARGET_TURN_DEG,
    D_TOOL_SPEED,
    D_ZEBRA_TOOL_SPEED,
    D_TOOL_ANGULAR_SPEED,
    D_EPS,
    D_GAIN,
    D_ACCEL_TIME,
    D_JERK_TIME,
    D_STEP_DEG,
    D_ZEBRA_STEP_DEG,
    D_HOME_DEG,
    D_NODE_ID,
    D_HEARTBEAT,
    D_MAX_CLIENTS,
    D_CLIENT_RATE,
    D_CLOCK,
    D_DURATION,
    D_RATE,
    D_DEADLINE,
    D_STALL_MAX,
    D_STALL_SECONDS,
    D_DEADLINE_CLOCK,
    D_CONTACT_K,
    D_CONTACT_MAX,
    D_CONTACT_DEFAULTS,
    D_FT_NOISE,
    D_FT_BIAS,
    D_TOOL_MASS,
    D_TOOL_COM,
    D_FT_TOOL_POINT,
    D_FT_RANGE,
    D_FT_SEED,
    D_FT_STEP,
    D_GRAVITY,
    D_FORCE_GAIN,
    D_APPROACH_SPEED,
    D_CONTACT_FORCE,
    D_RELEASE_FORCE,
    D_RELEASE_CYCLES,
    D_COUNT
};

#define TEXT_LEN 96 /* room for six numbers */

#define AT(field)   offsetof(settings, field)
#define SHOW(a)     {a, D_NONE}
#define SHOWS(a, b) {a, b}
#define PLAIN       {D_NONE, D_NONE}
#define ANY         -FLT_MAX, FLT_MAX, false /* a controller setting: the firmware checks its range */
#define NO_RANGE    0, 0, false

static const sim_option options[] = {
    {"robot and controller", "robot", "NAME", OPT_STRING, AT(robot), NO_RANGE, SHOW(D_ROBOT),
     "the robot preset (%s)"},
    {NULL, "robot-file", "FILE.json", OPT_STRING, AT(robot_file), NO_RANGE,
     SHOW(D_FILE_ROBOT_DEFAULTS),
     "instead of --robot, the robot of a robot file (lsvd robot\n"
     "JSON, version 1; docs/simulator.md): its geometry, limits and\n"
     "name, with the defaults of a robot that is not a preset\n"
     "(%s's); a file it refuses: one line, exit status 2"},
    {NULL, "method", "NAME", OPT_STRING, AT(method), NO_RANGE, SHOW(D_METHOD),
     "the inverse (%s): lsvd, lsvd-elbow-restricted, dlsi, pinv,\nwdls (damped least squares), "
     "servo (pseudo-inverse scaled by\nthe condition number, MoveIt Servo's singularity "
     "handling),\nsvf (singular-value filtering: sigma_min alone damped)"},
    {NULL, "wdls-lambda", "L", OPT_NUMBER, AT(wdls_lambda), ANY, SHOW(D_WDLS_LAMBDA),
     "wdls: the damping factor lambda (%s); with --wdls-eps,\nthe largest one"},
    {NULL, "wdls-eps", "E", OPT_NUMBER, AT(wdls_eps), ANY, SHOW(D_WDLS_EPS),
     "wdls: %s (default) damps every singular value by lambda;\nE > 0, KDL's "
     "ChainIkSolverVel_wdls: those below E by\nlambda sqrt(1 - (sigma_min/E)^2), the "
     "others exact"},
    {NULL, "svf-eps", "E", OPT_NUMBER, AT(svf_eps), ANY, SHOW(D_SVF_EPS),
     "svf: damp sigma_min when below E (%s)"},
    {NULL, "svf-lambda-max", "L", OPT_NUMBER, AT(svf_lambda_max), ANY, SHOW(D_SVF_LAMBDA_MAX),
     "svf: the damping at sigma_min = 0; lambda^2 =\n(1 - (sigma_min/E)^2) L^2 (%s)"},
    {NULL, "servo-lower", "K", OPT_NUMBER, AT(servo_lower), ANY, SHOW(D_SERVO_LOWER),
     "servo: condition number where scaling starts (%s)"},
    {NULL, "servo-hard-stop", "K", OPT_NUMBER, AT(servo_hard_stop), ANY, SHOW(D_SERVO_HARD_STOP),
     "servo: condition number where it halts (%s)"},
    {NULL, "servo-leaving", "M", OPT_NUMBER, AT(servo_leaving), ANY, SHOW(D_SERVO_LEAVING),
     "servo: the leaving ramp's length over the approaching one (%s)"},
    {NULL, "scenario", "NAME", OPT_STRING, AT(scenario), NO_RANGE, PLAIN,
     "paper (default; zebra for zebra0; stream with --can): the\n"
     "paper's Section 3 path; zebra: the Zebra-0 path; line: the\n"
     "line of --path-velocity and --path-omega; stream: targets\n"
     "from the CAN link (without one the robot holds)"},
    {NULL, "path-velocity", "VX,VY,VZ", OPT_STRING, AT(path_velocity), NO_RANGE,
     SHOWS(D_PAPER_VELOCITY, D_PI_OVER_OMEGA),
     "line: p(t) = p0 + v sin(omega t) / omega, v in m/s, orientation\nheld (the paper's "
     "path is %s with omega pi/%s)"},
    {NULL, "path-omega", "W", OPT_NUMBER, AT(path_omega), 0, 1e3, true,
     SHOWS(D_PAPER_OMEGA, D_PI_OVER_OMEGA),
     "line: omega, rad/s (%s: out and back in %s s); up to\npi --rate-hz, a period of two "
     "samples"},
    {NULL, "path-from-rest", NULL, OPT_FLAG, AT(path_from_rest), NO_RANGE, PLAIN,
     "line: start at rest, p0 + v (1 - cos(omega t)) / omega"},
    {NULL, "target-timeout", "N", OPT_COUNT, AT(target_timeout), 0, 1e9, false,
     SHOW(D_TARGET_TIMEOUT),
     "stream: stop under control after N cycles without a new\ntarget (%s; at most 0.1 s of "
     "cycles)"},
    {NULL, "target-jump-max", "M", OPT_NUMBER, AT(target_jump), ANY, SHOW(D_TARGET_JUMP),
     "stream: refuse a target more than M metres from the\nmeasured tool (%s; 0: off)"},
    {NULL, "target-turn-max-deg", "D", OPT_NUMBER, AT(target_turn_deg), ANY,
     SHOW(D_TARGET_TURN_DEG),
     "stream: refuse a target turned more than D degrees from\nthe measured tool (%s; 0: off)"},
    {NULL, "tool-speed-max", "V", OPT_NUMBER, AT(tool_speed), ANY,
     SHOWS(D_TOOL_SPEED, D_ZEBRA_TOOL_SPEED),
     "largest commanded tool speed, m/s (%s; zebra0 %s; 0: off)"},
    {NULL, "tool-angular-speed-max", "W", OPT_NUMBER, AT(tool_angular_speed), ANY,
     SHOW(D_TOOL_ANGULAR_SPEED), "largest commanded tool angular speed, rad/s (%s; 0: off)"},
    {NULL, "tool-accel-max", "A", OPT_NUMBER, AT(tool_accel), ANY, PLAIN,
     "largest change of the commanded tool velocity, m/s^2\n(K v_max / 2; 0: off)"},
    {NULL, "tool-angular-accel-max", "A", OPT_NUMBER, AT(tool_angular_accel), ANY, PLAIN,
     "the same for the angular velocity, rad/s^2 (K w_max / 2)"},
    {NULL, "eps", "E", OPT_NUMBER, AT(eps), ANY, SHOW(D_EPS), "singular-region bound (%s)"},
    {NULL, "gain", "K", OPT_NUMBER, AT(gain), ANY, SHOW(D_GAIN), "feedback gain, K = k I (%s)"},
    {NULL, "clik", "N", OPT_COUNT, AT(clik), 1, 2, false, PLAIN,
     "the CLIK's order: 1, xdot = xdot_d + K e (the default); 2,\nthe second-order eq. (19), "
     "qddot = J^+ (xddot_d - Jdot qdot +\nK_D edot + K_P e), within the same limits"},
    {NULL, "kp", "KP", OPT_NUMBER, AT(kp), ANY, PLAIN,
     "--clik 2: K_P = kp I, 1/s^2 (default: the error's two poles\nat exp(-K / rate), "
     "critically damped with the first order's\ndecay)"},
    {NULL, "kd", "KD", OPT_NUMBER, AT(kd), ANY, PLAIN,
     "--clik 2: K_D = kd I, 1/s (default: as --kp)"},
    {NULL, "force-max", "F", OPT_NUMBER, AT(force_max), ANY, PLAIN,
     "stop under control when the end-effector force (tool weight\nand tare removed) "
     "exceeds F N (0: off, the default)"},
    {NULL, "torque-max", "T", OPT_NUMBER, AT(torque_max), ANY, PLAIN,
     "the same for its torque, N m (0: off)"},
    {NULL, "force-rate-max", "R", OPT_NUMBER, AT(force_rate_max), ANY, PLAIN,
     "the same for the force's rate of change, N/s (0: off)"},
    {NULL, "force-filter-hz", "F", OPT_NUMBER, AT(force_filter_hz), ANY, PLAIN,
     "the first-order filter's cut-off on the force the hybrid\nlaw reads, Hz (0: none)"},
    {NULL, "force-axes", "AXES", OPT_STRING, AT(force_axes), NO_RANGE, PLAIN,
     "hybrid force/position control: the task frame's linear\naxes that are force-controlled, "
     "any of x, y, z (z: the\nthird); the others and the rotation follow the path (off by\n"
     "default)"},
    {NULL, "force-frame", "FRAME", OPT_STRING, AT(force_frame), NO_RANGE, PLAIN,
     "the task frame: tool (R6's axes, the default) or world"},
    {NULL, "force-setpoint", "FX,FY,FZ", OPT_STRING, AT(force_setpoint), NO_RANGE, PLAIN,
     "F_d along the task axes, N: the force the tool applies to\nthe surface (needed with "
     "--force-axes)"},
    {NULL, "force-stiffness-max", "K", OPT_NUMBER, AT(force_stiffness_max), ANY, PLAIN,
     "the stiffest surface the tool touches, N/m, for the\nstability bound K_f K / --rate-hz "
     "< 1 (needed)"},
    {NULL, "force-gain", "K_F", OPT_NUMBER, AT(force_gain), ANY, SHOW(D_FORCE_GAIN),
     "the admittance K_f, m/(N s): xdot_f = K_f (F_d - F) in\ncontact (default: %s of the "
     "bound, --rate-hz over\n--force-stiffness-max)"},
    {NULL, "approach-speed", "V", OPT_NUMBER, AT(approach_speed), ANY, SHOW(D_APPROACH_SPEED),
     "the speed toward the surface before contact, m/s (%s)"},
    {NULL, "contact-force", "F", OPT_NUMBER, AT(contact_force), ANY, SHOW(D_CONTACT_FORCE),
     "contact from |F| >= F N along the task axes (%s)"},
    {NULL, "release-force", "F", OPT_NUMBER, AT(release_force), ANY, SHOW(D_RELEASE_FORCE),
     "contact lost below F N (%s; below --contact-force) ..."},
    {NULL, "release-cycles", "N", OPT_COUNT, AT(release_cycles), 1, 1000, false,
     SHOW(D_RELEASE_CYCLES), "... for N samples in a row (%s)"},
    {NULL, "joint-speed-max", "V[,V2..V6]", OPT_STRING, AT(joint_speed), NO_RANGE, PLAIN,
     "joint speed limits, rad/s (m/s): one for all or six, at most\nthe robot's (its "
     "default; the ranges of every setting are\nthe firmware's, lsvd_controller_config_check)"},
    {NULL, "joint-accel-max", "A[,A2..A6]", OPT_STRING, AT(joint_accel), NO_RANGE,
     SHOW(D_ACCEL_TIME),
     "joint acceleration limits, rad/s^2 (m/s^2): one or six, at\nmost the robot's (its "
     "default: its speed limits over %s s)"},
    {NULL, "joint-jerk-max", "J[,J2..J6]", OPT_STRING, AT(joint_jerk), NO_RANGE, SHOW(D_JERK_TIME),
     "joint jerk limits, rad/s^3 (m/s^3): one or six, at most the\nrobot's (its default: "
     "the acceleration limits over %s s)"},
    {NULL, "step-max-deg", "D", OPT_NUMBER, AT(step_deg), ANY, SHOWS(D_ZEBRA_STEP_DEG, D_STEP_DEG),
     "per-step joint limit in degrees (%s for zebra0, else %s)"},
    {NULL, "q0-deg", "A,B,C,D,E,F", OPT_STRING, AT(q0), NO_RANGE, SHOW(D_HOME_DEG),
     "initial joint angles in degrees (metres for a prismatic\njoint); default: the "
     "paper's (%s) for the\nskeletons, a regular pose for the other presets; with\n"
     "--robot-file the file's \"home\" (rad, m), else per joint 0,\nor the middle of "
     "its limits when 0 is outside them"},
    {"CAN (CANopen node, firmware/lsvd.dbc)", "can", "TRANSPORT", OPT_LIST, AT(can), 0,
     BUS_MAX_TRANSPORTS, false, PLAIN,
     "socketcand:HOST:PORT[:BUS] serves socketcand on HOST:PORT\n(PORT 0: any free port, "
     "printed on stderr) for python-can's\nsocketcand interface; BUS is the bus name "
     "(vcan0).\nsocketcand-client:HOST:PORT[:BUS] joins the bus of a\nsocketcand server "
     "(lsvd-bus, another lsvd-sim) as a client.\nsocketcan:IFNAME: a SocketCAN interface "
     "(vcan0, can0).\nGiven twice: both transports serve the same bus"},
    {NULL, "node-id", "N", OPT_COUNT, AT(node_id), 1, 127, false, SHOW(D_NODE_ID),
     "CANopen node id (%s)"},
    {NULL, "heartbeat-ms", "MS", OPT_COUNT, AT(heartbeat_ms), 0, 65535, false, SHOW(D_HEARTBEAT),
     "heartbeat period, the power-on value of 0x1017 (%s; 0: none)"},
    {NULL, "nvm", "FILE", OPT_STRING, AT(nvm), NO_RANGE, PLAIN,
     "the node's non-volatile memory: its stored parameters\n(0x1010 \"save\", 0x1011 "
     "\"load\"), read at start (over the\ndefaults of the command line), written atomically "
     "on each\nstore (FILE.tmp, fsync, rename); without it a store is\nanswered 0x06060000"},
    {NULL, "max-clients", "N", OPT_COUNT, AT(max_clients), 1, SOCKETCAND_MAX_CLIENTS, false,
     SHOW(D_MAX_CLIENTS), "socketcand clients at most (%s; more are refused)"},
    {NULL, "client-rate", "F", OPT_NUMBER, AT(client_rate), 0, 1e6, true, SHOW(D_CLIENT_RATE),
     "frames per second one socketcand client may send\n(%s; a faster one is slowed down)"},
    {NULL, "sync-timeout", "S", OPT_NUMBER, AT(sync_timeout), 0, 1e6, false, PLAIN,
     "sync mode: end after S seconds without a SYNC (0: never)"},
    {"loop", "clock", "MODE", OPT_STRING, AT(clock), NO_RANGE, SHOW(D_CLOCK),
     "the loop's clock (%s): fast, realtime, sync (one cycle per\nSYNC: a CAN SYNC with --can, "
     "else a line on stdin)"},
    {NULL, "duration", "SECONDS", OPT_NUMBER, AT(duration), 0, 1e9, false, SHOW(D_DURATION),
     "simulated time (%s; 0: until SIGINT/SIGTERM)"},
    {NULL, "rate-hz", "HZ", OPT_NUMBER, AT(rate), 0, 1e5, true, SHOW(D_RATE), "sampling rate (%s)"},
    {NULL, "deadline-us", "US", OPT_NUMBER, AT(deadline), 0, 1e6, true, SHOW(D_DEADLINE),
     "deadline per call (%s)"},
    {NULL, "stall-max", "N", OPT_COUNT, AT(stall_max), 0, 1e6, false,
     SHOWS(D_STALL_MAX, D_STALL_SECONDS),
     "realtime: a gap of more than N missed periods is a stall:\nEMCY 0x6110, counted, "
     "exit status 5 at the end (%s, %s s; 0: off)"},
    {NULL, "inject-overrun-at", "N", OPT_COUNT, AT(inject), -1, 1e15, false, PLAIN,
     "make call N (0-based) overrun the deadline for real"},
    {NULL, "inject-preemption-at", "N", OPT_COUNT, AT(inject_preempt), -1, 1e15, false, PLAIN,
     "make call N sleep past the deadline (wall time only)"},
    {NULL, "post-abort-cycles", "N", OPT_COUNT, AT(post_abort), 0, 1e7, false, PLAIN,
     "after an abort, log N more plant cycles (robot stopped)"},
    {NULL, "deadline-clock", "C", OPT_STRING, AT(deadline_clock), NO_RANGE, SHOW(D_DEADLINE_CLOCK),
     "replay or wall (%s). replay: a call over the deadline is\nreplayed from the controller's "
     "state before it; if a replay\nmeets the deadline the host preempted the first (counted "
     "as\npreempted_calls), else the run aborts; wall: abort at once"},
    {NULL, "rt-priority", "P", OPT_NUMBER, AT(rt_priority), 0, 99, false, PLAIN,
     "lock memory and run SCHED_FIFO at priority P (needs the\nprivilege; a warning if "
     "refused)"},
    {"plant", "servo-tau", "SECONDS", OPT_NUMBER, AT(servo_tau), 0, 100, false, PLAIN,
     "first-order servo lag (0: joints follow exactly)"},
    {NULL, "encoder-counts", "N", OPT_NUMBER, AT(encoder_counts), 0, 1e9, false, PLAIN,
     "encoder counts per revolution (0: exact); the joint-limit\ntolerance becomes one count"},
    {NULL, "contact-z", "Z", OPT_NUMBER, AT(contact_z), -100, 100, false, PLAIN,
     "the plane z = Z (m), solid below, as a pure spring of\n--contact-k: no damping, no "
     "friction (off by default)"},
    {NULL, "contact-k", "K", OPT_NUMBER, AT(contact_k), 0, 1e9, false, SHOW(D_CONTACT_K),
     "--contact-z's stiffness, N/m (%s)"},
    {"contact and the force/torque sensor (docs/simulator.md)", "contact", "OBJECT", OPT_LIST,
     AT(contact), 0, CONTACT_MAX_OBJECTS, false, SHOWS(D_CONTACT_MAX, D_CONTACT_DEFAULTS),
     "an object the tool point touches, world frame, m (up to %s):\n"
     "plane:z=Z (horizontal, solid below), plane:p=X,Y,Z,n=NX,NY,NZ\n"
     "(solid behind the normal n), box:min=X,Y,Z,max=X,Y,Z; each\n"
     "with optional k=N/m, c=N s/m, mu (friction), vs=m/s (slip\n"
     "speed); %s"},
    {NULL, "ft-noise", "F,T", OPT_STRING, AT(ft_noise), NO_RANGE, SHOW(D_FT_NOISE),
     "the sensor's Gaussian noise, standard deviations, N and N m\n(%s)"},
    {NULL, "ft-bias", "FX,FY,FZ,TX,TY,TZ", OPT_STRING, AT(ft_bias), NO_RANGE, SHOW(D_FT_BIAS),
     "the sensor's constant bias, N and N m (%s)"},
    {NULL, "ft-tare", NULL, OPT_FLAG, AT(ft_tare), NO_RANGE, PLAIN,
     "tare the sensor at the controller's first reading (0x2401's\ntare: the bias becomes "
     "that reading less the tool's weight)"},
    {NULL, "ft-range", "F,T", OPT_STRING, AT(ft_range), NO_RANGE, SHOW(D_FT_RANGE),
     "the sensor's range, N and N m: a reading beyond it clips\n(%s)"},
    {NULL, "ft-seed", "N", OPT_COUNT, AT(ft_seed), 0, 9007199254740992.0, false, SHOW(D_FT_SEED),
     "the noise's seed: one seed, one run, to the last digit (%s)"},
    {NULL, "ft-fault", "KIND@T", OPT_STRING, AT(ft_fault), NO_RANGE, SHOW(D_FT_STEP),
     "a sensor fault from T s on: nan (every channel NaN),\nsaturate (every channel at its "
     "range's end), freeze (the\nreading at T held), step (fz + %s N, then clipped)"},
    {NULL, "tool-mass", "M", OPT_NUMBER, AT(tool_mass), 0, 1000, false,
     SHOWS(D_TOOL_MASS, D_GRAVITY),
     "the tool's mass on the sensor, kg (%s), weighed by gravity\n%s m/s^2 along the world's -z"},
    {NULL, "tool-com", "X,Y,Z", OPT_STRING, AT(tool_com), NO_RANGE, SHOW(D_TOOL_COM),
     "the tool's centre of mass in the sensor's frame, m (%s)"},
    {NULL, "ft-tool-point", "X,Y,Z", OPT_STRING, AT(ft_tool_point), NO_RANGE, SHOW(D_FT_TOOL_POINT),
     "the tool point, where a contact pushes, in the sensor's\nframe, m (%s): the sensor at "
     "the flange, turned as\nthe tool frame"},
    {"output", "log", "FILE.csv", OPT_STRING, AT(log), NO_RANGE, PLAIN, "per-cycle CSV log"},
    {NULL, "progress", NULL, OPT_FLAG, AT(progress), NO_RANGE, PLAIN,
     "a progress line on stderr (default when stderr is a tty)"},
    {NULL, "quiet", NULL, OPT_FLAG, AT(quiet), NO_RANGE, PLAIN, "only the JSON line"},
};
#define N_OPTIONS ((int)(sizeof options / sizeof options[0]))

int cli_index(const char *const *names, int n, const char *name)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (strcmp(names[i], name) == 0) {
            return i;
        }
    }
    return -1;
}

void cli_robot_list(char *out, size_t cap)
{
    int i;
    size_t len = 0;
    out[0] = '\0';
    for (i = 0; lsvd_robot_preset_name(i) != NULL && len < cap; ++i) {
        len += (size_t)snprintf(out + len, cap - len, "%s%s", i > 0 ? ", " : "",
                                lsvd_robot_preset_name(i));
    }
}

int cli_fail(const char *fmt, const char *arg)
{
    fprintf(stderr, "lsvd-sim: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\n(try lsvd-sim --help)\n");
    return SIM_EXIT_USAGE;
}

/* A limit's default: its value, or "off" for 0. */
static void limit_text(char *out, size_t cap, double value)
{
    if (value == 0.0) {
        snprintf(out, cap, "off");
    } else {
        snprintf(out, cap, "%g", value);
    }
}

/* The contact's and the force sensor's stated defaults: contact.h's and ftsensor_config_init's. */
static void touch_texts(char text[D_COUNT][TEXT_LEN])
{
    ftsensor_config ft;
    ftsensor_config_init(&ft);
    snprintf(text[D_CONTACT_MAX], TEXT_LEN, "%d", CONTACT_MAX_OBJECTS);
    snprintf(text[D_CONTACT_DEFAULTS], TEXT_LEN, "defaults k=%g, c=2 sqrt(k %g kg), mu=%g, vs=%g",
             CONTACT_K_DEFAULT, CONTACT_DAMPING_MASS, CONTACT_MU_DEFAULT, CONTACT_SLIP_DEFAULT);
    snprintf(text[D_FT_NOISE], TEXT_LEN, "%g,%g", ft.sigma_f, ft.sigma_t);
    snprintf(text[D_FT_BIAS], TEXT_LEN, "%g,%g,%g,%g,%g,%g", ft.bias[0], ft.bias[1], ft.bias[2],
             ft.bias[3], ft.bias[4], ft.bias[5]);
    snprintf(text[D_TOOL_MASS], TEXT_LEN, "%g", ft.mass);
    snprintf(text[D_TOOL_COM], TEXT_LEN, "%g,%g,%g", ft.com[0], ft.com[1], ft.com[2]);
    snprintf(text[D_FT_TOOL_POINT], TEXT_LEN, "%g,%g,%g", ft.tool_point[0], ft.tool_point[1],
             ft.tool_point[2]);
    snprintf(text[D_FT_RANGE], TEXT_LEN, "%g,%g", ft.range_f, ft.range_t);
    snprintf(text[D_FT_SEED], TEXT_LEN, "%llu", (unsigned long long)ft.seed);
    snprintf(text[D_FT_STEP], TEXT_LEN, "%g", FT_FAULT_STEP_N);
    snprintf(text[D_GRAVITY], TEXT_LEN, "%g", FT_GRAVITY);
    snprintf(text[D_FORCE_GAIN], TEXT_LEN, "%g", SIM_FORCE_GAIN_SHARE);
    snprintf(text[D_APPROACH_SPEED], TEXT_LEN, "%g", SIM_APPROACH_SPEED);
    snprintf(text[D_CONTACT_FORCE], TEXT_LEN, "%g", SIM_CONTACT_FORCE);
    snprintf(text[D_RELEASE_FORCE], TEXT_LEN, "%g", SIM_RELEASE_FORCE);
    snprintf(text[D_RELEASE_CYCLES], TEXT_LEN, "%d", SIM_RELEASE_CYCLES);
}

/* The stated defaults: the firmware's for the default robot (and zebra0's where the usage names
 * it), the simulator's own from sim_defaults. */
static void default_texts(char text[D_COUNT][TEXT_LEN])
{
    lsvd_controller_config c;
    lsvd_controller_config zebra;
    lsvd_path paper;
    lsvd_node_identity identity;
    real_t home[6];
    (void)lsvd_controller_config_init(&c, SIM_ROBOT_DEFAULT);
    (void)lsvd_controller_config_init(&zebra, "zebra0");
    (void)lsvd_robot_preset_home(SIM_ROBOT_DEFAULT, home);
    lsvd_path_paper(&paper);
    lsvd_node_identity_init(&identity);
    snprintf(text[D_ROBOT], TEXT_LEN, "%s", SIM_ROBOT_DEFAULT);
    snprintf(text[D_FILE_ROBOT_DEFAULTS], TEXT_LEN, "%s", SIM_FILE_ROBOT_DEFAULTS);
    snprintf(text[D_METHOD], TEXT_LEN, "%s", cli_methods[c.method]);
    snprintf(text[D_WDLS_LAMBDA], TEXT_LEN, "%g", (double)c.wdls_lambda);
    snprintf(text[D_WDLS_EPS], TEXT_LEN, "%g", (double)c.wdls_eps);
    snprintf(text[D_SVF_EPS], TEXT_LEN, "%g", (double)c.svf_eps);
    snprintf(text[D_SVF_LAMBDA_MAX], TEXT_LEN, "%g", (double)c.svf_lambda_max);
    snprintf(text[D_SERVO_LOWER], TEXT_LEN, "%g", (double)c.servo_lower);
    snprintf(text[D_SERVO_HARD_STOP], TEXT_LEN, "%g", (double)c.servo_hard_stop);
    snprintf(text[D_SERVO_LEAVING], TEXT_LEN, "%g", (double)c.servo_leaving);
    snprintf(text[D_PAPER_VELOCITY], TEXT_LEN, "%g,%g,%g", (double)paper.velocity[0],
             (double)paper.velocity[1], (double)paper.velocity[2]);
    snprintf(text[D_PAPER_OMEGA], TEXT_LEN, "%.7g", (double)paper.omega);
    snprintf(text[D_PI_OVER_OMEGA], TEXT_LEN, "%.3g", PI / (double)paper.omega);
    snprintf(text[D_TARGET_TIMEOUT], TEXT_LEN, "%lu", (unsigned long)c.target_timeout_cycles);
    snprintf(text[D_TARGET_JUMP], TEXT_LEN, "%g", (double)c.target_jump_max);
    snprintf(text[D_TARGET_TURN_DEG], TEXT_LEN, "%.3g", (double)c.target_turn_max / DEG);
    limit_text(text[D_TOOL_SPEED], TEXT_LEN, (double)c.tool_speed_max);
    limit_text(text[D_ZEBRA_TOOL_SPEED], TEXT_LEN, (double)zebra.tool_speed_max);
    limit_text(text[D_TOOL_ANGULAR_SPEED], TEXT_LEN, (double)c.tool_angular_speed_max);
    snprintf(text[D_EPS], TEXT_LEN, "%g", (double)c.eps);
    snprintf(text[D_GAIN], TEXT_LEN, "%g", (double)c.gain);
    snprintf(text[D_ACCEL_TIME], TEXT_LEN, "%g", (double)LSVD_JOINT_ACCEL_TIME);
    snprintf(text[D_JERK_TIME], TEXT_LEN, "%g", (double)LSVD_JOINT_JERK_TIME);
    limit_text(text[D_STEP_DEG], TEXT_LEN, (double)c.step_max / DEG);
    limit_text(text[D_ZEBRA_STEP_DEG], TEXT_LEN, (double)zebra.step_max / DEG);
    snprintf(text[D_HOME_DEG], TEXT_LEN, "%g,%g,%g,%g,%g,%g", (double)home[0], (double)home[1],
             (double)home[2], (double)home[3], (double)home[4], (double)home[5]);
    snprintf(text[D_NODE_ID], TEXT_LEN, "%lld", sim_defaults.node_id);
    snprintf(text[D_HEARTBEAT], TEXT_LEN, "%u", (unsigned)identity.heartbeat_ms);
    snprintf(text[D_MAX_CLIENTS], TEXT_LEN, "%lld", sim_defaults.max_clients);
    snprintf(text[D_CLIENT_RATE], TEXT_LEN, "%g", sim_defaults.client_rate);
    snprintf(text[D_CLOCK], TEXT_LEN, "%s", sim_defaults.clock);
    snprintf(text[D_DURATION], TEXT_LEN, "%g", sim_defaults.duration);
    snprintf(text[D_RATE], TEXT_LEN, "%g", (double)c.rate_hz);
    snprintf(text[D_DEADLINE], TEXT_LEN, "%g", sim_defaults.deadline);
    snprintf(text[D_STALL_MAX], TEXT_LEN, "%lld", sim_defaults.stall_max);
    snprintf(text[D_STALL_SECONDS], TEXT_LEN, "%g",
             (double)sim_defaults.stall_max / (double)c.rate_hz);
    snprintf(text[D_DEADLINE_CLOCK], TEXT_LEN, "%s", sim_defaults.deadline_clock);
    snprintf(text[D_CONTACT_K], TEXT_LEN, "%g", sim_defaults.contact_k);
    touch_texts(text);
}

static void usage(FILE *out)
{
    char robots[128];
    char text[D_COUNT][TEXT_LEN];
    const char *texts[D_COUNT];
    int k;
    cli_robot_list(robots, sizeof robots);
    memset(text, 0, sizeof text);
    default_texts(text);
    for (k = 0; k < D_COUNT; ++k) {
        texts[k] = text[k];
    }
    fprintf(out,
            "usage: lsvd-sim [options]\n"
            "\n"
            "Runs next_path_point() of the lsvd firmware in a fixed-rate loop against a simulated\n"
            "robot, times every call in CPU cycles and aborts on a deadline overrun, like the\n"
            "Zebra-0's run_user_path(). The last line of output is a JSON summary.\n"
            "robots: %s\n\n",
            robots);
    options_usage(out, options, N_OPTIONS, texts);
    fprintf(out, "  -h, --help               this text\n"
                 "\n"
                 "exit status: 0 completed (or stopped by SIGINT/SIGTERM), 2 bad arguments,\n"
                 "3 deadline overrun (aborted, robot stopped), 4 runtime error (transport, log),\n"
                 "5 the loop stalled (more consecutive missed periods than --stall-max)\n");
}

int cli_parse(settings *st, int argc, char **argv)
{
    int rc;
    *st = sim_defaults;
    rc = options_parse("lsvd-sim", options, N_OPTIONS, st, argc, argv);
    if (rc == 1) {
        usage(stdout);
    }
    return rc;
}
