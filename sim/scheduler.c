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
#include "stats.h"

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

/* Realtime mode: sleep to the next slot of the grid; count the slots lost when the loop woke
 * after the next one had begun, tell the controller and report a stall. */
static void wait_for_slot(const sim_schedule *s, lsvd_controller *ctrl, sim_result *r,
                          struct timespec *next_wake, double *last_wake, uint64_t cycle)
{
    const double dt = 1.0 / s->rate_hz;
    const long long period_ns = (long long)llround(1e9 / s->rate_hz);
    double wake;
    double late;
    timespec_add_ns(next_wake, period_ns);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, next_wake, NULL) == EINTR) {
    }
    wake = monotonic_seconds();
    if (cycle > 0) {
        const double p = wake - *last_wake;
        stats_add(&r->period, p * 1e6);
        stats_add(&r->period_err, fabs(p - dt) * 1e6);
    }
    *last_wake = wake;
    late = wake - ts_seconds(next_wake);
    if (late > dt) {
        /* woke after the next slot: count the slots lost and keep the grid */
        const uint64_t lost = (uint64_t)(late / dt);
        r->missed_periods += lost;
        r->longest_gap_periods = lost > r->longest_gap_periods ? lost : r->longest_gap_periods;
        timespec_add_ns(next_wake, (long long)lost * period_ns);
        /* the robot held its last command meanwhile */
        lsvd_controller_missed(ctrl, lost > UINT32_MAX ? UINT32_MAX : (uint32_t)lost);
        if (s->stall_periods_max > 0 && lost > s->stall_periods_max) {
            r->stalls += 1;
            if (s->on_stall != NULL) {
                s->on_stall(s->hook_ctx, lost);
            }
        }
    }
}

/* Waits for this cycle's turn: a stop request, the realtime grid or a SYNC. Returns false, with
 * the reason, when the run ends instead. */
static bool wait_turn(const sim_schedule *s, lsvd_controller *ctrl, sim_result *r,
                      struct timespec *next_wake, double *last_wake, uint64_t cycle)
{
    if (s->stop != NULL && *s->stop) {
        r->exit_reason = "stopped";
        return false;
    }
    if (s->mode == SIM_CLOCK_REALTIME) {
        wait_for_slot(s, ctrl, r, next_wake, last_wake, cycle);
    } else if (s->mode == SIM_CLOCK_SYNC) {
        if (s->sync_wait == NULL || !s->sync_wait(s->sync_ctx)) {
            r->exit_reason = (s->stop != NULL && *s->stop) ? "stopped" : "sync_ended";
            return false;
        }
    }
    return true;
}

/* The timed call; one over the deadline is replayed (up to three times) from the controller's
 * state before it: if a replay meets the deadline, the host (OS preemption, hypervisor steal)
 * made the first one late. Returns the first call's cycles; *overran: no call met the deadline
 * (or the first did not and wall_deadline is set). */
static uint64_t call(const sim_schedule *s, lsvd_controller *ctrl, sim_result *r, uint64_t cycle,
                     uint64_t deadline_cycles, real_t angle[6], real_t next[6], real_t force[6],
                     int *code, bool *overran)
{
    const lsvd_controller snapshot = *ctrl;
    const uint64_t exec = timed_call(s, cycle, deadline_cycles, true, angle, next, force, code);
    int attempt;
    *overran = exec > deadline_cycles;
    if (!*overran || s->wall_deadline) {
        return exec;
    }
    for (attempt = 0; attempt < 3; ++attempt) {
        *ctrl = snapshot;
        if (timed_call(s, cycle, deadline_cycles, false, angle, next, force, code) <=
            deadline_cycles) {
            r->preempted_calls += 1;
            *overran = false;
            break;
        }
    }
    return exec;
}

/* The manufacturer's loop on an overrun: abort, leave the robot stopped where it is. */
static void abort_run(const sim_schedule *s, const lsvd_controller *ctrl, sim_plant *plant,
                      sim_result *r, uint64_t cycle, const real_t angle[6], const real_t force[6],
                      uint64_t exec, double exec_us)
{
    const double t = (double)cycle * (1.0 / s->rate_hz);
    r->aborted = true;
    r->abort_cycle = (int64_t)cycle;
    r->abort_time = t;
    r->abort_exec_cycles = exec;
    r->exit_reason = "deadline_overrun";
    plant_stop(plant);
    if (s->log != NULL) {
        csvlog_row(s->log, (uint32_t)cycle, t, angle, &ctrl->status, force, &plant->touch,
                   exec_us * 1e3, exec, SIM_STATUS_OVERRUN);
    }
    if (s->after_call != NULL) {
        s->after_call(s->hook_ctx, ctrl, angle, SIM_STATUS_OVERRUN, exec_us);
    }
}

static double norm3(const real_t v[3])
{
    return sqrt((double)v[0] * (double)v[0] + (double)v[1] * (double)v[1] +
                (double)v[2] * (double)v[2]);
}

