/* stats.c: see stats.h. */
#include "stats.h"

#include <math.h>
#include <string.h>

static const double LOG_STEP = 0.00995033085316809; /* log(1.01) */

void stats_init(stats *s)
{
    memset(s, 0, sizeof *s);
}

void stats_add(stats *s, double value)
{
    long bin = 0;
    if (value > STATS_LOW) {
        bin = (long)(log(value / STATS_LOW) / LOG_STEP);
        bin = bin >= STATS_BINS ? STATS_BINS - 1 : bin;
    }
    s->bins[bin] += 1;
    if (s->count == 0 || value < s->min) {
        s->min = value;
    }
    if (s->count == 0 || value > s->max) {
        s->max = value;
    }
    s->count += 1;
    s->sum += value;
}

double stats_mean(const stats *s)
{
    return s->count > 0 ? s->sum / (double)s->count : 0.0;
}

double stats_percentile(const stats *s, double p)
{
    uint64_t rank;
    uint64_t seen = 0;
    long bin;
    if (s->count == 0) {
        return 0.0;
    }
    rank = (uint64_t)ceil(p * (double)s->count);
    rank = rank < 1 ? 1 : (rank > s->count ? s->count : rank);
    for (bin = 0; bin < STATS_BINS; ++bin) {
        seen += s->bins[bin];
        if (seen >= rank) {
            const double mid = STATS_LOW * exp(((double)bin + 0.5) * LOG_STEP);
            /* never outside what was seen */
            return mid < s->min ? s->min : (mid > s->max ? s->max : mid);
        }
    }
    return s->max;
}
