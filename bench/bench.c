/*
 * bench.c: timings of the firmware's solvers per call, LAPACK's dgesvd pseudo-inverse, and the
 * whole control cycle. Built twice (float and double firmware) by `make bench`; driven by
 * host/lsvd/tools/bench.py, which gives it the inputs and compares the outputs.
 *
 *   bench-f32|bench-f64 solvers ROBOT IN.bin OUT_PREFIX   -> one JSON line of timings; OUT_PREFIX.
 *                                                             NAME.bin with every solver's qdot
 *   bench-f32 cycle CYCLES [ROBOT [generic]]              -> JSON line: the control cycle
 *   bench-f32 cycle-pair CYCLES [ROBOT]                   -> JSON line: the structured and the
 *                                                             generic kinematics' cycles in
 *                                                             alternating chunks, and their ratio
 *
 * IN.bin: N records of 12 doubles (q, xdot). Every call is timed alone with the cycle counter;
 * the counter's own overhead (median of empty measurements) is subtracted. The cycles start at
 * the paper's pose; where a step faults there (a robot whose limits exclude it, such as the
 * SCARA's quill), the run says so on stderr and exits 1 without timings.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cycles.h"
#include "lsvd/controller.h"
#include "lsvd/error.h"
#include "lsvd/kinematics.h"
#include "lsvd/lsvd.h"
#include "lsvd/pose.h"
#include "lsvd/reference.h"
#include "lsvd/solve.h"
#if defined(LSVD_REAL_DOUBLE) && defined(WITH_LAPACKE)
#include <lapacke.h>
#endif

static double hz;
static double overhead_cycles;

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a;
    const double y = *(const double *)b;
    return (x > y) - (x < y);
}

static double pct(double *v, size_t n, double p)
{
    size_t k = (size_t)ceil(p * (double)n);
    return v[(k == 0 ? 1 : k) - 1 < n ? (k == 0 ? 1 : k) - 1 : n - 1];
}

static void report(const char *name, double *ns, size_t n, int first)
{
    double sum = 0.0;
    size_t i;
    for (i = 0; i < n; ++i) {
        sum += ns[i];
    }
    qsort(ns, n, sizeof *ns, cmp);
    printf("%s\"%s\": {\"ns_median\": %.2f, \"ns_p99\": %.2f, \"ns_p9999\": %.2f, \"ns_max\": %.2f,"
           " \"ns_mean\": %.2f, \"n\": %zu}",
           first ? "" : ", ", name, pct(ns, n, 0.5), pct(ns, n, 0.99), pct(ns, n, 0.9999),
           ns[n - 1], sum / (double)n, n);
}

static void calibrate(void)
{
    double e[2001];
    int i;
    hz = cycles_calibrate();
    for (i = 0; i < 2001; ++i) {
        const uint64_t a = cycles_now();
        const uint64_t b = cycles_now();
        e[i] = (double)(b - a);
    }
    qsort(e, 2001, sizeof e[0], cmp);
    overhead_cycles = e[1000];
}

static double ns_of(uint64_t c)
{
    const double d = (double)c - overhead_cycles;
    return (d > 0.0 ? d : 0.0) * 1e9 / hz;
}

static void to_real6(const double *in, real_t *out)
{
    int i;
    for (i = 0; i < 6; ++i) {
        out[i] = (real_t)in[i];
    }
}

static int write_out(const char *prefix, const char *name, const double *q, size_t n)
{
    char path[512];
    FILE *f;
    snprintf(path, sizeof path, "%s.%s.bin", prefix, name);
    f = fopen(path, "wb");
    if (f == NULL || fwrite(q, sizeof(double), 6 * n, f) != 6 * n) {
        fprintf(stderr, "bench: cannot write %s\n", path);
        return -1;
    }
    fclose(f);
    return 0;
}

/* KDL's ChainIkSolverVel_wdls as kdl_bench.cpp sets it (setLambda, setEps), and as the firmware's
 * wdls_kdl row reproduces it */
#define KDL_LAMBDA ((real_t)0.04)
#define KDL_EPS    ((real_t)0.04)

