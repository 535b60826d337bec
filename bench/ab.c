/*
 * ab.c: two firmware builds' controller steps side by side in one process, for `make ab`
 * (bench/ab.py builds and runs it). Side A is another revision's firmware, side B the working
 * tree's (bench/ab_side.c, linked once per side). Each side runs two controllers, one on the
 * structured kinematics and one on the generic ones, along the robot's default path from the
 * paper's pose.
 *
 *   lsvd-ab ROBOT PAIRS CHUNK   -> one JSON line
 *
 * A pair is four chunks of CHUNK steps, each timed alone: A's and B's structured controller,
 * then both generic ones, A first in even pairs and B first in odd ones. A chunk lasts well under
 * a millisecond, far shorter than the seconds over which a shared machine changes speed, so both
 * sides' chunks of a pair ran at one speed: the median of the pairs' B/A ratios of chunk medians
 * holds whichever speed that was. Two builds of one source come out within about 1% of 1.
 * Reported: each controller's median step over all its chunks (counter ticks, less the counter's
 * own overhead), the median (p10, p90) of the pairs' B/A ratios, each side's generic/structured
 * speedup, and whether the four controllers' final joint angles agree between the sides (bit
 * for bit: a change that alters a result shows here). Exit status: 0; 1 a step faulted (which
 * one on stderr); 2 bad arguments, an unknown robot or no memory.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cycles.h"

int ab_a_setup(const char *robot);
int ab_a_chunk(int kind, int n, double *cycles);
void ab_a_state(int kind, double q[6]);
int ab_b_setup(const char *robot);
int ab_b_chunk(int kind, int n, double *cycles);
void ab_b_state(int kind, double q[6]);

enum { SIDE_A, SIDE_B, SIDES };
enum { STRUCTURED, GENERIC, KINDS };

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a;
    const double y = *(const double *)b;
    return (x > y) - (x < y);
}

/* v's value at fraction p in [0, 1] by nearest rank, v sorted in place */
static double rank(double *v, size_t n, double p)
{
    size_t k;
    qsort(v, n, sizeof v[0], cmp);
    k = (size_t)ceil(p * (double)n);
    k = k == 0 ? 0 : k - 1;
    return v[k < n ? k : n - 1];
}

/* the counter's own cost: the median of 10,001 empty measurements */
static double counter_overhead(void)
{
    static double d[10001];
    size_t i;
    for (i = 0; i < sizeof d / sizeof d[0]; ++i) {
        const uint64_t c0 = cycles_now();
        const uint64_t c1 = cycles_now();
        d[i] = (double)(c1 - c0);
    }
    return rank(d, sizeof d / sizeof d[0], 0.5);
}

static int chunk(int side, int kind, int n, double *cycles)
{
    const int rc = side == SIDE_A ? ab_a_chunk(kind, n, cycles) : ab_b_chunk(kind, n, cycles);
    if (rc != 0) {
        fprintf(stderr, "lsvd-ab: side %c's %s controller faulted (%d)\n", "AB"[side],
                kind == STRUCTURED ? "structured" : "generic", rc);
    }
    return rc;
}

int main(int argc, char **argv)
{
    const char *robot;
    long pairs;
    long n;
    double overhead;
    double *all[SIDES][KINDS];
    double *ratio[KINDS];
    double *speedup[SIDES];
    double *buf;
    double q[SIDES][KINDS][6];
    long p;
    int side;
    int kind;
    if (argc != 4 || (pairs = atol(argv[2])) < 1 || (n = atol(argv[3])) < 1) {
        fprintf(stderr, "usage: lsvd-ab ROBOT PAIRS CHUNK (PAIRS, CHUNK >= 1; see bench/ab.c)\n");
        return 2;
    }
    robot = argv[1];
    if (ab_a_setup(robot) != 0 || ab_b_setup(robot) != 0) {
        fprintf(stderr, "lsvd-ab: a side does not know robot %s or refused its configuration\n",
                robot);
        return 2;
    }
    buf = malloc((size_t)n * sizeof buf[0]);
    for (kind = 0; kind < KINDS; ++kind) {
        ratio[kind] = malloc((size_t)pairs * sizeof(double));
        for (side = 0; side < SIDES; ++side) {
            all[side][kind] = malloc((size_t)(pairs * n) * sizeof(double));
            if (all[side][kind] == NULL) {
                return 2;
            }
        }
        if (ratio[kind] == NULL) {
            return 2;
        }
    }
    speedup[SIDE_A] = malloc((size_t)pairs * sizeof(double));
    speedup[SIDE_B] = malloc((size_t)pairs * sizeof(double));
    if (buf == NULL || speedup[SIDE_A] == NULL || speedup[SIDE_B] == NULL) {
        return 2;
    }
    overhead = counter_overhead();
    for (p = 0; p < pairs; ++p) {
        double median[SIDES][KINDS];
        for (kind = 0; kind < KINDS; ++kind) {
            int turn;
            for (turn = 0; turn < SIDES; ++turn) {
                long i;
                side = (int)(p & 1) ^ turn; /* A first in even pairs, B first in odd ones */
                if (chunk(side, kind, (int)n, buf) != 0) {
                    return 1;
                }
                for (i = 0; i < n; ++i) {
                    buf[i] = buf[i] > overhead ? buf[i] - overhead : 0.0;
                }
                memcpy(all[side][kind] + p * n, buf, (size_t)n * sizeof buf[0]);
                median[side][kind] = rank(buf, (size_t)n, 0.5);
            }
            ratio[kind][p] = median[SIDE_B][kind] / median[SIDE_A][kind];
        }
        for (side = 0; side < SIDES; ++side) {
            speedup[side][p] = median[side][GENERIC] / median[side][STRUCTURED];
        }
    }
    for (kind = 0; kind < KINDS; ++kind) {
        ab_a_state(kind, q[SIDE_A][kind]);
        ab_b_state(kind, q[SIDE_B][kind]);
    }
    printf("{\"robot\": \"%s\", \"pairs\": %ld, \"chunk\": %ld, \"counter\": \"%s\", "
           "\"counter_overhead\": %.0f",
           robot, pairs, n, cycles_source(), overhead);
    for (kind = 0; kind < KINDS; ++kind) {
        const char *name = kind == STRUCTURED ? "structured" : "generic";
        double dq = 0.0;
        int j;
        for (j = 0; j < 6; ++j) {
            const double d = fabs(q[SIDE_B][kind][j] - q[SIDE_A][kind][j]);
            dq = d > dq ? d : dq;
        }
        printf(", \"%s\": {\"a_p50\": %.1f, \"b_p50\": %.1f, \"ratio_median\": %.4f, "
               "\"ratio_p10\": %.4f, \"ratio_p90\": %.4f, \"identical\": %s, \"max_dq\": %.3g}",
               name, rank(all[SIDE_A][kind], (size_t)(pairs * n), 0.5),
               rank(all[SIDE_B][kind], (size_t)(pairs * n), 0.5),
               rank(ratio[kind], (size_t)pairs, 0.5), rank(ratio[kind], (size_t)pairs, 0.1),
               rank(ratio[kind], (size_t)pairs, 0.9),
               memcmp(q[SIDE_A][kind], q[SIDE_B][kind], sizeof q[SIDE_A][kind]) == 0 ? "true"
                                                                                     : "false",
               dq);
    }
    printf(", \"speedup_a\": %.4f, \"speedup_b\": %.4f}\n",
           rank(speedup[SIDE_A], (size_t)pairs, 0.5), rank(speedup[SIDE_B], (size_t)pairs, 0.5));
    return 0;
}
