/* cycles.c: see cycles.h. */
#define _POSIX_C_SOURCE 200809L
#include "cycles.h"

#include <time.h>

double monotonic_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#if defined(__x86_64__)
uint64_t cycles_now(void)
{
    uint32_t lo;
    uint32_t hi;
    __asm__ __volatile__("lfence\n\trdtsc\n\tlfence" : "=a"(lo), "=d"(hi)::"memory");
    return ((uint64_t)hi << 32) | lo;
}
const char *cycles_source(void)
{
    return "tsc";
}
#elif defined(__aarch64__)
uint64_t cycles_now(void)
{
    uint64_t v;
    __asm__ __volatile__("isb\n\tmrs %0, cntvct_el0" : "=r"(v)::"memory");
    return v;
}
const char *cycles_source(void)
{
    return "cntvct";
}
#else
uint64_t cycles_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}
const char *cycles_source(void)
{
    return "monotonic";
}
#endif

double cycles_calibrate(void)
{
    const double t0 = monotonic_seconds();
    const uint64_t c0 = cycles_now();
    double t1;
    uint64_t c1;
    struct timespec nap = {0, 50000000L};
    nanosleep(&nap, NULL);
    t1 = monotonic_seconds();
    c1 = cycles_now();
    return (double)(c1 - c0) / (t1 - t0);
}