enum {
    S_KERNEL,
    S_KERNEL_RESTRICTED,
    S_FROM_Q,
    S_FROM_Q_GENERIC,
    S_DLSI,
    S_PINV,
    S_WDLS_KDL,
    S_SVF,
    S_LAPACK,
    S_COUNT
};

#define PAIR_CHUNK 2000

/* The median (p10, p90; nearest rank) of a pair list's ratios, printed as JSON fields. */
static void print_ratios(double *ratio, size_t pairs)
{
    qsort(ratio, pairs, sizeof ratio[0], cmp);
    printf("\"speedup\": %.4f, \"speedup_p10\": %.4f, \"speedup_p90\": %.4f",
           pct(ratio, pairs, 0.5), pct(ratio, pairs, 0.1), pct(ratio, pairs, 0.9));
}

/* lsvd_solve with the structured kinematics and with the generic ones (lsvd_from_q), in
 * alternating chunks of PAIR_CHUNK configurations, as cycle_pair() does for the controller
 * step; prints ", \"from_q_pair\": {...}". ns: scratch of n doubles. */
static void from_q_pair(const lsvd_robot *robot, const lsvd_params *params, const double *in,
                        size_t n, double *ns)
{
    const size_t pairs = n / PAIR_CHUNK;
    double ratio[64];
    size_t p;
    size_t used = pairs < 64 ? pairs : 64;
    for (p = 0; p < used; ++p) {
        double p50[2];
        int turn;
        for (turn = 0; turn < 2; ++turn) {
            const int v = (int)(p & 1u) ^ turn; /* the structured first in even pairs */
            size_t k;
            for (k = 0; k < PAIR_CHUNK; ++k) {
                const double *row = in + 12 * (p * PAIR_CHUNK + k);
                real_t q[6];
                real_t x[6];
                real_t qd[6];
                uint64_t c0;
                to_real6(row, q);
                to_real6(row + 6, x);
                c0 = cycles_now();
                if (v == 0) {
                    lsvd_solve(robot, q, x, params->eps, LSVD_METHOD_LSVD, qd);
                } else {
                    lsvd_solve_generic(robot, q, x, params->eps, LSVD_METHOD_LSVD, qd);
                }
                ns[k] = ns_of(cycles_now() - c0);
            }
            qsort(ns, PAIR_CHUNK, sizeof ns[0], cmp);
            p50[v] = pct(ns, PAIR_CHUNK, 0.5);
        }
        ratio[p] = p50[0] > 0.0 ? p50[1] / p50[0] : 0.0;
    }
    printf(", \"from_q_pair\": {\"chunk\": %d, \"pairs\": %zu", PAIR_CHUNK, used);
    if (used > 0) {
        printf(", ");
        print_ratios(ratio, used);
    }
    printf("}");
}

