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
#include "cli.h"
#include "configure.h"
#include "csvlog.h"
#include "cycles.h"
#include "lsvd/controller.h"
#include "lsvd/next_path_point.h"
#include "plant.h"
#include "scheduler.h"
#include "settings.h"
#include "summary.h"
#include "touch.h"
#include "transports.h"

#define PI 3.14159265358979323846

/* Everything a run is made of, set up by main's steps. */
typedef struct {
    settings st;
    robotfile robot_file; /* --robot-file's robot (st.robot points to its name) */
    lsvd_controller_config config;
    lsvd_controller ctrl;
    sim_schedule sched;
    sim_plant plant;
    contact_env env;        /* --contact's objects */
    ftsensor_config sensor; /* the force sensor's options */
    csvlog log;
    sim_bus bus;
    can_node node;
    sim_result res;
} sim_parts;

static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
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

/* The names given, the transports counted and the reporting asked for. 0, or SIM_EXIT_USAGE
 * after saying what was wrong. */
static int check_names(settings *st)
{
    if (st->quiet) {
        st->progress = 0;
    } else if (st->progress != 1) {
        st->progress = isatty(STDERR_FILENO);
    }
    if (st->method != NULL && cli_index(cli_methods, LSVD_CTRL_METHOD_COUNT, st->method) < 0) {
        return cli_fail("unknown --method '%s' (lsvd, lsvd-elbow-restricted, dlsi, pinv, wdls, "
                        "servo, svf)",
                        st->method);
    }
    if (cli_index(cli_clocks, 3, st->clock) < 0) {
        return cli_fail("unknown --clock '%s' (fast, realtime, sync)", st->clock);
    }
    if (cli_index(cli_deadline_clocks, 2, st->deadline_clock) < 0) {
        return cli_fail("unknown --deadline-clock '%s' (replay, wall)", st->deadline_clock);
    }
    while (st->n_can < BUS_MAX_TRANSPORTS && st->can[st->n_can] != NULL) {
        ++st->n_can;
    }
    return 0;
}

/* The controller configured, started and bound to next_path_point, and the robot's start pose.
 * 0, or SIM_EXIT_USAGE after saying what was wrong. */
#define SIM_FROZEN_CYCLES 5u /* equal readings of a noisy sensor that are a frozen one */

static int start_controller(sim_parts *p, double q0[6])
{
    int k;
    int rc = configure(&p->st, &p->robot_file, &p->config);
    if (rc != 0) {
        return rc;
    }
    /* the controller knows the tool and the sensor it has (touch_configure came first): the
     * tool's weight, about the tool point, where the firmware reads the wrench; the sensor's
     * range, a reading at which is saturated; and, for a sensor with noise, that five equal
     * readings in a row are a frozen one */
    p->config.force.tool_mass = (real_t)p->sensor.mass;
    for (k = 0; k < 3; ++k) {
        p->config.force.tool_com[k] = (real_t)(p->sensor.com[k] - p->sensor.tool_point[k]);
    }
    p->config.force.saturation_force = (real_t)p->sensor.range_f;
    p->config.force.saturation_torque = (real_t)p->sensor.range_t;
    if (p->sensor.sigma_f > 0.0 && p->sensor.sigma_t > 0.0) {
        p->config.force.frozen_cycles = SIM_FROZEN_CYCLES;
    }
    if (lsvd_controller_init(&p->ctrl, &p->config) != 0) {
        return cli_fail("%s", "the controller refused the configuration");
    }
    if (p->st.ft_tare) {
        (void)lsvd_controller_tare(&p->ctrl); /* before the first step: its reading's tare */
    }
    lsvd_controller_bind(&p->ctrl);
    return initial_pose(&p->st, &p->robot_file, &p->config.robot, q0);
}

static void set_up_schedule(const settings *st, sim_schedule *sched)
{
    memset(sched, 0, sizeof *sched);
    sched->mode = (sim_clock_mode)cli_index(cli_clocks, 3, st->clock);
    if (sched->mode == SIM_CLOCK_SYNC) {
        sched->sync_wait = stdin_sync; /* the CAN SYNC instead with --can (attach_node) */
    }
    sched->rate_hz = st->rate;
    sched->deadline_us = st->deadline;
    sched->cycles = st->duration > 0.0 ? (uint64_t)llround(st->duration * st->rate) : UINT64_MAX;
    sched->stop = &stop_requested;
    sched->wall_deadline = strcmp(st->deadline_clock, "wall") == 0;
    sched->inject_overrun_at = st->inject;
    sched->inject_preemption_at = st->inject_preempt;
    sched->post_abort_cycles = (uint32_t)st->post_abort;
    sched->progress = st->progress != 0;
    sched->stall_periods_max = (uint32_t)st->stall_max;
}

/* The CAN link: every transport is opened before anything runs. 0, or SIM_EXIT_USAGE or
 * SIM_EXIT_RUNTIME after saying what was wrong. */