/* What a completed call did: its step, the tool's speeds, its fault or the errors tracked. */
static void record(sim_result *r, const lsvd_controller_status *status, const real_t angle[6],
                   const real_t next[6], int code)
{
    const double v = norm3(&status->twist[0]);
    const double w = norm3(&status->twist[3]);
    int i;
    for (i = 0; i < 6; ++i) {
        const double step = fabs((double)next[i] - (double)angle[i]);
        r->step_max_seen = step > r->step_max_seen ? step : r->step_max_seen;
    }
    r->tool_speed_max_seen = v > r->tool_speed_max_seen ? v : r->tool_speed_max_seen;
    r->tool_angular_speed_max_seen =
        w > r->tool_angular_speed_max_seen ? w : r->tool_angular_speed_max_seen;
    if (code > 0 && code < LSVD_CTRL_FAULT_COUNT) {
        r->faults[code] += 1;
    }
    if (code == LSVD_CTRL_OK) {
        const double pe = (double)status->pos_err;
        const double oe = (double)status->ori_err;
        r->regions_seen = (uint8_t)(r->regions_seen | (1u << (status->regions & 7)));
        r->pos_err_max = pe > r->pos_err_max ? pe : r->pos_err_max;
        r->ori_err_max = oe > r->ori_err_max ? oe : r->ori_err_max;
        r->pos_err_final = pe;
        r->ori_err_final = oe;
        if (status->limited != 0u) {
            r->limited_cycles += 1;
        }
        if (status->scale < LSVD_R(1.0)) {
            r->scaled_cycles += 1;
            r->halted_cycles += status->scale <= LSVD_R(0.0) ? 1u : 0u;
        }
    }
}

/* The largest contact force and depth, and the cycles in contact. */
static void record_touch(sim_result *r, const contact_result *touch)
{
    const double f = sqrt(touch->force[0] * touch->force[0] + touch->force[1] * touch->force[1] +
                          touch->force[2] * touch->force[2]);
    r->contact_force_max = f > r->contact_force_max ? f : r->contact_force_max;
    r->contact_depth_max =
        touch->depth > r->contact_depth_max ? touch->depth : r->contact_depth_max;
    r->contact_cycles += touch->touching > 0 ? 1u : 0u;
}

/* After an abort the robot stays stopped; the log shows what the plant does without commands. */
static void log_after_abort(const sim_schedule *s, const lsvd_controller *ctrl, sim_plant *plant,
                            sim_result *r)
{
    const double dt = 1.0 / s->rate_hz;
    uint32_t k;
    for (k = 0; k < s->post_abort_cycles; ++k) {
        real_t angle[6];
        real_t force[6];
        const uint64_t c = (uint64_t)r->abort_cycle + 1u + k;
        plant_advance(plant, dt);
        plant_sample(plant, angle, force);
        record_touch(r, &plant->touch);
        if (s->log != NULL) {
            csvlog_row(s->log, (uint32_t)c, (double)c * dt, angle, &ctrl->status, force,
                       &plant->touch, 0.0, 0u, SIM_STATUS_NOT_CALLED);
        }
    }
}

static void start_result(sim_result *r)
{
    memset(r, 0, sizeof *r);
    stats_init(&r->exec);
    stats_init(&r->period);
    stats_init(&r->period_err);
    r->abort_cycle = -1;
    r->exit_reason = "completed";
    r->counter_hz = cycles_calibrate();
}

int sim_run(const sim_schedule *s, lsvd_controller *ctrl, sim_plant *plant, sim_result *r)
{
    const double dt = 1.0 / s->rate_hz;
    uint64_t cycle;
    uint64_t deadline_cycles;
    struct timespec next_wake;
    double last_wake = 0.0;
    double progress_at;
    start_result(r);
    deadline_cycles = (uint64_t)(s->deadline_us * 1e-6 * r->counter_hz);
    clock_gettime(CLOCK_MONOTONIC, &next_wake);
    progress_at = monotonic_seconds() + 1.0;

    for (cycle = 0; cycle < s->cycles; ++cycle) {
        real_t angle[6];
        real_t force[6];
        real_t next[6];
        uint64_t exec;
        double exec_us;
        bool overran;
        int code;
        if (!wait_turn(s, ctrl, r, &next_wake, &last_wake, cycle)) {
            break;
        }
        plant_sample(plant, angle, force);
        record_touch(r, &plant->touch);
        if (s->before_call != NULL) {
            s->before_call(s->hook_ctx, ctrl, (uint32_t)cycle);
        }
        exec = call(s, ctrl, r, cycle, deadline_cycles, angle, next, force, &code, &overran);
        exec_us = 1e6 * (double)exec / r->counter_hz;
        stats_add(&r->exec, exec_us);
        r->cycles += 1;
        r->exec_cycles_max = exec > r->exec_cycles_max ? exec : r->exec_cycles_max;
        if (overran) {
            abort_run(s, ctrl, plant, r, cycle, angle, force, exec, exec_us);
            break;
        }

        plant_command(plant, next);
        record(r, &ctrl->status, angle, next, code);
        if (s->log != NULL) {
            csvlog_row(s->log, (uint32_t)cycle, (double)cycle * dt, angle, &ctrl->status, force,
                       &plant->touch, exec_us * 1e3, exec, code);
        }
        if (s->after_call != NULL) {
            s->after_call(s->hook_ctx, ctrl, next, code, exec_us);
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
        log_after_abort(s, ctrl, plant, r);
    }
    memcpy(r->final_q, plant->q, sizeof r->final_q);
    return 0;
}
