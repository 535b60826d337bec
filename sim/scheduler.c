/* scheduler.c: see scheduler.h. */
#define _POSIX_C_SOURCE 200809L
#include "scheduler.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cycles.h"
#include "lsvd/next_path_point.h"

static int compare_double(const void *a, const void *b)
{
    const double x = *(const double *)a;
    const double y = *(const double *)b;
    return (x > y) - (x < y);
}

static double percentile(const double *sorted, uint64_t n, double p)
{
    uint64_t k;
    if (n == 0) {
        return 0.0;
    }
    k = (uint64_t)ceil(p * (double)n) - 1u;
    return sorted[k < n ? k : n - 1];
}

static void timespec_add_ns(struct timespec *t, long long ns)
{
    long long total = (long long)t->tv_nsec + ns;
    t->tv_sec += (time_t)(total / 1000000000LL);
    t->tv_nsec = (long)(total % 1000000000LL);
    if (t->tv_nsec < 0) {
        t->tv_nsec += 1000000000L;
        t->tv_sec -= 1;
    }
}

/* One timed call of next_path_point; the injected overrun is part of the call (it is replayed
 * with it), the injected preemption is not. */
static uint64_t timed_call(const sim_schedule *s, uint64_t cycle, uint64_t deadline_cycles,
                           bool first, real_t angle[6], real_t next[6], real_t force[6], int *code)
{
    const uint64_t c0 = cycles_now();
    *code = next_path_point(angle, next, force);
    if ((int64_t)cycle == s->inject_overrun_at) {
        /* test hook: a slow call, for real, inside the timed region */
        while (cycles_now() - c0 <= deadline_cycles + deadline_cycles / 5u) {
        }
    }
    if (first && (int64_t)cycle == s->inject_preemption_at) {
        /* test hook: wall time passes inside the timed region, as when the host preempts us */
        struct timespec nap = {0, (long)(1.5e3 * s->deadline_us)};
        nanosleep(&nap, NULL);
    }
    return cycles_now() - c0;
}

static double ts_seconds(const struct timespec *t)
{
    return (double)t->tv_sec + 1e-9 * (double)t->tv_nsec;
}