static int open_bus(const settings *st, sim_bus *bus)
{
    char err[320] = "";
    int rc;
    bus_init(bus);
    rc = transports_open(st, bus, err, sizeof err);
    if (rc == TRANSPORTS_OK) {
        return 0;
    }
    bus_close(bus);
    if (rc == TRANSPORTS_USAGE) {
        return cli_fail("%s", err);
    }
    fprintf(stderr, "lsvd-sim: %s\n", err);
    return SIM_EXIT_RUNTIME;
}

/* The real-time priority asked for, and the signals that end a run with its summary. */
static void set_up_process(const settings *st)
{
    struct sigaction sa;
    if (st->rt_priority > 0.0) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = (int)st->rt_priority;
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
}

/* The plant at the start pose, and the log. The plant is the robot the controller drives, a
 * robot downloaded to the node (0x2300) included. 0, or SIM_EXIT_RUNTIME when the log cannot be
 * written. */
static int set_up_plant_and_log(sim_parts *p, const double q0[6])
{
    const settings *st = &p->st;
    plant_init(&p->plant, &p->ctrl.config.robot, q0);
    p->plant.tau = st->servo_tau;
    p->plant.quantum = st->encoder_counts > 0.0 ? 2.0 * PI / st->encoder_counts : 0.0;
    p->plant.env = p->env;
    ftsensor_init(&p->plant.sensor, &p->sensor);
    if (st->log != NULL) {
        if (!csvlog_open(&p->log, st->log)) {
            fprintf(stderr, "lsvd-sim: cannot write the log '%s': %s\n", st->log, strerror(errno));
            return SIM_EXIT_RUNTIME;
        }
        p->sched.log = &p->log;
    }
    return 0;
}

/* The CANopen node on the bus, fed before and published after every call. */
static void attach_node(sim_parts *p)
{
    lsvd_node_identity identity;
    lsvd_node_identity_init(&identity);
    identity.hardware_version = "lsvd-sim (host simulator)";
    if (p->st.heartbeat_ms >= 0) {
        identity.heartbeat_ms = (uint16_t)p->st.heartbeat_ms;
    }
    (void)can_node_init(&p->node, &p->bus, &p->ctrl, (uint8_t)p->st.node_id, &identity);
    if (p->st.nvm != NULL) {
        can_node_restore(&p->node, p->st.nvm); /* the stored parameters over the defaults */
    }
    p->node.stop = &stop_requested;
    p->node.sync_timeout_s = p->st.sync_timeout;
    p->sched.before_call = can_node_before_call;
    p->sched.after_call = can_node_after_call;
    p->sched.on_stall = can_node_stall;
    p->sched.hook_ctx = &p->node;
    if (p->sched.mode == SIM_CLOCK_SYNC) {
        p->sched.sync_wait = can_node_sync_wait;
        p->sched.sync_ctx = &p->node;
        p->node.sync_mode = true;
    }
}

/* Let the clients read the last frames (an abort's EMCY) before the bus goes away. */
static void drain_bus(sim_parts *p)
{
    const double until = monotonic_seconds() + (p->res.aborted ? 0.5 : 0.05);
    while (monotonic_seconds() < until) {
        can_node_idle(&p->node, 10);
    }
}

/* The log closed, the summaries written, the bus closed. Returns the exit status. */
static int finish(sim_parts *p)
{
    char err[320];
    const char *error = NULL;
    int status = p->res.aborted ? SIM_EXIT_OVERRUN : (p->res.stalls > 0 ? SIM_EXIT_STALL : 0);
    if (p->st.log != NULL && !csvlog_close(&p->log)) {
        snprintf(err, sizeof err, "writing the log '%s' failed: %s", p->st.log,
                 strerror(p->log.error != 0 ? p->log.error : EIO));
        error = err;
        fprintf(stderr, "lsvd-sim: %s\n", err);
        status = status != 0 ? status : SIM_EXIT_RUNTIME;
    }
    if (!p->st.quiet) {
        summary_text(&p->st, &p->sched, &p->res);
    }
    summary_json(&p->st, &p->sched, &p->res, &p->bus, &p->node, error, status);
    bus_close(&p->bus);
    return status;
}

int main(int argc, char **argv)
{
    static sim_parts p;
    double q0[6];
    int rc = cli_parse(&p.st, argc, argv);
    if (rc != 0) {
        return rc == 1 ? 0 : SIM_EXIT_USAGE;
    }
    rc = check_names(&p.st);
    if (rc == 0) {
        rc = touch_configure(&p.st, &p.env, &p.sensor);
    }
    if (rc == 0) {
        rc = start_controller(&p, q0);
    }
    if (rc == 0) {
        rc = open_bus(&p.st, &p.bus);
    }
    if (rc != 0) {
        return rc;
    }
    set_up_schedule(&p.st, &p.sched);
    set_up_process(&p.st);
    rc = set_up_plant_and_log(&p, q0);
    if (rc != 0) {
        return rc;
    }
    if (p.st.n_can > 0) {
        attach_node(&p);
    }
    sim_run(&p.sched, &p.ctrl, &p.plant, &p.res);
    if (p.st.n_can > 0) {
        drain_bus(&p);
    }
    return finish(&p);
}
