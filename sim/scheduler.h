/*
 * scheduler.h: the fixed-rate loop that calls next_path_point(), like the Zebra-0's
 * run_user_path().
 *
 * Every period: sample the plant's joint angles and force, call next_path_point() and time the
 * call in CPU cycles (cycles.h), then command the plant. A call that takes longer than the
 * deadline aborts the run as the manufacturer's loop does: its command is discarded, the robot is
 * stopped where it is and next_path_point() is not called again. Clock modes:
 *
 *   SIM_CLOCK_REALTIME  absolute-time sleeps on CLOCK_MONOTONIC; period jitter and missed periods
 *                       are measured;
 *   SIM_CLOCK_FAST      simulated time, as fast as possible;
 *   SIM_CLOCK_SYNC      one cycle per external SYNC (sync_wait), e.g. a CAN SYNC frame.
 *
 * The deadline is enforced in every mode. A host is not a controller's dedicated CPU: the OS or
 * the hypervisor may take the CPU away in the middle of a call. So a call over the deadline is
 * replayed (up to three times) from a snapshot of the controller taken before it; if a replay
 * meets the deadline, the first measurement was the host's doing: counted (preempted_calls), not
 * aborted. If every replay overruns, or wall_deadline is set, the run aborts. Hooks let a transport
 * feed targets in before each call and publish the result after it (the CAN link).
 *
 * Missed periods (realtime): a loop that wakes after the next slot has begun counts the slots
 * lost, keeps the grid and tells the controller (lsvd_controller_missed: the robot held its last
 * command, so the commanded velocity ramps up again from zero). A gap of more than
 * stall_periods_max slots is a stall: counted, reported through on_stall (an EMCY on the CAN
 * link), and the run goes on; lsvd-sim exits non-zero at its end. The I/O of the hooks is
 * bounded per cycle (can_node.h, socketcand.h), so no peer can cause a stall; the host (OS,
 * hypervisor) still can.
 *
 * Memory: constant, whatever the length of the run (statistics in stats.h histograms).
 */
#ifndef SIM_SCHEDULER_H
#define SIM_SCHEDULER_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>

#include "csvlog.h"
#include "lsvd/controller.h"
#include "plant.h"
#include "stats.h"

typedef enum { SIM_CLOCK_REALTIME = 0, SIM_CLOCK_FAST = 1, SIM_CLOCK_SYNC = 2 } sim_clock_mode;

/* Status column values besides next_path_point's return codes. */
#define SIM_STATUS_NOT_CALLED (-1) /* after an abort */
#define SIM_STATUS_OVERRUN    (-2) /* the call overran the deadline; its command was discarded */

typedef struct {
    sim_clock_mode mode;
    double rate_hz;
    double deadline_us;
    uint64_t cycles;           /* cycles to run (duration x rate); sync mode: at most this many */
    int64_t inject_overrun_at; /* 0-based cycle whose call is made to overrun; -1: none */
    int64_t inject_preemption_at; /* cycle whose call sleeps past the deadline (a preemption) */
    uint32_t post_abort_cycles;   /* plant cycles logged after an abort (robot stopped) */
    int (*sync_wait)(void *ctx);  /* sync mode: 1 when a SYNC arrived, 0 when there are no more */
    void *sync_ctx;
    void (*before_call)(void *ctx, lsvd_controller *ctrl, uint32_t cycle);
    void (*after_call)(void *ctx, const lsvd_controller *ctrl, const real_t next[6], int code,
                       double exec_us);
    void *hook_ctx;
    csvlog *log;                 /* NULL: no log */
    bool progress;               /* a progress line on stderr about once a second */
    volatile sig_atomic_t *stop; /* set (e.g. by SIGTERM) to end the run after this cycle */
    bool wall_deadline;          /* abort on wall time alone, even when the host preempted us */
    uint32_t stall_periods_max;  /* realtime: a longer gap of missed periods is a stall; 0: none */
    void (*on_stall)(void *ctx, uint64_t periods); /* hook_ctx; called once per stall */
} sim_schedule;

typedef struct {
    uint64_t cycles; /* calls of next_path_point */
    bool aborted;
    int64_t abort_cycle; /* -1 unless aborted */
    double abort_time;   /* simulated time of the overrunning call, s */
    uint64_t abort_exec_cycles;
    const char *exit_reason; /* "completed", "deadline_overrun", "sync_ended", "stopped" */
    double counter_hz;
    uint64_t exec_cycles_max;
    stats exec;       /* execution time of each call, us */
    stats period;     /* realtime: wake-to-wake period, us */
    stats period_err; /* realtime: |period - 1/rate|, us */
    uint64_t missed_periods;
    uint64_t longest_gap_periods; /* the most periods missed in one gap */
    uint64_t stalls;              /* gaps longer than stall_periods_max */
    uint64_t preempted_calls;     /* overran, but a replay from the same state met the deadline */
    uint8_t regions_seen;         /* bit m set: region mask m was seen */
    double pos_err_max, pos_err_final, ori_err_max, ori_err_final;
    uint64_t faults[LSVD_CTRL_FAULT_COUNT]; /* cycles per return code (index 0 unused) */
    uint64_t limited_cycles;
    uint64_t scaled_cycles; /* servo: cycles with a singularity scale below 1 (halts included) */
    uint64_t halted_cycles; /* servo: cycles with the scale 0 */
    double step_max_seen;   /* largest |next - current| of any joint, rad */
    double tool_speed_max_seen;         /* largest |v| of the commanded tool twist, m/s */
    double tool_angular_speed_max_seen; /* largest |w|, rad/s */
    double final_q[6];                  /* plant joint positions at the end */
    double contact_force_max;           /* largest |F| of the contact force, N (contact.h) */
    double contact_depth_max;           /* deepest penetration of the tool point, m */
    uint64_t contact_cycles;            /* samples with the tool point inside an object */
} sim_result;

/* Runs the loop on the controller bound to next_path_point(). Returns 0. */
int sim_run(const sim_schedule *s, lsvd_controller *ctrl, sim_plant *plant, sim_result *r);

#endif
