/*
 * cycles.h: a CPU cycle counter and its calibration against CLOCK_MONOTONIC.
 *
 * x86-64: the TSC (rdtsc, fenced with lfence so the timed code cannot drift across the read);
 * aarch64: the generic timer cntvct_el0; elsewhere CLOCK_MONOTONIC in nanoseconds (1 GHz).
 * cycles_calibrate() measures the counter's rate over about 50 ms of CLOCK_MONOTONIC.
 */
#ifndef SIM_CYCLES_H
#define SIM_CYCLES_H

#include <stdint.h>

uint64_t cycles_now(void);
double cycles_calibrate(void);   /* counter ticks per second */
const char *cycles_source(void); /* "tsc", "cntvct" or "monotonic" */
double monotonic_seconds(void);

#endif