static int solvers(const char *robot_name, const char *in_path, const char *prefix)
{
    lsvd_robot robot;
    lsvd_params params;
    FILE *f = fopen(in_path, "rb");
    long size;
    size_t n;
    size_t k;
    int s;
    double *in;
    double *out;
    double *ns;
    const char *names[S_COUNT] = {"lsvd_kernel",
                                  "lsvd_kernel_elbow_restricted",
                                  "lsvd_from_q",
                                  "lsvd_from_q_generic",
                                  "dlsi",
                                  "pinv_jacobi",
                                  "wdls_kdl",
                                  "svf",
                                  "lapack_dgesvd_pinv"};
    if (f == NULL || lsvd_robot_preset(&robot, robot_name) != 0) {
        fprintf(stderr, "bench: cannot read %s or unknown robot %s\n", in_path, robot_name);
        return 2;
    }
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fseek(f, 0, SEEK_SET);
    n = (size_t)size / (12 * sizeof(double));
    in = malloc((size_t)size);
    out = malloc(6 * n * sizeof(double));
    ns = malloc(n * sizeof(double));
    if (in == NULL || out == NULL || ns == NULL || fread(in, 1, (size_t)size, f) != (size_t)size) {
        fprintf(stderr, "bench: out of memory or short read\n");
        return 2;
    }
    fclose(f);
    lsvd_params_init(&params, (real_t)0.04);
    calibrate();
    printf("{\"real_bytes\": %d, \"counter_hz\": %.0f, \"overhead_cycles\": %.1f, \"n\": %zu, "
           "\"solvers\": {",
           (int)sizeof(real_t), hz, overhead_cycles, n);
    for (s = 0; s < S_COUNT; ++s) {
#if !(defined(LSVD_REAL_DOUBLE) && defined(WITH_LAPACKE))
        if (s == S_LAPACK) {
            continue;
        }
#endif
        if ((s == S_DLSI || s == S_PINV || s == S_WDLS_KDL || s == S_SVF || s == S_LAPACK) &&
            sizeof(real_t) == 4) {
            continue; /* the references run in double */
        }
        for (k = 0; k < n; ++k) {
            real_t q[6];
            real_t x[6];
            real_t qd[6];
            lsvd_frames fr;
            lsvd_pose pose;
            real_t J[36];
            uint64_t c0;
            uint64_t c1;
            int i;
            to_real6(in + 12 * k, q);
            to_real6(in + 12 * k + 6, x);
            lsvd_pose_eval(&robot, q, params.eps, &pose);
            lsvd_frames_eval(&robot, q, &fr);
            lsvd_jacobian(&robot, &fr, J);
            c0 = cycles_now();
            switch (s) {
            case S_KERNEL:
                lsvd_inverse(&robot, &params, LSVD_METHOD_LSVD, &pose.factors, x, qd);
                break;
            case S_KERNEL_RESTRICTED:
                lsvd_inverse(&robot, &params, LSVD_METHOD_ELBOW_RESTRICTED, &pose.factors, x, qd);
                break;
            case S_FROM_Q:
                lsvd_solve(&robot, q, x, params.eps, LSVD_METHOD_LSVD, qd);
                break;
            case S_FROM_Q_GENERIC:
                lsvd_solve_generic(&robot, q, x, params.eps, LSVD_METHOD_LSVD, qd);
                break;
            case S_DLSI:
                lsvd_dlsi_inverse(J, params.eps, x, qd);
                break;
            case S_PINV:
                lsvd_pinv_inverse(J, x, qd);
                break;
            case S_WDLS_KDL: /* as kdl-bench sets KDL's solver: setLambda, setEps */
                lsvd_wdls_kdl_inverse(J, KDL_LAMBDA, KDL_EPS, x, qd);
                break;
            case S_SVF:
                lsvd_svf_inverse(J, params.eps, params.eps, x, qd);
                break;
            default:
#if defined(LSVD_REAL_DOUBLE) && defined(WITH_LAPACKE)
            {
                /* pinv(J) x with U, S, V^T from dgesvd, cut-off as numpy's */
                double A[36];
                double S[6];
                double U[36];
                double VT[36];
                double superb[5];
                double tmp[6];
                int r;
                int c;
                memcpy(A, J, sizeof A);
                LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'A', 'A', 6, 6, A, 6, S, U, 6, VT, 6, superb);
                for (c = 0; c < 6; ++c) {
                    double d = 0.0;
                    for (r = 0; r < 6; ++r) {
                        d += U[6 * r + c] * x[r];
                    }
                    tmp[c] = S[c] > 6.0 * 2.220446049250313e-16 * S[0] ? d / S[c] : 0.0;
                }
                for (r = 0; r < 6; ++r) {
                    double d = 0.0;
                    for (c = 0; c < 6; ++c) {
                        d += VT[6 * c + r] * tmp[c];
                    }
                    qd[r] = d;
                }
            }
#endif
            break;
            }
            c1 = cycles_now();
            ns[k] = ns_of(c1 - c0);
            for (i = 0; i < 6; ++i) {
                out[6 * k + i] = (double)qd[i];
            }
        }
        report(names[s], ns, n, s == 0);
        if (write_out(prefix, names[s], out, n) != 0) {
            return 2;
        }
    }
    printf("}");
    from_q_pair(&robot, &params, in, n, ns);
    printf("}\n");
    return 0;
}

