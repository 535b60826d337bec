/*
 * main.c: lsvd-sim, the host-side simulator of a robot controller running next_path_point().
 *
 * Exit status: 0 the run completed (or the SYNC source ended), 2 bad arguments, 3 deadline
 * overrun (the run was aborted and the robot left stopped), 4 a runtime error (log file, memory).
 * The last line of standard output is one JSON object with the run's summary.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sched.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "bus.h"
#include "can_node.h"
#include "csvlog.h"
#include "cycles.h"
#include "lsvd/controller.h"
#include "lsvd/next_path_point.h"
#include "plant.h"
#include "scheduler.h"
#include "socketcan.h"
#include "socketcand.h"

static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

#define EXIT_USAGE 2
#define EXIT_OVERRUN 3
#define EXIT_RUNTIME 4

static const char *const METHODS[] = {"lsvd", "lsvd-elbow-restricted", "dlsi", "pinv"};

static void usage(FILE *out)
{
    fprintf(out,
            "usage: lsvd-sim [options]\n"
            "\n"
            "Runs next_path_point() of the lsvd firmware in a fixed-rate loop against a simulated\n"
            "robot, times every call in CPU cycles and aborts on a deadline overrun, like the\n"
            "Zebra-0's run_user_path(). The last line of output is a JSON summary.\n"
            "\n"
            "robot and controller:\n"
            "  --robot NAME           irb2000 (default), zebra0, scara, puma560, irb140, kr5\n"
            "  --method NAME          lsvd (default), lsvd-elbow-restricted, dlsi, pinv\n"
            "  --scenario NAME        paper (default; zebra for zebra0; stream with --can): the\n"
            "                         paper's Section 3 path; zebra: the Zebra-0 path; stream:\n"
            "                         targets from the CAN link (without one the robot holds)\n"
            "  --target-timeout N     stream: hold after N cycles without a new target (3)\n"
            "  --target-jump-max M    stream: refuse a target more than M metres from the\n"
            "                         previous one, or from the tool for the first (0.05; 0: off)\n"
            "  --eps E                singular-region bound (0.04)\n"
            "  --gain K               feedback gain, K = k I (20)\n"
            "  --step-max-deg D       per-step joint limit in degrees (1 for zebra0, else off)\n"
            "  --q0-deg A,B,C,D,E,F   initial joint angles in degrees (metres for a prismatic\n"
            "                         joint); default: the paper's (0,120,-60,0,0,0) for the\n"
            "                         skeletons, a regular pose for the others\n"
            "CAN (CANopen node, firmware/lsvd.dbc):\n"
            "  --can socketcand:HOST:PORT[:BUS]  serve socketcand on HOST:PORT (PORT 0: any free\n"
            "                         port, printed on stderr) for python-can's socketcand\n"
            "                         interface; BUS is the bus name clients open (vcan0)\n"
            "  --can socketcan:IFNAME a SocketCAN interface (vcan0, can0) where the kernel has it\n"
            "  --node-id N            CANopen node id (1)\n"
            "  --heartbeat-ms MS      heartbeat period (100; 0: none)\n"
            "  --max-clients N        socketcand clients at most (8; more are refused)\n"
            "  --sync-timeout S       sync mode: end after S seconds without a SYNC (0: never)\n"
            "loop:\n"
            "  --clock MODE           fast (default), realtime, sync (one cycle per SYNC: a CAN\n"
            "                         SYNC with --can, else a line on stdin)\n"
            "  --duration SECONDS     simulated time (8; 0: until SIGINT/SIGTERM)\n"
            "  --rate-hz HZ           sampling rate (140)\n"
            "  --deadline-us US       deadline per call (1500)\n"
            "  --inject-overrun-at N  make call N (0-based) overrun the deadline for real\n"
            "  --inject-preemption-at N  make call N sleep past the deadline (wall time only)\n"
            "  --post-abort-cycles N  after an abort, log N more plant cycles (robot stopped)\n"
            "  --deadline-clock C     replay (default): a call over the deadline is replayed from\n"
            "                         the controller's state before it; if a replay meets the\n"
            "                         deadline the host preempted the first (counted as\n"
            "                         preempted_calls), else the run aborts; wall: abort at once\n"
            "  --rt-priority P        lock memory and run SCHED_FIFO at priority P (needs the\n"
            "                         privilege; a warning if refused)\n"
            "plant:\n"
            "  --servo-tau SECONDS    first-order servo lag (0: joints follow exactly)\n"
            "  --encoder-counts N     encoder counts per revolution (0: exact)\n"
            "  --contact-z Z          spring contact plane at height Z (m), off by default\n"
            "  --contact-k K          contact stiffness, N/m (10000)\n"
            "output:\n"
            "  --log FILE.csv         per-cycle CSV log\n"
            "  --progress             a progress line on stderr (default when stderr is a tty)\n"
            "  --quiet                only the JSON line\n"
            "  -h, --help             this text\n"
            "\n"
            "exit status: 0 completed, 2 bad arguments, 3 deadline overrun, 4 runtime error\n");
}

static int fail_usage(const char *fmt, const char *arg)
{
    fprintf(stderr, "lsvd-sim: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\n(try lsvd-sim --help)\n");
    return EXIT_USAGE;
}

static int parse_double(const char *s, double *out)
{
    char *end = NULL;
    errno = 0;
    *out = strtod(s, &end);
    return errno == 0 && end != s && *end == '\0' && isfinite(*out);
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

static void default_q0(const char *robot, double q0[6])
{
    static const double paper[6] = {0.0, 120.0, -60.0, 0.0, 0.0, 0.0};
    static const double scara[6] = {0.0, 60.0, -0.1, 0.0, 30.0, 0.0};
    static const double arm[6] = {0.0, 30.0, 30.0, 0.0, 45.0, 0.0};
    const double *src = arm;
    int i;
    if (strcmp(robot, "irb2000") == 0 || strcmp(robot, "zebra0") == 0) {
        src = paper;
    } else if (strcmp(robot, "scara") == 0) {
        src = scara;
    }
    for (i = 0; i < 6; ++i) {
        q0[i] = src[i];
    }
}

static void print_regions(FILE *out, uint8_t seen)
{
    int m;
    int first = 1;
    fputc('[', out);
    for (m = 0; m < 8; ++m) {
        if (seen & (1u << m)) {
            fprintf(out, "%s%d", first ? "" : ", ", m);
            first = 0;
        }
    }
    fputc(']', out);
}

int main(int argc, char **argv)
{
    const char *robot_name = "irb2000";
    const char *method_name = "lsvd";
    const char *scenario = NULL;
    const char *clock_name = "fast";
    const char *log_path = NULL;
    double duration = 8.0;
    double rate = 140.0;
    double deadline = 1500.0;
    double eps = 0.04;
    double gain = 20.0;
    double step_deg = -1.0;
    double servo_tau = 0.0;
    double encoder_counts = 0.0;
    double contact_z = NAN;
    double contact_k = 10000.0;
    double q0[6];
    int have_q0 = 0;
    long long inject = -1;
    long long inject_preempt = -1;
    long long post_abort = 0;
    int progress = isatty(STDERR_FILENO);
    int quiet = 0;
    int method = -1;
    int i;
    const char *can_specs[BUS_MAX_TRANSPORTS];
    int n_can = 0;
    long node_id = 1;
    double heartbeat_ms = 100.0;
    long max_clients = 8;
    long target_timeout = 3;
    double sync_timeout = 0.0;
    double target_jump = 0.05;
    const char *deadline_clock = "replay";
    double rt_priority = 0.0;
    static const struct option options[] = {
        {"robot", required_argument, NULL, 'r'},     {"method", required_argument, NULL, 'm'},
        {"scenario", required_argument, NULL, 's'},  {"clock", required_argument, NULL, 'c'},
        {"duration", required_argument, NULL, 'd'},  {"rate-hz", required_argument, NULL, 'R'},
        {"deadline-us", required_argument, NULL, 'D'}, {"eps", required_argument, NULL, 'e'},
        {"gain", required_argument, NULL, 'g'},      {"log", required_argument, NULL, 'l'},
        {"inject-overrun-at", required_argument, NULL, 'i'},
        {"post-abort-cycles", required_argument, NULL, 'P'},
        {"step-max-deg", required_argument, NULL, 'S'}, {"q0-deg", required_argument, NULL, 'q'},
        {"servo-tau", required_argument, NULL, 't'}, {"encoder-counts", required_argument, NULL, 'E'},
        {"contact-z", required_argument, NULL, 'z'}, {"contact-k", required_argument, NULL, 'k'},
        {"can", required_argument, NULL, 'C'},       {"node-id", required_argument, NULL, 'N'},
        {"heartbeat-ms", required_argument, NULL, 'H'},
        {"max-clients", required_argument, NULL, 'M'},
        {"target-timeout", required_argument, NULL, 'T'},
        {"sync-timeout", required_argument, NULL, 'Y'},
        {"deadline-clock", required_argument, NULL, 'K'},
        {"rt-priority", required_argument, NULL, 'X'},
        {"inject-preemption-at", required_argument, NULL, 'I'},
        {"target-jump-max", required_argument, NULL, 'J'},
        {"progress", no_argument, NULL, 'p'},        {"quiet", no_argument, NULL, 'Q'},
        {"help", no_argument, NULL, 'h'},            {NULL, 0, NULL, 0}};
    int opt;
    while ((opt = getopt_long(argc, argv, "h", options, NULL)) != -1) {
        double v;
        switch (opt) {
        case 'r': robot_name = optarg; break;
        case 'm': method_name = optarg; break;
        case 's': scenario = optarg; break;
        case 'c': clock_name = optarg; break;
        case 'l': log_path = optarg; break;
        case 'p': progress = 1; break;
        case 'Q': quiet = 1; progress = 0; break;
        case 'h': usage(stdout); return 0;
        case 'K': deadline_clock = optarg; break;
        case 'C':
            if (n_can >= BUS_MAX_TRANSPORTS) {
                return fail_usage("at most %s --can transports", "2");
            }
            can_specs[n_can++] = optarg;
            break;
        case 'q': {
            char *p = optarg;
            for (i = 0; i < 6; ++i) {
                char *end = NULL;
                q0[i] = strtod(p, &end);
                if (end == p || !isfinite(q0[i]) || (i < 5 && *end != ',') || (i == 5 && *end)) {
                    return fail_usage("--q0-deg needs six comma-separated numbers, got '%s'",
                                      optarg);
                }
                p = end + 1;
            }
            have_q0 = 1;
            break;
        }
        default:
            if (opt == '?') {
                return fail_usage("%s", "unknown option or missing value");
            }
            if (!parse_double(optarg, &v)) {
                return fail_usage("option needs a finite number, got '%s'", optarg);
            }
            switch (opt) {
            case 'd': duration = v; break;
            case 'R': rate = v; break;
            case 'D': deadline = v; break;
            case 'e': eps = v; break;
            case 'g': gain = v; break;
            case 'i': inject = (long long)v; break;
            case 'P': post_abort = (long long)v; break;
            case 'S': step_deg = v; break;
            case 't': servo_tau = v; break;
            case 'E': encoder_counts = v; break;
            case 'z': contact_z = v; break;
            case 'k': contact_k = v; break;
            case 'N': node_id = (long)v; break;
            case 'H': heartbeat_ms = v; break;
            case 'M': max_clients = (long)v; break;
            case 'T': target_timeout = (long)v; break;
            case 'Y': sync_timeout = v; break;
            case 'X': rt_priority = v; break;
            case 'I': inject_preempt = (long long)v; break;
            case 'J': target_jump = v; break;
            default: return fail_usage("%s", "unknown option");
            }
        }
    }
    if (optind < argc) {
        return fail_usage("unexpected argument '%s'", argv[optind]);
    }
    for (i = 0; i < 4; ++i) {
        if (strcmp(method_name, METHODS[i]) == 0) {
            method = i;
        }
    }
    if (method < 0) {
        return fail_usage("unknown --method '%s' (lsvd, lsvd-elbow-restricted, dlsi, pinv)",
                          method_name);
    }
    if (!(duration >= 0.0)) return fail_usage("%s", "--duration must be >= 0");
    if (node_id < 1 || node_id > 127) return fail_usage("%s", "--node-id must be 1..127");
    if (heartbeat_ms < 0.0) return fail_usage("%s", "--heartbeat-ms must be >= 0");
    if (max_clients < 1 || max_clients > SOCKETCAND_MAX_CLIENTS) {
        return fail_usage("%s", "--max-clients must be 1..16");
    }
    if (target_timeout < 1) return fail_usage("%s", "--target-timeout must be >= 1");
    if (target_jump < 0.0) return fail_usage("%s", "--target-jump-max must be >= 0");
    if (strcmp(deadline_clock, "replay") != 0 && strcmp(deadline_clock, "wall") != 0) {
        return fail_usage("unknown --deadline-clock '%s' (replay, wall)", deadline_clock);
    }
    if (rt_priority > 0.0) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = (int)rt_priority;
        if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0 ||
            sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
            fprintf(stderr, "lsvd-sim: warning: --rt-priority refused (%s); running as a normal "
                            "process\n", strerror(errno));
        }
    }
    if (!(rate > 0.0 && rate <= 100000.0)) return fail_usage("%s", "--rate-hz must be in (0, 1e5]");
    if (!(deadline > 0.0)) return fail_usage("%s", "--deadline-us must be > 0");
    if (!(eps > 0.0)) return fail_usage("%s", "--eps must be > 0");
    if (!(gain > 0.0)) return fail_usage("%s", "--gain must be > 0");
    if (servo_tau < 0.0 || encoder_counts < 0.0 || contact_k < 0.0 || post_abort < 0) {
        return fail_usage("%s", "--servo-tau, --encoder-counts, --contact-k and "
                                "--post-abort-cycles must not be negative");
    }

    lsvd_controller_config config;
    static lsvd_controller ctrl;
    int rc = lsvd_controller_config_init(&config, robot_name);
    if (rc != 0) {
        return fail_usage("unknown --robot '%s' (irb2000, zebra0, scara, puma560, irb140, kr5)",
                          robot_name);
    }
    config.method = (lsvd_ctrl_method)method;
    config.eps = (real_t)eps;
    config.gain = (real_t)gain;
    config.rate_hz = (real_t)rate;
    if (step_deg >= 0.0) {
        config.step_max = (real_t)(step_deg * 0.017453292519943295);
    }
    if (scenario == NULL) {
        scenario = n_can > 0 ? "stream" : (strcmp(robot_name, "zebra0") == 0 ? "zebra" : "paper");
    }
    config.target_timeout_cycles = (uint32_t)target_timeout;
    config.target_jump_max = (real_t)target_jump;
    if (strcmp(scenario, "paper") == 0) {
        lsvd_path_paper(&config.path);
    } else if (strcmp(scenario, "zebra") == 0) {
        lsvd_path_zebra(&config.path);
    } else if (strcmp(scenario, "stream") == 0) {
        config.source = LSVD_TARGET_STREAM;
    } else {
        return fail_usage("unknown --scenario '%s' (paper, zebra, stream)", scenario);
    }
    if (lsvd_controller_init(&ctrl, &config) != 0) {
        return fail_usage("%s", "the controller refused the configuration");
    }
    lsvd_controller_bind(&ctrl);

    sim_schedule sched;
    memset(&sched, 0, sizeof sched);
    if (strcmp(clock_name, "fast") == 0) {
        sched.mode = SIM_CLOCK_FAST;
    } else if (strcmp(clock_name, "realtime") == 0) {
        sched.mode = SIM_CLOCK_REALTIME;
    } else if (strcmp(clock_name, "sync") == 0) {
        sched.mode = SIM_CLOCK_SYNC;
        sched.sync_wait = stdin_sync; /* replaced by the CAN SYNC below with --can */
    } else {
        return fail_usage("unknown --clock '%s' (fast, realtime, sync)", clock_name);
    }
    sched.rate_hz = rate;
    sched.deadline_us = deadline;
    sched.cycles = duration > 0.0 ? (uint64_t)llround(duration * rate) : UINT64_MAX;
    sched.stop = &stop_requested;
    sched.wall_deadline = strcmp(deadline_clock, "wall") == 0;
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);
    sched.inject_overrun_at = inject;
    sched.inject_preemption_at = inject_preempt;
    sched.post_abort_cycles = (uint32_t)post_abort;
    sched.progress = progress != 0;

    if (!have_q0) {
        default_q0(robot_name, q0);
    }
    for (i = 0; i < 6; ++i) {
        if (!((config.robot.prismatic >> i) & 1u)) {
            q0[i] *= 0.017453292519943295;
        }
        if (q0[i] < (double)config.robot.q_min[i] || q0[i] > (double)config.robot.q_max[i]) {
            fprintf(stderr, "lsvd-sim: --q0-deg: joint %d is outside its limits [%g, %g]\n", i + 1,
                    (double)config.robot.q_min[i], (double)config.robot.q_max[i]);
            return EXIT_USAGE;
        }
    }
    sim_plant plant;
    plant_init(&plant, &config.robot, q0);
    plant.tau = servo_tau;
    plant.quantum = encoder_counts > 0.0 ? 2.0 * 3.14159265358979323846 / encoder_counts : 0.0;
    if (!isnan(contact_z)) {
        plant.contact = true;
        plant.contact_z = contact_z;
        plant.contact_k = contact_k;
    }

    csvlog log;
    if (log_path != NULL) {
        if (!csvlog_open(&log, log_path)) {
            fprintf(stderr, "lsvd-sim: cannot write the log '%s': %s\n", log_path,
                    strerror(errno));
            return EXIT_RUNTIME;
        }
        sched.log = &log;
    }

    static sim_bus bus;
    static can_node node;
    bus_init(&bus);
    for (i = 0; i < n_can; ++i) {
        bus_transport t;
        char err[256];
        int port = 0;
        char host[64];
        char channel[64] = "vcan0";
        if (strncmp(can_specs[i], "socketcand:", 11) == 0) {
            if (sscanf(can_specs[i] + 11, "%63[^:]:%d:%63s", host, &port, channel) < 2 ||
                port < 0 || port > 65535) {
                return fail_usage("--can socketcand:HOST:PORT[:BUS], got '%s'", can_specs[i]);
            }
            if (socketcand_open(&t, host, port, channel, (int)max_clients, &port, err,
                                sizeof err) != 0) {
                fprintf(stderr, "lsvd-sim: %s\n", err);
                return EXIT_RUNTIME;
            }
            fprintf(stderr, "lsvd-sim: socketcand serving bus '%s' on %s:%d (node %ld)\n", channel,
                    host, port, node_id);
        } else if (strncmp(can_specs[i], "socketcan:", 10) == 0) {
            if (socketcan_open(&t, can_specs[i] + 10, err, sizeof err) != 0) {
                fprintf(stderr, "lsvd-sim: %s\n", err);
                return EXIT_RUNTIME;
            }
            fprintf(stderr, "lsvd-sim: SocketCAN on %s (node %ld)\n", can_specs[i] + 10, node_id);
        } else {
            return fail_usage("--can needs socketcand:HOST:PORT or socketcan:IFNAME, got '%s'",
                              can_specs[i]);
        }
        bus_add(&bus, &t);
    }
    fflush(stderr);
    if (n_can > 0) {
        can_node_init(&node, &bus, &ctrl, (uint8_t)node_id, heartbeat_ms);
        node.stop = &stop_requested;
        node.sync_timeout_s = sync_timeout;
        sched.before_call = can_node_before_call;
        sched.after_call = can_node_after_call;
        sched.hook_ctx = &node;
        if (sched.mode == SIM_CLOCK_SYNC) {
            sched.sync_wait = can_node_sync_wait;
            sched.sync_ctx = &node;
            node.sync_mode = true;
        }
    }

    sim_result res;
    if (sim_run(&sched, &ctrl, &plant, &res) != 0) {
        fprintf(stderr, "lsvd-sim: out of memory for the timing statistics\n");
        return EXIT_RUNTIME;
    }
    if (n_can > 0) {
        /* let the clients read the last frames (an abort's EMCY) before the bus goes away */
        const double until = monotonic_seconds() + (res.aborted ? 0.5 : 0.05);
        while (monotonic_seconds() < until) {
            can_node_idle(&node, 10);
        }
    }
    if (log_path != NULL && !csvlog_close(&log)) {
        fprintf(stderr, "lsvd-sim: writing the log '%s' failed\n", log_path);
        return EXIT_RUNTIME;
    }

    if (!quiet) {
        printf("lsvd-sim: %s, %s, %s path, %s clock, %.0f Hz, deadline %.0f us\n", robot_name,
               method_name, scenario, clock_name, rate, deadline);
        printf("  cycles %llu, exec p50 %.2f us, p99 %.2f us, max %.2f us (%llu %s cycles at "
               "%.3f GHz)\n",
               (unsigned long long)res.cycles, res.exec_us_p50, res.exec_us_p99, res.exec_us_max,
               (unsigned long long)res.exec_cycles_max, cycles_source(), res.counter_hz * 1e-9);
        printf("  tracking: pos_err max %.4f m, final %.6f m; ori_err max %.4f\n", res.pos_err_max,
               res.pos_err_final, res.ori_err_max);
        if (res.preempted_calls > 0) {
            printf("  %llu calls overran but met the deadline when replayed from the same state: "
                   "the host preempted them\n", (unsigned long long)res.preempted_calls);
        }
        if (sched.mode == SIM_CLOCK_REALTIME) {
            printf("  period mean %.2f us, min %.2f us, max %.2f us, missed %llu\n",
                   res.period_us_mean, res.period_us_min, res.period_us_max,
                   (unsigned long long)res.missed_periods);
        }
        if (res.aborted) {
            printf("  ABORTED: call %lld at t = %.4f s took %llu cycles (%.1f us) > %.0f us; "
                   "robot stopped\n",
                   (long long)res.abort_cycle, res.abort_time,
                   (unsigned long long)res.abort_exec_cycles,
                   1e6 * (double)res.abort_exec_cycles / res.counter_hz, deadline);
        }
        for (i = 1; i < 8; ++i) {
            if (res.faults[i] > 0) {
                printf("  fault %d (%s): %llu cycles\n", i, lsvd_controller_fault_text(i),
                       (unsigned long long)res.faults[i]);
            }
        }
    }
    printf("{\"robot\": \"%s\", \"method\": \"%s\", \"scenario\": \"%s\", \"clock\": \"%s\", "
           "\"cycles\": %llu, \"aborted\": %s, \"abort_cycle\": %lld, \"exit_reason\": \"%s\", "
           "\"exec_us_p50\": %.3f, \"exec_us_p99\": %.3f, \"exec_us_max\": %.3f, "
           "\"exec_us_mean\": %.3f, \"exec_cycles_max\": %llu, \"counter\": \"%s\", "
           "\"counter_hz\": %.0f, \"deadline_us\": %.1f, \"rate_hz\": %.3f, "
           "\"period_us_mean\": %.3f, \"period_us_min\": %.3f, \"period_us_max\": %.3f, "
           "\"period_err_us_p50\": %.3f, \"period_err_us_p99\": %.3f, "
           "\"period_err_us_max\": %.3f, "
           "\"missed_periods\": %llu, \"preempted_calls\": %llu, \"regions_seen\": ",
           robot_name, method_name, scenario, clock_name, (unsigned long long)res.cycles,
           res.aborted ? "true" : "false", (long long)res.abort_cycle, res.exit_reason,
           res.exec_us_p50, res.exec_us_p99, res.exec_us_max, res.exec_us_mean,
           (unsigned long long)res.exec_cycles_max, cycles_source(), res.counter_hz, deadline,
           rate, res.period_us_mean, res.period_us_min, res.period_us_max, res.period_err_us_p50,
           res.period_err_us_p99, res.period_err_us_max, (unsigned long long)res.missed_periods,
           (unsigned long long)res.preempted_calls);
    print_regions(stdout, res.regions_seen);
    printf(", \"pos_err_max\": %.6g, \"pos_err_final\": %.6g, \"ori_err_max\": %.6g, "
           "\"ori_err_final\": %.6g, \"step_max_deg\": %.6g, \"limited_cycles\": %llu, "
           "\"faults\": {",
           res.pos_err_max, res.pos_err_final, res.ori_err_max, res.ori_err_final,
           res.step_max_seen * 57.29577951308232, (unsigned long long)res.limited_cycles);
    {
        int first = 1;
        for (i = 1; i < 8; ++i) {
            if (res.faults[i] > 0) {
                printf("%s\"%d\": %llu", first ? "" : ", ", i, (unsigned long long)res.faults[i]);
                first = 0;
            }
        }
    }
    printf("}, \"final_q\": [%.9g, %.9g, %.9g, %.9g, %.9g, %.9g]", res.final_q[0],
           res.final_q[1], res.final_q[2], res.final_q[3], res.final_q[4], res.final_q[5]);
    if (n_can > 0) {
        printf(", \"can\": {\"rx_frames\": %llu, \"rx_dropped\": %llu, \"tx_frames\": %llu, "
               "\"targets\": %llu, \"invalid_targets\": %llu, \"syncs\": %llu, "
               "\"nmt_commands\": %llu, \"emcy_sent\": %llu, \"unknown_frames\": %llu, "
               "\"bad_length\": %llu",
               (unsigned long long)bus.rx_frames, (unsigned long long)bus.rx_dropped,
               (unsigned long long)bus.tx_frames, (unsigned long long)node.targets,
               (unsigned long long)node.invalid_targets, (unsigned long long)node.syncs,
               (unsigned long long)node.nmt_commands, (unsigned long long)node.emcy_sent,
               (unsigned long long)node.unknown_frames, (unsigned long long)node.bad_length);
        printf(", \"rejected\": {");
        {
            unsigned k;
            int first = 1;
            for (k = 1; k < LSVD_REJECT_COUNT; ++k) {
                if (node.rejected[k] > 0) {
                    printf("%s\"%s\": %llu", first ? "" : ", ", can_node_reject_name(k),
                           (unsigned long long)node.rejected[k]);
                    first = 0;
                }
            }
        }
        printf("}");
        for (i = 0; i < bus.n_transports; ++i) {
            if (strcmp(bus.transports[i].name, "socketcand") == 0) {
                const socketcand_stats *st = socketcand_get_stats(&bus.transports[i]);
                printf(", \"clients_accepted\": %llu, \"clients_refused\": %llu, "
                       "\"clients_disconnected\": %llu, \"handshake_timeouts\": %llu, "
                       "\"bad_lines\": %llu, \"client_tx_dropped\": %llu, "
                       "\"socketcand_frames_in\": %llu",
                       (unsigned long long)st->accepted, (unsigned long long)st->refused,
                       (unsigned long long)st->disconnected,
                       (unsigned long long)st->handshake_timeouts,
                       (unsigned long long)st->bad_lines, (unsigned long long)st->tx_dropped,
                       (unsigned long long)st->frames_in);
            }
        }
        printf("}");
    }
    printf("}\n");
    fflush(stdout);
    bus_close(&bus);
    return res.aborted ? EXIT_OVERRUN : 0;
}
