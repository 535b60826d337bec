/*
 * can_node.h: the simulator's CANopen node: the scheduler's hooks that connect the controller
 * to the bus (bus.h) through the firmware's codec (lsvd/codec.h).
 *
 * Before each call: the received frames are handled in order: NMT (start, stop, pre-operational,
 * reset node, for this node or all), the Cartesian target parts Target1..4 (only when
 * operational), assembled by counter and given to the controller when complete; in sync mode a
 * SYNC ends the frames of a cycle (can_node_sync_wait). After each call: when operational, the
 * joint command (JointCommand1..3) and Status of the cycle, with the cycle counter; an EMCY when the
 * controller's fault changes (target timeout only after a first target), an EMCY error reset
 * when it clears, and EMCY 0x6100 on a deadline overrun. The heartbeat goes out every
 * heartbeat_ms with the NMT state. Every frame that is not used is counted by reason
 * (LSVD_REJECT_*), the last reason goes out in the next Status, and a rejected target raises an
 * EMCY 0x8210 (invalid target, detail = the reason), at most once a second per reason so that a
 * flood cannot crowd the joint commands off the bus. A frame with one of the node's own transmit
 * identifiers comes from another transmitter: refused (identifier_conflict) with EMCY 0x8150
 * (CAN-ID collision), rate-limited the same way. A stall of the loop raises EMCY 0x6110 with the
 * periods missed in detail.
 *
 * The target counter rule. A stream is a sequence of complete targets whose counters advance by
 * 1 .. 127 (mod 256) from one to the next. The stream's reference is the last complete target
 * that advanced it, accepted by the controller or not, so rejected targets cannot lock out the
 * valid ones that follow. A counter equal to the reference is a duplicate, one 128 .. 255 ahead
 * (i.e. behind) is stale: both are refused and leave the reference alone. Any counter starts a
 * new stream when there is none: at start, after an NMT command (start, stop, pre-operational,
 * reset), and after target_timeout_cycles cycles without a target that advanced the stream (a
 * host that stopped, or restarted from counter 0).
 *
 * Bounds: at most NODE_FRAMES_PER_CYCLE received frames are handled per cycle; the rest wait in
 * the bus queue (bus.h), so a flood costs the loop a bounded time.
 */
#ifndef SIM_CAN_NODE_H
#define SIM_CAN_NODE_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>

#include "bus.h"

#define NODE_FRAMES_PER_CYCLE 512
#include "lsvd/codec.h"
#include "lsvd/controller.h"

typedef struct {
    sim_bus *bus;
    lsvd_controller *ctrl;
    uint8_t node;
    uint8_t nmt_state;
    double heartbeat_s;
    double next_heartbeat;
    lsvd_target_assembler assembler;
    bool target_seen;
    int last_fault;        /* the fault last reported by EMCY (0: none) */
    uint32_t cycle;
    volatile sig_atomic_t *stop;
    double sync_timeout_s; /* sync mode: give up after this long without a SYNC (0: never) */
    bool sync_mode;        /* frames are consumed by can_node_sync_wait, up to each SYNC */
    /* counters for the summary */
    uint64_t targets;      /* complete targets handed to the controller */
    uint64_t invalid_targets;
    uint64_t syncs;
    uint64_t nmt_commands;
    uint64_t emcy_sent;
    uint64_t unknown_frames;
    uint64_t bad_length;
    uint64_t rejected[LSVD_REJECT_COUNT]; /* per LSVD_REJECT_* reason */
    uint8_t last_reject;                  /* reported in the next Status */
    bool have_counter;                    /* a stream is running: */
    uint8_t last_counter;                 /* its reference counter */
    uint32_t counter_age;                 /* cycles since a target advanced it */
    uint32_t emcy_quiet_until[LSVD_REJECT_COUNT]; /* rate limit: one EMCY per reason a second */
    uint64_t streams;                     /* streams started */
    uint32_t targets_this_cycle;          /* complete targets received since the last cycle */
    uint32_t targets_per_cycle_max;       /* the most in one cycle (a host that bursts) */
    uint64_t stalls;                      /* stalls reported */
} can_node;

/* Names of the LSVD_REJECT_* reasons, for the summary. */
const char *can_node_reject_name(unsigned reason);

void can_node_init(can_node *n, sim_bus *bus, lsvd_controller *ctrl, uint8_t node,
                   double heartbeat_ms);
/* Scheduler hooks (sim_schedule.before_call / after_call / sync_wait). */
void can_node_before_call(void *ctx, lsvd_controller *ctrl, uint32_t cycle);
void can_node_after_call(void *ctx, const lsvd_controller *ctrl, const real_t next[6], int code,
                         double exec_us);
int can_node_sync_wait(void *ctx);
/* sim_schedule.on_stall: EMCY 0x6110 with the periods missed. */
void can_node_stall(void *ctx, uint64_t periods);
/* The identifiers the node transmits (EMCY, TPDO1-4, heartbeat), for the bus to reserve; returns
 * how many were written (at most `cap`). */
size_t can_node_transmit_ids(uint8_t node, uint32_t *ids, size_t cap);
/* Keep the heartbeat and the sockets going without running a cycle. */
void can_node_idle(can_node *n, int timeout_ms);

#endif