int sim_run(const sim_schedule *s, lsvd_controller *ctrl, sim_plant *plant, sim_result *r)
{
    const double dt = 1.0 / s->rate_hz;
    const long long period_ns = (long long)llround(1e9 / s->rate_hz);
    double *exec_us = NULL;
    double *period_err = NULL;
    uint64_t cap = 0;
    uint64_t cycle;
    uint64_t deadline_cycles;
    struct timespec next_wake;
    double last_wake = 0.0;
    double period_sum = 0.0;
    uint64_t periods = 0;
    double progress_at;
    memset(r, 0, sizeof *r);
    r->abort_cycle = -1;
    r->exit_reason = "completed";
    r->period_us_min = 0.0;
    r->counter_hz = cycles_calibrate();
    deadline_cycles = (uint64_t)(s->deadline_us * 1e-6 * r->counter_hz);
    clock_gettime(CLOCK_MONOTONIC, &next_wake);
    progress_at = monotonic_seconds() + 1.0;

    for (cycle = 0; cycle < s->cycles; ++cycle) {
        real_t angle[6];
        real_t force[6];
        real_t next[6];
        uint64_t exec;
        lsvd_controller snapshot;
        bool replay_failed = false;
        int code;
        int i;
        if (s->stop != NULL && *s->stop) {
            r->exit_reason = "stopped";
            break;
        }
        if (s->mode == SIM_CLOCK_REALTIME) {
            double wake;
            double late;
            timespec_add_ns(&next_wake, period_ns);
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next_wake, NULL) == EINTR) {
            }
            wake = monotonic_seconds();
            if (cycle > 0) {
                const double p = wake - last_wake;
                if (periods < cap) {
                    period_err[periods] = fabs(p - dt) * 1e6;
                }
                period_sum += p;
                periods += 1;
                r->period_us_max = p * 1e6 > r->period_us_max ? p * 1e6 : r->period_us_max;
                r->period_us_min = (r->period_us_min == 0.0 || p * 1e6 < r->period_us_min)
                                       ? p * 1e6
                                       : r->period_us_min;
            }
            last_wake = wake;
            late = wake - ts_seconds(&next_wake);
            if (late > dt) {
                /* woke after the next slot: count the slots lost and keep the grid */
                const uint64_t lost = (uint64_t)(late / dt);
                r->missed_periods += lost;
                timespec_add_ns(&next_wake, (long long)lost * period_ns);
            }
        } else if (s->mode == SIM_CLOCK_SYNC) {
            if (s->sync_wait == NULL || !s->sync_wait(s->sync_ctx)) {
                r->exit_reason = (s->stop != NULL && *s->stop) ? "stopped" : "sync_ended";
                break;
            }
        }

        plant_sample(plant, angle, force);
        if (s->before_call != NULL) {
            s->before_call(s->hook_ctx, ctrl, (uint32_t)cycle);
        }
        snapshot = *ctrl;
        exec = timed_call(s, cycle, deadline_cycles, true, angle, next, force, &code);
        if (exec > deadline_cycles && !s->wall_deadline) {
            /* Replay the call from the controller's state before it: if a replay meets the
             * deadline, the host (OS preemption, hypervisor steal) made the first one late. */
            int attempt;
            for (attempt = 0; attempt < 3; ++attempt) {
                uint64_t again;
                *ctrl = snapshot;
                again = timed_call(s, cycle, deadline_cycles, false, angle, next, force, &code);
                if (again <= deadline_cycles) {
                    r->preempted_calls += 1;
                    break;
                }
            }
            if (attempt == 3) {
                replay_failed = true;
            }
        }
        if (cap == r->cycles) {
            double *grown;
            double *grown_p;
            cap = cap == 0 ? 4096u : 2u * cap;
            grown = (double *)realloc(exec_us, cap * sizeof *exec_us);
            grown_p = grown == NULL ? NULL : (double *)realloc(period_err, cap * sizeof *period_err);
            if (grown == NULL || grown_p == NULL) {
                free(grown != NULL ? grown : exec_us);
                free(period_err);
                return -1;
            }
            exec_us = grown;
            period_err = grown_p;
        }
        exec_us[r->cycles] = 1e6 * (double)exec / r->counter_hz;
        r->cycles += 1;
        r->exec_cycles_max = exec > r->exec_cycles_max ? exec : r->exec_cycles_max;

        if (exec > deadline_cycles && (s->wall_deadline || replay_failed)) {
            /* the manufacturer's loop: abort, leave the robot stopped where it is */
            r->aborted = true;
            r->abort_cycle = (int64_t)cycle;
            r->abort_time = (double)cycle * dt;
            r->abort_exec_cycles = exec;
            r->exit_reason = "deadline_overrun";
            plant_stop(plant);
            if (s->log != NULL) {
                csvlog_row(s->log, (uint32_t)cycle, (double)cycle * dt, angle, &ctrl->status,
                           (double)force[2], exec_us[r->cycles - 1] * 1e3, exec, SIM_STATUS_OVERRUN);
            }
            if (s->after_call != NULL) {
                s->after_call(s->hook_ctx, ctrl, angle, SIM_STATUS_OVERRUN,
                              exec_us[r->cycles - 1]);
            }
            break;
        }

        plant_command(plant, next);
        for (i = 0; i < 6; ++i) {
            const double step = fabs((double)next[i] - (double)angle[i]);
            r->step_max_seen = step > r->step_max_seen ? step : r->step_max_seen;
        }
        if (code > 0 && code < 8) {
            r->faults[code] += 1;
        }
        if (code == LSVD_CTRL_OK) {
            const double pe = (double)ctrl->status.pos_err;
            const double oe = (double)ctrl->status.ori_err;
            r->regions_seen = (uint8_t)(r->regions_seen | (1u << (ctrl->status.regions & 7)));
            r->pos_err_max = pe > r->pos_err_max ? pe : r->pos_err_max;
            r->ori_err_max = oe > r->ori_err_max ? oe : r->ori_err_max;
            r->pos_err_final = pe;
            r->ori_err_final = oe;
            if (ctrl->status.limited != 0u) {
                r->limited_cycles += 1;
            }
        }
        if (s->log != NULL) {
            csvlog_row(s->log, (uint32_t)cycle, (double)cycle * dt, angle, &ctrl->status,
                       (double)force[2], exec_us[r->cycles - 1] * 1e3, exec, code);
        }
        if (s->after_call != NULL) {
            s->after_call(s->hook_ctx, ctrl, next, code, exec_us[r->cycles - 1]);
        }
        plant_advance(plant, dt);

        if (s->progress && monotonic_seconds() > progress_at) {
            progress_at += 1.0;
            fprintf(stderr, "\rlsvd-sim: cycle %llu/%llu  t = %.2f s  pos_err = %.4f m   ",
                    (unsigned long long)cycle + 1u, (unsigned long long)s->cycles,
                    (double)cycle * dt, (double)ctrl->status.pos_err);
        }
    }
    if (s->progress) {
        fprintf(stderr, "\n");
    }

    if (r->aborted) {
        /* the robot stays stopped; log what the plant does without commands */
        uint32_t k;
        for (k = 0; k < s->post_abort_cycles; ++k) {
            real_t angle[6];
            real_t force[6];
            const uint64_t c = (uint64_t)r->abort_cycle + 1u + k;
            plant_advance(plant, dt);
            plant_sample(plant, angle, force);
            if (s->log != NULL) {
                csvlog_row(s->log, (uint32_t)c, (double)c * dt, angle, &ctrl->status,
                           (double)force[2], 0.0, 0u, SIM_STATUS_NOT_CALLED);
            }
        }
    }
    memcpy(r->final_q, plant->q, sizeof r->final_q);

    if (r->cycles > 0) {
        uint64_t i;
        double sum = 0.0;
        for (i = 0; i < r->cycles; ++i) {
            sum += exec_us[i];
        }
        r->exec_us_mean = sum / (double)r->cycles;
        qsort(exec_us, (size_t)r->cycles, sizeof *exec_us, compare_double);
        r->exec_us_p50 = percentile(exec_us, r->cycles, 0.50);
        r->exec_us_p99 = percentile(exec_us, r->cycles, 0.99);
        r->exec_us_max = exec_us[r->cycles - 1];
    }
    if (periods > 0) {
        const uint64_t np = periods < cap ? periods : cap;
        r->period_us_mean = 1e6 * period_sum / (double)periods;
        qsort(period_err, (size_t)np, sizeof *period_err, compare_double);
        r->period_err_us_p50 = percentile(period_err, np, 0.50);
        r->period_err_us_p99 = percentile(period_err, np, 0.99);
        r->period_err_us_max = period_err[np - 1];
    }
    free(exec_us);
    free(period_err);
    return 0;
}