/* One controller on the robot's default path from the paper's pose q0 = (0, 120, -60, 0, 0, 0)
 * deg, the skeletons' home (the other presets' homes differ: lsvd_robot_preset_home). */
static int start_controller(lsvd_controller *ctrl, const char *robot, bool generic, real_t q[6])
{
    lsvd_controller_config cfg;
    const real_t q0[6] = {0, (real_t)2.0943951023931953, (real_t)-1.0471975511965976, 0, 0, 0};
    if (lsvd_controller_config_init(&cfg, robot) != 0) {
        fprintf(stderr, "bench: unknown robot %s\n", robot);
        return 2;
    }
    cfg.generic_kinematics = generic;
    if (lsvd_controller_init(ctrl, &cfg) != 0) {
        fprintf(stderr, "bench: the controller refused the configuration of %s\n", robot);
        return 2;
    }
    memcpy(q, q0, sizeof q0);
    return 0;
}

/* n steps of ctrl, each timed alone (counter cycles less the counter's overhead) into cyc; the
 * robot follows exactly (the next reading is the command). Returns 0, or the code of the first
 * step that faulted, after reporting it: a step that held the robot timed the fault path. */
static int time_steps(lsvd_controller *ctrl, real_t q[6], long n, double *cyc)
{
    const real_t force[6] = {0, 0, 0, 0, 0, 0};
    long k;
    for (k = 0; k < n; ++k) {
        real_t next[6];
        const uint64_t c0 = cycles_now();
        const int rc = lsvd_controller_step(ctrl, q, next, force);
        const uint64_t c1 = cycles_now();
        const double d = (double)(c1 - c0) - overhead_cycles;
        if (rc != 0) {
            fprintf(stderr, "bench: step %lu of the run faulted (%d, %s): no timing reported\n",
                    (unsigned long)ctrl->status.cycle, rc, lsvd_error_text(rc));
            return rc;
        }
        cyc[k] = d > 0 ? d : 0;
        memcpy(q, next, 6 * sizeof q[0]);
    }
    return 0;
}

static int cycle(long cycles, const char *robot, bool generic)
{
    static lsvd_controller ctrl;
    real_t q[6];
    double *ns = malloc((size_t)cycles * sizeof(double));
    double *cyc = malloc((size_t)cycles * sizeof(double));
    long k;
    if (ns == NULL || cyc == NULL || start_controller(&ctrl, robot, generic, q) != 0) {
        return 2;
    }
    calibrate();
    if (time_steps(&ctrl, q, cycles, cyc) != 0) {
        return 1;
    }
    for (k = 0; k < cycles; ++k) {
        ns[k] = cyc[k] * 1e9 / hz;
    }
    qsort(ns, (size_t)cycles, sizeof *ns, cmp);
    qsort(cyc, (size_t)cycles, sizeof *cyc, cmp);
    printf("{\"cycles\": %ld, \"counter_hz\": %.0f, \"ns_p50\": %.2f, \"ns_p99\": %.2f, "
           "\"ns_p9999\": %.2f, \"ns_max\": %.2f, \"cycles_p50\": %.0f, \"cycles_p99\": %.0f, "
           "\"cycles_p9999\": %.0f, \"cycles_max\": %.0f, \"budget_fraction_max\": %.6f, "
           "\"pos_err_final\": %.6g}\n",
           cycles, hz, pct(ns, (size_t)cycles, 0.5), pct(ns, (size_t)cycles, 0.99),
           pct(ns, (size_t)cycles, 0.9999), ns[cycles - 1], pct(cyc, (size_t)cycles, 0.5),
           pct(cyc, (size_t)cycles, 0.99), pct(cyc, (size_t)cycles, 0.9999), cyc[cycles - 1],
           ns[cycles - 1] / 1.5e6, (double)ctrl.status.pos_err);
    return 0;
}

