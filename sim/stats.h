/*
 * stats.h: running statistics of a positive quantity in bounded memory (execution times,
 * period errors), for runs of any length.
 *
 * Exact count, mean, min and max; percentiles from a histogram with logarithmic bins of 1%
 * relative width between STATS_LOW and STATS_HIGH (values outside go to the end bins), so a
 * percentile is the geometric middle of its bin: within 0.5% of the exact order statistic.
 * Memory: STATS_BINS 64-bit counters; time: one log() per sample.
 */
#ifndef SIM_STATS_H
#define SIM_STATS_H

#include <stdint.h>

#define STATS_LOW  1e-3 /* smallest resolved value (1 ns, in microseconds) */
#define STATS_HIGH 1e8  /* largest resolved value (100 s, in microseconds) */
#define STATS_BINS 2546 /* ceil(log(STATS_HIGH / STATS_LOW) / log(1.01)) */

typedef struct {
    uint64_t count;
    double sum;
    double min;
    double max;
    uint64_t bins[STATS_BINS];
} stats;

void stats_init(stats *s);
void stats_add(stats *s, double value);
double stats_mean(const stats *s);
/* The p-quantile (0 < p <= 1); 0 for an empty set. */
double stats_percentile(const stats *s, double p);

#endif