/* The structured and the generic kinematics' steps in one process, in alternating chunks of
 * PAIR_CHUNK steps each: a chunk of one, then a chunk of the other, each controller going on
 * along its own path. A chunk lasts about a millisecond, far shorter than the seconds for which
 * a shared machine changes speed, so the two chunks of a pair ran on the same machine: the
 * ratio of their medians holds whichever speed that was. The pairs alternate which variant
 * runs first. Prints both variants' p50 over all their steps and the median (p10, p90; nearest
 * rank) of the pairs' ratios. */
static int cycle_pair(long cycles, const char *robot)
{
    static lsvd_controller ctrl[2]; /* 0: structured kinematics, 1: generic */
    const long pairs = cycles / PAIR_CHUNK;
    const size_t total = (size_t)pairs * PAIR_CHUNK;
    real_t q[2][6];
    double *all[2];
    double *ratio;
    double chunk[PAIR_CHUNK];
    double p50[2];
    long p;
    int v;
    if (pairs < 1) {
        fprintf(stderr, "bench: cycle-pair needs at least %d cycles\n", PAIR_CHUNK);
        return 2;
    }
    ratio = malloc((size_t)pairs * sizeof(double));
    all[0] = malloc(total * sizeof(double));
    all[1] = malloc(total * sizeof(double));
    if (ratio == NULL || all[0] == NULL || all[1] == NULL ||
        start_controller(&ctrl[0], robot, false, q[0]) != 0 ||
        start_controller(&ctrl[1], robot, true, q[1]) != 0) {
        return 2;
    }
    calibrate();
    for (p = 0; p < pairs; ++p) {
        int turn;
        for (turn = 0; turn < 2; ++turn) {
            v = (int)(p & 1) ^ turn; /* the structured first in even pairs, second in odd ones */
            if (time_steps(&ctrl[v], q[v], PAIR_CHUNK, chunk) != 0) {
                return 1;
            }
            memcpy(all[v] + p * PAIR_CHUNK, chunk, sizeof chunk);
            qsort(chunk, PAIR_CHUNK, sizeof chunk[0], cmp);
            p50[v] = pct(chunk, PAIR_CHUNK, 0.5);
        }
        ratio[p] = p50[0] > 0.0 ? p50[1] / p50[0] : 0.0;
    }
    for (v = 0; v < 2; ++v) {
        qsort(all[v], total, sizeof all[v][0], cmp);
        p50[v] = pct(all[v], total, 0.5);
    }
    printf("{\"cycles\": %zu, \"chunk\": %d, \"pairs\": %ld, \"counter_hz\": %.0f, "
           "\"structured_cycles_p50\": %.0f, \"generic_cycles_p50\": %.0f, "
           "\"structured_ns_p50\": %.2f, \"generic_ns_p50\": %.2f, ",
           total, PAIR_CHUNK, pairs, hz, p50[0], p50[1], p50[0] * 1e9 / hz, p50[1] * 1e9 / hz);
    print_ratios(ratio, (size_t)pairs);
    printf(", \"pos_err_final\": [%.6g, %.6g]}\n", (double)ctrl[0].status.pos_err,
           (double)ctrl[1].status.pos_err);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 5 && strcmp(argv[1], "solvers") == 0) {
        return solvers(argv[2], argv[3], argv[4]);
    }
    if ((argc >= 3 && argc <= 5) && strcmp(argv[1], "cycle") == 0) {
        return cycle(atol(argv[2]), argc >= 4 ? argv[3] : "irb2000",
                     argc == 5 && strcmp(argv[4], "generic") == 0);
    }
    if ((argc == 3 || argc == 4) && strcmp(argv[1], "cycle-pair") == 0) {
        return cycle_pair(atol(argv[2]), argc == 4 ? argv[3] : "irb2000");
    }
    fprintf(stderr, "usage: bench solvers ROBOT IN.bin OUT_PREFIX | bench cycle CYCLES [ROBOT "
                    "[generic]] | bench cycle-pair CYCLES [ROBOT]\n"
                    "(run by `make bench`; see host/lsvd/tools/bench.py)\n");
    return 2;
}
